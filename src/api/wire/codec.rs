//! The gRPC codec: prost's, except that
//!
//! * a request that does not decode is INVALID_ARGUMENT (the client sent a malformed
//!   message) instead of tonic-prost's INTERNAL, which kinserve reserves for its own
//!   failures;
//! * the bulk answers (`ForwardKinematicsResponse`, `JacobianResponse`) are encoded
//!   by [`WireMessage::encode_bulk`], byte for byte what prost writes, but with the packed doubles
//!   copied at once instead of prost's per-element writes (the largest cost of a
//!   batched FK answer after the kinematics), or split off to be sent without a copy
//!   ([`SplitAnswer`], for `grpc_bulk`);
//! * the requests' joint values (`q`, field 2 of every batched request) are decoded
//!   by [`decode_with_bulk_q`]: the packed doubles converted in blocks instead of
//!   prost's one `get_f64_le` each (7 % of a batched FK server's CPU).

use prost::Message;
use prost::bytes::{Buf, BufMut};
use prost::encoding::{self, WireType};
use tonic::Status;
use tonic::codec::{BufferSettings, Codec, DecodeBuf, Decoder, EncodeBuf, Encoder};
use tonic_prost::{ProstCodec, ProstDecoder, ProstEncoder};

use super::pb;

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
    T: WireMessage,
    U: WireMessage,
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

impl<U: WireMessage> Decoder for ArgDecoder<U> {
    type Item = U;
    type Error = Status;

    fn decode(&mut self, buf: &mut DecodeBuf<'_>) -> Result<Option<U>, Status> {
        if U::BULK_Q {
            return decode_with_bulk_q::<U>(buf)
                .map(Some)
                .map_err(|e| Status::invalid_argument(format!("malformed protobuf message: {e}")));
        }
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

/// What the codec knows of a message beyond prost: where a request keeps its joint
/// values (decoded in blocks by [`decode_with_bulk_q`]) and whether an answer has a
/// bulk encoding ([`WireMessage::encode_bulk`]). Implemented for every message of the
/// kinserve RPCs (the generated services' codec requires it, so a new RPC message
/// without it does not compile).
pub trait WireMessage: Message + Default + Send + 'static {
    /// True when [`WireMessage::bulk_q`] is `Some`.
    const BULK_Q: bool = false;

    /// `q` (field 2, packed doubles), for the requests that carry joint values.
    fn bulk_q(&mut self) -> Option<&mut Vec<f64>> {
        None
    }

    /// Writes the message exactly as prost would, when it is one of the bulk answers
    /// (the packed doubles copied at once); false (nothing written) otherwise.
    fn encode_bulk<B: BufMut>(&self, _buf: &mut B) -> bool {
        false
    }
}

macro_rules! plain_messages {
    ($($t:ident),* $(,)?) => { $(impl WireMessage for pb::$t {})* };
}

macro_rules! joint_value_requests {
    ($($t:ident),* $(,)?) => {
        $(impl WireMessage for pb::$t {
            const BULK_Q: bool = true;
            fn bulk_q(&mut self) -> Option<&mut Vec<f64>> {
                Some(&mut self.q)
            }
        })*
    };
}

plain_messages!(
    UploadRequest,
    UploadResponse,
    ListRequest,
    ListResponse,
    GetRequest,
    GetResponse,
    DeleteRequest,
    DeleteResponse,
    InverseVelocityRequest,
    InverseVelocityResponse,
    SingularityRequest,
    SingularityResponse,
    StaticTorqueRequest,
    StaticTorqueResponse,
    ComputeResponse,
    StreamResponse,
    InverseKinematicsRequest,
    InverseKinematicsResponse,
    FrameVelocityResponse,
    JacobianDerivativeResponse,
);

joint_value_requests!(
    ForwardKinematicsRequest,
    JacobianRequest,
    ComputeRequest,
    StreamRequest,
    FrameVelocityRequest,
    JacobianDerivativeRequest,
);

impl WireMessage for pb::ForwardKinematicsResponse {
    fn encode_bulk<B: BufMut>(&self, buf: &mut B) -> bool {
        fk_head(self, buf);
        packed_values(self.fk.as_ref().map_or(&[][..], |f| &f.poses), buf);
        true
    }
}

impl WireMessage for pb::JacobianResponse {
    fn encode_bulk<B: BufMut>(&self, buf: &mut B) -> bool {
        jacobian_head(self, buf);
        packed_values(
            self.jacobian.as_ref().map_or(&[][..], |j| &j.jacobians),
            buf,
        );
        true
    }
}

/// Decodes a request: by [`decode_with_bulk_q`] when `U` carries joint values,
/// otherwise by prost (the gRPC codec and the HTTP protobuf bodies both use this).
pub fn decode_request<U: WireMessage>(buf: &mut impl Buf) -> Result<U, String> {
    if U::BULK_Q {
        decode_with_bulk_q(buf)
    } else {
        U::decode(buf).map_err(|e| e.to_string())
    }
}

/// Decodes `U` as prost does (the same fields, unknown ones skipped, repeated
/// occurrences of `q` appended, packed or not), except that a packed `q` is
/// converted in blocks.
pub fn decode_with_bulk_q<U: WireMessage>(buf: &mut impl Buf) -> Result<U, String> {
    let mut msg = U::default();
    let ctx = encoding::DecodeContext::default();
    while buf.has_remaining() {
        let (tag, wire_type) = encoding::decode_key(buf).map_err(|e| e.to_string())?;
        if tag == 2
            && wire_type == WireType::LengthDelimited
            && let Some(q) = msg.bulk_q()
        {
            merge_packed_doubles(q, buf).map_err(|e| {
                // prost's wording, with the field's path.
                let name = std::any::type_name::<U>().rsplit("::").next().unwrap_or("");
                format!("failed to decode Protobuf message: {name}.q: {e}")
            })?;
            continue;
        }
        msg.merge_field(tag, wire_type, buf, ctx.clone())
            .map_err(|e| e.to_string())?;
    }
    Ok(msg)
}

/// Appends a packed-double field's values (the buffer is just after its key).
fn merge_packed_doubles(out: &mut Vec<f64>, buf: &mut impl Buf) -> Result<(), String> {
    let len = encoding::decode_varint(buf).map_err(|e| e.to_string())?;
    if len > buf.remaining() as u64 {
        return Err(format!(
            "packed doubles of {len} bytes but {} left in the message",
            buf.remaining()
        ));
    }
    if len % 8 != 0 {
        return Err(format!(
            "packed doubles of {len} bytes, not a multiple of 8"
        ));
    }
    let mut left = len as usize;
    out.reserve(left / 8);
    while left > 0 {
        let whole = buf.chunk().len().min(left) / 8 * 8;
        if whole == 0 {
            // A value split between two chunks of the buffer.
            out.push(buf.get_f64_le());
            left -= 8;
            continue;
        }
        out.extend(
            buf.chunk()[..whole]
                .chunks_exact(8)
                .map(|b| <[u8; 8]>::try_from(b).map_or(f64::NAN, f64::from_le_bytes)),
        );
        buf.advance(whole);
        left -= whole;
    }
    Ok(())
}

/// A [`ProstEncoder`] that writes the bulk answers with [`WireMessage::encode_bulk`].
#[derive(Debug)]
pub struct BulkEncoder<T>(ProstEncoder<T>);

impl<T: WireMessage> Encoder for BulkEncoder<T> {
    type Item = T;
    type Error = Status;

    fn encode(&mut self, item: T, buf: &mut EncodeBuf<'_>) -> Result<(), Status> {
        // The whole message at once: tonic's buffer starts at 8 KiB, and growing it by
        // doubling to a batch's answer copies it over and over (mimalloc's realloc
        // copies; glibc's remaps the large ones, which hid this before).
        buf.reserve(item.encoded_len());
        if item.encode_bulk(buf) {
            return Ok(());
        }
        self.0.encode(item, buf)
    }

    fn buffer_settings(&self) -> BufferSettings {
        self.0.buffer_settings()
    }
}

/// A bulk answer cut where its packed doubles begin (the last bytes of the
/// message): `head` holds every byte before them, `values` the doubles, so that
/// `head` + the values little-endian is exactly what [`WireMessage::encode_bulk`] (and prost)
/// writes. For sending the values without copying them (`grpc_bulk`).
#[derive(Debug)]
pub struct SplitAnswer {
    pub head: Vec<u8>,
    pub values: Vec<f64>,
}

impl SplitAnswer {
    /// Length of the whole message, in bytes.
    pub fn len(&self) -> usize {
        self.head.len() + 8 * self.values.len()
    }

    /// True for an empty message (all fields at their defaults).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// [`SplitAnswer`] of a `ForwardKinematicsResponse`. An answer that reports joint
/// values outside their limits (fields 7 and 8, after the poses) or has poses in
/// another format (FkResult field 3) is encoded whole, as prost does, with no split
/// values.
pub fn split_fk(r: pb::ForwardKinematicsResponse) -> SplitAnswer {
    // Fields after the poses (7, 8; FkResult's 3, 4): encoded whole.
    let xyzquat =
        r.fk.as_ref()
            .is_some_and(|f| f.pose_format != 0 || !f.relative_to.is_empty());
    if xyzquat || !r.out_of_limits.is_empty() || r.out_of_limits_total != 0 {
        return SplitAnswer {
            head: r.encode_to_vec(),
            values: Vec::new(),
        };
    }
    let mut head = Vec::with_capacity(256);
    fk_head(&r, &mut head);
    let values = r.fk.map(|f| f.poses).unwrap_or_default();
    SplitAnswer { head, values }
}

/// [`SplitAnswer`] of a `JacobianResponse` (whole when it reports joint values
/// outside their limits, as [`split_fk`]).
pub fn split_jacobian(r: pb::JacobianResponse) -> SplitAnswer {
    if !r.out_of_limits.is_empty() || r.out_of_limits_total != 0 {
        return SplitAnswer {
            head: r.encode_to_vec(),
            values: Vec::new(),
        };
    }
    let mut head = Vec::with_capacity(512);
    jacobian_head(&r, &mut head);
    let values = r.jacobian.map(|j| j.jacobians).unwrap_or_default();
    SplitAnswer { head, values }
}

/// Every byte of an FK answer before the values of its poses, which end the message
/// (field 2 of field 6, the last of each).
fn fk_head(r: &pb::ForwardKinematicsResponse, buf: &mut impl BufMut) {
    head_fields(&r.robot, &r.robot_id, r.batch_size, r.batched, r.dof, buf);
    if let Some(fk) = &r.fk {
        let body = encoding::string::encoded_len_repeated(1, &fk.frames) + packed_len(2, &fk.poses);
        encoding::encode_key(6, WireType::LengthDelimited, buf);
        encoding::encode_varint(body as u64, buf);
        encoding::string::encode_repeated(1, &fk.frames, buf);
        if !fk.poses.is_empty() {
            packed_key(2, &fk.poses, buf);
        }
    }
}

/// Every byte of a Jacobian answer before the values of its Jacobians, which end the
/// message (field 5 of field 6, the last of each).
fn jacobian_head(r: &pb::JacobianResponse, buf: &mut impl BufMut) {
    head_fields(&r.robot, &r.robot_id, r.batch_size, r.batched, r.dof, buf);
    if let Some(j) = &r.jacobian {
        encoding::encode_key(6, WireType::LengthDelimited, buf);
        encoding::encode_varint(jacobian_fields_len(j) as u64, buf);
        if !j.frame.is_empty() {
            encoding::string::encode(1, &j.frame, buf);
        }
        if j.reference != 0 {
            encoding::int32::encode(2, &j.reference, buf);
        }
        encoding::string::encode_repeated(3, &j.rows, buf);
        encoding::string::encode_repeated(4, &j.columns, buf);
        // Field 6 before field 5: the values must end the message.
        if !j.reference_frame.is_empty() {
            encoding::string::encode(6, &j.reference_frame, buf);
        }
        if !j.jacobians.is_empty() {
            packed_key(5, &j.jacobians, buf);
        }
    }
}

/// Fields 1–5 shared by the bulk answers: robot, robot_id, batch_size, batched, dof.
fn head_fields(
    robot: &String,
    id: &String,
    batch: u32,
    batched: bool,
    dof: u32,
    buf: &mut impl BufMut,
) {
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
    let reference_frame = if j.reference_frame.is_empty() {
        0
    } else {
        encoding::string::encoded_len(6, &j.reference_frame)
    };
    frame
        + reference
        + reference_frame
        + encoding::string::encoded_len_repeated(3, &j.rows)
        + encoding::string::encoded_len_repeated(4, &j.columns)
        + packed_len(5, &j.jacobians)
}

/// Length of a packed `repeated double` field (0 when empty: not written).
fn packed_len(tag: u32, v: &[f64]) -> usize {
    if v.is_empty() {
        0
    } else {
        encoding::key_len(tag) + encoding::encoded_len_varint(8 * v.len() as u64) + 8 * v.len()
    }
}

/// The key and byte length of a non-empty packed `repeated double`.
fn packed_key(tag: u32, v: &[f64], buf: &mut impl BufMut) {
    encoding::encode_key(tag, WireType::LengthDelimited, buf);
    encoding::encode_varint(8 * v.len() as u64, buf);
}

/// The values of a packed `repeated double`, little-endian, copied into the buffer at
/// once (a block at a time on a big-endian machine; prost writes them one by one).
fn packed_values(v: &[f64], buf: &mut impl BufMut) {
    if cfg!(target_endian = "little") {
        // The doubles' own bytes are their wire form.
        return buf.put_slice(bytemuck::cast_slice(v));
    }
    let mut block = [0u8; 8 * 512];
    for chunk in v.chunks(512) {
        for (dst, x) in block.chunks_exact_mut(8).zip(chunk) {
            dst.copy_from_slice(&x.to_le_bytes());
        }
        buf.put_slice(&block[..8 * chunk.len()]);
    }
}

/// The values of a [`SplitAnswer`] as the bytes of a packed field, without a copy on
/// a little-endian machine (a copy on a big-endian one).
pub fn le_bytes(values: Vec<f64>) -> bytes::Bytes {
    /// Owns the doubles while the bytes are in use.
    struct LeDoubles(Vec<f64>);
    impl AsRef<[u8]> for LeDoubles {
        fn as_ref(&self) -> &[u8] {
            bytemuck::cast_slice(&self.0)
        }
    }
    if cfg!(target_endian = "little") {
        bytes::Bytes::from_owner(LeDoubles(values))
    } else {
        let mut out = Vec::with_capacity(8 * values.len());
        packed_values(&values, &mut out);
        bytes::Bytes::from(out)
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
                ..Default::default()
            }),
            ..Default::default()
        }
    }

    fn same_as_prost<M: WireMessage + std::fmt::Debug>(m: &M) {
        let mut ours = Vec::new();
        assert!(m.encode_bulk(&mut ours));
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
                ..Default::default()
            }),
            ..Default::default()
        };
        same_as_prost(&jac(1, "tip", many[..42 * 3].to_vec()));
        same_as_prost(&jac(2, "tip", many[..42].to_vec()));
        same_as_prost(&jac(0, "", vec![]));
        // Axes of a named frame: field 6 is written before field 5 (the values end the
        // message), so the bytes are prost's reordered; the message decodes the same.
        let mut named = jac(3, "tip", many[..42].to_vec());
        if let Some(j) = named.jacobian.as_mut() {
            j.reference_frame = "panda_link0".into();
        }
        let mut ours = Vec::new();
        assert!(named.encode_bulk(&mut ours));
        assert_eq!(ours.len(), named.encode_to_vec().len());
        assert_eq!(
            pb::JacobianResponse::decode(ours.as_slice()).expect("decodes"),
            named
        );
        same_as_prost(&pb::JacobianResponse::default());
    }

    /// `BULK_Q` says what `bulk_q` does, for the joint-value requests and the others.
    #[test]
    fn bulk_q_flag_matches_the_field() {
        fn agrees<M: WireMessage>() {
            assert_eq!(M::BULK_Q, M::default().bulk_q().is_some());
        }
        agrees::<pb::ForwardKinematicsRequest>();
        agrees::<pb::JacobianRequest>();
        agrees::<pb::ComputeRequest>();
        agrees::<pb::StreamRequest>();
        agrees::<pb::UploadRequest>();
        agrees::<pb::SingularityRequest>();
    }

    #[test]
    fn other_messages_are_left_to_prost() {
        let mut buf = Vec::new();
        assert!(!pb::SingularityResponse::default().encode_bulk(&mut buf));
        assert!(buf.is_empty());
    }

    /// Decodes `bytes` both ways, also with the buffer split in two chunks at every
    /// eighth offset (values split between chunks).
    fn same_decode<U: WireMessage + PartialEq + std::fmt::Debug>(bytes: &[u8]) {
        let want = U::decode(bytes).map_err(|e| e.to_string());
        let got = decode_with_bulk_q::<U>(&mut &bytes[..]);
        match (&want, &got) {
            (Ok(w), Ok(g)) => assert_eq!(w, g),
            (Err(_), Err(_)) => {}
            _ => panic!("prost {want:?}, bulk {got:?}"),
        }
        for cut in (0..bytes.len()).step_by(8.max(bytes.len() / 64)) {
            let mut split = (&bytes[..cut]).chain(&bytes[cut..]);
            let got = decode_with_bulk_q::<U>(&mut split);
            assert_eq!(want.is_ok(), got.is_ok(), "cut at {cut}");
            if let (Ok(w), Ok(g)) = (&want, &got) {
                assert_eq!(w, g, "cut at {cut}");
            }
        }
    }

    /// The same messages as prost's decoder, packed or not, repeated, with unknown
    /// fields, and the same refusals (truncated, odd lengths).
    #[test]
    fn bulk_q_decodes_as_prost_does() {
        let q: Vec<f64> = (0..8 * 1000).map(|i| (i as f64 * 0.11).cos()).collect();
        let fk = pb::ForwardKinematicsRequest {
            robot: "panda".into(),
            q: q.clone(),
            batch_size: 1000,
            frames: vec!["panda_link8".into()],
            ..Default::default()
        };
        let bytes = fk.encode_to_vec();
        assert!(pb::ForwardKinematicsRequest::default().bulk_q().is_some());
        same_decode::<pb::ForwardKinematicsRequest>(&bytes);
        same_decode::<pb::ForwardKinematicsRequest>(&[]);
        // q twice (appended), an unknown varint field 9, and q unpacked (fixed64 each).
        let mut more = bytes.clone();
        more.extend(
            pb::ForwardKinematicsRequest {
                q: vec![1.5, -2.0],
                ..Default::default()
            }
            .encode_to_vec(),
        );
        // An unknown varint field (99: key 99 << 3 = 792, varint 0x98 0x06), skipped.
        more.extend([0x98, 0x06, 150, 1]);
        for v in [3.25f64, -0.0] {
            more.push((2 << 3) | 1);
            more.extend(v.to_le_bytes());
        }
        same_decode::<pb::ForwardKinematicsRequest>(&more);
        let decoded =
            decode_with_bulk_q::<pb::ForwardKinematicsRequest>(&mut &more[..]).expect("decodes");
        assert_eq!(decoded.q.len(), q.len() + 4);
        // Truncated anywhere, and a packed length that is not a multiple of 8.
        for end in [1, 3, 20, bytes.len() / 2, bytes.len() - 1] {
            same_decode::<pb::ForwardKinematicsRequest>(&bytes[..end]);
        }
        let odd = [(2 << 3) | 2, 12, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0];
        same_decode::<pb::ForwardKinematicsRequest>(&odd);
        assert!(decode_with_bulk_q::<pb::ForwardKinematicsRequest>(&mut &odd[..]).is_err());
        // The other requests with joint values.
        same_decode::<pb::JacobianRequest>(
            &pb::JacobianRequest {
                robot: "ur5e".into(),
                q: q[..60].to_vec(),
                batch_size: 10,
                point: vec![0.0, 0.1, 0.2],
                ..Default::default()
            }
            .encode_to_vec(),
        );
        same_decode::<pb::ComputeRequest>(
            &pb::ComputeRequest {
                robot: "ur5e".into(),
                q: q[..6].to_vec(),
                fk: Some(pb::FkOptions::default()),
                ..Default::default()
            }
            .encode_to_vec(),
        );
        same_decode::<pb::StreamRequest>(
            &pb::StreamRequest {
                q: q[..12].to_vec(),
                batch_size: 2,
                ..Default::default()
            }
            .encode_to_vec(),
        );
        assert!(pb::UploadRequest::default().bulk_q().is_none());
    }
}
