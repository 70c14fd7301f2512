//! Joint velocities from a twist: q̇ = J⁺ξ (+ nullspace term), or damped least squares
//! (fixed λ, or λ grown as σ_min falls), optionally weighted in joint and task space
//! and scaled into velocity limits.

use nalgebra::{DMatrix, DVector};

use super::linalg;
use crate::error::{Error, Result};

/// Default relative rank tolerance: singular values below `1e-6 · σ₁` are treated
/// as zero by the undamped pseudo-inverse.
pub(crate) const DEFAULT_RANK_TOLERANCE: f64 = 1e-6;

/// Adaptive damping: λ = λ_max·√(1 − (σ_min/ε)²) while σ_min < ε, else 0 — zero
/// away from a singularity, growing smoothly to λ_max at it (Nakamura–Hanafusa's
/// singularity-robust inverse with Chiaverini's σ_min rule; KDL's `lambda_scaled`), so
/// q̇ stays bounded through a singularity without tuning λ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptiveDamping {
    /// ε > 0: the σ_min below which damping starts.
    pub threshold: f64,
    /// λ_max > 0: the damping at σ_min = 0.
    pub max: f64,
}

impl AdaptiveDamping {
    /// λ for a smallest singular value `sigma_min`.
    pub fn lambda(&self, sigma_min: f64) -> f64 {
        if sigma_min >= self.threshold {
            0.0
        } else {
            let r = sigma_min / self.threshold;
            self.max * (1.0 - r * r).sqrt()
        }
    }
}

/// Options of [`joint_velocity`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VelocityOptions {
    /// Damping λ ≥ 0; 0 means the SVD pseudo-inverse.
    pub damping: f64,
    /// Relative rank tolerance (singular values `< tol · σ₁` count as zero).
    pub rank_tolerance: f64,
    /// λ from σ_min instead of `damping` (which is then 0).
    pub adaptive: Option<AdaptiveDamping>,
}

impl Default for VelocityOptions {
    fn default() -> Self {
        Self {
            damping: 0.0,
            rank_tolerance: DEFAULT_RANK_TOLERANCE,
            adaptive: None,
        }
    }
}

/// How the solution is shaped beyond the plain (damped) least squares.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Shaping<'a> {
    /// w_q (n, > 0): minimise Σ w_q,i q̇_i² — a joint with a larger weight moves less.
    pub joint_weights: Option<&'a [f64]>,
    /// w_x (m, > 0): minimise Σ w_x,r (J q̇ − ξ)_r² — matters when the task cannot be
    /// met exactly (rank loss, damping).
    pub task_weights: Option<&'a [f64]>,
    /// |q̇_i| ≤ limit_i (n, > 0): the whole q̇ is scaled by one factor (its direction
    /// kept) when a joint would exceed its limit.
    pub velocity_limits: Option<&'a [f64]>,
}

/// What [`joint_velocity`] did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VelocityReport {
    /// Numerical rank of J at the tolerance.
    pub rank: usize,
    /// Smallest of the min(m, n) singular values.
    pub sigma_min: f64,
    /// The damping λ applied (0 for the pseudo-inverse).
    pub damping: f64,
    /// ‖J q̇ − ξ‖₂ of the q̇ returned (after any velocity-limit scaling; unweighted).
    pub residual: f64,
    /// The factor q̇ was scaled by to meet the velocity limits (1 when none bound it).
    pub scale: f64,
    /// The joint whose limit set `scale`, when it is < 1.
    pub limiting_joint: Option<usize>,
}

/// Solves for joint velocities.
///
/// * `j` — the (possibly reduced or stacked) m×n Jacobian.
/// * `twist` — ξ, m values, rows as in `j`.
/// * `nullspace` — optional q̇₀ (n values): the result is
///   `q̇ = J⁺ξ + (I − J⁺J) q̇₀`, computed as `q̇₀ + J⁺(ξ − J q̇₀)`.
/// * `qdot` — output, n values.
///
/// With `damping = λ > 0`: `q̇ = q̇₀ + Jᵀ(JJᵀ + λ²I)⁻¹(ξ − J q̇₀)` by Cholesky; with
/// `adaptive`, λ from σ_min ([`AdaptiveDamping::lambda`]) and the damped solution
/// `Σ σᵢ/(σᵢ² + λ²) vᵢ uᵢᵀ(ξ − J q̇₀)` from the same SVD (the pseudo-inverse's rank
/// cut when λ = 0).
///
/// With weights ([`Shaping`]): the same on J' = W_x^½ J W_q^−½ and W_x^½(ξ − J q̇₀),
/// the step mapped back by W_q^−½ (rank and σ_min are then those of J'). Velocity limits
/// scale the final q̇ (nullspace term included).
pub fn joint_velocity(
    j: &DMatrix<f64>,
    twist: &[f64],
    nullspace: Option<&[f64]>,
    opts: &VelocityOptions,
    shaping: &Shaping<'_>,
    qdot: &mut [f64],
) -> Result<VelocityReport> {
    let (m, n) = j.shape();
    if twist.len() != m {
        return Err(Error::SizeMismatch {
            field: "twist".into(),
            expected: m,
            got: twist.len(),
        });
    }
    if qdot.len() != n {
        return Err(Error::SizeMismatch {
            field: "qdot".into(),
            expected: n,
            got: qdot.len(),
        });
    }
    if !(opts.damping.is_finite() && opts.damping >= 0.0) {
        return Err(Error::invalid(
            "damping",
            format!("{} must be finite and >= 0", opts.damping),
        ));
    }
    if !(opts.rank_tolerance.is_finite() && opts.rank_tolerance >= 0.0) {
        return Err(Error::invalid(
            "rank_tolerance",
            format!("{} must be finite and >= 0", opts.rank_tolerance),
        ));
    }
    let xi = DVector::from_column_slice(twist);
    let q0 = match nullspace {
        Some(v) if v.len() != n => {
            return Err(Error::SizeMismatch {
                field: "nullspace".into(),
                expected: n,
                got: v.len(),
            });
        }
        Some(v) => DVector::from_column_slice(v),
        None => DVector::zeros(n),
    };
    let mut rhs = if nullspace.is_some() {
        &xi - j * &q0
    } else {
        xi.clone()
    };
    // The weighted problem: J' = W_x^½ J W_q^−½, rhs' = W_x^½ rhs (J itself without
    // weights: no copy, the same bits as before weights existed).
    let joint_scale: Option<Vec<f64>> = shaping
        .joint_weights
        .map(|w| w.iter().map(|x| 1.0 / x.sqrt()).collect());
    let task_scale: Option<Vec<f64>> = shaping
        .task_weights
        .map(|w| w.iter().map(|x| x.sqrt()).collect());
    let weighted;
    let jw = if joint_scale.is_some() || task_scale.is_some() {
        let mut a = j.clone();
        if let Some(cs) = &joint_scale {
            for (c, &f) in cs.iter().enumerate() {
                a.column_mut(c).iter_mut().for_each(|x| *x *= f);
            }
        }
        if let Some(rs) = &task_scale {
            for (r, &f) in rs.iter().enumerate() {
                a.row_mut(r).iter_mut().for_each(|x| *x *= f);
                rhs[r] *= f;
            }
        }
        weighted = a;
        &weighted
    } else {
        j
    };
    let (x, s, lambda) = if let Some(ad) = opts.adaptive {
        linalg::svd_with(jw, |s, u, v| {
            let sigma_min = s.last().copied().unwrap_or(0.0);
            let lambda = ad.lambda(sigma_min);
            let l2 = lambda * lambda;
            let tol = opts.rank_tolerance * s.first().copied().unwrap_or(0.0);
            let mut x = DVector::zeros(n);
            for (i, &si) in s.iter().enumerate() {
                let keep = if lambda > 0.0 {
                    si > 0.0
                } else {
                    si > tol && si > 0.0
                };
                if keep {
                    let utb = u
                        .col(i)
                        .iter()
                        .zip(rhs.iter())
                        .map(|(a, b)| a * b)
                        .sum::<f64>();
                    let c = si / (si * si + l2) * utb;
                    x.iter_mut()
                        .zip(v.col(i))
                        .for_each(|(xj, vj)| *xj += c * vj);
                }
            }
            (x, s.to_vec(), lambda)
        })?
    } else if opts.damping > 0.0 {
        let x = linalg::damped_least_squares(jw, rhs.as_slice(), opts.damping)?;
        (
            DVector::from_vec(x),
            linalg::singular_values(jw)?,
            opts.damping,
        )
    } else {
        linalg::svd_with(jw, |s, u, v| {
            let s1 = s.first().copied().unwrap_or(0.0);
            let tol = opts.rank_tolerance * s1;
            let mut x = DVector::zeros(n);
            for (i, &si) in s.iter().enumerate() {
                if si > tol && si > 0.0 {
                    let c = u
                        .col(i)
                        .iter()
                        .zip(rhs.iter())
                        .map(|(a, b)| a * b)
                        .sum::<f64>()
                        / si;
                    x.iter_mut()
                        .zip(v.col(i))
                        .for_each(|(xj, vj)| *xj += c * vj);
                }
            }
            (x, s.to_vec(), 0.0)
        })?
    };
    let mut x = x;
    if let Some(cs) = &joint_scale {
        x.iter_mut().zip(cs).for_each(|(xi, f)| *xi *= f);
    }
    let s1 = s.first().copied().unwrap_or(0.0);
    let rank = s
        .iter()
        .filter(|&&si| si > opts.rank_tolerance * s1 && si > 0.0)
        .count();
    let mut q = x + q0;
    let (scale, limiting_joint) = match shaping.velocity_limits {
        None => (1.0, None),
        Some(limits) => velocity_scale(q.as_slice(), limits),
    };
    if scale < 1.0 {
        q *= scale;
    }
    let residual = (j * &q - xi).norm();
    qdot.copy_from_slice(q.as_slice());
    Ok(VelocityReport {
        rank,
        sigma_min: s.last().copied().unwrap_or(0.0),
        damping: lambda,
        residual,
        scale,
        limiting_joint,
    })
}

/// The largest factor ≤ 1 that keeps every |q̇_i| within `limits[i]`, and the joint
/// that sets it (None when q̇ is within every limit).
pub fn velocity_scale(qdot: &[f64], limits: &[f64]) -> (f64, Option<usize>) {
    let mut best = (1.0, None);
    for (i, (&v, &l)) in qdot.iter().zip(limits).enumerate() {
        if v.abs() > l {
            let f = l / v.abs();
            if f < best.0 {
                best = (f, Some(i));
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;

    /// A deterministic m×n matrix of full rank (entries from a linear congruential
    /// generator in [−1, 1); a sine of r and c would have rank 2).
    fn mat(m: usize, n: usize, seed: u64) -> DMatrix<f64> {
        let mut x = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
        DMatrix::from_fn(m, n, |_, _| {
            x = x
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (x >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        })
    }

    fn solve(
        j: &DMatrix<f64>,
        xi: &[f64],
        opts: &VelocityOptions,
        shaping: &Shaping<'_>,
    ) -> (Vec<f64>, VelocityReport) {
        let mut q = vec![0.0; j.ncols()];
        let r = joint_velocity(j, xi, None, opts, shaping, &mut q).expect("solve");
        (q, r)
    }

    fn close(a: &[f64], b: &[f64], tol: f64, what: &str) {
        for (i, (x, y)) in a.iter().zip(b).enumerate() {
            assert!(
                (x - y).abs() <= tol * (1.0 + y.abs()),
                "{what}[{i}]: {x} vs {y}"
            );
        }
    }

    /// Joint weights give the weighted minimum-norm solution W⁻¹Jᵀ(JW⁻¹Jᵀ)⁻¹ξ of a
    /// wide full-rank J (which meets the task exactly); task weights the weighted least
    /// squares (JᵀW_xJ)⁻¹JᵀW_xξ of a tall one; both with a nullspace term, damping
    /// and the adaptive rule too (as the formulas with λ).
    #[test]
    fn weights_give_the_weighted_least_squares_solutions() {
        let j = mat(4, 7, 1);
        let xi = [0.3, -0.2, 0.5, 0.1];
        let wq = [1.0, 4.0, 0.5, 2.0, 9.0, 1.0, 0.25];
        let winv = DMatrix::from_diagonal(&DVector::from_iterator(7, wq.iter().map(|w| 1.0 / w)));
        let xv = DVector::from_column_slice(&xi);
        for lambda in [0.0, 0.05] {
            let opts = VelocityOptions {
                damping: lambda,
                ..Default::default()
            };
            let shaping = Shaping {
                joint_weights: Some(&wq),
                ..Default::default()
            };
            let (q, r) = solve(&j, &xi, &opts, &shaping);
            let g = &j * &winv * j.transpose() + DMatrix::identity(4, 4) * (lambda * lambda);
            let want = &winv * j.transpose() * g.try_inverse().expect("invertible") * &xv;
            close(&q, want.as_slice(), 1e-12, "weighted min-norm");
            assert_eq!(r.damping, lambda);
            if lambda == 0.0 {
                assert!(r.residual < 1e-12, "exact task: {}", r.residual);
            }
        }
        let j = mat(6, 3, 2);
        let xi = [0.3, -0.2, 0.5, 0.1, 0.0, 0.4];
        let wx = [1.0, 10.0, 0.1, 1.0, 5.0, 2.0];
        let wm = DMatrix::from_diagonal(&DVector::from_column_slice(&wx));
        let (q, _) = solve(
            &j,
            &xi,
            &VelocityOptions::default(),
            &Shaping {
                task_weights: Some(&wx),
                ..Default::default()
            },
        );
        let want = (j.transpose() * &wm * &j)
            .try_inverse()
            .expect("invertible")
            * j.transpose()
            * &wm
            * DVector::from_column_slice(&xi);
        close(&q, want.as_slice(), 1e-12, "weighted least squares");
        // Unit weights change nothing.
        let (plain, _) = solve(&j, &xi, &VelocityOptions::default(), &Shaping::default());
        let ones = [1.0; 6];
        let (unit, _) = solve(
            &j,
            &xi,
            &VelocityOptions::default(),
            &Shaping {
                task_weights: Some(&ones),
                ..Default::default()
            },
        );
        close(&unit, &plain, 1e-14, "unit weights");
    }

    /// Adaptive damping: none while σ_min ≥ ε (the pseudo-inverse's q̇), λ_max·√(1 −
    /// (σ_min/ε)²) below, continuous at ε, and |q̇| bounded by |ξ|/(2λ) at a singularity
    /// where the pseudo-inverse (rank tolerance 0) blows up.
    #[test]
    fn adaptive_damping_grows_as_sigma_min_falls_and_bounds_qdot() {
        let ad = AdaptiveDamping {
            threshold: 0.1,
            max: 0.05,
        };
        assert_eq!(ad.lambda(0.1), 0.0);
        assert_eq!(ad.lambda(1.0), 0.0);
        assert!(ad.lambda(0.0999999) < 1e-4);
        assert_eq!(ad.lambda(0.0), 0.05);
        assert!((ad.lambda(0.06) - 0.05 * (1.0f64 - 0.36).sqrt()).abs() < 1e-15);
        // The 2R arm's position Jacobian (a1 = 1, a2 = 0.8) at q2 = 0.5 and 1e-5.
        let jac = |q2: f64| {
            let (q1, a1, a2) = (0.3f64, 1.0, 0.8);
            DMatrix::from_row_slice(
                2,
                2,
                &[
                    -a1 * q1.sin() - a2 * (q1 + q2).sin(),
                    -a2 * (q1 + q2).sin(),
                    a1 * q1.cos() + a2 * (q1 + q2).cos(),
                    a2 * (q1 + q2).cos(),
                ],
            )
        };
        let xi = [0.1, 0.2];
        let adaptive = VelocityOptions {
            adaptive: Some(ad),
            ..Default::default()
        };
        let (q, r) = solve(&jac(0.5), &xi, &adaptive, &Shaping::default());
        let (p, _) = solve(
            &jac(0.5),
            &xi,
            &VelocityOptions::default(),
            &Shaping::default(),
        );
        assert_eq!(r.damping, 0.0);
        close(&q, &p, 1e-12, "no damping away from the singularity");
        let exact = VelocityOptions {
            rank_tolerance: 0.0,
            ..Default::default()
        };
        let (blown, _) = solve(&jac(1e-5), &xi, &exact, &Shaping::default());
        let (q, r) = solve(&jac(1e-5), &xi, &adaptive, &Shaping::default());
        let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
        assert!(
            norm(&blown) > 1e3,
            "the pseudo-inverse blows up: {}",
            norm(&blown)
        );
        assert!((r.damping - ad.lambda(r.sigma_min)).abs() < 1e-15);
        assert!(r.damping > 0.049, "{}", r.damping);
        assert!(
            norm(&q) <= norm(&xi) / (2.0 * r.damping) + 1e-12,
            "bounded: {}",
            norm(&q)
        );
    }

    /// Velocity limits scale q̇ by one factor (direction kept) so that the binding
    /// joint sits on its limit, and say which joint it was.
    #[test]
    fn velocity_limits_scale_qdot_uniformly_onto_the_binding_limit() {
        let j = mat(3, 5, 4);
        let xi = [2.0, -1.0, 3.0];
        let (free, r0) = solve(&j, &xi, &VelocityOptions::default(), &Shaping::default());
        assert_eq!((r0.scale, r0.limiting_joint), (1.0, None));
        let limits: Vec<f64> = free.iter().map(|v| v.abs() * 0.5 + 0.01).collect();
        let (q, r) = solve(
            &j,
            &xi,
            &VelocityOptions::default(),
            &Shaping {
                velocity_limits: Some(&limits),
                ..Default::default()
            },
        );
        let k = r.limiting_joint.expect("a joint binds");
        assert!(r.scale < 1.0);
        let want: Vec<f64> = free.iter().map(|v| v * r.scale).collect();
        close(&q, &want, 1e-15, "same direction");
        assert!((q[k].abs() - limits[k]).abs() < 1e-14, "on the limit");
        assert!(
            q.iter()
                .zip(&limits)
                .all(|(v, l)| v.abs() <= l * (1.0 + 1e-15))
        );
        // Wide limits: nothing changes.
        let wide = vec![1e9; 5];
        let (q, r) = solve(
            &j,
            &xi,
            &VelocityOptions::default(),
            &Shaping {
                velocity_limits: Some(&wide),
                ..Default::default()
            },
        );
        assert_eq!((r.scale, r.limiting_joint), (1.0, None));
        assert_eq!(q, free);
    }
}
