//! `kinserve`: the robot kinematics server (HTTP/JSON and gRPC over one service).

use clap::Parser;
use kinserve::server::{ServerConfig, start};

/// Default of `--log`.
const DEFAULT_LOG: &str = "info";

/// Robot kinematics microservice: batched FK, Jacobians, pseudo-inverse velocities,
/// singularity analysis and static torques over HTTP/JSON and gRPC.
///
/// Every flag can also be set through its environment variable (KINSERVE_…).
#[derive(Debug, Parser)]
#[command(name = "kinserve", version, about, long_about = None)]
struct Args {
    /// The server's flags, their help and their defaults: [`ServerConfig`] (and
    /// [`kinserve::service::Limits`] in it).
    #[command(flatten)]
    server: ServerConfig,
    /// Log filter (tracing EnvFilter syntax).
    #[arg(long, env = "KINSERVE_LOG", default_value = DEFAULT_LOG)]
    log: String,
}

impl Args {
    /// Without the empty extra robot directories (`KINSERVE_EXTRA_ROBOTS_DIRS=""` or
    /// `a,,b`: an empty entry means none).
    fn without_empty_dirs(mut self) -> Self {
        self.server
            .extra_robots_dirs
            .retain(|d| !d.as_os_str().is_empty());
        self
    }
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
    let args = Args::parse().without_empty_dirs();
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_new(&args.log)
                .unwrap_or_else(|_| DEFAULT_LOG.into()),
        )
        .init();
    let runtime = match args.server.runtime() {
        Ok(rt) => rt,
        Err(e) => {
            eprintln!("kinserve: cannot start the runtime: {e}");
            return std::process::ExitCode::FAILURE;
        }
    };
    let cfg = args.server;
    let admin_token = cfg.admin_token.is_some();
    let robots_dir = cfg.robots_dir.clone().unwrap_or_default();
    let extra_dirs = cfg.extra_robots_dirs.clone();
    runtime.block_on(async move {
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
            admin_token,
            "kinserve listening: HTTP/JSON on http://{} , gRPC on {}",
            running.http_addr,
            running.grpc_addr
        );
        tracing::info!(robots = ?running.bundled, extra_dirs = ?extra_dirs, "loaded {} bundled robots from {}", running.bundled.len(), robots_dir.display());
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
    use std::collections::BTreeMap;
    use std::path::PathBuf;
    use std::time::Duration;

    use clap::CommandFactory;

    use super::*;

    fn parse(args: &[&str]) -> Result<Args, clap::Error> {
        Args::try_parse_from(std::iter::once("kinserve").chain(args.iter().copied()))
            .map(Args::without_empty_dirs)
    }

    #[test]
    fn extra_robot_dirs_repeat_and_split_on_commas() {
        let a = parse(&["--extra-robots-dir", "a", "--extra-robots-dir", "b, c"]).expect("parse");
        assert_eq!(
            a.server.extra_robots_dirs,
            [PathBuf::from("a"), PathBuf::from("b"), PathBuf::from("c")]
        );
        // An empty value (as an empty KINSERVE_EXTRA_ROBOTS_DIRS gives) means none.
        let a = parse(&["--extra-robots-dir", ""]).expect("parse");
        assert!(a.server.extra_robots_dirs.is_empty());
        let a = parse(&["--extra-robots-dir", "a,,b"]).expect("parse");
        assert_eq!(a.server.extra_robots_dirs.len(), 2);
        assert_eq!(a.server.robots_dir, Some(PathBuf::from("robots")));
    }

    #[test]
    fn grpc_max_connection_age_defaults_to_off() {
        let a = parse(&[]).expect("parse");
        assert_eq!(a.server.grpc_max_connection_age, None);
        let a = parse(&["--grpc-max-connection-age-ms", "120000"]).expect("parse");
        assert_eq!(
            a.server.grpc_max_connection_age,
            Some(Duration::from_secs(120))
        );
        let a = parse(&["--grpc-max-connection-age-ms", "0"]).expect("parse");
        assert_eq!(a.server.grpc_max_connection_age, None);
        assert!(parse(&["--grpc-max-connection-age-ms", "-1"]).is_err());
    }

    #[test]
    fn durations_are_given_in_milliseconds() {
        let a =
            parse(&["--request-timeout-ms", "1500", "--shutdown-grace-ms", "250"]).expect("parse");
        assert_eq!(a.server.limits.request_timeout, Duration::from_millis(1500));
        assert_eq!(a.server.shutdown_grace, Duration::from_millis(250));
        assert!(parse(&["--request-timeout-ms", "1.5"]).is_err());
        assert!(parse(&["--shutdown-grace-ms", "-1"]).is_err());
    }

    /// The flags' defaults and `ServerConfig::default()` (which the library and the
    /// tests use) are the same values.
    #[test]
    fn flag_defaults_are_the_config_defaults() {
        let a = parse(&[]).expect("parse");
        assert_eq!(
            format!("{:?}", a.server),
            format!("{:?}", ServerConfig::default())
        );
        assert_eq!(a.log, DEFAULT_LOG);
    }

    /// The README's configuration table (`| `--flag` | `KINSERVE_…` | default … |`)
    /// lists every flag with its variable and its default as `kinserve --help` does: a
    /// number, a number of KiB / MiB / GiB, a word, or "none" for a flag without one.
    #[test]
    fn readme_configuration_table_matches_the_flags() {
        let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md"))
            .expect("README.md");
        let section = readme
            .split("\n## Configuration\n")
            .nth(1)
            .expect("a ## Configuration section");
        let ticked = |cell: &str| -> String {
            let mut parts = cell.split('`');
            parts.next();
            parts.next().unwrap_or_default().to_string()
        };
        let mut table = BTreeMap::new();
        for line in section
            .lines()
            .take_while(|l| !l.starts_with("## "))
            .filter(|l| l.starts_with("| `--"))
        {
            let cells: Vec<&str> = line.split('|').map(str::trim).collect();
            assert!(cells.len() >= 5, "a row of three cells: {line}");
            let flag = ticked(cells[1]);
            let row = (ticked(cells[2]), cells[3].to_string());
            assert!(table.insert(flag, row).is_none(), "a flag twice: {line}");
        }
        let cmd = Args::command();
        let mut flags = BTreeMap::new();
        for arg in cmd.get_arguments() {
            let Some(long) = arg.get_long() else { continue };
            if matches!(long, "help" | "version") {
                continue;
            }
            let env = arg
                .get_env()
                .map(|e| e.to_string_lossy().into_owned())
                .unwrap_or_default();
            let default: Vec<String> = arg
                .get_default_values()
                .iter()
                .map(|v| v.to_string_lossy().into_owned())
                .collect();
            flags.insert(format!("--{long}"), (env, default));
        }
        assert_eq!(
            table.keys().collect::<Vec<_>>(),
            flags.keys().collect::<Vec<_>>(),
            "the README's table lists the flags of --help"
        );
        let mut wrong = Vec::new();
        for (flag, (env, default)) in &flags {
            let (readme_env, readme_default) = &table[flag];
            if readme_env != env {
                wrong.push(format!(
                    "{flag}: variable {readme_env:?}, --help says {env:?}"
                ));
            }
            let mut words = readme_default
                .split(|c: char| c.is_whitespace() || c == ';' || c == ',')
                .filter(|w| !w.is_empty());
            let first = words.next().unwrap_or_default();
            let readme_value = match words.next() {
                Some("KiB") => first.parse::<u64>().ok().map(|n| n << 10),
                Some("MiB") => first.parse::<u64>().ok().map(|n| n << 20),
                Some("GiB") => first.parse::<u64>().ok().map(|n| n << 30),
                _ => None,
            }
            .map_or(first.to_string(), |n| n.to_string());
            let ok = match default.as_slice() {
                [] => readme_value == "none",
                [d] => &readme_value == d,
                _ => false,
            };
            if !ok {
                wrong.push(format!(
                    "{flag}: default {readme_default:?}, --help says {default:?}"
                ));
            }
        }
        assert!(
            wrong.is_empty(),
            "the README's configuration table: {wrong:#?}"
        );
    }
}
