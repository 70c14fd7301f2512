//! Mathematical identities on every bundled robot at random configurations:
//! Jacobian = finite differences of FK, LOCAL = rotated WORLD, angular-velocity
//! composition, J J⁺ J = J, DLS → J⁺, nullspace moves nothing, virtual work,
//! gravity = gradient of the potential, batch = one-at-a-time (bit for bit).

use crate::common;

use common::{bundled_models, random_q, rng};
use kinserve::algo::jacobian::{Reference, frame_jacobian};
use kinserve::algo::singularity::analyze;
use kinserve::algo::statics::{gravity_torque, wrench_torque};
use kinserve::algo::velocity::{Shaping, VelocityOptions, joint_velocity};
use kinserve::algo::{forward_kinematics, frame_pose};
use kinserve::batch::{Cancel, Engine, Place};
use kinserve::math::{Pose, skew};
use kinserve::{RobotModel, Workspace};
use nalgebra::{DMatrix, Matrix3, Matrix6xX, Vector3};
use rand::Rng;

fn pose_at(model: &RobotModel, ws: &mut Workspace, q: &[f64], frame: usize) -> Pose {
    forward_kinematics(model, ws, q).expect("fk");
    frame_pose(model, ws, frame)
}

fn jac(
    model: &RobotModel,
    ws: &mut Workspace,
    q: &[f64],
    frame: usize,
    r: Reference,
) -> Matrix6xX<f64> {
    forward_kinematics(model, ws, q).expect("fk");
    let mut j = Matrix6xX::zeros(model.dof());
    frame_jacobian(model, ws, frame, None, r, &mut j);
    j
}

/// vee of a skew matrix.
fn vee(s: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(
        s[(2, 1)] - s[(1, 2)],
        s[(0, 2)] - s[(2, 0)],
        s[(1, 0)] - s[(0, 1)],
    ) * 0.5
}

/// Central differences with h = 1e-6 carry ~1e-10 of roundoff (ε/h) and ~h²/6 ≈ 2e-13
/// of truncation per unit curvature: the largest difference reached on the bundled
/// robots is 6.7e-10 (printed by the test); this bound leaves a factor ~3.
const FD_JACOBIAN_TOL: f64 = 2e-9;

/// The gravity torque against the potential's five-point differences (h = 1e-3),
/// relative to max(|τ|, 1): 8.5e-11 reached (roundoff ε|V|/h), a factor ~12 below.
const FD_GRAVITY_TOL: f64 = 1e-9;

#[test]
fn jacobian_equals_finite_differences_of_fk_on_every_robot() {
    let mut r = rng(11);
    let h = 1e-6;
    let mut worst: f64 = 0.0;
    for (name, model) in bundled_models() {
        let mut ws = Workspace::new(&model);
        for _ in 0..4 {
            let q = random_q(&model, &mut r);
            for frame in 0..model.frames.len() {
                let j = jac(&model, &mut ws, &q, frame, Reference::Base);
                let r0 = pose_at(&model, &mut ws, &q, frame).rot;
                for c in 0..model.dof() {
                    let mut qp = q.clone();
                    let mut qm = q.clone();
                    qp[c] += h;
                    qm[c] -= h;
                    let (pp, pm) = (
                        pose_at(&model, &mut ws, &qp, frame),
                        pose_at(&model, &mut ws, &qm, frame),
                    );
                    let v = (pp.pos - pm.pos) / (2.0 * h);
                    // dR/dq · Rᵀ = S(ω)  (the notes: Ṙ = S(ω) R)
                    let w = vee(&((pp.rot - pm.rot) / (2.0 * h) * r0.transpose()));
                    for i in 0..3 {
                        worst = worst
                            .max((j[(i, c)] - w[i]).abs())
                            .max((j[(3 + i, c)] - v[i]).abs());
                        assert!(
                            (j[(i, c)] - w[i]).abs() < FD_JACOBIAN_TOL,
                            "{name} frame {} col {c} w{i}: {} vs {}",
                            model.frames[frame].name,
                            j[(i, c)],
                            w[i]
                        );
                        assert!(
                            (j[(3 + i, c)] - v[i]).abs() < FD_JACOBIAN_TOL,
                            "{name} frame {} col {c} v{i}: {} vs {}",
                            model.frames[frame].name,
                            j[(3 + i, c)],
                            v[i]
                        );
                    }
                }
            }
        }
    }
    println!("Jacobian vs central differences (h = {h}): largest difference {worst:.1e}");
}

#[test]
fn local_jacobian_is_rotated_base_jacobian_and_point_offset_adds_lever_arm() {
    let mut r = rng(12);
    for (name, model) in bundled_models() {
        let mut ws = Workspace::new(&model);
        let q = random_q(&model, &mut r);
        forward_kinematics(&model, &mut ws, &q).expect("fk");
        for frame in 0..model.frames.len() {
            let mut jb = Matrix6xX::zeros(model.dof());
            let mut jf = Matrix6xX::zeros(model.dof());
            let pose = frame_jacobian(&model, &ws, frame, None, Reference::Base, &mut jb);
            frame_jacobian(&model, &ws, frame, None, Reference::Frame, &mut jf);
            let rt = pose.rot.transpose();
            for c in 0..model.dof() {
                let w = rt * Vector3::new(jb[(0, c)], jb[(1, c)], jb[(2, c)]);
                let v = rt * Vector3::new(jb[(3, c)], jb[(4, c)], jb[(5, c)]);
                for i in 0..3 {
                    assert!((jf[(i, c)] - w[i]).abs() < 1e-12, "{name}");
                    assert!((jf[(3 + i, c)] - v[i]).abs() < 1e-12, "{name}");
                }
            }
            // A point offset o (in frame axes): v_point = v + ω × (R o).
            let o = Vector3::new(0.1, -0.2, 0.05);
            let mut jp = Matrix6xX::zeros(model.dof());
            frame_jacobian(&model, &ws, frame, Some(&o), Reference::Base, &mut jp);
            let ro = pose.rot * o;
            for c in 0..model.dof() {
                let w = Vector3::new(jb[(0, c)], jb[(1, c)], jb[(2, c)]);
                let v = Vector3::new(jb[(3, c)], jb[(4, c)], jb[(5, c)]) + w.cross(&ro);
                for i in 0..3 {
                    assert!((jp[(i, c)] - w[i]).abs() < 1e-12, "{name}");
                    assert!((jp[(3 + i, c)] - v[i]).abs() < 1e-12, "{name}");
                }
            }
        }
    }
}

#[test]
fn angular_velocity_composes_along_the_tree() {
    // ω₀₂ = ω₀₁ + R₀₁ ω₁₂ for every tip 2 and a frame 1 on a strict ancestor of it
    // (a moving joint between them, so ω₁₂ ≠ 0), where ω₁₂ (in frame 1) comes from
    // finite differences of R₁₂ = R₀₁ᵀ R₀₂.
    let mut r = rng(13);
    let h = 1e-6;
    let mut pairs = 0;
    let mut worst: f64 = 0.0;
    for (name, model) in bundled_models() {
        let mut ws = Workspace::new(&model);
        let q = random_q(&model, &mut r);
        let qdot: Vec<f64> = (0..model.dof())
            .map(|_| r.random_range(-1.0..1.0))
            .collect();
        let qd = nalgebra::DVector::from_vec(qdot.clone());
        for &f2 in &model.tips {
            // Frames on the joints that move f2, other than f2's own joint: pick
            // the one halfway along the chain.
            let own = model.frames[f2].parent;
            let ancestors: Vec<usize> = model.support(f2).filter(|&j| Some(j) != own).collect();
            let candidates: Vec<usize> = (0..model.frames.len())
                .filter(|&f| {
                    model.frames[f]
                        .parent
                        .is_some_and(|p| ancestors.contains(&p))
                })
                .collect();
            let Some(&f1) = candidates.get(candidates.len() / 2) else {
                continue; // a tip one joint from the base
            };
            assert_ne!(f1, f2);
            let w02 = jac(&model, &mut ws, &q, f2, Reference::Base).fixed_rows::<3>(0) * &qd;
            let w01 = jac(&model, &mut ws, &q, f1, Reference::Base).fixed_rows::<3>(0) * &qd;
            let mut step = |s: f64| -> Matrix3<f64> {
                let qs: Vec<f64> = q.iter().zip(&qdot).map(|(a, b)| a + s * b).collect();
                let p1 = pose_at(&model, &mut ws, &qs, f1);
                let p2 = pose_at(&model, &mut ws, &qs, f2);
                p1.rot.transpose() * p2.rot
            };
            let r12 = step(0.0);
            let (rp, rm) = (step(h), step(-h));
            let w12 = vee(&((rp - rm) / (2.0 * h) * r12.transpose()));
            let r01 = pose_at(&model, &mut ws, &q, f1).rot;
            let rhs = w01 + r01 * w12;
            let (f1n, f2n) = (&model.frames[f1].name, &model.frames[f2].name);
            let between: Vec<usize> = model
                .support(f2)
                .filter(|j| !model.support(f1).any(|k| k == *j))
                .collect();
            assert!(
                !between.is_empty(),
                "{name} {f1n} → {f2n}: not a strict ancestor"
            );
            if between
                .iter()
                .any(|&j| model.joints[j].jtype.is_rotational())
            {
                assert!(
                    w12.norm() > 1e-6,
                    "{name} {f1n} → {f2n}: the frames turn together (ω₁₂ = {w12})"
                );
            }
            worst = worst.max((w02 - rhs).amax());
            assert!(
                (w02 - rhs).amax() < 1e-8,
                "{name} {f1n} → {f2n}: {w02} vs {rhs}"
            );
            // and the notes' property R S(a) Rᵀ = S(Ra) on the frame's rotation
            assert!((r01 * skew(&w12) * r01.transpose() - skew(&(r01 * w12))).amax() < 1e-12);
            pairs += 1;
        }
    }
    println!("ω composition: {pairs} ancestor/tip pairs, largest difference {worst:.1e}");
    assert!(pairs >= 12, "only {pairs} ancestor/tip pairs");
}

#[test]
fn pseudo_inverse_identities_on_every_robot() {
    let mut r = rng(14);
    // Configurations of robots with more joints than task rows (n > 6), where the
    // nullspace term is clearly not zero.
    let mut redundant = 0;
    for (name, model) in bundled_models() {
        let mut ws = Workspace::new(&model);
        let n = model.dof();
        for _ in 0..3 {
            let q = random_q(&model, &mut r);
            let frame = model.tips[0];
            let j6 = jac(&model, &mut ws, &q, frame, Reference::Base);
            let j = DMatrix::from_fn(6, n, |a, b| j6[(a, b)]);
            let opts = VelocityOptions::default();
            // J⁺ column by column: J⁺ e_i.
            let mut pinv = DMatrix::zeros(n, 6);
            let mut qd = vec![0.0; n];
            for i in 0..6 {
                let mut e = [0.0; 6];
                e[i] = 1.0;
                joint_velocity(&j, &e, None, &opts, &Shaping::default(), &mut qd).expect("pinv");
                pinv.column_mut(i).copy_from_slice(&qd);
            }
            let scale = j.amax().max(1.0);
            assert!(
                (&j * &pinv * &j - &j).amax() < 1e-9 * scale,
                "{name}: J J⁺ J = J"
            );
            assert!(
                (&pinv * &j * &pinv - &pinv).amax() < 1e-8 * pinv.amax().max(1.0),
                "{name}: J⁺ J J⁺ = J⁺"
            );
            let xi: Vec<f64> = (0..6).map(|_| r.random_range(-1.0..1.0)).collect();
            let mut exact = vec![0.0; n];
            let rep = joint_velocity(&j, &xi, None, &opts, &Shaping::default(), &mut exact)
                .expect("solve");
            // DLS tends to J⁺ as λ → 0 (full-rank case).
            if rep.rank == n.min(6) && rep.sigma_min > 1e-3 {
                let mut damped = vec![0.0; n];
                let o = VelocityOptions {
                    damping: 1e-7,
                    ..opts
                };
                let drep = joint_velocity(&j, &xi, None, &o, &Shaping::default(), &mut damped)
                    .expect("dls");
                assert_eq!(drep.damping, 1e-7);
                let diff = exact
                    .iter()
                    .zip(&damped)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                assert!(diff < 1e-6, "{name}: DLS(1e-7) vs J⁺ differ by {diff}");
            }
            // The nullspace term is (I − J⁺J) q̇₀, the projector computed here
            // independently (nalgebra's own SVD pseudo-inverse, at the same rank
            // tolerance), and it moves nothing: J (I − J⁺J) q̇₀ = 0.
            let q0: Vec<f64> = (0..n).map(|_| r.random_range(-1.0..1.0)).collect();
            let q0v = nalgebra::DVector::from_vec(q0.clone());
            let mut with_ns = vec![0.0; n];
            let rep2 = joint_velocity(&j, &xi, Some(&q0), &opts, &Shaping::default(), &mut with_ns)
                .expect("ns");
            let delta =
                nalgebra::DVector::from_iterator(n, with_ns.iter().zip(&exact).map(|(a, b)| a - b));
            let sigma1 = j.singular_values().max();
            let pinv_ref = j
                .clone()
                .pseudo_inverse(opts.rank_tolerance * sigma1)
                .expect("pinv");
            let expected = (DMatrix::identity(n, n) - &pinv_ref * &j) * &q0v;
            let err = (&delta - &expected).amax();
            assert!(
                err < 1e-10 * pinv_ref.amax().max(1.0) * scale,
                "{name}: nullspace term {delta} vs (I − J⁺J) q̇₀ = {expected} (off by {err})"
            );
            assert!(
                (&j * &delta).amax() < 1e-9 * scale,
                "{name}: nullspace term moved the frame"
            );
            if n > 6 {
                assert!(
                    expected.norm() > 1e-2 * q0v.norm(),
                    "{name}: a redundant robot's projector is not ~0 ({})",
                    expected.norm()
                );
                redundant += 1;
            }
            // The damped path: q̇ = q̇₀ + J_λ⁺(ξ − J q̇₀), so the term is (I − J_λ⁺J) q̇₀
            // with J_λ⁺ = Jᵀ(JJᵀ + λ²I)⁻¹, here by the other side's identity
            // (JᵀJ + λ²I)⁻¹Jᵀ.
            let lambda = 0.05;
            let dopts = VelocityOptions {
                damping: lambda,
                ..opts
            };
            let (mut d0, mut d1) = (vec![0.0; n], vec![0.0; n]);
            joint_velocity(&j, &xi, None, &dopts, &Shaping::default(), &mut d0).expect("dls");
            joint_velocity(&j, &xi, Some(&q0), &dopts, &Shaping::default(), &mut d1)
                .expect("dls ns");
            let ddelta =
                nalgebra::DVector::from_iterator(n, d1.iter().zip(&d0).map(|(a, b)| a - b));
            let jtj = j.transpose() * &j + DMatrix::identity(n, n) * (lambda * lambda);
            let jl = jtj.cholesky().expect("SPD").solve(&j.transpose());
            let dexpected = (DMatrix::identity(n, n) - &jl * &j) * &q0v;
            let derr = (&ddelta - &dexpected).amax();
            assert!(
                derr < 1e-10 * jl.amax().max(1.0) * scale,
                "{name}: damped nullspace term {ddelta} vs (I − J_λ⁺J) q̇₀ = {dexpected} (off by {derr})"
            );
            if n > 6 {
                assert!(
                    dexpected.norm() > 1e-2 * q0v.norm(),
                    "{name}: a redundant robot's damped projector is not ~0 ({})",
                    dexpected.norm()
                );
            }
            assert!((rep2.residual - rep.residual).abs() < 1e-9 * scale);
            // Residual is ‖J q̇ − ξ‖.
            let res = (&j * nalgebra::DVector::from_vec(exact.clone())
                - nalgebra::DVector::from_vec(xi.clone()))
            .norm();
            assert!((res - rep.residual).abs() < 1e-12 * scale.max(res));
        }
    }
    assert!(
        redundant >= 9,
        "redundant robots tested: {redundant} configurations"
    );
}

#[test]
fn virtual_work_twist_dot_wrench_equals_qdot_dot_tau() {
    let mut r = rng(15);
    for (name, model) in bundled_models() {
        let mut ws = Workspace::new(&model);
        let q = random_q(&model, &mut r);
        for reference in [Reference::Base, Reference::Frame] {
            let j = jac(&model, &mut ws, &q, model.tips[0], reference);
            let qdot: Vec<f64> = (0..model.dof())
                .map(|_| r.random_range(-1.0..1.0))
                .collect();
            let mut w = [0.0; 6];
            w.iter_mut().for_each(|x| *x = r.random_range(-5.0..5.0));
            let xi = &j * nalgebra::DVector::from_vec(qdot.clone());
            let mut tau = vec![0.0; model.dof()];
            wrench_torque(&j, &w, &mut tau);
            let lhs: f64 = xi.iter().zip(&w).map(|(a, b)| a * b).sum();
            let rhs: f64 = qdot.iter().zip(&tau).map(|(a, b)| a * b).sum();
            assert!(
                (lhs - rhs).abs() < 1e-10 * lhs.abs().max(1.0),
                "{name}: {lhs} vs {rhs}"
            );
        }
    }
}

/// Potential energy V = −Σ m g·c, from each moving joint's attached mass.
fn potential(model: &RobotModel, ws: &mut Workspace, q: &[f64], g: &Vector3<f64>) -> f64 {
    forward_kinematics(model, ws, q).expect("fk");
    model
        .joints
        .iter()
        .enumerate()
        .map(|(k, j)| {
            let p = ws.base_from_joint[k].to_pose();
            -g.dot(&(p.rot * j.first_moment + p.pos * j.mass))
        })
        .sum()
}

#[test]
fn gravity_torque_is_the_gradient_of_the_potential() {
    let mut r = rng(16);
    let h = 1e-3;
    let mut worst: f64 = 0.0;
    for (name, model) in bundled_models() {
        let mut ws = Workspace::new(&model);
        for g in [Vector3::new(0.0, 0.0, -9.81), Vector3::new(1.0, -2.0, 3.0)] {
            let q = random_q(&model, &mut r);
            let mut tau = vec![0.0; model.dof()];
            forward_kinematics(&model, &mut ws, &q).expect("fk");
            gravity_torque(&model, &mut ws, &g, &mut tau);
            for c in 0..model.dof() {
                let mut at = |d: f64| {
                    let mut qd = q.clone();
                    qd[c] += d;
                    potential(&model, &mut ws, &qd, &g)
                };
                // Five-point stencil: truncation ~h⁴, roundoff ~ε|V|/h.
                let fd = (at(-2.0 * h) - 8.0 * at(-h) + 8.0 * at(h) - at(2.0 * h)) / (12.0 * h);
                worst = worst.max((tau[c] - fd).abs() / fd.abs().max(1.0));
                assert!(
                    (tau[c] - fd).abs() < FD_GRAVITY_TOL * fd.abs().max(1.0),
                    "{name} joint {c}: {} vs {fd}",
                    tau[c]
                );
            }
            // τ_g = −Σ J_{v,c}ᵀ m g using per-joint centre-of-mass Jacobians (independent path).
            let mut slow = vec![0.0; model.dof()];
            forward_kinematics(&model, &mut ws, &q).expect("fk");
            for (k, j) in model.joints.iter().enumerate() {
                if j.mass == 0.0 {
                    continue;
                }
                let pk = ws.base_from_joint[k].to_pose();
                let c = pk.rot * (j.first_moment / j.mass) + pk.pos;
                let mut col = k;
                loop {
                    let jj = &model.joints[col];
                    let pj = ws.base_from_joint[col].to_pose();
                    let z: Vector3<f64> = pj.rot.column(2).into_owned();
                    let jv = if jj.jtype.is_rotational() {
                        z.cross(&(c - pj.pos))
                    } else {
                        z
                    };
                    slow[jj.q_index] -= jj.multiplier * jv.dot(&(g * j.mass));
                    match jj.parent {
                        Some(p) => col = p,
                        None => break,
                    }
                }
            }
            for c in 0..model.dof() {
                assert!(
                    (tau[c] - slow[c]).abs() < 1e-10 * slow[c].abs().max(1.0),
                    "{name}"
                );
            }
        }
    }
    println!("gravity torque vs ∇V (h = {h}): largest relative difference {worst:.1e}");
}

#[test]
fn batched_results_are_bit_identical_to_one_at_a_time() {
    let engine = Engine::new(2).expect("engine");
    let mut r = rng(17);
    for (name, model) in bundled_models() {
        let n = model.dof();
        let b = 300; // several chunks, so the parallel path runs
        let qs: Vec<f64> = (0..b).flat_map(|_| random_q(&model, &mut r)).collect();
        let frame = model.tips[0];
        let stride = 16 + 6 * n + n;
        let g = Vector3::new(0.0, 0.0, -9.81);
        let compute = |ws: &mut Workspace, q: &[f64], out: &mut [f64]| -> kinserve::Result<()> {
            forward_kinematics(&model, ws, q)?;
            frame_pose(&model, ws, frame).write_row_major(&mut out[..16]);
            let mut j = std::mem::take(&mut ws.jacobian);
            frame_jacobian(&model, ws, frame, None, Reference::Base, &mut j);
            out[16..16 + 6 * n].copy_from_slice(j.as_slice());
            ws.jacobian = j;
            gravity_torque(&model, ws, &g, &mut out[16 + 6 * n..]);
            Ok(())
        };
        let mut batched = vec![0.0; b * stride];
        engine
            .run_groups(
                &model,
                &qs,
                &mut batched,
                stride,
                1,
                Place::Pool,
                Cancel::default(),
                |ws, _, q, o| compute(ws, q, o),
            )
            .expect("batch");
        let mut ws = Workspace::new(&model);
        let mut one = vec![0.0; stride];
        for i in 0..b {
            compute(&mut ws, &qs[i * n..(i + 1) * n], &mut one).expect("one");
            let got = &batched[i * stride..(i + 1) * stride];
            assert!(
                got.iter()
                    .zip(&one)
                    .all(|(a, b)| a.to_bits() == b.to_bits()),
                "{name} config {i}"
            );
        }
    }
}

#[test]
fn batch_stops_at_its_deadline() {
    let engine = Engine::new(2).expect("engine");
    let model = common::bundled("long_chain_32.urdf");
    let n = model.dof();
    let qs = vec![0.1; n * 5000];
    let mut out = vec![0.0; 5000 * 16];
    let cancel = Cancel {
        deadline: Some(std::time::Instant::now()),
        flag: None,
    };
    let err = engine
        .run_groups(
            &model,
            &qs,
            &mut out,
            16,
            1,
            Place::Pool,
            cancel,
            |ws, _, q, o| {
                forward_kinematics(&model, ws, q)?;
                frame_pose(&model, ws, model.tips[0]).write_row_major(o);
                Ok(())
            },
        )
        .expect_err("deadline in the past must stop the batch");
    assert!(
        matches!(err, kinserve::Error::DeadlineExceeded { total: 5000, .. }),
        "{err}"
    );
}

#[test]
fn singularity_report_is_consistent() {
    let mut r = rng(18);
    let mut worst_manip: f64 = 0.0;
    for (name, model) in bundled_models() {
        let mut ws = Workspace::new(&model);
        let q = random_q(&model, &mut r);
        let j6 = jac(&model, &mut ws, &q, model.tips[0], Reference::Base);
        let n = model.dof();
        let j = DMatrix::from_fn(6, n, |a, b| j6[(a, b)]);
        let rep = analyze(&j, 1e-3).expect("analyze");
        let k = 6.min(n);
        assert_eq!(rep.singular_values.len(), k);
        // Manipulability against a determinant computed without any SVD, for the
        // full Jacobian and a reduced one (the linear rows: 3 × n), every shape:
        // √det(JJᵀ) when J is wide or square, √det(JᵀJ) when it is tall.
        let linear = j.rows(3, 3).into_owned();
        for (rows, jm) in [("all", &j), ("linear", &linear)] {
            let rep = analyze(jm, 1e-3).expect("analyze");
            let (m, _) = jm.shape();
            let gram = if m <= n {
                jm * jm.transpose()
            } else {
                jm.transpose() * jm
            };
            let det = gram.determinant().max(0.0).sqrt();
            let err = (rep.manipulability - det).abs();
            // The determinant's own roundoff grows with cond(JJᵀ) = cond(J)², the
            // condition number taken from nalgebra's SVD, not ours.
            let sv = jm.singular_values();
            let (s1, sk) = (sv.max(), sv.min());
            let what = format!(
                "{name} ({rows} rows, {m}×{n}): manipulability {} vs √det = {det}, σ₁ {s1:.2e} σ_k {sk:.2e}",
                rep.manipulability
            );
            if sk > 1e-6 * s1 {
                let tol = 1e-12 + 8.0 * f64::EPSILON * (s1 / sk).powi(2);
                worst_manip = worst_manip.max(err / det);
                assert!(err <= tol * det, "{what}");
            } else {
                // Rank-deficient: the product is 0 (or roundoff), √det only √ε-small.
                assert!(
                    rep.manipulability <= 1e-12 * s1.powi(sv.len() as i32),
                    "{what}"
                );
                assert!(det <= 1e-6 * s1.powi(sv.len() as i32), "{what}");
            }
        }
        assert_eq!(rep.null_motion.len(), n);
        assert_eq!(rep.lost_direction.len(), 6);
        let nm = nalgebra::DVector::from_vec(rep.null_motion.clone());
        assert!((nm.norm() - 1.0).abs() < 1e-12);
        let moved = (&j * &nm).norm();
        let smin = *rep.singular_values.last().expect("k>0");
        if n > 6 {
            assert!(
                moved < 1e-10,
                "{name}: null motion moves the frame by {moved}"
            );
        } else {
            assert!((moved - smin).abs() < 1e-9, "{name}: ‖J v‖ = σ_min");
        }
        let u = nalgebra::DVector::from_vec(rep.lost_direction.clone());
        assert!(
            ((j.transpose() * &u).norm() - smin).abs() < 1e-9,
            "{name}: ‖Jᵀu‖ = σ_min"
        );
    }
    println!("manipulability vs √det: largest relative difference {worst_manip:.1e}");
}
