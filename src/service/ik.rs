//! Batched position inverse kinematics: the typed request, its checks, the run over the
//! CPU pool ([`crate::algo::ik::solve`] per target) and the typed answer.

use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;

use super::request::{Matrix, PoseFormat, default_seed, joints_by_name};
use crate::algo::ik::{self, IkOptions, IkOutcome, IkSolver, IkTask, Select};
use crate::algo::jacobian::RowSet;
use crate::batch::Cancel;
use crate::error::{Error, Result};
use crate::math::Pose;
use crate::registry::ModelEntry;
use crate::workspace::Workspace;

/// Most iterations per attempt a request may ask for.
pub const MAX_ITERATIONS_CAP: u32 = 1000;
/// Most attempts per target a request may ask for.
pub const MAX_ATTEMPTS_CAP: u32 = 1000;
/// Most solutions per target a request may ask for.
pub const MAX_SOLUTIONS_CAP: u32 = 16;
/// Default step limit between neighbouring targets of a trajectory (rad or m, per joint).
pub const DEFAULT_TRAJECTORY_STEP: f64 = 0.5;
/// A quaternion whose norm is within this of 1 is normalised; a farther one is refused.
pub use crate::math::QUATERNION_NORM_TOLERANCE;
/// Tolerance of a target rotation's orthonormality and determinant (the one of
/// [`Pose::from_rows`]).
pub use crate::math::ROTATION_TOLERANCE;

/// An IK request as a transport decoded it.
#[derive(Debug, Clone, PartialEq)]
pub struct IkRequest {
    /// B targets (rows) × F poses of `format.width()` values each, frame-major within
    /// a row. `batched` false: a single target (B = 1), answered unbatched.
    pub targets: Matrix,
    /// How the poses are written.
    pub format: PoseFormat,
    /// The F frames (empty = the single tip).
    pub frames: Vec<String>,
    /// Rows of each frame's error that must match.
    pub rows: RowSet,
    /// Position tolerance (m); absent = 1e-6.
    pub position_tolerance: Option<f64>,
    /// Orientation tolerance (rad); absent = 1e-6.
    pub orientation_tolerance: Option<f64>,
    /// Seeds: one n-row for every target or B rows (columns: `seed_joint_names`, else
    /// q order); absent = `seed_fill_from`, else the middle of each joint's limits (0
    /// for an unlimited joint).
    pub seeds: Option<Matrix>,
    /// The joints of the seeds' columns, in order (a subset: the others come from
    /// `seed_fill_from`).
    pub seed_joint_names: Option<Vec<String>>,
    /// A named state: the seed of every target when `seeds` is absent, else the
    /// values of the joints `seed_joint_names` leaves out (absent = `middle`).
    pub seed_fill_from: Option<String>,
    /// A planning group of the model's SRDF: its tip is the frame when none is given,
    /// and only its joints move (the others keep the seed's values).
    pub group: Option<String>,
    /// Iterations per attempt.
    pub max_iterations: Option<u32>,
    /// Attempts per target.
    pub max_attempts: Option<u32>,
    /// Seed of the restarts.
    pub rng_seed: Option<u64>,
    /// Distinct solutions per target (k).
    pub solutions: Option<u32>,
    /// Ranking of the solutions.
    pub select: Select,
    /// The targets are a path: each is seeded from the previous solution.
    pub trajectory: bool,
    /// Step limit between neighbouring targets of a trajectory.
    pub max_step: Option<f64>,
    /// A floating base (free-flyer) moves with the joints (`base: "free"`); false (the
    /// default, `"fixed"`): its six velocity entries are held, so the base keeps the
    /// seed's pose. Refused as true on a robot without a floating base.
    pub free_base: bool,
}

/// The velocity range (6 entries) of the model's floating base: a free-flyer at the
/// root (`j/x`, `j/y`, `j/z` prismatic, then the ball `j`, attached to the base frame),
/// as `floating_base: true`, a URDF `floating` root joint or an MJCF `free` joint make.
pub fn floating_base_v(model: &crate::model::RobotModel) -> Option<std::ops::Range<usize>> {
    let a = &model.actuated;
    let ball = a.get(3)?;
    let named = |k: usize, c: &str| a[k].name == format!("{}/{c}", ball.name);
    let root = model.joints.first().is_some_and(|j| j.parent.is_none());
    (ball.jtype == crate::model::JointType::Ball
        && root
        && a[0].v_index == 0
        && named(0, "x")
        && named(1, "y")
        && named(2, "z"))
    .then_some(0..6)
}

/// Parses an IK request's `base`: `"fixed"` (absent, the default) or `"free"`.
pub fn parse_base(s: Option<&str>) -> Result<bool> {
    match s {
        None | Some("" | "fixed") => Ok(false),
        Some("free") => Ok(true),
        Some(other) => Err(Error::invalid(
            "base",
            format!("`{other}` is not a base mode; use \"fixed\" (the default) or \"free\""),
        )),
    }
}

/// The answer: one outcome per target.
#[derive(Debug, Clone, PartialEq)]
pub struct IkResponse {
    /// Robot name.
    pub robot: String,
    /// Robot id.
    pub robot_id: String,
    /// False for a single target.
    pub batched: bool,
    /// nq: the length of each q (the joints' count in a model without ball joints).
    pub dof: usize,
    /// The frames solved for.
    pub frames: Vec<String>,
    /// The planning group whose joints moved, when the request named one.
    pub group: Option<String>,
    /// The names of each q's entries, in order ([`crate::model::RobotModel::q_names`]).
    pub joint_names: Vec<String>,
    /// Rows that had to match.
    pub rows: Vec<String>,
    /// Tolerances used (m, rad).
    pub position_tolerance: f64,
    /// See `position_tolerance`.
    pub orientation_tolerance: f64,
    /// k: solutions asked for per target.
    pub solutions_per_target: usize,
    /// One per target, in order.
    pub targets: Vec<IkOutcome>,
}

/// A request checked against its model, ready to run.
pub(super) struct IkPlan {
    entry: Arc<ModelEntry>,
    task: IkTask,
    group: Option<String>,
    /// B × F poses.
    poses: Vec<Pose>,
    /// B × n seeds.
    seeds: Vec<f64>,
    opts: IkOptions,
    trajectory: bool,
    step: f64,
    batched: bool,
}

fn positive(field: &str, v: Option<f64>, default: f64) -> Result<f64> {
    match v {
        None => Ok(default),
        Some(x) if x.is_finite() && x > 0.0 => Ok(x),
        Some(x) => Err(Error::invalid(
            field,
            format!("{x} must be a finite number > 0"),
        )),
    }
}

fn capped(field: &str, v: Option<u32>, default: usize, cap: u32) -> Result<usize> {
    match v {
        None => Ok(default),
        Some(0) => Err(Error::invalid(field, "must be at least 1")),
        Some(x) if x > cap => Err(Error::invalid(field, format!("{x} exceeds the cap {cap}"))),
        Some(x) => Ok(x as usize),
    }
}

/// Reads one target pose; `field` names it in errors (`targets[3][1]`).
pub(super) fn read_pose(v: &[f64], format: PoseFormat, field: &str) -> Result<Pose> {
    match format {
        PoseFormat::Matrix => {
            let rows: [[f64; 4]; 4] =
                std::array::from_fn(|r| std::array::from_fn(|c| v[4 * r + c]));
            if rows[3] != [0.0, 0.0, 0.0, 1.0] {
                return Err(Error::invalid(
                    field,
                    format!("the bottom row is {:?}, not [0, 0, 0, 1]", rows[3]),
                ));
            }
            Pose::from_rows(&rows).ok_or_else(|| {
                Error::invalid(
                    field,
                    format!(
                        "the upper-left 3×3 block is not a rotation (orthonormal with det +1, \
                         within {ROTATION_TOLERANCE})"
                    ),
                )
            })
        }
        PoseFormat::XyzQuat => {
            let v: [f64; 7] = std::array::from_fn(|i| v[i]);
            Pose::from_xyz_quat(&v).map_err(|norm| {
                Error::invalid(
                    field,
                    format!(
                        "the quaternion [w, x, y, z] has norm {norm}, not 1 (within \
                         {QUATERNION_NORM_TOLERANCE}; smaller deviations are normalised)"
                    ),
                )
            })
        }
    }
}

/// The seeds in q order: `seeds` (columns `seed_joint_names`, the joints it leaves out
/// from `seed_fill_from`, else `middle`), or the state `seed_fill_from` alone; `None` =
/// the default seed. Errors name the seed fields.
fn seed_matrix(
    model: &crate::model::RobotModel,
    seeds: Option<Matrix>,
    names: Option<Vec<String>>,
    fill_from: Option<String>,
) -> Result<Option<Matrix>> {
    let rename = |e: Error| match e {
        Error::InvalidArgument { field, message } => {
            let field = if field == "q" {
                "seeds".to_string()
            } else if let Some(rest) = field.strip_prefix("joint_names") {
                format!("seed_joint_names{rest}")
            } else if field == "fill_from" {
                "seed_fill_from".to_string()
            } else {
                field
            };
            Error::InvalidArgument { field, message }
        }
        other => other,
    };
    match (seeds, names, fill_from) {
        (None, Some(_), _) => Err(Error::invalid(
            "seed_joint_names",
            "names the columns of `seeds`: give seeds too",
        )),
        (None, None, None) => Ok(None),
        (None, None, Some(state)) => {
            joints_by_name(model, Matrix::vector(Vec::new()), &[], Some(&state))
                .map(Some)
                .map_err(rename)
        }
        (Some(s), Some(names), fill) => {
            joints_by_name(model, s, &names, Some(fill.as_deref().unwrap_or("middle")))
                .map(Some)
                .map_err(rename)
        }
        (Some(_), None, Some(state)) => Err(Error::invalid(
            "seed_fill_from",
            format!(
                "`{state}` fills the joints `seed_joint_names` leaves out: give \
                 seed_joint_names too, or leave out seeds to start from the state"
            ),
        )),
        (Some(s), None, None) => Ok(Some(s)),
    }
}

impl IkPlan {
    /// Checks `req` against the model of `entry`.
    pub(super) fn resolve(entry: Arc<ModelEntry>, req: IkRequest) -> Result<Self> {
        let model = &entry.model;
        let n = model.nq();
        let super::plan::GroupTask {
            frames,
            movable,
            group: group_name,
        } = super::plan::group_task(model, req.group.as_deref(), &req.frames)?;
        let mut movable = movable.unwrap_or_default();
        match (floating_base_v(model), req.free_base) {
            (Some(base), false) => {
                if movable.is_empty() {
                    movable = vec![true; model.nv()];
                }
                movable[base].fill(false);
                let moves_a_frame = frames.iter().any(|&f| {
                    model.support(f).any(|k| {
                        let j = &model.joints[k];
                        movable[j.v_index] && j.multiplier != 0.0
                    })
                });
                if !moves_a_frame {
                    return Err(Error::invalid(
                        "base",
                        "with the base fixed (the default) no joint moves the frames: \
                         send `base: \"free\"` to move the floating base",
                    ));
                }
            }
            (None, true) => {
                return Err(Error::invalid(
                    "base",
                    format!(
                        "robot `{}` has no floating base to free (upload it with \
                         `floating_base: true`)",
                        model.name
                    ),
                ));
            }
            _ => {}
        }
        let f = frames.len();
        let width = req.format.width();
        let t = &req.targets;
        t.check_finite("targets")?;
        if t.cols != f * width {
            return Err(Error::SizeMismatch {
                field: if t.batched {
                    "targets[0]".into()
                } else {
                    "targets".into()
                },
                expected: f * width,
                got: t.cols,
            });
        }
        let b = t.rows;
        let mut poses = Vec::with_capacity(b * f);
        for r in 0..b {
            for k in 0..f {
                let field = match (t.batched, f > 1) {
                    (true, true) => format!("targets[{r}][{k}]"),
                    (true, false) => format!("targets[{r}]"),
                    (false, true) => format!("targets[{k}]"),
                    (false, false) => "targets".into(),
                };
                let v = &t.row(r)[k * width..(k + 1) * width];
                poses.push(read_pose(v, req.format, &field)?);
            }
        }
        let seeds = match seed_matrix(model, req.seeds, req.seed_joint_names, req.seed_fill_from)? {
            None => default_seed(model).repeat(b),
            Some(s) => {
                s.check_per_config("seeds", n, b)
                    .map_err(|e| super::plan::per_q(model, e))?;
                super::plan::check_quaternions(model, &s, "seeds")?;
                let mut seeds: Vec<f64> = (0..b).flat_map(|r| s.for_config(r).to_vec()).collect();
                super::plan::normalize_rows(model, &mut seeds);
                seeds
            }
        };
        let opts = IkOptions {
            position_tolerance: positive(
                "tolerance.position",
                req.position_tolerance,
                ik::DEFAULT_POSITION_TOLERANCE,
            )?,
            orientation_tolerance: positive(
                "tolerance.orientation",
                req.orientation_tolerance,
                ik::DEFAULT_ORIENTATION_TOLERANCE,
            )?,
            max_iterations: capped(
                "max_iterations",
                req.max_iterations,
                ik::DEFAULT_MAX_ITERATIONS,
                MAX_ITERATIONS_CAP,
            )?,
            max_attempts: capped(
                "max_attempts",
                req.max_attempts,
                ik::DEFAULT_MAX_ATTEMPTS,
                MAX_ATTEMPTS_CAP,
            )?,
            solutions: capped("solutions", req.solutions, 1, MAX_SOLUTIONS_CAP)?,
            select: req.select,
            min_distance: ik::DEFAULT_MIN_DISTANCE,
            rng_seed: req.rng_seed.unwrap_or(0),
            max_step: None,
        };
        if req.max_step.is_some() && !req.trajectory {
            return Err(Error::invalid(
                "max_step",
                "applies only with `trajectory: true`",
            ));
        }
        let step = positive("max_step", req.max_step, DEFAULT_TRAJECTORY_STEP)?;
        Ok(Self {
            entry,
            task: IkTask {
                frames,
                rows: req.rows,
                movable,
            },
            group: group_name,
            poses,
            seeds,
            opts,
            trajectory: req.trajectory,
            step,
            batched: t.batched,
        })
    }

    /// Number of targets.
    pub(super) fn batch(&self) -> usize {
        self.seeds.len() / self.entry.model.nq().max(1)
    }

    /// Solves every target (in parallel unless a trajectory) on the calling pool;
    /// stops with [`Error::DeadlineExceeded`] once `cancel` fires (checked before every
    /// attempt of every target).
    pub(super) fn run(&self, cancel: Cancel<'_>) -> Result<IkResponse> {
        let model = &self.entry.model;
        let n = model.nq();
        let f = self.task.frames.len();
        let b = self.batch();
        let done = AtomicUsize::new(0);
        let stopped = || cancel.stopped();
        let stop_error = || Error::DeadlineExceeded {
            done: done.load(Ordering::Relaxed),
            total: b,
        };
        let targets: Vec<IkOutcome> = if self.trajectory {
            let mut ws = Workspace::new(model);
            let mut solver = IkSolver::new(model, &self.task);
            // From the second target on, seeded from the previous solution within the
            // step limit.
            let stepped = IkOptions {
                max_step: Some(self.step),
                ..self.opts.clone()
            };
            let mut out: Vec<IkOutcome> = Vec::with_capacity(b);
            for i in 0..b {
                let (seed, opts) = match out.last().filter(|o| o.converged) {
                    Some(p) => (p.solutions[0].q.as_slice(), &stepped),
                    None => (&self.seeds[i * n..(i + 1) * n], &self.opts),
                };
                let poses = &self.poses[i * f..(i + 1) * f];
                let stream = ik::restart_stream(poses, seed);
                let o = solver
                    .solve(&mut ws, poses, seed, opts, stream, &stopped)
                    .ok_or_else(stop_error)?;
                done.fetch_add(1, Ordering::Relaxed);
                out.push(o);
            }
            out
        } else {
            (0..b)
                .into_par_iter()
                .map_init(
                    || (Workspace::new(model), IkSolver::new(model, &self.task)),
                    |(ws, solver), i| {
                        let poses = &self.poses[i * f..(i + 1) * f];
                        let seed = &self.seeds[i * n..(i + 1) * n];
                        let stream = ik::restart_stream(poses, seed);
                        let o = solver
                            .solve(ws, poses, seed, &self.opts, stream, &stopped)
                            .ok_or_else(stop_error)?;
                        done.fetch_add(1, Ordering::Relaxed);
                        Ok(o)
                    },
                )
                .collect::<Result<Vec<_>>>()?
        };
        Ok(IkResponse {
            robot: self.entry.name.clone(),
            robot_id: self.entry.id.clone(),
            batched: self.batched,
            dof: n,
            joint_names: model.q_names(),
            group: self.group.clone(),
            frames: self
                .task
                .frames
                .iter()
                .map(|&k| model.frames[k].name.clone())
                .collect(),
            rows: self.task.rows.names(),
            position_tolerance: self.opts.position_tolerance,
            orientation_tolerance: self.opts.orientation_tolerance,
            solutions_per_target: self.opts.solutions,
            targets,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{LoadOptions, ModelFormat, parse_model_with};

    /// The floating base IK can hold: a free-flyer at the root (`floating_base`, a URDF
    /// `floating` root joint, an MJCF `free` joint), not an inner one nor a ball.
    #[test]
    fn floating_bases_are_recognised() {
        let urdf = r#"<robot name="r"><link name="a"/><link name="b"/><link name="c"/>
          <joint name="j" type="floating"><parent link="a"/><child link="b"/></joint>
          <joint name="k" type="continuous"><parent link="b"/><child link="c"/></joint></robot>"#;
        let m = parse_model_with(ModelFormat::Urdf, urdf, &LoadOptions::default()).expect("urdf");
        assert_eq!(floating_base_v(&m), Some(0..6));
        let float = LoadOptions {
            floating_base: true,
        };
        let fixed = urdf.replace(r#"type="floating""#, r#"type="fixed""#);
        let m = parse_model_with(ModelFormat::Urdf, &fixed, &float).expect("urdf");
        assert_eq!(floating_base_v(&m), Some(0..6));
        assert_eq!(
            m.unlimitable_v(),
            [true, true, true, true, true, true, false]
        );
        let m = parse_model_with(ModelFormat::Urdf, &fixed, &LoadOptions::default()).expect("urdf");
        assert_eq!(floating_base_v(&m), None);
        let mjcf = r#"<mujoco><worldbody><body name="torso"><freejoint name="root"/>
          <body name="arm"><joint name="sh" type="ball"/><joint name="el" type="hinge"/>
          </body></body></worldbody></mujoco>"#;
        let m = parse_model_with(ModelFormat::Mjcf, mjcf, &LoadOptions::default()).expect("mjcf");
        assert_eq!(floating_base_v(&m), Some(0..6));
        assert_eq!((m.nq(), m.nv()), (12, 10));
        let inner = r#"<mujoco><worldbody><body name="torso"><joint name="sh" type="ball"/>
          </body></worldbody></mujoco>"#;
        let m = parse_model_with(ModelFormat::Mjcf, inner, &LoadOptions::default()).expect("mjcf");
        assert_eq!(floating_base_v(&m), None);
        assert!(parse_base(Some("free")).expect("free"));
        assert!(parse_base(Some("floating")).is_err());
    }
}
