"""Typed Python client of kinserve: robot kinematics over HTTP/JSON or gRPC, numpy in
and out.

>>> import numpy as np, kinserve
>>> kin = kinserve.GrpcClient("127.0.0.1:50051")          # or kinserve.HttpClient("http://127.0.0.1:8080")
>>> fk = kin.fk("planar_2r", np.array([[0.3, -1.1], [0.0, 0.0]]))
>>> fk.poses.shape                                        # (B, K, 4, 4): T_base_frame
(2, 1, 4, 4)

Both clients have the same methods and return the same numbers (bit for bit); errors
are :class:`KinserveError` subclasses carrying the server's message.
"""

from .errors import (
    AlreadyExists,
    DeadlineExceeded,
    FailedPrecondition,
    Internal,
    InvalidArgument,
    KinserveError,
    LimitExceeded,
    NotFound,
    ResourceExhausted,
    Unauthenticated,
    Unavailable,
)
from .grpc_client import GrpcClient
from .http_client import HttpClient
from .types import (
    AdaptiveDamping,
    ComputeResult,
    Deleted,
    FkOptions,
    FkResult,
    FrameVelocityOptions,
    FrameVelocityResult,
    IkResult,
    IkSolution,
    InverseVelocityOptions,
    InverseVelocityResult,
    JacobianDerivativeOptions,
    JacobianDerivativeResult,
    JacobianOptions,
    JacobianResult,
    LimitViolation,
    Joint,
    Robot,
    SingularityOptions,
    SingularityResult,
    StaticTorqueOptions,
    StaticTorqueResult,
    UploadResult,
)

__version__ = "0.1.0"

__all__ = [
    "HttpClient",
    "GrpcClient",
    "KinserveError",
    "InvalidArgument",
    "NotFound",
    "AlreadyExists",
    "FailedPrecondition",
    "LimitExceeded",
    "ResourceExhausted",
    "Unavailable",
    "DeadlineExceeded",
    "Unauthenticated",
    "Internal",
    "Robot",
    "Joint",
    "UploadResult",
    "Deleted",
    "FkResult",
    "IkResult",
    "IkSolution",
    "JacobianResult",
    "LimitViolation",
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
]
