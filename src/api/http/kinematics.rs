//! The kinematics operations: `POST /v1/robots/{robot}/<op>`.

use super::*;

/// Answers of at most this many configurations are encoded on the async worker that
/// handles the request; larger ones on a blocking thread (see [`run`]).
pub(super) const INLINE_ENCODE_MAX_CONFIGS: usize = 64;

/// Runs a compute request and answers with the part `key` (or all parts when None).
///
/// Encoding a large answer is CPU work (~13–20 ns per number: megabytes of JSON for a
/// big batch): it runs on a blocking thread, not on the async workers, which would
/// otherwise stop answering everything else — health checks, sheds, the gRPC
/// listener — while a few large answers are encoded (measured by
/// `tools/overload.sh`: health p99 of several seconds under HTTP overload).
pub(super) async fn run(
    st: &AppState,
    robot: &str,
    req: ComputeRequest,
    key: Option<Op>,
) -> Result<Response, ApiError> {
    let resp = st.service.compute(robot, req, None).await?;
    encode_off_runtime(resp.batch, move || encode_answer(&resp, key)).await
}

/// Runs `encode` (an answer of `count` configurations or targets) on the async worker
/// when `count` ≤ [`INLINE_ENCODE_MAX_CONFIGS`], else on a blocking thread (see [`run`]).
pub(super) async fn encode_off_runtime<F>(count: usize, encode: F) -> Result<Response, ApiError>
where
    F: FnOnce() -> Result<Response, ApiError> + Send + 'static,
{
    if count <= INLINE_ENCODE_MAX_CONFIGS {
        return encode();
    }
    tokio::task::spawn_blocking(encode).await.map_err(|e| {
        ApiError::from(Error::Unavailable {
            message: format!("the response encoder failed: {e}"),
        })
    })?
}

/// The JSON answer of a compute request: the part `key`, or all parts when None.
pub(super) fn encode_answer(resp: &ComputeResponse, key: Option<Op>) -> Result<Response, ApiError> {
    let bytes = write_answer(resp, key)?;
    Ok((
        StatusCode::OK,
        [(header::CONTENT_TYPE, "application/json")],
        bytes,
    )
        .into_response())
}

/// The one handler of the single-operation endpoints (JSON bodies): the body's
/// compute request, answered with its one part. The annotated functions below are
/// the endpoints as the OpenAPI document lists them.
async fn single<B: SingleOpBody>(
    st: AppState,
    robot: String,
    body: Result<AppJson<B>, ApiError>,
) -> Response {
    observed(B::OP, async move {
        let AppJson(b) = body?;
        run(&st, &robot, b.into_request()?, Some(B::OP)).await
    })
    .await
}

#[utoipa::path(
    post, path = "/v1/robots/{robot}/fk", tag = "kinematics", operation_id = "fk",
    summary = "Forward kinematics: poses base_from_frame, B×K×4×4",
    description = "JSON, or for bulk users `Content-Type: application/x-protobuf`: the body is a \
        `kinserve.v1.ForwardKinematicsRequest` (proto/kinserve/v1/kinserve.proto; its `robot` is \
        taken from the path) and the answer a `ForwardKinematicsResponse`, as over gRPC. Errors \
        are JSON either way.",
    request_body = FkBody,
    responses((status = 200, description = "The poses", body = doc::FkResponse)),
)]
pub(super) async fn fk(
    State(st): State<AppState>,
    Path(robot): Path<String>,
    req: Request,
) -> Response {
    observed(Op::Fk, async move {
        if is_protobuf(req.headers()) {
            let mut m: crate::api::wire::pb::ForwardKinematicsRequest = proto_body(req).await?;
            m.robot = robot;
            let out = crate::api::wire::single_message(&st.service, m, None).await?;
            return Ok(proto_response(&out));
        }
        let AppJson(b) = AppJson::<FkBody>::from_request(req, &st).await?;
        run(&st, &robot, b.into_request()?, Some(Op::Fk)).await
    })
    .await
}

#[utoipa::path(
    post, path = "/v1/robots/{robot}/jacobian", tag = "kinematics", operation_id = "jacobian",
    summary = "Geometric Jacobian of a frame or point, B×m×n, rows [ω; v]",
    request_body = JacobianBody,
    responses((status = 200, description = "The Jacobians", body = doc::JacobianResponse)),
)]
pub(super) async fn jacobian(
    State(st): State<AppState>,
    Path(robot): Path<String>,
    body: Result<AppJson<JacobianBody>, ApiError>,
) -> Response {
    single(st, robot, body).await
}

#[utoipa::path(
    post, path = "/v1/robots/{robot}/inverse-velocity", tag = "kinematics",
    operation_id = "inverse_velocity",
    summary = "Joint velocities for a task twist: pseudo-inverse or damped least squares",
    request_body = VelocityBody,
    responses((status = 200, description = "The joint velocities", body = doc::VelocityResponse)),
)]
pub(super) async fn inverse_velocity(
    State(st): State<AppState>,
    Path(robot): Path<String>,
    body: Result<AppJson<VelocityBody>, ApiError>,
) -> Response {
    single(st, robot, body).await
}

#[utoipa::path(
    post, path = "/v1/robots/{robot}/singularity", tag = "kinematics",
    operation_id = "singularity",
    summary = "Singularity analysis: singular values, manipulability, condition number, lost direction",
    request_body = SingularityBody,
    responses((status = 200, description = "The analysis", body = doc::SingularityResponse)),
)]
pub(super) async fn singularity(
    State(st): State<AppState>,
    Path(robot): Path<String>,
    body: Result<AppJson<SingularityBody>, ApiError>,
) -> Response {
    single(st, robot, body).await
}

#[utoipa::path(
    post, path = "/v1/robots/{robot}/static-torque", tag = "kinematics",
    operation_id = "static_torque",
    summary = "Static joint torques: τ = Jᵀw for a wrench, plus gravity",
    request_body = TorqueBody,
    responses((status = 200, description = "The torques", body = doc::TorqueResponse)),
)]
pub(super) async fn static_torque(
    State(st): State<AppState>,
    Path(robot): Path<String>,
    body: Result<AppJson<TorqueBody>, ApiError>,
) -> Response {
    single(st, robot, body).await
}

#[utoipa::path(
    post, path = "/v1/robots/{robot}/frame-velocity", tag = "kinematics",
    operation_id = "frame_velocity",
    summary = "Frame twists [ω; v] at joint velocities q̇, B×K×6",
    request_body = FrameVelocityBody,
    responses((status = 200, description = "The twists", body = doc::FrameVelocityResponse)),
)]
pub(super) async fn frame_velocity(
    State(st): State<AppState>,
    Path(robot): Path<String>,
    body: Result<AppJson<FrameVelocityBody>, ApiError>,
) -> Response {
    single(st, robot, body).await
}

#[utoipa::path(
    post, path = "/v1/robots/{robot}/jacobian-derivative", tag = "kinematics",
    operation_id = "jacobian_derivative",
    summary = "Jacobian time derivative J̇ at (q, q̇), B×m×n, and the drift J̇q̇, B×m",
    request_body = JacobianDerivativeBody,
    responses((status = 200, description = "J̇ and the drift", body = doc::JacobianDerivativeResponse)),
)]
pub(super) async fn jacobian_derivative(
    State(st): State<AppState>,
    Path(robot): Path<String>,
    body: Result<AppJson<JacobianDerivativeBody>, ApiError>,
) -> Response {
    single(st, robot, body).await
}

#[utoipa::path(
    post, path = "/v1/robots/{robot}/compute", tag = "kinematics", operation_id = "compute",
    summary = "Several outputs over the same q, one FK pass per configuration",
    description = "JSON, or `Content-Type: application/x-protobuf` with a \
        `kinserve.v1.ComputeRequest` body answered by a `ComputeResponse` (see `fk`).",
    request_body = ComputeBody,
    responses((status = 200, description = "The requested parts", body = doc::ComputeResult)),
)]
pub(super) async fn compute(
    State(st): State<AppState>,
    Path(robot): Path<String>,
    req: Request,
) -> Response {
    observed(Op::Compute, async move {
        if is_protobuf(req.headers()) {
            let mut m: crate::api::wire::pb::ComputeRequest = proto_body(req).await?;
            m.robot = robot;
            let out = crate::api::wire::compute_message(&st.service, m, None).await?;
            return Ok(proto_response(&out));
        }
        let AppJson(b) = AppJson::<ComputeBody>::from_request(req, &st).await?;
        let mut fill_from = b.fill_from;
        let (q, joint_names) = b.q.into_matrix(b.joint_names, &mut fill_from)?;
        let req = ComputeRequest {
            q: Some(q),
            joint_names,
            fill_from,
            fk: b.fk.map(TryInto::try_into).transpose()?,
            jacobian: b.jacobian.map(TryInto::try_into).transpose()?,
            inverse_velocity: b.inverse_velocity.map(TryInto::try_into).transpose()?,
            singularity: b.singularity.map(TryInto::try_into).transpose()?,
            static_torque: b.static_torque.map(TryInto::try_into).transpose()?,
            frame_velocity: b.frame_velocity.map(TryInto::try_into).transpose()?,
            jacobian_derivative: b.jacobian_derivative.map(TryInto::try_into).transpose()?,
            limits: LimitsMode::parse(b.limits.as_deref())?,
        };
        run(&st, &robot, req, None).await
    })
    .await
}
