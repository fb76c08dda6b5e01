//! What a finished study writes besides its table: `summary.md` (pass fraction, quantiles of
//! the metrics, pass fraction by quarter of each drawn quantity, the worst runs with their
//! start values) and the figures (histograms of the metrics, the envelope of the traced
//! variables, the worst run again at full resolution).

use super::file::{Distribution, Study};
use super::table::{Row, number};
use super::{System, simulate};
use crate::files::write_text;
use crate::master::{LogLevel, LogOutput};
use crate::plot::{HistogramPanel, Panel, histograms, time_panels};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;

pub const HISTOGRAMS: &str = "histograms.svg";
pub const ENVELOPE: &str = "envelope.svg";
pub const WORST: &str = "worst_run.svg";
pub const WORST_CSV: &str = "worst_run.csv";

/// How many worst runs the summary lists.
const WORST_LISTED: usize = 10;

/// The quantile `p` of sorted values (linear interpolation between order statistics).
pub fn quantile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let h = p * (sorted.len() - 1) as f64;
    let (k, frac) = (h.floor() as usize, h - h.floor());
    if k + 1 >= sorted.len() {
        return sorted[sorted.len() - 1];
    }
    let (a, b) = (sorted[k], sorted[k + 1]);
    if frac == 0.0 || a == b {
        a
    } else if !(a.is_finite() && b.is_finite()) {
        // Between a number and an infinity (a settling time that never came): the upper one.
        b
    } else {
        a + frac * (b - a)
    }
}

/// The groups of the summary: the labels of the group quantity in order, or one group.
fn groups(study: &Study) -> Vec<Option<String>> {
    match study.group.map(|q| &study.quantities[q].distribution) {
        Some(Distribution::List(items)) => items.iter().map(|(l, _)| Some(l.clone())).collect(),
        Some(Distribution::Grid(values)) => values.iter().map(|v| Some(number(*v))).collect(),
        _ => vec![None],
    }
}

fn in_group(study: &Study, row: &Row, group: &Option<String>) -> bool {
    match (study.group, group) {
        (Some(q), Some(label)) => row.values[q] == *label,
        _ => true,
    }
}

/// How far a run is from passing: the largest relative excess over a pass limit (errors
/// first); without criteria, 0.
fn badness(study: &Study, row: &Row) -> f64 {
    if row.status != "ok" {
        return f64::INFINITY;
    }
    study
        .criteria
        .iter()
        .map(|c| c.excess(row.metrics[c.metric]))
        .fold(f64::NEG_INFINITY, f64::max)
}

/// Writes the summary and the figures; returns the files written.
pub fn write(
    study: &Study,
    out: &Path,
    rows: &[&Row],
    traces: &BTreeMap<u64, Vec<f32>>,
) -> Result<Vec<PathBuf>, String> {
    let mut written = Vec::new();
    let groups = groups(study);
    let label = |g: &Option<String>| g.clone().unwrap_or_else(|| "all".into());
    let mut s = String::new();
    let _ = writeln!(s, "# Sweep {}\n", study.path.display());
    let _ = writeln!(
        s,
        "{} runs ({} samples × {} grid and list points), seed {}, {} s to {} s in steps of {} s.\n",
        rows.len(),
        study.samples,
        study.grid_points(),
        study.seed,
        study.start,
        study.stop,
        study.step
    );
    if let Some(until) = study.warm_start {
        let _ = writeln!(
            s,
            "Warm start: every run continues from the states at {until} s of one run with the nominal values; its varied values are set at {until} s.\n"
        );
    }
    if study.criteria.is_empty() {
        let _ = writeln!(s, "No pass criteria: every run that completes passes.\n");
    } else {
        let described: Vec<String> = study
            .criteria
            .iter()
            .map(|c| c.describe(&study.metrics))
            .collect();
        let _ = writeln!(
            s,
            "A run passes when it completes and {}.\n",
            described.join(" and ")
        );
    }
    let group_name = study.group.map(|q| study.quantities[q].column.clone());
    let _ = writeln!(
        s,
        "| {} | runs | passed | pass fraction | failed to run |",
        group_name.as_deref().unwrap_or("runs")
    );
    let _ = writeln!(s, "|---|---|---|---|---|");
    for g in &groups {
        let members: Vec<&&Row> = rows.iter().filter(|r| in_group(study, r, g)).collect();
        let passed = members.iter().filter(|r| r.pass).count();
        let errors = members.iter().filter(|r| r.status != "ok").count();
        let _ = writeln!(
            s,
            "| {} | {} | {passed} | {:.4} | {errors} |",
            label(g),
            members.len(),
            passed as f64 / members.len().max(1) as f64
        );
    }
    if let Some(first) = rows.iter().find(|r| r.status != "ok") {
        let _ = writeln!(
            s,
            "\nThe first run that failed to run, run {}: {}",
            first.run, first.status
        );
    }

    let _ = writeln!(s, "\n## Metrics\n");
    let _ = writeln!(
        s,
        "Quantiles over the runs that completed (`inf`: a settling time that never came).\n"
    );
    let _ = writeln!(
        s,
        "| metric | {} | min | 5 % | 50 % | 95 % | max |",
        group_name.as_deref().unwrap_or("runs")
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|");
    let mut metric_values: Vec<Vec<(String, Vec<f64>)>> = Vec::new();
    for (m, metric) in study.metrics.iter().enumerate() {
        let mut per_group = Vec::new();
        for g in &groups {
            let mut values: Vec<f64> = rows
                .iter()
                .filter(|r| r.status == "ok" && in_group(study, r, g))
                .map(|r| r.metrics[m])
                .filter(|v| !v.is_nan())
                .collect();
            values.sort_by(f64::total_cmp);
            let q = |p| short(quantile(&values, p));
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {} |",
                metric.name,
                label(g),
                q(0.0),
                q(0.05),
                q(0.5),
                q(0.95),
                q(1.0)
            );
            per_group.push((label(g), values));
        }
        metric_values.push(per_group);
    }

    let drawn: Vec<usize> = (0..study.quantities.len())
        .filter(|&q| study.quantities[q].distribution.points().is_none())
        .collect();
    if !drawn.is_empty() && !study.criteria.is_empty() {
        let _ = writeln!(s, "\n## Pass fraction by quarter of each drawn quantity\n");
        let _ = writeln!(
            s,
            "The runs split at the quartiles of the drawn value: where the failures are.\n"
        );
        let _ = writeln!(
            s,
            "| quantity | {} | 1st quarter | 2nd | 3rd | 4th |",
            group_name.as_deref().unwrap_or("runs")
        );
        let _ = writeln!(s, "|---|---|---|---|---|---|");
        for &q in &drawn {
            for g in &groups {
                let mut members: Vec<(f64, bool)> = rows
                    .iter()
                    .filter(|r| in_group(study, r, g))
                    .filter_map(|r| r.values[q].parse::<f64>().ok().map(|v| (v, r.pass)))
                    .collect();
                members.sort_by(|a, b| a.0.total_cmp(&b.0));
                let n = members.len();
                let mut cells = Vec::new();
                for k in 0..4 {
                    let part = &members[k * n / 4..(k + 1) * n / 4];
                    if part.is_empty() {
                        cells.push("–".to_string());
                        continue;
                    }
                    let passed = part.iter().filter(|m| m.1).count();
                    cells.push(format!(
                        "{:.2} ({} to {})",
                        passed as f64 / part.len() as f64,
                        short(part[0].0),
                        short(part[part.len() - 1].0)
                    ));
                }
                let _ = writeln!(
                    s,
                    "| {} | {} | {} |",
                    study.quantities[q].column,
                    label(g),
                    cells.join(" | ")
                );
            }
        }
    }

    let mut ranked: Vec<&&Row> = rows.iter().collect();
    ranked.sort_by(|a, b| {
        badness(study, b)
            .total_cmp(&badness(study, a))
            .then(a.run.cmp(&b.run))
    });
    let worst = ranked.first().map(|r| **r);
    if !study.criteria.is_empty() {
        let _ = writeln!(s, "\n## Worst runs\n");
        let _ = writeln!(
            s,
            "Ranked by the largest excess over a pass limit, relative to the limit.\n"
        );
        let mut header = vec!["run".to_string()];
        header.extend(study.quantities.iter().map(|q| q.column.clone()));
        header.extend(study.metrics.iter().map(|m| m.name.clone()));
        header.push("pass".into());
        let _ = writeln!(s, "| {} |", header.join(" | "));
        let _ = writeln!(s, "|{}", "---|".repeat(header.len()));
        for row in ranked.iter().take(WORST_LISTED) {
            let mut cells = vec![row.run.to_string()];
            cells.extend(
                row.values
                    .iter()
                    .map(|v| v.parse::<f64>().map_or(v.clone(), short)),
            );
            if row.status == "ok" {
                cells.extend(row.metrics.iter().map(|&m| short(m)));
            } else {
                cells.extend(std::iter::repeat_n("–".to_string(), study.metrics.len()));
            }
            cells.push(if row.pass {
                "yes".into()
            } else if row.status == "ok" {
                "no".into()
            } else {
                format!("no: {}", row.status)
            });
            let _ = writeln!(s, "| {} |", cells.join(" | "));
        }
    }

    // Figures.
    let hist_path = out.join(HISTOGRAMS);
    let panels: Vec<HistogramPanel> = study
        .metrics
        .iter()
        .zip(&metric_values)
        .enumerate()
        .map(|(m, (metric, per_group))| HistogramPanel {
            title: &metric.name,
            x_label: &metric.name,
            series: per_group
                .iter()
                .map(|(l, v)| (l.clone(), v.as_slice()))
                .collect(),
            marks: study
                .criteria
                .iter()
                .filter(|c| c.metric == m)
                .map(|c| (c.describe(&study.metrics), c.limit))
                .collect(),
        })
        .collect();
    if !panels.is_empty() {
        histograms(
            &hist_path,
            &format!(
                "{}: the metrics of {} runs",
                study.path.display(),
                rows.len()
            ),
            &panels,
            40,
        )?;
        written.push(hist_path);
    }
    if !study.traces.is_empty() {
        let points = study.trace_points;
        let time: Vec<f64> = (0..points)
            .map(|i| {
                study.recorded_from()
                    + (study.stop - study.recorded_from()) * i as f64 / (points - 1) as f64
            })
            .collect();
        let mut envelopes: Vec<(String, Vec<f64>)> = Vec::new();
        for (t, trace) in study.traces.iter().enumerate() {
            for g in &groups {
                let members: Vec<&Vec<f32>> = rows
                    .iter()
                    .filter(|r| in_group(study, r, g))
                    .filter_map(|r| traces.get(&r.run))
                    .filter(|v| v.len() == points * study.traces.len())
                    .collect();
                if members.is_empty() {
                    continue;
                }
                let (mut lo, mut mid, mut hi) =
                    (vec![0.0; points], vec![0.0; points], vec![0.0; points]);
                for i in 0..points {
                    let mut at: Vec<f64> = members
                        .iter()
                        .map(|v| f64::from(v[t * points + i]))
                        .filter(|v| v.is_finite())
                        .collect();
                    at.sort_by(f64::total_cmp);
                    (lo[i], mid[i], hi[i]) =
                        (quantile(&at, 0.0), quantile(&at, 0.5), quantile(&at, 1.0));
                }
                let name = format!("{} {}", trace.label, label(g));
                envelopes.push((format!("{name}: min"), lo));
                envelopes.push((format!("{name}: median"), mid));
                envelopes.push((format!("{name}: max"), hi));
            }
        }
        let per_trace = envelopes.len() / study.traces.len().max(1);
        let panels: Vec<Panel> = study
            .traces
            .iter()
            .enumerate()
            .map(|(t, trace)| {
                Panel::new(
                    &trace.label,
                    envelopes[t * per_trace..(t + 1) * per_trace]
                        .iter()
                        .map(|(n, v)| (n.as_str(), v.as_slice()))
                        .collect(),
                )
            })
            .collect();
        let path = out.join(super::report::ENVELOPE);
        time_panels(
            &path,
            &format!(
                "envelope of {} runs (min, median, max at {points} points)",
                rows.len()
            ),
            &time,
            &panels,
        )?;
        written.push(path);
    }
    if let Some(worst) = worst
        && !study.traces.is_empty()
        && !study.criteria.is_empty()
    {
        let system = System::load(study)?;
        let log = Arc::new(LogOutput::stderr(LogLevel::Warning));
        match simulate(study, &system, worst.run, true, log, None) {
            Ok(run) => {
                let csv = out.join(WORST_CSV);
                run.write_csv(&csv)
                    .map_err(|e| format!("{}: {e}", csv.display()))?;
                let columns: Vec<Vec<f64>> = study
                    .traces
                    .iter()
                    .map(|t| {
                        run.column(&t.column)
                            .unwrap_or_default()
                            .iter()
                            .map(|v| v * t.scale)
                            .collect()
                    })
                    .collect();
                let panels: Vec<Panel> = study
                    .traces
                    .iter()
                    .zip(&columns)
                    .map(|(t, c)| Panel::new(&t.label, vec![(t.label.as_str(), c.as_slice())]))
                    .collect();
                let values: Vec<String> = study
                    .quantities
                    .iter()
                    .zip(&worst.values)
                    .map(|(q, v)| {
                        format!(
                            "{} = {}",
                            short_name(&q.column),
                            v.parse::<f64>().map_or(v.clone(), short)
                        )
                    })
                    .collect();
                // The start values that fit on one line (the summary has them all).
                let mut title = format!("worst run {}:", worst.run);
                for (k, v) in values.iter().enumerate() {
                    if title.len() + v.len() > 110 {
                        title.push_str(&format!(
                            " … ({} more in {})",
                            values.len() - k,
                            super::SUMMARY
                        ));
                        break;
                    }
                    title.push_str(if k == 0 { " " } else { ", " });
                    title.push_str(v);
                }
                let path = out.join(WORST);
                time_panels(&path, &title, run.time(), &panels)?;
                written.push(path);
                written.push(csv);
            }
            Err(e) => {
                let _ = writeln!(
                    s,
                    "\nThe worst run, {}, failed again when re-run for its figure: {e}",
                    worst.run
                );
            }
        }
    }
    let _ = writeln!(
        s,
        "\nFigures: {}.",
        written
            .iter()
            .filter_map(|p| p.file_name())
            .map(|n| n.to_string_lossy().into_owned())
            .collect::<Vec<_>>()
            .join(", ")
    );
    let summary = out.join(super::SUMMARY);
    write_text(&summary, &s).map_err(|e| format!("{}: {e}", summary.display()))?;
    written.push(summary);
    Ok(written)
}

/// A number with 4 significant digits, for reading (the table has them all).
fn short(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    if (1e-3..1e5).contains(&x.abs()) {
        let digits = (3 - x.abs().log10().floor() as i32).max(0) as usize;
        format!("{x:.digits$}")
    } else {
        format!("{x:.3e}")
    }
}

/// `Participant.variable` → `variable`.
fn short_name(column: &str) -> &str {
    column.split_once('.').map_or(column, |(_, v)| v)
}
