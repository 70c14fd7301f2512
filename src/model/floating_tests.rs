//! Floating bases, ball and planar joints in the model: the expansion, names, sizes,
//! the load option, and the configuration helpers (`integrate`, `difference`).
//! (Model tests use [`RobotModel::reference_pose`], never `algo`.)

use nalgebra::{Matrix3, Rotation3, Unit, UnitQuaternion, Vector3};

use super::urdf::{parse_urdf, parse_urdf_with};
use super::{JointType, LoadOptions, RobotModel};
use crate::math::Pose;

/// A torso with a hip (revolute) to a thigh, a knee (prismatic) to a shin, a mimic of
/// the hip, a planar joint to a sled and a floating joint to a free body.
pub(crate) const FLOATING_URDF: &str = r#"<robot name="fb">
  <link name="torso"><inertial><origin xyz="0.05 -0.02 0.1"/><mass value="3.0"/></inertial></link>
  <link name="thigh"><inertial><origin xyz="0.0 0.01 -0.2"/><mass value="1.2"/></inertial></link>
  <link name="shin"><inertial><origin xyz="0.02 0.0 -0.15"/><mass value="0.7"/></inertial></link>
  <link name="flap"><inertial><origin xyz="0.1 0.0 0.0"/><mass value="0.3"/></inertial></link>
  <link name="sled"><inertial><origin xyz="0.03 0.04 0.0"/><mass value="0.9"/></inertial></link>
  <link name="drone"><inertial><origin xyz="-0.02 0.05 0.01"/><mass value="0.4"/></inertial></link>
  <link name="tool"/>
  <joint name="hip" type="revolute"><parent link="torso"/><child link="thigh"/>
    <origin xyz="0.1 0.1 -0.05" rpy="0.2 0.1 0"/><axis xyz="0 1 0"/><limit lower="-2" upper="2"/></joint>
  <joint name="knee" type="prismatic"><parent link="thigh"/><child link="shin"/>
    <origin xyz="0 0 -0.3"/><axis xyz="0 0.6 0.8"/><limit lower="-0.1" upper="0.1"/></joint>
  <joint name="flap_joint" type="revolute"><parent link="thigh"/><child link="flap"/>
    <origin xyz="0.05 0 0" rpy="0 0.3 0"/><axis xyz="1 0 0"/><limit lower="-3" upper="3"/>
    <mimic joint="hip" multiplier="-0.5" offset="0.1"/></joint>
  <joint name="slide" type="planar"><parent link="torso"/><child link="sled"/>
    <origin xyz="-0.1 0.2 0.3" rpy="0.3 -0.2 0.5"/><axis xyz="0 0 1"/></joint>
  <joint name="fly" type="floating"><parent link="shin"/><child link="drone"/>
    <origin xyz="0.0 0.1 -0.1" rpy="0.1 0.2 0.3"/></joint>
  <joint name="tool_joint" type="fixed"><parent link="drone"/><child link="tool"/>
    <origin xyz="0.1 0.2 0.3" rpy="-0.4 0.2 0.1"/></joint>
</robot>"#;

/// [`FLOATING_URDF`] with a free-flyer base.
pub(crate) fn floating_model() -> RobotModel {
    parse_urdf_with(
        FLOATING_URDF,
        &LoadOptions {
            floating_base: true,
        },
    )
    .expect("urdf")
}

/// A deterministic configuration of `model` (random quaternions, normalised) for
/// sample `k`.
pub(crate) fn sample_q(model: &RobotModel, k: usize) -> Vec<f64> {
    let mut q: Vec<f64> = (0..model.nq())
        .map(|i| ((k * 7 + i * 3) as f64 * 0.731).sin() * 1.5)
        .collect();
    model.normalize_quaternions(&mut q);
    q
}

/// A deterministic velocity (nv values) for sample `k`.
pub(crate) fn sample_v(model: &RobotModel, k: usize) -> Vec<f64> {
    (0..model.nv())
        .map(|i| ((k * 5 + i * 11) as f64 * 0.377).cos() * 1.2)
        .collect()
}

fn quat(w: &[f64]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w[0], w[1], w[2], w[3]))
}

fn rot_of(w: &[f64]) -> Matrix3<f64> {
    *quat(w).to_rotation_matrix().matrix()
}

#[test]
fn names_sizes_and_indices() {
    let m = floating_model();
    assert_eq!(
        m.q_names(),
        [
            "root_joint/x",
            "root_joint/y",
            "root_joint/z",
            "root_joint/qw",
            "root_joint/qx",
            "root_joint/qy",
            "root_joint/qz",
            "hip",
            "knee",
            "fly/x",
            "fly/y",
            "fly/z",
            "fly/qw",
            "fly/qx",
            "fly/qy",
            "fly/qz",
            "slide/x",
            "slide/y",
            "slide/theta",
        ]
    );
    assert_eq!(
        m.v_names(),
        [
            "root_joint/x",
            "root_joint/y",
            "root_joint/z",
            "root_joint/wx",
            "root_joint/wy",
            "root_joint/wz",
            "hip",
            "knee",
            "fly/x",
            "fly/y",
            "fly/z",
            "fly/wx",
            "fly/wy",
            "fly/wz",
            "slide/x",
            "slide/y",
            "slide/theta",
        ]
    );
    assert_eq!((m.nq(), m.nv(), m.dof()), (19, 17, 13));
    assert!(m.has_ball());
    assert_eq!(m.first_ball(), Some("root_joint"));
    assert_eq!(m.frames[0].name, "world");
    assert_eq!(m.frames[1].name, "torso");
    // Indices: each actuated joint starts where the one before ends.
    let (mut iq, mut iv) = (0, 0);
    for a in &m.actuated {
        assert_eq!((a.q_index, a.v_index), (iq, iv), "{}", a.name);
        iq += a.jtype.nq();
        iv += a.jtype.nv();
        if a.jtype != JointType::Ball && a.jtype != JointType::Revolute {
            assert!(a.lower == f64::NEG_INFINITY || a.name == "knee");
        }
    }
    // The mimic joint takes its master's indices.
    let flap = m
        .joints
        .iter()
        .find(|j| j.name == "flap_joint")
        .expect("flap");
    let hip = m.joints.iter().find(|j| j.name == "hip").expect("hip");
    assert!(flap.mimic && (flap.q_index, flap.v_index) == (hip.q_index, hip.v_index));
    assert_eq!(m.middle_q()[..8], [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0]);
    assert_eq!(m.middle_q()[12..16], [1.0, 0.0, 0.0, 0.0]);
    // The planar's rotation is continuous; its translations and the free-flyers' are
    // unlimited prismatic joints.
    let theta = m
        .actuated
        .iter()
        .find(|a| a.name == "slide/theta")
        .expect("θ");
    assert_eq!(theta.jtype, JointType::Continuous);
    // Without the option the same URDF has no free-flyer.
    let fixed = parse_urdf(FLOATING_URDF).expect("urdf");
    assert_eq!((fixed.nq(), fixed.nv()), (12, 11));
    assert_eq!(fixed.frames[0].name, "torso");
}

/// The meaning of q: the free-flyer puts the root link at (p, R(quat)); the inner
/// floating joint puts its child at origin · (p, R(quat)); the planar joint at
/// origin · T(x, y, 0) · Rz(θ) (axis z).
#[test]
fn configurations_place_the_links() {
    let m = floating_model();
    let fixed = parse_urdf(FLOATING_URDF).expect("urdf");
    for k in 0..5 {
        let q = sample_q(&m, k);
        let base = Pose::new(rot_of(&q[3..7]), Vector3::new(q[0], q[1], q[2]));
        let torso = m.reference_pose(&q, m.frame_id("torso").expect("torso"));
        assert!((torso.rot - base.rot).amax() < 1e-15 && (torso.pos - base.pos).amax() < 1e-15);
        // Every other frame is the fixed-base model's, moved by the base.
        for f in 1..m.frames.len() {
            let name = &m.frames[f].name;
            let want = base.mul(&fixed.reference_pose(&q[7..], fixed.frame_id(name).expect("f")));
            let got = m.reference_pose(&q, f);
            let e = (got.rot - want.rot).amax().max((got.pos - want.pos).amax());
            assert!(e < 1e-14, "{name}: {e:e}");
        }
        let qf = &q[7..];
        let shin = fixed.reference_pose(qf, fixed.frame_id("shin").expect("shin"));
        let origin = Pose::from_xyz_rpy([0.0, 0.1, -0.1], [0.1, 0.2, 0.3]);
        let motion = Pose::new(rot_of(&qf[5..9]), Vector3::new(qf[2], qf[3], qf[4]));
        let want = shin.mul(&origin).mul(&motion);
        let got = fixed.reference_pose(qf, fixed.frame_id("drone").expect("drone"));
        assert!((got.rot - want.rot).amax() < 1e-14 && (got.pos - want.pos).amax() < 1e-14);
        let origin = Pose::from_xyz_rpy([-0.1, 0.2, 0.3], [0.3, -0.2, 0.5]);
        let motion = Pose::translation(qf[9], qf[10], 0.0).mul(&Pose::rot_z(qf[11]));
        let want = origin.mul(&motion);
        let got = fixed.reference_pose(qf, fixed.frame_id("sled").expect("sled"));
        assert!((got.rot - want.rot).amax() < 1e-14 && (got.pos - want.pos).amax() < 1e-14);
    }
}

/// A planar joint's plane is ⟂ to its axis: with axis x it moves in the y-z plane of
/// its origin frame and turns about x.
#[test]
fn planar_plane_is_perpendicular_to_the_axis() {
    let text = r#"<robot name="p"><link name="a"/><link name="b"/>
      <joint name="pl" type="planar"><parent link="a"/><child link="b"/>
        <origin xyz="1 2 3"/><axis xyz="1 0 0"/></joint></robot>"#;
    let m = parse_urdf(text).expect("urdf");
    assert_eq!((m.nq(), m.nv()), (3, 3));
    assert!(!m.has_ball());
    for q in [[0.3, -0.2, 0.7], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]] {
        let p = m.reference_pose(&q, 1);
        assert!((p.pos.x - 1.0).abs() < 1e-15, "{}", p.pos);
        assert!((p.rot.column(0) - Vector3::x()).amax() < 1e-15);
        let angle = p.rot[(2, 1)].atan2(p.rot[(1, 1)]);
        assert!((angle - q[2]).abs() < 1e-14);
        // The translation has length √(x² + y²) in the y-z plane.
        let d = ((p.pos.y - 2.0).powi(2) + (p.pos.z - 3.0).powi(2)).sqrt();
        assert!((d - q[0].hypot(q[1])).abs() < 1e-14);
    }
}

#[test]
fn refusals() {
    let mimic_ball = FLOATING_URDF.replace(
        r#"<joint name="fly" type="floating"><parent link="shin"/><child link="drone"/>"#,
        r#"<joint name="fly" type="revolute"><parent link="shin"/><child link="drone"/>
           <limit lower="-1" upper="1"/><mimic joint="slide"/>"#,
    );
    let e = parse_urdf(&mimic_ball).expect_err("mimics a planar");
    assert!(e.to_string().contains("`slide`"), "{e}");
    let mimic_free = FLOATING_URDF.replace(
        r#"<mimic joint="hip" multiplier="-0.5" offset="0.1"/>"#,
        r#"<mimic joint="fly"/>"#,
    );
    let e = parse_urdf(&mimic_free).expect_err("mimics a floating joint");
    assert!(e.to_string().contains("ball or floating"), "{e}");
    let floating_mimic = FLOATING_URDF.replace(
        r#"<origin xyz="0.0 0.1 -0.1" rpy="0.1 0.2 0.3"/></joint>"#,
        r#"<origin xyz="0.0 0.1 -0.1" rpy="0.1 0.2 0.3"/><mimic joint="hip"/></joint>"#,
    );
    let e = parse_urdf(&floating_mimic).expect_err("a floating joint mimics");
    assert!(e.to_string().contains("`fly` is floating"), "{e}");
    let world = FLOATING_URDF.replace(r#"<link name="tool"/>"#, r#"<link name="world"/>"#);
    let world = world.replace(r#"<child link="tool"/>"#, r#"<child link="world"/>"#);
    let opts = LoadOptions {
        floating_base: true,
    };
    let e = parse_urdf_with(&world, &opts).expect_err("world taken");
    assert!(e.to_string().contains("link `world`"), "{e}");
    let dh = super::parse_model_with(super::ModelFormat::Dh, "{}", &opts).expect_err("dh");
    assert!(dh.to_string().contains("floating_base"), "{dh}");
}

/// A single link with a floating base is a valid robot: the free-flyer alone.
#[test]
fn a_single_link_floats() {
    let m = parse_urdf_with(
        r#"<robot name="box"><link name="box"/></robot>"#,
        &LoadOptions {
            floating_base: true,
        },
    )
    .expect("a floating box");
    assert_eq!((m.nq(), m.nv()), (7, 6));
    assert!(parse_urdf(r#"<robot name="box"><link name="box"/></robot>"#).is_err());
}

/// `difference(q, integrate(q, v))` is v (rotations below π), `integrate(q0,
/// difference(q0, q1))` is q1, and the derivative of `integrate(q, v, t)` at t = 0 is
/// v for the regular entries and ½ quat ⊗ (0, ω) for a ball's (body axes).
#[test]
fn integrate_and_difference() {
    let m = floating_model();
    for k in 0..8 {
        let q = sample_q(&m, k);
        let v = sample_v(&m, k);
        let q1 = m.integrate(&q, &v, 0.7);
        let back = m.difference(&q, &q1);
        for i in 0..m.nv() {
            assert!((back[i] - 0.7 * v[i]).abs() < 1e-13, "entry {i}");
        }
        let q2 = sample_q(&m, k + 11);
        let d = m.difference(&q, &q2);
        let q3 = m.integrate(&q, &d, 1.0);
        let mut q2n = q2.clone();
        m.normalize_quaternions(&mut q2n);
        for i in 0..m.nq() {
            assert!(
                (q3[i] - q2n[i]).abs() < 1e-13,
                "entry {i}: {} vs {}",
                q3[i],
                q2n[i]
            );
        }
        let h = 1e-6;
        let (qp, qm) = (m.integrate(&q, &v, h), m.integrate(&q, &v, -h));
        for a in &m.actuated {
            let (iq, iv) = (a.q_index, a.v_index);
            if a.jtype == JointType::Ball {
                let w = nalgebra::Quaternion::new(0.0, v[iv], v[iv + 1], v[iv + 2]);
                let want = quat(&q[iq..iq + 4]).into_inner() * w * 0.5;
                let want = [want.w, want.i, want.j, want.k];
                for c in 0..4 {
                    let fd = (qp[iq + c] - qm[iq + c]) / (2.0 * h);
                    assert!((fd - want[c]).abs() < 1e-8, "{} {c}", a.name);
                }
                // Body axes: the rotation is R(q) · exp(hω).
                let r = rot_of(&qp[iq..iq + 4]);
                let axis = Vector3::new(v[iv], v[iv + 1], v[iv + 2]);
                let want = rot_of(&q[iq..iq + 4])
                    * Rotation3::from_axis_angle(&Unit::new_normalize(axis), h * axis.norm())
                        .matrix();
                assert!((r - want).amax() < 1e-15);
            } else {
                let fd = (qp[iq] - qm[iq]) / (2.0 * h);
                assert!((fd - v[iv]).abs() < 1e-9, "{}", a.name);
            }
        }
    }
}

#[test]
fn quaternion_checks_and_normalisation() {
    let m = floating_model();
    let mut q = m.middle_q();
    assert!(m.check_quaternions("q", &q).is_ok());
    q[3] = 1.0005;
    assert!(m.check_quaternions("q", &q).is_ok());
    q[3] = 1.01;
    let e = m.check_quaternions("q", &q).expect_err("norm 1.01");
    assert!(
        e.to_string().contains("`root_joint`") && e.to_string().contains("q[3..7]"),
        "{e}"
    );
    q[3..7].copy_from_slice(&[-2.0, 0.0, 0.0, 2.0]);
    m.normalize_quaternions(&mut q);
    let h = std::f64::consts::FRAC_1_SQRT_2;
    assert!(
        (q[3] - h).abs() < 1e-15 && (q[6] + h).abs() < 1e-15,
        "{:?}",
        &q[3..7]
    );
    q[3..7].copy_from_slice(&[0.0; 4]);
    m.normalize_quaternions(&mut q);
    assert_eq!(q[3..7], [1.0, 0.0, 0.0, 0.0]);
    assert!(m.check_q(&q[..18]).is_err());
}
