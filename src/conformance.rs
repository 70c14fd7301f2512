//! Comparison of kinserve against reference fixtures computed with Pinocchio
//! (`tools/reference/pinocchio_fixtures.py`): poses, base- and frame-referenced
//! Jacobians and gravity torques, and where a fixture has them (a sample's `qdot`) the
//! frame twists, the Jacobians' time derivatives J̇ and the drifts J̇q̇ in both
//! references ([`crate::algo::motion`]). Used by `tests/integration/pinocchio.rs`
//! (bundled robots) and `examples/conformance.rs` (example-robot-data robots in CI).

use std::path::{Path, PathBuf};

use nalgebra::{Matrix6xX, Vector3};
use serde::Deserialize;

use crate::algo::jacobian::{Reference, frame_jacobian};
use crate::algo::motion::{frame_twist, jacobian_derivative, joint_twists};
use crate::algo::statics::gravity_torque;
use crate::algo::{forward_kinematics, frame_pose};
use crate::model::{LoadOptions, RobotModel, load_model_file_with};
use crate::workspace::Workspace;

#[derive(Deserialize)]
struct FrameRef {
    pose: Vec<Vec<f64>>,
    jacobian_base: Vec<Vec<f64>>,
    jacobian_frame: Vec<Vec<f64>>,
    // At the sample's qdot; absent from fixtures older than these fields (and J̇ is
    // stored for some links only: the leaves and a mid-chain link).
    velocity_base: Option<Vec<f64>>,
    velocity_frame: Option<Vec<f64>>,
    jacobian_dot_base: Option<Vec<Vec<f64>>>,
    jacobian_dot_frame: Option<Vec<Vec<f64>>>,
    drift_base: Option<Vec<f64>>,
    drift_frame: Option<Vec<f64>>,
}

/// A frame's motion references in one reference (each absent where the fixture has none).
struct MotionRef<'a> {
    twist: Option<&'a [f64]>,
    jacobian_dot: Option<&'a [Vec<f64>]>,
    drift: Option<&'a [f64]>,
}

impl FrameRef {
    fn motion(&self, reference: Reference) -> MotionRef<'_> {
        let (twist, jacobian_dot, drift) = match reference {
            Reference::Base => (
                &self.velocity_base,
                &self.jacobian_dot_base,
                &self.drift_base,
            ),
            Reference::Frame => (
                &self.velocity_frame,
                &self.jacobian_dot_frame,
                &self.drift_frame,
            ),
            // The fixtures hold the two Pinocchio references only.
            Reference::Of(_) => (&None, &None, &None),
        };
        MotionRef {
            twist: twist.as_deref(),
            jacobian_dot: jacobian_dot.as_deref(),
            drift: drift.as_deref(),
        }
    }

    fn has_motion(&self) -> bool {
        [Reference::Base, Reference::Frame].into_iter().any(|r| {
            let m = self.motion(r);
            m.twist.is_some() || m.jacobian_dot.is_some() || m.drift.is_some()
        })
    }
}

#[derive(Deserialize)]
struct Sample {
    q: Vec<f64>,
    qdot: Option<Vec<f64>>,
    frames: std::collections::BTreeMap<String, FrameRef>,
    gravity_torque: Vec<f64>,
}

#[derive(Deserialize)]
struct Fixture {
    robot: String,
    urdf: String,
    /// Load the URDF with a free-flyer root (`tools/reference/floating_fixtures.py`):
    /// q, velocities, Jacobian columns and torques are then kinserve's nq / nv ones.
    #[serde(default)]
    floating_base: bool,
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
    /// Degrees of freedom: the velocity's length nv (Jacobian columns, torques).
    pub dof: usize,
    /// Configurations compared.
    pub samples: usize,
    /// Frame comparisons made.
    pub frames: usize,
    /// Largest absolute differences: pose, Jacobian (both references), gravity torque.
    pub max_err: [f64; 3],
    /// Largest absolute differences of the motion quantities at the samples' q̇ (both
    /// references): frame twist, J̇, drift J̇q̇ (0 where a fixture has none).
    pub max_err_motion: [f64; 3],
    /// Frame comparisons (of `frames`) that included the twists in both references.
    pub velocity_frames: usize,
    /// Frame comparisons that included J̇ and the drift in both references.
    pub jacobian_dot_frames: usize,
    /// Samples in which the twists and J̇ were compared for at least one frame.
    pub motion_samples: usize,
    /// Tolerance applied (absolute, scaled by max(1, |reference|)).
    pub tolerance: f64,
    /// What disagreed (empty when all agree).
    pub failures: Vec<String>,
}

/// The quantities of [`Report::max_errors`], in its order.
pub const QUANTITIES: [&str; 6] = ["pose", "J", "gravity", "twist", "J̇", "J̇q̇"];

impl Report {
    /// The largest differences of [`QUANTITIES`]: [`Report::max_err`] then
    /// [`Report::max_err_motion`].
    pub fn max_errors(&self) -> [f64; 6] {
        let ([a, b, c], [d, e, f]) = (self.max_err, self.max_err_motion);
        [a, b, c, d, e, f]
    }
}

/// The tolerance every comparison is held to (absolute, scaled by max(1, |reference|)):
/// the largest differences reached are ≤ 2.2e-13 on the bundled robots and ≤ 1.4e-13
/// on example-robot-data's (twists, J̇ and J̇q̇: ≤ 9.4e-15 and ≤ 2.3e-14), so 1e-12
/// fails on any real change of the kinematics while leaving roundoff room. A fixture's own `tolerance` can only tighten it.
pub const TOLERANCE: f64 = 1e-12;

fn err_scaled(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1.0)
}

/// Largest [`err_scaled`] of `ours` against the reference vector, `None` when the
/// lengths differ.
fn vector_err(ours: &[f64], reference: &[f64]) -> Option<f64> {
    (ours.len() == reference.len()).then(|| {
        ours.iter()
            .zip(reference)
            .map(|(a, b)| err_scaled(*a, *b))
            .fold(0.0, f64::max)
    })
}

/// Largest [`err_scaled`] of the 6×n matrix `ours(row, column)` against the reference's
/// rows, `None` when the shape differs.
fn matrix_err(ours: impl Fn(usize, usize) -> f64, reference: &[Vec<f64>], n: usize) -> Option<f64> {
    if reference.len() != 6 || reference.iter().any(|row| row.len() != n) {
        return None;
    }
    let mut e = 0.0f64;
    for (i, row) in reference.iter().enumerate() {
        for (j, v) in row.iter().enumerate() {
            e = e.max(err_scaled(ours(i, j), *v));
        }
    }
    Some(e)
}

/// Compares the fixture at `path` at [`TOLERANCE`] (or the fixture's `tolerance`,
/// whichever is smaller). A relative `urdf` path in the fixture is resolved against
/// `root`.
pub fn check_fixture(path: &Path, root: &Path) -> Result<Report, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    check_fixture_text(&text, path, root)
}

/// [`check_fixture`] of the fixture's text (`path` only names it in errors).
fn check_fixture_text(text: &str, path: &Path, root: &Path) -> Result<Report, String> {
    let fx: Fixture = serde_json::from_str(text).map_err(|e| format!("{}: {e}", path.display()))?;
    let urdf = {
        let p = PathBuf::from(&fx.urdf);
        if p.is_absolute() { p } else { root.join(p) }
    };
    let options = LoadOptions {
        floating_base: fx.floating_base,
    };
    let model =
        load_model_file_with(&urdf, &options).map_err(|e| format!("{}: {e}", urdf.display()))?;
    let mut failures = Vec::new();
    if model.q_names() != fx.joint_names {
        failures.push(format!(
            "q order differs: kinserve {:?}, fixture {:?}",
            model.q_names(),
            fx.joint_names
        ));
    }
    let tol = TOLERANCE.min(fx.tolerance);
    let n = model.nv();
    let g = Vector3::from(fx.gravity);
    let mut ws = Workspace::new(&model);
    let mut jb = Matrix6xX::zeros(n);
    let mut jf = Matrix6xX::zeros(n);
    let mut tau = vec![0.0; n];
    let mut djdt = vec![0.0; 6 * n];
    let mut max_err = [0.0f64; 3];
    let mut max_err_motion = [0.0f64; 3];
    let (mut frames, mut velocity_frames, mut jacobian_dot_frames) = (0, 0, 0);
    let mut motion_samples = 0;
    for (si, s) in fx.samples.iter().enumerate() {
        if let Err(e) = forward_kinematics(&model, &mut ws, &s.q) {
            failures.push(format!("sample {si}: {e}"));
            continue;
        }
        let qdot = match &s.qdot {
            Some(qd) if qd.len() == n => {
                joint_twists(&model, &mut ws, qd);
                Some(qd.as_slice())
            }
            Some(qd) => {
                failures.push(format!(
                    "sample {si}: qdot has {} values, not {n}",
                    qd.len()
                ));
                None
            }
            None => None,
        };
        let mut sample_compared = [false; 2];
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
                match matrix_err(|i, j| jm[(i, j)], rj, n) {
                    Some(e) => e_jac = e_jac.max(e),
                    None => {
                        failures.push(format!("sample {si} frame {name}: Jacobian shape differs"))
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
            let Some(qd) = qdot else {
                if r.has_motion() && s.qdot.is_none() {
                    failures.push(format!(
                        "sample {si} frame {name}: velocities or J̇ but the sample has no qdot"
                    ));
                }
                continue;
            };
            let m = match compare_motion(&model, &ws, f, r, qd, &mut djdt) {
                Ok(m) => m,
                Err(e) => {
                    failures.push(format!("sample {si} frame {name}: {e}"));
                    continue;
                }
            };
            for (max, e) in max_err_motion.iter_mut().zip(m.err) {
                *max = max.max(e);
            }
            velocity_frames += usize::from(m.compared[0]);
            jacobian_dot_frames += usize::from(m.compared[1]);
            sample_compared[0] |= m.compared[0];
            sample_compared[1] |= m.compared[1];
            if m.err.iter().any(|e| *e > tol) {
                failures.push(format!(
                    "sample {si} frame {name}: twist err {:.2e}, J̇ err {:.2e}, J̇q̇ err {:.2e}",
                    m.err[0], m.err[1], m.err[2]
                ));
            }
        }
        motion_samples += usize::from(sample_compared == [true; 2]);
        gravity_torque(&model, &mut ws, &g, &mut tau);
        let Some(e_g) = vector_err(&tau, &s.gravity_torque) else {
            failures.push(format!("sample {si}: gravity torque length differs"));
            continue;
        };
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
        max_err_motion,
        velocity_frames,
        jacobian_dot_frames,
        motion_samples,
        tolerance: tol,
        failures,
    })
}

/// One frame's motion comparison.
struct MotionErr {
    /// Largest errors of the twist, J̇ and the drift, both references.
    err: [f64; 3],
    /// Whether the twists (both references) and J̇ with the drift (both references)
    /// were compared.
    compared: [bool; 2],
}

/// Compares the motion references of frame `f` (`r`) at `qdot`, after FK and
/// [`joint_twists`] at the sample; `djdt` is a 6·nv scratch buffer.
fn compare_motion(
    model: &RobotModel,
    ws: &Workspace,
    f: usize,
    r: &FrameRef,
    qdot: &[f64],
    djdt: &mut [f64],
) -> Result<MotionErr, String> {
    let n = model.nv();
    let mut err = [0.0f64; 3];
    let mut compared = [true; 2];
    for reference in [Reference::Base, Reference::Frame] {
        let MotionRef {
            twist,
            jacobian_dot,
            drift,
        } = r.motion(reference);
        match twist {
            Some(v) => {
                let e = vector_err(&frame_twist(model, ws, f, reference), v)
                    .ok_or_else(|| format!("{reference:?} velocity has {} values", v.len()))?;
                err[0] = err[0].max(e);
            }
            None => compared[0] = false,
        }
        if jacobian_dot.is_none() && drift.is_none() {
            compared[1] = false;
            continue;
        }
        let ours = jacobian_derivative(model, ws, f, None, reference, qdot, djdt);
        match jacobian_dot {
            Some(dj) => {
                let e = matrix_err(|i, j| djdt[6 * j + i], dj, n)
                    .ok_or_else(|| format!("{reference:?} J̇ shape differs"))?;
                err[1] = err[1].max(e);
            }
            None => compared[1] = false,
        }
        match drift {
            Some(d) => {
                let e = vector_err(&ours, d)
                    .ok_or_else(|| format!("{reference:?} drift has {} values", d.len()))?;
                err[2] = err[2].max(e);
            }
            None => compared[1] = false,
        }
    }
    Ok(MotionErr { err, compared })
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::Value;

    /// A bundled fixture with a mimic joint (its J̇ column is folded into the master's).
    const FIXTURE: &str = "tests/fixtures/pinocchio/panda.json";
    const MOTION_FIELDS: [&str; 6] = [
        "velocity_base",
        "velocity_frame",
        "jacobian_dot_base",
        "jacobian_dot_frame",
        "drift_base",
        "drift_frame",
    ];

    fn root() -> &'static Path {
        Path::new(env!("CARGO_MANIFEST_DIR"))
    }

    fn fixture() -> Value {
        let text = std::fs::read_to_string(root().join(FIXTURE)).expect("fixture");
        serde_json::from_str(&text).expect("JSON")
    }

    fn check(fx: &Value) -> Report {
        check_fixture_text(&fx.to_string(), Path::new(FIXTURE), root()).expect("a fixture")
    }

    fn frames_mut(fx: &mut Value) -> impl Iterator<Item = &mut serde_json::Map<String, Value>> {
        fx["samples"]
            .as_array_mut()
            .expect("samples")
            .iter_mut()
            .flat_map(|s| s["frames"].as_object_mut().expect("frames").values_mut())
            .map(|f| f.as_object_mut().expect("a frame"))
    }

    /// example-robot-data's floating-base robots (solo12, ANYmal, Talos) with Pinocchio's
    /// `JointModelFreeFlyer` root against kinserve's `floating_base`: poses, Jacobians
    /// (both references, the 6 base columns included), twists, J̇, drifts and the
    /// gravity torque with the base's 6 entries (`tools/reference/floating_fixtures.py`,
    /// its docstring for the mapping of conventions).
    #[test]
    fn floating_base_fixtures_agree() {
        let dir = root().join("tests/fixtures/pinocchio_floating");
        let mut paths: Vec<_> = std::fs::read_dir(&dir)
            .expect("tests/fixtures/pinocchio_floating")
            .map(|e| e.expect("entry").path())
            .filter(|p| p.extension().is_some_and(|e| e == "json"))
            .collect();
        paths.sort();
        assert!(paths.len() >= 3, "{paths:?}");
        let mut worst = [0.0f64; 6];
        for p in &paths {
            let r = check_fixture(p, root()).expect("a fixture");
            assert!(r.failures.is_empty(), "{}: {:#?}", r.robot, r.failures);
            assert!(r.dof > 6 && r.tolerance <= 1e-10, "{}", r.robot);
            assert_eq!(r.motion_samples, r.samples, "{}", r.robot);
            assert_eq!(r.jacobian_dot_frames, r.frames, "{}", r.robot);
            for (w, e) in worst.iter_mut().zip(r.max_errors()) {
                *w = w.max(e);
            }
            println!("{}: {:?}", r.robot, r.max_errors());
        }
        println!("largest differences {QUANTITIES:?}: {worst:?}");
    }

    #[test]
    fn the_bundled_fixture_agrees_in_motion_too() {
        let r = check(&fixture());
        assert!(r.failures.is_empty(), "{:#?}", r.failures);
        assert_eq!(r.motion_samples, r.samples);
        assert_eq!(r.velocity_frames, r.frames);
        assert!(
            r.jacobian_dot_frames >= r.samples,
            "{}",
            r.jacobian_dot_frames
        );
        assert!(r.max_err_motion.iter().all(|e| *e <= TOLERANCE));
    }

    /// Fixtures written before the motion fields still pass, comparing none of them.
    #[test]
    fn a_fixture_without_motion_fields_passes() {
        let full = check(&fixture());
        let mut fx = fixture();
        for s in fx["samples"].as_array_mut().expect("samples") {
            s.as_object_mut().expect("sample").remove("qdot");
        }
        for f in frames_mut(&mut fx) {
            for field in MOTION_FIELDS {
                f.remove(field);
            }
        }
        let r = check(&fx);
        assert!(r.failures.is_empty(), "{:#?}", r.failures);
        assert_eq!(r.frames, full.frames);
        assert_eq!(r.max_err, full.max_err);
        assert_eq!(
            (r.velocity_frames, r.jacobian_dot_frames, r.motion_samples),
            (0, 0, 0)
        );
        assert_eq!(r.max_err_motion, [0.0; 3]);
    }

    /// Moving any one motion value (or q̇) by 1e-9 fails the comparison, as do motion
    /// fields without a q̇ and a J̇ of the wrong shape.
    #[test]
    fn a_wrong_motion_value_fails() {
        for field in MOTION_FIELDS {
            let mut fx = fixture();
            let f = frames_mut(&mut fx)
                .filter(|f| f.contains_key(field))
                .nth(3)
                .expect("a frame with the field");
            let x = match &mut f[field] {
                Value::Array(v) if v[0].is_array() => &mut v[4][1],
                Value::Array(v) => &mut v[4],
                _ => panic!("{field}"),
            };
            *x = (x.as_f64().expect("a number") + 1e-9).into();
            let r = check(&fx);
            let what = ["twist err", "J̇ err", "J̇q̇ err"][MOTION_FIELDS
                .iter()
                .position(|f| *f == field)
                .expect("a field")
                / 2];
            assert!(
                r.failures.len() == 1 && r.failures[0].contains(what),
                "{field}: {:#?}",
                r.failures
            );
        }
        let mut fx = fixture();
        fx["samples"][3]["qdot"][2] =
            (fx["samples"][3]["qdot"][2].as_f64().expect("q̇") + 1e-9).into();
        assert!(!check(&fx).failures.is_empty(), "a moved q̇");

        let mut fx = fixture();
        fx["samples"][3]
            .as_object_mut()
            .expect("sample")
            .remove("qdot");
        let r = check(&fx);
        assert!(
            r.failures.iter().any(|f| f.contains("no qdot")),
            "{:#?}",
            r.failures
        );

        let mut fx = fixture();
        let f = frames_mut(&mut fx)
            .find(|f| f.contains_key("jacobian_dot_frame"))
            .expect("a J̇");
        f["jacobian_dot_frame"].as_array_mut().expect("rows").pop();
        let r = check(&fx);
        assert!(
            r.failures.iter().any(|f| f.contains("J̇ shape differs")),
            "{:#?}",
            r.failures
        );
    }
}
