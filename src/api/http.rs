//! HTTP/JSON API (axum).
