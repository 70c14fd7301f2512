//! Starts the whole server — model cache, CPU pool, HTTP and gRPC listeners — and
//! stops it gracefully. Used by `main.rs` and by the integration tests (which bind
//! port 0).

use std::net::{Ipv4Addr, SocketAddr, SocketAddrV4};
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

use tokio::net::TcpListener;
use tokio::sync::watch;
use tokio::task::JoinHandle;

use crate::api::grpc::{DEFAULT_MAX_CONNECTION_AGE, DEFAULT_MAX_MESSAGE_BYTES, GrpcOptions};
use crate::api::http::{DEFAULT_MAX_BODY_BYTES, HttpOptions, router, serve_http};
use crate::error::{Error, Result};
use crate::service::{Limits, Service, millis, parse_millis};

/// Default of [`ServerConfig::http_addr`].
pub const DEFAULT_HTTP_ADDR: SocketAddr =
    SocketAddr::V4(SocketAddrV4::new(Ipv4Addr::LOCALHOST, 8080));
/// Default of [`ServerConfig::grpc_addr`].
pub const DEFAULT_GRPC_ADDR: SocketAddr =
    SocketAddr::V4(SocketAddrV4::new(Ipv4Addr::LOCALHOST, 50051));
/// Default of [`ServerConfig::robots_dir`].
pub const DEFAULT_ROBOTS_DIR: &str = "robots";
/// Default of [`ServerConfig::threads`]: one per core.
pub const DEFAULT_THREADS: usize = 0;
/// Default of [`ServerConfig::io_threads`]: one per core.
pub const DEFAULT_IO_THREADS: usize = 0;
/// Default of [`ServerConfig::shutdown_grace`].
pub const DEFAULT_SHUTDOWN_GRACE: Duration = Duration::from_secs(10);

/// Everything needed to start a server. Also the command-line flags of `kinserve`
/// (each with its `KINSERVE_…` variable): the doc comments of the fields are their
/// `--help` text, and [`Default`] is the flags' defaults, from the same constants.
#[derive(Debug, Clone, clap::Args)]
pub struct ServerConfig {
    /// HTTP/JSON listen address.
    #[arg(long, env = "KINSERVE_HTTP_ADDR", default_value_t = DEFAULT_HTTP_ADDR)]
    pub http_addr: SocketAddr,
    /// gRPC listen address.
    #[arg(long, env = "KINSERVE_GRPC_ADDR", default_value_t = DEFAULT_GRPC_ADDR)]
    pub grpc_addr: SocketAddr,
    /// Directory of bundled robots (*.urdf, *.dh.json) loaded at start-up.
    // `None` (only from code): no such directory.
    #[arg(long, env = "KINSERVE_ROBOTS_DIR", default_value = DEFAULT_ROBOTS_DIR)]
    pub robots_dir: Option<PathBuf>,
    /// More directories of robots loaded after --robots-dir (repeat the flag, or a
    /// comma-separated list in the variable; empty = none), e.g. a Kubernetes ConfigMap
    /// volume. Their robots count as bundled; a name that clashes with different content
    /// is an error.
    // Loaded in order; bundled means they cannot be deleted or replaced, so every
    // replica serves the same ones; the clash error names the file. Entries are
    // trimmed here; the binary drops the empty ones.
    #[arg(
        long = "extra-robots-dir",
        env = "KINSERVE_EXTRA_ROBOTS_DIRS",
        value_delimiter = ',',
        value_parser = trimmed_path
    )]
    pub extra_robots_dirs: Vec<PathBuf>,
    /// Directory where uploaded robots are kept (one file per name, written and
    /// fsynced before an upload, replacement or deletion is answered) and reloaded from
    /// at start, after the bundled robots. Unset: uploads live in memory only.
    // Its size is bounded by --max-models and --max-model-bytes (docs/model-store.md).
    #[arg(long, env = "KINSERVE_MODEL_STORE")]
    pub model_store: Option<PathBuf>,
    /// Redis shared by every replica for uploaded robots (`redis://[:password@]host:port/db`):
    /// uploads, replacements and deletions are written there before they are answered
    /// and reach the other replicas; robots are loaded from it at start. Exclusive with
    /// --model-store.
    // docs/model-store.md: keys, propagation bound, what happens while it is down.
    #[arg(
        long,
        env = "KINSERVE_SHARED_STORE",
        hide_env_values = true,
        conflicts_with = "model_store"
    )]
    pub shared_store: Option<String>,
    /// CPU worker threads for the kinematics (0 = one per core).
    #[arg(long, env = "KINSERVE_THREADS", default_value_t = DEFAULT_THREADS)]
    pub threads: usize,
    /// Async I/O threads (tokio workers) serving both transports (0 = one per core).
    /// Fewer than the cores leaves the rest to the CPU pool or to other processes:
    /// with a load generator on the same machine, `--io-threads 1` keeps the two from
    /// taking turns on one core (see the README's Performance section).
    // Used by [`ServerConfig::runtime`]; [`start`] serves on the runtime it is called on.
    #[arg(long, env = "KINSERVE_IO_THREADS", default_value_t = DEFAULT_IO_THREADS,
          value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(0..=1024))]
    pub io_threads: usize,
    /// Limits.
    #[command(flatten)]
    pub limits: Limits,
    /// Largest HTTP request body, in bytes.
    #[arg(long, env = "KINSERVE_MAX_BODY_BYTES", default_value_t = DEFAULT_MAX_BODY_BYTES)]
    pub max_body_bytes: usize,
    /// Largest gRPC message, in bytes.
    #[arg(long, env = "KINSERVE_MAX_GRPC_MESSAGE_BYTES",
          default_value_t = DEFAULT_MAX_MESSAGE_BYTES)]
    pub max_grpc_message_bytes: usize,
    /// When set, uploading, replacing and deleting models needs this bearer token
    /// (HTTP `Authorization: Bearer …`, gRPC metadata `authorization`).
    #[arg(long, env = "KINSERVE_ADMIN_TOKEN", hide_env_values = true)]
    pub admin_token: Option<String>,
    /// Longest a shutdown waits for requests in flight, in milliseconds.
    #[arg(long = "shutdown-grace-ms", env = "KINSERVE_SHUTDOWN_GRACE_MS",
          value_name = "SHUTDOWN_GRACE_MS", value_parser = parse_millis,
          default_value = millis(DEFAULT_SHUTDOWN_GRACE))]
    pub shutdown_grace: Duration,
    /// Close each gRPC connection gracefully (GOAWAY; calls in flight finish) once it
    /// is this old, in milliseconds, so that clients reconnect and spread over new
    /// replicas after a scale-up (0 = never).
    // `None` is never (0 on the command line). The full path keeps clap from reading
    // the `Option` as "flag optional": the value parser gives the `Option` itself.
    #[arg(long = "grpc-max-connection-age-ms", env = "KINSERVE_GRPC_MAX_CONNECTION_AGE_MS",
          value_name = "GRPC_MAX_CONNECTION_AGE_MS", value_parser = parse_millis_or_never,
          default_value = millis_or_never(DEFAULT_MAX_CONNECTION_AGE))]
    pub grpc_max_connection_age: std::option::Option<Duration>,
}

impl Default for ServerConfig {
    fn default() -> Self {
        Self {
            http_addr: DEFAULT_HTTP_ADDR,
            grpc_addr: DEFAULT_GRPC_ADDR,
            robots_dir: Some(PathBuf::from(DEFAULT_ROBOTS_DIR)),
            extra_robots_dirs: Vec::new(),
            model_store: None,
            shared_store: None,
            threads: DEFAULT_THREADS,
            io_threads: DEFAULT_IO_THREADS,
            limits: Limits::default(),
            max_body_bytes: DEFAULT_MAX_BODY_BYTES,
            max_grpc_message_bytes: DEFAULT_MAX_MESSAGE_BYTES,
            admin_token: None,
            shutdown_grace: DEFAULT_SHUTDOWN_GRACE,
            grpc_max_connection_age: DEFAULT_MAX_CONNECTION_AGE,
        }
    }
}

impl ServerConfig {
    /// The multi-threaded tokio runtime to [`start`] the server on, with
    /// [`Self::io_threads`] workers (one per core when 0).
    pub fn runtime(&self) -> std::io::Result<tokio::runtime::Runtime> {
        let mut builder = tokio::runtime::Builder::new_multi_thread();
        builder.enable_all();
        if self.io_threads > 0 {
            builder.worker_threads(self.io_threads);
        }
        builder.build()
    }

    fn http_options(&self) -> HttpOptions {
        HttpOptions {
            max_body_bytes: self.max_body_bytes,
            admin_token: self.admin_token.clone(),
        }
    }

    fn grpc_options(&self) -> GrpcOptions {
        GrpcOptions {
            max_message_bytes: self.max_grpc_message_bytes,
            admin_token: self.admin_token.clone(),
            max_connection_age: self.grpc_max_connection_age,
        }
    }
}

/// A directory flag's value without surrounding blanks (`"a, b"` is `a` and `b`).
fn trimmed_path(s: &str) -> std::result::Result<PathBuf, std::convert::Infallible> {
    Ok(PathBuf::from(s.trim()))
}

/// A milliseconds flag where 0 is never.
fn parse_millis_or_never(
    s: &str,
) -> std::result::Result<Option<Duration>, std::num::ParseIntError> {
    parse_millis(s).map(|d| (!d.is_zero()).then_some(d))
}

/// The text of [`parse_millis_or_never`]'s flag for `d`.
fn millis_or_never(d: Option<Duration>) -> String {
    millis(d.unwrap_or_default())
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
    /// Names of the uploaded robots loaded from the model store.
    pub stored: Vec<String>,
    shutdown: watch::Sender<bool>,
    tasks: Vec<JoinHandle<std::result::Result<(), String>>>,
    /// Tasks stopped at shutdown (the shared store's subscriber).
    background: Vec<tokio::task::AbortHandle>,
    grace: Duration,
}

fn io_err(what: &str, e: impl std::fmt::Display) -> Error {
    Error::Unavailable {
        message: format!("{what}: {e}"),
    }
}

/// Loads the bundled robots, then those of the model store (`--model-store`), binds
/// both listeners and starts serving.
pub async fn start(cfg: ServerConfig) -> Result<Running> {
    let service = Arc::new(Service::new(cfg.limits.clone(), cfg.threads)?);
    let mut bundled = Vec::new();
    for dir in cfg.robots_dir.iter().chain(&cfg.extra_robots_dirs) {
        bundled.extend(service.registry.load_dir(dir)?);
    }
    let mut stored = Vec::new();
    let mut sync_task = None;
    if let Some(url) = &cfg.shared_store {
        if cfg.model_store.is_some() {
            return Err(Error::invalid(
                "--shared-store",
                "--shared-store and --model-store are exclusive: the shared store is \
                 the durable copy (give Redis persistence), a directory beside it would \
                 be a second one to reconcile",
            ));
        }
        let store = Arc::new(crate::store::shared::RedisStore::open(
            url,
            service.registry.max_model_bytes(),
        )?);
        // A first synchronisation before serving when the store answers (so a replica
        // starts with every model); otherwise it serves the bundled robots and keeps
        // trying in the background (uploads answer 503 meanwhile).
        let first = {
            let (s, r) = (store.clone(), service.registry.clone());
            tokio::task::spawn_blocking(move || s.sync_all(&r)).await
        };
        match first {
            Ok(Ok(())) => {
                stored = service
                    .registry
                    .list()
                    .iter()
                    .filter(|e| !e.bundled)
                    .map(|e| e.name.clone())
                    .collect();
                tracing::info!(store = %crate::store::ModelStore::describe(&*store), robots = ?stored,
                    "loaded {} uploaded robots from the shared store", stored.len());
            }
            Ok(Err(e)) => tracing::warn!(
                "shared store unreachable at start ({e}): serving the bundled robots, \
                 uploads answer 503 until it answers; retrying in the background"
            ),
            Err(e) => tracing::warn!("shared store: first synchronisation failed: {e}"),
        }
        service.registry.attach_store(Box::new(store.clone()))?;
        service.attach_shared(store.clone());
        sync_task = Some(tokio::spawn(crate::store::shared::run_sync(
            store,
            service.registry.clone(),
        )));
    }
    if let Some(dir) = &cfg.model_store {
        let store = crate::store::DirStore::open(dir)?;
        stored = crate::store::restore::restore(&service.registry, Box::new(store))?.loaded;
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
    let mut tasks_abort = Vec::new();
    let (tx, rx) = watch::channel(false);
    let wait = |mut rx: watch::Receiver<bool>| async move {
        // Resolves once shutdown is signalled (or the sender is gone).
        let _ = rx.wait_for(|v| *v).await;
    };
    let app = router(
        service.clone(),
        cfg.http_options(),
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
        let opts = cfg.grpc_options();
        let service = service.clone();
        async move {
            crate::api::grpc::serve_grpc(grpc_listener, service, opts, shutdown)
                .await
                .map_err(|e| e.to_string())
        }
    });
    if let Some(t) = sync_task {
        tasks_abort.push(t.abort_handle());
    }
    Ok(Running {
        http_addr,
        grpc_addr,
        service,
        bundled,
        stored,
        shutdown: tx,
        tasks: vec![http_task, grpc_task],
        background: tasks_abort,
        grace: cfg.shutdown_grace,
    })
}

impl Running {
    /// Graceful shutdown: readiness goes false and new work is refused at once, the
    /// listeners stop accepting, requests in flight finish (up to the grace period).
    pub async fn shutdown(self) -> Result<()> {
        self.service.start_draining();
        let _ = self.shutdown.send(true);
        self.background
            .iter()
            .for_each(tokio::task::AbortHandle::abort);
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
