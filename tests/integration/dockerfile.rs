//! The Dockerfile cannot be built on this machine (no Docker engine), so what can be
//! checked without one is checked here: its dependency-caching stage builds the
//! manifest with stub sources, and Cargo refuses a manifest whose declared targets
//! have no file — every `[[bin]]` and `[[bench]]` of Cargo.toml must get a stub — and
//! a workspace whose members' manifests are missing: every member's Cargo.toml must
//! be copied in, and its declared targets stubbed too.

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

/// The directories of the workspace members other than the root (`members = [...]`
/// of `[workspace]`, one line or several).
fn workspace_members(manifest: &str) -> Vec<String> {
    let mut section = "";
    let mut list = String::new();
    let mut reading = false;
    for line in manifest.lines().map(str::trim) {
        if !reading && line.starts_with('[') {
            section = line;
            continue;
        }
        if section == "[workspace]" && (reading || line.starts_with("members")) {
            reading = true;
            list.push_str(line);
            if line.contains(']') {
                break;
            }
        }
    }
    let list = list
        .split_once('[')
        .and_then(|(_, rest)| rest.split_once(']'))
        .map_or("", |(list, _)| list);
    list.split(',')
        .map(|m| m.trim().trim_matches('"').trim_end_matches('/'))
        .filter(|m| !m.is_empty() && *m != ".")
        .map(str::to_string)
        .collect()
}

#[test]
fn the_dependency_stage_stubs_every_declared_target() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let manifest = std::fs::read_to_string(root.join("Cargo.toml")).expect("Cargo.toml");
    let dockerfile = std::fs::read_to_string(root.join("Dockerfile")).expect("Dockerfile");
    // The stage that builds the dependencies: up to the first `COPY src`.
    let (stage, _) = dockerfile
        .split_once("COPY src")
        .expect("the Dockerfile copies src/ after its dependency stage");
    let mut files = declared_target_files(&manifest);
    let members = workspace_members(&manifest);
    assert_eq!(members, ["tools/kinserve-load"], "the workspace members");
    for member in &members {
        let path = format!("{member}/Cargo.toml");
        let text = std::fs::read_to_string(root.join(&path)).expect(&path);
        assert!(
            stage.contains(&format!("COPY {path} ")),
            "the Dockerfile's dependency stage does not copy {path} (a workspace member)"
        );
        files.extend(
            declared_target_files(&text)
                .into_iter()
                .map(|f| format!("{member}/{f}")),
        );
    }
    for expected in [
        "src/main.rs",
        "tools/kinserve-load/src/main.rs",
        "benches/core.rs",
        "benches/json.rs",
    ] {
        assert!(
            files.iter().any(|f| f == expected),
            "{expected} in {files:?}"
        );
    }
    for f in &files {
        assert!(
            stage.contains(&format!("> {f}")),
            "the Dockerfile's dependency stage writes no stub for {f} (declared in a Cargo.toml)"
        );
    }
}

#[test]
fn members_are_read_from_the_workspace_section() {
    let one_line = "[package]\nname = \"a\"\n\n[workspace]\nmembers = [\".\", \"tools/x\"]\n";
    assert_eq!(workspace_members(one_line), ["tools/x"]);
    let lines = "x = 1\n[workspace]\nmembers = [\n    \".\",\n    \"a/b/\",\n    \"c\",\n]\nexclude = [\"fuzz\"]\n";
    assert_eq!(workspace_members(lines), ["a/b", "c"]);
    assert!(workspace_members("[package]\nname = \"a\"\n").is_empty());
}
