//! Batch inverse kinematics for large arrays of poses (the Python module's `ik`), written so the compiler
//! vectorises it: blocks of rows, each stage one loop over structure-of-arrays with no branches, and the
//! branch-free `sin_cos` and `atan` of [`crate::simd::trig`] in place of the libm calls (which cannot be
//! vectorised). Compiled once per vector width (AVX-512, AVX2, baseline) and chosen at run time.
//!
//! It solves the same equation with the same root selection as [`Linkage::ik`] (`ik::discriminant`,
//! `ik::root`): only fused multiply-adds in the elementary functions differ, by an ulp or so, and the
//! tests pin it to [`Linkage::ik`].

use std::mem::MaybeUninit;

use crate::ik::ActuatorIk;
use crate::model::geometry::{Actuator, FootRotation, Linkage};
use crate::simd::trig::{kernel_sin_cos, sin_cos_reduced, NO_REDUCTION, REDUCTION_RANGE};
use crate::simd::MulAdd;
use crate::FootAngles;

/// `[sign, zero]` of both servos that reports the model's angles.
pub(crate) const IDENTITY: [[f64; 2]; 2] = [[1.0, 0.0]; 2];

/// Rows per block: the block's working arrays (six of them) stay in the L1 cache.
const BLOCK: usize = 256;

/// A block's working arrays: the sines and cosines of `phi1`, `phi2`, and the two servo angles.
///
/// Aligned to a page, as the grid kernel's `ChunkAngles` (`workspace/kernel.rs`) and for the same reason:
/// where it fell within one, left to the stack's randomised start, changed the kernel's speed.
#[repr(align(4096))]
struct Scratch {
    sin: [[f64; BLOCK]; 2],
    cos: [[f64; BLOCK]; 2],
    angle: [[f64; BLOCK]; 2],
}

impl Linkage {
    /// The batch IK with each servo angle `a` reported as `sign a + zero` (`servo[k] = [sign, zero]`; the
    /// identity's `1 a + 0` is `a` to the bit).
    pub(crate) fn ik_batch_as(
        &self,
        phi: &[[f64; 2]],
        alpha: &mut [MaybeUninit<[f64; 2]>],
        reachable: &mut [MaybeUninit<bool>],
        servo: [[f64; 2]; 2],
    ) -> bool {
        struct BatchIk<'a, 'b> {
            linkage: &'a Linkage,
            phi: &'b [[f64; 2]],
            alpha: &'b mut [MaybeUninit<[f64; 2]>],
            reachable: &'b mut [MaybeUninit<bool>],
            servo: [[f64; 2]; 2],
        }
        impl crate::simd::Kernel for BatchIk<'_, '_> {
            type Output = bool;
            #[inline(always)]
            fn run<M: MulAdd>(self) -> bool {
                self.linkage.ik_batch_lanes::<M>(self.phi, self.alpha, self.reachable, self.servo)
            }
        }
        crate::simd::dispatch(BatchIk { linkage: self, phi, alpha, reachable, servo })
    }

    #[inline(always)]
    fn ik_batch_lanes<M: MulAdd>(
        &self,
        phi: &[[f64; 2]],
        alpha: &mut [MaybeUninit<[f64; 2]>],
        reachable: &mut [MaybeUninit<bool>],
        servo: [[f64; 2]; 2],
    ) -> bool {
        let n = phi.len();
        let mut all_finite = true;
        // Made once per call, not per block, so that its 12 KB are zeroed once, not for every 256 rows.
        let mut scratch = Scratch { sin: [[0.0; BLOCK]; 2], cos: [[0.0; BLOCK]; 2], angle: [[0.0; BLOCK]; 2] };
        for start in (0..n).step_by(BLOCK) {
            let (end, next_end) = ((start + BLOCK).min(n), (start + 2 * BLOCK).min(n));
            // The next block's input and output lines are asked for now, so that they arrive while this block
            // computes: on arrays far beyond the caches the loads would otherwise wait on memory.
            prefetch(phi[end..next_end].as_ptr().cast(), (next_end - end) * 16);
            prefetch(alpha[end..next_end].as_ptr().cast(), (next_end - end) * 16);
            let (rows, out, ok) = (&phi[start..end], &mut alpha[start..end], &mut reachable[start..end]);
            all_finite &= self.ik_block::<M>(rows, out, ok, &mut scratch, servo);
        }
        all_finite
    }

    /// At most `BLOCK` rows, in stages that are each one loop over the rows on plain arrays (structure of
    /// arrays), the shape the loop vectoriser handles: split the pairs, sines and cosines, both chains,
    /// join the pairs. Rows outside the reduction range (or NaN, infinite) are redone by [`Linkage::ik`].
    /// Returns whether every entry of `phi` was finite.
    #[inline(always)]
    fn ik_block<M: MulAdd>(
        &self,
        phi: &[[f64; 2]],
        alpha: &mut [MaybeUninit<[f64; 2]>],
        ok: &mut [MaybeUninit<bool>],
        scratch: &mut Scratch,
        servo: [[f64; 2]; 2],
    ) -> bool {
        let n = phi.len();
        assert!(n <= BLOCK && alpha.len() == n && ok.len() == n);
        // Reductions without early exit, so that they vectorise too; the second only where the first fails.
        let (small, in_range) = (|v: f64| v.abs() < NO_REDUCTION, |v: f64| v.abs() < REDUCTION_RANGE);
        let all_small = phi.iter().fold(true, |all, p| all & small(p[0]) & small(p[1]));
        let all_fast = all_small || phi.iter().fold(true, |all, p| all & in_range(p[0]) & in_range(p[1]));
        let Scratch { sin, cos, angle } = scratch;
        // Two copies of the loop, one per function: in one loop taking the function as a value (a closure or
        // a function pointer) the call is neither inlined nor vectorised.
        if all_small {
            // Every angle inside pi/4 (any ankle or hip in use): the kernels alone, the same bits without
            // the reduction and its quadrant selects.
            for (i, p) in phi.iter().enumerate() {
                for k in 0..2 {
                    (sin[k][i], cos[k][i]) = kernel_sin_cos::<M>(p[k]);
                }
            }
        } else {
            for (i, p) in phi.iter().enumerate() {
                for k in 0..2 {
                    (sin[k][i], cos[k][i]) = sin_cos_reduced::<M>(p[k]);
                }
            }
        }
        // One copy of the loop per pair of chain kinds, so that each is straight-line code.
        match (&self.chains()[0].actuator, &self.chains()[1].actuator) {
            (Actuator::Crank(a), Actuator::Crank(b)) => self.solve_rows::<M, _, _>(a, b, n, sin, cos, angle),
            (Actuator::Crank(a), Actuator::Linear(b)) => self.solve_rows::<M, _, _>(a, b, n, sin, cos, angle),
            (Actuator::Linear(a), Actuator::Crank(b)) => self.solve_rows::<M, _, _>(a, b, n, sin, cos, angle),
            (Actuator::Linear(a), Actuator::Linear(b)) => self.solve_rows::<M, _, _>(a, b, n, sin, cos, angle),
        }
        for i in 0..n {
            let a = [angle[0][i], angle[1][i]];
            let reach = !(a[0].is_nan() || a[1].is_nan());
            ok[i].write(reach);
            let reported = [servo[0][0] * a[0] + servo[0][1], servo[1][0] * a[1] + servo[1][1]];
            alpha[i].write(if reach { reported } else { [f64::NAN; 2] });
        }
        if all_fast {
            // Within the reduction range, so finite.
            return true;
        }
        for i in (0..n).filter(|&i| !(in_range(phi[i][0]) && in_range(phi[i][1]))) {
            let r = self.ik(FootAngles::new(phi[i][0], phi[i][1]));
            ok[i].write(r.is_ok());
            let report =
                |s: crate::ServoAngles| [servo[0][0] * s.alpha1 + servo[0][1], servo[1][0] * s.alpha2 + servo[1][1]];
            alpha[i].write(r.map_or([f64::NAN; 2], report));
        }
        phi.iter().all(|p| p[0].is_finite() && p[1].is_finite())
    }

    /// The actuator values of `n` poses from their sines and cosines, chain 1 by `a` and chain 2 by `b`
    /// (NaN where a chain cannot close).
    #[inline(always)]
    fn solve_rows<M: MulAdd, A: ActuatorIk, B: ActuatorIk>(
        &self,
        a: &A,
        b: &B,
        n: usize,
        sin: &[[f64; BLOCK]; 2],
        cos: &[[f64; BLOCK]; 2],
        angle: &mut [[f64; BLOCK]; 2],
    ) {
        let (p0, p1) = (self.foot[0], self.foot[1]);
        // Both chains in one loop body: each is a long chain of dependent steps (square root, division,
        // polynomial), and two independent ones per iteration give the out-of-order core work to overlap.
        for i in 0..n {
            let rot = FootRotation { c1: cos[0][i], s1: sin[0][i], c2: cos[1][i], s2: sin[1][i] };
            angle[0][i] = a.value::<M>(&p0.at(&rot), self.branch[0]);
            angle[1][i] = b.value::<M>(&p1.at(&rot), self.branch[1]);
        }
    }
}

/// Ask for the cache lines of the `bytes` bytes at `p` (into every cache level).
#[inline(always)]
fn prefetch(p: *const i8, bytes: usize) {
    #[cfg(target_arch = "x86_64")]
    if bytes > 0 {
        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        // Every 64 bytes, and the last byte: the range need not start on a line.
        for offset in (0..bytes).step_by(64).chain([bytes - 1]) {
            // SAFETY: a prefetch only hints; it reads nothing and cannot fault. Kept for arrays beyond the caches,
            // where the batch is measurably faster with it (there is no safe prefetch in stable Rust).
            unsafe { _mm_prefetch::<_MM_HINT_T0>(p.wrapping_add(offset)) };
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (p, bytes);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{OutSlice as _, PaperDesign, ServoConvention};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Whether the input was finite, from each of the kernel's three paths (small angles, the reduction
    /// range, beyond it).
    #[test]
    fn batch_says_whether_the_input_was_finite() {
        let linkage = PaperDesign::paper_solution_2().linkage().unwrap();
        let finite = |phi: &[[f64; 2]]| {
            let (mut alpha, mut ok) = (vec![[0.0; 2]; phi.len()], vec![false; phi.len()]);
            linkage.ik_batch(phi, &mut alpha[..], &mut ok[..], ServoConvention::Model).unwrap()
        };
        assert!(finite(&[[0.1, -0.2]; 300]) && finite(&[[1.2, 0.3]; 300]) && finite(&[[2e6, 0.1], [0.0, 0.0]]));
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let mut phi = vec![[0.1, -0.2]; 600];
            phi[599] = [0.0, bad];
            assert!(!finite(&phi), "{bad}");
            phi[599] = [bad, 1.2];
            assert!(!finite(&phi), "{bad}");
        }
        assert!(finite(&[]));
    }

    #[test]
    fn batch_equals_scalar_ik() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for design in [PaperDesign::paper_solution_1(), PaperDesign::paper_solution_3(), PaperDesign::paper_figure_4()]
        {
            let linkage = design.linkage().unwrap();
            // Blocks 1-8 (rows 256-2303) inside pi/4, where the sines and cosines skip the reduction; the
            // others beyond it, so both ways are checked.
            let range = |i: usize| if (BLOCK..9 * BLOCK).contains(&i) { 0.77 } else { 1.2 };
            let mut phi: Vec<[f64; 2]> = (0..5003)
                .map(|i| [rng.random_range(-range(i)..range(i)), rng.random_range(-range(i)..range(i))])
                .collect();
            phi[17] = [f64::NAN, 0.0];
            phi[40] = [2e6, 0.1];
            phi[41] = [0.0, f64::INFINITY];
            let mut alpha = vec![[0.0; 2]; phi.len()];
            let mut ok = vec![false; phi.len()];
            // The generic path (any CPU) first: it must agree with the dispatched one to the last ulp
            // or two, and both with the scalar IK.
            // Into memory holding a sentinel, to see that every entry is written (the uninitialised case).
            let (mut generic, mut generic_ok) = (vec![[-777.0; 2]; phi.len()], vec![true; phi.len()]);
            let (alpha_out, ok_out) = (generic.as_mut_slice().into_uninit(), generic_ok.as_mut_slice().into_uninit());
            assert!(
                !linkage.ik_batch_lanes::<crate::simd::Plain>(&phi, alpha_out, ok_out, IDENTITY),
                "rows 17 and 41 are not finite"
            );
            assert!(generic.iter().all(|a| a[0] != -777.0 && a[1] != -777.0));
            assert!(generic_ok.iter().zip(&generic).all(|(ok, a)| *ok != a[0].is_nan()));
            assert!(!linkage.ik_batch(&phi, &mut alpha[..], &mut ok[..], ServoConvention::Model).unwrap());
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

    /// Firmware angles are the model's through each servo's sign and zero, as `ik_firmware` gives them, on the
    /// humanoid example (one servo mirrored) with both zeros offset; outputs of the wrong length are an error naming them.
    #[test]
    fn batch_reports_the_convention_asked_for() {
        let text = include_str!("../../../../designs/humanoid-example.toml")
            .replacen("servo_zero_deg = 0", "servo_zero_deg = 30", 1)
            .replacen("servo_zero_deg = 0", "servo_zero_deg = -12.5", 1);
        let file = crate::DesignFile::from_toml_str(&text).unwrap();
        let linkage = file.linkage().unwrap();
        let phi: Vec<[f64; 2]> =
            (0..700).map(|i| [0.4 * (i as f64 * 0.7).sin(), 0.3 * (i as f64 * 1.3).cos()]).collect();
        let (mut model, mut firmware) = (vec![[0.0; 2]; phi.len()], vec![[0.0; 2]; phi.len()]);
        let mut ok = vec![false; phi.len()];
        linkage.ik_batch(&phi, &mut model[..], &mut ok[..], ServoConvention::Model).unwrap();
        linkage.ik_batch(&phi, &mut firmware[..], &mut ok[..], ServoConvention::Firmware).unwrap();
        let mut checked = 0;
        for (i, p) in phi.iter().enumerate() {
            if let Ok(want) = linkage.ik_firmware(FootAngles::new(p[0], p[1])) {
                assert!((firmware[i][0] - want.alpha1).abs() < 1e-13 && (firmware[i][1] - want.alpha2).abs() < 1e-13);
                assert!((firmware[i][0] - model[i][0]).abs() > 0.1, "row {i}: the convention must change the angle");
                checked += 1;
            }
        }
        assert!(checked > 600, "{checked}");
        let err = linkage.ik_batch(&phi, &mut model[..3], &mut ok[..], ServoConvention::Model).unwrap_err();
        assert!(err.to_string().contains("alpha length"), "{err}");
    }
}
