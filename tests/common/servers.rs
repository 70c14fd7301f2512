//! Both servers of one `kinserve::server::start` on 127.0.0.1:0 with the bundled
//! robots, an HTTP client and a gRPC Kinematics client; and the JSON-number helpers
//! the transport-comparing tests share.

use std::path::PathBuf;

use kinserve::api::grpc::pb::kinematics_client::KinematicsClient;
use kinserve::server::{Running, ServerConfig, start};
use serde_json::Value;
use tonic::transport::Channel;

/// The numbers of a JSON value, depth first: booleans as 0 / 1, `null` as +inf (what
/// gRPC sends where JSON has `null`: an unbounded capacity, the condition number of a
/// singular J).
pub fn nums(v: &Value) -> Vec<f64> {
    fn flatten(v: &Value, out: &mut Vec<f64>) {
        match v {
            Value::Array(a) => a.iter().for_each(|x| flatten(x, out)),
            Value::Number(n) => out.push(n.as_f64().expect("f64")),
            Value::Bool(b) => out.push(f64::from(u8::from(*b))),
            Value::Null => out.push(f64::INFINITY),
            other => panic!("unexpected {other}"),
        }
    }
    let mut out = Vec::new();
    flatten(v, &mut out);
    out
}

/// Asserts `a` and `b` are the same doubles, bit for bit.
pub fn same_bits(what: &str, a: &[f64], b: &[f64]) {
    assert_eq!(a.len(), b.len(), "{what}: lengths");
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert_eq!(x.to_bits(), y.to_bits(), "{what}[{i}]: {x} vs {y}");
    }
}

/// The running servers and a client of each.
pub struct Servers {
    running: Running,
    /// HTTP client.
    pub http: reqwest::Client,
    /// `http://127.0.0.1:<port>`.
    pub base: String,
    /// gRPC client.
    pub grpc: KinematicsClient<Channel>,
}

impl Servers {
    /// Starts both servers (2 CPU workers) with the bundled robots.
    pub async fn start() -> Servers {
        let running = start(ServerConfig {
            http_addr: "127.0.0.1:0".parse().expect("addr"),
            grpc_addr: "127.0.0.1:0".parse().expect("addr"),
            robots_dir: Some(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("robots")),
            threads: 2,
            ..ServerConfig::default()
        })
        .await
        .expect("start");
        let base = format!("http://{}", running.http_addr);
        let grpc = KinematicsClient::connect(format!("http://{}", running.grpc_addr))
            .await
            .expect("connect");
        Servers {
            running,
            http: reqwest::Client::new(),
            base,
            grpc,
        }
    }

    /// POSTs `body` to `/v1/robots/{robot}/{op}`: (status, JSON answer).
    pub async fn post(&self, robot: &str, op: &str, body: &Value) -> (u16, Value) {
        let r = self
            .http
            .post(format!("{}/v1/robots/{robot}/{op}", self.base))
            .json(body)
            .send()
            .await
            .expect("http");
        let status = r.status().as_u16();
        (status, r.json().await.expect("json"))
    }

    /// POSTs `body` to `/v1/robots` (an upload): (status, JSON answer).
    pub async fn post_robots(&self, body: &Value) -> (u16, Value) {
        let r = self
            .http
            .post(format!("{}/v1/robots", self.base))
            .json(body)
            .send()
            .await
            .expect("http");
        let status = r.status().as_u16();
        (status, r.json().await.expect("json"))
    }

    /// [`Servers::post`], asserting a 200.
    pub async fn ok(&self, robot: &str, op: &str, body: &Value) -> Value {
        let (status, v) = self.post(robot, op, body).await;
        assert_eq!(status, 200, "{op}: {v}");
        v
    }

    /// A gRPC Robots (model cache) client of the running server.
    pub async fn robots(&self) -> kinserve::api::grpc::pb::robots_client::RobotsClient<Channel> {
        kinserve::api::grpc::pb::robots_client::RobotsClient::connect(format!(
            "http://{}",
            self.running.grpc_addr
        ))
        .await
        .expect("connect")
    }

    /// A Stream of one message (sequence 1) with `settings` and B = `batch`
    /// configurations `q`: its one answer's compute result.
    pub async fn stream_one(
        &mut self,
        settings: kinserve::api::grpc::pb::StreamSettings,
        q: Vec<f64>,
        batch: u32,
    ) -> kinserve::api::grpc::pb::ComputeResponse {
        let msgs = vec![kinserve::api::grpc::pb::StreamRequest {
            settings: Some(settings),
            q,
            batch_size: batch,
            sequence: 1,
            ..Default::default()
        }];
        let mut answers = self
            .grpc
            .stream(tokio_stream::iter(msgs))
            .await
            .expect("stream")
            .into_inner();
        let a = answers.message().await.expect("answer").expect("one");
        assert_eq!(a.sequence, 1);
        a.result.expect("result")
    }

    /// Shuts both servers down.
    pub async fn stop(self) {
        self.running.shutdown().await.expect("shutdown");
    }
}
