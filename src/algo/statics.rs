//! Statics: τ = Jᵀw and the gravity-holding torque.

use nalgebra::{Matrix6xX, Vector3};

use crate::model::RobotModel;
use crate::workspace::Workspace;

/// Standard gravity in the base frame (m/s²).
pub const DEFAULT_GRAVITY: [f64; 3] = [0.0, 0.0, -9.81];

/// τ = Jᵀ w, written into `tau` (dof values).
///
/// * `j` — 6×dof Jacobian in the reference the wrench is expressed in.
/// * `wrench` — w = [n; f], moment about the frame's point and force, that the robot
///   exerts on the environment.
pub fn wrench_torque(j: &Matrix6xX<f64>, wrench: &[f64; 6], tau: &mut [f64]) {
    for (t, col) in tau.iter_mut().zip(j.column_iter()) {
        *t = col.iter().zip(wrench).map(|(a, b)| a * b).sum();
    }
}

/// The torque the motors must apply to hold the robot still under gravity `g` (base
/// frame, m/s²): τ_g = −Σ_links J_{v,c}ᵀ m g, Pinocchio's
/// `computeGeneralizedGravity`. One backward O(n) pass over subtree masses and
/// first moments; requires [`super::forward_kinematics`] at the configuration.
/// Writes `tau` (dof values).
pub fn gravity_torque(model: &RobotModel, ws: &mut Workspace, g: &Vector3<f64>, tau: &mut [f64]) {
    tau.iter_mut().for_each(|t| *t = 0.0);
    let nj = model.joints.len();
    for k in 0..nj {
        let j = &model.joints[k];
        let pose = ws.base_from_joint[k].to_pose();
        ws.subtree_mass[k] = j.mass;
        ws.subtree_moment[k] = pose.rot * j.first_moment + pose.pos * j.mass;
    }
    for k in (0..nj).rev() {
        let j = &model.joints[k];
        let pose = ws.base_from_joint[k].to_pose();
        let mass = ws.subtree_mass[k];
        let moment = ws.subtree_moment[k];
        let z: Vector3<f64> = pose.rot.column(2).into_owned();
        let t = if j.jtype.is_rotational() {
            -z.dot(&(moment - pose.pos * mass).cross(g))
        } else {
            -mass * z.dot(g)
        };
        tau[j.q_index] += j.multiplier * t;
        if let Some(p) = j.parent {
            ws.subtree_mass[p] += mass;
            ws.subtree_moment[p] += moment;
        }
    }
}
