//! The client side of a unary gRPC call as plain HTTP/2, for the tests that look at
//! the bytes and DATA frames of an answer (tests/integration/grpc.rs, tests/integration/fuzz_regressions.rs;
//! included with `#[path]`). The server library frames messages
//! (`grpc_bulk::frame_message`) but carries no client; kinserve-load has its own
//! (tools/kinserve-load/src/h2_unary.rs).
#![allow(dead_code)]

use bytes::{Buf, Bytes};
use http_body_util::BodyExt;
use tonic::Status;
use tonic::body::Body;
use tonic::transport::Channel;

/// Length of the prefix of a gRPC message: a compression flag and a big-endian u32.
const PREFIX: usize = 5;

/// A unary gRPC call as plain HTTP/2 on `channel`: `framed` (from
/// `grpc_bulk::frame_message`) is the body; the answer is its DATA frames as they
/// arrived (empty ones left out), once the trailers say OK (or the error they, or a
/// trailers-only answer's headers, carry).
pub async fn call_unary(
    channel: &mut Channel,
    path: &'static str,
    framed: &Bytes,
) -> Result<Vec<Bytes>, Status> {
    use tower::Service;
    futures::future::poll_fn(|cx| channel.poll_ready(cx))
        .await
        .map_err(|e| Status::unavailable(format!("channel not ready: {e}")))?;
    let request = http::Request::builder()
        .method(http::Method::POST)
        .uri(path)
        .header(http::header::CONTENT_TYPE, "application/grpc")
        .header(http::header::TE, "trailers")
        .body(Body::new(http_body_util::Full::new(framed.clone())))
        .map_err(|e| Status::internal(format!("request: {e}")))?;
    let response = channel
        .call(request)
        .await
        .map_err(|e| Status::unavailable(format!("transport error: {e}")))?;
    // A trailers-only answer: the error is in the headers.
    if let Some(s) = Status::from_header_map(response.headers())
        && s.code() != tonic::Code::Ok
    {
        return Err(s);
    }
    if response.status() != http::StatusCode::OK {
        return Err(Status::unknown(format!(
            "HTTP status {}",
            response.status()
        )));
    }
    let mut body = response.into_body();
    let mut data = Vec::new();
    let mut status = None;
    while let Some(frame) = body.frame().await {
        let frame = frame.map_err(|e| Status::unavailable(format!("transport error: {e}")))?;
        match frame.into_data() {
            Ok(bytes) if bytes.is_empty() => {}
            Ok(bytes) => data.push(bytes),
            Err(frame) => {
                if let Ok(trailers) = frame.into_trailers() {
                    status = Status::from_header_map(&trailers);
                }
            }
        }
    }
    match status {
        Some(s) if s.code() == tonic::Code::Ok => Ok(data),
        Some(s) => Err(s),
        None => Err(Status::unknown("the answer has no grpc-status")),
    }
}

/// Takes the prefix off the one message of an answer: an error unless it is
/// uncompressed and exactly the rest of `buf`.
pub fn open_answer(buf: &mut impl Buf) -> Result<(), String> {
    if buf.remaining() < PREFIX {
        return Err("no answer message".into());
    }
    if buf.get_u8() != 0 {
        return Err("a compressed answer".into());
    }
    let len = buf.get_u32() as usize;
    if len != buf.remaining() {
        return Err(format!(
            "an answer message of {len} bytes in {} bytes",
            buf.remaining()
        ));
    }
    Ok(())
}
