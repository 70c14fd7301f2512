//! Starts the whole server — model cache, CPU pool, HTTP and gRPC listeners — and
//! stops it gracefully. Used by `main.rs` and by the integration tests (which bind
//! port 0).

use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

use tokio::net::TcpListener;
use tokio::sync::watch;
use tokio::task::JoinHandle;

use crate::api::http::{HttpOptions, router, serve_http};
use crate::error::{Error, Result};
use crate::service::{Limits, Service};

/// Everything needed to start a server.
#[derive(Debug, Clone)]
pub struct ServerConfig {
    /// HTTP/JSON listen address.
    pub http_addr: SocketAddr,
    /// gRPC listen address.
    pub grpc_addr: SocketAddr,
    /// Directory of bundled robots (`*.urdf`, `*.dh.json`), loaded at start-up.
    pub robots_dir: Option<PathBuf>,
    /// More directories of robots loaded at start-up after `robots_dir`, in order (e.g.
    /// a Kubernetes ConfigMap volume). Their robots are bundled too (they cannot be
    /// deleted or replaced, so every replica serves the same ones); a name already
    /// loaded with different content is a start-up error naming the file.
    pub extra_robots_dirs: Vec<PathBuf>,
    /// CPU pool size (0 = one per core).
    pub threads: usize,
    /// Limits.
    pub limits: Limits,
    /// Largest HTTP body (bytes).
    pub max_body_bytes: usize,
    /// Largest gRPC message (bytes).
    pub max_grpc_message_bytes: usize,
    /// Admin token for changing the model cache.
    pub admin_token: Option<String>,
    /// Longest a shutdown waits for requests in flight.
    pub shutdown_grace: Duration,
    /// gRPC connections older than this are closed gracefully (GOAWAY; streams in
    /// flight finish) so that clients rebalance; `None`: never.
    pub grpc_max_connection_age: Option<Duration>,
}

impl Default for ServerConfig {
    fn default() -> Self {
        Self {
            http_addr: SocketAddr::from(([127, 0, 0, 1], 8080)),
            grpc_addr: SocketAddr::from(([127, 0, 0, 1], 50051)),
            robots_dir: Some(PathBuf::from("robots")),
            extra_robots_dirs: Vec::new(),
            threads: 0,
            limits: Limits::default(),
            max_body_bytes: 64 * 1024 * 1024,
            max_grpc_message_bytes: 64 * 1024 * 1024,
            admin_token: None,
            shutdown_grace: Duration::from_secs(10),
            grpc_max_connection_age: None,
        }
    }
}

/// A running server.
#[derive(Debug)]
pub struct Running {
    /// Bound HTTP address.
    pub http_addr: SocketAddr,
    /// Bound gRPC address.
    pub grpc_addr: SocketAddr,
    /// The shared service.
    pub service: Arc<Service>,
    /// Names of the bundled robots loaded.
    pub bundled: Vec<String>,
    shutdown: watch::Sender<bool>,
    tasks: Vec<JoinHandle<std::result::Result<(), String>>>,
    grace: Duration,
}

fn io_err(what: &str, e: impl std::fmt::Display) -> Error {
    Error::Unavailable {
        message: format!("{what}: {e}"),
    }
}

/// Loads the bundled robots, binds both listeners and starts serving.
pub async fn start(cfg: ServerConfig) -> Result<Running> {
    let service = Arc::new(Service::new(cfg.limits.clone(), cfg.threads)?);
    let mut bundled = Vec::new();
    for dir in cfg.robots_dir.iter().chain(&cfg.extra_robots_dirs) {
        bundled.extend(service.registry.load_dir(dir)?);
    }
    metrics::gauge!("kinserve_models_cached").set(service.registry.len() as f64);
    let http_listener = TcpListener::bind(cfg.http_addr)
        .await
        .map_err(|e| io_err(&format!("cannot bind HTTP {}", cfg.http_addr), e))?;
    let grpc_listener = TcpListener::bind(cfg.grpc_addr)
        .await
        .map_err(|e| io_err(&format!("cannot bind gRPC {}", cfg.grpc_addr), e))?;
    let http_addr = http_listener
        .local_addr()
        .map_err(|e| io_err("HTTP address", e))?;
    let grpc_addr = grpc_listener
        .local_addr()
        .map_err(|e| io_err("gRPC address", e))?;
    // Ready once the robots are loaded and both listeners are bound (before the
    // servers start, so that the gRPC health service starts out SERVING).
    service.set_ready(true);
    let (tx, rx) = watch::channel(false);
    let wait = |mut rx: watch::Receiver<bool>| async move {
        // Resolves once shutdown is signalled (or the sender is gone).
        let _ = rx.wait_for(|v| *v).await;
    };
    let app = router(
        service.clone(),
        HttpOptions {
            max_body_bytes: cfg.max_body_bytes,
            admin_token: cfg.admin_token.clone(),
        },
        crate::telemetry::prometheus(),
    );
    let http_task = tokio::spawn({
        let shutdown = wait(rx.clone());
        async move {
            serve_http(http_listener, app, shutdown)
                .await
                .map_err(|e| e.to_string())
        }
    });
    let grpc_task = tokio::spawn({
        let shutdown = wait(rx.clone());
        let opts = crate::api::grpc::GrpcOptions {
            max_message_bytes: cfg.max_grpc_message_bytes,
            admin_token: cfg.admin_token.clone(),
            max_connection_age: cfg.grpc_max_connection_age,
        };
        let service = service.clone();
        async move {
            crate::api::grpc::serve_grpc(grpc_listener, service, opts, shutdown)
                .await
                .map_err(|e| e.to_string())
        }
    });
    Ok(Running {
        http_addr,
        grpc_addr,
        service,
        bundled,
        shutdown: tx,
        tasks: vec![http_task, grpc_task],
        grace: cfg.shutdown_grace,
    })
}

impl Running {
    /// Graceful shutdown: readiness goes false and new work is refused at once, the
    /// listeners stop accepting, requests in flight finish (up to the grace period).
    pub async fn shutdown(self) -> Result<()> {
        self.service.start_draining();
        let _ = self.shutdown.send(true);
        let deadline = tokio::time::Instant::now() + self.grace;
        for (name, task) in ["HTTP", "gRPC"].into_iter().zip(self.tasks) {
            match tokio::time::timeout_at(deadline, task).await {
                Err(_) => {
                    return Err(Error::Unavailable {
                        message: format!(
                            "{name} server: requests still in flight after {:?}",
                            self.grace
                        ),
                    });
                }
                Ok(Ok(Ok(()))) => {}
                Ok(Ok(Err(e))) => return Err(io_err(&format!("{name} server"), e)),
                Ok(Err(e)) => return Err(io_err(&format!("{name} server task"), e)),
            }
        }
        Ok(())
    }
}
