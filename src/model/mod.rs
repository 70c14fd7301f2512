//! The immutable robot model: a kinematic tree of moving joints with frames
//! (links) attached to them, built from URDF ([`urdf`]), MJCF ([`mjcf`]) or DH tables
//! ([`dh`]).
//!
//! Internally every moving joint turns about (or slides along) the **z axis of its
//! own joint frame**: an arbitrary URDF axis is absorbed into constant placements at
//! load time, so the per-configuration work is one `sin_cos` and a few fused
//! multiplications per joint. Fixed joints are folded into constant frame
//! placements and never become columns.

pub mod dh;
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
}

impl JointType {
    /// The URDF name of the type.
    pub fn as_str(self) -> &'static str {
        match self {
            JointType::Revolute => "revolute",
            JointType::Continuous => "continuous",
            JointType::Prismatic => "prismatic",
        }
    }

    /// True for revolute and continuous joints.
    pub fn is_rotational(self) -> bool {
        !matches!(self, JointType::Prismatic)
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
    /// Revolute/continuous rotate about local z; prismatic slide along local z.
    pub jtype: JointType,
    /// Index of the parent moving joint, `None` when attached to the base.
    pub parent: Option<usize>,
    /// `parent_from_joint`: from the parent joint's moving frame (or the base) to this
    /// joint's frame before its motion.
    pub placement: Pose,
    /// The zeros and ones of `placement`.
    pub shape: PlacementShape,
    /// Column of q that drives this joint.
    pub q_index: usize,
    /// Joint value = `multiplier * q[q_index] + offset` (1 and 0 unless mimic).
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

/// An actuated joint as the model description lists it (in q order).
#[derive(Debug, Clone, PartialEq)]
pub struct JointInfo {
    /// Joint name.
    pub name: String,
    /// Joint type.
    pub jtype: JointType,
    /// Lower limit (rad or m); `-inf` for continuous joints and unlimited MJCF slide
    /// joints.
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
}

impl RobotModel {
    /// Number of actuated joints (length of q).
    pub fn dof(&self) -> usize {
        self.actuated.len()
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
        let n = self.actuated.len();
        let shown = if n <= 12 { n } else { 10 };
        let mut s: Vec<&str> = self.actuated[..shown]
            .iter()
            .map(|j| j.name.as_str())
            .collect();
        let more;
        if shown < n {
            more = format!("… and {} more", n - shown);
            s.push(&more);
        }
        s.join(", ")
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

    /// Names of the actuated joints in q order (the Jacobian's columns).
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
            let motion = if j.jtype.is_rotational() {
                Pose::rot_z(v)
            } else {
                Pose::translation(0.0, 0.0, v)
            };
            let parent = j.parent.map_or(Pose::IDENTITY, |p| t[p]);
            t.push(parent.mul(&j.placement).mul(&motion));
        }
        let f = &self.frames[frame];
        f.parent.map_or(Pose::IDENTITY, |p| t[p]).mul(&f.placement)
    }

    /// Each joint at the middle of its limits, 0 where it has none (IK's default seed,
    /// the `middle` state).
    pub fn middle_q(&self) -> Vec<f64> {
        self.actuated
            .iter()
            .map(|j| {
                if j.lower.is_finite() && j.upper.is_finite() {
                    0.5 * (j.lower + j.upper)
                } else {
                    0.0
                }
            })
            .collect()
    }

    /// Checks a configuration: length `dof` and finite values.
    pub(crate) fn check_q(&self, q: &[f64]) -> Result<()> {
        if q.len() != self.dof() {
            return Err(Error::JointCount {
                field: "q".into(),
                expected: self.dof(),
                got: q.len(),
                joints: self.joint_list(),
                hint: String::new(),
            });
        }
        crate::error::check_finite("q", q)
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
        Ok(Self {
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

/// Parses a model from text in the given format.
pub(crate) fn parse_model(format: ModelFormat, text: &str) -> Result<RobotModel> {
    check_not_a_path(format, text)?;
    match format {
        ModelFormat::Urdf => urdf::parse_urdf(text),
        ModelFormat::Dh => dh::parse_dh_json(text),
        ModelFormat::Mjcf => mjcf::parse_mjcf(text),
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
    let format = ModelFormat::from_path(path).ok_or_else(|| {
        Error::model(format!(
            "{}: unknown model file type (expected .urdf, .dh.json, .mjcf or .mjcf.xml)",
            path.display()
        ))
    })?;
    let text = std::fs::read_to_string(path)
        .map_err(|e| Error::model(format!("{}: {e}", path.display())))?;
    parse_model(format, &text)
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
