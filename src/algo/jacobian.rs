//! Geometric Jacobians, rows [ω; v] (`docs/conventions.md`).

use nalgebra::{Matrix6xX, Vector3};

use super::fk::rot_vec;
use crate::error::{Error, Result};
use crate::math::lanes::{F4, Real};
use crate::math::{Pose, PoseL};
use crate::model::{JointType, RobotModel};
use crate::workspace::Workspace;

/// In which axes a twist, a Jacobian or a wrench is expressed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Reference {
    /// The base frame's axes; v is the velocity of the frame's origin (Pinocchio's
    /// `LOCAL_WORLD_ALIGNED`).
    #[default]
    Base,
    /// The frame's own axes (Pinocchio's `LOCAL`).
    Frame,
    /// The axes of another frame of the robot (this frame index); v is still the
    /// velocity of the frame's (point's) origin.
    Of(usize),
}

impl Reference {
    /// Parses `"base"` / `"frame"`.
    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "base" => Ok(Reference::Base),
            "frame" => Ok(Reference::Frame),
            other => Err(Error::invalid(
                "reference",
                format!("`{other}` is not a reference; use \"base\" or \"frame\""),
            )),
        }
    }

    /// `"base"` or `"frame"`, or the name of the frame whose axes it is.
    pub fn name(self, model: &RobotModel) -> &str {
        match self {
            Reference::Base => "base",
            Reference::Frame => "frame",
            Reference::Of(f) => &model.frames[f].name,
        }
    }

    /// The rotation (base axes) a twist, Jacobian or wrench of a point with pose
    /// `pose` is expressed in: `None` for the base's own axes.
    #[inline(always)]
    fn axes<T: Real>(
        self,
        pose: &PoseL<T>,
        frame_pose: impl Fn(usize) -> PoseL<T>,
    ) -> Option<[T; 9]> {
        match self {
            Reference::Base => None,
            Reference::Frame => Some(pose.r),
            Reference::Of(f) => Some(frame_pose(f).r),
        }
    }
}

/// Names of the six Jacobian rows, in order.
pub(crate) const ROW_NAMES: [&str; 6] = ["wx", "wy", "wz", "vx", "vy", "vz"];

/// A selection of Jacobian rows (a reduced Jacobian), in the order given.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RowSet {
    rows: Vec<usize>,
}

impl Default for RowSet {
    fn default() -> Self {
        Self::all()
    }
}

impl RowSet {
    /// All six rows.
    pub fn all() -> Self {
        Self {
            rows: (0..6).collect(),
        }
    }

    /// Rows by name (`wx wy wz vx vy vz`); no duplicates, at least one.
    pub fn from_names<S: AsRef<str>>(names: &[S]) -> Result<Self> {
        if names.is_empty() {
            return Err(Error::invalid("rows", "give at least one row"));
        }
        let mut rows = Vec::with_capacity(names.len());
        for (i, n) in names.iter().enumerate() {
            let n = n.as_ref();
            let r = ROW_NAMES.iter().position(|x| *x == n).ok_or_else(|| {
                Error::invalid(
                    format!("rows[{i}]"),
                    format!("`{n}` is not a row name; use {ROW_NAMES:?}"),
                )
            })?;
            if rows.contains(&r) {
                return Err(Error::invalid(
                    format!("rows[{i}]"),
                    format!("row `{n}` repeated"),
                ));
            }
            rows.push(r);
        }
        Ok(Self { rows })
    }

    /// Row indices (0..6).
    pub fn indices(&self) -> &[usize] {
        &self.rows
    }

    /// Row names.
    pub fn names(&self) -> Vec<String> {
        self.rows
            .iter()
            .map(|&r| ROW_NAMES[r].to_string())
            .collect()
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// True when no row is selected (never, for a constructed set).
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }
}

/// `pose` with its origin moved by `point` (in the pose's own axes): the point whose
/// velocity a Jacobian describes, keeping the frame's orientation.
#[inline(always)]
pub(crate) fn offset_point<T: Real>(mut pose: PoseL<T>, point: Option<&Vector3<f64>>) -> PoseL<T> {
    if let Some(pt) = point {
        let t = rot_vec(&pose.r, [T::splat(pt.x), T::splat(pt.y), T::splat(pt.z)]);
        pose.p = [pose.p[0] + t[0], pose.p[1] + t[1], pose.p[2] + t[2]];
    }
    pose
}

/// The 6×nv geometric Jacobian of a point of frame `frame` (its origin moved by
/// `point`, given in the frame's own axes), rows [ω; v], written into `out` (resized
/// if needed). Requires [`super::forward_kinematics`] at the configuration first.
///
/// Column j, for a joint that supports the frame: revolute `[ẑ_j; ẑ_j × (p − p_j)]`,
/// prismatic `[0; ẑ_j]`, scaled by the mimic multiplier and summed into the master's
/// column; a ball has three columns, revolute ones about the x, y and z axes of its
/// moving frame (its velocity is the angular velocity in those axes); zero for joints
/// that do not move the frame. With `Reference::Frame` both blocks are expressed in
/// the frame's axes.
pub fn frame_jacobian(
    model: &RobotModel,
    ws: &Workspace,
    frame: usize,
    point: Option<&Vector3<f64>>,
    reference: Reference,
    out: &mut Matrix6xX<f64>,
) -> Pose {
    let n = model.nv();
    if out.ncols() != n {
        *out = Matrix6xX::zeros(n);
    }
    let pose = offset_point(super::fk::frame_pose_l(model, ws, frame), point);
    let axes = reference.axes(&pose, |f| super::fk::frame_pose_l(model, ws, f));
    jacobian_columns(
        model,
        |k| ws.base_from_joint[k],
        frame,
        &pose,
        axes.as_ref(),
        out.as_mut_slice(),
    );
    pose.to_pose()
}

/// [`frame_jacobian`] of four configurations at once after
/// [`super::fk::forward_kinematics_lanes`]: `out` = 6·nv lanes, column-major (entry
/// (row, column) at `6·column + row`). Lane i is bit-identical to [`frame_jacobian`]
/// of configuration i.
#[inline(always)]
pub(crate) fn frame_jacobian_lanes(
    model: &RobotModel,
    poses: &[PoseL<F4>],
    frame: usize,
    point: Option<&Vector3<f64>>,
    reference: Reference,
    out: &mut [F4],
) -> PoseL<F4> {
    let pose = offset_point(super::fk::frame_pose_lanes(model, poses, frame), point);
    let axes = reference.axes(&pose, |f| super::fk::frame_pose_lanes(model, poses, f));
    jacobian_columns(model, |k| poses[k], frame, &pose, axes.as_ref(), out);
    pose
}

/// The columns of the Jacobian of the point `pose` of frame `frame` (the kernel of
/// [`frame_jacobian`] and [`frame_jacobian_lanes`]); `out` is 6×nv column-major, in
/// base axes, or in the axes `axes` (a rotation in base axes) when given.
#[inline(always)]
fn jacobian_columns<T: Real>(
    model: &RobotModel,
    joint_pose: impl Fn(usize) -> PoseL<T>,
    frame: usize,
    pose: &PoseL<T>,
    axes: Option<&[T; 9]>,
    out: &mut [T],
) {
    out.iter_mut().for_each(|x| *x = T::splat(0.0));
    let p = pose.p;
    for k in model.support(frame) {
        let j = &model.joints[k];
        let jp = joint_pose(k);
        if j.jtype == JointType::Ball {
            // Revolute columns about the moving frame's x, y, z.
            let d = [p[0] - jp.p[0], p[1] - jp.p[1], p[2] - jp.p[2]];
            for a in 0..3 {
                let z = [jp.r[3 * a], jp.r[3 * a + 1], jp.r[3 * a + 2]];
                let c = &mut out[6 * (j.v_index + a)..6 * (j.v_index + a) + 6];
                let v = [
                    z[1] * d[2] - z[2] * d[1],
                    z[2] * d[0] - z[0] * d[2],
                    z[0] * d[1] - z[1] * d[0],
                ];
                for i in 0..3 {
                    c[i] = c[i] + z[i];
                    c[3 + i] = c[3 + i] + v[i];
                }
            }
            continue;
        }
        let z = [jp.r[6], jp.r[7], jp.r[8]];
        let s = T::splat(j.multiplier);
        let c = &mut out[6 * j.v_index..6 * j.v_index + 6];
        if j.jtype.is_rotational() {
            let d = [p[0] - jp.p[0], p[1] - jp.p[1], p[2] - jp.p[2]];
            let v = [
                z[1] * d[2] - z[2] * d[1],
                z[2] * d[0] - z[0] * d[2],
                z[0] * d[1] - z[1] * d[0],
            ];
            for i in 0..3 {
                c[i] = c[i] + z[i] * s;
                c[3 + i] = c[3 + i] + v[i] * s;
            }
        } else {
            for i in 0..3 {
                c[3 + i] = c[3 + i] + z[i] * s;
            }
        }
    }
    if let Some(r) = axes {
        // [ω; v] in those axes: Rᵀ ω, Rᵀ v.
        for c in out.chunks_exact_mut(6) {
            for b in [0, 3] {
                let x = [c[b], c[b + 1], c[b + 2]];
                for i in 0..3 {
                    c[b + i] = r[3 * i] * x[0] + r[3 * i + 1] * x[1] + r[3 * i + 2] * x[2];
                }
            }
        }
    }
}
