//! `kinserve.v1.Robots`: upload, list, get, delete.

use super::*;
use crate::registry::Srdf;

// ---------------------------------------------------------------- Robots

#[derive(Debug, Clone)]
pub(super) struct RobotsApi {
    pub(super) service: Arc<Service>,
    pub(super) admin_token: Option<Arc<str>>,
}

impl RobotsApi {
    /// Checks `authorization: Bearer <token>` when the server has an admin token.
    fn check_admin(&self, metadata: &tonic::metadata::MetadataMap) -> Result<(), Error> {
        crate::auth::check_admin(
            self.admin_token.as_deref(),
            metadata.get("authorization").and_then(|v| v.to_str().ok()),
            "the metadata `authorization: Bearer <admin token>`",
        )
    }
}

#[tonic::async_trait]
impl Robots for RobotsApi {
    async fn upload(
        &self,
        req: Request<pb::UploadRequest>,
    ) -> Result<Response<pb::UploadResponse>, Status> {
        let auth = self.check_admin(req.metadata());
        let r = req.into_inner();
        observe(Op::Upload, async {
            auth?;
            let (format, text) = match r.model {
                Some(pb::upload_request::Model::Urdf(t)) => (ModelFormat::Urdf, t),
                Some(pb::upload_request::Model::DhJson(t)) => (ModelFormat::Dh, t),
                Some(pb::upload_request::Model::Mjcf(t)) => (ModelFormat::Mjcf, t),
                None => {
                    return Err(Error::invalid(
                        "model",
                        "give the model document as `urdf`, `mjcf` or `dh_json`",
                    ));
                }
            };
            let service = self.service.clone();
            let name = r.name;
            let replace = r.replace;
            let srdf = (!r.srdf.is_empty()).then_some(r.srdf);
            let lenient = crate::api::wire::srdf_lenient(r.srdf_lenient, srdf.is_some())?;
            // Parsing is CPU work: keep it off the async workers.
            let (entry, outcome) = tokio::task::spawn_blocking(move || {
                let srdf = srdf.as_deref().map(|text| Srdf { text, lenient });
                let options = crate::model::LoadOptions {
                    floating_base: r.floating_base,
                };
                service.upload_with(&name, format, &text, srdf, &options, replace)
            })
            .await
            .map_err(|e| Error::Unavailable {
                message: format!("the model parser task failed: {e}"),
            })??;
            let (outcome, created) = match outcome {
                UploadOutcome::Created => (pb::UploadOutcome::Created, true),
                UploadOutcome::Unchanged => (pb::UploadOutcome::Unchanged, false),
                UploadOutcome::Replaced => (pb::UploadOutcome::Replaced, false),
            };
            Ok(pb::UploadResponse {
                robot: Some(description(&entry)),
                outcome: outcome as i32,
                created,
            })
        })
        .await
    }

    async fn list(
        &self,
        _req: Request<pb::ListRequest>,
    ) -> Result<Response<pb::ListResponse>, Status> {
        observe(Op::List, async {
            Ok(pb::ListResponse {
                robots: self
                    .service
                    .registry
                    .list()
                    .iter()
                    .map(|e| description(e))
                    .collect(),
            })
        })
        .await
    }

    async fn get(&self, req: Request<pb::GetRequest>) -> Result<Response<pb::GetResponse>, Status> {
        let r = req.into_inner();
        observe(Op::Get, async {
            let entry = self.service.robot(robot_key(&r.robot)?).await?;
            Ok(pb::GetResponse {
                robot: Some(description(&entry)),
            })
        })
        .await
    }

    async fn delete(
        &self,
        req: Request<pb::DeleteRequest>,
    ) -> Result<Response<pb::DeleteResponse>, Status> {
        let auth = self.check_admin(req.metadata());
        let r = req.into_inner();
        observe(Op::Delete, async {
            auth?;
            let key = robot_key(&r.robot)?.to_string();
            // With a model store, a deletion waits for the disk: off the async workers.
            let service = self.service.clone();
            let entry = tokio::task::spawn_blocking(move || service.delete(&key))
                .await
                .map_err(|e| Error::Unavailable {
                    message: format!("the delete task failed: {e}"),
                })??;
            Ok(pb::DeleteResponse {
                robot: Some(description(&entry)),
            })
        })
        .await
    }
}
