//! Geometry: one kinematic chain, the validated two-chain [`Linkage`], and the paper's [`PaperDesign`].
//!
//! Frames and symbols follow docs/model.md (Mechanism, frames, units; Geometry): the shank frame
//! `(x1, y1, z1)`, millimetres.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::error::{invalid, ChainId, LinkageError, Result};
use crate::ik;

/// Default `B` of all the paper's designs, mm.
pub const PAPER_B_MM: f64 = 68.4;

/// The largest coordinate or length a linkage may have, mm (a kilometre), and the shortest of its lengths
/// that must be positive (a nanometre: the rod, and the paper design's `A`, `B`, `L2`). Far outside any
/// joint this library is for; the bounds keep the workspace kernel's homogeneous quantities, which grow
/// with the 24th power of the lengths, clear of overflow and of subnormal numbers (a design scaled far
/// beyond them has valid poses judged singular, and `eta = inf`).
pub const MAX_LENGTH_MM: f64 = 1e6;
/// See [`MAX_LENGTH_MM`].
pub const MIN_LENGTH_MM: f64 = 1e-6;

/// Foot orientation `R(phi) = Ry(phi1) * Rz(phi2)` (paper eq. 1), kept as its sines and cosines
/// so that a grid can reuse them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FootRotation {
    /// `cos phi1`
    pub c1: f64,
    /// `sin phi1`
    pub s1: f64,
    /// `cos phi2`
    pub c2: f64,
    /// `sin phi2`
    pub s2: f64,
}

impl FootRotation {
    /// The rotation of a pose.
    #[inline]
    pub fn new(phi: crate::FootAngles) -> Self {
        let ([s1, s2], [c1, c2]) = crate::simd::trig::sin_cos_lanes([phi.phi1, phi.phi2]);
        Self { c1, s1, c2, s2 }
    }

    /// `Rz(phi2) v`.
    #[inline]
    pub fn rz(&self, v: &Vector3<f64>) -> Vector3<f64> {
        Vector3::new(self.c2 * v.x - self.s2 * v.y, self.s2 * v.x + self.c2 * v.y, v.z)
    }

    /// `Ry(phi1) v`.
    #[inline]
    pub fn ry(&self, v: &Vector3<f64>) -> Vector3<f64> {
        Vector3::new(self.c1 * v.x + self.s1 * v.z, v.y, -self.s1 * v.x + self.c1 * v.z)
    }

    /// `R(phi) v`.
    #[inline]
    pub fn apply(&self, v: &Vector3<f64>) -> Vector3<f64> {
        self.ry(&self.rz(v))
    }

    /// The axis of `phi2` in the shank frame, `Ry(phi1) z`: `dR/dphi2 v = axis2 x (R v)`.
    #[inline]
    pub fn phi2_axis(&self) -> Vector3<f64> {
        Vector3::new(self.s1, 0.0, self.c1)
    }

    /// The 3x3 matrix.
    pub fn matrix(&self) -> nalgebra::Matrix3<f64> {
        let (c1, s1, c2, s2) = (self.c1, self.s1, self.c2, self.s2);
        nalgebra::Matrix3::new(c1 * c2, -c1 * s2, s1, s2, c2, 0.0, -s1 * c2, s1 * s2, c1)
    }
}

/// Rotation of `v` about the unit axis `n` by the angle whose cosine and sine are given (Rodrigues).
#[inline]
pub(crate) fn rotate_about(n: &Vector3<f64>, cos: f64, sin: f64, v: &Vector3<f64>) -> Vector3<f64> {
    let par = n * n.dot(v);
    par + (v - par) * cos + n.cross(v) * sin
}

/// One servo-crank-rod chain (docs/model.md, Geometry), in the shank frame, mm.
///
/// Crank tip: `q(alpha) = s + Rot(n, alpha) r`; closure: `|q(alpha) - R(phi) p| = l`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "ChainSpec", into = "ChainSpec")]
pub struct Chain {
    spec: ChainSpec,
    // Derived once: the crank split along and across the axis, and the axis cross crank; for the IK the
    // crank circle's centre `s + r_par` and `|r_perp|^2 - l^2`, which every pose would otherwise recompute.
    r_par: Vector3<f64>,
    pub(crate) r_perp: Vector3<f64>,
    pub(crate) n_cross_r: Vector3<f64>,
    pub(crate) circle_centre: Vector3<f64>,
    pub(crate) e3_offset: f64,
}

/// The user-facing description of a [`Chain`]: what a designer measures.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ChainSpec {
    /// A point on the servo axis, shank frame, mm.
    pub s: Vector3<f64>,
    /// The servo axis direction (normalised on construction).
    pub n: Vector3<f64>,
    /// Crank vector from `s` to the crank-side spherical joint at `alpha = 0`, mm.
    pub r: Vector3<f64>,
    /// Foot-side spherical joint, foot frame, mm.
    pub p: Vector3<f64>,
    /// Rod length between the two spherical joints, mm.
    pub l: f64,
}

impl TryFrom<ChainSpec> for Chain {
    type Error = LinkageError;
    fn try_from(spec: ChainSpec) -> Result<Self> {
        Chain::new(spec.s, spec.n, spec.r, spec.p, spec.l)
    }
}

impl From<Chain> for ChainSpec {
    fn from(c: Chain) -> Self {
        c.spec
    }
}

fn check_vector(name: &str, v: &Vector3<f64>) -> Result<()> {
    for (k, x) in v.iter().enumerate() {
        if !x.is_finite() {
            return Err(invalid(format!("{name}[{k}]"), *x, "must be finite"));
        }
        if !(x.abs() <= MAX_LENGTH_MM) {
            return Err(invalid(format!("{name}[{k}]"), *x, "must be at most 1e6 mm in size"));
        }
    }
    Ok(())
}

impl Chain {
    /// A validated chain. `n` is normalised; the crank must have a part across the axis.
    pub fn new(s: Vector3<f64>, n: Vector3<f64>, r: Vector3<f64>, p: Vector3<f64>, l: f64) -> Result<Self> {
        check_vector("s", &s)?;
        check_vector("r", &r)?;
        check_vector("p", &p)?;
        // The axis is only a direction (normalised below): any size whose length is a finite, non-zero
        // number will do.
        for (k, x) in n.iter().enumerate() {
            if !x.is_finite() {
                return Err(invalid(format!("n[{k}]"), *x, "must be finite"));
            }
        }
        if !(l.is_finite() && l > 0.0) {
            return Err(invalid("l", l, "rod length must be finite and > 0"));
        }
        if !((MIN_LENGTH_MM..=MAX_LENGTH_MM).contains(&l)) {
            return Err(invalid("l", l, "rod length must be between 1e-6 and 1e6 mm"));
        }
        let n_norm = n.norm();
        if !(n_norm > 0.0 && n_norm.is_finite()) {
            return Err(invalid("|n|", n_norm, "servo axis must be a non-zero vector of finite length"));
        }
        let n = n / n_norm;
        let r_par = n * n.dot(&r);
        let r_perp = r - r_par;
        let r_perp_sq = r_perp.norm_squared();
        if !(r_perp_sq.sqrt() > 1e-9 * (1.0 + r.norm())) {
            return Err(invalid("|r across n|", r_perp_sq.sqrt(), "crank must not lie along the servo axis"));
        }
        Ok(Self {
            spec: ChainSpec { s, n, r, p, l },
            r_par,
            r_perp,
            n_cross_r: n.cross(&r),
            circle_centre: s + r_par,
            e3_offset: r_perp_sq - l * l,
        })
    }

    /// What the chain was built from (with `n` normalised).
    pub fn spec(&self) -> &ChainSpec {
        &self.spec
    }

    /// Crank-side joint centre `q(alpha)` from the servo angle's cosine and sine.
    #[inline]
    pub(crate) fn crank_tip_cs(&self, cos: f64, sin: f64) -> Vector3<f64> {
        self.spec.s + self.r_par + self.r_perp * cos + self.n_cross_r * sin
    }

    /// Crank-side joint centre `q(alpha)`.
    pub fn crank_tip(&self, alpha: f64) -> Vector3<f64> {
        let (s, c) = alpha.sin_cos();
        self.crank_tip_cs(c, s)
    }

    /// The IK coefficients `(e1, e2, e3)` of `e1 sin(alpha) + e2 cos(alpha) + e3 = 0`, for the foot joint at
    /// `rp = R(phi) p` (docs/model.md, Inverse kinematics).
    #[inline]
    pub(crate) fn ik_coefficients(&self, rp: &Vector3<f64>) -> [f64; 3] {
        let d = self.circle_centre - rp;
        [2.0 * d.dot(&self.n_cross_r), 2.0 * d.dot(&self.r_perp), d.norm_squared() + self.e3_offset]
    }
}

/// A validated two-chain linkage with what its neutral pose fixes: the IK branch of each chain, the servo
/// angles at the neutral pose and the spherical joints' housing axes.
///
/// Invariant: both chains assemble at `phi = 0` with a positive discriminant, so the physical branch is
/// defined. Build one with [`Linkage::new`] or [`PaperDesign::linkage`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "LinkageSpec", into = "LinkageSpec")]
pub struct Linkage {
    chains: [Chain; 2],
    /// Sign of the square root that gives the physical IK root, per chain.
    pub(crate) branch: [f64; 2],
    /// Servo angles at the neutral pose.
    pub(crate) neutral_alpha: [f64; 2],
    /// Unit rod direction (foot joint to crank joint) at the neutral pose, shank frame = foot frame there.
    pub(crate) neutral_rod: [Vector3<f64>; 2],
    /// The crank-side housing axis expressed at `alpha = 0`: `Rot(n, -alpha0) neutral_rod`.
    pub(crate) crank_housing_at_zero: [Vector3<f64>; 2],
}

/// Serialised form of a [`Linkage`]: its two chains (derived data is rebuilt and validated on load).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LinkageSpec {
    /// The chain of `alpha1`.
    pub chain1: Chain,
    /// The chain of `alpha2`.
    pub chain2: Chain,
}

impl TryFrom<LinkageSpec> for Linkage {
    type Error = LinkageError;
    fn try_from(s: LinkageSpec) -> Result<Self> {
        Linkage::new(s.chain1, s.chain2)
    }
}

impl From<Linkage> for LinkageSpec {
    fn from(l: Linkage) -> Self {
        let [chain1, chain2] = l.chains;
        LinkageSpec { chain1, chain2 }
    }
}

impl Linkage {
    /// Validate two chains (`chain1` driven by `alpha1`, `chain2` by `alpha2`) and fix the physical branch:
    /// of the two IK roots at the neutral pose, the one nearer `alpha = 0`.
    pub fn new(chain1: Chain, chain2: Chain) -> Result<Self> {
        let chains = [chain1, chain2];
        let mut branch = [1.0; 2];
        let mut neutral_alpha = [0.0; 2];
        let mut neutral_rod = [Vector3::zeros(); 2];
        let mut crank_housing_at_zero = [Vector3::zeros(); 2];
        for (k, chain) in chains.iter().enumerate() {
            let id = ChainId::BOTH[k];
            let p = chain.spec.p;
            let e = chain.ik_coefficients(&p);
            let disc = ik::discriminant(e);
            let scale = e[0] * e[0] + e[1] * e[1];
            if !(disc > 1e-12 * scale) {
                return Err(LinkageError::NeutralNotAssembled { chain: id, discriminant: disc });
            }
            let plus = ik::root::<crate::simd::Plain>(e, 1.0, disc.sqrt());
            let minus = ik::root::<crate::simd::Plain>(e, -1.0, disc.sqrt());
            let (sign, alpha0) = if minus.abs() <= plus.abs() { (-1.0, minus) } else { (1.0, plus) };
            branch[k] = sign;
            neutral_alpha[k] = alpha0;
            let rod = chain.crank_tip(alpha0) - p;
            let rod_len = rod.norm();
            neutral_rod[k] = rod / rod_len;
            let (s0, c0) = alpha0.sin_cos();
            crank_housing_at_zero[k] = rotate_about(&chain.spec.n, c0, -s0, &neutral_rod[k]);
        }
        Ok(Self { chains, branch, neutral_alpha, neutral_rod, crank_housing_at_zero })
    }

    /// Whether the second chain is the first one mirrored in the plane `z = 0` (the paper's designs, and
    /// any linkage built that way): then chain 2 at the pose `(-phi1, phi2)` is chain 1 at `(phi1, phi2)`
    /// with the same servo angle, and a grid symmetric in `phi1` needs only half its rows solved.
    ///
    /// Mirroring `z` reverses the sense of rotation, so the mirrored servo axis is `-M n`. The measured
    /// chains must mirror exactly; the quantities derived from them (branch, housings) to rounding.
    pub(crate) fn is_z_mirror_symmetric(&self) -> bool {
        let mirror = |v: &Vector3<f64>| Vector3::new(v.x, v.y, -v.z);
        let [a, b] = [self.chains[0].spec, self.chains[1].spec];
        let chains_mirror =
            b.s == mirror(&a.s) && b.r == mirror(&a.r) && b.p == mirror(&a.p) && b.n == -mirror(&a.n) && b.l == a.l;
        let close = |u: &Vector3<f64>, v: &Vector3<f64>| (u - v).norm() <= 1e-12;
        chains_mirror
            && self.branch[0] == self.branch[1]
            && (self.neutral_alpha[0] - self.neutral_alpha[1]).abs() <= 1e-12
            && close(&self.neutral_rod[1], &mirror(&self.neutral_rod[0]))
            && close(&self.crank_housing_at_zero[1], &mirror(&self.crank_housing_at_zero[0]))
    }

    /// The two chains: `[chain of alpha1, chain of alpha2]`.
    pub fn chains(&self) -> &[Chain; 2] {
        &self.chains
    }

    /// One chain.
    pub fn chain(&self, id: ChainId) -> &Chain {
        &self.chains[id.index()]
    }

    /// Servo angles at the neutral pose (`phi = 0`); zero for the paper's designs.
    pub fn neutral_servo_angles(&self) -> crate::ServoAngles {
        crate::ServoAngles::new(self.neutral_alpha[0], self.neutral_alpha[1])
    }
}

/// The paper's design parameters, mm (Table 1; docs/model.md, Geometry): `A` foot-joint height, `B`
/// half-spacing of the chains, `C` crank offset (crank radius `A + C`), `L2` rod length.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PaperDesign {
    /// `A`, mm.
    pub a: f64,
    /// `B`, mm.
    pub b: f64,
    /// `C`, mm.
    pub c: f64,
    /// `L2`, mm.
    pub l2: f64,
}

impl PaperDesign {
    /// A validated design with `B = 68.4 mm`.
    pub fn new(a: f64, c: f64, l2: f64) -> Result<Self> {
        Self::with_b(a, PAPER_B_MM, c, l2)
    }

    /// A validated design with every parameter given: `a, b, l2` finite and > 0, `c` finite and >= 0; `a`,
    /// `b`, `l2` at least [`MIN_LENGTH_MM`], and `a`, `b`, `c`, `l2` and the crank radius `a + c` at most
    /// [`MAX_LENGTH_MM`].
    pub fn with_b(a: f64, b: f64, c: f64, l2: f64) -> Result<Self> {
        for (name, v) in [("a", a), ("b", b), ("l2", l2)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(invalid(name, v, "must be finite and > 0 (mm)"));
            }
        }
        if !(c.is_finite() && c >= 0.0) {
            return Err(invalid("c", c, "must be finite and >= 0 (mm)"));
        }
        for (name, v) in [("a", a), ("b", b), ("c", c), ("l2", l2)] {
            if !(v <= MAX_LENGTH_MM) {
                return Err(invalid(name, v, "must be at most 1e6 mm"));
            }
        }
        for (name, v) in [("a", a), ("b", b), ("l2", l2)] {
            if !(v >= MIN_LENGTH_MM) {
                return Err(invalid(name, v, "must be at least 1e-6 mm"));
            }
        }
        if !(a + c <= MAX_LENGTH_MM) {
            return Err(invalid("a + c", a + c, "the crank radius must be at most 1e6 mm"));
        }
        Ok(Self { a, b, c, l2 })
    }

    /// Solution 1 of Table 1 (the built prototype): `A = 60, C = 0, L2 = 34`.
    pub fn paper_solution_1() -> Self {
        Self { a: 60.0, b: PAPER_B_MM, c: 0.0, l2: 34.0 }
    }
    /// Solution 2 of Table 1 (`W_min = 0.25`): `A = 60, C = 3, L2 = 62`.
    pub fn paper_solution_2() -> Self {
        Self { a: 60.0, b: PAPER_B_MM, c: 3.0, l2: 62.0 }
    }
    /// Solution 3 of Table 1 (`W_min = 0.30`): `A = 60, C = 11.2, L2 = 70`.
    pub fn paper_solution_3() -> Self {
        Self { a: 60.0, b: PAPER_B_MM, c: 11.2, l2: 70.0 }
    }
    /// The prototype of the paper's Fig. 4: `A = 55.3, C = 0, L2 = 34.2`.
    pub fn paper_figure_4() -> Self {
        Self { a: 55.3, b: PAPER_B_MM, c: 0.0, l2: 34.2 }
    }

    /// The two chains of this design (the chain table of docs/model.md, Geometry), `[chain of alpha1,
    /// chain of alpha2]`.
    pub fn chains(&self) -> Result<[Chain; 2]> {
        let Self { a, b, c, l2 } = *self;
        let z = Vector3::z();
        let crank = Vector3::new(0.0, a + c, 0.0);
        Ok([
            Chain::new(Vector3::new(l2, -c, b), z, crank, Vector3::new(0.0, a, b), l2)?,
            Chain::new(Vector3::new(l2, -c, -b), z, crank, Vector3::new(0.0, a, -b), l2)?,
        ])
    }

    /// The validated linkage of this design.
    pub fn linkage(&self) -> Result<Linkage> {
        // Re-validate: the fields are public, so a struct literal may hold anything.
        let d = Self::with_b(self.a, self.b, self.c, self.l2)?;
        let [c1, c2] = d.chains()?;
        Linkage::new(c1, c2)
    }
}

impl TryFrom<PaperDesign> for Linkage {
    type Error = LinkageError;
    fn try_from(d: PaperDesign) -> Result<Self> {
        d.linkage()
    }
}
