//! Weighted, adaptively damped and velocity-limited joint velocities
//! (`inverse_velocity`'s `joint_weights`, `task_weights`, `adaptive_damping`,
//! `velocity_limits`) over both transports on real sockets: the same bits on HTTP and
//! gRPC, what each option promises, and every bad value named on both.

use kinserve::api::grpc::pb;
use serde_json::{Value, json};
use tonic::Code;

use crate::common;
use crate::common::servers::{Servers, nums};

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn shaped_joint_velocities_keep_their_promises_on_both_transports() {
    let mut s = Servers::start().await;

    // Panda: a batch with the arm stretched (joint 4 at its limit nearest straight,
    // σ_min ≈ 0.05) and random configurations; a fast twist so that the model's
    // velocity limits bind.
    let model = common::bundled("panda.urdf");
    let n = model.dof();
    let mut rng = common::rng(21);
    let mut qs: Vec<Vec<f64>> = (0..6).map(|_| common::random_q(&model, &mut rng)).collect();
    qs[0] = vec![0.0, 0.0, 0.0, -0.0698, 0.0, 0.0, 0.0, 0.02]; // near the stretched-arm singularity
    let twist = [0.5, -0.3, 0.8, 1.2, -0.7, 0.9];
    let wq = [1.0, 2.0, 1.0, 4.0, 1.0, 0.5, 1.0, 1.0];
    let wx = [1.0, 1.0, 1.0, 10.0, 10.0, 10.0];
    let body = json!({"q": qs, "frame": "panda_hand_tcp", "twist": twist, "joint_weights": wq,
                      "task_weights": wx, "adaptive_damping": {"threshold": 0.1, "max": 0.1},
                      "velocity_limits": true});
    let (status, h) = s.post("panda", "inverse-velocity", &body).await;
    assert_eq!(status, 200, "{h}");
    let g = s
        .grpc
        .inverse_velocity(pb::InverseVelocityRequest {
            robot: "panda".into(),
            q: qs.concat(),
            batch_size: qs.len() as u32,
            frame: "panda_hand_tcp".into(),
            twist: twist.to_vec(),
            joint_weights: wq.to_vec(),
            task_weights: wx.to_vec(),
            adaptive_damping: Some(pb::AdaptiveDamping {
                threshold: 0.1,
                max: 0.1,
            }),
            velocity_limits: Some(pb::VelocityLimits {
                model: true,
                limits: vec![],
            }),
            ..Default::default()
        })
        .await
        .expect("grpc")
        .into_inner()
        .inverse_velocity
        .expect("part");
    for (what, a, b) in [
        ("qdot", nums(&h["qdot"]), g.qdot.clone()),
        (
            "applied_damping",
            nums(&h["applied_damping"]),
            g.applied_damping.clone(),
        ),
        ("scale", nums(&h["scale"]), g.scale.clone()),
        ("sigma_min", nums(&h["sigma_min"]), g.sigma_min.clone()),
        ("residual", nums(&h["residual"]), g.residual.clone()),
    ] {
        assert_eq!(a.len(), b.len(), "{what}");
        for (x, y) in a.iter().zip(&b) {
            assert_eq!(x.to_bits(), y.to_bits(), "{what}: HTTP {x} vs gRPC {y}");
        }
    }
    let limits: Vec<f64> = model
        .actuated
        .iter()
        .map(|j| j.velocity_limit.expect("panda's URDF has velocity limits"))
        .collect();
    let mut bound = 0;
    for b in 0..qs.len() {
        let qd = &g.qdot[b * n..(b + 1) * n];
        // λ follows the rule from the reported σ_min (of the weighted Jacobian).
        let s = g.sigma_min[b];
        let want = if s >= 0.1 {
            0.0
        } else {
            0.1 * (1.0 - (s / 0.1) * (s / 0.1)).sqrt()
        };
        assert!((g.applied_damping[b] - want).abs() < 1e-15, "config {b}: λ");
        // Every joint within its limit; the limiting joint on it.
        for (v, l) in qd.iter().zip(&limits) {
            assert!(v.abs() <= l * (1.0 + 1e-12), "config {b}: {v} over {l}");
        }
        let name = &g.limiting_joint[b];
        if g.scale[b] < 1.0 {
            bound += 1;
            let k = model
                .actuated
                .iter()
                .position(|j| &j.name == name)
                .expect("a joint");
            assert!(
                (qd[k].abs() - limits[k]).abs() < 1e-12,
                "config {b}: {name} on its limit"
            );
            assert_eq!(h["limiting_joint"][b], json!(name));
        } else {
            assert!(name.is_empty());
            assert_eq!(h["limiting_joint"][b], Value::Null);
        }
    }
    assert!(
        bound >= 3,
        "the fast twist should hit a limit in most configurations ({bound})"
    );
    // σ_min 0.051 at the stretched arm, 0.18–0.33 elsewhere (one at 0.06).
    assert!(
        g.applied_damping[0] > 0.0 && g.applied_damping[3] == 0.0,
        "damped near the singularity only: {:?} (σ_min {:?})",
        g.applied_damping,
        g.sigma_min
    );
    assert_eq!(g.damping, 0.1, "`damping` reports λ_max");

    // The same request without limits and with unit weights: the plain adaptive answer;
    // the limited one is that answer scaled (direction kept).
    let (_, free) = s
        .post(
            "panda",
            "inverse-velocity",
            &json!({"q": qs, "frame": "panda_hand_tcp", "twist": twist, "joint_weights": wq,
                "task_weights": wx, "adaptive_damping": {"threshold": 0.1, "max": 0.1}}),
        )
        .await;
    let free = nums(&free["qdot"]);
    for b in 0..qs.len() {
        for i in 0..n {
            let want = free[b * n + i] * g.scale[b];
            assert!((g.qdot[b * n + i] - want).abs() <= 1e-14 * (1.0 + want.abs()));
        }
    }

    // Bad values, named, on both transports.
    let q = qs[1].clone();
    let base_body = json!({"q": q, "frame": "panda_hand_tcp", "twist": twist});
    let with = |k: &str, v: Value| {
        let mut b = base_body.clone();
        b[k] = v;
        b
    };
    for (body, status, text) in [
        (
            with("joint_weights", json!([1.0, 2.0])),
            400,
            "joint_weights: expected 8 values, got 2",
        ),
        (
            with("joint_weights", json!([1, 1, 1, 0, 1, 1, 1, 1])),
            400,
            "joint_weights[3]",
        ),
        (
            with("joint_weights", json!([1, 1, 1, 1, 1, -2, 1, 1])),
            400,
            "joint_weights[5]",
        ),
        (
            with("task_weights", json!([1.0, 1.0, 1.0, 1.0, 1.0])),
            400,
            "task_weights: expected 6 values, got 5",
        ),
        (
            with("velocity_limits", json!([1, 1, 1, 1, 1, 1, 1, 0])),
            400,
            "velocity_limits[7]",
        ),
        (
            with("velocity_limits", json!([1.0])),
            400,
            "velocity_limits: expected 8 values, got 1",
        ),
        (
            with("velocity_limits", json!("fast")),
            400,
            "velocity_limits",
        ),
        (
            with("adaptive_damping", json!({"threshold": 0.0, "max": 0.1})),
            400,
            "adaptive_damping.threshold",
        ),
        (
            with("adaptive_damping", json!({"threshold": 0.1})),
            400,
            "max",
        ),
    ] {
        let (st, v) = s.post("panda", "inverse-velocity", &body).await;
        assert_eq!(st, status, "{body}: {v}");
        let msg = v["error"]["message"].as_str().expect("message");
        assert!(msg.contains(text), "{body}: `{msg}` lacks `{text}`");
    }
    let mut both = with("adaptive_damping", json!({"threshold": 0.1, "max": 0.1}));
    both["damping"] = json!(0.01);
    let (st, v) = s.post("panda", "inverse-velocity", &both).await;
    assert_eq!(st, 400);
    assert!(
        v["error"]["message"]
            .as_str()
            .expect("m")
            .contains("not both"),
        "{v}"
    );
    // A DH model gives no velocity limits: `true` names the joint.
    let (st, v) = s
        .post(
            "planar_2r_dh",
            "inverse-velocity",
            &json!({"q": [0.3, 0.5], "rows": ["vx", "vy"],
                "twist": [1.0, 0.0], "velocity_limits": true}),
        )
        .await;
    assert_eq!(st, 400, "{v}");
    let msg = v["error"]["message"].as_str().expect("message");
    assert!(msg.contains("has no velocity limit in the model"), "{msg}");

    let req = |f: &dyn Fn(&mut pb::InverseVelocityRequest)| {
        let mut r = pb::InverseVelocityRequest {
            robot: "panda".into(),
            q: q.clone(),
            frame: "panda_hand_tcp".into(),
            twist: twist.to_vec(),
            ..Default::default()
        };
        f(&mut r);
        r
    };
    for (r, text) in [
        (
            req(&|r| r.joint_weights = vec![1.0, 1.0, f64::NAN, 1.0, 1.0, 1.0, 1.0, 1.0]),
            "joint_weights[2]",
        ),
        (req(&|r| r.task_weights = vec![1.0; 7]), "task_weights"),
        (
            req(&|r| {
                r.velocity_limits = Some(pb::VelocityLimits {
                    model: true,
                    limits: vec![1.0; 8],
                })
            }),
            "not both",
        ),
        (
            req(&|r| r.velocity_limits = Some(pb::VelocityLimits::default())),
            "velocity_limits",
        ),
        (
            req(&|r| {
                r.adaptive_damping = Some(pb::AdaptiveDamping {
                    threshold: 0.1,
                    max: f64::INFINITY,
                })
            }),
            "adaptive_damping.max",
        ),
        (
            req(&|r| {
                r.damping = Some(0.1);
                r.adaptive_damping = Some(pb::AdaptiveDamping {
                    threshold: 0.1,
                    max: 0.1,
                })
            }),
            "not both",
        ),
    ] {
        let e = s.grpc.inverse_velocity(r).await.expect_err("refused");
        assert_eq!(e.code(), Code::InvalidArgument, "{e:?}");
        assert!(
            e.message().contains(text),
            "`{}` lacks `{text}`",
            e.message()
        );
    }

    // Nullspace objectives on panda (redundant for its hand): with ξ = 0 the answer is
    // the projected gradient step, the same as giving that q̇₀ as `nullspace`, and it
    // climbs w (∇w · q̇ ≥ 0) without moving the hand.
    let q = qs[2].clone();
    let zero = [0.0; 6];
    let (_, sing) = s
        .post(
            "panda",
            "singularity",
            &json!({"q": q, "frame": "panda_hand_tcp", "gradient": true}),
        )
        .await;
    let grad = nums(&sing["manipulability_gradient"]);
    let k = 0.7;
    let (st, obj) = s
        .post(
            "panda",
            "inverse-velocity",
            &json!({"q": q, "frame": "panda_hand_tcp", "twist": zero,
                "nullspace_objective": "manipulability", "nullspace_gain": k}),
        )
        .await;
    assert_eq!(st, 200, "{obj}");
    let given: Vec<f64> = grad.iter().map(|g| g * k).collect();
    let (_, explicit) = s
        .post(
            "panda",
            "inverse-velocity",
            &json!({"q": q, "frame": "panda_hand_tcp", "twist": zero, "nullspace": given}),
        )
        .await;
    let (a, b) = (nums(&obj["qdot"]), nums(&explicit["qdot"]));
    for (x, y) in a.iter().zip(&b) {
        assert!((x - y).abs() <= 1e-14 * (1.0 + y.abs()), "{x} vs {y}");
    }
    let climb: f64 = a.iter().zip(&grad).map(|(x, g)| x * g).sum();
    assert!(climb > 0.0, "∇w·q̇ = {climb}");
    assert!(obj["residual"].as_f64().expect("residual") < 1e-12, "{obj}");
    // Joint limits: −k ∂H/∂q from the description's limits.
    let (st, jl) = s
        .post(
            "panda",
            "inverse-velocity",
            &json!({"q": q, "frame": "panda_hand_tcp", "twist": zero,
                "nullspace_objective": "joint_limits"}),
        )
        .await;
    assert_eq!(st, 200, "{jl}");
    let push: Vec<f64> = model
        .actuated
        .iter()
        .zip(&q)
        .map(|(j, &qi)| {
            let r = j.upper - j.lower;
            -(qi - 0.5 * (j.upper + j.lower)) / (n as f64 * r * r)
        })
        .collect();
    let (_, explicit) = s
        .post(
            "panda",
            "inverse-velocity",
            &json!({"q": q, "frame": "panda_hand_tcp", "twist": zero, "nullspace": push}),
        )
        .await;
    for (x, y) in nums(&jl["qdot"]).iter().zip(&nums(&explicit["qdot"])) {
        assert!((x - y).abs() <= 1e-14 * (1.0 + y.abs()), "{x} vs {y}");
    }
    for (body, text) in [
        (
            json!({"q": q, "twist": zero, "frame": "panda_hand_tcp", "nullspace": [0, 0, 0, 0, 0, 0, 0, 0],
                   "nullspace_objective": "joint_limits"}),
            "not both",
        ),
        (
            json!({"q": q, "twist": zero, "frame": "panda_hand_tcp", "nullspace_gain": 2.0}),
            "nullspace_gain",
        ),
        (
            json!({"q": q, "twist": zero, "frame": "panda_hand_tcp", "nullspace_objective": "comfort"}),
            "`comfort` is not an objective",
        ),
        (
            json!({"q": q, "twist": zero, "frame": "panda_hand_tcp",
                   "nullspace_objective": "joint_limits", "nullspace_gain": -1.0}),
            "nullspace_gain",
        ),
    ] {
        let (st, v) = s.post("panda", "inverse-velocity", &body).await;
        assert_eq!(st, 400, "{body}: {v}");
        let msg = v["error"]["message"].as_str().expect("message");
        assert!(msg.contains(text), "{body}: `{msg}` lacks `{text}`");
    }
    let e = s
        .grpc
        .inverse_velocity(pb::InverseVelocityRequest {
            robot: "panda".into(),
            q: q.clone(),
            frame: "panda_hand_tcp".into(),
            twist: zero.to_vec(),
            nullspace_objective: 7,
            ..Default::default()
        })
        .await
        .expect_err("refused");
    assert_eq!(e.code(), Code::InvalidArgument);
    assert!(
        e.message().contains("nullspace_objective"),
        "{}",
        e.message()
    );
    let g = s
        .grpc
        .inverse_velocity(pb::InverseVelocityRequest {
            robot: "panda".into(),
            q: q.clone(),
            frame: "panda_hand_tcp".into(),
            twist: zero.to_vec(),
            nullspace_objective: pb::NullspaceObjective::Manipulability as i32,
            nullspace_gain: Some(k),
            ..Default::default()
        })
        .await
        .expect("grpc")
        .into_inner()
        .inverse_velocity
        .expect("part");
    for (x, y) in a.iter().zip(&g.qdot) {
        assert_eq!(x.to_bits(), y.to_bits(), "HTTP {x} vs gRPC {y}");
    }
    s.stop().await;
}
