//! Forward kinematics: `base_from_joint` for every moving joint, then any frame.

use crate::error::Result;
use crate::math::Pose;
use crate::model::{JointType, RobotModel};
use crate::workspace::Workspace;

/// Computes the pose of every moving joint at configuration `q` into
/// `ws.base_from_joint`.
///
/// * `q` — the joint configuration (dim `model.dof()`, q order of the model).
///
/// # Errors
/// [`crate::Error::SizeMismatch`] when `q.len() != model.dof()`,
/// [`crate::Error::NonFinite`] when q has NaN/Inf.
pub fn forward_kinematics(model: &RobotModel, ws: &mut Workspace, q: &[f64]) -> Result<()> {
    model.check_q(q)?;
    ws.fit(model);
    forward_kinematics_unchecked(model, ws, q);
    Ok(())
}

/// [`forward_kinematics`] without the checks: `q.len() == model.dof()` and `ws` fits.
#[inline]
pub fn forward_kinematics_unchecked(model: &RobotModel, ws: &mut Workspace, q: &[f64]) {
    let poses = &mut ws.base_from_joint;
    for (k, j) in model.joints.iter().enumerate() {
        let value = j.multiplier * q[j.q_index] + j.offset;
        let parent = match j.parent {
            Some(p) => poses[p],
            None => Pose::IDENTITY,
        };
        let pl = &j.placement;
        let pose = match j.jtype {
            JointType::Revolute | JointType::Continuous => {
                let (s, c) = value.sin_cos();
                // placement.rot · Rot_z(value), column by column.
                let c0 = pl.rot.column(0) * c + pl.rot.column(1) * s;
                let c1 = pl.rot.column(1) * c - pl.rot.column(0) * s;
                let m = nalgebra::Matrix3::from_columns(&[c0, c1, pl.rot.column(2).into_owned()]);
                Pose {
                    rot: parent.rot * m,
                    pos: parent.rot * pl.pos + parent.pos,
                }
            }
            JointType::Prismatic => {
                let local = pl.pos + pl.rot.column(2) * value;
                Pose {
                    rot: parent.rot * pl.rot,
                    pos: parent.rot * local + parent.pos,
                }
            }
        };
        poses[k] = pose;
    }
}

/// `base_from_frame` of frame `frame` after [`forward_kinematics`].
#[inline]
pub fn frame_pose(model: &RobotModel, ws: &Workspace, frame: usize) -> Pose {
    let f = &model.frames[frame];
    match f.parent {
        Some(j) => ws.base_from_joint[j].mul(&f.placement),
        None => f.placement,
    }
}
