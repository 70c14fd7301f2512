//! The kernels on floating bases, ball and planar joints (nq ≠ nv): FK against the
//! model's reference, the lane kernels against the scalar ones, and every derivative
//! against finite differences taken with `RobotModel::integrate` (so a ball's
//! velocity entries are checked as the angular velocity in its moving axes).

use nalgebra::{Matrix3, Matrix6xX, Vector3};

use super::fk::{forward_kinematics_lanes, frame_pose_lanes};
use super::jacobian::frame_jacobian_lanes;
use super::motion::{frame_twist, jacobian_derivative, joint_twists};
use super::statics::gravity_torque;
use super::{Reference, forward_kinematics, frame_jacobian, frame_pose};
use crate::math::PoseL;
use crate::math::lanes::F4;
use crate::model::floating_tests::{FLOATING_URDF, floating_model, sample_q, sample_v};
use crate::model::{RobotModel, urdf::parse_urdf};
use crate::workspace::Workspace;

/// The models: the free-flyer with an inner floating joint and a planar joint, the
/// same without the free-flyer, and a planar-only one (nq = nv).
fn models() -> Vec<(&'static str, RobotModel)> {
    let planar_only = FLOATING_URDF.replace(r#"type="floating""#, r#"type="fixed""#);
    vec![
        ("floating base", floating_model()),
        ("fixed base", parse_urdf(FLOATING_URDF).expect("urdf")),
        ("planar only", parse_urdf(&planar_only).expect("urdf")),
    ]
}

fn pose_err(a: &crate::math::Pose, b: &crate::math::Pose) -> f64 {
    (a.rot - b.rot).amax().max((a.pos - b.pos).amax())
}

fn jacobian_at(
    m: &RobotModel,
    ws: &mut Workspace,
    q: &[f64],
    f: usize,
    point: Option<&Vector3<f64>>,
    reference: Reference,
) -> Matrix6xX<f64> {
    forward_kinematics(m, ws, q).expect("fk");
    let mut j = Matrix6xX::zeros(m.nv());
    frame_jacobian(m, ws, f, point, reference, &mut j);
    j
}

/// The rotation vector of a small rotation R: vee((R − Rᵀ)/2) = sin θ · axis (θ³/6
/// from the log map, 1e-18 at the steps here; the acos of the log map itself loses
/// half the digits at small angles).
fn log(r: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    ) * 0.5
}

#[test]
fn fk_is_the_reference_pose_and_ignores_the_quaternion_norm() {
    for (name, m) in models() {
        let mut ws = Workspace::new(&m);
        for k in 0..6 {
            let q = sample_q(&m, k);
            forward_kinematics(&m, &mut ws, &q).expect("fk");
            for f in 0..m.frames.len() {
                let e = pose_err(&frame_pose(&m, &ws, f), &m.reference_pose(&q, f));
                assert!(e < 1e-14, "{name} frame {}: {e:e}", m.frames[f].name);
            }
            // A quaternion scaled by 1.3 gives the same poses (to roundoff).
            let mut scaled = q.clone();
            for a in m.actuated.iter().filter(|a| a.jtype.nq() == 4) {
                scaled[a.q_index..a.q_index + 4]
                    .iter_mut()
                    .for_each(|x| *x *= 1.3);
            }
            let want: Vec<_> = (0..m.frames.len())
                .map(|f| frame_pose(&m, &ws, f))
                .collect();
            forward_kinematics(&m, &mut ws, &scaled).expect("fk");
            for (f, w) in want.iter().enumerate() {
                assert!(pose_err(&frame_pose(&m, &ws, f), w) < 1e-14, "{name}");
            }
        }
        assert!(forward_kinematics(&m, &mut ws, &vec![0.0; m.nv()]).is_err() || !m.has_ball());
    }
}

/// Four configurations at once give the scalar path's bits, poses and Jacobians.
#[test]
fn lanes_are_the_scalar_path() {
    for (name, m) in models() {
        let (nq, nv) = (m.nq(), m.nv());
        let qs: Vec<f64> = (0..4).flat_map(|k| sample_q(&m, k)).collect();
        let mut poses = vec![PoseL::<F4>::default(); m.num_moving_joints()];
        forward_kinematics_lanes(&m, &qs, 4, &mut poses);
        let mut ws = Workspace::new(&m);
        for f in 0..m.frames.len() {
            for reference in [Reference::Base, Reference::Frame] {
                let mut jl = vec![F4::default(); 6 * nv];
                let pl = frame_jacobian_lanes(&m, &poses, f, None, reference, &mut jl);
                let fp = frame_pose_lanes(&m, &poses, f);
                for i in 0..4 {
                    let j = jacobian_at(&m, &mut ws, &qs[i * nq..(i + 1) * nq], f, None, reference);
                    let p = frame_pose(&m, &ws, f);
                    assert_eq!(fp.lane(i).to_pose(), p, "{name} lane {i}");
                    assert_eq!(pl.lane(i).to_pose(), p, "{name} lane {i}");
                    for (c, x) in j.as_slice().iter().enumerate() {
                        assert_eq!(jl[c].0[i], *x, "{name} frame {f} lane {i} entry {c}");
                    }
                }
            }
        }
    }
}

/// Column c of the Jacobian is the velocity of the frame when q moves along
/// velocity e_c: central differences of FK at q ⊕ ±h e_c (h = 1e-6), the angular
/// part from log(R₊ R₋ᵀ) (base axes) or log(R₋ᵀ R₊) (frame axes), both references,
/// with and without a point offset.
#[test]
fn jacobian_columns_are_differences_of_fk() {
    let h = 1e-6;
    let pt = Vector3::new(0.05, -0.1, 0.2);
    for (name, m) in models() {
        let nv = m.nv();
        let mut ws = Workspace::new(&m);
        for k in 0..4 {
            let q = sample_q(&m, k);
            for f in 1..m.frames.len() {
                for point in [None, Some(&pt)] {
                    let jb = jacobian_at(&m, &mut ws, &q, f, point, Reference::Base);
                    let jf = jacobian_at(&m, &mut ws, &q, f, point, Reference::Frame);
                    for c in 0..nv {
                        let mut e = vec![0.0; nv];
                        e[c] = 1.0;
                        let at = |ws: &mut Workspace, s: f64| {
                            forward_kinematics(&m, ws, &m.integrate(&q, &e, s)).expect("fk");
                            let p = frame_pose(&m, ws, f);
                            let o = p.pos + p.rot * point.copied().unwrap_or_default();
                            (p.rot, o)
                        };
                        let (rp, op) = at(&mut ws, h);
                        let (rm, om) = at(&mut ws, -h);
                        let w_base = log(&(rp * rm.transpose())) / (2.0 * h);
                        let v_base = (op - om) / (2.0 * h);
                        let r = (rp + rm) * 0.5;
                        let w_frame = log(&(rm.transpose() * rp)) / (2.0 * h);
                        let v_frame = r.transpose() * v_base;
                        for i in 0..3 {
                            for (got, want) in [
                                (jb[(i, c)], w_base[i]),
                                (jb[(3 + i, c)], v_base[i]),
                                (jf[(i, c)], w_frame[i]),
                                (jf[(3 + i, c)], v_frame[i]),
                            ] {
                                assert!(
                                    (got - want).abs() < 1e-8,
                                    "{name} frame {} column {} ({c}) row {i}: {got} vs {want}",
                                    m.frames[f].name,
                                    m.v_names()[c]
                                );
                            }
                        }
                    }
                }
            }
        }
    }
}

/// The free-flyer's columns: linear velocity along the world axes, angular velocity
/// in the root link's axes.
#[test]
fn free_flyer_columns_mean_world_linear_and_body_angular_velocity() {
    let m = floating_model();
    let mut ws = Workspace::new(&m);
    let torso = m.frame_id("torso").expect("torso");
    let q = sample_q(&m, 3);
    let jb = jacobian_at(&m, &mut ws, &q, torso, None, Reference::Base);
    let jf = jacobian_at(&m, &mut ws, &q, torso, None, Reference::Frame);
    let r = frame_pose(&m, &ws, torso).rot;
    for c in 0..3 {
        for i in 0..3 {
            let id = if i == c { 1.0 } else { 0.0 };
            assert_eq!(jb[(i, c)], 0.0);
            assert!((jb[(3 + i, c)] - id).abs() < 1e-15);
            assert!((jb[(i, 3 + c)] - r[(i, c)]).abs() < 1e-15);
            assert!(jb[(3 + i, 3 + c)].abs() < 1e-15);
            assert!((jf[(i, 3 + c)] - id).abs() < 1e-15);
            assert!((jf[(3 + i, c)] - r[(c, i)]).abs() < 1e-15);
        }
    }
    // Nothing else moves the root link.
    assert!(jb.columns(6, m.nv() - 6).iter().all(|x| *x == 0.0));
}

/// Twists are J v, and J̇ is the central difference of J along v, (J(q ⊕ hv) −
/// J(q ⊕ −hv)) / 2h with h = 1e-5, both references, with a point offset; the drift
/// is J̇ v.
#[test]
fn twists_and_jacobian_derivatives() {
    let h = 1e-5;
    let pt = Vector3::new(0.05, -0.1, 0.2);
    for (name, m) in models() {
        let nv = m.nv();
        let mut ws = Workspace::new(&m);
        for k in 0..4 {
            let q = sample_q(&m, k);
            let v = sample_v(&m, k);
            let (qp, qm) = (m.integrate(&q, &v, h), m.integrate(&q, &v, -h));
            for f in 0..m.frames.len() {
                for reference in [Reference::Base, Reference::Frame] {
                    let j = jacobian_at(&m, &mut ws, &q, f, None, reference);
                    joint_twists(&m, &mut ws, &v);
                    let twist = frame_twist(&m, &ws, f, reference);
                    let want = &j * nalgebra::DVector::from_column_slice(&v);
                    for i in 0..6 {
                        assert!((twist[i] - want[i]).abs() < 1e-13, "{name} frame {f}");
                    }
                    for point in [None, Some(&pt)] {
                        let jp = jacobian_at(&m, &mut ws, &qp, f, point, reference);
                        let jm = jacobian_at(&m, &mut ws, &qm, f, point, reference);
                        let fd = (jp - jm) / (2.0 * h);
                        forward_kinematics(&m, &mut ws, &q).expect("fk");
                        joint_twists(&m, &mut ws, &v);
                        let mut dj = vec![f64::NAN; 6 * nv];
                        let drift = jacobian_derivative(&m, &ws, f, point, reference, &v, &mut dj);
                        for (c, (a, b)) in fd.as_slice().iter().zip(&dj).enumerate() {
                            assert!(
                                (a - b).abs() < 1e-7 * (1.0 + fd.amax()),
                                "{name} frame {} {reference:?} {point:?} column {} row {}: \
                                 {b} vs {a}",
                                m.frames[f].name,
                                m.v_names()[c / 6],
                                c % 6
                            );
                        }
                        for r in 0..6 {
                            let want: f64 = (0..nv).map(|c| dj[6 * c + r] * v[c]).sum();
                            assert!((drift[r] - want).abs() < 1e-13 * (1.0 + want.abs()));
                        }
                    }
                }
            }
        }
    }
}

/// The potential energy U(q) = −g · Σ m c (the links' centres of mass from FK).
fn potential(m: &RobotModel, ws: &mut Workspace, q: &[f64], g: &Vector3<f64>) -> f64 {
    forward_kinematics(m, ws, q).expect("fk");
    m.joints
        .iter()
        .enumerate()
        .map(|(k, j)| {
            let p = ws.base_from_joint[k].to_pose();
            -g.dot(&(p.rot * j.first_moment + p.pos * j.mass))
        })
        .sum()
}

/// The gravity-holding torque is dU/dv, entry by entry (U the potential energy, the
/// derivative along q ⊕ h e_c): the generalized gravity force is −dU/dv and the
/// motors hold it with its opposite. On a free-flyer the first three entries are
/// then −M g along the world's axes (M the whole mass) and the next three the torque
/// about the root link's axes.
#[test]
fn gravity_torque_is_the_gradient_of_the_potential_energy() {
    let h = 1e-6;
    for (name, m) in models() {
        let nv = m.nv();
        let mut ws = Workspace::new(&m);
        for g in [Vector3::new(0.0, 0.0, -9.81), Vector3::new(1.0, -2.0, -9.0)] {
            for k in 0..4 {
                let q = sample_q(&m, k);
                forward_kinematics(&m, &mut ws, &q).expect("fk");
                let mut tau = vec![0.0; nv];
                gravity_torque(&m, &mut ws, &g, &mut tau);
                for (c, t) in tau.iter().enumerate() {
                    let mut e = vec![0.0; nv];
                    e[c] = 1.0;
                    let up = potential(&m, &mut ws, &m.integrate(&q, &e, h), &g);
                    let down = potential(&m, &mut ws, &m.integrate(&q, &e, -h), &g);
                    let fd = (up - down) / (2.0 * h);
                    assert!(
                        (t - fd).abs() < 1e-7,
                        "{name} {}: {t} vs {fd}",
                        m.v_names()[c]
                    );
                }
                if name == "floating base" {
                    let mass: f64 = m.joints.iter().map(|j| j.mass).sum();
                    for i in 0..3 {
                        assert!((tau[i] + mass * g[i]).abs() < 1e-12, "{tau:?}");
                    }
                }
            }
        }
    }
}
