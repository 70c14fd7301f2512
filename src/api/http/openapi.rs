//! The OpenAPI 3.1 document of the HTTP API, served at `GET /openapi.json`.
//!
//! utoipa builds it from the `#[utoipa::path]` annotations of the handlers and the
//! `ToSchema` request bodies in [`crate::api::http`]. The response types below describe the
//! JSON that the answer writer (`answer.rs`, which streams numbers without building
//! values) and the robot and health handlers produce; they exist only for the document.
//! [`ERRORS`] lists the error codes of every operation (statuses and meanings from the
//! one table, [`ErrorCode`]), added by [`Fixups`]. `tests/integration/openapi.rs`
//! checks the document against the running router: exactly the routes of
//! [`super::routes`], every documented request property accepted, an undocumented one
//! rejected, every answer matching its schema with no undocumented property, and every
//! documented answer property present in some example answer.

use std::borrow::Cow;
use std::sync::OnceLock;

use axum::http::{StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::Serialize;
use utoipa::openapi::path::{Operation, ParameterIn};
use utoipa::openapi::schema::{Array, ArrayBuilder, ObjectBuilder, OneOfBuilder, Schema, Type};
use utoipa::openapi::security::{HttpAuthScheme, HttpBuilder, SecurityScheme};
use utoipa::openapi::{ContentBuilder, HeaderBuilder, Ref, RefOr, ResponseBuilder};
use utoipa::{Modify, OpenApi, PartialSchema, ToSchema};

use crate::api::errors::ErrorCode;
use crate::api::json::{NumArray, QJson};
use crate::service::Op;

/// The document (built once).
pub fn document() -> &'static utoipa::openapi::OpenApi {
    static DOC: OnceLock<utoipa::openapi::OpenApi> = OnceLock::new();
    DOC.get_or_init(ApiDoc::openapi)
}

/// The document as JSON text (built once).
pub fn document_json() -> &'static str {
    static JSON: OnceLock<String> = OnceLock::new();
    JSON.get_or_init(|| document().to_pretty_json().unwrap_or_default())
}

#[utoipa::path(
    get, path = "/openapi.json", tag = "operations", operation_id = "openapi",
    summary = "This OpenAPI 3.1 document",
    responses((status = 200, description = "The document", content_type = "application/json", body = Object)),
)]
pub(crate) async fn openapi_json() -> Response {
    let json = document_json();
    if json.is_empty() {
        return (
            StatusCode::INTERNAL_SERVER_ERROR,
            "the OpenAPI document failed to build",
        )
            .into_response();
    }
    ([(header::CONTENT_TYPE, "application/json")], json).into_response()
}

const INTRO: &str = "\
Robot kinematics over HTTP/JSON: batched forward kinematics, geometric Jacobians, \
pseudo-inverse / damped joint velocities, singularity analysis and static torques for \
cached robot models (URDF or Denavit–Hartenberg). The gRPC API (`kinserve.v1`) has the \
same semantics and numbers.

**Batches.** `q` is B×n (an array of B configurations of n joint values, in the order \
of `GET /v1/robots/{robot}` → `joints`); a flat n-vector is answered in the same \
unbatched shape (every output loses its leading B dimension, per-configuration \
scalars are plain values instead of arrays). Per-configuration inputs (`twist`, \
`wrench`, `nullspace`) are B rows, or one row (or flat vector) used for every \
configuration.

**Conventions.** Units m, rad, kg, N, N·m, s. A pose is the 4×4 homogeneous \
`base_from_frame` (maps frame coordinates to base coordinates), rows first. A twist is \
ξ = [ω; v]: Jacobian rows are named `wx wy wz vx vy vz`. `reference: \"base\"` \
(default): ω and v in base axes, v the velocity of the frame origin (Pinocchio \
`LOCAL_WORLD_ALIGNED`); `\"frame\"`: the same twist in the frame's own axes (Pinocchio \
`LOCAL`). A wrench is w = [n; f], the moment about the frame point and the force that \
the robot exerts **on** the environment. Gravity defaults to (0, 0, −9.81) m/s² in the \
base frame. An omitted frame is the model's single tip (a 400 `frame_required` naming \
the tips on a tree with several).

**Errors** are `{\"error\": {\"code\", \"message\"}}` with a stable `code` (listed per \
response) and a message naming the field and index. 503 answers carry `Retry-After`. \
An unknown path is a 404 `not_found`; a known path with another method is a 405.";

/// The error codes each operation (its `operation_id` is [`Op::name`]) can answer
/// with; their statuses and meanings come from the one table ([`ErrorCode`]).
pub const ERRORS: &[(Op, &[ErrorCode])] = {
    use ErrorCode::*;
    &[
        (
            Op::Upload,
            &[
                InvalidJson,
                InvalidArgument,
                InvalidUrdf,
                InvalidMjcf,
                InvalidSrdf,
                InvalidDh,
                InvalidModel,
                UnsupportedJoint,
                SizeMismatch,
                Unauthenticated,
                AlreadyExists,
                FailedPrecondition,
                LimitExceeded,
                UnsupportedMediaType,
                CacheFull,
                Internal,
                Unavailable,
                StoreUnavailable,
            ],
        ),
        (Op::List, &[Internal]),
        (Op::Get, &[UnknownRobot, UnknownRobotId, Internal]),
        (
            Op::Delete,
            &[
                Unauthenticated,
                UnknownRobot,
                UnknownRobotId,
                FailedPrecondition,
                Internal,
                Unavailable,
                StoreUnavailable,
            ],
        ),
        (Op::Fk, COMPUTE_ERRORS),
        (Op::Jacobian, COMPUTE_ERRORS),
        (Op::InverseVelocity, COMPUTE_ERRORS),
        (Op::Singularity, COMPUTE_ERRORS),
        (Op::StaticTorque, COMPUTE_ERRORS),
        (Op::FrameVelocity, COMPUTE_ERRORS),
        (Op::JacobianDerivative, COMPUTE_ERRORS),
        (Op::Compute, COMPUTE_ERRORS),
        (Op::Ik, COMPUTE_ERRORS),
    ]
};

const COMPUTE_ERRORS: &[ErrorCode] = {
    use ErrorCode::*;
    &[
        InvalidJson,
        InvalidArgument,
        SizeMismatch,
        NonFinite,
        FrameRequired,
        UnknownRobot,
        UnknownRobotId,
        UnknownFrame,
        LimitExceeded,
        UnsupportedMediaType,
        Numerical,
        Internal,
        Overloaded,
        Unavailable,
        DeadlineExceeded,
    ]
};

/// The operations that also take a protobuf body: they can answer `invalid_protobuf`
/// too.
const PROTOBUF_BODIES: [Op; 2] = [Op::Fk, Op::Compute];

#[derive(OpenApi)]
#[openapi(
    info(title = "kinserve"),
    paths(
        super::robots::upload,
        super::robots::list,
        super::robots::get_robot,
        super::robots::delete_robot,
        super::kinematics::fk,
        super::kinematics::jacobian,
        super::kinematics::inverse_velocity,
        super::kinematics::singularity,
        super::kinematics::static_torque,
        super::kinematics::frame_velocity,
        super::kinematics::jacobian_derivative,
        super::kinematics::compute,
        super::ik::ik,
        super::operations::healthz,
        super::operations::readyz,
        super::operations::metrics_endpoint,
        openapi_json,
        super::operations::inspector_page,
        super::operations::inspector_js,
        super::operations::inspector_css,
    ),
    components(schemas(ErrorResponse, ErrorCode, crate::model::dh::DhTable, IkSolutionJson)),
    tags(
        (name = "robots", description = "The model cache: upload, list, describe, delete"),
        (name = "kinematics", description = "Batched computations over a cached robot"),
        (name = "operations", description = "Health, readiness, metrics, this document"),
        (name = "inspector", description = "The web inspector: a page and its assets, embedded in \
            the binary; everything it shows comes from the API above"),
    ),
    modifiers(&Fixups),
)]
struct ApiDoc;

/// Post-processing of the derived document: the introduction, the admin-token
/// security scheme, the error answers of [`ERRORS`], the `{robot}` parameter's
/// description and the length of the gravity vector.
pub struct Fixups;

impl Modify for Fixups {
    fn modify(&self, api: &mut utoipa::openapi::OpenApi) {
        api.info.description = Some(INTRO.to_string());
        let components = api.components.get_or_insert_with(Default::default);
        components.add_security_scheme(
            "admin_token",
            SecurityScheme::Http(
                HttpBuilder::new()
                    .scheme(HttpAuthScheme::Bearer)
                    .description(Some(
                        "The server's `--admin-token`; needed for uploads and deletes only \
                         when the server has one",
                    ))
                    .build(),
            ),
        );
        // `[f64; 3]` derives an array of any length.
        if let Some(RefOr::T(Schema::OneOf(g))) = components.schemas.get_mut("GravityJson") {
            for item in &mut g.items {
                if let RefOr::T(Schema::Array(a)) = item {
                    a.min_items = Some(3);
                    a.max_items = Some(3);
                }
            }
        }
        for item in api.paths.paths.values_mut() {
            for op in [
                &mut item.get,
                &mut item.post,
                &mut item.delete,
                &mut item.put,
                &mut item.patch,
            ]
            .into_iter()
            .flatten()
            {
                describe_robot_param(op);
                add_errors(op);
                if op.operation_id.as_deref() == Some(Op::Upload.name()) {
                    raw_xml_upload(op);
                }
            }
        }
    }
}

/// The upload's second form: the URDF or MJCF file itself as an XML body, its name,
/// `replace` and `format` in the query.
fn raw_xml_upload(op: &mut Operation) {
    use utoipa::openapi::Required;
    use utoipa::openapi::path::{Parameter, ParameterBuilder};
    if let Some(RefOr::T(body)) = op.request_body.as_mut() {
        body.content.insert(
            "application/xml".into(),
            RefOr::T(
                ContentBuilder::new()
                    .schema(Some(Schema::Object(
                        ObjectBuilder::new()
                            .schema_type(Type::String)
                            .description(Some(
                                "The URDF (`<robot>`) or MJCF (`<mujoco>`) document itself, e.g. \
                             `curl --data-binary @robot.urdf -H 'content-type: application/xml' \
                             '…/v1/robots?name=my_robot'`",
                            ))
                            .build(),
                    )))
                    .build(),
            ),
        );
    }
    let param = |name: &str, ty: Type, desc: &str| -> RefOr<Parameter> {
        RefOr::T(
            ParameterBuilder::new()
                .name(name)
                .parameter_in(ParameterIn::Query)
                .required(Required::False)
                .description(Some(desc))
                .schema(Some(ObjectBuilder::new().schema_type(ty).build()))
                .build(),
        )
    };
    op.parameters.get_or_insert_with(Vec::new).extend([
        param(
            "name",
            Type::String,
            "With an XML body (required then): the cache name, as `name` of a JSON body",
        ),
        param(
            "replace",
            Type::Boolean,
            "With an XML body: as `replace` of a JSON body (default false)",
        ),
        param(
            "format",
            Type::String,
            "With an XML body: `urdf` or `mjcf`; default from the root element",
        ),
    ]);
}

/// The `{robot}` path parameter (derived by `axum_extras` from `Path(robot)`).
fn describe_robot_param(op: &mut Operation) {
    for p in op.parameters.iter_mut().flatten() {
        if let RefOr::T(p) = p
            && p.name == "robot"
            && p.parameter_in == ParameterIn::Path
        {
            p.description = Some(
                "A cached robot's name (`GET /v1/robots` lists them), or its content id \
                 `sha256:<hex>`"
                    .into(),
            );
        }
    }
}

fn add_errors(op: &mut Operation) {
    let Some(id) = op.operation_id.as_deref() else {
        return;
    };
    let Some((served, codes)) = ERRORS.iter().find(|(o, _)| o.name() == id) else {
        return;
    };
    let protobuf = PROTOBUF_BODIES
        .contains(served)
        .then_some(ErrorCode::InvalidProtobuf);
    // Grouped by status, in the order of the statuses.
    let mut by_status: std::collections::BTreeMap<u16, Vec<ErrorCode>> = Default::default();
    for &c in protobuf.iter().chain(codes.iter()) {
        by_status
            .entry(c.http_status().as_u16())
            .or_default()
            .push(c);
    }
    for (status, codes) in &by_status {
        let lines: Vec<String> = codes
            .iter()
            .map(|c| format!("`{}`: {}", c.name(), c.doc()))
            .collect();
        let reason = StatusCode::from_u16(*status)
            .ok()
            .and_then(|s| s.canonical_reason())
            .unwrap_or("Error");
        let mut resp = ResponseBuilder::new()
            .description(format!("{reason}. {}.", lines.join("; ")))
            .content(
                "application/json",
                ContentBuilder::new()
                    .schema(Some(Ref::from_schema_name("ErrorResponse")))
                    .build(),
            );
        if *status == 503 {
            resp = resp.header(
                "Retry-After",
                HeaderBuilder::new()
                    .schema(Some(ObjectBuilder::new().schema_type(Type::Integer)))
                    .description(Some("Seconds to wait before retrying (1)"))
                    .build(),
            );
        }
        op.responses
            .responses
            .insert(status.to_string(), RefOr::T(resp.build()));
    }
}

// ---------- hand-written schemas ----------

fn number() -> Schema {
    ObjectBuilder::new().schema_type(Type::Number).into()
}

fn array(items: impl Into<RefOr<Schema>>, len: Option<usize>, desc: &str) -> Array {
    ArrayBuilder::new()
        .items(items.into())
        .min_items(Some(len.unwrap_or(1)))
        .max_items(len)
        .description((!desc.is_empty()).then_some(desc))
        .build()
}

/// A 4×4 homogeneous transform, rows first.
fn pose() -> Array {
    array(array(number(), Some(4), ""), Some(4), "")
}

/// `oneOf` the unbatched shape and the batched one (a leading B dimension).
fn batched_or_not(
    unbatched: Array,
    desc: &str,
    unbatched_desc: &str,
    batched_desc: &str,
) -> Schema {
    let batched = array(unbatched.clone(), None, batched_desc);
    let mut unbatched = unbatched;
    unbatched.description = Some(unbatched_desc.to_string());
    OneOfBuilder::new()
        .item(unbatched)
        .item(batched)
        .description(Some(desc))
        .into()
}

/// A per-configuration scalar: the value for an unbatched `q`, B values for a batch.
fn per_config(item: Schema, what: &str) -> Schema {
    let item_desc = format!("one {what} (unbatched `q`)");
    let mut one = item.clone();
    if let Schema::Object(o) = &mut one {
        o.description = Some(item_desc);
    }
    OneOfBuilder::new()
        .item(one)
        .item(array(
            item,
            None,
            &format!("B {what}s, one per configuration"),
        ))
        .description(Some(format!(
            "Per configuration: one {what} for an unbatched `q`, an array of B for a batch"
        )))
        .into()
}

macro_rules! named_schema {
    ($(#[$m:meta])* $ty:ident, $name:literal, $body:expr) => {
        $(#[$m])*
        #[derive(Serialize)]
        pub struct $ty;
        impl PartialSchema for $ty {
            fn schema() -> RefOr<Schema> {
                RefOr::T($body)
            }
        }
        impl ToSchema for $ty {
            fn name() -> Cow<'static, str> {
                Cow::Borrowed($name)
            }
        }
    };
}

impl PartialSchema for NumArray {
    fn schema() -> RefOr<Schema> {
        RefOr::T(batched_or_not(
            array(number(), None, ""),
            "Numbers per configuration: an array of B rows of equal length (a batch), or one \
             flat vector (answered unbatched, or used for every configuration of a batch)",
            "one vector",
            "B rows of equal length",
        ))
    }
}

impl ToSchema for NumArray {
    fn name() -> Cow<'static, str> {
        Cow::Borrowed("NumArray")
    }
}

impl PartialSchema for QJson {
    fn schema() -> RefOr<Schema> {
        OneOfBuilder::new()
            .item(Ref::from_schema_name("NumArray"))
            .item(
                ObjectBuilder::new()
                    .schema_type(Type::Object)
                    .additional_properties(Some(ObjectBuilder::new().schema_type(Type::Number)))
                    .description(Some(
                        "One configuration as joint values by name (`{\"joint\": value}`); \
                         joints left out come from `fill_from`",
                    )),
            )
            .item(
                ObjectBuilder::new()
                    .schema_type(Type::String)
                    .description(Some(
                        "A named state (an SRDF `group_state`, `zero`, `middle`): every joint \
                         from it",
                    )),
            )
            .description(Some(
                "Joint configurations: B×n rows (or one n-vector, answered unbatched) in q \
                 order, or in the order of `joint_names`; or one configuration by name; or a \
                 named state",
            ))
            .into()
    }
}

impl ToSchema for QJson {
    fn name() -> Cow<'static, str> {
        Cow::Borrowed("Q")
    }
    fn schemas(schemas: &mut Vec<(String, RefOr<Schema>)>) {
        schemas.push(("NumArray".into(), <NumArray as PartialSchema>::schema()));
    }
}

/// The `dh` property of an upload: a [`crate::model::dh::DhTable`] object, or a string holding its JSON.
pub fn dh_table_schema() -> Schema {
    let text = ObjectBuilder::new()
        .schema_type(Type::String)
        .description(Some("The same table as JSON text"))
        .build();
    OneOfBuilder::new()
        .item(Ref::from_schema_name("DhTable"))
        .item(text)
        .item(ObjectBuilder::new().schema_type(Type::Null))
        .description(Some(
            "The model as a DH table: a JSON object, or a string holding it. Give `urdf` or \
             `dh`, not both.",
        ))
        .into()
}

/// A Jacobian row name.
#[derive(Serialize, ToSchema)]
#[allow(non_camel_case_types)]
pub enum RowName {
    /// Angular velocity about x.
    wx,
    /// Angular velocity about y.
    wy,
    /// Angular velocity about z.
    wz,
    /// Linear velocity along x.
    vx,
    /// Linear velocity along y.
    vy,
    /// Linear velocity along z.
    vz,
}

named_schema!(
    /// `velocity_limits`: `true`, `false` or n numbers.
    VelocityLimitsName,
    "VelocityLimits",
    OneOfBuilder::new()
        .item(ObjectBuilder::new().schema_type(Type::Boolean).description(Some(
            "`true`: the model's limits (every joint must have one); `false`: none",
        )))
        .item(array(number(), None, "n limits > 0 (rad/s, m/s), in q order"))
        .into()
);

/// A nullspace objective.
#[derive(Serialize, ToSchema)]
#[allow(non_camel_case_types)]
#[schema(as = NullspaceObjective)]
pub enum NullspaceObjectiveName {
    /// Climb the task's manipulability.
    manipulability,
    /// Move joints towards the middle of their ranges.
    joint_limits,
}

/// Axes of a twist, Jacobian or wrench: `base`, `frame` or the name of any frame of
/// the robot (a string; see the schema's description).
#[derive(Serialize)]
pub struct ReferenceName;

impl PartialSchema for ReferenceName {
    fn schema() -> RefOr<Schema> {
        ObjectBuilder::new()
            .schema_type(Type::String)
            .description(Some(
                "Axes of a twist, Jacobian or wrench: `base` (the default: base axes, v the \
                 velocity of the frame's origin; Pinocchio `LOCAL_WORLD_ALIGNED`), `frame` (the \
                 frame's own axes; Pinocchio `LOCAL`) or the name of any frame of the robot \
                 (its axes; v still of the frame's own point)",
            ))
            .examples(["base", "frame", "panda_link0"])
            .into()
    }
}

impl ToSchema for ReferenceName {
    fn name() -> Cow<'static, str> {
        Cow::Borrowed("ReferenceName")
    }
}

/// How poses are written: `matrix` (4×4, rows first) or `xyzquat` (`[x, y, z, w, qx,
/// qy, qz]`, the quaternion with w ≥ 0).
#[derive(Serialize, ToSchema)]
#[allow(non_camel_case_types)]
#[schema(as = PoseFormat)]
pub enum PoseFormatName {
    /// 4×4 homogeneous matrices, rows first.
    matrix,
    /// Position, then the unit quaternion w, x, y, z.
    xyzquat,
}

/// What to do with joint values outside their limits: `warn` (default: computed, and
/// each one listed in `out_of_limits`), `ignore` (not checked) or `error` (400 naming
/// the first one).
#[derive(Serialize, ToSchema)]
#[allow(non_camel_case_types)]
#[schema(as = LimitsMode)]
pub enum LimitsName {
    /// Compute, and list the joints outside their limits.
    warn,
    /// Do not check.
    ignore,
    /// Refuse the request.
    error,
}

// ---------- response schemas (documentation only) ----------

named_schema!(
    /// Poses `base_from_frame`, 4×4 rows first: K×4×4, or B×K×4×4 for a batch.
    Poses,
    "Poses",
    batched_or_not(
        array(pose(), None, ""),
        "Poses `base_from_frame` (4×4 homogeneous, rows first) of the K `frames`: K×4×4 for an \
         unbatched `q`, B×K×4×4 for a batch",
        "K×4×4",
        "B×K×4×4",
    )
);

named_schema!(
    /// Twists K×6, or B×K×6 for a batch.
    Twists,
    "Twists",
    batched_or_not(
        array(array(number(), Some(6), "[wx, wy, wz, vx, vy, vz]"), None, ""),
        "Twists [ω; v] (rad/s, m/s) of the K `frames`, v the velocity of the frame's origin, \
         in `reference` axes: K×6 for an unbatched `q`, B×K×6 for a batch",
        "K×6",
        "B×K×6",
    )
);

named_schema!(
    /// Ellipsoid axes k×m, or B×k×m for a batch.
    EllipsoidAxes,
    "EllipsoidAxes",
    batched_or_not(
        array(array(number(), None, "a unit axis uᵢ, m values"), None, ""),
        "The k unit principal axes uᵢ (left singular vectors, in the Jacobian's rows and \
         reference, σ descending; the last is `lost_direction`): the velocity ellipsoid \
         {J q̇ : ‖q̇‖ ≤ 1} has semi-axes σᵢuᵢ, the force ellipsoid {w : ‖Jᵀw‖ ≤ 1} has \
         (1/σᵢ)uᵢ. k×m for an unbatched `q`, B×k×m for a batch",
        "k×m",
        "B×k×m",
    )
);

named_schema!(
    /// Jacobian time derivatives m×n, or B×m×n for a batch.
    JacobianDerivatives,
    "JacobianDerivatives",
    batched_or_not(
        array(array(number(), None, ""), None, ""),
        "J̇, the time derivative of the Jacobian in `reference` axes, rows as `rows` and \
         columns as `columns`: m×n for an unbatched `q`, B×m×n for a batch",
        "m×n",
        "B×m×n",
    )
);

named_schema!(
    /// Jacobians m×n, or B×m×n for a batch.
    Jacobians,
    "Jacobians",
    batched_or_not(
        array(array(number(), None, ""), None, ""),
        "Jacobians, rows as `rows` (of [ω; v]) and columns as `columns` (joints in q order): \
         m×n for an unbatched `q`, B×m×n for a batch",
        "m×n",
        "B×m×n",
    )
);

named_schema!(
    /// A vector per configuration: a vector, or B of them for a batch.
    PerConfigVector,
    "PerConfigVector",
    batched_or_not(
        array(number(), None, ""),
        "A vector per configuration: one vector for an unbatched `q`, B rows for a batch",
        "one vector",
        "B rows",
    )
);

named_schema!(
    /// A number per configuration.
    PerConfigNumber,
    "PerConfigNumber",
    per_config(number(), "number")
);

named_schema!(
    /// A nullable number per configuration.
    PerConfigNullableNumber,
    "PerConfigNullableNumber",
    per_config(
        ObjectBuilder::new()
            .schema_type([Type::Number, Type::Null].into_iter().collect::<utoipa::openapi::schema::SchemaType>())
            .into(),
        "number or null",
    )
);

named_schema!(
    /// A joint name or null per configuration.
    PerConfigJoint,
    "PerConfigJoint",
    per_config(
        ObjectBuilder::new()
            .schema_type([Type::String, Type::Null].into_iter().collect::<utoipa::openapi::schema::SchemaType>())
            .into(),
        "joint name or null",
    )
);

named_schema!(
    /// An integer per configuration.
    PerConfigInteger,
    "PerConfigInteger",
    per_config(
        ObjectBuilder::new()
            .schema_type(Type::Integer)
            .minimum(Some(0))
            .into(),
        "integer",
    )
);

named_schema!(
    /// A string per configuration.
    PerConfigString,
    "PerConfigString",
    per_config(ObjectBuilder::new().schema_type(Type::String).into(), "string")
);

named_schema!(
    /// A nullable string per configuration.
    PerConfigNullableString,
    "PerConfigNullableString",
    per_config(
        ObjectBuilder::new()
            .schema_type([Type::String, Type::Null].into_iter().collect::<utoipa::openapi::schema::SchemaType>())
            .into(),
        "string or null",
    )
);

named_schema!(
    /// A boolean per configuration.
    PerConfigBool,
    "PerConfigBool",
    per_config(ObjectBuilder::new().schema_type(Type::Boolean).into(), "boolean")
);

/// An error answer.
#[derive(Serialize, ToSchema)]
pub struct ErrorResponse {
    /// The error.
    pub error: ErrorDetail,
}

/// The error of an error answer.
#[derive(Serialize, ToSchema)]
pub struct ErrorDetail {
    /// Stable machine-readable code (see each response for the codes it can carry).
    pub code: ErrorCode,
    /// Human-readable message naming the offending field and index.
    pub message: String,
}

/// A joint type.
#[derive(Serialize, ToSchema)]
#[allow(non_camel_case_types)]
pub enum JointType {
    /// A revolute joint with limits (one angle, rad).
    revolute,
    /// A revolute joint without limits (one angle, rad).
    continuous,
    /// A prismatic joint (one displacement, m).
    prismatic,
    /// A ball joint (a floating base's rotation): four entries of q (a unit quaternion
    /// `qw qx qy qz`), three of the velocity (angular velocity in its moving axes).
    ball,
}

/// An actuated joint (one entry of q).
#[derive(Serialize, ToSchema)]
pub struct JointDescription {
    /// Joint name.
    pub name: String,
    /// Joint type.
    #[serde(rename = "type")]
    pub joint_type: JointType,
    /// Lower limit (rad or m); `null` when unlimited.
    #[schema(required = true)]
    pub lower: Option<f64>,
    /// Upper limit (rad or m); `null` when unlimited.
    #[schema(required = true)]
    pub upper: Option<f64>,
    /// Velocity limit (rad/s or m/s) of the model; `null` when it gives none (URDF
    /// `<limit velocity>` of 0 or absent).
    #[schema(required = true)]
    pub velocity_limit: Option<f64>,
    /// Effort limit (N·m or N) of the model; `null` when it gives none.
    #[schema(required = true)]
    pub effort_limit: Option<f64>,
}

/// Source format of a model.
#[derive(Serialize, ToSchema)]
#[allow(non_camel_case_types)]
pub enum ModelFormat {
    /// URDF.
    urdf,
    /// Denavit–Hartenberg table.
    dh,
    /// MuJoCo MJCF.
    mjcf,
}

/// A cached robot.
#[derive(Serialize, ToSchema)]
pub struct RobotDescription {
    /// Content id `sha256:<hex>` of the normalised model (usable in place of the name).
    pub id: String,
    /// Cache name.
    pub name: String,
    /// The name inside the model document (URDF `<robot name>`, DH `name`).
    pub robot_name: String,
    /// The number of actuated joints (a floating base counts 4: its `x`, `y`, `z` parts
    /// and the ball); = `nq` = `nv` without ball joints.
    pub dof: usize,
    /// The length of q (a ball's quaternion counts 4).
    pub nq: usize,
    /// The length of q̇, of torques and the Jacobians' columns (a ball counts 3).
    pub nv: usize,
    /// The names of q's entries (`root_joint/x` … `root_joint/qz` for a floating base,
    /// then the joints): the keys of q by name.
    pub q_names: Vec<String>,
    /// The names of the velocity's entries (`root_joint/x` … `root_joint/wz`, then the
    /// joints): the Jacobians' `columns`.
    pub v_names: Vec<String>,
    /// The actuated joints in q order (depth-first from the root, children in document
    /// order; fixed and mimic joints are not in q).
    pub joints: Vec<JointDescription>,
    /// Every frame name (usable as `frame` / `frames`).
    pub frames: Vec<String>,
    /// The tips (frames without children): the default frames.
    pub tips: Vec<String>,
    /// Total mass (kg).
    pub mass: f64,
    /// Loaded at start-up from the robots directory (cannot be replaced or deleted).
    pub bundled: bool,
    /// Source format.
    pub format: ModelFormat,
    /// The SRDF's planning groups (empty without an SRDF).
    pub groups: Vec<PlanningGroup>,
    /// The SRDF's named states (usable as `fill_from` or as q; `zero` and `middle`
    /// always exist and are not listed).
    pub states: Vec<NamedState>,
    /// The SRDF's passive joints.
    pub passive_joints: Vec<String>,
    /// What loading skipped (an SRDF uploaded with `srdf_lenient`: its elements naming
    /// joints or links the model lacks), one message each; empty when nothing was.
    pub warnings: Vec<String>,
}

/// An SRDF planning group.
#[derive(Serialize, ToSchema)]
pub struct PlanningGroup {
    /// Group name.
    pub name: String,
    /// Its actuated joints, in q order.
    pub joints: Vec<String>,
    /// The frame its chain or end effector ends at (`null`: none).
    pub tip: Option<String>,
}

/// An SRDF `group_state`.
#[derive(Serialize, ToSchema)]
pub struct NamedState {
    /// State name.
    pub name: String,
    /// The group it was given for.
    pub group: String,
    /// n values in q order (the group's joints as given, the middle of the limits
    /// elsewhere).
    pub q: Vec<f64>,
}

/// What an upload did.
#[derive(Serialize, ToSchema)]
#[allow(non_camel_case_types)]
pub enum UploadOutcome {
    /// A new model was cached (201).
    created,
    /// The same content was already cached under that name (200).
    unchanged,
    /// Different content replaced the model of that name (`replace: true`, 200).
    replaced,
}

/// The cached robot, and what the upload did.
#[derive(Serialize, ToSchema)]
pub struct UploadResponse {
    #[serde(flatten)]
    pub robot: RobotDescription,
    /// What the upload did.
    pub outcome: UploadOutcome,
}

/// Every cached robot.
#[derive(Serialize, ToSchema)]
pub struct RobotList {
    /// By name.
    pub robots: Vec<RobotDescription>,
}

/// A removed robot.
#[derive(Serialize, ToSchema)]
pub struct DeleteResponse {
    /// Name of the removed robot.
    pub deleted: String,
    /// Its content id.
    pub id: String,
}

/// Poses.
#[derive(Serialize, ToSchema)]
pub struct FkResult {
    /// The K frames, in the order of `poses`.
    pub frames: Vec<String>,
    /// The frame the poses are relative to, when asked for (absent: the base).
    #[schema(nullable = false)]
    pub relative_to: Option<String>,
    /// `xyzquat` when asked for (absent: matrices).
    #[schema(nullable = false, value_type = Option<PoseFormatName>)]
    pub pose_format: Option<String>,
    /// K×4×4 (B×K×4×4 for a batch) `base_from_frame`, rows first; with `pose_format:
    /// "xyzquat"`, K×7 (B×K×7) `[x, y, z, w, qx, qy, qz]`.
    #[schema(schema_with = fk_poses)]
    pub poses: Poses,
}

/// FK poses: matrices, or `[x, y, z, w, qx, qy, qz]` rows.
fn fk_poses() -> Schema {
    OneOfBuilder::new()
        .item(<Poses as PartialSchema>::schema())
        .item(batched_or_not(
            array(
                array(number(), Some(7), "[x, y, z, w, qx, qy, qz]"),
                None,
                "",
            ),
            "Poses as position and unit quaternion (w ≥ 0) of the K `frames`: K×7 for an \
             unbatched `q`, B×K×7 for a batch",
            "K×7",
            "B×K×7",
        ))
        .into()
}

/// Jacobians.
#[derive(Serialize, ToSchema)]
pub struct JacobianResult {
    /// The frame.
    pub frame: String,
    /// Axes of the rows.
    pub reference: ReferenceName,
    /// The m row names (of [ω; v]), in order.
    pub rows: Vec<RowName>,
    /// The n column names: the joints in q order.
    pub columns: Vec<String>,
    /// m×n (B×m×n for a batch).
    pub jacobians: Jacobians,
}

/// Joint velocities.
#[derive(Serialize, ToSchema)]
pub struct VelocityResult {
    /// The task frames, in stacking order.
    pub frames: Vec<String>,
    /// The m task rows: row names (`vx`, …), `<frame>.<row>` when several frames.
    pub rows: Vec<String>,
    /// The n joints of q̇, in order (q order).
    pub joint_names: Vec<String>,
    /// The planning group whose joints alone moved (only when the request named one).
    pub group: Option<String>,
    /// q̇ (rad/s, m/s): n values (B×n for a batch).
    pub qdot: PerConfigVector,
    /// Rank of the task Jacobian.
    pub rank: PerConfigInteger,
    /// Smallest singular value of the task Jacobian.
    pub sigma_min: PerConfigNumber,
    /// The damping λ applied.
    pub damping: f64,
    /// ‖J q̇ − ξ‖ of the q̇ returned (after any scaling; unweighted).
    pub residual: PerConfigNumber,
    /// With `adaptive_damping`: λ applied.
    #[schema(nullable = false)]
    pub applied_damping: Option<PerConfigNumber>,
    /// With `velocity_limits`: the factor q̇ was scaled by (1 = within every limit).
    #[schema(nullable = false)]
    pub scale: Option<PerConfigNumber>,
    /// With `velocity_limits`: the joint whose limit set `scale` (`null` when it is 1).
    #[schema(nullable = false)]
    pub limiting_joint: Option<PerConfigJoint>,
}

/// Singularity analysis.
#[derive(Serialize, ToSchema)]
pub struct SingularityResult {
    /// The frame.
    pub frame: String,
    /// The m rows analysed.
    pub rows: Vec<RowName>,
    /// The threshold used.
    pub threshold: f64,
    /// The k = min(m, n) singular values, descending.
    pub singular_values: PerConfigVector,
    /// ∏σᵢ (= √det(JJᵀ) when m ≤ n).
    pub manipulability: PerConfigNumber,
    /// σ₁/σ_min; `null` when σ_min = 0.
    pub condition_number: PerConfigNullableNumber,
    /// σ_min < threshold·σ₁.
    pub singular: PerConfigBool,
    /// The lost twist direction (left singular vector of σ_min), m values.
    pub lost_direction: PerConfigVector,
    /// A joint motion that moves nothing when n > m, else the right singular vector of
    /// σ_min; n values.
    pub null_motion: PerConfigVector,
    /// det(J); present only when the (reduced) J is square (m = n).
    #[schema(nullable = false)]
    pub determinant: Option<PerConfigNumber>,
    /// ∂w/∂q of the manipulability, n values; present only with `gradient`.
    #[schema(nullable = false)]
    pub manipulability_gradient: Option<PerConfigVector>,
    /// The ellipsoids' principal axes; present only with `ellipsoids`.
    #[schema(nullable = false)]
    pub ellipsoid_axes: Option<EllipsoidAxes>,
}

/// Static joint torques.
#[derive(Serialize, ToSchema)]
pub struct TorqueResult {
    /// Axes of the wrench (`base` without one).
    pub reference: ReferenceName,
    /// τ = Jᵀw + τ_g (N·m, N), n values (B×n for a batch).
    pub torque: PerConfigVector,
    /// The frame of the wrench; present only with a wrench.
    #[schema(nullable = false)]
    pub frame: Option<String>,
    /// τ_g alone; present only when gravity is included.
    #[schema(nullable = false)]
    pub gravity_torque: Option<PerConfigVector>,
    /// The gravity vector used (m/s², base axes); present only when gravity is included.
    #[schema(nullable = false, min_items = 3, max_items = 3)]
    pub gravity: Option<[f64; 3]>,
    /// τ_p of the payload alone (included in `torque`); present only with a `payload`.
    #[schema(nullable = false)]
    pub payload_torque: Option<PerConfigVector>,
    /// |τ_i| / τ_max,i of the total torque, n values; present only with effort limits
    /// (`effort_limits`, or the model's that `payload_capacity` uses).
    #[schema(nullable = false)]
    pub load_ratio: Option<PerConfigVector>,
    /// The largest load ratio; present only with effort limits.
    #[schema(nullable = false)]
    pub max_load_ratio: Option<PerConfigNumber>,
    /// The joint that has it (the first in q order on a tie); present only with effort
    /// limits.
    #[schema(nullable = false)]
    pub limiting_joint: Option<PerConfigString>,
    /// `max_load_ratio <= 1`; present only with effort limits.
    #[schema(nullable = false)]
    pub within_limits: Option<PerConfigBool>,
    /// The largest payload mass (kg) at the `payload_capacity` point such that every
    /// mass up to it keeps every joint within its limit: 0 when a joint is already over
    /// its limit, `null` when no joint bounds it; present only with `payload_capacity`.
    #[schema(nullable = false)]
    pub payload_capacity: Option<PerConfigNullableNumber>,
    /// The joint that bounds the capacity (the over-limit one when it is 0), `null`
    /// when unbounded; present only with `payload_capacity`.
    #[schema(nullable = false)]
    pub capacity_joint: Option<PerConfigNullableString>,
}

/// Frame twists.
#[derive(Serialize, ToSchema)]
pub struct FrameVelocityResult {
    /// The K frames, in the order of `twists`.
    pub frames: Vec<String>,
    /// Axes of the twists.
    pub reference: ReferenceName,
    /// K×6 (B×K×6 for a batch).
    pub twists: Twists,
}

/// Jacobian time derivative and drift.
#[derive(Serialize, ToSchema)]
pub struct JacobianDerivativeResult {
    /// The frame.
    pub frame: String,
    /// Axes of the rows.
    pub reference: ReferenceName,
    /// The m row names (of [ω; v]), in order.
    pub rows: Vec<RowName>,
    /// The n column names: the joints in q order.
    pub columns: Vec<String>,
    /// J̇: m×n (B×m×n for a batch).
    pub jacobian_derivatives: JacobianDerivatives,
    /// J̇q̇, m values (B×m for a batch): with `base` axes the classical acceleration
    /// [α; a] of the point at q̈ = 0 (Pinocchio `getFrameClassicalAcceleration`,
    /// `LOCAL_WORLD_ALIGNED`); with `frame` axes the derivative of the frame-axes
    /// twist (Pinocchio's spatial `LOCAL` acceleration; the classical one adds
    /// [0; ω × v]).
    pub drift: PerConfigVector,
}

macro_rules! single_response {
    ($(#[$m:meta])* $ty:ident, $part:ty) => {
        $(#[$m])*
        #[derive(Serialize, ToSchema)]
        pub struct $ty {
            /// The robot's cache name (or the id the request named it by).
            pub robot: String,
            /// The content id of the model the answer was computed with.
            pub robot_id: String,
            #[serde(flatten)]
            pub limits: OutOfLimits,
            #[serde(flatten)]
            pub result: $part,
        }
    };
}

/// A joint value of q outside the joint's limits.
#[derive(Serialize, ToSchema)]
pub struct LimitViolation {
    /// Configuration index (0 for an unbatched q).
    pub configuration: usize,
    /// The joint.
    pub joint: String,
    /// Its value in q (rad or m).
    pub value: f64,
    /// The joint's lower limit (`null`: none).
    pub lower: Option<f64>,
    /// The joint's upper limit (`null`: none).
    pub upper: Option<f64>,
}

/// The joint values of q outside their limits (`limits: warn`, the default): present
/// only when there are some.
#[derive(Serialize, ToSchema)]
pub struct OutOfLimits {
    /// The first 100, in configuration then q order.
    #[schema(nullable = false)]
    pub out_of_limits: Option<Vec<LimitViolation>>,
    /// How many (configuration, joint) pairs are outside their limits in all.
    #[schema(nullable = false)]
    pub out_of_limits_total: Option<usize>,
}

single_response!(
    /// The answer of `fk`.
    FkResponse,
    FkResult
);
single_response!(
    /// The answer of `jacobian`.
    JacobianResponse,
    JacobianResult
);
single_response!(
    /// The answer of `inverse-velocity`.
    VelocityResponse,
    VelocityResult
);
single_response!(
    /// The answer of `singularity`.
    SingularityResponse,
    SingularityResult
);
single_response!(
    /// The answer of `static-torque`.
    TorqueResponse,
    TorqueResult
);
single_response!(
    /// The answer of `frame-velocity`.
    FrameVelocityResponse,
    FrameVelocityResult
);
single_response!(
    /// The answer of `jacobian-derivative`.
    JacobianDerivativeResponse,
    JacobianDerivativeResult
);

/// One target pose: a 4×4 matrix or `[x, y, z, w, qx, qy, qz]`.
fn ik_pose() -> Schema {
    OneOfBuilder::new()
        .item(pose())
        .item(array(number(), Some(7), "[x, y, z, w, qx, qy, qz]"))
        .into()
}

named_schema!(
    /// IK targets: one pose, B (or F) of them, or B×F.
    IkTargets,
    "IkTargets",
    OneOfBuilder::new()
        .item(ik_pose())
        .item(array(ik_pose(), None, "B targets (or the F poses of one target)"))
        .item(array(array(ik_pose(), None, ""), None, "B targets × F frames"))
        .description(Some(
            "Target poses `base_from_frame`: one 4×4 matrix (rows first) or one \
             [x, y, z, w, qx, qy, qz] (answered unbatched), or B of them; with F `frames`, \
             one more level: (B×)F poses, frame-major",
        ))
        .into()
);

named_schema!(
    /// The ranked solutions of a target, or of every target of a batch.
    IkSolutions,
    "IkSolutions",
    batched_or_not(
        array(Ref::from_schema_name("IkSolutionJson"), None, ""),
        "The distinct solutions found (up to k), ranked by `select`: one list for a single \
         target, B lists for a batch",
        "one list",
        "B lists",
    )
);

/// One solution of a target (with `solutions` > 1).
#[derive(Serialize, ToSchema)]
pub struct IkSolutionJson {
    /// Joint values, n.
    pub q: Vec<f64>,
    /// Position error of q (m): ‖Δp‖ over the chosen linear rows, the largest over the frames.
    pub position_error: f64,
    /// Orientation error of q (rad): ‖log(R_target R(q)ᵀ)‖ over the chosen angular rows
    /// (with all three: the rotation angle), the largest over the frames.
    pub orientation_error: f64,
}

/// The tolerances an IK answer was checked against.
#[derive(Serialize, ToSchema)]
pub struct IkToleranceJson {
    /// Metres.
    pub position: f64,
    /// Radians.
    pub orientation: f64,
}

/// The answer of `ik`: per target (a value for a single target, B values for a batch).
#[derive(Serialize, ToSchema)]
pub struct IkResult {
    /// The robot's cache name.
    pub robot: String,
    /// The robot's content id.
    pub robot_id: String,
    /// The frames solved for, F.
    pub frames: Vec<String>,
    /// The rows that had to match.
    pub rows: Vec<RowName>,
    /// The n joints of each q, in order (q order).
    pub joint_names: Vec<String>,
    /// The planning group whose joints moved (only when the request named one).
    pub group: Option<String>,
    /// The tolerances used.
    pub tolerance: IkToleranceJson,
    /// The solution (the best ranked), or the best attempt when none converged; n values
    /// (B×n for a batch).
    pub q: PerConfigVector,
    /// True when q is a verified success: inside every limit, both errors within
    /// tolerance.
    pub converged: PerConfigBool,
    /// Position error of q (m), as in `IkSolutionJson`.
    pub position_error: PerConfigNumber,
    /// Orientation error of q (rad), as in `IkSolutionJson`.
    pub orientation_error: PerConfigNumber,
    /// Iterations used, over every attempt.
    pub iterations: PerConfigInteger,
    /// Attempts started.
    pub attempts: PerConfigInteger,
    /// With `solutions` > 1: the distinct solutions found (up to k), ranked by
    /// `select`; for a batch, one list per target.
    #[schema(nullable = false)]
    pub solutions: Option<IkSolutions>,
}

/// The answer of `compute`: the requested parts.
#[derive(Serialize, ToSchema)]
pub struct ComputeResult {
    /// The robot's cache name (or the id the request named it by).
    pub robot: String,
    /// The content id of the model the answer was computed with.
    pub robot_id: String,
    #[serde(flatten)]
    pub limits: OutOfLimits,
    /// Present when requested.
    #[schema(nullable = false)]
    pub fk: Option<FkResult>,
    /// Present when requested.
    #[schema(nullable = false)]
    pub jacobian: Option<JacobianResult>,
    /// Present when requested.
    #[schema(nullable = false)]
    pub inverse_velocity: Option<VelocityResult>,
    /// Present when requested.
    #[schema(nullable = false)]
    pub singularity: Option<SingularityResult>,
    /// Present when requested.
    #[schema(nullable = false)]
    pub static_torque: Option<TorqueResult>,
    /// Present when requested.
    #[schema(nullable = false)]
    pub frame_velocity: Option<FrameVelocityResult>,
    /// Present when requested.
    #[schema(nullable = false)]
    pub jacobian_derivative: Option<JacobianDerivativeResult>,
}

/// Liveness.
#[derive(Serialize, ToSchema)]
pub struct HealthResponse {
    /// Always `ok`.
    pub status: HealthStatus,
}

/// Liveness status.
#[derive(Serialize, ToSchema)]
#[allow(non_camel_case_types)]
pub enum HealthStatus {
    /// Alive.
    ok,
}

/// Ready.
#[derive(Serialize, ToSchema)]
pub struct ReadyResponse {
    /// Always `ready`.
    pub status: ReadyStatus,
    /// Number of cached robots.
    pub robots: usize,
    /// What is degraded while the server still computes (the shared store down:
    /// uploads and deletions answer 503); absent when nothing is.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub degraded: Option<Vec<String>>,
}

/// Readiness status.
#[derive(Serialize, ToSchema)]
#[allow(non_camel_case_types)]
pub enum ReadyStatus {
    /// Serving.
    ready,
}

/// Not ready.
#[derive(Serialize, ToSchema)]
pub struct NotReadyResponse {
    /// `starting` (bundled robots not loaded yet) or `draining` (shutting down).
    pub status: NotReadyStatus,
}

/// Not-ready status.
#[derive(Serialize, ToSchema)]
#[allow(non_camel_case_types)]
pub enum NotReadyStatus {
    /// Bundled robots not loaded yet.
    starting,
    /// Shutting down.
    draining,
}
