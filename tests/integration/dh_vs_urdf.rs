//! The DH table and the URDF of the same robot are the same model: for the bundled
//! pairs (planar 2R, UR5e, Panda) every frame present in both has the same pose, the
//! Jacobians agree column by column (mapped by joint name) and so do the gravity
//! torques — the two loaders (`model::dh`, `model::urdf`) and the one tree builder
//! must not disagree on conventions (standard vs modified DH, axis handling, masses).

use crate::common;

use std::collections::HashMap;

use common::{bundled, random_q, rng, robots_dir};
use kinserve::algo::jacobian::{Reference, frame_jacobian};
use kinserve::algo::statics::gravity_torque;
use kinserve::algo::{forward_kinematics, frame_pose};
use kinserve::model::urdf::parse_urdf;
use kinserve::{RobotModel, Workspace};
use nalgebra::{Matrix6xX, Vector3};

const SAMPLES: usize = 50;
const POSE_TOL: f64 = 1e-12;
const JAC_TOL: f64 = 1e-12;
const GRAVITY_TOL: f64 = 1e-10;

struct Pair {
    dh: &'static str,
    urdf: &'static str,
    /// Actuated joints of the URDF that the DH table does not have (set to 0).
    urdf_only_joints: &'static [&'static str],
    /// Frames that must be in both models.
    shared_frames: &'static [&'static str],
    /// DH frames the URDF may lack.
    optional_dh_frames: &'static [&'static str],
}

const PAIRS: [Pair; 3] = [
    Pair {
        dh: "planar_2r.dh.json",
        urdf: "planar_2r.urdf",
        urdf_only_joints: &[],
        shared_frames: &["base_link", "tip"],
        // DH frame 1 (the elbow, at the distal end of link 1); planar_2r.urdf has its
        // link1/link2 at the joints instead (robots/check_dh_urdf.py: OPTIONAL_DH_FRAMES).
        optional_dh_frames: &["elbow"],
    },
    Pair {
        dh: "ur5e.dh.json",
        urdf: "ur5e.urdf",
        urdf_only_joints: &[],
        shared_frames: &[
            "base_link",
            "link1",
            "link2",
            "link3",
            "link4",
            "link5",
            "link6",
            "tool0",
        ],
        optional_dh_frames: &[],
    },
    Pair {
        dh: "panda.dh.json",
        urdf: "panda.urdf",
        // The Franka Hand: panda_finger_joint2 mimics panda_finger_joint1 (not in q).
        urdf_only_joints: &["panda_finger_joint1"],
        shared_frames: &[
            "panda_link0",
            "panda_link1",
            "panda_link2",
            "panda_link3",
            "panda_link4",
            "panda_link5",
            "panda_link6",
            "panda_link7",
            "panda_link8",
        ],
        optional_dh_frames: &[],
    },
];

/// Column of each URDF joint in the DH q (`None` for URDF-only joints).
fn column_map(dh: &RobotModel, urdf: &RobotModel) -> Vec<Option<usize>> {
    let dh_index: HashMap<String, usize> = dh
        .joint_names()
        .into_iter()
        .enumerate()
        .map(|(i, n)| (n, i))
        .collect();
    urdf.joint_names()
        .iter()
        .map(|n| dh_index.get(n).copied())
        .collect()
}

/// The URDF configuration equal to the DH one (URDF-only joints at `extra`).
fn urdf_q(map: &[Option<usize>], q_dh: &[f64], extra: f64) -> Vec<f64> {
    map.iter().map(|c| c.map_or(extra, |i| q_dh[i])).collect()
}

fn shared_frames(dh: &RobotModel, urdf: &RobotModel) -> Vec<String> {
    dh.frame_names()
        .into_iter()
        .filter(|n| urdf.frame_id(n).is_ok())
        .collect()
}

#[test]
fn joint_names_types_and_limits_match() {
    for p in &PAIRS {
        let dh = bundled(p.dh);
        let urdf = bundled(p.urdf);
        let urdf_names = urdf.joint_names();
        let without_extra: Vec<String> = urdf_names
            .iter()
            .filter(|n| !p.urdf_only_joints.contains(&n.as_str()))
            .cloned()
            .collect();
        assert_eq!(
            dh.joint_names(),
            without_extra,
            "{}/{}: joint names (in q order) differ",
            p.dh,
            p.urdf
        );
        for extra in p.urdf_only_joints {
            assert!(
                urdf_names.iter().any(|n| n == extra),
                "{}: no {extra}",
                p.urdf
            );
        }
        let map = column_map(&dh, &urdf);
        for (u, c) in map.iter().enumerate() {
            let Some(d) = *c else { continue };
            let (a, b) = (&dh.actuated[d], &urdf.actuated[u]);
            assert_eq!(a.jtype, b.jtype, "{}: `{}` type", p.dh, a.name);
            assert_eq!(
                (a.lower, a.upper),
                (b.lower, b.upper),
                "{}: `{}` limits",
                p.dh,
                a.name
            );
        }
        // Frames: every required one is in both; the DH frames the URDF lacks are the
        // documented optional ones.
        let shared = shared_frames(&dh, &urdf);
        for f in p.shared_frames {
            assert!(
                shared.iter().any(|s| s == f),
                "{}: frame `{f}` not shared",
                p.dh
            );
        }
        for f in dh.frame_names() {
            assert!(
                urdf.frame_id(&f).is_ok() || p.optional_dh_frames.contains(&f.as_str()),
                "{}: DH frame `{f}` missing from {}",
                p.dh,
                p.urdf
            );
        }
        // The DH default (single tip) frame is shared: the Jacobian test uses it.
        let tip = &dh.frames[dh.default_frame().expect("DH has one tip")].name;
        assert!(
            shared.contains(tip),
            "{}: tip `{tip}` not in {}",
            p.dh,
            p.urdf
        );
    }
}

#[test]
fn poses_agree_on_every_shared_frame() {
    let mut r = rng(2024);
    for p in &PAIRS {
        let dh = bundled(p.dh);
        let urdf = bundled(p.urdf);
        let map = column_map(&dh, &urdf);
        let shared = shared_frames(&dh, &urdf);
        let ids: Vec<(usize, usize)> = shared
            .iter()
            .map(|n| (dh.frame_id(n).expect("dh"), urdf.frame_id(n).expect("urdf")))
            .collect();
        let (mut wd, mut wu) = (Workspace::new(&dh), Workspace::new(&urdf));
        let mut worst = 0.0f64;
        for s in 0..SAMPLES {
            let q = random_q(&dh, &mut r);
            let qu = urdf_q(&map, &q, 0.0);
            forward_kinematics(&dh, &mut wd, &q).expect("dh fk");
            forward_kinematics(&urdf, &mut wu, &qu).expect("urdf fk");
            for (name, &(fd, fu)) in shared.iter().zip(&ids) {
                let a = frame_pose(&dh, &wd, fd);
                let b = frame_pose(&urdf, &wu, fu);
                let d = (a.rot - b.rot).abs().max().max((a.pos - b.pos).abs().max());
                worst = worst.max(d);
                assert!(
                    d <= POSE_TOL,
                    "{}: frame `{name}` differs by {d:e} at sample {s}, q = {q:?}\nDH {a:?}\nURDF {b:?}",
                    p.dh
                );
            }
        }
        eprintln!(
            "{}: {} shared frames, worst pose difference {worst:e}",
            p.dh,
            shared.len()
        );
    }
}

fn jac(model: &RobotModel, ws: &Workspace, frame: usize, r: Reference) -> Matrix6xX<f64> {
    let mut j = Matrix6xX::zeros(model.dof());
    frame_jacobian(model, ws, frame, None, r, &mut j);
    j
}

#[test]
fn jacobians_agree_column_by_joint_name() {
    let mut r = rng(77);
    for p in &PAIRS {
        let dh = bundled(p.dh);
        let urdf = bundled(p.urdf);
        let map = column_map(&dh, &urdf);
        let tip = dh.frames[dh.default_frame().expect("one tip")].name.clone();
        let shared = shared_frames(&dh, &urdf);
        let (mut wd, mut wu) = (Workspace::new(&dh), Workspace::new(&urdf));
        let mut worst = 0.0f64;
        for s in 0..SAMPLES {
            let q = random_q(&dh, &mut r);
            let qu = urdf_q(&map, &q, 0.0);
            forward_kinematics(&dh, &mut wd, &q).expect("dh fk");
            forward_kinematics(&urdf, &mut wu, &qu).expect("urdf fk");
            // The common tip always, and (cheaply) every other shared frame too.
            for name in std::iter::once(&tip).chain(shared.iter().filter(|n| **n != tip)) {
                let (fd, fu) = (
                    dh.frame_id(name).expect("dh"),
                    urdf.frame_id(name).expect("urdf"),
                );
                for reference in [Reference::Base, Reference::Frame] {
                    let jd = jac(&dh, &wd, fd, reference);
                    let ju = jac(&urdf, &wu, fu, reference);
                    for (u, c) in map.iter().enumerate() {
                        let d = match c {
                            Some(i) => (jd.column(*i) - ju.column(u)).abs().max(),
                            // URDF-only joints (the Panda's fingers) move none of the
                            // arm frames: their column must be zero.
                            None => ju.column(u).abs().max(),
                        };
                        worst = worst.max(d);
                        assert!(
                            d <= JAC_TOL,
                            "{}: frame `{name}` {reference:?} column `{}` differs by {d:e} \
                             at sample {s}, q = {q:?}",
                            p.dh,
                            urdf.actuated[u].name
                        );
                    }
                }
            }
        }
        eprintln!("{}: tip `{tip}`, worst Jacobian difference {worst:e}", p.dh);
    }
}

fn gravity(model: &RobotModel, q: &[f64], g: &Vector3<f64>) -> Vec<f64> {
    let mut ws = Workspace::new(model);
    forward_kinematics(model, &mut ws, q).expect("fk");
    let mut tau = vec![0.0; model.dof()];
    gravity_torque(model, &mut ws, g, &mut tau);
    tau
}

/// Standard gravity and, to check that the masses sit at the same 3-D places (not
/// just the same heights), a few oblique gravity vectors.
fn gravities() -> Vec<Vector3<f64>> {
    vec![
        Vector3::new(0.0, 0.0, -9.81),
        Vector3::new(3.0, -4.0, 5.0),
        Vector3::new(-9.81, 0.0, 0.0),
        Vector3::new(0.0, 9.81, 0.0),
    ]
}

fn assert_gravity_agrees(label: &str, dh: &RobotModel, urdf: &RobotModel, seed: u64) {
    let mut r = rng(seed);
    let map = column_map(dh, urdf);
    let mut worst = 0.0f64;
    let mut largest = 0.0f64;
    for s in 0..SAMPLES {
        let q = random_q(dh, &mut r);
        let qu = urdf_q(&map, &q, 0.0);
        for g in gravities() {
            let td = gravity(dh, &q, &g);
            let tu = gravity(urdf, &qu, &g);
            largest = td.iter().fold(largest, |a, t| a.max(t.abs()));
            for (u, c) in map.iter().enumerate() {
                let Some(i) = *c else { continue };
                let d = (td[i] - tu[u]).abs();
                worst = worst.max(d);
                assert!(
                    d <= GRAVITY_TOL,
                    "{label}: gravity torque of `{}` differs by {d:e} (DH {}, URDF {}) at \
                     sample {s}, g = {g:?}, q = {q:?}",
                    urdf.actuated[u].name,
                    td[i],
                    tu[u]
                );
            }
        }
    }
    // Not vacuous: the torques compared are of the order of the robot's weight × reach.
    assert!(
        largest > 1.0,
        "{label}: largest gravity torque only {largest}"
    );
    eprintln!("{label}: worst gravity difference {worst:e} (largest torque {largest:.3})");
}

#[test]
fn gravity_torques_agree_where_the_masses_are_the_same() {
    // planar_2r and ur5e: the URDF has exactly the DH masses (helper links are
    // massless), so the torques agree everywhere.
    for (i, p) in PAIRS.iter().enumerate().take(2) {
        let dh = bundled(p.dh);
        let urdf = bundled(p.urdf);
        assert!(
            (dh.total_mass - urdf.total_mass).abs() < 1e-12,
            "{}: total mass {} vs {}",
            p.dh,
            dh.total_mass,
            urdf.total_mass
        );
        assert_gravity_agrees(p.dh, &dh, &urdf, 500 + i as u64);
    }
}

// ------------------------------------------------------------------ Panda: the hand

/// Links of panda.urdf that carry mass the DH table (arm only) does not have:
/// `panda_link0` sits on the base (it loads no joint), the hand and the two fingers
/// hang below the flange (they load every arm joint).
const PANDA_URDF_ONLY_BODIES: [&str; 4] = [
    "panda_link0",
    "panda_hand",
    "panda_leftfinger",
    "panda_rightfinger",
];

fn panda_urdf_text() -> String {
    std::fs::read_to_string(robots_dir().join("panda.urdf")).expect("panda.urdf")
}

/// (mass, centre of mass in the link frame) of a link's `<inertial>`, read from the
/// URDF text (so the numbers are not copied into this test).
fn inertial_of(text: &str, link: &str) -> (f64, Vector3<f64>) {
    let doc = roxmltree::Document::parse(text).expect("xml");
    let node = doc
        .descendants()
        .find(|n| n.has_tag_name("link") && n.attribute("name") == Some(link))
        .unwrap_or_else(|| panic!("no link `{link}`"));
    let inertial = node
        .children()
        .find(|n| n.has_tag_name("inertial"))
        .unwrap_or_else(|| panic!("`{link}` has no inertial"));
    let mass: f64 = inertial
        .children()
        .find(|n| n.has_tag_name("mass"))
        .and_then(|m| m.attribute("value"))
        .expect("mass")
        .parse()
        .expect("number");
    let xyz: Vec<f64> = inertial
        .children()
        .find(|n| n.has_tag_name("origin"))
        .and_then(|o| o.attribute("xyz"))
        .unwrap_or("0 0 0")
        .split_ascii_whitespace()
        .map(|t| t.parse().expect("number"))
        .collect();
    (mass, Vector3::new(xyz[0], xyz[1], xyz[2]))
}

/// The URDF text with the `<inertial>` of each link in `links` cut out.
fn without_inertials(text: &str, links: &[&str]) -> String {
    let doc = roxmltree::Document::parse(text).expect("xml");
    let mut cuts: Vec<std::ops::Range<usize>> = links
        .iter()
        .map(|l| {
            doc.descendants()
                .find(|n| n.has_tag_name("link") && n.attribute("name") == Some(l))
                .and_then(|n| n.children().find(|c| c.has_tag_name("inertial")))
                .unwrap_or_else(|| panic!("`{l}` has no inertial"))
                .range()
        })
        .collect();
    cuts.sort_by_key(|r| std::cmp::Reverse(r.start));
    let mut out = text.to_string();
    for r in cuts {
        out.replace_range(r, "");
    }
    out
}

#[test]
fn panda_gravity_agrees_without_the_hand_and_the_hand_explains_the_difference() {
    // panda.dh.json is the arm only; panda.urdf adds panda_link0's mass (on the base)
    // and the Franka Hand (hand + two fingers, below the flange). The kinematics agree
    // (tests above) but the full URDF's gravity torques include the hand's weight, so
    // they cannot equal the DH ones. We compare (1) the URDF with those inertials
    // removed: must agree to 1e-10, and (2) the full URDF: must equal the DH torques
    // plus exactly the hand's and fingers' point-mass contributions
    // −J_{v,c}ᵀ m g, computed independently from the URDF's frame Jacobians.
    let p = &PAIRS[2];
    let dh = bundled(p.dh);
    let full = bundled(p.urdf);
    let text = panda_urdf_text();
    let arm_only =
        parse_urdf(&without_inertials(&text, &PANDA_URDF_ONLY_BODIES)).expect("arm-only");
    assert_eq!(arm_only.joint_names(), full.joint_names());

    let bodies: Vec<(&str, f64, Vector3<f64>)> = PANDA_URDF_ONLY_BODIES
        .iter()
        .map(|l| {
            let (m, c) = inertial_of(&text, l);
            (*l, m, c)
        })
        .collect();
    let extra_mass: f64 = bodies.iter().map(|b| b.1).sum();
    assert!(
        (full.total_mass - (dh.total_mass + extra_mass)).abs() < 1e-12,
        "URDF mass {} = DH {} + hand/link0 {extra_mass}?",
        full.total_mass,
        dh.total_mass
    );
    assert!((arm_only.total_mass - dh.total_mass).abs() < 1e-12);

    // (1) Same masses → same torques.
    assert_gravity_agrees(
        "panda (URDF without hand/link0 inertials)",
        &dh,
        &arm_only,
        900,
    );

    // (2) The full URDF = DH + hand. Fingers at random openings this time (they move
    // the finger masses; the finger torque itself has no DH counterpart).
    let mut r = rng(901);
    let map = column_map(&dh, &full);
    let mut ws = Workspace::new(&full);
    let mut worst = 0.0f64;
    for s in 0..SAMPLES {
        let q = random_q(&dh, &mut r);
        let finger = 0.04 * (s as f64) / (SAMPLES as f64);
        let qu = urdf_q(&map, &q, finger);
        for g in gravities() {
            let td = gravity(&dh, &q, &g);
            let tu = gravity(&full, &qu, &g);
            forward_kinematics(&full, &mut ws, &qu).expect("fk");
            let mut hand = vec![0.0; full.dof()];
            for (link, m, c) in &bodies {
                let mut j = Matrix6xX::zeros(full.dof());
                let f = full.frame_id(link).expect("frame");
                frame_jacobian(&full, &ws, f, Some(c), Reference::Base, &mut j);
                for (k, t) in hand.iter_mut().enumerate() {
                    let jv = Vector3::new(j[(3, k)], j[(4, k)], j[(5, k)]);
                    *t -= m * jv.dot(&g);
                }
            }
            for (u, col) in map.iter().enumerate() {
                let expect = col.map_or(0.0, |i| td[i]) + hand[u];
                let d = (tu[u] - expect).abs();
                worst = worst.max(d);
                assert!(
                    d <= GRAVITY_TOL,
                    "panda: `{}` URDF {} vs DH + hand {expect} (hand part {}), sample {s}, g = {g:?}",
                    full.actuated[u].name,
                    tu[u],
                    hand[u]
                );
            }
            // The hand is not negligible: at least one arm joint feels it.
            assert!(
                hand.iter().any(|t| t.abs() > 1e-3),
                "hand contribution {hand:?}"
            );
        }
    }
    eprintln!("panda full URDF vs DH + hand: worst {worst:e}");
}
