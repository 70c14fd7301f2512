//! Geometric Jacobians, rows [ω; v] (CONVENTIONS.md).

use nalgebra::{Matrix3, Matrix6xX, Vector3};

use crate::error::{Error, Result};
use crate::math::Pose;
use crate::model::RobotModel;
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

    /// `"base"` or `"frame"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Reference::Base => "base",
            Reference::Frame => "frame",
        }
    }
}

/// Names of the six Jacobian rows, in order.
pub const ROW_NAMES: [&str; 6] = ["wx", "wy", "wz", "vx", "vy", "vz"];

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

/// The point whose velocity a Jacobian describes: frame `frame`'s origin moved by
/// `point` (given in the frame's own axes). Returns `base_from_point` (orientation of
/// the frame).
pub fn point_pose(
    model: &RobotModel,
    ws: &Workspace,
    frame: usize,
    point: Option<&Vector3<f64>>,
) -> Pose {
    let mut pose = super::fk::frame_pose(model, ws, frame);
    if let Some(p) = point {
        pose.pos += pose.rot * p;
    }
    pose
}

/// The 6×dof geometric Jacobian of a point of frame `frame` (see [`point_pose`]),
/// rows [ω; v], written into `out` (resized if needed). Requires
/// [`super::forward_kinematics`] at the configuration first.
///
/// Column j, for a joint that supports the frame: revolute `[ẑ_j; ẑ_j × (p − p_j)]`,
/// prismatic `[0; ẑ_j]`, scaled by the mimic multiplier and summed into the master's
/// column; zero for joints that do not move the frame. With `Reference::Frame` both
/// blocks are expressed in the frame's axes.
pub fn frame_jacobian(
    model: &RobotModel,
    ws: &Workspace,
    frame: usize,
    point: Option<&Vector3<f64>>,
    reference: Reference,
    out: &mut Matrix6xX<f64>,
) -> Pose {
    let n = model.dof();
    if out.ncols() != n {
        *out = Matrix6xX::zeros(n);
    } else {
        out.fill(0.0);
    }
    let pose = point_pose(model, ws, frame, point);
    let p = pose.pos;
    for k in model.support(frame) {
        let j = &model.joints[k];
        let jp = &ws.base_from_joint[k];
        let z: Vector3<f64> = jp.rot.column(2).into_owned();
        let col = j.q_index;
        let s = j.multiplier;
        if j.jtype.is_rotational() {
            let v = z.cross(&(p - jp.pos));
            add_col(out, col, &(z * s), &(v * s));
        } else {
            add_col(out, col, &Vector3::zeros(), &(z * s));
        }
    }
    if reference == Reference::Frame {
        rotate_rows(out, &pose.rot.transpose());
    }
    pose
}

#[inline]
fn add_col(out: &mut Matrix6xX<f64>, col: usize, w: &Vector3<f64>, v: &Vector3<f64>) {
    let mut c = out.column_mut(col);
    c[0] += w.x;
    c[1] += w.y;
    c[2] += w.z;
    c[3] += v.x;
    c[4] += v.y;
    c[5] += v.z;
}

/// Replaces each column `[ω; v]` with `[R ω; R v]`.
pub fn rotate_rows(j: &mut Matrix6xX<f64>, r: &Matrix3<f64>) {
    for mut c in j.column_iter_mut() {
        let w = r * Vector3::new(c[0], c[1], c[2]);
        let v = r * Vector3::new(c[3], c[4], c[5]);
        c[0] = w.x;
        c[1] = w.y;
        c[2] = w.z;
        c[3] = v.x;
        c[4] = v.y;
        c[5] = v.z;
    }
}
