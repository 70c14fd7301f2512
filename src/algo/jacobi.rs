//! One-sided Jacobi (Hestenes) SVD for the small matrices kinematics produces
//! (6×n Jacobians, reduced or lightly stacked): accurate to a few ulps relative to
//! σ₁, including at singularities, and several times faster than a general SVD at
//! these sizes (see `cargo bench --bench core -- svd`).
//!
//! For A (m×n) the k = min(m, n) vectors of length ℓ = max(m, n) — the rows of A when
//! m ≤ n, else its columns — are made mutually orthogonal by plane rotations that are
//! accumulated in a k×k orthogonal matrix (not when only the singular values are
//! wanted). Their norms are the singular values.
//!
//! What makes it fast at these sizes (each measured, see the README's Performance):
//! * **Fixed-size storage on the stack**: the vectors are zero-padded to a length L that
//!   is a multiple of 4 (a const parameter: 8 for a 6×6..6×8 Jacobian), so every loop
//!   over a vector has a known length, is unrolled and vectorised, and nothing is
//!   allocated until the results are handed out. Zero padding is exact: rotations of
//!   zeros stay zero.
//! * **Round-robin (parallel) ordering**: a sweep is k − 1 rounds of k/2 disjoint pairs
//!   (k rounds of (k − 1)/2 when k is odd), so the pairs of a round are independent and
//!   their square roots and divisions — the latency that bounds a cyclic sweep, where
//!   each pair waits for the previous one — overlap.
//! * **Tracked squared norms**: a rotation that zeroes γ = ⟨b_p, b_q⟩ changes the squared
//!   norms by exactly ∓tγ, so one dot product per pair is needed, not three. The norms
//!   are recomputed at the start of every sweep and whenever a rotation shrinks one by
//!   more than `RECOMPUTE_BELOW`; the sweep that ends the iteration rotates nothing,
//!   so the final singular values are the norms of the final vectors.
//! * **No square root in the convergence test**: γ² ≤ ε² αβ.
//!
//! Each lane of the AVX2 instantiation is the same IEEE operation, in the same order,
//! as the SSE2 one (the dot products keep four partial sums in either case; no fused
//! multiply-add), so the results are the same bits on every x86-64 CPU.

use nalgebra::DMatrix;

/// Largest k = min(m, n) served by the Jacobi SVD (larger problems go to faer): it
/// beats faer at 16×40 and 18×40 and tied at 32×32 when it ran up to k = 32
/// (docs/performance.md; `cargo bench --bench core -- 'svd_jacobi|svd_faer'` times
/// both up to here). It also sizes the storage and the round-robin schedules.
pub const MAX_K: usize = 18;
/// Largest ℓ = max(m, n) served by the Jacobi SVD.
pub const MAX_LEN: usize = 64;
const MAX_SWEEPS: usize = 60;
/// A pair counts as orthogonal when γ² ≤ `TOL2` αβ, i.e. |cos ∠(b_p, b_q)| ≤ ε.
const TOL2: f64 = f64::EPSILON * f64::EPSILON;
/// A tracked squared norm that a rotation shrinks below this fraction of its old value
/// is recomputed (its update α − tγ would then carry a relative error above 16 ε).
const RECOMPUTE_BELOW: f64 = 1.0 / 16.0;
/// |ζ| = |αq − αp| / 2|γ| from which on a rotation is t = γ / (αq − αp), c = 1: 2²⁸ (|ζ| ≥ 2²⁷).
const SMALL_ANGLE: f64 = 268435456.0;
/// Inputs whose largest magnitude is outside [2⁻²⁵⁶, 2²⁵⁶] are scaled by a power of two
/// first, so that no squared norm over- or underflows.
const SAFE_MIN: f64 = 8.636168555094445e-78;
const SAFE_MAX: f64 = 1.157920892373162e77;

/// A column-major view of `count` columns of length `len`, column j starting at
/// `j · stride` (the singular vectors of [`svd_with`] and of [`super::linalg::svd_with`], in the
/// solver's own storage).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Columns<'a> {
    data: &'a [f64],
    stride: usize,
    len: usize,
    count: usize,
}

impl<'a> Columns<'a> {
    /// `data` holds `count` columns of length `len ≤ stride`, `stride` apart.
    pub fn new(data: &'a [f64], stride: usize, len: usize, count: usize) -> Self {
        debug_assert!(len <= stride && data.len() >= count.saturating_sub(1) * stride + len);
        Self {
            data,
            stride,
            len,
            count,
        }
    }

    /// The columns of `m`.
    pub fn of(m: &'a DMatrix<f64>) -> Self {
        Self::new(m.as_slice(), m.nrows(), m.nrows(), m.ncols())
    }

    /// Column `j`.
    pub fn col(&self, j: usize) -> &'a [f64] {
        &self.data[j * self.stride..j * self.stride + self.len]
    }

    /// The length of a column.
    pub fn nrows(&self) -> usize {
        self.len
    }

    /// The number of columns.
    pub fn ncols(&self) -> usize {
        self.count
    }

    /// A copy as a matrix.
    pub fn to_dmatrix(self) -> DMatrix<f64> {
        DMatrix::from_fn(self.len, self.count, |i, j| self.data[j * self.stride + i])
    }
}

/// True when [`super::linalg::svd`] takes the Jacobi SVD for an m×n matrix.
pub fn serves(m: usize, n: usize) -> bool {
    m.min(n) <= MAX_K && m.max(n) <= MAX_LEN && m.min(n) > 0
}

/// Thin SVD `(U m×k, σ non-increasing, V n×k)`; `None` if [`serves`] does not take
/// the matrix (empty, k > [`MAX_K`] or ℓ > [`MAX_LEN`]), it is not finite, or the
/// sweeps did not converge (never observed for finite input).
pub fn svd(a: &DMatrix<f64>) -> Option<(DMatrix<f64>, Vec<f64>, DMatrix<f64>)> {
    svd_with(a, |s, u, v| (u.to_dmatrix(), s.to_vec(), v.to_dmatrix()))
}

/// The thin SVD handed to `f` as (σ non-increasing, U's k columns, V's k columns)
/// straight from the stack storage, without allocating; `None` as for [`svd`] (then
/// `f` is not called).
pub(crate) fn svd_with<R>(
    a: &DMatrix<f64>,
    f: impl FnOnce(&[f64], Columns<'_>, Columns<'_>) -> R,
) -> Option<R> {
    by_size(a, Full(f))
}

/// The singular values of `a`, non-increasing, without the singular vectors (no
/// rotation is accumulated); `None` as for [`svd`]. The values are the same bits as
/// [`svd`]'s: the vectors being rotated see the same rotations.
pub fn singular_values(a: &DMatrix<f64>) -> Option<Vec<f64>> {
    by_size(a, Values)
}

/// What to do with a matrix, in storage of L-long vectors, at most K of them, and
/// A-long accumulated rotations (each a multiple of 4).
trait Job {
    type Out;
    fn run<const L: usize, const K: usize, const A: usize>(
        self,
        a: &DMatrix<f64>,
    ) -> Option<Self::Out>;
}

/// Runs `job` with the smallest storage that holds `a`: L ≥ ℓ, K ≥ k, A ≥ k.
fn by_size<J: Job>(a: &DMatrix<f64>, job: J) -> Option<J::Out> {
    let (m, n) = a.shape();
    let (k, len) = (m.min(n), m.max(n));
    if !serves(m, n) {
        None
    } else if len <= 4 {
        job.run::<4, 4, 4>(a)
    } else if k <= 6 && len <= 8 {
        job.run::<8, 6, 8>(a)
    } else if k <= 6 && len <= 12 {
        job.run::<12, 6, 8>(a)
    } else if k <= 6 && len <= 16 {
        job.run::<16, 6, 8>(a)
    } else if k <= 12 && len <= 16 {
        job.run::<16, 12, 12>(a)
    } else if k <= 12 && len <= 32 {
        job.run::<32, 12, 12>(a)
    } else if k <= 12 {
        job.run::<64, 12, 12>(a)
    } else if len <= 32 {
        job.run::<32, MAX_K, 20>(a)
    } else {
        job.run::<64, MAX_K, 20>(a)
    }
}

/// The singular vectors too, handed to the function.
struct Full<F>(F);

impl<R, F: FnOnce(&[f64], Columns<'_>, Columns<'_>) -> R> Job for Full<F> {
    type Out = R;
    fn run<const L: usize, const K: usize, const A: usize>(self, a: &DMatrix<f64>) -> Option<R> {
        let mut w = Work::<L, K, A>::load(a)?;
        w.converge::<true>().then(|| w.vectors(self.0))
    }
}

/// Sets the singular values at or below the roundoff floor σ₁·len·ε (sorted `s`,
/// `len` the vectors' length) to exactly 0: numerically zero, as the vectors treat
/// them (completed, not normalised), so that an exactly singular Jacobian (a
/// stretched arm) reports σ_k = 0 and an infinite condition number, not 1e17.
fn flush_zeros(s: &mut [f64], len: usize) {
    let zero = s.first().copied().unwrap_or(0.0) * (len as f64) * f64::EPSILON;
    for x in s.iter_mut().skip(1) {
        if *x <= zero {
            *x = 0.0;
        }
    }
}

/// The singular values only.
struct Values;

impl Job for Values {
    type Out = Vec<f64>;
    fn run<const L: usize, const K: usize, const A: usize>(
        self,
        a: &DMatrix<f64>,
    ) -> Option<Vec<f64>> {
        let mut w = Work::<L, K, A>::load(a)?;
        w.converge::<false>().then(|| {
            let mut s: Vec<f64> = (0..w.k).map(|i| w.norm2[i].sqrt() * w.unscale).collect();
            s.sort_by(|x, y| y.total_cmp(x));
            flush_zeros(&mut s, w.len);
            s
        })
    }
}

/// The k vectors being orthogonalised, their tracked squared norms and the
/// accumulated rotations.
struct Work<const L: usize, const K: usize, const A: usize> {
    k: usize,
    len: usize,
    /// m ≤ n: the vectors are the rows of A.
    wide: bool,
    b: [[f64; L]; K],
    norm2: [f64; K],
    /// Row i: column i of the k×k product of the rotations (starts as the identity).
    acc: [[f64; A]; K],
    /// The power of two that undoes the scaling of the input.
    unscale: f64,
}

impl<const L: usize, const K: usize, const A: usize> Work<L, K, A> {
    /// Copies `a` in (scaled by a power of two if its magnitude is extreme); `None` if
    /// it has a non-finite entry.
    #[inline(always)]
    fn load(a: &DMatrix<f64>) -> Option<Self> {
        let (m, n) = a.shape();
        let wide = m <= n;
        let (k, len) = if wide { (m, n) } else { (n, m) };
        debug_assert!(k <= K && k <= A && len <= L);
        let mut w = Work {
            k,
            len,
            wide,
            b: [[0.0; L]; K],
            norm2: [0.0; K],
            acc: [[0.0; A]; K],
            unscale: 1.0,
        };
        let mut amax = 0.0f64;
        // Column-major: A(i, j) = s[j m + i].
        let s = a.as_slice();
        for j in 0..n {
            for i in 0..m {
                let x = s[j * m + i];
                amax = amax.max(x.abs());
                if wide {
                    w.b[i][j] = x;
                } else {
                    w.b[j][i] = x;
                }
            }
        }
        if !s.iter().all(|x| x.is_finite()) {
            return None;
        }
        if amax > 0.0 && !(SAFE_MIN..=SAFE_MAX).contains(&amax) {
            // 2^e ≤ amax < 2^(e+1); scale by 2^-e (exact: a power of two), e clamped
            // so that both factors are finite.
            let e = (amax.log2().floor() as i32).clamp(-1000, 1000);
            let (scale, unscale) = (2f64.powi(-e), 2f64.powi(e));
            w.b.iter_mut().flatten().for_each(|x| *x *= scale);
            w.unscale = unscale;
        }
        for (i, row) in w.acc.iter_mut().enumerate().take(k) {
            row[i] = 1.0;
        }
        Some(w)
    }

    /// Sweeps until a sweep rotates nothing; false if that takes over `MAX_SWEEPS`.
    /// With `VECTORS` the rotations are accumulated in `acc`.
    #[inline(always)]
    #[allow(unsafe_code)] // the one kind of unsafe here: calling an AVX2 function after checking for AVX2
    fn converge<const VECTORS: bool>(&mut self) -> bool {
        #[cfg(target_arch = "x86_64")]
        if crate::math::lanes::has_avx2() {
            // SAFETY: the CPU has AVX2 (checked just above).
            return unsafe { self.converge_avx2::<VECTORS>() };
        }
        self.sweeps::<VECTORS>()
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn converge_avx2<const VECTORS: bool>(&mut self) -> bool {
        self.sweeps::<VECTORS>()
    }

    #[inline(always)]
    fn sweeps<const VECTORS: bool>(&mut self) -> bool {
        let k = self.k;
        let sched = &SCHEDULES[k];
        for _ in 0..MAX_SWEEPS {
            for i in 0..k {
                self.norm2[i] = dot(&self.b[i], &self.b[i]);
            }
            let mut rotated = false;
            for r in 0..sched.rounds {
                let pairs = &sched.pairs[sched.start[r] as usize..sched.start[r + 1] as usize];
                for &(p, q) in pairs {
                    let (p, q) = (p as usize, q as usize);
                    rotated |= self.pair::<VECTORS>(p, q);
                }
            }
            if !rotated {
                return true;
            }
        }
        false
    }

    /// Orthogonalises vectors p < q unless they already are; true if it rotated.
    #[inline(always)]
    fn pair<const VECTORS: bool>(&mut self, p: usize, q: usize) -> bool {
        let g = dot(&self.b[p], &self.b[q]);
        let (ap, aq) = (self.norm2[p], self.norm2[q]);
        if g * g <= TOL2 * ap * aq {
            return false;
        }
        // t = tan θ, the smaller root of t² + 2ζt − 1 = 0, ζ = (aq − ap) / 2g.
        let d = aq - ap;
        let (c, s, t) = if d.abs() >= SMALL_ANGLE * g.abs() {
            // |ζ| ≥ 2²⁷: √(1 + ζ²) rounds to |ζ| and 1 + t² to 1, so the general form
            // below would give t = 1/2ζ, c = 1 (to within an ulp): one division.
            let t = g / d;
            (1.0, t, t)
        } else {
            let g2 = 2.0 * g;
            let r = (d * d + g2 * g2).sqrt();
            if r > 1e-150 {
                // With r = √(d² + 4γ²) and w = |d| + r: t = sign(d) 2γ / w is
                // sign(ζ) / (|ζ| + √(1 + ζ²)), and 1 + t² = 2r / w, so c = w / √(2rw) and
                // s = sign(d) 2γ / √(2rw): two square roots and one division in a row
                // (t's division is off that path).
                let w = d.abs() + r;
                let h = 1.0 / ((2.0 * r) * w).sqrt();
                let sg = d.signum() * g2;
                (w * h, sg * h, sg / w)
            } else {
                // Vectors too small for the form above (d² and g² may underflow).
                let zeta = d / g2;
                let t = zeta.signum() / (zeta.abs() + (1.0 + zeta * zeta).sqrt());
                let c = 1.0 / (1.0 + t * t).sqrt();
                (c, c * t, t)
            }
        };
        let (lo, hi) = self.b.split_at_mut(q);
        rotate(&mut lo[p], &mut hi[0], c, s);
        if VECTORS {
            let (lo, hi) = self.acc.split_at_mut(q);
            rotate(&mut lo[p], &mut hi[0], c, s);
        }
        let tg = t * g;
        let (np, nq) = (ap - tg, aq + tg);
        self.norm2[p] = if np < ap * RECOMPUTE_BELOW {
            dot(&self.b[p], &self.b[p])
        } else {
            np
        };
        self.norm2[q] = if nq < aq * RECOMPUTE_BELOW {
            dot(&self.b[q], &self.b[q])
        } else {
            nq
        };
        true
    }

    /// The thin SVD of the converged vectors, sorted, normalised and completed, handed
    /// to `f`.
    fn vectors<R>(&self, f: impl FnOnce(&[f64], Columns<'_>, Columns<'_>) -> R) -> R {
        let (k, len) = (self.k, self.len);
        let norms: [f64; K] = std::array::from_fn(|i| self.norm2[i].sqrt());
        let mut order: [usize; K] = std::array::from_fn(|i| i);
        order[..k].sort_by(|&x, &y| norms[y].total_cmp(&norms[x]));
        let mut s: [f64; K] = std::array::from_fn(|j| norms[order[j]] * self.unscale);
        flush_zeros(&mut s[..k], len);
        // The k×k rotation part and the normalised long vectors, in that order.
        let short: [[f64; A]; K] = std::array::from_fn(|j| self.acc[order[j]]);
        let mut long = [[0.0; L]; K];
        let zero = norms[order[0]] * (len as f64) * f64::EPSILON;
        for j in 0..k {
            let sj = norms[order[j]];
            if sj > zero && sj > 0.0 {
                let inv = 1.0 / sj;
                long[j] = self.b[order[j]].map(|x| x * inv);
            } else {
                complete(&mut long, len, j);
            }
        }
        let short = Columns::new(short.as_flattened(), A, k, k);
        let long = Columns::new(long.as_flattened(), L, len, k);
        if self.wide {
            f(&s[..k], short, long)
        } else {
            f(&s[..k], long, short)
        }
    }
}

/// ⟨x, y⟩ with four partial sums (lane l sums the entries ≡ l mod 4), added as
/// (s₀ + s₂) + (s₁ + s₃): the same bits whether the lanes are one AVX2 register or
/// two SSE2 ones. `L` is a multiple of 4.
#[inline(always)]
fn dot<const L: usize>(x: &[f64; L], y: &[f64; L]) -> f64 {
    let mut acc = [0.0f64; 4];
    for (cx, cy) in x.chunks_exact(4).zip(y.chunks_exact(4)) {
        for l in 0..4 {
            acc[l] += cx[l] * cy[l];
        }
    }
    (acc[0] + acc[2]) + (acc[1] + acc[3])
}

/// (x, y) ← (c x − s y, s x + c y).
#[inline(always)]
fn rotate<const N: usize>(x: &mut [f64; N], y: &mut [f64; N], c: f64, s: f64) {
    for (a, b) in x.iter_mut().zip(y.iter_mut()) {
        let (u, w) = (*a, *b);
        *a = c * u - s * w;
        *b = s * u + c * w;
    }
}

/// A round-robin ordering of the k(k − 1)/2 pairs of k vectors.
struct Schedule {
    /// Pairs (p, q), p < q, round after round.
    pairs: [(u8, u8); MAX_K * (MAX_K - 1) / 2],
    /// Round r is `pairs[start[r]..start[r + 1]]`.
    start: [u16; MAX_K + 1],
    rounds: usize,
}

/// The schedule of every k ≤ `MAX_K`.
static SCHEDULES: [Schedule; MAX_K + 1] = {
    let mut all = [const {
        Schedule {
            pairs: [(0, 0); MAX_K * (MAX_K - 1) / 2],
            start: [0; MAX_K + 1],
            rounds: 0,
        }
    }; MAX_K + 1];
    let mut k = 0;
    while k <= MAX_K {
        all[k] = round_robin(k);
        k += 1;
    }
    all
};

/// The circle method: with k rounded up to an even `e`, vector 0 stays put and the
/// others move one place per round; round r pairs the places i and e − 1 − i. A pair
/// with the phantom vector (k odd) is dropped.
const fn round_robin(k: usize) -> Schedule {
    let mut s = Schedule {
        pairs: [(0, 0); MAX_K * (MAX_K - 1) / 2],
        start: [0; MAX_K + 1],
        rounds: 0,
    };
    if k < 2 {
        return s;
    }
    let e = k + k % 2;
    let mut place = [0usize; MAX_K + 1];
    let mut i = 0;
    while i < e {
        place[i] = i;
        i += 1;
    }
    let mut n = 0;
    let mut r = 0;
    while r < e - 1 {
        s.start[r] = n as u16;
        let mut i = 0;
        while i < e / 2 {
            let (x, y) = (place[i], place[e - 1 - i]);
            if x < k && y < k {
                s.pairs[n] = if x < y {
                    (x as u8, y as u8)
                } else {
                    (y as u8, x as u8)
                };
                n += 1;
            }
            i += 1;
        }
        // Rotate places 1..e by one.
        let last = place[e - 1];
        let mut j = e - 1;
        while j > 1 {
            place[j] = place[j - 1];
            j -= 1;
        }
        place[1] = last;
        r += 1;
    }
    s.start[e - 1] = n as u16;
    s.rounds = e - 1;
    s
}

/// Sets `cols[j]` (of a numerically zero singular value) to a unit vector of length
/// `len` orthogonal to `cols[..j]`: the basis vector with the largest residual after
/// two Gram–Schmidt passes.
fn complete<const L: usize>(cols: &mut [[f64; L]], len: usize, j: usize) {
    let (done, rest) = cols.split_at_mut(j);
    let mut best = [0.0; L];
    let mut best_norm = -1.0;
    for e in 0..len {
        let mut x = [0.0; L];
        x[e] = 1.0;
        for _ in 0..2 {
            for c in done.iter() {
                let d = dot(c, &x);
                x.iter_mut().zip(c).for_each(|(xi, ci)| *xi -= d * ci);
            }
        }
        let nrm = dot(&x, &x).sqrt();
        if nrm > best_norm {
            best_norm = nrm;
            best = x;
        }
        if nrm > 0.7 {
            break;
        }
    }
    if best_norm > 0.0 {
        best.iter_mut().for_each(|x| *x /= best_norm);
    }
    rest[0] = best;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_robin_covers_every_pair_once_in_disjoint_rounds() {
        for (k, s) in SCHEDULES.iter().enumerate() {
            let mut seen = vec![vec![0; k]; k];
            for r in 0..s.rounds {
                let round = &s.pairs[s.start[r] as usize..s.start[r + 1] as usize];
                let mut used = vec![false; k];
                for &(p, q) in round {
                    let (p, q) = (p as usize, q as usize);
                    assert!(p < q && q < k);
                    assert!(!used[p] && !used[q], "k = {k}: a round reuses a vector");
                    used[p] = true;
                    used[q] = true;
                    seen[p][q] += 1;
                }
            }
            for (p, row) in seen.iter().enumerate() {
                for (q, &times) in row.iter().enumerate().skip(p + 1) {
                    assert_eq!(times, 1, "k = {k}: pair ({p}, {q})");
                }
            }
        }
    }
}
