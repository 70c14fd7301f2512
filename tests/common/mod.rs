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
