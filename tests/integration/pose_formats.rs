//! `pose_format: "xyzquat"` on real sockets: FK answers `[x, y, z, w, qx, qy, qz]`
//! (w ≥ 0) instead of 4×4 matrices — the same pose (position bit for bit, the
//! quaternion's rotation within 1e-15 of the matrix) on HTTP/JSON, gRPC (the bulk FK
//! route too), `compute` and the Stream; such poses go back into IK as targets; a bad
//! format is refused on both transports.

use crate::common::servers::{Servers, nums, same_bits};

use kinserve::api::grpc::pb;
use nalgebra::{Matrix3, Quaternion, UnitQuaternion};
use serde_json::json;
use tonic::Code;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn xyzquat_poses_are_the_matrices_on_every_path() {
    let mut s = Servers::start().await;
    let q = json!([
        [0.3, -0.5, 0.2, -2.0, 0.4, 1.8, 0.8, 0.02],
        [2.5, 1.2, -2.0, -0.3, 2.7, 0.1, -2.6, 0.03]
    ]);
    let flat = nums(&q);
    let frames = json!(["panda_link8", "panda_hand_tcp", "panda_leftfinger"]);
    let m = s
        .ok("panda", "fk", &json!({"q": q, "frames": frames}))
        .await;
    let x = s
        .ok(
            "panda",
            "fk",
            &json!({"q": q, "frames": frames, "pose_format": "xyzquat"}),
        )
        .await;
    assert_eq!(x["pose_format"], "xyzquat");
    assert!(m.get("pose_format").is_none());
    let (m, xq) = (nums(&m["poses"]), nums(&x["poses"]));
    assert_eq!((m.len(), xq.len()), (2 * 3 * 16, 2 * 3 * 7));
    for (mat, p) in m.chunks(16).zip(xq.chunks(7)) {
        assert_eq!([p[0], p[1], p[2]], [mat[3], mat[7], mat[11]]);
        assert!(p[3] >= 0.0, "w ≥ 0: {p:?}");
        let uq = UnitQuaternion::from_quaternion(Quaternion::new(p[3], p[4], p[5], p[6]));
        let r = Matrix3::new(
            mat[0], mat[1], mat[2], mat[4], mat[5], mat[6], mat[8], mat[9], mat[10],
        );
        assert!(
            (uq.to_rotation_matrix().matrix() - r).amax() < 1e-15,
            "{p:?}"
        );
        assert!((Quaternion::new(p[3], p[4], p[5], p[6]).norm() - 1.0).abs() < 1e-15);
    }
    // gRPC (the bulk FK route), compute and the Stream: the same bits.
    let g = s
        .grpc
        .forward_kinematics(pb::ForwardKinematicsRequest {
            robot: "panda".into(),
            q: flat.clone(),
            batch_size: 2,
            frames: vec![
                "panda_link8".into(),
                "panda_hand_tcp".into(),
                "panda_leftfinger".into(),
            ],
            pose_format: pb::PoseFormat::XyzQuat as i32,
            ..Default::default()
        })
        .await
        .expect("fk")
        .into_inner()
        .fk
        .expect("fk");
    assert_eq!(g.pose_format, pb::PoseFormat::XyzQuat as i32);
    same_bits("gRPC xyzquat", &g.poses, &xq);
    let opts = pb::FkOptions {
        frames: g.frames.clone(),
        pose_format: pb::PoseFormat::XyzQuat as i32,
        ..Default::default()
    };
    let c = s
        .grpc
        .compute(pb::ComputeRequest {
            robot: "panda".into(),
            q: flat.clone(),
            batch_size: 2,
            fk: Some(opts.clone()),
            ..Default::default()
        })
        .await
        .expect("compute")
        .into_inner();
    same_bits("compute xyzquat", &c.fk.expect("fk").poses, &xq);
    let hc = s
        .ok(
            "panda",
            "compute",
            &json!({"q": q, "fk": {"frames": frames, "pose_format": "xyzquat"}}),
        )
        .await;
    same_bits("HTTP compute xyzquat", &nums(&hc["fk"]["poses"]), &xq);
    let a = s
        .stream_one(
            pb::StreamSettings {
                robot: "panda".into(),
                fk: Some(opts),
                ..Default::default()
            },
            flat.clone(),
            2,
        )
        .await;
    same_bits("stream xyzquat", &a.fk.expect("fk").poses, &xq);
    // The poses go back into IK as targets (format xyzquat) and are reached.
    let tcp: Vec<Vec<f64>> = xq
        .chunks(7)
        .skip(1)
        .step_by(3)
        .map(<[f64]>::to_vec)
        .collect();
    let ik = s
        .ok(
            "panda",
            "ik",
            &json!({"targets": tcp, "frame": "panda_hand_tcp"}),
        )
        .await;
    assert_eq!(ik["converged"], json!([true, true]), "{ik}");
    // A format that is not one, on both transports.
    let (st, v) = s
        .post("panda", "fk", &json!({"q": q, "pose_format": "euler"}))
        .await;
    assert_eq!(st, 400);
    let msg = v["error"]["message"].as_str().unwrap_or_default();
    assert!(
        msg.contains("`pose_format`: `euler` is not a pose format"),
        "{msg}"
    );
    let e = s
        .grpc
        .forward_kinematics(pb::ForwardKinematicsRequest {
            robot: "panda".into(),
            q: flat[..8].to_vec(),
            pose_format: 5,
            ..Default::default()
        })
        .await
        .expect_err("refused");
    assert_eq!(e.code(), Code::InvalidArgument);
    assert!(
        e.message().contains("5 is not a PoseFormat"),
        "{}",
        e.message()
    );
    s.stop().await;
}

/// `relative_to`: poses of frames in another frame B, T_B⁻¹ T_A of the base poses, B
/// among the frames or not, with either pose format, on both transports.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn poses_relative_to_a_frame() {
    let mut s = Servers::start().await;
    let q = json!([
        [0.3, -0.5, 0.2, -2.0, 0.4, 1.8, 0.8, 0.02],
        [2.5, 1.2, -2.0, -0.3, 2.7, 0.1, -2.6, 0.03]
    ]);
    let flat = nums(&q);
    let all = json!(["panda_hand_tcp", "panda_link8", "panda_link4"]);
    let base = nums(&s.ok("panda", "fk", &json!({"q": q, "frames": all})).await["poses"]);
    let pose = |m: &[f64]| nalgebra::Matrix4::from_row_slice(m);
    // B = panda_link4, not among the frames asked for: answered for the two asked.
    let r = s
        .ok("panda", "fk", &json!({"q": q, "frames": ["panda_hand_tcp", "panda_link8"], "relative_to": "panda_link4"}))
        .await;
    assert_eq!(
        (
            r["relative_to"].as_str(),
            r["frames"].as_array().map(Vec::len)
        ),
        (Some("panda_link4"), Some(2))
    );
    let rel = nums(&r["poses"]);
    assert_eq!(rel.len(), 2 * 2 * 16);
    for b in 0..2 {
        let tb = pose(&base[48 * b + 32..48 * b + 48]);
        let inv = tb.try_inverse().expect("rigid");
        for k in 0..2 {
            let want = inv * pose(&base[48 * b + 16 * k..48 * b + 16 * k + 16]);
            let got = pose(&rel[32 * b + 16 * k..32 * b + 16 * k + 16]);
            assert!((got - want).amax() < 1e-14, "{b} {k}: {got} vs {want}");
            assert_eq!(got[(3, 3)], 1.0);
        }
    }
    // B among the frames: its own pose is the identity (to rounding).
    let r = s
        .ok(
            "panda",
            "fk",
            &json!({"q": q, "frames": all, "relative_to": "panda_link8"}),
        )
        .await;
    let own = nums(&r["poses"]);
    let id = pose(&own[16..32]);
    assert!((id - nalgebra::Matrix4::identity()).amax() < 1e-15, "{id}");
    // gRPC (the bulk route, whole), xyzquat: HTTP's bits.
    let g = s
        .grpc
        .forward_kinematics(pb::ForwardKinematicsRequest {
            robot: "panda".into(),
            q: flat.clone(),
            batch_size: 2,
            frames: vec!["panda_hand_tcp".into(), "panda_link8".into()],
            relative_to: "panda_link4".into(),
            pose_format: pb::PoseFormat::XyzQuat as i32,
            ..Default::default()
        })
        .await
        .expect("fk")
        .into_inner()
        .fk
        .expect("fk");
    assert_eq!(g.relative_to, "panda_link4");
    let h = s
        .ok("panda", "fk", &json!({"q": q, "frames": ["panda_hand_tcp", "panda_link8"], "relative_to": "panda_link4", "pose_format": "xyzquat"}))
        .await;
    same_bits("relative xyzquat", &g.poses, &nums(&h["poses"]));
    // An unknown B: 404 with the nearest names.
    let (st, v) = s
        .post(
            "panda",
            "fk",
            &json!({"q": q, "relative_to": "panda_link44"}),
        )
        .await;
    assert_eq!(st, 404);
    assert!(
        v["error"]["message"]
            .as_str()
            .unwrap_or_default()
            .contains("did you mean `panda_link4`"),
        "{v}"
    );
    s.stop().await;
}

/// `reference: "<frame>"`: Jacobians, twists, J̇ and the twists and wrenches given in
/// another frame's axes — the base-axes quantities rotated by R_Bᵀ (J̇: the derivative
/// of that, by differences), the same on gRPC (`reference_frame`), bad names refused.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn jacobians_and_twists_in_another_frames_axes() {
    let mut s = Servers::start().await;
    let q = [0.1, -0.4, 0.3, -2.0, 0.2, 1.5, 0.7, 0.02];
    let qdot = [0.3, -0.2, 0.5, 0.1, -0.4, 0.25, 0.6, 0.0];
    let (tcp, b) = ("panda_hand_tcp", "panda_link3");
    let fk = s.ok("panda", "fk", &json!({"q": q, "frames": [b]})).await;
    let pb_ = nums(&fk["poses"]);
    let r = Matrix3::from_fn(|i, j| pb_[4 * i + j]);
    let rotate = |v: &[f64]| -> Vec<f64> {
        // Each 3-block of each 6-vector (a column or a twist) by R_Bᵀ.
        v.chunks(3)
            .flat_map(|x| {
                let y = r.transpose() * nalgebra::Vector3::new(x[0], x[1], x[2]);
                [y.x, y.y, y.z]
            })
            .collect()
    };
    let close = |what: &str, a: &[f64], b: &[f64], tol: f64| {
        assert_eq!(a.len(), b.len(), "{what}");
        for (i, (x, y)) in a.iter().zip(b).enumerate() {
            assert!((x - y).abs() <= tol, "{what}[{i}]: {x} vs {y}");
        }
    };
    // Jacobian (column-major blocks from the row-major answer).
    let col_major = |m: Vec<f64>| -> Vec<f64> {
        (0..8)
            .flat_map(|c| (0..6).map(move |r| (r, c)))
            .map(|(r, c)| m[r * 8 + c])
            .collect()
    };
    let named = s
        .ok(
            "panda",
            "jacobian",
            &json!({"q": q, "frame": tcp, "reference": b}),
        )
        .await;
    assert_eq!(named["reference"], b);
    let jn = col_major(nums(&named["jacobians"]));
    let jb = col_major(nums(
        &s.ok("panda", "jacobian", &json!({"q": q, "frame": tcp}))
            .await["jacobians"],
    ));
    close("J in B's axes", &jn, &rotate(&jb), 1e-14);
    // Twists.
    let tw =
        |reference: &str| json!({"q": q, "qdot": qdot, "frames": [tcp], "reference": reference});
    let tn = nums(&s.ok("panda", "frame-velocity", &tw(b)).await["twists"]);
    let tb = nums(&s.ok("panda", "frame-velocity", &tw("base")).await["twists"]);
    close("twist in B's axes", &tn, &rotate(&tb), 1e-14);
    // J̇ in B's axes is the derivative of J in B's axes: central differences along q̇.
    let h = 1e-6;
    let jac_at = |d: f64| {
        let qq: Vec<f64> = q.iter().zip(&qdot).map(|(a, v)| a + d * v).collect();
        json!({"q": qq, "frame": tcp, "reference": b})
    };
    let plus = nums(&s.ok("panda", "jacobian", &jac_at(h)).await["jacobians"]);
    let minus = nums(&s.ok("panda", "jacobian", &jac_at(-h)).await["jacobians"]);
    let fd: Vec<f64> = plus
        .iter()
        .zip(&minus)
        .map(|(p, m)| (p - m) / (2.0 * h))
        .collect();
    let jd = s
        .ok(
            "panda",
            "jacobian-derivative",
            &json!({"q": q, "qdot": qdot, "frame": tcp, "reference": b}),
        )
        .await;
    close(
        "J̇ in B's axes",
        &nums(&jd["jacobian_derivatives"]),
        &fd,
        1e-7,
    );
    // A twist given in B's axes is R_B times it in base axes; a wrench likewise.
    let xi_b = [0.0, 0.1, -0.05, 0.02, 0.0, 0.03];
    let xi_base: Vec<f64> = xi_b
        .chunks(3)
        .flat_map(|x| {
            let y = r * nalgebra::Vector3::new(x[0], x[1], x[2]);
            [y.x, y.y, y.z]
        })
        .collect();
    let iv = |twist: &[f64], reference: &str| json!({"q": q, "frame": tcp, "twist": twist, "reference": reference});
    let qa = nums(&s.ok("panda", "inverse-velocity", &iv(&xi_b, b)).await["qdot"]);
    let qb = nums(
        &s.ok("panda", "inverse-velocity", &iv(&xi_base, "base"))
            .await["qdot"],
    );
    close("q̇ of a twist in B's axes", &qa, &qb, 1e-12);
    let st = |w: &[f64], reference: &str| json!({"q": q, "frame": tcp, "wrench": w, "reference": reference});
    let ta = nums(&s.ok("panda", "static-torque", &st(&xi_b, b)).await["torque"]);
    let tb = nums(&s.ok("panda", "static-torque", &st(&xi_base, "base")).await["torque"]);
    close("τ of a wrench in B's axes", &ta, &tb, 1e-12);
    // gRPC: reference_frame gives HTTP's bits and answers REFERENCE_NAMED.
    let g = s
        .grpc
        .jacobian(pb::JacobianRequest {
            robot: "panda".into(),
            q: q.to_vec(),
            frame: tcp.into(),
            reference_frame: b.into(),
            ..Default::default()
        })
        .await
        .expect("jacobian")
        .into_inner()
        .jacobian
        .expect("result");
    assert_eq!(
        (g.reference, g.reference_frame.as_str()),
        (pb::Reference::Named as i32, b)
    );
    same_bits(
        "gRPC J in B's axes",
        &g.jacobians,
        &nums(&named["jacobians"]),
    );
    // Bad names and combinations.
    let (st_, v) = s
        .post(
            "panda",
            "jacobian",
            &json!({"q": q, "frame": tcp, "reference": "panda_lnk3"}),
        )
        .await;
    assert_eq!(st_, 400);
    let msg = v["error"]["message"].as_str().unwrap_or_default();
    assert!(
        msg.contains("invalid argument `reference`: `panda_lnk3` is not a reference")
            && msg.contains("did you mean `panda_link3`"),
        "{msg}"
    );
    for (reference, frame, text) in [
        (pb::Reference::Named, "", "REFERENCE_NAMED needs the frame"),
        (
            pb::Reference::Frame,
            b,
            "leave reference unspecified or REFERENCE_NAMED",
        ),
    ] {
        let e = s
            .grpc
            .frame_velocity(pb::FrameVelocityRequest {
                robot: "panda".into(),
                q: q.to_vec(),
                qdot: qdot.to_vec(),
                reference: reference as i32,
                reference_frame: frame.into(),
                ..Default::default()
            })
            .await
            .expect_err("refused");
        assert_eq!(e.code(), Code::InvalidArgument);
        assert!(e.message().contains(text), "{}", e.message());
    }
    s.stop().await;
}
