//! Singularity analysis of a (possibly reduced) Jacobian.

use nalgebra::DMatrix;

use super::linalg::{self, Columns};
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
    let (singular_values, mut lost_direction, mut null_motion) = linalg::svd_with(j, |s, u, v| {
        let k = s.len();
        let null = if n > m {
            null_space_vector(v)
        } else {
            v.col(k - 1).to_vec()
        };
        (s.to_vec(), u.col(k - 1).to_vec(), null)
    })?;
    let s1 = singular_values.first().copied().unwrap_or(0.0);
    let sk = singular_values.last().copied().unwrap_or(0.0);
    let manipulability = singular_values.iter().product();
    let condition_number = if sk > 0.0 { s1 / sk } else { f64::INFINITY };
    let determinant = (m == n).then(|| determinant(j));
    let singular = s1 == 0.0 || sk < threshold * s1;
    linalg::canonical_sign(&mut lost_direction);
    linalg::canonical_sign(&mut null_motion);
    Ok(SingularityReport {
        singular_values,
        manipulability,
        condition_number,
        determinant,
        singular,
        lost_direction,
        null_motion,
    })
}

/// det(J) of a square J; the 6×6 case (a full Jacobian of a 6-DOF arm) on the stack.
fn determinant(j: &DMatrix<f64>) -> f64 {
    if j.shape() == (6, 6) {
        nalgebra::Matrix6::from_column_slice(j.as_slice()).determinant()
    } else {
        j.determinant()
    }
}

/// A unit vector orthogonal to the k orthonormal columns of `v` (n×k, k < n):
/// column i of the projector `I − V Vᵀ` for the i where it is largest (its squared
/// norm is `1 − ‖row i of V‖²`), projected twice (classical Gram–Schmidt twice: the k
/// dot products of a pass are independent) and normalised.
fn null_space_vector(v: Columns<'_>) -> Vec<f64> {
    let (n, k) = (v.nrows(), v.ncols());
    let mut residual = vec![1.0; n];
    for c in 0..k {
        residual
            .iter_mut()
            .zip(v.col(c))
            .for_each(|(r, x)| *r -= x * x);
    }
    let best = (0..n)
        .max_by(|&a, &b| residual[a].total_cmp(&residual[b]))
        .unwrap_or(0);
    let mut x = residual;
    x.iter_mut().for_each(|a| *a = 0.0);
    x[best] = 1.0;
    let mut d = vec![0.0; k];
    for _ in 0..2 {
        for (c, dc) in d.iter_mut().enumerate() {
            *dc = v.col(c).iter().zip(&x).map(|(a, b)| a * b).sum();
        }
        for (c, dc) in d.iter().enumerate() {
            x.iter_mut()
                .zip(v.col(c))
                .for_each(|(xi, ci)| *xi -= dc * ci);
        }
    }
    let norm = x.iter().map(|a| a * a).sum::<f64>().sqrt();
    if norm > 0.0 {
        x.iter_mut().for_each(|a| *a /= norm);
    }
    x
}
