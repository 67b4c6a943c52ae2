//! Batch inverse kinematics for large arrays of poses (the Python module's `ik`), written so the compiler
//! vectorises it: lanes of poses in structure-of-arrays form, no branches in the lane loops, and
//! polynomial `sin`, `cos` and `atan` in place of the libm calls (which cannot be vectorised, and whose
//! `atan` alone costs more than the rest of the IK).
//!
//! It solves the same equation with the same root selection as [`Linkage::ik`] (`ik::discriminant`,
//! `ik::tan_half_root`, `Chain::ik_coefficients`): only the elementary functions differ, by a few ulp,
//! and the tests pin it to [`Linkage::ik`].

use crate::geometry::{FootRotation, Linkage};
use crate::ik::{discriminant, tan_half_root};
use crate::FootAngles;

/// `a * b + c`, fused where the CPU has FMA (the generic path must not call libm's software `fma`).
trait MulAdd {
    fn madd(a: f64, b: f64, c: f64) -> f64;
}

/// Separate multiply and add: any CPU.
struct Plain;
impl MulAdd for Plain {
    #[inline(always)]
    fn madd(a: f64, b: f64, c: f64) -> f64 {
        a * b + c
    }
}

/// One fused instruction: only inside functions compiled with the `fma` target feature.
#[cfg(target_arch = "x86_64")]
struct Fused;
#[cfg(target_arch = "x86_64")]
impl MulAdd for Fused {
    #[inline(always)]
    fn madd(a: f64, b: f64, c: f64) -> f64 {
        a.mul_add(b, c)
    }
}

/// Horner: `c[0] + z (c[1] + z (c[2] + ...))`.
#[inline(always)]
fn horner<M: MulAdd, const N: usize>(z: f64, c: &[f64; N]) -> f64 {
    let mut p = 0.0;
    for &ck in c.iter().rev() {
        p = M::madd(z, p, ck);
    }
    p
}

/// `(-1)^n / (2n + 1)!`, `n = 1..=7`: `sin r = r + r z (...)`.
const SIN_TAYLOR: [f64; 7] = [
    -1.0 / 6.0,
    1.0 / 120.0,
    -1.0 / 5040.0,
    1.0 / 362_880.0,
    -1.0 / 39_916_800.0,
    1.0 / 6_227_020_800.0,
    -1.0 / 1_307_674_368_000.0,
];

/// `(-1)^n / (2n)!`, `n = 0..=8`: `cos r = 1 - z/2 + ...`.
const COS_TAYLOR: [f64; 9] = [
    1.0,
    -0.5,
    1.0 / 24.0,
    -1.0 / 720.0,
    1.0 / 40_320.0,
    -1.0 / 3_628_800.0,
    1.0 / 479_001_600.0,
    -1.0 / 87_178_291_200.0,
    1.0 / 20_922_789_888_000.0,
];

/// Poses per lane group: 8 doubles fill an AVX-512 register, or two AVX2 ones.
const LANES: usize = 8;

/// Above this `|phi|` (radians) the three-part reduction by `pi/2` loses digits; such lanes (and NaN or
/// infinity) go through [`Linkage::ik`] instead.
const FAST_RANGE: f64 = 1.0e5;

// pi/2 in three parts: the first two have 33 significant bits, so `j * part` is exact for |j| < 2^20.
const PIO2_1: f64 = 1.570_796_326_734_125_6;
const PIO2_2: f64 = 6.077_100_506_303_966e-11;
const PIO2_3: f64 = 2.022_266_248_795_950_6e-21;

/// `(sin x, cos x)` for `|x| <= FAST_RANGE`: Cody-Waite reduction to `|r| <= pi/4`, then Taylor
/// polynomials whose truncation error is below 1e-17 there.
#[inline(always)]
fn sin_cos<M: MulAdd>(x: f64) -> (f64, f64) {
    // Round to nearest integer with the 1.5 * 2^52 trick (valid for |j| < 2^51).
    const ROUND: f64 = 6_755_399_441_055_744.0;
    let j = (x * std::f64::consts::FRAC_2_PI + ROUND) - ROUND;
    let r = ((x - j * PIO2_1) - j * PIO2_2) - j * PIO2_3;
    let z = r * r;
    let s = M::madd(r * z, horner::<M, 7>(z, &SIN_TAYLOR), r);
    let c = horner::<M, 9>(z, &COS_TAYLOR);
    // Quadrant j mod 4: 0 (s, c), 1 (c, -s), 2 (-s, -c), 3 (-c, s).
    let q = j - 4.0 * (j * 0.25).floor();
    let odd = q == 1.0 || q == 3.0;
    let (sn, cs) = if odd { (c, s) } else { (s, c) };
    let sin = if q >= 2.0 { -sn } else { sn };
    let cos = if q == 1.0 || q == 2.0 { -cs } else { cs };
    (sin, cos)
}

/// Cephes' rational approximation `atan u = u + u z P(z) / Q(z)`, `z = u^2`, `0 <= u <= 0.66` (peak
/// relative error 2.6e-18): `P` and `Q` in ascending powers of `z`.
const ATAN_P: [f64; 5] = [
    -64.85021904942025,
    -122.88666844901361,
    -75.00855792314705,
    -16.157537187333652,
    -0.8750608600031904,
];
const ATAN_Q: [f64; 6] = [
    194.5506571482614,
    485.3903996359137,
    432.88106049129027,
    165.02700983169885,
    24.858464901423062,
    1.0,
];

/// `atan x` for any `x` (NaN propagates), after Cephes: reduction to `[0, 0.66]` by
/// `atan x = pi/2 - atan(1/x)` and `atan x = pi/4 + atan((x - 1)/(x + 1))`, then the rational
/// approximation; the low bits of `pi/2` and `pi/4` are added back.
#[inline(always)]
fn atan<M: MulAdd>(x: f64) -> f64 {
    const TAN_3PI_8: f64 = 2.414_213_562_373_095; // 1 + sqrt 2
    /// `pi/2 - FRAC_PI_2` as doubles.
    const MOREBITS: f64 = 6.123_233_995_736_766e-17;
    let a = x.abs();
    let big = a > TAN_3PI_8;
    let mid = a > 0.66;
    // Both divisions are evaluated in every lane and the right one selected: no branch.
    let inv = -1.0 / a;
    let shifted = (a - 1.0) / (a + 1.0);
    let u = if big { inv } else if mid { shifted } else { a };
    let base = if big { std::f64::consts::FRAC_PI_2 } else if mid { std::f64::consts::FRAC_PI_4 } else { 0.0 };
    let more = if big { MOREBITS } else if mid { 0.5 * MOREBITS } else { 0.0 };
    let z = u * u;
    let ratio = horner::<M, 5>(z, &ATAN_P) / horner::<M, 6>(z, &ATAN_Q);
    let r = base + (M::madd(u * z, ratio, u) + more);
    r.copysign(x)
}

impl Linkage {
    /// Servo angles of many poses at once: row `i` of `phi` (`[phi1, phi2]`, radians) gives row `i` of
    /// `alpha` and `reachable[i]`; unreachable rows (and rows with NaN or infinity) are NaN and `false`.
    /// Same results as [`Linkage::ik`] to a few ulp, several times faster on long arrays.
    ///
    /// # Panics
    /// If the three slices do not have the same length.
    pub fn ik_batch(&self, phi: &[[f64; 2]], alpha: &mut [[f64; 2]], reachable: &mut [bool]) {
        assert!(phi.len() == alpha.len() && phi.len() == reachable.len(), "ik_batch: slices of different lengths");
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
            // SAFETY: the CPU has the features the function is compiled for.
            unsafe { self.ik_batch_avx2(phi, alpha, reachable) };
            return;
        }
        self.ik_batch_lanes::<Plain>(phi, alpha, reachable);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn ik_batch_avx2(&self, phi: &[[f64; 2]], alpha: &mut [[f64; 2]], reachable: &mut [bool]) {
        self.ik_batch_lanes::<Fused>(phi, alpha, reachable);
    }

    #[inline(always)]
    fn ik_batch_lanes<M: MulAdd>(&self, phi: &[[f64; 2]], alpha: &mut [[f64; 2]], reachable: &mut [bool]) {
        let groups = phi.chunks(LANES).zip(alpha.chunks_mut(LANES)).zip(reachable.chunks_mut(LANES));
        for ((p, a), ok) in groups {
            let fast = p.len() == LANES && p.iter().flatten().all(|x| x.abs() <= FAST_RANGE);
            if fast {
                self.ik_lanes::<M>(p.try_into().expect("full group"), a, ok);
            } else {
                for ((p, a), ok) in p.iter().zip(a.iter_mut()).zip(ok.iter_mut()) {
                    let r = self.ik(FootAngles::new(p[0], p[1]));
                    *ok = r.is_ok();
                    *a = r.map_or([f64::NAN; 2], |s| [s.alpha1, s.alpha2]);
                }
            }
        }
    }

    /// One full group of finite poses with `|phi| <= FAST_RANGE`. Each stage is its own loop over the
    /// lanes on plain arrays, the shape the loop vectoriser handles.
    #[inline(always)]
    fn ik_lanes<M: MulAdd>(&self, phi: &[[f64; 2]; LANES], alpha: &mut [[f64; 2]], ok: &mut [bool]) {
        let mut rot = [FootRotation { c1: 1.0, s1: 0.0, c2: 1.0, s2: 0.0 }; LANES];
        for l in 0..LANES {
            let (s1, c1) = sin_cos::<M>(phi[l][0]);
            let (s2, c2) = sin_cos::<M>(phi[l][1]);
            rot[l] = FootRotation { c1, s1, c2, s2 };
        }
        let mut t = [[0.0; LANES]; 2];
        let mut reach = [true; LANES];
        for (k, chain) in self.chains().iter().enumerate() {
            let p = chain.spec().p;
            let sign = self.branch[k];
            for l in 0..LANES {
                let e = chain.ik_coefficients(&rot[l].apply(&p));
                let disc = discriminant(e);
                reach[l] &= disc >= 0.0;
                t[k][l] = tan_half_root(e, sign, disc.max(0.0).sqrt());
            }
        }
        let mut angle = [[0.0; LANES]; 2];
        for k in 0..2 {
            for l in 0..LANES {
                angle[k][l] = 2.0 * atan::<M>(t[k][l]);
            }
        }
        for l in 0..LANES {
            ok[l] = reach[l];
            alpha[l] = if reach[l] { [angle[0][l], angle[1][l]] } else { [f64::NAN; 2] };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::PaperDesign;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn ulps(a: f64, b: f64) -> f64 {
        (a - b).abs() / (f64::EPSILON * a.abs().max(b.abs()).max(f64::MIN_POSITIVE))
    }

    #[test]
    fn sin_cos_match_libm() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let mut worst = 0.0f64;
        for i in 0..200_000 {
            let range = if i % 2 == 0 { 4.0 } else { FAST_RANGE };
            let x: f64 = rng.random_range(-range..range);
            let (s, c) = sin_cos::<Plain>(x);
            // Absolute error relative to 1: near a zero of sin or cos the reduced argument's own
            // rounding (~1e-16 * |x| / 2^52 ulp) dominates any relative measure.
            worst = worst.max((s - x.sin()).abs()).max((c - x.cos()).abs());
        }
        assert!(worst < 5e-16, "worst {worst:e}");
        for x in [0.0, -0.0, 1e-300, std::f64::consts::FRAC_PI_4, 0.5, -2.0, 3.0] {
            let (s, c) = sin_cos::<Plain>(x);
            assert!(ulps(s, x.sin()) <= 2.0 && ulps(c, x.cos()) <= 2.0, "x = {x}");
        }
    }

    #[test]
    fn atan_matches_libm() {
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let mut worst = 0.0f64;
        for i in 0..200_000 {
            let scale = [1e-3, 0.5, 1.0, 3.0, 1e3, 1e12][i % 6];
            let x: f64 = rng.random_range(-scale..scale);
            worst = worst.max(ulps(atan::<Plain>(x), x.atan()));
        }
        assert!(worst <= 3.0, "worst {worst} ulp");
        for (x, want) in [(f64::INFINITY, std::f64::consts::FRAC_PI_2), (f64::NEG_INFINITY, -std::f64::consts::FRAC_PI_2)] {
            assert_eq!(atan::<Plain>(x), want);
        }
        assert!(atan::<Plain>(f64::NAN).is_nan());
        assert_eq!(atan::<Plain>(0.0), 0.0);
    }

    #[test]
    fn batch_equals_scalar_ik() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for design in [PaperDesign::paper_solution_1(), PaperDesign::paper_solution_3(), PaperDesign::paper_figure_4()] {
            let linkage = design.linkage().unwrap();
            let mut phi: Vec<[f64; 2]> =
                (0..5003).map(|_| [rng.random_range(-1.2..1.2), rng.random_range(-1.2..1.2)]).collect();
            phi[17] = [f64::NAN, 0.0];
            phi[40] = [2e6, 0.1];
            phi[41] = [0.0, f64::INFINITY];
            let mut alpha = vec![[0.0; 2]; phi.len()];
            let mut ok = vec![false; phi.len()];
            // The generic path (any CPU) first: it must agree with the dispatched one to the last ulp
            // or two, and both with the scalar IK.
            linkage.ik_batch_lanes::<Plain>(&phi, &mut alpha, &mut ok);
            let generic = alpha.clone();
            linkage.ik_batch(&phi, &mut alpha, &mut ok);
            for (g, a) in generic.iter().zip(&alpha) {
                assert!((g[0] - a[0]).abs() < 1e-14 || (g[0].is_nan() && a[0].is_nan()));
            }
            let (mut n_ok, mut n_bad) = (0, 0);
            for i in 0..phi.len() {
                match linkage.ik(FootAngles::new(phi[i][0], phi[i][1])) {
                    Ok(s) => {
                        assert!(ok[i], "row {i}");
                        assert!((alpha[i][0] - s.alpha1).abs() < 1e-13 && (alpha[i][1] - s.alpha2).abs() < 1e-13);
                        n_ok += 1;
                    }
                    Err(_) => {
                        assert!(!ok[i] && alpha[i][0].is_nan() && alpha[i][1].is_nan(), "row {i}");
                        n_bad += 1;
                    }
                }
            }
            assert!(n_ok > 1000 && n_bad > 100, "{n_ok} {n_bad}");
        }
    }
}
