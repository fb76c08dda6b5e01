//! The flags of `fsmc design` and the command itself: identify (or take the matrices),
//! design, write the design file, export the controller FMU, verify against the plant FMU.

use super::plant_fmu::{PlantFmu, parse_parameters};
use super::verify::{self, Check};
use super::{
    Bounds, DesignFailure, Designed, IdentifiedSummary, ModelSource, Specification, design_for,
    design_text, identified_model,
};
use fsmc_control::numbers::readable;
use fsmc_control::synthesis::gains;
use fsmc_files::{Role, check_outputs, write_text};
use fsmc_master::Fmu;
use fsmc_models::DesignFile;
use fsmc_models::export::{Binaries, export_fmu_with, find_library};
use nalgebra::{Complex, DMatrix, DVector};
use std::path::{Path, PathBuf};

/// `fsmc design`
#[derive(clap::Args, Debug, Clone)]
pub struct DesignArgs {
    /// The plant FMU (FMI 2.0 Co-Simulation) to identify and verify against. It must expose
    /// its state as Real outputs (--states).
    #[arg(long, required_unless_present = "a")]
    pub plant: Option<PathBuf>,
    /// The plant's Real input the controller drives.
    #[arg(long, requires = "plant")]
    pub input: Option<String>,
    /// The plant's state: Real outputs, comma separated, e.g. 'x[1],x[2]'.
    #[arg(long, requires = "plant", value_delimiter = ',')]
    pub states: Vec<String>,
    /// A Real input of the plant where a matched disturbance enters (identified with the
    /// plant; the verification applies the bounding disturbance there).
    #[arg(long, requires = "plant")]
    pub disturbance: Option<String>,
    /// A start value of the plant `name=value` (repeatable): it defines the operating point
    /// (where the plant starts), for the identification and the verification.
    #[arg(long = "param", requires = "plant")]
    pub params: Vec<String>,
    /// The Real parameter that sets each state's start value, e.g. 'x[1]=x0[1],x[2]=x0[2]':
    /// then the least-squares fit is cross-checked by re-initialising with perturbed start
    /// values, and refused if the two disagree by more than 1e-3.
    #[arg(long, requires = "plant")]
    pub state_start: Option<String>,
    /// A start value of the plant changed for the verification only (repeatable), e.g.
    /// 'x0[1]=0.5': the step away from the operating point the closed loop must recover from.
    #[arg(long = "step-param", requires = "plant")]
    pub step_params: Vec<String>,
    /// The plant as matrices instead of an FMU: A as TOML rows, e.g. '[[0, 1], [-4, -0.4]]'.
    #[arg(long = "A", id = "a", requires = "b", conflicts_with = "plant")]
    pub a: Option<String>,
    /// B as a TOML list, e.g. '[0, 1]'.
    #[arg(long = "B", id = "b", requires = "a")]
    pub b: Option<String>,
    /// The n - 1 sliding-mode zeros, comma separated, complex ones as conjugate pairs
    /// ('-2,-3' or '-1+1i,-1-1i'). Default: from the plant's own time scale.
    #[arg(long, allow_hyphen_values = true)]
    pub zeros: Option<String>,
    /// Surface slope lambda (default 2 x the slowest zero).
    #[arg(long)]
    pub lambda: Option<f64>,
    /// Desired reaching time in s: gamma = 3/T (default gamma = lambda).
    #[arg(long)]
    pub reaching_time: Option<f64>,
    /// Bound D on |d| of the matched disturbance (plant's disturbance units).
    #[arg(long, requires = "disturbance_rate_bound")]
    pub disturbance_bound: Option<f64>,
    /// Bound R on |dd/dt|.
    #[arg(long, requires = "disturbance_bound")]
    pub disturbance_rate_bound: Option<f64>,
    /// Actuator limits: the controller clamps u there.
    #[arg(long, allow_hyphen_values = true)]
    pub u_min: Option<f64>,
    #[arg(long, allow_hyphen_values = true)]
    pub u_max: Option<f64>,
    /// Actuator rate limit |du/dt| (caps delta).
    #[arg(long)]
    pub u_rate_limit: Option<f64>,
    /// The controller's sample period Ts in s (also the identification step and the
    /// verification's communication step).
    #[arg(long, allow_hyphen_values = true)]
    pub sample_period: f64,
    /// The design file to write.
    #[arg(short, long)]
    pub output: PathBuf,
    /// The controller FMU to export (default: the design file with .fmu).
    #[arg(long)]
    pub fmu: Option<PathBuf>,
    /// The FMU binary to pack (default: libfsmc.so beside this executable).
    #[arg(long)]
    pub library: Option<PathBuf>,
    /// The controller's modelIdentifier (default FSMC_<design file stem>).
    #[arg(long)]
    pub model_identifier: Option<String>,
    /// Verification: the time by which the loop must be settled (default: twice the 1 %
    /// time of the slowest closed-loop pole, plus 1 s).
    #[arg(long)]
    pub settle_by: Option<f64>,
    /// Verification: a settling band 'name=width' (repeatable); with any, only the named
    /// states are judged. Default: every state, max(2 % of its peak error, 2 x the predicted
    /// residual).
    #[arg(long = "band")]
    pub bands: Vec<String>,
    /// Verification: the run's length in s (default max(10, 3 x 4.6/slowest pole, 1.5 x settle-by)).
    #[arg(long)]
    pub duration: Option<f64>,
    /// Write the design file and the FMU only; no verification run.
    #[arg(long)]
    pub no_verify: bool,
}

fn parse_number(flag: &str, text: &str) -> Result<f64, String> {
    text.trim()
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or_else(|| format!("{flag}: '{}' is not a finite number", text.trim()))
}

/// `-2`, `-1+1i`, `-1-1i`, `-1e-3+2e-1i`.
fn parse_complex(text: &str) -> Option<Complex<f64>> {
    let t = text.trim().replace(' ', "");
    let Some(body) = t.strip_suffix('i').or_else(|| t.strip_suffix('j')) else {
        return t.parse::<f64>().ok().map(|re| Complex::new(re, 0.0));
    };
    let bytes = body.as_bytes();
    let split = (1..bytes.len())
        .rev()
        .find(|&k| (bytes[k] == b'+' || bytes[k] == b'-') && !matches!(bytes[k - 1], b'e' | b'E'));
    match split {
        Some(k) => {
            let re = body[..k].parse::<f64>().ok()?;
            let im_text = &body[k..];
            let im = if im_text == "+" || im_text == "-" {
                format!("{im_text}1")
            } else {
                im_text.to_string()
            };
            Some(Complex::new(re, im.parse::<f64>().ok()?))
        }
        None => {
            let im = if body.is_empty() || body == "+" || body == "-" {
                format!("{body}1")
            } else {
                body.to_string()
            };
            Some(Complex::new(0.0, im.parse::<f64>().ok()?))
        }
    }
}

/// The zeros of `--zeros`.
pub fn parse_zeros(text: &str) -> Result<Vec<Complex<f64>>, String> {
    text.split(',')
        .filter(|s| !s.trim().is_empty())
        .map(|s| {
            parse_complex(s)
                .filter(|z| z.re.is_finite() && z.im.is_finite())
                .ok_or_else(|| {
                    format!("--zeros: '{}' is not a number (e.g. -2 or -1+1i)", s.trim())
                })
        })
        .collect()
}

/// `--A` and `--B` as TOML arrays.
pub fn parse_matrices(a: &str, b: &str) -> Result<(DMatrix<f64>, DVector<f64>), String> {
    #[derive(serde::Deserialize)]
    struct Rows {
        v: Vec<Vec<f64>>,
    }
    #[derive(serde::Deserialize)]
    struct Row {
        v: Vec<f64>,
    }
    let rows: Rows = toml::from_str(&format!("v = {a}")).map_err(|e| {
        format!(
            "--A: '{a}' is not a TOML list of rows of numbers: {}",
            e.message()
        )
    })?;
    let b: Row = toml::from_str(&format!("v = {b}"))
        .map_err(|e| format!("--B: '{b}' is not a TOML list of numbers: {}", e.message()))?;
    let n = rows.v.len();
    if n == 0 {
        return Err("--A: the matrix has no rows".into());
    }
    for (i, r) in rows.v.iter().enumerate() {
        if r.len() != n {
            return Err(format!(
                "--A: row {} has {} entries; A must be square ({n} x {n})",
                i + 1,
                r.len()
            ));
        }
        if let Some(j) = r.iter().position(|v| !v.is_finite()) {
            return Err(format!(
                "--A: A[{},{}] is not a finite number",
                i + 1,
                j + 1
            ));
        }
    }
    if b.v.len() != n {
        return Err(format!("--B: {} entries, A has {n} rows", b.v.len()));
    }
    if let Some(i) = b.v.iter().position(|v| !v.is_finite()) {
        return Err(format!("--B: B[{}] is not a finite number", i + 1));
    }
    let a = DMatrix::from_fn(n, n, |i, j| rows.v[i][j]);
    Ok((a, DVector::from_vec(b.v)))
}

fn model_identifier(args: &DesignArgs) -> Result<String, String> {
    let id = match &args.model_identifier {
        Some(id) => id.clone(),
        None => {
            let stem = args
                .output
                .file_stem()
                .map(|s| s.to_string_lossy().to_string())
                .unwrap_or_default();
            let clean: String = stem
                .chars()
                .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
                .collect();
            format!("FSMC_{clean}")
        }
    };
    let valid = id
        .chars()
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && id.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
    if !valid {
        return Err(format!(
            "--model-identifier: '{id}' is not a C identifier (letters, digits, _; not starting with a digit)"
        ));
    }
    Ok(id)
}

/// Everything `fsmc design` writes.
pub struct Written {
    pub design: PathBuf,
    pub fmu: PathBuf,
    pub csv: Vec<PathBuf>,
    pub svg: Vec<PathBuf>,
}

fn beside(path: &Path, suffix: &str) -> PathBuf {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| "design".into());
    path.with_file_name(format!("{stem}{suffix}"))
}

/// The command: returns what it wrote, or why it stopped.
pub fn run_design(args: &DesignArgs, command: &str) -> Result<Written, DesignFailure> {
    let fmu_out = args
        .fmu
        .clone()
        .unwrap_or_else(|| args.output.with_extension("fmu"));
    let library = match &args.library {
        Some(l) => l.clone(),
        None => find_library()?,
    };
    let verifying = args.plant.is_some() && !args.no_verify;
    let runs: Vec<&str> = if verifying {
        if args.disturbance.is_some() && args.disturbance_bound.is_some() {
            vec!["calm", "disturbed"]
        } else {
            vec!["calm"]
        }
    } else {
        Vec::new()
    };
    let csv: Vec<PathBuf> = runs
        .iter()
        .map(|r| beside(&args.output, &format!("_{r}.csv")))
        .collect();
    let svg: Vec<PathBuf> = runs
        .iter()
        .map(|r| beside(&args.output, &format!("_{r}.svg")))
        .collect();
    {
        let mut inputs = vec![Role::new("--library", &library)];
        if let Some(p) = &args.plant {
            inputs.push(Role::new("--plant", p));
        }
        let mut outputs = vec![
            Role::new("--output", &args.output),
            Role::new("the controller FMU", &fmu_out),
        ];
        for p in &csv {
            outputs.push(Role::new("the verification CSV", p));
        }
        for p in &svg {
            outputs.push(Role::new("the verification figure", p));
        }
        check_outputs(&inputs, &outputs)?;
    }
    let id = model_identifier(args)?;
    let zeros = args.zeros.as_deref().map(parse_zeros).transpose()?;
    if let (Some(d), Some(r)) = (args.disturbance_bound, args.disturbance_rate_bound) {
        if !(d.is_finite() && d > 0.0) {
            return Err(DesignFailure::Refused(format!(
                "--disturbance-bound: {} must be a positive finite number",
                readable(d)
            )));
        }
        if !(r.is_finite() && r >= 0.0) {
            return Err(DesignFailure::Refused(format!(
                "--disturbance-rate-bound: {} must be a finite number >= 0",
                readable(r)
            )));
        }
    }
    let specification = Specification {
        sample_period: args.sample_period,
        zeros,
        lambda: args.lambda,
        reaching_time: args.reaching_time,
        bounds: args
            .disturbance_bound
            .zip(args.disturbance_rate_bound)
            .map(|(bound, rate_bound)| Bounds { bound, rate_bound }),
        u_min: args.u_min,
        u_max: args.u_max,
        u_rate_limit: args.u_rate_limit,
    };
    if !(args.sample_period.is_finite() && args.sample_period > 0.0) {
        return Err(DesignFailure::Refused(format!(
            "--sample-period: {} must be a positive finite number of seconds",
            readable(args.sample_period)
        )));
    }

    let mut plant = None;
    let designed: Designed = match (&args.plant, &args.a, &args.b) {
        (Some(path), _, _) => {
            let Some(input) = &args.input else {
                return Err(DesignFailure::Refused(
                    "--input: the plant's Real input is required with --plant".into(),
                ));
            };
            let p = PlantFmu::open(
                path,
                &args.states,
                input,
                args.disturbance.as_deref(),
                &args.params,
            )?;
            // The step parameters are checked before the (long) identification.
            parse_parameters(p.fmu.description(), "--step-param", &args.step_params)?;
            let op = p.operating_point()?;
            let scale = input_scale(args.u_min, args.u_max, p.u_op);
            crate::outln!(
                "identifying {} through FMI at Ts = {} s from the operating point {} = {:?} ...",
                p.shown(),
                readable(args.sample_period),
                p.states.join(", "),
                op.x.as_slice()
            );
            let identification = p.identify(&op, args.sample_period, scale)?;
            let fit = &identification.identified.fit;
            let perturbation = match &args.state_start {
                None => None,
                Some(text) => {
                    let starts = super::plant_fmu::parse_state_starts(&p, text)?;
                    let model = p.perturbation_model(&op, args.sample_period, &starts)?;
                    let mut other = fit.clone();
                    other.model = model;
                    let difference = fsmc_control::synthesis::identify::difference(&other, fit);
                    let tolerance = fsmc_control::synthesis::identify::LTI_TOLERANCE;
                    if difference.is_nan() || difference >= tolerance {
                        let rows = |m: &DMatrix<f64>| {
                            m.row_iter()
                                .map(|r| {
                                    r.iter()
                                        .map(|v| readable(*v))
                                        .collect::<Vec<_>>()
                                        .join(", ")
                                })
                                .collect::<Vec<_>>()
                                .join("; ")
                        };
                        return Err(DesignFailure::Refused(format!(
                            "{}: --state-start: the start-value perturbation and the least-squares fit disagree by {} (accepted below {}): A = [{}] by perturbation, [{}] by least squares; a start parameter that does not set its state, or a hidden state initialised from the start values",
                            p.shown(),
                            readable(difference),
                            readable(tolerance),
                            rows(&other.model.a),
                            rows(&fit.model.a)
                        )));
                    }
                    crate::outln!(
                        "  cross-check by start-value perturbation: agrees with the least-squares fit to {}",
                        readable(difference)
                    );
                    Some(difference)
                }
            };
            let (matching, warning) = identified_model(&fit.model, args.disturbance.as_deref());
            let summary = IdentifiedSummary {
                plant: path.display().to_string(),
                states: p.states.clone(),
                input: p.input.clone(),
                disturbance: args.disturbance.clone(),
                parameters: p
                    .parameters
                    .iter()
                    .map(|q| (q.name.clone(), q.value))
                    .collect(),
                x_op: op.x.iter().copied().collect(),
                u_op: op.u,
                step: fit.step,
                amplitude: fit.amplitude,
                residual: fit.residual,
                condition: fit.condition,
                difference: identification.identified.difference,
                amplitudes_tried: identification.fits.len(),
                steps: identification.steps,
                matching: fit.model.matching().map(|m| (m.factor, m.unmatched)),
                drift: fit.model.f0.iter().copied().collect(),
                perturbation,
            };
            crate::outln!(
                "  accepted amplitude {} ({} fits, {} fmi2DoStep): relative one-step residual {}, consecutive fits agree to {}, condition number {}",
                readable(fit.amplitude),
                identification.fits.len(),
                identification.steps,
                readable(fit.residual),
                readable(identification.identified.difference),
                readable(fit.condition)
            );
            let mut designed = design_for(
                fit.model.a.clone(),
                fit.model.b.clone(),
                op.u,
                matching,
                &specification,
                ModelSource::Identified(Box::new(summary)),
            )?;
            designed.warnings.extend(warning);
            designed.warnings.extend(drift_warning(&fit.model, &op.x));
            plant = Some((p, op));
            designed
        }
        (None, Some(a), Some(b)) => {
            let (a, b) = parse_matrices(a, b)?;
            design_for(a, b, 0.0, 1.0, &specification, ModelSource::Matrices)?
        }
        _ => {
            return Err(DesignFailure::Refused(
                "give the plant: --plant P.fmu --input u --states ..., or --A ... --B ...".into(),
            ));
        }
    };
    crate::outln!(
        "  A: eigenvalues {}",
        super::eigenvalue_text(&designed.eigenvalues)
    );
    for w in &designed.warnings {
        crate::errln!("warning: {w}");
    }

    // The verification's specification is checked before anything is written.
    let check = match &plant {
        Some((p, op)) if verifying => Some(verification_check(args, &designed, p, &op.x)?),
        _ => None,
    };
    // The file must pass the project's own design checks before it is written.
    let text = design_text::design_toml(&designed, &id, command);
    let shown = args.output.display().to_string();
    let design_file = DesignFile::parse(&text, &shown).map_err(|e| {
        DesignFailure::Refused(format!("the design does not pass the design checks: {e}"))
    })?;
    let fsmc_design = design_file.as_fsmc().ok_or_else(|| {
        DesignFailure::Refused(
            "the design does not pass the design checks: kind is not \"fsmc\"".into(),
        )
    })?;
    fsmc_design.controller_design().map_err(|(field, e)| {
        DesignFailure::Refused(format!(
            "the design does not pass the design checks: {field}: {e}"
        ))
    })?;
    fsmc_design.sample_period_check().map_err(|(field, e)| {
        DesignFailure::Refused(format!(
            "the design does not pass the design checks: {field}: {e}"
        ))
    })?;
    if let Some(parent) = args.output.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent)
            .map_err(|e| format!("{}: cannot create the directory: {e}", parent.display()))?;
    }
    write_text(&args.output, &text).map_err(|e| format!("{shown}: {e}"))?;
    let t = &designed.synthesis.tuning;
    crate::outln!(
        "wrote {shown}: C = {:?}, lambda = {}, gamma = {}, delta = {}, beta = {}, rho = {}, epsilon = {}",
        designed
            .synthesis
            .surface
            .c
            .iter()
            .map(|v| readable(*v))
            .collect::<Vec<_>>(),
        readable(t.lambda.value),
        readable(t.gamma.value),
        readable(t.delta.value),
        readable(t.beta.value),
        readable(t.rho.value),
        readable(t.epsilon.value)
    );
    let exported = export_fmu_with(&design_file, &Binaries::linux64(&library), &fmu_out)?;
    crate::outln!("exported {}", exported.path.display());

    let mut written = Written {
        design: args.output.clone(),
        fmu: fmu_out.clone(),
        csv: Vec::new(),
        svg: Vec::new(),
    };
    let (Some((plant, _)), Some(check)) = (plant.filter(|_| verifying), check) else {
        return Ok(written);
    };
    let controller = Fmu::load(&fmu_out).map_err(|e| e.to_string())?;
    let mut failures = Vec::new();
    crate::outln!(
        "verifying {} against {} in the project's master: Ts = {} s, {} s, settle by {} s",
        fmu_out.display(),
        plant.shown(),
        readable(check.sample_period),
        readable(check.duration),
        readable(check.settle_by)
    );
    crate::outln!("  run        reaching [s]  settling [s]  max |u|      TV(u)/s (limit)");
    let mut calm_peaks: Option<Vec<f64>> = None;
    for (k, name) in runs.iter().enumerate() {
        let disturbed = *name == "disturbed";
        let mut check = check.clone();
        if let Some(peaks) = &calm_peaks {
            apply_default_bands(&mut check, args, &designed, peaks);
        }
        let run = verify::run(&controller, &plant, &check, disturbed)?;
        if calm_peaks.is_none() {
            let peaks: Vec<f64> = (0..run.x.len())
                .map(|i| {
                    run.x[i]
                        .iter()
                        .fold(0.0_f64, |m, v| m.max((v - check.x_ref[i]).abs()))
                })
                .collect();
            apply_default_bands(&mut check, args, &designed, &peaks);
            calm_peaks = Some(peaks);
        }
        let m = verify::judge(&run, &check);
        let time = |t: Option<f64>| t.map_or("never".to_string(), readable);
        crate::outln!(
            "  {:<10} {:<13} {:<13} {:<12} {} ({})",
            name,
            time(m.reaching),
            time(m.settling),
            readable(m.max_abs_u),
            m.tv_per_second.map_or("n/a".into(), readable),
            readable(check.max_tv)
        );
        run.trajectory
            .write_csv(&csv[k])
            .map_err(|e| format!("{}: {e}", csv[k].display()))?;
        verify::figure(
            &svg[k],
            &format!(
                "{id} on {} ({name})",
                plant
                    .path
                    .file_name()
                    .map_or(plant.shown(), |f| f.to_string_lossy().to_string())
            ),
            &run,
            &check,
            &plant.states,
        )?;
        written.csv.push(csv[k].clone());
        written.svg.push(svg[k].clone());
        failures.extend(m.failures);
    }
    crate::outln!(
        "wrote {}",
        written
            .csv
            .iter()
            .chain(&written.svg)
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    crate::outln!(
        "the calm run in the project's co-simulation loop (the same values, without the disturbance):\n  {}",
        verify::cosim_command(
            &controller,
            &plant,
            &check,
            &beside(&args.output, "_calm_cosim.csv")
        )
    );
    if failures.is_empty() {
        crate::outln!("verification passed");
        Ok(written)
    } else {
        Err(DesignFailure::NotMet(format!(
            "the verification does not meet the specification:\n  {}",
            failures.join("\n  ")
        )))
    }
}

/// A warning when the operating point is not an equilibrium and the drift there is not
/// matched: the controller then cannot hold `x_ref = x_op` (the estimator absorbs only a
/// constant drift along B).
fn drift_warning(
    model: &fsmc_control::synthesis::identify::Continuous,
    x_op: &DVector<f64>,
) -> Option<String> {
    let b = &model.b;
    let f0 = &model.f0;
    let bb = b.dot(b);
    if bb == 0.0 {
        return None;
    }
    let unmatched = f0 - b * (f0.dot(b) / bb);
    let scale = model.a.norm() * x_op.norm().max(1.0) + b.norm();
    (unmatched.norm() > 1e-6 * scale).then(|| {
        format!(
            "the operating point is not an equilibrium: the state drifts there by {:?} per second, {} of it not along B; the controller cannot hold x_ref = the operating point against it (start the plant at an equilibrium with --param)",
            f0.iter().map(|v| readable(*v)).collect::<Vec<_>>(),
            readable(unmatched.norm())
        )
    })
}

/// Default bands: `max(2 % of the state's peak error in the calm run, 2 × the predicted
/// residual)`; user bands replace them (and then only the named states are judged).
fn apply_default_bands(check: &mut Check, args: &DesignArgs, designed: &Designed, peaks: &[f64]) {
    if !args.bands.is_empty() {
        return;
    }
    let residual = gains::predicted_residual(
        &designed.a,
        &designed.b,
        &designed.synthesis.surface.c,
        &designed.synthesis.tuning,
        designed.spec.sample_period,
    )
    .map(|r| r.states)
    .unwrap_or_else(|_| vec![0.0; peaks.len()]);
    check.bands = peaks
        .iter()
        .zip(&residual)
        .map(|(p, r)| Some((0.02 * p).max(2.0 * r).max(1e-12)))
        .collect();
}

/// The most samples a verification run records (each row a few dozen bytes).
const MAX_VERIFICATION_SAMPLES: f64 = 1e7;

fn verification_check(
    args: &DesignArgs,
    designed: &Designed,
    plant: &PlantFmu,
    x_op: &DVector<f64>,
) -> Result<Check, String> {
    let s = &designed.synthesis;
    let slowest_zero = s
        .surface
        .requested
        .iter()
        .map(|z| z.re.abs())
        .fold(f64::INFINITY, f64::min);
    let p_min = s.tuning.lambda.value.min(slowest_zero);
    let settle_by = match args.settle_by {
        Some(t) => positive("--settle-by", t)?,
        None => 2.0 * 4.6 / p_min + 1.0,
    };
    let duration = match args.duration {
        Some(t) => positive("--duration", t)?,
        None => (3.0 * 4.6 / p_min).max(10.0).max(1.5 * settle_by),
    };
    // Each run keeps its samples in memory: refuse a run that would not fit, before it starts.
    let samples = duration / designed.spec.sample_period;
    if samples > MAX_VERIFICATION_SAMPLES {
        return Err(format!(
            "--duration/--settle-by: the verification run of {} s at Ts = {} s would take {} samples, more than {} (use a shorter --duration or --settle-by)",
            readable(duration),
            readable(designed.spec.sample_period),
            readable(samples.ceil()),
            readable(MAX_VERIFICATION_SAMPLES)
        ));
    }
    let mut bands = vec![None; plant.states.len()];
    for spec in &args.bands {
        let (name, value) = spec
            .split_once('=')
            .ok_or_else(|| format!("--band {spec}: expected name=width"))?;
        let i = plant
            .states
            .iter()
            .position(|s| s == name.trim())
            .ok_or_else(|| {
                format!(
                    "--band {spec}: '{}' is not one of --states ({})",
                    name.trim(),
                    plant.states.join(", ")
                )
            })?;
        bands[i] = Some(positive("--band", parse_number("--band", value)?)?);
    }
    let t = &s.tuning;
    let k_r = t.d_rate_bound;
    Ok(Check {
        states: plant.states.clone(),
        sample_period: designed.spec.sample_period,
        duration,
        settle_by,
        bands,
        x_ref: x_op.iter().copied().collect(),
        step_parameters: parse_parameters(
            plant.fmu.description(),
            "--step-param",
            &args.step_params,
        )?,
        disturbance: match (&plant.disturbance, designed.spec.disturbance) {
            (Some(_), Some(b)) => Some((b.bound, b.rate_bound)),
            _ => None,
        },
        u_limits: (designed.spec.u_min, designed.spec.u_max),
        max_tv: 2.0 * (t.delta.value / t.cb.abs() + k_r),
    })
}

fn positive(flag: &str, v: f64) -> Result<f64, String> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(format!(
            "{flag}: {} must be a positive finite number",
            readable(v)
        ))
    }
}

/// The scale of the identification's amplitudes (as [`gains::Spec::input_scale`]).
fn input_scale(u_min: Option<f64>, u_max: Option<f64>, u_op: f64) -> f64 {
    gains::Spec {
        u_min,
        u_max,
        u_op,
        ..gains::Spec::new(1.0)
    }
    .input_scale()
    .value
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zeros_parse_real_and_complex() {
        let z = parse_zeros("-2, -1+1i,-1-1i, -1e-3+2e-1i, -3j").unwrap();
        assert_eq!(
            z,
            vec![
                Complex::new(-2.0, 0.0),
                Complex::new(-1.0, 1.0),
                Complex::new(-1.0, -1.0),
                Complex::new(-1e-3, 0.2),
                Complex::new(0.0, -3.0),
            ]
        );
        for bad in ["abc", "nan", "-1+i2", "inf"] {
            let e = parse_zeros(bad).unwrap_err();
            assert!(e.starts_with("--zeros: '"), "{bad}: {e}");
        }
    }

    #[test]
    fn matrices_parse_and_are_checked() {
        let (a, b) = parse_matrices("[[0, 1], [-4, -0.4]]", "[0, 1]").unwrap();
        assert_eq!(a, DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -4.0, -0.4]));
        assert_eq!(b, DVector::from_column_slice(&[0.0, 1.0]));
        let e = parse_matrices("[[0, 1], [0]]", "[0, 1]").unwrap_err();
        assert!(e.contains("row 2 has 1 entries"), "{e}");
        let e = parse_matrices("[[0, 1], [0, 0]]", "[0]").unwrap_err();
        assert!(e.contains("--B: 1 entries, A has 2 rows"), "{e}");
        let e = parse_matrices("[[0, nan], [0, 0]]", "[0, 1]").unwrap_err();
        assert!(e.contains("A[1,2] is not a finite number"), "{e}");
        let e = parse_matrices("zero", "[0, 1]").unwrap_err();
        assert!(e.starts_with("--A: 'zero' is not a TOML list"), "{e}");
    }
}
