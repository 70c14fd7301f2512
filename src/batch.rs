//! Runs one computation over many configurations on a fixed CPU pool, one
//! [`Workspace`] per worker task, writing straight into a preallocated output.
//!
//! Each configuration is computed by the same code as the one-at-a-time path, so a
//! batched result is bit-identical to computing the configurations one by one.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Instant;

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::model::RobotModel;
use crate::workspace::Workspace;

/// Configurations per task: large enough to amortise scheduling.
pub const CHUNK: usize = 64;

/// The deadline / cancel flag is checked before every this many configurations on
/// the one-at-a-time path (a clock read costs ~25 ns; one configuration there costs
/// 1–50 µs); the lane kernels check once a [`CHUNK`] (~5 µs).
pub(crate) const CHECK_EVERY: usize = 4;

/// Largest batch that [`Engine::run_groups`] keeps on one worker when the pool has as
/// many jobs as workers.
pub(crate) const SERIAL_MAX: usize = 64 * CHUNK;

/// Decrements its counter when dropped.
struct CountDown(Arc<AtomicUsize>);

impl Drop for CountDown {
    fn drop(&mut self) {
        self.0.fetch_sub(1, Ordering::Relaxed);
    }
}

/// Where [`Engine::run_groups`] computes a batch of at most one [`CHUNK`] (larger
/// batches always go to the pool).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Place {
    /// On a pool worker: the caller waits (the usual case).
    Pool,
    /// On the calling thread: for work of a few microseconds, where handing it to a
    /// pool thread and back would cost more than the work.
    Caller,
}

/// When to stop a batch early.
#[derive(Debug, Clone, Copy, Default)]
pub struct Cancel<'a> {
    /// Stop once this instant has passed.
    pub deadline: Option<Instant>,
    /// Stop once this flag is set (e.g. the client went away).
    pub flag: Option<&'a AtomicBool>,
}

impl Cancel<'_> {
    /// The deadline has passed or the flag is set.
    pub(crate) fn stopped(&self) -> bool {
        self.deadline.is_some_and(|d| Instant::now() >= d)
            || self.flag.is_some_and(|f| f.load(Ordering::Relaxed))
    }
}

/// The CPU pool of the batch engine (a rayon pool of fixed size).
pub struct Engine {
    pool: rayon::ThreadPool,
    /// Jobs given to [`Engine::spawn`] and not finished (queued or running).
    pending: Arc<AtomicUsize>,
}

impl std::fmt::Debug for Engine {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Engine")
            .field("threads", &self.threads())
            .finish()
    }
}

impl Engine {
    /// A pool of `threads` workers (0 = one per core).
    pub fn new(threads: usize) -> Result<Self> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|i| format!("kinserve-cpu-{i}"))
            .build()
            .map_err(|e| Error::Unavailable {
                message: format!("cannot start the CPU pool: {e}"),
            })?;
        Ok(Self {
            pool,
            pending: Arc::new(AtomicUsize::new(0)),
        })
    }

    /// Runs `f` on the pool without blocking the caller (the async transports send
    /// their batches here, never computing on the async workers).
    pub fn spawn<F: FnOnce() + Send + 'static>(&self, f: F) {
        let pending = self.pending.clone();
        pending.fetch_add(1, Ordering::Relaxed);
        self.pool.spawn(move || {
            // Counted down even if `f` panics (rayon would then abort anyway).
            let _done = CountDown(pending);
            f();
        });
    }

    /// Runs `f` on a pool worker and waits for it (the place where
    /// [`crate::service::Service::compute`] executes a batch: inside a pool job).
    pub fn install<R: Send, F: FnOnce() -> R + Send>(&self, f: F) -> R {
        self.pool.install(f)
    }

    /// Number of worker threads.
    pub fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }

    /// Runs `f(workspace, b, q_group, out_group)` for every group of up to `group`
    /// consecutive configurations from b on: `group` = 1 computes one configuration
    /// at a time; the kernels that compute several side by side
    /// (`math::lanes`) take more (`group` divides [`CHUNK`]; the last group
    /// of a batch may be shorter).
    ///
    /// * `q` — B·nq values, configuration-major.
    /// * `out` — B·`stride` values; `out_b` is the b-th `stride`-long slice. The
    ///   elements may be `MaybeUninit<f64>`, for kernels that write every value of
    ///   their rows.
    ///
    /// Small batches run on one worker (`place` says where a batch of at most one
    /// chunk runs); large ones are split into [`CHUNK`]s over the pool. The first
    /// error (lowest configuration index within a chunk) is returned, or
    /// [`Error::DeadlineExceeded`] when `cancel` fires between groups.
    #[allow(clippy::too_many_arguments)]
    pub fn run_groups<O, F>(
        &self,
        model: &RobotModel,
        q: &[f64],
        out: &mut [O],
        stride: usize,
        group: usize,
        place: Place,
        cancel: Cancel<'_>,
        f: F,
    ) -> Result<()>
    where
        O: Send,
        F: Fn(&mut Workspace, usize, &[f64], &mut [O]) -> Result<()> + Sync,
    {
        let n = model.nq(); // q entries per configuration
        let batch = q.len().checked_div(n).unwrap_or(0);
        if q.len() != batch * n || out.len() != batch * stride {
            return Err(Error::SizeMismatch {
                field: "batch".into(),
                expected: batch * stride,
                got: out.len(),
            });
        }
        let group = group.clamp(1, CHUNK);
        debug_assert_eq!(CHUNK % group, 0);
        // One configuration at a time is the path of the expensive operations (SVDs):
        // look at the clock every few configurations. The lane kernels do a chunk in
        // a few microseconds: once a chunk.
        let check_every = if group == 1 { CHECK_EVERY } else { CHUNK };
        // Configurations finished in whole chunks (counted once a chunk: a shared
        // counter touched every group would bounce between the cores).
        let done = std::sync::atomic::AtomicUsize::new(0);
        let chunk_fn =
            |ws: &mut Workspace, (c, (qs, os)): (usize, (&[f64], &mut [O]))| -> Result<()> {
                for (i, (qb, ob)) in qs
                    .chunks(n * group)
                    .zip(os.chunks_mut(stride.max(1) * group))
                    .enumerate()
                {
                    if (i * group).is_multiple_of(check_every) && cancel.stopped() {
                        return Err(Error::DeadlineExceeded {
                            done: done.load(Ordering::Relaxed) + i * group,
                            total: batch,
                        });
                    }
                    f(ws, c * CHUNK + i * group, qb, ob)?;
                }
                done.fetch_add(qs.len() / n, Ordering::Relaxed);
                Ok(())
            };
        let serial = |q: &[f64], out: &mut [O]| {
            let mut ws = Workspace::new(model);
            q.chunks(n * CHUNK)
                .zip(out.chunks_mut(stride.max(1) * CHUNK))
                .enumerate()
                .try_for_each(|c| chunk_fn(&mut ws, c))
        };
        if place == Place::Caller && batch <= CHUNK {
            return serial(q, out);
        }
        // Split across the pool only when some worker would otherwise be idle: with
        // as many jobs in hand as workers, each keeps its batch to itself. Rayon's
        // splitting and stealing then only costs (sleeps and wake-ups: 15 % of the
        // throughput of 1000-configuration requests at 4 in flight on 2 workers),
        // while alone a batch still gets every core. Past SERIAL_MAX a batch is
        // split anyway, so that a worker whose own job ends can help with it.
        let crowded = self.pending.load(Ordering::Relaxed) >= self.threads();
        let serial_max = if crowded { SERIAL_MAX } else { CHUNK };
        self.pool.install(|| {
            if batch <= serial_max {
                serial(q, out)
            } else {
                q.par_chunks(n * CHUNK)
                    .zip(out.par_chunks_mut(stride.max(1) * CHUNK))
                    .enumerate()
                    .try_for_each_init(|| Workspace::new(model), chunk_fn)
            }
        })
    }
}
