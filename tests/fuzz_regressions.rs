//! Regression tests for the inputs found while fuzzing (`fuzz/README.md`): each is
//! fed to the same entry point as its fuzz target (the parsers, the HTTP router, the
//! gRPC routes) and must give an error answer — never a panic, a 5xx / INTERNAL, or
//! a model whose poses at q = 0 are not finite.
//!
//! A test marked `#[ignore = "crash: …"]` still fails on the current code: fix the
//! cause, then remove the `ignore`.

use std::sync::Arc;

use axum::body::Body;
use axum::http::{Request, StatusCode, header};
use kinserve::api::grpc::{GrpcOptions, grpc_routes, pb};
use kinserve::api::http::{HttpOptions, router};
use kinserve::model::dh::parse_dh_json;
use kinserve::model::urdf::parse_urdf;
use kinserve::service::{Limits, Service};
use kinserve::{RobotModel, Workspace, algo};
use prost::Message;
use tower::ServiceExt;

/// The fuzz targets' model invariant (`fuzz/src/lib.rs`, `check_model`): FK at
/// q = 0 gives finite poses for every moving joint and every frame.
fn assert_finite_at_zero(model: &RobotModel) {
    let mut ws = Workspace::new(model);
    algo::forward_kinematics(model, &mut ws, &vec![0.0; model.dof()]).expect("FK at q = 0");
    for f in 0..model.frames.len() {
        let p = algo::frame_pose(model, &ws, f);
        assert!(
            p.rot.iter().chain(p.pos.iter()).all(|v| v.is_finite()),
            "frame `{}` has a non-finite pose at q = 0: {p:?}",
            model.frames[f].name
        );
    }
}

/// A model document must be refused, or parse into a model with finite poses.
fn assert_error_or_finite(what: &str, parsed: kinserve::Result<RobotModel>) {
    match parsed {
        Err(e) => assert!(!e.to_string().is_empty(), "{what}: empty error message"),
        Ok(m) => assert_finite_at_zero(&m),
    }
}

fn service() -> Arc<Service> {
    let s = Service::new(Limits::default(), 1).expect("service");
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("robots");
    s.registry.load_dir(&dir).expect("bundled robots");
    s.set_ready(true);
    Arc::new(s)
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

/// A gRPC unary call through the real routes; the answer's `grpc-status`.
async fn grpc_call(path: &str, msg: &impl Message) -> i32 {
    let (routes, _health) = grpc_routes(service(), &GrpcOptions::default());
    let framed = kinserve::api::grpc_bulk::frame_message(msg).expect("small");
    let req = Request::builder()
        .method("POST")
        .uri(path)
        .header(header::CONTENT_TYPE, "application/grpc")
        .header("te", "trailers")
        .body(Body::from(framed))
        .expect("request");
    let resp = routes.oneshot(req).await.expect("infallible");
    // An error of a unary call is a trailers-only answer: the status is in the
    // headers. An OK answer carries it in the trailers (0 here).
    resp.headers()
        .get("grpc-status")
        .map_or(0, |v| v.to_str().expect("ascii").parse().expect("numeric"))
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
    assert_finite_at_zero(&m);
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

/// The mimic-chain model of [`urdf_mimic_chain_overflow`] through the API: once
/// uploaded, its Jacobian is NaN and the singularity analysis must not be a 5xx.
#[tokio::test]
async fn http_mimic_chain_model_is_refused_or_computes() {
    let app = http_app(service());
    let upload = serde_json::json!({"name": "mimic_chain", "urdf": mimic_chain_urdf(36, "1e9")});
    let (status, answer) = post_json(&app, "/v1/robots", upload.to_string()).await;
    if status.is_client_error() {
        return; // refused at upload: fixed
    }
    assert!(status.is_success(), "upload: {status} {answer}");
    for (op, body) in [
        ("singularity", r#"{"q":[0.0]}"#),
        ("fk", r#"{"q":[0.0]}"#),
        ("inverse-velocity", r#"{"q":[0.0],"twist":[0,0,0,0,0,0]}"#),
    ] {
        let (status, answer) =
            post_json(&app, &format!("/v1/robots/mimic_chain/{op}"), body.into()).await;
        assert!(!status.is_server_error(), "{op}: {status} {answer}");
        assert!(
            !answer.contains("null"),
            "{op}: non-finite numbers in {answer}"
        );
    }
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
    let code = grpc_call("/kinserve.v1.Kinematics/Singularity", &req).await;
    assert_eq!(code, tonic::Code::InvalidArgument as i32);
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

#[tokio::test]
async fn grpc_tiny_damping_at_a_singularity_is_not_internal() {
    let req = pb::InverseVelocityRequest::decode(&CRASH_DLS_TINY_DAMPING[1..])
        .expect("the fuzz input decodes");
    assert_eq!(req.robot, "ur5e");
    assert_eq!(req.damping, Some(5.421010862427522e-22));
    let code = grpc_call("/kinserve.v1.Kinematics/InverseVelocity", &req).await;
    assert!(
        code != tonic::Code::Internal as i32,
        "INTERNAL for a tiny damping at a singularity"
    );
    // The readable form of the same failure.
    let req = pb::InverseVelocityRequest {
        robot: "ur5e".into(),
        q: vec![0.0, -1.2, 1.5, 0.0, 0.0, 0.0],
        twist: vec![0.0, 0.0, 0.0, 0.05, 0.0, 0.0],
        damping: Some(1e-20),
        ..Default::default()
    };
    let code = grpc_call("/kinserve.v1.Kinematics/InverseVelocity", &req).await;
    assert!(
        code != tonic::Code::Internal as i32,
        "INTERNAL for damping 1e-20"
    );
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
