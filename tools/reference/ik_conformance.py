#!/usr/bin/env python3
"""kinserve's position IK on the example-robot-data arms, every answer re-checked by Pinocchio.

Usage:
  python ik_conformance.py --fixtures DIR [--server target/release/kinserve] [--targets 200] [--seed 5]

DIR holds the fixtures pinocchio_fixtures.py --example-robot-data wrote (their `urdf` paths and
joint names are reused). For each arm in ARMS: a kinserve server (started here on free loopback
ports) gets the URDF by upload; the frame solved for is the leaf link with the most actuated
joints between it and the root; the targets are Pinocchio's FK of configurations drawn inside the
URDF limits (pinocchio_fixtures.sample_ranges); one batched POST /v1/robots/{robot}/ik solves
them from kinserve's default seed. Then, for every answered q, Pinocchio computes the errors
(position ‖Δp‖, orientation ‖log3(R_targetᵀ R(q))‖) and they must equal kinserve's reported ones
(1e-9), q must lie inside the URDF limits, and a `converged` q must have both errors ≤ 1e-6.
The verified success rate must reach MIN_RATE. Exit status 1 on any failure.
"""

from __future__ import annotations

import argparse
import json
import math
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path
from typing import Any, Dict, List, Optional

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from pinocchio_fixtures import PinRobot  # noqa: E402
from urdf_tree import parse_urdf, sample_ranges  # noqa: E402

#: The arms (example-robot-data names, as in expected_conformance.json).
ARMS = ["panda", "ur3_robot", "ur5_robot", "ur10_robot", "kinova", "xarm7", "z1", "talos_left_arm",
        "so100", "tiago"]
MIN_RATE = 0.98
TOL = 1e-6


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def call(base: str, method: str, path: str, body: Optional[dict] = None) -> Any:
    data = None if body is None else json.dumps(body).encode()
    req = urllib.request.Request(base + path, data=data, method=method,
                                 headers={"content-type": "application/json"})
    try:
        with urllib.request.urlopen(req, timeout=600) as r:
            return json.loads(r.read())
    except urllib.error.HTTPError as e:
        raise RuntimeError(f"{method} {path}: {e.code} {e.read()[:400]!r}") from None


def end_link(robot: PinRobot) -> str:
    """The leaf link with the most actuated joints on its path to the root."""
    m = robot.model
    best, depth = "", -1
    for link in robot.tree.leaf_links:
        j = m.frames[robot.frame_ids[link]].parentJoint
        n = 0
        while j > 0:
            if m.names[j] in robot.tree.actuated:
                n += 1
            j = m.parents[j]
        if n > depth:
            best, depth = link, n
    return best


def check_robot(base: str, name: str, fixture: dict, count: int, seed: int) -> List[str]:
    urdf = fixture["urdf"]
    tree = parse_urdf(urdf)
    robot = PinRobot(tree)
    pin, m, d = robot.pin, robot.model, robot.data
    link = end_link(robot)
    fid = robot.frame_ids[link]
    text = Path(urdf).read_text()
    call(base, "POST", "/v1/robots", {"name": f"erd_{name}", "urdf": text, "replace": True})
    desc = call(base, "GET", f"/v1/robots/erd_{name}")
    names = [j["name"] for j in desc["joints"]]
    if names != list(tree.actuated):
        return [f"{name}: kinserve's q order {names} differs from urdf_tree's {tree.actuated}"]
    lower = np.array([-math.inf if j["lower"] is None else j["lower"] for j in desc["joints"]])
    upper = np.array([math.inf if j["upper"] is None else j["upper"] for j in desc["joints"]])

    rng = np.random.default_rng(seed)
    lo, hi = sample_ranges(tree)

    def pose(q: np.ndarray) -> Any:
        pin.framesForwardKinematics(m, d, robot.pin_q(q))
        return d.oMf[fid].copy()

    goals = [rng.uniform(lo, hi) for _ in range(count)]
    targets = [pose(q) for q in goals]
    t0 = time.perf_counter()
    a = call(base, "POST", f"/v1/robots/erd_{name}/ik",
             {"targets": [t.homogeneous.tolist() for t in targets], "frame": link})
    wall = time.perf_counter() - t0
    failures: List[str] = []
    ok = 0
    worst = (0.0, 0.0)
    for i, t in enumerate(targets):
        q = np.asarray(a["q"][i], dtype=np.float64)
        got = pose(q)
        ep = float(np.linalg.norm(got.translation - t.translation))
        eo = float(np.linalg.norm(pin.log3(t.rotation.T @ got.rotation)))
        rp, ro = a["position_error"][i], a["orientation_error"][i]
        if abs(ep - rp) > 1e-9 or abs(eo - ro) > 1e-9:
            failures.append(f"{name} target {i}: kinserve reports ({rp:.3e}, {ro:.3e}), Pinocchio finds "
                            f"({ep:.3e}, {eo:.3e}) for q = {q.tolist()}")
        if np.any(q < lower) or np.any(q > upper):
            failures.append(f"{name} target {i}: q outside the URDF limits: {q.tolist()}")
        if a["converged"][i]:
            if ep > TOL or eo > TOL:
                failures.append(f"{name} target {i}: FALSE SUCCESS ({ep:.3e} m, {eo:.3e} rad), q = {q.tolist()}")
            else:
                ok += 1
                worst = (max(worst[0], ep), max(worst[1], eo))
    rate = ok / count
    mean_it = float(np.mean(a["iterations"]))
    print(f"{name:16s} {tree.dof:3d} dof  frame {link:24s} verified {ok}/{count} ({100 * rate:.1f} %)  "
          f"worst verified error {worst[0]:.1e} m {worst[1]:.1e} rad  {mean_it:.1f} iterations  "
          f"{1e6 * wall / count:.0f} µs/target (HTTP, batched, server threads)")
    if rate < MIN_RATE:
        failures.append(f"{name}: verified success {100 * rate:.1f} % < {100 * MIN_RATE:.0f} %")
    return failures


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--fixtures", required=True, type=Path)
    ap.add_argument("--server", default="target/release/kinserve")
    ap.add_argument("--targets", type=int, default=200)
    ap.add_argument("--seed", type=int, default=5)
    args = ap.parse_args(argv)

    http, grpc = free_port(), free_port()
    server = subprocess.Popen([args.server, "--http-addr", f"127.0.0.1:{http}", "--grpc-addr",
                               f"127.0.0.1:{grpc}"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    base = f"http://127.0.0.1:{http}"
    failures: List[str] = []
    try:
        for _ in range(300):
            try:
                call(base, "GET", "/readyz")
                break
            except Exception:
                time.sleep(0.1)
        else:
            print("the server did not become ready", file=sys.stderr)
            return 1
        for name in ARMS:
            path = args.fixtures / f"{name}.json"
            if not path.exists():
                failures.append(f"{name}: no fixture {path} (is it still in example-robot-data?)")
                continue
            fixture: Dict[str, Any] = json.loads(path.read_text())
            failures += check_robot(base, name, fixture, args.targets, args.seed)
    finally:
        server.terminate()
        server.wait(timeout=30)
    if failures:
        print(f"\n{len(failures)} failure(s):")
        for f in failures[:50]:
            print("  " + f)
        return 1
    print(f"IK conformance: every answer of {len(ARMS)} arms verified by Pinocchio")
    return 0


if __name__ == "__main__":
    sys.exit(main())
