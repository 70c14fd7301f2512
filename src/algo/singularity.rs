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
    /// The principal axes of the velocity and force ellipsoids (k×m, row i the unit
    /// left singular vector uᵢ of σᵢ, sign as `lost_direction`'s): {J q̇ : ‖q̇‖ ≤ 1}
    /// has semi-axes σᵢuᵢ, {w : ‖Jᵀw‖ ≤ 1} has (1/σᵢ)uᵢ. Its last row is
    /// `lost_direction`.
    pub axes: Vec<f64>,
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
    let (singular_values, mut axes, mut null_motion) = linalg::svd_with(j, |s, u, v| {
        let k = s.len();
        let null = if n > m {
            null_space_vector(v)
        } else {
            v.col(k - 1).to_vec()
        };
        let axes: Vec<f64> = (0..k).flat_map(|i| u.col(i).to_vec()).collect();
        (s.to_vec(), axes, null)
    })?;
    for axis in axes.chunks_exact_mut(m.max(1)) {
        linalg::canonical_sign(axis);
    }
    let mut lost_direction = axes[axes.len().saturating_sub(m)..].to_vec();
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
        axes,
    })
}

/// ∂w/∂q (n values) of the manipulability w = ∏σᵢ of `j` (m×n), given `partial(k,
/// d)` writing ∂J/∂q_k (m×n, as `j`) into `d`: ∂w/∂q_k = Σᵢ (∏_{l≠i} σ_l)·uᵢᵀ(∂J/∂q_k)vᵢ,
/// which is w·tr((∂J/∂q_k) J⁺) where J has full rank and stays defined where it does
/// not (only the vanishing σ's term survives). Robotics Toolbox's `jacobm`.
pub fn manipulability_gradient(
    j: &DMatrix<f64>,
    mut partial: impl FnMut(usize, &mut DMatrix<f64>),
    out: &mut [f64],
) -> Result<()> {
    let (m, n) = j.shape();
    let (s, u, v) = linalg::svd_with(j, |s, u, v| {
        let k = s.len();
        let cols = |c: Columns<'_>, rows: usize| DMatrix::from_fn(rows, k, |r, i| c.col(i)[r]);
        (s.to_vec(), cols(u, m), cols(v, n))
    })?;
    // ∏ over the others, without dividing by a σ that may be 0.
    let others: Vec<f64> = (0..s.len())
        .map(|i| {
            s.iter()
                .enumerate()
                .filter(|&(l, _)| l != i)
                .map(|(_, x)| x)
                .product()
        })
        .collect();
    let mut d = DMatrix::zeros(m, n);
    for (k, g) in out.iter_mut().enumerate().take(n) {
        partial(k, &mut d);
        *g = (0..s.len())
            .map(|i| {
                let dv = &d * v.column(i);
                others[i] * u.column(i).dot(&dv)
            })
            .sum();
    }
    Ok(())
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algo::{Reference, forward_kinematics, frame_jacobian};
    use crate::{Workspace, model::load_model_file};

    /// The tip Jacobian of a bundled robot at `q`.
    fn tip_jacobian(file: &str, tip: &str, q: &[f64]) -> DMatrix<f64> {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("robots")
            .join(file);
        let model = load_model_file(&path).expect("model");
        let tip = model.frame_id(tip).expect("tip");
        let mut ws = Workspace::new(&model);
        forward_kinematics(&model, &mut ws, q).expect("fk");
        let mut j6 = nalgebra::Matrix6xX::zeros(model.nv());
        frame_jacobian(&model, &ws, tip, None, Reference::Base, &mut j6);
        DMatrix::from_column_slice(6, model.nv(), j6.as_slice())
    }

    /// A robot file, its tip frame and a configuration at distance δ from a singularity.
    type Case = (&'static str, &'static str, fn(f64) -> Vec<f64>);

    /// Near-singular Jacobians of the bundled robots, a distance δ from a singular
    /// configuration: σ_min is resolved down to δ = 1e-9 (σ_min ≈ 1e-10 σ₁, far below
    /// the √ε σ₁ ≈ 1e-8 σ₁ that an SVD through J Jᵀ can resolve), agrees with faer's,
    /// and the report's vectors satisfy ‖Jᵀu‖ = σ_min and J v = 0 (n > 6) or ‖J v‖ = σ_min.
    #[test]
    fn near_singular_jacobians_of_the_bundled_robots() {
        // (file, tip, q at distance δ from a singularity)
        let cases: [Case; 3] = [
            // Elbow stretched out (elbow angle δ).
            ("ur5e.urdf", "tool0", |d| vec![0.3, -1.2, d, -1.0, 1.1, 0.4]),
            // Wrist: axes of wrist 1 and 3 aligned (wrist 2 at δ).
            ("ur5e.urdf", "tool0", |d| vec![0.3, -1.2, 1.4, -1.0, d, 0.4]),
            // The iiwa's elbow stretched out (joint 4 at δ): the shoulder–wrist distance
            // of a spherical–revolute–spherical arm cannot change, despite the redundancy.
            ("iiwa14.urdf", "iiwa_link_ee", |d| {
                vec![0.2, 0.4, -0.3, d, 0.5, 1.2, 0.1]
            }),
        ];
        for (file, tip, q) in cases {
            let mut prev: Option<f64> = None;
            for delta in [1e-3, 1e-6, 1e-9] {
                let j = tip_jacobian(file, tip, &q(delta));
                let (m, n) = j.shape();
                let rep = analyze(&j, DEFAULT_THRESHOLD).expect("analyze");
                let s = &rep.singular_values;
                let (s1, smin) = (s[0], s[s.len() - 1]);
                let faer = linalg::svd_faer(&j).expect("faer");
                for (a, b) in s.iter().zip(&faer.s) {
                    assert!(
                        (a - b).abs() < 1e-14 * s1,
                        "{file} δ={delta}: {s:?} vs {:?}",
                        faer.s
                    );
                }
                // The values-only path gives the same bits.
                assert_eq!(&linalg::singular_values(&j).expect("values"), s);
                let u = nalgebra::DVector::from_column_slice(&rep.lost_direction);
                let v = nalgebra::DVector::from_column_slice(&rep.null_motion);
                assert!(((j.transpose() * &u).norm() - smin).abs() < 1e-14 * s1);
                let moved = (&j * &v).norm();
                let expect = if n > m { 0.0 } else { smin };
                assert!(
                    (moved - expect).abs() < 1e-14 * s1,
                    "{file}: ‖J v‖ = {moved}"
                );
                assert!(rep.singular || delta > 1e-4, "{file} δ={delta}: {s:?}");
                // σ_min shrinks in proportion to δ (first order), to the last step.
                if let Some(p) = prev {
                    let ratio = smin / p;
                    assert!(
                        (ratio / 1e-3 - 1.0).abs() < 1e-2,
                        "{file} δ={delta}: σ_min ratio {ratio}"
                    );
                }
                prev = Some(smin);
            }
        }
    }

    /// The stretched planar 2R arm is exactly singular: its columns are parallel up to
    /// roundoff (det ≈ 1e-16), and the report says σ₂ = 0, an infinite condition
    /// number and zero manipulability, not σ₂ ≈ 1e-17.
    #[test]
    fn a_stretched_arm_reports_an_exact_zero() {
        for q1 in [0.4, -1.3, 2.9] {
            let j = tip_jacobian("planar_2r.urdf", "tip", &[q1, 0.0]);
            let v = j.rows(3, 2).into_owned();
            let rep = analyze(&v, DEFAULT_THRESHOLD).expect("analysis");
            assert_eq!(
                rep.singular_values[1], 0.0,
                "q1 = {q1}: {:?}",
                rep.singular_values
            );
            assert_eq!(rep.condition_number, f64::INFINITY);
            assert_eq!(rep.manipulability, 0.0);
            assert!(rep.singular);
            let bent = analyze(
                &tip_jacobian("planar_2r.urdf", "tip", &[q1, 1.0])
                    .rows(3, 2)
                    .into_owned(),
                DEFAULT_THRESHOLD,
            )
            .expect("analysis");
            assert!(bent.condition_number.is_finite() && !bent.singular);
        }
    }
}
