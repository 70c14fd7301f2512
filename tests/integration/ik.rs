//! `POST /v1/robots/{robot}/ik` over a real socket: reachable targets (4×4 and
//! xyz+quaternion) solved and every success re-verified here by FK and the URDF
//! limits, a single target unbatched, an unreachable one answered 200 with
//! `converged: false`, both elbows of the 2R arm, a trajectory without branch flips,
//! the same bits with one CPU thread or two, and the bad inputs with their codes.

use crate::common;

use kinserve::Workspace;
use kinserve::algo::{forward_kinematics, frame_pose};
use kinserve::model::RobotModel;
use kinserve::service::{IkRequest, Limits, PoseFormat, Service};
use serde_json::{Value, json};

async fn post(base: &str, path: &str, body: &Value) -> (u16, Value) {
    let r = reqwest::Client::new()
        .post(format!("{base}{path}"))
        .json(body)
        .send()
        .await
        .expect("send");
    let status = r.status().as_u16();
    (status, r.json().await.unwrap_or(Value::Null))
}

fn pose_of(model: &RobotModel, frame: &str, q: &[f64]) -> kinserve::math::Pose {
    let mut ws = Workspace::new(model);
    forward_kinematics(model, &mut ws, q).expect("fk");
    frame_pose(model, &ws, model.frame_id(frame).expect("frame"))
}

fn matrix_json(p: &kinserve::math::Pose) -> Value {
    let m = p.to_matrix();
    json!(
        (0..4)
            .map(|r| (0..4).map(|c| m[(r, c)]).collect::<Vec<_>>())
            .collect::<Vec<_>>()
    )
}

fn xyzq_json(p: &kinserve::math::Pose) -> Value {
    let q = p.quaternion_wxyz();
    json!([p.pos.x, p.pos.y, p.pos.z, q[0], q[1], q[2], q[3]])
}

/// Position and orientation error of `q` against `target`, computed here: the angle
/// as atan2(‖vee(R − Rᵀ)‖/2, (tr R − 1)/2) of R = R_targetᵀ R(q).
fn errors(model: &RobotModel, frame: &str, q: &[f64], target: &kinserve::math::Pose) -> (f64, f64) {
    let p = pose_of(model, frame, q);
    let r = target.rot.transpose() * p.rot;
    let vee = nalgebra::Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    );
    (
        (target.pos - p.pos).norm(),
        (0.5 * vee.norm()).atan2(0.5 * (r.trace() - 1.0)),
    )
}

fn inside_limits(model: &RobotModel, q: &[f64]) -> bool {
    model
        .actuated
        .iter()
        .zip(q)
        .all(|(j, &x)| x >= j.lower && x <= j.upper)
}

fn as_vec(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

/// Every answered target: a success is re-verified; the reported errors are those of q.
fn verify(model: &RobotModel, frame: &str, targets: &[kinserve::math::Pose], a: &Value) -> usize {
    let mut ok = 0;
    for (i, t) in targets.iter().enumerate() {
        let q = as_vec(&a["q"][i]);
        let (ep, eo) = errors(model, frame, &q, t);
        let (rp, ro) = (
            a["position_error"][i].as_f64().expect("number"),
            a["orientation_error"][i].as_f64().expect("number"),
        );
        assert!(
            (ep - rp).abs() < 1e-12 && (eo - ro).abs() < 1e-9,
            "target {i}: ({rp}, {ro}) vs ({ep}, {eo})"
        );
        assert!(
            inside_limits(model, &q),
            "target {i}: q outside the limits: {q:?}"
        );
        if a["converged"][i] == json!(true) {
            assert!(
                ep <= 1e-6 && eo <= 1e-6,
                "target {i}: false success ({ep}, {eo})"
            );
            ok += 1;
        }
    }
    ok
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn reachable_targets_are_solved_and_every_success_holds() {
    let (base, _stop) = common::start_http(Limits::default(), None, true).await;
    let mut rng = common::rng(14);
    for (robot, file, frame, count) in [
        ("panda", "panda.urdf", "panda_hand_tcp", 60),
        ("ur5e", "ur5e.urdf", "tool0", 60),
        ("iiwa14", "iiwa14.urdf", "iiwa_link_ee", 60),
    ] {
        let model = common::bundled(file);
        let targets: Vec<_> = (0..count)
            .map(|_| pose_of(&model, frame, &common::random_q(&model, &mut rng)))
            .collect();
        for form in ["matrix", "xyzq"] {
            let ts: Vec<Value> = targets
                .iter()
                .map(|t| {
                    if form == "matrix" {
                        matrix_json(t)
                    } else {
                        xyzq_json(t)
                    }
                })
                .collect();
            let (status, a) = post(
                &base,
                &format!("/v1/robots/{robot}/ik"),
                &json!({"targets": ts, "frame": frame}),
            )
            .await;
            assert_eq!(status, 200, "{robot} {form}: {a}");
            let ok = verify(&model, frame, &targets, &a);
            assert!(
                ok * 100 >= count * 98,
                "{robot} {form}: {ok}/{count} converged"
            );
            assert_eq!(a["frames"], json!([frame]));
            assert_eq!(
                a["tolerance"],
                json!({"position": 1e-6, "orientation": 1e-6})
            );
        }
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn single_unreachable_trajectory_and_both_elbows() {
    let (base, _stop) = common::start_http(Limits::default(), None, true).await;
    let ur5e = common::bundled("ur5e.urdf");
    // A single target: unbatched answer.
    let goal = [0.3, -1.2, 1.4, -0.8, 1.1, 0.4];
    let t = pose_of(&ur5e, "tool0", &goal);
    let (s, a) = post(
        &base,
        "/v1/robots/ur5e/ik",
        &json!({"targets": matrix_json(&t)}),
    )
    .await;
    assert_eq!(s, 200, "{a}");
    assert_eq!(a["converged"], json!(true), "{a}");
    assert_eq!(a["q"].as_array().map(Vec::len), Some(6));
    let (ep, eo) = errors(&ur5e, "tool0", &as_vec(&a["q"]), &t);
    assert!(ep <= 1e-6 && eo <= 1e-6);

    // Out of reach: 200, not converged, the best attempt's own errors.
    let far = json!([[1, 0, 0, 3.0], [0, 1, 0, 0], [0, 0, 1, 0.5], [0, 0, 0, 1]]);
    let (s, a) = post(
        &base,
        "/v1/robots/ur5e/ik",
        &json!({"targets": far, "max_attempts": 3}),
    )
    .await;
    assert_eq!(s, 200, "{a}");
    assert_eq!(a["converged"], json!(false));
    assert_eq!(a["attempts"], json!(3));
    assert!(a["position_error"].as_f64().expect("number") > 1.5, "{a}");

    // The 2R arm, position only, k = 2: the two elbows, nearest the seed first.
    let (s, a) = post(
        &base,
        "/v1/robots/planar_2r/ik",
        &json!({"targets": [1.2, 0.5, 0.0, 1, 0, 0, 0], "rows": ["vx", "vy"], "solutions": 2, "seeds": [0.3, 0.3]}),
    )
    .await;
    assert_eq!(s, 200, "{a}");
    let sols = a["solutions"].as_array().expect("solutions");
    assert_eq!(sols.len(), 2, "{a}");
    let elbows: Vec<f64> = sols.iter().map(|s| as_vec(&s["q"])[1]).collect();
    assert!(
        elbows[0] * elbows[1] < 0.0,
        "both signs of the elbow: {elbows:?}"
    );
    assert_eq!(a["q"], sols[0]["q"]);

    // A trajectory along a smooth joint path: every target solved, neighbours close.
    let panda = common::bundled("panda.urdf");
    let path: Vec<Vec<f64>> = (0..40)
        .map(|k| {
            let s = k as f64 / 39.0;
            vec![
                0.2 + s,
                -0.4 + 0.5 * s,
                0.1,
                -2.0 + 0.6 * s,
                0.3 * s,
                1.6 + 0.4 * s,
                0.5 - s,
                0.02,
            ]
        })
        .collect();
    let targets: Vec<_> = path
        .iter()
        .map(|q| pose_of(&panda, "panda_hand_tcp", q))
        .collect();
    let ts: Vec<Value> = targets.iter().map(matrix_json).collect();
    let body =
        json!({"targets": ts, "frame": "panda_hand_tcp", "trajectory": true, "seeds": path[0]});
    let (s, a) = post(&base, "/v1/robots/panda/ik", &body).await;
    assert_eq!(s, 200, "{a}");
    assert_eq!(
        verify(&panda, "panda_hand_tcp", &targets, &a),
        targets.len(),
        "{a}"
    );
    for k in 1..targets.len() {
        let (q0, q1) = (as_vec(&a["q"][k - 1]), as_vec(&a["q"][k]));
        let step = q0
            .iter()
            .zip(&q1)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        assert!(
            step <= 0.5,
            "targets {} → {k}: a joint moved {step} rad",
            k - 1
        );
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_same_request_gives_the_same_bits_on_one_thread_and_two() {
    let (base, _stop) = common::start_http(Limits::default(), None, true).await;
    let model = common::bundled("panda.urdf");
    let mut rng = common::rng(3);
    let targets: Vec<_> = (0..40)
        .map(|_| {
            pose_of(
                &model,
                "panda_hand_tcp",
                &common::random_q(&model, &mut rng),
            )
        })
        .collect();
    let body = json!({"targets": targets.iter().map(matrix_json).collect::<Vec<_>>(), "frame": "panda_hand_tcp", "rng_seed": 9});
    let (_, a) = post(&base, "/v1/robots/panda/ik", &body).await;
    let one = Service::new(Limits::default(), 1).expect("service");
    one.registry
        .load_dir(&common::robots_dir())
        .expect("robots");
    one.set_ready(true);
    let data: Vec<f64> = targets
        .iter()
        .flat_map(|t| {
            let m = t.to_matrix();
            (0..16).map(move |k| m[(k / 4, k % 4)])
        })
        .collect();
    let req = IkRequest {
        targets: kinserve::service::Matrix::batch("targets", data, targets.len()).expect("matrix"),
        format: PoseFormat::Matrix,
        frames: vec!["panda_hand_tcp".into()],
        rows: kinserve::algo::RowSet::all(),
        position_tolerance: None,
        orientation_tolerance: None,
        seeds: None,
        seed_joint_names: None,
        seed_fill_from: None,
        group: None,
        max_iterations: None,
        max_attempts: None,
        rng_seed: Some(9),
        solutions: None,
        select: Default::default(),
        free_base: false,
        trajectory: false,
        max_step: None,
    };
    let r = one
        .inverse_kinematics("panda", req, None)
        .await
        .expect("solve");
    for (i, o) in r.targets.iter().enumerate() {
        let got = as_vec(&a["q"][i]);
        let bits: Vec<u64> = got.iter().map(|x| x.to_bits()).collect();
        let want: Vec<u64> = o.solutions[0].q.iter().map(|x| x.to_bits()).collect();
        assert_eq!(bits, want, "target {i}");
        assert_eq!(a["iterations"][i], json!(o.iterations));
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_inputs_are_refused_naming_the_field() {
    let (base, _stop) = common::start_http(Limits::default(), None, true).await;
    let eye = json!([[1, 0, 0, 0.4], [0, 1, 0, 0], [0, 0, 1, 0.5], [0, 0, 0, 1]]);
    let skew = json!([[1, 0.1, 0, 0.4], [0, 1, 0, 0], [0, 0, 1, 0.5], [0, 0, 0, 1]]);
    let bottom = json!([[1, 0, 0, 0.4], [0, 1, 0, 0], [0, 0, 1, 0.5], [0, 0, 1, 1]]);
    for (robot, body, status, code, needle) in [
        (
            "ur5e",
            json!({"targets": [eye.clone(), skew]}),
            400,
            "invalid_argument",
            "targets[1]",
        ),
        (
            "ur5e",
            json!({"targets": bottom}),
            400,
            "invalid_argument",
            "bottom row",
        ),
        (
            "ur5e",
            json!({"targets": [0.4, 0, 0.5, 0.5, 0, 0, 0]}),
            400,
            "invalid_argument",
            "norm 0.5",
        ),
        (
            "ur5e",
            json!({"targets": [[1, 2, 3]]}),
            400,
            "invalid_argument",
            "shape",
        ),
        (
            "ur5e",
            json!({"targets": eye.clone(), "seeds": [0, 0, 0]}),
            400,
            "size_mismatch",
            "seeds",
        ),
        (
            "ur5e",
            json!({"targets": eye.clone(), "max_iterations": 5000}),
            400,
            "invalid_argument",
            "max_iterations",
        ),
        (
            "ur5e",
            json!({"targets": eye.clone(), "solutions": 17}),
            400,
            "invalid_argument",
            "solutions",
        ),
        (
            "ur5e",
            json!({"targets": eye.clone(), "tolerance": {"position": -1}}),
            400,
            "invalid_argument",
            "tolerance.position",
        ),
        (
            "ur5e",
            json!({"targets": eye.clone(), "select": "best"}),
            400,
            "invalid_argument",
            "select",
        ),
        (
            "ur5e",
            json!({"targets": eye.clone(), "max_step": 0.1}),
            400,
            "invalid_argument",
            "max_step",
        ),
        (
            "ur5e",
            json!({"targets": eye.clone(), "frame": "nope"}),
            404,
            "unknown_frame",
            "nope",
        ),
        (
            "nobody",
            json!({"targets": eye.clone()}),
            404,
            "unknown_robot",
            "nobody",
        ),
        (
            "dual_arm",
            json!({"targets": eye.clone()}),
            400,
            "frame_required",
            "tips",
        ),
        (
            "ur5e",
            json!({"targets": eye, "colour": 1}),
            400,
            "invalid_json",
            "colour",
        ),
    ] {
        let (s, a) = post(&base, &format!("/v1/robots/{robot}/ik"), &body).await;
        assert_eq!(
            (s, a["error"]["code"].as_str()),
            (status, Some(code)),
            "{body}: {a}"
        );
        let msg = a["error"]["message"].as_str().unwrap_or("");
        assert!(
            msg.contains(needle),
            "{body}: `{msg}` should name `{needle}`"
        );
    }
}

/// gRPC `Kinematics/InverseKinematics` answers what HTTP answers, bit for bit, in both
/// pose formats and with k = 2; bad input is INVALID_ARGUMENT / NOT_FOUND naming the
/// field.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn grpc_answers_as_http_bit_for_bit() {
    use kinserve::api::grpc::pb;
    use kinserve::server::{ServerConfig, start};
    let running = start(ServerConfig {
        http_addr: "127.0.0.1:0".parse().expect("addr"),
        grpc_addr: "127.0.0.1:0".parse().expect("addr"),
        robots_dir: Some(common::robots_dir()),
        threads: 2,
        ..ServerConfig::default()
    })
    .await
    .expect("start");
    let base = format!("http://{}", running.http_addr);
    let mut grpc =
        pb::kinematics_client::KinematicsClient::connect(format!("http://{}", running.grpc_addr))
            .await
            .expect("connect");
    let model = common::bundled("iiwa14.urdf");
    let mut rng = common::rng(21);
    let targets: Vec<_> = (0..12)
        .map(|_| pose_of(&model, "iiwa_link_ee", &common::random_q(&model, &mut rng)))
        .collect();
    for (format, solutions) in [(PoseFormat::Matrix, 1u32), (PoseFormat::XyzQuat, 2)] {
        let (json_targets, flat): (Vec<Value>, Vec<f64>) = match format {
            PoseFormat::Matrix => (
                targets.iter().map(matrix_json).collect(),
                targets
                    .iter()
                    .flat_map(|t| {
                        let m = t.to_matrix();
                        (0..16).map(move |k| m[(k / 4, k % 4)])
                    })
                    .collect(),
            ),
            PoseFormat::XyzQuat => (
                targets.iter().map(xyzq_json).collect(),
                targets.iter().flat_map(|t| as_vec(&xyzq_json(t))).collect(),
            ),
        };
        let (s, a) = post(
            &base,
            "/v1/robots/iiwa14/ik",
            &json!({"targets": json_targets, "solutions": solutions, "rng_seed": 5}),
        )
        .await;
        assert_eq!(s, 200, "{a}");
        let g = grpc
            .inverse_kinematics(pb::InverseKinematicsRequest {
                robot: "iiwa14".into(),
                targets: flat,
                batch_size: targets.len() as u32,
                format: if format == PoseFormat::Matrix {
                    pb::PoseFormat::Matrix
                } else {
                    pb::PoseFormat::XyzQuat
                } as i32,
                solutions: Some(solutions),
                rng_seed: Some(5),
                ..Default::default()
            })
            .await
            .expect("grpc ik")
            .into_inner();
        assert_eq!(g.targets.len(), targets.len());
        assert!(g.batched);
        for (i, t) in g.targets.iter().enumerate() {
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&t.q), bits(&as_vec(&a["q"][i])), "target {i}");
            assert_eq!(json!(t.converged), a["converged"][i]);
            assert_eq!(
                t.position_error.to_bits(),
                a["position_error"][i].as_f64().expect("n").to_bits()
            );
            assert_eq!(
                t.orientation_error.to_bits(),
                a["orientation_error"][i].as_f64().expect("n").to_bits()
            );
            assert_eq!(json!(t.iterations), a["iterations"][i]);
            if solutions > 1 {
                let hs = a["solutions"][i].as_array().expect("solutions");
                assert_eq!(t.solutions.len(), hs.len());
                for (gs, hs) in t.solutions.iter().zip(hs) {
                    assert_eq!(bits(&gs.q), bits(&as_vec(&hs["q"])));
                }
            } else {
                assert!(t.solutions.is_empty());
            }
        }
    }
    for (req, code, needle) in [
        (
            pb::InverseKinematicsRequest {
                robot: "iiwa14".into(),
                targets: vec![0.0; 15],
                ..Default::default()
            },
            tonic::Code::InvalidArgument,
            "targets",
        ),
        (
            pb::InverseKinematicsRequest {
                robot: "iiwa14".into(),
                targets: vec![
                    1.0, 0.0, 0.0, 0.3, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.5, 0.0, 0.0, 0.0, 1.0,
                ],
                seeds: vec![0.0; 3],
                ..Default::default()
            },
            tonic::Code::InvalidArgument,
            "seeds",
        ),
        (
            pb::InverseKinematicsRequest {
                robot: "iiwa14".into(),
                targets: vec![0.0, 0.0, 0.5, f64::NAN, 0.0, 0.0, 0.0],
                format: pb::PoseFormat::XyzQuat as i32,
                ..Default::default()
            },
            tonic::Code::InvalidArgument,
            "targets[3]",
        ),
        (
            pb::InverseKinematicsRequest {
                robot: "iiwa14".into(),
                targets: vec![0.0; 7],
                format: 9,
                ..Default::default()
            },
            tonic::Code::InvalidArgument,
            "format",
        ),
        (
            pb::InverseKinematicsRequest {
                robot: "nobody".into(),
                targets: vec![0.0; 7],
                format: 2,
                ..Default::default()
            },
            tonic::Code::NotFound,
            "nobody",
        ),
    ] {
        let e = grpc.inverse_kinematics(req).await.expect_err("refused");
        assert_eq!(e.code(), code, "{}", e.message());
        assert!(
            e.message().contains(needle),
            "`{}` should name `{needle}`",
            e.message()
        );
    }
}

/// An IK stream: each message without seeds starts from the stream's last answer, and
/// its answer is the unary call's with that seed, bit for bit; mixing IK with the
/// other parts, or giving a twist to an IK message, is INVALID_ARGUMENT.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_ik_stream_seeds_each_message_from_its_last_answer() {
    use kinserve::api::grpc::pb;
    use kinserve::server::{ServerConfig, start};
    let running = start(ServerConfig {
        http_addr: "127.0.0.1:0".parse().expect("addr"),
        grpc_addr: "127.0.0.1:0".parse().expect("addr"),
        robots_dir: Some(common::robots_dir()),
        threads: 2,
        ..ServerConfig::default()
    })
    .await
    .expect("start");
    let mut grpc =
        pb::kinematics_client::KinematicsClient::connect(format!("http://{}", running.grpc_addr))
            .await
            .expect("connect");
    let model = common::bundled("panda.urdf");
    let path: Vec<Vec<f64>> = (0..12)
        .map(|k| {
            let s = k as f64 / 11.0;
            vec![
                0.1 + 0.8 * s,
                -0.3,
                0.2 * s,
                -2.2 + 0.5 * s,
                0.1,
                1.8,
                0.4 - 0.6 * s,
                0.01,
            ]
        })
        .collect();
    let flat = |p: &kinserve::math::Pose| {
        let m = p.to_matrix();
        (0..16).map(|k| m[(k / 4, k % 4)]).collect::<Vec<f64>>()
    };
    let targets: Vec<Vec<f64>> = path
        .iter()
        .map(|q| flat(&pose_of(&model, "panda_hand_tcp", q)))
        .collect();
    let options = pb::IkOptions {
        frame: "panda_hand_tcp".into(),
        ..Default::default()
    };
    let msgs: Vec<pb::StreamRequest> = targets
        .iter()
        .enumerate()
        .map(|(k, t)| pb::StreamRequest {
            settings: (k == 0).then(|| pb::StreamSettings {
                robot: "panda".into(),
                ik: Some(options.clone()),
                ..Default::default()
            }),
            q: if k == 0 { path[0].clone() } else { Vec::new() },
            targets: t.clone(),
            sequence: 100 + k as u64,
            ..Default::default()
        })
        .collect();
    let mut answers = grpc
        .stream(futures::stream::iter(msgs))
        .await
        .expect("stream")
        .into_inner();
    let mut previous = path[0].clone();
    let mut k = 0;
    while let Some(m) = answers.message().await.expect("answer") {
        assert_eq!(m.sequence, 100 + k as u64);
        assert!(m.result.is_none());
        let ik = m.ik.expect("an ik answer");
        let t = &ik.targets[0];
        assert!(t.converged, "message {k}");
        let unary = grpc
            .inverse_kinematics(pb::InverseKinematicsRequest {
                robot: "panda".into(),
                targets: targets[k].clone(),
                frame: "panda_hand_tcp".into(),
                seeds: previous.clone(),
                ..Default::default()
            })
            .await
            .expect("unary")
            .into_inner();
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(
            bits(&t.q),
            bits(&unary.targets[0].q),
            "message {k}: stream vs unary with the last answer as seed"
        );
        let step =
            t.q.iter()
                .zip(&previous)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
        assert!(step < 0.5, "message {k}: moved {step} from the last answer");
        previous = t.q.clone();
        k += 1;
    }
    assert_eq!(k, targets.len());

    for (settings, extra, needle) in [
        (
            pb::StreamSettings {
                robot: "panda".into(),
                ik: Some(options.clone()),
                fk: Some(pb::FkOptions::default()),
                ..Default::default()
            },
            pb::StreamRequest::default(),
            "settings.ik",
        ),
        (
            pb::StreamSettings {
                robot: "panda".into(),
                ik: Some(options.clone()),
                ..Default::default()
            },
            pb::StreamRequest {
                twist: vec![0.0; 6],
                ..Default::default()
            },
            "twist",
        ),
        (
            pb::StreamSettings {
                robot: "panda".into(),
                fk: Some(pb::FkOptions::default()),
                ..Default::default()
            },
            pb::StreamRequest {
                q: vec![0.0; 8],
                ..Default::default()
            },
            "targets",
        ),
    ] {
        let msg = pb::StreamRequest {
            settings: Some(settings),
            targets: if needle == "targets" {
                targets[0].clone()
            } else {
                extra.targets.clone()
            },
            ..extra
        };
        let mut s = grpc
            .stream(futures::stream::iter(vec![msg]))
            .await
            .expect("stream")
            .into_inner();
        let e = s.message().await.expect_err("refused");
        assert_eq!(e.code(), tonic::Code::InvalidArgument, "{}", e.message());
        assert!(
            e.message().contains(needle),
            "`{}` should name `{needle}`",
            e.message()
        );
    }
}

/// A target gets the same bits wherever it stands: in a batch, in the reversed batch
/// and alone (its restarts are seeded from the target itself).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_target_gets_the_same_bits_in_any_batch_and_position() {
    let (base, _stop) = common::start_http(Limits::default(), None, true).await;
    let model = common::bundled("panda.urdf");
    let mut rng = common::rng(8);
    let targets: Vec<Value> = (0..16)
        .map(|_| {
            matrix_json(&pose_of(
                &model,
                "panda_hand_tcp",
                &common::random_q(&model, &mut rng),
            ))
        })
        .collect();
    let solve = |ts: Vec<Value>| {
        let base = base.clone();
        async move {
            let (s, a) = post(
                &base,
                "/v1/robots/panda/ik",
                &json!({"targets": ts, "frame": "panda_hand_tcp", "rng_seed": 2}),
            )
            .await;
            assert_eq!(s, 200, "{a}");
            a
        }
    };
    let forward = solve(targets.clone()).await;
    let mut reversed_targets = targets.clone();
    reversed_targets.reverse();
    let reversed = solve(reversed_targets).await;
    let bits = |v: &Value| as_vec(v).iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    let mut restarted = 0;
    for i in 0..targets.len() {
        let j = targets.len() - 1 - i;
        assert_eq!(
            bits(&forward["q"][i]),
            bits(&reversed["q"][j]),
            "target {i} forward vs reversed"
        );
        let alone = solve(vec![targets[i].clone()]).await;
        assert_eq!(
            bits(&forward["q"][i]),
            bits(&alone["q"][0]),
            "target {i} in the batch vs alone"
        );
        restarted += usize::from(forward["attempts"][i].as_u64().unwrap_or(0) > 1);
    }
    // Restarts were used, so the check covers their seeding.
    assert!(restarted > 0, "no target needed a restart");
}

/// The arms with closed-form starts (UR5e: three parallel axes; iiwa14 and the PUMA 560:
/// a spherical wrist): k = 8 gives their distinct branches, each re-verified here by FK
/// and the limits; the UR5e needs no iteration; a UR5e path keeps its branch.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn closed_form_arms_answer_their_branches_and_keep_one_along_a_path() {
    let (base, _stop) = common::start_http(Limits::default(), None, true).await;
    let mut rng = common::rng(41);
    for (robot, file, frame, branches) in [
        ("ur5e", "ur5e.urdf", "tool0", 4),
        ("ur5e_dh", "ur5e.dh.json", "tool0", 4),
        ("iiwa14", "iiwa14.urdf", "iiwa_link_ee", 2),
        ("puma560", "puma560.dh.json", "", 2),
    ] {
        let model = common::bundled(file);
        let frame = if frame.is_empty() {
            model.frames[*model.tips.last().expect("a tip")]
                .name
                .clone()
        } else {
            frame.to_string()
        };
        for _ in 0..5 {
            let goal = common::random_q(&model, &mut rng);
            let target = pose_of(&model, &frame, &goal);
            let (s, a) = post(
                &base,
                &format!("/v1/robots/{robot}/ik"),
                &json!({"targets": matrix_json(&target), "frame": frame, "solutions": 8}),
            )
            .await;
            assert_eq!(s, 200, "{robot}: {a}");
            assert_eq!(a["converged"], json!(true), "{robot}: {a}");
            let sols: Vec<Vec<f64>> = a["solutions"]
                .as_array()
                .expect("solutions")
                .iter()
                .map(|s| as_vec(&s["q"]))
                .collect();
            assert!(sols.len() >= branches, "{robot}: {} solutions", sols.len());
            for (k, q) in sols.iter().enumerate() {
                let (ep, eo) = errors(&model, &frame, q, &target);
                assert!(
                    ep <= 1e-6 && eo <= 1e-6,
                    "{robot} solution {k}: ({ep}, {eo})"
                );
                assert!(inside_limits(&model, q), "{robot} solution {k}: {q:?}");
                for other in &sols[..k] {
                    let d = q
                        .iter()
                        .zip(other)
                        .map(|(x, y)| (x - y) * (x - y))
                        .sum::<f64>()
                        .sqrt();
                    assert!(d >= 1e-3, "{robot}: solutions {k} repeats one ({d})");
                }
            }
            if robot.starts_with("ur5e") {
                assert_eq!(a["iterations"], json!(0), "{robot}: {a}");
            }
        }
    }

    // A UR5e path from a seed on it: each target seeded from the previous answer,
    // every one solved, neighbours close (the nearest closed-form branch is kept).
    let ur5e = common::bundled("ur5e.urdf");
    let path: Vec<Vec<f64>> = (0..40)
        .map(|k| {
            let s = k as f64 / 39.0;
            vec![0.3 + s, -1.2 + 0.4 * s, 1.5 - s, -1.9, -1.57 + s, 0.2 * s]
        })
        .collect();
    let targets: Vec<_> = path.iter().map(|q| pose_of(&ur5e, "tool0", q)).collect();
    let ts: Vec<Value> = targets.iter().map(matrix_json).collect();
    let body = json!({"targets": ts, "frame": "tool0", "trajectory": true, "seeds": path[0]});
    let (s, a) = post(&base, "/v1/robots/ur5e/ik", &body).await;
    assert_eq!(s, 200, "{a}");
    assert_eq!(verify(&ur5e, "tool0", &targets, &a), targets.len(), "{a}");
    for (k, q) in path.iter().enumerate() {
        let got = as_vec(&a["q"][k]);
        let off = got
            .iter()
            .zip(q)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        assert!(
            off < 1e-6,
            "target {k}: left the path's branch by {off} rad"
        );
    }
}
