//! Bad input: one table of cases, each sent over HTTP/JSON **and** over gRPC to one
//! server (`server::start` on 127.0.0.1:0 with small limits: 1000 configurations,
//! 1 MiB models, 4 MiB bodies and messages, so that oversized input is cheap).
//!
//! Every case must get the right status / code and a message naming the problem (the
//! field and index, the joint or link, the limit), and after every case the server
//! must still answer a health check and a valid FK on both transports. Where a case
//! cannot exist on one transport its closest equivalent is sent instead: JSON cannot
//! carry NaN or ±inf, so the raw tokens `NaN` and `±1e999` are sent (the JSON parser
//! rejects them: 400); protobuf has no syntax, so garbage, truncated messages and wrong
//! wire types are sent as raw bytes. `1e308` is finite: both transports must either
//! reject it (naming the field) or accept it and answer finite numbers. An accepted
//! request is checked too: no NaN or Inf anywhere in the answer (an accepted upload is
//! followed by a compute of every part on the new robot).
//!
//! Then the outputs at and near singularities: every number finite (except
//! `condition_number`: `null` in JSON, `+inf` in gRPC when σ_min = 0), and the undamped
//! pseudo-inverse reports the rank deficiency instead of huge joint velocities.
//!
//! Every case runs on both transports: none is skipped. The table's size is pinned
//! ([`KINDS`], the number the README quotes), so that a case removed by accident
//! fails the test instead of shrinking it.

use crate::common;

use std::collections::BTreeSet;
use std::future::Future;
use std::path::PathBuf;
use std::time::Duration;

use bytes::{Buf, BufMut};
use kinserve::api::grpc::pb;
use kinserve::server::{Running, ServerConfig, start};
use kinserve::service::Limits;
use pb::kinematics_client::KinematicsClient;
use pb::robots_client::RobotsClient;
use prost::Message;
use serde_json::{Value, json};
use tonic::codec::{Codec, DecodeBuf, Decoder, EncodeBuf, Encoder};
use tonic::transport::Channel;
use tonic::{Code, Status};
use tonic_health::pb::HealthCheckRequest;
use tonic_health::pb::health_check_response::ServingStatus;
use tonic_health::pb::health_client::HealthClient;

const MIB: usize = 1 << 20;
/// Longer than any case may take: past it the case is reported as a hang.
const TIMEOUT: Duration = Duration::from_secs(60);
/// The planar 2R arm (a1 = 1, a2 = 0.8) at a regular configuration.
const Q: [f64; 2] = [0.3, 0.5];
/// A unit twist for the full six rows.
const TWIST6: [f64; 6] = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0];

// ---------------------------------------------------------------- the server

async fn server() -> Running {
    start(ServerConfig {
        http_addr: "127.0.0.1:0".parse().expect("addr"),
        grpc_addr: "127.0.0.1:0".parse().expect("addr"),
        robots_dir: Some(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("robots")),
        threads: 2,
        limits: Limits {
            max_batch: 1000,
            max_model_bytes: MIB,
            ..Limits::default()
        },
        max_body_bytes: 4 * MIB,
        max_grpc_message_bytes: 4 * MIB,
        ..ServerConfig::default()
    })
    .await
    .expect("start")
}

struct Clients {
    base: String,
    http: reqwest::Client,
    channel: Channel,
    kin: KinematicsClient<Channel>,
    robots: RobotsClient<Channel>,
    health: HealthClient<Channel>,
}

async fn clients(running: &Running) -> Clients {
    let channel = Channel::from_shared(format!("http://{}", running.grpc_addr))
        .expect("uri")
        .connect()
        .await
        .expect("connect");
    // The client's own limits are wide open: only the server's limits are tested.
    Clients {
        base: format!("http://{}", running.http_addr),
        http: reqwest::Client::builder()
            .timeout(TIMEOUT)
            .build()
            .expect("client"),
        kin: KinematicsClient::new(channel.clone())
            .max_decoding_message_size(usize::MAX)
            .max_encoding_message_size(usize::MAX),
        robots: RobotsClient::new(channel.clone())
            .max_decoding_message_size(usize::MAX)
            .max_encoding_message_size(usize::MAX),
        health: HealthClient::new(channel.clone()),
        channel,
    }
}

async fn within<T>(what: &str, f: impl Future<Output = T>) -> Result<T, String> {
    tokio::time::timeout(TIMEOUT, f)
        .await
        .map_err(|_| format!("{what}: no answer within {TIMEOUT:?} (hang)"))
}

// ---------------------------------------------------------------- HTTP requests

enum Body {
    None,
    Json(Value),
    /// Sent as is with `content-type: application/json` (NaN, syntax errors, ...).
    Text(String),
    /// Built only when the case runs (large bodies), sent over a plain TCP connection
    /// that reads the answer while still writing (see [`send_large`]).
    Lazy(fn() -> Vec<u8>),
    /// Built only when the case runs, sent by the ordinary HTTP client (reqwest).
    LazyClient(fn() -> Vec<u8>),
}

struct Http {
    method: reqwest::Method,
    path: String,
    body: Body,
}

fn post(path: &str, body: Value) -> Http {
    Http {
        method: reqwest::Method::POST,
        path: path.into(),
        body: Body::Json(body),
    }
}

fn post_text(path: &str, text: impl Into<String>) -> Http {
    Http {
        method: reqwest::Method::POST,
        path: path.into(),
        body: Body::Text(text.into()),
    }
}

fn post_lazy(path: &str, f: fn() -> Vec<u8>) -> Http {
    Http {
        method: reqwest::Method::POST,
        path: path.into(),
        body: Body::Lazy(f),
    }
}

fn bodiless(method: reqwest::Method, path: &str) -> Http {
    Http {
        method,
        path: path.into(),
        body: Body::None,
    }
}

/// Status and parsed body (Null when the body is not JSON).
async fn send_http(c: &Clients, req: &Http) -> Result<(u16, Value), String> {
    if let Body::Lazy(f) = &req.body {
        return send_large(c, req, f()).await;
    }
    let mut r = c
        .http
        .request(req.method.clone(), format!("{}{}", c.base, req.path));
    r = match &req.body {
        Body::None => r,
        Body::Json(v) => r.json(v),
        Body::Text(t) => r.header("content-type", "application/json").body(t.clone()),
        Body::LazyClient(f) => r.header("content-type", "application/json").body(f()),
        Body::Lazy(_) => unreachable!("sent by send_large"),
    };
    let resp = within("HTTP", r.send())
        .await?
        .map_err(|e| format!("HTTP transport error: {e}"))?;
    let status = resp.status().as_u16();
    let text = within("HTTP body", resp.text())
        .await?
        .map_err(|e| format!("HTTP body error: {e}"))?;
    Ok((status, serde_json::from_str(&text).unwrap_or(Value::Null)))
}

/// A large body over a plain TCP connection, reading the answer while still writing.
///
/// The server answers 413 as soon as the body passes the limit and then closes the
/// connection without reading the rest; a client that only reads once it has sent the
/// whole body (reqwest/hyper) gets "error sending request" (broken pipe / reset)
/// instead of the 413 for a body much larger than the limit.
async fn send_large(c: &Clients, req: &Http, body: Vec<u8>) -> Result<(u16, Value), String> {
    use tokio::io::{AsyncReadExt, AsyncWriteExt};
    let addr = c.base.trim_start_matches("http://").to_string();
    let stream = within("connect", tokio::net::TcpStream::connect(&addr))
        .await?
        .map_err(|e| format!("connect: {e}"))?;
    let (mut rd, mut wr) = stream.into_split();
    let head = format!(
        "{} {} HTTP/1.1\r\nhost: {addr}\r\ncontent-type: application/json\r\n\
         content-length: {}\r\nconnection: close\r\n\r\n",
        req.method,
        req.path,
        body.len()
    );
    let writer = tokio::spawn(async move {
        // Write errors are expected once the server has answered and closed. The write
        // half stays open until the answer is read (hyper drops a half-closed request).
        if wr.write_all(head.as_bytes()).await.is_ok() {
            let _ = wr.write_all(&body).await;
        }
        std::future::pending::<()>().await;
        drop(wr);
    });
    let mut buf = Vec::new();
    // A reset after the answer is fine: what was read before it is kept in `buf`.
    let _ = within("HTTP answer", rd.read_to_end(&mut buf)).await?;
    writer.abort();
    let text = String::from_utf8_lossy(&buf);
    let (head, body) = text
        .split_once("\r\n\r\n")
        .ok_or_else(|| format!("no HTTP answer before the connection closed: `{text}`"))?;
    let status = head
        .split_whitespace()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .ok_or_else(|| format!("bad status line: `{head}`"))?;
    Ok((status, serde_json::from_str(body).unwrap_or(Value::Null)))
}

// ---------------------------------------------------------------- gRPC requests

/// The gRPC side of a case: a prost message for the RPC that matches the HTTP
/// endpoint (or raw bytes for what a prost message cannot say).
#[allow(clippy::large_enum_variant)]
enum Rpc {
    Fk(pb::ForwardKinematicsRequest),
    Jacobian(pb::JacobianRequest),
    Velocity(pb::InverseVelocityRequest),
    Singularity(pb::SingularityRequest),
    Torque(pb::StaticTorqueRequest),
    FrameVelocity(pb::FrameVelocityRequest),
    JacobianDerivative(pb::JacobianDerivativeRequest),
    Compute(pb::ComputeRequest),
    Ik(pb::InverseKinematicsRequest),
    Stream(Vec<pb::StreamRequest>),
    Upload(pb::UploadRequest),
    Get(pb::GetRequest),
    Delete(pb::DeleteRequest),
    /// Raw message bytes to a method path.
    Raw(&'static str, Vec<u8>),
    /// Built only when the case runs (large messages).
    Lazy(fn() -> Rpc),
}

/// Sends raw protobuf bytes: the message is not encoded by prost on this side.
#[derive(Debug, Clone, Copy, Default)]
struct RawCodec;

impl Codec for RawCodec {
    type Encode = Vec<u8>;
    type Decode = Vec<u8>;
    type Encoder = RawCodec;
    type Decoder = RawCodec;
    fn encoder(&mut self) -> Self::Encoder {
        RawCodec
    }
    fn decoder(&mut self) -> Self::Decoder {
        RawCodec
    }
}

impl Encoder for RawCodec {
    type Item = Vec<u8>;
    type Error = Status;
    fn encode(&mut self, item: Vec<u8>, dst: &mut EncodeBuf<'_>) -> Result<(), Status> {
        dst.put_slice(&item);
        Ok(())
    }
}

impl Decoder for RawCodec {
    type Item = Vec<u8>;
    type Error = Status;
    fn decode(&mut self, src: &mut DecodeBuf<'_>) -> Result<Option<Vec<u8>>, Status> {
        let mut out = Vec::with_capacity(src.remaining());
        while src.has_remaining() {
            let chunk = src.chunk();
            out.extend_from_slice(chunk);
            let n = chunk.len();
            src.advance(n);
        }
        Ok(Some(out))
    }
}

async fn raw_unary(channel: Channel, path: &'static str, body: Vec<u8>) -> Result<Vec<u8>, Status> {
    let mut grpc = tonic::client::Grpc::new(channel)
        .max_decoding_message_size(usize::MAX)
        .max_encoding_message_size(usize::MAX);
    grpc.ready()
        .await
        .map_err(|e| Status::unknown(format!("channel not ready: {e}")))?;
    let path = tonic::codegen::http::uri::PathAndQuery::from_static(path);
    grpc.unary(tonic::Request::new(body), path, RawCodec)
        .await
        .map(tonic::Response::into_inner)
}

/// What an accepted gRPC call answered: every double (named) and, for an upload, the
/// new robot.
#[derive(Default)]
struct GrpcAnswer {
    numbers: Vec<(String, f64)>,
    uploaded: Option<pb::RobotDescription>,
}

fn add(out: &mut Vec<(String, f64)>, name: &str, v: &[f64]) {
    out.extend(
        v.iter()
            .enumerate()
            .map(|(i, x)| (format!("{name}[{i}]"), *x)),
    );
}

/// Every double of a compute answer (the single RPCs are folded into this shape).
fn compute_numbers(r: &pb::ComputeResponse) -> Vec<(String, f64)> {
    let mut out = Vec::new();
    if let Some(f) = &r.fk {
        add(&mut out, "fk.poses", &f.poses);
    }
    if let Some(j) = &r.jacobian {
        add(&mut out, "jacobian.jacobians", &j.jacobians);
    }
    if let Some(v) = &r.inverse_velocity {
        add(&mut out, "inverse_velocity.qdot", &v.qdot);
        add(&mut out, "inverse_velocity.sigma_min", &v.sigma_min);
        add(&mut out, "inverse_velocity.residual", &v.residual);
        add(&mut out, "inverse_velocity.damping", &[v.damping]);
    }
    if let Some(s) = &r.singularity {
        add(&mut out, "singularity.singular_values", &s.singular_values);
        add(&mut out, "singularity.manipulability", &s.manipulability);
        add(
            &mut out,
            "singularity.condition_number",
            &s.condition_number,
        );
        add(&mut out, "singularity.determinant", &s.determinant);
        add(&mut out, "singularity.lost_direction", &s.lost_direction);
        add(&mut out, "singularity.null_motion", &s.null_motion);
        add(&mut out, "singularity.threshold", &[s.threshold]);
    }
    if let Some(t) = &r.static_torque {
        add(&mut out, "static_torque.torque", &t.torque);
        add(&mut out, "static_torque.gravity_torque", &t.gravity_torque);
        add(&mut out, "static_torque.gravity", &t.gravity);
    }
    if let Some(f) = &r.frame_velocity {
        add(&mut out, "frame_velocity.twists", &f.twists);
    }
    if let Some(d) = &r.jacobian_derivative {
        add(
            &mut out,
            "jacobian_derivative.jacobian_derivatives",
            &d.jacobian_derivatives,
        );
        add(&mut out, "jacobian_derivative.drift", &d.drift);
    }
    out
}

fn description_numbers(d: &pb::RobotDescription) -> Vec<(String, f64)> {
    let mut out = vec![("robot.mass".to_string(), d.mass)];
    for (i, j) in d.joints.iter().enumerate() {
        for (what, v) in [
            ("lower", j.lower),
            ("upper", j.upper),
            ("velocity_limit", j.velocity_limit),
            ("effort_limit", j.effort_limit),
        ] {
            if let Some(v) = v {
                out.push((format!("robot.joints[{i}].{what}"), v));
            }
        }
    }
    out
}

fn numbers(r: pb::ComputeResponse) -> GrpcAnswer {
    GrpcAnswer {
        numbers: compute_numbers(&r),
        uploaded: None,
    }
}

fn described(d: Option<pb::RobotDescription>) -> GrpcAnswer {
    GrpcAnswer {
        numbers: d.as_ref().map(description_numbers).unwrap_or_default(),
        uploaded: d,
    }
}

async fn call_grpc(c: &Clients, rpc: Rpc) -> Result<GrpcAnswer, Status> {
    let mut kin = c.kin.clone();
    let mut robots = c.robots.clone();
    Ok(match rpc {
        Rpc::Lazy(f) => return Box::pin(call_grpc(c, f())).await,
        Rpc::Fk(r) => {
            let r = kin.forward_kinematics(r).await?.into_inner();
            numbers(pb::ComputeResponse {
                fk: r.fk,
                ..Default::default()
            })
        }
        Rpc::Jacobian(r) => {
            let r = kin.jacobian(r).await?.into_inner();
            numbers(pb::ComputeResponse {
                jacobian: r.jacobian,
                ..Default::default()
            })
        }
        Rpc::Velocity(r) => {
            let r = kin.inverse_velocity(r).await?.into_inner();
            numbers(pb::ComputeResponse {
                inverse_velocity: r.inverse_velocity,
                ..Default::default()
            })
        }
        Rpc::Singularity(r) => {
            let r = kin.singularity(r).await?.into_inner();
            numbers(pb::ComputeResponse {
                singularity: r.singularity,
                ..Default::default()
            })
        }
        Rpc::Torque(r) => {
            let r = kin.static_torque(r).await?.into_inner();
            numbers(pb::ComputeResponse {
                static_torque: r.static_torque,
                ..Default::default()
            })
        }
        Rpc::FrameVelocity(r) => {
            let r = kin.frame_velocity(r).await?.into_inner();
            numbers(pb::ComputeResponse {
                frame_velocity: r.frame_velocity,
                ..Default::default()
            })
        }
        Rpc::JacobianDerivative(r) => {
            let r = kin.jacobian_derivative(r).await?.into_inner();
            numbers(pb::ComputeResponse {
                jacobian_derivative: r.jacobian_derivative,
                ..Default::default()
            })
        }
        Rpc::Compute(r) => numbers(kin.compute(r).await?.into_inner()),
        Rpc::Ik(r) => {
            let r = kin.inverse_kinematics(r).await?.into_inner();
            let mut numbers = Vec::new();
            for t in &r.targets {
                add(&mut numbers, "ik.q", &t.q);
                add(
                    &mut numbers,
                    "ik.errors",
                    &[t.position_error, t.orientation_error],
                );
            }
            GrpcAnswer {
                numbers,
                uploaded: None,
            }
        }
        Rpc::Stream(msgs) => {
            let mut answers = kin.stream(tokio_stream::iter(msgs)).await?.into_inner();
            let mut out = GrpcAnswer::default();
            while let Some(a) = answers.message().await? {
                out.numbers
                    .extend(compute_numbers(&a.result.unwrap_or_default()));
            }
            out
        }
        Rpc::Upload(r) => described(robots.upload(r).await?.into_inner().robot),
        Rpc::Get(r) => described(robots.get(r).await?.into_inner().robot),
        Rpc::Delete(r) => described(robots.delete(r).await?.into_inner().robot),
        Rpc::Raw(path, bytes) => {
            let answer = raw_unary(c.channel.clone(), path, bytes).await?;
            let bad = |e: prost::DecodeError| Status::unknown(format!("undecodable answer: {e}"));
            if path.ends_with("/Upload") {
                described(
                    pb::UploadResponse::decode(answer.as_slice())
                        .map_err(bad)?
                        .robot,
                )
            } else if path.ends_with("/ForwardKinematics") {
                let r = pb::ForwardKinematicsResponse::decode(answer.as_slice()).map_err(bad)?;
                numbers(pb::ComputeResponse {
                    fk: r.fk,
                    ..Default::default()
                })
            } else {
                GrpcAnswer::default()
            }
        }
    })
}

// ---------------------------------------------------------------- raw protobuf

fn varint(mut v: u64, out: &mut Vec<u8>) {
    while v >= 0x80 {
        out.push((v as u8) | 0x80);
        v >>= 7;
    }
    out.push(v as u8);
}

fn tag(field: u32, wire: u8, out: &mut Vec<u8>) {
    varint(u64::from(field) << 3 | u64::from(wire), out);
}

fn len_field(field: u32, data: &[u8], out: &mut Vec<u8>) {
    tag(field, 2, out);
    varint(data.len() as u64, out);
    out.extend_from_slice(data);
}

fn packed_doubles(field: u32, v: &[f64], out: &mut Vec<u8>) {
    let data: Vec<u8> = v.iter().flat_map(|x| x.to_le_bytes()).collect();
    len_field(field, &data, out);
}

/// A ForwardKinematicsRequest for planar_2r at [`Q`], encoded by hand.
fn fk_bytes() -> Vec<u8> {
    let mut out = Vec::new();
    len_field(1, b"planar_2r", &mut out);
    packed_doubles(2, &Q, &mut out);
    out
}

const FK_PATH: &str = "/kinserve.v1.Kinematics/ForwardKinematics";
const VELOCITY_PATH: &str = "/kinserve.v1.Kinematics/InverseVelocity";
const UPLOAD_PATH: &str = "/kinserve.v1.Robots/Upload";

// ---------------------------------------------------------------- the table

/// The number of kinds of bad input in [`cases`] (the README quotes it).
const KINDS: usize = 178;

struct Case {
    name: String,
    http: Http,
    grpc: Rpc,
    /// Expected HTTP status; 2xx = accepted, every number of the answer finite.
    status: u16,
    /// A substring of the HTTP error message.
    http_says: &'static str,
    /// Expected gRPC code; OK = accepted, every double of the answer finite.
    code: Code,
    /// A substring of the gRPC status message.
    grpc_says: &'static str,
    /// Finite but extreme input (1e308): rejecting it as above or accepting it with
    /// finite answers are both right, as long as both transports do the same.
    or_finite: bool,
}

fn case(name: impl Into<String>, (http, grpc): (Http, Rpc)) -> Case {
    Case {
        name: name.into(),
        http,
        grpc,
        status: 0,
        http_says: "",
        code: Code::Unknown,
        grpc_says: "",
        or_finite: false,
    }
}

impl Case {
    /// The same answer class on both transports, both messages containing `says`.
    fn want(self, status: u16, code: Code, says: &'static str) -> Self {
        self.want_http(status, says).want_grpc(code, says)
    }
    fn want_http(mut self, status: u16, says: &'static str) -> Self {
        self.status = status;
        self.http_says = says;
        self
    }
    fn want_grpc(mut self, code: Code, says: &'static str) -> Self {
        self.code = code;
        self.grpc_says = says;
        self
    }
    /// 400 / INVALID_ARGUMENT naming `says` on both transports.
    fn invalid(self, says: &'static str) -> Self {
        self.want(400, Code::InvalidArgument, says)
    }
    fn accepted(self) -> Self {
        self.want(200, Code::Ok, "")
    }
    fn or_finite(mut self) -> Self {
        self.or_finite = true;
        self
    }
}

fn fk(q: Vec<f64>, batch_size: u32) -> pb::ForwardKinematicsRequest {
    pb::ForwardKinematicsRequest {
        robot: "planar_2r".into(),
        q,
        batch_size,
        frames: vec![],
        ..Default::default()
    }
}

fn strings(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

fn velocity(twist: Vec<f64>) -> pb::InverseVelocityRequest {
    pb::InverseVelocityRequest {
        robot: "planar_2r".into(),
        q: Q.to_vec(),
        twist,
        ..Default::default()
    }
}

fn torque(wrench: Vec<f64>, gravity: Option<pb::Gravity>) -> pb::StaticTorqueRequest {
    pb::StaticTorqueRequest {
        robot: "planar_2r".into(),
        q: Q.to_vec(),
        wrench,
        gravity,
        ..Default::default()
    }
}

fn gravity_on(vector: Vec<f64>) -> Option<pb::Gravity> {
    Some(pb::Gravity {
        mode: pb::GravityMode::On as i32,
        vector,
    })
}

/// A cache name from a case name (uploads of different cases never collide).
fn cache_name(case: &str) -> String {
    case.chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .take(100)
        .collect()
}

fn upload_urdf(name: &str, doc: &str) -> (Http, Rpc) {
    (
        post("/v1/robots", json!({"name": name, "urdf": doc})),
        Rpc::Upload(pb::UploadRequest {
            name: name.into(),
            model: Some(pb::upload_request::Model::Urdf(doc.into())),
            replace: false,
            ..Default::default()
        }),
    )
}

/// A DH table as text; over HTTP as a JSON object when it is JSON (else as a string).
fn upload_dh(name: &str, text: &str) -> (Http, Rpc) {
    let dh = serde_json::from_str::<Value>(text).unwrap_or_else(|_| Value::String(text.into()));
    (
        post("/v1/robots", json!({"name": name, "dh": dh})),
        Rpc::Upload(pb::UploadRequest {
            name: name.into(),
            model: Some(pb::upload_request::Model::DhJson(text.into())),
            replace: false,
            ..Default::default()
        }),
    )
}

/// An upload case: the cache name is derived from the case name.
fn urdf_case(name: &str, body: &str) -> Case {
    let doc = format!(r#"<robot name="r">{body}</robot>"#);
    case(name, upload_urdf(&cache_name(name), &doc))
}

fn dh_case(name: &str, joints: &str, extra: &str) -> Case {
    let text = format!(r#"{{"name": "d", "convention": "standard"{extra}, "joints": [{joints}]}}"#);
    case(name, upload_dh(&cache_name(name), &text))
}

/// Two links joined by a continuous joint `j` with `extra` inside the joint element.
fn two_links(extra: &str) -> String {
    format!(
        r#"<link name="a"/><link name="b"/><joint name="j" type="continuous"><parent link="a"/><child link="b"/>{extra}</joint>"#
    )
}

fn big_fk_json(bytes: usize) -> Vec<u8> {
    let mut out = b"{\"q\": [".to_vec();
    while out.len() < bytes {
        out.extend_from_slice(b"0.0,");
    }
    out.extend_from_slice(b"0.0]}");
    out
}

fn big_urdf(bytes: usize) -> String {
    let mut doc = format!(r#"<robot name="big">{}<!--"#, two_links(""));
    doc.push_str(&"x".repeat(bytes));
    doc.push_str("--></robot>");
    doc
}

fn big_fk_rpc(bytes: usize) -> Rpc {
    let values = bytes / 8 / 2 * 2;
    Rpc::Fk(fk(vec![0.0; values], (values / 2) as u32))
}

fn big_upload_rpc(bytes: usize) -> Rpc {
    upload_urdf("big_document", &big_urdf(bytes)).1
}

fn big_upload_json(bytes: usize) -> Vec<u8> {
    serde_json::to_vec(&json!({"name": "big_document", "urdf": big_urdf(bytes)})).expect("json")
}

/// Nested JSON arrays `depth` deep.
fn nested(depth: usize) -> String {
    format!("{}{}", "[".repeat(depth), "]".repeat(depth))
}

/// One numeric field of a request, with a hole `X` for the value under test.
struct NumField {
    /// What the error must name (field and index).
    names: &'static str,
    path: &'static str,
    /// The JSON body with `X` where the value goes.
    json: &'static str,
    grpc: fn(f64) -> Rpc,
}

fn numeric_fields() -> Vec<NumField> {
    vec![
        NumField {
            names: "qdot[1]",
            path: "/v1/robots/planar_2r/frame-velocity",
            json: r#"{"q": [0.3, 0.5], "qdot": [0.1, X]}"#,
            grpc: |x| {
                Rpc::FrameVelocity(pb::FrameVelocityRequest {
                    robot: "planar_2r".into(),
                    q: Q.to_vec(),
                    qdot: vec![0.1, x],
                    ..Default::default()
                })
            },
        },
        NumField {
            names: "qdot[1][0]",
            path: "/v1/robots/planar_2r/jacobian-derivative",
            json: r#"{"q": [[0.3, 0.5], [0.3, 0.5]], "qdot": [[0.1, 0.2], [X, 0.2]]}"#,
            grpc: |x| {
                Rpc::JacobianDerivative(pb::JacobianDerivativeRequest {
                    robot: "planar_2r".into(),
                    q: [Q, Q].concat(),
                    batch_size: 2,
                    qdot: vec![0.1, 0.2, x, 0.2],
                    qdot_rows: 2,
                    ..Default::default()
                })
            },
        },
        NumField {
            names: "point[2]",
            path: "/v1/robots/planar_2r/jacobian-derivative",
            json: r#"{"q": [0.3, 0.5], "qdot": [0.1, 0.2], "point": [0, 0, X]}"#,
            grpc: |x| {
                Rpc::JacobianDerivative(pb::JacobianDerivativeRequest {
                    robot: "planar_2r".into(),
                    q: Q.to_vec(),
                    qdot: vec![0.1, 0.2],
                    point: vec![0.0, 0.0, x],
                    ..Default::default()
                })
            },
        },
        NumField {
            names: "q[1]",
            path: "/v1/robots/planar_2r/fk",
            json: r#"{"q": [0.3, X]}"#,
            grpc: |x| Rpc::Fk(fk(vec![0.3, x], 0)),
        },
        NumField {
            names: "q[1][0]",
            path: "/v1/robots/planar_2r/fk",
            json: r#"{"q": [[0.3, 0.5], [X, 0.5]]}"#,
            grpc: |x| Rpc::Fk(fk(vec![0.3, 0.5, x, 0.5], 2)),
        },
        NumField {
            names: "twist[1]",
            path: "/v1/robots/planar_2r/inverse-velocity",
            json: r#"{"q": [0.3, 0.5], "rows": ["vx", "vy"], "twist": [0.1, X]}"#,
            grpc: |x| {
                Rpc::Velocity(pb::InverseVelocityRequest {
                    rows: strings(&["vx", "vy"]),
                    ..velocity(vec![0.1, x])
                })
            },
        },
        NumField {
            names: "nullspace[0]",
            path: "/v1/robots/planar_2r/inverse-velocity",
            json: r#"{"q": [0.3, 0.5], "rows": ["vx"], "twist": [0.1], "nullspace": [X, 0.0]}"#,
            grpc: |x| {
                Rpc::Velocity(pb::InverseVelocityRequest {
                    rows: strings(&["vx"]),
                    nullspace: vec![x, 0.0],
                    ..velocity(vec![0.1])
                })
            },
        },
        NumField {
            names: "damping",
            path: "/v1/robots/planar_2r/inverse-velocity",
            json: r#"{"q": [0.3, 0.5], "twist": [0, 0, 0, 1, 0, 0], "damping": X}"#,
            grpc: |x| {
                Rpc::Velocity(pb::InverseVelocityRequest {
                    damping: Some(x),
                    ..velocity(TWIST6.to_vec())
                })
            },
        },
        NumField {
            names: "rank_tolerance",
            path: "/v1/robots/planar_2r/inverse-velocity",
            json: r#"{"q": [0.3, 0.5], "twist": [0, 0, 0, 1, 0, 0], "rank_tolerance": X}"#,
            grpc: |x| {
                Rpc::Velocity(pb::InverseVelocityRequest {
                    rank_tolerance: Some(x),
                    ..velocity(TWIST6.to_vec())
                })
            },
        },
        NumField {
            names: "threshold",
            path: "/v1/robots/planar_2r/singularity",
            json: r#"{"q": [0.3, 0.5], "threshold": X}"#,
            grpc: |x| {
                Rpc::Singularity(pb::SingularityRequest {
                    robot: "planar_2r".into(),
                    q: Q.to_vec(),
                    threshold: Some(x),
                    ..Default::default()
                })
            },
        },
        NumField {
            names: "point[1]",
            path: "/v1/robots/planar_2r/jacobian",
            json: r#"{"q": [0.3, 0.5], "point": [0.0, X, 0.0]}"#,
            grpc: |x| {
                Rpc::Jacobian(pb::JacobianRequest {
                    robot: "planar_2r".into(),
                    q: Q.to_vec(),
                    point: vec![0.0, x, 0.0],
                    ..Default::default()
                })
            },
        },
        NumField {
            // Two entries: τ₁ = n_z + J_vy,1·f_y = 2.5·1e308 overflows.
            names: "wrench[2]",
            path: "/v1/robots/planar_2r/static-torque",
            json: r#"{"q": [0.3, 0.5], "wrench": [0, 0, X, 0, X, 0]}"#,
            grpc: |x| Rpc::Torque(torque(vec![0.0, 0.0, x, 0.0, x, 0.0], None)),
        },
        NumField {
            names: "gravity[2]",
            path: "/v1/robots/planar_2r/static-torque",
            json: r#"{"q": [0.3, 0.5], "gravity": [0, 0, X]}"#,
            grpc: |x| Rpc::Torque(torque(vec![], gravity_on(vec![0.0, 0.0, x]))),
        },
    ]
}

/// NaN, ±inf and 1e308 in every numeric field. JSON has no NaN or infinity: the
/// closest it can send are the tokens `NaN` and `±1e999` (a literal past f64::MAX),
/// which the JSON parser rejects naming the field.
fn numeric_cases() -> Vec<Case> {
    let values: [(&str, &str, f64); 4] = [
        ("NaN", "NaN", f64::NAN),
        ("+inf", "1e999", f64::INFINITY),
        ("-inf", "-1e999", f64::NEG_INFINITY),
        ("1e308", "1e308", 1e308),
    ];
    let mut out = Vec::new();
    for f in numeric_fields() {
        for (label, token, x) in values {
            let body = f.json.replace('X', token);
            let c = case(
                format!("{label} in {}", f.names),
                (post_text(f.path, body), (f.grpc)(x)),
            )
            .invalid(f.names);
            out.push(if x.is_finite() { c.or_finite() } else { c });
        }
    }
    out
}

/// Targets of the IK cases (planar_2r): a rigid 4×4, one with a sheared rotation and
/// one with a wrong bottom row (rows first), as JSON and flat.
const EYE4: [[f64; 4]; 4] = [
    [1.0, 0.0, 0.0, 1.2],
    [0.0, 1.0, 0.0, 0.5],
    [0.0, 0.0, 1.0, 0.0],
    [0.0, 0.0, 0.0, 1.0],
];
const SKEW4: [[f64; 4]; 4] = [
    [1.0, 0.1, 0.0, 1.2],
    [0.0, 1.0, 0.0, 0.5],
    [0.0, 0.0, 1.0, 0.0],
    [0.0, 0.0, 0.0, 1.0],
];
const BOTTOM4: [[f64; 4]; 4] = [
    [1.0, 0.0, 0.0, 1.2],
    [0.0, 1.0, 0.0, 0.5],
    [0.0, 0.0, 1.0, 0.0],
    [0.0, 0.0, 1.0, 1.0],
];
const EYE4_FLAT: [f64; 16] = [
    1.0, 0.0, 0.0, 1.2, 0.0, 1.0, 0.0, 0.5, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0,
];
const SKEW4_FLAT: [f64; 16] = [
    1.0, 0.1, 0.0, 1.2, 0.0, 1.0, 0.0, 0.5, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0,
];
const BOTTOM4_FLAT: [f64; 16] = [
    1.0, 0.0, 0.0, 1.2, 0.0, 1.0, 0.0, 0.5, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 1.0,
];

/// An IK request on planar_2r (batch_size 0 = one target).
fn ik(targets: Vec<f64>, batch_size: u32) -> pb::InverseKinematicsRequest {
    pb::InverseKinematicsRequest {
        robot: "planar_2r".into(),
        targets,
        batch_size,
        ..Default::default()
    }
}

fn cases() -> Vec<Case> {
    let ik_path = "/v1/robots/planar_2r/ik";
    let fk_path = "/v1/robots/planar_2r/fk";
    let vel_path = "/v1/robots/planar_2r/inverse-velocity";
    let jac_path = "/v1/robots/planar_2r/jacobian";
    let torque_path = "/v1/robots/planar_2r/static-torque";
    let dh_joint = r#"{"type": "revolute", "a": 1.0, "alpha": 0.0}"#;
    let mut cases = vec![
        // ---- syntax: JSON that does not parse, protobuf that does not decode
        case(
            "malformed JSON / garbage protobuf",
            (
                post_text(fk_path, "{not json"),
                Rpc::Raw(FK_PATH, vec![0xff, 0xff, 0xff, 0xff, 0xff]),
            ),
        )
        .want_http(400, "key must be a string at line 1 column 2")
        .want_grpc(Code::InvalidArgument, "invalid varint"),
        case(
            "truncated body / truncated message",
            (
                post_text(fk_path, r#"{"q": [0.3, "#),
                Rpc::Raw(FK_PATH, {
                    let mut b = fk_bytes();
                    b.truncate(b.len() - 5);
                    b
                }),
            ),
        )
        .want_http(400, "EOF while parsing")
        .want_grpc(Code::InvalidArgument, "ForwardKinematicsRequest.q"),
        case(
            "wrong type for q / wrong wire type for q",
            (
                post(fk_path, json!({"q": "0.3 0.5"})),
                Rpc::Raw(FK_PATH, {
                    let mut b = Vec::new();
                    len_field(1, b"planar_2r", &mut b);
                    tag(2, 0, &mut b); // q as a varint
                    varint(5, &mut b);
                    b
                }),
            ),
        )
        .want_http(
            400,
            "`q`: `0.3 0.5` is not a number array, an object of joint values by name, or a named state",
        )
        .want_grpc(Code::InvalidArgument, "ForwardKinematicsRequest.q"),
        case(
            "string inside q / invalid UTF-8 robot name",
            (
                post(fk_path, json!({"q": [0.3, "a"]})),
                Rpc::Raw(FK_PATH, {
                    let mut b = Vec::new();
                    len_field(1, &[0xff, 0xfe, 0x41], &mut b);
                    packed_doubles(2, &Q, &mut b);
                    b
                }),
            ),
        )
        .want_http(400, "q[1]")
        .want_grpc(Code::InvalidArgument, "ForwardKinematicsRequest.robot"),
        case(
            "wrong type for damping / wrong wire type for damping",
            (
                post(vel_path, json!({"q": Q, "twist": TWIST6, "damping": "0.1"})),
                Rpc::Raw(VELOCITY_PATH, {
                    let mut b = Vec::new();
                    len_field(1, b"planar_2r", &mut b);
                    packed_doubles(2, &Q, &mut b);
                    packed_doubles(8, &TWIST6, &mut b);
                    len_field(10, b"0.1", &mut b); // damping as a string
                    b
                }),
            ),
        )
        // The single-operation bodies once `#[serde(flatten)]`-ed their part, which lost
        // the field path (`invalid type: string "0.1", expected f64` without `damping`);
        // they spell the fields out now (src/api/http/bodies.rs, `operation_body!`).
        .want(400, Code::InvalidArgument, "damping"),
        case(
            "empty body / empty message",
            (
                post_text(fk_path, ""),
                Rpc::Raw(FK_PATH, Vec::new()),
            ),
        )
        .want_http(400, "EOF while parsing a value")
        .want_grpc(Code::InvalidArgument, "robot"),
        case(
            "body is not an object / message of another type",
            (
                post_text(fk_path, "[0.3, 0.5]"),
                Rpc::Raw(FK_PATH, {
                    // An UploadRequest {name: "planar_2r", dh_json: "{}"}: field 3 of a
                    // ForwardKinematicsRequest is batch_size, a varint.
                    let mut b = Vec::new();
                    len_field(1, b"planar_2r", &mut b);
                    len_field(3, b"{}", &mut b);
                    b
                }),
            ),
        )
        .want_http(400, "expected a JSON object")
        .want_grpc(Code::InvalidArgument, "batch_size"),
        case(
            "unknown field",
            (
                post(fk_path, json!({"q": Q, "bogus": 1})),
                Rpc::Raw(FK_PATH, {
                    let mut b = fk_bytes();
                    tag(99, 0, &mut b);
                    varint(1, &mut b);
                    b
                }),
            ),
        )
        .want_http(400, "unknown field `bogus`")
        // Protobuf skips unknown fields by design.
        .want_grpc(Code::Ok, ""),
        case(
            "duplicate key / repeated field given twice",
            (
                post_text(fk_path, r#"{"q": [0.3, 0.5], "q": [0.3, 0.5]}"#),
                Rpc::Raw(FK_PATH, {
                    // Protobuf concatenates the two q's: 4 values for a 2-DOF robot.
                    let mut b = fk_bytes();
                    packed_doubles(2, &Q, &mut b);
                    b
                }),
            ),
        )
        .want_http(400, "duplicate field `q`")
        .want_grpc(Code::InvalidArgument, "q: expected 2 values, got 4"),
        case(
            "nesting past the recursion limit",
            (
                post_text(
                    "/v1/robots",
                    format!(r#"{{"name": "deep", "dh": {}}}"#, nested(5000)),
                ),
                Rpc::Raw(FK_PATH, {
                    // An unknown field holding groups nested 200 deep (prost stops at 100).
                    let mut b = fk_bytes();
                    for _ in 0..200 {
                        tag(99, 3, &mut b);
                    }
                    for _ in 0..200 {
                        tag(99, 4, &mut b);
                    }
                    b
                }),
            ),
        )
        .want_http(400, "recursion limit exceeded")
        .want_grpc(Code::InvalidArgument, "recursion limit"),
        case(
            "unknown endpoint / unknown method",
            (
                post("/v1/robots/planar_2r/teleport", json!({"q": Q})),
                Rpc::Raw("/kinserve.v1.Kinematics/Teleport", fk_bytes()),
            ),
        )
        .want_http(404, "no such endpoint")
        // tonic answers an unknown method with UNIMPLEMENTED and an empty message.
        .want_grpc(Code::Unimplemented, ""),
        case(
            "wrong method / stream without settings",
            (
                bodiless(reqwest::Method::GET, fk_path),
                Rpc::Stream(vec![pb::StreamRequest {
                    q: Q.to_vec(),
                    ..Default::default()
                }]),
            ),
        )
        .want_http(405, "method")
        .want_grpc(Code::InvalidArgument, "settings"),
        // ---- shapes
        case(
            "missing q",
            (post(fk_path, json!({})), Rpc::Fk(fk(vec![], 0))),
        )
        .want_http(400, "missing field `q`")
        .want_grpc(Code::InvalidArgument, "q: expected 2 values, got 0"),
        case(
            "missing twist",
            (
                post(vel_path, json!({"q": Q})),
                Rpc::Velocity(velocity(vec![])),
            ),
        )
        .want_http(400, "missing field `twist`")
        .want_grpc(Code::InvalidArgument, "twist: expected 6 values, got 0"),
        case(
            "empty batch",
            (post(fk_path, json!({"q": []})), Rpc::Fk(fk(vec![], 0))),
        )
        .want_http(400, "the batch is empty")
        // batch_size = 0 is one unbatched configuration: the closest is an empty q.
        .want_grpc(Code::InvalidArgument, "q: expected 2 values, got 0"),
        case(
            "ragged batch",
            (
                post(fk_path, json!({"q": [[0.3, 0.5], [0.3]]})),
                Rpc::Fk(fk(vec![0.3, 0.5, 0.3], 2)),
            ),
        )
        .want_http(400, "ragged batch: row 1 has 1 values, row 0 has 2")
        .want_grpc(
            Code::InvalidArgument,
            "3 values do not split into batch_size = 2 rows",
        ),
        case(
            "q too short",
            (post(fk_path, json!({"q": [0.3]})), Rpc::Fk(fk(vec![0.3], 0))),
        )
        .invalid("q: expected 2 values, got 1"),
        case(
            "q rows too long",
            (
                post(fk_path, json!({"q": [[0.3, 0.5, 0.7]]})),
                Rpc::Fk(fk(vec![0.3, 0.5, 0.7], 1)),
            ),
        )
        .invalid("q[0]: expected 2 values, got 3"),
        case(
            "q nested three deep / batch_size above the values",
            (
                post(fk_path, json!({"q": [[[0.3, 0.5]]]})),
                Rpc::Fk(fk(Q.to_vec(), 4)),
            ),
        )
        .want_http(400, "q[0][0]")
        .want_grpc(Code::InvalidArgument, "batch_size = 4"),
        case(
            "numbers mixed with rows / two configurations unbatched",
            (
                post(fk_path, json!({"q": [0.3, [0.5]]})),
                Rpc::Fk(fk(vec![0.3, 0.5, 0.3, 0.5], 0)),
            ),
        )
        .want_http(400, "mixes numbers and arrays")
        .want_grpc(Code::InvalidArgument, "q: expected 2 values, got 4"),
        case(
            "empty rows",
            (
                post(fk_path, json!({"q": [[], []]})),
                Rpc::Fk(fk(vec![], 2)),
            ),
        )
        .invalid("q[0]: expected 2 values, got 0"),
        case(
            "twist rows neither 1 nor B",
            (
                post(
                    vel_path,
                    json!({"q": [Q, Q], "twist": [TWIST6, TWIST6, TWIST6]}),
                ),
                Rpc::Velocity(pb::InverseVelocityRequest {
                    q: [Q, Q].concat(),
                    batch_size: 2,
                    twist_rows: 3,
                    ..velocity([TWIST6, TWIST6, TWIST6].concat())
                }),
            ),
        )
        .invalid("twist (rows): expected 2 values, got 3"),
        case(
            "ragged twist / twist not splitting into twist_rows",
            (
                post(vel_path, json!({"q": Q, "twist": [TWIST6, [0.0]]})),
                Rpc::Velocity(pb::InverseVelocityRequest {
                    twist_rows: 2,
                    ..velocity([&TWIST6[..], &[0.0]].concat())
                }),
            ),
        )
        .want_http(400, "twist")
        .want_grpc(Code::InvalidArgument, "twist_rows = 2"),
        case(
            "twist too long",
            (
                post(vel_path, json!({"q": Q, "twist": vec![0.0; 7]})),
                Rpc::Velocity(velocity(vec![0.0; 7])),
            ),
        )
        .invalid("twist: expected 6 values, got 7"),
        case(
            "nullspace too short",
            (
                post(vel_path, json!({"q": Q, "twist": TWIST6, "nullspace": [0.1]})),
                Rpc::Velocity(pb::InverseVelocityRequest {
                    nullspace: vec![0.1],
                    ..velocity(TWIST6.to_vec())
                }),
            ),
        )
        .invalid("nullspace: expected 2 values, got 1"),
        // ---- position IK
        case(
            "IK target whose rotation is not orthonormal",
            (
                post(ik_path, json!({"targets": [EYE4, SKEW4]})),
                Rpc::Ik(ik([EYE4_FLAT, SKEW4_FLAT].concat(), 2)),
            ),
        )
        .invalid("targets[1]`: the upper-left 3×3 block is not a rotation"),
        case(
            "IK target whose bottom row is not 0 0 0 1",
            (
                post(ik_path, json!({"targets": BOTTOM4})),
                Rpc::Ik(ik(BOTTOM4_FLAT.to_vec(), 0)),
            ),
        )
        .invalid("targets`: the bottom row is [0.0, 0.0, 1.0, 1.0], not [0, 0, 0, 1]"),
        case(
            "IK quaternion far from unit length",
            (
                post(ik_path, json!({"targets": [1.0, 0.5, 0.0, 0.5, 0.0, 0.0, 0.0]})),
                Rpc::Ik(pb::InverseKinematicsRequest {
                    format: pb::PoseFormat::XyzQuat as i32,
                    ..ik(vec![1.0, 0.5, 0.0, 0.5, 0.0, 0.0, 0.0], 0)
                }),
            ),
        )
        .invalid("the quaternion [w, x, y, z] has norm 0.5, not 1"),
        case(
            "IK seeds of the wrong length",
            (
                post(ik_path, json!({"targets": EYE4, "seeds": [0.1, 0.2, 0.3]})),
                Rpc::Ik(pb::InverseKinematicsRequest {
                    seeds: vec![0.1, 0.2, 0.3],
                    ..ik(EYE4_FLAT.to_vec(), 0)
                }),
            ),
        )
        .invalid("seeds: expected 2 values, got 3"),
        case(
            "IK iterations past the cap",
            (
                post(ik_path, json!({"targets": EYE4, "max_iterations": 1001})),
                Rpc::Ik(pb::InverseKinematicsRequest {
                    max_iterations: Some(1001),
                    ..ik(EYE4_FLAT.to_vec(), 0)
                }),
            ),
        )
        .invalid("max_iterations`: 1001 exceeds the cap 1000"),
        case(
            "IK zero solutions",
            (
                post(ik_path, json!({"targets": EYE4, "solutions": 0})),
                Rpc::Ik(pb::InverseKinematicsRequest {
                    solutions: Some(0),
                    ..ik(EYE4_FLAT.to_vec(), 0)
                }),
            ),
        )
        .invalid("solutions`: must be at least 1"),
        case(
            "IK targets for an unknown frame",
            (
                post(ik_path, json!({"targets": EYE4, "frame": "nowhere"})),
                Rpc::Ik(pb::InverseKinematicsRequest {
                    frame: "nowhere".into(),
                    ..ik(EYE4_FLAT.to_vec(), 0)
                }),
            ),
        )
        .want(404, Code::NotFound, "unknown frame `nowhere`"),
        case(
            "wrench too short",
            (
                post(torque_path, json!({"q": Q, "wrench": [1.0, 2.0]})),
                Rpc::Torque(torque(vec![1.0, 2.0], None)),
            ),
        )
        .invalid("wrench: expected 6 values, got 2"),
        case(
            "gravity of two numbers",
            (
                post(torque_path, json!({"q": Q, "gravity": [0.0, -9.81]})),
                Rpc::Torque(torque(vec![], gravity_on(vec![0.0, -9.81]))),
            ),
        )
        .want_http(400, "`gravity`: expected 3 numbers, got 2")
        .want_grpc(
            Code::InvalidArgument,
            "gravity.vector: expected 3 values, got 2",
        ),
        case(
            "gravity of the wrong type / unknown gravity mode",
            (
                post(torque_path, json!({"q": Q, "gravity": "down"})),
                Rpc::Torque(torque(
                    vec![],
                    Some(pb::Gravity {
                        mode: 42,
                        vector: vec![],
                    }),
                )),
            ),
        )
        .want_http(400, "gravity")
        .want_grpc(Code::InvalidArgument, "gravity.mode"),
        case(
            "gravity switched off with a vector",
            (
                post(torque_path, json!({"q": Q, "gravity": [false, 0.0, -9.81]})),
                Rpc::Torque(torque(
                    vec![],
                    Some(pb::Gravity {
                        mode: pb::GravityMode::Off as i32,
                        vector: vec![0.0, 0.0, -9.81],
                    }),
                )),
            ),
        )
        .want_http(400, "gravity")
        .want_grpc(Code::InvalidArgument, "gravity.vector"),
        case(
            "point of two numbers",
            (
                post(jac_path, json!({"q": Q, "point": [0.0, 1.0]})),
                Rpc::Jacobian(pb::JacobianRequest {
                    robot: "planar_2r".into(),
                    q: Q.to_vec(),
                    point: vec![0.0, 1.0],
                    ..Default::default()
                }),
            ),
        )
        .invalid("point: expected 3 values, got 2"),
        case(
            "compute without a part",
            (
                post("/v1/robots/planar_2r/compute", json!({"q": Q})),
                Rpc::Compute(pb::ComputeRequest {
                    robot: "planar_2r".into(),
                    q: Q.to_vec(),
                    ..Default::default()
                }),
            ),
        )
        .invalid("ask for at least one of"),
        case(
            "input for a part not asked for",
            (
                post(
                    "/v1/robots/planar_2r/compute",
                    json!({"q": Q, "fk": {}, "twist": TWIST6}),
                ),
                Rpc::Stream(vec![pb::StreamRequest {
                    settings: Some(pb::StreamSettings {
                        robot: "planar_2r".into(),
                        fk: Some(pb::FkOptions::default()),
                        ..Default::default()
                    }),
                    q: Q.to_vec(),
                    twist: TWIST6.to_vec(),
                    ..Default::default()
                }]),
            ),
        )
        .want_http(400, "unknown field `twist`")
        .want_grpc(Code::InvalidArgument, "cannot give twist"),
        // ---- names
        case(
            "unknown robot",
            (
                post("/v1/robots/no_such_robot/fk", json!({"q": Q})),
                Rpc::Fk(pb::ForwardKinematicsRequest {
                    robot: "no_such_robot".into(),
                    ..fk(Q.to_vec(), 0)
                }),
            ),
        )
        .want(404, Code::NotFound, "unknown robot `no_such_robot`"),
        case(
            "unknown robot id",
            (
                bodiless(
                    reqwest::Method::GET,
                    &format!("/v1/robots/sha256:{}", "0".repeat(64)),
                ),
                Rpc::Get(pb::GetRequest {
                    robot: format!("sha256:{}", "0".repeat(64)),
                }),
            ),
        )
        .want(404, Code::NotFound, "unknown robot id `sha256:0000"),
        case(
            "unknown robot id (fk)",
            (
                post(&format!("/v1/robots/sha256:{}/fk", "f".repeat(64)), json!({"q": Q})),
                Rpc::Fk(pb::ForwardKinematicsRequest {
                    robot: format!("sha256:{}", "f".repeat(64)),
                    ..fk(Q.to_vec(), 0)
                }),
            ),
        )
        .want(404, Code::NotFound, "unknown robot id `sha256:ffff"),
        case(
            "empty robot name",
            (
                post("/v1/robots//fk", json!({"q": Q})),
                Rpc::Fk(pb::ForwardKinematicsRequest {
                    robot: String::new(),
                    ..fk(Q.to_vec(), 0)
                }),
            ),
        )
        .want_http(404, "unknown robot ``")
        .want_grpc(Code::InvalidArgument, "invalid argument `robot`: give a robot name or id"),
        case(
            "unknown frame (fk)",
            (
                post(fk_path, json!({"q": Q, "frames": ["tip", "nowhere"]})),
                Rpc::Fk(pb::ForwardKinematicsRequest {
                    frames: strings(&["tip", "nowhere"]),
                    ..fk(Q.to_vec(), 0)
                }),
            ),
        )
        .want(404, Code::NotFound, "unknown frame `nowhere` on robot `planar_2r`"),
        case(
            "unknown frame (inverse velocity)",
            (
                post(
                    vel_path,
                    json!({"q": Q, "frames": ["nowhere"], "twist": TWIST6}),
                ),
                Rpc::Velocity(pb::InverseVelocityRequest {
                    frames: strings(&["nowhere"]),
                    ..velocity(TWIST6.to_vec())
                }),
            ),
        )
        .want(404, Code::NotFound, "unknown frame `nowhere`"),
        case(
            "unknown frame without a wrench (static torque)",
            (
                post(torque_path, json!({"q": Q, "frame": "nowhere"})),
                Rpc::Torque(pb::StaticTorqueRequest {
                    frame: "nowhere".into(),
                    ..torque(vec![], None)
                }),
            ),
        )
        .want(404, Code::NotFound, "unknown frame `nowhere`"),
        case(
            "unknown row name",
            (
                post(jac_path, json!({"q": Q, "rows": ["vx", "speed"]})),
                Rpc::Jacobian(pb::JacobianRequest {
                    robot: "planar_2r".into(),
                    q: Q.to_vec(),
                    rows: strings(&["vx", "speed"]),
                    ..Default::default()
                }),
            ),
        )
        .invalid("rows[1]`: `speed` is not a row name"),
        case(
            "duplicate row",
            (
                post(
                    "/v1/robots/planar_2r/singularity",
                    json!({"q": Q, "rows": ["vx", "vy", "vx"]}),
                ),
                Rpc::Singularity(pb::SingularityRequest {
                    robot: "planar_2r".into(),
                    q: Q.to_vec(),
                    rows: strings(&["vx", "vy", "vx"]),
                    ..Default::default()
                }),
            ),
        )
        .invalid("rows[2]`: row `vx` repeated"),
        case(
            "empty rows list",
            (
                post(jac_path, json!({"q": Q, "rows": []})),
                Rpc::Jacobian(pb::JacobianRequest {
                    robot: "planar_2r".into(),
                    q: Q.to_vec(),
                    ..Default::default()
                }),
            ),
        )
        .want_http(400, "give at least one row")
        // An empty repeated field is "not given" in proto3: all six rows.
        .want_grpc(Code::Ok, ""),
        case(
            "unknown reference",
            (
                post(jac_path, json!({"q": Q, "reference": "world"})),
                Rpc::Jacobian(pb::JacobianRequest {
                    robot: "planar_2r".into(),
                    q: Q.to_vec(),
                    reference: 7,
                    ..Default::default()
                }),
            ),
        )
        .want_http(400, "`world` is not a reference")
        .want_grpc(Code::InvalidArgument, "7 is not a Reference"),
        case(
            "duplicate frames (fk)",
            (
                post(fk_path, json!({"q": Q, "frames": ["tip", "link1", "tip"]})),
                Rpc::Fk(pb::ForwardKinematicsRequest {
                    frames: strings(&["tip", "link1", "tip"]),
                    ..fk(Q.to_vec(), 0)
                }),
            ),
        )
        .invalid("frames[2]`: frame `tip` repeated"),
        case(
            "duplicate frames (inverse velocity)",
            (
                post(
                    vel_path,
                    json!({"q": Q, "frames": ["tip", "tip"], "rows": ["vx"], "twist": [0.1, 0.1]}),
                ),
                Rpc::Velocity(pb::InverseVelocityRequest {
                    frames: strings(&["tip", "tip"]),
                    rows: strings(&["vx"]),
                    ..velocity(vec![0.1, 0.1])
                }),
            ),
        )
        .invalid("frames[1]`: frame `tip` repeated"),
        case(
            "frame and frames both",
            (
                post(
                    vel_path,
                    json!({"q": Q, "frame": "tip", "frames": ["tip"], "twist": TWIST6}),
                ),
                Rpc::Velocity(pb::InverseVelocityRequest {
                    frame: "tip".into(),
                    frames: strings(&["tip"]),
                    ..velocity(TWIST6.to_vec())
                }),
            ),
        )
        .invalid("give `frame` or `frames`, not both"),
        case(
            "empty frames list",
            (
                post(fk_path, json!({"q": Q, "frames": []})),
                Rpc::Fk(fk(Q.to_vec(), 0)),
            ),
        )
        .want_http(400, "give at least one frame")
        // An empty repeated field is "not given" in proto3: the tips.
        .want_grpc(Code::Ok, ""),
        case(
            "no frame on a robot with several tips",
            (
                post("/v1/robots/dual_arm/jacobian", json!({"q": vec![0.0; 17]})),
                Rpc::Jacobian(pb::JacobianRequest {
                    robot: "dual_arm".into(),
                    q: vec![0.0; 17],
                    ..Default::default()
                }),
            ),
        )
        .invalid("has several tips, name a frame"),
        // ---- numbers out of range
        case(
            "negative damping",
            (
                post(vel_path, json!({"q": Q, "twist": TWIST6, "damping": -0.1})),
                Rpc::Velocity(pb::InverseVelocityRequest {
                    damping: Some(-0.1),
                    ..velocity(TWIST6.to_vec())
                }),
            ),
        )
        .invalid("`damping`: -0.1 must be >= 0"),
        case(
            "negative rank tolerance",
            (
                post(
                    vel_path,
                    json!({"q": Q, "twist": TWIST6, "rank_tolerance": -1e-6}),
                ),
                Rpc::Velocity(pb::InverseVelocityRequest {
                    rank_tolerance: Some(-1e-6),
                    ..velocity(TWIST6.to_vec())
                }),
            ),
        )
        .invalid("`rank_tolerance`: -0.000001 must be >= 0"),
        case(
            "negative threshold",
            (
                post(
                    "/v1/robots/planar_2r/singularity",
                    json!({"q": Q, "threshold": -0.1}),
                ),
                Rpc::Singularity(pb::SingularityRequest {
                    robot: "planar_2r".into(),
                    q: Q.to_vec(),
                    threshold: Some(-0.1),
                    ..Default::default()
                }),
            ),
        )
        .invalid("`threshold`: -0.1 must be >= 0"),
        case(
            "1e308 in a prismatic q (singularity)",
            (
                post(
                    "/v1/robots/stanford_arm/singularity",
                    json!({"q": [0.0, 0.3, 1e308, 0.0, 0.0, 0.0]}),
                ),
                Rpc::Singularity(pb::SingularityRequest {
                    robot: "stanford_arm".into(),
                    q: vec![0.0, 0.3, 1e308, 0.0, 0.0, 0.0],
                    ..Default::default()
                }),
            ),
        )
        .invalid("q[2]")
        .or_finite(),
        case(
            "1e308 in a prismatic q (static torque)",
            (
                post(
                    "/v1/robots/stanford_arm/static-torque",
                    json!({"q": [0.0, 0.3, 1e308, 0.0, 0.0, 0.0]}),
                ),
                Rpc::Torque(pb::StaticTorqueRequest {
                    robot: "stanford_arm".into(),
                    q: vec![0.0, 0.3, 1e308, 0.0, 0.0, 0.0],
                    ..Default::default()
                }),
            ),
        )
        .invalid("q[2]")
        .or_finite(),
        // ---- limits
        case(
            "batch over the limit",
            (
                post(fk_path, json!({"q": vec![Q; 1001]})),
                Rpc::Fk(fk(Q.repeat(1001), 1001)),
            ),
        )
        .want(
            413,
            Code::OutOfRange,
            "configurations per request exceeds the limit: 1001 > 1000",
        ),
        case(
            "batch at the limit",
            (
                post(fk_path, json!({"q": vec![Q; 1000]})),
                Rpc::Fk(fk(Q.repeat(1000), 1000)),
            ),
        )
        .accepted(),
        case(
            "absurd batch size without data",
            (
                post(fk_path, json!({"q": vec![Vec::<f64>::new(); 1001]})),
                Rpc::Fk(fk(vec![], u32::MAX)),
            ),
        )
        .want_http(413, "configurations per request exceeds the limit: 1001 > 1000")
        .want_grpc(
            Code::OutOfRange,
            "configurations per request exceeds the limit: 4294967295 > 1000",
        ),
        case(
            "absurd batch size with data",
            (
                post_text(fk_path, format!(r#"{{"q": {}}}"#, nested(2))),
                Rpc::Fk(fk(Q.to_vec(), u32::MAX)),
            ),
        )
        .want_http(400, "q[0]: expected 2 values, got 0")
        .want_grpc(Code::InvalidArgument, "do not split into batch_size = 4294967295"),
        case(
            "absurd twist_rows",
            (
                post(vel_path, json!({"q": Q, "twist": vec![Vec::<f64>::new(); 3]})),
                Rpc::Velocity(pb::InverseVelocityRequest {
                    twist_rows: u32::MAX,
                    ..velocity(vec![])
                }),
            ),
        )
        .invalid("twist[0]: expected 6 values, got 0"),
        case(
            "body / message over the limit (5 MiB)",
            (
                post_lazy(fk_path, || big_fk_json(5 * MIB)),
                Rpc::Lazy(|| big_fk_rpc(5 * MIB)),
            ),
        )
        .want_http(413, "request body exceeds the limit")
        .want_grpc(Code::OutOfRange, "message length too large"),
        case(
            "50 MB body / message",
            (
                post_lazy(fk_path, || big_fk_json(50_000_000)),
                Rpc::Lazy(|| big_fk_rpc(50_000_000)),
            ),
        )
        .want_http(413, "request body exceeds the limit")
        .want_grpc(Code::OutOfRange, "message length too large"),
        case(
            "50 MB body from an ordinary HTTP client",
            (
                Http {
                    method: reqwest::Method::POST,
                    path: fk_path.into(),
                    body: Body::LazyClient(|| big_fk_json(50_000_000)),
                },
                Rpc::Lazy(|| big_fk_rpc(50_000_000)),
            ),
        )
        .want_http(413, "request body exceeds the limit")
        .want_grpc(Code::OutOfRange, "message length too large"),
        case(
            "50 MB URDF document",
            (
                post_lazy("/v1/robots", || big_upload_json(50_000_000)),
                Rpc::Lazy(|| big_upload_rpc(50_000_000)),
            ),
        )
        .want_http(413, "request body exceeds the limit")
        .want_grpc(Code::OutOfRange, "message length too large"),
        case(
            "URDF over the model size limit (2 MB)",
            (
                post_lazy("/v1/robots", || big_upload_json(2_000_000)),
                Rpc::Lazy(|| big_upload_rpc(2_000_000)),
            ),
        )
        .want(
            413,
            Code::OutOfRange,
            "model document size (bytes) exceeds the limit",
        ),
        // ---- the model cache
        case(
            "upload without a model",
            (
                post("/v1/robots", json!({"name": "nothing"})),
                Rpc::Upload(pb::UploadRequest {
                    name: "nothing".into(),
                    model: None,
                    replace: false,
                    ..Default::default()
                }),
            ),
        )
        .invalid("give the model"),
        case(
            "upload with two models",
            (
                post(
                    "/v1/robots",
                    json!({"name": "two_models", "urdf": "<robot/>", "dh": {}}),
                ),
                Rpc::Raw(UPLOAD_PATH, {
                    // Both members of the oneof: protobuf keeps the last one (the DH table).
                    let mut b = Vec::new();
                    len_field(1, b"two_models", &mut b);
                    len_field(2, b"<robot/>", &mut b);
                    let dh = std::fs::read(common::robots_dir().join("planar_2r.dh.json"))
                        .expect("dh");
                    len_field(3, &dh, &mut b);
                    b
                }),
            ),
        )
        .want_http(400, "give `urdf` or `dh`, not both")
        .want_grpc(Code::Ok, ""),
        case("invalid robot name", upload_urdf("bad name!", "<robot/>"))
            .invalid("`bad name!` is not a valid robot name"),
        case("robot name like an id", upload_urdf("sha256:abc", "<robot/>"))
            .invalid("`sha256:abc` is not a valid robot name"),
        case(
            "replacing a bundled robot",
            upload_urdf(
                "panda",
                &format!(r#"<robot name="p">{}</robot>"#, two_links("")),
            ),
        )
        .want(
            409,
            Code::FailedPrecondition,
            "robot `panda` is bundled and cannot be replaced",
        ),
        case(
            "different content under an existing name",
            upload_urdf(
                "bad_input_existing",
                &std::fs::read_to_string(common::robots_dir().join("planar_3r.urdf"))
                    .expect("urdf"),
            ),
        )
        .want(
            409,
            Code::AlreadyExists,
            "robot `bad_input_existing` already exists with different content",
        ),
        case(
            "deleting a bundled robot",
            (
                bodiless(reqwest::Method::DELETE, "/v1/robots/panda"),
                Rpc::Delete(pb::DeleteRequest {
                    robot: "panda".into(),
                }),
            ),
        )
        .want(
            409,
            Code::FailedPrecondition,
            "robot `panda` is bundled and cannot be deleted",
        ),
        case(
            "deleting an unknown robot",
            (
                bodiless(reqwest::Method::DELETE, "/v1/robots/no_such_robot"),
                Rpc::Delete(pb::DeleteRequest {
                    robot: "no_such_robot".into(),
                }),
            ),
        )
        .want(404, Code::NotFound, "unknown robot `no_such_robot`"),
        // ---- malformed and hostile URDFs
        case(
            "URDF: truncated XML",
            upload_urdf(
                "truncated",
                r#"<robot name="r"><link name="a"/><link name="b"/><joint name="j" type="revolute"><parent link="a"/><chi"#,
            ),
        )
        .invalid("invalid URDF: XML:"),
        case("URDF: not XML", upload_urdf("not_xml", "hello"))
            .invalid("invalid URDF: XML: unknown token at 1:1"),
        case("URDF: empty document", upload_urdf("empty", ""))
            .invalid("invalid URDF: XML: the document does not have a root node"),
        case(
            "URDF: entity expansion (billion laughs)",
            upload_urdf(
                "laughs",
                concat!(
                    r#"<?xml version="1.0"?><!DOCTYPE r [<!ENTITY a "aaaaaaaaaa">"#,
                    r#"<!ENTITY b "&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;"><!ENTITY c "&b;&b;&b;&b;&b;&b;&b;&b;&b;&b;">"#,
                    r#"<!ENTITY d "&c;&c;&c;&c;&c;&c;&c;&c;&c;&c;"><!ENTITY e "&d;&d;&d;&d;&d;&d;&d;&d;&d;&d;">"#,
                    r#"<!ENTITY f "&e;&e;&e;&e;&e;&e;&e;&e;&e;&e;"><!ENTITY g "&f;&f;&f;&f;&f;&f;&f;&f;&f;&f;">]>"#,
                    r#"<robot name="&g;"><link name="a"/></robot>"#
                ),
            ),
        )
        .invalid("DTD"),
        case(
            "URDF: external entity",
            upload_urdf(
                "xxe",
                r#"<?xml version="1.0"?><!DOCTYPE r [<!ENTITY x SYSTEM "file:///etc/passwd">]><robot name="r"><link name="&x;"/></robot>"#,
            ),
        )
        .invalid("DTD"),
        case(
            "URDF: elements nested 50000 deep",
            upload_urdf(
                "deep_xml",
                &format!(
                    r#"<robot name="r">{}{}{}</robot>"#,
                    "<x>".repeat(50_000),
                    "</x>".repeat(50_000),
                    two_links("")
                ),
            ),
        )
        // Unknown elements are not kinematics: ignored, without a stack overflow.
        .want(201, Code::Ok, ""),
        case(
            "URDF: xacro",
            upload_urdf(
                "xacro",
                r#"<robot name="r" xmlns:xacro="http://www.ros.org/wiki/xacro"><xacro:property name="x" value="1"/><link name="a"/></robot>"#,
            ),
        )
        .invalid("uses xacro"),
        case(
            "URDF: root element not <robot>",
            upload_urdf("model", r#"<model name="r"><link name="a"/></model>"#),
        )
        .invalid("the root element is <model>, expected <robot>"),
        urdf_case(
            "URDF: cycle",
            r#"<link name="a"/><link name="b"/><joint name="j1" type="continuous"><parent link="a"/><child link="b"/></joint><joint name="j2" type="continuous"><parent link="b"/><child link="a"/></joint>"#,
        )
        .invalid("the links a <- b form a cycle"),
        urdf_case(
            "URDF: cycle beside the tree",
            r#"<link name="a"/><link name="b"/><link name="c"/><joint name="j1" type="continuous"><parent link="b"/><child link="c"/></joint><joint name="j2" type="continuous"><parent link="c"/><child link="b"/></joint>"#,
        )
        .invalid("links not connected to the root `a` (a cycle): b, c"),
        urdf_case(
            "URDF: joint from a link to itself",
            r#"<link name="a"/><joint name="j" type="continuous"><parent link="a"/><child link="a"/></joint>"#,
        )
        .invalid("joint `j` connects link `a` to itself"),
        urdf_case(
            "URDF: two roots",
            &format!(r#"{}<link name="c"/>"#, two_links("")),
        )
        .invalid("several root links (links without a parent joint): a, c"),
        urdf_case(
            "URDF: dangling link",
            r#"<link name="a"/><joint name="j" type="continuous"><parent link="a"/><child link="ghost"/></joint>"#,
        )
        .invalid("joint `j` has child link `ghost`, which does not exist"),
        urdf_case(
            "URDF: link with two parents",
            r#"<link name="a"/><link name="b"/><link name="c"/><joint name="j1" type="continuous"><parent link="a"/><child link="c"/></joint><joint name="j2" type="continuous"><parent link="b"/><child link="c"/></joint>"#,
        )
        .invalid("link `c` has two parents: joints `j1` and `j2`"),
        urdf_case(
            "URDF: NaN origin",
            &two_links(r#"<origin xyz="0 NaN 0"/>"#),
        )
        .invalid("joint `j` origin xyz: `NaN` is not a finite number"),
        urdf_case(
            "URDF: infinite origin rpy",
            &two_links(r#"<origin rpy="0 0 -inf"/>"#),
        )
        .invalid("joint `j` origin rpy: `-inf` is not a finite number"),
        urdf_case(
            "URDF: 1e308 origin",
            r#"<link name="a"/><link name="b"/><link name="c"><inertial><mass value="1"/></inertial></link><joint name="j1" type="continuous"><parent link="a"/><child link="b"/></joint><joint name="j2" type="continuous"><origin xyz="1e308 1e308 0"/><parent link="b"/><child link="c"/></joint>"#,
        )
        .invalid("1e308")
        .or_finite(),
        urdf_case("URDF: NaN axis", &two_links(r#"<axis xyz="0 0 nan"/>"#))
            .invalid("joint `j` axis xyz: `nan` is not a finite number"),
        urdf_case("URDF: zero axis", &two_links(r#"<axis xyz="0 0 0"/>"#))
            .invalid("joint `j` has a zero axis"),
        urdf_case(
            "URDF: unknown joint type",
            r#"<link name="a"/><link name="b"/><joint name="j" type="spherical"><parent link="a"/><child link="b"/></joint>"#,
        )
        .invalid("joint `j` has unsupported type `spherical`"),
        // A floating joint loads (a free-flyer, served: floating.rs); one mimicking it is refused.
        urdf_case(
            "URDF: a joint mimicking a floating joint",
            r#"<link name="a"/><link name="b"/><link name="c"/><joint name="j" type="floating"><parent link="a"/><child link="b"/></joint><joint name="m" type="continuous"><parent link="b"/><child link="c"/><mimic joint="j"/></joint>"#,
        )
        .invalid("mimics `j`, a ball or floating joint"),
        urdf_case(
            "URDF: joint without a type",
            r#"<link name="a"/><link name="b"/><joint name="j"><parent link="a"/><child link="b"/></joint>"#,
        )
        .invalid("joint `j` has no `type` attribute"),
        urdf_case(
            "URDF: revolute joint without limits",
            r#"<link name="a"/><link name="b"/><joint name="j" type="revolute"><parent link="a"/><child link="b"/></joint>"#,
        )
        .invalid("joint `j` (revolute) has no <limit>"),
        urdf_case(
            "URDF: lower limit above upper",
            r#"<link name="a"/><link name="b"/><joint name="j" type="prismatic"><limit lower="1" upper="-1"/><parent link="a"/><child link="b"/></joint>"#,
        )
        .invalid("joint `j` has lower limit 1 > upper limit -1"),
        urdf_case(
            "URDF: NaN limit",
            r#"<link name="a"/><link name="b"/><joint name="j" type="revolute"><limit lower="NaN" upper="1"/><parent link="a"/><child link="b"/></joint>"#,
        )
        .invalid("joint `j` <limit> `lower`: `NaN` is not a finite number"),
        urdf_case(
            "URDF: negative mass",
            &format!(
                r#"<link name="z"><inertial><mass value="-1"/></inertial></link><joint name="jz" type="fixed"><parent link="z"/><child link="a"/></joint>{}"#,
                two_links("")
            ),
        )
        .invalid("link `z` inertial: negative mass -1"),
        urdf_case(
            "URDF: infinite inertia",
            &format!(
                r#"<link name="z"><inertial><mass value="1"/><inertia ixx="inf"/></inertial></link><joint name="jz" type="fixed"><parent link="z"/><child link="a"/></joint>{}"#,
                two_links("")
            ),
        )
        .invalid("link `z` inertial <inertia> `ixx`: `inf` is not a finite number"),
        urdf_case("URDF: no joints", r#"<link name="a"/>"#)
            .invalid("the robot has no actuated joints"),
        urdf_case(
            "URDF: duplicate link",
            &format!(r#"{}<link name="b"/>"#, two_links("")),
        )
        .invalid("duplicate link `b`"),
        urdf_case(
            "URDF: mimic of a missing joint",
            r#"<link name="a"/><link name="b"/><link name="c"/><joint name="j" type="continuous"><parent link="a"/><child link="b"/></joint><joint name="m" type="continuous"><mimic joint="ghost"/><parent link="b"/><child link="c"/></joint>"#,
        )
        .invalid("joint `m` mimics `ghost`"),
        urdf_case(
            "URDF: mimic cycle",
            r#"<link name="a"/><link name="b"/><link name="c"/><link name="d"/><joint name="j" type="continuous"><parent link="a"/><child link="b"/></joint><joint name="m1" type="continuous"><mimic joint="m2"/><parent link="b"/><child link="c"/></joint><joint name="m2" type="continuous"><mimic joint="m1"/><parent link="c"/><child link="d"/></joint>"#,
        )
        .invalid("mimic joints form a cycle"),
        // ---- DH tables
        dh_case(
            "DH: missing alpha",
            r#"{"type": "revolute", "a": 1.0, "d": 0.0}"#,
            "",
        )
        .invalid("invalid DH table: missing field `alpha`"),
        dh_case("DH: missing type", r#"{"a": 1.0, "alpha": 0.0}"#, "")
            .invalid("invalid DH table: missing field `type`"),
        dh_case(
            "DH: NaN entry",
            r#"{"type": "revolute", "a": NaN, "alpha": 0.0}"#,
            "",
        )
        // serde_json has no NaN: the parser rejects the token (by position only).
        .invalid("invalid DH table: expected value at line 1 column"),
        dh_case(
            "DH: infinite entry",
            r#"{"type": "revolute", "a": 1.0, "alpha": -1e999}"#,
            "",
        )
        .invalid("invalid DH table: number out of range at line 1 column"),
        dh_case(
            "DH: 1e308 entry",
            r#"{"type": "revolute", "a": 1e308, "alpha": 0.0}"#,
            "",
        )
        .invalid("1e308")
        .or_finite(),
        dh_case("DH: no joints", "", "").invalid("invalid DH table: the table has no joints"),
        case(
            "DH: unknown convention",
            upload_dh(
                "dh_weird",
                &format!(r#"{{"name": "d", "convention": "weird", "joints": [{dh_joint}]}}"#),
            ),
        )
        .invalid("unknown variant `weird`, expected `standard` or `modified`"),
        dh_case(
            "DH: base not a rigid transform",
            dh_joint,
            r#", "base": [[2,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]"#,
        )
        .invalid("`base` is not a rigid transform"),
        dh_case(
            "DH: tool row of three numbers",
            dh_joint,
            r#", "tool": [[1,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]"#,
        )
        .invalid("invalid length 3, expected an array of length 4"),
        dh_case(
            "DH: revolute joint with theta",
            r#"{"type": "revolute", "a": 1.0, "alpha": 0.0, "theta": 0.1}"#,
            "",
        )
        .invalid("joint 1 (`j1`) is revolute"),
        dh_case(
            "DH: prismatic joint without limits",
            r#"{"type": "prismatic", "a": 1.0, "alpha": 0.0}"#,
            "",
        )
        .invalid("joint 1 (`j1`) is prismatic and needs `lower` and `upper`"),
        dh_case(
            "DH: one limit only",
            r#"{"type": "revolute", "a": 1.0, "alpha": 0.0, "lower": -1.0}"#,
            "",
        )
        .invalid("joint 1 (`j1`): give both `lower` and `upper` or neither"),
        dh_case(
            "DH: negative mass",
            r#"{"type": "revolute", "a": 1.0, "alpha": 0.0, "mass": -2.0}"#,
            "",
        )
        .invalid("joint 1 (`j1`) has a negative mass -2"),
        dh_case(
            "DH: entry of the wrong type",
            r#"{"type": "revolute", "a": "one", "alpha": 0.0}"#,
            "",
        )
        .invalid("invalid type: string \"one\", expected f64"),
        dh_case(
            "DH: unknown entry",
            r#"{"type": "revolute", "a": 1.0, "alpha": 0.0, "bogus": 1}"#,
            "",
        )
        .invalid("unknown field `bogus`"),
        // The table has no free-form member, so nesting is refused at the first level.
        case("DH: deeply nested document", upload_dh("dh_deep", &nested(5000)))
            .invalid("invalid DH table: invalid type: sequence"),
        case("DH: not JSON", upload_dh("dh_not_json", "{not json"))
            .invalid("invalid DH table: key must be a string"),
    ];
    let numeric = numeric_cases();
    cases.extend(numeric);
    cases
}

// ---------------------------------------------------------------- checks

/// Every JSON `null` outside `condition_number` (where it means +inf, documented) is a
/// NaN or Inf that the serialiser hid.
fn json_nulls(v: &Value, path: &str, out: &mut Vec<String>) {
    match v {
        Value::Null => out.push(path.to_string()),
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                json_nulls(x, &format!("{path}[{i}]"), out);
            }
        }
        Value::Object(o) => {
            for (k, x) in o {
                // condition_number is null (+inf) when σ_min = 0, documented, as are the
                // static torque's payload_capacity and capacity_joint when no joint bounds
                // the capacity; `lower`, `upper`, `velocity_limit` and `effort_limit` of a
                // robot description are null for unlimited joints, `limiting_joint` when no
                // limit binds.
                let nullable = [
                    "lower",
                    "upper",
                    "velocity_limit",
                    "effort_limit",
                    "limiting_joint",
                    "payload_capacity",
                    "capacity_joint",
                ];
                if k == "condition_number" || (x.is_null() && nullable.contains(&k.as_str())) {
                    continue;
                }
                let p = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                json_nulls(x, &p, out);
            }
        }
        _ => {}
    }
}

fn grpc_non_finite(numbers: &[(String, f64)]) -> Vec<String> {
    numbers
        .iter()
        .filter(|(name, v)| {
            let documented_inf =
                name.starts_with("singularity.condition_number") && *v == f64::INFINITY;
            !v.is_finite() && !documented_inf
        })
        .map(|(name, v)| format!("{name} = {v}"))
        .collect()
}

/// A compute of every part on a robot, for both transports.
fn compute_all(robot: &str, dof: usize, frame: &str) -> (Value, pb::ComputeRequest) {
    let q = vec![0.3; dof];
    let body = json!({
        "q": q, "fk": {}, "jacobian": {"frame": frame}, "singularity": {"frame": frame},
        "static_torque": {"frame": frame, "wrench": [0.1, 0.2, 0.3, 1.0, 2.0, 3.0], "gravity": true},
        "inverse_velocity": {"frame": frame, "twist": TWIST6},
    });
    let req = pb::ComputeRequest {
        robot: robot.into(),
        q,
        fk: Some(pb::FkOptions::default()),
        jacobian: Some(pb::JacobianOptions {
            frame: frame.into(),
            ..Default::default()
        }),
        singularity: Some(pb::SingularityOptions {
            frame: frame.into(),
            ..Default::default()
        }),
        static_torque: Some(pb::StaticTorqueOptions {
            frame: frame.into(),
            wrench: vec![0.1, 0.2, 0.3, 1.0, 2.0, 3.0],
            gravity: Some(pb::Gravity {
                mode: pb::GravityMode::On as i32,
                vector: vec![],
            }),
            ..Default::default()
        }),
        inverse_velocity: Some(pb::InverseVelocityOptions {
            frame: frame.into(),
            twist: TWIST6.to_vec(),
            ..Default::default()
        }),
        ..Default::default()
    };
    (body, req)
}

/// What one transport did with a case.
enum Outcome {
    /// Accepted; the problems found in the answer (empty = every number finite).
    Accepted(Vec<String>),
    /// Rejected with this status/code and message.
    Rejected(String, String),
}

async fn run_http(c: &Clients, case: &Case) -> Result<Outcome, String> {
    let (status, body) = send_http(c, &case.http).await?;
    if !(200..300).contains(&status) {
        let msg = body["error"]["message"].as_str().unwrap_or_default();
        let mut problems = String::new();
        if !body["error"]["code"].is_string() || body["error"]["message"].as_str().is_none() {
            problems = format!(" (no {{\"error\": {{code, message}}}} body: {body})");
        }
        return Ok(Outcome::Rejected(
            status.to_string(),
            format!("{msg}{problems}"),
        ));
    }
    let mut nulls = Vec::new();
    json_nulls(&body, "", &mut nulls);
    let mut bad: Vec<String> = nulls.iter().map(|p| format!("null at {p}")).collect();
    // An accepted upload: compute every part on the new robot too.
    if case.http.path == "/v1/robots" && case.http.method == reqwest::Method::POST {
        let name = body["name"].as_str().unwrap_or_default();
        let dof = body["dof"].as_u64().unwrap_or(0) as usize;
        let frame = body["tips"][0].as_str().unwrap_or_default();
        let (req, _) = compute_all(name, dof, frame);
        let (st, answer) = send_http(c, &post(&format!("/v1/robots/{name}/compute"), req)).await?;
        if st != 200 {
            bad.push(format!("compute on the uploaded robot: {st} {answer}"));
        }
        let mut nulls = Vec::new();
        json_nulls(&answer, "compute", &mut nulls);
        bad.extend(nulls.iter().map(|p| format!("null at {p}")));
    }
    Ok(Outcome::Accepted(bad))
}

async fn run_grpc(c: &Clients, case: Case) -> Result<Outcome, String> {
    let rpc = case.grpc;
    let answer = match within("gRPC", call_grpc(c, rpc)).await? {
        Ok(a) => a,
        Err(s) => {
            return Ok(Outcome::Rejected(
                format!("{:?}", s.code()),
                s.message().to_string(),
            ));
        }
    };
    let mut bad = grpc_non_finite(&answer.numbers);
    if let Some(d) = &answer.uploaded {
        let frame = d.tips.first().cloned().unwrap_or_default();
        let (_, req) = compute_all(&d.name, d.dof as usize, &frame);
        let mut kin = c.kin.clone();
        match within("gRPC compute", kin.compute(req)).await? {
            Ok(r) => bad.extend(grpc_non_finite(&compute_numbers(&r.into_inner()))),
            Err(s) => bad.push(format!("compute on the uploaded robot: {s:?}")),
        }
    }
    Ok(Outcome::Accepted(bad))
}

/// Checks one side's outcome against the expectation; `None` when it is right.
fn judge(
    outcome: &Outcome,
    accept: bool,
    want: &str,
    says: &str,
    or_finite: bool,
) -> Option<String> {
    match outcome {
        Outcome::Accepted(bad) if accept || or_finite => {
            (!bad.is_empty()).then(|| format!("accepted with non-finite numbers: {bad:?}"))
        }
        Outcome::Accepted(_) => Some(format!("accepted, expected {want} `{says}`")),
        Outcome::Rejected(got, msg) if accept => {
            Some(format!("expected success, got {got} `{msg}`"))
        }
        Outcome::Rejected(got, msg) => {
            if got != want {
                Some(format!("got {got} `{msg}`, expected {want} `{says}`"))
            } else if !msg.contains(says) {
                Some(format!("{got}: message `{msg}` does not contain `{says}`"))
            } else {
                None
            }
        }
    }
}

/// Health and a valid FK on both transports.
async fn still_serving(c: &Clients) -> Result<(), String> {
    let want = 0.3f64.cos() + 0.8 * (0.3f64 - 1.1).cos();
    let (st, body) = send_http(c, &bodiless(reqwest::Method::GET, "/healthz")).await?;
    if st != 200 || body["status"] != "ok" {
        return Err(format!("HTTP /healthz: {st} {body}"));
    }
    let (st, body) = send_http(
        c,
        &post("/v1/robots/planar_2r/fk", json!({"q": [0.3, -1.1]})),
    )
    .await?;
    let x = body["poses"][0][0][3].as_f64().unwrap_or(f64::NAN);
    if st != 200 || (x - want).abs() > 1e-12 {
        return Err(format!("HTTP FK: {st} {body}"));
    }
    let mut health = c.health.clone();
    let h = within(
        "gRPC health",
        health.check(HealthCheckRequest {
            service: "kinserve.v1.Kinematics".into(),
        }),
    )
    .await?
    .map_err(|s| format!("gRPC health: {s:?}"))?
    .into_inner();
    if h.status != ServingStatus::Serving as i32 {
        return Err(format!("gRPC health: {h:?}"));
    }
    let mut kin = c.kin.clone();
    let r = within("gRPC FK", kin.forward_kinematics(fk(vec![0.3, -1.1], 0)))
        .await?
        .map_err(|s| format!("gRPC FK: {s:?}"))?
        .into_inner();
    let x = r.fk.map_or(f64::NAN, |f| f.poses[3]);
    if (x - want).abs() > 1e-12 {
        return Err(format!("gRPC FK: x = {x}, expected {want}"));
    }
    Ok(())
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_bad_input_is_refused_on_both_transports_and_the_server_keeps_serving() {
    let running = server().await;
    let c = clients(&running).await;
    // An uploaded robot for the "different content under an existing name" case.
    let (st, b) = send_http(
        &c,
        &upload_urdf(
            "bad_input_existing",
            &std::fs::read_to_string(common::robots_dir().join("planar_2r.urdf")).expect("urdf"),
        )
        .0,
    )
    .await
    .expect("upload");
    assert_eq!(st, 201, "{b}");

    let table = cases();
    let names: BTreeSet<&str> = table.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names.len(), table.len(), "case names are unique");
    assert_eq!(
        table.len(),
        KINDS,
        "kinds of bad input in the table (update KINDS and the README together)"
    );
    let total = table.len();

    let mut failures = Vec::new();
    for case in table {
        let name = case.name.clone();
        let http = match run_http(&c, &case).await {
            Ok(o) => Some(o),
            Err(e) => {
                failures.push(format!("{name} (HTTP): {e}"));
                None
            }
        };
        let (status, http_says) = (case.status.to_string(), case.http_says);
        let http_accept = (200..300).contains(&case.status);
        let (code, grpc_says) = (format!("{:?}", case.code), case.grpc_says);
        let grpc_accept = case.code == Code::Ok;
        let or_finite = case.or_finite;
        let grpc = match run_grpc(&c, case).await {
            Ok(o) => Some(o),
            Err(e) => {
                failures.push(format!("{name} (gRPC): {e}"));
                None
            }
        };
        if let Some(o) = &http
            && let Some(e) = judge(o, http_accept, &status, http_says, or_finite)
        {
            failures.push(format!("{name} (HTTP): {e}"));
        }
        if let Some(o) = &grpc
            && let Some(e) = judge(o, grpc_accept, &code, grpc_says, or_finite)
        {
            failures.push(format!("{name} (gRPC): {e}"));
        }
        if or_finite
            && let (Some(h), Some(g)) = (&http, &grpc)
            && matches!(h, Outcome::Accepted(_)) != matches!(g, Outcome::Accepted(_))
        {
            failures.push(format!(
                "{name}: one transport accepts, the other rejects (must be consistent)"
            ));
        }
        if let Err(e) = still_serving(&c).await {
            failures.push(format!("{name}: the server stopped serving: {e}"));
        }
    }
    eprintln!("{total} kinds of bad input, each on HTTP and gRPC");
    assert!(
        failures.is_empty(),
        "{} failures:\n  {}",
        failures.len(),
        failures.join("\n  ")
    );
    running.shutdown().await.expect("shutdown");
}

// ---------------------------------------------------------------- singular outputs

/// A configuration at or near a singularity (or just an awkward one).
struct Probe {
    what: &'static str,
    robot: &'static str,
    q: Vec<f64>,
    frame: &'static str,
    /// Rows of the task (None = all six).
    rows: Option<Vec<&'static str>>,
    /// The expected `singular` flag, when known.
    singular: Option<bool>,
}

fn probes() -> Vec<Probe> {
    let chain = common::bundled("long_chain_32.urdf");
    let mut rng = common::rng(32);
    let ur = |q5: f64| vec![0.0, -1.2, 1.5, -1.9, q5, 0.3];
    vec![
        Probe {
            what: "planar 2R stretched (q2 = 0)",
            robot: "planar_2r",
            q: vec![0.4, 0.0],
            frame: "tip",
            rows: Some(vec!["vx", "vy"]),
            singular: Some(true),
        },
        Probe {
            what: "planar 2R nearly stretched (q2 = 1e-9)",
            robot: "planar_2r",
            q: vec![0.4, 1e-9],
            frame: "tip",
            rows: Some(vec!["vx", "vy"]),
            singular: Some(true),
        },
        Probe {
            what: "planar 2R folded (q2 = π)",
            robot: "planar_2r",
            q: vec![0.4, std::f64::consts::PI],
            frame: "tip",
            rows: Some(vec!["vx", "vy"]),
            singular: Some(true),
        },
        Probe {
            what: "planar 2R stretched, all six rows",
            robot: "planar_2r",
            q: vec![0.4, 0.0],
            frame: "tip",
            rows: None,
            singular: None,
        },
        Probe {
            what: "UR5e wrist singularity (q5 = 0)",
            robot: "ur5e",
            q: ur(0.0),
            frame: "tool0",
            rows: None,
            singular: Some(true),
        },
        Probe {
            what: "UR5e near the wrist singularity (q5 = 1e-9)",
            robot: "ur5e",
            q: ur(1e-9),
            frame: "tool0",
            rows: None,
            singular: Some(true),
        },
        Probe {
            what: "UR5e at q = 0 (elbow stretched)",
            robot: "ur5e",
            q: vec![0.0; 6],
            frame: "tool0",
            rows: None,
            singular: Some(true),
        },
        Probe {
            what: "UR5e DH table at the wrist singularity",
            robot: "ur5e_dh",
            q: ur(0.0),
            frame: "tool0",
            rows: None,
            singular: Some(true),
        },
        Probe {
            what: "Panda at q = 0 (joints 1, 3, 5, 7 aligned)",
            robot: "panda",
            q: vec![0.0; 8],
            frame: "panda_link8",
            rows: None,
            singular: Some(true),
        },
        Probe {
            what: "long_chain_32 random",
            robot: "long_chain_32",
            q: common::random_q(&chain, &mut rng),
            frame: "tip",
            rows: None,
            singular: None,
        },
    ]
}

fn num(v: &Value, what: &str) -> Result<f64, String> {
    v.as_f64()
        .ok_or_else(|| format!("{what}: not a number: {v}"))
}

/// A unit twist with every component non-zero, m values.
fn unit_twist(m: usize) -> Vec<f64> {
    let raw: Vec<f64> = (0..m).map(|i| 1.0 + i as f64 * 0.37).collect();
    let norm = raw.iter().map(|x| x * x).sum::<f64>().sqrt();
    raw.iter().map(|x| x / norm).collect()
}

async fn check_probe(c: &Clients, p: &Probe) -> Vec<String> {
    let mut bad = Vec::new();
    let rows: Vec<String> = p
        .rows
        .clone()
        .map(|r| strings(&r))
        .unwrap_or_else(|| strings(&["wx", "wy", "wz", "vx", "vy", "vz"]));
    let m = rows.len();
    let n = p.q.len();
    let full = m.min(n);
    let twist = unit_twist(m);
    for damping in [None, Some(0.01)] {
        let tag = format!(
            "{} ({})",
            p.what,
            damping.map_or("undamped".to_string(), |d| format!("damping {d}"))
        );
        let mut body = json!({
            "q": p.q, "fk": {}, "jacobian": {"frame": p.frame, "rows": rows},
            "singularity": {"frame": p.frame, "rows": rows},
            "static_torque": {"frame": p.frame, "wrench": [0.1, 0.2, 0.3, 1.0, 2.0, 3.0], "gravity": true},
            "inverse_velocity": {"frame": p.frame, "rows": rows, "twist": twist},
        });
        if let Some(d) = damping {
            body["inverse_velocity"]["damping"] = json!(d);
        }
        let (st, h) =
            match send_http(c, &post(&format!("/v1/robots/{}/compute", p.robot), body)).await {
                Ok(r) => r,
                Err(e) => {
                    bad.push(format!("{tag} HTTP: {e}"));
                    continue;
                }
            };
        if st != 200 {
            bad.push(format!("{tag} HTTP: {st} {h}"));
            continue;
        }
        let req = pb::ComputeRequest {
            robot: p.robot.into(),
            q: p.q.clone(),
            fk: Some(pb::FkOptions::default()),
            jacobian: Some(pb::JacobianOptions {
                frame: p.frame.into(),
                rows: rows.clone(),
                ..Default::default()
            }),
            singularity: Some(pb::SingularityOptions {
                frame: p.frame.into(),
                rows: rows.clone(),
                ..Default::default()
            }),
            static_torque: Some(pb::StaticTorqueOptions {
                frame: p.frame.into(),
                wrench: vec![0.1, 0.2, 0.3, 1.0, 2.0, 3.0],
                gravity: Some(pb::Gravity {
                    mode: pb::GravityMode::On as i32,
                    vector: vec![],
                }),
                ..Default::default()
            }),
            inverse_velocity: Some(pb::InverseVelocityOptions {
                frame: p.frame.into(),
                rows: rows.clone(),
                twist: twist.clone(),
                damping,
                ..Default::default()
            }),
            ..Default::default()
        };
        let mut kin = c.kin.clone();
        let g = match within("gRPC", kin.compute(req)).await {
            Ok(Ok(r)) => r.into_inner(),
            Ok(Err(s)) => {
                bad.push(format!("{tag} gRPC: {s:?}"));
                continue;
            }
            Err(e) => {
                bad.push(format!("{tag} gRPC: {e}"));
                continue;
            }
        };
        let mut nulls = Vec::new();
        json_nulls(&h, "", &mut nulls);
        bad.extend(nulls.iter().map(|p| format!("{tag} HTTP: null at {p}")));
        bad.extend(
            grpc_non_finite(&compute_numbers(&g))
                .iter()
                .map(|e| format!("{tag} gRPC: {e}")),
        );
        if let Err(e) = check_numbers(p, &h, &g, damping, full) {
            bad.push(format!("{tag}: {e}"));
        }
    }
    bad
}

/// Condition number, singular flag, rank and the size of q̇ on both transports.
fn check_numbers(
    p: &Probe,
    h: &Value,
    g: &pb::ComputeResponse,
    damping: Option<f64>,
    full: usize,
) -> Result<(), String> {
    let (hs, gs) = (
        &h["singularity"],
        g.singularity.as_ref().ok_or("gRPC: no singularity")?,
    );
    let (hv, gv) = (
        &h["inverse_velocity"],
        g.inverse_velocity
            .as_ref()
            .ok_or("gRPC: no inverse_velocity")?,
    );
    let singular = hs["singular"].as_bool().ok_or("HTTP: singular")?;
    if gs.singular != [singular] {
        return Err(format!("singular: HTTP {singular}, gRPC {:?}", gs.singular));
    }
    if let Some(want) = p.singular
        && singular != want
    {
        return Err(format!(
            "singular = {singular}, expected {want} (σ = {})",
            hs["singular_values"]
        ));
    }
    // condition_number: null in JSON ⇔ +inf in gRPC; huge at a singularity.
    let gcond = gs.condition_number.first().copied().unwrap_or(f64::NAN);
    match &hs["condition_number"] {
        Value::Null => {
            if gcond != f64::INFINITY {
                return Err(format!(
                    "condition_number: JSON null but gRPC {gcond} (expected +inf)"
                ));
            }
        }
        v => {
            let hc = num(v, "condition_number")?;
            if hc.to_bits() != gcond.to_bits() {
                return Err(format!("condition_number: HTTP {hc}, gRPC {gcond}"));
            }
            if singular && hc < 1e3 {
                return Err(format!(
                    "condition_number {hc} at a singularity (threshold 1e-3)"
                ));
            }
        }
    }
    let sv: Vec<f64> = gs.singular_values.clone();
    let (s1, smin) = (
        sv.first().copied().unwrap_or(0.0),
        sv.last().copied().unwrap_or(0.0),
    );
    let rank = hv["rank"].as_u64().ok_or("HTTP: rank")? as usize;
    if gv.rank != [rank as u32] {
        return Err(format!("rank: HTTP {rank}, gRPC {:?}", gv.rank));
    }
    let qdot: Vec<f64> = hv["qdot"]
        .as_array()
        .ok_or("HTTP: qdot")?
        .iter()
        .map(|x| num(x, "qdot"))
        .collect::<Result<_, _>>()?;
    if qdot
        .iter()
        .zip(&gv.qdot)
        .any(|(a, b)| a.to_bits() != b.to_bits())
    {
        return Err(format!("qdot: HTTP {qdot:?}, gRPC {:?}", gv.qdot));
    }
    let largest = qdot.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    let residual = num(&hv["residual"], "residual")?;
    match damping {
        None => {
            // The pseudo-inverse truncates σ < 1e-6·σ₁: the rank says so and q̇ stays
            // bounded instead of growing like 1/σ_min.
            if smin < 1e-6 * s1 && rank >= full {
                return Err(format!(
                    "σ_min = {smin} < 1e-6·σ₁ = {} but rank {rank} = full {full}",
                    1e-6 * s1
                ));
            }
            if p.singular == Some(true) {
                if rank >= full {
                    return Err(format!("rank {rank} at a singularity (full {full})"));
                }
                if largest >= 1e3 {
                    return Err(format!(
                        "max |q̇| = {largest} for a unit twist at a singularity"
                    ));
                }
                if residual > 1.0 + 1e-9 {
                    return Err(format!(
                        "residual {residual} > |ξ| = 1 (the truncated pseudo-inverse never \
                         does worse than q̇ = 0)"
                    ));
                }
            }
        }
        Some(lambda) => {
            // ‖Jᵀ(JJᵀ + λ²I)⁻¹‖ ≤ 1/(2λ), so |q̇| ≤ |ξ|/(2λ) whatever J is.
            let norm = qdot.iter().map(|x| x * x).sum::<f64>().sqrt();
            if norm > 1.0 / (2.0 * lambda) * (1.0 + 1e-9) {
                return Err(format!("|q̇| = {norm} > 1/(2λ) = {}", 0.5 / lambda));
            }
        }
    }
    Ok(())
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn answers_at_and_near_singularities_are_finite_and_bounded() {
    let running = server().await;
    let c = clients(&running).await;
    let mut bad = Vec::new();
    for p in probes() {
        bad.extend(check_probe(&c, &p).await);
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
    running.shutdown().await.expect("shutdown");
}
