"""The gRPC transport (``grpcio``, stubs in :mod:`kinserve.v1`)."""

from __future__ import annotations

import dataclasses
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

import grpc as _grpc
import numpy as np
import numpy.typing as npt

from . import errors
from ._base import ClientBase, Spec, client_error, unbatch
from .types import (
    ComputeResult,
    Deleted,
    FkResult,
    FrameVelocityResult,
    IkResult,
    IkSolution,
    InverseVelocityResult,
    JacobianDerivativeResult,
    JacobianResult,
    Joint,
    LimitViolation,
    NamedState,
    PlanningGroup,
    Robot,
    SingularityResult,
    StaticTorqueResult,
    UploadResult,
)
from .v1 import kinserve_pb2 as pb
from .v1 import kinserve_pb2_grpc as pb_grpc

__all__ = ["GrpcClient"]

_JOINT_TYPE = {
    pb.JOINT_TYPE_REVOLUTE: "revolute",
    pb.JOINT_TYPE_CONTINUOUS: "continuous",
    pb.JOINT_TYPE_PRISMATIC: "prismatic",
    pb.JOINT_TYPE_BALL: "ball",
}
_FORMAT = {pb.MODEL_FORMAT_URDF: "urdf", pb.MODEL_FORMAT_DH_JSON: "dh", pb.MODEL_FORMAT_MJCF: "mjcf"}
_OUTCOME = {
    pb.UPLOAD_OUTCOME_CREATED: "created",
    pb.UPLOAD_OUTCOME_UNCHANGED: "unchanged",
    pb.UPLOAD_OUTCOME_REPLACED: "replaced",
}
_REFERENCE_OUT = {pb.REFERENCE_BASE: "base", pb.REFERENCE_FRAME: "frame", pb.REFERENCE_UNSPECIFIED: "base"}


_OBJECTIVE = {
    "manipulability": pb.NULLSPACE_OBJECTIVE_MANIPULABILITY,
    "joint_limits": pb.NULLSPACE_OBJECTIVE_JOINT_LIMITS,
}

_SELECT = {
    "seed": pb.IK_SELECT_SEED,
    "manipulability": pb.IK_SELECT_MANIPULABILITY,
    "limit_margin": pb.IK_SELECT_LIMIT_MARGIN,
}


_LIMITS = {"warn": pb.LIMITS_MODE_WARN, "ignore": pb.LIMITS_MODE_IGNORE, "error": pb.LIMITS_MODE_ERROR}


def _limits(name: Optional[str]) -> Any:
    if name is None:
        return pb.LIMITS_MODE_UNSPECIFIED
    if name not in _LIMITS:
        raise client_error(f"limits: `{name}` is not a limits mode (expected `warn`, `ignore` or `error`)")
    return _LIMITS[name]


def _fill_common(msg: Any, common: Dict[str, Any]) -> None:
    """The request-wide options over q: limits, joint_names, fill_from."""
    msg.limits = _limits(common.get("limits"))
    msg.joint_names.extend(common.get("joint_names") or [])
    msg.fill_from = common.get("fill_from") or ""


def _limit_report(r: Any) -> Dict[str, Any]:
    """The response's joint values outside their limits, as result fields."""
    return {
        "out_of_limits": [
            LimitViolation(
                configuration=int(v.configuration), joint=v.joint, value=v.value, lower=v.lower, upper=v.upper
            )
            for v in r.out_of_limits
        ],
        "out_of_limits_total": int(r.out_of_limits_total),
    }


def _set_reference(msg: Any, name: Optional[str]) -> None:
    """``reference`` on a message: base, frame, or any frame's name (its axes:
    ``reference_frame``, the enum left unspecified)."""
    if name is None:
        msg.reference = pb.REFERENCE_UNSPECIFIED
    elif name == "base":
        msg.reference = pb.REFERENCE_BASE
    elif name == "frame":
        msg.reference = pb.REFERENCE_FRAME
    else:
        msg.reference_frame = name


def _reference_out(r: Any) -> str:
    """The answered axes: base, frame or the frame's name."""
    if r.reference == pb.REFERENCE_NAMED:
        return str(r.reference_frame)
    return _REFERENCE_OUT.get(r.reference, "base")


def _objective(name: Optional[str]) -> int:
    """`nullspace_objective` as the enum; an unknown name is refused with the message
    the server gives it over HTTP."""
    if name is None:
        return int(pb.NULLSPACE_OBJECTIVE_UNSPECIFIED)
    if name in _OBJECTIVE:
        return int(_OBJECTIVE[name])
    raise client_error(
        f"invalid argument `nullspace_objective`: `{name}` is not an objective; "
        'use "manipulability" or "joint_limits"'
    )


def _robot(d: Any) -> Robot:
    return Robot(
        id=d.id,
        name=d.name,
        robot_name=d.robot_name,
        dof=int(d.dof),
        joints=[
            Joint(
                j.name,
                _JOINT_TYPE.get(j.type, "unspecified"),
                j.lower if j.HasField("lower") else None,
                j.upper if j.HasField("upper") else None,
                j.velocity_limit if j.HasField("velocity_limit") else None,
                j.effort_limit if j.HasField("effort_limit") else None,
            )
            for j in d.joints
        ],
        frames=list(d.frames),
        tips=list(d.tips),
        mass=float(d.mass),
        bundled=bool(d.bundled),
        format=_FORMAT.get(d.format, "unspecified"),
        groups=[PlanningGroup(g.name, list(g.joints), g.tip or None) for g in d.groups],
        states=[NamedState(st.name, st.group, list(st.q)) for st in d.states],
        passive_joints=list(d.passive_joints),
        warnings=list(d.warnings),
        nq=int(d.nq) or int(d.dof),
        nv=int(d.nv) or int(d.dof),
        q_names=list(d.q_names),
        v_names=list(d.v_names),
    )


def _rows(arr: Optional[npt.NDArray[np.float64]]) -> Tuple[List[float], int]:
    """A per-configuration input as (flat values, rows): rows = 0 for one vector."""
    if arr is None:
        return [], 0
    return arr.ravel().tolist(), (0 if arr.ndim == 1 else int(arr.shape[0]))


def _shaped(values: Sequence[float], b: int, shape: Sequence[int], batched: bool, dtype: Any = np.float64) -> npt.NDArray[Any]:
    arr = np.asarray(values, dtype=dtype).reshape((b, *shape))
    return unbatch(arr, batched)


def _names(values: Sequence[Any], batched: bool) -> Any:
    return list(values) if batched else values[0]


def _scalars(values: Sequence[Any], batched: bool, dtype: Any = np.float64) -> Any:
    arr = np.asarray(values, dtype=dtype)
    return arr if batched else arr[0]


def _scalars_of(values: List[Any], batched: bool) -> Any:
    """A per-configuration list of Python values (joint names): the list, or its one
    value unbatched."""
    return values if batched else values[0]


# Option messages (FkOptions, ...) from a normalised spec: the single RPCs take the
# same fields flattened, so one function fills either.

def _fill_fk(msg: Any, s: Spec) -> None:
    msg.frames.extend(s["frames"] or [])
    msg.relative_to = s.get("relative_to") or ""
    fmt = s.get("pose_format")
    if fmt is not None:
        if fmt not in ("matrix", "xyzquat"):
            raise client_error(f"pose_format: `{fmt}` is not a pose format (expected `matrix` or `xyzquat`)")
        msg.pose_format = pb.POSE_FORMAT_MATRIX if fmt == "matrix" else pb.POSE_FORMAT_XYZ_QUAT


def _fill_jacobian(msg: Any, s: Spec) -> None:
    msg.frame = s["frame"] or ""
    _set_reference(msg, s["reference"])
    msg.rows.extend(s["rows"] or [])
    msg.point.extend(s["point"] or [])


def _fill_velocity(msg: Any, s: Spec) -> None:
    if s["frame"] is not None and s["frames"] is not None:
        raise client_error("frames: give `frame` or `frames`, not both")
    if s["frames"] is not None and not s["frames"]:
        raise client_error("frames: give at least one frame")
    msg.frame = s["frame"] or ""
    msg.frames.extend(s["frames"] or [])
    msg.rows.extend(s["rows"] or [])
    _set_reference(msg, s["reference"])
    twist, twist_rows = _rows(s["twist"])
    msg.twist.extend(twist)
    msg.twist_rows = twist_rows
    if s["damping"] is not None:
        msg.damping = float(s["damping"])
    if s["rank_tolerance"] is not None:
        msg.rank_tolerance = float(s["rank_tolerance"])
    ns, ns_rows = _rows(s["nullspace"])
    msg.nullspace.extend(ns)
    msg.nullspace_rows = ns_rows
    msg.joint_weights.extend(s["joint_weights"] or [])
    msg.task_weights.extend(s["task_weights"] or [])
    ad = s["adaptive_damping"]
    if ad is not None:
        msg.adaptive_damping.threshold = ad["threshold"]
        msg.adaptive_damping.max = ad["max"]
    vl = s["velocity_limits"]
    if vl is True:
        msg.velocity_limits.model = True
    elif vl is not None:
        msg.velocity_limits.limits.extend(vl)
    msg.nullspace_objective = _objective(s["nullspace_objective"])
    if s["nullspace_gain"] is not None:
        msg.nullspace_gain = float(s["nullspace_gain"])
    if s.get("group") is not None:
        msg.group = s["group"]


def _fill_singularity(msg: Any, s: Spec) -> None:
    msg.frame = s["frame"] or ""
    msg.rows.extend(s["rows"] or [])
    _set_reference(msg, s["reference"])
    if s["threshold"] is not None:
        msg.threshold = float(s["threshold"])
    msg.gradient = bool(s["gradient"])
    msg.ellipsoids = bool(s["ellipsoids"])


def _fill_torque(msg: Any, s: Spec) -> None:
    wrench, rows = _rows(s["wrench"])
    msg.wrench.extend(wrench)
    msg.wrench_rows = rows
    msg.frame = s["frame"] or ""
    _set_reference(msg, s["reference"])
    g = s["gravity"]
    if g is True:
        msg.gravity.mode = pb.GRAVITY_MODE_ON
    elif g is False:
        msg.gravity.mode = pb.GRAVITY_MODE_OFF
    elif g is not None:
        msg.gravity.vector.extend(g)
    p = s.get("payload")
    if p is not None:
        msg.payload.SetInParent()
        msg.payload.mass = p["mass"]
        msg.payload.frame = p.get("frame", "")
        msg.payload.com.extend(p.get("com", []))
    el = s.get("effort_limits")
    if el is True:
        msg.effort_limits.model = True
    elif el is not None and el is not False:
        msg.effort_limits.values.extend(el)
    c = s.get("payload_capacity")
    if c is not None:
        msg.payload_capacity.SetInParent()
        msg.payload_capacity.frame = c.get("frame", "")
        msg.payload_capacity.com.extend(c.get("com", []))
        msg.payload_capacity.load.extend(c.get("load", []))
        if c.get("reference") is not None:
            _set_reference(msg.payload_capacity, c["reference"])


def _fill_qdot(msg: Any, s: Spec) -> None:
    qdot, rows = _rows(s["qdot"])
    msg.qdot.extend(qdot)
    msg.qdot_rows = rows


def _fill_frame_velocity(msg: Any, s: Spec) -> None:
    # Empty `frames` would mean the tips in proto; HTTP refuses `[]`: so does this.
    if s["frames"] is not None and not s["frames"]:
        raise client_error("frames: give at least one frame (or omit it for the tips)")
    _fill_qdot(msg, s)
    msg.frames.extend(s["frames"] or [])
    _set_reference(msg, s["reference"])


def _fill_jacobian_derivative(msg: Any, s: Spec) -> None:
    _fill_qdot(msg, s)
    _fill_jacobian(msg, s)


_FILL: Dict[str, Callable[[Any, Spec], None]] = {
    "fk": _fill_fk,
    "jacobian": _fill_jacobian,
    "inverse_velocity": _fill_velocity,
    "singularity": _fill_singularity,
    "static_torque": _fill_torque,
    "frame_velocity": _fill_frame_velocity,
    "jacobian_derivative": _fill_jacobian_derivative,
}

_REQUEST = {
    "fk": pb.ForwardKinematicsRequest,
    "jacobian": pb.JacobianRequest,
    "inverse_velocity": pb.InverseVelocityRequest,
    "singularity": pb.SingularityRequest,
    "static_torque": pb.StaticTorqueRequest,
    "frame_velocity": pb.FrameVelocityRequest,
    "jacobian_derivative": pb.JacobianDerivativeRequest,
}
_RPC = {
    "fk": "ForwardKinematics",
    "jacobian": "Jacobian",
    "inverse_velocity": "InverseVelocity",
    "singularity": "Singularity",
    "static_torque": "StaticTorque",
    "frame_velocity": "FrameVelocity",
    "jacobian_derivative": "JacobianDerivative",
}
_RESULT_FIELD = {
    "fk": "fk",
    "jacobian": "jacobian",
    "inverse_velocity": "inverse_velocity",
    "singularity": "singularity",
    "static_torque": "static_torque",
    "frame_velocity": "frame_velocity",
    "jacobian_derivative": "jacobian_derivative",
}


def _parse(op: str, r: Any, b: int, n: int, batched: bool, spec: Spec) -> Any:
    """A result message as the client's result, shaped (B, ...) or unbatched; `spec`
    (the request's) tells the answers that are there only when asked."""
    if op == "fk":
        frames = list(r.frames)
        if r.pose_format == pb.POSE_FORMAT_XYZ_QUAT:
            return FkResult(
                frames=frames,
                poses=_shaped(r.poses, b, (len(frames), 7), batched),
                pose_format="xyzquat",
                relative_to=r.relative_to or None,
            )
        return FkResult(
            frames=frames, poses=_shaped(r.poses, b, (len(frames), 4, 4), batched), relative_to=r.relative_to or None
        )
    if op == "jacobian":
        return JacobianResult(
            frame=r.frame,
            reference=_reference_out(r),
            rows=list(r.rows),
            columns=list(r.columns),
            jacobians=_shaped(r.jacobians, b, (len(r.rows), n), batched),
        )
    if op == "inverse_velocity":
        return InverseVelocityResult(
            frames=list(r.frames),
            rows=list(r.rows),
            qdot=_shaped(r.qdot, b, (n,), batched),
            rank=_scalars(r.rank, batched, np.uint32),
            sigma_min=_scalars(r.sigma_min, batched),
            damping=float(r.damping),
            residual=_scalars(r.residual, batched),
            applied_damping=_scalars(r.applied_damping, batched) if len(r.applied_damping) else None,
            scale=_scalars(r.scale, batched) if len(r.scale) else None,
            # "" where the scale is 1: None, as HTTP's `null`.
            limiting_joint=_scalars_of([j or None for j in r.limiting_joint], batched)
            if len(r.limiting_joint)
            else None,
            joint_names=list(r.joint_names),
            group=r.group or None,
        )
    if op == "singularity":
        k, m = int(r.k), len(r.rows)
        return SingularityResult(
            frame=r.frame,
            rows=list(r.rows),
            threshold=float(r.threshold),
            singular_values=_shaped(r.singular_values, b, (k,), batched),
            manipulability=_scalars(r.manipulability, batched),
            condition_number=_scalars(r.condition_number, batched),
            determinant=_scalars(r.determinant, batched) if len(r.determinant) else None,
            singular=_scalars(r.singular, batched, np.bool_),
            lost_direction=_shaped(r.lost_direction, b, (m,), batched),
            null_motion=_shaped(r.null_motion, b, (n,), batched),
            manipulability_gradient=_shaped(r.manipulability_gradient, b, (n,), batched)
            if spec["gradient"]
            else None,
            ellipsoid_axes=_shaped(r.ellipsoid_axes, b, (k, m), batched) if spec["ellipsoids"] else None,
        )
    if op == "static_torque":
        return StaticTorqueResult(
            reference=_reference_out(r),
            torque=_shaped(r.torque, b, (n,), batched),
            frame=r.frame if r.HasField("frame") else None,
            gravity_torque=_shaped(r.gravity_torque, b, (n,), batched) if len(r.gravity_torque) else None,
            gravity=np.asarray(r.gravity, dtype=np.float64) if len(r.gravity) else None,
            payload_torque=_shaped(r.payload_torque, b, (n,), batched) if len(r.payload_torque) else None,
            load_ratio=_shaped(r.load_ratio, b, (n,), batched) if len(r.load_ratio) else None,
            max_load_ratio=_scalars(r.max_load_ratio, batched) if len(r.max_load_ratio) else None,
            limiting_joint=_names(r.limiting_joint, batched) if len(r.limiting_joint) else None,
            within_limits=_scalars(r.within_limits, batched, np.bool_) if len(r.within_limits) else None,
            payload_capacity=_scalars(r.payload_capacity, batched) if len(r.payload_capacity) else None,
            capacity_joint=_names([x or None for x in r.capacity_joint], batched) if len(r.capacity_joint) else None,
        )
    if op == "frame_velocity":
        frames = list(r.frames)
        return FrameVelocityResult(
            frames=frames,
            reference=_reference_out(r),
            twists=_shaped(r.twists, b, (len(frames), 6), batched),
        )
    if op == "jacobian_derivative":
        m = len(r.rows)
        return JacobianDerivativeResult(
            frame=r.frame,
            reference=_reference_out(r),
            rows=list(r.rows),
            columns=list(r.columns),
            jacobian_derivatives=_shaped(r.jacobian_derivatives, b, (m, n), batched),
            drift=_shaped(r.drift, b, (m,), batched),
        )
    raise AssertionError(op)


class GrpcClient(ClientBase):
    """kinserve over gRPC (packed doubles: no JSON cost on large batches).

    >>> kin = GrpcClient("127.0.0.1:50051")                   # doctest: +SKIP
    >>> kin.fk("planar_2r", [[0.3, -1.1], [0, 0]]).poses.shape  # doctest: +SKIP
    (2, 1, 4, 4)

    Args:
        target: ``host:port`` of the gRPC listener (any grpcio target, e.g.
            ``dns:///kinserve-grpc.ns.svc:50051`` with ``round_robin``).
        admin_token: sent as metadata ``authorization: Bearer …`` on Upload and Delete.
        timeout: seconds per call (the call's deadline, which the server honours).
        max_message_bytes: largest message sent or received.
        options: more channel options, e.g. ``[("grpc.lb_policy_name", "round_robin")]``.
        channel: a ready channel to use instead (``target`` is then ignored).
    """

    def __init__(
        self,
        target: str = "127.0.0.1:50051",
        *,
        admin_token: Optional[str] = None,
        timeout: Optional[float] = 60.0,
        max_message_bytes: int = 64 * 1024 * 1024,
        options: Optional[Sequence[Tuple[str, Any]]] = None,
        channel: Optional[_grpc.Channel] = None,
    ) -> None:
        self.target = target
        self.admin_token = admin_token
        self.timeout = timeout
        opts = [
            ("grpc.max_send_message_length", max_message_bytes),
            ("grpc.max_receive_message_length", max_message_bytes),
            *(options or []),
        ]
        self._channel = channel or _grpc.insecure_channel(target, options=opts)
        self._robots = pb_grpc.RobotsStub(self._channel)
        self._kin = pb_grpc.KinematicsStub(self._channel)

    def _invoke(self, method: Callable[..., Any], request: Any, admin: bool = False) -> Any:
        metadata = None
        if admin and self.admin_token is not None:
            metadata = (("authorization", f"Bearer {self.admin_token}"),)
        try:
            return method(request, timeout=self.timeout, metadata=metadata)
        except _grpc.RpcError as e:
            code = e.code() if hasattr(e, "code") else None
            name = code.name if code is not None else "UNKNOWN"
            details = e.details() if hasattr(e, "details") else str(e)
            raise errors.from_grpc(name, details or name) from None

    # ---------------------------------------------------------------- model cache

    def robots(self) -> List[Robot]:
        return [_robot(d) for d in self._invoke(self._robots.List, pb.ListRequest()).robots]

    def robot(self, robot: str) -> Robot:
        return _robot(self._invoke(self._robots.Get, pb.GetRequest(robot=robot)).robot)

    def _upload(
        self,
        name: str,
        format: str,
        text: str,
        replace: bool,
        srdf: Optional[str] = None,
        srdf_lenient: bool = False,
        floating_base: bool = False,
    ) -> UploadResult:
        req = pb.UploadRequest(
            name=name, replace=replace, srdf=srdf or "", srdf_lenient=srdf_lenient, floating_base=floating_base
        )
        if format == "urdf":
            req.urdf = text
        elif format == "mjcf":
            req.mjcf = text
        else:
            req.dh_json = text
        r = self._invoke(self._robots.Upload, req, admin=True)
        return UploadResult(robot=_robot(r.robot), outcome=_OUTCOME.get(r.outcome, "unspecified"))

    def _delete(self, robot: str) -> Deleted:
        r = self._invoke(self._robots.Delete, pb.DeleteRequest(robot=robot), admin=True)
        return Deleted(name=r.robot.name, id=r.robot.id)

    # ---------------------------------------------------------------- kinematics

    @staticmethod
    def _q(req: Any, q: npt.NDArray[np.float64], batched: bool) -> None:
        req.q.extend(q.ravel().tolist())
        req.batch_size = int(q.shape[0]) if batched else 0

    def _call(
        self, op: str, robot: str, q: npt.NDArray[np.float64], batched: bool, spec: Spec, common: Dict[str, Any]
    ) -> Any:
        req = _REQUEST[op](robot=robot)
        _fill_common(req, common)
        self._q(req, q, batched)
        _FILL[op](req, spec)
        r = self._invoke(getattr(self._kin, _RPC[op]), req)
        out = _parse(op, getattr(r, _RESULT_FIELD[op]), int(r.batch_size), int(r.dof), batched, spec)
        return dataclasses.replace(out, robot_id=r.robot_id, **_limit_report(r))

    def _compute(
        self, robot: str, q: npt.NDArray[np.float64], batched: bool, specs: Dict[str, Spec], common: Dict[str, Any]
    ) -> ComputeResult:
        req = pb.ComputeRequest(robot=robot)
        _fill_common(req, common)
        self._q(req, q, batched)
        for op, spec in specs.items():
            part = getattr(req, op)
            part.SetInParent()
            _FILL[op](part, spec)
        r = self._invoke(self._kin.Compute, req)
        b, n = int(r.batch_size), int(r.dof)
        parts = {op: _parse(op, getattr(r, op), b, n, batched, specs[op]) for op in specs if r.HasField(op)}
        parts = {op: dataclasses.replace(p, robot_id=r.robot_id) for op, p in parts.items()}
        return ComputeResult(robot=r.robot, robot_id=r.robot_id, **parts, **_limit_report(r))

    def _ik(self, robot: str, targets: npt.NDArray[np.float64], fmt: str, batched: bool, spec: Spec) -> IkResult:
        seeds, seeds_rows = _rows(spec["seeds"])
        req = pb.InverseKinematicsRequest(
            robot=robot,
            targets=targets.ravel().tolist(),
            batch_size=int(targets.shape[0]) if batched else 0,
            format=pb.POSE_FORMAT_MATRIX if fmt == "matrix" else pb.POSE_FORMAT_XYZ_QUAT,
            frame=spec["frame"] or "",
            frames=spec["frames"] or [],
            rows=spec["rows"] or [],
            seeds=seeds,
            seeds_rows=seeds_rows,
            seed_joint_names=spec["seed_joint_names"] or [],
            seed_fill_from=spec["seed_fill_from"] or "",
            group=spec["group"] or "",
            base=spec["base"] or "",
            select=_SELECT[spec["select"]] if spec["select"] is not None else pb.IK_SELECT_UNSPECIFIED,
            trajectory=bool(spec["trajectory"]),
        )
        for k in ("position_tolerance", "orientation_tolerance", "max_iterations", "max_attempts",
                  "rng_seed", "solutions", "max_step"):
            if spec[k] is not None:
                setattr(req, k, spec[k])
        r = self._invoke(self._kin.InverseKinematics, req)
        ts = list(r.targets)

        def sols(t: Any) -> List[IkSolution]:
            return [IkSolution(np.asarray(s.q, dtype=np.float64), s.position_error, s.orientation_error) for s in t.solutions]

        solutions: Any = None
        if spec["solutions"] is not None and spec["solutions"] > 1:
            solutions = [sols(t) for t in ts] if batched else sols(ts[0])
        return IkResult(
            robot_id=r.robot_id,
            frames=list(r.frames),
            rows=list(r.rows),
            position_tolerance=r.position_tolerance,
            orientation_tolerance=r.orientation_tolerance,
            q=_shaped([x for t in ts for x in t.q], len(ts), (int(r.dof),), batched),
            converged=_scalars([t.converged for t in ts], batched, dtype=bool),
            position_error=_scalars([t.position_error for t in ts], batched),
            orientation_error=_scalars([t.orientation_error for t in ts], batched),
            iterations=_scalars([t.iterations for t in ts], batched, dtype=np.int64),
            attempts=_scalars([t.attempts for t in ts], batched, dtype=np.int64),
            solutions=solutions,
            joint_names=list(r.joint_names),
            group=r.group or None,
        )

    def close(self) -> None:
        self._channel.close()

    def ready(self, timeout: float = 5.0) -> bool:
        """Whether the channel connects within ``timeout`` seconds."""
        try:
            _grpc.channel_ready_future(self._channel).result(timeout=timeout)
            return True
        except _grpc.FutureTimeoutError:
            return False

