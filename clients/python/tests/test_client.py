"""The client against a real kinserve (see conftest.py): closed forms of the notes'
2R arm, HTTP against gRPC, errors, the model cache."""

from __future__ import annotations

import math
from typing import Any, Callable, Dict, List, Tuple, Union

import numpy as np
import pytest

import kinserve
from conftest import REPO

Client = Union[kinserve.HttpClient, kinserve.GrpcClient]

# The planar 2R arm of the notes (robots/planar_2r.urdf).
A1, A2 = 1.0, 0.8
M1, M2 = 2.0, 1.5


def q2r(b: int = 7, seed: int = 3) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.uniform(-math.pi, math.pi, size=(b, 2))


def random_q(client: Client, robot: str, b: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    joints = client.robot(robot).joints
    lo = np.array([j.lower if j.lower is not None else -math.pi for j in joints])
    hi = np.array([j.upper if j.upper is not None else math.pi for j in joints])
    return lo + (hi - lo) * rng.uniform(size=(b, len(joints)))


# ------------------------------------------------------------------ the model cache

def test_robots_are_listed_and_described(client: Client) -> None:
    names = [r.name for r in client.robots()]
    assert names == sorted(names)
    assert {"planar_2r", "panda", "ur5e"} <= set(names)
    r = client.robot("planar_2r")
    assert r.dof == 2 and r.bundled and r.format == "urdf"
    assert [j.name for j in r.joints] == ["joint1", "joint2"]
    assert r.joints[0].type == "revolute"
    assert r.joints[0].lower == pytest.approx(-math.pi)
    assert r.tips == ["tip"]
    assert r.mass == pytest.approx(M1 + M2)
    assert r.id.startswith("sha256:")
    assert client.robot(r.id) == r, "a robot is addressable by its content id"


def test_descriptions_agree_across_transports(http: kinserve.HttpClient, grpc: kinserve.GrpcClient) -> None:
    assert http.robots() == grpc.robots()


def test_joints_carry_the_models_velocity_and_effort_limits(client: Client) -> None:
    # robots/panda.urdf: <limit effort velocity> from the Franka data sheet.
    panda = client.robot("panda")
    arm = [j for j in panda.joints if j.name.startswith("panda_joint")]
    assert [j.velocity_limit for j in arm] == [2.175] * 4 + [2.61] * 3
    assert [j.effort_limit for j in arm] == [87.0] * 4 + [12.0] * 3
    assert all(isinstance(j.velocity_limit, float) and isinstance(j.effort_limit, float) for j in panda.joints)
    two = client.robot("planar_2r")
    assert [(j.velocity_limit, j.effort_limit) for j in two.joints] == [(2.0, 100.0)] * 2
    # A DH table without `velocity` / `effort` gives none: None, not 0.
    dh = client.robot("planar_2r_dh")
    assert dh.format == "dh"
    assert all(j.velocity_limit is None and j.effort_limit is None for j in dh.joints)
    assert all(j.lower is not None for j in dh.joints), "the limits that are given still are"


def test_upload_and_delete_round_trip(client: Client, http: kinserve.HttpClient, grpc: kinserve.GrpcClient) -> None:
    name = f"py_3r_{type(client).__name__}"
    urdf = (REPO / "robots" / "planar_3r.urdf").read_text()
    up = client.upload(name, urdf=urdf)
    assert up.created and up.outcome == "created"
    assert up.robot.name == name and up.robot.dof == 3 and not up.robot.bundled
    again = client.upload(name, urdf=urdf)
    assert again.outcome == "unchanged" and not again.created
    assert again.robot.id == up.robot.id
    # Both transports see the same cache.
    assert http.robot(name) == grpc.robot(name) == up.robot
    fk = client.fk(name, np.zeros(3))
    assert fk.poses.shape == (1, 4, 4)

    other = (REPO / "robots" / "planar_2r.urdf").read_text()
    with pytest.raises(kinserve.AlreadyExists) as e:
        client.upload(name, urdf=other)
    assert name in e.value.message
    replaced = client.upload(name, urdf=other, replace=True)
    assert replaced.outcome == "replaced" and replaced.robot.dof == 2

    gone = client.delete(name)
    assert gone.name == name and gone.id == replaced.robot.id
    with pytest.raises(kinserve.NotFound) as e:
        client.robot(name)
    assert name in e.value.message


def test_dh_upload(client: Client) -> None:
    name = f"py_puma_{type(client).__name__}"
    dh = (REPO / "robots" / "puma560.dh.json").read_text()
    up = client.upload(name, dh=dh)
    assert up.robot.format == "dh" and up.robot.dof == 6
    client.delete(name)


def test_mjcf_upload(client: Client) -> None:
    name = f"py_ur5e_mjcf_{type(client).__name__}"
    mjcf = (REPO / "robots" / "ur5e.mjcf").read_text()
    up = client.upload(name, mjcf=mjcf)
    assert up.robot.format == "mjcf" and up.robot.dof == 6 and up.robot.tips == ["tool0"]
    q = np.array([0.1, -1.2, 1.5, -1.9, -1.57, 0.3])
    np.testing.assert_allclose(client.fk(name, q).poses, client.fk("ur5e", q).poses, atol=1e-12)
    client.delete(name)
    with pytest.raises(kinserve.InvalidArgument, match="joint `root`"):
        client.upload(name, mjcf=mjcf.replace('<joint name="shoulder_pan_joint" axis="0 1 0"/>',
                                              '<freejoint name="root"/>'))
    with pytest.raises(kinserve.KinserveError, match="exactly one"):
        client.upload(name, mjcf=mjcf, urdf="<robot/>")


def test_admin_token_is_needed(server: Any) -> None:
    urdf = (REPO / "robots" / "planar_3r.urdf").read_text()
    for c in (kinserve.HttpClient(server.http_url), kinserve.GrpcClient(server.grpc_target)):
        with c:
            with pytest.raises(kinserve.Unauthenticated) as e:
                c.upload("py_no_token", urdf=urdf)
            assert "token" in e.value.message
    with kinserve.HttpClient(server.http_url, admin_token="wrong") as c:
        with pytest.raises(kinserve.Unauthenticated, match="wrong admin token"):
            c.delete("planar_2r")


# ------------------------------------------------------------------ closed forms (2R arm)

def test_fk_matches_the_2r_closed_form(client: Client) -> None:
    q = q2r()
    fk = client.fk("planar_2r", q)
    assert fk.frames == ["tip"]
    assert fk.poses.shape == (len(q), 1, 4, 4) and fk.poses.dtype == np.float64
    q1, q2 = q[:, 0], q[:, 1]
    x = A1 * np.cos(q1) + A2 * np.cos(q1 + q2)
    y = A1 * np.sin(q1) + A2 * np.sin(q1 + q2)
    T = fk.poses[:, 0]
    np.testing.assert_allclose(T[:, 0, 3], x, atol=1e-14)
    np.testing.assert_allclose(T[:, 1, 3], y, atol=1e-14)
    np.testing.assert_allclose(T[:, 2, 3], 0.0, atol=1e-14)
    np.testing.assert_allclose(T[:, 0, 0], np.cos(q1 + q2), atol=1e-14)
    np.testing.assert_allclose(T[:, 1, 0], np.sin(q1 + q2), atol=1e-14)
    np.testing.assert_array_equal(T[:, 3], np.tile([0.0, 0.0, 0.0, 1.0], (len(q), 1)))


def test_srdf_states_and_groups(client: Client) -> None:
    panda = client.robot("panda")
    assert [g.name for g in panda.groups] == ["arm", "hand", "arm_and_hand"]
    assert panda.groups[0].tip == "panda_hand_tcp" and panda.passive_joints == ["panda_finger_joint2"]
    ready = next(st for st in panda.states if st.name == "ready")
    np.testing.assert_array_equal(client.fk("panda", "ready").poses, client.fk("panda", ready.q).poses)
    bent = np.array(ready.q)
    bent[3] = -2.0
    np.testing.assert_array_equal(
        client.fk("panda", {"panda_joint4": -2.0}, fill_from="ready").poses, client.fk("panda", bent).poses
    )
    with pytest.raises(kinserve.InvalidArgument, match="did you mean `ready`"):
        client.fk("panda", "reddy")
    urdf = (REPO / "robots" / "planar_2r.urdf").read_text()
    srdf = (
        '<robot name="planar_2r"><group name="arm"><joint name="joint1"/></group>'
        '<group_state name="up" group="arm"><joint name="joint1" value="0.5"/></group_state></robot>'
    )
    up = client.upload("py_2r_srdf", urdf=urdf, srdf=srdf, replace=True)
    assert [st.name for st in up.robot.states] == ["up"]
    np.testing.assert_array_equal(client.fk("py_2r_srdf", "up").poses, client.fk("planar_2r", [0.5, 0.0]).poses)
    with pytest.raises(kinserve.InvalidArgument, match="invalid SRDF"):
        client.upload("py_2r_bad", urdf=urdf, srdf='<robot name="other"/>')
    extra = '<robot name="planar_2r"><group name="arm"><joint name="joint1"/><joint name="joint9"/></group></robot>'
    with pytest.raises(kinserve.InvalidArgument, match="joint9"):
        client.upload("py_2r_lenient", urdf=urdf, srdf=extra)
    lenient = client.upload("py_2r_lenient", urdf=urdf, srdf=extra, srdf_lenient=True, replace=True)
    assert len(lenient.robot.warnings) == 1 and "joint9" in lenient.robot.warnings[0]
    assert lenient.robot.groups[0].joints == ["joint1"]


def test_joints_by_name(client: Client) -> None:
    q = random_q(client, "panda", 3, seed=43)
    names = [j.name for j in client.robot("panda").joints]
    order = [7, 3, 0, 5, 1, 6, 2, 4]
    want = client.jacobian("panda", q, frame="panda_hand_tcp").jacobians
    got = client.jacobian("panda", q[:, order], frame="panda_hand_tcp", joint_names=[names[i] for i in order])
    np.testing.assert_array_equal(got.jacobians, want)
    one = client.fk("panda", {names[i]: float(q[0, i]) for i in reversed(range(8))})
    np.testing.assert_array_equal(one.poses, client.fk("panda", q[0]).poses)
    arm = {names[i]: float(q[0, i]) for i in range(7)}
    with pytest.raises(kinserve.InvalidArgument, match="panda_finger_joint1"):
        client.fk("panda", arm)
    mid = q[0].copy()
    mid[7] = 0.02
    np.testing.assert_array_equal(client.fk("panda", arm, fill_from="middle").poses, client.fk("panda", mid).poses)
    c = client.compute("panda", arm, fill_from="middle", fk={})
    assert c.fk is not None
    np.testing.assert_array_equal(c.fk.poses, client.fk("panda", mid).poses)
    with pytest.raises(kinserve.InvalidArgument, match="did you mean `panda_joint1`"):
        client.fk("panda", {"panda_joint9": 0.1}, fill_from="middle")
    v = client.inverse_velocity("panda", q, frame="panda_hand_tcp", twist=[0, 0, 0, 0.1, 0, 0])
    assert v.joint_names == names


def test_xyzquat_poses_are_the_matrices(client: Client) -> None:
    q = random_q(client, "panda", 4, seed=41)
    m = client.fk("panda", q, frames=["panda_hand_tcp", "panda_link8"])
    x = client.fk("panda", q, frames=["panda_hand_tcp", "panda_link8"], pose_format="xyzquat")
    assert (m.pose_format, x.pose_format, x.poses.shape) == ("matrix", "xyzquat", (4, 2, 7))
    np.testing.assert_array_equal(x.poses[..., :3], m.poses[..., :3, 3])
    w, v = x.poses[..., 3], x.poses[..., 4:]
    assert (w >= 0).all()
    # R = (w² - |v|²) I + 2 v vᵀ + 2 w [v]×
    for b in range(4):
        for k in range(2):
            qw, qv = w[b, k], v[b, k]
            skew = np.array([[0, -qv[2], qv[1]], [qv[2], 0, -qv[0]], [-qv[1], qv[0], 0]])
            r = (qw**2 - qv @ qv) * np.eye(3) + 2 * np.outer(qv, qv) + 2 * qw * skew
            np.testing.assert_allclose(r, m.poses[b, k, :3, :3], atol=1e-15)
    c = client.compute("panda", q, fk={"frames": ["panda_hand_tcp"], "pose_format": "xyzquat"})
    assert c.fk is not None
    np.testing.assert_array_equal(c.fk.poses, x.poses[:, :1])
    with pytest.raises(kinserve.InvalidArgument, match="pose_format"):
        client.fk("panda", q, pose_format="euler")
    # relative_to: T_B^-1 T_A of the base poses
    both = client.fk("panda", q, frames=["panda_hand_tcp", "panda_link4"])
    rel = client.fk("panda", q, frames=["panda_hand_tcp"], relative_to="panda_link4")
    assert rel.relative_to == "panda_link4" and both.relative_to is None
    want = np.linalg.inv(both.poses[:, 1]) @ both.poses[:, 0]
    np.testing.assert_allclose(rel.poses[:, 0], want, atol=1e-14)


def test_a_single_configuration_is_answered_unbatched(client: Client) -> None:
    q = np.array([0.3, -1.1])
    fk = client.fk("planar_2r", q, frames=["tip", "link1"])
    assert fk.frames == ["tip", "link1"] and fk.poses.shape == (2, 4, 4)
    batched = client.fk("planar_2r", q[None, :], frames=["tip", "link1"])
    np.testing.assert_array_equal(batched.poses[0], fk.poses)
    j = client.jacobian("planar_2r", q)
    assert j.jacobians.shape == (6, 2)
    s = client.singularity("planar_2r", q, rows=["vx", "vy"])
    assert s.singular_values.shape == (2,) and np.ndim(s.manipulability) == 0
    assert isinstance(s.singular, (bool, np.bool_))
    v = client.inverse_velocity("planar_2r", q, [0.0, 0.0, 0.0, 0.1, 0.0, 0.0])
    assert v.qdot.shape == (2,) and np.ndim(v.rank) == 0 and int(v.rank) == 2
    t = client.static_torque("planar_2r", q)
    assert t.torque.shape == (2,)
    fv = client.frame_velocity("planar_2r", q, [0.5, -0.2], frames=["tip", "link1"])
    assert fv.frames == ["tip", "link1"] and fv.twists.shape == (2, 6)
    d = client.jacobian_derivative("planar_2r", q, [0.5, -0.2], rows=["vx", "vy"])
    assert d.jacobian_derivatives.shape == (2, 2) and d.drift.shape == (2,)


def test_joint_values_outside_their_limits_are_reported_refused_or_ignored(client: Client) -> None:
    # panda_joint4 in [-3.07, -0.07]: -120 (degrees sent as radians) is far outside.
    q = np.array([[0.0, 0.0, 0.0, -120.0, 0.0, 1.5, 0.0, 0.02], [0.0, 0.0, 0.0, -1.5, 0.0, 1.5, 0.0, 0.02]])
    r = client.fk("panda", q)
    assert r.out_of_limits_total == 1
    (v,) = r.out_of_limits
    assert (v.configuration, v.joint, v.value) == (0, "panda_joint4", -120.0)
    assert v.lower == pytest.approx(-3.0718, abs=1e-4) and v.upper == pytest.approx(-0.0698, abs=1e-4)
    c = client.compute("panda", q, jacobian={"frame": "panda_hand_tcp"})
    assert c.out_of_limits_total == 1 and c.out_of_limits[0].joint == "panda_joint4"
    assert client.jacobian("panda", q[1], frame="panda_hand_tcp").out_of_limits == []
    assert client.fk("panda", q, limits="ignore").out_of_limits_total == 0
    with pytest.raises(kinserve.InvalidArgument, match=r"q\[0\]\[3\].*-120° would be -2.094395 rad"):
        client.fk("panda", q, limits="error")
    with pytest.raises(kinserve.InvalidArgument, match="limits"):
        client.singularity("panda", q, frame="panda_hand_tcp", limits="sometimes")


def test_jacobian_and_determinant_match_the_2r_closed_form(client: Client) -> None:
    q = q2r()
    q1, q2 = q[:, 0], q[:, 1]
    j = client.jacobian("planar_2r", q, rows=["vx", "vy"])
    assert j.rows == ["vx", "vy"] and j.columns == ["joint1", "joint2"]
    assert j.frame == "tip" and j.reference == "base"
    assert j.jacobians.shape == (len(q), 2, 2)
    s1, c1, s12, c12 = np.sin(q1), np.cos(q1), np.sin(q1 + q2), np.cos(q1 + q2)
    expected = np.stack(
        [
            np.stack([-A1 * s1 - A2 * s12, -A2 * s12], axis=-1),
            np.stack([A1 * c1 + A2 * c12, A2 * c12], axis=-1),
        ],
        axis=1,
    )
    np.testing.assert_allclose(j.jacobians, expected, atol=1e-14)
    full = client.jacobian("planar_2r", q)
    assert full.jacobians.shape == (len(q), 6, 2)
    np.testing.assert_array_equal(full.jacobians[:, 2], np.ones((len(q), 2)))  # wz = 1, 1

    s = client.singularity("planar_2r", q, rows=["vx", "vy"])
    assert s.determinant is not None
    np.testing.assert_allclose(s.determinant, A1 * A2 * np.sin(q2), atol=1e-14)
    np.testing.assert_allclose(s.manipulability, np.abs(A1 * A2 * np.sin(q2)), atol=1e-14)
    assert s.singular_values.shape == (len(q), 2)


def test_the_stretched_arm_is_singular(client: Client) -> None:
    s = client.singularity("planar_2r", [[0.4, 0.0], [0.4, 1.0]], rows=["vx", "vy"])
    assert s.singular.tolist() == [True, False]
    assert s.condition_number[0] == math.inf and math.isfinite(s.condition_number[1])
    # The stretched arm cannot move along itself: the lost direction is radial.
    np.testing.assert_allclose(np.abs(s.lost_direction[0]), [math.cos(0.4), math.sin(0.4)], atol=1e-12)


def test_inverse_velocity_realises_the_twist(client: Client) -> None:
    q = np.array([[0.3, 1.2], [-0.5, 2.0]])
    v = np.array([[0.1, -0.2], [0.0, 0.3]])
    r = client.inverse_velocity("planar_2r", q, v, rows=["vx", "vy"])
    assert r.qdot.shape == (2, 2) and r.rank.tolist() == [2, 2]
    J = client.jacobian("planar_2r", q, rows=["vx", "vy"]).jacobians
    np.testing.assert_allclose(np.einsum("bij,bj->bi", J, r.qdot), v, atol=1e-12)
    np.testing.assert_allclose(r.residual, 0.0, atol=1e-12)
    damped = client.inverse_velocity("planar_2r", q, v[0], rows=["vx", "vy"], damping=0.1)
    assert damped.damping == 0.1
    expected = np.stack([Jb.T @ np.linalg.solve(Jb @ Jb.T + 0.01 * np.eye(2), v[0]) for Jb in J])
    np.testing.assert_allclose(damped.qdot, expected, atol=1e-12)


def test_static_torque_matches_the_2r_closed_form(client: Client) -> None:
    q = q2r()
    q1, q2 = q[:, 0], q[:, 1]
    # Gravity in the arm's plane (the default -z is perpendicular to it: no torque).
    g = 9.81
    t = client.static_torque("planar_2r", q, gravity=[0.0, -g, 0.0])
    assert t.gravity is not None and t.gravity.tolist() == [0.0, -g, 0.0]
    tau1 = g * (M1 * 0.5 * np.cos(q1) + M2 * (A1 * np.cos(q1) + 0.4 * np.cos(q1 + q2)))
    tau2 = g * M2 * 0.4 * np.cos(q1 + q2)
    np.testing.assert_allclose(t.torque, np.stack([tau1, tau2], axis=-1), atol=1e-12)
    assert t.gravity_torque is not None
    np.testing.assert_array_equal(t.gravity_torque, t.torque)
    default = client.static_torque("planar_2r", q)
    np.testing.assert_allclose(default.torque, 0.0, atol=1e-12)

    # A force at the tip, no gravity: tau = J_v^T f.
    w = np.array([0.0, 0.0, 0.0, 2.0, -1.0, 0.0])
    tw = client.static_torque("planar_2r", q, wrench=w)
    assert tw.frame == "tip" and tw.gravity_torque is None
    Jv = client.jacobian("planar_2r", q, rows=["vx", "vy"]).jacobians
    np.testing.assert_allclose(tw.torque, np.einsum("bij,i->bj", Jv, w[3:5]), atol=1e-12)


def test_payload_limits_and_capacity_match_the_2r_closed_form(client: Client) -> None:
    q = q2r()
    q1, q2 = q[:, 0], q[:, 1]
    g, m = 9.81, 1.7
    limits = np.array([60.0, 25.0])
    t = client.static_torque(
        "planar_2r", q, gravity=[0.0, -g, 0.0], payload={"mass": m}, effort_limits=limits, payload_capacity={}
    )
    # A point mass at the tip: tau_p = m g (a1 cos q1 + a2 cos(q1 + q2), a2 cos(q1 + q2)).
    c1, c12 = np.cos(q1), np.cos(q1 + q2)
    u = g * np.stack([A1 * c1 + A2 * c12, A2 * c12], axis=-1)
    assert t.payload_torque is not None and t.gravity_torque is not None
    np.testing.assert_allclose(t.payload_torque, m * u, atol=1e-12)
    np.testing.assert_array_equal(t.torque, t.gravity_torque + t.payload_torque)
    assert t.load_ratio is not None and t.max_load_ratio is not None and t.within_limits is not None
    np.testing.assert_allclose(t.load_ratio, np.abs(t.torque) / limits, rtol=1e-15)
    np.testing.assert_array_equal(t.max_load_ratio, t.load_ratio.max(axis=1))
    np.testing.assert_array_equal(t.within_limits, t.max_load_ratio <= 1.0)
    assert t.limiting_joint == [["joint1", "joint2"][i] for i in t.load_ratio.argmax(axis=1)]
    # The capacity: the largest extra mass with |tau + m u| <= limits (closed form).
    assert t.payload_capacity is not None and t.capacity_joint is not None
    for b in range(len(q)):
        tau = t.torque[b]
        if t.max_load_ratio[b] > 1.0:
            assert t.payload_capacity[b] == 0.0
            continue
        bounds = [
            (limits[i] - tau[i]) / u[b, i] if u[b, i] > 0 else (limits[i] + tau[i]) / -u[b, i] if u[b, i] < 0 else math.inf
            for i in range(2)
        ]
        assert t.payload_capacity[b] == pytest.approx(min(bounds), rel=1e-12)
        assert t.capacity_joint[b] == ["joint1", "joint2"][int(np.argmin(bounds))]
    # Gravity along the joint axes (the default): no torque per kilogram, unbounded.
    one = client.static_torque("planar_2r", q[0], payload={"mass": m}, effort_limits=True, payload_capacity={})
    assert one.payload_capacity == math.inf and one.capacity_joint is None
    assert isinstance(one.limiting_joint, str)
    with pytest.raises(kinserve.InvalidArgument, match="payload"):
        client.static_torque("planar_2r", q, payload={"mass": m}, gravity=False)
    with pytest.raises(kinserve.InvalidArgument, match=r"effort_limits\[1\]"):
        client.static_torque("planar_2r", q, effort_limits=[10.0, 0.0])


def test_capacity_for_a_given_load_is_its_largest_multiple(client: Client) -> None:
    q = q2r()
    q1, q2 = q[:, 0], q[:, 1]
    limits = np.array([30.0, 12.0])
    # A unit push along the tip's own y axis (frame axes), no gravity: that axis is
    # (-sin(q1+q2), cos(q1+q2)), so u = -J_v^T y = (-a1 cos q2 - a2, -a2) per newton.
    t = client.static_torque(
        "planar_2r",
        q,
        gravity=False,
        effort_limits=limits,
        payload_capacity={"frame": "tip", "load": [0.0, 1.0, 0.0], "reference": "frame"},
    )
    u = np.stack([-(A1 * np.cos(q2) + A2), np.full_like(q2, -A2)], axis=-1)
    want = np.min(limits / np.abs(u), axis=1)
    assert t.payload_capacity is not None and t.capacity_joint is not None
    np.testing.assert_allclose(t.payload_capacity, want, rtol=1e-12)
    assert t.capacity_joint == [["joint1", "joint2"][int(i)] for i in np.argmin(limits / np.abs(u), axis=1)]
    # The same push in base axes: the same multiples.
    y = np.stack([-np.sin(q1 + q2), np.cos(q1 + q2)], axis=-1)
    for b in range(len(q)):
        one = client.static_torque(
            "planar_2r", q[b], gravity=False, effort_limits=limits,
            payload_capacity={"frame": "tip", "load": [y[b, 0], y[b, 1], 0.0]},
        )
        assert one.payload_capacity == pytest.approx(want[b], rel=1e-12)
    with pytest.raises(kinserve.InvalidArgument, match=r"payload_capacity\.load"):
        client.static_torque("planar_2r", q, effort_limits=limits, payload_capacity={"load": [0.0, 0.0]})
    with pytest.raises(kinserve.InvalidArgument, match=r"payload_capacity\.reference"):
        client.static_torque(
            "planar_2r", q, effort_limits=limits, payload_capacity={"load": [1.0, 0.0, 0.0], "reference": "tool"}
        )


def test_payload_answers_agree_bit_for_bit(http: kinserve.HttpClient, grpc: kinserve.GrpcClient) -> None:
    q = random_q(http, "panda", 5, seed=31)
    kw: Dict[str, Any] = dict(
        frame="panda_link8",
        wrench=[0.0, 0.0, 0.0, 1.0, 2.0, -15.0],
        payload={"mass": 2.0, "com": [0.0, 0.0, 0.05]},
        effort_limits=True,
        payload_capacity={"com": [0.0, 0.0, 0.1]},
    )
    a, b = http.static_torque("panda", q, **kw), grpc.static_torque("panda", q, **kw)
    pushed = dict(kw, payload_capacity={"com": [0.0, 0.0, 0.1], "load": [0.1, 0.0, 0.0, 0.0, 0.0, 1.0], "reference": "frame"})
    pa, pb_ = http.static_torque("panda", q, **pushed), grpc.static_torque("panda", q, **pushed)
    np.testing.assert_array_equal(pa.payload_capacity, pb_.payload_capacity)
    assert pa.capacity_joint == pb_.capacity_joint
    for name in ("torque", "gravity_torque", "payload_torque", "load_ratio", "max_load_ratio", "payload_capacity"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert a.limiting_joint == b.limiting_joint and a.capacity_joint == b.capacity_joint
    np.testing.assert_array_equal(a.within_limits, b.within_limits)


# ------------------------------------------------------------------ velocities (q, q̇)

_VELOCITY_CASES = [("planar_2r", "tip"), ("panda", "panda_link8"), ("ur5e", "tool0"), ("dual_arm", "left_tcp")]


@pytest.mark.parametrize("robot,frame", _VELOCITY_CASES)
def test_frame_velocity_is_the_jacobian_times_qdot(client: Client, robot: str, frame: str) -> None:
    q = random_q(client, robot, 6, seed=21)
    qdot = np.random.default_rng(22).normal(size=q.shape)
    tips = client.robot(robot).tips
    frames = [frame] + [t for t in tips if t != frame][:1]
    for reference in ("base", "frame"):
        for qd in (qdot, qdot[0]):  # one row per configuration, or one for all
            r = client.frame_velocity(robot, q, qd, frames=frames, reference=reference)
            assert r.frames == frames and r.reference == reference
            assert r.twists.shape == (len(q), len(frames), 6) and r.twists.dtype == np.float64
            for k, f in enumerate(frames):
                J = client.jacobian(robot, q, frame=f, reference=reference).jacobians
                expected = np.einsum("bij,bj->bi", J, np.broadcast_to(qd, q.shape))
                np.testing.assert_allclose(r.twists[:, k], expected, rtol=0, atol=1e-12)
    # Default: every tip, base axes.
    default = client.frame_velocity(robot, q, qdot)
    assert default.frames == tips and default.reference == "base"
    assert default.twists.shape == (len(q), len(tips), 6)
    # q̇ = 0 moves nothing.
    still = client.frame_velocity(robot, q[0], np.zeros(q.shape[1]), frames=[frame])
    assert still.twists.shape == (1, 6)
    np.testing.assert_array_equal(still.twists, 0.0)


@pytest.mark.parametrize("robot,frame", _VELOCITY_CASES)
def test_jacobian_derivative_is_the_derivative_of_the_jacobian_along_qdot(
    client: Client, robot: str, frame: str
) -> None:
    q = random_q(client, robot, 6, seed=31)
    qdot = np.random.default_rng(32).normal(size=q.shape)
    h = 1e-6
    for kw in (
        dict(frame=frame),
        dict(frame=frame, reference="frame"),
        dict(frame=frame, rows=["vz", "wx", "vx"], point=[0.05, -0.02, 0.1]),
        dict(frame=frame, reference="frame", point=[0.05, -0.02, 0.1]),
    ):
        opts: Dict[str, Any] = kw
        r = client.jacobian_derivative(robot, q, qdot, **opts)
        J = client.jacobian(robot, q, **opts)
        assert r.frame == J.frame == frame and r.reference == J.reference
        assert r.rows == J.rows and r.columns == J.columns
        m, n = len(r.rows), q.shape[1]
        assert r.jacobian_derivatives.shape == (len(q), m, n) and r.drift.shape == (len(q), m)
        plus = client.jacobian(robot, q + h * qdot, **opts).jacobians
        minus = client.jacobian(robot, q - h * qdot, **opts).jacobians
        np.testing.assert_allclose(r.jacobian_derivatives, (plus - minus) / (2 * h), rtol=0, atol=1e-6, err_msg=str(kw))
        np.testing.assert_allclose(
            r.drift, np.einsum("bij,bj->bi", r.jacobian_derivatives, qdot), rtol=0, atol=1e-12, err_msg=str(kw)
        )
    # One q̇ for every configuration is that row repeated.
    one = client.jacobian_derivative(robot, q, qdot[0], frame=frame)
    rows = client.jacobian_derivative(robot, q, np.tile(qdot[0], (len(q), 1)), frame=frame)
    np.testing.assert_array_equal(one.jacobian_derivatives, rows.jacobian_derivatives)
    np.testing.assert_array_equal(one.drift, rows.drift)


def test_jacobian_derivative_matches_the_2r_closed_form(client: Client) -> None:
    q = q2r()
    qdot = np.random.default_rng(5).normal(size=q.shape)
    q1, q12 = q[:, 0], q[:, 0] + q[:, 1]
    w1, w12 = qdot[:, 0], qdot[:, 0] + qdot[:, 1]
    r = client.jacobian_derivative("planar_2r", q, qdot, rows=["vx", "vy"])
    assert r.frame == "tip" and r.reference == "base" and r.columns == ["joint1", "joint2"]
    c1, s1, c12, s12 = np.cos(q1), np.sin(q1), np.cos(q12), np.sin(q12)
    expected = np.stack(
        [
            np.stack([-A1 * c1 * w1 - A2 * c12 * w12, -A2 * c12 * w12], axis=-1),
            np.stack([-A1 * s1 * w1 - A2 * s12 * w12, -A2 * s12 * w12], axis=-1),
        ],
        axis=1,
    )
    np.testing.assert_allclose(r.jacobian_derivatives, expected, rtol=0, atol=1e-13)
    # The tip's centripetal acceleration at q̈ = 0.
    ax = -A1 * c1 * w1**2 - A2 * c12 * w12**2
    ay = -A1 * s1 * w1**2 - A2 * s12 * w12**2
    np.testing.assert_allclose(r.drift, np.stack([ax, ay], axis=-1), rtol=0, atol=1e-12)
    fv = client.frame_velocity("planar_2r", q, qdot)
    assert fv.frames == ["tip"]
    np.testing.assert_allclose(fv.twists[:, 0, 2], w12, rtol=0, atol=1e-14)  # wz
    np.testing.assert_allclose(fv.twists[:, 0, 3], -A1 * s1 * w1 - A2 * s12 * w12, rtol=0, atol=1e-14)


# ------------------------------------------------------------------ shaped joint velocities

# Panda's hand TCP: a batch with the arm near its stretched singularity (joint 4 at the
# limit nearest straight: σ_min ≈ 0.05) and random configurations; a fast twist.
PANDA_TCP = "panda_hand_tcp"
FAST_TWIST = np.array([0.5, -0.3, 0.8, 1.2, -0.7, 0.9])


def panda_qs(client: Client, b: int = 8, seed: int = 21) -> np.ndarray:
    q = random_q(client, "panda", b, seed)
    q[0] = [0.0, 0.0, 0.0, -0.0698, 0.0, 0.0, 0.0, 0.02][: q.shape[1]]
    return q


def _batch(J: np.ndarray, f: Callable[[np.ndarray, int], np.ndarray]) -> np.ndarray:
    return np.stack([f(Jb, b) for b, Jb in enumerate(J)])


def test_the_models_velocity_limits_bound_every_joint(http: kinserve.HttpClient, grpc: kinserve.GrpcClient) -> None:
    q = panda_qs(http, 12)
    limits = np.array([j.velocity_limit for j in http.robot("panda").joints], dtype=np.float64)
    names = [j.name for j in http.robot("panda").joints]
    for twist in (FAST_TWIST, 3 * FAST_TWIST):
        r = http.inverse_velocity("panda", q, twist, frame=PANDA_TCP, velocity_limits=True)
        _assert_same(r, grpc.inverse_velocity("panda", q, twist, frame=PANDA_TCP, velocity_limits=True), "limits")
        assert r.scale is not None and r.limiting_joint is not None and r.applied_damping is None
        assert r.scale.shape == (len(q),) and r.scale.dtype == np.float64
        assert isinstance(r.limiting_joint, list) and len(r.limiting_joint) == len(q)
        free = http.inverse_velocity("panda", q, twist, frame=PANDA_TCP)
        assert free.scale is None and free.limiting_joint is None
        # Every joint within its limit; the limiting one on it; q̇ the free answer scaled.
        assert np.all(np.abs(r.qdot) <= limits * (1 + 1e-12))
        np.testing.assert_allclose(r.qdot, free.qdot * r.scale[:, None], rtol=1e-14, atol=0)
        bound = 0
        for b, joint in enumerate(r.limiting_joint):
            ratio = np.abs(free.qdot[b]) / limits
            if r.scale[b] < 1.0:
                bound += 1
                assert joint is not None
                k = names.index(joint)
                assert k == int(np.argmax(ratio)), f"config {b}: {joint} binds, not {names[int(np.argmax(ratio))]}"
                assert abs(abs(r.qdot[b, k]) - limits[k]) <= 1e-12 * limits[k], f"config {b}: {joint} on its limit"
                assert r.scale[b] == pytest.approx(1.0 / ratio[k], rel=1e-14)
            else:
                assert r.scale[b] == 1.0 and joint is None  # gRPC's "" is None too
                np.testing.assert_array_equal(r.qdot[b], free.qdot[b])
        assert bound >= len(q) // 2, f"the fast twist should hit a limit in most configurations ({bound})"
    # `False` is no limits; one configuration answers unbatched, the name a str.
    off = grpc.inverse_velocity("panda", q, FAST_TWIST, frame=PANDA_TCP, velocity_limits=False)
    assert off.scale is None and off.limiting_joint is None
    for c in (http, grpc):
        one = c.inverse_velocity("panda", q[1], 3 * FAST_TWIST, frame=PANDA_TCP, velocity_limits=True)
        assert one.scale is not None and np.ndim(one.scale) == 0 and float(one.scale) < 1.0
        assert isinstance(one.limiting_joint, str) and one.limiting_joint in names
        slow = c.inverse_velocity("panda", q[1], 1e-3 * FAST_TWIST, frame=PANDA_TCP, velocity_limits=True)
        assert slow.scale == 1.0 and slow.limiting_joint is None
    # In a compute part, the same answer.
    part = grpc.compute("panda", q, inverse_velocity={"twist": FAST_TWIST, "frame": PANDA_TCP, "velocity_limits": True})
    assert part.inverse_velocity is not None
    _assert_same(part.inverse_velocity, http.inverse_velocity("panda", q, FAST_TWIST, frame=PANDA_TCP,
                                                              velocity_limits=True), "compute")


def test_adaptive_damping_follows_sigma_min(client: Client) -> None:
    q = panda_qs(client, 10)
    eps, lam_max = 0.1, 0.1
    r = client.inverse_velocity("panda", q, FAST_TWIST, frame=PANDA_TCP,
                                adaptive_damping={"threshold": eps, "max": lam_max})
    assert r.applied_damping is not None and r.applied_damping.shape == (len(q),)
    assert r.scale is None and r.limiting_joint is None
    assert r.damping == lam_max, "`damping` reports λ_max"
    # σ_min is that of the client's own singularity call (no weights).
    s = client.singularity("panda", q, frame=PANDA_TCP)
    np.testing.assert_allclose(r.sigma_min, s.singular_values[:, -1], rtol=0, atol=1e-12)
    below = r.sigma_min < eps
    assert below.any() and (~below).any(), f"both sides of the threshold: σ_min {r.sigma_min}"
    want = np.where(below, lam_max * np.sqrt(np.clip(1.0 - (r.sigma_min / eps) ** 2, 0.0, None)), 0.0)
    np.testing.assert_allclose(r.applied_damping, want, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(r.applied_damping[~below], 0.0)
    assert np.all(r.applied_damping[below] > 0.0)
    # And q̇ is the damped least squares of that λ: Jᵀ(JJᵀ + λ²I)⁻¹ξ.
    J = client.jacobian("panda", q, frame=PANDA_TCP).jacobians
    lam = r.applied_damping
    expected = _batch(J, lambda Jb, b: Jb.T @ np.linalg.solve(Jb @ Jb.T + lam[b] ** 2 * np.eye(6), FAST_TWIST))
    np.testing.assert_allclose(r.qdot, expected, rtol=0, atol=1e-10)
    # Unbatched: a scalar λ.
    one = client.inverse_velocity("panda", q[0], FAST_TWIST, frame=PANDA_TCP,
                                  adaptive_damping={"threshold": eps, "max": lam_max})
    assert one.applied_damping is not None and np.ndim(one.applied_damping) == 0
    assert float(one.applied_damping) == r.applied_damping[0] > 0.0


def test_joint_weights_give_the_weighted_minimum_norm(client: Client) -> None:
    q = panda_qs(client, 10, seed=4)
    n = q.shape[1]
    w = np.array([1.0, 2.0, 1.0, 4.0, 1.0, 0.5, 1.0, 3.0])[:n]
    r = client.inverse_velocity("panda", q, FAST_TWIST, frame=PANDA_TCP, joint_weights=w)
    J = client.jacobian("panda", q, frame=PANDA_TCP).jacobians
    Winv = np.diag(1.0 / w)
    expected = _batch(J, lambda Jb, b: Winv @ Jb.T @ np.linalg.solve(Jb @ Winv @ Jb.T, FAST_TWIST))
    np.testing.assert_allclose(r.qdot, expected, rtol=0, atol=1e-10)
    np.testing.assert_allclose(r.residual, 0.0, atol=1e-10)
    # rank and σ_min are those of the weighted Jacobian J W^−½.
    sv = np.linalg.svd(J / np.sqrt(w), compute_uv=False)
    np.testing.assert_allclose(r.sigma_min, sv[:, -1], rtol=0, atol=1e-12)
    assert r.rank.tolist() == [6] * len(q)
    # A heavier joint moves less than it does unweighted (the weighted norm is smallest).
    plain = client.inverse_velocity("panda", q, FAST_TWIST, frame=PANDA_TCP)
    assert np.all(np.einsum("bi,i,bi->b", r.qdot, w, r.qdot) <= np.einsum("bi,i,bi->b", plain.qdot, w, plain.qdot) + 1e-12)
    # Unit weights are no weights.
    ones = client.inverse_velocity("panda", q, FAST_TWIST, frame=PANDA_TCP, joint_weights=np.ones(n))
    np.testing.assert_allclose(ones.qdot, plain.qdot, rtol=0, atol=1e-12)


def test_task_weights_give_the_weighted_least_squares(client: Client) -> None:
    # The 2R arm asked for vx, vy and wz (m = 3 > n = 2): the task cannot be met, and
    # w_x decides which rows are met best: q̇ = (JᵀW_xJ)⁻¹JᵀW_xξ, whatever w_q.
    q = q2r(7, seed=8)
    q[:, 1] = np.clip(np.abs(q[:, 1]), 0.4, 2.7)  # away from the stretched arm
    rows = ["vx", "vy", "wz"]
    xi = np.array([0.3, -0.2, 1.5])
    J = client.jacobian("planar_2r", q, rows=rows).jacobians
    for wx in ([1.0, 1.0, 1.0], [10.0, 10.0, 0.1], [0.5, 2.0, 7.0]):
        Wx = np.diag(wx)
        expected = _batch(J, lambda Jb, b: np.linalg.solve(Jb.T @ Wx @ Jb, Jb.T @ Wx @ xi))
        for wq in (None, [1.0, 9.0]):
            r = client.inverse_velocity("planar_2r", q, xi, rows=rows, task_weights=wx, joint_weights=wq)
            np.testing.assert_allclose(r.qdot, expected, rtol=0, atol=1e-10, err_msg=f"w_x {wx} w_q {wq}")
            np.testing.assert_allclose(r.residual, np.linalg.norm(np.einsum("bij,bj->bi", J, r.qdot) - xi, axis=1),
                                       rtol=0, atol=1e-12)
    heavy = client.inverse_velocity("planar_2r", q, xi, rows=rows, task_weights=[100.0, 100.0, 0.01])
    light = client.inverse_velocity("planar_2r", q, xi, rows=rows, task_weights=[0.01, 0.01, 100.0])
    err = lambda v: np.abs(np.einsum("bij,bj->bi", J, v.qdot) - xi)  # noqa: E731
    assert np.all(err(heavy)[:, :2].sum(axis=1) < err(light)[:, :2].sum(axis=1))


def test_compute_equals_the_single_calls(client: Client) -> None:
    q = random_q(client, "ur5e", 5, seed=11)
    twist = np.array([0.0, 0.0, 0.1, 0.05, 0.0, 0.0])
    qdot = np.random.default_rng(12).normal(size=q.shape)
    r = client.compute(
        "ur5e",
        q,
        fk={},
        jacobian={"frame": "tool0", "reference": "frame"},
        inverse_velocity={"twist": twist, "damping": 0.01},
        singularity={},
        static_torque={"gravity": True},
        frame_velocity={"qdot": qdot, "frames": ["tool0", "link3"]},
        jacobian_derivative={"qdot": qdot[0], "frame": "tool0", "reference": "frame", "point": [0.0, 0.0, 0.1]},
    )
    assert r.robot == "ur5e"
    assert r.fk is not None and r.jacobian is not None and r.singularity is not None
    assert r.inverse_velocity is not None and r.static_torque is not None
    np.testing.assert_array_equal(r.fk.poses, client.fk("ur5e", q).poses)
    np.testing.assert_array_equal(
        r.jacobian.jacobians, client.jacobian("ur5e", q, frame="tool0", reference="frame").jacobians
    )
    np.testing.assert_array_equal(
        r.inverse_velocity.qdot, client.inverse_velocity("ur5e", q, twist, damping=0.01).qdot
    )
    np.testing.assert_array_equal(r.singularity.singular_values, client.singularity("ur5e", q).singular_values)
    np.testing.assert_array_equal(r.static_torque.torque, client.static_torque("ur5e", q, gravity=True).torque)
    assert r.frame_velocity is not None and r.jacobian_derivative is not None
    fv = client.frame_velocity("ur5e", q, qdot, frames=["tool0", "link3"])
    assert r.frame_velocity.frames == ["tool0", "link3"] and r.frame_velocity.twists.shape == (5, 2, 6)
    np.testing.assert_array_equal(r.frame_velocity.twists, fv.twists)
    jd = client.jacobian_derivative("ur5e", q, qdot[0], frame="tool0", reference="frame", point=[0.0, 0.0, 0.1])
    assert r.jacobian_derivative.reference == "frame" and r.jacobian_derivative.jacobian_derivatives.shape == (5, 6, 6)
    np.testing.assert_array_equal(r.jacobian_derivative.jacobian_derivatives, jd.jacobian_derivatives)
    np.testing.assert_array_equal(r.jacobian_derivative.drift, jd.drift)
    only = client.compute("ur5e", q[0], fk={"frames": ["tool0"]})
    assert only.jacobian is None and only.fk is not None and only.fk.poses.shape == (1, 4, 4)


# ------------------------------------------------------------------ manipulability gradient, ellipsoids, objectives

_GRADIENT_CASES = [("panda", PANDA_TCP), ("ur5e", "tool0")]


def _unit_steps(q: np.ndarray, h: float) -> Tuple[np.ndarray, np.ndarray]:
    """q ± h e_k for every configuration and joint: (B·n, n) each, k fastest."""
    b, n = q.shape
    steps = q[:, None, :] + h * np.eye(n)[None, :, :]
    back = q[:, None, :] - h * np.eye(n)[None, :, :]
    return steps.reshape(b * n, n), back.reshape(b * n, n)


@pytest.mark.parametrize("robot,frame", _GRADIENT_CASES)
def test_manipulability_gradient_is_the_derivative_of_the_manipulability(
    client: Client, robot: str, frame: str
) -> None:
    q = random_q(client, robot, 5, seed=41)
    b, n = q.shape
    h = 1e-6
    plus, minus = _unit_steps(q, h)
    for kw in (
        dict(frame=frame),
        dict(frame=frame, rows=["vx", "vy", "vz"]),
        dict(frame=frame, reference="frame", rows=["wx", "vy", "vz", "wz"]),
    ):
        opts: Dict[str, Any] = kw
        r = client.singularity(robot, q, gradient=True, **opts)
        assert r.manipulability_gradient is not None and r.ellipsoid_axes is None
        assert r.manipulability_gradient.shape == (b, n) and r.manipulability_gradient.dtype == np.float64
        # The other fields are those of the plain call.
        plain = client.singularity(robot, q, **opts)
        assert plain.manipulability_gradient is None and plain.ellipsoid_axes is None
        np.testing.assert_array_equal(r.manipulability, plain.manipulability)
        np.testing.assert_array_equal(r.singular_values, plain.singular_values)
        wp = client.singularity(robot, plus, **opts).manipulability.reshape(b, n)
        wm = client.singularity(robot, minus, **opts).manipulability.reshape(b, n)
        np.testing.assert_allclose(r.manipulability_gradient, (wp - wm) / (2 * h), rtol=0, atol=1e-6, err_msg=str(kw))
        assert np.abs(r.manipulability_gradient).max() > 1e-3, "a gradient worth checking"
        # One configuration: (n,), the same numbers.
        one = client.singularity(robot, q[2], gradient=True, **opts)
        assert one.manipulability_gradient is not None and one.manipulability_gradient.shape == (n,)
        np.testing.assert_array_equal(one.manipulability_gradient, r.manipulability_gradient[2])


_ELLIPSOID_CASES = [
    ("panda", dict(frame=PANDA_TCP)),
    ("panda", dict(frame=PANDA_TCP, reference="frame")),
    ("ur5e", dict(frame="tool0", rows=["vx", "vy", "vz"])),
    ("planar_3r", dict(rows=["vx", "vy", "vz", "wz"])),  # m = 4 > n = 3: k = 3 axes
]


@pytest.mark.parametrize("robot,kw", _ELLIPSOID_CASES)
def test_ellipsoid_axes_are_the_principal_axes(client: Client, robot: str, kw: Dict[str, Any]) -> None:
    q = random_q(client, robot, 6, seed=51)
    s = client.singularity(robot, q, ellipsoids=True, **kw)
    assert s.ellipsoid_axes is not None and s.manipulability_gradient is None
    b, k = s.singular_values.shape
    m = len(s.rows)
    assert k == min(m, q.shape[1])
    A = s.ellipsoid_axes
    assert A.shape == (b, k, m) and A.dtype == np.float64
    # Orthonormal rows: A Aᵀ = I_k.
    np.testing.assert_allclose(np.einsum("bim,bjm->bij", A, A), np.broadcast_to(np.eye(k), (b, k, k)), rtol=0,
                               atol=1e-12)
    # Eigenvectors of J Jᵀ with the client's own Jacobian: J Jᵀ uᵢ = σᵢ² uᵢ.
    J = client.jacobian(robot, q, **kw).jacobians
    assert J.shape == (b, m, q.shape[1])
    JJt = np.einsum("bij,bkj->bik", J, J)
    sigma2 = s.singular_values**2
    np.testing.assert_allclose(np.einsum("bik,bjk->bji", JJt, A), sigma2[:, :, None] * A, rtol=0, atol=1e-12)
    # The last axis is the lost direction, bit for bit.
    np.testing.assert_array_equal(A[:, -1, :], s.lost_direction)
    # One configuration: (k, m); with the gradient too, both there.
    one = client.singularity(robot, q[1], ellipsoids=True, gradient=True, **kw)
    assert one.ellipsoid_axes is not None and one.ellipsoid_axes.shape == (k, m)
    np.testing.assert_array_equal(one.ellipsoid_axes, A[1])
    assert one.manipulability_gradient is not None and one.manipulability_gradient.shape == (q.shape[1],)


def test_singularity_parts_equal_the_single_calls(client: Client) -> None:
    q = random_q(client, "ur5e", 4, seed=61)
    opts: Dict[str, Any] = dict(frame="tool0", rows=["vx", "vy", "vz", "wz"], gradient=True, ellipsoids=True)
    part = client.compute("ur5e", q, singularity=opts)
    assert part.singularity is not None
    _assert_same(part.singularity, client.singularity("ur5e", q, **opts), "compute")
    off = client.compute("ur5e", q, singularity={"gradient": False, "ellipsoids": False})
    assert off.singularity is not None
    assert off.singularity.manipulability_gradient is None and off.singularity.ellipsoid_axes is None


_OBJECTIVE_ROWS: List[Dict[str, Any]] = [dict(), dict(rows=["vx", "vy", "vz"]), dict(reference="frame", rows=["wz", "vx"])]


@pytest.mark.parametrize("kw", _OBJECTIVE_ROWS)
def test_the_manipulability_objective_climbs_w_with_the_hand_still(client: Client, kw: Dict[str, Any]) -> None:
    q = random_q(client, "panda", 8, seed=71)
    m = len(kw.get("rows", [])) or 6
    still = np.zeros(m)
    gain = 0.7
    r = client.inverse_velocity("panda", q, still, frame=PANDA_TCP, nullspace_objective="manipulability",
                                nullspace_gain=gain, **kw)
    s = client.singularity("panda", q, frame=PANDA_TCP, gradient=True, **kw)
    g = s.manipulability_gradient
    assert g is not None
    # The hand stays still and w climbs: ∇w·q̇ = k·∇wᵀ(I − J⁺J)∇w > 0.
    np.testing.assert_allclose(r.residual, 0.0, rtol=0, atol=1e-12)
    climb = np.einsum("bi,bi->b", g, r.qdot)
    assert np.all(climb > 0.0), climb
    ahead = client.singularity("panda", q + 1e-4 * r.qdot, frame=PANDA_TCP, **kw).manipulability
    assert np.all(ahead > s.manipulability)
    # It is the nullspace velocity gain·∇w given explicitly.
    explicit = client.inverse_velocity("panda", q, still, frame=PANDA_TCP, nullspace=gain * g, **kw)
    np.testing.assert_allclose(r.qdot, explicit.qdot, rtol=0, atol=1e-12)
    # With a twist as well, and the default gain 1.
    twist = np.linspace(-0.3, 0.4, m)
    unit = client.inverse_velocity("panda", q, twist, frame=PANDA_TCP, nullspace_objective="manipulability", **kw)
    given = client.inverse_velocity("panda", q, twist, frame=PANDA_TCP, nullspace=g, **kw)
    np.testing.assert_allclose(unit.qdot, given.qdot, rtol=0, atol=1e-12)
    # Gain 0 is no nullspace term.
    zero = client.inverse_velocity("panda", q, twist, frame=PANDA_TCP, nullspace_objective="manipulability",
                                   nullspace_gain=0.0, **kw)
    np.testing.assert_allclose(zero.qdot, client.inverse_velocity("panda", q, twist, frame=PANDA_TCP, **kw).qdot,
                               rtol=0, atol=1e-12)


def test_the_joint_limits_objective_is_minus_the_gradient_of_h(client: Client) -> None:
    # q̇₀ = −k ∂H/∂q, H = (1/2n) Σ ((q − q̄)/(q_max − q_min))², from the description's limits.
    q = random_q(client, "panda", 8, seed=81)
    n = q.shape[1]
    joints = client.robot("panda").joints
    lo = np.array([j.lower for j in joints], dtype=np.float64)
    hi = np.array([j.upper for j in joints], dtype=np.float64)
    dH = (q - (lo + hi) / 2) / (n * (hi - lo) ** 2)
    gain = 0.05
    for twist in (np.zeros(6), FAST_TWIST):
        r = client.inverse_velocity("panda", q, twist, frame=PANDA_TCP, nullspace_objective="joint_limits",
                                    nullspace_gain=gain)
        explicit = client.inverse_velocity("panda", q, twist, frame=PANDA_TCP, nullspace=-gain * dH)
        np.testing.assert_allclose(r.qdot, explicit.qdot, rtol=0, atol=1e-12)
    # In a compute part, the same answer.
    part = client.compute("panda", q, inverse_velocity={"twist": FAST_TWIST, "frame": PANDA_TCP,
                                                        "nullspace_objective": "joint_limits",
                                                        "nullspace_gain": gain})
    assert part.inverse_velocity is not None
    _assert_same(part.inverse_velocity, r, "compute")


def test_bad_nullspace_objectives_are_invalid_arguments_naming_the_field(
    http: kinserve.HttpClient, grpc: kinserve.GrpcClient
) -> None:
    q = panda_qs(http, 3)
    n = q.shape[1]
    cases: List[Any] = [
        (dict(nullspace_objective="manipulability", nullspace_gain=-0.5), "invalid argument `nullspace_gain`"),
        (dict(nullspace_objective="joint_limits", nullspace=np.ones(n)),
         "give `nullspace` or `nullspace_objective`, not both"),
        (dict(nullspace_gain=2.0), "invalid argument `nullspace_gain`: a gain needs a `nullspace_objective`"),
    ]
    unknown = (dict(nullspace_objective="elbow_up"),
               'invalid argument `nullspace_objective`: `elbow_up` is not an objective; '
               'use "manipulability" or "joint_limits"')
    for kw, text in [*cases, unknown]:
        for call in (
            lambda c: c.inverse_velocity("panda", q, FAST_TWIST, frame=PANDA_TCP, **kw),
            lambda c: c.compute("panda", q, inverse_velocity={"twist": FAST_TWIST, "frame": PANDA_TCP, **kw}),
        ):
            with pytest.raises(kinserve.InvalidArgument) as eh:
                call(http)
            with pytest.raises(kinserve.InvalidArgument) as eg:
                call(grpc)
            assert text in eh.value.message, f"{kw}: `{eh.value.message}` lacks `{text}`"
            assert eh.value.message == eg.value.message, kw
            assert eh.value.status == 400
            if kw is unknown[0]:
                # gRPC has an enum: the client refuses the name with the server's message.
                assert eg.value.code == "client"
            else:
                assert eg.value.grpc_code == "INVALID_ARGUMENT"
    # A NaN gain: gRPC carries it and the server names the field; HTTP refuses it here.
    with pytest.raises(kinserve.InvalidArgument, match="nullspace_gain"):
        grpc.inverse_velocity("panda", q, FAST_TWIST, frame=PANDA_TCP, nullspace_objective="manipulability",
                              nullspace_gain=math.nan)
    with pytest.raises(kinserve.InvalidArgument) as e:
        http.inverse_velocity("panda", q, FAST_TWIST, frame=PANDA_TCP, nullspace_objective="manipulability",
                              nullspace_gain=math.nan)
    assert e.value.code == "client"
    # Not a name at all: refused by the client on both.
    for c in (http, grpc):
        bad: Any = 1
        with pytest.raises(kinserve.InvalidArgument) as e:
            c.inverse_velocity("panda", q, FAST_TWIST, frame=PANDA_TCP, nullspace_objective=bad)
        assert e.value.code == "client" and "nullspace_objective" in e.value.message


# ------------------------------------------------------------------ the two transports

def _assert_same(a: Any, b: Any, path: str = "") -> None:
    """Results equal field by field, arrays bit for bit."""
    assert type(a) is type(b), path
    if hasattr(a, "__dataclass_fields__"):
        for f in a.__dataclass_fields__:
            _assert_same(getattr(a, f), getattr(b, f), f"{path}.{f}")
    elif isinstance(a, (np.ndarray, np.generic)):
        assert np.shape(a) == np.shape(b) and np.asarray(a).dtype == np.asarray(b).dtype, path
        np.testing.assert_array_equal(a, b, err_msg=path, strict=True)
    else:
        assert a == b, path


def _calls(robot: str, frame: str, q: np.ndarray, twist: np.ndarray, wrench: np.ndarray,
           nullspace: np.ndarray, qdot: np.ndarray) -> List[Callable[[Client], Any]]:
    """Every operation, with the options that change the arithmetic."""
    one_qdot = qdot if qdot.ndim == 1 else qdot[0]  # one q̇ for every configuration
    n = q.shape[-1]
    wq = np.linspace(0.5, 3.0, n)  # joint weights, n values > 0
    wx = [1.0, 2.0, 0.5, 10.0, 10.0, 5.0]
    limits = np.linspace(0.3, 1.1, n)  # given velocity limits (the DH models have none)
    adaptive: kinserve.AdaptiveDamping = {"threshold": 0.25, "max": 0.1}
    shaped: Dict[str, Any] = dict(joint_weights=wq, task_weights=wx, adaptive_damping=adaptive,
                                  velocity_limits=limits)
    return [
        lambda c: c.fk(robot, q),
        lambda c: c.fk(robot, q, frames=[frame]),
        lambda c: c.jacobian(robot, q, frame=frame, reference="frame", point=[0.0, 0.0, 0.1]),
        lambda c: c.jacobian(robot, q, frame=frame, rows=["vx", "vy", "vz"]),
        lambda c: c.inverse_velocity(robot, q, twist, frame=frame, nullspace=nullspace),
        lambda c: c.inverse_velocity(robot, q, twist, frame=frame, damping=0.05),
        lambda c: c.inverse_velocity(robot, q, twist, frame=frame, joint_weights=wq),
        lambda c: c.inverse_velocity(robot, q, twist, frame=frame, task_weights=wx, damping=0.01),
        lambda c: c.inverse_velocity(robot, q, twist, frame=frame, adaptive_damping=adaptive),
        lambda c: c.inverse_velocity(robot, q, 5 * twist, frame=frame, velocity_limits=limits),
        lambda c: c.inverse_velocity(robot, q, 5 * twist, frame=frame, nullspace=nullspace, **shaped),
        lambda c: c.inverse_velocity(robot, q, twist[..., 3:], frame=frame, rows=["vx", "vy", "vz"],
                                     task_weights=[1.0, 4.0, 9.0], joint_weights=wq, velocity_limits=limits),
        lambda c: c.singularity(robot, q, frame=frame),
        lambda c: c.singularity(robot, q, frame=frame, rows=["vx", "vy", "vz"], threshold=0.1),
        lambda c: c.singularity(robot, q, frame=frame, gradient=True),
        lambda c: c.singularity(robot, q, frame=frame, ellipsoids=True),
        lambda c: c.singularity(robot, q, frame=frame, reference="frame", rows=["wx", "vy", "vz"], gradient=True,
                                ellipsoids=True),
        lambda c: c.inverse_velocity(robot, q, twist, frame=frame, nullspace_objective="manipulability"),
        lambda c: c.inverse_velocity(robot, q, twist[..., 3:], frame=frame, rows=["vx", "vy", "vz"],
                                     nullspace_objective="manipulability", nullspace_gain=0.3),
        lambda c: c.inverse_velocity(robot, q, 5 * twist, frame=frame, nullspace_objective="joint_limits",
                                     nullspace_gain=2.0, **shaped),
        lambda c: c.static_torque(robot, q),
        lambda c: c.static_torque(robot, q, wrench=wrench, frame=frame, gravity=[0.0, 0.0, -9.8]),
        lambda c: c.frame_velocity(robot, q, qdot),
        lambda c: c.frame_velocity(robot, q, one_qdot, frames=[frame], reference="frame"),
        lambda c: c.jacobian_derivative(robot, q, qdot, frame=frame),
        lambda c: c.jacobian_derivative(robot, q, qdot, frame=frame, reference="frame", rows=["vx", "wz"],
                                        point=[0.0, 0.0, 0.1]),
        lambda c: c.compute(
            robot,
            q,
            fk={"frames": [frame]},
            jacobian={"frame": frame},
            inverse_velocity={"twist": twist, "frame": frame},
            singularity={"frame": frame},
            static_torque={"wrench": wrench, "frame": frame, "reference": "frame"},
            frame_velocity={"qdot": qdot, "frames": [frame]},
            jacobian_derivative={"qdot": qdot, "frame": frame, "reference": "frame"},
        ),
        lambda c: c.compute(
            robot,
            q,
            jacobian={"frame": frame},
            inverse_velocity={"twist": 5 * twist, "frame": frame, "joint_weights": wq, "task_weights": wx,
                              "adaptive_damping": adaptive, "velocity_limits": limits},
        ),
        lambda c: c.compute(
            robot,
            q,
            singularity={"frame": frame, "gradient": True, "ellipsoids": True},
            inverse_velocity={"twist": twist, "frame": frame, "nullspace_objective": "manipulability",
                              "nullspace_gain": 0.5},
        ),
    ]


@pytest.mark.parametrize("robot,frame", [("panda", "panda_link8"), ("ur5e_dh", "tool0"), ("dual_arm", "left_tcp")])
def test_http_and_grpc_agree_bit_for_bit(
    http: kinserve.HttpClient, grpc: kinserve.GrpcClient, robot: str, frame: str
) -> None:
    q = random_q(http, robot, 16, seed=7)
    n = q.shape[1]
    rng = np.random.default_rng(1)
    twist = rng.normal(size=(len(q), 6))
    wrench = rng.normal(size=6)
    nullspace = rng.normal(size=n)
    qdot = rng.normal(size=(len(q), n))
    for unbatched in (False, True):
        qq = q[0] if unbatched else q
        tw = twist[0] if unbatched else twist
        qd = qdot[0] if unbatched else qdot
        for i, call in enumerate(_calls(robot, frame, qq, tw, wrench, nullspace, qd)):
            _assert_same(call(http), call(grpc), f"{robot} call {i} unbatched={unbatched}")


# ------------------------------------------------------------------ errors

def test_unknown_robot_and_frame_are_not_found(client: Client) -> None:
    with pytest.raises(kinserve.NotFound) as e:
        client.fk("no_such_robot", [0.0, 0.0])
    assert e.value.message == "unknown robot `no_such_robot` (the cached robots: GET /v1/robots, gRPC Robots.List)"
    with pytest.raises(kinserve.NotFound, match="did you mean `planar_2r`"):
        client.fk("planar_2R", [0.0, 0.0])
    with pytest.raises(kinserve.NotFound) as e:
        client.jacobian("planar_2r", [0.0, 0.0], frame="nowhere")
    assert "nowhere" in e.value.message
    if isinstance(client, kinserve.HttpClient):
        assert e.value.status == 404 and e.value.code == "unknown_frame"
    else:
        assert e.value.grpc_code == "NOT_FOUND" and e.value.status is None


def test_wrong_sizes_are_invalid_arguments(client: Client) -> None:
    with pytest.raises(kinserve.InvalidArgument) as e:
        client.fk("planar_2r", [[0.0, 0.0, 0.0]])
    assert "q" in e.value.message and "3" in e.value.message and "2" in e.value.message
    with pytest.raises(kinserve.InvalidArgument) as e:
        client.inverse_velocity("planar_2r", [0.0, 1.0], [1.0, 2.0, 3.0])
    assert "twist" in e.value.message
    with pytest.raises(kinserve.InvalidArgument, match="dual_arm|tips|frame"):
        client.jacobian("dual_arm", np.zeros(17))
    with pytest.raises(kinserve.InvalidArgument) as e:
        client.jacobian("planar_2r", [0.0, 0.0], rows=["vx", "vq"])
    assert "vq" in e.value.message


def test_a_wrong_qdot_is_an_invalid_argument_naming_qdot(client: Client) -> None:
    n = client.robot("panda").dof
    for call in (
        lambda: client.frame_velocity("planar_2r", [0.0, 1.0], [1.0, 2.0, 3.0]),
        lambda: client.jacobian_derivative("planar_2r", [0.0, 1.0], [1.0, 2.0, 3.0]),
        lambda: client.frame_velocity("panda", np.zeros((3, n)), np.zeros((2, n))),
        lambda: client.jacobian_derivative("panda", np.zeros((3, n)), np.zeros((2, n)), frame="panda_link8"),
        lambda: client.jacobian_derivative("panda", np.zeros((3, n)), np.zeros((3, n - 1)), frame="panda_link8"),
        lambda: client.compute("planar_2r", [0.0, 1.0], frame_velocity={"qdot": [1.0]}),
        lambda: client.compute("planar_2r", [0.0, 1.0], jacobian_derivative={"qdot": [1.0, 2.0, 3.0]}),
    ):
        with pytest.raises(kinserve.InvalidArgument) as e:
            call()
        assert "qdot" in e.value.message, e.value.message
        if isinstance(client, kinserve.HttpClient):
            assert e.value.status == 400
        else:
            assert e.value.grpc_code == "INVALID_ARGUMENT"
    with pytest.raises(kinserve.InvalidArgument, match="qdot"):
        client.frame_velocity("planar_2r", [0.0, 1.0], np.zeros((2, 2, 2)))


def test_bad_shaping_options_are_invalid_arguments_naming_the_field(
    http: kinserve.HttpClient, grpc: kinserve.GrpcClient
) -> None:
    q = panda_qs(http, 3)
    n = q.shape[1]
    ad: kinserve.AdaptiveDamping = {"threshold": 0.1, "max": 0.1}
    zero = np.ones(n)
    zero[3] = 0.0
    negative = np.ones(6)
    negative[4] = -2.0
    cases: List[Any] = [
        (dict(joint_weights=zero), "joint_weights[3]"),
        (dict(joint_weights=[1.0, 2.0]), f"joint_weights: expected {n} values, got 2"),
        (dict(joint_weights=np.ones(n + 1)), f"joint_weights: expected {n} values, got {n + 1}"),
        (dict(task_weights=np.ones(5)), "task_weights: expected 6 values, got 5"),
        (dict(task_weights=negative), "task_weights[4]"),
        (dict(velocity_limits=[1.0]), f"velocity_limits: expected {n} values, got 1"),
        (dict(velocity_limits=np.r_[np.ones(n - 1), 0.0]), f"velocity_limits[{n - 1}]"),
        (dict(adaptive_damping={"threshold": 0.0, "max": 0.1}), "adaptive_damping.threshold"),
        (dict(adaptive_damping={"threshold": 0.1, "max": -1.0}), "adaptive_damping.max"),
        (dict(damping=0.01, adaptive_damping=ad), "adaptive_damping"),
    ]
    for kw, text in cases:
        for call in (
            lambda c: c.inverse_velocity("panda", q, FAST_TWIST, frame=PANDA_TCP, **kw),
            lambda c: c.compute("panda", q, inverse_velocity={"twist": FAST_TWIST, "frame": PANDA_TCP, **kw}),
        ):
            with pytest.raises(kinserve.InvalidArgument) as eh:
                call(http)
            with pytest.raises(kinserve.InvalidArgument) as eg:
                call(grpc)
            assert text in eh.value.message, f"{kw}: `{eh.value.message}` lacks `{text}`"
            assert eh.value.message == eg.value.message, kw
            assert eh.value.status == 400 and eg.value.grpc_code == "INVALID_ARGUMENT"
    both = "give `damping` or `adaptive_damping`, not both"
    for c in (http, grpc):
        with pytest.raises(kinserve.InvalidArgument, match=both):
            c.inverse_velocity("panda", q, FAST_TWIST, frame=PANDA_TCP, damping=0.0, adaptive_damping=ad)
        # The model's limits of a DH table that gives none: the joint is named.
        with pytest.raises(kinserve.InvalidArgument) as e:
            c.inverse_velocity("planar_2r_dh", [0.3, 0.5], [1.0, 0.0], rows=["vx", "vy"], velocity_limits=True)
        assert "velocity_limits" in e.value.message and "has no velocity limit in the model" in e.value.message
    # NaN: gRPC carries it and the server names the index; the HTTP client refuses it.
    nan = np.ones(n)
    nan[2] = math.nan
    with pytest.raises(kinserve.InvalidArgument, match=r"joint_weights\[2\]"):
        grpc.inverse_velocity("panda", q, FAST_TWIST, frame=PANDA_TCP, joint_weights=nan)
    with pytest.raises(kinserve.InvalidArgument) as e:
        http.inverse_velocity("panda", q, FAST_TWIST, frame=PANDA_TCP, joint_weights=nan)
    assert e.value.code == "client"


def test_shaping_options_the_client_refuses(client: Client) -> None:
    q, xi = [0.3, 0.5], [1.0, 0.0]
    rows = ["vx", "vy"]
    for kw, text in [
        # An empty list: gRPC would read "none given", HTTP refuse it; refused on both.
        (dict(joint_weights=[]), "joint_weights: empty"),
        (dict(task_weights=[]), "task_weights: empty"),
        (dict(velocity_limits=[]), "velocity_limits: empty"),
        (dict(velocity_limits="fast"), "velocity_limits"),
        (dict(joint_weights=[[1.0, 2.0]]), "joint_weights: expected a vector"),
        (dict(adaptive_damping={"threshold": 0.1}), "adaptive_damping.max: missing"),
        (dict(adaptive_damping={"threshold": 0.1, "max": 0.1, "min": 0.0}), "unknown field `min`"),
        (dict(adaptive_damping=(0.1, 0.1)), "adaptive_damping: expected"),
        (dict(adaptive_damping={"threshold": "low", "max": 0.1}), "adaptive_damping.threshold: not a number"),
    ]:
        opts: Dict[str, Any] = kw
        with pytest.raises(kinserve.InvalidArgument) as e:
            client.inverse_velocity("planar_2r", q, xi, rows=rows, **opts)
        assert e.value.code == "client" and text in e.value.message, (kw, e.value.message)
        with pytest.raises(kinserve.InvalidArgument) as e:
            client.compute("planar_2r", q, inverse_velocity={"twist": xi, "rows": rows, **opts})
        assert e.value.code == "client" and text in e.value.message, (kw, e.value.message)


def test_messages_are_the_same_on_both_transports(http: kinserve.HttpClient, grpc: kinserve.GrpcClient) -> None:
    for call in (
        lambda c: c.fk("planar_2r", [[0.0, 0.0, 0.0]]),
        lambda c: c.fk("nope", [0.0]),
        lambda c: c.singularity("planar_2r", [0.0, 0.0], threshold=-1.0),
        lambda c: c.frame_velocity("planar_2r", [0.0, 0.0], [1.0, 2.0, 3.0]),
        lambda c: c.jacobian_derivative("planar_2r", [[0.0, 0.0]] * 3, [[1.0, 2.0]] * 2),
        lambda c: c.frame_velocity("planar_2r", [0.0, 0.0], [1.0, 2.0], frames=["nowhere"]),
        lambda c: c.delete("planar_2r"),
    ):
        with pytest.raises(kinserve.KinserveError) as eh:
            call(http)
        with pytest.raises(kinserve.KinserveError) as eg:
            call(grpc)
        assert type(eh.value) is type(eg.value)
        assert eh.value.message == eg.value.message


def test_bundled_robots_cannot_be_deleted(client: Client) -> None:
    with pytest.raises(kinserve.FailedPrecondition) as e:
        client.delete("planar_2r")
    assert "bundled" in e.value.message


def test_non_finite_numbers(http: kinserve.HttpClient, grpc: kinserve.GrpcClient) -> None:
    # gRPC carries NaN: the server refuses it naming the index.
    with pytest.raises(kinserve.InvalidArgument) as e:
        grpc.fk("planar_2r", [[0.0, 0.0], [0.0, math.nan]])
    assert "q[1][1]" in e.value.message
    # JSON cannot: the HTTP client refuses before sending.
    with pytest.raises(kinserve.InvalidArgument) as e:
        http.fk("planar_2r", [[0.0, 0.0], [0.0, math.nan]])
    assert e.value.code == "client"


def test_client_side_shape_errors(client: Client) -> None:
    with pytest.raises(kinserve.InvalidArgument, match="shape"):
        client.fk("planar_2r", np.zeros((2, 2, 2)))
    with pytest.raises(kinserve.InvalidArgument, match="6 values"):
        client.static_torque("planar_2r", [0.0, 0.0], wrench=[1.0, 2.0])
    with pytest.raises(kinserve.InvalidArgument, match="exactly one"):
        client.upload("x")
    with pytest.raises(kinserve.InvalidArgument, match="at least one"):
        client.compute("planar_2r", [0.0, 0.0])
    # An empty `frames` is refused on both transports (the server refuses it over HTTP).
    with pytest.raises(kinserve.InvalidArgument, match="at least one frame"):
        client.frame_velocity("planar_2r", [0.0, 0.0], [0.0, 0.0], frames=[])
    with pytest.raises(kinserve.InvalidArgument, match="at least one frame"):
        client.compute("planar_2r", [0.0, 0.0], frame_velocity={"qdot": [0.0, 0.0], "frames": []})


def test_an_unreachable_server_is_unavailable() -> None:
    from conftest import free_port

    port = free_port()
    with kinserve.HttpClient(f"http://127.0.0.1:{port}", timeout=2) as h:
        with pytest.raises(kinserve.Unavailable):
            h.robots()
    with kinserve.GrpcClient(f"127.0.0.1:{port}", timeout=2) as g:
        with pytest.raises(kinserve.Unavailable):
            g.robots()


def test_round_robin_over_dns_as_behind_a_headless_service(server: Any) -> None:
    # What the README recommends behind the headless Service (there the name resolves
    # to every ready pod).
    port = server.grpc_target.rsplit(":", 1)[1]
    with kinserve.GrpcClient(
        f"dns:///127.0.0.1:{port}", options=[("grpc.lb_policy_name", "round_robin")], timeout=10
    ) as g:
        assert g.fk("planar_2r", [0.0, 0.0]).poses[0, 0, 3] == pytest.approx(A1 + A2)


def _pose_of(client: Client, robot: str, frame: str, q: Any) -> Any:
    return client.fk(robot, q, frames=[frame]).poses[..., 0, :, :]


def test_ik_solves_reachable_targets_and_each_success_holds(client: Client) -> None:
    rng = np.random.default_rng(14)
    ur5e = client.robot("ur5e")
    lo = np.array([j.lower for j in ur5e.joints])
    hi = np.array([j.upper for j in ur5e.joints])
    goals = lo + rng.random((20, 6)) * (hi - lo)
    targets = _pose_of(client, "ur5e", "tool0", goals)
    r = client.ik("ur5e", targets, frame="tool0")
    assert r.q.shape == (20, 6) and r.converged.shape == (20,)
    assert r.converged.mean() >= 0.95
    back = _pose_of(client, "ur5e", "tool0", r.q)
    for i in range(20):
        assert np.all(r.q[i] >= lo) and np.all(r.q[i] <= hi)
        dp = np.linalg.norm(back[i][:3, 3] - targets[i][:3, 3])
        assert abs(dp - r.position_error[i]) < 1e-12
        if r.converged[i]:
            assert dp <= 1e-6 and r.orientation_error[i] <= 1e-6
    # One target, xyz + quaternion: unbatched.
    one = client.ik("ur5e", [0.4, 0.2, 0.5, 0, 1, 0, 0], frame="tool0")
    assert one.q.shape == (6,) and bool(one.converged)


def test_ik_both_elbows_and_agreement_across_transports(http: kinserve.HttpClient, grpc: kinserve.GrpcClient) -> None:
    kw: Dict[str, Any] = dict(rows=["vx", "vy"], solutions=2, seeds=[0.3, 0.3], rng_seed=3)
    a = http.ik("planar_2r", [[1.2, 0.5, 0, 1, 0, 0, 0], [0.5, -0.9, 0, 1, 0, 0, 0]], **kw)
    b = grpc.ik("planar_2r", [[1.2, 0.5, 0, 1, 0, 0, 0], [0.5, -0.9, 0, 1, 0, 0, 0]], **kw)
    assert a.q.tobytes() == b.q.tobytes()
    assert list(a.iterations) == list(b.iterations)
    assert a.solutions is not None and b.solutions is not None
    for sa, sb in zip(a.solutions, b.solutions):
        assert isinstance(sa, list) and isinstance(sb, list)
        assert len(sa) == len(sb) == 2
        assert sa[0].q[1] * sa[1].q[1] < 0  # both signs of the elbow
        assert all(x.q.tobytes() == y.q.tobytes() for x, y in zip(sa, sb))


def test_ik_with_a_group_and_named_seeds(client: Client) -> None:
    ready = np.array(next(st for st in client.robot("panda").states if st.name == "ready").q)
    goal = ready.copy()
    goal[[0, 3, 5]] = [0.35, -2.1, 1.9]
    target = _pose_of(client, "panda", "panda_hand_tcp", goal)
    r = client.ik("panda", target, group="arm", seeds="ready")
    assert bool(r.converged) and r.group == "arm" and r.frames == ["panda_hand_tcp"]
    assert r.q[7] == ready[7]  # the finger is not in the group: it keeps the seed
    np.testing.assert_allclose(_pose_of(client, "panda", "panda_hand_tcp", r.q), target, atol=1e-5)
    by_numbers = client.ik("panda", target, frame="panda_hand_tcp", seeds=ready)
    assert client.ik("panda", target, frame="panda_hand_tcp", seeds="ready").q.tobytes() == by_numbers.q.tobytes()
    bent = ready.copy()
    bent[3] = -2.0
    named = client.ik("panda", target, frame="panda_hand_tcp", seeds={"panda_joint4": -2.0}, seed_fill_from="ready")
    assert named.q.tobytes() == client.ik("panda", target, frame="panda_hand_tcp", seeds=bent).q.tobytes()
    with pytest.raises(kinserve.InvalidArgument, match="is not a planning group"):
        client.ik("panda", target, group="armm")
    v = client.inverse_velocity("panda", ready, [0, 0, 0, 0.05, 0, 0], group="arm")
    assert v.group == "arm" and v.frames == ["panda_hand_tcp"] and v.qdot[7] == 0.0


def test_ik_bad_input_is_refused(client: Client) -> None:
    with pytest.raises(kinserve.InvalidArgument, match="norm"):
        client.ik("ur5e", [0.4, 0.2, 0.5, 0.5, 0, 0, 0])
    with pytest.raises(kinserve.InvalidArgument, match="seeds"):
        client.ik("ur5e", [0.4, 0.2, 0.5, 0, 1, 0, 0], seeds=[0, 0])
    with pytest.raises(kinserve.InvalidArgument, match="targets"):
        client.ik("ur5e", [[1, 2, 3]])


def test_answers_name_the_model_version(client: Client) -> None:
    rid = client.robot("planar_2r").id
    assert rid.startswith("sha256:")
    assert client.fk("planar_2r", [0.3, 0.5]).robot_id == rid
    c = client.compute("planar_2r", [[0.3, 0.5]], fk={}, jacobian={})
    assert c.robot_id == rid and c.fk is not None and c.fk.robot_id == rid
    assert client.ik("planar_2r", [1.2, 0.5, 0, 1, 0, 0, 0], rows=["vx", "vy"]).robot_id == rid


def test_jacobians_and_twists_in_another_frames_axes(client: Client) -> None:
    q = np.array([0.1, -0.4, 0.3, -2.0, 0.2, 1.5, 0.7, 0.02])
    qdot = np.linspace(-0.5, 0.5, 8)
    R = client.fk("panda", q, frames=["panda_link3"]).poses[0, :3, :3]
    rot = np.kron(np.eye(2), R.T)  # each 3-block by R_Bᵀ
    named = client.jacobian("panda", q, frame="panda_hand_tcp", reference="panda_link3")
    assert named.reference == "panda_link3"
    base = client.jacobian("panda", q, frame="panda_hand_tcp")
    np.testing.assert_allclose(named.jacobians, rot @ base.jacobians, atol=1e-14)
    tw = client.frame_velocity("panda", q, qdot, frames=["panda_hand_tcp"], reference="panda_link3")
    tb = client.frame_velocity("panda", q, qdot, frames=["panda_hand_tcp"])
    np.testing.assert_allclose(tw.twists, tb.twists @ rot.T, atol=1e-14)
    with pytest.raises(kinserve.InvalidArgument, match="is not a reference"):
        client.jacobian("panda", q, frame="panda_hand_tcp", reference="panda_lnk3")


# ------------------------------------------------------------------ floating bases

def test_floating_base_upload_fk_and_jacobian_match_pinocchio(client: Client) -> None:
    """solo12 with ``floating_base``: q of nq = 19, Jacobians 6 × nv = 18, values of the
    Pinocchio fixture (tests/fixtures/pinocchio_floating/solo12.json)."""
    import json

    fixtures = REPO / "tests" / "fixtures" / "pinocchio_floating"
    fx = json.loads((fixtures / "solo12.json").read_text())
    name = f"py_solo12_{type(client).__name__}"
    up = client.upload(name, urdf=(fixtures / "solo12.urdf").read_text(), floating_base=True)
    r = up.robot
    assert (r.nq, r.nv, r.dof) == (19, 18, 16)
    assert r.q_names == fx["joint_names"] and r.v_names[3:6] == ["root_joint/wx", "root_joint/wy", "root_joint/wz"]
    assert r.joints[3].type == "ball"
    qs = np.array([s["q"] for s in fx["samples"]])
    foot = "FL_FOOT"
    fk = client.fk(name, qs, frames=[foot])
    assert fk.poses.shape == (len(qs), 1, 4, 4)
    want = np.array([s["frames"][foot]["pose"] for s in fx["samples"]])
    assert np.max(np.abs(fk.poses[:, 0] - want)) < 1e-10
    j = client.jacobian(name, qs, frame=foot, reference="base")
    assert j.jacobians.shape == (len(qs), 6, 18) and j.columns == r.v_names
    want = np.array([s["frames"][foot]["jacobian_base"] for s in fx["samples"]])
    assert np.max(np.abs(j.jacobians - want)) < 1e-10
    # IK with the base free: q of nq values, its quaternion unit.
    ik = client.ik(name, fk.poses[1, 0], frame=foot, rows=["vx", "vy", "vz"], seeds=qs[0], base="free")
    assert bool(ik.converged) and ik.q.shape == (19,)
    assert abs(np.linalg.norm(ik.q[3:7]) - 1.0) < 1e-12
    client.delete(name)
