//! A unary gRPC call as plain HTTP/2 on a tonic [`Channel`]: the request framed once
//! by [`kinserve::api::grpc_bulk::frame_message`] and shared, the answer kept as the
//! DATA frames it arrived in ([`Chunks`]) for the caller to read in place — without
//! tonic's copy of the message into one buffer and prost's decode.

use std::collections::VecDeque;

use bytes::{Buf, Bytes};
use http_body_util::BodyExt;
use kinserve::api::grpc_bulk::PREFIX;
use tonic::Status;
use tonic::body::Body;
use tonic::transport::Channel;

/// A unary gRPC call as plain HTTP/2 on `channel`: `framed` (from
/// `grpc_bulk::frame_message`; a clone of a `Bytes` is a reference count) is the body;
/// the answer is its DATA frames as they arrived, once the trailers say OK (or the
/// error they, or a trailers-only answer's headers, carry).
pub(crate) async fn call_unary(
    channel: &mut Channel,
    path: &'static str,
    framed: &Bytes,
) -> Result<Chunks, Status> {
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
    let mut data = Chunks::default();
    let mut status = None;
    while let Some(frame) = body.frame().await {
        let frame = frame.map_err(|e| Status::unavailable(format!("transport error: {e}")))?;
        match frame.into_data() {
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

/// Takes the prefix off the one message of an answer read by [`call_unary`]: an
/// error unless it is uncompressed and exactly the rest of `buf`.
pub(crate) fn open_answer(buf: &mut impl Buf) -> Result<(), String> {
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

/// The DATA frames of an answer, read as one buffer without joining them.
#[derive(Debug, Default)]
pub(crate) struct Chunks {
    parts: VecDeque<Bytes>,
    len: usize,
}

impl Chunks {
    pub(crate) fn push(&mut self, b: Bytes) {
        if !b.is_empty() {
            self.len += b.len();
            self.parts.push_back(b);
        }
    }
}

impl Buf for Chunks {
    fn remaining(&self) -> usize {
        self.len
    }

    fn chunk(&self) -> &[u8] {
        self.parts.front().map_or(&[], |b| b.as_ref())
    }

    fn advance(&mut self, mut cnt: usize) {
        // Buf's contract: `cnt` ≤ remaining (bytes' own types panic past it).
        assert!(cnt <= self.len, "advance past the end of the buffer");
        self.len -= cnt;
        while cnt > 0 {
            let Some(front) = self.parts.front_mut() else {
                return;
            };
            if cnt < front.len() {
                front.advance(cnt);
                return;
            }
            cnt -= front.len();
            self.parts.pop_front();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use kinserve::api::grpc::pb;
    use kinserve::api::grpc_bulk::frame_message;
    use prost::Message;

    #[test]
    fn framed_messages_open_to_their_encoding() {
        let m = pb::ForwardKinematicsRequest {
            robot: "panda".into(),
            q: vec![0.5; 16],
            batch_size: 2,
            ..Default::default()
        };
        let framed = frame_message(&m).expect("small");
        assert_eq!(framed.len(), PREFIX + m.encoded_len());
        let mut rest = framed.clone();
        assert_eq!(open_answer(&mut rest), Ok(()));
        assert_eq!(rest, m.encode_to_vec());
        // Short, compressed, or a length other than the rest.
        assert!(open_answer(&mut framed.slice(..4)).is_err());
        let mut compressed = framed.to_vec();
        compressed[0] = 1;
        assert!(open_answer(&mut &compressed[..]).is_err());
        assert!(open_answer(&mut framed.slice(..framed.len() - 1)).is_err());
        let mut longer = framed.to_vec();
        longer.push(0);
        assert!(open_answer(&mut &longer[..]).is_err());
    }

    #[test]
    fn chunks_read_across_their_parts() {
        let mut c = Chunks::default();
        for part in [&b"ab"[..], b"", b"cdefg", b"h"] {
            c.push(Bytes::copy_from_slice(part));
        }
        assert_eq!(c.remaining(), 8);
        assert_eq!(c.parts.len(), 3);
        assert_eq!(c.get_u8(), b'a');
        assert_eq!(c.get_u32(), u32::from_be_bytes(*b"bcde"));
        let mut rest = Vec::new();
        while c.has_remaining() {
            let n = c.chunk().len();
            rest.extend_from_slice(c.chunk());
            c.advance(n);
        }
        assert_eq!(rest, b"fgh");
        assert_eq!(c.chunk(), b"");
    }
}
