//! The verification run: the exported controller FMU against the plant FMU it was designed
//! from (the nonlinear FMU, not the linearisation), both loaded by the project's master,
//! stepped together at the controller's sample period: read the plant's states, set them as
//! the controller's inputs, read `u`, set the plant's input (and the disturbance input), then
//! `fmi2DoStep` both (the call order of `fsmc cosim`). From the operating point plus the
//! requested step, calm, and with the bounding disturbance `d = D sin((R/D) t)` where the
//! plant has a disturbance input.

use super::plant_fmu::{Parameter, PlantFmu};
use crate::metrics;
use crate::plot::{Panel, time_panels};
use fsmc_control::numbers::readable;
use fsmc_master::{Causality, Fmu, LogLevel, LogOutput, Trajectory, VariableKind};
use std::path::Path;
use std::sync::Arc;

/// What the verification checks, and from where.
#[derive(Clone, Debug)]
pub struct Check {
    /// The plant's state names (for messages).
    pub states: Vec<String>,
    pub sample_period: f64,
    pub duration: f64,
    pub settle_by: f64,
    /// Per state: the band `|x_i − x_ref,i| ≤ band` of settling, `None`: not judged.
    pub bands: Vec<Option<f64>>,
    /// The controller's set point (the operating point).
    pub x_ref: Vec<f64>,
    /// The step: start values of the plant changed for the run.
    pub step_parameters: Vec<Parameter>,
    /// `(D, R)` on the plant's disturbance input, for the disturbed run.
    pub disturbance: Option<(f64, f64)>,
    pub u_limits: (Option<f64>, Option<f64>),
    /// `TV(u)/s` above this is a limit cycle, not sliding.
    pub max_tv: f64,
}

/// One closed-loop run.
pub struct Run {
    pub name: &'static str,
    pub trajectory: Trajectory,
    pub time: Vec<f64>,
    pub x: Vec<Vec<f64>>,
    pub u: Vec<f64>,
    pub sigma: Vec<f64>,
    pub d_hat: Vec<f64>,
    pub d: Vec<f64>,
}

/// The metrics of one run and what failed.
#[derive(Clone, Debug)]
pub struct Metrics {
    pub name: &'static str,
    pub reaching: Option<f64>,
    pub settling: Option<f64>,
    pub max_abs_u: f64,
    pub tv_per_second: Option<f64>,
    pub at_limit_end: f64,
    pub failures: Vec<String>,
}

fn vr(fmu: &Fmu, name: &str, causality: Causality) -> Result<u32, String> {
    match fmu.description().variable(name) {
        Some(v) if v.kind == VariableKind::Real && v.causality == causality => {
            Ok(v.value_reference)
        }
        _ => Err(format!(
            "{}: the controller FMU has no Real {causality} '{name}'",
            fmu.path().display()
        )),
    }
}

/// Runs the loop once; `disturbed` applies `D sin((R/D) t)` on the disturbance input.
pub fn run(
    controller: &Fmu,
    plant: &PlantFmu,
    check: &Check,
    disturbed: bool,
) -> Result<Run, String> {
    let n = plant.states.len();
    let x_in: Vec<u32> = (1..=n)
        .map(|i| vr(controller, &format!("x[{i}]"), Causality::Input))
        .collect::<Result<_, _>>()?;
    let x_ref_in: Vec<u32> = (1..=n)
        .map(|i| vr(controller, &format!("x_ref[{i}]"), Causality::Input))
        .collect::<Result<_, _>>()?;
    let outs = [
        vr(controller, "u", Causality::Output)?,
        vr(controller, "sigma_hat", Causality::Output)?,
        vr(controller, "d_hat", Causality::Output)?,
    ];
    let ts = check.sample_period;
    let steps = (check.duration / ts).round() as usize;
    let mut p = plant.start("plant", &check.step_parameters, plant.u_op)?;
    let log = Arc::new(LogOutput::stderr(LogLevel::Warning));
    let mut c = controller
        .instantiate("controller", log)
        .map_err(|e| e.to_string())?;
    let err = |e: fsmc_master::MasterError| e.to_string();
    c.setup_experiment(0.0, None).map_err(err)?;
    c.enter_initialization_mode().map_err(err)?;
    c.set_real(&x_ref_in, &check.x_ref).map_err(err)?;
    let x0 = plant.read_states(&mut p)?;
    c.set_real(&x_in, x0.as_slice()).map_err(err)?;
    c.exit_initialization_mode().map_err(err)?;

    let mut names: Vec<String> = plant.states.iter().map(|s| format!("plant.{s}")).collect();
    names.extend(["controller.u", "controller.sigma_hat", "controller.d_hat"].map(String::from));
    if let Some((d, _)) = &plant.disturbance {
        names.push(format!("plant.{d}"));
    }
    let mut trajectory = Trajectory::new(names);
    let mut run = Run {
        name: if disturbed { "disturbed" } else { "calm" },
        trajectory: Trajectory::default(),
        time: Vec::with_capacity(steps + 1),
        x: vec![Vec::with_capacity(steps + 1); n],
        u: Vec::with_capacity(steps + 1),
        sigma: Vec::new(),
        d_hat: Vec::new(),
        d: Vec::new(),
    };
    let (bound, rate) = check.disturbance.unwrap_or((0.0, 0.0));
    let mut row = Vec::new();
    for k in 0..=steps {
        let t = k as f64 * ts;
        let x = plant.read_states(&mut p)?;
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            return Err(format!(
                "{}: {} = {} at t = {} s in the {} verification run",
                plant.shown(),
                plant.states[i],
                x[i],
                readable(t),
                run.name
            ));
        }
        c.set_real(&x_in, x.as_slice()).map_err(err)?;
        let mut y = [0.0; 3];
        c.get_real(&outs, &mut y).map_err(err)?;
        if !y[0].is_finite() {
            return Err(format!(
                "the controller's u = {} at t = {} s in the {} verification run",
                y[0],
                readable(t),
                run.name
            ));
        }
        p.set_real(&[plant.input_vr], &[y[0]]).map_err(err)?;
        let d = if disturbed && bound > 0.0 {
            bound * (rate / bound * t).sin()
        } else {
            0.0
        };
        row.clear();
        row.extend(x.iter());
        row.extend(y);
        if let Some((_, vr)) = &plant.disturbance {
            p.set_real(&[*vr], &[d]).map_err(err)?;
            row.push(d);
        }
        trajectory.push_row(t, &row);
        run.time.push(t);
        for (i, v) in x.iter().enumerate() {
            run.x[i].push(*v);
        }
        run.u.push(y[0]);
        run.sigma.push(y[1]);
        run.d_hat.push(y[2]);
        run.d.push(d);
        if k == steps {
            break;
        }
        c.do_step(t, ts).map_err(err)?;
        p.do_step(t, ts).map_err(err)?;
    }
    run.trajectory = trajectory;
    Ok(run)
}

/// The metrics of a run against the check; every criterion that fails is named.
pub fn judge(run: &Run, check: &Check) -> Metrics {
    let time = &run.time;
    let end = *time.last().unwrap_or(&0.0);
    // sigma_hat is 0 before the first sample: reaching is judged from the second row on.
    let reaching = if time.len() > 1 {
        metrics::reaching_time(&time[1..], &run.sigma[1..])
    } else {
        None
    };
    let ratio: Vec<f64> = (0..time.len())
        .map(|k| {
            check
                .bands
                .iter()
                .enumerate()
                .filter_map(|(i, band)| {
                    band.map(|b| (run.x[i][k] - check.x_ref[i]).abs() / b.max(f64::MIN_POSITIVE))
                })
                .fold(0.0, f64::max)
        })
        .collect();
    let settling = metrics::settling_time(time, &ratio, 1.0);
    let max_abs_u = metrics::max_abs(&run.u);
    let tv_per_second = metrics::total_variation_per_second(time, &run.u, 0.6 * end, end);
    let last: Vec<f64> = time
        .iter()
        .zip(&run.u)
        .filter(|(t, _)| **t >= 0.9 * end)
        .map(|(_, u)| *u)
        .collect();
    let at_limit = |u: f64| {
        let tol = 1e-9 * u.abs().max(1.0);
        check.u_limits.0.is_some_and(|lo| u <= lo + tol)
            || check.u_limits.1.is_some_and(|hi| u >= hi - tol)
    };
    let at_limit_end = if last.is_empty() {
        0.0
    } else {
        last.iter().filter(|u| at_limit(**u)).count() as f64 / last.len() as f64
    };
    let mut failures = Vec::new();
    let by = check.settle_by;
    match reaching {
        Some(t) if t <= by => {}
        Some(t) => failures.push(format!(
            "{} run: reaching at {} s, after the settle-by time {} s",
            run.name,
            readable(t),
            readable(by)
        )),
        None => failures.push(format!(
            "{} run: sigma_hat never reached 0 within {} s",
            run.name,
            readable(end)
        )),
    }
    let band_text = || {
        check
            .bands
            .iter()
            .enumerate()
            .filter_map(|(i, b)| {
                b.map(|b| {
                    format!(
                        "|{} - {}| <= {}",
                        check.states[i],
                        readable(check.x_ref[i]),
                        readable(b)
                    )
                })
            })
            .collect::<Vec<_>>()
            .join(", ")
    };
    match settling {
        Some(t) if t <= by => {}
        Some(t) => failures.push(format!(
            "{} run: settled ({}) only at {} s, after the settle-by time {} s",
            run.name,
            band_text(),
            readable(t),
            readable(by)
        )),
        None => failures.push(format!(
            "{} run: not settled ({}) at the end of the run, {} s",
            run.name,
            band_text(),
            readable(end)
        )),
    }
    if let Some(tv) = tv_per_second {
        if tv > check.max_tv {
            failures.push(format!(
                "{} run: TV(u)/s = {} over the last 40 % of the run exceeds {} (2 x (delta/|CB| + k R)): a limit cycle, not sliding",
                run.name,
                readable(tv),
                readable(check.max_tv)
            ));
        }
    }
    if at_limit_end > 0.0 {
        failures.push(format!(
            "{} run: u is at an actuator limit in {} % of the samples of the last 10 % of the run",
            run.name,
            readable(100.0 * at_limit_end)
        ));
    }
    Metrics {
        name: run.name,
        reaching,
        settling,
        max_abs_u,
        tv_per_second,
        at_limit_end,
        failures,
    }
}

/// The figure of a run: each state with its set point and band, u, and d with d_hat.
pub fn figure(
    path: &Path,
    title: &str,
    run: &Run,
    check: &Check,
    states: &[String],
) -> Result<(), String> {
    let len = run.time.len();
    let mut owned: Vec<(String, Vec<f64>)> = Vec::new();
    for (i, name) in states.iter().enumerate() {
        if let Some(b) = check.bands[i] {
            owned.push((format!("{name} band +"), vec![check.x_ref[i] + b; len]));
            owned.push((format!("{name} band -"), vec![check.x_ref[i] - b; len]));
        }
    }
    let mut panels = Vec::new();
    let titles: Vec<String> = states
        .iter()
        .map(|s| format!("{s} (settle by {} s)", readable(check.settle_by)))
        .collect();
    for (i, name) in states.iter().enumerate() {
        let mut series: Vec<(&str, &[f64])> = vec![(name.as_str(), run.x[i].as_slice())];
        for (label, values) in &owned {
            if label.starts_with(&format!("{name} band")) {
                series.push((label.as_str(), values.as_slice()));
            }
        }
        panels.push(Panel::new(titles[i].as_str(), series));
    }
    panels.push(Panel::new(
        "u (controller output)",
        vec![("u", run.u.as_slice())],
    ));
    panels.push(Panel::new(
        "disturbance d and estimate d_hat (controller units)",
        vec![("d", run.d.as_slice()), ("d_hat", run.d_hat.as_slice())],
    ));
    time_panels(path, title, &run.time, &panels)
}

/// A shell word: single-quoted when it holds anything but `[A-Za-z0-9_./=:+-]`.
fn shell_word(word: &str) -> String {
    let plain = word
        .chars()
        .all(|c| c.is_ascii_alphanumeric() || "_./=:+-".contains(c));
    if plain && !word.is_empty() {
        word.to_string()
    } else {
        format!("'{}'", word.replace('\'', r"'\''"))
    }
}

/// The `fsmc cosim` command that repeats the calm run in the project's co-simulation loop
/// (`run_jacobi`), writing `csv`.
pub fn cosim_command(controller: &Fmu, plant: &PlantFmu, check: &Check, csv: &Path) -> String {
    let c = &controller.description().model_identifier;
    let p = &plant.fmu.description().model_identifier;
    let mut words: Vec<String> = vec![
        "fsmc".into(),
        "cosim".into(),
        controller.path().display().to_string(),
        plant.path.display().to_string(),
        "--start".into(),
        "0".into(),
        "--stop".into(),
        format!(
            "{:?}",
            (check.duration / check.sample_period).round() * check.sample_period
        ),
        "--step".into(),
        format!("{:?}", check.sample_period),
    ];
    for (i, s) in plant.states.iter().enumerate() {
        words.push("--connect".into());
        words.push(format!("{p}.{s}={c}.x[{}]", i + 1));
    }
    words.push("--connect".into());
    words.push(format!("{c}.u={p}.{}", plant.input));
    for (i, v) in check.x_ref.iter().enumerate() {
        words.push("--param".into());
        words.push(format!("{c}.x_ref[{}]={v:?}", i + 1));
    }
    for q in plant.parameters.iter().chain(&check.step_parameters) {
        words.push("--param".into());
        words.push(format!("{p}.{}={:?}", q.name, q.value));
    }
    words.push("-o".into());
    words.push(csv.display().to_string());
    words
        .iter()
        .map(|w| shell_word(w))
        .collect::<Vec<_>>()
        .join(" ")
}
