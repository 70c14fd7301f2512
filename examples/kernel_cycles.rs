//! Runs one kernel a fixed number of times, for `perf stat -e task-clock`
//! (CPU time of this process, which a loaded machine disturbs less than wall time;
//! this VM has no hardware counters):
//!
//! ```sh
//! cargo build --release --example kernel_cycles
//! perf stat -e task-clock target/release/examples/kernel_cycles fk 200000
//! ```
//! Modes: `fk`, `fk_jacobian` (one configuration at a time), `batch_fk`,
//! `batch_fk_jacobian` (the service's plan over batches of 1024, one thread, run inside
//! a pool job as the service does), and
//! `none` (loading only, to subtract). The count is the number of configurations.

use std::hint::black_box;
use std::sync::Arc;

use kinserve::Workspace;
use kinserve::algo::fk::forward_kinematics_unchecked;
use kinserve::algo::frame_pose;
use kinserve::algo::jacobian::{Reference, frame_jacobian};
use kinserve::batch::{Cancel, Engine};
use kinserve::model::load_model_file;
use kinserve::service::{ComputeRequest, FkSpec, JacobianSpec, Matrix, Plan};

fn main() {
    let mut args = std::env::args().skip(1);
    let mode = args.next().unwrap_or_else(|| "fk".into());
    let count: usize = args.next().and_then(|c| c.parse().ok()).unwrap_or(100_000);
    let robot = args.next().unwrap_or_else(|| "panda".into());
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("robots")
        .join(format!("{robot}.urdf"));
    let model = load_model_file(&path).expect("model");
    let n = model.dof();
    let tip = model.tips[0];
    let qs: Vec<f64> = (0..1024 * n)
        .map(|i| ((i * 7919) % 1000) as f64 * 0.006 - 3.0)
        .collect();
    let mut ws = Workspace::new(&model);
    match mode.as_str() {
        "none" => {}
        "fk" => {
            let mut out = [0.0; 16];
            for i in 0..count {
                let q = &qs[(i % 1024) * n..(i % 1024 + 1) * n];
                forward_kinematics_unchecked(&model, &mut ws, black_box(q));
                frame_pose(&model, &ws, tip).write_row_major(&mut out);
                black_box(&out);
            }
        }
        "fk_jacobian" => {
            let mut j = nalgebra::Matrix6xX::zeros(n);
            for i in 0..count {
                let q = &qs[(i % 1024) * n..(i % 1024 + 1) * n];
                forward_kinematics_unchecked(&model, &mut ws, black_box(q));
                frame_jacobian(&model, &ws, tip, None, Reference::Base, &mut j);
                black_box(&j);
            }
        }
        "batch_fk" | "batch_fk_jacobian" => {
            let engine = Engine::new(1).expect("pool");
            let name = model.frames[tip].name.clone();
            let req = ComputeRequest {
                q: Some(Matrix::batch("q", qs.clone(), 1024).expect("q")),
                fk: Some(FkSpec {
                    frames: Some(vec![name.clone()]),
                    ..Default::default()
                }),
                jacobian: (mode == "batch_fk_jacobian").then(|| JacobianSpec {
                    frame: Some(name),
                    ..Default::default()
                }),
                ..Default::default()
            };
            let plan = Plan::resolve(Arc::new(model.clone()), &req).expect("plan");
            // Inside a pool job, where the service executes a batch.
            engine.install(|| {
                for _ in 0..count / 1024 {
                    let out = plan.execute(&engine, black_box(&qs), Cancel::default());
                    black_box(out.expect("batch"));
                }
            });
        }
        other => panic!("unknown mode {other}"),
    }
}
