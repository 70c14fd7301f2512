#!/usr/bin/env python3
"""kinserve's manipulability and its gradient against Robotics Toolbox (`manipulability`, `jacobm`).

Usage:
  python rtb_conformance.py [--server PATH] [--count 20] [--seed 11] [--tol 1e-9]

  PATH: the kinserve binary; default $KINSERVE_BIN, else target/release/kinserve (relative to the
  repo root). Run from anywhere; the robots are read from the repo's robots/ directory.
  Python packages: tools/reference/requirements-rtb.txt (roboticstoolbox-python and what it needs;
  a venv of its own, since its numpy / scipy pins are not those of requirements.txt).
  conformance.sh runs it as one of its checks, in target/conformance/rtb-venv.

What it checks. A kinserve server is started here (free loopback ports for HTTP and gRPC,
`--robots-dir robots`), waited for on /readyz and stopped at the end, also on failure. For each
bundled URDF arm in ARMS (panda at panda_hand_tcp, ur5e at tool0, iiwa14 at iiwa_link_ee):

* Robotics Toolbox loads the same URDF (`URDF_read` + `rtb.Robot`, the non-deprecated form of
  `rtb.Robot.URDF`; an absolute path, because RTB resolves relative ones against rtb-data's xacro
  directory; no meshes are needed);
* the joints are matched BY NAME: kinserve's order is `GET /v1/robots/{robot}` → `joints`; RTB's
  links carry no joint names, so the URDF's <joint> → <child link> gives the RTB link, hence its
  `jindex`. RTB treats a <mimic> joint as an independent one (the panda has 9 RTB joints, kinserve
  8): it is set from its leader (multiplier·q + offset), as kinserve does;
* `count` configurations drawn uniformly inside kinserve's reported limits (±π where a joint has
  none) go in ONE batched `POST /v1/robots/{robot}/singularity` with
  `{"q": [[...], ...], "frame": F, "reference": "base", "gradient": true}`;
* for each, `manipulability` must equal RTB's `manipulability(q, J=jacob0(q, end=F), axes="all")`
  and `manipulability_gradient` RTB's `jacobm(q, end=F, axes="all")`, within tol·(1 + |value|).

RTB's conventions, and how they are handled:
* `jacob0` has rows [v; ω], kinserve [ω; v]: w = √det(JJᵀ) does not depend on the row order, nor
  does its gradient, so nothing is permuted (axes="all" keeps all six rows).
* `jacobm(q, end=F)` answers (k, 1) for the k joints on the path to F, in the order of
  `robot.ets(end=F).jindices`; those are mapped back to kinserve's joint names. A kinserve joint
  that is not on RTB's path (the panda's finger joint: it does not move the hand frame) has RTB
  gradient 0, so kinserve's entry must be 0 within the tolerance.
* RTB 1.5.0's `Robot.manipulability(q, end=F)` WITHOUT `J` computes `self.ets(end, start)`, i.e.
  with the arguments of `ets(start, end)` swapped, and answers 0.0 for any F given that way (the
  empty chain from F to the default end-effector). So the Jacobian is passed explicitly:
  `manipulability(q, J=jacob0(q, end=F), end=F, axes="all")` (that is also what `jacobm` does
  internally; with J given, the swapped ets() call still runs and prints "multiple end-effectors
  present, ambiguous" for the panda, which is swallowed). Noted in case it is fixed upstream.

Output: one line per robot (dof, frame, configurations, max absolute and relative errors of w and
∂w/∂q, largest w); on any disagreement the robot, configuration index, q (kinserve's order) and both
values are printed, and the exit status is 1. Exit status 2 when the server cannot be started.

Cost (measured 2026-12-17 on the development machine): the check itself ~3 s (plus ~10 s for
importing roboticstoolbox when the disk cache is cold); the venv's pip install ~3 min with an empty
pip cache, ~45 s with a warm one (fresh venv), ~9 s when the venv is reused.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import math
import os
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any, Dict, List, Optional, Tuple

import numpy as np

ROOT = Path(__file__).resolve().parents[2]

#: (kinserve robot name, URDF under the repo root, frame = RTB end link of the same name).
ARMS: List[Tuple[str, str, str]] = [
    ("panda", "robots/panda.urdf", "panda_hand_tcp"),
    ("ur5e", "robots/ur5e.urdf", "tool0"),
    ("iiwa14", "robots/iiwa14.urdf", "iiwa_link_ee"),
]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def call(base: str, method: str, path: str, body: Optional[dict] = None) -> Any:
    data = None if body is None else json.dumps(body).encode()
    req = urllib.request.Request(base + path, data=data, method=method,
                                 headers={"content-type": "application/json"})
    try:
        with urllib.request.urlopen(req, timeout=120) as r:
            return json.loads(r.read())
    except urllib.error.HTTPError as e:
        raise RuntimeError(f"{method} {path}: {e.code} {e.read()[:400]!r}") from None


def urdf_joints(path: Path) -> Dict[str, Dict[str, Any]]:
    """joint name → {type, child, mimic: (leader, multiplier, offset) or None}."""
    joints: Dict[str, Dict[str, Any]] = {}
    for j in ET.parse(path).getroot().iter("joint"):
        child = j.find("child")
        mimic = j.find("mimic")
        joints[j.attrib["name"]] = {
            "type": j.attrib.get("type"),
            "child": None if child is None else child.attrib["link"],
            "mimic": None if mimic is None else (mimic.attrib["joint"],
                                                 float(mimic.attrib.get("multiplier", 1.0)),
                                                 float(mimic.attrib.get("offset", 0.0))),
        }
    return joints


def load_rtb(path: Path) -> Any:
    import roboticstoolbox as rtb
    from roboticstoolbox.models.URDF.URDFRobot import URDF_read

    elinks, name, _ = URDF_read(path.resolve())
    return rtb.Robot(elinks, name=name)


def check_robot(base: str, name: str, urdf: Path, frame: str, count: int, seed: int,
                tol: float) -> List[str]:
    desc = call(base, "GET", f"/v1/robots/{name}")
    if frame not in desc["frames"]:
        return [f"{name}: kinserve has no frame {frame} (frames: {desc['frames']})"]
    ks_names = [j["name"] for j in desc["joints"]]
    n = len(ks_names)

    robot = load_rtb(urdf)
    if frame not in [link.name for link in robot.links]:
        return [f"{name}: RTB's model has no link {frame}"]
    joints = urdf_joints(urdf)
    link_jindex = {link.name: link.jindex for link in robot.links if link.isjoint}
    # RTB joint index of each URDF joint RTB treats as a joint.
    rtb_index = {jn: link_jindex[j["child"]] for jn, j in joints.items() if j["child"] in link_jindex}
    missing = [jn for jn in ks_names if jn not in rtb_index]
    if missing:
        return [f"{name}: kinserve joints {missing} are not joints of RTB's model"]
    ks_pos = {jn: i for i, jn in enumerate(ks_names)}
    # RTB joints kinserve does not expose must be mimics of one it does.
    followers: List[Tuple[int, int, float, float]] = []  # (rtb index, kinserve index, mult, offset)
    for jn, ji in rtb_index.items():
        if jn in ks_pos:
            continue
        mimic = joints[jn]["mimic"]
        if mimic is None or mimic[0] not in ks_pos:
            return [f"{name}: RTB joint {jn} is neither one of kinserve's nor a mimic of one"]
        followers.append((ji, ks_pos[mimic[0]], mimic[1], mimic[2]))

    ets = robot.ets(end=frame)
    chain = [int(k) for k in ets.jindices]  # RTB joint indices, in the order of jacobm's rows
    rtb_to_name = {ji: jn for jn, ji in rtb_index.items()}
    chain_ks: List[int] = []  # kinserve index of jacobm's row k
    for ji in chain:
        jn = rtb_to_name[ji]
        if jn not in ks_pos:
            return [f"{name}: RTB's chain to {frame} has joint {jn}, which kinserve does not expose"]
        chain_ks.append(ks_pos[jn])
    off_chain = [ks_names[i] for i in range(n) if i not in chain_ks]

    rng = np.random.default_rng(seed)
    lo = np.array([-math.pi if j["lower"] is None else j["lower"] for j in desc["joints"]])
    hi = np.array([math.pi if j["upper"] is None else j["upper"] for j in desc["joints"]])
    qs = rng.uniform(lo, hi, size=(count, n))

    ans = call(base, "POST", f"/v1/robots/{name}/singularity",
               {"q": qs.tolist(), "frame": frame, "reference": "base", "gradient": True})
    ks_w = np.asarray(ans["manipulability"], dtype=np.float64).reshape(count)
    ks_g = np.asarray(ans["manipulability_gradient"], dtype=np.float64).reshape(count, n)

    failures: List[str] = []
    err_w = rel_w = err_g = rel_g = w_max = 0.0
    for c in range(count):
        q = qs[c]
        q_rtb = np.zeros(robot.n)
        for jn, i in ks_pos.items():
            q_rtb[rtb_index[jn]] = q[i]
        for ji, i, mult, offset in followers:
            q_rtb[ji] = mult * q[i] + offset
        J = robot.jacob0(q_rtb, end=frame)
        with contextlib.redirect_stdout(io.StringIO()):  # its unused ets(end, start) prints
            w = float(robot.manipulability(q_rtb, J=J, end=frame, axes="all"))
        jm = np.asarray(robot.jacobm(q_rtb, end=frame, axes="all"), dtype=np.float64)
        if jm.shape != (len(chain), 1):
            return [f"{name}: RTB's jacobm has shape {jm.shape}, expected ({len(chain)}, 1)"]
        g = np.zeros(n)  # RTB's gradient in kinserve's joint order; 0 off the chain
        g[chain_ks] = jm[:, 0]

        dw = abs(ks_w[c] - w)
        dg = np.abs(ks_g[c] - g)
        err_w, err_g, w_max = max(err_w, dw), max(err_g, float(dg.max())), max(w_max, w)
        rel_w = max(rel_w, dw / (1 + abs(w)))
        rel_g = max(rel_g, float(np.max(dg / (1 + np.abs(g)))))
        bad_w = dw > tol * (1 + abs(w))
        bad_g = dg > tol * (1 + np.abs(g))
        if bad_w or bad_g.any():
            what = []
            if bad_w:
                what.append(f"w: kinserve {float(ks_w[c])!r}, RTB {w!r} (|Δ| {dw:.3e})")
            for i in np.flatnonzero(bad_g):
                what.append(f"dw/d{ks_names[i]}: kinserve {float(ks_g[c][i])!r}, RTB {float(g[i])!r} (|Δ| {dg[i]:.3e})")
            failures.append(f"{name} configuration {c}, q = {q.tolist()} ({', '.join(ks_names)}):\n      "
                            + "\n      ".join(what))
    print(f"{name:8s} {n} dof (RTB {robot.n}, {len(chain)} on the chain)  frame {frame:15s} {count} q  "
          f"max |Δw| {err_w:.1e} (rel {rel_w:.1e})  max |Δ∂w/∂q| {err_g:.1e} (rel {rel_g:.1e})  "
          f"max w {w_max:.3e}" + (f"  off-chain (RTB gradient 0): {', '.join(off_chain)}" if off_chain else ""))
    return failures


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--server", default=os.environ.get("KINSERVE_BIN") or "target/release/kinserve")
    ap.add_argument("--count", type=int, default=20)
    ap.add_argument("--seed", type=int, default=11)
    ap.add_argument("--tol", type=float, default=1e-9)
    args = ap.parse_args(argv)
    warnings.filterwarnings("ignore", category=DeprecationWarning)

    server_path = Path(args.server)
    if not server_path.is_absolute():
        server_path = ROOT / server_path
    if not server_path.is_file():
        print(f"no kinserve binary at {server_path} (cargo build --release --bins, or set KINSERVE_BIN)",
              file=sys.stderr)
        return 2
    http, grpc = free_port(), free_port()
    while grpc == http:
        grpc = free_port()
    base = f"http://127.0.0.1:{http}"
    server = subprocess.Popen([str(server_path), "--http-addr", f"127.0.0.1:{http}",
                               "--grpc-addr", f"127.0.0.1:{grpc}", "--robots-dir", "robots"],
                              cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    failures: List[str] = []
    try:
        for _ in range(300):
            if server.poll() is not None:
                err = server.stderr.read().decode(errors="replace") if server.stderr else ""
                print(f"kinserve exited with status {server.returncode}:\n{err[-2000:]}", file=sys.stderr)
                return 2
            try:
                call(base, "GET", "/readyz")
                break
            except Exception:
                time.sleep(0.1)
        else:
            print("the server did not become ready in 30 s", file=sys.stderr)
            return 2
        for name, urdf, frame in ARMS:
            try:
                failures += check_robot(base, name, ROOT / urdf, frame, args.count, args.seed, args.tol)
            except Exception as e:  # one robot's error does not hide the others
                failures.append(f"{name}: {type(e).__name__}: {e}")
    finally:
        server.terminate()
        try:
            server.wait(timeout=30)
        except subprocess.TimeoutExpired:
            server.kill()
            server.wait()
    if failures:
        print(f"\n{len(failures)} failure(s) (tolerance {args.tol:g}·(1 + |value|)):")
        for f in failures[:50]:
            print("  " + f)
        return 1
    print(f"RTB conformance: manipulability and jacobm agree on {len(ARMS)} arms "
          f"({args.count} configurations each, tolerance {args.tol:g})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
