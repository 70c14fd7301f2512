//! The OpenAPI document of the HTTP API, served at `GET /openapi.json`.

use axum::Json;
use axum::response::{IntoResponse, Response};

/// The OpenAPI 3.1 document (kept in sync with the router by `tests/http.rs`).
pub fn document() -> serde_json::Value {
    serde_json::from_str(include_str!("openapi.json")).unwrap_or(serde_json::Value::Null)
}

pub(crate) async fn openapi_json() -> Response {
    Json(document()).into_response()
}
