//! Joints by name, on real sockets: `q` as an object `{"joint": value}` or a matrix in
//! the order of `joint_names`, the joints left out from a named state (`fill_from`),
//! answered with the same bits as q in q order on HTTP/JSON, gRPC, `compute` and the
//! Stream; unknown, repeated and missing joints named.

use crate::common::servers::{Servers, nums, same_bits};

use kinserve::api::grpc::pb;
use serde_json::{Value, json};
use tonic::Code;

const PANDA: [&str; 8] = [
    "panda_joint1",
    "panda_joint2",
    "panda_joint3",
    "panda_joint4",
    "panda_joint5",
    "panda_joint6",
    "panda_joint7",
    "panda_finger_joint1",
];

fn message(v: &Value) -> String {
    v["error"]["message"]
        .as_str()
        .unwrap_or_default()
        .to_string()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn joints_by_name_are_q_in_q_order() {
    let mut s = Servers::start().await;
    let rows = [
        [0.3, -0.5, 0.2, -2.0, 0.4, 1.8, 0.8, 0.02],
        [2.5, 1.2, -2.0, -0.3, 2.7, 0.1, -2.6, 0.03],
    ];
    // A shuffled order: the columns' joints.
    let order = [7usize, 3, 0, 5, 1, 6, 2, 4];
    let names: Vec<&str> = order.iter().map(|&i| PANDA[i]).collect();
    let shuffled: Vec<Vec<f64>> = rows
        .iter()
        .map(|r| order.iter().map(|&i| r[i]).collect())
        .collect();
    let body = |q: Value, extra: Value| {
        let mut b = json!({"q": q, "frame": "panda_hand_tcp"});
        if let (Some(b), Some(e)) = (b.as_object_mut(), extra.as_object()) {
            b.extend(e.clone());
        }
        b
    };
    let want = s
        .ok("panda", "jacobian", &body(json!(rows), json!({})))
        .await;
    let got = s
        .ok(
            "panda",
            "jacobian",
            &body(json!(shuffled), json!({"joint_names": names})),
        )
        .await;
    same_bits(
        "joint_names",
        &nums(&got["jacobians"]),
        &nums(&want["jacobians"]),
    );
    // One configuration as an object, any key order.
    let obj: serde_json::Map<String, Value> = order
        .iter()
        .rev()
        .map(|&i| (PANDA[i].to_string(), json!(rows[1][i])))
        .collect();
    let one = s
        .ok("panda", "jacobian", &body(Value::Object(obj), json!({})))
        .await;
    let single = s
        .ok("panda", "jacobian", &body(json!(rows[1]), json!({})))
        .await;
    same_bits(
        "q object",
        &nums(&one["jacobians"]),
        &nums(&single["jacobians"]),
    );
    // The finger left out: refused with the names, or taken from a named state.
    let arm: serde_json::Map<String, Value> = (0..7)
        .map(|i| (PANDA[i].to_string(), json!(rows[0][i])))
        .collect();
    let (st, v) = s.post("panda", "fk", &json!({"q": arm})).await;
    assert_eq!(st, 400);
    assert_eq!(
        message(&v),
        "invalid argument `q`: no value for the joints panda_finger_joint1: give them, or `fill_from` a named state (ready, open, closed, zero, middle)"
    );
    let filled = s
        .ok("panda", "fk", &json!({"q": arm, "fill_from": "middle"}))
        .await;
    let mut mid = rows[0];
    mid[7] = 0.02; // the middle of [0, 0.04]
    let direct = s.ok("panda", "fk", &json!({"q": mid})).await;
    same_bits(
        "fill_from middle",
        &nums(&filled["poses"]),
        &nums(&direct["poses"]),
    );
    let zero = s
        .ok("panda", "fk", &json!({"q": arm, "fill_from": "zero"}))
        .await;
    mid[7] = 0.0;
    let direct = s.ok("panda", "fk", &json!({"q": mid})).await;
    same_bits(
        "fill_from zero",
        &nums(&zero["poses"]),
        &nums(&direct["poses"]),
    );
    // compute, gRPC single op, compute and the Stream with joint_names.
    let c = s
        .ok(
            "panda",
            "compute",
            &json!({"q": shuffled, "joint_names": names, "jacobian": {"frame": "panda_hand_tcp"}}),
        )
        .await;
    same_bits(
        "compute",
        &nums(&c["jacobian"]["jacobians"]),
        &nums(&want["jacobians"]),
    );
    let flat: Vec<f64> = shuffled.iter().flatten().copied().collect();
    let names: Vec<String> = names.iter().map(|n| n.to_string()).collect();
    let g = s
        .grpc
        .jacobian(pb::JacobianRequest {
            robot: "panda".into(),
            q: flat.clone(),
            batch_size: 2,
            frame: "panda_hand_tcp".into(),
            joint_names: names.clone(),
            ..Default::default()
        })
        .await
        .expect("grpc")
        .into_inner()
        .jacobian
        .expect("jacobian");
    same_bits("gRPC", &g.jacobians, &nums(&want["jacobians"]));
    let a = s
        .stream_one(
            pb::StreamSettings {
                robot: "panda".into(),
                jacobian: Some(pb::JacobianOptions {
                    frame: "panda_hand_tcp".into(),
                    ..Default::default()
                }),
                joint_names: names.clone(),
                ..Default::default()
            },
            flat,
            2,
        )
        .await;
    same_bits(
        "stream",
        &a.jacobian.expect("jacobian").jacobians,
        &nums(&want["jacobians"]),
    );
    s.stop().await;
}

/// The answers that return q or q̇ name their columns, on both transports.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn answers_name_their_columns() {
    let mut s = Servers::start().await;
    let q = [0.3, -0.5, 0.2, -2.0, 0.4, 1.8, 0.8, 0.02];
    let v = s
        .ok(
            "panda",
            "inverse-velocity",
            &json!({"q": q, "frame": "panda_hand_tcp", "twist": [0, 0, 0, 0.1, 0, 0]}),
        )
        .await;
    assert_eq!(v["joint_names"], json!(PANDA));
    let fk = s
        .ok(
            "panda",
            "fk",
            &json!({"q": q, "frames": ["panda_hand_tcp"]}),
        )
        .await;
    let ik = s
        .ok(
            "panda",
            "ik",
            &json!({"targets": fk["poses"][0], "frame": "panda_hand_tcp"}),
        )
        .await;
    assert_eq!(ik["joint_names"], json!(PANDA));
    let g = s
        .grpc
        .inverse_velocity(pb::InverseVelocityRequest {
            robot: "panda".into(),
            q: q.to_vec(),
            frame: "panda_hand_tcp".into(),
            twist: vec![0.0, 0.0, 0.0, 0.1, 0.0, 0.0],
            ..Default::default()
        })
        .await
        .expect("grpc")
        .into_inner()
        .inverse_velocity
        .expect("velocity");
    assert_eq!(g.joint_names, PANDA);
    let targets = nums(&fk["poses"][0]);
    let gi = s
        .grpc
        .inverse_kinematics(pb::InverseKinematicsRequest {
            robot: "panda".into(),
            targets,
            frame: "panda_hand_tcp".into(),
            ..Default::default()
        })
        .await
        .expect("grpc ik")
        .into_inner();
    assert_eq!(gi.joint_names, PANDA);
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_joint_names_are_named() {
    let mut s = Servers::start().await;
    let q8 = json!([0.0, 0.0, 0.0, -1.5, 0.0, 1.5, 0.0, 0.02]);
    let cases = [
        (
            json!({"q": {"panda_joint9": 0.1}, "fill_from": "middle"}),
            "invalid argument `joint_names[0]`: `panda_joint9` is not a joint of the robot; did you mean `panda_joint1`",
        ),
        (
            json!({"q": [0.1, 0.2], "joint_names": ["panda_joint1", "panda_joint1"], "fill_from": "middle"}),
            "invalid argument `joint_names[1]`: `panda_joint1` is named twice",
        ),
        (
            json!({"q": [0.1, 0.2], "joint_names": ["panda_joint1"]}),
            "invalid argument `q`: 2 values per configuration, but `joint_names` names 1 joints",
        ),
        (
            json!({"q": {"panda_joint1": 0.1}, "fill_from": "home"}),
            "invalid argument `fill_from`: `home` is not a named state of the robot (states: ready, open, closed, zero, middle)",
        ),
        (
            json!({"q": q8, "fill_from": "middle"}),
            "invalid argument `fill_from`: `middle` fills the joints `joint_names` leaves out: give joint_names too",
        ),
        (
            json!({"q": {"panda_joint1": 0.1}, "joint_names": ["panda_joint1"]}),
            "invalid argument `joint_names`: q is an object of joint values by name already",
        ),
    ];
    for (body, text) in cases {
        let (st, v) = s.post("panda", "fk", &body).await;
        assert_eq!(st, 400, "{body}");
        assert!(message(&v).starts_with(text), "{body}: {}", message(&v));
    }
    // gRPC: the same words.
    let e = s
        .grpc
        .forward_kinematics(pb::ForwardKinematicsRequest {
            robot: "panda".into(),
            q: vec![0.1],
            joint_names: vec!["panda_joint9".into()],
            fill_from: "middle".into(),
            ..Default::default()
        })
        .await
        .expect_err("refused");
    assert_eq!(e.code(), Code::InvalidArgument);
    assert!(
        e.message()
            .contains("`panda_joint9` is not a joint of the robot"),
        "{}",
        e.message()
    );
    s.stop().await;
}
