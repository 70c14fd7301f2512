//! The lecture notes' own example: the planar 2R arm (a1 = 1.0, a2 = 0.8), closed
//! forms for FK, the Jacobian, its reduced determinant a1·a2·sin q2, J⁻¹ = adj/det,
//! τ = Jᵀw and gravity torques by hand. Both the DH and the URDF model are checked.

use crate::common;

use kinserve::algo::jacobian::{Reference, RowSet, frame_jacobian};
use kinserve::algo::singularity::analyze;
use kinserve::algo::statics::{gravity_torque, wrench_torque};
use kinserve::algo::velocity::{Shaping, VelocityOptions, joint_velocity};
use kinserve::algo::{forward_kinematics, frame_pose};
use kinserve::{RobotModel, Workspace};
use nalgebra::{DMatrix, Matrix2, Matrix6xX, Vector3};

const A1: f64 = 1.0;
const A2: f64 = 0.8;
const M1: f64 = 2.0;
const M2: f64 = 1.5;

fn models() -> Vec<RobotModel> {
    vec![
        common::bundled("planar_2r.dh.json"),
        common::bundled("planar_2r.urdf"),
    ]
}

fn configs() -> Vec<[f64; 2]> {
    vec![
        [0.0, 0.0],
        [0.3, -1.1],
        [-2.0, 2.5],
        [1.0, std::f64::consts::PI],
        [0.7, 0.4],
    ]
}

fn jacobian(model: &RobotModel, ws: &mut Workspace, q: &[f64]) -> Matrix6xX<f64> {
    forward_kinematics(model, ws, q).expect("fk");
    let tip = model.default_frame().expect("one tip");
    let mut j = Matrix6xX::zeros(2);
    frame_jacobian(model, ws, tip, None, Reference::Base, &mut j);
    j
}

fn reduced_vx_vy(j: &Matrix6xX<f64>) -> DMatrix<f64> {
    let rows = RowSet::from_names(&["vx", "vy"]).expect("rows");
    DMatrix::from_fn(2, 2, |r, c| j[(rows.indices()[r], c)])
}

#[test]
fn fk_is_the_closed_form() {
    for model in models() {
        let mut ws = Workspace::new(&model);
        let tip = model.frame_id("tip").expect("tip");
        assert_eq!(model.default_frame().expect("single tip"), tip);
        for [q1, q2] in configs() {
            forward_kinematics(&model, &mut ws, &[q1, q2]).expect("fk");
            let p = frame_pose(&model, &ws, tip);
            let x = A1 * q1.cos() + A2 * (q1 + q2).cos();
            let y = A1 * q1.sin() + A2 * (q1 + q2).sin();
            assert!(
                (p.pos - Vector3::new(x, y, 0.0)).amax() < 1e-15,
                "{}",
                model.name
            );
            let (s, c) = (q1 + q2).sin_cos();
            assert!((p.rot[(0, 0)] - c).abs() < 1e-15 && (p.rot[(1, 0)] - s).abs() < 1e-15);
        }
    }
}

#[test]
fn jacobian_is_the_closed_form_and_reduced_det_is_a1_a2_sin_q2() {
    for model in models() {
        let mut ws = Workspace::new(&model);
        for [q1, q2] in configs() {
            let j = jacobian(&model, &mut ws, &[q1, q2]);
            let (s1, c1) = q1.sin_cos();
            let (s12, c12) = (q1 + q2).sin_cos();
            let expect = [
                [0.0, 0.0],
                [0.0, 0.0],
                [1.0, 1.0],
                [-A1 * s1 - A2 * s12, -A2 * s12],
                [A1 * c1 + A2 * c12, A2 * c12],
                [0.0, 0.0],
            ];
            for (r, row) in expect.iter().enumerate() {
                for (c, v) in row.iter().enumerate() {
                    assert!((j[(r, c)] - v).abs() < 1e-15, "{} J[{r}][{c}]", model.name);
                }
            }
            let jr = reduced_vx_vy(&j);
            let rep = analyze(&jr, 1e-9).expect("analyze");
            let det = rep.determinant.expect("square");
            assert!((det - A1 * A2 * q2.sin()).abs() < 1e-14, "det");
            assert!((rep.manipulability - det.abs()).abs() < 1e-14);
            let singular = q2.sin().abs() < 1e-9;
            assert_eq!(rep.singular, singular, "q2 = {q2}");
            if !singular {
                // J⁻¹ = adj(J)/det(J), and the pseudo-inverse solve agrees with it.
                let m = Matrix2::new(jr[(0, 0)], jr[(0, 1)], jr[(1, 0)], jr[(1, 1)]);
                let adj = Matrix2::new(m[(1, 1)], -m[(0, 1)], -m[(1, 0)], m[(0, 0)]);
                let inv = adj / det;
                assert!((inv * m - Matrix2::identity()).amax() < 1e-12);
                let xdot = [0.3, -0.2];
                let mut qd = [0.0; 2];
                let r = joint_velocity(
                    &jr,
                    &xdot,
                    None,
                    &VelocityOptions::default(),
                    &Shaping::default(),
                    &mut qd,
                )
                .expect("solve");
                let e = inv * nalgebra::Vector2::new(xdot[0], xdot[1]);
                assert!((qd[0] - e[0]).abs() < 1e-12 && (qd[1] - e[1]).abs() < 1e-12);
                assert_eq!(r.rank, 2);
                assert!(r.residual < 1e-12, "residual {}", r.residual);
            } else {
                // At the singularity the lost direction is along the arm (radial), and
                // the undamped solve reports the rank deficiency instead of blowing up.
                let u = &rep.lost_direction;
                let radial = [(q1 + q2).cos(), (q1 + q2).sin()];
                assert!(
                    (u[0] * radial[1] - u[1] * radial[0]).abs() < 1e-9,
                    "lost direction is radial: {u:?} {radial:?} {jr} {:?}",
                    rep.singular_values
                );
                let mut qd = [0.0; 2];
                let r = joint_velocity(
                    &jr,
                    &radial,
                    None,
                    &VelocityOptions::default(),
                    &Shaping::default(),
                    &mut qd,
                )
                .expect("solve");
                assert_eq!(r.rank, 1);
                assert!(qd.iter().all(|v| v.abs() < 10.0), "no huge numbers: {qd:?}");
                assert!(
                    (r.residual - 1.0).abs() < 1e-9,
                    "radial twist cannot be produced"
                );
            }
        }
    }
}

#[test]
fn torque_is_j_transpose_w_for_a_known_force() {
    for model in models() {
        let mut ws = Workspace::new(&model);
        for [q1, q2] in configs() {
            let j = jacobian(&model, &mut ws, &[q1, q2]);
            // force f = (fx, fy, 0) at the tip, no moment
            let (fx, fy) = (3.0, -4.0);
            let mut tau = [0.0; 2];
            wrench_torque(&j, &[0.0, 0.0, 0.0, fx, fy, 0.0], &mut tau);
            let (s1, c1) = q1.sin_cos();
            let (s12, c12) = (q1 + q2).sin_cos();
            let t1 = (-A1 * s1 - A2 * s12) * fx + (A1 * c1 + A2 * c12) * fy;
            let t2 = -A2 * s12 * fx + A2 * c12 * fy;
            assert!((tau[0] - t1).abs() < 1e-14 && (tau[1] - t2).abs() < 1e-14);
            // a pure moment about z is felt by both joints equally
            wrench_torque(&j, &[0.0, 0.0, 2.5, 0.0, 0.0, 0.0], &mut tau);
            assert_eq!(tau, [2.5, 2.5]);
        }
    }
}

#[test]
fn gravity_torques_by_hand_for_point_masses() {
    // Gravity in the arm's plane, along −y: V = g (m1 y1 + m2 y2) with the masses at the
    // link midpoints, τ = ∂V/∂q.
    let g = 9.81;
    for model in models() {
        let mut ws = Workspace::new(&model);
        for [q1, q2] in configs() {
            forward_kinematics(&model, &mut ws, &[q1, q2]).expect("fk");
            let mut tau = [0.0; 2];
            gravity_torque(&model, &mut ws, &Vector3::new(0.0, -g, 0.0), &mut tau);
            let c1 = q1.cos();
            let c12 = (q1 + q2).cos();
            let t1 = g * ((M1 * A1 / 2.0 + M2 * A1) * c1 + M2 * A2 / 2.0 * c12);
            let t2 = g * M2 * A2 / 2.0 * c12;
            assert!(
                (tau[0] - t1).abs() < 1e-13 && (tau[1] - t2).abs() < 1e-13,
                "{}: {tau:?} vs {t1} {t2}",
                model.name
            );
            // Gravity along −z is perpendicular to the plane: no torque about z axes.
            gravity_torque(&model, &mut ws, &Vector3::new(0.0, 0.0, -g), &mut tau);
            assert!(tau.iter().all(|t| t.abs() < 1e-15));
        }
        assert!((model.total_mass - (M1 + M2)).abs() < 1e-15);
    }
}
