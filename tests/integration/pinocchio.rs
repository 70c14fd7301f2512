//! kinserve against Pinocchio on the bundled URDF robots: poses, Jacobians (base and
//! frame reference), gravity torques, and at a q̇ per sample the frame twists, J̇ and
//! J̇q̇ (both references) to 1e-12 (`conformance::TOLERANCE`), from fixtures written by
//! `tools/reference/pinocchio_fixtures.py` (no Python needed here).

use std::path::Path;

use kinserve::conformance::{QUANTITIES, Report, check_fixture};

#[test]
fn bundled_urdf_robots_agree_with_pinocchio() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = root.join("tests/fixtures/pinocchio");
    let mut paths: Vec<_> = std::fs::read_dir(&dir)
        .expect("fixture dir")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    paths.sort();
    // Every bundled URDF has a fixture, and every fixture a bundled URDF.
    let stem = |p: &Path| -> String {
        p.file_name()
            .expect("file name")
            .to_string_lossy()
            .split('.')
            .next()
            .unwrap_or_default()
            .to_string()
    };
    let mut urdfs: Vec<String> = std::fs::read_dir(root.join("robots"))
        .expect("robots")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "urdf"))
        .map(|p| stem(&p))
        .collect();
    urdfs.sort();
    let fixtures: Vec<String> = paths.iter().map(|p| stem(p)).collect();
    assert_eq!(fixtures, urdfs, "fixtures vs bundled URDFs");
    assert!(urdfs.len() >= 7, "{urdfs:?}");
    let mut failed = Vec::new();
    for p in &paths {
        let r = check_fixture(p, root).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(
            r.tolerance,
            kinserve::conformance::TOLERANCE,
            "{}: held to the tolerance fixed in Rust, not a looser one",
            r.robot
        );
        assert!(
            r.samples >= 10 && r.frames > 0,
            "{}: too few comparisons",
            r.robot
        );
        // The bundled fixtures carry the motion fields: every sample compares the
        // twists and J̇ (with the drift) of at least one frame.
        assert_eq!(
            r.motion_samples, r.samples,
            "{}: samples without a twist and J̇ comparison",
            r.robot
        );
        let errs: Vec<String> = QUANTITIES
            .iter()
            .zip(r.max_errors())
            .map(|(q, e)| format!("{q} {e:.1e}"))
            .collect();
        let Report {
            robot,
            dof,
            samples,
            frames,
            velocity_frames: twists,
            jacobian_dot_frames: jdots,
            ..
        } = &r;
        eprintln!(
            "{robot:<16} dof {dof:>2} samples {samples:>2} frames {frames:>4} (twist {twists:>4}, \
             J̇ {jdots:>3})  max err {}",
            errs.join(" ")
        );
        if !r.failures.is_empty() {
            failed.push(format!("{}: {:#?}", r.robot, r.failures));
        }
    }
    assert!(
        failed.is_empty(),
        "disagreements with Pinocchio:\n{}",
        failed.join("\n")
    );
}
