//! HTTP/JSON request bodies through the real axum router
//! (`kinserve::api::http::router`) over a service with the bundled robots.
//!
//! Input: one selector byte, then the request body. Selector bits 0–2 pick the
//! endpoint ([`OPS`]), bits 3–7 the robot (bundled robots by name, the first by
//! content id, then an unknown name). Checked: no panic, no 5xx answer other than
//! 503/504, every answer is JSON, every error answer is
//! `{"error": {"code", "message"}}`, and a successful upload is a description.
#![no_main]

use std::sync::OnceLock;

use axum::body::Body;
use http::{Request, StatusCode, header};
use http_body_util::BodyExt;
use kinserve::api::http::{HttpOptions, router};
use libfuzzer_sys::fuzz_target;
use tower::ServiceExt;

/// Endpoint of each selector value; `None` is `POST /v1/robots` (upload).
const OPS: [Option<&str>; 8] = [
    Some("fk"),
    Some("jacobian"),
    Some("inverse-velocity"),
    Some("singularity"),
    Some("static-torque"),
    Some("compute"),
    None,
    Some("compute"),
];

fn app() -> &'static axum::Router {
    static R: OnceLock<axum::Router> = OnceLock::new();
    R.get_or_init(|| {
        router(
            kinserve_fuzz::service(),
            HttpOptions {
                max_body_bytes: 1 << 20,
                admin_token: None,
            },
            None,
        )
    })
}

fuzz_target!(|data: &[u8]| {
    let Some((&sel, body)) = data.split_first() else {
        return;
    };
    let names = kinserve_fuzz::robot_names();
    let robot = &names[usize::from(sel >> 3) % names.len()];
    let op = OPS[usize::from(sel & 7)];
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
    let (status, answer) = kinserve_fuzz::runtime().block_on(async {
        let resp = app().clone().oneshot(req).await.expect("infallible");
        let status = resp.status();
        let bytes = resp
            .into_body()
            .collect()
            .await
            .expect("response body")
            .to_bytes();
        (status, bytes)
    });
    if kinserve_fuzz::debug() {
        eprintln!(
            "POST {uri} -> {status} {}",
            String::from_utf8_lossy(&answer[..answer.len().min(300)])
        );
    }
    if status.is_server_error() && kinserve_fuzz::masked(&String::from_utf8_lossy(&answer)) {
        return; // a known failure, masked by KINSERVE_FUZZ_MASK
    }
    assert!(
        !status.is_server_error()
            || status == StatusCode::SERVICE_UNAVAILABLE
            || status == StatusCode::GATEWAY_TIMEOUT,
        "POST {uri} answered {status}: {}",
        String::from_utf8_lossy(&answer)
    );
    let v: serde_json::Value = serde_json::from_slice(&answer).unwrap_or_else(|e| {
        panic!(
            "POST {uri} answered {status} with a body that is not JSON ({e}): {}",
            String::from_utf8_lossy(&answer)
        )
    });
    if status.is_success() {
        if op.is_none() {
            let name = v["name"].as_str().expect("upload answer names the robot");
            kinserve_fuzz::forget_upload(name);
        }
    } else {
        assert!(
            v["error"]["code"].is_string() && v["error"]["message"].is_string(),
            "POST {uri} answered {status} with a malformed error body: {v}"
        );
    }
});
