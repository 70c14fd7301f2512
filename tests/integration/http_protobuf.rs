//! The HTTP transport's protobuf bodies (`Content-Type: application/x-protobuf` on
//! `fk` and `compute`): the gRPC messages over HTTP, the same numbers as JSON, over a
//! real socket.

use crate::common;

use kinserve::api::grpc::pb;
use kinserve::service::Limits;
use prost::Message;
use serde_json::{Value, json};

const PROTOBUF: &str = "application/x-protobuf";

async fn post_proto(base: &str, path: &str, body: Vec<u8>) -> (u16, String, bytes::Bytes) {
    let r = reqwest::Client::new()
        .post(format!("{base}{path}"))
        .header("content-type", PROTOBUF)
        .body(body)
        .send()
        .await
        .expect("send");
    let status = r.status().as_u16();
    let ct = r
        .headers()
        .get("content-type")
        .and_then(|v| v.to_str().ok())
        .unwrap_or("")
        .to_string();
    (status, ct, r.bytes().await.expect("body"))
}

async fn post_json(base: &str, path: &str, body: Value) -> Value {
    let r = reqwest::Client::new()
        .post(format!("{base}{path}"))
        .json(&body)
        .send()
        .await
        .expect("send");
    assert_eq!(r.status().as_u16(), 200);
    r.json().await.expect("json")
}

fn flat(v: &Value, out: &mut Vec<f64>) {
    match v {
        Value::Array(a) => a.iter().for_each(|x| flat(x, out)),
        Value::Number(n) => out.push(n.as_f64().expect("f64")),
        _ => panic!("not numbers: {v}"),
    }
}

fn q_batch(n: usize, b: usize) -> Vec<f64> {
    (0..n * b)
        .map(|i| ((i * 37) % 100) as f64 * 0.05 - 2.5)
        .collect()
}

#[tokio::test]
async fn protobuf_fk_agrees_with_json_bit_for_bit() {
    let (base, _stop) = common::start_http(Limits::default(), None, true).await;
    let (n, b) = (8, 5);
    let q = q_batch(n, b);
    let req = pb::ForwardKinematicsRequest {
        robot: "ignored: the path names the robot".into(),
        q: q.clone(),
        batch_size: b as u32,
        frames: vec!["panda_link8".into(), "panda_hand".into()],
        ..Default::default()
    };
    let (status, ct, body) = post_proto(&base, "/v1/robots/panda/fk", req.encode_to_vec()).await;
    assert_eq!(status, 200);
    assert_eq!(ct, PROTOBUF);
    let got = pb::ForwardKinematicsResponse::decode(body).expect("decodes");
    assert_eq!(got.robot, "panda");
    assert_eq!(
        (got.batch_size, got.batched, got.dof),
        (b as u32, true, n as u32)
    );
    let fk = got.fk.expect("fk");
    assert_eq!(fk.frames, ["panda_link8", "panda_hand"]);
    let rows: Vec<Vec<f64>> = q.chunks(n).map(<[f64]>::to_vec).collect();
    let j = post_json(
        &base,
        "/v1/robots/panda/fk",
        json!({"q": rows, "frames": ["panda_link8", "panda_hand"]}),
    )
    .await;
    let mut want = Vec::new();
    flat(&j["poses"], &mut want);
    assert_eq!(fk.poses.len(), b * 2 * 16);
    assert_eq!(want.len(), fk.poses.len(), "JSON poses: {j}");
    assert!(
        fk.poses
            .iter()
            .zip(&want)
            .all(|(a, w)| a.to_bits() == w.to_bits()),
        "protobuf and JSON poses differ"
    );
}

#[tokio::test]
async fn protobuf_compute_agrees_with_json() {
    let (base, _stop) = common::start_http(Limits::default(), None, true).await;
    let q = vec![0.3, -1.1];
    let req = pb::ComputeRequest {
        q: q.clone(),
        jacobian: Some(pb::JacobianOptions {
            rows: vec!["vx".into(), "vy".into()],
            ..Default::default()
        }),
        singularity: Some(pb::SingularityOptions {
            rows: vec!["vx".into(), "vy".into()],
            ..Default::default()
        }),
        ..Default::default()
    };
    let (status, _, body) =
        post_proto(&base, "/v1/robots/planar_2r/compute", req.encode_to_vec()).await;
    assert_eq!(status, 200);
    let got = pb::ComputeResponse::decode(body).expect("decodes");
    assert!(!got.batched);
    let jac = got.jacobian.expect("jacobian").jacobians;
    let j = post_json(
        &base,
        "/v1/robots/planar_2r/compute",
        json!({"q": q, "jacobian": {"rows": ["vx", "vy"]}, "singularity": {"rows": ["vx", "vy"]}}),
    )
    .await;
    let mut want = Vec::new();
    flat(&j["jacobian"]["jacobians"], &mut want);
    assert_eq!(jac, want);
    let det = got.singularity.expect("singularity").determinant;
    assert_eq!(
        det,
        vec![j["singularity"]["determinant"].as_f64().expect("det")]
    );
}

#[tokio::test]
async fn malformed_or_wrong_protobuf_is_a_clear_400() {
    let (base, _stop) = common::start_http(Limits::default(), None, true).await;
    // Not a protobuf message: field 1 as a varint that never ends.
    let (status, _, body) = post_proto(&base, "/v1/robots/panda/fk", vec![0x08, 0xff]).await;
    assert_eq!(status, 400);
    let v: Value = serde_json::from_slice(&body).expect("a JSON error body");
    assert_eq!(v["error"]["code"], "invalid_protobuf");
    assert!(
        v["error"]["message"]
            .as_str()
            .expect("message")
            .contains("malformed protobuf")
    );
    // A well-formed message with the wrong q length: the service's own error.
    let req = pb::ForwardKinematicsRequest {
        q: vec![0.0; 5],
        batch_size: 1,
        ..Default::default()
    };
    let (status, _, body) = post_proto(&base, "/v1/robots/panda/fk", req.encode_to_vec()).await;
    assert_eq!(status, 400, "{}", String::from_utf8_lossy(&body));
    let v: Value = serde_json::from_slice(&body).expect("a JSON error body");
    assert!(
        v["error"]["message"]
            .as_str()
            .expect("message")
            .contains('q')
    );
    // An unknown robot is 404 as with JSON.
    let (status, _, _) = post_proto(&base, "/v1/robots/nope/fk", req.encode_to_vec()).await;
    assert_eq!(status, 404);
}
