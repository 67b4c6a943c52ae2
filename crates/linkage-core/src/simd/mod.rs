//! The vector kernels: the one place where the library chooses a vector unit ([`dispatch`]), the
//! multiply-add flavours the kernels are generic over, the branch-free trigonometry they use ([`trig`]) and
//! the vectorised batch IK.

pub(crate) mod batch_ik;
pub(crate) mod trig;

/// `a * b + c`, fused where the CPU has FMA. The vectorised loops are compiled twice, with and without
/// the `fma` target feature; the generic path must not call libm's software `fma`.
pub(crate) trait MulAdd {
    fn madd(a: f64, b: f64, c: f64) -> f64;
}

/// Separate multiply and add: any CPU, and the scalar paths.
pub(crate) struct Plain;
impl MulAdd for Plain {
    #[inline(always)]
    fn madd(a: f64, b: f64, c: f64) -> f64 {
        a * b + c
    }
}

/// One fused instruction: only inside functions compiled with the `fma` target feature.
#[cfg(target_arch = "x86_64")]
pub(crate) struct Fused;
#[cfg(target_arch = "x86_64")]
impl MulAdd for Fused {
    #[inline(always)]
    fn madd(a: f64, b: f64, c: f64) -> f64 {
        a.mul_add(b, c)
    }
}

/// A vectorised kernel, compiled by [`dispatch`] once per vector unit: `run::<M>` is inlined into a copy
/// built for AVX-512, one for AVX2 (both with fused multiply-adds) and a portable one. Implementations mark
/// `run` `#[inline(always)]`, so that its loops are compiled inside each copy.
pub(crate) trait Kernel {
    type Output;
    fn run<M: MulAdd>(self) -> Self::Output;
}

/// `kernel` on the widest vector unit this CPU has: the one place where the library chooses one. The AVX
/// paths give the same bits as each other (the same fused operations, IEEE `sqrt` and division, lane by
/// lane); the portable path (separate multiply and add) may differ from them in the last bits.
#[inline]
pub(crate) fn dispatch<K: Kernel>(kernel: K) -> K::Output {
    #[cfg(target_arch = "x86_64")]
    {
        #[target_feature(enable = "avx512f,fma")]
        fn avx512<K: Kernel>(kernel: K) -> K::Output {
            kernel.run::<Fused>()
        }
        #[target_feature(enable = "avx2,fma")]
        fn avx2<K: Kernel>(kernel: K) -> K::Output {
            kernel.run::<Fused>()
        }
        use std::arch::is_x86_feature_detected as has;
        if has!("avx512f") && has!("fma") {
            // SAFETY: the CPU has just been checked for the features the function is compiled for. The AVX-512
            // copy is several times as fast as the portable one, on the workspace grid and the batch IK alike.
            return unsafe { avx512(kernel) };
        }
        if has!("avx2") && has!("fma") {
            // SAFETY: as above. The AVX2 copy is about twice as fast as the portable one on the workspace grid.
            return unsafe { avx2(kernel) };
        }
    }
    kernel.run::<Plain>()
}
