//! Denavit–Hartenberg tables → [`RobotModel`].
//!
//! The JSON form (documented in `robots/README.md` and the main README):
//!
//! ```json
//! { "name": "puma560", "convention": "standard",
//!   "base": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]],
//!   "tool": [[1,0,0,0],[0,1,0,0],[0,0,1,0.1],[0,0,0,1]],
//!   "joints": [ {"name": "j1", "type": "revolute", "a": 0.0, "alpha": 1.5707963267948966,
//!                "d": 0.0, "offset": 0.0, "lower": -2.8, "upper": 2.8,
//!                "link": "link1", "mass": 1.0, "com": [0.0, 0.0, 0.0]} ] }
//! ```
//!
//! * `standard` (Spong/Siciliano): `A_i = Rot_z(θ) Trans_z(d) Trans_x(a) Rot_x(α)`,
//!   joint i moves about z_{i−1}.
//! * `modified` (Craig): `A_i = Rot_x(α_{i−1}) Trans_x(a_{i−1}) Rot_z(θ) Trans_z(d)`;
//!   the `a`, `alpha` of entry i are a_{i−1}, α_{i−1}.
//!
//! θ = q + offset for revolute joints (then `theta` must be absent and `d` is the
//! constant), d = q + offset for prismatic joints (then `d` must be absent and
//! `theta` is the constant); with `"flip": true`, θ = −q + offset (d = −q + offset). Frame i (named by `link`, default `link<i>`) is the frame
//! after A_i; `com` is given in it. `base` maps the base frame to DH frame 0, `tool`
//! maps frame n to the tool frame. A revolute joint without limits is continuous.

use nalgebra::Vector3;
use serde::Deserialize;

use super::RobotModel;
use super::tree::{JointSpec, JointSpecKind, LinkSpec, build_model};
use crate::error::{Error, Result};
use crate::math::Pose;

/// Which DH convention a table uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum DhConvention {
    /// Spong/Siciliano.
    Standard,
    /// Craig.
    Modified,
}

/// Joint type in a DH table: `revolute` (θ is the joint variable; without limits it
/// is continuous) or `prismatic` (d is).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum DhJointType {
    /// θ is the joint variable.
    Revolute,
    /// d is the joint variable.
    Prismatic,
}

/// One row of a DH table.
#[derive(Debug, Clone, PartialEq, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct DhJoint {
    /// Joint name (default `j<i>`).
    pub name: Option<String>,
    /// Joint type.
    #[serde(rename = "type")]
    pub jtype: DhJointType,
    /// Link length a (m).
    pub a: f64,
    /// Link twist α (rad).
    pub alpha: f64,
    /// Link offset d (m); only for revolute joints.
    pub d: Option<f64>,
    /// Joint angle θ (rad); only for prismatic joints.
    pub theta: Option<f64>,
    /// Added to q to give the joint variable.
    #[serde(default)]
    pub offset: f64,
    /// The joint moves the other way: θ = −q + offset (prismatic: d = −q + offset),
    /// Robotics Toolbox's `flip` (its Kinova Jaco and Mico use it). Limits stay in q.
    #[serde(default)]
    pub flip: bool,
    /// Lower limit (rad or m).
    pub lower: Option<f64>,
    /// Upper limit (rad or m).
    pub upper: Option<f64>,
    /// Velocity limit (rad/s or m/s), > 0.
    #[schema(exclusive_minimum = 0.0)]
    pub velocity: Option<f64>,
    /// Effort limit (N·m or N), > 0.
    #[schema(exclusive_minimum = 0.0)]
    pub effort: Option<f64>,
    /// Name of frame i.
    pub link: Option<String>,
    /// Mass of link i (kg).
    #[serde(default)]
    pub mass: f64,
    /// Centre of mass of link i in frame i (m).
    #[schema(min_items = 3, max_items = 3)]
    pub com: Option<[f64; 3]>,
}

/// A Denavit–Hartenberg table as accepted by kinserve (as `robots/*.dh.json`).
/// `standard`: A_i = Rot_z(θ) Trans_z(d) Trans_x(a) Rot_x(α); `modified` (Craig):
/// A_i = Rot_x(α_{i−1}) Trans_x(a_{i−1}) Rot_z(θ) Trans_z(d). θ = q + offset for
/// revolute joints (give the constant `d`), d = q + offset for prismatic ones (give
/// the constant `theta`).
#[derive(Debug, Clone, PartialEq, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct DhTable {
    /// Robot name.
    pub name: String,
    /// Free-text provenance of the numbers.
    #[serde(default)]
    pub source: Option<String>,
    /// DH convention.
    pub convention: DhConvention,
    /// Name of the base frame (default `base`).
    pub base_frame: Option<String>,
    /// base → DH frame 0: 4×4 rows first, or `[x, y, z, w, qx, qy, qz]`.
    pub base: Option<DhTransform>,
    /// frame n → tool: 4×4 rows first, or `[x, y, z, w, qx, qy, qz]`.
    pub tool: Option<DhTransform>,
    /// Name of the tool frame (default `tool`).
    pub tool_frame: Option<String>,
    /// The rows of the table.
    pub joints: Vec<DhJoint>,
}

fn dh_err(message: impl Into<String>) -> Error {
    Error::InvalidDh {
        message: message.into(),
    }
}

/// A base or tool transform of a DH table.
#[derive(Debug, Clone, PartialEq)]
pub enum DhTransform {
    /// A 4×4 homogeneous matrix, rows first.
    Matrix([[f64; 4]; 4]),
    /// Position and unit quaternion `[x, y, z, w, qx, qy, qz]` (normalised when its norm
    /// is within 1e-3 of 1).
    XyzQuat([f64; 7]),
}

impl utoipa::PartialSchema for DhTransform {
    fn schema() -> utoipa::openapi::RefOr<utoipa::openapi::schema::Schema> {
        use utoipa::openapi::schema::{ArrayBuilder, ObjectBuilder, OneOfBuilder, Type};
        let number = || ObjectBuilder::new().schema_type(Type::Number);
        let row = ArrayBuilder::new()
            .items(number())
            .min_items(Some(4))
            .max_items(Some(4));
        OneOfBuilder::new()
            .item(
                ArrayBuilder::new()
                    .items(row)
                    .min_items(Some(4))
                    .max_items(Some(4))
                    .description(Some("A 4×4 homogeneous transform, rows first")),
            )
            .item(
                ArrayBuilder::new()
                    .items(number())
                    .min_items(Some(7))
                    .max_items(Some(7))
                    .description(Some(
                        "[x, y, z, w, qx, qy, qz]: position, then the unit quaternion \
                         (normalised when its norm is within 1e-3 of 1)",
                    )),
            )
            .into()
    }
}

impl utoipa::ToSchema for DhTransform {}

impl<'de> Deserialize<'de> for DhTransform {
    /// Seven numbers are `[x, y, z, w, qx, qy, qz]`; anything else must be the 4×4 rows
    /// (and is refused with serde's own words for them: "invalid length 3, expected an
    /// array of length 4").
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        let v = serde_json::Value::deserialize(d)?;
        let seven = v
            .as_array()
            .is_some_and(|a| a.len() == 7 && a.iter().all(serde_json::Value::is_number));
        if seven {
            serde_json::from_value(v).map(DhTransform::XyzQuat)
        } else {
            serde_json::from_value(v).map(DhTransform::Matrix)
        }
        .map_err(serde::de::Error::custom)
    }
}

fn transform(what: &str, t: &Option<DhTransform>) -> Result<Pose> {
    match t {
        None => Ok(Pose::IDENTITY),
        Some(DhTransform::XyzQuat(v)) => {
            if !v.iter().all(|x| crate::error::acceptable(*x)) {
                return Err(dh_err(format!(
                    "`{what}` has a non-finite number or one whose magnitude exceeds 1e9"
                )));
            }
            Pose::from_xyz_quat(v).map_err(|norm| {
                dh_err(format!(
                    "`{what}`: the quaternion [w, x, y, z] has norm {norm}, not 1 (within {})",
                    crate::math::QUATERNION_NORM_TOLERANCE
                ))
            })
        }
        Some(DhTransform::Matrix(r)) => {
            if !r.iter().flatten().all(|v| crate::error::acceptable(*v)) {
                return Err(dh_err(format!(
                    "`{what}` has a non-finite number or one whose magnitude exceeds 1e9"
                )));
            }
            Pose::from_rows(r).ok_or_else(|| {
                dh_err(format!(
                    "`{what}` is not a rigid transform (orthonormal rotation, last row [0,0,0,1])"
                ))
            })
        }
    }
}

/// Parses the JSON form of a DH table and builds the model.
pub fn parse_dh_json(text: &str) -> Result<RobotModel> {
    let table: DhTable = serde_json::from_str(text).map_err(|e| dh_err(e.to_string()))?;
    build_dh(&table)
}

/// Builds a model from a DH table.
pub(crate) fn build_dh(t: &DhTable) -> Result<RobotModel> {
    if t.joints.is_empty() {
        return Err(dh_err("the table has no joints"));
    }
    let base = transform("base", &t.base)?;
    let tool = transform("tool", &t.tool)?;
    let base_name = t.base_frame.clone().unwrap_or_else(|| "base".into());
    if base_name.is_empty() || t.tool_frame.as_deref() == Some("") {
        return Err(dh_err("`base_frame` and `tool_frame` must not be empty"));
    }
    let mut links = vec![LinkSpec {
        name: base_name.clone(),
        mass: 0.0,
        com: Vector3::zeros(),
    }];
    let mut joints = Vec::with_capacity(t.joints.len() + 1);
    let mut prev = base_name;
    for (k, j) in t.joints.iter().enumerate() {
        let i = k + 1;
        let name = j.name.clone().unwrap_or_else(|| format!("j{i}"));
        let what = format!("joint {i} (`{name}`)");
        // Geometry and mass within MAX_MAGNITUDE; limits need only be finite.
        let nums = [j.a, j.alpha, j.offset, j.mass];
        let extra = [j.d, j.theta];
        let limits = [j.lower, j.upper];
        let bad = nums
            .iter()
            .chain(extra.iter().flatten())
            .chain(j.com.iter().flatten())
            .find(|v| !crate::error::acceptable(**v))
            .or_else(|| limits.iter().flatten().find(|v| !v.is_finite()));
        if let Some(v) = bad {
            return Err(dh_err(format!(
                "{what} has {v:e}: numbers must be finite, lengths, angles and masses within 1e9"
            )));
        }
        for (field, v) in [("velocity", j.velocity), ("effort", j.effort)] {
            if let Some(v) = v
                && !(v.is_finite() && v > 0.0)
            {
                return Err(dh_err(format!(
                    "{what} has {field} {v:e}: a limit must be finite and > 0 (omit it for none)"
                )));
            }
        }
        if j.mass < 0.0 {
            return Err(dh_err(format!("{what} has a negative mass {}", j.mass)));
        }
        let constant = match j.jtype {
            DhJointType::Revolute => {
                if j.theta.is_some() {
                    return Err(dh_err(format!(
                        "{what} is revolute: θ is the joint variable, give `offset`, not `theta`"
                    )));
                }
                // Rot_z(offset) Trans_z(d)
                Pose::rot_z(j.offset).mul(&Pose::translation(0.0, 0.0, j.d.unwrap_or(0.0)))
            }
            DhJointType::Prismatic => {
                if j.d.is_some() {
                    return Err(dh_err(format!(
                        "{what} is prismatic: d is the joint variable, give `offset`, not `d`"
                    )));
                }
                Pose::rot_z(j.theta.unwrap_or(0.0)).mul(&Pose::translation(0.0, 0.0, j.offset))
            }
        };
        let twist = Pose::translation(j.a, 0.0, 0.0).mul(&Pose::rot_x(j.alpha));
        let first = if i == 1 { base } else { Pose::IDENTITY };
        let (origin, after) = match t.convention {
            // A_i = Rot_z(q) · [Rot_z(off) Trans_z(d)] · Trans_x(a) Rot_x(α)
            DhConvention::Standard => (first, constant.mul(&twist)),
            // A_i = [Rot_x(α) Trans_x(a)] · [Rot_z(off) Trans_z(d)] · Rot_z(q)
            DhConvention::Modified => (
                first
                    .mul(&Pose::rot_x(j.alpha))
                    .mul(&Pose::translation(j.a, 0.0, 0.0))
                    .mul(&constant),
                Pose::IDENTITY,
            ),
        };
        let (kind, lower, upper) = match (j.jtype, j.lower, j.upper) {
            (DhJointType::Revolute, None, None) => (JointSpecKind::Continuous, 0.0, 0.0),
            (DhJointType::Revolute, Some(l), Some(u)) => (JointSpecKind::Revolute, l, u),
            (DhJointType::Prismatic, Some(l), Some(u)) => (JointSpecKind::Prismatic, l, u),
            (DhJointType::Prismatic, None, None) => {
                return Err(dh_err(format!(
                    "{what} is prismatic and needs `lower` and `upper`"
                )));
            }
            _ => {
                return Err(dh_err(format!(
                    "{what}: give both `lower` and `upper` or neither"
                )));
            }
        };
        let link = j.link.clone().unwrap_or_else(|| format!("link{i}"));
        let com = j.com.unwrap_or([0.0; 3]);
        links.push(LinkSpec {
            name: link.clone(),
            mass: j.mass,
            com: Vector3::new(com[0], com[1], com[2]),
        });
        joints.push(JointSpec {
            name,
            kind,
            parent: prev,
            child: link.clone(),
            origin,
            // θ = ±q + offset: the motion about (along) z, or −z when flipped.
            axis: if j.flip { -Vector3::z() } else { Vector3::z() },
            after,
            lower,
            upper,
            velocity: j.velocity,
            effort: j.effort,
            mimic: None,
        });
        prev = link;
    }
    if t.tool.is_some() || t.tool_frame.is_some() {
        let tool_name = t.tool_frame.clone().unwrap_or_else(|| "tool".into());
        links.push(LinkSpec {
            name: tool_name.clone(),
            mass: 0.0,
            com: Vector3::zeros(),
        });
        // A name for the tool's fixed joint that no row uses.
        let mut name = format!("{tool_name}_fixed");
        while joints.iter().any(|j| j.name == name) {
            name.push('_');
        }
        joints.push(JointSpec {
            name,
            kind: JointSpecKind::Fixed,
            parent: prev,
            child: tool_name,
            origin: tool,
            axis: Vector3::z(),
            after: Pose::IDENTITY,
            lower: 0.0,
            upper: 0.0,
            velocity: None,
            effort: None,
            mimic: None,
        });
    }
    build_model(&t.name, links, joints).map_err(|e| match e {
        Error::InvalidModel { message } => dh_err(message),
        other => other,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(extra: &str) -> String {
        format!(
            r#"{{"name": "r", "convention": "standard", "joints": [
                {{"type": "revolute", "a": 1.0, "alpha": 0.0, "d": 0.0, "lower": -1, "upper": 1 {extra}}}]}}"#
        )
    }

    /// A flipped joint at q is the unflipped one at −q, revolute and prismatic, in
    /// both conventions (its limits stay in q). (Its Jacobian column's sign: the RTB
    /// Jaco and Mico of tests/integration/dh_vs_rtb.rs.)
    #[test]
    fn a_flipped_joint_moves_the_other_way() {
        for convention in ["standard", "modified"] {
            let t = |flip: bool| {
                format!(
                    r#"{{"name": "r", "convention": "{convention}", "tool": [[1,0,0,0.1],[0,1,0,0],[0,0,1,0.05],[0,0,0,1]], "joints": [
                    {{"type": "revolute", "a": 0.3, "alpha": 0.7, "d": 0.2, "offset": 0.4, "flip": {flip}, "lower": -1, "upper": 2}},
                    {{"type": "prismatic", "a": 0.1, "alpha": -0.5, "theta": 0.3, "offset": 0.1, "flip": {flip}, "lower": -0.5, "upper": 0.2}},
                    {{"type": "revolute", "a": 0.2, "alpha": 1.1, "d": -0.1}}]}}"#
                )
            };
            let (flipped, plain) = (
                parse_dh_json(&t(true)).expect("dh"),
                parse_dh_json(&t(false)).expect("dh"),
            );
            assert_eq!(
                (flipped.actuated[0].lower, flipped.actuated[0].upper),
                (-1.0, 2.0)
            );
            let tool = flipped.frame_id("tool").expect("tool");
            for q in [[0.37, -0.21, 0.9], [-0.8, 0.15, -2.0], [1.9, -0.4, 0.3]] {
                let a = flipped.reference_pose(&q, tool);
                let b = plain.reference_pose(&[-q[0], -q[1], q[2]], tool);
                assert!(
                    (a.rot - b.rot).norm() < 1e-15 && (a.pos - b.pos).norm() < 1e-15,
                    "{convention} {q:?}"
                );
                // and the flip matters
                let c = plain.reference_pose(&q, tool);
                assert!((a.pos - c.pos).norm() > 1e-3, "{convention} {q:?}");
            }
        }
    }

    /// A tool (and base) given as `[x, y, z, w, qx, qy, qz]` is the same transform as
    /// its 4×4 matrix; a quaternion far from unit norm is refused.
    #[test]
    fn transforms_as_xyzquat() {
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let t = |base: &str, tool: &str| {
            format!(
                r#"{{"name": "r", "convention": "standard", "base": {base}, "tool": {tool}, "joints": [
                {{"type": "revolute", "a": 0.3, "alpha": 0.7, "d": 0.2}}]}}"#
            )
        };
        // a quarter turn about z at (0.1, 0.2, 0.3); a half turn about x at (0, 0, 0.05)
        let matrices = t(
            "[[0,-1,0,0.1],[1,0,0,0.2],[0,0,1,0.3],[0,0,0,1]]",
            "[[1,0,0,0],[0,-1,0,0],[0,0,-1,0.05],[0,0,0,1]]",
        );
        let quats = t(
            &format!("[0.1, 0.2, 0.3, {h}, 0, 0, {h}]"),
            "[0, 0, 0.05, 0, 1, 0, 0]",
        );
        let (a, b) = (
            parse_dh_json(&matrices).expect("matrices"),
            parse_dh_json(&quats).expect("quaternions"),
        );
        let tool = a.frame_id("tool").expect("tool");
        for q in [0.0, 0.7, -2.1] {
            let (pa, pb) = (a.reference_pose(&[q], tool), b.reference_pose(&[q], tool));
            assert!((pa.rot - pb.rot).amax() < 1e-15 && (pa.pos - pb.pos).amax() < 1e-15);
        }
        let e = parse_dh_json(&t("[0, 0, 0, 2, 0, 0, 0]", "[0, 0, 0, 1, 0, 0, 0]"))
            .expect_err("norm 2");
        assert!(
            e.to_string()
                .contains("`base`: the quaternion [w, x, y, z] has norm 2"),
            "{e}"
        );
    }

    #[test]
    fn velocity_and_effort_limits_are_optional_and_positive() {
        let m = parse_dh_json(&table(r#", "velocity": 1.5, "effort": 20"#)).expect("dh");
        assert_eq!(m.actuated[0].velocity_limit, Some(1.5));
        assert_eq!(m.actuated[0].effort_limit, Some(20.0));
        let m = parse_dh_json(&table("")).expect("dh");
        assert_eq!(
            (m.actuated[0].velocity_limit, m.actuated[0].effort_limit),
            (None, None)
        );
        for bad in [r#", "velocity": 0"#, r#", "effort": -2"#] {
            let e = parse_dh_json(&table(bad)).expect_err("refused");
            assert!(e.to_string().contains("must be finite and > 0"), "{e}");
        }
    }
}
