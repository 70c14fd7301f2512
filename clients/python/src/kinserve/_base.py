"""The methods both clients share; the transports implement `_call` and `_compute`."""

from __future__ import annotations

import abc
from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence, Tuple, TypeVar, Union

import numpy as np
import numpy.typing as npt

from .errors import AlreadyExists, InvalidArgument, NotFound
from .types import (
    AdaptiveDamping,
    ArrayLike,
    ComputeResult,
    Deleted,
    FkOptions,
    FkResult,
    FrameVelocityOptions,
    FrameVelocityResult,
    Gravity,
    IkResult,
    InverseVelocityOptions,
    InverseVelocityResult,
    JacobianDerivativeOptions,
    JacobianDerivativeResult,
    JacobianOptions,
    JacobianResult,
    Payload,
    PayloadCapacity,
    PayloadPoint,
    Robot,
    SingularityOptions,
    SingularityResult,
    StaticTorqueOptions,
    StaticTorqueResult,
    UploadResult,
    VelocityLimits,
)

#: A normalised operation spec: option name -> value (None = not given).
Spec = Dict[str, Any]

T = TypeVar("T")


class Kept:
    """An upload this client made: what it sent (to send again) and the id it got."""

    __slots__ = ("name", "format", "text", "srdf", "id", "srdf_lenient", "floating_base")

    def __init__(
        self,
        name: str,
        format: str,
        text: str,
        srdf: Optional[str],
        id: str,
        srdf_lenient: bool = False,
        floating_base: bool = False,
    ) -> None:
        self.name = name
        self.format = format
        self.text = text
        self.srdf = srdf
        self.id = id
        self.srdf_lenient = srdf_lenient
        self.floating_base = floating_base


def is_unknown_robot(e: NotFound, robot: str) -> bool:
    """True when ``e`` says the server does not have ``robot`` (a name or an id): over
    HTTP the codes ``unknown_robot`` / ``unknown_robot_id``, over gRPC a NOT_FOUND whose
    message is the server's ``unknown robot `…``` or ``unknown robot id `…```."""
    if e.code in ("unknown_robot", "unknown_robot_id"):
        return True
    return e.grpc_code == "NOT_FOUND" and (
        e.message.startswith(f"unknown robot `{robot}`") or e.message.startswith(f"unknown robot id `{robot}`")
    )

OPS = (
    "fk",
    "jacobian",
    "inverse_velocity",
    "singularity",
    "static_torque",
    "frame_velocity",
    "jacobian_derivative",
)


def client_error(message: str) -> InvalidArgument:
    return InvalidArgument(message, code="client")


def as_q(q: ArrayLike) -> Tuple[npt.NDArray[np.float64], bool]:
    """q as a float64 array and whether it is batched: (B, n) -> batched, (n,) -> not."""
    try:
        arr = np.asarray(q, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise client_error(f"q: not an array of numbers: {e}") from e
    if arr.ndim == 1:
        return arr, False
    if arr.ndim == 2:
        return arr, True
    raise client_error(f"q: expected shape (B, n) or (n,), got {arr.shape}")


def as_named_q(q: Any) -> Tuple[npt.NDArray[np.float64], bool, Optional[List[str]]]:
    """As :func:`as_q`, and a dict ``{joint: value}`` (one configuration) as its values
    and their joint names."""
    if isinstance(q, dict):
        names = [str(k) for k in q]
        arr, _ = as_q([q[k] for k in q])
        return arr, False, names
    if isinstance(q, str):
        # a named state: no column given, every joint from it
        return np.zeros(0), False, None
    arr, b = as_q(q)
    return arr, b, None


def q_options(
    limits: Optional[str], joint_names: Optional[Sequence[str]], fill_from: Optional[str], named: Optional[List[str]]
) -> Dict[str, Any]:
    """The request-wide options over q: ``limits``, ``joint_names`` (q's columns; from a
    dict q), ``fill_from``."""
    if named is not None and joint_names is not None:
        raise client_error("joint_names: q is a dict of joint values by name already")
    names = named if named is not None else as_names(joint_names)
    return {"limits": limits, "joint_names": names, "fill_from": fill_from}


def with_state(q: Any, common: Dict[str, Any]) -> Dict[str, Any]:
    """A q that names a state (``"ready"``) as ``fill_from`` for every joint."""
    if isinstance(q, str):
        if common.get("fill_from") is not None:
            raise client_error("fill_from: q names a state already")
        # gRPC: no values and the state as fill_from; HTTP sends "q": "<state>" itself.
        return {**common, "joint_names": None, "fill_from": q, "q_state": q}
    return common


def as_rows(name: str, value: Optional[ArrayLike], width: Optional[int] = None) -> Optional[npt.NDArray[np.float64]]:
    """A per-configuration input (twist, wrench, nullspace, qdot): (m,) for every
    configuration or (B, m) / (1, m), as float64."""
    if value is None:
        return None
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise client_error(f"{name}: not an array of numbers: {e}") from e
    if arr.ndim not in (1, 2):
        raise client_error(f"{name}: expected shape (m,) or (B, m), got {arr.shape}")
    if width is not None and arr.shape[-1] != width:
        raise client_error(f"{name}: expected {width} values per row, got {arr.shape[-1]}")
    return arr


def as_vector(name: str, value: Optional[ArrayLike]) -> Optional[List[float]]:
    if value is None:
        return None
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise client_error(f"{name}: not an array of numbers: {e}") from e
    if arr.ndim != 1:
        raise client_error(f"{name}: expected a vector, got shape {arr.shape}")
    return [float(v) for v in arr]


def as_weights(name: str, value: Optional[ArrayLike]) -> Optional[List[float]]:
    """Joint or task weights, or given velocity limits: a non-empty vector (gRPC reads an
    empty list as none given, HTTP refuses it: refused here on both)."""
    vec = as_vector(name, value)
    if vec is not None and not vec:
        per = "task row" if name == "task_weights" else "joint"
        raise client_error(f"{name}: empty; give one value per {per}, or omit it")
    return vec


def adaptive_value(value: Optional[AdaptiveDamping]) -> Optional[Dict[str, float]]:
    """`adaptive_damping` as {"threshold": ε, "max": λ_max}; the server checks both > 0."""
    if value is None:
        return None
    raw: Any = value  # a user's dict: checked here, not trusted to be the TypedDict
    if not isinstance(raw, Mapping):
        raise client_error("adaptive_damping: expected {\"threshold\": ε, \"max\": λ_max}")
    extra = sorted(str(k) for k in set(raw) - {"threshold", "max"})
    if extra:
        raise client_error(f"adaptive_damping: unknown field `{extra[0]}` (expected `threshold` and `max`)")
    out: Dict[str, float] = {}
    for k in ("threshold", "max"):
        if k not in raw:
            raise client_error(f"adaptive_damping.{k}: missing (expected `threshold` and `max`)")
        try:
            out[k] = float(raw[k])
        except (TypeError, ValueError) as e:
            raise client_error(f"adaptive_damping.{k}: not a number: {e}") from e
    return out


def velocity_limits_value(value: Optional[VelocityLimits]) -> Any:
    """`velocity_limits` as None (none), True (the model's) or the list of n limits;
    `False` is none."""
    if value is None or isinstance(value, (bool, np.bool_)):
        return True if value is not None and bool(value) else None
    return as_weights("velocity_limits", value)


def objective_value(value: Optional[str]) -> Optional[str]:
    """`nullspace_objective` as given: a name, which the server checks (over gRPC the
    client maps it to the enum and refuses an unknown one with the server's message);
    anything but a string is refused here on both transports."""
    if value is None:
        return None
    raw: Any = value
    if not isinstance(raw, str):
        raise client_error(
            f"nullspace_objective: expected \"manipulability\" or \"joint_limits\", got {type(raw).__name__}"
        )
    return raw


def flag_value(value: Optional[bool]) -> Optional[bool]:
    """An answer-extending flag (`gradient`, `ellipsoids`): ``True`` or not sent (the
    server's default is false)."""
    return True if value is not None and bool(value) else None


def as_names(value: Optional[Sequence[str]]) -> Optional[List[str]]:
    if value is None:
        return None
    if isinstance(value, str):
        return [value]
    return [str(v) for v in value]


def as_targets(targets: ArrayLike, frames: int) -> Tuple[npt.NDArray[np.float64], str, bool]:
    """IK targets as float64, their format ("matrix" or "xyzq") and whether batched:
    (4, 4) or (7,) per pose; one more leading axis with several frames; one more for B."""
    try:
        arr = np.asarray(targets, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise client_error(f"targets: not an array of numbers: {e}") from e
    if arr.ndim >= 2 and arr.shape[-2:] == (4, 4):
        fmt, base = "matrix", 2
    elif arr.ndim >= 1 and arr.shape[-1] == 7:
        fmt, base = "xyzq", 1
    else:
        raise client_error(f"targets: expected poses of shape (4, 4) or (7,), got {arr.shape}")
    if frames > 1:
        base += 1
    if arr.ndim not in (base, base + 1):
        raise client_error(f"targets: expected {base} or {base + 1} dimensions, got shape {arr.shape}")
    return arr, fmt, arr.ndim == base + 1


def fk_spec(opts: FkOptions) -> Spec:
    return {
        "frames": as_names(opts.get("frames")),
        "pose_format": opts.get("pose_format"),
        "relative_to": opts.get("relative_to"),
    }


def jacobian_spec(opts: JacobianOptions) -> Spec:
    return {
        "frame": opts.get("frame"),
        "reference": opts.get("reference"),
        "rows": as_names(opts.get("rows")),
        "point": as_vector("point", opts.get("point")),
    }


def velocity_spec(opts: InverseVelocityOptions) -> Spec:
    return {
        "twist": as_rows("twist", opts["twist"]),
        "frame": opts.get("frame"),
        "frames": as_names(opts.get("frames")),
        "rows": as_names(opts.get("rows")),
        "reference": opts.get("reference"),
        "damping": opts.get("damping"),
        "rank_tolerance": opts.get("rank_tolerance"),
        "nullspace": as_rows("nullspace", opts.get("nullspace")),
        "joint_weights": as_weights("joint_weights", opts.get("joint_weights")),
        "task_weights": as_weights("task_weights", opts.get("task_weights")),
        "adaptive_damping": adaptive_value(opts.get("adaptive_damping")),
        "velocity_limits": velocity_limits_value(opts.get("velocity_limits")),
        "nullspace_objective": objective_value(opts.get("nullspace_objective")),
        "nullspace_gain": opts.get("nullspace_gain"),
    }


def singularity_spec(opts: SingularityOptions) -> Spec:
    return {
        "frame": opts.get("frame"),
        "rows": as_names(opts.get("rows")),
        "reference": opts.get("reference"),
        "threshold": opts.get("threshold"),
        "gradient": flag_value(opts.get("gradient")),
        "ellipsoids": flag_value(opts.get("ellipsoids")),
    }


def gravity_value(g: Optional[Gravity]) -> Any:
    if g is None or isinstance(g, (bool, np.bool_)):
        return None if g is None else bool(g)
    vec = as_vector("gravity", g)
    if vec is None or len(vec) != 3:
        raise client_error("gravity: expected true, false or [gx, gy, gz]")
    return vec


def point_value(field: str, p: Optional[Any], mass: bool = False) -> Any:
    """A payload ({mass, frame?, com?}) or a capacity point ({frame?, com?}) with
    the absent keys left out."""
    if p is None:
        return None
    out: Dict[str, Any] = {}
    if mass:
        if "mass" not in p:
            raise client_error(f"{field}: give its mass")
        out["mass"] = float(p["mass"])
    if p.get("frame") is not None:
        out["frame"] = p["frame"]
    com = as_vector(f"{field}.com", p.get("com"))
    if com is not None:
        out["com"] = [float(x) for x in com]
    return out


def capacity_value(c: Optional[Any]) -> Any:
    """A payload-capacity question ({frame?, com?, load?, reference?}) with the absent
    keys left out."""
    if c is None:
        return None
    out = point_value("payload_capacity", c)
    load = as_vector("payload_capacity.load", c.get("load"))
    if load is not None:
        out["load"] = load
    if c.get("reference") is not None:
        out["reference"] = c["reference"]
    return out


def effort_limits_value(v: Optional[Any]) -> Any:
    if v is None or isinstance(v, (bool, np.bool_)):
        return None if v is None else bool(v)
    vec = as_vector("effort_limits", v)
    return None if vec is None else [float(x) for x in vec]


def torque_spec(opts: StaticTorqueOptions) -> Spec:
    return {
        "wrench": as_rows("wrench", opts.get("wrench"), 6),
        "frame": opts.get("frame"),
        "reference": opts.get("reference"),
        "gravity": gravity_value(opts.get("gravity")),
        "payload": point_value("payload", opts.get("payload"), mass=True),
        "effort_limits": effort_limits_value(opts.get("effort_limits")),
        "payload_capacity": capacity_value(opts.get("payload_capacity")),
    }


def frame_velocity_spec(opts: FrameVelocityOptions) -> Spec:
    return {
        "qdot": as_rows("qdot", opts["qdot"]),
        "frames": as_names(opts.get("frames")),
        "reference": opts.get("reference"),
    }


def jacobian_derivative_spec(opts: JacobianDerivativeOptions) -> Spec:
    return {
        "qdot": as_rows("qdot", opts["qdot"]),
        "frame": opts.get("frame"),
        "reference": opts.get("reference"),
        "rows": as_names(opts.get("rows")),
        "point": as_vector("point", opts.get("point")),
    }


SPEC_OF = {
    "fk": fk_spec,
    "jacobian": jacobian_spec,
    "inverse_velocity": velocity_spec,
    "singularity": singularity_spec,
    "static_torque": torque_spec,
    "frame_velocity": frame_velocity_spec,
    "jacobian_derivative": jacobian_derivative_spec,
}


class ClientBase(abc.ABC):
    """The API of both clients. Every method raises a :class:`~kinserve.KinserveError`
    subclass on an error answer."""

    # ---------------------------------------------------------------- model cache

    #: The documents this client uploaded, by name (see :meth:`upload`).
    _kept_uploads: Dict[str, Kept]

    def _kept(self) -> Dict[str, Kept]:
        try:
            return self._kept_uploads
        except AttributeError:
            self._kept_uploads = {}
            return self._kept_uploads

    def kept_uploads(self) -> List[str]:
        """The names of the robots this client uploaded and would upload again (see
        :meth:`upload`)."""
        return sorted(self._kept())

    @abc.abstractmethod
    def robots(self) -> List[Robot]:
        """Every cached robot, sorted by name."""

    @abc.abstractmethod
    def robot(self, robot: str) -> Robot:
        """One robot, by name or id."""

    @abc.abstractmethod
    def _upload(
        self,
        name: str,
        format: str,
        text: str,
        replace: bool,
        srdf: Optional[str] = None,
        srdf_lenient: bool = False,
        floating_base: bool = False,
    ) -> UploadResult: ...

    def upload(
        self,
        name: str,
        *,
        urdf: Optional[str] = None,
        dh: Optional[str] = None,
        replace: bool = False,
        mjcf: Optional[str] = None,
        srdf: Optional[str] = None,
        srdf_lenient: bool = False,
        floating_base: bool = False,
    ) -> UploadResult:
        """Caches a model under ``name``: a URDF document, an MJCF (MuJoCo XML) document
        with its includes inlined, or a DH table (JSON text), with an optional ``srdf``
        (groups, named states, passive joints) for a URDF or MJCF; ``srdf_lenient`` skips
        the SRDF's elements naming what the model lacks, listed in ``robot.warnings``,
        instead of refusing it. ``floating_base`` (URDF, MJCF) adds a free-flyer
        ``root_joint`` from a fixed frame ``world`` to the root link: q then has
        ``robot.nq`` entries (``[x, y, z, qw, qx, qy, qz, joints…]``), q̇, torques and
        Jacobian columns ``robot.nv`` (= nq − 1). Needs the admin token when the server
        has one.

        The client keeps what it uploaded: when a kinematics call on that robot (by name
        or by the id this upload answered) gets ``unknown robot`` or ``unknown robot
        id`` — a server restarted without a model store, another replica without a
        shared one — it uploads the document again (without ``replace``) and retries
        the call once; every kinematics call is a pure function, so the retry answers
        what the first call would have. :meth:`delete` forgets the document."""
        given = [(f, t) for f, t in (("urdf", urdf), ("dh", dh), ("mjcf", mjcf)) if t is not None]
        if len(given) != 1:
            raise client_error("upload: give `urdf`, `mjcf` or `dh` (exactly one)")
        fmt, text = given[0]
        r = self._upload(name, fmt, text, replace, srdf, srdf_lenient, floating_base)
        self._kept()[name] = Kept(name, fmt, text, srdf, r.robot.id, srdf_lenient, floating_base)
        return r

    def _reupload(self, robot: str) -> bool:
        """Uploads again the kept document of ``robot`` (a name or a kept id); False
        when this client did not upload it."""
        kept = self._kept().get(robot) or next((k for k in self._kept().values() if k.id == robot), None)
        if kept is None:
            return False
        try:
            r = self._upload(
                kept.name, kept.format, kept.text, False, kept.srdf, kept.srdf_lenient, kept.floating_base
            )
            kept.id = r.robot.id
        except AlreadyExists:
            # Uploaded in between (another client, or the shared store): the retry
            # answers with what the server holds now.
            pass
        return True

    def _again(self, robot: str, call: Callable[[], T]) -> T:
        """``call()``; when it finds that the server does not know ``robot`` and this
        client uploaded it, the upload again and ``call()`` once more."""
        try:
            return call()
        except NotFound as e:
            if not is_unknown_robot(e, robot) or not self._reupload(robot):
                raise
        return call()

    @abc.abstractmethod
    def _delete(self, robot: str) -> Deleted: ...

    def delete(self, robot: str) -> Deleted:
        """Removes an uploaded robot (bundled robots cannot be deleted); the client
        forgets its document (it will not upload it again)."""
        d = self._delete(robot)
        self._kept().pop(d.name, None)
        return d

    # ---------------------------------------------------------------- kinematics

    @abc.abstractmethod
    def _call(
        self, op: str, robot: str, q: npt.NDArray[np.float64], batched: bool, spec: Spec, common: Dict[str, Any]
    ) -> Any: ...

    @abc.abstractmethod
    def _compute(
        self, robot: str, q: npt.NDArray[np.float64], batched: bool, specs: Dict[str, Spec], common: Dict[str, Any]
    ) -> ComputeResult: ...

    def fk(
        self,
        robot: str,
        q: ArrayLike,
        *,
        frames: Optional[Sequence[str]] = None,
        pose_format: Optional[str] = None,
        relative_to: Optional[str] = None,
        limits: Optional[str] = None,
        joint_names: Optional[Sequence[str]] = None,
        fill_from: Optional[str] = None,
    ) -> FkResult:
        """Poses ``T_base_frame`` of ``frames`` (default: every tip): (B, K, 4, 4), or
        (K, 4, 4) for a 1-D q; with ``pose_format="xyzquat"`` (B, K, 7) rows x, y, z, w,
        qx, qy, qz; with ``relative_to`` the poses ``T_B_frame`` in that frame B."""
        qa, b, named = as_named_q(q)
        common = with_state(q, q_options(limits, joint_names, fill_from, named))
        spec = {"frames": as_names(frames), "pose_format": pose_format, "relative_to": relative_to}
        r: FkResult = self._again(robot, lambda: self._call("fk", robot, qa, b, spec, common))
        return r

    def jacobian(
        self,
        robot: str,
        q: ArrayLike,
        *,
        frame: Optional[str] = None,
        reference: Optional[str] = None,
        rows: Optional[Sequence[str]] = None,
        point: Optional[ArrayLike] = None,
        limits: Optional[str] = None,
        joint_names: Optional[Sequence[str]] = None,
        fill_from: Optional[str] = None,
    ) -> JacobianResult:
        """Geometric Jacobian of ``frame`` (default: the single tip), rows ``[w; v]`` in
        ``reference`` ("base" or "frame") axes: (B, m, n), or (m, n) for a 1-D q."""
        qa, b, named = as_named_q(q)
        common = with_state(q, q_options(limits, joint_names, fill_from, named))
        spec = {"frame": frame, "reference": reference, "rows": as_names(rows), "point": as_vector("point", point)}
        r: JacobianResult = self._again(robot, lambda: self._call("jacobian", robot, qa, b, spec, common))
        return r

    def inverse_velocity(
        self,
        robot: str,
        q: ArrayLike,
        twist: ArrayLike,
        *,
        frame: Optional[str] = None,
        frames: Optional[Sequence[str]] = None,
        rows: Optional[Sequence[str]] = None,
        reference: Optional[str] = None,
        damping: Optional[float] = None,
        rank_tolerance: Optional[float] = None,
        nullspace: Optional[ArrayLike] = None,
        joint_weights: Optional[ArrayLike] = None,
        task_weights: Optional[ArrayLike] = None,
        adaptive_damping: Optional[AdaptiveDamping] = None,
        velocity_limits: Optional[VelocityLimits] = None,
        nullspace_objective: Optional[str] = None,
        nullspace_gain: Optional[float] = None,
        group: Optional[str] = None,
        limits: Optional[str] = None,
        joint_names: Optional[Sequence[str]] = None,
        fill_from: Optional[str] = None,
    ) -> InverseVelocityResult:
        """Joint velocities q̇ = J⁺ξ (damped least squares when ``damping`` > 0), plus
        ``nullspace`` projected through (I − J⁺J). ``twist``: (m,) for every
        configuration or (B, m).

        ``joint_weights`` (n values > 0) minimise Σ w_q,i q̇_i² (a heavier joint moves
        less) and ``task_weights`` (m values > 0) Σ w_x,r (J q̇ − ξ)_r²: least squares on
        W_x^½ J W_q^−½. ``adaptive_damping`` ``{"threshold": ε, "max": λ_max}`` instead of
        ``damping``: λ = λ_max·√(1 − (σ_min/ε)²) below ε, else 0 (``applied_damping``).
        ``velocity_limits`` (``True``: the model's, or n limits) scales q̇ by one factor
        so that every |q̇_i| is within its limit (``scale``, ``limiting_joint``).

        ``nullspace_objective`` instead of ``nullspace`` (not both): the nullspace
        velocity q̇₀ from an objective, projected as a given one is:
        ``"manipulability"`` climbs the task's manipulability w (q̇₀ = k ∂w/∂q, the
        ``manipulability_gradient`` that :meth:`singularity` answers for the same
        frame, rows and reference), ``"joint_limits"`` moves the joints towards the
        middle of their ranges (q̇₀ = −k ∂H/∂q, H = (1/2n) Σ ((q − q̄)/(q_max − q_min))²,
        0 for joints without limits). ``nullspace_gain`` k ≥ 0 (default 1), only with an
        objective. ``group``: a planning group of the robot's SRDF; its tip is the frame
        when none is given, and only its joints move (q̇ = 0 for the others)."""
        qa, b, named = as_named_q(q)
        common = with_state(q, q_options(limits, joint_names, fill_from, named))
        spec = {
            "twist": as_rows("twist", twist),
            "frame": frame,
            "frames": as_names(frames),
            "rows": as_names(rows),
            "reference": reference,
            "damping": damping,
            "rank_tolerance": rank_tolerance,
            "nullspace": as_rows("nullspace", nullspace),
            "joint_weights": as_weights("joint_weights", joint_weights),
            "task_weights": as_weights("task_weights", task_weights),
            "adaptive_damping": adaptive_value(adaptive_damping),
            "velocity_limits": velocity_limits_value(velocity_limits),
            "nullspace_objective": objective_value(nullspace_objective),
            "nullspace_gain": nullspace_gain,
            "group": group,
        }
        r: InverseVelocityResult = self._again(robot, lambda: self._call("inverse_velocity", robot, qa, b, spec, common))
        return r

    def singularity(
        self,
        robot: str,
        q: ArrayLike,
        *,
        frame: Optional[str] = None,
        rows: Optional[Sequence[str]] = None,
        reference: Optional[str] = None,
        threshold: Optional[float] = None,
        gradient: bool = False,
        ellipsoids: bool = False,
        limits: Optional[str] = None,
        joint_names: Optional[Sequence[str]] = None,
        fill_from: Optional[str] = None,
    ) -> SingularityResult:
        """Singular values, manipulability, condition number, det(J) when square, and
        the lost and null directions of the (reduced) Jacobian.

        ``gradient``: also ``manipulability_gradient`` ∂w/∂q (B, n) of w = ∏σᵢ
        (Robotics Toolbox ``jacobm``; defined at singularities too). ``ellipsoids``:
        also ``ellipsoid_axes`` (B, k, m), the unit principal axes uᵢ (left singular
        vectors, σ descending, the last = ``lost_direction``): the velocity ellipsoid
        {J q̇ : |q̇| ≤ 1} has semi-axes σᵢuᵢ, the force ellipsoid {w : |Jᵀw| ≤ 1}
        (1/σᵢ)uᵢ. Both ``None`` when not asked."""
        qa, b, named = as_named_q(q)
        common = with_state(q, q_options(limits, joint_names, fill_from, named))
        spec = {
            "frame": frame,
            "rows": as_names(rows),
            "reference": reference,
            "threshold": threshold,
            "gradient": flag_value(gradient),
            "ellipsoids": flag_value(ellipsoids),
        }
        r: SingularityResult = self._again(robot, lambda: self._call("singularity", robot, qa, b, spec, common))
        return r

    def static_torque(
        self,
        robot: str,
        q: ArrayLike,
        *,
        wrench: Optional[ArrayLike] = None,
        frame: Optional[str] = None,
        reference: Optional[str] = None,
        gravity: Optional[Gravity] = None,
        payload: Optional[Payload] = None,
        effort_limits: Optional[Any] = None,
        payload_capacity: Optional[PayloadCapacity] = None,
        limits: Optional[str] = None,
        joint_names: Optional[Sequence[str]] = None,
        fill_from: Optional[str] = None,
    ) -> StaticTorqueResult:
        """τ = Jᵀw for ``wrench`` = [n; f] (6 values, or (B, 6)) at ``frame``, plus the
        gravity torque (default: on without a wrench or with a payload / capacity, off
        with a wrench alone), plus a ``payload`` {mass, frame?, com?}'s gravity torque;
        ``effort_limits`` (True = the model's, or n values) rate the total torque;
        ``payload_capacity`` {frame?, com?, load?, reference?} is the largest mass
        within every limit (with a ``load``, a force [f] or wrench [n; f] the payload
        applies to the robot, in ``reference`` axes: its largest multiple)."""
        qa, b, named = as_named_q(q)
        common = with_state(q, q_options(limits, joint_names, fill_from, named))
        spec = {
            "wrench": as_rows("wrench", wrench, 6),
            "frame": frame,
            "reference": reference,
            "gravity": gravity_value(gravity),
            "payload": point_value("payload", payload, mass=True),
            "effort_limits": effort_limits_value(effort_limits),
            "payload_capacity": capacity_value(payload_capacity),
        }
        r: StaticTorqueResult = self._again(robot, lambda: self._call("static_torque", robot, qa, b, spec, common))
        return r

    def frame_velocity(
        self,
        robot: str,
        q: ArrayLike,
        qdot: ArrayLike,
        *,
        frames: Optional[Sequence[str]] = None,
        reference: Optional[str] = None,
        limits: Optional[str] = None,
        joint_names: Optional[Sequence[str]] = None,
        fill_from: Optional[str] = None,
    ) -> FrameVelocityResult:
        """Twists [ω; v] (rad/s, m/s) of ``frames`` (default: every tip) at joint
        velocities ``qdot``, v the velocity of each frame's origin, in ``reference``
        ("base" or "frame") axes: (B, K, 6), or (K, 6) for a 1-D q. ``qdot``: (n,) for
        every configuration or (B, n)."""
        qa, b, named = as_named_q(q)
        common = with_state(q, q_options(limits, joint_names, fill_from, named))
        spec = {"qdot": as_rows("qdot", qdot), "frames": as_names(frames), "reference": reference}
        r: FrameVelocityResult = self._again(robot, lambda: self._call("frame_velocity", robot, qa, b, spec, common))
        return r

    def jacobian_derivative(
        self,
        robot: str,
        q: ArrayLike,
        qdot: ArrayLike,
        *,
        frame: Optional[str] = None,
        reference: Optional[str] = None,
        rows: Optional[Sequence[str]] = None,
        point: Optional[ArrayLike] = None,
        limits: Optional[str] = None,
        joint_names: Optional[Sequence[str]] = None,
        fill_from: Optional[str] = None,
    ) -> JacobianDerivativeResult:
        """J̇, the time derivative at (q, ``qdot``) of the Jacobian that :meth:`jacobian`
        answers for the same ``frame``, ``reference``, ``rows`` and ``point``: (B, m, n),
        or (m, n) for a 1-D q; and the drift J̇q̇ (B, m), so that ẍ = J q̈ + J̇q̇.
        ``qdot``: (n,) for every configuration or (B, n)."""
        qa, b, named = as_named_q(q)
        common = with_state(q, q_options(limits, joint_names, fill_from, named))
        spec = {
            "qdot": as_rows("qdot", qdot),
            "frame": frame,
            "reference": reference,
            "rows": as_names(rows),
            "point": as_vector("point", point),
        }
        r: JacobianDerivativeResult = self._again(robot, lambda: self._call("jacobian_derivative", robot, qa, b, spec, common))
        return r

    @abc.abstractmethod
    def _ik(self, robot: str, targets: npt.NDArray[np.float64], fmt: str, batched: bool, spec: Spec) -> IkResult: ...

    def ik(
        self,
        robot: str,
        targets: ArrayLike,
        *,
        frame: Optional[str] = None,
        frames: Optional[Sequence[str]] = None,
        rows: Optional[Sequence[str]] = None,
        position_tolerance: Optional[float] = None,
        orientation_tolerance: Optional[float] = None,
        seeds: Optional[Union[ArrayLike, str, Dict[str, float]]] = None,
        seed_joint_names: Optional[Sequence[str]] = None,
        seed_fill_from: Optional[str] = None,
        group: Optional[str] = None,
        max_iterations: Optional[int] = None,
        max_attempts: Optional[int] = None,
        rng_seed: Optional[int] = None,
        solutions: Optional[int] = None,
        select: Optional[str] = None,
        trajectory: bool = False,
        max_step: Optional[float] = None,
        base: Optional[str] = None,
    ) -> IkResult:
        """Position IK: joint values that put ``frame`` (or all ``frames`` together) at
        ``targets``: poses ``T_base_frame`` as (4, 4) or ``[x, y, z, w, qx, qy, qz]``,
        (B, ...) for a batch, (B, F, ...) with several frames. ``converged`` is a checked
        fact about the q returned (inside every limit, both errors within tolerance,
        default 1e-6 m / 1e-6 rad); an unreachable target is ``converged = False``.
        ``seeds``: (n,) for every target or (B, n) (columns ``seed_joint_names`` when
        given, the other joints from the state ``seed_fill_from``, default ``middle``), a
        dict ``{joint: value}`` or a state's name (``"ready"``). ``group``: a planning
        group of the robot's SRDF: its tip is the frame when none is given, and only its
        joints move. ``base`` (a robot uploaded with ``floating_base``): ``"fixed"`` (the
        default) keeps the base at the seed's pose, ``"free"`` moves it too; each q has
        ``robot.nq`` entries."""
        if base is not None and base not in ("fixed", "free"):
            raise client_error(f"base: `{base}` is not a base mode; use fixed or free")
        if isinstance(seeds, str):
            if seed_fill_from is not None:
                raise client_error("seed_fill_from: seeds names a state already")
            seeds, seed_fill_from = None, seeds
        elif isinstance(seeds, dict):
            if seed_joint_names is not None:
                raise client_error("seed_joint_names: seeds is a dict of joint values by name already")
            seed_joint_names = [str(k) for k in seeds]
            seeds = [float(seeds[k]) for k in seeds]
        if select is not None and select not in ("seed", "manipulability", "limit_margin"):
            raise client_error(f"select: `{select}` is not a rule; use seed, manipulability or limit_margin")
        names = as_names(frames)
        arr, fmt, batched = as_targets(targets, len(names) if names else 1)
        spec: Spec = {
            "frame": frame,
            "frames": names,
            "rows": as_names(rows),
            "position_tolerance": position_tolerance,
            "orientation_tolerance": orientation_tolerance,
            "seeds": as_rows("seeds", seeds),
            "seed_joint_names": as_names(seed_joint_names),
            "seed_fill_from": seed_fill_from,
            "group": group,
            "max_iterations": max_iterations,
            "max_attempts": max_attempts,
            "rng_seed": rng_seed,
            "solutions": solutions,
            "select": select,
            "trajectory": trajectory,
            "max_step": max_step,
            "base": base,
        }
        return self._again(robot, lambda: self._ik(robot, arr, fmt, batched, spec))

    def compute(
        self,
        robot: str,
        q: ArrayLike,
        *,
        fk: Optional[FkOptions] = None,
        jacobian: Optional[JacobianOptions] = None,
        inverse_velocity: Optional[InverseVelocityOptions] = None,
        singularity: Optional[SingularityOptions] = None,
        static_torque: Optional[StaticTorqueOptions] = None,
        frame_velocity: Optional[FrameVelocityOptions] = None,
        jacobian_derivative: Optional[JacobianDerivativeOptions] = None,
        limits: Optional[str] = None,
        joint_names: Optional[Sequence[str]] = None,
        fill_from: Optional[str] = None,
    ) -> ComputeResult:
        """Several outputs over the same q, one FK pass per configuration; each part
        (a dict of the single method's options, ``{}`` for the defaults) equals the
        single method's answer."""
        qa, b, named = as_named_q(q)
        common = with_state(q, q_options(limits, joint_names, fill_from, named))
        parts: Dict[str, Any] = {
            "fk": fk,
            "jacobian": jacobian,
            "inverse_velocity": inverse_velocity,
            "singularity": singularity,
            "static_torque": static_torque,
            "frame_velocity": frame_velocity,
            "jacobian_derivative": jacobian_derivative,
        }
        specs = {op: SPEC_OF[op](opts) for op, opts in parts.items() if opts is not None}
        if not specs:
            raise client_error("compute: ask for at least one part")
        return self._again(robot, lambda: self._compute(robot, qa, b, specs, common))

    # ---------------------------------------------------------------- lifetime

    @abc.abstractmethod
    def close(self) -> None:
        """Closes the connection(s)."""

    def __enter__(self) -> "ClientBase":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def unbatch(arr: npt.NDArray[Any], batched: bool) -> npt.NDArray[Any]:
    """Drops the batch axis of a (1, ...) array for an unbatched request (a 0-d array
    becomes a numpy scalar through `[()]` at the call sites that need it)."""
    if batched:
        return arr
    out: npt.NDArray[Any] = arr[0]
    return out
