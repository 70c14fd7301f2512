//! HTTP/JSON API (axum). Thin handlers: decode JSON → [`crate::service`] → encode.
//! Error codes and their statuses come from [`super::errors`].

use std::sync::Arc;
use std::time::Instant;

use axum::extract::{DefaultBodyLimit, FromRequest, Path, Request, State};
use axum::http::{HeaderMap, StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::{Json, Router};
use serde::{Deserialize, Serialize};

use super::errors::{ErrorCode, code_of};
use super::json::{self, JsonWriter, NumArray, QJson, batch_shape};
use super::wire::codec::WireMessage;
mod answer;
mod bodies;
mod ik;
mod kinematics;
pub mod openapi;
mod operations;
mod robots;

use crate::error::Error;
use crate::model::ModelFormat;
use crate::registry::{ModelEntry, UploadOutcome};
use crate::service::{
    CapacitySpec, ComputeRequest, ComputeResponse, FkOut, FkSpec, FrameVelocityOut,
    FrameVelocitySpec, GravitySpec, JacobianDerivativeOut, JacobianDerivativeSpec, JacobianOut,
    JacobianSpec, JointLimitsSpec, LimitsMode, NullspaceObjective, Op, PayloadSpec, PointSpec,
    PoseFormat, Service, SingularityOut, SingularitySpec, TorqueOut, TorqueSpec, VelocityOut,
    VelocitySpec, frames_from, record_request, reference_from, rows_from,
};
use answer::*;
use bodies::*;
use ik::*;
use kinematics::*;
use openapi as doc;
use operations::*;
use robots::*;

/// Default of [`HttpOptions::max_body_bytes`] (and of the server's `--max-body-bytes`).
pub const DEFAULT_MAX_BODY_BYTES: usize = 64 * 1024 * 1024;

/// Options of the HTTP transport.
#[derive(Debug, Clone)]
pub struct HttpOptions {
    /// Largest request body (bytes).
    pub max_body_bytes: usize,
    /// When set, uploads and deletes need `Authorization: Bearer <token>`.
    pub admin_token: Option<String>,
}

impl Default for HttpOptions {
    fn default() -> Self {
        Self {
            max_body_bytes: DEFAULT_MAX_BODY_BYTES,
            admin_token: None,
        }
    }
}

#[derive(Clone)]
struct AppState {
    service: Arc<Service>,
    opts: Arc<HttpOptions>,
    metrics: Option<metrics_exporter_prometheus::PrometheusHandle>,
}

/// An error answer: status + `{"error": {"code", "message"}}`, the status that of
/// the code ([`ErrorCode::http_status`]).
#[derive(Debug)]
pub struct ApiError {
    code: ErrorCode,
    message: String,
}

impl ApiError {
    fn new(code: ErrorCode, message: impl Into<String>) -> Self {
        Self {
            code,
            message: message.into(),
        }
    }
}

impl From<Error> for ApiError {
    fn from(e: Error) -> Self {
        ApiError::new(code_of(&e), e.to_string())
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let status = self.code.http_status();
        let body =
            serde_json::json!({"error": {"code": self.code.name(), "message": self.message}});
        let mut resp = (status, Json(body)).into_response();
        if status == StatusCode::SERVICE_UNAVAILABLE {
            resp.headers_mut()
                .insert(header::RETRY_AFTER, header::HeaderValue::from_static("1"));
        }
        resp
    }
}

/// The media type of the protobuf bodies: the gRPC messages of
/// `proto/kinserve/v1/kinserve.proto` on HTTP, for bulk users (`fk` and `compute`).
pub const PROTOBUF: &str = "application/x-protobuf";

/// Whether the request body is protobuf (`Content-Type: application/x-protobuf`).
fn is_protobuf(headers: &HeaderMap) -> bool {
    headers
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.split(';').next())
        .is_some_and(|v| v.trim().eq_ignore_ascii_case(PROTOBUF))
}

/// The whole request body: 413 `limit_exceeded` past the body limit
/// (`DefaultBodyLimit`), else 400 with `bad_code` when it cannot be read.
async fn read_body(req: Request, bad_code: ErrorCode) -> Result<axum::body::Bytes, ApiError> {
    axum::body::Bytes::from_request(req, &())
        .await
        .map_err(|rej| {
            if rej.status() == StatusCode::PAYLOAD_TOO_LARGE {
                ApiError {
                    code: ErrorCode::LimitExceeded,
                    message: "request body exceeds the limit (--max-body-bytes)".into(),
                }
            } else {
                ApiError {
                    code: bad_code,
                    message: rej.body_text(),
                }
            }
        })
}

/// The 413 of a body whose `Content-Length` is past the limit ([`super::oversize`]).
fn declared_too_large(declared: u64, limit: usize) -> Response {
    ApiError {
 code: ErrorCode::LimitExceeded,
 message: format!(
            "request body exceeds the limit (--max-body-bytes): Content-Length {declared} > {limit} bytes"
        ),
    }
    .into_response()
}

/// Reads a protobuf request body as `M` (400 when it does not decode, 413 past the
/// body limit).
async fn proto_body<M: WireMessage>(req: Request) -> Result<M, ApiError> {
    let mut bytes = read_body(req, ErrorCode::InvalidProtobuf).await?;
    super::wire::codec::decode_request(&mut bytes).map_err(|e| ApiError {
        code: ErrorCode::InvalidProtobuf,
        message: format!("malformed protobuf message: {e}"),
    })
}

/// A protobuf answer (the bulk answers by the gRPC codec's block encoder).
fn proto_response<M: WireMessage>(msg: &M) -> Response {
    let mut buf = Vec::with_capacity(msg.encoded_len());
    if !msg.encode_bulk(&mut buf) {
        msg.encode_raw(&mut buf);
    }
    ([(header::CONTENT_TYPE, PROTOBUF)], buf).into_response()
}

/// `Json` whose rejection is our error body (400 for malformed JSON, 413 too large).
pub struct AppJson<T>(pub T);

impl<S: Send + Sync, T: JsonBody> FromRequest<S> for AppJson<T> {
    type Rejection = ApiError;
    async fn from_request(req: Request, _state: &S) -> Result<Self, Self::Rejection> {
        let is_json = req
            .headers()
            .get(header::CONTENT_TYPE)
            .and_then(|v| v.to_str().ok())
            .map(|v| {
                let essence = v
                    .split(';')
                    .next()
                    .unwrap_or("")
                    .trim()
                    .to_ascii_lowercase();
                essence == "application/json" || essence.ends_with("+json")
            })
            .unwrap_or(false);
        if !is_json {
            return Err(ApiError {
                code: ErrorCode::UnsupportedMediaType,
                message: "expected a request body with `Content-Type: application/json`".into(),
            });
        }
        let bytes = read_body(req, ErrorCode::InvalidJson).await?;
        decode_json(&bytes).map(AppJson)
    }
}

/// A JSON request body type. Those with a top-level `q` (every kinematics body) read it
/// by the fast path of [`json::split_q`].
pub trait JsonBody: serde::de::DeserializeOwned {
    /// Whether the body has a top-level `q` ([`Self::q_slot`] is `Some`).
    const HAS_Q: bool = false;
    /// The body's `q`, when it has one.
    fn q_slot(&mut self) -> Option<&mut NumArray> {
        None
    }
}

/// Reads a JSON object body as `T`: `q` (when `T` has one) by hand, the rest by serde;
/// a body that the fast path passes on, or whose rest fails, is read again whole by
/// [`decode_json_serde`], so that every error is worded as before.
fn decode_json<T: JsonBody>(bytes: &[u8]) -> Result<T, ApiError> {
    if T::HAS_Q
        && let Some((q, rest)) = json::split_q(bytes)
        && let Ok(mut body) = decode_json_serde::<T>(&rest)
        && let Some(slot) = body.q_slot()
    {
        *slot = q;
        return Ok(body);
    }
    decode_json_serde(bytes)
}

/// Reads a JSON object body as `T` with serde, 400 `invalid_json` naming the field of
/// a type error.
fn decode_json_serde<T: serde::de::DeserializeOwned>(bytes: &[u8]) -> Result<T, ApiError> {
    // serde_path_to_error names the field a type error is in (`damping: invalid
    // type: string …`), which serde_json alone does not.
    let mut de = serde_json::Deserializer::from_slice(bytes);
    let invalid = |message: String| ApiError {
        code: ErrorCode::InvalidJson,
        message,
    };
    let value = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        invalid(if path.is_empty() || path == "." {
            format!("invalid JSON body: {inner}")
        } else {
            format!("invalid JSON body: {path}: {inner}")
        })
    })?;
    de.end()
        .map_err(|e| invalid(format!("invalid JSON body: {e}")))?;
    let JsonObject(value) = value;
    Ok(value)
}

/// A request body, which must be a JSON object. serde's derived structs also accept a
/// JSON array of the field values in declaration order (`[[0.3, 0.5], ["tip"]]` as an
/// `FkBody`); this reads `T` from the map form only, so an array is a type error.
struct JsonObject<T>(T);

impl<'de, T: Deserialize<'de>> Deserialize<'de> for JsonObject<T> {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V<T>(std::marker::PhantomData<T>);
        impl<'de, T: Deserialize<'de>> serde::de::Visitor<'de> for V<T> {
            type Value = JsonObject<T>;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a JSON object")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                map: A,
            ) -> Result<Self::Value, A::Error> {
                T::deserialize(serde::de::value::MapAccessDeserializer::new(map)).map(JsonObject)
            }
        }
        d.deserialize_map(V(std::marker::PhantomData))
    }
}

// ---------- handlers ----------

fn status_label(r: &Result<Response, ApiError>) -> &'static str {
    match r {
        Ok(_) => "ok",
        Err(e) => e.code.name(),
    }
}

async fn observed<F>(op: Op, f: F) -> Response
where
    F: std::future::Future<Output = Result<Response, ApiError>>,
{
    let t = Instant::now();
    let r = f.await;
    record_request(op, "http", status_label(&r), t.elapsed());
    match r {
        Ok(resp) => resp,
        Err(e) => e.into_response(),
    }
}

fn check_admin(opts: &HttpOptions, headers: &HeaderMap) -> Result<(), ApiError> {
    crate::auth::check_admin(
        opts.admin_token.as_deref(),
        headers
            .get(header::AUTHORIZATION)
            .and_then(|v| v.to_str().ok()),
        "`Authorization: Bearer <admin token>`",
    )
    .map_err(ApiError::from)
}

async fn not_found() -> Response {
    ApiError {
        code: ErrorCode::NotFound,
        message: "no such endpoint; see GET /openapi.json".into(),
    }
    .into_response()
}

async fn method_not_allowed() -> Response {
    ApiError {
        code: ErrorCode::MethodNotAllowed,
        message: "this endpoint does not take that method; see GET /openapi.json".into(),
    }
    .into_response()
}

/// Sheds a compute request before its body is parsed when no compute slot is free
/// (or the server is draining): under overload the async workers then do not spend
/// their time parsing bodies that would be refused anyway, and health checks stay
/// quick. The operation's own handler still takes the slot (or sheds) as usual.
async fn shed_early(
    State(st): State<AppState>,
    req: Request,
    next: axum::middleware::Next,
) -> Response {
    if let Err(e) = st.service.check_capacity() {
        let segment = req.uri().path().rsplit('/').next().unwrap_or("");
        let op = Op::from_http_segment(segment).unwrap_or(Op::Compute);
        // Read the body (without parsing it, which is the expensive part) so that
        // the client gets the 503 instead of a reset connection mid-upload, and the
        // keep-alive connection stays usable.
        let limit = st.opts.max_body_bytes.max(1024);
        let _ = axum::body::to_bytes(req.into_body(), limit).await;
        record_request(op, "http", code_of(&e).name(), std::time::Duration::ZERO);
        return ApiError::from(e).into_response();
    }
    next.run(req).await
}

/// The HTTP methods the router serves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verb {
    Get,
    Post,
    Delete,
}

impl Verb {
    /// The method's name on the wire (`GET`, ...).
    pub fn name(self) -> &'static str {
        match self {
            Verb::Get => "GET",
            Verb::Post => "POST",
            Verb::Delete => "DELETE",
        }
    }
    fn filter(self) -> axum::routing::MethodFilter {
        use axum::routing::MethodFilter;
        match self {
            Verb::Get => MethodFilter::GET,
            Verb::Post => MethodFilter::POST,
            Verb::Delete => MethodFilter::DELETE,
        }
    }
}

/// One route: method, path template, whether a full service sheds it before its body
/// is parsed (the kinematics operations), and its handler.
struct Route {
    verb: Verb,
    path: &'static str,
    shed: bool,
    handler: axum::routing::MethodRouter<AppState>,
}

fn route<H, T>(verb: Verb, path: &'static str, shed: bool, handler: H) -> Route
where
    H: axum::handler::Handler<T, AppState>,
    T: 'static,
{
    Route {
        verb,
        path,
        shed,
        handler: axum::routing::on(verb.filter(), handler),
    }
}

/// Every route of the HTTP server, declared once: [`router`] serves exactly these and
/// [`routes`] lists them (the OpenAPI test checks the document against that list).
fn table() -> Vec<Route> {
    use Verb::{Delete, Get, Post};
    vec![
        route(Get, "/", false, inspector_page),
        route(Get, "/inspector/app.js", false, inspector_js),
        route(Get, "/inspector/style.css", false, inspector_css),
        route(Get, "/healthz", false, healthz),
        route(Get, "/readyz", false, readyz),
        route(Get, "/metrics", false, metrics_endpoint),
        route(Get, "/openapi.json", false, openapi::openapi_json),
        route(Post, "/v1/robots", false, upload),
        route(Get, "/v1/robots", false, list),
        route(Get, "/v1/robots/{robot}", false, get_robot),
        route(Delete, "/v1/robots/{robot}", false, delete_robot),
        route(Post, "/v1/robots/{robot}/fk", true, fk),
        route(Post, "/v1/robots/{robot}/jacobian", true, jacobian),
        route(
            Post,
            "/v1/robots/{robot}/inverse-velocity",
            true,
            inverse_velocity,
        ),
        route(Post, "/v1/robots/{robot}/singularity", true, singularity),
        route(
            Post,
            "/v1/robots/{robot}/static-torque",
            true,
            static_torque,
        ),
        route(
            Post,
            "/v1/robots/{robot}/frame-velocity",
            true,
            frame_velocity,
        ),
        route(
            Post,
            "/v1/robots/{robot}/jacobian-derivative",
            true,
            jacobian_derivative,
        ),
        route(Post, "/v1/robots/{robot}/compute", true, compute),
        route(Post, "/v1/robots/{robot}/ik", true, ik),
    ]
}

/// The (method, path template) of every route [`router`] serves, in declaration order.
pub fn routes() -> Vec<(Verb, &'static str)> {
    table().into_iter().map(|r| (r.verb, r.path)).collect()
}

/// The HTTP router over `service`.
pub fn router(
    service: Arc<Service>,
    opts: HttpOptions,
    metrics: Option<metrics_exporter_prometheus::PrometheusHandle>,
) -> Router {
    let max_body = opts.max_body_bytes.max(1024);
    let state = AppState {
        service,
        opts: Arc::new(opts),
        metrics,
    };
    let (mut plain, mut shed) = (Router::new(), Router::new());
    for r in table() {
        if r.shed {
            shed = shed.route(r.path, r.handler);
        } else {
            plain = plain.route(r.path, r.handler);
        }
    }
    plain
        .merge(shed.route_layer(axum::middleware::from_fn_with_state(
            state.clone(),
            shed_early,
        )))
        .fallback(not_found)
        .method_not_allowed_fallback(method_not_allowed)
        .layer(DefaultBodyLimit::max(max_body))
        .layer(axum::middleware::from_fn_with_state(
            super::oversize::Oversize {
                limit: max_body,
                answer: declared_too_large,
            },
            super::oversize::refuse,
        ))
        .layer(tower_http::catch_panic::CatchPanicLayer::custom(|_| {
            ApiError {
                code: ErrorCode::Internal,
                message: "internal error".into(),
            }
            .into_response()
        }))
        .with_state(state)
}

/// Serves `router` on `listener` (TCP_NODELAY on every connection) until `shutdown`
/// resolves; requests in flight finish first.
pub async fn serve_http(
    listener: tokio::net::TcpListener,
    router: Router,
    shutdown: impl std::future::Future<Output = ()> + Send + 'static,
) -> std::io::Result<()> {
    use axum::serve::ListenerExt;
    let listener = listener.tap_io(|tcp| {
        // Best effort: a socket that refuses NODELAY still works, only slower.
        let _ = tcp.set_nodelay(true);
    });
    axum::serve(listener, router)
        .with_graceful_shutdown(shutdown)
        .await
}
