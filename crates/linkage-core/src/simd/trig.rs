//! `sin_cos`, `atan` and `acos` for the hot paths (IK, the FK solvers' iterates, the vectorised batch IK,
//! the workspace maps).
//!
//! The standard library calls libm through the PLT, computes sine and cosine separately with full-range
//! reduction, and glibc's `atan` is a correctly-rounding routine with slow paths; none of them can be
//! vectorised. These are fdlibm's kernels, inlined and branch-free, generic over fused or separate
//! multiply-adds ([`MulAdd`]): within an ulp or two of libm (tested below), and cheaper, which matters
//! because the elementary functions are most of what a closed-form IK costs.

#[cfg(all(test, target_arch = "x86_64"))]
use super::Fused;
use super::{MulAdd, Plain};

/// Below this `|x|` the Cody-Waite reduction by `pi/2` is exact (`PIO2_HI` has 33 significant bits); above
/// it (and for NaN) [`sin_cos`] calls the standard library, and the vectorised loops fall back to it.
pub(crate) const REDUCTION_RANGE: f64 = 1e5;

/// `(sin x, cos x)` to within about one ulp for `|x| < 1e5` (the standard library beyond, and for NaN).
///
/// The solvers spend most of their time on the sines and cosines of their iterates; the standard
/// library computes sine and cosine in two separate calls with full-range reduction. This is
/// [`sin_cos_reduced`]: one Cody-Waite reduction and fdlibm's kernels.
#[inline]
pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    if !(x.abs() < REDUCTION_RANGE) {
        return x.sin_cos();
    }
    sin_cos_reduced::<Plain>(x)
}

/// `(sin x, cos x)` for `|x| < REDUCTION_RANGE`, branch-free (the vectorised loops use it): one Cody-Waite
/// reduction by `pi/2` and the minimax kernels of fdlibm's `__kernel_sin` / `__kernel_cos` on
/// `[-pi/4, pi/4]` (coefficients from fdlibm, Copyright (C) 1993 Sun Microsystems: "Permission to use,
/// copy, modify, and distribute this software is freely granted, provided that this notice is preserved").
#[inline(always)]
pub(crate) fn sin_cos_reduced<M: MulAdd>(x: f64) -> (f64, f64) {
    const INV_PIO2: f64 = std::f64::consts::FRAC_2_PI;
    #[allow(clippy::excessive_precision)] // fdlibm's constants, as published
    const PIO2_HI: f64 = 1.570_796_326_734_125_614_17;
    #[allow(clippy::excessive_precision)]
    const PIO2_LO: f64 = 6.077_100_506_506_192_249_32e-11;
    // Round to nearest by the 1.5 * 2^52 trick (`f64::round` is a library call without SSE4.1); the
    // shifted value's low mantissa bits are then the quadrant `n mod 4`, also in the vector units.
    const TO_INT: f64 = 6_755_399_441_055_744.0;
    let shifted = x * INV_PIO2 + TO_INT;
    let n = shifted - TO_INT;
    let quadrant = shifted.to_bits() & 3;
    let r = (x - n * PIO2_HI) - n * PIO2_LO;
    let (s, c) = kernel_sin_cos::<M>(r);
    // Quadrant 0: (s, c), 1: (c, -s), 2: (-s, -c), 3: (-c, s).
    let (sn, cs) = if quadrant & 1 == 1 { (c, s) } else { (s, c) };
    let sin = if quadrant & 2 != 0 { -sn } else { sn };
    let cos = if (quadrant + 1) & 2 != 0 { -cs } else { cs };
    (sin, cos)
}

/// Below this `|x|` (inside `pi/4`) [`sin_cos_reduced`] reduces by nothing: `n = 0`, `r = x`, quadrant 0, so
/// [`kernel_sin_cos`] alone gives the same bits.
pub(crate) const NO_REDUCTION: f64 = 0.78;

/// [`sin_cos`] of each angle, `([sin x0, sin x1, ..], [cos x0, cos x1, ..])`, bit for bit: when all are below
/// [`NO_REDUCTION`] as the kernels alone, all lanes at once (the angles of a pose, a grid's columns); else
/// one by one.
#[inline(always)]
pub(crate) fn sin_cos_lanes<const N: usize>(x: [f64; N]) -> ([f64; N], [f64; N]) {
    if !x.iter().fold(true, |small, v| small & (v.abs() < NO_REDUCTION)) {
        return sin_cos_reduced_lanes(x);
    }
    let (mut sin, mut cos) = ([0.0; N], [0.0; N]);
    for i in 0..N {
        (sin[i], cos[i]) = kernel_sin_cos::<Plain>(x[i]);
    }
    (sin, cos)
}

#[inline(never)]
fn sin_cos_reduced_lanes<const N: usize>(x: [f64; N]) -> ([f64; N], [f64; N]) {
    let (mut sin, mut cos) = ([0.0; N], [0.0; N]);
    for i in 0..N {
        (sin[i], cos[i]) = sin_cos(x[i]);
    }
    (sin, cos)
}

/// fdlibm's `__kernel_sin` / `__kernel_cos` (tail `y = 0`) on `[-pi/4, pi/4]`.
#[inline(always)]
#[allow(clippy::excessive_precision)] // fdlibm's constants, as published
pub(crate) fn kernel_sin_cos<M: MulAdd>(r: f64) -> (f64, f64) {
    const S1: f64 = -1.666_666_666_666_663_243_48e-1;
    const S2: f64 = 8.333_333_333_322_489_461_24e-3;
    const S3: f64 = -1.984_126_982_985_794_931_34e-4;
    const S4: f64 = 2.755_731_370_707_006_767_89e-6;
    const S5: f64 = -2.505_076_025_340_686_341_95e-8;
    const S6: f64 = 1.589_690_995_211_550_102_21e-10;
    const C1: f64 = 4.166_666_666_666_660_190_37e-2;
    const C2: f64 = -1.388_888_888_887_410_957_49e-3;
    const C3: f64 = 2.480_158_728_947_672_941_78e-5;
    const C4: f64 = -2.755_731_435_139_066_330_35e-7;
    const C5: f64 = 2.087_572_321_298_174_827_90e-9;
    const C6: f64 = -1.135_964_755_778_819_482_65e-11;
    let z = r * r;
    let w = z * z;
    let sr = M::madd(z * w, M::madd(z, S6, S5), M::madd(z, M::madd(z, S4, S3), S2));
    let sin = M::madd(z * r, M::madd(z, sr, S1), r);
    let cr = M::madd(w * w, M::madd(z, M::madd(z, C6, C5), C4), z * M::madd(z, M::madd(z, C3, C2), C1));
    let hz = 0.5 * z;
    let one_minus = 1.0 - hz;
    let cos = one_minus + M::madd(z, cr, (1.0 - one_minus) - hz);
    (sin, cos)
}

/// `atan(num / den)` to within two ulp, with one division, for finite `num`, `den` (not both zero, which
/// gives NaN; so does a NaN input).
///
/// After fdlibm's `s_atan.c`: `|x|` is reduced to `|t| <= tan(pi/8)` by the arctangents of 1 and infinity
/// (`t = (x - 1) / (x + 1)`, `t = -1 / x`), whose hi/lo pairs are added back, and `atan t` is fdlibm's odd
/// polynomial of degree 23, which holds to `|t| < 7/16`. fdlibm uses five intervals to stay within one
/// ulp; three are enough for two (tested below) and cost fewer selects. With `x = num / den` each reduced
/// argument is again one fraction, `(a - b) / (a + b)` for `a = |num|`, `b = |den|`: the IK's
/// `tan(alpha / 2)` never needs its own division. Branch-free, so the vectorised loops use it too. Same
/// provenance and notice as [`sin_cos`].
#[inline(always)]
// fdlibm's constants, as published: ATAN_HI is pi/4 and pi/2, kept beside their low parts.
#[allow(clippy::excessive_precision, clippy::approx_constant)]
pub(crate) fn atan_ratio<M: MulAdd>(num: f64, den: f64) -> f64 {
    // fdlibm's atan(1) and atan(inf) as hi/lo pairs.
    const ATAN_HI: [f64; 2] = [7.853_981_633_974_482_789_99e-01, 1.570_796_326_794_896_558_00e+00];
    const ATAN_LO: [f64; 2] = [3.061_616_997_868_383_017_93e-17, 6.123_233_995_736_766_035_87e-17];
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
    const TAN_PI_8: f64 = 0.414_213_562_373_095_1;
    const TAN_3PI_8: f64 = 2.414_213_562_373_095;
    let (a, b) = (num.abs(), den.abs());
    // The bounds tan(pi/8) and tan(3 pi/8) on |x| = a / b, compared without dividing (NaN falls through to
    // the last interval). Every fraction first, then plain selects: arithmetic inside the branches would
    // keep them branches, and the loops unvectorised.
    let (mid, big) = ((a - b, a + b), (-b, a));
    let (t_num, t_den, hi, lo) = if a <= TAN_PI_8 * b {
        (a, b, 0.0, 0.0)
    } else if a <= TAN_3PI_8 * b {
        (mid.0, mid.1, ATAN_HI[0], ATAN_LO[0])
    } else {
        (big.0, big.1, ATAN_HI[1], ATAN_LO[1])
    };
    let t = t_num / t_den;
    let z = t * t;
    let w = z * z;
    // fdlibm's two polynomials in w (odd and even coefficients), each in Estrin's scheme: the IK waits on
    // this result, and Estrin halves the chain of dependent multiply-adds.
    let w2 = w * w;
    let w4 = w2 * w2;
    let s1 =
        z * M::madd(w4, M::madd(w, AT[10], AT[8]), M::madd(w2, M::madd(w, AT[6], AT[4]), M::madd(w, AT[2], AT[0])));
    let s2 = w * M::madd(w4, AT[9], M::madd(w2, M::madd(w, AT[7], AT[5]), M::madd(w, AT[3], AT[1])));
    let r = hi - (M::madd(t, s1 + s2, -lo) - t);
    // r >= 0; the quotient's sign is the XOR of the signs.
    const SIGN: u64 = 1 << 63;
    f64::from_bits(r.to_bits() ^ ((num.to_bits() ^ den.to_bits()) & SIGN))
}

/// `acos x` to within an ulp of libm (NaN outside `[-1, 1]`), branch-free and without a division, for the
/// workspace maps' vectorised loop.
///
/// fdlibm's reduction (`e_acos.c`): with `z = x^2` for `|x| <= 1/2`, else `z = (1 - |x|) / 2` and
/// `s = sqrt z`, the angle is `pi/2 - asin x`, `2 asin s` or `pi - 2 asin s`, and `asin r = r + r z P(z)`
/// with `z <= 1/4` on every branch. fdlibm's `P/Q` is a rational function (a division); `P` here is a
/// polynomial of degree 12, interpolated at Chebyshev nodes on `[0, 1/4]` by
/// `scripts/fit_asin_polynomial.py` (relative error 2e-16). `1 - |x|` is exact for `|x| >= 1/2`, so
/// small angles keep their digits.
#[inline(always)]
// Coefficients as printed by the script (shortest round trip); pi/2 and pi as fdlibm's hi/lo pairs.
#[allow(clippy::excessive_precision)]
pub(crate) fn acos<M: MulAdd>(x: f64) -> f64 {
    const P: [f64; 13] = [
        0.16666666666666669,
        0.07499999999998433,
        0.04464285714635543,
        0.030381944138531247,
        0.02237217294214989,
        0.017352392720869973,
        0.013971212973552933,
        0.011479177415184906,
        0.01032281435018578,
        0.005457506718640358,
        0.01740087944269402,
        -0.014851887071247204,
        0.028757851367421566,
    ];
    const PIO2_HI: f64 = std::f64::consts::FRAC_PI_2;
    const PIO2_LO: f64 = 6.123_233_995_736_766_035_87e-17;
    const PI_HI: f64 = std::f64::consts::PI;
    const PI_LO: f64 = 1.224_646_799_147_353_207_2e-16;
    let ax = x.abs();
    let near_one = ax > 0.5;
    // Every operand first, then plain selects: arithmetic inside the branches would keep them branches.
    let half_gap = (1.0 - ax) * 0.5;
    let z = if near_one { half_gap } else { x * x };
    let root = half_gap.sqrt();
    let r = if near_one { root } else { ax };
    let mut p = P[12];
    for &c in P[..12].iter().rev() {
        p = M::madd(p, z, c);
    }
    // asin r = r + r (z P(z)).
    let asin_r = M::madd(r, z * p, r);
    let signed = if x < 0.0 { -asin_r } else { asin_r };
    let middle = PIO2_HI - (signed - PIO2_LO);
    let twice = 2.0 * asin_r;
    let reflected = PI_HI - (twice - PI_LO);
    if !near_one {
        middle
    } else if x > 0.0 {
        twice
    } else {
        reflected
    }
}

#[cfg(test)]
mod tests {
    use super::{acos, atan_ratio, kernel_sin_cos, sin_cos, sin_cos_reduced, MulAdd, Plain};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn ulps(a: f64, b: f64) -> f64 {
        (a - b).abs() / (f64::EPSILON * a.abs().max(b.abs()).max(f64::MIN_POSITIVE))
    }

    /// The generic functions of one multiply-add flavour.
    struct Flavour<'a> {
        atan_ratio: &'a dyn Fn(f64, f64) -> f64,
        sin_cos_reduced: &'a dyn Fn(f64) -> (f64, f64),
        kernel_sin_cos: &'a dyn Fn(f64) -> (f64, f64),
        acos: &'a dyn Fn(f64) -> f64,
    }

    /// `check` of the functions of flavour `M`.
    fn flavour<M: MulAdd>(check: &impl Fn(&Flavour)) {
        check(&Flavour {
            atan_ratio: &atan_ratio::<M>,
            sin_cos_reduced: &sin_cos_reduced::<M>,
            kernel_sin_cos: &kernel_sin_cos::<M>,
            acos: &acos::<M>,
        });
    }

    /// `check` in both multiply-add flavours. The fused one is compiled here without the `fma` target feature:
    /// `f64::mul_add` is then libm's `fma`, which rounds once as the instruction does, so the bits are the same.
    fn each_flavour(check: impl Fn(&Flavour)) {
        flavour::<Plain>(&check);
        #[cfg(target_arch = "x86_64")]
        flavour::<super::Fused>(&check);
    }

    #[test]
    fn sin_cos_reduced_matches_std_in_both_flavours() {
        each_flavour(|&Flavour { sin_cos_reduced: sin_cos, .. }| {
            let mut rng = ChaCha8Rng::seed_from_u64(1);
            let mut worst = 0.0f64;
            for i in 0..200_000 {
                let range = if i % 2 == 0 { 4.0 } else { super::REDUCTION_RANGE };
                let x: f64 = rng.random_range(-range..range);
                let (s, c) = sin_cos(x);
                // Absolute error: near a zero of sin or cos the reduced argument's own rounding dominates
                // any relative measure.
                worst = worst.max((s - x.sin()).abs()).max((c - x.cos()).abs());
            }
            assert!(worst < 4e-16, "worst {worst:e}");
            for x in [0.0, 1e-300, std::f64::consts::FRAC_PI_4, 0.5, -2.0, 3.0, 1e4 + 0.3] {
                let (s, c) = sin_cos(x);
                assert!(ulps(s, x.sin()) <= 2.0 && ulps(c, x.cos()) <= 2.0, "x = {x}");
            }
        });
    }

    #[test]
    fn atan_ratio_matches_atan2_in_both_flavours() {
        each_flavour(|&Flavour { atan_ratio, .. }| {
            let mut rng = ChaCha8Rng::seed_from_u64(2);
            let mut worst = 0.0f64;
            for i in 0..200_000 {
                // Ratios from 1e-6 to 1e6 across every reduction interval, numerators and denominators of
                // any sign and of the IK's magnitudes (mm^2 to mm^4).
                let scale: f64 = [1e-3, 1.0, 62.0 * 62.0, 1e8][i % 4];
                let ratio = 10f64.powf(rng.random_range(-6.0..6.0));
                let den_sign: f64 = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
                let den = scale * rng.random_range(0.5..2.0) * den_sign;
                let num = den.abs() * ratio * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
                // atan2 of the magnitudes is the correctly rounded reference without the quotient's rounding.
                let want = num.abs().atan2(den.abs()).copysign(num * den);
                worst = worst.max(ulps(atan_ratio(num, den), want));
            }
            assert!(worst <= 2.0, "worst {worst} ulp");
            // Signed zeros and the quotient's sign, the interval bounds from both sides, a zero denominator.
            assert_eq!(atan_ratio(0.0, 5.0).to_bits(), 0.0f64.to_bits());
            assert_eq!(atan_ratio(0.0, -5.0).to_bits(), (-0.0f64).to_bits());
            assert_eq!(atan_ratio(3.0, 0.0), std::f64::consts::FRAC_PI_2);
            assert_eq!(atan_ratio(-3.0, 0.0), -std::f64::consts::FRAC_PI_2);
            assert!(atan_ratio(0.0, 0.0).is_nan() && atan_ratio(f64::NAN, 1.0).is_nan());
            for bound in [0.414_213_562_373_095_1f64, 2.414_213_562_373_095, 0.4375, 1.1875] {
                for x in [bound * (1.0 - 1e-16), bound, bound * (1.0 + 2e-16)] {
                    assert!(ulps(atan_ratio(-x * 8.0, 8.0), -x.atan()) <= 2.0, "x = {x}");
                }
            }
        });
    }

    #[test]
    fn plain_madd_is_multiply_then_add() {
        // The scalar paths' results must not depend on the CPU: no fusing in `Plain`.
        let (a, b, c) = (1.0 + f64::EPSILON, 1.0 - f64::EPSILON, -1.0);
        assert_eq!(Plain::madd(a, b, c), a * b + c);
        assert_ne!(Plain::madd(a, b, c), a.mul_add(b, c));
    }

    #[test]
    fn sin_cos_matches_std_to_an_ulp_or_two() {
        // Dense near the solvers' range, sparse out to the switch-over, and the quadrant boundaries.
        let mut xs: Vec<f64> = (-20_000..=20_000).map(|k| k as f64 * 1.7e-4).collect();
        xs.extend((0..2000).map(|k| -9.9e4 + k as f64 * 99.0 + 0.123));
        xs.extend((-8..=8).map(|k| k as f64 * std::f64::consts::FRAC_PI_4));
        xs.extend([0.0, -0.0, 1e-300, 5e-324, 99_999.9, 1e5, -3e7, 1e300]);
        for x in xs {
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            assert!((s - s0).abs() <= 3e-16 && (c - c0).abs() <= 3e-16, "x = {x}: ({s}, {c}) vs ({s0}, {c0})");
        }
        let (s, c) = sin_cos(f64::NAN);
        assert!(s.is_nan() && c.is_nan());
    }

    /// Inside `NO_REDUCTION` the kernels alone are the reduced `sin_cos` bit for bit, in both flavours (the
    /// batch IK relies on it for blocks of small angles).
    #[test]
    fn kernels_alone_are_the_reduced_sin_cos_inside_no_reduction() {
        each_flavour(|&Flavour { kernel_sin_cos, sin_cos_reduced, .. }| {
            let edge = super::NO_REDUCTION.next_down();
            let xs =
                (-100_000..100_000).map(|k| k as f64 * 1e-5 * edge).chain([edge, -edge, 0.0, -0.0, 1e-300, -5e-324]);
            for x in xs {
                let ((s, c), (s0, c0)) = (kernel_sin_cos(x), sin_cos_reduced(x));
                assert!(s.to_bits() == s0.to_bits() && c.to_bits() == c0.to_bits(), "x = {x:e}");
            }
        });
    }

    #[test]
    fn sin_cos_lanes_is_sin_cos_bit_for_bit() {
        fn check<const N: usize>(x: &[f64]) {
            let x: [f64; N] = x.try_into().unwrap();
            let (s, c) = super::sin_cos_lanes(x);
            for i in 0..N {
                let (s0, c0) = sin_cos(x[i]);
                assert!(s[i].to_bits() == s0.to_bits() || (s0.is_nan() && s[i].is_nan()), "sin {}", x[i]);
                assert!(c[i].to_bits() == c0.to_bits() || (c0.is_nan() && c[i].is_nan()), "cos {}", x[i]);
            }
        }
        let xs: Vec<f64> = (-3000..=3000).map(|k| k as f64 * 1.1e-3).chain([0.0, -0.0, f64::NAN, 1e6]).collect();
        // Two lanes (a pose's angles) and eight (a batch of grid columns), on both sides of NO_REDUCTION.
        let edges = [[0.78, -0.7799999999999999].as_slice(), &[0.7799999999999999, 0.78]];
        for pair in xs.windows(2).chain(edges) {
            check::<2>(pair);
        }
        for batch in xs.windows(8) {
            check::<8>(batch);
        }
    }

    fn atan(x: f64) -> f64 {
        atan_ratio::<Plain>(x, 1.0)
    }

    #[test]
    fn acos_matches_std_to_an_ulp_in_both_flavours() {
        // Dense over [-1, 1], denser near 1 (small joint angles: 1 - x from 1e-16 up), the reduction's edge
        // at 1/2 and its neighbours, and the ends.
        let mut xs: Vec<f64> = (-100_000..=100_000).map(|k| k as f64 * 1e-5).collect();
        xs.extend((0..3000).map(|k| 1.0 - 10f64.powf(-16.0 + k as f64 * 0.005)));
        xs.extend([1.0, 1f64.next_down(), 0.0, 0.5, 0.5f64.next_down(), 0.5f64.next_up(), f64::MIN_POSITIVE]);
        each_flavour(|&Flavour { acos, .. }| {
            let mut worst = 0.0f64;
            for x in xs.iter().flat_map(|&x| [x, -x]) {
                let y = acos(x);
                // `max` would pass over a NaN.
                assert!(y.is_finite(), "acos({x}) = {y}");
                worst = worst.max(ulps(y, x.acos()));
            }
            assert!(worst <= 1.0, "worst {worst} ulp");
            for x in [0.0, -0.0, 0.5, -0.5, 1.0, -1.0] {
                assert_eq!(acos(x), x.acos(), "acos({x})");
            }
            // Outside [-1, 1], as std: NaN.
            for x in [1.0 + f64::EPSILON, -1.0 - f64::EPSILON, -1.5, f64::INFINITY, f64::NEG_INFINITY, f64::NAN] {
                assert!(acos(x).is_nan(), "acos({x}) = {}", acos(x));
            }
        });
    }

    #[test]
    fn atan_matches_std_to_an_ulp_or_two() {
        // Every reduction interval and its edges, both signs, tiny and huge arguments.
        let mut xs: Vec<f64> = (-40_000..=40_000).map(|k| k as f64 * 1.3e-4).collect();
        xs.extend((0..4000).map(|k| 10f64.powf(-300.0 + k as f64 * 0.155)));
        xs.extend([
            0.414_213_562_373_095_1,
            2.414_213_562_373_095,
            0.4375,
            2.4375,
            4.4e15,
            1e300,
            f64::INFINITY,
            f64::MIN_POSITIVE,
            0.0,
        ]);
        for x in xs.iter().flat_map(|&x| [x, -x]) {
            let (r, r0) = (atan(x), x.atan());
            let ulp = f64::EPSILON * r0.abs().max(f64::MIN_POSITIVE);
            assert!((r - r0).abs() <= 2.0 * ulp, "atan({x}) = {r} vs {r0}");
            assert_eq!(r.is_sign_negative(), r0.is_sign_negative(), "sign of atan({x})");
        }
        assert!(atan(f64::NAN).is_nan());
    }
}
