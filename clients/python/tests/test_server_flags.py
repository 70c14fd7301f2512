"""Flags a Kubernetes deployment relies on, through the real binary: robots from an
extra directory (a ConfigMap volume) and gRPC connections rotated by
--grpc-max-connection-age-ms while the client keeps working."""

from __future__ import annotations

import shutil
import time
from typing import Iterator

import numpy as np
import pytest

import kinserve
from conftest import REPO, Server, start_server, stop_server


@pytest.fixture(scope="module")
def scaled(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Server]:
    tmp = tmp_path_factory.mktemp("scaled")
    extra = tmp / "extra-robots"
    extra.mkdir()
    shutil.copy(REPO / "robots" / "planar_3r.urdf", extra / "site_arm.urdf")
    srv = start_server(
        tmp,
        ["--extra-robots-dir", str(extra), "--grpc-max-connection-age-ms", "100"],
        "scaled",
    )
    yield srv
    assert stop_server(srv) == 0


def test_extra_robots_are_served_as_bundled(scaled: Server) -> None:
    with kinserve.HttpClient(scaled.http_url) as h:
        r = h.robot("site_arm")
        assert r.bundled and r.dof == 3
        with pytest.raises(kinserve.FailedPrecondition):
            h.delete("site_arm")


def test_calls_keep_working_across_connection_rotation(scaled: Server) -> None:
    with kinserve.GrpcClient(scaled.grpc_target, timeout=10) as g:
        first = g.fk("site_arm", np.zeros(3)).poses
        t0 = time.monotonic()
        n = 0
        # Back to back over many connection ages: GOAWAY lets every call finish or go
        # to the next connection, none fails.
        while time.monotonic() - t0 < 2.0:
            np.testing.assert_array_equal(g.fk("site_arm", np.zeros(3)).poses, first)
            n += 1
        assert n > 20
