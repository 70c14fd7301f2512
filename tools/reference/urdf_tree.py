"""Minimal URDF reader (xml.etree only) giving kinserve's view of a robot.

Shared by pinocchio_fixtures.py and selfcheck.py. It does NOT use pinocchio, so that
selfcheck.py can use it for an independent forward-kinematics check.

kinserve conventions (docs/conventions.md):
  * q holds the actuated joints (revolute, continuous, prismatic; not fixed, not mimic)
    in the order of a depth-first walk from the root link, children visited in the order
    their joints appear in the URDF document;
  * a continuous joint is ONE angle;
  * a mimic joint has value multiplier * q_master + offset and is not part of q.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Tuple

import numpy as np

ACTUATED_TYPES = ("revolute", "continuous", "prismatic")
SUPPORTED_TYPES = ACTUATED_TYPES + ("fixed",)


class UnsupportedUrdf(Exception):
    """The URDF is outside what kinserve supports (the message says why)."""


@dataclass
class Joint:
    name: str
    type: str
    parent: str
    child: str
    xyz: np.ndarray
    rpy: np.ndarray
    axis: np.ndarray  # unit vector (urdfdom normalises the axis, so do we)
    lower: Optional[float]
    upper: Optional[float]
    mimic_joint: Optional[str] = None
    mimic_multiplier: float = 1.0
    mimic_offset: float = 0.0
    doc_index: int = 0


@dataclass
class Inertial:
    mass: float
    xyz: np.ndarray
    rpy: np.ndarray


@dataclass
class UrdfTree:
    path: str
    robot_name: str
    links: List[str]  # document order
    joints: Dict[str, Joint]
    root: str
    link_order: List[str]  # depth-first order from the root (children in document order)
    joint_order: List[str]  # every joint, depth-first order
    actuated: List[str]  # kinserve q order
    # mimic joint name -> (master actuated joint name, multiplier, offset), chains resolved
    mimic: Dict[str, Tuple[str, float, float]]
    leaf_links: List[str]  # links that are no joint's parent, depth-first order
    parent_joint: Dict[str, Optional[str]]  # link -> joint whose child it is (None for root)
    inertials: Dict[str, Inertial] = field(default_factory=dict)
    warnings: List[str] = field(default_factory=list)

    @property
    def dof(self) -> int:
        return len(self.actuated)

    def has_type(self, t: str) -> bool:
        return any(j.type == t for j in self.joints.values())


def _strip_ns(tag: str) -> str:
    return tag.split("}", 1)[1] if tag.startswith("{") else tag


def _children(elem, tag):
    return [c for c in elem if _strip_ns(c.tag) == tag]


def _child(elem, tag):
    c = _children(elem, tag)
    return c[0] if c else None


def _vec(text: Optional[str], default) -> np.ndarray:
    if text is None or not text.strip():
        return np.array(default, dtype=float)
    vals = [float(v) for v in text.split()]
    if len(vals) != 3:
        raise UnsupportedUrdf(f"expected 3 numbers, got {text!r}")
    return np.array(vals, dtype=float)


def parse_urdf(path: str) -> UrdfTree:
    try:
        root_elem = ET.parse(path).getroot()
    except ET.ParseError as e:
        raise UnsupportedUrdf(f"not well-formed XML: {e}") from e
    if _strip_ns(root_elem.tag) != "robot":
        raise UnsupportedUrdf(f"root element is <{_strip_ns(root_elem.tag)}>, not <robot>")
    robot_name = root_elem.get("name", "")

    links: List[str] = []
    inertials: Dict[str, Inertial] = {}
    for le in _children(root_elem, "link"):
        name = le.get("name")
        if name is None:
            raise UnsupportedUrdf("a <link> has no name")
        if name in links:
            raise UnsupportedUrdf(f"link {name!r} defined twice")
        links.append(name)
        ie = _child(le, "inertial")
        if ie is not None:
            me = _child(ie, "mass")
            oe = _child(ie, "origin")
            mass = float(me.get("value", "0")) if me is not None else 0.0
            inertials[name] = Inertial(
                mass=mass,
                xyz=_vec(oe.get("xyz") if oe is not None else None, [0, 0, 0]),
                rpy=_vec(oe.get("rpy") if oe is not None else None, [0, 0, 0]),
            )

    if not links:
        raise UnsupportedUrdf("the URDF defines no link")
    warnings: List[str] = []
    fixed_with_mimic: List[str] = []
    joints: Dict[str, Joint] = {}
    for idx, je in enumerate(_children(root_elem, "joint")):
        name = je.get("name")
        jtype = je.get("type")
        if name is None:
            raise UnsupportedUrdf("a <joint> has no name")
        if name in joints:
            raise UnsupportedUrdf(f"joint {name!r} defined twice")
        if jtype not in SUPPORTED_TYPES:
            raise UnsupportedUrdf(f"joint {name!r} has type {jtype!r} (only revolute, continuous, "
                                  "prismatic, fixed and mimic joints are supported)")
        pe, ce = _child(je, "parent"), _child(je, "child")
        if pe is None or ce is None or pe.get("link") is None or ce.get("link") is None:
            raise UnsupportedUrdf(f"joint {name!r} lacks <parent link> or <child link>")
        oe = _child(je, "origin")
        ae = _child(je, "axis")
        axis = _vec(ae.get("xyz") if ae is not None else None, [1, 0, 0])
        if jtype != "fixed":
            nrm = float(np.linalg.norm(axis))
            if nrm == 0.0:
                raise UnsupportedUrdf(f"joint {name!r} has a zero axis")
            axis = axis / nrm
        lim = _child(je, "limit")
        lower = upper = None
        if lim is not None:
            if lim.get("lower") is not None:
                lower = float(lim.get("lower"))
            if lim.get("upper") is not None:
                upper = float(lim.get("upper"))
        j = Joint(
            name=name, type=jtype, parent=pe.get("link"), child=ce.get("link"),
            xyz=_vec(oe.get("xyz") if oe is not None else None, [0, 0, 0]),
            rpy=_vec(oe.get("rpy") if oe is not None else None, [0, 0, 0]),
            axis=axis, lower=lower, upper=upper, doc_index=idx,
        )
        mi = _child(je, "mimic")
        if mi is not None:
            if jtype == "fixed":
                # A fixed joint has no value: urdfdom and pinocchio ignore the tag, and so do we.
                fixed_with_mimic.append(name)
                mi = None
        if mi is not None:
            if mi.get("joint") is None:
                raise UnsupportedUrdf(f"mimic tag of joint {name!r} names no joint")
            j.mimic_joint = mi.get("joint")
            j.mimic_multiplier = float(mi.get("multiplier", "1"))
            j.mimic_offset = float(mi.get("offset", "0"))
        joints[name] = j

    if fixed_with_mimic:
        warnings.append(f"<mimic> tag ignored on {len(fixed_with_mimic)} fixed joint(s), which stay fixed: "
                        + ", ".join(fixed_with_mimic))

    link_set = set(links)
    parent_joint: Dict[str, Optional[str]] = {l: None for l in links}
    children: Dict[str, List[str]] = {l: [] for l in links}
    for j in joints.values():  # dict preserves document order
        for l in (j.parent, j.child):
            if l not in link_set:
                raise UnsupportedUrdf(f"joint {j.name!r} refers to undefined link {l!r}")
        if parent_joint[j.child] is not None:
            raise UnsupportedUrdf(f"link {j.child!r} has two parent joints "
                                  f"({parent_joint[j.child]!r}, {j.name!r}): not a tree")
        parent_joint[j.child] = j.name
        children[j.parent].append(j.name)
    roots = [l for l in links if parent_joint[l] is None]
    if len(roots) != 1:
        raise UnsupportedUrdf(f"expected exactly one root link, found {len(roots)}: {roots[:5]}")
    root = roots[0]

    link_order: List[str] = []
    joint_order: List[str] = []
    seen = set()
    # explicit stack, pushing children in reverse so they pop in document order
    walk = [("link", root)]
    while walk:
        kind, name = walk.pop()
        if kind == "link":
            if name in seen:
                raise UnsupportedUrdf(f"kinematic loop at link {name!r}")
            seen.add(name)
            link_order.append(name)
            for jn in reversed(children[name]):
                walk.append(("joint", jn))
        else:
            joint_order.append(name)
            walk.append(("link", joints[name].child))
    if len(link_order) != len(links):
        missing = [l for l in links if l not in seen]
        raise UnsupportedUrdf(f"links not reachable from root {root!r}: {missing[:5]}")

    actuated = [jn for jn in joint_order
                if joints[jn].type in ACTUATED_TYPES and joints[jn].mimic_joint is None]
    act_set = set(actuated)

    mimic: Dict[str, Tuple[str, float, float]] = {}
    for jn in joint_order:
        j = joints[jn]
        if j.mimic_joint is None:
            continue
        mult, off = 1.0, 0.0
        cur = j
        visited = {jn}
        # value(j) = m_j * value(master) + o_j; follow chains of mimics
        while cur.mimic_joint is not None:
            m_name = cur.mimic_joint
            if m_name not in joints:
                raise UnsupportedUrdf(f"mimic joint {jn!r} follows undefined joint {m_name!r}")
            if m_name in visited:
                raise UnsupportedUrdf(f"mimic cycle through joint {m_name!r}")
            visited.add(m_name)
            off = off + mult * cur.mimic_offset
            mult = mult * cur.mimic_multiplier
            cur = joints[m_name]
        if cur.name not in act_set:
            raise UnsupportedUrdf(f"mimic joint {jn!r} follows {cur.name!r}, which is not an actuated joint")
        mimic[jn] = (cur.name, mult, off)

    parents_of_joints = {j.parent for j in joints.values()}
    leaf_links = [l for l in link_order if l not in parents_of_joints]

    return UrdfTree(path=path, robot_name=robot_name, links=links, joints=joints, root=root,
                    link_order=link_order, joint_order=joint_order, actuated=actuated,
                    mimic=mimic, leaf_links=leaf_links, parent_joint=parent_joint,
                    inertials=inertials, warnings=warnings)


def sample_ranges(tree: UrdfTree) -> Tuple[np.ndarray, np.ndarray]:
    """Sampling interval per actuated joint (kinserve q order).

    revolute: URDF limits clipped to [-pi, pi]; prismatic: clipped to [-1, 1] m;
    continuous: [-pi, pi]. A missing limit counts as the clip bound. If clipping leaves
    an empty interval (limits entirely beyond the clip), the URDF limits are used as they are.
    """
    lo, hi = [], []
    for jn in tree.actuated:
        j = tree.joints[jn]
        if j.type == "continuous":
            a, b = -math.pi, math.pi
        else:
            c = math.pi if j.type == "revolute" else 1.0
            l = -c if j.lower is None else j.lower
            u = c if j.upper is None else j.upper
            a, b = max(l, -c), min(u, c)
            if a > b:
                a, b = l, u
            if a > b:
                a, b = b, a
        lo.append(a)
        hi.append(b)
    return np.array(lo), np.array(hi)


def joint_values(tree: UrdfTree, q: np.ndarray) -> Dict[str, float]:
    """Value of every actuated and mimic joint for a kinserve q."""
    vals = {jn: float(q[i]) for i, jn in enumerate(tree.actuated)}
    for jn, (master, mult, off) in tree.mimic.items():
        vals[jn] = mult * vals[master] + off
    return vals


# ---------------------------------------------------------------------------------------------
# Independent forward kinematics (numpy only), used by selfcheck.py


def rpy_matrix(rpy) -> np.ndarray:
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def axis_angle(axis, theta) -> np.ndarray:
    x, y, z = axis
    k = np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]])
    return np.eye(3) + math.sin(theta) * k + (1 - math.cos(theta)) * (k @ k)


def homogeneous(R, p) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = p
    return T


def forward_kinematics(tree: UrdfTree, q: np.ndarray) -> Dict[str, np.ndarray]:
    """T_root_link for every link."""
    vals = joint_values(tree, q)
    T = {tree.root: np.eye(4)}
    for jn in tree.joint_order:
        j = tree.joints[jn]
        Tj = T[j.parent] @ homogeneous(rpy_matrix(j.rpy), j.xyz)
        if j.type in ("revolute", "continuous"):
            Tj = Tj @ homogeneous(axis_angle(j.axis, vals[jn]), np.zeros(3))
        elif j.type == "prismatic":
            Tj = Tj @ homogeneous(np.eye(3), j.axis * vals[jn])
        T[j.child] = Tj
    return T
