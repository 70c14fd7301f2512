//! SRDF (MoveIt's semantic robot description) beside a URDF: planning groups, named
//! states (`group_state`) and passive joints, checked against the model.
//!
//! Read with `roxmltree` like the URDF (no DTD, nothing opened). A group lists joints
//! (`<joint name>`), links (`<link name>`: the joint that moves the link), chains
//! (`<chain base_link tip_link>`: the moving joints from the base link to the tip) and
//! other groups (`<group name>`, nested, no cycles); only actuated joints count (fixed
//! and mimic joints named in a group are skipped, as MoveIt's joint-model groups keep
//! only the variables they move). A group's tip is its chain's `tip_link`, else an
//! `end_effector`'s `parent_link` for the group, else none. A `group_state` gives values
//! for (some of) its group's joints; the state's configuration is the model's `middle`
//! state with those values. Collisions, virtual joints and end-effector groups beyond
//! the tip are ignored. Virtual joints (`<virtual_joint>`: how a mobile base attaches
//! to the world) may be named in groups and states; they are not joints of the model
//! and are skipped.

use roxmltree::{Document, Node, ParsingOptions};

use super::RobotModel;
use crate::error::{Error, Result};

/// A planning group.
#[derive(Debug, Clone, PartialEq)]
pub struct Group {
    /// Group name.
    pub name: String,
    /// Its actuated joints, in q order.
    pub joints: Vec<String>,
    /// The frame its chain (or end effector) ends at, if any.
    pub tip: Option<String>,
}

/// A named configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    /// State name (unique over the SRDF; a name given for two groups keeps the first).
    pub name: String,
    /// The group it was given for.
    pub group: String,
    /// n values in q order: the given ones, the middle of the limits elsewhere.
    pub q: Vec<f64>,
}

/// What an SRDF adds to a model.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Semantic {
    /// Planning groups, in document order.
    pub groups: Vec<Group>,
    /// Named states, in document order.
    pub states: Vec<State>,
    /// Joints the SRDF calls passive (not actuated by a motor).
    pub passive: Vec<String>,
}

fn err(message: impl Into<String>) -> Error {
    Error::InvalidSrdf {
        message: message.into(),
    }
}

fn attr<'a>(node: Node<'a, '_>, name: &str, what: &str) -> Result<&'a str> {
    node.attribute(name)
        .ok_or_else(|| err(format!("{what} has no `{name}` attribute")))
}

/// The SRDF `text` of `model` (the robot names must match); an element naming a joint
/// or link the model lacks is refused.
pub fn parse_srdf(text: &str, model: &RobotModel) -> Result<Semantic> {
    parse_srdf_with(text, model, false).map(|(s, _)| s)
}

/// [`parse_srdf`]; with `lenient`, what names something the model or the SRDF lacks —
/// a group's joint, link, chain or nested group, a state's joint value, a state's
/// group (or its missing `group` attribute) — is skipped instead, each with a warning
/// (as Pinocchio loads an SRDF written for a fuller model). Malformed XML, numbers and
/// elements, a robot-name mismatch and cyclic groups stay errors.
pub fn parse_srdf_with(
    text: &str,
    model: &RobotModel,
    lenient: bool,
) -> Result<(Semantic, Vec<String>)> {
    let doc = Document::parse_with_options(
        text,
        ParsingOptions {
            allow_dtd: false,
            ..ParsingOptions::default()
        },
    )
    .map_err(|e| err(format!("not well-formed XML: {e}")))?;
    let robot = doc.root_element();
    if robot.tag_name().name() != "robot" {
        return Err(err(format!(
            "the root element is <{}>, expected <robot>",
            robot.tag_name().name()
        )));
    }
    let name = attr(robot, "name", "<robot>")?;
    if name != model.name {
        return Err(err(format!(
            "it describes robot `{name}`, but the model is `{}`",
            model.name
        )));
    }
    let elements = |tag: &'static str| {
        robot
            .children()
            .filter(move |n| n.is_element() && n.tag_name().name() == tag)
    };
    // Virtual joints (the floating or planar joint that attaches a mobile robot to the
    // world) are not joints of the model: groups and states may name them; skipped.
    let mut virtual_joints = Vec::new();
    for v in elements("virtual_joint") {
        virtual_joints.push(attr(v, "name", "a <virtual_joint>")?.to_string());
    }
    let known = Known {
        model,
        virtual_joints: &virtual_joints,
        lenient,
        warnings: std::cell::RefCell::new(Vec::new()),
    };
    let groups_xml: Vec<Node> = elements("group").collect();
    let mut group_names = Vec::new();
    for g in &groups_xml {
        let n = attr(*g, "name", "a <group>")?;
        if group_names.contains(&n) {
            return Err(err(format!("group `{n}` is defined twice")));
        }
        group_names.push(n);
    }
    // End effectors give a group's tip when it has no chain.
    let mut ee_tip: Vec<(&str, &str)> = Vec::new();
    for e in elements("end_effector") {
        let what = "an <end_effector>";
        ee_tip.push((attr(e, "group", what)?, attr(e, "parent_link", what)?));
    }
    let mut groups = Vec::with_capacity(groups_xml.len());
    for i in 0..groups_xml.len() {
        let mut seen = vec![false; model.dof()];
        let mut tip = None;
        collect(
            &known,
            &groups_xml,
            &group_names,
            i,
            &mut seen,
            &mut tip,
            &mut Vec::new(),
        )?;
        let tip = tip.or_else(|| {
            ee_tip
                .iter()
                .find(|(grp, _)| *grp == group_names[i])
                .map(|(_, l)| (*l).to_string())
        });
        groups.push(Group {
            name: group_names[i].to_string(),
            joints: model
                .actuated
                .iter()
                .zip(&seen)
                .filter(|(_, s)| **s)
                .map(|(j, _)| j.name.clone())
                .collect(),
            tip,
        });
    }
    let mut states: Vec<State> = Vec::new();
    let names = model.joint_names();
    for s in elements("group_state") {
        let sname = attr(s, "name", "a <group_state>")?;
        let what = format!("group_state `{sname}`");
        // Lenient: a state without a group, or of an undefined one, is kept (its joint
        // values are what it gives).
        let group = match s.attribute("group") {
            Some(g) => g,
            None if lenient => {
                known.unknown(format!("{what} has no `group` attribute"))?;
                ""
            }
            None => attr(s, "group", &what)?,
        };
        if !group.is_empty() && !group_names.contains(&group) {
            known.unknown(format!(
                "{what} names group `{group}`, which is not defined"
            ))?;
        }
        if states.iter().any(|x| x.name == sname) {
            continue;
        }
        let mut q = model.middle_q();
        for j in s
            .children()
            .filter(|n| n.is_element() && n.tag_name().name() == "joint")
        {
            let jn = attr(j, "name", &format!("a <joint> of {what}"))?;
            let text = attr(j, "value", &format!("joint `{jn}` of {what}"))?;
            let mut vals = text.split_ascii_whitespace();
            let v: f64 = vals
                .next()
                .and_then(|t| t.parse().ok())
                .filter(|v: &f64| crate::error::acceptable(*v))
                .ok_or_else(|| {
                    err(format!(
                        "joint `{jn}` of {what}: `{text}` is not a finite number"
                    ))
                })?;
            match names.iter().position(|x| x == jn) {
                // A ball's (a floating base's rotation) value is a quaternion, which a
                // group_state's one number cannot give.
                Some(i) if model.actuated[i].jtype == super::JointType::Ball => {
                    known.unknown(format!(
                        "joint `{jn}` of {what} is a ball joint (a quaternion in q): a \
                         group_state value cannot set it"
                    ))?
                }
                Some(i) => q[model.actuated[i].q_index] = v,
                // A fixed, mimic or virtual joint: not a variable of q.
                None if known.joint(jn) => {}
                None => known.unknown(format!(
                    "joint `{jn}` of {what} is not a joint of the robot{}",
                    crate::error::did_you_mean(&crate::error::nearest(
                        jn,
                        names.iter().map(String::as_str)
                    ))
                ))?,
            }
        }
        states.push(State {
            name: sname.to_string(),
            group: group.to_string(),
            q,
        });
    }
    let mut passive = Vec::new();
    for p in elements("passive_joint") {
        passive.push(attr(p, "name", "a <passive_joint>")?.to_string());
    }
    Ok((
        Semantic {
            groups,
            states,
            passive,
        },
        known.warnings.into_inner(),
    ))
}

/// The joints an SRDF may name: the model's (moving or fixed) and its own virtual
/// joints.
struct Known<'a> {
    model: &'a RobotModel,
    virtual_joints: &'a [String],
    /// Skip what names a missing joint or link (with a warning) instead of refusing.
    lenient: bool,
    warnings: std::cell::RefCell<Vec<String>>,
}

impl Known<'_> {
    /// An element naming what the model lacks: an error, or (lenient) a warning and
    /// `Ok` (the caller skips the element).
    fn unknown(&self, message: String) -> Result<()> {
        if !self.lenient {
            return Err(err(message));
        }
        self.warnings
            .borrow_mut()
            .push(format!("{message}: skipped"));
        Ok(())
    }

    fn joint(&self, name: &str) -> bool {
        self.model.joints.iter().any(|m| m.name == name)
            || self.model.fixed_joints.iter().any(|j| j == name)
            || self.virtual_joints.iter().any(|j| j == name)
    }
}

/// Marks the actuated joints of group `i` (and its nested groups) in `seen`; `tip` is
/// its chain's tip link.
fn collect(
    known: &Known<'_>,
    groups: &[Node],
    names: &[&str],
    i: usize,
    seen: &mut [bool],
    tip: &mut Option<String>,
    path: &mut Vec<usize>,
) -> Result<()> {
    if path.contains(&i) {
        return Err(err(format!(
            "group `{}` contains itself (through {})",
            names[i],
            path.iter()
                .map(|&k| names[k])
                .collect::<Vec<_>>()
                .join(" → ")
        )));
    }
    path.push(i);
    let model = known.model;
    let what = format!("group `{}`", names[i]);
    let actuated = model.joint_names();
    let mark = |seen: &mut [bool], joint: &str| {
        if let Some(k) = actuated.iter().position(|x| x == joint) {
            seen[k] = true;
        }
    };
    for c in groups[i].children().filter(Node::is_element) {
        match c.tag_name().name() {
            "joint" => {
                let j = attr(c, "name", &format!("a <joint> of {what}"))?;
                if !known.joint(j) {
                    known.unknown(format!(
                        "{what} names joint `{j}`, which the robot does not have{}",
                        crate::error::did_you_mean(&crate::error::nearest(
                            j,
                            model.joints.iter().map(|m| m.name.as_str())
                        ))
                    ))?;
                    continue;
                }
                mark(seen, j);
            }
            "link" => {
                let l = attr(c, "name", &format!("a <link> of {what}"))?;
                let Ok(f) = model.frame_id(l) else {
                    known.unknown(format!(
                        "{what} names link `{l}`, which the robot does not have"
                    ))?;
                    continue;
                };
                if let Some(p) = model.frames[f].parent {
                    mark(seen, &model.joints[p].name);
                }
            }
            "chain" => {
                let w = format!("the <chain> of {what}");
                let (base, tip_link) = (attr(c, "base_link", &w)?, attr(c, "tip_link", &w)?);
                let Ok(b) = model.frame_id(base) else {
                    known.unknown(format!(
                        "{w}: base_link `{base}` is not a link of the robot"
                    ))?;
                    continue;
                };
                let Ok(t) = model.frame_id(tip_link) else {
                    known.unknown(format!(
                        "{w}: tip_link `{tip_link}` is not a link of the robot"
                    ))?;
                    continue;
                };
                let stop = model.frames[b].parent;
                let mut on_chain = Vec::new();
                let mut reached = stop.is_none();
                for j in model.support(t) {
                    if Some(j) == stop {
                        reached = true;
                        break;
                    }
                    on_chain.push(j);
                }
                if !reached {
                    return Err(err(format!(
                        "{w}: `{base}` is not between the root and `{tip_link}`"
                    )));
                }
                for j in on_chain {
                    mark(seen, &model.joints[j].name);
                }
                *tip = Some(tip_link.to_string());
            }
            "group" => {
                let g = attr(c, "name", &format!("a <group> of {what}"))?;
                let Some(k) = names.iter().position(|x| *x == g) else {
                    known.unknown(format!("{what} includes group `{g}`, which is not defined"))?;
                    continue;
                };
                let mut inner_tip = None;
                collect(known, groups, names, k, seen, &mut inner_tip, path)?;
            }
            _ => {}
        }
    }
    path.pop();
    Ok(())
}
