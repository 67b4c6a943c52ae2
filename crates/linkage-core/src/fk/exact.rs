//! Every real assembly mode, by elimination to one polynomial of degree 8 (docs/model.md, Forward
//! kinematics).
//!
//! For chain `k` with crank joint `q_k` (fixed by the servo angle), the foot joint in the joint frame is
//! `Ry(phi1) u` with `u = b + cos(phi2) c + sin(phi2) s` (the joint's split of it), so
//! `|q - Ry u|^2 = l^2` reads `q . (Ry u) = h`, `h = (|q|^2 + |u|^2 - l^2) / 2`, where `|u|^2` is affine in
//! `(cos phi2, sin phi2)` (constant for the paper's joint, `|p|^2`).
//! `q . (Ry(phi1) u) = cos(phi1) A + sin(phi1) B + q_y u_y`, where
//! `A = q_x u_x + q_z u_z` and `B = q_x u_z - q_z u_x`; so each chain gives
//! `A_k cos(phi1) + B_k sin(phi1) = C_k`, `C_k = h_k - q_y u_y`, with `A, B, C` affine in
//! `(cos phi2, sin phi2)`. Cramer's rule gives `cos phi1 = Nc / D`, `sin phi1 = Ns / D`, and
//! `Nc^2 + Ns^2 - D^2 = 0`. With `t = tan(phi2 / 2)` each affine form is a quadratic in `t` over
//! `1 + t^2`, so this is a polynomial of degree <= 8 in `t`. This holds for any chain of
//! [`crate::Chain`]: tilted servo axes and asymmetric sides included.
//!
//! Real roots are searched for on `|t| <= 1` and, through the reversed polynomial in `u = 1/t`, on
//! `|u| <= 1`, so both searches have short intervals and `phi2 = pi` needs no special case. They are
//! isolated by the roots of the derivatives (between two consecutive critical points a polynomial is
//! monotone, so it has at most one root there), each bracketed root is found by
//! Newton's method safeguarded by bisection (at most 100 steps), and each candidate pose is polished by
//! Newton on the closure equations and kept only if both rods then close.

use super::newton::{Newton, NewtonSettings};
use super::{check_inputs, pose_distance, Closure, FkSolution, FkSolver};
use crate::error::{LinkageError, Result};
use crate::model::geometry::Linkage;
use crate::{FootAngles, ServoAngles};

/// Capacity of [`Modes`]. A generic design has at most 8 modes (the polynomial's degree); the slack
/// covers degenerate roots, which yield two poses each.
pub const MAX_MODES: usize = 16;

/// Settings of [`Exact`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ExactSettings {
    /// A polished candidate is a mode iff both rods close to this, mm.
    pub residual_tolerance: f64,
    /// A candidate that cannot be polished because `Jx` is singular there (two modes merging) is a mode
    /// iff both rods close to this, mm: a root of even multiplicity is only found to about `sqrt(eps)`.
    pub singular_residual_tolerance: f64,
}

impl Default for ExactSettings {
    /// `1e-9` mm, and `1e-5` mm at a singular pose.
    fn default() -> Self {
        Self { residual_tolerance: 1e-9, singular_residual_tolerance: 1e-5 }
    }
}

/// All real assembly modes for one pair of servo angles, radians, each angle in `(-pi, pi]`, in order of
/// increasing `phi2`. Fixed capacity: computing them allocates nothing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Modes {
    len: usize,
    poses: [FootAngles; MAX_MODES],
    residuals: [f64; MAX_MODES],
    iterations: [usize; MAX_MODES],
    on_branch: [[bool; 2]; MAX_MODES],
}

impl Modes {
    const EMPTY: Modes = Modes {
        len: 0,
        poses: [FootAngles::ZERO; MAX_MODES],
        residuals: [0.0; MAX_MODES],
        iterations: [0; MAX_MODES],
        on_branch: [[true; 2]; MAX_MODES],
    };

    /// The modes.
    pub fn as_slice(&self) -> &[FootAngles] {
        &self.poses[..self.len]
    }
    /// Number of modes.
    pub fn len(&self) -> usize {
        self.len
    }
    /// No mode: the servo angles are out of reach.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
    /// Rod-length error of each mode at its pose, mm.
    pub fn residuals(&self) -> &[f64] {
        &self.residuals[..self.len]
    }
    /// Per mode, `[chain of alpha1, chain of alpha2]`: whether that crank is on the linkage's IK branch
    /// (the elbow configuration of the neutral assembly, within [`super::BRANCH_TOLERANCE`]). Only a mode
    /// with both is an assembly of this linkage that [`crate::Linkage::ik`] maps back to the servo angles.
    pub fn on_branch(&self) -> &[[bool; 2]] {
        &self.on_branch[..self.len]
    }
    /// Index of the mode nearest `phi`, or `None` when empty.
    pub fn nearest(&self, phi: FootAngles) -> Option<usize> {
        (0..self.len).min_by(|&i, &j| pose_distance(self.poses[i], phi).total_cmp(&pose_distance(self.poses[j], phi)))
    }
    /// Index of the mode nearest `phi` among those with both cranks on the linkage's branch.
    pub fn nearest_on_branch(&self, phi: FootAngles) -> Option<usize> {
        (0..self.len)
            .filter(|&i| self.on_branch[i] == [true; 2])
            .min_by(|&i, &j| pose_distance(self.poses[i], phi).total_cmp(&pose_distance(self.poses[j], phi)))
    }

    fn push(&mut self, pose: FootAngles, residual: f64, iterations: usize, on_branch: [bool; 2]) {
        // Two candidates can polish to one pose (a degenerate root, or t and the phi2 = pi candidate).
        if self.as_slice().iter().any(|m| pose_distance(*m, pose) < 1e-7) || self.len == MAX_MODES {
            return;
        }
        let at = self.as_slice().iter().position(|m| m.phi2 > pose.phi2).unwrap_or(self.len);
        for k in (at..self.len).rev() {
            self.poses[k + 1] = self.poses[k];
            self.residuals[k + 1] = self.residuals[k];
            self.iterations[k + 1] = self.iterations[k];
            self.on_branch[k + 1] = self.on_branch[k];
        }
        self.poses[at] = pose;
        self.residuals[at] = residual;
        self.iterations[at] = iterations;
        self.on_branch[at] = on_branch;
        self.len += 1;
    }
}

/// The exact solver: all real modes, and as its [`FkSolver`] answer the mode nearest `start`.
///
/// ```
/// use linkage_core::fk::{Exact, FkSolver};
/// use linkage_core::{FootAngles, PaperDesign};
/// let linkage = PaperDesign::paper_solution_2().linkage()?;
/// let phi = FootAngles::from_degrees(8.0, -12.0);
/// let exact = Exact::new(&linkage);
/// let modes = exact.all_modes(linkage.ik(phi)?)?;
/// assert!(modes.len() >= 2); // the physical pose and at least one other assembly
/// let sol = exact.solve_cold(linkage.ik(phi)?)?; // the one nearest neutral
/// assert!((sol.phi.phi1 - phi.phi1).abs() < 1e-10 && (sol.phi.phi2 - phi.phi2).abs() < 1e-10);
/// # Ok::<(), linkage_core::LinkageError>(())
/// ```
#[derive(Debug, Clone, Copy)]
pub struct Exact<'a> {
    linkage: &'a Linkage,
    settings: ExactSettings,
}

/// `[k0, kc, ks]` of `k0 + kc cos(phi2) + ks sin(phi2)`.
type Affine = [f64; 3];

/// The per-chain forms `A, B, C` of `A cos(phi1) + B sin(phi1) = C`.
#[derive(Clone, Copy)]
struct ChainForms {
    a: Affine,
    b: Affine,
    c: Affine,
}

#[inline]
fn affine_at(k: &Affine, c2: f64, s2: f64) -> f64 {
    k[0] + k[1] * c2 + k[2] * s2
}

/// `(1 + t^2) (k0 + kc cos + ks sin)` as ascending coefficients in `t = tan(phi2 / 2)`.
#[inline]
fn affine_in_t(k: &Affine) -> [f64; 3] {
    [k[0] + k[1], 2.0 * k[2], k[0] - k[1]]
}

#[inline]
fn mul2(a: [f64; 3], b: [f64; 3]) -> [f64; 5] {
    [
        a[0] * b[0],
        a[0] * b[1] + a[1] * b[0],
        a[0] * b[2] + a[1] * b[1] + a[2] * b[0],
        a[1] * b[2] + a[2] * b[1],
        a[2] * b[2],
    ]
}

/// `x y - z w` of four affine forms, as a quartic in `t`.
#[inline]
fn cross_det(x: &Affine, y: &Affine, z: &Affine, w: &Affine) -> [f64; 5] {
    let p = mul2(affine_in_t(x), affine_in_t(y));
    let q = mul2(affine_in_t(z), affine_in_t(w));
    [p[0] - q[0], p[1] - q[1], p[2] - q[2], p[3] - q[3], p[4] - q[4]]
}

#[inline]
fn square4(a: &[f64; 5]) -> [f64; 9] {
    let mut out = [0.0; 9];
    for i in 0..5 {
        for j in 0..5 {
            out[i + j] += a[i] * a[j];
        }
    }
    out
}

impl<'a> Exact<'a> {
    /// The exact solver with the default settings.
    pub fn new(linkage: &'a Linkage) -> Self {
        Self { linkage, settings: ExactSettings::default() }
    }

    /// With the given settings, validated.
    pub fn with_settings(linkage: &'a Linkage, settings: ExactSettings) -> Result<Self> {
        for (name, v) in [
            ("residual_tolerance", settings.residual_tolerance),
            ("singular_residual_tolerance", settings.singular_residual_tolerance),
        ] {
            super::check_residual_tolerance(name, v)?;
        }
        Ok(Self { linkage, settings })
    }

    fn forms(&self, closure: &Closure) -> [ChainForms; 2] {
        let mut out = [ChainForms { a: [0.0; 3], b: [0.0; 3], c: [0.0; 3] }; 2];
        let o = self.linkage.joint().offset;
        for (k, form) in out.iter_mut().enumerate() {
            // The foot joint is Ry(phi1) u, u = base + cos(phi2) across + sin(phi2) turned (joint frame).
            let (q, l) = (closure.actuator_joint[k], closure.length[k]);
            let f = &self.linkage.foot[k];
            let (y0, cu, su) = (f.base, f.across, f.turned);
            // |u|^2 = |base|^2 + |across|^2 + 2 cos(phi2) o . across + 2 sin(phi2) o . turned (the axis part
            // of base is across both, the offset part is o).
            let h = 0.5 * (q.norm_squared() + y0.norm_squared() + cu.norm_squared() - l * l);
            let xz = |v: &nalgebra::Vector3<f64>| q.x * v.x + q.z * v.z;
            let cross = |v: &nalgebra::Vector3<f64>| q.x * v.z - q.z * v.x;
            *form = ChainForms {
                a: [xz(&y0), xz(&cu), xz(&su)],
                b: [cross(&y0), cross(&cu), cross(&su)],
                c: [h - q.y * y0.y, o.dot(&cu) - q.y * cu.y, o.dot(&su) - q.y * su.y],
            };
        }
        out
    }

    /// The eliminated polynomial `Nc^2 + Ns^2 - D^2` in `t = tan(phi2 / 2)`, ascending coefficients
    /// (times `(1 + t^2)^4`): zero at `t` iff some `phi1` closes both chains at `phi2 = 2 atan(t)`.
    pub fn univariate(&self, alpha: ServoAngles) -> [f64; 9] {
        Self::poly_of(&self.forms(&Closure::new(self.linkage, alpha)))
    }

    fn poly_of(f: &[ChainForms; 2]) -> [f64; 9] {
        let [f0, f1] = f;
        let d = cross_det(&f0.a, &f1.b, &f1.a, &f0.b);
        let nc = cross_det(&f0.c, &f1.b, &f1.c, &f0.b);
        let ns = cross_det(&f0.a, &f1.c, &f1.a, &f0.c);
        let (d2, nc2, ns2) = (square4(&d), square4(&nc), square4(&ns));
        let mut out = [0.0; 9];
        for i in 0..9 {
            out[i] = nc2[i] + ns2[i] - d2[i];
        }
        out
    }

    /// [`LinkageError::NoAssembly`] at `alpha`, stated in the firmware's angles (those the caller gave).
    #[cold]
    fn no_assembly(&self, alpha: ServoAngles) -> LinkageError {
        let fw = self.linkage.to_firmware(alpha);
        let shown = |k: usize, v: f64| match self.linkage.chains()[k].kind() {
            crate::ChainKind::Crank => (v.to_degrees(), "deg"),
            crate::ChainKind::Linear => (v, "mm"),
        };
        let ((alpha1, u1), (alpha2, u2)) = (shown(0, fw.alpha1), shown(1, fw.alpha2));
        LinkageError::NoAssembly { alpha1, alpha2, units: [u1, u2] }
    }

    /// Every real assembly mode for servo angles `alpha`. [`LinkageError::NoAssembly`] when there is none.
    pub fn all_modes(&self, alpha: ServoAngles) -> Result<Modes> {
        check_inputs(self.linkage, alpha, FootAngles::ZERO)?;
        let closure = Closure::new(self.linkage, alpha);
        let forms = self.forms(&closure);
        let poly = Self::poly_of(&forms);
        let mut modes = Modes::EMPTY;

        let scale = poly.iter().fold(0.0f64, |m, c| m.max(c.abs()));
        if !(scale > 0.0) {
            // Identically zero: a continuum of modes (not a linkage that assembles rigidly).
            return Err(self.no_assembly(alpha));
        }
        // |t| <= 1 is |phi2| <= pi/2; the rest is the reversed polynomial u^8 P(1/u) on |u| <= 1
        // (u = 1/t, u = 0 is phi2 = pi). Both searches run on a short interval, and no root bound is needed.
        let mut reversed = poly;
        reversed.reverse();
        for (coefficients, inverted) in [(&poly, false), (&reversed, true)] {
            let Some(deg) = coefficients.iter().rposition(|c| *c != 0.0) else { continue };
            let mut roots = Roots::default();
            real_roots(&coefficients[..=deg], -1.0, 1.0, true, &mut roots);
            for &x in roots.as_slice() {
                let w = 1.0 / (1.0 + x * x);
                let (c2, s2) =
                    if inverted { ((x * x - 1.0) * w, 2.0 * x * w) } else { ((1.0 - x * x) * w, 2.0 * x * w) };
                self.add_candidates(&forms, &closure, c2, s2, s2.atan2(c2), &mut modes);
            }
        }
        if modes.is_empty() {
            return Err(self.no_assembly(alpha));
        }
        Ok(modes)
    }

    /// Candidate `phi1` for a root at `phi2` (given as its cosine and sine too), polished and checked.
    fn add_candidates(&self, f: &[ChainForms; 2], closure: &Closure, c2: f64, s2: f64, phi2: f64, modes: &mut Modes) {
        let [f0, f1] = f;
        let (a0, b0, cc0) = (affine_at(&f0.a, c2, s2), affine_at(&f0.b, c2, s2), affine_at(&f0.c, c2, s2));
        let (a1, b1, cc1) = (affine_at(&f1.a, c2, s2), affine_at(&f1.b, c2, s2), affine_at(&f1.c, c2, s2));
        let d = a0 * b1 - a1 * b0;
        if d.abs() > 1e-8 * ((a0 * b1).abs() + (a1 * b0).abs()) {
            let phi1 = ((a0 * cc1 - a1 * cc0) / d).atan2((cc0 * b1 - cc1 * b0) / d);
            self.polish(closure, FootAngles::new(phi1, phi2), modes);
        } else {
            // The two chains' lines in (cos phi1, sin phi1) are parallel here: take both intersections of
            // the first chain's line with the unit circle, and let the check keep those the second closes.
            let rho = a0.hypot(b0);
            if !(rho > 0.0) {
                return;
            }
            let base = b0.atan2(a0);
            let spread = (cc0 / rho).clamp(-1.0, 1.0).acos();
            for phi1 in [base - spread, base + spread] {
                self.polish(closure, FootAngles::new(phi1, phi2), modes);
            }
        }
    }

    fn polish(&self, closure: &Closure, candidate: FootAngles, modes: &mut Modes) {
        // Small steps: the candidate is already close, and a neighbouring mode must not capture it.
        let settings = NewtonSettings { tolerance: 1e-13, max_iterations: 12, max_step: 0.05, max_halvings: 8 };
        let newton = Newton::with_settings(self.linkage, settings).expect("constant settings are valid");
        let (pose, iterations, tolerance) = match newton.solve_closure(closure, candidate) {
            Ok((pose, _, iterations)) => (pose, iterations, self.settings.residual_tolerance),
            Err(LinkageError::Singular { .. } | LinkageError::NotConverged { .. }) => {
                (candidate, 0, self.settings.singular_residual_tolerance)
            }
            Err(_) => return,
        };
        let pose = FootAngles::new(wrap(pose.phi1), wrap(pose.phi2));
        let (residual, off_branch) = closure.assess_chains(pose);
        if residual <= tolerance {
            modes.push(pose, residual, iterations, off_branch);
        }
    }
}

/// An angle in `(-pi, pi]`.
#[inline]
fn wrap(a: f64) -> f64 {
    super::angle_diff(a, 0.0)
}

impl FkSolver for Exact<'_> {
    fn name(&self) -> &'static str {
        "exact"
    }

    /// The mode nearest `start` (neutral for [`FkSolver::solve_cold`]) among those on the linkage's branch;
    /// [`LinkageError::OtherBranch`] (for the nearest mode) when every mode needs a crank on the other.
    fn solve(&self, alpha: ServoAngles, start: FootAngles) -> Result<FkSolution> {
        check_inputs(self.linkage, alpha, start)?;
        let modes = self.all_modes(alpha)?;
        let Some(k) = modes.nearest_on_branch(start) else {
            let k = modes.nearest(start).expect("all_modes never returns an empty set");
            return Closure::new(self.linkage, alpha).finish(modes.poses[k], modes.iterations[k]);
        };
        Ok(FkSolution { phi: modes.poses[k], iterations: modes.iterations[k], residual: modes.residuals[k] })
    }
}

/// Real roots found so far, ascending.
#[derive(Default)]
struct Roots {
    n: usize,
    x: [f64; 8],
}

impl Roots {
    fn as_slice(&self) -> &[f64] {
        &self.x[..self.n]
    }
    fn push(&mut self, x: f64) {
        if self.n < self.x.len() && self.as_slice().last().is_none_or(|&l| x > l) {
            self.x[self.n] = x;
            self.n += 1;
        }
    }
}

/// Coefficients zero-padded to degree 8, for [`estrin`].
#[inline]
fn padded(c: &[f64]) -> [f64; 9] {
    let mut out = [0.0; 9];
    out[..c.len()].copy_from_slice(c);
    out
}

/// A polynomial of degree <= 8 at `x` by Estrin's scheme: the same terms as Horner's rule, summed in a
/// tree of depth 4 instead of a chain of 8, so a root search, whose every step waits for the last, waits
/// on a chain half as long. For `|x| <= 1` (the only use here) it is as accurate as Horner.
#[inline]
fn estrin(c: &[f64; 9], x: f64) -> f64 {
    let x2 = x * x;
    let x4 = x2 * x2;
    let lo = (c[0] + c[1] * x) + x2 * (c[2] + c[3] * x);
    let hi = (c[4] + c[5] * x) + x2 * (c[6] + c[7] * x);
    lo + x4 * (hi + x4 * c[8])
}

/// Real roots of the polynomial `c` (ascending, `c[last] != 0`) in `[lo, hi]`, ascending.
///
/// With `touching`, a critical point where the polynomial nearly vanishes counts too (a root of even
/// multiplicity has no sign change to bracket; the caller checks every candidate anyway): beside the terms
/// at that point, or beside the largest coefficient.
fn real_roots(c: &[f64], lo: f64, hi: f64, touching: bool, out: &mut Roots) {
    let deg = c.len() - 1;
    match deg {
        0 => {}
        1 => {
            let x = -c[0] / c[1];
            if x >= lo && x <= hi {
                out.push(x);
            }
        }
        2 if !touching => {
            // Closed form; the larger root through the sign of b so that nothing cancels.
            let (a2, b2, c2) = (c[2], c[1], c[0]);
            let disc = b2 * b2 - 4.0 * a2 * c2;
            if disc < 0.0 {
                return;
            }
            let q = -0.5 * (b2 + b2.signum() * disc.sqrt());
            let (r1, r2) = (q / a2, if q != 0.0 { c2 / q } else { 0.0 });
            for x in [r1.min(r2), r1.max(r2)] {
                if x >= lo && x <= hi {
                    out.push(x);
                }
            }
        }
        _ => {
            let mut dc = [0.0; 8];
            for i in 0..deg {
                dc[i] = (i + 1) as f64 * c[i + 1];
            }
            let mut crit = Roots::default();
            real_roots(&dc[..deg], lo, hi, false, &mut crit);
            let (p9, d9) = (padded(c), padded(&dc[..deg]));
            // The coefficients are themselves what is left of cancellation (`Nc^2 + Ns^2 - D^2`), so a value
            // tiny beside the largest of them is zero too: at `t = 0` the terms of `magnitude` vanish.
            let scale = c.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            let mut a = lo;
            let mut fa = estrin(&p9, a);
            if fa == 0.0 {
                out.push(a);
            }
            for k in 0..=crit.n {
                let b = if k < crit.n { crit.x[k] } else { hi };
                let fb = estrin(&p9, b);
                if fb == 0.0 {
                    out.push(b);
                } else if fa != 0.0 && (fa < 0.0) != (fb < 0.0) {
                    // Critical points only delimit brackets: a looser tolerance changes no sign that matters.
                    let tol = if touching { 1e-14 } else { 1e-8 };
                    out.push(bracketed(&p9, &d9, a, b, fa, fb, tol));
                } else if touching && k < crit.n && (fb.abs() <= 1e-10 * magnitude(c, b) || fb.abs() <= 1e-13 * scale) {
                    out.push(b);
                }
                a = b;
                fa = fb;
            }
        }
    }
}

/// `sum |c_i| |x|^i`: the size of the terms whose cancellation gives `p(x)`.
#[inline]
fn magnitude(c: &[f64], x: f64) -> f64 {
    let ax = x.abs();
    c.iter().rev().fold(0.0, |acc, &k| acc * ax + k.abs())
}

/// The root in `[a, b]` of a polynomial monotone there with a sign change (`fa = p(a)`, `fb = p(b)`): Newton's method,
/// with a bisection whenever Newton would leave the bracket, to relative step `tol`. At most 100 steps.
fn bracketed(p: &[f64; 9], dp: &[f64; 9], mut a: f64, mut b: f64, fa: f64, fb: f64, tol: f64) -> f64 {
    let a_negative = fa < 0.0;
    // Start at the secant point.
    let mut x = a - fa * (b - a) / (fb - fa);
    if !(x > a && x < b) {
        x = 0.5 * (a + b);
    }
    // The previous Newton step (zero before the first and after a bisection: no prediction then).
    let mut prev = 0.0;
    for _ in 0..100 {
        let (px, dpx) = (estrin(p, x), estrin(dp, x));
        if px == 0.0 {
            return x;
        }
        if (px < 0.0) == a_negative {
            a = x;
        } else {
            b = x;
        }
        let mut next = x - px / dpx;
        let newton = next > a && next < b;
        if !newton {
            next = 0.5 * (a + b);
        }
        let step = (next - x).abs();
        let small = tol * x.abs() + 1e-18;
        // Newton converges quadratically: the step after this one is about step^2 / prev, so stop when
        // that is below the tolerance (a factor 10 of margin), or when the step itself is (smaller steps
        // are rounding noise in p), or when the bracket is that narrow.
        if step <= small
            || (newton && 10.0 * step * step <= small * prev)
            || (b - a) <= tol * a.abs().max(b.abs()) + 1e-18
        {
            return next;
        }
        prev = if newton { step } else { 0.0 };
        x = next;
    }
    x
}
