#!/usr/bin/env python3
"""Sanity checks of Pinocchio fixtures (see pinocchio_fixtures.py).

Usage:
  python selfcheck.py                    # build fixtures of testdata/*.urdf in a temp dir and check them
  python selfcheck.py FIXTURE.json ...   # check existing fixtures (their "urdf" is resolved from the
                                         # current directory, or from --root)

For every sample of every fixture it checks, against an independent numpy forward kinematics of
the URDF (urdf_tree.py, no pinocchio):
  * joint_names is kinserve's q order (depth-first, children in document order), shapes are right,
    sample 0 is q = 0;
  * pose               == FK(q)                                   (tolerance 1e-9)
  * jacobian_base      == central finite differences of FK: rows [w; v], w from dR R^T, v = dp
                          (mimic joints move with multiplier * q_master + offset)   (tol 1e-6)
  * jacobian_frame     == blockdiag(R^T, R^T) jacobian_base       (tolerance 1e-9)
  * gravity_torque     == d/dq of the potential energy -sum m g.c(q) (finite differences, tol 1e-6)
and, for a sample with a qdot (fixtures older than it have none; those checks are then skipped):
  * qdot has n values in [-1, 1];
  * velocity_base/frame == jacobian_base/frame @ qdot                (tolerance 1e-9)
  * jacobian_dot_base/frame (where stored) == the central difference along qdot of the Jacobians
                          J_base, blockdiag(R^T, R^T) J_base, each itself central differences of FK:
                          (J(q + h qdot) - J(q - h qdot)) / 2h, h = 1e-4   (tol 1e-6)
  * drift_base/frame   == jacobian_dot @ qdot where J-dot is stored (tolerance 1e-9), and of every
                          link == that finite-difference J-dot @ qdot            (tol 1e-6)
and, where pinocchio's own mimic support (buildModelFromUrdf(path, mimic=True)) can load the URDF,
that our folded columns and torques, and the velocities and drifts, equal pinocchio's native mimic
result (tolerance 1e-10). (Not J-dot: pinocchio 4.1.0's J-dot with native mimic joints disagrees with
finite differences; see check_native_mimic.)
Exit status 0 when every check passes.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
from pathlib import Path
from typing import Dict, List, Optional

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from urdf_tree import UrdfTree, forward_kinematics, joint_values, parse_urdf, rpy_matrix, sample_ranges  # noqa: E402

H = 1e-6
H_DOT = 1e-4  # steps of the nested differences for J-dot (inner and outer): roundoff ~ eps / H_DOT^2
TOL_EXACT = 1e-9
TOL_FD = 1e-6


MOTION_FIELDS = ("velocity_base", "velocity_frame", "jacobian_dot_base", "jacobian_dot_frame",
                 "drift_base", "drift_frame")


def skew_to_vec(S: np.ndarray) -> np.ndarray:
    return 0.5 * np.array([S[2, 1] - S[1, 2], S[0, 2] - S[2, 0], S[1, 0] - S[0, 1]])


def fk_steps(tree: UrdfTree, q: np.ndarray, step: float):
    """FK at q + step e_k and q - step e_k for every k."""
    n = tree.dof
    Tp, Tm = [], []
    for k in range(n):
        dq = np.zeros(n)
        dq[k] = step
        Tp.append(forward_kinematics(tree, q + dq))
        Tm.append(forward_kinematics(tree, q - dq))
    return Tp, Tm


def fd_jacobian(R: np.ndarray, Tp, Tm, link: str, step: float) -> np.ndarray:
    """Central differences of FK (from fk_steps): rows [w; v], w from dR R^T, v = dp (base axes)."""
    n = len(Tp)
    J = np.zeros((6, n))
    for k in range(n):
        dR = (Tp[k][link][:3, :3] - Tm[k][link][:3, :3]) / (2 * step)
        J[:3, k] = skew_to_vec(dR @ R.T)
        J[3:, k] = (Tp[k][link][:3, 3] - Tm[k][link][:3, 3]) / (2 * step)
    return J


def blockdiag_rt(R: np.ndarray) -> np.ndarray:
    B = np.zeros((6, 6))
    B[:3, :3] = R.T
    B[3:, 3:] = R.T
    return B


def fd_jacobian_dot(tree: UrdfTree, q: np.ndarray, qdot: np.ndarray, links) -> Dict[str, tuple]:
    """Per link (J-dot base, J-dot frame): central differences along qdot of the finite-difference
    Jacobians J_base and blockdiag(R^T, R^T) J_base."""
    J = {link: [] for link in links}
    for sign in (1.0, -1.0):
        qs = q + sign * H_DOT * qdot
        T = forward_kinematics(tree, qs)
        Tp, Tm = fk_steps(tree, qs, H_DOT)
        for link in links:
            R = T[link][:3, :3]
            Jb = fd_jacobian(R, Tp, Tm, link, H_DOT)
            J[link].append((Jb, blockdiag_rt(R) @ Jb))
    return {link: tuple((plus - minus) / (2 * H_DOT) for plus, minus in zip(*J[link])) for link in links}


def scaled_err(a: np.ndarray, ref: np.ndarray) -> float:
    return float(np.abs(a - ref).max(initial=0.0)) / max(1.0, float(np.abs(ref).max(initial=0.0)))


def potential(tree: UrdfTree, T: Dict[str, np.ndarray], g: np.ndarray) -> float:
    V = 0.0
    for link, inert in tree.inertials.items():
        c = T[link][:3, :3] @ inert.xyz + T[link][:3, 3]
        V -= inert.mass * float(g @ c)
    return V


class Result:
    def __init__(self, name: str):
        self.name = name
        self.maxerr: Dict[str, float] = {}
        self.failures: List[str] = []
        self.notes: List[str] = []

    def record(self, check: str, err: float, tol: float, where: str):
        self.maxerr[check] = max(self.maxerr.get(check, 0.0), err)
        if not err <= tol:  # also catches NaN
            if len(self.failures) < 20:
                self.failures.append(f"{check}: error {err:.3g} > {tol:g} at {where}")

    def fail(self, msg: str):
        self.failures.append(msg)


def check_fixture(fx: dict, urdf_path: str, native: bool = True) -> Result:
    res = Result(fx.get("robot", "?"))
    tree = parse_urdf(urdf_path)
    n = tree.dof
    if fx["joint_names"] != tree.actuated:
        res.fail(f"joint_names {fx['joint_names']} != depth-first order {tree.actuated}")
        return res
    g = np.array(fx["gravity"], dtype=float)
    lo, hi = sample_ranges(tree)
    samples = fx["samples"]
    if not samples or any(v != 0.0 for v in samples[0]["q"]):
        res.fail("sample 0 is not the zero configuration")
    link_set = set(tree.links)
    for si, s in enumerate(samples):
        q = np.array(s["q"], dtype=float)
        if q.shape != (n,):
            res.fail(f"sample {si}: q has {q.shape}, expected ({n},)")
            continue
        if si > 0 and (np.any(q < lo - 1e-12) or np.any(q > hi + 1e-12)):
            res.fail(f"sample {si}: q outside the sampling ranges")
        T0 = forward_kinematics(tree, q)
        Tp, Tm = fk_steps(tree, q, H)
        qdot = s.get("qdot")
        if qdot is not None:
            qdot = np.array(qdot, dtype=float)
            if qdot.shape != (n,) or np.any(np.abs(qdot) > 1.0):
                res.fail(f"sample {si}: qdot has shape {qdot.shape} (expected ({n},)) or values outside [-1, 1]")
                qdot = None
        jdot_fd = (fd_jacobian_dot(tree, q, qdot, [l for l in s["frames"] if l in link_set])
                   if qdot is not None else {})
        for link, fr in s["frames"].items():
            where = f"sample {si} link {link}"
            if link not in link_set:
                res.fail(f"{where}: not a URDF link")
                continue
            pose = np.array(fr["pose"], dtype=float)
            Jb = np.array(fr["jacobian_base"], dtype=float).reshape(6, n)
            Jf = np.array(fr["jacobian_frame"], dtype=float).reshape(6, n)
            res.record("pose_vs_fk", float(np.abs(pose - T0[link]).max()), TOL_EXACT, where)
            R = pose[:3, :3]
            Jfd = fd_jacobian(R, Tp, Tm, link, H)
            scale = max(1.0, float(np.abs(Jb).max(initial=0.0)))
            res.record("jacobian_base_vs_fd", float(np.abs(Jb - Jfd).max(initial=0.0)) / scale, TOL_FD, where)
            B = blockdiag_rt(R)
            res.record("jacobian_frame_vs_rotated_base", float(np.abs(Jf - B @ Jb).max(initial=0.0)), TOL_EXACT, where)
            if qdot is None:
                if any(k in fr for k in MOTION_FIELDS):
                    res.fail(f"{where}: velocities or J-dot but the sample has no qdot")
                continue
            missing = [k for k in ("velocity_base", "velocity_frame", "drift_base", "drift_frame") if k not in fr]
            if missing or (("jacobian_dot_base" in fr) != ("jacobian_dot_frame" in fr)):
                res.fail(f"{where}: motion fields missing ({missing}, or one J-dot without the other)")
                continue
            for ref, Jr, fd_dot in (("base", Jb, jdot_fd[link][0]), ("frame", Jf, jdot_fd[link][1])):
                vel = np.array(fr[f"velocity_{ref}"], dtype=float)
                drift = np.array(fr[f"drift_{ref}"], dtype=float)
                if vel.shape != (6,) or drift.shape != (6,):
                    res.fail(f"{where}: velocity_{ref} or drift_{ref} is not 6 values")
                    continue
                res.record("velocity_vs_jacobian_qdot", scaled_err(vel, Jr @ qdot), TOL_EXACT, where)
                res.record("drift_vs_fd", scaled_err(drift, fd_dot @ qdot), TOL_FD, where)
                if f"jacobian_dot_{ref}" in fr:
                    Jd = np.array(fr[f"jacobian_dot_{ref}"], dtype=float).reshape(6, n)
                    res.record("jacobian_dot_vs_fd", scaled_err(Jd, fd_dot), TOL_FD, where)
                    res.record("drift_vs_jacobian_dot_qdot", scaled_err(drift, Jd @ qdot), TOL_EXACT, where)
        tau = np.array(s["gravity_torque"], dtype=float)
        tau_fd = np.array([(potential(tree, Tp[k], g) - potential(tree, Tm[k], g)) / (2 * H) for k in range(n)])
        scale = max(1.0, float(np.abs(tau).max(initial=0.0)))
        res.record("gravity_torque_vs_fd", float(np.abs(tau - tau_fd).max(initial=0.0)) / scale, TOL_FD, f"sample {si}")
    if native and tree.mimic:
        check_native_mimic(fx, tree, res)
    return res


def check_native_mimic(fx: dict, tree: UrdfTree, res: Result) -> None:
    """Compare with pinocchio's own mimic joints (JointModelMimic: nq = nv = 0, folded into the primary)."""
    try:
        import pinocchio as pin
    except ImportError:
        res.notes.append("pinocchio not importable: native mimic comparison skipped")
        return
    try:
        m = pin.buildModelFromUrdf(tree.path, mimic=True)
    except Exception as e:
        res.notes.append(f"pinocchio mimic=True cannot load it ({e}): native mimic comparison skipped")
        return
    m.gravity = pin.Motion(np.array(fx["gravity"], dtype=float), np.zeros(3))
    d = m.createData()
    k_of = {jn: k for k, jn in enumerate(tree.actuated)}
    if m.nv != tree.dof:
        res.fail(f"native mimic model has nv={m.nv}, expected {tree.dof}")
        return
    perm = np.zeros((m.nv, tree.dof))  # pinocchio v index -> our column
    for j in range(1, m.njoints):
        jm = m.joints[j]
        if jm.nv == 0:
            continue
        perm[jm.idx_v, k_of[m.names[j]]] = 1.0
    for si, s in enumerate(fx["samples"]):
        q = np.array(s["q"], dtype=float)
        vals = joint_values(tree, q)
        qp = np.zeros(m.nq)
        for j in range(1, m.njoints):
            jm = m.joints[j]
            if jm.nq == 0:
                continue
            v = vals[m.names[j]]
            if jm.nq == 2:
                qp[jm.idx_q], qp[jm.idx_q + 1] = math.cos(v), math.sin(v)
            else:
                qp[jm.idx_q] = v
        pin.computeJointJacobians(m, d, qp)
        pin.updateFramePlacements(m, d)
        for link, fr in s["frames"].items():
            fid = m.getFrameId(link, pin.FrameType.BODY)
            J = pin.getFrameJacobian(m, d, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
            J = np.vstack([J[3:], J[:3]]) @ perm
            where = f"sample {si} link {link}"
            res.record("native_mimic_pose", float(np.abs(d.oMf[fid].homogeneous - np.array(fr["pose"])).max()),
                       1e-10, where)
            res.record("native_mimic_jacobian", float(np.abs(J - np.array(fr["jacobian_base"])).max(initial=0.0)),
                       1e-10, where)
        tau = perm.T @ pin.computeGeneralizedGravity(m, d, qp)
        res.record("native_mimic_gravity", float(np.abs(tau - np.array(s["gravity_torque"])).max(initial=0.0)),
                   1e-10, f"sample {si}")
        if "qdot" not in s:
            continue
        v = perm @ np.array(s["qdot"], dtype=float)
        lwa, local = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED, pin.ReferenceFrame.LOCAL
        pin.forwardKinematics(m, d, qp, v, np.zeros(m.nv))
        pin.updateFramePlacements(m, d)
        # Velocities and drifts only: J-dot with pinocchio 4.1.0's JointModelMimic
        # (computeJointJacobiansTimeVariation + getFrameJacobianTimeVariation) is not a reference,
        # it disagrees with finite differences of its own Jacobian (panda_rightfinger, LOCAL: 1.4 in
        # the master's column, and on dual_arm in both references); the fixtures' J-dot, made with
        # mimic=False, agrees with them (jacobian_dot_vs_fd above).
        for link, fr in s["frames"].items():
            fid = m.getFrameId(link, pin.FrameType.BODY)
            native = {
                "velocity_base": pin.getFrameVelocity(m, d, fid, lwa).vector,
                "velocity_frame": pin.getFrameVelocity(m, d, fid, local).vector,
                "drift_base": pin.getFrameClassicalAcceleration(m, d, fid, lwa).vector,
                "drift_frame": pin.getFrameAcceleration(m, d, fid, local).vector,
            }
            for key, theirs in native.items():
                if key in fr:
                    theirs = np.concatenate([theirs[3:], theirs[:3]])  # [v; w] -> [w; v]
                    res.record("native_mimic_motion", scaled_err(np.array(fr[key], dtype=float), theirs),
                               1e-10, f"sample {si} link {link} {key}")


def report(res: Result) -> bool:
    ok = not res.failures
    errs = ", ".join(f"{k} {v:.1e}" for k, v in res.maxerr.items())
    print(f"{'ok  ' if ok else 'FAIL'} {res.name}: {errs}")
    for note in res.notes:
        print(f"     note: {note}")
    for f in res.failures:
        print(f"     {f}")
    return ok


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("fixtures", nargs="*", help="fixture JSON files (default: build and check testdata/*.urdf)")
    ap.add_argument("--root", default=".", help="directory that relative 'urdf' paths are resolved from")
    ap.add_argument("--no-native", action="store_true", help="skip the comparison with pinocchio mimic=True")
    args = ap.parse_args(argv)

    all_ok = True
    if not args.fixtures:
        import pinocchio_fixtures as pf

        with tempfile.TemporaryDirectory() as tmp:
            for urdf in sorted((HERE / "testdata").glob("*.urdf")):
                fx, _ = pf.build_fixture(str(urdf), urdf.stem, 12, 7)
                path = Path(tmp) / f"{urdf.stem}.json"
                pf.write_fixture(fx, path)
                fx = json.loads(path.read_text())  # check what was written, not the in-memory arrays
                all_ok &= report(check_fixture(fx, str(urdf), native=not args.no_native))
    for f in args.fixtures:
        fx = json.loads(Path(f).read_text())
        if not isinstance(fx, dict) or "samples" not in fx:
            print(f"     (not a fixture, ignored: {f})")
            continue
        urdf = Path(fx["urdf"])
        if not urdf.is_absolute():
            urdf = Path(args.root) / urdf
        all_ok &= report(check_fixture(fx, str(urdf), native=not args.no_native))
    print("selfcheck: all checks passed" if all_ok else "selfcheck: FAILED")
    return 0 if all_ok else 1


if __name__ == "__main__":
    sys.exit(main())
