//! `Kinematics.Stream`: the messages of one bidirectional call answered in order.

use super::*;

/// Answers the messages of one `Stream` call in order, one after the other.
pub(super) async fn run_stream(
    service: Arc<Service>,
    mut inbound: Streaming<pb::StreamRequest>,
    tx: mpsc::Sender<Result<pb::StreamResponse, Status>>,
    deadline: Option<Deadline>,
) {
    let mut state = StreamState::default();
    let expired = async {
        match deadline {
            Some(d) => tokio::time::sleep_until(d.answer.into()).await,
            None => std::future::pending().await,
        }
    };
    tokio::pin!(expired);
    for index in 0u64.. {
        let next = tokio::select! {
            m = inbound.message() => m,
            () = tx.closed() => return,
            () = &mut expired => {
                let e = Error::DeadlineExceeded { done: 0, total: 0 };
                record_request(Op::Stream, "grpc", code_of(&e).1, Duration::ZERO);
                let status = Status::new(
                    Code::DeadlineExceeded,
                    format!("the call's deadline passed before stream message {index}"),
                );
                let _ = tx.send(Err(status)).await;
                return;
            }
        };
        let msg = match next {
            Ok(Some(m)) => m,
            Ok(None) => return,
            Err(status) => {
                let _ = tx.send(Err(status)).await;
                return;
            }
        };
        let t = Instant::now();
        let r = stream_one(&service, &mut state, msg, deadline).await;
        let label = match &r {
            Ok(_) => "ok",
            Err(e) => code_of(e).1,
        };
        record_request(Op::Stream, "grpc", label, t.elapsed());
        match r {
            Ok(resp) => {
                if tx.send(Ok(resp)).await.is_err() {
                    return;
                }
            }
            Err(e) => {
                log_error(Op::Stream, &e);
                let status = Status::new(code_of(&e).0, format!("stream message {index}: {e}"));
                let _ = tx.send(Err(status)).await;
                return;
            }
        }
    }
}

/// What a stream keeps between its messages.
#[derive(Default)]
pub(super) struct StreamState {
    /// The settings in force.
    settings: Option<pb::StreamSettings>,
    /// The q of the last target of the last IK answer, when it converged: the seed of
    /// the next IK message that gives none.
    last_ik_q: Option<Vec<f64>>,
}

/// One stream message: settings (new or kept) + this message's inputs.
pub(super) async fn stream_one(
    service: &Service,
    state: &mut StreamState,
    mut msg: pb::StreamRequest,
    deadline: Option<Deadline>,
) -> Result<pb::StreamResponse, Error> {
    if let Some(s) = msg.settings.take() {
        robot_key(&s.robot)
            .map_err(|_| Error::invalid("settings.robot", "give a robot name or id"))?;
        let asks_parts = s.fk.is_some()
            || s.jacobian.is_some()
            || s.inverse_velocity.is_some()
            || s.singularity.is_some()
            || s.static_torque.is_some()
            || s.frame_velocity.is_some()
            || s.jacobian_derivative.is_some();
        if s.ik.is_some() && asks_parts {
            return Err(Error::invalid(
                "settings.ik",
                "a stream computes either IK or the other parts: give `ik` alone",
            ));
        }
        if state
            .settings
            .as_ref()
            .is_some_and(|old| old.robot != s.robot)
        {
            state.last_ik_q = None;
        }
        state.settings = Some(s);
    }
    let Some(s) = state.settings.as_ref() else {
        return Err(Error::invalid(
            "settings",
            "the first message of a stream must carry the settings (robot and parts)",
        ));
    };
    if let Some(o) = &s.ik {
        let (robot, o) = (s.robot.clone(), o.clone());
        return stream_ik(service, &robot, o, &mut state.last_ik_q, msg, deadline).await;
    }
    if !msg.targets.is_empty() {
        return Err(Error::invalid(
            "targets",
            "the stream settings ask for no ik, so this message cannot give targets",
        ));
    }
    let mut parts = Parts {
        fk: s.fk.clone(),
        jacobian: s.jacobian.clone(),
        inverse_velocity: s.inverse_velocity.clone(),
        singularity: s.singularity.clone(),
        static_torque: s.static_torque.clone(),
        frame_velocity: s.frame_velocity.clone(),
        jacobian_derivative: s.jacobian_derivative.clone(),
        limits: s.limits,
        joint_names: s.joint_names.clone(),
        fill_from: s.fill_from.clone(),
    };
    let no_part = |field: &str, part: &str| {
        Error::invalid(
            field,
            format!("the stream settings ask for no {part}, so this message cannot give {field}"),
        )
    };
    if !msg.twist.is_empty() || msg.twist_rows != 0 {
        let v = parts
            .inverse_velocity
            .as_mut()
            .ok_or_else(|| no_part("twist", "inverse_velocity"))?;
        v.twist = msg.twist;
        v.twist_rows = msg.twist_rows;
    }
    if !msg.nullspace.is_empty() || msg.nullspace_rows != 0 {
        let v = parts
            .inverse_velocity
            .as_mut()
            .ok_or_else(|| no_part("nullspace", "inverse_velocity"))?;
        v.nullspace = msg.nullspace;
        v.nullspace_rows = msg.nullspace_rows;
    }
    if !msg.wrench.is_empty() || msg.wrench_rows != 0 {
        let t = parts
            .static_torque
            .as_mut()
            .ok_or_else(|| no_part("wrench", "static_torque"))?;
        t.wrench = msg.wrench;
        t.wrench_rows = msg.wrench_rows;
    }
    if !msg.qdot.is_empty() || msg.qdot_rows != 0 {
        if parts.frame_velocity.is_none() && parts.jacobian_derivative.is_none() {
            return Err(no_part("qdot", "frame_velocity or jacobian_derivative"));
        }
        if let Some(f) = parts.frame_velocity.as_mut() {
            f.qdot.clone_from(&msg.qdot);
            f.qdot_rows = msg.qdot_rows;
        }
        if let Some(d) = parts.jacobian_derivative.as_mut() {
            d.qdot = msg.qdot;
            d.qdot_rows = msg.qdot_rows;
        }
    }
    let creq = compute_request(msg.q, msg.batch_size, parts)?;
    let out = compute(service, &s.robot, creq, deadline).await?;
    Ok(pb::StreamResponse {
        sequence: msg.sequence,
        result: Some(compute_response(out)),
        ik: None,
    })
}

/// One IK message of a stream: the settings' options, this message's targets and
/// seeds (its `q`, else the stream's last converged answer, else the default).
async fn stream_ik(
    service: &Service,
    robot: &str,
    o: pb::IkOptions,
    last: &mut Option<Vec<f64>>,
    msg: pb::StreamRequest,
    deadline: Option<Deadline>,
) -> Result<pb::StreamResponse, Error> {
    for (given, field) in [
        (!msg.twist.is_empty() || msg.twist_rows != 0, "twist"),
        (
            !msg.nullspace.is_empty() || msg.nullspace_rows != 0,
            "nullspace",
        ),
        (!msg.wrench.is_empty() || msg.wrench_rows != 0, "wrench"),
        (!msg.qdot.is_empty() || msg.qdot_rows != 0, "qdot"),
    ] {
        if given {
            return Err(Error::invalid(
                field,
                format!("an IK stream message takes targets and seeds (q), not {field}"),
            ));
        }
    }
    let (seeds, seeds_rows) = if msg.q.is_empty() {
        (last.clone().unwrap_or_default(), 0)
    } else {
        // n values seed every target; more are one row per target.
        let n = service.registry.get(robot)?.model.nq();
        let rows = if msg.q.len() == n { 0 } else { msg.batch_size };
        (msg.q, rows)
    };
    let req = pb::InverseKinematicsRequest {
        robot: robot.to_string(),
        targets: msg.targets,
        batch_size: msg.batch_size,
        format: o.format,
        frame: o.frame,
        frames: o.frames,
        rows: o.rows,
        position_tolerance: o.position_tolerance,
        orientation_tolerance: o.orientation_tolerance,
        seeds,
        seeds_rows,
        max_iterations: o.max_iterations,
        max_attempts: o.max_attempts,
        rng_seed: o.rng_seed,
        solutions: o.solutions,
        select: o.select,
        trajectory: o.trajectory,
        max_step: o.max_step,
        group: o.group,
        base: o.base,
        ..Default::default()
    };
    let out = crate::api::wire::inverse_kinematics_message(service, req, deadline).await?;
    if let Some(t) = out.targets.last().filter(|t| t.converged) {
        *last = Some(t.q.clone());
    }
    Ok(pb::StreamResponse {
        sequence: msg.sequence,
        result: None,
        ik: Some(out),
    })
}
