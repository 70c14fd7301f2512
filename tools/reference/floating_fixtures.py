#!/usr/bin/env python3
"""Write Pinocchio reference fixtures for kinserve's floating bases (free-flyer roots).

Usage:
  python floating_fixtures.py --out tests/fixtures/pinocchio_floating [--samples 3] [--seed 11]
  python floating_fixtures.py --urdf PATH --name NAME --out DIR [...]

Default robots: example-robot-data's solo12, anymal (anymal_b_simple) and talos_reduced, each
loaded by Pinocchio with `pin.JointModelFreeFlyer()` as its root joint (`root_joint`) and by
kinserve with the load option `floating_base: true` (which adds the free-flyer `root_joint`
from a fixed frame `world` to the URDF's root link). The URDFs are copied beside the fixtures
(DIR/<name>.urdf; kinserve reads no meshes: they are only in <visual>/<collision>), so that
`cargo test` needs neither Python nor example-robot-data.

Each fixture has the fields of pinocchio_fixtures.py (robot, urdf, pinocchio_version,
joint_names, gravity, tolerance, samples[{q, qdot, frames{...}, gravity_torque}]) plus
"floating_base": true, all in kinserve's conventions (docs/conventions.md, "Floating bases,
ball and planar joints"):

  * q (nq = 7 + n): kinserve [x, y, z, qw, qx, qy, qz, joints...]; Pinocchio's free-flyer q is
    [x, y, z, qx, qy, qz, qw, ...] (quaternion w last), its continuous joints (cos, sin).
    joint_names are kinserve's q names: root_joint/x, /y, /z, /qw, /qx, /qy, /qz, then the joints.
  * velocity (nv = 6 + n): kinserve [vx, vy, vz, wx, wy, wz, joint rates...] with (vx, vy, vz) = ṗ,
    the base origin's velocity in WORLD axes, and ω in the BASE's axes (MuJoCo's free-joint qvel).
    Pinocchio's free-flyer velocity is the base's spatial velocity in its own frame (LOCAL):
    [Rᵀ ṗ; ω], R the base's rotation. So v_pin = T v_ours with
        T = [[Rᵀ, 0, 0], [0, I₃, 0], [0, 0, P]]      (P folds mimic joints, as in pinocchio_fixtures.py)
    and every column quantity maps by T:
        J_ours = swap(J_pin) @ T      (so J_ours[:, 0:3] = J_pin[:, 0:3] @ Rᵀ, J_ours[:, 3:6] = J_pin[:, 3:6])
        tau_ours = Tᵀ @ tau_pin       (so tau_ours[0:3] = R @ tau_pin[0:3]: the force in world axes)
    swap() turns Pinocchio's rows [v; ω] into kinserve's [ω; v].
  * J̇: T depends on q: Ṫ's base block is d(Rᵀ)/dt = −[ω]× Rᵀ (Ṙ = R[ω]×), so
        Jdot_ours = swap(Jdot_pin) @ T + swap(J_pin) @ Ṫ.
  * drift J̇ q̇ at kinserve's q̈ = 0 (p̈ = 0, ω̇ = 0): Pinocchio's acceleration is then not 0 but
    a_pin = Ṫ v_ours = [−ω × (Rᵀ ṗ); 0; 0]; drift_base = getFrameClassicalAcceleration(LWA) and
    drift_frame = getFrameAcceleration(LOCAL) after forwardKinematics(q, v_pin, a_pin).
  * twists: getFrameVelocity (LWA / LOCAL) at v_pin, rows swapped.
  * gravity torque: computeGeneralizedGravity, all nv entries (the base's 6 included), mapped by Tᵀ.
  * frames: the root link (the base) and up to --leaves leaf links spread over the tree; J̇ for all.
"""

from __future__ import annotations

import argparse
import math
import shutil
import sys
from pathlib import Path
from typing import Dict, List, Optional, Tuple

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from pinocchio_fixtures import GRAVITY, TOLERANCE, _pin, swap_rows, write_fixture  # noqa: E402
from urdf_tree import UnsupportedUrdf, UrdfTree, joint_values, parse_urdf, sample_ranges  # noqa: E402

ROBOTS = {
    "solo12": "solo_description/robots/solo12.urdf",
    "anymal": "anymal_b_simple_description/robots/anymal.urdf",
    "talos_reduced": "talos_data/robots/talos_reduced.urdf",
}
FF_NAMES = ["root_joint/" + c for c in ("x", "y", "z", "qw", "qx", "qy", "qz")]


def erd_robots_dir() -> Path:
    from importlib import metadata

    dist = metadata.distribution("example-robot-data")
    for f in dist.files or []:
        if str(f).endswith("solo12.urdf"):
            p = Path(dist.locate_file(f)).resolve()
            return p.parents[2]  # .../robots
    sys.exit("example-robot-data has no solo12.urdf")


def skew(w: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


class FloatingPinRobot:
    """Pinocchio model with a free-flyer root, and the maps between kinserve's q / v and its own."""

    def __init__(self, tree: UrdfTree):
        pin = _pin()
        self.pin, self.tree = pin, tree
        self.model = pin.buildModelFromUrdf(tree.path, pin.JointModelFreeFlyer(), mimic=False)
        m = self.model
        m.gravity = pin.Motion(np.array(GRAVITY), np.zeros(3))
        self.data = m.createData()
        if m.names[1] != "root_joint" or m.joints[1].shortname() != "JointModelFreeFlyer":
            raise UnsupportedUrdf(f"joint 1 is {m.names[1]} ({m.joints[1].shortname()})")
        pin_joints = {m.names[j]: j for j in range(2, m.njoints)}
        expected = set(tree.actuated) | set(tree.mimic)
        if set(pin_joints) != expected:
            raise UnsupportedUrdf("pinocchio's joints differ from the URDF's")
        self.joint_q: Dict[str, Tuple[int, int]] = {}
        self.joint_v: Dict[str, int] = {}
        for name, jid in pin_joints.items():
            jm = m.joints[jid]
            if jm.nv != 1 or jm.nq not in (1, 2):
                raise UnsupportedUrdf(f"joint {name!r} is {jm.shortname()}")
            self.joint_q[name] = (jm.idx_q, jm.nq)
            self.joint_v[name] = jm.idx_v
        n = tree.dof
        k_of = {jn: k for k, jn in enumerate(tree.actuated)}
        P = np.zeros((m.nv - 6, n))
        for jn, k in k_of.items():
            P[self.joint_v[jn] - 6, k] = 1.0
        for jn, (master, mult, _off) in tree.mimic.items():
            P[self.joint_v[jn] - 6, k_of[master]] += mult
        self.P = P
        self.nv = 6 + n
        self.frame_ids = {}
        for link in tree.link_order:
            self.frame_ids[link] = m.getFrameId(link, pin.FrameType.BODY)

    def pin_q(self, q: np.ndarray) -> np.ndarray:
        """kinserve q (7 + n) -> Pinocchio q."""
        qp = np.zeros(self.model.nq)
        qp[0:3] = q[0:3]
        qp[3:7] = [q[4], q[5], q[6], q[3]]  # [qx, qy, qz, qw]
        vals = joint_values(self.tree, q[7:])
        for name, (iq, nq) in self.joint_q.items():
            v = vals[name]
            if nq == 2:
                qp[iq], qp[iq + 1] = math.cos(v), math.sin(v)
            else:
                qp[iq] = v
        return qp

    def maps(self, q: np.ndarray, v: Optional[np.ndarray]):
        """T (v_pin = T v_ours) and, with v, Ṫ."""
        w, x, y, z = q[3:7]
        R = self.pin.Quaternion(w, x, y, z).normalized().toRotationMatrix()
        T = np.zeros((self.model.nv, self.nv))
        T[0:3, 0:3] = R.T
        T[3:6, 3:6] = np.eye(3)
        T[6:, 6:] = self.P
        if v is None:
            return T, None
        Td = np.zeros_like(T)
        Td[0:3, 0:3] = -skew(v[3:6]) @ R.T
        return T, Td

    def evaluate(self, q: np.ndarray, qdot: np.ndarray, links: List[str]) -> dict:
        pin, m, d = self.pin, self.model, self.data
        lwa, local = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED, pin.ReferenceFrame.LOCAL
        qp = self.pin_q(q)
        T, Td = self.maps(q, qdot)
        vp = T @ qdot
        ap = Td @ qdot
        pin.computeJointJacobians(m, d, qp)
        pin.updateFramePlacements(m, d)
        frames = {}
        for link in links:
            fid = self.frame_ids[link]
            jw = swap_rows(pin.getFrameJacobian(m, d, fid, lwa))
            jl = swap_rows(pin.getFrameJacobian(m, d, fid, local))
            frames[link] = {
                "pose": d.oMf[fid].homogeneous.copy(),
                "jacobian_base": jw @ T,
                "jacobian_frame": jl @ T,
                "_jw": jw, "_jl": jl,
            }
        tau = T.T @ pin.computeGeneralizedGravity(m, d, qp)
        pin.forwardKinematics(m, d, qp, vp, ap)
        pin.updateFramePlacements(m, d)
        for link in links:
            fid = self.frame_ids[link]
            frames[link].update({
                "velocity_base": swap_rows(pin.getFrameVelocity(m, d, fid, lwa).vector),
                "velocity_frame": swap_rows(pin.getFrameVelocity(m, d, fid, local).vector),
                "drift_base": swap_rows(pin.getFrameClassicalAcceleration(m, d, fid, lwa).vector),
                "drift_frame": swap_rows(pin.getFrameAcceleration(m, d, fid, local).vector),
            })
        pin.computeJointJacobiansTimeVariation(m, d, qp, vp)
        pin.updateFramePlacements(m, d)
        out = {}
        for link in links:
            fid = self.frame_ids[link]
            f = frames[link]
            jdw = swap_rows(pin.getFrameJacobianTimeVariation(m, d, fid, lwa)) @ T + f["_jw"] @ Td
            jdl = swap_rows(pin.getFrameJacobianTimeVariation(m, d, fid, local)) @ T + f["_jl"] @ Td
            # self-check: the drift from the accelerations is J̇ q̇
            for jd, key in ((jdw, "drift_base"), (jdl, "drift_frame")):
                err = np.abs(jd @ qdot - f[key]).max()
                if err > 1e-10 * max(1.0, np.abs(f[key]).max()):
                    raise RuntimeError(f"{link}: J̇ q̇ differs from the {key} by {err:.2e}")
            out[link] = {
                "velocity_base": f["velocity_base"], "velocity_frame": f["velocity_frame"],
                "jacobian_dot_base": jdw, "jacobian_dot_frame": jdl,
                "drift_base": f["drift_base"], "drift_frame": f["drift_frame"],
                "pose": f["pose"], "jacobian_base": f["jacobian_base"],
                "jacobian_frame": f["jacobian_frame"],
            }
        return {"frames": out, "gravity_torque": tau}


def spread(items: List[str], k: int) -> List[str]:
    if len(items) <= k:
        return list(items)
    idx = sorted({round(i * (len(items) - 1) / (k - 1)) for i in range(k)})
    return [items[i] for i in idx]


def samples(tree: UrdfTree, count: int, seed: int) -> List[Tuple[np.ndarray, np.ndarray]]:
    rng = np.random.default_rng(seed)
    lo, hi = sample_ranges(tree)
    out = []
    for i in range(count):
        joints = np.zeros(tree.dof) if i == 0 else rng.uniform(lo, hi)
        p = rng.uniform(-1.0, 1.0, 3)
        quat = rng.normal(size=4)
        quat /= np.linalg.norm(quat)
        if quat[0] < 0:
            quat = -quat
        q = np.concatenate([p, quat, joints])
        qdot = rng.uniform(-1.0, 1.0, 6 + tree.dof)
        out.append((q, qdot))
    return out


def build(urdf: Path, name: str, stored_urdf: str, count: int, seed: int, leaves: int) -> dict:
    tree = parse_urdf(str(urdf))
    robot = FloatingPinRobot(tree)
    links = [tree.root] + spread(list(tree.leaf_links), leaves)
    out = []
    for q, qdot in samples(tree, count, seed):
        r = robot.evaluate(q, qdot, links)
        out.append({"q": q, "qdot": qdot, "frames": r["frames"], "gravity_torque": r["gravity_torque"]})
    return {
        "robot": name,
        "urdf": stored_urdf,
        "floating_base": True,
        "pinocchio_version": _pin().__version__,
        "joint_names": FF_NAMES + list(tree.actuated),
        "gravity": GRAVITY,
        "tolerance": TOLERANCE,
        "samples": out,
    }


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", required=True)
    ap.add_argument("--urdf", help="one URDF instead of the default robots (with --name)")
    ap.add_argument("--name")
    ap.add_argument("--samples", type=int, default=3)
    ap.add_argument("--seed", type=int, default=11)
    ap.add_argument("--leaves", type=int, default=4, help="leaf links per robot (spread over the tree)")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.urdf:
        jobs = [(args.name or Path(args.urdf).stem, Path(args.urdf))]
    else:
        base = erd_robots_dir()
        jobs = [(n, base / rel) for n, rel in ROBOTS.items()]
    for name, src in jobs:
        dst = out / f"{name}.urdf"
        shutil.copyfile(src, dst)
        # the path stored is relative to the repository root (the fixtures' convention)
        stored = str(dst) if dst.is_absolute() else dst.as_posix()
        fx = build(dst, name, stored, args.samples, args.seed, args.leaves)
        path = out / f"{name}.json"
        write_fixture(fx, path)
        print(f"wrote {path}: nq {len(fx['joint_names'])}, frames {len(fx['samples'][0]['frames'])}, "
              f"{path.stat().st_size / 1024:.0f} KiB (URDF {dst.stat().st_size / 1024:.0f} KiB)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
