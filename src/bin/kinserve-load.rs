//! `kinserve-load`: drives a kinserve server over gRPC or HTTP/JSON (or the batch
//! engine in process, as a baseline) and reports requests/s, configurations/s,
//! latency percentiles and errors, as text and as JSON.
//!
//! Design:
//! * The robot description is fetched once (gRPC `Robots.Get`, HTTP
//!   `GET /v1/robots/{robot}`, or the registry in process); random configurations
//!   within the joint limits are drawn once (seeded) into a few distinct batches,
//!   and every request body is built once: prost messages (cloned per call), JSON
//!   bytes (shared, never re-serialised), or `ComputeRequest`s in process.
//! * `--concurrency` tasks each loop over their own connection (gRPC: one channel
//!   per task unless `--connections` says fewer; HTTP: one client, one keep-alive
//!   connection, per task), closed-loop, or open-loop paced by `--rate`. Each task
//!   primes its connection with one unrecorded request before the clock starts.
//! * The run ends by itself: at `--duration`, or after `--requests` (then at most
//!   [`REQUESTS_TIME_CAP`]), each request bounded by `--timeout`.
//! * Responses are checked cheaply: status ok, batch size and the number of values
//!   expected (gRPC: the lengths of the result arrays; HTTP: the number of JSON
//!   scalars in the body, counted by a scan without parsing numbers:
//!   `kinserve::api::json::count_scalars`).
//!   A wrong count counts as an error (`mismatch`).
//! * Latencies of successful requests go into an HDR histogram in microseconds
//!   (with `--rate`, measured from each request's scheduled start whenever it is
//!   sent later than the timer's slack, so a server that falls behind shows its
//!   queueing delay instead of hiding it); failures go into one histogram per
//!   error key (`http 503`, `grpc ResourceExhausted`, …), so that the time a server
//!   takes to shed a request is measured too.

use std::collections::BTreeMap;
use std::io::{IsTerminal, Write};
use std::net::SocketAddr;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use bytes::{Buf, Bytes};
use clap::{Parser, ValueEnum};
use hdrhistogram::Histogram;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use kinserve::api::grpc::pb;
use kinserve::api::grpc::pb::kinematics_client::KinematicsClient;
use kinserve::api::grpc::pb::robots_client::RobotsClient;
use kinserve::api::grpc_bulk;
use kinserve::server::{Running, ServerConfig};
use kinserve::service::{
    ComputeRequest, ComputeResponse, FkSpec, JacobianSpec, Limits, Matrix, Service,
    SingularitySpec, TorqueSpec, VelocitySpec,
};
use prost::Message;
use serde::Deserialize;
use serde_json::json;
use tonic::transport::{Channel, Endpoint};
use tonic_health::pb::health_check_response::ServingStatus;

/// With `--requests` and no `--duration`, a run still stops after this long.
const REQUESTS_TIME_CAP: Duration = Duration::from_secs(600);
/// Default run length when neither `--duration` nor `--requests` is given.
const DEFAULT_DURATION: Duration = Duration::from_secs(10);
/// Number of distinct random batches (request bodies) cycled through.
const DISTINCT_BATCHES: usize = 8;
/// Largest latency the histogram holds (µs); larger values are clamped.
const MAX_LATENCY_US: u64 = 3_600_000_000;
/// Largest gRPC message the client encodes or decodes.
const MAX_GRPC_MESSAGE: usize = 1 << 30;
/// Twist of the inverse-velocity requests (broadcast to every configuration).
const TWIST: [f64; 6] = [0.0, 0.0, 0.0, 0.05, 0.0, 0.0];
/// Pause after a connection-level failure (bounds the loop against a dead server).
const TRANSPORT_BACKOFF: Duration = Duration::from_millis(10);
/// With --rate, a request that starts at most this late (tokio's timer has a
/// granularity of 1 ms) is timed from its actual start, a later one from its
/// scheduled start.
const TIMER_SLACK: Duration = Duration::from_millis(2);
/// How often the progress bar is redrawn.
const PROGRESS_TICK: Duration = Duration::from_millis(200);

/// Load generator for kinserve: batched kinematics over gRPC or HTTP/JSON, or the
/// batch engine in process as a baseline.
///
/// Runs --concurrency closed-loop tasks (or paces them open-loop with --rate) for
/// --duration or --requests, shows a progress bar on stderr, then prints
/// requests/s, configurations/s, latency p50/p90/p99/max (successful requests, µs)
/// and errors by status (each with the latency of its answers, e.g. the time to
/// shed a request with 503 / RESOURCE_EXHAUSTED); --json writes the same with every
/// parameter.
///
/// For honest numbers run the server as its own process (`kinserve --http-addr …
/// --grpc-addr …`) and point --target at it. --spawn-server runs a server inside
/// this process on 127.0.0.1 (ephemeral ports) for quick checks: client and
/// server then share one tokio runtime. --transport inproc calls
/// `Service::compute` directly with the same requests (no network, no encoding).
///
/// Exit status: 0 when the run completed with at least one successful request,
/// 2 when none succeeded, 1 when it could not start.
#[derive(Debug, Parser)]
#[command(name = "kinserve-load", version, verbatim_doc_comment)]
struct Args {
    /// How to reach the server: grpc, http, or inproc (no server: the service and
    /// batch engine in this process).
    #[arg(long, value_enum, default_value_t = Transport::Grpc)]
    transport: Transport,
    /// Server address host:port [default: grpc 127.0.0.1:50051, http 127.0.0.1:8080].
    /// Must be a loopback address unless --allow-remote.
    #[arg(long, conflicts_with = "spawn_server")]
    target: Option<String>,
    /// Allow a --target that is not a loopback address.
    #[arg(long)]
    allow_remote: bool,
    /// Start kinserve inside this process on 127.0.0.1 (ephemeral ports) and load it;
    /// stopped after the run.
    #[arg(long)]
    spawn_server: bool,
    /// Operation. `health` is the empty-handler baseline: gRPC
    /// grpc.health.v1.Health/Check, HTTP GET /healthz. `compute` asks for fk,
    /// jacobian, singularity and static torque in one request.
    #[arg(long, value_enum, default_value_t = Op::Fk)]
    op: Op,
    /// Robot name (or id) on the server.
    #[arg(long, default_value = "panda")]
    robot: String,
    /// Frame: the FK frame (default: every tip) and the frame of the other
    /// operations (default: the single tip, or the first tip when there are several).
    #[arg(long)]
    frame: Option<String>,
    /// Configurations per request.
    #[arg(long, default_value_t = 1000, value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    batch: u32,
    /// Concurrent request loops (tasks).
    #[arg(long, default_value_t = 32, value_parser = clap::value_parser!(u32).range(1..=4096))]
    concurrency: u32,
    /// HTTP request and answer bodies: `json`, or `protobuf` (the gRPC messages as
    /// `application/x-protobuf`; ops fk and compute).
    #[arg(long, value_enum, default_value_t = HttpBody::Json)]
    http_body: HttpBody,
    /// gRPC channels (TCP connections) shared round-robin by the tasks [default: one
    /// per task]. HTTP always uses one connection per task.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=4096))]
    connections: Option<u32>,
    /// Run length, e.g. 10s, 500ms, 2m [default: 10s unless --requests is given].
    #[arg(long, value_parser = parse_duration)]
    duration: Option<Duration>,
    /// Total requests to send (across all tasks); with --duration too, whichever
    /// ends first; alone, the run still stops after 10 minutes.
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    requests: Option<u64>,
    /// Open-loop pacing: total requests per second, scheduled evenly. Latency is
    /// then measured from each request's scheduled start when it is sent more
    /// than 2 ms late (all tasks busy), so queueing delay is not hidden.
    #[arg(long, value_parser = parse_rate)]
    rate: Option<f64>,
    /// Per-request timeout (counted as an error `timeout`).
    #[arg(long, value_parser = parse_duration, default_value = "30s")]
    timeout: Duration,
    /// Seed of the random configurations.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Write the results and parameters as JSON to this file (`-`: to stdout, and the
    /// text summary to stderr).
    #[arg(long, value_name = "FILE")]
    json: Option<PathBuf>,
    /// No progress bar (it is also off when stderr is not a terminal).
    #[arg(long)]
    no_progress: bool,
    /// Worker threads of this process's tokio runtime (0 = one per core).
    #[arg(long, default_value_t = 0)]
    client_threads: usize,
    /// CPU pool size of the in-process service (inproc, --spawn-server; 0 = one per
    /// core).
    #[arg(long, default_value_t = 0)]
    server_threads: usize,
    /// Robots directory of the in-process service (inproc, --spawn-server).
    #[arg(long, default_value = "robots")]
    robots_dir: PathBuf,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Transport {
    Grpc,
    Http,
    Inproc,
}

impl Transport {
    fn name(self) -> &'static str {
        match self {
            Transport::Grpc => "grpc",
            Transport::Http => "http",
            Transport::Inproc => "inproc",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Op {
    Fk,
    Jacobian,
    InverseVelocity,
    Singularity,
    StaticTorque,
    Compute,
    Health,
}

impl Op {
    fn name(self) -> &'static str {
        match self {
            Op::Fk => "fk",
            Op::Jacobian => "jacobian",
            Op::InverseVelocity => "inverse-velocity",
            Op::Singularity => "singularity",
            Op::StaticTorque => "static-torque",
            Op::Compute => "compute",
            Op::Health => "health",
        }
    }

    /// The result parts a request of this operation computes.
    fn parts(self) -> &'static [Part] {
        match self {
            Op::Fk => &[Part::Fk],
            Op::Jacobian => &[Part::Jacobian],
            Op::InverseVelocity => &[Part::Velocity],
            Op::Singularity => &[Part::Singularity],
            Op::StaticTorque => &[Part::Torque],
            Op::Compute => &[Part::Fk, Part::Jacobian, Part::Singularity, Part::Torque],
            Op::Health => &[],
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Part {
    Fk,
    Jacobian,
    Velocity,
    Singularity,
    Torque,
}

fn parse_duration(s: &str) -> Result<Duration, String> {
    let s = s.trim();
    let split = s
        .find(|c: char| !(c.is_ascii_digit() || c == '.'))
        .unwrap_or(s.len());
    let (num, unit) = s.split_at(split);
    let v: f64 = num
        .parse()
        .map_err(|_| format!("`{s}`: expected a number with a unit, e.g. 10s, 500ms, 2m"))?;
    let secs = match unit {
        "" | "s" => v,
        "ms" => v / 1e3,
        "us" | "µs" => v / 1e6,
        "m" | "min" => v * 60.0,
        "h" => v * 3600.0,
        _ => return Err(format!("`{s}`: unknown unit `{unit}` (h, m, s, ms, us)")),
    };
    if !secs.is_finite() || secs <= 0.0 || secs > 86_400.0 {
        return Err(format!("`{s}`: must be more than 0 and at most 24h"));
    }
    Ok(Duration::from_secs_f64(secs))
}

fn parse_rate(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}`: expected requests per second, e.g. 500"))?;
    if !v.is_finite() || v <= 0.0 || v > 1e9 {
        return Err(format!("`{s}`: must be more than 0 and at most 1e9"));
    }
    Ok(v)
}

// ---------------------------------------------------------------- robot and workload

/// What the load needs to know about the robot.
#[derive(Debug, Clone)]
struct RobotInfo {
    dof: usize,
    /// (lower, upper) per actuated joint, in q order; `None` when unlimited.
    limits: Vec<(Option<f64>, Option<f64>)>,
    tips: Vec<String>,
}

/// The resolved request shape (the same for every transport).
#[derive(Debug, Clone)]
struct Workload {
    op: Op,
    robot: String,
    batch: usize,
    dof: usize,
    /// FK frames sent (`None`: every tip).
    fk_frames: Option<Vec<String>>,
    /// Number of FK frames answered (K).
    fk_count: usize,
    /// Frame of the Jacobian / velocity / singularity parts (`None`: the single tip).
    frame: Option<String>,
}

impl Workload {
    /// Length of a part's main result array (gRPC and in process).
    fn typed_len(&self, p: Part) -> usize {
        let (b, n) = (self.batch, self.dof);
        match p {
            Part::Fk => b * self.fk_count * 16,
            Part::Jacobian => b * 6 * n,
            Part::Velocity | Part::Torque => b * n,
            Part::Singularity => b * 6.min(n),
        }
    }

    /// Number of JSON scalars (numbers, booleans, nulls) of a part in an HTTP answer.
    fn json_scalars(&self, p: Part) -> usize {
        let (b, n, m) = (self.batch, self.dof, 6);
        match p {
            Part::Fk => b * self.fk_count * 16,
            Part::Jacobian => b * m * n,
            // qdot, rank, sigma_min, residual per configuration; damping once.
            Part::Velocity => b * (n + 3) + 1,
            // threshold once; singular values, manipulability, condition number,
            // singular flag, lost direction, null motion (and det when square).
            Part::Singularity => 1 + b * (m.min(n) + 3 + m + n + usize::from(m == n)),
            // torque and gravity torque (gravity is on without a wrench), gravity vector.
            Part::Torque => 2 * b * n + 3,
        }
    }

    fn expected_typed(&self) -> usize {
        self.op.parts().iter().map(|&p| self.typed_len(p)).sum()
    }

    fn expected_json(&self) -> usize {
        self.op.parts().iter().map(|&p| self.json_scalars(p)).sum()
    }
}

/// SplitMix64: a small, seeded, reproducible generator.
struct SplitMix(u64);

impl SplitMix {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// `count` batches of `batch` random configurations within the joint limits
/// (unlimited joints in [-π, π]).
fn random_batches(info: &RobotInfo, batch: usize, seed: u64, count: usize) -> Vec<Vec<f64>> {
    let mut rng = SplitMix(seed);
    (0..count)
        .map(|_| {
            let mut q = Vec::with_capacity(batch * info.dof);
            for _ in 0..batch {
                for &(lo, hi) in &info.limits {
                    let (lo, hi) = match (lo, hi) {
                        (Some(lo), Some(hi)) if lo.is_finite() && hi.is_finite() && lo <= hi => {
                            (lo, hi)
                        }
                        _ => (-std::f64::consts::PI, std::f64::consts::PI),
                    };
                    q.push(lo + (hi - lo) * rng.unit());
                }
            }
            q
        })
        .collect()
}

fn check_robot_name(robot: &str) -> Result<(), String> {
    let ok = !robot.is_empty()
        && robot.len() <= 200
        && !robot.bytes().all(|b| b == b'.')
        && robot
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || matches!(b, b'_' | b'.' | b'-' | b':'));
    if ok {
        Ok(())
    } else {
        Err(format!(
            "--robot `{robot}`: expected a cache name (A-Z a-z 0-9 _ . -) or an id (sha256:…)"
        ))
    }
}

// ---------------------------------------------------------------- connections

/// The gRPC clients of one task (over a shared or an own channel).
#[derive(Clone)]
struct GrpcConn {
    kin: KinematicsClient<Channel>,
    /// The same channel, for the FK calls of [`grpc_fk`].
    channel: Channel,
}

/// One task's connection.
#[derive(Clone)]
enum Conn {
    Grpc(Box<GrpcConn>),
    Http(reqwest::Client),
    Inproc(Arc<Service>),
}

/// Everything sent, built once.
/// Body encoding of the HTTP transport.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
enum HttpBody {
    Json,
    Protobuf,
}

enum Prepared {
    Grpc(Vec<GrpcCall>),
    GrpcHealth,
    Http {
        url: String,
        bodies: Vec<Bytes>,
        protobuf: bool,
    },
    HttpHealth {
        url: String,
    },
    Inproc {
        robot: String,
        reqs: Vec<ComputeRequest>,
    },
    InprocHealth,
}

impl Prepared {
    fn variants(&self) -> usize {
        match self {
            Prepared::Grpc(v) => v.len(),
            Prepared::Http { bodies, .. } => bodies.len(),
            Prepared::Inproc { reqs, .. } => reqs.len(),
            Prepared::GrpcHealth | Prepared::HttpHealth { .. } | Prepared::InprocHealth => 1,
        }
        .max(1)
    }
}

enum GrpcCall {
    /// A `ForwardKinematicsRequest`, encoded once with its gRPC prefix (see
    /// [`grpc_fk`]).
    Fk(Bytes),
    Jacobian(pb::JacobianRequest),
    Velocity(pb::InverseVelocityRequest),
    Singularity(pb::SingularityRequest),
    Torque(pb::StaticTorqueRequest),
    Compute(Box<pb::ComputeRequest>),
}

/// What the response checks compare against.
#[derive(Debug, Clone, Copy)]
struct Expect {
    batch: usize,
    typed: usize,
    json: usize,
}

/// One failed request.
struct Failure {
    /// Grouping key, e.g. `grpc ResourceExhausted`, `http 503`, `mismatch`.
    key: String,
    message: String,
    /// A connection-level failure (back off before the next request).
    transport: bool,
}

impl Failure {
    fn new(key: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            key: key.into(),
            message: message.into(),
            transport: false,
        }
    }

    /// Shed by an overloaded server: HTTP 503 `overloaded`, gRPC RESOURCE_EXHAUSTED.
    fn is_shed(&self) -> bool {
        self.key == "grpc ResourceExhausted"
            || (self.key == "http 503" && self.message.contains("\"overloaded\""))
    }

    fn mismatch(what: &str, expected: usize, got: usize) -> Self {
        Self::new(
            "mismatch",
            format!("{what}: expected {expected} values, got {got}"),
        )
    }
}

fn grpc_failure(s: &tonic::Status) -> Failure {
    // A broken or refused connection (or a draining server): back off a little.
    let transport = s.code() == tonic::Code::Unavailable
        || (s.code() == tonic::Code::Unknown && s.message().contains("transport"));
    Failure {
        key: format!("grpc {:?}", s.code()),
        message: s.message().chars().take(300).collect(),
        transport,
    }
}

fn http_failure(e: &reqwest::Error) -> Failure {
    let kind = if e.is_connect() {
        "connect"
    } else if e.is_timeout() {
        "timeout"
    } else if e.is_body() || e.is_decode() {
        "body"
    } else {
        "request"
    };
    Failure {
        key: format!("http {kind}"),
        message: e.to_string(),
        transport: true,
    }
}

fn check_typed(batch: u32, got: usize, ex: &Expect) -> Result<(), Failure> {
    if batch as usize != ex.batch {
        return Err(Failure::new(
            "mismatch",
            format!("batch_size {batch}, expected {}", ex.batch),
        ));
    }
    if got != ex.typed {
        return Err(Failure::mismatch("result arrays", ex.typed, got));
    }
    Ok(())
}

async fn grpc_call(conn: &mut GrpcConn, call: &GrpcCall) -> Result<(u32, usize), tonic::Status> {
    let len = |v: &Option<Vec<f64>>| v.as_ref().map_or(0, Vec::len);
    let kin = &mut conn.kin;
    Ok(match call {
        GrpcCall::Fk(framed) => grpc_fk(&mut conn.channel, framed).await?,
        GrpcCall::Jacobian(m) => {
            let r = kin.jacobian(m.clone()).await?.into_inner();
            (r.batch_size, len(&r.jacobian.map(|j| j.jacobians)))
        }
        GrpcCall::Velocity(m) => {
            let r = kin.inverse_velocity(m.clone()).await?.into_inner();
            (r.batch_size, len(&r.inverse_velocity.map(|v| v.qdot)))
        }
        GrpcCall::Singularity(m) => {
            let r = kin.singularity(m.clone()).await?.into_inner();
            (r.batch_size, len(&r.singularity.map(|s| s.singular_values)))
        }
        GrpcCall::Torque(m) => {
            let r = kin.static_torque(m.clone()).await?.into_inner();
            (r.batch_size, len(&r.static_torque.map(|t| t.torque)))
        }
        GrpcCall::Compute(m) => {
            let r = kin.compute(m.as_ref().clone()).await?.into_inner();
            (r.batch_size, compute_values(&r))
        }
    })
}

fn inproc_len(r: &ComputeResponse) -> usize {
    r.fk.as_ref().map_or(0, |f| f.poses.len())
        + r.jacobian.as_ref().map_or(0, |j| j.jacobians.len())
        + r.inverse_velocity.as_ref().map_or(0, |v| v.qdot.len())
        + r.singularity
            .as_ref()
            .map_or(0, |s| s.singular_values.len())
        + r.static_torque.as_ref().map_or(0, |t| t.torque.len())
}

/// Sends request variant `i` once and checks the answer.
async fn call(conn: &mut Conn, prepared: &Prepared, i: usize, ex: &Expect) -> Result<(), Failure> {
    match (conn, prepared) {
        (Conn::Grpc(g), Prepared::Grpc(calls)) => {
            let c = calls
                .get(i % calls.len().max(1))
                .ok_or_else(|| Failure::new("internal", "no request prepared"))?;
            let (batch, got) = grpc_call(g, c).await.map_err(|s| grpc_failure(&s))?;
            check_typed(batch, got, ex)
        }
        (Conn::Grpc(g), Prepared::GrpcHealth) => {
            if grpc_health(&mut g.channel)
                .await
                .map_err(|s| grpc_failure(&s))?
            {
                Ok(())
            } else {
                Err(Failure::new("not serving", "health status not SERVING"))
            }
        }
        (
            Conn::Http(client),
            Prepared::Http {
                url,
                bodies,
                protobuf,
            },
        ) => {
            let body = bodies
                .get(i % bodies.len().max(1))
                .ok_or_else(|| Failure::new("internal", "no request prepared"))?;
            let media = if *protobuf {
                "application/x-protobuf"
            } else {
                "application/json"
            };
            let resp = client
                .post(url.as_str())
                .header("content-type", media)
                .body(body.clone())
                .send()
                .await
                .map_err(|e| http_failure(&e))?;
            let status = resp.status();
            let bytes = resp.bytes().await.map_err(|e| http_failure(&e))?;
            if !status.is_success() {
                return Err(Failure::new(
                    format!("http {}", status.as_u16()),
                    String::from_utf8_lossy(&bytes[..bytes.len().min(300)]).into_owned(),
                ));
            }
            if *protobuf {
                let (batch, got) = count_proto(&bytes, url.ends_with("/fk"))
                    .map_err(|e| Failure::new("mismatch", format!("protobuf answer: {e}")))?;
                return check_typed(batch, got, ex);
            }
            match kinserve::api::json::count_scalars(&bytes) {
                None => Err(Failure::new("mismatch", "the body is not a JSON object")),
                Some(got) if got != ex.json => Err(Failure::mismatch("JSON scalars", ex.json, got)),
                Some(_) => Ok(()),
            }
        }
        (Conn::Http(client), Prepared::HttpHealth { url }) => {
            let resp = client
                .get(url.as_str())
                .send()
                .await
                .map_err(|e| http_failure(&e))?;
            let status = resp.status();
            let bytes = resp.bytes().await.map_err(|e| http_failure(&e))?;
            if status.is_success() {
                Ok(())
            } else {
                Err(Failure::new(
                    format!("http {}", status.as_u16()),
                    String::from_utf8_lossy(&bytes[..bytes.len().min(300)]).into_owned(),
                ))
            }
        }
        (Conn::Inproc(service), Prepared::Inproc { robot, reqs }) => {
            let req = reqs
                .get(i % reqs.len().max(1))
                .ok_or_else(|| Failure::new("internal", "no request prepared"))?;
            let r = service
                .compute(robot, req.clone(), None)
                .await
                .map_err(|e| Failure::new(format!("inproc {}", error_label(&e)), e.to_string()))?;
            let batch = u32::try_from(r.batch).unwrap_or(u32::MAX);
            check_typed(batch, inproc_len(&r), ex)
        }
        (Conn::Inproc(service), Prepared::InprocHealth) => {
            if service.is_ready() {
                Ok(())
            } else {
                Err(Failure::new("not serving", "the service is not ready"))
            }
        }
        _ => Err(Failure::new(
            "internal",
            "connection and requests do not match",
        )),
    }
}

fn error_label(e: &kinserve::Error) -> String {
    let s = format!("{e:?}");
    s.split([' ', '{', '('])
        .next()
        .unwrap_or("error")
        .to_string()
}

// ---------------------------------------------------------------- building requests

fn grpc_calls(w: &Workload, batches: &[Vec<f64>]) -> Result<Vec<GrpcCall>, String> {
    let batch_size =
        u32::try_from(w.batch).map_err(|_| format!("--batch {} is too large", w.batch))?;
    let frame = w.frame.clone().unwrap_or_default();
    let fk_frames = w.fk_frames.clone().unwrap_or_default();
    let robot = w.robot.clone();
    batches
        .iter()
        .map(|q| {
            let q = q.clone();
            Ok(match w.op {
                Op::Fk | Op::Health => {
                    let request = pb::ForwardKinematicsRequest {
                        robot: robot.clone(),
                        q,
                        batch_size,
                        frames: fk_frames.clone(),
                    };
                    GrpcCall::Fk(grpc_bulk::frame_message(&request).ok_or_else(|| {
                        format!(
                            "a request of {} bytes is past gRPC's 4 GiB",
                            request.encoded_len()
                        )
                    })?)
                }
                Op::Jacobian => GrpcCall::Jacobian(pb::JacobianRequest {
                    robot: robot.clone(),
                    q,
                    batch_size,
                    frame: frame.clone(),
                    ..Default::default()
                }),
                Op::InverseVelocity => GrpcCall::Velocity(pb::InverseVelocityRequest {
                    robot: robot.clone(),
                    q,
                    batch_size,
                    frame: frame.clone(),
                    twist: TWIST.to_vec(),
                    ..Default::default()
                }),
                Op::Singularity => GrpcCall::Singularity(pb::SingularityRequest {
                    robot: robot.clone(),
                    q,
                    batch_size,
                    frame: frame.clone(),
                    ..Default::default()
                }),
                Op::StaticTorque => GrpcCall::Torque(pb::StaticTorqueRequest {
                    robot: robot.clone(),
                    q,
                    batch_size,
                    ..Default::default()
                }),
                Op::Compute => GrpcCall::Compute(Box::new(pb::ComputeRequest {
                    robot: robot.clone(),
                    q,
                    batch_size,
                    fk: Some(pb::FkOptions {
                        frames: fk_frames.clone(),
                    }),
                    jacobian: Some(pb::JacobianOptions {
                        frame: frame.clone(),
                        ..Default::default()
                    }),
                    inverse_velocity: None,
                    singularity: Some(pb::SingularityOptions {
                        frame: frame.clone(),
                        ..Default::default()
                    }),
                    static_torque: Some(pb::StaticTorqueOptions::default()),
                })),
            })
        })
        .collect()
}

/// The protobuf bodies of `--http-body protobuf`: the gRPC requests, encoded.
fn proto_bodies(w: &Workload, batches: &[Vec<f64>]) -> Result<Vec<Bytes>, String> {
    grpc_calls(w, batches)?
        .into_iter()
        .map(|c| match c {
            GrpcCall::Fk(framed) => Ok(framed.slice(grpc_bulk::PREFIX..)),
            GrpcCall::Compute(m) => Ok(Bytes::from(m.encode_to_vec())),
            _ => Err("--http-body protobuf serves --op fk and --op compute".to_string()),
        })
        .collect()
}

/// Batch size and number of result values of a protobuf answer: `fk` counted in
/// place by [`fk_message_counts`], `compute` decoded as a `ComputeResponse`.
fn count_proto(mut bytes: &[u8], fk: bool) -> Result<(u32, usize), String> {
    if fk {
        return fk_message_counts(&mut bytes);
    }
    let r = pb::ComputeResponse::decode(bytes).map_err(|e| e.to_string())?;
    Ok((r.batch_size, compute_values(&r)))
}

/// One `Kinematics.ForwardKinematics` call as plain HTTP/2 on the channel (see
/// [`grpc_bulk::call_unary`]), its answer checked in place by [`fk_answer_counts`] — the same
/// check as every other answer (its batch size and number of values) without tonic's
/// copy of the message into one buffer and prost's decode, which cost the client
/// ~25 % of its CPU at 1000 configurations (the client shares the cores with the
/// server it measures).
async fn grpc_fk(channel: &mut Channel, framed: &Bytes) -> Result<(u32, usize), tonic::Status> {
    let mut data =
        grpc_bulk::call_unary(channel, "/kinserve.v1.Kinematics/ForwardKinematics", framed).await?;
    fk_answer_counts(&mut data).map_err(tonic::Status::data_loss)
}

/// The empty handler, `grpc.health.v1.Health/Check` for the whole server, by the same
/// client path as [`grpc_fk`] (so that the 1-configuration comparison is between the
/// handlers): true when SERVING.
async fn grpc_health(channel: &mut Channel) -> Result<bool, tonic::Status> {
    // An empty HealthCheckRequest (service "") with its prefix.
    let framed = Bytes::from_static(&[0, 0, 0, 0, 0]);
    let mut data = grpc_bulk::call_unary(channel, "/grpc.health.v1.Health/Check", &framed).await?;
    grpc_bulk::open_answer(&mut data).map_err(tonic::Status::data_loss)?;
    let r = tonic_health::pb::HealthCheckResponse::decode(&mut data)
        .map_err(|e| tonic::Status::data_loss(e.to_string()))?;
    Ok(r.status == ServingStatus::Serving as i32)
}

/// [`fk_message_counts`] of a gRPC-framed answer (one uncompressed message).
fn fk_answer_counts(buf: &mut impl bytes::Buf) -> Result<(u32, usize), String> {
    grpc_bulk::open_answer(buf)?;
    fk_message_counts(buf)
}

/// Batch size and number of poses values of a `ForwardKinematicsResponse`, read
/// without copying or decoding it: the fields it checks are read, every other field
/// skipped, the poses' packed doubles only counted (prost's per-element decode cost
/// the client more CPU than the server spends encoding). The count is checked as for
/// every other answer.
fn fk_message_counts(buf: &mut impl bytes::Buf) -> Result<(u32, usize), String> {
    use prost::encoding::{DecodeContext, WireType, decode_key, decode_varint, skip_field};
    let err = |e: prost::DecodeError| e.to_string();
    let (mut batch, mut bytes) = (0u32, 0usize);
    while buf.has_remaining() {
        let (tag, wire) = decode_key(buf).map_err(err)?;
        match (tag, wire) {
            (3, WireType::Varint) => {
                batch = u32::try_from(decode_varint(buf).map_err(err)?)
                    .map_err(|_| "batch_size past u32".to_string())?;
            }
            (6, WireType::LengthDelimited) => {
                let sub = decode_varint(buf).map_err(err)? as usize;
                if sub > buf.remaining() {
                    return Err(format!("fk of {sub} bytes in {}", buf.remaining()));
                }
                let mut fk = (&mut *buf).take(sub);
                while fk.has_remaining() {
                    let (tag, wire) = decode_key(&mut fk).map_err(err)?;
                    if (tag, wire) == (2, WireType::LengthDelimited) {
                        let n = decode_varint(&mut fk).map_err(err)? as usize;
                        if n > fk.remaining() || !n.is_multiple_of(8) {
                            return Err(format!("{n} bytes of packed doubles"));
                        }
                        bytes += n;
                        fk.advance(n);
                    } else {
                        skip_field(wire, tag, &mut fk, DecodeContext::default()).map_err(err)?;
                    }
                }
            }
            _ => skip_field(wire, tag, buf, DecodeContext::default()).map_err(err)?,
        }
    }
    Ok((batch, bytes / 8))
}

/// Number of result values of every part of a `ComputeResponse`.
fn compute_values(r: &pb::ComputeResponse) -> usize {
    r.fk.as_ref().map_or(0, |f| f.poses.len())
        + r.jacobian.as_ref().map_or(0, |j| j.jacobians.len())
        + r.inverse_velocity.as_ref().map_or(0, |v| v.qdot.len())
        + r.singularity
            .as_ref()
            .map_or(0, |s| s.singular_values.len())
        + r.static_torque.as_ref().map_or(0, |t| t.torque.len())
}

fn http_bodies(w: &Workload, batches: &[Vec<f64>]) -> Result<Vec<Bytes>, String> {
    let n = w.dof.max(1);
    batches
        .iter()
        .map(|q| {
            let rows: Vec<&[f64]> = q.chunks(n).collect();
            let mut body = serde_json::Map::new();
            body.insert("q".into(), json!(rows));
            let frame = || w.frame.clone().map(serde_json::Value::from);
            match w.op {
                Op::Fk | Op::Health => {
                    if let Some(f) = &w.fk_frames {
                        body.insert("frames".into(), json!(f));
                    }
                }
                Op::Jacobian | Op::Singularity => {
                    if let Some(f) = frame() {
                        body.insert("frame".into(), f);
                    }
                }
                Op::InverseVelocity => {
                    if let Some(f) = frame() {
                        body.insert("frame".into(), f);
                    }
                    body.insert("twist".into(), json!(TWIST));
                }
                Op::StaticTorque => {}
                Op::Compute => {
                    let mut fk = serde_json::Map::new();
                    if let Some(f) = &w.fk_frames {
                        fk.insert("frames".into(), json!(f));
                    }
                    let mut part = serde_json::Map::new();
                    if let Some(f) = frame() {
                        part.insert("frame".into(), f);
                    }
                    body.insert("fk".into(), fk.into());
                    body.insert("jacobian".into(), part.clone().into());
                    body.insert("singularity".into(), part.into());
                    body.insert("static_torque".into(), json!({}));
                }
            }
            serde_json::to_vec(&body)
                .map(Bytes::from)
                .map_err(|e| format!("cannot encode a request body: {e}"))
        })
        .collect()
}

fn inproc_requests(w: &Workload, batches: &[Vec<f64>]) -> Result<Vec<ComputeRequest>, String> {
    batches
        .iter()
        .map(|q| {
            let q = Matrix::batch("q", q.clone(), w.batch).map_err(|e| e.to_string())?;
            let mut req = ComputeRequest {
                q: Some(q),
                ..Default::default()
            };
            let fk = || FkSpec {
                frames: w.fk_frames.clone(),
            };
            let jac = || JacobianSpec {
                frame: w.frame.clone(),
                ..Default::default()
            };
            let sing = || SingularitySpec {
                frame: w.frame.clone(),
                ..Default::default()
            };
            match w.op {
                Op::Fk | Op::Health => req.fk = Some(fk()),
                Op::Jacobian => req.jacobian = Some(jac()),
                Op::InverseVelocity => {
                    req.inverse_velocity = Some(VelocitySpec {
                        frames: w.frame.clone().into_iter().collect(),
                        rows: None,
                        reference: None,
                        twist: Matrix::vector(TWIST.to_vec()),
                        damping: None,
                        rank_tolerance: None,
                        nullspace: None,
                    });
                }
                Op::Singularity => req.singularity = Some(sing()),
                Op::StaticTorque => req.static_torque = Some(TorqueSpec::default()),
                Op::Compute => {
                    req.fk = Some(fk());
                    req.jacobian = Some(jac());
                    req.singularity = Some(sing());
                    req.static_torque = Some(TorqueSpec::default());
                }
            }
            Ok(req)
        })
        .collect()
}

// ---------------------------------------------------------------- reaching the server

/// The address to load: the spawned server's, or --target (checked to be loopback
/// unless --allow-remote).
async fn resolve_target(args: &Args, spawned: Option<&Running>) -> Result<SocketAddr, String> {
    if let Some(r) = spawned {
        return Ok(match args.transport {
            Transport::Http => r.http_addr,
            _ => r.grpc_addr,
        });
    }
    let given = args.target.clone().unwrap_or_else(|| match args.transport {
        Transport::Http => "127.0.0.1:8080".into(),
        _ => "127.0.0.1:50051".into(),
    });
    let hostport = given
        .trim()
        .trim_start_matches("http://")
        .trim_end_matches('/');
    if hostport.is_empty() || hostport.contains('/') {
        return Err(format!("--target `{given}`: expected host:port"));
    }
    let addrs: Vec<SocketAddr> = tokio::net::lookup_host(hostport)
        .await
        .map_err(|e| format!("--target `{given}`: {e}"))?
        .collect();
    let addr = addrs
        .iter()
        .find(|a| a.is_ipv4())
        .or_else(|| addrs.first())
        .copied()
        .ok_or_else(|| format!("--target `{given}`: no address"))?;
    if !addr.ip().is_loopback() && !args.allow_remote {
        return Err(format!(
            "--target `{given}` ({addr}) is not a loopback address; add --allow-remote to load it"
        ));
    }
    Ok(addr)
}

/// HTTP/2 receive windows of the load tool's gRPC channels (bytes).
const GRPC_STREAM_WINDOW: u32 = 8 << 20;
const GRPC_CONNECTION_WINDOW: u32 = 32 << 20;
/// Largest HTTP/2 frame the load tool accepts (bytes).
const GRPC_MAX_FRAME: u32 = 1 << 20;

async fn grpc_channel(addr: SocketAddr, timeout: Duration) -> Result<Channel, String> {
    Endpoint::from_shared(format!("http://{addr}"))
        .map_err(|e| format!("gRPC endpoint {addr}: {e}"))?
        .tcp_nodelay(true)
        // HTTP/2's default 64 KiB window would make every large answer wait for
        // WINDOW_UPDATEs; batched FK answers are hundreds of KiB.
        .initial_stream_window_size(Some(GRPC_STREAM_WINDOW))
        .initial_connection_window_size(Some(GRPC_CONNECTION_WINDOW))
        // Fewer, larger DATA frames for the large answers (the default is 16 KiB).
        .max_frame_size(GRPC_MAX_FRAME)
        .connect_timeout(timeout.min(Duration::from_secs(10)))
        .connect()
        .await
        .map_err(|e| format!("cannot connect to gRPC {addr}: {e}"))
}

fn http_client(timeout: Duration) -> Result<reqwest::Client, String> {
    reqwest::Client::builder()
        .no_proxy()
        .tcp_nodelay(true)
        .pool_max_idle_per_host(1)
        .connect_timeout(timeout.min(Duration::from_secs(10)))
        .build()
        .map_err(|e| format!("cannot build the HTTP client: {e}"))
}

#[derive(Deserialize)]
struct HttpJoint {
    lower: Option<f64>,
    upper: Option<f64>,
}

#[derive(Deserialize)]
struct HttpRobot {
    dof: usize,
    joints: Vec<HttpJoint>,
    tips: Vec<String>,
}

async fn describe_grpc(ch: Channel, robot: &str) -> Result<RobotInfo, String> {
    let r = RobotsClient::new(ch)
        .max_decoding_message_size(MAX_GRPC_MESSAGE)
        .get(pb::GetRequest {
            robot: robot.into(),
        })
        .await
        .map_err(|s| format!("Robots.Get {robot}: {:?}: {}", s.code(), s.message()))?
        .into_inner()
        .robot
        .ok_or_else(|| format!("Robots.Get {robot}: no robot in the answer"))?;
    Ok(RobotInfo {
        dof: r.dof as usize,
        limits: r.joints.iter().map(|j| (j.lower, j.upper)).collect(),
        tips: r.tips,
    })
}

async fn describe_http(
    client: &reqwest::Client,
    base: &str,
    robot: &str,
) -> Result<RobotInfo, String> {
    let url = format!("{base}/v1/robots/{robot}");
    let resp = client
        .get(&url)
        .send()
        .await
        .map_err(|e| format!("GET {url}: {e}"))?;
    let status = resp.status();
    let body = resp.bytes().await.map_err(|e| format!("GET {url}: {e}"))?;
    if !status.is_success() {
        return Err(format!(
            "GET {url}: {status}: {}",
            String::from_utf8_lossy(&body[..body.len().min(300)])
        ));
    }
    let r: HttpRobot =
        serde_json::from_slice(&body).map_err(|e| format!("GET {url}: unexpected answer: {e}"))?;
    Ok(RobotInfo {
        dof: r.dof,
        limits: r.joints.iter().map(|j| (j.lower, j.upper)).collect(),
        tips: r.tips,
    })
}

fn describe_inproc(service: &Service, robot: &str) -> Result<RobotInfo, String> {
    let e = service
        .registry
        .get(robot)
        .map_err(|e| format!("robot {robot}: {e}"))?;
    let m = &e.model;
    Ok(RobotInfo {
        dof: m.dof(),
        limits: m
            .actuated
            .iter()
            .map(|j| {
                (
                    j.lower.is_finite().then_some(j.lower),
                    j.upper.is_finite().then_some(j.upper),
                )
            })
            .collect(),
        tips: m.tip_names(),
    })
}

fn inproc_service(args: &Args) -> Result<Arc<Service>, String> {
    let limits = Limits {
        // The baseline measures the engine, not admission control.
        max_in_flight: Limits::default()
            .max_in_flight
            .max(args.concurrency as usize),
        ..Limits::default()
    };
    let service = Service::new(limits, args.server_threads).map_err(|e| e.to_string())?;
    service
        .registry
        .load_dir(&args.robots_dir)
        .map_err(|e| format!("robots dir {}: {e}", args.robots_dir.display()))?;
    service.set_ready(true);
    Ok(Arc::new(service))
}

// ---------------------------------------------------------------- the run

struct RunPlan {
    start: Instant,
    deadline: Instant,
    requests: Option<u64>,
    rate: Option<f64>,
    timeout: Duration,
}

#[derive(Default)]
struct Shared {
    tickets: AtomicU64,
    done: AtomicU64,
    errors: AtomicU64,
}

struct TaskStats {
    hist: Histogram<u64>,
    ok: u64,
    errors: BTreeMap<String, ErrorStats>,
}

/// The failures of one key (e.g. `http 503`): how many, the first message, and how
/// long they took to come back (µs; for shed requests, the time to shed).
struct ErrorStats {
    count: u64,
    first: String,
    hist: Histogram<u64>,
}

impl ErrorStats {
    fn new(first: String) -> Result<Self, String> {
        Ok(Self {
            count: 0,
            first,
            hist: new_histogram()?,
        })
    }

    fn merge(&mut self, other: &ErrorStats) -> Result<(), String> {
        self.count += other.count;
        self.hist
            .add(&other.hist)
            .map_err(|e| format!("histogram: {e}"))
    }
}

fn new_histogram() -> Result<Histogram<u64>, String> {
    Histogram::new_with_bounds(1, MAX_LATENCY_US, 3).map_err(|e| format!("histogram: {e}"))
}

async fn worker(
    mut conn: Conn,
    prepared: Arc<Prepared>,
    ex: Expect,
    plan: Arc<RunPlan>,
    shared: Arc<Shared>,
    first: usize,
) -> Result<TaskStats, String> {
    let mut stats = TaskStats {
        hist: new_histogram()?,
        ok: 0,
        errors: BTreeMap::new(),
    };
    let variants = prepared.variants();
    let mut i = first;
    // Bounded by --requests (tickets), by the deadline, and by a hard count.
    let cap = plan.requests.unwrap_or(u64::MAX);
    for _ in 0..cap {
        let ticket = shared.tickets.fetch_add(1, Ordering::Relaxed);
        if ticket >= cap {
            break;
        }
        let t0 = match plan.rate {
            Some(rate) => {
                let at = plan.start + Duration::from_secs_f64(ticket as f64 / rate);
                if at >= plan.deadline {
                    break;
                }
                tokio::time::sleep_until(at.into()).await;
                // Late by more than the timer's granularity: the task was busy with
                // earlier requests, and the wait counts (no coordinated omission).
                let now = Instant::now();
                if now.saturating_duration_since(at) > TIMER_SLACK {
                    at
                } else {
                    now
                }
            }
            None => Instant::now(),
        };
        if Instant::now() >= plan.deadline {
            break;
        }
        let res = match tokio::time::timeout(plan.timeout, call(&mut conn, &prepared, i, &ex)).await
        {
            Ok(r) => r,
            Err(_) => Err(Failure::new(
                "timeout",
                format!("no answer within {:?}", plan.timeout),
            )),
        };
        let us = u64::try_from(t0.elapsed().as_micros()).unwrap_or(u64::MAX);
        shared.done.fetch_add(1, Ordering::Relaxed);
        match res {
            Ok(()) => {
                stats.ok += 1;
                stats.hist.saturating_record(us.clamp(1, MAX_LATENCY_US));
            }
            Err(f) => {
                shared.errors.fetch_add(1, Ordering::Relaxed);
                let e = match stats.errors.entry(f.key) {
                    std::collections::btree_map::Entry::Occupied(e) => e.into_mut(),
                    std::collections::btree_map::Entry::Vacant(e) => {
                        e.insert(ErrorStats::new(f.message)?)
                    }
                };
                e.count += 1;
                e.hist.saturating_record(us.clamp(1, MAX_LATENCY_US));
                if f.transport {
                    tokio::time::sleep(TRANSPORT_BACKOFF).await;
                }
            }
        }
        i = (i + 1) % variants;
    }
    Ok(stats)
}

fn progress_bar(args: &Args, plan: &RunPlan) -> Option<ProgressBar> {
    if args.no_progress || !std::io::stderr().is_terminal() {
        return None;
    }
    let (len, template) = match (args.requests, args.duration) {
        (Some(n), None) => (
            n,
            "{elapsed_precise} [{bar:30}] {pos}/{len} requests  {msg}",
        ),
        _ => (
            u64::try_from((plan.deadline - plan.start).as_millis()).unwrap_or(u64::MAX),
            "{elapsed_precise} [{bar:30}] {msg}",
        ),
    };
    let style = ProgressStyle::with_template(template)
        .ok()?
        .progress_chars("=> ");
    let bar = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr());
    bar.set_style(style);
    Some(bar)
}

/// Redraws the bar until `stop` (bounded by the run's longest possible length).
async fn drive_progress(
    bar: ProgressBar,
    by_requests: bool,
    plan: Arc<RunPlan>,
    shared: Arc<Shared>,
    stop: Arc<AtomicBool>,
) {
    let longest = (plan.deadline - plan.start) + plan.timeout + Duration::from_secs(10);
    let ticks = longest.as_millis() / PROGRESS_TICK.as_millis() + 1;
    for _ in 0..ticks {
        if stop.load(Ordering::Relaxed) {
            break;
        }
        tokio::time::sleep(PROGRESS_TICK).await;
        let elapsed = plan.start.elapsed();
        let done = shared.done.load(Ordering::Relaxed);
        let errors = shared.errors.load(Ordering::Relaxed);
        let rps = done as f64 / elapsed.as_secs_f64().max(1e-9);
        if by_requests {
            bar.set_position(done);
        } else {
            bar.set_position(u64::try_from(elapsed.as_millis()).unwrap_or(u64::MAX));
        }
        bar.set_message(format!("{done} requests  {rps:.0} req/s  {errors} errors"));
    }
    bar.finish_and_clear();
}

// ---------------------------------------------------------------- report

fn latency_json(h: &Histogram<u64>) -> serde_json::Value {
    if h.is_empty() {
        return serde_json::Value::Null;
    }
    json!({
        "min": h.min(),
        "p50": h.value_at_quantile(0.50),
        "p90": h.value_at_quantile(0.90),
        "p99": h.value_at_quantile(0.99),
        "p999": h.value_at_quantile(0.999),
        "max": h.max(),
        "mean": (h.mean() * 10.0).round() / 10.0,
        "stdev": (h.stdev() * 10.0).round() / 10.0,
    })
}

struct Totals {
    hist: Histogram<u64>,
    ok: u64,
    errors: BTreeMap<String, ErrorStats>,
    elapsed: Duration,
}

impl Totals {
    fn error_count(&self) -> u64 {
        self.errors.values().map(|e| e.count).sum()
    }
}

fn report_json(
    args: &Args,
    target: Option<SocketAddr>,
    w: &Workload,
    connections: usize,
    time_cap: Duration,
    t: &Totals,
) -> serde_json::Value {
    let secs = t.elapsed.as_secs_f64().max(1e-9);
    let errors = t.error_count();
    json!({
        "tool": "kinserve-load",
        "version": env!("CARGO_PKG_VERSION"),
        "parameters": {
            "transport": args.transport.name(),
            "target": target.map(|a| a.to_string()),
            "spawn_server": args.spawn_server,
            "op": w.op.name(),
            "robot": w.robot,
            "dof": w.dof,
            "frame": w.frame,
            "fk_frames": w.fk_frames,
            "fk_frame_count": w.fk_count,
            "batch": w.batch,
            "concurrency": args.concurrency,
            "connections": connections,
            "duration_s": args.duration.map(|d| d.as_secs_f64()),
            "time_cap_s": time_cap.as_secs_f64(),
            "requests": args.requests,
            "rate": args.rate,
            "timeout_s": args.timeout.as_secs_f64(),
            "seed": args.seed,
            "client_threads": args.client_threads,
            "server_threads": args.server_threads,
            "distinct_batches": DISTINCT_BATCHES,
            "latency_from": if args.rate.is_some() { "scheduled start (when sent > 2 ms late), else send" } else { "send" },
        },
        "results": {
            "elapsed_s": t.elapsed.as_secs_f64(),
            "requests": t.ok + errors,
            "ok": t.ok,
            "errors": errors,
            "errors_by_code": t.errors.iter().map(|(k, e)| (k.clone(), json!(e.count))).collect::<serde_json::Map<_, _>>(),
            "error_samples": t.errors.iter().map(|(k, e)| (k.clone(), json!(e.first))).collect::<serde_json::Map<_, _>>(),
            "error_latency_us": t.errors.iter().map(|(k, e)| (k.clone(), latency_json(&e.hist))).collect::<serde_json::Map<_, _>>(),
            "requests_per_s": t.ok as f64 / secs,
            "configurations_per_s": if w.op == Op::Health { 0.0 } else { (t.ok as f64) * (w.batch as f64) / secs },
            "latency_us": latency_json(&t.hist),
        },
    })
}

fn report_text(
    args: &Args,
    target: Option<SocketAddr>,
    w: &Workload,
    connections: usize,
    t: &Totals,
) -> String {
    use std::fmt::Write as _;
    let secs = t.elapsed.as_secs_f64().max(1e-9);
    let errors = t.error_count();
    let mut s = String::new();
    let where_ = target.map_or_else(|| "in process".to_string(), |a| a.to_string());
    let _ = writeln!(
        s,
        "kinserve-load: {} {} on {where_}{}, concurrency {}{}{}",
        args.transport.name(),
        w.op.name(),
        if w.op == Op::Health {
            String::new()
        } else {
            format!(", robot {} (dof {}), batch {}", w.robot, w.dof, w.batch)
        },
        args.concurrency,
        if args.transport == Transport::Grpc {
            format!(", {connections} channels")
        } else {
            String::new()
        },
        args.rate
            .map_or_else(String::new, |r| format!(", rate {r} req/s")),
    );
    if let Some(f) = &w.frame {
        let _ = writeln!(s, "  frame        {f}");
    }
    let _ = writeln!(
        s,
        "  requests     {} ok, {errors} errors in {:.2} s",
        t.ok,
        t.elapsed.as_secs_f64()
    );
    let rps = t.ok as f64 / secs;
    let _ = writeln!(
        s,
        "  throughput   {rps:.1} req/s, {:.0} configurations/s",
        if w.op == Op::Health {
            0.0
        } else {
            rps * w.batch as f64
        }
    );
    if t.hist.is_empty() {
        let _ = writeln!(s, "  latency      (no successful request)");
    } else {
        let h = &t.hist;
        let _ = writeln!(
            s,
            "  latency µs   p50 {}  p90 {}  p99 {}  max {}  (mean {:.1}){}",
            h.value_at_quantile(0.50),
            h.value_at_quantile(0.90),
            h.value_at_quantile(0.99),
            h.max(),
            h.mean(),
            if args.rate.is_some() {
                ", from the scheduled start when sent late"
            } else {
                ""
            }
        );
    }
    for (k, e) in &t.errors {
        let h = &e.hist;
        let _ = writeln!(
            s,
            "  error        {k}: {}  (answered in µs p50 {}  p99 {}  max {}; first: {})",
            e.count,
            h.value_at_quantile(0.50),
            h.value_at_quantile(0.99),
            h.max(),
            e.first
        );
    }
    s
}

fn write_json(path: &std::path::Path, v: &serde_json::Value) -> Result<(), String> {
    let text = serde_json::to_string_pretty(v).map_err(|e| format!("JSON: {e}"))?;
    if path.as_os_str() == "-" {
        let mut out = std::io::stdout().lock();
        return writeln!(out, "{text}").map_err(|e| format!("stdout: {e}"));
    }
    std::fs::write(path, text + "\n").map_err(|e| format!("{}: {e}", path.display()))
}

// ---------------------------------------------------------------- main

async fn run(args: Args) -> Result<bool, String> {
    check_robot_name(&args.robot)?;
    if args.transport == Transport::Inproc && (args.spawn_server || args.target.is_some()) {
        return Err("--transport inproc uses no server: drop --spawn-server / --target".into());
    }
    let spawned = if args.spawn_server {
        let cfg = ServerConfig {
            http_addr: SocketAddr::from(([127, 0, 0, 1], 0)),
            grpc_addr: SocketAddr::from(([127, 0, 0, 1], 0)),
            robots_dir: Some(args.robots_dir.clone()),
            threads: args.server_threads,
            ..ServerConfig::default()
        };
        Some(
            kinserve::server::start(cfg)
                .await
                .map_err(|e| format!("cannot start the in-process server: {e}"))?,
        )
    } else {
        None
    };
    let result = load(&args, spawned.as_ref()).await;
    if let Some(r) = spawned
        && let Err(e) = r.shutdown().await
    {
        eprintln!("kinserve-load: in-process server shutdown: {e}");
    }
    result
}

async fn load(args: &Args, spawned: Option<&Running>) -> Result<bool, String> {
    let concurrency = args.concurrency as usize;
    let connections = args
        .connections
        .map_or(concurrency, |c| c as usize)
        .min(concurrency);
    let health = args.op == Op::Health;

    // Connections, one per task (gRPC: `connections` channels shared round-robin).
    let (target, conns, info): (Option<SocketAddr>, Vec<Conn>, Option<RobotInfo>) =
        match args.transport {
            Transport::Grpc => {
                let addr = resolve_target(args, spawned).await?;
                let mut channels = Vec::with_capacity(connections);
                for _ in 0..connections {
                    channels.push(grpc_channel(addr, args.timeout).await?);
                }
                let info = match (health, channels.first()) {
                    (false, Some(ch)) => Some(describe_grpc(ch.clone(), &args.robot).await?),
                    _ => None,
                };
                let conns = (0..concurrency)
                    .filter_map(|i| channels.get(i % connections).cloned())
                    .map(|ch| {
                        Conn::Grpc(Box::new(GrpcConn {
                            kin: KinematicsClient::new(ch.clone())
                                .max_decoding_message_size(MAX_GRPC_MESSAGE)
                                .max_encoding_message_size(MAX_GRPC_MESSAGE),
                            channel: ch.clone(),
                        }))
                    })
                    .collect();
                (Some(addr), conns, info)
            }
            Transport::Http => {
                let addr = resolve_target(args, spawned).await?;
                let mut conns = Vec::with_capacity(concurrency);
                for _ in 0..concurrency {
                    conns.push(Conn::Http(http_client(args.timeout)?));
                }
                let info = match (health, conns.first()) {
                    (false, Some(Conn::Http(c))) => {
                        Some(describe_http(c, &format!("http://{addr}"), &args.robot).await?)
                    }
                    _ => None,
                };
                (Some(addr), conns, info)
            }
            Transport::Inproc => {
                let service = inproc_service(args)?;
                let info = if health {
                    None
                } else {
                    Some(describe_inproc(&service, &args.robot)?)
                };
                let conns = (0..concurrency)
                    .map(|_| Conn::Inproc(service.clone()))
                    .collect();
                (None, conns, info)
            }
        };

    // The workload and its requests, built once.
    let batch = args.batch as usize;
    let (workload, batches) = match &info {
        Some(info) => {
            let frame = args.frame.clone().or_else(|| {
                (info.tips.len() > 1 && args.op != Op::Fk && args.op != Op::StaticTorque)
                    .then(|| info.tips.first().cloned())
                    .flatten()
            });
            if args.frame.is_none()
                && let Some(f) = &frame
            {
                eprintln!(
                    "kinserve-load: {} has {} tips ({}); using frame {f} (set --frame to choose)",
                    args.robot,
                    info.tips.len(),
                    info.tips.join(", ")
                );
            }
            let fk_frames = args.frame.clone().map(|f| vec![f]);
            let w = Workload {
                op: args.op,
                robot: args.robot.clone(),
                batch,
                dof: info.dof,
                fk_count: fk_frames.as_ref().map_or(info.tips.len(), Vec::len),
                fk_frames,
                frame,
            };
            let batches = random_batches(info, batch, args.seed, DISTINCT_BATCHES);
            (w, batches)
        }
        None => (
            Workload {
                op: args.op,
                robot: args.robot.clone(),
                batch: 1,
                dof: 0,
                fk_frames: None,
                fk_count: 0,
                frame: None,
            },
            Vec::new(),
        ),
    };
    let prepared = Arc::new(match (args.transport, health) {
        (Transport::Grpc, false) => Prepared::Grpc(grpc_calls(&workload, &batches)?),
        (Transport::Grpc, true) => Prepared::GrpcHealth,
        (Transport::Http, false) => Prepared::Http {
            url: format!(
                "http://{}/v1/robots/{}/{}",
                target.map(|a| a.to_string()).unwrap_or_default(),
                args.robot,
                args.op.name()
            ),
            bodies: match args.http_body {
                HttpBody::Json => http_bodies(&workload, &batches)?,
                HttpBody::Protobuf => proto_bodies(&workload, &batches)?,
            },
            protobuf: args.http_body == HttpBody::Protobuf,
        },
        (Transport::Http, true) => Prepared::HttpHealth {
            url: format!(
                "http://{}/healthz",
                target.map(|a| a.to_string()).unwrap_or_default()
            ),
        },
        (Transport::Inproc, false) => Prepared::Inproc {
            robot: args.robot.clone(),
            reqs: inproc_requests(&workload, &batches)?,
        },
        (Transport::Inproc, true) => Prepared::InprocHealth,
    });
    drop(batches);
    let ex = Expect {
        batch: workload.batch,
        typed: workload.expected_typed(),
        json: workload.expected_json(),
    };

    // Prime every connection with one unrecorded request, one connection after the
    // other (all at once could trip the server's admission limit); stop at the
    // first failure: a wrong robot, frame or address shows here. A shed request
    // (a server already overloaded by other clients) primes too: the connection is
    // up, and the server checks a request before it sheds it.
    let mut primed = Vec::with_capacity(concurrency);
    for (i, mut c) in conns.into_iter().enumerate() {
        match tokio::time::timeout(args.timeout, call(&mut c, &prepared, i, &ex)).await {
            Ok(Ok(())) => primed.push(c),
            Ok(Err(f)) if f.is_shed() => primed.push(c),
            Ok(Err(f)) => {
                return Err(format!("first request failed: {}: {}", f.key, f.message));
            }
            Err(_) => {
                return Err(format!(
                    "first request: no answer within {:?}",
                    args.timeout
                ));
            }
        }
    }

    // The run.
    let time_cap = match (args.duration, args.requests) {
        (Some(d), _) => d,
        (None, Some(_)) => REQUESTS_TIME_CAP,
        (None, None) => DEFAULT_DURATION,
    };
    let start = Instant::now();
    let plan = Arc::new(RunPlan {
        start,
        deadline: start + time_cap,
        requests: args.requests,
        rate: args.rate,
        timeout: args.timeout,
    });
    let shared = Arc::new(Shared::default());
    let stop = Arc::new(AtomicBool::new(false));
    let progress = progress_bar(args, &plan).map(|bar| {
        tokio::spawn(drive_progress(
            bar,
            args.requests.is_some() && args.duration.is_none(),
            plan.clone(),
            shared.clone(),
            stop.clone(),
        ))
    });
    let variants = prepared.variants();
    let tasks: Vec<_> = primed
        .into_iter()
        .enumerate()
        .map(|(i, c)| {
            tokio::spawn(worker(
                c,
                prepared.clone(),
                ex,
                plan.clone(),
                shared.clone(),
                i % variants,
            ))
        })
        .collect();
    let mut totals = Totals {
        hist: new_histogram()?,
        ok: 0,
        errors: BTreeMap::new(),
        elapsed: Duration::ZERO,
    };
    let mut failure = None;
    for r in futures::future::join_all(tasks).await {
        match r.map_err(|e| format!("task: {e}")).and_then(|r| r) {
            Ok(s) => {
                totals.ok += s.ok;
                totals
                    .hist
                    .add(&s.hist)
                    .map_err(|e| format!("histogram: {e}"))?;
                for (k, e) in s.errors {
                    match totals.errors.entry(k) {
                        std::collections::btree_map::Entry::Occupied(mut t) => {
                            t.get_mut().merge(&e)?;
                        }
                        std::collections::btree_map::Entry::Vacant(t) => {
                            t.insert(e);
                        }
                    }
                }
            }
            Err(e) => failure = Some(e),
        }
    }
    totals.elapsed = start.elapsed();
    stop.store(true, Ordering::Relaxed);
    if let Some(p) = progress {
        let _ = p.await;
    }
    if let Some(e) = failure {
        return Err(e);
    }

    let text = report_text(args, target, &workload, connections, &totals);
    if args.json.as_ref().is_some_and(|p| p.as_os_str() == "-") {
        // stdout carries the JSON document alone.
        eprint!("{text}");
    } else {
        print!("{text}");
    }
    if let Some(path) = &args.json {
        write_json(
            path,
            &report_json(args, target, &workload, connections, time_cap, &totals),
        )?;
    }
    Ok(totals.ok > 0)
}

#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() -> ExitCode {
    let args = Args::parse();
    let mut rt = tokio::runtime::Builder::new_multi_thread();
    rt.enable_all();
    if args.client_threads > 0 {
        rt.worker_threads(args.client_threads);
    }
    let rt = match rt.build() {
        Ok(rt) => rt,
        Err(e) => {
            eprintln!("kinserve-load: cannot start the runtime: {e}");
            return ExitCode::FAILURE;
        }
    };
    match rt.block_on(run(args)) {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => {
            eprintln!("kinserve-load: no request succeeded");
            ExitCode::from(2)
        }
        Err(e) => {
            eprintln!("kinserve-load: {e}");
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fk_answers_are_counted_in_place_from_any_split() {
        let answer = pb::ForwardKinematicsResponse {
            robot: "panda".into(),
            robot_id: "sha256:ab".into(),
            batch_size: 3,
            batched: true,
            dof: 8,
            fk: Some(pb::FkResult {
                frames: vec!["a".into(), "b".into()],
                poses: (0..96).map(f64::from).collect(),
            }),
        };
        let framed = grpc_bulk::frame_message(&answer).expect("small");
        for cut in 0..=framed.len() {
            let mut data = grpc_bulk::Chunks::default();
            data.push(framed.slice(..cut));
            data.push(framed.slice(cut..));
            assert_eq!(fk_answer_counts(&mut data), Ok((3, 96)), "cut at {cut}");
        }
        let counts = |b: &[u8]| fk_answer_counts(&mut Bytes::copy_from_slice(b));
        // Truncated, compressed, or poses that are not whole doubles.
        assert!(counts(&framed[..framed.len() - 1]).is_err());
        assert!(counts(&framed[..3]).is_err());
        let mut compressed = framed.to_vec();
        compressed[0] = 1;
        assert!(counts(&compressed).is_err());
        // batch_size 1, then fk { poses: 12 bytes }.
        let mut odd = vec![0, 0, 0, 0, 18, 0x18, 1, 0x32, 14, 0x12, 12];
        odd.extend_from_slice(&[0; 12]);
        assert!(counts(&odd).is_err());
        odd[10] = 8;
        odd[8] = 10;
        odd[4] = 14;
        odd.truncate(5 + 14);
        assert_eq!(counts(&odd), Ok((1, 1)));
        // The HTTP protobuf body: the same message without the prefix.
        assert_eq!(count_proto(&odd[5..], true), Ok((1, 1)));
        // An empty answer: no poses.
        assert_eq!(
            counts(
                &grpc_bulk::frame_message(&pb::ForwardKinematicsResponse::default())
                    .expect("small")
            ),
            Ok((0, 0))
        );
    }

    #[test]
    fn parses_durations_and_rates() {
        assert_eq!(parse_duration("10s"), Ok(Duration::from_secs(10)));
        assert_eq!(parse_duration("250ms"), Ok(Duration::from_millis(250)));
        assert_eq!(parse_duration("2m"), Ok(Duration::from_secs(120)));
        assert_eq!(parse_duration("1.5"), Ok(Duration::from_millis(1500)));
        for bad in ["", "0s", "-1s", "5x", "s", "25h", "1e3s"] {
            assert!(parse_duration(bad).is_err(), "{bad}");
        }
        assert_eq!(parse_rate("500"), Ok(500.0));
        for bad in ["0", "-3", "inf", "NaN", "x"] {
            assert!(parse_rate(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn random_configurations_stay_within_limits() {
        let info = RobotInfo {
            dof: 3,
            limits: vec![
                (Some(-1.0), Some(2.0)),
                (None, None),
                (Some(0.0), Some(0.0)),
            ],
            tips: vec!["tip".into()],
        };
        let b = random_batches(&info, 100, 7, 2);
        assert_eq!(b.len(), 2);
        assert_ne!(b[0], b[1]);
        assert_eq!(b, random_batches(&info, 100, 7, 2));
        for q in b[0].chunks(3) {
            assert!((-1.0..=2.0).contains(&q[0]));
            assert!((-std::f64::consts::PI..=std::f64::consts::PI).contains(&q[1]));
            assert_eq!(q[2], 0.0);
        }
    }

    #[test]
    fn expected_counts() {
        let w = Workload {
            op: Op::Compute,
            robot: "r".into(),
            batch: 10,
            dof: 6,
            fk_frames: None,
            fk_count: 2,
            frame: None,
        };
        assert_eq!(w.expected_typed(), 10 * 2 * 16 + 10 * 36 + 10 * 6 + 10 * 6);
        // singularity: threshold + B * (k + 3 + m + n + det)
        assert_eq!(
            w.json_scalars(Part::Singularity),
            1 + 10 * (6 + 3 + 6 + 6 + 1)
        );
        assert_eq!(w.json_scalars(Part::Torque), 2 * 60 + 3);
        assert_eq!(w.json_scalars(Part::Velocity), 10 * 9 + 1);
    }

    #[test]
    fn robot_names() {
        assert!(check_robot_name("panda").is_ok());
        assert!(check_robot_name("sha256:0db0").is_ok());
        for bad in ["", "a/b", "a b", "a?x=1", "../x", "..", "."] {
            assert!(check_robot_name(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn shed_answers() {
        let overloaded = r#"{"error":{"code":"overloaded","message":"64 requests are computing"}}"#;
        assert!(Failure::new("http 503", overloaded).is_shed());
        assert!(Failure::new("grpc ResourceExhausted", "busy").is_shed());
        let draining = r#"{"error":{"code":"unavailable","message":"shutting down"}}"#;
        assert!(!Failure::new("http 503", draining).is_shed());
        assert!(!Failure::new("http 400", overloaded).is_shed());
        assert!(!Failure::new("grpc Unavailable", "busy").is_shed());
    }
}
