//! MJCF (MuJoCo's XML format) → [`RobotModel`].
//!
//! A reader over `roxmltree` with the options of the URDF reader (no DTDs, hence no
//! entity expansion; nothing external is opened: `<include>` is refused, meshes and
//! assets are ignored). The `<worldbody>` tree becomes links and joints for
//! `build_model`:
//!
//! * the world body is the root link `world`; every `<body>` is a link (an unnamed
//!   one is `body<i>`, i its MuJoCo body id: the pre-order index of the body, the
//!   world being 0), placed in its parent by `pos` and one orientation specifier;
//! * a body's `hinge` / `slide` joints (MuJoCo: `pos` and `axis` in the body frame,
//!   applied after the body's placement, in document order) become moving joints:
//!   `parent_from_body(q) = placement · T(pos) · motion(axis, q) · T(−pos)`, i.e.
//!   origin `placement · T(pos)`, `after` = T(−pos). With k > 1 joints the k − 1
//!   frames between them are massless links `<body>__j1` … `<body>__j<k−1>`. An
//!   unnamed joint is `joint<i>`, i its MuJoCo joint id. A body without joints is
//!   fixed to its parent. A `ball` joint turns about its `pos` the same way; a `free`
//!   joint (`<freejoint>`) is a free-flyer whose q is the body's pose in the world
//!   (MuJoCo's qpos; the body's placement is only MuJoCo's qpos0), see
//!   `free_joint`;
//! * `<site>`s are fixed frames of their body (unnamed: `site<i>`, i the site id; a
//!   site named like a body: `<name>__site`);
//! * masses: `<inertial mass pos>` only (see [`parse_mjcf`]).
//!
//! Every number is parsed and checked here, with errors that name the element (body,
//! joint or site) and the attribute.

use std::collections::HashMap;

use nalgebra::{Matrix3, Quaternion, Rotation3, Unit, UnitQuaternion, Vector3};
use roxmltree::{Document, Node, ParsingOptions};

use super::tree::{JointSpec, JointSpecKind, LinkSpec, build_model};
use super::{LoadOptions, RobotModel};
use crate::error::{Error, Result};
use crate::math::Pose;

/// Most XML nodes an MJCF document may have (as for URDF).
const MAX_NODES: u32 = 1_000_000;

/// The root link's name (MuJoCo's world body).
pub const WORLD: &str = "world";

/// Norms below this count as zero (MuJoCo's `mjMINVAL`).
const MIN_NORM: f64 = 1e-15;

/// The orientation specifiers of a frame (at most one per element).
const ORIENTATIONS: [&str; 5] = ["quat", "axisangle", "euler", "xyaxes", "zaxis"];

fn err(message: impl Into<String>) -> Error {
    Error::InvalidMjcf {
        message: message.into(),
    }
}

/// `N` finite numbers from `text`; `what` names the element and attribute.
fn numbers<const N: usize>(what: &str, text: &str) -> Result<[f64; N]> {
    super::numbers::numbers(what, text).map_err(err)
}

/// [`numbers`] that must also stay within [`crate::error::MAX_MAGNITUDE`] (geometry,
/// masses, angles; joint and force ranges need only be finite, as in URDF).
fn bounded<const N: usize>(what: &str, text: &str) -> Result<[f64; N]> {
    super::numbers::bounded(what, numbers::<N>(what, text)?).map_err(err)
}

fn vec3(v: [f64; 3]) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
}

fn boolean(what: &str, text: &str) -> Result<bool> {
    match text {
        "true" => Ok(true),
        "false" => Ok(false),
        other => Err(err(format!("{what}: `{other}` is not `true` or `false`"))),
    }
}

/// MuJoCo's `limited`-style attributes: `true`, `false` or `auto`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Limited {
    True,
    False,
    Auto,
}

fn limited(what: &str, text: Option<&str>) -> Result<Limited> {
    match text {
        None | Some("auto") => Ok(Limited::Auto),
        Some("true") => Ok(Limited::True),
        Some("false") => Ok(Limited::False),
        Some(other) => Err(err(format!(
            "{what}: `{other}` is not `true`, `false` or `auto`"
        ))),
    }
}

/// The `<compiler>` settings that change what the numbers mean.
#[derive(Debug, Clone, Copy)]
struct Compiler {
    /// `angle="degree"` (MuJoCo's default): euler, axisangle and hinge ranges in degrees.
    degree: bool,
    /// `eulerseq`: lowercase = rotating (intrinsic) axes, uppercase = fixed (extrinsic).
    eulerseq: [u8; 3],
    /// `autolimits` (default true): `limited="auto"` means "limited iff a range is given".
    autolimits: bool,
    /// `inertiafromgeom="true"`: MuJoCo ignores `<inertial>` and takes every body's
    /// mass from its geoms, which kinserve cannot integrate (masses are then 0).
    inertia_from_geom: bool,
}

impl Compiler {
    fn read(root: Node) -> Result<Self> {
        let mut c = Compiler {
            degree: true,
            eulerseq: *b"xyz",
            autolimits: true,
            inertia_from_geom: false,
        };
        for node in root
            .children()
            .filter(|n| n.is_element() && n.tag_name().name() == "compiler")
        {
            if let Some(a) = node.attribute("angle") {
                c.degree = match a {
                    "degree" => true,
                    "radian" => false,
                    other => {
                        return Err(err(format!(
                            "<compiler> `angle`: `{other}` is not `degree` or `radian`"
                        )));
                    }
                };
            }
            if let Some(s) = node.attribute("eulerseq") {
                let b = s.as_bytes();
                if b.len() != 3 || !b.iter().all(|ch| b"xyzXYZ".contains(ch)) {
                    return Err(err(format!(
                        "<compiler> `eulerseq`: `{s}` is not 3 characters of x y z X Y Z"
                    )));
                }
                c.eulerseq = [b[0], b[1], b[2]];
            }
            if let Some(a) = node.attribute("autolimits") {
                c.autolimits = boolean("<compiler> `autolimits`", a)?;
            }
            if let Some(a) = node.attribute("inertiafromgeom") {
                c.inertia_from_geom = match a {
                    "true" => true,
                    "false" | "auto" => false,
                    other => {
                        return Err(err(format!(
                            "<compiler> `inertiafromgeom`: `{other}` is not `true`, `false` or `auto`"
                        )));
                    }
                };
            }
            if node.attribute("coordinate") == Some("global") {
                return Err(err(
                    "<compiler coordinate=\"global\"> is not supported (MuJoCo removed it): use local coordinates",
                ));
            }
        }
        Ok(c)
    }

    fn angle(&self, v: f64) -> f64 {
        if self.degree { v.to_radians() } else { v }
    }
}

/// The `<default>` classes: index 0 is `main` (the top-level `<default>`, if any);
/// each class knows its parent, from which it inherits every attribute it does not
/// set itself.
struct Classes<'a, 'i> {
    /// (the class's `<default>` element, parent class).
    classes: Vec<(Option<Node<'a, 'i>>, Option<usize>)>,
    by_name: HashMap<&'a str, usize>,
}

impl<'a, 'i> Classes<'a, 'i> {
    fn read(root: Node<'a, 'i>) -> Result<Self> {
        let mut tops = root
            .children()
            .filter(|n| n.is_element() && n.tag_name().name() == "default");
        let top = tops.next();
        if tops.next().is_some() {
            return Err(err("more than one top-level <default>"));
        }
        let mut c = Classes {
            classes: vec![(top, None)],
            by_name: HashMap::new(),
        };
        c.by_name
            .insert(top.and_then(|t| t.attribute("class")).unwrap_or("main"), 0);
        let mut stack: Vec<(Node<'a, 'i>, usize)> = top.map(|t| (t, 0)).into_iter().collect();
        while let Some((node, idx)) = stack.pop() {
            for d in node
                .children()
                .filter(|n| n.is_element() && n.tag_name().name() == "default")
            {
                let name = d
                    .attribute("class")
                    .filter(|s| !s.is_empty())
                    .ok_or_else(|| err("a nested <default> has no `class` attribute"))?;
                let k = c.classes.len();
                if c.by_name.insert(name, k).is_some() {
                    return Err(err(format!("<default class=\"{name}\"> is defined twice")));
                }
                c.classes.push((Some(d), Some(idx)));
                stack.push((d, k));
            }
        }
        Ok(c)
    }

    /// The class named by `node`'s `attr` (`class` / `childclass`), else `inherited`.
    fn class_of(&self, node: Node, attr: &str, what: &str, inherited: usize) -> Result<usize> {
        match node.attribute(attr) {
            None => Ok(inherited),
            Some(name) => self.by_name.get(name).copied().ok_or_else(|| {
                err(format!(
                    "{what} `{attr}`: there is no <default class=\"{name}\">"
                ))
            }),
        }
    }

    /// The `<tag>` elements of `class` and its ancestors, nearest first.
    fn chain(&self, class: usize, tag: &str) -> Vec<Node<'a, 'i>> {
        let mut out = Vec::new();
        let mut c = Some(class);
        while let Some(k) = c {
            let (node, parent) = self.classes[k];
            if let Some(n) = node {
                out.extend(
                    n.children()
                        .filter(|e| e.is_element() && e.tag_name().name() == tag),
                );
            }
            c = parent;
        }
        out
    }
}

/// An element with its attributes resolved as MuJoCo does: its own attribute, else
/// its class chain (its `class`, or the nearest `childclass`, up to `main`).
struct Resolved<'a, 'i> {
    /// The element itself, then the defaults of its class chain, nearest first.
    sources: Vec<Node<'a, 'i>>,
}

impl<'a, 'i> Resolved<'a, 'i> {
    fn new(node: Node<'a, 'i>, class: usize, classes: &Classes<'a, 'i>) -> Self {
        let mut sources = vec![node];
        sources.extend(classes.chain(class, node.tag_name().name()));
        Self { sources }
    }

    /// Own attributes only (bodies have no class).
    fn own(node: Node<'a, 'i>) -> Self {
        Self {
            sources: vec![node],
        }
    }

    fn get(&self, attr: &str) -> Option<&'a str> {
        self.sources.iter().find_map(|n| n.attribute(attr))
    }

    /// The orientation: the nearest source that gives any specifier, which must give
    /// only one (identity when none does).
    fn rotation(&self, what: &str, c: &Compiler) -> Result<Matrix3<f64>> {
        for n in &self.sources {
            let given: Vec<&str> = ORIENTATIONS
                .iter()
                .copied()
                .filter(|a| n.attribute(*a).is_some())
                .collect();
            match given[..] {
                [] => continue,
                [one] => return rotation(one, n.attribute(one).unwrap_or_default(), what, c),
                _ => {
                    return Err(err(format!(
                        "{what} has more than one orientation ({}): give one",
                        given
                            .iter()
                            .map(|a| format!("`{a}`"))
                            .collect::<Vec<_>>()
                            .join(", ")
                    )));
                }
            }
        }
        Ok(Matrix3::identity())
    }

    /// `pos` and the orientation.
    fn pose(&self, what: &str, c: &Compiler) -> Result<Pose> {
        let pos = match self.get("pos") {
            Some(t) => vec3(bounded::<3>(&format!("{what} `pos`"), t)?),
            None => Vector3::zeros(),
        };
        Ok(Pose::new(self.rotation(what, c)?, pos))
    }
}

/// The rotation that turns z onto the unit vector `v` by the smallest angle
/// (MuJoCo's `zaxis`; a half turn about x when `v` is −z).
fn rotation_from_z(v: &Vector3<f64>) -> Matrix3<f64> {
    let z = Vector3::z();
    let cross = z.cross(v);
    let s = cross.norm();
    let axis = if s < 1e-10 { Vector3::x() } else { cross / s };
    let angle = s.atan2(v.z);
    *Rotation3::from_axis_angle(&Unit::new_unchecked(axis), angle).matrix()
}

fn unit(what: &str, v: Vector3<f64>, name: &str) -> Result<Vector3<f64>> {
    let n = v.norm();
    if n < MIN_NORM {
        return Err(err(format!("{what}: {name} is zero")));
    }
    Ok(v / n)
}

/// One orientation specifier `attr` = `text` as a rotation matrix.
fn rotation(attr: &str, text: &str, what: &str, c: &Compiler) -> Result<Matrix3<f64>> {
    let w = format!("{what} `{attr}`");
    Ok(match attr {
        "quat" => {
            let q = bounded::<4>(&w, text)?;
            let n = q.iter().map(|x| x * x).sum::<f64>().sqrt();
            if n < MIN_NORM {
                return Err(err(format!("{w}: the quaternion is zero")));
            }
            let u = UnitQuaternion::new_unchecked(Quaternion::new(
                q[0] / n,
                q[1] / n,
                q[2] / n,
                q[3] / n,
            ));
            *u.to_rotation_matrix().matrix()
        }
        "axisangle" => {
            let v = bounded::<4>(&w, text)?;
            let axis = unit(&w, Vector3::new(v[0], v[1], v[2]), "the axis")?;
            *Rotation3::from_axis_angle(&Unit::new_unchecked(axis), c.angle(v[3])).matrix()
        }
        "euler" => {
            let v = bounded::<3>(&w, text)?;
            let mut r = Matrix3::identity();
            for (i, &ch) in c.eulerseq.iter().enumerate() {
                let axis = match ch.to_ascii_lowercase() {
                    b'x' => Vector3::x_axis(),
                    b'y' => Vector3::y_axis(),
                    _ => Vector3::z_axis(),
                };
                let ri = *Rotation3::from_axis_angle(&axis, c.angle(v[i])).matrix();
                // Rotating axes compose on the right, fixed axes on the left.
                r = if ch.is_ascii_lowercase() {
                    r * ri
                } else {
                    ri * r
                };
            }
            r
        }
        "xyaxes" => {
            let v = bounded::<6>(&w, text)?;
            let x = unit(&w, Vector3::new(v[0], v[1], v[2]), "the x axis")?;
            let y = Vector3::new(v[3], v[4], v[5]);
            // Gram-Schmidt, as MuJoCo: y loses its component along x.
            let y = unit(&w, y - x * x.dot(&y), "the y axis (parallel to x)")?;
            let z = x.cross(&y).normalize();
            Matrix3::from_columns(&[x, y, z])
        }
        _ => {
            let v = bounded::<3>(&w, text)?;
            rotation_from_z(&unit(&w, vec3(v), "the z axis")?)
        }
    })
}

/// A `<body>` (or `<frame>`) child element to place, with what it inherits.
struct Pending<'a, 'i> {
    node: Node<'a, 'i>,
    /// The link it hangs from.
    parent: String,
    /// Frames (`<frame>` elements) between that link and the element.
    frame: Pose,
    /// The `childclass` in force.
    class: usize,
}

/// What the walk collects.
struct Specs {
    links: Vec<LinkSpec>,
    joints: Vec<JointSpec>,
    bodies: usize,
    joint_ids: usize,
    sites: usize,
    /// The named bodies (MuJoCo lets a site share a body's name; kinserve's frames
    /// are one namespace, so such a site is the frame `<name>__site`).
    body_names: std::collections::HashSet<String>,
}

/// Parses an MJCF document into a validated model.
///
/// Supported: `<worldbody>` with nested `<body>`s, `hinge` and `slide` joints (with
/// `range`, `limited`, `actuatorfrcrange` as the effort limit), `<site>`s, `<frame>`s,
/// `<default>` classes, `<compiler angle eulerseq autolimits>`, `ball` joints and
/// `free` joints (`<freejoint>`; see `free_joint` and `joint` for their q and
/// velocity: MuJoCo's qpos and qvel). Refused with an error naming the element:
/// `<include>`, unlimited `slide` joints, two orientation specifiers on one element.
///
/// Masses come from `<inertial mass pos>` only: a body without one weighs 0 here
/// (MuJoCo would infer its mass from its geoms), and with `<compiler
/// inertiafromgeom="true">` every mass is 0, since MuJoCo then ignores `<inertial>`.
/// `<asset>`, `<actuator>`, `<sensor>`, `<tendon>`, `<equality>`, `<contact>`, geoms
/// and the rest are ignored (an `<equality><joint>` coupling is not applied: both
/// joints stay in q).
pub fn parse_mjcf(text: &str) -> Result<RobotModel> {
    parse_mjcf_with(text, &LoadOptions::default())
}

/// [`parse_mjcf`] with load options: `floating_base` is refused (the root of an MJCF
/// model is the world; a floating body has a `<freejoint>`).
pub fn parse_mjcf_with(text: &str, options: &LoadOptions) -> Result<RobotModel> {
    if options.floating_base {
        return Err(err(
            "floating_base is for URDF models: in MJCF the root is the world body; give the \
             floating body a <freejoint/> instead",
        ));
    }
    let opts = ParsingOptions {
        allow_dtd: false,
        nodes_limit: MAX_NODES,
        ..ParsingOptions::default()
    };
    let doc = Document::parse_with_options(text, opts).map_err(|e| err(format!("XML: {e}")))?;
    let root = doc.root_element();
    if root.tag_name().name() != "mujoco" {
        return Err(err(format!(
            "the root element is <{}>, expected <mujoco>",
            root.tag_name().name()
        )));
    }
    if let Some(inc) = root
        .descendants()
        .find(|n| n.is_element() && n.tag_name().name() == "include")
    {
        return Err(err(format!(
            "<include file=\"{}\">: kinserve never opens other files; inline it first (e.g. with \
             MuJoCo's mj_saveLastXML: python -c 'import mujoco; m = mujoco.MjModel.from_xml_path(\
             \"model.xml\"); mujoco.mj_saveLastXML(\"flat.xml\", m)')",
            inc.attribute("file").unwrap_or_default()
        )));
    }
    let name = root
        .attribute("model")
        .filter(|s| !s.trim().is_empty())
        .unwrap_or("MuJoCo Model");
    let compiler = Compiler::read(root)?;
    let classes = Classes::read(root)?;
    let worlds: Vec<Node> = root
        .children()
        .filter(|n| n.is_element() && n.tag_name().name() == "worldbody")
        .collect();
    if worlds.is_empty() {
        return Err(err("the document has no <worldbody>"));
    }
    let mut s = Specs {
        links: vec![LinkSpec {
            name: WORLD.to_string(),
            mass: 0.0,
            com: Vector3::zeros(),
        }],
        joints: Vec::new(),
        bodies: 1,
        joint_ids: 0,
        sites: 0,
        body_names: worlds
            .iter()
            .flat_map(|w| w.descendants())
            .filter(|n| n.is_element() && n.tag_name().name() == "body")
            .filter_map(|n| n.attribute("name"))
            .map(str::to_string)
            .collect(),
    };
    // The world body: its sites (fixed frames of the base), then its bodies; no joints.
    let mut stack = Vec::new();
    for w in &worlds {
        if let Some(j) = w
            .children()
            .find(|n| n.is_element() && matches!(n.tag_name().name(), "joint" | "freejoint"))
        {
            return Err(err(format!(
                "<worldbody> has a <{}>: the world body cannot move",
                j.tag_name().name()
            )));
        }
        let mut children = Vec::new();
        expand(
            *w,
            WORLD,
            Pose::IDENTITY,
            0,
            &classes,
            &compiler,
            &mut children,
        )?;
        add_sites(&children, &classes, &compiler, &mut s)?;
        stack.extend(
            children
                .into_iter()
                .filter(|p| p.node.tag_name().name() == "body"),
        );
    }
    // Pre-order walk, children in document order: the order of MuJoCo's body ids.
    stack.reverse();
    while let Some(p) = stack.pop() {
        let children = body(p, &classes, &compiler, &mut s)?;
        stack.extend(children.into_iter().rev());
    }
    build_model(name, s.links, s.joints)
}

/// The `<body>` and `<site>` children of `node`, looking through `<frame>`s (whose
/// placements and `childclass` they inherit), in document order.
fn expand<'a, 'i>(
    node: Node<'a, 'i>,
    parent: &str,
    frame: Pose,
    class: usize,
    classes: &Classes<'a, 'i>,
    c: &Compiler,
    out: &mut Vec<Pending<'a, 'i>>,
) -> Result<()> {
    // (element, frame pose, class) of the frames still to open.
    let mut todo = vec![(node, frame, class)];
    while let Some((n, f, k)) = todo.pop() {
        for ch in n.children().filter(|e| e.is_element()) {
            match ch.tag_name().name() {
                "body" | "site" => out.push(Pending {
                    node: ch,
                    parent: parent.to_string(),
                    frame: f,
                    class: k,
                }),
                "frame" => {
                    let what = format!("<frame> in `{parent}`");
                    if let Some(j) = ch.children().find(|e| {
                        e.is_element() && matches!(e.tag_name().name(), "joint" | "freejoint")
                    }) {
                        return Err(err(format!(
                            "{what} has a <{}>: joints belong in a <body>",
                            j.tag_name().name()
                        )));
                    }
                    let place = f.mul(&Resolved::own(ch).pose(&what, c)?);
                    todo.push((ch, place, classes.class_of(ch, "childclass", &what, k)?));
                }
                _ => {}
            }
        }
    }
    // Document order (a frame's elements were collected after its siblings').
    out.sort_by_key(|p| p.node.range().start);
    Ok(())
}

/// The sites among `items`: fixed frames of their link.
fn add_sites(items: &[Pending], classes: &Classes, c: &Compiler, s: &mut Specs) -> Result<()> {
    for p in items.iter().filter(|p| p.node.tag_name().name() == "site") {
        let id = s.sites;
        s.sites += 1;
        let name = match p.node.attribute("name").filter(|n| !n.is_empty()) {
            Some(n) if s.body_names.contains(n) => format!("{n}__site"),
            Some(n) => n.to_string(),
            None => format!("site{id}"),
        };
        let what = format!("site `{name}`");
        let class = classes.class_of(p.node, "class", &what, p.class)?;
        let r = Resolved::new(p.node, class, classes);
        let pose = match r.get("fromto") {
            // A segment: the site sits at its middle with z along it.
            Some(t) => {
                let v = bounded::<6>(&format!("{what} `fromto`"), t)?;
                let (a, b) = (
                    Vector3::new(v[0], v[1], v[2]),
                    Vector3::new(v[3], v[4], v[5]),
                );
                let d = b - a;
                let rot = if d.norm() < MIN_NORM {
                    Matrix3::identity()
                } else {
                    rotation_from_z(&d.normalize())
                };
                Pose::new(rot, (a + b) * 0.5)
            }
            None => r.pose(&what, c)?,
        };
        s.links.push(LinkSpec {
            name: name.clone(),
            mass: 0.0,
            com: Vector3::zeros(),
        });
        s.joints.push(fixed(
            format!("{name}__site"),
            &p.parent,
            &name,
            p.frame.mul(&pose),
        ));
    }
    Ok(())
}

fn fixed(name: String, parent: &str, child: &str, origin: Pose) -> JointSpec {
    JointSpec {
        name,
        kind: JointSpecKind::Fixed,
        parent: parent.to_string(),
        child: child.to_string(),
        origin,
        axis: Vector3::z(),
        after: Pose::IDENTITY,
        lower: 0.0,
        upper: 0.0,
        velocity: None,
        effort: None,
        mimic: None,
    }
}

/// One `<body>`: its link (and the links between its joints), its joints, its sites;
/// returns its child bodies.
fn body<'a, 'i>(
    p: Pending<'a, 'i>,
    classes: &Classes<'a, 'i>,
    c: &Compiler,
    s: &mut Specs,
) -> Result<Vec<Pending<'a, 'i>>> {
    let node = p.node;
    let id = s.bodies;
    s.bodies += 1;
    let name = match node.attribute("name").filter(|n| !n.is_empty()) {
        Some(n) => n.to_string(),
        None => format!("body{id}"),
    };
    let what = format!("body `{name}`");
    let class = classes.class_of(node, "childclass", &what, p.class)?;
    let placement = p.frame.mul(&Resolved::own(node).pose(&what, c)?);

    // Joints, in document order.
    let mut moving = Vec::new();
    for j in node.children().filter(|e| e.is_element()) {
        match j.tag_name().name() {
            "freejoint" => {
                let jid = s.joint_ids;
                s.joint_ids += 1;
                moving.push(free_joint(joint_name(j, jid)));
            }
            "joint" => {
                let jid = s.joint_ids;
                s.joint_ids += 1;
                moving.push(joint(j, joint_name(j, jid), class, classes, c)?);
            }
            _ => {}
        }
    }

    // Mass.
    let (mass, com) = match node
        .children()
        .find(|e| e.is_element() && e.tag_name().name() == "inertial")
    {
        None => (0.0, Vector3::zeros()),
        Some(i) => {
            let w = format!("{what} <inertial>");
            let mass = match i.attribute("mass") {
                Some(t) => bounded::<1>(&format!("{w} `mass`"), t)?[0],
                None => return Err(err(format!("{w} has no `mass` attribute"))),
            };
            if mass < 0.0 {
                return Err(err(format!("{w}: negative mass {mass}")));
            }
            let com = match i.attribute("pos") {
                Some(t) => vec3(bounded::<3>(&format!("{w} `pos`"), t)?),
                None => return Err(err(format!("{w} has no `pos` attribute"))),
            };
            if c.inertia_from_geom {
                (0.0, Vector3::zeros())
            } else {
                (mass, com)
            }
        }
    };

    // A free joint: the body's only joint, in a child of the world; its q is the body
    // frame's pose in the world (MuJoCo's qpos), so the body's own pos/quat (MuJoCo's
    // qpos0) do not enter the placement.
    if let Some(f) = moving
        .iter_mut()
        .find(|j| j.kind == JointSpecKind::Floating)
    {
        if p.parent != WORLD {
            return Err(err(format!(
                "joint `{}`: a free joint must be in a child of <worldbody> (MuJoCo's rule), \
                 not in a child of `{}`",
                f.name, p.parent
            )));
        }
        f.origin = Pose::IDENTITY;
    }
    if moving.len() > 1 && moving.iter().any(|j| j.kind == JointSpecKind::Floating) {
        return Err(err(format!(
            "{what}: a free joint must be the body's only joint (MuJoCo's rule)"
        )));
    }
    let free = moving
        .first()
        .is_some_and(|j| j.kind == JointSpecKind::Floating);
    // The chain parent → [joint 1] → body__j1 → … → [joint k] → body.
    let k = moving.len();
    let mut parent = p.parent.clone();
    if k == 0 {
        s.joints
            .push(fixed(format!("{name}__fixed"), &parent, &name, placement));
    }
    for (i, mut j) in moving.into_iter().enumerate() {
        let child = if i + 1 == k {
            name.clone()
        } else {
            format!("{name}__j{}", i + 1)
        };
        if i == 0 && !free {
            j.origin = placement.mul(&j.origin);
        }
        j.parent = parent.clone();
        j.child = child.clone();
        if i + 1 < k {
            s.links.push(LinkSpec {
                name: child.clone(),
                mass: 0.0,
                com: Vector3::zeros(),
            });
        }
        parent = child;
        s.joints.push(j);
    }
    s.links.push(LinkSpec {
        name: name.clone(),
        mass,
        com,
    });

    let mut children = Vec::new();
    expand(
        node,
        &name,
        Pose::IDENTITY,
        class,
        classes,
        c,
        &mut children,
    )?;
    add_sites(&children, classes, c, s)?;
    Ok(children
        .into_iter()
        .filter(|p| p.node.tag_name().name() == "body")
        .collect())
}

fn joint_name(j: Node, id: usize) -> String {
    match j.attribute("name").filter(|n| !n.is_empty()) {
        Some(n) => n.to_string(),
        None => format!("joint{id}"),
    }
}

/// A free joint (`<freejoint>`, `<joint type="free">`): a free-flyer, q
/// `[x, y, z, qw, qx, qy, qz]` = MuJoCo's qpos (the body frame's pose in the world),
/// velocity `[vx, vy, vz, wx, wy, wz]` = MuJoCo's qvel (linear in world axes, angular
/// in the body's). The caller checks MuJoCo's rules (a child of the world, the only
/// joint) and sets the links.
fn free_joint(name: String) -> JointSpec {
    JointSpec {
        name,
        kind: JointSpecKind::Floating,
        parent: String::new(),
        child: String::new(),
        origin: Pose::IDENTITY,
        axis: Vector3::z(),
        after: Pose::IDENTITY,
        lower: f64::NEG_INFINITY,
        upper: f64::INFINITY,
        velocity: None,
        effort: None,
        mimic: None,
    }
}

/// A `<joint>` (hinge, slide, ball or free) as a spec in its body's frame: origin
/// T(pos), axis, after T(−pos); the caller sets the links and prepends the body's
/// placement. A ball's q is MuJoCo's qpos quaternion `[qw, qx, qy, qz]` (the rotation
/// of the body about the joint's `pos`, in the body's axes), its velocity MuJoCo's
/// qvel (angular velocity in the body's axes); its `axis` is ignored and its `range`
/// (MuJoCo's largest rotation angle, a cone limit) is not kept: kinserve's limits are
/// per coordinate and a ball has none.
fn joint(
    node: Node,
    name: String,
    inherited: usize,
    classes: &Classes,
    c: &Compiler,
) -> Result<JointSpec> {
    let what = format!("joint `{name}`");
    let class = classes.class_of(node, "class", &what, inherited)?;
    let r = Resolved::new(node, class, classes);
    let hinge = match r.get("type").unwrap_or("hinge") {
        "hinge" => true,
        "slide" => false,
        "free" => return Ok(free_joint(name)),
        "ball" => {
            let pos = match r.get("pos") {
                Some(t) => vec3(bounded::<3>(&format!("{what} `pos`"), t)?),
                None => Vector3::zeros(),
            };
            return Ok(JointSpec {
                kind: JointSpecKind::Ball,
                origin: Pose::new(Matrix3::identity(), pos),
                after: Pose::new(Matrix3::identity(), -pos),
                ..free_joint(name)
            });
        }
        other => {
            return Err(err(format!(
                "{what} `type`: unknown joint type `{other}` (MJCF has hinge, slide, ball, free)"
            )));
        }
    };
    let pos = match r.get("pos") {
        Some(t) => vec3(bounded::<3>(&format!("{what} `pos`"), t)?),
        None => Vector3::zeros(),
    };
    let axis = match r.get("axis") {
        Some(t) => unit(
            &format!("{what} `axis`"),
            vec3(bounded::<3>(&format!("{what} `axis`"), t)?),
            "the axis",
        )?,
        None => Vector3::z(),
    };
    // kinserve's q is MuJoCo's qpos − ref (the joint's displacement from the model's
    // pose); the range is shifted by ref to stay a range of q.
    let unit_of = |v: f64| if hinge { c.angle(v) } else { v };
    let reference = match r.get("ref") {
        Some(t) => unit_of(bounded::<1>(&format!("{what} `ref`"), t)?[0]),
        None => 0.0,
    };
    let range = match r.get("range") {
        Some(t) => {
            let v = numbers::<2>(&format!("{what} `range`"), t)?;
            [unit_of(v[0]), unit_of(v[1])]
        }
        None => [0.0, 0.0],
    };
    let has_range = !(range[0] == 0.0 && range[1] == 0.0);
    let is_limited = resolve_limited(
        &what,
        "limited",
        "range",
        limited(&format!("{what} `limited`"), r.get("limited"))?,
        has_range,
        c,
    )?;
    if is_limited && range[0] >= range[1] {
        return Err(err(format!(
            "{what} `range`: lower {} must be below upper {}",
            range[0], range[1]
        )));
    }
    let frc = match r.get("actuatorfrcrange") {
        Some(t) => numbers::<2>(&format!("{what} `actuatorfrcrange`"), t)?,
        None => [0.0, 0.0],
    };
    let frc_limited = resolve_limited(
        &what,
        "actuatorfrclimited",
        "actuatorfrcrange",
        limited(
            &format!("{what} `actuatorfrclimited`"),
            r.get("actuatorfrclimited"),
        )?,
        !(frc[0] == 0.0 && frc[1] == 0.0),
        c,
    )?;
    // kinserve's effort limit is symmetric: |τ| ≤ the smaller bound.
    let effort = (frc_limited && frc[0] < 0.0 && frc[1] > 0.0).then(|| (-frc[0]).min(frc[1]));
    let kind = match (hinge, is_limited) {
        (true, true) => JointSpecKind::Revolute,
        (true, false) => JointSpecKind::Continuous,
        (false, _) => JointSpecKind::Prismatic,
    };
    let (lower, upper) = if is_limited {
        (range[0] - reference, range[1] - reference)
    } else {
        (f64::NEG_INFINITY, f64::INFINITY)
    };
    Ok(JointSpec {
        name,
        kind,
        parent: String::new(),
        child: String::new(),
        origin: Pose::new(Matrix3::identity(), pos),
        axis,
        after: Pose::new(Matrix3::identity(), -pos),
        lower,
        upper,
        velocity: None,
        effort,
        mimic: None,
    })
}

/// MuJoCo's rule: `auto` is "limited iff the range is given" under `autolimits`;
/// without it, a range needs an explicit `limited`.
fn resolve_limited(
    what: &str,
    attr: &str,
    range: &str,
    l: Limited,
    has_range: bool,
    c: &Compiler,
) -> Result<bool> {
    match l {
        Limited::True => Ok(true),
        Limited::False => Ok(false),
        Limited::Auto if c.autolimits => Ok(has_range),
        Limited::Auto if has_range => Err(err(format!(
            "{what} has `{range}` but no `{attr}`, and <compiler autolimits=\"false\">: give \
             `{attr}=\"true\"` or `\"false\"`"
        ))),
        Limited::Auto => Ok(false),
    }
}

#[cfg(test)]
mod tests {
    use std::f64::consts::FRAC_PI_2;

    use super::*;

    /// A model whose body `b` (on one hinge about z) carries `attrs`, with `head`
    /// before the worldbody.
    fn one_body(head: &str, attrs: &str) -> String {
        format!(
            r#"<mujoco model="t">{head}<worldbody>
              <body name="b" {attrs}><joint name="j"/></body></worldbody></mujoco>"#
        )
    }

    fn pose_at(text: &str, frame: &str, q: &[f64]) -> Pose {
        let m = parse_mjcf(text).unwrap_or_else(|e| panic!("{e}\n{text}"));
        m.reference_pose(q, m.frame_id(frame).expect("frame"))
    }

    fn rot(axis: Vector3<f64>, angle: f64) -> Matrix3<f64> {
        *Rotation3::from_axis_angle(&Unit::new_normalize(axis), angle).matrix()
    }

    fn assert_close(a: &Matrix3<f64>, b: &Matrix3<f64>, what: &str) {
        assert!((a - b).amax() < 1e-12, "{what}: {a} vs {b}");
    }

    fn rot_of(head: &str, attrs: &str) -> Matrix3<f64> {
        pose_at(&one_body(head, attrs), "b", &[0.0]).rot
    }

    fn refused(text: &str, needles: &[&str]) {
        let e = parse_mjcf(text).expect_err("must be refused");
        let s = e.to_string();
        for n in needles {
            assert!(s.contains(n), "`{n}` not in: {s}");
        }
    }

    #[test]
    fn orientation_specifiers() {
        let (x, y, z) = (Vector3::x(), Vector3::y(), Vector3::z());
        // quat (w x y z), normalised: a quarter turn about z.
        assert_close(&rot_of("", r#"quat="2 0 0 2""#), &rot(z, FRAC_PI_2), "quat");
        // axisangle, in degrees by default.
        assert_close(
            &rot_of("", r#"axisangle="0 0 3 90""#),
            &rot(z, FRAC_PI_2),
            "axisangle",
        );
        // xyaxes: x' = y, y' = −x (y given off-orthogonal: Gram-Schmidt keeps its
        // part normal to x).
        assert_close(
            &rot_of("", r#"xyaxes="0 2 0 -1 5 0""#),
            &rot(z, FRAC_PI_2),
            "xyaxes",
        );
        // zaxis: the smallest rotation taking z to x is a quarter turn about y; −z: a
        // half turn about x.
        assert_close(
            &rot_of("", r#"zaxis="3 0 0""#),
            &rot(y, FRAC_PI_2),
            "zaxis x",
        );
        assert_close(&rot_of("", r#"zaxis="0 0 -1""#), &rot(x, PI), "zaxis -z");
        // euler, default sequence xyz (rotating axes): Rx(a) Ry(b) Rz(c).
        let (a, b, c) = (30f64.to_radians(), 45f64.to_radians(), 60f64.to_radians());
        let intrinsic = rot(x, a) * rot(y, b) * rot(z, c);
        let extrinsic = rot(z, c) * rot(y, b) * rot(x, a);
        assert_close(&rot_of("", r#"euler="30 45 60""#), &intrinsic, "euler xyz");
        assert_close(
            &rot_of(r#"<compiler eulerseq="XYZ"/>"#, r#"euler="30 45 60""#),
            &extrinsic,
            "euler XYZ",
        );
        assert!((intrinsic - extrinsic).amax() > 0.1);
        // A mixed sequence: z rotating, then fixed X, then rotating y.
        let mixed = rot(x, b) * rot(z, a) * rot(y, c);
        assert_close(
            &rot_of(r#"<compiler eulerseq="zXy"/>"#, r#"euler="30 45 60""#),
            &mixed,
            "euler zXy",
        );
        // Radians.
        assert_close(
            &rot_of(
                r#"<compiler angle="radian"/>"#,
                r#"euler="1.5707963267948966 0 0""#,
            ),
            &rot(x, FRAC_PI_2),
            "euler radian",
        );
        assert_close(
            &rot_of(r#"<compiler angle="radian"/>"#, r#"axisangle="1 0 0 0.5""#),
            &rot(x, 0.5),
            "axisangle radian",
        );
        // quat and xyaxes are never in degrees.
        assert_close(
            &rot_of(r#"<compiler angle="radian"/>"#, r#"quat="1 0 0 1""#),
            &rot(z, FRAC_PI_2),
            "quat radian",
        );
    }

    #[test]
    fn ranges_follow_the_angle_unit_and_autolimits() {
        let m = parse_mjcf(
            r#"<mujoco><worldbody><body><joint range="-90 45"/>
               <body><joint type="slide" range="-0.5 0.25"/><body><joint/></body></body>
               </body></worldbody></mujoco>"#,
        )
        .expect("mjcf");
        let j = &m.actuated;
        assert_eq!(m.joint_names(), ["joint0", "joint1", "joint2"]);
        assert_eq!(j[0].jtype, super::super::JointType::Revolute);
        assert!((j[0].lower + FRAC_PI_2).abs() < 1e-15 && (j[0].upper - PI / 4.0).abs() < 1e-15);
        // Slide ranges are metres whatever the angle unit.
        assert_eq!((j[1].lower, j[1].upper), (-0.5, 0.25));
        // No range: unlimited (continuous).
        assert_eq!(j[2].jtype, super::super::JointType::Continuous);
        assert_eq!(
            m.frame_names(),
            ["world", "body1", "body2", "body3"],
            "unnamed bodies are body<id>"
        );
        let radian = parse_mjcf(
            r#"<mujoco><compiler angle="radian"/><worldbody><body>
               <joint range="-1 2" limited="true" actuatorfrcrange="-5 7"/></body></worldbody></mujoco>"#,
        )
        .expect("mjcf");
        assert_eq!(
            (radian.actuated[0].lower, radian.actuated[0].upper),
            (-1.0, 2.0)
        );
        assert_eq!(radian.actuated[0].effort_limit, Some(5.0));
        assert_eq!(radian.actuated[0].velocity_limit, None);
        // limited="false" ignores the range; without autolimits a range needs `limited`.
        let off = parse_mjcf(
            r#"<mujoco><worldbody><body><joint range="-1 2" limited="false"/></body></worldbody></mujoco>"#,
        )
        .expect("mjcf");
        assert_eq!(off.actuated[0].jtype, super::super::JointType::Continuous);
        refused(
            r#"<mujoco><compiler autolimits="false"/><worldbody><body><joint name="k" range="-1 2"/>
               </body></worldbody></mujoco>"#,
            &["joint `k`", "limited"],
        );
        refused(
            r#"<mujoco><worldbody><body><joint name="k" range="2 1"/></body></worldbody></mujoco>"#,
            &["joint `k` `range`"],
        );
    }

    #[test]
    fn default_classes() {
        let text = r#"<mujoco>
          <default>
            <joint axis="1 0 0" range="-10 10"/>
            <default class="a">
              <joint axis="0 1 0"/>
              <default class="b"><joint range="-20 20"/></default>
            </default>
            <default class="c"><joint axis="0 0 1" actuatorfrcrange="-3 3"/></default>
          </default>
          <worldbody>
            <body name="b0"><joint name="main"/>
              <body name="b1" childclass="b"><joint name="child"/>
                <joint name="own" class="c" axis="1 1 0" range="-30 30"/>
                <body name="b2"><joint name="inherits"/></body>
              </body>
            </body>
          </worldbody></mujoco>"#;
        let m = parse_mjcf(text).expect("mjcf");
        let deg = |d: f64| d.to_radians();
        let lim: Vec<(f64, f64)> = m.actuated.iter().map(|j| (j.lower, j.upper)).collect();
        // main: the top-level default.
        assert_eq!(lim[0], (deg(-10.0), deg(10.0)));
        // childclass b: its range, its parent a's axis.
        assert_eq!(lim[1], (deg(-20.0), deg(20.0)));
        // Own class c and own attributes win over the class and the childclass.
        assert_eq!(lim[2], (deg(-30.0), deg(30.0)));
        assert_eq!(m.actuated[2].effort_limit, Some(3.0));
        // The childclass reaches nested bodies.
        assert_eq!(lim[3], (deg(-20.0), deg(20.0)));
        // Axes: main x, child (class a's) y, own (1 1 0)/√2, inherits y: check by FK.
        let q = [0.3, 0.0, 0.0, 0.0];
        assert_close(
            &pose_at(text, "b0", &q).rot,
            &rot(Vector3::x(), 0.3),
            "main axis",
        );
        let q = [0.0, 0.3, 0.0, 0.0];
        assert_close(
            &pose_at(text, "b1", &q).rot,
            &rot(Vector3::y(), 0.3),
            "childclass axis",
        );
        let q = [0.0, 0.0, 0.3, 0.0];
        assert_close(
            &pose_at(text, "b1", &q).rot,
            &rot(Vector3::new(1.0, 1.0, 0.0), 0.3),
            "own axis",
        );
        let q = [0.0, 0.0, 0.0, 0.3];
        assert_close(
            &pose_at(text, "b2", &q).rot,
            &rot(Vector3::y(), 0.3),
            "nested axis",
        );
        refused(
            r#"<mujoco><worldbody><body><joint name="k" class="nope"/></body></worldbody></mujoco>"#,
            &["joint `k` `class`", "nope"],
        );
    }

    #[test]
    fn a_joint_off_the_body_origin() {
        // The body sits at (1, 0, 0) turned a quarter about z; its hinge about the body's
        // x axis passes through (0, 0.5, 0) in the body frame. By hand: body(q) =
        // P · T(p) · Rx(q) · T(−p), p = (0, 0.5, 0).
        let text = r#"<mujoco><worldbody>
            <body name="b" pos="1 0 0" euler="0 0 90">
              <joint name="j" pos="0 0.5 0" axis="1 0 0"/>
              <site name="s" pos="0 1 0"/></body></worldbody></mujoco>"#;
        let q = 0.7;
        let place = Pose::new(rot(Vector3::z(), FRAC_PI_2), Vector3::new(1.0, 0.0, 0.0));
        let p = Vector3::new(0.0, 0.5, 0.0);
        let expect = place
            .mul(&Pose::new(Matrix3::identity(), p))
            .mul(&Pose::new(rot(Vector3::x(), q), Vector3::zeros()))
            .mul(&Pose::new(Matrix3::identity(), -p));
        let got = pose_at(text, "b", &[q]);
        assert_close(&got.rot, &expect.rot, "rotation");
        assert!(
            (got.pos - expect.pos).amax() < 1e-12,
            "{} vs {}",
            got.pos,
            expect.pos
        );
        // The body origin moves on a circle of radius 0.5 about the axis: at q the
        // origin is at axis point + Rx(q)·(0, −0.5, 0), in the body's (turned) frame.
        let by_hand = Vector3::new(1.0, 0.0, 0.0)
            + rot(Vector3::z(), FRAC_PI_2)
                * (p + Vector3::new(0.0, -0.5 * q.cos(), -0.5 * q.sin()));
        assert!((got.pos - by_hand).amax() < 1e-12);
        // The site rides along.
        let s = pose_at(text, "s", &[q]);
        assert!((s.pos - expect.transform_point(&Vector3::new(0.0, 1.0, 0.0))).amax() < 1e-12);
    }

    #[test]
    fn two_joints_in_one_body() {
        let text = r#"<mujoco><worldbody><body name="b" pos="0 0 1">
              <joint name="j1" axis="0 0 1"/><joint name="j2" type="slide" axis="1 0 0"/>
              <inertial pos="0.1 0 0" mass="2"/></body></worldbody></mujoco>"#;
        let m = parse_mjcf(text).expect("mjcf");
        assert_eq!(m.joint_names(), ["j1", "j2"]);
        assert_eq!(m.frame_names(), ["world", "b__j1", "b"]);
        assert_eq!(m.total_mass, 2.0);
        // body(q) = T(0,0,1) · Rz(q1) · Tx(q2): the slide axis turned by the hinge.
        let (q1, q2) = (0.4, 0.3);
        let got = pose_at(text, "b", &[q1, q2]);
        assert_close(&got.rot, &rot(Vector3::z(), q1), "rotation");
        let want = Vector3::new(q2 * q1.cos(), q2 * q1.sin(), 1.0);
        assert!((got.pos - want).amax() < 1e-12, "{} vs {want}", got.pos);
    }

    #[test]
    fn frames_and_fromto_sites() {
        let text = r#"<mujoco><worldbody><frame pos="0 0 1" euler="0 0 90">
            <body name="b"><joint/><site name="s" fromto="0 0 0 2 0 0"/></body></frame>
            </worldbody></mujoco>"#;
        let b = pose_at(text, "b", &[0.0]);
        assert!((b.pos - Vector3::new(0.0, 0.0, 1.0)).amax() < 1e-15);
        assert_close(&b.rot, &rot(Vector3::z(), FRAC_PI_2), "frame");
        let s = pose_at(text, "s", &[0.0]);
        assert!((s.pos - Vector3::new(0.0, 1.0, 1.0)).amax() < 1e-12);
        // z of the site along the segment (body x = world y).
        assert!((s.rot.column(2) - Vector3::y()).amax() < 1e-12);
    }

    /// A free joint's q is the body's pose in the world (MuJoCo's qpos: the body's own
    /// pos/quat are only qpos0); a ball turns its body about the joint's `pos`.
    #[test]
    fn free_and_ball_joints() {
        let text = r#"<mujoco model="t"><worldbody>
              <body name="torso" pos="1 2 3" euler="0 0 90"><freejoint name="root"/>
                <body name="arm" pos="0 0 1"><joint name="sh" type="ball" pos="0 0 0.5"/>
                  <site name="tip" pos="0 0 1"/></body></body></worldbody></mujoco>"#;
        let m = parse_mjcf(text).expect("mjcf");
        assert_eq!(
            m.q_names(),
            [
                "root/x", "root/y", "root/z", "root/qw", "root/qx", "root/qy", "root/qz", "sh/qw",
                "sh/qx", "sh/qy", "sh/qz"
            ]
        );
        assert_eq!(
            m.v_names(),
            [
                "root/x", "root/y", "root/z", "root/wx", "root/wy", "root/wz", "sh/wx", "sh/wy",
                "sh/wz"
            ]
        );
        assert_eq!((m.nq(), m.nv()), (11, 9));
        let h = std::f64::consts::FRAC_1_SQRT_2;
        // Torso at (0.5, 0, 0) turned a quarter about z; the arm's ball a quarter about
        // its x: the tip (1 above the arm, the ball 0.5 above it) swings to -y of the
        // arm, which is +x of the world after the torso's turn.
        let q = [0.5, 0.0, 0.0, h, 0.0, 0.0, h, h, h, 0.0, 0.0];
        let torso = pose_at(text, "torso", &q);
        assert!((torso.pos - Vector3::new(0.5, 0.0, 0.0)).amax() < 1e-15);
        assert!((torso.rot - rot(Vector3::z(), FRAC_PI_2)).amax() < 1e-15);
        let tip = pose_at(text, "tip", &q);
        assert!(
            (tip.pos - Vector3::new(1.0, 0.0, 1.5)).amax() < 1e-15,
            "{}",
            tip.pos
        );
    }

    #[test]
    fn refusals_name_the_element() {
        refused(
            r#"<mujoco><include file="arm.xml"/><worldbody/></mujoco>"#,
            &[
                "<include file=\"arm.xml\">",
                "never opens",
                "mj_saveLastXML",
            ],
        );
        refused(
            r#"<mujoco><worldbody><body name="a"><joint name="h"/>
              <body name="b"><freejoint name="root"/></body></body></worldbody></mujoco>"#,
            &["joint `root`", "free joint", "child of <worldbody>", "`a`"],
        );
        refused(
            &one_body("", "").replace(
                r#"<joint name="j"/>"#,
                r#"<joint name="j" type="free"/><joint name="h"/>"#,
            ),
            &["body `b`", "the body's only joint"],
        );
        let e = parse_mjcf_with(
            &one_body("", ""),
            &LoadOptions {
                floating_base: true,
            },
        )
        .expect_err("floating_base is for URDF");
        assert!(e.to_string().contains("<freejoint/>"), "{e}");
        refused(
            &one_body("", "").replace(r#"<joint name="j"/>"#, r#"<joint name="j" type="screw"/>"#),
            &["joint `j` `type`", "screw"],
        );
        refused(
            &one_body("", r#"quat="1 0 0 0" euler="0 0 0""#),
            &["body `b`", "`quat`", "`euler`"],
        );
        refused(
            &one_body("", r#"quat="0 0 0 0""#),
            &["body `b` `quat`", "zero"],
        );
        refused(
            &one_body("", r#"pos="0 NaN 0""#),
            &["body `b` `pos`", "NaN"],
        );
        refused(
            &one_body("", r#"pos="0 1e10 0""#),
            &["body `b` `pos`", "1e9"],
        );
        refused(
            &one_body("", r#"xyaxes="1 0 0 2 0 0""#),
            &["body `b` `xyaxes`", "parallel"],
        );
        refused(
            &one_body("", "").replace(r#"<joint name="j"/>"#, r#"<joint name="j" axis="0 0 0"/>"#),
            &["joint `j` `axis`", "zero"],
        );
        refused(
            &one_body("", "").replace(r#"<joint name="j"/>"#, r#"<joint name="j" pos="inf 0 0"/>"#),
            &["joint `j` `pos`"],
        );
        refused(
            r#"<mujoco model="m"><option/></mujoco>"#,
            &["no <worldbody>"],
        );
        refused(r#"<robot name="r"/>"#, &["<robot>", "<mujoco>"]);
        refused(
            &one_body(r#"<compiler angle="grad"/>"#, ""),
            &["<compiler> `angle`", "grad"],
        );
        refused(
            &one_body(r#"<compiler eulerseq="xyw"/>"#, ""),
            &["`eulerseq`", "xyw"],
        );
        refused(
            &one_body("", "").replace("</body>", r#"<inertial pos="0 0 0" mass="-1"/></body>"#),
            &["body `b` <inertial>", "negative mass"],
        );
        refused(
            r#"<mujoco><worldbody><body><geom size="1"/></body></worldbody></mujoco>"#,
            &["no actuated joints"],
        );
    }

    #[test]
    fn a_site_named_like_a_body_gets_its_own_frame_name() {
        let m = parse_mjcf(
            r#"<mujoco><worldbody><body name="cup"><joint/><site name="cup"/><site/></body>
               </worldbody></mujoco>"#,
        )
        .expect("mjcf");
        assert_eq!(m.frame_names(), ["world", "cup", "cup__site", "site1"]);
    }

    #[test]
    fn masses_from_inertials_only() {
        let text = r#"<mujoco><worldbody><body name="b"><joint/>
            <inertial pos="0.5 0 0" mass="3" diaginertia="1 1 1"/><geom size="1" mass="7"/>
            <body name="c"><joint/><geom size="1"/></body></body></worldbody></mujoco>"#;
        assert_eq!(parse_mjcf(text).expect("mjcf").total_mass, 3.0);
        let from_geoms = text.replace(
            "<worldbody>",
            r#"<compiler inertiafromgeom="true"/><worldbody>"#,
        );
        assert_eq!(parse_mjcf(&from_geoms).expect("mjcf").total_mass, 0.0);
    }

    use std::f64::consts::PI;
}
