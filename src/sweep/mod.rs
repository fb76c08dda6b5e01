//! `fsmc sweep`: a Monte-Carlo or grid study of a co-simulated system, run in parallel on
//! this machine (rayon), resumable and reproducible (docs/sweeps.md).
//!
//! A study is a sweep file ([`Study`]): FMUs and their connections, the time grid, the
//! varied start values, the metrics of each run and the pass criteria. Run `r` depends on
//! the seed and `r` alone ([`sample`]), so the table is the same whatever the number of
//! threads or shards. Rows are appended to `runs.csv` in the output directory as runs finish
//! ([`table::Journal`]); a study started again skips the runs found there. When every run of
//! the study is done, `table.csv` (sorted by run), `summary.md` and the figures are written.

pub mod file;
mod report;
pub mod sample;
pub mod table;

pub use file::Study;

use crate::files::{Role, check_outputs, write_text};
use crate::master::{
    Connection, Fmu, LoadOptions, LogLevel, LogOutput, Options, Participant, Snapshot, Trajectory,
    connect_by_name, parse_connection, run_jacobi, run_jacobi_from, snapshot_jacobi,
};
use crate::metrics;
use file::MetricKind;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use table::{Journal, Layout, Row};

/// How to run a study.
#[derive(Clone, Debug, Default)]
pub struct SweepOptions {
    /// The output directory (created if missing; a study's earlier rows there are kept).
    pub out: PathBuf,
    /// Only these runs (a shard); `None`: all. A shard writes its rows and `table.csv`, not
    /// the summary and figures.
    pub runs: Option<Range<u64>>,
    /// Worker threads; `None`: one per core.
    pub threads: Option<usize>,
    pub progress: bool,
    /// Output directories of shards of the same study whose rows are taken over first.
    pub merge: Vec<PathBuf>,
    /// Set by a signal handler: no new run starts, runs under way stop before their next step.
    pub cancel: Option<Arc<AtomicBool>>,
}

/// What a sweep did.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// Runs of the range, done before or now.
    pub done: u64,
    /// Runs in the range.
    pub total: u64,
    /// Runs computed by this call (the others were in the journal or merged).
    pub executed: u64,
    pub passed: u64,
    /// The files written.
    pub written: Vec<PathBuf>,
}

/// The file names in the output directory.
pub const JOURNAL: &str = "runs.csv";
pub const TRACES: &str = "traces.csv";
pub const TABLE: &str = "table.csv";
pub const SUMMARY: &str = "summary.md";
pub const FINGERPRINT: &str = "study.id";
const LOCK: &str = "lock";

/// FNV-1a, 64 bits: a fingerprint of the study file and the FMUs (not a security measure:
/// it tells a resumed study from a changed one).
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// The text of `study.id`: what the rows of a directory were computed from.
fn fingerprint(study: &Study) -> Result<String, String> {
    let mut text = format!("fsmc sweep\nstudy {:016x}\n", fnv1a(study.text.as_bytes()));
    for p in &study.participants {
        let bytes =
            std::fs::read(&p.fmu).map_err(|e| format!("{}: cannot read: {e}", p.fmu.display()))?;
        text.push_str(&format!("fmu {} {:016x}\n", p.name, fnv1a(&bytes)));
    }
    Ok(text)
}

/// The columns of the study's table.
pub fn layout(study: &Study) -> Layout {
    Layout {
        values: study.quantities.iter().map(|q| q.column.clone()).collect(),
        metrics: study.metrics.iter().map(|m| m.name.clone()).collect(),
    }
}

fn traces_header(study: &Study) -> String {
    let columns: Vec<&str> = study.traces.iter().map(|t| t.column.as_str()).collect();
    format!("run,{} points of {}", study.trace_points, columns.join(";"))
}

/// The loaded FMUs of a study (one set per worker thread: third-party FMUs need not allow
/// several instances per loaded library).
pub struct System {
    source: Source,
    connections: Vec<Connection>,
    /// With a warm start: every participant's state at `warm_start.until` of the run with
    /// the nominal values, which each run continues from.
    snapshot: Option<Arc<Snapshot>>,
}

enum Source {
    Fmus(Vec<Fmu>),
    Ssp(crate::master::System),
}

impl System {
    /// Loads the study's FMUs and, with a warm start, takes its snapshot.
    pub fn load(study: &Study) -> Result<System, String> {
        System::load_cold(study)?.warm(study, None)
    }

    /// [`System::load`] whose warm-start run stops when `cancel` is set (Ctrl-C of a sweep).
    pub fn load_cancellable(
        study: &Study,
        cancel: Option<Arc<AtomicBool>>,
    ) -> Result<System, String> {
        System::load_cold(study)?.warm(study, cancel)
    }

    /// Loads the study's FMUs; runs continue from `snapshot` if given (the warm start's,
    /// taken once by [`System::load`] of another copy: its bytes are the same).
    pub fn load_with(study: &Study, snapshot: Option<Arc<Snapshot>>) -> Result<System, String> {
        let mut system = System::load_cold(study)?;
        system.snapshot = snapshot;
        Ok(system)
    }

    fn load_cold(study: &Study) -> Result<System, String> {
        if let Some(ssp) = &study.ssp {
            let system = crate::master::System::from_ssp(ssp, &LoadOptions::default())
                .map_err(|e| e.to_string())?;
            let connections = system.connections().to_vec();
            return Ok(System {
                source: Source::Ssp(system),
                connections,
                snapshot: None,
            });
        }
        let fmus = study
            .participants
            .iter()
            .map(|p| Fmu::load(&p.fmu).map_err(|e| e.to_string()))
            .collect::<Result<Vec<_>, _>>()?;
        let participants = participants(study, &fmus, &[]);
        let connections = if study.connection_specs.is_empty() {
            connect_by_name(&participants)
        } else {
            study
                .connection_specs
                .iter()
                .map(|c| parse_connection(c, &participants).map_err(|e| format!("{c}: {e}")))
                .collect::<Result<Vec<_>, _>>()?
        };
        Ok(System {
            source: Source::Fmus(fmus),
            connections,
            snapshot: None,
        })
    }

    /// Takes the warm start's snapshot, if the study has one: the run with the nominal
    /// values (the fixed start values of the study, the model descriptions' for the rest)
    /// from the start to `warm_start.until`. Deterministic, so every thread, shard and
    /// worker that takes it gets the same bytes.
    fn warm(mut self, study: &Study, cancel: Option<Arc<AtomicBool>>) -> Result<System, String> {
        let Some(until) = study.warm_start else {
            return Ok(self);
        };
        let participants = participants(study, self.fmus(), &[]);
        let mut options = Options::new(study.start, study.stop, study.step);
        options.log = Arc::new(LogOutput::stderr(LogLevel::Warning));
        options.cancel = cancel;
        // The shared transient's trajectory is not kept: record a single column.
        options.record = study
            .metrics
            .first()
            .map(|m| vec![m.column.clone()])
            .or_else(|| study.traces.first().map(|t| vec![t.column.clone()]));
        let (_, snapshot) = snapshot_jacobi(&participants, &self.connections, options, until)
            .map_err(|e| {
                format!(
                    "{}: warm_start: the run with the nominal values to {until:e} s failed: {}",
                    study.path.display(),
                    e.error
                )
            })?;
        self.snapshot = Some(Arc::new(snapshot));
        Ok(self)
    }

    /// The warm start's snapshot, if the study has one.
    pub fn snapshot(&self) -> Option<&Arc<Snapshot>> {
        self.snapshot.as_ref()
    }

    fn fmus(&self) -> &[Fmu] {
        match &self.source {
            Source::Fmus(fmus) => fmus,
            Source::Ssp(system) => system.fmus(),
        }
    }
}

/// The participants with their fixed start values and then `varied` ones (participant index,
/// name, value), which take the place of a fixed value of the same name.
fn participants<'a>(
    study: &Study,
    fmus: &'a [Fmu],
    varied: &[(usize, &str, f64)],
) -> Vec<Participant<'a>> {
    study
        .participants
        .iter()
        .zip(fmus)
        .enumerate()
        .map(|(i, (spec, fmu))| {
            let mut parameters: Vec<(String, f64)> = spec
                .parameters
                .iter()
                .filter(|(name, _)| !varied.iter().any(|(j, n, _)| *j == i && n == name))
                .cloned()
                .collect();
            parameters.extend(
                varied
                    .iter()
                    .filter(|(j, _, _)| *j == i)
                    .map(|(_, n, v)| (n.to_string(), *v)),
            );
            Participant {
                name: spec.name.clone(),
                fmu,
                parameters,
            }
        })
        .collect()
}

/// Runs one run of the study: the trajectory, or why it failed. `everything`: every output
/// is recorded; otherwise only the variables of the metrics and the traces.
pub fn simulate(
    study: &Study,
    system: &System,
    run: u64,
    everything: bool,
    log: Arc<LogOutput>,
    cancel: Option<Arc<AtomicBool>>,
) -> Result<Trajectory, String> {
    let values: Vec<f64> = (0..study.quantities.len())
        .map(|q| sample::value(study, run, q).0)
        .collect();
    let mut varied: Vec<(usize, &str, f64)> = study
        .quantities
        .iter()
        .zip(&values)
        .map(|(q, &v)| (q.participant, q.variable.as_str(), v))
        .collect();
    varied.extend(
        study
            .schedules
            .iter()
            .map(|s| (s.participant, s.variable.as_str(), s.value(values[s.on]))),
    );
    let mut options = Options::new(study.start, study.stop, study.step);
    options.log = log;
    options.cancel = cancel;
    if !everything {
        let mut columns: Vec<String> = Vec::new();
        let needed = study.metrics.iter().map(|m| &m.column);
        for column in needed.chain(study.traces.iter().map(|t| &t.column)) {
            if !columns.contains(column) {
                columns.push(column.clone());
            }
        }
        // Without metrics or traces, everything (a run records at least one column).
        options.record = (!columns.is_empty()).then_some(columns);
    }
    let result = match &system.snapshot {
        None => run_jacobi(
            &participants(study, system.fmus(), &varied),
            &system.connections,
            options,
        ),
        Some(snapshot) => {
            // The nominal participants of the snapshot; the varied values are set at its time.
            let mut changes: Vec<Vec<(String, f64)>> = vec![Vec::new(); system.fmus().len()];
            for (participant, variable, value) in varied {
                changes[participant].push((variable.to_string(), value));
            }
            run_jacobi_from(
                &participants(study, system.fmus(), &[]),
                &system.connections,
                snapshot,
                &changes,
                options,
            )
        }
    };
    result.map_err(|e| e.error.to_string())
}

/// One metric of a trajectory.
fn metric(study: &Study, m: &file::Metric, run: &Trajectory) -> f64 {
    let _ = study;
    let Some(column) = run.column(&m.column) else {
        return f64::NAN;
    };
    let values: Vec<f64> = column.iter().map(|v| v * m.scale).collect();
    let time = run.time();
    let first = time.partition_point(|&t| t < m.from);
    let end = time.partition_point(|&t| t <= m.to).max(first);
    let window = &values[first..end];
    if window.is_empty() {
        return f64::NAN;
    }
    let or_nan = |v: Option<f64>| v.unwrap_or(f64::NAN);
    match m.kind {
        MetricKind::MaxAbs => metrics::max_abs(window),
        MetricKind::Max => window.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        MetricKind::Min => window.iter().copied().fold(f64::INFINITY, f64::min),
        MetricKind::Mean => window.iter().sum::<f64>() / window.len() as f64,
        MetricKind::Rms => or_nan(metrics::rms(time, &values, m.from, m.to)),
        MetricKind::Final => window[window.len() - 1],
        MetricKind::TotalVariationPerSecond => or_nan(metrics::total_variation_per_second(
            time, &values, m.from, m.to,
        )),
        MetricKind::MaxRate => or_nan(metrics::max_rate(time, &values, m.from, m.to)),
        MetricKind::HighFrequencyRms { cutoff } => or_nan(metrics::high_frequency_rms(
            time, &values, m.from, m.to, cutoff,
        )),
        MetricKind::SettlingTime { threshold } => {
            let abs: Vec<f64> = window.iter().map(|v| v.abs()).collect();
            metrics::settling_time(&time[first..end], &abs, threshold).unwrap_or(f64::INFINITY)
        }
    }
}

/// The row of a finished (or failed) run, and its traces (empty for a failed run).
pub fn evaluate(study: &Study, run: u64, result: &Result<Trajectory, String>) -> (Row, Vec<f32>) {
    let values = (0..study.quantities.len())
        .map(|q| sample::value(study, run, q).1)
        .collect();
    match result {
        Err(message) => (
            Row {
                run,
                values,
                metrics: Vec::new(),
                pass: false,
                status: message.clone(),
            },
            Vec::new(),
        ),
        Ok(trajectory) => {
            let metrics: Vec<f64> = study
                .metrics
                .iter()
                .map(|m| metric(study, m, trajectory))
                .collect();
            let pass = study.criteria.iter().all(|c| c.passes(metrics[c.metric]));
            let n = trajectory.len();
            let mut traces = Vec::with_capacity(study.traces.len() * study.trace_points);
            for t in &study.traces {
                let column = trajectory.column(&t.column).unwrap_or_default();
                for i in 0..study.trace_points {
                    let k = (i as u128 * (n.max(1) - 1) as u128 / (study.trace_points - 1) as u128)
                        as usize;
                    traces.push(column.get(k).map_or(f32::NAN, |v| (v * t.scale) as f32));
                }
            }
            (
                Row {
                    run,
                    values,
                    metrics,
                    pass,
                    status: "ok".into(),
                },
                traces,
            )
        }
    }
}

/// Runs a study (or the shard `options.runs` of it); see the module documentation.
pub fn run_sweep(study: &Study, options: &SweepOptions) -> Result<Outcome, String> {
    let all = study.runs();
    let range = options.runs.clone().unwrap_or(0..all);
    if range.start >= range.end || range.end > all {
        return Err(format!(
            "--runs {}..{}: the study {} has runs 0..{all}; give a non-empty range inside it",
            range.start,
            range.end,
            study.path.display()
        ));
    }
    let shard = range != (0..all);
    let out = &options.out;
    std::fs::create_dir_all(out)
        .map_err(|e| format!("{}: cannot create the output directory: {e}", out.display()))?;
    let names = [
        JOURNAL,
        TRACES,
        TABLE,
        SUMMARY,
        FINGERPRINT,
        LOCK,
        report::HISTOGRAMS,
        report::ENVELOPE,
        report::WORST,
        report::WORST_CSV,
    ];
    let outputs: Vec<PathBuf> = names.iter().map(|n| out.join(n)).collect();
    let mut inputs = vec![Role::new("the sweep file", &study.path)];
    inputs.extend(
        study
            .participants
            .iter()
            .map(|p| Role::new("an FMU of the study", &p.fmu)),
    );
    let output_roles: Vec<Role> = outputs
        .iter()
        .map(|p| Role::new("an output of the study", p))
        .collect();
    check_outputs(&inputs, &output_roles)?;

    // One writer per directory: a second `fsmc sweep` on it would duplicate rows.
    let lock = DirectoryLock::take(&out.join(LOCK))?;

    let id = fingerprint(study)?;
    let id_path = out.join(FINGERPRINT);
    match std::fs::read_to_string(&id_path) {
        Ok(existing) if existing == id => {}
        Ok(_) => {
            return Err(format!(
                "{}: holds runs of another study, or of this one before its sweep file or an FMU changed ({}): remove the directory or choose another --out",
                out.display(),
                id_path.display()
            ));
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            if out.join(JOURNAL).exists() {
                return Err(format!(
                    "{}: has a {JOURNAL} but no {FINGERPRINT}: not written by fsmc sweep; remove it or choose another --out",
                    out.display()
                ));
            }
            write_text(&id_path, &id).map_err(|e| format!("{}: {e}", id_path.display()))?;
        }
        Err(e) => return Err(format!("{}: {e}", id_path.display())),
    }

    let layout = layout(study);
    let (journal, lines) = Journal::open(&out.join(JOURNAL), &layout.header())?;
    let (trace_journal, trace_lines) = Journal::open(&out.join(TRACES), &traces_header(study))?;
    let mut rows: BTreeMap<u64, Row> = BTreeMap::new();
    read_rows(&layout, &out.join(JOURNAL), &lines, all, &mut rows)?;
    let mut traces: BTreeMap<u64, Vec<f32>> = BTreeMap::new();
    read_traces(&trace_lines, &mut traces);

    for dir in &options.merge {
        let theirs = std::fs::read_to_string(dir.join(FINGERPRINT))
            .map_err(|e| format!("{}: {e}", dir.join(FINGERPRINT).display()))?;
        if theirs != id {
            return Err(format!(
                "{}: its rows are of another study (or another version of the FMUs): not merged",
                dir.display()
            ));
        }
        let text = |name: &str| -> Result<Vec<String>, String> {
            let path = dir.join(name);
            let text =
                std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
            // Only complete lines; the header is checked like the journal's own.
            let complete = text.rfind('\n').map_or("", |k| &text[..k + 1]);
            let mut lines = complete.lines();
            let header = lines.next().unwrap_or_default();
            let expected = if name == JOURNAL {
                layout.header()
            } else {
                traces_header(study)
            };
            if header != expected {
                return Err(format!(
                    "{}: its header is not this study's",
                    path.display()
                ));
            }
            Ok(lines.map(String::from).collect())
        };
        let mut their_rows = BTreeMap::new();
        read_rows(
            &layout,
            &dir.join(JOURNAL),
            &text(JOURNAL)?,
            all,
            &mut their_rows,
        )?;
        let mut their_traces = BTreeMap::new();
        read_traces(&text(TRACES)?, &mut their_traces);
        for (run, row) in their_rows {
            if rows.contains_key(&run) {
                continue;
            }
            if let Some(t) = their_traces.remove(&run)
                && !traces.contains_key(&run)
            {
                trace_journal.append(&trace_line(run, &t))?;
                traces.insert(run, t);
            }
            journal.append(&layout.row_line(&row))?;
            rows.insert(run, row);
        }
    }

    let todo: Vec<u64> = range.clone().filter(|r| !rows.contains_key(r)).collect();
    let bar = if options.progress {
        ProgressBar::new(todo.len() as u64)
    } else {
        ProgressBar::hidden()
    };
    bar.set_style(
        ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} runs, {elapsed} (eta {eta})")
            .expect("a valid template")
            .progress_chars("=> "),
    );
    bar.set_message(if rows.is_empty() {
        "sweep".to_string()
    } else {
        format!(
            "sweep ({} runs done before)",
            range.clone().filter(|r| rows.contains_key(r)).count()
        )
    });
    let log = {
        let bar = bar.clone();
        Arc::new(LogOutput::new(
            LogLevel::Warning,
            Box::new(move |line| bar.suspend(|| crate::errln!("{line}"))),
        ))
    };
    let cancel = options.cancel.clone();
    let cancelled = || cancel.as_ref().is_some_and(|c| c.load(Ordering::Relaxed));
    // The warm start's shared run, once for this process (every copy of the system below
    // continues from it), and only if there is a run to do.
    let snapshot = match (study.warm_start, todo.is_empty()) {
        (Some(_), false) => match System::load_cancellable(study, cancel.clone()) {
            Ok(system) => system.snapshot().cloned(),
            Err(_) if cancelled() => {
                return Err(format!(
                    "interrupted while taking the warm start's snapshot: {} of {} runs done (kept in {}); the same command resumes the study",
                    range.clone().filter(|r| rows.contains_key(r)).count(),
                    range.end - range.start,
                    out.join(JOURNAL).display()
                ));
            }
            Err(e) => return Err(e),
        },
        _ => None,
    };
    let execute = || -> Result<Vec<(Row, Vec<f32>)>, String> {
        todo.par_iter()
            .map_init(
                || System::load_with(study, snapshot.clone()),
                |system, &run| -> Result<Option<(Row, Vec<f32>)>, String> {
                    if cancelled() {
                        return Ok(None);
                    }
                    let system = system.as_ref().map_err(|e| e.clone())?;
                    let result = simulate(study, system, run, false, log.clone(), cancel.clone());
                    if cancelled() && result.is_err() {
                        // Stopped by the signal: not a result of the run.
                        return Ok(None);
                    }
                    let (row, trace) = evaluate(study, run, &result);
                    if !trace.is_empty() {
                        trace_journal.append(&trace_line(run, &trace))?;
                    }
                    journal.append(&layout.row_line(&row))?;
                    bar.inc(1);
                    Ok(Some((row, trace)))
                },
            )
            .filter_map(|r| r.transpose())
            .collect()
    };
    let finished = match options.threads {
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map_err(|e| format!("cannot start {n} threads: {e}"))?
            .install(execute),
        None => execute(),
    };
    bar.finish_and_clear();
    let finished = finished?;
    let executed = finished.len() as u64;
    for (row, trace) in finished {
        if !trace.is_empty() {
            traces.insert(row.run, trace);
        }
        rows.insert(row.run, row);
    }
    let done = range.clone().filter(|r| rows.contains_key(r)).count() as u64;
    let total = range.end - range.start;
    if done < total {
        return Err(format!(
            "interrupted: {done} of {total} runs done (kept in {}); the same command resumes the study",
            out.join(JOURNAL).display()
        ));
    }
    let in_range: Vec<&Row> = rows.range(range.clone()).map(|(_, r)| r).collect();
    let mut table = layout.header();
    table.push('\n');
    for row in &in_range {
        table.push_str(&layout.row_line(row));
        table.push('\n');
    }
    let table_path = out.join(TABLE);
    write_text(&table_path, &table).map_err(|e| format!("{}: {e}", table_path.display()))?;
    let mut written = vec![out.join(JOURNAL), table_path];
    let passed = in_range.iter().filter(|r| r.pass).count() as u64;
    if !shard {
        written.extend(report::write(study, out, &in_range, &traces)?);
    }
    drop(lock);
    Ok(Outcome {
        done,
        total,
        executed,
        passed,
        written,
    })
}

/// The `lock` file of an output directory: it holds the process id of the `fsmc sweep`
/// writing there and is removed when that one ends. A lock left by a process that is gone
/// (killed) is taken over; where `/proc` does not exist, every lock is taken to be left over.
struct DirectoryLock {
    path: PathBuf,
}

impl DirectoryLock {
    fn take(path: &Path) -> Result<DirectoryLock, String> {
        let me = std::process::id().to_string();
        for _ in 0..3 {
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(path)
            {
                Ok(mut file) => {
                    use std::io::Write as _;
                    file.write_all(me.as_bytes())
                        .map_err(|e| format!("{}: {e}", path.display()))?;
                    return Ok(DirectoryLock {
                        path: path.to_path_buf(),
                    });
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    let holder = std::fs::read_to_string(path).unwrap_or_default();
                    let alive = holder.trim().parse::<u32>().is_ok_and(|pid| {
                        std::fs::read(format!("/proc/{pid}/cmdline"))
                            .is_ok_and(|cmdline| String::from_utf8_lossy(&cmdline).contains("fsmc"))
                    });
                    if alive {
                        return Err(format!(
                            "{}: another fsmc sweep (process {}) is writing to this directory",
                            path.parent().unwrap_or(path).display(),
                            holder.trim()
                        ));
                    }
                    // Left by a process that is gone.
                    let _ = std::fs::remove_file(path);
                }
                Err(e) => return Err(format!("{}: {e}", path.display())),
            }
        }
        Err(format!("{}: cannot take the lock", path.display()))
    }
}

impl Drop for DirectoryLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

fn trace_line(run: u64, trace: &[f32]) -> String {
    let mut line = run.to_string();
    for v in trace {
        line.push(',');
        line.push_str(&format!("{v}"));
    }
    line
}

fn read_rows(
    layout: &Layout,
    path: &Path,
    lines: &[String],
    all: u64,
    rows: &mut BTreeMap<u64, Row>,
) -> Result<(), String> {
    for (k, line) in lines.iter().enumerate() {
        let row = layout.parse(line).filter(|r| r.run < all).ok_or_else(|| {
            format!(
                "{}: line {}: not a row of this study ({line:.80})",
                path.display(),
                k + 2
            )
        })?;
        rows.entry(row.run).or_insert(row);
    }
    Ok(())
}

fn read_traces(lines: &[String], traces: &mut BTreeMap<u64, Vec<f32>>) {
    for line in lines {
        let mut fields = line.split(',');
        let Some(Ok(run)) = fields.next().map(str::parse::<u64>) else {
            continue;
        };
        let values: Option<Vec<f32>> = fields.map(|f| f.parse().ok()).collect();
        if let Some(values) = values {
            traces.entry(run).or_insert(values);
        }
    }
}
