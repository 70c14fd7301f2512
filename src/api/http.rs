//! HTTP/JSON API (axum). Thin handlers: decode JSON → [`crate::service`] → encode.
//! Error codes and their statuses come from [`super::errors`].

use std::sync::Arc;
use std::time::Instant;

use axum::extract::{DefaultBodyLimit, FromRequest, Path, Request, State};
use axum::http::{HeaderMap, StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use axum::{Json, Router};
use serde::{Deserialize, Serialize};

use super::errors::{ErrorCode, code_of};
use super::json::{self, JsonWriter, NumArray, batch_shape};
use super::openapi as doc;
use crate::error::Error;
use crate::model::ModelFormat;
use crate::registry::{ModelEntry, UploadOutcome};
use crate::service::{
    ComputeRequest, ComputeResponse, FkOut, FkSpec, GravitySpec, JacobianOut, JacobianSpec, Op,
    Service, SingularityOut, SingularitySpec, TorqueOut, TorqueSpec, VelocityOut, VelocitySpec,
    frames_from, record_request, reference_from, rows_from,
};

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
async fn proto_body<M: prost::Message + Default + 'static>(req: Request) -> Result<M, ApiError> {
    let mut bytes = read_body(req, ErrorCode::InvalidProtobuf).await?;
    super::wire::codec::decode_request(&mut bytes).map_err(|e| ApiError {
        code: ErrorCode::InvalidProtobuf,
        message: format!("malformed protobuf message: {e}"),
    })
}

/// A protobuf answer (the bulk answers by the gRPC codec's block encoder).
fn proto_response<M: prost::Message + 'static>(msg: &M) -> Response {
    let mut buf = Vec::with_capacity(msg.encoded_len());
    if !super::wire::codec::encode_bulk(msg as &dyn std::any::Any, &mut buf) {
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

// ---------- request bodies ----------
//
// The `ToSchema` derives and doc comments below are the request schemas of the
// OpenAPI document (`super::openapi`); `tests/openapi.rs` checks them against the
// server.

/// Uploads a model into the cache: exactly one of `urdf` and `dh`.
#[derive(Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
struct UploadBody {
    /// Cache name: 1–128 characters of `A-Z a-z 0-9 _ . -` (so never `sha256:…`, which
    /// addresses a model by content id).
    #[schema(min_length = 1, max_length = 128, pattern = "^[A-Za-z0-9_.-]{1,128}$")]
    name: String,
    /// The model as a URDF document (XML text): `revolute`, `continuous`, `prismatic`,
    /// `fixed` and `mimic` joints; `<inertial>` masses for gravity. Give `urdf` or `dh`,
    /// not both.
    urdf: Option<String>,
    /// The DH table: a JSON object (or a string holding it).
    #[schema(schema_with = super::openapi::dh_table_schema)]
    dh: Option<serde_json::Value>,
    /// Replace a model with different content already cached under `name` (answer
    /// `outcome: "replaced"`). Default `false`: different content under an existing name
    /// is a 409 `already_exists`. Bundled robots are never replaced.
    #[serde(default)]
    replace: bool,
}

/// Declares an operation's part of `compute` (`$part`) and its single-operation body
/// (`$body`: `q` and the same fields), from one list of fields, and
/// `$body::split` into `q` and the part.
///
/// The body spells the fields out instead of `#[serde(flatten)]`-ing the part: flatten
/// buffers the unknown keys into a map and deserializes the part from it, which loses
/// the field path, so a wrong-typed field (`"damping": "x"`) was reported without its
/// name; spelled out, `serde_path_to_error` (in [`AppJson`]) names it as it does in
/// `compute`. It also keeps `deny_unknown_fields` exact and the OpenAPI schema one
/// flat object.
macro_rules! operation_body {
    (
        $(#[$body_meta:meta])*
        body $body:ident;
        $(#[$part_meta:meta])*
        part $part:ident;
        fields {
            $( $(#[$field_meta:meta])* $field:ident : $ty:ty, )*
        }
    ) => {
        $(#[$part_meta])*
        #[derive(Deserialize, utoipa::ToSchema)]
        #[serde(deny_unknown_fields)]
        struct $part {
            $( $(#[$field_meta])* $field: $ty, )*
        }

        $(#[$body_meta])*
        #[derive(Deserialize, utoipa::ToSchema)]
        #[serde(deny_unknown_fields)]
        struct $body {
            /// Joint configurations, B×n, or one n-vector (then the answer is unbatched);
            /// n and the joint order are those of `GET /v1/robots/{robot}` → `joints`.
            q: NumArray,
            $( $(#[$field_meta])* $field: $ty, )*
        }

        impl JsonBody for $body {
            const HAS_Q: bool = true;
            fn q_slot(&mut self) -> Option<&mut NumArray> {
                Some(&mut self.q)
            }
        }

        impl $body {
            /// `q` and the operation's part.
            fn split(self) -> (NumArray, $part) {
                (self.q, $part { $( $field: self.$field, )* })
            }
        }
    };
}

operation_body! {
    /// Forward kinematics: the poses of frames for every configuration.
    body FkBody;
    /// The forward-kinematics part of `compute`; `{}` asks for every tip.
    #[derive(Default)]
    part FkPart;
    fields {
        /// Frames whose poses to return, in this order (no repeats, at least one);
        /// default: every tip of the model.
        #[schema(min_items = 1)]
        frames: Option<Vec<String>>,
    }
}

operation_body! {
    /// The geometric Jacobian of a frame (or of a point fixed to it).
    body JacobianBody;
    /// The Jacobian part of `compute`; `{}` asks for the single tip's full Jacobian.
    #[derive(Default)]
    part JacobianPart;
    fields {
        /// The frame; default: the model's single tip (400 `frame_required` on a tree
        /// with several tips).
        frame: Option<String>,
        /// Axes of the Jacobian rows; default `base`.
        #[schema(value_type = Option<super::openapi::ReferenceName>)]
        reference: Option<String>,
        /// Rows to keep, in this order (no repeats); default all six, `[wx, wy, wz, vx,
        /// vy, vz]`.
        #[schema(value_type = Option<Vec<super::openapi::RowName>>, min_items = 1, max_items = 6)]
        rows: Option<Vec<String>>,
        /// Offset `[x, y, z]` (m) of the point from the frame origin, in the frame's
        /// axes; default the origin. The linear rows are then the velocity of that point.
        #[schema(min_items = 3, max_items = 3)]
        point: Option<Vec<f64>>,
    }
}

operation_body! {
    /// Joint velocities q̇ that realise a twist: q̇ = J⁺ξ (+ (I − J⁺J) q̇₀), or damped
    /// least squares.
    body VelocityBody;
    /// The inverse-velocity part of `compute` (also the body of `inverse-velocity`,
    /// with `q`).
    part VelocityPart;
    fields {
        /// The task twist ξ = [ω; v] (rad/s, m/s) in `reference` axes: B×m, or one
        /// m-vector for every configuration. m = len(`rows`) × number of frames, frame
        /// by frame.
        twist: NumArray,
        /// The task frame; default: the model's single tip. Give `frame` or `frames`,
        /// not both.
        frame: Option<String>,
        /// Several frames stacked into one task, in this order (no repeats, at least
        /// one). Give `frame` or `frames`, not both.
        #[schema(min_items = 1)]
        frames: Option<Vec<String>>,
        /// Rows of the task kept for every frame, in this order (no repeats); default
        /// all six.
        #[schema(value_type = Option<Vec<super::openapi::RowName>>, min_items = 1, max_items = 6)]
        rows: Option<Vec<String>>,
        /// Axes of the twist; default `base`.
        #[schema(value_type = Option<super::openapi::ReferenceName>)]
        reference: Option<String>,
        /// Damping λ ≥ 0. λ > 0: damped least squares q̇ = Jᵀ(JJᵀ + λ²I)⁻¹ξ
        /// (Cholesky); default 0: the pseudo-inverse by SVD.
        #[schema(minimum = 0.0)]
        damping: Option<f64>,
        /// Relative rank tolerance of the pseudo-inverse: singular values below
        /// `rank_tolerance`·σ₁ count as zero. ≥ 0, default 1e-6.
        #[schema(minimum = 0.0)]
        rank_tolerance: Option<f64>,
        /// A joint velocity q̇₀ projected through (I − J⁺J) and added (a motion that
        /// does not disturb the task): B×n, or one n-vector for every configuration.
        nullspace: Option<NumArray>,
    }
}

operation_body! {
    /// Singularity analysis of a frame's (reduced) Jacobian.
    body SingularityBody;
    /// The singularity part of `compute`; `{}` analyses the single tip's full Jacobian.
    #[derive(Default)]
    part SingularityPart;
    fields {
        /// The frame; default: the model's single tip (400 `frame_required` on a tree
        /// with several tips).
        frame: Option<String>,
        /// Rows of the Jacobian analysed, in this order (no repeats); default all six.
        #[schema(value_type = Option<Vec<super::openapi::RowName>>, min_items = 1, max_items = 6)]
        rows: Option<Vec<String>>,
        /// Axes of the Jacobian; default `base`. Singular values do not depend on it,
        /// the directions do.
        #[schema(value_type = Option<super::openapi::ReferenceName>)]
        reference: Option<String>,
        /// `singular` is σ_min < `threshold`·σ₁. ≥ 0, default 1e-3.
        #[schema(minimum = 0.0)]
        threshold: Option<f64>,
    }
}

/// Gravity: `true` (0, 0, −9.81) m/s², `false` (none), or the gravity vector
/// `[gx, gy, gz]` (m/s², base axes). Default: on without a `wrench`, off with one.
#[derive(utoipa::ToSchema)]
#[serde(untagged)]
enum GravityJson {
    /// `true`: gravity (0, 0, −9.81) m/s² in the base frame; `false`: no gravity.
    Flag(bool),
    /// The gravity vector `[gx, gy, gz]` (m/s², base axes).
    Vector([f64; 3]),
}

impl<'de> Deserialize<'de> for GravityJson {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = GravityJson;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("`gravity`: true, false or [gx, gy, gz]")
            }
            fn visit_bool<E: serde::de::Error>(self, v: bool) -> Result<GravityJson, E> {
                Ok(GravityJson::Flag(v))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> Result<GravityJson, A::Error> {
                let mut g = [0.0; 3];
                for (i, slot) in g.iter_mut().enumerate() {
                    *slot = seq.next_element::<f64>()?.ok_or_else(|| {
                        serde::de::Error::custom(format!("`gravity`: expected 3 numbers, got {i}"))
                    })?;
                }
                if seq.next_element::<serde::de::IgnoredAny>()?.is_some() {
                    return Err(serde::de::Error::custom(
                        "`gravity`: expected 3 numbers, got more",
                    ));
                }
                Ok(GravityJson::Vector(g))
            }
        }
        d.deserialize_any(V)
    }
}

operation_body! {
    /// Static joint torques: τ = Jᵀw for a wrench at a frame, plus the gravity-holding
    /// torque τ_g of the link masses.
    body TorqueBody;
    /// The static-torque part of `compute`; `{}` is the gravity torque alone.
    #[derive(Default)]
    part TorquePart;
    fields {
        /// The wrench w = [n; f] (N·m about the frame point, then N) that the robot
        /// exerts **on** the environment at `frame`, in `reference` axes: B×6, or one
        /// 6-vector for every configuration. Omitted: no wrench (gravity only).
        wrench: Option<NumArray>,
        /// Frame where the wrench acts; default: the model's single tip. Used only with
        /// `wrench`.
        frame: Option<String>,
        /// Axes of the wrench; default `base`. Used only with `wrench`.
        #[schema(value_type = Option<super::openapi::ReferenceName>)]
        reference: Option<String>,
        /// Include τ_g = −Σ J_{v,c}ᵀ m g: `true`, `false` or `[gx, gy, gz]`. Default: on
        /// without a `wrench`, off with one.
        gravity: Option<GravityJson>,
    }
}

/// Several outputs over the same configurations, one FK pass per configuration: give
/// at least one part.
#[derive(Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
struct ComputeBody {
    /// Joint configurations, B×n, or one n-vector (then the answer is unbatched).
    q: NumArray,
    /// Poses (as `POST …/fk` without `q`).
    fk: Option<FkPart>,
    /// Jacobian (as `POST …/jacobian` without `q`).
    jacobian: Option<JacobianPart>,
    /// Joint velocities (as `POST …/inverse-velocity` without `q`).
    inverse_velocity: Option<VelocityPart>,
    /// Singularity analysis (as `POST …/singularity` without `q`).
    singularity: Option<SingularityPart>,
    /// Static torques (as `POST …/static-torque` without `q`).
    static_torque: Option<TorquePart>,
}

impl JsonBody for ComputeBody {
    const HAS_Q: bool = true;
    fn q_slot(&mut self) -> Option<&mut NumArray> {
        Some(&mut self.q)
    }
}

impl JsonBody for UploadBody {}

impl From<FkPart> for FkSpec {
    fn from(p: FkPart) -> Self {
        FkSpec { frames: p.frames }
    }
}

impl TryFrom<JacobianPart> for JacobianSpec {
    type Error = Error;
    fn try_from(p: JacobianPart) -> Result<Self, Error> {
        Ok(JacobianSpec {
            frame: p.frame,
            reference: reference_from(p.reference.as_deref())?,
            rows: rows_from(p.rows.as_deref())?,
            point: p.point,
        })
    }
}

impl TryFrom<VelocityPart> for VelocitySpec {
    type Error = Error;
    fn try_from(p: VelocityPart) -> Result<Self, Error> {
        Ok(VelocitySpec {
            frames: frames_from(p.frame, p.frames)?,
            rows: rows_from(p.rows.as_deref())?,
            reference: reference_from(p.reference.as_deref())?,
            twist: p.twist.0,
            damping: p.damping,
            rank_tolerance: p.rank_tolerance,
            nullspace: p.nullspace.map(|n| n.0),
        })
    }
}

impl TryFrom<SingularityPart> for SingularitySpec {
    type Error = Error;
    fn try_from(p: SingularityPart) -> Result<Self, Error> {
        Ok(SingularitySpec {
            frame: p.frame,
            rows: rows_from(p.rows.as_deref())?,
            reference: reference_from(p.reference.as_deref())?,
            threshold: p.threshold,
        })
    }
}

impl TryFrom<TorquePart> for TorqueSpec {
    type Error = Error;
    fn try_from(p: TorquePart) -> Result<Self, Error> {
        Ok(TorqueSpec {
            wrench: p.wrench.map(|w| w.0),
            frame: p.frame,
            reference: reference_from(p.reference.as_deref())?,
            gravity: match p.gravity {
                None => GravitySpec::Auto,
                Some(GravityJson::Flag(true)) => GravitySpec::On,
                Some(GravityJson::Flag(false)) => GravitySpec::Off,
                Some(GravityJson::Vector(g)) => GravitySpec::Vector(g),
            },
        })
    }
}

// ---------- responses ----------

/// A per-configuration scalar list: `[v…]` when batched, `v` when not.
struct PerConfig<'a, T: Serialize>(&'a [T], bool);

impl<T: Serialize> Serialize for PerConfig<'_, T> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        // serde_json writes non-finite f64 as `null` (condition_number at σ_min = 0).
        if self.1 {
            self.0.serialize(s)
        } else {
            match self.0.first() {
                Some(v) => v.serialize(s),
                None => s.serialize_none(),
            }
        }
    }
}

fn description(e: &ModelEntry) -> serde_json::Value {
    let m = &e.model;
    let joints: Vec<_> = m
        .actuated
        .iter()
        .map(|j| {
            serde_json::json!({
                "name": j.name, "type": j.jtype.as_str(),
                "lower": j.lower.is_finite().then_some(j.lower),
                "upper": j.upper.is_finite().then_some(j.upper),
            })
        })
        .collect();
    serde_json::json!({
        "id": e.id, "name": e.name, "robot_name": m.name, "dof": m.dof(), "joints": joints,
        "frames": m.frame_names(), "tips": m.tip_names(), "mass": m.total_mass,
        "bundled": e.bundled,
        "format": match e.format { ModelFormat::Urdf => "urdf", ModelFormat::Dh => "dh" },
    })
}

// Response bodies, written straight from the service's buffers into one pre-sized
// buffer by `JsonWriter` (no intermediate `serde_json::Value`): the bulk number arrays by
// its nested-array writer, names and per-configuration scalars by serde_json. `robot` is
// set on a part when it is the whole answer of a single-operation endpoint. The keys and
// their order are those of the response schemas of `super::openapi`.

/// Why an answer could not be written: a serde_json error (which writing to a `Vec`
/// does not give) or a non-finite number in a number array (which the service does not
/// produce).
enum WriteError {
    Json(serde_json::Error),
    NonFinite(json::NonFiniteOutput),
}

impl From<serde_json::Error> for WriteError {
    fn from(e: serde_json::Error) -> Self {
        WriteError::Json(e)
    }
}

impl From<json::NonFiniteOutput> for WriteError {
    fn from(e: json::NonFiniteOutput) -> Self {
        WriteError::NonFinite(e)
    }
}

impl From<WriteError> for ApiError {
    fn from(e: WriteError) -> Self {
        match e {
            WriteError::Json(e) => ApiError {
                code: ErrorCode::Internal,
                message: format!("cannot encode the response: {e}"),
            },
            WriteError::NonFinite(e) => Error::Numerical {
                message: e.to_string(),
            }
            .into(),
        }
    }
}

/// Writes the parts of a compute answer into one JSON document.
struct AnswerWriter<'a> {
    w: JsonWriter,
    r: &'a ComputeResponse,
}

impl AnswerWriter<'_> {
    /// `key` = the number array `data` of per-configuration shape `dims`.
    fn nested(&mut self, key: &str, data: &[f64], dims: &[usize]) -> Result<(), WriteError> {
        self.w.key(key);
        let shape = batch_shape(self.r.batched, self.r.batch, dims);
        Ok(self.w.nested(key, data, &shape)?)
    }

    /// `key` = `value` (serde_json).
    fn field<T: Serialize + ?Sized>(&mut self, key: &str, value: &T) -> Result<(), WriteError> {
        self.w.key(key);
        Ok(self.w.value(value)?)
    }

    /// `key` = a per-configuration scalar list.
    fn per_config<T: Serialize>(&mut self, key: &str, v: &[T]) -> Result<(), WriteError> {
        self.field(key, &PerConfig(v, self.r.batched))
    }

    fn robot(&mut self, robot: Option<&str>) -> Result<(), WriteError> {
        match robot {
            Some(r) => self.field("robot", r),
            None => Ok(()),
        }
    }

    fn fk(&mut self, fk: &FkOut, robot: Option<&str>) -> Result<(), WriteError> {
        self.w.begin_object();
        self.robot(robot)?;
        self.field("frames", &fk.frames)?;
        self.nested("poses", &fk.poses, &[fk.frames.len(), 4, 4])?;
        self.w.end_object();
        Ok(())
    }

    fn jacobian(&mut self, j: &JacobianOut, robot: Option<&str>) -> Result<(), WriteError> {
        self.w.begin_object();
        self.robot(robot)?;
        self.field("frame", &j.frame)?;
        self.field("reference", j.reference.as_str())?;
        self.field("rows", &j.rows)?;
        self.field("columns", &j.columns)?;
        self.nested("jacobians", &j.jacobians, &[j.rows.len(), self.r.dof])?;
        self.w.end_object();
        Ok(())
    }

    fn velocity(&mut self, v: &VelocityOut, robot: Option<&str>) -> Result<(), WriteError> {
        self.w.begin_object();
        self.robot(robot)?;
        self.field("frames", &v.frames)?;
        self.field("rows", &v.rows)?;
        self.nested("qdot", &v.qdot, &[self.r.dof])?;
        self.per_config("rank", &v.rank)?;
        self.per_config("sigma_min", &v.sigma_min)?;
        self.field("damping", &v.damping)?;
        self.per_config("residual", &v.residual)?;
        self.w.end_object();
        Ok(())
    }

    fn singularity(&mut self, s: &SingularityOut, robot: Option<&str>) -> Result<(), WriteError> {
        self.w.begin_object();
        self.robot(robot)?;
        self.field("frame", &s.frame)?;
        self.field("rows", &s.rows)?;
        self.field("threshold", &s.threshold)?;
        self.nested("singular_values", &s.singular_values, &[s.k])?;
        self.per_config("manipulability", &s.manipulability)?;
        // `null` where σ_min = 0 (serde_json writes non-finite f64 as `null`).
        self.per_config("condition_number", &s.condition_number)?;
        if let Some(d) = &s.determinant {
            self.per_config("determinant", d)?;
        }
        self.per_config("singular", &s.singular)?;
        self.nested("lost_direction", &s.lost_direction, &[s.rows.len()])?;
        self.nested("null_motion", &s.null_motion, &[self.r.dof])?;
        self.w.end_object();
        Ok(())
    }

    fn torque(&mut self, t: &TorqueOut, robot: Option<&str>) -> Result<(), WriteError> {
        self.w.begin_object();
        self.robot(robot)?;
        self.field("reference", t.reference.as_str())?;
        self.nested("torque", &t.torque, &[self.r.dof])?;
        if let Some(f) = &t.frame {
            self.field("frame", f)?;
        }
        if let Some(g) = &t.gravity_torque {
            self.nested("gravity_torque", g, &[self.r.dof])?;
        }
        if let Some(g) = &t.gravity {
            self.field("gravity", g)?;
        }
        self.w.end_object();
        Ok(())
    }
}

/// The JSON answer of a compute request: the part `key` (with `robot` in it), or all
/// parts when None.
fn write_answer(r: &ComputeResponse, key: Option<Op>) -> Result<Vec<u8>, ApiError> {
    let missing = || Error::Numerical {
        message: "the requested part is missing".into(),
    };
    // The bulk numbers at their longest, their brackets, and the names: one allocation,
    // no copy while writing.
    let numbers = r.fk.as_ref().map_or(0, |f| f.poses.len())
        + r.jacobian.as_ref().map_or(0, |j| j.jacobians.len())
        + r.inverse_velocity
            .as_ref()
            .map_or(0, |v| v.qdot.len() + 3 * v.rank.len())
        + r.singularity.as_ref().map_or(0, |s| {
            s.singular_values.len() + s.lost_direction.len() + s.null_motion.len() + 5 * r.batch
        })
        + r.static_torque.as_ref().map_or(0, |t| {
            t.torque.len() + t.gravity_torque.as_ref().map_or(0, Vec::len)
        });
    let mut a = AnswerWriter {
        w: JsonWriter::with_capacity(numbers * (json::NUMBER_ROOM + 2) + 4096),
        r,
    };
    let robot = Some(r.robot.as_str());
    match key {
        None => {
            a.w.begin_object();
            a.field("robot", &r.robot)?;
            if let Some(fk) = &r.fk {
                a.w.key(Op::Fk.name());
                a.fk(fk, None)?;
            }
            if let Some(j) = &r.jacobian {
                a.w.key(Op::Jacobian.name());
                a.jacobian(j, None)?;
            }
            if let Some(v) = &r.inverse_velocity {
                a.w.key(Op::InverseVelocity.name());
                a.velocity(v, None)?;
            }
            if let Some(s) = &r.singularity {
                a.w.key(Op::Singularity.name());
                a.singularity(s, None)?;
            }
            if let Some(t) = &r.static_torque {
                a.w.key(Op::StaticTorque.name());
                a.torque(t, None)?;
            }
            a.w.end_object();
        }
        Some(Op::Fk) => a.fk(r.fk.as_ref().ok_or_else(missing)?, robot)?,
        Some(Op::Jacobian) => a.jacobian(r.jacobian.as_ref().ok_or_else(missing)?, robot)?,
        Some(Op::InverseVelocity) => {
            a.velocity(r.inverse_velocity.as_ref().ok_or_else(missing)?, robot)?
        }
        Some(Op::Singularity) => {
            a.singularity(r.singularity.as_ref().ok_or_else(missing)?, robot)?
        }
        Some(Op::StaticTorque) => a.torque(r.static_torque.as_ref().ok_or_else(missing)?, robot)?,
        Some(other) => {
            return Err(Error::Numerical {
                message: format!("`{}` is not a part of a compute answer", other.name()),
            }
            .into());
        }
    }
    Ok(a.w.into_bytes())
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

#[utoipa::path(
    post, path = "/v1/robots", tag = "robots", operation_id = "upload",
    summary = "Upload a robot model (URDF or DH table) into the cache",
    description = "Parses, checks and caches a model under `name`. Sending the same content \
        again answers 200 with `outcome: \"unchanged\"`; different content under an existing \
        name needs `replace: true`. When the server has an admin token (`--admin-token`), \
        the request needs `Authorization: Bearer <token>`.",
    request_body = UploadBody,
    responses(
        (status = 201, description = "Cached as a new model (`outcome: \"created\"`)", body = doc::UploadResponse),
        (status = 200, description = "The same content was cached under that name already \
            (`outcome: \"unchanged\"`), or `replace` replaced it (`outcome: \"replaced\"`)", body = doc::UploadResponse),
    ),
    security((), ("admin_token" = [])),
)]
async fn upload(
    State(st): State<AppState>,
    headers: HeaderMap,
    body: Result<AppJson<UploadBody>, ApiError>,
) -> Response {
    observed(Op::Upload, async move {
        check_admin(&st.opts, &headers)?;
        let AppJson(body) = body?;
        let (format, text) = match (body.urdf, body.dh) {
            (Some(u), None) => (ModelFormat::Urdf, u),
            (None, Some(serde_json::Value::String(s))) => (ModelFormat::Dh, s),
            (None, Some(v)) => (ModelFormat::Dh, v.to_string()),
            (Some(_), Some(_)) => {
                return Err(Error::invalid("urdf", "give `urdf` or `dh`, not both").into());
            }
            (None, None) => {
                return Err(Error::invalid(
                    "urdf",
                    "give the model as `urdf` (string) or `dh` (object)",
                )
                .into());
            }
        };
        // Parsing a large document is CPU work: keep it off the async workers.
        let service = st.service.clone();
        let (name, replace) = (body.name, body.replace);
        let (entry, outcome) =
            tokio::task::spawn_blocking(move || service.upload(&name, format, &text, replace))
                .await
                .map_err(|e| Error::Unavailable {
                    message: format!("upload task failed: {e}"),
                })??;
        let status = match outcome {
            UploadOutcome::Created => StatusCode::CREATED,
            UploadOutcome::Unchanged | UploadOutcome::Replaced => StatusCode::OK,
        };
        let mut d = description(&entry);
        if let Some(o) = d.as_object_mut() {
            let s = match outcome {
                UploadOutcome::Created => "created",
                UploadOutcome::Unchanged => "unchanged",
                UploadOutcome::Replaced => "replaced",
            };
            o.insert("outcome".into(), s.into());
        }
        Ok((status, Json(d)).into_response())
    })
    .await
}

#[utoipa::path(
    get, path = "/v1/robots", tag = "robots", operation_id = "list",
    summary = "List the cached robots",
    responses((status = 200, description = "Every cached robot, by name", body = doc::RobotList)),
)]
async fn list(State(st): State<AppState>) -> Response {
    observed(Op::List, async move {
        let robots: Vec<_> = st
            .service
            .registry
            .list()
            .iter()
            .map(|e| description(e))
            .collect();
        Ok(Json(serde_json::json!({ "robots": robots })).into_response())
    })
    .await
}

#[utoipa::path(
    get, path = "/v1/robots/{robot}", tag = "robots", operation_id = "get",
    summary = "Describe a robot: dof, joints in q order, frames, tips",
    responses((status = 200, description = "The robot", body = doc::RobotDescription)),
)]
async fn get_robot(State(st): State<AppState>, Path(robot): Path<String>) -> Response {
    observed(Op::Get, async move {
        let entry = st.service.registry.get(&robot)?;
        Ok(Json(description(&entry)).into_response())
    })
    .await
}

#[utoipa::path(
    delete, path = "/v1/robots/{robot}", tag = "robots", operation_id = "delete",
    summary = "Remove an uploaded robot from the cache (bundled robots cannot be removed)",
    description = "When the server has an admin token (`--admin-token`), the request needs \
        `Authorization: Bearer <token>`.",
    responses((status = 200, description = "Removed", body = doc::DeleteResponse)),
    security((), ("admin_token" = [])),
)]
async fn delete_robot(
    State(st): State<AppState>,
    headers: HeaderMap,
    Path(robot): Path<String>,
) -> Response {
    observed(Op::Delete, async move {
        check_admin(&st.opts, &headers)?;
        let e = st.service.delete(&robot)?;
        Ok(Json(serde_json::json!({"deleted": e.name, "id": e.id})).into_response())
    })
    .await
}

/// Answers of at most this many configurations are encoded on the async worker that
/// handles the request; larger ones on a blocking thread (see [`run`]).
const INLINE_ENCODE_MAX_CONFIGS: usize = 64;

/// Runs a compute request and answers with the part `key` (or all parts when None).
///
/// Encoding a large answer is CPU work (~13–20 ns per number: megabytes of JSON for a
/// big batch): it runs on a blocking thread, not on the async workers, which would
/// otherwise stop answering everything else — health checks, sheds, the gRPC
/// listener — while a few large answers are encoded (measured by
/// `tools/overload.sh`: health p99 of several seconds under HTTP overload).
async fn run(
    st: &AppState,
    robot: &str,
    req: ComputeRequest,
    key: Option<Op>,
) -> Result<Response, ApiError> {
    let resp = st.service.compute(robot, req, None).await?;
    if resp.batch <= INLINE_ENCODE_MAX_CONFIGS {
        return encode_answer(&resp, key);
    }
    tokio::task::spawn_blocking(move || encode_answer(&resp, key))
        .await
        .map_err(|e| {
            ApiError::from(Error::Unavailable {
                message: format!("the response encoder failed: {e}"),
            })
        })?
}

/// The JSON answer of a compute request: the part `key`, or all parts when None.
fn encode_answer(resp: &ComputeResponse, key: Option<Op>) -> Result<Response, ApiError> {
    let bytes = write_answer(resp, key)?;
    Ok((
        StatusCode::OK,
        [(header::CONTENT_TYPE, "application/json")],
        bytes,
    )
        .into_response())
}

#[utoipa::path(
    post, path = "/v1/robots/{robot}/fk", tag = "kinematics", operation_id = "fk",
    summary = "Forward kinematics: poses base_from_frame, B×K×4×4",
    description = "JSON, or for bulk users `Content-Type: application/x-protobuf`: the body is a \
        `kinserve.v1.ForwardKinematicsRequest` (proto/kinserve/v1/kinserve.proto; its `robot` is \
        taken from the path) and the answer a `ForwardKinematicsResponse`, as over gRPC. Errors \
        are JSON either way.",
    request_body = FkBody,
    responses((status = 200, description = "The poses", body = doc::FkResponse)),
)]
async fn fk(State(st): State<AppState>, Path(robot): Path<String>, req: Request) -> Response {
    observed(Op::Fk, async move {
        if is_protobuf(req.headers()) {
            let mut m: super::wire::pb::ForwardKinematicsRequest = proto_body(req).await?;
            m.robot = robot;
            let out = super::wire::forward_kinematics_message(&st.service, m, None).await?;
            return Ok(proto_response(&out));
        }
        let AppJson(b) = AppJson::<FkBody>::from_request(req, &st).await?;
        let (q, part) = b.split();
        let req = ComputeRequest {
            q: Some(q.0),
            fk: Some(part.into()),
            ..Default::default()
        };
        run(&st, &robot, req, Some(Op::Fk)).await
    })
    .await
}

#[utoipa::path(
    post, path = "/v1/robots/{robot}/jacobian", tag = "kinematics", operation_id = "jacobian",
    summary = "Geometric Jacobian of a frame or point, B×m×n, rows [ω; v]",
    request_body = JacobianBody,
    responses((status = 200, description = "The Jacobians", body = doc::JacobianResponse)),
)]
async fn jacobian(
    State(st): State<AppState>,
    Path(robot): Path<String>,
    body: Result<AppJson<JacobianBody>, ApiError>,
) -> Response {
    observed(Op::Jacobian, async move {
        let AppJson(b) = body?;
        let (q, part) = b.split();
        let req = ComputeRequest {
            q: Some(q.0),
            jacobian: Some(part.try_into()?),
            ..Default::default()
        };
        run(&st, &robot, req, Some(Op::Jacobian)).await
    })
    .await
}

#[utoipa::path(
    post, path = "/v1/robots/{robot}/inverse-velocity", tag = "kinematics",
    operation_id = "inverse_velocity",
    summary = "Joint velocities for a task twist: pseudo-inverse or damped least squares",
    request_body = VelocityBody,
    responses((status = 200, description = "The joint velocities", body = doc::VelocityResponse)),
)]
async fn inverse_velocity(
    State(st): State<AppState>,
    Path(robot): Path<String>,
    body: Result<AppJson<VelocityBody>, ApiError>,
) -> Response {
    observed(Op::InverseVelocity, async move {
        let AppJson(b) = body?;
        let (q, part) = b.split();
        let req = ComputeRequest {
            q: Some(q.0),
            inverse_velocity: Some(part.try_into()?),
            ..Default::default()
        };
        run(&st, &robot, req, Some(Op::InverseVelocity)).await
    })
    .await
}

#[utoipa::path(
    post, path = "/v1/robots/{robot}/singularity", tag = "kinematics",
    operation_id = "singularity",
    summary = "Singularity analysis: singular values, manipulability, condition number, lost direction",
    request_body = SingularityBody,
    responses((status = 200, description = "The analysis", body = doc::SingularityResponse)),
)]
async fn singularity(
    State(st): State<AppState>,
    Path(robot): Path<String>,
    body: Result<AppJson<SingularityBody>, ApiError>,
) -> Response {
    observed(Op::Singularity, async move {
        let AppJson(b) = body?;
        let (q, part) = b.split();
        let req = ComputeRequest {
            q: Some(q.0),
            singularity: Some(part.try_into()?),
            ..Default::default()
        };
        run(&st, &robot, req, Some(Op::Singularity)).await
    })
    .await
}

#[utoipa::path(
    post, path = "/v1/robots/{robot}/static-torque", tag = "kinematics",
    operation_id = "static_torque",
    summary = "Static joint torques: τ = Jᵀw for a wrench, plus gravity",
    request_body = TorqueBody,
    responses((status = 200, description = "The torques", body = doc::TorqueResponse)),
)]
async fn static_torque(
    State(st): State<AppState>,
    Path(robot): Path<String>,
    body: Result<AppJson<TorqueBody>, ApiError>,
) -> Response {
    observed(Op::StaticTorque, async move {
        let AppJson(b) = body?;
        let (q, part) = b.split();
        let req = ComputeRequest {
            q: Some(q.0),
            static_torque: Some(part.try_into()?),
            ..Default::default()
        };
        run(&st, &robot, req, Some(Op::StaticTorque)).await
    })
    .await
}

#[utoipa::path(
    post, path = "/v1/robots/{robot}/compute", tag = "kinematics", operation_id = "compute",
    summary = "Several outputs over the same q, one FK pass per configuration",
    description = "JSON, or `Content-Type: application/x-protobuf` with a \
        `kinserve.v1.ComputeRequest` body answered by a `ComputeResponse` (see `fk`).",
    request_body = ComputeBody,
    responses((status = 200, description = "The requested parts", body = doc::ComputeResult)),
)]
async fn compute(State(st): State<AppState>, Path(robot): Path<String>, req: Request) -> Response {
    observed(Op::Compute, async move {
        if is_protobuf(req.headers()) {
            let mut m: super::wire::pb::ComputeRequest = proto_body(req).await?;
            m.robot = robot;
            let out = super::wire::compute_message(&st.service, m, None).await?;
            return Ok(proto_response(&out));
        }
        let AppJson(b) = AppJson::<ComputeBody>::from_request(req, &st).await?;
        let req = ComputeRequest {
            q: Some(b.q.0),
            fk: b.fk.map(Into::into),
            jacobian: b.jacobian.map(TryInto::try_into).transpose()?,
            inverse_velocity: b.inverse_velocity.map(TryInto::try_into).transpose()?,
            singularity: b.singularity.map(TryInto::try_into).transpose()?,
            static_torque: b.static_torque.map(TryInto::try_into).transpose()?,
        };
        run(&st, &robot, req, None).await
    })
    .await
}

#[utoipa::path(
    get, path = "/healthz", tag = "operations", operation_id = "healthz",
    summary = "Liveness: the process answers",
    responses((status = 200, description = "Alive", body = doc::HealthResponse)),
)]
async fn healthz() -> Response {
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
async fn readyz(State(st): State<AppState>) -> Response {
    if st.service.is_ready() {
        Json(serde_json::json!({"status": "ready", "robots": st.service.registry.len()}))
            .into_response()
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
async fn metrics_endpoint(State(st): State<AppState>) -> Response {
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
const ASSET_CACHE: &str = "public, max-age=300";

fn asset(content_type: &'static str, body: &'static str) -> Response {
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
async fn inspector_page() -> Response {
    asset(
        "text/html; charset=utf-8",
        include_str!("inspector/index.html"),
    )
}

#[utoipa::path(
    get, path = "/inspector/app.js", tag = "inspector", operation_id = "inspector_js",
    summary = "The web inspector's script",
    responses((status = 200, description = "The script", content_type = "text/javascript; charset=utf-8", body = String)),
)]
async fn inspector_js() -> Response {
    asset(
        "text/javascript; charset=utf-8",
        include_str!("inspector/app.js"),
    )
}

#[utoipa::path(
    get, path = "/inspector/style.css", tag = "inspector", operation_id = "inspector_css",
    summary = "The web inspector's style sheet",
    responses((status = 200, description = "The style sheet", content_type = "text/css; charset=utf-8", body = String)),
)]
async fn inspector_css() -> Response {
    asset(
        "text/css; charset=utf-8",
        include_str!("inspector/style.css"),
    )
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
    Router::new()
        .route("/", get(inspector_page))
        .route("/inspector/app.js", get(inspector_js))
        .route("/inspector/style.css", get(inspector_css))
        .route("/healthz", get(healthz))
        .route("/readyz", get(readyz))
        .route("/metrics", get(metrics_endpoint))
        .route("/openapi.json", get(super::openapi::openapi_json))
        .route("/v1/robots", post(upload).get(list))
        .route("/v1/robots/{robot}", get(get_robot).delete(delete_robot))
        .merge(
            Router::new()
                .route("/v1/robots/{robot}/fk", post(fk))
                .route("/v1/robots/{robot}/jacobian", post(jacobian))
                .route(
                    "/v1/robots/{robot}/inverse-velocity",
                    post(inverse_velocity),
                )
                .route("/v1/robots/{robot}/singularity", post(singularity))
                .route("/v1/robots/{robot}/static-torque", post(static_torque))
                .route("/v1/robots/{robot}/compute", post(compute))
                .route_layer(axum::middleware::from_fn_with_state(
                    state.clone(),
                    shed_early,
                )),
        )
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
