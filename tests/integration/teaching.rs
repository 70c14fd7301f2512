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
    assert!(msg.contains("did you mean `ur5e` or `ur5e_dh`?"), "{msg}");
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
