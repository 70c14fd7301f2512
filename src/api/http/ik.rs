//! `POST /v1/robots/{robot}/ik`: batched position inverse kinematics.

use serde_json::Value;

use super::kinematics::encode_off_runtime;
use super::*;
use crate::algo::ik::{IkOutcome, IkSolution, Select};
use crate::service::{IkRequest, IkResponse, Matrix, PoseFormat};

/// Tolerances of an IK request.
#[derive(Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub(super) struct IkTolerance {
    /// Position tolerance (m, > 0); absent = 1e-6.
    position: Option<f64>,
    /// Orientation tolerance (rad, > 0); absent = 1e-6.
    orientation: Option<f64>,
}

/// Position inverse kinematics: joint values that put `frame` (or every frame of
/// `frames`, as one stacked task) at the target poses.
#[derive(Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub(super) struct IkBody {
    /// Target poses `base_from_frame`: one 4×4 matrix (rows first) or one
    /// `[x, y, z, w, qx, qy, qz]` (answered unbatched), or B of them (B×4×4, B×7);
    /// with F `frames`, one more level: (B×)F×4×4 or (B×)F×7, frame-major. A rotation
    /// must be orthonormal with det +1 within 1e-6 and the bottom row exactly
    /// 0 0 0 1; a quaternion's norm must be within 1e-3 of 1 (it is normalised).
    #[schema(value_type = doc::IkTargets)]
    targets: Value,
    /// The frame to place; absent (and no `frames`) = the robot's single tip.
    frame: Option<String>,
    /// Several frames solved together (e.g. both hands), in the order of the targets.
    frames: Option<Vec<String>>,
    /// Rows of each frame's error `[ω; v]` that must match, from wx wy wz vx vy vz;
    /// absent = all six (position only: `["vx", "vy", "vz"]`).
    rows: Option<Vec<String>>,
    /// Tolerances, checked separately.
    tolerance: Option<IkTolerance>,
    /// Start points: one n-vector for every target, or B of them (columns in q order,
    /// or those of `seed_joint_names`); one by name (`{"joint": value, …}`, the others
    /// from `seed_fill_from`); or a named state (`"ready"`, `"middle"`). Values outside
    /// a joint's limits are clamped into them. Absent = `seed_fill_from`, else the
    /// middle of each joint's limits (0 for an unlimited joint).
    seeds: Option<QJson>,
    /// The joints of the seeds' columns, in order: a subset, the others from
    /// `seed_fill_from`.
    seed_joint_names: Option<Vec<String>>,
    /// The named state that gives the joints the seeds leave out (absent = `middle`),
    /// or, without seeds, the seed of every target.
    seed_fill_from: Option<String>,
    /// A planning group of the robot's SRDF (`GET /v1/robots/{robot}` → `groups`): its
    /// tip is the frame when `frame` and `frames` are absent, and only its joints move
    /// (the others keep the seed's values).
    group: Option<String>,
    /// Iterations per attempt (1 … 1000; absent = 15).
    max_iterations: Option<u32>,
    /// Attempts per target: the first from the seed (on an arm with a closed form,
    /// the UR family or a spherical wrist, its solutions nearest the seed come first),
    /// the others from random points inside the limits (1 … 1000; absent = 40).
    max_attempts: Option<u32>,
    /// Seed of the random restarts (absent = 0), mixed with a hash of each target's
    /// own poses and seed: the same target gets the same answer in any request, batch
    /// and position.
    rng_seed: Option<u64>,
    /// Distinct solutions wanted per target (1 … 16; absent = 1); with more than one
    /// the answer lists them, ranked, under `solutions` (a 6R arm with a closed form,
    /// the UR family or a spherical wrist, answers all of its solutions inside the
    /// limits when it has fewer).
    solutions: Option<u32>,
    /// Ranking of the solutions: `seed` (nearest the seed first, the default),
    /// `manipulability` (largest first) or `limit_margin` (farthest from the limits
    /// first).
    select: Option<String>,
    /// The targets are a path: each target is seeded from the previous solution, and
    /// a solution must stay within `max_step` of it in every joint (no branch flips).
    trajectory: Option<bool>,
    /// The trajectory's step limit per joint (rad or m; absent = 0.5).
    max_step: Option<f64>,
    /// A robot with a floating base (`floating_base: true`): `"fixed"` (the default)
    /// holds the base at the seed's pose, `"free"` moves it with the joints.
    base: Option<String>,
}

impl JsonBody for IkBody {}

/// Reads `targets` (see [`IkBody::targets`]) for a task of `frames` frames.
fn read_targets(v: &Value, frames: usize) -> Result<(Matrix, PoseFormat), Error> {
    let mut shape = Vec::new();
    let mut level = v;
    while let Value::Array(items) = level {
        shape.push(items.len());
        match items.first() {
            Some(first) => level = first,
            None => break,
        }
    }
    let mut data = Vec::new();
    flatten(v, &shape, 0, &mut data)?;
    let format = match shape.last() {
        Some(4) => PoseFormat::Matrix,
        Some(7) => PoseFormat::XyzQuat,
        _ => return Err(shape_error(&shape)),
    };
    let mut base = match format {
        PoseFormat::Matrix => 2,
        PoseFormat::XyzQuat => 1,
    };
    if format == PoseFormat::Matrix && shape[shape.len().saturating_sub(2)..] != [4, 4] {
        return Err(shape_error(&shape));
    }
    if frames > 1 {
        base += 1;
    }
    let matrix = if shape.len() == base {
        Matrix::vector(data)
    } else if shape.len() == base + 1 {
        Matrix::batch("targets", data, shape[0])?
    } else {
        return Err(shape_error(&shape));
    };
    Ok((matrix, format))
}

fn shape_error(shape: &[usize]) -> Error {
    Error::invalid(
        "targets",
        format!(
            "expected a 4×4 pose or [x, y, z, w, qx, qy, qz] (or B of them; with several \
             frames one per frame: (B×)F×4×4, (B×)F×7), got an array of shape {shape:?}"
        ),
    )
}

/// Appends the numbers of `v` (an array of shape `shape[depth..]`) to `out`.
fn flatten(v: &Value, shape: &[usize], depth: usize, out: &mut Vec<f64>) -> Result<(), Error> {
    match (v, shape.get(depth)) {
        (Value::Array(items), Some(&len)) if items.len() == len => items
            .iter()
            .try_for_each(|x| flatten(x, shape, depth + 1, out)),
        (Value::Number(x), None) => {
            out.push(x.as_f64().unwrap_or(f64::NAN));
            Ok(())
        }
        _ => Err(Error::invalid(
            "targets",
            format!("not a rectangular array of numbers (expected shape {shape:?})"),
        )),
    }
}

impl IkBody {
    fn into_request(self) -> Result<IkRequest, Error> {
        let frames = frames_from(self.frame, self.frames)?;
        let mut seed_fill_from = self.seed_fill_from;
        let (seeds, seed_joint_names) = match self.seeds {
            None => (None, self.seed_joint_names),
            // A state as the seed: no values, the state gives every joint.
            Some(QJson::State(state)) => {
                if self.seed_joint_names.is_some() {
                    return Err(Error::invalid(
                        "seed_joint_names",
                        "seeds names a state: give seed_joint_names with a number array",
                    ));
                }
                if seed_fill_from.replace(state).is_some() {
                    return Err(Error::invalid(
                        "seed_fill_from",
                        "seeds names a state already: give seed_fill_from with partial seeds",
                    ));
                }
                (None, None)
            }
            Some(QJson::Values(a)) => (Some(a.0), self.seed_joint_names),
            Some(QJson::Named(_)) if self.seed_joint_names.is_some() => {
                return Err(Error::invalid(
                    "seed_joint_names",
                    "seeds is an object of joint values by name already: give \
                     seed_joint_names with a number array",
                ));
            }
            Some(QJson::Named(pairs)) => {
                let (names, values): (Vec<String>, Vec<f64>) = pairs.into_iter().unzip();
                (Some(Matrix::vector(values)), Some(names))
            }
        };
        let (targets, format) = read_targets(&self.targets, frames.len().max(1))?;
        let select = match self.select.as_deref() {
            None => Select::Seed,
            Some(s) => Select::parse(s).ok_or_else(|| {
                Error::invalid(
                    "select",
                    format!(
                        "`{s}` is not a rule; use \"seed\", \"manipulability\" or \"limit_margin\""
                    ),
                )
            })?,
        };
        let tol = self.tolerance.unwrap_or(IkTolerance {
            position: None,
            orientation: None,
        });
        Ok(IkRequest {
            targets,
            format,
            frames,
            rows: rows_from(self.rows.as_deref())?,
            position_tolerance: tol.position,
            orientation_tolerance: tol.orientation,
            seeds,
            seed_joint_names,
            seed_fill_from,
            group: self.group,
            max_iterations: self.max_iterations,
            max_attempts: self.max_attempts,
            rng_seed: self.rng_seed,
            solutions: self.solutions,
            select,
            trajectory: self.trajectory.unwrap_or(false),
            max_step: self.max_step,
            free_base: crate::service::parse_base(self.base.as_deref())?,
        })
    }
}

/// One value per target: the value itself for a single target, else an array.
fn per_target<T>(r: &IkResponse, f: impl Fn(&IkOutcome) -> T) -> Value
where
    T: Serialize,
{
    let vals: Vec<T> = r.targets.iter().map(f).collect();
    if r.batched {
        serde_json::json!(vals)
    } else {
        vals.into_iter()
            .next()
            .map_or(Value::Null, |v| serde_json::json!(v))
    }
}

fn solution_json(s: &IkSolution) -> Value {
    serde_json::json!({
        "q": s.q,
        "position_error": s.position_error,
        "orientation_error": s.orientation_error,
    })
}

/// The JSON answer (see `doc::IkResult`).
pub(super) fn ik_json(r: &IkResponse) -> Value {
    let mut out = serde_json::json!({
        "robot": r.robot,
        "robot_id": r.robot_id,
        "frames": r.frames,
        "rows": r.rows,
        "joint_names": r.joint_names,
        "tolerance": {"position": r.position_tolerance, "orientation": r.orientation_tolerance},
        "q": per_target(r, |o| o.solutions[0].q.clone()),
        "converged": per_target(r, |o| o.converged),
        "position_error": per_target(r, |o| o.solutions[0].position_error),
        "orientation_error": per_target(r, |o| o.solutions[0].orientation_error),
        "iterations": per_target(r, |o| o.iterations),
        "attempts": per_target(r, |o| o.attempts),
    });
    if let Some(g) = &r.group {
        out["group"] = serde_json::json!(g);
    }
    if r.solutions_per_target > 1 {
        out["solutions"] = per_target(r, |o| {
            o.solutions.iter().map(solution_json).collect::<Vec<_>>()
        });
    }
    out
}

#[utoipa::path(
    post, path = "/v1/robots/{robot}/ik", tag = "kinematics", operation_id = "ik",
    summary = "Position inverse kinematics: q for target poses, every success verified",
    description = "A target that cannot be reached is answered (200) with `converged: false` \
        and the errors of the best attempt. `converged` is true only when the returned q — \
        rotational joints moved to the 2π-equivalent nearest the seed inside their limits — \
        lies inside every joint limit and has both errors (computed again from q) within \
        tolerance.",
    request_body = IkBody,
    responses((status = 200, description = "One solution (or best attempt) per target", body = doc::IkResult)),
)]
pub(super) async fn ik(
    State(st): State<AppState>,
    Path(robot): Path<String>,
    body: Result<AppJson<IkBody>, ApiError>,
) -> Response {
    observed(Op::Ik, async move {
        let AppJson(b) = body?;
        let resp = st
            .service
            .inverse_kinematics(&robot, b.into_request()?, None)
            .await?;
        // Building the JSON of a large batch is CPU work: off the async workers, as
        // the compute answers.
        let count = resp.targets.len();
        encode_off_runtime(count, move || Ok(Json(ik_json(&resp)).into_response())).await
    })
    .await
}
