//! The HTTP client path: one reqwest client (one keep-alive connection) per task, the
//! robot's description (`GET /v1/robots/{robot}`), the request bodies built once
//! (JSON, or the gRPC messages as `application/x-protobuf`), and the calls with their
//! answers checked (JSON: [`count_scalars`]; protobuf: [`count_proto`]).

use std::net::SocketAddr;
use std::time::Duration;

use bytes::Bytes;
use prost::Message;
use serde::Deserialize;
use serde_json::json;

use crate::args::{Args, Extra, HttpBody, Op, PoseFormatArg};
use crate::call::{Failure, Prepared, check_typed};
use crate::grpc::{self, GrpcCall};
use crate::json_count::count_scalars;
use crate::proto_count::count_proto;
use crate::workload::{Expect, Extras, RobotInfo, TWIST, Workload, qdot};
use kinserve::api::grpc_bulk;

pub(crate) fn client(timeout: Duration) -> Result<reqwest::Client, String> {
    reqwest::Client::builder()
        .no_proxy()
        .tcp_nodelay(true)
        .pool_max_idle_per_host(1)
        .connect_timeout(timeout.min(Duration::from_secs(10)))
        .build()
        .map_err(|e| format!("cannot build the HTTP client: {e}"))
}

fn failure(e: &reqwest::Error) -> Failure {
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

/// A non-success status, keyed by its code, with the start of the body.
fn status_failure(status: reqwest::StatusCode, body: &[u8]) -> Failure {
    Failure::new(
        format!("http {}", status.as_u16()),
        String::from_utf8_lossy(&body[..body.len().min(300)]).into_owned(),
    )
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

pub(crate) async fn describe(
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

/// The requests of `w` against the server at `target` (`--op health`: `/healthz`).
pub(crate) fn prepare(
    args: &Args,
    target: SocketAddr,
    w: &Workload,
    batches: &[Vec<f64>],
) -> Result<Prepared, String> {
    if args.op == Op::Health {
        return Ok(Prepared::HttpHealth {
            url: format!("http://{target}/healthz"),
        });
    }
    Ok(Prepared::Http {
        url: format!(
            "http://{target}/v1/robots/{}/{}",
            args.robot,
            args.op.name()
        ),
        bodies: match args.http_body {
            HttpBody::Json => json_bodies(w, batches)?,
            HttpBody::Protobuf => proto_bodies(w, batches)?,
        },
        protobuf: args.http_body == HttpBody::Protobuf,
    })
}

/// The JSON bodies of `w`, one per batch of configurations.
fn json_bodies(w: &Workload, batches: &[Vec<f64>]) -> Result<Vec<Bytes>, String> {
    let n = w.dof.max(1);
    batches
        .iter()
        .map(|q| {
            let mut body = serde_json::Map::new();
            if w.op == Op::Ik {
                // B 4×4 targets, rows first.
                let poses: Vec<Vec<&[f64]>> = q.chunks(16).map(|p| p.chunks(4).collect()).collect();
                body.insert("targets".into(), json!(poses));
            } else {
                let rows: Vec<&[f64]> = q.chunks(n).collect();
                body.insert("q".into(), json!(rows));
            }
            options(w, &mut body);
            serde_json::to_vec(&body)
                .map(Bytes::from)
                .map_err(|e| format!("cannot encode a request body: {e}"))
        })
        .collect()
}

/// The fields of a JSON body besides `q`.
fn options(w: &Workload, body: &mut serde_json::Map<String, serde_json::Value>) {
    let frame = || w.frame.clone().map(serde_json::Value::from);
    match w.op {
        Op::Fk | Op::Health => {
            if let Some(f) = &w.fk_frames {
                body.insert("frames".into(), json!(f));
            }
            if w.pose_format == PoseFormatArg::Xyzquat {
                body.insert("pose_format".into(), json!("xyzquat"));
            }
        }
        Op::Jacobian | Op::Ik => {
            if let Some(f) = frame() {
                body.insert("frame".into(), f);
            }
        }
        Op::Singularity => {
            if let Some(f) = frame() {
                body.insert("frame".into(), f);
            }
            singularity_extras(w, body);
        }
        Op::InverseVelocity => {
            if let Some(f) = frame() {
                body.insert("frame".into(), f);
            }
            body.insert("twist".into(), json!(TWIST));
            velocity_extras(w, body);
        }
        Op::StaticTorque => torque_extras(w, body),
        Op::FrameVelocity => {
            if let Some(f) = &w.fk_frames {
                body.insert("frames".into(), json!(f));
            }
            body.insert("qdot".into(), json!(qdot(w.dof)));
        }
        Op::JacobianDerivative => {
            if let Some(f) = frame() {
                body.insert("frame".into(), f);
            }
            body.insert("qdot".into(), json!(qdot(w.dof)));
        }
        Op::Compute => {
            let mut fk = serde_json::Map::new();
            if let Some(f) = &w.fk_frames {
                fk.insert("frames".into(), json!(f));
            }
            if w.pose_format == PoseFormatArg::Xyzquat {
                fk.insert("pose_format".into(), json!("xyzquat"));
            }
            let mut part = serde_json::Map::new();
            if let Some(f) = frame() {
                part.insert("frame".into(), f);
            }
            body.insert("fk".into(), fk.into());
            body.insert("jacobian".into(), part.clone().into());
            singularity_extras(w, &mut part);
            body.insert("singularity".into(), part.into());
            let mut torque = serde_json::Map::new();
            torque_extras(w, &mut torque);
            body.insert("static_torque".into(), torque.into());
        }
    }
}

/// The `--with` options of the inverse-velocity part.
fn velocity_extras(w: &Workload, part: &mut serde_json::Map<String, serde_json::Value>) {
    if w.has(Extra::Weights) {
        part.insert("joint_weights".into(), json!(Extras::joint_weights(w.dof)));
        part.insert("task_weights".into(), json!(Extras::TASK_WEIGHTS));
    }
    if w.has(Extra::AdaptiveDamping) {
        let (threshold, max) = Extras::ADAPTIVE_DAMPING;
        part.insert(
            "adaptive_damping".into(),
            json!({"threshold": threshold, "max": max}),
        );
    }
    if w.has(Extra::VelocityLimits) {
        part.insert("velocity_limits".into(), json!(true));
    }
    if w.has(Extra::Manipulability) {
        part.insert("nullspace_objective".into(), json!("manipulability"));
    }
    if w.has(Extra::JointLimits) {
        part.insert("nullspace_objective".into(), json!("joint_limits"));
    }
}

/// The `--with` options of the singularity part.
fn singularity_extras(w: &Workload, part: &mut serde_json::Map<String, serde_json::Value>) {
    if w.has(Extra::Gradient) {
        part.insert("gradient".into(), json!(true));
    }
    if w.has(Extra::Ellipsoids) {
        part.insert("ellipsoids".into(), json!(true));
    }
}

/// The `--with` options of the static-torque part (at the part's frame: the
/// workload's, else the single tip).
fn torque_extras(w: &Workload, part: &mut serde_json::Map<String, serde_json::Value>) {
    if let Some(f) = &w.frame
        && (w.has(Extra::Payload) || w.has(Extra::Capacity))
    {
        part.insert("frame".into(), json!(f));
    }
    if w.has(Extra::Payload) {
        let (mass, com) = Extras::PAYLOAD;
        part.insert("payload".into(), json!({"mass": mass, "com": com}));
    }
    if w.has(Extra::EffortLimits) {
        part.insert("effort_limits".into(), json!(true));
    }
    if w.has(Extra::Capacity) {
        part.insert("payload_capacity".into(), json!({}));
    }
}

/// The protobuf bodies of `--http-body protobuf`: the gRPC requests, encoded.
fn proto_bodies(w: &Workload, batches: &[Vec<f64>]) -> Result<Vec<Bytes>, String> {
    grpc::calls(w, batches)?
        .into_iter()
        .map(|c| match c {
            GrpcCall::Fk(framed) => Ok(framed.slice(grpc_bulk::PREFIX..)),
            GrpcCall::Compute(m) => Ok(Bytes::from(m.encode_to_vec())),
            _ => Err("--http-body protobuf serves --op fk and --op compute".to_string()),
        })
        .collect()
}

/// The poses (B×16, rows first) of `frame` at the B configurations `q` (B×n), by the
/// server's FK at `fk_url`: the targets of `--op ik`.
pub(crate) async fn fk_poses(
    client: &reqwest::Client,
    fk_url: &str,
    q: &[f64],
    n: usize,
    frame: &str,
) -> Result<Vec<f64>, String> {
    let rows: Vec<&[f64]> = q.chunks(n.max(1)).collect();
    let body = json!({"q": rows, "frames": [frame]});
    let resp = client
        .post(fk_url)
        .header("content-type", "application/json")
        .body(body.to_string())
        .send()
        .await
        .map_err(|e| format!("the targets' FK: {e}"))?;
    let status = resp.status();
    let bytes = resp
        .bytes()
        .await
        .map_err(|e| format!("the targets' FK: {e}"))?;
    let v: serde_json::Value =
        serde_json::from_slice(&bytes).map_err(|e| format!("the targets' FK: {e}"))?;
    if !status.is_success() {
        return Err(format!("the targets' FK: {status} {v}"));
    }
    let mut out = Vec::with_capacity(rows.len() * 16);
    fn flatten(v: &serde_json::Value, out: &mut Vec<f64>) {
        match v {
            serde_json::Value::Array(a) => a.iter().for_each(|x| flatten(x, out)),
            serde_json::Value::Number(x) => out.push(x.as_f64().unwrap_or(f64::NAN)),
            _ => {}
        }
    }
    flatten(&v["poses"], &mut out);
    Ok(out)
}

/// POSTs `body` to `url` and checks the answer.
pub(crate) async fn call(
    client: &reqwest::Client,
    url: &str,
    body: &Bytes,
    protobuf: bool,
    ex: &Expect,
) -> Result<(), Failure> {
    let media = if protobuf {
        "application/x-protobuf"
    } else {
        "application/json"
    };
    let resp = client
        .post(url)
        .header("content-type", media)
        .body(body.clone())
        .send()
        .await
        .map_err(|e| failure(&e))?;
    let status = resp.status();
    let bytes = resp.bytes().await.map_err(|e| failure(&e))?;
    if !status.is_success() {
        return Err(status_failure(status, &bytes));
    }
    if protobuf {
        let (batch, got) = count_proto(&bytes, url.ends_with("/fk"))
            .map_err(|e| Failure::new("mismatch", format!("protobuf answer: {e}")))?;
        return check_typed(batch, got, ex);
    }
    check_json(&bytes, ex)
}

/// A JSON answer against the number of scalars expected.
fn check_json(bytes: &[u8], ex: &Expect) -> Result<(), Failure> {
    match count_scalars(bytes) {
        None => Err(Failure::new("mismatch", "the body is not a JSON object")),
        Some(got) if got < ex.json || got > ex.json + ex.json_slack => {
            Err(Failure::mismatch("JSON scalars", ex.json, got))
        }
        Some(_) => Ok(()),
    }
}

/// GET `url` (`/healthz`); an error unless a success status.
pub(crate) async fn health(client: &reqwest::Client, url: &str) -> Result<(), Failure> {
    let resp = client.get(url).send().await.map_err(|e| failure(&e))?;
    let status = resp.status();
    let bytes = resp.bytes().await.map_err(|e| failure(&e))?;
    if status.is_success() {
        Ok(())
    } else {
        Err(status_failure(status, &bytes))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ik_bodies_carry_4x4_targets_and_the_frame() {
        let w = workload(Op::Ik, Some("hand"));
        let targets: Vec<f64> = (0..32).map(f64::from).collect();
        let b = json_bodies(&w, &[targets]).expect("built");
        let v: serde_json::Value = serde_json::from_slice(&b[0]).expect("json");
        assert_eq!(v["targets"][1][2], json!([24.0, 25.0, 26.0, 27.0]));
        assert_eq!(v["targets"].as_array().map(Vec::len), Some(2));
        assert_eq!(v["frame"], json!("hand"));
        assert!(v.get("q").is_none());
        // 2 tolerances + per target q (n = 2) and five scalars.
        assert_eq!(w.expected_json(), 2 + 2 * (2 + 5));
        assert_eq!(w.expected_typed(), 2 * 2);
    }

    fn workload(op: Op, frame: Option<&str>) -> Workload {
        Workload {
            op,
            robot: "panda".into(),
            batch: 2,
            dof: 2,
            fk_frames: frame.map(|f| vec![f.to_string()]),
            fk_count: 1,
            frame: frame.map(str::to_string),
            with: Vec::new(),
            pose_format: crate::args::PoseFormatArg::Matrix,
        }
    }

    fn bodies(op: Op, frame: Option<&str>) -> Vec<serde_json::Value> {
        json_bodies(&workload(op, frame), &[vec![0.5, -1.0, 2.0, 0.0]])
            .expect("encoded")
            .iter()
            .map(|b| serde_json::from_slice(b).expect("JSON"))
            .collect()
    }

    #[test]
    fn json_bodies_carry_the_with_options() {
        let with = |op: Op, with: Vec<Extra>| {
            let w = Workload {
                with,
                ..workload(op, Some("hand"))
            };
            let b = json_bodies(&w, &[vec![0.5, -1.0, 2.0, 0.0]]).expect("encoded");
            serde_json::from_slice::<serde_json::Value>(&b[0]).expect("JSON")
        };
        let v = with(
            Op::InverseVelocity,
            vec![
                Extra::Weights,
                Extra::AdaptiveDamping,
                Extra::VelocityLimits,
                Extra::JointLimits,
            ],
        );
        assert_eq!(v["joint_weights"], json!([1.0, 2.0]));
        assert_eq!(v["task_weights"], json!(Extras::TASK_WEIGHTS));
        assert_eq!(
            v["adaptive_damping"],
            json!({"threshold": 0.05, "max": 0.1})
        );
        assert_eq!(
            (&v["velocity_limits"], &v["nullspace_objective"]),
            (&json!(true), &json!("joint_limits"))
        );
        let v = with(
            Op::Compute,
            vec![Extra::Gradient, Extra::Capacity, Extra::Payload],
        );
        assert_eq!(v["singularity"], json!({"frame": "hand", "gradient": true}));
        assert_eq!(
            v["static_torque"],
            json!({"frame": "hand", "payload": {"mass": 1.5, "com": [0.0, 0.0, 0.1]}, "payload_capacity": {}})
        );
        assert_eq!(v["jacobian"], json!({"frame": "hand"}));
        let v = with(Op::StaticTorque, vec![Extra::EffortLimits]);
        assert_eq!(v.get("frame"), None);
        assert_eq!(v["effort_limits"], json!(true));
    }

    #[test]
    fn json_bodies_carry_the_workload() {
        assert_eq!(
            bodies(Op::Fk, None),
            vec![json!({"q": [[0.5, -1.0], [2.0, 0.0]]})]
        );
        assert_eq!(bodies(Op::Fk, Some("hand"))[0]["frames"], json!(["hand"]));
        assert_eq!(
            bodies(Op::Jacobian, Some("hand"))[0]["frame"],
            json!("hand")
        );
        let v = &bodies(Op::InverseVelocity, None)[0];
        assert_eq!((v.get("frame"), &v["twist"]), (None, &json!(TWIST)));
        assert_eq!(
            bodies(Op::StaticTorque, Some("hand"))[0]
                .as_object()
                .map(|o| o.len()),
            Some(1)
        );
        let v = &bodies(Op::FrameVelocity, None)[0];
        assert_eq!((v.get("frames"), &v["qdot"]), (None, &json!(qdot(2))));
        let v = &bodies(Op::FrameVelocity, Some("hand"))[0];
        assert_eq!((&v["frames"], v.get("frame")), (&json!(["hand"]), None));
        let v = &bodies(Op::JacobianDerivative, Some("hand"))[0];
        assert_eq!((&v["frame"], &v["qdot"]), (&json!("hand"), &json!(qdot(2))));
        assert_eq!(v["q"], json!([[0.5, -1.0], [2.0, 0.0]]));
        let c = &bodies(Op::Compute, Some("hand"))[0];
        assert_eq!(c["fk"], json!({"frames": ["hand"]}));
        assert_eq!(c["jacobian"], json!({"frame": "hand"}));
        assert_eq!(c["singularity"], json!({"frame": "hand"}));
        assert_eq!(c["static_torque"], json!({}));
    }

    #[test]
    fn protobuf_bodies_serve_fk_and_compute() {
        let q = [vec![0.5, -1.0, 2.0, 0.0]];
        let fk = proto_bodies(&workload(Op::Fk, None), &q).expect("fk");
        let m = kinserve::api::grpc::pb::ForwardKinematicsRequest::decode(fk[0].clone())
            .expect("an unframed message");
        assert_eq!((m.q.len(), m.batch_size), (4, 2));
        assert!(proto_bodies(&workload(Op::Compute, None), &q).is_ok());
        for op in [Op::Jacobian, Op::FrameVelocity, Op::JacobianDerivative] {
            assert!(proto_bodies(&workload(op, None), &q).is_err(), "{op:?}");
        }
    }

    #[test]
    fn json_answers_are_checked_by_their_scalars() {
        let ex = Expect {
            batch: 1,
            typed: 0,
            json: 3,
            json_slack: 0,
        };
        assert!(check_json(br#"{"poses":[1,2,3],"robot":"x"}"#, &ex).is_ok());
        let f = check_json(br#"{"poses":[1,2]}"#, &ex).expect_err("short");
        // Names that may be `null`: up to json + json_slack.
        let ex2 = Expect {
            json_slack: 1,
            ..ex
        };
        assert!(check_json(br#"{"p":[1,2,3],"joint":null}"#, &ex2).is_ok());
        assert!(check_json(br#"{"p":[1,2,3],"joint":"j"}"#, &ex2).is_ok());
        assert!(check_json(br#"{"p":[1,2,3,4],"joint":null}"#, &ex2).is_err());
        assert_eq!(f.message, "JSON scalars: expected 3 values, got 2");
        let f = check_json(b"[1,2,3]", &ex).expect_err("not an object");
        assert_eq!(f.message, "the body is not a JSON object");
        let f = status_failure(reqwest::StatusCode::SERVICE_UNAVAILABLE, &[b'x'; 400]);
        assert_eq!((f.key.as_str(), f.message.len()), ("http 503", 300));
    }
}
