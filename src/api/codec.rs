//! The gRPC codec: prost's, except that
//!
//! * a request that does not decode is INVALID_ARGUMENT (the client sent a malformed
//!   message) instead of tonic-prost's INTERNAL, which kinserve reserves for its own
//!   failures;
//! * the bulk answers (`ForwardKinematicsResponse`, `JacobianResponse`) are encoded
//!   by [`encode_bulk`], byte for byte what prost writes, but with the packed doubles
//!   copied in blocks instead of prost's per-element writes (the largest cost of a
//!   batched FK answer after the kinematics).

use std::any::Any;

use prost::Message;
use prost::bytes::BufMut;
use prost::encoding::{self, WireType};
use tonic::Status;
use tonic::codec::{BufferSettings, Codec, DecodeBuf, Decoder, EncodeBuf, Encoder};
use tonic_prost::{ProstCodec, ProstDecoder, ProstEncoder};

use super::grpc::pb;

/// [`ProstCodec`] with decode errors mapped to INVALID_ARGUMENT.
#[derive(Debug)]
pub struct KinCodec<T, U>(ProstCodec<T, U>);

impl<T, U> Default for KinCodec<T, U> {
    fn default() -> Self {
        Self(ProstCodec::default())
    }
}

impl<T, U> Codec for KinCodec<T, U>
where
    T: Message + Send + 'static,
    U: Message + Default + Send + 'static,
{
    type Encode = T;
    type Decode = U;
    type Encoder = BulkEncoder<T>;
    type Decoder = ArgDecoder<U>;

    fn encoder(&mut self) -> Self::Encoder {
        BulkEncoder(self.0.encoder())
    }

    fn decoder(&mut self) -> Self::Decoder {
        ArgDecoder(self.0.decoder())
    }
}

/// A [`ProstDecoder`] whose decode errors are INVALID_ARGUMENT.
#[derive(Debug)]
pub struct ArgDecoder<U>(ProstDecoder<U>);

impl<U: Message + Default> Decoder for ArgDecoder<U> {
    type Item = U;
    type Error = Status;

    fn decode(&mut self, buf: &mut DecodeBuf<'_>) -> Result<Option<U>, Status> {
        self.0.decode(buf).map_err(|s| {
            if s.code() == tonic::Code::Internal {
                Status::invalid_argument(format!("malformed protobuf message: {}", s.message()))
            } else {
                s
            }
        })
    }

    fn buffer_settings(&self) -> BufferSettings {
        self.0.buffer_settings()
    }
}

/// A [`ProstEncoder`] that writes the bulk answers with [`encode_bulk`].
#[derive(Debug)]
pub struct BulkEncoder<T>(ProstEncoder<T>);

impl<T: Message + 'static> Encoder for BulkEncoder<T> {
    type Item = T;
    type Error = Status;

    fn encode(&mut self, item: T, buf: &mut EncodeBuf<'_>) -> Result<(), Status> {
        if encode_bulk(&item as &dyn Any, buf) {
            return Ok(());
        }
        self.0.encode(item, buf)
    }

    fn buffer_settings(&self) -> BufferSettings {
        self.0.buffer_settings()
    }
}

/// Encodes `msg` when it is one of the bulk answers, exactly as prost would (fields
/// in tag order, defaults skipped); false for any other message.
pub fn encode_bulk(msg: &dyn Any, buf: &mut impl BufMut) -> bool {
    if let Some(r) = msg.downcast_ref::<pb::ForwardKinematicsResponse>() {
        head(&r.robot, &r.robot_id, r.batch_size, r.batched, r.dof, buf);
        if let Some(fk) = &r.fk {
            let body =
                encoding::string::encoded_len_repeated(1, &fk.frames) + packed_len(2, &fk.poses);
            encoding::encode_key(6, WireType::LengthDelimited, buf);
            encoding::encode_varint(body as u64, buf);
            encoding::string::encode_repeated(1, &fk.frames, buf);
            packed(2, &fk.poses, buf);
        }
        return true;
    }
    if let Some(r) = msg.downcast_ref::<pb::JacobianResponse>() {
        head(&r.robot, &r.robot_id, r.batch_size, r.batched, r.dof, buf);
        if let Some(j) = &r.jacobian {
            let body = jacobian_fields_len(j);
            encoding::encode_key(6, WireType::LengthDelimited, buf);
            encoding::encode_varint(body as u64, buf);
            jacobian_fields(j, buf);
        }
        return true;
    }
    false
}

/// Fields 1–5 shared by the bulk answers: robot, robot_id, batch_size, batched, dof.
fn head(robot: &String, id: &String, batch: u32, batched: bool, dof: u32, buf: &mut impl BufMut) {
    if !robot.is_empty() {
        encoding::string::encode(1, robot, buf);
    }
    if !id.is_empty() {
        encoding::string::encode(2, id, buf);
    }
    if batch != 0 {
        encoding::uint32::encode(3, &batch, buf);
    }
    if batched {
        encoding::bool::encode(4, &batched, buf);
    }
    if dof != 0 {
        encoding::uint32::encode(5, &dof, buf);
    }
}

fn jacobian_fields_len(j: &pb::JacobianResult) -> usize {
    let frame = if j.frame.is_empty() {
        0
    } else {
        encoding::string::encoded_len(1, &j.frame)
    };
    let reference = if j.reference == 0 {
        0
    } else {
        encoding::int32::encoded_len(2, &j.reference)
    };
    frame
        + reference
        + encoding::string::encoded_len_repeated(3, &j.rows)
        + encoding::string::encoded_len_repeated(4, &j.columns)
        + packed_len(5, &j.jacobians)
}

fn jacobian_fields(j: &pb::JacobianResult, buf: &mut impl BufMut) {
    if !j.frame.is_empty() {
        encoding::string::encode(1, &j.frame, buf);
    }
    if j.reference != 0 {
        encoding::int32::encode(2, &j.reference, buf);
    }
    encoding::string::encode_repeated(3, &j.rows, buf);
    encoding::string::encode_repeated(4, &j.columns, buf);
    packed(5, &j.jacobians, buf);
}

/// Length of a packed `repeated double` field (0 when empty: not written).
fn packed_len(tag: u32, v: &[f64]) -> usize {
    if v.is_empty() {
        0
    } else {
        encoding::key_len(tag) + encoding::encoded_len_varint(8 * v.len() as u64) + 8 * v.len()
    }
}

/// A packed `repeated double`: key, byte length, the values little-endian, copied
/// into the buffer a block at a time.
fn packed(tag: u32, v: &[f64], buf: &mut impl BufMut) {
    if v.is_empty() {
        return;
    }
    encoding::encode_key(tag, WireType::LengthDelimited, buf);
    encoding::encode_varint(8 * v.len() as u64, buf);
    let mut block = [0u8; 8 * 512];
    for chunk in v.chunks(512) {
        for (dst, x) in block.chunks_exact_mut(8).zip(chunk) {
            dst.copy_from_slice(&x.to_le_bytes());
        }
        buf.put_slice(&block[..8 * chunk.len()]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fk(
        robot: &str,
        frames: &[&str],
        poses: Vec<f64>,
        with: bool,
    ) -> pb::ForwardKinematicsResponse {
        pb::ForwardKinematicsResponse {
            robot: robot.into(),
            robot_id: if robot.is_empty() {
                String::new()
            } else {
                "sha256:ab".into()
            },
            batch_size: (poses.len() / 16) as u32,
            batched: poses.len() > 16,
            dof: 7,
            fk: with.then(|| pb::FkResult {
                frames: frames.iter().map(|f| f.to_string()).collect(),
                poses,
            }),
        }
    }

    fn same_as_prost<M: Message + std::fmt::Debug + 'static>(m: &M) {
        let mut ours = Vec::new();
        assert!(encode_bulk(m as &dyn Any, &mut ours));
        assert_eq!(ours, m.encode_to_vec(), "{m:?}");
    }

    /// Byte for byte what prost writes, for answers big and small, with defaults
    /// (skipped fields), without the result part, with special values.
    #[test]
    fn bulk_answers_encode_as_prost_does() {
        let many: Vec<f64> = (0..16 * 1000)
            .map(|i| (i as f64 * 0.37).sin() * 1e3)
            .collect();
        same_as_prost(&fk("panda", &["panda_link8"], many.clone(), true));
        same_as_prost(&fk("", &[], vec![], true));
        same_as_prost(&fk("x", &["a", "b"], vec![], false));
        same_as_prost(&fk(
            "ur5e",
            &["tool0"],
            vec![-0.0, f64::MIN_POSITIVE, 1e300, 1.0],
            true,
        ));
        same_as_prost(&pb::ForwardKinematicsResponse::default());
        let jac = |reference: i32, frame: &str, values: Vec<f64>| pb::JacobianResponse {
            robot: "panda".into(),
            robot_id: "sha256:cd".into(),
            batch_size: 3,
            batched: true,
            dof: 7,
            jacobian: Some(pb::JacobianResult {
                frame: frame.into(),
                reference,
                rows: vec!["wx".into(), "vz".into()],
                columns: (0..7).map(|i| format!("j{i}")).collect(),
                jacobians: values,
            }),
        };
        same_as_prost(&jac(1, "tip", many[..42 * 3].to_vec()));
        same_as_prost(&jac(2, "tip", many[..42].to_vec()));
        same_as_prost(&jac(0, "", vec![]));
        same_as_prost(&pb::JacobianResponse::default());
    }

    #[test]
    fn other_messages_are_left_to_prost() {
        let mut buf = Vec::new();
        assert!(!encode_bulk(
            &pb::SingularityResponse::default() as &dyn Any,
            &mut buf
        ));
        assert!(buf.is_empty());
    }
}
