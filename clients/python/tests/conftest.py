"""Starts one real kinserve for the test session (no mocks).

The binary is ``$KINSERVE_BIN``, default ``target/release/kinserve`` of the repository
(``$CARGO_TARGET_DIR/release/kinserve`` when that is set). It listens on free
loopback ports picked here, with the repository's bundled robots.
"""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator, List, Optional, Tuple

import pytest
import requests

import kinserve

REPO = Path(__file__).resolve().parents[3]
ADMIN_TOKEN = "py-client-test-token"


def _binary() -> Path:
    env = os.environ.get("KINSERVE_BIN")
    if env:
        return Path(env)
    target = os.environ.get("CARGO_TARGET_DIR")
    base = Path(target) if target else REPO / "target"
    return base / "release" / "kinserve"


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        port: int = s.getsockname()[1]
        return port


@dataclass
class Server:
    http_url: str
    grpc_target: str
    process: "subprocess.Popen[bytes]"
    log: Path


def start_server(tmp: Path, extra_args: List[str], name: str, ports: Optional[Tuple[int, int]] = None) -> Server:
    """A kinserve on free loopback ports (or on ``ports``, HTTP and gRPC: e.g. those of a
    server stopped before, to restart it where its clients are)."""
    binary = _binary()
    if not binary.exists():
        pytest.exit(f"kinserve binary not found at {binary}: build it (cargo build --release) or set KINSERVE_BIN", 2)
    last_error = ""
    for _attempt in range(5):
        http_port, grpc_port = ports or (free_port(), free_port())
        log = tmp / f"{name}-{http_port}.log"
        args = [
            str(binary),
            "--http-addr", f"127.0.0.1:{http_port}",
            "--grpc-addr", f"127.0.0.1:{grpc_port}",
            "--robots-dir", str(REPO / "robots"),
            "--threads", "2",
            "--shutdown-grace-ms", "5000",
            "--log", "warn",
            *extra_args,
        ]
        env = {k: v for k, v in os.environ.items() if not k.startswith("KINSERVE_")}
        with open(log, "wb") as out:
            proc = subprocess.Popen(args, stdout=out, stderr=subprocess.STDOUT, env=env)
        url = f"http://127.0.0.1:{http_port}"
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline:
            if proc.poll() is not None:
                break
            try:
                if requests.get(url + "/readyz", timeout=1).status_code == 200:
                    return Server(url, f"127.0.0.1:{grpc_port}", proc, log)
            except requests.RequestException:
                pass
            time.sleep(0.05)
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        last_error = log.read_text(errors="replace")
        # A port taken between picking and binding: try other ports.
    raise RuntimeError(f"kinserve did not become ready:\n{last_error}")


def stop_server(server: Server) -> int:
    server.process.terminate()  # SIGTERM: the graceful drain
    try:
        return server.process.wait(timeout=15)
    except subprocess.TimeoutExpired:
        server.process.kill()
        server.process.wait()
        return -9


@pytest.fixture(scope="session")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Server]:
    srv = start_server(tmp_path_factory.mktemp("kinserve"), ["--admin-token", ADMIN_TOKEN], "main")
    yield srv
    rc = stop_server(srv)
    if rc != 0:
        sys.stderr.write(srv.log.read_text(errors="replace"))
    assert rc == 0, f"kinserve exited {rc} on SIGTERM"


@pytest.fixture(scope="session")
def http(server: Server) -> Iterator[kinserve.HttpClient]:
    c = kinserve.HttpClient(server.http_url, admin_token=ADMIN_TOKEN, timeout=30)
    yield c
    c.close()


@pytest.fixture(scope="session")
def grpc(server: Server) -> Iterator[kinserve.GrpcClient]:
    c = kinserve.GrpcClient(server.grpc_target, admin_token=ADMIN_TOKEN, timeout=30)
    yield c
    c.close()


@pytest.fixture(params=["http", "grpc"])
def client(request: pytest.FixtureRequest, http: kinserve.HttpClient, grpc: kinserve.GrpcClient) -> kinserve.HttpClient | kinserve.GrpcClient:
    return http if request.param == "http" else grpc
