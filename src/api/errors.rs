//! The one table of error codes: each stable code with its HTTP status, its gRPC
//! code and what it means, declared once in `error_codes!`. The HTTP answers
//! (`{"error": {"code", "message"}}`), the gRPC statuses, the metrics labels and the
//! OpenAPI document all take their codes from here, and [`code_of`] is the one
//! mapping of a service [`Error`] to its code (an exhaustive match: a new variant
//! cannot ship unmapped).
//!
//! Some codes belong to a transport only (a body that is not JSON, an unknown path):
//! they are in the table too, so that the document lists every code the server
//! sends.

use std::borrow::Cow;

use axum::http::StatusCode;
use serde::{Serialize, Serializer};
use tonic::Code;
use utoipa::openapi::RefOr;
use utoipa::openapi::schema::{ObjectBuilder, Schema, Type};
use utoipa::{PartialSchema, ToSchema};

use crate::error::Error;

macro_rules! error_codes {
    ($( $variant:ident = $name:literal, $http:ident, $grpc:ident, $doc:literal; )*) => {
        /// A stable error code: the `error.code` of an HTTP error answer and the
        /// `status` label of the metrics.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        pub enum ErrorCode {
            $(
                #[doc = $doc]
                $variant,
            )*
        }

        impl ErrorCode {
            /// Every code, in the table's order.
            pub const ALL: &'static [ErrorCode] = &[$(ErrorCode::$variant),*];

            /// The code as sent (`snake_case`).
            pub const fn name(self) -> &'static str {
                match self { $(ErrorCode::$variant => $name,)* }
            }

            /// The HTTP status of an answer with this code.
            pub const fn http_status(self) -> StatusCode {
                match self { $(ErrorCode::$variant => StatusCode::$http,)* }
            }

            /// The gRPC code of a status with this code.
            pub const fn grpc_code(self) -> Code {
                match self { $(ErrorCode::$variant => Code::$grpc,)* }
            }

            /// What the code means (one line, for the documentation).
            pub const fn doc(self) -> &'static str {
                match self { $(ErrorCode::$variant => $doc,)* }
            }
        }
    };
}

error_codes! {
    InvalidJson = "invalid_json", BAD_REQUEST, InvalidArgument,
        "the body is not JSON of the documented shape (wrong type, missing or unknown property)";
    InvalidProtobuf = "invalid_protobuf", BAD_REQUEST, InvalidArgument,
        "the body is not a protobuf message of the operation's request type (`content-type: application/x-protobuf`)";
    UnsupportedMediaType = "unsupported_media_type", UNSUPPORTED_MEDIA_TYPE, InvalidArgument,
        "the request lacks `content-type: application/json` (or `application/x-protobuf` where accepted)";
    InvalidArgument = "invalid_argument", BAD_REQUEST, InvalidArgument,
        "a value is out of range or inconsistent (e.g. `frame` and `frames` both, an unknown row name, a repeated frame, an empty batch, a bad robot name)";
    SizeMismatch = "size_mismatch", BAD_REQUEST, InvalidArgument,
        "an array has the wrong length (`q` rows not n, `twist` not m, `wrench` not 6, `point` not 3, or a per-configuration input with neither 1 nor B rows)";
    NonFinite = "non_finite", BAD_REQUEST, InvalidArgument,
        "a number is NaN or infinite";
    FrameRequired = "frame_required", BAD_REQUEST, InvalidArgument,
        "the frame was omitted on a model with several tips (the message lists them)";
    UnknownRobot = "unknown_robot", NOT_FOUND, NotFound,
        "no cached robot has that name";
    UnknownRobotId = "unknown_robot_id", NOT_FOUND, NotFound,
        "no cached robot has that content id (`sha256:…`, named in the message): it was replaced, deleted or uploaded to another server, so upload it again or name the robot";
    UnknownFrame = "unknown_frame", NOT_FOUND, NotFound,
        "the robot has no frame of that name";
    InvalidUrdf = "invalid_urdf", BAD_REQUEST, InvalidArgument,
        "the URDF document does not parse or is inconsistent";
    InvalidMjcf = "invalid_mjcf", BAD_REQUEST, InvalidArgument,
        "the MJCF document does not parse, is inconsistent or uses what is not supported (`<include>`, `ball` / `free` joints)";
    InvalidSrdf = "invalid_srdf", BAD_REQUEST, InvalidArgument,
        "the SRDF beside a model does not parse or names groups, joints or links the model does not have";
    InvalidDh = "invalid_dh", BAD_REQUEST, InvalidArgument,
        "the DH table does not parse or is inconsistent";
    InvalidModel = "invalid_model", BAD_REQUEST, InvalidArgument,
        "the model is not a usable kinematic tree";
    UnsupportedJoint = "unsupported_joint", BAD_REQUEST, InvalidArgument,
        "a joint type is not supported (`floating`, `planar`)";
    AlreadyExists = "already_exists", CONFLICT, AlreadyExists,
        "a model with different content is cached under that name (send `replace: true`)";
    FailedPrecondition = "failed_precondition", CONFLICT, FailedPrecondition,
        "the robot is bundled: it cannot be replaced or deleted";
    LimitExceeded = "limit_exceeded", PAYLOAD_TOO_LARGE, OutOfRange,
        "past a limit: the body (`--max-body-bytes`), configurations per request (`--max-batch`) or the model document (`--max-model-bytes`)";
    CacheFull = "cache_full", UNPROCESSABLE_ENTITY, ResourceExhausted,
        "the model cache holds `--max-models` models already (bundled ones included); delete one first";
    Unauthenticated = "unauthenticated", UNAUTHORIZED, Unauthenticated,
        "the server has an admin token and `Authorization: Bearer <token>` is missing or wrong";
    Overloaded = "overloaded", SERVICE_UNAVAILABLE, ResourceExhausted,
        "`--max-in-flight` compute requests are running; retry after `Retry-After` seconds";
    Unavailable = "unavailable", SERVICE_UNAVAILABLE, Unavailable,
        "the server is shutting down; retry elsewhere or later";
    StoreUnavailable = "store_unavailable", SERVICE_UNAVAILABLE, Unavailable,
        "the model store (`--model-store`) could not record the upload, replacement or deletion (a full disk, an I/O error), so nothing was changed: retry later";
    DeadlineExceeded = "deadline_exceeded", GATEWAY_TIMEOUT, DeadlineExceeded,
        "computing took longer than `--request-timeout-ms` (or the client's gRPC deadline)";
    Numerical = "numerical", INTERNAL_SERVER_ERROR, Internal,
        "a numerical method failed";
    Internal = "internal", INTERNAL_SERVER_ERROR, Internal,
        "an internal error (a bug; the server keeps serving)";
    NotFound = "not_found", NOT_FOUND, Unimplemented,
        "no such endpoint";
    MethodNotAllowed = "method_not_allowed", METHOD_NOT_ALLOWED, Unimplemented,
        "the path exists, but not with this method (the `Allow` header lists the methods)";
}

impl Serialize for ErrorCode {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl PartialSchema for ErrorCode {
    fn schema() -> RefOr<Schema> {
        RefOr::T(
            ObjectBuilder::new()
                .schema_type(Type::String)
                .enum_values(Some(ErrorCode::ALL.iter().map(|c| c.name())))
                .description(Some(
                    "A stable error code; each response lists the codes it can carry, with \
                     their meaning",
                ))
                .into(),
        )
    }
}

impl ToSchema for ErrorCode {
    fn name() -> Cow<'static, str> {
        Cow::Borrowed("ErrorCode")
    }
}

/// The code of a service error: the one mapping.
pub const fn code_of(e: &Error) -> ErrorCode {
    match e {
        Error::InvalidUrdf { .. } => ErrorCode::InvalidUrdf,
        Error::InvalidMjcf { .. } => ErrorCode::InvalidMjcf,
        Error::InvalidSrdf { .. } => ErrorCode::InvalidSrdf,
        Error::InvalidDh { .. } => ErrorCode::InvalidDh,
        Error::InvalidModel { .. } => ErrorCode::InvalidModel,
        Error::UnsupportedJoint { .. } => ErrorCode::UnsupportedJoint,
        Error::SizeMismatch { .. } | Error::JointCount { .. } => ErrorCode::SizeMismatch,
        Error::NonFinite { .. } => ErrorCode::NonFinite,
        Error::InvalidArgument { .. } => ErrorCode::InvalidArgument,
        Error::AmbiguousFrame { .. } => ErrorCode::FrameRequired,
        Error::UnknownFrame { .. } => ErrorCode::UnknownFrame,
        Error::UnknownRobot { .. } => ErrorCode::UnknownRobot,
        Error::UnknownRobotId { .. } => ErrorCode::UnknownRobotId,
        Error::AlreadyExists { .. } => ErrorCode::AlreadyExists,
        Error::FailedPrecondition { .. } => ErrorCode::FailedPrecondition,
        Error::LimitExceeded { .. } => ErrorCode::LimitExceeded,
        Error::CacheFull { .. } => ErrorCode::CacheFull,
        Error::Overloaded { .. } => ErrorCode::Overloaded,
        Error::Unavailable { .. } => ErrorCode::Unavailable,
        Error::StoreUnavailable { .. } => ErrorCode::StoreUnavailable,
        Error::DeadlineExceeded { .. } => ErrorCode::DeadlineExceeded,
        Error::Unauthenticated { .. } => ErrorCode::Unauthenticated,
        Error::Numerical { .. } => ErrorCode::Numerical,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashSet;

    #[test]
    fn names_are_unique_snake_case_and_serialize_as_sent() {
        let mut seen = HashSet::new();
        for &c in ErrorCode::ALL {
            assert!(seen.insert(c.name()), "{} twice", c.name());
            assert!(
                c.name()
                    .chars()
                    .all(|ch| ch.is_ascii_lowercase() || ch == '_'),
                "{}",
                c.name()
            );
            assert_eq!(
                serde_json::to_value(c).expect("serializes"),
                serde_json::json!(c.name())
            );
            assert!(!c.doc().is_empty());
            assert!(
                c.http_status().is_client_error() || c.http_status().is_server_error(),
                "{}",
                c.name()
            );
            assert_ne!(c.grpc_code(), Code::Ok, "{}", c.name());
        }
    }

    /// The statuses the API has always sent for its service errors (kept as they
    /// were when the table replaced the two hand-written matches).
    #[test]
    fn service_errors_keep_their_statuses() {
        let cases = [
            (Error::invalid("f", "m"), 400, Code::InvalidArgument),
            (
                Error::UnknownRobot {
                    name: "x".into(),
                    hint: String::new(),
                },
                404,
                Code::NotFound,
            ),
            (
                Error::LimitExceeded {
                    what: "w".into(),
                    limit: 1,
                    got: 2,
                },
                413,
                Code::OutOfRange,
            ),
            (Error::CacheFull { limit: 1 }, 422, Code::ResourceExhausted),
            (
                Error::Overloaded {
                    message: "m".into(),
                },
                503,
                Code::ResourceExhausted,
            ),
            (
                Error::DeadlineExceeded { done: 0, total: 1 },
                504,
                Code::DeadlineExceeded,
            ),
            (
                Error::AlreadyExists {
                    name: "n".into(),
                    id: "i".into(),
                },
                409,
                Code::AlreadyExists,
            ),
        ];
        for (e, http, grpc) in cases {
            let c = code_of(&e);
            assert_eq!(c.http_status().as_u16(), http, "{e}");
            assert_eq!(c.grpc_code(), grpc, "{e}");
        }
    }
}
