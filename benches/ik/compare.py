"""kinserve's position IK against the CPU IK solvers on PyPI, same targets, same seeds,
same run, one thread each; every answer re-checked by Pinocchio (benches/ik/run.sh).

Per robot: COUNT joint vectors uniform inside the URDF limits (numpy seed 1) give the
targets (Pinocchio FK of the tip frame); COUNT more (seed 2) are the seeds, the same for
every solver. Each solver solves every target; each answer is checked by Pinocchio FK
(position error <= 1e-6 m, rotation angle |log3(R_target^T R(q))| <= 1e-6 rad) and the
URDF limits. A claimed success that fails the check is a false success.

Solvers that cannot be imported are SKIPPED with the reason; pin is required.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import platform
import subprocess
import sys
import time
import traceback
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Dict, List, Optional, Tuple

import numpy as np
import pinocchio as pin

POS_TOL = 1e-6  # m
ROT_TOL = 1e-6  # rad
TARGET_SEED = 1
SEED_SEED = 2
OUT_DIR = Path("/tmp")  # where the generated files go (--out)
FRAMES = {"panda": "panda_hand_tcp", "ur5e": "tool0", "iiwa14": "iiwa_link_ee"}

# Solver settings (README "Solvers").
RTB_KW = dict(ilimit=30, slimit=100, tol=1e-12, k=0.1, method="chan", joint_limits=True)
# RTB's tol bounds E = 1/2 |e|^2 (e = position and angle-axis errors): 1e-12 lets |e|
# reach 1.41e-6; 5e-13 is |e| <= 1e-6, both errors within the check.
RTB_TOL_MATCHED = 5e-13
OPTIK_TOL_F = 1e-10  # the setting
# f <= tol_f of OptIK's objective (squared error) with both errors within 1e-6 needs
# a much smaller tol_f; 1e-10 answers with errors up to ~1e-5 (README).
OPTIK_TOL_F_MATCHED = 5e-13  # |log6| <= 7.1e-7
KLAMPT_TOL = 1e-5  # the setting
KLAMPT_TOL_MATCHED = 5e-7  # as TRAC-IK's eps: within 1e-6 even if per component
KLAMPT_ITERS = 100
KLAMPT_ATTEMPTS = 40  # the seed, then 39 random restarts (kinserve's max_attempts)
TRACIK_TIMEOUT = 0.005  # s, TRAC-IK's default
TRACIK_EPS = 5e-7  # per twist component: |e| <= sqrt(3)*eps < 1e-6


# ---------------------------------------------------------------- the robot


@dataclass
class Robot:
    name: str
    path: Path
    tip: str
    root: str
    joints: List[str]  # actuated (non-fixed, non-mimic) joints: kinserve's q
    lower: np.ndarray
    upper: np.ndarray
    child: Dict[str, str]  # joint -> child link
    mimic: Dict[str, Tuple[str, float, float]]  # joint -> (joint, multiplier, offset)
    chain: List[int] = field(default_factory=list)  # indices into joints, root -> tip
    model: Any = None
    data: Any = None
    fid: int = 0
    pin_idx: Dict[str, int] = field(default_factory=dict)

    @property
    def n(self) -> int:
        return len(self.joints)


def load_robot(root_dir: Path, name: str) -> Robot:
    path = root_dir / "robots" / f"{name}.urdf"
    tree = ET.parse(path).getroot()
    joints, lower, upper, child, mimic, parent_of = [], [], [], {}, {}, {}
    children = set()
    links = [l.get("name") for l in tree.findall("link")]
    for j in tree.findall("joint"):
        jn, jt = j.get("name"), j.get("type")
        c = j.find("child").get("link")
        p = j.find("parent").get("link")
        children.add(c)
        child[jn] = c
        parent_of[c] = (p, jn)
        if jt == "fixed":
            continue
        m = j.find("mimic")
        if m is not None:
            mimic[jn] = (m.get("joint"), float(m.get("multiplier", 1)), float(m.get("offset", 0)))
            continue
        lim = j.find("limit")
        if jt == "continuous" or lim is None:
            lo, hi = -math.inf, math.inf
        else:
            lo, hi = float(lim.get("lower", 0)), float(lim.get("upper", 0))
        joints.append(jn)
        lower.append(lo)
        upper.append(hi)
    roots = [l for l in links if l not in children]
    assert len(roots) == 1, roots
    tip = FRAMES.get(name) or ""
    r = Robot(name, path, tip, roots[0], joints, np.array(lower), np.array(upper), child, mimic)
    # The chain of actuated joints from the root to the tip.
    chain, link = [], tip
    while link in parent_of:
        link, jn = parent_of[link]
        if jn in joints:
            chain.append(joints.index(jn))
    r.chain = chain[::-1]
    r.model = pin.buildModelFromUrdf(str(path))
    r.data = r.model.createData()
    r.fid = r.model.getFrameId(tip)
    assert r.fid < r.model.nframes, tip
    for jid in range(1, r.model.njoints):
        assert r.model.joints[jid].nq == 1, "a joint with nq != 1"
        r.pin_idx[r.model.names[jid]] = r.model.joints[jid].idx_q
    return r


def pin_q(r: Robot, q: np.ndarray) -> np.ndarray:
    """Pinocchio's q for kinserve's q (mimic joints from their leaders)."""
    out = np.zeros(r.model.nq)
    for k, jn in enumerate(r.joints):
        out[r.pin_idx[jn]] = q[k]
    for jn, (lead, mul, off) in r.mimic.items():
        out[r.pin_idx[jn]] = mul * q[r.joints.index(lead)] + off
    return out


def fk(r: Robot, q: np.ndarray) -> np.ndarray:
    pin.framesForwardKinematics(r.model, r.data, pin_q(r, q))
    return r.data.oMf[r.fid].homogeneous.copy()


def check(r: Robot, target: np.ndarray, q: np.ndarray, cols: List[int]) -> Tuple[bool, float, float, bool]:
    """(ok, position error, rotation angle, inside limits) of q against target; only
    the joints in cols (those the solver returned) are checked against the limits."""
    if not np.all(np.isfinite(q)):
        return False, math.inf, math.inf, False
    T = fk(r, q)
    ep = float(np.linalg.norm(target[:3, 3] - T[:3, 3]))
    eo = float(np.linalg.norm(pin.log3(target[:3, :3].T @ T[:3, :3])))
    inside = bool(np.all(q[cols] >= r.lower[cols]) and np.all(q[cols] <= r.upper[cols]))
    return (ep <= POS_TOL and eo <= ROT_TOL and inside), ep, eo, inside


def draw(r: Robot, count: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    lo = np.where(np.isfinite(r.lower), r.lower, -math.pi)
    hi = np.where(np.isfinite(r.upper), r.upper, math.pi)
    return lo + rng.random((count, r.n)) * (hi - lo)


# ---------------------------------------------------------------- results


@dataclass
class Run:
    solver: str
    note: str = ""
    q: Optional[np.ndarray] = None  # (B, n), kinserve's joint order; NaN = no answer
    claimed: Optional[np.ndarray] = None  # (B,) bool
    ns: Optional[np.ndarray] = None  # per solve; None when batched
    wall_ns: Optional[int] = None  # batched: one call for all targets
    skipped: Optional[str] = None
    same_as_inprocess: Optional[int] = None
    floor_us: Optional[float] = None  # median µs with the answer as the seed
    # false successes outside the limits: [by at most 1e-9, by more]
    limit_fs: List[int] = field(default_factory=lambda: [0, 0])
    error_fs: Dict[str, int] = field(default_factory=lambda: {"position": 0, "rotation": 0, "both": 0})
    # filled by verify()
    ok: Optional[np.ndarray] = None
    false_success: List[int] = field(default_factory=list)
    fs_detail: List[str] = field(default_factory=list)
    valid_unclaimed: int = 0


def verify(r: Robot, targets: np.ndarray, run: Run, cols: List[int]) -> None:
    b = len(targets)
    run.ok = np.zeros(b, bool)
    for i in range(b):
        if not run.claimed[i]:
            if not np.any(np.isnan(run.q[i])) and check(r, targets[i], run.q[i], cols)[0]:
                run.valid_unclaimed += 1
            continue
        ok, ep, eo, inside = check(r, targets[i], run.q[i], cols)
        run.ok[i] = ok
        if not ok:
            run.false_success.append(i)
            if not inside:
                q = run.q[i]
                out = float(np.max(np.maximum(r.lower - q, q - r.upper)[cols]))
                run.limit_fs[0 if out <= 1e-9 else 1] += 1
            elif ep > POS_TOL and eo <= ROT_TOL:
                run.error_fs["position"] += 1
            elif eo > ROT_TOL and ep <= POS_TOL:
                run.error_fs["rotation"] += 1
            else:
                run.error_fs["both"] += 1
            if len(run.fs_detail) < 5:
                where = ""
                if not inside:
                    q = run.q[i]
                    out = np.maximum(r.lower - q, q - r.upper)
                    k = max(cols, key=lambda c: out[c])
                    where = f" ({r.joints[k]} = {float(q[k])!r}, limits [{float(r.lower[k])!r}, {float(r.upper[k])!r}], out by {out[k]:.3g})"
                run.fs_detail.append(
                    f"target {i}: position error {ep:.3g} m, rotation {eo:.3g} rad, inside limits {inside}{where}"
                )


def stats_us(run: Run, b: int) -> Dict[str, Optional[float]]:
    if run.ns is not None:
        us = run.ns.astype(np.float64) / 1e3
        return {
            "mean": float(us.mean()),
            "median": float(np.median(us)),
            "p99": float(np.percentile(us, 99)),
            "max": float(us.max()),
        }
    if run.wall_ns is not None:
        return {"mean": run.wall_ns / 1e3 / b, "median": None, "p99": None, "max": None}
    return {"mean": None, "median": None, "p99": None, "max": None}


# ---------------------------------------------------------------- solvers


def timed_loop(
    b: int, warmup: int, solve: Callable[[int], Tuple[Optional[np.ndarray], bool]], progress: str
) -> Tuple[List[Optional[np.ndarray]], np.ndarray, np.ndarray]:
    for i in range(min(warmup, b)):
        solve(i)
    qs: List[Optional[np.ndarray]] = []
    claimed = np.zeros(b, bool)
    ns = np.zeros(b, np.int64)
    t_all = time.perf_counter()
    clock = time.perf_counter_ns
    for i in range(b):
        t = clock()
        q, ok = solve(i)
        ns[i] = clock() - t
        qs.append(q)
        claimed[i] = ok
    print(f"   {progress}: {b} solves in {time.perf_counter() - t_all:.1f} s", flush=True)
    return qs, claimed, ns


def full_q(r: Robot, seeds: np.ndarray, qs: List[Optional[np.ndarray]]) -> np.ndarray:
    """Chain-joint answers into kinserve's q: the other joints keep the seed's value
    (they do not move the tip); no answer = NaN."""
    out = seeds.copy()
    for i, q in enumerate(qs):
        if q is None:
            out[i, :] = np.nan
        else:
            out[i, r.chain] = q
    return out


@contextlib.contextmanager
def quiet_stdout():
    """Silences a native library's prints on fd 1 (pytracik, Klampt)."""
    sys.stdout.flush()
    saved = os.dup(1)
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)
    try:
        yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)
        os.close(devnull)


def sanity(r: Robot, name: str, their_fk: Callable[[np.ndarray], np.ndarray], q: np.ndarray) -> None:
    """The solver's own FK of q's chain joints must match Pinocchio's (same model)."""
    want = fk(r, q)
    got = np.asarray(their_fk(q[r.chain]), dtype=float)
    d = float(np.abs(got - want).max())
    if d > 1e-9:
        raise RuntimeError(f"{name}'s FK differs from Pinocchio's by {d:.3g} (model loaded differently)")


def run_rtb(r: Robot, targets, seeds, warmup, tol: float = RTB_KW["tol"]) -> Run:
    import roboticstoolbox as rtb
    from roboticstoolbox.models.URDF.URDFRobot import URDF_read

    links, name, _ = URDF_read(str(r.path))
    robot = rtb.Robot(links, name=name)
    # The ETS from the base to the tip, built once (Robot.ik_LM(end=...) builds it on
    # every call: the same C++ solver, slower).
    ets = robot.ets(end=r.tip)
    assert ets.n == len(r.chain), (ets.n, len(r.chain))
    sanity(r, "RTB", lambda q: ets.eval(q), targets_q0(r))
    chain_seeds = np.ascontiguousarray(seeds[:, r.chain])
    kw = {**RTB_KW, "tol": tol}

    def solve(i):
        sol = ets.ik_LM(targets[i], q0=chain_seeds[i], **kw)
        return np.asarray(sol.q, float), bool(sol.success)

    qs, claimed, ns = timed_loop(len(targets), warmup, solve, f"rtb tol {tol:g}")
    return Run(
        f"RTB ik_LM tol {tol:g}",
        note=f"roboticstoolbox-python {rtb.__version__}: ETS.ik_LM chan k=0.1 tol={tol:g} ilimit=30 slimit=100 joint_limits",
        q=full_q(r, seeds, qs),
        claimed=claimed,
        ns=ns,
    )


def folded_urdf(r: Robot) -> Path:
    """The root-to-tip chain of r as a URDF whose fixed joints are folded into the
    next moving joint's origin (and the trailing ones into one fixed joint)."""
    tree = ET.parse(r.path).getroot()
    by_child = {j.find("child").get("link"): j for j in tree.findall("joint")}
    path, link = [], r.tip
    while link in by_child:
        j = by_child[link]
        path.append(j)
        link = j.find("parent").get("link")
    path.reverse()

    def origin(j) -> pin.SE3:
        o = j.find("origin")
        xyz = [float(v) for v in (o.get("xyz", "0 0 0") if o is not None else "0 0 0").split()]
        rpy = [float(v) for v in (o.get("rpy", "0 0 0") if o is not None else "0 0 0").split()]
        return pin.SE3(pin.rpy.rpyToMatrix(*rpy), np.array(xyz))

    out = ET.Element("robot", name=f"{r.name}_folded")
    ET.SubElement(out, "link", name=r.root)
    acc, parent = pin.SE3.Identity(), r.root
    for j in path:
        acc = acc * origin(j)
        if j.get("type") == "fixed":
            continue
        nj = ET.SubElement(out, "joint", name=j.get("name"), type=j.get("type"))
        ET.SubElement(nj, "parent", link=parent)
        child = j.find("child").get("link")
        ET.SubElement(nj, "child", link=child)
        rpy = pin.rpy.matrixToRpy(acc.rotation)
        ET.SubElement(nj, "origin", xyz=" ".join(repr(float(v)) for v in acc.translation), rpy=" ".join(repr(float(v)) for v in rpy))
        for tag in ("axis", "limit"):
            if j.find(tag) is not None:
                nj.append(j.find(tag))
        ET.SubElement(out, "link", name=child)
        acc, parent = pin.SE3.Identity(), child
    if parent != r.tip:
        nj = ET.SubElement(out, "joint", name="folded_tip_joint", type="fixed")
        ET.SubElement(nj, "parent", link=parent)
        ET.SubElement(nj, "child", link=r.tip)
        rpy = pin.rpy.matrixToRpy(acc.rotation)
        ET.SubElement(nj, "origin", xyz=" ".join(repr(float(v)) for v in acc.translation), rpy=" ".join(repr(float(v)) for v in rpy))
        ET.SubElement(out, "link", name=r.tip)
    dest = OUT_DIR / f"{r.name}-folded.urdf"
    ET.ElementTree(out).write(dest)
    return dest


def run_optik(r: Robot, targets, seeds, warmup, tol_f: float = OPTIK_TOL_F) -> Run:
    import optik
    from importlib.metadata import version

    # OptIK 0.5.0 folds a chain's fixed joints into the next joint as D*C*B instead of
    # B*C*D (crates/optik/src/kinematics.rs), wrong whenever the transforms do not
    # commute (UR5e's DH helper joints: its FK is off by centimetres). It gets the
    # same chain with the fixed joints folded in the right order beforehand; the FK
    # check below holds it to Pinocchio's within 1e-9.
    folded = folded_urdf(r)
    robot = optik.Robot.from_urdf_file(str(folded), r.root, r.tip)
    robot.set_parallelism(1)
    assert robot.num_positions() == len(r.chain)
    sanity(r, "OptIK", lambda q: np.array(robot.fk(q)), targets_q0(r))
    cfg = optik.SolverConfig(tol_f=tol_f)
    chain_seeds = [list(s) for s in seeds[:, r.chain]]
    tl = [t.tolist() for t in targets]

    def solve(i):
        res = robot.ik(cfg, tl[i], chain_seeds[i])
        if res is None:
            return None, False
        return np.asarray(res[0], float), True

    qs, claimed, ns = timed_loop(len(targets), warmup, solve, f"optik tol_f {tol_f:g}")
    return Run(
        f"OptIK tol_f {tol_f:g}",
        note=f"optik-py {version('optik-py')}: tol_f={tol_f:g}, speed mode, max_time 0.1 s (default), parallelism 1",
        q=full_q(r, seeds, qs),
        claimed=claimed,
        ns=ns,
    )


def run_klampt(r: Robot, targets, seeds, warmup, tol: float = KLAMPT_TOL) -> Run:
    import klampt
    from klampt import IKSolver, WorldModel
    from klampt.model import ik

    world = WorldModel()
    with quiet_stdout():
        if world.loadElement(str(r.path)) < 0:
            raise RuntimeError("WorldModel.loadElement failed")
    robot = world.robot(0)
    idx = [robot.link(r.child[r.joints[k]]).getIndex() for k in r.chain]
    link = robot.link(r.tip)
    nl = robot.numLinks()
    base = [0.0] * nl  # Klampt's virtual floating base stays at the identity

    def config(qc):
        c = list(base)
        for k, v in zip(idx, qc):
            c[k] = float(v)
        return c

    def klampt_fk(qc):
        robot.setConfig(config(qc))
        R, t = link.getTransform()
        T = np.eye(4)
        T[:3, :3] = np.array(R).reshape(3, 3).T  # so3 is column-major
        T[:3, 3] = t
        return T

    sanity(r, "Klampt", klampt_fk, targets_q0(r))
    chain_seeds = seeds[:, r.chain]
    solvers = []
    # One objective per target, made before timing (the solver object is reused).
    objs = []
    for T in targets:
        Rcm = T[:3, :3].T.reshape(-1).tolist()
        objs.append((Rcm, T[:3, 3].tolist()))
    s = IKSolver(robot)
    s.setMaxIters(KLAMPT_ITERS)
    s.setTolerance(tol)
    s.setActiveDofs(idx)

    def solve(i):
        Rcm, t = objs[i]
        s.clear()
        s.add(ik.objective(link, R=Rcm, t=t))
        s.setMaxIters(KLAMPT_ITERS)
        s.setTolerance(tol)
        s.setActiveDofs(idx)
        robot.setConfig(config(chain_seeds[i]))
        ok = s.solve()
        a = 1
        while not ok and a < KLAMPT_ATTEMPTS:
            s.sampleInitial()
            ok = s.solve()
            a += 1
        c = robot.getConfig()
        return np.array([c[k] for k in idx]), bool(ok)

    qs, claimed, ns = timed_loop(len(targets), warmup, solve, f"klampt tol {tol:g}")
    return Run(
        f"Klampt tol {tol:g}",
        note=f"klampt {klampt.__version__}: IKSolver tol={tol:g}, {KLAMPT_ITERS} iterations, the seed then up to {KLAMPT_ATTEMPTS - 1} sampleInitial() restarts",
        q=full_q(r, seeds, qs),
        claimed=claimed,
        ns=ns,
    )


def run_tracik(r: Robot, targets, seeds, warmup) -> Run:
    import pytracik
    from importlib.metadata import version

    with quiet_stdout():
        t = pytracik.TRAC_IK(r.root, r.tip, r.path.read_text(), TRACIK_TIMEOUT, TRACIK_EPS, pytracik.Speed)
    lo = [float(r.lower[k]) for k in r.chain]
    hi = [float(r.upper[k]) for k in r.chain]
    # pytracik reads some URDFs' limits wrong (Panda's as 0): set the URDF's.
    pytracik.set_joint_limits(t, lo, hi)
    got = (list(pytracik.get_joint_lower_bounds(t)), list(pytracik.get_joint_upper_bounds(t)))
    if not (np.allclose(got[0], lo) and np.allclose(got[1], hi)):
        raise RuntimeError(f"set_joint_limits did not take: {got}")
    assert pytracik.get_num_joints(t) == len(r.chain)

    def tracik_fk(qc):
        v = np.asarray(pytracik.fk(t, np.asarray(qc, float)), float)
        if v.shape == (4, 4):
            return v
        T = np.eye(4)  # [x y z qx qy qz qw]
        T[:3, 3] = v[:3]
        T[:3, :3] = pin.Quaternion(v[6], v[3], v[4], v[5]).toRotationMatrix()
        return T

    try:
        sanity(r, "TRAC-IK", tracik_fk, targets_q0(r))
    except Exception as e:  # the solve is what is compared; FK is only a check
        print(f"   note: TRAC-IK fk check not done ({e})")
    chain_seeds = np.ascontiguousarray(seeds[:, r.chain])
    poses = []
    for T in targets:
        qt = pin.Quaternion(T[:3, :3])  # x y z w
        poses.append((*T[:3, 3].tolist(), qt.x, qt.y, qt.z, qt.w))

    def solve(i):
        res = pytracik.ik(t, chain_seeds[i], *poses[i])
        if res[0] < 0:
            return None, False
        return np.asarray(res[1:], float), True

    qs, claimed, ns = timed_loop(len(targets), warmup, solve, "tracik")
    return Run(
        "TRAC-IK",
        note=f"pytracik {version('pytracik')}: Speed, eps={TRACIK_EPS:g}, timeout 5 ms, URDF limits set; its two threads share one core",
        q=full_q(r, seeds, qs),
        claimed=claimed,
        ns=ns,
    )


_Q0: Dict[str, np.ndarray] = {}


def targets_q0(r: Robot) -> np.ndarray:
    return _Q0[r.name]


def run_inprocess(args, r: Robot, targets, seeds, work: Path, tag: str = "") -> Run:
    inp = work / f"{r.name}-targets{tag}.json"
    out = work / f"{r.name}-inprocess{tag}.json"
    inp.write_text(
        json.dumps(
            {
                "frame": r.tip,
                "joints": r.joints,
                "targets": [t.reshape(-1).tolist() for t in targets],
                "seeds": seeds.tolist(),
                "rng_seed": 0,
                "warmup": args.warmup,
            }
        )
    )
    cmd = (args.ik_bench.split() if args.ik_bench else ["cargo", "run", "-q", "--release", "--example", "ik_bench", "--"]) + [
        r.name,
        str(inp),
        str(out),
    ]
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, cwd=args.root)
    res = json.loads(out.read_text())
    assert res["joints"] == r.joints
    print(f"   kinserve in process: {len(targets)} solves in {time.perf_counter() - t0:.1f} s (with loading)", flush=True)
    run = Run(
        "kinserve in-process",
        note="examples/ik_bench.rs: one algo::ik::IkSolver, default options, one thread",
        q=np.array(res["q"], float),
        claimed=np.array(res["converged"], bool),
        ns=np.array(res["ns"], np.int64),
    )
    run.iterations = np.array(res["iterations"])  # type: ignore[attr-defined]
    run.attempts = np.array(res["attempts"])  # type: ignore[attr-defined]
    return run


def kinserve_order(client, r: Robot) -> List[int]:
    names = [j.name for j in client.robot(r.name).joints]
    assert sorted(names) == sorted(r.joints), (names, r.joints)
    return [names.index(j) for j in r.joints]  # server column of each of our joints


def run_grpc_each(args, r: Robot, targets, seeds, warmup) -> Run:
    from kinserve import GrpcClient

    c = GrpcClient(args.grpc)
    order = kinserve_order(c, r)
    inv = np.argsort(order)
    srv_seeds = np.zeros_like(seeds)
    srv_seeds[:, order] = seeds

    def solve(i):
        res = c.ik(r.name, targets[i], frame=r.tip, seeds=srv_seeds[i])
        return np.asarray(res.q, float)[order], bool(res.converged)

    qs, claimed, ns = timed_loop(len(targets), warmup, solve, "grpc one per call")
    del inv
    c.close()
    return Run(
        "kinserve gRPC, 1 target/call",
        note="Python GrpcClient.ik, one target per call, server --threads 1",
        q=np.array(qs, float),
        claimed=claimed,
        ns=ns,
    )


def run_batched(args, r: Robot, targets, seeds, kind: str) -> Run:
    from kinserve import GrpcClient, HttpClient

    c = GrpcClient(args.grpc, timeout=600) if kind == "grpc" else HttpClient(args.http, timeout=600)
    order = kinserve_order(c, r)
    srv_seeds = np.zeros_like(seeds)
    srv_seeds[:, order] = seeds
    w = min(args.warmup, len(targets))
    if w:
        c.ik(r.name, targets[:w], frame=r.tip, seeds=srv_seeds[:w])
    t = time.perf_counter_ns()
    res = c.ik(r.name, targets, frame=r.tip, seeds=srv_seeds)
    wall = time.perf_counter_ns() - t
    c.close()
    print(f"   {kind} batched: {len(targets)} targets in {wall / 1e9:.2f} s", flush=True)
    return Run(
        f"kinserve {'gRPC' if kind == 'grpc' else 'HTTP'} batched",
        note=f"one {'gRPC' if kind == 'grpc' else 'HTTP/JSON'} call of all targets (Python client), server --threads 1; wall time / targets",
        q=np.asarray(res.q, float)[:, order],
        claimed=np.asarray(res.converged, bool),
        wall_ns=wall,
    )


# ---------------------------------------------------------------- main


def fmt(x: Optional[float]) -> str:
    if x is None:
        return "–"
    return f"{x:.1f}" if x < 1000 else f"{x:.0f}"


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--root", type=Path, required=True)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--count", type=int, default=10000)
    ap.add_argument("--robots", default="panda ur5e iiwa14")
    ap.add_argument("--warmup", type=int, default=200)
    ap.add_argument("--floor", type=int, default=500, help="targets of the seed = answer run")
    ap.add_argument("--http", default=None, help="kinserve HTTP base URL")
    ap.add_argument("--grpc", default=None, help="kinserve gRPC host:port")
    ap.add_argument("--ik-bench", default=None, help="the built examples/ik_bench binary")
    ap.add_argument("--solvers", default="rtb rtb-matched optik optik-matched klampt klampt-matched tracik inprocess grpc grpc-batch http-batch")
    ap.add_argument("--skip-reasons", type=Path, default=None, help="file of 'module<TAB>reason' from run.sh")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    global OUT_DIR
    OUT_DIR = args.out
    wanted = args.solvers.split()

    skipped_install: Dict[str, str] = {}
    if args.skip_reasons and args.skip_reasons.exists():
        for line in args.skip_reasons.read_text().splitlines():
            if "\t" in line:
                k, v = line.split("\t", 1)
                skipped_install[k] = v

    external = [
        ("rtb", f"RTB ik_LM tol {RTB_KW['tol']:g}", "roboticstoolbox", run_rtb),
        ("rtb-matched", f"RTB ik_LM tol {RTB_TOL_MATCHED:g}", "roboticstoolbox",
         lambda *a: run_rtb(*a, tol=RTB_TOL_MATCHED)),
        ("optik", f"OptIK tol_f {OPTIK_TOL_F:g}", "optik", run_optik),
        ("optik-matched", f"OptIK tol_f {OPTIK_TOL_F_MATCHED:g}", "optik",
         lambda *a: run_optik(*a, tol_f=OPTIK_TOL_F_MATCHED)),
        ("klampt", f"Klampt tol {KLAMPT_TOL:g}", "klampt", run_klampt),
        ("klampt-matched", f"Klampt tol {KLAMPT_TOL_MATCHED:g}", "klampt",
         lambda *a: run_klampt(*a, tol=KLAMPT_TOL_MATCHED)),
        ("tracik", "TRAC-IK", "pytracik", run_tracik),
    ]
    available: Dict[str, Optional[str]] = {}
    for key, label, module, _ in external:
        if key not in wanted:
            continue
        if module in skipped_install:
            available[key] = skipped_install[module]
            continue
        try:
            __import__(module)
            available[key] = None
        except Exception as e:  # noqa: BLE001
            available[key] = f"import {module} failed: {type(e).__name__}: {e}"

    all_results: Dict[str, Any] = {}
    md: List[str] = []
    header = (
        "| solver | verified success | false successes | mean µs | median µs | p99 µs | max µs | mean / kinserve in-process | floor µs |\n"
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|"
    )
    for name in args.robots.split():
        r = load_robot(args.root, name)
        targets_q = draw(r, args.count, TARGET_SEED)
        seeds = draw(r, args.count, SEED_SEED)
        _Q0[name] = targets_q[0]
        targets = np.array([fk(r, q) for q in targets_q])
        print(f"== {name}: {args.count} targets, frame {r.tip}, q = {r.n} joints ({len(r.chain)} move the frame)", flush=True)
        runs: List[Run] = []
        chain_cols = r.chain
        # The per-call floor: the first nf targets with the answer itself as the seed.
        nf = min(args.floor, args.count)
        for key, label, module, fn in external:
            if key not in wanted:
                continue
            if available[key]:
                runs.append(Run(label, skipped=available[key]))
                print(f"   {label}: SKIPPED ({available[key]})")
                continue
            try:
                run = fn(r, targets, seeds, args.warmup)
                verify(r, targets, run, chain_cols)
                floor = fn(r, targets[:nf], targets_q[:nf], min(args.warmup, nf))
                run.floor_us = stats_us(floor, nf)["median"]
                runs.append(run)
            except Exception as e:  # noqa: BLE001
                traceback.print_exc()
                runs.append(Run(label, skipped=f"failed: {type(e).__name__}: {e}"))
                print(f"   {label}: SKIPPED (failed: {e})")
        all_cols = list(range(r.n))
        inproc: Optional[Run] = None
        if "inprocess" in wanted:
            inproc = run_inprocess(args, r, targets, seeds, args.out)
            verify(r, targets, inproc, all_cols)
            floor = run_inprocess(args, r, targets[:nf], targets_q[:nf], args.out, tag="floor")
            inproc.floor_us = stats_us(floor, nf)["median"]
            runs.append(inproc)
        for key, fn2 in (
            ("grpc", lambda: run_grpc_each(args, r, targets, seeds, args.warmup)),
            ("grpc-batch", lambda: run_batched(args, r, targets, seeds, "grpc")),
            ("http-batch", lambda: run_batched(args, r, targets, seeds, "http")),
        ):
            if key not in wanted:
                continue
            if not (args.grpc if key.startswith("grpc") else args.http):
                runs.append(Run({"grpc": "kinserve gRPC, 1 target/call", "grpc-batch": "kinserve gRPC batched", "http-batch": "kinserve HTTP batched"}[key], skipped="no server address"))
                continue
            run = fn2()
            verify(r, targets, run, all_cols)
            if key == "grpc":
                floor = run_grpc_each(args, r, targets[:nf], targets_q[:nf], min(args.warmup, nf))
                run.floor_us = stats_us(floor, nf)["median"]
            if inproc is not None:
                run.same_as_inprocess = int(np.sum(np.all(run.q == inproc.q, axis=1)))
            runs.append(run)

        # Table.
        b = args.count
        base = stats_us(inproc, b)["mean"] if inproc is not None else None
        rows = []
        others = []
        for run in runs:
            if run.skipped:
                rows.append(f"| {run.solver} | SKIPPED: {run.skipped} | | | | | | | |")
                continue
            s = stats_us(run, b)
            succ = 100.0 * run.ok.sum() / b
            rel = f"{s['mean'] / base:.2f}" if base and s["mean"] else "–"
            rows.append(
                f"| {run.solver} | {succ:.2f} % | {len(run.false_success)} | {fmt(s['mean'])} | {fmt(s['median'])} | {fmt(s['p99'])} | {fmt(s['max'])} | {rel} | {fmt(run.floor_us)} |"
            )
            if not run.solver.startswith("kinserve"):
                others.append((s["mean"], run.solver, succ))
        lines = [f"### {name} ({b} targets, frame `{r.tip}`)", "", header, *rows, ""]
        if base is not None and others:
            m, who, succ = min(others)
            lines.append(
                f"kinserve in-process mean {base:.1f} µs vs the fastest other solver ({who}, {m:.1f} µs, {succ:.2f} % verified): "
                f"ratio {base / m:.3f} ({m / base:.1f}× {'faster' if base < m else 'slower'})."
            )
            good = [o for o in others if o[2] >= 99.0]
            if good and min(good) != min(others):
                m2, who2, succ2 = min(good)
                lines.append(
                    f"Against the fastest other solver with ≥ 99 % verified ({who2}, {m2:.1f} µs): ratio {base / m2:.3f}."
                )
        if inproc is not None:
            it = inproc.iterations  # type: ignore[attr-defined]
            at = inproc.attempts  # type: ignore[attr-defined]
            lines.append(
                f"kinserve in-process: {it.mean():.1f} iterations and {at.mean():.2f} attempts per target on average (max {at.max()} attempts)."
            )
        for run in runs:
            if run.skipped:
                continue
            if run.false_success:
                kinds = [f"{v} {k} error" for k, v in run.error_fs.items() if v]
                if run.limit_fs[0]:
                    kinds.append(f"{run.limit_fs[0]} outside a limit by <= 1e-9")
                if run.limit_fs[1]:
                    kinds.append(f"{run.limit_fs[1]} outside a limit by more")
                lines.append(f"{run.solver}: {len(run.false_success)} false successes ({', '.join(kinds)}).")
                lines.append(f"{run.solver}: false successes at {run.false_success[:20]}{' …' if len(run.false_success) > 20 else ''}; " + "; ".join(run.fs_detail))
            if run.valid_unclaimed:
                lines.append(f"{run.solver}: {run.valid_unclaimed} answers reported as failures pass the check anyway.")
            if run.same_as_inprocess is not None:
                lines.append(f"{run.solver}: q bit-identical to in-process for {run.same_as_inprocess} / {b} targets.")
            fails = [int(i) for i in np.nonzero(~run.ok)[0]]
            if run.solver.startswith("kinserve") and fails:
                solved_by = []
                for i in fails[:20]:
                    k = [o.solver for o in runs if not o.skipped and not o.solver.startswith("kinserve") and o.ok[i]]
                    solved_by.append(f"{i} ({len(k)})")
                lines.append(
                    f"{run.solver}: not solved (verified) targets {', '.join(solved_by)}{' …' if len(fails) > 20 else ''} "
                    "(in parentheses: how many of the other solver rows solved it)."
                )
        lines.append("")
        text = "\n".join(lines)
        print(text, flush=True)
        md.append(text)
        all_results[name] = {
            run.solver: (
                {"skipped": run.skipped}
                if run.skipped
                else {
                    **stats_us(run, b),
                    "verified_success": int(run.ok.sum()),
                    "false_successes": run.false_success,
                    "false_successes_outside_limits": run.limit_fs,
                    "false_successes_errors": run.error_fs,
                    "claimed": int(run.claimed.sum()),
                    "floor_us": run.floor_us,
                    "note": run.note,
                }
            )
            for run in runs
        }
        notes = {run.solver: run.note for run in runs if run.note}
        all_results[name]["_notes"] = notes

    # Solver notes once, from the last robot.
    notes = next(iter(all_results.values()))["_notes"] if all_results else {}
    head = [
        "# kinserve IK vs other CPU IK solvers",
        "",
        f"date: {time.strftime('%Y-%m-%dT%H:%M:%SZ', time.gmtime())}; "
        f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores; Python {platform.python_version()}, pin {pin.__version__}",
        f"targets: FK of q uniform inside the URDF limits (numpy seed {TARGET_SEED}); seeds uniform inside the limits (seed {SEED_SEED}), the same for every solver.",
        "verified: Pinocchio FK of the returned q within 1e-6 m and 1e-6 rad (|log3(R_target^T R)|), q inside the URDF limits; a false success is a claimed success that fails this.",
        "µs per solve: wall time of each call (the Python call included for the Python-bound solvers); batched rows: wall time of the one call / targets.",
        "floor µs: median µs per call over the first targets when the seed is the answer itself (the cost of a call that has nothing to solve).",
        "",
        *[f"- {k}: {v}" for k, v in notes.items()],
        "",
    ]
    (args.out / "results.md").write_text("\n".join(head + md))
    (args.out / "results.json").write_text(json.dumps(all_results, indent=1))
    print(f"== written {args.out / 'results.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
