#!/usr/bin/env python3
"""Robotics Toolbox's DH robots, flipped joints included, against kinserve's DH tables.

Every model of `roboticstoolbox.models.DH` that constructs is written as a kinserve DH table
(`convention` standard or modified from the model's `mdh`; per link `a`, `alpha`, `d` or `theta`,
`offset`, `flip` (RTB's `isflip`: θ = −q + offset, d = −q + offset), the limits `qlim` when given
(a prismatic joint without them gets [−1, 1] m, which FK and Jacobians do not depend on); `base`
and `tool` from the model's) and compared at random q (within qlim, else [−π, π]) with RTB's own
`fkine(q)` (4×4) and `jacob0(q)` (RTB rows [v; ω], reordered to kinserve's [ω; v]), at kinserve's
frame `tool` (present when the model has a tool transform; else the last link's frame, which RTB's
fkine also returns then).

Two modes:
* default: each table is uploaded to a release kinserve (started here on free ports, like
  rtb_conformance.py) over HTTP, and its `POST /fk` and `/jacobian` answers are compared with RTB
  to --tol·(1 + |value|). One line per model (max differences); exit 1 on a disagreement.
* `--write DIR`: writes `DIR/<model>.json` = {"source", "table", "frame", "cases": [{"q", "pose",
  "jacobian"}]} for `cargo test` (tests/integration/dh_vs_rtb.rs reads them; no Python there).

The Jaco and Mico are the models with flipped joints (joint 1). Models RTB cannot build here are
listed as skipped with the reason.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import warnings
from pathlib import Path
from typing import Any, Dict, List, Optional, Tuple

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from rtb_conformance import ROOT, ServerFailed, call, kinserve_server  # noqa: E402

#: Configurations per model.
COUNT = 8


def table_of(name: str, robot: Any) -> Tuple[Dict[str, Any], str]:
    """The kinserve DH table of an RTB DHRobot, and the frame whose pose RTB's fkine gives."""
    joints: List[Dict[str, Any]] = []
    for i, link in enumerate(robot.links):
        j: Dict[str, Any] = {
            "name": f"q{i + 1}",
            "type": "prismatic" if link.isprismatic else "revolute",
            "a": float(link.a),
            "alpha": float(link.alpha),
            "offset": float(link.offset),
        }
        if link.isflip:
            j["flip"] = True
        if link.isprismatic:
            j["theta"] = float(link.theta)
        else:
            j["d"] = float(link.d)
        qlim = link.qlim
        if qlim is not None and np.all(np.isfinite(qlim)):
            j["lower"], j["upper"] = float(qlim[0]), float(qlim[1])
        elif link.isprismatic:
            j["lower"], j["upper"] = -1.0, 1.0
        joints.append(j)
    table: Dict[str, Any] = {
        "name": f"rtb_{name.lower()}",
        "source": f"roboticstoolbox.models.DH.{name}() (rtb_dh.py)",
        "convention": "modified" if robot.mdh else "standard",
        "base": np.asarray(robot.base.A, dtype=np.float64).tolist(),
        "tool": np.asarray(robot.tool.A, dtype=np.float64).tolist(),
        "joints": joints,
    }
    return table, "tool"


def random_q(robot: Any, rng: np.random.Generator) -> np.ndarray:
    q = np.empty(robot.n)
    for i, link in enumerate(robot.links):
        qlim = link.qlim
        if qlim is not None and np.all(np.isfinite(qlim)):
            q[i] = rng.uniform(qlim[0], qlim[1])
        elif link.isprismatic:
            q[i] = rng.uniform(-1.0, 1.0)
        else:
            q[i] = rng.uniform(-math.pi, math.pi)
    return q


def rtb_answers(robot: Any, q: np.ndarray) -> Tuple[List[List[float]], List[List[float]]]:
    """fkine(q) (4×4) and jacob0(q) reordered to rows [ω; v]."""
    pose = np.asarray(robot.fkine(q).A, dtype=np.float64)
    j = np.asarray(robot.jacob0(q), dtype=np.float64)
    return pose.tolist(), np.vstack([j[3:], j[:3]]).tolist()


def models() -> List[Tuple[str, Any, Optional[str]]]:
    import roboticstoolbox as rtb
    out: List[Tuple[str, Any, Optional[str]]] = []
    for name in sorted(n for n in dir(rtb.models.DH) if not n.startswith("_")):
        try:
            robot = getattr(rtb.models.DH, name)()
        except Exception as e:  # noqa: BLE001 - reported as a skip
            out.append((name, None, f"{type(e).__name__}: {e}"))
            continue
        if not hasattr(robot, "mdh") or robot.n == 0:
            out.append((name, None, "not a DHRobot"))
            continue
        out.append((name, robot, None))
    return out


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--server", default=os.environ.get("KINSERVE_BIN") or "target/release/kinserve")
    ap.add_argument("--write", type=Path, help="write the fixtures here instead of checking a server")
    ap.add_argument("--seed", type=int, default=5)
    ap.add_argument("--tol", type=float, default=1e-9)
    args = ap.parse_args(argv)
    warnings.filterwarnings("ignore")
    rng = np.random.default_rng(args.seed)
    found = models()
    for name, _, why in found:
        if why:
            print(f"{name:10s} skipped: {why}")
    usable = [(n, r) for n, r, why in found if not why]

    if args.write:
        args.write.mkdir(parents=True, exist_ok=True)
        for name, robot in usable:
            table, frame = table_of(name, robot)
            cases = []
            for _ in range(COUNT):
                q = random_q(robot, rng)
                pose, jac = rtb_answers(robot, q)
                cases.append({"q": q.tolist(), "pose": pose, "jacobian": jac})
            doc = {"source": f"Robotics Toolbox {__import__('roboticstoolbox').__version__}, "
                             f"models.DH.{name}(), seed {args.seed} (tools/reference/rtb_dh.py --write)",
                   "table": table, "frame": frame, "cases": cases}
            path = args.write / f"{table['name']}.json"
            path.write_text(json.dumps(doc) + "\n")
            flips = sum(1 for j in table["joints"] if j.get("flip"))
            print(f"{name:10s} {robot.n} joints, {table['convention']}, {flips} flipped -> {path}")
        return 0

    server_path = Path(args.server)
    if not server_path.is_absolute():
        server_path = ROOT / server_path
    if not server_path.is_file():
        print(f"no kinserve binary at {server_path} (cargo build --release, or set KINSERVE_BIN)", file=sys.stderr)
        return 2
    failures: List[str] = []
    try:
        with kinserve_server(server_path) as base:
            for name, robot in usable:
                table, frame = table_of(name, robot)
                call(base, "POST", "/v1/robots", {"name": table["name"], "dh": table, "replace": True})
                qs = np.array([random_q(robot, rng) for _ in range(COUNT)])
                fk = call(base, "POST", f"/v1/robots/{table['name']}/fk", {"q": qs.tolist(), "frames": [frame]})
                jac = call(base, "POST", f"/v1/robots/{table['name']}/jacobian",
                           {"q": qs.tolist(), "frame": frame, "reference": "base"})
                err_p = err_j = 0.0
                for c, q in enumerate(qs):
                    pose, j = (np.asarray(x) for x in rtb_answers(robot, q))
                    dp = np.abs(np.asarray(fk["poses"][c][0]) - pose)
                    dj = np.abs(np.asarray(jac["jacobians"][c]) - j)
                    err_p, err_j = max(err_p, float(dp.max())), max(err_j, float(dj.max()))
                    if (dp > args.tol * (1 + np.abs(pose))).any() or (dj > args.tol * (1 + np.abs(j))).any():
                        failures.append(f"{name} configuration {c}, q = {q.tolist()}: max |Δpose| {dp.max():.3e}, "
                                        f"max |ΔJ| {dj.max():.3e}")
                flips = sum(1 for jt in table["joints"] if jt.get("flip"))
                print(f"{name:10s} {robot.n} joints, {table['convention']:8s} {flips} flipped  "
                      f"max |Δpose| {err_p:.1e}  max |ΔJ| {err_j:.1e}")
    except ServerFailed as e:
        print(e, file=sys.stderr)
        return 2
    if failures:
        print(f"\n{len(failures)} failure(s) (tolerance {args.tol:g}·(1 + |value|)):")
        for f in failures[:50]:
            print("  " + f)
        return 1
    print(f"RTB DH conformance: FK and Jacobians of {len(usable)} Robotics Toolbox DH models agree "
          f"({COUNT} configurations each, tolerance {args.tol:g})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
