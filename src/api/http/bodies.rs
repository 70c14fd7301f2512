//! The JSON request bodies: their types are the request schemas of the OpenAPI
//! document, and their conversions into the service's typed requests.

use super::*;
use crate::service::Matrix;

// ---------- request bodies ----------
//
// The `ToSchema` derives and doc comments below are the request schemas of the
// OpenAPI document (`super::openapi`); `tests/integration/openapi.rs` checks them against the
// server.

/// Uploads a model into the cache: exactly one of `urdf`, `mjcf` and `dh`.
#[derive(Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub(super) struct UploadBody {
    /// Cache name: 1–128 characters of `A-Z a-z 0-9 _ . -` (so never `sha256:…`, which
    /// addresses a model by content id).
    #[schema(min_length = 1, max_length = 128, pattern = "^[A-Za-z0-9_.-]{1,128}$")]
    pub(super) name: String,
    /// The model as a URDF document (XML text): `revolute`, `continuous`, `prismatic`,
    /// `fixed` and `mimic` joints; `<inertial>` masses for gravity. Give `urdf` or `dh`,
    /// not both.
    pub(super) urdf: Option<String>,
    /// The model as an MJCF document (MuJoCo XML text, includes inlined): `hinge` and
    /// `slide` joints, sites as frames, `<default>` classes, `<inertial>` masses
    /// (docs/conventions.md, MJCF). Give one of `urdf`, `mjcf`, `dh`.
    pub(super) mjcf: Option<String>,
    /// The DH table: a JSON object (or a string holding it).
    #[schema(schema_with = super::openapi::dh_table_schema)]
    pub(super) dh: Option<serde_json::Value>,
    /// The model's SRDF (XML text), with `urdf` or `mjcf`: planning groups, named states
    /// (`group_state`, usable as `fill_from` or as q itself) and passive joints.
    pub(super) srdf: Option<String>,
    /// Skip, with a warning (`warnings` in the answer), the SRDF's group members and
    /// state values that name joints or links the model lacks, instead of refusing it
    /// (as Pinocchio and MoveIt load an SRDF written for a fuller model).
    #[serde(default)]
    pub(super) srdf_lenient: bool,
    /// Add a floating base (URDF, MJCF; refused for a DH table): a free-flyer joint
    /// `root_joint` from a new fixed frame `world` to the model's root link, as
    /// Pinocchio's `JointModelFreeFlyer`. q then starts `[x, y, z, qw, qx, qy, qz]`
    /// (nq = nv + 1), the velocity `[vx, vy, vz, wx, wy, wz]` (linear in world axes,
    /// angular in the root link's); Jacobians are 6 × nv. Default `false`.
    #[serde(default)]
    pub(super) floating_base: bool,
    /// Replace a model with different content already cached under `name` (answer
    /// `outcome: "replaced"`). Default `false`: different content under an existing name
    /// is a 409 `already_exists`. Bundled robots are never replaced.
    #[serde(default)]
    pub(super) replace: bool,
}

/// The body of a single-operation endpoint: its operation and the compute request
/// it stands for (`q` and that one part).
pub(super) trait SingleOpBody: JsonBody {
    /// The operation.
    const OP: Op;
    /// The request, its part parsed into the service's types.
    fn into_request(self) -> Result<ComputeRequest, Error>;
}

/// Declares an operation's part of `compute` (`$part`) and its single-operation body
/// (`$body`: `q` and the same fields), from one list of fields, `$body::split` into
/// `q` and the part, and its [`SingleOpBody`] (`$op`, the part in the `$slot` of a
/// compute request).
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
        op $op:expr => $slot:ident;
        fields {
            $( $(#[$field_meta:meta])* $field:ident : $ty:ty, )*
        }
    ) => {
        $(#[$part_meta])*
        #[derive(Deserialize, utoipa::ToSchema)]
        #[serde(deny_unknown_fields)]
        pub(super) struct $part {
            $( $(#[$field_meta])* pub(super) $field: $ty, )*
        }

        $(#[$body_meta])*
        #[derive(Deserialize, utoipa::ToSchema)]
        #[serde(deny_unknown_fields)]
        pub(super) struct $body {
            /// Joint configurations, B×n, or one n-vector (then the answer is unbatched);
            /// n and the joint order are those of `GET /v1/robots/{robot}` → `joints`, or
            /// of `joint_names`. Or one configuration by name: `{"joint": value, …}`.
            pub(super) q: QJson,
            /// The joints of q's columns, in order (default: every joint, in q order);
            /// the others come from `fill_from`.
            pub(super) joint_names: Option<Vec<String>>,
            /// The named state that gives the joints q leaves out: `zero` or `middle`
            /// (of the limits).
            pub(super) fill_from: Option<String>,
            /// Joint values outside their limits: `warn` (default; listed in
            /// `out_of_limits`), `ignore` or `error` (400).
            #[schema(value_type = Option<super::openapi::LimitsName>)]
            pub(super) limits: Option<String>,
            $( $(#[$field_meta])* pub(super) $field: $ty, )*
        }

        impl JsonBody for $body {
            const HAS_Q: bool = true;
            fn q_slot(&mut self) -> Option<&mut NumArray> {
                self.q.values()
            }
        }

        impl $body {
            /// `q` and the operation's part.
            pub(super) fn split(self) -> (QJson, $part) {
                (self.q, $part { $( $field: self.$field, )* })
            }
        }

        impl SingleOpBody for $body {
            const OP: Op = $op;
            fn into_request(mut self) -> Result<ComputeRequest, Error> {
                let limits = LimitsMode::parse(self.limits.as_deref())?;
                let (names, mut fill_from) = (self.joint_names.take(), self.fill_from.take());
                let (q, part) = self.split();
                let (q, joint_names) = q.into_matrix(names, &mut fill_from)?;
                Ok(ComputeRequest {
                    q: Some(q),
                    $slot: Some(part.try_into()?),
                    limits,
                    joint_names,
                    fill_from,
                    ..Default::default()
                })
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
    op Op::Fk => fk;
    fields {
        /// Frames whose poses to return, in this order (no repeats, at least one);
        /// default: every tip of the model.
        #[schema(min_items = 1)]
        frames: Option<Vec<String>>,
        /// How the poses are answered: `matrix` (default: 4×4, rows first) or `xyzquat`
        /// (`[x, y, z, w, qx, qy, qz]`, w ≥ 0: 7 numbers instead of 16).
        #[schema(value_type = Option<super::openapi::PoseFormatName>)]
        pose_format: Option<String>,
        /// Answer the poses relative to this frame B (T_B_frame = T_base_B⁻¹
        /// T_base_frame) instead of the base; B need not be one of `frames`.
        relative_to: Option<String>,
    }
}

operation_body! {
    /// The geometric Jacobian of a frame (or of a point fixed to it).
    body JacobianBody;
    /// The Jacobian part of `compute`; `{}` asks for the single tip's full Jacobian.
    #[derive(Default)]
    part JacobianPart;
    op Op::Jacobian => jacobian;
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
    op Op::InverseVelocity => inverse_velocity;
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
        /// Joint-space weights w_q (n values > 0): the solution minimises Σ w_q,i q̇_i²,
        /// so a joint with a larger weight moves less (rank and σ_min are then those of
        /// W_x^½ J W_q^−½).
        #[schema(min_items = 1)]
        joint_weights: Option<Vec<f64>>,
        /// Task-space weights w_x (m values > 0): minimises Σ w_x,r (J q̇ − ξ)_r² (matters
        /// when the task cannot be met exactly).
        #[schema(min_items = 1)]
        task_weights: Option<Vec<f64>>,
        /// Damping that grows as σ_min falls, instead of `damping` (give one or neither):
        /// λ = `max`·√(1 − (σ_min/`threshold`)²) while σ_min < `threshold`, else 0;
        /// the answer's `applied_damping` gives λ per configuration.
        adaptive_damping: Option<AdaptiveDampingJson>,
        /// Scale q̇ by one factor (direction kept) so that every |q̇ᵢ| is within its
        /// limit: `true` for the model's limits (every joint must have one), or n
        /// numbers > 0 (rad/s, m/s). The answer gives `scale` and `limiting_joint`.
        #[schema(value_type = Option<super::openapi::VelocityLimitsName>)]
        velocity_limits: Option<VelocityLimitsJson>,
        /// A nullspace velocity from an objective instead of `nullspace` (give one or
        /// neither), projected as q̇₀ is: `manipulability` climbs the task's
        /// manipulability w (q̇₀ = k ∂w/∂q), `joint_limits` moves joints towards the
        /// middle of their ranges (q̇₀ = −k ∂H/∂q, H = (1/2n) Σ ((q − q̄)/(q_max −
        /// q_min))²; joints without limits: 0).
        #[schema(value_type = Option<super::openapi::NullspaceObjectiveName>)]
        nullspace_objective: Option<String>,
        /// The objective's gain k ≥ 0; default 1.
        #[schema(minimum = 0.0)]
        nullspace_gain: Option<f64>,
        /// A planning group of the robot's SRDF: its tip is the frame when `frame` and
        /// `frames` are absent, and only its joints move (q̇ = 0 for the others).
        group: Option<String>,
    }
}

/// Adaptive damping: both > 0.
#[derive(Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub(super) struct AdaptiveDampingJson {
    /// σ_min below which damping starts (ε).
    pub(super) threshold: f64,
    /// λ at σ_min = 0.
    pub(super) max: f64,
}

/// `velocity_limits`: `true` (the model's), `false` (none) or n limits.
pub(super) enum VelocityLimitsJson {
    /// `true`: the model's limits; `false`: none.
    Model(bool),
    /// The limits, n values.
    Given(Vec<f64>),
}

impl<'de> Deserialize<'de> for VelocityLimitsJson {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = VelocityLimitsJson;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("`velocity_limits`: true, false or an array of n numbers")
            }
            fn visit_bool<E: serde::de::Error>(self, v: bool) -> Result<VelocityLimitsJson, E> {
                Ok(VelocityLimitsJson::Model(v))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> Result<VelocityLimitsJson, A::Error> {
                let mut v = Vec::new();
                while let Some(x) = seq.next_element::<f64>()? {
                    v.push(x);
                }
                Ok(VelocityLimitsJson::Given(v))
            }
        }
        d.deserialize_any(V)
    }
}

operation_body! {
    /// Singularity analysis of a frame's (reduced) Jacobian.
    body SingularityBody;
    /// The singularity part of `compute`; `{}` analyses the single tip's full Jacobian.
    #[derive(Default)]
    part SingularityPart;
    op Op::Singularity => singularity;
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
        /// Also `manipulability_gradient`, ∂w/∂q (Robotics Toolbox `jacobm`); default
        /// false.
        gradient: Option<bool>,
        /// Also `ellipsoid_axes`, the principal axes of the velocity and force
        /// ellipsoids; default false.
        ellipsoids: Option<bool>,
    }
}

/// Gravity: `true` (0, 0, −9.81) m/s², `false` (none), or the gravity vector
/// `[gx, gy, gz]` (m/s², base axes). Default: on without a `wrench`, off with one.
#[derive(utoipa::ToSchema)]
#[serde(untagged)]
pub(super) enum GravityJson {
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
    op Op::StaticTorque => static_torque;
    fields {
        /// The wrench w = [n; f] (N·m about the frame point, then N) that the robot
        /// exerts **on** the environment at `frame`, in `reference` axes: B×6, or one
        /// 6-vector for every configuration. Omitted: no wrench (gravity only).
        wrench: Option<NumArray>,
        /// Frame where the wrench acts; default: the model's single tip. Used with
        /// `wrench`, and the default frame of `payload` and `payload_capacity`.
        frame: Option<String>,
        /// Axes of the wrench; default `base`. Used only with `wrench`.
        #[schema(value_type = Option<super::openapi::ReferenceName>)]
        reference: Option<String>,
        /// Include τ_g = −Σ J_{v,c}ᵀ m g: `true`, `false` or `[gx, gy, gz]`. Default: on
        /// without a `wrench` or with a `payload` / `payload_capacity`, else off. A
        /// payload or a payload capacity with `false` is refused (400).
        gravity: Option<GravityJson>,
        /// A payload (point mass) whose gravity torque τ_p = −J_v(point)ᵀ m g is added
        /// to `torque` and answered alone as `payload_torque`.
        payload: Option<PayloadJson>,
        /// Effort limits to rate the total torque against: `true` (the model's, see
        /// `GET /v1/robots/{robot}` → `joints[].effort_limit`; refused when a joint has
        /// none) or n values > 0 in q order (N·m, N). Answers `load_ratio`,
        /// `max_load_ratio`, `limiting_joint`, `within_limits`.
        effort_limits: Option<EffortLimitsJson>,
        /// The largest payload mass at a point such that every joint stays within its
        /// effort limit (`effort_limits`, else the model's), with the torque above
        /// (wrench, gravity, payload). Answers `payload_capacity` and `capacity_joint`.
        payload_capacity: Option<CapacityJson>,
    }
}

/// A payload: a point mass fixed to a frame.
#[derive(Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub(super) struct PayloadJson {
    /// Mass (kg), ≥ 0.
    #[schema(minimum = 0)]
    pub(super) mass: f64,
    /// Frame it is fixed to; default: the part's `frame`, else the model's single tip.
    pub(super) frame: Option<String>,
    /// Its centre of mass `[x, y, z]` (m) from the frame origin, in the frame's axes;
    /// default the origin.
    #[schema(min_items = 3, max_items = 3)]
    pub(super) com: Option<Vec<f64>>,
}

/// The payload capacity: the largest multiple s ≥ 0 of a unit load at a point such
/// that every multiple up to it keeps every joint within its effort limit.
#[derive(Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub(super) struct CapacityJson {
    /// Frame; default: the part's `frame`, else the model's single tip.
    pub(super) frame: Option<String>,
    /// The point where the load acts (a payload's centre of mass) `[x, y, z]` (m) from
    /// the frame origin, in the frame's axes; default the origin.
    #[schema(min_items = 3, max_items = 3)]
    pub(super) com: Option<Vec<f64>>,
    /// The unit load the payload applies **to** the robot at the point: a force
    /// `[fx, fy, fz]` (N) or a wrench `[nx, ny, nz, fx, fy, fz]` (N·m, N), in
    /// `reference` axes; the capacity is then its largest multiple (with a unit force,
    /// in N). Default: the weight of 1 kg under the part's gravity (the capacity in kg).
    #[schema(min_items = 3, max_items = 6)]
    pub(super) load: Option<Vec<f64>>,
    /// Axes of `load`: `base` (default: a load fixed in the world, such as a weight)
    /// or `frame` (one that turns with the frame, such as a push along the tool axis).
    #[schema(value_type = Option<super::openapi::ReferenceName>)]
    pub(super) reference: Option<String>,
}

/// Effort limits: `true` (the model's), `false` (none) or n numbers > 0.
#[derive(utoipa::ToSchema)]
#[serde(untagged)]
pub(super) enum EffortLimitsJson {
    /// `true`: the model's limits; `false`: none.
    Flag(bool),
    /// n limits > 0 in q order (N·m for revolute joints, N for prismatic ones).
    Values(Vec<f64>),
}

impl<'de> Deserialize<'de> for EffortLimitsJson {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = EffortLimitsJson;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("`effort_limits`: true, false or an array of n numbers")
            }
            fn visit_bool<E: serde::de::Error>(self, v: bool) -> Result<EffortLimitsJson, E> {
                Ok(EffortLimitsJson::Flag(v))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> Result<EffortLimitsJson, A::Error> {
                let mut v = Vec::new();
                while let Some(x) = seq.next_element::<f64>()? {
                    v.push(x);
                }
                Ok(EffortLimitsJson::Values(v))
            }
        }
        d.deserialize_any(V)
    }
}

operation_body! {
    /// The twists [ω; v] of frames at joint velocities q̇ (one pass from the base, not
    /// J q̇).
    body FrameVelocityBody;
    /// The frame-velocity part of `compute` (also the body of `frame-velocity`, with
    /// `q`).
    part FrameVelocityPart;
    op Op::FrameVelocity => frame_velocity;
    fields {
        /// Joint velocities q̇ (rad/s, m/s), in q order: B×n, or one n-vector for every
        /// configuration.
        qdot: NumArray,
        /// Frames whose twists to return, in this order (no repeats, at least one);
        /// default: every tip of the model.
        #[schema(min_items = 1)]
        frames: Option<Vec<String>>,
        /// Axes of the twists; default `base` (v is the velocity of the frame's origin
        /// either way).
        #[schema(value_type = Option<super::openapi::ReferenceName>)]
        reference: Option<String>,
    }
}

operation_body! {
    /// The time derivative J̇ of a frame's (or point's) Jacobian at (q, q̇), and the
    /// drift J̇q̇: ẍ = J q̈ + J̇ q̇.
    body JacobianDerivativeBody;
    /// The Jacobian-derivative part of `compute` (also the body of
    /// `jacobian-derivative`, with `q`).
    part JacobianDerivativePart;
    op Op::JacobianDerivative => jacobian_derivative;
    fields {
        /// Joint velocities q̇ (rad/s, m/s), in q order: B×n, or one n-vector for every
        /// configuration.
        qdot: NumArray,
        /// The frame; default: the model's single tip (400 `frame_required` on a tree
        /// with several tips).
        frame: Option<String>,
        /// Axes of the rows; default `base`. J̇ is the derivative of the Jacobian in
        /// these axes.
        #[schema(value_type = Option<super::openapi::ReferenceName>)]
        reference: Option<String>,
        /// Rows to keep, in this order (no repeats); default all six.
        #[schema(value_type = Option<Vec<super::openapi::RowName>>, min_items = 1, max_items = 6)]
        rows: Option<Vec<String>>,
        /// Offset `[x, y, z]` (m) of the point from the frame origin, in the frame's
        /// axes; default the origin.
        #[schema(min_items = 3, max_items = 3)]
        point: Option<Vec<f64>>,
    }
}

/// Several outputs over the same configurations, one FK pass per configuration: give
/// at least one part.
#[derive(Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub(super) struct ComputeBody {
    /// Joint configurations, B×n, or one n-vector (then the answer is unbatched), in q
    /// order or that of `joint_names`; or one configuration by name.
    pub(super) q: QJson,
    /// The joints of q's columns, in order (default: every joint, in q order).
    pub(super) joint_names: Option<Vec<String>>,
    /// The named state (`zero`, `middle`) that gives the joints q leaves out.
    pub(super) fill_from: Option<String>,
    /// Joint values outside their limits: `warn` (default; listed in
    /// `out_of_limits`), `ignore` or `error` (400).
    #[schema(value_type = Option<super::openapi::LimitsName>)]
    pub(super) limits: Option<String>,
    /// Poses (as `POST …/fk` without `q`).
    pub(super) fk: Option<FkPart>,
    /// Jacobian (as `POST …/jacobian` without `q`).
    pub(super) jacobian: Option<JacobianPart>,
    /// Joint velocities (as `POST …/inverse-velocity` without `q`).
    pub(super) inverse_velocity: Option<VelocityPart>,
    /// Singularity analysis (as `POST …/singularity` without `q`).
    pub(super) singularity: Option<SingularityPart>,
    /// Static torques (as `POST …/static-torque` without `q`).
    pub(super) static_torque: Option<TorquePart>,
    /// Frame twists (as `POST …/frame-velocity` without `q`).
    pub(super) frame_velocity: Option<FrameVelocityPart>,
    /// Jacobian time derivative (as `POST …/jacobian-derivative` without `q`).
    pub(super) jacobian_derivative: Option<JacobianDerivativePart>,
}

impl JsonBody for ComputeBody {
    const HAS_Q: bool = true;
    fn q_slot(&mut self) -> Option<&mut NumArray> {
        self.q.values()
    }
}

impl QJson {
    /// The number array, when `q` is one.
    pub(super) fn values(&mut self) -> Option<&mut NumArray> {
        match self {
            QJson::Values(a) => Some(a),
            QJson::Named(_) | QJson::State(_) => None,
        }
    }

    /// The matrix and its columns' joints: `joint_names` with a number array, the
    /// object's names (one unbatched configuration) with an object.
    pub(super) fn into_matrix(
        self,
        joint_names: Option<Vec<String>>,
        fill_from: &mut Option<String>,
    ) -> Result<(Matrix, Option<Vec<String>>), Error> {
        match (self, joint_names) {
            // A state: no column given, every joint from it.
            (QJson::State(_), Some(_)) => Err(Error::invalid(
                "joint_names",
                "q names a state: give joint_names with a number array q",
            )),
            (QJson::State(state), None) => {
                if fill_from.replace(state).is_some() {
                    return Err(Error::invalid(
                        "fill_from",
                        "q names a state already: give fill_from with a partial q",
                    ));
                }
                Ok((Matrix::vector(Vec::new()), Some(Vec::new())))
            }
            (QJson::Values(a), names) => Ok((a.0, names)),
            (QJson::Named(_), Some(_)) => Err(Error::invalid(
                "joint_names",
                "q is an object of joint values by name already: give joint_names with a \
                 number array q",
            )),
            (QJson::Named(pairs), None) => {
                let (names, values): (Vec<String>, Vec<f64>) = pairs.into_iter().unzip();
                Ok((Matrix::vector(values), Some(names)))
            }
        }
    }
}

impl JsonBody for UploadBody {}

impl TryFrom<FkPart> for FkSpec {
    type Error = Error;
    fn try_from(p: FkPart) -> Result<Self, Error> {
        Ok(FkSpec {
            frames: p.frames,
            format: PoseFormat::parse("pose_format", p.pose_format.as_deref())?,
            relative_to: p.relative_to,
        })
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
            joint_weights: p.joint_weights,
            task_weights: p.task_weights,
            adaptive_damping: p.adaptive_damping.map(|a| (a.threshold, a.max)),
            nullspace_objective: p
                .nullspace_objective
                .as_deref()
                .map(NullspaceObjective::parse)
                .transpose()?,
            nullspace_gain: p.nullspace_gain,
            group: p.group,
            velocity_limits: match p.velocity_limits {
                None | Some(VelocityLimitsJson::Model(false)) => None,
                Some(VelocityLimitsJson::Model(true)) => Some(JointLimitsSpec::Model),
                Some(VelocityLimitsJson::Given(l)) => Some(JointLimitsSpec::Given(l)),
            },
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
            gradient: p.gradient.unwrap_or(false),
            ellipsoids: p.ellipsoids.unwrap_or(false),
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
            payload: p.payload.map(|p| PayloadSpec {
                mass: p.mass,
                at: PointSpec {
                    frame: p.frame,
                    com: p.com,
                },
            }),
            effort_limits: match p.effort_limits {
                None | Some(EffortLimitsJson::Flag(false)) => None,
                Some(EffortLimitsJson::Flag(true)) => Some(JointLimitsSpec::Model),
                Some(EffortLimitsJson::Values(v)) => Some(JointLimitsSpec::Given(v)),
            },
            payload_capacity: p
                .payload_capacity
                .map(|c| {
                    Ok::<_, Error>(CapacitySpec {
                        at: PointSpec {
                            frame: c.frame,
                            com: c.com,
                        },
                        load: c.load,
                        reference: reference_from(c.reference.as_deref())?,
                    })
                })
                .transpose()?,
        })
    }
}

impl TryFrom<FrameVelocityPart> for FrameVelocitySpec {
    type Error = Error;
    fn try_from(p: FrameVelocityPart) -> Result<Self, Error> {
        Ok(FrameVelocitySpec {
            frames: p.frames,
            reference: reference_from(p.reference.as_deref())?,
            qdot: p.qdot.0,
        })
    }
}

impl TryFrom<JacobianDerivativePart> for JacobianDerivativeSpec {
    type Error = Error;
    fn try_from(p: JacobianDerivativePart) -> Result<Self, Error> {
        Ok(JacobianDerivativeSpec {
            frame: p.frame,
            reference: reference_from(p.reference.as_deref())?,
            rows: rows_from(p.rows.as_deref())?,
            point: p.point,
            qdot: p.qdot.0,
        })
    }
}
