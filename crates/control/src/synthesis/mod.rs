//! The design of an FSMC for a plant given as matrices (or identified by [`identify`]):
//! zeros → surface → gains, each value with the reason it has (docs/design.md). Matrices
//! only: the experiments on a plant FMU that feed [`identify`] live in `crate::design`.
//!
//! - [`linalg`]: the real matrix logarithm and the exponential;
//! - [`identify`]: least squares on sampled experiments, the continuous-time model, the
//!   amplitude search (the linearity test) and its refusals;
//! - [`surface`]: Ackermann's formula for sliding surfaces in the controller-Hessenberg basis;
//! - [`gains`]: the default zeros, the gains, the predicted residual.

pub mod gains;
pub mod identify;
pub mod linalg;
pub mod surface;

use fsmc_numbers::readable;
use gains::{Choice, GainError, Spec, Tuning};
use nalgebra::{Complex, DMatrix, DVector};
use std::fmt;
use surface::{Surface, SurfaceError};

/// A complete design: the zeros (with their reason), the surface and the gains.
#[derive(Clone, Debug, PartialEq)]
pub struct Synthesis {
    pub zeros: Choice<Vec<Complex<f64>>>,
    pub surface: Surface,
    pub tuning: Tuning,
}

/// Why a plant and a specification give no design.
#[derive(Clone, Debug, PartialEq)]
pub enum SynthesisError {
    Surface(SurfaceError),
    Gains(GainError),
}

impl fmt::Display for SynthesisError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SynthesisError::Surface(e) => write!(f, "{e}"),
            SynthesisError::Gains(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for SynthesisError {}

impl From<SurfaceError> for SynthesisError {
    fn from(e: SurfaceError) -> Self {
        SynthesisError::Surface(e)
    }
}

impl From<GainError> for SynthesisError {
    fn from(e: GainError) -> Self {
        SynthesisError::Gains(e)
    }
}

/// The design for `(A, B)` and the specification: controllability first (the default zeros
/// would be meaningless otherwise), then the zeros, the surface and the gains.
pub fn synthesise(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    spec: &Spec,
) -> Result<Synthesis, SynthesisError> {
    surface::check_controllable(a, b)?;
    if let Some(given) = &spec.zeros {
        surface::check_zeros(given, a.nrows())?;
    }
    let zeros = gains::zeros(a, spec)?;
    let surface = surface::ackermann(a, b, &zeros.value)?;
    let tuning = gains::tune(a, b, &surface.c, &surface.requested, spec)?;
    Ok(Synthesis {
        zeros,
        surface,
        tuning,
    })
}

/// A complex number for people: `-1`, `-1+2i`, `-1-2i` (parts by [`readable`]).
pub fn readable_complex(z: Complex<f64>) -> String {
    if z.im == 0.0 {
        readable(z.re)
    } else {
        let sign = if z.im < 0.0 { '-' } else { '+' };
        format!("{}{sign}{}i", readable(z.re), readable(z.im.abs()))
    }
}

/// A list of complex numbers for people, comma separated.
pub fn readable_list(values: &[Complex<f64>]) -> String {
    if values.is_empty() {
        return "none".into();
    }
    values
        .iter()
        .map(|z| readable_complex(*z))
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests;
