//! gRPC API (tonic): the services `kinserve.v1.Robots` and `kinserve.v1.Kinematics`
//! of `proto/kinserve/v1/kinserve.proto`, plus `grpc.health.v1.Health` and server
//! reflection (v1 and v1alpha, so `grpcurl -plaintext HOST:PORT list` works).
//!
//! Thin handlers: proto → [`crate::service`] request → proto. Every request becomes a
//! [`crate::service::ComputeRequest`] with only the relevant part set and goes through
//! [`Service::compute`], which validates every number (finiteness, shapes, limits)
//! and computes on the CPU pool, never on the async workers. Model uploads parse on
//! a blocking thread. Errors are mapped once, in [`status_from_error`], with an
//! exhaustive match.
//!
//! Deadlines: the `grpc-timeout` of a call, counted from the moment its headers
//! arrived, becomes the deadline of [`Service::compute`], a little early (a tenth of
//! the timeout, at most 50 ms) so that the server's own `DEADLINE_EXCEEDED` (with
//! the number of configurations done) can reach the client before the client's
//! timer fires. The client's timer started before it sent the request, so a client
//! whose request took longer to send than that margin gives up first: a tonic
//! client then reports `CANCELLED` ("Timeout expired") by itself (other gRPC
//! clients report `DEADLINE_EXCEEDED`). The same happens when the timeout expires
//! while the request is still being received and decoded (tonic's server timer).

use std::future::Future;
use std::sync::Arc;
use std::time::{Duration, Instant};

use tokio::net::TcpListener;
use tokio::sync::mpsc;
use tokio_stream::wrappers::ReceiverStream;
use tonic::service::interceptor::InterceptedService;
use tonic::transport::server::TcpIncoming;
use tonic::{Code, Request, Response, Status, Streaming};
use tonic_health::ServingStatus;
use tonic_health::server::HealthReporter;

use crate::error::Error;
use crate::model::ModelFormat;
use crate::registry::UploadOutcome;
use crate::service::{Op, Service, record_request};

mod kinematics;
mod robots;
mod stream;

pub use super::wire::pb;
use super::wire::{Deadline, *};
use kinematics::*;
use robots::*;
use stream::*;

use pb::kinematics_server::{Kinematics, KinematicsServer};
use pb::robots_server::{Robots, RobotsServer};

/// Names the health service reports: the whole server and both kinserve services.
pub const HEALTH_SERVICES: [&str; 3] = ["", "kinserve.v1.Kinematics", "kinserve.v1.Robots"];

/// The health name of the shared store (`--shared-store`): NOT_SERVING while it is
/// down (uploads and deletions refused), when the others stay SERVING (computing goes
/// on); SERVING otherwise, and without a shared store.
pub const HEALTH_STORE: &str = "kinserve.v1.ModelStore";

/// How often [`serve_grpc`] mirrors [`Service::is_ready`] into the health service.
pub const HEALTH_POLL: Duration = Duration::from_millis(200);

/// Default of [`GrpcOptions::max_message_bytes`] (and of the server's
/// `--max-grpc-message-bytes`).
pub const DEFAULT_MAX_MESSAGE_BYTES: usize = 64 * 1024 * 1024;
/// Default of [`GrpcOptions::max_connection_age`] (and of the server's
/// `--grpc-max-connection-age-ms`, where 0 is `None`): never.
pub const DEFAULT_MAX_CONNECTION_AGE: Option<Duration> = None;

/// Options of the gRPC transport.
#[derive(Debug, Clone)]
pub struct GrpcOptions {
    /// Largest decoded request message (bytes).
    pub max_message_bytes: usize,
    /// When set, `Robots.Upload` and `Robots.Delete` need the metadata
    /// `authorization: Bearer <token>` (compared in constant time).
    pub admin_token: Option<String>,
    /// When set, each HTTP/2 connection is closed gracefully (GOAWAY, calls in flight
    /// finish) once it is this old, so that clients reconnect and rebalance over the
    /// replicas behind a load balancer or a headless Service. `None`: never.
    /// Streams in flight on such a connection run to their end (there is no forced
    /// close: tonic 0.14's `max_connection_age_grace`, when set, skips the GOAWAY and
    /// drops the connection at age + grace, failing the calls in flight).
    pub max_connection_age: Option<Duration>,
}

impl Default for GrpcOptions {
    fn default() -> Self {
        Self {
            max_message_bytes: DEFAULT_MAX_MESSAGE_BYTES,
            admin_token: None,
            max_connection_age: DEFAULT_MAX_CONNECTION_AGE,
        }
    }
}

// ---------------------------------------------------------------- errors

/// The gRPC code and the stable metrics label (the same labels as the HTTP API's
/// error codes) of an [`Error`], from the one table ([`super::errors`]).
fn code_of(e: &Error) -> (Code, &'static str) {
    let c = super::errors::code_of(e);
    (c.grpc_code(), c.name())
}

/// The gRPC status of an [`Error`]; the message is the error's text, which names
/// the field and index (e.g. `q[0][2]: value NaN is not a finite number`).
pub fn status_from_error(e: &Error) -> Status {
    Status::new(code_of(e).0, e.to_string())
}

fn log_error(op: Op, e: &Error) {
    let op = op.name();
    match code_of(e).0 {
        Code::Internal | Code::Unavailable => tracing::warn!(op, error = %e, "grpc request failed"),
        _ => tracing::debug!(op, error = %e, "grpc request rejected"),
    }
}

/// Runs a handler body, records its metrics and maps its error.
async fn observe<T>(
    op: Op,
    body: impl Future<Output = Result<T, Error>>,
) -> Result<Response<T>, Status> {
    let t = Instant::now();
    let r = body.await;
    let label = match &r {
        Ok(_) => "ok",
        Err(e) => code_of(e).1,
    };
    record_request(op, "grpc", label, t.elapsed());
    r.map(Response::new).map_err(|e| {
        log_error(op, &e);
        status_from_error(&e)
    })
}

// ---------------------------------------------------------------- deadlines

fn stamp_arrival(mut req: Request<()>) -> Result<Request<()>, Status> {
    req.extensions_mut().insert(Arrival(Instant::now()));
    Ok(req)
}

type Stamped<S> = InterceptedService<S, fn(Request<()>) -> Result<Request<()>, Status>>;

fn stamped<S>(svc: S) -> Stamped<S> {
    InterceptedService::new(svc, stamp_arrival as fn(_) -> _)
}

/// Parses a `grpc-timeout` value: 1–8 ASCII digits and a unit (H M S m u n).
fn parse_grpc_timeout(v: &str) -> Option<Duration> {
    let unit = v.chars().last()?;
    let digits = &v[..v.len() - unit.len_utf8()];
    if digits.is_empty() || digits.len() > 8 || !digits.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    let n: u64 = digits.parse().ok()?;
    Some(match unit {
        'H' => Duration::from_secs(n * 3600),
        'M' => Duration::from_secs(n * 60),
        'S' => Duration::from_secs(n),
        'm' => Duration::from_millis(n),
        'u' => Duration::from_micros(n),
        'n' => Duration::from_nanos(n),
        _ => return None,
    })
}

fn deadline_of<T>(req: &Request<T>) -> Option<Deadline> {
    let timeout = req
        .metadata()
        .get("grpc-timeout")
        .and_then(|v| v.to_str().ok())
        .and_then(parse_grpc_timeout)?;
    let start = req
        .extensions()
        .get::<Arrival>()
        .map_or_else(Instant::now, |a| a.0);
    let margin = (timeout / 10).min(Duration::from_millis(50));
    let end = start.checked_add(timeout)?;
    Some(Deadline {
        compute: end.checked_sub(margin)?,
        answer: end.checked_sub(margin / 2)?,
    })
}

// ---------------------------------------------------------------- server

/// Sets every name of [`HEALTH_SERVICES`] to SERVING or NOT_SERVING.
pub async fn set_health(reporter: &HealthReporter, serving: bool) {
    let status = if serving {
        ServingStatus::Serving
    } else {
        ServingStatus::NotServing
    };
    for name in HEALTH_SERVICES {
        reporter.set_service_status(name, status).await;
    }
}

/// Every service of the gRPC API: `kinserve.v1.Robots`, `kinserve.v1.Kinematics`
/// (both limited to `options.max_message_bytes` per decoded message), the health
/// service and reflection v1 + v1alpha; plus the handle of the health service.
///
/// The health service starts out reporting the tonic default (SERVING for ""
/// only): call [`set_health`] (as [`serve_grpc`] does, from
/// [`Service::is_ready`]) before serving.
///
/// # Panics
/// Only if the descriptor sets compiled into the binary were invalid (a build bug;
/// the tests cover it).
pub fn grpc_routes(
    service: Arc<Service>,
    options: &GrpcOptions,
) -> (tonic::service::Routes, HealthReporter) {
    let (reporter, health) = tonic_health::server::health_reporter();
    let reflection = || {
        tonic_reflection::server::Builder::configure()
            .register_encoded_file_descriptor_set(pb::FILE_DESCRIPTOR_SET)
            .register_encoded_file_descriptor_set(tonic_health::pb::FILE_DESCRIPTOR_SET)
    };
    let reflection_v1 = reflection()
        .build_v1()
        .expect("the compiled-in descriptor sets are valid");
    let reflection_v1alpha = reflection()
        .build_v1alpha()
        .expect("the compiled-in descriptor sets are valid");
    let robots = RobotsServer::new(RobotsApi {
        service: service.clone(),
        admin_token: options.admin_token.as_deref().map(Arc::from),
    })
    .max_decoding_message_size(options.max_message_bytes);
    let api = KinematicsApi { service };
    let kinematics =
        KinematicsServer::new(api.clone()).max_decoding_message_size(options.max_message_bytes);
    // The bulk methods in front: see `grpc_bulk`.
    let kinematics =
        super::grpc_bulk::BulkRoutes::new(stamped(kinematics), api, options.max_message_bytes);
    let routes = tonic::service::Routes::new(health)
        .add_service(reflection_v1)
        .add_service(reflection_v1alpha)
        .add_service(stamped(robots))
        .add_service(kinematics);
    (routes, reporter)
}

/// HTTP/2 receive window per stream of the gRPC server (bytes).
pub const STREAM_WINDOW: u32 = 8 << 20;
/// HTTP/2 receive window per connection of the gRPC server (bytes).
pub const CONNECTION_WINDOW: u32 = 32 << 20;

/// Largest HTTP/2 frame the gRPC server accepts (bytes).
pub const MAX_FRAME: u32 = 1 << 20;

/// Serves the gRPC API on `listener` (TCP_NODELAY on every connection) until
/// `shutdown` resolves, then stops accepting and waits for the open calls.
///
/// The health service mirrors [`Service::is_ready`] (polled every [`HEALTH_POLL`]):
/// SERVING for `""`, `kinserve.v1.Kinematics` and `kinserve.v1.Robots` only while
/// the service is ready and not draining; it turns NOT_SERVING as soon as
/// `shutdown` resolves.
pub async fn serve_grpc(
    listener: TcpListener,
    service: Arc<Service>,
    options: GrpcOptions,
    shutdown: impl Future<Output = ()> + Send + 'static,
) -> Result<(), tonic::transport::Error> {
    let (routes, reporter) = grpc_routes(service.clone(), &options);
    let mut serving = service.is_ready();
    set_health(&reporter, serving).await;
    let store_status = |ok: bool| {
        if ok {
            ServingStatus::Serving
        } else {
            ServingStatus::NotServing
        }
    };
    let mut store_ok = service.degraded().is_empty();
    reporter
        .set_service_status(HEALTH_STORE, store_status(store_ok))
        .await;
    let poller = tokio::spawn({
        let reporter = reporter.clone();
        async move {
            let mut tick = tokio::time::interval(HEALTH_POLL);
            loop {
                tick.tick().await;
                let ok = service.degraded().is_empty();
                if ok != store_ok {
                    store_ok = ok;
                    reporter
                        .set_service_status(HEALTH_STORE, store_status(ok))
                        .await;
                }
                let now = service.is_ready();
                if now != serving {
                    serving = now;
                    set_health(&reporter, now).await;
                }
            }
        }
    });
    let signal = {
        let reporter = reporter.clone();
        let poller = poller.abort_handle();
        async move {
            shutdown.await;
            poller.abort();
            set_health(&reporter, false).await;
        }
    };
    // Connections close without resetting what the client has not read yet (see
    // `linger`): the end of a large answer at shutdown arrives whole.
    let incoming = futures::StreamExt::map(
        TcpIncoming::from(listener).with_nodelay(Some(true)),
        |conn| conn.map(super::linger::Lingering::new),
    );
    let mut builder = tonic::transport::Server::builder()
        .tcp_nodelay(true)
        // Large batched requests: HTTP/2's default 64 KiB receive window would stall
        // each upload on WINDOW_UPDATE round trips.
        .initial_stream_window_size(Some(STREAM_WINDOW))
        .initial_connection_window_size(Some(CONNECTION_WINDOW))
        // Fewer, larger DATA frames for the large requests (the default is 16 KiB).
        .max_frame_size(Some(MAX_FRAME));
    if let Some(age) = options.max_connection_age {
        // Only the age: see `GrpcOptions::max_connection_age` for why no grace.
        builder = builder.max_connection_age(age);
    }
    let res = builder
        // Small answers in frames that h2 copies: one `writev` a call (see the module).
        .layer(tower::util::MapResponseLayer::new(
            |r: http::Response<tonic::body::Body>| r.map(super::small_frames::SmallFrames::new),
        ))
        .add_routes(routes)
        .serve_with_incoming_shutdown(incoming, signal)
        .await;
    poller.abort();
    res
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_grpc_timeout() {
        assert_eq!(parse_grpc_timeout("1H"), Some(Duration::from_secs(3600)));
        assert_eq!(parse_grpc_timeout("2M"), Some(Duration::from_secs(120)));
        assert_eq!(parse_grpc_timeout("3S"), Some(Duration::from_secs(3)));
        assert_eq!(parse_grpc_timeout("250m"), Some(Duration::from_millis(250)));
        assert_eq!(
            parse_grpc_timeout("99999999u"),
            Some(Duration::from_micros(99_999_999))
        );
        assert_eq!(parse_grpc_timeout("7n"), Some(Duration::from_nanos(7)));
        for bad in ["", "m", "123", "123456789S", "1x", "-1S", "1.5S", "1é"] {
            assert_eq!(parse_grpc_timeout(bad), None, "{bad}");
        }
    }

    #[test]
    fn every_error_has_a_code() {
        let cases = [
            (Error::invalid("q", "x"), Code::InvalidArgument),
            (
                Error::UnknownRobot {
                    name: "r".into(),
                    hint: String::new(),
                },
                Code::NotFound,
            ),
            (
                Error::LimitExceeded {
                    what: "w".into(),
                    limit: 1,
                    got: 2,
                },
                Code::OutOfRange,
            ),
            (
                Error::Overloaded {
                    message: "m".into(),
                },
                Code::ResourceExhausted,
            ),
            (
                Error::DeadlineExceeded { done: 1, total: 2 },
                Code::DeadlineExceeded,
            ),
        ];
        for (e, code) in cases {
            let s = status_from_error(&e);
            assert_eq!(s.code(), code);
            assert_eq!(s.message(), e.to_string());
        }
    }

    #[test]
    fn descriptor_set_builds_reflection() {
        let (_routes, _reporter) = grpc_routes(
            Arc::new(Service::new(crate::service::Limits::default(), 1).expect("service")),
            &GrpcOptions::default(),
        );
    }
}
