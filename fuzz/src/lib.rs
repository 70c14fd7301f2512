//! Shared set-up of the kinserve fuzz targets (see `README.md`).
//!
//! * [`check_model`]: the invariant every parsed model must satisfy (FK at q = 0
//!   gives finite poses for every moving joint and every frame).
//! * [`service`] / [`runtime`]: one [`Service`] with the bundled robots of
//!   `robots/` and one current-thread tokio runtime per fuzzing process, built on
//!   first use.

use std::borrow::Cow;
use std::sync::{Arc, OnceLock};

use kinserve::service::{Limits, Service};
use kinserve::{RobotModel, Workspace, algo};

/// The bundled robots directory of the kinserve checkout.
pub const ROBOTS_DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../robots");

/// True when `KINSERVE_FUZZ_DEBUG` is set: the targets then print what they did
/// with each input (useful with `cargo fuzz run <target> <file>`).
pub fn debug() -> bool {
    static D: OnceLock<bool> = OnceLock::new();
    *D.get_or_init(|| std::env::var_os("KINSERVE_FUZZ_DEBUG").is_some())
}

/// True when the failure `message` contains one of the `|`-separated substrings
/// of `KINSERVE_FUZZ_MASK` (unset: never). For a known failure that is reported and
/// not fixed yet, so that a run can look for other ones, e.g.
/// `KINSERVE_FUZZ_MASK='Cholesky of'`. The transport targets apply it to the error
/// message of a 5xx / INTERNAL answer.
pub fn masked(message: &str) -> bool {
    static M: OnceLock<Vec<String>> = OnceLock::new();
    M.get_or_init(|| {
        std::env::var("KINSERVE_FUZZ_MASK")
            .map(|v| {
                v.split('|')
                    .filter(|s| !s.is_empty())
                    .map(str::to_owned)
                    .collect()
            })
            .unwrap_or_default()
    })
    .iter()
    .any(|m| message.contains(m.as_str()))
}

/// The input as text: as is when it is UTF-8, else lossily converted (so that
/// non-UTF-8 inputs still reach the parser instead of being skipped).
pub fn text_of(data: &[u8]) -> Cow<'_, str> {
    String::from_utf8_lossy(data)
}

fn finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// FK at q = 0 on a model that parsed; panics (= a fuzzer crash) when FK fails or
/// any joint or frame pose is not finite.
pub fn check_model(model: &RobotModel) {
    assert!(model.dof() > 0, "a parsed model has no actuated joint");
    let q = vec![0.0; model.nq()]; // a ball at the zero quaternion: FK takes the identity
    let mut ws = Workspace::new(model);
    algo::forward_kinematics(model, &mut ws, &q)
        .unwrap_or_else(|e| panic!("FK at q = 0 failed on a parsed model: {e}"));
    for (k, p) in ws
        .base_from_joint
        .iter()
        .take(model.num_moving_joints())
        .enumerate()
    {
        assert!(
            finite(&p.r) && finite(&p.p),
            "FK at q = 0: joint {k} (`{}`) has a non-finite pose {p:?}",
            model.joints[k].name
        );
    }
    for f in 0..model.frames.len() {
        let p = algo::frame_pose(model, &ws, f);
        assert!(
            finite(p.rot.as_slice()) && finite(p.pos.as_slice()),
            "FK at q = 0: frame {f} (`{}`) has a non-finite pose {p:?}",
            model.frames[f].name
        );
    }
    for t in &model.tips {
        assert!(*t < model.frames.len(), "tip index {t} out of range");
    }
}

/// Limits of the fuzzed service: the defaults, with a request timeout short enough
/// that a slow input shows up as a 504 / DEADLINE_EXCEEDED rather than a hang.
pub fn limits() -> Limits {
    Limits {
        request_timeout: std::time::Duration::from_secs(10),
        ..Limits::default()
    }
}

/// The process-wide service: the bundled robots loaded, ready, one CPU thread.
pub fn service() -> Arc<Service> {
    static S: OnceLock<Arc<Service>> = OnceLock::new();
    S.get_or_init(|| {
        let s = Service::new(limits(), 1).expect("service");
        let names = s
            .registry
            .load_dir(std::path::Path::new(ROBOTS_DIR))
            .expect("bundled robots load");
        assert!(!names.is_empty(), "no bundled robots in {ROBOTS_DIR}");
        s.set_ready(true);
        Arc::new(s)
    })
    .clone()
}

/// Robot names the targets address: every bundled robot by name, the first one by
/// content id, and one unknown name.
pub fn robot_names() -> &'static [String] {
    static R: OnceLock<Vec<String>> = OnceLock::new();
    R.get_or_init(|| {
        let list = service().registry.list();
        let mut v: Vec<String> = list.iter().map(|e| e.name.clone()).collect();
        v.push(list[0].id.clone());
        v.push("no_such_robot".into());
        v
    })
}

/// The process-wide current-thread runtime (timers on, for deadlines).
pub fn runtime() -> &'static tokio::runtime::Runtime {
    static RT: OnceLock<tokio::runtime::Runtime> = OnceLock::new();
    RT.get_or_init(|| {
        tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .expect("tokio runtime")
    })
}

/// Undoes a successful upload so that the cache does not fill up over a run (which
/// would make the outcome of an input depend on the inputs before it). Bundled
/// robots are never deleted (the service refuses).
pub fn forget_upload(name: &str) {
    let _ = service().delete(name);
}
