//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::PathBuf;

use kinserve::model::{JointType, ModelFormat, RobotModel, load_model_file};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The repository's `robots/` directory.
pub fn robots_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("robots")
}

/// Every bundled model with its file name. Panics (fails the test) if none load.
pub fn bundled_models() -> Vec<(String, RobotModel)> {
    let mut out = Vec::new();
    let mut paths: Vec<PathBuf> = std::fs::read_dir(robots_dir())
        .expect("robots dir")
        .map(|e| e.expect("entry").path())
        .filter(|p| ModelFormat::from_path(p).is_some())
        .collect();
    paths.sort();
    for p in paths {
        let m = load_model_file(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        out.push((
            p.file_name().expect("name").to_string_lossy().into_owned(),
            m,
        ));
    }
    assert!(
        out.len() >= 12,
        "expected the bundled robots, found {}",
        out.len()
    );
    out
}

/// The registry's name of a bundled file: `x.urdf` → `x`; `x.dh.json` → `x`, or
/// `x_dh` beside an `x.urdf`; `x.mjcf` / `x.mjcf.xml` → `x`, or `x_mjcf` beside an
/// `x.urdf`.
pub fn served_name(file: &str) -> String {
    let stem = file.split('.').next().expect("stem").to_string();
    let twin = robots_dir().join(format!("{stem}.urdf")).exists();
    if file.ends_with(".dh.json") && twin {
        format!("{stem}_dh")
    } else if (file.ends_with(".mjcf") || file.ends_with(".mjcf.xml")) && twin {
        format!("{stem}_mjcf")
    } else {
        stem
    }
}

/// Loads one bundled robot by file name.
pub fn bundled(file: &str) -> RobotModel {
    load_model_file(&robots_dir().join(file)).unwrap_or_else(|e| panic!("{file}: {e}"))
}

/// A random configuration within the joint limits (continuous: [-π, π]).
pub fn random_q(model: &RobotModel, rng: &mut ChaCha8Rng) -> Vec<f64> {
    model
        .actuated
        .iter()
        .map(|j| {
            let (lo, hi) = match j.jtype {
                JointType::Continuous => (-std::f64::consts::PI, std::f64::consts::PI),
                _ => (j.lower.max(-3.2), j.upper.min(3.2)),
            };
            if hi > lo {
                rng.random_range(lo..hi)
            } else {
                lo
            }
        })
        .collect()
}

/// A seeded generator.
pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// Starts the HTTP API of a fresh service (bundled robots loaded) on 127.0.0.1:0.
/// Returns the base URL and a guard that stops the server when dropped.
pub async fn start_http(
    limits: kinserve::service::Limits,
    admin_token: Option<&str>,
    ready: bool,
) -> (String, tokio::sync::oneshot::Sender<()>) {
    use kinserve::api::http::{HttpOptions, router, serve_http};
    let service = std::sync::Arc::new(kinserve::service::Service::new(limits, 2).expect("service"));
    service.registry.load_dir(&robots_dir()).expect("robots");
    service.set_ready(ready);
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0")
        .await
        .expect("bind");
    let addr = listener.local_addr().expect("addr");
    let app = router(
        service,
        HttpOptions {
            max_body_bytes: 1 << 20,
            admin_token: admin_token.map(str::to_string),
        },
        kinserve::telemetry::prometheus(),
    );
    let (tx, rx) = tokio::sync::oneshot::channel::<()>();
    tokio::spawn(serve_http(listener, app, async move {
        let _ = rx.await;
    }));
    (format!("http://{addr}"), tx)
}

pub mod grpc_raw;
pub mod servers;
