//! The whole server (both transports from `server::start`) under shutdown, deadlines,
//! overload and concurrent cache changes.

use crate::common;

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use kinserve::server::{Running, ServerConfig, start};
use kinserve::service::Limits;
use serde_json::{Value, json};

async fn server(limits: Limits) -> Running {
    let cfg = ServerConfig {
        http_addr: "127.0.0.1:0".parse().expect("addr"),
        grpc_addr: "127.0.0.1:0".parse().expect("addr"),
        robots_dir: Some(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("robots")),
        threads: 2,
        limits,
        shutdown_grace: Duration::from_secs(5),
        ..ServerConfig::default()
    };
    start(cfg).await.expect("start")
}

/// A request that takes a while: singularity analysis of many long-chain configurations.
fn heavy_body(configs: usize) -> Value {
    let model = common::bundled("long_chain_32.urdf");
    let mut rng = common::rng(5);
    let q: Vec<Vec<f64>> = (0..configs)
        .map(|_| common::random_q(&model, &mut rng))
        .collect();
    json!({"q": q, "singularity": {"frame": "tip"}, "fk": {}, "jacobian": {"frame": "tip"}})
}

async fn post(
    client: &reqwest::Client,
    base: &str,
    path: &str,
    body: &Value,
) -> reqwest::Result<(u16, Value)> {
    let r = client
        .post(format!("{base}{path}"))
        .json(body)
        .send()
        .await?;
    let st = r.status().as_u16();
    Ok((st, r.json().await.unwrap_or(Value::Null)))
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn shutdown_lets_work_in_flight_finish_and_refuses_new_work() {
    let running = server(Limits::default()).await;
    let base = format!("http://{}", running.http_addr);
    let client = reqwest::Client::new();
    let body = heavy_body(800);
    let inflight = tokio::spawn({
        let (client, base, body) = (client.clone(), base.clone(), body.clone());
        async move {
            let t = Instant::now();
            let r = post(&client, &base, "/v1/robots/long_chain_32/compute", &body).await;
            (r, t.elapsed())
        }
    });
    // Let the request reach the CPU pool, then shut down.
    let t0 = Instant::now();
    while running.service.in_flight() == 0 {
        assert!(
            t0.elapsed() < Duration::from_secs(10),
            "request never started"
        );
        tokio::time::sleep(Duration::from_millis(2)).await;
    }
    let service = running.service.clone();
    let shut = tokio::spawn(running.shutdown());
    tokio::time::sleep(Duration::from_millis(20)).await;
    assert!(!service.is_ready(), "readiness goes false at once");
    let (resp, took) = inflight.await.expect("join");
    let (st, b) = resp.expect("the in-flight request completes");
    assert_eq!(
        st, 200,
        "in-flight request finished normally after {took:?}: {b}"
    );
    assert_eq!(
        b["singularity"]["singular_values"]
            .as_array()
            .expect("batch")
            .len(),
        800
    );
    shut.await.expect("join").expect("clean shutdown");
    // New connections are refused once the listeners are closed.
    let after = post(
        &client,
        &base,
        "/v1/robots/planar_2r/fk",
        &json!({"q": [0.0, 0.0]}),
    )
    .await;
    assert!(
        after.is_err() || after.as_ref().is_ok_and(|(s, _)| *s == 503),
        "{after:?}"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_request_timeout_stops_a_long_batch_inside_the_loop() {
    let running = server(Limits {
        request_timeout: Duration::from_millis(30),
        ..Limits::default()
    })
    .await;
    let base = format!("http://{}", running.http_addr);
    let client = reqwest::Client::new();
    let t = Instant::now();
    let (st, b) = post(
        &client,
        &base,
        "/v1/robots/long_chain_32/compute",
        &heavy_body(20000),
    )
    .await
    .expect("send");
    let took = t.elapsed();
    assert_eq!(st, 504, "{b}");
    let msg = b["error"]["message"].as_str().unwrap_or_default();
    assert!(
        msg.contains("deadline exceeded after") && msg.contains("of 20000"),
        "{msg}"
    );
    assert_eq!(running.service.in_flight(), 0, "the worker was freed");
    // The pool serves again right away.
    let (st, _) = post(
        &client,
        &base,
        "/v1/robots/planar_2r/fk",
        &json!({"q": [0.0, 0.0]}),
    )
    .await
    .expect("send");
    assert_eq!(st, 200);
    assert!(
        took < Duration::from_secs(20),
        "stopped early, not after the whole batch: {took:?}"
    );
    running.shutdown().await.expect("shutdown");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn overload_is_shed_with_503_while_health_checks_answer() {
    let running = server(Limits {
        max_in_flight: 1,
        ..Limits::default()
    })
    .await;
    let base = format!("http://{}", running.http_addr);
    let client = reqwest::Client::new();
    let body = heavy_body(400);
    let mut tasks = Vec::new();
    for _ in 0..8 {
        let (client, base, body) = (client.clone(), base.clone(), body.clone());
        tasks.push(tokio::spawn(async move {
            let t = Instant::now();
            let r = post(&client, &base, "/v1/robots/long_chain_32/compute", &body)
                .await
                .expect("send");
            (r.0, r.1, t.elapsed())
        }));
    }
    let t = Instant::now();
    let r = client
        .get(format!("{base}/healthz"))
        .send()
        .await
        .expect("health");
    assert_eq!(r.status().as_u16(), 200);
    assert!(
        t.elapsed() < Duration::from_secs(2),
        "health answers under load"
    );
    let (mut ok, mut shed) = (0, 0);
    for task in tasks {
        let (st, b, took) = task.await.expect("join");
        match st {
            200 => ok += 1,
            503 => {
                shed += 1;
                assert_eq!(b["error"]["code"], "overloaded");
                assert!(
                    took < Duration::from_secs(2),
                    "shed quickly, not queued: {took:?}"
                );
            }
            other => panic!("unexpected {other}: {b}"),
        }
    }
    assert!(ok >= 1 && shed >= 1, "ok {ok}, shed {shed}");
    let (st, _) = post(
        &client,
        &base,
        "/v1/robots/planar_2r/fk",
        &json!({"q": [0.0, 0.0]}),
    )
    .await
    .expect("send");
    assert_eq!(st, 200, "serves normally once the load stops");
    running.shutdown().await.expect("shutdown");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn concurrent_upload_replace_delete_while_computing_is_safe() {
    let running = server(Limits::default()).await;
    let base = Arc::new(format!("http://{}", running.http_addr));
    let client = reqwest::Client::new();
    let urdf_a =
        std::fs::read_to_string(common::robots_dir().join("planar_3r.urdf")).expect("urdf");
    let urdf_b = urdf_a.replace("0.5 0.0 0.0", "0.55 0.0 0.0");
    assert_ne!(urdf_a, urdf_b);
    let (st, _) = post(
        &client,
        &base,
        "/v1/robots",
        &json!({"name": "churn", "urdf": urdf_a}),
    )
    .await
    .expect("up");
    assert_eq!(st, 201);
    let deadline = Instant::now() + Duration::from_millis(1500);
    let computed = Arc::new(AtomicUsize::new(0));
    let mut tasks = Vec::new();
    for w in 0..3 {
        let (client, base, computed) = (client.clone(), base.clone(), computed.clone());
        tasks.push(tokio::spawn(async move {
            let q: Vec<Vec<f64>> = (0..200)
                .map(|i| vec![0.01 * i as f64, 0.2, -0.3 + w as f64 * 0.1])
                .collect();
            while Instant::now() < deadline {
                let (st, b) = post(
                    &client,
                    &base,
                    "/v1/robots/churn/compute",
                    &json!({"q": q, "fk": {}, "static_torque": {}}),
                )
                .await
                .expect("send");
                match st {
                    200 => {
                        assert_eq!(
                            b["fk"]["poses"].as_array().expect("poses").len(),
                            200,
                            "never torn"
                        );
                        computed.fetch_add(1, Ordering::Relaxed);
                    }
                    404 => assert_eq!(b["error"]["code"], "unknown_robot"),
                    other => panic!("compute during churn answered {other}: {b}"),
                }
            }
        }));
    }
    let churn = tokio::spawn({
        let (client, base) = (client.clone(), base.clone());
        async move {
            let mut i = 0u32;
            while Instant::now() < deadline {
                let urdf = if i.is_multiple_of(2) {
                    &urdf_b
                } else {
                    &urdf_a
                };
                let (st, b) = post(
                    &client,
                    &base,
                    "/v1/robots",
                    &json!({"name": "churn", "urdf": urdf, "replace": true}),
                )
                .await
                .expect("upload");
                assert!(st == 200 || st == 201, "{st} {b}");
                if i.is_multiple_of(3) {
                    let r = client
                        .delete(format!("{base}/v1/robots/churn"))
                        .send()
                        .await
                        .expect("delete");
                    assert!(matches!(r.status().as_u16(), 200 | 404));
                }
                i += 1;
            }
            i
        }
    });
    for t in tasks {
        t.await.expect("compute task");
    }
    let rounds = churn.await.expect("churn task");
    assert!(
        rounds > 10 && computed.load(Ordering::Relaxed) > 3,
        "{rounds} rounds, {} computes",
        computed.load(Ordering::Relaxed)
    );
    // The cache is consistent afterwards: the bundled robots plus at most `churn`.
    let list: Value = client
        .get(format!("{base}/v1/robots"))
        .send()
        .await
        .expect("list")
        .json()
        .await
        .expect("json");
    let n = list["robots"].as_array().expect("robots").len();
    assert!(
        n == running.bundled.len() || n == running.bundled.len() + 1,
        "{n}"
    );
    running.shutdown().await.expect("shutdown");
}

/// Waits until `what` holds, failing the test with `why` after `limit`.
async fn wait_until(limit: Duration, why: &str, what: impl Fn() -> bool) -> Duration {
    let t = Instant::now();
    while !what() {
        assert!(t.elapsed() < limit, "{why} (waited {:?})", t.elapsed());
        tokio::time::sleep(Duration::from_millis(2)).await;
    }
    t.elapsed()
}

/// A dropped request frees its worker within `bound`, and its batch was stopped,
/// not run to the end for nobody: exactly one more batch counted as abandoned,
/// with configurations left uncomputed.
async fn assert_abandoned(
    running: &Running,
    before: kinserve::service::AbandonedCount,
    configs: u64,
    bound: Duration,
) {
    let freed = wait_until(bound, "the worker kept computing for nobody", || {
        running.service.in_flight() == 0
    })
    .await;
    let after = running.service.abandoned();
    assert_eq!(
        after.batches,
        before.batches + 1,
        "the batch was stopped because its client went away (freed after {freed:?})"
    );
    let left = after.configurations - before.configurations;
    // `done` counts whole chunks only: a batch stopped inside its first chunks
    // reports all of them left.
    assert!(
        left > 0 && left <= configs,
        "stopped before the end: {left} of {configs} configurations left uncomputed"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_client_that_goes_away_frees_its_worker() {
    let running = server(Limits::default()).await;
    let base = format!("http://{}", running.http_addr);
    let body = heavy_body(20000); // many seconds of work in a debug build
    let before = running.service.abandoned();
    let request = tokio::spawn(async move {
        post(
            &reqwest::Client::new(),
            &base,
            "/v1/robots/long_chain_32/compute",
            &body,
        )
        .await
    });
    // The body is read and parsed, the batch admitted: only now go away.
    wait_until(Duration::from_secs(30), "the batch never started", || {
        running.service.in_flight() > 0
    })
    .await;
    request.abort();
    assert!(request.await.expect_err("aborted").is_cancelled());
    assert_abandoned(&running, before, 20000, Duration::from_secs(5)).await;
    running.shutdown().await.expect("shutdown");
}

// ---------------------------------------------------------------- the same over gRPC

mod grpc {
    use super::*;
    use kinserve::api::grpc::pb;
    use kinserve::api::grpc::pb::kinematics_client::KinematicsClient;
    use tonic::Code;
    use tonic::transport::Channel;

    /// The gRPC form of [`heavy_body`].
    fn heavy_request(configs: usize) -> pb::ComputeRequest {
        let model = common::bundled("long_chain_32.urdf");
        let mut rng = common::rng(5);
        let q: Vec<f64> = (0..configs)
            .flat_map(|_| common::random_q(&model, &mut rng))
            .collect();
        pb::ComputeRequest {
            robot: "long_chain_32".into(),
            q,
            batch_size: configs as u32,
            fk: Some(pb::FkOptions::default()),
            jacobian: Some(pb::JacobianOptions {
                frame: "tip".into(),
                ..Default::default()
            }),
            singularity: Some(pb::SingularityOptions {
                frame: "tip".into(),
                ..Default::default()
            }),
            ..Default::default()
        }
    }

    async fn channel(running: &Running) -> Channel {
        Channel::from_shared(format!("http://{}", running.grpc_addr))
            .expect("uri")
            .connect()
            .await
            .expect("connect")
    }

    async fn client(running: &Running) -> KinematicsClient<Channel> {
        KinematicsClient::new(channel(running).await)
            .max_decoding_message_size(usize::MAX)
            .max_encoding_message_size(usize::MAX)
    }

    fn fk_2r() -> pb::ForwardKinematicsRequest {
        pb::ForwardKinematicsRequest {
            robot: "planar_2r".into(),
            q: vec![0.0, 0.0],
            ..Default::default()
        }
    }

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn overload_is_shed_with_resource_exhausted_while_health_checks_answer() {
        use tonic_health::pb::HealthCheckRequest;
        use tonic_health::pb::health_check_response::ServingStatus;
        use tonic_health::pb::health_client::HealthClient;

        let running = server(Limits {
            max_in_flight: 1,
            ..Limits::default()
        })
        .await;
        let kin = client(&running).await;
        let req = heavy_request(400);
        let mut tasks = Vec::new();
        for _ in 0..8 {
            let (mut kin, req) = (kin.clone(), req.clone());
            tasks.push(tokio::spawn(async move {
                let t = Instant::now();
                let r = kin.compute(req).await;
                (r, t.elapsed())
            }));
        }
        wait_until(Duration::from_secs(30), "no call started", || {
            running.service.in_flight() > 0
        })
        .await;
        let mut health = HealthClient::new(channel(&running).await);
        let t = Instant::now();
        let r = health
            .check(HealthCheckRequest {
                service: "kinserve.v1.Kinematics".into(),
            })
            .await
            .expect("health answers under load")
            .into_inner();
        assert_eq!(r.status, ServingStatus::Serving as i32);
        assert!(
            t.elapsed() < Duration::from_secs(2),
            "health answers under load: {:?}",
            t.elapsed()
        );
        let (mut ok, mut shed) = (0, 0);
        for task in tasks {
            match task.await.expect("join") {
                (Ok(r), _) => {
                    let r = r.into_inner();
                    assert_eq!(r.batch_size, 400);
                    ok += 1;
                }
                (Err(s), took) => {
                    assert_eq!(s.code(), Code::ResourceExhausted, "{s:?}");
                    assert!(
                        s.message().contains("requests are computing already"),
                        "{s:?}"
                    );
                    assert!(
                        took < Duration::from_secs(2),
                        "shed quickly, not queued: {took:?}"
                    );
                    shed += 1;
                }
            }
        }
        assert!(ok >= 1 && shed >= 1, "ok {ok}, shed {shed}");
        let r = kin.clone().forward_kinematics(fk_2r()).await;
        assert!(r.is_ok(), "serves normally once the load stops: {r:?}");
        running.shutdown().await.expect("shutdown");
    }

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn a_client_that_goes_away_frees_its_worker() {
        let running = server(Limits::default()).await;
        let mut kin = client(&running).await;
        let req = heavy_request(20000);
        let before = running.service.abandoned();
        let call = tokio::spawn(async move { kin.compute(req).await });
        wait_until(Duration::from_secs(30), "the batch never started", || {
            running.service.in_flight() > 0
        })
        .await;
        // Dropping the call resets its HTTP/2 stream; the server drops the handler.
        call.abort();
        assert!(call.await.expect_err("aborted").is_cancelled());
        assert_abandoned(&running, before, 20000, Duration::from_secs(5)).await;
        running.shutdown().await.expect("shutdown");
    }

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn shutdown_lets_work_in_flight_finish_and_refuses_new_work() {
        let running = server(Limits::default()).await;
        let mut kin = client(&running).await;
        // A second connection, open before the shutdown.
        let mut other = client(&running).await;
        let addr = running.grpc_addr;
        let inflight = tokio::spawn(async move { kin.compute(heavy_request(800)).await });
        wait_until(Duration::from_secs(30), "the call never started", || {
            running.service.in_flight() > 0
        })
        .await;
        let service = running.service.clone();
        let shut = tokio::spawn(running.shutdown());
        tokio::time::sleep(Duration::from_millis(20)).await;
        assert!(!service.is_ready(), "readiness goes false at once");
        // New calls while the first one computes: UNAVAILABLE, on the open
        // connection (GOAWAY, or the draining service) and on a new one.
        let s = other
            .forward_kinematics(fk_2r())
            .await
            .expect_err("no new work while draining");
        assert_eq!(s.code(), Code::Unavailable, "{s:?}");
        let fresh = Channel::from_shared(format!("http://{addr}"))
            .expect("uri")
            .connect_lazy();
        let s = KinematicsClient::new(fresh)
            .forward_kinematics(fk_2r())
            .await
            .expect_err("the listener is closed");
        assert_eq!(s.code(), Code::Unavailable, "{s:?}");
        let r = inflight
            .await
            .expect("join")
            .expect("the call in flight completes")
            .into_inner();
        assert_eq!(
            r.singularity.expect("singularity").manipulability.len(),
            800
        );
        shut.await.expect("join").expect("clean shutdown");
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_full_cache_is_a_clear_422() {
    // As many as there are bundled robots (every file of robots/).
    let bundled = common::bundled_models().len();
    let running = server(Limits {
        max_models: bundled,
        ..Limits::default()
    })
    .await;
    assert_eq!(
        running.bundled.len(),
        bundled,
        "the bound counts the bundled robots"
    );
    let base = format!("http://{}", running.http_addr);
    let client = reqwest::Client::new();
    let urdf = std::fs::read_to_string(common::robots_dir().join("planar_3r.urdf")).expect("urdf");
    let (st, b) = post(
        &client,
        &base,
        "/v1/robots",
        &json!({"name": "one_more", "urdf": urdf}),
    )
    .await
    .expect("send");
    assert_eq!(st, 422, "{b}");
    assert_eq!(b["error"]["code"], "cache_full");
    assert!(
        b["error"]["message"]
            .as_str()
            .unwrap_or_default()
            .contains(&format!("{bundled} models"))
    );
    running.shutdown().await.expect("shutdown");
}
