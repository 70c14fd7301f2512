//! Comparison of kinserve against reference fixtures computed with Pinocchio
//! (`tools/reference/pinocchio_fixtures.py`): poses, base- and frame-referenced
//! Jacobians and gravity torques. Used by `tests/integration/pinocchio.rs` (bundled robots) and
//! `examples/conformance.rs` (example-robot-data robots in CI).

use std::path::{Path, PathBuf};

use nalgebra::{Matrix6xX, Vector3};
use serde::Deserialize;

use crate::algo::jacobian::{Reference, frame_jacobian};
use crate::algo::statics::gravity_torque;
use crate::algo::{forward_kinematics, frame_pose};
use crate::model::load_model_file;
use crate::workspace::Workspace;

#[derive(Deserialize)]
struct FrameRef {
    pose: Vec<Vec<f64>>,
    jacobian_base: Vec<Vec<f64>>,
    jacobian_frame: Vec<Vec<f64>>,
}

#[derive(Deserialize)]
struct Sample {
    q: Vec<f64>,
    frames: std::collections::BTreeMap<String, FrameRef>,
    gravity_torque: Vec<f64>,
}

#[derive(Deserialize)]
struct Fixture {
    robot: String,
    urdf: String,
    pinocchio_version: String,
    joint_names: Vec<String>,
    gravity: [f64; 3],
    tolerance: f64,
    samples: Vec<Sample>,
}

/// The outcome of comparing one fixture.
#[derive(Debug, Clone)]
pub struct Report {
    /// Robot name.
    pub robot: String,
    /// URDF compared.
    pub urdf: PathBuf,
    /// Pinocchio version that made the fixture.
    pub pinocchio_version: String,
    /// Degrees of freedom.
    pub dof: usize,
    /// Configurations compared.
    pub samples: usize,
    /// Frame comparisons made.
    pub frames: usize,
    /// Largest absolute differences: pose, Jacobian (both references), gravity torque.
    pub max_err: [f64; 3],
    /// Tolerance applied (absolute, scaled by max(1, |reference|)).
    pub tolerance: f64,
    /// What disagreed (empty when all agree).
    pub failures: Vec<String>,
}

/// The tolerance every comparison is held to (absolute, scaled by max(1, |reference|)):
/// the largest differences reached are ≤ 2.2e-13 on the bundled robots and ≤ 1.6e-14
/// on example-robot-data's, so 1e-12 fails on any real change of the kinematics
/// while leaving roundoff room. A fixture's own `tolerance` can only tighten it.
pub const TOLERANCE: f64 = 1e-12;

fn err_scaled(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1.0)
}

/// Compares the fixture at `path` at [`TOLERANCE`] (or the fixture's `tolerance`,
/// whichever is smaller). A relative `urdf` path in the fixture is resolved against
/// `root`.
pub fn check_fixture(path: &Path, root: &Path) -> Result<Report, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let fx: Fixture =
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    let urdf = {
        let p = PathBuf::from(&fx.urdf);
        if p.is_absolute() { p } else { root.join(p) }
    };
    let model = load_model_file(&urdf).map_err(|e| format!("{}: {e}", urdf.display()))?;
    let mut failures = Vec::new();
    if model.joint_names() != fx.joint_names {
        failures.push(format!(
            "q order differs: kinserve {:?}, fixture {:?}",
            model.joint_names(),
            fx.joint_names
        ));
    }
    let tol = TOLERANCE.min(fx.tolerance);
    let n = model.dof();
    let g = Vector3::from(fx.gravity);
    let mut ws = Workspace::new(&model);
    let mut jb = Matrix6xX::zeros(n);
    let mut jf = Matrix6xX::zeros(n);
    let mut tau = vec![0.0; n];
    let mut max_err = [0.0f64; 3];
    let mut frames = 0;
    for (si, s) in fx.samples.iter().enumerate() {
        if let Err(e) = forward_kinematics(&model, &mut ws, &s.q) {
            failures.push(format!("sample {si}: {e}"));
            continue;
        }
        for (name, r) in &s.frames {
            let f = match model.frame_id(name) {
                Ok(f) => f,
                Err(e) => {
                    failures.push(format!("sample {si}: {e}"));
                    continue;
                }
            };
            frames += 1;
            let pose = frame_pose(&model, &ws, f).to_matrix();
            let mut e_pose = 0.0f64;
            for (i, row) in r.pose.iter().enumerate().take(4) {
                for (j, v) in row.iter().enumerate().take(4) {
                    e_pose = e_pose.max(err_scaled(pose[(i, j)], *v));
                }
            }
            frame_jacobian(&model, &ws, f, None, Reference::Base, &mut jb);
            frame_jacobian(&model, &ws, f, None, Reference::Frame, &mut jf);
            let mut e_jac = 0.0f64;
            for (jm, rj) in [(&jb, &r.jacobian_base), (&jf, &r.jacobian_frame)] {
                if rj.len() != 6 || rj.iter().any(|row| row.len() != n) {
                    failures.push(format!("sample {si} frame {name}: Jacobian shape differs"));
                    continue;
                }
                for (i, row) in rj.iter().enumerate() {
                    for (j, v) in row.iter().enumerate() {
                        e_jac = e_jac.max(err_scaled(jm[(i, j)], *v));
                    }
                }
            }
            max_err[0] = max_err[0].max(e_pose);
            max_err[1] = max_err[1].max(e_jac);
            if e_pose > tol || e_jac > tol {
                failures.push(format!(
                    "sample {si} frame {name}: pose err {e_pose:.2e}, Jacobian err {e_jac:.2e}"
                ));
            }
        }
        gravity_torque(&model, &mut ws, &g, &mut tau);
        if s.gravity_torque.len() != n {
            failures.push(format!("sample {si}: gravity torque length differs"));
            continue;
        }
        let e_g = tau
            .iter()
            .zip(&s.gravity_torque)
            .map(|(a, b)| err_scaled(*a, *b))
            .fold(0.0, f64::max);
        max_err[2] = max_err[2].max(e_g);
        if e_g > tol {
            failures.push(format!(
                "sample {si}: gravity torque err {e_g:.2e}: {tau:?} vs {:?}",
                s.gravity_torque
            ));
        }
    }
    failures.truncate(20);
    Ok(Report {
        robot: fx.robot,
        urdf,
        pinocchio_version: fx.pinocchio_version,
        dof: n,
        samples: fx.samples.len(),
        frames,
        max_err,
        tolerance: tol,
        failures,
    })
}
