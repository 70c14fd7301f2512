//! Per-thread scratch space for the algorithms, sized once per model.
//!
//! The model is immutable and shared; everything an algorithm writes lives here, so
//! many threads can compute on one `Arc<RobotModel>` without locks.

use nalgebra::{Matrix6xX, Vector3};

use crate::math::lanes::F4;
use crate::math::{Pose, PoseL};
use crate::model::RobotModel;

/// Scratch buffers for one thread. Create with [`Workspace::new`]; [`Workspace::fit`]
/// resizes (only when the model's sizes differ).
#[derive(Debug, Clone)]
pub struct Workspace {
    /// `base_from_joint[k]`: pose of moving joint k's frame after its motion
    /// ([`PoseL::to_pose`] gives it as a [`crate::math::Pose`]).
    pub base_from_joint: Vec<PoseL<f64>>,
    /// `[value, sin, cos]` of every moving joint (FK scratch; sin/cos of the rotating ones).
    pub(crate) joint_trig: Vec<[f64; 3]>,
    /// `base_from_joint` of four configurations at once (the batch kernels).
    pub(crate) lanes: Vec<PoseL<F4>>,
    /// A 6×nv Jacobian of four configurations at once, column-major.
    pub(crate) jacobian_lanes: Vec<F4>,
    /// `[ω; v]` of every moving joint's frame (base axes, v of its origin) at the
    /// last [`crate::algo::motion::joint_twists`].
    pub(crate) joint_twist: Vec<[f64; 6]>,
    /// A 6×nv Jacobian derivative, column-major (entry (row, column) at `6·column + row`).
    pub(crate) jacobian_dot: Vec<f64>,
    /// A 6×nv Jacobian buffer (rows ω then v).
    pub jacobian: Matrix6xX<f64>,
    /// The Jacobian of a payload's point (static torque), base axes.
    pub(crate) point_jacobian: Matrix6xX<f64>,
    /// Torque per kilogram at a point, nv values (static torque).
    pub(crate) per_kg: Vec<f64>,
    /// Subtree masses (kg), one per moving joint (gravity pass).
    pub(crate) subtree_mass: Vec<f64>,
    /// Subtree first moments Σ m·c in the base frame, one per moving joint.
    pub(crate) subtree_moment: Vec<Vector3<f64>>,
}

impl Workspace {
    /// A workspace sized for `model`.
    pub fn new(model: &RobotModel) -> Self {
        let nj = model.num_moving_joints();
        // Everything that holds columns or torques has one per velocity entry.
        let nv = model.nv();
        Self {
            base_from_joint: vec![PoseL::from_pose(&Pose::IDENTITY); nj],
            joint_trig: vec![[0.0, 0.0, 1.0]; nj],
            lanes: vec![PoseL::default(); nj],
            jacobian_lanes: vec![F4::default(); 6 * nv],
            joint_twist: vec![[0.0; 6]; nj],
            jacobian_dot: vec![0.0; 6 * nv],
            jacobian: Matrix6xX::zeros(nv),
            point_jacobian: Matrix6xX::zeros(nv),
            per_kg: vec![0.0; nv],
            subtree_mass: vec![0.0; nj],
            subtree_moment: vec![Vector3::zeros(); nj],
        }
    }

    /// Makes the buffers fit `model` (no allocation when they already do).
    pub fn fit(&mut self, model: &RobotModel) {
        if self.base_from_joint.len() != model.num_moving_joints()
            || self.jacobian.ncols() != model.nv()
        {
            *self = Self::new(model);
        }
    }
}
