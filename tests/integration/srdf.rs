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

/// The panda's hand TCP pose (HTTP FK) at `q`, as a 4×4 target.
async fn tcp_at(s: &Servers, robot: &str, q: &[f64]) -> serde_json::Value {
    let fk = s
        .ok(robot, "fk", &json!({"q": q, "frames": ["panda_hand_tcp"]}))
        .await;
    fk["poses"][0].clone()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn ik_with_a_group_and_seeds_by_name_or_state() {
    let mut s = Servers::start().await;
    let mut goal = READY;
    goal[0] = 0.35;
    goal[3] = -2.1;
    goal[5] = 1.9;
    let target = tcp_at(&s, "panda", &goal).await;
    // The arm group: its tip is the frame, the finger (not in the group) keeps the seed.
    let by_group = s
        .ok(
            "panda",
            "ik",
            &json!({"targets": target, "group": "arm", "seeds": "ready"}),
        )
        .await;
    assert_eq!(by_group["converged"], json!(true), "{by_group}");
    assert_eq!(by_group["frames"], json!(["panda_hand_tcp"]));
    assert_eq!(by_group["group"], "arm");
    let q = nums(&by_group["q"]);
    assert_eq!(
        q[7].to_bits(),
        READY[7].to_bits(),
        "finger held at the seed"
    );
    let reached = tcp_at(&s, "panda", &q).await;
    for (a, b) in nums(&reached).iter().zip(nums(&target)) {
        assert!((a - b).abs() < 1e-5, "{a} vs {b}");
    }
    // A state as the seed = its values as numbers; a seed by name, the rest from a state.
    let numbers = s
        .ok(
            "panda",
            "ik",
            &json!({"targets": target, "frame": "panda_hand_tcp", "seeds": READY}),
        )
        .await;
    let state = s
        .ok(
            "panda",
            "ik",
            &json!({"targets": target, "frame": "panda_hand_tcp", "seeds": "ready"}),
        )
        .await;
    same_bits("seeds: ready", &nums(&state["q"]), &nums(&numbers["q"]));
    let mut bent = READY;
    bent[3] = -2.0;
    let numbers = s
        .ok(
            "panda",
            "ik",
            &json!({"targets": target, "frame": "panda_hand_tcp", "seeds": bent}),
        )
        .await;
    let named = s
        .ok(
            "panda",
            "ik",
            &json!({"targets": target, "frame": "panda_hand_tcp", "seeds": {"panda_joint4": -2.0}, "seed_fill_from": "ready"}),
        )
        .await;
    same_bits("seeds by name", &nums(&named["q"]), &nums(&numbers["q"]));
    let columns = s
        .ok(
            "panda",
            "ik",
            &json!({"targets": [target.clone(), target.clone()], "frame": "panda_hand_tcp", "seeds": [[-2.0], [-2.0]],
                    "seed_joint_names": ["panda_joint4"], "seed_fill_from": "ready"}),
        )
        .await;
    same_bits(
        "seed columns",
        &nums(&columns["q"][1]),
        &nums(&numbers["q"]),
    );
    // gRPC: the same group and seeds give HTTP's bits.
    let flat: Vec<f64> = nums(&target);
    let g = s
        .grpc
        .inverse_kinematics(pb::InverseKinematicsRequest {
            robot: "panda".into(),
            targets: flat.clone(),
            frame: "panda_hand_tcp".into(),
            seeds: vec![-2.0],
            seed_joint_names: vec!["panda_joint4".into()],
            seed_fill_from: "ready".into(),
            ..Default::default()
        })
        .await
        .expect("ik")
        .into_inner();
    same_bits("gRPC seeds by name", &g.targets[0].q, &nums(&named["q"]));
    let g = s
        .grpc
        .inverse_kinematics(pb::InverseKinematicsRequest {
            robot: "panda".into(),
            targets: flat.clone(),
            seed_fill_from: "ready".into(),
            group: "arm".into(),
            ..Default::default()
        })
        .await
        .expect("ik")
        .into_inner();
    assert_eq!(
        (g.group.as_str(), g.frames[0].as_str()),
        ("arm", "panda_hand_tcp")
    );
    same_bits("gRPC group", &g.targets[0].q, &q);

    // A group of some joints only: the others stay exactly at the seed.
    let urdf =
        std::fs::read_to_string(crate::common::robots_dir().join("panda.urdf")).expect("urdf");
    let srdf = r#"<robot name="panda"><group name="upper"><joint name="panda_joint1"/>
        <joint name="panda_joint2"/><joint name="panda_joint3"/><joint name="panda_joint4"/></group>
        <group name="fingers"><joint name="panda_finger_joint1"/></group></robot>"#;
    let (st, v) = s
        .post_robots(&json!({"name": "panda_upper", "urdf": urdf, "srdf": srdf}))
        .await;
    assert_eq!(st, 201, "{v}");
    let mut goal = READY;
    goal[0] = -0.4;
    goal[1] = -0.5;
    goal[3] = -2.4;
    let target = tcp_at(&s, "panda_upper", &goal).await;
    let a = s
        .ok(
            "panda_upper",
            "ik",
            &json!({"targets": target, "group": "upper", "frame": "panda_hand_tcp",
                    "rows": ["vx", "vy", "vz"], "seeds": READY}),
        )
        .await;
    assert_eq!(a["converged"], json!(true), "{a}");
    let q = nums(&a["q"]);
    same_bits("held joints", &q[4..], &READY[4..]);
    assert!(
        q[..4].iter().zip(&READY).any(|(x, r)| x != r),
        "the group moved"
    );

    // Bad input names the field.
    for (robot, body, field, text) in [
        (
            "panda",
            json!({"targets": target, "group": "armm"}),
            "group",
            "`armm` is not a planning group of the robot; did you mean `arm`? (its groups: arm, hand, arm_and_hand)",
        ),
        (
            "panda_upper",
            json!({"targets": target, "group": "upper"}),
            "group",
            "group `upper` has no tip (neither a chain nor an end effector ends it): give `frame`",
        ),
        (
            "panda_upper",
            json!({"targets": target, "group": "fingers", "frame": "panda_link8"}),
            "group",
            "no joint of group `fingers` (panda_finger_joint1) moves `panda_link8`",
        ),
        (
            "ur5e",
            json!({"targets": target, "group": "arm"}),
            "group",
            "(the robot has none: upload an SRDF with it)",
        ),
        (
            "panda",
            json!({"targets": target, "frame": "panda_hand_tcp", "seed_joint_names": ["panda_joint1"]}),
            "seed_joint_names",
            "give seeds too",
        ),
        (
            "panda",
            json!({"targets": target, "frame": "panda_hand_tcp", "seeds": READY, "seed_fill_from": "ready"}),
            "seed_fill_from",
            "give seed_joint_names too",
        ),
        (
            "panda",
            json!({"targets": target, "frame": "panda_hand_tcp", "seeds": "reddy"}),
            "seeds",
            "did you mean `ready`?",
        ),
        (
            "panda",
            json!({"targets": target, "frame": "panda_hand_tcp", "seeds": {"panda_joint4": 0.1}, "seed_fill_from": "rdy"}),
            "seed_fill_from",
            "`rdy` is not a named state of the robot",
        ),
        (
            "panda",
            json!({"targets": target, "frame": "panda_hand_tcp", "seeds": {"panda_jiont4": 0.1}}),
            "seed_joint_names[0]",
            "`panda_jiont4` is not a joint of the robot; did you mean `panda_joint4`",
        ),
    ] {
        let (st, v) = s.post(robot, "ik", &body).await;
        assert_eq!(st, 400, "{body}: {v}");
        let msg = v["error"]["message"].as_str().unwrap_or_default();
        assert!(
            msg.contains(&format!("invalid argument `{field}`")) && msg.contains(text),
            "{body}: {msg}"
        );
    }
    let e = s
        .grpc
        .inverse_kinematics(pb::InverseKinematicsRequest {
            robot: "panda".into(),
            targets: flat,
            group: "armm".into(),
            ..Default::default()
        })
        .await
        .expect_err("unknown group");
    assert_eq!(e.code(), Code::InvalidArgument);
    assert!(
        e.message().contains("did you mean `arm`"),
        "{}",
        e.message()
    );
    s.stop().await;
}

/// `group` on inverse velocity: only the group's joints move (q̇ = 0 exactly for the
/// others) and J q̇ = ξ still holds with their columns; the tip is the default frame;
/// gRPC gives HTTP's bits.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn inverse_velocity_with_a_group() {
    let mut s = Servers::start().await;
    let q = [0.1, -0.4, 0.3, -2.0, 0.2, 1.5, 0.7, 0.02];
    let twist = [0.0, 0.02, 0.0, 0.05, -0.03, 0.01];
    let a = s
        .ok(
            "panda",
            "inverse-velocity",
            &json!({"q": q, "twist": twist, "group": "arm"}),
        )
        .await;
    assert_eq!(
        (a["group"].as_str(), a["frames"][0].as_str()),
        (Some("arm"), Some("panda_hand_tcp"))
    );
    let qd = nums(&a["qdot"]);
    assert_eq!(
        qd[7].to_bits(),
        0.0f64.to_bits(),
        "the finger is not in the group"
    );
    let j = nums(
        &s.ok(
            "panda",
            "jacobian",
            &json!({"q": q, "frame": "panda_hand_tcp"}),
        )
        .await["jacobians"],
    );
    for r in 0..6 {
        let v: f64 = (0..8).map(|c| j[r * 8 + c] * qd[c]).sum();
        assert!((v - twist[r]).abs() < 1e-12, "row {r}: {v} vs {}", twist[r]);
    }
    // A group of four joints, position only: the others stay still.
    let urdf =
        std::fs::read_to_string(crate::common::robots_dir().join("panda.urdf")).expect("urdf");
    let srdf = r#"<robot name="panda"><group name="upper"><joint name="panda_joint1"/>
        <joint name="panda_joint2"/><joint name="panda_joint3"/><joint name="panda_joint4"/></group></robot>"#;
    let (st, v) = s
        .post_robots(&json!({"name": "panda_upper_v", "urdf": urdf, "srdf": srdf}))
        .await;
    assert_eq!(st, 201, "{v}");
    let body = json!({"q": q, "twist": [0.05, -0.03, 0.01], "rows": ["vx", "vy", "vz"],
                      "frame": "panda_hand_tcp", "group": "upper", "nullspace": [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]});
    let a = s.ok("panda_upper_v", "inverse-velocity", &body).await;
    let qd = nums(&a["qdot"]);
    assert!(qd[4..].iter().all(|x| *x == 0.0), "{qd:?}");
    for (r, want) in [(3, 0.05), (4, -0.03), (5, 0.01)] {
        let v: f64 = (0..8).map(|c| j[r * 8 + c] * qd[c]).sum();
        assert!((v - want).abs() < 1e-12, "row {r}: {v} vs {want}");
    }
    let g = s
        .grpc
        .inverse_velocity(pb::InverseVelocityRequest {
            robot: "panda".into(),
            q: q.to_vec(),
            twist: twist.to_vec(),
            group: "arm".into(),
            ..Default::default()
        })
        .await
        .expect("inverse velocity")
        .into_inner()
        .inverse_velocity
        .expect("result");
    assert_eq!(g.group, "arm");
    let http = s
        .ok(
            "panda",
            "inverse-velocity",
            &json!({"q": q, "twist": twist, "group": "arm"}),
        )
        .await;
    same_bits("gRPC group", &g.qdot, &nums(&http["qdot"]));
    let (st, v) = s
        .post(
            "panda",
            "inverse-velocity",
            &json!({"q": q, "twist": twist, "group": "hand"}),
        )
        .await;
    assert_eq!(st, 400);
    let msg = v["error"]["message"].as_str().unwrap_or_default();
    assert!(msg.contains("no joint of group `hand`"), "{msg}");
    s.stop().await;
}

/// `srdf_lenient`: an SRDF naming what the model lacks is refused by default and
/// loaded with it — each such element skipped with a warning, the rest as given; on
/// both transports. Without an SRDF the option is refused.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn lenient_srdf_uploads_skip_what_the_model_lacks_with_warnings() {
    let s = Servers::start().await;
    let urdf =
        std::fs::read_to_string(crate::common::robots_dir().join("planar_2r.urdf")).expect("urdf");
    let srdf = r#"<robot name="planar_2r">
        <group name="arm"><joint name="joint1"/><joint name="joint3"/><link name="link9"/>
          <chain base_link="base_link" tip_link="tip"/><group name="legs"/></group>
        <group_state name="up" group="arm"><joint name="joint2" value="0.7"/><joint name="joint3" value="1"/></group_state>
        <group_state name="free"><joint name="joint1" value="-0.2"/></group_state>
        <group_state name="other" group="torso"><joint name="joint1" value="0.4"/></group_state>
      </robot>"#;
    let (st, v) = s
        .post_robots(&json!({"name": "lenient_2r", "urdf": urdf, "srdf": srdf}))
        .await;
    assert_eq!(st, 400, "{v}");
    let (st, v) = s
        .post_robots(
            &json!({"name": "lenient_2r", "urdf": urdf, "srdf": srdf, "srdf_lenient": true}),
        )
        .await;
    assert_eq!(st, 201, "{v}");
    let warnings: Vec<&str> = v["warnings"]
        .as_array()
        .expect("warnings")
        .iter()
        .filter_map(|w| w.as_str())
        .collect();
    for text in [
        "group `arm` names joint `joint3`, which the robot does not have; did you mean `joint1`",
        "group `arm` names link `link9`, which the robot does not have",
        "group `arm` includes group `legs`, which is not defined",
        "joint `joint3` of group_state `up` is not a joint of the robot",
        "group_state `free` has no `group` attribute",
        "group_state `other` names group `torso`, which is not defined",
    ] {
        assert!(
            warnings
                .iter()
                .any(|w| w.starts_with(text) && w.ends_with(": skipped")),
            "{text} not in {warnings:?}"
        );
    }
    assert_eq!(warnings.len(), 6, "{warnings:?}");
    assert_eq!(
        v["groups"][0],
        json!({"name": "arm", "joints": ["joint1", "joint2"], "tip": "tip"})
    );
    let states = &v["states"];
    assert_eq!(
        (states[0]["name"].as_str(), nums(&states[0]["q"])[1]),
        (Some("up"), 0.7)
    );
    assert_eq!(nums(&states[1]["q"])[0], -0.2);
    assert_eq!(states[2]["group"], "torso");
    // The same warnings in the description, and on gRPC.
    let d = s
        .http
        .get(format!("{}/v1/robots/lenient_2r", s.base))
        .send()
        .await
        .expect("get")
        .json::<serde_json::Value>()
        .await
        .expect("json");
    assert_eq!(d["warnings"], v["warnings"]);
    let up = s
        .robots()
        .await
        .upload(pb::UploadRequest {
            name: "lenient_2r_grpc".into(),
            model: Some(pb::upload_request::Model::Urdf(urdf.clone())),
            srdf: srdf.into(),
            srdf_lenient: true,
            ..Default::default()
        })
        .await
        .expect("upload")
        .into_inner();
    assert_eq!(up.robot.expect("robot").warnings.len(), 6);
    // Without an SRDF the option means nothing: refused.
    let (st, v) = s
        .post_robots(&json!({"name": "lenient_none", "urdf": urdf, "srdf_lenient": true}))
        .await;
    assert_eq!(st, 400);
    assert!(
        v["error"]["message"]
            .as_str()
            .is_some_and(|m| m.contains("invalid argument `srdf_lenient`: applies to an SRDF")),
        "{v}"
    );
    let e = s
        .robots()
        .await
        .upload(pb::UploadRequest {
            name: "lenient_none".into(),
            model: Some(pb::upload_request::Model::Urdf(urdf)),
            srdf_lenient: true,
            ..Default::default()
        })
        .await
        .expect_err("refused");
    assert_eq!(e.code(), Code::InvalidArgument);
    s.stop().await;
}

/// The manipulability objective with a group climbs the group's own manipulability:
/// q̇ = (I − J_g⁺J_g) ∇w_g with J_g the Jacobian with the other joints' columns zeroed
/// and ∇w_g from central differences of √det(J_g J_gᵀ) (HTTP Jacobians at q ± h e_k).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_groups_manipulability_objective_is_its_own() {
    use nalgebra::DMatrix;
    let s = Servers::start().await;
    let urdf =
        std::fs::read_to_string(crate::common::robots_dir().join("panda.urdf")).expect("urdf");
    let srdf = r#"<robot name="panda"><group name="upper"><joint name="panda_joint1"/>
        <joint name="panda_joint2"/><joint name="panda_joint3"/><joint name="panda_joint4"/></group></robot>"#;
    let (st, v) = s
        .post_robots(&json!({"name": "panda_upper_m", "urdf": urdf, "srdf": srdf}))
        .await;
    assert_eq!(st, 201, "{v}");
    let q = [0.1, -0.4, 0.3, -2.0, 0.2, 1.5, 0.7, 0.02];
    let jac = |qq: &[f64]| json!({"q": qq, "frame": "panda_hand_tcp", "rows": ["vx", "vy", "vz"]});
    let masked = |v: Vec<f64>| {
        // 3×8 row-major, the columns of joints 5… zeroed: the group's Jacobian.
        DMatrix::from_fn(3, 8, |r, c| if c >= 4 { 0.0 } else { v[r * 8 + c] })
    };
    let w = |j: &DMatrix<f64>| (j * j.transpose()).determinant().sqrt();
    let j0 = masked(nums(
        &s.ok("panda", "jacobian", &jac(&q)).await["jacobians"],
    ));
    let h = 1e-6;
    let mut grad = vec![0.0; 8];
    for (k, g) in grad.iter_mut().enumerate().take(4) {
        let (mut p, mut m) = (q, q);
        p[k] += h;
        m[k] -= h;
        let jp = masked(nums(
            &s.ok("panda", "jacobian", &jac(&p)).await["jacobians"],
        ));
        let jm = masked(nums(
            &s.ok("panda", "jacobian", &jac(&m)).await["jacobians"],
        ));
        *g = (w(&jp) - w(&jm)) / (2.0 * h);
    }
    let pinv = j0.clone().pseudo_inverse(1e-12).expect("pinv");
    let proj = DMatrix::identity(8, 8) - &pinv * &j0;
    let want = proj * nalgebra::DVector::from_column_slice(&grad);
    let a = s
        .ok(
            "panda_upper_m",
            "inverse-velocity",
            &json!({"q": q, "twist": [0, 0, 0], "rows": ["vx", "vy", "vz"],
                    "frame": "panda_hand_tcp", "group": "upper",
                    "nullspace_objective": "manipulability"}),
        )
        .await;
    let got = nums(&a["qdot"]);
    assert!(got[4..].iter().all(|x| *x == 0.0), "{got:?}");
    assert!(
        got[..4].iter().any(|x| x.abs() > 1e-3),
        "the objective moves the group: {got:?}"
    );
    for (i, (g, w_)) in got.iter().zip(want.iter()).enumerate() {
        assert!((g - w_).abs() < 1e-6, "q̇[{i}]: {g} vs {w_}");
    }
    s.stop().await;
}
