//! 413 answers that an ordinary HTTP client gets to read.
//!
//! A body past the limit used to be refused once the limit was read, and the
//! connection closed with the rest of the body unread. Closing a socket with unread
//! data makes the kernel send a reset, so a client still writing its body (reqwest,
//! curl, Python's requests: every client that writes the whole body before it reads)
//! saw "broken pipe" or "connection reset" instead of the 413.
//!
//! This layer refuses a request whose `Content-Length` already says it is too large
//! before any handler runs, and reads and discards the body first — up to
//! [`DRAIN_MAX_BYTES`] and [`DRAIN_MAX_TIME`], without keeping it — so that the
//! client finishes writing and reads the answer. The answer says
//! `Connection: close`: the client opens a new connection for its next request.
//! A body larger than the drain bound, or one still arriving after the time bound,
//! gets the answer and the connection closed without more reading (the old
//! behaviour, for clients that send gigabytes). A chunked body without
//! `Content-Length` is refused by the body limit where it is read, as before.

use std::time::Duration;

use axum::body::Body;
use axum::extract::{Request, State};
use axum::http::{HeaderValue, header};
use axum::middleware::Next;
use axum::response::Response;
use http_body_util::BodyExt;

/// Most bytes of an oversized body read and discarded before the 413.
pub const DRAIN_MAX_BYTES: u64 = 256 * 1024 * 1024;

/// Longest time spent reading an oversized body before the 413.
pub const DRAIN_MAX_TIME: Duration = Duration::from_secs(10);

/// The layer's settings: the body limit, and the answer to give (the transport's
/// own error body), from the declared length and the limit.
#[derive(Clone, Copy)]
pub struct Oversize {
    /// Largest body accepted (bytes).
    pub limit: usize,
    /// The 413 answer for a declared length over the limit.
    pub answer: fn(declared: u64, limit: usize) -> Response,
}

/// The declared `Content-Length`, when it is one number.
fn declared_length(req: &Request) -> Option<u64> {
    req.headers()
        .get(header::CONTENT_LENGTH)?
        .to_str()
        .ok()?
        .trim()
        .parse()
        .ok()
}

/// Reads and drops `body` until it ends, fails, passes `max_bytes` or `max_time`.
/// Returns the bytes read.
async fn drain(body: Body, max_bytes: u64, max_time: Duration) -> u64 {
    let mut body = body;
    let mut read = 0u64;
    let _ = tokio::time::timeout(max_time, async {
        while read <= max_bytes {
            match body.frame().await {
                Some(Ok(frame)) => {
                    if let Some(data) = frame.data_ref() {
                        read += data.len() as u64;
                    }
                }
                _ => break,
            }
        }
    })
    .await;
    read
}

/// The middleware (`axum::middleware::from_fn_with_state(Oversize { .. }, refuse)`).
pub async fn refuse(State(o): State<Oversize>, req: Request, next: Next) -> Response {
    let Some(declared) = declared_length(&req).filter(|&n| n > o.limit as u64) else {
        return next.run(req).await;
    };
    if declared <= DRAIN_MAX_BYTES {
        drain(req.into_body(), DRAIN_MAX_BYTES, DRAIN_MAX_TIME).await;
    }
    let mut resp = (o.answer)(declared, o.limit);
    resp.headers_mut()
        .insert(header::CONNECTION, HeaderValue::from_static("close"));
    resp
}

#[cfg(test)]
mod tests {
    use super::*;
    use axum::Router;
    use axum::http::StatusCode;
    use axum::response::IntoResponse;
    use axum::routing::post;
    use bytes::Bytes;
    use tower::ServiceExt;

    fn answer(declared: u64, limit: usize) -> Response {
        (
            StatusCode::PAYLOAD_TOO_LARGE,
            format!("{declared} > {limit}"),
        )
            .into_response()
    }

    fn app() -> Router {
        Router::new()
            .route("/", post(|b: Bytes| async move { b.len().to_string() }))
            .layer(axum::middleware::from_fn_with_state(
                Oversize { limit: 10, answer },
                refuse,
            ))
    }

    fn req(body: Body, len: Option<&str>) -> Request {
        let mut b = Request::builder().method("POST").uri("/");
        if let Some(len) = len {
            b = b.header(header::CONTENT_LENGTH, len);
        }
        b.body(body).expect("request")
    }

    async fn text(resp: Response) -> String {
        let bytes = axum::body::to_bytes(resp.into_body(), usize::MAX)
            .await
            .expect("body");
        String::from_utf8_lossy(&bytes).into_owned()
    }

    #[tokio::test]
    async fn a_body_within_the_limit_reaches_the_handler() {
        let resp = app()
            .oneshot(req(Body::from("0123456789"), Some("10")))
            .await
            .expect("infallible");
        assert_eq!(resp.status(), StatusCode::OK);
        assert!(resp.headers().get(header::CONNECTION).is_none());
        assert_eq!(text(resp).await, "10");
    }

    #[tokio::test]
    async fn a_declared_length_over_the_limit_is_read_to_its_end_then_refused() {
        // A body that counts how much of it was read.
        let read = std::sync::Arc::new(std::sync::atomic::AtomicUsize::new(0));
        let counter = read.clone();
        let chunks = (0..100).map(move |_| {
            counter.fetch_add(1000, std::sync::atomic::Ordering::Relaxed);
            Ok::<_, std::io::Error>(Bytes::from(vec![b'x'; 1000]))
        });
        let body = Body::from_stream(futures::stream::iter(chunks));
        let resp = app()
            .oneshot(req(body, Some("100000")))
            .await
            .expect("infallible");
        assert_eq!(resp.status(), StatusCode::PAYLOAD_TOO_LARGE);
        assert_eq!(
            resp.headers().get(header::CONNECTION).expect("close"),
            "close"
        );
        assert_eq!(text(resp).await, "100000 > 10");
        assert_eq!(read.load(std::sync::atomic::Ordering::Relaxed), 100_000);
    }

    #[tokio::test]
    async fn no_or_unreadable_length_passes_to_the_body_limit_of_the_handler() {
        for len in [None, Some("ten"), Some("")] {
            let resp = app()
                .oneshot(req(Body::from("0123"), len))
                .await
                .expect("infallible");
            assert_eq!(resp.status(), StatusCode::OK, "{len:?}");
        }
    }

    #[tokio::test]
    async fn draining_stops_at_its_bounds() {
        // Past the byte bound: stops reading (an endless body).
        let endless =
            futures::stream::repeat_with(|| Ok::<_, std::io::Error>(Bytes::from(vec![0u8; 4096])));
        let n = drain(Body::from_stream(endless), 100_000, Duration::from_secs(10)).await;
        assert!((100_000..=104_096).contains(&n), "{n}");
        // Past the time bound: a body that never sends gives up after max_time.
        let stalled = futures::stream::pending::<Result<Bytes, std::io::Error>>();
        let t = std::time::Instant::now();
        let n = drain(Body::from_stream(stalled), 100, Duration::from_millis(50)).await;
        assert_eq!(n, 0);
        assert!(t.elapsed() < Duration::from_secs(5));
    }
}
