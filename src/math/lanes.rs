//! Lanes: the same arithmetic on one value ([`f64`]) or on four at once ([`F4`]),
//! and a sin/cos that runs on four lanes.
//!
//! The kinematics kernels ([`crate::algo::fk`], [`crate::algo::jacobian`]) are written once over
//! [`Real`] and instantiated for `f64` (one configuration) and for [`F4`] (four
//! configurations side by side, structure of arrays). Each lane of an `F4` operation
//! is exactly the IEEE operation its `f64` instantiation performs, in the same order
//! (no fused multiply-add anywhere: Rust never contracts `a * b + c`), so a batch
//! computed four at a time is bit-identical to the configurations computed one by
//! one, on every CPU, whether or not the `F4` code runs on AVX2 registers.
//!
//! [`sin_cos4`] is the reason the lanes pay: `f64::sin_cos` is two libm calls of
//! ~15 ns, about half of a scalar FK. It is a Cody–Waite reduction by π/2 (three
//! parts) and the fdlibm kernels on |r| ≤ π/4 (errors below 1 ulp there), with the
//! quadrant taken from the rounding trick's mantissa bits — no branches, no table,
//! vectorisable. Lanes with |x| > [`SIN_COS_FAST_LIMIT`] take `f64::sin_cos`.

// The constants are fdlibm's published decimal values, which round to the intended doubles.
#![allow(clippy::excessive_precision)]

use std::ops::{Add, Mul, Neg, Sub};

/// The arithmetic the kernels need, on one or several lanes.
pub(crate) trait Real:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Neg<Output = Self>
{
    /// Every lane = `v`.
    fn splat(v: f64) -> Self;
}

impl Real for f64 {
    #[inline(always)]
    fn splat(v: f64) -> Self {
        v
    }
}

/// Number of lanes of [`F4`].
pub(crate) const LANES: usize = 4;

/// Four `f64` lanes with element-wise arithmetic (one AVX2 register, two SSE2 ones).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[repr(C, align(32))]
pub(crate) struct F4(pub [f64; LANES]);

macro_rules! lanewise {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for F4 {
            type Output = F4;
            #[inline(always)]
            fn $f(self, o: F4) -> F4 {
                let (a, b) = (self.0, o.0);
                F4([a[0] $op b[0], a[1] $op b[1], a[2] $op b[2], a[3] $op b[3]])
            }
        }
    };
}
lanewise!(Add, add, +);
lanewise!(Sub, sub, -);
lanewise!(Mul, mul, *);

impl Neg for F4 {
    type Output = F4;
    #[inline(always)]
    fn neg(self) -> F4 {
        let a = self.0;
        F4([-a[0], -a[1], -a[2], -a[3]])
    }
}

impl Real for F4 {
    #[inline(always)]
    fn splat(v: f64) -> Self {
        F4([v; LANES])
    }
}

/// The 4×4 transpose: lane k of result i is lane i of `a[k]` (configuration i's
/// values of four quantities, to store them side by side).
#[inline(always)]
pub(crate) fn transpose4(a: [F4; 4]) -> [F4; 4] {
    // Written as AVX's unpack-then-swap-halves, which the compiler turns into four
    // shuffles and four lane moves.
    let [x, y, z, w] = a.map(|v| v.0);
    let lo_xy = [x[0], y[0], x[2], y[2]];
    let hi_xy = [x[1], y[1], x[3], y[3]];
    let lo_zw = [z[0], w[0], z[2], w[2]];
    let hi_zw = [z[1], w[1], z[3], w[3]];
    [
        F4([lo_xy[0], lo_xy[1], lo_zw[0], lo_zw[1]]),
        F4([hi_xy[0], hi_xy[1], hi_zw[0], hi_zw[1]]),
        F4([lo_xy[2], lo_xy[3], lo_zw[2], lo_zw[3]]),
        F4([hi_xy[2], hi_xy[3], hi_zw[2], hi_zw[3]]),
    ]
}

/// Above this magnitude a lane's sin/cos comes from `f64::sin_cos` (the three-part
/// reduction is exact while |x·2/π| < 2²⁰; the limit keeps a wide margin).
pub(crate) const SIN_COS_FAST_LIMIT: f64 = 1.0e5;

// π/2 in three parts (fdlibm's pio2_1, pio2_2, pio2_2t): the first two have 33
// significant bits, so n·P1 and n·P2 are exact for |n| < 2²⁰.
const PIO2_1: f64 = 1.570_796_326_734_125_614_17e+00;
const PIO2_2: f64 = 6.077_100_506_303_965_976_60e-11;
const PIO2_2T: f64 = 2.022_266_248_795_950_631_54e-21;
const TWO_OVER_PI: f64 = std::f64::consts::FRAC_2_PI;
/// 1.5·2⁵²: `x + ROUND - ROUND` rounds x to the nearest integer (ties to even) for
/// |x| < 2⁵¹, and the low mantissa bits of `x + ROUND` are that integer mod 2⁵¹.
const ROUND: f64 = 6_755_399_441_055_744.0;

// fdlibm __kernel_sin and __kernel_cos on [-π/4, π/4].
const S1: f64 = -1.666_666_666_666_663_243_48e-01;
const S2: f64 = 8.333_333_333_322_489_461_24e-03;
const S3: f64 = -1.984_126_982_985_794_931_34e-04;
const S4: f64 = 2.755_731_370_707_006_767_89e-06;
const S5: f64 = -2.505_076_025_340_686_341_95e-08;
const S6: f64 = 1.589_690_995_211_550_102_21e-10;
const C1: f64 = 4.166_666_666_666_660_190_37e-02;
const C2: f64 = -1.388_888_888_887_410_957_49e-03;
const C3: f64 = 2.480_158_728_947_672_941_78e-05;
const C4: f64 = -2.755_731_435_139_066_330_35e-07;
const C5: f64 = 2.087_572_321_298_174_827_90e-09;
const C6: f64 = -1.135_964_755_778_819_482_65e-11;

/// `(sin x, cos x)` of four lanes. Max error ~1 ulp (tested against libm); lanes
/// with |x| > [`SIN_COS_FAST_LIMIT`] (or NaN) are computed by `f64::sin_cos`.
#[inline(always)]
pub(crate) fn sin_cos4(x: F4) -> (F4, F4) {
    let xs = x.0;
    let t = x * F4::splat(TWO_OVER_PI) + F4::splat(ROUND);
    let n = t - F4::splat(ROUND);
    let r = ((x - n * F4::splat(PIO2_1)) - n * F4::splat(PIO2_2)) - n * F4::splat(PIO2_2T);
    let z = r * r;
    // sin r = r + r³ (S1 + z (S2 + z (S3 + ...)))
    let ps = F4::splat(S2)
        + z * (F4::splat(S3) + z * (F4::splat(S4) + z * (F4::splat(S5) + z * F4::splat(S6))));
    let sin_r = r + (z * r) * (F4::splat(S1) + z * ps);
    // cos r = w + (((1 − w) − z/2) + z·p), w = 1 − z/2
    let pc = z
        * (F4::splat(C1)
            + z * (F4::splat(C2)
                + z * (F4::splat(C3)
                    + z * (F4::splat(C4) + z * (F4::splat(C5) + z * F4::splat(C6))))));
    let hz = F4::splat(0.5) * z;
    let w = F4::splat(1.0) - hz;
    let cos_r = w + (((F4::splat(1.0) - w) - hz) + z * pc);
    // Quadrant n mod 4 (low bits of t): odd swaps sin r and cos r; sin changes sign
    // in quadrants 2, 3, cos in 1, 2. Written as lane-wise integer operations so that
    // the whole function stays in vector registers.
    let (sb, cb, tb) = (bits(sin_r), bits(cos_r), bits(t));
    let mut s = [0u64; LANES];
    let mut c = [0u64; LANES];
    for i in 0..LANES {
        let q = tb[i];
        let swap = 0u64.wrapping_sub(q & 1);
        s[i] = ((sb[i] & !swap) | (cb[i] & swap)) ^ ((q & 2) << 62);
        c[i] = ((cb[i] & !swap) | (sb[i] & swap)) ^ ((q.wrapping_add(1) & 2) << 62);
    }
    let (s, c) = (F4(s.map(f64::from_bits)), F4(c.map(f64::from_bits)));
    // Not `abs() > LIMIT`: a NaN lane must take the libm path too. Four compares and
    // one branch here; the rare slow lanes are fixed out of line (keeping the
    // arrays in registers on the fast path).
    let fast = |v: f64| v.abs() <= SIN_COS_FAST_LIMIT;
    if fast(xs[0]) & fast(xs[1]) & fast(xs[2]) & fast(xs[3]) {
        (s, c)
    } else {
        libm_lanes(x, s, c)
    }
}

/// [`sin_cos4`]'s lanes beyond [`SIN_COS_FAST_LIMIT`] (or NaN) replaced by libm's.
#[cold]
#[inline(never)]
fn libm_lanes(x: F4, mut s: F4, mut c: F4) -> (F4, F4) {
    for i in 0..LANES {
        let fast = x.0[i].abs() <= SIN_COS_FAST_LIMIT;
        if !fast {
            (s.0[i], c.0[i]) = x.0[i].sin_cos();
        }
    }
    (s, c)
}

#[inline(always)]
fn bits(x: F4) -> [u64; LANES] {
    x.0.map(f64::to_bits)
}

/// `(sin x, cos x)` of one value, by the same arithmetic as a lane of [`sin_cos4`]
/// (bit-identical to it): the tests' scalar view of the kernel.
#[cfg(test)]
fn sin_cos(x: f64) -> (f64, f64) {
    let (s, c) = sin_cos4(F4::splat(x));
    (s.0[0], c.0[0])
}

/// Whether this CPU runs the AVX2 instantiations of the lane kernels (checked once;
/// the answer is cached by the standard library).
#[inline]
pub(crate) fn has_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Distance in units in the last place between two finite doubles.
    fn ulps(a: f64, b: f64) -> u64 {
        let key = |x: f64| {
            let i = x.to_bits() as i64;
            if i < 0 { i64::MIN - i } else { i }
        };
        key(a).abs_diff(key(b))
    }

    fn check(x: f64) -> (u64, f64) {
        let (s, c) = sin_cos(x);
        let (es, ec) = x.sin_cos();
        // Near a zero of sin or cos the result is tiny; compare absolutely there.
        let abs = (s - es).abs().max((c - ec).abs());
        let u = if es.abs() > 1e-3 && ec.abs() > 1e-3 {
            ulps(s, es).max(ulps(c, ec))
        } else {
            0
        };
        (u, abs)
    }

    #[test]
    fn agrees_with_libm_to_about_one_ulp() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let (mut worst_ulp, mut worst_abs) = (0, 0.0f64);
        for range in [1.0, 4.0, 10.0, 100.0, 1e4, SIN_COS_FAST_LIMIT] {
            for _ in 0..50_000 {
                let x: f64 = rng.random_range(-range..range);
                let (u, a) = check(x);
                worst_ulp = worst_ulp.max(u);
                worst_abs = worst_abs.max(a);
            }
        }
        assert!(worst_ulp <= 2, "{worst_ulp} ulp");
        assert!(worst_abs <= 2.3e-16, "{worst_abs:e}");
    }

    #[test]
    fn exact_at_special_points_and_quadrants() {
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        // (sin(−0) is +0 here, −0 in libm: the sign of a zero angle's sine is not kept.)
        assert_eq!(sin_cos(-0.0), (0.0, 1.0));
        for k in -40..=40 {
            let x = f64::from(k) * std::f64::consts::FRAC_PI_2;
            let (s, c) = sin_cos(x);
            let (es, ec) = x.sin_cos();
            assert!((s - es).abs() < 1e-15 && (c - ec).abs() < 1e-15, "{x}");
            // Just around the quadrant boundaries.
            for d in [-1e-12, 1e-12, -1e-3, 1e-3] {
                let (u, a) = check(x + d);
                assert!(u <= 2 && a < 2.3e-16, "{} {u} {a:e}", x + d);
            }
        }
    }

    #[test]
    fn large_and_non_finite_lanes_take_libm() {
        let xs = F4([1e6, -3e8, 0.5, f64::NAN]);
        let (s, c) = sin_cos4(xs);
        for i in 0..3 {
            assert_eq!((s.0[i], c.0[i]), xs.0[i].sin_cos());
        }
        assert!(s.0[3].is_nan() && c.0[3].is_nan());
    }

    #[test]
    fn reduction_constants_have_33_bits() {
        // n·P1 and n·P2 exact for |n| < 2²⁰: at most 33 significant bits each.
        for p in [PIO2_1, PIO2_2] {
            assert_eq!(p.to_bits() & ((1 << 20) - 1), 0, "{p:e}");
        }
        let sum = PIO2_1 + (PIO2_2 + PIO2_2T);
        assert_eq!(sum, std::f64::consts::FRAC_PI_2);
    }

    #[test]
    fn lanes_are_independent() {
        let xs = [0.3, -2.0, 7.5, 1e6];
        let (s, c) = sin_cos4(F4(xs));
        for (i, &x) in xs.iter().enumerate() {
            assert_eq!((s.0[i], c.0[i]), sin_cos(x));
        }
    }
}
