#!/usr/bin/env python3
"""Write Pinocchio reference fixtures for kinserve.

Usage:
  python pinocchio_fixtures.py --urdf PATH [--urdf PATH ...] --out DIR [--samples 12] [--seed 7] [--name NAME]
  python pinocchio_fixtures.py --example-robot-data --out DIR [--samples 12] [--seed 7]

For each robot it writes DIR/<name>.json:
  robot, urdf (path as given), pinocchio_version, joint_names (kinserve q order), gravity,
  tolerance, samples[{q, qdot, frames{link: {velocity_base, velocity_frame, drift_base, drift_frame,
  [jacobian_dot_base, jacobian_dot_frame,] pose, jacobian_base, jacobian_frame}}, gravity_torque}]
(the velocity-level fields came later and are written first in a frame, so that adding them left every
older line of the committed fixtures as it was; readers must not require them).

Conventions (docs/conventions.md):
  * q = actuated joints (revolute, continuous, prismatic; no fixed, no mimic) in depth-first order
    from the root link, children in URDF document order. Pinocchio's own joint order differs
    (urdfdom visits siblings alphabetically), so everything is mapped by joint NAME.
  * continuous joints are one angle θ in kinserve; Pinocchio stores (cos θ, sin θ) (nq=2, nv=1).
  * Jacobian rows [wx, wy, wz, vx, vy, vz]: Pinocchio's [v; w] rows swapped.
    jacobian_base = LOCAL_WORLD_ALIGNED, jacobian_frame = LOCAL.
  * qdot: joint velocities per sample (kinserve q order, n values), uniform in [-1, 1], drawn from a
    generator of their own, np.random.default_rng(seed + 1), so the q samples (seed) are unchanged.
    Pinocchio's v = P qdot (P below); the mimic offset does not enter velocities.
  * velocity_base / velocity_frame: the twist [w; v] of the link frame, v the velocity of its origin
    (getFrameVelocity, LOCAL_WORLD_ALIGNED / LOCAL, after forwardKinematics(q, v, a = 0)).
  * jacobian_dot_base / jacobian_dot_frame (6 x n): the time derivative of jacobian_base /
    jacobian_frame along qdot (getFrameJacobianTimeVariation after computeJointJacobiansTimeVariation
    (q, v)), rows swapped and folded like the Jacobians (Jdot_ours = Jdot_pin @ P; P is constant).
    Stored only for the leaf links and one mid-chain link (halfway from the root to the deepest leaf)
    among the links a sample carries: for every link the committed fixtures would be 8.4 MB instead
    of 5.3 MB.
  * drift_base / drift_frame: Jdot qdot, from Pinocchio's accelerations at a = 0 (not from Jdot):
    base = getFrameClassicalAcceleration(LOCAL_WORLD_ALIGNED), the classical acceleration of the
    origin; frame = getFrameAcceleration(LOCAL), spatial: the derivative of the frame-axes twist.
  * mimic joints: the Pinocchio model is built WITHOUT mimic support (mimic=False, so every mimic
    joint is an ordinary independent joint there); its value is set to multiplier*q_master+offset
    and its column (and gravity torque) is folded into the master's:
        J_ours = J_pin @ P,  Jdot_ours = Jdot_pin @ P,  tau_ours = P^T @ tau_pin,  v_pin = P qdot,
    with P[v(master), k] = 1 and P[v(mimic), k(master)] = multiplier.

In --example-robot-data mode robots that kinserve cannot take (floating/planar joints, not a tree,
no actuated joint, Pinocchio cannot parse it, ...) are skipped; the list goes to stdout and to
DIR/skipped.json. In --urdf mode a rejected URDF is an error (exit status 1) unless --allow-skip.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path
from typing import Dict, List, Optional, Tuple

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from urdf_tree import UnsupportedUrdf, UrdfTree, joint_values, parse_urdf, sample_ranges  # noqa: E402

GRAVITY = [0.0, 0.0, -9.81]
TOLERANCE = 1e-10
MAX_LINKS_ALL_SAMPLES = 40  # above this, samples >= 2 only carry the leaf links
ALL_LINK_SAMPLES = 2


def _pin():
    import pinocchio as pin  # imported lazily so --help works without it

    return pin


class PinRobot:
    """A Pinocchio model of one URDF plus the maps to and from kinserve's q."""

    def __init__(self, tree: UrdfTree):
        pin = _pin()
        self.pin = pin
        self.tree = tree
        try:
            # FIXED base (no root joint), no geometry, mimic tags ignored on purpose (see module doc).
            self.model = pin.buildModelFromUrdf(tree.path, mimic=False)
        except Exception as e:  # pinocchio raises ValueError/RuntimeError with a message
            raise UnsupportedUrdf(f"pinocchio cannot build the model: {e}") from e
        m = self.model
        m.gravity = pin.Motion(np.array(GRAVITY), np.zeros(3))
        self.data = m.createData()

        pin_joints = {m.names[j]: j for j in range(1, m.njoints)}
        expected = set(tree.actuated) | set(tree.mimic)
        if set(pin_joints) != expected:
            raise UnsupportedUrdf(
                "pinocchio's joints differ from the URDF's: only in pinocchio "
                f"{sorted(set(pin_joints) - expected)[:5]}, only in URDF {sorted(expected - set(pin_joints))[:5]}")
        self.joint_q: Dict[str, Tuple[int, int]] = {}  # name -> (idx_q, nq)
        self.joint_v: Dict[str, int] = {}
        for name, jid in pin_joints.items():
            jm = m.joints[jid]
            if jm.nv != 1 or jm.nq not in (1, 2):
                raise UnsupportedUrdf(f"joint {name!r} is {jm.shortname()} with nq={jm.nq}, nv={jm.nv}")
            is_cont = tree.joints[name].type == "continuous"
            if is_cont != (jm.nq == 2):
                raise UnsupportedUrdf(f"joint {name!r}: URDF type {tree.joints[name].type} but pinocchio "
                                      f"{jm.shortname()} with nq={jm.nq}")
            self.joint_q[name] = (jm.idx_q, jm.nq)
            self.joint_v[name] = jm.idx_v

        n = tree.dof
        k_of = {jn: k for k, jn in enumerate(tree.actuated)}
        P = np.zeros((m.nv, n))
        for jn, k in k_of.items():
            P[self.joint_v[jn], k] = 1.0
        for jn, (master, mult, _off) in tree.mimic.items():
            P[self.joint_v[jn], k_of[master]] += mult
        self.P = P

        self.frame_ids: Dict[str, int] = {}
        for link in tree.link_order:
            if not m.existFrame(link, pin.FrameType.BODY):
                raise UnsupportedUrdf(f"pinocchio has no BODY frame for link {link!r}")
            self.frame_ids[link] = m.getFrameId(link, pin.FrameType.BODY)

    def pin_q(self, q: np.ndarray) -> np.ndarray:
        vals = joint_values(self.tree, q)
        qp = np.zeros(self.model.nq)
        for name, (iq, nq) in self.joint_q.items():
            v = vals[name]
            if nq == 2:
                qp[iq], qp[iq + 1] = math.cos(v), math.sin(v)
            else:
                qp[iq] = v
        return qp

    def evaluate(self, q: np.ndarray, links: List[str]) -> dict:
        pin, m, d = self.pin, self.model, self.data
        qp = self.pin_q(q)
        pin.computeJointJacobians(m, d, qp)  # also runs forward kinematics
        pin.updateFramePlacements(m, d)
        frames = {}
        for link in links:
            fid = self.frame_ids[link]
            pose = d.oMf[fid].homogeneous.copy()
            jw = pin.getFrameJacobian(m, d, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
            jl = pin.getFrameJacobian(m, d, fid, pin.ReferenceFrame.LOCAL)
            frames[link] = {
                "pose": pose,
                "jacobian_base": swap_rows(jw) @ self.P,
                "jacobian_frame": swap_rows(jl) @ self.P,
            }
        tau = pin.computeGeneralizedGravity(m, d, qp)
        return {"frames": frames, "gravity_torque": self.P.T @ tau}

    def evaluate_motion(self, q: np.ndarray, qdot: np.ndarray, links: List[str], jdot_links: set) -> dict:
        """Per link: velocity_{base,frame} and drift_{base,frame} ([w; v], 6 each), and for the
        links in jdot_links jacobian_dot_{base,frame} (6 x n), at (q, qdot); base = LOCAL_WORLD_ALIGNED,
        frame = LOCAL (module doc). Pinocchio's joint velocities are v = P qdot, its joint
        accelerations P qddot = 0 (P is constant)."""
        pin, m, d = self.pin, self.model, self.data
        qp = self.pin_q(q)
        vp = self.P @ qdot
        lwa, local = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED, pin.ReferenceFrame.LOCAL
        pin.forwardKinematics(m, d, qp, vp, np.zeros(m.nv))
        pin.updateFramePlacements(m, d)
        out = {}
        for link in links:
            fid = self.frame_ids[link]
            out[link] = {
                "velocity_base": swap_rows(pin.getFrameVelocity(m, d, fid, lwa).vector),
                "velocity_frame": swap_rows(pin.getFrameVelocity(m, d, fid, local).vector),
                # J-dot q-dot: the classical acceleration of the origin in base axes; in frame axes the
                # derivative of the frame-axes twist, i.e. the spatial LOCAL acceleration.
                "drift_base": swap_rows(pin.getFrameClassicalAcceleration(m, d, fid, lwa).vector),
                "drift_frame": swap_rows(pin.getFrameAcceleration(m, d, fid, local).vector),
            }
        pin.computeJointJacobiansTimeVariation(m, d, qp, vp)
        pin.updateFramePlacements(m, d)
        for link in links:
            if link not in jdot_links:
                continue
            fid = self.frame_ids[link]
            out[link]["jacobian_dot_base"] = swap_rows(pin.getFrameJacobianTimeVariation(m, d, fid, lwa)) @ self.P
            out[link]["jacobian_dot_frame"] = swap_rows(pin.getFrameJacobianTimeVariation(m, d, fid, local)) @ self.P
        return out


def swap_rows(J: np.ndarray) -> np.ndarray:
    """Pinocchio [v; w] -> kinserve [w; v] (rows of a 6 x n matrix, or a 6-vector)."""
    if J.ndim == 1:
        return np.concatenate([J[3:6], J[0:3]])
    return np.vstack([J[3:6], J[0:3]])


def sample_configurations(tree: UrdfTree, samples: int, seed: int) -> List[np.ndarray]:
    rng = np.random.default_rng(seed)
    lo, hi = sample_ranges(tree)
    qs = [np.zeros(tree.dof)]
    for _ in range(1, samples):
        qs.append(rng.uniform(lo, hi))
    return qs


def sample_velocities(tree: UrdfTree, samples: int, seed: int) -> List[np.ndarray]:
    """qdot per sample, uniform in [-1, 1], from a generator of its own (seed + 1), so that adding
    it left the q samples (seed) as they were."""
    rng = np.random.default_rng(seed + 1)
    return [rng.uniform(-1.0, 1.0, tree.dof) for _ in range(samples)]


def jacobian_dot_links(tree: UrdfTree) -> set:
    """The links whose J-dot a fixture stores: the leaf links and a mid-chain link, the one halfway
    from the root to the deepest leaf (the first in depth-first order among the deepest)."""
    def chain(link: str) -> List[str]:
        path = [link]
        while tree.parent_joint[path[-1]] is not None:
            path.append(tree.joints[tree.parent_joint[path[-1]]].parent)
        return path[::-1]  # root first

    deepest = max((chain(l) for l in tree.leaf_links), key=len)  # max keeps the first of equals
    return set(tree.leaf_links) | {deepest[len(deepest) // 2]}


def frames_for_sample(tree: UrdfTree, index: int) -> List[str]:
    if len(tree.links) > MAX_LINKS_ALL_SAMPLES and index >= ALL_LINK_SAMPLES:
        return list(tree.leaf_links)
    return list(tree.link_order)


def build_fixture(urdf_arg: str, name: str, samples: int, seed: int) -> Tuple[dict, UrdfTree]:
    tree = parse_urdf(urdf_arg)
    if tree.dof == 0:
        raise UnsupportedUrdf("no actuated joint (nothing to compare)")
    robot = PinRobot(tree)
    out_samples = []
    qdots = sample_velocities(tree, samples, seed)
    jdot = jacobian_dot_links(tree)
    for i, q in enumerate(sample_configurations(tree, samples, seed)):
        links = frames_for_sample(tree, i)
        r = robot.evaluate(q, links)
        motion = robot.evaluate_motion(q, qdots[i], links, jdot)
        # the new fields go first, so the lines of the older fields stay as they were (a diff of pure additions)
        frames = {link: {**motion[link], **fr} for link, fr in r["frames"].items()}
        out_samples.append({"q": q, "qdot": qdots[i], "frames": frames, "gravity_torque": r["gravity_torque"]})
    fixture = {
        "robot": name,
        "urdf": urdf_arg,
        "pinocchio_version": _pin().__version__,
        "joint_names": list(tree.actuated),
        "gravity": GRAVITY,
        "tolerance": TOLERANCE,
        "samples": out_samples,
    }
    return fixture, tree


# --------------------------------------------------------------------------------------------
# JSON output: full double precision (repr round-trips), numeric rows kept on one line.


def _num(x) -> str:
    x = float(x)
    if not math.isfinite(x):
        raise ValueError(f"non-finite number {x} in fixture")
    if x == int(x) and abs(x) < 1e15:
        return repr(float(x))  # "1.0", "-0.0"
    return repr(x)


def _dump(obj, indent: int) -> str:
    pad = " " * indent
    if isinstance(obj, np.ndarray):
        obj = obj.tolist()
    if isinstance(obj, dict):
        if not obj:
            return "{}"
        items = [f'{pad} {json.dumps(k)}: {_dump(v, indent + 1)}' for k, v in obj.items()]
        return "{\n" + ",\n".join(items) + "\n" + pad + "}"
    if isinstance(obj, (list, tuple)):
        if all(isinstance(v, (int, float, np.floating, np.integer)) and not isinstance(v, bool) for v in obj):
            return "[" + ", ".join(_num(v) for v in obj) + "]"
        if all(isinstance(v, str) for v in obj):
            return json.dumps(list(obj))
        if all(isinstance(v, (list, np.ndarray)) for v in obj) and obj and all(
                all(isinstance(x, (int, float, np.floating)) for x in (v.tolist() if isinstance(v, np.ndarray) else v))
                for v in obj):
            # a matrix: one row per line
            rows = [_dump(v, indent + 1) for v in obj]
            return "[" + (",\n" + pad + " ").join(rows) + "]"
        items = [pad + " " + _dump(v, indent + 1) for v in obj]
        return "[\n" + ",\n".join(items) + "\n" + pad + "]"
    if isinstance(obj, (float, np.floating)):
        return _num(obj)
    return json.dumps(obj)


def write_fixture(fixture: dict, path: Path) -> None:
    text = _dump(fixture, 0) + "\n"
    json.loads(text)  # make sure it is valid JSON
    path.write_text(text)


# --------------------------------------------------------------------------------------------


def example_robot_data_urdfs() -> List[Path]:
    """Every *.urdf shipped by the example-robot-data package (sorted)."""
    from importlib import metadata

    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError:
        sys.exit("example-robot-data is not installed (pip install example-robot-data)")
    files = [Path(dist.locate_file(f)) for f in (dist.files or []) if str(f).endswith(".urdf")]
    files = [f.resolve() for f in files if "/robots/" in f.as_posix() and f.is_file()]
    if not files:
        # older releases shipped a python module that knows its model directory
        try:
            import example_robot_data  # type: ignore

            base = Path(example_robot_data.robots_loader.EXAMPLE_ROBOT_DATA_MODEL_DIR)
            files = list(base.rglob("*.urdf"))
        except Exception:
            pass
    if not files:
        sys.exit("found no URDF files in the example-robot-data package")
    return sorted(files)


def erd_names(paths: List[Path]) -> Dict[Path, str]:
    """Fixture name per URDF: the file stem, prefixed by its package if stems collide."""
    by_stem: Dict[str, List[Path]] = {}
    for p in paths:
        by_stem.setdefault(p.stem, []).append(p)
    names = {}
    for stem, ps in by_stem.items():
        for p in ps:
            if len(ps) == 1:
                names[p] = stem
            else:
                pkg = next((part for part in reversed(p.parts[:-1])
                            if part not in ("urdf", "robots")), "pkg")
                pkg = pkg[: -len("_description")] if pkg.endswith("_description") else pkg
                names[p] = f"{pkg}-{stem}"
    return names


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    src = ap.add_mutually_exclusive_group(required=True)
    src.add_argument("--urdf", action="append", help="URDF file (repeatable); the path is stored as given")
    src.add_argument("--example-robot-data", action="store_true",
                     help="use every suitable URDF shipped by the example-robot-data package")
    ap.add_argument("--out", required=True, help="output directory")
    ap.add_argument("--samples", type=int, default=12)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--name", help="fixture name (only with a single --urdf; default: file stem)")
    ap.add_argument("--allow-skip", action="store_true",
                    help="with --urdf: skip unsupported URDFs instead of failing")
    args = ap.parse_args(argv)
    if args.samples < 1:
        ap.error("--samples must be >= 1")
    if args.name and (not args.urdf or len(args.urdf) != 1):
        ap.error("--name needs exactly one --urdf")

    if args.example_robot_data:
        paths = example_robot_data_urdfs()
        names = erd_names(paths)
        jobs = [(str(p), names[p]) for p in paths]
    else:
        jobs = [(u, args.name or Path(u).stem) for u in args.urdf]
        stems = [n for _, n in jobs]
        dup = {n for n in stems if stems.count(n) > 1}
        if dup:
            ap.error(f"two URDFs would write the same fixture name: {sorted(dup)}")

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    pin = _pin()
    print(f"pinocchio {pin.__version__}, numpy {np.__version__}; {len(jobs)} URDF(s) -> {out}/"
          f" ({args.samples} samples, seed {args.seed})")
    t_all = time.perf_counter()
    written, skipped = [], []
    for urdf_arg, name in jobs:
        t0 = time.perf_counter()
        try:
            fixture, tree = build_fixture(urdf_arg, name, args.samples, args.seed)
        except UnsupportedUrdf as e:
            skipped.append({"robot": name, "urdf": urdf_arg, "reason": str(e)})
            print(f"  SKIP {name}: {e}")
            continue
        if tree.warnings:
            print(f"  note {name}: " + "; ".join(tree.warnings))
        path = out / f"{name}.json"
        write_fixture(fixture, path)
        info = {
            "robot": name, "dof": tree.dof, "links": len(tree.links), "leaf_links": len(tree.leaf_links),
            "mimic": len(tree.mimic), "continuous": sum(tree.joints[j].type == "continuous" for j in tree.actuated),
            "prismatic": sum(tree.joints[j].type == "prismatic" for j in tree.actuated),
            "bytes": path.stat().st_size, "seconds": round(time.perf_counter() - t0, 3),
        }
        written.append(info)
        print(f"  wrote {path}: dof {info['dof']}, links {info['links']}, mimic {info['mimic']}, "
              f"continuous {info['continuous']}, prismatic {info['prismatic']}, "
              f"{info['bytes'] / 1024:.0f} KiB, {info['seconds']:.2f} s")
    if args.example_robot_data or skipped:
        (out / "skipped.json").write_text(json.dumps(skipped, indent=1) + "\n")
    total = sum(w["bytes"] for w in written)
    print(f"{len(written)} fixture(s) written ({total / 1e6:.1f} MB), {len(skipped)} skipped, "
          f"{time.perf_counter() - t_all:.1f} s")
    if skipped:
        print("skipped:")
        for s in skipped:
            print(f"  {s['robot']} ({s['urdf']}): {s['reason']}")
    if args.urdf and skipped and not args.allow_skip:
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
