//! The run: connect, build the requests once, prime every connection, run the tasks
//! (closed-loop, or paced by --rate) until the deadline or --requests, merge what they
//! measured and report it.

use std::net::SocketAddr;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use kinserve::server::Running;

use crate::args::{Args, Op, Transport};
use crate::call::{Conn, Failure, Prepared, call};
use crate::connect::{Connected, connect};
use crate::progress::{drive_progress, progress_bar};
use crate::report::{self, Run};
use crate::stats::{TaskStats, Totals};
use crate::workload::{Expect, Workload};
use crate::{grpc, http, inproc};

/// With `--requests` and no `--duration`, a run still stops after this long.
const REQUESTS_TIME_CAP: Duration = Duration::from_secs(600);
/// Default run length when neither `--duration` nor `--requests` is given.
const DEFAULT_DURATION: Duration = Duration::from_secs(10);
/// Pause after a connection-level failure (bounds the loop against a dead server).
const TRANSPORT_BACKOFF: Duration = Duration::from_millis(10);
/// With --rate, a request that starts at most this late (tokio's timer has a
/// granularity of 1 ms) is timed from its actual start, a later one from its
/// scheduled start.
const TIMER_SLACK: Duration = Duration::from_millis(2);

/// When the run started and what bounds it.
pub(crate) struct RunPlan {
    pub(crate) start: Instant,
    pub(crate) deadline: Instant,
    requests: Option<u64>,
    rate: Option<f64>,
    pub(crate) timeout: Duration,
}

/// The counters every task updates.
#[derive(Default)]
pub(crate) struct Shared {
    tickets: AtomicU64,
    pub(crate) done: AtomicU64,
    pub(crate) errors: AtomicU64,
}

/// The longest the run may take: --duration, else [`REQUESTS_TIME_CAP`] with
/// --requests, else [`DEFAULT_DURATION`].
fn time_cap(args: &Args) -> Duration {
    match (args.duration, args.requests) {
        (Some(d), _) => d,
        (None, Some(_)) => REQUESTS_TIME_CAP,
        (None, None) => DEFAULT_DURATION,
    }
}

/// The whole run against a server reached as `args` say (or `spawned`); true when
/// at least one request succeeded.
pub(crate) async fn load(args: &Args, spawned: Option<&Running>) -> Result<bool, String> {
    crate::args::check_extras(args.op, &args.with)?;
    let concurrency = args.concurrency as usize;
    let connections = args
        .connections
        .map_or(concurrency, |c| c as usize)
        .min(concurrency);
    let Connected {
        target,
        conns,
        info,
    } = connect(args, spawned, concurrency, connections).await?;

    // The workload and its requests, built once.
    let (workload, mut batches) = Workload::resolve(args, info.as_ref());
    let mut conns = conns;
    if args.op == Op::Ik {
        batches = ik_targets(&mut conns, target, &workload, info.as_ref(), batches).await?;
    }
    let prepared = Arc::new(prepare(args, target, &workload, &batches)?);
    drop(batches);
    let ex = workload.expect();

    let primed = prime(conns, &prepared, &ex, args.timeout).await?;
    let time_cap = time_cap(args);
    let totals = execute(args, primed, prepared, ex, time_cap).await?;
    let run = Run {
        args,
        target,
        workload: &workload,
        connections,
        time_cap,
    };
    report::emit(&run, &totals)?;
    Ok(totals.ok > 0)
}

/// The targets of `--op ik`: the poses of the workload's frame (or the robot's single
/// tip) at each batch of random configurations, by the FK of the server under test
/// over the first connection (B×16 per batch, rows first).
async fn ik_targets(
    conns: &mut [Conn],
    target: Option<SocketAddr>,
    w: &Workload,
    info: Option<&crate::workload::RobotInfo>,
    batches: Vec<Vec<f64>>,
) -> Result<Vec<Vec<f64>>, String> {
    let frame = w
        .frame
        .clone()
        .or_else(|| info.and_then(|i| i.tips.first().cloned()))
        .ok_or("--op ik: the robot has no tip; give --frame")?;
    let batch = u32::try_from(w.batch).map_err(|_| format!("--batch {} is too large", w.batch))?;
    let conn = conns.first_mut().ok_or("no connection")?;
    let mut out = Vec::with_capacity(batches.len());
    for q in batches {
        let poses = match conn {
            Conn::Grpc(g) => grpc::fk_poses(g, &w.robot, q, batch, &frame).await?,
            Conn::Http(client) => {
                let addr = target.ok_or("HTTP without a server address")?;
                let url = format!("http://{addr}/v1/robots/{}/fk", w.robot);
                http::fk_poses(client, &url, &q, w.dof, &frame).await?
            }
            Conn::Inproc(service) => {
                inproc::fk_poses(service, &w.robot, &q, w.batch, &frame).await?
            }
        };
        if poses.len() != w.batch * 16 {
            return Err(format!(
                "the targets' FK answered {} values for {} poses",
                poses.len(),
                w.batch
            ));
        }
        out.push(poses);
    }
    Ok(out)
}

/// Every request of the run, built once for the transport.
fn prepare(
    args: &Args,
    target: Option<SocketAddr>,
    w: &Workload,
    batches: &[Vec<f64>],
) -> Result<Prepared, String> {
    let health = args.op == Op::Health;
    Ok(match (args.transport, health, target) {
        (Transport::Grpc, false, _) => Prepared::Grpc(grpc::calls(w, batches)?),
        (Transport::Grpc, true, _) => Prepared::GrpcHealth,
        (Transport::Http, _, Some(addr)) => http::prepare(args, addr, w, batches)?,
        (Transport::Http, _, None) => return Err("HTTP without a server address".into()),
        (Transport::Inproc, false, _) if args.op == Op::Ik => Prepared::InprocIk {
            robot: args.robot.clone(),
            reqs: inproc::ik_requests(w, batches)?,
        },
        (Transport::Inproc, false, _) => Prepared::Inproc {
            robot: args.robot.clone(),
            reqs: inproc::requests(w, batches)?,
        },
        (Transport::Inproc, true, _) => Prepared::InprocHealth,
    })
}

/// Primes every connection with one unrecorded request, one connection after the
/// other (all at once could trip the server's admission limit); stops at the first
/// failure: a wrong robot, frame or address shows here. A shed request (a server
/// already overloaded by other clients) primes too: the connection is up, and the
/// server checks a request before it sheds it.
async fn prime(
    conns: Vec<Conn>,
    prepared: &Prepared,
    ex: &Expect,
    timeout: Duration,
) -> Result<Vec<Conn>, String> {
    let mut primed = Vec::with_capacity(conns.len());
    for (i, mut c) in conns.into_iter().enumerate() {
        match tokio::time::timeout(timeout, call(&mut c, prepared, i, ex)).await {
            Ok(Ok(())) => primed.push(c),
            Ok(Err(f)) if f.is_shed() => primed.push(c),
            Ok(Err(f)) => {
                return Err(format!("first request failed: {}: {}", f.key, f.message));
            }
            Err(_) => {
                return Err(format!("first request: no answer within {timeout:?}"));
            }
        }
    }
    Ok(primed)
}

/// Runs one task per connection from now for at most `time_cap` (with the progress
/// bar), and merges what they measured.
async fn execute(
    args: &Args,
    conns: Vec<Conn>,
    prepared: Arc<Prepared>,
    ex: Expect,
    time_cap: Duration,
) -> Result<Totals, String> {
    let start = Instant::now();
    let plan = Arc::new(RunPlan {
        start,
        deadline: start + time_cap,
        requests: args.requests,
        rate: args.rate,
        timeout: args.timeout,
    });
    let shared = Arc::new(Shared::default());
    let stop = Arc::new(AtomicBool::new(false));
    let progress = progress_bar(args, &plan).map(|bar| {
        tokio::spawn(drive_progress(
            bar,
            args.requests.is_some() && args.duration.is_none(),
            plan.clone(),
            shared.clone(),
            stop.clone(),
        ))
    });
    let variants = prepared.variants();
    let tasks: Vec<_> = conns
        .into_iter()
        .enumerate()
        .map(|(i, c)| {
            tokio::spawn(worker(
                c,
                prepared.clone(),
                ex,
                plan.clone(),
                shared.clone(),
                i % variants,
            ))
        })
        .collect();
    let mut totals = Totals::new()?;
    let mut failure = None;
    for r in futures::future::join_all(tasks).await {
        match r.map_err(|e| format!("task: {e}")).and_then(|r| r) {
            Ok(s) => totals.add(s)?,
            Err(e) => failure = Some(e),
        }
    }
    totals.elapsed = start.elapsed();
    stop.store(true, Ordering::Relaxed);
    if let Some(p) = progress {
        let _ = p.await;
    }
    match failure {
        Some(e) => Err(e),
        None => Ok(totals),
    }
}

/// When the request of `ticket` starts with --rate (waiting until it is due), or
/// `None` when it would be due past the deadline. A request sent later than the
/// timer's slack is timed from when it was due: the task was busy with earlier
/// requests, and the wait counts (no coordinated omission).
async fn paced_start(plan: &RunPlan, rate: f64, ticket: u64) -> Option<Instant> {
    let at = plan.start + Duration::from_secs_f64(ticket as f64 / rate);
    if at >= plan.deadline {
        return None;
    }
    tokio::time::sleep_until(at.into()).await;
    let now = Instant::now();
    Some(if now.saturating_duration_since(at) > TIMER_SLACK {
        at
    } else {
        now
    })
}

/// One task: requests on its connection until the run ends, starting at request
/// variant `first`.
async fn worker(
    mut conn: Conn,
    prepared: Arc<Prepared>,
    ex: Expect,
    plan: Arc<RunPlan>,
    shared: Arc<Shared>,
    first: usize,
) -> Result<TaskStats, String> {
    let mut stats = TaskStats::new()?;
    let variants = prepared.variants();
    let mut i = first;
    // Bounded by --requests (tickets), by the deadline, and by a hard count.
    let cap = plan.requests.unwrap_or(u64::MAX);
    for _ in 0..cap {
        let ticket = shared.tickets.fetch_add(1, Ordering::Relaxed);
        if ticket >= cap {
            break;
        }
        let t0 = match plan.rate {
            Some(rate) => match paced_start(&plan, rate, ticket).await {
                Some(t0) => t0,
                None => break,
            },
            None => Instant::now(),
        };
        if Instant::now() >= plan.deadline {
            break;
        }
        let res = match tokio::time::timeout(plan.timeout, call(&mut conn, &prepared, i, &ex)).await
        {
            Ok(r) => r,
            Err(_) => Err(Failure::new(
                "timeout",
                format!("no answer within {:?}", plan.timeout),
            )),
        };
        let us = u64::try_from(t0.elapsed().as_micros()).unwrap_or(u64::MAX);
        shared.done.fetch_add(1, Ordering::Relaxed);
        let backoff = res.as_ref().err().is_some_and(|f| f.transport);
        if res.is_err() {
            shared.errors.fetch_add(1, Ordering::Relaxed);
        }
        stats.record(res, us)?;
        if backoff {
            tokio::time::sleep(TRANSPORT_BACKOFF).await;
        }
        i = (i + 1) % variants;
    }
    Ok(stats)
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[test]
    fn runs_are_capped() {
        let cap = |a: &[&str]| {
            time_cap(
                &Args::try_parse_from(std::iter::once("kinserve-load").chain(a.iter().copied()))
                    .expect("parses"),
            )
        };
        assert_eq!(cap(&[]), DEFAULT_DURATION);
        assert_eq!(cap(&["--requests", "5"]), REQUESTS_TIME_CAP);
        assert_eq!(
            cap(&["--requests", "5", "--duration", "2s"]),
            Duration::from_secs(2)
        );
    }

    #[tokio::test]
    async fn paced_requests_past_the_deadline_are_not_sent() {
        let start = Instant::now();
        let plan = RunPlan {
            start,
            deadline: start + Duration::from_millis(50),
            requests: None,
            rate: Some(100.0),
            timeout: Duration::from_secs(1),
        };
        // Ticket 10 at 100 req/s is due at 100 ms, past the deadline.
        assert_eq!(paced_start(&plan, 100.0, 10).await, None);
        let t0 = paced_start(&plan, 100.0, 2).await.expect("due at 20 ms");
        assert!(t0 >= start + Duration::from_millis(20));
    }
}
