//! The immutable robot model: a kinematic tree of moving joints with frames
//! (links) attached to them, built from URDF ([`urdf`]), MJCF ([`mjcf`]) or DH tables
//! ([`dh`]).
//!
//! Internally every moving joint turns about (or slides along) the **z axis of its
//! own joint frame**: an arbitrary URDF axis is absorbed into constant placements at
//! load time, so the per-configuration work is one `sin_cos` and a few fused
//! multiplications per joint. Fixed joints are folded into constant frame
//! placements and never become columns.
//!
//! One joint type is irregular: a [`JointType::Ball`] turns freely about its joint
//! frame's origin, its configuration a unit quaternion `[qw, qx, qy, qz]` (4 entries
//! of q) and its velocity the angular velocity in its moving frame's axes (3 entries
//! of the velocity, 3 Jacobian columns). Everything else with more than one degree of
//! freedom is built from the regular types: a free-flyer (URDF `floating`, MJCF
//! `free`, the `floating_base` load option) is three prismatic joints along the
//! parent's x, y, z then a ball, a URDF `planar` joint two prismatic joints and a
//! revolute. So the model has two sizes: [`RobotModel::nq`] (length of q) and
//! [`RobotModel::nv`] (length of q̇, Jacobian columns, torques); each joint has a
//! `q_index` into q and a `v_index` into the velocity. They differ only when the model
//! has a ball ([`RobotModel::has_ball`]).

pub mod dh;
#[cfg(test)]
pub(crate) mod floating_tests;
pub mod mjcf;
mod numbers;
pub mod srdf;
mod tree;
pub mod urdf;

use std::collections::HashMap;

use nalgebra::Vector3;

use crate::error::{Error, Result};
use crate::math::Pose;

/// The joint types of the model description.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum JointType {
    /// Rotation about an axis, with limits.
    Revolute,
    /// Rotation about an axis without limits; one angle in q.
    Continuous,
    /// Translation along an axis.
    Prismatic,
    /// Free rotation about the joint frame's origin: q = a unit quaternion
    /// `[qw, qx, qy, qz]` (4 entries), velocity = angular velocity `[wx, wy, wz]` in
    /// the joint's moving frame (3 entries and Jacobian columns). The rotation part of
    /// a free-flyer; MJCF `ball`.
    Ball,
}

impl JointType {
    /// The URDF name of the type.
    pub fn as_str(self) -> &'static str {
        match self {
            JointType::Revolute => "revolute",
            JointType::Continuous => "continuous",
            JointType::Prismatic => "prismatic",
            JointType::Ball => "ball",
        }
    }

    /// True for revolute and continuous joints (one angle about the joint's z); false
    /// for prismatic and ball joints.
    pub fn is_rotational(self) -> bool {
        matches!(self, JointType::Revolute | JointType::Continuous)
    }

    /// Entries of q of one joint of this type: 4 for a ball, else 1.
    pub fn nq(self) -> usize {
        match self {
            JointType::Ball => 4,
            _ => 1,
        }
    }

    /// Entries of the velocity (Jacobian columns) of one joint of this type: 3 for a
    /// ball, else 1.
    pub fn nv(self) -> usize {
        match self {
            JointType::Ball => 3,
            _ => 1,
        }
    }
}

/// Entries of a placement within this of 0 or ±1 count as exactly that in a
/// [`PlacementShape`]: the roundoff of `cos(π/2)` in URDF `rpy` is 6e-17.
pub const SHAPE_TOLERANCE: f64 = 1e-14;

/// The zeros and ones of a constant placement, found when the model is built: the FK
/// kernels skip the multiplications by 0 and ±1 they imply (most URDF and DH
/// placements turn by multiples of π/2). Taking the entries within
/// [`SHAPE_TOLERANCE`] as exact changes a pose by less than 1e-15.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlacementShape {
    /// `Some((axis, sign))` when rotation column c is `sign[c]·e_axis[c]` (a signed
    /// permutation matrix); `None` for any other rotation.
    pub permutation: Option<([usize; 3], [f64; 3])>,
    /// Which translation components are non-zero.
    pub translation: [bool; 3],
}

impl PlacementShape {
    /// The shape of `p`.
    pub fn of(p: &Pose) -> Self {
        let mut axis = [0; 3];
        let mut sign = [0.0; 3];
        let mut used = [false; 3];
        let mut permutation = true;
        for c in 0..3 {
            let col = p.rot.column(c);
            let big: Vec<usize> = (0..3).filter(|&i| col[i].abs() > SHAPE_TOLERANCE).collect();
            match big[..] {
                [i] if (col[i].abs() - 1.0).abs() <= SHAPE_TOLERANCE && !used[i] => {
                    axis[c] = i;
                    sign[c] = col[i].signum();
                    used[i] = true;
                }
                _ => permutation = false,
            }
        }
        PlacementShape {
            permutation: permutation.then_some((axis, sign)),
            translation: std::array::from_fn(|i| p.pos[i].abs() > SHAPE_TOLERANCE),
        }
    }
}

/// A moving joint of the internal tree (actuated or mimic).
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Joint name from the source model.
    pub name: String,
    /// Revolute/continuous rotate about local z; prismatic slide along local z; a ball
    /// turns about the local origin by the rotation of its quaternion.
    pub jtype: JointType,
    /// Index of the parent moving joint, `None` when attached to the base.
    pub parent: Option<usize>,
    /// `parent_from_joint`: from the parent joint's moving frame (or the base) to this
    /// joint's frame before its motion.
    pub placement: Pose,
    /// The zeros and ones of `placement`.
    pub shape: PlacementShape,
    /// First entry of q that drives this joint (a ball: 4 entries from here).
    pub q_index: usize,
    /// First entry of the velocity (and Jacobian column) of this joint (a ball: 3
    /// entries from here). Equals `q_index` in a model without balls.
    pub v_index: usize,
    /// Joint value = `multiplier * q[q_index] + offset` (1 and 0 unless mimic; a ball
    /// is never mimic nor mimicked).
    pub multiplier: f64,
    /// See `multiplier`.
    pub offset: f64,
    /// True when the joint mimics another one (it is then not part of q).
    pub mimic: bool,
    /// Mass (kg) of the links rigidly attached to this joint's moving frame.
    pub mass: f64,
    /// First moment Σ m·c of those links, in this joint's moving frame (kg·m).
    pub first_moment: Vector3<f64>,
}

/// An actuated joint as the model description lists it (in q order). The joints a
/// free-flyer or a planar joint expands into are listed one by one: `<joint>/x`,
/// `<joint>/y`, `<joint>/z` (prismatic, no limits) and `<joint>` (the ball) for a
/// free-flyer, `<joint>/x`, `<joint>/y` (prismatic) and `<joint>/theta` (continuous)
/// for a planar joint.
#[derive(Debug, Clone, PartialEq)]
pub struct JointInfo {
    /// Joint name (a ball's q entries are named `<name>/qw` … by
    /// [`RobotModel::q_names`], its velocity entries `<name>/wx` … by
    /// [`RobotModel::v_names`]).
    pub name: String,
    /// Joint type.
    pub jtype: JointType,
    /// First entry of q of this joint.
    pub q_index: usize,
    /// First entry of the velocity of this joint.
    pub v_index: usize,
    /// Lower limit (rad or m); `-inf` for continuous joints, unlimited MJCF slide
    /// joints, the parts of free-flyers and planar joints, and balls (no limits).
    pub lower: f64,
    /// Upper limit (rad or m); `+inf` for continuous joints.
    pub upper: f64,
    /// Velocity limit |q̇| ≤ this (rad/s or m/s), when the model gives one: URDF
    /// `<limit velocity>` (0 or absent = none given), DH `velocity`.
    pub velocity_limit: Option<f64>,
    /// Effort limit |τ| ≤ this (N·m or N), when the model gives one: URDF
    /// `<limit effort>` (0 or absent = none given), DH `effort`.
    pub effort_limit: Option<f64>,
}

/// A named frame (a link, or an extra frame such as a DH tool point).
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Frame name (the link name).
    pub name: String,
    /// Moving joint the frame is rigidly attached to; `None` for the base.
    pub parent: Option<usize>,
    /// `joint_from_frame` (or `base_from_frame` when `parent` is `None`).
    pub placement: Pose,
    /// The zeros and ones of `placement`.
    pub shape: PlacementShape,
}

/// An immutable robot model, shared between threads behind an `Arc`.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotModel {
    /// Robot name.
    pub name: String,
    /// Moving joints in depth-first order (a parent always precedes its children).
    pub joints: Vec<Joint>,
    /// Actuated joints in q order.
    pub actuated: Vec<JointInfo>,
    /// All frames; frame 0 is the root link (base).
    pub frames: Vec<Frame>,
    /// Frame indices of the tips (links without children), in depth-first order.
    pub tips: Vec<usize>,
    /// Total mass of all links (kg).
    pub total_mass: f64,
    /// The moving joints that rotate, in order (the FK takes their sines and cosines
    /// four at a time).
    pub rotating: Vec<usize>,
    /// Names of the source's fixed joints (folded into placements).
    pub fixed_joints: Vec<String>,
    /// Groups, named states and passive joints of an SRDF given with the model.
    pub semantic: srdf::Semantic,
    frame_index: HashMap<String, usize>,
    nq: usize,
    nv: usize,
}

/// Options of building a model from a document.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct LoadOptions {
    /// Add a free-flyer joint `root_joint` from a new fixed root frame `world` to the
    /// document's root link (Pinocchio's `JointModelFreeFlyer` root, MoveIt's floating
    /// virtual joint): q starts `[x, y, z, qw, qx, qy, qz]`, the velocity
    /// `[vx, vy, vz, wx, wy, wz]` (linear in world axes, angular in the root link's).
    pub floating_base: bool,
}

/// How far from 1 the norm of a ball joint's quaternion in a given q may be (it is
/// then normalised, [`RobotModel::normalize_quaternions`]): the service's check.
pub const Q_QUATERNION_NORM_TOLERANCE: f64 = 1e-3;

impl RobotModel {
    /// Number of actuated joints of the internal tree: `actuated.len()` (a free-flyer
    /// counts 4, a planar joint 3). Equals [`RobotModel::nq`] and [`RobotModel::nv`]
    /// in a model without balls — the only models the service serves so far, whose
    /// code still sizes q, q̇ and Jacobians by it.
    pub fn dof(&self) -> usize {
        self.actuated.len()
    }

    /// Length of q (a ball counts 4).
    pub fn nq(&self) -> usize {
        self.nq
    }

    /// Length of the velocity q̇: Jacobian columns, torques (a ball counts 3).
    pub fn nv(&self) -> usize {
        self.nv
    }

    /// True when some joint is a ball (then `nq() != nv()`).
    pub fn has_ball(&self) -> bool {
        self.nq != self.nv
    }

    /// The first ball joint's name, if any (for messages).
    pub fn first_ball(&self) -> Option<&str> {
        self.actuated
            .iter()
            .find(|j| j.jtype == JointType::Ball)
            .map(|j| j.name.as_str())
    }

    /// Names of the entries of q, in order: an actuated joint's name, a ball's
    /// `<name>/qw`, `<name>/qx`, `<name>/qy`, `<name>/qz` (so a free-flyer `root` gives
    /// `root/x root/y root/z root/qw root/qx root/qy root/qz`).
    pub fn q_names(&self) -> Vec<String> {
        let mut out = Vec::with_capacity(self.nq);
        for j in &self.actuated {
            match j.jtype {
                JointType::Ball => {
                    out.extend(["qw", "qx", "qy", "qz"].map(|c| format!("{}/{c}", j.name)))
                }
                _ => out.push(j.name.clone()),
            }
        }
        out
    }

    /// Names of the entries of the velocity (the Jacobian's columns, the torques), in
    /// order: an actuated joint's name, a ball's `<name>/wx`, `<name>/wy`, `<name>/wz`.
    pub fn v_names(&self) -> Vec<String> {
        let mut out = Vec::with_capacity(self.nv);
        for j in &self.actuated {
            match j.jtype {
                JointType::Ball => {
                    out.extend(["wx", "wy", "wz"].map(|c| format!("{}/{c}", j.name)))
                }
                _ => out.push(j.name.clone()),
            }
        }
        out
    }

    /// Number of moving joints, actuated and mimic.
    pub fn num_moving_joints(&self) -> usize {
        self.joints.len()
    }

    /// Index of the frame named `name`.
    pub fn frame_id(&self, name: &str) -> Result<usize> {
        self.frame_index
            .get(name)
            .copied()
            .ok_or_else(|| Error::UnknownFrame {
                robot: self.name.clone(),
                name: name.to_string(),
                hint: format!(
                    "{} (the robot's frames: GET /v1/robots/{{robot}}, gRPC Robots.Get)",
                    crate::error::did_you_mean(&crate::error::nearest(
                        name,
                        self.frames.iter().map(|f| f.name.as_str())
                    ))
                ),
            })
    }

    /// The actuated joints' names in q order for a message: all of them up to 12,
    /// else the first 10 and how many more.
    pub(crate) fn joint_list(&self) -> String {
        name_list(self.actuated.iter().map(|j| j.name.as_str()))
    }

    /// The names of q's entries ([`RobotModel::q_names`]) for a message, as
    /// [`RobotModel::joint_list`]; the joint list itself in a model without balls.
    pub(crate) fn q_list(&self) -> String {
        if self.has_ball() {
            name_list(self.q_names().iter().map(String::as_str))
        } else {
            self.joint_list()
        }
    }

    /// The names of the velocity's entries ([`RobotModel::v_names`]) for a message, as
    /// [`RobotModel::q_list`].
    pub(crate) fn v_list(&self) -> String {
        if self.has_ball() {
            name_list(self.v_names().iter().map(String::as_str))
        } else {
            self.joint_list()
        }
    }

    /// Per velocity entry (nv): true for the entries that no model format gives a
    /// limit — a ball's three, and the parts of a free-flyer (`j/x`, `j/y`, `j/z`
    /// before the ball `j`) or of a planar joint (`j/x`, `j/y`, `j/theta`). The
    /// service takes them as unlimited where the model's velocity or effort limits
    /// are asked for.
    pub fn unlimitable_v(&self) -> Vec<bool> {
        let a = &self.actuated;
        let mut out = Vec::with_capacity(self.nv);
        for (k, j) in a.iter().enumerate() {
            let part_of = |base: &str| {
                j.name
                    .strip_prefix(base)
                    .and_then(|r| r.strip_prefix('/'))
                    .is_some()
            };
            let unlimitable = match j.jtype {
                JointType::Ball => true,
                // A free-flyer's x, y, z: the ball `base` follows within three joints.
                JointType::Prismatic => {
                    a[k + 1..a.len().min(k + 4)]
                        .iter()
                        .any(|b| b.jtype == JointType::Ball && part_of(&b.name))
                        || a[k + 1..a.len().min(k + 3)].iter().any(|t| {
                            t.name.ends_with("/theta") && part_of(t.name.trim_end_matches("/theta"))
                        })
                }
                // A planar joint's angle.
                JointType::Continuous => {
                    j.name.ends_with("/theta")
                        && k >= 2
                        && a[k - 2].name == format!("{}/x", j.name.trim_end_matches("/theta"))
                }
                JointType::Revolute => false,
            };
            out.extend(std::iter::repeat_n(unlimitable, j.jtype.nv()));
        }
        out
    }

    /// The frame used when a request names none: the single tip, or an error naming
    /// the tips.
    pub fn default_frame(&self) -> Result<usize> {
        match self.tips.as_slice() {
            [one] => Ok(*one),
            _ => Err(Error::AmbiguousFrame {
                robot: self.name.clone(),
                tips: self.tip_names(),
            }),
        }
    }

    /// Names of the tips.
    pub fn tip_names(&self) -> Vec<String> {
        self.tips
            .iter()
            .map(|&f| self.frames[f].name.clone())
            .collect()
    }

    /// Names of the actuated joints in q order, one per actuated joint of the internal
    /// tree (`actuated`, [`RobotModel::dof`] of them): the q names and the Jacobian's
    /// columns in a model without balls (a ball is one name here, 4 q entries and 3
    /// columns: use [`RobotModel::q_names`] / [`RobotModel::v_names`]).
    pub fn joint_names(&self) -> Vec<String> {
        self.actuated.iter().map(|j| j.name.clone()).collect()
    }

    /// Names of all frames.
    pub fn frame_names(&self) -> Vec<String> {
        self.frames.iter().map(|f| f.name.clone()).collect()
    }

    /// Moving joints that move `frame` (its ancestors), from the frame towards the base.
    pub fn support(&self, frame: usize) -> SupportIter<'_> {
        SupportIter {
            joints: &self.joints,
            next: self.frames[frame].parent,
        }
    }

    /// `base_from_frame` at `q` by the plain recursion over the joints (T_k = T_parent ·
    /// placement · motion(multiplier·q + offset), frame = T_joint · placement): the
    /// model's own reference for the format parsers' tests, which may not use `algo`.
    #[cfg(test)]
    pub(crate) fn reference_pose(&self, q: &[f64], frame: usize) -> Pose {
        let mut t: Vec<Pose> = Vec::with_capacity(self.joints.len());
        for j in &self.joints {
            let v = j.multiplier * q[j.q_index] + j.offset;
            let motion = match j.jtype {
                JointType::Ball => {
                    let w = &q[j.q_index..j.q_index + 4];
                    let r = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                        w[0], w[1], w[2], w[3],
                    ));
                    Pose::new(*r.to_rotation_matrix().matrix(), Vector3::zeros())
                }
                t if t.is_rotational() => Pose::rot_z(v),
                _ => Pose::translation(0.0, 0.0, v),
            };
            let parent = j.parent.map_or(Pose::IDENTITY, |p| t[p]);
            t.push(parent.mul(&j.placement).mul(&motion));
        }
        let f = &self.frames[frame];
        f.parent.map_or(Pose::IDENTITY, |p| t[p]).mul(&f.placement)
    }

    /// Each joint at the middle of its limits, 0 where it has none, a ball at the
    /// identity quaternion `[1, 0, 0, 0]` (IK's default seed, the `middle` state);
    /// [`RobotModel::nq`] values.
    pub fn middle_q(&self) -> Vec<f64> {
        let mut q = Vec::with_capacity(self.nq);
        for j in &self.actuated {
            if j.jtype == JointType::Ball {
                q.extend([1.0, 0.0, 0.0, 0.0]);
            } else if j.lower.is_finite() && j.upper.is_finite() {
                q.push(0.5 * (j.lower + j.upper));
            } else {
                q.push(0.0);
            }
        }
        q
    }

    /// Checks a configuration: length [`RobotModel::nq`] and finite values (not the
    /// quaternions' norms: [`RobotModel::check_quaternions`]).
    pub(crate) fn check_q(&self, q: &[f64]) -> Result<()> {
        if q.len() != self.nq() {
            return Err(Error::JointCount {
                field: "q".into(),
                expected: self.nq(),
                got: q.len(),
                joints: self.q_list(),
                hint: String::new(),
            });
        }
        crate::error::check_finite("q", q)
    }

    /// Checks that every ball's quaternion in `q` (length [`RobotModel::nq`]) has a
    /// norm within [`Q_QUATERNION_NORM_TOLERANCE`] of 1; the error names the joint.
    pub fn check_quaternions(&self, field: &str, q: &[f64]) -> Result<()> {
        for j in self.actuated.iter().filter(|j| j.jtype == JointType::Ball) {
            let w = &q[j.q_index..j.q_index + 4];
            let norm = w.iter().map(|x| x * x).sum::<f64>().sqrt();
            if norm.is_nan() || (norm - 1.0).abs() > Q_QUATERNION_NORM_TOLERANCE {
                return Err(Error::invalid(
                    format!("{field}[{}..{}]", j.q_index, j.q_index + 4),
                    format!(
                        "the quaternion [qw, qx, qy, qz] of joint `{}` has norm {norm}, not 1 \
                         (within {Q_QUATERNION_NORM_TOLERANCE})",
                        j.name
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Normalises every ball's quaternion in `q` (length [`RobotModel::nq`]) to unit
    /// norm with `qw ≥ 0` (the same rotation). A zero quaternion becomes the identity.
    pub fn normalize_quaternions(&self, q: &mut [f64]) {
        for j in self.actuated.iter().filter(|j| j.jtype == JointType::Ball) {
            normalize_quaternion(&mut q[j.q_index..j.q_index + 4]);
        }
    }

    /// `q ⊕ step·dv`: the configuration reached from `q` (nq values) moving with
    /// velocity `dv` (nv values) for `step`: every regular entry adds `step·dv`, a
    /// ball's quaternion becomes `quat ⊗ exp(step·ω/2)`, ω = its three entries of dv
    /// (the rotation by `step·ω` about the ball's moving axes, body axes). The result
    /// has unit quaternions with `qw ≥ 0`.
    pub fn integrate(&self, q: &[f64], dv: &[f64], step: f64) -> Vec<f64> {
        let mut out = q.to_vec();
        for j in &self.actuated {
            let (iq, iv) = (j.q_index, j.v_index);
            if j.jtype == JointType::Ball {
                let r = quat(&q[iq..iq + 4])
                    * nalgebra::UnitQuaternion::from_scaled_axis(
                        Vector3::new(dv[iv], dv[iv + 1], dv[iv + 2]) * step,
                    );
                let w = r.into_inner();
                out[iq..iq + 4].copy_from_slice(&[w.w, w.i, w.j, w.k]);
                normalize_quaternion(&mut out[iq..iq + 4]);
            } else {
                out[iq] = q[iq] + step * dv[iv];
            }
        }
        out
    }

    /// The velocity `v` (nv values) that [`RobotModel::integrate`] takes from `q0` to
    /// `q1` in unit time: `q1 = q0 ⊕ v`. Regular entries subtract; a ball's entries are
    /// `log(quat0⁻¹ ⊗ quat1)` (rotation vector in body axes, the shorter way round, so
    /// of angle ≤ π).
    pub fn difference(&self, q0: &[f64], q1: &[f64]) -> Vec<f64> {
        let mut v = vec![0.0; self.nv];
        for j in &self.actuated {
            let (iq, iv) = (j.q_index, j.v_index);
            if j.jtype == JointType::Ball {
                let r = quat(&q0[iq..iq + 4]).inverse() * quat(&q1[iq..iq + 4]);
                let w = r.scaled_axis();
                v[iv..iv + 3].copy_from_slice(&[w.x, w.y, w.z]);
            } else {
                v[iv] = q1[iq] - q0[iq];
            }
        }
        v
    }

    pub(crate) fn new_internal(
        name: String,
        joints: Vec<Joint>,
        actuated: Vec<JointInfo>,
        frames: Vec<Frame>,
        tips: Vec<usize>,
        total_mass: f64,
    ) -> Result<Self> {
        let mut frame_index = HashMap::with_capacity(frames.len());
        for (i, f) in frames.iter().enumerate() {
            if frame_index.insert(f.name.clone(), i).is_some() {
                return Err(Error::model(format!("duplicate frame name `{}`", f.name)));
            }
        }
        let rotating = (0..joints.len())
            .filter(|&k| joints[k].jtype.is_rotational())
            .collect();
        let nq = actuated.iter().map(|j| j.jtype.nq()).sum();
        let nv = actuated.iter().map(|j| j.jtype.nv()).sum();
        Ok(Self {
            nq,
            nv,
            name,
            rotating,
            joints,
            actuated,
            frames,
            tips,
            total_mass,
            fixed_joints: Vec::new(),
            semantic: srdf::Semantic::default(),
            frame_index,
        })
    }
}

/// The unit quaternion of `w` = `[qw, qx, qy, qz]` (normalised).
fn quat(w: &[f64]) -> nalgebra::UnitQuaternion<f64> {
    nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w[0], w[1], w[2], w[3]))
}

/// Normalises a quaternion `[qw, qx, qy, qz]` in place to unit norm with `qw ≥ 0`;
/// a zero (or non-finite) one becomes the identity `[1, 0, 0, 0]`.
pub fn normalize_quaternion(w: &mut [f64]) {
    let norm = w.iter().map(|x| x * x).sum::<f64>().sqrt();
    if !(norm.is_finite() && norm > 0.0) {
        w.copy_from_slice(&[1.0, 0.0, 0.0, 0.0]);
        return;
    }
    let s = if w[0] < 0.0 { -1.0 / norm } else { 1.0 / norm };
    w.iter_mut().for_each(|x| *x *= s);
}

/// Names for a message: all of them up to 12, else the first 10 and how many more.
fn name_list<'a>(names: impl ExactSizeIterator<Item = &'a str>) -> String {
    let n = names.len();
    let shown = if n <= 12 { n } else { 10 };
    let mut s: Vec<String> = names.take(shown).map(str::to_string).collect();
    if shown < n {
        s.push(format!("… and {} more", n - shown));
    }
    s.join(", ")
}

/// Iterator over the moving joints supporting a frame, nearest first.
pub struct SupportIter<'a> {
    joints: &'a [Joint],
    next: Option<usize>,
}

impl Iterator for SupportIter<'_> {
    type Item = usize;
    fn next(&mut self) -> Option<usize> {
        let j = self.next?;
        self.next = self.joints[j].parent;
        Some(j)
    }
}

/// The formats a model can be given in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModelFormat {
    /// URDF XML.
    Urdf,
    /// kinserve's DH table JSON ([`dh`]).
    Dh,
    /// MuJoCo's MJCF XML ([`mjcf`]).
    Mjcf,
}

impl ModelFormat {
    /// The format of a model file, from its name: `*.urdf`, `*.dh.json`, `*.mjcf` or
    /// `*.mjcf.xml` (a bare `*.xml` could be either XML format, so it is not taken).
    pub fn from_path(path: &std::path::Path) -> Option<Self> {
        let name = path.file_name()?.to_str()?;
        if name.ends_with(".urdf") {
            Some(ModelFormat::Urdf)
        } else if name.ends_with(".dh.json") {
            Some(ModelFormat::Dh)
        } else if name.ends_with(".mjcf") || name.ends_with(".mjcf.xml") {
            Some(ModelFormat::Mjcf)
        } else {
            None
        }
    }
}

/// Parses a model from text in the given format, with load options ([`LoadOptions::floating_base`]: URDF and MJCF;
/// a DH table has no root link to float and refuses it).
pub fn parse_model_with(
    format: ModelFormat,
    text: &str,
    options: &LoadOptions,
) -> Result<RobotModel> {
    check_not_a_path(format, text)?;
    match format {
        ModelFormat::Urdf => urdf::parse_urdf_with(text, options),
        ModelFormat::Dh if options.floating_base => Err(Error::InvalidDh {
            message: "floating_base is for URDF and MJCF models (a DH table is a fixed-base \
                      arm; give a base transform instead)"
                .into(),
        }),
        ModelFormat::Dh => dh::parse_dh_json(text),
        ModelFormat::Mjcf => mjcf::parse_mjcf_with(text, options),
    }
}

/// Refuses a document that is a file path (one short line, no markup) rather than the
/// file's text, saying how to send the contents.
fn check_not_a_path(format: ModelFormat, text: &str) -> Result<()> {
    let t = text.trim();
    let path_like = !t.is_empty()
        && t.len() <= 4096
        && !t.contains('\n')
        && !t.starts_with('<')
        && !t.starts_with('{')
        && (t.contains('/')
            || t.contains('\\')
            || [".urdf", ".xml", ".mjcf", ".json", ".xacro"]
                .iter()
                .any(|e| t.to_ascii_lowercase().ends_with(e)));
    if !path_like {
        return Ok(());
    }
    let (field, flag) = match format {
        ModelFormat::Urdf => ("urdf", "u"),
        ModelFormat::Dh => ("dh", "d"),
        ModelFormat::Mjcf => ("mjcf", "m"),
    };
    let message = format!(
        "`{t}` looks like a file path, not the model's text: kinserve never opens files a \
         request names. Send the file's contents, e.g. `jq -n --rawfile {flag} {t} \
         '{{name: \"my_robot\", {field}: ${flag}}}'` as the JSON body, or the file itself: `curl \
         --data-binary @{t} -H 'content-type: application/xml' \
         'localhost:8080/v1/robots?name=my_robot'`"
    );
    Err(match format {
        ModelFormat::Urdf => Error::InvalidUrdf { message },
        ModelFormat::Dh => Error::InvalidDh { message },
        ModelFormat::Mjcf => Error::InvalidMjcf { message },
    })
}

/// Loads a model file (`*.urdf`, `*.dh.json`, `*.mjcf` or `*.mjcf.xml`). The file
/// itself is the only one read: nothing it names (meshes, includes) is opened.
pub fn load_model_file(path: &std::path::Path) -> Result<RobotModel> {
    load_model_file_with(path, &LoadOptions::default())
}

/// [`load_model_file`] with load options.
pub fn load_model_file_with(path: &std::path::Path, options: &LoadOptions) -> Result<RobotModel> {
    let format = ModelFormat::from_path(path).ok_or_else(|| {
        Error::model(format!(
            "{}: unknown model file type (expected .urdf, .dh.json, .mjcf or .mjcf.xml)",
            path.display()
        ))
    })?;
    let text = std::fs::read_to_string(path)
        .map_err(|e| Error::model(format!("{}: {e}", path.display())))?;
    parse_model_with(format, &text, options)
}

#[cfg(test)]
mod shape_tests {
    use super::*;
    use nalgebra::Matrix3;

    #[test]
    fn placement_shapes() {
        let id = PlacementShape::of(&Pose::IDENTITY);
        assert_eq!(id.permutation, Some(([0, 1, 2], [1.0, 1.0, 1.0])));
        assert_eq!(id.translation, [false; 3]);
        // rpy (π/2, 0, 0): cos(π/2) = 6e-17 counts as 0; columns x, z, -y.
        let p = PlacementShape::of(&Pose::from_xyz_rpy(
            [0.0, -0.316, 6e-18],
            [FRAC_PI_2, 0.0, 0.0],
        ));
        assert_eq!(p.permutation, Some(([0, 2, 1], [1.0, 1.0, -1.0])));
        assert_eq!(p.translation, [false, true, false]);
        // A quarter turn about z then a half turn about x.
        let q = PlacementShape::of(&Pose::from_xyz_rpy([0.1, 0.2, 0.3], [PI, 0.0, FRAC_PI_2]));
        let (axis, sign) = q.permutation.expect("signed permutation");
        let mut seen = axis;
        seen.sort_unstable();
        assert_eq!(seen, [0, 1, 2]);
        assert!(sign.iter().all(|s| s.abs() == 1.0));
        assert_eq!(q.translation, [true; 3]);
        // Not permutations: 45°, and a (singular) matrix repeating an axis.
        assert_eq!(
            PlacementShape::of(&Pose::rot_z(FRAC_PI_4)).permutation,
            None
        );
        let twice = Pose::new(
            Matrix3::new(1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0),
            Vector3::zeros(),
        );
        assert_eq!(PlacementShape::of(&twice).permutation, None);
        // Just above the tolerance is not zero.
        let tilted = Pose::rot_z(1e-12);
        assert_eq!(PlacementShape::of(&tilted).permutation, None);
    }

    use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};
}
