//! `kinserve`: the robot kinematics server (HTTP/JSON and gRPC over one service).

use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;

use clap::Parser;
use kinserve::server::{ServerConfig, start};
use kinserve::service::Limits;

/// Robot kinematics microservice: batched FK, Jacobians, pseudo-inverse velocities,
/// singularity analysis and static torques over HTTP/JSON and gRPC.
///
/// Every flag can also be set through its environment variable (KINSERVE_…).
#[derive(Debug, Parser)]
#[command(name = "kinserve", version, about, long_about = None)]
struct Args {
    /// HTTP/JSON listen address.
    #[arg(long, env = "KINSERVE_HTTP_ADDR", default_value = "127.0.0.1:8080")]
    http_addr: SocketAddr,
    /// gRPC listen address.
    #[arg(long, env = "KINSERVE_GRPC_ADDR", default_value = "127.0.0.1:50051")]
    grpc_addr: SocketAddr,
    /// Directory of bundled robots (*.urdf, *.dh.json) loaded at start-up.
    #[arg(long, env = "KINSERVE_ROBOTS_DIR", default_value = "robots")]
    robots_dir: PathBuf,
    /// More directories of robots loaded after --robots-dir (repeat the flag, or a
    /// comma-separated list in the variable; empty = none), e.g. a Kubernetes ConfigMap
    /// volume. Their robots count as bundled; a name that clashes with different content
    /// is an error.
    #[arg(
        long = "extra-robots-dir",
        env = "KINSERVE_EXTRA_ROBOTS_DIRS",
        value_delimiter = ','
    )]
    extra_robots_dirs: Vec<String>,
    /// CPU worker threads for the kinematics (0 = one per core).
    #[arg(long, env = "KINSERVE_THREADS", default_value_t = 0)]
    threads: usize,
    /// Async I/O threads (tokio workers) serving both transports (0 = one per core).
    /// Fewer than the cores leaves the rest to the CPU pool or to other processes:
    /// with a load generator on the same machine, `--io-threads 1` keeps the two from
    /// taking turns on one core (see the README's Performance section).
    #[arg(long, env = "KINSERVE_IO_THREADS", default_value_t = 0,
          value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(0..=1024))]
    io_threads: usize,
    /// Most configurations in one request.
    #[arg(long, env = "KINSERVE_MAX_BATCH", default_value_t = 100_000)]
    max_batch: usize,
    /// Most compute requests admitted at once (both transports); more are shed with
    /// 503 / RESOURCE_EXHAUSTED.
    #[arg(long, env = "KINSERVE_MAX_IN_FLIGHT", default_value_t = 64)]
    max_in_flight: usize,
    /// Longest a request may compute, in milliseconds (then 504 / DEADLINE_EXCEEDED).
    #[arg(long, env = "KINSERVE_REQUEST_TIMEOUT_MS", default_value_t = 30_000)]
    request_timeout_ms: u64,
    /// Most models in the cache (bundled ones included).
    #[arg(long, env = "KINSERVE_MAX_MODELS", default_value_t = 256)]
    max_models: usize,
    /// Largest URDF / DH document accepted, in bytes.
    #[arg(long, env = "KINSERVE_MAX_MODEL_BYTES", default_value_t = 8 * 1024 * 1024)]
    max_model_bytes: usize,
    /// Largest HTTP request body, in bytes.
    #[arg(long, env = "KINSERVE_MAX_BODY_BYTES", default_value_t = 64 * 1024 * 1024)]
    max_body_bytes: usize,
    /// Largest gRPC message, in bytes.
    #[arg(long, env = "KINSERVE_MAX_GRPC_MESSAGE_BYTES", default_value_t = 64 * 1024 * 1024)]
    max_grpc_message_bytes: usize,
    /// When set, uploading, replacing and deleting models needs this bearer token
    /// (HTTP `Authorization: Bearer …`, gRPC metadata `authorization`).
    #[arg(long, env = "KINSERVE_ADMIN_TOKEN", hide_env_values = true)]
    admin_token: Option<String>,
    /// Longest a shutdown waits for requests in flight, in milliseconds.
    #[arg(long, env = "KINSERVE_SHUTDOWN_GRACE_MS", default_value_t = 10_000)]
    shutdown_grace_ms: u64,
    /// Close each gRPC connection gracefully (GOAWAY; calls in flight finish) once it
    /// is this old, in milliseconds, so that clients reconnect and spread over new
    /// replicas after a scale-up (0 = never).
    #[arg(long, env = "KINSERVE_GRPC_MAX_CONNECTION_AGE_MS", default_value_t = 0)]
    grpc_max_connection_age_ms: u64,
    /// Log filter (tracing EnvFilter syntax).
    #[arg(long, env = "KINSERVE_LOG", default_value = "info")]
    log: String,
}

/// The extra robot directories, without empty entries (`KINSERVE_EXTRA_ROBOTS_DIRS=""`
/// means none).
fn extra_dirs(given: &[String]) -> Vec<PathBuf> {
    given
        .iter()
        .map(|d| d.trim())
        .filter(|d| !d.is_empty())
        .map(PathBuf::from)
        .collect()
}

async fn shutdown_signal() {
    let ctrl_c = async {
        let _ = tokio::signal::ctrl_c().await;
    };
    #[cfg(unix)]
    let term = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(_) => std::future::pending::<()>().await,
        }
    };
    #[cfg(not(unix))]
    let term = std::future::pending::<()>();
    tokio::select! {
        _ = ctrl_c => {},
        _ = term => {},
    }
}

#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() -> std::process::ExitCode {
    let args = Args::parse();
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_new(&args.log).unwrap_or_else(|_| "info".into()),
        )
        .init();
    let mut builder = tokio::runtime::Builder::new_multi_thread();
    builder.enable_all();
    if args.io_threads > 0 {
        builder.worker_threads(args.io_threads);
    }
    let runtime = match builder.build() {
        Ok(rt) => rt,
        Err(e) => {
            eprintln!("kinserve: cannot start the runtime: {e}");
            return std::process::ExitCode::FAILURE;
        }
    };
    runtime.block_on(async move {
        let cfg = ServerConfig {
            http_addr: args.http_addr,
            grpc_addr: args.grpc_addr,
            robots_dir: Some(args.robots_dir.clone()),
            extra_robots_dirs: extra_dirs(&args.extra_robots_dirs),
            threads: args.threads,
            limits: Limits {
                max_batch: args.max_batch,
                max_in_flight: args.max_in_flight,
                request_timeout: Duration::from_millis(args.request_timeout_ms),
                max_models: args.max_models,
                max_model_bytes: args.max_model_bytes,
            },
            max_body_bytes: args.max_body_bytes,
            max_grpc_message_bytes: args.max_grpc_message_bytes,
            admin_token: args.admin_token.clone(),
            shutdown_grace: Duration::from_millis(args.shutdown_grace_ms),
            grpc_max_connection_age: (args.grpc_max_connection_age_ms > 0)
                .then(|| Duration::from_millis(args.grpc_max_connection_age_ms)),
        };
        let running = match start(cfg).await {
            Ok(r) => r,
            Err(e) => {
                tracing::error!("kinserve failed to start: {e}");
                return std::process::ExitCode::FAILURE;
            }
        };
        tracing::info!(
            http = %running.http_addr,
            grpc = %running.grpc_addr,
            threads = running.service.engine().threads(),
            io_threads = tokio::runtime::Handle::current().metrics().num_workers(),
            admin_token = args.admin_token.is_some(),
            "kinserve listening: HTTP/JSON on http://{} , gRPC on {}",
            running.http_addr,
            running.grpc_addr
        );
        tracing::info!(robots = ?running.bundled, extra_dirs = ?args.extra_robots_dirs, "loaded {} bundled robots from {}", running.bundled.len(), args.robots_dir.display());
        shutdown_signal().await;
        tracing::info!("shutting down: refusing new work, finishing requests in flight");
        match running.shutdown().await {
            Ok(()) => {
                tracing::info!("kinserve stopped");
                std::process::ExitCode::SUCCESS
            }
            Err(e) => {
                tracing::error!("shutdown: {e}");
                std::process::ExitCode::FAILURE
            }
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(args: &[&str]) -> Result<Args, clap::Error> {
        Args::try_parse_from(std::iter::once("kinserve").chain(args.iter().copied()))
    }

    #[test]
    fn extra_robot_dirs_repeat_and_split_on_commas() {
        let a = parse(&["--extra-robots-dir", "a", "--extra-robots-dir", "b,c"]).expect("parse");
        assert_eq!(
            extra_dirs(&a.extra_robots_dirs),
            [PathBuf::from("a"), PathBuf::from("b"), PathBuf::from("c")]
        );
        // An empty value (as an empty KINSERVE_EXTRA_ROBOTS_DIRS gives) means none.
        let a = parse(&["--extra-robots-dir", ""]).expect("parse");
        assert!(extra_dirs(&a.extra_robots_dirs).is_empty());
        let a = parse(&["--extra-robots-dir", "a,,b"]).expect("parse");
        assert_eq!(extra_dirs(&a.extra_robots_dirs).len(), 2);
        assert_eq!(a.robots_dir, PathBuf::from("robots"));
    }

    #[test]
    fn grpc_max_connection_age_defaults_to_off() {
        let a = parse(&[]).expect("parse");
        assert_eq!(a.grpc_max_connection_age_ms, 0);
        let a = parse(&["--grpc-max-connection-age-ms", "120000"]).expect("parse");
        assert_eq!(a.grpc_max_connection_age_ms, 120_000);
        assert!(parse(&["--grpc-max-connection-age-ms", "-1"]).is_err());
    }
}
