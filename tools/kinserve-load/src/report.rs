//! The report: a text summary (benches/wire.sh and tools/overload.sh read its
//! lines) and, with --json, a JSON document with every parameter (the benches read
//! its `results`).

use std::io::Write;
use std::net::SocketAddr;
use std::path::Path;
use std::time::Duration;

use hdrhistogram::Histogram;
use serde_json::json;

use crate::args::{Args, Op, Transport};
use crate::stats::Totals;
use crate::workload::{DISTINCT_BATCHES, Workload};

/// What is reported besides the measurements.
pub(crate) struct Run<'a> {
    pub(crate) args: &'a Args,
    /// The server loaded (`None` in process).
    pub(crate) target: Option<SocketAddr>,
    pub(crate) workload: &'a Workload,
    /// gRPC channels.
    pub(crate) connections: usize,
    /// The longest the run could take.
    pub(crate) time_cap: Duration,
}

/// Prints the text summary (to stderr when the JSON goes to stdout) and writes the
/// JSON document if asked.
pub(crate) fn emit(run: &Run, t: &Totals) -> Result<(), String> {
    let text = text(run, t);
    if run.args.json.as_ref().is_some_and(|p| p.as_os_str() == "-") {
        // stdout carries the JSON document alone.
        eprint!("{text}");
    } else {
        print!("{text}");
    }
    if let Some(path) = &run.args.json {
        write_json(path, &json(run, t))?;
    }
    Ok(())
}

fn latency_json(h: &Histogram<u64>) -> serde_json::Value {
    if h.is_empty() {
        return serde_json::Value::Null;
    }
    json!({
        "min": h.min(),
        "p50": h.value_at_quantile(0.50),
        "p90": h.value_at_quantile(0.90),
        "p99": h.value_at_quantile(0.99),
        "p999": h.value_at_quantile(0.999),
        "max": h.max(),
        "mean": (h.mean() * 10.0).round() / 10.0,
        "stdev": (h.stdev() * 10.0).round() / 10.0,
    })
}

fn json(run: &Run, t: &Totals) -> serde_json::Value {
    let (args, w) = (run.args, run.workload);
    let secs = t.elapsed.as_secs_f64().max(1e-9);
    let errors = t.error_count();
    json!({
        "tool": "kinserve-load",
        "version": env!("CARGO_PKG_VERSION"),
        "parameters": {
            "transport": args.transport.name(),
            "target": run.target.map(|a| a.to_string()),
            "spawn_server": args.spawn_server,
            "op": w.op.name(),
            "robot": w.robot,
            "dof": w.dof,
            "frame": w.frame,
            "fk_frames": w.fk_frames,
            "fk_frame_count": w.fk_count,
            "batch": w.batch,
            "concurrency": args.concurrency,
            "connections": run.connections,
            "duration_s": args.duration.map(|d| d.as_secs_f64()),
            "time_cap_s": run.time_cap.as_secs_f64(),
            "requests": args.requests,
            "rate": args.rate,
            "timeout_s": args.timeout.as_secs_f64(),
            "seed": args.seed,
            "client_threads": args.client_threads,
            "server_threads": args.server_threads,
            "distinct_batches": DISTINCT_BATCHES,
            "latency_from": if args.rate.is_some() { "scheduled start (when sent > 2 ms late), else send" } else { "send" },
        },
        "results": {
            "elapsed_s": t.elapsed.as_secs_f64(),
            "requests": t.ok + errors,
            "ok": t.ok,
            "errors": errors,
            "errors_by_code": t.errors.iter().map(|(k, e)| (k.clone(), json!(e.count))).collect::<serde_json::Map<_, _>>(),
            "error_samples": t.errors.iter().map(|(k, e)| (k.clone(), json!(e.first))).collect::<serde_json::Map<_, _>>(),
            "error_latency_us": t.errors.iter().map(|(k, e)| (k.clone(), latency_json(&e.hist))).collect::<serde_json::Map<_, _>>(),
            "requests_per_s": t.ok as f64 / secs,
            "configurations_per_s": if w.op == Op::Health { 0.0 } else { (t.ok as f64) * (w.batch as f64) / secs },
            "latency_us": latency_json(&t.hist),
        },
    })
}

fn text(run: &Run, t: &Totals) -> String {
    use std::fmt::Write as _;
    let (args, w) = (run.args, run.workload);
    let secs = t.elapsed.as_secs_f64().max(1e-9);
    let errors = t.error_count();
    let mut s = String::new();
    let where_ = run
        .target
        .map_or_else(|| "in process".to_string(), |a| a.to_string());
    let _ = writeln!(
        s,
        "kinserve-load: {} {} on {where_}{}, concurrency {}{}{}",
        args.transport.name(),
        w.op.name(),
        if w.op == Op::Health {
            String::new()
        } else {
            format!(", robot {} (dof {}), batch {}", w.robot, w.dof, w.batch)
        },
        args.concurrency,
        if args.transport == Transport::Grpc {
            format!(", {} channels", run.connections)
        } else {
            String::new()
        },
        args.rate
            .map_or_else(String::new, |r| format!(", rate {r} req/s")),
    );
    if let Some(f) = &w.frame {
        let _ = writeln!(s, "  frame        {f}");
    }
    let _ = writeln!(
        s,
        "  requests     {} ok, {errors} errors in {:.2} s",
        t.ok,
        t.elapsed.as_secs_f64()
    );
    let rps = t.ok as f64 / secs;
    let _ = writeln!(
        s,
        "  throughput   {rps:.1} req/s, {:.0} configurations/s",
        if w.op == Op::Health {
            0.0
        } else {
            rps * w.batch as f64
        }
    );
    if t.hist.is_empty() {
        let _ = writeln!(s, "  latency      (no successful request)");
    } else {
        let h = &t.hist;
        let _ = writeln!(
            s,
            "  latency µs   p50 {}  p90 {}  p99 {}  max {}  (mean {:.1}){}",
            h.value_at_quantile(0.50),
            h.value_at_quantile(0.90),
            h.value_at_quantile(0.99),
            h.max(),
            h.mean(),
            if args.rate.is_some() {
                ", from the scheduled start when sent late"
            } else {
                ""
            }
        );
    }
    for (k, e) in &t.errors {
        let h = &e.hist;
        let _ = writeln!(
            s,
            "  error        {k}: {}  (answered in µs p50 {}  p99 {}  max {}; first: {})",
            e.count,
            h.value_at_quantile(0.50),
            h.value_at_quantile(0.99),
            h.max(),
            e.first
        );
    }
    s
}

fn write_json(path: &Path, v: &serde_json::Value) -> Result<(), String> {
    let text = serde_json::to_string_pretty(v).map_err(|e| format!("JSON: {e}"))?;
    if path.as_os_str() == "-" {
        let mut out = std::io::stdout().lock();
        return writeln!(out, "{text}").map_err(|e| format!("stdout: {e}"));
    }
    std::fs::write(path, text + "\n").map_err(|e| format!("{}: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::call::Failure;
    use crate::stats::TaskStats;
    use clap::Parser;

    fn args(a: &[&str]) -> Args {
        Args::try_parse_from(std::iter::once("kinserve-load").chain(a.iter().copied()))
            .expect("parses")
    }

    fn workload(op: Op) -> Workload {
        Workload {
            op,
            robot: "panda".into(),
            batch: 1000,
            dof: 8,
            fk_frames: None,
            fk_count: 3,
            frame: None,
            with: Vec::new(),
            pose_format: crate::args::PoseFormatArg::Matrix,
        }
    }

    /// 4 successes of 100, 200, 300 and 400 µs and 2 shed requests in 2 s.
    fn totals() -> Totals {
        let mut s = TaskStats::new().expect("histogram");
        for us in [100, 200, 300, 400] {
            s.record(Ok(()), us).expect("recorded");
        }
        for us in [10, 20] {
            s.record(Err(Failure::new("grpc ResourceExhausted", "busy")), us)
                .expect("recorded");
        }
        let mut t = Totals::new().expect("histogram");
        t.add(s).expect("merged");
        t.elapsed = Duration::from_secs(2);
        t
    }

    #[test]
    fn the_text_report_keeps_its_lines() {
        let a = args(&["--concurrency", "4"]);
        let w = workload(Op::Fk);
        let run = Run {
            args: &a,
            target: Some(SocketAddr::from(([127, 0, 0, 1], 50051))),
            workload: &w,
            connections: 4,
            time_cap: Duration::from_secs(10),
        };
        // benches/wire.sh shows the throughput and latency lines (`tail -3 | head -2`
        // when one error line follows).
        assert_eq!(
            text(&run, &totals()),
            "kinserve-load: grpc fk on 127.0.0.1:50051, robot panda (dof 8), batch 1000, \
             concurrency 4, 4 channels\n\
             \x20 requests     4 ok, 2 errors in 2.00 s\n\
             \x20 throughput   2.0 req/s, 2000 configurations/s\n\
             \x20 latency µs   p50 200  p90 400  p99 400  max 400  (mean 250.0)\n\
             \x20 error        grpc ResourceExhausted: 2  (answered in µs p50 10  p99 20  max 20; first: busy)\n"
        );
        let a = args(&["--transport", "inproc", "--op", "health", "--rate", "50"]);
        let w = workload(Op::Health);
        let run = Run {
            args: &a,
            target: None,
            workload: &w,
            connections: 32,
            time_cap: Duration::from_secs(10),
        };
        let mut t = Totals::new().expect("histogram");
        t.elapsed = Duration::from_millis(1500);
        assert_eq!(
            text(&run, &t),
            "kinserve-load: inproc health on in process, concurrency 32, rate 50 req/s\n\
             \x20 requests     0 ok, 0 errors in 1.50 s\n\
             \x20 throughput   0.0 req/s, 0 configurations/s\n\
             \x20 latency      (no successful request)\n"
        );
    }

    #[test]
    fn the_json_report_has_what_the_benches_read() {
        let a = args(&["--transport", "http", "--frame", "hand", "--duration", "5s"]);
        let w = Workload {
            frame: Some("hand".into()),
            with: Vec::new(),
            pose_format: crate::args::PoseFormatArg::Matrix,
            fk_frames: Some(vec!["hand".into()]),
            fk_count: 1,
            ..workload(Op::Fk)
        };
        let run = Run {
            args: &a,
            target: Some(SocketAddr::from(([127, 0, 0, 1], 8080))),
            workload: &w,
            connections: 32,
            time_cap: Duration::from_secs(5),
        };
        let v = json(&run, &totals());
        assert_eq!(v["tool"], "kinserve-load");
        let p = &v["parameters"];
        assert_eq!(
            (&p["transport"], &p["target"]),
            (&json!("http"), &json!("127.0.0.1:8080"))
        );
        assert_eq!(
            (&p["frame"], &p["fk_frames"]),
            (&json!("hand"), &json!(["hand"]))
        );
        assert_eq!(
            (&p["duration_s"], &p["time_cap_s"]),
            (&json!(5.0), &json!(5.0))
        );
        assert_eq!(p["distinct_batches"], DISTINCT_BATCHES);
        let r = &v["results"];
        assert_eq!(
            (&r["requests"], &r["ok"], &r["errors"]),
            (&json!(6), &json!(4), &json!(2))
        );
        assert_eq!(r["requests_per_s"], 2.0);
        assert_eq!(r["configurations_per_s"], 2000.0);
        assert_eq!(r["errors_by_code"], json!({"grpc ResourceExhausted": 2}));
        assert_eq!(
            r["error_samples"],
            json!({"grpc ResourceExhausted": "busy"})
        );
        assert_eq!(r["error_latency_us"]["grpc ResourceExhausted"]["p99"], 20);
        let l = &r["latency_us"];
        assert_eq!(
            (&l["min"], &l["p50"], &l["p99"], &l["max"]),
            (&json!(100), &json!(200), &json!(400), &json!(400))
        );
        assert_eq!(l["mean"], 250.0);
        assert_eq!(
            json(&run, &Totals::new().expect("histogram"))["results"]["latency_us"],
            json!(null)
        );
    }
}
