//! Frame velocities and Jacobian derivatives over both transports, on real sockets:
//! HTTP/JSON and gRPC give the same bits (single operations, `compute` parts and the
//! Stream), the twists are the served Jacobian times q̇, J̇ is the central difference
//! of the served Jacobian along q̇, and every bad input names its field on both
//! transports. (Agreement with Pinocchio: the fixtures of `pinocchio.rs`.)

use crate::common;
use crate::common::servers::{Servers, nums, same_bits};

use kinserve::api::grpc::pb;
use serde_json::{Value, json};
use tonic::Code;

fn batch(model: &kinserve::model::RobotModel, seed: u64, b: usize) -> Vec<Vec<f64>> {
    let mut rng = common::rng(seed);
    (0..b).map(|_| common::random_q(model, &mut rng)).collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn http_and_grpc_give_the_same_bits_alone_in_compute_and_on_the_stream() {
    let mut s = Servers::start().await;
    for (robot, file, frame) in [
        ("panda", "panda.urdf", "panda_hand_tcp"),
        ("ur5e_dh", "ur5e.dh.json", "tool0"),
        ("dual_arm", "dual_arm.urdf", "left_tcp"),
    ] {
        let model = common::bundled(file);
        let n = model.dof();
        let qs = batch(&model, 7, 5);
        let qds = batch(&model, 8, 5);
        let flat = |v: &Vec<Vec<f64>>| -> Vec<f64> { v.iter().flatten().copied().collect() };
        // A second frame: a tip other than `frame` (or the base).
        let other = model
            .tips
            .iter()
            .map(|&t| model.frames[t].name.clone())
            .find(|t| t != frame)
            .unwrap_or_else(|| model.frames[0].name.clone());
        let tips = [other];
        let fv = json!({"qdot": qds, "frames": [frame, tips[0]], "reference": "frame"});
        let jd = json!({"qdot": qds, "frame": frame, "reference": "base", "rows": ["vz", "wx", "vx"], "point": [0.0, 0.02, 0.1]});
        let h = s
            .ok(
                robot,
                "compute",
                &json!({"q": qs, "frame_velocity": fv, "jacobian_derivative": jd}),
            )
            .await;
        let fv_opts = pb::FrameVelocityOptions {
            frames: vec![frame.into(), tips[0].clone()],
            reference: pb::Reference::Frame as i32,
            qdot: flat(&qds),
            qdot_rows: 5,
            ..Default::default()
        };
        let jd_opts = pb::JacobianDerivativeOptions {
            frame: frame.into(),
            reference: pb::Reference::Base as i32,
            rows: vec!["vz".into(), "wx".into(), "vx".into()],
            point: vec![0.0, 0.02, 0.1],
            qdot: flat(&qds),
            qdot_rows: 5,
            ..Default::default()
        };
        let g = s
            .grpc
            .compute(pb::ComputeRequest {
                robot: robot.into(),
                q: flat(&qs),
                batch_size: 5,
                frame_velocity: Some(fv_opts.clone()),
                jacobian_derivative: Some(jd_opts.clone()),
                ..Default::default()
            })
            .await
            .expect("grpc compute")
            .into_inner();
        let (gfv, gjd) = (
            g.frame_velocity.expect("frame_velocity"),
            g.jacobian_derivative.expect("jacobian_derivative"),
        );
        assert_eq!(gfv.twists.len(), 5 * 2 * 6);
        assert_eq!(gjd.jacobian_derivatives.len(), 5 * 3 * n);
        assert_eq!(gjd.drift.len(), 5 * 3);
        same_bits("twists", &nums(&h["frame_velocity"]["twists"]), &gfv.twists);
        same_bits(
            "jacobian_derivatives",
            &nums(&h["jacobian_derivative"]["jacobian_derivatives"]),
            &gjd.jacobian_derivatives,
        );
        same_bits(
            "drift",
            &nums(&h["jacobian_derivative"]["drift"]),
            &gjd.drift,
        );
        assert_eq!(h["frame_velocity"]["frames"], json!(gfv.frames));
        assert_eq!(h["frame_velocity"]["reference"], "frame");
        assert_eq!(h["jacobian_derivative"]["rows"], json!(["vz", "wx", "vx"]));
        assert_eq!(h["jacobian_derivative"]["columns"], json!(gjd.columns));

        // The single operations answer the compute parts' bits, on both transports.
        let mut one = fv.clone();
        one["q"] = json!(qs);
        let hf = s.ok(robot, "frame-velocity", &one).await;
        same_bits("single twists", &nums(&hf["twists"]), &gfv.twists);
        assert_eq!(hf["robot"], robot);
        let mut one = jd.clone();
        one["q"] = json!(qs);
        let hj = s.ok(robot, "jacobian-derivative", &one).await;
        same_bits(
            "single J̇",
            &nums(&hj["jacobian_derivatives"]),
            &gjd.jacobian_derivatives,
        );
        same_bits("single drift", &nums(&hj["drift"]), &gjd.drift);
        let gf = s
            .grpc
            .frame_velocity(pb::FrameVelocityRequest {
                robot: robot.into(),
                q: flat(&qs),
                batch_size: 5,
                frames: fv_opts.frames.clone(),
                reference: fv_opts.reference,
                qdot: fv_opts.qdot.clone(),
                qdot_rows: 5,
                ..Default::default()
            })
            .await
            .expect("grpc frame_velocity")
            .into_inner();
        same_bits(
            "grpc single twists",
            &gf.frame_velocity.expect("part").twists,
            &gfv.twists,
        );
        let gj = s
            .grpc
            .jacobian_derivative(pb::JacobianDerivativeRequest {
                robot: robot.into(),
                q: flat(&qs),
                batch_size: 5,
                frame: jd_opts.frame.clone(),
                reference: jd_opts.reference,
                rows: jd_opts.rows.clone(),
                point: jd_opts.point.clone(),
                qdot: jd_opts.qdot.clone(),
                qdot_rows: 5,
                ..Default::default()
            })
            .await
            .expect("grpc jacobian_derivative")
            .into_inner()
            .jacobian_derivative
            .expect("part");
        same_bits(
            "grpc single J̇",
            &gj.jacobian_derivatives,
            &gjd.jacobian_derivatives,
        );
        same_bits("grpc single drift", &gj.drift, &gjd.drift);

        // The Stream: settings without q̇, each message's own q̇ (one row per
        // configuration, then one broadcast row), answered as Compute answers them.
        let settings = pb::StreamSettings {
            robot: robot.into(),
            frame_velocity: Some(pb::FrameVelocityOptions {
                qdot: vec![0.0; n],
                ..fv_opts.clone()
            }),
            jacobian_derivative: Some(pb::JacobianDerivativeOptions {
                qdot: vec![0.0; n],
                qdot_rows: 0,
                ..jd_opts.clone()
            }),
            ..Default::default()
        };
        let msgs = vec![
            pb::StreamRequest {
                settings: Some(settings),
                q: flat(&qs),
                batch_size: 5,
                qdot: flat(&qds),
                qdot_rows: 5,
                sequence: 1,
                ..Default::default()
            },
            pb::StreamRequest {
                q: flat(&qs),
                batch_size: 5,
                qdot: qds[2].clone(),
                sequence: 2,
                ..Default::default()
            },
        ];
        let mut answers = s
            .grpc
            .stream(tokio_stream::iter(msgs))
            .await
            .expect("stream")
            .into_inner();
        let a1 = answers.message().await.expect("answer").expect("one");
        let r1 = a1.result.expect("result");
        same_bits(
            "stream twists",
            &r1.frame_velocity.expect("fv").twists,
            &gfv.twists,
        );
        same_bits(
            "stream J̇",
            &r1.jacobian_derivative.expect("jd").jacobian_derivatives,
            &gjd.jacobian_derivatives,
        );
        let a2 = answers.message().await.expect("answer").expect("two");
        let broadcast = s
            .ok(
                robot,
                "compute",
                &json!({"q": qs, "frame_velocity": {"qdot": qds[2], "frames": [frame, tips[0]], "reference": "frame"}}),
            )
            .await;
        same_bits(
            "stream broadcast twists",
            &a2.result
                .expect("result")
                .frame_velocity
                .expect("fv")
                .twists,
            &nums(&broadcast["frame_velocity"]["twists"]),
        );
    }
    s.stop().await;
}

/// The served twists are the served Jacobian times q̇, and the served J̇ is the
/// central difference of the served Jacobian along q̇, on every bundled robot (both
/// references; a reduced, reordered row set and a point on one of them).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn served_twists_and_derivatives_agree_with_the_served_jacobian() {
    let s = Servers::start().await;
    let h = 1e-6;
    for (file, model) in common::bundled_models() {
        let robot = common::served_name(&file);
        let n = model.dof();
        let frame = model.frames[model.tips[0]].name.clone();
        let q = batch(&model, 3, 1).remove(0);
        let qd = batch(&model, 4, 1).remove(0);
        for (reference, rows, point) in [
            (
                "base",
                json!(["wx", "wy", "wz", "vx", "vy", "vz"]),
                json!([0.0, 0.0, 0.0]),
            ),
            (
                "frame",
                json!(["vz", "wx", "vy"]),
                json!([0.03, -0.02, 0.05]),
            ),
        ] {
            let jac = |q: &[f64]| json!({"q": q, "frame": frame, "reference": reference, "rows": rows, "point": point});
            let j = nums(&s.ok(&robot, "jacobian", &jac(&q)).await["jacobians"]);
            let m = j.len() / n.max(1);
            let fv = s
                .ok(
                    &robot,
                    "frame-velocity",
                    &json!({"q": q, "qdot": qd, "frames": [frame], "reference": reference}),
                )
                .await;
            let twist = nums(&fv["twists"]);
            assert_eq!(twist.len(), 6);
            if point == json!([0.0, 0.0, 0.0]) {
                // All six rows in order: the twist is J q̇.
                for r in 0..6 {
                    let want: f64 = (0..n).map(|c| j[r * n + c] * qd[c]).sum();
                    assert!(
                        (twist[r] - want).abs() <= 1e-12 * (1.0 + want.abs()),
                        "{robot} {reference} row {r}: {} vs {want}",
                        twist[r]
                    );
                }
            }
            let plus: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a + h * b).collect();
            let minus: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a - h * b).collect();
            let jp = nums(&s.ok(&robot, "jacobian", &jac(&plus)).await["jacobians"]);
            let jm = nums(&s.ok(&robot, "jacobian", &jac(&minus)).await["jacobians"]);
            let jd = s
                .ok(
                    &robot,
                    "jacobian-derivative",
                    &json!({"q": q, "qdot": qd, "frame": frame, "reference": reference, "rows": rows, "point": point}),
                )
                .await;
            let dj = nums(&jd["jacobian_derivatives"]);
            let drift = nums(&jd["drift"]);
            assert_eq!((dj.len(), drift.len()), (m * n, m), "{robot}");
            for i in 0..m * n {
                let fd = (jp[i] - jm[i]) / (2.0 * h);
                assert!(
                    (dj[i] - fd).abs() <= 1e-6 * (1.0 + fd.abs()),
                    "{robot} {reference} J̇[{}][{}]: {} vs finite difference {fd}",
                    i / n,
                    i % n,
                    dj[i]
                );
            }
            for r in 0..m {
                let want: f64 = (0..n).map(|c| dj[r * n + c] * qd[c]).sum();
                assert!(
                    (drift[r] - want).abs() <= 1e-12 * (1.0 + want.abs()),
                    "{robot} drift {r}"
                );
            }
        }
    }
    s.stop().await;
}

/// Bad q̇ and bad settings: a 400 naming the field on HTTP, INVALID_ARGUMENT /
/// NOT_FOUND with the same text on gRPC.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_input_is_refused_with_the_field_named_on_both_transports() {
    let mut s = Servers::start().await;
    let q = vec![0.1, -1.2, 1.0, 0.3, 0.5, 0.2];
    let qd = vec![0.5, 0.0, 0.1, 0.0, 0.0, 1.0];
    let qs = vec![q.clone(), q.clone()];
    // (HTTP body of frame-velocity, the gRPC request, status, code, text in the message)
    let fv = |qdot: Value, rows: u32, qdot_pb: Vec<f64>| {
        (
            json!({"q": qs, "qdot": qdot}),
            pb::FrameVelocityRequest {
                robot: "ur5e".into(),
                q: qs.concat(),
                batch_size: 2,
                qdot: qdot_pb,
                qdot_rows: rows,
                ..Default::default()
            },
        )
    };
    let cases = vec![
        (
            fv(json!([0.1, 0.2]), 0, vec![0.1, 0.2]),
            400,
            Code::InvalidArgument,
            "qdot: expected 6 values, got 2",
        ),
        (
            fv(
                json!([
                    [0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
                    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
                ]),
                3,
                vec![0.0; 18],
            ),
            400,
            Code::InvalidArgument,
            "qdot (rows)",
        ),
    ];
    for ((body, req), status, code, text) in cases {
        let (st, v) = s.post("ur5e", "frame-velocity", &body).await;
        assert_eq!(st, status, "{v}");
        let msg = v["error"]["message"].as_str().expect("message");
        assert!(msg.contains(text), "HTTP `{msg}` lacks `{text}`");
        let e = s.grpc.frame_velocity(req).await.expect_err("refused");
        assert_eq!(e.code(), code, "{e:?}");
        assert!(
            e.message().contains(text),
            "gRPC `{}` lacks `{text}`",
            e.message()
        );
    }
    // A NaN in q̇ is named with its index (JSON cannot carry one: gRPC only; HTTP sees
    // a huge number refused as non-finite elsewhere).
    let e = s
        .grpc
        .jacobian_derivative(pb::JacobianDerivativeRequest {
            robot: "ur5e".into(),
            q: q.clone(),
            qdot: vec![0.0, 0.0, f64::NAN, 0.0, 0.0, 0.0],
            ..Default::default()
        })
        .await
        .expect_err("NaN");
    assert_eq!(e.code(), Code::InvalidArgument);
    assert!(e.message().contains("qdot[2]"), "{}", e.message());
    let e = s
        .grpc
        .jacobian_derivative(pb::JacobianDerivativeRequest {
            robot: "ur5e".into(),
            q: qs.concat(),
            batch_size: 2,
            qdot: [qd.clone(), vec![0.0, 0.0, 0.0, f64::INFINITY, 0.0, 0.0]].concat(),
            qdot_rows: 2,
            ..Default::default()
        })
        .await
        .expect_err("inf");
    assert!(e.message().contains("qdot[1][3]"), "{}", e.message());

    // Settings: unknown frame (404 / NOT_FOUND), a repeated frame, a bad reference, a
    // bad row, a point of two values, a missing q̇ (HTTP) or an empty one (gRPC).
    for (op, body, status, text) in [
        (
            "frame-velocity",
            json!({"q": q, "qdot": qd, "frames": ["nope"]}),
            404,
            "nope",
        ),
        (
            "frame-velocity",
            json!({"q": q, "qdot": qd, "frames": ["tool0", "tool0"]}),
            400,
            "frames[1]",
        ),
        (
            "frame-velocity",
            json!({"q": q, "qdot": qd, "frames": []}),
            400,
            "frames",
        ),
        (
            "frame-velocity",
            json!({"q": q, "qdot": qd, "reference": "world"}),
            400,
            "reference",
        ),
        ("frame-velocity", json!({"q": q}), 400, "qdot"),
        (
            "jacobian-derivative",
            json!({"q": q, "qdot": qd, "frame": "nope"}),
            404,
            "nope",
        ),
        (
            "jacobian-derivative",
            json!({"q": q, "qdot": qd, "rows": ["vw"]}),
            400,
            "rows[0]",
        ),
        (
            "jacobian-derivative",
            json!({"q": q, "qdot": qd, "point": [0.1, 0.2]}),
            400,
            "point",
        ),
        (
            "jacobian-derivative",
            json!({"q": q, "qdot": "fast"}),
            400,
            "qdot",
        ),
    ] {
        let (st, v) = s.post("ur5e", op, &body).await;
        assert_eq!(st, status, "{op} {body}: {v}");
        let msg = v["error"]["message"].as_str().expect("message");
        assert!(msg.contains(text), "{op} {body}: `{msg}` lacks `{text}`");
    }
    let (st, _) = s
        .post(
            "no_such_robot",
            "frame-velocity",
            &json!({"q": q, "qdot": qd}),
        )
        .await;
    assert_eq!(st, 404);
    for (req, code, text) in [
        (
            pb::JacobianDerivativeRequest {
                robot: "ur5e".into(),
                q: q.clone(),
                qdot: qd.clone(),
                frame: "nope".into(),
                ..Default::default()
            },
            Code::NotFound,
            "nope",
        ),
        (
            pb::JacobianDerivativeRequest {
                robot: "ur5e".into(),
                q: q.clone(),
                qdot: qd.clone(),
                point: vec![0.1, 0.2],
                ..Default::default()
            },
            Code::InvalidArgument,
            "point",
        ),
        (
            pb::JacobianDerivativeRequest {
                robot: "ur5e".into(),
                q: q.clone(),
                ..Default::default()
            },
            Code::InvalidArgument,
            "qdot: expected 6 values, got 0",
        ),
        (
            pb::JacobianDerivativeRequest {
                robot: "ur5e".into(),
                q: q.clone(),
                qdot: qd.clone(),
                reference: 7,
                ..Default::default()
            },
            Code::InvalidArgument,
            "reference",
        ),
    ] {
        let e = s.grpc.jacobian_derivative(req).await.expect_err("refused");
        assert_eq!(e.code(), code, "{e:?}");
        assert!(
            e.message().contains(text),
            "`{}` lacks `{text}`",
            e.message()
        );
    }

    // A Stream message with q̇ while the settings ask for neither part.
    let msgs = vec![pb::StreamRequest {
        settings: Some(pb::StreamSettings {
            robot: "ur5e".into(),
            fk: Some(pb::FkOptions::default()),
            ..Default::default()
        }),
        q: q.clone(),
        qdot: qd.clone(),
        ..Default::default()
    }];
    let mut answers = s
        .grpc
        .stream(tokio_stream::iter(msgs))
        .await
        .expect("stream")
        .into_inner();
    let e = answers.message().await.expect_err("refused");
    assert_eq!(e.code(), Code::InvalidArgument);
    assert!(e.message().contains("qdot"), "{}", e.message());
    s.stop().await;
}

/// The served manipulability gradient (`singularity` with `gradient: true`) is the
/// central difference of the served manipulability along each joint, on every bundled
/// robot (all six rows in base axes, and a reduced row set in frame axes), and equals
/// gRPC's bit for bit.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn manipulability_gradient_is_the_finite_difference_of_the_served_manipulability() {
    let mut s = Servers::start().await;
    let h = 1e-6;
    for (file, model) in common::bundled_models() {
        let robot = common::served_name(&file);
        let n = model.dof();
        let frame = model.frames[model.tips[0]].name.clone();
        let q = batch(&model, 11, 1).remove(0);
        for (reference, rows) in [
            ("base", json!(["wx", "wy", "wz", "vx", "vy", "vz"])),
            ("frame", json!(["vx", "vy", "wz"])),
        ] {
            let body = |q: &[f64], gradient: bool| json!({"q": q, "frame": frame, "reference": reference, "rows": rows, "gradient": gradient});
            let a = s.ok(&robot, "singularity", &body(&q, true)).await;
            let grad = nums(&a["manipulability_gradient"]);
            assert_eq!(grad.len(), n, "{robot}");
            let w = a["manipulability"].as_f64().expect("w");
            for k in 0..n {
                let mut qp = q.clone();
                let mut qm = q.clone();
                qp[k] += h;
                qm[k] -= h;
                let wp = s.ok(&robot, "singularity", &body(&qp, false)).await["manipulability"]
                    .as_f64()
                    .expect("w+");
                let wm = s.ok(&robot, "singularity", &body(&qm, false)).await["manipulability"]
                    .as_f64()
                    .expect("w-");
                let fd = (wp - wm) / (2.0 * h);
                assert!(
                    (grad[k] - fd).abs() <= 1e-6 * (1.0 + fd.abs() + w),
                    "{robot} {reference} ∂w/∂q{k}: {} vs finite difference {fd}",
                    grad[k]
                );
            }
            let g = s
                .grpc
                .singularity(pb::SingularityRequest {
                    robot: robot.clone(),
                    q: q.clone(),
                    frame: frame.clone(),
                    reference: if reference == "base" {
                        pb::Reference::Base as i32
                    } else {
                        pb::Reference::Frame as i32
                    },
                    rows: serde_json::from_value(rows.clone()).expect("rows"),
                    gradient: true,
                    ..Default::default()
                })
                .await
                .expect("grpc")
                .into_inner()
                .singularity
                .expect("part");
            same_bits("gradient", &grad, &g.manipulability_gradient);
        }
    }
    s.stop().await;
}

/// The served ellipsoid axes (`singularity` with `ellipsoids: true`) are orthonormal,
/// eigenvectors of J Jᵀ with eigenvalues σᵢ² for the served Jacobian, their last one
/// the lost direction, and the same bits on gRPC.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn ellipsoid_axes_are_the_principal_axes_of_the_served_jacobian() {
    let mut s = Servers::start().await;
    for (robot, file, frame, rows) in [
        (
            "panda",
            "panda.urdf",
            "panda_hand_tcp",
            json!(["wx", "wy", "wz", "vx", "vy", "vz"]),
        ),
        ("ur5e", "ur5e.urdf", "tool0", json!(["vx", "vy", "vz"])),
        (
            "planar_3r",
            "planar_3r.urdf",
            "tip",
            json!(["vx", "vy", "wz", "wx"]),
        ),
    ] {
        let model = common::bundled(file);
        let n = model.dof();
        let qs = batch(&model, 5, 3);
        let body = json!({"q": qs, "frame": frame, "rows": rows, "reference": "frame", "ellipsoids": true});
        let a = s.ok(robot, "singularity", &body).await;
        let jac = s
            .ok(
                robot,
                "jacobian",
                &json!({"q": qs, "frame": frame, "rows": rows, "reference": "frame"}),
            )
            .await;
        let m = rows.as_array().expect("rows").len();
        let k = m.min(n);
        let axes = nums(&a["ellipsoid_axes"]);
        let sv = nums(&a["singular_values"]);
        let lost = nums(&a["lost_direction"]);
        let js = nums(&jac["jacobians"]);
        assert_eq!(axes.len(), 3 * k * m, "{robot}");
        for b in 0..3 {
            let u = |i: usize| &axes[(b * k + i) * m..(b * k + i + 1) * m];
            let j = &js[b * m * n..(b + 1) * m * n];
            for i in 0..k {
                for l in 0..k {
                    let dot: f64 = u(i).iter().zip(u(l)).map(|(x, y)| x * y).sum();
                    let want = if i == l { 1.0 } else { 0.0 };
                    assert!(
                        (dot - want).abs() < 1e-12,
                        "{robot} config {b}: u{i}·u{l} = {dot}"
                    );
                }
                // (J Jᵀ u)_r = Σ_c J_rc (Σ_s J_sc u_s) = σ² u_r.
                let jt_u: Vec<f64> = (0..n)
                    .map(|c| (0..m).map(|r| j[r * n + c] * u(i)[r]).sum())
                    .collect();
                let sigma2 = sv[b * k + i] * sv[b * k + i];
                for r in 0..m {
                    let jjt_u: f64 = (0..n).map(|c| j[r * n + c] * jt_u[c]).sum();
                    assert!(
                        (jjt_u - sigma2 * u(i)[r]).abs() < 1e-12 * (1.0 + sigma2),
                        "{robot} config {b} axis {i}"
                    );
                }
            }
            same_bits(
                "last axis = lost direction",
                u(k - 1),
                &lost[b * m..(b + 1) * m],
            );
        }
        let g = s
            .grpc
            .singularity(pb::SingularityRequest {
                robot: robot.into(),
                q: qs.concat(),
                batch_size: 3,
                frame: frame.into(),
                rows: serde_json::from_value(rows.clone()).expect("rows"),
                reference: pb::Reference::Frame as i32,
                ellipsoids: true,
                ..Default::default()
            })
            .await
            .expect("grpc")
            .into_inner()
            .singularity
            .expect("part");
        same_bits("ellipsoid axes", &axes, &g.ellipsoid_axes);
    }
    s.stop().await;
}
