//! Four-lane SIMD values, and the choice at run time between baseline x86-64
//! (SSE2) code and AVX2 code for the same kernels.
//!
//! The trigonometric kernels in `trig` are written once, on a [`Lanes`]
//! value, and instantiated twice:
//!
//! * [`Base`]: [`wide::f64x4`], which on the baseline x86-64 target (the
//!   default build, for any x86-64 CPU) is a pair of SSE2 registers;
//! * [`Avx2`] (x86-64 only): `pulp`'s AVX2 token and one 256-bit register.
//!   `pulp` checks the CPU once and compiles the code handed to it with the
//!   AVX2 target features, behind a safe call; this workspace forbids
//!   `unsafe` code, and Rust needs `unsafe` to call such a function itself.
//!
//! [`simd_dispatch!`] runs an expression with the best of the two that the
//! CPU has. Everything the expression calls that is `#[inline(always)]`
//! (the kernels, the lane operations) is compiled for that instruction set.
//!
//! Both do the same IEEE operations in the same order, lane by lane: no
//! fused multiply-adds (Rust does not contract `a * b + c`, and the kernels
//! never ask for `mul_add`), masks as all-ones lanes, and minimum and
//! maximum with x86's `minpd` / `maxpd` semantics on both. So every result
//! has the same bits on either path; the tests of `trig` and of this module
//! compare the two paths bit for bit.
//!
//! Where it is used: the four-joint arm's tool point, Jacobian, IK and batch
//! FK, the serial chains' pose and Jacobian and the numeric IK's `J Jᵀ` (so its
//! iterations), and the RPR arm's batch FK. Not the RPR arm's one-call FK:
//! two sine–cosine pairs, about 8.4 ns, where the check and the call cost
//! more than AVX2 saves (9.1–9.3 ns with them).

use std::ops::{Add, BitAnd, BitOr, BitXor, Div, Mul, Shl, Sub};

use wide::bytemuck::cast;

/// Four `f64` lanes and the operations the kernels use. A mask is a value
/// whose lanes are all ones (true) or all zeros (false).
pub(crate) trait Lanes:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + BitAnd<Output = Self>
    + BitOr<Output = Self>
    + BitXor<Output = Self>
{
    /// The lanes' bits.
    type Bits: Copy
        + BitAnd<Output = Self::Bits>
        + Add<Output = Self::Bits>
        + Shl<u32, Output = Self::Bits>;
    /// `v` in every lane (a value of the same instruction set as `self`).
    fn splat(self, v: f64) -> Self;
    /// `v` in every lane of the bits.
    fn splat_bits(self, v: u64) -> Self::Bits;
    /// The lanes as an array.
    fn to_array(self) -> [f64; 4];
    /// The lanes' bits.
    fn to_bits(self) -> Self::Bits;
    /// The lanes with bits `b`.
    fn from_bits(b: Self::Bits) -> Self;
    /// |x|: the sign bits cleared.
    fn abs(self) -> Self;
    /// √x, correctly rounded (`sqrtpd`, the bits of `f64::sqrt`).
    fn sqrt(self) -> Self;
    /// The smallest integer ≥ x (the value of `f64::ceil`).
    fn ceil(self) -> Self;
    /// `self < b ? self : b` (`minpd`: the minimum, for finite lanes).
    fn fast_min(self, b: Self) -> Self;
    /// `self > b ? self : b` (`maxpd`: the maximum, for finite lanes).
    fn fast_max(self, b: Self) -> Self;
    /// The mask of `self < b`.
    fn simd_lt(self, b: Self) -> Self;
    /// The mask of `self > b`.
    fn simd_gt(self, b: Self) -> Self;
    /// The mask of `self >= b`.
    fn simd_ge(self, b: Self) -> Self;
    /// The mask of `self == b`.
    fn simd_eq(self, b: Self) -> Self;
    /// The mask of the lanes whose sign bit is set.
    fn is_sign_negative(self) -> Self;
    /// With `self` a mask: `t` where it is set, `f` where it is clear.
    fn select(self, t: Self, f: Self) -> Self;
}

/// An instruction set the kernels can be compiled for: a zero-sized token.
pub(crate) trait Level: Copy {
    /// Its four-lane value.
    type F: Lanes;
    /// The lanes `v`.
    fn lanes(self, v: [f64; 4]) -> Self::F;
}

/// Baseline x86-64 (or whatever the build targets): [`wide::f64x4`].
#[derive(Clone, Copy, Debug)]
pub(crate) struct Base;

impl Level for Base {
    type F = wide::f64x4;
    #[inline(always)]
    fn lanes(self, v: [f64; 4]) -> wide::f64x4 {
        wide::f64x4::new(v)
    }
}

impl Lanes for wide::f64x4 {
    type Bits = wide::u64x4;
    #[inline(always)]
    fn splat(self, v: f64) -> Self {
        wide::f64x4::splat(v)
    }
    #[inline(always)]
    fn splat_bits(self, v: u64) -> wide::u64x4 {
        wide::u64x4::splat(v)
    }
    #[inline(always)]
    fn to_array(self) -> [f64; 4] {
        wide::f64x4::to_array(self)
    }
    #[inline(always)]
    fn to_bits(self) -> wide::u64x4 {
        cast(self)
    }
    #[inline(always)]
    fn from_bits(b: wide::u64x4) -> Self {
        cast(b)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        wide::f64x4::abs(self)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        wide::f64x4::sqrt(self)
    }
    #[inline(always)]
    fn ceil(self) -> Self {
        wide::f64x4::ceil(self)
    }
    #[inline(always)]
    fn fast_min(self, b: Self) -> Self {
        wide::f64x4::fast_min(self, b)
    }
    #[inline(always)]
    fn fast_max(self, b: Self) -> Self {
        wide::f64x4::fast_max(self, b)
    }
    #[inline(always)]
    fn simd_lt(self, b: Self) -> Self {
        wide::f64x4::simd_lt(self, b)
    }
    #[inline(always)]
    fn simd_gt(self, b: Self) -> Self {
        wide::f64x4::simd_gt(self, b)
    }
    #[inline(always)]
    fn simd_ge(self, b: Self) -> Self {
        wide::f64x4::simd_ge(self, b)
    }
    #[inline(always)]
    fn simd_eq(self, b: Self) -> Self {
        wide::f64x4::simd_eq(self, b)
    }
    #[inline(always)]
    fn is_sign_negative(self) -> Self {
        wide::f64x4::is_sign_negative(self)
    }
    #[inline(always)]
    fn select(self, t: Self, f: Self) -> Self {
        wide::f64x4::select(self, t, f)
    }
}

#[cfg(target_arch = "x86_64")]
pub(crate) use avx2::Avx2;

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use std::ops::{Add, BitAnd, BitOr, BitXor, Div, Mul, Shl, Sub};

    use pulp::x86::V3;
    use pulp::{cast, f64x4, u64x4};

    use super::{Lanes, Level};

    /// AVX2 (with the rest of x86-64-v3), proven present by the token.
    #[derive(Clone, Copy, Debug)]
    pub(crate) struct Avx2(pub(crate) V3);

    /// Four lanes in one AVX register.
    #[derive(Clone, Copy, Debug)]
    pub(crate) struct F(V3, f64x4);

    /// Their bits.
    #[derive(Clone, Copy, Debug)]
    pub(crate) struct U(V3, u64x4);

    impl Level for Avx2 {
        type F = F;
        #[inline(always)]
        fn lanes(self, v: [f64; 4]) -> F {
            F(self.0, cast(v))
        }
    }

    macro_rules! op {
        ($ty:ident, $trait:ident, $method:ident, $simd:ident) => {
            impl $trait for $ty {
                type Output = $ty;
                #[inline(always)]
                fn $method(self, b: $ty) -> $ty {
                    $ty(self.0, self.0.$simd(self.1, b.1))
                }
            }
        };
    }

    op!(F, Add, add, add_f64x4);
    op!(F, Sub, sub, sub_f64x4);
    op!(F, Mul, mul, mul_f64x4);
    op!(F, Div, div, div_f64x4);
    op!(F, BitAnd, bitand, and_f64x4);
    op!(F, BitOr, bitor, or_f64x4);
    op!(F, BitXor, bitxor, xor_f64x4);
    op!(U, BitAnd, bitand, and_u64x4);
    op!(U, Add, add, wrapping_add_u64x4);

    impl Shl<u32> for U {
        type Output = U;
        #[inline(always)]
        fn shl(self, by: u32) -> U {
            let v3 = self.0;
            U(v3, v3.shl_dyn_u64x4(self.1, v3.splat_u64x4(u64::from(by))))
        }
    }

    impl F {
        /// A mask from a comparison's result.
        #[inline(always)]
        fn mask(self, m: pulp::m64x4) -> F {
            F(self.0, cast(m))
        }
    }

    impl Lanes for F {
        type Bits = U;
        #[inline(always)]
        fn splat(self, v: f64) -> F {
            F(self.0, self.0.splat_f64x4(v))
        }
        #[inline(always)]
        fn splat_bits(self, v: u64) -> U {
            U(self.0, self.0.splat_u64x4(v))
        }
        #[inline(always)]
        fn to_array(self) -> [f64; 4] {
            cast(self.1)
        }
        #[inline(always)]
        fn to_bits(self) -> U {
            U(self.0, cast(self.1))
        }
        #[inline(always)]
        fn from_bits(b: U) -> F {
            F(b.0, cast(b.1))
        }
        #[inline(always)]
        fn abs(self) -> F {
            F(self.0, self.0.abs_f64x4(self.1))
        }
        #[inline(always)]
        fn sqrt(self) -> F {
            F(self.0, self.0.sqrt_f64x4(self.1))
        }
        #[inline(always)]
        fn ceil(self) -> F {
            F(self.0, self.0.ceil_f64x4(self.1))
        }
        #[inline(always)]
        fn fast_min(self, b: F) -> F {
            F(self.0, self.0.min_f64x4(self.1, b.1))
        }
        #[inline(always)]
        fn fast_max(self, b: F) -> F {
            F(self.0, self.0.max_f64x4(self.1, b.1))
        }
        #[inline(always)]
        fn simd_lt(self, b: F) -> F {
            self.mask(self.0.cmp_lt_f64x4(self.1, b.1))
        }
        #[inline(always)]
        fn simd_gt(self, b: F) -> F {
            self.mask(self.0.cmp_gt_f64x4(self.1, b.1))
        }
        #[inline(always)]
        fn simd_ge(self, b: F) -> F {
            self.mask(self.0.cmp_ge_f64x4(self.1, b.1))
        }
        #[inline(always)]
        fn simd_eq(self, b: F) -> F {
            self.mask(self.0.cmp_eq_f64x4(self.1, b.1))
        }
        #[inline(always)]
        fn is_sign_negative(self) -> F {
            let v3 = self.0;
            self.mask(v3.cmp_lt_i64x4(cast(self.1), v3.splat_i64x4(0)))
        }
        #[inline(always)]
        fn select(self, t: F, f: F) -> F {
            F(self.0, self.0.select_f64x4(cast(self.1), t.1, f.1))
        }
    }
}

/// The AVX2 token when this CPU has AVX2 (and the rest of x86-64-v3);
/// `pulp` asks the CPU once and keeps the answer.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub(crate) fn avx2() -> Option<pulp::x86::V3> {
    pulp::x86::V3::try_new()
}

/// A value that is not `Copy`: see [`simd_dispatch!`].
#[cfg(target_arch = "x86_64")]
pub(crate) struct Once;

#[cfg(target_arch = "x86_64")]
impl Once {
    /// Takes it (by value).
    #[inline(always)]
    pub(crate) fn consume(self) {}
}

/// Runs `$body` with `$s` bound to the best [`Level`] this CPU has: an
/// [`Avx2`] token inside code compiled for AVX2 when it has AVX2, else
/// [`Base`]. `$body` is instantiated for both; keep it to a call of an
/// `#[inline(always)]` function generic over the level, so that all of the
/// work is compiled for the level chosen.
macro_rules! simd_dispatch {
    (|$s:ident| $body:expr) => {{
        #[cfg(target_arch = "x86_64")]
        let result = match $crate::simd::avx2() {
            // The closure consumes `once`, so it is `FnOnce` only and is
            // called as its own `inline(always)` body. A closure that is
            // also `Fn` or `FnMut` is called through a `call_once` shim
            // without that attribute, which LLVM may leave out of line,
            // compiled without AVX2: every AVX2 operation a call.
            Some(v3) => {
                let once = $crate::simd::Once;
                v3.vectorize(
                    #[inline(always)]
                    move || {
                        once.consume();
                        let $s = $crate::simd::Avx2(v3);
                        $body
                    },
                )
            }
            None => {
                let $s = $crate::simd::Base;
                $body
            }
        };
        #[cfg(not(target_arch = "x86_64"))]
        let result = {
            let $s = $crate::simd::Base;
            $body
        };
        result
    }};
}

/// The public entry points (which take the AVX2 path on a CPU with AVX2)
/// against the same work compiled for [`Base`], bit for bit, on random
/// in-limit and out-of-limit inputs. On a CPU without AVX2 both sides are
/// the baseline path and the tests say so.
#[cfg(test)]
mod tests {
    use nalgebra::{Matrix6xX, Point3};
    use rand::rngs::SmallRng;
    use rand::{RngExt, SeedableRng};

    use super::Base;
    use crate::{Arm4, IkSolutions, Kinematics, SerialChain};

    fn paths() {
        #[cfg(target_arch = "x86_64")]
        if super::avx2().is_some() {
            return;
        }
        eprintln!("no AVX2 on this CPU: the baseline path is compared with itself");
    }

    fn same(a: &[f64], b: &[f64], what: &str) {
        assert_eq!(a.len(), b.len(), "{what}");
        for (i, (x, y)) in a.iter().zip(b).enumerate() {
            assert!(
                x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()),
                "{what}, element {i}: {x:e} against {y:e}"
            );
        }
    }

    fn angles<const N: usize>(rng: &mut SmallRng, span: f64) -> [f64; N] {
        std::array::from_fn(|_| rng.random_range(-span..span))
    }

    #[test]
    fn arm4_paths_agree() {
        paths();
        let arm = Arm4::default();
        let mut rng = SmallRng::seed_from_u64(2026);
        let (mut fast, mut base) = (IkSolutions::default(), IkSolutions::default());
        for k in 0..20_000 {
            let span = if k % 10 == 0 { 200.0 } else { 3.5 };
            let q: [f64; 4] = angles(&mut rng, span);
            let p = arm.tool_point(&q);
            same(
                p.coords.as_slice(),
                arm.tool_point_in(Base, &q).coords.as_slice(),
                "arm4 tool point",
            );
            same(
                arm.jacobian_fixed(&q).as_slice(),
                arm.jacobian_in(Base, &q).as_slice(),
                "arm4 Jacobian",
            );
            same(
                arm.tool_pose(&q).to_homogeneous().as_slice(),
                arm.tool_pose_in(Base, &q).to_homogeneous().as_slice(),
                "arm4 tool pose",
            );
            let target = if k % 3 == 0 {
                Point3::new(
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                )
            } else {
                p
            };
            let pitch = Arm4::pitch(&q);
            let free = rng.random_range(-1.0..1.0);
            arm.ik_all_into(&target, pitch, free, &mut fast)
                .expect("finite target");
            base.solutions.clear();
            base.free_joint = None;
            arm.ik_all_in(Base, &target, pitch, free, &mut base);
            assert_eq!(fast.free_joint, base.free_joint);
            same(
                fast.solutions.as_flattened(),
                base.solutions.as_flattened(),
                "arm4 IK solutions",
            );
        }
        // A batch, with its remainder rows and a block beyond the lanes' range.
        let rows = 37;
        let mut qs: Vec<f64> = (0..4 * rows).map(|_| rng.random_range(-3.0..3.0)).collect();
        qs[4 * 9 + 1] = 2e5;
        let (mut a, mut b) = (vec![0.0; 3 * rows], vec![0.0; 3 * rows]);
        // Unchecked rows: the work after validation.
        arm.fk_points_in(Base, &qs, &mut b);
        dispatch_fk_points(&arm, &qs, &mut a);
        same(&a, &b, "arm4 batch FK");
    }

    /// `fk_points_into`'s work after validation, through the dispatch.
    fn dispatch_fk_points(arm: &Arm4, qs: &[f64], out: &mut [f64]) {
        simd_dispatch!(|s| arm.fk_points_in(s, qs, out))
    }

    #[test]
    fn chain_paths_agree() {
        paths();
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/iiwa14.urdf");
        let arm = SerialChain::from_urdf_file(path, None).expect("iiwa14.urdf");
        let mut rng = SmallRng::seed_from_u64(11);
        let (mut fast, mut base) = (Matrix6xX::zeros(7), Matrix6xX::zeros(7));
        for k in 0..5_000 {
            let span = if k % 10 == 0 { 200.0 } else { 3.0 };
            let q: [f64; 7] = angles(&mut rng, span);
            let pose = arm.fk_pose_unchecked(&q);
            let pose_base = arm.pose_in(Base, &q);
            same(
                pose.to_homogeneous().as_slice(),
                pose_base.to_homogeneous().as_slice(),
                "chain pose",
            );
            let tool = arm.jacobian_into(&q, &mut fast);
            let tool_base = arm.jacobian_walk_in(Base, &q, &mut base);
            same(fast.as_slice(), base.as_slice(), "chain Jacobian");
            same(
                tool.to_homogeneous().as_slice(),
                tool_base.to_homogeneous().as_slice(),
                "chain Jacobian's pose",
            );
        }
    }
}
