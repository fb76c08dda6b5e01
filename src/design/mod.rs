//! `fsmc design`: from a plant FMU (or matrices) to a design file with the reasons for every
//! number, the exported controller FMU, and a verification run of that FMU against the same
//! plant FMU (docs/design.md).
//!
//! The maths (identification fit, matrix logarithm, surface, gains) is in
//! [`fsmc_control::synthesis`] and knows matrices only; this module runs the experiments on
//! the FMU ([`plant_fmu`]), writes the file ([`design_text`]) and verifies ([`verify`]).

pub mod cli;
pub mod design_text;
pub mod plant_fmu;
pub mod verify;

use fsmc_control::numbers::readable;
use fsmc_control::synthesis::gains::{self, DisturbanceBounds, Spec};
use fsmc_control::synthesis::identify::Continuous;
use fsmc_control::synthesis::{Synthesis, readable_list, synthesise};
use nalgebra::{Complex, DMatrix, DVector};
use std::fmt;

/// Why `fsmc design` stopped: a refused input (no design, exit status 2) or a design whose
/// verification did not meet the specification (exit status 1).
#[derive(Debug, Clone, PartialEq)]
pub enum DesignFailure {
    Refused(String),
    NotMet(String),
}

impl DesignFailure {
    /// The process exit status.
    pub fn exit_status(&self) -> u8 {
        match self {
            DesignFailure::Refused(_) => 2,
            DesignFailure::NotMet(_) => 1,
        }
    }
}

impl fmt::Display for DesignFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DesignFailure::Refused(m) | DesignFailure::NotMet(m) => f.write_str(m),
        }
    }
}

impl From<String> for DesignFailure {
    fn from(message: String) -> Self {
        DesignFailure::Refused(message)
    }
}

/// Where the plant model came from, for the design file's comments.
#[derive(Clone, Debug)]
pub enum ModelSource {
    /// Given as matrices (`--A`, `--B`).
    Matrices,
    /// Identified through FMI.
    Identified(Box<IdentifiedSummary>),
}

/// The numbers of an identification a reader of the design file needs to trust it.
#[derive(Clone, Debug)]
pub struct IdentifiedSummary {
    pub plant: String,
    pub states: Vec<String>,
    pub input: String,
    pub disturbance: Option<String>,
    pub parameters: Vec<(String, f64)>,
    pub x_op: Vec<f64>,
    pub u_op: f64,
    pub step: f64,
    pub amplitude: f64,
    pub residual: f64,
    pub condition: f64,
    pub difference: f64,
    pub amplitudes_tried: usize,
    pub steps: usize,
    /// `k` with `B_d ≈ k B`, and the unmatched part.
    pub matching: Option<(f64, f64)>,
    pub drift: Vec<f64>,
    /// The difference to the start-value perturbation model (`--state-start`), if it ran.
    pub perturbation: Option<f64>,
}

/// The design: the model it was made for and the synthesis.
#[derive(Clone, Debug)]
pub struct Designed {
    pub a: DMatrix<f64>,
    pub b: DVector<f64>,
    pub source: ModelSource,
    pub spec: Spec,
    pub synthesis: Synthesis,
    pub eigenvalues: Vec<Complex<f64>>,
    pub warnings: Vec<String>,
}

/// The disturbance bounds in the plant's disturbance units: `D ≥ |d|`, `R ≥ |ḋ|`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds {
    pub bound: f64,
    pub rate_bound: f64,
}

/// What the user asks of the synthesis (the plant aside).
#[derive(Clone, Debug, Default)]
pub struct Specification {
    pub sample_period: f64,
    pub zeros: Option<Vec<Complex<f64>>>,
    pub lambda: Option<f64>,
    pub reaching_time: Option<f64>,
    pub bounds: Option<Bounds>,
    pub u_min: Option<f64>,
    pub u_max: Option<f64>,
    pub u_rate_limit: Option<f64>,
}

/// The surface and gains for `(A, B)`; `matching` is the disturbance input's `k`
/// (`B_d = kB`; 1 for matrices). Errors are phrased for the command line's flags.
pub fn design_for(
    a: DMatrix<f64>,
    b: DVector<f64>,
    u_op: f64,
    matching: f64,
    specification: &Specification,
    source: ModelSource,
) -> Result<Designed, DesignFailure> {
    let ts = specification.sample_period;
    if !(ts.is_finite() && ts > 0.0) {
        return Err(DesignFailure::Refused(format!(
            "--sample-period: {} must be a positive finite number of seconds",
            readable(ts)
        )));
    }
    let spec = Spec {
        sample_period: ts,
        zeros: specification.zeros.clone(),
        lambda: specification.lambda,
        reaching_time: specification.reaching_time,
        disturbance: specification.bounds.map(|b| DisturbanceBounds {
            bound: b.bound,
            rate_bound: b.rate_bound,
            matching,
        }),
        u_op,
        u_min: specification.u_min,
        u_max: specification.u_max,
        u_rate_limit: specification.u_rate_limit,
    };
    let synthesis = synthesise(&a, &b, &spec).map_err(|e| {
        use fsmc_control::synthesis::SynthesisError as E;
        use gains::SpecEntry as S;
        let flag = match &e {
            E::Surface(s) if s.is_about_zeros() => Some("--zeros"),
            E::Surface(_) => None,
            E::Gains(g) => g.entry().map(|entry| match entry {
                S::SamplePeriod => "--sample-period",
                S::Zeros => "--zeros",
                S::Lambda => "--lambda",
                S::ReachingTime => "--reaching-time",
                S::DisturbanceBounds => "--disturbance-bound/--disturbance-rate-bound",
                S::InputLimits => "--u-min/--u-max",
                S::RateLimit => "--u-rate-limit",
            }),
        };
        DesignFailure::Refused(match flag {
            Some(flag) => format!("{flag}: {e}"),
            None => e.to_string(),
        })
    })?;
    let eigenvalues = fsmc_control::design::eigenvalues(a.clone()).unwrap_or_default();
    let mut warnings = Vec::new();
    if let Some(w) = &synthesis.surface.warning {
        warnings.push(w.clone());
    }
    Ok(Designed {
        a,
        b,
        source,
        spec,
        synthesis,
        eigenvalues,
        warnings,
    })
}

/// The model an identification gives, with the matching factor of the disturbance input and
/// a warning when it is not matched.
pub fn identified_model(model: &Continuous, disturbance: Option<&str>) -> (f64, Option<String>) {
    match (model.matching(), disturbance) {
        (Some(m), Some(name)) => (m.factor, m.warning(name)),
        _ => (1.0, None),
    }
}

/// Eigenvalues for people.
pub fn eigenvalue_text(values: &[Complex<f64>]) -> String {
    readable_list(values)
}
