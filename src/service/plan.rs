//! A request resolved against a model ([`Plan`]), executed over a batch, and its
//! output unpacked into results.

use std::mem::MaybeUninit;
use std::ops::Range;
use std::sync::Arc;

use nalgebra::{DMatrix, Vector3};

use crate::algo::jacobian::{Reference, RowSet, frame_jacobian, frame_jacobian_lanes};
use crate::algo::lanes::{self, LANES};
use crate::algo::singularity::{
    DEFAULT_THRESHOLD, SingularityReport, analyze, manipulability_gradient,
};
use crate::algo::statics::{
    DEFAULT_GRAVITY, gravity_torque, load_ratios, payload_capacity, torque_per_kg, wrench_torque,
};
use crate::algo::velocity::{
    AdaptiveDamping, DEFAULT_RANK_TOLERANCE, Shaping, VelocityOptions, VelocityReport,
    joint_velocity,
};
use crate::algo::{fk, frame_pose, motion};
use crate::batch::{Cancel, Engine, Place};
use crate::error::{Error, Result};
use crate::model::RobotModel;
use crate::registry::ModelEntry;
use crate::workspace::Workspace;

use super::request::*;
use super::results::*;

fn resolve_frame(model: &RobotModel, frame: &Option<String>) -> Result<usize> {
    match frame {
        Some(name) => model.frame_id(name),
        None => model.default_frame(),
    }
}

/// Frame indices of `names`, each once (`field[i]` names a repeat).
fn resolve_frames(model: &RobotModel, field: &str, names: &[String]) -> Result<Vec<usize>> {
    let mut ids = Vec::with_capacity(names.len());
    for (i, name) in names.iter().enumerate() {
        if names[..i].contains(name) {
            return Err(Error::invalid(
                format!("{field}[{i}]"),
                format!("frame `{name}` repeated"),
            ));
        }
        ids.push(model.frame_id(name)?);
    }
    Ok(ids)
}

fn check_scalar(field: &str, v: f64, min: f64) -> Result<f64> {
    if !crate::error::acceptable(v) {
        return Err(Error::NonFinite {
            field: field.into(),
            value: v,
        });
    }
    if v < min {
        return Err(Error::invalid(field, format!("{v} must be >= {min}")));
    }
    Ok(v)
}

/// The frames of a stacked task (inverse velocity, IK): the given ones (each once),
/// or the single tip when none are given.
pub(super) fn task_frames(model: &RobotModel, names: &[String]) -> Result<Vec<usize>> {
    if names.is_empty() {
        Ok(vec![model.default_frame()?])
    } else {
        resolve_frames(model, "frames", names)
    }
}

/// The frames of the FK and frame-velocity parts: the given ones (each once), or
/// every tip.
fn frames_or_tips(model: &RobotModel, frames: &Option<Vec<String>>) -> Result<Vec<usize>> {
    Ok(match frames {
        None => model.tips.clone(),
        Some(names) => {
            if names.is_empty() {
                return Err(Error::invalid(
                    "frames",
                    "give at least one frame (or omit it for the tips)",
                ));
            }
            resolve_frames(model, "frames", names)?
        }
    })
}

/// The planning group `name` of the model's SRDF, or an error naming the groups there
/// are.
fn find_group<'m>(model: &'m RobotModel, name: &str) -> Result<&'m crate::model::srdf::Group> {
    let groups = &model.semantic.groups;
    groups.iter().find(|g| g.name == name).ok_or_else(|| {
        let list = if groups.is_empty() {
            "the robot has none: upload an SRDF with it".to_string()
        } else {
            format!(
                "its groups: {}",
                groups
                    .iter()
                    .map(|g| g.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        };
        Error::invalid(
            "group",
            format!(
                "`{name}` is not a planning group of the robot{} ({list})",
                crate::error::did_you_mean(&crate::error::nearest(
                    name,
                    groups.iter().map(|g| g.name.as_str())
                )),
            ),
        )
    })
}

/// The task of a request that may name a planning group: the frames (the group's tip
/// when `frames` is empty, else as [`task_frames`]), which joints may move (q order;
/// `None` without a group: all) and the group's name. A group none of whose joints
/// moves any of the frames is refused.
pub(super) fn group_task(
    model: &RobotModel,
    group: Option<&str>,
    frames: &[String],
) -> Result<GroupTask> {
    let Some(name) = group else {
        return Ok(GroupTask {
            frames: task_frames(model, frames)?,
            movable: None,
            group: None,
        });
    };
    let g = find_group(model, name)?;
    let frames = if frames.is_empty() {
        let tip = g.tip.as_ref().ok_or_else(|| {
            Error::invalid(
                "group",
                format!(
                    "group `{}` has no tip (neither a chain nor an end effector ends it): give \
                     `frame`",
                    g.name
                ),
            )
        })?;
        vec![model.frame_id(tip)?]
    } else {
        task_frames(model, frames)?
    };
    let movable = group_movable(model, &g.joints);
    let moves_a_frame = frames.iter().any(|&f| {
        model.support(f).any(|k| {
            let j = &model.joints[k];
            movable[j.v_index] && j.multiplier != 0.0
        })
    });
    if !moves_a_frame {
        return Err(Error::invalid(
            "group",
            format!(
                "no joint of group `{}` ({}) moves {}",
                g.name,
                g.joints.join(", "),
                frames
                    .iter()
                    .map(|&f| format!("`{}`", model.frames[f].name))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        ));
    }
    Ok(GroupTask {
        frames,
        movable: Some(movable),
        group: Some(g.name.clone()),
    })
}

/// Per velocity entry (nv): true when its joint is one of `joints` (a group's); the
/// parts of a free-flyer or planar joint `j` (`j/x` …, the ball `j`) are in a group
/// that names `j`.
pub(super) fn group_movable(model: &RobotModel, joints: &[String]) -> Vec<bool> {
    let mut out = Vec::with_capacity(model.nv());
    for j in &model.actuated {
        let named = joints.contains(&j.name)
            || j.name
                .rsplit_once('/')
                .is_some_and(|(base, _)| joints.iter().any(|g| g == base));
        out.extend(std::iter::repeat_n(named, j.jtype.nv()));
    }
    out
}

/// What [`group_task`] resolves.
pub(super) struct GroupTask {
    /// Frame indices of the task.
    pub(super) frames: Vec<usize>,
    /// The velocity entries that may move (nv, v order); `None` = all.
    pub(super) movable: Option<Vec<bool>>,
    /// The group's name.
    pub(super) group: Option<String>,
}

/// A Jacobian's frame, point, axes and rows resolved (the Jacobian and
/// Jacobian-derivative parts).
fn jac_plan(
    model: &RobotModel,
    frame: &Option<String>,
    point: &Option<Vec<f64>>,
    reference: &Axes,
    rows: &RowSet,
) -> Result<JacPlan> {
    Ok(JacPlan {
        frame: resolve_frame(model, frame)?,
        point: match point {
            None => None,
            Some(p) => {
                if p.len() != 3 {
                    return Err(Error::SizeMismatch {
                        field: "point".into(),
                        expected: 3,
                        got: p.len(),
                    });
                }
                crate::error::check_finite("point", p)?;
                Some(Vector3::new(p[0], p[1], p[2]))
            }
        },
        reference: reference.resolve(model, "reference")?,
        rows: rows.clone(),
    })
}

/// The inverse-velocity part resolved against the model and a batch of `batch`.
fn vel_plan(model: &RobotModel, spec: &VelocitySpec, batch: usize) -> Result<VelPlan> {
    let n = model.nv();
    let GroupTask {
        frames,
        movable,
        group,
    } = group_task(model, spec.group.as_deref(), &spec.frames)?;
    let rows = spec.rows.clone();
    let m = rows.len() * frames.len();
    spec.twist.check_per_config("twist", m, batch)?;
    if let Some(ns) = &spec.nullspace {
        ns.check_per_config("nullspace", n, batch)
            .map_err(|e| per_joint(model, e))?;
    }
    let damping = check_scalar("damping", spec.damping.unwrap_or(0.0), 0.0)?;
    let rank_tolerance = check_scalar(
        "rank_tolerance",
        spec.rank_tolerance.unwrap_or(DEFAULT_RANK_TOLERANCE),
        0.0,
    )?;
    let adaptive = match spec.adaptive_damping {
        None => None,
        Some(_) if spec.damping.is_some() => {
            return Err(Error::invalid(
                "adaptive_damping",
                "give `damping` or `adaptive_damping`, not both",
            ));
        }
        Some((threshold, max)) => Some(AdaptiveDamping {
            threshold: check_positive("adaptive_damping.threshold", threshold)?,
            max: check_positive("adaptive_damping.max", max)?,
        }),
    };
    let velocity_limits = spec
        .velocity_limits
        .as_ref()
        .map(|l| {
            let limit_of = |j: &crate::model::JointInfo| j.velocity_limit;
            joint_limits(
                model,
                "velocity_limits",
                "velocity_limits",
                l,
                limit_of,
                "velocity",
            )
        })
        .transpose()?;
    Ok(VelPlan {
        frames,
        movable,
        group,
        rows,
        reference: spec.reference.resolve(model, "reference")?,
        twist: spec.twist.clone(),
        nullspace: spec.nullspace.clone(),
        objective: match spec.nullspace_objective {
            None => {
                if spec.nullspace_gain.is_some() {
                    return Err(Error::invalid(
                        "nullspace_gain",
                        "a gain needs a `nullspace_objective`",
                    ));
                }
                None
            }
            Some(_) if spec.nullspace.is_some() => {
                return Err(Error::invalid(
                    "nullspace_objective",
                    "give `nullspace` or `nullspace_objective`, not both",
                ));
            }
            Some(o) => Some((
                o,
                check_scalar("nullspace_gain", spec.nullspace_gain.unwrap_or(1.0), 0.0)?,
            )),
        },
        joint_weights: spec
            .joint_weights
            .as_deref()
            .map(|w| positive_values("joint_weights", w, n).map_err(|e| per_joint(model, e)))
            .transpose()?,
        task_weights: spec
            .task_weights
            .as_deref()
            .map(|w| positive_values("task_weights", w, m))
            .transpose()?,
        velocity_limits,
        opts: VelocityOptions {
            damping,
            rank_tolerance,
            adaptive,
        },
    })
}

/// ∂w/∂q (n, into `out`) of the manipulability of the task Jacobian `j`: the `rows` of
/// each of `frames`, stacked frame-major, in `reference` axes ([`manipulability_gradient`]).
/// ∂J/∂q_k is J̇ at q̇ = e_k ([`motion::jacobian_derivative`]), the joints' twists
/// computed once per k for every frame. Requires FK at q; overwrites `ws.joint_twist`.
#[allow(clippy::too_many_arguments)]
fn task_manipulability_gradient(
    model: &RobotModel,
    ws: &mut Workspace,
    j: &DMatrix<f64>,
    frames: &[usize],
    rows: &RowSet,
    reference: Reference,
    out: &mut [f64],
) -> Result<()> {
    let n = model.nv();
    let m_per = rows.len();
    let mut dj = std::mem::take(&mut ws.jacobian_dot);
    let mut unit = vec![0.0; n];
    let result = manipulability_gradient(
        j,
        |k, d| {
            unit.iter_mut()
                .enumerate()
                .for_each(|(i, x)| *x = if i == k { 1.0 } else { 0.0 });
            motion::joint_twists(model, ws, &unit);
            for (fi, &f) in frames.iter().enumerate() {
                motion::jacobian_derivative(model, ws, f, None, reference, &unit, &mut dj);
                for (r, &row) in rows.indices().iter().enumerate() {
                    for c in 0..n {
                        d[(fi * m_per + r, c)] = dj[6 * c + row];
                    }
                }
            }
        },
        out,
    );
    ws.jacobian_dot = dj;
    result
}

/// −k ∂H/∂q for H = (1/2n) Σᵢ ((qᵢ − q̄ᵢ)/(q_max,i − q_min,i))² (Liégeois): each joint
/// pushed towards the middle of its range; joints without finite limits (a ball, a
/// free-flyer's translation) get 0. nv values; n = nv.
fn joint_limit_descent(model: &RobotModel, q: &[f64], k: f64) -> Vec<f64> {
    let n = model.nv() as f64;
    let mut out = vec![0.0; model.nv()];
    for j in &model.actuated {
        let range = j.upper - j.lower;
        if j.jtype.nv() == 1 && range.is_finite() && range > 0.0 {
            let qi = q[j.q_index];
            out[j.v_index] = -k * (qi - 0.5 * (j.upper + j.lower)) / (n * range * range);
        }
    }
    out
}

/// `v` when finite (within ±1e9) and > 0.
fn check_positive(field: &str, v: f64) -> Result<f64> {
    if !crate::error::acceptable(v) {
        return Err(Error::NonFinite {
            field: field.into(),
            value: v,
        });
    }
    if v <= 0.0 {
        return Err(Error::invalid(field, format!("{v} must be > 0")));
    }
    Ok(v)
}

/// The error for a q whose rows do not have one value per joint: the joints listed,
/// and for a flat vector of k·n values the two ways to send k configurations.
pub(super) fn q_size(model: &RobotModel, q: &Matrix) -> Error {
    let n = model.nq();
    let hint = if !q.batched && n > 0 && q.cols > n && q.cols.is_multiple_of(n) {
        let k = q.cols / n;
        format!(
            ": {k} configurations? Send them as rows (HTTP/JSON: `[[…], […]]`) or set \
             `batch_size: {k}` (gRPC)"
        )
    } else if q.batched {
        format!(" in each row (over gRPC, q holds batch_size × {n} values)")
    } else {
        String::new()
    };
    Error::JointCount {
        field: if q.batched { "q[0]".into() } else { "q".into() },
        expected: n,
        got: q.cols,
        joints: model.q_list(),
        hint,
    }
}

/// A size error of a per-joint vector with the model's joint names (any other error
/// unchanged).
pub(super) fn per_joint(model: &RobotModel, e: Error) -> Error {
    match e {
        Error::SizeMismatch {
            field,
            expected,
            got,
        } if expected == model.nv() && !field.ends_with("(rows)") => Error::JointCount {
            field,
            expected,
            got,
            joints: model.v_list(),
            hint: String::new(),
        },
        other => other,
    }
}

/// A size error of a configuration-sized vector (a seed) with q's entries' names
/// (any other error unchanged).
pub(super) fn per_q(model: &RobotModel, e: Error) -> Error {
    match e {
        Error::SizeMismatch {
            field,
            expected,
            got,
        } if expected == model.nq() && !field.ends_with("(rows)") => Error::JointCount {
            field,
            expected,
            got,
            joints: model.q_list(),
            hint: String::new(),
        },
        other => other,
    }
}

/// `values` when there are `len` of them, each finite and > 0 (`field[i]` names a bad
/// one).
fn positive_values(field: &str, values: &[f64], len: usize) -> Result<Vec<f64>> {
    if values.len() != len {
        return Err(Error::SizeMismatch {
            field: field.into(),
            expected: len,
            got: values.len(),
        });
    }
    for (i, &x) in values.iter().enumerate() {
        check_positive(&format!("{field}[{i}]"), x)?;
    }
    Ok(values.to_vec())
}

/// Per-velocity-entry limits (nv, v order): the given ones ([`positive_values`], named
/// `array_field`), or the model's, `limit_of` each actuated joint — the entries no
/// model format limits (a ball's, a free-flyer's or planar joint's parts:
/// [`RobotModel::unlimitable_v`]) unlimited (∞) — refused naming `field` and the
/// first other joint without one (`what`: "velocity", "effort").
fn joint_limits(
    model: &RobotModel,
    field: &str,
    array_field: &str,
    spec: &JointLimitsSpec,
    limit_of: impl Fn(&crate::model::JointInfo) -> Option<f64>,
    what: &str,
) -> Result<Vec<f64>> {
    let n = model.nv();
    match spec {
        JointLimitsSpec::Given(v) => {
            positive_values(array_field, v, n).map_err(|e| per_joint(model, e))
        }
        JointLimitsSpec::Model => {
            let free = model.unlimitable_v();
            let mut out = Vec::with_capacity(n);
            for j in &model.actuated {
                for c in 0..j.jtype.nv() {
                    if free[j.v_index + c] {
                        out.push(f64::INFINITY);
                        continue;
                    }
                    out.push(limit_of(j).ok_or_else(|| {
                        Error::invalid(
                            field,
                            format!(
                                "joint `{}` has no {what} limit in the model; give the limits as \
                                 an array of {n} numbers (`{array_field}`, one per velocity entry)",
                                j.name
                            ),
                        )
                    })?);
                }
            }
            Ok(out)
        }
    }
}

/// The singularity part resolved.
fn sing_plan(model: &RobotModel, spec: &SingularitySpec) -> Result<SingPlan> {
    Ok(SingPlan {
        jac: JacPlan {
            frame: resolve_frame(model, &spec.frame)?,
            point: None,
            reference: spec.reference.resolve(model, "reference")?,
            rows: spec.rows.clone(),
        },
        threshold: check_scalar(
            "threshold",
            spec.threshold.unwrap_or(DEFAULT_THRESHOLD),
            0.0,
        )?,
        gradient: spec.gradient,
        ellipsoids: spec.ellipsoids,
    })
}

/// The static-torque part resolved against the model and a batch of `batch`.
fn torque_plan(model: &RobotModel, spec: &TorqueSpec, batch: usize) -> Result<TorquePlan> {
    let wrench = match &spec.wrench {
        None => {
            // The frame and axes mean nothing without a wrench, but a wrong one
            // is still the client's mistake to hear about.
            if let Some(f) = &spec.frame {
                model.frame_id(f)?;
            }
            spec.reference.resolve(model, "reference")?;
            None
        }
        Some(w) => {
            w.check_per_config("wrench", 6, batch)?;
            Some((
                resolve_frame(model, &spec.frame)?,
                spec.reference.resolve(model, "reference")?,
                w.clone(),
            ))
        }
    };
    // A payload and a payload capacity turn the default (AUTO) gravity on, also with a
    // wrench; the ones that weigh something (a payload, a capacity in kg) need it and
    // are refused with gravity off. A capacity for a given load does not.
    let weighed = if spec.payload.is_some() {
        Some("payload")
    } else if spec
        .payload_capacity
        .as_ref()
        .is_some_and(|c| c.load.is_none())
    {
        Some("payload_capacity")
    } else {
        None
    };
    let auto_on = weighed.is_some() || spec.payload_capacity.is_some();
    let gravity = match spec.gravity {
        GravitySpec::Off => None,
        GravitySpec::Auto if wrench.is_some() && !auto_on => None,
        GravitySpec::Auto | GravitySpec::On => Some(Vector3::from(DEFAULT_GRAVITY)),
        GravitySpec::Vector(g) => {
            crate::error::check_finite("gravity", &g)?;
            Some(Vector3::from(g))
        }
    };
    if let (Some(field), None) = (weighed, gravity) {
        return Err(Error::invalid(
            field,
            "needs gravity, but `gravity` is false (leave it out, or give true or a vector)",
        ));
    }
    let payload = match &spec.payload {
        None => None,
        Some(p) => {
            let mass = check_scalar("payload.mass", p.mass, 0.0)?;
            Some((point_plan(model, "payload", &p.at, &spec.frame)?, mass))
        }
    };
    let limits = match (&spec.effort_limits, &spec.payload_capacity) {
        (Some(l), _) => Some(effort(model, "effort_limits", l)?),
        // The capacity needs limits: the model's unless the request gives them.
        (None, Some(_)) => Some(effort(model, "payload_capacity", &JointLimitsSpec::Model)?),
        (None, None) => None,
    };
    let capacity = spec
        .payload_capacity
        .as_ref()
        .map(|c| capacity_plan(model, c, &spec.frame))
        .transpose()?;
    Ok(TorquePlan {
        wrench,
        gravity,
        payload,
        limits,
        capacity,
    })
}

/// A payload's point (or the capacity's) resolved: its frame (`frame`, else the
/// part's `frame`, else the single tip) and offset (`com`, else the origin).
fn point_plan(
    model: &RobotModel,
    field: &str,
    at: &PointSpec,
    part_frame: &Option<String>,
) -> Result<PointPlan> {
    let frame = match &at.frame {
        Some(f) => model.frame_id(f)?,
        None => resolve_frame(model, part_frame)?,
    };
    let com = match &at.com {
        None => Vector3::zeros(),
        Some(c) => {
            if c.len() != 3 {
                return Err(Error::SizeMismatch {
                    field: format!("{field}.com"),
                    expected: 3,
                    got: c.len(),
                });
            }
            crate::error::check_finite(&format!("{field}.com"), c)?;
            Vector3::new(c[0], c[1], c[2])
        }
    };
    Ok(PointPlan { frame, com })
}

/// The payload-capacity question resolved: its point and unit load, `[n; f]` (a force
/// alone has n = 0), or `None` for 1 kg under gravity.
fn capacity_plan(
    model: &RobotModel,
    spec: &CapacitySpec,
    part_frame: &Option<String>,
) -> Result<CapacityPlan> {
    let point = point_plan(model, "payload_capacity", &spec.at, part_frame)?;
    let load = match &spec.load {
        None => None,
        Some(w) => {
            let field = "payload_capacity.load";
            crate::error::check_finite(field, w)?;
            let mut nf = [0.0; 6];
            match w.len() {
                3 => nf[3..].copy_from_slice(w),
                6 => nf.copy_from_slice(w),
                n => {
                    return Err(Error::invalid(
                        field,
                        format!(
                            "expected 3 values (a force [fx, fy, fz]) or 6 (a wrench \
                             [nx, ny, nz, fx, fy, fz]), got {n}"
                        ),
                    ));
                }
            }
            if nf.iter().all(|v| *v == 0.0) {
                return Err(Error::invalid(
                    field,
                    "is zero: give the load whose largest multiple is asked for",
                ));
            }
            Some((
                nf,
                spec.reference
                    .resolve(model, "payload_capacity.reference")?,
            ))
        }
    };
    Ok(CapacityPlan { point, load })
}

/// The effort limits of the static-torque part ([`joint_limits`]).
fn effort(model: &RobotModel, field: &str, spec: &JointLimitsSpec) -> Result<Vec<f64>> {
    joint_limits(
        model,
        field,
        "effort_limits",
        spec,
        |j| j.effort_limit,
        "effort",
    )
}

struct JacPlan {
    frame: usize,
    point: Option<Vector3<f64>>,
    reference: Reference,
    rows: RowSet,
}

struct VelPlan {
    frames: Vec<usize>,
    /// A group's joints (q order): the others' columns are left out (q̇ = 0 for them).
    movable: Option<Vec<bool>>,
    group: Option<String>,
    rows: RowSet,
    reference: Reference,
    twist: Matrix,
    nullspace: Option<Matrix>,
    /// A nullspace objective and its gain.
    objective: Option<(NullspaceObjective, f64)>,
    joint_weights: Option<Vec<f64>>,
    task_weights: Option<Vec<f64>>,
    velocity_limits: Option<Vec<f64>>,
    opts: VelocityOptions,
}

struct FrameVelPlan {
    frames: Vec<usize>,
    reference: Reference,
    qdot: Matrix,
}

struct JacDotPlan {
    jac: JacPlan,
    qdot: Matrix,
}

struct SingPlan {
    jac: JacPlan,
    threshold: f64,
    gradient: bool,
    ellipsoids: bool,
}

struct PointPlan {
    frame: usize,
    com: Vector3<f64>,
}

struct TorquePlan {
    wrench: Option<(usize, Reference, Matrix)>,
    gravity: Option<Vector3<f64>>,
    /// The payload's point and mass (kg); gravity is on with one.
    payload: Option<(PointPlan, f64)>,
    /// Effort limits, n values > 0.
    limits: Option<Vec<f64>>,
    /// The capacity's question; limits are on with one.
    capacity: Option<CapacityPlan>,
}

/// A payload capacity: its point and unit load ([`capacity_plan`]).
struct CapacityPlan {
    point: PointPlan,
    /// `[n; f]` applied to the robot at the point, in these axes; `None` = 1 kg under
    /// the part's gravity.
    load: Option<([f64; 6], Reference)>,
}

/// A request resolved against a model: frame indices, row sets, strides.
pub struct Plan {
    model: Arc<RobotModel>,
    pub(super) batch: usize,
    fk: Option<Vec<usize>>,
    jac: Option<JacPlan>,
    vel: Option<VelPlan>,
    sing: Option<SingPlan>,
    torque: Option<TorquePlan>,
    fvel: Option<FrameVelPlan>,
    jdot: Option<JacDotPlan>,
    /// Where each part sits in a configuration's output row.
    layout: RowLayout,
    /// The lane kernels compute joints `0..lane_joints` only: every joint the FK
    /// frames and the Jacobian's frame hang from comes before that (depth-first
    /// order), so e.g. a gripper's finger joints after the arm's tip are skipped.
    lane_joints: usize,
    /// q values outside their limits (listed, counted), with `limits: warn`.
    out_of_limits: (Vec<LimitViolation>, usize),
    /// How the FK part's poses are answered (computed as 4×4 either way).
    fk_format: PoseFormat,
    /// Poses relative to FK frame `.0` (its index in `fk`), `.1` = appended (not asked
    /// for, so not answered).
    fk_relative: Option<(usize, bool)>,
}

impl Plan {
    fn stride(&self) -> usize {
        self.layout.stride
    }

    /// The length of each part's slot in a row: FK, Jacobian, velocity, singularity,
    /// torque, frame velocity, Jacobian derivative.
    fn sizes(&self) -> [usize; 7] {
        let n = self.model.nv();
        let fk = self.fk.as_ref().map_or(0, |f| f.len() * 16);
        let jac = self.jac.as_ref().map_or(0, |j| j.rows.len() * n);
        let vel = self.vel.as_ref().map_or(0, |_| VelocityRow::len(n));
        let sing = self
            .sing
            .as_ref()
            .map_or(0, |s| SingularityRow::of(s, n).len());
        let torque = self
            .torque
            .as_ref()
            .map_or(0, |t| TorqueRow::of(t, n).len());
        let fvel = self.fvel.as_ref().map_or(0, |f| 6 * f.frames.len());
        // J̇ (m×n), then the drift (m).
        let jdot = self.jdot.as_ref().map_or(0, |d| d.jac.rows.len() * (n + 1));
        [fk, jac, vel, sing, torque, fvel, jdot]
    }

    /// Resolves `req` against `model` (checks every name and dimension).
    pub fn resolve(model: Arc<RobotModel>, req: &ComputeRequest) -> Result<Plan> {
        let n = model.nv();
        let q = req
            .q
            .as_ref()
            .ok_or_else(|| Error::invalid("q", "missing"))?;
        if q.rows == 0 {
            return Err(Error::invalid("q", "the batch is empty"));
        }
        if q.cols != model.nq() {
            return Err(q_size(&model, q));
        }
        q.check_finite("q")?;
        check_quaternions(&model, q, "q")?;
        let out_of_limits = limit_check(&model, q, req.limits)?;
        let batch = q.rows;
        let mut fk = req
            .fk
            .as_ref()
            .map(|s| frames_or_tips(&model, &s.frames))
            .transpose()?;
        // Poses relative to a frame B: B's own pose is computed too (appended when it is
        // not one of the frames asked for, and dropped from the answer).
        let fk_relative = match (
            req.fk.as_ref().and_then(|s| s.relative_to.as_ref()),
            &mut fk,
        ) {
            (Some(name), Some(frames)) => {
                let b = model.frame_id(name)?;
                Some(match frames.iter().position(|&f| f == b) {
                    Some(k) => (k, false),
                    None => {
                        frames.push(b);
                        (frames.len() - 1, true)
                    }
                })
            }
            _ => None,
        };
        let jac = req
            .jacobian
            .as_ref()
            .map(|s| jac_plan(&model, &s.frame, &s.point, &s.reference, &s.rows))
            .transpose()?;
        let vel = req
            .inverse_velocity
            .as_ref()
            .map(|s| vel_plan(&model, s, batch))
            .transpose()?;
        let sing = req
            .singularity
            .as_ref()
            .map(|s| sing_plan(&model, s))
            .transpose()?;
        let torque = req
            .static_torque
            .as_ref()
            .map(|s| torque_plan(&model, s, batch))
            .transpose()?;
        let fvel = req
            .frame_velocity
            .as_ref()
            .map(|s| -> Result<FrameVelPlan> {
                s.qdot
                    .check_per_config("qdot", n, batch)
                    .map_err(|e| per_joint(&model, e))?;
                Ok(FrameVelPlan {
                    frames: frames_or_tips(&model, &s.frames)?,
                    reference: s.reference.resolve(&model, "reference")?,
                    qdot: s.qdot.clone(),
                })
            })
            .transpose()?;
        let jdot = req
            .jacobian_derivative
            .as_ref()
            .map(|s| -> Result<JacDotPlan> {
                let jac = jac_plan(&model, &s.frame, &s.point, &s.reference, &s.rows)?;
                s.qdot
                    .check_per_config("qdot", n, batch)
                    .map_err(|e| per_joint(&model, e))?;
                Ok(JacDotPlan {
                    jac,
                    qdot: s.qdot.clone(),
                })
            })
            .transpose()?;
        if fk.is_none()
            && jac.is_none()
            && vel.is_none()
            && sing.is_none()
            && torque.is_none()
            && fvel.is_none()
            && jdot.is_none()
        {
            return Err(Error::invalid(
                "compute",
                "ask for at least one of fk, jacobian, inverse_velocity, singularity, \
                 static_torque, frame_velocity, jacobian_derivative",
            ));
        }
        let mut plan = Plan {
            model,
            batch,
            fk,
            jac,
            vel,
            sing,
            torque,
            fvel,
            jdot,
            layout: RowLayout::default(),
            lane_joints: 0,
            out_of_limits,
            fk_format: req.fk.as_ref().map_or(PoseFormat::Matrix, |f| f.format),
            fk_relative,
        };
        // The Jacobian's axes may be another frame's: its joints are needed too.
        let axes_frame = plan.jac.as_ref().and_then(|j| match &j.reference {
            Reference::Of(b) => Some(b),
            _ => None,
        });
        let frames = plan
            .fk
            .iter()
            .flatten()
            .chain(plan.jac.as_ref().map(|j| &j.frame))
            .chain(axes_frame);
        plan.lane_joints = frames
            .filter_map(|&f| plan.model.frames[f].parent)
            .map(|j| j + 1)
            .max()
            .unwrap_or(0);
        plan.layout = RowLayout::of(plan.sizes());
        Ok(plan)
    }

    /// Computes every requested output for configuration `b` into `out` (one stride).
    fn run_one(&self, ws: &mut Workspace, b: usize, q: &[f64], out: &mut [f64]) -> Result<()> {
        let model = &*self.model;
        let n = model.nv();
        fk::forward_kinematics_unchecked(model, ws, q);
        let l = &self.layout;
        if let Some(frames) = &self.fk {
            for (k, &f) in frames.iter().enumerate() {
                frame_pose(model, ws, f)
                    .write_row_major(&mut out[l.fk.start + 16 * k..l.fk.start + 16 * (k + 1)]);
            }
        }
        let mut j6 = std::mem::take(&mut ws.jacobian);
        // The parts often ask for the same frame's Jacobian: compute it once.
        let mut have: Option<(usize, Reference)> = None;
        let mut jacobian_of = |ws: &Workspace,
                               j6: &mut nalgebra::Matrix6xX<f64>,
                               frame: usize,
                               reference: Reference| {
            if have != Some((frame, reference)) {
                frame_jacobian(model, ws, frame, None, reference, j6);
                have = Some((frame, reference));
            }
        };
        if let Some(jp) = &self.jac {
            if jp.point.is_some() {
                // A point Jacobian is not the frame's: the cache (still empty) stays empty.
                frame_jacobian(
                    model,
                    ws,
                    jp.frame,
                    jp.point.as_ref(),
                    jp.reference,
                    &mut j6,
                );
            } else {
                jacobian_of(ws, &mut j6, jp.frame, jp.reference);
            }
            let dst = &mut out[l.jacobian.clone()];
            for (r, &row) in jp.rows.indices().iter().enumerate() {
                for c in 0..n {
                    dst[r * n + c] = j6[(row, c)];
                }
            }
        }
        if let Some(vp) = &self.vel {
            let m_per = vp.rows.len();
            let mut j = DMatrix::zeros(m_per * vp.frames.len(), n);
            for (fi, &f) in vp.frames.iter().enumerate() {
                jacobian_of(ws, &mut j6, f, vp.reference);
                for (r, &row) in vp.rows.indices().iter().enumerate() {
                    for c in 0..n {
                        j[(fi * m_per + r, c)] = j6[(row, c)];
                    }
                }
            }
            // A group: the other joints' columns are zero, so q̇ (the minimum-norm
            // solution), the manipulability objective (of the group's J: ∂w/∂q_k =
            // w·tr((JJᵀ)⁻¹ ∂J/∂q_k Jᵀ), where the zero columns of J hide those of ∂J)
            // and the projected q̇₀ leave them still.
            if let Some(movable) = &vp.movable {
                for (c, _) in movable.iter().enumerate().filter(|(_, m)| !**m) {
                    j.column_mut(c).fill(0.0);
                }
            }
            let from_objective = match vp.objective {
                None => None,
                Some((NullspaceObjective::JointLimits, k)) => {
                    Some(joint_limit_descent(model, q, k))
                }
                Some((NullspaceObjective::Manipulability, k)) => {
                    let mut g = vec![0.0; n];
                    task_manipulability_gradient(
                        model,
                        ws,
                        &j,
                        &vp.frames,
                        &vp.rows,
                        vp.reference,
                        &mut g,
                    )?;
                    g.iter_mut().for_each(|x| *x *= k);
                    Some(g)
                }
            };
            let mut ns = match &from_objective {
                Some(v) => Some(std::borrow::Cow::Borrowed(v.as_slice())),
                None => vp
                    .nullspace
                    .as_ref()
                    .map(|m| std::borrow::Cow::Borrowed(m.for_config(b))),
            };
            if let (Some(movable), Some(v)) = (&vp.movable, ns.as_mut()) {
                let v = v.to_mut();
                for (x, _) in v.iter_mut().zip(movable).filter(|(_, m)| !**m) {
                    *x = 0.0;
                }
            }
            let ns = ns.as_deref();
            let dst = &mut out[l.velocity.clone()];
            let (qd, rest) = dst.split_at_mut(n);
            let shaping = Shaping {
                joint_weights: vp.joint_weights.as_deref(),
                task_weights: vp.task_weights.as_deref(),
                velocity_limits: vp.velocity_limits.as_deref(),
            };
            let rep = joint_velocity(&j, vp.twist.for_config(b), ns, &vp.opts, &shaping, qd)?;
            VelocityRow::write(rest, &rep);
        }
        if let Some(sp) = &self.sing {
            let jp = &sp.jac;
            jacobian_of(ws, &mut j6, jp.frame, jp.reference);
            let m = jp.rows.len();
            let j = DMatrix::from_fn(m, n, |r, c| j6[(jp.rows.indices()[r], c)]);
            let rep = analyze(&j, sp.threshold)?;
            let slots = SingularityRow::of(sp, n);
            let dst = &mut out[l.singularity.clone()];
            slots.write(dst, &rep);
            if sp.gradient {
                task_manipulability_gradient(
                    model,
                    ws,
                    &j,
                    &[jp.frame],
                    &jp.rows,
                    jp.reference,
                    slots.gradient_mut(dst),
                )?;
            }
        }
        if let Some(tp) = &self.torque {
            let slots = TorqueRow::of(tp, n);
            let dst = &mut out[l.torque.clone()];
            let (tau, rest) = dst.split_at_mut(n);
            tau.iter_mut().for_each(|t| *t = 0.0);
            if let Some((frame, reference, w)) = &tp.wrench {
                jacobian_of(ws, &mut j6, *frame, *reference);
                let wb = w.for_config(b);
                let w6 = [wb[0], wb[1], wb[2], wb[3], wb[4], wb[5]];
                wrench_torque(&j6, &w6, tau);
            }
            if let Some(g) = &tp.gravity {
                let grav = &mut rest[slots.gravity()];
                gravity_torque(model, ws, g, grav);
                for (t, gt) in tau.iter_mut().zip(grav.iter()) {
                    *t += gt;
                }
            }
            // The torque per kilogram at a point (base axes, under the plan's gravity,
            // which a payload and a capacity have).
            let g = tp.gravity.unwrap_or_else(Vector3::zeros);
            let mut jp = std::mem::take(&mut ws.point_jacobian);
            let mut u = std::mem::take(&mut ws.per_kg);
            u.resize(n, 0.0);
            let mut per_kg = |ws: &Workspace, p: &PointPlan, u: &mut [f64]| {
                frame_jacobian(model, ws, p.frame, Some(&p.com), Reference::Base, &mut jp);
                torque_per_kg(&jp, &g, u);
            };
            if let Some((pp, mass)) = &tp.payload {
                let pt = &mut rest[slots.payload()];
                per_kg(ws, pp, pt);
                for (t, p) in tau.iter_mut().zip(pt.iter_mut()) {
                    *p *= mass;
                    *t += *p;
                }
            }
            if let Some(limits) = &tp.limits {
                let (ratio, tail) = rest[slots.limits()].split_at_mut(n);
                let (max, joint) = load_ratios(tau, limits, ratio);
                tail[0] = max;
                tail[1] = joint as f64;
                if let Some(cp) = &tp.capacity {
                    match &cp.load {
                        None => per_kg(ws, &cp.point, &mut u),
                        // The torque that holds the unit load: u = −J(point)ᵀ [n; f].
                        Some((w, reference)) => {
                            let p = &cp.point;
                            frame_jacobian(model, ws, p.frame, Some(&p.com), *reference, &mut jp);
                            wrench_torque(&jp, w, &mut u);
                            u.iter_mut().for_each(|x| *x = -*x);
                        }
                    }
                    let (mass, joint) = payload_capacity(tau, &u, limits);
                    let c = &mut rest[slots.capacity()];
                    c[0] = mass;
                    c[1] = joint.map_or(-1.0, |j| j as f64);
                }
            }
            ws.point_jacobian = jp;
            ws.per_kg = u;
        }
        ws.jacobian = j6;
        // The joints' twists at this configuration's q̇ (computed once when both parts
        // use the same q̇ row).
        let mut twists_of: Option<&[f64]> = None;
        if let Some(fp) = &self.fvel {
            let qd = fp.qdot.for_config(b);
            motion::joint_twists(model, ws, qd);
            twists_of = Some(qd);
            let dst = &mut out[l.frame_velocity.clone()];
            for (k, &f) in fp.frames.iter().enumerate() {
                dst[6 * k..6 * k + 6].copy_from_slice(&motion::frame_twist(
                    model,
                    ws,
                    f,
                    fp.reference,
                ));
            }
        }
        if let Some(dp) = &self.jdot {
            let qd = dp.qdot.for_config(b);
            if twists_of != Some(qd) {
                motion::joint_twists(model, ws, qd);
            }
            let jp = &dp.jac;
            let mut dj = std::mem::take(&mut ws.jacobian_dot);
            let drift = motion::jacobian_derivative(
                model,
                ws,
                jp.frame,
                jp.point.as_ref(),
                jp.reference,
                qd,
                &mut dj,
            );
            let dst = &mut out[l.jacobian_derivative.clone()];
            let (mat, dr) = dst.split_at_mut(jp.rows.len() * n);
            for (r, &row) in jp.rows.indices().iter().enumerate() {
                for c in 0..n {
                    mat[r * n + c] = dj[6 * c + row];
                }
                dr[r] = drift[row];
            }
            ws.jacobian_dot = dj;
        }
        Ok(())
    }

    /// True when every requested output comes from FK and Jacobians alone, which
    /// the lane kernels compute four configurations at a time ([`Plan::run_lanes`]).
    fn lanes_serve(&self) -> bool {
        self.vel.is_none()
            && self.sing.is_none()
            && self.torque.is_none()
            && self.fvel.is_none()
            && self.jdot.is_none()
    }

    /// FK poses and the Jacobian of up to [`LANES`] configurations side by side
    /// (`qs`: `count`·dof values, `out`: `count` strides) — bit-identical to
    /// [`Plan::run_one`] on each.
    #[allow(unsafe_code)] // the one kind of unsafe here: calling an AVX2 function after checking for AVX2
    fn run_lanes(&self, ws: &mut Workspace, qs: &[f64], out: &mut [MaybeUninit<f64>]) {
        #[cfg(target_arch = "x86_64")]
        if lanes::has_avx2() {
            // SAFETY: the CPU has AVX2 (checked just above).
            unsafe { self.run_lanes_avx2(ws, qs, out) };
            return;
        }
        self.run_lanes_generic(ws, qs, out);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn run_lanes_avx2(&self, ws: &mut Workspace, qs: &[f64], out: &mut [MaybeUninit<f64>]) {
        self.run_lanes_generic(ws, qs, out);
    }

    #[inline(always)]
    fn run_lanes_generic(&self, ws: &mut Workspace, qs: &[f64], out: &mut [MaybeUninit<f64>]) {
        let model = &*self.model;
        let n = model.nv();
        let stride = self.stride();
        let count = qs.len() / model.nq().max(1);
        let l = &self.layout;
        fk::forward_kinematics_lanes(model, qs, count, &mut ws.lanes[..self.lane_joints]);
        if let Some(frames) = &self.fk {
            for (k, &f) in frames.iter().enumerate() {
                let pose = fk::frame_pose_lanes(model, &ws.lanes, f);
                // Row r of every lane's 4×4 matrix at once: [R_r0, R_r1, R_r2, p_r].
                for r in 0..3 {
                    let rows =
                        lanes::transpose4([pose.r[r], pose.r[3 + r], pose.r[6 + r], pose.p[r]]);
                    for (i, row) in rows.iter().take(count).enumerate() {
                        let at = i * stride + l.fk.start + 16 * k + 4 * r;
                        put(&mut out[at..at + 4], &row.0);
                    }
                }
                for i in 0..count {
                    let at = i * stride + l.fk.start + 16 * k + 12;
                    put(&mut out[at..at + 4], &[0.0, 0.0, 0.0, 1.0]);
                }
            }
        }
        if let Some(jp) = &self.jac {
            frame_jacobian_lanes(
                model,
                &ws.lanes,
                jp.frame,
                jp.point.as_ref(),
                jp.reference,
                &mut ws.jacobian_lanes,
            );
            let jl = &ws.jacobian_lanes;
            let whole = n - n % LANES;
            for (r, &row) in jp.rows.indices().iter().enumerate() {
                // Four columns of the row at once, every lane's stored side by side.
                for c in (0..whole).step_by(LANES) {
                    let vals = lanes::transpose4(std::array::from_fn(|d| jl[6 * (c + d) + row]));
                    for (i, v) in vals.iter().take(count).enumerate() {
                        let at = i * stride + l.jacobian.start + r * n + c;
                        put(&mut out[at..at + LANES], &v.0);
                    }
                }
                for c in whole..n {
                    for i in 0..count {
                        out[i * stride + l.jacobian.start + r * n + c].write(jl[6 * c + row].0[i]);
                    }
                }
            }
        }
    }

    /// True when the whole plan costs a few microseconds (FK / Jacobians of at most
    /// one chunk, or one or two configurations of anything on a small robot): then
    /// [`crate::service::Service::compute`] runs it where the request is, not on the CPU pool.
    pub fn is_small(&self) -> bool {
        if self.lanes_serve() {
            self.batch <= crate::batch::CHUNK
        } else {
            self.batch <= 2 && self.model.nv() <= 12
        }
    }

    /// Runs the plan over the whole batch on `engine`'s pool.
    pub fn execute(&self, engine: &Engine, q: &[f64], cancel: Cancel<'_>) -> Result<Vec<f64>> {
        self.execute_at(engine, q, cancel, Place::Pool)
    }

    /// [`Plan::execute`], a batch of at most one chunk computed at `place`.
    #[allow(unsafe_code)] // one `set_len` over values the lane kernels wrote (SAFETY below)
    pub fn execute_at(
        &self,
        engine: &Engine,
        q: &[f64],
        cancel: Cancel<'_>,
        place: Place,
    ) -> Result<Vec<f64>> {
        let len = self.batch * self.stride();
        if self.lanes_serve() && self.model.nq() > 0 {
            // Not zeroed first: the lane kernels write every value of their rows, and
            // zeroing the buffer (serially, before the pool starts) cost a tenth of a
            // batch FK + Jacobian.
            let mut out = Vec::with_capacity(len);
            // Debug builds: every slot starts as a NaN no kernel writes (outputs are
            // finite), checked after the batch, so a kernel that leaves a value
            // unwritten fails every debug-built test and batch instead of reading
            // uninitialised memory.
            #[cfg(debug_assertions)]
            out.spare_capacity_mut()[..len].fill(MaybeUninit::new(f64::from_bits(UNWRITTEN)));
            engine.run_groups(
                &self.model,
                q,
                &mut out.spare_capacity_mut()[..len],
                self.stride(),
                LANES,
                place,
                cancel,
                |ws, _, qs, os| {
                    self.run_lanes(ws, qs, os);
                    Ok(())
                },
            )?;
            // SAFETY: `run_groups` returned Ok, so `run_lanes` ran on every group of
            // configurations, and it writes each configuration's whole stride (the FK
            // poses, 16 values a frame, and the Jacobian rows, n values a row: the
            // stride of a plan that `lanes_serve`). Checked value by value against
            // `run_one` by `lane_batches_are_bit_identical_to_one_at_a_time`.
            unsafe { out.set_len(len) };
            #[cfg(debug_assertions)]
            if let Some(i) = out.iter().position(|v| v.to_bits() == UNWRITTEN) {
                let s = self.stride();
                panic!(
                    "the lane kernels left out[{i}] unwritten (configuration {}, slot {} of a {s}-value row)",
                    i / s,
                    i % s
                );
            }
            return Ok(out);
        }
        let mut out = vec![0.0; len];
        engine.run_groups(
            &self.model,
            q,
            &mut out,
            self.stride(),
            1,
            place,
            cancel,
            |ws, b, qb, ob| self.run_one(ws, b, qb, ob),
        )?;
        Ok(out)
    }

    /// Splits the flat output into the response parts.
    pub(super) fn unpack(
        &self,
        entry: &ModelEntry,
        batched: bool,
        out: Vec<f64>,
    ) -> ComputeResponse {
        let model = &*self.model;
        let n = model.nv();
        let v_names = model.v_names();
        let stride = self.stride();
        let l = &self.layout;
        let mut whole = Some(out);
        let mut part = |slot: std::ops::Range<usize>| -> Vec<f64> {
            // A part that is the whole row (e.g. an FK-only request): the buffer as it is.
            if slot.start == 0
                && slot.end == stride
                && let Some(all) = whole.take()
            {
                return all;
            }
            let out = whole.as_deref().unwrap_or_default();
            let mut v = Vec::with_capacity(self.batch * slot.len());
            for row in out.chunks_exact(stride.max(1)) {
                v.extend_from_slice(&row[slot.clone()]);
            }
            v
        };
        let names = |ids: &[usize]| -> Vec<String> {
            ids.iter().map(|&f| model.frames[f].name.clone()).collect()
        };
        let fk = self.fk.as_ref().map(|frames| {
            let mut poses = part(l.fk.clone());
            let mut frames = &frames[..];
            let mut relative_to = None;
            if let Some((k, appended)) = self.fk_relative {
                poses = relative_poses(&poses, frames.len(), k, appended);
                relative_to = Some(model.frames[frames[k]].name.clone());
                if appended {
                    frames = &frames[..frames.len() - 1];
                }
            }
            FkOut {
                frames: names(frames),
                poses: self.fk_format.from_matrices(poses),
                format: self.fk_format,
                relative_to,
            }
        });
        let jacobian = self.jac.as_ref().map(|jp| JacobianOut {
            frame: model.frames[jp.frame].name.clone(),
            reference: Axes::of(jp.reference, model),
            rows: jp.rows.names(),
            columns: v_names.clone(),
            jacobians: part(l.jacobian.clone()),
        });
        let frame_velocity = self.fvel.as_ref().map(|fp| FrameVelocityOut {
            frames: names(&fp.frames),
            reference: Axes::of(fp.reference, model),
            twists: part(l.frame_velocity.clone()),
        });
        let out: &[f64] = whole.as_deref().unwrap_or_default();
        let inverse_velocity = self.vel.as_ref().map(|vp| {
            let mut v = VelocityOut {
                frames: names(&vp.frames),
                joint_names: v_names.clone(),
                group: vp.group.clone(),
                rows: if vp.frames.len() == 1 {
                    vp.rows.names()
                } else {
                    vp.frames
                        .iter()
                        .flat_map(|&f| {
                            vp.rows
                                .names()
                                .into_iter()
                                .map(move |r| format!("{}.{r}", model.frames[f].name))
                        })
                        .collect()
                },
                qdot: Vec::with_capacity(self.batch * n),
                rank: Vec::with_capacity(self.batch),
                sigma_min: Vec::with_capacity(self.batch),
                damping: vp.opts.adaptive.map_or(vp.opts.damping, |a| a.max),
                residual: Vec::with_capacity(self.batch),
                applied_damping: vp.opts.adaptive.map(|_| Vec::with_capacity(self.batch)),
                scale: vp
                    .velocity_limits
                    .as_ref()
                    .map(|_| Vec::with_capacity(self.batch)),
                limiting_joint: vp
                    .velocity_limits
                    .as_ref()
                    .map(|_| Vec::with_capacity(self.batch)),
            };
            for row in out.chunks_exact(stride) {
                let (qdot, rest) = row[l.velocity.clone()].split_at(n);
                v.qdot.extend_from_slice(qdot);
                let r = VelocityRow::read(rest);
                v.rank.push(u32::try_from(r.rank).unwrap_or(u32::MAX));
                v.sigma_min.push(r.sigma_min);
                v.residual.push(r.residual);
                if let Some(d) = v.applied_damping.as_mut() {
                    d.push(r.damping);
                }
                if let Some(s) = v.scale.as_mut() {
                    s.push(r.scale);
                }
                if let Some(j) = v.limiting_joint.as_mut() {
                    j.push(r.limiting_joint.map(|k| v_names[k].clone()));
                }
            }
            v
        });
        let singularity = self.sing.as_ref().map(|sp| {
            let m = sp.jac.rows.len();
            let k = m.min(n);
            let mut s = SingularityOut {
                frame: model.frames[sp.jac.frame].name.clone(),
                rows: sp.jac.rows.names(),
                k,
                singular_values: Vec::with_capacity(self.batch * k),
                manipulability: Vec::with_capacity(self.batch),
                condition_number: Vec::with_capacity(self.batch),
                determinant: (m == n).then(|| Vec::with_capacity(self.batch)),
                singular: Vec::with_capacity(self.batch),
                lost_direction: Vec::with_capacity(self.batch * m),
                null_motion: Vec::with_capacity(self.batch * n),
                threshold: sp.threshold,
                manipulability_gradient: sp.gradient.then(|| Vec::with_capacity(self.batch * n)),
                ellipsoid_axes: sp
                    .ellipsoids
                    .then(|| Vec::with_capacity(self.batch * k * m)),
            };
            let slots = SingularityRow::of(sp, n);
            for row in out.chunks_exact(stride) {
                slots.read_into(&row[l.singularity.clone()], &mut s);
            }
            s
        });
        let static_torque = self.torque.as_ref().map(|tp| {
            let slots = TorqueRow::of(tp, n);
            let joints = &v_names;
            let mut torque = Vec::with_capacity(self.batch * n);
            let mut grav = tp.gravity.map(|_| Vec::with_capacity(self.batch * n));
            let mut payload = tp
                .payload
                .as_ref()
                .map(|_| Vec::with_capacity(self.batch * n));
            let mut limits = tp.limits.as_ref().map(|_| LoadOut {
                load_ratio: Vec::with_capacity(self.batch * n),
                max_load_ratio: Vec::with_capacity(self.batch),
                limiting_joint: Vec::with_capacity(self.batch),
                within_limits: Vec::with_capacity(self.batch),
            });
            let mut capacity = tp.capacity.as_ref().map(|_| CapacityOut {
                payload_capacity: Vec::with_capacity(self.batch),
                capacity_joint: Vec::with_capacity(self.batch),
            });
            for row in out.chunks_exact(stride) {
                let r = &row[l.torque.clone()];
                torque.extend_from_slice(&r[..n]);
                let rest = &r[n..];
                if let Some(g) = grav.as_mut() {
                    g.extend_from_slice(&rest[slots.gravity()]);
                }
                if let Some(p) = payload.as_mut() {
                    p.extend_from_slice(&rest[slots.payload()]);
                }
                if let Some(lo) = limits.as_mut() {
                    let (ratio, tail) = rest[slots.limits()].split_at(n);
                    lo.load_ratio.extend_from_slice(ratio);
                    lo.max_load_ratio.push(tail[0]);
                    lo.limiting_joint
                        .push(joints.get(tail[1] as usize).cloned().unwrap_or_default());
                    lo.within_limits.push(tail[0] <= 1.0);
                }
                if let Some(c) = capacity.as_mut() {
                    let v = &rest[slots.capacity()];
                    c.payload_capacity.push(v[0]);
                    c.capacity_joint.push(if v[1] < 0.0 {
                        None
                    } else {
                        joints.get(v[1] as usize).cloned()
                    });
                }
            }
            TorqueOut {
                frame: tp
                    .wrench
                    .as_ref()
                    .map(|(f, _, _)| model.frames[*f].name.clone()),
                reference: tp
                    .wrench
                    .as_ref()
                    .map_or(Axes::Base, |(_, r, _)| Axes::of(*r, model)),
                torque,
                gravity_torque: grav,
                gravity: tp.gravity.map(|g| [g.x, g.y, g.z]),
                payload_torque: payload,
                limits,
                capacity,
            }
        });
        let jacobian_derivative = self.jdot.as_ref().map(|dp| {
            let m = dp.jac.rows.len();
            let mut jacobian_derivatives = Vec::with_capacity(self.batch * m * n);
            let mut drift = Vec::with_capacity(self.batch * m);
            for row in out.chunks_exact(stride) {
                let (mat, dr) = row[l.jacobian_derivative.clone()].split_at(m * n);
                jacobian_derivatives.extend_from_slice(mat);
                drift.extend_from_slice(dr);
            }
            JacobianDerivativeOut {
                frame: model.frames[dp.jac.frame].name.clone(),
                reference: Axes::of(dp.jac.reference, model),
                rows: dp.jac.rows.names(),
                columns: v_names.clone(),
                jacobian_derivatives,
                drift,
            }
        });
        ComputeResponse {
            robot: entry.name.clone(),
            robot_id: entry.id.clone(),
            batch: self.batch,
            batched,
            dof: n,
            nq: model.nq(),
            fk,
            jacobian,
            inverse_velocity,
            singularity,
            static_torque,
            frame_velocity,
            jacobian_derivative,
            out_of_limits: self.out_of_limits.0.clone(),
            out_of_limits_total: self.out_of_limits.1,
        }
    }
}

/// B×K poses (4×4 rows first) made relative to the k-th of each configuration's K:
/// T_k⁻¹ T_i for every i (the k-th left out when `drop_k`, which must then be the last).
fn relative_poses(poses: &[f64], per_config: usize, k: usize, drop_k: bool) -> Vec<f64> {
    let kept = per_config - usize::from(drop_k);
    let mut out = Vec::with_capacity(poses.len() / per_config.max(1) * kept * 16);
    let read = |m: &[f64]| {
        crate::math::Pose::new(
            nalgebra::Matrix3::new(m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10]),
            Vector3::new(m[3], m[7], m[11]),
        )
    };
    let mut buf = [0.0; 16];
    for config in poses.chunks_exact(16 * per_config) {
        let inv = read(&config[16 * k..16 * k + 16]).inverse();
        for pose in config.chunks_exact(16).take(kept) {
            inv.mul(&read(pose)).write_row_major(&mut buf);
            out.extend_from_slice(&buf);
        }
    }
    out
}

/// The q values of `q` outside their joints' limits under `mode`: none checked
/// (ignore), listed (the first [`MAX_LIMIT_REPORTS`]) and counted (warn), or the first
/// one refused, naming `q[b][i]`, the joint and its limits (error).
fn limit_check(
    model: &RobotModel,
    q: &Matrix,
    mode: LimitsMode,
) -> Result<(Vec<LimitViolation>, usize)> {
    let mut found = (Vec::new(), 0);
    if mode == LimitsMode::Ignore {
        return Ok(found);
    }
    // (q index, lower, upper, actuated index)
    let limited: Vec<(usize, f64, f64, usize)> = model
        .actuated
        .iter()
        .enumerate()
        .filter(|(_, j)| j.jtype.nq() == 1 && (j.lower.is_finite() || j.upper.is_finite()))
        .map(|(i, j)| (j.q_index, j.lower, j.upper, i))
        .collect();
    if limited.is_empty() {
        return Ok(found);
    }
    for b in 0..q.rows {
        let row = q.row(b);
        for &(i, lower, upper, k) in &limited {
            let v = row[i];
            if v >= lower - LIMIT_SLACK && v <= upper + LIMIT_SLACK {
                continue;
            }
            let joint = &model.actuated[k].name;
            if mode == LimitsMode::Error {
                let field = if q.batched {
                    format!("q[{b}][{i}]")
                } else {
                    format!("q[{i}]")
                };
                return Err(Error::invalid(
                    field,
                    format!(
                        "joint `{joint}` = {v} is outside its limits [{lower}, {upper}]{}; \
                         send `limits: \"warn\"` (or \"ignore\") to compute anyway",
                        degrees_hint(v, lower, upper)
                    ),
                ));
            }
            if found.0.len() < MAX_LIMIT_REPORTS {
                found.0.push(LimitViolation {
                    configuration: b,
                    joint: joint.clone(),
                    value: v,
                    lower,
                    upper,
                });
            }
            found.1 += 1;
        }
    }
    Ok(found)
}

/// Every ball's quaternion in every row of `q` (nq columns) within
/// [`crate::model::Q_QUATERNION_NORM_TOLERANCE`] of unit norm, else an error naming
/// `field[b][i]` (`field[i]` for one configuration), i its `qw` entry, and the joint.
/// (The quaternions are normalised before the kernels run: [`normalize_rows`].)
pub(super) fn check_quaternions(model: &RobotModel, q: &Matrix, field: &str) -> Result<()> {
    if !model.has_ball() {
        return Ok(());
    }
    for b in 0..q.rows {
        let name = if q.batched || q.rows > 1 {
            format!("{field}[{b}]")
        } else {
            field.to_string()
        };
        if let Err(Error::InvalidArgument { field: f, message }) =
            model.check_quaternions(&name, q.row(b))
        {
            // `name[i..i+4]` → `name[i]` (its qw), the range kept in the message.
            let at = f.rsplit_once('[').map_or(f.as_str(), |(head, _)| head);
            let i = f
                .rsplit_once('[')
                .and_then(|(_, t)| t.split("..").next())
                .unwrap_or("0");
            return Err(Error::invalid(
                format!("{at}[{i}]"),
                format!("{message}; entries {f} are [qw, qx, qy, qz]"),
            ));
        }
    }
    Ok(())
}

/// Normalises every ball's quaternion in each configuration of `q` (B·nq values).
pub(super) fn normalize_rows(model: &RobotModel, q: &mut [f64]) {
    if model.has_ball() {
        for row in q.chunks_exact_mut(model.nq()) {
            model.normalize_quaternions(row);
        }
    }
}

/// `" (q is in radians: v° would be x rad, within them)"` when a value read as degrees
/// falls within the limits, else `""`.
fn degrees_hint(v: f64, lower: f64, upper: f64) -> String {
    let rad = v.to_radians();
    if v.abs() > std::f64::consts::TAU && (lower..=upper).contains(&rad) {
        format!(" (q is in radians: {v}° would be {rad:.6} rad, within them)")
    } else {
        String::new()
    }
}

/// The bits debug builds fill the lane kernels' output with before a batch (a NaN
/// payload no computation produces), to check that every value was written.
#[cfg(debug_assertions)]
const UNWRITTEN: u64 = 0x7ff4_dead_beef_0bad;

/// Where each part of a [`Plan`] sits in a configuration's output row.
#[derive(Debug, Clone, Default)]
struct RowLayout {
    fk: Range<usize>,
    jacobian: Range<usize>,
    velocity: Range<usize>,
    singularity: Range<usize>,
    torque: Range<usize>,
    frame_velocity: Range<usize>,
    jacobian_derivative: Range<usize>,
    /// The row's length.
    stride: usize,
}

impl RowLayout {
    /// The parts one after another, from their lengths ([`Plan::sizes`]).
    fn of(
        [
            fk,
            jacobian,
            velocity,
            singularity,
            torque,
            frame_velocity,
            jacobian_derivative,
        ]: [usize; 7],
    ) -> Self {
        let mut at = 0;
        let mut next = |len: usize| {
            let r = at..at + len;
            at += len;
            r
        };
        Self {
            fk: next(fk),
            jacobian: next(jacobian),
            velocity: next(velocity),
            singularity: next(singularity),
            torque: next(torque),
            frame_velocity: next(frame_velocity),
            jacobian_derivative: next(jacobian_derivative),
            stride: at,
        }
    }
}

/// The velocity part of a row after its n joint velocities: the report's numbers,
/// the rank and the limiting joint as exact small integers in an f64 (−1: none). The
/// one place they are written and read back.
struct VelocityRow;

impl VelocityRow {
    /// n joint velocities, then rank, σ_min, residual, λ, scale, limiting joint.
    const fn len(n: usize) -> usize {
        n + 6
    }

    fn write(dst: &mut [f64], rep: &VelocityReport) {
        dst[0] = rep.rank as f64;
        dst[1] = rep.sigma_min;
        dst[2] = rep.residual;
        dst[3] = rep.damping;
        dst[4] = rep.scale;
        dst[5] = rep.limiting_joint.map_or(-1.0, |k| k as f64);
    }

    fn read(src: &[f64]) -> VelocityReport {
        VelocityReport {
            rank: src[0] as usize,
            sigma_min: src[1],
            residual: src[2],
            damping: src[3],
            scale: src[4],
            limiting_joint: (src[5] >= 0.0).then_some(src[5] as usize),
        }
    }
}

/// The singularity part of a row for an m×n Jacobian (k = min(m, n)):
/// k singular values, manipulability, condition number, determinant (0 when J is
/// not square: the answer then has none), `singular` as 0 or 1, the lost direction
/// (m), the null motion (n), with `ellipsoids` the axes (k·m), with `gradient` ∂w/∂q
/// (n). The one place they are written and read back.
struct SingularityRow {
    m: usize,
    n: usize,
    k: usize,
    gradient: bool,
    ellipsoids: bool,
}

impl SingularityRow {
    fn of(sp: &SingPlan, n: usize) -> Self {
        let m = sp.jac.rows.len();
        Self {
            m,
            n,
            k: m.min(n),
            gradient: sp.gradient,
            ellipsoids: sp.ellipsoids,
        }
    }

    /// Where the ellipsoid axes start.
    fn axes_at(&self) -> usize {
        self.k + 4 + self.m + self.n
    }

    /// Where the gradient starts.
    fn gradient_at(&self) -> usize {
        self.axes_at() + if self.ellipsoids { self.k * self.m } else { 0 }
    }

    fn len(&self) -> usize {
        self.gradient_at() + if self.gradient { self.n } else { 0 }
    }

    /// Where the gradient goes (n values; empty without `gradient`).
    fn gradient_mut<'a>(&self, dst: &'a mut [f64]) -> &'a mut [f64] {
        &mut dst[self.gradient_at()..]
    }

    fn write(&self, dst: &mut [f64], rep: &SingularityReport) {
        let k = self.k;
        dst[..k].copy_from_slice(&rep.singular_values);
        dst[k] = rep.manipulability;
        dst[k + 1] = rep.condition_number;
        dst[k + 2] = rep.determinant.unwrap_or(0.0);
        dst[k + 3] = f64::from(u8::from(rep.singular));
        dst[k + 4..k + 4 + self.m].copy_from_slice(&rep.lost_direction);
        dst[k + 4 + self.m..self.axes_at()].copy_from_slice(&rep.null_motion);
        if self.ellipsoids {
            dst[self.axes_at()..self.gradient_at()].copy_from_slice(&rep.axes);
        }
    }

    fn read_into(&self, src: &[f64], s: &mut SingularityOut) {
        let k = self.k;
        s.singular_values.extend_from_slice(&src[..k]);
        s.manipulability.push(src[k]);
        s.condition_number.push(src[k + 1]);
        if let Some(d) = s.determinant.as_mut() {
            d.push(src[k + 2]);
        }
        s.singular.push(src[k + 3] != 0.0);
        s.lost_direction
            .extend_from_slice(&src[k + 4..k + 4 + self.m]);
        s.null_motion
            .extend_from_slice(&src[k + 4 + self.m..self.axes_at()]);
        if let Some(a) = s.ellipsoid_axes.as_mut() {
            a.extend_from_slice(&src[self.axes_at()..self.gradient_at()]);
        }
        if let Some(g) = s.manipulability_gradient.as_mut() {
            g.extend_from_slice(&src[self.gradient_at()..self.len()]);
        }
    }
}

/// The static-torque part of a row after its n torques: τ_g (n, with gravity), τ_p
/// (n, with a payload), the load ratios (n), their largest and its joint index (with
/// limits), the payload capacity and its joint index (−1 when unbounded). The one
/// place their offsets (within the row after τ) are defined.
struct TorqueRow {
    n: usize,
    gravity: bool,
    payload: bool,
    limits: bool,
    capacity: bool,
}

impl TorqueRow {
    fn of(tp: &TorquePlan, n: usize) -> Self {
        Self {
            n,
            gravity: tp.gravity.is_some(),
            payload: tp.payload.is_some(),
            limits: tp.limits.is_some(),
            capacity: tp.capacity.is_some(),
        }
    }

    /// The lengths of the slots after τ: gravity, payload, limits, capacity.
    fn lens(&self) -> [usize; 4] {
        let n = self.n;
        [
            if self.gravity { n } else { 0 },
            if self.payload { n } else { 0 },
            if self.limits { n + 2 } else { 0 },
            if self.capacity { 2 } else { 0 },
        ]
    }

    fn slot(&self, k: usize) -> Range<usize> {
        let lens = self.lens();
        let start: usize = lens[..k].iter().sum();
        start..start + lens[k]
    }

    /// The whole part's length, τ included.
    fn len(&self) -> usize {
        self.n + self.lens().iter().sum::<usize>()
    }

    fn gravity(&self) -> Range<usize> {
        self.slot(0)
    }

    fn payload(&self) -> Range<usize> {
        self.slot(1)
    }

    fn limits(&self) -> Range<usize> {
        self.slot(2)
    }

    fn capacity(&self) -> Range<usize> {
        self.slot(3)
    }
}

/// Writes `vals` into the output slots `dst` (`dst.len() == vals.len()`).
#[inline(always)]
fn put(dst: &mut [MaybeUninit<f64>], vals: &[f64]) {
    for (d, &v) in dst.iter_mut().zip(vals) {
        d.write(v);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{ModelFormat, load_model_file};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn bundled() -> Vec<(String, RobotModel)> {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("robots");
        let mut paths: Vec<_> = std::fs::read_dir(dir)
            .expect("robots/")
            .map(|e| e.expect("entry").path())
            .filter(|p| ModelFormat::from_path(p).is_some())
            .collect();
        paths.sort();
        paths
            .iter()
            .map(|p| {
                let m = load_model_file(p).expect("bundled model");
                (p.display().to_string(), m)
            })
            .collect()
    }

    /// The lane kernels (four configurations side by side) give the bits of the
    /// one-configuration path, for every bundled robot, every frame, both
    /// references, a point offset and reduced rows, and a batch that is not a
    /// multiple of four (a partial last group) spread over two workers.
    #[test]
    fn lane_batches_are_bit_identical_to_one_at_a_time() {
        let engine = Engine::new(2).expect("engine");
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for (name, model) in bundled() {
            let model = Arc::new(model);
            let n = model.dof();
            let b = 203;
            let qs: Vec<f64> = (0..b * n).map(|_| rng.random_range(-4.0..4.0)).collect();
            let frames: Vec<String> = model.frames.iter().map(|f| f.name.clone()).collect();
            let tip = model.frames[model.tips[0]].name.clone();
            let mid = model.frames[model.frames.len() / 2].name.clone();
            for (reference, rows, point) in [
                ("base", None, None),
                ("frame", None, Some(vec![0.1, -0.2, 0.3])),
                ("base", Some(vec!["vz".to_string(), "wx".to_string()]), None),
                (mid.as_str(), None, Some(vec![0.0, 0.1, 0.0])),
            ] {
                let req = ComputeRequest {
                    q: Some(Matrix::batch("q", qs.clone(), b).expect("q")),
                    fk: Some(FkSpec {
                        frames: Some(frames.clone()),
                        ..Default::default()
                    }),
                    jacobian: Some(JacobianSpec {
                        frame: Some(tip.clone()),
                        reference: Axes::parse(reference),
                        rows: rows_from(rows.as_deref()).expect("rows"),
                        point,
                    }),
                    ..Default::default()
                };
                let plan = Plan::resolve(model.clone(), &req).expect("plan");
                assert!(plan.lanes_serve());
                let lanes = plan
                    .execute(&engine, &qs, Cancel::default())
                    .expect("lanes");
                let stride = plan.stride();
                let mut ws = Workspace::new(&model);
                let mut one = vec![0.0; stride];
                for i in 0..b {
                    plan.run_one(&mut ws, i, &qs[i * n..(i + 1) * n], &mut one)
                        .expect("one");
                    let got = &lanes[i * stride..(i + 1) * stride];
                    let same = got
                        .iter()
                        .zip(&one)
                        .all(|(a, b)| a.to_bits() == b.to_bits());
                    assert!(same, "{name} {reference} config {i}");
                }
            }
        }
    }
}
