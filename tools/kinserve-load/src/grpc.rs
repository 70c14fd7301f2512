//! The gRPC client path: channels, the robot's description (`Robots.Get`), the
//! requests built once, and the calls with their answers checked. FK and the health
//! check go as plain HTTP/2 ([`crate::h2_unary`]) with their answers counted in place
//! ([`crate::proto_count`]); the other methods through tonic's generated client.

use std::net::SocketAddr;
use std::time::Duration;

use bytes::Bytes;
use kinserve::api::grpc::pb;
use kinserve::api::grpc::pb::kinematics_client::KinematicsClient;
use kinserve::api::grpc::pb::robots_client::RobotsClient;
use kinserve::api::grpc_bulk;
use prost::Message;
use tonic::transport::{Channel, Endpoint};
use tonic_health::pb::health_check_response::ServingStatus;

use crate::args::{Extra, Op};
use crate::call::{Failure, check_typed};
use crate::h2_unary;
use crate::proto_count::{compute_values, fk_answer_counts};
use crate::workload::{Expect, Extras, RobotInfo, TWIST, Workload, qdot};

/// Largest gRPC message the client encodes or decodes.
const MAX_GRPC_MESSAGE: usize = 1 << 30;
/// HTTP/2 receive windows of the load tool's gRPC channels (bytes).
const GRPC_STREAM_WINDOW: u32 = 8 << 20;
const GRPC_CONNECTION_WINDOW: u32 = 32 << 20;
/// Largest HTTP/2 frame the load tool accepts (bytes).
const GRPC_MAX_FRAME: u32 = 1 << 20;

/// The gRPC clients of one task (over a shared or an own channel).
#[derive(Clone)]
pub(crate) struct GrpcConn {
    kin: KinematicsClient<Channel>,
    /// The same channel, for the FK calls of [`fk`].
    channel: Channel,
}

impl GrpcConn {
    pub(crate) fn new(channel: Channel) -> Self {
        Self {
            kin: KinematicsClient::new(channel.clone())
                .max_decoding_message_size(MAX_GRPC_MESSAGE)
                .max_encoding_message_size(MAX_GRPC_MESSAGE),
            channel,
        }
    }
}

/// One request, built once (cloned per call, except FK's, which is shared).
pub(crate) enum GrpcCall {
    /// A `ForwardKinematicsRequest`, encoded once with its gRPC prefix (see [`fk`]).
    Fk(Bytes),
    Jacobian(pb::JacobianRequest),
    Velocity(pb::InverseVelocityRequest),
    Singularity(pb::SingularityRequest),
    Torque(pb::StaticTorqueRequest),
    FrameVelocity(pb::FrameVelocityRequest),
    JacobianDerivative(pb::JacobianDerivativeRequest),
    Compute(Box<pb::ComputeRequest>),
    /// An `InverseKinematicsRequest` (its `targets`: B 4×4 poses, rows first).
    Ik(pb::InverseKinematicsRequest),
}

pub(crate) fn failure(s: &tonic::Status) -> Failure {
    // A broken or refused connection (or a draining server): back off a little.
    let transport = s.code() == tonic::Code::Unavailable
        || (s.code() == tonic::Code::Unknown && s.message().contains("transport"));
    Failure {
        key: format!("grpc {:?}", s.code()),
        message: s.message().chars().take(300).collect(),
        transport,
    }
}

pub(crate) async fn channel(addr: SocketAddr, timeout: Duration) -> Result<Channel, String> {
    Endpoint::from_shared(format!("http://{addr}"))
        .map_err(|e| format!("gRPC endpoint {addr}: {e}"))?
        .tcp_nodelay(true)
        // HTTP/2's default 64 KiB window would make every large answer wait for
        // WINDOW_UPDATEs; batched FK answers are hundreds of KiB.
        .initial_stream_window_size(Some(GRPC_STREAM_WINDOW))
        .initial_connection_window_size(Some(GRPC_CONNECTION_WINDOW))
        // Fewer, larger DATA frames for the large answers (the default is 16 KiB).
        .max_frame_size(GRPC_MAX_FRAME)
        .connect_timeout(timeout.min(Duration::from_secs(10)))
        .connect()
        .await
        .map_err(|e| format!("cannot connect to gRPC {addr}: {e}"))
}

pub(crate) async fn describe(ch: Channel, robot: &str) -> Result<RobotInfo, String> {
    let r = RobotsClient::new(ch)
        .max_decoding_message_size(MAX_GRPC_MESSAGE)
        .get(pb::GetRequest {
            robot: robot.into(),
        })
        .await
        .map_err(|s| format!("Robots.Get {robot}: {:?}: {}", s.code(), s.message()))?
        .into_inner()
        .robot
        .ok_or_else(|| format!("Robots.Get {robot}: no robot in the answer"))?;
    Ok(RobotInfo {
        dof: r.dof as usize,
        limits: r.joints.iter().map(|j| (j.lower, j.upper)).collect(),
        tips: r.tips,
    })
}

/// The requests of `w`, one per batch of configurations.
pub(crate) fn calls(w: &Workload, batches: &[Vec<f64>]) -> Result<Vec<GrpcCall>, String> {
    let batch_size =
        u32::try_from(w.batch).map_err(|_| format!("--batch {} is too large", w.batch))?;
    batches
        .iter()
        .map(|q| request(w, q.clone(), batch_size))
        .collect()
}

/// The request of `w` for the configurations `q`.
fn request(w: &Workload, q: Vec<f64>, batch_size: u32) -> Result<GrpcCall, String> {
    let robot = w.robot.clone();
    let frame = w.frame.clone().unwrap_or_default();
    let fk_frames = w.fk_frames.clone().unwrap_or_default();
    Ok(match w.op {
        Op::Fk | Op::Health => {
            let request = pb::ForwardKinematicsRequest {
                robot,
                q,
                batch_size,
                frames: fk_frames,
                pose_format: pose_format(w),
                ..Default::default()
            };
            GrpcCall::Fk(grpc_bulk::frame_message(&request).ok_or_else(|| {
                format!(
                    "a request of {} bytes is past gRPC's 4 GiB",
                    request.encoded_len()
                )
            })?)
        }
        Op::Jacobian => GrpcCall::Jacobian(pb::JacobianRequest {
            robot,
            q,
            batch_size,
            frame,
            ..Default::default()
        }),
        Op::InverseVelocity => {
            let v = velocity_options(w);
            GrpcCall::Velocity(pb::InverseVelocityRequest {
                robot,
                q,
                batch_size,
                frame,
                twist: TWIST.to_vec(),
                joint_weights: v.joint_weights,
                task_weights: v.task_weights,
                adaptive_damping: v.adaptive_damping,
                velocity_limits: v.velocity_limits,
                nullspace_objective: v.nullspace_objective,
                ..Default::default()
            })
        }
        Op::Singularity => {
            let s = singularity_options(w, frame);
            GrpcCall::Singularity(pb::SingularityRequest {
                robot,
                q,
                batch_size,
                frame: s.frame,
                gradient: s.gradient,
                ellipsoids: s.ellipsoids,
                ..Default::default()
            })
        }
        Op::StaticTorque => {
            let t = torque_options(w);
            GrpcCall::Torque(pb::StaticTorqueRequest {
                robot,
                q,
                batch_size,
                frame: t.frame,
                payload: t.payload,
                effort_limits: t.effort_limits,
                payload_capacity: t.payload_capacity,
                ..Default::default()
            })
        }
        // q̇: one n-vector for every configuration (qdot_rows 0).
        Op::FrameVelocity => GrpcCall::FrameVelocity(pb::FrameVelocityRequest {
            robot,
            q,
            batch_size,
            frames: fk_frames,
            qdot: qdot(w.dof),
            qdot_rows: 0,
            ..Default::default()
        }),
        Op::JacobianDerivative => GrpcCall::JacobianDerivative(pb::JacobianDerivativeRequest {
            robot,
            q,
            batch_size,
            frame,
            qdot: qdot(w.dof),
            qdot_rows: 0,
            ..Default::default()
        }),
        Op::Ik => GrpcCall::Ik(pb::InverseKinematicsRequest {
            robot,
            targets: q,
            batch_size,
            frame,
            ..Default::default()
        }),
        Op::Compute => GrpcCall::Compute(Box::new(pb::ComputeRequest {
            robot,
            q,
            batch_size,
            fk: Some(pb::FkOptions {
                frames: fk_frames,
                pose_format: pose_format(w),
                ..Default::default()
            }),
            jacobian: Some(pb::JacobianOptions {
                frame: frame.clone(),
                ..Default::default()
            }),
            inverse_velocity: None,
            singularity: Some(singularity_options(w, frame)),
            static_torque: Some(torque_options(w)),
            ..Default::default()
        })),
    })
}

/// The proto pose format of `--pose-format`.
fn pose_format(w: &Workload) -> i32 {
    match w.pose_format {
        crate::args::PoseFormatArg::Matrix => 0,
        crate::args::PoseFormatArg::Xyzquat => pb::PoseFormat::XyzQuat as i32,
    }
}

/// The `--with` options of the inverse-velocity part (the values of [`Extras`]).
fn velocity_options(w: &Workload) -> pb::InverseVelocityOptions {
    let (threshold, max) = Extras::ADAPTIVE_DAMPING;
    let weights = w.has(Extra::Weights);
    let objective = if w.has(Extra::Manipulability) {
        pb::NullspaceObjective::Manipulability as i32
    } else if w.has(Extra::JointLimits) {
        pb::NullspaceObjective::JointLimits as i32
    } else {
        0
    };
    pb::InverseVelocityOptions {
        joint_weights: if weights {
            Extras::joint_weights(w.dof)
        } else {
            Vec::new()
        },
        task_weights: if weights {
            Extras::TASK_WEIGHTS.to_vec()
        } else {
            Vec::new()
        },
        adaptive_damping: w
            .has(Extra::AdaptiveDamping)
            .then_some(pb::AdaptiveDamping { threshold, max }),
        velocity_limits: w.has(Extra::VelocityLimits).then(|| pb::VelocityLimits {
            model: true,
            ..Default::default()
        }),
        nullspace_objective: objective,
        ..Default::default()
    }
}

/// The singularity part at `frame` with its `--with` options.
fn singularity_options(w: &Workload, frame: String) -> pb::SingularityOptions {
    pb::SingularityOptions {
        frame,
        gradient: w.has(Extra::Gradient),
        ellipsoids: w.has(Extra::Ellipsoids),
        ..Default::default()
    }
}

/// The static-torque part with its `--with` options (at the workload's frame).
fn torque_options(w: &Workload) -> pb::StaticTorqueOptions {
    let (mass, com) = Extras::PAYLOAD;
    let at_frame = w.has(Extra::Payload) || w.has(Extra::Capacity);
    pb::StaticTorqueOptions {
        frame: if at_frame {
            w.frame.clone().unwrap_or_default()
        } else {
            String::new()
        },
        payload: w.has(Extra::Payload).then(|| pb::Payload {
            mass,
            com: com.to_vec(),
            ..Default::default()
        }),
        effort_limits: w.has(Extra::EffortLimits).then(|| pb::EffortLimits {
            model: true,
            ..Default::default()
        }),
        payload_capacity: w
            .has(Extra::Capacity)
            .then(pb::PayloadCapacityOptions::default),
        ..Default::default()
    }
}

/// Sends `c` and checks the answer.
pub(crate) async fn call(g: &mut GrpcConn, c: &GrpcCall, ex: &Expect) -> Result<(), Failure> {
    let (batch, got) = send(g, c).await.map_err(|s| failure(&s))?;
    check_typed(batch, got, ex)
}

/// The health check; an error unless SERVING.
pub(crate) async fn health(g: &mut GrpcConn) -> Result<(), Failure> {
    if health_check(&mut g.channel)
        .await
        .map_err(|s| failure(&s))?
    {
        Ok(())
    } else {
        Err(Failure::new("not serving", "health status not SERVING"))
    }
}

/// Batch size and number of result values of the answer to `call`.
async fn send(conn: &mut GrpcConn, call: &GrpcCall) -> Result<(u32, usize), tonic::Status> {
    let len = |v: &Option<Vec<f64>>| v.as_ref().map_or(0, Vec::len);
    let kin = &mut conn.kin;
    Ok(match call {
        GrpcCall::Fk(framed) => fk(&mut conn.channel, framed).await?,
        GrpcCall::Jacobian(m) => {
            let r = kin.jacobian(m.clone()).await?.into_inner();
            (r.batch_size, len(&r.jacobian.map(|j| j.jacobians)))
        }
        GrpcCall::Velocity(m) => {
            let r = kin.inverse_velocity(m.clone()).await?.into_inner();
            (r.batch_size, len(&r.inverse_velocity.map(|v| v.qdot)))
        }
        GrpcCall::Singularity(m) => {
            let r = kin.singularity(m.clone()).await?.into_inner();
            (r.batch_size, len(&r.singularity.map(|s| s.singular_values)))
        }
        GrpcCall::Torque(m) => {
            let r = kin.static_torque(m.clone()).await?.into_inner();
            (r.batch_size, len(&r.static_torque.map(|t| t.torque)))
        }
        GrpcCall::FrameVelocity(m) => {
            let r = kin.frame_velocity(m.clone()).await?.into_inner();
            (r.batch_size, len(&r.frame_velocity.map(|f| f.twists)))
        }
        GrpcCall::JacobianDerivative(m) => {
            let r = kin.jacobian_derivative(m.clone()).await?.into_inner();
            let values = r
                .jacobian_derivative
                .map_or(0, |d| d.jacobian_derivatives.len() + d.drift.len());
            (r.batch_size, values)
        }
        GrpcCall::Compute(m) => {
            let r = kin.compute(m.as_ref().clone()).await?.into_inner();
            (r.batch_size, compute_values(&r))
        }
        GrpcCall::Ik(m) => {
            let r = kin.inverse_kinematics(m.clone()).await?.into_inner();
            (r.batch_size, r.targets.iter().map(|t| t.q.len()).sum())
        }
    })
}

/// The poses (B×16, rows first) of `frame` at the B configurations `q`, by the
/// server's FK: the targets of `--op ik`.
pub(crate) async fn fk_poses(
    g: &mut GrpcConn,
    robot: &str,
    q: Vec<f64>,
    batch: u32,
    frame: &str,
) -> Result<Vec<f64>, String> {
    let r = g
        .kin
        .forward_kinematics(pb::ForwardKinematicsRequest {
            robot: robot.into(),
            q,
            batch_size: batch,
            frames: vec![frame.into()],
            ..Default::default()
        })
        .await
        .map_err(|s| format!("the targets' FK: {:?}: {}", s.code(), s.message()))?
        .into_inner();
    Ok(r.fk.map(|f| f.poses).unwrap_or_default())
}

/// One `Kinematics.ForwardKinematics` call as plain HTTP/2 on the channel (see
/// [`h2_unary::call_unary`]), its answer checked in place by [`fk_answer_counts`] —
/// the same check as every other answer (its batch size and number of values)
/// without tonic's copy of the message into one buffer and prost's decode, which cost
/// the client ~25 % of its CPU at 1000 configurations (the client shares the cores
/// with the server it measures).
async fn fk(channel: &mut Channel, framed: &Bytes) -> Result<(u32, usize), tonic::Status> {
    let mut data =
        h2_unary::call_unary(channel, "/kinserve.v1.Kinematics/ForwardKinematics", framed).await?;
    fk_answer_counts(&mut data).map_err(tonic::Status::data_loss)
}

/// The empty handler, `grpc.health.v1.Health/Check` for the whole server, by the same
/// client path as [`fk`] (so that the 1-configuration comparison is between the
/// handlers): true when SERVING.
async fn health_check(channel: &mut Channel) -> Result<bool, tonic::Status> {
    // An empty HealthCheckRequest (service "") with its prefix.
    let framed = Bytes::from_static(&[0, 0, 0, 0, 0]);
    let mut data = h2_unary::call_unary(channel, "/grpc.health.v1.Health/Check", &framed).await?;
    h2_unary::open_answer(&mut data).map_err(tonic::Status::data_loss)?;
    let r = tonic_health::pb::HealthCheckResponse::decode(&mut data)
        .map_err(|e| tonic::Status::data_loss(e.to_string()))?;
    Ok(r.status == ServingStatus::Serving as i32)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn workload(op: Op) -> Workload {
        Workload {
            op,
            robot: "panda".into(),
            batch: 2,
            dof: 1,
            fk_frames: Some(vec!["hand".into()]),
            fk_count: 1,
            frame: Some("hand".into()),
            with: Vec::new(),
            pose_format: crate::args::PoseFormatArg::Matrix,
        }
    }

    #[test]
    fn requests_carry_the_workload() {
        let batches = vec![vec![0.5, -0.5], vec![1.0, 2.0]];
        let calls = calls(&workload(Op::Fk), &batches).expect("built");
        assert_eq!(calls.len(), 2);
        let GrpcCall::Fk(framed) = &calls[1] else {
            panic!("an FK call");
        };
        let mut rest = framed.clone();
        assert_eq!(h2_unary::open_answer(&mut rest), Ok(()));
        let m = pb::ForwardKinematicsRequest::decode(rest).expect("decodes");
        assert_eq!(
            m,
            pb::ForwardKinematicsRequest {
                robot: "panda".into(),
                q: vec![1.0, 2.0],
                batch_size: 2,
                frames: vec!["hand".into()],
                ..Default::default()
            }
        );
        let calls = calls_of(Op::InverseVelocity, &batches);
        let GrpcCall::Velocity(m) = &calls[0] else {
            panic!("a velocity call");
        };
        assert_eq!((m.frame.as_str(), m.twist.as_slice()), ("hand", &TWIST[..]));
        let calls = calls_of(Op::FrameVelocity, &batches);
        let GrpcCall::FrameVelocity(m) = &calls[1] else {
            panic!("a frame-velocity call");
        };
        assert_eq!(
            (m.q.as_slice(), m.batch_size, m.frames.as_slice()),
            (&[1.0, 2.0][..], 2, &["hand".to_string()][..])
        );
        assert_eq!((m.qdot.as_slice(), m.qdot_rows), (&qdot(1)[..], 0));
        let calls = calls_of(Op::JacobianDerivative, &batches);
        let GrpcCall::JacobianDerivative(m) = &calls[0] else {
            panic!("a Jacobian-derivative call");
        };
        assert_eq!(
            (m.frame.as_str(), m.qdot.as_slice()),
            ("hand", &qdot(1)[..])
        );
        assert_eq!((m.qdot_rows, m.rows.len(), m.point.len()), (0, 0, 0));
        let calls = calls_of(Op::Compute, &batches);
        let GrpcCall::Compute(m) = &calls[0] else {
            panic!("a compute call");
        };
        assert!(m.fk.is_some() && m.jacobian.is_some() && m.singularity.is_some());
        assert!(m.static_torque.is_some() && m.inverse_velocity.is_none());
        assert!(m.frame_velocity.is_none() && m.jacobian_derivative.is_none());
    }

    fn calls_of(op: Op, batches: &[Vec<f64>]) -> Vec<GrpcCall> {
        calls(&workload(op), batches).expect("built")
    }

    #[test]
    fn ik_requests_carry_the_targets_and_the_frame() {
        let targets: Vec<f64> = (0..32).map(f64::from).collect();
        let calls = calls_of(Op::Ik, std::slice::from_ref(&targets));
        let GrpcCall::Ik(m) = &calls[0] else {
            panic!("an IK call");
        };
        assert_eq!(
            (m.targets.as_slice(), m.batch_size, m.frame.as_str()),
            (&targets[..], 2, "hand")
        );
    }

    #[test]
    fn failures_are_grouped_by_code() {
        let f = failure(&tonic::Status::resource_exhausted("busy"));
        assert_eq!(f.key, "grpc ResourceExhausted");
        assert!(f.is_shed() && !f.transport);
        assert!(failure(&tonic::Status::unavailable("down")).transport);
        assert!(failure(&tonic::Status::unknown("transport error")).transport);
        let long = failure(&tonic::Status::internal("x".repeat(1000)));
        assert_eq!(long.message.len(), 300);
    }
}
