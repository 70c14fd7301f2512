//! Health, readiness, metrics and the web inspector's assets.

use super::*;

#[utoipa::path(
    get, path = "/healthz", tag = "operations", operation_id = "healthz",
    summary = "Liveness: the process answers",
    responses((status = 200, description = "Alive", body = doc::HealthResponse)),
)]
pub(super) async fn healthz() -> Response {
    Json(serde_json::json!({"status": "ok"})).into_response()
}

#[utoipa::path(
    get, path = "/readyz", tag = "operations", operation_id = "readyz",
    summary = "Readiness: bundled robots loaded and not shutting down",
    responses(
        (status = 200, description = "Ready", body = doc::ReadyResponse),
        (status = 503, description = "Starting or draining (shutting down)", body = doc::NotReadyResponse),
    ),
)]
pub(super) async fn readyz(State(st): State<AppState>) -> Response {
    if st.service.is_ready() {
        // Degraded (the shared store down) stays ready: the robots held are served.
        let degraded = st.service.degraded();
        let mut body = serde_json::json!({"status": "ready", "robots": st.service.registry.len()});
        if !degraded.is_empty() {
            body["degraded"] = degraded.into();
        }
        Json(body).into_response()
    } else {
        let status = if st.service.is_draining() {
            "draining"
        } else {
            "starting"
        };
        (
            StatusCode::SERVICE_UNAVAILABLE,
            Json(serde_json::json!({"status": status})),
        )
            .into_response()
    }
}

#[utoipa::path(
    get, path = "/metrics", tag = "operations", operation_id = "metrics",
    summary = "Prometheus metrics (text exposition format 0.0.4)",
    responses(
        (status = 200, description = "The metrics (`kinserve_requests_total`, \
            `kinserve_errors_total`, `kinserve_request_seconds`, `kinserve_configurations_total`, \
            `kinserve_models_cached`, `kinserve_requests_in_flight`, \
            `kinserve_abandoned_batches_total`, `kinserve_abandoned_configurations_total`, ...)",
            content_type = "text/plain; version=0.0.4", body = String),
        (status = 404, description = "Metrics are not enabled in this process", content_type = "text/plain", body = String),
    ),
)]
pub(super) async fn metrics_endpoint(State(st): State<AppState>) -> Response {
    metrics::gauge!("kinserve_models_cached").set(st.service.registry.len() as f64);
    metrics::gauge!("kinserve_requests_in_flight").set(st.service.in_flight() as f64);
    match &st.metrics {
        Some(h) => (
            [(header::CONTENT_TYPE, "text/plain; version=0.0.4")],
            h.render(),
        )
            .into_response(),
        None => (StatusCode::NOT_FOUND, "metrics are not enabled").into_response(),
    }
}

// ---------- the web inspector (static assets embedded in the binary) ----------

/// `Cache-Control` of the inspector's assets: they change only with the binary.
pub(super) const ASSET_CACHE: &str = "public, max-age=300";

pub(super) fn asset(content_type: &'static str, body: &'static str) -> Response {
    (
        [
            (header::CONTENT_TYPE, content_type),
            (header::CACHE_CONTROL, ASSET_CACHE),
        ],
        body,
    )
        .into_response()
}

#[utoipa::path(
    get, path = "/", tag = "inspector", operation_id = "inspector",
    summary = "The web inspector: an HTML page over this API (robot, joint sliders, 3D view, \
        pose, Jacobian, singularity map)",
    responses((status = 200, description = "The page", content_type = "text/html; charset=utf-8", body = String)),
)]
pub(super) async fn inspector_page() -> Response {
    asset(
        "text/html; charset=utf-8",
        include_str!("../inspector/index.html"),
    )
}

#[utoipa::path(
    get, path = "/inspector/app.js", tag = "inspector", operation_id = "inspector_js",
    summary = "The web inspector's script",
    responses((status = 200, description = "The script", content_type = "text/javascript; charset=utf-8", body = String)),
)]
pub(super) async fn inspector_js() -> Response {
    asset(
        "text/javascript; charset=utf-8",
        include_str!("../inspector/app.js"),
    )
}

#[utoipa::path(
    get, path = "/inspector/style.css", tag = "inspector", operation_id = "inspector_css",
    summary = "The web inspector's style sheet",
    responses((status = 200, description = "The style sheet", content_type = "text/css; charset=utf-8", body = String)),
)]
pub(super) async fn inspector_css() -> Response {
    asset(
        "text/css; charset=utf-8",
        include_str!("../inspector/style.css"),
    )
}
