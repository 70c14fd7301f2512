//! Singularity analysis of a (possibly reduced) Jacobian.

use nalgebra::DMatrix;

use super::linalg;
use crate::error::{Error, Result};

/// Default relative threshold: `singular` when `σ_min < 1e-3 · σ₁`.
pub const DEFAULT_THRESHOLD: f64 = 1e-3;

/// The result of [`analyze`] for an m×n Jacobian, k = min(m, n).
#[derive(Debug, Clone, PartialEq)]
pub struct SingularityReport {
    /// σ₁ ≥ … ≥ σ_k.
    pub singular_values: Vec<f64>,
    /// ∏σᵢ over the k singular values (= √det(J Jᵀ) when m ≤ n).
    pub manipulability: f64,
    /// σ₁ / σ_k; `+inf` when σ_k = 0.
    pub condition_number: f64,
    /// det(J) when J is square.
    pub determinant: Option<f64>,
    /// σ_k < threshold · σ₁ (or J = 0).
    pub singular: bool,
    /// Unit left singular vector of σ_k (m values): the twist direction the robot
    /// produces least.
    pub lost_direction: Vec<f64>,
    /// Unit joint motion (n values) that moves the frame least: an exact null-space
    /// vector when n > m, else the right singular vector of σ_k.
    pub null_motion: Vec<f64>,
}

/// Analyses `j` (m×n). `threshold` is relative to σ₁.
pub fn analyze(j: &DMatrix<f64>, threshold: f64) -> Result<SingularityReport> {
    if !(threshold.is_finite() && threshold >= 0.0) {
        return Err(Error::invalid(
            "threshold",
            format!("{threshold} must be finite and >= 0"),
        ));
    }
    let (m, n) = j.shape();
    let svd = linalg::svd(j)?;
    let k = svd.s.len();
    let s1 = svd.s.first().copied().unwrap_or(0.0);
    let sk = svd.s.last().copied().unwrap_or(0.0);
    let manipulability = svd.s.iter().product();
    let condition_number = if sk > 0.0 { s1 / sk } else { f64::INFINITY };
    let determinant = (m == n).then(|| j.determinant());
    let singular = s1 == 0.0 || sk < threshold * s1;
    let mut lost_direction: Vec<f64> = svd.u.column(k - 1).iter().copied().collect();
    linalg::canonical_sign(&mut lost_direction);
    let mut null_motion: Vec<f64> = if n > m {
        null_space_vector(&svd.v)
    } else {
        svd.v.column(k - 1).iter().copied().collect()
    };
    linalg::canonical_sign(&mut null_motion);
    Ok(SingularityReport {
        singular_values: svd.s,
        manipulability,
        condition_number,
        determinant,
        singular,
        lost_direction,
        null_motion,
    })
}

/// A unit vector orthogonal to the k orthonormal columns of `v` (n×k, k < n): the
/// largest column of the projector `I − V Vᵀ`, re-projected once and normalised.
fn null_space_vector(v: &DMatrix<f64>) -> Vec<f64> {
    let n = v.nrows();
    let p = DMatrix::<f64>::identity(n, n) - v * v.transpose();
    let best = (0..n)
        .max_by(|&a, &b| {
            p.column(a)
                .norm_squared()
                .total_cmp(&p.column(b).norm_squared())
        })
        .unwrap_or(0);
    let mut x = p.column(best).into_owned();
    let proj = v.transpose() * &x;
    x -= v * proj;
    let norm = x.norm();
    if norm > 0.0 {
        x /= norm;
    }
    x.iter().copied().collect()
}
