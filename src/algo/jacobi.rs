//! One-sided Jacobi (Hestenes) SVD for the small matrices kinematics produces
//! (6×n Jacobians, reduced or lightly stacked): accurate to a few ulps relative to
//! σ₁, including at singularities, and several times faster than a general SVD at
//! these sizes (see `cargo bench --bench core -- svd`).
//!
//! For A (m×n) the k = min(m, n) vectors of length ℓ = max(m, n) — the rows of A when
//! m ≤ n, else its columns — are made mutually orthogonal by plane rotations that are
//! accumulated in a k×k orthogonal matrix. Their norms are the singular values.

use nalgebra::DMatrix;

/// Largest k = min(m, n) served by the Jacobi SVD (larger problems go to faer).
pub const MAX_K: usize = 12;
/// Largest ℓ = max(m, n) served by the Jacobi SVD.
pub const MAX_LEN: usize = 64;
const MAX_SWEEPS: usize = 60;

/// True when [`svd`] serves an m×n matrix.
pub fn serves(m: usize, n: usize) -> bool {
    m.min(n) <= MAX_K && m.max(n) <= MAX_LEN && m.min(n) > 0
}

/// Thin SVD `(U m×k, σ non-increasing, V n×k)`; `None` if the sweeps did not converge
/// (never observed for finite input).
pub fn svd(a: &DMatrix<f64>) -> Option<(DMatrix<f64>, Vec<f64>, DMatrix<f64>)> {
    let (m, n) = a.shape();
    let wide = m <= n;
    let (len, k) = if wide { (n, m) } else { (m, n) };
    // b: k columns of length len, column-major.
    let mut b = vec![0.0; len * k];
    for c in 0..k {
        for i in 0..len {
            b[c * len + i] = if wide { a[(c, i)] } else { a[(i, c)] };
        }
    }
    let mut v = vec![0.0; k * k];
    for i in 0..k {
        v[i * k + i] = 1.0;
    }
    let mut converged = false;
    for _ in 0..MAX_SWEEPS {
        let mut rotated = false;
        for p in 0..k {
            for q in p + 1..k {
                let (bp, bq) = (&b[p * len..(p + 1) * len], &b[q * len..(q + 1) * len]);
                let (mut alpha, mut beta, mut gamma) = (0.0, 0.0, 0.0);
                for i in 0..len {
                    alpha += bp[i] * bp[i];
                    beta += bq[i] * bq[i];
                    gamma += bp[i] * bq[i];
                }
                if gamma == 0.0 || gamma.abs() <= f64::EPSILON * (alpha * beta).sqrt() {
                    continue;
                }
                rotated = true;
                let zeta = (beta - alpha) / (2.0 * gamma);
                let t = if zeta.abs() > 1e150 {
                    0.5 / zeta
                } else {
                    zeta.signum() / (zeta.abs() + (1.0 + zeta * zeta).sqrt())
                };
                let c = 1.0 / (1.0 + t * t).sqrt();
                let s = c * t;
                rotate(&mut b, len, p, q, c, s);
                rotate(&mut v, k, p, q, c, s);
            }
        }
        if !rotated {
            converged = true;
            break;
        }
    }
    if !converged {
        return None;
    }
    let norms: Vec<f64> = (0..k)
        .map(|c| {
            b[c * len..(c + 1) * len]
                .iter()
                .map(|x| x * x)
                .sum::<f64>()
                .sqrt()
        })
        .collect();
    let mut order: Vec<usize> = (0..k).collect();
    order.sort_by(|&x, &y| norms[y].total_cmp(&norms[x]));
    let s: Vec<f64> = order.iter().map(|&i| norms[i]).collect();
    // The k×k rotation part and the normalised long vectors.
    let short = DMatrix::from_fn(k, k, |i, j| v[order[j] * k + i]);
    let mut long = DMatrix::from_fn(len, k, |i, j| b[order[j] * len + i]);
    let zero = s.first().copied().unwrap_or(0.0) * (len as f64) * f64::EPSILON;
    for (j, &sj) in s.iter().enumerate() {
        if sj > zero && sj > 0.0 {
            let inv = 1.0 / sj;
            long.column_mut(j).iter_mut().for_each(|x| *x *= inv);
        } else {
            complete_column(&mut long, j);
        }
    }
    Some(if wide {
        (short, s, long)
    } else {
        (long, s, short)
    })
}

#[inline]
fn rotate(x: &mut [f64], len: usize, p: usize, q: usize, c: f64, s: f64) {
    let (lo, hi) = x.split_at_mut(q * len);
    let xp = &mut lo[p * len..(p + 1) * len];
    let xq = &mut hi[..len];
    for (a, b) in xp.iter_mut().zip(xq.iter_mut()) {
        let (u, w) = (*a, *b);
        *a = c * u - s * w;
        *b = s * u + c * w;
    }
}

/// Replaces column `j` (a numerically zero singular value) by a unit vector
/// orthogonal to columns `0..j`: the basis vector with the largest residual after
/// two Gram–Schmidt passes.
fn complete_column(m: &mut DMatrix<f64>, j: usize) {
    let len = m.nrows();
    let mut best = nalgebra::DVector::zeros(len);
    let mut best_norm = -1.0;
    for e in 0..len {
        let mut x = nalgebra::DVector::zeros(len);
        x[e] = 1.0;
        for _ in 0..2 {
            for c in 0..j {
                let d = m.column(c).dot(&x);
                x.axpy(-d, &m.column(c), 1.0);
            }
        }
        let nrm = x.norm();
        if nrm > best_norm {
            best_norm = nrm;
            best = x;
        }
        if nrm > 0.7 {
            break;
        }
    }
    if best_norm > 0.0 {
        best /= best_norm;
    }
    m.column_mut(j).copy_from(&best);
}
