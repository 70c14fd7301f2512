//! The Dockerfile cannot be built on this machine (no Docker engine), so what can be
//! checked without one is checked here: its dependency-caching stage builds the
//! manifest with stub sources, and Cargo refuses a manifest whose declared targets
//! have no file — every `[[bin]]` and `[[bench]]` of Cargo.toml must get a stub.

use std::path::Path;

/// The source file of each target declared in Cargo.toml (`path`, or the default
/// `benches/<name>.rs` of a bench).
fn declared_target_files(manifest: &str) -> Vec<String> {
    let mut files = Vec::new();
    let mut section = String::new();
    let (mut name, mut path) = (None::<String>, None::<String>);
    let mut flush = |section: &str, name: &mut Option<String>, path: &mut Option<String>| match (
        section,
        name.take(),
        path.take(),
    ) {
        (_, _, Some(p)) if section == "[[bin]]" || section == "[[bench]]" => files.push(p),
        ("[[bench]]", Some(n), None) => files.push(format!("benches/{n}.rs")),
        ("[[bin]]", Some(n), None) => files.push(format!("src/bin/{n}.rs")),
        _ => {}
    };
    for line in manifest.lines().map(str::trim) {
        if line.starts_with('[') {
            flush(&section, &mut name, &mut path);
            section = line.to_string();
            continue;
        }
        let value = |key: &str| {
            line.strip_prefix(key)
                .map(str::trim_start)
                .and_then(|r| r.strip_prefix('='))
                .map(|v| v.trim().trim_matches('"').to_string())
        };
        if let Some(v) = value("name") {
            name = Some(v);
        } else if let Some(v) = value("path") {
            path = Some(v);
        }
    }
    flush(&section, &mut name, &mut path);
    files
}

#[test]
fn the_dependency_stage_stubs_every_declared_target() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let manifest = std::fs::read_to_string(root.join("Cargo.toml")).expect("Cargo.toml");
    let dockerfile = std::fs::read_to_string(root.join("Dockerfile")).expect("Dockerfile");
    let files = declared_target_files(&manifest);
    for expected in ["src/main.rs", "src/bin/kinserve-load.rs", "benches/core.rs"] {
        assert!(
            files.iter().any(|f| f == expected),
            "{expected} in {files:?}"
        );
    }
    // The stage that builds the dependencies: up to the first `COPY src`.
    let (stage, _) = dockerfile
        .split_once("COPY src")
        .expect("the Dockerfile copies src/ after its dependency stage");
    for f in &files {
        assert!(
            stage.contains(&format!("> {f}")),
            "the Dockerfile's dependency stage writes no stub for {f} (declared in Cargo.toml)"
        );
    }
}
