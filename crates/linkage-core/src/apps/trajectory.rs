//! Joint-angle trajectories (gait cycles) from CSV files: a header row, a first column of percent of cycle
//! or time (strictly increasing), and angle columns in degrees (docs/model.md, Gait data).

use serde::{Deserialize, Serialize};

use crate::error::{LinkageError, Result};
use crate::FootAngles;

/// Which joint a trajectory drives; sets the default columns for the files in `data/gait/`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum JointKind {
    /// Ankle: `phi1` = subtalar inversion (+), `phi2` = dorsiflexion (+).
    #[default]
    Ankle,
    /// Hip (the pelvis in place of the foot): `phi1` = adduction (+), `phi2` = flexion (+).
    Hip,
}

impl JointKind {
    /// Default `(phi1 column, phi2 column)` names.
    pub const fn default_columns(self) -> (&'static str, &'static str) {
        match self {
            JointKind::Ankle => ("subtalar_inversion_r_deg", "ankle_dorsiflexion_r_deg"),
            JointKind::Hip => ("hip_adduction_r_deg", "hip_flexion_r_deg"),
        }
    }
    /// Default joint-moment columns (N m) about the same two angles, `(phi1, phi2)`.
    pub const fn default_moment_columns(self) -> (&'static str, &'static str) {
        match self {
            JointKind::Ankle => ("subtalar_inversion_r_moment_nm", "ankle_dorsiflexion_r_moment_nm"),
            JointKind::Hip => ("hip_adduction_r_moment_nm", "hip_flexion_r_moment_nm"),
        }
    }
    /// Lower-case name (`"ankle"`, `"hip"`).
    pub const fn name(self) -> &'static str {
        match self {
            JointKind::Ankle => "ankle",
            JointKind::Hip => "hip",
        }
    }
}

/// A sampled trajectory of foot (or pelvis) angles.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Trajectory {
    /// Name of the first column (e.g. `percent_gait_cycle` or `time_s`).
    pub time_column: String,
    /// The first column's values, as in the file.
    pub time: Vec<f64>,
    /// The poses, radians.
    pub phi: Vec<FootAngles>,
    /// The column read as `phi1`, with a leading `-` where its values were negated.
    pub phi1_column: String,
    /// The column read as `phi2`, signed alike.
    pub phi2_column: String,
    /// Joint moments about `(phi1, phi2)` per sample, N m, in the signs of the angle columns (generalised
    /// forces of the two angles); empty unless read ([`Trajectory::parse_with_moments`]).
    #[serde(default)]
    pub moments: Vec<[f64; 2]>,
    /// The columns read as the moments, signed alike.
    #[serde(default)]
    pub moment_columns: Option<[String; 2]>,
}

/// The names of a CSV header row.
fn split_header(line: &str) -> Vec<&str> {
    line.split(',').map(|h| h.trim().trim_matches('"').trim_start_matches('\u{feff}')).collect()
}

/// The column names of CSV text (its first non-blank line); empty for empty text.
pub(crate) fn header_names(text: &str) -> Vec<String> {
    text.lines()
        .find(|l| !l.trim().is_empty())
        .map_or_else(Vec::new, |l| split_header(l).into_iter().map(str::to_string).collect())
}

fn err(source: &str, line: usize, column: &str, message: impl Into<String>) -> LinkageError {
    LinkageError::Trajectory {
        source_name: source.to_string(),
        line,
        column: column.to_string(),
        message: message.into(),
    }
}

impl Trajectory {
    /// Parse CSV text. `phi1_column` and `phi2_column` name header columns (or give 1-based indices); a
    /// leading `-` on a name that is not itself a column negates the column's values. `source` names the
    /// input in error messages.
    pub fn parse(text: &str, source: &str, phi1_column: &str, phi2_column: &str) -> Result<Self> {
        Self::parse_columns(text, source, [phi1_column, phi2_column], None)
    }

    /// [`Trajectory::parse`] with two joint-moment columns too (N m, about `phi1` and `phi2`).
    pub fn parse_with_moments(
        text: &str,
        source: &str,
        angle_columns: [&str; 2],
        moment_columns: [&str; 2],
    ) -> Result<Self> {
        Self::parse_columns(text, source, angle_columns, Some(moment_columns))
    }

    fn parse_columns(text: &str, source: &str, angles: [&str; 2], moments: Option<[&str; 2]>) -> Result<Self> {
        let [phi1_column, phi2_column] = angles;
        let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty());
        let Some((header_idx, header)) = lines.next() else {
            return Err(err(source, 0, "-", "empty file: expected a header row and samples"));
        };
        let names = split_header(header);
        let find = |want: &str| -> Result<(usize, f64)> {
            if let Some(i) = names.iter().position(|n| *n == want) {
                return Ok((i, 1.0));
            }
            let (column, sign) = match want.strip_prefix('-') {
                Some(rest) => (rest, -1.0),
                None => (want, 1.0),
            };
            if let Some(i) = names.iter().position(|n| *n == column) {
                return Ok((i, sign));
            }
            match column.parse::<usize>() {
                Ok(i) if (1..=names.len()).contains(&i) => Ok((i - 1, sign)),
                _ => Err(err(
                    source,
                    header_idx + 1,
                    want,
                    format!("no such column; the header has: {}", names.join(", ")),
                )),
            }
        };
        let (c1, c2) = (find(phi1_column)?, find(phi2_column)?);
        let m = moments.map(|[a, b]| Ok::<_, LinkageError>([find(a)?, find(b)?])).transpose()?;
        let label = |(i, sign): (usize, f64)| if sign < 0.0 { format!("-{}", names[i]) } else { names[i].to_string() };
        let mut traj = Trajectory {
            time_column: names[0].to_string(),
            time: Vec::new(),
            phi: Vec::new(),
            phi1_column: label(c1),
            phi2_column: label(c2),
            moments: Vec::new(),
            moment_columns: m.map(|[a, b]| [label(a), label(b)]),
        };
        for (idx, line) in lines {
            let cells: Vec<&str> = line.split(',').map(str::trim).collect();
            if cells.len() != names.len() {
                return Err(err(
                    source,
                    idx + 1,
                    "-",
                    format!("{} cells, but the header has {} columns", cells.len(), names.len()),
                ));
            }
            let number = |c: usize| -> Result<f64> {
                match cells[c].parse::<f64>() {
                    Ok(v) if v.is_finite() => Ok(v),
                    _ => Err(err(source, idx + 1, names[c], format!("not a finite number: {:?}", cells[c]))),
                }
            };
            let time = number(0)?;
            // Servo speeds divide by time steps: a repeated or backward time is a malformed file.
            if let Some(&prev) = traj.time.last() {
                if !(time > prev) {
                    return Err(err(source, idx + 1, names[0], format!("{time} does not increase (previous {prev})")));
                }
            }
            traj.time.push(time);
            // `+ 0.0`: a negated zero reads as zero, not -0.
            let value = |(i, sign): (usize, f64)| Ok::<_, LinkageError>(sign * number(i)? + 0.0);
            traj.phi.push(FootAngles::from_degrees(value(c1)?, value(c2)?));
            if let Some([a, b]) = m {
                traj.moments.push([value(a)?, value(b)?]);
            }
        }
        if traj.phi.is_empty() {
            return Err(err(source, header_idx + 1, "-", "no samples after the header"));
        }
        Ok(traj)
    }

    /// Read a CSV file (see [`Trajectory::parse`]).
    pub fn from_path(path: impl AsRef<std::path::Path>, phi1_column: &str, phi2_column: &str) -> Result<Self> {
        let path = path.as_ref();
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| LinkageError::Io { path: name.clone(), message: e.to_string() })?;
        Self::parse(&text, &name, phi1_column, phi2_column)
    }

    /// Read a CSV file with joint-moment columns too (see [`Trajectory::parse_with_moments`]).
    pub fn from_path_with_moments(
        path: impl AsRef<std::path::Path>,
        angle_columns: [&str; 2],
        moment_columns: [&str; 2],
    ) -> Result<Self> {
        let path = path.as_ref();
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| LinkageError::Io { path: name.clone(), message: e.to_string() })?;
        Self::parse_with_moments(&text, &name, angle_columns, moment_columns)
    }

    /// Read a CSV file with the default columns of a joint.
    pub fn from_path_for(path: impl AsRef<std::path::Path>, joint: JointKind) -> Result<Self> {
        let (c1, c2) = joint.default_columns();
        Self::from_path(path, c1, c2)
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.phi.len()
    }
    /// Never true for a parsed trajectory.
    pub fn is_empty(&self) -> bool {
        self.phi.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const OK: &str = "percent,a_deg,b_deg\n0,1.0,2.0\n50,-3,4\n";

    #[test]
    fn parses_by_name_and_index() {
        let t = Trajectory::parse(OK, "t.csv", "b_deg", "2").unwrap();
        assert_eq!(t.len(), 2);
        assert_eq!(t.time, vec![0.0, 50.0]);
        assert!((t.phi[1].phi1 - 4f64.to_radians()).abs() < 1e-15);
        assert!((t.phi[1].phi2 + 3f64.to_radians()).abs() < 1e-15);
    }

    /// A file saved with a UTF-8 byte-order mark (as spreadsheet programs do) names its first column without it.
    #[test]
    fn a_byte_order_mark_is_not_part_of_the_first_name() {
        let t = Trajectory::parse(&format!("\u{feff}{OK}"), "t.csv", "a_deg", "b_deg").unwrap();
        assert_eq!(t.time_column, "percent");
        assert_eq!(t.time, vec![0.0, 50.0]);
    }

    #[test]
    fn malformed_files_name_line_and_column() {
        let e = Trajectory::parse("p,a,b\n0,1,x\n", "f", "a", "b").unwrap_err();
        assert!(matches!(&e, LinkageError::Trajectory { line: 2, column, .. } if column == "b"), "{e}");
        let e = Trajectory::parse("p,a,b\n0,1\n", "f", "a", "b").unwrap_err();
        assert!(matches!(e, LinkageError::Trajectory { line: 2, .. }));
        let e = Trajectory::parse("p,a,b\n", "f", "a", "b").unwrap_err();
        assert!(e.to_string().contains("no samples"));
        let e = Trajectory::parse("", "f", "a", "b").unwrap_err();
        assert!(e.to_string().contains("empty"));
        let e = Trajectory::parse(OK, "f", "nope", "b_deg").unwrap_err();
        assert!(e.to_string().contains("no such column"), "{e}");
        let e = Trajectory::parse("p,a,b\n0,1,inf\n", "f", "a", "b").unwrap_err();
        assert!(e.to_string().contains("finite"));
        let e = Trajectory::parse("p,a,b\n0,1,2\n\n5,1,2\n5,1,2\n", "f", "a", "b").unwrap_err();
        assert!(matches!(&e, LinkageError::Trajectory { line: 5, column, .. } if column == "p"), "{e}");
    }
}
