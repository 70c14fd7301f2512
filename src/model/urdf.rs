//! URDF → [`RobotModel`].
//!
//! A small reader over `roxmltree` (no DTDs, hence no entity expansion; no external
//! files: meshes, `package://` paths and includes are never opened; xacro is rejected,
//! never run). Every number is parsed and checked here, with errors that name the
//! element, so that NaN/Inf, missing limits, zero axes and unknown joint types never
//! reach the model.

use nalgebra::Vector3;
use roxmltree::{Document, Node, ParsingOptions};

use super::tree::{JointSpec, JointSpecKind, LinkSpec, MimicSpec, build_model_with};
use super::{LoadOptions, RobotModel};
use crate::error::{Error, Result};
use crate::math::Pose;

/// Most XML nodes a URDF may have (a 100-link robot has a few thousand).
const MAX_NODES: u32 = 1_000_000;

fn err(message: impl Into<String>) -> Error {
    Error::InvalidUrdf {
        message: message.into(),
    }
}

fn parse_numbers<const N: usize>(what: &str, text: &str) -> Result<[f64; N]> {
    super::numbers::numbers(what, text).map_err(err)
}

/// Geometry and mass numbers must also stay within [`crate::error::MAX_MAGNITUDE`]
/// ([`super::numbers::bounded`]).
fn bounded<const N: usize>(what: &str, v: [f64; N]) -> Result<[f64; N]> {
    super::numbers::bounded(what, v).map_err(err)
}

fn attr_number(node: Node, attr: &str, what: &str, default: Option<f64>) -> Result<f64> {
    match node.attribute(attr) {
        Some(text) => Ok(parse_numbers::<1>(&format!("{what} `{attr}`"), text)?[0]),
        None => default.ok_or_else(|| err(format!("{what} has no `{attr}` attribute"))),
    }
}

fn child<'a, 'i>(node: Node<'a, 'i>, tag: &str) -> Option<Node<'a, 'i>> {
    node.children()
        .find(|c| c.is_element() && c.tag_name().name() == tag)
}

fn parse_origin(node: Option<Node>, what: &str) -> Result<Pose> {
    let Some(o) = node else {
        return Ok(Pose::IDENTITY);
    };
    let xyz = match o.attribute("xyz") {
        Some(t) => bounded(
            &format!("{what} origin xyz"),
            parse_numbers::<3>(&format!("{what} origin xyz"), t)?,
        )?,
        None => [0.0; 3],
    };
    let rpy = match o.attribute("rpy") {
        Some(t) => parse_numbers::<3>(&format!("{what} origin rpy"), t)?,
        None => [0.0; 3],
    };
    Ok(Pose::from_xyz_rpy(xyz, rpy))
}

fn required_attr<'a>(node: Node<'a, '_>, attr: &str, what: &str) -> Result<&'a str> {
    node.attribute(attr)
        .filter(|s| !s.is_empty())
        .ok_or_else(|| err(format!("{what} has no `{attr}` attribute")))
}

/// Parses a URDF document into a validated model.
///
/// Supported joints: `revolute`, `continuous`, `prismatic`, `fixed`, `mimic`
/// relations on those, `floating` (a free-flyer: q `[x, y, z, qw, qx, qy, qz]` of the
/// child in the joint's origin frame, velocity `[vx, vy, vz, wx, wy, wz]`, linear in
/// the origin frame's axes, angular in the child's; the axis is ignored) and `planar`
/// (q `[x, y, θ]`: along the x and y of the origin frame turned so that its z is the
/// URDF axis — the origin frame's own x and y for the axis `0 0 1` — then a turn
/// about that axis; no limits). Unknown types are rejected with an error naming the
/// joint.
pub fn parse_urdf(text: &str) -> Result<RobotModel> {
    parse_urdf_with(text, &LoadOptions::default())
}

/// [`parse_urdf`] with load options ([`LoadOptions::floating_base`]).
pub fn parse_urdf_with(text: &str, options: &LoadOptions) -> Result<RobotModel> {
    let opts = ParsingOptions {
        allow_dtd: false,
        nodes_limit: MAX_NODES,
        ..ParsingOptions::default()
    };
    let doc = Document::parse_with_options(text, opts).map_err(|e| err(format!("XML: {e}")))?;
    let robot = doc.root_element();
    if robot.tag_name().name() != "robot" {
        return Err(err(format!(
            "the root element is <{}>, expected <robot>",
            robot.tag_name().name()
        )));
    }
    if robot.descendants().any(|n| {
        n.is_element()
            && n.tag_name()
                .namespace()
                .is_some_and(|ns| ns.contains("xacro"))
    }) {
        return Err(err(
            "the document uses xacro; expand it to plain URDF first (kinserve never runs xacro): \
             `xacro robot.urdf.xacro > robot.urdf` (ROS), or `python -m xacro …` after `pip install xacro`",
        ));
    }
    let name = required_attr(robot, "name", "<robot>")?;

    let mut links = Vec::new();
    let mut joints = Vec::new();
    for node in robot.children().filter(|n| n.is_element()) {
        match node.tag_name().name() {
            "link" => links.push(parse_link(node)?),
            "joint" => joints.push(parse_joint(node)?),
            _ => {} // material, transmission, gazebo, ...: not kinematics
        }
    }
    build_model_with(name, links, joints, options)
}

fn parse_link(node: Node) -> Result<LinkSpec> {
    let name = required_attr(node, "name", "<link>")?.to_string();
    let what = format!("link `{name}` inertial");
    let (mass, com) = match child(node, "inertial") {
        None => (0.0, Vector3::zeros()),
        Some(inertial) => {
            let origin = parse_origin(child(inertial, "origin"), &what)?;
            let mass_node =
                child(inertial, "mass").ok_or_else(|| err(format!("{what} has no <mass>")))?;
            let mass = bounded(
                &format!("{what} <mass>"),
                [attr_number(
                    mass_node,
                    "value",
                    &format!("{what} <mass>"),
                    None,
                )?],
            )?[0];
            if mass < 0.0 {
                return Err(err(format!("{what}: negative mass {mass}")));
            }
            if let Some(i) = child(inertial, "inertia") {
                for a in ["ixx", "ixy", "ixz", "iyy", "iyz", "izz"] {
                    attr_number(i, a, &format!("{what} <inertia>"), Some(0.0))?;
                }
            }
            (mass, origin.pos)
        }
    };
    Ok(LinkSpec { name, mass, com })
}

fn parse_joint(node: Node) -> Result<JointSpec> {
    let name = required_attr(node, "name", "<joint>")?.to_string();
    let what = format!("joint `{name}`");
    let jtype = required_attr(node, "type", &what)?;
    let kind = match jtype {
        "revolute" => JointSpecKind::Revolute,
        "continuous" => JointSpecKind::Continuous,
        "prismatic" => JointSpecKind::Prismatic,
        "fixed" => JointSpecKind::Fixed,
        "floating" => JointSpecKind::Floating,
        "planar" => JointSpecKind::Planar,
        other => {
            return Err(Error::UnsupportedJoint {
                joint: name,
                kind: other.to_string(),
            });
        }
    };
    let link_of = |tag: &str| -> Result<String> {
        let n = child(node, tag).ok_or_else(|| err(format!("{what} has no <{tag}>")))?;
        Ok(required_attr(n, "link", &format!("{what} <{tag}>"))?.to_string())
    };
    let parent = link_of("parent")?;
    let child_link = link_of("child")?;
    let origin = parse_origin(child(node, "origin"), &what)?;
    let axis = match child(node, "axis").and_then(|a| a.attribute("xyz")) {
        Some(t) => {
            let a = bounded(
                &format!("{what} axis xyz"),
                parse_numbers::<3>(&format!("{what} axis xyz"), t)?,
            )?;
            Vector3::new(a[0], a[1], a[2])
        }
        None => Vector3::x(),
    };
    let (lower, upper) = match kind {
        JointSpecKind::Revolute | JointSpecKind::Prismatic => {
            let limit = child(node, "limit").ok_or_else(|| {
                err(format!(
                    "{what} ({jtype}) has no <limit> (required by URDF)"
                ))
            })?;
            let w = format!("{what} <limit>");
            (
                attr_number(limit, "lower", &w, Some(0.0))?,
                attr_number(limit, "upper", &w, Some(0.0))?,
            )
        }
        _ => (f64::NEG_INFINITY, f64::INFINITY),
    };
    // Velocity and effort limits: URDF requires them on revolute and prismatic joints,
    // but files often write 0 for "not given"; 0 (or absent, or a negative number) is
    // taken as no limit.
    let rate_limit = |attr: &str| -> Result<Option<f64>> {
        match child(node, "limit") {
            Some(limit) if kind != JointSpecKind::Fixed => {
                let v = attr_number(limit, attr, &format!("{what} <limit>"), Some(0.0))?;
                Ok((v > 0.0).then_some(v))
            }
            _ => Ok(None),
        }
    };
    let (velocity, effort) = (rate_limit("velocity")?, rate_limit("effort")?);
    let mimic = match child(node, "mimic") {
        None => None,
        // urdfdom (and so ROS and Pinocchio) ignore <mimic> on a fixed joint.
        Some(_) if kind == JointSpecKind::Fixed => None,
        Some(m) => {
            let w = format!("{what} <mimic>");
            Some(MimicSpec {
                joint: required_attr(m, "joint", &w)?.to_string(),
                multiplier: bounded(&w, [attr_number(m, "multiplier", &w, Some(1.0))?])?[0],
                offset: bounded(&w, [attr_number(m, "offset", &w, Some(0.0))?])?[0],
            })
        }
    };
    Ok(JointSpec {
        name,
        kind,
        parent,
        child: child_link,
        origin,
        axis,
        after: Pose::IDENTITY,
        lower,
        upper,
        velocity,
        effort,
        mimic,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn arm(limit: &str) -> String {
        format!(
            r#"<robot name="r"><link name="base"/><link name="l1"/><link name="l2"/>
            <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
              <axis xyz="0 0 1"/><limit lower="-1" upper="1" {limit}/></joint>
            <joint name="j2" type="continuous"><parent link="l1"/><child link="l2"/>
              <limit effort="3.5" velocity="2"/></joint></robot>"#
        )
    }

    #[test]
    fn velocity_and_effort_limits_are_read_and_zero_means_none() {
        let m = parse_urdf(&arm(r#"effort="87" velocity="2.175""#)).expect("urdf");
        assert_eq!(m.actuated[0].velocity_limit, Some(2.175));
        assert_eq!(m.actuated[0].effort_limit, Some(87.0));
        assert_eq!(m.actuated[1].velocity_limit, Some(2.0));
        assert_eq!(m.actuated[1].effort_limit, Some(3.5));
        let m = parse_urdf(&arm(r#"effort="0" velocity="0""#)).expect("urdf");
        assert_eq!(
            (m.actuated[0].velocity_limit, m.actuated[0].effort_limit),
            (None, None)
        );
        let m = parse_urdf(&arm("")).expect("urdf");
        assert_eq!(
            (m.actuated[0].velocity_limit, m.actuated[0].effort_limit),
            (None, None)
        );
        let e = parse_urdf(&arm(r#"velocity="fast""#)).expect_err("not a number");
        assert!(e.to_string().contains("velocity"), "{e}");
    }
}
