//! The transport-free service layer: validated domain requests → domain results.
//! Both the HTTP and the gRPC handlers end here, so both transports share every
//! check, every limit and every number.
//!
//! Data flow of a batched request: the transport decodes → [`Service::compute`]
//! checks what needs no model (batch cap, finiteness) → looks up the cached
//! `Arc<RobotModel>` → resolves a [`Plan`] against it (frames, rows, dimensions) →
//! admission control (a bounded number of batches in flight, shared by both
//! transports; past it the request is shed) → the CPU pool runs one FK pass per
//! configuration and every requested output from it → results.

mod ik;
mod op;
mod plan;
mod request;
mod results;

pub use ik::{IkRequest, IkResponse, floating_base_v, parse_base};
pub use op::Op;
pub use plan::Plan;
pub use request::*;
pub use results::*;

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use tokio::sync::Semaphore;

use crate::batch::{Cancel, Engine, Place};
use crate::error::{Error, Result};
use crate::registry::{ModelEntry, Registry};

/// Default of [`Limits::max_batch`].
pub const DEFAULT_MAX_BATCH: usize = 100_000;
/// Default of [`Limits::max_in_flight`].
pub const DEFAULT_MAX_IN_FLIGHT: usize = 64;
/// Default of [`Limits::request_timeout`].
pub const DEFAULT_REQUEST_TIMEOUT: Duration = Duration::from_secs(30);
/// Default of [`Limits::max_models`].
pub const DEFAULT_MAX_MODELS: usize = 256;
/// Default of [`Limits::max_model_bytes`].
pub const DEFAULT_MAX_MODEL_BYTES: usize = 8 * 1024 * 1024;

/// Configurable limits: also the server's command-line flags (and `KINSERVE_…`
/// variables), whose doc comments below are their `--help` text; [`Default`] is the
/// flags' defaults.
#[derive(Debug, Clone, clap::Args)]
pub struct Limits {
    /// Most configurations in one request.
    #[arg(long, env = "KINSERVE_MAX_BATCH", default_value_t = DEFAULT_MAX_BATCH)]
    pub max_batch: usize,
    /// Most compute requests admitted at once (both transports); more are shed with
    /// 503 / RESOURCE_EXHAUSTED.
    #[arg(long, env = "KINSERVE_MAX_IN_FLIGHT", default_value_t = DEFAULT_MAX_IN_FLIGHT)]
    pub max_in_flight: usize,
    /// Longest a request may compute, in milliseconds (then 504 / DEADLINE_EXCEEDED).
    #[arg(long = "request-timeout-ms", env = "KINSERVE_REQUEST_TIMEOUT_MS",
          value_name = "REQUEST_TIMEOUT_MS", value_parser = parse_millis,
          default_value = millis(DEFAULT_REQUEST_TIMEOUT))]
    pub request_timeout: Duration,
    /// Most models in the cache (bundled ones included).
    #[arg(long, env = "KINSERVE_MAX_MODELS", default_value_t = DEFAULT_MAX_MODELS)]
    pub max_models: usize,
    /// Largest URDF / DH document accepted, in bytes.
    #[arg(long, env = "KINSERVE_MAX_MODEL_BYTES", default_value_t = DEFAULT_MAX_MODEL_BYTES)]
    pub max_model_bytes: usize,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            max_batch: DEFAULT_MAX_BATCH,
            max_in_flight: DEFAULT_MAX_IN_FLIGHT,
            request_timeout: DEFAULT_REQUEST_TIMEOUT,
            max_models: DEFAULT_MAX_MODELS,
            max_model_bytes: DEFAULT_MAX_MODEL_BYTES,
        }
    }
}

/// Parses a duration flag given in whole milliseconds (`--request-timeout-ms 30000`).
pub(crate) fn parse_millis(s: &str) -> std::result::Result<Duration, std::num::ParseIntError> {
    s.parse().map(Duration::from_millis)
}

/// A duration as a milliseconds flag's default text (the inverse of [`parse_millis`]).
pub(crate) fn millis(d: Duration) -> String {
    d.as_millis().to_string()
}

/// Sets its flag when dropped.
struct SetOnDrop(Arc<AtomicBool>);

impl Drop for SetOnDrop {
    fn drop(&mut self) {
        self.0.store(true, Ordering::Relaxed);
    }
}

/// The service: model cache, CPU pool, limits, admission control, lifecycle.
#[derive(Debug)]
pub struct Service {
    /// The model cache.
    pub registry: Arc<Registry>,
    /// The shared store, if any (`--shared-store`).
    shared: std::sync::OnceLock<Arc<crate::store::shared::RedisStore>>,
    engine: Arc<Engine>,
    /// Limits in force.
    pub limits: Limits,
    permits: Arc<Semaphore>,
    ready: AtomicBool,
    draining: AtomicBool,
    abandoned: Arc<Abandoned>,
}

/// Batches that stopped early because their client went away (the request's future
/// was dropped), and the configurations they left uncomputed.
#[derive(Debug, Default)]
struct Abandoned {
    batches: AtomicU64,
    configurations: AtomicU64,
}

impl Abandoned {
    /// Counts a batch that stopped because its client went away (`flag` set) and the
    /// configurations (or targets) it left.
    fn note<T>(&self, res: &Result<T>, flag: &AtomicBool) {
        if let Err(Error::DeadlineExceeded { done, total }) = res
            && flag.load(Ordering::Relaxed)
        {
            let left = total.saturating_sub(*done) as u64;
            self.batches.fetch_add(1, Ordering::Relaxed);
            self.configurations.fetch_add(left, Ordering::Relaxed);
            metrics::counter!("kinserve_abandoned_batches_total").increment(1);
            metrics::counter!("kinserve_abandoned_configurations_total").increment(left);
        }
    }
}

/// What [`Service::abandoned`] reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct AbandonedCount {
    /// Batches stopped because nobody waited for them any more.
    pub batches: u64,
    /// Configurations those batches did not compute.
    pub configurations: u64,
}

impl Service {
    /// A service with an empty cache and a CPU pool of `threads` (0 = one per core).
    pub fn new(limits: Limits, threads: usize) -> Result<Self> {
        Ok(Self {
            registry: Arc::new(Registry::new(limits.max_models, limits.max_model_bytes)),
            engine: Arc::new(Engine::new(threads)?),
            permits: Arc::new(Semaphore::new(limits.max_in_flight.max(1))),
            limits,
            ready: AtomicBool::new(false),
            draining: AtomicBool::new(false),
            abandoned: Arc::default(),
            shared: std::sync::OnceLock::new(),
        })
    }

    /// Looks robots this replica does not hold up in `store` before answering
    /// `unknown robot`, and reports its health in readiness.
    pub fn attach_shared(&self, store: Arc<crate::store::shared::RedisStore>) {
        let _ = self.shared.set(store);
    }

    /// What is degraded (readiness reports it; the service stays ready: it computes).
    pub fn degraded(&self) -> Vec<String> {
        self.shared
            .get()
            .and_then(|s| s.degraded())
            .into_iter()
            .collect()
    }

    /// The model named (or whose id is) `key`; a name or an id this replica does not
    /// hold is looked up in the shared store first (read and parsed on a blocking
    /// thread).
    pub async fn robot(&self, key: &str) -> Result<Arc<ModelEntry>> {
        match self.registry.get(key) {
            Err(Error::UnknownRobot { .. })
                if self.shared.get().is_some() && crate::registry::check_name(key).is_ok() =>
            {
                let store = self.shared.get().cloned().expect("checked");
                let (registry, name) = (self.registry.clone(), key.to_string());
                let looked =
                    tokio::task::spawn_blocking(move || store.sync_name(&registry, &name)).await;
                if let Ok(Err(e)) = looked {
                    tracing::warn!("shared store: cannot look `{key}` up: {e}");
                }
                self.registry.get(key)
            }
            Err(Error::UnknownRobotId { .. }) if self.shared.get().is_some() => {
                let store = self.shared.get().cloned().expect("checked");
                let (registry, id) = (self.registry.clone(), key.to_string());
                let looked =
                    tokio::task::spawn_blocking(move || store.sync_id(&registry, &id)).await;
                if let Ok(Err(e)) = looked {
                    tracing::warn!("shared store: cannot look id `{key}` up: {e}");
                }
                self.registry.get(key)
            }
            r => r,
        }
    }

    /// Before a change of `name` this replica does not hold: reads it from the shared
    /// store (blocking), so that an upload without `replace` of a name another replica
    /// uploaded is refused as it would be there, and a deletion finds it. A store that
    /// does not answer is left to the change itself (503).
    fn catch_up(&self, name: &str) {
        if let Some(store) = self.shared.get()
            && crate::registry::check_name(name).is_ok()
            && self.registry.get(name).is_err()
            && let Err(e) = store.sync_name(&self.registry, name)
        {
            tracing::debug!("shared store: cannot look `{name}` up before changing it: {e}");
        }
    }

    /// Marks the service ready (bundled robots loaded).
    pub fn set_ready(&self, ready: bool) {
        self.ready.store(ready, Ordering::SeqCst);
    }

    /// Ready and not draining.
    pub fn is_ready(&self) -> bool {
        self.ready.load(Ordering::SeqCst) && !self.draining.load(Ordering::SeqCst)
    }

    /// Starts draining: readiness goes false and new work is refused.
    pub fn start_draining(&self) {
        self.draining.store(true, Ordering::SeqCst);
    }

    /// True once draining started.
    pub fn is_draining(&self) -> bool {
        self.draining.load(Ordering::SeqCst)
    }

    /// Requests computing right now.
    pub fn in_flight(&self) -> usize {
        self.limits.max_in_flight.max(1) - self.permits.available_permits()
    }

    /// Batches stopped early since start because their client went away.
    pub fn abandoned(&self) -> AbandonedCount {
        AbandonedCount {
            batches: self.abandoned.batches.load(Ordering::Relaxed),
            configurations: self.abandoned.configurations.load(Ordering::Relaxed),
        }
    }

    /// The CPU pool.
    pub fn engine(&self) -> &Engine {
        &self.engine
    }

    fn check_accepting(&self) -> Result<()> {
        if self.is_draining() {
            return Err(Error::Unavailable {
                message: "the server is shutting down".into(),
            });
        }
        Ok(())
    }

    fn overloaded(&self) -> Error {
        Error::Overloaded {
            message: format!(
                "{} requests are computing already; retry later",
                self.limits.max_in_flight
            ),
        }
    }

    /// Whether a compute request would be admitted now (not draining, a free slot):
    /// the transports call it before reading a large body, so that under overload a
    /// request is shed without parsing it first. [`Service::compute`] still decides
    /// (a slot may be taken in between).
    pub fn check_capacity(&self) -> Result<()> {
        self.check_accepting()?;
        if self.permits.available_permits() == 0 {
            return Err(self.overloaded());
        }
        Ok(())
    }

    /// Validates, admits and runs a compute request over robot `robot`.
    ///
    /// `deadline`: the client's own deadline (gRPC `grpc-timeout`); the server's
    /// request timeout applies too, whichever is sooner.
    pub async fn compute(
        &self,
        robot: &str,
        req: ComputeRequest,
        deadline: Option<Instant>,
    ) -> Result<ComputeResponse> {
        self.check_accepting()?;
        let q = req
            .q
            .as_ref()
            .ok_or_else(|| Error::invalid("q", "missing"))?;
        if q.rows > self.limits.max_batch {
            return Err(Error::LimitExceeded {
                what: "configurations per request".into(),
                limit: self.limits.max_batch as u64,
                got: q.rows as u64,
            });
        }
        let entry = self.robot(robot).await?;
        let mut req = req;
        // A q with no values and a state (gRPC's form of `"q": "ready"`) is the state.
        let no_values = req
            .q
            .as_ref()
            .is_some_and(|q| q.data.is_empty() && !q.batched);
        if req.joint_names.is_none() && req.fill_from.is_some() && no_values {
            req.joint_names = Some(Vec::new());
        }
        if let Some(names) = req.joint_names.take()
            && let Some(q) = req.q.take()
        {
            req.q = Some(joints_by_name(
                &entry.model,
                q,
                &names,
                req.fill_from.as_deref(),
            )?);
        } else if let Some(state) = &req.fill_from {
            return Err(Error::invalid(
                "fill_from",
                format!(
                    "`{state}` fills the joints `joint_names` leaves out: give joint_names too"
                ),
            ));
        }
        let plan = Plan::resolve(entry.model.clone(), &req)?;
        let (permit, deadline) = self.admit(deadline)?;
        let batched = req.q.as_ref().is_some_and(|q| q.batched);
        let mut qdata = req.q.take().map(|m| m.data).unwrap_or_default();
        plan::normalize_rows(&entry.model, &mut qdata);
        let configs = plan.batch as u64;
        if plan.is_small() {
            // A few microseconds of work: computed here, on the async worker, without
            // the round trip through the CPU pool (which would cost more than it).
            let cancel = Cancel {
                deadline: Some(deadline),
                flag: None,
            };
            let out = plan.execute_at(&self.engine, &qdata, cancel, Place::Caller)?;
            drop(permit);
            metrics::counter!("kinserve_configurations_total").increment(configs);
            return Ok(plan.unpack(&entry, batched, out));
        }
        let engine = self.engine.clone();
        let response = self
            .on_pool(permit, deadline, move |cancel| {
                // Unpacked here too, on the CPU pool: the async workers only move the
                // result.
                plan.execute(&engine, &qdata, cancel)
                    .map(|out| plan.unpack(&entry, batched, out))
            })
            .await?;
        metrics::counter!("kinserve_configurations_total").increment(configs);
        Ok(response)
    }

    /// Takes an admission slot (or sheds the request) and the deadline the work must
    /// meet: the client's (`deadline`) or the server's request timeout, whichever is
    /// sooner.
    fn admit(
        &self,
        deadline: Option<Instant>,
    ) -> Result<(tokio::sync::OwnedSemaphorePermit, Instant)> {
        let permit = self
            .permits
            .clone()
            .try_acquire_owned()
            .map_err(|_| self.overloaded())?;
        let server_deadline = Instant::now() + self.limits.request_timeout;
        Ok((
            permit,
            deadline.map_or(server_deadline, |d| d.min(server_deadline)),
        ))
    }

    /// Runs `work` on the CPU pool, holding `permit` until it is done, and waits for
    /// its result. `work` gets the [`Cancel`] to check: the deadline, and a flag set
    /// when this future is dropped (the client went away), so that the batch stops
    /// instead of computing for nobody; such a stop is counted in [`Self::abandoned`].
    async fn on_pool<T, F>(
        &self,
        permit: tokio::sync::OwnedSemaphorePermit,
        deadline: Instant,
        work: F,
    ) -> Result<T>
    where
        T: Send + 'static,
        F: FnOnce(Cancel<'_>) -> Result<T> + Send + 'static,
    {
        let (tx, rx) = tokio::sync::oneshot::channel();
        let abandoned = Arc::new(AtomicBool::new(false));
        let _guard = SetOnDrop(abandoned.clone());
        let counts = self.abandoned.clone();
        self.engine.spawn(move || {
            let res = work(Cancel {
                deadline: Some(deadline),
                flag: Some(&abandoned),
            });
            counts.note(&res, &abandoned);
            drop(permit);
            // The receiver may be gone (client disconnected): nothing to do then.
            let _ = tx.send(res);
        });
        rx.await.map_err(|_| Error::Unavailable {
            message: "the CPU pool dropped the request".into(),
        })?
    }

    /// Validates, admits and solves a batched IK request over robot `robot` on the CPU
    /// pool (`deadline` as for [`Service::compute`]; it is also checked before every
    /// attempt of every target).
    pub async fn inverse_kinematics(
        &self,
        robot: &str,
        req: IkRequest,
        deadline: Option<Instant>,
    ) -> Result<IkResponse> {
        self.check_accepting()?;
        if req.targets.rows > self.limits.max_batch {
            return Err(Error::LimitExceeded {
                what: "targets per request".into(),
                limit: self.limits.max_batch as u64,
                got: req.targets.rows as u64,
            });
        }
        let entry = self.robot(robot).await?;
        let plan = ik::IkPlan::resolve(entry, req)?;
        let (permit, deadline) = self.admit(deadline)?;
        let targets = plan.batch() as u64;
        let engine = self.engine.clone();
        let response = self
            .on_pool(permit, deadline, move |cancel| {
                engine.install(|| plan.run(cancel))
            })
            .await?;
        metrics::counter!("kinserve_ik_targets_total").increment(targets);
        Ok(response)
    }

    /// Uploads a model (see [`Registry::upload`]). Parsing is synchronous: async
    /// callers run this on a blocking thread.
    pub fn upload(
        &self,
        name: &str,
        format: crate::model::ModelFormat,
        text: &str,
        srdf: Option<crate::registry::Srdf<'_>>,
        replace: bool,
    ) -> Result<(Arc<ModelEntry>, crate::registry::UploadOutcome)> {
        self.upload_with(name, format, text, srdf, &Default::default(), replace)
    }

    /// [`Service::upload`] with load options (`floating_base`).
    pub fn upload_with(
        &self,
        name: &str,
        format: crate::model::ModelFormat,
        text: &str,
        srdf: Option<crate::registry::Srdf<'_>>,
        options: &crate::model::LoadOptions,
        replace: bool,
    ) -> Result<(Arc<ModelEntry>, crate::registry::UploadOutcome)> {
        self.check_accepting()?;
        self.catch_up(name);
        let res = self
            .registry
            .upload_with(name, format, text, srdf, options, replace, false);
        metrics::gauge!("kinserve_models_cached").set(self.registry.len() as f64);
        res
    }

    /// Deletes a model.
    pub fn delete(&self, key: &str) -> Result<Arc<ModelEntry>> {
        self.check_accepting()?;
        self.catch_up(key);
        let res = self.registry.delete(key);
        metrics::gauge!("kinserve_models_cached").set(self.registry.len() as f64);
        res
    }
}

/// Records one request's outcome for the metrics (`transport` = "http" | "grpc").
pub fn record_request(op: Op, transport: &'static str, status: &'static str, elapsed: Duration) {
    let op = op.name();
    metrics::counter!("kinserve_requests_total", "op" => op, "transport" => transport, "status" => status).increment(1);
    if status != "ok" {
        metrics::counter!("kinserve_errors_total", "op" => op, "transport" => transport, "status" => status)
            .increment(1);
    }
    metrics::histogram!("kinserve_request_seconds", "op" => op, "transport" => transport)
        .record(elapsed.as_secs_f64());
}
