//! The in-process baseline: the service and batch engine in this process, called with
//! the same requests as the servers get (no network, no encoding).

use std::sync::Arc;

use kinserve::service::{
    CapacitySpec, ComputeRequest, ComputeResponse, FkSpec, FrameVelocitySpec, IkRequest,
    JacobianDerivativeSpec, JacobianSpec, JointLimitsSpec, Limits, Matrix, NullspaceObjective,
    PayloadSpec, PointSpec, PoseFormat, Service, SingularitySpec, TorqueSpec, VelocitySpec,
};

use crate::args::{Args, Extra, Op};
use crate::call::{Failure, check_typed};
use crate::workload::{Expect, Extras, RobotInfo, TWIST, Workload, qdot};

/// The service of `--transport inproc`, its robots loaded from `--robots-dir`.
pub(crate) fn service(args: &Args) -> Result<Arc<Service>, String> {
    let limits = Limits {
        // The baseline measures the engine, not admission control.
        max_in_flight: Limits::default()
            .max_in_flight
            .max(args.concurrency as usize),
        ..Limits::default()
    };
    let service = Service::new(limits, args.server_threads).map_err(|e| e.to_string())?;
    service
        .registry
        .load_dir(&args.robots_dir)
        .map_err(|e| format!("robots dir {}: {e}", args.robots_dir.display()))?;
    service.set_ready(true);
    Ok(Arc::new(service))
}

pub(crate) fn describe(service: &Service, robot: &str) -> Result<RobotInfo, String> {
    let e = service
        .registry
        .get(robot)
        .map_err(|e| format!("robot {robot}: {e}"))?;
    let m = &e.model;
    Ok(RobotInfo {
        dof: m.dof(),
        limits: m
            .actuated
            .iter()
            .map(|j| {
                (
                    j.lower.is_finite().then_some(j.lower),
                    j.upper.is_finite().then_some(j.upper),
                )
            })
            .collect(),
        tips: m.tip_names(),
    })
}

/// The requests of `w`, one per batch of configurations.
pub(crate) fn requests(w: &Workload, batches: &[Vec<f64>]) -> Result<Vec<ComputeRequest>, String> {
    batches
        .iter()
        .map(|q| {
            let q = Matrix::batch("q", q.clone(), w.batch).map_err(|e| e.to_string())?;
            let mut req = ComputeRequest {
                q: Some(q),
                ..Default::default()
            };
            let fk = || FkSpec {
                frames: w.fk_frames.clone(),
                format: match w.pose_format {
                    crate::args::PoseFormatArg::Matrix => PoseFormat::Matrix,
                    crate::args::PoseFormatArg::Xyzquat => PoseFormat::XyzQuat,
                },
                ..Default::default()
            };
            let jac = || JacobianSpec {
                frame: w.frame.clone(),
                ..Default::default()
            };
            let sing = || SingularitySpec {
                frame: w.frame.clone(),
                gradient: w.has(Extra::Gradient),
                ellipsoids: w.has(Extra::Ellipsoids),
                ..Default::default()
            };
            match w.op {
                Op::Fk | Op::Health => req.fk = Some(fk()),
                Op::Jacobian => req.jacobian = Some(jac()),
                Op::InverseVelocity => req.inverse_velocity = Some(velocity(w)),
                Op::Singularity => req.singularity = Some(sing()),
                Op::StaticTorque => req.static_torque = Some(torque(w)),
                Op::FrameVelocity => req.frame_velocity = Some(frame_velocity(w)),
                Op::JacobianDerivative => req.jacobian_derivative = Some(jacobian_derivative(w)),
                // Built by `ik_requests`.
                Op::Ik => {}
                Op::Compute => {
                    req.fk = Some(fk());
                    req.jacobian = Some(jac());
                    req.singularity = Some(sing());
                    req.static_torque = Some(torque(w));
                }
            }
            Ok(req)
        })
        .collect()
}

/// The IK requests of `w`, one per batch of B targets (B×16, rows first).
pub(crate) fn ik_requests(w: &Workload, targets: &[Vec<f64>]) -> Result<Vec<IkRequest>, String> {
    targets
        .iter()
        .map(|t| {
            Ok(IkRequest {
                targets: Matrix::batch("targets", t.clone(), w.batch).map_err(|e| e.to_string())?,
                format: PoseFormat::Matrix,
                frames: w.frame.clone().into_iter().collect(),
                rows: Default::default(),
                position_tolerance: None,
                orientation_tolerance: None,
                seeds: None,
                seed_joint_names: None,
                seed_fill_from: None,
                group: None,
                max_iterations: None,
                max_attempts: None,
                rng_seed: None,
                solutions: None,
                select: Default::default(),
                trajectory: false,
                max_step: None,
                free_base: false,
            })
        })
        .collect()
}

/// Solves `req` and checks the answer.
pub(crate) async fn call_ik(
    service: &Service,
    robot: &str,
    req: &IkRequest,
    ex: &Expect,
) -> Result<(), Failure> {
    let r = service
        .inverse_kinematics(robot, req.clone(), None)
        .await
        .map_err(|e| Failure::new(format!("inproc {}", error_label(&e)), e.to_string()))?;
    let batch = u32::try_from(r.targets.len()).unwrap_or(u32::MAX);
    let values = r.targets.iter().map(|t| t.solutions[0].q.len()).sum();
    check_typed(batch, values, ex)
}

/// The poses (B×16, rows first) of `frame` at the B configurations `q`: the targets
/// of `--op ik`.
pub(crate) async fn fk_poses(
    service: &Service,
    robot: &str,
    q: &[f64],
    batch: usize,
    frame: &str,
) -> Result<Vec<f64>, String> {
    let req = ComputeRequest {
        q: Some(Matrix::batch("q", q.to_vec(), batch).map_err(|e| e.to_string())?),
        fk: Some(FkSpec {
            frames: Some(vec![frame.to_string()]),
            format: PoseFormat::Matrix,
            ..Default::default()
        }),
        ..Default::default()
    };
    let r = service
        .compute(robot, req, None)
        .await
        .map_err(|e| format!("the targets' FK: {e}"))?;
    Ok(r.fk.map(|f| f.poses).unwrap_or_default())
}

fn velocity(w: &Workload) -> VelocitySpec {
    VelocitySpec {
        frames: w.frame.clone().into_iter().collect(),
        // Every row, in the base frame's axes: the service's defaults.
        rows: Default::default(),
        reference: Default::default(),
        twist: Matrix::vector(TWIST.to_vec()),
        damping: None,
        rank_tolerance: None,
        nullspace: None,
        joint_weights: w.has(Extra::Weights).then(|| Extras::joint_weights(w.dof)),
        task_weights: w.has(Extra::Weights).then(|| Extras::TASK_WEIGHTS.to_vec()),
        adaptive_damping: w
            .has(Extra::AdaptiveDamping)
            .then_some(Extras::ADAPTIVE_DAMPING),
        velocity_limits: w
            .has(Extra::VelocityLimits)
            .then_some(JointLimitsSpec::Model),
        nullspace_objective: if w.has(Extra::Manipulability) {
            Some(NullspaceObjective::Manipulability)
        } else if w.has(Extra::JointLimits) {
            Some(NullspaceObjective::JointLimits)
        } else {
            None
        },
        nullspace_gain: None,
        group: None,
    }
}

/// The static-torque part with the `--with` options (at the workload's frame).
fn torque(w: &Workload) -> TorqueSpec {
    let (mass, com) = Extras::PAYLOAD;
    let at_frame = w.has(Extra::Payload) || w.has(Extra::Capacity);
    TorqueSpec {
        frame: w.frame.clone().filter(|_| at_frame),
        payload: w.has(Extra::Payload).then(|| PayloadSpec {
            mass,
            at: PointSpec {
                frame: None,
                com: Some(com.to_vec()),
            },
        }),
        effort_limits: w.has(Extra::EffortLimits).then_some(JointLimitsSpec::Model),
        payload_capacity: w.has(Extra::Capacity).then(CapacitySpec::default),
        ..Default::default()
    }
}

/// Frame twists of the FK frames (every tip by default) at the broadcast q̇.
fn frame_velocity(w: &Workload) -> FrameVelocitySpec {
    FrameVelocitySpec {
        frames: w.fk_frames.clone(),
        reference: Default::default(),
        qdot: Matrix::vector(qdot(w.dof)),
    }
}

/// J̇ and the drift of the frame (all six rows, its origin, base axes) at the
/// broadcast q̇.
fn jacobian_derivative(w: &Workload) -> JacobianDerivativeSpec {
    JacobianDerivativeSpec {
        frame: w.frame.clone(),
        reference: Default::default(),
        rows: Default::default(),
        point: None,
        qdot: Matrix::vector(qdot(w.dof)),
    }
}

/// Number of result values of every part of an answer.
fn values(r: &ComputeResponse) -> usize {
    r.fk.as_ref().map_or(0, |f| f.poses.len())
        + r.jacobian.as_ref().map_or(0, |j| j.jacobians.len())
        + r.inverse_velocity.as_ref().map_or(0, |v| v.qdot.len())
        + r.singularity
            .as_ref()
            .map_or(0, |s| s.singular_values.len())
        + r.static_torque.as_ref().map_or(0, |t| t.torque.len())
        + r.frame_velocity.as_ref().map_or(0, |f| f.twists.len())
        + r.jacobian_derivative
            .as_ref()
            .map_or(0, |d| d.jacobian_derivatives.len() + d.drift.len())
}

/// The error's variant name (`Error::NotFound { .. }` → `NotFound`).
fn error_label(e: &kinserve::Error) -> String {
    let s = format!("{e:?}");
    s.split([' ', '{', '('])
        .next()
        .unwrap_or("error")
        .to_string()
}

/// Computes `req` and checks the answer.
pub(crate) async fn call(
    service: &Service,
    robot: &str,
    req: &ComputeRequest,
    ex: &Expect,
) -> Result<(), Failure> {
    let r = service
        .compute(robot, req.clone(), None)
        .await
        .map_err(|e| Failure::new(format!("inproc {}", error_label(&e)), e.to_string()))?;
    let batch = u32::try_from(r.batch).unwrap_or(u32::MAX);
    check_typed(batch, values(&r), ex)
}

pub(crate) fn health(service: &Service) -> Result<(), Failure> {
    if service.is_ready() {
        Ok(())
    } else {
        Err(Failure::new("not serving", "the service is not ready"))
    }
}
