//! For the same request, HTTP/JSON and gRPC return the same numbers, bit for bit
//! (serde_json writes the shortest representation that round-trips, so parsing the
//! JSON gives back the exact doubles). Both servers run from one `server::start`.

use crate::common;
use crate::common::servers::{nums, same_bits};

use std::path::PathBuf;

use kinserve::api::grpc::pb;
use kinserve::server::{ServerConfig, start};
use pb::kinematics_client::KinematicsClient;
use serde_json::{Value, json};

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn http_and_grpc_agree_bit_for_bit() {
    let running = start(ServerConfig {
        http_addr: "127.0.0.1:0".parse().expect("addr"),
        grpc_addr: "127.0.0.1:0".parse().expect("addr"),
        robots_dir: Some(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("robots")),
        threads: 2,
        ..ServerConfig::default()
    })
    .await
    .expect("start");
    let http = reqwest::Client::new();
    let base = format!("http://{}", running.http_addr);
    let mut grpc = KinematicsClient::connect(format!("http://{}", running.grpc_addr))
        .await
        .expect("connect");

    for (robot, file, frame) in [
        ("panda", "panda.urdf", "panda_link8"),
        ("ur5e_dh", "ur5e.dh.json", "tool0"),
        ("dual_arm", "dual_arm.urdf", "left_tcp"),
    ] {
        let model = common::bundled(file);
        let n = model.dof();
        let mut rng = common::rng(99);
        let qs: Vec<Vec<f64>> = (0..7).map(|_| common::random_q(&model, &mut rng)).collect();
        let flat: Vec<f64> = qs.iter().flatten().copied().collect();
        let twist = [0.01, -0.02, 0.03, 0.1, -0.05, 0.02];
        let wrench = [0.5, -0.2, 0.1, 3.0, -4.0, 10.0];
        let body = json!({
            "q": qs,
            "fk": {"frames": [frame]},
            "jacobian": {"frame": frame, "reference": "frame", "rows": ["vz", "wx", "vx"], "point": [0.0, 0.0, 0.1]},
            "inverse_velocity": {"frame": frame, "twist": twist, "damping": 0.02},
            "singularity": {"frame": frame, "threshold": 0.01},
            "static_torque": {"frame": frame, "wrench": wrench, "gravity": [0.0, 0.0, -9.81]},
        });
        let r = http
            .post(format!("{base}/v1/robots/{robot}/compute"))
            .json(&body)
            .send()
            .await
            .expect("http");
        assert_eq!(r.status().as_u16(), 200);
        let h: Value = r.json().await.expect("json");
        let req = pb::ComputeRequest {
            robot: robot.into(),
            q: flat,
            batch_size: qs.len() as u32,
            fk: Some(pb::FkOptions {
                frames: vec![frame.into()],
                ..Default::default()
            }),
            jacobian: Some(pb::JacobianOptions {
                frame: frame.into(),
                reference: pb::Reference::Frame as i32,
                rows: vec!["vz".into(), "wx".into(), "vx".into()],
                point: vec![0.0, 0.0, 0.1],
                ..Default::default()
            }),
            inverse_velocity: Some(pb::InverseVelocityOptions {
                frame: frame.into(),
                twist: twist.to_vec(),
                damping: Some(0.02),
                ..Default::default()
            }),
            singularity: Some(pb::SingularityOptions {
                frame: frame.into(),
                threshold: Some(0.01),
                ..Default::default()
            }),
            static_torque: Some(pb::StaticTorqueOptions {
                frame: frame.into(),
                wrench: wrench.to_vec(),
                gravity: Some(pb::Gravity {
                    mode: pb::GravityMode::On as i32,
                    vector: vec![0.0, 0.0, -9.81],
                }),
                ..Default::default()
            }),
            ..Default::default()
        };
        let g = grpc.compute(req).await.expect("grpc").into_inner();
        assert_eq!(g.dof as usize, n);
        let (fk, jac, vel, sing, tq) = (
            g.fk.expect("fk"),
            g.jacobian.expect("jacobian"),
            g.inverse_velocity.expect("velocity"),
            g.singularity.expect("singularity"),
            g.static_torque.expect("torque"),
        );
        same_bits("poses", &nums(&h["fk"]["poses"]), &fk.poses);
        same_bits(
            "jacobians",
            &nums(&h["jacobian"]["jacobians"]),
            &jac.jacobians,
        );
        same_bits("qdot", &nums(&h["inverse_velocity"]["qdot"]), &vel.qdot);
        same_bits(
            "sigma_min",
            &nums(&h["inverse_velocity"]["sigma_min"]),
            &vel.sigma_min,
        );
        same_bits(
            "residual",
            &nums(&h["inverse_velocity"]["residual"]),
            &vel.residual,
        );
        let rank: Vec<f64> = vel.rank.iter().map(|&r| f64::from(r)).collect();
        same_bits("rank", &nums(&h["inverse_velocity"]["rank"]), &rank);
        same_bits(
            "singular_values",
            &nums(&h["singularity"]["singular_values"]),
            &sing.singular_values,
        );
        same_bits(
            "manipulability",
            &nums(&h["singularity"]["manipulability"]),
            &sing.manipulability,
        );
        same_bits(
            "condition_number",
            &nums(&h["singularity"]["condition_number"]),
            &sing.condition_number,
        );
        same_bits(
            "lost_direction",
            &nums(&h["singularity"]["lost_direction"]),
            &sing.lost_direction,
        );
        same_bits(
            "null_motion",
            &nums(&h["singularity"]["null_motion"]),
            &sing.null_motion,
        );
        let singular: Vec<f64> = sing
            .singular
            .iter()
            .map(|&b| f64::from(u8::from(b)))
            .collect();
        same_bits("singular", &nums(&h["singularity"]["singular"]), &singular);
        same_bits("torque", &nums(&h["static_torque"]["torque"]), &tq.torque);
        same_bits(
            "gravity_torque",
            &nums(&h["static_torque"]["gravity_torque"]),
            &tq.gravity_torque,
        );
        assert_eq!(h["jacobian"]["columns"], json!(jac.columns));
        assert_eq!(h["inverse_velocity"]["rows"], json!(vel.rows));
    }
    running.shutdown().await.expect("shutdown");
}
