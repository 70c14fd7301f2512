//! Floating bases on real sockets (nq ≠ nv): solo12, ANYmal and Talos uploaded with
//! `floating_base: true` over HTTP and gRPC answer FK, base and frame Jacobians, frame
//! velocities, J̇ and its drift, and the gravity torque (the base's six entries too) as
//! the Pinocchio fixtures of tests/fixtures/pinocchio_floating/ (≤ 1e-10, on both
//! transports); the inverse velocity solves J q̇ = ξ, the singularity answer sees rank
//! 6; IK holds the base (the default) or moves it (`base: "free"`), every success
//! checked by FK; q of the wrong length, a non-unit quaternion and `floating_base` on
//! a DH table are refused naming what is wrong.

use std::path::PathBuf;

use crate::common::servers::{Servers, nums};

use kinserve::api::grpc::pb;
use serde_json::{Value, json};

const TOL: f64 = 1e-10;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn fixture(robot: &str) -> Value {
    let p = root().join(format!("tests/fixtures/pinocchio_floating/{robot}.json"));
    serde_json::from_str(&std::fs::read_to_string(p).expect("fixture")).expect("json")
}

fn urdf(robot: &str) -> String {
    std::fs::read_to_string(root().join(format!("tests/fixtures/pinocchio_floating/{robot}.urdf")))
        .expect("urdf")
}

/// Largest difference, relative beyond magnitude 1 (the conformance check's measure).
fn worst(what: &str, ours: &[f64], want: &[f64]) -> f64 {
    assert_eq!(ours.len(), want.len(), "{what}: lengths");
    ours.iter()
        .zip(want)
        .map(|(a, b)| (a - b).abs() / b.abs().max(1.0))
        .fold(0.0, f64::max)
}

fn check(what: &str, ours: &[f64], want: &[f64], max: &mut f64) {
    let e = worst(what, ours, want);
    assert!(e <= TOL, "{what}: {e:e}");
    *max = max.max(e);
}

/// Uploads `robot` with `floating_base: true` under `name` over HTTP; the description.
async fn upload_http(s: &Servers, robot: &str, name: &str) -> Value {
    let (status, v) = s
        .post_robots(&json!({"name": name, "urdf": urdf(robot), "floating_base": true}))
        .await;
    assert_eq!(status, 201, "{v}");
    v
}

/// The per-sample references of frame `f` as flat vectors.
fn per_sample(fx: &Value, f: &str, field: &str) -> Vec<f64> {
    fx["samples"]
        .as_array()
        .expect("samples")
        .iter()
        .flat_map(|s| nums(&s["frames"][f][field]))
        .collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn floating_bases_agree_with_pinocchio_on_both_transports() {
    let mut s = Servers::start().await;
    let mut robots = s.robots().await;
    let mut max = [0.0f64; 2];
    for robot in ["solo12", "talos_reduced", "anymal"] {
        let fx = fixture(robot);
        let samples = fx["samples"].as_array().expect("samples");
        let b = samples.len();
        let qs: Vec<Vec<f64>> = samples.iter().map(|x| nums(&x["q"])).collect();
        let qds: Vec<Vec<f64>> = samples.iter().map(|x| nums(&x["qdot"])).collect();
        let flat = |v: &Vec<Vec<f64>>| -> Vec<f64> { v.iter().flatten().copied().collect() };
        let frames: Vec<String> = samples[0]["frames"]
            .as_object()
            .expect("frames")
            .keys()
            .cloned()
            .collect();
        let http_name = format!("{robot}_http");
        let d = upload_http(&s, robot, &http_name).await;
        let (nq, nv) = (qs[0].len(), qds[0].len());
        assert_eq!(
            (d["nq"].as_u64(), d["nv"].as_u64()),
            (Some(nq as u64), Some(nv as u64))
        );
        assert_eq!(d["q_names"], fx["joint_names"]);
        assert_eq!(d["v_names"][3], "root_joint/wx");
        assert_eq!(d["joints"][3]["type"], "ball");
        let grpc_name = format!("{robot}_grpc");
        let up = robots
            .upload(pb::UploadRequest {
                name: grpc_name.clone(),
                model: Some(pb::upload_request::Model::Urdf(urdf(robot))),
                floating_base: true,
                ..Default::default()
            })
            .await
            .expect("grpc upload")
            .into_inner();
        let gd = up.robot.expect("robot");
        assert_eq!((gd.nq as usize, gd.nv as usize), (nq, nv));
        assert_eq!(json!(gd.q_names), fx["joint_names"]);
        assert_eq!(gd.joints[3].r#type, pb::JointType::Ball as i32);
        assert_eq!(gd.id, d["id"], "one model on both transports");

        let gravity: Vec<f64> = samples
            .iter()
            .flat_map(|x| nums(&x["gravity_torque"]))
            .collect();
        let poses: Vec<f64> = samples
            .iter()
            .flat_map(|x| frames.iter().flat_map(|f| nums(&x["frames"][f]["pose"])))
            .collect();
        // FK of every frame and the gravity torque in one compute.
        let h = s
            .ok(
                &http_name,
                "compute",
                &json!({"q": qs, "fk": {"frames": frames}, "static_torque": {}}),
            )
            .await;
        let tm = (0, 1);
        check(
            &format!("{robot} http fk"),
            &nums(&h["fk"]["poses"]),
            &poses,
            &mut max[tm.0],
        );
        check(
            &format!("{robot} http gravity"),
            &nums(&h["static_torque"]["gravity_torque"]),
            &gravity,
            &mut max[tm.1],
        );
        let g = s
            .grpc
            .compute(pb::ComputeRequest {
                robot: grpc_name.clone(),
                q: flat(&qs),
                batch_size: b as u32,
                fk: Some(pb::FkOptions {
                    frames: frames.clone(),
                    ..Default::default()
                }),
                static_torque: Some(Default::default()),
                ..Default::default()
            })
            .await
            .expect("grpc compute")
            .into_inner();
        check(
            &format!("{robot} grpc fk"),
            &g.fk.expect("fk").poses,
            &poses,
            &mut max[0],
        );
        check(
            &format!("{robot} grpc gravity"),
            &g.static_torque.expect("torque").gravity_torque,
            &gravity,
            &mut max[1],
        );
        // Per frame and axes: the Jacobian, the frame velocity, J̇ and its drift.
        for f in &frames {
            for (axes, pb_axes, suffix) in [
                ("base", pb::Reference::Base, "base"),
                ("frame", pb::Reference::Frame, "frame"),
            ] {
                let jac = per_sample(&fx, f, &format!("jacobian_{suffix}"));
                let vel = per_sample(&fx, f, &format!("velocity_{suffix}"));
                let jd = per_sample(&fx, f, &format!("jacobian_dot_{suffix}"));
                let drift = per_sample(&fx, f, &format!("drift_{suffix}"));
                let what = format!("{robot} {f} {axes}");
                let h = s
                    .ok(
                        &http_name,
                        "compute",
                        &json!({
                            "q": qs,
                            "jacobian": {"frame": f, "reference": axes},
                            "frame_velocity": {"frames": [f], "reference": axes, "qdot": qds},
                            "jacobian_derivative": {"frame": f, "reference": axes, "qdot": qds},
                        }),
                    )
                    .await;
                assert_eq!(h["jacobian"]["columns"], d["v_names"]);
                check(
                    &format!("{what} J"),
                    &nums(&h["jacobian"]["jacobians"]),
                    &jac,
                    &mut max[1],
                );
                check(
                    &format!("{what} v"),
                    &nums(&h["frame_velocity"]["twists"]),
                    &vel,
                    &mut max[1],
                );
                let hd = &h["jacobian_derivative"];
                check(
                    &format!("{what} J̇"),
                    &nums(&hd["jacobian_derivatives"]),
                    &jd,
                    &mut max[1],
                );
                check(
                    &format!("{what} drift"),
                    &nums(&hd["drift"]),
                    &drift,
                    &mut max[1],
                );
                let g = s
                    .grpc
                    .compute(pb::ComputeRequest {
                        robot: grpc_name.clone(),
                        q: flat(&qs),
                        batch_size: b as u32,
                        jacobian: Some(pb::JacobianOptions {
                            frame: f.clone(),
                            reference: pb_axes as i32,
                            ..Default::default()
                        }),
                        frame_velocity: Some(pb::FrameVelocityOptions {
                            frames: vec![f.clone()],
                            reference: pb_axes as i32,
                            qdot: flat(&qds),
                            qdot_rows: b as u32,
                            ..Default::default()
                        }),
                        jacobian_derivative: Some(pb::JacobianDerivativeOptions {
                            frame: f.clone(),
                            reference: pb_axes as i32,
                            qdot: flat(&qds),
                            qdot_rows: b as u32,
                            ..Default::default()
                        }),
                        ..Default::default()
                    })
                    .await
                    .expect("grpc compute")
                    .into_inner();
                assert_eq!(g.dof as usize, nv);
                check(
                    &format!("{what} grpc J"),
                    &g.jacobian.expect("j").jacobians,
                    &jac,
                    &mut max[1],
                );
                check(
                    &format!("{what} grpc v"),
                    &g.frame_velocity.expect("v").twists,
                    &vel,
                    &mut max[1],
                );
                let gd = g.jacobian_derivative.expect("jd");
                check(
                    &format!("{what} grpc J̇"),
                    &gd.jacobian_derivatives,
                    &jd,
                    &mut max[1],
                );
                check(
                    &format!("{what} grpc drift"),
                    &gd.drift,
                    &drift,
                    &mut max[1],
                );
            }
        }
        // The FK + Jacobian lane path (a batch of many) gives the one-at-a-time values.
        let many: Vec<Vec<f64>> = (0..9).map(|k| qs[k % b].clone()).collect();
        let h = s
            .ok(
                &http_name,
                "jacobian",
                &json!({"q": many, "frame": frames[1], "reference": "base"}),
            )
            .await;
        let jac = per_sample(&fx, &frames[1], "jacobian_base");
        let per = 6 * nv;
        let want: Vec<f64> = (0..9)
            .flat_map(|k| jac[(k % b) * per..(k % b + 1) * per].to_vec())
            .collect();
        check(
            &format!("{robot} lanes J"),
            &nums(&h["jacobians"]),
            &want,
            &mut max[1],
        );
    }
    println!("largest differences [fk, derivatives and torques]: {max:?}");
    s.stop().await;
}

/// The J of `frame` at q (base axes), 6 × nv rows first.
async fn jacobian(s: &Servers, robot: &str, q: &[f64], frame: &str) -> Vec<f64> {
    let h = s
        .ok(
            robot,
            "jacobian",
            &json!({"q": q, "frame": frame, "reference": "base"}),
        )
        .await;
    nums(&h["jacobians"])
}

/// The 4×4 pose of `frame` at q.
async fn pose(s: &Servers, robot: &str, q: &[f64], frame: &str) -> Vec<f64> {
    let h = s.ok(robot, "fk", &json!({"q": q, "frames": [frame]})).await;
    nums(&h["poses"])
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn inverse_velocity_singularity_and_ik_with_the_base_fixed_and_free() {
    let s = Servers::start().await;
    let fx = fixture("solo12");
    upload_http(&s, "solo12", "solo").await;
    let q = nums(&fx["samples"][1]["q"]);
    let (nq, nv) = (q.len(), q.len() - 1);
    // Inverse velocity: J q̇ = ξ for a foot's full twist (the base makes it reachable).
    let xi = [0.1, -0.2, 0.3, 0.05, 0.02, -0.04];
    let h = s
        .ok(
            "solo",
            "inverse-velocity",
            &json!({"q": q, "frame": "FL_FOOT", "twist": xi, "reference": "base"}),
        )
        .await;
    let qd = nums(&h["qdot"]);
    assert_eq!(qd.len(), nv);
    assert_eq!(h["joint_names"][5], "root_joint/wz");
    let j = jacobian(&s, "solo", &q, "FL_FOOT").await;
    for r in 0..6 {
        let v: f64 = (0..nv).map(|c| j[r * nv + c] * qd[c]).sum();
        assert!((v - xi[r]).abs() < 1e-9, "row {r}: {v} vs {}", xi[r]);
    }
    assert_eq!(h["rank"], 6);
    // With the joint-limit objective in the nullspace (its base entries 0): still J q̇ = ξ.
    for objective in ["joint_limits", "manipulability"] {
        let h = s
            .ok(
                "solo",
                "inverse-velocity",
                &json!({"q": q, "frame": "FL_FOOT", "twist": xi, "nullspace_objective": objective}),
            )
            .await;
        let qd = nums(&h["qdot"]);
        for r in 0..6 {
            let v: f64 = (0..nv).map(|c| j[r * nv + c] * qd[c]).sum();
            assert!(
                (v - xi[r]).abs() < 1e-9,
                "{objective} row {r}: {v} vs {}",
                xi[r]
            );
        }
    }
    // Singularity: a free base gives every frame rank 6.
    let h = s
        .ok("solo", "singularity", &json!({"q": q, "frame": "HR_FOOT"}))
        .await;
    assert_eq!(h["singular"], false, "{h}");
    let sv = nums(&h["singular_values"]);
    assert_eq!(sv.len(), 6);
    assert!(sv[5] > 0.1, "{sv:?}");
    assert_eq!(nums(&h["null_motion"]).len(), nv);

    // IK with the base fixed (the default): a foot target the leg reaches.
    let mut bent = q.clone();
    bent[7..10].copy_from_slice(&[0.2, 0.6, -1.1]);
    let target = pose(&s, "solo", &bent, "FL_FOOT").await;
    let rows = ["vx", "vy", "vz"];
    let h = s
        .ok(
            "solo",
            "ik",
            &json!({"targets": target.chunks(4).collect::<Vec<_>>(), "frame": "FL_FOOT",
                    "rows": rows, "seeds": q}),
        )
        .await;
    assert_eq!(h["converged"], true, "{h}");
    assert_eq!(h["joint_names"][6], "root_joint/qz");
    let sol = nums(&h["q"]);
    assert_eq!(sol.len(), nq);
    assert_eq!(&sol[..7], &q[..7], "the base is held exactly");
    let got = pose(&s, "solo", &sol, "FL_FOOT").await;
    for k in [3, 7, 11] {
        assert!((got[k] - target[k]).abs() < 1e-6, "{got:?} vs {target:?}");
    }
    // A target 0.8 m beyond the foot: out of the leg's reach with the base fixed, met
    // by moving the base.
    let mut far = target.clone();
    far[3] += 0.8;
    far[11] += 0.3;
    let body = |base: &str| {
        json!({"targets": far.chunks(4).collect::<Vec<_>>(), "frame": "FL_FOOT",
               "rows": rows, "seeds": q, "base": base})
    };
    let h = s.ok("solo", "ik", &body("fixed")).await;
    assert_eq!(h["converged"], false, "{h}");
    assert_eq!(&nums(&h["q"])[..7], &q[..7]);
    let h = s.ok("solo", "ik", &body("free")).await;
    assert_eq!(h["converged"], true, "{h}");
    let sol = nums(&h["q"]);
    let quat_norm: f64 = sol[3..7].iter().map(|x| x * x).sum::<f64>().sqrt();
    assert!((quat_norm - 1.0).abs() < 1e-12, "{quat_norm}");
    let moved: f64 = (0..3).map(|i| (sol[i] - q[i]).powi(2)).sum::<f64>().sqrt();
    assert!(moved > 0.3, "the base moved {moved}");
    let got = pose(&s, "solo", &sol, "FL_FOOT").await;
    for k in [3, 7, 11] {
        assert!((got[k] - far[k]).abs() < 1e-6, "{got:?} vs {far:?}");
    }
    // A full pose with the base free, from the default seed (random restarts turn the
    // base's quaternion).
    let h = s
        .ok(
            "solo",
            "ik",
            &json!({"targets": far.chunks(4).collect::<Vec<_>>(), "frame": "FL_FOOT",
                    "base": "free", "rng_seed": 3}),
        )
        .await;
    assert_eq!(h["converged"], true, "{h}");
    let got = pose(&s, "solo", &nums(&h["q"]), "FL_FOOT").await;
    assert!(worst("full pose", &got, &far) < 1e-5, "{got:?} vs {far:?}");
    // The same over gRPC: IK answers of nq values, the base held by default.
    let mut grpc = s.grpc.clone();
    let req = |base: &str| pb::InverseKinematicsRequest {
        robot: "solo".into(),
        targets: far.clone(),
        frame: "FL_FOOT".into(),
        rows: rows.iter().map(|r| r.to_string()).collect(),
        seeds: q.clone(),
        base: base.into(),
        ..Default::default()
    };
    let g = grpc
        .inverse_kinematics(req(""))
        .await
        .expect("grpc ik")
        .into_inner();
    assert_eq!((g.dof as usize, g.joint_names.len()), (nq, nq));
    assert!(!g.targets[0].converged);
    assert_eq!(&g.targets[0].q[..7], &q[..7]);
    let g = grpc
        .inverse_kinematics(req("free"))
        .await
        .expect("grpc ik")
        .into_inner();
    assert!(g.targets[0].converged);
    let got = pose(&s, "solo", &g.targets[0].q, "FL_FOOT").await;
    for k in [3, 7, 11] {
        assert!((got[k] - far[k]).abs() < 1e-6, "{got:?} vs {far:?}");
    }
    // `base: "free"` on a fixed-base robot, and a bad base mode.
    let (status, v) = s
        .post(
            "panda",
            "ik",
            &json!({"targets": [0.3, 0.0, 0.5, 1.0, 0.0, 0.0, 0.0], "frame": "panda_hand_tcp", "base": "free"}),
        )
        .await;
    assert_eq!(status, 400, "{v}");
    assert!(
        v["error"]["message"]
            .as_str()
            .unwrap_or("")
            .contains("no floating base"),
        "{v}"
    );
    let (status, v) = s.post("solo", "ik", &body("loose")).await;
    assert_eq!(status, 400, "{v}");
    assert!(
        v["error"]["message"]
            .as_str()
            .unwrap_or("")
            .contains("\"free\""),
        "{v}"
    );
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_floating_input_is_refused_naming_it() {
    let mut s = Servers::start().await;
    upload_http(&s, "solo12", "solo").await;
    let q = nums(&fixture("solo12")["samples"][1]["q"]);
    // q of nv (18) values: nq = 19 is expected and the coordinates are named.
    let (status, v) = s.post("solo", "fk", &json!({"q": &q[..18]})).await;
    assert_eq!(status, 400, "{v}");
    let msg = v["error"]["message"].as_str().unwrap_or_default();
    assert!(
        msg.contains("expected 19")
            && msg.contains("root_joint/qw")
            && msg.contains("root_joint/x"),
        "{msg}"
    );
    // A non-unit quaternion: refused naming its qw entry; a near-unit one normalised.
    let mut bad = q.clone();
    bad[3] *= 1.5;
    let (status, v) = s
        .post("solo", "fk", &json!({"q": [q.clone(), bad.clone()]}))
        .await;
    assert_eq!(status, 400, "{v}");
    let msg = v["error"]["message"].as_str().unwrap_or_default();
    assert!(
        msg.contains("q[1][3]") && msg.contains("root_joint"),
        "{msg}"
    );
    let err = s
        .grpc
        .forward_kinematics(pb::ForwardKinematicsRequest {
            robot: "solo".into(),
            q: bad.clone(),
            ..Default::default()
        })
        .await
        .expect_err("non-unit");
    assert_eq!(err.code(), tonic::Code::InvalidArgument);
    assert!(err.message().contains("q[3]"), "{}", err.message());
    let mut near = q.clone();
    near[3..7].iter_mut().for_each(|x| *x *= 1.0005);
    let a = s
        .ok("solo", "fk", &json!({"q": q, "frames": ["FL_FOOT"]}))
        .await;
    let b = s
        .ok("solo", "fk", &json!({"q": near, "frames": ["FL_FOOT"]}))
        .await;
    assert!(worst("normalised", &nums(&b["poses"]), &nums(&a["poses"])) < 1e-15);
    // The named states: `zero` has the identity quaternion; joints by q name.
    let z = s
        .ok("solo", "fk", &json!({"q": "zero", "frames": ["base_link"]}))
        .await;
    assert_eq!(nums(&z["poses"])[..4], [1.0, 0.0, 0.0, 0.0]);
    let by_name = s
        .ok(
            "solo",
            "fk",
            &json!({"q": {"root_joint/z": 0.5, "root_joint/qw": 1.0}, "fill_from": "zero",
                    "frames": ["base_link"]}),
        )
        .await;
    assert_eq!(nums(&by_name["poses"])[11], 0.5);
    // The gRPC stream computes with nq-sized q too (the HTTP answer's bits).
    let frames = vec!["FL_FOOT".to_string()];
    let r = s
        .stream_one(
            pb::StreamSettings {
                robot: "solo".into(),
                fk: Some(pb::FkOptions {
                    frames: frames.clone(),
                    ..Default::default()
                }),
                ..Default::default()
            },
            [q.clone(), q.clone()].concat(),
            2,
        )
        .await;
    let h = s
        .ok("solo", "fk", &json!({"q": [q, q], "frames": frames}))
        .await;
    assert_eq!(r.fk.expect("fk").poses, nums(&h["poses"]));
    // floating_base on a DH table.
    let dh = std::fs::read_to_string(root().join("robots/ur5e.dh.json")).expect("dh");
    let dh: Value = serde_json::from_str(&dh).expect("json");
    let (status, v) = s
        .post_robots(&json!({"name": "ur_float", "dh": dh, "floating_base": true}))
        .await;
    assert_eq!(status, 400, "{v}");
    assert!(
        v["error"]["message"]
            .as_str()
            .unwrap_or("")
            .contains("floating_base"),
        "{v}"
    );
    // The raw-XML upload's query parameter.
    let r = s
        .http
        .post(format!(
            "{}/v1/robots?name=solo_raw&floating_base=true",
            s.base
        ))
        .header("content-type", "application/xml")
        .body(urdf("solo12"))
        .send()
        .await
        .expect("raw upload");
    assert_eq!(r.status().as_u16(), 201);
    let v: Value = r.json().await.expect("json");
    assert_eq!(v["nq"], 19);
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn srdf_states_groups_and_model_limits_on_a_floating_base() {
    let s = Servers::start().await;
    let srdf = r#"<robot name="solo"><group name="fl"><joint name="FL_HAA"/><joint name="FL_HFE"/>
        <joint name="FL_KFE"/></group><group_state name="crouch" group="fl">
        <joint name="FL_KFE" value="-1.2"/></group_state></robot>"#;
    let (status, d) = s
        .post_robots(
            &json!({"name": "solo_srdf", "urdf": urdf("solo12"), "srdf": srdf,
                             "floating_base": true}),
        )
        .await;
    assert_eq!(status, 201, "{d}");
    // The state's q: nq values, the identity quaternion, FL_KFE at q[9].
    let sq = nums(&d["states"][0]["q"]);
    assert_eq!(sq.len(), 19);
    assert_eq!((sq[3], sq[9]), (1.0, -1.2));
    let a = s
        .ok(
            "solo_srdf",
            "fk",
            &json!({"q": "crouch", "frames": ["FL_FOOT"]}),
        )
        .await;
    let b = s
        .ok("solo_srdf", "fk", &json!({"q": sq, "frames": ["FL_FOOT"]}))
        .await;
    assert_eq!(a["poses"], b["poses"]);
    // IK of the group: only its joints move (the base is held, the other legs too).
    let mut q = sq.clone();
    q[7..10].copy_from_slice(&[0.1, 0.4, -0.9]);
    let target = pose(&s, "solo_srdf", &q, "FL_FOOT").await;
    let h = s
        .ok(
            "solo_srdf",
            "ik",
            &json!({"targets": target.chunks(4).collect::<Vec<_>>(), "group": "fl",
                    "frame": "FL_FOOT", "rows": ["vx", "vy", "vz"], "seeds": "crouch"}),
        )
        .await;
    assert_eq!(h["converged"], true, "{h}");
    let sol = nums(&h["q"]);
    assert_eq!(&sol[..7], &sq[..7]);
    assert_eq!(&sol[10..], &sq[10..]);
    // The model's limits: the base's six entries are unlimited, the joints' are the URDF's.
    let h = s
        .ok(
            "solo_srdf",
            "compute",
            &json!({"q": sq, "static_torque": {"effort_limits": true},
                    "inverse_velocity": {"frame": "FL_FOOT", "twist": [0, 0, 0, 0.1, 0, 0],
                                         "velocity_limits": true}}),
        )
        .await;
    let ratio = nums(&h["static_torque"]["load_ratio"]);
    assert_eq!(ratio.len(), 18);
    assert!(ratio[..6].iter().all(|r| *r == 0.0), "{ratio:?}");
    assert!(
        h["static_torque"]["limiting_joint"]
            .as_str()
            .is_some_and(|j| !j.starts_with("root"))
    );
    assert_eq!(nums(&h["inverse_velocity"]["qdot"]).len(), 18);
    // Given limits: one per velocity entry (18), named so when the count is wrong.
    let (status, v) = s
        .post(
            "solo_srdf",
            "static-torque",
            &json!({"q": sq, "effort_limits": vec![10.0; 19]}),
        )
        .await;
    assert_eq!(status, 400, "{v}");
    let msg = v["error"]["message"].as_str().unwrap_or_default();
    assert!(
        msg.contains("expected 18") && msg.contains("root_joint/wx"),
        "{msg}"
    );
    s.stop().await;
}

/// A model uploaded with `floating_base` reloads from the model store as it was (the
/// record keeps the option): the same id, nq and poses after a restart.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_stored_floating_base_reloads_the_same() {
    use kinserve::server::{ServerConfig, start};
    let dir = std::env::temp_dir().join(format!("kinserve-floating-store-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let config = || ServerConfig {
        http_addr: "127.0.0.1:0".parse().expect("addr"),
        grpc_addr: "127.0.0.1:0".parse().expect("addr"),
        model_store: Some(dir.clone()),
        threads: 2,
        ..ServerConfig::default()
    };
    let client = reqwest::Client::new();
    let q = nums(&fixture("solo12")["samples"][2]["q"]);
    let mut seen = Vec::new();
    for round in 0..2 {
        let running = start(config()).await.expect("start");
        let base = format!("http://{}", running.http_addr);
        if round == 0 {
            let r = client
                .post(format!("{base}/v1/robots"))
                .json(&json!({"name": "solo", "urdf": urdf("solo12"), "floating_base": true}))
                .send()
                .await
                .expect("upload");
            assert_eq!(r.status().as_u16(), 201);
        }
        let d: Value = client
            .get(format!("{base}/v1/robots/solo"))
            .send()
            .await
            .expect("get")
            .json()
            .await
            .expect("json");
        assert_eq!(d["nq"], 19, "round {round}: {d}");
        let fk: Value = client
            .post(format!("{base}/v1/robots/solo/fk"))
            .json(&json!({"q": q, "frames": ["HL_FOOT"]}))
            .send()
            .await
            .expect("fk")
            .json()
            .await
            .expect("json");
        seen.push((d["id"].clone(), fk["poses"].clone()));
        running.shutdown().await.expect("shutdown");
    }
    assert_eq!(seen[0], seen[1]);
    let _ = std::fs::remove_dir_all(&dir);
}
