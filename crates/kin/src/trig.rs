//! A sine-and-cosine that inlines: the hot paths (FK of the closed-form arms
//! and of serial chains) need several per call, and the libm call, not the
//! arithmetic, dominated them.
//!
//! Range reduction by π/2 in three parts (Cody–Waite, constants from fdlibm's
//! `__ieee754_rem_pio2`), then fdlibm's `__kernel_sin` / `__kernel_cos`
//! minimax polynomials on [−π/4, π/4]. Within 1e-5 of zero… 1e5 rad the result
//! is within a couple of ulps of the correctly rounded value (tested below
//! against `f64::sin_cos`); outside that range, and for NaN or infinity, it
//! defers to `f64::sin_cos`. `atan2` is fdlibm's `atan` kernel likewise.
//!
//! The lanes run four at a time in a [`Lanes`] value, with selects instead
//! of branches: two SSE2 registers on the baseline path, one AVX register on
//! the AVX2 path that `simd` chooses at run time (the [`Level`] argument).
//! Every lane does the same IEEE operations in the same order as a scalar
//! loop would, so the results do not depend on the lane count, the path or
//! the target (no fused multiply-adds).

// The constants are fdlibm's, digit for digit.
#![allow(clippy::excessive_precision)]

use crate::simd::{Lanes, Level};

/// Largest |x| reduced here; beyond it the three-part reduction loses digits.
const REDUCE_LIMIT: f64 = 1e5;

const FRAC_2_PI: f64 = std::f64::consts::FRAC_2_PI;
const ROUNDER: f64 = 6_755_399_441_055_744.0;
const PIO2_1: f64 = 1.570_796_326_734_125_614_17e+00;
const PIO2_2: f64 = 6.077_100_506_303_965_976_60e-11;
const PIO2_3: f64 = 2.022_266_248_711_166_455_80e-21;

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

/// Whether [`sin_cos_n`] works `x` out in its SIMD lanes (true for |x| under
/// 1e5 rad); a call with any other lane goes to `f64::sin_cos` whole.
#[inline(always)]
pub(crate) fn reduced_in_lanes(x: f64) -> bool {
    x.abs() < REDUCE_LIMIT
}

/// `(sin x, cos x)`.
#[inline(always)]
pub(crate) fn sin_cos<S: Level>(simd: S, x: f64) -> (f64, f64) {
    let (s, c) = sin_cos_n(simd, [x]);
    (s[0], c[0])
}

/// `(sin x, cos x)` of every lane, four lanes at a time in SIMD registers.
#[inline(always)]
pub(crate) fn sin_cos_n<S: Level, const N: usize>(simd: S, x: [f64; N]) -> ([f64; N], [f64; N]) {
    let mut sin = [0.0; N];
    let mut cos = [0.0; N];
    if !x.iter().all(|v| reduced_in_lanes(*v)) {
        for i in 0..N {
            (sin[i], cos[i]) = x[i].sin_cos();
        }
        return (sin, cos);
    }
    for at in (0..N).step_by(LANES) {
        let (s, c) = sin_cos_x4(lanes(simd, &x, at));
        store(&mut sin, at, s);
        store(&mut cos, at, c);
    }
    (sin, cos)
}

/// `atan2(y[i], x[i])` of every lane, four lanes at a time in SIMD registers.
///
/// fdlibm's `atan` polynomial and reduction on [0, 1] (after swapping so that
/// the ratio is at most 1), then the octant fix-up; NaN and infinite inputs
/// go to `f64::atan2`.
#[inline(always)]
pub(crate) fn atan2_n<S: Level, const N: usize>(simd: S, y: [f64; N], x: [f64; N]) -> [f64; N] {
    let mut out = [0.0; N];
    if !(y.iter().chain(x.iter()).all(|v| v.is_finite())) {
        for i in 0..N {
            out[i] = y[i].atan2(x[i]);
        }
        return out;
    }
    for at in (0..N).step_by(LANES) {
        store(
            &mut out,
            at,
            atan2_x4(lanes(simd, &y, at), lanes(simd, &x, at)),
        );
    }
    out
}

/// Lanes per SIMD value: one AVX register, or two SSE2 ones on the baseline
/// x86-64 target.
const LANES: usize = 4;

/// Lanes `at..at + 4` of `v`, zero past its end.
#[inline(always)]
fn lanes<S: Level, const N: usize>(simd: S, v: &[f64; N], at: usize) -> S::F {
    let mut l = [0.0; LANES];
    let n = LANES.min(N - at);
    l[..n].copy_from_slice(&v[at..at + n]);
    simd.lanes(l)
}

/// Writes the lanes of `v` that fall inside `out`, from `at`.
#[inline(always)]
fn store<L: Lanes, const N: usize>(out: &mut [f64; N], at: usize, v: L) {
    let n = LANES.min(N - at);
    out[at..at + n].copy_from_slice(&v.to_array()[..n]);
}

/// Bit `bit` of each lane of `v`, moved to the sign bit (the others clear).
///
/// Shifts and masks only: baseline x86-64 (SSE2) has no 64-bit integer
/// comparison, and `wide` does one lane at a time there.
#[inline(always)]
fn bit_as_sign<L: Lanes>(like: L, v: L::Bits, bit: u32) -> L {
    L::from_bits((v << (63 - bit)) & like.splat_bits(SIGN))
}

/// The sign bit of an `f64`.
const SIGN: u64 = 1 << 63;

/// `(sin x, cos x)` of four lanes with |x| < [`REDUCE_LIMIT`].
#[inline(always)]
pub(crate) fn sin_cos_x4<L: Lanes>(x: L) -> (L, L) {
    let sp = |v| x.splat(v);
    // Round to nearest by the 1.5·2⁵² trick (no rounding instruction on
    // baseline x86-64); the quadrant is then in the low bits of `t`.
    let t = x * sp(FRAC_2_PI) + sp(ROUNDER);
    let k = t - sp(ROUNDER);
    let r = ((x - k * sp(PIO2_1)) - k * sp(PIO2_2)) - k * sp(PIO2_3);
    let z = r * r;
    // Estrin's scheme: the same polynomials with a shorter dependency chain than Horner's.
    let z2 = z * z;
    let z4 = z2 * z2;
    let ps = (sp(S1) + z * sp(S2)) + z2 * (sp(S3) + z * sp(S4)) + z4 * (sp(S5) + z * sp(S6));
    let pc = (sp(C1) + z * sp(C2)) + z2 * (sp(C3) + z * sp(C4)) + z4 * (sp(C5) + z * sp(C6));
    let s = r + r * z * ps;
    let hz = sp(0.5) * z;
    let w = sp(1.0) - hz;
    let c = w + (((sp(1.0) - w) - hz) + z2 * pc);
    // Quadrant q = the low two bits of t. 1 or 3 (bit 0): swap; 2 or 3
    // (bit 1): sine negated; 1 or 2 (bit 1 of q + 1): cosine negated. The
    // swap's lane mask is a float comparison: bit 0 as the sign of ±1.
    let q = t.to_bits();
    let swap = (bit_as_sign(x, q, 0) | sp(1.0)).simd_lt(sp(0.0));
    let (s0, c0) = (swap.select(c, s), swap.select(s, c));
    let sin = s0 ^ bit_as_sign(x, q, 1);
    let cos = c0 ^ bit_as_sign(x, q + x.splat_bits(1), 1);
    (sin, cos)
}

/// `atan2(y, x)` of four lanes of finite values.
#[inline(always)]
pub(crate) fn atan2_x4<L: Lanes>(y: L, x: L) -> L {
    let sp = |v| x.splat(v);
    let (ax, ay) = (x.abs(), y.abs());
    let swap = ay.simd_gt(ax);
    // The inputs are finite, so min and max are the swap without selects.
    let (num, den) = (ax.fast_min(ay), ax.fast_max(ay));
    // t = num / den ∈ [0, 1], reduced around 0, 1/2 or 1 as fdlibm does
    // (u = t, (2t − 1)/(2 + t) or (t − 1)/(t + 1)), but in one division
    // from num and den and without branches:
    // u = (a·num − b·den) / (c·num + d·den). The thresholds 7/16 and 11/16
    // scale den exactly, and within each band the numerator is exact
    // (Sterbenz), so u carries at most the denominator's rounding and the
    // division's.
    // (Both zero is t = 0: atan2(±0, ±0) is 0 or π with y's sign.)
    let some = den.simd_gt(sp(0.0));
    let mid = some & num.simd_ge(sp(0.4375) * den);
    let high = some & num.simd_ge(sp(0.6875) * den);
    // `high` lies inside `mid`, so this is the middle band alone.
    let mid_only = mid ^ high;
    // a, b, c, d are 0, 1 or 2 and the products exact, so masks and
    // additions give the same bits as the multiplies (low: 1, 0, 0, 1;
    // middle: 2, 1, 1, 2; high: 1, 1, 1, 1), with no selects.
    let numer = (num + (num & mid_only)) - (den & mid);
    let de = (den + (den & mid_only)) + (num & mid);
    // (0/0 is NaN, its lanes masked to +0.)
    let u = (numer / de) & some;
    // atan of the band's centre (hi + lo): 0, atan(1/2) or π/4.
    let hi = (sp(ATAN_HALF_HI) & mid_only) | (sp(ATAN_ONE_HI) & high);
    let lo = (sp(ATAN_HALF_LO) & mid_only) | (sp(ATAN_ONE_LO) & high);
    let z = u * u;
    let w = z * z;
    let at = |i: usize| sp(AT[i]);
    // fdlibm's two polynomials in w = u⁴ (even and odd coefficients), by
    // Estrin's scheme: three levels of multiplies instead of Horner's five,
    // which sit on the whole solve's dependency chain in the closed-form IK.
    let w2 = w * w;
    let w4 = w2 * w2;
    let s1 = z * ((at(0) + w * at(2)) + w2 * (at(4) + w * at(6)) + w4 * (at(8) + w * at(10)));
    let s2 = w * ((at(1) + w * at(3)) + w2 * (at(5) + w * at(7)) + w4 * at(9));
    let atan_t = hi - ((u * (s1 + s2) - lo) - u);
    // The octant: r = base ± atan t, with base (hi + lo) and sign
    //   x ≥ 0, not swapped: 0 + atan t;    x ≥ 0, swapped: π/2 − atan t;
    //   x < 0, not swapped: π − atan t;    x < 0, swapped: π/2 + atan t.
    // One addition of the low part and one of the high part, worked out
    // beside the polynomial (fdlibm's two steps give the same bits in all
    // but the last case, where it rounds two times fewer).
    let neg = x.is_sign_negative();
    let base_hi = swap.select(sp(PIO2_HI), sp(PI_HI) & neg);
    let base_lo = swap.select(sp(PIO2_LO), sp(PI_LO) & neg);
    let flip = (swap ^ neg) & sp(-0.0);
    let r = base_hi + ((atan_t ^ flip) + base_lo);
    // r ≥ 0 (its sign bit clear): y's sign bit, or'ed in, is copysign.
    r | (y & sp(-0.0))
}

const AT: [f64; 11] = [
    3.333_333_333_333_293_180_27e-01,
    -1.999_999_999_987_648_324_76e-01,
    1.428_571_427_250_346_637_11e-01,
    -1.111_111_040_546_235_578_80e-01,
    9.090_887_133_436_506_561_96e-02,
    -7.691_876_205_044_829_994_95e-02,
    6.661_073_137_387_531_206_69e-02,
    -5.833_570_133_790_573_486_45e-02,
    4.976_877_994_615_932_360_17e-02,
    -3.653_157_274_421_691_552_70e-02,
    1.628_582_011_536_578_236_23e-02,
];
const ATAN_HALF_HI: f64 = 4.636_476_090_008_060_935_15e-01;
const ATAN_HALF_LO: f64 = 2.269_877_745_296_168_709_24e-17;
const ATAN_ONE_HI: f64 = std::f64::consts::FRAC_PI_4;
const ATAN_ONE_LO: f64 = 3.061_616_997_868_383_017_93e-17;
const PIO2_HI: f64 = std::f64::consts::FRAC_PI_2;
const PIO2_LO: f64 = 6.123_233_995_736_766_035_87e-17;
const PI_HI: f64 = std::f64::consts::PI;
const PI_LO: f64 = 1.224_646_799_147_353_177_2e-16;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simd::Base;

    /// A xorshift generator of uniform numbers in [0, 1) from `seed`.
    fn uniform(seed: u64) -> impl FnMut() -> f64 {
        let mut state = seed;
        move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    fn ulps(a: f64, b: f64) -> f64 {
        if a == b {
            return 0.0;
        }
        let scale = f64::EPSILON * a.abs().max(b.abs()).max(f64::MIN_POSITIVE);
        (a - b).abs() / scale
    }

    #[test]
    fn agrees_with_std_to_a_few_ulps() {
        let mut worst_abs: f64 = 0.0;
        let mut x = -60.0;
        while x < 60.0 {
            let (s, c) = sin_cos(Base, x);
            let (es, ec) = x.sin_cos();
            worst_abs = worst_abs.max((s - es).abs()).max((c - ec).abs());
            x += 0.000_731;
        }
        assert!(
            worst_abs <= 2.0 * f64::EPSILON,
            "worst absolute error {worst_abs:e}"
        );
        for x in [1e-300, 1e-8, 0.5, 1.0, 3.0, 1234.5, 9.9e4] {
            let (s, c) = sin_cos(Base, x);
            let (es, ec) = x.sin_cos();
            assert!(
                ulps(s, es) <= 2.0 && ulps(c, ec) <= 2.0,
                "x = {x}: {s} {es} {c} {ec}"
            );
        }
    }

    #[test]
    fn lanes_agree_with_one_at_a_time() {
        let x = [0.1, -2.0, 3.5, 1e6];
        let (s, c) = sin_cos_n(Base, x);
        for i in 0..4 {
            assert_eq!(
                (s[i], c[i]),
                if i == 3 {
                    x[i].sin_cos()
                } else {
                    sin_cos(Base, x[i])
                }
            );
        }
        let x = [0.1, -2.0, 3.5, 7.0];
        let (s, c) = sin_cos_n(Base, x);
        for i in 0..4 {
            assert_eq!((s[i], c[i]), sin_cos(Base, x[i]));
        }
    }

    #[test]
    fn atan2_agrees_with_std() {
        let mut worst: f64 = 0.0;
        let mut k = 0u64;
        let mut y = -3.0;
        while y < 3.0 {
            let mut x = -3.0;
            while x < 3.0 {
                let got = atan2_n(Base, [y], [x])[0];
                worst = worst.max((got - y.atan2(x)).abs());
                x += 0.0173;
                k += 1;
            }
            y += 0.0191;
        }
        assert!(k > 10_000);
        assert!(
            worst <= 2.0 * f64::EPSILON * std::f64::consts::PI,
            "worst error {worst:e}"
        );
        for (y, x) in [
            (0.0, 0.0),
            (-0.0, 0.0),
            (0.0, -0.0),
            (-0.0, -0.0),
            (1.0, 0.0),
            (-1.0, 0.0),
            (0.0, -2.0),
            (1e-300, 1.0),
            (1.0, 1e-300),
            (f64::NAN, 1.0),
            (1.0, f64::INFINITY),
            (f64::INFINITY, f64::INFINITY),
        ] {
            let got = atan2_n(Base, [y], [x])[0];
            let want = y.atan2(x);
            assert!(
                got == want
                    || (got.is_nan() && want.is_nan())
                    || (got - want).abs() <= f64::EPSILON,
                "atan2({y}, {x}) = {got}, std {want}"
            );
        }
    }

    /// Random points and points at the reduction's two thresholds: within one
    /// ulp of `f64::atan2` (the two-division form before it reached 1.096).
    #[test]
    fn atan2_is_within_an_ulp_of_std() {
        let mut worst: f64 = 0.0;
        let mut next = uniform(0x9e3779b97f4a7c15);
        for _ in 0..2_000_000 {
            let (y, x) = (4.0 * next() - 2.0, 4.0 * next() - 2.0);
            let got = atan2_n(Base, [y], [x])[0];
            worst = worst.max(ulps(got, y.atan2(x)));
        }
        // Near the reduction's thresholds.
        for k in 0..200_000 {
            let t = [0.4375, 0.6875][k % 2] * (1.0 + (next() - 0.5) * 1e-12);
            let got = atan2_n(Base, [t], [1.0])[0];
            worst = worst.max(ulps(got, t.atan2(1.0)));
        }
        assert!(worst <= 1.0, "worst {worst} ulps");
    }

    /// Every lane count gives each lane the bits it gets alone: the padding
    /// of the last group of four and the lane order change nothing.
    #[test]
    fn atan2_lanes_agree_with_one_at_a_time() {
        let y = [0.3, -1.0, 0.0, -0.0, 2.0, 1e-300, -0.7, 5.0];
        let x = [1.0, -0.5, -1.0, 0.0, 2.0, -3.0, 0.0, -1e-3];
        let eight = atan2_n(Base, y, x);
        let six = atan2_n(
            Base,
            [y[0], y[1], y[2], y[3], y[4], y[5]],
            [x[0], x[1], x[2], x[3], x[4], x[5]],
        );
        for i in 0..8 {
            let one = atan2_n(Base, [y[i]], [x[i]])[0];
            assert_eq!(eight[i].to_bits(), one.to_bits(), "lane {i}");
            let want = y[i].atan2(x[i]);
            assert_eq!(
                one.is_sign_negative(),
                want.is_sign_negative(),
                "lane {i} sign"
            );
            assert!((one - want).abs() <= f64::EPSILON * want.abs(), "lane {i}");
            if i < 6 {
                assert_eq!(six[i].to_bits(), one.to_bits(), "lane {i} of six");
            }
        }
    }

    #[test]
    fn special_values_defer_to_std() {
        assert!(sin_cos(Base, f64::NAN).0.is_nan());
        assert!(sin_cos(Base, f64::INFINITY).1.is_nan());
        assert_eq!(sin_cos(Base, 0.0), (0.0, 1.0));
        assert_eq!(sin_cos(Base, 1e10), 1e10f64.sin_cos());
    }

    /// The AVX2 path gives every lane the baseline path's bits (on a CPU
    /// with AVX2; elsewhere there is no second path to compare).
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn avx2_path_has_the_baseline_bits() {
        let Some(v3) = crate::simd::avx2() else {
            eprintln!("no AVX2 on this CPU: one path only");
            return;
        };
        let mut next = uniform(0x2545f4914f6cdd1d);
        let special = [
            0.0,
            -0.0,
            1e-300,
            -1e-300,
            0.4375,
            0.6875,
            1.0,
            -1.0,
            99_999.9,
            1e5,
            f64::NAN,
            f64::INFINITY,
        ];
        let n = special.len();
        for k in 0..200_000 {
            let pick = |v: f64, w: f64| if k % 7 == 0 { v * 1e-3 } else { w };
            let (a, b) = (2e2 * next() - 1e2, 4.0 * next() - 2.0);
            // Every pair of special values first, in the first lanes.
            let (sx, sy) = if k < n * n {
                (special[k % n], special[k / n])
            } else {
                (a, b)
            };
            let x = [sx, pick(a, b), -b, a * b];
            let y = [sy, a, pick(b, -a), 3.0 * next() - 1.5];
            let (bs, bc) = sin_cos_n(Base, x);
            let (vs, vc) = v3.vectorize(|| sin_cos_n(crate::simd::Avx2(v3), x));
            let ba = atan2_n(Base, y, x);
            let va = v3.vectorize(|| atan2_n(crate::simd::Avx2(v3), y, x));
            for i in 0..4 {
                for (what, p, q) in [
                    ("sin", bs[i], vs[i]),
                    ("cos", bc[i], vc[i]),
                    ("atan2", ba[i], va[i]),
                ] {
                    assert!(
                        p.to_bits() == q.to_bits() || (p.is_nan() && q.is_nan()),
                        "{what} lane {i} of {x:?}, {y:?}: {p:e} against {q:e}"
                    );
                }
            }
        }
    }
}
