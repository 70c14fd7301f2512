//! The computations, as free functions over `(&RobotModel, &mut Workspace, q)`.
//!
//! Every entry point that takes a configuration checks its size (and finiteness)
//! first; the `*_unchecked` variants used by the batch engine assume the caller did.

pub mod fk;
#[cfg(test)]
mod floating_tests;
pub mod ik;
pub mod jacobi;
pub mod jacobian;
pub mod linalg;
pub mod motion;
pub mod singularity;
pub mod statics;
pub mod velocity;

// The lane arithmetic lives in `math::lanes` (the workspace holds lanes); re-exported
// here for the callers that import it as `algo::lanes`.
pub(crate) use crate::math::lanes;

pub use fk::{forward_kinematics, frame_pose};
pub use jacobian::{Reference, RowSet, frame_jacobian};
