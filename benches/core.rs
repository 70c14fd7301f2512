//! Criterion benchmarks of the core computations, one configuration per iteration
//! unless stated otherwise.
//!
//! * `fk/<robot>` — FK of all joints + pose of the tip frame.
//! * `fk_jacobian/<robot>` — FK + 6×n Jacobian of the tip (base axes).
//! * `gravity/<robot>` — FK + gravity torque.
//! * `frame_velocity/<robot>` — FK + every moving joint's twist at q̇
//!   (`motion::joint_twists`) + the tip's twist in base axes (`motion::frame_twist`).
//! * `jacobian_derivative/<robot>` — FK + joint twists + the tip's 6×n J̇ in base axes
//!   and the drift J̇q̇ (`motion::jacobian_derivative`, no point offset).
//! * `dls/<robot>` — FK + Jacobian + damped joint velocity (λ = 0.05).
//! * `pinv_svd/<robot>` — FK + Jacobian + SVD pseudo-inverse joint velocity (λ = 0).
//! * `singularity/<robot>` — FK + Jacobian + singularity analysis.
//! * `svd/<m>x<n>`, `singular_values/<m>x<n>` — kinserve's SVD (`linalg::svd`: the
//!   one-sided Jacobi SVD up to `jacobi::MAX_K`, faer beyond) and its values-only path
//!   of random matrices; `svd_jacobi/<m>x<n>`, `svd_faer/<m>x<n>` — each backend
//!   alone, to place the crossover; `svd_nalgebra/<m>x<n>` — nalgebra's own SVD, for
//!   comparison only (kinserve does not use it: it is wrong on many rank-deficient
//!   matrices).
//! * `batch_fk/panda/<B>`, `batch_fk_jacobian/panda/<B>` — B tip poses (and 6×7
//!   Jacobians) through the service's own path: a resolved `Plan` executed by the
//!   batch engine (`Engine::new(0)`; `RAYON_NUM_THREADS=1` for one thread), which runs
//!   the lane kernels four configurations at a time; throughput in configurations.
//!   Timed inside a pool job, as `Service::compute` runs a batch.
//!
//! Inputs are random but seeded (ChaCha8), models are loaded once from `robots/`.
//! Run with `cargo bench --bench core`; the whole run is kept to a few minutes.
//!
//! With `KINSERVE_PINOCCHIO_CHECK` set to the `check.tsv` that
//! `benches/pinocchio/gen_models.py` writes (`benches/pinocchio/run.sh` sets it), the
//! bench first computes the `panda` and `ur5e` lines' tip pose, Jacobian, gravity
//! torque, tip twist and J̇ with kinserve and exits if any differs from Pinocchio's
//! by more than 1e-9, so the Pinocchio comparison times the same results.

use std::hint::black_box;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use criterion::{BenchmarkGroup, Criterion, SamplingMode, Throughput, measurement::WallTime};
use kinserve::algo::jacobian::{Reference, frame_jacobian};
use kinserve::algo::linalg::{singular_values, svd};
use kinserve::algo::motion::{frame_twist, jacobian_derivative, joint_twists};
use kinserve::algo::singularity::{DEFAULT_THRESHOLD, analyze};
use kinserve::algo::statics::{DEFAULT_GRAVITY, gravity_torque};
use kinserve::algo::velocity::{Shaping, VelocityOptions, joint_velocity};
use kinserve::algo::{forward_kinematics, frame_pose};
use kinserve::batch::{Cancel, Engine};
use kinserve::model::{JointType, load_model_file};
use kinserve::service::{ComputeRequest, FkSpec, JacobianSpec, Matrix, Plan};
use kinserve::{RobotModel, Workspace};
use nalgebra::{DMatrix, Matrix6xX, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Robots benchmarked: (label, file in `robots/`, tip frame).
const ROBOTS: [(&str, &str, &str); 4] = [
    ("panda", "panda.urdf", "panda_link8"),
    ("ur5e", "ur5e.urdf", "tool0"),
    ("long_chain_32", "long_chain_32.urdf", "tip"),
    ("iiwa14", "iiwa14.urdf", "iiwa_link_ee"),
];

/// Distinct random configurations cycled through by the per-configuration benches.
const NUM_CONFIGS: usize = 256;

/// Batch sizes of `batch_fk`.
const BATCH_SIZES: [usize; 4] = [1, 64, 1024, 16384];

/// Matrix sizes of `svd`, and of `svd_nalgebra`.
const SVD_SIZES: [(usize, usize); 9] = [
    (6, 6),
    (6, 7),
    (6, 9),
    (12, 14),
    (6, 32),
    (16, 40),
    (18, 40),
    (64, 64),
    (200, 200),
];
/// Sizes of `singular_values` (the 6×n Jacobians of 6- to 9-joint arms).
const SINGULAR_VALUES_SIZES: [(usize, usize); 3] = [(6, 6), (6, 7), (6, 9)];
/// Sizes where both backends are timed, to place the Jacobi/faer crossover
/// (`kinserve::algo::jacobi::MAX_K`: the Jacobi SVD takes nothing larger; 32×32, where
/// the two tied, is in docs/performance.md's history).
const BACKEND_SIZES: [(usize, usize); 5] = [(6, 7), (12, 14), (6, 32), (16, 40), (18, 40)];
const NALGEBRA_SVD_SIZES: [(usize, usize); 4] = [(6, 7), (12, 14), (64, 64), (200, 200)];

/// A loaded robot with its tip frame and seeded random inputs.
struct Bench {
    label: &'static str,
    model: RobotModel,
    tip: usize,
    /// `NUM_CONFIGS` configurations within the joint limits.
    qs: Vec<Vec<f64>>,
    /// `NUM_CONFIGS` twists, components in [-1, 1).
    twists: Vec<[f64; 6]>,
    /// `NUM_CONFIGS` joint velocities q̇, components in [-1, 1) (rad/s, m/s).
    qdots: Vec<Vec<f64>>,
}

fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

fn robots_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("robots")
}

/// A random configuration within the joint limits (continuous: [-π, π]; ranges
/// clipped to [-3.2, 3.2]), as in the integration tests.
fn random_q(model: &RobotModel, rng: &mut ChaCha8Rng) -> Vec<f64> {
    model
        .actuated
        .iter()
        .map(|j| {
            let (lo, hi) = match j.jtype {
                JointType::Continuous => (-std::f64::consts::PI, std::f64::consts::PI),
                _ => (j.lower.max(-3.2), j.upper.min(3.2)),
            };
            if hi > lo {
                rng.random_range(lo..hi)
            } else {
                lo
            }
        })
        .collect()
}

fn random_matrix(m: usize, n: usize, rng: &mut ChaCha8Rng) -> DMatrix<f64> {
    DMatrix::from_fn(m, n, |_, _| rng.random_range(-1.0..1.0))
}

fn load_robots() -> Vec<Bench> {
    ROBOTS
        .iter()
        .enumerate()
        .map(|(i, &(label, file, tip))| {
            let path = robots_dir().join(file);
            let model = load_model_file(&path).unwrap_or_else(|e| panic!("{file}: {e}"));
            let tip = model
                .frame_id(tip)
                .unwrap_or_else(|e| panic!("{file}: {e}"));
            let mut r = rng(1000 + i as u64);
            let qs = (0..NUM_CONFIGS).map(|_| random_q(&model, &mut r)).collect();
            let twists = (0..NUM_CONFIGS)
                .map(|_| std::array::from_fn(|_| r.random_range(-1.0..1.0)))
                .collect();
            // Drawn after the others, which stay as they were.
            let qdots = (0..NUM_CONFIGS)
                .map(|_| {
                    (0..model.dof())
                        .map(|_| r.random_range(-1.0..1.0))
                        .collect()
                })
                .collect();
            Bench {
                label,
                model,
                tip,
                qs,
                twists,
                qdots,
            }
        })
        .collect()
}

/// Modest settings so that the whole run stays within a few minutes on 2 cores.
fn configure(g: &mut BenchmarkGroup<'_, WallTime>) {
    g.warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2))
        .sample_size(50);
}

/// FK + 6×n Jacobian of the tip into `jac`, then the Jacobian as the `DMatrix` the
/// solvers take (one conversion per configuration, as the service does).
fn fk_jacobian_dmatrix(
    b: &Bench,
    ws: &mut Workspace,
    jac: &mut Matrix6xX<f64>,
    q: &[f64],
) -> DMatrix<f64> {
    forward_kinematics(&b.model, ws, q).expect("fk");
    frame_jacobian(&b.model, ws, b.tip, None, Reference::Base, jac);
    DMatrix::from_column_slice(6, jac.ncols(), jac.as_slice())
}

fn bench_fk(c: &mut Criterion, robots: &[Bench]) {
    let mut g = c.benchmark_group("fk");
    configure(&mut g);
    for b in robots {
        let mut ws = Workspace::new(&b.model);
        let mut i = 0usize;
        g.bench_function(b.label, |bch| {
            bch.iter(|| {
                let q = &b.qs[i % NUM_CONFIGS];
                i = i.wrapping_add(1);
                forward_kinematics(&b.model, &mut ws, black_box(q)).expect("fk");
                black_box(frame_pose(&b.model, &ws, b.tip))
            })
        });
    }
    g.finish();
}

fn bench_fk_jacobian(c: &mut Criterion, robots: &[Bench]) {
    let mut g = c.benchmark_group("fk_jacobian");
    configure(&mut g);
    for b in robots {
        let mut ws = Workspace::new(&b.model);
        let mut jac = Matrix6xX::zeros(b.model.dof());
        let mut i = 0usize;
        g.bench_function(b.label, |bch| {
            bch.iter(|| {
                let q = &b.qs[i % NUM_CONFIGS];
                i = i.wrapping_add(1);
                forward_kinematics(&b.model, &mut ws, black_box(q)).expect("fk");
                let pose = frame_jacobian(&b.model, &ws, b.tip, None, Reference::Base, &mut jac);
                black_box((&pose, &jac));
            })
        });
    }
    g.finish();
}

fn bench_gravity(c: &mut Criterion, robots: &[Bench]) {
    let mut g = c.benchmark_group("gravity");
    configure(&mut g);
    let gravity = Vector3::from(DEFAULT_GRAVITY);
    for b in robots {
        let mut ws = Workspace::new(&b.model);
        let mut tau = vec![0.0; b.model.dof()];
        let mut i = 0usize;
        g.bench_function(b.label, |bch| {
            bch.iter(|| {
                let q = &b.qs[i % NUM_CONFIGS];
                i = i.wrapping_add(1);
                forward_kinematics(&b.model, &mut ws, black_box(q)).expect("fk");
                gravity_torque(&b.model, &mut ws, &gravity, &mut tau);
                black_box(&tau);
            })
        });
    }
    g.finish();
}

/// FK + joint twists + the tip's twist (base axes), as the service's `frame_velocity`.
fn bench_frame_velocity(c: &mut Criterion, robots: &[Bench]) {
    let mut g = c.benchmark_group("frame_velocity");
    configure(&mut g);
    for b in robots {
        let mut ws = Workspace::new(&b.model);
        let mut i = 0usize;
        g.bench_function(b.label, |bch| {
            bch.iter(|| {
                let k = i % NUM_CONFIGS;
                i = i.wrapping_add(1);
                forward_kinematics(&b.model, &mut ws, black_box(&b.qs[k])).expect("fk");
                joint_twists(&b.model, &mut ws, black_box(&b.qdots[k]));
                black_box(frame_twist(&b.model, &ws, b.tip, Reference::Base))
            })
        });
    }
    g.finish();
}

/// FK + joint twists + the tip's J̇ and drift J̇q̇ (base axes, no point), as the
/// service's `jacobian_derivative`.
fn bench_jacobian_derivative(c: &mut Criterion, robots: &[Bench]) {
    let mut g = c.benchmark_group("jacobian_derivative");
    configure(&mut g);
    for b in robots {
        let mut ws = Workspace::new(&b.model);
        let mut dj = vec![0.0; 6 * b.model.dof()];
        let mut i = 0usize;
        g.bench_function(b.label, |bch| {
            bch.iter(|| {
                let k = i % NUM_CONFIGS;
                i = i.wrapping_add(1);
                let qd = black_box(&b.qdots[k]);
                forward_kinematics(&b.model, &mut ws, black_box(&b.qs[k])).expect("fk");
                joint_twists(&b.model, &mut ws, qd);
                let drift =
                    jacobian_derivative(&b.model, &ws, b.tip, None, Reference::Base, qd, &mut dj);
                black_box((&drift, &dj));
            })
        });
    }
    g.finish();
}

/// Comma-separated numbers of a `check.tsv` field.
fn parse_list(s: &str) -> Vec<f64> {
    s.split(',')
        .filter(|x| !x.is_empty())
        .map(|x| {
            x.parse()
                .unwrap_or_else(|e| panic!("check.tsv: `{x}`: {e}"))
        })
        .collect()
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len(), "check.tsv: value count");
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// kinserve against Pinocchio at one (q, q̇) of each robot of `check.tsv` that kinserve
/// benches as well (`panda`: Pinocchio's mimic model, the same 8 q; `ur5e`): tip pose,
/// Jacobian, gravity torque, tip twist and J̇, all in base axes. Pinocchio's 6-vectors
/// are [v; ω], kinserve's [ω; v]; q is matched by joint name.
fn check_against_pinocchio(path: &str, robots: &[Bench]) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let mut checked = Vec::new();
    for line in text.lines().filter(|l| !l.is_empty()) {
        let f: Vec<&str> = line.split('\t').collect();
        let Some(b) = robots.iter().find(|b| b.label == f[0]) else {
            continue;
        };
        assert!(f.len() >= 9, "{path}: {} has no twist/J̇ columns", f[0]);
        let n = b.model.dof();
        let (pq, pv) = (parse_list(f[1]), parse_list(f[5]));
        let names: Vec<&str> = f[8].split(',').collect();
        assert_eq!(names.len(), n, "{}: Pinocchio nq vs kinserve dof", b.label);
        // Pinocchio's q index of each kinserve q entry.
        let idx: Vec<usize> = b
            .model
            .actuated
            .iter()
            .map(|j| {
                names
                    .iter()
                    .position(|&nm| nm == j.name)
                    .unwrap_or_else(|| panic!("{}: no Pinocchio joint {}", b.label, j.name))
            })
            .collect();
        let q: Vec<f64> = idx.iter().map(|&i| pq[i]).collect();
        let qd: Vec<f64> = idx.iter().map(|&i| pv[i]).collect();
        // [v; ω] rows of Pinocchio column c (q index idx[c]) as kinserve's [ω; v].
        let swap6 = |v: &[f64]| [v[3], v[4], v[5], v[0], v[1], v[2]];
        let pin_cols = |all: &[f64]| -> Vec<f64> {
            idx.iter()
                .flat_map(|&i| swap6(&all[6 * i..6 * i + 6]))
                .collect()
        };
        let mut ws = Workspace::new(&b.model);
        forward_kinematics(&b.model, &mut ws, &q).expect("fk");
        let p = frame_pose(&b.model, &ws, b.tip);
        let pose: Vec<f64> = (0..4)
            .flat_map(|r| {
                (0..4).map(move |c| match (r, c) {
                    (3, 3) => 1.0,
                    (3, _) => 0.0,
                    (_, 3) => p.pos[r],
                    _ => p.rot[(r, c)],
                })
            })
            .collect();
        let mut jac = Matrix6xX::zeros(n);
        frame_jacobian(&b.model, &ws, b.tip, None, Reference::Base, &mut jac);
        let mut tau = vec![0.0; n];
        gravity_torque(&b.model, &mut ws, &Vector3::from(DEFAULT_GRAVITY), &mut tau);
        joint_twists(&b.model, &mut ws, &qd);
        let twist = frame_twist(&b.model, &ws, b.tip, Reference::Base);
        let mut dj = vec![0.0; 6 * n];
        jacobian_derivative(&b.model, &ws, b.tip, None, Reference::Base, &qd, &mut dj);
        let ptau = parse_list(f[4]);
        let errs = [
            ("tip pose", max_abs_diff(&pose, &parse_list(f[2]))),
            (
                "Jacobian",
                max_abs_diff(jac.as_slice(), &pin_cols(&parse_list(f[3]))),
            ),
            (
                "gravity torque",
                max_abs_diff(&tau, &idx.iter().map(|&i| ptau[i]).collect::<Vec<_>>()),
            ),
            ("tip twist", max_abs_diff(&twist, &swap6(&parse_list(f[6])))),
            ("J̇", max_abs_diff(&dj, &pin_cols(&parse_list(f[7])))),
        ];
        for (what, e) in errs {
            // Also a NaN (which `e > 1e-9` would let through).
            if e.is_nan() || e > 1e-9 {
                eprintln!(
                    "{}: kinserve's {what} differs from Pinocchio's by {e:e}",
                    b.label
                );
                std::process::exit(3);
            }
        }
        let worst = errs.iter().map(|e| e.1).fold(0.0, f64::max);
        checked.push(format!("{} (max difference {worst:.1e})", b.label));
    }
    assert!(!checked.is_empty(), "{path}: no robot of this bench");
    eprintln!(
        "kinserve agrees with Pinocchio ({path}): {}",
        checked.join(", ")
    );
}

/// `dls` (damping > 0) or `pinv_svd` (damping = 0).
fn bench_velocity(c: &mut Criterion, robots: &[Bench], name: &str, damping: f64) {
    let mut g = c.benchmark_group(name);
    configure(&mut g);
    let opts = VelocityOptions {
        damping,
        ..VelocityOptions::default()
    };
    for b in robots {
        let mut ws = Workspace::new(&b.model);
        let mut jac = Matrix6xX::zeros(b.model.dof());
        let mut qdot = vec![0.0; b.model.dof()];
        let mut i = 0usize;
        g.bench_function(b.label, |bch| {
            bch.iter(|| {
                let k = i % NUM_CONFIGS;
                i = i.wrapping_add(1);
                let j = fk_jacobian_dmatrix(b, &mut ws, &mut jac, black_box(&b.qs[k]));
                let report = joint_velocity(
                    &j,
                    black_box(&b.twists[k]),
                    None,
                    &opts,
                    &Shaping::default(),
                    &mut qdot,
                )
                .expect("joint velocity");
                black_box((&qdot, report));
            })
        });
    }
    g.finish();
}

fn bench_singularity(c: &mut Criterion, robots: &[Bench]) {
    let mut g = c.benchmark_group("singularity");
    configure(&mut g);
    for b in robots {
        let mut ws = Workspace::new(&b.model);
        let mut jac = Matrix6xX::zeros(b.model.dof());
        let mut i = 0usize;
        g.bench_function(b.label, |bch| {
            bch.iter(|| {
                let q = &b.qs[i % NUM_CONFIGS];
                i = i.wrapping_add(1);
                let j = fk_jacobian_dmatrix(b, &mut ws, &mut jac, black_box(q));
                black_box(analyze(&j, DEFAULT_THRESHOLD).expect("analyze"))
            })
        });
    }
    g.finish();
}

/// Four seeded random m×n matrices, cycled through.
fn matrices(m: usize, n: usize) -> Vec<DMatrix<f64>> {
    let mut r = rng((m * 1000 + n) as u64);
    (0..4).map(|_| random_matrix(m, n, &mut r)).collect()
}

/// Large problems: flat sampling and fewer samples, so they fit the time budget.
fn configure_size(g: &mut BenchmarkGroup<'_, WallTime>, m: usize, n: usize) {
    if m * n >= 64 * 64 {
        g.sampling_mode(SamplingMode::Flat).sample_size(20);
    } else {
        g.sampling_mode(SamplingMode::Auto).sample_size(50);
    }
}

fn svd_jacobi(a: &DMatrix<f64>) -> f64 {
    let (u, s, v) = kinserve::algo::jacobi::svd(a).expect("jacobi");
    u[(0, 0)] + s[0] + v[(0, 0)]
}

fn svd_faer(a: &DMatrix<f64>) -> f64 {
    let s = kinserve::algo::linalg::svd_faer(a).expect("faer");
    s.u[(0, 0)] + s.s[0] + s.v[(0, 0)]
}

/// A group `name` timing `f` on the seeded matrices of each size.
fn bench_sizes<R>(
    c: &mut Criterion,
    name: &str,
    sizes: &[(usize, usize)],
    f: impl Fn(&DMatrix<f64>) -> R,
) {
    let mut g = c.benchmark_group(name);
    configure(&mut g);
    for &(m, n) in sizes {
        configure_size(&mut g, m, n);
        let mats = matrices(m, n);
        let mut i = 0usize;
        g.bench_function(format!("{m}x{n}"), |bch| {
            bch.iter(|| {
                let a = &mats[i % mats.len()];
                i = i.wrapping_add(1);
                black_box(f(black_box(a)))
            })
        });
    }
    g.finish();
}

fn bench_svd(c: &mut Criterion) {
    bench_sizes(c, "svd", &SVD_SIZES, |a| svd(a).expect("svd"));
    bench_sizes(c, "singular_values", &SINGULAR_VALUES_SIZES, |a| {
        singular_values(a).expect("singular values")
    });
    bench_sizes(c, "svd_jacobi", &BACKEND_SIZES, svd_jacobi);
    bench_sizes(c, "svd_faer", &BACKEND_SIZES, svd_faer);
    // `svd` consumes its matrix; the copy is part of the cost, as kinserve's `svd`
    // copies into faer's layout.
    bench_sizes(c, "svd_nalgebra", &NALGEBRA_SVD_SIZES, |a| {
        a.clone().svd(true, true)
    });
}

fn bench_batch_fk(c: &mut Criterion, robots: &[Bench]) {
    let b = robots
        .iter()
        .find(|b| b.label == "panda")
        .expect("panda is benchmarked");
    let engine = Engine::new(0).expect("CPU pool");
    let model = Arc::new(b.model.clone());
    let tip = b.model.frames[b.tip].name.clone();
    // The service's own path: a resolved plan (FK of the tip, optionally its 6×n
    // Jacobian), executed by the batch engine into a fresh output buffer.
    for (group, with_jacobian) in [("batch_fk", false), ("batch_fk_jacobian", true)] {
        let mut g = c.benchmark_group(group);
        configure(&mut g);
        for batch in BATCH_SIZES {
            let q: Vec<f64> = (0..batch)
                .flat_map(|k| b.qs[k % NUM_CONFIGS].iter().copied())
                .collect();
            let req = ComputeRequest {
                q: Some(Matrix::batch("q", q.clone(), batch).expect("q")),
                fk: Some(FkSpec {
                    frames: Some(vec![tip.clone()]),
                    ..Default::default()
                }),
                jacobian: with_jacobian.then(|| JacobianSpec {
                    frame: Some(tip.clone()),
                    ..Default::default()
                }),
                ..Default::default()
            };
            let plan = Plan::resolve(model.clone(), &req).expect("plan");
            g.throughput(Throughput::Elements(batch as u64));
            if batch >= 1024 {
                g.sampling_mode(SamplingMode::Flat).sample_size(30);
            } else {
                g.sampling_mode(SamplingMode::Auto).sample_size(50);
            }
            // Timed inside a pool job, where `Service::compute` executes a batch: the
            // hand-off from the async worker to the pool and back is service overhead,
            // measured with the transports by `benches/wire.sh`.
            g.bench_function(format!("panda/{batch}"), |bch| {
                bch.iter_custom(|iters| {
                    engine.install(|| {
                        let start = Instant::now();
                        for _ in 0..iters {
                            let out = plan
                                .execute(&engine, black_box(&q), Cancel::default())
                                .expect("batch");
                            black_box(out);
                        }
                        start.elapsed()
                    })
                })
            });
        }
        g.finish();
    }
}

fn main() {
    let robots = load_robots();
    if let Ok(path) = std::env::var("KINSERVE_PINOCCHIO_CHECK") {
        check_against_pinocchio(&path, &robots);
    }
    let mut c = Criterion::default().configure_from_args();
    bench_fk(&mut c, &robots);
    bench_fk_jacobian(&mut c, &robots);
    bench_gravity(&mut c, &robots);
    bench_frame_velocity(&mut c, &robots);
    bench_jacobian_derivative(&mut c, &robots);
    bench_velocity(&mut c, &robots, "dls", 0.05);
    bench_velocity(&mut c, &robots, "pinv_svd", 0.0);
    bench_singularity(&mut c, &robots);
    bench_svd(&mut c);
    bench_batch_fk(&mut c, &robots);
    c.final_summary();
}
