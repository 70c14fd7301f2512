//! The gRPC API over a real socket: a real [`Service`] with the bundled robots,
//! `serve_grpc` on 127.0.0.1:0, the generated tonic clients.

use std::net::SocketAddr;
use std::path::Path;
use std::sync::Arc;
use std::time::{Duration, Instant};

use kinserve::api::grpc::pb::kinematics_client::KinematicsClient;
use kinserve::api::grpc::pb::robots_client::RobotsClient;
use kinserve::api::grpc::{GrpcOptions, pb, serve_grpc};
use kinserve::api::grpc_bulk;
use kinserve::service::{Limits, Service};
use prost::Message;
use tokio::net::TcpListener;
use tokio::sync::{mpsc, oneshot};
use tokio::task::JoinHandle;
use tokio_stream::wrappers::ReceiverStream;
use tonic::transport::Channel;
use tonic::{Code, Request, Status};

use crate::common::grpc_raw;

const A1: f64 = 1.0;
const A2: f64 = 0.8;
const BIG: usize = 256 * 1024 * 1024;

struct Server {
    addr: SocketAddr,
    service: Arc<Service>,
    stop: Option<oneshot::Sender<()>>,
    task: Option<JoinHandle<Result<(), tonic::transport::Error>>>,
}

impl Server {
    async fn start(limits: Limits, options: GrpcOptions) -> Server {
        let service = Arc::new(Service::new(limits, 2).expect("service"));
        service
            .registry
            .load_dir(&Path::new(env!("CARGO_MANIFEST_DIR")).join("robots"))
            .expect("bundled robots");
        service.set_ready(true);
        let listener = TcpListener::bind("127.0.0.1:0").await.expect("bind");
        let addr = listener.local_addr().expect("addr");
        let (stop, stopped) = oneshot::channel::<()>();
        let task = tokio::spawn(serve_grpc(listener, service.clone(), options, async {
            let _ = stopped.await;
        }));
        Server {
            addr,
            service,
            stop: Some(stop),
            task: Some(task),
        }
    }

    async fn default() -> Server {
        Server::start(Limits::default(), GrpcOptions::default()).await
    }

    async fn channel(&self) -> Channel {
        Channel::from_shared(format!("http://{}", self.addr))
            .expect("uri")
            .connect()
            .await
            .expect("connect")
    }

    async fn kin(&self) -> KinematicsClient<Channel> {
        KinematicsClient::new(self.channel().await)
            .max_decoding_message_size(BIG)
            .max_encoding_message_size(BIG)
    }

    async fn robots(&self) -> RobotsClient<Channel> {
        RobotsClient::new(self.channel().await)
    }

    async fn stop(mut self) {
        if let Some(s) = self.stop.take() {
            let _ = s.send(());
        }
        if let Some(t) = self.task.take() {
            t.await.expect("join").expect("serve");
        }
    }
}

fn robot_text(file: &str) -> String {
    std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("robots")
            .join(file),
    )
    .expect("robot file")
}

fn close(a: f64, b: f64, what: &str) {
    assert!((a - b).abs() < 1e-12, "{what}: {a} vs {b}");
}

fn expect_err<T: std::fmt::Debug>(r: Result<T, Status>, code: Code, needle: &str) -> Status {
    let s = r.expect_err("expected an error");
    assert_eq!(s.code(), code, "{s:?}");
    assert!(
        s.message().contains(needle),
        "message `{}` should contain `{needle}`",
        s.message()
    );
    s
}

fn with_auth<T>(msg: T, value: &str) -> Request<T> {
    let mut req = Request::new(msg);
    req.metadata_mut()
        .insert("authorization", value.parse().expect("ascii"));
    req
}

fn bytes<M: Message>(m: &M) -> Vec<u8> {
    m.encode_to_vec()
}

/// The panda's 8 joint values for configuration `b`.
fn panda_q(b: usize) -> Vec<f64> {
    let t = b as f64;
    vec![
        0.1 + 0.2 * t,
        -0.4 + 0.1 * t,
        0.3,
        -1.8 + 0.05 * t,
        0.2,
        1.6 - 0.1 * t,
        0.7,
        0.02,
    ]
}

fn panda_batch(batch: usize) -> Vec<f64> {
    (0..batch).flat_map(panda_q).collect()
}

// ---------------------------------------------------------------- kinematics

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn fk_planar_2r_matches_closed_form() {
    let srv = Server::default().await;
    let mut kin = srv.kin().await;
    let qs = [(0.3, 0.5), (-1.2, 2.0), (2.5, -0.7)];
    let q: Vec<f64> = qs.iter().flat_map(|&(a, b)| [a, b]).collect();
    let r = kin
        .forward_kinematics(pb::ForwardKinematicsRequest {
            robot: "planar_2r".into(),
            q,
            batch_size: 3,
            frames: vec!["tip".into(), "link2".into()],
            ..Default::default()
        })
        .await
        .expect("fk")
        .into_inner();
    assert_eq!((r.batch_size, r.batched, r.dof), (3, true, 2));
    assert!(r.robot_id.starts_with("sha256:"));
    let fk = r.fk.expect("fk part");
    assert_eq!(fk.frames, ["tip", "link2"]);
    assert_eq!(fk.poses.len(), 3 * 2 * 16);
    for (b, &(q1, q2)) in qs.iter().enumerate() {
        let tip = &fk.poses[b * 32..b * 32 + 16];
        let elbow = &fk.poses[b * 32 + 16..b * 32 + 32];
        let (c1, s1, c12, s12) = (q1.cos(), q1.sin(), (q1 + q2).cos(), (q1 + q2).sin());
        close(tip[3], A1 * c1 + A2 * c12, "tip x");
        close(tip[7], A1 * s1 + A2 * s12, "tip y");
        close(tip[11], 0.0, "tip z");
        close(tip[0], c12, "R00");
        close(tip[1], -s12, "R01");
        close(tip[4], s12, "R10");
        assert_eq!(&tip[12..], &[0.0, 0.0, 0.0, 1.0]);
        close(elbow[3], A1 * c1, "link2 x");
        close(elbow[7], A1 * s1, "link2 y");
    }

    // Unbatched: batch_size 0, q has exactly n values; tips by default.
    let r = kin
        .forward_kinematics(pb::ForwardKinematicsRequest {
            robot: "planar_2r".into(),
            q: vec![0.3, 0.5],
            ..Default::default()
        })
        .await
        .expect("fk")
        .into_inner();
    assert_eq!((r.batch_size, r.batched), (1, false));
    let fk = r.fk.expect("fk part");
    assert_eq!(fk.frames, ["tip"]);
    assert_eq!(fk.poses.len(), 16);
    close(fk.poses[3], A1 * 0.3f64.cos() + A2 * 0.8f64.cos(), "tip x");
    srv.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn fk_panda_matches_the_core() {
    let srv = Server::default().await;
    let mut kin = srv.kin().await;
    let model = kinserve::model::load_model_file(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("robots/panda.urdf"),
    )
    .expect("panda");
    let r = kin
        .forward_kinematics(pb::ForwardKinematicsRequest {
            robot: "panda".into(),
            q: panda_batch(4),
            batch_size: 4,
            frames: vec![],
            ..Default::default()
        })
        .await
        .expect("fk")
        .into_inner();
    let fk = r.fk.expect("fk part");
    assert_eq!(fk.frames, model.tip_names());
    let k = fk.frames.len();
    assert_eq!(k, 3);
    assert_eq!(fk.poses.len(), 4 * k * 16);
    let mut ws = kinserve::Workspace::new(&model);
    for b in 0..4 {
        kinserve::algo::forward_kinematics(&model, &mut ws, &panda_q(b)).expect("core fk");
        for (i, name) in fk.frames.iter().enumerate() {
            let f = model.frame_id(name).expect("frame");
            let mut want = [0.0; 16];
            kinserve::algo::frame_pose(&model, &ws, f).write_row_major(&mut want);
            let got = &fk.poses[(b * k + i) * 16..(b * k + i + 1) * 16];
            for (g, w) in got.iter().zip(want) {
                close(*g, w, name);
            }
        }
    }
    srv.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn jacobian_shapes_and_reduced_rows() {
    let srv = Server::default().await;
    let mut kin = srv.kin().await;
    let qs = [(0.3, 0.5), (-1.2, 2.0)];
    let r = kin
        .jacobian(pb::JacobianRequest {
            robot: "planar_2r".into(),
            q: qs.iter().flat_map(|&(a, b)| [a, b]).collect(),
            batch_size: 2,
            rows: vec!["vx".into(), "vy".into()],
            ..Default::default()
        })
        .await
        .expect("jacobian")
        .into_inner();
    let j = r.jacobian.expect("part");
    assert_eq!(j.frame, "tip");
    assert_eq!(j.reference, pb::Reference::Base as i32);
    assert_eq!(j.rows, ["vx", "vy"]);
    assert_eq!(j.columns, ["joint1", "joint2"]);
    assert_eq!(j.jacobians.len(), 2 * 2 * 2); // B·m·n
    for (b, &(q1, q2)) in qs.iter().enumerate() {
        let (c1, s1, c12, s12) = (q1.cos(), q1.sin(), (q1 + q2).cos(), (q1 + q2).sin());
        let jb = &j.jacobians[b * 4..b * 4 + 4];
        close(jb[0], -A1 * s1 - A2 * s12, "J00");
        close(jb[1], -A2 * s12, "J01");
        close(jb[2], A1 * c1 + A2 * c12, "J10");
        close(jb[3], A2 * c12, "J11");
    }

    // Panda, full 6 rows, 8 columns, named frame, frame reference.
    let r = kin
        .jacobian(pb::JacobianRequest {
            robot: "panda".into(),
            q: panda_batch(3),
            batch_size: 3,
            frame: "panda_hand_tcp".into(),
            reference: pb::Reference::Frame as i32,
            ..Default::default()
        })
        .await
        .expect("jacobian")
        .into_inner();
    let j = r.jacobian.expect("part");
    assert_eq!(j.rows, ["wx", "wy", "wz", "vx", "vy", "vz"]);
    assert_eq!(j.columns.len(), 8);
    assert_eq!(j.reference, pb::Reference::Frame as i32);
    assert_eq!(j.jacobians.len(), 3 * 6 * 8);
    srv.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn inverse_velocity_solves_the_task() {
    let srv = Server::default().await;
    let mut kin = srv.kin().await;
    let qs = [(0.3, 0.5), (-1.2, 2.0)];
    let twist = [0.1, -0.2];
    let r = kin
        .inverse_velocity(pb::InverseVelocityRequest {
            robot: "planar_2r".into(),
            q: qs.iter().flat_map(|&(a, b)| [a, b]).collect(),
            batch_size: 2,
            rows: vec!["vx".into(), "vy".into()],
            twist: twist.to_vec(),
            ..Default::default()
        })
        .await
        .expect("velocity")
        .into_inner();
    let v = r.inverse_velocity.expect("part");
    assert_eq!(v.frames, ["tip"]);
    assert_eq!(v.rows, ["vx", "vy"]);
    assert_eq!(v.qdot.len(), 2 * 2);
    assert_eq!(v.rank, [2, 2]);
    assert_eq!(v.damping, 0.0);
    for (b, &(q1, q2)) in qs.iter().enumerate() {
        let (c1, s1, c12, s12) = (q1.cos(), q1.sin(), (q1 + q2).cos(), (q1 + q2).sin());
        let (d1, d2) = (v.qdot[2 * b], v.qdot[2 * b + 1]);
        let vx = (-A1 * s1 - A2 * s12) * d1 - A2 * s12 * d2;
        let vy = (A1 * c1 + A2 * c12) * d1 + A2 * c12 * d2;
        assert!((vx - twist[0]).abs() < 1e-9 && (vy - twist[1]).abs() < 1e-9);
        assert!(v.residual[b] < 1e-9);
    }

    // One twist per configuration (twist_rows = B) and damping.
    let r = kin
        .inverse_velocity(pb::InverseVelocityRequest {
            robot: "planar_2r".into(),
            q: vec![0.3, 0.5, -1.2, 2.0],
            batch_size: 2,
            rows: vec!["vx".into(), "vy".into()],
            twist: vec![0.1, 0.0, 0.0, 0.1],
            twist_rows: 2,
            damping: Some(0.01),
            ..Default::default()
        })
        .await
        .expect("velocity")
        .into_inner();
    let v = r.inverse_velocity.expect("part");
    assert_eq!(v.damping, 0.01);
    assert_eq!(v.qdot.len(), 4);
    srv.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn singularity_of_the_stretched_2r_arm() {
    let srv = Server::default().await;
    let mut kin = srv.kin().await;
    let r = kin
        .singularity(pb::SingularityRequest {
            robot: "planar_2r".into(),
            q: vec![0.3, 0.0, 0.3, 1.0],
            batch_size: 2,
            rows: vec!["vx".into(), "vy".into()],
            ..Default::default()
        })
        .await
        .expect("singularity")
        .into_inner();
    let s = r.singularity.expect("part");
    assert_eq!(s.k, 2);
    assert_eq!(s.singular_values.len(), 2 * 2);
    assert_eq!(s.singular, [true, false]);
    assert_eq!(s.determinant.len(), 2, "square reduced J has a determinant");
    assert!(s.determinant[0].abs() < 1e-12, "det {}", s.determinant[0]);
    close(
        s.determinant[1],
        A1 * A2 * 1.0f64.sin(),
        "det = a1 a2 sin q2",
    );
    assert!(s.condition_number[0] > 1e12 || s.condition_number[0].is_infinite());
    assert!(s.condition_number[1].is_finite());
    assert_eq!(s.lost_direction.len(), 2 * 2);
    assert_eq!(s.null_motion.len(), 2 * 2);

    // Not square (all six rows): no determinant.
    let r = kin
        .singularity(pb::SingularityRequest {
            robot: "planar_2r".into(),
            q: vec![0.3, 1.0],
            ..Default::default()
        })
        .await
        .expect("singularity")
        .into_inner();
    let s = r.singularity.expect("part");
    assert!(s.determinant.is_empty());
    assert_eq!(s.rows.len(), 6);
    srv.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn static_torque_with_gravity_and_wrench() {
    let srv = Server::default().await;
    let mut kin = srv.kin().await;
    let (m1, m2, g) = (2.0, 1.5, 9.81);
    let (q1, q2): (f64, f64) = (0.4, -0.9);
    let (c1, c12) = (q1.cos(), (q1 + q2).cos());
    // Gravity in the arm's plane, along -y of the base.
    let r = kin
        .static_torque(pb::StaticTorqueRequest {
            robot: "planar_2r".into(),
            q: vec![q1, q2],
            gravity: Some(pb::Gravity {
                mode: pb::GravityMode::Unspecified as i32,
                vector: vec![0.0, -g, 0.0],
            }),
            ..Default::default()
        })
        .await
        .expect("torque")
        .into_inner();
    let t = r.static_torque.expect("part");
    assert_eq!(t.gravity, [0.0, -g, 0.0]);
    assert_eq!(t.frame, None);
    let tau1 = g * (m1 * 0.5 * A1 * c1 + m2 * (A1 * c1 + 0.5 * A2 * c12));
    let tau2 = g * m2 * 0.5 * A2 * c12;
    close(t.gravity_torque[0], tau1, "tau_g1");
    close(t.gravity_torque[1], tau2, "tau_g2");
    assert_eq!(t.torque, t.gravity_torque);

    // A force f_y = 1 N at the tip, gravity off: tau = J_v^T f.
    let r = kin
        .static_torque(pb::StaticTorqueRequest {
            robot: "planar_2r".into(),
            q: vec![q1, q2],
            wrench: vec![0.0, 0.0, 0.0, 0.0, 1.0, 0.0],
            gravity: Some(pb::Gravity {
                mode: pb::GravityMode::Off as i32,
                vector: vec![],
            }),
            ..Default::default()
        })
        .await
        .expect("torque")
        .into_inner();
    let t = r.static_torque.expect("part");
    assert_eq!(t.frame.as_deref(), Some("tip"));
    assert!(t.gravity_torque.is_empty() && t.gravity.is_empty());
    close(t.torque[0], A1 * c1 + A2 * c12, "tau1");
    close(t.torque[1], A2 * c12, "tau2");

    // Default gravity on the panda (AUTO without wrench).
    let r = kin
        .static_torque(pb::StaticTorqueRequest {
            robot: "panda".into(),
            q: panda_batch(2),
            batch_size: 2,
            ..Default::default()
        })
        .await
        .expect("torque")
        .into_inner();
    let t = r.static_torque.expect("part");
    assert_eq!(t.gravity, [0.0, 0.0, -9.81]);
    assert_eq!(t.torque.len(), 2 * 8);
    assert_eq!(t.gravity_torque.len(), 2 * 8);
    srv.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn compute_parts_equal_the_single_rpcs_bit_for_bit() {
    let srv = Server::default().await;
    let mut kin = srv.kin().await;
    let batch = 5;
    let q = panda_batch(batch);
    let jac = pb::JacobianOptions {
        frame: "panda_hand_tcp".into(),
        reference: pb::Reference::Frame as i32,
        rows: vec![],
        point: vec![0.0, 0.01, 0.02],
        ..Default::default()
    };
    let vel = pb::InverseVelocityOptions {
        frame: "panda_link8".into(),
        twist: vec![0.0, 0.0, 0.1, 0.05, 0.0, -0.02],
        damping: Some(0.05),
        nullspace: vec![0.1; 8],
        ..Default::default()
    };
    let sing = pb::SingularityOptions {
        frame: "panda_link8".into(),
        rows: vec!["vx".into(), "vy".into(), "vz".into()],
        ..Default::default()
    };
    let torque = pb::StaticTorqueOptions {
        wrench: (0..batch * 6).map(|i| i as f64 * 0.1).collect(),
        wrench_rows: batch as u32,
        frame: "panda_hand_tcp".into(),
        gravity: Some(pb::Gravity {
            mode: pb::GravityMode::On as i32,
            vector: vec![],
        }),
        ..Default::default()
    };
    let all = kin
        .compute(pb::ComputeRequest {
            robot: "panda".into(),
            q: q.clone(),
            batch_size: batch as u32,
            fk: Some(pb::FkOptions {
                frames: vec!["panda_link8".into(), "panda_leftfinger".into()],
                ..Default::default()
            }),
            jacobian: Some(jac.clone()),
            inverse_velocity: Some(vel.clone()),
            singularity: Some(sing.clone()),
            static_torque: Some(torque.clone()),
            ..Default::default()
        })
        .await
        .expect("compute")
        .into_inner();
    assert_eq!(all.batch_size, batch as u32);
    let fk = kin
        .forward_kinematics(pb::ForwardKinematicsRequest {
            robot: "panda".into(),
            q: q.clone(),
            batch_size: batch as u32,
            frames: vec!["panda_link8".into(), "panda_leftfinger".into()],
            ..Default::default()
        })
        .await
        .expect("fk")
        .into_inner();
    let j = kin
        .jacobian(pb::JacobianRequest {
            robot: "panda".into(),
            q: q.clone(),
            batch_size: batch as u32,
            frame: jac.frame,
            reference: jac.reference,
            rows: jac.rows,
            point: jac.point,
            ..Default::default()
        })
        .await
        .expect("jacobian")
        .into_inner();
    let v = kin
        .inverse_velocity(pb::InverseVelocityRequest {
            robot: "panda".into(),
            q: q.clone(),
            batch_size: batch as u32,
            frame: vel.frame,
            twist: vel.twist,
            damping: vel.damping,
            nullspace: vel.nullspace,
            ..Default::default()
        })
        .await
        .expect("velocity")
        .into_inner();
    let s = kin
        .singularity(pb::SingularityRequest {
            robot: "panda".into(),
            q: q.clone(),
            batch_size: batch as u32,
            frame: sing.frame,
            rows: sing.rows,
            ..Default::default()
        })
        .await
        .expect("singularity")
        .into_inner();
    let t = kin
        .static_torque(pb::StaticTorqueRequest {
            robot: "panda".into(),
            q,
            batch_size: batch as u32,
            wrench: torque.wrench,
            wrench_rows: torque.wrench_rows,
            frame: torque.frame,
            reference: torque.reference,
            gravity: torque.gravity,
            payload: torque.payload,
            effort_limits: torque.effort_limits,
            payload_capacity: torque.payload_capacity,
            ..Default::default()
        })
        .await
        .expect("torque")
        .into_inner();
    let (a_fk, a_j, a_v, a_s, a_t) = (
        all.fk.expect("fk"),
        all.jacobian.expect("jacobian"),
        all.inverse_velocity.expect("velocity"),
        all.singularity.expect("singularity"),
        all.static_torque.expect("torque"),
    );
    assert_eq!(a_fk.poses.len(), batch * 2 * 16);
    assert_eq!(bytes(&a_fk), bytes(&fk.fk.expect("fk")));
    assert_eq!(bytes(&a_j), bytes(&j.jacobian.expect("jacobian")));
    assert_eq!(bytes(&a_v), bytes(&v.inverse_velocity.expect("velocity")));
    assert_eq!(bytes(&a_s), bytes(&s.singularity.expect("singularity")));
    assert_eq!(bytes(&a_t), bytes(&t.static_torque.expect("torque")));
    srv.stop().await;
}

/// The bulk methods (served by `grpc_bulk` in front of tonic) on a request large
/// enough to arrive in several HTTP/2 DATA frames and an answer of megabytes: the
/// same values, bit for bit, as `Compute` (tonic's own path), with a `grpc-timeout`
/// and custom metadata on the call; and their errors are every method's.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bulk_rpcs_on_multi_frame_requests_equal_compute() {
    let srv = Server::default().await;
    let mut kin = srv.kin().await;
    // 3 MB of q: at least 3 DATA frames of the server's 1 MiB maximum.
    let batch = 40_001;
    let q = panda_batch(batch);
    let frames = vec!["panda_hand_tcp".to_string(), "panda_link3".to_string()];
    let jac = pb::JacobianOptions {
        frame: "panda_hand_tcp".into(),
        reference: pb::Reference::Base as i32,
        rows: vec!["vx".into(), "wz".into()],
        point: vec![],
        ..Default::default()
    };
    let all = kin
        .compute(pb::ComputeRequest {
            robot: "panda".into(),
            q: q.clone(),
            batch_size: batch as u32,
            fk: Some(pb::FkOptions {
                frames: frames.clone(),
                ..Default::default()
            }),
            jacobian: Some(jac.clone()),
            ..Default::default()
        })
        .await
        .expect("compute")
        .into_inner();
    let mut req = Request::new(pb::ForwardKinematicsRequest {
        robot: "panda".into(),
        q: q.clone(),
        batch_size: batch as u32,
        frames,
        ..Default::default()
    });
    req.set_timeout(Duration::from_secs(60));
    req.metadata_mut()
        .insert("x-request-id", "bulk-1".parse().expect("ascii"));
    let fk = kin.forward_kinematics(req).await.expect("fk").into_inner();
    assert_eq!((fk.batch_size, fk.batched, fk.dof), (batch as u32, true, 8));
    let a_fk = all.fk.expect("fk");
    assert_eq!(a_fk.poses.len(), batch * 2 * 16);
    assert_eq!(bytes(&a_fk), bytes(&fk.fk.expect("fk")));

    let mut req = Request::new(pb::JacobianRequest {
        robot: "panda".into(),
        q,
        batch_size: batch as u32,
        frame: jac.frame,
        reference: jac.reference,
        rows: jac.rows,
        point: jac.point,
        ..Default::default()
    });
    req.set_timeout(Duration::from_secs(60));
    let j = kin.jacobian(req).await.expect("jacobian").into_inner();
    assert_eq!(
        bytes(&all.jacobian.expect("jacobian")),
        bytes(&j.jacobian.expect("jacobian"))
    );

    // Errors of the bulk path are those of every method.
    expect_err(
        kin.forward_kinematics(pb::ForwardKinematicsRequest {
            robot: "no_such_robot".into(),
            q: vec![0.0; 8],
            ..Default::default()
        })
        .await,
        Code::NotFound,
        "no_such_robot",
    );
    expect_err(
        kin.jacobian(pb::JacobianRequest {
            robot: "panda".into(),
            q: vec![0.0; 7],
            ..Default::default()
        })
        .await,
        Code::InvalidArgument,
        "q",
    );
    srv.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn stream_answers_each_message_in_order() {
    let srv = Server::default().await;
    let mut kin = srv.kin().await;
    let (tx, rx) = mpsc::channel(4);
    let mut answers = kin
        .stream(ReceiverStream::new(rx))
        .await
        .expect("stream")
        .into_inner();
    let settings = pb::StreamSettings {
        robot: "planar_2r".into(),
        fk: Some(pb::FkOptions::default()),
        inverse_velocity: Some(pb::InverseVelocityOptions {
            rows: vec!["vx".into(), "vy".into()],
            twist: vec![0.1, 0.0],
            ..Default::default()
        }),
        ..Default::default()
    };
    let steps = [
        (Some(settings), vec![0.3, 0.5], 0u32, vec![]),
        (None, vec![0.4, 0.6], 0, vec![0.0, 0.1]),
        (None, vec![0.5, 0.7, -0.5, 1.0], 2, vec![]),
    ];
    // A control loop: send one message, wait for its answer, send the next.
    for (i, (settings, q, batch_size, twist)) in steps.into_iter().enumerate() {
        let qs = q.clone();
        tx.send(pb::StreamRequest {
            settings,
            q,
            batch_size,
            twist: twist.clone(),
            sequence: 100 + i as u64,
            ..Default::default()
        })
        .await
        .expect("send");
        let a = tokio::time::timeout(Duration::from_secs(10), answers.message())
            .await
            .expect("answered before the next message")
            .expect("status")
            .expect("an answer");
        assert_eq!(a.sequence, 100 + i as u64);
        let res = a.result.expect("result");
        let b = qs.len() / 2;
        assert_eq!(res.batch_size as usize, b);
        let fk = res.fk.expect("fk");
        for c in 0..b {
            let (q1, q2) = (qs[2 * c], qs[2 * c + 1]);
            close(
                fk.poses[16 * c + 3],
                A1 * q1.cos() + A2 * (q1 + q2).cos(),
                "tip x",
            );
        }
        let v = res.inverse_velocity.expect("velocity");
        assert_eq!(v.qdot.len(), 2 * b);
        // The second message's twist override (0, 0.1) is used for it only.
        let want = if i == 1 { [0.0, 0.1] } else { [0.1, 0.0] };
        let (q1, q2) = (qs[0], qs[1]);
        let (s1, c1, s12, c12) = (q1.sin(), q1.cos(), (q1 + q2).sin(), (q1 + q2).cos());
        let vx = (-A1 * s1 - A2 * s12) * v.qdot[0] - A2 * s12 * v.qdot[1];
        let vy = (A1 * c1 + A2 * c12) * v.qdot[0] + A2 * c12 * v.qdot[1];
        assert!((vx - want[0]).abs() < 1e-9 && (vy - want[1]).abs() < 1e-9);
    }
    drop(tx);
    assert!(answers.message().await.expect("clean end").is_none());
    srv.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn stream_errors_end_the_stream() {
    let srv = Server::default().await;
    let mut kin = srv.kin().await;

    // No settings in the first message.
    let first = pb::StreamRequest {
        q: vec![0.1, 0.2],
        ..Default::default()
    };
    let mut answers = kin
        .stream(tokio_stream::iter(vec![first]))
        .await
        .expect("stream")
        .into_inner();
    expect_err(answers.message().await, Code::InvalidArgument, "settings");

    // A good message, then a NaN: one answer, then the status naming message 1.
    let settings = pb::StreamSettings {
        robot: "planar_2r".into(),
        fk: Some(pb::FkOptions::default()),
        ..Default::default()
    };
    let msgs = vec![
        pb::StreamRequest {
            settings: Some(settings),
            q: vec![0.1, 0.2],
            sequence: 1,
            ..Default::default()
        },
        pb::StreamRequest {
            q: vec![0.1, f64::NAN],
            sequence: 2,
            ..Default::default()
        },
        pb::StreamRequest {
            q: vec![0.1, 0.2],
            sequence: 3,
            ..Default::default()
        },
    ];
    let mut answers = kin
        .stream(tokio_stream::iter(msgs))
        .await
        .expect("stream")
        .into_inner();
    let a = answers.message().await.expect("first").expect("answer");
    assert_eq!(a.sequence, 1);
    let s = expect_err(answers.message().await, Code::InvalidArgument, "q[1]");
    assert!(s.message().contains("stream message 1"), "{}", s.message());

    // A twist without an inverse_velocity part in the settings.
    let msgs = vec![pb::StreamRequest {
        settings: Some(pb::StreamSettings {
            robot: "planar_2r".into(),
            fk: Some(pb::FkOptions::default()),
            ..Default::default()
        }),
        q: vec![0.1, 0.2],
        twist: vec![0.1, 0.0],
        ..Default::default()
    }];
    let mut answers = kin
        .stream(tokio_stream::iter(msgs))
        .await
        .expect("stream")
        .into_inner();
    expect_err(answers.message().await, Code::InvalidArgument, "twist");
    srv.stop().await;
}

// ---------------------------------------------------------------- robots

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn robots_upload_get_list_delete() {
    let srv = Server::default().await;
    let mut robots = srv.robots().await;
    let urdf_2r = robot_text("planar_2r.urdf");
    let upload = |name: &str, urdf: &str, replace: bool| pb::UploadRequest {
        name: name.into(),
        model: Some(pb::upload_request::Model::Urdf(urdf.into())),
        replace,
        ..Default::default()
    };
    let r = robots
        .upload(upload("my_arm", &urdf_2r, false))
        .await
        .expect("upload")
        .into_inner();
    assert!(r.created);
    assert_eq!(r.outcome, pb::UploadOutcome::Created as i32);
    let d = r.robot.expect("description");
    assert_eq!(
        (d.name.as_str(), d.robot_name.as_str()),
        ("my_arm", "planar_2r")
    );
    assert_eq!(d.dof, 2);
    assert!(!d.bundled);
    assert_eq!(d.format, pb::ModelFormat::Urdf as i32);
    let id = d.id.clone();

    // Same content again: nothing changes.
    let r = robots
        .upload(upload("my_arm", &urdf_2r, false))
        .await
        .expect("upload")
        .into_inner();
    assert!(!r.created);
    assert_eq!(r.outcome, pb::UploadOutcome::Unchanged as i32);
    assert_eq!(r.robot.expect("d").id, id);

    // Different content, same name.
    let urdf_3r = robot_text("planar_3r.urdf");
    expect_err(
        robots.upload(upload("my_arm", &urdf_3r, false)).await,
        Code::AlreadyExists,
        "my_arm",
    );
    let r = robots
        .upload(upload("my_arm", &urdf_3r, true))
        .await
        .expect("replace")
        .into_inner();
    assert_eq!(r.outcome, pb::UploadOutcome::Replaced as i32);
    assert!(!r.created);
    let d = r.robot.expect("d");
    assert_eq!(d.dof, 3);
    assert_ne!(d.id, id);

    // A DH table.
    let r = robots
        .upload(pb::UploadRequest {
            name: "my_dh".into(),
            model: Some(pb::upload_request::Model::DhJson(robot_text(
                "planar_2r.dh.json",
            ))),
            replace: false,
            ..Default::default()
        })
        .await
        .expect("dh upload")
        .into_inner();
    assert_eq!(r.robot.expect("d").format, pb::ModelFormat::DhJson as i32);

    // Get by name and by id.
    let by_name = robots
        .get(pb::GetRequest {
            robot: "my_arm".into(),
        })
        .await
        .expect("get")
        .into_inner()
        .robot
        .expect("d");
    let by_id = robots
        .get(pb::GetRequest {
            robot: by_name.id.clone(),
        })
        .await
        .expect("get by id")
        .into_inner()
        .robot
        .expect("d");
    assert_eq!(by_name, by_id);

    // The bundled panda's description.
    let panda = robots
        .get(pb::GetRequest {
            robot: "panda".into(),
        })
        .await
        .expect("get")
        .into_inner()
        .robot
        .expect("d");
    assert_eq!(panda.dof, 8);
    assert_eq!(panda.joints.len(), 8);
    assert!(panda.bundled);
    assert_eq!(panda.joints[0].name, "panda_joint1");
    assert_eq!(panda.joints[0].r#type, pb::JointType::Revolute as i32);
    assert!(panda.joints[0].lower.is_some() && panda.joints[0].upper.is_some());
    assert_eq!(panda.joints[7].r#type, pb::JointType::Prismatic as i32);
    assert_eq!(panda.tips.len(), 3);
    assert!(panda.frames.contains(&"panda_hand_tcp".to_string()));
    assert!(panda.mass > 10.0);
    let dual = robots
        .get(pb::GetRequest {
            robot: "dual_arm".into(),
        })
        .await
        .expect("get")
        .into_inner()
        .robot
        .expect("d");
    let head = dual
        .joints
        .iter()
        .find(|j| j.name == "head_pan")
        .expect("head_pan");
    assert_eq!(head.r#type, pb::JointType::Continuous as i32);
    assert_eq!((head.lower, head.upper), (None, None));

    let list = robots
        .list(pb::ListRequest {})
        .await
        .expect("list")
        .into_inner()
        .robots;
    let names: Vec<&str> = list.iter().map(|d| d.name.as_str()).collect();
    for n in ["my_arm", "my_dh", "panda", "planar_2r", "planar_2r_dh"] {
        assert!(names.contains(&n), "{n} in {names:?}");
    }

    // Delete the upload; the bundled robot refuses.
    let r = robots
        .delete(pb::DeleteRequest {
            robot: "my_arm".into(),
        })
        .await
        .expect("delete")
        .into_inner();
    assert_eq!(r.robot.expect("d").name, "my_arm");
    expect_err(
        robots
            .get(pb::GetRequest {
                robot: "my_arm".into(),
            })
            .await,
        Code::NotFound,
        "my_arm",
    );
    expect_err(
        robots
            .delete(pb::DeleteRequest {
                robot: "panda".into(),
            })
            .await,
        Code::FailedPrecondition,
        "bundled",
    );
    expect_err(
        robots.upload(upload("panda", &urdf_3r, true)).await,
        Code::FailedPrecondition,
        "bundled",
    );
    srv.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn malformed_uploads_are_invalid_argument() {
    let srv = Server::default().await;
    let mut robots = srv.robots().await;
    let bad = |name: &str, urdf: &str| pb::UploadRequest {
        name: name.into(),
        model: Some(pb::upload_request::Model::Urdf(urdf.into())),
        replace: false,
        ..Default::default()
    };
    expect_err(
        robots
            .upload(bad("broken", "<robot name=\"x\"><link"))
            .await,
        Code::InvalidArgument,
        "URDF",
    );
    expect_err(
        robots.upload(bad("broken", r#"<r xmlns="1":=""/>"#)).await,
        Code::InvalidArgument,
        "",
    );
    expect_err(
        robots
            .upload(bad("bad name!", &robot_text("planar_2r.urdf")))
            .await,
        Code::InvalidArgument,
        "name",
    );
    expect_err(
        robots
            .upload(pb::UploadRequest {
                name: "nothing".into(),
                model: None,
                replace: false,
                ..Default::default()
            })
            .await,
        Code::InvalidArgument,
        "model",
    );
    expect_err(
        robots
            .upload(pb::UploadRequest {
                name: "bad_dh".into(),
                model: Some(pb::upload_request::Model::DhJson("{\"joints\": 3}".into())),
                replace: false,
                ..Default::default()
            })
            .await,
        Code::InvalidArgument,
        "DH",
    );
    srv.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn admin_token_guards_uploads_and_deletes() {
    let srv = Server::start(
        Limits::default(),
        GrpcOptions {
            admin_token: Some("s3cret-token".into()),
            ..GrpcOptions::default()
        },
    )
    .await;
    let mut robots = srv.robots().await;
    let upload = || pb::UploadRequest {
        name: "guarded".into(),
        model: Some(pb::upload_request::Model::Urdf(robot_text(
            "planar_2r.urdf",
        ))),
        replace: false,
        ..Default::default()
    };
    let s = expect_err(
        robots.upload(upload()).await,
        Code::Unauthenticated,
        "authorization",
    );
    assert!(!s.message().contains("s3cret"));
    let s = expect_err(
        robots.upload(with_auth(upload(), "Bearer wrong")).await,
        Code::Unauthenticated,
        "wrong admin token",
    );
    assert!(!s.message().contains("s3cret"));
    expect_err(
        robots
            .upload(with_auth(upload(), "Bearer s3cret-token-longer"))
            .await,
        Code::Unauthenticated,
        "",
    );
    let r = robots
        .upload(with_auth(upload(), "Bearer s3cret-token"))
        .await
        .expect("authorised upload")
        .into_inner();
    assert!(r.created);
    // Reading needs no token.
    robots
        .get(pb::GetRequest {
            robot: "guarded".into(),
        })
        .await
        .expect("get");
    expect_err(
        robots
            .delete(pb::DeleteRequest {
                robot: "guarded".into(),
            })
            .await,
        Code::Unauthenticated,
        "",
    );
    robots
        .delete(with_auth(
            pb::DeleteRequest {
                robot: "guarded".into(),
            },
            "Bearer s3cret-token",
        ))
        .await
        .expect("authorised delete");
    srv.stop().await;
}

// ---------------------------------------------------------------- health, reflection

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn health_follows_readiness() {
    use tonic_health::pb::HealthCheckRequest;
    use tonic_health::pb::health_check_response::ServingStatus;
    use tonic_health::pb::health_client::HealthClient;

    let srv = Server::default().await;
    let mut health = HealthClient::new(srv.channel().await);
    let check = |service: &str| HealthCheckRequest {
        service: service.into(),
    };
    for name in ["", "kinserve.v1.Kinematics", "kinserve.v1.Robots"] {
        let r = health.check(check(name)).await.expect("check").into_inner();
        assert_eq!(r.status, ServingStatus::Serving as i32, "{name}");
    }
    expect_err(
        health.check(check("no.such.Service")).await,
        Code::NotFound,
        "",
    );

    // Draining: NOT_SERVING within a few polls, and compute refuses work.
    srv.service.start_draining();
    let t = Instant::now();
    loop {
        let r = health
            .check(check("kinserve.v1.Kinematics"))
            .await
            .expect("check")
            .into_inner();
        if r.status == ServingStatus::NotServing as i32 {
            break;
        }
        assert!(t.elapsed() < Duration::from_secs(5), "still serving");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    let mut kin = srv.kin().await;
    expect_err(
        kin.forward_kinematics(pb::ForwardKinematicsRequest {
            robot: "planar_2r".into(),
            q: vec![0.0, 0.0],
            ..Default::default()
        })
        .await,
        Code::Unavailable,
        "shutting down",
    );
    srv.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn reflection_lists_the_services_v1_and_v1alpha() {
    let srv = Server::default().await;
    let want = [
        "kinserve.v1.Kinematics",
        "kinserve.v1.Robots",
        "grpc.health.v1.Health",
    ];
    {
        use tonic_reflection::pb::v1::ServerReflectionRequest;
        use tonic_reflection::pb::v1::server_reflection_client::ServerReflectionClient;
        use tonic_reflection::pb::v1::server_reflection_request::MessageRequest;
        use tonic_reflection::pb::v1::server_reflection_response::MessageResponse;
        let mut client = ServerReflectionClient::new(srv.channel().await);
        let reqs = vec![
            ServerReflectionRequest {
                host: String::new(),
                message_request: Some(MessageRequest::ListServices(String::new())),
            },
            ServerReflectionRequest {
                host: String::new(),
                message_request: Some(MessageRequest::FileContainingSymbol(
                    "kinserve.v1.Kinematics".into(),
                )),
            },
        ];
        let mut answers = client
            .server_reflection_info(tokio_stream::iter(reqs))
            .await
            .expect("reflection")
            .into_inner();
        let a = answers.message().await.expect("status").expect("answer");
        let Some(MessageResponse::ListServicesResponse(list)) = a.message_response else {
            panic!("unexpected answer {a:?}");
        };
        let names: Vec<String> = list.service.into_iter().map(|s| s.name).collect();
        for w in want {
            assert!(names.iter().any(|n| n == w), "{w} in {names:?}");
        }
        let a = answers.message().await.expect("status").expect("answer");
        let Some(MessageResponse::FileDescriptorResponse(files)) = a.message_response else {
            panic!("unexpected answer {a:?}");
        };
        let fd = prost_types_decode(&files.file_descriptor_proto[0]);
        assert_eq!(fd, "kinserve/v1/kinserve.proto");
    }
    {
        use tonic_reflection::pb::v1alpha::ServerReflectionRequest;
        use tonic_reflection::pb::v1alpha::server_reflection_client::ServerReflectionClient;
        use tonic_reflection::pb::v1alpha::server_reflection_request::MessageRequest;
        use tonic_reflection::pb::v1alpha::server_reflection_response::MessageResponse;
        let mut client = ServerReflectionClient::new(srv.channel().await);
        let reqs = vec![ServerReflectionRequest {
            host: String::new(),
            message_request: Some(MessageRequest::ListServices(String::new())),
        }];
        let mut answers = client
            .server_reflection_info(tokio_stream::iter(reqs))
            .await
            .expect("reflection")
            .into_inner();
        let a = answers.message().await.expect("status").expect("answer");
        let Some(MessageResponse::ListServicesResponse(list)) = a.message_response else {
            panic!("unexpected answer {a:?}");
        };
        let names: Vec<String> = list.service.into_iter().map(|s| s.name).collect();
        for w in want {
            assert!(names.iter().any(|n| n == w), "{w} in {names:?}");
        }
    }
    srv.stop().await;
}

/// The `name` (field 1) of an encoded `FileDescriptorProto`.
fn prost_types_decode(buf: &[u8]) -> String {
    #[derive(Clone, PartialEq, prost::Message)]
    struct NameOnly {
        #[prost(string, tag = "1")]
        name: String,
    }
    NameOnly::decode(buf).expect("descriptor").name
}

// ---------------------------------------------------------------- bad input

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_inputs_get_the_right_code_and_name_the_field() {
    let srv = Server::default().await;
    let mut kin = srv.kin().await;
    let fk = |robot: &str, q: Vec<f64>, batch_size: u32| pb::ForwardKinematicsRequest {
        robot: robot.into(),
        q,
        batch_size,
        frames: vec![],
        ..Default::default()
    };

    // NaN in q: batched index [config][joint], unbatched [joint].
    let mut q = panda_batch(2);
    q[2] = f64::NAN;
    expect_err(
        kin.forward_kinematics(fk("panda", q, 2)).await,
        Code::InvalidArgument,
        "q[0][2]",
    );
    let mut q = panda_batch(2);
    q[8 + 5] = f64::INFINITY;
    expect_err(
        kin.forward_kinematics(fk("panda", q, 2)).await,
        Code::InvalidArgument,
        "q[1][5]",
    );
    expect_err(
        kin.forward_kinematics(fk("planar_2r", vec![0.0, f64::NAN], 0))
            .await,
        Code::InvalidArgument,
        "q[1]",
    );

    // Wrong lengths.
    expect_err(
        kin.forward_kinematics(fk("planar_2r", vec![0.0, 0.1, 0.2], 0))
            .await,
        Code::InvalidArgument,
        "q: expected 2 values, got 3",
    );
    expect_err(
        kin.forward_kinematics(fk("planar_2r", vec![0.0, 0.1, 0.2], 2))
            .await,
        Code::InvalidArgument,
        "batch_size",
    );
    expect_err(
        kin.forward_kinematics(fk("planar_2r", vec![0.0; 6], 2))
            .await,
        Code::InvalidArgument,
        "q[0]: expected 2 values, got 3",
    );

    // Unknown robot, empty robot, unknown frame, several tips.
    expect_err(
        kin.forward_kinematics(fk("no_such_robot", vec![0.0], 0))
            .await,
        Code::NotFound,
        "no_such_robot",
    );
    expect_err(
        kin.forward_kinematics(fk("", vec![0.0], 0)).await,
        Code::InvalidArgument,
        "robot",
    );
    expect_err(
        kin.forward_kinematics(pb::ForwardKinematicsRequest {
            frames: vec!["tip".into(), "nowhere".into()],
            ..fk("planar_2r", vec![0.0, 0.0], 0)
        })
        .await,
        Code::NotFound,
        "nowhere",
    );
    expect_err(
        kin.jacobian(pb::JacobianRequest {
            robot: "panda".into(),
            q: panda_q(0),
            ..Default::default()
        })
        .await,
        Code::InvalidArgument,
        "several tips",
    );

    // Bad row name, bad reference value, NaN point.
    let jac = |rows: Vec<&str>, reference: i32, point: Vec<f64>| pb::JacobianRequest {
        robot: "planar_2r".into(),
        q: vec![0.1, 0.2],
        rows: rows.into_iter().map(String::from).collect(),
        reference,
        point,
        ..Default::default()
    };
    expect_err(
        kin.jacobian(jac(vec!["vx", "speed"], 0, vec![])).await,
        Code::InvalidArgument,
        "rows[1]",
    );
    expect_err(
        kin.jacobian(jac(vec![], 7, vec![])).await,
        Code::InvalidArgument,
        "reference",
    );
    expect_err(
        kin.jacobian(jac(vec![], 0, vec![0.0, f64::NAN, 0.0])).await,
        Code::InvalidArgument,
        "point[1]",
    );
    expect_err(
        kin.jacobian(jac(vec![], 0, vec![0.0, 0.0])).await,
        Code::InvalidArgument,
        "point",
    );

    // Velocity: negative damping, NaN twist, wrong twist length, NaN nullspace.
    let vel =
        |twist: Vec<f64>, damping: Option<f64>, nullspace: Vec<f64>| pb::InverseVelocityRequest {
            robot: "planar_2r".into(),
            q: vec![0.1, 0.2],
            rows: vec!["vx".into(), "vy".into()],
            twist,
            damping,
            nullspace,
            ..Default::default()
        };
    expect_err(
        kin.inverse_velocity(vel(vec![0.1, 0.0], Some(-0.1), vec![]))
            .await,
        Code::InvalidArgument,
        "damping",
    );
    expect_err(
        kin.inverse_velocity(vel(vec![0.1, 0.0], Some(f64::INFINITY), vec![]))
            .await,
        Code::InvalidArgument,
        "damping",
    );
    expect_err(
        kin.inverse_velocity(vel(vec![0.1, f64::NAN], None, vec![]))
            .await,
        Code::InvalidArgument,
        "twist[1]",
    );
    expect_err(
        kin.inverse_velocity(vel(vec![0.1, 0.0, 0.0], None, vec![]))
            .await,
        Code::InvalidArgument,
        "twist",
    );
    expect_err(
        kin.inverse_velocity(vel(vec![0.1, 0.0], None, vec![f64::NAN, 0.0]))
            .await,
        Code::InvalidArgument,
        "nullspace[0]",
    );
    expect_err(
        kin.inverse_velocity(pb::InverseVelocityRequest {
            rank_tolerance: Some(f64::NAN),
            ..vel(vec![0.1, 0.0], None, vec![])
        })
        .await,
        Code::InvalidArgument,
        "rank_tolerance",
    );

    // Singularity threshold.
    expect_err(
        kin.singularity(pb::SingularityRequest {
            robot: "planar_2r".into(),
            q: vec![0.1, 0.2],
            threshold: Some(f64::NAN),
            ..Default::default()
        })
        .await,
        Code::InvalidArgument,
        "threshold",
    );

    // Torque: NaN gravity vector, wrong gravity length, NaN wrench, OFF + vector.
    let torque =
        |wrench: Vec<f64>, mode: pb::GravityMode, vector: Vec<f64>| pb::StaticTorqueRequest {
            robot: "planar_2r".into(),
            q: vec![0.1, 0.2],
            wrench,
            gravity: Some(pb::Gravity {
                mode: mode as i32,
                vector,
            }),
            ..Default::default()
        };
    expect_err(
        kin.static_torque(torque(
            vec![],
            pb::GravityMode::On,
            vec![0.0, 0.0, f64::NAN],
        ))
        .await,
        Code::InvalidArgument,
        "gravity[2]",
    );
    expect_err(
        kin.static_torque(torque(vec![], pb::GravityMode::On, vec![0.0, -9.81]))
            .await,
        Code::InvalidArgument,
        "gravity",
    );
    expect_err(
        kin.static_torque(torque(
            vec![0.0, 0.0, 0.0, f64::NEG_INFINITY, 0.0, 0.0],
            pb::GravityMode::Off,
            vec![],
        ))
        .await,
        Code::InvalidArgument,
        "wrench[3]",
    );
    expect_err(
        kin.static_torque(torque(vec![], pb::GravityMode::Off, vec![0.0, 0.0, -1.0]))
            .await,
        Code::InvalidArgument,
        "gravity",
    );
    expect_err(
        kin.static_torque(pb::StaticTorqueRequest {
            gravity: Some(pb::Gravity {
                mode: 42,
                vector: vec![],
            }),
            ..torque(vec![], pb::GravityMode::On, vec![])
        })
        .await,
        Code::InvalidArgument,
        "gravity.mode",
    );

    // Compute with no part.
    expect_err(
        kin.compute(pb::ComputeRequest {
            robot: "planar_2r".into(),
            q: vec![0.1, 0.2],
            ..Default::default()
        })
        .await,
        Code::InvalidArgument,
        "at least one",
    );
    srv.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn batch_over_the_limit_is_out_of_range() {
    let srv = Server::start(
        Limits {
            max_batch: 10,
            ..Limits::default()
        },
        GrpcOptions::default(),
    )
    .await;
    let mut kin = srv.kin().await;
    let ok = kin
        .forward_kinematics(pb::ForwardKinematicsRequest {
            robot: "planar_2r".into(),
            q: vec![0.1; 20],
            batch_size: 10,
            frames: vec![],
            ..Default::default()
        })
        .await
        .expect("10 is within the limit")
        .into_inner();
    assert_eq!(ok.batch_size, 10);
    expect_err(
        kin.forward_kinematics(pb::ForwardKinematicsRequest {
            robot: "planar_2r".into(),
            q: vec![0.1; 22],
            batch_size: 11,
            frames: vec![],
            ..Default::default()
        })
        .await,
        Code::OutOfRange,
        "11 > 10",
    );
    srv.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn messages_over_the_size_limit_are_refused() {
    let srv = Server::start(
        Limits::default(),
        GrpcOptions {
            max_message_bytes: 1024,
            ..GrpcOptions::default()
        },
    )
    .await;
    let mut kin = srv.kin().await;
    expect_err(
        kin.forward_kinematics(pb::ForwardKinematicsRequest {
            robot: "planar_2r".into(),
            q: vec![0.1; 400],
            batch_size: 200,
            frames: vec![],
            ..Default::default()
        })
        .await,
        Code::OutOfRange,
        "",
    );
    srv.stop().await;
}

/// Heavy work per configuration in a small request: joint velocities of the 32-DOF
/// chain for a task stacking all its 39 moving frames (234 x 32 SVD each).
fn heavy_velocity(frames: &[String], batch: usize) -> pb::InverseVelocityRequest {
    pb::InverseVelocityRequest {
        robot: "long_chain_32".into(),
        q: (0..batch * 32).map(|i| (i % 13) as f64 * 0.05).collect(),
        batch_size: batch as u32,
        frames: frames.to_vec(),
        twist: vec![0.01; 6 * frames.len()],
        ..Default::default()
    }
}

/// The moving frames of the 32-DOF chain (every frame but the base).
async fn chain_frames(srv: &Server) -> Vec<String> {
    let chain = srv
        .robots()
        .await
        .get(pb::GetRequest {
            robot: "long_chain_32".into(),
        })
        .await
        .expect("get")
        .into_inner()
        .robot
        .expect("d");
    chain.frames[1..].to_vec()
}

/// Seconds per configuration of [`heavy_velocity`], measured on a small batch (two
/// configurations: fewer than the engine's check interval, so that a server with a
/// short request timeout still answers it on a slow machine).
async fn heavy_seconds_per_config(kin: &mut KinematicsClient<Channel>, frames: &[String]) -> f64 {
    let t = Instant::now();
    kin.inverse_velocity(heavy_velocity(frames, 2))
        .await
        .expect("calibration");
    t.elapsed().as_secs_f64() / 2.0
}

/// A deadline that passes while the server computes: the server answers
/// DEADLINE_EXCEEDED itself, a little before the deadline. The request is small (so
/// the client's own timer, which started before sending, does not fire first) and
/// the batch is sized from a measured run so that it takes several times the
/// timeout, in debug and in release builds.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn deadline_while_computing_is_deadline_exceeded() {
    let srv = Server::default().await;
    let mut kin = srv.kin().await;
    let frames = chain_frames(&srv).await;
    let per_config = heavy_seconds_per_config(&mut kin, &frames).await;
    let timeout = Duration::from_millis(400);
    // About 6 timeouts of work over the 2 CPU workers, at least 3 chunks.
    let batch = ((12.0 * timeout.as_secs_f64() / per_config) as usize).clamp(130, 20_000);
    let mut req = Request::new(heavy_velocity(&frames, batch));
    req.set_timeout(timeout);
    let t = Instant::now();
    let s = expect_err(
        kin.inverse_velocity(req).await,
        Code::DeadlineExceeded,
        &format!("of {batch} configurations"),
    );
    // Answered around the deadline, well before the ~6 timeouts the whole batch takes
    // (the margin is for a loaded machine running the other tests).
    assert!(t.elapsed() < 3 * timeout, "{:?} {s:?}", t.elapsed());
    // The CPU work stops at its next check and releases its permit.
    let t = Instant::now();
    while srv.service.in_flight() > 0 {
        assert!(t.elapsed() < Duration::from_secs(60), "work still running");
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    srv.stop().await;
}

/// The server's own request timeout (Limits::request_timeout) inside the batch
/// loop: DEADLINE_EXCEEDED with the number of configurations done.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn server_request_timeout_is_deadline_exceeded() {
    let srv = Server::start(
        Limits {
            request_timeout: Duration::from_millis(200),
            ..Limits::default()
        },
        GrpcOptions::default(),
    )
    .await;
    let mut kin = srv.kin().await;
    let frames = chain_frames(&srv).await;
    let per_config = heavy_seconds_per_config(&mut kin, &frames).await;
    let batch = ((12.0 * 0.2 / per_config) as usize).clamp(130, 20_000);
    expect_err(
        kin.inverse_velocity(heavy_velocity(&frames, batch)).await,
        Code::DeadlineExceeded,
        &format!("of {batch} configurations"),
    );
    srv.stop().await;
}

/// A huge request (100 000 panda configurations, 6.4 MB) with a 1 ms deadline: the
/// deadline passes while the request is still being sent, so tonic's own timer ends
/// the call with CANCELLED ("Timeout expired") before any kinserve code runs. This
/// is tonic's behaviour for a client-side timeout, documented in the proto.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn tiny_deadline_on_a_huge_batch_is_cancelled_by_tonic() {
    let srv = Server::default().await;
    let mut kin = srv.kin().await;
    let batch = 100_000;
    let mut req = Request::new(pb::ComputeRequest {
        robot: "panda".into(),
        q: (0..batch).flat_map(|b| panda_q(b % 7)).collect(),
        batch_size: batch as u32,
        fk: Some(pb::FkOptions::default()),
        jacobian: Some(pb::JacobianOptions {
            frame: "panda_link8".into(),
            ..Default::default()
        }),
        ..Default::default()
    });
    req.set_timeout(Duration::from_millis(1));
    expect_err(kin.compute(req).await, Code::Cancelled, "Timeout expired");
    srv.stop().await;
}

/// One gRPC call as plain HTTP/2 on `channel` by [`grpc_raw::call_unary`] (an error
/// unless the answer is HTTP 200 with `grpc-status: 0`): its DATA frames as they
/// arrived.
async fn raw_call(
    channel: &mut Channel,
    path: &'static str,
    msg: &impl Message,
) -> Vec<bytes::Bytes> {
    let framed = grpc_bulk::frame_message(msg).expect("small");
    grpc_raw::call_unary(channel, path, &framed)
        .await
        .expect("an OK answer")
}

/// Small answers (256 bytes to 2 KB) come in DATA frames below h2's copy threshold,
/// both from the bulk path (FK) and from tonic's (singularity), with the same bytes;
/// large answers in whole frames.
#[tokio::test]
async fn small_answers_arrive_in_frames_below_the_copy_threshold() {
    let srv = Server::default().await;
    let mut channel = srv.channel().await;
    let mut kin = srv.kin().await;
    let q = vec![0.1, -0.4, 0.3, -1.9, 0.2, 1.6, 0.7, 0.01];
    let fk = pb::ForwardKinematicsRequest {
        robot: "panda".into(),
        q: q.clone(),
        ..Default::default()
    };
    let sing = pb::SingularityRequest {
        robot: "panda".into(),
        q: q.clone(),
        frame: "panda_hand_tcp".into(),
        ..Default::default()
    };
    let fk_frames = raw_call(
        &mut channel,
        "/kinserve.v1.Kinematics/ForwardKinematics",
        &fk,
    )
    .await;
    let sing_frames = raw_call(&mut channel, "/kinserve.v1.Kinematics/Singularity", &sing).await;
    let typed_fk = kin.forward_kinematics(fk).await.expect("fk").into_inner();
    let typed_sing = kin
        .singularity(sing)
        .await
        .expect("singularity")
        .into_inner();
    for (name, frames, typed) in [
        ("fk", &fk_frames, typed_fk.encode_to_vec()),
        ("singularity", &sing_frames, typed_sing.encode_to_vec()),
    ] {
        let joined = frames.concat();
        assert!(
            joined.len() > 256 && joined.len() <= 2040,
            "{name}: {} bytes",
            joined.len()
        );
        assert!(frames.len() >= 2, "{name}: {} frames", frames.len());
        assert!(
            frames.iter().all(|f| f.len() <= 255),
            "{name}: frames of {:?} bytes",
            frames.iter().map(|f| f.len()).collect::<Vec<_>>()
        );
        // A 5-byte prefix, then the message as the typed client decodes it (the
        // request ids differ: compare without the metadata).
        assert_eq!(joined[0], 0, "{name}: uncompressed");
        let len = u32::from_be_bytes(joined[1..5].try_into().expect("4 bytes")) as usize;
        assert_eq!(len, joined.len() - 5, "{name}");
        assert_eq!(
            &joined[5..],
            &typed[..],
            "{name}: other bytes than the typed call's"
        );
    }

    // 64 configurations of FK: a 24 KB answer, its poses left whole (h2 splits them
    // at the client's 16 KiB frame size).
    let big = pb::ForwardKinematicsRequest {
        robot: "panda".into(),
        q: q.repeat(64),
        batch_size: 64,
        ..Default::default()
    };
    let frames = raw_call(
        &mut channel,
        "/kinserve.v1.Kinematics/ForwardKinematics",
        &big,
    )
    .await;
    let sizes: Vec<usize> = frames.iter().map(|f| f.len()).collect();
    assert_eq!(
        sizes.iter().sum::<usize>() - sizes[0],
        64 * 3 * 16 * 8,
        "{sizes:?}"
    );
    assert!(sizes[1..].iter().all(|&n| n > 2040), "{sizes:?}");
    srv.stop().await;
}
