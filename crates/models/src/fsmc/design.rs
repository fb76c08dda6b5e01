//! The `kind = "fsmc"` design: the plant it controls (`[plant]`) and `[controller]`.

use super::DEFAULT_SAMPLE_PERIOD;
use crate::design::{ExperimentSection, ModelDesign};
use crate::plant::design::PlantSection;
use fsmc_control::{
    BaselineGains, Design, Gains, IntegralAction, IntegralFsmc, Law, PredictorGains,
};
use nalgebra::RowDVector;
use serde::de::IgnoredAny;
use serde::{Deserialize, Serialize};

pub use super::parameters::ControllerSection;

/// An FSMC controller FMU's design file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FsmcDesign {
    /// The `kind` key (its value chose this type; written back by [`DesignFile`]).
    #[serde(default, skip_serializing)]
    pub kind: IgnoredAny,
    /// The FMU's modelIdentifier (and binary name); default: "FSMC".
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model_identifier: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// The plant the controller is designed for (A and B).
    #[serde(default, skip_serializing_if = "PlantSection::is_empty")]
    pub plant: PlantSection,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub controller: Option<ControllerSection>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub experiment: Option<ExperimentSection>,
}

impl FsmcDesign {
    /// The plant's order.
    pub fn order(&self) -> usize {
        self.plant.order()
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
        let (a, b) = self.plant.matrices()?;
        if c.C.len() != self.plant.order() {
            return Err((
                "controller.C".into(),
                format!(
                    "has {} entries, expected {} (the order of A)",
                    c.C.len(),
                    self.plant.order()
                ),
            ));
        }
        Design::new(a, b, RowDVector::from_row_slice(&c.C), gains, c.u0).map_err(|e| {
            let field = match &e {
                fsmc_control::DesignError::NonPositiveGain { name, .. } => {
                    format!("controller.{name}")
                }
                fsmc_control::DesignError::NotFinite { field } => field.clone(),
                fsmc_control::DesignError::ZeroCB { .. }
                | fsmc_control::DesignError::CbOutOfRange { .. }
                | fsmc_control::DesignError::NonMinimumPhase { .. }
                | fsmc_control::DesignError::ZerosNotComputed { .. } => "controller.C".into(),
                fsmc_control::DesignError::NotControllable { .. } => "plant.A, plant.B".into(),
                fsmc_control::DesignError::Overflow { .. } => "plant.A, controller.C".into(),
                fsmc_control::DesignError::NotFiniteAtSetPoint { .. } => "controller".into(),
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

    /// The integral action of the `fsmc` law, checked on the augmented design.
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

    /// The predictor of `implicit_fsmc`: the design's values, else the defaults.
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

    /// The controller's actuator limits `(u_min, u_max)`, unlimited (±∞) where not given.
    pub fn controller_limits(&self) -> Result<(f64, f64), (String, String)> {
        let c = self.controller.as_ref();
        let lo = c.and_then(|c| c.u_min).unwrap_or(f64::NEG_INFINITY);
        let hi = c.and_then(|c| c.u_max).unwrap_or(f64::INFINITY);
        fsmc_control::fsmc::check_limits(lo, hi).map_err(|e| ("controller.u_min".into(), e))?;
        let u0 = c.map_or(0.0, |c| c.u0);
        fsmc_control::fsmc::check_u0_within(u0, lo, hi).map_err(|e| ("controller.u0".into(), e))?;
        Ok((lo, hi))
    }
}

impl ModelDesign for FsmcDesign {
    type Model = super::FsmcModel;
    const DEFAULT_IDENTIFIER: &'static str = "FSMC";
    const SECTIONS: &'static [&'static str] = &["plant", "controller"];
    fn about(version: fsmc_fmi_slave::FmiVersion) -> String {
        super::about(version)
    }

    fn model_identifier(&self) -> Option<&str> {
        self.model_identifier.as_deref()
    }
    fn description(&self) -> Option<&str> {
        self.description.as_deref()
    }
    fn experiment(&self) -> Option<&ExperimentSection> {
        self.experiment.as_ref()
    }
    fn default_description(&self) -> String {
        format!(
            "Filtered sliding mode controller for a {}-state plant",
            self.order()
        )
    }
    fn check(&self) -> Result<(), (String, String)> {
        self.controller_design()?;
        self.controller_law()?;
        self.controller_limits()?;
        self.controller_predictor()?;
        self.controller_integral()?;
        Ok(())
    }
    fn check_with_experiment(&self) -> Result<(), (String, String)> {
        self.sample_period_check().map(|_| ())
    }
    fn warnings(&self) -> Vec<String> {
        self.sample_period_check()
            .ok()
            .flatten()
            .into_iter()
            .collect()
    }
    fn build(&self) -> Result<Self::Model, (String, String)> {
        let d = self.controller_design()?;
        let (law, gains) = self.controller_law()?;
        let limits = self.controller_limits()?;
        let predictor = self.controller_predictor()?;
        let integral = self.controller_integral()?;
        Ok(
            super::FsmcModel::with_options(&d, law, &gains, limits, self.sample_period())
                .with_predictor(predictor)
                .with_integral(integral),
        )
    }
}
