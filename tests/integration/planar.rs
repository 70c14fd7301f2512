//! A URDF `planar` joint over HTTP (nq = nv = 3: `<joint>/x`, `/y`, `/theta`): uploaded,
//! described, and its FK and Jacobian against the closed form; a URDF `floating`
//! joint (a ball inside: nq ≠ nv) is refused at upload naming the joint, until the
//! service serves floating bases.

use serde_json::{Value, json};

use crate::common::servers::{Servers, nums};

/// A sled on a planar joint whose origin is turned and moved; its tool 0.2 ahead.
const SLED: &str = r#"<robot name="sled">
  <link name="floor"/><link name="sled"/><link name="tool"/>
  <joint name="slide" type="planar"><parent link="floor"/><child link="sled"/>
    <origin xyz="0.5 -0.25 0.1" rpy="0 0 0.4"/><axis xyz="0 0 1"/></joint>
  <joint name="tool_joint" type="fixed"><parent link="sled"/><child link="tool"/>
    <origin xyz="0.2 0 0"/></joint>
</robot>"#;

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_planar_joint_is_served() {
    let s = Servers::start().await;
    let (st, v) = s.post_robots(&json!({"name": "sled", "urdf": SLED})).await;
    assert_eq!(st, 201, "{v}");
    let (x, y, th) = (0.3f64, -0.7f64, 1.1f64);
    let b = s
        .ok(
            "sled",
            "fk",
            &json!({"q": [x, y, th], "frames": ["sled", "tool"]}),
        )
        .await;
    // origin · T(x, y, 0) · Rz(θ): the origin turned by 0.4 about z.
    let (s0, c0) = 0.4f64.sin_cos();
    let px = 0.5 + c0 * x - s0 * y;
    let py = -0.25 + s0 * x + c0 * y;
    let (sa, ca) = (0.4 + th).sin_cos();
    let sled = &b["poses"][0];
    let tool = &b["poses"][1];
    let want_sled = [[ca, -sa, 0.0, px], [sa, ca, 0.0, py], [0.0, 0.0, 1.0, 0.1]];
    for (r, row) in want_sled.iter().enumerate() {
        for (c, w) in row.iter().enumerate() {
            assert!((f(&sled[r][c]) - w).abs() < 1e-15, "sled [{r}][{c}]: {b}");
        }
    }
    assert!((f(&tool[0][3]) - (px + 0.2 * ca)).abs() < 1e-15, "{b}");
    assert!((f(&tool[1][3]) - (py + 0.2 * sa)).abs() < 1e-15, "{b}");
    // The Jacobian of the tool: x and y slide along the origin's turned axes, θ turns
    // about z through the sled's origin.
    let j = s
        .ok(
            "sled",
            "jacobian",
            &json!({"q": [x, y, th], "frame": "tool"}),
        )
        .await;
    assert_eq!(
        j["columns"],
        json!(["slide/x", "slide/y", "slide/theta"]),
        "{j}"
    );
    let m = nums(&j["jacobians"]);
    assert_eq!(m.len(), 18, "{j}");
    let want = [
        [0.0, 0.0, 0.0, c0, s0, 0.0],
        [0.0, 0.0, 0.0, -s0, c0, 0.0],
        [0.0, 0.0, 1.0, -0.2 * sa, 0.2 * ca, 0.0],
    ];
    // rows first: 6 rows × 3 columns
    for (c, col) in want.iter().enumerate() {
        for (r, w) in col.iter().enumerate() {
            assert!(
                (m[3 * r + c] - w).abs() < 1e-15,
                "J[{r}][{c}] = {} ≠ {w}",
                m[3 * r + c]
            );
        }
    }
    s.stop().await;
}

/// A URDF `floating` joint is a free-flyer (nq 7, nv 6), served: the sled's pose is
/// the joint's origin · (x, y, z, quaternion).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_floating_joint_is_served() {
    let s = Servers::start().await;
    let floating = SLED.replace(r#"type="planar""#, r#"type="floating""#);
    let (st, v) = s
        .post_robots(&json!({"name": "drone", "urdf": floating}))
        .await;
    assert_eq!(st, 201, "{v}");
    assert_eq!(
        (v["nq"].as_u64(), v["nv"].as_u64()),
        (Some(7), Some(6)),
        "{v}"
    );
    assert_eq!(v["q_names"][3], "slide/qw");
    // A quarter turn about z (w = z = √½) at (0.1, 0.2, 0.3) in the origin frame.
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let b = s
        .ok(
            "drone",
            "fk",
            &json!({"q": [0.1, 0.2, 0.3, h, 0.0, 0.0, h], "frames": ["sled"]}),
        )
        .await;
    let p = nums(&b["poses"]);
    let (s0, c0) = 0.4f64.sin_cos();
    let (sa, ca) = (0.4 + std::f64::consts::FRAC_PI_2).sin_cos();
    let want = [
        ca,
        -sa,
        0.0,
        0.5 + c0 * 0.1 - s0 * 0.2,
        sa,
        ca,
        0.0,
        -0.25 + s0 * 0.1 + c0 * 0.2,
    ];
    for (k, w) in want.iter().enumerate() {
        assert!((p[k] - w).abs() < 1e-15, "pose[{k}] = {} ≠ {w}", p[k]);
    }
    assert!((p[11] - 0.4).abs() < 1e-15);
    s.stop().await;
}
