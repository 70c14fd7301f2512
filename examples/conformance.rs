//! `cargo run --release --example conformance -- DIR`: compares kinserve with every
//! Pinocchio fixture in DIR (see tools/reference/conformance.sh) and prints a table.
//! Exits non-zero when any robot disagrees or no fixture was found.

use std::path::Path;
use std::process::ExitCode;

use kinserve::conformance::check_fixture;

fn main() -> ExitCode {
    let Some(dir) = std::env::args().nth(1) else {
        eprintln!("usage: conformance DIR");
        return ExitCode::FAILURE;
    };
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut paths: Vec<_> = match std::fs::read_dir(&dir) {
        Ok(rd) => rd
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|e| e == "json") && !p.ends_with("skipped.json"))
            .collect(),
        Err(e) => {
            eprintln!("{dir}: {e}");
            return ExitCode::FAILURE;
        }
    };
    paths.sort();
    println!(
        "| robot | dof | samples | frames | max err pose | max err J | max err gravity | result |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    let (mut ok, mut bad) = (0, 0);
    for p in &paths {
        match check_fixture(p, root) {
            Ok(r) => {
                let pass = r.failures.is_empty();
                println!(
                    "| {} | {} | {} | {} | {:.1e} | {:.1e} | {:.1e} | {} |",
                    r.robot,
                    r.dof,
                    r.samples,
                    r.frames,
                    r.max_err[0],
                    r.max_err[1],
                    r.max_err[2],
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
            }
            Err(e) => {
                bad += 1;
                println!(
                    "| {} | - | - | - | - | - | - | ERROR: {} |",
                    p.display(),
                    e.replace('|', "/")
                );
            }
        }
    }
    println!("\nconformance: {ok} passed, {bad} failed");
    if ok == 0 || bad > 0 {
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    }
}
