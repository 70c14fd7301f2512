//! Typed results: what the service answers, before a transport encodes it.

use super::request::Axes;

/// Poses: `poses` is B×K×16 (each a 4×4 `base_from_frame`, rows first).
#[derive(Debug, Clone, PartialEq)]
pub struct FkOut {
    /// Frame names, K.
    pub frames: Vec<String>,
    /// B·K·w values: w = 16 (4×4 rows first) or 7 (`[x, y, z, w, qx, qy, qz]`).
    pub poses: Vec<f64>,
    /// How the poses are written.
    pub format: super::PoseFormat,
    /// The frame the poses are relative to (`None`: the base).
    pub relative_to: Option<String>,
}

/// Jacobians: B×m×n, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct JacobianOut {
    /// Frame name.
    pub frame: String,
    /// Reference.
    pub reference: Axes,
    /// Row names, m.
    pub rows: Vec<String>,
    /// Column (joint) names, n.
    pub columns: Vec<String>,
    /// B·m·n values.
    pub jacobians: Vec<f64>,
}

/// Joint velocities.
#[derive(Debug, Clone, PartialEq)]
pub struct VelocityOut {
    /// Frames of the task, in stacking order.
    pub frames: Vec<String>,
    /// The n joints of q̇, in order (q order).
    pub joint_names: Vec<String>,
    /// The planning group whose joints alone moved, when the request named one.
    pub group: Option<String>,
    /// Rows of the stacked task (`<frame>.<row>` when several frames).
    pub rows: Vec<String>,
    /// B·n values.
    pub qdot: Vec<f64>,
    /// Rank per configuration.
    pub rank: Vec<u32>,
    /// σ_min per configuration.
    pub sigma_min: Vec<f64>,
    /// λ applied (λ_max with adaptive damping).
    pub damping: f64,
    /// ‖J q̇ − ξ‖ per configuration.
    pub residual: Vec<f64>,
    /// With adaptive damping: λ applied per configuration.
    pub applied_damping: Option<Vec<f64>>,
    /// With velocity limits: the factor q̇ was scaled by, per configuration.
    pub scale: Option<Vec<f64>>,
    /// With velocity limits: the joint whose limit set the scale (None when < 1 was
    /// not needed), per configuration.
    pub limiting_joint: Option<Vec<Option<String>>>,
}

/// Singularity analysis, per configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct SingularityOut {
    /// Frame name.
    pub frame: String,
    /// Row names, m.
    pub rows: Vec<String>,
    /// k = min(m, n) values per configuration.
    pub k: usize,
    /// B·k values.
    pub singular_values: Vec<f64>,
    /// B values.
    pub manipulability: Vec<f64>,
    /// B values; `+inf` when σ_min = 0.
    pub condition_number: Vec<f64>,
    /// B values when the (reduced) Jacobian is square.
    pub determinant: Option<Vec<f64>>,
    /// B flags.
    pub singular: Vec<bool>,
    /// B·m values.
    pub lost_direction: Vec<f64>,
    /// B·n values.
    pub null_motion: Vec<f64>,
    /// Threshold used.
    pub threshold: f64,
    /// ∂w/∂q, B·n values, when asked for.
    pub manipulability_gradient: Option<Vec<f64>>,
    /// The ellipsoids' principal axes, B·k·m values (row i: uᵢ), when asked for.
    pub ellipsoid_axes: Option<Vec<f64>>,
}

/// Static torques, B×n each.
#[derive(Debug, Clone, PartialEq)]
pub struct TorqueOut {
    /// Frame of the wrench, if one was given.
    pub frame: Option<String>,
    /// Reference of the wrench.
    pub reference: Axes,
    /// τ = Jᵀw (+ τ_g when gravity is included), B·n values.
    pub torque: Vec<f64>,
    /// τ_g alone, B·n values, when gravity is included.
    pub gravity_torque: Option<Vec<f64>>,
    /// Gravity vector used.
    pub gravity: Option<[f64; 3]>,
    /// τ_p of the payload alone, B·n values, when a payload is given.
    pub payload_torque: Option<Vec<f64>>,
    /// The total torque against the effort limits, when limits are used.
    pub limits: Option<LoadOut>,
    /// The payload capacity, when asked for.
    pub capacity: Option<CapacityOut>,
}

/// Load ratios of the total torque against the effort limits.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadOut {
    /// |τ_i| / τ_max,i, B·n values.
    pub load_ratio: Vec<f64>,
    /// The largest ratio per configuration, B values.
    pub max_load_ratio: Vec<f64>,
    /// The joint that has it (the first in q order on a tie), B names.
    pub limiting_joint: Vec<String>,
    /// `max_load_ratio <= 1`, B flags.
    pub within_limits: Vec<bool>,
}

/// The largest payload mass at a point within the effort limits.
#[derive(Debug, Clone, PartialEq)]
pub struct CapacityOut {
    /// kg, B values; `+inf` when no joint bounds it, 0 when a joint is already over.
    pub payload_capacity: Vec<f64>,
    /// The joint that bounds it, B values; `None` when unbounded.
    pub capacity_joint: Vec<Option<String>>,
}

/// Frame twists: `twists` is B×K×6, [ω; v] (rad/s, m/s).
#[derive(Debug, Clone, PartialEq)]
pub struct FrameVelocityOut {
    /// Frame names, K.
    pub frames: Vec<String>,
    /// Axes of the twists.
    pub reference: Axes,
    /// B·K·6 values.
    pub twists: Vec<f64>,
}

/// Jacobian time derivatives: B×m×n, row-major, and the drift J̇q̇, B×m.
#[derive(Debug, Clone, PartialEq)]
pub struct JacobianDerivativeOut {
    /// Frame name.
    pub frame: String,
    /// Reference.
    pub reference: Axes,
    /// Row names, m.
    pub rows: Vec<String>,
    /// Column (joint) names, n.
    pub columns: Vec<String>,
    /// B·m·n values.
    pub jacobian_derivatives: Vec<f64>,
    /// B·m values.
    pub drift: Vec<f64>,
}

/// The answer to a [`crate::service::ComputeRequest`].
#[derive(Debug, Clone, PartialEq)]
pub struct ComputeResponse {
    /// Robot name.
    pub robot: String,
    /// Robot id.
    pub robot_id: String,
    /// B.
    pub batch: usize,
    /// False when q was a single flat vector.
    pub batched: bool,
    /// nv: the width of every per-velocity row (Jacobian columns, q̇, torques); the
    /// number of joints in a model without ball joints.
    pub dof: usize,
    /// nq: the length of a configuration q (nv plus one per ball joint).
    pub nq: usize,
    /// Poses.
    pub fk: Option<FkOut>,
    /// Jacobian.
    pub jacobian: Option<JacobianOut>,
    /// Joint velocity.
    pub inverse_velocity: Option<VelocityOut>,
    /// Singularity.
    pub singularity: Option<SingularityOut>,
    /// Static torques.
    pub static_torque: Option<TorqueOut>,
    /// Frame twists.
    pub frame_velocity: Option<FrameVelocityOut>,
    /// Jacobian time derivative.
    pub jacobian_derivative: Option<JacobianDerivativeOut>,
    /// Joint values outside their limits (`limits: warn`), the first
    /// [`MAX_LIMIT_REPORTS`] in configuration then q order.
    pub out_of_limits: Vec<LimitViolation>,
    /// How many (configuration, joint) pairs are outside their limits in all.
    pub out_of_limits_total: usize,
}

/// Most joint values outside their limits an answer lists one by one (the total is
/// counted).
pub const MAX_LIMIT_REPORTS: usize = 100;

/// A joint value outside the joint's limits.
#[derive(Debug, Clone, PartialEq)]
pub struct LimitViolation {
    /// Configuration index (0 for an unbatched q).
    pub configuration: usize,
    /// Joint name.
    pub joint: String,
    /// Its value in q (rad or m).
    pub value: f64,
    /// The joint's limits.
    pub lower: f64,
    pub upper: f64,
}
