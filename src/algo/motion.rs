//! Velocity-level kinematics at (q, q̇): the twist of every moving joint by the notes'
//! composition (ω₀₂ = ω₀₁ + R₀₁ω₁₂ and v₀₂ = v₀₁ + ω₀₁ × r₁₂ + R₀₁v₁₂, in base axes), the
//! twist of any frame from them, and the time derivative J̇ of a frame's geometric
//! Jacobian with the drift J̇q̇ (`docs/conventions.md`).
//!
//! Twists are [ω; v] with v the velocity of the frame's origin (or of a point of it),
//! in the base's axes (Pinocchio's `LOCAL_WORLD_ALIGNED`) or the frame's own
//! (`LOCAL`). J̇ is the time derivative of the Jacobian *in the reference asked for*,
//! so ẍ = J q̈ + J̇ q̇ holds in either: with `Reference::Base`, J̇q̇ is the classical
//! acceleration [α; a] of the point at q̈ = 0 (Pinocchio's
//! `getFrameClassicalAcceleration`, `LOCAL_WORLD_ALIGNED`); with `Reference::Frame` it
//! is the derivative of the frame-axes twist, Pinocchio's spatial `LOCAL` acceleration
//! (the classical one in frame axes is that plus [0; ω × v]).

use nalgebra::Vector3;

use super::fk::frame_pose_l;
use super::jacobian::{Reference, offset_point};
use crate::model::{JointType, RobotModel};
use crate::workspace::Workspace;

type V3 = [f64; 3];

#[inline(always)]
fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

#[inline(always)]
fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

#[inline(always)]
fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

#[inline(always)]
fn scale(a: V3, s: f64) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}

/// Rᵀ·x for a column-major rotation `r` (x from base axes into the frame's).
#[inline(always)]
fn rot_t(r: &[f64; 9], x: V3) -> V3 {
    std::array::from_fn(|i| r[3 * i] * x[0] + r[3 * i + 1] * x[1] + r[3 * i + 2] * x[2])
}

/// The twist [ω; v] (base axes, v of the origin) of every moving joint's frame at
/// joint velocities `qdot` (dim `model.nv()`, velocity order), into `ws.joint_twist`,
/// in one pass from the base: a joint's frame moves with its parent's, plus its own
/// rate θ̇ = multiplier·q̇ about (rotating) or along (prismatic) its axis z:
/// ω_k = ω_p + θ̇ z, v_k = v_p + ω_p × (p_k − p_p) (+ θ̇ z when prismatic); a ball
/// adds R_k ω_b, ω_b its three entries (the angular velocity in its moving axes).
///
/// Requires [`super::forward_kinematics`] at q first (it reads `ws.base_from_joint`).
pub fn joint_twists(model: &RobotModel, ws: &mut Workspace, qdot: &[f64]) {
    let poses = &ws.base_from_joint;
    let twists = &mut ws.joint_twist;
    for (k, j) in model.joints.iter().enumerate() {
        let pose = &poses[k];
        let z = [pose.r[6], pose.r[7], pose.r[8]];
        let rate = j.multiplier * qdot[j.v_index];
        let (w_p, v_p, p_p) = match j.parent {
            Some(p) => {
                let t = twists[p];
                ([t[0], t[1], t[2]], [t[3], t[4], t[5]], poses[p].p)
            }
            None => ([0.0; 3], [0.0; 3], [0.0; 3]),
        };
        let mut w = w_p;
        let mut v = add(v_p, cross(w_p, sub(pose.p, p_p)));
        if j.jtype == JointType::Ball {
            let wb = [qdot[j.v_index], qdot[j.v_index + 1], qdot[j.v_index + 2]];
            w = add(w, super::fk::rot_vec(&pose.r, wb));
        } else if j.jtype.is_rotational() {
            w = add(w, scale(z, rate));
        } else {
            v = add(v, scale(z, rate));
        }
        twists[k] = [w[0], w[1], w[2], v[0], v[1], v[2]];
    }
}

/// The twist [ω; v] of frame `frame` (v of its origin) in `reference`'s axes, after
/// [`joint_twists`]: its joint's ω, and v = v_j + ω × (p_F − p_j). The base frame and
/// frames fixed to it do not move.
pub fn frame_twist(
    model: &RobotModel,
    ws: &Workspace,
    frame: usize,
    reference: Reference,
) -> [f64; 6] {
    let Some(j) = model.frames[frame].parent else {
        return [0.0; 6];
    };
    let pose = frame_pose_l(model, ws, frame);
    let (w, v) = point_twist(ws, j, pose.p);
    let (w, v) = match reference {
        Reference::Base => (w, v),
        Reference::Frame => (rot_t(&pose.r, w), rot_t(&pose.r, v)),
        Reference::Of(b) => {
            let r = frame_pose_l(model, ws, b).r;
            (rot_t(&r, w), rot_t(&r, v))
        }
    };
    [w[0], w[1], w[2], v[0], v[1], v[2]]
}

/// (ω, v) in base axes of the point at `p` (base coordinates) rigidly attached to
/// moving joint `j`'s frame.
#[inline(always)]
fn point_twist(ws: &Workspace, j: usize, p: V3) -> (V3, V3) {
    let t = ws.joint_twist[j];
    let w = [t[0], t[1], t[2]];
    let v = add(
        [t[3], t[4], t[5]],
        cross(w, sub(p, ws.base_from_joint[j].p)),
    );
    (w, v)
}

/// J̇, the time derivative at (q, q̇) of the 6×nv geometric Jacobian of a point of
/// frame `frame` (its origin moved by `point`, in the frame's axes) in `reference`'s
/// axes, written column-major into `out` (6·nv values: entry (row, column) at
/// `6·column + row`); returns the drift J̇q̇ (6 values, same axes). Requires
/// [`joint_twists`] at that q̇ (after FK at q).
///
/// Column of a rotating joint k that supports the frame, with ż = ω_k × z and ṗ the
/// point's velocity: `[ż; ż × (p − p_k) + z × (ṗ − ṗ_k)]`; of a prismatic one `[0; ż]`;
/// scaled by the mimic multiplier and summed into the master's column, as the Jacobian
/// is. A ball's three columns are those of rotating joints about its moving x, y, z
/// axes a, each turning with the joint frame's whole ω_k (ȧ = ω_k × a). With
/// `Reference::Frame` each 3-block b of a column becomes Rᵀ(ḃ − ω × b), the
/// derivative of Rᵀb (Ṙ = \[ω\]×R); with `Reference::Of(B)` the same with B's rotation
/// and angular velocity.
pub fn jacobian_derivative(
    model: &RobotModel,
    ws: &Workspace,
    frame: usize,
    point: Option<&Vector3<f64>>,
    reference: Reference,
    qdot: &[f64],
    out: &mut [f64],
) -> [f64; 6] {
    out.iter_mut().for_each(|x| *x = 0.0);
    let Some(parent) = model.frames[frame].parent else {
        return [0.0; 6];
    };
    let pose = offset_point(frame_pose_l(model, ws, frame), point);
    let p = pose.p;
    let (w_f, v_pt) = point_twist(ws, parent, p);
    // The axes the columns are expressed in (a rotation in base axes) and their
    // angular velocity; none for the base.
    let expressed = match reference {
        Reference::Base => None,
        Reference::Frame => Some((pose.r, w_f)),
        Reference::Of(b) => {
            let r = frame_pose_l(model, ws, b).r;
            let w = model.frames[b].parent.map_or([0.0; 3], |jb| {
                let t = ws.joint_twist[jb];
                [t[0], t[1], t[2]]
            });
            Some((r, w))
        }
    };
    for k in model.support(frame) {
        let j = &model.joints[k];
        let jp = &ws.base_from_joint[k];
        let t = ws.joint_twist[k];
        let w_k = [t[0], t[1], t[2]];
        let v_k = [t[3], t[4], t[5]];
        // (column of the joint pose that is the axis, offset from v_index): a ball
        // turns about its moving x, y, z, any other joint about or along its z.
        let axes: &[(usize, usize)] = if j.jtype == JointType::Ball {
            &[(0, 0), (1, 1), (2, 2)]
        } else {
            &[(2, 0)]
        };
        let rotating = j.jtype != JointType::Prismatic;
        let s = j.multiplier; // 1 for a ball (never mimic)
        for &(a, dv_off) in axes {
            let z = [jp.r[3 * a], jp.r[3 * a + 1], jp.r[3 * a + 2]];
            let zdot = cross(w_k, z);
            // The column (base axes) and its derivative.
            let (col_w, col_v, dcol_w, dcol_v) = if rotating {
                let d = sub(p, jp.p);
                let dv = add(cross(zdot, d), cross(z, sub(v_pt, v_k)));
                (z, cross(z, d), zdot, dv)
            } else {
                ([0.0; 3], z, [0.0; 3], zdot)
            };
            let (dw, dv) = match &expressed {
                Some((r, w_a)) => (
                    rot_t(r, sub(dcol_w, cross(*w_a, col_w))),
                    rot_t(r, sub(dcol_v, cross(*w_a, col_v))),
                ),
                None => (dcol_w, dcol_v),
            };
            let col = j.v_index + dv_off;
            let c = &mut out[6 * col..6 * col + 6];
            for i in 0..3 {
                c[i] += dw[i] * s;
                c[3 + i] += dv[i] * s;
            }
        }
    }
    let mut drift = [0.0; 6];
    for (c, &qd) in out.chunks_exact(6).zip(qdot) {
        for (d, &x) in drift.iter_mut().zip(c) {
            *d += x * qd;
        }
    }
    drift
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algo::{forward_kinematics, frame_jacobian};
    use crate::model::{ModelFormat, RobotModel, load_model_file};
    use nalgebra::Matrix6xX;

    fn bundled() -> Vec<(String, RobotModel)> {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("robots");
        let mut paths: Vec<_> = std::fs::read_dir(dir)
            .expect("robots/")
            .map(|e| e.expect("entry").path())
            .filter(|p| ModelFormat::from_path(p).is_some())
            .collect();
        paths.sort();
        let models: Vec<_> = paths
            .iter()
            .map(|p| {
                (
                    p.display().to_string(),
                    load_model_file(p).expect("bundled"),
                )
            })
            .collect();
        assert!(models.len() >= 10, "only {} bundled robots", models.len());
        models
    }

    /// A deterministic q and q̇ of sample `k`.
    fn sample(model: &RobotModel, k: usize) -> (Vec<f64>, Vec<f64>) {
        assert!(!model.has_ball());
        let n = model.dof();
        let q = (0..n)
            .map(|i| ((k * 7 + i * 3) as f64 * 0.731).sin() * 2.0)
            .collect();
        let qd = (0..n)
            .map(|i| ((k * 5 + i * 11) as f64 * 0.377).cos() * 1.5)
            .collect();
        (q, qd)
    }

    fn jacobian_at(
        model: &RobotModel,
        ws: &mut Workspace,
        q: &[f64],
        frame: usize,
        point: Option<&Vector3<f64>>,
        reference: Reference,
    ) -> Matrix6xX<f64> {
        forward_kinematics(model, ws, q).expect("fk");
        let mut j = Matrix6xX::zeros(model.dof());
        frame_jacobian(model, ws, frame, point, reference, &mut j);
        j
    }

    /// The composed twist of every frame is J q̇ (both references), on every bundled
    /// robot: the one-pass recursion agrees with the Jacobian's columns.
    #[test]
    fn frame_twists_are_the_jacobian_times_qdot() {
        for (name, model) in bundled() {
            let mut ws = Workspace::new(&model);
            for k in 0..6 {
                let (q, qd) = sample(&model, k);
                // Another frame's axes: a mid-chain one (B's axes move too).
                let b = model.frames.len() / 3;
                for f in 0..model.frames.len() {
                    for reference in [Reference::Base, Reference::Frame, Reference::Of(b)] {
                        let j = jacobian_at(&model, &mut ws, &q, f, None, reference);
                        if reference == Reference::Of(b) {
                            // B's axes: each block of the base Jacobian rotated by R_Bᵀ.
                            let jb = jacobian_at(&model, &mut ws, &q, f, None, Reference::Base);
                            let rt = crate::algo::fk::frame_pose(&model, &ws, b).rot.transpose();
                            for c in 0..model.dof() {
                                for blk in [0, 3] {
                                    let x = rt * jb.fixed_view::<3, 1>(blk, c);
                                    for i in 0..3 {
                                        assert!((j[(blk + i, c)] - x[i]).abs() <= 1e-14);
                                    }
                                }
                            }
                        }
                        joint_twists(&model, &mut ws, &qd);
                        let twist = frame_twist(&model, &ws, f, reference);
                        let want = &j * nalgebra::DVector::from_column_slice(&qd);
                        let err = (0..6)
                            .map(|i| (twist[i] - want[i]).abs())
                            .fold(0.0, f64::max);
                        let size = 1.0 + want.amax();
                        assert!(
                            err <= 1e-13 * size,
                            "{name} frame {} {reference:?} sample {k}: off by {err:e}",
                            model.frames[f].name
                        );
                    }
                }
            }
        }
    }

    /// J̇ is the derivative of J along q̇: (J(q + hq̇) − J(q − hq̇)) / 2h with h = 1e-5
    /// (truncation ~h²), for every bundled robot's tips and a mid-chain frame, both
    /// references, with and without a point offset; and the drift is J̇ q̇.
    #[test]
    fn jacobian_derivative_is_the_central_difference_of_the_jacobian() {
        let h = 1e-5;
        let pt = Vector3::new(0.05, -0.1, 0.2);
        for (name, model) in bundled() {
            let n = model.dof();
            let mut ws = Workspace::new(&model);
            let mut frames = model.tips.clone();
            frames.push(model.frames.len() / 2);
            for k in 0..4 {
                let (q, qd) = sample(&model, k);
                let plus: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a + h * b).collect();
                let minus: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a - h * b).collect();
                for &f in &frames {
                    let b = model.frames.len() / 3;
                    for reference in [Reference::Base, Reference::Frame, Reference::Of(b)] {
                        for point in [None, Some(&pt)] {
                            let jp = jacobian_at(&model, &mut ws, &plus, f, point, reference);
                            let jm = jacobian_at(&model, &mut ws, &minus, f, point, reference);
                            let fd = (jp - jm) / (2.0 * h);
                            forward_kinematics(&model, &mut ws, &q).expect("fk");
                            joint_twists(&model, &mut ws, &qd);
                            let mut dj = vec![f64::NAN; 6 * n];
                            let drift =
                                jacobian_derivative(&model, &ws, f, point, reference, &qd, &mut dj);
                            let err = fd
                                .as_slice()
                                .iter()
                                .zip(&dj)
                                .map(|(a, b)| (a - b).abs())
                                .fold(0.0, f64::max);
                            assert!(
                                err <= 1e-7 * (1.0 + fd.amax()),
                                "{name} frame {} {reference:?} {point:?} sample {k}: off by {err:e}",
                                model.frames[f].name
                            );
                            for r in 0..6 {
                                let want: f64 = (0..n).map(|c| dj[6 * c + r] * qd[c]).sum();
                                assert!(
                                    (drift[r] - want).abs()
                                        <= 1e-15 * (1.0 + want.abs()) * n as f64
                                );
                            }
                        }
                    }
                }
            }
        }
    }

    /// The frame-axes twist is Rᵀ of the base-axes one, and q̇ = 0 gives zero twists,
    /// J̇ and drift (nothing moves).
    #[test]
    fn zero_qdot_moves_nothing_and_references_rotate() {
        for (name, model) in bundled() {
            let n = model.dof();
            let mut ws = Workspace::new(&model);
            let (q, qd) = sample(&model, 3);
            forward_kinematics(&model, &mut ws, &q).expect("fk");
            joint_twists(&model, &mut ws, &qd);
            for f in 0..model.frames.len() {
                let base = frame_twist(&model, &ws, f, Reference::Base);
                let local = frame_twist(&model, &ws, f, Reference::Frame);
                let r = frame_pose_l(&model, &ws, f).r;
                let w = rot_t(&r, [base[0], base[1], base[2]]);
                let v = rot_t(&r, [base[3], base[4], base[5]]);
                let want = [w[0], w[1], w[2], v[0], v[1], v[2]];
                for i in 0..6 {
                    assert!((local[i] - want[i]).abs() <= 1e-14, "{name} frame {f}");
                }
            }
            joint_twists(&model, &mut ws, &vec![0.0; n]);
            let mut dj = vec![1.0; 6 * n];
            for f in 0..model.frames.len() {
                assert_eq!(frame_twist(&model, &ws, f, Reference::Base), [0.0; 6]);
                let drift = jacobian_derivative(
                    &model,
                    &ws,
                    f,
                    None,
                    Reference::Frame,
                    &vec![0.0; n],
                    &mut dj,
                );
                assert_eq!(drift, [0.0; 6], "{name}");
                assert!(dj.iter().all(|&x| x == 0.0), "{name}");
            }
        }
    }
}
