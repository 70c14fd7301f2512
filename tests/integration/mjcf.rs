//! MJCF over the real servers: the bundled `ur5e_mjcf` (robots/ur5e.mjcf) against
//! robots/ur5e.urdf, a hand-written MJCF 2R arm uploaded over HTTP and gRPC against
//! robots/planar_2r.urdf (FK, Jacobians and gravity torque to 1e-12), and bad MJCF
//! uploads refused with 400 `invalid_mjcf` / INVALID_ARGUMENT naming the element.

use kinserve::api::grpc::pb;
use serde_json::{Value, json};
use tonic::Code;

use crate::common::servers::{Servers, nums};
use crate::common::{bundled, random_q, rng};

/// robots/planar_2r.urdf in MJCF: the link frames at the joints (so the bodies are the
/// URDF's links), the tip a site, masses from `<inertial>`; radians, a default class.
const PLANAR_2R: &str = r#"<mujoco model="planar_2r">
  <compiler angle="radian"/>
  <default><joint axis="0 0 1" range="-3.141592653589793 3.141592653589793"/></default>
  <worldbody>
    <body name="base_link">
      <body name="link1"><joint name="joint1"/>
        <inertial pos="0.5 0 0" mass="2" diaginertia="1e-4 1e-4 1e-4"/>
        <body name="link2" pos="1 0 0"><joint name="joint2"/>
          <inertial pos="0.4 0 0" mass="1.5" diaginertia="1e-4 1e-4 1e-4"/>
          <site name="tip" pos="0.8 0 0"/>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>"#;

fn close(what: &str, a: &[f64], b: &[f64], tol: f64) {
    assert_eq!(a.len(), b.len(), "{what}: lengths");
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert!((x - y).abs() <= tol, "{what}[{i}]: {x} vs {y}");
    }
}

/// FK of `frames`, then per frame the Jacobian and the gravity torque, of `a` and `b`
/// at `qs`, agree within 1e-12.
async fn same_kinematics(s: &Servers, a: &str, b: &str, frames: &[&str], qs: &Value) {
    let fk = json!({"q": qs, "frames": frames});
    close(
        &format!("{a}/{b} fk"),
        &nums(&s.ok(a, "fk", &fk).await["poses"]),
        &nums(&s.ok(b, "fk", &fk).await["poses"]),
        1e-12,
    );
    for f in frames {
        let body = json!({"q": qs, "frame": f, "reference": "base"});
        close(
            &format!("{a}/{b} jacobian at {f}"),
            &nums(&s.ok(a, "jacobian", &body).await["jacobians"]),
            &nums(&s.ok(b, "jacobian", &body).await["jacobians"]),
            1e-12,
        );
    }
    let g = json!({"q": qs, "gravity": true});
    close(
        &format!("{a}/{b} gravity torque"),
        &nums(&s.ok(a, "static-torque", &g).await["torque"]),
        &nums(&s.ok(b, "static-torque", &g).await["torque"]),
        1e-12,
    );
}

fn configurations(file: &str, n: usize, seed: u64) -> Value {
    let m = bundled(file);
    let mut r = rng(seed);
    json!((0..n).map(|_| random_q(&m, &mut r)).collect::<Vec<_>>())
}

#[tokio::test]
async fn bundled_ur5e_mjcf_equals_the_urdf() {
    let s = Servers::start().await;
    let d: Value = s
        .http
        .get(format!("{}/v1/robots/ur5e_mjcf", s.base))
        .send()
        .await
        .expect("get")
        .json()
        .await
        .expect("json");
    assert_eq!(d["format"], "mjcf", "{d}");
    assert_eq!(d["tips"], json!(["tool0"]));
    let efforts: Vec<f64> = nums(&json!(
        d["joints"]
            .as_array()
            .expect("joints")
            .iter()
            .map(|j| j["effort_limit"].clone())
            .collect::<Vec<_>>()
    ));
    assert_eq!(efforts, [150.0, 150.0, 150.0, 28.0, 28.0, 28.0]);
    assert!(
        (d["mass"].as_f64().expect("mass") - 17.7).abs() < 1e-12,
        "{d}"
    );
    let frames = [
        "base_link",
        "link1",
        "link2",
        "link3",
        "link4",
        "link5",
        "link6",
        "tool0",
    ];
    let qs = configurations("ur5e.urdf", 16, 41);
    same_kinematics(&s, "ur5e_mjcf", "ur5e", &frames, &qs).await;
    s.stop().await;
}

#[tokio::test]
async fn mjcf_uploads_over_http_and_grpc() {
    let s = Servers::start().await;
    let r = s
        .http
        .post(format!("{}/v1/robots", s.base))
        .json(&json!({"name": "mj_2r_http", "mjcf": PLANAR_2R}))
        .send()
        .await
        .expect("upload");
    assert_eq!(r.status().as_u16(), 201);
    let d: Value = r.json().await.expect("json");
    assert_eq!(d["format"], "mjcf");
    assert_eq!(d["robot_name"], "planar_2r");
    assert_eq!(d["tips"], json!(["tip"]));

    let mut robots = s.robots().await;
    let up = robots
        .upload(pb::UploadRequest {
            name: "mj_2r_grpc".into(),
            model: Some(pb::upload_request::Model::Mjcf(PLANAR_2R.into())),
            replace: false,
            ..Default::default()
        })
        .await
        .expect("grpc upload")
        .into_inner();
    let desc = up.robot.expect("robot");
    assert_eq!(desc.format, pb::ModelFormat::Mjcf as i32);
    assert_eq!(desc.dof, 2);
    // The same content: the same id on both transports.
    assert_eq!(Some(desc.id.as_str()), d["id"].as_str());

    let frames = ["base_link", "link1", "link2", "tip"];
    let qs = configurations("planar_2r.urdf", 12, 7);
    same_kinematics(&s, "mj_2r_http", "planar_2r", &frames, &qs).await;

    // gRPC FK of the gRPC upload = HTTP FK of the URDF.
    let q: Vec<f64> = nums(&qs);
    let fk = s
        .grpc
        .clone()
        .forward_kinematics(pb::ForwardKinematicsRequest {
            robot: "mj_2r_grpc".into(),
            q: q.clone(),
            batch_size: 12,
            frames: vec!["tip".into()],
            ..Default::default()
        })
        .await
        .expect("grpc fk")
        .into_inner();
    let want = s
        .ok("planar_2r", "fk", &json!({"q": qs, "frames": ["tip"]}))
        .await;
    close(
        "grpc fk",
        &fk.fk.expect("fk").poses,
        &nums(&want["poses"]),
        1e-12,
    );
    s.stop().await;
}

#[tokio::test]
async fn bad_mjcf_is_refused_naming_the_element() {
    let s = Servers::start().await;
    let cases: [(&str, String, &[&str]); 5] = [
        (
            "include",
            r#"<mujoco><include file="arm.xml"/></mujoco>"#.to_string(),
            &["<include file=\"arm.xml\">", "mj_saveLastXML"],
        ),
        (
            "free joint in a nested body",
            PLANAR_2R.replace(r#"<joint name="joint1"/>"#, r#"<freejoint name="root"/>"#),
            &["joint `root`", "free joint", "child of <worldbody>"],
        ),
        (
            "free joint beside another joint",
            PLANAR_2R.replace(
                r#"<body name="base_link">"#,
                r#"<body name="base_link"><freejoint name="f"/><joint name="h"/>"#,
            ),
            &["body `base_link`", "only joint"],
        ),
        (
            "two orientations",
            PLANAR_2R.replace(
                r#"name="link2" pos="1 0 0""#,
                r#"name="link2" pos="1 0 0" quat="1 0 0 0" zaxis="0 0 1""#,
            ),
            &["body `link2`", "`quat`", "`zaxis`"],
        ),
        (
            "NaN",
            PLANAR_2R.replace(r#"pos="0.8 0 0""#, r#"pos="0.8 nan 0""#),
            &["site `tip` `pos`"],
        ),
    ];
    let mut robots = s.robots().await;
    for (label, text, needles) in cases {
        let r = s
            .http
            .post(format!("{}/v1/robots", s.base))
            .json(&json!({"name": "bad", "mjcf": text}))
            .send()
            .await
            .expect("upload");
        assert_eq!(r.status().as_u16(), 400, "{label}");
        let v: Value = r.json().await.expect("json");
        assert_eq!(v["error"]["code"], "invalid_mjcf", "{label}: {v}");
        let msg = v["error"]["message"].as_str().expect("message");
        let st = robots
            .upload(pb::UploadRequest {
                name: "bad".into(),
                model: Some(pb::upload_request::Model::Mjcf(text.clone())),
                replace: false,
                ..Default::default()
            })
            .await
            .expect_err("refused");
        assert_eq!(st.code(), Code::InvalidArgument, "{label}: {st:?}");
        for n in needles {
            assert!(msg.contains(n), "{label}: `{n}` not in {msg}");
            assert!(
                st.message().contains(n),
                "{label}: `{n}` not in {}",
                st.message()
            );
        }
    }
    // Two model documents at once.
    let r = s
        .http
        .post(format!("{}/v1/robots", s.base))
        .json(&json!({"name": "bad", "mjcf": PLANAR_2R, "urdf": "<robot/>"}))
        .send()
        .await
        .expect("upload");
    assert_eq!(r.status().as_u16(), 400);
    s.stop().await;
}
