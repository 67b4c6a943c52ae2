//! The work of `linkage_ik`, `linkage_fk` (warm start) and `linkage_jacobian` done in Rust on the core,
//! over the sweep of poses that `c/bench/bench_capi.c` times from C: the reference of both benches. Each call
//! is out of line (`#[inline(never)]`), as a call from C is, so the compiler cannot fold a loop of calls.

use std::hint::black_box;

use linkage_core::fk::{FkSolver, Newton};
use linkage_core::{DesignFile, FootAngles, Linkage, ServoAngles};

/// Poses in the sweep.
pub const POSES: usize = 1000;

/// The design file both benches and bench_capi.c read.
pub const DESIGN: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../designs/paper-2.toml");

/// paper-2's linkage and limit, the sweep of bench_capi.c (+-0.12 rad, pitch once and roll three times
/// round) and its firmware servo angles.
pub struct Work {
    pub linkage: Linkage,
    pub limit: f64,
    pub q: Vec<[f64; 2]>,
    pub servo: Vec<[f64; 2]>,
}

impl Work {
    pub fn paper_2() -> Self {
        let file = DesignFile::from_path(std::path::Path::new(DESIGN)).unwrap();
        let (linkage, limit) = (file.linkage().unwrap(), file.joint_limit().unwrap());
        let q: Vec<[f64; 2]> = (0..POSES)
            .map(|i| {
                let s = 2.0 * std::f64::consts::PI * i as f64 / POSES as f64;
                [0.12 * s.sin(), 0.12 * (3.0 * s).cos()]
            })
            .collect();
        let servo = q
            .iter()
            .map(|p| {
                let a = linkage.to_firmware(linkage.ik(FootAngles::new(p[0], p[1])).unwrap());
                [a.alpha1, a.alpha2]
            })
            .collect();
        Self { linkage, limit, q, servo }
    }

    /// `linkage_ik`'s work at pose `i`: IK, firmware angles and the limit test.
    #[inline(never)]
    pub fn ik(&self, i: usize) {
        let (l, p) = (&self.linkage, self.q[i]);
        let phi = FootAngles::new(p[0], p[1]);
        let alpha = l.ik(black_box(phi)).unwrap();
        let within = l.within_limits(&l.joint_angles(phi, alpha), alpha, self.limit);
        black_box((l.to_firmware(alpha), within));
    }

    /// `linkage_fk`'s work at pose `i`, started from the sweep's previous pose: Newton and the limit test.
    #[inline(never)]
    pub fn fk_warm(&self, newton: &Newton, i: usize) {
        let l = &self.linkage;
        let (a, s) = (self.servo[i], self.q[(i + POSES - 1) % POSES]);
        let alpha = l.from_firmware(ServoAngles::new(a[0], a[1]));
        let sol = newton.solve(black_box(alpha), FootAngles::new(s[0], s[1])).unwrap();
        let within = l.within_limits(&l.joint_angles(sol.phi, alpha), alpha, self.limit);
        black_box((sol.phi, within));
    }

    /// `linkage_jacobian`'s work at pose `i`: IK, `J`, and its columns in firmware signs.
    #[inline(never)]
    pub fn jacobian(&self, i: usize) {
        let (l, p) = (&self.linkage, self.q[i]);
        let phi = FootAngles::new(p[0], p[1]);
        let j = l.velocity_jacobian(phi, l.ik(black_box(phi)).unwrap()).unwrap();
        let [s1, s2] = l.servo_signs();
        black_box([j[(0, 0)] * s1, j[(0, 1)] * s2, j[(1, 0)] * s1, j[(1, 1)] * s2]);
    }
}
