//! Position inverse kinematics: joint values that put one or several frames at target
//! poses (`base_from_frame`), by damped least squares (Levenberg–Marquardt with a
//! Chan-style damping λ = μ·E + λ₀ on the stacked task) and seeded random restarts.
//!
//! A success is a fact about the returned q (docs/conventions.md, "Inverse
//! kinematics"): rotational joints are moved to the 2π-equivalent nearest the seed
//! that lies inside their limits, then q's own errors are computed again by FK, q is
//! checked against every limit, and both errors against their own tolerance.
//!
//! Errors, per frame, over the chosen rows (`wx wy wz vx vy vz`):
//! * position: ‖(p_target − p(q))_rows‖ (metres, base axes);
//! * orientation: ‖(log(R_target R(q)ᵀ))_rows‖ (radians, base axes): with all three
//!   angular rows, the rotation angle of R_targetᵀ R(q) (0 … π).
//!
//! With several frames the reported errors are the largest over the frames.
//!
//! The same request gives the same bits whatever the thread: attempt 0 starts at the
//! seed, attempt a ≥ 1 at a point drawn from a generator seeded by `rng_seed` and a
//! stream number; the service takes [`restart_stream`] of the target itself (its poses
//! and seed), so a target gets the same answer wherever it stands in whichever batch.

use nalgebra::{Matrix3, Matrix6xX, Rotation3, UnitQuaternion, Vector3};

use super::jacobian::{Reference, RowSet, frame_jacobian};
use crate::math::Pose;
use crate::model::RobotModel;
use crate::workspace::Workspace;

/// Default position tolerance (m).
pub const DEFAULT_POSITION_TOLERANCE: f64 = 1e-6;
/// Default orientation tolerance (rad).
pub const DEFAULT_ORIENTATION_TOLERANCE: f64 = 1e-6;
/// Default of [`IkOptions::max_iterations`].
pub const DEFAULT_MAX_ITERATIONS: usize = 15;
/// Default of [`IkOptions::max_attempts`].
pub const DEFAULT_MAX_ATTEMPTS: usize = 40;
/// Default of [`IkOptions::min_distance`] (rad or m, Euclidean over q).
pub const DEFAULT_MIN_DISTANCE: f64 = 1e-3;
/// Largest step of one iteration, in the ∞-norm over q (rad or m); a longer step is
/// scaled down.
const MAX_STEP: f64 = 1.0;
/// Smallest damping (keeps the normal equations positive definite at singularities).
const LAMBDA_MIN: f64 = 1e-12;
/// Initial and smallest damping factor μ of λ = μ·E + λ₀, and its factors after an
/// accepted and a rejected step (chosen by measuring iterations per solve on the
/// bundled arms: docs/ik.md).
const MU_START: f64 = 0.1;
const MU_MIN: f64 = 1e-6;
const MU_DOWN: f64 = 0.5;
const MU_UP: f64 = 8.0;
/// Past this μ the attempt has stalled (a local minimum or a limit): restart.
const MU_MAX: f64 = 1e6;
/// The iteration stops once both errors are below this fraction of their tolerance,
/// so that the answer keeps a margin against any other FK's rounding.
const MARGIN: f64 = 0.1;
/// Half-width of the restart box of an unbounded prismatic joint around the seed (m).
const PRISMATIC_SPAN: f64 = 1.0;

/// How the solutions of a target are ranked.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Select {
    /// Nearest to the seed (Euclidean over q) first.
    #[default]
    Seed,
    /// Largest manipulability √det(J Jᵀ) of the stacked task Jacobian first.
    Manipulability,
    /// Largest limit margin first: min over the limited joints of the distance to the
    /// nearer limit, as a fraction of the joint's range.
    LimitMargin,
}

impl Select {
    /// Parses `"seed"`, `"manipulability"`, `"limit_margin"`.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "seed" => Some(Select::Seed),
            "manipulability" => Some(Select::Manipulability),
            "limit_margin" => Some(Select::LimitMargin),
            _ => None,
        }
    }

    /// The name [`Select::parse`] reads.
    pub fn as_str(self) -> &'static str {
        match self {
            Select::Seed => "seed",
            Select::Manipulability => "manipulability",
            Select::LimitMargin => "limit_margin",
        }
    }
}

/// What to solve: the frames (their targets are given in this order) and the rows of
/// each frame's error that must match.
#[derive(Debug, Clone)]
pub struct IkTask {
    /// Frame indices of the model.
    pub frames: Vec<usize>,
    /// Rows of the error twist `[ω; v]` that must match (all six = the full pose).
    pub rows: RowSet,
}

/// Tolerances and budgets of a solve.
#[derive(Debug, Clone)]
pub struct IkOptions {
    /// Position tolerance (m).
    pub position_tolerance: f64,
    /// Orientation tolerance (rad).
    pub orientation_tolerance: f64,
    /// Iterations per attempt.
    pub max_iterations: usize,
    /// Attempts per target: the first from the seed, the others from random points
    /// inside the limits.
    pub max_attempts: usize,
    /// Distinct solutions wanted (k ≥ 1).
    pub solutions: usize,
    /// Ranking of the solutions.
    pub select: Select,
    /// Two solutions closer than this (Euclidean over q) are the same one.
    pub min_distance: f64,
    /// Seed of the restarts' generator (with the stream number given to [`solve`]).
    pub rng_seed: u64,
    /// When set, a solution must lie within this distance of the seed in every joint
    /// (∞-norm; the trajectory mode's step limit), and restarts are drawn within it.
    pub max_step: Option<f64>,
}

impl Default for IkOptions {
    fn default() -> Self {
        Self {
            position_tolerance: DEFAULT_POSITION_TOLERANCE,
            orientation_tolerance: DEFAULT_ORIENTATION_TOLERANCE,
            max_iterations: DEFAULT_MAX_ITERATIONS,
            max_attempts: DEFAULT_MAX_ATTEMPTS,
            solutions: 1,
            select: Select::Seed,
            min_distance: DEFAULT_MIN_DISTANCE,
            rng_seed: 0,
            max_step: None,
        }
    }
}

/// One joint vector and its errors.
#[derive(Debug, Clone, PartialEq)]
pub struct IkSolution {
    /// Joint values (dim `model.dof()`).
    pub q: Vec<f64>,
    /// Position error (m), the largest over the frames.
    pub position_error: f64,
    /// Orientation error (rad), the largest over the frames.
    pub orientation_error: f64,
    /// The ranking score (larger is better; −distance for [`Select::Seed`]).
    score: f64,
}

/// The answer for one target.
#[derive(Debug, Clone, PartialEq)]
pub struct IkOutcome {
    /// The verified solutions, ranked (at most k); when none converged, one entry: the
    /// attempt with the smallest error (limits respected, errors of that q).
    pub solutions: Vec<IkSolution>,
    /// True when `solutions` are verified successes.
    pub converged: bool,
    /// Iterations used, over all attempts.
    pub iterations: usize,
    /// Attempts started.
    pub attempts: usize,
}

/// SplitMix64: a small, fast generator whose streams are fixed by their seed.
#[derive(Debug, Clone)]
pub(crate) struct SplitMix64(u64);

impl SplitMix64 {
    pub(crate) fn new(seed: u64, stream: u64) -> Self {
        let mut g = SplitMix64(seed ^ stream.wrapping_mul(0xD1B5_4A32_D192_ED03));
        g.next_u64();
        g
    }
    pub(crate) fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub(crate) fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

/// The restarts' stream number of a target: a hash of the bits of its poses and of its
/// seed, so that the same target (and seed) is solved alike in any batch and position.
pub fn restart_stream(targets: &[Pose], seed: &[f64]) -> u64 {
    let mut h = SplitMix64::new(0x6b69_6e73_6572_7665, targets.len() as u64);
    let mut mix = |x: f64| {
        h.0 ^= x.to_bits();
        h.next_u64();
    };
    for p in targets {
        p.rot.iter().chain(p.pos.iter()).for_each(|&x| mix(x));
    }
    seed.iter().for_each(|&x| mix(x));
    h.next_u64()
}

/// The rotation vector (axis · angle, angle in [0, π]) of the rotation `r`.
pub(crate) fn rotation_log(r: &Matrix3<f64>) -> Vector3<f64> {
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r));
    let (mut w, mut v) = (q.w, q.imag());
    if w < 0.0 {
        w = -w;
        v = -v;
    }
    let s = v.norm();
    if s < 1e-12 {
        // θ/sin(θ/2) → 2 as θ → 0.
        return v * (2.0 / w.max(f64::MIN_POSITIVE));
    }
    v * (2.0 * s.atan2(w) / s)
}

/// Scratch of one solve: the stacked task (m = frames · rows) and its normal equations.
struct Scratch {
    /// Residual at q (m).
    e: Vec<f64>,
    /// Task Jacobian at q, row-major m×n.
    j: Vec<f64>,
    /// The same at the trial point.
    e_try: Vec<f64>,
    j_try: Vec<f64>,
    /// Normal matrix (s×s, s = min(m, n)) and right-hand side.
    a: Vec<f64>,
    b: Vec<f64>,
    dq: Vec<f64>,
    /// Joints held at a limit in this step, and their moves onto it (n each).
    pinned: Vec<bool>,
    fixed: Vec<f64>,
    full: Matrix6xX<f64>,
}

impl Scratch {
    fn new(m: usize, n: usize) -> Self {
        let s = m.min(n);
        Self {
            e: vec![0.0; m],
            j: vec![0.0; m * n],
            e_try: vec![0.0; m],
            j_try: vec![0.0; m * n],
            a: vec![0.0; s * s],
            b: vec![0.0; s.max(n)],
            dq: vec![0.0; n],
            pinned: vec![false; n],
            fixed: vec![0.0; n],
            full: Matrix6xX::zeros(n),
        }
    }
}

/// The errors of one evaluation: (position, orientation), the largest over the frames.
type Errors = (f64, f64);

/// Computes FK at `q`, the stacked residual `e` and (with `j`) the task Jacobian.
#[allow(clippy::too_many_arguments)]
fn evaluate(
    model: &RobotModel,
    ws: &mut Workspace,
    task: &IkTask,
    targets: &[Pose],
    q: &[f64],
    e: &mut [f64],
    j: Option<&mut [f64]>,
    full: &mut Matrix6xX<f64>,
) -> Errors {
    super::fk::forward_kinematics_unchecked(model, ws, q);
    let n = model.dof();
    let rows = task.rows.indices();
    let r = rows.len();
    let mut errs = (0.0f64, 0.0f64);
    let mut j = j;
    for (f, (&frame, target)) in task.frames.iter().zip(targets).enumerate() {
        let pose = if j.is_some() {
            frame_jacobian(model, ws, frame, None, Reference::Base, full)
        } else {
            super::fk::frame_pose(model, ws, frame)
        };
        let w = rotation_log(&(target.rot * pose.rot.transpose()));
        let v = target.pos - pose.pos;
        let twist = [w.x, w.y, w.z, v.x, v.y, v.z];
        let (mut ep, mut eo) = (0.0, 0.0);
        for (k, &row) in rows.iter().enumerate() {
            let x = twist[row];
            e[f * r + k] = x;
            if row < 3 {
                eo += x * x;
            } else {
                ep += x * x;
            }
            if let Some(j) = j.as_deref_mut() {
                let line = &mut j[(f * r + k) * n..(f * r + k + 1) * n];
                for (c, x) in line.iter_mut().enumerate() {
                    *x = full[(row, c)];
                }
            }
        }
        errs.0 = errs.0.max(ep.sqrt());
        errs.1 = errs.1.max(eo.sqrt());
    }
    errs
}

fn half_sq(e: &[f64]) -> f64 {
    0.5 * e.iter().map(|x| x * x).sum::<f64>()
}

/// Solves `a x = b` in place (`b` becomes x) for a symmetric positive definite s×s `a`
/// (row-major) by Cholesky; false when `a` is not positive definite.
fn cholesky_solve(a: &mut [f64], b: &mut [f64], s: usize) -> bool {
    for i in 0..s {
        for k in 0..=i {
            let mut sum = a[i * s + k];
            for p in 0..k {
                sum -= a[i * s + p] * a[k * s + p];
            }
            if i == k {
                if sum <= 0.0 || !sum.is_finite() {
                    return false;
                }
                a[i * s + i] = sum.sqrt();
            } else {
                a[i * s + k] = sum / a[k * s + k];
            }
        }
    }
    for i in 0..s {
        let mut sum = b[i];
        for p in 0..i {
            sum -= a[i * s + p] * b[p];
        }
        b[i] = sum / a[i * s + i];
    }
    for i in (0..s).rev() {
        let mut sum = b[i];
        for p in i + 1..s {
            sum -= a[p * s + i] * b[p];
        }
        b[i] = sum / a[i * s + i];
    }
    true
}

/// The damped least-squares step dq = Jᵀ(J Jᵀ + λI)⁻¹ e (m ≤ n) or (JᵀJ + λI)⁻¹ Jᵀ e
/// (m > n), J m×n row-major; false when the system could not be solved.
fn damped_step(j: &[f64], e: &[f64], m: usize, n: usize, lambda: f64, sc: &mut Scratch) -> bool {
    let (a, b, dq) = (&mut sc.a, &mut sc.b, &mut sc.dq);
    if m <= n {
        for r in 0..m {
            for c in 0..=r {
                let mut sum = 0.0;
                for k in 0..n {
                    sum += j[r * n + k] * j[c * n + k];
                }
                a[r * m + c] = sum;
                a[c * m + r] = sum;
            }
            a[r * m + r] += lambda;
            b[r] = e[r];
        }
        if !cholesky_solve(a, &mut b[..m], m) {
            return false;
        }
        for (k, d) in dq.iter_mut().enumerate() {
            *d = (0..m).map(|r| j[r * n + k] * b[r]).sum();
        }
    } else {
        for r in 0..n {
            for c in 0..=r {
                let mut sum = 0.0;
                for k in 0..m {
                    sum += j[k * n + r] * j[k * n + c];
                }
                a[r * n + c] = sum;
                a[c * n + r] = sum;
            }
            a[r * n + r] += lambda;
            b[r] = (0..m).map(|k| j[k * n + r] * e[k]).sum();
        }
        if !cholesky_solve(a, &mut b[..n], n) {
            return false;
        }
        dq.copy_from_slice(&b[..n]);
    }
    true
}

/// The limits of the actuated joints, and which of them move any target frame.
struct Joints {
    lower: Vec<f64>,
    upper: Vec<f64>,
    rotational: Vec<bool>,
    moves: Vec<bool>,
}

impl Joints {
    fn of(model: &RobotModel, task: &IkTask) -> Self {
        let n = model.dof();
        let mut moves = vec![false; n];
        for &f in &task.frames {
            for k in model.support(f) {
                let j = &model.joints[k];
                if j.multiplier != 0.0 {
                    moves[j.q_index] = true;
                }
            }
        }
        Self {
            lower: model.actuated.iter().map(|j| j.lower).collect(),
            upper: model.actuated.iter().map(|j| j.upper).collect(),
            rotational: model
                .actuated
                .iter()
                .map(|j| j.jtype.is_rotational())
                .collect(),
            moves,
        }
    }

    fn clamp(&self, q: &mut [f64]) {
        for (i, x) in q.iter_mut().enumerate() {
            *x = x.clamp(self.lower[i], self.upper[i]);
        }
    }

    fn inside(&self, q: &[f64]) -> bool {
        q.iter()
            .enumerate()
            .all(|(i, &x)| x >= self.lower[i] && x <= self.upper[i])
    }

    /// Moves every rotational joint of `q` to its 2π-equivalent nearest `seed` among
    /// those inside its limits (q's own value when it is the nearest or the only one).
    fn wrap_near(&self, q: &mut [f64], seed: &[f64]) {
        use std::f64::consts::TAU;
        for i in 0..q.len() {
            if !self.rotational[i] {
                continue;
            }
            let k0 = ((seed[i] - q[i]) / TAU).round();
            let mut best = q[i];
            for k in [k0 - 1.0, k0, k0 + 1.0] {
                let c = q[i] + k * TAU;
                if c >= self.lower[i]
                    && c <= self.upper[i]
                    && (c - seed[i]).abs() < (best - seed[i]).abs()
                {
                    best = c;
                }
            }
            q[i] = best;
        }
    }

    /// A restart point: uniform inside the limits (or within `max_step` of the seed)
    /// for the joints that move a target frame, the seed for the others.
    fn random(&self, seed: &[f64], max_step: Option<f64>, rng: &mut SplitMix64, q: &mut [f64]) {
        use std::f64::consts::PI;
        for i in 0..q.len() {
            let u = rng.unit();
            if !self.moves[i] {
                q[i] = seed[i];
                continue;
            }
            let (mut lo, mut hi) = (self.lower[i], self.upper[i]);
            if let Some(step) = max_step {
                lo = lo.max(seed[i] - step);
                hi = hi.min(seed[i] + step);
            }
            if !lo.is_finite() || !hi.is_finite() {
                let span = if self.rotational[i] {
                    PI
                } else {
                    PRISMATIC_SPAN
                };
                lo = if lo.is_finite() { lo } else { seed[i] - span };
                hi = if hi.is_finite() { hi } else { seed[i] + span };
            }
            q[i] = lo + u * (hi - lo);
        }
    }

    /// Smallest distance to a limit as a fraction of the range (1 when unlimited).
    fn margin(&self, q: &[f64]) -> f64 {
        let mut m = 1.0f64;
        for (i, &x) in q.iter().enumerate() {
            let range = self.upper[i] - self.lower[i];
            if range.is_finite() && range > 0.0 {
                m = m.min((x - self.lower[i]).min(self.upper[i] - x) / range);
            }
        }
        m
    }
}

/// Solves one target: `targets` holds one pose per frame of `task`, `seed` the start
/// (dim `model.dof()`, clamped into the limits here), `index` the restarts' stream
/// number (the service gives [`restart_stream`] of the target). `stopped` is asked
/// before every attempt; `None` when it said stop. For many targets of one task, an
/// [`IkSolver`] keeps what this builds per call.
///
/// Requires `ws` to fit `model`, the targets to be rigid transforms and the seed finite.
#[allow(clippy::too_many_arguments)]
pub fn solve(
    model: &RobotModel,
    ws: &mut Workspace,
    task: &IkTask,
    targets: &[Pose],
    seed: &[f64],
    opts: &IkOptions,
    index: u64,
    stopped: &dyn Fn() -> bool,
) -> Option<IkOutcome> {
    IkSolver::new(model, task).solve(ws, targets, seed, opts, index, stopped)
}

/// [`solve`] for the targets of one task: the joint limits, which joints move the
/// frames and the scratch of the normal equations are built once, not per target.
pub struct IkSolver<'a> {
    model: &'a RobotModel,
    task: &'a IkTask,
    joints: Joints,
    sc: Scratch,
    /// The seed (clamped), the iterate and the trial point (n each).
    seed: Vec<f64>,
    q: Vec<f64>,
    q_try: Vec<f64>,
}

impl<'a> IkSolver<'a> {
    /// A solver of `task` on `model`.
    pub fn new(model: &'a RobotModel, task: &'a IkTask) -> Self {
        let n = model.dof();
        Self {
            model,
            task,
            joints: Joints::of(model, task),
            sc: Scratch::new(task.frames.len() * task.rows.len(), n),
            seed: vec![0.0; n],
            q: vec![0.0; n],
            q_try: vec![0.0; n],
        }
    }

    /// [`solve`] of one target of the task.
    pub fn solve(
        &mut self,
        ws: &mut Workspace,
        targets: &[Pose],
        seed: &[f64],
        opts: &IkOptions,
        index: u64,
        stopped: &dyn Fn() -> bool,
    ) -> Option<IkOutcome> {
        let IkSolver {
            model,
            task,
            joints,
            sc,
            seed: clamped,
            q,
            q_try,
        } = self;
        let (model, task) = (*model, *task);
        let n = model.dof();
        let m = task.frames.len() * task.rows.len();
        clamped.copy_from_slice(seed);
        joints.clamp(clamped);
        let seed: &[f64] = clamped;
        let mut rng = SplitMix64::new(opts.rng_seed, index);
        let tol = (opts.position_tolerance, opts.orientation_tolerance);
        let k = opts.solutions.max(1);

        let mut found: Vec<IkSolution> = Vec::new();
        let mut best_failure: Option<(f64, IkSolution)> = None;
        let mut iterations = 0;
        let mut attempts = 0;
        while attempts < opts.max_attempts.max(1) && found.len() < k {
            if stopped() {
                return None;
            }
            if attempts == 0 {
                q.copy_from_slice(seed);
            } else {
                joints.random(seed, opts.max_step, &mut rng, q);
            }
            attempts += 1;
            iterations += descend(model, ws, task, targets, joints, opts, tol, q, q_try, sc);
            // Verify the q that would be returned: wrapped, inside the limits, its own
            // errors by a fresh FK.
            joints.wrap_near(q, seed);
            let (ep, eo) = evaluate(model, ws, task, targets, q, &mut sc.e, None, &mut sc.full);
            let within_step = opts
                .max_step
                .is_none_or(|s| q.iter().zip(seed).all(|(a, b)| (a - b).abs() <= s));
            let ok = ep <= tol.0 && eo <= tol.1 && joints.inside(q) && within_step;
            let sol = IkSolution {
                q: q.clone(),
                position_error: ep,
                orientation_error: eo,
                score: 0.0,
            };
            if ok {
                let distinct = found.iter().all(|s| distance(&s.q, q) >= opts.min_distance);
                if distinct {
                    found.push(sol);
                }
            } else {
                // Relative to the tolerances, so that metres and radians compare.
                let badness =
                    (ep / tol.0.max(f64::MIN_POSITIVE)).max(eo / tol.1.max(f64::MIN_POSITIVE));
                let worse = best_failure.as_ref().is_none_or(|(b, _)| badness < *b);
                if worse && within_step && joints.inside(q) {
                    best_failure = Some((badness, sol));
                }
            }
        }
        let converged = !found.is_empty();
        let mut solutions = if converged {
            found
        } else {
            match best_failure {
                Some((_, s)) => vec![s],
                None => {
                    // Every attempt left the step limit: answer the seed itself.
                    let (ep, eo) = evaluate(
                        model,
                        ws,
                        task,
                        targets,
                        seed,
                        &mut sc.e,
                        None,
                        &mut sc.full,
                    );
                    vec![IkSolution {
                        q: seed.to_vec(),
                        position_error: ep,
                        orientation_error: eo,
                        score: 0.0,
                    }]
                }
            }
        };
        if solutions.len() > 1 {
            for s in &mut solutions {
                s.score = match opts.select {
                    Select::Seed => -distance(&s.q, seed),
                    Select::LimitMargin => joints.margin(&s.q),
                    Select::Manipulability => {
                        evaluate(
                            model,
                            ws,
                            task,
                            targets,
                            &s.q,
                            &mut sc.e,
                            Some(&mut sc.j),
                            &mut sc.full,
                        );
                        manipulability(&sc.j, m, n)
                    }
                };
            }
            // Stable: equal scores keep the order they were found in.
            solutions.sort_by(|a, b| b.score.total_cmp(&a.score));
        }
        Some(IkOutcome {
            solutions,
            converged,
            iterations,
            attempts,
        })
    }
}

/// One attempt of damped least squares from `q` (updated in place), at most
/// `opts.max_iterations` iterations; returns the iterations used.
#[allow(clippy::too_many_arguments)]
fn descend(
    model: &RobotModel,
    ws: &mut Workspace,
    task: &IkTask,
    targets: &[Pose],
    joints: &Joints,
    opts: &IkOptions,
    tol: Errors,
    q: &mut [f64],
    q_try: &mut [f64],
    sc: &mut Scratch,
) -> usize {
    let n = model.dof();
    let m = sc.e.len();
    let mut errs = evaluate(
        model,
        ws,
        task,
        targets,
        q,
        &mut sc.e,
        Some(&mut sc.j),
        &mut sc.full,
    );
    let mut energy = half_sq(&sc.e);
    let mut mu = MU_START;
    let mut used = 0;
    while used < opts.max_iterations {
        if errs.0 <= MARGIN * tol.0 && errs.1 <= MARGIN * tol.1 {
            break;
        }
        used += 1;
        let lambda = mu * energy + LAMBDA_MIN;
        let solved = limited_step(joints, q, m, n, lambda, sc);
        if !solved {
            mu *= 10.0;
            if mu > MU_MAX {
                break;
            }
            continue;
        }
        let step = sc.dq.iter().fold(0.0f64, |a, d| a.max(d.abs()));
        let scale = if step > MAX_STEP {
            MAX_STEP / step
        } else {
            1.0
        };
        for i in 0..n {
            q_try[i] = q[i] + scale * sc.dq[i];
        }
        joints.clamp(q_try);
        let errs_try = evaluate(
            model,
            ws,
            task,
            targets,
            q_try,
            &mut sc.e_try,
            Some(&mut sc.j_try),
            &mut sc.full,
        );
        let energy_try = half_sq(&sc.e_try);
        if energy_try < energy {
            q.copy_from_slice(q_try);
            std::mem::swap(&mut sc.e, &mut sc.e_try);
            std::mem::swap(&mut sc.j, &mut sc.j_try);
            errs = errs_try;
            energy = energy_try;
            mu = (mu * MU_DOWN).max(MU_MIN);
        } else {
            mu *= MU_UP;
            if mu > MU_MAX {
                break;
            }
        }
    }
    used
}

/// The damped step from `q` for `sc.j`, `sc.e`, with the joints that it would push
/// past a limit held there: such a joint moves onto its limit, its column leaves the
/// system and the others are solved again for what remains of the residual (at most
/// a few rounds, each pinning at least one more joint). Leaves the step in `sc.dq`.
fn limited_step(
    joints: &Joints,
    q: &[f64],
    m: usize,
    n: usize,
    lambda: f64,
    sc: &mut Scratch,
) -> bool {
    let (j, e) = (std::mem::take(&mut sc.j), std::mem::take(&mut sc.e));
    let mut ok = damped_step(&j, &e, m, n, lambda, sc);
    let mut pinned = std::mem::take(&mut sc.pinned);
    let mut fixed = std::mem::take(&mut sc.fixed);
    pinned.iter_mut().for_each(|p| *p = false);
    for _ in 0..4 {
        if !ok {
            break;
        }
        let mut more = false;
        for i in 0..n {
            let to = q[i] + sc.dq[i];
            if !pinned[i] && (to < joints.lower[i] || to > joints.upper[i]) {
                pinned[i] = true;
                fixed[i] = to.clamp(joints.lower[i], joints.upper[i]) - q[i];
                more = true;
            }
        }
        if !more {
            break;
        }
        // The pinned joints' moves onto their limits, and the residual left to the rest.
        let (jr, er) = (&mut sc.j_try, &mut sc.e_try);
        jr.copy_from_slice(&j);
        er.copy_from_slice(&e);
        for i in (0..n).filter(|&i| pinned[i]) {
            for r in 0..m {
                er[r] -= jr[r * n + i] * fixed[i];
                jr[r * n + i] = 0.0;
            }
        }
        let (jr, er) = (std::mem::take(&mut sc.j_try), std::mem::take(&mut sc.e_try));
        ok = damped_step(&jr, &er, m, n, lambda, sc);
        sc.j_try = jr;
        sc.e_try = er;
        for i in (0..n).filter(|&i| pinned[i]) {
            sc.dq[i] = fixed[i];
        }
    }
    sc.j = j;
    sc.e = e;
    sc.pinned = pinned;
    sc.fixed = fixed;
    ok
}

/// Euclidean distance between two joint vectors.
fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// √det(J Jᵀ) (m ≤ n) or √det(JᵀJ) of a row-major m×n J.
fn manipulability(j: &[f64], m: usize, n: usize) -> f64 {
    let jm = nalgebra::DMatrix::from_row_slice(m, n, j);
    let g = if m <= n {
        &jm * jm.transpose()
    } else {
        jm.transpose() * &jm
    };
    g.determinant().max(0.0).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algo::{forward_kinematics, frame_pose};
    use crate::model::load_model_file;

    fn robot(file: &str) -> RobotModel {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("robots")
            .join(file);
        load_model_file(&path).expect("bundled robot")
    }

    /// A configuration uniform inside the limits (±π where unlimited).
    fn random_q(model: &RobotModel, rng: &mut SplitMix64) -> Vec<f64> {
        model
            .actuated
            .iter()
            .map(|j| {
                let (lo, hi) = if j.lower.is_finite() && j.upper.is_finite() {
                    (j.lower, j.upper)
                } else {
                    (-std::f64::consts::PI, std::f64::consts::PI)
                };
                lo + rng.unit() * (hi - lo)
            })
            .collect()
    }

    fn poses_at(model: &RobotModel, frames: &[usize], q: &[f64]) -> Vec<Pose> {
        let mut ws = Workspace::new(model);
        forward_kinematics(model, &mut ws, q).expect("fk");
        frames.iter().map(|&f| frame_pose(model, &ws, f)).collect()
    }

    /// The errors of `q`, computed independently of the solver (all rows): the
    /// rotation angle of R = R_targetᵀ R(q) as atan2(‖vee(R − Rᵀ)‖/2, (tr R − 1)/2)
    /// (accurate at every angle, unlike acos of the trace), and the distance of the
    /// origins.
    fn check_errors(model: &RobotModel, frames: &[usize], targets: &[Pose], q: &[f64]) -> Errors {
        let got = poses_at(model, frames, q);
        let mut errs = (0.0f64, 0.0f64);
        for (p, t) in got.iter().zip(targets) {
            let r = t.rot.transpose() * p.rot;
            let vee = Vector3::new(
                r[(2, 1)] - r[(1, 2)],
                r[(0, 2)] - r[(2, 0)],
                r[(1, 0)] - r[(0, 1)],
            );
            let angle = (0.5 * vee.norm()).atan2(0.5 * (r.trace() - 1.0));
            errs.0 = errs.0.max((t.pos - p.pos).norm());
            errs.1 = errs.1.max(angle);
        }
        errs
    }

    fn inside_limits(model: &RobotModel, q: &[f64]) -> bool {
        model
            .actuated
            .iter()
            .zip(q)
            .all(|(j, &x)| x >= j.lower && x <= j.upper)
    }

    fn mid_seed(model: &RobotModel) -> Vec<f64> {
        model
            .actuated
            .iter()
            .map(|j| {
                if j.lower.is_finite() && j.upper.is_finite() {
                    0.5 * (j.lower + j.upper)
                } else {
                    0.0
                }
            })
            .collect()
    }

    /// Solves `count` reachable targets (FK of random configurations) from the middle
    /// of the limits; every success is re-verified independently. Returns the rate.
    fn success_rate(file: &str, frames: &[&str], count: usize) -> f64 {
        let model = robot(file);
        let frames: Vec<usize> = frames
            .iter()
            .map(|f| model.frame_id(f).expect("frame"))
            .collect();
        let task = IkTask {
            frames: frames.clone(),
            rows: RowSet::all(),
        };
        let opts = IkOptions::default();
        let mut ws = Workspace::new(&model);
        let mut rng = SplitMix64::new(7, 0);
        let seed = mid_seed(&model);
        let mut ok = 0;
        for i in 0..count {
            let goal = random_q(&model, &mut rng);
            let targets = poses_at(&model, &frames, &goal);
            let out = solve(
                &model,
                &mut ws,
                &task,
                &targets,
                &seed,
                &opts,
                i as u64,
                &|| false,
            )
            .expect("not stopped");
            let s = &out.solutions[0];
            let (ep, eo) = check_errors(&model, &frames, &targets, &s.q);
            assert!(
                (ep - s.position_error).abs() < 1e-12 && (eo - s.orientation_error).abs() < 1e-9,
                "{file} target {i}: reported errors ({}, {}) are not those of q ({ep}, {eo})",
                s.position_error,
                s.orientation_error
            );
            assert!(
                inside_limits(&model, &s.q),
                "{file} target {i}: q outside the limits"
            );
            if out.converged {
                assert!(
                    ep <= 1e-6 && eo <= 1e-6,
                    "{file} target {i}: false success {ep} {eo}"
                );
                ok += 1;
            }
        }
        ok as f64 / count as f64
    }

    #[test]
    fn rotation_log_inverts_the_exponential() {
        let mut rng = SplitMix64::new(1, 2);
        for k in 0..2000 {
            let axis = Vector3::new(rng.unit() - 0.5, rng.unit() - 0.5, rng.unit() - 0.5);
            // Angles across [0, π], with some at the ends.
            let angle = match k % 4 {
                0 => std::f64::consts::PI * (1.0 - 1e-9 * rng.unit()),
                1 => 1e-9 * rng.unit(),
                _ => std::f64::consts::PI * rng.unit(),
            };
            let w = axis.normalize() * angle;
            let r = Rotation3::new(w);
            let back = rotation_log(r.matrix());
            assert!(
                (back.norm() - angle).abs() < 1e-12,
                "{angle} vs {}",
                back.norm()
            );
            let again = Rotation3::new(back);
            assert!((again.matrix() - r.matrix()).amax() < 1e-12, "k {k}");
        }
    }

    #[test]
    fn cholesky_solves_like_nalgebra() {
        let mut rng = SplitMix64::new(3, 4);
        for s in 1..9 {
            let a = nalgebra::DMatrix::from_fn(s, s, |_, _| rng.unit() - 0.5);
            let spd = &a * a.transpose() + nalgebra::DMatrix::identity(s, s) * 1e-3;
            let b = nalgebra::DVector::from_fn(s, |_, _| rng.unit());
            let want = spd.clone().lu().solve(&b).expect("regular");
            let mut flat: Vec<f64> = (0..s * s).map(|k| spd[(k / s, k % s)]).collect();
            let mut x: Vec<f64> = b.iter().copied().collect();
            assert!(cholesky_solve(&mut flat, &mut x, s));
            for i in 0..s {
                assert!(
                    (x[i] - want[i]).abs() < 1e-9 * want.amax().max(1.0),
                    "s {s}"
                );
            }
        }
        let mut not_pd = vec![1.0, 2.0, 2.0, 1.0];
        assert!(!cholesky_solve(&mut not_pd, &mut [1.0, 1.0], 2));
    }

    #[test]
    fn bundled_arms_reach_reachable_targets_and_every_success_holds() {
        for (file, frames, count, rate) in [
            ("panda.urdf", &["panda_hand_tcp"][..], 300, 0.99),
            ("ur5e.urdf", &["tool0"][..], 300, 0.99),
            ("iiwa14.urdf", &["iiwa_link_ee"][..], 300, 0.99),
            ("dual_arm.urdf", &["left_tcp", "right_tcp"][..], 100, 0.99),
            ("puma560.dh.json", &[][..], 200, 0.99),
            ("stanford_arm.dh.json", &[][..], 200, 0.99),
        ] {
            let model = robot(file);
            let names: Vec<String> = if frames.is_empty() {
                vec![
                    model.frames[model.default_frame().expect("one tip")]
                        .name
                        .clone(),
                ]
            } else {
                frames.iter().map(|s| s.to_string()).collect()
            };
            let names: Vec<&str> = names.iter().map(String::as_str).collect();
            let got = success_rate(file, &names, count);
            assert!(got >= rate, "{file}: success rate {got} < {rate}");
        }
    }

    fn solve_one(
        model: &RobotModel,
        task: &IkTask,
        targets: &[Pose],
        seed: &[f64],
        opts: &IkOptions,
    ) -> IkOutcome {
        let mut ws = Workspace::new(model);
        solve(model, &mut ws, task, targets, seed, opts, 0, &|| false).expect("not stopped")
    }

    #[test]
    fn planar_2r_position_only_finds_both_elbows_as_the_closed_form() {
        let model = robot("planar_2r.urdf");
        let tip = model.frame_id("tip").expect("tip");
        let task = IkTask {
            frames: vec![tip],
            rows: RowSet::from_names(&["vx", "vy"]).expect("rows"),
        };
        let (a1, a2) = (1.0, 0.8);
        let opts = IkOptions {
            solutions: 2,
            ..IkOptions::default()
        };
        for (x, y) in [(1.2, 0.5), (-0.3, 1.1), (0.5, -0.9), (1.5, -0.2)] {
            let target = Pose::translation(x, y, 0.0);
            let out = solve_one(&model, &task, &[target], &[0.3, 0.3], &opts);
            assert!(out.converged, "({x}, {y})");
            assert_eq!(out.solutions.len(), 2, "({x}, {y}): both elbows");
            let c2: f64 = (x * x + y * y - a1 * a1 - a2 * a2) / (2.0 * a1 * a2);
            let mut want: Vec<[f64; 2]> = [1.0f64, -1.0]
                .iter()
                .map(|sign| {
                    let q2 = sign * c2.acos();
                    let q1 = y.atan2(x) - (a2 * q2.sin()).atan2(a1 + a2 * q2.cos());
                    [q1, q2]
                })
                .collect();
            let wrap = |a: f64| {
                (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
            };
            for s in &out.solutions {
                let k = want
                    .iter()
                    .position(|w| {
                        (wrap(w[0] - s.q[0])).abs() < 1e-5 && (w[1] - s.q[1]).abs() < 1e-5
                    })
                    .unwrap_or_else(|| {
                        panic!(
                            "({x}, {y}): {:?} is not a closed-form solution {want:?}",
                            s.q
                        )
                    });
                want.remove(k);
                assert!(s.position_error <= 1e-6 && s.orientation_error == 0.0);
            }
            // Ranked by distance to the seed.
            let d = |q: &[f64]| distance(q, &[0.3, 0.3]);
            assert!(d(&out.solutions[0].q) <= d(&out.solutions[1].q));
        }
    }

    #[test]
    fn continuous_joints_wrap_nearest_the_seed_and_unmoved_joints_keep_it() {
        let model = robot("dual_arm.urdf");
        let cam = model.frame_id("head_camera").expect("frame");
        let pan = model
            .actuated
            .iter()
            .position(|j| j.name == "head_pan")
            .expect("head_pan");
        let task = IkTask {
            frames: vec![cam],
            rows: RowSet::all(),
        };
        let mut goal = mid_seed(&model);
        goal[pan] = 1.0;
        let targets = poses_at(&model, &[cam], &goal);
        let mut seed = mid_seed(&model);
        seed[pan] = 10.0;
        let out = solve_one(&model, &task, &targets, &seed, &IkOptions::default());
        assert!(out.converged);
        let q = &out.solutions[0].q;
        let want = 1.0 + std::f64::consts::TAU;
        assert!(
            (q[pan] - want).abs() < 1e-6,
            "head_pan {} (want {want}, nearest 10)",
            q[pan]
        );
        for (i, (a, b)) in q.iter().zip(&seed).enumerate() {
            if i != pan {
                assert_eq!(
                    a, b,
                    "joint {} does not move the camera but changed",
                    model.actuated[i].name
                );
            }
        }
    }

    #[test]
    fn mimic_frames_are_solved_through_their_master() {
        let model = robot("dual_arm.urdf");
        let finger = model.frame_id("left_finger_r").expect("frame");
        let task = IkTask {
            frames: vec![finger],
            rows: RowSet::all(),
        };
        let mut rng = SplitMix64::new(11, 0);
        for i in 0..20 {
            let goal = random_q(&model, &mut rng);
            let targets = poses_at(&model, &[finger], &goal);
            let out = solve_one(
                &model,
                &task,
                &targets,
                &mid_seed(&model),
                &IkOptions::default(),
            );
            assert!(out.converged, "target {i}");
            let s = &out.solutions[0];
            assert_eq!(s.q.len(), model.dof());
            let (ep, eo) = check_errors(&model, &[finger], &targets, &s.q);
            assert!(ep <= 1e-6 && eo <= 1e-6 && inside_limits(&model, &s.q));
        }
    }

    #[test]
    fn an_unreachable_target_is_not_a_success_and_keeps_the_budget() {
        let model = robot("ur5e.urdf");
        let tool = model.frame_id("tool0").expect("frame");
        let task = IkTask {
            frames: vec![tool],
            rows: RowSet::all(),
        };
        let opts = IkOptions::default();
        let target = Pose::translation(3.0, 0.0, 0.5);
        let out = solve_one(&model, &task, &[target], &mid_seed(&model), &opts);
        assert!(!out.converged);
        assert_eq!(out.attempts, opts.max_attempts);
        assert!(out.iterations <= opts.max_attempts * opts.max_iterations);
        let s = &out.solutions[0];
        assert!(inside_limits(&model, &s.q));
        let (ep, eo) = check_errors(&model, &[tool], &[target], &s.q);
        assert!((ep - s.position_error).abs() < 1e-12 && (eo - s.orientation_error).abs() < 1e-9);
        // The arm reaches about 1.2 m: the best attempt is about 1.8 m short.
        assert!(ep > 1.5, "{ep}");
    }

    #[test]
    fn the_same_target_and_index_give_the_same_bits_and_a_step_limit_holds() {
        let model = robot("panda.urdf");
        let tcp = model.frame_id("panda_hand_tcp").expect("frame");
        let task = IkTask {
            frames: vec![tcp],
            rows: RowSet::all(),
        };
        let mut rng = SplitMix64::new(5, 0);
        let mut ws = Workspace::new(&model);
        let seed = mid_seed(&model);
        for i in 0..30u64 {
            let goal = random_q(&model, &mut rng);
            let targets = poses_at(&model, &[tcp], &goal);
            let opts = IkOptions::default();
            let a = solve(&model, &mut ws, &task, &targets, &seed, &opts, i, &|| false);
            let b = solve(
                &model,
                &mut Workspace::new(&model),
                &task,
                &targets,
                &seed,
                &opts,
                i,
                &|| false,
            );
            assert_eq!(a, b, "target {i}");
            // Near the goal, a step limit keeps the answer within it of the seed.
            let near: Vec<f64> = goal.iter().map(|g| g + 0.05).collect();
            let limited = IkOptions {
                max_step: Some(0.1),
                ..IkOptions::default()
            };
            let out = solve(
                &model,
                &mut ws,
                &task,
                &targets,
                &near,
                &limited,
                i,
                &|| false,
            )
            .expect("run");
            let mut clamped = near.clone();
            Joints::of(&model, &task).clamp(&mut clamped);
            for s in &out.solutions {
                assert!(
                    s.q.iter()
                        .zip(&clamped)
                        .all(|(x, y)| (x - y).abs() <= 0.1 + 1e-12)
                );
            }
        }
        // A stop request ends the solve before its first attempt.
        let out = solve(
            &model,
            &mut ws,
            &task,
            &[Pose::IDENTITY],
            &seed,
            &IkOptions::default(),
            0,
            &|| true,
        );
        assert!(out.is_none());
    }
}
