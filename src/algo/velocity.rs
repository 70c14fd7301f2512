//! Joint velocities from a twist: q̇ = J⁺ξ (+ nullspace term), or damped least squares.

use nalgebra::{DMatrix, DVector};

use super::linalg;
use crate::error::{Error, Result};

/// Default relative rank tolerance: singular values below `1e-6 · σ₁` are treated
/// as zero by the undamped pseudo-inverse.
pub(crate) const DEFAULT_RANK_TOLERANCE: f64 = 1e-6;

/// Options of [`joint_velocity`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VelocityOptions {
    /// Damping λ ≥ 0; 0 means the SVD pseudo-inverse.
    pub damping: f64,
    /// Relative rank tolerance (singular values `< tol · σ₁` count as zero).
    pub rank_tolerance: f64,
}

impl Default for VelocityOptions {
    fn default() -> Self {
        Self {
            damping: 0.0,
            rank_tolerance: DEFAULT_RANK_TOLERANCE,
        }
    }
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
    /// ‖J q̇ − ξ‖₂.
    pub residual: f64,
}

/// Solves for joint velocities.
///
/// * `j` — the (possibly reduced or stacked) m×n Jacobian.
/// * `twist` — ξ, m values, rows as in `j`.
/// * `nullspace` — optional q̇₀ (n values): the result is
///   `q̇ = J⁺ξ + (I − J⁺J) q̇₀`, computed as `q̇₀ + J⁺(ξ − J q̇₀)`.
/// * `qdot` — output, n values.
///
/// With `damping = λ > 0`: `q̇ = q̇₀ + Jᵀ(JJᵀ + λ²I)⁻¹(ξ − J q̇₀)` by Cholesky.
pub fn joint_velocity(
    j: &DMatrix<f64>,
    twist: &[f64],
    nullspace: Option<&[f64]>,
    opts: &VelocityOptions,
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
    let rhs = if nullspace.is_some() {
        &xi - j * &q0
    } else {
        xi.clone()
    };
    let (x, s) = if opts.damping > 0.0 {
        let x = linalg::damped_least_squares(j, rhs.as_slice(), opts.damping)?;
        (DVector::from_vec(x), linalg::singular_values(j)?)
    } else {
        linalg::svd_with(j, |s, u, v| {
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
            (x, s.to_vec())
        })?
    };
    let s1 = s.first().copied().unwrap_or(0.0);
    let rank = s
        .iter()
        .filter(|&&si| si > opts.rank_tolerance * s1 && si > 0.0)
        .count();
    let q = x + q0;
    let residual = (j * &q - xi).norm();
    qdot.copy_from_slice(q.as_slice());
    Ok(VelocityReport {
        rank,
        sigma_min: s.last().copied().unwrap_or(0.0),
        damping: opts.damping,
        residual,
    })
}
