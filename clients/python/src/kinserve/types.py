"""Results and options shared by :class:`~kinserve.HttpClient` and
:class:`~kinserve.GrpcClient`.

Shapes follow the server's conventions (docs/conventions.md): with ``q`` of shape (B, n)
every per-configuration array has a leading batch axis B; with a 1-D ``q`` of shape
(n,) that axis is absent (per-configuration scalars are numpy scalars).

* poses: (B, K, 4, 4), ``T_base_frame`` (maps frame coordinates to base coordinates)
* jacobians: (B, m, n), rows ``wx wy wz vx vy vz`` (or the rows asked for)
* qdot, torque, gravity_torque, null_motion: (B, n); singular_values: (B, k)
* manipulability_gradient: (B, n), ∂w/∂q; ellipsoid_axes: (B, k, m), k unit axes
  of m values (both only when asked)
* lost_direction: (B, m); rank, sigma_min, residual, applied_damping, scale,
  manipulability, condition_number (``inf`` where sigma_min = 0), determinant,
  singular: (B,); limiting_joint: a list of B joint names or ``None``
* twists: (B, K, 6), ``[wx wy wz vx vy vz]`` of each frame at (q, q̇), v the velocity
  of the frame's origin
* jacobian_derivatives: (B, m, n), J̇ (rows and columns as the Jacobian's); drift:
  (B, m), J̇q̇
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, List, Optional, Sequence, TypedDict, Union

import numpy as np
import numpy.typing as npt

__all__ = [
    "Array",
    "ArrayLike",
    "Joint",
    "Robot",
    "UploadResult",
    "Deleted",
    "FkResult",
    "IkResult",
    "IkSolution",
    "JacobianResult",
    "InverseVelocityResult",
    "SingularityResult",
    "StaticTorqueResult",
    "FrameVelocityResult",
    "JacobianDerivativeResult",
    "ComputeResult",
    "FkOptions",
    "JacobianOptions",
    "InverseVelocityOptions",
    "SingularityOptions",
    "StaticTorqueOptions",
    "FrameVelocityOptions",
    "JacobianDerivativeOptions",
    "AdaptiveDamping",
    "VelocityLimits",
    "Gravity",
    "Payload",
    "LimitViolation",
    "NamedState",
    "PlanningGroup",
    "PayloadCapacity",
    "PayloadPoint",
]

#: A float64 (or bool / uint32) numpy array as returned by the clients.
Array = npt.NDArray[np.generic]
#: Anything ``numpy.asarray`` turns into a float array: ndarray, nested lists.
ArrayLike = npt.ArrayLike
#: ``True`` (0, 0, -9.81), ``False`` (none), or the gravity vector [gx, gy, gz].
Gravity = Union[bool, Sequence[float], npt.NDArray[np.float64]]
#: ``True`` (the model's joint velocity limits: every joint must have one), ``False``
#: (none), or n limits > 0 (rad/s, m/s) in q order.
VelocityLimits = Union[bool, Sequence[float], npt.NDArray[np.float64]]


class AdaptiveDamping(TypedDict):
    """Damping that grows as sigma_min falls: λ = ``max``·√(1 − (σ_min/``threshold``)²)
    while σ_min < ``threshold``, else 0; both > 0."""

    threshold: float
    max: float


@dataclass(frozen=True)
class Joint:
    """An actuated joint, in q order."""

    name: str
    #: "revolute", "continuous" or "prismatic".
    type: str
    #: Limits (rad, or m for prismatic joints); ``None`` when unlimited.
    lower: Optional[float]
    upper: Optional[float]
    #: The model's velocity limit (rad/s or m/s); ``None`` when it gives none (a URDF
    #: ``<limit velocity>`` of 0 or absent, a DH joint without ``velocity``).
    velocity_limit: Optional[float] = None
    #: The model's effort limit (N·m or N); ``None`` when it gives none.
    effort_limit: Optional[float] = None


@dataclass(frozen=True)
class Robot:
    """A cached robot model."""

    #: Content id "sha256:<64 hex>", usable wherever a robot name is.
    id: str
    name: str
    robot_name: str
    #: The number of actuated joints (a floating base counts 4); = nq = nv without
    #: ball joints.
    dof: int
    joints: List[Joint]
    frames: List[str]
    tips: List[str]
    mass: float
    bundled: bool
    #: "urdf", "dh" or "mjcf".
    format: str
    #: From the SRDF given with the model: planning groups, named states (usable as q
    #: or fill_from; "zero" and "middle" always exist) and passive joints.
    groups: List["PlanningGroup"] = field(default_factory=list)
    states: List["NamedState"] = field(default_factory=list)
    passive_joints: List[str] = field(default_factory=list)
    #: What loading skipped (an SRDF uploaded with ``srdf_lenient``), one message each.
    warnings: List[str] = field(default_factory=list)
    #: The length of q (a ball joint's quaternion, e.g. a floating base's, counts 4).
    nq: int = 0
    #: The length of q̇, of torques and the Jacobians' columns (a ball counts 3).
    nv: int = 0
    #: The names of q's entries (``root_joint/x`` … ``root_joint/qz`` for a floating
    #: base) and of the velocity's (``root_joint/x`` … ``root_joint/wz``).
    q_names: List[str] = field(default_factory=list)
    v_names: List[str] = field(default_factory=list)


@dataclass(frozen=True)
class PlanningGroup:
    name: str
    #: Its actuated joints, in q order.
    joints: List[str]
    #: The frame its chain or end effector ends at.
    tip: Optional[str]


@dataclass(frozen=True)
class NamedState:
    name: str
    group: str
    #: n values in q order.
    q: List[float]


@dataclass(frozen=True)
class UploadResult:
    robot: Robot
    #: "created", "unchanged" or "replaced".
    outcome: str

    @property
    def created(self) -> bool:
        return self.outcome == "created"


@dataclass(frozen=True)
class Deleted:
    name: str
    id: str


@dataclass(frozen=True)
class LimitViolation:
    #: Configuration index (0 for a 1-D q).
    configuration: int
    joint: str
    #: Its value in q (rad or m), and the joint's limits.
    value: float
    lower: float
    upper: float


@dataclass(frozen=True)
class FkResult:
    frames: List[str]
    #: (B, K, 4, 4) or (K, 4, 4); with ``pose_format="xyzquat"`` (B, K, 7) or (K, 7):
    #: x, y, z, w, qx, qy, qz.
    poses: Array
    #: "matrix" or "xyzquat".
    pose_format: str = "matrix"
    #: The frame the poses are relative to (``None``: the base).
    relative_to: Optional[str] = None
    #: Joint values of q outside their limits (``limits="warn"``, the default): the
    #: first 100, and how many in all.
    out_of_limits: List[LimitViolation] = field(default_factory=list)
    out_of_limits_total: int = 0
    #: The content id of the model the answer was computed with (``sha256:…``).
    robot_id: str = ""


@dataclass(frozen=True)
class JacobianResult:
    frame: str
    #: "base", "frame" or the name of the frame whose axes the rows are in.
    reference: str
    rows: List[str]
    columns: List[str]
    #: (B, m, n) or (m, n).
    jacobians: Array
    #: Joint values of q outside their limits (``limits="warn"``, the default): the
    #: first 100, and how many in all.
    out_of_limits: List[LimitViolation] = field(default_factory=list)
    out_of_limits_total: int = 0
    #: The content id of the model the answer was computed with (``sha256:…``).
    robot_id: str = ""


@dataclass(frozen=True)
class InverseVelocityResult:
    frames: List[str]
    rows: List[str]
    #: (B, n) or (n,).
    qdot: Array
    #: (B,) or a scalar. With ``joint_weights`` / ``task_weights``: rank and σ_min of
    #: the weighted Jacobian W_x^½ J W_q^−½.
    rank: Array
    sigma_min: Array
    #: The fixed λ, or λ_max with ``adaptive_damping``.
    damping: float
    #: |J q̇ − ξ| of the q̇ returned (after any scaling; unweighted).
    residual: Array
    #: With ``adaptive_damping``: (B,) or a scalar, the λ applied; else ``None``.
    applied_damping: Optional[Array] = None
    #: With ``velocity_limits``: (B,) or a scalar, the factor q̇ was scaled by (1 when
    #: within every limit); else ``None``.
    scale: Optional[Array] = None
    #: With ``velocity_limits``: B names, the joint whose limit set ``scale`` or
    #: ``None`` where it is 1 (for a 1-D q the one name or ``None``; tell "no limits
    #: asked" by ``scale is None``); else ``None``.
    limiting_joint: Optional[Union[List[Optional[str]], str]] = None
    #: Joint values of q outside their limits (``limits="warn"``, the default): the
    #: first 100, and how many in all.
    out_of_limits: List[LimitViolation] = field(default_factory=list)
    out_of_limits_total: int = 0
    #: The content id of the model the answer was computed with (``sha256:…``).
    robot_id: str = ""
    #: The n joints of the answer's columns (q order).
    joint_names: List[str] = field(default_factory=list)
    #: The planning group whose joints alone moved, when the request named one.
    group: Optional[str] = None


@dataclass(frozen=True)
class SingularityResult:
    frame: str
    rows: List[str]
    threshold: float
    #: (B, k), descending.
    singular_values: Array
    manipulability: Array
    #: ``inf`` where sigma_min = 0.
    condition_number: Array
    #: det(J) when the (reduced) Jacobian is square, else ``None``.
    determinant: Optional[Array]
    singular: Array
    #: (B, m).
    lost_direction: Array
    #: (B, n).
    null_motion: Array
    #: With ``gradient``: (B, n) or (n,), ∂w/∂q of ``manipulability`` (of the Jacobian
    #: with these rows and reference); else ``None``.
    manipulability_gradient: Optional[Array] = None
    #: With ``ellipsoids``: (B, k, m) or (k, m), the k unit principal axes uᵢ of the
    #: velocity ellipsoid (semi-axes σᵢuᵢ) and the force ellipsoid ((1/σᵢ)uᵢ), as rows
    #: in σ order (the last is ``lost_direction``); else ``None``.
    ellipsoid_axes: Optional[Array] = None
    #: Joint values of q outside their limits (``limits="warn"``, the default): the
    #: first 100, and how many in all.
    out_of_limits: List[LimitViolation] = field(default_factory=list)
    out_of_limits_total: int = 0
    #: The content id of the model the answer was computed with (``sha256:…``).
    robot_id: str = ""


@dataclass(frozen=True)
class StaticTorqueResult:
    #: "base", "frame" or the name of the frame whose axes the rows are in.
    reference: str
    #: (B, n): tau = J^T w (+ gravity torque when included).
    torque: Array
    #: Frame of the wrench, when one was given.
    frame: Optional[str]
    #: (B, n) when gravity was included.
    gravity_torque: Optional[Array]
    #: (3,) gravity vector used, when included.
    gravity: Optional[Array]
    #: (B, n) payload torque alone (included in ``torque``), with a payload.
    payload_torque: Optional[Array] = None
    #: (B, n) |tau_i| / tau_max_i, with effort limits (or a payload capacity).
    load_ratio: Optional[Array] = None
    #: (B,) largest load ratio, with effort limits.
    max_load_ratio: Optional[Array] = None
    #: B joint names with the largest ratio (one name when unbatched), with effort limits.
    limiting_joint: Optional[Any] = None
    #: (B,) max_load_ratio <= 1, with effort limits.
    within_limits: Optional[Array] = None
    #: (B,) largest payload (kg) within every effort limit; inf when unbounded.
    payload_capacity: Optional[Array] = None
    #: B joint names bounding it (None when unbounded; one when unbatched).
    capacity_joint: Optional[Any] = None
    #: Joint values of q outside their limits (``limits="warn"``, the default): the
    #: first 100, and how many in all.
    out_of_limits: List[LimitViolation] = field(default_factory=list)
    out_of_limits_total: int = 0
    #: The content id of the model the answer was computed with (``sha256:…``).
    robot_id: str = ""


@dataclass(frozen=True)
class FrameVelocityResult:
    #: The K frames, in the order of ``twists``.
    frames: List[str]
    #: "base", "frame" or a frame's name: the axes of the twists.
    reference: str
    #: (B, K, 6) or (K, 6): [wx wy wz vx vy vz] (rad/s, m/s), v the velocity of the
    #: frame's origin.
    twists: Array
    #: Joint values of q outside their limits (``limits="warn"``, the default): the
    #: first 100, and how many in all.
    out_of_limits: List[LimitViolation] = field(default_factory=list)
    out_of_limits_total: int = 0
    #: The content id of the model the answer was computed with (``sha256:…``).
    robot_id: str = ""


@dataclass(frozen=True)
class JacobianDerivativeResult:
    frame: str
    #: "base" or "frame": J̇ is the time derivative of the Jacobian in these axes.
    reference: str
    rows: List[str]
    columns: List[str]
    #: (B, m, n) or (m, n).
    jacobian_derivatives: Array
    #: (B, m) or (m,): J̇q̇, the acceleration at zero joint acceleration.
    drift: Array
    #: Joint values of q outside their limits (``limits="warn"``, the default): the
    #: first 100, and how many in all.
    out_of_limits: List[LimitViolation] = field(default_factory=list)
    out_of_limits_total: int = 0
    #: The content id of the model the answer was computed with (``sha256:…``).
    robot_id: str = ""


@dataclass(frozen=True)
class IkSolution:
    #: (n,) joint values.
    q: Array
    #: metres: norm of the chosen linear rows of p_target - p(q), largest over the frames.
    position_error: float
    #: radians: norm of the chosen angular rows of log(R_target R(q)^T).
    orientation_error: float


@dataclass(frozen=True)
class IkResult:
    frames: List[str]
    rows: List[str]
    position_tolerance: float
    orientation_tolerance: float
    #: (B, n) or (n,): the best solution, or the best attempt when none converged.
    q: Array
    #: (B,) or a bool: q is inside every limit and both its errors are within tolerance.
    converged: Array
    position_error: Array
    orientation_error: Array
    iterations: Array
    attempts: Array
    #: With ``solutions`` > 1: the ranked distinct solutions, a list per target (one
    #: list for a single target); else ``None``.
    solutions: Optional[Union[List[List[IkSolution]], List[IkSolution]]]
    #: The n joints of the answer's columns (q order).
    joint_names: List[str] = field(default_factory=list)
    #: The planning group whose joints moved, when the request named one.
    group: Optional[str] = None
    #: The content id of the model the answer was computed with (``sha256:…``).
    robot_id: str = ""


@dataclass(frozen=True)
class ComputeResult:
    robot: str
    fk: Optional[FkResult] = None
    jacobian: Optional[JacobianResult] = None
    inverse_velocity: Optional[InverseVelocityResult] = None
    singularity: Optional[SingularityResult] = None
    static_torque: Optional[StaticTorqueResult] = None
    frame_velocity: Optional[FrameVelocityResult] = None
    jacobian_derivative: Optional[JacobianDerivativeResult] = None
    #: Joint values of q outside their limits (``limits="warn"``, the default): the
    #: first 100, and how many in all.
    out_of_limits: List[LimitViolation] = field(default_factory=list)
    out_of_limits_total: int = 0
    #: The content id of the model the answer was computed with (``sha256:…``).
    robot_id: str = ""


class FkOptions(TypedDict, total=False):
    frames: Sequence[str]
    #: "matrix" (default) or "xyzquat".
    pose_format: str
    #: A frame B: the poses T_B_frame instead of T_base_frame.
    relative_to: str


class JacobianOptions(TypedDict, total=False):
    frame: str
    reference: str
    rows: Sequence[str]
    point: ArrayLike


class _InverseVelocityRequired(TypedDict):
    twist: ArrayLike


class InverseVelocityOptions(_InverseVelocityRequired, total=False):
    frame: str
    frames: Sequence[str]
    rows: Sequence[str]
    reference: str
    damping: float
    rank_tolerance: float
    nullspace: ArrayLike
    joint_weights: ArrayLike
    task_weights: ArrayLike
    adaptive_damping: AdaptiveDamping
    velocity_limits: VelocityLimits
    #: "manipulability" or "joint_limits" (instead of ``nullspace``).
    nullspace_objective: str
    nullspace_gain: float


class SingularityOptions(TypedDict, total=False):
    frame: str
    rows: Sequence[str]
    reference: str
    threshold: float
    gradient: bool
    ellipsoids: bool


class Payload(TypedDict, total=False):
    #: kg, >= 0 (required).
    mass: float
    #: default: the wrench frame (``frame``), else the single tip.
    frame: str
    #: [x, y, z] (m) from the frame origin in the frame's axes; default the origin.
    com: ArrayLike


class PayloadPoint(TypedDict, total=False):
    frame: str
    com: ArrayLike


class PayloadCapacity(PayloadPoint, total=False):
    #: The unit load the payload applies to the robot: a force [fx, fy, fz] (N) or a
    #: wrench [nx, ny, nz, fx, fy, fz]; absent = the weight of 1 kg (capacity in kg).
    load: ArrayLike
    #: Axes of ``load``: "base" (default) or "frame".
    reference: str


class StaticTorqueOptions(TypedDict, total=False):
    wrench: ArrayLike
    frame: str
    reference: str
    gravity: Gravity
    payload: Payload
    #: True (the model's limits) or n values > 0.
    effort_limits: Union[bool, ArrayLike]
    payload_capacity: PayloadCapacity


class _QdotRequired(TypedDict):
    qdot: ArrayLike


class FrameVelocityOptions(_QdotRequired, total=False):
    frames: Sequence[str]
    reference: str


class JacobianDerivativeOptions(_QdotRequired, total=False):
    frame: str
    reference: str
    rows: Sequence[str]
    point: ArrayLike
