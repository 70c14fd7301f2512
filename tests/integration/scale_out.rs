//! What a horizontally scaled deployment relies on: extra robot directories (a
//! Kubernetes ConfigMap volume) loaded next to the bundled robots, and gRPC
//! connections that the server rotates (GOAWAY after `max_connection_age`) so that
//! clients rebalance over new replicas.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Duration;

use kinserve::api::grpc::pb;
use kinserve::api::grpc::pb::kinematics_client::KinematicsClient;
use kinserve::api::grpc::pb::robots_client::RobotsClient;
use kinserve::server::{Running, ServerConfig, start};
use tokio::net::{TcpListener, TcpStream};

fn robots_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("robots")
}

fn config() -> ServerConfig {
    ServerConfig {
        http_addr: "127.0.0.1:0".parse().expect("addr"),
        grpc_addr: "127.0.0.1:0".parse().expect("addr"),
        robots_dir: Some(robots_dir()),
        threads: 1,
        shutdown_grace: Duration::from_secs(5),
        ..ServerConfig::default()
    }
}

/// A fresh directory under the target dir's tmp (removed at the end of the test).
struct TempDir(PathBuf);

impl TempDir {
    fn new(tag: &str) -> TempDir {
        let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
            .join(format!("scale_out-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("create temp dir");
        TempDir(dir)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// A Kubernetes ConfigMap volume: the files are symlinks into `..data/`, a symlink
/// to a timestamped directory.
fn configmap_volume(dir: &std::path::Path, files: &[(&str, &str)]) {
    let stamped = dir.join("..2026_12_13_00_00_00.000000001");
    std::fs::create_dir_all(&stamped).expect("stamped dir");
    for (name, text) in files {
        std::fs::write(stamped.join(name), text).expect("write");
    }
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink("..2026_12_13_00_00_00.000000001", dir.join("..data"))
            .expect("..data");
        for (name, _) in files {
            std::os::unix::fs::symlink(format!("..data/{name}"), dir.join(name))
                .expect("file link");
        }
    }
    #[cfg(not(unix))]
    for (name, text) in files {
        std::fs::write(dir.join(name), text).expect("write");
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn extra_robot_dirs_add_bundled_robots() {
    let tmp = TempDir::new("extra");
    let urdf = std::fs::read_to_string(robots_dir().join("planar_3r.urdf")).expect("urdf");
    let dh = std::fs::read_to_string(robots_dir().join("planar_2r.dh.json")).expect("dh");
    configmap_volume(
        &tmp.0,
        &[("site_arm.urdf", &urdf), ("site_2r.dh.json", &dh)],
    );
    let running: Running = start(ServerConfig {
        extra_robots_dirs: vec![tmp.0.clone()],
        ..config()
    })
    .await
    .expect("start");
    assert!(running.bundled.iter().any(|n| n == "planar_2r"));
    assert!(running.bundled.iter().any(|n| n == "site_arm"));
    assert!(running.bundled.iter().any(|n| n == "site_2r"));

    let url = format!("http://{}", running.grpc_addr);
    let mut robots = RobotsClient::connect(url.clone()).await.expect("connect");
    let got = robots
        .get(pb::GetRequest {
            robot: "site_arm".into(),
        })
        .await
        .expect("get")
        .into_inner()
        .robot
        .expect("robot");
    assert!(got.bundled, "robots of an extra directory are bundled");
    assert_eq!(got.dof, 3);
    let err = robots
        .delete(pb::DeleteRequest {
            robot: "site_2r".into(),
        })
        .await
        .expect_err("bundled robots cannot be deleted");
    assert_eq!(err.code(), tonic::Code::FailedPrecondition);

    let mut kin = KinematicsClient::connect(url).await.expect("connect");
    let fk = kin
        .forward_kinematics(pb::ForwardKinematicsRequest {
            robot: "site_2r".into(),
            q: vec![0.0, 0.0],
            ..Default::default()
        })
        .await
        .expect("fk")
        .into_inner()
        .fk
        .expect("fk result");
    // Stretched out along x: a1 + a2 = 1.8 m.
    assert!((fk.poses[3] - 1.8).abs() < 1e-12, "{:?}", fk.poses);
    running.shutdown().await.expect("shutdown");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_name_clashing_with_different_content_fails_start_up() {
    let tmp = TempDir::new("clash");
    let other = std::fs::read_to_string(robots_dir().join("planar_3r.urdf")).expect("urdf");
    std::fs::write(tmp.0.join("planar_2r.urdf"), other).expect("write");
    let err = start(ServerConfig {
        extra_robots_dirs: vec![tmp.0.clone()],
        ..config()
    })
    .await
    .expect_err("a clashing robot name must not start");
    let msg = err.to_string();
    assert!(msg.contains("planar_2r.urdf"), "names the file: {msg}");

    // The same content under the same name is harmless.
    let tmp2 = TempDir::new("same");
    let same = std::fs::read_to_string(robots_dir().join("planar_2r.urdf")).expect("urdf");
    std::fs::write(tmp2.0.join("planar_2r.urdf"), same).expect("write");
    let running = start(ServerConfig {
        extra_robots_dirs: vec![tmp2.0.clone()],
        ..config()
    })
    .await
    .expect("same content starts");
    running.shutdown().await.expect("shutdown");

    let missing = start(ServerConfig {
        extra_robots_dirs: vec![tmp.0.join("does-not-exist")],
        ..config()
    })
    .await
    .expect_err("a missing directory is an error");
    assert!(missing.to_string().contains("does-not-exist"), "{missing}");
}

/// What a [`counting_proxy`] saw.
#[derive(Default)]
struct Seen {
    /// Connections accepted.
    opened: AtomicUsize,
    /// Connections the server side ended.
    closed: AtomicUsize,
    /// HTTP/2 GOAWAY frames from the server.
    goaways: AtomicUsize,
}

/// Counts the HTTP/2 GOAWAY frames (type 7) in the server-to-client byte stream
/// (frames: 3-byte length, 1-byte type, 1-byte flags, 4-byte stream id, payload).
#[derive(Default)]
struct FrameScanner {
    buf: Vec<u8>,
}

impl FrameScanner {
    fn feed(&mut self, bytes: &[u8]) -> usize {
        self.buf.extend_from_slice(bytes);
        let mut goaways = 0;
        let mut at = 0;
        while self.buf.len() >= at + 9 {
            let len =
                u32::from_be_bytes([0, self.buf[at], self.buf[at + 1], self.buf[at + 2]]) as usize;
            if self.buf.len() < at + 9 + len {
                break;
            }
            if self.buf[at + 3] == 7 {
                goaways += 1;
            }
            at += 9 + len;
        }
        self.buf.drain(..at);
        goaways
    }
}

/// A TCP proxy in front of the gRPC port that counts connections and GOAWAY frames.
async fn counting_proxy(upstream: std::net::SocketAddr) -> (std::net::SocketAddr, Arc<Seen>) {
    use tokio::io::{AsyncReadExt, AsyncWriteExt};
    let listener = TcpListener::bind("127.0.0.1:0").await.expect("bind proxy");
    let addr = listener.local_addr().expect("proxy addr");
    let seen = Arc::new(Seen::default());
    tokio::spawn({
        let seen = seen.clone();
        async move {
            while let Ok((client, _)) = listener.accept().await {
                seen.opened.fetch_add(1, Ordering::SeqCst);
                let seen = seen.clone();
                tokio::spawn(async move {
                    let Ok(server) = TcpStream::connect(upstream).await else {
                        return;
                    };
                    let (mut client_rx, mut client_tx) = client.into_split();
                    let (mut server_rx, mut server_tx) = server.into_split();
                    let up = tokio::spawn(async move {
                        let _ = tokio::io::copy(&mut client_rx, &mut server_tx).await;
                        let _ = server_tx.shutdown().await;
                    });
                    let mut scanner = FrameScanner::default();
                    let mut buf = vec![0u8; 64 * 1024];
                    loop {
                        match server_rx.read(&mut buf).await {
                            Ok(0) | Err(_) => break,
                            Ok(k) => {
                                let g = scanner.feed(&buf[..k]);
                                seen.goaways.fetch_add(g, Ordering::SeqCst);
                                if client_tx.write_all(&buf[..k]).await.is_err() {
                                    break;
                                }
                            }
                        }
                    }
                    let _ = client_tx.shutdown().await;
                    seen.closed.fetch_add(1, Ordering::SeqCst);
                    up.abort();
                });
            }
        }
    });
    (addr, seen)
}

async fn fk_2r(kin: &mut KinematicsClient<tonic::transport::Channel>) -> Vec<f64> {
    kin.forward_kinematics(pb::ForwardKinematicsRequest {
        robot: "planar_2r".into(),
        q: vec![0.3, -1.1],
        ..Default::default()
    })
    .await
    .expect("fk across connection rotation")
    .into_inner()
    .fk
    .expect("fk result")
    .poses
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn grpc_connections_are_rotated_after_max_connection_age() {
    let age = Duration::from_millis(300);
    let running = start(ServerConfig {
        grpc_max_connection_age: Some(age),
        ..config()
    })
    .await
    .expect("start");
    let (proxy, seen) = counting_proxy(running.grpc_addr).await;
    let connected = std::time::Instant::now();
    let mut kin = KinematicsClient::connect(format!("http://{proxy}"))
        .await
        .expect("connect");
    let first = fk_2r(&mut kin).await;
    assert_eq!(seen.opened.load(Ordering::SeqCst), 1);
    assert_eq!(seen.goaways.load(Ordering::SeqCst), 0);
    // Past the age the server sends GOAWAY and closes the idle connection.
    let t0 = std::time::Instant::now();
    while seen.closed.load(Ordering::SeqCst) == 0 {
        assert!(
            t0.elapsed() < Duration::from_secs(10),
            "the server never closed the connection"
        );
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    assert!(
        connected.elapsed() >= age,
        "closed after {:?}, before the age {age:?}",
        connected.elapsed()
    );
    assert!(
        seen.goaways.load(Ordering::SeqCst) >= 1,
        "the connection is closed gracefully, with a GOAWAY"
    );
    // The same client keeps working: it reconnects (a new TCP connection).
    let again = fk_2r(&mut kin).await;
    assert_eq!(first, again, "the same answer over the new connection");
    assert_eq!(seen.opened.load(Ordering::SeqCst), 2, "one reconnection");
    running.shutdown().await.expect("shutdown");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn without_max_connection_age_a_connection_stays_open() {
    let running = start(config()).await.expect("start");
    let (proxy, seen) = counting_proxy(running.grpc_addr).await;
    let mut kin = KinematicsClient::connect(format!("http://{proxy}"))
        .await
        .expect("connect");
    let _ = fk_2r(&mut kin).await;
    tokio::time::sleep(Duration::from_millis(600)).await;
    let _ = fk_2r(&mut kin).await;
    assert_eq!(seen.opened.load(Ordering::SeqCst), 1);
    assert_eq!(seen.closed.load(Ordering::SeqCst), 0);
    assert_eq!(seen.goaways.load(Ordering::SeqCst), 0);
    drop(kin);
    running.shutdown().await.expect("shutdown");
}

/// Back-to-back calls while the server rotates connections every 100 ms. A GOAWAY
/// tells the client which streams the server never processed, so they are safe to
/// resend: grpc-core (Python, C++), grpc-go and grpc-java do that by themselves
/// (`clients/python/tests/test_server_flags.py` checks it for grpcio), but a tonic /
/// hyper client reports such a call as CANCELLED ("connection closed") or
/// UNAVAILABLE, so a Rust client retries it once: every call then succeeds.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn calls_back_to_back_survive_connection_rotation() {
    let running = start(ServerConfig {
        grpc_max_connection_age: Some(Duration::from_millis(100)),
        ..config()
    })
    .await
    .expect("start");
    let (proxy, seen) = counting_proxy(running.grpc_addr).await;
    let mut kin = KinematicsClient::connect(format!("http://{proxy}"))
        .await
        .expect("connect");
    let request = || pb::ForwardKinematicsRequest {
        robot: "planar_2r".into(),
        q: vec![0.3, -1.1],
        ..Default::default()
    };
    let t0 = std::time::Instant::now();
    let (mut calls, mut retried) = (0, 0);
    while t0.elapsed() < Duration::from_millis(1200) {
        let first = kin.forward_kinematics(request()).await;
        let answer = match first {
            Ok(a) => a,
            Err(e) => {
                assert!(
                    matches!(e.code(), tonic::Code::Cancelled | tonic::Code::Unavailable),
                    "only a call the closing connection dropped may fail: {e:?}"
                );
                retried += 1;
                kin.forward_kinematics(request())
                    .await
                    .expect("the retry on a fresh connection succeeds")
            }
        };
        assert_eq!(answer.into_inner().fk.expect("fk").poses.len(), 16);
        calls += 1;
    }
    assert!(calls > 20, "{calls} calls");
    let opened = seen.opened.load(Ordering::SeqCst);
    assert!(
        opened >= 3,
        "{opened} connections in 1.2 s at an age of 100 ms"
    );
    assert!(
        retried < opened,
        "{retried} retries over {opened} connections: at most the call in flight at each close"
    );
    eprintln!("{calls} calls over {opened} connections, {retried} retried");
    drop(kin);
    running.shutdown().await.expect("shutdown");
}
