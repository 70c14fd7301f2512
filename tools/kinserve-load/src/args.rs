//! The command line: [`Args`] (its doc comment is `--help`), the transports and
//! operations, and the parsers of the values clap does not parse itself.

use std::path::PathBuf;
use std::time::Duration;

use clap::{Parser, ValueEnum};

/// Load generator for kinserve: batched kinematics over gRPC or HTTP/JSON, or the
/// batch engine in process as a baseline.
///
/// Runs --concurrency closed-loop tasks (or paces them open-loop with --rate) for
/// --duration or --requests, shows a progress bar on stderr, then prints
/// requests/s, configurations/s, latency p50/p90/p99/max (successful requests, µs)
/// and errors by status (each with the latency of its answers, e.g. the time to
/// shed a request with 503 / RESOURCE_EXHAUSTED); --json writes the same with every
/// parameter.
///
/// For honest numbers run the server as its own process (`kinserve --http-addr …
/// --grpc-addr …`) and point --target at it. --spawn-server runs a server inside
/// this process on 127.0.0.1 (ephemeral ports) for quick checks: client and
/// server then share one tokio runtime. --transport inproc calls
/// `Service::compute` directly with the same requests (no network, no encoding).
///
/// Exit status: 0 when the run completed with at least one successful request,
/// 2 when none succeeded, 1 when it could not start.
#[derive(Debug, Parser)]
#[command(name = "kinserve-load", version, verbatim_doc_comment)]
pub(crate) struct Args {
    /// How to reach the server: grpc, http, or inproc (no server: the service and
    /// batch engine in this process).
    #[arg(long, value_enum, default_value_t = Transport::Grpc)]
    pub(crate) transport: Transport,
    /// Server address host:port [default: grpc 127.0.0.1:50051, http 127.0.0.1:8080].
    /// Must be a loopback address unless --allow-remote.
    #[arg(long, conflicts_with = "spawn_server")]
    pub(crate) target: Option<String>,
    /// Allow a --target that is not a loopback address.
    #[arg(long)]
    pub(crate) allow_remote: bool,
    /// Start kinserve inside this process on 127.0.0.1 (ephemeral ports) and load it;
    /// stopped after the run.
    #[arg(long)]
    pub(crate) spawn_server: bool,
    /// Operation. `health` is the empty-handler baseline: gRPC
    /// grpc.health.v1.Health/Check, HTTP GET /healthz. `compute` asks for fk,
    /// jacobian, singularity and static torque in one request. `inverse-velocity`,
    /// `frame-velocity` and `jacobian-derivative` send one fixed twist / q̇ for every
    /// configuration.
    #[arg(long, value_enum, default_value_t = Op::Fk)]
    pub(crate) op: Op,
    /// Options of the operation's parts to turn on, comma-separated (fixed values,
    /// the same on every transport): inverse velocity `weights`, `adaptive-damping`,
    /// `velocity-limits` (the model's), `manipulability` or `joint-limits` (the
    /// nullspace objective); singularity `gradient`, `ellipsoids`; static torque
    /// `payload` (1.5 kg at the frame), `effort-limits` (the model's), `capacity`
    /// (kg, at the frame). Each needs an op that has its part (compute: singularity
    /// and static torque).
    #[arg(long, value_enum, value_delimiter = ',')]
    pub(crate) with: Vec<Extra>,
    /// How FK answers write poses (fk, compute): `matrix` (4×4, 16 numbers) or
    /// `xyzquat` (x y z w qx qy qz: 7 numbers).
    #[arg(long, value_enum, default_value_t = PoseFormatArg::Matrix)]
    pub(crate) pose_format: PoseFormatArg,
    /// Robot name (or id) on the server.
    #[arg(long, default_value = "panda")]
    pub(crate) robot: String,
    /// Frame: the FK and frame-velocity frame (default: every tip) and the frame of
    /// the other operations (default: the single tip, or the first tip when there are
    /// several).
    #[arg(long)]
    pub(crate) frame: Option<String>,
    /// Configurations per request.
    #[arg(long, default_value_t = 1000, value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    pub(crate) batch: u32,
    /// Concurrent request loops (tasks).
    #[arg(long, default_value_t = 32, value_parser = clap::value_parser!(u32).range(1..=4096))]
    pub(crate) concurrency: u32,
    /// HTTP request and answer bodies: `json`, or `protobuf` (the gRPC messages as
    /// `application/x-protobuf`; ops fk and compute).
    #[arg(long, value_enum, default_value_t = HttpBody::Json)]
    pub(crate) http_body: HttpBody,
    /// gRPC channels (TCP connections) shared round-robin by the tasks [default: one
    /// per task]. HTTP always uses one connection per task.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=4096))]
    pub(crate) connections: Option<u32>,
    /// Run length, e.g. 10s, 500ms, 2m [default: 10s unless --requests is given].
    #[arg(long, value_parser = parse_duration)]
    pub(crate) duration: Option<Duration>,
    /// Total requests to send (across all tasks); with --duration too, whichever
    /// ends first; alone, the run still stops after 10 minutes.
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    pub(crate) requests: Option<u64>,
    /// Open-loop pacing: total requests per second, scheduled evenly. Latency is
    /// then measured from each request's scheduled start when it is sent more
    /// than 2 ms late (all tasks busy), so queueing delay is not hidden.
    #[arg(long, value_parser = parse_rate)]
    pub(crate) rate: Option<f64>,
    /// Per-request timeout (counted as an error `timeout`).
    #[arg(long, value_parser = parse_duration, default_value = "30s")]
    pub(crate) timeout: Duration,
    /// Seed of the random configurations.
    #[arg(long, default_value_t = 1)]
    pub(crate) seed: u64,
    /// Write the results and parameters as JSON to this file (`-`: to stdout, and the
    /// text summary to stderr).
    #[arg(long, value_name = "FILE")]
    pub(crate) json: Option<PathBuf>,
    /// No progress bar (it is also off when stderr is not a terminal).
    #[arg(long)]
    pub(crate) no_progress: bool,
    /// Worker threads of this process's tokio runtime (0 = one per core).
    #[arg(long, default_value_t = 0)]
    pub(crate) client_threads: usize,
    /// CPU pool size of the in-process service (inproc, --spawn-server; 0 = one per
    /// core).
    #[arg(long, default_value_t = 0)]
    pub(crate) server_threads: usize,
    /// Robots directory of the in-process service (inproc, --spawn-server).
    #[arg(long, default_value = "robots")]
    pub(crate) robots_dir: PathBuf,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum Transport {
    Grpc,
    Http,
    Inproc,
}

impl Transport {
    pub(crate) fn name(self) -> &'static str {
        match self {
            Transport::Grpc => "grpc",
            Transport::Http => "http",
            Transport::Inproc => "inproc",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum Op {
    Fk,
    Jacobian,
    InverseVelocity,
    Singularity,
    StaticTorque,
    /// Frame twists [ω; v] (K×6 per configuration) at q̇ = a fixed n-vector.
    FrameVelocity,
    /// The Jacobian's time derivative J̇ (6×n) and the drift J̇q̇ (6) at q̇ = a fixed
    /// n-vector.
    JacobianDerivative,
    Compute,
    /// Position IK: the targets are the FK (by the server under test, before the run)
    /// of the random configurations, solved from the default seed.
    Ik,
    Health,
}

impl Op {
    /// The operation's name: the `--op` value, and the last segment of its HTTP path.
    pub(crate) fn name(self) -> &'static str {
        match self {
            Op::Fk => "fk",
            Op::Jacobian => "jacobian",
            Op::InverseVelocity => "inverse-velocity",
            Op::Singularity => "singularity",
            Op::StaticTorque => "static-torque",
            Op::FrameVelocity => "frame-velocity",
            Op::JacobianDerivative => "jacobian-derivative",
            Op::Compute => "compute",
            Op::Ik => "ik",
            Op::Health => "health",
        }
    }

    /// The result parts a request of this operation computes.
    pub(crate) fn parts(self) -> &'static [Part] {
        match self {
            Op::Fk => &[Part::Fk],
            Op::Jacobian => &[Part::Jacobian],
            Op::InverseVelocity => &[Part::Velocity],
            Op::Singularity => &[Part::Singularity],
            Op::StaticTorque => &[Part::Torque],
            Op::FrameVelocity => &[Part::FrameVelocity],
            Op::JacobianDerivative => &[Part::JacobianDerivative],
            Op::Compute => &[Part::Fk, Part::Jacobian, Part::Singularity, Part::Torque],
            Op::Ik => &[Part::Ik],
            Op::Health => &[],
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Part {
    Fk,
    Jacobian,
    Velocity,
    Singularity,
    Torque,
    FrameVelocity,
    JacobianDerivative,
    Ik,
}

/// `--pose-format`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum PoseFormatArg {
    Matrix,
    Xyzquat,
}

impl PoseFormatArg {
    /// Numbers per pose.
    pub(crate) fn width(self) -> usize {
        match self {
            PoseFormatArg::Matrix => 16,
            PoseFormatArg::Xyzquat => 7,
        }
    }
}

/// An option of a part that `--with` turns on (see [`crate::workload::Extras`] for
/// the values sent).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum Extra {
    Weights,
    AdaptiveDamping,
    VelocityLimits,
    Manipulability,
    JointLimits,
    Gradient,
    Ellipsoids,
    Payload,
    EffortLimits,
    Capacity,
}

impl Extra {
    /// The part the option belongs to.
    pub(crate) fn part(self) -> Part {
        match self {
            Extra::Weights
            | Extra::AdaptiveDamping
            | Extra::VelocityLimits
            | Extra::Manipulability
            | Extra::JointLimits => Part::Velocity,
            Extra::Gradient | Extra::Ellipsoids => Part::Singularity,
            Extra::Payload | Extra::EffortLimits | Extra::Capacity => Part::Torque,
        }
    }
}

/// The `--with` options, refused when the op has not their part, or when both
/// nullspace objectives are asked for.
pub(crate) fn check_extras(op: Op, with: &[Extra]) -> Result<(), String> {
    for e in with {
        if !op.parts().contains(&e.part()) {
            let name = e
                .to_possible_value()
                .map_or_else(String::new, |v| v.get_name().to_string());
            return Err(format!(
                "--with {name} is an option of {:?}, which --op {} has not",
                e.part(),
                op.name()
            ));
        }
    }
    if with.contains(&Extra::Manipulability) && with.contains(&Extra::JointLimits) {
        return Err("--with manipulability and joint-limits: one nullspace objective".into());
    }
    Ok(())
}

/// Body encoding of the HTTP transport.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum HttpBody {
    Json,
    Protobuf,
}

pub(crate) fn parse_duration(s: &str) -> Result<Duration, String> {
    let s = s.trim();
    let split = s
        .find(|c: char| !(c.is_ascii_digit() || c == '.'))
        .unwrap_or(s.len());
    let (num, unit) = s.split_at(split);
    let v: f64 = num
        .parse()
        .map_err(|_| format!("`{s}`: expected a number with a unit, e.g. 10s, 500ms, 2m"))?;
    let secs = match unit {
        "" | "s" => v,
        "ms" => v / 1e3,
        "us" | "µs" => v / 1e6,
        "m" | "min" => v * 60.0,
        "h" => v * 3600.0,
        _ => return Err(format!("`{s}`: unknown unit `{unit}` (h, m, s, ms, us)")),
    };
    if !secs.is_finite() || secs <= 0.0 || secs > 86_400.0 {
        return Err(format!("`{s}`: must be more than 0 and at most 24h"));
    }
    Ok(Duration::from_secs_f64(secs))
}

pub(crate) fn parse_rate(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}`: expected requests per second, e.g. 500"))?;
    if !v.is_finite() || v <= 0.0 || v > 1e9 {
        return Err(format!("`{s}`: must be more than 0 and at most 1e9"));
    }
    Ok(v)
}

/// `--robot` goes into URLs: a cache name or an id, nothing else.
pub(crate) fn check_robot_name(robot: &str) -> Result<(), String> {
    let ok = !robot.is_empty()
        && robot.len() <= 200
        && !robot.bytes().all(|b| b == b'.')
        && robot
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || matches!(b, b'_' | b'.' | b'-' | b':'));
    if ok {
        Ok(())
    } else {
        Err(format!(
            "--robot `{robot}`: expected a cache name (A-Z a-z 0-9 _ . -) or an id (sha256:…)"
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(args: &[&str]) -> Result<Args, clap::Error> {
        Args::try_parse_from(std::iter::once("kinserve-load").chain(args.iter().copied()))
    }

    #[test]
    fn parses_durations_and_rates() {
        assert_eq!(parse_duration("10s"), Ok(Duration::from_secs(10)));
        assert_eq!(parse_duration("250ms"), Ok(Duration::from_millis(250)));
        assert_eq!(parse_duration("2m"), Ok(Duration::from_secs(120)));
        assert_eq!(parse_duration("1.5"), Ok(Duration::from_millis(1500)));
        for bad in ["", "0s", "-1s", "5x", "s", "25h", "1e3s"] {
            assert!(parse_duration(bad).is_err(), "{bad}");
        }
        assert_eq!(parse_rate("500"), Ok(500.0));
        for bad in ["0", "-3", "inf", "NaN", "x"] {
            assert!(parse_rate(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn robot_names() {
        assert!(check_robot_name("panda").is_ok());
        assert!(check_robot_name("sha256:0db0").is_ok());
        for bad in ["", "a/b", "a b", "a?x=1", "../x", "..", "."] {
            assert!(check_robot_name(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn the_command_line_is_consistent() {
        use clap::CommandFactory;
        Args::command().debug_assert();
    }

    #[test]
    fn defaults_are_those_of_the_help() {
        let a = parse(&[]).expect("no arguments");
        assert_eq!(a.transport, Transport::Grpc);
        assert_eq!(a.op, Op::Fk);
        assert_eq!(a.robot, "panda");
        assert_eq!((a.batch, a.concurrency), (1000, 32));
        assert_eq!(a.http_body, HttpBody::Json);
        assert_eq!(
            (a.connections, a.duration, a.requests, a.rate),
            (None, None, None, None)
        );
        assert_eq!(a.timeout, Duration::from_secs(30));
        assert_eq!(a.seed, 1);
        assert_eq!((a.client_threads, a.server_threads), (0, 0));
        assert_eq!(a.robots_dir, PathBuf::from("robots"));
        assert!(!a.spawn_server && !a.allow_remote && !a.no_progress && a.json.is_none());
    }

    #[test]
    fn the_flags_of_the_benches_parse() {
        // benches/wire.sh's and tools/overload.sh's command lines.
        let a = parse(&[
            "--no-progress",
            "--duration",
            "6s",
            "--robot",
            "ur5e",
            "--json",
            "out.json",
            "--transport",
            "http",
            "--http-body",
            "protobuf",
            "--target",
            "127.0.0.1:8080",
            "--op",
            "inverse-velocity",
            "--batch",
            "1",
            "--concurrency",
            "32",
            "--connections",
            "1",
            "--client-threads",
            "1",
            "--rate",
            "20",
        ])
        .expect("parses");
        assert!(a.no_progress);
        assert_eq!(a.duration, Some(Duration::from_secs(6)));
        assert_eq!(a.transport, Transport::Http);
        assert_eq!(a.http_body, HttpBody::Protobuf);
        assert_eq!(a.op, Op::InverseVelocity);
        assert_eq!((a.batch, a.concurrency, a.connections), (1, 32, Some(1)));
        assert_eq!((a.client_threads, a.rate), (1, Some(20.0)));
        assert_eq!(a.json, Some(PathBuf::from("out.json")));
        for op in [
            "fk",
            "jacobian",
            "singularity",
            "static-torque",
            "frame-velocity",
            "jacobian-derivative",
            "compute",
            "ik",
            "health",
        ] {
            assert_eq!(parse(&["--op", op]).expect(op).op.name(), op);
        }
        for t in ["grpc", "http", "inproc"] {
            assert_eq!(parse(&["--transport", t]).expect(t).transport.name(), t);
        }
    }

    #[test]
    fn bad_command_lines_are_refused() {
        for bad in [
            &["--batch", "0"][..],
            &["--batch", "1000001"],
            &["--concurrency", "0"],
            &["--concurrency", "4097"],
            &["--connections", "0"],
            &["--requests", "0"],
            &["--duration", "0s"],
            &["--rate", "0"],
            &["--op", "teleport"],
            &["--transport", "udp"],
            &["--spawn-server", "--target", "127.0.0.1:1"],
        ] {
            assert!(parse(bad).is_err(), "{bad:?}");
        }
    }
}
