from google.protobuf.internal import containers as _containers
from google.protobuf.internal import enum_type_wrapper as _enum_type_wrapper
from google.protobuf import descriptor as _descriptor
from google.protobuf import message as _message
from collections.abc import Iterable as _Iterable, Mapping as _Mapping
from typing import ClassVar as _ClassVar, Optional as _Optional, Union as _Union

DESCRIPTOR: _descriptor.FileDescriptor

class Reference(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    REFERENCE_UNSPECIFIED: _ClassVar[Reference]
    REFERENCE_BASE: _ClassVar[Reference]
    REFERENCE_FRAME: _ClassVar[Reference]
    REFERENCE_NAMED: _ClassVar[Reference]

class JointType(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    JOINT_TYPE_UNSPECIFIED: _ClassVar[JointType]
    JOINT_TYPE_REVOLUTE: _ClassVar[JointType]
    JOINT_TYPE_CONTINUOUS: _ClassVar[JointType]
    JOINT_TYPE_PRISMATIC: _ClassVar[JointType]
    JOINT_TYPE_BALL: _ClassVar[JointType]

class ModelFormat(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    MODEL_FORMAT_UNSPECIFIED: _ClassVar[ModelFormat]
    MODEL_FORMAT_URDF: _ClassVar[ModelFormat]
    MODEL_FORMAT_DH_JSON: _ClassVar[ModelFormat]
    MODEL_FORMAT_MJCF: _ClassVar[ModelFormat]

class UploadOutcome(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    UPLOAD_OUTCOME_UNSPECIFIED: _ClassVar[UploadOutcome]
    UPLOAD_OUTCOME_CREATED: _ClassVar[UploadOutcome]
    UPLOAD_OUTCOME_UNCHANGED: _ClassVar[UploadOutcome]
    UPLOAD_OUTCOME_REPLACED: _ClassVar[UploadOutcome]

class NullspaceObjective(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    NULLSPACE_OBJECTIVE_UNSPECIFIED: _ClassVar[NullspaceObjective]
    NULLSPACE_OBJECTIVE_MANIPULABILITY: _ClassVar[NullspaceObjective]
    NULLSPACE_OBJECTIVE_JOINT_LIMITS: _ClassVar[NullspaceObjective]

class GravityMode(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    GRAVITY_MODE_UNSPECIFIED: _ClassVar[GravityMode]
    GRAVITY_MODE_AUTO: _ClassVar[GravityMode]
    GRAVITY_MODE_OFF: _ClassVar[GravityMode]
    GRAVITY_MODE_ON: _ClassVar[GravityMode]

class LimitsMode(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    LIMITS_MODE_UNSPECIFIED: _ClassVar[LimitsMode]
    LIMITS_MODE_WARN: _ClassVar[LimitsMode]
    LIMITS_MODE_IGNORE: _ClassVar[LimitsMode]
    LIMITS_MODE_ERROR: _ClassVar[LimitsMode]

class PoseFormat(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    POSE_FORMAT_UNSPECIFIED: _ClassVar[PoseFormat]
    POSE_FORMAT_MATRIX: _ClassVar[PoseFormat]
    POSE_FORMAT_XYZ_QUAT: _ClassVar[PoseFormat]

class IkSelect(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    IK_SELECT_UNSPECIFIED: _ClassVar[IkSelect]
    IK_SELECT_SEED: _ClassVar[IkSelect]
    IK_SELECT_MANIPULABILITY: _ClassVar[IkSelect]
    IK_SELECT_LIMIT_MARGIN: _ClassVar[IkSelect]
REFERENCE_UNSPECIFIED: Reference
REFERENCE_BASE: Reference
REFERENCE_FRAME: Reference
REFERENCE_NAMED: Reference
JOINT_TYPE_UNSPECIFIED: JointType
JOINT_TYPE_REVOLUTE: JointType
JOINT_TYPE_CONTINUOUS: JointType
JOINT_TYPE_PRISMATIC: JointType
JOINT_TYPE_BALL: JointType
MODEL_FORMAT_UNSPECIFIED: ModelFormat
MODEL_FORMAT_URDF: ModelFormat
MODEL_FORMAT_DH_JSON: ModelFormat
MODEL_FORMAT_MJCF: ModelFormat
UPLOAD_OUTCOME_UNSPECIFIED: UploadOutcome
UPLOAD_OUTCOME_CREATED: UploadOutcome
UPLOAD_OUTCOME_UNCHANGED: UploadOutcome
UPLOAD_OUTCOME_REPLACED: UploadOutcome
NULLSPACE_OBJECTIVE_UNSPECIFIED: NullspaceObjective
NULLSPACE_OBJECTIVE_MANIPULABILITY: NullspaceObjective
NULLSPACE_OBJECTIVE_JOINT_LIMITS: NullspaceObjective
GRAVITY_MODE_UNSPECIFIED: GravityMode
GRAVITY_MODE_AUTO: GravityMode
GRAVITY_MODE_OFF: GravityMode
GRAVITY_MODE_ON: GravityMode
LIMITS_MODE_UNSPECIFIED: LimitsMode
LIMITS_MODE_WARN: LimitsMode
LIMITS_MODE_IGNORE: LimitsMode
LIMITS_MODE_ERROR: LimitsMode
POSE_FORMAT_UNSPECIFIED: PoseFormat
POSE_FORMAT_MATRIX: PoseFormat
POSE_FORMAT_XYZ_QUAT: PoseFormat
IK_SELECT_UNSPECIFIED: IkSelect
IK_SELECT_SEED: IkSelect
IK_SELECT_MANIPULABILITY: IkSelect
IK_SELECT_LIMIT_MARGIN: IkSelect

class JointDescription(_message.Message):
    __slots__ = ("name", "type", "lower", "upper", "velocity_limit", "effort_limit")
    NAME_FIELD_NUMBER: _ClassVar[int]
    TYPE_FIELD_NUMBER: _ClassVar[int]
    LOWER_FIELD_NUMBER: _ClassVar[int]
    UPPER_FIELD_NUMBER: _ClassVar[int]
    VELOCITY_LIMIT_FIELD_NUMBER: _ClassVar[int]
    EFFORT_LIMIT_FIELD_NUMBER: _ClassVar[int]
    name: str
    type: JointType
    lower: float
    upper: float
    velocity_limit: float
    effort_limit: float
    def __init__(self, name: _Optional[str] = ..., type: _Optional[_Union[JointType, str]] = ..., lower: _Optional[float] = ..., upper: _Optional[float] = ..., velocity_limit: _Optional[float] = ..., effort_limit: _Optional[float] = ...) -> None: ...

class RobotDescription(_message.Message):
    __slots__ = ("id", "name", "robot_name", "dof", "joints", "frames", "tips", "mass", "bundled", "format", "groups", "states", "passive_joints", "warnings", "nq", "nv", "q_names", "v_names")
    ID_FIELD_NUMBER: _ClassVar[int]
    NAME_FIELD_NUMBER: _ClassVar[int]
    ROBOT_NAME_FIELD_NUMBER: _ClassVar[int]
    DOF_FIELD_NUMBER: _ClassVar[int]
    JOINTS_FIELD_NUMBER: _ClassVar[int]
    FRAMES_FIELD_NUMBER: _ClassVar[int]
    TIPS_FIELD_NUMBER: _ClassVar[int]
    MASS_FIELD_NUMBER: _ClassVar[int]
    BUNDLED_FIELD_NUMBER: _ClassVar[int]
    FORMAT_FIELD_NUMBER: _ClassVar[int]
    GROUPS_FIELD_NUMBER: _ClassVar[int]
    STATES_FIELD_NUMBER: _ClassVar[int]
    PASSIVE_JOINTS_FIELD_NUMBER: _ClassVar[int]
    WARNINGS_FIELD_NUMBER: _ClassVar[int]
    NQ_FIELD_NUMBER: _ClassVar[int]
    NV_FIELD_NUMBER: _ClassVar[int]
    Q_NAMES_FIELD_NUMBER: _ClassVar[int]
    V_NAMES_FIELD_NUMBER: _ClassVar[int]
    id: str
    name: str
    robot_name: str
    dof: int
    joints: _containers.RepeatedCompositeFieldContainer[JointDescription]
    frames: _containers.RepeatedScalarFieldContainer[str]
    tips: _containers.RepeatedScalarFieldContainer[str]
    mass: float
    bundled: bool
    format: ModelFormat
    groups: _containers.RepeatedCompositeFieldContainer[PlanningGroup]
    states: _containers.RepeatedCompositeFieldContainer[NamedState]
    passive_joints: _containers.RepeatedScalarFieldContainer[str]
    warnings: _containers.RepeatedScalarFieldContainer[str]
    nq: int
    nv: int
    q_names: _containers.RepeatedScalarFieldContainer[str]
    v_names: _containers.RepeatedScalarFieldContainer[str]
    def __init__(self, id: _Optional[str] = ..., name: _Optional[str] = ..., robot_name: _Optional[str] = ..., dof: _Optional[int] = ..., joints: _Optional[_Iterable[_Union[JointDescription, _Mapping]]] = ..., frames: _Optional[_Iterable[str]] = ..., tips: _Optional[_Iterable[str]] = ..., mass: _Optional[float] = ..., bundled: _Optional[bool] = ..., format: _Optional[_Union[ModelFormat, str]] = ..., groups: _Optional[_Iterable[_Union[PlanningGroup, _Mapping]]] = ..., states: _Optional[_Iterable[_Union[NamedState, _Mapping]]] = ..., passive_joints: _Optional[_Iterable[str]] = ..., warnings: _Optional[_Iterable[str]] = ..., nq: _Optional[int] = ..., nv: _Optional[int] = ..., q_names: _Optional[_Iterable[str]] = ..., v_names: _Optional[_Iterable[str]] = ...) -> None: ...

class PlanningGroup(_message.Message):
    __slots__ = ("name", "joints", "tip")
    NAME_FIELD_NUMBER: _ClassVar[int]
    JOINTS_FIELD_NUMBER: _ClassVar[int]
    TIP_FIELD_NUMBER: _ClassVar[int]
    name: str
    joints: _containers.RepeatedScalarFieldContainer[str]
    tip: str
    def __init__(self, name: _Optional[str] = ..., joints: _Optional[_Iterable[str]] = ..., tip: _Optional[str] = ...) -> None: ...

class NamedState(_message.Message):
    __slots__ = ("name", "group", "q")
    NAME_FIELD_NUMBER: _ClassVar[int]
    GROUP_FIELD_NUMBER: _ClassVar[int]
    Q_FIELD_NUMBER: _ClassVar[int]
    name: str
    group: str
    q: _containers.RepeatedScalarFieldContainer[float]
    def __init__(self, name: _Optional[str] = ..., group: _Optional[str] = ..., q: _Optional[_Iterable[float]] = ...) -> None: ...

class UploadRequest(_message.Message):
    __slots__ = ("name", "urdf", "dh_json", "mjcf", "replace", "srdf", "srdf_lenient", "floating_base")
    NAME_FIELD_NUMBER: _ClassVar[int]
    URDF_FIELD_NUMBER: _ClassVar[int]
    DH_JSON_FIELD_NUMBER: _ClassVar[int]
    MJCF_FIELD_NUMBER: _ClassVar[int]
    REPLACE_FIELD_NUMBER: _ClassVar[int]
    SRDF_FIELD_NUMBER: _ClassVar[int]
    SRDF_LENIENT_FIELD_NUMBER: _ClassVar[int]
    FLOATING_BASE_FIELD_NUMBER: _ClassVar[int]
    name: str
    urdf: str
    dh_json: str
    mjcf: str
    replace: bool
    srdf: str
    srdf_lenient: bool
    floating_base: bool
    def __init__(self, name: _Optional[str] = ..., urdf: _Optional[str] = ..., dh_json: _Optional[str] = ..., mjcf: _Optional[str] = ..., replace: _Optional[bool] = ..., srdf: _Optional[str] = ..., srdf_lenient: _Optional[bool] = ..., floating_base: _Optional[bool] = ...) -> None: ...

class UploadResponse(_message.Message):
    __slots__ = ("robot", "outcome", "created")
    ROBOT_FIELD_NUMBER: _ClassVar[int]
    OUTCOME_FIELD_NUMBER: _ClassVar[int]
    CREATED_FIELD_NUMBER: _ClassVar[int]
    robot: RobotDescription
    outcome: UploadOutcome
    created: bool
    def __init__(self, robot: _Optional[_Union[RobotDescription, _Mapping]] = ..., outcome: _Optional[_Union[UploadOutcome, str]] = ..., created: _Optional[bool] = ...) -> None: ...

class ListRequest(_message.Message):
    __slots__ = ()
    def __init__(self) -> None: ...

class ListResponse(_message.Message):
    __slots__ = ("robots",)
    ROBOTS_FIELD_NUMBER: _ClassVar[int]
    robots: _containers.RepeatedCompositeFieldContainer[RobotDescription]
    def __init__(self, robots: _Optional[_Iterable[_Union[RobotDescription, _Mapping]]] = ...) -> None: ...

class GetRequest(_message.Message):
    __slots__ = ("robot",)
    ROBOT_FIELD_NUMBER: _ClassVar[int]
    robot: str
    def __init__(self, robot: _Optional[str] = ...) -> None: ...

class GetResponse(_message.Message):
    __slots__ = ("robot",)
    ROBOT_FIELD_NUMBER: _ClassVar[int]
    robot: RobotDescription
    def __init__(self, robot: _Optional[_Union[RobotDescription, _Mapping]] = ...) -> None: ...

class DeleteRequest(_message.Message):
    __slots__ = ("robot",)
    ROBOT_FIELD_NUMBER: _ClassVar[int]
    robot: str
    def __init__(self, robot: _Optional[str] = ...) -> None: ...

class DeleteResponse(_message.Message):
    __slots__ = ("robot",)
    ROBOT_FIELD_NUMBER: _ClassVar[int]
    robot: RobotDescription
    def __init__(self, robot: _Optional[_Union[RobotDescription, _Mapping]] = ...) -> None: ...

class FkOptions(_message.Message):
    __slots__ = ("frames", "pose_format", "relative_to")
    FRAMES_FIELD_NUMBER: _ClassVar[int]
    POSE_FORMAT_FIELD_NUMBER: _ClassVar[int]
    RELATIVE_TO_FIELD_NUMBER: _ClassVar[int]
    frames: _containers.RepeatedScalarFieldContainer[str]
    pose_format: PoseFormat
    relative_to: str
    def __init__(self, frames: _Optional[_Iterable[str]] = ..., pose_format: _Optional[_Union[PoseFormat, str]] = ..., relative_to: _Optional[str] = ...) -> None: ...

class JacobianOptions(_message.Message):
    __slots__ = ("frame", "reference", "rows", "point", "reference_frame")
    FRAME_FIELD_NUMBER: _ClassVar[int]
    REFERENCE_FIELD_NUMBER: _ClassVar[int]
    ROWS_FIELD_NUMBER: _ClassVar[int]
    POINT_FIELD_NUMBER: _ClassVar[int]
    REFERENCE_FRAME_FIELD_NUMBER: _ClassVar[int]
    frame: str
    reference: Reference
    rows: _containers.RepeatedScalarFieldContainer[str]
    point: _containers.RepeatedScalarFieldContainer[float]
    reference_frame: str
    def __init__(self, frame: _Optional[str] = ..., reference: _Optional[_Union[Reference, str]] = ..., rows: _Optional[_Iterable[str]] = ..., point: _Optional[_Iterable[float]] = ..., reference_frame: _Optional[str] = ...) -> None: ...

class InverseVelocityOptions(_message.Message):
    __slots__ = ("frame", "frames", "rows", "reference", "twist", "twist_rows", "damping", "rank_tolerance", "nullspace", "nullspace_rows", "joint_weights", "task_weights", "adaptive_damping", "velocity_limits", "nullspace_objective", "nullspace_gain", "reference_frame", "group")
    FRAME_FIELD_NUMBER: _ClassVar[int]
    FRAMES_FIELD_NUMBER: _ClassVar[int]
    ROWS_FIELD_NUMBER: _ClassVar[int]
    REFERENCE_FIELD_NUMBER: _ClassVar[int]
    TWIST_FIELD_NUMBER: _ClassVar[int]
    TWIST_ROWS_FIELD_NUMBER: _ClassVar[int]
    DAMPING_FIELD_NUMBER: _ClassVar[int]
    RANK_TOLERANCE_FIELD_NUMBER: _ClassVar[int]
    NULLSPACE_FIELD_NUMBER: _ClassVar[int]
    NULLSPACE_ROWS_FIELD_NUMBER: _ClassVar[int]
    JOINT_WEIGHTS_FIELD_NUMBER: _ClassVar[int]
    TASK_WEIGHTS_FIELD_NUMBER: _ClassVar[int]
    ADAPTIVE_DAMPING_FIELD_NUMBER: _ClassVar[int]
    VELOCITY_LIMITS_FIELD_NUMBER: _ClassVar[int]
    NULLSPACE_OBJECTIVE_FIELD_NUMBER: _ClassVar[int]
    NULLSPACE_GAIN_FIELD_NUMBER: _ClassVar[int]
    REFERENCE_FRAME_FIELD_NUMBER: _ClassVar[int]
    GROUP_FIELD_NUMBER: _ClassVar[int]
    frame: str
    frames: _containers.RepeatedScalarFieldContainer[str]
    rows: _containers.RepeatedScalarFieldContainer[str]
    reference: Reference
    twist: _containers.RepeatedScalarFieldContainer[float]
    twist_rows: int
    damping: float
    rank_tolerance: float
    nullspace: _containers.RepeatedScalarFieldContainer[float]
    nullspace_rows: int
    joint_weights: _containers.RepeatedScalarFieldContainer[float]
    task_weights: _containers.RepeatedScalarFieldContainer[float]
    adaptive_damping: AdaptiveDamping
    velocity_limits: VelocityLimits
    nullspace_objective: NullspaceObjective
    nullspace_gain: float
    reference_frame: str
    group: str
    def __init__(self, frame: _Optional[str] = ..., frames: _Optional[_Iterable[str]] = ..., rows: _Optional[_Iterable[str]] = ..., reference: _Optional[_Union[Reference, str]] = ..., twist: _Optional[_Iterable[float]] = ..., twist_rows: _Optional[int] = ..., damping: _Optional[float] = ..., rank_tolerance: _Optional[float] = ..., nullspace: _Optional[_Iterable[float]] = ..., nullspace_rows: _Optional[int] = ..., joint_weights: _Optional[_Iterable[float]] = ..., task_weights: _Optional[_Iterable[float]] = ..., adaptive_damping: _Optional[_Union[AdaptiveDamping, _Mapping]] = ..., velocity_limits: _Optional[_Union[VelocityLimits, _Mapping]] = ..., nullspace_objective: _Optional[_Union[NullspaceObjective, str]] = ..., nullspace_gain: _Optional[float] = ..., reference_frame: _Optional[str] = ..., group: _Optional[str] = ...) -> None: ...

class AdaptiveDamping(_message.Message):
    __slots__ = ("threshold", "max")
    THRESHOLD_FIELD_NUMBER: _ClassVar[int]
    MAX_FIELD_NUMBER: _ClassVar[int]
    threshold: float
    max: float
    def __init__(self, threshold: _Optional[float] = ..., max: _Optional[float] = ...) -> None: ...

class VelocityLimits(_message.Message):
    __slots__ = ("model", "limits")
    MODEL_FIELD_NUMBER: _ClassVar[int]
    LIMITS_FIELD_NUMBER: _ClassVar[int]
    model: bool
    limits: _containers.RepeatedScalarFieldContainer[float]
    def __init__(self, model: _Optional[bool] = ..., limits: _Optional[_Iterable[float]] = ...) -> None: ...

class SingularityOptions(_message.Message):
    __slots__ = ("frame", "rows", "reference", "threshold", "gradient", "ellipsoids", "reference_frame")
    FRAME_FIELD_NUMBER: _ClassVar[int]
    ROWS_FIELD_NUMBER: _ClassVar[int]
    REFERENCE_FIELD_NUMBER: _ClassVar[int]
    THRESHOLD_FIELD_NUMBER: _ClassVar[int]
    GRADIENT_FIELD_NUMBER: _ClassVar[int]
    ELLIPSOIDS_FIELD_NUMBER: _ClassVar[int]
    REFERENCE_FRAME_FIELD_NUMBER: _ClassVar[int]
    frame: str
    rows: _containers.RepeatedScalarFieldContainer[str]
    reference: Reference
    threshold: float
    gradient: bool
    ellipsoids: bool
    reference_frame: str
    def __init__(self, frame: _Optional[str] = ..., rows: _Optional[_Iterable[str]] = ..., reference: _Optional[_Union[Reference, str]] = ..., threshold: _Optional[float] = ..., gradient: _Optional[bool] = ..., ellipsoids: _Optional[bool] = ..., reference_frame: _Optional[str] = ...) -> None: ...

class Gravity(_message.Message):
    __slots__ = ("mode", "vector")
    MODE_FIELD_NUMBER: _ClassVar[int]
    VECTOR_FIELD_NUMBER: _ClassVar[int]
    mode: GravityMode
    vector: _containers.RepeatedScalarFieldContainer[float]
    def __init__(self, mode: _Optional[_Union[GravityMode, str]] = ..., vector: _Optional[_Iterable[float]] = ...) -> None: ...

class StaticTorqueOptions(_message.Message):
    __slots__ = ("wrench", "wrench_rows", "frame", "reference", "gravity", "payload", "effort_limits", "payload_capacity", "reference_frame")
    WRENCH_FIELD_NUMBER: _ClassVar[int]
    WRENCH_ROWS_FIELD_NUMBER: _ClassVar[int]
    FRAME_FIELD_NUMBER: _ClassVar[int]
    REFERENCE_FIELD_NUMBER: _ClassVar[int]
    GRAVITY_FIELD_NUMBER: _ClassVar[int]
    PAYLOAD_FIELD_NUMBER: _ClassVar[int]
    EFFORT_LIMITS_FIELD_NUMBER: _ClassVar[int]
    PAYLOAD_CAPACITY_FIELD_NUMBER: _ClassVar[int]
    REFERENCE_FRAME_FIELD_NUMBER: _ClassVar[int]
    wrench: _containers.RepeatedScalarFieldContainer[float]
    wrench_rows: int
    frame: str
    reference: Reference
    gravity: Gravity
    payload: Payload
    effort_limits: EffortLimits
    payload_capacity: PayloadCapacityOptions
    reference_frame: str
    def __init__(self, wrench: _Optional[_Iterable[float]] = ..., wrench_rows: _Optional[int] = ..., frame: _Optional[str] = ..., reference: _Optional[_Union[Reference, str]] = ..., gravity: _Optional[_Union[Gravity, _Mapping]] = ..., payload: _Optional[_Union[Payload, _Mapping]] = ..., effort_limits: _Optional[_Union[EffortLimits, _Mapping]] = ..., payload_capacity: _Optional[_Union[PayloadCapacityOptions, _Mapping]] = ..., reference_frame: _Optional[str] = ...) -> None: ...

class Payload(_message.Message):
    __slots__ = ("mass", "frame", "com")
    MASS_FIELD_NUMBER: _ClassVar[int]
    FRAME_FIELD_NUMBER: _ClassVar[int]
    COM_FIELD_NUMBER: _ClassVar[int]
    mass: float
    frame: str
    com: _containers.RepeatedScalarFieldContainer[float]
    def __init__(self, mass: _Optional[float] = ..., frame: _Optional[str] = ..., com: _Optional[_Iterable[float]] = ...) -> None: ...

class PayloadCapacityOptions(_message.Message):
    __slots__ = ("frame", "com", "load", "reference", "reference_frame")
    FRAME_FIELD_NUMBER: _ClassVar[int]
    COM_FIELD_NUMBER: _ClassVar[int]
    LOAD_FIELD_NUMBER: _ClassVar[int]
    REFERENCE_FIELD_NUMBER: _ClassVar[int]
    REFERENCE_FRAME_FIELD_NUMBER: _ClassVar[int]
    frame: str
    com: _containers.RepeatedScalarFieldContainer[float]
    load: _containers.RepeatedScalarFieldContainer[float]
    reference: Reference
    reference_frame: str
    def __init__(self, frame: _Optional[str] = ..., com: _Optional[_Iterable[float]] = ..., load: _Optional[_Iterable[float]] = ..., reference: _Optional[_Union[Reference, str]] = ..., reference_frame: _Optional[str] = ...) -> None: ...

class EffortLimits(_message.Message):
    __slots__ = ("model", "values")
    MODEL_FIELD_NUMBER: _ClassVar[int]
    VALUES_FIELD_NUMBER: _ClassVar[int]
    model: bool
    values: _containers.RepeatedScalarFieldContainer[float]
    def __init__(self, model: _Optional[bool] = ..., values: _Optional[_Iterable[float]] = ...) -> None: ...

class FrameVelocityOptions(_message.Message):
    __slots__ = ("frames", "reference", "qdot", "qdot_rows", "reference_frame")
    FRAMES_FIELD_NUMBER: _ClassVar[int]
    REFERENCE_FIELD_NUMBER: _ClassVar[int]
    QDOT_FIELD_NUMBER: _ClassVar[int]
    QDOT_ROWS_FIELD_NUMBER: _ClassVar[int]
    REFERENCE_FRAME_FIELD_NUMBER: _ClassVar[int]
    frames: _containers.RepeatedScalarFieldContainer[str]
    reference: Reference
    qdot: _containers.RepeatedScalarFieldContainer[float]
    qdot_rows: int
    reference_frame: str
    def __init__(self, frames: _Optional[_Iterable[str]] = ..., reference: _Optional[_Union[Reference, str]] = ..., qdot: _Optional[_Iterable[float]] = ..., qdot_rows: _Optional[int] = ..., reference_frame: _Optional[str] = ...) -> None: ...

class JacobianDerivativeOptions(_message.Message):
    __slots__ = ("frame", "reference", "rows", "point", "qdot", "qdot_rows", "reference_frame")
    FRAME_FIELD_NUMBER: _ClassVar[int]
    REFERENCE_FIELD_NUMBER: _ClassVar[int]
    ROWS_FIELD_NUMBER: _ClassVar[int]
    POINT_FIELD_NUMBER: _ClassVar[int]
    QDOT_FIELD_NUMBER: _ClassVar[int]
    QDOT_ROWS_FIELD_NUMBER: _ClassVar[int]
    REFERENCE_FRAME_FIELD_NUMBER: _ClassVar[int]
    frame: str
    reference: Reference
    rows: _containers.RepeatedScalarFieldContainer[str]
    point: _containers.RepeatedScalarFieldContainer[float]
    qdot: _containers.RepeatedScalarFieldContainer[float]
    qdot_rows: int
    reference_frame: str
    def __init__(self, frame: _Optional[str] = ..., reference: _Optional[_Union[Reference, str]] = ..., rows: _Optional[_Iterable[str]] = ..., point: _Optional[_Iterable[float]] = ..., qdot: _Optional[_Iterable[float]] = ..., qdot_rows: _Optional[int] = ..., reference_frame: _Optional[str] = ...) -> None: ...

class FkResult(_message.Message):
    __slots__ = ("frames", "poses", "pose_format", "relative_to")
    FRAMES_FIELD_NUMBER: _ClassVar[int]
    POSES_FIELD_NUMBER: _ClassVar[int]
    POSE_FORMAT_FIELD_NUMBER: _ClassVar[int]
    RELATIVE_TO_FIELD_NUMBER: _ClassVar[int]
    frames: _containers.RepeatedScalarFieldContainer[str]
    poses: _containers.RepeatedScalarFieldContainer[float]
    pose_format: PoseFormat
    relative_to: str
    def __init__(self, frames: _Optional[_Iterable[str]] = ..., poses: _Optional[_Iterable[float]] = ..., pose_format: _Optional[_Union[PoseFormat, str]] = ..., relative_to: _Optional[str] = ...) -> None: ...

class JacobianResult(_message.Message):
    __slots__ = ("frame", "reference", "rows", "columns", "jacobians", "reference_frame")
    FRAME_FIELD_NUMBER: _ClassVar[int]
    REFERENCE_FIELD_NUMBER: _ClassVar[int]
    ROWS_FIELD_NUMBER: _ClassVar[int]
    COLUMNS_FIELD_NUMBER: _ClassVar[int]
    JACOBIANS_FIELD_NUMBER: _ClassVar[int]
    REFERENCE_FRAME_FIELD_NUMBER: _ClassVar[int]
    frame: str
    reference: Reference
    rows: _containers.RepeatedScalarFieldContainer[str]
    columns: _containers.RepeatedScalarFieldContainer[str]
    jacobians: _containers.RepeatedScalarFieldContainer[float]
    reference_frame: str
    def __init__(self, frame: _Optional[str] = ..., reference: _Optional[_Union[Reference, str]] = ..., rows: _Optional[_Iterable[str]] = ..., columns: _Optional[_Iterable[str]] = ..., jacobians: _Optional[_Iterable[float]] = ..., reference_frame: _Optional[str] = ...) -> None: ...

class InverseVelocityResult(_message.Message):
    __slots__ = ("frames", "rows", "qdot", "rank", "sigma_min", "damping", "residual", "applied_damping", "scale", "limiting_joint", "joint_names", "group")
    FRAMES_FIELD_NUMBER: _ClassVar[int]
    ROWS_FIELD_NUMBER: _ClassVar[int]
    QDOT_FIELD_NUMBER: _ClassVar[int]
    RANK_FIELD_NUMBER: _ClassVar[int]
    SIGMA_MIN_FIELD_NUMBER: _ClassVar[int]
    DAMPING_FIELD_NUMBER: _ClassVar[int]
    RESIDUAL_FIELD_NUMBER: _ClassVar[int]
    APPLIED_DAMPING_FIELD_NUMBER: _ClassVar[int]
    SCALE_FIELD_NUMBER: _ClassVar[int]
    LIMITING_JOINT_FIELD_NUMBER: _ClassVar[int]
    JOINT_NAMES_FIELD_NUMBER: _ClassVar[int]
    GROUP_FIELD_NUMBER: _ClassVar[int]
    frames: _containers.RepeatedScalarFieldContainer[str]
    rows: _containers.RepeatedScalarFieldContainer[str]
    qdot: _containers.RepeatedScalarFieldContainer[float]
    rank: _containers.RepeatedScalarFieldContainer[int]
    sigma_min: _containers.RepeatedScalarFieldContainer[float]
    damping: float
    residual: _containers.RepeatedScalarFieldContainer[float]
    applied_damping: _containers.RepeatedScalarFieldContainer[float]
    scale: _containers.RepeatedScalarFieldContainer[float]
    limiting_joint: _containers.RepeatedScalarFieldContainer[str]
    joint_names: _containers.RepeatedScalarFieldContainer[str]
    group: str
    def __init__(self, frames: _Optional[_Iterable[str]] = ..., rows: _Optional[_Iterable[str]] = ..., qdot: _Optional[_Iterable[float]] = ..., rank: _Optional[_Iterable[int]] = ..., sigma_min: _Optional[_Iterable[float]] = ..., damping: _Optional[float] = ..., residual: _Optional[_Iterable[float]] = ..., applied_damping: _Optional[_Iterable[float]] = ..., scale: _Optional[_Iterable[float]] = ..., limiting_joint: _Optional[_Iterable[str]] = ..., joint_names: _Optional[_Iterable[str]] = ..., group: _Optional[str] = ...) -> None: ...

class SingularityResult(_message.Message):
    __slots__ = ("frame", "rows", "k", "singular_values", "manipulability", "condition_number", "determinant", "singular", "lost_direction", "null_motion", "threshold", "manipulability_gradient", "ellipsoid_axes")
    FRAME_FIELD_NUMBER: _ClassVar[int]
    ROWS_FIELD_NUMBER: _ClassVar[int]
    K_FIELD_NUMBER: _ClassVar[int]
    SINGULAR_VALUES_FIELD_NUMBER: _ClassVar[int]
    MANIPULABILITY_FIELD_NUMBER: _ClassVar[int]
    CONDITION_NUMBER_FIELD_NUMBER: _ClassVar[int]
    DETERMINANT_FIELD_NUMBER: _ClassVar[int]
    SINGULAR_FIELD_NUMBER: _ClassVar[int]
    LOST_DIRECTION_FIELD_NUMBER: _ClassVar[int]
    NULL_MOTION_FIELD_NUMBER: _ClassVar[int]
    THRESHOLD_FIELD_NUMBER: _ClassVar[int]
    MANIPULABILITY_GRADIENT_FIELD_NUMBER: _ClassVar[int]
    ELLIPSOID_AXES_FIELD_NUMBER: _ClassVar[int]
    frame: str
    rows: _containers.RepeatedScalarFieldContainer[str]
    k: int
    singular_values: _containers.RepeatedScalarFieldContainer[float]
    manipulability: _containers.RepeatedScalarFieldContainer[float]
    condition_number: _containers.RepeatedScalarFieldContainer[float]
    determinant: _containers.RepeatedScalarFieldContainer[float]
    singular: _containers.RepeatedScalarFieldContainer[bool]
    lost_direction: _containers.RepeatedScalarFieldContainer[float]
    null_motion: _containers.RepeatedScalarFieldContainer[float]
    threshold: float
    manipulability_gradient: _containers.RepeatedScalarFieldContainer[float]
    ellipsoid_axes: _containers.RepeatedScalarFieldContainer[float]
    def __init__(self, frame: _Optional[str] = ..., rows: _Optional[_Iterable[str]] = ..., k: _Optional[int] = ..., singular_values: _Optional[_Iterable[float]] = ..., manipulability: _Optional[_Iterable[float]] = ..., condition_number: _Optional[_Iterable[float]] = ..., determinant: _Optional[_Iterable[float]] = ..., singular: _Optional[_Iterable[bool]] = ..., lost_direction: _Optional[_Iterable[float]] = ..., null_motion: _Optional[_Iterable[float]] = ..., threshold: _Optional[float] = ..., manipulability_gradient: _Optional[_Iterable[float]] = ..., ellipsoid_axes: _Optional[_Iterable[float]] = ...) -> None: ...

class StaticTorqueResult(_message.Message):
    __slots__ = ("frame", "reference", "torque", "gravity_torque", "gravity", "payload_torque", "load_ratio", "max_load_ratio", "limiting_joint", "within_limits", "payload_capacity", "capacity_joint", "reference_frame")
    FRAME_FIELD_NUMBER: _ClassVar[int]
    REFERENCE_FIELD_NUMBER: _ClassVar[int]
    TORQUE_FIELD_NUMBER: _ClassVar[int]
    GRAVITY_TORQUE_FIELD_NUMBER: _ClassVar[int]
    GRAVITY_FIELD_NUMBER: _ClassVar[int]
    PAYLOAD_TORQUE_FIELD_NUMBER: _ClassVar[int]
    LOAD_RATIO_FIELD_NUMBER: _ClassVar[int]
    MAX_LOAD_RATIO_FIELD_NUMBER: _ClassVar[int]
    LIMITING_JOINT_FIELD_NUMBER: _ClassVar[int]
    WITHIN_LIMITS_FIELD_NUMBER: _ClassVar[int]
    PAYLOAD_CAPACITY_FIELD_NUMBER: _ClassVar[int]
    CAPACITY_JOINT_FIELD_NUMBER: _ClassVar[int]
    REFERENCE_FRAME_FIELD_NUMBER: _ClassVar[int]
    frame: str
    reference: Reference
    torque: _containers.RepeatedScalarFieldContainer[float]
    gravity_torque: _containers.RepeatedScalarFieldContainer[float]
    gravity: _containers.RepeatedScalarFieldContainer[float]
    payload_torque: _containers.RepeatedScalarFieldContainer[float]
    load_ratio: _containers.RepeatedScalarFieldContainer[float]
    max_load_ratio: _containers.RepeatedScalarFieldContainer[float]
    limiting_joint: _containers.RepeatedScalarFieldContainer[str]
    within_limits: _containers.RepeatedScalarFieldContainer[bool]
    payload_capacity: _containers.RepeatedScalarFieldContainer[float]
    capacity_joint: _containers.RepeatedScalarFieldContainer[str]
    reference_frame: str
    def __init__(self, frame: _Optional[str] = ..., reference: _Optional[_Union[Reference, str]] = ..., torque: _Optional[_Iterable[float]] = ..., gravity_torque: _Optional[_Iterable[float]] = ..., gravity: _Optional[_Iterable[float]] = ..., payload_torque: _Optional[_Iterable[float]] = ..., load_ratio: _Optional[_Iterable[float]] = ..., max_load_ratio: _Optional[_Iterable[float]] = ..., limiting_joint: _Optional[_Iterable[str]] = ..., within_limits: _Optional[_Iterable[bool]] = ..., payload_capacity: _Optional[_Iterable[float]] = ..., capacity_joint: _Optional[_Iterable[str]] = ..., reference_frame: _Optional[str] = ...) -> None: ...

class FrameVelocityResult(_message.Message):
    __slots__ = ("frames", "reference", "twists", "reference_frame")
    FRAMES_FIELD_NUMBER: _ClassVar[int]
    REFERENCE_FIELD_NUMBER: _ClassVar[int]
    TWISTS_FIELD_NUMBER: _ClassVar[int]
    REFERENCE_FRAME_FIELD_NUMBER: _ClassVar[int]
    frames: _containers.RepeatedScalarFieldContainer[str]
    reference: Reference
    twists: _containers.RepeatedScalarFieldContainer[float]
    reference_frame: str
    def __init__(self, frames: _Optional[_Iterable[str]] = ..., reference: _Optional[_Union[Reference, str]] = ..., twists: _Optional[_Iterable[float]] = ..., reference_frame: _Optional[str] = ...) -> None: ...

class JacobianDerivativeResult(_message.Message):
    __slots__ = ("frame", "reference", "rows", "columns", "jacobian_derivatives", "drift", "reference_frame")
    FRAME_FIELD_NUMBER: _ClassVar[int]
    REFERENCE_FIELD_NUMBER: _ClassVar[int]
    ROWS_FIELD_NUMBER: _ClassVar[int]
    COLUMNS_FIELD_NUMBER: _ClassVar[int]
    JACOBIAN_DERIVATIVES_FIELD_NUMBER: _ClassVar[int]
    DRIFT_FIELD_NUMBER: _ClassVar[int]
    REFERENCE_FRAME_FIELD_NUMBER: _ClassVar[int]
    frame: str
    reference: Reference
    rows: _containers.RepeatedScalarFieldContainer[str]
    columns: _containers.RepeatedScalarFieldContainer[str]
    jacobian_derivatives: _containers.RepeatedScalarFieldContainer[float]
    drift: _containers.RepeatedScalarFieldContainer[float]
    reference_frame: str
    def __init__(self, frame: _Optional[str] = ..., reference: _Optional[_Union[Reference, str]] = ..., rows: _Optional[_Iterable[str]] = ..., columns: _Optional[_Iterable[str]] = ..., jacobian_derivatives: _Optional[_Iterable[float]] = ..., drift: _Optional[_Iterable[float]] = ..., reference_frame: _Optional[str] = ...) -> None: ...

class ForwardKinematicsRequest(_message.Message):
    __slots__ = ("robot", "q", "batch_size", "frames", "limits", "pose_format", "relative_to", "joint_names", "fill_from")
    ROBOT_FIELD_NUMBER: _ClassVar[int]
    Q_FIELD_NUMBER: _ClassVar[int]
    BATCH_SIZE_FIELD_NUMBER: _ClassVar[int]
    FRAMES_FIELD_NUMBER: _ClassVar[int]
    LIMITS_FIELD_NUMBER: _ClassVar[int]
    POSE_FORMAT_FIELD_NUMBER: _ClassVar[int]
    RELATIVE_TO_FIELD_NUMBER: _ClassVar[int]
    JOINT_NAMES_FIELD_NUMBER: _ClassVar[int]
    FILL_FROM_FIELD_NUMBER: _ClassVar[int]
    robot: str
    q: _containers.RepeatedScalarFieldContainer[float]
    batch_size: int
    frames: _containers.RepeatedScalarFieldContainer[str]
    limits: LimitsMode
    pose_format: PoseFormat
    relative_to: str
    joint_names: _containers.RepeatedScalarFieldContainer[str]
    fill_from: str
    def __init__(self, robot: _Optional[str] = ..., q: _Optional[_Iterable[float]] = ..., batch_size: _Optional[int] = ..., frames: _Optional[_Iterable[str]] = ..., limits: _Optional[_Union[LimitsMode, str]] = ..., pose_format: _Optional[_Union[PoseFormat, str]] = ..., relative_to: _Optional[str] = ..., joint_names: _Optional[_Iterable[str]] = ..., fill_from: _Optional[str] = ...) -> None: ...

class ForwardKinematicsResponse(_message.Message):
    __slots__ = ("robot", "robot_id", "batch_size", "batched", "dof", "fk", "out_of_limits", "out_of_limits_total")
    ROBOT_FIELD_NUMBER: _ClassVar[int]
    ROBOT_ID_FIELD_NUMBER: _ClassVar[int]
    BATCH_SIZE_FIELD_NUMBER: _ClassVar[int]
    BATCHED_FIELD_NUMBER: _ClassVar[int]
    DOF_FIELD_NUMBER: _ClassVar[int]
    FK_FIELD_NUMBER: _ClassVar[int]
    OUT_OF_LIMITS_FIELD_NUMBER: _ClassVar[int]
    OUT_OF_LIMITS_TOTAL_FIELD_NUMBER: _ClassVar[int]
    robot: str
    robot_id: str
    batch_size: int
    batched: bool
    dof: int
    fk: FkResult
    out_of_limits: _containers.RepeatedCompositeFieldContainer[LimitViolation]
    out_of_limits_total: int
    def __init__(self, robot: _Optional[str] = ..., robot_id: _Optional[str] = ..., batch_size: _Optional[int] = ..., batched: _Optional[bool] = ..., dof: _Optional[int] = ..., fk: _Optional[_Union[FkResult, _Mapping]] = ..., out_of_limits: _Optional[_Iterable[_Union[LimitViolation, _Mapping]]] = ..., out_of_limits_total: _Optional[int] = ...) -> None: ...

class JacobianRequest(_message.Message):
    __slots__ = ("robot", "q", "batch_size", "frame", "reference", "rows", "point", "limits", "joint_names", "fill_from", "reference_frame")
    ROBOT_FIELD_NUMBER: _ClassVar[int]
    Q_FIELD_NUMBER: _ClassVar[int]
    BATCH_SIZE_FIELD_NUMBER: _ClassVar[int]
    FRAME_FIELD_NUMBER: _ClassVar[int]
    REFERENCE_FIELD_NUMBER: _ClassVar[int]
    ROWS_FIELD_NUMBER: _ClassVar[int]
    POINT_FIELD_NUMBER: _ClassVar[int]
    LIMITS_FIELD_NUMBER: _ClassVar[int]
    JOINT_NAMES_FIELD_NUMBER: _ClassVar[int]
    FILL_FROM_FIELD_NUMBER: _ClassVar[int]
    REFERENCE_FRAME_FIELD_NUMBER: _ClassVar[int]
    robot: str
    q: _containers.RepeatedScalarFieldContainer[float]
    batch_size: int
    frame: str
    reference: Reference
    rows: _containers.RepeatedScalarFieldContainer[str]
    point: _containers.RepeatedScalarFieldContainer[float]
    limits: LimitsMode
    joint_names: _containers.RepeatedScalarFieldContainer[str]
    fill_from: str
    reference_frame: str
    def __init__(self, robot: _Optional[str] = ..., q: _Optional[_Iterable[float]] = ..., batch_size: _Optional[int] = ..., frame: _Optional[str] = ..., reference: _Optional[_Union[Reference, str]] = ..., rows: _Optional[_Iterable[str]] = ..., point: _Optional[_Iterable[float]] = ..., limits: _Optional[_Union[LimitsMode, str]] = ..., joint_names: _Optional[_Iterable[str]] = ..., fill_from: _Optional[str] = ..., reference_frame: _Optional[str] = ...) -> None: ...

class JacobianResponse(_message.Message):
    __slots__ = ("robot", "robot_id", "batch_size", "batched", "dof", "jacobian", "out_of_limits", "out_of_limits_total")
    ROBOT_FIELD_NUMBER: _ClassVar[int]
    ROBOT_ID_FIELD_NUMBER: _ClassVar[int]
    BATCH_SIZE_FIELD_NUMBER: _ClassVar[int]
    BATCHED_FIELD_NUMBER: _ClassVar[int]
    DOF_FIELD_NUMBER: _ClassVar[int]
    JACOBIAN_FIELD_NUMBER: _ClassVar[int]
    OUT_OF_LIMITS_FIELD_NUMBER: _ClassVar[int]
    OUT_OF_LIMITS_TOTAL_FIELD_NUMBER: _ClassVar[int]
    robot: str
    robot_id: str
    batch_size: int
    batched: bool
    dof: int
    jacobian: JacobianResult
    out_of_limits: _containers.RepeatedCompositeFieldContainer[LimitViolation]
    out_of_limits_total: int
    def __init__(self, robot: _Optional[str] = ..., robot_id: _Optional[str] = ..., batch_size: _Optional[int] = ..., batched: _Optional[bool] = ..., dof: _Optional[int] = ..., jacobian: _Optional[_Union[JacobianResult, _Mapping]] = ..., out_of_limits: _Optional[_Iterable[_Union[LimitViolation, _Mapping]]] = ..., out_of_limits_total: _Optional[int] = ...) -> None: ...

class InverseVelocityRequest(_message.Message):
    __slots__ = ("robot", "q", "batch_size", "frame", "frames", "rows", "reference", "twist", "twist_rows", "damping", "rank_tolerance", "nullspace", "nullspace_rows", "joint_weights", "task_weights", "adaptive_damping", "velocity_limits", "nullspace_objective", "nullspace_gain", "limits", "joint_names", "fill_from", "reference_frame", "group")
    ROBOT_FIELD_NUMBER: _ClassVar[int]
    Q_FIELD_NUMBER: _ClassVar[int]
    BATCH_SIZE_FIELD_NUMBER: _ClassVar[int]
    FRAME_FIELD_NUMBER: _ClassVar[int]
    FRAMES_FIELD_NUMBER: _ClassVar[int]
    ROWS_FIELD_NUMBER: _ClassVar[int]
    REFERENCE_FIELD_NUMBER: _ClassVar[int]
    TWIST_FIELD_NUMBER: _ClassVar[int]
    TWIST_ROWS_FIELD_NUMBER: _ClassVar[int]
    DAMPING_FIELD_NUMBER: _ClassVar[int]
    RANK_TOLERANCE_FIELD_NUMBER: _ClassVar[int]
    NULLSPACE_FIELD_NUMBER: _ClassVar[int]
    NULLSPACE_ROWS_FIELD_NUMBER: _ClassVar[int]
    JOINT_WEIGHTS_FIELD_NUMBER: _ClassVar[int]
    TASK_WEIGHTS_FIELD_NUMBER: _ClassVar[int]
    ADAPTIVE_DAMPING_FIELD_NUMBER: _ClassVar[int]
    VELOCITY_LIMITS_FIELD_NUMBER: _ClassVar[int]
    NULLSPACE_OBJECTIVE_FIELD_NUMBER: _ClassVar[int]
    NULLSPACE_GAIN_FIELD_NUMBER: _ClassVar[int]
    LIMITS_FIELD_NUMBER: _ClassVar[int]
    JOINT_NAMES_FIELD_NUMBER: _ClassVar[int]
    FILL_FROM_FIELD_NUMBER: _ClassVar[int]
    REFERENCE_FRAME_FIELD_NUMBER: _ClassVar[int]
    GROUP_FIELD_NUMBER: _ClassVar[int]
    robot: str
    q: _containers.RepeatedScalarFieldContainer[float]
    batch_size: int
    frame: str
    frames: _containers.RepeatedScalarFieldContainer[str]
    rows: _containers.RepeatedScalarFieldContainer[str]
    reference: Reference
    twist: _containers.RepeatedScalarFieldContainer[float]
    twist_rows: int
    damping: float
    rank_tolerance: float
    nullspace: _containers.RepeatedScalarFieldContainer[float]
    nullspace_rows: int
    joint_weights: _containers.RepeatedScalarFieldContainer[float]
    task_weights: _containers.RepeatedScalarFieldContainer[float]
    adaptive_damping: AdaptiveDamping
    velocity_limits: VelocityLimits
    nullspace_objective: NullspaceObjective
    nullspace_gain: float
    limits: LimitsMode
    joint_names: _containers.RepeatedScalarFieldContainer[str]
    fill_from: str
    reference_frame: str
    group: str
    def __init__(self, robot: _Optional[str] = ..., q: _Optional[_Iterable[float]] = ..., batch_size: _Optional[int] = ..., frame: _Optional[str] = ..., frames: _Optional[_Iterable[str]] = ..., rows: _Optional[_Iterable[str]] = ..., reference: _Optional[_Union[Reference, str]] = ..., twist: _Optional[_Iterable[float]] = ..., twist_rows: _Optional[int] = ..., damping: _Optional[float] = ..., rank_tolerance: _Optional[float] = ..., nullspace: _Optional[_Iterable[float]] = ..., nullspace_rows: _Optional[int] = ..., joint_weights: _Optional[_Iterable[float]] = ..., task_weights: _Optional[_Iterable[float]] = ..., adaptive_damping: _Optional[_Union[AdaptiveDamping, _Mapping]] = ..., velocity_limits: _Optional[_Union[VelocityLimits, _Mapping]] = ..., nullspace_objective: _Optional[_Union[NullspaceObjective, str]] = ..., nullspace_gain: _Optional[float] = ..., limits: _Optional[_Union[LimitsMode, str]] = ..., joint_names: _Optional[_Iterable[str]] = ..., fill_from: _Optional[str] = ..., reference_frame: _Optional[str] = ..., group: _Optional[str] = ...) -> None: ...

class InverseVelocityResponse(_message.Message):
    __slots__ = ("robot", "robot_id", "batch_size", "batched", "dof", "inverse_velocity", "out_of_limits", "out_of_limits_total")
    ROBOT_FIELD_NUMBER: _ClassVar[int]
    ROBOT_ID_FIELD_NUMBER: _ClassVar[int]
    BATCH_SIZE_FIELD_NUMBER: _ClassVar[int]
    BATCHED_FIELD_NUMBER: _ClassVar[int]
    DOF_FIELD_NUMBER: _ClassVar[int]
    INVERSE_VELOCITY_FIELD_NUMBER: _ClassVar[int]
    OUT_OF_LIMITS_FIELD_NUMBER: _ClassVar[int]
    OUT_OF_LIMITS_TOTAL_FIELD_NUMBER: _ClassVar[int]
    robot: str
    robot_id: str
    batch_size: int
    batched: bool
    dof: int
    inverse_velocity: InverseVelocityResult
    out_of_limits: _containers.RepeatedCompositeFieldContainer[LimitViolation]
    out_of_limits_total: int
    def __init__(self, robot: _Optional[str] = ..., robot_id: _Optional[str] = ..., batch_size: _Optional[int] = ..., batched: _Optional[bool] = ..., dof: _Optional[int] = ..., inverse_velocity: _Optional[_Union[InverseVelocityResult, _Mapping]] = ..., out_of_limits: _Optional[_Iterable[_Union[LimitViolation, _Mapping]]] = ..., out_of_limits_total: _Optional[int] = ...) -> None: ...

class SingularityRequest(_message.Message):
    __slots__ = ("robot", "q", "batch_size", "frame", "rows", "reference", "threshold", "gradient", "ellipsoids", "limits", "joint_names", "fill_from", "reference_frame")
    ROBOT_FIELD_NUMBER: _ClassVar[int]
    Q_FIELD_NUMBER: _ClassVar[int]
    BATCH_SIZE_FIELD_NUMBER: _ClassVar[int]
    FRAME_FIELD_NUMBER: _ClassVar[int]
    ROWS_FIELD_NUMBER: _ClassVar[int]
    REFERENCE_FIELD_NUMBER: _ClassVar[int]
    THRESHOLD_FIELD_NUMBER: _ClassVar[int]
    GRADIENT_FIELD_NUMBER: _ClassVar[int]
    ELLIPSOIDS_FIELD_NUMBER: _ClassVar[int]
    LIMITS_FIELD_NUMBER: _ClassVar[int]
    JOINT_NAMES_FIELD_NUMBER: _ClassVar[int]
    FILL_FROM_FIELD_NUMBER: _ClassVar[int]
    REFERENCE_FRAME_FIELD_NUMBER: _ClassVar[int]
    robot: str
    q: _containers.RepeatedScalarFieldContainer[float]
    batch_size: int
    frame: str
    rows: _containers.RepeatedScalarFieldContainer[str]
    reference: Reference
    threshold: float
    gradient: bool
    ellipsoids: bool
    limits: LimitsMode
    joint_names: _containers.RepeatedScalarFieldContainer[str]
    fill_from: str
    reference_frame: str
    def __init__(self, robot: _Optional[str] = ..., q: _Optional[_Iterable[float]] = ..., batch_size: _Optional[int] = ..., frame: _Optional[str] = ..., rows: _Optional[_Iterable[str]] = ..., reference: _Optional[_Union[Reference, str]] = ..., threshold: _Optional[float] = ..., gradient: _Optional[bool] = ..., ellipsoids: _Optional[bool] = ..., limits: _Optional[_Union[LimitsMode, str]] = ..., joint_names: _Optional[_Iterable[str]] = ..., fill_from: _Optional[str] = ..., reference_frame: _Optional[str] = ...) -> None: ...

class SingularityResponse(_message.Message):
    __slots__ = ("robot", "robot_id", "batch_size", "batched", "dof", "singularity", "out_of_limits", "out_of_limits_total")
    ROBOT_FIELD_NUMBER: _ClassVar[int]
    ROBOT_ID_FIELD_NUMBER: _ClassVar[int]
    BATCH_SIZE_FIELD_NUMBER: _ClassVar[int]
    BATCHED_FIELD_NUMBER: _ClassVar[int]
    DOF_FIELD_NUMBER: _ClassVar[int]
    SINGULARITY_FIELD_NUMBER: _ClassVar[int]
    OUT_OF_LIMITS_FIELD_NUMBER: _ClassVar[int]
    OUT_OF_LIMITS_TOTAL_FIELD_NUMBER: _ClassVar[int]
    robot: str
    robot_id: str
    batch_size: int
    batched: bool
    dof: int
    singularity: SingularityResult
    out_of_limits: _containers.RepeatedCompositeFieldContainer[LimitViolation]
    out_of_limits_total: int
    def __init__(self, robot: _Optional[str] = ..., robot_id: _Optional[str] = ..., batch_size: _Optional[int] = ..., batched: _Optional[bool] = ..., dof: _Optional[int] = ..., singularity: _Optional[_Union[SingularityResult, _Mapping]] = ..., out_of_limits: _Optional[_Iterable[_Union[LimitViolation, _Mapping]]] = ..., out_of_limits_total: _Optional[int] = ...) -> None: ...

class StaticTorqueRequest(_message.Message):
    __slots__ = ("robot", "q", "batch_size", "wrench", "wrench_rows", "frame", "reference", "gravity", "payload", "effort_limits", "payload_capacity", "limits", "joint_names", "fill_from", "reference_frame")
    ROBOT_FIELD_NUMBER: _ClassVar[int]
    Q_FIELD_NUMBER: _ClassVar[int]
    BATCH_SIZE_FIELD_NUMBER: _ClassVar[int]
    WRENCH_FIELD_NUMBER: _ClassVar[int]
    WRENCH_ROWS_FIELD_NUMBER: _ClassVar[int]
    FRAME_FIELD_NUMBER: _ClassVar[int]
    REFERENCE_FIELD_NUMBER: _ClassVar[int]
    GRAVITY_FIELD_NUMBER: _ClassVar[int]
    PAYLOAD_FIELD_NUMBER: _ClassVar[int]
    EFFORT_LIMITS_FIELD_NUMBER: _ClassVar[int]
    PAYLOAD_CAPACITY_FIELD_NUMBER: _ClassVar[int]
    LIMITS_FIELD_NUMBER: _ClassVar[int]
    JOINT_NAMES_FIELD_NUMBER: _ClassVar[int]
    FILL_FROM_FIELD_NUMBER: _ClassVar[int]
    REFERENCE_FRAME_FIELD_NUMBER: _ClassVar[int]
    robot: str
    q: _containers.RepeatedScalarFieldContainer[float]
    batch_size: int
    wrench: _containers.RepeatedScalarFieldContainer[float]
    wrench_rows: int
    frame: str
    reference: Reference
    gravity: Gravity
    payload: Payload
    effort_limits: EffortLimits
    payload_capacity: PayloadCapacityOptions
    limits: LimitsMode
    joint_names: _containers.RepeatedScalarFieldContainer[str]
    fill_from: str
    reference_frame: str
    def __init__(self, robot: _Optional[str] = ..., q: _Optional[_Iterable[float]] = ..., batch_size: _Optional[int] = ..., wrench: _Optional[_Iterable[float]] = ..., wrench_rows: _Optional[int] = ..., frame: _Optional[str] = ..., reference: _Optional[_Union[Reference, str]] = ..., gravity: _Optional[_Union[Gravity, _Mapping]] = ..., payload: _Optional[_Union[Payload, _Mapping]] = ..., effort_limits: _Optional[_Union[EffortLimits, _Mapping]] = ..., payload_capacity: _Optional[_Union[PayloadCapacityOptions, _Mapping]] = ..., limits: _Optional[_Union[LimitsMode, str]] = ..., joint_names: _Optional[_Iterable[str]] = ..., fill_from: _Optional[str] = ..., reference_frame: _Optional[str] = ...) -> None: ...

class StaticTorqueResponse(_message.Message):
    __slots__ = ("robot", "robot_id", "batch_size", "batched", "dof", "static_torque", "out_of_limits", "out_of_limits_total")
    ROBOT_FIELD_NUMBER: _ClassVar[int]
    ROBOT_ID_FIELD_NUMBER: _ClassVar[int]
    BATCH_SIZE_FIELD_NUMBER: _ClassVar[int]
    BATCHED_FIELD_NUMBER: _ClassVar[int]
    DOF_FIELD_NUMBER: _ClassVar[int]
    STATIC_TORQUE_FIELD_NUMBER: _ClassVar[int]
    OUT_OF_LIMITS_FIELD_NUMBER: _ClassVar[int]
    OUT_OF_LIMITS_TOTAL_FIELD_NUMBER: _ClassVar[int]
    robot: str
    robot_id: str
    batch_size: int
    batched: bool
    dof: int
    static_torque: StaticTorqueResult
    out_of_limits: _containers.RepeatedCompositeFieldContainer[LimitViolation]
    out_of_limits_total: int
    def __init__(self, robot: _Optional[str] = ..., robot_id: _Optional[str] = ..., batch_size: _Optional[int] = ..., batched: _Optional[bool] = ..., dof: _Optional[int] = ..., static_torque: _Optional[_Union[StaticTorqueResult, _Mapping]] = ..., out_of_limits: _Optional[_Iterable[_Union[LimitViolation, _Mapping]]] = ..., out_of_limits_total: _Optional[int] = ...) -> None: ...

class FrameVelocityRequest(_message.Message):
    __slots__ = ("robot", "q", "batch_size", "frames", "reference", "qdot", "qdot_rows", "limits", "joint_names", "fill_from", "reference_frame")
    ROBOT_FIELD_NUMBER: _ClassVar[int]
    Q_FIELD_NUMBER: _ClassVar[int]
    BATCH_SIZE_FIELD_NUMBER: _ClassVar[int]
    FRAMES_FIELD_NUMBER: _ClassVar[int]
    REFERENCE_FIELD_NUMBER: _ClassVar[int]
    QDOT_FIELD_NUMBER: _ClassVar[int]
    QDOT_ROWS_FIELD_NUMBER: _ClassVar[int]
    LIMITS_FIELD_NUMBER: _ClassVar[int]
    JOINT_NAMES_FIELD_NUMBER: _ClassVar[int]
    FILL_FROM_FIELD_NUMBER: _ClassVar[int]
    REFERENCE_FRAME_FIELD_NUMBER: _ClassVar[int]
    robot: str
    q: _containers.RepeatedScalarFieldContainer[float]
    batch_size: int
    frames: _containers.RepeatedScalarFieldContainer[str]
    reference: Reference
    qdot: _containers.RepeatedScalarFieldContainer[float]
    qdot_rows: int
    limits: LimitsMode
    joint_names: _containers.RepeatedScalarFieldContainer[str]
    fill_from: str
    reference_frame: str
    def __init__(self, robot: _Optional[str] = ..., q: _Optional[_Iterable[float]] = ..., batch_size: _Optional[int] = ..., frames: _Optional[_Iterable[str]] = ..., reference: _Optional[_Union[Reference, str]] = ..., qdot: _Optional[_Iterable[float]] = ..., qdot_rows: _Optional[int] = ..., limits: _Optional[_Union[LimitsMode, str]] = ..., joint_names: _Optional[_Iterable[str]] = ..., fill_from: _Optional[str] = ..., reference_frame: _Optional[str] = ...) -> None: ...

class FrameVelocityResponse(_message.Message):
    __slots__ = ("robot", "robot_id", "batch_size", "batched", "dof", "frame_velocity", "out_of_limits", "out_of_limits_total")
    ROBOT_FIELD_NUMBER: _ClassVar[int]
    ROBOT_ID_FIELD_NUMBER: _ClassVar[int]
    BATCH_SIZE_FIELD_NUMBER: _ClassVar[int]
    BATCHED_FIELD_NUMBER: _ClassVar[int]
    DOF_FIELD_NUMBER: _ClassVar[int]
    FRAME_VELOCITY_FIELD_NUMBER: _ClassVar[int]
    OUT_OF_LIMITS_FIELD_NUMBER: _ClassVar[int]
    OUT_OF_LIMITS_TOTAL_FIELD_NUMBER: _ClassVar[int]
    robot: str
    robot_id: str
    batch_size: int
    batched: bool
    dof: int
    frame_velocity: FrameVelocityResult
    out_of_limits: _containers.RepeatedCompositeFieldContainer[LimitViolation]
    out_of_limits_total: int
    def __init__(self, robot: _Optional[str] = ..., robot_id: _Optional[str] = ..., batch_size: _Optional[int] = ..., batched: _Optional[bool] = ..., dof: _Optional[int] = ..., frame_velocity: _Optional[_Union[FrameVelocityResult, _Mapping]] = ..., out_of_limits: _Optional[_Iterable[_Union[LimitViolation, _Mapping]]] = ..., out_of_limits_total: _Optional[int] = ...) -> None: ...

class JacobianDerivativeRequest(_message.Message):
    __slots__ = ("robot", "q", "batch_size", "frame", "reference", "rows", "point", "qdot", "qdot_rows", "limits", "joint_names", "fill_from", "reference_frame")
    ROBOT_FIELD_NUMBER: _ClassVar[int]
    Q_FIELD_NUMBER: _ClassVar[int]
    BATCH_SIZE_FIELD_NUMBER: _ClassVar[int]
    FRAME_FIELD_NUMBER: _ClassVar[int]
    REFERENCE_FIELD_NUMBER: _ClassVar[int]
    ROWS_FIELD_NUMBER: _ClassVar[int]
    POINT_FIELD_NUMBER: _ClassVar[int]
    QDOT_FIELD_NUMBER: _ClassVar[int]
    QDOT_ROWS_FIELD_NUMBER: _ClassVar[int]
    LIMITS_FIELD_NUMBER: _ClassVar[int]
    JOINT_NAMES_FIELD_NUMBER: _ClassVar[int]
    FILL_FROM_FIELD_NUMBER: _ClassVar[int]
    REFERENCE_FRAME_FIELD_NUMBER: _ClassVar[int]
    robot: str
    q: _containers.RepeatedScalarFieldContainer[float]
    batch_size: int
    frame: str
    reference: Reference
    rows: _containers.RepeatedScalarFieldContainer[str]
    point: _containers.RepeatedScalarFieldContainer[float]
    qdot: _containers.RepeatedScalarFieldContainer[float]
    qdot_rows: int
    limits: LimitsMode
    joint_names: _containers.RepeatedScalarFieldContainer[str]
    fill_from: str
    reference_frame: str
    def __init__(self, robot: _Optional[str] = ..., q: _Optional[_Iterable[float]] = ..., batch_size: _Optional[int] = ..., frame: _Optional[str] = ..., reference: _Optional[_Union[Reference, str]] = ..., rows: _Optional[_Iterable[str]] = ..., point: _Optional[_Iterable[float]] = ..., qdot: _Optional[_Iterable[float]] = ..., qdot_rows: _Optional[int] = ..., limits: _Optional[_Union[LimitsMode, str]] = ..., joint_names: _Optional[_Iterable[str]] = ..., fill_from: _Optional[str] = ..., reference_frame: _Optional[str] = ...) -> None: ...

class JacobianDerivativeResponse(_message.Message):
    __slots__ = ("robot", "robot_id", "batch_size", "batched", "dof", "jacobian_derivative", "out_of_limits", "out_of_limits_total")
    ROBOT_FIELD_NUMBER: _ClassVar[int]
    ROBOT_ID_FIELD_NUMBER: _ClassVar[int]
    BATCH_SIZE_FIELD_NUMBER: _ClassVar[int]
    BATCHED_FIELD_NUMBER: _ClassVar[int]
    DOF_FIELD_NUMBER: _ClassVar[int]
    JACOBIAN_DERIVATIVE_FIELD_NUMBER: _ClassVar[int]
    OUT_OF_LIMITS_FIELD_NUMBER: _ClassVar[int]
    OUT_OF_LIMITS_TOTAL_FIELD_NUMBER: _ClassVar[int]
    robot: str
    robot_id: str
    batch_size: int
    batched: bool
    dof: int
    jacobian_derivative: JacobianDerivativeResult
    out_of_limits: _containers.RepeatedCompositeFieldContainer[LimitViolation]
    out_of_limits_total: int
    def __init__(self, robot: _Optional[str] = ..., robot_id: _Optional[str] = ..., batch_size: _Optional[int] = ..., batched: _Optional[bool] = ..., dof: _Optional[int] = ..., jacobian_derivative: _Optional[_Union[JacobianDerivativeResult, _Mapping]] = ..., out_of_limits: _Optional[_Iterable[_Union[LimitViolation, _Mapping]]] = ..., out_of_limits_total: _Optional[int] = ...) -> None: ...

class ComputeRequest(_message.Message):
    __slots__ = ("robot", "q", "batch_size", "fk", "jacobian", "inverse_velocity", "singularity", "static_torque", "frame_velocity", "jacobian_derivative", "limits", "joint_names", "fill_from")
    ROBOT_FIELD_NUMBER: _ClassVar[int]
    Q_FIELD_NUMBER: _ClassVar[int]
    BATCH_SIZE_FIELD_NUMBER: _ClassVar[int]
    FK_FIELD_NUMBER: _ClassVar[int]
    JACOBIAN_FIELD_NUMBER: _ClassVar[int]
    INVERSE_VELOCITY_FIELD_NUMBER: _ClassVar[int]
    SINGULARITY_FIELD_NUMBER: _ClassVar[int]
    STATIC_TORQUE_FIELD_NUMBER: _ClassVar[int]
    FRAME_VELOCITY_FIELD_NUMBER: _ClassVar[int]
    JACOBIAN_DERIVATIVE_FIELD_NUMBER: _ClassVar[int]
    LIMITS_FIELD_NUMBER: _ClassVar[int]
    JOINT_NAMES_FIELD_NUMBER: _ClassVar[int]
    FILL_FROM_FIELD_NUMBER: _ClassVar[int]
    robot: str
    q: _containers.RepeatedScalarFieldContainer[float]
    batch_size: int
    fk: FkOptions
    jacobian: JacobianOptions
    inverse_velocity: InverseVelocityOptions
    singularity: SingularityOptions
    static_torque: StaticTorqueOptions
    frame_velocity: FrameVelocityOptions
    jacobian_derivative: JacobianDerivativeOptions
    limits: LimitsMode
    joint_names: _containers.RepeatedScalarFieldContainer[str]
    fill_from: str
    def __init__(self, robot: _Optional[str] = ..., q: _Optional[_Iterable[float]] = ..., batch_size: _Optional[int] = ..., fk: _Optional[_Union[FkOptions, _Mapping]] = ..., jacobian: _Optional[_Union[JacobianOptions, _Mapping]] = ..., inverse_velocity: _Optional[_Union[InverseVelocityOptions, _Mapping]] = ..., singularity: _Optional[_Union[SingularityOptions, _Mapping]] = ..., static_torque: _Optional[_Union[StaticTorqueOptions, _Mapping]] = ..., frame_velocity: _Optional[_Union[FrameVelocityOptions, _Mapping]] = ..., jacobian_derivative: _Optional[_Union[JacobianDerivativeOptions, _Mapping]] = ..., limits: _Optional[_Union[LimitsMode, str]] = ..., joint_names: _Optional[_Iterable[str]] = ..., fill_from: _Optional[str] = ...) -> None: ...

class ComputeResponse(_message.Message):
    __slots__ = ("robot", "robot_id", "batch_size", "batched", "dof", "fk", "jacobian", "inverse_velocity", "singularity", "static_torque", "frame_velocity", "jacobian_derivative", "out_of_limits", "out_of_limits_total")
    ROBOT_FIELD_NUMBER: _ClassVar[int]
    ROBOT_ID_FIELD_NUMBER: _ClassVar[int]
    BATCH_SIZE_FIELD_NUMBER: _ClassVar[int]
    BATCHED_FIELD_NUMBER: _ClassVar[int]
    DOF_FIELD_NUMBER: _ClassVar[int]
    FK_FIELD_NUMBER: _ClassVar[int]
    JACOBIAN_FIELD_NUMBER: _ClassVar[int]
    INVERSE_VELOCITY_FIELD_NUMBER: _ClassVar[int]
    SINGULARITY_FIELD_NUMBER: _ClassVar[int]
    STATIC_TORQUE_FIELD_NUMBER: _ClassVar[int]
    FRAME_VELOCITY_FIELD_NUMBER: _ClassVar[int]
    JACOBIAN_DERIVATIVE_FIELD_NUMBER: _ClassVar[int]
    OUT_OF_LIMITS_FIELD_NUMBER: _ClassVar[int]
    OUT_OF_LIMITS_TOTAL_FIELD_NUMBER: _ClassVar[int]
    robot: str
    robot_id: str
    batch_size: int
    batched: bool
    dof: int
    fk: FkResult
    jacobian: JacobianResult
    inverse_velocity: InverseVelocityResult
    singularity: SingularityResult
    static_torque: StaticTorqueResult
    frame_velocity: FrameVelocityResult
    jacobian_derivative: JacobianDerivativeResult
    out_of_limits: _containers.RepeatedCompositeFieldContainer[LimitViolation]
    out_of_limits_total: int
    def __init__(self, robot: _Optional[str] = ..., robot_id: _Optional[str] = ..., batch_size: _Optional[int] = ..., batched: _Optional[bool] = ..., dof: _Optional[int] = ..., fk: _Optional[_Union[FkResult, _Mapping]] = ..., jacobian: _Optional[_Union[JacobianResult, _Mapping]] = ..., inverse_velocity: _Optional[_Union[InverseVelocityResult, _Mapping]] = ..., singularity: _Optional[_Union[SingularityResult, _Mapping]] = ..., static_torque: _Optional[_Union[StaticTorqueResult, _Mapping]] = ..., frame_velocity: _Optional[_Union[FrameVelocityResult, _Mapping]] = ..., jacobian_derivative: _Optional[_Union[JacobianDerivativeResult, _Mapping]] = ..., out_of_limits: _Optional[_Iterable[_Union[LimitViolation, _Mapping]]] = ..., out_of_limits_total: _Optional[int] = ...) -> None: ...

class StreamSettings(_message.Message):
    __slots__ = ("robot", "fk", "jacobian", "inverse_velocity", "singularity", "static_torque", "frame_velocity", "jacobian_derivative", "ik", "limits", "joint_names", "fill_from")
    ROBOT_FIELD_NUMBER: _ClassVar[int]
    FK_FIELD_NUMBER: _ClassVar[int]
    JACOBIAN_FIELD_NUMBER: _ClassVar[int]
    INVERSE_VELOCITY_FIELD_NUMBER: _ClassVar[int]
    SINGULARITY_FIELD_NUMBER: _ClassVar[int]
    STATIC_TORQUE_FIELD_NUMBER: _ClassVar[int]
    FRAME_VELOCITY_FIELD_NUMBER: _ClassVar[int]
    JACOBIAN_DERIVATIVE_FIELD_NUMBER: _ClassVar[int]
    IK_FIELD_NUMBER: _ClassVar[int]
    LIMITS_FIELD_NUMBER: _ClassVar[int]
    JOINT_NAMES_FIELD_NUMBER: _ClassVar[int]
    FILL_FROM_FIELD_NUMBER: _ClassVar[int]
    robot: str
    fk: FkOptions
    jacobian: JacobianOptions
    inverse_velocity: InverseVelocityOptions
    singularity: SingularityOptions
    static_torque: StaticTorqueOptions
    frame_velocity: FrameVelocityOptions
    jacobian_derivative: JacobianDerivativeOptions
    ik: IkOptions
    limits: LimitsMode
    joint_names: _containers.RepeatedScalarFieldContainer[str]
    fill_from: str
    def __init__(self, robot: _Optional[str] = ..., fk: _Optional[_Union[FkOptions, _Mapping]] = ..., jacobian: _Optional[_Union[JacobianOptions, _Mapping]] = ..., inverse_velocity: _Optional[_Union[InverseVelocityOptions, _Mapping]] = ..., singularity: _Optional[_Union[SingularityOptions, _Mapping]] = ..., static_torque: _Optional[_Union[StaticTorqueOptions, _Mapping]] = ..., frame_velocity: _Optional[_Union[FrameVelocityOptions, _Mapping]] = ..., jacobian_derivative: _Optional[_Union[JacobianDerivativeOptions, _Mapping]] = ..., ik: _Optional[_Union[IkOptions, _Mapping]] = ..., limits: _Optional[_Union[LimitsMode, str]] = ..., joint_names: _Optional[_Iterable[str]] = ..., fill_from: _Optional[str] = ...) -> None: ...

class StreamRequest(_message.Message):
    __slots__ = ("settings", "q", "batch_size", "twist", "twist_rows", "nullspace", "nullspace_rows", "wrench", "wrench_rows", "sequence", "targets", "qdot", "qdot_rows")
    SETTINGS_FIELD_NUMBER: _ClassVar[int]
    Q_FIELD_NUMBER: _ClassVar[int]
    BATCH_SIZE_FIELD_NUMBER: _ClassVar[int]
    TWIST_FIELD_NUMBER: _ClassVar[int]
    TWIST_ROWS_FIELD_NUMBER: _ClassVar[int]
    NULLSPACE_FIELD_NUMBER: _ClassVar[int]
    NULLSPACE_ROWS_FIELD_NUMBER: _ClassVar[int]
    WRENCH_FIELD_NUMBER: _ClassVar[int]
    WRENCH_ROWS_FIELD_NUMBER: _ClassVar[int]
    SEQUENCE_FIELD_NUMBER: _ClassVar[int]
    TARGETS_FIELD_NUMBER: _ClassVar[int]
    QDOT_FIELD_NUMBER: _ClassVar[int]
    QDOT_ROWS_FIELD_NUMBER: _ClassVar[int]
    settings: StreamSettings
    q: _containers.RepeatedScalarFieldContainer[float]
    batch_size: int
    twist: _containers.RepeatedScalarFieldContainer[float]
    twist_rows: int
    nullspace: _containers.RepeatedScalarFieldContainer[float]
    nullspace_rows: int
    wrench: _containers.RepeatedScalarFieldContainer[float]
    wrench_rows: int
    sequence: int
    targets: _containers.RepeatedScalarFieldContainer[float]
    qdot: _containers.RepeatedScalarFieldContainer[float]
    qdot_rows: int
    def __init__(self, settings: _Optional[_Union[StreamSettings, _Mapping]] = ..., q: _Optional[_Iterable[float]] = ..., batch_size: _Optional[int] = ..., twist: _Optional[_Iterable[float]] = ..., twist_rows: _Optional[int] = ..., nullspace: _Optional[_Iterable[float]] = ..., nullspace_rows: _Optional[int] = ..., wrench: _Optional[_Iterable[float]] = ..., wrench_rows: _Optional[int] = ..., sequence: _Optional[int] = ..., targets: _Optional[_Iterable[float]] = ..., qdot: _Optional[_Iterable[float]] = ..., qdot_rows: _Optional[int] = ...) -> None: ...

class StreamResponse(_message.Message):
    __slots__ = ("sequence", "result", "ik")
    SEQUENCE_FIELD_NUMBER: _ClassVar[int]
    RESULT_FIELD_NUMBER: _ClassVar[int]
    IK_FIELD_NUMBER: _ClassVar[int]
    sequence: int
    result: ComputeResponse
    ik: InverseKinematicsResponse
    def __init__(self, sequence: _Optional[int] = ..., result: _Optional[_Union[ComputeResponse, _Mapping]] = ..., ik: _Optional[_Union[InverseKinematicsResponse, _Mapping]] = ...) -> None: ...

class LimitViolation(_message.Message):
    __slots__ = ("configuration", "joint", "value", "lower", "upper")
    CONFIGURATION_FIELD_NUMBER: _ClassVar[int]
    JOINT_FIELD_NUMBER: _ClassVar[int]
    VALUE_FIELD_NUMBER: _ClassVar[int]
    LOWER_FIELD_NUMBER: _ClassVar[int]
    UPPER_FIELD_NUMBER: _ClassVar[int]
    configuration: int
    joint: str
    value: float
    lower: float
    upper: float
    def __init__(self, configuration: _Optional[int] = ..., joint: _Optional[str] = ..., value: _Optional[float] = ..., lower: _Optional[float] = ..., upper: _Optional[float] = ...) -> None: ...

class InverseKinematicsRequest(_message.Message):
    __slots__ = ("robot", "targets", "batch_size", "format", "frame", "frames", "rows", "position_tolerance", "orientation_tolerance", "seeds", "seeds_rows", "max_iterations", "max_attempts", "rng_seed", "solutions", "select", "trajectory", "max_step", "seed_joint_names", "seed_fill_from", "group", "base")
    ROBOT_FIELD_NUMBER: _ClassVar[int]
    TARGETS_FIELD_NUMBER: _ClassVar[int]
    BATCH_SIZE_FIELD_NUMBER: _ClassVar[int]
    FORMAT_FIELD_NUMBER: _ClassVar[int]
    FRAME_FIELD_NUMBER: _ClassVar[int]
    FRAMES_FIELD_NUMBER: _ClassVar[int]
    ROWS_FIELD_NUMBER: _ClassVar[int]
    POSITION_TOLERANCE_FIELD_NUMBER: _ClassVar[int]
    ORIENTATION_TOLERANCE_FIELD_NUMBER: _ClassVar[int]
    SEEDS_FIELD_NUMBER: _ClassVar[int]
    SEEDS_ROWS_FIELD_NUMBER: _ClassVar[int]
    MAX_ITERATIONS_FIELD_NUMBER: _ClassVar[int]
    MAX_ATTEMPTS_FIELD_NUMBER: _ClassVar[int]
    RNG_SEED_FIELD_NUMBER: _ClassVar[int]
    SOLUTIONS_FIELD_NUMBER: _ClassVar[int]
    SELECT_FIELD_NUMBER: _ClassVar[int]
    TRAJECTORY_FIELD_NUMBER: _ClassVar[int]
    MAX_STEP_FIELD_NUMBER: _ClassVar[int]
    SEED_JOINT_NAMES_FIELD_NUMBER: _ClassVar[int]
    SEED_FILL_FROM_FIELD_NUMBER: _ClassVar[int]
    GROUP_FIELD_NUMBER: _ClassVar[int]
    BASE_FIELD_NUMBER: _ClassVar[int]
    robot: str
    targets: _containers.RepeatedScalarFieldContainer[float]
    batch_size: int
    format: PoseFormat
    frame: str
    frames: _containers.RepeatedScalarFieldContainer[str]
    rows: _containers.RepeatedScalarFieldContainer[str]
    position_tolerance: float
    orientation_tolerance: float
    seeds: _containers.RepeatedScalarFieldContainer[float]
    seeds_rows: int
    max_iterations: int
    max_attempts: int
    rng_seed: int
    solutions: int
    select: IkSelect
    trajectory: bool
    max_step: float
    seed_joint_names: _containers.RepeatedScalarFieldContainer[str]
    seed_fill_from: str
    group: str
    base: str
    def __init__(self, robot: _Optional[str] = ..., targets: _Optional[_Iterable[float]] = ..., batch_size: _Optional[int] = ..., format: _Optional[_Union[PoseFormat, str]] = ..., frame: _Optional[str] = ..., frames: _Optional[_Iterable[str]] = ..., rows: _Optional[_Iterable[str]] = ..., position_tolerance: _Optional[float] = ..., orientation_tolerance: _Optional[float] = ..., seeds: _Optional[_Iterable[float]] = ..., seeds_rows: _Optional[int] = ..., max_iterations: _Optional[int] = ..., max_attempts: _Optional[int] = ..., rng_seed: _Optional[int] = ..., solutions: _Optional[int] = ..., select: _Optional[_Union[IkSelect, str]] = ..., trajectory: _Optional[bool] = ..., max_step: _Optional[float] = ..., seed_joint_names: _Optional[_Iterable[str]] = ..., seed_fill_from: _Optional[str] = ..., group: _Optional[str] = ..., base: _Optional[str] = ...) -> None: ...

class IkOptions(_message.Message):
    __slots__ = ("format", "frame", "frames", "rows", "position_tolerance", "orientation_tolerance", "max_iterations", "max_attempts", "rng_seed", "solutions", "select", "trajectory", "max_step", "group", "base")
    FORMAT_FIELD_NUMBER: _ClassVar[int]
    FRAME_FIELD_NUMBER: _ClassVar[int]
    FRAMES_FIELD_NUMBER: _ClassVar[int]
    ROWS_FIELD_NUMBER: _ClassVar[int]
    POSITION_TOLERANCE_FIELD_NUMBER: _ClassVar[int]
    ORIENTATION_TOLERANCE_FIELD_NUMBER: _ClassVar[int]
    MAX_ITERATIONS_FIELD_NUMBER: _ClassVar[int]
    MAX_ATTEMPTS_FIELD_NUMBER: _ClassVar[int]
    RNG_SEED_FIELD_NUMBER: _ClassVar[int]
    SOLUTIONS_FIELD_NUMBER: _ClassVar[int]
    SELECT_FIELD_NUMBER: _ClassVar[int]
    TRAJECTORY_FIELD_NUMBER: _ClassVar[int]
    MAX_STEP_FIELD_NUMBER: _ClassVar[int]
    GROUP_FIELD_NUMBER: _ClassVar[int]
    BASE_FIELD_NUMBER: _ClassVar[int]
    format: PoseFormat
    frame: str
    frames: _containers.RepeatedScalarFieldContainer[str]
    rows: _containers.RepeatedScalarFieldContainer[str]
    position_tolerance: float
    orientation_tolerance: float
    max_iterations: int
    max_attempts: int
    rng_seed: int
    solutions: int
    select: IkSelect
    trajectory: bool
    max_step: float
    group: str
    base: str
    def __init__(self, format: _Optional[_Union[PoseFormat, str]] = ..., frame: _Optional[str] = ..., frames: _Optional[_Iterable[str]] = ..., rows: _Optional[_Iterable[str]] = ..., position_tolerance: _Optional[float] = ..., orientation_tolerance: _Optional[float] = ..., max_iterations: _Optional[int] = ..., max_attempts: _Optional[int] = ..., rng_seed: _Optional[int] = ..., solutions: _Optional[int] = ..., select: _Optional[_Union[IkSelect, str]] = ..., trajectory: _Optional[bool] = ..., max_step: _Optional[float] = ..., group: _Optional[str] = ..., base: _Optional[str] = ...) -> None: ...

class IkSolution(_message.Message):
    __slots__ = ("q", "position_error", "orientation_error")
    Q_FIELD_NUMBER: _ClassVar[int]
    POSITION_ERROR_FIELD_NUMBER: _ClassVar[int]
    ORIENTATION_ERROR_FIELD_NUMBER: _ClassVar[int]
    q: _containers.RepeatedScalarFieldContainer[float]
    position_error: float
    orientation_error: float
    def __init__(self, q: _Optional[_Iterable[float]] = ..., position_error: _Optional[float] = ..., orientation_error: _Optional[float] = ...) -> None: ...

class IkTargetResult(_message.Message):
    __slots__ = ("q", "converged", "position_error", "orientation_error", "iterations", "attempts", "solutions")
    Q_FIELD_NUMBER: _ClassVar[int]
    CONVERGED_FIELD_NUMBER: _ClassVar[int]
    POSITION_ERROR_FIELD_NUMBER: _ClassVar[int]
    ORIENTATION_ERROR_FIELD_NUMBER: _ClassVar[int]
    ITERATIONS_FIELD_NUMBER: _ClassVar[int]
    ATTEMPTS_FIELD_NUMBER: _ClassVar[int]
    SOLUTIONS_FIELD_NUMBER: _ClassVar[int]
    q: _containers.RepeatedScalarFieldContainer[float]
    converged: bool
    position_error: float
    orientation_error: float
    iterations: int
    attempts: int
    solutions: _containers.RepeatedCompositeFieldContainer[IkSolution]
    def __init__(self, q: _Optional[_Iterable[float]] = ..., converged: _Optional[bool] = ..., position_error: _Optional[float] = ..., orientation_error: _Optional[float] = ..., iterations: _Optional[int] = ..., attempts: _Optional[int] = ..., solutions: _Optional[_Iterable[_Union[IkSolution, _Mapping]]] = ...) -> None: ...

class InverseKinematicsResponse(_message.Message):
    __slots__ = ("robot", "robot_id", "batch_size", "batched", "dof", "frames", "rows", "position_tolerance", "orientation_tolerance", "targets", "joint_names", "group")
    ROBOT_FIELD_NUMBER: _ClassVar[int]
    ROBOT_ID_FIELD_NUMBER: _ClassVar[int]
    BATCH_SIZE_FIELD_NUMBER: _ClassVar[int]
    BATCHED_FIELD_NUMBER: _ClassVar[int]
    DOF_FIELD_NUMBER: _ClassVar[int]
    FRAMES_FIELD_NUMBER: _ClassVar[int]
    ROWS_FIELD_NUMBER: _ClassVar[int]
    POSITION_TOLERANCE_FIELD_NUMBER: _ClassVar[int]
    ORIENTATION_TOLERANCE_FIELD_NUMBER: _ClassVar[int]
    TARGETS_FIELD_NUMBER: _ClassVar[int]
    JOINT_NAMES_FIELD_NUMBER: _ClassVar[int]
    GROUP_FIELD_NUMBER: _ClassVar[int]
    robot: str
    robot_id: str
    batch_size: int
    batched: bool
    dof: int
    frames: _containers.RepeatedScalarFieldContainer[str]
    rows: _containers.RepeatedScalarFieldContainer[str]
    position_tolerance: float
    orientation_tolerance: float
    targets: _containers.RepeatedCompositeFieldContainer[IkTargetResult]
    joint_names: _containers.RepeatedScalarFieldContainer[str]
    group: str
    def __init__(self, robot: _Optional[str] = ..., robot_id: _Optional[str] = ..., batch_size: _Optional[int] = ..., batched: _Optional[bool] = ..., dof: _Optional[int] = ..., frames: _Optional[_Iterable[str]] = ..., rows: _Optional[_Iterable[str]] = ..., position_tolerance: _Optional[float] = ..., orientation_tolerance: _Optional[float] = ..., targets: _Optional[_Iterable[_Union[IkTargetResult, _Mapping]]] = ..., joint_names: _Optional[_Iterable[str]] = ..., group: _Optional[str] = ...) -> None: ...
