//! Position inverse kinematics: joint values that put one or several frames at target
//! poses (`base_from_frame`), by damped least squares (Levenberg–Marquardt with a
//! Chan-style damping λ = μ·E + λ₀ on the stacked task) and seeded random restarts.
//!
//! A success is a fact about the returned q (docs/conventions.md, "Inverse
//! kinematics"): rotational joints are moved to the 2π-equivalent nearest the seed
//! that lies inside their limits, the errors are those of q's own FK (of its exact
//! bits), q is checked against every limit, and both errors against their own
//! tolerance.
//!
//! Errors, per frame, over the chosen rows (`wx wy wz vx vy vz`):
//! * position: ‖(p_target − p(q))_rows‖ (metres, base axes);
//! * orientation: ‖(log(R_target R(q)ᵀ))_rows‖ (radians, base axes): with all three
//!   angular rows, the rotation angle of R_targetᵀ R(q) (0 … π).
//!
//! With several frames the reported errors are the largest over the frames.
//!
//! On an arm with a closed form (`closed`: the UR family, and shoulder–elbow–
//! spherical-wrist arms of six or seven joints), the closed form's solutions, nearest
//! the seed first, come before the seed's descent (after it when the seed already
//! solves the target), each polished by the same descent and verified like any
//! attempt; on such arms a solve takes a few microseconds and no iteration.
//!
//! The same request gives the same bits whatever the thread: the seed's attempt starts
//! at the seed, the restarts at points drawn from a generator seeded by `rng_seed` and a
//! stream number; the service takes [`restart_stream`] of the target itself (its poses
//! and seed), so a target gets the same answer wherever it stands in whichever batch.

use nalgebra::{Matrix3, Matrix6xX, Rotation3, UnitQuaternion, Vector3};

mod closed;

use self::closed::ClosedForm;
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
/// Weight of the position rows of the residual and Jacobian (per metre, against 1 per
/// radian): 1 rad counts as much as 0.5 m, about half an arm's reach. It shapes the
/// path of the descent only; success is judged on the unweighted errors. Measured on
/// the benchmark's Panda / UR5e targets: 6 % / 12 % fewer iterations than 1.
const POSITION_WEIGHT: f64 = 2.0;
/// An attempt stops early when its energy has not fallen below `STALL_FACTOR` times
/// its value `STALL_WINDOW` iterations before while its errors are still above
/// `STALL_ABOVE` times the tolerances: a local minimum or a crawl along a limit, which
/// a restart leaves sooner (Panda / UR5e: 30 % fewer iterations per target, the same
/// success rate).
const STALL_WINDOW: usize = 3;
const STALL_FACTOR: f64 = 0.6;
const STALL_ABOVE: f64 = 100.0;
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

/// What to solve: the frames (their targets are given in this order), the rows of
/// each frame's error that must match and the joints that may move.
#[derive(Debug, Clone, Default)]
pub struct IkTask {
    /// Frame indices of the model.
    pub frames: Vec<usize>,
    /// Rows of the error twist `[ω; v]` that must match (all six = the full pose).
    pub rows: RowSet,
    /// The velocity entries IK may move (dim `model.nv()`, v order; e.g. a planning
    /// group's, or all but a free-flyer's six when the base is held); the others keep
    /// the seed's values. Empty = every joint.
    pub movable: Vec<bool>,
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
    /// Attempts per target: the first from the seed (on an arm with a closed form of
    /// `closed`, the UR family or a spherical wrist, its solutions nearest the seed
    /// first, then the seed), the others from random points inside the limits.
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
    /// Joint values (dim `model.nq()`; a ball's quaternion unit, `qw ≥ 0`).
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
    /// Residual at the trial point (m).
    e_try: Vec<f64>,
    /// Task Jacobian at q, column-major m×n: joint c's column is `j[c·m .. (c+1)·m]`.
    j: Vec<f64>,
    /// Normal matrix (s×s, s = min(m, n), row-major), right-hand side (max(m, n)) and
    /// the residual left to the joints that are not pinned (m).
    a: Vec<f64>,
    b: Vec<f64>,
    rest: Vec<f64>,
    /// J Jᵀ (m ≤ n) or JᵀJ (m > n) of `j`, lower triangle, row-major s×s: computed
    /// once per Jacobian ([`gram`]), reused by every step from that point (rejected
    /// steps only change λ; pinned joints are taken out of it).
    g: Vec<f64>,
    /// The factorisation's scratch (s×s and s).
    w: Vec<f64>,
    inv: Vec<f64>,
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
            e_try: vec![0.0; m],
            j: vec![0.0; m * n],
            a: vec![0.0; s * s],
            b: vec![0.0; s.max(n)],
            rest: vec![0.0; m],
            g: vec![0.0; s * s],
            w: vec![0.0; s * s],
            inv: vec![0.0; s],
            dq: vec![0.0; n],
            pinned: vec![false; n],
            fixed: vec![0.0; n],
            full: Matrix6xX::zeros(n),
        }
    }
}

/// The errors of one evaluation: (position, orientation), the largest over the frames.
type Errors = (f64, f64);

/// Computes FK at `q` and the stacked residual `e` (m) of the task's frames; the
/// workspace keeps q's FK for [`task_jacobian`].
fn evaluate(
    model: &RobotModel,
    ws: &mut Workspace,
    task: &IkTask,
    targets: &[Pose],
    q: &[f64],
    e: &mut [f64],
) -> Errors {
    super::fk::forward_kinematics_unchecked(model, ws, q);
    let rows = task.rows.indices();
    let r = rows.len();
    let mut errs = (0.0f64, 0.0f64);
    for (f, (&frame, target)) in task.frames.iter().zip(targets).enumerate() {
        let pose = super::fk::frame_pose(model, ws, frame);
        let w = rotation_log(&(target.rot * pose.rot.transpose()));
        let v = target.pos - pose.pos;
        let twist = [w.x, w.y, w.z, v.x, v.y, v.z];
        let (mut ep, mut eo) = (0.0, 0.0);
        for (k, &row) in rows.iter().enumerate() {
            let x = twist[row];
            e[f * r + k] = if row < 3 { x } else { x * POSITION_WEIGHT };
            if row < 3 {
                eo += x * x;
            } else {
                ep += x * x;
            }
        }
        errs.0 = errs.0.max(ep.sqrt());
        errs.1 = errs.1.max(eo.sqrt());
    }
    errs
}

/// The task Jacobian (column-major m×n, see [`Scratch::j`]) at the configuration whose
/// FK `ws` holds (the last [`evaluate`]), its position rows multiplied by
/// `position_weight` ([`POSITION_WEIGHT`] for the descent, 1 for the plain Jacobian).
fn task_jacobian(
    model: &RobotModel,
    ws: &Workspace,
    task: &IkTask,
    position_weight: f64,
    full: &mut Matrix6xX<f64>,
    j: &mut [f64],
) {
    let n = model.nv();
    let rows = task.rows.indices();
    let r = rows.len();
    let m = task.frames.len() * r;
    for (f, &frame) in task.frames.iter().enumerate() {
        frame_jacobian(model, ws, frame, None, Reference::Base, full);
        let full = full.as_slice();
        for c in 0..n {
            let (src, dst) = (
                &full[6 * c..6 * c + 6],
                &mut j[c * m + f * r..c * m + f * r + r],
            );
            for (d, &row) in dst.iter_mut().zip(rows) {
                *d = if row < 3 {
                    src[row]
                } else {
                    src[row] * position_weight
                };
            }
        }
    }
}

fn half_sq(e: &[f64]) -> f64 {
    0.5 * e.iter().map(|x| x * x).sum::<f64>()
}

/// Solves `a x = b` in place (`b` becomes x) for a symmetric positive definite s×s `a`
/// (row-major; its lower triangle is read and overwritten) by LDLᵀ (no square roots:
/// the factorisation's critical path is one division per column); false when `a` is
/// not positive definite.
fn ldl_solve(a: &mut [f64], b: &mut [f64], s: usize, w: &mut [f64], inv: &mut [f64]) -> bool {
    // L is unit lower triangular, stored below a's diagonal; w[i·s + p] = L_ip · D_p.
    for i in 0..s {
        for k in 0..i {
            let mut sum = a[i * s + k];
            for p in 0..k {
                sum -= w[i * s + p] * a[k * s + p];
            }
            w[i * s + k] = sum;
            a[i * s + k] = sum * inv[k];
        }
        let mut d = a[i * s + i];
        for p in 0..i {
            d -= w[i * s + p] * a[i * s + p];
        }
        if d <= 0.0 || !d.is_finite() {
            return false;
        }
        inv[i] = 1.0 / d;
    }
    for i in 0..s {
        let mut sum = b[i];
        for p in 0..i {
            sum -= a[i * s + p] * b[p];
        }
        b[i] = sum;
    }
    for i in (0..s).rev() {
        let mut sum = b[i] * inv[i];
        for p in i + 1..s {
            sum -= a[p * s + i] * b[p];
        }
        b[i] = sum;
    }
    true
}

/// [`ldl_solve`] of a fixed size: the same arithmetic on arrays, which the compiler
/// unrolls (the 6×6 system of a full-pose task is most of a solve's time: 2.5× faster
/// than the Cholesky factorisation with its six dependent square roots).
#[inline(always)]
fn ldl_solve_n<const S: usize>(a: &mut [[f64; S]; S], b: &mut [f64; S]) -> bool {
    let mut inv = [0.0f64; S];
    let mut w = [[0.0f64; S]; S];
    for i in 0..S {
        for k in 0..i {
            let mut sum = a[i][k];
            for p in 0..k {
                sum -= w[i][p] * a[k][p];
            }
            w[i][k] = sum;
            a[i][k] = sum * inv[k];
        }
        let mut d = a[i][i];
        for p in 0..i {
            d -= w[i][p] * a[i][p];
        }
        if d <= 0.0 || !d.is_finite() {
            return false;
        }
        inv[i] = 1.0 / d;
    }
    for i in 0..S {
        let mut sum = b[i];
        for p in 0..i {
            sum -= a[i][p] * b[p];
        }
        b[i] = sum;
    }
    for i in (0..S).rev() {
        let mut sum = b[i] * inv[i];
        for p in i + 1..S {
            sum -= a[p][i] * b[p];
        }
        b[i] = sum;
    }
    true
}

/// The damped least-squares step with some joints held: dq_c = `fixed[c]` for the
/// pinned joints, and for the others dq = Jᵀ(J Jᵀ + λI)⁻¹ e' (m ≤ n) or
/// (JᵀJ + λI)⁻¹ Jᵀ e' (m > n) over their columns only, e' = e − Σ_pinned J_c fixed_c.
/// `j` is column-major m×n (see [`Scratch::j`]); false when the system could not be
/// solved. Leaves the step in `sc.dq`.
fn damped_step(j: &[f64], e: &[f64], m: usize, n: usize, lambda: f64, sc: &mut Scratch) -> bool {
    let Scratch {
        a,
        b,
        rest,
        g,
        w,
        inv,
        dq,
        pinned,
        fixed,
        ..
    } = sc;
    rest.copy_from_slice(e);
    for c in (0..n).filter(|&c| pinned[c]) {
        for (r, x) in rest.iter_mut().enumerate() {
            *x -= j[c * m + r] * fixed[c];
        }
    }
    if m <= n {
        // A from the Gram matrix with the pinned columns taken out; should rounding in
        // that subtraction leave it not positive definite (a rank-deficient free set
        // and λ near its floor), A again from the free columns alone.
        let any_pinned = pinned.iter().any(|&p| p);
        let ok = match m {
            6 => {
                rows_step::<6>(j, rest, lambda, pinned, Some(g), dq)
                    || any_pinned && rows_step::<6>(j, rest, lambda, pinned, None, dq)
            }
            3 => {
                rows_step::<3>(j, rest, lambda, pinned, Some(g), dq)
                    || any_pinned && rows_step::<3>(j, rest, lambda, pinned, None, dq)
            }
            _ => {
                let mut solve = |from_gram: bool| {
                    if from_gram {
                        a.copy_from_slice(g);
                    } else {
                        a.iter_mut().for_each(|x| *x = 0.0);
                    }
                    for c in (0..n).filter(|&c| pinned[c] == from_gram) {
                        let col = &j[c * m..c * m + m];
                        let sign = if from_gram { -1.0 } else { 1.0 };
                        for r in 0..m {
                            for k in 0..=r {
                                a[r * m + k] += sign * (col[r] * col[k]);
                            }
                        }
                    }
                    for r in 0..m {
                        a[r * m + r] += lambda;
                    }
                    b[..m].copy_from_slice(rest);
                    ldl_solve(a, &mut b[..m], m, w, inv)
                };
                let solved = solve(true) || any_pinned && solve(false);
                if solved {
                    for (c, d) in dq.iter_mut().enumerate() {
                        let col = &j[c * m..c * m + m];
                        *d = col.iter().zip(&b[..m]).map(|(x, y)| x * y).sum();
                    }
                }
                solved
            }
        };
        if !ok {
            return false;
        }
    } else {
        // Pinned joints keep their row and column out: identity there, right side 0.
        for r in 0..n {
            for c in 0..=r {
                a[r * n + c] = if pinned[r] || pinned[c] {
                    if r == c { 1.0 } else { 0.0 }
                } else {
                    g[r * n + c] + if r == c { lambda } else { 0.0 }
                };
            }
            b[r] = if pinned[r] {
                0.0
            } else {
                let cr = &j[r * m..r * m + m];
                cr.iter().zip(rest.iter()).map(|(x, y)| x * y).sum()
            };
        }
        if !ldl_solve(a, &mut b[..n], n, w, inv) {
            return false;
        }
        dq.copy_from_slice(&b[..n]);
    }
    for c in (0..n).filter(|&c| pinned[c]) {
        dq[c] = fixed[c];
    }
    true
}

/// [`damped_step`]'s m ≤ n case for m = M rows on arrays: A = λI plus G − Σ_pinned
/// J_c J_cᵀ with the Gram matrix `g`, or plus Σ_free J_c J_cᵀ without it; y = A⁻¹ e',
/// dq_c = J_cᵀ y (the pinned joints' entries are set by the caller).
#[inline(always)]
fn rows_step<const M: usize>(
    j: &[f64],
    rest: &[f64],
    lambda: f64,
    pinned: &[bool],
    g: Option<&[f64]>,
    dq: &mut [f64],
) -> bool {
    let cols = j.as_chunks::<M>().0;
    // The lower triangle of A (all that the factorisation reads).
    let mut a = [[0.0f64; M]; M];
    let sign = if let Some(g) = g {
        for (r, row) in a.iter_mut().enumerate() {
            row[..=r].copy_from_slice(&g[r * M..r * M + r + 1]);
        }
        -1.0
    } else {
        1.0
    };
    let from_gram = g.is_some();
    for (col, _) in cols.iter().zip(pinned).filter(|(_, p)| **p == from_gram) {
        for r in 0..M {
            let cr = col[r];
            for k in 0..=r {
                a[r][k] += sign * (cr * col[k]);
            }
        }
    }
    for (r, row) in a.iter_mut().enumerate() {
        row[r] += lambda;
    }
    let mut y = [0.0f64; M];
    y.copy_from_slice(&rest[..M]);
    if !ldl_solve_n(&mut a, &mut y) {
        return false;
    }
    for (d, col) in dq.iter_mut().zip(cols) {
        let mut sum = 0.0;
        for r in 0..M {
            sum += col[r] * y[r];
        }
        *d = sum;
    }
    true
}

/// `sc.g` of the task Jacobian `j` (m×n column-major): J Jᵀ when m ≤ n, JᵀJ otherwise
/// (lower triangles, row-major).
fn gram(j: &[f64], m: usize, n: usize, g: &mut [f64]) {
    if m <= n {
        match m {
            6 => gram_rows::<6>(j, g),
            3 => gram_rows::<3>(j, g),
            _ => {
                g.iter_mut().for_each(|x| *x = 0.0);
                for col in j.chunks_exact(m) {
                    for r in 0..m {
                        for k in 0..=r {
                            g[r * m + k] += col[r] * col[k];
                        }
                    }
                }
            }
        }
    } else {
        for r in 0..n {
            let cr = &j[r * m..r * m + m];
            for c in 0..=r {
                let cc = &j[c * m..c * m + m];
                g[r * n + c] = cr.iter().zip(cc).map(|(x, y)| x * y).sum();
            }
        }
    }
}

/// [`gram`]'s J Jᵀ on arrays for M rows.
#[inline(always)]
fn gram_rows<const M: usize>(j: &[f64], g: &mut [f64]) {
    let mut a = [[0.0f64; M]; M];
    for col in j.as_chunks::<M>().0 {
        for r in 0..M {
            let cr = col[r];
            for k in 0..=r {
                a[r][k] += cr * col[k];
            }
        }
    }
    for (r, row) in a.iter().enumerate() {
        g[r * M..r * M + r + 1].copy_from_slice(&row[..=r]);
    }
}

/// The limits of the actuated joints' velocity entries (nv; a ball's three
/// unlimited), which of them move any target frame and which are held at the seed.
/// Where q has one entry per velocity entry, `q_of_v` maps them; a ball's quaternion
/// is not clamped, wrapped or limited (its q and v positions are in `balls`).
struct Joints {
    lower: Vec<f64>,
    upper: Vec<f64>,
    rotational: Vec<bool>,
    moves: Vec<bool>,
    /// Not movable in the task: never stepped, kept at the seed by restarts.
    held: Vec<bool>,
    /// q index of each velocity entry of a one-coordinate joint; `None` for a ball's.
    q_of_v: Vec<Option<usize>>,
    /// (q index, v index) of each ball.
    balls: Vec<(usize, usize)>,
}

impl Joints {
    fn of(model: &RobotModel, task: &IkTask) -> Self {
        let n = model.nv();
        let mut moves = vec![false; n];
        for &f in &task.frames {
            for k in model.support(f) {
                let j = &model.joints[k];
                if j.multiplier != 0.0 {
                    moves[j.v_index..j.v_index + j.jtype.nv()].fill(true);
                }
            }
        }
        let held: Vec<bool> = (0..n)
            .map(|i| task.movable.get(i).is_some_and(|m| !m))
            .collect();
        for (m, h) in moves.iter_mut().zip(&held) {
            *m &= !h;
        }
        let (mut lower, mut upper, mut rotational) = (vec![], vec![], vec![]);
        let (mut q_of_v, mut balls) = (vec![], vec![]);
        for j in &model.actuated {
            if j.jtype == crate::model::JointType::Ball {
                balls.push((j.q_index, j.v_index));
                for _ in 0..3 {
                    lower.push(f64::NEG_INFINITY);
                    upper.push(f64::INFINITY);
                    rotational.push(false);
                    q_of_v.push(None);
                }
            } else {
                lower.push(j.lower);
                upper.push(j.upper);
                rotational.push(j.jtype.is_rotational());
                q_of_v.push(Some(j.q_index));
            }
        }
        Self {
            lower,
            upper,
            rotational,
            moves,
            held,
            q_of_v,
            balls,
        }
    }

    /// Each one-coordinate joint clamped into its limits; a ball's quaternion
    /// normalised.
    fn clamp(&self, q: &mut [f64]) {
        for (i, iq) in self.q_of_v.iter().enumerate() {
            if let Some(iq) = *iq {
                q[iq] = q[iq].clamp(self.lower[i], self.upper[i]);
            }
        }
        for &(iq, _) in &self.balls {
            crate::model::normalize_quaternion(&mut q[iq..iq + 4]);
        }
    }

    fn inside(&self, q: &[f64]) -> bool {
        self.q_of_v
            .iter()
            .enumerate()
            .all(|(i, iq)| iq.is_none_or(|iq| q[iq] >= self.lower[i] && q[iq] <= self.upper[i]))
    }

    /// Moves every rotational joint of `q` to its 2π-equivalent nearest `seed` among
    /// those inside its limits (q's own value when it is the nearest or the only one);
    /// true when a joint moved.
    fn wrap_near(&self, q: &mut [f64], seed: &[f64]) -> bool {
        use std::f64::consts::TAU;
        let mut moved = false;
        for (v, iq) in self.q_of_v.iter().enumerate() {
            let Some(i) = *iq else { continue };
            if !self.rotational[v] {
                continue;
            }
            let k0 = ((seed[i] - q[i]) / TAU).round();
            let mut best = q[i];
            for k in [k0 - 1.0, k0, k0 + 1.0] {
                let c = q[i] + k * TAU;
                if c >= self.lower[v]
                    && c <= self.upper[v]
                    && (c - seed[i]).abs() < (best - seed[i]).abs()
                {
                    best = c;
                }
            }
            moved |= best.to_bits() != q[i].to_bits();
            q[i] = best;
        }
        moved
    }

    /// A restart point: uniform inside the limits (or within `max_step` of the seed)
    /// for the joints that move a target frame, the seed for the others; a ball that
    /// moves a frame a random rotation (uniform, or the seed's turned by at most
    /// `max_step` rad about a random axis).
    fn random(&self, seed: &[f64], max_step: Option<f64>, rng: &mut SplitMix64, q: &mut [f64]) {
        use std::f64::consts::PI;
        for v in 0..self.q_of_v.len() {
            let u = rng.unit();
            let Some(i) = self.q_of_v[v] else { continue };
            if !self.moves[v] {
                q[i] = seed[i];
                continue;
            }
            let (mut lo, mut hi) = (self.lower[v], self.upper[v]);
            if let Some(step) = max_step {
                lo = lo.max(seed[i] - step);
                hi = hi.min(seed[i] + step);
            }
            if !lo.is_finite() || !hi.is_finite() {
                let span = if self.rotational[v] {
                    PI
                } else {
                    PRISMATIC_SPAN
                };
                lo = if lo.is_finite() { lo } else { seed[i] - span };
                hi = if hi.is_finite() { hi } else { seed[i] + span };
            }
            q[i] = lo + u * (hi - lo);
        }
        for &(iq, iv) in &self.balls {
            let w = &mut q[iq..iq + 4];
            if !self.moves[iv..iv + 3].iter().any(|m| *m) {
                w.copy_from_slice(&seed[iq..iq + 4]);
                continue;
            }
            let quat = |w: &[f64]| {
                nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                    w[0], w[1], w[2], w[3],
                ))
            };
            let r = match max_step {
                // Shoemake's uniform random rotation.
                None => {
                    let (u1, u2, u3) = (rng.unit(), rng.unit(), rng.unit());
                    let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
                    let (t2, t3) = (std::f64::consts::TAU * u2, std::f64::consts::TAU * u3);
                    quat(&[b * t3.cos(), a * t2.sin(), a * t2.cos(), b * t3.sin()])
                }
                Some(step) => {
                    let axis =
                        Vector3::new(rng.unit(), rng.unit(), rng.unit()).map(|x| 2.0 * x - 1.0);
                    let axis = if axis.norm() > 1e-9 {
                        axis.normalize()
                    } else {
                        Vector3::x()
                    };
                    quat(&seed[iq..iq + 4])
                        * nalgebra::UnitQuaternion::from_scaled_axis(
                            axis * (step.min(PI) * rng.unit()),
                        )
                }
            };
            let c = r.into_inner();
            w.copy_from_slice(&[c.w, c.i, c.j, c.k]);
            crate::model::normalize_quaternion(w);
        }
    }

    /// Smallest distance to a limit as a fraction of the range (1 when unlimited).
    fn margin(&self, q: &[f64]) -> f64 {
        let mut m = 1.0f64;
        for (i, iq) in self.q_of_v.iter().enumerate() {
            let Some(iq) = *iq else { continue };
            let x = q[iq];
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
    /// The task's closed form, when the arm has one, its solutions of the current
    /// target (nq each) and their order of use (distance to the seed, index).
    closed: Option<ClosedForm>,
    starts: Vec<f64>,
    order: Vec<(f64, usize)>,
}

impl<'a> IkSolver<'a> {
    /// A solver of `task` on `model`.
    pub fn new(model: &'a RobotModel, task: &'a IkTask) -> Self {
        let nq = model.nq();
        Self {
            model,
            task,
            joints: Joints::of(model, task),
            sc: Scratch::new(task.frames.len() * task.rows.len(), model.nv()),
            seed: vec![0.0; nq],
            q: vec![0.0; nq],
            q_try: vec![0.0; nq],
            closed: ClosedForm::of(model, task),
            starts: Vec::new(),
            order: Vec::new(),
        }
    }

    /// The closed form's solutions of `target` as starts: each moved to the
    /// 2π-equivalents nearest the seed inside the limits, those outside a limit or
    /// the step limit left out, nearest the seed first; of the first branch (a 7R
    /// arm's held joint at the seed's value, then at other values) that leaves any.
    /// Returns how many.
    fn closed_starts(&mut self, target: &Pose, opts: &IkOptions) -> usize {
        let Some(cf) = &self.closed else { return 0 };
        let nq = self.seed.len();
        self.order.clear();
        let mut branch = 0;
        while self.order.is_empty() {
            let Some(count) = cf.solve(target, &self.seed, branch, &mut self.starts) else {
                break;
            };
            branch += 1;
            for (i, s) in self.starts.chunks_mut(nq).take(count).enumerate() {
                self.joints.wrap_near(s, &self.seed);
                let within_step = opts
                    .max_step
                    .is_none_or(|m| s.iter().zip(&self.seed).all(|(a, b)| (a - b).abs() <= m));
                if self.joints.inside(s) && within_step {
                    self.order.push((distance(s, &self.seed), i));
                }
            }
        }
        // Stable: equal distances keep the closed form's order.
        self.order.sort_by(|a, b| a.0.total_cmp(&b.0));
        self.order.len()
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
        self.seed.copy_from_slice(seed);
        self.joints.clamp(&mut self.seed);
        // With a closed form: first the seed as it is (a solved seed is answered with
        // its own bits), then the closed form's solutions, then the descent from the
        // seed and the random restarts.
        let mut seed_first = true;
        let closed = if self.closed.is_some() && targets.len() == 1 {
            let seed_solves = {
                let (ep, eo) = evaluate(
                    self.model,
                    ws,
                    self.task,
                    targets,
                    &self.seed,
                    &mut self.sc.e,
                );
                ep <= opts.position_tolerance && eo <= opts.orientation_tolerance
            };
            seed_first = seed_solves;
            if seed_solves && opts.solutions <= 1 {
                0
            } else {
                self.closed_starts(&targets[0], opts)
            }
        } else {
            0
        };
        // A closed form of a 6R arm gives all of its finitely many solutions: once
        // they are tried and one holds, restarts could only find them again.
        let closed_complete = self.closed.as_ref().is_some_and(ClosedForm::complete);
        let IkSolver {
            model,
            task,
            joints,
            sc,
            seed: clamped,
            q,
            q_try,
            starts,
            order,
            ..
        } = self;
        let (model, task) = (*model, *task);
        let n = model.nv();
        let m = task.frames.len() * task.rows.len();
        let seed: &[f64] = clamped;
        let nq = seed.len();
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
            // The seed, then the closed form's starts, when the seed solves the target
            // as it is; else the starts, then the seed; then random restarts.
            let (seed_at, first_start) = if seed_first { (0, 1) } else { (closed, 0) };
            if closed > 0
                && closed_complete
                && !found.is_empty()
                && attempts >= first_start + closed
            {
                break;
            }
            if attempts == seed_at {
                q.copy_from_slice(seed);
            } else if attempts >= first_start && attempts < first_start + closed {
                let i = order[attempts - first_start].1;
                q.copy_from_slice(&starts[i * nq..(i + 1) * nq]);
            } else {
                joints.random(seed, opts.max_step, &mut rng, q);
            }
            attempts += 1;
            let (used, errs) = descend(model, ws, task, targets, joints, opts, tol, q, q_try, sc);
            iterations += used;
            // Verify the q that would be returned: wrapped, inside the limits, the
            // errors of its own FK (the descent's last accepted evaluation was of these bits,
            // unless the wrap moved a joint).
            let (ep, eo) = if joints.wrap_near(q, seed) {
                evaluate(model, ws, task, targets, q, &mut sc.e)
            } else {
                errs
            };
            let within_step = opts.max_step.is_none_or(|s| {
                if model.has_ball() {
                    model.difference(seed, q).iter().all(|d| d.abs() <= s)
                } else {
                    q.iter().zip(seed).all(|(a, b)| (a - b).abs() <= s)
                }
            });
            let inside = joints.inside(q);
            let sol = |q: &[f64]| IkSolution {
                q: q.to_vec(),
                position_error: ep,
                orientation_error: eo,
                score: 0.0,
            };
            if ep <= tol.0 && eo <= tol.1 && inside && within_step {
                if found
                    .iter()
                    .all(|s| q_distance(model, &s.q, q) >= opts.min_distance)
                {
                    found.push(sol(q));
                }
            } else {
                // Relative to the tolerances, so that metres and radians compare.
                let badness =
                    (ep / tol.0.max(f64::MIN_POSITIVE)).max(eo / tol.1.max(f64::MIN_POSITIVE));
                let better = best_failure.as_ref().is_none_or(|(b, _)| badness < *b);
                if better && within_step && inside {
                    best_failure = Some((badness, sol(q)));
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
                    let (ep, eo) = evaluate(model, ws, task, targets, seed, &mut sc.e);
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
                    Select::Seed => -q_distance(model, &s.q, seed),
                    Select::LimitMargin => joints.margin(&s.q),
                    Select::Manipulability => {
                        evaluate(model, ws, task, targets, &s.q, &mut sc.e);
                        // Unweighted: √det of J Jᵀ, not of the descent's weighted J.
                        task_jacobian(model, ws, task, 1.0, &mut sc.full, &mut sc.j);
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
/// `opts.max_iterations` iterations; returns the iterations used and the errors of the
/// final q (from an FK of q's own bits).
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
) -> (usize, Errors) {
    let n = model.nv();
    let m = sc.e.len();
    let mut errs = evaluate(model, ws, task, targets, q, &mut sc.e);
    let mut energy = half_sq(&sc.e);
    let mut mu = MU_START;
    // The energy at the start of the last STALL_WINDOW + 1 iterations.
    let mut history = [f64::INFINITY; STALL_WINDOW + 1];
    let mut used = 0;
    let mut jacobian_of_q = false;
    while used < opts.max_iterations {
        if errs.0 <= MARGIN * tol.0 && errs.1 <= MARGIN * tol.1 {
            break;
        }
        history[used % (STALL_WINDOW + 1)] = energy;
        if used >= STALL_WINDOW
            && energy > STALL_FACTOR * history[(used - STALL_WINDOW) % (STALL_WINDOW + 1)]
            && (errs.0 > STALL_ABOVE * tol.0 || errs.1 > STALL_ABOVE * tol.1)
        {
            break;
        }
        if !jacobian_of_q {
            task_jacobian(model, ws, task, POSITION_WEIGHT, &mut sc.full, &mut sc.j);
            gram(&sc.j, m, n, &mut sc.g);
            jacobian_of_q = true;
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
        if joints.balls.is_empty() {
            for i in 0..n {
                q_try[i] = q[i] + scale * sc.dq[i];
            }
        } else {
            // q ⊕ scale·dq: a ball turns about its moving axes.
            q_try.copy_from_slice(&model.integrate(q, &sc.dq, scale));
        }
        joints.clamp(q_try);
        let errs_try = evaluate(model, ws, task, targets, q_try, &mut sc.e_try);
        let energy_try = half_sq(&sc.e_try);
        if energy_try < energy {
            q.copy_from_slice(q_try);
            std::mem::swap(&mut sc.e, &mut sc.e_try);
            errs = errs_try;
            energy = energy_try;
            mu = (mu * MU_DOWN).max(MU_MIN);
            jacobian_of_q = false;
        } else {
            mu *= MU_UP;
            if mu > MU_MAX {
                break;
            }
        }
    }
    (used, errs)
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
    // The held joints are pinned where they are; the others start free.
    for (i, &h) in joints.held.iter().enumerate() {
        sc.pinned[i] = h;
        if h {
            sc.fixed[i] = 0.0;
        }
    }
    let mut ok = damped_step(&j, &e, m, n, lambda, sc);
    for _ in 0..4 {
        if !ok {
            break;
        }
        let mut more = false;
        for (i, iq) in joints.q_of_v.iter().enumerate() {
            let Some(iq) = *iq else { continue };
            let qi = q[iq];
            let to = qi + sc.dq[i];
            if !sc.pinned[i] && (to < joints.lower[i] || to > joints.upper[i]) {
                sc.pinned[i] = true;
                sc.fixed[i] = to.clamp(joints.lower[i], joints.upper[i]) - qi;
                more = true;
            }
        }
        if !more {
            break;
        }
        // The pinned joints move onto their limits; the rest solve what remains.
        ok = damped_step(&j, &e, m, n, lambda, sc);
    }
    sc.j = j;
    sc.e = e;
    ok
}

/// The distance between two configurations: Euclidean over q, or in a model with
/// balls the norm of their [`RobotModel::difference`] (a ball's part its rotation
/// angle).
fn q_distance(model: &RobotModel, a: &[f64], b: &[f64]) -> f64 {
    if model.has_ball() {
        model
            .difference(a, b)
            .iter()
            .map(|x| x * x)
            .sum::<f64>()
            .sqrt()
    } else {
        distance(a, b)
    }
}

/// Euclidean distance between two joint vectors.
fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// √det(J Jᵀ) (m ≤ n) or √det(JᵀJ) of a column-major m×n J.
fn manipulability(j: &[f64], m: usize, n: usize) -> f64 {
    let jm = nalgebra::DMatrix::from_column_slice(m, n, j);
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

    pub(crate) fn robot(file: &str) -> RobotModel {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("robots")
            .join(file);
        load_model_file(&path).expect("bundled robot")
    }

    /// A configuration uniform inside the limits (±π where unlimited).
    pub(crate) fn random_q(model: &RobotModel, rng: &mut SplitMix64) -> Vec<f64> {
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
            ..Default::default()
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
    fn ldl_solves_like_nalgebra_in_both_forms() {
        let mut rng = SplitMix64::new(3, 4);
        for s in 1..9 {
            let a = nalgebra::DMatrix::from_fn(s, s, |_, _| rng.unit() - 0.5);
            let spd = &a * a.transpose() + nalgebra::DMatrix::identity(s, s) * 1e-3;
            let b = nalgebra::DVector::from_fn(s, |_, _| rng.unit());
            let want = spd.clone().lu().solve(&b).expect("regular");
            let mut flat: Vec<f64> = (0..s * s).map(|k| spd[(k / s, k % s)]).collect();
            let mut x: Vec<f64> = b.iter().copied().collect();
            let (mut w, mut inv) = (vec![0.0; s * s], vec![0.0; s]);
            assert!(ldl_solve(&mut flat, &mut x, s, &mut w, &mut inv));
            for i in 0..s {
                assert!(
                    (x[i] - want[i]).abs() < 1e-9 * want.amax().max(1.0),
                    "s {s}"
                );
            }
        }
        let mut not_pd = vec![1.0, 2.0, 2.0, 1.0];
        let (mut w, mut inv) = (vec![0.0; 4], vec![0.0; 2]);
        assert!(!ldl_solve(
            &mut not_pd,
            &mut [1.0, 1.0],
            2,
            &mut w,
            &mut inv
        ));
        assert!(!ldl_solve_n(&mut [[1.0, 2.0], [2.0, 1.0]], &mut [1.0, 1.0]));
        // The fixed-size form gives the same bits as the general one.
        for _ in 0..20 {
            let a = nalgebra::DMatrix::from_fn(6, 6, |_, _| rng.unit() - 0.5);
            let spd = &a * a.transpose() + nalgebra::DMatrix::identity(6, 6) * 1e-6;
            let mut flat: Vec<f64> = (0..36).map(|k| spd[(k / 6, k % 6)]).collect();
            let mut fixed: [[f64; 6]; 6] =
                std::array::from_fn(|i| std::array::from_fn(|k| spd[(i, k)]));
            let b: [f64; 6] = std::array::from_fn(|_| rng.unit());
            let (mut x, mut y) = (b.to_vec(), b);
            let (mut w, mut inv) = (vec![0.0; 36], vec![0.0; 6]);
            assert!(ldl_solve(&mut flat, &mut x, 6, &mut w, &mut inv));
            assert!(ldl_solve_n(&mut fixed, &mut y));
            assert_eq!(x, y.to_vec());
        }
    }

    #[test]
    fn the_damped_step_with_pinned_joints_is_damped_least_squares_on_the_free_ones() {
        let mut rng = SplitMix64::new(5, 6);
        // m = 6 and 3 (the fixed-size forms), 4 (general, m ≤ n), 12 > n = 8 (JᵀJ form).
        for m in [6, 3, 4, 12] {
            let n = 8;
            let mut sc = Scratch::new(m, n);
            let j: Vec<f64> = (0..m * n).map(|_| rng.unit() - 0.5).collect();
            let e: Vec<f64> = (0..m).map(|_| rng.unit() - 0.5).collect();
            let lambda = 1e-3;
            for (c, p) in sc.pinned.iter_mut().enumerate() {
                *p = c == 2 || c == 5;
            }
            sc.fixed[2] = 0.25;
            sc.fixed[5] = -0.5;
            gram(&j, m, n, &mut sc.g);
            assert!(damped_step(&j, &e, m, n, lambda, &mut sc));
            let jm = nalgebra::DMatrix::from_column_slice(m, n, &j);
            let free: Vec<usize> = (0..n).filter(|&c| c != 2 && c != 5).collect();
            let jf = jm.select_columns(&free);
            let rest = nalgebra::DVector::from_column_slice(&e)
                - jm.column(2) * 0.25
                - jm.column(5) * -0.5;
            let want = if m <= n {
                jf.transpose()
                    * (&jf * jf.transpose() + nalgebra::DMatrix::identity(m, m) * lambda)
                        .lu()
                        .solve(&rest)
                        .expect("regular")
            } else {
                (jf.transpose() * &jf
                    + nalgebra::DMatrix::identity(free.len(), free.len()) * lambda)
                    .lu()
                    .solve(&(jf.transpose() * &rest))
                    .expect("regular")
            };
            assert_eq!((sc.dq[2], sc.dq[5]), (0.25, -0.5), "m {m}");
            for (k, &c) in free.iter().enumerate() {
                assert!((sc.dq[c] - want[k]).abs() < 1e-10, "m {m} joint {c}");
            }
            if m <= n {
                // A Gram matrix that the pinned columns' subtraction leaves indefinite
                // (as rounding could, near λ's floor): A is built from the free
                // columns instead, and the step is the same.
                for r in 0..m {
                    sc.g[r * m + r] -= 10.0;
                }
                sc.dq.iter_mut().for_each(|d| *d = f64::NAN);
                assert!(damped_step(&j, &e, m, n, lambda, &mut sc), "m {m}");
                for (k, &c) in free.iter().enumerate() {
                    assert!(
                        (sc.dq[c] - want[k]).abs() < 1e-10,
                        "m {m} joint {c}, rebuilt"
                    );
                }
            }
        }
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

    pub(crate) fn solve_one(
        model: &RobotModel,
        task: &IkTask,
        targets: &[Pose],
        seed: &[f64],
        opts: &IkOptions,
    ) -> IkOutcome {
        solve_one_stream(model, task, targets, seed, opts, 0)
    }

    /// A bundled robot and the full-pose task of its frame `frame`.
    fn full_pose_task(file: &str, frame: &str) -> (RobotModel, IkTask) {
        let model = robot(file);
        let task = IkTask {
            frames: vec![model.frame_id(frame).expect("frame")],
            rows: RowSet::all(),
            ..Default::default()
        };
        (model, task)
    }

    /// [`solve`] with a fresh workspace and solver, restarts from stream `stream`.
    fn solve_one_stream(
        model: &RobotModel,
        task: &IkTask,
        targets: &[Pose],
        seed: &[f64],
        opts: &IkOptions,
        stream: u64,
    ) -> IkOutcome {
        let mut ws = Workspace::new(model);
        solve(model, &mut ws, task, targets, seed, opts, stream, &|| false).expect("not stopped")
    }

    #[test]
    fn manipulability_ranks_by_the_plain_jacobian() {
        let (model, task) = full_pose_task("panda.urdf", "panda_hand_tcp");
        let tcp = task.frames[0];
        let mut rng = SplitMix64::new(11, 12);
        let target = poses_at(&model, &[tcp], &random_q(&model, &mut rng))[0];
        let opts = IkOptions {
            solutions: 3,
            select: Select::Manipulability,
            max_attempts: 200,
            ..IkOptions::default()
        };
        let out = solve_one(&model, &task, &[target], &mid_seed(&model), &opts);
        assert!(out.converged && out.solutions.len() >= 2, "{out:?}");
        let mut ws = Workspace::new(&model);
        let mut full = Matrix6xX::zeros(model.dof());
        for pair in out.solutions.windows(2) {
            assert!(pair[0].score >= pair[1].score);
        }
        for s in &out.solutions {
            forward_kinematics(&model, &mut ws, &s.q).expect("fk");
            frame_jacobian(&model, &ws, tcp, None, Reference::Base, &mut full);
            let want = (&full * full.transpose()).determinant().max(0.0).sqrt();
            assert!(
                (s.score - want).abs() <= 1e-9 * want.max(1e-3),
                "{} vs {want}",
                s.score
            );
        }
    }

    #[test]
    fn planar_2r_position_only_finds_both_elbows_as_the_closed_form() {
        let model = robot("planar_2r.urdf");
        let tip = model.frame_id("tip").expect("tip");
        let task = IkTask {
            frames: vec![tip],
            rows: RowSet::from_names(&["vx", "vy"]).expect("rows"),
            ..Default::default()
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
            ..Default::default()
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
        let (model, task) = full_pose_task("dual_arm.urdf", "left_finger_r");
        let finger = task.frames[0];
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
        let (model, task) = full_pose_task("ur5e.urdf", "tool0");
        let tool = task.frames[0];
        let opts = IkOptions::default();
        let target = Pose::translation(3.0, 0.0, 0.5);
        let out = solve_one(&model, &task, &[target], &mid_seed(&model), &opts);
        assert!(!out.converged);
        assert_eq!(out.attempts, opts.max_attempts);
        // Every attempt stalls far from the target and stops early (without the stall
        // rule each would take all 15 iterations).
        assert!(
            out.iterations <= opts.max_attempts * 8,
            "{} iterations in {} attempts",
            out.iterations,
            out.attempts
        );
        let s = &out.solutions[0];
        assert!(inside_limits(&model, &s.q));
        let (ep, eo) = check_errors(&model, &[tool], &[target], &s.q);
        assert!((ep - s.position_error).abs() < 1e-12 && (eo - s.orientation_error).abs() < 1e-9);
        // The arm reaches about 1.2 m: the best attempt is about 1.8 m short.
        assert!(ep > 1.5, "{ep}");
    }

    #[test]
    fn one_reused_solver_gives_each_target_the_bits_of_a_fresh_one_in_any_order() {
        // Panda: descents and restarts; iiwa14 and UR5e: closed-form starts.
        for (file, frame) in [
            ("panda.urdf", "panda_hand_tcp"),
            ("iiwa14.urdf", "iiwa_link_ee"),
            ("ur5e.urdf", "tool0"),
        ] {
            reused_solver_matches_fresh(file, frame);
        }
    }

    fn reused_solver_matches_fresh(file: &str, frame: &str) {
        let (model, task) = full_pose_task(file, frame);
        let ee = task.frames[0];
        let mut rng = SplitMix64::new(21, 22);
        let cases: Vec<(Vec<Pose>, Vec<f64>)> = (0..12)
            .map(|_| {
                let goal = random_q(&model, &mut rng);
                (poses_at(&model, &[ee], &goal), random_q(&model, &mut rng))
            })
            .collect();
        let opts = IkOptions::default();
        let fresh: Vec<IkOutcome> = cases
            .iter()
            .enumerate()
            .map(|(i, (t, s))| solve_one_stream(&model, &task, t, s, &opts, i as u64))
            .collect();
        if file == "panda.urdf" {
            assert!(fresh.iter().any(|o| o.attempts > 1), "restarts used");
        }
        assert!(fresh.iter().all(|o| o.converged), "{file}");
        let mut solver = IkSolver::new(&model, &task);
        let mut ws = Workspace::new(&model);
        for order in [
            (0..cases.len()).collect::<Vec<_>>(),
            (0..cases.len()).rev().collect(),
        ] {
            for i in order {
                let (t, s) = &cases[i];
                let o = solver
                    .solve(&mut ws, t, s, &opts, i as u64, &|| false)
                    .expect("not stopped");
                assert_eq!(o, fresh[i], "{file} target {i}");
            }
        }
    }

    #[test]
    fn a_step_past_a_limit_lands_on_it_and_the_other_joints_solve_the_rest() {
        let (m, n) = (6, 8);
        let mut rng = SplitMix64::new(31, 32);
        let j: Vec<f64> = (0..m * n).map(|_| rng.unit() - 0.5).collect();
        let e: Vec<f64> = (0..m).map(|_| rng.unit() - 0.5).collect();
        let lambda = 1e-3;
        let mut sc = Scratch::new(m, n);
        sc.j.copy_from_slice(&j);
        sc.e.copy_from_slice(&e);
        gram(&j, m, n, &mut sc.g);
        let q = vec![0.0; n];
        // The free step, then limits that its largest move passes by half.
        let loose = Joints {
            lower: vec![-100.0; n],
            upper: vec![100.0; n],
            rotational: vec![true; n],
            moves: vec![true; n],
            held: vec![false; n],
            q_of_v: (0..n).map(Some).collect(),
            balls: Vec::new(),
        };
        assert!(limited_step(&loose, &q, m, n, lambda, &mut sc));
        let free_step = sc.dq.clone();
        let k = (0..n)
            .max_by(|&a, &b| free_step[a].abs().total_cmp(&free_step[b].abs()))
            .expect("joints");
        let mut tight = loose;
        if free_step[k] > 0.0 {
            tight.upper[k] = free_step[k] / 2.0;
        } else {
            tight.lower[k] = free_step[k] / 2.0;
        }
        assert!(limited_step(&tight, &q, m, n, lambda, &mut sc));
        assert_eq!(sc.dq[k], free_step[k] / 2.0, "joint {k} lands on its limit");
        // The others: damped least squares on their columns for what joint k leaves.
        let jm = nalgebra::DMatrix::from_column_slice(m, n, &j);
        let others: Vec<usize> = (0..n).filter(|&c| c != k).collect();
        let jf = jm.select_columns(&others);
        let rest = nalgebra::DVector::from_column_slice(&e) - jm.column(k) * sc.dq[k];
        let want = jf.transpose()
            * (&jf * jf.transpose() + nalgebra::DMatrix::identity(m, m) * lambda)
                .lu()
                .solve(&rest)
                .expect("regular");
        for (i, &c) in others.iter().enumerate() {
            assert!((sc.dq[c] - want[i]).abs() < 1e-10, "joint {c}");
        }
        // The Jacobian and residual are handed back unchanged.
        assert_eq!(
            (sc.j.as_slice(), sc.e.as_slice()),
            (j.as_slice(), e.as_slice())
        );
    }

    #[test]
    fn the_same_target_and_index_give_the_same_bits_and_a_step_limit_holds() {
        let (model, task) = full_pose_task("panda.urdf", "panda_hand_tcp");
        let tcp = task.frames[0];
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
