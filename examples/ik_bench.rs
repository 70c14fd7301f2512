//! kinserve's position IK in process, one target at a time on one thread, timed per
//! solve: the in-process side of `benches/ik/run.sh`.
//!
//! ```sh
//! cargo run --release --example ik_bench -- panda targets.json [out.json]
//! ```
//! `<robot>` is a bundled robot (`robots/<robot>.urdf`) or a path to a URDF file.
//! `targets.json`: `{"frame": "panda_hand_tcp", "joints": [names of the seeds' columns],
//! "targets": [[16 numbers: the 4×4 pose, rows first], ...], "seeds": [[...], ...],
//! "rng_seed": 0, "warmup": 200}` (`joints`, `rng_seed` and `warmup` are optional;
//! without `joints` the seeds are in the model's q order). Each target is solved by
//! one `algo::ik::IkSolver` of the task (as each of the service's pool threads keeps
//! one) with the default options (the HTTP endpoint's defaults) and
//! `algo::ik::restart_stream` of the target and its seed as the restarts' stream, as
//! the service does (so the service answers the same bits). The first `warmup` targets
//! (default 200) are solved once untimed before the timed pass over all of them.
//!
//! Writes (to `out.json`, or standard output) `{"joints": [...], "q": [[...], ...],
//! "converged": [...], "ns": [...], "iterations": [...], "attempts": [...],
//! "position_error": [...], "orientation_error": [...]}`, q in the order of the input's
//! `joints`, `ns` the wall time of each solve in nanoseconds.

use std::path::{Path, PathBuf};
use std::time::Instant;

use kinserve::Workspace;
use kinserve::algo::RowSet;
use kinserve::algo::ik::{IkOptions, IkSolver, IkTask, restart_stream};
use kinserve::math::Pose;
use kinserve::model::load_model_file;
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

#[derive(Deserialize)]
struct Input {
    frame: String,
    #[serde(default)]
    joints: Option<Vec<String>>,
    targets: Vec<Vec<f64>>,
    seeds: Vec<Vec<f64>>,
    #[serde(default)]
    rng_seed: u64,
    #[serde(default)]
    warmup: Option<usize>,
}

#[derive(Serialize)]
struct Output {
    robot: String,
    frame: String,
    joints: Vec<String>,
    q: Vec<Vec<f64>>,
    converged: Vec<bool>,
    ns: Vec<u64>,
    iterations: Vec<usize>,
    attempts: Vec<usize>,
    position_error: Vec<f64>,
    orientation_error: Vec<f64>,
}

fn fail(msg: String) -> ! {
    eprintln!("ik_bench: {msg}");
    std::process::exit(2);
}

fn pose(m: &[f64], i: usize) -> Pose {
    if m.len() != 16 {
        fail(format!("target {i}: {} numbers, not 16", m.len()));
    }
    let rot = Matrix3::new(m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10]);
    Pose::new(rot, Vector3::new(m[3], m[7], m[11]))
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 2 || args.len() > 3 {
        fail("usage: ik_bench <robot | file.urdf> <targets.json> [out.json]".into());
    }
    let path = if args[0].ends_with(".urdf") {
        PathBuf::from(&args[0])
    } else {
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("robots")
            .join(format!("{}.urdf", args[0]))
    };
    let model =
        load_model_file(&path).unwrap_or_else(|e| fail(format!("loading {}: {e}", path.display())));
    let text = std::fs::read_to_string(&args[1])
        .unwrap_or_else(|e| fail(format!("reading {}: {e}", args[1])));
    let input: Input =
        serde_json::from_str(&text).unwrap_or_else(|e| fail(format!("{}: {e}", args[1])));

    let n = model.dof();
    let own = model.joint_names();
    let joints = input.joints.clone().unwrap_or_else(|| own.clone());
    // column[k] = the input column of the model's joint k.
    let column: Vec<usize> = own
        .iter()
        .map(|name| {
            joints
                .iter()
                .position(|j| j == name)
                .unwrap_or_else(|| fail(format!("joints: the model's joint {name} is missing")))
        })
        .collect();
    if joints.len() != n {
        fail(format!("joints: {} names, the model has {n}", joints.len()));
    }
    let frame = model
        .frame_id(&input.frame)
        .unwrap_or_else(|e| fail(format!("frame: {e}")));
    let b = input.targets.len();
    if input.seeds.len() != b {
        fail(format!("{} targets but {} seeds", b, input.seeds.len()));
    }
    let poses: Vec<Pose> = input
        .targets
        .iter()
        .enumerate()
        .map(|(i, m)| pose(m, i))
        .collect();
    let seeds: Vec<Vec<f64>> = input
        .seeds
        .iter()
        .enumerate()
        .map(|(i, s)| {
            if s.len() != n {
                fail(format!("seed {i}: {} values, not {n}", s.len()));
            }
            column.iter().map(|&c| s[c]).collect()
        })
        .collect();

    let task = IkTask {
        frames: vec![frame],
        rows: RowSet::all(),
        ..Default::default()
    };
    let opts = IkOptions {
        rng_seed: input.rng_seed,
        ..IkOptions::default()
    };
    let mut ws = Workspace::new(&model);
    // One solver for the task, as each of the service's pool threads keeps one.
    let mut solver = IkSolver::new(&model, &task);
    let mut one = |ws: &mut Workspace, i: usize| {
        let target = std::slice::from_ref(&poses[i]);
        // The restarts' stream as the service draws it: from the target and its seed.
        let stream = restart_stream(target, &seeds[i]);
        solver
            .solve(ws, target, &seeds[i], &opts, stream, &|| false)
            .unwrap_or_else(|| fail("stopped".into()))
    };
    for i in 0..input.warmup.unwrap_or(200).min(b) {
        std::hint::black_box(one(&mut ws, i));
    }

    let mut out = Output {
        robot: model.name.clone(),
        frame: input.frame.clone(),
        joints: joints.clone(),
        q: Vec::with_capacity(b),
        converged: Vec::with_capacity(b),
        ns: Vec::with_capacity(b),
        iterations: Vec::with_capacity(b),
        attempts: Vec::with_capacity(b),
        position_error: Vec::with_capacity(b),
        orientation_error: Vec::with_capacity(b),
    };
    for i in 0..b {
        let t = Instant::now();
        let o = one(&mut ws, i);
        let ns = t.elapsed().as_nanos() as u64;
        let s = &o.solutions[0];
        // Back into the input's column order.
        let mut q = vec![0.0; n];
        for (k, &c) in column.iter().enumerate() {
            q[c] = s.q[k];
        }
        out.q.push(q);
        out.converged.push(o.converged);
        out.ns.push(ns);
        out.iterations.push(o.iterations);
        out.attempts.push(o.attempts);
        out.position_error.push(s.position_error);
        out.orientation_error.push(s.orientation_error);
    }
    let json = serde_json::to_string(&out).unwrap_or_else(|e| fail(format!("output: {e}")));
    match args.get(2) {
        Some(p) => std::fs::write(p, json).unwrap_or_else(|e| fail(format!("writing {p}: {e}"))),
        None => println!("{json}"),
    }
}
