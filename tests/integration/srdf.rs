//! SRDF beside a URDF, on real sockets: the bundled `robots/panda.srdf` (groups from a
//! chain, joints and nested groups; states; a passive joint) as the description lists
//! it, its states as q and as `fill_from`; an upload with an SRDF over HTTP and gRPC;
//! malformed SRDFs refused naming the element.

use crate::common::servers::{Servers, nums, same_bits};

use kinserve::api::grpc::pb;
use serde_json::json;
use tonic::Code;

const READY: [f64; 8] = [
    0.0,
    -std::f64::consts::FRAC_PI_4,
    0.0,
    -3.0 * std::f64::consts::FRAC_PI_4,
    0.0,
    std::f64::consts::FRAC_PI_2,
    std::f64::consts::FRAC_PI_4,
    0.02,
];

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bundled_srdf_groups_and_states() {
    let mut s = Servers::start().await;
    let d: serde_json::Value = s
        .http
        .get(format!("{}/v1/robots/panda", s.base))
        .send()
        .await
        .expect("get")
        .json()
        .await
        .expect("json");
    let arm: Vec<String> = (1..=7).map(|i| format!("panda_joint{i}")).collect();
    assert_eq!(
        d["groups"][0],
        json!({"name": "arm", "joints": arm, "tip": "panda_hand_tcp"})
    );
    assert_eq!(
        d["groups"][1],
        json!({"name": "hand", "joints": ["panda_finger_joint1"], "tip": "panda_link8"})
    );
    let mut all = arm.clone();
    all.push("panda_finger_joint1".into());
    assert_eq!(d["groups"][2]["joints"], json!(all));
    assert_eq!(d["passive_joints"], json!(["panda_finger_joint2"]));
    assert_eq!(d["states"][0]["name"], "ready");
    same_bits("ready", &nums(&d["states"][0]["q"]), &READY);
    // The state as q, and as fill_from: the explicit q's bits.
    let want = s.ok("panda", "fk", &json!({"q": READY})).await;
    let by_name = s.ok("panda", "fk", &json!({"q": "ready"})).await;
    same_bits("q: ready", &nums(&by_name["poses"]), &nums(&want["poses"]));
    let mut bent = READY;
    bent[3] = -2.0;
    let want = s.ok("panda", "fk", &json!({"q": bent})).await;
    let filled = s
        .ok(
            "panda",
            "fk",
            &json!({"q": {"panda_joint4": -2.0}, "fill_from": "ready"}),
        )
        .await;
    same_bits(
        "fill_from ready",
        &nums(&filled["poses"]),
        &nums(&want["poses"]),
    );
    // gRPC: the same description and states.
    let g = s
        .robots()
        .await
        .get(pb::GetRequest {
            robot: "panda".into(),
        })
        .await
        .expect("get")
        .into_inner()
        .robot
        .expect("robot");
    assert_eq!(g.groups.len(), 3);
    assert_eq!(
        (g.states[0].name.as_str(), g.states[0].group.as_str()),
        ("ready", "arm")
    );
    same_bits("gRPC ready", &g.states[0].q, &READY);
    let fk = s
        .grpc
        .forward_kinematics(pb::ForwardKinematicsRequest {
            robot: "panda".into(),
            q: vec![-2.0],
            joint_names: vec!["panda_joint4".into()],
            fill_from: "ready".into(),
            ..Default::default()
        })
        .await
        .expect("fk")
        .into_inner();
    same_bits(
        "gRPC fill_from ready",
        &fk.fk.expect("fk").poses,
        &nums(&want["poses"]),
    );
    // gRPC's form of q = "ready": no values, the state as fill_from.
    let fk = s
        .grpc
        .forward_kinematics(pb::ForwardKinematicsRequest {
            robot: "panda".into(),
            fill_from: "ready".into(),
            ..Default::default()
        })
        .await
        .expect("fk")
        .into_inner();
    same_bits(
        "gRPC q = ready",
        &fk.fk.expect("fk").poses,
        &nums(&by_name["poses"]),
    );
    // An unknown state: the nearest and the list.
    let (st, v) = s.post("panda", "fk", &json!({"q": "reddy"})).await;
    assert_eq!(st, 400);
    let msg = v["error"]["message"].as_str().unwrap_or_default();
    assert!(msg.contains("`reddy` is not a number array, an object of joint values by name, or a named state of the robot; did you mean `ready`? (states: ready, open, closed, zero, middle)"), "{msg}");
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn uploads_with_an_srdf_and_bad_ones() {
    let s = Servers::start().await;
    let urdf =
        std::fs::read_to_string(crate::common::robots_dir().join("planar_2r.urdf")).expect("urdf");
    let srdf = |body: &str| format!(r#"<robot name="planar_2r">{body}</robot>"#);
    let good = srdf(
        r#"<virtual_joint name="world_joint" type="fixed" parent_frame="world" child_link="base_link"/>
           <group name="arm"><joint name="world_joint"/><chain base_link="base_link" tip_link="tip"/></group>
           <group_state name="elbow_up" group="arm"><joint name="joint1" value="0.3"/><joint name="joint2" value="-1.1"/></group_state>"#,
    );
    let (st, v) = s
        .post_robots(&json!({"name": "my2r", "urdf": urdf, "srdf": good}))
        .await;
    assert_eq!(st, 201, "{v}");
    assert_eq!(v["states"][0]["q"], json!([0.3, -1.1]));
    assert_eq!(v["groups"][0]["tip"], "tip");
    let by_state = s.ok("my2r", "fk", &json!({"q": "elbow_up"})).await;
    let direct = s.ok("my2r", "fk", &json!({"q": [0.3, -1.1]})).await;
    same_bits(
        "elbow_up",
        &nums(&by_state["poses"]),
        &nums(&direct["poses"]),
    );
    // A different SRDF is different content (409 without replace).
    let other = srdf(
        r#"<group_state name="x" group="arm"/><group name="arm"><joint name="joint1"/></group>"#,
    );
    let (st, _) = s
        .post_robots(&json!({"name": "my2r", "urdf": urdf, "srdf": other}))
        .await;
    assert_eq!(st, 409);
    // gRPC upload with an SRDF.
    let up = s
        .robots()
        .await
        .upload(pb::UploadRequest {
            name: "my2r_grpc".into(),
            model: Some(pb::upload_request::Model::Urdf(urdf.clone())),
            srdf: good.clone(),
            ..Default::default()
        })
        .await
        .expect("upload")
        .into_inner();
    assert_eq!(up.robot.expect("robot").states[0].name, "elbow_up");
    // Bad SRDFs: 400 invalid_srdf naming what is wrong, on both transports.
    for (body, text) in [
        (
            "<robot name=\"other\"/>".to_string(),
            "it describes robot `other`, but the model is `planar_2r`",
        ),
        (
            srdf(r#"<group name="arm"><joint name="joint3"/></group>"#),
            "group `arm` names joint `joint3`, which the robot does not have; did you mean `joint1`",
        ),
        (
            srdf(r#"<group_state name="s" group="legs"/>"#),
            "group_state `s` names group `legs`, which is not defined",
        ),
        (
            srdf(
                r#"<group name="a"><group name="b"/></group><group name="b"><group name="a"/></group>"#,
            ),
            "group `a` contains itself",
        ),
        (
            srdf(r#"<group name="arm"><chain base_link="tip" tip_link="link1"/></group>"#),
            "`tip` is not between the root and `link1`",
        ),
        (
            srdf(
                r#"<group name="arm"/><group_state name="s" group="arm"><joint name="joint1" value="nan"/></group_state>"#,
            ),
            "joint `joint1` of group_state `s`: `nan` is not a finite number",
        ),
        ("<robot".to_string(), "not well-formed XML"),
    ] {
        let (st, v) = s
            .post_robots(&json!({"name": "bad", "urdf": urdf, "srdf": body}))
            .await;
        assert_eq!(st, 400, "{body}: {v}");
        assert_eq!(v["error"]["code"], "invalid_srdf", "{body}");
        let msg = v["error"]["message"].as_str().unwrap_or_default();
        assert!(msg.contains(text), "{body}: {msg}");
        let e = s
            .robots()
            .await
            .upload(pb::UploadRequest {
                name: "bad".into(),
                model: Some(pb::upload_request::Model::Urdf(urdf.clone())),
                srdf: body.clone(),
                ..Default::default()
            })
            .await
            .expect_err("refused");
        assert_eq!(e.code(), Code::InvalidArgument);
        assert!(e.message().contains(text), "{}", e.message());
    }
    let dh =
        std::fs::read_to_string(crate::common::robots_dir().join("planar_2r.dh.json")).expect("dh");
    let (st, v) = s
        .post_robots(&json!({"name": "bad", "dh": dh, "srdf": good}))
        .await;
    assert_eq!(st, 400);
    assert!(
        v["error"]["message"]
            .as_str()
            .unwrap_or_default()
            .contains("an SRDF goes with a URDF or an MJCF model"),
        "{v}"
    );
    s.stop().await;
}
