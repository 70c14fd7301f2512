//! The protobuf answers' check: batch size and number of result values, FK's
//! counted in place without decoding its doubles.

use bytes::Buf;
use kinserve::api::grpc::pb;
use prost::Message;

use crate::h2_unary;

/// Batch size and number of result values of a protobuf answer (an HTTP body):
/// `fk` counted in place by [`fk_message_counts`], `compute` decoded as a
/// `ComputeResponse`.
pub(crate) fn count_proto(mut bytes: &[u8], fk: bool) -> Result<(u32, usize), String> {
    if fk {
        return fk_message_counts(&mut bytes);
    }
    let r = pb::ComputeResponse::decode(bytes).map_err(|e| e.to_string())?;
    Ok((r.batch_size, compute_values(&r)))
}

/// [`fk_message_counts`] of a gRPC-framed answer (one uncompressed message).
pub(crate) fn fk_answer_counts(buf: &mut impl Buf) -> Result<(u32, usize), String> {
    h2_unary::open_answer(buf)?;
    fk_message_counts(buf)
}

/// Batch size and number of poses values of a `ForwardKinematicsResponse`, read
/// without copying or decoding it: the fields it checks are read, every other field
/// skipped, the poses' packed doubles only counted (prost's per-element decode cost
/// the client more CPU than the server spends encoding). The count is checked as for
/// every other answer.
fn fk_message_counts(buf: &mut impl Buf) -> Result<(u32, usize), String> {
    use prost::encoding::{DecodeContext, WireType, decode_key, decode_varint, skip_field};
    let err = |e: prost::DecodeError| e.to_string();
    let (mut batch, mut bytes) = (0u32, 0usize);
    while buf.has_remaining() {
        let (tag, wire) = decode_key(buf).map_err(err)?;
        match (tag, wire) {
            (3, WireType::Varint) => {
                batch = u32::try_from(decode_varint(buf).map_err(err)?)
                    .map_err(|_| "batch_size past u32".to_string())?;
            }
            (6, WireType::LengthDelimited) => {
                let sub = decode_varint(buf).map_err(err)? as usize;
                if sub > buf.remaining() {
                    return Err(format!("fk of {sub} bytes in {}", buf.remaining()));
                }
                let mut fk = (&mut *buf).take(sub);
                while fk.has_remaining() {
                    let (tag, wire) = decode_key(&mut fk).map_err(err)?;
                    if (tag, wire) == (2, WireType::LengthDelimited) {
                        let n = decode_varint(&mut fk).map_err(err)? as usize;
                        if n > fk.remaining() || !n.is_multiple_of(8) {
                            return Err(format!("{n} bytes of packed doubles"));
                        }
                        bytes += n;
                        fk.advance(n);
                    } else {
                        skip_field(wire, tag, &mut fk, DecodeContext::default()).map_err(err)?;
                    }
                }
            }
            _ => skip_field(wire, tag, buf, DecodeContext::default()).map_err(err)?,
        }
    }
    Ok((batch, bytes / 8))
}

/// Number of result values of every part of a `ComputeResponse`.
pub(crate) fn compute_values(r: &pb::ComputeResponse) -> usize {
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

#[cfg(test)]
mod tests {
    use super::*;
    use bytes::Bytes;
    use kinserve::api::grpc_bulk;

    #[test]
    fn fk_answers_are_counted_in_place_from_any_split() {
        let answer = pb::ForwardKinematicsResponse {
            robot: "panda".into(),
            robot_id: "sha256:ab".into(),
            batch_size: 3,
            batched: true,
            dof: 8,
            fk: Some(pb::FkResult {
                frames: vec!["a".into(), "b".into()],
                poses: (0..96).map(f64::from).collect(),
                ..Default::default()
            }),
            ..Default::default()
        };
        let framed = grpc_bulk::frame_message(&answer).expect("small");
        for cut in 0..=framed.len() {
            let mut data = h2_unary::Chunks::default();
            data.push(framed.slice(..cut));
            data.push(framed.slice(cut..));
            assert_eq!(fk_answer_counts(&mut data), Ok((3, 96)), "cut at {cut}");
        }
        let counts = |b: &[u8]| fk_answer_counts(&mut Bytes::copy_from_slice(b));
        // Truncated, compressed, or poses that are not whole doubles.
        assert!(counts(&framed[..framed.len() - 1]).is_err());
        assert!(counts(&framed[..3]).is_err());
        let mut compressed = framed.to_vec();
        compressed[0] = 1;
        assert!(counts(&compressed).is_err());
        // batch_size 1, then fk { poses: 12 bytes }.
        let mut odd = vec![0, 0, 0, 0, 18, 0x18, 1, 0x32, 14, 0x12, 12];
        odd.extend_from_slice(&[0; 12]);
        assert!(counts(&odd).is_err());
        odd[10] = 8;
        odd[8] = 10;
        odd[4] = 14;
        odd.truncate(5 + 14);
        assert_eq!(counts(&odd), Ok((1, 1)));
        // The HTTP protobuf body: the same message without the prefix.
        assert_eq!(count_proto(&odd[5..], true), Ok((1, 1)));
        // An empty answer: no poses.
        assert_eq!(
            counts(
                &grpc_bulk::frame_message(&pb::ForwardKinematicsResponse::default())
                    .expect("small")
            ),
            Ok((0, 0))
        );
    }

    #[test]
    fn compute_answers_count_every_part() {
        let r = pb::ComputeResponse {
            batch_size: 2,
            fk: Some(pb::FkResult {
                poses: vec![0.0; 32],
                ..Default::default()
            }),
            static_torque: Some(pb::StaticTorqueResult {
                torque: vec![0.0; 14],
                ..Default::default()
            }),
            frame_velocity: Some(pb::FrameVelocityResult {
                twists: vec![0.0; 12],
                ..Default::default()
            }),
            jacobian_derivative: Some(pb::JacobianDerivativeResult {
                jacobian_derivatives: vec![0.0; 84],
                drift: vec![0.0; 12],
                ..Default::default()
            }),
            ..Default::default()
        };
        assert_eq!(compute_values(&r), 46 + 12 + 96);
        assert_eq!(count_proto(&r.encode_to_vec(), false), Ok((2, 154)));
        assert!(count_proto(&[0xff], false).is_err());
    }
}
