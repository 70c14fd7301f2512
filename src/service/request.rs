//! Typed requests: what a transport decodes into, validated by the service.

use crate::algo::jacobian::{Reference, RowSet};
use crate::error::{Error, Result};
use crate::math::Pose;
use nalgebra::{Matrix3, Vector3};

/// A row-major matrix of numbers from a request: `rows` × `cols`. `batched` is false
/// when the client sent a single flat vector (then `rows == 1` and the answer is
/// unbatched too).
#[derive(Debug, Clone, PartialEq)]
pub struct Matrix {
    /// Row-major values, `rows * cols` of them.
    pub data: Vec<f64>,
    /// Number of rows (configurations).
    pub rows: usize,
    /// Values per row.
    pub cols: usize,
    /// False for a single flat vector.
    pub batched: bool,
}

impl Matrix {
    /// A single vector.
    pub fn vector(data: Vec<f64>) -> Self {
        let cols = data.len();
        Self {
            data,
            rows: 1,
            cols,
            batched: false,
        }
    }

    /// A batch of `rows` rows of `data.len() / rows` values. `rows` must divide the
    /// length (the transports check shapes before).
    pub fn batch(field: &str, data: Vec<f64>, rows: usize) -> Result<Self> {
        if rows == 0 {
            return Ok(Self {
                data,
                rows: 0,
                cols: 0,
                batched: true,
            });
        }
        if !data.len().is_multiple_of(rows) {
            return Err(Error::invalid(
                field,
                format!("{} values do not split into {rows} rows", data.len()),
            ));
        }
        let cols = data.len() / rows;
        Ok(Self {
            data,
            rows,
            cols,
            batched: true,
        })
    }

    /// Row `r`.
    pub fn row(&self, r: usize) -> &[f64] {
        &self.data[r * self.cols..(r + 1) * self.cols]
    }

    pub(super) fn check_finite(&self, field: &str) -> Result<()> {
        match self.data.iter().position(|v| !crate::error::acceptable(*v)) {
            None => Ok(()),
            Some(i) => {
                let (r, c) = (i / self.cols.max(1), i % self.cols.max(1));
                let field = if self.batched {
                    format!("{field}[{r}][{c}]")
                } else {
                    format!("{field}[{c}]")
                };
                Err(Error::NonFinite {
                    field,
                    value: self.data[i],
                })
            }
        }
    }

    /// Checks `cols == expected` and that the number of rows is 1 (broadcast) or `batch`.
    pub(super) fn check_per_config(
        &self,
        field: &str,
        expected: usize,
        batch: usize,
    ) -> Result<()> {
        if self.cols != expected {
            return Err(Error::SizeMismatch {
                field: if self.batched {
                    format!("{field}[0]")
                } else {
                    field.to_string()
                },
                expected,
                got: self.cols,
            });
        }
        if self.batched && self.rows != batch && self.rows != 1 {
            return Err(Error::SizeMismatch {
                field: format!("{field} (rows)"),
                expected: batch,
                got: self.rows,
            });
        }
        self.check_finite(field)
    }

    /// Row for configuration b (row 0 when broadcast).
    pub(super) fn for_config(&self, b: usize) -> &[f64] {
        if self.rows == 1 {
            self.row(0)
        } else {
            self.row(b)
        }
    }
}

/// Forward kinematics part of a request.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FkSpec {
    /// Frames whose poses to return; `None` = every tip.
    pub frames: Option<Vec<String>>,
    /// How the poses are written in the answer.
    pub format: PoseFormat,
    /// Answer the poses relative to this frame (T_B_frame = T_base_B⁻¹ T_base_frame);
    /// `None` = the base.
    pub relative_to: Option<String>,
}

/// Jacobian part.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct JacobianSpec {
    /// Frame; `None` = the single tip.
    pub frame: Option<String>,
    /// Axes of the rows.
    pub reference: Axes,
    /// Row subset in order (all six by default).
    pub rows: RowSet,
    /// Point offset from the frame origin, in the frame's axes (3 values).
    pub point: Option<Vec<f64>>,
}

/// Joint-velocity (pseudo-inverse) part.
#[derive(Debug, Clone, PartialEq)]
pub struct VelocitySpec {
    /// Frames stacked into one task (empty = the single tip).
    pub frames: Vec<String>,
    /// Rows kept for every frame.
    pub rows: RowSet,
    /// Axes of the twist.
    pub reference: Axes,
    /// ξ: B×m or one m-row broadcast to every configuration.
    pub twist: Matrix,
    /// λ ≥ 0.
    pub damping: Option<f64>,
    /// Relative rank tolerance of the pseudo-inverse.
    pub rank_tolerance: Option<f64>,
    /// q̇₀: B×n or one n-row.
    pub nullspace: Option<Matrix>,
    /// Joint-space weights w_q (n, > 0).
    pub joint_weights: Option<Vec<f64>>,
    /// Task-space weights w_x (m, > 0).
    pub task_weights: Option<Vec<f64>>,
    /// λ from σ_min instead of a fixed `damping`: (threshold ε, λ_max).
    pub adaptive_damping: Option<(f64, f64)>,
    /// Joint velocity limits to scale q̇ into.
    pub velocity_limits: Option<JointLimitsSpec>,
    /// A nullspace velocity from an objective instead of a given q̇₀.
    pub nullspace_objective: Option<NullspaceObjective>,
    /// Its gain k ≥ 0 (default 1).
    pub nullspace_gain: Option<f64>,
    /// A planning group of the model's SRDF: its tip is the frame when none is given,
    /// and only its joints move (q̇ = 0 for the others).
    pub group: Option<String>,
}

/// The objective whose gradient gives the nullspace velocity q̇₀ = ±k ∇.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NullspaceObjective {
    /// Climb the task's manipulability w: q̇₀ = k ∂w/∂q.
    Manipulability,
    /// Stay away from the joint limits: q̇₀ = −k ∂H/∂q, H = (1/2n) Σ ((q − q̄)/(q_max − q_min))²
    /// (joints without limits: 0).
    JointLimits,
}

impl NullspaceObjective {
    /// Parses `"manipulability"` / `"joint_limits"`.
    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "manipulability" => Ok(Self::Manipulability),
            "joint_limits" => Ok(Self::JointLimits),
            other => Err(Error::invalid(
                "nullspace_objective",
                format!(
                    "`{other}` is not an objective; use \"manipulability\" or \"joint_limits\""
                ),
            )),
        }
    }
}

/// Per-joint limits a request uses (velocity limits of `inverse_velocity`, effort
/// limits of `static_torque`).
#[derive(Debug, Clone, PartialEq)]
pub enum JointLimitsSpec {
    /// The model's (URDF `<limit velocity effort>`, DH `velocity` / `effort`): every
    /// joint must have one.
    Model,
    /// These, n values > 0 in q order (rad/s or m/s; N·m or N).
    Given(Vec<f64>),
}

/// Singularity part.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SingularitySpec {
    /// Frame; `None` = the single tip.
    pub frame: Option<String>,
    /// Row subset.
    pub rows: RowSet,
    /// Axes (singular values do not depend on them; directions do).
    pub reference: Axes,
    /// Relative threshold for `singular`.
    pub threshold: Option<f64>,
    /// Also ∂w/∂q, the manipulability's gradient.
    pub gradient: bool,
    /// Also the velocity / force ellipsoids' principal axes.
    pub ellipsoids: bool,
}

/// Gravity option of the static-torque part.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum GravitySpec {
    /// Included when no wrench is given.
    #[default]
    Auto,
    /// Not included.
    Off,
    /// Included with (0, 0, −9.81).
    On,
    /// Included with this gravity vector (base frame, m/s²).
    Vector([f64; 3]),
}

/// Static-torque part.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TorqueSpec {
    /// w = [n; f]: B×6 or one 6-row.
    pub wrench: Option<Matrix>,
    /// Frame where the wrench acts; `None` = the single tip.
    pub frame: Option<String>,
    /// Axes of the wrench.
    pub reference: Axes,
    /// Gravity.
    pub gravity: GravitySpec,
    /// A payload whose gravity torque is added to τ.
    pub payload: Option<PayloadSpec>,
    /// Effort limits to rate τ against.
    pub effort_limits: Option<JointLimitsSpec>,
    /// The largest payload at a point that keeps every joint within its limit.
    pub payload_capacity: Option<CapacitySpec>,
}

/// The payload-capacity question: the largest multiple s ≥ 0 of a unit load at a
/// point such that the total torque stays within every effort limit.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CapacitySpec {
    /// Where the load acts.
    pub at: PointSpec,
    /// The unit load: the force `[fx, fy, fz]` (N) or wrench `[nx, ny, nz, fx, fy, fz]`
    /// (N·m, N) the load applies **to** the robot at the point, in `reference` axes;
    /// `None` = the weight of 1 kg under the part's gravity (s in kg).
    pub load: Option<Vec<f64>>,
    /// Axes of `load`: base (a load fixed in the world) or the frame (one that turns
    /// with the frame, such as a push along the tool axis).
    pub reference: Axes,
}

/// A point of a frame: the payload's centre of mass, or where the payload capacity
/// is asked for.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PointSpec {
    /// Frame; `None` = the static-torque part's `frame`, else the single tip.
    pub frame: Option<String>,
    /// Offset `[x, y, z]` (m) from the frame origin in the frame's axes; `None` = the origin.
    pub com: Option<Vec<f64>>,
}

/// A payload: a point mass at a point of a frame.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PayloadSpec {
    /// Mass (kg), finite and ≥ 0.
    pub mass: f64,
    /// Where its centre of mass is.
    pub at: PointSpec,
}

/// Frame-velocity part: the twists of frames at (q, q̇).
#[derive(Debug, Clone, PartialEq)]
pub struct FrameVelocitySpec {
    /// Frames whose twists to return; `None` = every tip.
    pub frames: Option<Vec<String>>,
    /// Axes of the twists.
    pub reference: Axes,
    /// q̇: B×n or one n-row broadcast to every configuration.
    pub qdot: Matrix,
}

/// Jacobian-derivative part: J̇ of a frame (or a point of it) at (q, q̇) and J̇q̇.
#[derive(Debug, Clone, PartialEq)]
pub struct JacobianDerivativeSpec {
    /// Frame; `None` = the single tip.
    pub frame: Option<String>,
    /// Axes of the rows.
    pub reference: Axes,
    /// Row subset in order (all six by default).
    pub rows: RowSet,
    /// Point offset from the frame origin, in the frame's axes (3 values).
    pub point: Option<Vec<f64>>,
    /// q̇: B×n or one n-row broadcast to every configuration.
    pub qdot: Matrix,
}

/// Several outputs over the same configurations; one FK pass per configuration.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ComputeRequest {
    /// Configurations, B×dof (or one flat dof-vector).
    pub q: Option<Matrix>,
    /// Poses.
    pub fk: Option<FkSpec>,
    /// Jacobian.
    pub jacobian: Option<JacobianSpec>,
    /// Joint velocity.
    pub inverse_velocity: Option<VelocitySpec>,
    /// Singularity analysis.
    pub singularity: Option<SingularitySpec>,
    /// Static torques.
    pub static_torque: Option<TorqueSpec>,
    /// Frame twists.
    pub frame_velocity: Option<FrameVelocitySpec>,
    /// Jacobian time derivative.
    pub jacobian_derivative: Option<JacobianDerivativeSpec>,
    /// What to do with joint values outside the model's limits.
    pub limits: LimitsMode,
    /// q's columns are these joints, in this order (else the model's q order).
    pub joint_names: Option<Vec<String>>,
    /// The named state ([`STATES`]) that gives the joints `joint_names` leaves out.
    pub fill_from: Option<String>,
}

/// The named states every model has: `zero` (every joint at 0) and `middle` (each
/// joint at the middle of its limits, 0 where it has none; IK's default seed).
pub const STATES: [&str; 2] = ["zero", "middle"];

/// The configuration of a named state: the model's SRDF `group_state`s first, then
/// [`STATES`]; `None` for another name.
pub fn named_state(model: &crate::model::RobotModel, name: &str) -> Option<Vec<f64>> {
    if let Some(s) = model.semantic.states.iter().find(|s| s.name == name) {
        return Some(s.q.clone());
    }
    match name {
        "zero" => Some(zero_q(model)),
        "middle" => Some(default_seed(model)),
        _ => None,
    }
}

/// The `zero` state: every joint at 0, a ball (a free-flyer's rotation) at the
/// identity quaternion `[1, 0, 0, 0]`; nq values.
pub fn zero_q(model: &crate::model::RobotModel) -> Vec<f64> {
    let mut q = vec![0.0; model.nq()];
    for j in &model.actuated {
        if j.jtype == crate::model::JointType::Ball {
            q[j.q_index] = 1.0;
        }
    }
    q
}

/// The names of the model's states, its SRDF's first, for messages.
pub fn state_names(model: &crate::model::RobotModel) -> String {
    model
        .semantic
        .states
        .iter()
        .map(|s| s.name.as_str())
        .chain(STATES)
        .collect::<Vec<_>>()
        .join(", ")
}

/// The default seed: the middle of each joint's limits, 0 for an unlimited joint.
pub fn default_seed(model: &crate::model::RobotModel) -> Vec<f64> {
    model.middle_q()
}

/// `q` (columns named by `joint_names`) rewritten in the model's q order, the joints
/// it leaves out from the state `fill_from`; errors name the unknown, repeated or
/// missing joints (with the nearest names and the robot's joints). The names are q's
/// entries' ([`crate::model::RobotModel::q_names`]): a free-flyer `root_joint` is
/// `root_joint/x` … `root_joint/z`, `root_joint/qw` … `root_joint/qz`.
pub fn joints_by_name(
    model: &crate::model::RobotModel,
    q: Matrix,
    joint_names: &[String],
    fill_from: Option<&str>,
) -> Result<Matrix> {
    let n = model.nq();
    let names = model.q_names();
    if q.cols != joint_names.len() {
        return Err(Error::invalid(
            "q",
            format!(
                "{} values per configuration, but `joint_names` names {} joints",
                q.cols,
                joint_names.len()
            ),
        ));
    }
    let mut column = Vec::with_capacity(joint_names.len());
    let mut seen = vec![false; n];
    for (k, j) in joint_names.iter().enumerate() {
        let Some(i) = names.iter().position(|x| x == j) else {
            return Err(Error::invalid(
                format!("joint_names[{k}]"),
                format!(
                    "`{j}` is not a joint of the robot{} (its joints, in q order: {})",
                    crate::error::did_you_mean(&crate::error::nearest(
                        j,
                        names.iter().map(String::as_str)
                    )),
                    model.q_list()
                ),
            ));
        };
        if std::mem::replace(&mut seen[i], true) {
            return Err(Error::invalid(
                format!("joint_names[{k}]"),
                format!("`{j}` is named twice"),
            ));
        }
        column.push(i);
    }
    let missing: Vec<&str> = names
        .iter()
        .zip(&seen)
        .filter(|(_, s)| !**s)
        .map(|(x, _)| x.as_str())
        .collect();
    let fill = match (fill_from, missing.is_empty()) {
        (_, true) => vec![0.0; n],
        (Some(state), false) => named_state(model, state).ok_or_else(|| {
            // With no column given, the state was q itself (`"q": "ready"`).
            let (field, what) = if joint_names.is_empty() {
                (
                    "q",
                    "is not a number array, an object of joint values by name, or a named \
                     state of the robot",
                )
            } else {
                ("fill_from", "is not a named state of the robot")
            };
            Error::invalid(
                field,
                format!(
                    "`{state}` {what}{} (states: {})",
                    crate::error::did_you_mean(&crate::error::nearest(
                        state,
                        model
                            .semantic
                            .states
                            .iter()
                            .map(|s| s.name.as_str())
                            .chain(STATES)
                    )),
                    state_names(model)
                ),
            )
        })?,
        (None, false) => {
            return Err(Error::invalid(
                "q",
                format!(
                    "no value for the joints {}: give them, or `fill_from` a named state ({})",
                    missing.join(", "),
                    state_names(model)
                ),
            ));
        }
    };
    let mut data = Vec::with_capacity(q.rows * n);
    for r in 0..q.rows {
        let row = q.row(r);
        let start = data.len();
        data.extend_from_slice(&fill);
        for (v, &i) in row.iter().zip(&column) {
            data[start + i] = *v;
        }
    }
    Ok(Matrix {
        data,
        rows: q.rows,
        cols: n,
        batched: q.batched,
    })
}

/// What a request does with q values outside the joints' limits (continuous joints
/// have none; a value within [`LIMIT_SLACK`] of a limit is within it).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LimitsMode {
    /// Not checked.
    Ignore,
    /// Computed, and each joint outside its limits reported in the answer.
    #[default]
    Warn,
    /// Refused (400 / INVALID_ARGUMENT) naming the first such joint.
    Error,
}

/// How far (rad or m) beyond a limit a joint value still counts as within it: the
/// rounding of a limit written in decimal, or of a value computed near it.
pub const LIMIT_SLACK: f64 = 1e-9;

impl LimitsMode {
    /// Parses `"ignore"` / `"warn"` / `"error"`; `None` = warn.
    pub fn parse(name: Option<&str>) -> Result<Self> {
        match name {
            None | Some("warn") => Ok(Self::Warn),
            Some("ignore") => Ok(Self::Ignore),
            Some("error") => Ok(Self::Error),
            Some(other) => Err(Error::invalid(
                "limits",
                format!("`{other}` is not a limits mode; use \"ignore\", \"warn\" or \"error\""),
            )),
        }
    }
}

/// In which axes a part's twist, Jacobian or wrench is given or answered, as a request
/// names them: `"base"`, `"frame"` or the name of any frame of the robot (its axes; v
/// stays the velocity of the part's own point). Resolved against the model by
/// [`Axes::resolve`].
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum Axes {
    /// The base frame's axes.
    #[default]
    Base,
    /// The part's own frame's axes.
    Frame,
    /// The axes of the frame of this name.
    Named(String),
}

impl Axes {
    /// `"base"`, `"frame"`, else a frame name.
    pub fn parse(name: &str) -> Self {
        match name {
            "base" => Axes::Base,
            "frame" => Axes::Frame,
            other => Axes::Named(other.to_string()),
        }
    }

    /// The axes of a resolved reference, by name.
    pub fn of(reference: Reference, model: &crate::model::RobotModel) -> Self {
        match reference {
            Reference::Base => Axes::Base,
            Reference::Frame => Axes::Frame,
            Reference::Of(f) => Axes::Named(model.frames[f].name.clone()),
        }
    }

    /// `"base"`, `"frame"` or the frame's name.
    pub fn as_str(&self) -> &str {
        match self {
            Axes::Base => "base",
            Axes::Frame => "frame",
            Axes::Named(n) => n,
        }
    }

    /// The reference of the model's frame indices; an unknown name is refused naming
    /// `field`, with the nearest of `base`, `frame` and the frame names.
    pub fn resolve(&self, model: &crate::model::RobotModel, field: &str) -> Result<Reference> {
        match self {
            Axes::Base => Ok(Reference::Base),
            Axes::Frame => Ok(Reference::Frame),
            Axes::Named(name) => model.frame_id(name).map(Reference::Of).map_err(|_| {
                Error::invalid(
                    field,
                    format!(
                        "`{name}` is not a reference: use \"base\", \"frame\" or the name of a \
                         frame of the robot (its axes){} (the frames: GET /v1/robots/{{robot}})",
                        crate::error::did_you_mean(&crate::error::nearest(
                            name,
                            ["base", "frame"]
                                .into_iter()
                                .chain(model.frames.iter().map(|f| f.name.as_str()))
                        )),
                    ),
                )
            }),
        }
    }
}

/// `reference` as a transport gave it: absent = [`Axes::Base`].
pub fn reference_from(name: Option<&str>) -> Result<Axes> {
    Ok(name.map_or(Axes::Base, Axes::parse))
}

/// `rows` as a transport gave them: absent = all six.
pub fn rows_from<S: AsRef<str>>(names: Option<&[S]>) -> Result<RowSet> {
    names.map_or(Ok(RowSet::all()), RowSet::from_names)
}

/// The frames of a task given as `frame` or `frames` (not both; empty = the single
/// tip).
pub fn frames_from(frame: Option<String>, frames: Option<Vec<String>>) -> Result<Vec<String>> {
    match (frame, frames) {
        (Some(_), Some(_)) => Err(Error::invalid(
            "frames",
            "give `frame` or `frames`, not both",
        )),
        (Some(f), None) => Ok(vec![f]),
        (None, Some(fs)) if fs.is_empty() => {
            Err(Error::invalid("frames", "give at least one frame"))
        }
        (None, Some(fs)) => Ok(fs),
        (None, None) => Ok(Vec::new()),
    }
}

/// How a pose is written (IK targets, FK answers).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PoseFormat {
    /// A 4×4 homogeneous matrix, rows first (16 values).
    #[default]
    Matrix,
    /// `[x, y, z, w, qx, qy, qz]` (7 values).
    XyzQuat,
}

impl PoseFormat {
    /// Values per pose.
    pub fn width(self) -> usize {
        match self {
            PoseFormat::Matrix => 16,
            PoseFormat::XyzQuat => 7,
        }
    }

    /// Parses `"matrix"` / `"xyzquat"` (`field` names it in the error); `None` = matrix.
    pub fn parse(field: &str, name: Option<&str>) -> Result<Self> {
        match name {
            None | Some("matrix") => Ok(Self::Matrix),
            Some("xyzquat") => Ok(Self::XyzQuat),
            Some(other) => Err(Error::invalid(
                field,
                format!("`{other}` is not a pose format; use \"matrix\" or \"xyzquat\""),
            )),
        }
    }

    /// `"matrix"` / `"xyzquat"`.
    pub fn as_str(self) -> &'static str {
        match self {
            PoseFormat::Matrix => "matrix",
            PoseFormat::XyzQuat => "xyzquat",
        }
    }

    /// B·K poses of 16 values (4×4 rows first) rewritten in this format: the same
    /// buffer for `Matrix`; for `XyzQuat`, `[x, y, z, w, qx, qy, qz]` with w ≥ 0.
    pub fn from_matrices(self, poses: Vec<f64>) -> Vec<f64> {
        match self {
            PoseFormat::Matrix => poses,
            PoseFormat::XyzQuat => poses
                .chunks_exact(16)
                .flat_map(|m| {
                    let rot = Matrix3::new(m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10]);
                    let pose = Pose::new(rot, Vector3::new(m[3], m[7], m[11]));
                    let [w, x, y, z] = pose.quaternion_wxyz();
                    [m[3], m[7], m[11], w, x, y, z]
                })
                .collect(),
        }
    }
}
