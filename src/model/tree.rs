//! Builds a [`RobotModel`] from a URDF-like list of links and joints, validating the
//! tree (one root, no cycles, no dangling links, one parent per link, finite numbers)
//! with errors that name the offending joint or link.

use std::collections::HashMap;

use nalgebra::Vector3;

use super::{Frame, Joint, JointInfo, JointType, PlacementShape, RobotModel};
use crate::error::{Error, Result};
use crate::math::{Pose, rotation_aligning_z_to};

/// A link: a named frame with an optional point mass at its centre of mass.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct LinkSpec {
    /// Link (frame) name.
    pub name: String,
    /// Mass in kg (0 when the link has no inertial).
    pub mass: f64,
    /// Centre of mass in the link frame (m).
    pub com: Vector3<f64>,
}

/// Joint kinds accepted by the builder.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum JointSpecKind {
    /// Folded into a constant placement.
    Fixed,
    /// Rotation with limits.
    Revolute,
    /// Rotation without limits.
    Continuous,
    /// Translation with limits.
    Prismatic,
}

/// `value = multiplier * value(joint) + offset`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct MimicSpec {
    /// Name of the master joint.
    pub joint: String,
    /// Multiplier.
    pub multiplier: f64,
    /// Offset (rad or m).
    pub offset: f64,
}

/// A joint between two links: `parent_from_child = origin · motion(value) · after`,
/// where `motion` rotates about / slides along `axis` (given in the origin frame).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct JointSpec {
    /// Joint name.
    pub name: String,
    /// Joint kind.
    pub kind: JointSpecKind,
    /// Parent link name.
    pub parent: String,
    /// Child link name.
    pub child: String,
    /// `parent_from_joint` before the motion.
    pub origin: Pose,
    /// Motion axis in the joint frame (normalised by the builder; must be non-zero).
    pub axis: Vector3<f64>,
    /// Constant transform after the motion (identity for URDF).
    pub after: Pose,
    /// Lower limit (ignored for fixed and continuous joints; −∞ with an upper +∞ for
    /// an unlimited prismatic joint).
    pub lower: f64,
    /// Upper limit (ignored for fixed and continuous joints).
    pub upper: f64,
    /// Velocity limit (rad/s or m/s) when the model gives one (> 0).
    pub velocity: Option<f64>,
    /// Effort limit (N·m or N) when the model gives one (> 0).
    pub effort: Option<f64>,
    /// Mimic relation, if any.
    pub mimic: Option<MimicSpec>,
}

fn check_pose(what: &str, p: &Pose) -> Result<()> {
    if p.rot.iter().chain(p.pos.iter()).all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(Error::model(format!("{what} has a non-finite number")))
    }
}

/// Builds and validates a model. `links` and `joints` are in document order; that
/// order decides the q order (depth-first from the root, children in document order).
///
/// The steps, each failing with its own error: the links ([`index_links`]), the
/// joints between them ([`connect`]), the one root ([`find_root`]), the depth-first
/// walk that places the frames and numbers the moving joints ([`walk`]), the mimic
/// chains ([`resolve_mimics`]) and the masses ([`attach_masses`]).
pub(crate) fn build_model(
    name: &str,
    links: Vec<LinkSpec>,
    joints: Vec<JointSpec>,
) -> Result<RobotModel> {
    if name.trim().is_empty() {
        return Err(Error::model("the robot has no name"));
    }
    if links.is_empty() {
        return Err(Error::model("the robot has no links"));
    }
    let link_index = index_links(&links)?;
    let edges = connect(&links, &joints, &link_index)?;
    let root = find_root(&links, &joints, &link_index, &edges.parent_joint_of)?;
    let Walk {
        attach,
        link_order,
        mut moving,
        moving_src,
        actuated,
    } = walk(&links, &joints, &link_index, &edges.children, root)?;
    if actuated.is_empty() {
        return Err(Error::model("the robot has no actuated joints"));
    }
    resolve_mimics(&joints, &mut moving, &moving_src)?;
    let total_mass = attach_masses(&links, &attach, &mut moving);

    let frames: Vec<Frame> = link_order
        .iter()
        .map(|&l| {
            let (parent, placement) = attach[l].unwrap_or((None, Pose::IDENTITY));
            Frame {
                name: links[l].name.clone(),
                parent,
                shape: PlacementShape::of(&placement),
                placement,
            }
        })
        .collect();
    let tips: Vec<usize> = link_order
        .iter()
        .enumerate()
        .filter(|(_, l)| edges.children[**l].is_empty())
        .map(|(f, _)| f)
        .collect();
    let mut model =
        RobotModel::new_internal(name.to_string(), moving, actuated, frames, tips, total_mass)?;
    model.fixed_joints = joints
        .iter()
        .filter(|j| j.kind == JointSpecKind::Fixed)
        .map(|j| j.name.clone())
        .collect();
    Ok(model)
}

/// The links by name, each checked (a name, unique, a finite mass ≥ 0, a finite
/// centre of mass).
fn index_links(links: &[LinkSpec]) -> Result<HashMap<&str, usize>> {
    let mut link_index = HashMap::with_capacity(links.len());
    for (i, l) in links.iter().enumerate() {
        if l.name.is_empty() {
            return Err(Error::model(format!("link #{i} has an empty name")));
        }
        if link_index.insert(l.name.as_str(), i).is_some() {
            return Err(Error::model(format!("duplicate link `{}`", l.name)));
        }
        if !(l.mass.is_finite() && l.mass >= 0.0) {
            return Err(Error::model(format!(
                "link `{}` has an invalid mass {} (must be finite and >= 0)",
                l.name, l.mass
            )));
        }
        if !l.com.iter().all(|v| v.is_finite()) {
            return Err(Error::model(format!(
                "link `{}` has a non-finite centre of mass",
                l.name
            )));
        }
    }
    Ok(link_index)
}

/// The joints as edges between links (by index).
struct Edges {
    /// The joint whose child each link is, if any.
    parent_joint_of: Vec<Option<usize>>,
    /// The joints whose parent each link is, in document order.
    children: Vec<Vec<usize>>,
}

/// Checks every joint in document order (a unique name, existing and distinct links,
/// one parent per link, then its numbers: [`check_joint_numbers`]) and links it into
/// the tree.
fn connect(
    links: &[LinkSpec],
    joints: &[JointSpec],
    link_index: &HashMap<&str, usize>,
) -> Result<Edges> {
    let mut joint_index = HashMap::with_capacity(joints.len());
    let mut parent_joint_of: Vec<Option<usize>> = vec![None; links.len()];
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); links.len()];
    for (ji, j) in joints.iter().enumerate() {
        if j.name.is_empty() {
            return Err(Error::model(format!("joint #{ji} has an empty name")));
        }
        if joint_index.insert(j.name.as_str(), ji).is_some() {
            return Err(Error::model(format!("duplicate joint `{}`", j.name)));
        }
        let p = *link_index.get(j.parent.as_str()).ok_or_else(|| {
            Error::model(format!(
                "joint `{}` has parent link `{}`, which does not exist",
                j.name, j.parent
            ))
        })?;
        let c = *link_index.get(j.child.as_str()).ok_or_else(|| {
            Error::model(format!(
                "joint `{}` has child link `{}`, which does not exist",
                j.name, j.child
            ))
        })?;
        if p == c {
            return Err(Error::model(format!(
                "joint `{}` connects link `{}` to itself (a cycle)",
                j.name, j.parent
            )));
        }
        if let Some(other) = parent_joint_of[c] {
            return Err(Error::model(format!(
                "link `{}` has two parents: joints `{}` and `{}`",
                j.child, joints[other].name, j.name
            )));
        }
        parent_joint_of[c] = Some(ji);
        children[p].push(ji);
        check_joint_numbers(j)?;
    }
    Ok(Edges {
        parent_joint_of,
        children,
    })
}

/// A joint's numbers: finite placements; a finite, non-zero axis (moving joints);
/// finite, ordered limits (revolute and prismatic joints); a finite mimic relation.
fn check_joint_numbers(j: &JointSpec) -> Result<()> {
    check_pose(&format!("joint `{}` origin", j.name), &j.origin)?;
    check_pose(&format!("joint `{}` transform", j.name), &j.after)?;
    if j.kind != JointSpecKind::Fixed {
        if !j.axis.iter().all(|v| v.is_finite()) {
            return Err(Error::model(format!(
                "joint `{}` has a non-finite axis",
                j.name
            )));
        }
        if j.axis.norm() < 1e-12 {
            return Err(Error::model(format!("joint `{}` has a zero axis", j.name)));
        }
    }
    // An unlimited prismatic joint (MJCF `slide` without a range) has (−∞, +∞).
    let unlimited = j.kind == JointSpecKind::Prismatic
        && j.lower == f64::NEG_INFINITY
        && j.upper == f64::INFINITY;
    if matches!(j.kind, JointSpecKind::Revolute | JointSpecKind::Prismatic) && !unlimited {
        if !(j.lower.is_finite() && j.upper.is_finite()) {
            return Err(Error::model(format!(
                "joint `{}` has non-finite limits [{}, {}]",
                j.name, j.lower, j.upper
            )));
        }
        if j.lower > j.upper {
            return Err(Error::model(format!(
                "joint `{}` has lower limit {} > upper limit {}",
                j.name, j.lower, j.upper
            )));
        }
    }
    if let Some(m) = &j.mimic
        && !(m.multiplier.is_finite() && m.offset.is_finite())
    {
        return Err(Error::model(format!(
            "joint `{}` has a non-finite mimic multiplier or offset",
            j.name
        )));
    }
    Ok(())
}

/// The one link without a parent joint; an error naming the cycle when there is
/// none, or the roots when there are several.
fn find_root(
    links: &[LinkSpec],
    joints: &[JointSpec],
    link_index: &HashMap<&str, usize>,
    parent_joint_of: &[Option<usize>],
) -> Result<usize> {
    let roots: Vec<usize> = (0..links.len())
        .filter(|&l| parent_joint_of[l].is_none())
        .collect();
    match roots.as_slice() {
        [r] => Ok(*r),
        [] => {
            // Every link has a parent: follow parents from link 0 until one repeats.
            let mut seen = vec![false; links.len()];
            let mut l = 0;
            while !seen[l] {
                seen[l] = true;
                l = link_index[joints[parent_joint_of[l].unwrap_or(0)].parent.as_str()];
            }
            let start = l;
            let mut cycle = vec![links[start].name.as_str()];
            loop {
                l = link_index[joints[parent_joint_of[l].unwrap_or(0)].parent.as_str()];
                if l == start {
                    break;
                }
                cycle.push(links[l].name.as_str());
            }
            Err(Error::model(format!(
                "no root link: every link has a parent joint; the links {} form a cycle",
                cycle.join(" <- ")
            )))
        }
        many => {
            let names: Vec<&str> = many.iter().map(|&l| links[l].name.as_str()).collect();
            Err(Error::model(format!(
                "several root links (links without a parent joint): {}",
                names.join(", ")
            )))
        }
    }
}

/// What the depth-first walk from the root produces.
struct Walk {
    /// attach[link] = (moving joint index, joint_from_link).
    attach: Vec<Option<(Option<usize>, Pose)>>,
    /// The links in the order visited (the frames' order).
    link_order: Vec<usize>,
    /// The moving joints in depth-first order, mimic ones not yet resolved.
    moving: Vec<Joint>,
    /// The spec index of each moving joint.
    moving_src: Vec<usize>,
    /// The actuated joints in q order.
    actuated: Vec<JointInfo>,
}

/// Depth-first walk from the root; children in document order. Fixed joints fold
/// into the placement of their child link; every other joint becomes a moving joint
/// ([`moving_joint`]). Fails when a link is not reached (a cycle off the root).
fn walk(
    links: &[LinkSpec],
    joints: &[JointSpec],
    link_index: &HashMap<&str, usize>,
    children: &[Vec<usize>],
    root: usize,
) -> Result<Walk> {
    let mut w = Walk {
        attach: vec![None; links.len()],
        link_order: Vec::with_capacity(links.len()),
        moving: Vec::new(),
        moving_src: Vec::new(),
        actuated: Vec::new(),
    };
    w.attach[root] = Some((None, Pose::IDENTITY));
    let mut stack: Vec<(usize, Option<usize>)> = vec![(root, None)];
    while let Some((l, via)) = stack.pop() {
        w.link_order.push(l);
        if let Some(ji) = via {
            let j = &joints[ji];
            let (pj, pplace) = w.attach[link_index[j.parent.as_str()]]
                .ok_or_else(|| Error::model("internal: parent link visited after child"))?;
            let child_attach = if j.kind == JointSpecKind::Fixed {
                (pj, pplace.mul(&j.origin).mul(&j.after))
            } else {
                let k = w.moving.len();
                let (joint, joint_from_link) = moving_joint(j, pj, &pplace, &mut w.actuated);
                w.moving.push(joint);
                w.moving_src.push(ji);
                (Some(k), joint_from_link)
            };
            w.attach[l] = Some(child_attach);
        }
        // Push children in reverse so that the first child in document order is
        // visited first (pre-order depth-first walk).
        for &ji in children[l].iter().rev() {
            stack.push((link_index[joints[ji].child.as_str()], Some(ji)));
        }
    }
    if w.link_order.len() != links.len() {
        let unreached: Vec<&str> = (0..links.len())
            .filter(|&l| w.attach[l].is_none())
            .map(|l| links[l].name.as_str())
            .collect();
        return Err(Error::model(format!(
            "links not connected to the root `{}` (a cycle): {}",
            links[root].name,
            unreached.join(", ")
        )));
    }
    Ok(w)
}

/// The moving joint of spec `j` (not fixed), attached to moving joint `pj` (`None`:
/// the base) at `pplace`, with its axis turned onto z; appends it to `actuated`
/// unless it mimics another. Returns the joint and the child link's
/// `joint_from_link`.
fn moving_joint(
    j: &JointSpec,
    pj: Option<usize>,
    pplace: &Pose,
    actuated: &mut Vec<JointInfo>,
) -> (Joint, Pose) {
    let axis = j.axis.normalize();
    let align = rotation_aligning_z_to(&axis);
    let placement = pplace
        .mul(&j.origin)
        .mul(&Pose::new(align, Vector3::zeros()));
    let jtype = match j.kind {
        JointSpecKind::Revolute => JointType::Revolute,
        JointSpecKind::Continuous => JointType::Continuous,
        _ => JointType::Prismatic,
    };
    let mimic = j.mimic.is_some();
    let q_index = if mimic {
        usize::MAX // resolved by resolve_mimics
    } else {
        let (lower, upper) = match jtype {
            JointType::Continuous => (f64::NEG_INFINITY, f64::INFINITY),
            _ => (j.lower, j.upper),
        };
        actuated.push(JointInfo {
            name: j.name.clone(),
            jtype,
            lower,
            upper,
            velocity_limit: j.velocity,
            effort_limit: j.effort,
        });
        actuated.len() - 1
    };
    let joint = Joint {
        name: j.name.clone(),
        jtype,
        parent: pj,
        shape: PlacementShape::of(&placement),
        placement,
        q_index,
        multiplier: 1.0,
        offset: 0.0,
        mimic,
        mass: 0.0,
        first_moment: Vector3::zeros(),
    };
    (
        joint,
        Pose::new(align.transpose(), Vector3::zeros()).mul(&j.after),
    )
}

/// Resolves mimic joints (transitively) onto actuated masters: each gets its
/// master's q index and the composed multiplier and offset.
fn resolve_mimics(joints: &[JointSpec], moving: &mut [Joint], moving_src: &[usize]) -> Result<()> {
    let moving_by_name: HashMap<String, usize> = moving
        .iter()
        .enumerate()
        .map(|(i, j)| (j.name.clone(), i))
        .collect();
    for k in 0..moving.len() {
        if !moving[k].mimic {
            continue;
        }
        let (mut mult, mut off) = (1.0, 0.0);
        let mut cur = k;
        let mut steps = 0;
        while moving[cur].mimic {
            let spec = joints[moving_src[cur]]
                .mimic
                .as_ref()
                .ok_or_else(|| Error::model("internal: mimic without spec"))?;
            let master = *moving_by_name.get(&spec.joint).ok_or_else(|| {
                Error::model(format!(
                    "joint `{}` mimics `{}`, which is not a moving joint of the robot",
                    moving[cur].name, spec.joint
                ))
            })?;
            // value(cur) = m * value(master) + o
            off += mult * spec.offset;
            mult *= spec.multiplier;
            cur = master;
            steps += 1;
            if steps > moving.len() {
                return Err(Error::model(format!(
                    "mimic joints form a cycle through `{}`",
                    moving[k].name
                )));
            }
        }
        if !(crate::error::acceptable(mult) && crate::error::acceptable(off)) {
            return Err(Error::model(format!(
                "joint `{}`: its mimic chain composes to multiplier {mult:e}, offset {off:e}, beyond 1e9",
                moving[k].name
            )));
        }
        let q_index = moving[cur].q_index;
        let j = &mut moving[k];
        j.q_index = q_index;
        j.multiplier = mult;
        j.offset = off;
    }
    Ok(())
}

/// Adds the links' masses onto the moving joints they are attached to; returns the
/// total mass (links on the base count in it too).
fn attach_masses(
    links: &[LinkSpec],
    attach: &[Option<(Option<usize>, Pose)>],
    moving: &mut [Joint],
) -> f64 {
    let mut total_mass = 0.0;
    for (l, spec) in links.iter().enumerate() {
        total_mass += spec.mass;
        if spec.mass == 0.0 {
            continue;
        }
        if let Some((Some(j), place)) = attach[l] {
            moving[j].mass += spec.mass;
            moving[j].first_moment += place.transform_point(&spec.com) * spec.mass;
        }
    }
    total_mass
}
