//! The model cache: `POST /v1/robots`, `GET /v1/robots`, `GET` / `DELETE
//! /v1/robots/{robot}`.

use super::*;
use crate::registry::Srdf;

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
        "id": e.id, "name": e.name, "robot_name": m.name, "dof": m.dof(),
        "nq": m.nq(), "nv": m.nv(), "q_names": m.q_names(), "v_names": m.v_names(),
        "joints": joints,
        "frames": m.frame_names(), "tips": m.tip_names(), "mass": m.total_mass,
        "bundled": e.bundled,
        "format": match e.format {
            ModelFormat::Urdf => "urdf", ModelFormat::Dh => "dh", ModelFormat::Mjcf => "mjcf",
        },
        "groups": m.semantic.groups.iter().map(|g| serde_json::json!({
            "name": g.name, "joints": g.joints, "tip": g.tip,
        })).collect::<Vec<_>>(),
        "states": m.semantic.states.iter().map(|st| serde_json::json!({
            "name": st.name, "group": st.group, "q": st.q,
        })).collect::<Vec<_>>(),
        "passive_joints": m.semantic.passive,
        "warnings": e.warnings,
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
    query: axum::extract::RawQuery,
    req: Request,
) -> Response {
    observed(Op::Upload, async move {
        check_admin(&st.opts, &headers)?;
        let (name, replace, format, text, srdf, floating_base) = if is_xml(&headers) {
            let q = UploadQuery::parse(query.0.as_deref())?;
            let bytes = read_body(req, ErrorCode::InvalidArgument).await?;
            let text = String::from_utf8(bytes.to_vec())
                .map_err(|_| Error::invalid("body", "the document is not UTF-8 text"))?;
            let format = q.format_of(&text)?;
            (q.name, q.replace, format, text, None, q.floating_base)
        } else {
            if query.0.as_deref().is_some_and(|q| !q.is_empty()) {
                return Err(Error::invalid(
                    "query",
                    "query parameters (name, replace, format) go with a raw XML body \
                     (Content-Type: application/xml); a JSON body carries them itself",
                )
                .into());
            }
            let AppJson(body) = AppJson::<UploadBody>::from_request(req, &st).await?;
            let (format, text) = match (body.urdf, body.dh, body.mjcf) {
                (Some(u), None, None) => (ModelFormat::Urdf, u),
                (None, Some(serde_json::Value::String(s)), None) => (ModelFormat::Dh, s),
                (None, Some(v), None) => (ModelFormat::Dh, v.to_string()),
                (None, None, Some(m)) => (ModelFormat::Mjcf, m),
                (None, None, None) => {
                    return Err(Error::invalid(
                        "urdf",
                        "give the model as `urdf` (string), `mjcf` (string) or `dh` (object), \
                         or send the URDF / MJCF file itself with Content-Type: application/xml \
                         and ?name=…",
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
            let lenient = crate::api::wire::srdf_lenient(body.srdf_lenient, body.srdf.is_some())?;
            (
                body.name,
                body.replace,
                format,
                text,
                body.srdf.map(|s| (s, lenient)),
                body.floating_base,
            )
        };
        // Parsing a large document is CPU work: keep it off the async workers.
        let service = st.service.clone();
        let (entry, outcome) = tokio::task::spawn_blocking(move || {
            let srdf = srdf.as_ref().map(|(text, lenient)| Srdf {
                text,
                lenient: *lenient,
            });
            let options = crate::model::LoadOptions { floating_base };
            service.upload_with(&name, format, &text, srdf, &options, replace)
        })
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

/// True for an XML body (`application/xml`, `text/xml`, or a `+xml` type).
fn is_xml(headers: &HeaderMap) -> bool {
    headers
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.split(';').next())
        .map(|v| v.trim().to_ascii_lowercase())
        .is_some_and(|v| v == "application/xml" || v == "text/xml" || v.ends_with("+xml"))
}

/// The query of a raw-body upload: `name` (required), `replace` (`true` / `false`),
/// `format` (`urdf` / `mjcf`; default: from the root element).
#[derive(Debug, PartialEq)]
struct UploadQuery {
    name: String,
    replace: bool,
    format: Option<ModelFormat>,
    floating_base: bool,
}

impl UploadQuery {
    fn parse(query: Option<&str>) -> Result<Self, Error> {
        let (mut name, mut replace, mut format) = (None, false, None);
        let mut floating_base = false;
        for pair in query.unwrap_or("").split('&').filter(|p| !p.is_empty()) {
            let (k, v) = pair.split_once('=').unwrap_or((pair, ""));
            let v = percent_decode(v)
                .ok_or_else(|| Error::invalid(k, "is not valid percent-encoded UTF-8"))?;
            match k {
                "name" => name = Some(v),
                "replace" | "floating_base" => {
                    let b = match v.as_str() {
                        "true" | "1" | "" => true,
                        "false" | "0" => false,
                        other => {
                            return Err(Error::invalid(
                                k,
                                format!("`{other}` is not true or false"),
                            ));
                        }
                    };
                    if k == "replace" {
                        replace = b;
                    } else {
                        floating_base = b;
                    }
                }
                "format" => {
                    format = Some(match v.as_str() {
                        "urdf" => ModelFormat::Urdf,
                        "mjcf" => ModelFormat::Mjcf,
                        other => {
                            return Err(Error::invalid(
                                "format",
                                format!(
                                    "`{other}` is not an XML model format (urdf, mjcf; a DH \
                                     table goes in a JSON body's `dh`)"
                                ),
                            ));
                        }
                    })
                }
                other => {
                    return Err(Error::invalid(
                        other,
                        "is not a query parameter of an upload (name, replace, format, \
                         floating_base)",
                    ));
                }
            }
        }
        let name = name.ok_or_else(|| {
            Error::invalid(
                "name",
                "missing: a raw XML upload names the robot in the query, \
                 POST /v1/robots?name=my_robot",
            )
        })?;
        Ok(Self {
            name,
            replace,
            format,
            floating_base,
        })
    }

    /// The format asked for, else the document's: `<robot>` is URDF, `<mujoco>` MJCF.
    fn format_of(&self, text: &str) -> Result<ModelFormat, Error> {
        if let Some(f) = self.format {
            return Ok(f);
        }
        let root = roxmltree::Document::parse(text)
            .ok()
            .map(|d| d.root_element().tag_name().name().to_string());
        match root.as_deref() {
            Some("robot") => Ok(ModelFormat::Urdf),
            Some("mujoco") => Ok(ModelFormat::Mjcf),
            Some(other) => Err(Error::invalid(
                "body",
                format!(
                    "the root element is `<{other}>`: expected `<robot>` (URDF) or `<mujoco>` \
                     (MJCF), or say ?format=urdf|mjcf"
                ),
            )),
            // Not XML: the URDF parser says where.
            None => Ok(ModelFormat::Urdf),
        }
    }
}

/// `%XX` and `+` decoding of a query value; `None` when not UTF-8 or malformed.
fn percent_decode(v: &str) -> Option<String> {
    let b = v.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        match b[i] {
            b'%' => {
                let hex = std::str::from_utf8(b.get(i + 1..i + 3)?).ok()?;
                out.push(u8::from_str_radix(hex, 16).ok()?);
                i += 3;
            }
            b'+' => {
                out.push(b' ');
                i += 1;
            }
            c => {
                out.push(c);
                i += 1;
            }
        }
    }
    String::from_utf8(out).ok()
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
        let entry = st.service.robot(&robot).await?;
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
        // With a model store, a deletion waits for the disk: off the async workers.
        let service = st.service.clone();
        let e = tokio::task::spawn_blocking(move || service.delete(&robot))
            .await
            .map_err(|e| Error::Unavailable {
                message: format!("delete task failed: {e}"),
            })??;
        Ok(Json(serde_json::json!({"deleted": e.name, "id": e.id})).into_response())
    })
    .await
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn upload_queries() {
        let q = UploadQuery::parse(Some("name=my%20arm&replace=true")).expect("ok");
        assert_eq!(
            q,
            UploadQuery {
                name: "my arm".into(),
                replace: true,
                format: None,
                floating_base: false,
            }
        );
        let q = UploadQuery::parse(Some("name=a&floating_base=true")).expect("ok");
        assert!(q.floating_base && !q.replace);
        let q = UploadQuery::parse(Some("format=mjcf&name=x")).expect("ok");
        assert_eq!((q.replace, q.format), (false, Some(ModelFormat::Mjcf)));
        for (bad, field) in [
            (None, "name"),
            (Some("name=x&replace=maybe"), "replace"),
            (Some("name=x&format=dh"), "format"),
            (Some("name=x&colour=red"), "colour"),
            (Some("name=%ZZ"), "name"),
        ] {
            match UploadQuery::parse(bad) {
                Err(Error::InvalidArgument { field: f, .. }) => assert_eq!(f, field, "{bad:?}"),
                other => panic!("{bad:?}: {other:?}"),
            }
        }
        let q = UploadQuery::parse(Some("name=x")).expect("ok");
        assert_eq!(q.format_of("<robot name='a'/>"), Ok(ModelFormat::Urdf));
        assert_eq!(q.format_of("<mujoco model='a'/>"), Ok(ModelFormat::Mjcf));
        assert!(q.format_of("<sdf/>").is_err());
        assert_eq!(q.format_of("not xml"), Ok(ModelFormat::Urdf));
    }
}
