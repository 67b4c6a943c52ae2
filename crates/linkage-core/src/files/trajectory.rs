//! Joint-angle trajectories (gait cycles) from CSV files: a header row, a first column of percent of cycle
//! or time (strictly increasing), and angle columns in degrees (docs/model.md, Gait data).

use serde::{Deserialize, Serialize};

use crate::error::{LinkageError, Num, Result};
use crate::model::anatomy::JointKind;
use crate::{FootAngles, Linkage};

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

/// The records of CSV text with their 1-based line numbers, fields trimmed, blank lines skipped; a
/// quoted field may hold commas, quotes (doubled) and line breaks. `Err` is a record the CSV parser
/// cannot read, with its line.
fn records(text: &str) -> impl Iterator<Item = std::result::Result<(usize, csv::StringRecord), (usize, String)>> + '_ {
    let reader =
        csv::ReaderBuilder::new().has_headers(false).flexible(true).trim(csv::Trim::All).from_reader(text.as_bytes());
    let bytes = text.as_bytes();
    // The line of a record from its byte offset, counted here: the parser's own line count skips blank
    // lines. The offset is where the blank lines before the record start, so those are stepped over.
    let (mut at, mut line) = (0usize, 1usize);
    let mut line_of = move |pos: Option<&csv::Position>| {
        let mut start = pos.map_or(at, |p| p.byte() as usize).clamp(at, bytes.len());
        while start < bytes.len() && matches!(bytes[start], b'\r' | b'\n') {
            start += 1;
        }
        line += bytes[at..start].iter().filter(|&&b| b == b'\n').count();
        at = start;
        line
    };
    reader.into_records().filter_map(move |r| match r {
        // A line of blanks (one empty field); a line of empty cells (",,") is a row, and an error.
        Ok(rec) if rec.len() == 1 && rec[0].is_empty() => None,
        Ok(rec) => Some(Ok((line_of(rec.position()), rec))),
        Err(e) => Some(Err((line_of(e.position()), e.to_string()))),
    })
}

/// The names of a CSV header record (a byte-order mark is not part of the first).
fn header_of(record: &csv::StringRecord) -> Vec<String> {
    record.iter().map(|h| h.trim_start_matches('\u{feff}').trim().to_string()).collect()
}

/// The column names of CSV text (its first non-blank record); empty for empty text.
pub(crate) fn header_names(text: &str) -> Vec<String> {
    match records(text).next() {
        Some(Ok((_, record))) => header_of(&record),
        _ => Vec::new(),
    }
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
        let mut lines = records(text);
        let (header_line, header) = match lines.next() {
            None => return Err(err(source, 0, "-", "empty file: expected a header row and samples")),
            Some(Err((line, message))) => return Err(err(source, line, "-", message)),
            Some(Ok(h)) => h,
        };
        let names = header_of(&header);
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
                _ => {
                    Err(err(source, header_line, want, format!("no such column; the header has: {}", names.join(", "))))
                }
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
        for record in lines {
            let (line, cells) = record.map_err(|(line, message)| err(source, line, "-", message))?;
            if cells.len() != names.len() {
                return Err(err(
                    source,
                    line,
                    "-",
                    format!("{} cells, but the header has {} columns", cells.len(), names.len()),
                ));
            }
            let number = |c: usize| -> Result<f64> {
                match cells[c].parse::<f64>() {
                    Ok(v) if v.is_finite() => Ok(v),
                    _ => Err(err(source, line, &names[c], format!("not a finite number: {:?}", &cells[c]))),
                }
            };
            let time = number(0)?;
            // Servo speeds divide by time steps: a repeated or backward time is a malformed file.
            if let Some(&prev) = traj.time.last() {
                if !(time > prev) {
                    return Err(err(
                        source,
                        line,
                        &names[0],
                        format!("{} does not increase (previous {})", Num(time), Num(prev)),
                    ));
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
            return Err(err(source, header_line, "-", "no samples after the header"));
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

/// Which gait columns to read for a linkage. A column given here is read as given (name or 1-based index; a
/// leading `-` negates it) and overrides the design's `[anatomy]`; the others come from the anatomy, or,
/// for a design without one, from the default columns of `joint` ([`JointKind::default_columns`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct GaitColumns {
    /// The joint whose default columns a design without `[anatomy]` reads; `None`: the ankle's where the
    /// file has them, else the hip's. With `[anatomy]` it must be the anatomy's joint.
    pub joint: Option<JointKind>,
    /// Columns read as `q1` and `q2`, degrees.
    pub angles: [Option<String>; 2],
    /// Columns read as the joint moments about `q1` and `q2`, N m.
    pub moments: [Option<String>; 2],
    /// Whether to read joint moments.
    pub with_moments: bool,
}

/// A gait read for a linkage: the trajectory in the joint's angles (and moments), the joint it was read
/// as, and what the reader should be told.
#[derive(Debug, Clone, PartialEq)]
pub struct GaitRead {
    /// The samples; its column names carry a leading `-` where a column was negated.
    pub trajectory: Trajectory,
    /// The joint whose columns were read.
    pub joint: JointKind,
    /// One line each: the mapping was not declared, the other leg's columns were used, explicit columns
    /// override the anatomy.
    pub notices: Vec<String>,
}

fn unsigned(column: &str) -> &str {
    column.strip_prefix('-').unwrap_or(column)
}

/// # Gait files read in the joint's angles (feature `files`)
impl Linkage {
    /// Read a gait CSV in this linkage's joint angles (see [`Linkage::parse_gait`]).
    pub fn read_gait(&self, path: impl AsRef<std::path::Path>, columns: &GaitColumns) -> Result<GaitRead> {
        let path = path.as_ref();
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| LinkageError::Io { path: name.clone(), message: e.to_string() })?;
        self.parse_gait(&text, &name, columns)
    }

    /// Parse gait CSV text in this linkage's joint angles: the columns and signs of its `[anatomy]`
    /// ([`crate::Anatomy::mapping`]) of its leg, or of the other leg where the file has only those (anatomical
    /// angles are the same on mirror-image legs), each overridden by `columns`; without `[anatomy]`, the
    /// default columns, with a notice that the mapping was not declared.
    pub fn parse_gait(&self, text: &str, source: &str, columns: &GaitColumns) -> Result<GaitRead> {
        let header = header_names(text);
        let has = |c: &str| {
            let c = unsigned(c);
            header.iter().any(|h| h == c) || c.parse::<usize>().is_ok()
        };
        let mut notices = Vec::new();
        let given = |k: usize, moment: bool| if moment { &columns.moments[k] } else { &columns.angles[k] };
        // The columns a choice of defaults reads, where nothing is given.
        let pick = |angles: [String; 2], moments: [String; 2]| -> ([String; 2], [String; 2]) {
            let one =
                |k: usize, moment: bool, d: &[String; 2]| given(k, moment).clone().unwrap_or_else(|| d[k].clone());
            ([one(0, false, &angles), one(1, false, &angles)], [one(0, true, &moments), one(1, true, &moments)])
        };
        let all_there = |angles: &[String; 2], moments: &[String; 2]| {
            angles.iter().all(|c| has(c)) && (!columns.with_moments || moments.iter().all(|c| has(c)))
        };
        let (joint, (angles, moments)) = match (self.gait_mapping(), self.anatomy()) {
            (Some(m), Some(a)) => {
                if let Some(j) = columns.joint.filter(|j| *j != m.joint) {
                    return Err(crate::model::anatomy::key_error(
                        "anatomy.joint",
                        format!(
                            "the design's [anatomy] is a {} {}: its gait cannot be read as a {}'s",
                            a.side.name(),
                            m.joint.name(),
                            j.name()
                        ),
                    ));
                }
                let own = pick(m.angle_columns(m.side), m.moment_columns(m.side));
                let other = pick(m.angle_columns(m.side.other()), m.moment_columns(m.side.other()));
                let chosen = if !all_there(&own.0, &own.1) && all_there(&other.0, &other.1) {
                    notices.push(format!(
                        "{source} has no {} columns of the {} leg: reading the {} leg's ({}), as [anatomy]'s {} {} \
                         (anatomical angles are the same on mirror-image legs)",
                        m.joint.name(),
                        m.side.name(),
                        m.side.other().name(),
                        other.0.iter().map(|c| unsigned(c)).collect::<Vec<_>>().join(", "),
                        m.side.name(),
                        m.joint.name()
                    ));
                    (other, m.side.other())
                } else {
                    (own, m.side)
                };
                let overridden: Vec<String> = (0..4)
                    .filter_map(|i| {
                        let (k, moment) = (i % 2, i >= 2);
                        let anatomy = if moment { m.moment_columns(chosen.1) } else { m.angle_columns(chosen.1) };
                        given(k, moment)
                            .as_ref()
                            .filter(|g| (!moment || columns.with_moments) && **g != anatomy[k])
                            .map(|g| {
                                format!(
                                    "{} = {g} (not {})",
                                    if moment { format!("moment {}", k + 1) } else { format!("q{}", k + 1) },
                                    anatomy[k]
                                )
                            })
                    })
                    .collect();
                if !overridden.is_empty() {
                    notices.push(format!("columns given override [anatomy]: {}", overridden.join(", ")));
                }
                (m.joint, chosen.0)
            }
            _ => {
                let defaults = |j: JointKind| {
                    let ((a1, a2), (m1, m2)) = (j.default_columns(), j.default_moment_columns());
                    pick([a1.into(), a2.into()], [m1.into(), m2.into()])
                };
                let joint = columns.joint.unwrap_or_else(|| {
                    let (a, m) = defaults(JointKind::Ankle);
                    let (ha, hm) = defaults(JointKind::Hip);
                    if !all_there(&a, &m) && all_there(&ha, &hm) {
                        JointKind::Hip
                    } else {
                        JointKind::Ankle
                    }
                });
                let chosen = defaults(joint);
                notices.push(format!(
                    "the design declares no [anatomy]: q1 = {}, q2 = {} as given or by the {}'s default columns, \
                     whatever the joint's axes (docs/design-file.md, [anatomy])",
                    chosen.0[0],
                    chosen.0[1],
                    joint.name()
                ));
                (joint, chosen)
            }
        };
        let trajectory = if columns.with_moments {
            Trajectory::parse_with_moments(text, source, [&angles[0], &angles[1]], [&moments[0], &moments[1]])?
        } else {
            Trajectory::parse(text, source, &angles[0], &angles[1])?
        };
        Ok(GaitRead { trajectory, joint, notices })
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

    /// A real CSV reader: a quoted field may hold a comma (in a note column or a column's name), a doubled
    /// quote and a line break, and quoted numbers read as numbers.
    #[test]
    fn quoted_fields_with_commas_are_one_field() {
        let text = "time_s,\"ankle, deg\",b_deg,note\n0,1,\"2\",\"heel strike, left\"\n0.5,3,4,\"say \"\"hi\"\", then\nstop\"\n";
        let t = Trajectory::parse(text, "q.csv", "ankle, deg", "b_deg").unwrap();
        assert_eq!(t.time, vec![0.0, 0.5]);
        assert_eq!(t.phi1_column, "ankle, deg");
        assert!((t.phi[1].phi1 - 3f64.to_radians()).abs() < 1e-15 && (t.phi[0].phi2 - 2f64.to_radians()).abs() < 1e-15);
        assert_eq!(header_names(text), ["time_s", "ankle, deg", "b_deg", "note"]);
        let t = Trajectory::parse("p,a,b\r\n0,1,2\r\n1,3,4\r\n", "crlf.csv", "a", "b").unwrap();
        assert_eq!(t.len(), 2);
    }

    /// Errors name the file's own line, also after a quoted field that spans two lines and after blank lines.
    #[test]
    fn line_numbers_count_the_lines_of_the_file() {
        let text = "p,a,b,n\n\n0,1,2,\"two\nlines\"\n1,1,x,y\n";
        let e = Trajectory::parse(text, "f", "a", "b").unwrap_err();
        assert!(matches!(&e, LinkageError::Trajectory { line: 5, column, .. } if column == "b"), "{e}");
        assert_eq!(e.to_string(), "f: line 5, column b: not a finite number: \"x\"");
        let e = Trajectory::parse("p,a,b\n0,1,2,\"3, 4\"\n", "f", "a", "b").unwrap_err();
        assert_eq!(e.to_string(), "f: line 2, column -: 4 cells, but the header has 3 columns");
        let e = Trajectory::parse("p,a,b\n0,1,2\n , ,\n", "f", "a", "b").unwrap_err();
        assert_eq!(e.to_string(), "f: line 3, column p: not a finite number: \"\"");
        let e = Trajectory::parse("p,a,b\r\n\r\n0,1,x\r\n", "f", "a", "b").unwrap_err();
        assert!(matches!(&e, LinkageError::Trajectory { line: 3, .. }), "{e}");
        let e = Trajectory::parse("  \n\n p , a , b \n", "f", "a", "b").unwrap_err();
        assert_eq!(e.to_string(), "f: line 3, column -: no samples after the header");
    }
}
