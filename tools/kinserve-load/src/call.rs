//! One request: a task's connection ([`Conn`]), the requests built once
//! ([`Prepared`]), a failure's grouping ([`Failure`]), and [`call`], which sends one
//! request on whichever transport and checks its answer.

use std::sync::Arc;

use bytes::Bytes;
use kinserve::service::{ComputeRequest, Service};

use crate::grpc::{GrpcCall, GrpcConn};
use crate::workload::Expect;
use crate::{grpc, http, inproc};

/// One task's connection.
#[derive(Clone)]
pub(crate) enum Conn {
    Grpc(Box<GrpcConn>),
    Http(reqwest::Client),
    Inproc(Arc<Service>),
}

/// Everything sent, built once.
pub(crate) enum Prepared {
    Grpc(Vec<GrpcCall>),
    GrpcHealth,
    Http {
        url: String,
        bodies: Vec<Bytes>,
        protobuf: bool,
    },
    HttpHealth {
        url: String,
    },
    Inproc {
        robot: String,
        reqs: Vec<ComputeRequest>,
    },
    InprocIk {
        robot: String,
        reqs: Vec<kinserve::service::IkRequest>,
    },
    InprocHealth,
}

impl Prepared {
    /// Number of distinct requests (at least 1).
    pub(crate) fn variants(&self) -> usize {
        match self {
            Prepared::Grpc(v) => v.len(),
            Prepared::Http { bodies, .. } => bodies.len(),
            Prepared::Inproc { reqs, .. } => reqs.len(),
            Prepared::InprocIk { reqs, .. } => reqs.len(),
            Prepared::GrpcHealth | Prepared::HttpHealth { .. } | Prepared::InprocHealth => 1,
        }
        .max(1)
    }
}

/// Request variant `i` of `v`, cycling.
pub(crate) fn variant<T>(v: &[T], i: usize) -> Result<&T, Failure> {
    v.get(i % v.len().max(1))
        .ok_or_else(|| Failure::new("internal", "no request prepared"))
}

/// One failed request.
#[derive(Debug)]
pub(crate) struct Failure {
    /// Grouping key, e.g. `grpc ResourceExhausted`, `http 503`, `mismatch`.
    pub(crate) key: String,
    pub(crate) message: String,
    /// A connection-level failure (back off before the next request).
    pub(crate) transport: bool,
}

impl Failure {
    pub(crate) fn new(key: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            key: key.into(),
            message: message.into(),
            transport: false,
        }
    }

    /// Shed by an overloaded server: HTTP 503 `overloaded`, gRPC RESOURCE_EXHAUSTED.
    pub(crate) fn is_shed(&self) -> bool {
        self.key == "grpc ResourceExhausted"
            || (self.key == "http 503" && self.message.contains("\"overloaded\""))
    }

    pub(crate) fn mismatch(what: &str, expected: usize, got: usize) -> Self {
        Self::new(
            "mismatch",
            format!("{what}: expected {expected} values, got {got}"),
        )
    }
}

/// An answer's batch size and number of result values against the expected ones.
pub(crate) fn check_typed(batch: u32, got: usize, ex: &Expect) -> Result<(), Failure> {
    if batch as usize != ex.batch {
        return Err(Failure::new(
            "mismatch",
            format!("batch_size {batch}, expected {}", ex.batch),
        ));
    }
    if got != ex.typed {
        return Err(Failure::mismatch("result arrays", ex.typed, got));
    }
    Ok(())
}

/// Sends request variant `i` once and checks the answer.
pub(crate) async fn call(
    conn: &mut Conn,
    prepared: &Prepared,
    i: usize,
    ex: &Expect,
) -> Result<(), Failure> {
    match (conn, prepared) {
        (Conn::Grpc(g), Prepared::Grpc(calls)) => grpc::call(g, variant(calls, i)?, ex).await,
        (Conn::Grpc(g), Prepared::GrpcHealth) => grpc::health(g).await,
        (
            Conn::Http(client),
            Prepared::Http {
                url,
                bodies,
                protobuf,
            },
        ) => http::call(client, url, variant(bodies, i)?, *protobuf, ex).await,
        (Conn::Http(client), Prepared::HttpHealth { url }) => http::health(client, url).await,
        (Conn::Inproc(service), Prepared::Inproc { robot, reqs }) => {
            inproc::call(service, robot, variant(reqs, i)?, ex).await
        }
        (Conn::Inproc(service), Prepared::InprocIk { robot, reqs }) => {
            inproc::call_ik(service, robot, variant(reqs, i)?, ex).await
        }
        (Conn::Inproc(service), Prepared::InprocHealth) => inproc::health(service),
        _ => Err(Failure::new(
            "internal",
            "connection and requests do not match",
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shed_answers() {
        let overloaded = r#"{"error":{"code":"overloaded","message":"64 requests are computing"}}"#;
        assert!(Failure::new("http 503", overloaded).is_shed());
        assert!(Failure::new("grpc ResourceExhausted", "busy").is_shed());
        let draining = r#"{"error":{"code":"unavailable","message":"shutting down"}}"#;
        assert!(!Failure::new("http 503", draining).is_shed());
        assert!(!Failure::new("http 400", overloaded).is_shed());
        assert!(!Failure::new("grpc Unavailable", "busy").is_shed());
    }

    #[test]
    fn typed_answers_are_checked() {
        let ex = Expect {
            batch: 2,
            typed: 32,
            json: 0,
            json_slack: 0,
        };
        assert!(check_typed(2, 32, &ex).is_ok());
        let f = check_typed(3, 32, &ex).expect_err("batch");
        assert_eq!(
            (f.key.as_str(), f.message.as_str()),
            ("mismatch", "batch_size 3, expected 2")
        );
        let f = check_typed(2, 31, &ex).expect_err("count");
        assert_eq!(f.message, "result arrays: expected 32 values, got 31");
        assert!(!f.transport);
    }

    #[test]
    fn variants_cycle() {
        let v = [10, 11, 12];
        assert_eq!(variant(&v, 4).ok(), Some(&11));
        assert_eq!(
            variant::<u8>(&[], 0).map_err(|f| f.key).err().as_deref(),
            Some("internal")
        );
    }
}
