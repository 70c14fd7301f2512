//! `kinserve.v1.Kinematics`: the single-operation methods and `Compute` (the `Stream`
//! method hands its call to [`super::stream`]).

use super::*;

// ---------------------------------------------------------------- Kinematics

#[derive(Debug, Clone)]
pub(crate) struct KinematicsApi {
    pub(super) service: Arc<Service>,
}

impl KinematicsApi {
    /// The one handler of the single-operation methods.
    async fn single<M: SingleOp>(&self, req: Request<M>) -> Result<Response<M::Answer>, Status> {
        let deadline = deadline_of(&req);
        observe(
            M::OP,
            single_message(&self.service, req.into_inner(), deadline),
        )
        .await
    }
}

#[tonic::async_trait]
impl Kinematics for KinematicsApi {
    async fn forward_kinematics(
        &self,
        req: Request<pb::ForwardKinematicsRequest>,
    ) -> Result<Response<pb::ForwardKinematicsResponse>, Status> {
        self.single(req).await
    }

    async fn jacobian(
        &self,
        req: Request<pb::JacobianRequest>,
    ) -> Result<Response<pb::JacobianResponse>, Status> {
        self.single(req).await
    }

    async fn inverse_velocity(
        &self,
        req: Request<pb::InverseVelocityRequest>,
    ) -> Result<Response<pb::InverseVelocityResponse>, Status> {
        self.single(req).await
    }

    async fn singularity(
        &self,
        req: Request<pb::SingularityRequest>,
    ) -> Result<Response<pb::SingularityResponse>, Status> {
        self.single(req).await
    }

    async fn static_torque(
        &self,
        req: Request<pb::StaticTorqueRequest>,
    ) -> Result<Response<pb::StaticTorqueResponse>, Status> {
        self.single(req).await
    }

    async fn frame_velocity(
        &self,
        req: Request<pb::FrameVelocityRequest>,
    ) -> Result<Response<pb::FrameVelocityResponse>, Status> {
        self.single(req).await
    }

    async fn jacobian_derivative(
        &self,
        req: Request<pb::JacobianDerivativeRequest>,
    ) -> Result<Response<pb::JacobianDerivativeResponse>, Status> {
        self.single(req).await
    }

    async fn compute(
        &self,
        req: Request<pb::ComputeRequest>,
    ) -> Result<Response<pb::ComputeResponse>, Status> {
        let deadline = deadline_of(&req);
        let r = req.into_inner();
        observe(Op::Compute, compute_message(&self.service, r, deadline)).await
    }

    async fn inverse_kinematics(
        &self,
        req: Request<pb::InverseKinematicsRequest>,
    ) -> Result<Response<pb::InverseKinematicsResponse>, Status> {
        let deadline = deadline_of(&req);
        let r = req.into_inner();
        observe(
            Op::Ik,
            crate::api::wire::inverse_kinematics_message(&self.service, r, deadline),
        )
        .await
    }

    type StreamStream = ReceiverStream<Result<pb::StreamResponse, Status>>;

    async fn stream(
        &self,
        req: Request<Streaming<pb::StreamRequest>>,
    ) -> Result<Response<Self::StreamStream>, Status> {
        let deadline = deadline_of(&req);
        let inbound = req.into_inner();
        // A small buffer: a client that stops reading stops the computing too.
        let (tx, rx) = mpsc::channel(4);
        tokio::spawn(run_stream(self.service.clone(), inbound, tx, deadline));
        Ok(Response::new(ReceiverStream::new(rx)))
    }
}
