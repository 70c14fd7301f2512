//! The two transports over [`crate::service`]: HTTP/JSON (axum) and gRPC (tonic).

pub mod errors;
pub mod grpc;
pub mod grpc_bulk;
pub mod http;
pub mod json;
pub mod linger;
pub mod oversize;
pub mod small_frames;
pub mod wire;
