//! Closed-form position IK of the 6R arms whose joints 2, 3 and 4 are parallel and
//! whose axes 5 and 6 intersect: the Universal Robots family (UR3 … UR30, and any arm
//! of that shape, from a URDF or a DH table). Up to eight solutions per pose, by
//! Paden–Kahan subproblems on the arm's product of exponentials (the decomposition of
//! Elias and Wen's IK-Geo, "three parallel axes"), in about a microsecond.
//!
//! The solutions are starts, not answers: [`super::ik::IkSolver`] takes them (nearest
//! the seed first) before its seed and random restarts, runs its descent from each (none
//! is needed when the geometry is exact, one or two iterations when the model's axes
//! are parallel only to its detection tolerance) and verifies the q it returns as for
//! any other attempt. A target the closed form misses (out of reach, a singular wrist)
//! falls through to the iterative solver.
//!
//! The arm at zero joint values, in base axes: joint i turns about the line through
//! `c_i` with direction `h_i`, the tip sits at `T₀ = (R_T0, p_T0)`. Then
//! `R(q) = R₁⋯R₆ R_T0` with `R_i = rot(h_i, θ_i)` and
//! `p(q) = c₁ + R₁ p₁₂ + R₁R₂ p₂₃ + R₁R₂R₃ p₃₄ + R₁⋯R₄ p₄₅ + R₁⋯R₆ p₆T`
//! (`p_ij = c_j − c_i`, `c₅ = c₆` = the intersection of axes 5 and 6, `p₆T = p_T0 − c₆`).
//! Rotations about h₂ leave h₂ fixed, so h₂ᵀR₂R₃R₄ = h₂ᵀ; that gives θ₁ (one
//! subproblem 4), θ₅ (subproblem 4), θ₆ and θ₂+θ₃+θ₄ (subproblem 1), θ₃ (subproblem 3
//! as 4) and θ₂ (subproblem 1).

use nalgebra::{Matrix3, Vector3};

use super::ik::IkTask;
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
    /// q index, multiplier and offset of each joint (θ = multiplier·q + offset).
    q_index: [usize; 6],
    multiplier: [f64; 6],
    offset: [f64; 6],
    /// Joint axes at zero joint values (unit, base axes).
    h: [Vector3<f64>; 6],
    /// Point on axis 1 and the offsets p₁₂ … p₄₅ (base axes, m).
    c1: Vector3<f64>,
    p12: Vector3<f64>,
    p23: Vector3<f64>,
    p34: Vector3<f64>,
    p45: Vector3<f64>,
    /// The tip from the wrist point c₆ at zero joint values, and its rotation.
    p6t: Vector3<f64>,
    r_t0: Matrix3<f64>,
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

/// Subproblem 4: the θ with `hᵀ rot(k, θ) p = d` (two, one when tangent to within
/// [`TANGENT`]). Empty when no θ reaches d or hᵀ rot(k, θ) p does not depend on θ.
fn sp4(h: &Vector3<f64>, p: &Vector3<f64>, k: &Vector3<f64>, d: f64, out: &mut Vec<f64>) {
    out.clear();
    let hk = h.dot(k) * k.dot(p);
    let a = h.dot(p) - hk;
    let b = h.dot(&k.cross(p));
    let r = a.hypot(b);
    if r < 1e-12 {
        return;
    }
    let phi = b.atan2(a);
    let c = (d - hk) / r;
    if c.abs() > 1.0 + TANGENT {
        return;
    }
    if c.abs() >= 1.0 {
        out.push(if c > 0.0 {
            phi
        } else {
            phi + std::f64::consts::PI
        });
        return;
    }
    let w = c.acos();
    out.extend([phi + w, phi - w]);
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
        if task.frames.len() != 1 || task.rows.len() != 6 || model.has_ball() {
            return None;
        }
        let frame = task.frames[0];
        let mut chain: Vec<usize> = model.support(frame).collect();
        chain.reverse();
        if chain.len() != 6 {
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
        let tip = f
            .parent
            .map_or(Pose::IDENTITY, |p| at_zero[p])
            .mul(&f.placement);
        let h: [Vector3<f64>; 6] = std::array::from_fn(|i| at_zero[chain[i]].rot.column(2).into());
        let c: [Vector3<f64>; 6] = std::array::from_fn(|i| at_zero[chain[i]].pos);
        let parallel = |a: &Vector3<f64>, b: &Vector3<f64>| a.cross(b).norm() < GEOMETRY_TOLERANCE;
        if !parallel(&h[1], &h[2])
            || !parallel(&h[1], &h[3])
            || h[0].cross(&h[1]).norm() < APART
            || h[4].cross(&h[5]).norm() < APART
        {
            return None;
        }
        // The closest points of lines 5 and 6.
        let w = c[4] - c[5];
        let b = h[4].dot(&h[5]);
        let (d, e) = (h[4].dot(&w), h[5].dot(&w));
        let den = 1.0 - b * b;
        let on5 = c[4] + h[4] * ((b * e - d) / den);
        let on6 = c[5] + h[5] * ((e - b * d) / den);
        if (on5 - on6).norm() > GEOMETRY_TOLERANCE {
            return None;
        }
        let wrist = (on5 + on6) * 0.5;
        let in_plane = |v: Vector3<f64>| (v - h[1] * h[1].dot(&v)).norm();
        let (p23, p34) = (c[2] - c[1], c[3] - c[2]);
        if in_plane(p23) < APART || in_plane(p34) < APART {
            return None;
        }
        let joint = |i: usize| &model.joints[chain[i]];
        Some(Self {
            q_index: std::array::from_fn(|i| joint(i).q_index),
            multiplier: std::array::from_fn(|i| joint(i).multiplier),
            offset: std::array::from_fn(|i| joint(i).offset),
            h,
            c1: c[0],
            p12: c[1] - c[0],
            p23,
            p34,
            p45: wrist - c[3],
            p6t: tip.pos - wrist,
            r_t0: tip.rot,
            s3: h[1].dot(&h[2]).signum(),
            s4: h[1].dot(&h[3]).signum(),
        })
    }

    /// Writes the solutions for the tip at `target` into `out` (each a copy of `seed`,
    /// dim `model.nq()`, with the six joints' q entries set, angles in (−π, π] before
    /// the multiplier and offset) and returns how many (0 … 8). A pose out of reach
    /// gives the nearest-to-reaching configurations, which the caller's check refuses.
    pub(crate) fn solve(&self, target: &Pose, seed: &[f64], out: &mut Vec<f64>) -> usize {
        let h = &self.h;
        out.clear();
        let r06 = target.rot * self.r_t0.transpose();
        let p16 = target.pos - self.c1 - r06 * self.p6t;
        let d1 = h[1].dot(&(self.p12 + self.p23 + self.p34 + self.p45));
        let (mut t1s, mut t5s, mut t3s) = (Vec::new(), Vec::new(), Vec::new());
        sp4(&p16, &h[1], &h[0], d1, &mut t1s);
        let mut count = 0;
        for &t1 in &t1s {
            let r1 = rot(&h[0], t1);
            let r1h2 = r1 * h[1];
            sp4(&h[1], &h[5], &h[4], r1h2.dot(&(r06 * h[5])), &mut t5s);
            for &t5 in &t5s {
                let r5 = rot(&h[4], t5);
                let r5h2 = r5.transpose() * h[1];
                // A singular wrist (h₆ along h₂) leaves θ₆ free: keep the seed's.
                let t6 = sp1(&h[5], &(r06.transpose() * r1h2), &r5h2)
                    .unwrap_or_else(|| self.theta(5, seed));
                let r6 = rot(&h[5], t6);
                let m = r1.transpose() * r06 * r6.transpose() * r5.transpose();
                let v = h[1].cross(&least_aligned(&h[1])).normalize();
                let Some(t234) = sp1(&h[1], &v, &(m * v)) else {
                    continue;
                };
                let r234 = rot(&h[1], t234);
                let delta = r1.transpose() * p16 - self.p12 - r234 * self.p45;
                let d3 = (delta.norm_squared() - self.p23.norm_squared() - self.p34.norm_squared())
                    * 0.5;
                sp4(&self.p23, &self.p34, &h[2], d3, &mut t3s);
                for &t3 in &t3s {
                    let arm = self.p23 + rot(&h[2], t3) * self.p34;
                    let Some(t2) = sp1(&h[1], &arm, &delta) else {
                        continue;
                    };
                    let t4 = self.s4 * (t234 - t2 - self.s3 * t3);
                    let theta = [t1, t2, t3, t4, t5, t6];
                    let start = out.len();
                    out.extend_from_slice(seed);
                    for (i, t) in theta.into_iter().enumerate() {
                        out[start + self.q_index[i]] =
                            (wrap_pi(t) - self.offset[i]) / self.multiplier[i];
                    }
                    count += 1;
                }
            }
        }
        count
    }

    /// Joint i's angle θ at `q`.
    fn theta(&self, i: usize, q: &[f64]) -> f64 {
        self.multiplier[i] * q[self.q_index[i]] + self.offset[i]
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
    use super::*;
    use crate::algo::ik::SplitMix64;
    use crate::algo::jacobian::RowSet;
    use crate::algo::{forward_kinematics, frame_pose};
    use crate::model::load_model_file;
    use crate::workspace::Workspace;

    fn robot(file: &str) -> RobotModel {
        let path = format!("{}/robots/{file}", env!("CARGO_MANIFEST_DIR"));
        load_model_file(std::path::Path::new(&path)).expect("bundled robot loads")
    }

    fn task(model: &RobotModel, frame: &str) -> IkTask {
        IkTask {
            frames: vec![model.frame_id(frame).expect("frame exists")],
            rows: RowSet::all(),
            movable: vec![],
        }
    }

    fn pose_error(a: &Pose, b: &Pose) -> f64 {
        (a.pos - b.pos).norm() + (a.rot - b.rot).norm()
    }

    #[test]
    fn subproblems_solve_their_equations() {
        let mut rng = SplitMix64::new(7, 1);
        let mut unit = || {
            let v = Vector3::new(rng.unit(), rng.unit(), rng.unit()).map(|x| 2.0 * x - 1.0);
            v.normalize()
        };
        let mut out = Vec::new();
        for _ in 0..200 {
            let (k, p, h) = (unit(), unit() * 0.7, unit());
            let theta = 2.0 * (k.x + p.y);
            // Subproblem 1 recovers the angle that turned p.
            let turned = rot(&k, theta) * p;
            let t = sp1(&k, &p, &turned).expect("p is off the axis");
            assert!((rot(&k, t) * p - turned).norm() < 1e-12);
            // Subproblem 4: both angles satisfy the equation; the true one is among them.
            let d = h.dot(&turned);
            sp4(&h, &p, &k, d, &mut out);
            assert!(!out.is_empty());
            for &t in &out {
                assert!((h.dot(&(rot(&k, t) * p)) - d).abs() < 1e-12, "{t}");
            }
            assert!(
                out.iter()
                    .any(|&t| (rot(&k, t) - rot(&k, theta)).norm() < 1e-9)
            );
        }
    }

    #[test]
    fn ur5e_poses_give_their_configuration_among_eight_exact_solutions() {
        for file in ["ur5e.urdf", "ur5e.dh.json"] {
            let model = robot(file);
            let frame = *model.tips.last().expect("a tip");
            let t = IkTask {
                frames: vec![frame],
                rows: RowSet::all(),
                movable: vec![],
            };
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
                let mut found = false;
                for s in out.chunks(n) {
                    forward_kinematics(&model, &mut ws, s).expect("fk");
                    let e = pose_error(&frame_pose(&model, &ws, frame), &target);
                    assert!(e < 1e-9, "{file}: a solution misses by {e:e} ({count})");
                    found |= s.iter().zip(&q).all(|(a, b)| {
                        let d = (a - b).rem_euclid(std::f64::consts::TAU);
                        d.min(std::f64::consts::TAU - d) < 1e-7
                    });
                }
                assert!(found, "{file}: q = {q:?} is not among the solutions");
            }
        }
    }

    #[test]
    fn other_arms_and_tasks_have_no_closed_form() {
        for (file, frame) in [
            ("panda.urdf", "panda_hand_tcp"),
            ("iiwa14.urdf", "iiwa_link_ee"),
            ("planar_3r.urdf", ""),
        ] {
            let model = robot(file);
            let t = if frame.is_empty() {
                IkTask {
                    frames: vec![*model.tips.last().expect("a tip")],
                    rows: RowSet::all(),
                    movable: vec![],
                }
            } else {
                task(&model, frame)
            };
            assert!(ThreeParallel::of(&model, &t).is_none(), "{file}");
        }
        let model = robot("ur5e.urdf");
        let mut t = task(&model, "tool0");
        t.rows = RowSet::from_names(&["vx", "vy", "vz"]).expect("rows");
        assert!(ThreeParallel::of(&model, &t).is_none(), "position only");
        let mut t = task(&model, "tool0");
        t.movable = vec![true, true, false, true, true, true];
        assert!(ThreeParallel::of(&model, &t).is_none(), "a joint held");
        // A frame before the wrist is moved by fewer than six joints.
        let t = task(&model, "link5");
        assert!(ThreeParallel::of(&model, &t).is_none(), "five joints");
    }
}
