//! A plant FMU as `fsmc design` sees it: the interface checks (the state among the Real
//! outputs, the input among the Real inputs), fresh instances at the operating point, and the
//! identification experiments, all through FMI 2.0 Co-Simulation calls only.
//!
//! Every experiment starts from a fresh instance (`fmi2Instantiate`, the same parameters,
//! initialisation), which every FMU allows; an FMU's own `fmi2Reset` or FMU state would be
//! quicker but are optional in FMI 2.0, and a reset that forgets some internal state would
//! bias the fit without a trace.

use fsmc_control::numbers::readable;
use fsmc_control::synthesis::identify::Continuous;
use fsmc_control::synthesis::identify::{
    self, AmplitudeSearch, Channels, Excitation, Experiment, Fit, Identified, OperatingPoint,
    PILOT_AMPLITUDE, Plan, Records,
};
use fsmc_master::{
    Causality, Fmu, InstanceHandle, LogLevel, LogOutput, ModelDescription, VariableKind,
    parameter_value,
};
use nalgebra::{DMatrix, DVector};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The excitation's seed: fixed, so that a design is reproducible.
const SEED: u64 = 0x5EED_F5C0;

/// A loaded plant FMU with the variables the design uses.
pub struct PlantFmu {
    pub fmu: Fmu,
    pub path: PathBuf,
    pub states: Vec<String>,
    pub state_vrs: Vec<u32>,
    pub input: String,
    pub input_vr: u32,
    pub disturbance: Option<(String, u32)>,
    /// Start values set before initialisation: (name, value reference, kind, value).
    pub parameters: Vec<Parameter>,
    /// The input's start value (the operating point's input), 0 without one.
    pub u_op: f64,
}

#[derive(Clone, Debug)]
pub struct Parameter {
    pub name: String,
    pub vr: u32,
    pub kind: VariableKind,
    pub value: f64,
}

fn real_with_causality(md: &ModelDescription, causality: Causality) -> Vec<&str> {
    md.variables
        .iter()
        .filter(|v| v.kind == VariableKind::Real && v.causality == causality)
        .map(|v| v.name.as_str())
        .collect()
}

fn list(names: &[&str]) -> String {
    if names.is_empty() {
        "none".into()
    } else {
        names.join(", ")
    }
}

/// `name=value` pairs of `--param`-style flags, checked against the FMU.
pub fn parse_parameters(
    md: &ModelDescription,
    flag: &str,
    specs: &[String],
) -> Result<Vec<Parameter>, String> {
    let mut out = Vec::new();
    for spec in specs {
        let (name, text) = spec
            .split_once('=')
            .ok_or_else(|| format!("{flag} {spec}: expected name=value"))?;
        let name = name.trim();
        let value =
            parameter_value(md, name, text.trim()).map_err(|e| format!("{flag} {spec}: {e}"))?;
        let v = md
            .variable(name)
            .expect("parameter_value checked that it exists");
        if matches!(v.causality, Causality::Output | Causality::Independent) {
            return Err(format!(
                "{flag} {spec}: '{name}' has causality {}: only parameters and inputs have start values to set",
                v.causality
            ));
        }
        if matches!(v.kind, VariableKind::Boolean | VariableKind::String) {
            return Err(format!(
                "{flag} {spec}: '{name}' is a {:?} variable; only Real, Integer and Enumeration start values can be set",
                v.kind
            ));
        }
        out.push(Parameter {
            name: name.to_string(),
            vr: v.value_reference,
            kind: v.kind,
            value,
        });
    }
    Ok(out)
}

impl PlantFmu {
    /// Loads the FMU and checks that `states` are Real outputs, `input` (and `disturbance`)
    /// Real inputs, and the parameters exist.
    pub fn open(
        path: &Path,
        states: &[String],
        input: &str,
        disturbance: Option<&str>,
        parameters: &[String],
    ) -> Result<PlantFmu, String> {
        let shown = path.display();
        if !path.exists() {
            return Err(format!("{shown}: no such file"));
        }
        let fmu = Fmu::load(path).map_err(|e| e.to_string())?;
        let md = fmu.description();
        let outputs = real_with_causality(md, Causality::Output);
        let inputs = real_with_causality(md, Causality::Input);
        if outputs.is_empty() {
            return Err(format!(
                "{shown}: the FMU has no Real outputs; `fsmc design` needs the plant's full state as outputs (--states names them)"
            ));
        }
        if states.is_empty() {
            return Err(format!(
                "{shown}: --states names no state; the FMU's Real outputs are: {}",
                list(&outputs)
            ));
        }
        let mut state_vrs = Vec::new();
        for (k, s) in states.iter().enumerate() {
            if states[..k].contains(s) {
                return Err(format!("{shown}: --states: '{s}' is named twice"));
            }
            match md.variable(s) {
                None => {
                    return Err(format!(
                        "{shown}: --states: '{s}' is not a variable of the FMU; its Real outputs are: {}",
                        list(&outputs)
                    ));
                }
                Some(v) if !(v.kind == VariableKind::Real && v.causality == Causality::Output) => {
                    return Err(format!(
                        "{shown}: --states: '{s}' is a{} {:?} {}, not a Real output; the state must be exposed as outputs (Real outputs: {})",
                        if v.causality.as_str().starts_with(['a', 'e', 'i', 'o', 'u']) {
                            "n"
                        } else {
                            ""
                        },
                        v.kind,
                        v.causality,
                        list(&outputs)
                    ));
                }
                Some(v) => state_vrs.push(v.value_reference),
            }
        }
        let real_input = |flag: &str, name: &str| -> Result<(u32, f64), String> {
            match md.variable(name) {
                None => Err(format!(
                    "{shown}: {flag}: '{name}' is not a variable of the FMU; the FMU's Real inputs are: {}",
                    list(&inputs)
                )),
                Some(v) if !(v.kind == VariableKind::Real && v.causality == Causality::Input) => {
                    Err(format!(
                        "{shown}: {flag}: '{name}' is a {:?} {}; the FMU's Real inputs are: {}",
                        v.kind,
                        v.causality,
                        list(&inputs)
                    ))
                }
                Some(v) => {
                    let start = v
                        .start
                        .as_deref()
                        .and_then(|s| s.trim().parse::<f64>().ok())
                        .filter(|s| s.is_finite())
                        .unwrap_or(0.0);
                    Ok((v.value_reference, start))
                }
            }
        };
        let (input_vr, u_op) = real_input("--input", input)?;
        let disturbance = match disturbance {
            Some(d) if d == input => {
                return Err(format!(
                    "{shown}: --disturbance: '{d}' is the control input itself"
                ));
            }
            Some(d) => Some((d.to_string(), real_input("--disturbance", d)?.0)),
            None => None,
        };
        let parameters = parse_parameters(md, "--param", parameters)?;
        Ok(PlantFmu {
            path: path.to_path_buf(),
            states: states.to_vec(),
            state_vrs,
            input: input.to_string(),
            input_vr,
            disturbance,
            parameters,
            u_op,
            fmu,
        })
    }

    /// The file, for messages.
    pub fn shown(&self) -> String {
        self.path.display().to_string()
    }

    /// A fresh instance initialised with the parameters (and `extra` on top of them), the
    /// input at `u`, the disturbance input at 0: at time 0, ready for `fmi2DoStep`.
    pub fn start(
        &self,
        name: &str,
        extra: &[Parameter],
        u: f64,
    ) -> Result<InstanceHandle<'_>, String> {
        let log = Arc::new(LogOutput::stderr(LogLevel::Warning));
        let mut instance = self.fmu.instantiate(name, log).map_err(|e| e.to_string())?;
        instance
            .setup_experiment(0.0, None)
            .map_err(|e| e.to_string())?;
        for p in self.parameters.iter().chain(extra) {
            match p.kind {
                VariableKind::Real => instance.set_real(&[p.vr], &[p.value]),
                _ => instance.set_integer(&[p.vr], &[p.value as i32]),
            }
            .map_err(|e| format!("{}: setting {}: {e}", self.shown(), p.name))?;
        }
        instance
            .enter_initialization_mode()
            .map_err(|e| e.to_string())?;
        instance
            .set_real(&[self.input_vr], &[u])
            .map_err(|e| e.to_string())?;
        if let Some((_, vr)) = &self.disturbance {
            instance
                .set_real(&[*vr], &[0.0])
                .map_err(|e| e.to_string())?;
        }
        instance
            .exit_initialization_mode()
            .map_err(|e| e.to_string())?;
        Ok(instance)
    }

    /// The named states of an instance.
    pub fn read_states(&self, instance: &mut InstanceHandle<'_>) -> Result<DVector<f64>, String> {
        let mut x = vec![0.0; self.state_vrs.len()];
        instance
            .get_real(&self.state_vrs, &mut x)
            .map_err(|e| e.to_string())?;
        Ok(DVector::from_vec(x))
    }

    /// The operating point: the states right after initialisation with the parameters and
    /// the input at its start value.
    pub fn operating_point(&self) -> Result<OperatingPoint, String> {
        let mut instance = self.start("operating_point", &[], self.u_op)?;
        let x = self.read_states(&mut instance)?;
        Ok(OperatingPoint {
            x,
            u: self.u_op,
            d: self.disturbance.as_ref().map(|_| 0.0),
        })
    }

    fn channels(&self) -> Channels {
        Channels {
            states: self.states.clone(),
            input: self.input.clone(),
            disturbance: self.disturbance.as_ref().map(|(n, _)| n.clone()),
        }
    }

    /// The experiments of one amplitude: each from a fresh instance, `u = u_op + a s_k`
    /// (and `d = a s'_k` on the disturbance input) with ±1 sequences that are the same at
    /// every amplitude.
    pub fn records(
        &self,
        op: &OperatingPoint,
        step: f64,
        amplitude: f64,
        plan: Plan,
    ) -> Result<Records, String> {
        let mut experiments = Vec::with_capacity(plan.experiments);
        for e in 0..plan.experiments {
            let mut signs = Excitation::new(SEED.wrapping_add(e as u64));
            let mut d_signs = Excitation::new(SEED.wrapping_add(1000 + e as u64));
            let mut instance = self.start("identification", &[], op.u)?;
            let mut x = vec![self.read_states(&mut instance)?];
            let mut u = Vec::with_capacity(plan.length);
            let mut d = Vec::new();
            for k in 0..plan.length {
                let uk = op.u + amplitude * signs.sign();
                instance
                    .set_real(&[self.input_vr], &[uk])
                    .map_err(|e| e.to_string())?;
                u.push(uk);
                if let Some((_, vr)) = &self.disturbance {
                    let dk = amplitude * d_signs.sign();
                    instance
                        .set_real(&[*vr], &[dk])
                        .map_err(|e| e.to_string())?;
                    d.push(dk);
                }
                instance
                    .do_step(k as f64 * step, step)
                    .map_err(|e| e.to_string())?;
                x.push(self.read_states(&mut instance)?);
            }
            experiments.push(Experiment { x, u, d });
        }
        Ok(Records {
            channels: self.channels(),
            operating_point: op.clone(),
            step,
            amplitude,
            experiments,
        })
    }

    /// Least squares at decreasing amplitudes until two consecutive fits agree, after a pilot
    /// fit that limits the experiments' length for an unstable plant. Errors name the file.
    pub fn identify(
        &self,
        op: &OperatingPoint,
        step: f64,
        input_scale: f64,
    ) -> Result<Identification, String> {
        let file = self.shown();
        let n = self.states.len();
        let pilot_records = self.records(
            op,
            step,
            PILOT_AMPLITUDE * input_scale,
            identify::pilot_plan(n),
        )?;
        let pilot = identify::fit(&pilot_records).map_err(|e| format!("{file}: {e}"))?;
        let (plan, growth) = identify::plan(&pilot).map_err(|e| format!("{file}: {e}"))?;
        let mut search = AmplitudeSearch::new(input_scale).map_err(|e| format!("{file}: {e}"))?;
        let mut steps = pilot_records.experiments.len() * identify::pilot_plan(n).length;
        while let Some(amplitude) = search.next_amplitude() {
            let records = self.records(op, step, amplitude, plan)?;
            steps += plan.experiments * plan.length;
            let fit = identify::fit(&records).map_err(|e| format!("{file}: {e}"))?;
            // Progress: one line per amplitude (a slow FMU takes seconds per fit).
            let against = search
                .fits()
                .last()
                .map(|previous| identify::difference(previous, &fit));
            crate::outln!(
                "  amplitude {}: one-step residual {}{}",
                readable(amplitude),
                readable(fit.residual),
                against.map_or(String::new(), |d| format!(
                    ", differs from the fit at 10x by {}",
                    readable(d)
                ))
            );
            if let Some(identified) = search.push(fit).map_err(|e| format!("{file}: {e}"))? {
                return Ok(Identification {
                    identified,
                    fits: search.fits().to_vec(),
                    plan,
                    growth,
                    steps,
                });
            }
        }
        Err(format!(
            "{file}: identification: the amplitude search ended without a verdict"
        ))
    }
}

/// The accepted fit and how it was found.
pub struct Identification {
    pub identified: Identified,
    pub fits: Vec<Fit>,
    pub plan: Plan,
    /// The pilot's fastest growth rate (0 for a stable plant).
    pub growth: f64,
    /// `fmi2DoStep` calls in all.
    pub steps: usize,
}

/// `--state-start 'x[1]=x0[1],x[2]=x0[2]'`: the Real parameter that sets each state's start
/// value, for every state.
pub fn parse_state_starts(plant: &PlantFmu, text: &str) -> Result<Vec<Parameter>, String> {
    let md = plant.fmu.description();
    let shown = plant.shown();
    let mut starts: Vec<Option<Parameter>> = vec![None; plant.states.len()];
    for pair in text.split(',').filter(|s| !s.trim().is_empty()) {
        let (state, parameter) = pair
            .split_once('=')
            .ok_or_else(|| format!("--state-start {pair}: expected state=parameter"))?;
        let (state, parameter) = (state.trim(), parameter.trim());
        let i = plant
            .states
            .iter()
            .position(|s| s == state)
            .ok_or_else(|| {
                format!(
                    "--state-start {pair}: '{state}' is not one of --states ({})",
                    plant.states.join(", ")
                )
            })?;
        let v = md
            .variable(parameter)
            .filter(|v| v.kind == VariableKind::Real && v.causality == Causality::Parameter)
            .ok_or_else(|| {
                format!("{shown}: --state-start {pair}: '{parameter}' is not a Real parameter of the FMU")
            })?;
        starts[i] = Some(Parameter {
            name: parameter.to_string(),
            vr: v.value_reference,
            kind: VariableKind::Real,
            value: 0.0,
        });
    }
    starts
        .into_iter()
        .enumerate()
        .map(|(i, s)| {
            s.ok_or_else(|| {
                format!(
                    "--state-start: no start parameter for '{}' (every state needs one)",
                    plant.states[i]
                )
            })
        })
        .collect()
}

impl PlantFmu {
    fn one_step(
        &self,
        extra: &[Parameter],
        u: f64,
        d: f64,
        step: f64,
    ) -> Result<DVector<f64>, String> {
        let mut instance = self.start("perturbation", extra, u)?;
        if let Some((_, vr)) = &self.disturbance {
            instance.set_real(&[*vr], &[d]).map_err(|e| e.to_string())?;
        }
        instance.do_step(0.0, step).map_err(|e| e.to_string())?;
        self.read_states(&mut instance)
    }

    /// The one-step map by central differences: each state's start parameter at
    /// `x_op ± h` (a fresh instance each), the input and the disturbance input at `± h`, one
    /// step of `step` each; then the same logarithm as the least-squares fit. Exact up to
    /// O(h²) where the start parameters set exactly the named states.
    pub fn perturbation_model(
        &self,
        op: &OperatingPoint,
        step: f64,
        starts: &[Parameter],
    ) -> Result<Continuous, String> {
        let n = self.states.len();
        let h_of = |x: f64| (1e-6 * x.abs()).max(1e-7);
        let mut phi = DMatrix::zeros(n, n);
        for j in 0..starts.len() {
            let h = h_of(op.x[j]);
            let mut ends = Vec::new();
            for sign in [1.0, -1.0] {
                let mut moved: Vec<Parameter> = starts
                    .iter()
                    .zip(op.x.iter())
                    .map(|(p, x)| Parameter {
                        value: *x,
                        ..p.clone()
                    })
                    .collect();
                moved[j].value = op.x[j] + sign * h;
                ends.push(self.one_step(&moved, op.u, 0.0, step)?);
            }
            phi.set_column(j, &((&ends[0] - &ends[1]) / (2.0 * h)));
        }
        let inputs = if self.disturbance.is_some() { 2 } else { 1 };
        let mut gammas = DMatrix::zeros(n, inputs + 1);
        let hu = h_of(op.u);
        let up = self.one_step(&[], op.u + hu, 0.0, step)?;
        let down = self.one_step(&[], op.u - hu, 0.0, step)?;
        gammas.set_column(0, &((up - down) / (2.0 * hu)));
        if inputs == 2 {
            let hd = 1e-7;
            let up = self.one_step(&[], op.u, hd, step)?;
            let down = self.one_step(&[], op.u, -hd, step)?;
            gammas.set_column(1, &((up - down) / (2.0 * hd)));
        }
        let drift = self.one_step(&[], op.u, 0.0, step)? - &op.x;
        gammas.set_column(inputs, &drift);
        identify::continuous(&phi, &gammas, step)
            .map_err(|e| {
                format!(
                    "{}: --state-start: {e} (check that each named parameter sets the start value of its state)",
                    self.shown()
                )
            })
    }
}
