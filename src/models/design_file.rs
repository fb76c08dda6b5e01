//! The TOML design files of `fmu/` (and of users), and their checks. The exporter writes the
//! normalised file to `resources/design.toml`; the FMU binary reads it back at instantiation.

use crate::control::{
    BaselineGains, Design, Gains, IntegralAction, IntegralFsmc, Law, LinearPlant, PredictorGains,
    Sinusoid,
};
use crate::models::fsmc::DEFAULT_SAMPLE_PERIOD;
use nalgebra::{DMatrix, DVector, RowDVector};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Which FMU a design file describes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Kind {
    /// The FSMC controller.
    Fsmc,
    /// The linear plant `ẋ = Ax + B(u + d)`.
    Plant,
    /// The REMUS 100 steering (sway–yaw–heading) plant, `[remus]` section.
    Remus,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DesignFile {
    pub kind: Kind,
    /// The FMU's modelIdentifier (and binary name); defaults to "FSMC" or "Plant".
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model_identifier: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// Required for `fsmc` and `plant`; absent for `remus`.
    #[serde(default, skip_serializing_if = "PlantSection::is_empty")]
    pub plant: PlantSection,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub controller: Option<ControllerSection>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub disturbance: Option<DisturbanceSection>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub experiment: Option<ExperimentSection>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub remus: Option<RemusSection>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub struct PlantSection {
    /// n×n, as rows.
    pub A: Vec<Vec<f64>>,
    /// n entries.
    pub B: Vec<f64>,
    /// Initial state (plant FMU); zeros when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x0: Option<Vec<f64>>,
    /// Upper bound for the plant's internal RK4 step, seconds.
    #[serde(default = "default_internal_step")]
    pub internal_step: f64,
}

/// 1 ms, the shipped Plant's value: `LinearPlant::substeps` shortens the substep further for
/// a fast `A` or disturbance (tests/plant_accuracy.rs).
fn default_internal_step() -> f64 {
    1e-3
}

impl Default for PlantSection {
    fn default() -> Self {
        PlantSection {
            A: Vec::new(),
            B: Vec::new(),
            x0: None,
            internal_step: default_internal_step(),
        }
    }
}

impl PlantSection {
    /// No `[plant]` section was given.
    pub fn is_empty(&self) -> bool {
        *self == PlantSection::default()
    }
}

/// The REMUS 100 steering plant (`kind = "remus"`): Prestero's coefficients are built in, the
/// section sets the operating point, the actuator and the disturbances. Angles in rad.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub struct RemusSection {
    /// Surge speed, m/s.
    #[serde(default = "remus_default::surge_speed")]
    pub U: f64,
    #[serde(default)]
    pub v0: f64,
    #[serde(default)]
    pub r0: f64,
    #[serde(default)]
    pub psi0: f64,
    #[serde(default = "remus_default::rudder_limit")]
    pub rudder_limit: f64,
    #[serde(default = "remus_default::rate_limit")]
    pub rate_limit: f64,
    #[serde(default = "remus_default::internal_step")]
    pub internal_step: f64,
    /// External sway force, N.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sway_force: Option<LoadSection>,
    /// External yaw moment, N·m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub yaw_moment: Option<LoadSection>,
}

/// `constant + amplitude · sin(frequency · t + phase)`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoadSection {
    #[serde(default)]
    pub constant: f64,
    #[serde(default)]
    pub amplitude: f64,
    #[serde(default)]
    pub frequency: f64,
    #[serde(default)]
    pub phase: f64,
}

mod remus_default {
    use crate::control::remus::SteeringParameters as P;
    pub fn surge_speed() -> f64 {
        P::DEFAULT.surge_speed
    }
    pub fn rudder_limit() -> f64 {
        P::DEFAULT.rudder_limit
    }
    pub fn rate_limit() -> f64 {
        P::DEFAULT.rate_limit
    }
    pub fn internal_step() -> f64 {
        P::DEFAULT.internal_step
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub struct ControllerSection {
    /// The surface row vector, n entries.
    pub C: Vec<f64>,
    #[serde(default = "paper::lambda")]
    pub lambda: f64,
    #[serde(default = "paper::gamma")]
    pub gamma: f64,
    #[serde(default = "paper::delta")]
    pub delta: f64,
    #[serde(default = "paper::beta")]
    pub beta: f64,
    #[serde(default = "paper::rho")]
    pub rho: f64,
    #[serde(default = "paper::epsilon")]
    pub epsilon: f64,
    #[serde(default)]
    pub u0: f64,
    /// The default of the FMU's `law` parameter: "fsmc" (default), "smc", "boundary_layer"
    /// or "super_twisting".
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub law: Option<String>,
    /// Baseline gains (defaults: k = 2, delta_c = 1.5, phi = 0.05, sta_L = 5).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub k: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub delta_c: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phi: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sta_L: Option<f64>,
    /// Actuator limits: `u` is clamped to `[u_min, u_max]` and not integrated beyond them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub u_min: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub u_max: Option<f64>,
    /// The controller's own sample period in s (docs/sample-clock.md); 0: every
    /// communication step is one sample. Default: the `[experiment] step`, else 1 ms.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sample_period: Option<f64>,
    /// `implicit_fsmc`: the disturbance predictor's observer bandwidth, rad/s (default 80).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub predictor_bandwidth: Option<f64>,
    /// `implicit_fsmc`: the bound on the predicted disturbance's rate, per s (default 10;
    /// `inf`: none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub d_rate_max: Option<f64>,
    /// Integral action of the `fsmc` law: the state whose error is integrated (1-based);
    /// absent: none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub integral_state: Option<usize>,
    /// The coefficient of the integral in `z` (with `integral_state`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub integral_gain: Option<f64>,
    /// The bound on the integrand (with `integral_state`; default: none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub integral_limit: Option<f64>,
}

mod paper {
    use crate::control::Gains;
    pub fn lambda() -> f64 {
        Gains::PAPER.lambda
    }
    pub fn gamma() -> f64 {
        Gains::PAPER.gamma
    }
    pub fn delta() -> f64 {
        Gains::PAPER.delta
    }
    pub fn beta() -> f64 {
        Gains::PAPER.beta
    }
    pub fn rho() -> f64 {
        Gains::PAPER.rho
    }
    pub fn epsilon() -> f64 {
        Gains::PAPER.epsilon
    }
}

/// `d(t) = amplitude · sin(frequency · t + phase)`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DisturbanceSection {
    #[serde(default)]
    pub amplitude: f64,
    #[serde(default)]
    pub frequency: f64,
    #[serde(default)]
    pub phase: f64,
}

/// `<DefaultExperiment>`
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExperimentSection {
    #[serde(default)]
    pub start: f64,
    pub stop: f64,
    pub step: f64,
}

/// A design file that failed to load or check: says which file and which field.
#[derive(Clone, Debug, PartialEq)]
pub struct DesignFileError {
    pub file: String,
    pub field: String,
    pub reason: String,
}

impl std::fmt::Display for DesignFileError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.field.is_empty() {
            write!(f, "{}: {}", self.file, self.reason)
        } else {
            write!(f, "{}: {}: {}", self.file, self.field, self.reason)
        }
    }
}

impl std::error::Error for DesignFileError {}

impl DesignFile {
    /// Reads and checks a design file.
    pub fn load(path: &Path) -> Result<DesignFile, DesignFileError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| DesignFileError {
            file: file.clone(),
            field: String::new(),
            reason: format!("cannot read: {e}"),
        })?;
        DesignFile::parse(&text, &file)
    }

    /// Parses and checks design text; `file` names it in errors.
    pub fn parse(text: &str, file: &str) -> Result<DesignFile, DesignFileError> {
        let design: DesignFile = toml::from_str(text).map_err(|e| DesignFileError {
            file: file.to_string(),
            field: String::new(),
            reason: e.to_string().trim_end().to_string(),
        })?;
        design.check().map_err(|(field, reason)| DesignFileError {
            file: file.to_string(),
            field,
            reason,
        })?;
        Ok(design)
    }

    /// The normalised TOML that goes into `resources/design.toml`.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a design file serialises")
    }

    pub fn model_identifier(&self) -> String {
        self.model_identifier
            .clone()
            .unwrap_or_else(|| match self.kind {
                Kind::Fsmc => "FSMC".to_string(),
                Kind::Plant => "Plant".to_string(),
                Kind::Remus => "RemusSteering".to_string(),
            })
    }

    pub fn order(&self) -> usize {
        self.plant.A.len()
    }

    /// The controller design (kind = "fsmc").
    pub fn controller_design(&self) -> Result<Design, (String, String)> {
        let c = self.controller.as_ref().ok_or_else(|| {
            (
                "[controller]".to_string(),
                "missing: an fsmc design needs C and the gains".to_string(),
            )
        })?;
        let gains = Gains {
            lambda: c.lambda,
            gamma: c.gamma,
            delta: c.delta,
            beta: c.beta,
            rho: c.rho,
            epsilon: c.epsilon,
        };
        let (a, b) = self.plant_matrices()?;
        if c.C.len() != self.order() {
            return Err((
                "controller.C".into(),
                format!(
                    "has {} entries, expected {} (the order of A)",
                    c.C.len(),
                    self.order()
                ),
            ));
        }
        Design::new(a, b, RowDVector::from_row_slice(&c.C), gains, c.u0).map_err(|e| {
            let field = match &e {
                crate::control::DesignError::NonPositiveGain { name, .. } => {
                    format!("controller.{name}")
                }
                crate::control::DesignError::NotFinite { field } => field.clone(),
                crate::control::DesignError::ZeroCB { .. }
                | crate::control::DesignError::CbOutOfRange { .. }
                | crate::control::DesignError::NonMinimumPhase { .. }
                | crate::control::DesignError::ZerosNotComputed { .. } => "controller.C".into(),
                crate::control::DesignError::NotControllable { .. } => "plant.A, plant.B".into(),
                crate::control::DesignError::Overflow { .. } => "plant.A, controller.C".into(),
                crate::control::DesignError::NotFiniteAtSetPoint { .. } => "controller".into(),
                _ => String::new(),
            };
            (field, e.to_string())
        })
    }

    /// The default law and the baseline gains (kind = "fsmc").
    pub fn controller_law(&self) -> Result<(Law, BaselineGains), (String, String)> {
        let Some(c) = self.controller.as_ref() else {
            return Ok((Law::Fsmc, BaselineGains::DEFAULT));
        };
        let law = match &c.law {
            None => Law::Fsmc,
            Some(name) => Law::from_name(name).ok_or_else(|| {
                (
                    "controller.law".to_string(),
                    format!("\"{name}\" is not a law ({})", Law::names()),
                )
            })?,
        };
        let d = BaselineGains::DEFAULT;
        let gains = BaselineGains {
            k: c.k.unwrap_or(d.k),
            delta_c: c.delta_c.unwrap_or(d.delta_c),
            phi: c.phi.unwrap_or(d.phi),
            sta_l: c.sta_L.unwrap_or(d.sta_l),
        };
        gains.validate().map_err(|e| {
            let name = e.split(' ').next().unwrap_or_default().to_string();
            (format!("controller.{name}"), e)
        })?;
        Ok((law, gains))
    }

    /// The integral action of the `fsmc` law (kind = "fsmc"), checked on the augmented design.
    pub fn controller_integral(&self) -> Result<Option<IntegralAction>, (String, String)> {
        let Some(c) = self.controller.as_ref() else {
            return Ok(None);
        };
        let Some(state) = c.integral_state else {
            if c.integral_gain.is_some() || c.integral_limit.is_some() {
                return Err((
                    "controller.integral_state".into(),
                    "missing: integral_gain and integral_limit need it".into(),
                ));
            }
            return Ok(None);
        };
        let gain = c.integral_gain.ok_or_else(|| {
            (
                "controller.integral_gain".to_string(),
                "missing: integral_state needs it".to_string(),
            )
        })?;
        if state == 0 {
            return Err((
                "controller.integral_state".into(),
                "0: states are numbered from 1".into(),
            ));
        }
        let action = IntegralAction {
            state: state - 1,
            gain,
            limit: c.integral_limit.unwrap_or(f64::INFINITY),
        };
        let design = self.controller_design()?;
        IntegralFsmc::new(&design, action).map_err(|e| {
            let field = e.split(' ').next().unwrap_or_default();
            let field = if field.starts_with("integral_") {
                format!("controller.{field}")
            } else {
                "controller.integral_gain".into()
            };
            (field, e)
        })?;
        Ok(Some(action))
    }

    /// The predictor of `implicit_fsmc` (kind = "fsmc"): the design's values, else the
    /// defaults.
    pub fn controller_predictor(&self) -> Result<PredictorGains, (String, String)> {
        let d = PredictorGains::DEFAULT;
        let c = self.controller.as_ref();
        let gains = PredictorGains {
            bandwidth: c.and_then(|c| c.predictor_bandwidth).unwrap_or(d.bandwidth),
            rate_max: c.and_then(|c| c.d_rate_max).unwrap_or(d.rate_max),
        };
        gains.validate().map_err(|e| {
            let name = e.split(' ').next().unwrap_or_default().to_string();
            (format!("controller.{name}"), e)
        })?;
        Ok(gains)
    }

    /// The controller's sample period (kind = "fsmc"): `controller.sample_period`, else the
    /// `[experiment] step` (a design that names only an experiment step keeps the period it
    /// is checked against), else [`DEFAULT_SAMPLE_PERIOD`].
    pub fn sample_period(&self) -> f64 {
        self.controller
            .as_ref()
            .and_then(|c| c.sample_period)
            .or(self.experiment.as_ref().map(|e| e.step))
            .unwrap_or(DEFAULT_SAMPLE_PERIOD)
    }

    /// The estimator's sample period check (kind = "fsmc", law fsmc): `Err` at
    /// `Ts·(β + |CB|ρ/ε) ≥ 2` with the field it concerns, `Ok(Some(warning))` at `≥ 1`. With
    /// `sample_period = 0` the communication step is the sample period: the
    /// `[experiment] step` is checked, if there is one.
    pub fn sample_period_check(&self) -> Result<Option<String>, (String, String)> {
        let ts = self.sample_period();
        let field = if self
            .controller
            .as_ref()
            .and_then(|c| c.sample_period)
            .is_some()
        {
            "controller.sample_period"
        } else {
            "experiment.step"
        };
        if !(ts.is_finite() && ts >= 0.0) {
            return Err((
                field.into(),
                format!(
                    "{ts} must be a positive number of seconds, or 0 (every communication step is one sample)"
                ),
            ));
        }
        let (ts, field) = match (ts, &self.experiment) {
            (0.0, Some(e)) => (e.step, "experiment.step"),
            (0.0, None) => return Ok(None),
            _ => (ts, field),
        };
        if !self.controller_law()?.0.has_estimator() {
            return Ok(None);
        }
        let design = self.controller_design()?;
        match design.check_sample_period(ts) {
            Err(e) => Err((field.into(), e.to_string())),
            Ok(warning) => Ok(warning.map(|w| format!("{field}: {w}"))),
        }
    }

    /// Findings worth a warning that do not stop an export (printed by `fsmc export`).
    pub fn warnings(&self) -> Vec<String> {
        match self.kind {
            Kind::Fsmc => self
                .sample_period_check()
                .ok()
                .flatten()
                .into_iter()
                .collect(),
            Kind::Plant | Kind::Remus => Vec::new(),
        }
    }

    /// The controller's actuator limits `(u_min, u_max)`, unlimited (±∞) where not given.
    pub fn controller_limits(&self) -> Result<(f64, f64), (String, String)> {
        let c = self.controller.as_ref();
        let lo = c.and_then(|c| c.u_min).unwrap_or(f64::NEG_INFINITY);
        let hi = c.and_then(|c| c.u_max).unwrap_or(f64::INFINITY);
        crate::control::fsmc::check_limits(lo, hi).map_err(|e| ("controller.u_min".into(), e))?;
        let u0 = c.map_or(0.0, |c| c.u0);
        crate::control::fsmc::check_u0_within(u0, lo, hi)
            .map_err(|e| ("controller.u0".into(), e))?;
        Ok((lo, hi))
    }

    /// The steering plant (kind = "remus").
    pub fn remus_parameters(
        &self,
    ) -> Result<crate::control::remus::SteeringParameters, (String, String)> {
        use crate::control::remus::{Load, SteeringParameters};
        let r = self.remus.as_ref().ok_or_else(|| {
            (
                "[remus]".to_string(),
                "missing: a remus design needs the [remus] section".to_string(),
            )
        })?;
        let load = |l: &Option<LoadSection>| {
            l.as_ref().map_or(Load::ZERO, |l| Load {
                constant: l.constant,
                sinusoid: Sinusoid {
                    amplitude: l.amplitude,
                    frequency: l.frequency,
                    phase: l.phase,
                },
            })
        };
        let p = SteeringParameters {
            surge_speed: r.U,
            x0: [r.v0, r.r0, r.psi0],
            rudder_limit: r.rudder_limit,
            rate_limit: r.rate_limit,
            sway_force: load(&r.sway_force),
            yaw_moment: load(&r.yaw_moment),
            internal_step: r.internal_step,
            ..SteeringParameters::DEFAULT
        };
        p.check().map_err(|e| ("remus".to_string(), e))?;
        Ok(p)
    }

    /// The plant (kind = "plant").
    pub fn linear_plant(&self) -> Result<LinearPlant, (String, String)> {
        let (a, b) = self.plant_matrices()?;
        let n = self.order();
        let x0 = self.plant.x0.clone().unwrap_or_else(|| vec![0.0; n]);
        if x0.len() != n {
            return Err((
                "plant.x0".into(),
                format!("has {} entries, expected {n}", x0.len()),
            ));
        }
        let d = self.disturbance.clone().unwrap_or(DisturbanceSection {
            amplitude: 0.0,
            frequency: 0.0,
            phase: 0.0,
        });
        let disturbance = Sinusoid {
            amplitude: d.amplitude,
            frequency: d.frequency,
            phase: d.phase,
        };
        LinearPlant::new(
            a,
            b,
            DVector::from_vec(x0),
            disturbance,
            self.plant.internal_step,
        )
        .map_err(|e| ("plant".into(), e.to_string()))
    }

    fn plant_matrices(&self) -> Result<(DMatrix<f64>, DVector<f64>), (String, String)> {
        let n = self.plant.A.len();
        if n == 0 {
            return Err((
                "plant.A".into(),
                "is empty: the plant needs at least one state".into(),
            ));
        }
        for (i, row) in self.plant.A.iter().enumerate() {
            if row.len() != n {
                return Err((
                    "plant.A".into(),
                    format!(
                        "row {} has {} entries, expected {n} (A must be square)",
                        i + 1,
                        row.len()
                    ),
                ));
            }
        }
        if self.plant.B.len() != n {
            return Err((
                "plant.B".into(),
                format!("has {} entries, expected {n}", self.plant.B.len()),
            ));
        }
        let flat: Vec<f64> = self.plant.A.iter().flatten().copied().collect();
        Ok((
            DMatrix::from_row_slice(n, n, &flat),
            DVector::from_column_slice(&self.plant.B),
        ))
    }

    /// Every check of the design, the estimator's limit at its sample period included.
    fn check(&self) -> Result<(), (String, String)> {
        let id = self.model_identifier();
        if id.is_empty()
            || !id
                .chars()
                .next()
                .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
            || !id.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
        {
            return Err((
                "model_identifier".into(),
                format!(
                    "{:?} must be a C identifier (letters, digits, _): FMI 2.0 uses it as the prefix of the C functions of a source FMU and as the name of the binary",
                    shortened(&id)
                ),
            ));
        }
        if id.len() > MAX_MODEL_IDENTIFIER {
            return Err((
                "model_identifier".into(),
                format!(
                    "{:?} has {} characters, more than {MAX_MODEL_IDENTIFIER}: it names the files binaries/<platform>/<id>.so|.dll|.dylib and <id>.fmu, whose names must stay within 255 bytes, and whose full path within the 260 characters of Windows hosts that unpack FMUs into their temporary directory",
                    shortened(&id),
                    id.len()
                ),
            ));
        }
        if let Some(description) = &self.description {
            check_xml_text(description).map_err(|reason| ("description".to_string(), reason))?;
        }
        match self.kind {
            Kind::Fsmc => {
                self.controller_design()?;
                self.controller_law()?;
                self.controller_limits()?;
                self.controller_predictor()?;
                self.controller_integral()?;
            }
            Kind::Plant => {
                self.linear_plant()?;
            }
            Kind::Remus => {
                self.remus_parameters()?;
            }
        }
        // Which sections each kind reads; any other one is a mistake worth reporting.
        let kind = format!("{:?}", self.kind).to_lowercase();
        for (present, section, kinds) in [
            (
                !self.plant.is_empty(),
                "[plant]",
                &[Kind::Fsmc, Kind::Plant][..],
            ),
            (self.controller.is_some(), "[controller]", &[Kind::Fsmc][..]),
            (
                self.disturbance.is_some(),
                "[disturbance]",
                &[Kind::Plant][..],
            ),
            (self.remus.is_some(), "[remus]", &[Kind::Remus][..]),
        ] {
            if present && !kinds.contains(&self.kind) {
                return Err((
                    section.into(),
                    format!("does not belong to a {kind} design"),
                ));
            }
        }
        if let Some(e) = &self.experiment {
            // Finite: they become the DefaultExperiment's xs:double attributes.
            let finite = e.start.is_finite() && e.stop.is_finite() && e.step.is_finite();
            if !(finite && e.step > 0.0 && e.stop > e.start) {
                return Err((
                    "experiment".into(),
                    "needs finite start < stop and a positive, finite step".into(),
                ));
            }
        }
        if self.kind == Kind::Fsmc {
            self.sample_period_check()?;
        }
        Ok(())
    }
}

/// The longest modelIdentifier accepted (see the message in [`DesignFile::check`]).
pub const MAX_MODEL_IDENTIFIER: usize = 64;

/// The first 40 characters of a long text, for messages.
fn shortened(text: &str) -> String {
    match text.char_indices().nth(40) {
        Some((at, _)) => format!("{}...", &text[..at]),
        None => text.to_string(),
    }
}

/// Refuses text an XML 1.0 document cannot carry (it goes into modelDescription.xml as an
/// attribute): control characters other than tab, line feed and carriage return, which are
/// not allowed even as character references, and U+FFFE/U+FFFF.
fn check_xml_text(text: &str) -> Result<(), String> {
    let bad = text.char_indices().find(|&(_, c)| {
        (c < ' ' && !matches!(c, '\t' | '\n' | '\r')) || matches!(c, '\u{FFFE}' | '\u{FFFF}')
    });
    match bad {
        None => Ok(()),
        Some((at, c)) => Err(format!(
            "contains the control character U+{:04X} at byte {at}, which XML 1.0 cannot carry (not even escaped): remove it",
            u32::from(c)
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const FSMC: &str = r#"
kind = "fsmc"
[plant]
A = [[2.0, 0.0], [1.0, 0.0]]
B = [1.0, 0.0]
[controller]
C = [1.0, 1.0]
"#;

    #[test]
    fn defaults_are_the_paper_gains() {
        let d = DesignFile::parse(FSMC, "x.toml").unwrap();
        assert_eq!(d.controller_design().unwrap(), Design::paper_example());
        // The normalised form round-trips.
        assert_eq!(DesignFile::parse(&d.to_toml(), "y").unwrap(), d);
    }

    #[test]
    fn law_and_baseline_gains() {
        let d = DesignFile::parse(FSMC, "x.toml").unwrap();
        assert_eq!(
            d.controller_law().unwrap(),
            (Law::Fsmc, BaselineGains::DEFAULT)
        );
        assert!(!d.to_toml().contains("law"), "{}", d.to_toml());
        let smc = FSMC.replace("C = [1.0, 1.0]", "C = [1.0, 1.0]\nlaw = \"smc\"\nphi = 0.1");
        let d = DesignFile::parse(&smc, "x.toml").unwrap();
        let (law, gains) = d.controller_law().unwrap();
        assert_eq!((law, gains.phi, gains.k), (Law::Smc, 0.1, 2.0));
        assert_eq!(DesignFile::parse(&d.to_toml(), "y").unwrap(), d);
        let bad = FSMC.replace("C = [1.0, 1.0]", "C = [1.0, 1.0]\nlaw = \"pid\"");
        assert_eq!(
            DesignFile::parse(&bad, "x").unwrap_err().field,
            "controller.law"
        );
        let bad = FSMC.replace("C = [1.0, 1.0]", "C = [1.0, 1.0]\nsta_L = 0.0");
        assert_eq!(
            DesignFile::parse(&bad, "x").unwrap_err().field,
            "controller.sta_L"
        );
    }

    #[test]
    fn sample_period_defaults_and_checks() {
        let with = |line: &str, experiment: &str| {
            let text = FSMC.replace("C = [1.0, 1.0]", &format!("C = [1.0, 1.0]\n{line}"));
            DesignFile::parse(&format!("{text}\n{experiment}"), "x.toml")
        };
        let step = |h: f64| format!("[experiment]\nstop = 10.0\nstep = {h}\n");
        // Neither given: 1 ms; only an experiment step: that step.
        assert_eq!(with("", "").unwrap().sample_period(), 1e-3);
        assert_eq!(with("", &step(0.005)).unwrap().sample_period(), 0.005);
        // Given: the experiment's step (50 ms here) is the host's business.
        let d = with("sample_period = 0.002", &step(0.05)).unwrap();
        assert_eq!(d.sample_period(), 0.002);
        assert!(d.warnings().is_empty());
        assert_eq!(DesignFile::parse(&d.to_toml(), "y").unwrap(), d);
        // 20 ms: Ts*a = 2.048, refused naming every value; 15 ms: 1.536, a warning.
        let e = with("sample_period = 0.02", "").unwrap_err();
        assert_eq!(e.field, "controller.sample_period");
        assert!(
            e.reason.contains("0.02*(100 + 1*1.2/0.5) = 2.048 >= 2")
                && e.reason.contains("diverges"),
            "{e}"
        );
        let d = with("sample_period = 0.015", "").unwrap();
        let w = d.warnings();
        assert!(
            w.len() == 1 && w[0].contains("= 1.536 >= 1") && w[0].contains("oscillates"),
            "{w:?}"
        );
        // The baseline laws have no estimator.
        assert!(with("sample_period = 0.02\nlaw = \"smc\"", "").is_ok());
        for bad in ["-0.001", "nan", "inf"] {
            let e = with(&format!("sample_period = {bad}"), "").unwrap_err();
            assert_eq!(e.field, "controller.sample_period", "{bad}: {e}");
        }
        // 0: every communication step is one sample, so the experiment's step is checked.
        assert!(with("sample_period = 0.0", "").is_ok());
        let e = with("sample_period = 0.0", &step(0.05)).unwrap_err();
        assert_eq!(e.field, "experiment.step");
    }

    #[test]
    fn errors_name_file_and_field() {
        let bad = FSMC.replace("C = [1.0, 1.0]", "C = [0.0, 1.0]");
        let e = DesignFile::parse(&bad, "my.toml").unwrap_err();
        assert_eq!(e.file, "my.toml");
        assert_eq!(e.field, "controller.C");
        assert!(e.reason.contains("C*B"), "{e}");

        let bad = FSMC.replace("C = [1.0, 1.0]", "C = [1.0, 1.0]\nepsilon = -0.5");
        let e = DesignFile::parse(&bad, "my.toml").unwrap_err();
        assert_eq!(e.field, "controller.epsilon");

        let bad = FSMC.replace("B = [1.0, 0.0]", "B = [1.0]");
        let e = DesignFile::parse(&bad, "my.toml").unwrap_err();
        assert_eq!(e.field, "plant.B");

        let bad = FSMC.replace("kind = \"fsmc\"", "kind = \"pid\"");
        let e = DesignFile::parse(&bad, "my.toml").unwrap_err();
        assert!(
            e.to_string().starts_with("my.toml: ") && e.reason.contains("kind"),
            "{e}"
        );

        let bad = format!("{FSMC}\n[experiment]\nstop = inf\nstep = 0.001\n");
        let e = DesignFile::parse(&bad, "my.toml").unwrap_err();
        assert_eq!(e.field, "experiment");
        assert!(e.reason.contains("finite"), "{e}");

        let bad = format!("description = \"a\\u0001b\"\n{FSMC}");
        let e = DesignFile::parse(&bad, "my.toml").unwrap_err();
        assert_eq!(e.field, "description");
        assert!(e.reason.contains("U+0001 at byte 1"), "{e}");
        let fine = format!("description = \"tab\\tand\\nlines\"\n{FSMC}");
        DesignFile::parse(&fine, "my.toml").unwrap();

        let long = "M".repeat(300);
        let bad = format!("model_identifier = \"{long}\"\n{FSMC}");
        let e = DesignFile::parse(&bad, "my.toml").unwrap_err();
        assert_eq!(e.field, "model_identifier");
        assert!(
            e.reason.contains("300 characters, more than 64") && e.reason.len() < 500,
            "{e}"
        );
        let edge = format!("model_identifier = \"{}\"\n{FSMC}", "M".repeat(64));
        DesignFile::parse(&edge, "my.toml").unwrap();
        let bad = format!("model_identifier = \"a-b\"\n{FSMC}");
        let e = DesignFile::parse(&bad, "my.toml").unwrap_err();
        assert!(e.reason.contains("C identifier"), "{e}");

        let bad = format!("{FSMC}\n[experiment]\nstop = 10.0\nstep = 0.05\n");
        let e = DesignFile::parse(&bad, "my.toml").unwrap_err();
        assert_eq!(e.field, "experiment.step");
        assert!(e.reason.contains("diverges"), "{e}");
    }
}
