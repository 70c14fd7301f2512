//! The wire contract shared by every transport that speaks protobuf: the messages
//! generated from `proto/kinserve/v1/kinserve.proto` ([`pb`]), their codec
//! ([`codec`]), and every proto ↔ domain conversion. The gRPC services and the HTTP
//! transport's protobuf bodies (`application/x-protobuf`) both go through here, so
//! neither transport imports the other.

use std::time::Instant;

use crate::algo::jacobian::RowSet;
use crate::error::Error;
use crate::model::{JointType, ModelFormat};
use crate::registry::ModelEntry;
use crate::service::{
    Axes, CapacitySpec, ComputeRequest, ComputeResponse, FkSpec, FrameVelocitySpec, GravitySpec,
    IkRequest, IkResponse, JacobianDerivativeSpec, JacobianSpec, JointLimitsSpec, LimitsMode,
    Matrix, NullspaceObjective, Op, PayloadSpec, PointSpec, PoseFormat, Service, SingularitySpec,
    TorqueSpec, VelocitySpec, frames_from, rows_from,
};

pub mod codec;

/// Messages, clients and servers generated from `proto/kinserve/v1/kinserve.proto`.
#[allow(missing_docs, clippy::all, clippy::pedantic)]
pub mod pb {
    tonic::include_proto!("kinserve.v1");

    /// The encoded `FileDescriptorSet` of the kinserve protos (for reflection).
    pub const FILE_DESCRIPTOR_SET: &[u8] =
        tonic::include_file_descriptor_set!("kinserve_descriptor");
}

/// When a gRPC call's headers arrived (stamped by an interceptor, before the body is
/// decoded, at nearly the instant tonic starts its own `grpc-timeout` timer).
#[derive(Debug, Clone, Copy)]
pub struct Arrival(pub Instant);

/// The deadlines of a call with a `grpc-timeout`.
#[derive(Debug, Clone, Copy)]
pub struct Deadline {
    /// Given to [`Service::compute`]: the CPU pool stops between chunks past it.
    pub compute: Instant,
    /// The handler answers `DEADLINE_EXCEEDED` itself past this one, still before the
    /// client's deadline, when the CPU pool has not answered yet (it checks the
    /// deadline only between chunks of configurations, or has not started the work
    /// yet); the answer then says 0 configurations done (the count is unknown).
    pub answer: Instant,
}

/// Runs [`Service::compute`] under the call's deadline.
pub(crate) async fn compute(
    service: &Service,
    robot: &str,
    req: ComputeRequest,
    deadline: Option<Deadline>,
) -> Result<ComputeResponse, Error> {
    let robot = robot_key(robot)?;
    match deadline {
        None => service.compute(robot, req, None).await,
        Some(d) => {
            let total = req.q.as_ref().map_or(0, |q| q.rows);
            tokio::select! {
                biased;
                r = service.compute(robot, req, Some(d.compute)) => r,
                () = tokio::time::sleep_until(d.answer.into()) => {
                    Err(Error::DeadlineExceeded { done: 0, total })
                }
            }
        }
    }
}

/// A single-operation request message (`ForwardKinematicsRequest`, …): its
/// operation, the compute request it stands for, and its answer message.
pub trait SingleOp: Sized {
    /// The answer message.
    type Answer;
    /// The operation.
    const OP: Op;
    /// The robot and the compute request with the one part.
    fn into_request(self) -> Result<(String, ComputeRequest), Error>;
    /// The answer, from the compute answer.
    fn answer(out: pb::ComputeResponse) -> Self::Answer;
}

/// Declares [`SingleOp`] for a request message whose operation fields are those of
/// its part's options message (the proto repeats them at the top level).
macro_rules! single_op {
    ($req:ident => $resp:ident, $op:expr, $slot:ident: $opts:ident { $($field:ident),* $(,)? }) => {
        impl SingleOp for pb::$req {
            type Answer = pb::$resp;
            const OP: Op = $op;
            fn into_request(self) -> Result<(String, ComputeRequest), Error> {
                let parts = Parts {
                    $slot: Some(pb::$opts { $($field: self.$field),* }),
                    limits: self.limits,
                    joint_names: self.joint_names,
                    fill_from: self.fill_from,
                    ..Parts::default()
                };
                Ok((self.robot, compute_request(self.q, self.batch_size, parts)?))
            }
            fn answer(out: pb::ComputeResponse) -> pb::$resp {
                pb::$resp {
                    robot: out.robot,
                    robot_id: out.robot_id,
                    batch_size: out.batch_size,
                    batched: out.batched,
                    dof: out.dof,
                    $slot: out.$slot,
                    out_of_limits: out.out_of_limits,
                    out_of_limits_total: out.out_of_limits_total,
                }
            }
        }
    };
}

single_op!(ForwardKinematicsRequest => ForwardKinematicsResponse, Op::Fk,
    fk: FkOptions { frames, pose_format, relative_to });
single_op!(JacobianRequest => JacobianResponse, Op::Jacobian,
    jacobian: JacobianOptions { frame, reference, rows, point, reference_frame });
single_op!(InverseVelocityRequest => InverseVelocityResponse, Op::InverseVelocity,
inverse_velocity: InverseVelocityOptions {
    frame, frames, rows, reference, twist, twist_rows, damping, rank_tolerance, nullspace,
    nullspace_rows, joint_weights, task_weights, adaptive_damping, velocity_limits,
    nullspace_objective, nullspace_gain, reference_frame, group,
});
single_op!(SingularityRequest => SingularityResponse, Op::Singularity,
    singularity: SingularityOptions {
    frame, rows, reference, threshold, gradient, ellipsoids, reference_frame,
});
single_op!(StaticTorqueRequest => StaticTorqueResponse, Op::StaticTorque,
static_torque: StaticTorqueOptions {
    wrench, wrench_rows, frame, reference, gravity, payload, effort_limits, payload_capacity,
    reference_frame,
});
single_op!(FrameVelocityRequest => FrameVelocityResponse, Op::FrameVelocity,
    frame_velocity: FrameVelocityOptions { frames, reference, qdot, qdot_rows, reference_frame });
single_op!(JacobianDerivativeRequest => JacobianDerivativeResponse, Op::JacobianDerivative,
jacobian_derivative: JacobianDerivativeOptions {
    frame, reference, rows, point, qdot, qdot_rows, reference_frame,
});

/// A single-operation request on a decoded message: the gRPC method's semantics,
/// also behind the HTTP transport's protobuf bodies (`application/x-protobuf`).
pub async fn single_message<M: SingleOp>(
    service: &Service,
    m: M,
    deadline: Option<Deadline>,
) -> Result<M::Answer, Error> {
    let (robot, creq) = m.into_request()?;
    Ok(M::answer(compute_response(
        compute(service, &robot, creq, deadline).await?,
    )))
}

/// `Kinematics.Compute` on a decoded request (see [`single_message`]).
pub async fn compute_message(
    service: &Service,
    r: pb::ComputeRequest,
    deadline: Option<Deadline>,
) -> Result<pb::ComputeResponse, Error> {
    let parts = Parts {
        fk: r.fk,
        jacobian: r.jacobian,
        inverse_velocity: r.inverse_velocity,
        singularity: r.singularity,
        static_torque: r.static_torque,
        frame_velocity: r.frame_velocity,
        jacobian_derivative: r.jacobian_derivative,
        limits: r.limits,
        joint_names: r.joint_names,
        fill_from: r.fill_from,
    };
    let creq = compute_request(r.q, r.batch_size, parts)?;
    Ok(compute_response(
        compute(service, &r.robot, creq, deadline).await?,
    ))
}

/// `Kinematics.InverseKinematics` on a decoded request, under the call's deadline.
pub async fn inverse_kinematics_message(
    service: &Service,
    r: pb::InverseKinematicsRequest,
    deadline: Option<Deadline>,
) -> Result<pb::InverseKinematicsResponse, Error> {
    let robot = robot_key(&r.robot)?.to_string();
    let req = ik_request(r)?;
    let total = req.targets.rows;
    let resp = match deadline {
        None => service.inverse_kinematics(&robot, req, None).await?,
        Some(d) => tokio::select! {
            biased;
            r = service.inverse_kinematics(&robot, req, Some(d.compute)) => r?,
            () = tokio::time::sleep_until(d.answer.into()) => {
                return Err(Error::DeadlineExceeded { done: 0, total });
            }
        },
    };
    Ok(ik_response(resp))
}

/// The domain request of an `InverseKinematicsRequest`.
pub(crate) fn ik_request(r: pb::InverseKinematicsRequest) -> Result<IkRequest, Error> {
    use crate::algo::ik::Select;
    let format = pose_format("format", r.format)?;
    let select = match pb::IkSelect::try_from(r.select) {
        Ok(pb::IkSelect::Unspecified | pb::IkSelect::Seed) => Select::Seed,
        Ok(pb::IkSelect::Manipulability) => Select::Manipulability,
        Ok(pb::IkSelect::LimitMargin) => Select::LimitMargin,
        Err(_) => {
            return Err(Error::invalid(
                "select",
                format!(
                    "{} is not an IkSelect (IK_SELECT_SEED = 1, IK_SELECT_MANIPULABILITY = 2, \
                     IK_SELECT_LIMIT_MARGIN = 3)",
                    r.select
                ),
            ));
        }
    };
    Ok(IkRequest {
        targets: matrix("targets", "batch_size", r.targets, r.batch_size)?,
        format,
        frames: frames_from(non_empty(r.frame), non_empty_vec(r.frames))?,
        rows: rows(&r.rows)?,
        position_tolerance: r.position_tolerance,
        orientation_tolerance: r.orientation_tolerance,
        seeds: optional_matrix("seeds", "seeds_rows", r.seeds, r.seeds_rows)?,
        max_iterations: r.max_iterations,
        max_attempts: r.max_attempts,
        rng_seed: r.rng_seed,
        solutions: r.solutions,
        select,
        trajectory: r.trajectory,
        max_step: r.max_step,
        free_base: crate::service::parse_base(Some(&r.base))?,
        seed_joint_names: non_empty_vec(r.seed_joint_names),
        seed_fill_from: non_empty(r.seed_fill_from),
        group: non_empty(r.group),
    })
}

fn ik_solution(s: &crate::algo::ik::IkSolution) -> pb::IkSolution {
    pb::IkSolution {
        q: s.q.clone(),
        position_error: s.position_error,
        orientation_error: s.orientation_error,
    }
}

/// The message of an IK answer.
pub(crate) fn ik_response(r: IkResponse) -> pb::InverseKinematicsResponse {
    let k = r.solutions_per_target;
    pb::InverseKinematicsResponse {
        joint_names: r.joint_names.clone(),
        group: r.group.clone().unwrap_or_default(),
        batch_size: u32_of(r.targets.len()),
        batched: r.batched,
        dof: u32_of(r.dof),
        position_tolerance: r.position_tolerance,
        orientation_tolerance: r.orientation_tolerance,
        targets: r
            .targets
            .iter()
            .map(|o| {
                let best = &o.solutions[0];
                pb::IkTargetResult {
                    q: best.q.clone(),
                    converged: o.converged,
                    position_error: best.position_error,
                    orientation_error: best.orientation_error,
                    iterations: u32_of(o.iterations),
                    attempts: u32_of(o.attempts),
                    solutions: if k > 1 {
                        o.solutions.iter().map(ik_solution).collect()
                    } else {
                        Vec::new()
                    },
                }
            })
            .collect(),
        robot: r.robot,
        robot_id: r.robot_id,
        frames: r.frames,
        rows: r.rows,
    }
}

// ---------------------------------------------------------------- proto -> domain

pub(crate) fn robot_key(robot: &str) -> Result<&str, Error> {
    if robot.is_empty() {
        return Err(Error::invalid("robot", "give a robot name or id"));
    }
    Ok(robot)
}

/// A batch of rows from a packed array: `rows` = 0 means a single unbatched vector.
pub(crate) fn matrix(
    field: &str,
    rows_field: &str,
    data: Vec<f64>,
    rows: u32,
) -> Result<Matrix, Error> {
    if rows == 0 {
        return Ok(Matrix::vector(data));
    }
    let rows_n = rows as usize;
    if !data.len().is_multiple_of(rows_n) {
        return Err(Error::invalid(
            field,
            format!(
                "{} values do not split into {rows_field} = {rows} rows",
                data.len()
            ),
        ));
    }
    Matrix::batch(field, data, rows_n)
}

/// An optional batch: absent when empty and no row count is given.
pub(crate) fn optional_matrix(
    field: &str,
    rows_field: &str,
    data: Vec<f64>,
    rows: u32,
) -> Result<Option<Matrix>, Error> {
    if data.is_empty() && rows == 0 {
        return Ok(None);
    }
    matrix(field, rows_field, data, rows).map(Some)
}

/// The upload's `srdf_lenient`, which needs an SRDF.
pub(crate) fn srdf_lenient(lenient: bool, has_srdf: bool) -> Result<bool, Error> {
    if lenient && !has_srdf {
        return Err(Error::invalid(
            "srdf_lenient",
            "applies to an SRDF: give `srdf` too",
        ));
    }
    Ok(lenient)
}

pub(crate) fn non_empty(s: String) -> Option<String> {
    (!s.is_empty()).then_some(s)
}

pub(crate) fn non_empty_vec<T>(v: Vec<T>) -> Option<Vec<T>> {
    (!v.is_empty()).then_some(v)
}

/// The axes of a proto `Reference` and its message's `reference_frame` (`field` names
/// the enum in errors, `frame_field` the name).
pub(crate) fn reference(
    field: &str,
    v: i32,
    frame_field: &str,
    frame: String,
) -> Result<Axes, Error> {
    match (pb::Reference::try_from(v), frame.is_empty()) {
        (Ok(pb::Reference::Unspecified | pb::Reference::Named), false) => Ok(Axes::Named(frame)),
        (Ok(pb::Reference::Named), true) => Err(Error::invalid(
            frame_field,
            "REFERENCE_NAMED needs the frame whose axes to use",
        )),
        (Ok(pb::Reference::Unspecified | pb::Reference::Base), true) => Ok(Axes::Base),
        (Ok(pb::Reference::Frame), true) => Ok(Axes::Frame),
        (Ok(pb::Reference::Base | pb::Reference::Frame), false) => Err(Error::invalid(
            frame_field,
            format!("names the axes of `{frame}`: leave {field} unspecified or REFERENCE_NAMED"),
        )),
        (Err(_), _) => Err(Error::invalid(
            field,
            format!(
                "{v} is not a Reference (REFERENCE_BASE = 1, REFERENCE_FRAME = 2, \
                 REFERENCE_NAMED = 3)"
            ),
        )),
    }
}

/// Rows from a proto list (empty = all six).
fn rows(names: &[String]) -> Result<RowSet, Error> {
    rows_from((!names.is_empty()).then_some(names))
}

/// A proto `PoseFormat` (unspecified = matrix).
fn pose_format(field: &str, v: i32) -> Result<PoseFormat, Error> {
    match pb::PoseFormat::try_from(v) {
        Ok(pb::PoseFormat::Unspecified | pb::PoseFormat::Matrix) => Ok(PoseFormat::Matrix),
        Ok(pb::PoseFormat::XyzQuat) => Ok(PoseFormat::XyzQuat),
        Err(_) => Err(Error::invalid(
            field,
            format!("{v} is not a PoseFormat (POSE_FORMAT_MATRIX = 1, POSE_FORMAT_XYZ_QUAT = 2)"),
        )),
    }
}

/// The proto `PoseFormat` of a domain one.
fn pb_pose_format(f: PoseFormat) -> i32 {
    match f {
        PoseFormat::Matrix => pb::PoseFormat::Matrix as i32,
        PoseFormat::XyzQuat => pb::PoseFormat::XyzQuat as i32,
    }
}

pub(crate) fn fk_spec(o: pb::FkOptions) -> Result<FkSpec, Error> {
    Ok(FkSpec {
        frames: non_empty_vec(o.frames),
        format: pose_format("pose_format", o.pose_format)?,
        relative_to: non_empty(o.relative_to),
    })
}

pub(crate) fn jacobian_spec(o: pb::JacobianOptions) -> Result<JacobianSpec, Error> {
    Ok(JacobianSpec {
        frame: non_empty(o.frame),
        reference: reference(
            "reference",
            o.reference,
            "reference_frame",
            o.reference_frame,
        )?,
        rows: rows(&o.rows)?,
        point: non_empty_vec(o.point),
    })
}

pub(crate) fn velocity_spec(o: pb::InverseVelocityOptions) -> Result<VelocitySpec, Error> {
    Ok(VelocitySpec {
        frames: frames_from(non_empty(o.frame), non_empty_vec(o.frames))?,
        rows: rows(&o.rows)?,
        reference: reference(
            "reference",
            o.reference,
            "reference_frame",
            o.reference_frame,
        )?,
        twist: matrix("twist", "twist_rows", o.twist, o.twist_rows)?,
        damping: o.damping,
        rank_tolerance: o.rank_tolerance,
        nullspace: optional_matrix("nullspace", "nullspace_rows", o.nullspace, o.nullspace_rows)?,
        joint_weights: non_empty_vec(o.joint_weights),
        task_weights: non_empty_vec(o.task_weights),
        adaptive_damping: o.adaptive_damping.map(|a| (a.threshold, a.max)),
        nullspace_objective: match pb::NullspaceObjective::try_from(o.nullspace_objective) {
            Ok(pb::NullspaceObjective::Unspecified) => None,
            Ok(pb::NullspaceObjective::Manipulability) => Some(NullspaceObjective::Manipulability),
            Ok(pb::NullspaceObjective::JointLimits) => Some(NullspaceObjective::JointLimits),
            Err(_) => {
                return Err(Error::invalid(
                    "nullspace_objective",
                    format!(
                        "{} is not a NullspaceObjective (MANIPULABILITY = 1, JOINT_LIMITS = 2)",
                        o.nullspace_objective
                    ),
                ));
            }
        },
        nullspace_gain: o.nullspace_gain,
        group: non_empty(o.group),
        velocity_limits: match o.velocity_limits {
            None => None,
            Some(l) => Some(match (l.model, l.limits.is_empty()) {
                (true, true) => JointLimitsSpec::Model,
                (false, false) => JointLimitsSpec::Given(l.limits),
                (true, false) => {
                    return Err(Error::invalid(
                        "velocity_limits",
                        "give `model` or `limits`, not both",
                    ));
                }
                (false, true) => {
                    return Err(Error::invalid(
                        "velocity_limits",
                        "give `model = true` or the `limits`",
                    ));
                }
            }),
        },
    })
}

pub(crate) fn singularity_spec(o: pb::SingularityOptions) -> Result<SingularitySpec, Error> {
    Ok(SingularitySpec {
        frame: non_empty(o.frame),
        rows: rows(&o.rows)?,
        reference: reference(
            "reference",
            o.reference,
            "reference_frame",
            o.reference_frame,
        )?,
        threshold: o.threshold,
        gradient: o.gradient,
        ellipsoids: o.ellipsoids,
    })
}

pub(crate) fn gravity_spec(g: Option<pb::Gravity>) -> Result<GravitySpec, Error> {
    let Some(g) = g else {
        return Ok(GravitySpec::Auto);
    };
    let mode = pb::GravityMode::try_from(g.mode).map_err(|_| {
        Error::invalid(
            "gravity.mode",
            format!(
                "{} is not a GravityMode (AUTO = 1, OFF = 2, ON = 3)",
                g.mode
            ),
        )
    })?;
    if g.vector.is_empty() {
        return Ok(match mode {
            pb::GravityMode::Unspecified | pb::GravityMode::Auto => GravitySpec::Auto,
            pb::GravityMode::Off => GravitySpec::Off,
            pb::GravityMode::On => GravitySpec::On,
        });
    }
    match mode {
        pb::GravityMode::Unspecified | pb::GravityMode::On => {}
        pb::GravityMode::Auto | pb::GravityMode::Off => {
            return Err(Error::invalid(
                "gravity.vector",
                "a gravity vector includes gravity: leave mode unspecified or ON",
            ));
        }
    }
    match <[f64; 3]>::try_from(g.vector.as_slice()) {
        // Finiteness is checked by the service (`gravity[i]`).
        Ok(v) => Ok(GravitySpec::Vector(v)),
        Err(_) => Err(Error::SizeMismatch {
            field: "gravity.vector".into(),
            expected: 3,
            got: g.vector.len(),
        }),
    }
}

pub(crate) fn torque_spec(o: pb::StaticTorqueOptions) -> Result<TorqueSpec, Error> {
    Ok(TorqueSpec {
        wrench: optional_matrix("wrench", "wrench_rows", o.wrench, o.wrench_rows)?,
        frame: non_empty(o.frame),
        reference: reference(
            "reference",
            o.reference,
            "reference_frame",
            o.reference_frame,
        )?,
        gravity: gravity_spec(o.gravity)?,
        payload: o.payload.map(|p| PayloadSpec {
            mass: p.mass,
            at: PointSpec {
                frame: non_empty(p.frame),
                com: non_empty_vec(p.com),
            },
        }),
        effort_limits: match o.effort_limits {
            None => None,
            Some(l) => match (l.model, l.values.is_empty()) {
                (true, true) => Some(JointLimitsSpec::Model),
                (false, false) => Some(JointLimitsSpec::Given(l.values)),
                (false, true) => None,
                (true, false) => {
                    return Err(Error::invalid(
                        "effort_limits",
                        "give `model` or `values`, not both",
                    ));
                }
            },
        },
        payload_capacity: o
            .payload_capacity
            .map(|c| {
                Ok::<_, Error>(CapacitySpec {
                    at: PointSpec {
                        frame: non_empty(c.frame),
                        com: non_empty_vec(c.com),
                    },
                    load: non_empty_vec(c.load),
                    reference: reference(
                        "payload_capacity.reference",
                        c.reference,
                        "payload_capacity.reference_frame",
                        c.reference_frame,
                    )?,
                })
            })
            .transpose()?,
    })
}

pub(crate) fn frame_velocity_spec(o: pb::FrameVelocityOptions) -> Result<FrameVelocitySpec, Error> {
    Ok(FrameVelocitySpec {
        frames: non_empty_vec(o.frames),
        reference: reference(
            "reference",
            o.reference,
            "reference_frame",
            o.reference_frame,
        )?,
        qdot: matrix("qdot", "qdot_rows", o.qdot, o.qdot_rows)?,
    })
}

pub(crate) fn jacobian_derivative_spec(
    o: pb::JacobianDerivativeOptions,
) -> Result<JacobianDerivativeSpec, Error> {
    Ok(JacobianDerivativeSpec {
        frame: non_empty(o.frame),
        reference: reference(
            "reference",
            o.reference,
            "reference_frame",
            o.reference_frame,
        )?,
        rows: rows(&o.rows)?,
        point: non_empty_vec(o.point),
        qdot: matrix("qdot", "qdot_rows", o.qdot, o.qdot_rows)?,
    })
}

/// The parts of a compute request, as proto options.
#[derive(Default)]
pub(crate) struct Parts {
    pub(crate) fk: Option<pb::FkOptions>,
    pub(crate) jacobian: Option<pb::JacobianOptions>,
    pub(crate) inverse_velocity: Option<pb::InverseVelocityOptions>,
    pub(crate) singularity: Option<pb::SingularityOptions>,
    pub(crate) static_torque: Option<pb::StaticTorqueOptions>,
    pub(crate) frame_velocity: Option<pb::FrameVelocityOptions>,
    pub(crate) jacobian_derivative: Option<pb::JacobianDerivativeOptions>,
    /// The request's `LimitsMode` (0 = unspecified = warn).
    pub(crate) limits: i32,
    /// q's columns by joint (empty: q order) and the state for the others.
    pub(crate) joint_names: Vec<String>,
    pub(crate) fill_from: String,
}

/// A proto `LimitsMode`.
fn limits_mode(v: i32) -> Result<LimitsMode, Error> {
    match pb::LimitsMode::try_from(v) {
        Ok(pb::LimitsMode::Unspecified | pb::LimitsMode::Warn) => Ok(LimitsMode::Warn),
        Ok(pb::LimitsMode::Ignore) => Ok(LimitsMode::Ignore),
        Ok(pb::LimitsMode::Error) => Ok(LimitsMode::Error),
        Err(_) => Err(Error::invalid(
            "limits",
            format!(
                "{v} is not a LimitsMode (LIMITS_MODE_WARN = 1, LIMITS_MODE_IGNORE = 2, \
                 LIMITS_MODE_ERROR = 3)"
            ),
        )),
    }
}

/// The proto form of the joint values outside their limits.
fn limit_violations(v: Vec<crate::service::LimitViolation>) -> Vec<pb::LimitViolation> {
    v.into_iter()
        .map(|v| pb::LimitViolation {
            configuration: u32_of(v.configuration),
            joint: v.joint,
            value: v.value,
            lower: v.lower,
            upper: v.upper,
        })
        .collect()
}

pub(crate) fn compute_request(
    q: Vec<f64>,
    batch_size: u32,
    parts: Parts,
) -> Result<ComputeRequest, Error> {
    Ok(ComputeRequest {
        q: Some(matrix("q", "batch_size", q, batch_size)?),
        fk: parts.fk.map(fk_spec).transpose()?,
        jacobian: parts.jacobian.map(jacobian_spec).transpose()?,
        inverse_velocity: parts.inverse_velocity.map(velocity_spec).transpose()?,
        singularity: parts.singularity.map(singularity_spec).transpose()?,
        static_torque: parts.static_torque.map(torque_spec).transpose()?,
        frame_velocity: parts.frame_velocity.map(frame_velocity_spec).transpose()?,
        jacobian_derivative: parts
            .jacobian_derivative
            .map(jacobian_derivative_spec)
            .transpose()?,
        limits: limits_mode(parts.limits)?,
        joint_names: non_empty_vec(parts.joint_names),
        fill_from: non_empty(parts.fill_from),
    })
}

// ---------------------------------------------------------------- domain -> proto

pub(crate) fn u32_of(n: usize) -> u32 {
    u32::try_from(n).unwrap_or(u32::MAX)
}

/// The proto `Reference` and `reference_frame` of answered axes.
pub(crate) fn pb_reference(r: &Axes) -> (i32, String) {
    match r {
        Axes::Base => (pb::Reference::Base as i32, String::new()),
        Axes::Frame => (pb::Reference::Frame as i32, String::new()),
        Axes::Named(f) => (pb::Reference::Named as i32, f.clone()),
    }
}

pub(crate) fn description(e: &ModelEntry) -> pb::RobotDescription {
    let m = &e.model;
    pb::RobotDescription {
        id: e.id.clone(),
        name: e.name.clone(),
        robot_name: m.name.clone(),
        dof: u32_of(m.dof()),
        joints: m
            .actuated
            .iter()
            .map(|j| pb::JointDescription {
                name: j.name.clone(),
                r#type: match j.jtype {
                    JointType::Revolute => pb::JointType::Revolute,
                    JointType::Continuous => pb::JointType::Continuous,
                    JointType::Prismatic => pb::JointType::Prismatic,
                    JointType::Ball => pb::JointType::Ball,
                } as i32,
                lower: j.lower.is_finite().then_some(j.lower),
                upper: j.upper.is_finite().then_some(j.upper),
                velocity_limit: j.velocity_limit,
                effort_limit: j.effort_limit,
            })
            .collect(),
        frames: m.frame_names(),
        tips: m.tip_names(),
        mass: m.total_mass,
        bundled: e.bundled,
        warnings: e.warnings.clone(),
        nq: u32_of(m.nq()),
        nv: u32_of(m.nv()),
        q_names: m.q_names(),
        v_names: m.v_names(),
        format: match e.format {
            ModelFormat::Urdf => pb::ModelFormat::Urdf,
            ModelFormat::Dh => pb::ModelFormat::DhJson,
            ModelFormat::Mjcf => pb::ModelFormat::Mjcf,
        } as i32,
        groups: m
            .semantic
            .groups
            .iter()
            .map(|g| pb::PlanningGroup {
                name: g.name.clone(),
                joints: g.joints.clone(),
                tip: g.tip.clone().unwrap_or_default(),
            })
            .collect(),
        states: m
            .semantic
            .states
            .iter()
            .map(|st| pb::NamedState {
                name: st.name.clone(),
                group: st.group.clone(),
                q: st.q.clone(),
            })
            .collect(),
        passive_joints: m.semantic.passive.clone(),
    }
}

fn torque_result(t: crate::service::TorqueOut) -> pb::StaticTorqueResult {
    let limits = t.limits.unwrap_or(crate::service::LoadOut {
        load_ratio: Vec::new(),
        max_load_ratio: Vec::new(),
        limiting_joint: Vec::new(),
        within_limits: Vec::new(),
    });
    let capacity = t.capacity.unwrap_or(crate::service::CapacityOut {
        payload_capacity: Vec::new(),
        capacity_joint: Vec::new(),
    });
    pb::StaticTorqueResult {
        frame: t.frame,
        reference: pb_reference(&t.reference).0,
        reference_frame: pb_reference(&t.reference).1,
        torque: t.torque,
        gravity_torque: t.gravity_torque.unwrap_or_default(),
        gravity: t.gravity.map(|g| g.to_vec()).unwrap_or_default(),
        payload_torque: t.payload_torque.unwrap_or_default(),
        load_ratio: limits.load_ratio,
        max_load_ratio: limits.max_load_ratio,
        limiting_joint: limits.limiting_joint,
        within_limits: limits.within_limits,
        payload_capacity: capacity.payload_capacity,
        // "" where no joint bounds the capacity (+inf).
        capacity_joint: capacity
            .capacity_joint
            .into_iter()
            .map(Option::unwrap_or_default)
            .collect(),
    }
}

/// The answer to a compute request, every part converted.
pub(crate) fn compute_response(r: ComputeResponse) -> pb::ComputeResponse {
    pb::ComputeResponse {
        robot: r.robot,
        robot_id: r.robot_id,
        batch_size: u32_of(r.batch),
        batched: r.batched,
        dof: u32_of(r.dof),
        fk: r.fk.map(|f| pb::FkResult {
            frames: f.frames,
            poses: f.poses,
            // Unspecified (matrix) unless asked: the bulk route's answer keeps its shape.
            pose_format: match f.format {
                PoseFormat::Matrix => 0,
                other => pb_pose_format(other),
            },
            relative_to: f.relative_to.unwrap_or_default(),
        }),
        jacobian: r.jacobian.map(|j| pb::JacobianResult {
            frame: j.frame,
            reference: pb_reference(&j.reference).0,
            reference_frame: pb_reference(&j.reference).1,
            rows: j.rows,
            columns: j.columns,
            jacobians: j.jacobians,
        }),
        inverse_velocity: r.inverse_velocity.map(|v| pb::InverseVelocityResult {
            frames: v.frames,
            joint_names: v.joint_names,
            group: v.group.unwrap_or_default(),
            rows: v.rows,
            qdot: v.qdot,
            rank: v.rank,
            sigma_min: v.sigma_min,
            damping: v.damping,
            residual: v.residual,
            applied_damping: v.applied_damping.unwrap_or_default(),
            scale: v.scale.unwrap_or_default(),
            limiting_joint: v
                .limiting_joint
                .map(|j| j.into_iter().map(Option::unwrap_or_default).collect())
                .unwrap_or_default(),
        }),
        singularity: r.singularity.map(|s| pb::SingularityResult {
            frame: s.frame,
            rows: s.rows,
            k: u32_of(s.k),
            singular_values: s.singular_values,
            manipulability: s.manipulability,
            condition_number: s.condition_number,
            determinant: s.determinant.unwrap_or_default(),
            singular: s.singular,
            lost_direction: s.lost_direction,
            null_motion: s.null_motion,
            threshold: s.threshold,
            manipulability_gradient: s.manipulability_gradient.unwrap_or_default(),
            ellipsoid_axes: s.ellipsoid_axes.unwrap_or_default(),
        }),
        static_torque: r.static_torque.map(torque_result),
        frame_velocity: r.frame_velocity.map(|f| pb::FrameVelocityResult {
            frames: f.frames,
            reference: pb_reference(&f.reference).0,
            reference_frame: pb_reference(&f.reference).1,
            twists: f.twists,
        }),
        jacobian_derivative: r.jacobian_derivative.map(|d| pb::JacobianDerivativeResult {
            frame: d.frame,
            reference: pb_reference(&d.reference).0,
            reference_frame: pb_reference(&d.reference).1,
            rows: d.rows,
            columns: d.columns,
            jacobian_derivatives: d.jacobian_derivatives,
            drift: d.drift,
        }),
        out_of_limits: limit_violations(r.out_of_limits),
        out_of_limits_total: r.out_of_limits_total as u64,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gravity_forms() {
        assert_eq!(gravity_spec(None), Ok(GravitySpec::Auto));
        let g = |mode: pb::GravityMode, vector: Vec<f64>| {
            gravity_spec(Some(pb::Gravity {
                mode: mode as i32,
                vector,
            }))
        };
        assert_eq!(g(pb::GravityMode::Off, vec![]), Ok(GravitySpec::Off));
        assert_eq!(g(pb::GravityMode::On, vec![]), Ok(GravitySpec::On));
        assert_eq!(
            g(pb::GravityMode::Unspecified, vec![0.0, 0.0, -1.0]),
            Ok(GravitySpec::Vector([0.0, 0.0, -1.0]))
        );
        assert!(g(pb::GravityMode::Off, vec![0.0, 0.0, -1.0]).is_err());
        assert!(g(pb::GravityMode::On, vec![0.0, -1.0]).is_err());
    }
}
