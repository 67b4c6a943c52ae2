//! A front end's changes to a design's grid and joint limit (the CLI's `--range`, `--q1-range`, `--step`,
//! `--joint-limit`; Python's `range_deg`, `q1_deg`, `step_deg`, `joint_limit_deg`), checked and applied in
//! one place: both front ends resolve settings the same way, and each error names the front end's argument.

use super::{Grid, WorkspaceSettings};
use crate::error::{LinkageError, Num, Result};

/// Grid and joint-limit arguments, degrees; `None` keeps the base settings' value.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct GridOverrides {
    /// Half-width of a square grid, `[-r, r]` for both angles (at most 180).
    pub range_deg: Option<f64>,
    /// The two angles' `[min, max]`, given together (within `[-180, 180]`); not with `range_deg`.
    pub ranges_deg: [Option<[f64; 2]>; 2],
    /// Largest grid step.
    pub step_deg: Option<f64>,
    /// Travel of the joints without their own, in `(0, 180)`; `INFINITY` for no limit.
    pub joint_limit_deg: Option<f64>,
}

/// What a front end calls each argument of [`GridOverrides`], for its error messages.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct OverrideNames {
    /// `range_deg`'s name.
    pub range: &'static str,
    /// `ranges_deg`'s names.
    pub ranges: [&'static str; 2],
    /// `step_deg`'s name.
    pub step: &'static str,
    /// `joint_limit_deg`'s name.
    pub joint_limit: &'static str,
}

impl OverrideNames {
    /// The `linkage` command line's flags.
    pub const CLI: Self =
        Self { range: "--range", ranges: ["--q1-range", "--q2-range"], step: "--step", joint_limit: "--joint-limit" };
    /// Python's keywords.
    pub const PYTHON: Self =
        Self { range: "range_deg", ranges: ["q1_deg", "q2_deg"], step: "step_deg", joint_limit: "joint_limit_deg" };
}

impl GridOverrides {
    /// `base` with these arguments applied; the grid at most [`super::MAX_GRID_POSES`] poses. Errors name the
    /// argument by `names` and give its value.
    pub fn apply(&self, base: WorkspaceSettings, names: &OverrideNames) -> Result<WorkspaceSettings> {
        let invalid = |name: &str, value: f64, requirement: &'static str| LinkageError::InvalidParameter {
            name: name.to_string(),
            value,
            requirement,
        };
        let ranges = match (self.range_deg, self.ranges_deg) {
            (Some(_), [Some(_), _] | [_, Some(_)]) => {
                return Err(LinkageError::InvalidGrid(format!(
                    "give {} or {} and {}, not both",
                    names.range, names.ranges[0], names.ranges[1]
                )))
            }
            (Some(r), _) => {
                if !(r.is_finite() && (0.0..=180.0).contains(&r)) {
                    return Err(invalid(names.range, r, "must be in [0, 180] degrees"));
                }
                Some([[-r, r]; 2])
            }
            (None, [Some(a), Some(b)]) => {
                for (name, [lo, hi]) in names.ranges.into_iter().zip([a, b]) {
                    if !(lo.is_finite() && hi.is_finite() && lo <= hi && lo >= -180.0 && hi <= 180.0) {
                        return Err(LinkageError::InvalidGrid(format!(
                            "{name} [{}, {}]: must be finite, MIN <= MAX, within [-180, 180] degrees",
                            Num(lo),
                            Num(hi)
                        )));
                    }
                }
                Some([a, b])
            }
            (None, [None, None]) => None,
            (None, _) => {
                return Err(LinkageError::InvalidGrid(format!(
                    "{} and {} go together",
                    names.ranges[0], names.ranges[1]
                )))
            }
        };
        if let Some(s) = self.step_deg {
            if !(s.is_finite() && s > 0.0) {
                return Err(invalid(names.step, s, "must be a finite number of degrees > 0"));
            }
        }
        let described = |k: usize| {
            let range = match (self.range_deg, ranges) {
                (Some(r), _) => format!("{} {}", names.range, Num(r)),
                (None, Some(r)) => format!("{} [{}, {}]", names.ranges[k], Num(r[k][0]), Num(r[k][1])),
                (None, None) => String::new(),
            };
            let step = self.step_deg.map_or(String::new(), |s| format!("{} {}", names.step, Num(s)));
            match (range.is_empty(), step.is_empty()) {
                (false, false) => format!("{range} with {step}"),
                (true, _) => step,
                (false, true) => range,
            }
        };
        let why = |e: LinkageError| match e {
            LinkageError::InvalidGrid(m) => m,
            other => other.to_string(),
        };
        let grid: Grid = base
            .grid
            .with_overrides(ranges, self.step_deg)
            .map_err(|(k, e)| LinkageError::InvalidGrid(format!("{}: {}", described(k), why(e))))?;
        grid.check_size().map_err(|e| LinkageError::InvalidGrid(format!("{}: {}", described(0), why(e))))?;
        let joint_limit = match self.joint_limit_deg {
            None => base.joint_limit,
            Some(d) if d == f64::INFINITY => f64::INFINITY,
            Some(d) if d > 0.0 && d < 180.0 => d.to_radians(),
            Some(d) => return Err(invalid(names.joint_limit, d, "must be in (0, 180) degrees, or none")),
        };
        Ok(WorkspaceSettings { grid, joint_limit })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn apply(o: GridOverrides) -> Result<WorkspaceSettings> {
        o.apply(WorkspaceSettings::paper(), &OverrideNames::PYTHON)
    }

    #[test]
    fn nothing_given_is_the_base() {
        assert_eq!(apply(GridOverrides::default()).unwrap(), WorkspaceSettings::paper());
    }

    #[test]
    fn each_argument_lands_where_it_says() {
        let s = apply(GridOverrides { range_deg: Some(10.0), step_deg: Some(1.0), ..Default::default() }).unwrap();
        assert_eq!((s.grid.phi1.len, s.grid.phi2.len), (21, 21));
        assert!((s.grid.phi1.min + 10f64.to_radians()).abs() < 1e-15);
        let s = apply(GridOverrides {
            ranges_deg: [Some([-10.0, 5.0]), Some([-3.0, 3.0])],
            step_deg: Some(1.0),
            joint_limit_deg: Some(f64::INFINITY),
            ..Default::default()
        })
        .unwrap();
        assert_eq!((s.grid.phi1.len, s.grid.phi2.len, s.joint_limit), (16, 7, f64::INFINITY));
        let s = apply(GridOverrides { joint_limit_deg: Some(30.0), ..Default::default() }).unwrap();
        assert_eq!((s.grid, s.joint_limit), (Grid::paper_workspace(), 30f64.to_radians()));
    }

    #[test]
    fn errors_name_the_argument_and_value() {
        let message = |o: GridOverrides, names: &OverrideNames| {
            o.apply(WorkspaceSettings::paper(), names).unwrap_err().to_string()
        };
        let cases = [
            (GridOverrides { range_deg: Some(-1.0), ..Default::default() }, "range_deg = -1"),
            (GridOverrides { range_deg: Some(f64::NAN), ..Default::default() }, "range_deg = NaN"),
            (GridOverrides { ranges_deg: [Some([-1.0, 1.0]), None], ..Default::default() }, "q1_deg and q2_deg"),
            (
                GridOverrides { ranges_deg: [Some([1.0, -1.0]), Some([0.0, 1.0])], ..Default::default() },
                "q1_deg [1, -1]",
            ),
            (
                GridOverrides { range_deg: Some(5.0), ranges_deg: [Some([0.0, 1.0]); 2], ..Default::default() },
                "not both",
            ),
            (GridOverrides { step_deg: Some(0.0), ..Default::default() }, "step_deg = 0"),
            (
                GridOverrides { range_deg: Some(1.0), step_deg: Some(5.0), ..Default::default() },
                "range_deg 1 with step_deg 5",
            ),
            (GridOverrides { step_deg: Some(1e-5), ..Default::default() }, "step_deg 1e-5: 5000001 x 5000001"),
            (GridOverrides { joint_limit_deg: Some(0.0), ..Default::default() }, "joint_limit_deg = 0"),
            (GridOverrides { joint_limit_deg: Some(180.0), ..Default::default() }, "joint_limit_deg = 180"),
        ];
        for (o, want) in cases {
            let got = message(o, &OverrideNames::PYTHON);
            assert!(got.contains(want), "{got:?} lacks {want:?}");
        }
        let cli = message(
            GridOverrides { ranges_deg: [Some([-2.0, 2.0]); 2], step_deg: Some(9.0), ..Default::default() },
            &OverrideNames::CLI,
        );
        assert!(cli.contains("--q1-range [-2, 2] with --step 9"), "{cli}");
    }
}
