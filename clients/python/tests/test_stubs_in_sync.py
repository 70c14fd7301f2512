"""The committed gRPC stubs are what gen_stubs.sh makes from proto/ today."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
PKG = HERE.parent / "src" / "kinserve" / "v1"
FILES = ["kinserve_pb2.py", "kinserve_pb2.pyi", "kinserve_pb2_grpc.py"]


def test_committed_stubs_match_the_proto(tmp_path: Path) -> None:
    pytest.importorskip("grpc_tools")
    env = dict(os.environ, OUT=str(tmp_path), PYTHON=sys.executable)
    subprocess.run(["bash", str(HERE.parent / "gen_stubs.sh")], check=True, env=env)
    for name in FILES:
        fresh = (tmp_path / "kinserve" / "v1" / name).read_text()
        committed = (PKG / name).read_text()
        assert fresh == committed, (
            f"{name} is out of date with proto/kinserve/v1/kinserve.proto: "
            "run `bash clients/python/gen_stubs.sh` and commit the result"
        )
