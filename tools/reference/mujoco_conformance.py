#!/usr/bin/env python3
"""kinserve's MJCF reader against MuJoCo itself: FK and Jacobians of every body and site.

Usage:
  python mujoco_conformance.py [--server PATH] [--count 10] [--seed 5] [--tol 1e-9] [MODEL.xml ...]

  PATH: the kinserve binary; default $KINSERVE_BIN, else target/release/kinserve (relative to the
  repo root). Python packages: tools/reference/requirements-mujoco.txt (mujoco, and gymnasium and
  dm-control for the MJCF files their wheels ship; installed with --no-deps: only their files are
  read, neither is imported). conformance.sh runs it in target/conformance/mujoco-venv.

The models: without MODEL arguments, every MJCF file that gymnasium (envs/mujoco/assets) and
dm_control (suite/, third_party/kinova/, mujoco/testing/assets/) ship, plus the repo's own
robots/*.mjcf. MuJoCo Menagerie is not used: its PyPI package (mujoco-menagerie) downloads the
models from GitHub at run time.

For each model:
* MuJoCo loads it (`MjModel.from_xml_path`; a model MuJoCo cannot load, e.g. for a missing mesh,
  is skipped with MuJoCo's message) and writes it back flattened (`mj_saveLastXML`: includes
  inlined, defaults kept) into a temporary file; that text is what kinserve gets
  (`POST /v1/robots` with `mjcf`). mj_saveLastXML rounds numbers to 6 digits (a normalised
  quat differs from the original by ~1e-7), so the reference is MuJoCo's model compiled from
  that flattened text (links to the original directory's entries beside it resolve meshes);
* models without joints are skipped; every skip is printed with its reason. A model kinserve
  refuses is a failure;
* joints are matched by name (kinserve names an unnamed joint `joint<id>`, an unnamed body
  `body<id>`, an unnamed site `site<id>`, MuJoCo's ids, and a site named like a body
  `<name>__site`), coordinates by kinserve's `q_names` / `v_names`. For a hinge or slide joint
  kinserve's q is MuJoCo's qpos − qpos0 (qpos0 = the joint's `ref`), drawn inside kinserve's
  limits (±π for an unlimited hinge, ±0.5 m for an unlimited slide); for a ball or free joint it
  is MuJoCo's qpos itself (a free joint's world position, qpos0's plus N(0, 0.3²) m, and a
  uniformly random unit quaternion w x y z; a ball's random unit quaternion), and the Jacobian's
  columns are MuJoCo's qvel (a free joint's linear velocity in world axes, angular in body
  axes; a ball's angular velocity in body axes);
* MuJoCo: `mj_kinematics` + `mj_comPos`; kinserve: one batched FK of every body and site, and
  one batched Jacobian (`reference: "base"`) per body and site;
* compared: positions data.xpos / data.site_xpos, rotations data.xmat / data.site_xmat against
  the FK poses; `mj_jacBody` / `mj_jacSite` (jacp, jacr: world axes, the point = the body's
  origin / the site) against kinserve's Jacobian rows [ω; v] = [jacr; jacp], MuJoCo's dof
  columns put in kinserve's q order. All to `tol` (absolute).

Output: one line per model (bodies, sites, dof, max FK and Jacobian errors), one per skip; exit 1
when any model disagrees or fails, 2 when the server cannot be started.
"""

from __future__ import annotations

import argparse
import os
import sys
import sysconfig
import tempfile
from pathlib import Path
from typing import Any, List, Optional, Tuple

import mujoco
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from rtb_conformance import ROOT, ServerFailed, call, kinserve_server  # noqa: E402


def default_models() -> List[Path]:
    site = Path(sysconfig.get_paths()["purelib"])
    out: List[Path] = []
    for sub in ["gymnasium/envs/mujoco/assets", "dm_control/suite", "dm_control/third_party/kinova",
                "dm_control/mujoco/testing/assets"]:
        out += sorted((site / sub).glob("*.xml"))
    out += sorted((ROOT / "robots").glob("*.mjcf"))
    return out


def label(path: Path) -> str:
    parts = path.parts
    for key in ("assets", "suite", "kinova", "robots"):
        if key in parts:
            i = parts.index(key)
            return "/".join(parts[i - 1 if key == "assets" else i:])
    return path.name


def check_model(base: str, path: Path, idx: int, count: int, rng: np.random.Generator,
                tol: float) -> Tuple[str, Optional[str]]:
    """(line to print, failure or None)."""
    name = label(path)
    try:
        m = mujoco.MjModel.from_xml_path(str(path))
    except Exception as e:
        return f"skip  {name}: MuJoCo cannot load it ({str(e).splitlines()[0][:120]})", None
    if m.njnt == 0:
        return f"skip  {name}: no joints", None
    with tempfile.TemporaryDirectory() as tmp:
        # The flattened text rounds numbers (6 digits), so MuJoCo's reference is the model
        # compiled from that same text; beside it, links to the original directory's entries
        # let the meshes and assets it names resolve.
        for entry in path.parent.iterdir():
            os.symlink(entry, Path(tmp) / entry.name)
        flat = Path(tmp) / "kinserve_flat.xml"
        mujoco.mj_saveLastXML(str(flat), m)
        text = flat.read_text()
        try:
            m = mujoco.MjModel.from_xml_path(str(flat))
        except Exception as e:
            return f"FAIL  {name}: MuJoCo cannot load its own flattened XML ({str(e).splitlines()[0][:120]})", name
    robot = f"mj{idx}"
    try:
        desc = call(base, "POST", "/v1/robots", {"name": robot, "mjcf": text})
    except RuntimeError as e:
        return f"FAIL  {name}: kinserve refused it: {e}", f"{name}: refused: {e}"
    try:
        return compare(base, robot, name, m, desc, count, rng, tol)
    finally:
        call(base, "DELETE", f"/v1/robots/{robot}")


def compare(base: str, robot: str, name: str, m: Any, desc: dict, count: int,
            rng: np.random.Generator, tol: float) -> Tuple[str, Optional[str]]:
    """kinserve's q and Jacobian columns are named coordinates (`q_names`, `v_names`): a hinge or
    slide joint `j` is one (q = qpos − qpos0), a ball `j/qw … j/qz` (q = its qpos, the quaternion)
    with velocity `j/wx … j/wz` (body axes, MuJoCo's qvel), a free joint `j/x … j/qz` (q = its qpos:
    the world position and quaternion) with velocity `j/x j/y j/z` (world axes) and `j/wx … j/wz`
    (body axes), as MuJoCo's qvel."""
    FREE, BALL = int(mujoco.mjtJoint.mjJNT_FREE), int(mujoco.mjtJoint.mjJNT_BALL)
    HINGE = int(mujoco.mjtJoint.mjJNT_HINGE)
    jid = {(mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) or f"joint{j}"): j for j in range(m.njnt)}
    free_q = {"x": 0, "y": 1, "z": 2, "qw": 3, "qx": 4, "qy": 5, "qz": 6}
    free_v = {"x": 0, "y": 1, "z": 2, "wx": 3, "wy": 4, "wz": 5}
    ball_q = {"qw": 0, "qx": 1, "qy": 2, "qz": 3}
    ball_v = {"wx": 0, "wy": 1, "wz": 2}

    def coordinate(cname: str, velocity: bool) -> Tuple[int, int, bool]:
        """(joint id, its qpos / qvel address, is an angle-free absolute coordinate)."""
        joint, _, part = cname.rpartition("/")
        if joint in jid and int(m.jnt_type[jid[joint]]) in (FREE, BALL):
            j = jid[joint]
            table = ({FREE: free_v, BALL: ball_v} if velocity else {FREE: free_q, BALL: ball_q})[int(m.jnt_type[j])]
            adr = m.jnt_dofadr[j] if velocity else m.jnt_qposadr[j]
            return j, int(adr) + table[part], True
        j = jid[cname]
        return j, int(m.jnt_dofadr[j] if velocity else m.jnt_qposadr[j]), False

    q_names = desc.get("q_names") or [j["name"] for j in desc["joints"]]
    v_names = desc.get("v_names") or q_names
    try:
        qmap = [coordinate(c, False) for c in q_names]
        vmap = [coordinate(c, True) for c in v_names]
    except KeyError as e:
        return f"FAIL  {name}: joints differ", f"{name}: kinserve coordinate {e} is not MuJoCo's"
    if sorted({j for j, _, _ in qmap}) != list(range(m.njnt)) or len(vmap) != m.nv:
        return f"FAIL  {name}: joints differ", f"{name}: kinserve q {q_names}"
    limits = {j["name"]: (j["lower"], j["upper"]) for j in desc["joints"]}
    qs = np.empty((count, len(qmap)))
    qpos_all = np.empty((count, m.nq))
    for b in range(count):
        qpos = m.qpos0.copy()
        for j in range(m.njnt):
            t, adr = int(m.jnt_type[j]), int(m.jnt_qposadr[j])
            if t == FREE:
                qpos[adr:adr + 3] += rng.normal(size=3) * 0.3
                u = rng.normal(size=4)
                qpos[adr + 3:adr + 7] = u / np.linalg.norm(u)
            elif t == BALL:
                u = rng.normal(size=4)
                qpos[adr:adr + 4] = u / np.linalg.norm(u)
            else:
                jn = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) or f"joint{j}"
                span = np.pi if t == HINGE else 0.5
                lo, hi = limits.get(jn, (None, None))
                lo = lo if lo is not None else -span
                hi = hi if hi is not None else span
                qpos[adr] = m.qpos0[adr] + rng.uniform(lo, hi)
        qpos_all[b] = qpos
        for i, (_, adr, absolute) in enumerate(qmap):
            qs[b, i] = qpos[adr] if absolute else qpos[adr] - m.qpos0[adr]
    columns = [adr for _, adr, _ in vmap]
    bodies = [(mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b) or f"body{b}") for b in range(1, m.nbody)]
    sites = [(mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_SITE, s) or f"site{s}") for s in range(m.nsite)]
    sites = [f"{s}__site" if s in bodies else s for s in sites]  # kinserve's name of a site named like a body
    frames = bodies + sites
    fk = call(base, "POST", f"/v1/robots/{robot}/fk", {"q": qs.tolist(), "frames": frames})
    poses = np.array(fk["poses"])  # (B, K, 4, 4)
    jacs = {f: np.array(call(base, "POST", f"/v1/robots/{robot}/jacobian",
                             {"q": qs.tolist(), "frame": f, "reference": "base"})["jacobians"])
            for f in frames}
    d = mujoco.MjData(m)
    e_pos = e_rot = e_jac = 0.0
    worst = ""
    for b in range(count):
        d.qpos[:] = qpos_all[b]
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        for k, f in enumerate(frames):
            if k < len(bodies):
                bid = k + 1
                p, r = d.xpos[bid], d.xmat[bid].reshape(3, 3)
                jacp, jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
                mujoco.mj_jacBody(m, d, jacp, jacr, bid)
            else:
                sid = k - len(bodies)
                p, r = d.site_xpos[sid], d.site_xmat[sid].reshape(3, 3)
                jacp, jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
                mujoco.mj_jacSite(m, d, jacp, jacr, sid)
            T = poses[b, k]
            ep = float(np.abs(T[:3, 3] - p).max())
            er = float(np.abs(T[:3, :3] - r).max())
            ref = np.vstack([jacr, jacp])[:, columns]
            ej = float(np.abs(jacs[f][b] - ref).max())
            if max(ep, er, ej) > max(e_pos, e_rot, e_jac):
                worst = f"{f} at q #{b}"
            e_pos, e_rot, e_jac = max(e_pos, ep), max(e_rot, er), max(e_jac, ej)
    multi = sum(int(m.jnt_type[j]) in (FREE, BALL) for j in range(m.njnt))
    kinds = f", {multi} ball/free" if multi else ""
    line = (f"{'ok  ' if max(e_pos, e_rot, e_jac) <= tol else 'FAIL'}  {name}: {len(bodies)} bodies, "
            f"{len(sites)} sites, nq {m.nq}, nv {m.nv}{kinds}, {count} q: max |Δp| {e_pos:.1e}, "
            f"|ΔR| {e_rot:.1e}, |ΔJ| {e_jac:.1e}")
    failure = None if max(e_pos, e_rot, e_jac) <= tol else f"{name}: worst {worst}"
    return line, failure


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--server", default=os.environ.get("KINSERVE_BIN") or "target/release/kinserve")
    ap.add_argument("--count", type=int, default=10)
    ap.add_argument("--seed", type=int, default=5)
    ap.add_argument("--tol", type=float, default=1e-9)
    ap.add_argument("models", nargs="*", type=Path)
    args = ap.parse_args(argv)
    server_path = Path(args.server)
    if not server_path.is_absolute():
        server_path = ROOT / server_path
    if not server_path.is_file():
        print(f"no kinserve binary at {server_path} (cargo build --release, or set KINSERVE_BIN)", file=sys.stderr)
        return 2
    models = args.models or default_models()
    failures: List[str] = []
    compared = skipped = 0
    extra = ("--max-model-bytes", str(16 << 20), "--max-body-bytes", str(32 << 20))
    try:
        with kinserve_server(server_path, extra) as base:
            rng = np.random.default_rng(args.seed)
            for i, path in enumerate(models):
                try:
                    line, failure = check_model(base, path, i, args.count, rng, args.tol)
                except Exception as e:  # one model's error does not hide the others
                    line, failure = f"FAIL  {label(path)}: {type(e).__name__}: {e}", f"{label(path)}: {e}"
                print(line, flush=True)
                if line.startswith("skip"):
                    skipped += 1
                else:
                    compared += 1
                if failure:
                    failures.append(failure)
    except ServerFailed as e:
        print(e, file=sys.stderr)
        return 2
    print(f"MuJoCo {mujoco.__version__}: {compared} models compared, {skipped} skipped, "
          f"{len(failures)} failed (tolerance {args.tol:g})")
    for f in failures:
        print("  " + f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
