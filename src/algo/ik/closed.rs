//! Closed-form position IK of two families of arms, found from the model's geometry at
//! zero joint values (URDF or DH, any multiplier and offset), in about a microsecond:
//! * [`ThreeParallel`]: 6R arms whose joints 2, 3 and 4 are parallel and whose axes 5
//!   and 6 meet: the Universal Robots family (UR3 … UR30);
//! * [`SphericalWrist`]: arms whose axes 1 and 2 meet (a shoulder), then an elbow, then
//!   a spherical wrist (three axes through one point): the PUMA 560 and other 6R
//!   industrial arms, and with one more joint between shoulder and elbow, held at a
//!   chosen value, the 7R S-R-S arms (KUKA LBR iiwa, LBR Med).
//!
//! Up to eight solutions per pose (per value of the held joint), by Paden–Kahan
//! subproblems on the arm's product of exponentials (the decompositions of Elias and
//! Wen's IK-Geo).
//!
//! The solutions are starts, not answers: [`super::IkSolver`] takes them (nearest
//! the seed first) before its seed and random restarts, runs its descent from each (none
//! is needed when the geometry is exact, one or two iterations when the model's axes
//! are parallel only to its detection tolerance) and verifies the q it returns as for
//! any other attempt. A target the closed form misses (out of reach, a singular wrist)
//! falls through to the iterative solver.
//!
//! The arm at zero joint values, in base axes: joint i turns about the line through
//! `c_i` with direction `h_i`, the tip sits at `T₀ = (R_T0, p_T0)`. Then
//! `R(q) = R₁⋯R_n R_T0` with `R_i = rot(h_i, θ_i)`, and a point x of the tip moves to
//! `e₁(e₂(⋯e_n(x)))`, `e_i(x) = R_i (x − c_i) + c_i`.
//!
//! Three parallel axes: with `c₅ = c₆` the intersection of axes 5 and 6, `p_ij = c_j − c_i`
//! and `p₆T = p_T0 − c₆`, `p(q) = c₁ + R₁ p₁₂ + R₁R₂ p₂₃ + R₁R₂R₃ p₃₄ + R₁⋯R₄ p₄₅ + R₁⋯R₆ p₆T`.
//! Rotations about h₂ leave h₂ fixed, so h₂ᵀR₂R₃R₄ = h₂ᵀ; that gives θ₁ (one
//! subproblem 4), θ₅ (subproblem 4), θ₆ and θ₂+θ₃+θ₄ (subproblem 1), θ₃ (subproblem 3
//! as 4) and θ₂ (subproblem 1).
//!
//! Spherical wrist: the wrist point w₀ does not move with the wrist joints, so the
//! target's wrist point `w = p_t − R_t R_T0ᵀ (p_T0 − w₀)` fixes the elbow (its distance
//! from the shoulder point, subproblem 3 as 4), then the shoulder pair (subproblem 2),
//! then the wrist's first two joints (subproblem 2 on the last axis) and its last
//! (subproblem 1).

use nalgebra::{Matrix3, Vector3};

use super::IkTask;
use crate::math::Pose;
use crate::model::RobotModel;

/// Axes within this (the norm of their cross product) count as parallel, lines this
/// close (m) as intersecting. Looser than the rounding of URDF angles (π/2 written
/// with 10 digits turns an axis by 2e-11): the descent polishes what is left.
const GEOMETRY_TOLERANCE: f64 = 1e-6;
/// How far past ±1 the cosine of subproblem 4 may be and count as tangent (a target
/// on the edge of the workspace, up to rounding).
const TANGENT: f64 = 1e-9;
/// Axes that the subproblems need apart must be at least this far from parallel.
const APART: f64 = 1e-3;

/// The closed form of one arm and tip frame (found by [`ThreeParallel::of`]).
#[derive(Debug, Clone)]
pub(crate) struct ThreeParallel {
    /// The six joints (their axes `chain.h`, the tip `chain.tip`).
    chain: Chain,
    /// Point on axis 1 and the offsets p₁₂ … p₄₅ (base axes, m).
    c1: Vector3<f64>,
    p12: Vector3<f64>,
    p23: Vector3<f64>,
    p34: Vector3<f64>,
    p45: Vector3<f64>,
    /// The tip from the wrist point c₆ at zero joint values.
    p6t: Vector3<f64>,
    /// h₃ = s₃ h₂, h₄ = s₄ h₂ (±1).
    s3: f64,
    s4: f64,
}

/// Rodrigues: the rotation by `theta` about the unit axis `k`.
fn rot(k: &Vector3<f64>, theta: f64) -> Matrix3<f64> {
    let (s, c) = theta.sin_cos();
    let kx = crate::math::skew(k);
    Matrix3::identity() + kx * s + kx * kx * (1.0 - c)
}

/// Subproblem 1: the θ that turns `p1` about the unit axis `k` closest onto `p2`.
/// `None` when p1 lies on the axis (every θ fits).
fn sp1(k: &Vector3<f64>, p1: &Vector3<f64>, p2: &Vector3<f64>) -> Option<f64> {
    let a = p1 - k * k.dot(p1);
    let b = p2 - k * k.dot(p2);
    if a.norm() < 1e-12 || b.norm() < 1e-12 {
        return None;
    }
    Some(k.dot(&a.cross(&b)).atan2(a.dot(&b)))
}

/// The zero, one or two solutions of a subproblem (no allocation).
#[derive(Debug, Clone, Copy)]
struct Roots<T: Copy + Default> {
    v: [T; 2],
    n: usize,
}

impl<T: Copy + Default> Roots<T> {
    fn of(v: &[T]) -> Self {
        let mut r = Roots {
            v: [T::default(); 2],
            n: v.len(),
        };
        r.v[..v.len()].copy_from_slice(v);
        r
    }

    fn as_slice(&self) -> &[T] {
        &self.v[..self.n]
    }
}

/// Subproblem 4: the θ with `hᵀ rot(k, θ) p = d` (two, one when tangent to within
/// [`TANGENT`]). Empty when no θ reaches d or hᵀ rot(k, θ) p does not depend on θ.
fn sp4(h: &Vector3<f64>, p: &Vector3<f64>, k: &Vector3<f64>, d: f64) -> Roots<f64> {
    let hk = h.dot(k) * k.dot(p);
    let a = h.dot(p) - hk;
    let b = h.dot(&k.cross(p));
    let r = a.hypot(b);
    if r < 1e-12 {
        return Roots::of(&[]);
    }
    let phi = b.atan2(a);
    let c = (d - hk) / r;
    if c.abs() > 1.0 + TANGENT {
        return Roots::of(&[]);
    }
    if c.abs() >= 1.0 {
        return Roots::of(&[if c > 0.0 {
            phi
        } else {
            phi + std::f64::consts::PI
        }]);
    }
    let w = c.acos();
    Roots::of(&[phi + w, phi - w])
}

/// The angle in (−π, π] of `x`.
fn wrap_pi(x: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let y = x.rem_euclid(TAU);
    if y > PI { y - TAU } else { y }
}

impl ThreeParallel {
    /// The closed form of `task` on `model`, when it has one: one frame, all six rows,
    /// a fixed base without balls, and exactly six joints moving the frame, all
    /// revolute or continuous, actuated (no mimic), free to move, with h₂ ∥ h₃ ∥ h₄,
    /// h₁ ∦ h₂, h₅ ∦ h₆ and axes 5 and 6 meeting, and nonzero upper arm and forearm.
    pub(crate) fn of(model: &RobotModel, task: &IkTask) -> Option<Self> {
        let chain = Chain::of(model, task, 6)?;
        let (h, c, tip) = (&chain.h, &chain.c, chain.tip);
        let parallel = |a: &Vector3<f64>, b: &Vector3<f64>| a.cross(b).norm() < GEOMETRY_TOLERANCE;
        if !parallel(&h[1], &h[2])
            || !parallel(&h[1], &h[3])
            || h[0].cross(&h[1]).norm() < APART
            || h[4].cross(&h[5]).norm() < APART
        {
            return None;
        }
        let wrist = meet(&c[4], &h[4], &c[5], &h[5])?;
        let in_plane = |v: Vector3<f64>| (v - h[1] * h[1].dot(&v)).norm();
        let (p23, p34) = (c[2] - c[1], c[3] - c[2]);
        if in_plane(p23) < APART || in_plane(p34) < APART {
            return None;
        }
        let (s3, s4) = (h[1].dot(&h[2]).signum(), h[1].dot(&h[3]).signum());
        Some(Self {
            c1: c[0],
            p12: c[1] - c[0],
            p23,
            p34,
            p45: wrist - c[3],
            p6t: tip.pos - wrist,
            s3,
            s4,
            chain,
        })
    }

    /// Writes the solutions for the tip at `target` into `out` (each a copy of `seed`,
    /// dim `model.nq()`, with the six joints' q entries set, angles in (−π, π] before
    /// the multiplier and offset) and returns how many (0 … 8; none for a pose out of
    /// reach).
    pub(crate) fn solve(&self, target: &Pose, seed: &[f64], out: &mut Vec<f64>) -> usize {
        let h = &self.chain.h;
        out.clear();
        let r06 = target.rot * self.chain.tip.rot.transpose();
        let p16 = target.pos - self.c1 - r06 * self.p6t;
        let d1 = h[1].dot(&(self.p12 + self.p23 + self.p34 + self.p45));
        // Any unit vector across h₂, to read θ₂+θ₃+θ₄ off a rotation about it.
        let v = h[1].cross(&least_aligned(&h[1])).normalize();
        let mut count = 0;
        for &t1 in sp4(&p16, &h[1], &h[0], d1).as_slice() {
            let r1 = rot(&h[0], t1);
            let r1h2 = r1 * h[1];
            for &t5 in sp4(&h[1], &h[5], &h[4], r1h2.dot(&(r06 * h[5]))).as_slice() {
                let r5 = rot(&h[4], t5);
                let r5h2 = r5.transpose() * h[1];
                // A singular wrist (h₆ along h₂) leaves θ₆ free: keep the seed's.
                let t6 = sp1(&h[5], &(r06.transpose() * r1h2), &r5h2)
                    .unwrap_or_else(|| self.chain.theta(5, seed));
                let r6 = rot(&h[5], t6);
                let m = r1.transpose() * r06 * r6.transpose() * r5.transpose();
                let Some(t234) = sp1(&h[1], &v, &(m * v)) else {
                    continue;
                };
                let r234 = rot(&h[1], t234);
                let delta = r1.transpose() * p16 - self.p12 - r234 * self.p45;
                let d3 = (delta.norm_squared() - self.p23.norm_squared() - self.p34.norm_squared())
                    * 0.5;
                for &t3 in sp4(&self.p23, &self.p34, &h[2], d3).as_slice() {
                    let arm = self.p23 + rot(&h[2], t3) * self.p34;
                    let Some(t2) = sp1(&h[1], &arm, &delta) else {
                        continue;
                    };
                    let t4 = self.s4 * (t234 - t2 - self.s3 * t3);
                    let theta = [t1, t2, t3, t4, t5, t6];
                    let start = out.len();
                    out.extend_from_slice(seed);
                    for (i, t) in theta.into_iter().enumerate() {
                        self.chain.put(&mut out[start..], i, t);
                    }
                    count += 1;
                }
            }
        }
        count
    }
}

/// The joints that move a task's single frame, at zero joint values.
#[derive(Debug, Clone)]
struct Chain {
    /// Per joint, base to tip: q index, θ = multiplier·q + offset.
    q_index: Vec<usize>,
    multiplier: Vec<f64>,
    offset: Vec<f64>,
    /// Limits of q (from the model's actuated joints).
    lower: Vec<f64>,
    upper: Vec<f64>,
    /// Axes (unit) and a point on each, base axes.
    h: Vec<Vector3<f64>>,
    c: Vec<Vector3<f64>>,
    /// The frame at zero joint values.
    tip: Pose,
}

impl Chain {
    /// The chain of `task` when it has `len` joints and a closed form could apply: one
    /// frame, all six rows, no balls, every joint revolute or continuous, actuated (not
    /// mimic) and free to move.
    fn of(model: &RobotModel, task: &IkTask, len: usize) -> Option<Self> {
        if task.frames.len() != 1 || task.rows.len() != 6 || model.has_ball() {
            return None;
        }
        let frame = task.frames[0];
        let mut chain: Vec<usize> = model.support(frame).collect();
        chain.reverse();
        if chain.len() != len {
            return None;
        }
        for &k in &chain {
            let j = &model.joints[k];
            if j.mimic
                || !j.jtype.is_rotational()
                || j.multiplier == 0.0
                || task.movable.get(j.v_index).is_some_and(|m| !m)
            {
                return None;
            }
        }
        // Every joint's frame at zero joint values (θ = 0), in base axes.
        let mut at_zero: Vec<Pose> = Vec::with_capacity(model.joints.len());
        for j in &model.joints {
            let parent = j.parent.map_or(Pose::IDENTITY, |p| at_zero[p]);
            at_zero.push(parent.mul(&j.placement));
        }
        let f = &model.frames[frame];
        let joint = |k: usize| &model.joints[k];
        let limit = |k: usize| {
            let qi = joint(k).q_index;
            model
                .actuated
                .iter()
                .find(|a| a.q_index == qi)
                .map_or((f64::NEG_INFINITY, f64::INFINITY), |a| (a.lower, a.upper))
        };
        Some(Self {
            q_index: chain.iter().map(|&k| joint(k).q_index).collect(),
            multiplier: chain.iter().map(|&k| joint(k).multiplier).collect(),
            offset: chain.iter().map(|&k| joint(k).offset).collect(),
            lower: chain.iter().map(|&k| limit(k).0).collect(),
            upper: chain.iter().map(|&k| limit(k).1).collect(),
            h: chain
                .iter()
                .map(|&k| at_zero[k].rot.column(2).into())
                .collect(),
            c: chain.iter().map(|&k| at_zero[k].pos).collect(),
            tip: f
                .parent
                .map_or(Pose::IDENTITY, |p| at_zero[p])
                .mul(&f.placement),
        })
    }
}

impl Chain {
    /// Joint i's angle θ at `q`.
    fn theta(&self, i: usize, q: &[f64]) -> f64 {
        self.multiplier[i] * q[self.q_index[i]] + self.offset[i]
    }

    /// Sets joint i's entry of the configuration `q` to the angle `theta` (wrapped into
    /// (−π, π] first).
    fn put(&self, q: &mut [f64], i: usize, theta: f64) {
        q[self.q_index[i]] = (wrap_pi(theta) - self.offset[i]) / self.multiplier[i];
    }
}

/// The point where the lines (`ca`, `ha`) and (`cb`, `hb`) meet (the middle of their
/// closest points), when they are [`APART`] from parallel and within
/// [`GEOMETRY_TOLERANCE`] of each other.
fn meet(
    ca: &Vector3<f64>,
    ha: &Vector3<f64>,
    cb: &Vector3<f64>,
    hb: &Vector3<f64>,
) -> Option<Vector3<f64>> {
    if ha.cross(hb).norm() < APART {
        return None;
    }
    let w = ca - cb;
    let b = ha.dot(hb);
    let (d, e) = (ha.dot(&w), hb.dot(&w));
    let den = 1.0 - b * b;
    let on_a = ca + ha * ((b * e - d) / den);
    let on_b = cb + hb * ((e - b * d) / den);
    ((on_a - on_b).norm() <= GEOMETRY_TOLERANCE).then(|| (on_a + on_b) * 0.5)
}

/// Distance from the point `x` to the line (`c`, unit `h`).
fn off_line(x: &Vector3<f64>, c: &Vector3<f64>, h: &Vector3<f64>) -> f64 {
    let r = x - c;
    (r - h * h.dot(&r)).norm()
}

/// Subproblem 2: the (θ₁, θ₂) with `rot(k1, θ₁) rot(k2, θ₂) p1 = p2` for unit axes
/// that are not parallel (two pairs, one when tangent, none when out of reach).
fn sp2(
    k1: &Vector3<f64>,
    k2: &Vector3<f64>,
    p1: &Vector3<f64>,
    p2: &Vector3<f64>,
) -> Roots<(f64, f64)> {
    // z = rot(k2, θ₂) p1 = rot(k1, −θ₁) p2 = α k1 + β k2 + γ (k1 × k2).
    let c = k1.dot(k2);
    let det = 1.0 - c * c;
    let (a1, a2) = (k1.dot(p2), k2.dot(p1));
    let alpha = (a1 - c * a2) / det;
    let beta = (a2 - c * a1) / det;
    let n = k1.cross(k2);
    let norm2 = p1.norm_squared();
    let g2 = (norm2 - alpha * alpha - beta * beta - 2.0 * alpha * beta * c) / n.norm_squared();
    if g2 < -TANGENT * norm2.max(1e-300) {
        return Roots::of(&[]);
    }
    let g = g2.max(0.0).sqrt();
    let pair = |gamma: f64| {
        let z = k1 * alpha + k2 * beta + n * gamma;
        (
            sp1(k1, &z, p2).unwrap_or(0.0),
            sp1(k2, p1, &z).unwrap_or(0.0),
        )
    };
    if g > 0.0 {
        Roots::of(&[pair(g), pair(-g)])
    } else {
        Roots::of(&[pair(0.0)])
    }
}

/// Values tried for the held joint of a 7R [`SphericalWrist`] arm after the seed's:
/// these fractions of its range (a continuous joint: of −π … π).
const HELD_FRACTIONS: [f64; 6] = [0.5, 0.25, 0.75, 0.1, 0.9, 0.4];

/// The closed form of an arm with a shoulder (axes 1 and 2 meet), an elbow and a
/// spherical wrist, with at most one joint between shoulder and elbow that is held at
/// a chosen value (found by [`SphericalWrist::of`]).
#[derive(Debug, Clone)]
pub(crate) struct SphericalWrist {
    /// The 6 or 7 joints (their axes `chain.h`).
    chain: Chain,
    /// The held joint's index (2 in a 7R arm) and a point on its axis.
    held: Option<usize>,
    c_held: Vector3<f64>,
    /// Shoulder point (on axes 1 and 2), a point on the elbow's axis, wrist point.
    shoulder: Vector3<f64>,
    c_elbow: Vector3<f64>,
    wrist: Vector3<f64>,
    /// The tip's origin at zero joint values from the wrist point.
    p_wt: Vector3<f64>,
}

impl SphericalWrist {
    /// The closed form of `task` on `model`, when it has one: one frame, all six rows,
    /// a fixed base without balls and six or seven revolute or continuous joints moving
    /// the frame (actuated, free to move) with axes 1 and 2 meeting, the last three
    /// meeting in one point, and in a 7R arm the third joint between them held.
    pub(crate) fn of(model: &RobotModel, task: &IkTask) -> Option<Self> {
        let chain = Chain::of(model, task, 6).or_else(|| Chain::of(model, task, 7))?;
        let n = chain.h.len();
        let (h, c) = (&chain.h, &chain.c);
        let shoulder = meet(&c[0], &h[0], &c[1], &h[1])?;
        let wrist = meet(&c[n - 3], &h[n - 3], &c[n - 2], &h[n - 2])?;
        if off_line(&wrist, &c[n - 1], &h[n - 1]) > GEOMETRY_TOLERANCE
            || h[n - 2].cross(&h[n - 1]).norm() < APART
        {
            return None;
        }
        let elbow = n - 4;
        // The elbow must move the wrist point relative to the shoulder.
        if off_line(&wrist, &c[elbow], &h[elbow]) < APART
            || off_line(&shoulder, &c[elbow], &h[elbow]) < APART
        {
            return None;
        }
        Some(Self {
            held: (n == 7).then_some(2),
            c_held: c[2],
            shoulder,
            c_elbow: c[elbow],
            wrist,
            p_wt: chain.tip.pos - wrist,
            chain,
        })
    }

    /// Branches of [`SphericalWrist::solve`]: one per value of the held joint.
    fn branches(&self) -> usize {
        if self.held.is_some() {
            1 + HELD_FRACTIONS.len()
        } else {
            1
        }
    }

    /// Writes the solutions of branch `branch` (0: the held joint at the seed's value;
    /// then the [`HELD_FRACTIONS`] of its range) into `out`, as
    /// [`ThreeParallel::solve`] does; `None` past the last branch.
    fn solve(
        &self,
        target: &Pose,
        seed: &[f64],
        branch: usize,
        out: &mut Vec<f64>,
    ) -> Option<usize> {
        if branch >= self.branches() {
            return None;
        }
        out.clear();
        let Chain {
            q_index,
            multiplier,
            offset,
            lower,
            upper,
            h,
            ..
        } = &self.chain;
        let n = h.len();
        let (i1, i2, ie) = (0, 1, n - 4);
        let (i5, i6, i7) = (n - 3, n - 2, n - 1);
        // The held joint's motion E (identity in a 6R arm) and its q value.
        let (r_e, held_q) = match self.held {
            None => (Matrix3::identity(), 0.0),
            Some(k) => {
                let q = if branch == 0 {
                    seed[q_index[k]]
                } else {
                    let (lo, hi) = (lower[k], upper[k]);
                    let (lo, hi) = if lo.is_finite() && hi.is_finite() {
                        (lo, hi)
                    } else {
                        (-std::f64::consts::PI, std::f64::consts::PI)
                    };
                    lo + HELD_FRACTIONS[branch - 1] * (hi - lo)
                };
                (rot(&h[k], multiplier[k] * q + offset[k]), q)
            }
        };
        let e = |x: Vector3<f64>| r_e * (x - self.c_held) + self.c_held;
        let e_inv = |x: Vector3<f64>| r_e.transpose() * (x - self.c_held) + self.c_held;
        let r0 = target.rot * self.chain.tip.rot.transpose();
        let w_t = target.pos - r0 * self.p_wt;
        // Elbow: ‖R_e a − b‖ = ‖w_t − shoulder‖, a = w₀ − c_e, b = E⁻¹(shoulder) − c_e.
        let a = self.wrist - self.c_elbow;
        let b = e_inv(self.shoulder) - self.c_elbow;
        let d = (w_t - self.shoulder).norm_squared();
        let elbows = sp4(
            &b,
            &a,
            &h[ie],
            (a.norm_squared() + b.norm_squared() - d) * 0.5,
        );
        // Any unit vector across the last axis, to read θ₇ off a rotation about it.
        let v = h[i7].cross(&least_aligned(&h[i7])).normalize();
        let mut count = 0;
        for &te in elbows.as_slice() {
            let r_el = rot(&h[ie], te);
            let u = e(r_el * a + self.c_elbow) - self.shoulder;
            for &(t1, t2) in sp2(&h[i1], &h[i2], &u, &(w_t - self.shoulder)).as_slice() {
                let arm = rot(&h[i1], t1) * rot(&h[i2], t2) * r_e * r_el;
                let m = arm.transpose() * r0;
                for &(t5, t6) in sp2(&h[i5], &h[i6], &h[i7], &(m * h[i7])).as_slice() {
                    let r56 = rot(&h[i5], t5) * rot(&h[i6], t6);
                    let t7 = sp1(&h[i7], &v, &(r56.transpose() * m * v))
                        .unwrap_or_else(|| self.chain.theta(i7, seed));
                    let start = out.len();
                    out.extend_from_slice(seed);
                    for (i, t) in [(i1, t1), (i2, t2), (ie, te), (i5, t5), (i6, t6), (i7, t7)] {
                        self.chain.put(&mut out[start..], i, t);
                    }
                    if let Some(k) = self.held {
                        out[start + q_index[k]] = held_q;
                    }
                    count += 1;
                }
            }
        }
        Some(count)
    }
}

/// A closed form of a task, when its arm has one.
#[derive(Debug, Clone)]
pub(crate) enum ClosedForm {
    ThreeParallel(ThreeParallel),
    SphericalWrist(SphericalWrist),
}

impl ClosedForm {
    /// The closed form of `task` on `model`, if any.
    pub(crate) fn of(model: &RobotModel, task: &IkTask) -> Option<Self> {
        ThreeParallel::of(model, task)
            .map(ClosedForm::ThreeParallel)
            .or_else(|| SphericalWrist::of(model, task).map(ClosedForm::SphericalWrist))
    }

    /// True when the solutions of all branches are all the arm's solutions of a
    /// pose (apart from singular ones): a 6R arm's; not a 7R arm's, whose held joint
    /// could take any value.
    pub(crate) fn complete(&self) -> bool {
        match self {
            ClosedForm::ThreeParallel(_) => true,
            ClosedForm::SphericalWrist(s) => s.held.is_none(),
        }
    }

    /// The solutions for the frame at `target` of branch `branch` (a 7R arm's held
    /// joint at one value; one branch otherwise), written into `out` (each a copy of
    /// `seed` with the chain's q entries set, angles wrapped into (−π, π] before the
    /// multiplier and offset): how many, or `None` past the last branch.
    pub(crate) fn solve(
        &self,
        target: &Pose,
        seed: &[f64],
        branch: usize,
        out: &mut Vec<f64>,
    ) -> Option<usize> {
        match self {
            ClosedForm::ThreeParallel(t) => (branch == 0).then(|| t.solve(target, seed, out)),
            ClosedForm::SphericalWrist(s) => s.solve(target, seed, branch, out),
        }
    }
}

/// The basis vector least aligned with `v` (to build a vector perpendicular to it).
fn least_aligned(v: &Vector3<f64>) -> Vector3<f64> {
    let a = v.abs();
    if a.x <= a.y && a.x <= a.z {
        Vector3::x()
    } else if a.y <= a.z {
        Vector3::y()
    } else {
        Vector3::z()
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::{random_q, robot, solve_one};
    use super::super::{IkOptions, SplitMix64};
    use super::*;
    use crate::algo::jacobian::RowSet;
    use crate::algo::{forward_kinematics, frame_pose};
    use crate::workspace::Workspace;

    /// The full-pose task of `frame` (empty: the model's last tip).
    fn task(model: &RobotModel, frame: &str) -> IkTask {
        let frame = if frame.is_empty() {
            *model.tips.last().expect("a tip")
        } else {
            model.frame_id(frame).expect("frame exists")
        };
        IkTask {
            frames: vec![frame],
            rows: RowSet::all(),
            movable: vec![],
        }
    }

    fn pose_error(a: &Pose, b: &Pose) -> f64 {
        (a.pos - b.pos).norm() + (a.rot - b.rot).norm()
    }

    /// Asserts that every solution (nq each) in `solutions` puts `frame` at `target`;
    /// true when one of them is `q` up to 2π.
    fn all_exact_one_is(
        model: &RobotModel,
        ws: &mut Workspace,
        frame: usize,
        target: &Pose,
        solutions: &[f64],
        q: &[f64],
        what: &str,
    ) -> bool {
        let mut found = false;
        for s in solutions.chunks(model.nq()) {
            forward_kinematics(model, ws, s).expect("fk");
            let e = pose_error(&frame_pose(model, ws, frame), target);
            assert!(e < 1e-9, "{what}: a solution misses by {e:e}");
            found |= s.iter().zip(q).all(|(a, b)| {
                let d = (a - b).rem_euclid(std::f64::consts::TAU);
                d.min(std::f64::consts::TAU - d) < 1e-7
            });
        }
        found
    }

    #[test]
    fn subproblems_solve_their_equations() {
        let mut rng = SplitMix64::new(7, 1);
        let mut unit = || {
            let v = Vector3::new(rng.unit(), rng.unit(), rng.unit()).map(|x| 2.0 * x - 1.0);
            v.normalize()
        };
        for _ in 0..200 {
            let (k, p, h) = (unit(), unit() * 0.7, unit());
            let theta = 2.0 * (k.x + p.y);
            // Subproblem 1 recovers the angle that turned p.
            let turned = rot(&k, theta) * p;
            let t = sp1(&k, &p, &turned).expect("p is off the axis");
            assert!((rot(&k, t) * p - turned).norm() < 1e-12);
            // Subproblem 4: both angles satisfy the equation; the true one is among them.
            let d = h.dot(&turned);
            let roots = sp4(&h, &p, &k, d);
            let out = roots.as_slice();
            assert!(!out.is_empty());
            for &t in out {
                assert!((h.dot(&(rot(&k, t) * p)) - d).abs() < 1e-12, "{t}");
            }
            assert!(
                out.iter()
                    .any(|&t| (rot(&k, t) - rot(&k, theta)).norm() < 1e-9)
            );
            // Subproblem 2: every pair maps p onto its image; the true pair is among them.
            let k2 = unit();
            let theta2 = 1.5 * (h.z - k.y);
            let image = rot(&k, theta) * rot(&k2, theta2) * p;
            let roots2 = sp2(&k, &k2, &p, &image);
            let pairs = roots2.as_slice();
            assert!(!pairs.is_empty());
            for &(a, b) in pairs {
                assert!(
                    (rot(&k, a) * rot(&k2, b) * p - image).norm() < 1e-9,
                    "{a} {b}"
                );
            }
            assert!(pairs.iter().any(|&(a, b)| {
                (rot(&k, a) - rot(&k, theta)).norm() < 1e-7
                    && (rot(&k2, b) - rot(&k2, theta2)).norm() < 1e-7
            }));
        }
    }

    #[test]
    fn ur5e_poses_give_their_configuration_among_eight_exact_solutions() {
        for file in ["ur5e.urdf", "ur5e.dh.json"] {
            let model = robot(file);
            let t = task(&model, "");
            let frame = t.frames[0];
            let cf = ThreeParallel::of(&model, &t).expect("the UR5e has the closed form");
            let mut ws = Workspace::new(&model);
            let mut rng = SplitMix64::new(3, 9);
            let mut out = Vec::new();
            let n = model.nq();
            for _ in 0..300 {
                let q: Vec<f64> = (0..n).map(|_| (rng.unit() * 2.0 - 1.0) * 3.0).collect();
                forward_kinematics(&model, &mut ws, &q).expect("fk");
                let target = frame_pose(&model, &ws, frame);
                let count = cf.solve(&target, &q, &mut out);
                assert_eq!(count * n, out.len());
                assert!(count >= 2, "{file}: {count} solutions");
                let found = all_exact_one_is(&model, &mut ws, frame, &target, &out, &q, file);
                assert!(found, "{file}: q = {q:?} is not among the solutions");
            }
        }
    }

    #[test]
    fn spherical_wrist_poses_give_their_configuration_among_exact_solutions() {
        for (file, frame, joints) in [
            ("puma560.dh.json", "", 6),
            ("iiwa14.urdf", "iiwa_link_ee", 7),
        ] {
            let model = robot(file);
            let t = task(&model, frame);
            let frame = t.frames[0];
            let cf = ClosedForm::of(&model, &t).expect("a closed form");
            assert!(
                matches!(cf, ClosedForm::SphericalWrist(ref s) if s.chain.h.len() == joints),
                "{file}"
            );
            let mut ws = Workspace::new(&model);
            let mut out = Vec::new();
            let n = model.nq();
            let mut rng = SplitMix64::new(5, 2);
            for _ in 0..300 {
                let q = random_q(&model, &mut rng);
                forward_kinematics(&model, &mut ws, &q).expect("fk");
                let target = frame_pose(&model, &ws, frame);
                // Branch 0 holds a 7R arm's third joint at the seed's value: q's own.
                let count = cf.solve(&target, &q, 0, &mut out).expect("branch 0");
                assert_eq!(count * n, out.len());
                let found = all_exact_one_is(&model, &mut ws, frame, &target, &out, &q, file);
                assert!(
                    found,
                    "{file}: q = {q:?} is not among the {count} solutions"
                );
                // The other branches hold the third joint elsewhere; their solutions
                // (when there are) reach the target too.
                for branch in 1.. {
                    let Some(count) = cf.solve(&target, &q, branch, &mut out) else {
                        assert_eq!(branch, if joints == 7 { 7 } else { 1 });
                        break;
                    };
                    all_exact_one_is(&model, &mut ws, frame, &target, &out[..count * n], &q, file);
                }
            }
        }
    }

    #[test]
    fn singular_poses_are_solved_and_verified() {
        // Stretched elbows (subproblem 4 tangent), wrists with axes 6 and 2 aligned
        // (θ₆ free), wrist points on axis 1 (θ₁ free), from random seeds: each a
        // verified success with its own errors, through the closed form or the descent.
        let cases: [(&str, &str, &[&[f64]]); 3] = [
            (
                "ur5e.urdf",
                "tool0",
                &[
                    &[0.0; 6],
                    &[0.4, -1.0, 0.0, -1.0, 0.5, 0.3],
                    &[0.4, -1.0, 1.2, -1.0, 0.0, 0.3],
                    &[0.4, -1.0, 1.2, -1.0, std::f64::consts::PI, 0.3],
                ],
            ),
            (
                "iiwa14.urdf",
                "iiwa_link_ee",
                &[
                    &[0.0; 7],
                    &[0.3, 0.5, -0.2, 0.0, 0.4, 0.8, 0.1],
                    &[0.3, 0.5, -0.2, 1.1, 0.4, 0.0, 0.1],
                    &[0.3, 0.0, -0.2, 1.1, 0.4, 0.7, 0.1],
                ],
            ),
            (
                "puma560.dh.json",
                "",
                &[&[0.0; 6], &[0.3, 0.5, -0.2, 0.4, 0.0, 0.6]],
            ),
        ];
        let mut rng = SplitMix64::new(8, 8);
        for (file, frame, qs) in cases {
            let model = robot(file);
            let t = task(&model, frame);
            let frame = t.frames[0];
            assert!(ClosedForm::of(&model, &t).is_some(), "{file}");
            let mut ws = Workspace::new(&model);
            for q in qs {
                forward_kinematics(&model, &mut ws, q).expect("fk");
                let target = frame_pose(&model, &ws, frame);
                for _ in 0..5 {
                    let seed = random_q(&model, &mut rng);
                    let out = solve_one(&model, &t, &[target], &seed, &IkOptions::default());
                    assert!(out.converged, "{file} {q:?} from {seed:?}: {out:?}");
                    let s = &out.solutions[0];
                    forward_kinematics(&model, &mut ws, &s.q).expect("fk");
                    let e = pose_error(&frame_pose(&model, &ws, frame), &target);
                    assert!(e < 1e-5, "{file} {q:?}: {e:e}");
                    assert!(s.position_error <= 1e-6 && s.orientation_error <= 1e-6);
                }
            }
        }
    }

    #[test]
    fn other_arms_and_tasks_have_no_closed_form() {
        for (file, frame) in [
            ("panda.urdf", "panda_hand_tcp"),
            ("planar_3r.urdf", ""),
            ("stanford_arm.dh.json", ""),
        ] {
            let model = robot(file);
            let t = task(&model, frame);
            assert!(ClosedForm::of(&model, &t).is_none(), "{file}");
        }
        let model = robot("ur5e.urdf");
        let mut t = task(&model, "tool0");
        t.rows = RowSet::from_names(&["vx", "vy", "vz"]).expect("rows");
        assert!(ClosedForm::of(&model, &t).is_none(), "position only");
        let mut t = task(&model, "tool0");
        t.movable = vec![true, true, false, true, true, true];
        assert!(ClosedForm::of(&model, &t).is_none(), "a joint held");
        // A frame before the wrist is moved by fewer than six joints.
        let t = task(&model, "link5");
        assert!(ClosedForm::of(&model, &t).is_none(), "five joints");
    }
}
