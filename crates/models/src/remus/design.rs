//! The `kind = "remus"` design: the `[remus]` section of the REMUS 100 steering plant.

use crate::design::{ExperimentSection, ModelDesign};
use fsmc_control::Sinusoid;
use serde::de::IgnoredAny;
use serde::{Deserialize, Serialize};

/// A REMUS 100 steering plant FMU's design file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RemusDesign {
    /// The `kind` key (its value chose this type; written back by [`DesignFile`]).
    #[serde(default, skip_serializing)]
    pub kind: IgnoredAny,
    /// The FMU's modelIdentifier (and binary name); default: "RemusSteering".
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model_identifier: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub experiment: Option<ExperimentSection>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub remus: Option<RemusSection>,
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
    use fsmc_control::remus::SteeringParameters as P;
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

impl RemusDesign {
    /// The steering plant (kind = "remus").
    pub fn remus_parameters(
        &self,
    ) -> Result<fsmc_control::remus::SteeringParameters, (String, String)> {
        use fsmc_control::remus::{Load, SteeringParameters};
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
}

impl ModelDesign for RemusDesign {
    type Model = super::RemusModel;
    const DEFAULT_IDENTIFIER: &'static str = "RemusSteering";
    const SECTIONS: &'static [&'static str] = &["remus"];
    fn about(_: fsmc_fmi_slave::FmiVersion) -> String {
        super::ABOUT.to_string()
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
        "REMUS 100 AUV steering plant (sway, yaw rate, heading)".to_string()
    }
    fn check(&self) -> Result<(), (String, String)> {
        self.remus_parameters().map(|_| ())
    }
    fn build(&self) -> Result<Self::Model, (String, String)> {
        Ok(super::RemusModel::new(&self.remus_parameters()?))
    }
}
