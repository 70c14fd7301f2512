//! Small gRPC answers cut into DATA frames that h2 copies, so that a whole answer
//! leaves in one `writev`.
//!
//! h2 copies a DATA frame of fewer than 256 bytes into its write buffer; a larger one
//! it keeps aside, and it must write that one out before it can take another frame.
//! A unary answer of 256 bytes to a few KB — one configuration's FK of panda's three
//! tips is ~0.5 KB — therefore took two `writev`s (the payload, then the trailers),
//! and on loopback each `writev` also runs the peer's TCP receive path. Cut into
//! pieces below the threshold, the answer, its trailers and the answers of the other
//! streams ready at the same time are written together: one `writev` a call instead
//! of two (measured with `perf stat -e syscalls:sys_enter_writev` under
//! `kinserve-load --op fk --batch 1 --concurrency 32`). Larger frames pass as they
//! are: for them the copy would cost more than the system call.

use std::pin::Pin;
use std::task::{Context, Poll, ready};

use bytes::Bytes;
use http_body::{Body, Frame, SizeHint};

/// Largest DATA frame payload that h2 copies into its write buffer (bytes): its
/// chaining threshold (256) less one.
pub const COPIED_FRAME: usize = 255;

/// DATA frames up to this many bytes are cut into pieces of at most
/// [`COPIED_FRAME`] bytes (at most 8 pieces).
pub const SMALL_FRAME: usize = 8 * COPIED_FRAME;

/// A response body that passes `B`'s frames on, each DATA frame of
/// `COPIED_FRAME + 1 ..= SMALL_FRAME` bytes as pieces of at most [`COPIED_FRAME`]
/// bytes (views of the same buffer, not copies).
#[derive(Debug)]
pub struct SmallFrames<B> {
    inner: B,
    /// What is left of the frame being cut.
    rest: Bytes,
}

impl<B> SmallFrames<B> {
    pub fn new(inner: B) -> Self {
        Self {
            inner,
            rest: Bytes::new(),
        }
    }

    fn next_piece(&mut self) -> Frame<Bytes> {
        let n = self.rest.len().min(COPIED_FRAME);
        Frame::data(self.rest.split_to(n))
    }
}

impl<B> Body for SmallFrames<B>
where
    B: Body<Data = Bytes> + Unpin,
{
    type Data = Bytes;
    type Error = B::Error;

    fn poll_frame(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
    ) -> Poll<Option<Result<Frame<Bytes>, B::Error>>> {
        let this = self.get_mut();
        if !this.rest.is_empty() {
            return Poll::Ready(Some(Ok(this.next_piece())));
        }
        let frame = match ready!(Pin::new(&mut this.inner).poll_frame(cx)) {
            Some(Ok(frame)) => frame,
            other => return Poll::Ready(other),
        };
        Poll::Ready(Some(Ok(match frame.into_data() {
            Ok(data) if data.len() > COPIED_FRAME && data.len() <= SMALL_FRAME => {
                this.rest = data;
                this.next_piece()
            }
            Ok(data) => Frame::data(data),
            Err(frame) => frame,
        })))
    }

    fn is_end_stream(&self) -> bool {
        self.rest.is_empty() && self.inner.is_end_stream()
    }

    fn size_hint(&self) -> SizeHint {
        let inner = self.inner.size_hint();
        let rest = self.rest.len() as u64;
        let mut hint = SizeHint::new();
        hint.set_lower(inner.lower() + rest);
        if let Some(upper) = inner.upper() {
            hint.set_upper(upper + rest);
        }
        hint
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use http_body_util::{BodyExt, StreamBody};
    use std::convert::Infallible;

    /// The frames of `SmallFrames` over a body of `frames` (data, then trailers).
    async fn cut(frames: Vec<Vec<u8>>) -> (Vec<Vec<u8>>, bool) {
        let mut items: Vec<Result<Frame<Bytes>, Infallible>> = frames
            .into_iter()
            .map(|f| Ok(Frame::data(Bytes::from(f))))
            .collect();
        let mut trailers = http::HeaderMap::new();
        trailers.insert("grpc-status", http::HeaderValue::from_static("0"));
        items.push(Ok(Frame::trailers(trailers)));
        let mut body = SmallFrames::new(StreamBody::new(futures::stream::iter(items)));
        let mut data = Vec::new();
        let mut saw_trailers = false;
        while let Some(frame) = body.frame().await {
            let frame = frame.unwrap();
            assert!(!saw_trailers, "a frame after the trailers");
            match frame.into_data() {
                Ok(d) => data.push(d.to_vec()),
                Err(f) => saw_trailers = f.into_trailers().is_ok(),
            }
        }
        (data, saw_trailers)
    }

    fn bytes(n: usize, seed: u8) -> Vec<u8> {
        (0..n)
            .map(|i| (i as u8).wrapping_mul(31).wrapping_add(seed))
            .collect()
    }

    #[tokio::test]
    async fn small_frames_are_cut_below_the_copy_threshold_and_keep_their_bytes() {
        for n in [0, 1, 255, 256, 511, 512, 700, SMALL_FRAME - 1, SMALL_FRAME] {
            let head = bytes(40, 1);
            let frame = bytes(n, 2);
            let (out, trailers) = cut(vec![head.clone(), frame.clone()]).await;
            assert!(trailers, "n = {n}: trailers lost");
            assert_eq!(out[0], head, "n = {n}");
            assert_eq!(out[1..].concat(), frame, "n = {n}: bytes changed");
            assert!(out.iter().all(|f| f.len() <= COPIED_FRAME), "n = {n}");
            assert_eq!(out.len() - 1, n.div_ceil(COPIED_FRAME).max(1), "n = {n}");
        }
    }

    #[tokio::test]
    async fn large_frames_pass_whole() {
        for n in [SMALL_FRAME + 1, 64 << 10] {
            let frame = bytes(n, 3);
            let (out, trailers) = cut(vec![frame.clone(), bytes(300, 4)]).await;
            assert!(trailers);
            assert_eq!(
                out.len(),
                1 + 2,
                "n = {n}: the large frame whole, the small one cut"
            );
            assert_eq!(out[0], frame);
        }
    }
}
