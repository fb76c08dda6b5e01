//! The default zeros and the gains, each with the reason it has (the design file carries it as
//! a comment), and the residual the bounding disturbance leaves.
//!
//! All in the controller's units with `CB = 1` (the surface's normalisation): `k` is the
//! disturbance input's matching factor (`B_d = kB`), `D` and `R` the bounds on `|d|` and
//! `|ḋ|` of the plant's disturbance input, so `kD`, `kR` are in the controller's input units.

use super::readable_list;
use crate::design::eigenvalues;
use fsmc_numbers::readable;
use nalgebra::{Complex, DMatrix, DVector, RowDVector};
use std::fmt;

/// A value and the one-line reason it has.
#[derive(Clone, Debug, PartialEq)]
pub struct Choice<T> {
    pub value: T,
    pub reason: String,
}

impl<T> Choice<T> {
    fn new(value: T, reason: impl Into<String>) -> Choice<T> {
        Choice {
            value,
            reason: reason.into(),
        }
    }
}

/// `δ = (1 + DELTA_MARGIN) × bound`: the reaching rate `δ − |Δp|` is at least a third of `δ`.
pub const DELTA_MARGIN: f64 = 0.5;
/// The target `Ts·a` of the estimator (stability limit 2, free of oscillation below 1).
pub const TS_BANDWIDTH: f64 = 0.5;
/// The largest `λTs`, `γTs`, `|z|Ts`: the law's Euler step stays accurate.
pub const MAX_RATE_TS: f64 = 0.1;
/// `ω₀` is capped at `OMEGA_CAP / Ts`.
pub const OMEGA_CAP: f64 = 0.05;
/// Without a non-zero open-loop eigenvalue `ω₀ = OMEGA_NONE / Ts`.
pub const OMEGA_NONE: f64 = 0.01;
/// Below this fraction of the fastest mode an eigenvalue counts as an integrator (an
/// identified double integrator splits into `±√(model error)`).
pub const INTEGRATOR_FRACTION: f64 = 1e-3;
/// The estimator at least this many times faster than the declared disturbance (`R/D`).
pub const DISTURBANCE_SEPARATION: f64 = 10.0;
/// The estimator at least this many times faster than the loop (`λ`, `γ`, `|z|`).
pub const LOOP_SEPARATION: f64 = 5.0;
/// `β` is this fraction of `a`; the nonlinear part `|CB|ρ/ε` the rest.
pub const BETA_FRACTION: f64 = 0.8;
/// `ρ = RHO_FACTOR · kD`.
pub const RHO_FACTOR: f64 = 1.2;
/// Without declared bounds: `D = ASSUMED_FRACTION × the input scale`, `R = λD`.
pub const ASSUMED_FRACTION: f64 = 0.1;
/// Comparisons against the limits forgive this much relative rounding.
const LIMIT_SLACK: f64 = 1e-12;

/// Bounds on the plant's disturbance input.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DisturbanceBounds {
    /// `D`: `|d| ≤ D`.
    pub bound: f64,
    /// `R`: `|ḋ| ≤ R`.
    pub rate_bound: f64,
    /// `k` with `B_d = kB` (1 when `d` adds to the input).
    pub matching: f64,
}

/// What the user asks for (the flags of `fsmc design`).
#[derive(Clone, Debug, PartialEq)]
pub struct Spec {
    /// The controller's sample period `Ts` in s.
    pub sample_period: f64,
    /// `n − 1` sliding-mode zeros; default from the plant's time scale.
    pub zeros: Option<Vec<Complex<f64>>>,
    pub lambda: Option<f64>,
    /// The desired reaching time; sets `γ = 3/T`.
    pub reaching_time: Option<f64>,
    pub disturbance: Option<DisturbanceBounds>,
    /// The input at the operating point.
    pub u_op: f64,
    pub u_min: Option<f64>,
    pub u_max: Option<f64>,
    /// The actuator's rate limit `|du/dt|`.
    pub u_rate_limit: Option<f64>,
}

impl Spec {
    /// Every choice left to the defaults.
    pub fn new(sample_period: f64) -> Spec {
        Spec {
            sample_period,
            zeros: None,
            lambda: None,
            reaching_time: None,
            disturbance: None,
            u_op: 0.0,
            u_min: None,
            u_max: None,
            u_rate_limit: None,
        }
    }

    /// The input's scale: half the actuator range when both limits are given, else
    /// `max(|u_op|, 1)`. Also the scale of the identification's amplitudes.
    pub fn input_scale(&self) -> Choice<f64> {
        match (self.u_min, self.u_max) {
            (Some(lo), Some(hi)) if (hi - lo).is_finite() && hi > lo => Choice::new(
                0.5 * (hi - lo),
                format!(
                    "half the actuator range [{}, {}]",
                    readable(lo),
                    readable(hi)
                ),
            ),
            _ => Choice::new(
                self.u_op.abs().max(1.0),
                "max(|u_op|, 1): no actuator range given",
            ),
        }
    }
}

/// The entry of the specification an error is about (the CLI maps it to its flag).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SpecEntry {
    SamplePeriod,
    Zeros,
    Lambda,
    ReachingTime,
    DisturbanceBounds,
    InputLimits,
    RateLimit,
}

/// Why no gains follow from the specification.
#[derive(Clone, Debug, PartialEq)]
pub enum GainError {
    /// A number of the specification is out of its range.
    BadValue {
        entry: SpecEntry,
        name: &'static str,
        value: f64,
        requirement: &'static str,
    },
    /// The fastest zero is too fast for the sample period.
    ZeroTooFast { zero: f64, ts: f64 },
    /// `λ` or `γ` too fast for the sample period.
    RateTooFast {
        entry: SpecEntry,
        name: &'static str,
        value: f64,
        ts: f64,
    },
    /// The estimator cannot be fast enough at this sample period.
    EstimatorTooSlow {
        ts: f64,
        a_min: f64,
        disturbance_rate: f64,
        loop_rate: f64,
    },
    /// The declared disturbance needs a switching rate the actuator cannot follow.
    ActuatorTooSlow {
        needed: f64,
        cb: f64,
        half_rate_limit: f64,
    },
    /// The eigenvalues of `A` (for the time scale) could not be computed.
    Eigenvalues { reason: String },
    /// `A`, `B`, `C` do not fit together or give a non-finite number.
    Plant { what: String },
}

impl GainError {
    /// The specification entry the error is about, if any.
    pub fn entry(&self) -> Option<SpecEntry> {
        match self {
            GainError::BadValue { entry, .. } | GainError::RateTooFast { entry, .. } => {
                Some(*entry)
            }
            GainError::ZeroTooFast { .. } => Some(SpecEntry::Zeros),
            GainError::EstimatorTooSlow { .. } => Some(SpecEntry::SamplePeriod),
            GainError::ActuatorTooSlow { .. } => Some(SpecEntry::RateLimit),
            GainError::Eigenvalues { .. } | GainError::Plant { .. } => None,
        }
    }
}

impl fmt::Display for GainError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            GainError::BadValue {
                name,
                value,
                requirement,
                ..
            } => write!(f, "{name} = {} {requirement}", readable(*value)),
            GainError::ZeroTooFast { zero, ts } => write!(
                f,
                "the fastest zero, |z| = {} rad/s, is too fast for the sample period Ts = {} s (|z| Ts = {} > {}): use slower zeros or Ts <= {} s",
                readable(*zero),
                readable(*ts),
                readable(zero * ts),
                readable(MAX_RATE_TS),
                readable(MAX_RATE_TS / zero)
            ),
            GainError::RateTooFast {
                name, value, ts, ..
            } => write!(
                f,
                "{name} = {} 1/s is too fast for Ts = {} s ({name}*Ts = {} > {}; the Euler step of the law loses accuracy): use Ts <= {} s",
                readable(*value),
                readable(*ts),
                readable(value * ts),
                readable(MAX_RATE_TS),
                readable(MAX_RATE_TS / value)
            ),
            GainError::EstimatorTooSlow {
                ts,
                a_min,
                disturbance_rate,
                loop_rate,
            } => write!(
                f,
                "Ts = {} s is too long for the estimator: it must be faster than a_min = {} rad/s ({} x the disturbance's R/D = {} rad/s, {} x the loop's fastest rate {}), and Ts * a_min = {} > {} (the design margin; the sampled estimator is stable below 2 and free of oscillation below 1); use Ts <= {} s",
                readable(*ts),
                readable(*a_min),
                readable(DISTURBANCE_SEPARATION),
                readable(*disturbance_rate),
                readable(LOOP_SEPARATION),
                readable(*loop_rate),
                readable(ts * a_min),
                readable(TS_BANDWIDTH),
                readable(TS_BANDWIDTH / a_min)
            ),
            GainError::ActuatorTooSlow {
                needed,
                cb,
                half_rate_limit,
            } => write!(
                f,
                "the declared disturbance needs delta > {}, i.e. a switching rate delta/|CB| above {}, but half the actuator rate limit is {}: the actuator is too slow for this disturbance bound",
                readable(*needed),
                readable(needed / cb),
                readable(*half_rate_limit)
            ),
            GainError::Eigenvalues { reason } => write!(
                f,
                "the eigenvalues of A (the plant's time scale) could not be computed: {reason}"
            ),
            GainError::Plant { what } => write!(f, "{what}"),
        }
    }
}

impl std::error::Error for GainError {}

fn positive(entry: SpecEntry, name: &'static str, value: f64) -> Result<f64, GainError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(GainError::BadValue {
            entry,
            name,
            value,
            requirement: "must be a positive finite number",
        })
    }
}

fn check_sample_period(ts: f64) -> Result<f64, GainError> {
    if ts.is_finite() && ts > 0.0 {
        Ok(ts)
    } else {
        Err(GainError::BadValue {
            entry: SpecEntry::SamplePeriod,
            name: "the sample period",
            value: ts,
            requirement: "must be a positive finite number of seconds",
        })
    }
}

fn exceeds(value: f64, limit: f64) -> bool {
    value > limit * (1.0 + LIMIT_SLACK)
}

/// `ω₀`, the plant's own time scale: the slowest non-zero open-loop rate, raised to the
/// fastest instability; `OMEGA_NONE/Ts` without a non-zero eigenvalue; at most `OMEGA_CAP/Ts`.
pub fn time_scale(a: &DMatrix<f64>, ts: f64) -> Result<Choice<f64>, GainError> {
    let ts = check_sample_period(ts)?;
    if a.iter().any(|v| !v.is_finite()) || a.nrows() != a.ncols() {
        return Err(GainError::Plant {
            what: "A must be square with finite entries".into(),
        });
    }
    let values = eigenvalues(a.clone()).map_err(|reason| GainError::Eigenvalues { reason })?;
    let fastest = values.iter().map(|z| z.norm()).fold(0.0, f64::max);
    let floor = INTEGRATOR_FRACTION * fastest;
    let slowest = values
        .iter()
        .map(|z| z.norm())
        .filter(|m| fastest > 0.0 && *m > floor)
        .fold(f64::INFINITY, f64::min);
    let unstable = values.iter().fold(0.0_f64, |g, z| g.max(z.re));
    let (mut omega, mut reason) = if slowest.is_finite() {
        let mut reason = format!(
            "slowest non-zero open-loop rate {} rad/s",
            readable(slowest)
        );
        if unstable > slowest {
            reason += &format!(", raised to the fastest instability {}", readable(unstable));
        }
        (slowest.max(unstable), reason)
    } else {
        let omega = OMEGA_NONE / ts;
        (
            omega,
            format!(
                "no non-zero open-loop eigenvalue: {}/Ts = {} rad/s (give the zeros)",
                readable(OMEGA_NONE),
                readable(omega)
            ),
        )
    };
    let cap = OMEGA_CAP / ts;
    if omega > cap {
        reason += &format!(
            "; capped at {}/Ts = {} (the sample rate must resolve the sliding motion)",
            readable(OMEGA_CAP),
            readable(cap)
        );
        omega = cap;
    }
    Ok(Choice::new(omega, reason))
}

/// The sliding-mode zeros: the given ones, or `−ω₀ (1, 1.5, 2, …)` (real, distinct, so the
/// sliding motion does not overshoot and the zeros' check stays well conditioned); each at most
/// `MAX_RATE_TS/Ts` fast. The count, finiteness and pairing are checked by the surface.
pub fn zeros(a: &DMatrix<f64>, spec: &Spec) -> Result<Choice<Vec<Complex<f64>>>, GainError> {
    let ts = check_sample_period(spec.sample_period)?;
    let choice = match &spec.zeros {
        Some(given) => Choice::new(given.clone(), "given"),
        None => {
            let omega = time_scale(a, ts)?;
            let n = a.nrows();
            let zeros = (0..n.saturating_sub(1))
                .map(|k| Complex::new(-omega.value * (1.0 + 0.5 * k as f64), 0.0))
                .collect();
            Choice::new(
                zeros,
                format!(
                    "default: -omega0 (1, 1.5, 2, ...), omega0 = {} rad/s ({})",
                    readable(omega.value),
                    omega.reason
                ),
            )
        }
    };
    let fastest = choice.value.iter().map(|z| z.norm()).fold(0.0, f64::max);
    if fastest.is_finite() && exceeds(fastest * ts, MAX_RATE_TS) {
        return Err(GainError::ZeroTooFast { zero: fastest, ts });
    }
    Ok(choice)
}

/// The gains and what they were made from.
#[derive(Clone, Debug, PartialEq)]
pub struct Tuning {
    pub lambda: Choice<f64>,
    pub gamma: Choice<f64>,
    pub delta: Choice<f64>,
    pub beta: Choice<f64>,
    pub rho: Choice<f64>,
    pub epsilon: Choice<f64>,
    pub u0: Choice<f64>,
    /// The estimator's bandwidth `a = β + |CB|ρ/ε` in rad/s.
    pub bandwidth: f64,
    /// Its lower bound `a_min`.
    pub bandwidth_min: f64,
    /// The bound on `|Δp| = |(CAB + λCB) kd + CB kḋ|` the sliding condition needs `δ` above.
    pub sliding_bound: f64,
    /// The disturbance's rate `R/D` in rad/s when declared, else 0.
    pub disturbance_rate: f64,
    /// `kD`, `kR` in the controller's input units (assumed ones when none are declared).
    pub d_bound: f64,
    pub d_rate_bound: f64,
    pub cb: f64,
    pub cab: f64,
}

/// The gains for the plant `(A, B)`, the surface `C` and its zeros (docs/design.md, "The gains"):
/// `λ = 2 min|Re z|`, `γ = λ` or `3/T`, `δ = 1.5 (|CAB + λCB| kD + |CB| kR)` (capped at half
/// the actuator's rate limit), `a = 0.5/Ts` refused below `a_min`, `β = 0.8a`, `ρ = 1.2 kD`,
/// `ε = |CB|ρ/(0.2a)`, `u0 = u_op`.
pub fn tune(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    c: &RowDVector<f64>,
    zeros: &[Complex<f64>],
    spec: &Spec,
) -> Result<Tuning, GainError> {
    let ts = check_sample_period(spec.sample_period)?;
    let n = a.nrows();
    if a.ncols() != n || b.len() != n || c.len() != n {
        return Err(GainError::Plant {
            what: format!(
                "A is {}x{}, B has {} entries, C has {}: they must agree",
                a.nrows(),
                a.ncols(),
                b.len(),
                c.len()
            ),
        });
    }
    let u_op = spec.u_op;
    if !u_op.is_finite() {
        return Err(GainError::BadValue {
            entry: SpecEntry::InputLimits,
            name: "the input at the operating point",
            value: u_op,
            requirement: "must be a finite number",
        });
    }
    if let (Some(lo), Some(hi)) = (spec.u_min, spec.u_max) {
        if lo.is_nan() || hi.is_nan() || lo >= hi {
            return Err(GainError::BadValue {
                entry: SpecEntry::InputLimits,
                name: "u_min",
                value: lo,
                requirement: "must be below u_max",
            });
        }
    }
    for (name, limit) in [("u_min", spec.u_min), ("u_max", spec.u_max)] {
        if let Some(v) = limit {
            if v.is_nan() {
                return Err(GainError::BadValue {
                    entry: SpecEntry::InputLimits,
                    name,
                    value: v,
                    requirement: "must be a number",
                });
            }
        }
    }
    let cb = c.dot(&b.transpose());
    let ca = c * a;
    let cab = ca.dot(&b.transpose());
    if !(cb.is_normal() && cab.is_finite()) {
        return Err(GainError::Plant {
            what: format!(
                "C*B = {} and C*A*B = {} must be finite and C*B non-zero",
                readable(cb),
                readable(cab)
            ),
        });
    }
    let slowest = zeros
        .iter()
        .map(|z| z.re.abs())
        .fold(f64::INFINITY, f64::min);
    let fastest_zero = zeros.iter().map(|z| z.norm()).fold(0.0, f64::max);

    let lambda = match spec.lambda {
        Some(v) => Choice::new(positive(SpecEntry::Lambda, "lambda", v)?, "given"),
        None if slowest.is_finite() => Choice::new(
            2.0 * slowest,
            format!(
                "2 x the slowest zero ({} rad/s): z settles before the sliding motion",
                readable(slowest)
            ),
        ),
        None => {
            // n = 1: no zeros, the plant's own time scale sets the pace.
            let omega = time_scale(a, ts)?;
            Choice::new(
                2.0 * omega.value,
                format!(
                    "2 x omega0 = {} rad/s ({})",
                    readable(omega.value),
                    omega.reason
                ),
            )
        }
    };
    let gamma = match spec.reaching_time {
        Some(t) => {
            let t = positive(SpecEntry::ReachingTime, "the reaching time", t)?;
            Choice::new(
                3.0 / t,
                format!(
                    "3 / reaching time {} s (the linear part alone brings sigma to 5 % by then)",
                    readable(t)
                ),
            )
        }
        None => Choice::new(
            lambda.value,
            "= lambda (reaching as fast as the output decays)",
        ),
    };
    for (entry, name, value) in [
        (SpecEntry::Lambda, "lambda", lambda.value),
        (SpecEntry::ReachingTime, "gamma", gamma.value),
    ] {
        if exceeds(value * ts, MAX_RATE_TS) {
            return Err(GainError::RateTooFast {
                entry,
                name,
                value,
                ts,
            });
        }
    }

    let scale = spec.input_scale();
    let (d_bound, d_rate_bound, d_reason, declared) = match spec.disturbance {
        Some(bounds) => {
            let d = positive(
                SpecEntry::DisturbanceBounds,
                "the disturbance bound",
                bounds.bound,
            )?;
            let r = bounds.rate_bound;
            if !(r.is_finite() && r >= 0.0) {
                return Err(GainError::BadValue {
                    entry: SpecEntry::DisturbanceBounds,
                    name: "the disturbance rate bound",
                    value: r,
                    requirement: "must be a finite number >= 0",
                });
            }
            let k = bounds.matching;
            if !(k.is_finite() && k != 0.0) {
                return Err(GainError::BadValue {
                    entry: SpecEntry::DisturbanceBounds,
                    name: "the disturbance's matching factor",
                    value: k,
                    requirement: "must be finite and non-zero",
                });
            }
            let k = k.abs();
            let reason = if k == 1.0 {
                format!(
                    "D = {}, R = {} (given, in the controller's input units)",
                    readable(d),
                    readable(r)
                )
            } else {
                format!(
                    "D = {}, R = {} (given) times the matching factor k = {}",
                    readable(d),
                    readable(r),
                    readable(k)
                )
            };
            (k * d, k * r, reason, true)
        }
        None => {
            // It stands for linearisation error and loads the plant has but its model lacks.
            let d = ASSUMED_FRACTION * scale.value;
            let r = lambda.value * d;
            (
                d,
                r,
                format!(
                    "no disturbance declared: D = {} u_scale = {}, R = lambda D = {} (u_scale = {}: {})",
                    readable(ASSUMED_FRACTION),
                    readable(d),
                    readable(r),
                    readable(scale.value),
                    scale.reason
                ),
                false,
            )
        }
    };
    let sliding_bound = (cab + lambda.value * cb).abs() * d_bound + cb.abs() * d_rate_bound;
    let mut delta = Choice::new(
        (1.0 + DELTA_MARGIN) * sliding_bound,
        format!(
            "(1 + {}) (|CAB + lambda CB| D + |CB| R) = {} x {}; {}",
            readable(DELTA_MARGIN),
            readable(1.0 + DELTA_MARGIN),
            readable(sliding_bound),
            d_reason
        ),
    );
    if let Some(rate) = spec.u_rate_limit {
        let rate = positive(SpecEntry::RateLimit, "the actuator rate limit", rate)?;
        // The switching part of du/dt is delta/|CB|: at half the rate limit the actuator
        // follows the zig-zag instead of slewing.
        let cap = 0.5 * cb.abs() * rate;
        if delta.value > cap {
            if declared && cap <= sliding_bound {
                return Err(GainError::ActuatorTooSlow {
                    needed: sliding_bound,
                    cb: cb.abs(),
                    half_rate_limit: 0.5 * rate,
                });
            }
            delta.value = cap;
            delta.reason += &format!("; capped at |CB| x half the rate limit = {}", readable(cap));
        }
    }
    if !(delta.value.is_finite() && delta.value > 0.0) {
        return Err(GainError::Plant {
            what: format!(
                "delta = {} must be positive and finite (check the disturbance bounds and the input scale)",
                readable(delta.value)
            ),
        });
    }

    // Only a declared disturbance sets the estimator's lower bound (the assumed one varies at
    // the loop's own rate, which the second term covers).
    let disturbance_rate = if declared {
        d_rate_bound / d_bound
    } else {
        0.0
    };
    let loop_rate = lambda.value.max(gamma.value).max(fastest_zero);
    let bandwidth_min =
        (DISTURBANCE_SEPARATION * disturbance_rate).max(LOOP_SEPARATION * loop_rate);
    if exceeds(bandwidth_min * ts, TS_BANDWIDTH) {
        return Err(GainError::EstimatorTooSlow {
            ts,
            a_min: bandwidth_min,
            disturbance_rate,
            loop_rate,
        });
    }
    let bandwidth = TS_BANDWIDTH / ts;
    let beta = Choice::new(
        BETA_FRACTION * bandwidth,
        format!(
            "{} a, a = {} rad/s (Ts*a = {}; a >= a_min = {})",
            readable(BETA_FRACTION),
            readable(bandwidth),
            readable(TS_BANDWIDTH),
            readable(bandwidth_min)
        ),
    );
    let rho = Choice::new(
        RHO_FACTOR * d_bound,
        format!(
            "{} D = {} x {} (the nonlinear injection alone can cancel the bounding d)",
            readable(RHO_FACTOR),
            readable(RHO_FACTOR),
            readable(d_bound)
        ),
    );
    let nonlinear = (1.0 - BETA_FRACTION) * bandwidth;
    let epsilon = Choice::new(
        cb.abs() * rho.value / nonlinear,
        format!(
            "|CB| rho / ({} a): epsilon = {} |CB| D / a, {} times the error the bounding d causes, so the estimator stays in its linear range",
            readable(1.0 - BETA_FRACTION),
            readable(RHO_FACTOR / (1.0 - BETA_FRACTION)),
            readable(RHO_FACTOR / (1.0 - BETA_FRACTION))
        ),
    );
    let u0 = Choice::new(u_op, "the input at the operating point");
    for (name, v) in [
        ("beta", beta.value),
        ("rho", rho.value),
        ("epsilon", epsilon.value),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(GainError::Plant {
                what: format!("{name} = {} must be positive and finite", readable(v)),
            });
        }
    }
    Ok(Tuning {
        lambda,
        gamma,
        delta,
        beta,
        rho,
        epsilon,
        u0,
        bandwidth,
        bandwidth_min,
        sliding_bound,
        disturbance_rate,
        d_bound,
        d_rate_bound,
        cb,
        cab,
    })
}

/// The error the bounding disturbance leaves (for the verification's bands).
#[derive(Clone, Debug, PartialEq)]
pub struct Residual {
    /// The band of `σ`: `|CB| kR (1/a + Ts)`.
    pub sigma: f64,
    /// Per state: `max_{ω ∈ {0, R/D}} |((jω − A_cl)⁻¹ B/CB)ᵢ| × sigma`.
    pub states: Vec<f64>,
}

/// The predicted residual: in the sliding band `|σ| ≤ |CB| |d − d̂|`, the sampled estimator
/// follows a disturbance of rate `kR` with `|d − d̂| ≈ kR (1/a + Ts)` (its lag `1/a` and one
/// sample), and `σ` drives the closed loop `A_cl = A − B (CB)⁻¹ (CA + λC)` through `B/CB`; the
/// larger of its gains at 0 and at the disturbance's frequency gives each state's error.
pub fn predicted_residual(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    c: &RowDVector<f64>,
    tuning: &Tuning,
    ts: f64,
) -> Result<Residual, GainError> {
    let ts = check_sample_period(ts)?;
    let n = a.nrows();
    let cb = c.dot(&b.transpose());
    if !cb.is_normal() {
        return Err(GainError::Plant {
            what: format!("C*B = {} must be non-zero", readable(cb)),
        });
    }
    let lambda = tuning.lambda.value;
    let sigma = cb.abs() * tuning.d_rate_bound * (1.0 / tuning.bandwidth + ts);
    let a_cl = a - b * ((c * a + c * lambda) / cb);
    let drive = b / cb;
    let mut gains = vec![0.0_f64; n];
    let mut frequencies = vec![0.0];
    if tuning.disturbance_rate > 0.0 {
        frequencies.push(tuning.disturbance_rate);
    }
    for w in frequencies {
        let m = DMatrix::<Complex<f64>>::from_fn(n, n, |i, j| {
            let diagonal = if i == j {
                Complex::new(0.0, w)
            } else {
                Complex::new(0.0, 0.0)
            };
            diagonal - Complex::new(a_cl[(i, j)], 0.0)
        });
        let rhs = drive.map(|v| Complex::new(v, 0.0));
        let x = m.lu().solve(&rhs).ok_or_else(|| GainError::Plant {
            what: format!(
                "the closed loop A - B (CB)^-1 (CA + lambda C) is singular at {} rad/s (eigenvalues {})",
                readable(w),
                readable_list(&eigenvalues(a_cl.clone()).unwrap_or_default())
            ),
        })?;
        for (g, v) in gains.iter_mut().zip(x.iter()) {
            *g = g.max(v.norm());
        }
    }
    let states: Vec<f64> = gains.iter().map(|g| g * sigma).collect();
    if !sigma.is_finite() || states.iter().any(|v| !v.is_finite()) {
        return Err(GainError::Plant {
            what: "the predicted residual overflows".into(),
        });
    }
    Ok(Residual { sigma, states })
}
