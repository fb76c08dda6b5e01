//! Co-simulation regression runs: a trajectory against a stored one (CSV as
//! [`Trajectory::write_csv`] writes it), with `|run − reference| ≤ atol + rtol·|reference|`
//! for every reference column at every reference time.

use crate::master::Trajectory;
use std::fmt;
use std::path::Path;

/// A stored trajectory: column names (without "time"), times and rows.
pub fn read_csv(path: &Path) -> Result<Trajectory, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read the reference {}: {e}", path.display()))?;
    parse_csv(&text, &path.display().to_string())
}

/// Splits one header line of quoted (or bare) names.
fn header_fields(line: &str) -> Vec<String> {
    let mut fields = Vec::new();
    let mut chars = line.chars().peekable();
    loop {
        let mut field = String::new();
        if chars.peek() == Some(&'"') {
            chars.next();
            while let Some(c) = chars.next() {
                if c == '"' {
                    if chars.peek() == Some(&'"') {
                        chars.next();
                        field.push('"');
                    } else {
                        break;
                    }
                } else {
                    field.push(c);
                }
            }
            // Up to the separator.
            for c in chars.by_ref() {
                if c == ',' {
                    break;
                }
            }
            fields.push(field);
            if chars.peek().is_none() {
                break;
            }
        } else {
            let mut ended = true;
            for c in chars.by_ref() {
                if c == ',' {
                    ended = false;
                    break;
                }
                field.push(c);
            }
            fields.push(field.trim().to_string());
            if ended {
                break;
            }
        }
    }
    fields
}

pub fn parse_csv(text: &str, source: &str) -> Result<Trajectory, String> {
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let (_, header) = lines
        .next()
        .ok_or_else(|| format!("{source}: empty file, expected a header line"))?;
    let mut names = header_fields(header.trim_end_matches('\r'));
    if names.first().map(String::as_str) != Some("time") {
        return Err(format!("{source}: the first column must be \"time\""));
    }
    names.remove(0);
    let mut trajectory = Trajectory::new(names);
    for (number, line) in lines {
        let values = line
            .trim_end_matches('\r')
            .split(',')
            .map(|v| v.trim().parse::<f64>())
            .collect::<Result<Vec<f64>, _>>()
            .map_err(|e| format!("{source}:{}: {e}", number + 1))?;
        if values.len() != trajectory.names().len() + 1 {
            return Err(format!(
                "{source}:{}: {} values, expected {}",
                number + 1,
                values.len(),
                trajectory.names().len() + 1
            ));
        }
        trajectory.push_row(values[0], &values[1..]);
    }
    Ok(trajectory)
}

/// Where a run leaves the tolerance band.
#[derive(Clone, Debug, PartialEq)]
pub struct Deviation {
    pub variable: String,
    pub time: f64,
    pub value: f64,
    pub reference: f64,
    /// `|value − reference|`
    pub error: f64,
    /// `atol + rtol·|reference|`
    pub allowed: f64,
}

/// The outcome of a comparison.
#[derive(Clone, Debug, PartialEq)]
pub struct Comparison {
    pub columns: usize,
    pub points: usize,
    /// The first deviation in time (then in column order), if any.
    pub first: Option<Deviation>,
    /// The largest `error / allowed` over everything, if any deviation.
    pub worst: Option<Deviation>,
    /// Number of (time, variable) pairs out of tolerance.
    pub failures: usize,
}

impl fmt::Display for Deviation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} at t = {} s: {} vs reference {} (|error| = {:.3e} > {:.3e})",
            self.variable, self.time, self.value, self.reference, self.error, self.allowed
        )
    }
}

/// Compares `run` with `reference` at the reference's time points, which must be points of
/// the run too (to 1e-9 of the step). Structural mismatches (a missing column, another
/// time grid) are errors.
pub fn compare(
    run: &Trajectory,
    reference: &Trajectory,
    rtol: f64,
    atol: f64,
) -> Result<Comparison, String> {
    if !(rtol >= 0.0 && atol >= 0.0) {
        return Err(format!("rtol = {rtol} and atol = {atol} must be >= 0"));
    }
    let mut columns = Vec::new();
    for name in reference.names() {
        let index = run
            .names()
            .iter()
            .position(|n| n == name)
            .ok_or_else(|| format!("the run has no column {name:?} of the reference"))?;
        columns.push(index);
    }
    let run_time = run.time();
    let scale = run_time
        .windows(2)
        .map(|w| w[1] - w[0])
        .fold(0.0, f64::max)
        .max(f64::MIN_POSITIVE);
    let mut comparison = Comparison {
        columns: columns.len(),
        points: reference.len(),
        first: None,
        worst: None,
        failures: 0,
    };
    let mut worst_ratio = 0.0;
    let mut k = 0;
    for (t, row) in reference.time().iter().zip(reference.rows()) {
        while k < run_time.len() && run_time[k] < t - 1e-9 * scale {
            k += 1;
        }
        if k == run_time.len() || (run_time[k] - t).abs() > 1e-9 * scale {
            return Err(format!(
                "the reference has the time point {t}, which the run does not have (another step size or stop time?)"
            ));
        }
        let run_row = run.row(k);
        for (name, (&index, &expected)) in reference.names().iter().zip(columns.iter().zip(row)) {
            let value = run_row[index];
            if value == expected || (value.is_nan() && expected.is_nan()) {
                continue;
            }
            let error = (value - expected).abs();
            let allowed = atol + rtol * expected.abs();
            // NaN on one side only gives a NaN error: a deviation too.
            let bad = error.is_nan() || error > allowed;
            if bad {
                comparison.failures += 1;
                let deviation = Deviation {
                    variable: name.clone(),
                    time: *t,
                    value,
                    reference: expected,
                    error,
                    allowed,
                };
                let ratio = if allowed > 0.0 {
                    error / allowed
                } else {
                    f64::INFINITY
                };
                if comparison.worst.is_none() || ratio > worst_ratio || ratio.is_nan() {
                    worst_ratio = ratio;
                    comparison.worst = Some(deviation.clone());
                }
                comparison.first.get_or_insert(deviation);
            }
        }
    }
    Ok(comparison)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn trajectory(names: &[&str], time: &[f64], rows: &[&[f64]]) -> Trajectory {
        let mut trajectory = Trajectory::new(names.iter().map(|s| s.to_string()).collect());
        for (&t, row) in time.iter().zip(rows) {
            trajectory.push_row(t, row);
        }
        trajectory
    }

    #[test]
    fn csv_round_trip_and_quoted_names() {
        let t = trajectory(
            &["A.x[1]", "B.\"q\",r"],
            &[0.0, 0.5],
            &[&[1.0, -2.5], &[1e-300, 3.0]],
        );
        let dir = std::env::temp_dir().join(format!("fsmc-regression-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("t.csv");
        t.write_csv(&path).unwrap();
        assert_eq!(read_csv(&path).unwrap(), t);
        std::fs::remove_dir_all(&dir).unwrap();
        assert!(parse_csv("x,y\n1,2\n", "s").unwrap_err().contains("time"));
        assert!(parse_csv("time,y\n1\n", "s").unwrap_err().contains("s:2"));
    }

    #[test]
    fn names_the_variable_time_and_size() {
        let reference = trajectory(&["P.x"], &[0.0, 0.1, 0.2], &[&[1.0], &[2.0], &[3.0]]);
        let run = trajectory(
            &["C.u", "P.x"],
            &[0.0, 0.1, 0.2],
            &[&[9.0, 1.0], &[9.0, 2.0 + 1e-7], &[9.0, 3.5]],
        );
        let ok = compare(&run, &reference, 0.0, 1e-6).unwrap();
        assert_eq!(ok.failures, 1);
        let first = ok.first.unwrap();
        assert_eq!((first.variable.as_str(), first.time), ("P.x", 0.2));
        assert!((first.error - 0.5).abs() < 1e-12);
        assert!(first.to_string().contains("P.x at t = 0.2 s"));
        let loose = compare(&run, &reference, 0.2, 0.0).unwrap();
        assert_eq!(loose.failures, 0);
        let missing = trajectory(&["P.y"], &[0.0], &[&[0.0]]);
        assert!(
            compare(&run, &missing, 0.0, 0.0)
                .unwrap_err()
                .contains("P.y")
        );
        let other_grid = trajectory(&["P.x"], &[0.05], &[&[0.0]]);
        assert!(
            compare(&run, &other_grid, 0.0, 0.0)
                .unwrap_err()
                .contains("0.05")
        );
    }
}
