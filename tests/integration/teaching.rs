//! Errors that teach, on real sockets: what a new user gets wrong first (a flat list
//! of two configurations, a forgotten `batch_size`, a misspelt robot or frame) is
//! answered with what to do, the joints listed and the nearest names, on HTTP/JSON
//! and gRPC alike.

use crate::common::servers::Servers;

use kinserve::api::grpc::pb;
use serde_json::json;
use tonic::Code;

async fn refused(s: &Servers, robot: &str, op: &str, body: serde_json::Value) -> (u16, String) {
    let (status, v) = s.post(robot, op, &body).await;
    let msg = v["error"]["message"]
        .as_str()
        .unwrap_or_default()
        .to_string();
    (status, msg)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn size_mismatches_say_what_to_do_and_list_the_joints() {
    let mut s = Servers::start().await;
    // Two configurations sent flat over HTTP.
    let (st, msg) = refused(&s, "planar_2r", "fk", json!({"q": [0.1, 0.2, 0.3, 0.4]})).await;
    assert_eq!(st, 400);
    assert_eq!(
        msg,
        "q: expected 2 values, got 4 (one per joint: joint1, joint2): 2 configurations? Send them \
         as rows (HTTP/JSON: `[[…], […]]`) or set `batch_size: 2` (gRPC)"
    );
    // The same over gRPC without batch_size.
    let e = s
        .grpc
        .forward_kinematics(pb::ForwardKinematicsRequest {
            robot: "planar_2r".into(),
            q: vec![0.1, 0.2, 0.3, 0.4, 0.5, 0.6],
            ..Default::default()
        })
        .await
        .expect_err("refused");
    assert_eq!(e.code(), Code::InvalidArgument);
    assert!(
        e.message().contains("3 configurations?") && e.message().contains("`batch_size: 3`"),
        "{}",
        e.message()
    );
    // A row of the wrong length; a q̇ of the wrong length: the joints listed.
    let (st, msg) = refused(&s, "planar_2r", "jacobian", json!({"q": [[0.1, 0.2, 0.3]]})).await;
    assert_eq!(st, 400);
    assert!(
        msg.starts_with(
            "q[0]: expected 2 values, got 3 (one per joint: joint1, joint2) in each row"
        ),
        "{msg}"
    );
    let (_, msg) = refused(
        &s,
        "ur5e",
        "frame-velocity",
        json!({"q": vec![0.0; 6], "qdot": [0.1, 0.2]}),
    )
    .await;
    assert_eq!(
        msg,
        "qdot: expected 6 values, got 2 (one per joint: shoulder_pan_joint, shoulder_lift_joint, \
         elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint)"
    );
    // A long chain lists the first ten and says how many more.
    let (_, msg) = refused(&s, "long_chain_32", "fk", json!({"q": [0.0]})).await;
    assert!(msg.contains("… and 22 more)"), "{msg}");
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn unknown_names_get_the_nearest_ones_and_where_the_list_is() {
    let mut s = Servers::start().await;
    let (st, msg) = refused(&s, "pandas", "fk", json!({"q": [0.0]})).await;
    assert_eq!(st, 404);
    assert_eq!(
        msg,
        "unknown robot `pandas`; did you mean `panda`? (the cached robots: GET /v1/robots, gRPC \
         Robots.List)"
    );
    let (st, msg) = refused(&s, "UR5e", "fk", json!({"q": vec![0.0; 6]})).await;
    assert_eq!(st, 404);
    assert!(
        msg.contains("did you mean `ur5e`, `ur5e_dh` or `ur5e_mjcf`?"),
        "{msg}"
    );
    let q = [0.0; 8];
    let (st, msg) = refused(&s, "panda", "jacobian", json!({"q": q, "frame": "tcp"})).await;
    assert_eq!(st, 404);
    assert!(
        msg.starts_with("unknown frame `tcp` on robot `panda`; did you mean `panda_hand_tcp`?"),
        "{msg}"
    );
    assert!(
        msg.ends_with("(the robot's frames: GET /v1/robots/{robot}, gRPC Robots.Get)"),
        "{msg}"
    );
    // Nothing near: only where the list is.
    let e = s
        .grpc
        .jacobian(pb::JacobianRequest {
            robot: "panda".into(),
            q: q.to_vec(),
            frame: "gripper_center_of_everything".into(),
            ..Default::default()
        })
        .await
        .expect_err("refused");
    assert_eq!(e.code(), Code::NotFound);
    assert_eq!(
        e.message(),
        "unknown frame `gripper_center_of_everything` on robot `panda` (the robot's frames: GET \
         /v1/robots/{robot}, gRPC Robots.Get)"
    );
    s.stop().await;
}

/// Degrees sent as radians: q far outside a joint's limits is flagged in the answer by
/// default (`limits: warn`), refused with `error` (the degrees read as radians said),
/// not checked with `ignore`; the same on HTTP/JSON, gRPC (the bulk FK route too),
/// `compute` and the Stream.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn joint_values_outside_their_limits_are_flagged_refused_or_ignored() {
    let mut s = Servers::start().await;
    // panda_joint4 ∈ [−3.0718, −0.0698]: −120 (degrees) is far outside; the second
    // configuration is within every limit.
    let q = json!([
        [0.0, 0.0, 0.0, -120.0, 0.0, 1.5, 0.0, 0.02],
        [0.0, 0.0, 0.0, -1.5, 0.0, 1.5, 0.0, 0.02]
    ]);
    let flat: Vec<f64> = crate::common::servers::nums(&q);
    for op in ["fk", "jacobian", "singularity"] {
        let body = if op == "fk" {
            json!({"q": q})
        } else {
            json!({"q": q, "frame": "panda_hand_tcp"})
        };
        let a = s.ok("panda", op, &body).await;
        assert_eq!(a["out_of_limits_total"], 1, "{op}: {a}");
        let v = &a["out_of_limits"][0];
        assert_eq!(
            (v["configuration"].as_u64(), v["joint"].as_str()),
            (Some(0), Some("panda_joint4")),
            "{op}"
        );
        assert_eq!(v["value"], -120.0);
        assert!(
            (v["lower"].as_f64().unwrap_or(0.0) + 3.0718).abs() < 1e-3,
            "{v}"
        );
    }
    // gRPC, the bulk FK route and Jacobian: the same report.
    let fk = s
        .grpc
        .forward_kinematics(pb::ForwardKinematicsRequest {
            robot: "panda".into(),
            q: flat.clone(),
            batch_size: 2,
            ..Default::default()
        })
        .await
        .expect("fk")
        .into_inner();
    assert_eq!(fk.out_of_limits_total, 1);
    assert_eq!(fk.out_of_limits[0].joint, "panda_joint4");
    assert_eq!(fk.fk.expect("fk").poses.len(), 2 * 3 * 16);
    let c = s
        .grpc
        .compute(pb::ComputeRequest {
            robot: "panda".into(),
            q: flat.clone(),
            batch_size: 2,
            jacobian: Some(pb::JacobianOptions {
                frame: "panda_hand_tcp".into(),
                ..Default::default()
            }),
            ..Default::default()
        })
        .await
        .expect("compute")
        .into_inner();
    assert_eq!((c.out_of_limits_total, c.out_of_limits.len()), (1, 1));
    let a = s
        .stream_one(
            pb::StreamSettings {
                robot: "panda".into(),
                fk: Some(pb::FkOptions::default()),
                ..Default::default()
            },
            flat.clone(),
            2,
        )
        .await;
    assert_eq!(a.out_of_limits_total, 1);
    // error: refused, naming q[0][3], the joint, its limits, and the degrees.
    let (st, msg) = refused(&s, "panda", "fk", json!({"q": q, "limits": "error"})).await;
    assert_eq!(st, 400);
    assert!(
        msg.starts_with(
            "invalid argument `q[0][3]`: joint `panda_joint4` = -120 is outside its limits ["
        ),
        "{msg}"
    );
    assert!(
        msg.contains("(q is in radians: -120° would be -2.094395 rad, within them)"),
        "{msg}"
    );
    let e = s
        .grpc
        .forward_kinematics(pb::ForwardKinematicsRequest {
            robot: "panda".into(),
            q: flat[..8].to_vec(),
            limits: pb::LimitsMode::Error as i32,
            ..Default::default()
        })
        .await
        .expect_err("refused");
    assert_eq!(e.code(), Code::InvalidArgument);
    assert!(
        e.message().starts_with("invalid argument `q[3]`"),
        "{}",
        e.message()
    );
    // ignore: nothing said; within the limits: nothing said either.
    let a = s
        .ok("panda", "fk", &json!({"q": q, "limits": "ignore"}))
        .await;
    assert!(
        a.get("out_of_limits").is_none() && a.get("out_of_limits_total").is_none(),
        "{a}"
    );
    let a = s
        .ok("panda", "fk", &json!({"q": q[1], "limits": "error"}))
        .await;
    assert!(a.get("out_of_limits").is_none(), "{a}");
    // A large batch: the first 100 listed, all counted.
    let many: Vec<Vec<f64>> = (0..150)
        .map(|_| vec![0.0, 0.0, 0.0, -120.0, 0.0, 9.0, 0.0, 0.02])
        .collect();
    let a = s.ok("panda", "fk", &json!({"q": many})).await;
    assert_eq!(a["out_of_limits_total"], 300);
    assert_eq!(a["out_of_limits"].as_array().map(Vec::len), Some(100));
    assert_eq!(a["out_of_limits"][99]["configuration"], 49);
    // A mode that is not one.
    let (st, msg) = refused(&s, "panda", "fk", json!({"q": q, "limits": "sometimes"})).await;
    assert_eq!(st, 400);
    assert!(msg.contains("`sometimes` is not a limits mode"), "{msg}");
    let e = s
        .grpc
        .forward_kinematics(pb::ForwardKinematicsRequest {
            robot: "panda".into(),
            q: flat[..8].to_vec(),
            limits: 9,
            ..Default::default()
        })
        .await
        .expect_err("refused");
    assert!(
        e.message().contains("9 is not a LimitsMode"),
        "{}",
        e.message()
    );
    s.stop().await;
}

/// Uploads as users try them first: the URDF file itself as the body (name and
/// replace in the query), a file path sent instead of the text, a second upload
/// under a taken name, a xacro file.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn uploads_take_the_file_itself_and_explain_what_went_wrong() {
    let s = Servers::start().await;
    let dir = crate::common::robots_dir();
    let urdf = std::fs::read_to_string(dir.join("planar_2r.urdf")).expect("urdf");
    let raw = |query: &str, body: String, ctype: &'static str| {
        s.http
            .post(format!("{}/v1/robots{query}", s.base))
            .header("content-type", ctype)
            .body(body)
            .send()
    };
    let r = raw("?name=raw_2r", urdf.clone(), "application/xml")
        .await
        .expect("upload");
    assert_eq!(r.status().as_u16(), 201);
    let v: serde_json::Value = r.json().await.expect("json");
    assert_eq!(
        (
            v["name"].as_str(),
            v["format"].as_str(),
            v["outcome"].as_str()
        ),
        (Some("raw_2r"), Some("urdf"), Some("created"))
    );
    s.ok("raw_2r", "fk", &json!({"q": [0.1, 0.2]})).await;
    let r = raw("?name=raw_2r", urdf.clone(), "text/xml; charset=utf-8")
        .await
        .expect("again");
    assert_eq!(r.status().as_u16(), 200);
    // Different content under the taken name: the 409 says how to replace it.
    let other = std::fs::read_to_string(dir.join("planar_3r.urdf")).expect("3r");
    let r = raw("?name=raw_2r", other.clone(), "application/xml")
        .await
        .expect("taken");
    assert_eq!(r.status().as_u16(), 409);
    let v: serde_json::Value = r.json().await.expect("json");
    let msg = v["error"]["message"].as_str().unwrap_or_default();
    assert!(
        msg.contains("send `\"replace\": true` (gRPC: replace = true; a raw body: ?replace=true)"),
        "{msg}"
    );
    let r = raw("?name=raw_2r&replace=true", other, "application/xml")
        .await
        .expect("replace");
    assert_eq!(r.status().as_u16(), 200);
    let v: serde_json::Value = r.json().await.expect("json");
    assert_eq!(
        (v["outcome"].as_str(), v["dof"].as_u64()),
        (Some("replaced"), Some(3))
    );
    // MJCF, told by its root element.
    let mjcf = std::fs::read_to_string(dir.join("ur5e.mjcf")).expect("mjcf");
    let r = raw("?name=raw_ur5e", mjcf, "application/xml")
        .await
        .expect("mjcf");
    assert_eq!(r.status().as_u16(), 201);
    let v: serde_json::Value = r.json().await.expect("json");
    assert_eq!(v["format"], "mjcf");
    // The query's mistakes, named.
    for (query, text) in [
        (
            "",
            "`name`: missing: a raw XML upload names the robot in the query",
        ),
        (
            "?name=x&replace=maybe",
            "`replace`: `maybe` is not true or false",
        ),
        (
            "?name=x&format=sdf",
            "`format`: `sdf` is not an XML model format",
        ),
    ] {
        let r = raw(query, urdf.clone(), "application/xml")
            .await
            .expect("bad query");
        assert_eq!(r.status().as_u16(), 400, "{query}");
        let v: serde_json::Value = r.json().await.expect("json");
        let msg = v["error"]["message"].as_str().unwrap_or_default();
        assert!(msg.contains(text), "{query}: {msg}");
    }
    // A file path instead of the document: recognised and explained, on both transports.
    let (st, v) = s
        .post_robots(&json!({"name": "p", "urdf": "robots/panda.urdf"}))
        .await;
    assert_eq!(st, 400);
    assert_eq!(v["error"]["code"], "invalid_urdf");
    let msg = v["error"]["message"].as_str().unwrap_or_default();
    assert!(
        msg.contains("`robots/panda.urdf` looks like a file path, not the model's text"),
        "{msg}"
    );
    assert!(msg.contains("jq -n --rawfile u robots/panda.urdf"), "{msg}");
    let e = s
        .robots()
        .await
        .upload(pb::UploadRequest {
            name: "p".into(),
            model: Some(pb::upload_request::Model::Mjcf("/home/me/arm.xml".into())),
            ..Default::default()
        })
        .await
        .expect_err("refused");
    assert_eq!(e.code(), Code::InvalidArgument);
    assert!(
        e.message()
            .contains("`/home/me/arm.xml` looks like a file path"),
        "{}",
        e.message()
    );
    // xacro: the command that expands it.
    let xacro = r#"<robot name="r" xmlns:xacro="http://www.ros.org/wiki/xacro"><xacro:property name="x" value="1"/><link name="a"/></robot>"#;
    let r = raw("?name=x", xacro.into(), "application/xml")
        .await
        .expect("xacro");
    let v: serde_json::Value = r.json().await.expect("json");
    let msg = v["error"]["message"].as_str().unwrap_or_default();
    assert!(
        msg.contains("`xacro robot.urdf.xacro > robot.urdf`"),
        "{msg}"
    );
    s.stop().await;
}
