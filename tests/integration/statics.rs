//! Static torque with payloads, effort limits and payload capacity over both
//! transports, on real sockets: HTTP/JSON and gRPC give the same bits (single
//! operation, `compute` part and the Stream), the served numbers satisfy their
//! definitions (τ_p = m·(−J_vᵀ g) of the served point Jacobian, ratios = |τ|/limits, the
//! capacity puts its joint exactly at its limit and keeps the others within), and every
//! bad input names its field on both transports.

use crate::common;
use crate::common::servers::{Servers, nums, same_bits};

use kinserve::api::grpc::pb;
use serde_json::{Value, json};
use tonic::Code;

fn strings(v: &Value) -> Vec<String> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|s| s.as_str().unwrap_or("").to_string())
        .collect()
}

/// Every new number of the answer, HTTP (JSON object) against gRPC.
fn same_answer(what: &str, h: &Value, g: &pb::StaticTorqueResult) {
    same_bits(&format!("{what} torque"), &nums(&h["torque"]), &g.torque);
    same_bits(
        &format!("{what} gravity_torque"),
        &nums(&h["gravity_torque"]),
        &g.gravity_torque,
    );
    same_bits(
        &format!("{what} payload_torque"),
        &nums(&h["payload_torque"]),
        &g.payload_torque,
    );
    same_bits(
        &format!("{what} load_ratio"),
        &nums(&h["load_ratio"]),
        &g.load_ratio,
    );
    same_bits(
        &format!("{what} max_load_ratio"),
        &nums(&h["max_load_ratio"]),
        &g.max_load_ratio,
    );
    same_bits(
        &format!("{what} payload_capacity"),
        &nums(&h["payload_capacity"]),
        &g.payload_capacity,
    );
    assert_eq!(strings(&h["limiting_joint"]), g.limiting_joint, "{what}");
    assert_eq!(strings(&h["capacity_joint"]), g.capacity_joint, "{what}");
    assert_eq!(h["within_limits"], json!(g.within_limits), "{what}");
}

/// u = −J_vᵀ g (g = (0, 0, −9.81)) from the served Jacobian of a point.
async fn per_kg(s: &Servers, robot: &str, q: &[f64], frame: &str, com: [f64; 3]) -> Vec<f64> {
    let j = s
        .ok(
            robot,
            "jacobian",
            &json!({"q": q, "frame": frame, "rows": ["vz"], "point": com}),
        )
        .await;
    nums(&j["jacobians"]).iter().map(|v| 9.81 * v).collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn http_and_grpc_give_the_same_bits_alone_in_compute_and_on_the_stream() {
    let mut s = Servers::start().await;
    for (robot, file, frame) in [
        ("panda", "panda.urdf", "panda_link8"),
        ("ur5e", "ur5e.urdf", "tool0"),
    ] {
        let model = common::bundled(file);
        let n = model.dof();
        let mut rng = common::rng(11);
        let qs: Vec<Vec<f64>> = (0..6).map(|_| common::random_q(&model, &mut rng)).collect();
        let flat: Vec<f64> = qs.iter().flatten().copied().collect();
        let wrench = [0.5, -0.2, 0.1, 3.0, -4.0, -20.0];
        let part = json!({
            "wrench": wrench, "frame": frame,
            "payload": {"mass": 2.5, "com": [0.0, 0.01, 0.08]},
            "effort_limits": true,
            "payload_capacity": {"com": [0.0, 0.0, 0.1]},
        });
        let opts = pb::StaticTorqueOptions {
            wrench: wrench.to_vec(),
            frame: frame.into(),
            payload: Some(pb::Payload {
                mass: 2.5,
                com: vec![0.0, 0.01, 0.08],
                ..Default::default()
            }),
            effort_limits: Some(pb::EffortLimits {
                model: true,
                ..Default::default()
            }),
            payload_capacity: Some(pb::PayloadCapacityOptions {
                com: vec![0.0, 0.0, 0.1],
                ..Default::default()
            }),
            ..Default::default()
        };
        let h = s
            .ok(robot, "compute", &json!({"q": qs, "static_torque": part}))
            .await;
        let h = &h["static_torque"];
        let g = s
            .grpc
            .compute(pb::ComputeRequest {
                robot: robot.into(),
                q: flat.clone(),
                batch_size: 6,
                static_torque: Some(opts.clone()),
                ..Default::default()
            })
            .await
            .expect("grpc compute")
            .into_inner()
            .static_torque
            .expect("static_torque");
        assert_eq!(g.torque.len(), 6 * n);
        assert_eq!(g.payload_torque.len(), 6 * n);
        assert_eq!(g.load_ratio.len(), 6 * n);
        assert_eq!(g.payload_capacity.len(), 6);
        same_answer("compute", h, &g);
        // A payload turns gravity on (AUTO) although a wrench is given.
        assert_eq!(h["gravity"], json!([0.0, 0.0, -9.81]));

        // The single operation, on both transports.
        let mut one = part.clone();
        one["q"] = json!(qs);
        let hs = s.ok(robot, "static-torque", &one).await;
        assert_eq!(hs["robot"], robot);
        same_answer("single http", &hs, &g);
        let gs = s
            .grpc
            .static_torque(pb::StaticTorqueRequest {
                robot: robot.into(),
                q: flat.clone(),
                batch_size: 6,
                wrench: opts.wrench.clone(),
                frame: opts.frame.clone(),
                payload: opts.payload.clone(),
                effort_limits: opts.effort_limits.clone(),
                payload_capacity: opts.payload_capacity.clone(),
                ..Default::default()
            })
            .await
            .expect("grpc static torque")
            .into_inner()
            .static_torque
            .expect("static_torque");
        assert_eq!(gs, g, "gRPC single op = compute part");

        // The Stream: the settings carry the options.
        let a = s
            .stream_one(
                pb::StreamSettings {
                    robot: robot.into(),
                    static_torque: Some(opts.clone()),
                    ..Default::default()
                },
                flat.clone(),
                6,
            )
            .await;
        let st = a.static_torque.expect("torque");
        assert_eq!(st, g, "stream = compute");

        // The definitions, on the served numbers.
        let limits: Vec<f64> = model
            .actuated
            .iter()
            .map(|j| j.effort_limit.expect("bundled limit"))
            .collect();
        let names = model.joint_names();
        let mut bounded = 0;
        for (b, q) in qs.iter().enumerate() {
            let tau = &g.torque[b * n..(b + 1) * n];
            // τ_p = m·u, u = −J_vᵀ g of the served Jacobian of the payload point.
            let u = per_kg(&s, robot, q, frame, [0.0, 0.01, 0.08]).await;
            for i in 0..n {
                let tp = g.payload_torque[b * n + i];
                assert!(
                    (tp - 2.5 * u[i]).abs() < 1e-12,
                    "{robot} τ_p[{i}]: {tp} vs {}",
                    2.5 * u[i]
                );
                let r = tau[i].abs() / limits[i];
                assert_eq!(g.load_ratio[b * n + i].to_bits(), r.to_bits(), "ratio {i}");
            }
            let max = g.load_ratio[b * n..(b + 1) * n]
                .iter()
                .copied()
                .fold(f64::NEG_INFINITY, f64::max);
            assert_eq!(g.max_load_ratio[b], max);
            assert_eq!(g.within_limits[b], max <= 1.0);
            let at = g.load_ratio[b * n..(b + 1) * n]
                .iter()
                .position(|&r| r == max)
                .expect("max");
            assert_eq!(g.limiting_joint[b], names[at]);
            // The capacity: its joint exactly at its limit, the others within.
            let cap = g.payload_capacity[b];
            let uc = per_kg(&s, robot, q, frame, [0.0, 0.0, 0.1]).await;
            if max > 1.0 {
                assert_eq!(cap, 0.0);
                assert_eq!(g.capacity_joint[b], names[at]);
                continue;
            }
            assert!(cap.is_finite() && cap >= 0.0, "{robot}: {cap}");
            bounded += 1;
            let cj = names
                .iter()
                .position(|x| *x == g.capacity_joint[b])
                .expect("capacity joint");
            for i in 0..n {
                let t = (tau[i] + cap * uc[i]).abs();
                assert!(
                    t <= limits[i] * (1.0 + 1e-12),
                    "{robot} joint {i}: {t} > {}",
                    limits[i]
                );
            }
            let t = (tau[cj] + cap * uc[cj]).abs();
            assert!(
                (t - limits[cj]).abs() < 1e-9 * limits[cj],
                "{robot}: {t} vs {}",
                limits[cj]
            );
        }
        // Most random configurations are within the limits: the capacity was checked.
        assert!(
            bounded >= 3,
            "{robot}: only {bounded} of 6 within the limits"
        );
    }
    s.stop().await;
}

/// The torque u (per unit of the load) that holds a load applied to the robot at a
/// point of a frame, by Richardson-extrapolated central differences of the library's
/// forward kinematics (no Jacobian): u_i = −(f_bᵀ ∂p/∂q_i + n_bᵀ vee(∂R/∂q_i Rᵀ)), the
/// load `[n; f]` taken to base axes (f_b = R f in frame axes, the R of q).
fn holding_torque_by_differences(
    model: &kinserve::model::RobotModel,
    q: &[f64],
    frame: &str,
    com: [f64; 3],
    load: [f64; 6],
    in_frame: bool,
) -> Vec<f64> {
    use kinserve::algo::{forward_kinematics, frame_pose};
    use kinserve::workspace::Workspace;
    use nalgebra::{Matrix3, Vector3};
    let id = model.frame_id(frame).expect("frame");
    let mut ws = Workspace::new(model);
    let mut at = |q: &[f64]| -> (Vector3<f64>, Matrix3<f64>) {
        forward_kinematics(model, &mut ws, q).expect("fk");
        let pose = frame_pose(model, &ws, id);
        (pose.pos + pose.rot * Vector3::from(com), pose.rot)
    };
    let (_, r0) = at(q);
    let (mut n, mut f) = (
        Vector3::new(load[0], load[1], load[2]),
        Vector3::new(load[3], load[4], load[5]),
    );
    if in_frame {
        (n, f) = (r0 * n, r0 * f);
    }
    let h = 1e-3;
    (0..q.len())
        .map(|i| {
            let mut moved = |d: f64| {
                let mut qq = q.to_vec();
                qq[i] += d;
                at(&qq)
            };
            let ((p1, r1), (m1, s1), (p2, r2), (m2, s2)) =
                (moved(h), moved(-h), moved(2.0 * h), moved(-2.0 * h));
            let dp = (8.0 * (p1 - m1) - (p2 - m2)) / (12.0 * h);
            let dr = (8.0 * (r1 - s1) - (r2 - s2)) / (12.0 * h);
            let w = dr * r0.transpose();
            let dtheta = Vector3::new(w[(2, 1)], w[(0, 2)], w[(1, 0)]);
            -(f.dot(&dp) + n.dot(&dtheta))
        })
        .collect()
}

/// The payload capacity on every bundled robot, for the weight of 1 kg (kg), a force
/// fixed in the world and a wrench that turns with the frame (multiples), against the
/// holding torque by differences of the forward kinematics: at the served capacity s
/// every joint is within its limit and the named one is at it, pushed outward (so no
/// larger multiple is within); the weight given as a load is the capacity in kg, the
/// same load in either axes the same capacity, and gRPC answers HTTP's bits.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn capacity_on_every_bundled_robot_against_differences_of_the_kinematics() {
    let mut s = Servers::start().await;
    let com = [0.02, -0.01, 0.05];
    let weight = [0.0, 0.0, 0.0, 0.0, 0.0, -9.81];
    let push = [0.0, 0.0, 0.0, 0.6, -0.48, -0.64];
    let twist_and_push = [0.05, -0.02, 0.03, 0.3, 0.4, -0.5];
    let mut bounded = 0;
    for (file, model) in common::bundled_models() {
        let robot = common::served_name(&file);
        let n = model.dof();
        let frame = model.frames[model.tips[0]].name.clone();
        let names = model.joint_names();
        // The model's limits, or 40 (N·m, N) where it has none.
        let limits: Vec<f64> = model
            .actuated
            .iter()
            .map(|j| j.effort_limit.unwrap_or(40.0))
            .collect();
        let mut rng = common::rng(23);
        let qs: Vec<Vec<f64>> = (0..4).map(|_| common::random_q(&model, &mut rng)).collect();
        let flat: Vec<f64> = qs.iter().flatten().copied().collect();
        let ask = |load: Option<&[f64]>, reference: &str| {
            let mut c = json!({"frame": frame, "com": com, "reference": reference});
            if let Some(l) = load {
                c["load"] = json!(l);
            }
            json!({"q": qs, "effort_limits": limits, "payload_capacity": c})
        };
        let mut caps = Vec::new();
        for (what, load, in_frame) in [
            ("1 kg", None, false),
            ("push", Some(push), false),
            ("twist and push", Some(twist_and_push), true),
        ] {
            let reference = if in_frame { "frame" } else { "base" };
            let a = s
                .ok(
                    &robot,
                    "static-torque",
                    &ask(load.as_ref().map(|l| &l[..]), reference),
                )
                .await;
            let tau = nums(&a["torque"]);
            let cap = nums(&a["payload_capacity"]);
            let joint = strings(&a["capacity_joint"]);
            for (b, q) in qs.iter().enumerate() {
                let u = holding_torque_by_differences(
                    &model,
                    q,
                    &frame,
                    com,
                    load.unwrap_or(weight),
                    in_frame,
                );
                let tau = &tau[b * n..(b + 1) * n];
                let (c, at) = (cap[b], &joint[b]);
                let ctx = format!("{robot} {what} configuration {b}: capacity {c} at `{at}`");
                if c.is_infinite() {
                    assert_eq!(at, "", "{ctx}");
                    for (i, ui) in u.iter().enumerate() {
                        assert!(ui.abs() < 1e-9, "{ctx}: joint {i} holds {ui} per unit");
                    }
                    continue;
                }
                let k = names.iter().position(|x| x == at).expect("capacity joint");
                if c == 0.0 && tau[k].abs() > limits[k] {
                    continue; // already over its limit without the load
                }
                // the differences are good to ~1e-11 per unit of the load
                let slack = 1e-9 + c * 1e-10;
                for i in 0..n {
                    let t = (tau[i] + c * u[i]).abs();
                    assert!(
                        t <= limits[i] * (1.0 + 1e-9) + slack,
                        "{ctx}: joint {i} {t}"
                    );
                }
                let t = tau[k] + c * u[k];
                assert!(
                    (t.abs() - limits[k]).abs() <= limits[k] * 1e-9 + slack,
                    "{ctx}: {t} vs its limit {}",
                    limits[k]
                );
                assert!(t * u[k] > 0.0, "{ctx}: a larger multiple stays within");
                bounded += 1;
            }
            caps.push(cap);
        }
        // The weight given as a load (a 3-vector force) is the capacity in kg; the
        // push given in frame axes (Rᵀ f per configuration) is the push in base axes.
        let a = s
            .ok(
                &robot,
                "static-torque",
                &ask(Some(&[0.0, 0.0, -9.81]), "base"),
            )
            .await;
        for (b, (x, y)) in nums(&a["payload_capacity"])
            .iter()
            .zip(&caps[0])
            .enumerate()
        {
            assert!(
                (x - y).abs() <= 1e-12 * (1.0 + y.abs()) || x == y,
                "{robot} {b}: weight as a load {x}, in kg {y}"
            );
        }
        let fk = s
            .ok(&robot, "fk", &json!({"q": qs, "frames": [frame]}))
            .await;
        let poses = nums(&fk["poses"]);
        for (b, q) in qs.iter().enumerate() {
            let r = &poses[16 * b..16 * b + 12];
            let f = &push[3..];
            // Rᵀ f, R's rows being r[0..3], r[4..7], r[8..11]
            let local: Vec<f64> = (0..3)
                .map(|c| (0..3).map(|row| r[4 * row + c] * f[row]).sum())
                .collect();
            let one = json!({"q": q, "effort_limits": limits,
                "payload_capacity": {"frame": frame, "com": com, "load": local, "reference": "frame"}});
            let x = s.ok(&robot, "static-torque", &one).await["payload_capacity"]
                .as_f64()
                .unwrap_or(f64::INFINITY);
            let y = caps[1][b];
            assert!(
                (x - y).abs() <= 1e-10 * (1.0 + y.abs()) || x == y,
                "{robot} {b}: push in frame axes {x}, in base axes {y}"
            );
        }
        // gRPC: HTTP's bits.
        let g = s
            .grpc
            .static_torque(pb::StaticTorqueRequest {
                robot: robot.clone(),
                q: flat,
                batch_size: 4,
                effort_limits: Some(pb::EffortLimits {
                    values: limits.clone(),
                    ..Default::default()
                }),
                payload_capacity: Some(pb::PayloadCapacityOptions {
                    frame: frame.clone(),
                    com: com.to_vec(),
                    load: twist_and_push.to_vec(),
                    reference: pb::Reference::Frame as i32,
                    ..Default::default()
                }),
                ..Default::default()
            })
            .await
            .expect("grpc")
            .into_inner()
            .static_torque
            .expect("static_torque");
        same_bits(&format!("{robot} capacity"), &g.payload_capacity, &caps[2]);
    }
    assert!(
        bounded >= 40,
        "only {bounded} finite capacities were checked"
    );
    s.stop().await;
}

/// A robot whose joints' axes are along gravity: no torque per kilogram, an
/// unbounded capacity (`null` / +inf, no joint), on both transports; limits given
/// as an array; the unbatched answer has scalars.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn unbounded_capacity_and_given_limits() {
    let mut s = Servers::start().await;
    let h = s
        .ok(
            "planar_2r",
            "static-torque",
            &json!({"q": [0.3, 0.5], "payload": {"mass": 1.0}, "effort_limits": [50.0, 20.0],
                    "payload_capacity": {}}),
        )
        .await;
    assert_eq!(h["payload_capacity"], Value::Null);
    assert_eq!(h["capacity_joint"], Value::Null);
    assert_eq!(h["max_load_ratio"], json!(0.0));
    assert_eq!(h["within_limits"], json!(true));
    assert_eq!(h["limiting_joint"], json!("joint1"));
    let g = s
        .grpc
        .static_torque(pb::StaticTorqueRequest {
            robot: "planar_2r".into(),
            q: vec![0.3, 0.5],
            payload: Some(pb::Payload {
                mass: 1.0,
                ..Default::default()
            }),
            effort_limits: Some(pb::EffortLimits {
                values: vec![50.0, 20.0],
                ..Default::default()
            }),
            payload_capacity: Some(pb::PayloadCapacityOptions::default()),
            ..Default::default()
        })
        .await
        .expect("grpc")
        .into_inner()
        .static_torque
        .expect("torque");
    assert_eq!(g.payload_capacity, vec![f64::INFINITY]);
    assert_eq!(g.capacity_joint, vec![String::new()]);

    // Gravity in the arm's plane: a finite capacity bounded by joint 1 or 2, and
    // over the limits (20 N·m at joint 2 with 2 kg at the tip): 0 and not within.
    let h = s
        .ok(
            "planar_2r",
            "static-torque",
            &json!({"q": [[0.0, 0.0], [0.0, 0.0]], "gravity": [0.0, -9.81, 0.0],
                    "payload": {"mass": 2.0, "frame": "tip"}, "effort_limits": [1000.0, 20.0],
                    "payload_capacity": {"frame": "tip"}}),
        )
        .await;
    assert_eq!(h["within_limits"], json!([false, false]));
    assert_eq!(h["payload_capacity"], json!([0.0, 0.0]));
    assert_eq!(h["capacity_joint"], json!(["joint2", "joint2"]));

    // A given load needs no gravity: the stretched arm (tip at x = L) pushed along −y
    // holds L N·m per newton at joint 1, so 10 N·m allow 10 / L newtons.
    let fk = s
        .ok(
            "planar_2r",
            "fk",
            &json!({"q": [0.0, 0.0], "frames": ["tip"]}),
        )
        .await;
    let reach = nums(&fk["poses"])[3];
    for reference in ["base", "frame"] {
        let h = s
            .ok(
                "planar_2r",
                "static-torque",
                &json!({"q": [0.0, 0.0], "gravity": false, "effort_limits": [10.0, 1e6],
                        "payload_capacity": {"frame": "tip", "load": [0.0, -1.0, 0.0],
                                             "reference": reference}}),
            )
            .await;
        let c = h["payload_capacity"].as_f64().expect("finite");
        assert!(
            (c - 10.0 / reach).abs() < 1e-12 * c,
            "{reference}: {c} vs {}",
            10.0 / reach
        );
        assert_eq!(h["capacity_joint"], "joint1");
    }
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_input_is_named_on_both_transports() {
    let mut s = Servers::start().await;
    let q = vec![0.3, 0.5];
    let base = || pb::StaticTorqueRequest {
        robot: "planar_2r".into(),
        q: vec![0.3, 0.5],
        ..Default::default()
    };
    let payload = |mass: f64, frame: &str, com: Vec<f64>| {
        Some(pb::Payload {
            mass,
            frame: frame.into(),
            com,
        })
    };
    let limits = |model: bool, values: Vec<f64>| Some(pb::EffortLimits { model, values });
    let off = Some(pb::Gravity {
        mode: pb::GravityMode::Off as i32,
        vector: vec![],
    });
    // (robot, JSON part, gRPC request, HTTP status, gRPC code, text in both messages)
    let cases: Vec<(&str, Value, pb::StaticTorqueRequest, u16, Code, &str)> = vec![
        (
            "planar_2r",
            json!({"payload": {"mass": -1.0}}),
            pb::StaticTorqueRequest {
                payload: payload(-1.0, "", vec![]),
                ..base()
            },
            400,
            Code::InvalidArgument,
            "payload.mass",
        ),
        (
            "planar_2r",
            json!({"payload": {"mass": 2e9}}),
            pb::StaticTorqueRequest {
                payload: payload(f64::NAN, "", vec![]),
                ..base()
            },
            400,
            Code::InvalidArgument,
            "payload.mass",
        ),
        (
            "planar_2r",
            json!({"payload": {"mass": 1.0, "com": [0.1, 0.2]}}),
            pb::StaticTorqueRequest {
                payload: payload(1.0, "", vec![0.1, 0.2]),
                ..base()
            },
            400,
            Code::InvalidArgument,
            "payload.com",
        ),
        (
            "planar_2r",
            json!({"payload": {"mass": 1.0, "com": [0.1, 2e9, 0.0]}}),
            pb::StaticTorqueRequest {
                payload: payload(1.0, "", vec![0.1, f64::INFINITY, 0.0]),
                ..base()
            },
            400,
            Code::InvalidArgument,
            "payload.com[1]",
        ),
        (
            "planar_2r",
            json!({"payload": {"mass": 1.0, "frame": "nope"}}),
            pb::StaticTorqueRequest {
                payload: payload(1.0, "nope", vec![]),
                ..base()
            },
            404,
            Code::NotFound,
            "nope",
        ),
        (
            "planar_2r",
            json!({"payload": {"mass": 1.0}, "gravity": false}),
            pb::StaticTorqueRequest {
                payload: payload(1.0, "", vec![]),
                gravity: off.clone(),
                ..base()
            },
            400,
            Code::InvalidArgument,
            "payload`: needs gravity",
        ),
        (
            "planar_2r",
            json!({"payload_capacity": {}, "gravity": false}),
            pb::StaticTorqueRequest {
                payload_capacity: Some(pb::PayloadCapacityOptions::default()),
                gravity: off.clone(),
                ..base()
            },
            400,
            Code::InvalidArgument,
            "payload_capacity`: needs gravity",
        ),
        (
            "planar_2r",
            json!({"effort_limits": [100.0]}),
            pb::StaticTorqueRequest {
                effort_limits: limits(false, vec![100.0]),
                ..base()
            },
            400,
            Code::InvalidArgument,
            "effort_limits: expected 2 values, got 1",
        ),
        (
            "planar_2r",
            json!({"effort_limits": [100.0, 0.0]}),
            pb::StaticTorqueRequest {
                effort_limits: limits(false, vec![100.0, 0.0]),
                ..base()
            },
            400,
            Code::InvalidArgument,
            "effort_limits[1]",
        ),
        (
            "planar_2r",
            json!({"effort_limits": [-3.0, 100.0]}),
            pb::StaticTorqueRequest {
                effort_limits: limits(false, vec![-3.0, 100.0]),
                ..base()
            },
            400,
            Code::InvalidArgument,
            "effort_limits[0]",
        ),
        (
            "planar_2r",
            json!({"effort_limits": [100.0, 2e9]}),
            pb::StaticTorqueRequest {
                effort_limits: limits(false, vec![100.0, f64::NAN]),
                ..base()
            },
            400,
            Code::InvalidArgument,
            "effort_limits[1]",
        ),
        (
            "planar_2r_dh",
            json!({"effort_limits": true}),
            pb::StaticTorqueRequest {
                robot: "planar_2r_dh".into(),
                effort_limits: limits(true, vec![]),
                ..base()
            },
            400,
            Code::InvalidArgument,
            "joint `joint1` has no effort limit in the model; give the limits as an array",
        ),
        (
            "planar_2r_dh",
            json!({"payload_capacity": {}}),
            pb::StaticTorqueRequest {
                robot: "planar_2r_dh".into(),
                payload_capacity: Some(pb::PayloadCapacityOptions::default()),
                ..base()
            },
            400,
            Code::InvalidArgument,
            "`payload_capacity`: joint `joint1` has no effort limit",
        ),
        (
            "planar_2r",
            json!({"payload_capacity": {"com": [0.0, 0.0, 2e9]}}),
            pb::StaticTorqueRequest {
                payload_capacity: Some(pb::PayloadCapacityOptions {
                    com: vec![0.0, 0.0, f64::NEG_INFINITY],
                    ..Default::default()
                }),
                ..base()
            },
            400,
            Code::InvalidArgument,
            "payload_capacity.com[2]",
        ),
        (
            "planar_2r",
            json!({"payload_capacity": {"frame": "nope"}}),
            pb::StaticTorqueRequest {
                payload_capacity: Some(pb::PayloadCapacityOptions {
                    frame: "nope".into(),
                    ..Default::default()
                }),
                ..base()
            },
            404,
            Code::NotFound,
            "nope",
        ),
    ];
    // A capacity for a given load: its length, values, zero and axes.
    let load = |load: Vec<f64>, reference: i32| pb::StaticTorqueRequest {
        effort_limits: limits(false, vec![5.0, 5.0]),
        payload_capacity: Some(pb::PayloadCapacityOptions {
            load,
            reference,
            ..Default::default()
        }),
        ..base()
    };
    let mut cases = cases;
    for (json_load, grpc_load, text) in [
        (
            json!([1.0, 0.0, 0.0, 0.0]),
            vec![1.0, 0.0, 0.0, 0.0],
            "`payload_capacity.load`: expected 3 values (a force [fx, fy, fz]) or 6",
        ),
        (
            json!([0.0, 2e9, 0.0]),
            vec![0.0, f64::NAN, 0.0],
            "payload_capacity.load[1]",
        ),
        (
            json!([0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
            vec![0.0; 6],
            "`payload_capacity.load`: is zero",
        ),
    ] {
        cases.push((
            "planar_2r",
            json!({"effort_limits": [5.0, 5.0], "payload_capacity": {"load": json_load}}),
            load(grpc_load, 0),
            400,
            Code::InvalidArgument,
            text,
        ));
    }
    cases.push((
        "planar_2r",
        json!({"effort_limits": [5.0, 5.0], "payload_capacity": {"load": [1.0, 0.0, 0.0], "reference": "world"}}),
        load(vec![1.0, 0.0, 0.0], 7),
        400,
        Code::InvalidArgument,
        "payload_capacity.reference",
    ));
    for (robot, part, req, status, code, text) in cases {
        let mut body = part.clone();
        body["q"] = json!(q);
        let (st, v) = s.post(robot, "static-torque", &body).await;
        assert_eq!(st, status, "{part}: {v}");
        let msg = v["error"]["message"].as_str().expect("message").to_string();
        assert!(msg.contains(text), "HTTP {part}: `{msg}` lacks `{text}`");
        // The compute part answers the same.
        let (st, v) = s
            .post(robot, "compute", &json!({"q": q, "static_torque": part}))
            .await;
        assert_eq!(st, status, "compute {part}: {v}");
        let e = s.grpc.static_torque(req).await.expect_err("refused");
        assert_eq!(e.code(), code, "{part}: {e:?}");
        assert!(
            e.message().contains(text),
            "gRPC {part}: `{}` lacks `{text}`",
            e.message()
        );
    }
    // Transport-only forms: a JSON effort_limits of the wrong type, gRPC model + values.
    let (st, v) = s
        .post(
            "planar_2r",
            "static-torque",
            &json!({"q": q, "effort_limits": "x"}),
        )
        .await;
    assert_eq!(st, 400, "{v}");
    assert!(
        v["error"]["message"]
            .as_str()
            .expect("m")
            .contains("effort_limits"),
        "{v}"
    );
    let (st, v) = s
        .post(
            "planar_2r",
            "static-torque",
            &json!({"q": q, "payload": {"com": [0, 0, 0]}}),
        )
        .await;
    assert_eq!(st, 400, "{v}");
    assert!(
        v["error"]["message"].as_str().expect("m").contains("mass"),
        "{v}"
    );
    let e = s
        .grpc
        .static_torque(pb::StaticTorqueRequest {
            effort_limits: limits(true, vec![1.0, 2.0]),
            ..base()
        })
        .await
        .expect_err("refused");
    assert_eq!(e.code(), Code::InvalidArgument);
    assert!(e.message().contains("effort_limits"), "{}", e.message());
    s.stop().await;
}
