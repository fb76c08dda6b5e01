//! The table of a study: one CSV row per run (`run`, the start values, the metrics, `pass`,
//! `status`), appended to a journal as runs finish and written sorted by run index at the end.
//!
//! The journal is append-only and each row is written by one `write` call and flushed: a
//! killed study leaves complete rows and at most one incomplete last line, which is cut off
//! when the study is started again (its run is then done again).

use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// A number as the table writes it: the shortest text that reads back as the same double,
/// in exponent form outside 1e-4..1e15 (never hundreds of digits); `inf` for a time that
/// never came.
pub fn number(x: f64) -> String {
    if x == 0.0 || (1e-4..1e15).contains(&x.abs()) || !x.is_finite() {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// One row of the table.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    pub run: u64,
    /// The start values as written (numbers or list labels).
    pub values: Vec<String>,
    /// The metrics (empty for a run that failed).
    pub metrics: Vec<f64>,
    pub pass: bool,
    /// `ok`, or why the run failed.
    pub status: String,
}

/// The columns of a study's table.
#[derive(Clone, Debug, PartialEq)]
pub struct Layout {
    pub values: Vec<String>,
    pub metrics: Vec<String>,
}

impl Layout {
    pub fn header(&self) -> String {
        let mut fields = vec!["run".to_string()];
        fields.extend(self.values.iter().cloned());
        fields.extend(self.metrics.iter().cloned());
        fields.push("pass".into());
        fields.push("status".into());
        fields.join(",")
    }

    /// The row's CSV line, without the line break. The status is the last field, quoted
    /// when it is not `ok`; a failed run leaves its metric fields empty.
    pub fn row_line(&self, row: &Row) -> String {
        let mut fields = vec![row.run.to_string()];
        fields.extend(row.values.iter().cloned());
        if row.metrics.is_empty() {
            fields.extend(std::iter::repeat_n(String::new(), self.metrics.len()));
        } else {
            fields.extend(row.metrics.iter().map(|&m| number(m)));
        }
        fields.push(if row.pass { "1" } else { "0" }.into());
        fields.push(if row.status == "ok" {
            "ok".into()
        } else {
            let flat: String = row
                .status
                .chars()
                .map(|c| if c == '\n' || c == '\r' { ' ' } else { c })
                .collect();
            format!("\"{}\"", flat.replace('"', "\"\""))
        });
        fields.join(",")
    }

    /// Reads a line back (as [`Layout::row_line`] writes it); `None` if it is not one.
    pub fn parse(&self, line: &str) -> Option<Row> {
        let fixed = 1 + self.values.len() + self.metrics.len() + 1;
        let mut fields = line.splitn(fixed + 1, ',');
        let run = fields.next()?.parse().ok()?;
        let values: Vec<String> = (&mut fields)
            .take(self.values.len())
            .map(String::from)
            .collect();
        let metrics: Vec<&str> = (&mut fields).take(self.metrics.len()).collect();
        let pass = match fields.next()? {
            "1" => true,
            "0" => false,
            _ => return None,
        };
        let status = fields.next()?;
        if values.len() != self.values.len() || metrics.len() != self.metrics.len() {
            return None;
        }
        let status = if status == "ok" {
            "ok".to_string()
        } else {
            let inner = status.strip_prefix('"')?.strip_suffix('"')?;
            inner.replace("\"\"", "\"")
        };
        let metrics = if status == "ok" {
            metrics
                .iter()
                .map(|m| m.parse().ok())
                .collect::<Option<Vec<f64>>>()?
        } else {
            if metrics.iter().any(|m| !m.is_empty()) {
                return None;
            }
            Vec::new()
        };
        Some(Row {
            run,
            values,
            metrics,
            pass,
            status,
        })
    }
}

/// An append-only file of lines after a header line, shared by the threads of a study.
pub struct Journal {
    path: PathBuf,
    file: Mutex<File>,
}

impl Journal {
    /// Opens (or creates) the journal at `path` and returns its complete data lines. An
    /// incomplete last line (a killed writer) is cut off; a different header is an error.
    pub fn open(path: &Path, header: &str) -> Result<(Journal, Vec<String>), String> {
        let err = |e: std::io::Error| format!("{}: {e}", path.display());
        let mut file = OpenOptions::new()
            .read(true)
            .append(true)
            .create(true)
            .open(path)
            .map_err(err)?;
        let mut bytes = Vec::new();
        file.read_to_end(&mut bytes).map_err(err)?;
        let complete = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |k| k + 1);
        if complete < bytes.len() {
            file.set_len(complete as u64).map_err(err)?;
            bytes.truncate(complete);
        }
        file.seek(SeekFrom::End(0)).map_err(err)?;
        let text = String::from_utf8(bytes).map_err(|_| {
            format!(
                "{}: is not UTF-8 text: not a journal of fsmc sweep",
                path.display()
            )
        })?;
        let mut lines = text.lines();
        let lines = match lines.next() {
            None => {
                file.write_all(format!("{header}\n").as_bytes())
                    .map_err(err)?;
                Vec::new()
            }
            Some(first) if first == header => lines.map(String::from).collect(),
            Some(first) => {
                return Err(format!(
                    "{}: its header {first:?} is not this study's {header:?}: it belongs to another study; remove it or choose another output directory",
                    path.display()
                ));
            }
        };
        Ok((
            Journal {
                path: path.to_path_buf(),
                file: Mutex::new(file),
            },
            lines,
        ))
    }

    /// Appends one line (with one `write` call, so that a kill leaves whole lines behind).
    pub fn append(&self, line: &str) -> Result<(), String> {
        let mut file = self.file.lock().unwrap_or_else(|e| e.into_inner());
        file.write_all(format!("{line}\n").as_bytes())
            .and_then(|()| file.flush())
            .map_err(|e| format!("{}: cannot append: {e}", self.path.display()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn layout() -> Layout {
        Layout {
            values: vec!["A.p".into(), "A.law".into()],
            metrics: vec!["e".into(), "t".into()],
        }
    }

    #[test]
    fn rows_read_back_as_written() {
        let layout = layout();
        let rows = [
            Row {
                run: 3,
                values: vec![number(0.1 + 0.2), "smc".into()],
                metrics: vec![1e-300, f64::INFINITY],
                pass: false,
                status: "ok".into(),
            },
            Row {
                run: 4,
                values: vec![number(-2.5e20), "fsmc".into()],
                metrics: vec![],
                pass: false,
                status: "fmi2DoStep failed: \"x\", at t=1\nagain".into(),
            },
        ];
        for row in rows {
            let line = layout.row_line(&row);
            assert!(!line.contains('\n'));
            let back = layout.parse(&line).unwrap();
            assert_eq!(back.run, row.run);
            assert_eq!(back.values, row.values);
            assert_eq!(back.metrics.len(), row.metrics.len());
            for (a, b) in back.metrics.iter().zip(&row.metrics) {
                assert_eq!(a.to_bits(), b.to_bits());
            }
            assert_eq!(back.status, row.status.replace('\n', " "));
        }
        assert_eq!(number(0.30000000000000004), "0.30000000000000004");
        assert_eq!(number(1e-300), "1e-300");
        assert!(layout.parse("3,1,2,3").is_none());
    }

    #[test]
    fn an_incomplete_last_line_is_cut_off() {
        let dir = std::env::temp_dir().join(format!("fsmc-journal-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("runs.csv");
        std::fs::write(&path, "h\n1,a\n2,b\n3,").unwrap();
        let (journal, lines) = Journal::open(&path, "h").unwrap();
        assert_eq!(lines, ["1,a", "2,b"]);
        journal.append("3,c").unwrap();
        assert_eq!(
            std::fs::read_to_string(&path).unwrap(),
            "h\n1,a\n2,b\n3,c\n"
        );
        assert!(Journal::open(&path, "other").is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
