//! The shared store (`--shared-store redis://…`): a real `redis-server` (on a free
//! port, its data in a temporary directory with `appendonly yes`) and three real
//! kinserve processes on it. An upload on one is computed on by the others; a
//! replacement and a deletion reach every replica within the stated bound; Redis
//! SIGKILLed and restarted mid-run loses nothing acknowledged, while computing on the
//! robots held never fails and uploads answer 503 `store_unavailable`; a replica
//! started while Redis is down serves its bundled robots and catches up; a replica
//! restarted finds every model.
//!
//! Needs `redis-server` on PATH (Debian: `apt-get install redis-server`; `.ci/run`
//! installs it): without it the test fails, saying so.

use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::{Value, json};

use kinserve::api::grpc::pb;
use tonic_health::ServingStatus;
use tonic_health::pb::HealthCheckRequest;
use tonic_health::pb::health_client::HealthClient;

use super::store::{Process, arm};

/// The gRPC health status of `service` on `p`, once it is `want` (it mirrors the
/// store's state every 200 ms) or after [`BOUND`].
async fn health(p: &Process, service: &str, want: ServingStatus) -> i32 {
    let channel = tonic::transport::Channel::from_shared(p.grpc.clone())
        .expect("uri")
        .connect()
        .await
        .expect("connect");
    let mut h = HealthClient::new(channel);
    let deadline = Instant::now() + BOUND;
    loop {
        let got = h
            .check(HealthCheckRequest {
                service: service.into(),
            })
            .await
            .expect("health")
            .into_inner()
            .status;
        if got == want as i32 || Instant::now() > deadline {
            return got;
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

/// The bound stated in docs/model-store.md (a change reaches every replica within
/// about a second while the store is up), with slack for a loaded CI machine.
const BOUND: Duration = Duration::from_secs(5);

/// A redis-server on `port` with its data in `dir`.
struct Redis {
    child: Child,
    port: u16,
    dir: PathBuf,
}

fn free_port() -> u16 {
    let l = std::net::TcpListener::bind("127.0.0.1:0").expect("bind");
    l.local_addr().expect("addr").port()
}

impl Redis {
    fn start(port: u16, dir: PathBuf) -> Redis {
        std::fs::create_dir_all(&dir).expect("redis dir");
        let child = Command::new("redis-server")
            .args(["--port", &port.to_string(), "--bind", "127.0.0.1"])
            .arg("--dir")
            .arg(&dir)
            .args([
                "--save",
                "",
                "--appendonly",
                "yes",
                "--appendfsync",
                "always",
            ])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap_or_else(|e| {
                panic!(
                    "cannot start redis-server ({e}): the shared-store tests need it on PATH; \
                     install it (Debian: `apt-get install redis-server`; .ci/run installs it)"
                )
            });
        let r = Redis { child, port, dir };
        let deadline = Instant::now() + Duration::from_secs(20);
        loop {
            let ok = redis::Client::open(r.url())
                .and_then(|c| c.get_connection_with_timeout(Duration::from_millis(200)))
                .and_then(|mut c| redis::cmd("PING").query::<String>(&mut c));
            if ok.is_ok() {
                return r;
            }
            assert!(Instant::now() < deadline, "redis-server did not answer");
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    fn url(&self) -> String {
        format!("redis://127.0.0.1:{}/0", self.port)
    }

    /// SIGKILL.
    fn kill(mut self) -> (u16, PathBuf) {
        self.child.kill().expect("SIGKILL redis");
        self.child.wait().expect("wait");
        (self.port, self.dir.clone())
    }
}

impl Drop for Redis {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

async fn upload(c: &reqwest::Client, p: &Process, name: &str, doc: &str) -> (u16, Value) {
    let r = c
        .post(format!("{}/v1/robots", p.http))
        .json(&json!({"name": name, "urdf": doc, "replace": true}))
        .send()
        .await
        .expect("upload");
    (r.status().as_u16(), r.json().await.expect("json"))
}

/// FK on `name`: (status, robot_id).
async fn fk(c: &reqwest::Client, p: &Process, name: &str) -> (u16, Value) {
    let r = c
        .post(format!("{}/v1/robots/{name}/fk", p.http))
        .json(&json!({"q": [0.1, 0.2]}))
        .send()
        .await
        .expect("fk");
    let st = r.status().as_u16();
    let body: Value = r.json().await.expect("json");
    (st, body)
}

/// The id `p` holds for `name` (None: 404).
async fn held(c: &reqwest::Client, p: &Process, name: &str) -> Option<String> {
    let r = c
        .get(format!("{}/v1/robots/{name}", p.http))
        .send()
        .await
        .expect("get");
    if r.status().as_u16() == 404 {
        return None;
    }
    let body: Value = r.json().await.expect("json");
    body["id"].as_str().map(str::to_string)
}

/// Polls until `p` holds `want` for `name`, within [`BOUND`].
async fn converges(c: &reqwest::Client, p: &Process, name: &str, want: Option<&str>) {
    let deadline = Instant::now() + BOUND;
    loop {
        let got = held(c, p, name).await;
        if got.as_deref() == want {
            return;
        }
        assert!(
            Instant::now() < deadline,
            "{} holds {got:?} for `{name}`, not {want:?}, after {BOUND:?}",
            p.http
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

async fn readyz(c: &reqwest::Client, p: &Process) -> Value {
    let r = c
        .get(format!("{}/readyz", p.http))
        .send()
        .await
        .expect("readyz");
    assert_eq!(r.status().as_u16(), 200, "a degraded replica stays ready");
    r.json().await.expect("json")
}

async fn degraded(c: &reqwest::Client, p: &Process, want: bool) {
    let deadline = Instant::now() + BOUND;
    loop {
        let r = readyz(c, p).await;
        if r.get("degraded").is_some() == want {
            return;
        }
        assert!(Instant::now() < deadline, "{}: /readyz {r}", p.http);
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn replicas_share_uploads_through_redis_and_survive_its_restart() {
    let dir = std::env::temp_dir().join(format!("kinserve-redis-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let redis = Redis::start(free_port(), dir.clone());
    let url = redis.url();
    let args = ["--shared-store", url.as_str()];
    let a = Process::start(&args);
    let b = Process::start(&args);
    let mut c3 = Process::start(&args);
    let c = reqwest::Client::new();

    // Upload on A, compute at once on B and C (a replica that does not hold a robot
    // looks it up in the store before answering `unknown robot`).
    let (st, up) = upload(&c, &a, "gripper", &arm(0.3, 0)).await;
    assert_eq!(st, 201, "{up}");
    let id1 = up["id"].as_str().expect("id").to_string();
    for p in [&b, &c3] {
        let (st, r) = fk(&c, p, "gripper").await;
        assert_eq!(st, 200, "{r}");
        assert_eq!(r["robot_id"], id1.as_str(), "the answer says which version");
    }

    // By content id too: a replica that does not hold it yet looks it up.
    let (st, up) = upload(&c, &a, "byid", &arm(0.35, 0)).await;
    assert_eq!(st, 201, "{up}");
    let byid = up["id"].as_str().expect("id").to_string();
    let (st, r) = fk(&c, &b, &byid).await;
    assert_eq!(st, 200, "{r}");
    assert_eq!(r["robot_id"], byid.as_str());

    // A replacement on B reaches A and C; a deletion on C reaches A and B.
    let (st, up) = upload(&c, &b, "gripper", &arm(0.5, 0)).await;
    assert_eq!(st, 200, "{up}");
    let id2 = up["id"].as_str().expect("id").to_string();
    assert_ne!(id1, id2);
    for p in [&a, &c3] {
        converges(&c, p, "gripper", Some(&id2)).await;
        assert_eq!(fk(&c, p, "gripper").await.1["robot_id"], id2.as_str());
    }
    let del = c
        .delete(format!("{}/v1/robots/gripper", c3.http))
        .send()
        .await
        .expect("delete");
    assert_eq!(del.status().as_u16(), 200);
    for p in [&a, &b] {
        converges(&c, p, "gripper", None).await;
        let (st, r) = fk(&c, p, "gripper").await;
        assert_eq!(st, 404, "{r}");
    }

    // A replica that has not heard of a name yet still refuses to overwrite it without
    // `replace`, and can delete it (it reads the name from the store first).
    let (st, up) = upload(&c, &a, "fresh", &arm(0.4, 0)).await;
    assert_eq!(st, 201, "{up}");
    let r = c
        .post(format!("{}/v1/robots", b.http))
        .json(&json!({"name": "fresh", "urdf": arm(0.45, 0)}))
        .send()
        .await
        .expect("upload");
    assert_eq!(
        r.status().as_u16(),
        409,
        "{}",
        r.text().await.unwrap_or_default()
    );
    let del = c
        .delete(format!("{}/v1/robots/fresh", c3.http))
        .send()
        .await
        .expect("delete");
    assert_eq!(del.status().as_u16(), 200);
    for p in [&a, &b] {
        converges(&c, p, "fresh", None).await;
    }
    let del = c
        .delete(format!("{}/v1/robots/byid", b.http))
        .send()
        .await
        .expect("delete");
    assert_eq!(del.status().as_u16(), 200);
    for p in [&a, &b, &c3] {
        converges(&c, p, "byid", None).await;
        assert_eq!(fk(&c, p, &byid).await.0, 404, "an id deleted everywhere");
    }

    // Acknowledged uploads on every replica, held everywhere.
    let mut acked = Vec::new();
    for (k, p) in [&a, &b, &c3, &a, &b].into_iter().enumerate() {
        let name = format!("tool{k}");
        let (st, up) = upload(&c, p, &name, &arm(0.1 + k as f64 * 0.01, 100)).await;
        assert_eq!(st, 201, "{up}");
        acked.push((name, up["id"].as_str().expect("id").to_string()));
    }
    for p in [&a, &b, &c3] {
        for (name, id) in &acked {
            converges(&c, p, name, Some(id)).await;
        }
        degraded(&c, p, false).await;
    }

    // Redis SIGKILLed: computing on the robots held goes on, uploads and deletions
    // answer 503 store_unavailable, readiness says what is degraded.
    let (port, rdir) = redis.kill();
    for p in [&a, &b, &c3] {
        degraded(&c, p, true).await;
        let r = readyz(&c, p).await;
        let why = r["degraded"][0].as_str().expect("a reason").to_string();
        assert!(why.contains("shared store") && why.contains("503"), "{why}");
        let (st, body) = upload(&c, p, "during", &arm(0.9, 0)).await;
        assert_eq!(st, 503, "{body}");
        assert_eq!(body["error"]["code"], "store_unavailable", "{body}");
        let st = c
            .delete(format!("{}/v1/robots/tool0", p.http))
            .send()
            .await
            .expect("delete")
            .status()
            .as_u16();
        assert_eq!(st, 503);
        // gRPC: the store's health name is NOT_SERVING, the others SERVING (the
        // kubelet's probe of "" keeps the pod in rotation); an upload is UNAVAILABLE.
        assert_eq!(
            health(p, "kinserve.v1.ModelStore", ServingStatus::NotServing).await,
            ServingStatus::NotServing as i32
        );
        for name in ["", "kinserve.v1.Kinematics", "kinserve.v1.Robots"] {
            let st = health(p, name, ServingStatus::Serving).await;
            assert_eq!(st, ServingStatus::Serving as i32, "{name}");
        }
        let mut robots = pb::robots_client::RobotsClient::connect(p.grpc.clone())
            .await
            .expect("connect");
        let e = robots
            .upload(pb::UploadRequest {
                name: "during".into(),
                model: Some(pb::upload_request::Model::Urdf(arm(0.9, 0))),
                ..Default::default()
            })
            .await
            .expect_err("store down");
        assert_eq!(e.code(), tonic::Code::Unavailable, "{e:?}");
        assert!(e.message().contains("shared store"), "{e:?}");
        let got = robots
            .get(pb::GetRequest {
                robot: acked[0].0.clone(),
            })
            .await
            .expect("a held robot is described")
            .into_inner();
        assert_eq!(got.robot.expect("robot").id, acked[0].1);
    }
    // A replica started while the store is down serves its bundled robots.
    let d = Process::start(&args);
    degraded(&c, &d, true).await;
    assert_eq!(fk(&c, &d, "planar_2r").await.0, 200);
    let outage = Instant::now();
    while outage.elapsed() < Duration::from_secs(2) {
        for p in [&a, &b, &c3] {
            for (name, id) in &acked {
                let (st, r) = fk(&c, p, name).await;
                assert_eq!(st, 200, "compute on a held robot while Redis is down: {r}");
                assert_eq!(r["robot_id"], id.as_str());
            }
        }
    }

    // Redis restarted on its data: nothing acknowledged is lost, every replica
    // (the one started during the outage too) catches up, uploads work again.
    let _redis = Redis::start(port, rdir);
    for p in [&a, &b, &c3, &d] {
        degraded(&c, p, false).await;
        for (name, id) in &acked {
            converges(&c, p, name, Some(id)).await;
        }
        converges(&c, p, "during", None).await;
    }
    for p in [&a, &d] {
        assert_eq!(
            health(p, "kinserve.v1.ModelStore", ServingStatus::Serving).await,
            ServingStatus::Serving as i32
        );
    }
    let (st, up) = upload(&c, &d, "after", &arm(0.7, 0)).await;
    assert_eq!(st, 201, "{up}");
    let after = up["id"].as_str().expect("id").to_string();
    acked.push(("after".into(), after.clone()));
    converges(&c, &a, "after", Some(&after)).await;

    // A replica restarted finds every model as soon as it listens.
    c3.kill();
    c3 = Process::start(&args);
    for (name, id) in &acked {
        assert_eq!(held(&c, &c3, name).await.as_deref(), Some(id.as_str()));
    }
    assert!(
        !c3.logged("loaded 6 uploaded robots from the shared store")
            .is_empty()
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A store URL that does not parse is refused at start, with the flag named.
#[test]
fn a_store_url_that_does_not_parse_is_refused_at_start() {
    let out = Command::new(env!("CARGO_BIN_EXE_kinserve"))
        .args([
            "--http-addr",
            "127.0.0.1:0",
            "--grpc-addr",
            "127.0.0.1:0",
            "--shared-store",
            "redis://:secret@host:notaport/0",
        ])
        .env("NO_COLOR", "1")
        .output()
        .expect("run kinserve");
    assert!(!out.status.success());
    let text =
        String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    assert!(
        text.contains("--shared-store") && text.contains("is not a shared store URL"),
        "{text}"
    );
    assert!(
        !text.contains("secret"),
        "the password is not logged: {text}"
    );
}
