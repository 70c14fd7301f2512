//! Protobuf request messages through the real tonic services
//! (`kinserve::api::grpc::grpc_routes`) over a service with the bundled robots.
//!
//! Input: one selector byte, then the encoded message. Selector bits 0–2 pick the
//! method and message type ([`Method`]); for `Stream` the rest is a sequence of
//! length-delimited `StreamRequest`s (at most 16). Bits 3–6, when not 0, replace the
//! request's robot by a known name (bundled robots, the first by content id, an
//! unknown name) so that the fuzzer need not guess one; bit 7 adds a
//! `grpc-timeout: 20S` header (the deadline path). A message that prost does not
//! decode is sent as is (for `Stream`: after the ones that decode), to exercise
//! kinserve's codec (`src/api/codec.rs`).
//!
//! Checked: no panic, never INTERNAL / UNKNOWN / UNIMPLEMENTED, an undecodable
//! unary request is INVALID_ARGUMENT, every answer message decodes as the method's
//! response type.
#![no_main]

use std::sync::OnceLock;

use bytes::{BufMut, Bytes, BytesMut};
use http::Request;
use http_body_util::{BodyExt, Full};
use kinserve::api::grpc::{GrpcOptions, grpc_routes, pb};
use libfuzzer_sys::fuzz_target;
use prost::Message;
use tower::ServiceExt;

fn routes() -> &'static tonic::service::Routes {
    static R: OnceLock<tonic::service::Routes> = OnceLock::new();
    R.get_or_init(|| {
        grpc_routes(
            kinserve_fuzz::service(),
            &GrpcOptions {
                max_message_bytes: 4 << 20,
                admin_token: None,
                ..GrpcOptions::default()
            },
        )
        .0
    })
}

/// Appends one gRPC frame (uncompressed) holding `msg`.
fn frame(out: &mut BytesMut, msg: &[u8]) {
    out.put_u8(0);
    out.put_u32(u32::try_from(msg.len()).expect("small message"));
    out.put_slice(msg);
}

/// Splits a gRPC body into its messages (panics on a malformed frame: kinserve's
/// answers are tonic's encoding, never malformed).
fn messages(mut body: &[u8]) -> Vec<&[u8]> {
    let mut out = Vec::new();
    while !body.is_empty() {
        assert!(body.len() >= 5, "truncated gRPC frame header");
        assert_eq!(body[0], 0, "compressed answer");
        let len = u32::from_be_bytes([body[1], body[2], body[3], body[4]]) as usize;
        assert!(body.len() >= 5 + len, "truncated gRPC frame");
        out.push(&body[5..5 + len]);
        body = &body[5 + len..];
    }
    out
}

/// The message to send for `data`: decoded as `M`, the robot overridden (through
/// `set`) and re-encoded; or `data` itself, unchanged, when prost does not decode
/// it (kinserve's codec must then answer INVALID_ARGUMENT). The flag: decoded.
fn unary<M: Message + Default>(
    data: &[u8],
    robot: Option<&str>,
    set: impl FnOnce(&mut M, String),
) -> (Vec<u8>, bool) {
    match M::decode(data) {
        Ok(mut m) => {
            if let Some(r) = robot {
                set(&mut m, r.to_string());
            }
            (m.encode_to_vec(), true)
        }
        Err(_) => (data.to_vec(), false),
    }
}

/// `grpc-message` is percent-encoded.
fn percent_decode(b: &[u8]) -> String {
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        let hex = |c: u8| (c as char).to_digit(16);
        match (
            b[i],
            b.get(i + 1).copied().and_then(hex),
            b.get(i + 2).copied().and_then(hex),
        ) {
            (b'%', Some(h), Some(l)) => {
                out.push((h * 16 + l) as u8);
                i += 3;
            }
            (c, ..) => {
                out.push(c);
                i += 1;
            }
        }
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// Checks that every answer message decodes as the method's response type.
type Check = fn(&[&[u8]]);

fn check_answers<R: Message + Default>(answers: &[&[u8]]) {
    for a in answers {
        if let Err(e) = R::decode(*a) {
            panic!(
                "an OK answer does not decode as {}: {e}",
                std::any::type_name::<R>()
            );
        }
    }
}

fuzz_target!(|data: &[u8]| {
    let Some((&sel, data)) = data.split_first() else {
        return;
    };
    let names = kinserve_fuzz::robot_names();
    let robot = match usize::from((sel >> 3) & 0x0f) {
        0 => None,
        i => Some(names[(i - 1) % names.len()].as_str()),
    };
    let mut body = BytesMut::new();
    let mut upload_name = None;
    let mut decoded = true;
    let (path, check): (&str, Check) = match sel & 7 {
        0 => {
            let (m, ok) = unary(data, robot, |m: &mut pb::ComputeRequest, r| m.robot = r);
            decoded = ok;
            frame(&mut body, &m);
            (
                "/kinserve.v1.Kinematics/Compute",
                check_answers::<pb::ComputeResponse>,
            )
        }
        1 => {
            let mut rest = data;
            let mut n = 0;
            while !rest.is_empty() {
                n += 1;
                if n > 16 {
                    break;
                }
                let before = rest;
                let Ok(mut m) = pb::StreamRequest::decode_length_delimited(&mut rest) else {
                    // The rest, as one malformed message (after the good ones).
                    frame(&mut body, before);
                    decoded = false;
                    break;
                };
                if let (Some(s), Some(r)) = (m.settings.as_mut(), robot) {
                    s.robot = r.to_string();
                }
                frame(&mut body, &m.encode_to_vec());
            }
            (
                "/kinserve.v1.Kinematics/Stream",
                check_answers::<pb::StreamResponse>,
            )
        }
        2 => {
            match pb::UploadRequest::decode(data) {
                Ok(m) => upload_name = Some(m.name),
                Err(_) => decoded = false,
            }
            frame(&mut body, data);
            (
                "/kinserve.v1.Robots/Upload",
                check_answers::<pb::UploadResponse>,
            )
        }
        3 => {
            let (m, ok) = unary(data, robot, |m: &mut pb::ForwardKinematicsRequest, r| {
                m.robot = r
            });
            decoded = ok;
            frame(&mut body, &m);
            (
                "/kinserve.v1.Kinematics/ForwardKinematics",
                check_answers::<pb::ForwardKinematicsResponse>,
            )
        }
        4 => {
            let (m, ok) = unary(data, robot, |m: &mut pb::JacobianRequest, r| m.robot = r);
            decoded = ok;
            frame(&mut body, &m);
            (
                "/kinserve.v1.Kinematics/Jacobian",
                check_answers::<pb::JacobianResponse>,
            )
        }
        5 => {
            let (m, ok) = unary(data, robot, |m: &mut pb::InverseVelocityRequest, r| {
                m.robot = r
            });
            decoded = ok;
            frame(&mut body, &m);
            (
                "/kinserve.v1.Kinematics/InverseVelocity",
                check_answers::<pb::InverseVelocityResponse>,
            )
        }
        6 => {
            let (m, ok) = unary(data, robot, |m: &mut pb::SingularityRequest, r| m.robot = r);
            decoded = ok;
            frame(&mut body, &m);
            (
                "/kinserve.v1.Kinematics/Singularity",
                check_answers::<pb::SingularityResponse>,
            )
        }
        _ => {
            let (m, ok) = unary(data, robot, |m: &mut pb::StaticTorqueRequest, r| {
                m.robot = r
            });
            decoded = ok;
            frame(&mut body, &m);
            (
                "/kinserve.v1.Kinematics/StaticTorque",
                check_answers::<pb::StaticTorqueResponse>,
            )
        }
    };
    let mut req = Request::builder()
        .method("POST")
        .uri(path)
        .header("content-type", "application/grpc")
        .header("te", "trailers");
    if sel & 0x80 != 0 {
        req = req.header("grpc-timeout", "20S");
    }
    let req = req.body(Full::new(body.freeze())).expect("request");
    let (headers, payload, trailers): (http::HeaderMap, Bytes, Option<http::HeaderMap>) =
        kinserve_fuzz::runtime().block_on(async {
            let resp = routes().clone().oneshot(req).await.expect("infallible");
            let (parts, body) = resp.into_parts();
            let collected = body.collect().await.expect("response body");
            let trailers = collected.trailers().cloned();
            (parts.headers, collected.to_bytes(), trailers)
        });
    let status_of = |h: &http::HeaderMap| {
        h.get("grpc-status").map(|v| {
            v.to_str()
                .expect("ascii grpc-status")
                .parse::<i32>()
                .expect("numeric")
        })
    };
    let message_of = |h: &http::HeaderMap| {
        h.get("grpc-message")
            .map(|v| percent_decode(v.as_bytes()))
            .unwrap_or_default()
    };
    let (code, message) = match trailers.as_ref().and_then(|t| status_of(t).map(|c| (c, t))) {
        Some((c, t)) => (c, message_of(t)),
        None => (
            status_of(&headers).expect("a grpc-status in the headers or the trailers"),
            message_of(&headers),
        ),
    };
    if kinserve_fuzz::debug() {
        eprintln!("{path} -> grpc-status {code} {message}");
    }
    let code = tonic::Code::from_i32(code);
    if code == tonic::Code::Internal && kinserve_fuzz::masked(&message) {
        return; // a known failure, masked by KINSERVE_FUZZ_MASK
    }
    assert!(
        !matches!(
            code,
            tonic::Code::Internal | tonic::Code::Unknown | tonic::Code::Unimplemented
        ),
        "{path} answered {code:?}: {message}"
    );
    if !decoded && sel & 7 != 1 {
        // A unary call with a message prost does not decode: the client's mistake.
        assert_eq!(
            code,
            tonic::Code::InvalidArgument,
            "{path}: undecodable request: {message}"
        );
    }
    // Messages sent before an error (a stream) must decode too.
    check(&messages(&payload));
    if code == tonic::Code::Ok
        && let Some(name) = upload_name
    {
        kinserve_fuzz::forget_upload(&name);
    }
});
