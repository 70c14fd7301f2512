//! Reaching the server: the address (`--target`, checked to be loopback unless
//! --allow-remote, or the spawned server's), one connection per task, and the robot's
//! description read over the first of them.

use std::net::SocketAddr;

use kinserve::server::Running;

use crate::args::{Args, Op, Transport};
use crate::call::Conn;
use crate::grpc::GrpcConn;
use crate::workload::RobotInfo;
use crate::{grpc, http, inproc};

/// The tasks' connections, with the address they reach (`None` in process) and the
/// robot's description (`None` for `--op health`).
pub(crate) struct Connected {
    pub(crate) target: Option<SocketAddr>,
    pub(crate) conns: Vec<Conn>,
    pub(crate) info: Option<RobotInfo>,
}

/// `concurrency` connections (gRPC: over `connections` channels shared round-robin).
pub(crate) async fn connect(
    args: &Args,
    spawned: Option<&Running>,
    concurrency: usize,
    connections: usize,
) -> Result<Connected, String> {
    let health = args.op == Op::Health;
    match args.transport {
        Transport::Grpc => {
            let addr = resolve_target(args, spawned).await?;
            let mut channels = Vec::with_capacity(connections);
            for _ in 0..connections {
                channels.push(grpc::channel(addr, args.timeout).await?);
            }
            let info = match (health, channels.first()) {
                (false, Some(ch)) => Some(grpc::describe(ch.clone(), &args.robot).await?),
                _ => None,
            };
            let conns = (0..concurrency)
                .filter_map(|i| channels.get(i % connections).cloned())
                .map(|ch| Conn::Grpc(Box::new(GrpcConn::new(ch))))
                .collect();
            Ok(Connected {
                target: Some(addr),
                conns,
                info,
            })
        }
        Transport::Http => {
            let addr = resolve_target(args, spawned).await?;
            let mut clients = Vec::with_capacity(concurrency);
            for _ in 0..concurrency {
                clients.push(http::client(args.timeout)?);
            }
            let info = match (health, clients.first()) {
                (false, Some(c)) => {
                    Some(http::describe(c, &format!("http://{addr}"), &args.robot).await?)
                }
                _ => None,
            };
            Ok(Connected {
                target: Some(addr),
                conns: clients.into_iter().map(Conn::Http).collect(),
                info,
            })
        }
        Transport::Inproc => {
            let service = inproc::service(args)?;
            let info = if health {
                None
            } else {
                Some(inproc::describe(&service, &args.robot)?)
            };
            let conns = (0..concurrency)
                .map(|_| Conn::Inproc(service.clone()))
                .collect();
            Ok(Connected {
                target: None,
                conns,
                info,
            })
        }
    }
}

/// The address to load: the spawned server's, or --target (checked to be loopback
/// unless --allow-remote).
async fn resolve_target(args: &Args, spawned: Option<&Running>) -> Result<SocketAddr, String> {
    if let Some(r) = spawned {
        return Ok(match args.transport {
            Transport::Http => r.http_addr,
            _ => r.grpc_addr,
        });
    }
    let given = args.target.clone().unwrap_or_else(|| match args.transport {
        Transport::Http => "127.0.0.1:8080".into(),
        _ => "127.0.0.1:50051".into(),
    });
    let hostport = given
        .trim()
        .trim_start_matches("http://")
        .trim_end_matches('/');
    if hostport.is_empty() || hostport.contains('/') {
        return Err(format!("--target `{given}`: expected host:port"));
    }
    let addrs: Vec<SocketAddr> = tokio::net::lookup_host(hostport)
        .await
        .map_err(|e| format!("--target `{given}`: {e}"))?
        .collect();
    let addr = addrs
        .iter()
        .find(|a| a.is_ipv4())
        .or_else(|| addrs.first())
        .copied()
        .ok_or_else(|| format!("--target `{given}`: no address"))?;
    if !addr.ip().is_loopback() && !args.allow_remote {
        return Err(format!(
            "--target `{given}` ({addr}) is not a loopback address; add --allow-remote to load it"
        ));
    }
    Ok(addr)
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    fn args(a: &[&str]) -> Args {
        Args::try_parse_from(std::iter::once("kinserve-load").chain(a.iter().copied()))
            .expect("parses")
    }

    #[tokio::test]
    async fn targets_are_loopback_unless_allowed() {
        let ok = |a: &[&str]| {
            let a = args(a);
            async move { resolve_target(&a, None).await }
        };
        assert_eq!(ok(&[]).await, Ok(SocketAddr::from(([127, 0, 0, 1], 50051))));
        assert_eq!(
            ok(&["--transport", "http"]).await,
            Ok(SocketAddr::from(([127, 0, 0, 1], 8080)))
        );
        assert_eq!(
            ok(&["--target", "http://127.0.0.1:9/"]).await,
            Ok(SocketAddr::from(([127, 0, 0, 1], 9)))
        );
        let e = ok(&["--target", "10.1.2.3:50051"])
            .await
            .expect_err("remote");
        assert!(e.contains("--allow-remote"), "{e}");
        assert_eq!(
            ok(&["--target", "10.1.2.3:50051", "--allow-remote"]).await,
            Ok(SocketAddr::from(([10, 1, 2, 3], 50051)))
        );
        for bad in ["", "127.0.0.1:1/x", "127.0.0.1"] {
            assert!(ok(&["--target", bad]).await.is_err(), "{bad}");
        }
    }
}
