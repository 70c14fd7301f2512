"""One exception hierarchy for both transports.

Every error the server answers is raised as a subclass of :class:`KinserveError`
carrying the server's message (which names the field and index, e.g.
``q[0][2]: value NaN is not a finite number``). The subclass depends on the kind of
error, not on the transport: an unknown robot is :class:`NotFound` over HTTP (404)
and over gRPC (``NOT_FOUND``).
"""

from __future__ import annotations

from typing import Dict, Optional, Type

__all__ = [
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
]


class KinserveError(Exception):
    """An error answered by kinserve (or a failure to reach it).

    Attributes:
        code: the server's stable error code: over HTTP the ``error.code`` of the body
            (``"unknown_robot"``, ``"size_mismatch"``, ...), over gRPC the status code
            name (``"NOT_FOUND"``, ...); ``"client"`` for errors raised before sending,
            ``"transport"`` when the server could not be reached.
        message: the server's message.
        status: the HTTP status (``None`` over gRPC or before sending).
        grpc_code: the gRPC status code name (``None`` over HTTP).
        retry_after: seconds to wait before retrying, when the server said so.
    """

    def __init__(
        self,
        message: str,
        *,
        code: str,
        status: Optional[int] = None,
        grpc_code: Optional[str] = None,
        retry_after: Optional[float] = None,
    ) -> None:
        super().__init__(message)
        self.message = message
        self.code = code
        self.status = status
        self.grpc_code = grpc_code
        self.retry_after = retry_after

    def __str__(self) -> str:
        if self.status is not None:
            return f"{self.message} [HTTP {self.status} {self.code}]"
        return f"{self.message} [{self.code}]"

    def __repr__(self) -> str:
        return (
            f"{type(self).__name__}(message={self.message!r}, code={self.code!r}, "
            f"status={self.status!r}, grpc_code={self.grpc_code!r})"
        )


class InvalidArgument(KinserveError):
    """Malformed input: wrong length, non-finite number, bad name, malformed model (400 /
    INVALID_ARGUMENT)."""


class NotFound(KinserveError):
    """Unknown robot, robot id or frame (404 / NOT_FOUND)."""


class AlreadyExists(KinserveError):
    """Different content uploaded under an existing name without ``replace`` (409 /
    ALREADY_EXISTS)."""


class FailedPrecondition(KinserveError):
    """Deleting or replacing a bundled robot (409 / FAILED_PRECONDITION)."""


class LimitExceeded(KinserveError):
    """A configured limit exceeded: batch size, model or body size (413 / OUT_OF_RANGE)."""


class ResourceExhausted(KinserveError):
    """The server is overloaded or its model cache is full (503 ``overloaded`` or 422 /
    RESOURCE_EXHAUSTED); retry with backoff."""


class Unavailable(KinserveError):
    """The server is shutting down or cannot be reached, or its model store could not
    record an upload or deletion (503 / UNAVAILABLE)."""


class DeadlineExceeded(KinserveError):
    """The request timeout or the call's deadline passed (504 / DEADLINE_EXCEEDED)."""


class Unauthenticated(KinserveError):
    """Missing or wrong admin token (401 / UNAUTHENTICATED)."""


class Internal(KinserveError):
    """A numerical routine failed on the server (500 / INTERNAL): a bug."""


# The server's HTTP error codes (src/api/http.rs `status_of`), most precise first.
_BY_HTTP_CODE: Dict[str, Type[KinserveError]] = {
    "invalid_urdf": InvalidArgument,
    "invalid_mjcf": InvalidArgument,
    "invalid_srdf": InvalidArgument,
    "invalid_dh": InvalidArgument,
    "invalid_model": InvalidArgument,
    "unsupported_joint": InvalidArgument,
    "size_mismatch": InvalidArgument,
    "non_finite": InvalidArgument,
    "invalid_argument": InvalidArgument,
    "frame_required": InvalidArgument,
    "invalid_json": InvalidArgument,
    "unsupported_media_type": InvalidArgument,
    "unknown_frame": NotFound,
    "unknown_robot": NotFound,
    "unknown_robot_id": NotFound,
    "not_found": NotFound,
    "already_exists": AlreadyExists,
    "failed_precondition": FailedPrecondition,
    "limit_exceeded": LimitExceeded,
    "cache_full": ResourceExhausted,
    "overloaded": ResourceExhausted,
    "unavailable": Unavailable,
    "store_unavailable": Unavailable,
    "deadline_exceeded": DeadlineExceeded,
    "unauthenticated": Unauthenticated,
    "numerical": Internal,
    "internal": Internal,
}

_BY_HTTP_STATUS: Dict[int, Type[KinserveError]] = {
    400: InvalidArgument,
    401: Unauthenticated,
    404: NotFound,
    405: InvalidArgument,
    409: AlreadyExists,
    413: LimitExceeded,
    415: InvalidArgument,
    422: ResourceExhausted,
    503: Unavailable,
    504: DeadlineExceeded,
}

_BY_GRPC_CODE: Dict[str, Type[KinserveError]] = {
    "INVALID_ARGUMENT": InvalidArgument,
    "NOT_FOUND": NotFound,
    "ALREADY_EXISTS": AlreadyExists,
    "FAILED_PRECONDITION": FailedPrecondition,
    "OUT_OF_RANGE": LimitExceeded,
    "RESOURCE_EXHAUSTED": ResourceExhausted,
    "UNAVAILABLE": Unavailable,
    "DEADLINE_EXCEEDED": DeadlineExceeded,
    "CANCELLED": DeadlineExceeded,
    "UNAUTHENTICATED": Unauthenticated,
    "INTERNAL": Internal,
}


def from_http(status: int, code: Optional[str], message: str, retry_after: Optional[float] = None) -> KinserveError:
    """The exception for an HTTP error answer ``{"error": {"code", "message"}}``."""
    cls = (_BY_HTTP_CODE.get(code) if code else None) or _BY_HTTP_STATUS.get(status)
    if cls is None:
        cls = Internal if status >= 500 else KinserveError
    return cls(message, code=code or f"http_{status}", status=status, retry_after=retry_after)


def from_grpc(code_name: str, message: str) -> KinserveError:
    """The exception for a gRPC status (``code_name`` as ``grpc.StatusCode.X.name``)."""
    cls = _BY_GRPC_CODE.get(code_name, KinserveError)
    return cls(message, code=code_name, grpc_code=code_name)
