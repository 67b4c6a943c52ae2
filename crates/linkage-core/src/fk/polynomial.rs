//! The paper's interpolating polynomial (eqs. 11-13), generalised to any total degree: `phi1` and `phi2`
//! as polynomials in the servo angles, fitted by least squares (SVD pseudo-inverse) to closed-form IK
//! over a grid of foot poses.

use nalgebra::DMatrix;

use super::{pose_distance, FkSolution, FkSolver};
use crate::error::{invalid, LinkageError, Result};
use crate::model::geometry::Linkage;
use crate::workspace::{Axis, Grid};
use crate::{FootAngles, ServoAngles};

/// Highest total degree [`PolynomialFit::fit`] accepts (66 terms per angle).
pub const MAX_FIT_DEGREE: usize = 10;

/// Servo angles are scaled so the fitting data spans `[-1, 1]`; evaluation is allowed this far beyond.
const DOMAIN_MARGIN: f64 = 1.0 + 1e-9;

/// How to fit: total degree and the foot grid `[-range, range]^2` with its step, degrees.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct FitSettings {
    /// Total degree, 1..=[`MAX_FIT_DEGREE`] (2 is the paper's eq. 11).
    pub degree: usize,
    /// Half-width of the foot grid, degrees (paper: 15).
    pub range_deg: f64,
    /// Grid step, degrees (paper: 0.5).
    pub step_deg: f64,
}

impl FitSettings {
    /// The paper's grid (`[-15, 15] deg`, step 0.5 deg) with the given degree.
    pub fn paper(degree: usize) -> Self {
        Self { degree, range_deg: 15.0, step_deg: 0.5 }
    }
}

/// Angle error of a fit on one set of poses, degrees: pose error `sqrt(dphi1^2 + dphi2^2)`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct FitError {
    /// Largest pose error, degrees.
    pub max_deg: f64,
    /// Root mean square pose error, degrees.
    pub rms_deg: f64,
    /// Poses compared (reachable grid points).
    pub points: usize,
}

/// A fitted polynomial forward kinematics. Save and load it with serde (e.g. [`PolynomialFit::to_json`]).
///
/// `eval` is one Horner pass over the coefficients and allocates nothing; servo angles outside the
/// bounding box of the fitting data are an error, not an extrapolation. Accuracy is only measured on the
/// image of the foot grid, which is smaller than that box: see [`PolynomialFit::fit_error`] and
/// [`PolynomialFit::test_error`].
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(try_from = "FitFile", into = "FitFile"))]
pub struct PolynomialFit {
    file: FitFile,
}

/// The serialised form, validated on load.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
struct FitFile {
    degree: usize,
    settings: FitSettings,
    /// The linkage the fit was made for (serialised as its chains, re-validated on load).
    linkage: Linkage,
    /// Centre of the servo-angle box, radians.
    center: [f64; 2],
    /// `1 / half-width` of the servo-angle box, 1/rad.
    inv_scale: [f64; 2],
    /// `[phi1, phi2]` coefficient of `x^i y^j` (scaled servo angles), in evaluation order:
    /// `i` from `degree` down to 0, and for each `i`, `j` from `degree - i` down to 0.
    coefficients: Vec<[f64; 2]>,
    /// Error on the fitting grid.
    fit_error: FitError,
    /// Error on the grid offset by half a step.
    test_error: FitError,
}

fn n_terms(degree: usize) -> usize {
    (degree + 1) * (degree + 2) / 2
}

impl TryFrom<FitFile> for PolynomialFit {
    type Error = LinkageError;
    fn try_from(file: FitFile) -> Result<Self> {
        if !(1..=MAX_FIT_DEGREE).contains(&file.degree) {
            return Err(invalid("degree", file.degree as f64, "must be in 1..=10"));
        }
        if file.coefficients.len() != n_terms(file.degree) {
            return Err(invalid("coefficients", file.coefficients.len() as f64, "count must be (d+1)(d+2)/2"));
        }
        let finite = file.center.iter().chain(&file.inv_scale).chain(file.coefficients.iter().flatten());
        if let Some(v) = finite.copied().find(|v| !v.is_finite()) {
            return Err(invalid("fit coefficient", v, "must be finite"));
        }
        // The scaled servo angles lie in [-1, 1]: a coefficient beyond this cannot belong to a fit of angles.
        if let Some(v) = file.coefficients.iter().flatten().copied().find(|v| v.abs() > MAX_COEFFICIENT) {
            return Err(invalid(
                "fit coefficient",
                v,
                "must be at most 1e6 in magnitude (the fit maps [-1, 1]^2 to angles in radians)",
            ));
        }
        if !(file.inv_scale[0] > 0.0 && file.inv_scale[1] > 0.0) {
            return Err(invalid("inv_scale", file.inv_scale[0].min(file.inv_scale[1]), "must be > 0"));
        }
        Ok(Self { file })
    }
}

impl From<PolynomialFit> for FitFile {
    fn from(p: PolynomialFit) -> Self {
        p.file
    }
}

/// Reachable `(alpha, phi)` pairs of a grid.
fn samples(linkage: &Linkage, phi1: Axis, phi2: Axis) -> Vec<(ServoAngles, FootAngles)> {
    let mut out = Vec::with_capacity(phi1.len * phi2.len);
    for i in 0..phi1.len {
        for j in 0..phi2.len {
            let phi = FootAngles::new(phi1.value(i), phi2.value(j));
            if let Ok(alpha) = linkage.ik(phi) {
                out.push((alpha, phi));
            }
        }
    }
    out
}

impl PolynomialFit {
    /// Fit `phi1, phi2` to closed-form IK over the settings' foot grid (unreachable grid points are left
    /// out) by least squares through an SVD, and measure the error on that grid and on the grid offset by
    /// half a step.
    pub fn fit(linkage: &Linkage, settings: FitSettings) -> Result<Self> {
        let d = settings.degree;
        if !(1..=MAX_FIT_DEGREE).contains(&d) {
            return Err(invalid("degree", d as f64, "must be in 1..=10"));
        }
        let grid = Grid::square_degrees(settings.range_deg, settings.step_deg)?;
        if grid.len() > MAX_FIT_POSES {
            return Err(LinkageError::InvalidGrid(format!(
                "a fit grid of {} x {} = {:.3e} poses is over the {MAX_FIT_POSES} a least-squares fit takes (the paper's has 3,721): take a larger step",
                grid.phi1.len,
                grid.phi2.len,
                grid.len() as f64
            )));
        }
        let data = samples(linkage, grid.phi1, grid.phi2);
        let n = n_terms(d);
        if data.len() < 2 * n {
            return Err(LinkageError::InvalidGrid(format!(
                "{} reachable grid points for {n} polynomial terms; need at least {}",
                data.len(),
                2 * n
            )));
        }
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for (a, _) in &data {
            for (k, v) in [a.alpha1, a.alpha2].into_iter().enumerate() {
                lo[k] = lo[k].min(v);
                hi[k] = hi[k].max(v);
            }
        }
        let center = [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])];
        let half = [0.5 * (hi[0] - lo[0]), 0.5 * (hi[1] - lo[1])];
        if !(half[0] > 1e-9 && half[1] > 1e-9) {
            return Err(LinkageError::InvalidGrid("the grid's servo angles span no range".into()));
        }
        let inv_scale = [1.0 / half[0], 1.0 / half[1]];

        let mut design = DMatrix::<f64>::zeros(data.len(), n);
        let mut targets = DMatrix::<f64>::zeros(data.len(), 2);
        let mut row = vec![0.0; n];
        for (r, (a, phi)) in data.iter().enumerate() {
            let (x, y) = ((a.alpha1 - center[0]) * inv_scale[0], (a.alpha2 - center[1]) * inv_scale[1]);
            monomials(d, x, y, &mut row);
            for (c, v) in row.iter().enumerate() {
                design[(r, c)] = *v;
            }
            targets[(r, 0)] = phi.phi1;
            targets[(r, 1)] = phi.phi2;
        }
        let svd = design.svd(true, true);
        let max_sv = svd.singular_values.max();
        let solution = svd
            .solve(&targets, 1e-13 * max_sv)
            .map_err(|e| LinkageError::InvalidGrid(format!("least-squares fit failed: {e}")))?;
        let coefficients = (0..n).map(|c| [solution[(c, 0)], solution[(c, 1)]]).collect();
        let placeholder = FitError { max_deg: 0.0, rms_deg: 0.0, points: 0 };
        let mut fit = Self {
            file: FitFile {
                degree: d,
                settings,
                linkage: linkage.clone(),
                center,
                inv_scale,
                coefficients,
                fit_error: placeholder,
                test_error: placeholder,
            },
        };
        fit.file.fit_error = fit.error_on(&data);
        // Half a step in, so that no test pose is a fitting pose.
        let (r, h) = (settings.range_deg.to_radians(), 0.5 * settings.step_deg.to_radians());
        let test_axis = Axis::new(-r + h, r - h, 2.0 * h)?;
        fit.file.test_error = fit.error_on(&samples(linkage, test_axis, test_axis));
        Ok(fit)
    }

    fn error_on(&self, data: &[(ServoAngles, FootAngles)]) -> FitError {
        let (mut max, mut sum_sq) = (0.0f64, 0.0);
        for (a, phi) in data {
            // Every sample lies in the box by construction, or is an offset-grid pose inside the fitting
            // grid whose servo angles a continuous IK keeps inside it; a pose outside counts as infinite.
            let e = self.eval(*a).map_or(f64::INFINITY, |p| pose_distance(p, *phi).to_degrees());
            max = max.max(e);
            sum_sq += e * e;
        }
        let points = data.len();
        FitError { max_deg: max, rms_deg: (sum_sq / points.max(1) as f64).sqrt(), points }
    }

    /// Foot angles from servo angles. [`LinkageError::InvalidParameter`] outside the fitted box.
    #[inline]
    pub fn eval(&self, alpha: ServoAngles) -> Result<FootAngles> {
        let f = &self.file;
        let x = (alpha.alpha1 - f.center[0]) * f.inv_scale[0];
        let y = (alpha.alpha2 - f.center[1]) * f.inv_scale[1];
        // Written so that NaN fails too.
        if !(x.abs() <= DOMAIN_MARGIN && y.abs() <= DOMAIN_MARGIN) {
            return Err(self.outside(alpha, x));
        }
        // Horner in x over Horner in y: the coefficients of x^i come in one group of d - i + 1.
        let mut rest = f.coefficients.as_slice();
        let (mut p1, mut p2) = (0.0, 0.0);
        for size in 1..=f.degree + 1 {
            let (group, tail) = rest.split_at(size);
            rest = tail;
            let (q1, q2) = group.iter().fold((0.0, 0.0), |(q1, q2), k| (q1 * y + k[0], q2 * y + k[1]));
            p1 = p1 * x + q1;
            p2 = p2 * x + q2;
        }
        if !(p1.is_finite() && p2.is_finite()) {
            return Err(LinkageError::NonFinite {
                quantity: "the polynomial's foot angle",
                value: if p1.is_finite() { p2 } else { p1 },
            });
        }
        Ok(FootAngles::new(p1, p2))
    }

    #[cold]
    fn outside(&self, alpha: ServoAngles, x: f64) -> LinkageError {
        let k = if x.abs() <= DOMAIN_MARGIN { 1 } else { 0 };
        let (unit, requirement) = match self.file.linkage.chains()[k].kind() {
            crate::ChainKind::Crank => ("rad", "servo angle outside the range the polynomial was fitted on"),
            crate::ChainKind::Linear => ("mm", "actuator length outside the range the polynomial was fitted on"),
        };
        invalid(format!("alpha{} ({unit})", k + 1), [alpha.alpha1, alpha.alpha2][k], requirement)
    }

    /// Total degree.
    pub fn degree(&self) -> usize {
        self.file.degree
    }
    /// How it was fitted.
    pub fn settings(&self) -> &FitSettings {
        &self.file.settings
    }
    /// The linkage it was fitted for.
    pub fn linkage(&self) -> &Linkage {
        &self.file.linkage
    }
    /// Error on the fitting grid.
    pub fn fit_error(&self) -> FitError {
        self.file.fit_error
    }
    /// Error on the grid offset from the fitting grid by half a step (no test pose is a fitting pose).
    pub fn test_error(&self) -> FitError {
        self.file.test_error
    }
    /// The servo-angle box the fit accepts, radians: `([alpha1_min, alpha1_max], [alpha2_min, alpha2_max])`.
    pub fn servo_box(&self) -> ([f64; 2], [f64; 2]) {
        let f = &self.file;
        let half = [1.0 / f.inv_scale[0], 1.0 / f.inv_scale[1]];
        ([f.center[0] - half[0], f.center[0] + half[0]], [f.center[1] - half[1], f.center[1] + half[1]])
    }

    /// JSON text.
    #[cfg(feature = "files")]
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a fit serialises")
    }
    /// From JSON text, validated.
    #[cfg(feature = "files")]
    pub fn from_json(text: &str) -> Result<Self> {
        serde_json::from_str(text).map_err(|e| LinkageError::Io { path: "<fit json>".into(), message: e.to_string() })
    }
    /// Write JSON to a file.
    #[cfg(feature = "files")]
    pub fn save(&self, path: &std::path::Path) -> Result<()> {
        std::fs::write(path, self.to_json())
            .map_err(|e| LinkageError::Io { path: path.display().to_string(), message: e.to_string() })
    }
    /// Read JSON from a file, validated.
    #[cfg(feature = "files")]
    pub fn load(path: &std::path::Path) -> Result<Self> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| LinkageError::Io { path: path.display().to_string(), message: e.to_string() })?;
        serde_json::from_str(&text)
            .map_err(|e| LinkageError::Io { path: path.display().to_string(), message: e.to_string() })
    }
}

/// Largest fitting grid, poses: its dense least-squares matrix (66 columns at degree 10) stays near 100 MB.
pub const MAX_FIT_POSES: usize = 250_000;

/// Largest coefficient a fit file may hold, radians.
const MAX_COEFFICIENT: f64 = 1e6;

/// The monomials `x^i y^j` in evaluation order (see `FitFile::coefficients`).
fn monomials(d: usize, x: f64, y: f64, out: &mut [f64]) {
    let mut k = 0;
    for i in (0..=d).rev() {
        for j in (0..=(d - i)).rev() {
            out[k] = x.powi(i as i32) * y.powi(j as i32);
            k += 1;
        }
    }
}

impl FkSolver for PolynomialFit {
    fn name(&self) -> &'static str {
        "poly"
    }

    /// [`PolynomialFit::eval`] plus the closure residual at its answer (the residual is what makes this
    /// slower than `eval`). `start` is ignored.
    fn solve(&self, alpha: ServoAngles, _start: FootAngles) -> Result<FkSolution> {
        let phi = self.eval(alpha)?;
        super::Closure::new(&self.file.linkage, alpha).finish(phi, 0)
    }
}
