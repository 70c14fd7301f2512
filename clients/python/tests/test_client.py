"""The client against a real kinserve (see conftest.py): closed forms of the notes'
2R arm, HTTP against gRPC, errors, the model cache."""

from __future__ import annotations

import math
from typing import Any, Callable, Dict, List, Union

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
    return [
        lambda c: c.fk(robot, q),
        lambda c: c.fk(robot, q, frames=[frame]),
        lambda c: c.jacobian(robot, q, frame=frame, reference="frame", point=[0.0, 0.0, 0.1]),
        lambda c: c.jacobian(robot, q, frame=frame, rows=["vx", "vy", "vz"]),
        lambda c: c.inverse_velocity(robot, q, twist, frame=frame, nullspace=nullspace),
        lambda c: c.inverse_velocity(robot, q, twist, frame=frame, damping=0.05),
        lambda c: c.singularity(robot, q, frame=frame),
        lambda c: c.singularity(robot, q, frame=frame, rows=["vx", "vy", "vz"], threshold=0.1),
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
    assert e.value.message == "unknown robot `no_such_robot`"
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


def test_ik_bad_input_is_refused(client: Client) -> None:
    with pytest.raises(kinserve.InvalidArgument, match="norm"):
        client.ik("ur5e", [0.4, 0.2, 0.5, 0.5, 0, 0, 0])
    with pytest.raises(kinserve.InvalidArgument, match="seeds"):
        client.ik("ur5e", [0.4, 0.2, 0.5, 0, 1, 0, 0], seeds=[0, 0])
    with pytest.raises(kinserve.InvalidArgument, match="targets"):
        client.ik("ur5e", [[1, 2, 3]])
