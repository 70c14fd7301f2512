//! Dense linear algebra for the Jacobian-based computations: SVD (a one-sided Jacobi
//! SVD for small matrices, [`super::jacobi`]; faer for large ones) and damped least
//! squares by Cholesky (nalgebra).
//!
//! Why not nalgebra's SVD, the obvious choice for small fixed sizes: nalgebra 0.35's SVD returns wrong
//! singular values for a sizeable fraction of rank-deficient matrices (e.g. 55 of 200
//! random rank-1 5×5 matrices, 1 of 200 rank-1 2×2 — the 2R arm at its singularity),
//! exactly the matrices a singularity analysis exists for. The regression test
//! `svd_is_right_on_rank_deficient_matrices` below keeps that in view.

use nalgebra::DMatrix;

use crate::error::{Error, Result};

/// A thin SVD `A = U diag(s) Vᵀ`, singular values in non-increasing order.
#[derive(Debug, Clone)]
pub struct Svd {
    /// m×k left singular vectors.
    pub u: DMatrix<f64>,
    /// k singular values, non-increasing.
    pub s: Vec<f64>,
    /// n×k right singular vectors.
    pub v: DMatrix<f64>,
}

pub(crate) use super::jacobi::Columns;

fn numerical(what: &str) -> Error {
    Error::Numerical {
        message: format!("{what} did not converge"),
    }
}

/// Thin SVD of `a` (m×n), k = min(m, n), with sorted singular values.
pub fn svd(a: &DMatrix<f64>) -> Result<Svd> {
    let (m, n) = a.shape();
    if super::jacobi::serves(m, n)
        && let Some((u, s, v)) = super::jacobi::svd(a)
    {
        return Ok(Svd { u, s, v });
    }
    let (u, s, v) = faer_svd(a)?;
    Ok(sort_svd(u, s, v))
}

/// The thin SVD of `a` handed to `f` as (σ non-increasing, U's k columns, V's k
/// columns): from the Jacobi SVD's own storage without allocating when it serves `a`,
/// else from faer's.
pub(crate) fn svd_with<R>(
    a: &DMatrix<f64>,
    mut f: impl FnMut(&[f64], Columns<'_>, Columns<'_>) -> R,
) -> Result<R> {
    let (m, n) = a.shape();
    if super::jacobi::serves(m, n)
        && let Some(r) = super::jacobi::svd_with(a, &mut f)
    {
        return Ok(r);
    }
    let (u, s, v) = faer_svd(a)?;
    let d = sort_svd(u, s, v);
    Ok(f(&d.s, Columns::of(&d.u), Columns::of(&d.v)))
}

/// Thin SVD by faer whatever the size (the large-problem path of [`svd`]).
pub fn svd_faer(a: &DMatrix<f64>) -> Result<Svd> {
    let (u, s, v) = faer_svd(a)?;
    Ok(sort_svd(u, s, v))
}

/// Singular values of `a`, non-increasing.
pub fn singular_values(a: &DMatrix<f64>) -> Result<Vec<f64>> {
    let (m, n) = a.shape();
    let mut s: Vec<f64> = if m.min(n) == 0 {
        Vec::new()
    } else if let Some(s) = super::jacobi::singular_values(a) {
        // Already non-increasing.
        return Ok(s);
    } else {
        faer::set_global_parallelism(faer::Par::Seq);
        let fa = faer::Mat::<f64>::from_fn(m, n, |i, j| a[(i, j)]);
        fa.singular_values().map_err(|_| numerical("faer SVD"))?
    };
    s.sort_by(|x, y| y.total_cmp(x));
    Ok(s)
}

fn faer_svd(a: &DMatrix<f64>) -> Result<(DMatrix<f64>, Vec<f64>, DMatrix<f64>)> {
    // Our own pool provides the parallelism; faer runs sequentially inside it.
    faer::set_global_parallelism(faer::Par::Seq);
    let (m, n) = a.shape();
    let fa = faer::Mat::<f64>::from_fn(m, n, |i, j| a[(i, j)]);
    let svd = fa.thin_svd().map_err(|_| numerical("faer SVD"))?;
    let (fu, fv) = (svd.U(), svd.V());
    let fs = svd.S().column_vector();
    let k = m.min(n);
    let u = DMatrix::from_fn(m, k, |i, j| fu[(i, j)]);
    let v = DMatrix::from_fn(n, k, |i, j| fv[(i, j)]);
    let s = (0..k).map(|i| fs[i]).collect();
    Ok((u, s, v))
}

fn sort_svd(u: DMatrix<f64>, s: Vec<f64>, v: DMatrix<f64>) -> Svd {
    if s.windows(2).all(|w| w[0] >= w[1]) {
        return Svd { u, s, v };
    }
    let mut order: Vec<usize> = (0..s.len()).collect();
    order.sort_by(|&a, &b| s[b].total_cmp(&s[a]));
    Svd {
        u: DMatrix::from_fn(u.nrows(), order.len(), |i, j| u[(i, order[j])]),
        s: order.iter().map(|&i| s[i]).collect(),
        v: DMatrix::from_fn(v.nrows(), order.len(), |i, j| v[(i, order[j])]),
    }
}

/// Damped least squares `x = Aᵀ (A Aᵀ + λ² I)⁻¹ b` (equivalently
/// `(AᵀA + λ² I)⁻¹ Aᵀ b`, used when A is tall), by Cholesky; `λ > 0`.
///
/// When λ² is below the rounding of the Gram matrix of a (near-)singular A, the
/// damped Gram matrix is not numerically positive definite and Cholesky fails; the
/// same solution is then formed from the SVD, `x = Σ σᵢ/(σᵢ² + λ²) vᵢ uᵢᵀ b`, which
/// stays finite for any λ ≥ 0 (a direction with σᵢ = 0 contributes nothing).
pub fn damped_least_squares(a: &DMatrix<f64>, b: &[f64], lambda: f64) -> Result<Vec<f64>> {
    let (m, n) = a.shape();
    let l2 = lambda * lambda;
    let bv = nalgebra::DVector::from_column_slice(b);
    let x = if m <= n {
        let mut g = a * a.transpose();
        for i in 0..m {
            g[(i, i)] += l2;
        }
        g.cholesky().map(|ch| a.transpose() * ch.solve(&bv))
    } else {
        let mut g = a.transpose() * a;
        for i in 0..n {
            g[(i, i)] += l2;
        }
        g.cholesky().map(|ch| ch.solve(&(a.transpose() * &bv)))
    };
    match x {
        Some(x) => Ok(x.iter().copied().collect()),
        None => damped_least_squares_svd(a, b, lambda),
    }
}

/// Damped least squares by the SVD: `x = Σ σᵢ/(σᵢ² + λ²) vᵢ (uᵢᵀ b)` (the fallback
/// of [`damped_least_squares`]). `a` m×n, `b` m, result n.
pub(crate) fn damped_least_squares_svd(
    a: &DMatrix<f64>,
    b: &[f64],
    lambda: f64,
) -> Result<Vec<f64>> {
    let d = svd(a)?;
    let l2 = lambda * lambda;
    let mut x = vec![0.0; a.ncols()];
    for (k, &s) in d.s.iter().enumerate() {
        let den = s * s + l2;
        if s == 0.0 || den == 0.0 {
            continue;
        }
        let utb: f64 = (0..a.nrows()).map(|i| d.u[(i, k)] * b[i]).sum();
        let c = s / den * utb;
        for (j, xj) in x.iter_mut().enumerate() {
            *xj += c * d.v[(j, k)];
        }
    }
    Ok(x)
}

/// Flips `v` so that its largest-magnitude entry is positive (a deterministic sign
/// for singular vectors).
pub(crate) fn canonical_sign(v: &mut [f64]) {
    let mut best = 0.0f64;
    let mut sign = 1.0;
    for &x in v.iter() {
        if x.abs() > best {
            best = x.abs();
            sign = x.signum();
        }
    }
    if sign < 0.0 {
        v.iter_mut().for_each(|x| *x = -*x);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random(m: usize, n: usize, seed: u64) -> DMatrix<f64> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        DMatrix::from_fn(m, n, |_, _| rng.random_range(-1.0..1.0))
    }

    #[test]
    fn damped_least_squares_by_svd_matches_cholesky() {
        for (m, n, seed) in [(6, 7, 1u64), (6, 6, 2), (9, 4, 3)] {
            let a = random(m, n, seed);
            let b: Vec<f64> = (0..m).map(|i| (i as f64 * 0.37).sin()).collect();
            let x = damped_least_squares(&a, &b, 0.05).expect("dls");
            let y = damped_least_squares_svd(&a, &b, 0.05).expect("dls svd");
            for (p, q) in x.iter().zip(&y) {
                assert!((p - q).abs() < 1e-12, "{p} vs {q}");
            }
        }
    }

    #[test]
    fn damped_least_squares_survives_a_tiny_damping_on_a_singular_matrix() {
        // Rank 1: J Jᵀ + λ²I with λ² = 1e-40 is not numerically positive definite.
        let a = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 4.0]);
        let x = damped_least_squares(&a, &[1.0, 2.0], 1e-20).expect("dls");
        assert!(x.iter().all(|v| v.is_finite()));
        // The minimum-norm least-squares solution of a rank-1 system.
        let r = &a * nalgebra::DVector::from_column_slice(&x);
        assert!(
            (r[0] - 1.0).abs() < 1e-9 && (r[1] - 2.0).abs() < 1e-9,
            "{r}"
        );
    }

    #[test]
    fn svd_reconstructs() {
        for (m, n) in [(6, 7), (3, 2), (6, 6), (40, 36), (36, 64), (70, 33)] {
            let a = random(m, n, (m * 100 + n) as u64);
            let s = svd(&a).expect("svd");
            assert_eq!(s.s.len(), m.min(n));
            assert!(s.s.windows(2).all(|w| w[0] >= w[1]));
            let rec = &s.u
                * DMatrix::from_diagonal(&nalgebra::DVector::from_vec(s.s.clone()))
                * s.v.transpose();
            assert!((rec - &a).amax() < 1e-12, "{m}x{n}");
            let sv = singular_values(&a).expect("sv");
            for (x, y) in sv.iter().zip(&s.s) {
                assert!((x - y).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn svd_is_right_on_rank_deficient_matrices() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for (m, n, r) in [
            (2, 2, 1),
            (3, 3, 2),
            (6, 7, 5),
            (6, 3, 2),
            (2, 6, 1),
            (5, 5, 1),
            (3, 2, 1),
        ] {
            for _ in 0..200 {
                let a = random(m, r, rng.random()) * random(r, n, rng.random());
                let s = svd(&a).expect("svd");
                // Σσ² = ‖A‖²_F, U and V orthonormal, A = U S Vᵀ, σ_{r+1..} ≈ 0.
                let fro: f64 = a.iter().map(|x| x * x).sum();
                let ss: f64 = s.s.iter().map(|x| x * x).sum();
                assert!((fro - ss).abs() < 1e-12 * fro.max(1.0), "{m}x{n} rank {r}");
                let k = m.min(n);
                assert!((s.u.transpose() * &s.u - DMatrix::identity(k, k)).amax() < 1e-12);
                assert!((s.v.transpose() * &s.v - DMatrix::identity(k, k)).amax() < 1e-12);
                assert!(s.s[r..].iter().all(|x| *x < 1e-12 * s.s[0]));
                let rec = &s.u
                    * DMatrix::from_diagonal(&nalgebra::DVector::from_vec(s.s.clone()))
                    * s.v.transpose();
                assert!((rec - &a).amax() < 1e-12 * s.s[0].max(1.0));
            }
        }
    }

    #[test]
    fn jacobi_and_faer_agree_on_full_and_deficient_rank() {
        let mut rng = ChaCha8Rng::seed_from_u64(21);
        for (m, n) in [
            (6usize, 7usize),
            (6, 6),
            (2, 2),
            (3, 2),
            (6, 32),
            (12, 14),
            (16, 40),
            (40, 16),
            (1, 5),
            (5, 1),
        ] {
            for r in [m.min(n), m.min(n).div_ceil(2), 1] {
                for _ in 0..40 {
                    let a = random(m, r, rng.random()) * random(r, n, rng.random());
                    let (ju, js, jv) = crate::algo::jacobi::svd(&a).expect("jacobi");
                    let (_, fs, _) = faer_svd(&a).expect("faer");
                    let mut fs = fs;
                    fs.sort_by(|x, y| y.total_cmp(x));
                    let k = m.min(n);
                    for (x, y) in js.iter().zip(&fs) {
                        assert!(
                            (x - y).abs() < 1e-13 * fs[0].max(1e-300),
                            "{m}x{n} r{r}: {js:?} vs {fs:?}"
                        );
                    }
                    assert!(
                        (ju.transpose() * &ju - DMatrix::identity(k, k)).amax() < 1e-13,
                        "U orthonormal"
                    );
                    assert!(
                        (jv.transpose() * &jv - DMatrix::identity(k, k)).amax() < 1e-13,
                        "V orthonormal"
                    );
                    let rec = &ju
                        * DMatrix::from_diagonal(&nalgebra::DVector::from_vec(js.clone()))
                        * jv.transpose();
                    assert!(
                        (rec - &a).amax() < 1e-13 * js[0].max(1.0),
                        "{m}x{n} r{r} reconstruction"
                    );
                }
            }
        }
        // Exactly zero and structurally singular matrices.
        let z = DMatrix::<f64>::zeros(6, 7);
        let (u, s, v) = crate::algo::jacobi::svd(&z).expect("zero");
        assert!(s.iter().all(|x| *x == 0.0));
        assert!((u.transpose() * &u - DMatrix::identity(6, 6)).amax() < 1e-14);
        assert!((v.transpose() * &v - DMatrix::identity(6, 6)).amax() < 1e-14);
    }

    #[test]
    fn values_only_is_the_full_svd_values_bit_for_bit() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for (m, n) in [
            (6, 6),
            (6, 7),
            (6, 8),
            (6, 9),
            (3, 6),
            (6, 2),
            (12, 14),
            (6, 32),
        ] {
            for r in [m.min(n), 1.max(m.min(n) - 1), 1] {
                for _ in 0..50 {
                    let a = random(m, r, rng.random()) * random(r, n, rng.random());
                    let s = svd(&a).expect("svd");
                    assert_eq!(singular_values(&a).expect("values"), s.s, "{m}x{n} r{r}");
                }
            }
        }
    }

    #[test]
    fn extreme_magnitudes_are_scaled_exactly() {
        let a = random(6, 7, 9);
        let s = svd(&a).expect("svd");
        for scale in [1e-300, 1e-160, 1e160, 1e300] {
            let b = &a * scale;
            let t = svd(&b).expect("svd");
            for (x, y) in s.s.iter().zip(&t.s) {
                assert!((x * scale - y).abs() <= 1e-14 * s.s[0] * scale, "{scale}");
            }
            assert!((&t.u - &s.u).amax() < 1e-12 && (&t.v - &s.v).amax() < 1e-12);
        }
    }

    #[test]
    fn dls_matches_normal_equations_for_wide_and_tall() {
        for (m, n) in [(6, 7), (6, 3)] {
            let a = random(m, n, 5);
            let b: Vec<f64> = (0..m).map(|i| i as f64 - 2.0).collect();
            let lambda = 0.1;
            let x = damped_least_squares(&a, &b, lambda).expect("dls");
            // Normality: (AᵀA + λ²I) x = Aᵀ b.
            let xv = nalgebra::DVector::from_vec(x);
            let lhs = (a.transpose() * &a + DMatrix::identity(n, n) * lambda * lambda) * &xv;
            let rhs = a.transpose() * nalgebra::DVector::from_vec(b);
            assert!((lhs - rhs).amax() < 1e-12);
        }
    }
}
