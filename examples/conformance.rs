//! `cargo run --release --example conformance -- DIR [--expect FILE] [--write-expect FILE]`:
//! compares kinserve with every Pinocchio fixture in DIR (see tools/reference/conformance.sh)
//! and prints a table. Exits non-zero when any robot disagrees or no fixture was found.
//!
//! `--expect FILE` (tools/reference/expected_conformance.json): the robots that must be compared
//! and the ones that must be skipped, with the reason (DIR/skipped.json, written by
//! pinocchio_fixtures.py). Any difference — a robot missing or extra, a new skip, a skip whose
//! reason changed — fails the run and is named. `--write-expect FILE` writes what this run saw
//! to FILE instead (the differences are printed, not an error): the deliberate way to update it.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use kinserve::conformance::{QUANTITIES, check_fixture};
use serde::Deserialize;

const UPDATE_HINT: &str =
    "bash tools/reference/conformance.sh --write-expect tools/reference/expected_conformance.json";

const ABOUT: &str = "The example-robot-data robots (versions pinned in tools/reference/requirements.txt) that \
tools/reference/conformance.sh must compare with Pinocchio, and the ones it must skip, with the reason \
pinocchio_fixtures.py gives. Any difference fails the run. To change it deliberately: \
bash tools/reference/conformance.sh --write-expect tools/reference/expected_conformance.json, \
then review and commit the diff.";

/// tools/reference/expected_conformance.json.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Expectation {
    #[allow(dead_code)]
    about: Option<String>,
    compared: Vec<String>,
    skipped: BTreeMap<String, String>,
}

/// One entry of DIR/skipped.json.
#[derive(Deserialize)]
struct Skip {
    robot: String,
    reason: String,
}

/// What happened to one robot.
#[derive(PartialEq, Eq, Clone)]
enum Status {
    Compared,
    Skipped(String),
    Absent,
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Status::Compared => write!(f, "compared"),
            Status::Skipped(why) => write!(f, "skipped ({why})"),
            Status::Absent => write!(f, "absent"),
        }
    }
}

struct Args {
    dir: PathBuf,
    expect: Option<PathBuf>,
    write_expect: Option<PathBuf>,
}

fn parse_args() -> Result<Args, String> {
    let usage = "usage: conformance DIR [--expect FILE] [--write-expect FILE]";
    let mut it = std::env::args().skip(1);
    let (mut dir, mut expect, mut write_expect) = (None, None, None);
    while let Some(a) = it.next() {
        match a.as_str() {
            "--expect" => expect = Some(PathBuf::from(it.next().ok_or(usage)?)),
            "--write-expect" => write_expect = Some(PathBuf::from(it.next().ok_or(usage)?)),
            _ if a.starts_with('-') || dir.is_some() => return Err(format!("{usage} (got {a:?})")),
            _ => dir = Some(PathBuf::from(a)),
        }
    }
    Ok(Args {
        dir: dir.ok_or(usage)?,
        expect,
        write_expect,
    })
}

fn main() -> ExitCode {
    let args = match parse_args() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::FAILURE;
        }
    };
    let dir = &args.dir;
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut paths: Vec<_> = match std::fs::read_dir(dir) {
        Ok(rd) => rd
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|e| e == "json") && !p.ends_with("skipped.json"))
            .collect(),
        Err(e) => {
            eprintln!("{}: {e}", dir.display());
            return ExitCode::FAILURE;
        }
    };
    paths.sort();
    let columns = QUANTITIES.map(|q| format!(" max err {q} |")).concat();
    println!("| robot | dof | samples | frames (twist, J̇) |{columns} result |");
    println!("|---|---|---|---|{}---|", "---|".repeat(QUANTITIES.len()));
    let (mut ok, mut bad) = (0, 0);
    let mut compared = BTreeSet::new();
    for p in &paths {
        match check_fixture(p, root) {
            Ok(r) => {
                let pass = r.failures.is_empty();
                let errs = r.max_errors().map(|e| format!(" {e:.1e} |")).concat();
                println!(
                    "| {} | {} | {} | {} ({}, {}) |{errs} {} |",
                    r.robot,
                    r.dof,
                    r.samples,
                    r.frames,
                    r.velocity_frames,
                    r.jacobian_dot_frames,
                    if pass { "agrees" } else { "DISAGREES" }
                );
                if pass {
                    ok += 1;
                } else {
                    bad += 1;
                    for f in &r.failures {
                        eprintln!("  {}: {f}", r.robot);
                    }
                }
                compared.insert(r.robot);
            }
            Err(e) => {
                bad += 1;
                println!(
                    "| {} | - | - | - |{} ERROR: {} |",
                    p.display(),
                    " - |".repeat(QUANTITIES.len()),
                    e.replace('|', "/")
                );
                if let Some(stem) = p.file_stem() {
                    compared.insert(stem.to_string_lossy().into_owned());
                }
            }
        }
    }
    println!("\nconformance: {ok} passed, {bad} failed");
    let mut failed = ok == 0 || bad > 0;

    if args.expect.is_some() || args.write_expect.is_some() {
        match check_expectation(&args, compared) {
            Ok(true) => {}
            Ok(false) => failed = true,
            Err(e) => {
                eprintln!("conformance: {e}");
                failed = true;
            }
        }
    }
    if failed {
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    }
}

/// Compares the robots compared and skipped in this run with the expectation file; with
/// `--write-expect`, writes them instead. `Ok(false)`: they differ (already reported).
fn check_expectation(args: &Args, compared: BTreeSet<String>) -> Result<bool, String> {
    let skipped_path = args.dir.join("skipped.json");
    let text = std::fs::read_to_string(&skipped_path).map_err(|e| {
        format!(
            "{}: {e} (written by pinocchio_fixtures.py --example-robot-data)",
            skipped_path.display()
        )
    })?;
    let skips: Vec<Skip> =
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", skipped_path.display()))?;
    let mut actual: BTreeMap<String, Status> = compared
        .into_iter()
        .map(|r| (r, Status::Compared))
        .collect();
    for s in skips {
        if let Some(prev) = actual.insert(s.robot.clone(), Status::Skipped(s.reason)) {
            return Err(format!(
                "robot {} is both {prev} and in {}",
                s.robot,
                skipped_path.display()
            ));
        }
    }
    let n_compared = actual.values().filter(|s| **s == Status::Compared).count();
    let n_skipped = actual.len() - n_compared;

    let mut expected: BTreeMap<String, Status> = BTreeMap::new();
    let expect_path = args.expect.as_ref().or(args.write_expect.as_ref());
    if let Some(path) = expect_path {
        let read = std::fs::read_to_string(path);
        // --write-expect may create the file; --expect needs it.
        if read.is_ok() || args.write_expect.is_none() {
            let text = read.map_err(|e| format!("{}: {e}", path.display()))?;
            let exp: Expectation =
                serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
            for r in exp.compared {
                if expected.insert(r.clone(), Status::Compared).is_some() {
                    return Err(format!("{}: robot {r} listed twice", path.display()));
                }
            }
            for (r, why) in exp.skipped {
                if expected.insert(r.clone(), Status::Skipped(why)).is_some() {
                    return Err(format!(
                        "{}: robot {r} is both compared and skipped",
                        path.display()
                    ));
                }
            }
        }
    }

    let names: BTreeSet<&String> = actual.keys().chain(expected.keys()).collect();
    let mut diffs = Vec::new();
    for name in names {
        let want = expected.get(name).unwrap_or(&Status::Absent);
        let got = actual.get(name).unwrap_or(&Status::Absent);
        let diff = match (want, got) {
            _ if want == got => continue,
            (Status::Absent, _) => format!("  {name}: not in the expectation, but {got}"),
            (_, Status::Absent) => format!(
                "  {name}: expected {want}, but neither compared nor skipped (no fixture, not in skipped.json)"
            ),
            _ => format!("  {name}: expected {want}, got {got}"),
        };
        diffs.push(diff);
    }

    if let Some(out) = &args.write_expect {
        write_expectation(out, &actual)?;
        println!(
            "conformance: wrote {} ({n_compared} compared, {n_skipped} skipped); {} change(s):",
            out.display(),
            diffs.len()
        );
        for d in &diffs {
            println!("{d}");
        }
        return Ok(true);
    }
    let path = expect_path
        .map(|p| p.display().to_string())
        .unwrap_or_default();
    if diffs.is_empty() {
        println!(
            "conformance: {n_compared} robots compared and {n_skipped} skipped, exactly as {path} expects"
        );
        return Ok(true);
    }
    eprintln!(
        "\nconformance: FAILED: the robots compared / skipped differ from {path} ({} difference(s)):",
        diffs.len()
    );
    for d in &diffs {
        eprintln!("{d}");
    }
    eprintln!(
        "If the change is deliberate (a new example-robot-data, a robot kinserve now takes or refuses), \
         update the expectation with\n  {UPDATE_HINT}\nand commit the reviewed diff of {path} with the change."
    );
    Ok(false)
}

/// Writes the expectation file, one robot a line.
fn write_expectation(path: &Path, actual: &BTreeMap<String, Status>) -> Result<(), String> {
    let q = |s: &str| serde_json::to_string(s).unwrap_or_default();
    let compared: Vec<String> = actual
        .iter()
        .filter(|(_, s)| **s == Status::Compared)
        .map(|(r, _)| format!("  {}", q(r)))
        .collect();
    let skipped: Vec<String> = actual
        .iter()
        .filter_map(|(r, s)| match s {
            Status::Skipped(why) => Some(format!("  {}: {}", q(r), q(why))),
            _ => None,
        })
        .collect();
    let text = format!(
        "{{\n \"about\": {},\n \"compared\": [\n{}\n ],\n \"skipped\": {{\n{}\n }}\n}}\n",
        q(ABOUT),
        compared.join(",\n"),
        skipped.join(",\n")
    );
    std::fs::write(path, text).map_err(|e| format!("{}: {e}", path.display()))
}
