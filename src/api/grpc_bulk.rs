//! The bulk gRPC methods, `Kinematics.ForwardKinematics` and `Kinematics.Jacobian`,
//! with their messages kept out of tonic's buffers: the request is decoded from the
//! HTTP/2 DATA frames as they arrived, and the answer's packed doubles — nearly all of
//! its bytes — go to HTTP/2 as they came out of the batch engine, with no copy
//! (tonic's encoder would copy them into its buffer first: ~10 % of a batched FK
//! server's CPU).
//!
//! The calls themselves are the tonic service's: [`BulkRoutes`] decodes the request,
//! hands it to the same `Kinematics` implementation as every other method (deadline,
//! metrics, error mapping), and frames the answer as tonic would (`content-type:
//! application/grpc`, one length-prefixed message, `grpc-status: 0` trailers; an error
//! as a trailers-only answer from [`Status::into_http`]). Everything else, and a
//! request with a `grpc-encoding`, goes to the wrapped tonic service.
//!
//! [`frame_message`] frames a message as the body of a unary call, for clients that
//! call over plain HTTP/2 (`kinserve-load`, the tests).

use std::collections::VecDeque;
use std::convert::Infallible;
use std::future::Future;
use std::pin::Pin;
use std::task::{Context, Poll};
use std::time::Instant;

use bytes::{Buf, Bytes};
use http_body::Frame;
use http_body_util::{BodyExt, StreamBody};
use prost::Message;
use tonic::body::Body;
use tonic::server::NamedService;
use tonic::{Request, Status};

use super::wire::Arrival;
use super::wire::codec::{self, SplitAnswer};
use super::wire::pb::kinematics_server::Kinematics;

const FK_PATH: &str = "/kinserve.v1.Kinematics/ForwardKinematics";
const JACOBIAN_PATH: &str = "/kinserve.v1.Kinematics/Jacobian";

/// Length of the prefix of a gRPC message: a compression flag and a big-endian u32.
pub const PREFIX: usize = 5;

/// The prefix of an uncompressed gRPC message of `len` bytes; `None` past gRPC's
/// 4 GiB.
fn message_prefix(len: usize) -> Option<[u8; PREFIX]> {
    let len = u32::try_from(len).ok()?.to_be_bytes();
    Some([0, len[0], len[1], len[2], len[3]])
}

/// `msg` as the body of a unary gRPC call: its uncompressed prefix, then its bytes;
/// `None` for a message past gRPC's 4 GiB.
pub fn frame_message(msg: &impl Message) -> Option<Bytes> {
    let len = msg.encoded_len();
    let mut out = Vec::with_capacity(PREFIX + len);
    out.extend_from_slice(&message_prefix(len)?);
    msg.encode_raw(&mut out);
    Some(Bytes::from(out))
}

/// Serves `FK_PATH` and `JACOBIAN_PATH` itself (see the module doc) and passes
/// every other call to `inner`, the tonic `Kinematics` service.
#[derive(Debug, Clone)]
pub struct BulkRoutes<S, K> {
    inner: S,
    /// The handlers of the calls served here (the same as `inner`'s).
    api: K,
    /// Largest request message (bytes), as the tonic service's
    /// `max_decoding_message_size`.
    max_message: usize,
}

impl<S, K> BulkRoutes<S, K> {
    pub(crate) fn new(inner: S, api: K, max_message: usize) -> Self {
        Self {
            inner,
            api,
            max_message,
        }
    }
}

impl<S, K, B> BulkRoutes<S, K>
where
    S: tower::Service<http::Request<Body>, Response = http::Response<B>, Error = Infallible>,
    S::Future: Send + 'static,
    B: http_body::Body<Data = Bytes> + Send + 'static,
    B::Error: Into<tonic::codegen::StdError>,
{
    /// The call, to the tonic service.
    fn pass(
        &mut self,
        req: http::Request<Body>,
    ) -> BoxFuture<Result<http::Response<Body>, Infallible>> {
        let call = self.inner.call(req);
        Box::pin(async move { Ok(call.await?.map(Body::new)) })
    }
}

impl<S: NamedService, K> NamedService for BulkRoutes<S, K> {
    const NAME: &'static str = S::NAME;
}

type BoxFuture<T> = Pin<Box<dyn Future<Output = T> + Send + 'static>>;

impl<S, K, B> tower::Service<http::Request<Body>> for BulkRoutes<S, K>
where
    S: tower::Service<http::Request<Body>, Response = http::Response<B>, Error = Infallible>
        + Clone
        + Send
        + 'static,
    K: Kinematics + Clone,
    S::Future: Send + 'static,
    B: http_body::Body<Data = Bytes> + Send + 'static,
    B::Error: Into<tonic::codegen::StdError>,
{
    type Response = http::Response<Body>;
    type Error = Infallible;
    type Future = BoxFuture<Result<http::Response<Body>, Infallible>>;

    fn poll_ready(&mut self, cx: &mut Context<'_>) -> Poll<Result<(), Infallible>> {
        self.inner.poll_ready(cx)
    }

    fn call(&mut self, req: http::Request<Body>) -> Self::Future {
        let arrival = Arrival(Instant::now());
        let fk = match req.uri().path() {
            FK_PATH => true,
            JACOBIAN_PATH => false,
            _ => return self.pass(req),
        };
        // Compressed messages are tonic's to accept or refuse.
        if req
            .headers()
            .get("grpc-encoding")
            .is_some_and(|v| v.as_bytes() != b"identity")
        {
            return self.pass(req);
        }
        let api = self.api.clone();
        let max = self.max_message;
        Box::pin(async move {
            let answer = if fk {
                unary(req, max, arrival, |r| async move {
                    api.forward_kinematics(r)
                        .await
                        .map(|a| a.map(codec::split_fk))
                })
                .await
            } else {
                unary(req, max, arrival, |r| async move {
                    api.jacobian(r).await.map(|a| a.map(codec::split_jacobian))
                })
                .await
            };
            Ok(answer.unwrap_or_else(|status| status.into_http()))
        })
    }
}

/// One unary call: the request message read from `req`'s body, `handler` called as
/// tonic would call it, its answer framed for HTTP/2.
async fn unary<M, F, Fut>(
    req: http::Request<Body>,
    max_message: usize,
    arrival: Arrival,
    handler: F,
) -> Result<http::Response<Body>, Status>
where
    M: codec::WireMessage,
    F: FnOnce(Request<M>) -> Fut,
    Fut: Future<Output = Result<tonic::Response<SplitAnswer>, Status>>,
{
    let (parts, body) = req.into_parts();
    let message = read_message::<M>(body, max_message).await?;
    let mut request = Request::from_http(http::Request::from_parts(parts, message));
    request.extensions_mut().insert(arrival);
    let (metadata, answer, _) = handler(request).await?.into_parts();

    let prefix = message_prefix(answer.len()).ok_or_else(|| {
        Status::resource_exhausted(format!(
            "the answer would be a message of {} bytes, more than gRPC's 4 GiB",
            answer.len()
        ))
    })?;
    let SplitAnswer { mut head, values } = answer;
    let mut framed = Vec::with_capacity(PREFIX + head.len());
    framed.extend_from_slice(&prefix);
    framed.append(&mut head);
    let mut frames = vec![Ok::<_, Infallible>(Frame::data(Bytes::from(framed)))];
    if !values.is_empty() {
        frames.push(Ok(Frame::data(codec::le_bytes(values))));
    }
    let mut trailers = http::HeaderMap::new();
    trailers.insert("grpc-status", http::HeaderValue::from_static("0"));
    frames.push(Ok(Frame::trailers(trailers)));

    let mut response =
        http::Response::new(Body::new(StreamBody::new(futures::stream::iter(frames))));
    *response.headers_mut() = metadata.into_headers();
    response.headers_mut().insert(
        http::header::CONTENT_TYPE,
        http::HeaderValue::from_static("application/grpc"),
    );
    Ok(response)
}

/// The DATA frames of a request body, read as one buffer without joining them.
#[derive(Debug, Default)]
struct Chunks {
    parts: VecDeque<Bytes>,
    len: usize,
}

impl Chunks {
    fn push(&mut self, b: Bytes) {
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

/// Reads the one message of a unary call from its body: the prefix checked as soon
/// as it has arrived (uncompressed, at most `max_message` bytes), the body read to its
/// end (bytes past the message refused), the message decoded by
/// [`codec::decode_request`].
async fn read_message<M: codec::WireMessage>(
    mut body: Body,
    max_message: usize,
) -> Result<M, Status> {
    let mut data = Chunks::default();
    // The message's length once its prefix has arrived (and been taken off `data`).
    let mut need: Option<usize> = None;
    // To the end of the body, as tonic reads it (a client that sent its message ends
    // its stream), holding at most the one message.
    while let Some(frame) = body.frame().await {
        let frame = frame.map_err(|e| Status::from_error(e.into()))?;
        if let Ok(bytes) = frame.into_data() {
            data.push(bytes);
        }
        if need.is_none() && data.len >= PREFIX {
            let flag = data.get_u8();
            let len = data.get_u32() as usize;
            if flag != 0 {
                return Err(Status::invalid_argument(format!(
                    "the request message has compressed-flag {flag} but no grpc-encoding \
                     (this service takes uncompressed requests)"
                )));
            }
            if len > max_message {
                // tonic's words for the same refusal on the other methods.
                return Err(Status::out_of_range(format!(
                    "Error, decoded message length too large: found {len} bytes, the limit \
                     is: {max_message} bytes"
                )));
            }
            need = Some(len);
        }
        if need.is_some_and(|n| data.len > n) {
            return Err(Status::invalid_argument(
                "a unary call carries one request message; this one has more",
            ));
        }
    }
    let Some(len) = need else {
        return Err(Status::invalid_argument(if data.len == 0 {
            "the call has no request message".to_string()
        } else {
            format!(
                "the request ended inside a message prefix ({} of 5 bytes)",
                data.len
            )
        }));
    };
    if data.len < len {
        return Err(Status::invalid_argument(format!(
            "the request ended inside its message: {} of {len} bytes",
            data.len
        )));
    }
    let mut message = data.take(len);
    codec::decode_request::<M>(&mut message)
        .map_err(|e| Status::invalid_argument(format!("malformed protobuf message: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::api::wire::pb;

    /// The paths served here are RPCs of the proto, with the request and answer
    /// types the bulk path decodes and splits: a renamed or retyped RPC fails here
    /// instead of silently falling back to tonic.
    #[test]
    fn bulk_paths_are_rpcs_of_the_descriptor() {
        let set = <prost_types::FileDescriptorSet as Message>::decode(pb::FILE_DESCRIPTOR_SET)
            .expect("descriptor set");
        let mut rpcs = Vec::new();
        for file in &set.file {
            for service in &file.service {
                for m in &service.method {
                    rpcs.push((
                        format!("/{}.{}/{}", file.package(), service.name(), m.name()),
                        m.input_type().to_string(),
                        m.output_type().to_string(),
                    ));
                }
            }
        }
        for (path, input, output) in [
            (
                FK_PATH,
                ".kinserve.v1.ForwardKinematicsRequest",
                ".kinserve.v1.ForwardKinematicsResponse",
            ),
            (
                JACOBIAN_PATH,
                ".kinserve.v1.JacobianRequest",
                ".kinserve.v1.JacobianResponse",
            ),
        ] {
            assert!(
                rpcs.iter()
                    .any(|(p, i, o)| p == path && i == input && o == output),
                "{path} ({input} → {output}) is not an RPC of the descriptor: {rpcs:?}"
            );
        }
    }

    #[test]
    fn framed_messages_are_their_prefix_and_encoding() {
        let m = pb::ForwardKinematicsRequest {
            robot: "panda".into(),
            q: vec![0.5; 16],
            batch_size: 2,
            ..Default::default()
        };
        let framed = frame_message(&m).expect("small");
        let len = u32::try_from(m.encoded_len()).expect("small");
        assert_eq!(framed.len(), PREFIX + m.encoded_len());
        assert_eq!(framed[0], 0, "uncompressed");
        assert_eq!(framed[1..PREFIX], len.to_be_bytes());
        assert_eq!(framed[PREFIX..], m.encode_to_vec());
        assert_eq!(message_prefix(u32::MAX as usize + 1), None);
        assert_eq!(message_prefix(258), Some([0, 0, 0, 1, 2]));
    }

    #[test]
    fn chunks_read_across_their_parts() {
        let mut c = Chunks::default();
        for part in [&b"ab"[..], b"", b"cdefg", b"h"] {
            c.push(Bytes::copy_from_slice(part));
        }
        assert_eq!(c.remaining(), 8);
        assert_eq!(c.get_u8(), b'a');
        assert_eq!(c.get_u32(), u32::from_be_bytes(*b"bcde"));
        let mut rest = Vec::new();
        while c.has_remaining() {
            let n = c.chunk().len();
            rest.extend_from_slice(c.chunk());
            c.advance(n);
        }
        assert_eq!(rest, b"fgh");
    }

    fn joined(a: SplitAnswer) -> Vec<u8> {
        let mut out = a.head;
        out.extend_from_slice(&codec::le_bytes(a.values));
        out
    }

    #[test]
    fn split_answers_are_prost_encodings() {
        let fk = pb::ForwardKinematicsResponse {
            robot: "panda".into(),
            robot_id: "sha256:00".into(),
            batch_size: 2,
            batched: true,
            dof: 7,
            fk: Some(pb::FkResult {
                frames: vec!["a".into(), "tip".into()],
                poses: (0..64).map(|i| f64::from(i) * 0.25 - 3.0).collect(),
                ..Default::default()
            }),
            ..Default::default()
        };
        assert_eq!(joined(codec::split_fk(fk.clone())), fk.encode_to_vec());
        // With joint values outside their limits (fields after the poses): whole.
        let warned = pb::ForwardKinematicsResponse {
            out_of_limits: vec![pb::LimitViolation {
                configuration: 1,
                joint: "j4".into(),
                value: -120.0,
                lower: -3.0,
                upper: 0.0,
            }],
            out_of_limits_total: 1,
            ..fk.clone()
        };
        let split = codec::split_fk(warned.clone());
        assert!(split.values.is_empty());
        assert_eq!(joined(split), warned.encode_to_vec());
        for empty in [
            pb::ForwardKinematicsResponse::default(),
            pb::ForwardKinematicsResponse {
                fk: Some(pb::FkResult::default()),
                ..fk.clone()
            },
        ] {
            assert_eq!(
                joined(codec::split_fk(empty.clone())),
                empty.encode_to_vec()
            );
        }
        let j = pb::JacobianResponse {
            robot: "ur5e".into(),
            robot_id: "sha256:01".into(),
            batch_size: 0,
            batched: false,
            dof: 6,
            jacobian: Some(pb::JacobianResult {
                frame: "tool0".into(),
                reference: 1,
                rows: vec!["wx".into(), "vz".into()],
                columns: vec!["j1".into()],
                jacobians: vec![1.5, -2.0e-300, f64::MAX],
                ..Default::default()
            }),
            ..Default::default()
        };
        assert_eq!(joined(codec::split_jacobian(j.clone())), j.encode_to_vec());
        let no_values = pb::JacobianResponse {
            jacobian: Some(pb::JacobianResult {
                jacobians: vec![],
                ..j.jacobian.clone().unwrap_or_default()
            }),
            ..j
        };
        assert_eq!(
            joined(codec::split_jacobian(no_values.clone())),
            no_values.encode_to_vec()
        );
    }

    /// A request body of the given DATA frames.
    fn body(frames: Vec<Vec<u8>>) -> Body {
        let frames = frames
            .into_iter()
            .map(|f| Ok::<_, Infallible>(Frame::data(Bytes::from(f))));
        Body::new(StreamBody::new(futures::stream::iter(frames)))
    }

    fn framed(msg: &impl Message) -> Vec<u8> {
        frame_message(msg).expect("small").to_vec()
    }

    #[tokio::test]
    async fn request_messages_are_read_from_any_split_of_their_frames() {
        let req = pb::ForwardKinematicsRequest {
            robot: "panda".into(),
            q: (0..24).map(|i| f64::from(i) / 7.0).collect(),
            batch_size: 3,
            frames: vec!["panda_hand".into()],
            ..Default::default()
        };
        let bytes = framed(&req);
        for cut in 0..=bytes.len() {
            let parts = vec![bytes[..cut].to_vec(), bytes[cut..].to_vec()];
            let got: pb::ForwardKinematicsRequest =
                read_message(body(parts), 1 << 20).await.expect("decodes");
            assert_eq!(got, req, "cut at {cut}");
        }
    }

    #[tokio::test]
    async fn bad_request_bodies_are_refused_with_what_was_wrong() {
        let req = pb::ForwardKinematicsRequest {
            robot: "panda".into(),
            q: vec![0.5; 16],
            batch_size: 2,
            frames: vec![],
            ..Default::default()
        };
        let good = framed(&req);
        let check =
            |r: Result<pb::ForwardKinematicsRequest, Status>, code: tonic::Code, words: &str| {
                let s = r.expect_err("refused");
                assert_eq!(s.code(), code, "{s:?}");
                assert!(s.message().contains(words), "{s:?}");
            };
        check(
            read_message(body(vec![]), 1 << 20).await,
            tonic::Code::InvalidArgument,
            "no request message",
        );
        check(
            read_message(body(vec![good[..3].to_vec()]), 1 << 20).await,
            tonic::Code::InvalidArgument,
            "3 of 5",
        );
        check(
            read_message(body(vec![good[..good.len() - 1].to_vec()]), 1 << 20).await,
            tonic::Code::InvalidArgument,
            "ended inside its message",
        );
        let mut compressed = good.clone();
        compressed[0] = 1;
        check(
            read_message(body(vec![compressed]), 1 << 20).await,
            tonic::Code::InvalidArgument,
            "compressed-flag 1",
        );
        check(
            read_message(body(vec![good.clone()]), 10).await,
            tonic::Code::OutOfRange,
            "the limit is: 10 bytes",
        );
        check(
            read_message(body(vec![good.clone(), good.clone()]), 1 << 20).await,
            tonic::Code::InvalidArgument,
            "one request message",
        );
        // q of 13 bytes: not whole doubles.
        let mut odd = vec![0, 0, 0, 0, 15, 0x12, 13];
        odd.extend_from_slice(&[0; 13]);
        check(
            read_message(body(vec![odd]), 1 << 20).await,
            tonic::Code::InvalidArgument,
            "ForwardKinematicsRequest.q",
        );
    }
}
