//! Identification of a sampled plant from small-signal experiments, independent of how the
//! samples were obtained (the FMI experiment runner records them):
//!
//! `δx_{k+1} = Φ δx_k + Γ δu_k + Γ_d δd_k + c`, `δx = x − x_op`, fitted by least squares on
//! the row-scaled regressor (Householder QR, then the SVD of the small triangular factor, which
//! also gives the condition number), and converted to continuous time by one real logarithm:
//! with the input held over each step, `[[Φ, Γ, Γ_d, c], [0, I]] = e^{Ts [[A, B, B_d, f0], [0, 0]]}`.
//!
//! The amplitude search ([`AmplitudeSearch`]) fits the *same* excitation at decreasing
//! amplitudes until two consecutive fits agree ([`linearity`]): for a plant that is linear at
//! the operating point the data then scale exactly with the amplitude, so a disagreement is
//! amplitude dependence alone.

use super::linalg::{LinalgError, logm};
use crate::design::eigenvalues;
use fsmc_numbers::readable;
use nalgebra::{DMatrix, DVector, SVD};
use std::fmt;

/// The largest condition number of the scaled regressor that is accepted.
pub const MAX_CONDITION: f64 = 1e8;
/// The largest relative one-step residual of an accepted fit.
pub const MAX_RESIDUAL: f64 = 1e-2;
/// Two consecutive fits closer than this (scaled, relative, [`difference`]) are accepted.
pub const LTI_TOLERANCE: f64 = 1e-3;
/// The first amplitude of the search, relative to the input scale.
pub const FIRST_AMPLITUDE: f64 = 1e-2;
/// The last amplitude of the search, relative to the input scale.
pub const LAST_AMPLITUDE: f64 = 1e-10;
/// The amplitude of the pilot fit that estimates the growth rate, relative to the input scale.
pub const PILOT_AMPLITUDE: f64 = 1e-4;
/// Samples over all experiments of one amplitude.
pub const SAMPLES: usize = 1200;
/// The longest experiment, in steps.
pub const MAX_LENGTH: usize = 200;
/// A disturbance input whose unmatched part exceeds this (relative to `|B_d|`) is reported.
pub const UNMATCHED_TOLERANCE: f64 = 1e-3;
/// The bound on the SVD sweeps of the small triangular factor.
const SVD_ITERATIONS: usize = 1000;

/// The names of the recorded signals (for messages).
#[derive(Clone, Debug, PartialEq)]
pub struct Channels {
    pub states: Vec<String>,
    pub input: String,
    pub disturbance: Option<String>,
}

/// Where the experiments start and what they deviate from.
#[derive(Clone, Debug, PartialEq)]
pub struct OperatingPoint {
    pub x: DVector<f64>,
    pub u: f64,
    /// The disturbance input's value, when [`Channels::disturbance`] is named.
    pub d: Option<f64>,
}

/// One experiment from the operating point: `x[0..=L]` the states read after each step
/// (`x[0]` before the first), `u[k]` and `d[k]` the inputs held over step `k`
/// (`d` empty without a disturbance input).
#[derive(Clone, Debug, PartialEq)]
pub struct Experiment {
    pub x: Vec<DVector<f64>>,
    pub u: Vec<f64>,
    pub d: Vec<f64>,
}

/// Everything one fit needs: the experiments at one amplitude.
#[derive(Clone, Debug, PartialEq)]
pub struct Records {
    pub channels: Channels,
    pub operating_point: OperatingPoint,
    /// The identification step `Ts_id` in s.
    pub step: f64,
    /// The excitation amplitude of the input (for messages and the search).
    pub amplitude: f64,
    pub experiments: Vec<Experiment>,
}

/// The continuous-time model: `ẋ = A δx + B δu + B_d δd + f0`.
#[derive(Clone, Debug, PartialEq)]
pub struct Continuous {
    pub a: DMatrix<f64>,
    pub b: DVector<f64>,
    pub b_d: Option<DVector<f64>>,
    /// The drift at the operating point (0 at an equilibrium).
    pub f0: DVector<f64>,
}

/// How the disturbance input acts: `B_d = k B + (unmatched part)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Matching {
    /// `k = B_dᵀB / BᵀB`: the FSMC's matched `d` is `k` times the plant's disturbance input.
    pub factor: f64,
    /// `‖B_d − kB‖ / ‖B_d‖`.
    pub unmatched: f64,
}

impl Continuous {
    /// The matching of the disturbance input, if there is one (and `B ≠ 0`, `B_d ≠ 0`).
    pub fn matching(&self) -> Option<Matching> {
        let b_d = self.b_d.as_ref()?;
        let bb = self.b.dot(&self.b);
        let dd = b_d.norm();
        if bb == 0.0 || dd == 0.0 {
            return None;
        }
        let factor = b_d.dot(&self.b) / bb;
        let unmatched = (b_d - &self.b * factor).norm() / dd;
        Some(Matching { factor, unmatched })
    }
}

impl Matching {
    /// The warning the design prints for an unmatched disturbance input `name`.
    pub fn warning(&self, name: &str) -> Option<String> {
        (self.unmatched > UNMATCHED_TOLERANCE).then(|| {
            format!(
                "disturbance input '{name}' is not matched (unmatched part {} of |B_d|, more than {}): the design does not reject it; the surface has no integral action",
                readable(self.unmatched),
                readable(UNMATCHED_TOLERANCE)
            )
        })
    }
}

/// One least-squares fit at one amplitude, with its continuous-time model.
#[derive(Clone, Debug, PartialEq)]
pub struct Fit {
    pub channels: Channels,
    pub amplitude: f64,
    pub step: f64,
    pub phi: DMatrix<f64>,
    pub gamma: DVector<f64>,
    pub gamma_d: Option<DVector<f64>>,
    /// `c` of the discrete model.
    pub drift: DVector<f64>,
    /// `σ_max/σ_min` of the row-scaled regressor.
    pub condition: f64,
    /// `‖Y − ΘZ‖_F / ‖Y − δX‖_F`: relative to the one-step increments (with `Φ ≈ I`, `‖Y‖`
    /// would hide any error).
    pub residual: f64,
    /// The same per state.
    pub residual_per_state: Vec<f64>,
    pub samples: usize,
    /// The largest `|δx_i|` over the experiments.
    pub max_deviation: DVector<f64>,
    pub model: Continuous,
}

/// Why the data do not give a trustworthy model. `Display` starts with `identification:`;
/// the experiment runner puts the plant's file in front.
#[derive(Clone, Debug, PartialEq)]
pub enum IdentifyError {
    /// Sizes of the records do not agree.
    Inconsistent { what: String },
    /// A recorded value is NaN or infinite.
    NotFinite {
        experiment: usize,
        sample: usize,
        signal: String,
    },
    /// The step or the amplitude is not a positive finite number.
    BadNumber { name: &'static str, value: f64 },
    /// Fewer samples than twice the number of coefficients per state.
    TooFewSamples { samples: usize, needed: usize },
    /// A state (or an input) never left its operating value.
    NeverMoved {
        name: String,
        amplitude: f64,
        is_state: bool,
    },
    /// The scaled regressor is rank-deficient.
    RankDeficient { condition: f64 },
    /// The SVD of the regressor's triangular factor did not converge.
    NoConvergence,
    /// The one-step map has no (unique) continuous-time equivalent.
    NoContinuousTime { step: f64, reason: LinalgError },
    /// No two consecutive amplitudes agree.
    NotLinear {
        first_amplitude: f64,
        last_amplitude: f64,
        differences: Vec<f64>,
        residuals: (f64, f64),
    },
    /// The accepted fit does not predict the next state.
    Residual {
        residual: f64,
        worst: String,
        worst_residual: f64,
    },
    /// A fit was pushed to the search at another amplitude than the one it asked for.
    WrongAmplitude { expected: f64, found: f64 },
}

impl fmt::Display for IdentifyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "identification: ")?;
        match self {
            IdentifyError::Inconsistent { what } => {
                write!(f, "the records are inconsistent: {what}")
            }
            IdentifyError::NotFinite {
                experiment,
                sample,
                signal,
            } => write!(
                f,
                "'{signal}' is not a finite number at sample {sample} of experiment {experiment}: the plant diverged or failed during the experiment"
            ),
            IdentifyError::BadNumber { name, value } => {
                write!(
                    f,
                    "{name} {} must be a positive finite number",
                    readable(*value)
                )
            }
            IdentifyError::TooFewSamples { samples, needed } => write!(
                f,
                "{samples} samples are too few for the fit, which needs at least {needed} (twice the coefficients per state)"
            ),
            IdentifyError::NeverMoved {
                name,
                amplitude,
                is_state: true,
            } => write!(
                f,
                "'{name}' did not move at all during the experiments (input amplitude {}); the state is not reached by the input (not controllable) or does not respond to it",
                readable(*amplitude)
            ),
            IdentifyError::NeverMoved {
                name,
                amplitude,
                is_state: false,
            } => write!(
                f,
                "the input '{name}' did not move at all during the experiments (amplitude {}): the excitation was not applied",
                readable(*amplitude)
            ),
            IdentifyError::RankDeficient { condition } => write!(
                f,
                "the experiment data are rank-deficient (condition number {} > {}): some state direction is not excited by the input",
                readable(*condition),
                readable(MAX_CONDITION)
            ),
            IdentifyError::NoConvergence => write!(
                f,
                "the singular value decomposition of the regressor did not converge in {SVD_ITERATIONS} sweeps"
            ),
            IdentifyError::NoContinuousTime { step, reason } => write!(
                f,
                "the identified one-step map has no continuous-time equivalent at step {} s: {reason}; identify with a shorter step than {} s, or the data are not from a linear system",
                readable(*step),
                readable(*step)
            ),
            IdentifyError::NotLinear {
                first_amplitude,
                last_amplitude,
                differences,
                residuals,
            } => {
                let list = differences
                    .iter()
                    .map(|d| readable(*d))
                    .collect::<Vec<_>>()
                    .join(", ");
                write!(
                    f,
                    "the response is not linear in the input at any amplitude from {} down to {} (fits at consecutive amplitudes differ by {list}; accepted: below {}; one-step residuals {} to {}): the plant is not linearisable at this operating point (friction, backlash, quantisation, switching, a time-varying source inside the FMU such as a built-in disturbance, or an input that is not held over the step)",
                    readable(*first_amplitude),
                    readable(*last_amplitude),
                    readable(LTI_TOLERANCE),
                    readable(residuals.0),
                    readable(residuals.1)
                )
            }
            IdentifyError::Residual {
                residual,
                worst,
                worst_residual,
            } => write!(
                f,
                "the named states do not predict the next state: relative one-step residual {} > {} (worst: {worst}, {}); the FMU has states that are not among --states, or its input is not held over the step",
                readable(*residual),
                readable(MAX_RESIDUAL),
                readable(*worst_residual)
            ),
            IdentifyError::WrongAmplitude { expected, found } => write!(
                f,
                "a fit at amplitude {} was given where the search asked for {}",
                readable(*found),
                readable(*expected)
            ),
        }
    }
}

impl std::error::Error for IdentifyError {}

/// Checks the records, returns `(n, number of inputs, samples)`.
fn check_records(r: &Records) -> Result<(usize, usize, usize), IdentifyError> {
    for (name, value) in [("the step", r.step), ("the amplitude", r.amplitude)] {
        if !(value.is_finite() && value > 0.0) {
            return Err(IdentifyError::BadNumber { name, value });
        }
    }
    let n = r.channels.states.len();
    let has_d = r.channels.disturbance.is_some();
    let inconsistent = |what: String| Err(IdentifyError::Inconsistent { what });
    if n == 0 {
        return inconsistent("no states are named".into());
    }
    if r.operating_point.x.len() != n {
        return inconsistent(format!(
            "the operating point has {} states, the channels name {n}",
            r.operating_point.x.len()
        ));
    }
    if r.operating_point.d.is_some() != has_d {
        return inconsistent(
            "the operating point has a disturbance value exactly when a disturbance input is named"
                .into(),
        );
    }
    let mut op_values = vec![(r.channels.input.clone(), r.operating_point.u)];
    op_values.extend(
        r.channels
            .states
            .iter()
            .cloned()
            .zip(r.operating_point.x.iter().copied()),
    );
    if let (Some(name), Some(d)) = (&r.channels.disturbance, r.operating_point.d) {
        op_values.push((name.clone(), d));
    }
    for (signal, value) in op_values {
        if !value.is_finite() {
            return Err(IdentifyError::NotFinite {
                experiment: 0,
                sample: 0,
                signal: format!("{signal} (operating point)"),
            });
        }
    }
    if r.experiments.is_empty() {
        return inconsistent("there are no experiments".into());
    }
    let mut samples = 0;
    for (e, exp) in r.experiments.iter().enumerate() {
        let length = exp.u.len();
        if length == 0 || exp.x.len() != length + 1 {
            return inconsistent(format!(
                "experiment {} has {} inputs and {} states; it needs at least one input and one state more than inputs",
                e + 1,
                length,
                exp.x.len()
            ));
        }
        if exp.d.len() != if has_d { length } else { 0 } {
            return inconsistent(format!(
                "experiment {} has {} disturbance values for {} steps",
                e + 1,
                exp.d.len(),
                length
            ));
        }
        for (k, x) in exp.x.iter().enumerate() {
            if x.len() != n {
                return inconsistent(format!(
                    "sample {k} of experiment {} has {} states, not {n}",
                    e + 1,
                    x.len()
                ));
            }
            if let Some(i) = x.iter().position(|v| !v.is_finite()) {
                return Err(IdentifyError::NotFinite {
                    experiment: e + 1,
                    sample: k,
                    signal: r.channels.states[i].clone(),
                });
            }
        }
        for (values, name) in [
            (&exp.u, &r.channels.input),
            (
                &exp.d,
                r.channels.disturbance.as_ref().unwrap_or(&r.channels.input),
            ),
        ] {
            if let Some(k) = values.iter().position(|v| !v.is_finite()) {
                return Err(IdentifyError::NotFinite {
                    experiment: e + 1,
                    sample: k,
                    signal: name.clone(),
                });
            }
        }
        samples += length;
    }
    let inputs = if has_d { 2 } else { 1 };
    let coefficients = n + inputs + 1;
    if samples < 2 * coefficients {
        return Err(IdentifyError::TooFewSamples {
            samples,
            needed: 2 * coefficients,
        });
    }
    Ok((n, inputs, samples))
}

/// Fits `[Φ Γ Γ_d c]` to the records and converts it to continuous time. Refuses a state that
/// never moves, a scaled condition number above [`MAX_CONDITION`] and a one-step map without a
/// real logarithm; the residual is reported, and judged by [`AmplitudeSearch`] on the accepted
/// fit (a non-linear plant shows in both, and is then reported as non-linear).
pub fn fit(records: &Records) -> Result<Fit, IdentifyError> {
    let (n, inputs, samples) = check_records(records)?;
    let p = n + inputs + 1;
    let op = &records.operating_point;
    // Regressor rows [δx_k, δu_k, δd_k, 1] and targets δx_{k+1}, one row per sample.
    let mut z = DMatrix::<f64>::zeros(samples, p);
    let mut y = DMatrix::<f64>::zeros(samples, n);
    let mut row = 0;
    for exp in &records.experiments {
        for k in 0..exp.u.len() {
            for i in 0..n {
                z[(row, i)] = exp.x[k][i] - op.x[i];
                y[(row, i)] = exp.x[k + 1][i] - op.x[i];
            }
            z[(row, n)] = exp.u[k] - op.u;
            if let Some(d_op) = op.d {
                z[(row, n + 1)] = exp.d[k] - d_op;
            }
            z[(row, p - 1)] = 1.0;
            row += 1;
        }
    }
    // Column scaling by the RMS (units must not decide); an all-zero column is a signal that
    // never moved.
    let mut names: Vec<(String, bool)> = records
        .channels
        .states
        .iter()
        .map(|s| (s.clone(), true))
        .collect();
    names.push((records.channels.input.clone(), false));
    if let Some(d) = &records.channels.disturbance {
        names.push((d.clone(), false));
    }
    let mut rms = vec![1.0; p];
    for (j, (name, is_state)) in names.iter().enumerate() {
        let value = (z.column(j).norm_squared() / samples as f64).sqrt();
        // A state can also be constant in the regressor but move in the targets (only in the
        // last step); the targets tell.
        let moved = value > 0.0 || (*is_state && y.column(j).iter().any(|v| *v != 0.0));
        if !moved {
            return Err(IdentifyError::NeverMoved {
                name: name.clone(),
                amplitude: records.amplitude,
                is_state: *is_state,
            });
        }
        if !value.is_finite() {
            return Err(IdentifyError::NotFinite {
                experiment: 0,
                sample: 0,
                signal: format!("{name} (its RMS over the experiments overflows)"),
            });
        }
        if value > 0.0 {
            rms[j] = value;
        }
    }
    let mut zs = z.clone();
    for (j, s) in rms.iter().enumerate() {
        zs.column_mut(j).unscale_mut(*s);
    }
    // Least squares by QR: Zs = Q R, then R Θsᵀ = Qᵀ Y; the SVD of the p×p factor R gives the
    // condition number of Zs and the solve.
    let qr = zs.qr();
    let r = qr.r();
    let mut qty = y.clone();
    qr.q_tr_mul(&mut qty);
    let rhs = qty.rows(0, p).into_owned();
    let svd = SVD::try_new(r, true, true, f64::EPSILON, SVD_ITERATIONS)
        .ok_or(IdentifyError::NoConvergence)?;
    let s_max = svd.singular_values.max();
    let s_min = svd.singular_values.min();
    let condition = if s_min > 0.0 {
        s_max / s_min
    } else {
        f64::INFINITY
    };
    if condition.is_nan() || condition > MAX_CONDITION {
        return Err(IdentifyError::RankDeficient { condition });
    }
    let theta_s_t = svd
        .solve(&rhs, 0.0)
        .map_err(|_| IdentifyError::NoConvergence)?;
    // Θᵀ = diag(1/rms) Θsᵀ.
    let mut theta_t = theta_s_t;
    for (j, s) in rms.iter().enumerate() {
        theta_t.row_mut(j).unscale_mut(*s);
    }
    if theta_t.iter().any(|v| !v.is_finite()) {
        return Err(IdentifyError::NotFinite {
            experiment: 0,
            sample: 0,
            signal: "the fitted coefficients".into(),
        });
    }
    let theta = theta_t.transpose();
    let prediction = &z * &theta_t;
    let errors = &y - &prediction;
    let increments = &y - z.columns(0, n);
    let floor = f64::MIN_POSITIVE;
    let residual = errors.norm() / increments.norm().max(floor);
    let residual_per_state: Vec<f64> = (0..n)
        .map(|i| errors.column(i).norm() / increments.column(i).norm().max(floor))
        .collect();
    let max_deviation = DVector::from_fn(n, |i, _| {
        z.column(i)
            .iter()
            .chain(y.column(i).iter())
            .fold(0.0_f64, |m, v| m.max(v.abs()))
    });
    let phi = theta.columns(0, n).into_owned();
    let gamma = theta.column(n).into_owned();
    let gamma_d = (inputs == 2).then(|| theta.column(n + 1).into_owned());
    let drift = theta.column(p - 1).into_owned();
    let model = continuous(&phi, &theta.columns(n, p - n).into_owned(), records.step)?;
    Ok(Fit {
        channels: records.channels.clone(),
        amplitude: records.amplitude,
        step: records.step,
        phi,
        gamma,
        gamma_d,
        drift,
        condition,
        residual,
        residual_per_state,
        samples,
        max_deviation,
        model,
    })
}

/// `A`, `[B B_d f0]` from `Φ`, `[Γ Γ_d c]` by the logarithm of the augmented matrix
/// (no `A⁻¹`, so integrators are no special case).
pub fn continuous(
    phi: &DMatrix<f64>,
    gammas: &DMatrix<f64>,
    step: f64,
) -> Result<Continuous, IdentifyError> {
    let n = phi.nrows();
    let q = gammas.ncols();
    let mut big = DMatrix::<f64>::identity(n + q, n + q);
    big.view_mut((0, 0), (n, n)).copy_from(phi);
    big.view_mut((0, n), (n, q)).copy_from(gammas);
    let log = logm(&big).map_err(|reason| IdentifyError::NoContinuousTime { step, reason })?;
    let g = log / step;
    if g.iter().any(|v| !v.is_finite()) {
        return Err(IdentifyError::NoContinuousTime {
            step,
            reason: LinalgError::Overflow {
                what: "log(one-step map) / step",
            },
        });
    }
    let a = g.view((0, 0), (n, n)).into_owned();
    let b = g.column(n).rows(0, n).into_owned();
    let (b_d, f0) = if q == 3 {
        (
            Some(g.column(n + 1).rows(0, n).into_owned()),
            g.column(n + 2).rows(0, n).into_owned(),
        )
    } else {
        (None, g.column(n + q - 1).rows(0, n).into_owned())
    };
    Ok(Continuous { a, b, b_d, f0 })
}

/// The scaled relative difference of two fits (docs/design.md, "The linearity test"): in the coordinates
/// `T = diag(1/s_i)`, `s_i` the largest `|δx_i|` per unit amplitude of `current`,
/// `max(‖T(A₁ − A₂)T⁻¹‖_F / ‖TA₂T⁻¹‖_F, ‖T(B₁ − B₂)‖ / ‖TB₂‖)`.
pub fn difference(previous: &Fit, current: &Fit) -> f64 {
    let n = current.model.a.nrows();
    if previous.model.a.nrows() != n {
        return f64::INFINITY;
    }
    let scale: Vec<f64> = current
        .max_deviation
        .iter()
        .map(|v| (v / current.amplitude).max(f64::MIN_POSITIVE))
        .collect();
    let similar = |m: &DMatrix<f64>| DMatrix::from_fn(n, n, |i, j| m[(i, j)] * scale[j] / scale[i]);
    let scaled_b = |v: &DVector<f64>| DVector::from_fn(n, |i, _| v[i] / scale[i]);
    let a1 = similar(&previous.model.a);
    let a2 = similar(&current.model.a);
    let b1 = scaled_b(&previous.model.b);
    let b2 = scaled_b(&current.model.b);
    let relative = |d: f64, r: f64| {
        if r > 0.0 {
            d / r
        } else if d == 0.0 {
            0.0
        } else {
            f64::INFINITY
        }
    };
    let da = relative((&a1 - &a2).norm(), a2.norm());
    let db = relative((&b1 - &b2).norm(), b2.norm());
    let worst = da.max(db);
    if worst.is_nan() { f64::INFINITY } else { worst }
}

/// The verdict of the linearity test on fits at decreasing amplitudes (each 10× smaller).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Linearity {
    /// `fits[index]` agrees with `fits[index − 1]` to `difference` < [`LTI_TOLERANCE`].
    Linear { index: usize, difference: f64 },
    /// The residual grew (more than 2×) as the amplitude fell before any two fits agreed: the
    /// outputs' rounding floor is reached and smaller amplitudes cannot help.
    Floor,
    /// No verdict yet: fit at a smaller amplitude.
    Undecided,
}

/// The linearity test over fits ordered by decreasing amplitude.
pub fn linearity(fits: &[Fit]) -> Linearity {
    for k in 1..fits.len() {
        let difference = difference(&fits[k - 1], &fits[k]);
        if difference < LTI_TOLERANCE {
            return Linearity::Linear {
                index: k,
                difference,
            };
        }
        if fits[k].residual > 2.0 * fits[k - 1].residual {
            return Linearity::Floor;
        }
    }
    Linearity::Undecided
}

/// The accepted fit and how it was accepted.
#[derive(Clone, Debug, PartialEq)]
pub struct Identified {
    pub fit: Fit,
    /// Its difference to the fit at 10× the amplitude: the error of the model is about a tenth
    /// of it for a smooth plant.
    pub difference: f64,
}

/// The amplitude search: the runner asks [`next_amplitude`](Self::next_amplitude), runs the
/// experiments (the same excitation sequence at every amplitude), fits, and
/// [`push`](Self::push)es the fit, until it gets the accepted fit or an error.
#[derive(Clone, Debug)]
pub struct AmplitudeSearch {
    input_scale: f64,
    fits: Vec<Fit>,
    done: bool,
}

impl AmplitudeSearch {
    /// A search from `FIRST_AMPLITUDE · input_scale` down to `LAST_AMPLITUDE · input_scale`.
    pub fn new(input_scale: f64) -> Result<AmplitudeSearch, IdentifyError> {
        if !(input_scale.is_finite() && input_scale > 0.0) {
            return Err(IdentifyError::BadNumber {
                name: "the input scale",
                value: input_scale,
            });
        }
        Ok(AmplitudeSearch {
            input_scale,
            fits: Vec::new(),
            done: false,
        })
    }

    fn amplitude(&self, k: usize) -> f64 {
        self.input_scale * FIRST_AMPLITUDE / 10f64.powi(k as i32)
    }

    fn exhausted(&self, k: usize) -> bool {
        self.amplitude(k) < LAST_AMPLITUDE * self.input_scale * (1.0 - 1e-9)
    }

    /// The amplitude to fit next; `None` once the search has ended.
    pub fn next_amplitude(&self) -> Option<f64> {
        let k = self.fits.len();
        (!self.done && !self.exhausted(k)).then(|| self.amplitude(k))
    }

    /// The fits so far (for the report).
    pub fn fits(&self) -> &[Fit] {
        &self.fits
    }

    /// Takes the fit at [`next_amplitude`](Self::next_amplitude): `Ok(Some)` with the accepted
    /// fit, `Ok(None)` to go on, or why the plant cannot be identified.
    pub fn push(&mut self, fit: Fit) -> Result<Option<Identified>, IdentifyError> {
        let expected = self.next_amplitude().unwrap_or(f64::NAN);
        let off = (fit.amplitude - expected).abs();
        if off.is_nan() || off > 1e-9 * expected {
            return Err(IdentifyError::WrongAmplitude {
                expected,
                found: fit.amplitude,
            });
        }
        self.fits.push(fit);
        match linearity(&self.fits) {
            Linearity::Linear { index, difference } => {
                self.done = true;
                let fit = self.fits[index].clone();
                if fit.residual.is_nan() || fit.residual > MAX_RESIDUAL {
                    let worst = (0..fit.residual_per_state.len())
                        .max_by(|&i, &j| {
                            fit.residual_per_state[i].total_cmp(&fit.residual_per_state[j])
                        })
                        .unwrap_or(0);
                    return Err(IdentifyError::Residual {
                        residual: fit.residual,
                        worst: fit.channels.states[worst].clone(),
                        worst_residual: fit.residual_per_state[worst],
                    });
                }
                Ok(Some(Identified { fit, difference }))
            }
            Linearity::Floor => {
                self.done = true;
                Err(self.not_linear())
            }
            Linearity::Undecided if self.exhausted(self.fits.len()) => {
                self.done = true;
                Err(self.not_linear())
            }
            Linearity::Undecided => Ok(None),
        }
    }

    fn not_linear(&self) -> IdentifyError {
        let differences = self
            .fits
            .windows(2)
            .map(|w| difference(&w[0], &w[1]))
            .collect();
        let residuals = self
            .fits
            .iter()
            .fold((f64::INFINITY, 0.0_f64), |(lo, hi), f| {
                (lo.min(f.residual), hi.max(f.residual))
            });
        IdentifyError::NotLinear {
            first_amplitude: self.amplitude(0),
            last_amplitude: self.fits.last().map_or(self.amplitude(0), |f| f.amplitude),
            differences,
            residuals,
        }
    }
}

/// How many experiments of how many steps (at one amplitude).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Plan {
    pub experiments: usize,
    pub length: usize,
}

/// The pilot: 6 experiments of `5(n + 2)` steps at [`PILOT_AMPLITUDE`] × the input scale.
pub fn pilot_plan(n: usize) -> Plan {
    Plan {
        experiments: 6,
        length: 5 * (n + 2),
    }
}

/// The experiments after the pilot fit: each at most `ln 10 / g` long (`g` the fastest growth
/// rate of the pilot model, so an unstable mode grows at most 10× from the operating point),
/// between `5(n + 2)` and [`MAX_LENGTH`] steps, [`SAMPLES`] samples in all.
pub fn plan(pilot: &Fit) -> Result<(Plan, f64), IdentifyError> {
    let n = pilot.model.a.nrows();
    let values =
        eigenvalues(pilot.model.a.clone()).map_err(|reason| IdentifyError::NoContinuousTime {
            step: pilot.step,
            reason: LinalgError::Eigenvalues { reason },
        })?;
    let growth = values.iter().fold(0.0_f64, |g, z| g.max(z.re));
    let shortest = pilot_plan(n).length;
    let length = if growth > 0.0 {
        let steps = (10f64.ln() / (growth * pilot.step)).floor();
        (steps.max(shortest as f64).min(MAX_LENGTH as f64)) as usize
    } else {
        MAX_LENGTH
    };
    Ok((
        Plan {
            experiments: SAMPLES.div_ceil(length),
            length,
        },
        growth,
    ))
}

/// A reproducible random ±1 sequence (SplitMix64): the runner restarts it with the same seed
/// at every amplitude, so that an LTI plant's data scale exactly with the amplitude.
#[derive(Clone, Debug)]
pub struct Excitation {
    state: u64,
}

impl Excitation {
    pub fn new(seed: u64) -> Excitation {
        Excitation { state: seed }
    }

    fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// The next sign, `+1` or `−1`, redrawn every sample (white).
    pub fn sign(&mut self) -> f64 {
        if self.next_u64() >> 63 == 1 {
            1.0
        } else {
            -1.0
        }
    }

    /// The next `len` signs.
    pub fn signs(&mut self, len: usize) -> Vec<f64> {
        (0..len).map(|_| self.sign()).collect()
    }
}
