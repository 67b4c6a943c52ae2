//! Scalar `sin_cos` and `atan` for the per-pose hot paths (IK, the FK solvers' iterates).
//!
//! The standard library calls libm through the PLT, computes sine and cosine separately with full-range
//! reduction, and glibc's `atan` is a correctly-rounding routine with slow paths. These are fdlibm's
//! kernels, inlined: within an ulp or two of libm (tested below), a few nanoseconds cheaper each, and
//! the difference is most of what a closed-form IK costs.

/// `(sin x, cos x)` to within about one ulp for `|x| < 1e5` (the standard library beyond, and for NaN).
///
/// The solvers spend most of their time on the sines and cosines of their iterates; the standard
/// library computes sine and cosine in two separate calls with full-range reduction. This is one
/// Cody-Waite reduction by `pi/2` (exact for `|x| < 1e5`: `PIO2_HI` has 33 significant bits) and the
/// minimax kernels of fdlibm's `__kernel_sin` / `__kernel_cos` on `[-pi/4, pi/4]` (coefficients from
/// fdlibm, Copyright (C) 1993 Sun Microsystems: "Permission to use, copy, modify, and distribute this
/// software is freely granted, provided that this notice is preserved").
#[inline]
pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    const INV_PIO2: f64 = std::f64::consts::FRAC_2_PI;
    #[allow(clippy::excessive_precision)] // fdlibm's constants, as published
    const PIO2_HI: f64 = 1.570_796_326_734_125_614_17;
    #[allow(clippy::excessive_precision)]
    const PIO2_LO: f64 = 6.077_100_506_506_192_249_32e-11;
    if !(x.abs() < 1e5) {
        return x.sin_cos();
    }
    // Round to nearest by the 1.5 * 2^52 trick: `f64::round` is a library call without SSE4.1.
    const TO_INT: f64 = 6_755_399_441_055_744.0;
    let n = (x * INV_PIO2 + TO_INT) - TO_INT;
    let r = (x - n * PIO2_HI) - n * PIO2_LO;
    let (sin, cos) = kernel_sin_cos(r);
    match (n as i64) & 3 {
        0 => (sin, cos),
        1 => (cos, -sin),
        2 => (-sin, -cos),
        _ => (-cos, sin),
    }
}

/// [`sin_cos`] of two angles, `([sin x0, sin x1], [cos x0, cos x1])`, bit for bit: when both are below
/// 0.78 (inside `pi/4`, where [`sin_cos`] reduces by nothing) as the kernels alone, two lanes at once;
/// else one by one.
#[inline(always)]
pub(crate) fn sin_cos2(x: [f64; 2]) -> ([f64; 2], [f64; 2]) {
    const NO_REDUCTION: f64 = 0.78;
    if !(x[0].abs() < NO_REDUCTION && x[1].abs() < NO_REDUCTION) {
        return sin_cos2_reduced(x);
    }
    let (s0, c0) = kernel_sin_cos(x[0]);
    let (s1, c1) = kernel_sin_cos(x[1]);
    ([s0, s1], [c0, c1])
}

#[inline(never)]
fn sin_cos2_reduced(x: [f64; 2]) -> ([f64; 2], [f64; 2]) {
    let (s0, c0) = sin_cos(x[0]);
    let (s1, c1) = sin_cos(x[1]);
    ([s0, s1], [c0, c1])
}

/// fdlibm's `__kernel_sin` / `__kernel_cos` (tail `y = 0`) on `[-pi/4, pi/4]`.
#[inline(always)]
#[allow(clippy::excessive_precision)] // fdlibm's constants, as published
fn kernel_sin_cos(r: f64) -> (f64, f64) {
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
    let sr = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    let sin = r + z * r * (S1 + z * sr);
    let cr = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let one_minus = 1.0 - hz;
    let cos = one_minus + (((1.0 - one_minus) - hz) + z * cr);
    (sin, cos)
}

/// `atan x` to within an ulp or two (fdlibm's `s_atan.c`: reduction to `|x| < 7/16` by the arctangents
/// of 0.5, 1, 1.5 and infinity, stored as hi/lo pairs, then an odd polynomial of degree 23). Same
/// provenance and notice as [`sin_cos`]. NaN gives NaN, `+-inf` gives `+-pi/2`.
#[inline]
// fdlibm's constants, as published: ATAN_HI[1] and [3] are pi/4 and pi/2, kept beside their low parts.
#[allow(clippy::excessive_precision, clippy::approx_constant)]
pub(crate) fn atan(x: f64) -> f64 {
    const ATAN_HI: [f64; 4] = [
        4.636_476_090_008_060_935_15e-01,
        7.853_981_633_974_482_789_99e-01,
        9.827_937_232_473_290_540_82e-01,
        1.570_796_326_794_896_558_00e+00,
    ];
    const ATAN_LO: [f64; 4] = [
        2.269_877_745_296_168_709_24e-17,
        3.061_616_997_868_383_017_93e-17,
        1.390_331_103_123_099_845_16e-17,
        6.123_233_995_736_766_035_87e-17,
    ];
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
    let a = x.abs();
    if !(a < 4.4e15) {
        // |x| >= 2^52 or NaN: atan is pi/2 to double precision.
        return if a.is_nan() { x } else { (ATAN_HI[3] + ATAN_LO[3]).copysign(x) };
    }
    let (id, t) = if a < 0.4375 {
        (None, a)
    } else if a < 0.6875 {
        (Some(0), (2.0 * a - 1.0) / (2.0 + a))
    } else if a < 1.1875 {
        (Some(1), (a - 1.0) / (a + 1.0))
    } else if a < 2.4375 {
        (Some(2), (a - 1.5) / (1.0 + 1.5 * a))
    } else {
        (Some(3), -1.0 / a)
    };
    let z = t * t;
    let w = z * z;
    // fdlibm's two polynomials in w (odd and even coefficients), each in Estrin's scheme: the IK waits on
    // this result, and Estrin halves the chain of dependent multiply-adds.
    let w2 = w * w;
    let w4 = w2 * w2;
    let s1 = z * ((AT[0] + w * AT[2]) + w2 * (AT[4] + w * AT[6]) + w4 * (AT[8] + w * AT[10]));
    let s2 = w * ((AT[1] + w * AT[3]) + w2 * (AT[5] + w * AT[7]) + w4 * AT[9]);
    let r = match id {
        None => t - t * (s1 + s2),
        Some(i) => ATAN_HI[i] - ((t * (s1 + s2) - ATAN_LO[i]) - t),
    };
    r.copysign(x)
}

#[cfg(test)]
mod tests {
    use super::{atan, sin_cos};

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

    #[test]
    fn sin_cos2_is_sin_cos_bit_for_bit() {
        let xs: Vec<f64> = (-3000..=3000).map(|k| k as f64 * 1.1e-3).chain([0.0, -0.0, f64::NAN, 1e6]).collect();
        for pair in xs.windows(2).chain([[0.78, -0.7799999999999999].as_slice(), &[0.7799999999999999, 0.78]]) {
            let (s, c) = super::sin_cos2([pair[0], pair[1]]);
            for i in 0..2 {
                let (s0, c0) = sin_cos(pair[i]);
                assert!(s[i].to_bits() == s0.to_bits() || (s0.is_nan() && s[i].is_nan()), "sin {}", pair[i]);
                assert!(c[i].to_bits() == c0.to_bits() || (c0.is_nan() && c[i].is_nan()), "cos {}", pair[i]);
            }
        }
    }

    #[test]
    fn atan_matches_std_to_an_ulp_or_two() {
        // Every reduction interval and its edges, both signs, tiny and huge arguments.
        let mut xs: Vec<f64> = (-40_000..=40_000).map(|k| k as f64 * 1.3e-4).collect();
        xs.extend((0..4000).map(|k| 10f64.powf(-300.0 + k as f64 * 0.155)));
        xs.extend([0.4375, 0.6875, 1.1875, 2.4375, 4.4e15, 1e300, f64::INFINITY, f64::MIN_POSITIVE, 0.0]);
        for x in xs.iter().flat_map(|&x| [x, -x]) {
            let (r, r0) = (atan(x), x.atan());
            let ulp = f64::EPSILON * r0.abs().max(f64::MIN_POSITIVE);
            assert!((r - r0).abs() <= 2.0 * ulp, "atan({x}) = {r} vs {r0}");
            assert_eq!(r.is_sign_negative(), r0.is_sign_negative(), "sign of atan({x})");
        }
        assert!(atan(f64::NAN).is_nan());
    }
}
