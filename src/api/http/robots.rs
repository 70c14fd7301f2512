//! The model cache: `POST /v1/robots`, `GET /v1/robots`, `GET` / `DELETE
//! /v1/robots/{robot}`.

use super::*;

pub(super) fn description(e: &ModelEntry) -> serde_json::Value {
    let m = &e.model;
    let joints: Vec<_> = m
        .actuated
        .iter()
        .map(|j| {
            serde_json::json!({
                "name": j.name, "type": j.jtype.as_str(),
                "lower": j.lower.is_finite().then_some(j.lower),
                "upper": j.upper.is_finite().then_some(j.upper),
                "velocity_limit": j.velocity_limit, "effort_limit": j.effort_limit,
            })
        })
        .collect();
    serde_json::json!({
        "id": e.id, "name": e.name, "robot_name": m.name, "dof": m.dof(), "joints": joints,
        "frames": m.frame_names(), "tips": m.tip_names(), "mass": m.total_mass,
        "bundled": e.bundled,
        "format": match e.format {
            ModelFormat::Urdf => "urdf", ModelFormat::Dh => "dh", ModelFormat::Mjcf => "mjcf",
        },
    })
}

// Response bodies, written straight from the service's buffers into one pre-sized
// buffer by `JsonWriter` (no intermediate `serde_json::Value`): the bulk number arrays by
// its nested-array writer, names and per-configuration scalars by serde_json. `robot` is
// set on a part when it is the whole answer of a single-operation endpoint. The keys and
// their order are those of the response schemas of `super::openapi`.

#[utoipa::path(
    post, path = "/v1/robots", tag = "robots", operation_id = "upload",
    summary = "Upload a robot model (URDF, MJCF or DH table) into the cache",
    description = "Parses, checks and caches a model under `name`. Sending the same content \
        again answers 200 with `outcome: \"unchanged\"`; different content under an existing \
        name needs `replace: true`. When the server has an admin token (`--admin-token`), \
        the request needs `Authorization: Bearer <token>`.",
    request_body = UploadBody,
    responses(
        (status = 201, description = "Cached as a new model (`outcome: \"created\"`)", body = doc::UploadResponse),
        (status = 200, description = "The same content was cached under that name already \
            (`outcome: \"unchanged\"`), or `replace` replaced it (`outcome: \"replaced\"`)", body = doc::UploadResponse),
    ),
    security((), ("admin_token" = [])),
)]
pub(super) async fn upload(
    State(st): State<AppState>,
    headers: HeaderMap,
    body: Result<AppJson<UploadBody>, ApiError>,
) -> Response {
    observed(Op::Upload, async move {
        check_admin(&st.opts, &headers)?;
        let AppJson(body) = body?;
        let (format, text) = match (body.urdf, body.dh, body.mjcf) {
            (Some(u), None, None) => (ModelFormat::Urdf, u),
            (None, Some(serde_json::Value::String(s)), None) => (ModelFormat::Dh, s),
            (None, Some(v), None) => (ModelFormat::Dh, v.to_string()),
            (None, None, Some(m)) => (ModelFormat::Mjcf, m),
            (None, None, None) => {
                return Err(Error::invalid(
                    "urdf",
                    "give the model as `urdf` (string), `mjcf` (string) or `dh` (object)",
                )
                .into());
            }
            _ => {
                return Err(Error::invalid(
                    "urdf",
                    "give `urdf` or `dh`, not both (or `mjcf` alone)",
                )
                .into());
            }
        };
        // Parsing a large document is CPU work: keep it off the async workers.
        let service = st.service.clone();
        let (name, replace) = (body.name, body.replace);
        let (entry, outcome) =
            tokio::task::spawn_blocking(move || service.upload(&name, format, &text, replace))
                .await
                .map_err(|e| Error::Unavailable {
                    message: format!("upload task failed: {e}"),
                })??;
        let status = match outcome {
            UploadOutcome::Created => StatusCode::CREATED,
            UploadOutcome::Unchanged | UploadOutcome::Replaced => StatusCode::OK,
        };
        let mut d = description(&entry);
        if let Some(o) = d.as_object_mut() {
            let s = match outcome {
                UploadOutcome::Created => "created",
                UploadOutcome::Unchanged => "unchanged",
                UploadOutcome::Replaced => "replaced",
            };
            o.insert("outcome".into(), s.into());
        }
        Ok((status, Json(d)).into_response())
    })
    .await
}

#[utoipa::path(
    get, path = "/v1/robots", tag = "robots", operation_id = "list",
    summary = "List the cached robots",
    responses((status = 200, description = "Every cached robot, by name", body = doc::RobotList)),
)]
pub(super) async fn list(State(st): State<AppState>) -> Response {
    observed(Op::List, async move {
        let robots: Vec<_> = st
            .service
            .registry
            .list()
            .iter()
            .map(|e| description(e))
            .collect();
        Ok(Json(serde_json::json!({ "robots": robots })).into_response())
    })
    .await
}

#[utoipa::path(
    get, path = "/v1/robots/{robot}", tag = "robots", operation_id = "get",
    summary = "Describe a robot: dof, joints in q order, frames, tips",
    responses((status = 200, description = "The robot", body = doc::RobotDescription)),
)]
pub(super) async fn get_robot(State(st): State<AppState>, Path(robot): Path<String>) -> Response {
    observed(Op::Get, async move {
        let entry = st.service.registry.get(&robot)?;
        Ok(Json(description(&entry)).into_response())
    })
    .await
}

#[utoipa::path(
    delete, path = "/v1/robots/{robot}", tag = "robots", operation_id = "delete",
    summary = "Remove an uploaded robot from the cache (bundled robots cannot be removed)",
    description = "When the server has an admin token (`--admin-token`), the request needs \
        `Authorization: Bearer <token>`.",
    responses((status = 200, description = "Removed", body = doc::DeleteResponse)),
    security((), ("admin_token" = [])),
)]
pub(super) async fn delete_robot(
    State(st): State<AppState>,
    headers: HeaderMap,
    Path(robot): Path<String>,
) -> Response {
    observed(Op::Delete, async move {
        check_admin(&st.opts, &headers)?;
        let e = st.service.delete(&robot)?;
        Ok(Json(serde_json::json!({"deleted": e.name, "id": e.id})).into_response())
    })
    .await
}
