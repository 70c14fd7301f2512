//! `Kinematics.Stream`: the messages of one bidirectional call answered in order.

use super::*;

/// Answers the messages of one `Stream` call in order, one after the other.
pub(super) async fn run_stream(
    service: Arc<Service>,
    mut inbound: Streaming<pb::StreamRequest>,
    tx: mpsc::Sender<Result<pb::StreamResponse, Status>>,
    deadline: Option<Deadline>,
) {
    let mut settings: Option<pb::StreamSettings> = None;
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
        let r = stream_one(&service, &mut settings, msg, deadline).await;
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

/// One stream message: settings (new or kept) + this message's inputs.
pub(super) async fn stream_one(
    service: &Service,
    settings: &mut Option<pb::StreamSettings>,
    msg: pb::StreamRequest,
    deadline: Option<Deadline>,
) -> Result<pb::StreamResponse, Error> {
    if let Some(s) = msg.settings {
        robot_key(&s.robot)
            .map_err(|_| Error::invalid("settings.robot", "give a robot name or id"))?;
        *settings = Some(s);
    }
    let Some(s) = settings.as_ref() else {
        return Err(Error::invalid(
            "settings",
            "the first message of a stream must carry the settings (robot and parts)",
        ));
    };
    let mut parts = Parts {
        fk: s.fk.clone(),
        jacobian: s.jacobian.clone(),
        inverse_velocity: s.inverse_velocity.clone(),
        singularity: s.singularity.clone(),
        static_torque: s.static_torque.clone(),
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
    let creq = compute_request(msg.q, msg.batch_size, parts)?;
    let out = compute(service, &s.robot, creq, deadline).await?;
    Ok(pb::StreamResponse {
        sequence: msg.sequence,
        result: Some(compute_response(out)),
    })
}
