//! A sine-and-cosine that inlines: the hot paths (FK of the closed-form arms
//! and of serial chains) need several per call, and the libm call, not the
//! arithmetic, dominated them.
//!
//! Range reduction by π/2 in three parts (Cody–Waite, constants from fdlibm's
//! `__ieee754_rem_pio2`), then fdlibm's `__kernel_sin` / `__kernel_cos`
//! minimax polynomials on [−π/4, π/4]. Within 1e-5 of zero… 1e5 rad the result
//! is within a couple of ulps of the correctly rounded value (tested below
//! against `f64::sin_cos`); outside that range, and for NaN or infinity, it
//! defers to `f64::sin_cos`.

// The constants are fdlibm's, digit for digit.
#![allow(clippy::excessive_precision)]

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

/// `(sin x, cos x)`.
#[inline(always)]
pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    let (s, c) = sin_cos_n([x]);
    (s[0], c[0])
}

/// `(sin x, cos x)` of every lane, in straight-line code the compiler vectorises.
#[inline(always)]
pub(crate) fn sin_cos_n<const N: usize>(x: [f64; N]) -> ([f64; N], [f64; N]) {
    if !x.iter().all(|v| v.abs() < REDUCE_LIMIT) {
        let mut s = [0.0; N];
        let mut c = [0.0; N];
        for i in 0..N {
            (s[i], c[i]) = x[i].sin_cos();
        }
        return (s, c);
    }
    let mut sin = [0.0; N];
    let mut cos = [0.0; N];
    for i in 0..N {
        let x = x[i];
        // Round to nearest by the 1.5·2⁵² trick (`f64::round` is a libm call on
        // baseline x86-64); the quadrant is then in the low bits of `t`.
        let t = x * FRAC_2_PI + ROUNDER;
        let quadrant = t.to_bits() & 3;
        let k = t - ROUNDER;
        let r = ((x - k * PIO2_1) - k * PIO2_2) - k * PIO2_3;
        let z = r * r;
        // Estrin's scheme: the same polynomials with a shorter dependency chain than Horner's.
        let z2 = z * z;
        let z4 = z2 * z2;
        let ps = (S1 + z * S2) + z2 * (S3 + z * S4) + z4 * (S5 + z * S6);
        let pc = (C1 + z * C2) + z2 * (C3 + z * C4) + z4 * (C5 + z * C6);
        let s = r + r * z * ps;
        let hz = 0.5 * z;
        let w = 1.0 - hz;
        let c = w + (((1.0 - w) - hz) + z2 * pc);
        let swap = quadrant & 1 == 1;
        let (s0, c0) = if swap { (c, s) } else { (s, c) };
        sin[i] = if quadrant & 2 == 2 { -s0 } else { s0 };
        cos[i] = if (quadrant + 1) & 2 == 2 { -c0 } else { c0 };
    }
    (sin, cos)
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

/// `atan2(y[i], x[i])` of every lane, in straight-line code the compiler vectorises.
///
/// fdlibm's `atan` polynomial and reduction on [0, 1] (after swapping so that
/// the ratio is at most 1), then the octant fix-up; NaN and infinite inputs
/// go to `f64::atan2`.
#[inline(always)]
pub(crate) fn atan2_n<const N: usize>(y: [f64; N], x: [f64; N]) -> [f64; N] {
    let mut out = [0.0; N];
    if !(y.iter().chain(x.iter()).all(|v| v.is_finite())) {
        for i in 0..N {
            out[i] = y[i].atan2(x[i]);
        }
        return out;
    }
    for i in 0..N {
        let (ax, ay) = (x[i].abs(), y[i].abs());
        let swap = ay > ax;
        let (num, den) = if swap { (ax, ay) } else { (ay, ax) };
        // t = num / den ∈ [0, 1], reduced around 0, 1/2 or 1 as fdlibm does
        // (u = t, (2t − 1)/(2 + t) or (t − 1)/(t + 1)), but in one division
        // from num and den and without branches, so that the lanes vectorise:
        // u = (a·num − b·den) / (c·num + d·den). The thresholds 7/16 and 11/16
        // scale den exactly, and within each band the numerator is exact
        // (Sterbenz), so u carries at most the denominator's rounding and the
        // division's.
        // (Both zero is t = 0: atan2(±0, ±0) is 0 or π with y's sign.)
        let mid = den > 0.0 && num >= 0.4375 * den;
        let high = den > 0.0 && num >= 0.6875 * den;
        // Coefficients a, b, c, d and atan of the band's centre (hi + lo).
        let (a, b, c, d, hi, lo) = if high {
            (1.0, 1.0, 1.0, 1.0, ATAN_ONE_HI, ATAN_ONE_LO)
        } else if mid {
            (2.0, 1.0, 1.0, 2.0, ATAN_HALF_HI, ATAN_HALF_LO)
        } else {
            (1.0, 0.0, 0.0, 1.0, 0.0, 0.0)
        };
        let de = c * num + d * den;
        let u = if den == 0.0 {
            0.0
        } else {
            (a * num - b * den) / de
        };
        let z = u * u;
        let w = z * z;
        let s1 = z * (AT[0] + w * (AT[2] + w * (AT[4] + w * (AT[6] + w * (AT[8] + w * AT[10])))));
        let s2 = w * (AT[1] + w * (AT[3] + w * (AT[5] + w * (AT[7] + w * AT[9]))));
        let atan_t = hi - ((u * (s1 + s2) - lo) - u);
        let a = if swap {
            PIO2_HI - (atan_t - PIO2_LO)
        } else {
            atan_t
        };
        let a = if x[i].is_sign_negative() {
            PI_HI - (a - PI_LO)
        } else {
            a
        };
        out[i] = a.copysign(y[i]);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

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
            let (s, c) = sin_cos(x);
            let (es, ec) = x.sin_cos();
            worst_abs = worst_abs.max((s - es).abs()).max((c - ec).abs());
            x += 0.000_731;
        }
        assert!(
            worst_abs <= 2.0 * f64::EPSILON,
            "worst absolute error {worst_abs:e}"
        );
        for x in [1e-300, 1e-8, 0.5, 1.0, 3.0, 1234.5, 9.9e4] {
            let (s, c) = sin_cos(x);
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
        let (s, c) = sin_cos_n(x);
        for i in 0..4 {
            assert_eq!(
                (s[i], c[i]),
                if i == 3 {
                    x[i].sin_cos()
                } else {
                    sin_cos(x[i])
                }
            );
        }
        let x = [0.1, -2.0, 3.5, 7.0];
        let (s, c) = sin_cos_n(x);
        for i in 0..4 {
            assert_eq!((s[i], c[i]), sin_cos(x[i]));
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
                let got = atan2_n([y], [x])[0];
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
            let got = atan2_n([y], [x])[0];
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
        let mut state = 0x9e3779b97f4a7c15u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..2_000_000 {
            let (y, x) = (4.0 * next() - 2.0, 4.0 * next() - 2.0);
            let got = atan2_n([y], [x])[0];
            worst = worst.max(ulps(got, y.atan2(x)));
        }
        // Near the reduction's thresholds.
        for k in 0..200_000 {
            let t = [0.4375, 0.6875][k % 2] * (1.0 + (next() - 0.5) * 1e-12);
            let got = atan2_n([t], [1.0])[0];
            worst = worst.max(ulps(got, t.atan2(1.0)));
        }
        assert!(worst <= 1.0, "worst {worst} ulps");
    }

    #[test]
    fn special_values_defer_to_std() {
        assert!(sin_cos(f64::NAN).0.is_nan());
        assert!(sin_cos(f64::INFINITY).1.is_nan());
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        assert_eq!(sin_cos(1e10), 1e10f64.sin_cos());
    }
}
