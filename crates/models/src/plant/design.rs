//! The `kind = "plant"` design: `[plant]` (A, B, x0, internal_step) and `[disturbance]`.

use crate::design::{ExperimentSection, ModelDesign};
use fsmc_control::{LinearPlant, Sinusoid};
use nalgebra::{DMatrix, DVector};
use serde::de::IgnoredAny;
use serde::{Deserialize, Serialize};

/// A linear plant FMU's design file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantDesign {
    /// The `kind` key (its value chose this type; written back by [`DesignFile`]).
    #[serde(default, skip_serializing)]
    pub kind: IgnoredAny,
    /// The FMU's modelIdentifier (and binary name); default: "Plant".
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model_identifier: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    #[serde(default, skip_serializing_if = "PlantSection::is_empty")]
    pub plant: PlantSection,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub disturbance: Option<DisturbanceSection>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub experiment: Option<ExperimentSection>,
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

    /// The plant's order (rows of A).
    pub fn order(&self) -> usize {
        self.A.len()
    }

    pub(crate) fn matrices(&self) -> Result<(DMatrix<f64>, DVector<f64>), (String, String)> {
        let n = self.A.len();
        if n == 0 {
            return Err((
                "plant.A".into(),
                "is empty: the plant needs at least one state".into(),
            ));
        }
        for (i, row) in self.A.iter().enumerate() {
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
        if self.B.len() != n {
            return Err((
                "plant.B".into(),
                format!("has {} entries, expected {n}", self.B.len()),
            ));
        }
        let flat: Vec<f64> = self.A.iter().flatten().copied().collect();
        Ok((
            DMatrix::from_row_slice(n, n, &flat),
            DVector::from_column_slice(&self.B),
        ))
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

impl PlantDesign {
    /// The plant (kind = "plant").
    pub fn linear_plant(&self) -> Result<LinearPlant, (String, String)> {
        let (a, b) = self.plant.matrices()?;
        let n = self.plant.order();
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
}

impl ModelDesign for PlantDesign {
    type Model = super::PlantModel;
    const DEFAULT_IDENTIFIER: &'static str = "Plant";
    const SECTIONS: &'static [&'static str] = &["plant", "disturbance"];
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
        format!(
            "Linear plant dx/dt = A x + B (u + d), {} states",
            self.plant.order()
        )
    }
    fn check(&self) -> Result<(), (String, String)> {
        self.linear_plant().map(|_| ())
    }
    fn build(&self) -> Result<Self::Model, (String, String)> {
        Ok(super::PlantModel::new(&self.linear_plant()?))
    }
}
