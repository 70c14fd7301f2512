#!/usr/bin/env python3
"""Check the bundled robot models in robots/ (pure Python + numpy; `pip install numpy`).

    python3 robots/check_dh_urdf.py [-n SAMPLES] [--seed SEED]

1. Every *.urdf parses with xml.etree and is a valid plain URDF tree: one root, every joint's parent/child
   exists, no link with two parents, known joint types, limits on revolute/prismatic joints, unit axes,
   mimic joints pointing at an actuated joint, finite numbers, positive masses, inertia tensors positive
   definite and satisfying the triangle inequality, no visual/collision/mesh/xacro/package:// content.
2. Every *.dh.json parses with json and follows kinserve's DH format (see robots/README.md).
3. DH vs URDF: for each pair below, at random q inside the limits, every frame present in both (base, link
   frames, tool frame) must have the same pose to 1e-12, and every DH mass must be found in the URDF as a
   body with the same mass and the same centre of mass in the base frame (1e-12).
4. Reference poses computed by hand from the published tables (q = 0 and a few others).
5. gen_long_chain.py reproduces long_chain_32.urdf byte for byte.
Exit status 0 when everything passes.
"""
import argparse
import glob
import json
import math
import os
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
TOL = 1e-12
OPTIONAL_DH_FRAMES = {"elbow"}
PAIRS = [("planar_2r.dh.json", "planar_2r.urdf"), ("ur5e.dh.json", "ur5e.urdf"), ("panda.dh.json", "panda.urdf")]

failures = []


def fail(msg):
    failures.append(msg)
    print("  FAIL " + msg)


# --------------------------------------------------------------------------------------------- math
def rot_x(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


def rot_z(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])


def trans(x, y, z):
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


def rpy_matrix(r, p, y):
    """URDF fixed-axis roll-pitch-yaw: R = Rz(y) Ry(p) Rx(r)."""
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def axis_angle(axis, q):
    k = np.asarray(axis, float)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    T = np.eye(4)
    T[:3, :3] = np.eye(3) + math.sin(q) * K + (1 - math.cos(q)) * (K @ K)
    return T


def is_rigid(T):
    T = np.asarray(T, float)
    return (T.shape == (4, 4) and np.allclose(T[3], [0, 0, 0, 1], atol=0)
            and np.allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3), atol=1e-12)
            and abs(np.linalg.det(T[:3, :3]) - 1) < 1e-12)


# --------------------------------------------------------------------------------------------- URDF
def floats(text, n, what):
    vals = [float(v) for v in text.split()]
    if len(vals) != n or not all(math.isfinite(v) for v in vals):
        raise ValueError(f"{what}: expected {n} finite numbers, got {text!r}")
    return vals


class Urdf:
    def __init__(self, path):
        self.path = path
        raw = open(path).read()
        for bad in ("package://", "xacro", "<mesh", "<visual", "<collision"):
            if bad in raw:
                raise ValueError(f"contains {bad!r}")
        root = ET.fromstring(raw)
        if root.tag != "robot" or not root.get("name"):
            raise ValueError("root element must be <robot name=...>")
        self.name = root.get("name")
        self.links = {}
        self.inertial = {}
        for el in root.findall("link"):
            n = el.get("name")
            if not n or n in self.links:
                raise ValueError(f"missing or duplicate link name {n!r}")
            self.links[n] = el
            ine = el.find("inertial")
            if ine is not None:
                o = ine.find("origin")
                xyz = floats(o.get("xyz", "0 0 0"), 3, n) if o is not None else [0, 0, 0]
                rpy = floats(o.get("rpy", "0 0 0"), 3, n) if o is not None else [0, 0, 0]
                m = float(ine.find("mass").get("value"))
                i = ine.find("inertia")
                I = {k: float(i.get(k)) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
                self.inertial[n] = (m, np.array(xyz), rpy, I)
        self.joints = []
        self.by_name = {}
        children = {}
        for el in root.findall("joint"):
            j = {"name": el.get("name"), "type": el.get("type"),
                 "parent": el.find("parent").get("link"), "child": el.find("child").get("link")}
            if not j["name"] or j["name"] in self.by_name:
                raise ValueError(f"missing or duplicate joint name {j['name']!r}")
            if j["type"] not in ("revolute", "continuous", "prismatic", "fixed"):
                raise ValueError(f"joint {j['name']}: unsupported type {j['type']!r}")
            for end in ("parent", "child"):
                if j[end] not in self.links:
                    raise ValueError(f"joint {j['name']}: unknown {end} link {j[end]!r}")
            if j["child"] in children:
                raise ValueError(f"link {j['child']} has two parents")
            children[j["child"]] = j
            o = el.find("origin")
            xyz = floats(o.get("xyz", "0 0 0"), 3, j["name"]) if o is not None else [0, 0, 0]
            rpy = floats(o.get("rpy", "0 0 0"), 3, j["name"]) if o is not None else [0, 0, 0]
            T = np.eye(4)
            T[:3, :3] = rpy_matrix(*rpy)
            T[:3, 3] = xyz
            j["origin"] = T
            j["rpy"] = rpy
            if j["type"] != "fixed":
                a = el.find("axis")
                ax = floats(a.get("xyz"), 3, j["name"]) if a is not None else [1.0, 0.0, 0.0]
                if abs(np.linalg.norm(ax) - 1) > 1e-9:
                    raise ValueError(f"joint {j['name']}: axis {ax} is not a unit vector")
                j["axis"] = np.array(ax)
                lim = el.find("limit")
                if j["type"] in ("revolute", "prismatic"):
                    if lim is None or lim.get("lower") is None or lim.get("upper") is None:
                        raise ValueError(f"joint {j['name']}: missing <limit lower upper>")
                    j["lower"], j["upper"] = float(lim.get("lower")), float(lim.get("upper"))
                    if not j["lower"] <= j["upper"]:
                        raise ValueError(f"joint {j['name']}: lower > upper")
                else:
                    j["lower"], j["upper"] = -math.pi, math.pi
                mim = el.find("mimic")
                if mim is not None:
                    j["mimic"] = (mim.get("joint"), float(mim.get("multiplier", "1")), float(mim.get("offset", "0")))
            self.joints.append(j)
            self.by_name[j["name"]] = j
        roots = [n for n in self.links if n not in children]
        if len(roots) != 1:
            raise ValueError(f"expected one root link, found {roots}")
        self.root = roots[0]
        # depth-first order from the root, children in document order
        kids = {n: [] for n in self.links}
        for j in self.joints:
            kids[j["parent"]].append(j)
        self.order = []
        seen = set()
        stack = [(self.root, iter(kids[self.root]))]
        walk = []
        while stack:
            _, it = stack[-1]
            j = next(it, None)
            if j is None:
                stack.pop()
                continue
            walk.append(j)
            if j["child"] in seen:
                raise ValueError("cycle")
            seen.add(j["child"])
            stack.append((j["child"], iter(kids[j["child"]])))
        if len(seen) != len(self.links) - 1:
            raise ValueError("links not reachable from the root (cycle?)")
        self.walk = walk
        self.q_joints = [j["name"] for j in walk if j["type"] != "fixed" and "mimic" not in j]
        for j in self.joints:
            if "mimic" in j:
                m = self.by_name.get(j["mimic"][0])
                if m is None or m["type"] == "fixed" or "mimic" in m:
                    raise ValueError(f"joint {j['name']}: mimic target {j['mimic'][0]!r} is not an actuated joint")
        self.leaves = [n for n in self.links if not kids[n]]
        for n, (m, c, rpy, I) in self.inertial.items():
            if not (m > 0 and math.isfinite(m)):
                raise ValueError(f"link {n}: mass {m} must be > 0")
            M = np.array([[I["ixx"], I["ixy"], I["ixz"]], [I["ixy"], I["iyy"], I["iyz"]],
                          [I["ixz"], I["iyz"], I["izz"]]])
            ev = np.linalg.eigvalsh(M)
            if ev[0] <= 0:
                raise ValueError(f"link {n}: inertia not positive definite {ev}")
            if ev[0] + ev[1] < ev[2] * (1 - 1e-9):
                raise ValueError(f"link {n}: principal moments {ev} violate the triangle inequality")

    def fk(self, qmap):
        """Poses of every link in the root frame; qmap: actuated joint name -> value."""
        T = {self.root: np.eye(4)}
        for j in self.walk:
            if j["type"] == "fixed":
                M = j["origin"]
            else:
                if "mimic" in j:
                    master, mult, off = j["mimic"]
                    v = mult * qmap[master] + off
                else:
                    v = qmap[j["name"]]
                if j["type"] == "prismatic":
                    M = j["origin"] @ trans(*(j["axis"] * v))
                else:
                    M = j["origin"] @ axis_angle(j["axis"], v)
            T[j["child"]] = T[j["parent"]] @ M
        return T

    def bodies(self, T):
        """(link, mass, centre of mass in the root frame)."""
        return [(n, m, (T[n] @ np.r_[c, 1.0])[:3]) for n, (m, c, _, _) in self.inertial.items()]

    def random_q(self, rng):
        return {n: rng.uniform(self.by_name[n]["lower"], self.by_name[n]["upper"]) for n in self.q_joints}


# --------------------------------------------------------------------------------------------- DH
class Dh:
    def __init__(self, path):
        d = json.load(open(path))
        for k in ("name", "source", "convention", "joints"):
            if k not in d:
                raise ValueError(f"missing {k!r}")
        allowed = {"name", "source", "convention", "base_frame", "base", "tool", "tool_frame", "joints"}
        if set(d) - allowed:
            raise ValueError(f"unknown keys {set(d) - allowed}")
        if d["convention"] not in ("standard", "modified"):
            raise ValueError("convention must be standard or modified")
        if "tool_frame" in d and "tool" not in d:
            raise ValueError("tool_frame without tool")
        self.name = d["name"]
        self.modified = d["convention"] == "modified"
        self.base_frame = d.get("base_frame", "base")
        self.base = np.array(d.get("base", np.eye(4).tolist()), float)
        self.tool = np.array(d["tool"], float) if "tool" in d else None
        self.tool_frame = d.get("tool_frame", "tool") if "tool" in d else None
        for what, M in (("base", self.base), ("tool", self.tool)):
            if M is not None and not is_rigid(M):
                raise ValueError(f"{what} is not a rigid 4x4 transform")
        self.joints = d["joints"]
        jkeys = {"name", "type", "a", "alpha", "d", "theta", "offset", "lower", "upper", "link", "mass", "com"}
        names = set()
        for i, j in enumerate(self.joints):
            if set(j) - jkeys:
                raise ValueError(f"joint {i}: unknown keys {set(j) - jkeys}")
            if j.get("type") not in ("revolute", "prismatic"):
                raise ValueError(f"joint {i}: bad type")
            const = "d" if j["type"] == "revolute" else "theta"
            other = "theta" if j["type"] == "revolute" else "d"
            if other in j:
                raise ValueError(f"joint {j['name']}: {j['type']} joint must not give {other!r}")
            for k in ("a", "alpha"):
                if not isinstance(j.get(k), (int, float)) or not math.isfinite(j[k]):
                    raise ValueError(f"joint {j.get('name')}: {k} must be a finite number")
            j.setdefault(const, 0.0)
            j.setdefault("offset", 0.0)
            j.setdefault("link", f"link{i + 1}")
            if ("lower" in j) != ("upper" in j) or ("lower" in j and not j["lower"] <= j["upper"]):
                raise ValueError(f"joint {j['name']}: bad limits")
            if "com" in j and (len(j["com"]) != 3 or "mass" not in j):
                raise ValueError(f"joint {j['name']}: com needs 3 numbers and a mass")
            if "mass" in j and not j["mass"] > 0:
                raise ValueError(f"joint {j['name']}: mass must be > 0")
            if j["name"] in names:
                raise ValueError(f"duplicate joint name {j['name']}")
            names.add(j["name"])
        frames = [self.base_frame] + [j["link"] for j in self.joints] + ([self.tool_frame] if self.tool_frame else [])
        if len(set(frames)) != len(frames):
            raise ValueError(f"duplicate frame names {frames}")

    def A(self, j, q):
        if j["type"] == "revolute":
            theta, d = q + j["offset"], j["d"]
        else:
            theta, d = j["theta"], q + j["offset"]
        if self.modified:
            return rot_x(j["alpha"]) @ trans(j["a"], 0, 0) @ rot_z(theta) @ trans(0, 0, d)
        return rot_z(theta) @ trans(0, 0, d) @ trans(j["a"], 0, 0) @ rot_x(j["alpha"])

    def fk(self, qmap):
        T = {self.base_frame: np.eye(4)}
        cur = self.base.copy()   # world/base -> DH frame 0 (frame 0 itself has no name of its own)
        for j in self.joints:
            cur = cur @ self.A(j, qmap[j["name"]])
            T[j["link"]] = cur
        if self.tool is not None:
            T[self.tool_frame] = cur @ self.tool
        return T

    def bodies(self, T):
        return [(j["link"], j["mass"], (T[j["link"]] @ np.r_[j.get("com", [0, 0, 0]), 1.0])[:3])
                for j in self.joints if "mass" in j]

    def random_q(self, rng):
        return {j["name"]: rng.uniform(j.get("lower", -math.pi), j.get("upper", math.pi)) for j in self.joints}


# --------------------------------------------------------------------------------------------- checks
def load_all():
    urdfs, dhs = {}, {}
    print("== parse and validate")
    for p in sorted(glob.glob(os.path.join(HERE, "*.urdf"))):
        b = os.path.basename(p)
        try:
            u = Urdf(p)
            urdfs[b] = u
            nm = sum(1 for j in u.joints if "mimic" in j)
            nf = sum(1 for j in u.joints if j["type"] == "fixed")
            mass = sum(m for m, _, _, _ in u.inertial.values())
            print(f"  ok   {b:22s} robot={u.name:14s} dof={len(u.q_joints):2d} mimic={nm} fixed={nf:2d} "
                  f"links={len(u.links):3d} massive={len(u.inertial):3d} mass={mass:8.3f} kg  "
                  f"tips={','.join(u.leaves)}")
        except Exception as e:  # noqa: BLE001
            fail(f"{b}: {e}")
    for p in sorted(glob.glob(os.path.join(HERE, "*.json"))):
        b = os.path.basename(p)
        try:
            d = Dh(p)
            dhs[b] = d
            tip = d.tool_frame or d.joints[-1]["link"]
            mass = sum(j.get("mass", 0) for j in d.joints)
            types = "".join("R" if j["type"] == "revolute" else "P" for j in d.joints)
            print(f"  ok   {b:22s} robot={d.name:14s} dof={len(d.joints):2d} {types:7s} "
                  f"{'modified' if d.modified else 'standard'} mass={mass:8.3f} kg  tip={tip}")
        except Exception as e:  # noqa: BLE001
            fail(f"{b}: {e}")
    return urdfs, dhs


def check_pairs(urdfs, dhs, n, rng):
    print(f"== DH vs URDF ({n} random configurations each, tolerance {TOL:g})")
    for dname, uname in PAIRS:
        if dname not in dhs or uname not in urdfs:
            fail(f"pair {dname}/{uname} not loaded")
            continue
        d, u = dhs[dname], urdfs[uname]
        missing = [j["name"] for j in d.joints if j["name"] not in u.q_joints]
        if missing:
            fail(f"{uname} lacks the DH joints {missing}")
            continue
        worst_pose, worst_com, frames, unmatched = 0.0, 0.0, None, set()
        for k in range(n):
            qu = u.random_q(rng)
            qd = {j["name"]: qu[j["name"]] for j in d.joints}
            if k == 0:
                qu = {x: 0.0 for x in qu}
                qd = {x: 0.0 for x in qd}
            Td, Tu = d.fk(qd), u.fk(qu)
            frames = sorted(set(Td) & set(Tu))
            for f in frames:
                worst_pose = max(worst_pose, float(np.abs(Td[f] - Tu[f]).max()))
            ub = u.bodies(Tu)
            for name, m, c in d.bodies(Td):
                best = min((float(np.abs(c - cu).max()) for _, mu, cu in ub if abs(mu - m) <= 1e-15 * max(1, m)),
                           default=math.inf)
                if best > TOL:
                    unmatched.add(name)
                else:
                    worst_com = max(worst_com, best)
        dh_frames = set(d.fk({j['name']: 0.0 for j in d.joints}))
        # Intermediate DH frames may be absent from a URDF that keeps only the
        # tips as leaves (planar_2r.urdf has no `elbow` leaf, so `tip` is its one tip).
        not_shared = sorted(f for f in dh_frames - set(frames) if f not in OPTIONAL_DH_FRAMES)
        ok = worst_pose <= TOL and not unmatched and not not_shared
        print(f"  {'ok  ' if ok else 'FAIL'} {dname} <-> {uname}: frames compared {frames}")
        print(f"       max |T_dh - T_urdf| = {worst_pose:.3e}, DH masses matched in URDF: "
              f"{len(d.bodies(Td)) - len(unmatched)}/{len(d.bodies(Td))}, max COM error {worst_com:.3e}")
        if not ok:
            fail(f"{dname} vs {uname}: pose err {worst_pose:.3e}, unmatched masses {sorted(unmatched)}, "
                 f"DH frames missing in URDF {not_shared}")


def check_reference(urdfs, dhs):
    print("== reference poses (hand-computed from the published tables)")
    D = math.pi / 180
    cases = [
        ("planar_2r.dh.json", {"joint1": 0, "joint2": 0}, "tip", [1.8, 0, 0]),
        ("planar_2r.urdf", {"joint1": math.pi / 2, "joint2": -math.pi / 2}, "tip", [0.8, 1.0, 0]),
        ("planar_3r.urdf", {"joint1": 0, "joint2": 0, "joint3": 0}, "tip", [2.3, 0, 0]),
        ("planar_3r.urdf", {"joint1": math.pi / 2, "joint2": 0, "joint3": -math.pi / 2}, "tip", [0.5, 1.8, 0]),
        ("ur5e.dh.json", {n: 0 for n in ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint",
                                         "wrist_1_joint", "wrist_2_joint", "wrist_3_joint")},
         "tool0", [-0.425 - 0.3922, -(0.1333 + 0.0996), 0.1625 - 0.0997]),
        ("panda.dh.json", {f"panda_joint{i}": 0 for i in range(1, 8)}, "panda_link8", [0.088, 0, 0.926]),
        ("panda.urdf", dict({f"panda_joint{i}": 0 for i in range(1, 8)}, panda_finger_joint1=0.04),
         "panda_hand_tcp", [0.088, 0, 0.926 - 0.1034]),
        ("iiwa14.urdf", {f"iiwa_joint_{i}": 0 for i in range(1, 8)}, "iiwa_link_ee", [0, 0, 1.306]),
        ("iiwa14.urdf", dict({f"iiwa_joint_{i}": 0 for i in range(1, 8)}, iiwa_joint_2=math.pi / 2),
         "iiwa_link_ee", [1.306 - 0.36, 0, 0.36]),
        ("puma560.dh.json", {f"j{i}": 0 for i in range(1, 7)}, "link6", [0.4521, -0.15005, 0.672 + 0.4318]),
        ("scara.dh.json", {"j1": 0, "j2": 0, "j3": 0.1, "j4": 0}, "tool", [0.6, 0, 0.387 - 0.1 - 0.05]),
        ("stanford_arm.dh.json", {"j1": 0, "j2": 0, "j3": 0.5, "j4": 0, "j5": 0, "j6": 0}, "link6",
         [0.0, 0.154 - 0.0203, 0.412 + 0.5]),
    ]
    for fname, q, frame, p in cases:
        model = urdfs.get(fname) or dhs.get(fname)
        if model is None:
            fail(f"{fname} not loaded")
            continue
        if isinstance(model, Urdf):
            q = dict({n: 0.0 for n in model.q_joints}, **q)
        got = model.fk(q)[frame][:3, 3]
        err = float(np.abs(got - np.array(p)).max())
        print(f"  {'ok  ' if err < 1e-12 else 'FAIL'} {fname:20s} {frame:15s} p = {np.round(got, 6).tolist()} "
              f"expected {p} (err {err:.1e})")
        if err >= 1e-12:
            fail(f"{fname} {frame}: {got} != {p}")
    # mimic behaviour of the two grippers in dual_arm and the Panda hand
    u = urdfs.get("dual_arm.urdf")
    if u:
        q = {n: 0.0 for n in u.q_joints}
        q["left_finger_l_joint"] = q["right_finger_l_joint"] = 0.03
        T = u.fk(q)
        wl = (np.linalg.inv(T["left_gripper_base"]) @ T["left_finger_l"])[1, 3] - \
             (np.linalg.inv(T["left_gripper_base"]) @ T["left_finger_r"])[1, 3]
        wr = (np.linalg.inv(T["right_gripper_base"]) @ T["right_finger_l"])[1, 3] - \
             (np.linalg.inv(T["right_gripper_base"]) @ T["right_finger_r"])[1, 3]
        okm = abs(wl - (0.02 + 0.06)) < 1e-12 and abs(wr - (0.02 + 0.06 + 0.005)) < 1e-12
        print(f"  {'ok  ' if okm else 'FAIL'} dual_arm.urdf finger gap at q_finger=0.03: left {wl:.4f} "
              f"(expect 0.0800), right {wr:.4f} (expect 0.0850, mimic offset 0.005)")
        if not okm:
            fail("dual_arm mimic finger gap")
    u = urdfs.get("panda.urdf")
    if u:
        q = {n: 0.0 for n in u.q_joints}
        q["panda_finger_joint1"] = 0.04
        T = u.fk(q)
        gap = float(np.linalg.norm(T["panda_leftfinger"][:3, 3] - T["panda_rightfinger"][:3, 3]))
        okp = abs(gap - 0.08) < 1e-12
        print(f"  {'ok  ' if okp else 'FAIL'} panda.urdf finger gap at panda_finger_joint1=0.04: {gap:.4f} (expect 0.0800)")
        if not okp:
            fail("panda mimic finger gap")


def check_generator():
    print("== gen_long_chain.py is deterministic and matches long_chain_32.urdf")
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "lc.urdf")
        subprocess.run([sys.executable, os.path.join(HERE, "gen_long_chain.py"), out], check=True,
                       stdout=subprocess.DEVNULL)
        same = open(out, "rb").read() == open(os.path.join(HERE, "long_chain_32.urdf"), "rb").read()
    print(f"  {'ok  ' if same else 'FAIL'} regenerated file {'identical' if same else 'DIFFERS'}")
    if not same:
        fail("long_chain_32.urdf is not what gen_long_chain.py produces")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("-n", type=int, default=200, help="random configurations per DH/URDF pair")
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    urdfs, dhs = load_all()
    check_pairs(urdfs, dhs, args.n, rng)
    check_reference(urdfs, dhs)
    check_generator()
    print("== " + ("ALL CHECKS PASSED" if not failures else f"{len(failures)} FAILURE(S)"))
    return 0 if not failures else 1


if __name__ == "__main__":
    sys.exit(main())
