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
* models with a ball or free joint are skipped (kinserve refuses them: nq ≠ nv), as are models
  without a hinge or slide joint; every skip is printed with its reason. A model kinserve refuses
  otherwise is a failure;
* joints are matched by name (kinserve names an unnamed joint `joint<id>`, an unnamed body
  `body<id>`, an unnamed site `site<id>`, MuJoCo's ids, and a site named like a body
  `<name>__site`). kinserve's q is MuJoCo's qpos − qpos0
  (qpos0 = the joint's `ref`); `count` configurations are drawn inside kinserve's limits (±π for
  an unlimited hinge, ±0.5 m for an unlimited slide);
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
    multi = (int(mujoco.mjtJoint.mjJNT_FREE), int(mujoco.mjtJoint.mjJNT_BALL))
    bad = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) or f"joint{j}"
           for j in range(m.njnt) if int(m.jnt_type[j]) in multi]
    if bad:
        return f"skip  {name}: ball/free joints ({', '.join(bad[:3])}{'…' if len(bad) > 3 else ''}): not supported", None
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
    jid = {(mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) or f"joint{j}"): j for j in range(m.njnt)}
    joints = desc["joints"]
    n = len(joints)
    ids = [jid[j["name"]] for j in joints]
    if sorted(ids) != list(range(m.njnt)):
        return f"FAIL  {name}: joints differ", f"{name}: kinserve joints {[j['name'] for j in joints]}"
    qs = np.empty((count, n))
    for i, j in enumerate(joints):
        hinge = int(m.jnt_type[ids[i]]) == int(mujoco.mjtJoint.mjJNT_HINGE)
        span = np.pi if hinge else 0.5
        lo = j["lower"] if j["lower"] is not None else -span
        hi = j["upper"] if j["upper"] is not None else span
        qs[:, i] = rng.uniform(lo, hi, count)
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
        qpos = m.qpos0.copy()
        for i, j in enumerate(ids):
            qpos[m.jnt_qposadr[j]] += qs[b, i]
        d.qpos[:] = qpos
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
            ref = np.vstack([jacr, jacp])[:, [m.jnt_dofadr[j] for j in ids]]
            ej = float(np.abs(jacs[f][b] - ref).max())
            if max(ep, er, ej) > max(e_pos, e_rot, e_jac):
                worst = f"{f} at q #{b}"
            e_pos, e_rot, e_jac = max(e_pos, ep), max(e_rot, er), max(e_jac, ej)
    line = (f"{'ok  ' if max(e_pos, e_rot, e_jac) <= tol else 'FAIL'}  {name}: {len(bodies)} bodies, "
            f"{len(sites)} sites, dof {n}, {count} q: max |Δp| {e_pos:.1e}, |ΔR| {e_rot:.1e}, |ΔJ| {e_jac:.1e}")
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
