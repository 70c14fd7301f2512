//! Regression tests for the inputs found while fuzzing (`fuzz/README.md`): each is
//! fed to the same entry point as its fuzz target (the parsers, the HTTP router, the
//! gRPC routes) and must give an error answer — never a panic, a 5xx / INTERNAL, or
//! a model whose poses at q = 0 are not finite.
//!
//! A test marked `#[ignore = "crash: …"]` still fails on the current code: fix the
//! cause, then remove the `ignore`.
//!
//! The last section replays the committed seed corpora, `fuzz/seeds/<target>/`,
//! through the same entry points and with the same checks as the fuzz targets
//! (`fuzz/fuzz_targets/*.rs`, `fuzz/src/lib.rs`), so that a plain `cargo test` runs
//! every seed. The fuzz crate depends on libfuzzer-sys and is its own workspace, so
//! its checks are copied here rather than shared: keep the two in step.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use axum::body::Body;
use axum::http::{HeaderMap, Request, StatusCode, header};
use bytes::{BufMut, Bytes, BytesMut};
use http_body_util::BodyExt;
use kinserve::api::grpc::{GrpcOptions, grpc_routes, pb};
use kinserve::api::http::{HttpOptions, router};
use kinserve::model::dh::parse_dh_json;
use kinserve::model::urdf::parse_urdf;
use kinserve::service::{Limits, Service};
use kinserve::{RobotModel, Workspace, algo};
use prost::Message;
use tower::ServiceExt;

use crate::common::grpc_raw;

/// The fuzz targets' model invariant, `check_model` of `fuzz/src/lib.rs`: a parsed
/// model has an actuated joint, FK at q = 0 succeeds and gives finite poses for
/// every moving joint and every frame, and every tip is a frame. `what` names the
/// input in the failure messages.
fn check_model(what: &str, model: &RobotModel) {
    assert!(
        model.dof() > 0,
        "{what}: a parsed model has no actuated joint"
    );
    let mut ws = Workspace::new(model);
    algo::forward_kinematics(model, &mut ws, &vec![0.0; model.nq()])
        .unwrap_or_else(|e| panic!("{what}: FK at q = 0 failed on a parsed model: {e}"));
    for (k, p) in ws
        .base_from_joint
        .iter()
        .take(model.num_moving_joints())
        .enumerate()
    {
        assert!(
            p.r.iter().chain(p.p.iter()).all(|v| v.is_finite()),
            "{what}: FK at q = 0: joint {k} (`{}`) has a non-finite pose {p:?}",
            model.joints[k].name
        );
    }
    for f in 0..model.frames.len() {
        let p = algo::frame_pose(model, &ws, f);
        assert!(
            p.rot.iter().chain(p.pos.iter()).all(|v| v.is_finite()),
            "{what}: FK at q = 0: frame {f} (`{}`) has a non-finite pose {p:?}",
            model.frames[f].name
        );
    }
    for t in &model.tips {
        assert!(
            *t < model.frames.len(),
            "{what}: tip index {t} out of range"
        );
    }
}

/// A model document must be refused with a message, or parse into a model that
/// passes [`check_model`] (the `urdf` and `dh` targets).
fn assert_error_or_finite(what: &str, parsed: kinserve::Result<RobotModel>) {
    match parsed {
        Err(e) => assert!(!e.to_string().is_empty(), "{what}: empty error message"),
        Ok(m) => check_model(what, &m),
    }
}

fn service() -> Arc<Service> {
    service_with(Limits::default())
}

fn service_with(limits: Limits) -> Arc<Service> {
    let s = Service::new(limits, 1).expect("service");
    s.registry
        .load_dir(&repo().join("robots"))
        .expect("bundled robots");
    s.set_ready(true);
    Arc::new(s)
}

fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

async fn post_json(app: &axum::Router, uri: &str, body: String) -> (StatusCode, String) {
    let req = Request::builder()
        .method("POST")
        .uri(uri)
        .header(header::CONTENT_TYPE, "application/json")
        .body(Body::from(body))
        .expect("request");
    let resp = app.clone().oneshot(req).await.expect("infallible");
    let status = resp.status();
    let bytes = axum::body::to_bytes(resp.into_body(), usize::MAX)
        .await
        .expect("body");
    (status, String::from_utf8_lossy(&bytes).into_owned())
}

fn http_app(service: Arc<Service>) -> axum::Router {
    router(
        service,
        HttpOptions {
            max_body_bytes: 1 << 20,
            ..HttpOptions::default()
        },
        None,
    )
}

/// A gRPC answer once its body has ended: the status (from the headers of a
/// trailers-only answer, else from the trailers), its message and the DATA bytes.
#[derive(Debug)]
struct GrpcAnswer {
    code: tonic::Code,
    message: String,
    payload: Bytes,
}

/// `grpc-status` of `h`, if any (a status that is not a number fails the test).
fn grpc_status_of(h: &HeaderMap) -> Option<i32> {
    h.get("grpc-status").map(|v| {
        v.to_str()
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or_else(|| panic!("grpc-status {v:?} is not a number"))
    })
}

/// `grpc-message` of `h`, percent-decoded; empty when there is none.
fn grpc_message_of(h: &HeaderMap) -> String {
    h.get("grpc-message")
        .map(|v| percent_decode(v.as_bytes()))
        .unwrap_or_default()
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

/// POSTs the gRPC-framed `body` to `path` on `routes` and reads the whole answer,
/// trailers included. An error of a unary call is a trailers-only answer (the
/// status in the headers, no DATA); any other answer carries the status in the
/// trailers. An answer with no status, or with one in both places, fails the test.
async fn grpc_exchange(
    routes: &tonic::service::Routes,
    path: &str,
    body: Bytes,
    timeout: bool,
) -> GrpcAnswer {
    let mut req = Request::builder()
        .method("POST")
        .uri(path)
        .header(header::CONTENT_TYPE, "application/grpc")
        .header("te", "trailers");
    if timeout {
        req = req.header("grpc-timeout", "20S");
    }
    let req = req.body(Body::from(body)).expect("request");
    let resp = routes.clone().oneshot(req).await.expect("infallible");
    let (parts, body) = resp.into_parts();
    assert_eq!(parts.status, StatusCode::OK, "{path}: HTTP status");
    let collected = body.collect().await.expect("response body");
    let trailers = collected.trailers().cloned();
    let payload = collected.to_bytes();
    let in_trailers = trailers.as_ref().and_then(grpc_status_of);
    let (code, message) = match (grpc_status_of(&parts.headers), in_trailers) {
        (Some(code), None) => {
            assert!(
                payload.is_empty(),
                "{path}: a trailers-only answer (grpc-status {code} in the headers) with {} bytes of DATA",
                payload.len()
            );
            (code, grpc_message_of(&parts.headers))
        }
        (None, Some(code)) => (
            code,
            trailers.as_ref().map(grpc_message_of).unwrap_or_default(),
        ),
        (Some(h), Some(t)) => {
            panic!("{path}: grpc-status {h} in the headers and {t} in the trailers")
        }
        (None, None) => panic!(
            "{path}: the answer has no grpc-status, neither in the headers nor in the trailers ({} bytes of DATA)",
            payload.len()
        ),
    };
    GrpcAnswer {
        code: tonic::Code::from_i32(code),
        message,
        payload,
    }
}

/// A gRPC unary call of `msg` through the real routes over [`service`].
async fn grpc_call(path: &str, msg: &impl Message) -> GrpcAnswer {
    let (routes, _health) = grpc_routes(service(), &GrpcOptions::default());
    let framed = kinserve::api::grpc_bulk::frame_message(msg).expect("small");
    grpc_exchange(&routes, path, framed, false).await
}

// ---------------------------------------------------------------- urdf

/// The input that makes urdf-rs panic (the reliability issue); kinserve reads URDF
/// with roxmltree, which refuses it.
#[test]
fn urdf_rs_panic_input_is_an_error() {
    let r = parse_urdf(r#"<r xmlns="1":=""/>"#);
    assert!(r.is_err(), "{r:?}");
}

/// Two fixed joints of 1e308 m each: every number finite, their sum not (the
/// `urdf` target's FK check, on the code before the 1e9 magnitude limit).
#[test]
fn urdf_chained_huge_origins_are_refused() {
    let urdf = r#"<robot name="r"><link name="a"/><link name="b"/><link name="c"/><link name="d"/>
<joint name="f" type="fixed"><parent link="a"/><child link="b"/><origin xyz="1e308 0 0"/></joint>
<joint name="g" type="fixed"><parent link="b"/><child link="c"/><origin xyz="1e308 0 0"/></joint>
<joint name="j" type="continuous"><parent link="c"/><child link="d"/></joint></robot>"#;
    assert!(parse_urdf(urdf).is_err());
}

/// A chain of mimic joints, each multiplier within the 1e9 limit, whose product is
/// not: 1e9^35 overflows to +inf, so the last joint's value is inf · q (NaN at
/// q = 0) and FK at q = 0 has NaN rotations. Found by the `urdf` target's FK check.
/// `tree::build_model` composed the multipliers and offsets (`mult *= …`,
/// `off += mult * …`, src/model/tree.rs, mimic resolution) without checking the
/// result (fixed in 6b38e1a: the composition must stay within 1e9).
fn mimic_chain_urdf(joints: usize, multiplier: &str) -> String {
    let mut s = String::from(r#"<robot name="mimic_chain">"#);
    for i in 0..=joints {
        s.push_str(&format!(r#"<link name="l{i}"/>"#));
    }
    s.push_str(
        r#"<joint name="j0" type="continuous"><parent link="l0"/><child link="l1"/></joint>"#,
    );
    for i in 1..joints {
        s.push_str(&format!(
            r#"<joint name="j{i}" type="continuous"><parent link="l{i}"/><child link="l{}"/><mimic joint="j{}" multiplier="{multiplier}"/></joint>"#,
            i + 1,
            i - 1
        ));
    }
    s.push_str("</robot>");
    s
}

#[test]
fn urdf_mimic_chain_overflow() {
    assert_error_or_finite("mimic chain", parse_urdf(&mimic_chain_urdf(36, "1e9")));
}

#[test]
fn urdf_short_mimic_chain_is_fine() {
    // Composed multipliers up to 1e9 (1e3 · 1e3 · 1e3) are a valid model ...
    let m = parse_urdf(&mimic_chain_urdf(4, "1e3")).expect("a 3-mimic chain is a valid model");
    check_model("3-mimic chain", &m);
    // ... beyond it the model is refused like any other number beyond 1e9.
    let e = parse_urdf(&mimic_chain_urdf(4, "1e9")).expect_err("composes to 1e27");
    assert!(e.to_string().contains("mimic chain composes"), "{e}");
}

// ---------------------------------------------------------------- dh

/// Two links of 1e308 m (the `dh` target's FK check, before the 1e9 limit).
#[test]
fn dh_chained_huge_lengths_are_refused() {
    let dh = r#"{"name":"x","convention":"standard","joints":[
        {"type":"revolute","a":1e308,"alpha":0},{"type":"revolute","a":1e308,"alpha":0}]}"#;
    assert!(parse_dh_json(dh).is_err());
}

// ---------------------------------------------------------------- http_json

/// Panda's prismatic finger at q = 1e308 (finite): the Jacobian overflowed and the
/// SVD failed, answered 500 `numerical` (before the 1e9 limit on requests).
#[tokio::test]
async fn http_huge_q_is_a_client_error() {
    let app = http_app(service());
    let body = r#"{"q":[0,0,0,0,0,0,0,1e308],"frame":"panda_leftfinger"}"#;
    for op in ["singularity", "inverse-velocity", "jacobian", "fk"] {
        let body = if op == "inverse-velocity" {
            body.replace('}', r#","twist":[1,1,1,1,1,1]}"#)
        } else {
            body.to_string()
        };
        let (status, answer) = post_json(&app, &format!("/v1/robots/panda/{op}"), body).await;
        assert_eq!(status, StatusCode::BAD_REQUEST, "{op}: {answer}");
    }
}

/// The mimic-chain model of [`urdf_mimic_chain_overflow`] through the API. Before
/// 6b38e1a it was stored and its Jacobian was NaN; now the upload is refused (400
/// `invalid_model`) at the first joint whose composed multiplier passes 1e9 — `j2`,
/// 1e9 · 1e9 — and nothing is stored.
#[tokio::test]
async fn http_mimic_chain_model_is_refused() {
    let app = http_app(service());
    let upload = serde_json::json!({"name": "mimic_chain", "urdf": mimic_chain_urdf(36, "1e9")});
    let (status, answer) = post_json(&app, "/v1/robots", upload.to_string()).await;
    assert_eq!(status, StatusCode::BAD_REQUEST, "upload: {answer}");
    let v: serde_json::Value = serde_json::from_str(&answer).expect("a JSON error answer");
    assert_eq!(v["error"]["code"], "invalid_model", "{answer}");
    let message = v["error"]["message"].as_str().expect("an error message");
    assert!(
        message.contains(
            "joint `j2`: its mimic chain composes to multiplier 1e18, offset 0e0, beyond 1e9"
        ),
        "{message}"
    );
    let (status, answer) =
        post_json(&app, "/v1/robots/mimic_chain/fk", r#"{"q":[0.0]}"#.into()).await;
    assert_eq!(
        status,
        StatusCode::NOT_FOUND,
        "a refused model was stored: {answer}"
    );
}

// ---------------------------------------------------------------- grpc_proto

/// The gRPC twin of [`http_huge_q_is_a_client_error`]: INTERNAL before the 1e9
/// limit, INVALID_ARGUMENT now.
#[tokio::test]
async fn grpc_huge_q_is_invalid_argument() {
    let req = pb::SingularityRequest {
        robot: "panda".into(),
        q: vec![0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1e308],
        frame: "panda_leftfinger".into(),
        ..Default::default()
    };
    let a = grpc_call("/kinserve.v1.Kinematics/Singularity", &req).await;
    assert_eq!(a.code, tonic::Code::InvalidArgument, "{a:?}");
}

// ---------------------------------------------------------------- damped least squares

/// The `grpc_proto` crash input `crash-abcf2631dbafe2b52f5663a8dc84b314597c2189`
/// (selector byte 0x05 = InverseVelocity, then the message; `cargo fuzz tmin` could
/// not shrink it): ur5e at q = [0, -1.2, 1.5, -1.9e-183, 1.7e-310, 7.0e-310] (a
/// wrist singularity), twist [0, 0, 0, 0.05, 0, 0], damping λ = 5.4e-22. λ² is far
/// below the rounding of the singular J Jᵀ, so J Jᵀ + λ²I is not numerically
/// positive definite and its Cholesky fails (src/algo/linalg.rs,
/// `damped_least_squares`): `Error::Numerical`, answered INTERNAL (HTTP 500). Fixed:
/// when Cholesky fails the damped solution is formed from the SVD.
const CRASH_DLS_TINY_DAMPING: &[u8] = b"\x05\x0a\x04\x75\x72\x35\x65\x12\x30\x00\x00\x00\x00\x00\x00\x00\x00\x33\x33\x33\x33\x33\x33\xf3\xbf\x00\x00\x00\x00\x00\x00\xf8\x3f\x66\x65\x00\x00\x00\x00\x00\x9a\x99\x99\x99\x99\x99\x1e\x00\x00\x00\x00\x00\x00\x00\x80\x00\x00\x42\x30\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x9a\x99\x99\x99\x28\x99\xa9\x3f\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x51\x7b\x14\xae\x47\xe1\x7a\x84\x3b";

/// An OK InverseVelocity answer: one message, decoding to finite joint velocities.
fn assert_finite_velocities(what: &str, a: &GrpcAnswer) {
    assert_eq!(a.code, tonic::Code::Ok, "{what}: {a:?}");
    let mut payload = a.payload.clone();
    grpc_raw::open_answer(&mut payload).expect("one answer message");
    let resp = pb::InverseVelocityResponse::decode(payload).expect("an InverseVelocityResponse");
    let qdot = resp
        .inverse_velocity
        .as_ref()
        .map(|r| r.qdot.as_slice())
        .unwrap_or_default();
    assert!(
        qdot.len() == 6 && qdot.iter().all(|v| v.is_finite()),
        "{what}: {resp:?}"
    );
}

#[tokio::test]
async fn grpc_tiny_damping_at_a_singularity_is_not_internal() {
    let req = pb::InverseVelocityRequest::decode(&CRASH_DLS_TINY_DAMPING[1..])
        .expect("the fuzz input decodes");
    assert_eq!(req.robot, "ur5e");
    assert_eq!(req.damping, Some(5.421010862427522e-22));
    let a = grpc_call("/kinserve.v1.Kinematics/InverseVelocity", &req).await;
    // Not INTERNAL, nor any other error: the SVD form computes it.
    assert_finite_velocities("the fuzz input (damping 5.4e-22)", &a);
    // The readable form of the same failure.
    let req = pb::InverseVelocityRequest {
        robot: "ur5e".into(),
        q: vec![0.0, -1.2, 1.5, 0.0, 0.0, 0.0],
        twist: vec![0.0, 0.0, 0.0, 0.05, 0.0, 0.0],
        damping: Some(1e-20),
        ..Default::default()
    };
    let a = grpc_call("/kinserve.v1.Kinematics/InverseVelocity", &req).await;
    assert_finite_velocities("damping 1e-20", &a);
}

#[tokio::test]
async fn http_tiny_damping_at_a_singularity_is_not_500() {
    let app = http_app(service());
    let body = r#"{"q":[0,-1.2,1.5,0,0,0],"twist":[0,0,0,0.05,0,0],"damping":1e-20}"#;
    let (status, answer) = post_json(&app, "/v1/robots/ur5e/inverse-velocity", body.into()).await;
    assert!(!status.is_server_error(), "{status} {answer}");
    let body =
        r#"{"q":[0,-1.2,1.5,0,0,0],"inverse_velocity":{"twist":[0,0,0,0.05,0,0],"damping":1e-20}}"#;
    let (status, answer) = post_json(&app, "/v1/robots/ur5e/compute", body.into()).await;
    assert!(!status.is_server_error(), "{status} {answer}");
}

// ---------------------------------------------------------------- seed replay

/// The fuzz targets whose seeds are replayed below: every `fuzz/fuzz_targets/*.rs`
/// ([`fuzz_seed_replay_covers_every_target`]).
const REPLAYED_TARGETS: [&str; 4] = ["dh", "grpc_proto", "http_json", "urdf"];

/// The seeds of `target`, `fuzz/seeds/<target>/*` sorted by name; fails the test when
/// the directory is missing or holds no file, so that a replay never tests nothing.
fn seeds(target: &str) -> Vec<(String, Vec<u8>)> {
    let dir = repo().join("fuzz/seeds").join(target);
    let entries =
        std::fs::read_dir(&dir).unwrap_or_else(|e| panic!("seed directory {}: {e}", dir.display()));
    let mut out: Vec<(String, Vec<u8>)> = entries
        .map(|e| e.expect("seed directory entry").path())
        .filter(|p| p.is_file())
        .map(|p| {
            let name = format!(
                "{target}/{}",
                p.file_name().expect("a file name").to_string_lossy()
            );
            let data = std::fs::read(&p).unwrap_or_else(|e| panic!("{name}: {e}"));
            (name, data)
        })
        .collect();
    out.sort();
    assert!(!out.is_empty(), "no seeds in {}", dir.display());
    out
}

fn file_stems(dir: &Path, ext: Option<&str>) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("directory entry").path())
        .filter(|p| ext.is_none_or(|x| p.extension().is_some_and(|e| e == x)))
        .map(|p| {
            p.file_stem()
                .expect("a file name")
                .to_string_lossy()
                .into_owned()
        })
        .collect();
    v.sort();
    v
}

/// Every fuzz target has a seed directory, and every one is replayed here.
#[test]
fn fuzz_seed_replay_covers_every_target() {
    let fuzz: PathBuf = repo().join("fuzz");
    assert_eq!(
        file_stems(&fuzz.join("fuzz_targets"), Some("rs")),
        REPLAYED_TARGETS,
        "the fuzz targets and the seed replays of this file"
    );
    assert_eq!(
        file_stems(&fuzz.join("seeds"), None),
        REPLAYED_TARGETS,
        "fuzz/seeds/ and the seed replays of this file"
    );
}

/// The service of the fuzz targets (`fuzz/src/lib.rs`, `service`): the bundled
/// robots, ready, one CPU thread, a 10 s request timeout.
fn fuzz_service() -> Arc<Service> {
    service_with(Limits {
        request_timeout: std::time::Duration::from_secs(10),
        ..Limits::default()
    })
}

/// `robot_names` of `fuzz/src/lib.rs`: the registered robots by name (sorted), the
/// first by content id, an unknown name. The selector bytes of the seeds index it.
fn fuzz_robot_names(service: &Service) -> Vec<String> {
    let list = service.registry.list();
    let mut v: Vec<String> = list.iter().map(|e| e.name.clone()).collect();
    v.push(list[0].id.clone());
    v.push("no_such_robot".into());
    v
}

/// The `urdf` and `dh` targets: every seed (lossily as text) is refused with a
/// message or parses into a model that passes [`check_model`].
fn replay_model_seeds(target: &str, parse: fn(&str) -> kinserve::Result<RobotModel>) {
    let (mut parsed, mut refused) = (0, 0);
    for (name, data) in seeds(target) {
        match parse(&String::from_utf8_lossy(&data)) {
            Ok(model) => {
                check_model(&name, &model);
                parsed += 1;
            }
            Err(e) => {
                assert!(
                    !e.to_string().is_empty(),
                    "{name}: an error without a message"
                );
                println!("{name}: refused: {e}");
                refused += 1;
            }
        }
    }
    println!(
        "fuzz seeds replayed: {target}: {} ({parsed} parsed, {refused} refused)",
        parsed + refused
    );
}

#[test]
fn fuzz_seeds_urdf() {
    replay_model_seeds("urdf", parse_urdf);
}

#[test]
fn fuzz_seeds_dh() {
    replay_model_seeds("dh", parse_dh_json);
}

/// Endpoint of each `http_json` selector value; `None` is `POST /v1/robots`.
const HTTP_OPS: [Option<&str>; 8] = [
    Some("fk"),
    Some("jacobian"),
    Some("inverse-velocity"),
    Some("singularity"),
    Some("static-torque"),
    Some("compute"),
    None,
    Some("compute"),
];

/// The `http_json` target: selector byte (bits 0–2 endpoint, bits 3–7 robot), then
/// the body, POSTed to the router. Never a 5xx other than 503 / 504, the answer is
/// JSON, an error answer is `{"error": {"code": string, "message": string}}`, a
/// successful upload names the robot (which is deleted again).
#[tokio::test]
async fn fuzz_seeds_http_json() {
    let service = fuzz_service();
    let names = fuzz_robot_names(&service);
    let app = router(
        service.clone(),
        HttpOptions {
            max_body_bytes: 1 << 20,
            admin_token: None,
        },
        None,
    );
    let mut tally = std::collections::BTreeMap::<u16, usize>::new();
    let seeds = seeds("http_json");
    for (name, data) in &seeds {
        let Some((&sel, body)) = data.split_first() else {
            panic!("{name}: an empty seed (the target skips it: it tests nothing)");
        };
        let robot = &names[usize::from(sel >> 3) % names.len()];
        let op = HTTP_OPS[usize::from(sel & 7)];
        let uri = match op {
            Some(op) => format!("/v1/robots/{robot}/{op}"),
            None => "/v1/robots".to_string(),
        };
        let req = Request::builder()
            .method("POST")
            .uri(&uri)
            .header(header::CONTENT_TYPE, "application/json")
            .body(Body::from(body.to_vec()))
            .expect("request");
        let resp = app.clone().oneshot(req).await.expect("infallible");
        let status = resp.status();
        let answer = resp
            .into_body()
            .collect()
            .await
            .expect("response body")
            .to_bytes();
        let text = String::from_utf8_lossy(&answer);
        println!("{name}: POST {uri} -> {status}");
        assert!(
            !status.is_server_error()
                || status == StatusCode::SERVICE_UNAVAILABLE
                || status == StatusCode::GATEWAY_TIMEOUT,
            "{name}: POST {uri} answered {status}: {text}"
        );
        let v: serde_json::Value = serde_json::from_slice(&answer).unwrap_or_else(|e| {
            panic!(
                "{name}: POST {uri} answered {status} with a body that is not JSON ({e}): {text}"
            )
        });
        if status.is_success() {
            if op.is_none() {
                let uploaded = v["name"]
                    .as_str()
                    .unwrap_or_else(|| panic!("{name}: the upload answer names no robot: {v}"));
                let _ = service.delete(uploaded);
            }
        } else {
            assert!(
                v["error"]["code"].is_string() && v["error"]["message"].is_string(),
                "{name}: POST {uri} answered {status} with a malformed error body: {v}"
            );
        }
        *tally.entry(status.as_u16()).or_default() += 1;
    }
    println!(
        "fuzz seeds replayed: http_json: {} (HTTP status: count {tally:?})",
        seeds.len()
    );
}

/// Appends one uncompressed gRPC frame holding `msg` (also a message prost does
/// not decode, which [`kinserve::api::grpc_bulk::frame_message`] cannot frame).
fn grpc_frame(out: &mut BytesMut, msg: &[u8]) {
    out.put_u8(0);
    out.put_u32(u32::try_from(msg.len()).expect("small message"));
    out.put_slice(msg);
}

/// The messages of a gRPC body; a malformed frame fails the test.
fn grpc_messages<'a>(what: &str, mut body: &'a [u8]) -> Vec<&'a [u8]> {
    let mut out = Vec::new();
    while !body.is_empty() {
        assert!(body.len() >= 5, "{what}: truncated gRPC frame header");
        assert_eq!(body[0], 0, "{what}: compressed answer");
        let len = u32::from_be_bytes([body[1], body[2], body[3], body[4]]) as usize;
        assert!(body.len() >= 5 + len, "{what}: truncated gRPC frame");
        out.push(&body[5..5 + len]);
        body = &body[5 + len..];
    }
    out
}

/// `data` decoded as `M`, its robot replaced (through `set`) and re-encoded; or
/// `data` itself when prost does not decode it. The flag: decoded.
fn grpc_unary<M: Message + Default>(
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

/// Every answer message decodes as the method's response type `R`.
type AnswerCheck = fn(&str, &[&[u8]]);

fn decode_answers<R: Message + Default>(what: &str, answers: &[&[u8]]) {
    for a in answers {
        if let Err(e) = R::decode(*a) {
            panic!(
                "{what}: an answer does not decode as {}: {e}",
                std::any::type_name::<R>()
            );
        }
    }
}

/// The `grpc_proto` target: selector byte (bits 0–2 method, bits 3–6 robot
/// override, bit 7 `grpc-timeout: 20S`), then the request (`Stream`: up to 16
/// length-delimited messages), gRPC-framed to the tonic routes. Never INTERNAL,
/// UNKNOWN or UNIMPLEMENTED; an undecodable unary request is INVALID_ARGUMENT;
/// every answer message decodes as the response type; a status is in the headers
/// or the trailers ([`grpc_exchange`]). Successful uploads are deleted again.
#[tokio::test]
async fn fuzz_seeds_grpc_proto() {
    let service = fuzz_service();
    let names = fuzz_robot_names(&service);
    let (routes, _health) = grpc_routes(
        service.clone(),
        &GrpcOptions {
            max_message_bytes: 4 << 20,
            admin_token: None,
            ..GrpcOptions::default()
        },
    );
    let mut tally = std::collections::BTreeMap::<String, usize>::new();
    let seeds = seeds("grpc_proto");
    for (name, data) in &seeds {
        let Some((&sel, data)) = data.split_first() else {
            panic!("{name}: an empty seed (the target skips it: it tests nothing)");
        };
        let robot = match usize::from((sel >> 3) & 0x0f) {
            0 => None,
            i => Some(names[(i - 1) % names.len()].as_str()),
        };
        let mut body = BytesMut::new();
        let mut upload_name = None;
        let mut decoded = true;
        let (path, check): (&str, AnswerCheck) = match sel & 7 {
            0 => {
                let (m, ok) = grpc_unary(data, robot, |m: &mut pb::ComputeRequest, r| m.robot = r);
                decoded = ok;
                grpc_frame(&mut body, &m);
                (
                    "/kinserve.v1.Kinematics/Compute",
                    decode_answers::<pb::ComputeResponse>,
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
                        grpc_frame(&mut body, before);
                        decoded = false;
                        break;
                    };
                    if let (Some(s), Some(r)) = (m.settings.as_mut(), robot) {
                        s.robot = r.to_string();
                    }
                    grpc_frame(&mut body, &m.encode_to_vec());
                }
                (
                    "/kinserve.v1.Kinematics/Stream",
                    decode_answers::<pb::StreamResponse>,
                )
            }
            2 => {
                match pb::UploadRequest::decode(data) {
                    Ok(m) => upload_name = Some(m.name),
                    Err(_) => decoded = false,
                }
                grpc_frame(&mut body, data);
                (
                    "/kinserve.v1.Robots/Upload",
                    decode_answers::<pb::UploadResponse>,
                )
            }
            3 => {
                let (m, ok) = grpc_unary(data, robot, |m: &mut pb::ForwardKinematicsRequest, r| {
                    m.robot = r
                });
                decoded = ok;
                grpc_frame(&mut body, &m);
                (
                    "/kinserve.v1.Kinematics/ForwardKinematics",
                    decode_answers::<pb::ForwardKinematicsResponse>,
                )
            }
            4 => {
                let (m, ok) = grpc_unary(data, robot, |m: &mut pb::JacobianRequest, r| m.robot = r);
                decoded = ok;
                grpc_frame(&mut body, &m);
                (
                    "/kinserve.v1.Kinematics/Jacobian",
                    decode_answers::<pb::JacobianResponse>,
                )
            }
            5 => {
                let (m, ok) = grpc_unary(data, robot, |m: &mut pb::InverseVelocityRequest, r| {
                    m.robot = r
                });
                decoded = ok;
                grpc_frame(&mut body, &m);
                (
                    "/kinserve.v1.Kinematics/InverseVelocity",
                    decode_answers::<pb::InverseVelocityResponse>,
                )
            }
            6 => {
                let (m, ok) =
                    grpc_unary(data, robot, |m: &mut pb::SingularityRequest, r| m.robot = r);
                decoded = ok;
                grpc_frame(&mut body, &m);
                (
                    "/kinserve.v1.Kinematics/Singularity",
                    decode_answers::<pb::SingularityResponse>,
                )
            }
            _ => {
                let (m, ok) = grpc_unary(data, robot, |m: &mut pb::StaticTorqueRequest, r| {
                    m.robot = r
                });
                decoded = ok;
                grpc_frame(&mut body, &m);
                (
                    "/kinserve.v1.Kinematics/StaticTorque",
                    decode_answers::<pb::StaticTorqueResponse>,
                )
            }
        };
        let a = grpc_exchange(&routes, path, body.freeze(), sel & 0x80 != 0).await;
        println!("{name}: {path} -> {:?} {}", a.code, a.message);
        assert!(
            !matches!(
                a.code,
                tonic::Code::Internal | tonic::Code::Unknown | tonic::Code::Unimplemented
            ),
            "{name}: {path} answered {:?}: {}",
            a.code,
            a.message
        );
        if !decoded && sel & 7 != 1 {
            assert_eq!(
                a.code,
                tonic::Code::InvalidArgument,
                "{name}: {path}: undecodable request: {}",
                a.message
            );
        }
        check(name, &grpc_messages(name, &a.payload));
        if a.code == tonic::Code::Ok
            && let Some(uploaded) = upload_name
        {
            let _ = service.delete(&uploaded);
        }
        *tally.entry(format!("{:?}", a.code)).or_default() += 1;
    }
    println!(
        "fuzz seeds replayed: grpc_proto: {} (grpc-status: count {tally:?})",
        seeds.len()
    );
}
