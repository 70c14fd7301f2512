//! The operations, declared once: their names (metrics labels, JSON part keys,
//! OpenAPI operation ids) and their HTTP paths come from here.

/// An operation of the API.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Op {
    /// Forward kinematics.
    Fk,
    /// Geometric Jacobians.
    Jacobian,
    /// Joint velocities for a twist.
    InverseVelocity,
    /// Singularity analysis.
    Singularity,
    /// Static torques.
    StaticTorque,
    /// Frame twists at (q, q̇).
    FrameVelocity,
    /// Jacobian time derivative and drift at (q, q̇).
    JacobianDerivative,
    /// Several parts over the same q.
    Compute,
    /// Position inverse kinematics.
    Ik,
    /// The bidirectional gRPC stream.
    Stream,
    /// Upload a model.
    Upload,
    /// List the cached models.
    List,
    /// Describe a model.
    Get,
    /// Delete a model.
    Delete,
}

impl Op {
    /// The single-part kinematics operations, in the order of a compute answer.
    pub const PARTS: [Op; 7] = [
        Op::Fk,
        Op::Jacobian,
        Op::InverseVelocity,
        Op::Singularity,
        Op::StaticTorque,
        Op::FrameVelocity,
        Op::JacobianDerivative,
    ];

    /// Every kinematics operation served at `/v1/robots/{robot}/<segment>`.
    pub const KINEMATICS: [Op; 9] = [
        Op::Fk,
        Op::Jacobian,
        Op::InverseVelocity,
        Op::Singularity,
        Op::StaticTorque,
        Op::FrameVelocity,
        Op::JacobianDerivative,
        Op::Compute,
        Op::Ik,
    ];

    /// The name: the metrics `op` label, the key of the part in a compute answer, the
    /// OpenAPI `operation_id`.
    pub const fn name(self) -> &'static str {
        match self {
            Op::Fk => "fk",
            Op::Jacobian => "jacobian",
            Op::InverseVelocity => "inverse_velocity",
            Op::Singularity => "singularity",
            Op::StaticTorque => "static_torque",
            Op::FrameVelocity => "frame_velocity",
            Op::JacobianDerivative => "jacobian_derivative",
            Op::Compute => "compute",
            Op::Ik => "ik",
            Op::Stream => "stream",
            Op::Upload => "upload",
            Op::List => "list",
            Op::Get => "get",
            Op::Delete => "delete",
        }
    }

    /// The last segment of the operation's HTTP path under `/v1/robots/{robot}/`
    /// (kinematics operations only).
    pub const fn http_segment(self) -> Option<&'static str> {
        match self {
            Op::Fk => Some("fk"),
            Op::Jacobian => Some("jacobian"),
            Op::InverseVelocity => Some("inverse-velocity"),
            Op::Singularity => Some("singularity"),
            Op::StaticTorque => Some("static-torque"),
            Op::FrameVelocity => Some("frame-velocity"),
            Op::JacobianDerivative => Some("jacobian-derivative"),
            Op::Compute => Some("compute"),
            Op::Ik => Some("ik"),
            Op::Stream | Op::Upload | Op::List | Op::Get | Op::Delete => None,
        }
    }

    /// The kinematics operation whose HTTP path ends in `segment`.
    pub fn from_http_segment(segment: &str) -> Option<Op> {
        Op::KINEMATICS
            .into_iter()
            .find(|op| op.http_segment() == Some(segment))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segments_and_names_round_trip() {
        for op in Op::KINEMATICS {
            let seg = op.http_segment().expect("a kinematics op has a path");
            assert_eq!(Op::from_http_segment(seg), Some(op));
            assert_eq!(seg.replace('-', "_"), op.name());
        }
        assert_eq!(Op::from_http_segment("nope"), None);
        assert_eq!(Op::from_http_segment("stream"), None);
    }
}
