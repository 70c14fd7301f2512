//! `kinserve-load`: drives a kinserve server over gRPC or HTTP/JSON (or the batch
//! engine in process, as a baseline) and reports requests/s, configurations/s,
//! latency percentiles and errors, as text and as JSON.
//!
//! Design:
//! * The robot description is fetched once (gRPC `Robots.Get`, HTTP
//!   `GET /v1/robots/{robot}`, or the registry in process); random configurations
//!   within the joint limits are drawn once (seeded) into a few distinct batches,
//!   and every request body is built once: prost messages (cloned per call), JSON
//!   bytes (shared, never re-serialised), or `ComputeRequest`s in process.
//! * `--concurrency` tasks each loop over their own connection (gRPC: one channel
//!   per task unless `--connections` says fewer; HTTP: one client, one keep-alive
//!   connection, per task), closed-loop, or open-loop paced by `--rate`. Each task
//!   primes its connection with one unrecorded request before the clock starts.
//! * The run ends by itself: at `--duration`, or after `--requests` (then at most
//!   10 minutes), each request bounded by `--timeout`.
//! * Responses are checked cheaply: status ok, batch size and the number of values
//!   expected (gRPC: the lengths of the result arrays; HTTP: the number of JSON
//!   scalars in the body, counted by a scan without parsing numbers:
//!   [`json_count::count_scalars`]).
//!   A wrong count counts as an error (`mismatch`).
//! * Latencies of successful requests go into an HDR histogram in microseconds
//!   (with `--rate`, measured from each request's scheduled start whenever it is
//!   sent later than the timer's slack, so a server that falls behind shows its
//!   queueing delay instead of hiding it); failures go into one histogram per
//!   error key (`http 503`, `grpc ResourceExhausted`, …), so that the time a server
//!   takes to shed a request is measured too.
//!
//! Modules, in the order a run uses them: [`args`] (the command line), [`connect`]
//! (the address and the connections), [`workload`] (what is sent and what the
//! answers must hold), the three client paths [`grpc`] (with [`h2_unary`], a unary
//! call as plain HTTP/2, and [`proto_count`]), [`http`] (with [`json_count`]) and
//! [`inproc`], [`call`] (one request on any of them), [`run`] (priming, the tasks,
//! pacing), [`stats`], [`progress`] and [`report`].

mod args;
mod call;
mod connect;
mod grpc;
mod h2_unary;
mod http;
mod inproc;
mod json_count;
mod progress;
mod proto_count;
mod report;
mod run;
mod stats;
mod workload;

use std::net::SocketAddr;
use std::process::ExitCode;

use clap::Parser;
use kinserve::server::ServerConfig;

use crate::args::{Args, Transport, check_robot_name};

#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() -> ExitCode {
    let args = Args::parse();
    let mut rt = tokio::runtime::Builder::new_multi_thread();
    rt.enable_all();
    if args.client_threads > 0 {
        rt.worker_threads(args.client_threads);
    }
    let rt = match rt.build() {
        Ok(rt) => rt,
        Err(e) => {
            eprintln!("kinserve-load: cannot start the runtime: {e}");
            return ExitCode::FAILURE;
        }
    };
    match rt.block_on(start(args)) {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => {
            eprintln!("kinserve-load: no request succeeded");
            ExitCode::from(2)
        }
        Err(e) => {
            eprintln!("kinserve-load: {e}");
            ExitCode::FAILURE
        }
    }
}

/// The run, with the in-process server of --spawn-server around it.
async fn start(args: Args) -> Result<bool, String> {
    check_robot_name(&args.robot)?;
    if args.transport == Transport::Inproc && (args.spawn_server || args.target.is_some()) {
        return Err("--transport inproc uses no server: drop --spawn-server / --target".into());
    }
    let spawned = if args.spawn_server {
        let cfg = ServerConfig {
            http_addr: SocketAddr::from(([127, 0, 0, 1], 0)),
            grpc_addr: SocketAddr::from(([127, 0, 0, 1], 0)),
            robots_dir: Some(args.robots_dir.clone()),
            threads: args.server_threads,
            ..ServerConfig::default()
        };
        Some(
            kinserve::server::start(cfg)
                .await
                .map_err(|e| format!("cannot start the in-process server: {e}"))?,
        )
    } else {
        None
    };
    let result = run::load(&args, spawned.as_ref()).await;
    if let Some(r) = spawned
        && let Err(e) = r.shutdown().await
    {
        eprintln!("kinserve-load: in-process server shutdown: {e}");
    }
    result
}
