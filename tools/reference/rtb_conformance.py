#!/usr/bin/env python3
"""kinserve's manipulability and its gradient against Robotics Toolbox (`manipulability`, `jacobm`),
and its gravity torque and payload capacity against RTB's `payload_capacity`.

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

Statics (payload capacity). The same configurations go in ONE batched
`POST /v1/robots/{robot}/static-torque` with `{"q": [...], "gravity": true, "effort_limits": true,
"payload_capacity": {"frame": F}}`; the limits are the model's (`GET /v1/robots/{robot}` →
joints[i].effort_limit; a mimic follower, which kinserve does not expose, gets +inf on RTB's side).
RTB's `payload_capacity(q, tau_m, w=[0, 0, -9.81, 0, 0, 0], frame="base")` gives the per-joint
capacities s_i = (bound_i − τ_g,i)/τ_p,i with τ_p = −jacob0(q)ᵀ w (+inf where |τ_p,i| ≤ 1e-10, NaN
where τ_g alone is over the limit); kinserve's `payload_capacity` must equal min_i s_i over the joints
of the chain to F (+inf ignored; NaN taken as 0, kinserve's answer when a joint is already over; the
drawn configurations never are), `capacity_joint` the argmin (on a tie, either joint within the
tolerance), and `gravity_torque` RTB's τ_g (a kinserve joint's entry = its RTB joint's + multiplier ×
each mimic follower's), all within tol·(1 + |value|). Two of RTB 1.5.0's own pieces need help:
* `payload_capacity` calls `self.jacob0(q)` without `end`, i.e. RTB's default end-effector (ambiguous
  on the panda, whose fingers are end links too). `jacob0` is therefore replaced on the robot
  instance by `jacob0(q, end=F)`, its columns put at their RTB joint indices and 0 for the joints that
  do not move F (the panda's fingers; without that, RTB's own code fails: 7 columns against gravload's
  9 entries). F is thus kinserve's frame on all three arms.
* `gravload` (Robot.rne) is NOT the gravity torque of these URDF models (checked against ∂V/∂q of
  RTB's own model by central differences, 2026-12-17): on the ur5e it answers 0 for every joint
  (URDF_read makes each jointed link a massless "<link>_proximal" joint link plus the URDF link with
  its mass as a fixed child; those masses do not reach rne's answer); on the iiwa14 it has the wrong sign at
  iiwa_joint_4, whose URDF axis is 0 −1 0 (rne ignores the ET's flip; every other entry is right);
  on the panda (a tree, fixed hand and finger links) it is off by up to ~0.2 N·m. So RTB's τ_g is
  computed from RTB's model itself instead: τ_g = −Σ_links m J_v(c)ᵀ g, with
  J_v(c) = jacob0(q, end=link, tool=SE3(link.r)) (the link's centre of mass, its columns at their RTB
  joint indices) and RTB's link masses; that replaces `gravload` on the instance, so
  `payload_capacity` (its formula, bounds and τ_p) runs RTB's code on it. The largest difference
  between RTB's raw gravload and that τ_g is printed per robot (a diagnostic, not checked) so an
  upstream fix shows. All three arms, panda included, are checked that way.
The capacity along a given load is compared the same way, from one more batched call per load: a force
[0.6, −0.48, −0.64] in base axes (`"load": f, "reference": "base"` against RTB's w = [f; 0], frame="base")
and a wrench in F's axes (`"load": [n; f], "reference": "frame"` against w = [f; n], frame="ee", for which
RTB calls `jacobe`, bound to end=F like `jacob0`).

Output: two lines per robot (dof, frame, configurations, max absolute and relative errors of w and
∂w/∂q, largest w; then the max errors of τ_g and of the payload capacity, its range and the bounding
joints, and the raw-gravload diagnostic); on any disagreement the robot, configuration index, q (kinserve's order) and both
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
from typing import Any, Dict, Iterator, List, Optional, Tuple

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
        raise RuntimeError(f"{method} {path}: {e.code} {e.read()[:600].decode(errors='replace')}") from None


class ServerFailed(Exception):
    """The server exited or did not become ready."""


@contextlib.contextmanager
def kinserve_server(server_path: Path, extra_args: Tuple[str, ...] = ()) -> Iterator[str]:
    """A kinserve on free loopback ports with the bundled robots (and `extra_args`); yields
    its HTTP base URL once /readyz answers, and stops it after."""
    http, grpc = free_port(), free_port()
    while grpc == http:
        grpc = free_port()
    base = f"http://127.0.0.1:{http}"
    server = subprocess.Popen([str(server_path), "--http-addr", f"127.0.0.1:{http}",
                               "--grpc-addr", f"127.0.0.1:{grpc}", "--robots-dir", "robots", *extra_args],
                              cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        for _ in range(300):
            if server.poll() is not None:
                err = server.stderr.read().decode(errors="replace") if server.stderr else ""
                raise ServerFailed(f"kinserve exited with status {server.returncode}:\n{err[-2000:]}")
            try:
                call(base, "GET", "/readyz")
                break
            except Exception:
                time.sleep(0.1)
        else:
            raise ServerFailed("the server did not become ready in 30 s")
        yield base
    finally:
        server.terminate()
        try:
            server.wait(timeout=30)
        except subprocess.TimeoutExpired:
            server.kill()
            server.wait()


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

    # --- gravity torque and payload capacity: static-torque against gravload / payload_capacity ---
    limits = [j.get("effort_limit") for j in desc["joints"]]
    if any(lim is None for lim in limits):
        return failures + [f"{name}: kinserve reports no effort_limit for some joint: {limits}"]
    tau_max = np.asarray(limits, dtype=np.float64)
    # The loads whose capacity is compared: (label, kinserve's `load` [n; f] or None for
    # 1 kg, its reference, RTB's w = [f; n] (the load on the robot), RTB's frame).
    loads = [
        ("1 kg", None, "base", [0.0, 0.0, -9.81, 0.0, 0.0, 0.0], "base"),
        ("a force in base axes", [0.6, -0.48, -0.64], "base", [0.6, -0.48, -0.64, 0.0, 0.0, 0.0], "base"),
        ("a wrench in F's axes", [0.05, -0.02, 0.03, 0.3, 0.4, -0.5], "frame",
         [0.3, 0.4, -0.5, 0.05, -0.02, 0.03], "ee"),
    ]
    ks_caps = []  # per load: (capacities, capacity joints)
    for _, load, reference, _, _ in loads:
        point: Dict[str, Any] = {"frame": frame, "reference": reference}
        if load is not None:
            point["load"] = load
        ans = call(base, "POST", f"/v1/robots/{name}/static-torque",
                   {"q": qs.tolist(), "gravity": True, "effort_limits": True, "payload_capacity": point})
        ks_caps.append(([math.inf if v is None else float(v) for v in ans["payload_capacity"]],
                        list(ans["capacity_joint"])))
        if load is None:
            ks_tg = np.asarray(ans["gravity_torque"], dtype=np.float64).reshape(count, n)
    # RTB's limits in its own joint order; a mimic follower gets +inf (it is not on the chain to F
    # and kinserve has no joint of its own for it).
    tau_m_rtb = np.full(robot.n, np.inf)
    for jn, i in ks_pos.items():
        tau_m_rtb[rtb_index[jn]] = tau_max[i]
    # payload_capacity(q, tau_m, w, frame="base") calls self.jacob0(q) with no `end` (RTB's default
    # end-effector, ambiguous on the panda): an instance attribute bound to end=F makes it F's
    # Jacobian, its columns at their RTB joint indices and 0 for the joints that do not move F (the
    # panda's fingers; jacob0(end=F) alone has 7 columns against gravload's 9 entries).
    def jacob0_f(q_: Any, *a: Any, _j: Any = type(robot).jacob0, **kw: Any) -> np.ndarray:
        Jc = np.asarray(_j(robot, q_, *a, end=frame, **kw), dtype=np.float64)
        J = np.zeros((6, robot.n))
        J[:, chain] = Jc
        return J
    robot.jacob0 = jacob0_f

    # frame="ee" calls self.jacobe(q) the same way: bound to end=F too.
    def jacobe_f(q_: Any, *a: Any, _j: Any = type(robot).jacobe, **kw: Any) -> np.ndarray:
        Jc = np.asarray(_j(robot, q_, *a, end=frame, **kw), dtype=np.float64)
        J = np.zeros((6, robot.n))
        J[:, chain] = Jc
        return J
    robot.jacobe = jacobe_f
    # RTB 1.5.0's gravload (Robot.rne) is not the gravity torque of these URDF models (see the module
    # docstring): it is kept as a printed diagnostic only, and RTB's τ_g is computed from RTB's own
    # model instead, τ_g = −Σ_links m J_v(c)ᵀ g with J_v(c) = jacob0(q, end=link, tool=centre of mass)
    # (its columns scattered to RTB joint indices), the link masses and centres of mass being those
    # URDF_read gave RTB's links. gravload is an instance attribute, so payload_capacity uses it too.
    from spatialmath import SE3
    g_vec = np.array([0.0, 0.0, -9.81])
    massive = []  # (link, tool SE3 at its centre of mass, RTB joint indices of its chain)
    for link in robot.links:
        if link.m and float(link.m) > 0:
            idx = [int(k) for k in robot.ets(end=link).jindices]
            if idx:  # a mass with no joint below it (the base) exerts no joint torque
                massive.append((link, SE3(*[float(x) for x in np.asarray(link.r, dtype=np.float64)]), idx))
    raw_gravload = type(robot).gravload

    def gravload_model(q_: Any = None, *a: Any, **kw: Any) -> np.ndarray:
        tg_ = np.zeros(robot.n)
        for link, tool, idx in massive:
            Jv = np.asarray(type(robot).jacob0(robot, q_, end=link, tool=tool), dtype=np.float64)[:3]
            tg_[idx] += -float(link.m) * (Jv.T @ g_vec)
        return tg_
    robot.gravload = gravload_model
    err_raw = 0.0  # RTB's gravload against gravload_model (diagnostic)
    err_t = rel_t = 0.0
    err_c = [0.0] * len(loads)
    rel_c = [0.0] * len(loads)
    cap_min, cap_max, bound_joints = math.inf, 0.0, set()
    for c in range(count):
        q = qs[c]
        q_rtb = np.zeros(robot.n)
        for jn, i in ks_pos.items():
            q_rtb[rtb_index[jn]] = q[i]
        for ji, i, mult, offset in followers:
            q_rtb[ji] = mult * q[i] + offset
        tg_rtb = np.asarray(robot.gravload(q_rtb), dtype=np.float64).reshape(robot.n)
        err_raw = max(err_raw, float(np.max(np.abs(
            np.asarray(raw_gravload(robot, q_rtb), dtype=np.float64).reshape(robot.n) - tg_rtb))))
        # generalised force of kinserve's joint: its own RTB joint's, plus mult × each follower's
        tg = np.array([tg_rtb[rtb_index[jn]] for jn in ks_names])
        for ji, i, mult, _ in followers:
            tg[i] += mult * tg_rtb[ji]
        dt = np.abs(ks_tg[c] - tg)
        err_t = max(err_t, float(dt.max()))
        rel_t = max(rel_t, float(np.max(dt / (1 + np.abs(tg)))))
        bad_t = dt > tol * (1 + np.abs(tg))
        what = []
        for i in np.flatnonzero(bad_t):
            what.append(f"gravity torque {ks_names[i]}: kinserve {float(ks_tg[c][i])!r}, RTB {float(tg[i])!r} "
                        f"(|Δ| {dt[i]:.3e})")
        for li, (label, _, _, w_rtb, rtb_frame) in enumerate(loads):
            ks_cap, ks_cj = ks_caps[li]
            s = np.asarray(robot.payload_capacity(q_rtb, tau_m_rtb, w_rtb, frame=rtb_frame),
                           dtype=np.float64).reshape(robot.n)
            s_chain = np.array([s[ji] for ji in chain])  # per chain joint, kinserve index chain_ks[k]
            # NaN: gravity alone already over that joint's limit -> capacity 0, as kinserve answers
            s_chain = np.where(np.isnan(s_chain), 0.0, s_chain)
            finite = np.isfinite(s_chain)
            if finite.any():
                k = int(np.argmin(np.where(finite, s_chain, np.inf)))
                cap, cap_joint = float(s_chain[k]), ks_names[chain_ks[k]]
            else:
                cap, cap_joint = math.inf, None
            if math.isinf(cap) or math.isinf(ks_cap[c]):
                dc = 0.0 if cap == ks_cap[c] else math.inf
            else:
                dc = abs(ks_cap[c] - cap)
            err_c[li] = max(err_c[li], dc)
            rel_c[li] = max(rel_c[li], dc / (1 + abs(cap)) if math.isfinite(cap) else dc)
            if dc > tol * (1 + abs(cap)) or (math.isinf(dc)):
                what.append(f"payload capacity ({label}): kinserve {ks_cap[c]!r}, RTB {cap!r} (|Δ| {dc:.3e})")
            if ks_cj[c] != cap_joint:
                # a tie (two joints' capacities equal within the tolerance) may name either
                other = None if ks_cj[c] not in ks_pos or ks_pos[ks_cj[c]] not in chain_ks \
                    else float(s_chain[chain_ks.index(ks_pos[ks_cj[c]])])
                if other is None or not abs(other - cap) <= tol * (1 + abs(cap)):
                    what.append(f"capacity joint ({label}): kinserve {ks_cj[c]!r}, RTB {cap_joint!r} (RTB's "
                                f"capacities {dict(zip([ks_names[i] for i in chain_ks], s_chain.tolist()))})")
            if li == 0:
                if math.isfinite(cap):
                    cap_min, cap_max = min(cap_min, cap), max(cap_max, cap)
                bound_joints.add(cap_joint)
        if what:
            failures.append(f"{name} configuration {c} (statics), q = {q.tolist()} ({', '.join(ks_names)}):\n      "
                            + "\n      ".join(what))
    print(f"{'':8s} statics at {frame}: max |Δτ_g| {err_t:.1e} (rel {rel_t:.1e})  "
          f"max |Δ payload capacity| {err_c[0]:.1e} kg (rel {rel_c[0]:.1e})  capacity {cap_min:.3g} … {cap_max:.3g} kg, "
          f"bounded by {', '.join(sorted(str(j) for j in bound_joints))}  "
          f"(RTB gravload differs from its model's τ_g by up to {err_raw:.1e})")
    print(f"{'':8s} capacity along loads: " + ", ".join(
        f"{label} max |Δ| {err_c[li]:.1e} (rel {rel_c[li]:.1e})" for li, (label, *_) in enumerate(loads) if li))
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
    failures: List[str] = []
    try:
        with kinserve_server(server_path) as base:
            for name, urdf, frame in ARMS:
                try:
                    failures += check_robot(base, name, ROOT / urdf, frame, args.count, args.seed, args.tol)
                except Exception as e:  # one robot's error does not hide the others
                    failures.append(f"{name}: {type(e).__name__}: {e}")
    except ServerFailed as e:
        print(e, file=sys.stderr)
        return 2
    if failures:
        print(f"\n{len(failures)} failure(s) (tolerance {args.tol:g}·(1 + |value|)):")
        for f in failures[:50]:
            print("  " + f)
        return 1
    print(f"RTB conformance: manipulability, jacobm, gravity torque and payload capacity (1 kg, a force, a wrench in "
          f"F's axes) agree on {len(ARMS)} arms "
          f"({args.count} configurations each, tolerance {args.tol:g})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
