//! Model validation: a table of malformed, hostile and unsupported URDF documents and
//! DH tables, each of which must be rejected with the right `Error` variant and a
//! message that names the offending joint, link or element — never a panic, never a
//! silently "fixed" model. Then the positive cases of the model description
//! (docs/conventions.md, "Model"): continuous joints, mimic joints, axis normalisation, q
//! order, fixed joints, masses, tips, and a large URDF full of non-kinematic elements.

use crate::common;

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::time::{Duration, Instant};

use common::{random_q, rng};
use kinserve::algo::jacobian::{Reference, frame_jacobian};
use kinserve::algo::statics::gravity_torque;
use kinserve::algo::{forward_kinematics, frame_pose};
use kinserve::math::Pose;
use kinserve::model::JointType;
use kinserve::model::dh::parse_dh_json;
use kinserve::model::urdf::parse_urdf;
use kinserve::{Error, RobotModel, Workspace};
use nalgebra::{Matrix3, Matrix6xX, Vector3};

// ------------------------------------------------------------------ helpers

/// The error variants a model can be rejected with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum V {
    Urdf,
    Dh,
    Model,
    Unsupported,
}

fn variant(e: &Error) -> Option<V> {
    match e {
        Error::InvalidUrdf { .. } => Some(V::Urdf),
        Error::InvalidDh { .. } => Some(V::Dh),
        Error::InvalidModel { .. } => Some(V::Model),
        Error::UnsupportedJoint { .. } => Some(V::Unsupported),
        _ => None,
    }
}

enum Input {
    Urdf(String),
    Dh(String),
}

struct Case {
    name: &'static str,
    input: Input,
    variant: V,
    /// Every one of these must appear in the error message (`Display`).
    needles: Vec<&'static str>,
}

fn urdf_case(name: &'static str, text: impl Into<String>, v: V, needles: &[&'static str]) -> Case {
    Case {
        name,
        input: Input::Urdf(text.into()),
        variant: v,
        needles: needles.to_vec(),
    }
}

fn dh_case(name: &'static str, text: impl Into<String>, v: V, needles: &[&'static str]) -> Case {
    Case {
        name,
        input: Input::Dh(text.into()),
        variant: v,
        needles: needles.to_vec(),
    }
}

/// `<robot name="r">body</robot>`.
fn robot(body: impl AsRef<str>) -> String {
    let body = body.as_ref();
    format!(r#"<robot name="r">{body}</robot>"#)
}

fn link(name: &str) -> String {
    format!(r#"<link name="{name}"/>"#)
}

fn link_with_mass(name: &str, mass: &str, com: &str) -> String {
    format!(
        r#"<link name="{name}"><inertial><origin xyz="{com}"/><mass value="{mass}"/>
           <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>"#
    )
}

const LIMIT: &str = r#"<limit lower="-2" upper="2" effort="1" velocity="1"/>"#;

/// A joint of type `jtype` from `parent` to `child`; `extra` is inserted verbatim
/// (origin, axis, limit, mimic...).
fn joint(name: &str, jtype: &str, parent: &str, child: &str, extra: &str) -> String {
    format!(
        r#"<joint name="{name}" type="{jtype}"><parent link="{parent}"/><child link="{child}"/>{extra}</joint>"#
    )
}

/// A revolute joint about z with limits, plus `extra`.
fn rev(name: &str, parent: &str, child: &str, extra: &str) -> String {
    joint(
        name,
        "revolute",
        parent,
        child,
        &format!(r#"<axis xyz="0 0 1"/>{LIMIT}{extra}"#),
    )
}

/// base → j1 (revolute, with `extra`) → tip: the smallest valid robot, spoiled by `extra`.
fn one_joint(extra: &str) -> String {
    robot(format!(
        r#"{}{}<joint name="j1" type="revolute"><parent link="base"/><child link="tip"/>{extra}</joint>"#,
        link("base"),
        link("tip")
    ))
}

/// One DH row wrapped in a valid standard table.
fn dh_one(row: &str) -> String {
    format!(r#"{{"name": "d", "convention": "standard", "joints": [{row}]}}"#)
}

const DH_ROW: &str = r#"{"name": "j1", "type": "revolute", "a": 0.5, "alpha": 0.0, "d": 0.1}"#;

fn billion_laughs() -> String {
    let mut s =
        String::from("<?xml version=\"1.0\"?>\n<!DOCTYPE robot [\n  <!ENTITY lol0 \"lol\">\n");
    for i in 1..=9 {
        let p = i - 1;
        s += &format!(
            "  <!ENTITY lol{i} \"&lol{p};&lol{p};&lol{p};&lol{p};&lol{p};&lol{p};&lol{p};&lol{p};&lol{p};&lol{p};\">\n"
        );
    }
    s += "]>\n<robot name=\"&lol9;\"><link name=\"&lol9;\"/></robot>\n";
    s
}

fn cases() -> Vec<Case> {
    let base_tip = format!("{}{}", link("base"), link("tip"));
    let mut c = vec![
        // ---- not a URDF document at all
        urdf_case(
            "truncated XML",
            r#"<robot name="r"><link name="base"/><joint name="j1" type="revol"#,
            V::Urdf,
            &["XML"],
        ),
        urdf_case(
            "not XML at all",
            "this is not xml { \"robot\": 1 }",
            V::Urdf,
            &["XML"],
        ),
        urdf_case("empty string", "", V::Urdf, &["XML"]),
        urdf_case("only whitespace", "  \n\t ", V::Urdf, &["XML"]),
        urdf_case(
            "root element is not <robot>",
            r#"<sdf version="1.6"><model name="m"/></sdf>"#,
            V::Urdf,
            &["<sdf>", "<robot>"],
        ),
        urdf_case(
            "robot without name",
            format!("<robot>{base_tip}</robot>"),
            V::Urdf,
            &["<robot>", "`name`"],
        ),
        urdf_case(
            "robot with empty name",
            format!(r#"<robot name="">{base_tip}</robot>"#),
            V::Urdf,
            &["<robot>", "`name`"],
        ),
        urdf_case(
            "robot with blank name",
            format!(
                r#"<robot name="  ">{base_tip}{}</robot>"#,
                rev("j1", "base", "tip", "")
            ),
            V::Model,
            &["no name"],
        ),
        // ---- hostile XML
        urdf_case(
            "DOCTYPE with entity expansion (billion laughs)",
            billion_laughs(),
            V::Urdf,
            &["XML", "DTD"],
        ),
        urdf_case(
            "DOCTYPE with an external entity",
            format!(
                r#"<?xml version="1.0"?><!DOCTYPE robot [<!ENTITY x SYSTEM "file:///etc/passwd">]><robot name="&x;">{base_tip}</robot>"#
            ),
            V::Urdf,
            &["XML", "DTD"],
        ),
        urdf_case(
            "attribute named `:` (panics urdf-rs)",
            r#"<r xmlns="1":=""/>"#,
            V::Urdf,
            &["XML"],
        ),
        urdf_case(
            "unknown namespace prefix",
            format!(r#"<robot name="r"><foo:link name="a"/>{base_tip}</robot>"#),
            V::Urdf,
            &["XML", "foo"],
        ),
        urdf_case(
            "xacro document",
            format!(
                r#"<?xml version="1.0"?>
                <robot name="r" xmlns:xacro="http://www.ros.org/wiki/xacro">
                  <xacro:include filename="$(find pkg)/urdf/arm.xacro"/>
                  <xacro:arm prefix="left_"/>{base_tip}{}
                </robot>"#,
                rev("j1", "base", "tip", "")
            ),
            V::Urdf,
            &["xacro"],
        ),
        urdf_case(
            "xacro property only (namespace on the root)",
            format!(
                r#"<robot name="r" xmlns:xacro="http://ros.org/wiki/xacro"><xacro:property name="l" value="1"/>{base_tip}{}</robot>"#,
                rev("j1", "base", "tip", "")
            ),
            V::Urdf,
            &["xacro"],
        ),
        // ---- tree structure
        urdf_case("no links", r#"<robot name="r"/>"#, V::Model, &["no links"]),
        urdf_case(
            "no actuated joints (only fixed)",
            robot(format!(
                "{base_tip}{}",
                joint("j_fixed", "fixed", "base", "tip", "")
            )),
            V::Model,
            &["no actuated joints"],
        ),
        urdf_case(
            "no joints, one link",
            robot(link("base")),
            V::Model,
            &["no actuated joints"],
        ),
        urdf_case(
            "two roots",
            robot(format!(
                "{base_tip}{}{}",
                link("orphan"),
                rev("j1", "base", "tip", "")
            )),
            V::Model,
            &["root", "base", "orphan"],
        ),
        urdf_case(
            "2-cycle a -> b -> a, no root",
            robot(format!(
                "{}{}{}{}",
                link("link_a"),
                link("link_b"),
                rev("j_ab", "link_a", "link_b", ""),
                rev("j_ba", "link_b", "link_a", "")
            )),
            V::Model,
            &["cycle"],
        ),
        urdf_case(
            "3-cycle a -> b -> c -> a beside a valid root",
            robot(format!(
                "{base_tip}{}{}{}{}{}{}{}",
                link("cyc_a"),
                link("cyc_b"),
                link("cyc_c"),
                rev("j1", "base", "tip", ""),
                rev("j_ab", "cyc_a", "cyc_b", ""),
                rev("j_bc", "cyc_b", "cyc_c", ""),
                rev("j_ca", "cyc_c", "cyc_a", "")
            )),
            V::Model,
            &["cycle", "cyc_a", "cyc_b", "cyc_c"],
        ),
        urdf_case(
            "joint whose parent link does not exist",
            robot(format!(
                "{base_tip}{}",
                rev("j1", "ghost_parent", "tip", "")
            )),
            V::Model,
            &["`j1`", "ghost_parent"],
        ),
        urdf_case(
            "joint whose child link does not exist",
            robot(format!(
                "{base_tip}{}",
                rev("j1", "base", "ghost_child", "")
            )),
            V::Model,
            &["`j1`", "ghost_child"],
        ),
        urdf_case(
            "link with two parents",
            robot(
                format!(
                    "{base_tip}{}{}{}",
                    link("mid"),
                    rev("j1", "base", "mid", ""),
                    rev("j2", "base", "tip", ""),
                ) + &rev("j3", "mid", "tip", ""),
            ),
            V::Model,
            &["`tip`", "two parents", "`j2`", "`j3`"],
        ),
        urdf_case(
            "joint connecting a link to itself",
            robot(format!(
                "{base_tip}{}{}",
                rev("j1", "base", "tip", ""),
                rev("j_self", "tip", "tip", "")
            )),
            V::Model,
            &["`j_self`", "`tip`", "itself"],
        ),
        urdf_case(
            "duplicate link names",
            robot(format!(
                "{base_tip}{}{}",
                link("tip"),
                rev("j1", "base", "tip", "")
            )),
            V::Model,
            &["duplicate link", "`tip`"],
        ),
        urdf_case(
            "duplicate joint names",
            robot(format!(
                "{base_tip}{}{}{}",
                link("tip2"),
                rev("j1", "base", "tip", ""),
                rev("j1", "tip", "tip2", "")
            )),
            V::Model,
            &["duplicate joint", "`j1`"],
        ),
        urdf_case(
            "link without name",
            robot(format!("{}<link/>", link("base"))),
            V::Urdf,
            &["<link>", "`name`"],
        ),
        urdf_case(
            "joint without name",
            robot(format!(
                r#"{base_tip}<joint type="revolute"><parent link="base"/><child link="tip"/>{LIMIT}</joint>"#
            )),
            V::Urdf,
            &["<joint>", "`name`"],
        ),
        urdf_case(
            "joint without type",
            robot(format!(
                r#"{base_tip}<joint name="j1"><parent link="base"/><child link="tip"/>{LIMIT}</joint>"#
            )),
            V::Urdf,
            &["`j1`", "`type`"],
        ),
        urdf_case(
            "joint without <parent>",
            robot(format!(
                r#"{base_tip}<joint name="j1" type="revolute"><child link="tip"/>{LIMIT}</joint>"#
            )),
            V::Urdf,
            &["`j1`", "<parent>"],
        ),
        urdf_case(
            "joint with <child> without link attribute",
            robot(format!(
                r#"{base_tip}<joint name="j1" type="revolute"><parent link="base"/><child/>{LIMIT}</joint>"#
            )),
            V::Urdf,
            &["`j1`", "<child>", "`link`"],
        ),
        // ---- numbers
        urdf_case(
            "NaN in origin xyz",
            one_joint(&format!(r#"<origin xyz="0 NaN 0"/>{LIMIT}"#)),
            V::Urdf,
            &["`j1`", "origin xyz", "NaN"],
        ),
        urdf_case(
            "Inf in origin rpy",
            one_joint(&format!(r#"<origin rpy="0 0 inf"/>{LIMIT}"#)),
            V::Urdf,
            &["`j1`", "origin rpy", "inf"],
        ),
        urdf_case(
            "-infinity in origin rpy",
            one_joint(&format!(r#"<origin rpy="-infinity 0 0"/>{LIMIT}"#)),
            V::Urdf,
            &["`j1`", "origin rpy", "infinity"],
        ),
        urdf_case(
            "huge number 1e999 in origin xyz",
            one_joint(&format!(r#"<origin xyz="1e999 0 0"/>{LIMIT}"#)),
            V::Urdf,
            &["`j1`", "origin xyz", "1e999"],
        ),
        urdf_case(
            "`nan` in axis",
            one_joint(&format!(r#"<axis xyz="0 0 nan"/>{LIMIT}"#)),
            V::Urdf,
            &["`j1`", "axis", "nan"],
        ),
        urdf_case(
            "zero axis",
            one_joint(&format!(r#"<axis xyz="0 0 0"/>{LIMIT}"#)),
            V::Model,
            &["`j1`", "zero axis"],
        ),
        urdf_case(
            "tiny (denormal) axis",
            one_joint(&format!(r#"<axis xyz="1e-300 0 0"/>{LIMIT}"#)),
            V::Model,
            &["`j1`", "zero axis"],
        ),
        urdf_case(
            "wrong number count in xyz (\"1 2\")",
            one_joint(&format!(r#"<origin xyz="1 2"/>{LIMIT}"#)),
            V::Urdf,
            &["`j1`", "origin xyz", "expected 3"],
        ),
        urdf_case(
            "too many numbers in axis (\"0 0 1 0\")",
            one_joint(&format!(r#"<axis xyz="0 0 1 0"/>{LIMIT}"#)),
            V::Urdf,
            &["`j1`", "axis", "expected 3"],
        ),
        urdf_case(
            "non-number in xyz (\"abc\")",
            one_joint(&format!(r#"<origin xyz="abc 0 0"/>{LIMIT}"#)),
            V::Urdf,
            &["`j1`", "origin xyz", "`abc`"],
        ),
        urdf_case(
            "comma-separated numbers",
            one_joint(&format!(r#"<origin xyz="1,0,0"/>{LIMIT}"#)),
            V::Urdf,
            &["`j1`", "origin xyz"],
        ),
        urdf_case(
            "lower > upper",
            one_joint(
                r#"<axis xyz="0 0 1"/><limit lower="1" upper="-1" effort="1" velocity="1"/>"#,
            ),
            V::Model,
            &["`j1`", "lower", "upper"],
        ),
        urdf_case(
            "NaN lower limit",
            one_joint(r#"<limit lower="NaN" upper="1" effort="1" velocity="1"/>"#),
            V::Urdf,
            &["`j1`", "<limit>", "`lower`"],
        ),
        urdf_case(
            "infinite upper limit on a revolute joint",
            one_joint(r#"<limit lower="0" upper="inf" effort="1" velocity="1"/>"#),
            V::Urdf,
            &["`j1`", "<limit>", "`upper`"],
        ),
        urdf_case(
            "revolute without <limit>",
            one_joint(r#"<axis xyz="0 0 1"/>"#),
            V::Urdf,
            &["`j1`", "revolute", "<limit>"],
        ),
        urdf_case(
            "prismatic without <limit>",
            robot(format!(
                "{base_tip}{}",
                joint(
                    "slide",
                    "prismatic",
                    "base",
                    "tip",
                    r#"<axis xyz="1 0 0"/>"#
                )
            )),
            V::Urdf,
            &["`slide`", "prismatic", "<limit>"],
        ),
        // ---- joint types
        // Floating and planar joints load (tests in src/model/floating_tests.rs); a
        // mimic relation on them or a zero planar axis does not.
        urdf_case(
            "floating joint with a mimic relation",
            robot(format!(
                "{base_tip}{}",
                joint("free_j", "floating", "base", "tip", r#"<mimic joint="x"/>"#)
            )),
            V::Model,
            &["`free_j`", "floating", "mimic"],
        ),
        urdf_case(
            "planar joint with a zero axis",
            robot(format!(
                "{base_tip}{}",
                joint("plane_j", "planar", "base", "tip", r#"<axis xyz="0 0 0"/>"#)
            )),
            V::Model,
            &["`plane_j`", "zero axis"],
        ),
        urdf_case(
            "unknown joint type \"ball\"",
            robot(format!(
                "{base_tip}{}",
                joint("ball_j", "ball", "base", "tip", "")
            )),
            V::Unsupported,
            &["`ball_j`", "ball"],
        ),
        urdf_case(
            "a joint mimicking a floating joint deep in the tree",
            robot(format!(
                "{base_tip}{}{}{}{}{}",
                link("mid"),
                link("side"),
                joint("float_mid", "floating", "base", "mid", ""),
                rev("j1", "mid", "tip", r#"<mimic joint="float_mid"/>"#),
                rev("j2", "mid", "side", ""),
            )),
            V::Model,
            &["`j1`", "`float_mid`", "ball or floating"],
        ),
        // ---- masses
        urdf_case(
            "negative mass",
            robot(format!(
                "{}{}{}",
                link("base"),
                link_with_mass("heavy", "-1.5", "0 0 0"),
                rev("j1", "base", "heavy", "")
            )),
            V::Urdf,
            &["`heavy`", "mass"],
        ),
        urdf_case(
            "NaN mass",
            robot(format!(
                "{}{}{}",
                link("base"),
                link_with_mass("heavy", "NaN", "0 0 0"),
                rev("j1", "base", "heavy", "")
            )),
            V::Urdf,
            &["`heavy`", "<mass>", "NaN"],
        ),
        urdf_case(
            "NaN centre of mass",
            robot(format!(
                "{}{}{}",
                link("base"),
                link_with_mass("heavy", "1", "0 nan 0"),
                rev("j1", "base", "heavy", "")
            )),
            V::Urdf,
            &["`heavy`", "inertial", "origin"],
        ),
        urdf_case(
            "inertial without <mass>",
            robot(format!(
                r#"{}<link name="heavy"><inertial><origin xyz="0 0 0"/></inertial></link>{}"#,
                link("base"),
                rev("j1", "base", "heavy", "")
            )),
            V::Urdf,
            &["`heavy`", "<mass>"],
        ),
        urdf_case(
            "<mass> without value",
            robot(format!(
                r#"{}<link name="heavy"><inertial><mass/></inertial></link>{}"#,
                link("base"),
                rev("j1", "base", "heavy", "")
            )),
            V::Urdf,
            &["`heavy`", "<mass>", "`value`"],
        ),
        urdf_case(
            "NaN in the inertia tensor",
            robot(format!(
                r#"{}<link name="heavy"><inertial><mass value="1"/><inertia ixx="nan" iyy="1" izz="1"/></inertial></link>{}"#,
                link("base"),
                rev("j1", "base", "heavy", "")
            )),
            V::Urdf,
            &["`heavy`", "<inertia>", "`ixx`"],
        ),
        // ---- mimic
        urdf_case(
            "mimic of a nonexistent joint",
            robot(
                format!("{base_tip}{}{}", link("tip2"), rev("j1", "base", "tip", ""))
                    + &rev("j2", "tip", "tip2", r#"<mimic joint="no_such_joint"/>"#),
            ),
            V::Model,
            &["`j2`", "no_such_joint"],
        ),
        urdf_case(
            "mimic cycle (a mimics b, b mimics a)",
            robot(format!(
                "{base_tip}{}{}{}{}{}",
                link("la"),
                link("lb"),
                rev("j1", "base", "tip", ""),
                rev("mim_a", "tip", "la", r#"<mimic joint="mim_b"/>"#),
                rev("mim_b", "la", "lb", r#"<mimic joint="mim_a"/>"#)
            )),
            V::Model,
            &["mimic", "cycle", "mim_"],
        ),
        urdf_case(
            "joint mimicking itself",
            robot(format!(
                "{base_tip}{}{}{}",
                link("la"),
                rev("j1", "base", "tip", ""),
                rev("mim_self", "tip", "la", r#"<mimic joint="mim_self"/>"#)
            )),
            V::Model,
            &["mimic", "cycle", "`mim_self`"],
        ),
        urdf_case(
            "mimic whose master is a fixed joint",
            robot(format!(
                "{base_tip}{}{}{}{}{}",
                link("la"),
                link("lb"),
                rev("j1", "base", "tip", ""),
                joint("fx", "fixed", "tip", "la", ""),
                rev("mim", "la", "lb", r#"<mimic joint="fx"/>"#)
            )),
            V::Model,
            &["`mim`", "`fx`"],
        ),
        urdf_case(
            "mimic with NaN multiplier",
            robot(
                format!("{base_tip}{}{}", link("la"), rev("j1", "base", "tip", ""))
                    + &rev(
                        "mim",
                        "tip",
                        "la",
                        r#"<mimic joint="j1" multiplier="nan"/>"#,
                    ),
            ),
            V::Urdf,
            &["`mim`", "<mimic>", "`multiplier`"],
        ),
        urdf_case(
            "mimic without joint attribute",
            robot(
                format!("{base_tip}{}{}", link("la"), rev("j1", "base", "tip", ""))
                    + &rev("mim", "tip", "la", r#"<mimic multiplier="2"/>"#),
            ),
            V::Urdf,
            &["`mim`", "<mimic>", "`joint`"],
        ),
        // ---- DH tables
        dh_case(
            "DH: invalid JSON",
            r#"{"name": "d", "convention": "#,
            V::Dh,
            &["line 1"],
        ),
        dh_case("DH: empty document", "", V::Dh, &["EOF"]),
        dh_case(
            "DH: a URDF given as DH",
            one_joint(LIMIT),
            V::Dh,
            &["line 1"],
        ),
        dh_case(
            "DH: missing `convention`",
            format!(r#"{{"name": "d", "joints": [{DH_ROW}]}}"#),
            V::Dh,
            &["convention"],
        ),
        dh_case(
            "DH: missing `name`",
            format!(r#"{{"convention": "standard", "joints": [{DH_ROW}]}}"#),
            V::Dh,
            &["`name`"],
        ),
        dh_case(
            "DH: unknown convention",
            format!(r#"{{"name": "d", "convention": "craig", "joints": [{DH_ROW}]}}"#),
            V::Dh,
            &["craig"],
        ),
        dh_case(
            "DH: empty joints",
            r#"{"name": "d", "convention": "modified", "joints": []}"#,
            V::Dh,
            &["no joints"],
        ),
        dh_case(
            "DH: unknown joint type",
            dh_one(r#"{"name": "j1", "type": "spherical", "a": 0.0, "alpha": 0.0}"#),
            V::Dh,
            &["spherical"],
        ),
        dh_case(
            "DH: revolute with `theta`",
            dh_one(r#"{"name": "jr", "type": "revolute", "a": 0.0, "alpha": 0.0, "theta": 0.3}"#),
            V::Dh,
            &["`jr`", "revolute", "theta"],
        ),
        dh_case(
            "DH: prismatic with `d`",
            dh_one(
                r#"{"name": "jp", "type": "prismatic", "a": 0.0, "alpha": 0.0, "d": 0.3, "lower": 0, "upper": 1}"#,
            ),
            V::Dh,
            &["`jp`", "prismatic", "`d`"],
        ),
        dh_case(
            "DH: prismatic without limits",
            dh_one(r#"{"name": "jp", "type": "prismatic", "a": 0.0, "alpha": 0.0}"#),
            V::Dh,
            &["`jp`", "prismatic", "`lower`", "`upper`"],
        ),
        dh_case(
            "DH: only `lower` given",
            dh_one(r#"{"name": "jl", "type": "revolute", "a": 0.0, "alpha": 0.0, "lower": -1}"#),
            V::Dh,
            &["`jl`", "`lower`", "`upper`"],
        ),
        dh_case(
            "DH: only `upper` given (prismatic)",
            dh_one(r#"{"name": "jl", "type": "prismatic", "a": 0.0, "alpha": 0.0, "upper": 1}"#),
            V::Dh,
            &["`jl`", "`lower`", "`upper`"],
        ),
        dh_case(
            "DH: lower > upper",
            dh_one(
                r#"{"name": "jl", "type": "revolute", "a": 0.0, "alpha": 0.0, "lower": 1, "upper": -1}"#,
            ),
            V::Dh,
            &["`jl`", "lower", "upper"],
        ),
        dh_case(
            "DH: negative mass",
            dh_one(r#"{"name": "jm", "type": "revolute", "a": 0.0, "alpha": 0.0, "mass": -2.0}"#),
            V::Dh,
            &["`jm`", "mass"],
        ),
        dh_case(
            "DH: base is not a rigid transform (scaled)",
            format!(
                r#"{{"name": "d", "convention": "standard",
                    "base": [[2,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]], "joints": [{DH_ROW}]}}"#
            ),
            V::Dh,
            &["`base`", "rigid"],
        ),
        dh_case(
            "DH: base with a bad last row",
            format!(
                r#"{{"name": "d", "convention": "standard",
                    "base": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,1,1]], "joints": [{DH_ROW}]}}"#
            ),
            V::Dh,
            &["`base`", "rigid"],
        ),
        dh_case(
            "DH: base is a reflection (det = -1)",
            format!(
                r#"{{"name": "d", "convention": "standard",
                    "base": [[1,0,0,0],[0,1,0,0],[0,0,-1,0],[0,0,0,1]], "joints": [{DH_ROW}]}}"#
            ),
            V::Dh,
            &["`base`", "rigid"],
        ),
        dh_case(
            "DH: tool is not a rigid transform",
            format!(
                r#"{{"name": "d", "convention": "standard",
                    "tool": [[1,1,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]], "joints": [{DH_ROW}]}}"#
            ),
            V::Dh,
            &["`tool`", "rigid"],
        ),
        dh_case(
            "DH: base with 3 rows",
            format!(
                r#"{{"name": "d", "convention": "standard",
                    "base": [[1,0,0,0],[0,1,0,0],[0,0,1,0]], "joints": [{DH_ROW}]}}"#
            ),
            V::Dh,
            &["line"],
        ),
        dh_case(
            "DH: unknown field in a row (deny_unknown_fields)",
            dh_one(r#"{"name": "j1", "type": "revolute", "a": 0.0, "alfa": 0.0}"#),
            V::Dh,
            &["unknown field", "`alfa`"],
        ),
        dh_case(
            "DH: unknown top-level field (deny_unknown_fields)",
            format!(
                r#"{{"name": "d", "convention": "standard", "gravity": 9.81, "joints": [{DH_ROW}]}}"#
            ),
            V::Dh,
            &["unknown field", "`gravity`"],
        ),
        dh_case(
            "DH: number as a string",
            dh_one(r#"{"name": "j1", "type": "revolute", "a": "0.5", "alpha": 0.0}"#),
            V::Dh,
            &["line"],
        ),
        dh_case(
            "DH: duplicate link names",
            r#"{"name": "d", "convention": "standard", "joints": [
                  {"name": "j1", "type": "revolute", "a": 0.5, "alpha": 0.0, "link": "same"},
                  {"name": "j2", "type": "revolute", "a": 0.5, "alpha": 0.0, "link": "same"}]}"#,
            V::Dh,
            &["duplicate link", "`same`"],
        ),
        dh_case(
            "DH: duplicate joint names",
            r#"{"name": "d", "convention": "standard", "joints": [
                  {"name": "jj", "type": "revolute", "a": 0.5, "alpha": 0.0},
                  {"name": "jj", "type": "revolute", "a": 0.5, "alpha": 0.0}]}"#,
            V::Dh,
            &["duplicate joint", "`jj`"],
        ),
        dh_case(
            "DH: link named like the base frame",
            dh_one(r#"{"name": "j1", "type": "revolute", "a": 0.5, "alpha": 0.0, "link": "base"}"#),
            V::Dh,
            &["duplicate link", "`base`"],
        ),
        dh_case(
            "DH: empty name",
            format!(r#"{{"name": "", "convention": "standard", "joints": [{DH_ROW}]}}"#),
            V::Dh,
            &["no name"],
        ),
    ];
    // The huge-number cases: serde_json either refuses 1e999 ("number out of range") or
    // turns it into inf, which the builder must then reject, naming the joint. Either
    // way the table is rejected as an invalid DH table; the needle is checked below.
    for (name, row) in [
        (
            "DH: 1e999 in `a`",
            r#"{"name": "jbig", "type": "revolute", "a": 1e999, "alpha": 0.0}"#,
        ),
        (
            "DH: -1e999 in `lower`",
            r#"{"name": "jbig", "type": "revolute", "a": 0.0, "alpha": 0.0, "lower": -1e999, "upper": 1}"#,
        ),
        (
            "DH: 1e999 in `com`",
            r#"{"name": "jbig", "type": "revolute", "a": 0.0, "alpha": 0.0, "mass": 1, "com": [0, 1e999, 0]}"#,
        ),
    ] {
        c.push(dh_case(name, dh_one(row), V::Dh, &[]));
    }
    c.push(dh_case(
        "DH: 1e999 in `base`",
        format!(
            r#"{{"name": "d", "convention": "standard",
                "base": [[1,0,0,1e999],[0,1,0,0],[0,0,1,0],[0,0,0,1]], "joints": [{DH_ROW}]}}"#
        ),
        V::Dh,
        &[],
    ));
    c
}

/// Runs one parser on a case, turning a panic into a failure message.
fn run(input: &Input) -> Result<Result<RobotModel, Error>, String> {
    let r = match input {
        Input::Urdf(t) => catch_unwind(AssertUnwindSafe(|| parse_urdf(t))),
        Input::Dh(t) => catch_unwind(AssertUnwindSafe(|| parse_dh_json(t))),
    };
    r.map_err(|p| {
        p.downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| p.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "<non-string panic>".into())
    })
}

// ------------------------------------------------------------------ the table

#[test]
fn malformed_hostile_and_unsupported_models_are_rejected_with_named_errors() {
    let cases = cases();
    assert!(cases.len() >= 30, "only {} cases", cases.len());
    let mut failures = Vec::new();
    for case in &cases {
        let t0 = Instant::now();
        let result = run(&case.input);
        let elapsed = t0.elapsed();
        if elapsed > Duration::from_secs(1) {
            failures.push(format!("{}: took {elapsed:?}", case.name));
        }
        let err = match result {
            Err(panic) => {
                failures.push(format!("{}: PANIC {panic}", case.name));
                continue;
            }
            Ok(Ok(m)) => {
                failures.push(format!(
                    "{}: accepted (robot `{}`, dof {}, joints {:?})",
                    case.name,
                    m.name,
                    m.dof(),
                    m.joint_names()
                ));
                continue;
            }
            Ok(Err(e)) => e,
        };
        let msg = err.to_string();
        if std::env::var_os("SHOW_MODEL_ERRORS").is_some() {
            eprintln!("{:<55} {:?}: {msg}", case.name, variant(&err));
        }
        if variant(&err) != Some(case.variant) {
            failures.push(format!(
                "{}: expected {:?}, got {err:?} ({msg})",
                case.name, case.variant
            ));
            continue;
        }
        let missing: Vec<&str> = case
            .needles
            .iter()
            .copied()
            .filter(|n| !msg.contains(n))
            .collect();
        if !missing.is_empty() {
            failures.push(format!(
                "{}: message `{msg}` does not contain {missing:?}",
                case.name
            ));
        }
        // Huge numbers: either serde's "out of range" or the builder naming the joint / field.
        if case.name.contains("1e999")
            && matches!(case.input, Input::Dh(_))
            && !(msg.contains("out of range") || msg.contains("`jbig`") || msg.contains("`base`"))
        {
            failures.push(format!(
                "{}: message `{msg}` names neither the number nor the joint",
                case.name
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n  {}",
        failures.len(),
        cases.len(),
        failures.join("\n  ")
    );
}

#[test]
fn unsupported_joint_error_carries_joint_and_type() {
    // (URDF `floating` and `planar` joints load: src/model/floating_tests.rs.)
    for (jtype, jname) in [
        ("ball", "ball_j"),
        ("spherical", "sph_j"),
        ("screw", "screw_j"),
    ] {
        let text = robot(format!(
            "{}{}{}",
            link("base"),
            link("tip"),
            joint(jname, jtype, "base", "tip", "")
        ));
        match parse_urdf(&text) {
            Err(Error::UnsupportedJoint { joint, kind }) => {
                assert_eq!(joint, jname);
                assert_eq!(kind, jtype);
            }
            other => panic!("{jtype}: expected UnsupportedJoint, got {other:?}"),
        }
    }
}

#[test]
fn billion_laughs_is_rejected_quickly() {
    let text = billion_laughs();
    let t0 = Instant::now();
    let r = parse_urdf(&text);
    let dt = t0.elapsed();
    assert!(matches!(r, Err(Error::InvalidUrdf { .. })), "{r:?}");
    assert!(dt < Duration::from_millis(200), "took {dt:?}");
}

#[test]
fn too_many_xml_nodes_is_rejected_not_parsed_forever() {
    // 1.2 million empty elements (~6 MB): over the parser's node limit.
    let mut text = String::with_capacity(7_000_000);
    text.push_str(r#"<robot name="r"><link name="base"/><link name="tip"/>"#);
    text.push_str(&rev("j1", "base", "tip", ""));
    for _ in 0..1_200_000 {
        text.push_str("<x/>");
    }
    text.push_str("</robot>");
    let t0 = Instant::now();
    let r = run(&Input::Urdf(text)).expect("no panic");
    let dt = t0.elapsed();
    match r {
        Err(Error::InvalidUrdf { message }) => assert!(message.contains("limit"), "{message}"),
        other => panic!("expected InvalidUrdf, got {:?}", other.map(|m| m.dof())),
    }
    assert!(dt < Duration::from_secs(5), "took {dt:?}");
}

#[test]
fn deeply_nested_xml_does_not_overflow_the_stack() {
    // 100 000 nested unknown elements inside <robot>: ignored (not kinematics) or
    // rejected, but never a stack overflow.
    let depth = 100_000;
    let mut text = String::from(r#"<robot name="r"><link name="base"/><link name="tip"/>"#);
    text.push_str(&rev("j1", "base", "tip", ""));
    for _ in 0..depth {
        text.push_str("<g>");
    }
    for _ in 0..depth {
        text.push_str("</g>");
    }
    text.push_str("</robot>");
    let handle = std::thread::Builder::new()
        .stack_size(1 << 20) // 1 MiB: a recursive parser would overflow
        .spawn(move || parse_urdf(&text).map(|m| m.dof()))
        .expect("spawn");
    let r = handle.join().expect("no panic");
    assert_eq!(r, Ok(1));
}

// ------------------------------------------------------------------ positive cases

fn fk_all(model: &RobotModel, q: &[f64]) -> Vec<(String, Pose)> {
    let mut ws = Workspace::new(model);
    forward_kinematics(model, &mut ws, q).expect("fk");
    (0..model.frames.len())
        .map(|f| (model.frames[f].name.clone(), frame_pose(model, &ws, f)))
        .collect()
}

fn pose_diff(a: &Pose, b: &Pose) -> f64 {
    (a.rot - b.rot).abs().max().max((a.pos - b.pos).abs().max())
}

fn assert_same_frames(a: &RobotModel, qa: &[f64], b: &RobotModel, qb: &[f64], tol: f64) {
    let fa = fk_all(a, qa);
    let fb = fk_all(b, qb);
    for (name, pa) in &fa {
        let (_, pb) = fb
            .iter()
            .find(|(n, _)| n == name)
            .unwrap_or_else(|| panic!("frame `{name}` missing"));
        let d = pose_diff(pa, pb);
        assert!(
            d <= tol,
            "frame `{name}`: poses differ by {d:e} at qa={qa:?} qb={qb:?}"
        );
    }
}

fn jacobian(model: &RobotModel, q: &[f64], frame: &str) -> Matrix6xX<f64> {
    let mut ws = Workspace::new(model);
    forward_kinematics(model, &mut ws, q).expect("fk");
    let mut j = Matrix6xX::zeros(model.dof());
    frame_jacobian(
        model,
        &ws,
        model.frame_id(frame).expect("frame"),
        None,
        Reference::Base,
        &mut j,
    );
    j
}

#[test]
fn continuous_joint_has_infinite_limits_and_one_q_entry() {
    let text = robot(format!(
        "{}{}{}",
        link("base"),
        link("wheel"),
        joint(
            "spin",
            "continuous",
            "base",
            "wheel",
            r#"<axis xyz="0 0 1"/><limit effort="1" velocity="1"/>"#
        )
    ));
    let m = parse_urdf(&text).expect("parse");
    assert_eq!(m.dof(), 1);
    assert_eq!(m.joint_names(), ["spin"]);
    let j = &m.actuated[0];
    assert_eq!(j.jtype, JointType::Continuous);
    assert_eq!(j.lower, f64::NEG_INFINITY);
    assert_eq!(j.upper, f64::INFINITY);
    // One angle, not (cos, sin): q = θ and θ + 2π give the same pose.
    let wheel = m.frame_id("wheel").expect("wheel");
    let mut ws = Workspace::new(&m);
    forward_kinematics(&m, &mut ws, &[0.7]).expect("fk");
    let p1 = frame_pose(&m, &ws, wheel);
    forward_kinematics(&m, &mut ws, &[0.7 + std::f64::consts::TAU]).expect("fk");
    let p2 = frame_pose(&m, &ws, wheel);
    assert!(pose_diff(&p1, &p2) < 1e-14);
    assert!((p1.rot[(1, 0)] - 0.7f64.sin()).abs() < 1e-15);
    // A continuous joint without <limit> at all is fine too (URDF allows it).
    let text = robot(format!(
        "{}{}{}",
        link("base"),
        link("wheel"),
        joint(
            "spin",
            "continuous",
            "base",
            "wheel",
            r#"<axis xyz="0 1 0"/>"#
        )
    ));
    let m = parse_urdf(&text).expect("parse without limit");
    assert_eq!(m.actuated[0].jtype, JointType::Continuous);
    assert_eq!(m.dof(), 1);
}

/// base → j1 → l1 → j2 (mimic of j1: 2·q + 0.1) → l2 → tip, with oblique axes and
/// origins, and masses; and the same robot with j2 written as an actuated joint.
fn mimic_pair() -> (RobotModel, RobotModel) {
    let body = |j2_extra: &str| {
        robot(format!(
            r#"{}{}{}{}
            <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
              <origin xyz="0.1 0.2 0.3" rpy="0.1 -0.2 0.3"/><axis xyz="0 0 1"/>{LIMIT}</joint>
            <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
              <origin xyz="0.5 0 0.1" rpy="0.4 0.2 -0.1"/><axis xyz="0.3 -0.5 0.8"/>
              <limit lower="-10" upper="10" effort="1" velocity="1"/>{j2_extra}</joint>
            <joint name="tipj" type="fixed"><parent link="l2"/><child link="tip"/>
              <origin xyz="0.3 0.1 -0.2" rpy="0 0.5 0"/></joint>"#,
            link("base"),
            link_with_mass("l1", "1.2", "0.2 0.05 0"),
            link_with_mass("l2", "0.8", "0.1 -0.1 0.05"),
            link("tip")
        ))
    };
    let mimic = parse_urdf(&body(r#"<mimic joint="j1" multiplier="2" offset="0.1"/>"#))
        .expect("mimic urdf");
    let explicit = parse_urdf(&body("")).expect("explicit urdf");
    (mimic, explicit)
}

#[test]
fn mimic_joint_is_not_in_q_and_moves_with_its_master() {
    let (mimic, explicit) = mimic_pair();
    assert_eq!(mimic.dof(), 1);
    assert_eq!(mimic.joint_names(), ["j1"]);
    assert_eq!(mimic.num_moving_joints(), 2);
    assert_eq!(explicit.dof(), 2);
    assert_eq!(explicit.joint_names(), ["j1", "j2"]);
    let g = Vector3::new(0.0, 0.0, -9.81);
    for &q in &[0.0, 0.3, -1.1, 1.9, -0.05] {
        let qe = [q, 2.0 * q + 0.1];
        assert_same_frames(&mimic, &[q], &explicit, &qe, 1e-14);
        // The mimic joint's motion lands in the master's column: J = J1 + 2 J2.
        for frame in ["l1", "l2", "tip"] {
            let jm = jacobian(&mimic, &[q], frame);
            let je = jacobian(&explicit, &qe, frame);
            let expect = je.column(0) + je.column(1) * 2.0;
            let d = (jm.column(0) - expect).abs().max();
            assert!(d < 1e-14, "{frame}: mimic Jacobian column off by {d:e}");
        }
        // Gravity: τ = τ1 + 2 τ2 (virtual work through the mimic relation).
        let mut ws = Workspace::new(&mimic);
        forward_kinematics(&mimic, &mut ws, &[q]).expect("fk");
        let mut tm = [0.0];
        gravity_torque(&mimic, &mut ws, &g, &mut tm);
        let mut ws = Workspace::new(&explicit);
        forward_kinematics(&explicit, &mut ws, &qe).expect("fk");
        let mut te = [0.0; 2];
        gravity_torque(&explicit, &mut ws, &g, &mut te);
        assert!(
            (tm[0] - (te[0] + 2.0 * te[1])).abs() < 1e-12,
            "gravity {tm:?} vs {te:?}"
        );
    }
}

#[test]
fn mimic_of_a_mimic_resolves_to_the_actuated_master() {
    // j3 mimics j2 (×-1.5, +0.2), j2 mimics j1 (×2, +0.1) → j3 = -3 q - 0.15 + 0.2.
    let text = robot(format!(
        "{}{}{}{}{}{}{}",
        link("base"),
        link("a"),
        link("b"),
        link("c"),
        rev("j1", "base", "a", ""),
        rev(
            "j2",
            "a",
            "b",
            r#"<origin xyz="1 0 0"/><mimic joint="j1" multiplier="2" offset="0.1"/>"#
        ),
        rev(
            "j3",
            "b",
            "c",
            r#"<origin xyz="0 1 0"/><mimic joint="j2" multiplier="-1.5" offset="0.2"/>"#
        ),
    ));
    let explicit = robot(format!(
        "{}{}{}{}{}{}{}",
        link("base"),
        link("a"),
        link("b"),
        link("c"),
        rev("j1", "base", "a", ""),
        rev("j2", "a", "b", r#"<origin xyz="1 0 0"/>"#),
        rev("j3", "b", "c", r#"<origin xyz="0 1 0"/>"#),
    ));
    let m = parse_urdf(&text).expect("mimic chain");
    let e = parse_urdf(&explicit).expect("explicit");
    assert_eq!(m.joint_names(), ["j1"]);
    for &q in &[0.0, 0.4, -0.7] {
        let v2 = 2.0 * q + 0.1;
        let v3 = -1.5 * v2 + 0.2;
        assert_same_frames(&m, &[q], &e, &[q, v2, v3], 1e-14);
    }
}

/// `<mimic>` on a fixed joint is ignored, as urdfdom (ROS, Pinocchio) does (commit
/// f306701 changed this from a rejection): the joint stays fixed, makes no column, and
/// the model equals the one without the `<mimic>` — even when the named master does not
/// exist. A mimic that *names* a fixed joint as master is still rejected (table above).
#[test]
fn mimic_on_a_fixed_joint_is_ignored_like_urdfdom() {
    let make = |mimic: &str| {
        robot(format!(
            "{}{}{}{}{}",
            link("base"),
            link("tip"),
            link_with_mass("la", "0.7", "0.1 0 0"),
            rev("j1", "base", "tip", ""),
            joint(
                "fixed_mim",
                "fixed",
                "tip",
                "la",
                &format!(r#"<origin xyz="0.5 0 0.2" rpy="0 0.3 0"/>{mimic}"#)
            )
        ))
    };
    let plain = parse_urdf(&make("")).expect("plain");
    for mimic in [
        r#"<mimic joint="j1" multiplier="2" offset="0.1"/>"#,
        r#"<mimic joint="no_such_joint"/>"#,
    ] {
        let m = parse_urdf(&make(mimic)).unwrap_or_else(|e| panic!("{mimic}: {e}"));
        assert_eq!(
            m, plain,
            "{mimic}: model differs from the one without <mimic>"
        );
        assert_eq!(m.joint_names(), ["j1"]);
        assert_eq!(m.num_moving_joints(), 1);
    }
}

#[test]
fn oblique_axis_is_normalised() {
    let make = |axis: &str, jtype: &str| {
        robot(format!(
            r#"{}{}<joint name="j1" type="{jtype}"><parent link="base"/><child link="tip"/>
              <origin xyz="0.2 -0.1 0.4" rpy="0.3 0.1 -0.2"/><axis xyz="{axis}"/>{LIMIT}</joint>
              <joint name="j2" type="fixed"><parent link="tip"/><child link="far"/>
              <origin xyz="1 0.5 -0.3"/></joint>{}"#,
            link("base"),
            link("tip"),
            link("far")
        ))
    };
    let h = std::f64::consts::FRAC_1_SQRT_2;
    for jtype in ["revolute", "prismatic"] {
        let raw = parse_urdf(&make("1 1 0", jtype)).expect("raw axis");
        let unit = parse_urdf(&make(&format!("{h} {h} 0"), jtype)).expect("unit axis");
        let big = parse_urdf(&make("100 100 0", jtype)).expect("long axis");
        for &q in &[0.0, 0.5, -1.3, 1.9] {
            assert_same_frames(&raw, &[q], &unit, &[q], 1e-14);
            assert_same_frames(&big, &[q], &unit, &[q], 1e-14);
        }
    }
    // And the motion is the right one: Rodrigues about (1,1,0)/√2 after the origin.
    let m = parse_urdf(&make("1 1 0", "revolute")).expect("raw axis");
    let origin = Pose::from_xyz_rpy([0.2, -0.1, 0.4], [0.3, 0.1, -0.2]);
    let k = Vector3::new(h, h, 0.0);
    let q: f64 = 0.8;
    let kx = kinserve::math::skew(&k);
    let rot = Matrix3::identity() + kx * q.sin() + kx * kx * (1.0 - q.cos());
    let expect = origin.mul(&Pose::new(rot, Vector3::zeros()));
    let frames = fk_all(&m, &[q]);
    let tip = &frames.iter().find(|(n, _)| n == "tip").expect("tip").1;
    assert!(pose_diff(tip, &expect) < 1e-14, "{tip:?} vs {expect:?}");
}

#[test]
fn q_order_is_depth_first_with_children_in_document_order() {
    // Tree:            base
    //           ┌───────┼────────┐
    //        (j_a)    (j_b)    (j_c, fixed)
    //           a       b         c
    //        (j_a1)  (j_b1)    (j_c1)
    //          a1      b1        c1
    //        (j_a2)
    //          a2
    // Joints listed in the document in an order that is neither depth- nor
    // breadth-first; the children of `base` appear as j_a, j_b, j_c.
    let links = ["base", "a", "b", "c", "a1", "b1", "c1", "a2"]
        .iter()
        .rev()
        .map(|l| link(l))
        .collect::<String>();
    let text = robot(format!(
        "{links}{}{}{}{}{}{}{}",
        rev("j_b1", "b", "b1", ""),
        rev("j_a2", "a1", "a2", ""),
        rev("j_a", "base", "a", ""),
        rev("j_c1", "c", "c1", ""),
        rev("j_a1", "a", "a1", ""),
        rev("j_b", "base", "b", ""),
        joint("j_c", "fixed", "base", "c", ""),
    ));
    let m = parse_urdf(&text).expect("tree");
    let dfs = ["j_a", "j_a1", "j_a2", "j_b", "j_b1", "j_c1"];
    let bfs = ["j_a", "j_b", "j_a1", "j_b1", "j_c1", "j_a2"];
    let doc = ["j_b1", "j_a2", "j_a", "j_c1", "j_a1", "j_b"];
    assert_ne!(dfs, bfs);
    assert_ne!(dfs, doc);
    assert_eq!(m.joint_names(), dfs);
    // Moving joints (internal) are depth-first too, parents first.
    let moving: Vec<&str> = m.joints.iter().map(|j| j.name.as_str()).collect();
    assert_eq!(moving, dfs);
    for (k, j) in m.joints.iter().enumerate() {
        assert!(
            j.parent.is_none_or(|p| p < k),
            "joint {} before its parent",
            j.name
        );
        assert_eq!(j.q_index, k);
    }
    // Tips are the leaf links.
    let mut tips = m.tip_names();
    tips.sort();
    assert_eq!(tips, ["a2", "b1", "c1"]);
    assert!(m.default_frame().is_err(), "several tips: no default frame");
    // The Jacobian column of j_b1 is nonzero exactly for b1; columns follow q order.
    let q: Vec<f64> = (0..m.dof()).map(|i| 0.1 * i as f64 + 0.2).collect();
    let jb1 = jacobian(&m, &q, "b1");
    for (c, name) in dfs.iter().enumerate() {
        let nonzero = jb1.column(c).abs().max() > 0.0;
        // Every joint here is about z through the origin: b1's origin lies on the
        // axes, so only ω is nonzero, for j_b and j_b1.
        assert_eq!(
            nonzero,
            *name == "j_b" || *name == "j_b1",
            "column {c} `{name}`"
        );
    }
}

#[test]
fn fixed_joints_produce_no_columns() {
    let text = robot(format!(
        "{}{}{}{}{}{}{}{}{}",
        link("base"),
        link("f1"),
        link("l1"),
        link("f2"),
        link("tool"),
        joint(
            "fix_base",
            "fixed",
            "base",
            "f1",
            r#"<origin xyz="0 0 0.5"/>"#
        ),
        rev("j1", "f1", "l1", ""),
        joint(
            "fix_mid",
            "fixed",
            "l1",
            "f2",
            r#"<origin xyz="1 0 0" rpy="0 0 1"/>"#
        ),
        joint(
            "slide",
            "prismatic",
            "f2",
            "tool",
            r#"<axis xyz="1 0 0"/><limit lower="0" upper="0.5"/>"#
        ),
    ));
    let m = parse_urdf(&text).expect("parse");
    assert_eq!(m.dof(), 2);
    assert_eq!(m.num_moving_joints(), 2);
    assert_eq!(m.joint_names(), ["j1", "slide"]);
    assert_eq!(m.actuated[1].jtype, JointType::Prismatic);
    assert_eq!((m.actuated[1].lower, m.actuated[1].upper), (0.0, 0.5));
    // Every link is still a frame.
    assert_eq!(m.frames.len(), 5);
    for f in ["base", "f1", "l1", "f2", "tool"] {
        m.frame_id(f).expect("frame");
    }
    let j = jacobian(&m, &[0.3, 0.2], "tool");
    assert_eq!(j.ncols(), 2);
    // The fixed offsets are applied: tool at q = 0 is at (1, 0, 0.5) rotated by nothing.
    let frames = fk_all(&m, &[0.0, 0.0]);
    let tool = &frames.iter().find(|(n, _)| n == "tool").expect("tool").1;
    assert!((tool.pos - Vector3::new(1.0, 0.0, 0.5)).norm() < 1e-15);
}

#[test]
fn masses_links_without_inertial_weigh_nothing_and_total_mass_sums_links() {
    let text = robot(format!(
        "{}{}{}{}{}{}{}{}",
        link_with_mass("base", "0.5", "0 0 0.1"),
        link("l1"),
        link_with_mass("l2", "1.5", "0.2 0 0"),
        link_with_mass("l3", "2.25", "0 0.1 0"),
        rev("j1", "base", "l1", ""),
        rev("j2", "l1", "l2", r#"<origin xyz="1 0 0"/>"#),
        joint("fx", "fixed", "l2", "l3", r#"<origin xyz="0 0 1"/>"#),
        link("l4") + &rev("j3", "l3", "l4", ""),
    ));
    let m = parse_urdf(&text).expect("parse");
    assert!(
        (m.total_mass - (0.5 + 1.5 + 2.25)).abs() < 1e-15,
        "{}",
        m.total_mass
    );
    let by_name = |n: &str| m.joints.iter().find(|j| j.name == n).expect("joint");
    assert_eq!(by_name("j1").mass, 0.0, "l1 has no inertial");
    assert!((by_name("j2").mass - 3.75).abs() < 1e-15, "l2 + l3 (fixed)");
    assert_eq!(by_name("j3").mass, 0.0, "l4 has no inertial");
    // l3 at (0, 0.1, 1) in j2's frame; l2 at (0.2, 0, 0): first moment.
    let fm = by_name("j2").first_moment;
    let expect = Vector3::new(0.2 * 1.5, 0.1 * 2.25, 2.25);
    assert!((fm - expect).norm() < 1e-14, "{fm:?}");
    // A model without any inertial has zero mass and zero gravity torque.
    let text = robot(format!(
        "{}{}{}",
        link("base"),
        link("tip"),
        rev("j1", "base", "tip", r#"<origin xyz="1 0 0"/>"#)
    ));
    let m = parse_urdf(&text).expect("massless");
    assert_eq!(m.total_mass, 0.0);
}

#[test]
fn tips_are_the_leaf_links() {
    let text = robot(format!(
        "{}{}{}{}{}{}{}{}{}",
        link("base"),
        link("arm"),
        link("hand"),
        link("cam"),
        link("finger"),
        rev("j_arm", "base", "arm", ""),
        rev("j_hand", "arm", "hand", ""),
        joint("j_cam", "fixed", "base", "cam", ""),
        rev("j_finger", "hand", "finger", ""),
    ));
    let m = parse_urdf(&text).expect("parse");
    let mut tips = m.tip_names();
    tips.sort();
    assert_eq!(tips, ["cam", "finger"]);
    // A single chain has a single tip, which is the default frame.
    let text = robot(format!(
        "{}{}{}{}{}",
        link("base"),
        link("l1"),
        link("flange"),
        rev("j1", "base", "l1", ""),
        joint("jf", "fixed", "l1", "flange", ""),
    ));
    let m = parse_urdf(&text).expect("chain");
    assert_eq!(m.tip_names(), ["flange"]);
    assert_eq!(
        m.default_frame().expect("default"),
        m.frame_id("flange").expect("flange")
    );
}

#[test]
fn large_urdf_with_meshes_and_package_paths_parses_without_opening_files() {
    // ~2 MB: a 60-joint chain whose links carry visual/collision geometry that points
    // at package:// URIs, absolute paths, file:// URLs and even /dev/zero; materials,
    // transmissions, gazebo blocks and comments. None of these files may be opened
    // (they do not exist, or would never finish reading), and none of it is kinematics.
    let n = 60;
    let mut text = String::from(
        "<?xml version=\"1.0\"?>\n<!-- generated by model_validation.rs -->\n<robot name=\"big\">\n\
         <material name=\"grey\"><color rgba=\"0.5 0.5 0.5 1\"/><texture filename=\"package://nope/t.png\"/></material>\n",
    );
    let geom = |i: usize| {
        let mut s = String::new();
        for (k, uri) in [
            format!("package://no_such_pkg/meshes/visual/link{i}.dae"),
            format!("/nonexistent/abs/path/link{i}.stl"),
            format!("file:///nonexistent/link{i}.obj"),
            "/dev/zero".to_string(),
        ]
        .iter()
        .enumerate()
        {
            s += &format!(
                "  <visual name=\"v{k}\"><origin xyz=\"0 0 0.1\" rpy=\"0 0 0\"/>\
                 <geometry><mesh filename=\"{uri}\" scale=\"0.001 0.001 0.001\"/></geometry>\
                 <material name=\"grey\"/></visual>\n  <collision><origin xyz=\"0 0 0.1\"/>\
                 <geometry><mesh filename=\"{uri}\"/></geometry></collision>\n"
            );
        }
        s += "  <collision><geometry><cylinder radius=\"0.05\" length=\"0.2\"/></geometry></collision>\n";
        s += "  <collision><geometry><box size=\"0.1 0.1 0.1\"/></geometry></collision>\n";
        s
    };
    text += &format!("<link name=\"link0\">\n{}</link>\n", geom(0));
    for i in 1..=n {
        text += &format!(
            "<link name=\"link{i}\">\n  <inertial><origin xyz=\"0 0 0.05\"/><mass value=\"0.5\"/>\
             <inertia ixx=\"0.01\" ixy=\"0\" ixz=\"0\" iyy=\"0.01\" iyz=\"0\" izz=\"0.01\"/></inertial>\n{}</link>\n",
            geom(i)
        );
        text += &format!(
            "<joint name=\"joint{i}\" type=\"revolute\"><parent link=\"link{}\"/><child link=\"link{i}\"/>\
             <origin xyz=\"0 0 0.1\" rpy=\"0 {} 0\"/><axis xyz=\"0 0 1\"/>\
             <limit lower=\"-3\" upper=\"3\" effort=\"10\" velocity=\"1\"/>\
             <dynamics damping=\"0.1\" friction=\"0\"/><safety_controller k_velocity=\"1\"/>\
             <calibration rising=\"0\"/></joint>\n",
            i - 1,
            if i % 2 == 0 { 0.5 } else { -0.5 }
        );
        text += &format!(
            "<transmission name=\"t{i}\"><type>transmission_interface/SimpleTransmission</type>\
             <joint name=\"joint{i}\"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>\
             <actuator name=\"m{i}\"><mechanicalReduction>100</mechanicalReduction></actuator></transmission>\n\
             <gazebo reference=\"link{i}\"><material>Gazebo/Grey</material>\
             <plugin name=\"p{i}\" filename=\"/nonexistent/libplugin.so\"/></gazebo>\n"
        );
    }
    // Pad with comments to reach 2 MB.
    while text.len() < 2_000_000 {
        text +=
            "<!-- padding padding padding padding padding padding padding padding padding -->\n";
    }
    text += "</robot>\n";
    assert!(text.len() >= 2_000_000);
    let t0 = Instant::now();
    let m = parse_urdf(&text).expect("big urdf parses");
    let dt = t0.elapsed();
    assert_eq!(m.dof(), n);
    assert_eq!(m.frames.len(), n + 1);
    assert_eq!(m.tip_names(), [format!("link{n}")]);
    assert!((m.total_mass - 0.5 * n as f64).abs() < 1e-12);
    assert!(dt < Duration::from_secs(5), "took {dt:?}");
    // And it computes.
    let q = random_q(&m, &mut rng(3));
    let mut ws = Workspace::new(&m);
    forward_kinematics(&m, &mut ws, &q).expect("fk");
    let p = frame_pose(&m, &ws, m.frame_id(&format!("link{n}")).expect("tip"));
    assert!(p.pos.iter().all(|v| v.is_finite()));
}

#[test]
fn dh_positive_cases() {
    // Revolute without limits is continuous; prismatic with limits; defaults for names.
    let text = r#"{"name": "d", "convention": "standard", "joints": [
        {"type": "revolute", "a": 0.5, "alpha": 0.0, "d": 0.1},
        {"type": "prismatic", "a": 0.0, "alpha": 0.0, "theta": 0.2, "lower": 0, "upper": 0.4}]}"#;
    let m = parse_dh_json(text).expect("dh");
    assert_eq!(m.joint_names(), ["j1", "j2"]);
    assert_eq!(m.actuated[0].jtype, JointType::Continuous);
    assert_eq!(
        (m.actuated[0].lower, m.actuated[0].upper),
        (f64::NEG_INFINITY, f64::INFINITY)
    );
    assert_eq!(m.actuated[1].jtype, JointType::Prismatic);
    assert_eq!(m.frame_names(), ["base", "link1", "link2"]);
    assert_eq!(m.tip_names(), ["link2"]);
}

// ------------------------------------------------------------------ known gaps (src/model)

/// A cycle with no root at all: the message says "cycle" but names no link or joint
/// of it (`tree.rs`, the `[]` arm of the root match). Run with `--ignored`.
#[test]
fn rootless_cycle_error_names_its_links() {
    let text = robot(format!(
        "{}{}{}{}",
        link("link_a"),
        link("link_b"),
        rev("j_ab", "link_a", "link_b", ""),
        rev("j_ba", "link_b", "link_a", "")
    ));
    let msg = parse_urdf(&text).expect_err("cycle").to_string();
    assert!(
        (msg.contains("link_a") && msg.contains("link_b"))
            || (msg.contains("j_ab") && msg.contains("j_ba")),
        "{msg}"
    );
}

/// A valid DH table whose joint happens to be named `<tool_frame>_fixed` is rejected as
/// "duplicate joint", a name the user never wrote twice (`dh.rs` names the tool's fixed
/// joint `{tool_name}_fixed`). Run with `--ignored`.
#[test]
fn dh_joint_named_like_the_synthetic_tool_joint_is_accepted() {
    let t = r#"{"name": "d", "convention": "standard", "tool_frame": "tool", "joints": [
        {"name": "tool_fixed", "type": "revolute", "a": 0.5, "alpha": 0.0}]}"#;
    let m = parse_dh_json(t).expect("valid table");
    assert_eq!(m.joint_names(), ["tool_fixed"]);
}
