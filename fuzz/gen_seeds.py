#!/usr/bin/env python3
"""Writes the seed corpora of the kinserve fuzz targets into fuzz/seeds/<target>/.

    python3 fuzz/gen_seeds.py

* urdf, dh: the bundled robots (robots/*.urdf, robots/*.dh.json) plus a few small
  hand-written documents (mimic, prismatic, fixed, errors).
* http_json: one selector byte (bits 0-2 endpoint, bits 3-7 robot index, see
  fuzz_targets/http_json.rs) + a JSON body; the bodies are those of README.md.
* grpc_proto: one selector byte (bits 0-2 method, bits 3-6 robot override, see
  fuzz_targets/grpc_proto.rs) + a protobuf message, hand-encoded below against
  proto/kinserve/v1/kinserve.proto.

Deterministic: the file names are the seeds' sha1 (as libFuzzer names its corpus).
"""

import hashlib
import json
import os
import struct
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
ROBOTS = os.path.join(ROOT, "robots")
SEEDS = os.path.join(HERE, "seeds")


def write(target, data):
    if isinstance(data, str):
        data = data.encode()
    d = os.path.join(SEEDS, target)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, hashlib.sha1(data).hexdigest()), "wb") as f:
        f.write(data)


def robot_names():
    """The bundled robot names as Registry::load_dir names them, sorted (the
    registry is a BTreeMap), then '<id of the first>' and an unknown name: the
    order of kinserve_fuzz::robot_names()."""
    names = []
    for f in sorted(os.listdir(ROBOTS)):
        if f.endswith(".urdf"):
            names.append(f[: -len(".urdf")])
        elif f.endswith(".dh.json"):
            stem = f[: -len(".dh.json")]
            twin = os.path.exists(os.path.join(ROBOTS, stem + ".urdf"))
            names.append(stem + "_dh" if twin else stem)
        elif f.endswith(".mjcf") or f.endswith(".mjcf.xml"):
            stem = f.removesuffix(".xml").removesuffix(".mjcf")
            twin = os.path.exists(os.path.join(ROBOTS, stem + ".urdf"))
            names.append(stem + "_mjcf" if twin else stem)
    names.sort()
    return names + ["<id>", "no_such_robot"]


NAMES = robot_names()

# ---------------------------------------------------------------- urdf, dh

SMALL_URDF = [
    # the urdf-rs crash of the issue (kinserve uses roxmltree, must be an error)
    '<r xmlns="1":=""/>',
    '<robot name="r"/>',
    """<robot name="m"><link name="a"/><link name="b"/><link name="c"/>
<joint name="j1" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
<limit lower="-1" upper="1"/></joint>
<joint name="j2" type="revolute"><parent link="b"/><child link="c"/><axis xyz="0 1 0"/>
<origin xyz="1 0 0" rpy="0 0.5 0"/><limit lower="-1" upper="1"/>
<mimic joint="j1" multiplier="-2" offset="0.1"/></joint></robot>""",
    """<robot name="p"><link name="a"><inertial><origin xyz="0 0 0.1"/><mass value="1"/>
<inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link><link name="b"/>
<link name="t"/>
<joint name="s" type="prismatic"><parent link="a"/><child link="b"/><axis xyz="1 1 0"/>
<limit lower="0" upper="0.5" effort="1" velocity="1"/></joint>
<joint name="f" type="fixed"><parent link="b"/><child link="t"/><origin xyz="0 0 1"/></joint>
<joint name="c" type="continuous"><parent link="t"/><child link="x"/></joint>
<link name="x"/></robot>""",
    """<robot name="x" xmlns:xacro="http://www.ros.org/wiki/xacro"><xacro:macro name="m"/></robot>""",
    """<robot name="cyc"><link name="a"/><link name="b"/>
<joint name="j1" type="continuous"><parent link="a"/><child link="b"/></joint>
<joint name="j2" type="continuous"><parent link="b"/><child link="a"/></joint></robot>""",
]

SMALL_DH = [
    {"name": "one", "convention": "standard",
     "joints": [{"type": "revolute", "a": 1.0, "alpha": 0.0}]},
    {"name": "pm", "convention": "modified", "base_frame": "b", "tool_frame": "t",
     "tool": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0.1], [0, 0, 0, 1]],
     "joints": [{"type": "prismatic", "a": 0.0, "alpha": 1.5707963267948966, "theta": 0.0,
                 "lower": 0.0, "upper": 1.0, "mass": 1.0, "com": [0, 0, 0.1]},
                {"name": "t_fixed", "type": "revolute", "a": 0.5, "alpha": 0.0, "d": 0.2,
                 "offset": 0.3, "lower": -1, "upper": 1, "link": "l2"}]},
]


def gen_models():
    for f in sorted(os.listdir(ROBOTS)):
        path = os.path.join(ROBOTS, f)
        if f.endswith(".urdf"):
            write("urdf", open(path, "rb").read())
        elif f.endswith(".dh.json"):
            write("dh", open(path, "rb").read())
    for u in SMALL_URDF:
        write("urdf", u)
    for d in SMALL_DH:
        write("dh", json.dumps(d))


# ---------------------------------------------------------------- http_json

HTTP_OPS = ["fk", "jacobian", "inverse-velocity", "singularity", "static-torque",
            "compute", "upload"]


def http(op, robot, body):
    sel = HTTP_OPS.index(op) | (NAMES.index(robot) << 3)
    assert sel < 256
    if not isinstance(body, str):
        body = json.dumps(body)
    write("http_json", bytes([sel]) + body.encode())


def gen_http():
    http("fk", "planar_2r", {"q": [[0.3, -1.1], [0, 0]]})
    http("fk", "panda", {"q": [0, -0.5, 0, -2, 0, 1.5, 0.8, 0.02],
                         "frames": ["panda_link8", "panda_hand_tcp"]})
    http("jacobian", "planar_2r", {"q": [[0.3, 0.5]], "rows": ["vx", "vy"], "reference": "base"})
    http("jacobian", "ur5e", {"q": [0, -1.2, 1.5, -1.9, -1.57, 0], "frame": "tool0",
                              "reference": "frame", "point": [0, 0, 0.1]})
    http("inverse-velocity", "ur5e", {"q": [0, -1.2, 1.5, -1.9, -1.57, 0],
                                      "twist": [0, 0, 0, 0.05, 0, 0], "damping": 0.01})
    http("inverse-velocity", "dual_arm", {"q": [0.1] * 17, "frames": ["left_tcp", "right_tcp"],
                                          "rows": ["vx", "vy", "vz"],
                                          "twist": [0, 0, 0.1, 0, 0, -0.1]})
    http("inverse-velocity", "planar_2r", {"q": [[0.4, 0.0]], "twist": [[0.1, 0.2]],
                                           "rows": ["vx", "vy"], "nullspace": [1, 1],
                                           "rank_tolerance": 0.001})
    http("singularity", "planar_2r", {"q": [[0.4, 0.0], [0.4, 1.0]], "rows": ["vx", "vy"]})
    http("singularity", "puma560", {"q": [0, 0, 0, 0, 0, 0], "threshold": 0.01,
                                    "reference": "frame"})
    http("static-torque", "panda", {"q": [0, -0.5, 0, -2, 0, 1.5, 0.8, 0.02],
                                    "frame": "panda_link8", "wrench": [0, 0, 0, 0, 0, -10],
                                    "gravity": True})
    http("static-torque", "planar_2r_dh", {"q": [0.1, 0.2], "gravity": [0, -9.81, 0]})
    http("compute", "ur5e", {"q": [[0, -1.2, 1.5, -1.9, -1.57, 0]], "fk": {},
                             "jacobian": {"frame": "tool0"}, "singularity": {},
                             "static_torque": {}})
    http("compute", "scara", {"q": [0, 0, 0.1, 0], "fk": {}, "inverse_velocity":
                              {"twist": [0, 0, 0, 0.1, 0, 0]}})
    http("upload", "planar_2r", {"name": "my3r",
                                 "urdf": open(os.path.join(ROBOTS, "planar_3r.urdf")).read()})
    http("upload", "planar_2r", {"name": "puma",
                                 "dh": json.load(open(os.path.join(ROBOTS, "puma560.dh.json")))})
    http("upload", "planar_2r", {"name": "one", "dh": json.dumps(SMALL_DH[0]), "replace": True})


# ---------------------------------------------------------------- grpc_proto


def varint(n):
    out = bytearray()
    while True:
        b = n & 0x7F
        n >>= 7
        if n:
            out.append(b | 0x80)
        else:
            out.append(b)
            return bytes(out)


def key(field, wire):
    return varint(field << 3 | wire)


def s(field, v):  # string / bytes / sub-message
    if isinstance(v, str):
        v = v.encode()
    return key(field, 2) + varint(len(v)) + v


def u(field, v):  # uint32 / uint64 / enum / bool
    return key(field, 0) + varint(int(v))


def d(field, v):  # optional double
    return key(field, 1) + struct.pack("<d", v)


def doubles(field, vs):  # packed repeated double
    return s(field, b"".join(struct.pack("<d", x) for x in vs))


def strings(field, vs):
    return b"".join(s(field, x) for x in vs)


GRPC = {"compute": 0, "stream": 1, "upload": 2, "fk": 3, "jacobian": 4,
        "inverse_velocity": 5, "singularity": 6, "static_torque": 7}


def grpc(method, msg, override=0, timeout=False):
    sel = GRPC[method] | (override << 3) | (0x80 if timeout else 0)
    write("grpc_proto", bytes([sel]) + msg)


def gen_grpc():
    fk = s(1, "planar_2r") + doubles(2, [0.3, -1.1, 0, 0]) + u(3, 2)
    grpc("fk", fk)
    grpc("fk", s(1, "panda") + doubles(2, [0, -0.5, 0, -2, 0, 1.5, 0.8, 0.02])
         + strings(4, ["panda_link8", "panda_hand_tcp"]), timeout=True)
    grpc("jacobian", s(1, "ur5e") + doubles(2, [0, -1.2, 1.5, -1.9, -1.57, 0]) + s(4, "tool0")
         + u(5, 2) + doubles(7, [0, 0, 0.1]))
    grpc("jacobian", s(1, "planar_2r") + doubles(2, [0.3, 0.5]) + u(3, 1)
         + strings(6, ["vx", "vy"]) + u(5, 1))
    grpc("inverse_velocity", s(1, "ur5e") + doubles(2, [0, -1.2, 1.5, -1.9, -1.57, 0])
         + doubles(8, [0, 0, 0, 0.05, 0, 0]) + d(10, 0.01))
    grpc("inverse_velocity", s(1, "dual_arm") + doubles(2, [0.1] * 17)
         + strings(5, ["left_tcp", "right_tcp"]) + strings(6, ["vx", "vy", "vz"])
         + doubles(8, [0, 0, 0.1, 0, 0, -0.1]) + u(9, 1) + doubles(12, [0.0] * 17)
         + d(11, 1e-4))
    grpc("singularity", s(1, "planar_2r") + doubles(2, [0.4, 0.0, 0.4, 1.0]) + u(3, 2)
         + strings(5, ["vx", "vy"]) + d(7, 1e-3))
    grpc("static_torque", s(1, "panda") + doubles(2, [0, -0.5, 0, -2, 0, 1.5, 0.8, 0.02])
         + doubles(4, [0, 0, 0, 0, 0, -10]) + s(6, "panda_link8")
         + s(8, u(1, 3) + doubles(2, [0, 0, -9.81])))
    grpc("static_torque", s(1, "planar_2r_dh") + doubles(2, [0.1, 0.2]) + s(8, u(1, 2)))
    # ComputeRequest: every part
    compute = (s(1, "ur5e") + doubles(2, [0, -1.2, 1.5, -1.9, -1.57, 0]) + u(3, 1)
               + s(4, b"") + s(5, s(1, "tool0")) + s(6, doubles(5, [0, 0, 0, 0.1, 0, 0]))
               + s(7, b"") + s(8, b""))
    grpc("compute", compute)
    grpc("compute", s(1, "planar_2r") + doubles(2, [0.3, -1.1]) + s(4, strings(1, ["tip"]))
         + s(7, strings(2, ["vx", "vy"]) + u(3, 2) + d(4, 0.01)))
    # Stream: settings, then per-message inputs
    settings = s(1, "planar_2r") + s(4, b"") + s(6, strings(3, ["vx", "vy"]))
    m1 = s(1, settings) + doubles(2, [0.1, 0.2]) + doubles(4, [0.1, 0.0]) + u(10, 1)
    m2 = doubles(2, [0.3, 0.4, 0.5, 0.6]) + u(3, 2) + doubles(4, [0.0, 0.1, 0.1, 0.0])
    m2 += u(5, 2) + u(10, 2)
    m3 = s(1, s(1, "panda") + s(8, s(5, u(1, 3)))) + doubles(2, [0.0] * 8) + u(10, 3)
    grpc("stream", b"".join(varint(len(m)) + m for m in (m1, m2, m3)))
    grpc("stream", varint(len(m2)) + m2)  # no settings: INVALID_ARGUMENT
    # Upload
    grpc("upload", s(1, "my3r") + s(2, open(os.path.join(ROBOTS, "planar_3r.urdf")).read()))
    grpc("upload", s(1, "puma") + s(3, open(os.path.join(ROBOTS, "puma560.dh.json")).read())
         + u(4, 1))
    grpc("upload", s(1, "one") + s(3, json.dumps(SMALL_DH[0])))
    grpc("upload", s(1, "m") + s(2, SMALL_URDF[2]))


def main():
    gen_models()
    gen_http()
    gen_grpc()
    for t in sorted(os.listdir(SEEDS)):
        print(t, len(os.listdir(os.path.join(SEEDS, t))), "seeds", file=sys.stderr)


if __name__ == "__main__":
    main()
