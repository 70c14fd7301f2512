#!/usr/bin/env python3
"""Builds the Pinocchio models of the benchmarked robots and saves them in Pinocchio's
binary format, so that the C++ baseline (bench.cpp) needs no URDF parser (no urdfdom
headers): it only calls `Model::loadFromBinary`.

Writes, into OUT_DIR (default target/pinocchio-bench):
  <label>.bin         pinocchio::Model (saveToBinary)
  models.tsv          label, file, tip frame, tip frame id, nq, nv, lower limits, upper limits
                      (comma-separated), one robot per line — read by bench.cpp
  check.tsv           label, q, tip pose (4x4 row-major), tip Jacobian (LOCAL_WORLD_ALIGNED,
                      6 x nv column-major, rows [v; w]), gravity torque, qdot, tip twist at
                      (q, qdot) (getFrameVelocity, LOCAL_WORLD_ALIGNED, [v; w]), tip dJ/dt at
                      (q, qdot) (getFrameJacobianTimeVariation, LOCAL_WORLD_ALIGNED, 6 x nv
                      column-major, rows [v; w]), the joint name of each q entry — computed
                      here in Python; bench.cpp recomputes them from the loaded binary model
                      and refuses to time a model that disagrees (> 1e-9), and benches/core.rs
                      checks kinserve against the `panda` and `ur5e` lines when run.sh sets
                      KINSERVE_PINOCCHIO_CHECK

Robots (same URDF and the same tip frame as kinserve's benches/core.rs):
  panda       robots/panda.urdf, mimic=True: 7 arm joints + panda_finger_joint1, with
              panda_finger_joint2 as Pinocchio's mimic joint -> nq = nv = 8, the same
              8 DOF that kinserve loads from this file. Tip panda_link8.
  panda_nomimic  robots/panda.urdf, mimic=False: panda_finger_joint2 is an independent
              joint (nq = nv = 9). The same bodies and the same physical work as `panda`;
              Pinocchio's mimic joint costs time, so this is a second (sometimes faster)
              Pinocchio baseline for the Panda FK / FK + Jacobian / gravity / batch rows.
  ur5e        robots/ur5e.urdf, 6 DOF. Tip tool0.
  panda_arm7  robots/panda.urdf with both finger joints locked at 0
              (pinocchio.buildReducedModel): the 7-DOF arm, tip panda_link8. Used for the
              6x7 Jacobian SVD and as a stricter (less work) Panda reference.

Usage: python gen_models.py [--robots DIR] [--out OUT_DIR]
"""

import argparse
import os

import numpy as np
import pinocchio as pin


def tip_frame_id(model, name):
    # The BODY frame Pinocchio makes for a link (a fixed joint also gets a frame of its
    # own name, which is not ambiguous here since links and joints are named apart).
    fid = model.getFrameId(name, pin.BODY)
    if fid >= model.nframes:
        raise SystemExit(f"frame {name} not found")
    return fid


def limits(model):
    lo = np.array(model.lowerPositionLimit, dtype=float)
    hi = np.array(model.upperPositionLimit, dtype=float)
    return lo, hi


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    here = os.path.dirname(os.path.abspath(__file__))
    root = os.path.normpath(os.path.join(here, "..", ".."))
    ap.add_argument("--robots", default=os.path.join(root, "robots"))
    ap.add_argument("--out", default=os.path.join(root, "target", "pinocchio-bench"))
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)

    panda_urdf = os.path.join(args.robots, "panda.urdf")
    ur5e_urdf = os.path.join(args.robots, "ur5e.urdf")

    models = []
    panda = pin.buildModelFromUrdf(panda_urdf, mimic=True)
    models.append(("panda", "panda.urdf", "panda_link8", panda))

    full = pin.buildModelFromUrdf(panda_urdf, mimic=False)
    models.append(("panda_nomimic", "panda.urdf (mimic=False)", "panda_link8", full))

    ur5e = pin.buildModelFromUrdf(ur5e_urdf)
    models.append(("ur5e", "ur5e.urdf", "tool0", ur5e))

    lock = [full.getJointId(n) for n in ("panda_finger_joint1", "panda_finger_joint2")]
    arm7 = pin.buildReducedModel(full, lock, pin.neutral(full))
    models.append(("panda_arm7", "panda.urdf (fingers locked at 0)", "panda_link8", arm7))

    lines = []
    checks = []
    rng = np.random.default_rng(7)
    rng_v = np.random.default_rng(8)  # qdot, apart so that q stays as it was
    for label, file, tip, model in models:
        path = os.path.join(args.out, f"{label}.bin")
        model.saveToBinary(path)
        fid = tip_frame_id(model, tip)
        lo, hi = limits(model)
        qc = rng.uniform(np.maximum(lo, -3.2), np.minimum(hi, 3.2))
        d = model.createData()
        J = pin.computeFrameJacobian(model, d, qc, fid, pin.LOCAL_WORLD_ALIGNED)
        pose = d.oMf[fid].homogeneous
        tau = pin.computeGeneralizedGravity(model, d, qc)
        vc = rng_v.uniform(-1.0, 1.0, model.nv)
        pin.forwardKinematics(model, d, qc, vc)
        twist = pin.getFrameVelocity(model, d, fid, pin.LOCAL_WORLD_ALIGNED).vector
        pin.computeJointJacobiansTimeVariation(model, d, qc, vc)
        dJ = pin.getFrameJacobianTimeVariation(model, d, fid, pin.LOCAL_WORLD_ALIGNED)
        # The joint of each q entry (nq = 1 each here; a mimic joint has none).
        qnames = [""] * model.nq
        for i in range(1, model.njoints):
            for k in range(model.joints[i].nq):
                qnames[model.joints[i].idx_q + k] = model.names[i]
        checks.append(
            "\t".join(
                [label]
                + [",".join(repr(float(x)) for x in v)
                   for v in (qc, pose.reshape(-1), J.reshape(-1, order="F"), tau, vc, twist,
                             dJ.reshape(-1, order="F"))]
                + [",".join(qnames)]
            )
        )
        lines.append(
            "\t".join(
                [
                    label,
                    file,
                    tip,
                    str(fid),
                    str(model.nq),
                    str(model.nv),
                    ",".join(repr(float(x)) for x in lo),
                    ",".join(repr(float(x)) for x in hi),
                ]
            )
        )
        print(f"{label}: nq={model.nq} nv={model.nv} joints={model.njoints - 1} "
              f"frames={model.nframes} tip={tip} (frame {fid}) -> {path}")
    with open(os.path.join(args.out, "models.tsv"), "w") as f:
        f.write("\n".join(lines) + "\n")
    with open(os.path.join(args.out, "check.tsv"), "w") as f:
        f.write("\n".join(checks) + "\n")


if __name__ == "__main__":
    main()
