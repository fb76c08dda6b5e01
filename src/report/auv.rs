//! The AUV section of the report: the heading autopilot FSMC_Heading.fmu on the REMUS 100
//! steering plant RemusSteering.fmu (docs/auv.md), FSMC against the classic SMC, chattering on
//! the rudder, under the disturbances of [`AUV_DISTURBANCES`]. Writes a markdown table of the
//! metrics and SVG figures.

use super::paper::time_or_dash;
use crate::control::Law;
use crate::master::{Fmu, Options, Participant, parse_connection, run_jacobi};
use crate::metrics;
use crate::plot::{Panel, time_panels};
use rayon::prelude::*;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

const DEG: f64 = std::f64::consts::PI / 180.0;

/// The AUV runs of the report: the heading autopilot against the steering plant.
#[derive(Clone, Debug)]
pub struct AuvRequest {
    /// `FSMC_Heading.fmu` (or an FMU with the same variables).
    pub controller: PathBuf,
    /// `RemusSteering.fmu`.
    pub plant: PathBuf,
    pub step: f64,
    pub stop: f64,
    /// Initial heading error (rad): the plant starts at `psi0`, the set point `x_ref[3]` is 0.
    pub psi0: f64,
    /// Classic SMC (`law = smc`) gains on this plant, see [`AUV_SMC_K`], [`AUV_SMC_DELTA_C`].
    pub smc_k: f64,
    pub smc_delta_c: f64,
    /// The chattering window (s).
    pub window: (f64, f64),
    /// The high-frequency cutoff (Hz).
    pub hf_cutoff: f64,
}

/// The classic SMC's linear gain on the AUV: `ṡ = −k s` with `k = 1` is the FSMC's own `λ = 1`
/// (z decays in 1 s), so both laws reach the surface on the same time scale.
pub const AUV_SMC_K: f64 = 1.0;
/// The classic SMC's switching gain on the AUV. It must exceed the disturbances' share of ṡ,
/// `|C M⁻¹ (Y_ext, N_ext)| = 0.139 ± 0.067 rad/s²` (docs/auv.md): with δc ≤ 0.1 the heading
/// is lost by 4–13° under them; with δc ≥ 0.3 the 40°/s servo cannot follow the jumps of
/// `2δc/CB` and the loop ends in a relay limit cycle of ±0.55–0.8° heading. δc = 0.2 is the one
/// value of the sweep in `tests/auv_report.rs` that converges (< 0.5°) in both cases.
pub const AUV_SMC_DELTA_C: f64 = 0.2;

impl AuvRequest {
    /// 20° heading error, h = 10 ms, 60 s, window 20–60 s, cutoff 20 Hz (Nyquist 50 Hz).
    pub fn new(controller: PathBuf, plant: PathBuf) -> AuvRequest {
        AuvRequest {
            controller,
            plant,
            step: 0.01,
            stop: 60.0,
            psi0: 20.0 * DEG,
            smc_k: AUV_SMC_K,
            smc_delta_c: AUV_SMC_DELTA_C,
            window: (20.0, 60.0),
            hf_cutoff: 20.0,
        }
    }
}

/// The disturbances of docs/auv.md: sway force 5 N + 2 N sin 0.5t, yaw moment
/// 1 N·m + 0.5 N·m sin t (plant parameters).
pub const AUV_DISTURBANCES: [(&str, f64); 6] = [
    ("sway_force", 5.0),
    ("sway_force_amplitude", 2.0),
    ("sway_force_frequency", 0.5),
    ("yaw_moment", 1.0),
    ("yaw_moment_amplitude", 0.5),
    ("yaw_moment_frequency", 1.0),
];

/// One AUV run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AuvCase {
    pub law: Law,
    pub disturbed: bool,
    /// The plant's `rate_limit` (rad/s) if not its default 40°/s: [`IDEAL_SERVO`] lifts it.
    pub rate_limit: Option<f64>,
}

/// A rudder rate limit that never acts (1000 rad/s: one 10 ms step could cross the ±30° range
/// 19 times): the servo then follows the command within a step.
pub const IDEAL_SERVO: f64 = 1e3;

impl AuvCase {
    /// The servo column of the tables.
    pub fn servo(&self) -> String {
        match self.rate_limit {
            None => "40°/s".into(),
            Some(r) if r >= IDEAL_SERVO => "no rate limit".into(),
            Some(r) => format!("{:.0}°/s", r / DEG),
        }
    }

    pub fn label(&self) -> &'static str {
        if self.disturbed {
            "sway 5 + 2 sin 0.5t N, yaw 1 + 0.5 sin t N·m"
        } else {
            "none"
        }
    }
}

/// The connections of docs/auv.md: `u → rudder`, `x[i] → x[i]`.
pub const AUV_CONNECTIONS: [&str; 4] = [
    "FSMC_Heading.u=RemusSteering.rudder",
    "RemusSteering.x[1]=FSMC_Heading.x[1]",
    "RemusSteering.x[2]=FSMC_Heading.x[2]",
    "RemusSteering.x[3]=FSMC_Heading.x[3]",
];

/// The signals of one AUV run (SI units: rad, rad/s).
#[derive(Clone, Debug, Default)]
pub struct AuvSignals {
    pub time: Vec<f64>,
    /// Heading ψ (the set point is 0, so this is the heading error).
    pub heading: Vec<f64>,
    pub yaw_rate: Vec<f64>,
    /// The commanded rudder `FSMC_Heading.u`.
    pub rudder_command: Vec<f64>,
    /// The applied rudder `RemusSteering.rudder_applied` (saturated and rate limited).
    pub rudder: Vec<f64>,
    /// Backward differences of the applied rudder over Ts (0 at the first sample).
    pub rudder_rate: Vec<f64>,
    /// The controller's `omega` (FSMC: u̇; static laws: backward difference of u).
    pub command_rate: Vec<f64>,
}

/// The numbers of one AUV run; angles in degrees, rates in degrees per second.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AuvMetrics {
    /// |heading error| < 0.5° from then on.
    pub settle_05deg: Option<f64>,
    /// max |heading error| on the window.
    pub heading_residual: f64,
    /// max |applied rudder| and max |commanded rudder| over the whole run.
    pub max_rudder: f64,
    pub max_command: f64,
    /// On the window: TV/s of the applied and of the commanded rudder.
    pub tv_rudder: f64,
    pub tv_command: f64,
    /// On the window: RMS above the cutoff.
    pub hf_rudder: f64,
    pub hf_command: f64,
    /// On the window: max |Δ|/Ts.
    pub max_rate_rudder: f64,
    pub max_rate_command: f64,
    /// On the window: the fraction of steps in which the applied rudder moved at the rate limit.
    pub rate_limited: f64,
}

/// A case, its signals and metrics.
#[derive(Clone, Debug)]
pub struct AuvResult {
    pub case: AuvCase,
    pub signals: AuvSignals,
    pub metrics: AuvMetrics,
}

/// The plant's rudder rate limit (rad/s): the start value of its `rate_limit` parameter.
fn plant_rate_limit(plant: &Fmu) -> Option<f64> {
    plant
        .description()
        .variable("rate_limit")?
        .start
        .as_ref()?
        .parse()
        .ok()
}

/// Runs one AUV case through the master and returns its signals and the plant's rate limit.
pub fn run_auv_case(
    request: &AuvRequest,
    case: &AuvCase,
) -> Result<(AuvSignals, Option<f64>), String> {
    let controller = Fmu::load(&request.controller).map_err(|e| e.to_string())?;
    let plant = Fmu::load(&request.plant).map_err(|e| e.to_string())?;
    let mut controller_parameters = vec![
        ("law".to_string(), case.law.value() as f64),
        ("x_ref[3]".to_string(), 0.0),
    ];
    // The run's step is the autopilot's sample period, as in the law comparison.
    if controller.description().variable("sample_period").is_some() {
        controller_parameters.push(("sample_period".to_string(), request.step));
    }
    if case.law != Law::Fsmc {
        controller_parameters.extend([
            ("k".to_string(), request.smc_k),
            ("delta_c".to_string(), request.smc_delta_c),
        ]);
    }
    let mut plant_parameters = vec![("psi0".to_string(), request.psi0)];
    if case.disturbed {
        plant_parameters.extend(AUV_DISTURBANCES.iter().map(|(n, v)| (n.to_string(), *v)));
    }
    if let Some(r) = case.rate_limit {
        plant_parameters.push(("rate_limit".to_string(), r));
    }
    let participants = [
        Participant {
            name: "FSMC_Heading".into(),
            fmu: &controller,
            parameters: controller_parameters,
        },
        Participant {
            name: "RemusSteering".into(),
            fmu: &plant,
            parameters: plant_parameters,
        },
    ];
    let connections = AUV_CONNECTIONS
        .iter()
        .map(|spec| parse_connection(spec, &participants).map_err(|e| e.to_string()))
        .collect::<Result<Vec<_>, _>>()?;
    let run = run_jacobi(
        &participants,
        &connections,
        Options::new(0.0, request.stop, request.step),
    )
    .map_err(|e| e.to_string())?;
    let column = |name: &str| {
        run.column(name)
            .ok_or_else(|| format!("the AUV run has no column {name}"))
    };
    let rudder = column("RemusSteering.rudder_applied")?;
    let mut rudder_rate = vec![0.0; rudder.len()];
    let time = run.time();
    for k in 1..rudder.len() {
        rudder_rate[k] = (rudder[k] - rudder[k - 1]) / (time[k] - time[k - 1]);
    }
    let signals = AuvSignals {
        time: time.to_vec(),
        heading: column("RemusSteering.x[3]")?,
        yaw_rate: column("RemusSteering.x[2]")?,
        rudder_command: column("FSMC_Heading.u")?,
        rudder,
        rudder_rate,
        command_rate: column("FSMC_Heading.omega")?,
    };
    Ok((
        signals,
        case.rate_limit.or_else(|| plant_rate_limit(&plant)),
    ))
}

/// The metrics of one AUV run (see [`AuvMetrics`]).
pub fn auv_metrics(
    s: &AuvSignals,
    window: (f64, f64),
    cutoff: f64,
    rate_limit: Option<f64>,
) -> AuvMetrics {
    let (from, to) = window;
    let error_deg: Vec<f64> = s.heading.iter().map(|p| (p / DEG).abs()).collect();
    let w0 = s.time.partition_point(|&t| t < from);
    let w1 = s.time.partition_point(|&t| t <= to).max(w0);
    let rate_limited = match rate_limit {
        Some(limit) if w1 > w0 + 1 => {
            let hits = (w0 + 1..w1)
                .filter(|&k| s.rudder_rate[k].abs() >= limit * (1.0 - 1e-6))
                .count();
            hits as f64 / (w1 - w0 - 1) as f64
        }
        _ => 0.0,
    };
    let deg = |v: Option<f64>| v.map_or(f64::NAN, |v| v / DEG);
    AuvMetrics {
        settle_05deg: metrics::settling_time(&s.time, &error_deg, 0.5),
        heading_residual: metrics::max_abs(&error_deg[w0..w1]),
        max_rudder: metrics::max_abs(&s.rudder) / DEG,
        max_command: metrics::max_abs(&s.rudder_command) / DEG,
        tv_rudder: deg(metrics::total_variation_per_second(
            &s.time, &s.rudder, from, to,
        )),
        tv_command: deg(metrics::total_variation_per_second(
            &s.time,
            &s.rudder_command,
            from,
            to,
        )),
        hf_rudder: deg(metrics::high_frequency_rms(
            &s.time, &s.rudder, from, to, cutoff,
        )),
        hf_command: deg(metrics::high_frequency_rms(
            &s.time,
            &s.rudder_command,
            from,
            to,
            cutoff,
        )),
        max_rate_rudder: deg(metrics::max_rate(&s.time, &s.rudder, from, to)),
        max_rate_command: deg(metrics::max_rate(&s.time, &s.rudder_command, from, to)),
        rate_limited,
    }
}

/// The AUV cases, without and with the disturbances: fsmc and smc with the plant's 40°/s
/// servo, and smc with the rate limit lifted (what the SMC commands when nothing slows it).
pub fn auv_cases() -> Vec<AuvCase> {
    let mut cases = Vec::new();
    for disturbed in [false, true] {
        for (law, rate_limit) in [
            (Law::Fsmc, None),
            (Law::Smc, None),
            (Law::Smc, Some(IDEAL_SERVO)),
        ] {
            cases.push(AuvCase {
                law,
                disturbed,
                rate_limit,
            });
        }
    }
    cases
}

/// Runs the AUV cases in parallel; results in input order.
pub fn run_auv(request: &AuvRequest, cases: &[AuvCase]) -> Result<Vec<AuvResult>, String> {
    cases
        .par_iter()
        .map(|case| {
            let (signals, rate_limit) = run_auv_case(request, case).map_err(|e| {
                format!("AUV, law {}, disturbances {}: {e}", case.law, case.label())
            })?;
            let metrics = auv_metrics(&signals, request.window, request.hf_cutoff, rate_limit);
            Ok(AuvResult {
                case: *case,
                signals,
                metrics,
            })
        })
        .collect()
}

/// The AUV metrics table (markdown).
pub fn auv_table(results: &[AuvResult], request: &AuvRequest) -> String {
    let (from, to) = request.window;
    let mut s = format!(
        "| disturbances | law | servo | \\|ψ error\\| < 0.5° from [s] | max \\|ψ error\\| {from}–{to} s [°] | max \\|rudder\\| [°] | max \\|u\\| [°] | TV(rudder)/s [°/s] | TV(u)/s [°/s] | HF RMS(rudder) > {c} Hz [°] | HF RMS(u) > {c} Hz [°] | max \\|Δrudder\\|/Ts [°/s] | max \\|Δu\\|/Ts [°/s] | rate-limited steps |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
        c = request.hf_cutoff
    );
    for r in results {
        let m = &r.metrics;
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {:.3} | {:.2} | {:.2} | {:.3} | {:.3} | {:.2e} | {:.2e} | {:.2} | {:.2} | {:.1} % |",
            r.case.label(),
            r.case.law,
            r.case.servo(),
            time_or_dash(m.settle_05deg),
            m.heading_residual,
            m.max_rudder,
            m.max_command,
            m.tv_rudder,
            m.tv_command,
            m.hf_rudder,
            m.hf_command,
            m.max_rate_rudder,
            m.max_rate_command,
            100.0 * m.rate_limited,
        );
    }
    s
}

/// The AUV section of report.md.
pub(super) fn auv_markdown(
    results: &[AuvResult],
    request: &AuvRequest,
    figures: &[PathBuf],
) -> String {
    let mut s = String::new();
    let (from, to) = request.window;
    let nyquist = 0.5 / request.step;
    let _ = writeln!(
        s,
        "## AUV: heading autopilot on the REMUS 100 steering plant\n\n\
         `{}` (`FSMC_Heading.u` → `RemusSteering.rudder`, `RemusSteering.x[i]` → `FSMC_Heading.x[i]`) \
         on `{}` (docs/auv.md), from a {:.0}° heading error (ψ₀ = {:.0}°, set point 0), \
         h = {} s, 0 to {} s, law `fsmc` and the classic SMC `smc` (k = {}, δc = {}: \
         δc/CB = {:.3} rad/s). rudder = `RemusSteering.rudder_applied` (saturated at ±30°, \
         rate limited to 40°/s), u = `FSMC_Heading.u` (commanded). Chattering metrics on \
         {from}–{to} s; HF RMS above {} Hz (Nyquist {nyquist} Hz at this step) after a linear \
         detrend and a Hann window; \"rate-limited steps\": the share of steps of the window in \
         which the applied rudder moved at the rate limit.\n",
        request.controller.display(),
        request.plant.display(),
        request.psi0 / DEG,
        request.psi0 / DEG,
        request.step,
        request.stop,
        request.smc_k,
        request.smc_delta_c,
        request.smc_delta_c / AUV_CB,
        request.hf_cutoff,
    );
    let _ = writeln!(s, "{}", auv_table(results, request));
    let _ = writeln!(
        s,
        "TV/s of the SMC over that of the FSMC (40°/s servo for the FSMC):\n\n\
         | disturbances | smc, 40°/s servo: applied rudder | smc, 40°/s servo: commanded u | smc, no rate limit: rudder |\n\
         |---|---|---|---|"
    );
    let find = |law, disturbed, rate_limit| {
        results.iter().find(|r| {
            r.case.law == law && r.case.disturbed == disturbed && r.case.rate_limit == rate_limit
        })
    };
    for fsmc in results
        .iter()
        .filter(|r| r.case.law == Law::Fsmc && r.case.rate_limit.is_none())
    {
        let d = fsmc.case.disturbed;
        let ratio = |smc: Option<&AuvResult>, applied: bool| {
            smc.map_or("–".to_string(), |smc| {
                let (a, b) = if applied {
                    (smc.metrics.tv_rudder, fsmc.metrics.tv_rudder)
                } else {
                    (smc.metrics.tv_command, fsmc.metrics.tv_command)
                };
                format!("{:.1}", a / b)
            })
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} |",
            fsmc.case.label(),
            ratio(find(Law::Smc, d, None), true),
            ratio(find(Law::Smc, d, None), false),
            ratio(find(Law::Smc, d, Some(IDEAL_SERVO)), true),
        );
    }
    let _ = writeln!(s);
    for f in figures {
        let name = f.file_name().unwrap_or_default().to_string_lossy();
        let _ = writeln!(s, "![{name}]({name})\n");
    }
    s
}

/// `CB` of the shipped heading design (docs/auv.md), for the text only.
const AUV_CB: f64 = 1.595814071921281;

/// The AUV figures: per disturbance setting, FSMC against SMC.
pub(super) fn auv_figures(
    results: &[AuvResult],
    request: &AuvRequest,
    dir: &Path,
) -> Result<Vec<PathBuf>, String> {
    let mut figures = Vec::new();
    let to_deg = |v: &[f64]| -> Vec<f64> { v.iter().map(|v| v / DEG).collect() };
    for disturbed in [false, true] {
        let pick = |law, rate_limit| {
            results.iter().find(|r| {
                r.case.law == law
                    && r.case.disturbed == disturbed
                    && r.case.rate_limit == rate_limit
            })
        };
        let (Some(f), Some(c)) = (pick(Law::Fsmc, None), pick(Law::Smc, None)) else {
            continue;
        };
        let ideal = pick(Law::Smc, Some(IDEAL_SERVO));
        let i_rud = ideal.map(|i| to_deg(&i.signals.rudder));
        let i_psi = ideal.map(|i| to_deg(&i.signals.heading));
        let (fs, cs) = (&f.signals, &c.signals);
        let (f_psi, c_psi) = (to_deg(&fs.heading), to_deg(&cs.heading));
        let (f_rud, c_rud) = (to_deg(&fs.rudder), to_deg(&cs.rudder));
        let (f_cmd, c_cmd) = (to_deg(&fs.rudder_command), to_deg(&cs.rudder_command));
        let (f_rate, c_rate) = (to_deg(&fs.rudder_rate), to_deg(&cs.rudder_rate));
        let (z0, z1) = (30.0, 30.5);
        let mut panels = vec![
            Panel::new(
                "heading error [deg]",
                vec![("fsmc", f_psi.as_slice()), ("smc", c_psi.as_slice())],
            ),
            Panel::new(
                "heading error [deg]",
                vec![("fsmc", f_psi.as_slice()), ("smc", c_psi.as_slice())],
            )
            .zoom(10.0, 60.0),
            Panel::new(
                "applied rudder [deg]",
                vec![("fsmc", f_rud.as_slice()), ("smc", c_rud.as_slice())],
            ),
            Panel::new(
                "applied rudder rate [deg/s] (rate limit 40 deg/s)",
                vec![("fsmc", f_rate.as_slice()), ("smc", c_rate.as_slice())],
            ),
            Panel::new(
                "fsmc: rudder [deg]",
                vec![
                    ("applied", f_rud.as_slice()),
                    ("commanded u", f_cmd.as_slice()),
                ],
            )
            .zoom(z0, z1),
            Panel::new(
                "smc: rudder [deg]",
                vec![
                    ("applied", c_rud.as_slice()),
                    ("commanded u", c_cmd.as_slice()),
                ],
            )
            .zoom(z0, z1),
            Panel::new(
                "fsmc: applied rudder rate [deg/s]",
                vec![("fsmc", f_rate.as_slice())],
            )
            .zoom(z0, z1),
            Panel::new(
                "smc: applied rudder rate [deg/s]",
                vec![("smc", c_rate.as_slice())],
            )
            .zoom(z0, z1),
        ];
        if let (Some(rudder), Some(psi)) = (&i_rud, &i_psi) {
            panels.push(
                Panel::new(
                    "smc without servo rate limit: rudder [deg]",
                    vec![("rudder", rudder.as_slice())],
                )
                .zoom(z0, z1),
            );
            panels.push(
                Panel::new(
                    "heading error [deg]",
                    vec![
                        ("fsmc", f_psi.as_slice()),
                        ("smc, no rate limit", psi.as_slice()),
                    ],
                )
                .zoom(10.0, 60.0),
            );
        }
        let key = if disturbed { "disturbed" } else { "calm" };
        let path = dir.join(format!("auv_{key}.svg"));
        time_panels(
            &path,
            &format!(
                "REMUS 100 heading, fsmc vs smc, disturbances: {}, h = {} s",
                f.case.label(),
                request.step
            ),
            &fs.time,
            &panels,
        )?;
        figures.push(path);
    }
    Ok(figures)
}
