//! Builds a [`RobotModel`] from a URDF-like list of links and joints, validating the
//! tree (one root, no cycles, no dangling links, one parent per link, finite numbers)
//! with errors that name the offending joint or link.

use std::collections::HashMap;

use nalgebra::Vector3;

use super::{Frame, Joint, JointInfo, JointType, LoadOptions, PlacementShape, RobotModel};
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
    /// A free-flyer (URDF `floating`, MJCF `free`): three prismatic joints along the
    /// origin frame's x, y, z then a ball (the axis is ignored).
    Floating,
    /// URDF `planar`: in the plane ⟂ to the axis, two prismatic joints along the x
    /// and y of the joint frame whose z is the axis, then a revolute about that z.
    Planar,
    /// MJCF `ball`: free rotation about the origin (the axis is ignored).
    Ball,
}

impl JointSpecKind {
    /// True for the kinds without limits or axis of their own that expand into
    /// several joints or a ball (floating, planar, ball).
    fn is_multi(self) -> bool {
        matches!(
            self,
            JointSpecKind::Floating | JointSpecKind::Planar | JointSpecKind::Ball
        )
    }
}

/// Name of the free-flyer joint the `floating_base` option adds.
pub(crate) const FLOATING_BASE_JOINT: &str = "root_joint";
/// Name of the fixed root frame the `floating_base` option adds.
pub(crate) const FLOATING_BASE_ROOT: &str = "world";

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
    build_model_with(name, links, joints, &LoadOptions::default())
}

/// [`build_model`] with load options: `floating_base` adds the free-flyer
/// [`FLOATING_BASE_JOINT`] from a new root link [`FLOATING_BASE_ROOT`] to the
/// document's root link before the tree is built (so it comes first in q).
pub(crate) fn build_model_with(
    name: &str,
    mut links: Vec<LinkSpec>,
    mut joints: Vec<JointSpec>,
    options: &LoadOptions,
) -> Result<RobotModel> {
    if options.floating_base {
        add_floating_base(&mut links, &mut joints)?;
    }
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

/// Adds the free-flyer of the `floating_base` option above the one root link; when
/// the document has no single root, adds nothing (the tree's own checks then say
/// what is wrong).
fn add_floating_base(links: &mut Vec<LinkSpec>, joints: &mut Vec<JointSpec>) -> Result<()> {
    let roots: Vec<&LinkSpec> = links
        .iter()
        .filter(|l| !joints.iter().any(|j| j.child == l.name))
        .collect();
    let [root] = roots[..] else {
        return Ok(());
    };
    if links.iter().any(|l| l.name == FLOATING_BASE_ROOT) {
        return Err(Error::model(format!(
            "floating_base: the robot already has a link `{FLOATING_BASE_ROOT}`, the name of the \
             fixed root frame the option adds (remove the option if `{FLOATING_BASE_ROOT}` is \
             meant as the world, or rename the link)"
        )));
    }
    if joints.iter().any(|j| j.name == FLOATING_BASE_JOINT) {
        return Err(Error::model(format!(
            "floating_base: the robot already has a joint `{FLOATING_BASE_JOINT}`, the name of \
             the free-flyer the option adds"
        )));
    }
    let spec = JointSpec {
        name: FLOATING_BASE_JOINT.to_string(),
        kind: JointSpecKind::Floating,
        parent: FLOATING_BASE_ROOT.to_string(),
        child: root.name.clone(),
        origin: Pose::IDENTITY,
        axis: Vector3::z(),
        after: Pose::IDENTITY,
        lower: f64::NEG_INFINITY,
        upper: f64::INFINITY,
        velocity: None,
        effort: None,
        mimic: None,
    };
    links.insert(
        0,
        LinkSpec {
            name: FLOATING_BASE_ROOT.to_string(),
            mass: 0.0,
            com: Vector3::zeros(),
        },
    );
    joints.insert(0, spec);
    Ok(())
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
    if j.kind.is_multi() && j.mimic.is_some() {
        return Err(Error::model(format!(
            "joint `{}` is {} and has a mimic relation: only revolute, continuous and \
             prismatic joints can mimic",
            j.name,
            kind_name(j.kind)
        )));
    }
    if !matches!(
        j.kind,
        JointSpecKind::Fixed | JointSpecKind::Floating | JointSpecKind::Ball
    ) {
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

fn kind_name(k: JointSpecKind) -> &'static str {
    match k {
        JointSpecKind::Fixed => "fixed",
        JointSpecKind::Revolute => "revolute",
        JointSpecKind::Continuous => "continuous",
        JointSpecKind::Prismatic => "prismatic",
        JointSpecKind::Floating => "floating",
        JointSpecKind::Planar => "planar",
        JointSpecKind::Ball => "a ball joint",
    }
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
/// ([`moving_joints`]). Fails when a link is not reached (a cycle off the root).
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
                let first = w.moving.len();
                let joint_from_link = moving_joints(j, pj, &pplace, &mut w.moving, &mut w.actuated);
                let added = w.moving.len() - first;
                w.moving_src.extend(std::iter::repeat_n(ji, added));
                (Some(w.moving.len() - 1), joint_from_link)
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

/// `A_x`: the rotation whose z is the x axis (columns y, z, x): a prismatic joint
/// along x of the frame it is placed in.
fn z_onto_x() -> nalgebra::Matrix3<f64> {
    nalgebra::Matrix3::new(0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0)
}

/// `A_y`: the rotation whose z is the y axis (columns z, x, y).
fn z_onto_y() -> nalgebra::Matrix3<f64> {
    nalgebra::Matrix3::new(0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0)
}

/// The first q and velocity index after the actuated joints so far.
fn next_indices(actuated: &[JointInfo]) -> (usize, usize) {
    actuated.last().map_or((0, 0), |a| {
        (a.q_index + a.jtype.nq(), a.v_index + a.jtype.nv())
    })
}

/// The moving joints of spec `j` (not fixed), attached to moving joint `pj` (`None`:
/// the base) at `pplace`, appended to `moving` (each attached to the one before) and,
/// unless they mimic another, to `actuated`. Returns the child link's
/// `joint_from_link` (the child is attached to the last joint appended).
///
/// Revolute, continuous, prismatic: one joint, its axis turned onto z. Floating: the
/// prismatic joints `<name>/x`, `/y`, `/z` along the origin frame's axes, then the
/// ball `<name>`. Planar: `<name>/x`, `/y` along the x and y of the origin frame
/// turned so that z is the axis, then the continuous `<name>/theta` about that z.
/// Ball: one ball `<name>` at the origin.
fn moving_joints(
    j: &JointSpec,
    pj: Option<usize>,
    pplace: &Pose,
    moving: &mut Vec<Joint>,
    actuated: &mut Vec<JointInfo>,
) -> Pose {
    let rot = |m: nalgebra::Matrix3<f64>| Pose::new(m, Vector3::zeros());
    let at_origin = pplace.mul(&j.origin);
    // (name, type, placement relative to the previous one, lower, upper, rates)
    let parts: Vec<(String, JointType, Pose, f64, f64, bool)> = match j.kind {
        JointSpecKind::Floating => {
            let (ax, ay) = (z_onto_x(), z_onto_y());
            vec![
                part(&j.name, "/x", JointType::Prismatic, at_origin.mul(&rot(ax))),
                part(
                    &j.name,
                    "/y",
                    JointType::Prismatic,
                    rot(ax.transpose() * ay),
                ),
                part(&j.name, "/z", JointType::Prismatic, rot(ay.transpose())),
                part(&j.name, "", JointType::Ball, Pose::IDENTITY),
            ]
        }
        JointSpecKind::Planar => {
            let align = rotation_aligning_z_to(&j.axis.normalize());
            let (ax, ay) = (z_onto_x(), z_onto_y());
            let frame = at_origin.mul(&rot(align));
            vec![
                part(&j.name, "/x", JointType::Prismatic, frame.mul(&rot(ax))),
                part(
                    &j.name,
                    "/y",
                    JointType::Prismatic,
                    rot(ax.transpose() * ay),
                ),
                part(
                    &j.name,
                    "/theta",
                    JointType::Continuous,
                    rot(ay.transpose()),
                ),
            ]
        }
        JointSpecKind::Ball => vec![part(&j.name, "", JointType::Ball, at_origin)],
        _ => {
            let align = rotation_aligning_z_to(&j.axis.normalize());
            let jtype = match j.kind {
                JointSpecKind::Revolute => JointType::Revolute,
                JointSpecKind::Continuous => JointType::Continuous,
                _ => JointType::Prismatic,
            };
            let (lower, upper) = match jtype {
                JointType::Continuous => (f64::NEG_INFINITY, f64::INFINITY),
                _ => (j.lower, j.upper),
            };
            vec![(
                j.name.clone(),
                jtype,
                at_origin.mul(&rot(align)),
                lower,
                upper,
                true,
            )]
        }
    };
    let mimic = j.mimic.is_some();
    let mut parent = pj;
    for (name, jtype, placement, lower, upper, rates) in parts {
        let (q_index, v_index) = if mimic {
            (usize::MAX, usize::MAX) // resolved by resolve_mimics
        } else {
            let (q_index, v_index) = next_indices(actuated);
            actuated.push(JointInfo {
                name: name.clone(),
                jtype,
                q_index,
                v_index,
                lower,
                upper,
                velocity_limit: if rates { j.velocity } else { None },
                effort_limit: if rates { j.effort } else { None },
            });
            (q_index, v_index)
        };
        moving.push(Joint {
            name,
            jtype,
            parent,
            shape: PlacementShape::of(&placement),
            placement,
            q_index,
            v_index,
            multiplier: 1.0,
            offset: 0.0,
            mimic,
            mass: 0.0,
            first_moment: Vector3::zeros(),
        });
        parent = Some(moving.len() - 1);
    }
    match j.kind {
        JointSpecKind::Floating | JointSpecKind::Ball => j.after,
        _ => {
            let align = rotation_aligning_z_to(&j.axis.normalize());
            Pose::new(align.transpose(), Vector3::zeros()).mul(&j.after)
        }
    }
}

/// One part of an expanded joint: unlimited, without velocity or effort limits.
fn part(
    name: &str,
    suffix: &str,
    jtype: JointType,
    placement: Pose,
) -> (String, JointType, Pose, f64, f64, bool) {
    (
        format!("{name}{suffix}"),
        jtype,
        placement,
        f64::NEG_INFINITY,
        f64::INFINITY,
        false,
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
            if moving[master].jtype == JointType::Ball {
                return Err(Error::model(format!(
                    "joint `{}` mimics `{}`, a ball or floating joint: only revolute, \
                     continuous and prismatic joints can be mimicked",
                    moving[cur].name, spec.joint
                )));
            }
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
        let (q_index, v_index) = (moving[cur].q_index, moving[cur].v_index);
        let j = &mut moving[k];
        j.q_index = q_index;
        j.v_index = v_index;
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
