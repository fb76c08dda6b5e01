//! A validated FSMC design: plant matrices, surface and gains, and the checks that make it
//! usable (docs/maths.md, "Design checks"): `CB ≠ 0`, minimum phase, controllability, and every number the laws
//! compute from the design finite.
//!
//! The checks are numerical routines on whatever finite numbers a user or an FMU host passes,
//! so each one terminates (no unbounded iteration), works on copies of `A`, `B`, `C` scaled by
//! powers of two to unit size (exact, and no overflow for entries up to `f64::MAX`), decides
//! relative to the scale of the numbers involved, and refuses a design whose intermediate
//! results are not finite.

use super::fsmc::Fsmc;
use crate::storage::{DMatrix, DVector, List, RowDVector, Text, filled};
use core::fmt;
use fsmc_numbers::Readable;
use fsmc_numbers::Six;
use nalgebra::Complex;

/// The scalar tuning parameters of the FSMC.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gains {
    /// Surface slope: `σ = ż + λ z`.
    pub lambda: f64,
    /// Linear reaching gain on `σ̂`.
    pub gamma: f64,
    /// Switching gain; sliding needs `δ > |Δp|`.
    pub delta: f64,
    /// Estimator linear gain.
    pub beta: f64,
    /// Estimator nonlinear gain.
    pub rho: f64,
    /// Estimator smoothing width.
    pub epsilon: f64,
}

impl Gains {
    /// The paper's example, with the unspecified γ set to 2.
    pub const PAPER: Gains = Gains {
        lambda: 2.0,
        gamma: 2.0,
        delta: 16.08,
        beta: 100.0,
        rho: 1.2,
        epsilon: 0.5,
    };

    fn named(&self) -> [(&'static str, f64); 6] {
        [
            ("lambda", self.lambda),
            ("gamma", self.gamma),
            ("delta", self.delta),
            ("beta", self.beta),
            ("rho", self.rho),
            ("epsilon", self.epsilon),
        ]
    }
}

/// Why a design cannot be used. Each variant names what is wrong.
#[derive(Clone, Debug, PartialEq)]
pub enum DesignError {
    /// The plant has no states.
    Empty,
    /// A matrix or vector has the wrong size.
    SizeMismatch {
        field: &'static str,
        expected: Text,
        found: Text,
    },
    /// An entry is NaN or infinite.
    NotFinite { field: Text },
    /// A gain that must be positive is not.
    NonPositiveGain { name: &'static str, value: f64 },
    /// `CB = 0`: the surface has relative degree > 1. `relative` is `|CB| / Σ|Cᵢ Bᵢ|`, the
    /// part of its terms that survives the cancellation.
    ZeroCB { cb: f64, relative: f64 },
    /// `CB = mantissa · 2^exponent` is not a normal double: the laws divide by it.
    CbOutOfRange { mantissa: f64, exponent: i32 },
    /// A row or number the laws compute from the design overflows.
    Overflow { quantity: &'static str },
    /// The law is not finite at the set point (`x = x_ref`) with `u = u0`.
    NotFiniteAtSetPoint { signal: &'static str, value: f64 },
    /// Transmission zeros of `(A, B, C)` not in the open left half plane.
    NonMinimumPhase { zeros: List<Complex<f64>> },
    /// The zeros of `(A, B, C)` could not be computed.
    ZerosNotComputed { reason: Text },
    /// `(A, B)` is not controllable: the controllable subspace has dimension `rank < n`;
    /// `relative` is the step out of it that the test found negligible, relative to `|A|`.
    NotControllable {
        rank: usize,
        n: usize,
        relative: f64,
    },
    /// `Ts·(β + |CB|ρ/ε) ≥ 2`: the sampled estimator diverges.
    EstimatorUnstable { ts: f64, terms: EstimatorTerms },
    /// The sample period is not a positive finite number.
    BadSamplePeriod { ts: f64 },
}

impl fmt::Display for DesignError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DesignError::Empty => write!(f, "the plant has no states (A is 0x0)"),
            DesignError::SizeMismatch {
                field,
                expected,
                found,
            } => write!(f, "{field} has size {found}, expected {expected}"),
            DesignError::NotFinite { field } => write!(f, "{field} is not a finite number"),
            DesignError::NonPositiveGain { name, value } => {
                write!(f, "{name} = {} must be positive", Readable(*value))
            }
            DesignError::ZeroCB { cb, relative } => write!(
                f,
                "C*B = {} is zero: {} of the terms C_i*B_i survives their cancellation (at least {} needed); the surface must have relative degree one (choose C with C*B != 0)",
                Readable(*cb),
                Readable(*relative),
                Readable(RANK_TOL)
            ),
            DesignError::CbOutOfRange { mantissa, exponent } => write!(
                f,
                "C*B = {} is outside the range of double precision, and the laws divide by it: express the model in other units",
                PowerOfTwo(*mantissa, *exponent)
            ),
            DesignError::Overflow { quantity } => write!(
                f,
                "{quantity} overflows double precision (the laws compute it from A, B, C and the gains): express the model in other units or use smaller gains"
            ),
            DesignError::NotFiniteAtSetPoint { signal, value } => write!(
                f,
                "the law is not finite at the set point x = x_ref with u = u0: {signal} = {} (a gain or u0 too large for double precision)",
                Readable(*value)
            ),
            DesignError::NonMinimumPhase { zeros } => {
                write!(
                    f,
                    "the zeros of (A, B, C) must have negative real parts; found"
                )?;
                for (k, z) in zeros.iter().enumerate() {
                    let separator = if k == 0 { " " } else { ", " };
                    write!(f, "{separator}{}", ComplexNumber(*z))?;
                }
                write!(
                    f,
                    " (sliding on the surface would not bring x to 0; a real part within {} of |A| counts as 0)",
                    Readable(RANK_TOL)
                )
            }
            DesignError::ZerosNotComputed { reason } => write!(
                f,
                "the zeros of (A, B, C) cannot be computed, so minimum phase cannot be checked: {reason}"
            ),
            DesignError::NotControllable { rank, n, relative } => write!(
                f,
                "(A, B) is not controllable: the controllable subspace has dimension {rank} < {n} (A moves it out of itself by only {} of |A|, at most {} counts as not at all)",
                Readable(*relative),
                Readable(RANK_TOL)
            ),
            DesignError::EstimatorUnstable { ts, terms } => write!(
                f,
                "sample period {} s is too long for the disturbance estimator: {} >= 2, the discrete estimator diverges (use a sample period below {} s, or smaller beta or rho/epsilon)",
                Six(*ts),
                terms.product_text(*ts),
                Six(2.0 / terms.bandwidth())
            ),
            DesignError::BadSamplePeriod { ts } => {
                write!(
                    f,
                    "sample period {} must be a positive finite number",
                    Readable(*ts)
                )
            }
        }
    }
}

impl core::error::Error for DesignError {}

/// The terms of the estimator's bandwidth `a = β + |CB|ρ/ε`, kept so that a message about
/// `Ts·a` can name every value it comes from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EstimatorTerms {
    pub beta: f64,
    /// `|CB|`
    pub cb: f64,
    pub rho: f64,
    pub epsilon: f64,
}

impl EstimatorTerms {
    /// `a = β + |CB|ρ/ε` in rad/s.
    pub fn bandwidth(&self) -> f64 {
        self.beta + self.cb * self.rho / self.epsilon
    }

    /// `Ts*(beta + |CB|*rho/epsilon) = <Ts>*(<beta> + <|CB|>*<rho>/<epsilon>) = <Ts·a>`.
    fn product_text(&self, ts: f64) -> Text {
        text!(
            "Ts*(beta + |CB|*rho/epsilon) = {}*({} + {}*{}/{}) = {}",
            Six(ts),
            Six(self.beta),
            Six(self.cb),
            Six(self.rho),
            Six(self.epsilon),
            Six(ts * self.bandwidth())
        )
    }
}

/// `mantissa · 2^exponent` in decimal (`1.234e400`), for numbers beyond the range of `f64`.
struct PowerOfTwo(f64, i32);

impl fmt::Display for PowerOfTwo {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let PowerOfTwo(mantissa, exponent) = *self;
        if mantissa == 0.0 {
            return write!(f, "0");
        }
        let log10 = libm::log10(mantissa.abs()) + exponent as f64 * core::f64::consts::LOG10_2;
        let decade = libm::floor(log10);
        let digits = libm::pow(10.0, log10 - decade);
        let sign = if mantissa < 0.0 { "-" } else { "" };
        write!(f, "{sign}{digits:.3}e{decade}")
    }
}

/// `a+bi` with both parts [`Readable`]; a real number without `+0i`.
struct ComplexNumber(Complex<f64>);

impl fmt::Display for ComplexNumber {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let z = self.0;
        if z.im == 0.0 {
            write!(f, "{}", Readable(z.re))
        } else {
            let sign = if z.im < 0.0 { '-' } else { '+' };
            write!(f, "{}{sign}{}i", Readable(z.re), Readable(z.im.abs()))
        }
    }
}

/// A non-fatal finding about a sample period.
#[derive(Clone, Debug, PartialEq)]
pub enum SampleWarning {
    /// `1 ≤ Ts·(β + |CB|ρ/ε) < 2`: the estimator error oscillates from sample to sample.
    EstimatorOscillates { ts: f64, terms: EstimatorTerms },
}

impl fmt::Display for SampleWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SampleWarning::EstimatorOscillates { ts, terms } => write!(
                f,
                "sample period {} s: {} >= 1, the discrete estimator oscillates: its error changes sign from sample to sample (stable below 2, smooth below 1, i.e. with a sample period below {} s)",
                Six(*ts),
                terms.product_text(*ts),
                Six(1.0 / terms.bandwidth())
            ),
        }
    }
}

/// The rows and numbers the laws compute with, from the design (docs/maths.md), computed
/// once and checked finite by [`Design::new`].
#[derive(Clone, Debug, PartialEq)]
pub struct LawTerms {
    /// `C B`
    pub cb: f64,
    /// `C A`
    pub ca: RowDVector<f64>,
    /// `C A + λ C`: `σ = (CA + λC) x + CB (u + d)`.
    pub surface: RowDVector<f64>,
    /// `C A² + λ C A`
    pub surface_rate: RowDVector<f64>,
    /// `C A B + λ C B`
    pub surface_rate_u: f64,
}

/// A design that passed every check. Fields are private so that an unchecked design cannot
/// be built.
#[derive(Clone, Debug, PartialEq)]
pub struct Design {
    a: DMatrix<f64>,
    b: DVector<f64>,
    c: RowDVector<f64>,
    gains: Gains,
    u0: f64,
    terms: LawTerms,
    zeros: List<Complex<f64>>,
}

/// Relative tolerance of the decisions: `CB` against its terms, zeros' real parts and the
/// controllability steps against `|A|`.
pub const RANK_TOL: f64 = 1e-10;

impl Design {
    /// Checks sizes, finiteness, gains, `CB ≠ 0`, that every row the laws use is finite,
    /// minimum phase and controllability (in this order: each check needs the ones before).
    pub fn new(
        a: DMatrix<f64>,
        b: DVector<f64>,
        c: RowDVector<f64>,
        gains: Gains,
        u0: f64,
    ) -> Result<Design, DesignError> {
        let n = a.nrows();
        if n == 0 {
            return Err(DesignError::Empty);
        }
        if a.ncols() != n {
            return Err(DesignError::SizeMismatch {
                field: "A",
                expected: text!("{n}x{n} (square)"),
                found: text!("{}x{}", a.nrows(), a.ncols()),
            });
        }
        if b.len() != n {
            return Err(DesignError::SizeMismatch {
                field: "B",
                expected: text!("{n}x1"),
                found: text!("{}x1", b.len()),
            });
        }
        if c.len() != n {
            return Err(DesignError::SizeMismatch {
                field: "C",
                expected: text!("1x{n}"),
                found: text!("1x{}", c.len()),
            });
        }
        check_finite_matrix("A", &a)?;
        for (i, v) in b.iter().enumerate() {
            check_finite(&text!("B[{}]", i + 1), *v)?;
        }
        for (i, v) in c.iter().enumerate() {
            check_finite(&text!("C[{}]", i + 1), *v)?;
        }
        for (name, value) in gains.named() {
            check_finite(name, value)?;
            if value <= 0.0 {
                return Err(DesignError::NonPositiveGain { name, value });
            }
        }
        check_finite("u0", u0)?;

        let scaled = Scaled::new(&a, &b, &c);
        let cb = check_cb(&b, &c, &scaled)?;
        let terms = law_terms(&a, &b, &c, &gains, cb)?;
        let zeros = minimum_phase_zeros(&scaled)?;
        check_controllable(&scaled)?;
        let design = Design {
            a,
            b,
            c,
            gains,
            u0,
            terms,
            zeros,
        };
        design.check_set_point()?;
        Ok(design)
    }

    /// The paper's example: `A = [[2,0],[1,0]]`, `B = [1,0]ᵀ`, `C = [1,1]`, γ = 2.
    pub fn paper_example() -> Design {
        Design::new(
            paper_a(),
            paper_b(),
            RowDVector::from_row_slice(&[1.0, 1.0]),
            Gains::PAPER,
            0.0,
        )
        .expect("the paper's example is a valid design")
    }

    /// Number of plant states.
    pub fn order(&self) -> usize {
        self.a.nrows()
    }
    pub fn a(&self) -> &DMatrix<f64> {
        &self.a
    }
    pub fn b(&self) -> &DVector<f64> {
        &self.b
    }
    pub fn c(&self) -> &RowDVector<f64> {
        &self.c
    }
    pub fn gains(&self) -> &Gains {
        &self.gains
    }
    pub fn u0(&self) -> f64 {
        self.u0
    }
    /// `C B`, a normal (non-zero, non-tiny) double by construction.
    pub fn cb(&self) -> f64 {
        self.terms.cb
    }
    /// The rows the laws compute with, all finite.
    pub fn law_terms(&self) -> &LawTerms {
        &self.terms
    }
    /// The estimator's bandwidth `a = β + |CB|ρ/ε` in rad/s (finite by construction).
    pub fn estimator_bandwidth(&self) -> f64 {
        self.estimator_terms().bandwidth()
    }

    /// The values `a` is made of.
    pub fn estimator_terms(&self) -> EstimatorTerms {
        EstimatorTerms {
            beta: self.gains.beta,
            cb: self.cb().abs(),
            rho: self.gains.rho,
            epsilon: self.gains.epsilon,
        }
    }
    /// The transmission zeros of `(A, B, C)` (`n − 1` of them), all with negative real parts.
    pub fn zeros(&self) -> &[Complex<f64>] {
        &self.zeros
    }

    /// Checks a sample period against the discrete estimator's stability limit.
    pub fn check_sample_period(&self, ts: f64) -> Result<Option<SampleWarning>, DesignError> {
        if !(ts.is_finite() && ts > 0.0) {
            return Err(DesignError::BadSamplePeriod { ts });
        }
        let terms = self.estimator_terms();
        let product = ts * terms.bandwidth();
        if product >= 2.0 {
            Err(DesignError::EstimatorUnstable { ts, terms })
        } else if product >= 1.0 {
            Ok(Some(SampleWarning::EstimatorOscillates { ts, terms }))
        } else {
            Ok(None)
        }
    }

    /// The FSMC at its first sample at the set point: every signal must be finite, or the
    /// controller would produce NaN from its very first sample whatever the plant does.
    fn check_set_point(&self) -> Result<(), DesignError> {
        let zero = filled(0.0, self.order());
        let evaluation = Fsmc::new(self).evaluate(&zero, &zero);
        let s = evaluation.signals;
        for (signal, value) in [
            ("u", s.u),
            ("omega", s.omega),
            ("sigma_hat", s.sigma_hat),
            ("d_hat", s.d_hat),
            ("dz_hat/dt", evaluation.z_hat_rate),
        ] {
            if !value.is_finite() {
                return Err(DesignError::NotFiniteAtSetPoint { signal, value });
            }
        }
        Ok(())
    }
}

/// The paper's plant matrix `A`.
pub fn paper_a() -> DMatrix<f64> {
    DMatrix::from_row_slice(2, 2, &[2.0, 0.0, 1.0, 0.0])
}

/// The paper's input vector `B`.
pub fn paper_b() -> DVector<f64> {
    DVector::from_column_slice(&[1.0, 0.0])
}

fn check_finite(field: &str, v: f64) -> Result<(), DesignError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(DesignError::NotFinite {
            field: Text::from(field),
        })
    }
}

fn check_finite_matrix(name: &str, m: &DMatrix<f64>) -> Result<(), DesignError> {
    for i in 0..m.nrows() {
        for j in 0..m.ncols() {
            check_finite(&text!("{name}[{},{}]", i + 1, j + 1), m[(i, j)])?;
        }
    }
    Ok(())
}

/// `2^k` for `-1022 ≤ k ≤ 1023` (a normal double, built from its bits).
fn pow2(k: i32) -> f64 {
    debug_assert!((-1022..=1023).contains(&k));
    f64::from_bits(((k + 1023) as u64) << 52)
}

/// `x · 2^k` without intermediate overflow: exact unless the result is subnormal or overflows.
pub(crate) fn ldexp(mut x: f64, mut k: i32) -> f64 {
    while k > 1000 {
        x *= pow2(1000);
        k -= 1000;
    }
    while k < -1000 {
        x *= pow2(-1000);
        k += 1000;
    }
    x * pow2(k)
}

/// The exponent `e` with `x = m · 2^e`, `0.5 ≤ m < 1`, for a finite `x > 0`.
fn exponent(x: f64) -> i32 {
    let biased = ((x.to_bits() >> 52) & 0x7ff) as i32;
    if biased == 0 {
        // Subnormal: bring it into the normal range first.
        exponent(x * pow2(54)) - 54
    } else {
        biased - 1022
    }
}

/// The power of two that brings the largest magnitude in `values` into `[0.5, 1)` (0 for none).
pub(crate) fn unit_exponent<'a>(values: impl IntoIterator<Item = &'a f64>) -> i32 {
    let amax = values.into_iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    if amax == 0.0 { 0 } else { exponent(amax) }
}

/// `A`, `B`, `C` scaled by powers of two so that their largest entries lie in `[0.5, 1)`:
/// `A = 2^ea Ã`, `B = 2^eb B̃`, `C = 2^ec C̃` exactly (up to entries below `2^-1022` of the
/// largest, which do not matter at double precision). The zeros scale with `A` only and
/// controllability does not depend on the scaling, so the decompositions work on unit-size
/// numbers whatever the user's units.
struct Scaled {
    a: DMatrix<f64>,
    b: DVector<f64>,
    c: RowDVector<f64>,
    ea: i32,
    eb: i32,
    ec: i32,
    /// `‖Ã‖_F`, between 0.5 and `n` (0 for `A = 0`).
    a_norm: f64,
}

impl Scaled {
    fn new(a: &DMatrix<f64>, b: &DVector<f64>, c: &RowDVector<f64>) -> Scaled {
        let (ea, eb, ec) = (unit_exponent(a), unit_exponent(b), unit_exponent(c));
        let a = a.map(|v| ldexp(v, -ea));
        Scaled {
            a_norm: a.norm(),
            a,
            b: b.map(|v| ldexp(v, -eb)),
            c: c.map(|v| ldexp(v, -ec)),
            ea,
            eb,
            ec,
        }
    }

    /// `C̃ B̃`
    fn cb(&self) -> f64 {
        self.c.dot(&self.b.transpose())
    }
}

/// `CB ≠ 0` relative to its terms: `|CB| > RANK_TOL · Σ|Cᵢ Bᵢ|`, the bound of the rounding
/// error of the sum times 1e6 or so. (Against `‖C‖‖B‖` a chain-form surface with `CB = 1`
/// and large `C` would count as zero, though `CB` is exact.) Then `CB` itself must be a
/// normal double: the laws divide by it.
fn check_cb(b: &DVector<f64>, c: &RowDVector<f64>, scaled: &Scaled) -> Result<f64, DesignError> {
    let cb_scaled = scaled.cb();
    let terms: f64 = scaled
        .c
        .iter()
        .zip(scaled.b.iter())
        .map(|(c, b)| (c * b).abs())
        .sum();
    let exponent = scaled.eb + scaled.ec;
    if terms == 0.0 || cb_scaled.abs() <= RANK_TOL * terms {
        let relative = if terms == 0.0 {
            0.0
        } else {
            cb_scaled.abs() / terms
        };
        return Err(DesignError::ZeroCB {
            cb: ldexp(cb_scaled, exponent),
            relative,
        });
    }
    // The value the laws use, as they compute it.
    let cb = c.dot(&b.transpose());
    if !cb.is_normal() {
        return Err(DesignError::CbOutOfRange {
            mantissa: cb_scaled,
            exponent,
        });
    }
    Ok(cb)
}

/// The rows the laws use, each checked finite: an overflow here would make every sample NaN.
fn law_terms(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    c: &RowDVector<f64>,
    gains: &Gains,
    cb: f64,
) -> Result<LawTerms, DesignError> {
    let finite_row = |row: &RowDVector<f64>| row.iter().all(|v| v.is_finite());
    let ca = c * a;
    if !finite_row(&ca) {
        return Err(DesignError::Overflow { quantity: "C*A" });
    }
    let surface = &ca + c * gains.lambda;
    if !finite_row(&surface) {
        return Err(DesignError::Overflow {
            quantity: "the surface row C*A + lambda*C",
        });
    }
    let surface_rate = &ca * a + &ca * gains.lambda;
    if !finite_row(&surface_rate) {
        return Err(DesignError::Overflow {
            quantity: "the row C*A^2 + lambda*C*A",
        });
    }
    let surface_rate_u = ca.dot(&b.transpose()) + gains.lambda * cb;
    if !surface_rate_u.is_finite() {
        return Err(DesignError::Overflow {
            quantity: "C*A*B + lambda*C*B",
        });
    }
    let bandwidth = gains.beta + cb.abs() * gains.rho / gains.epsilon;
    if !bandwidth.is_finite() {
        return Err(DesignError::Overflow {
            quantity: "the estimator bandwidth beta + |C*B|*rho/epsilon",
        });
    }
    Ok(LawTerms {
        cb,
        ca,
        surface,
        surface_rate,
        surface_rate_u,
    })
}

/// The zeros of `(A, B, C)`, all in the open left half plane, or why not.
fn minimum_phase_zeros(scaled: &Scaled) -> Result<List<Complex<f64>>, DesignError> {
    let zeros_scaled =
        transmission_zeros(scaled).map_err(|reason| DesignError::ZerosNotComputed { reason })?;
    let unscale = |z: &Complex<f64>| Complex::new(ldexp(z.re, scaled.ea), ldexp(z.im, scaled.ea));
    // Decided on the scaled zeros, where `|Ã|` is of order 1.
    let tolerance = RANK_TOL * scaled.a_norm;
    let bad: List<_> = zeros_scaled
        .iter()
        .filter(|z| z.re >= -tolerance)
        .map(unscale)
        .collect();
    if !bad.is_empty() {
        return Err(DesignError::NonMinimumPhase { zeros: bad });
    }
    Ok(zeros_scaled.iter().map(unscale).collect())
}

/// The zeros of `(A, B, C)` (`CB ≠ 0`) in the units of `A`, without the other checks of
/// [`Design::new`]: the surface synthesis recomputes the zeros it placed.
#[cfg(feature = "std")]
pub(crate) fn zeros_of(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    c: &RowDVector<f64>,
) -> Result<List<Complex<f64>>, Text> {
    let scaled = Scaled::new(a, b, c);
    let zeros = transmission_zeros(&scaled)?;
    Ok(zeros
        .iter()
        .map(|z| Complex::new(ldexp(z.re, scaled.ea), ldexp(z.im, scaled.ea)))
        .collect())
}

/// How many QR sweeps one eigenvalue may take (LAPACK's `dlahqr` allows 30).
const SWEEPS_PER_EIGENVALUE: usize = 30;

/// How often the eigenvalue iteration is started again, on an orthogonally transformed
/// matrix, when it does not converge (the QR iteration of `nalgebra` has no exceptional
/// shifts and stalls on matrices such as cyclic permutations).
const EIGENVALUE_ATTEMPTS: usize = 4;

/// The zeros of `(Ã, B̃, C̃)` (so in units of `2^ea`) for relative degree one: the eigenvalues
/// of the zero dynamics `A − B (CB)⁻¹ C A` restricted to `ker C`, which that matrix leaves
/// invariant (`C (A − B (CB)⁻¹ CA) = 0`).
///
/// The restriction uses the basis `e_j − (c_j / c_p) e_p` (`j ≠ p`) of `ker C`, with `p` the
/// largest entry of `C` (so every coefficient is at most 1 in magnitude), and its left inverse
/// that drops row `p`: an exact similarity, of condition at most about `n`, that keeps the
/// structure of the matrix. For a chain-form design that structure is a companion matrix,
/// whose eigenvalues are well determined once it is balanced (diagonal scaling by powers of
/// two); an orthonormal basis of `ker C` would smear the graded entries over the whole matrix
/// and lose them (zeros off by orders of magnitude at n = 40).
fn transmission_zeros(s: &Scaled) -> Result<List<Complex<f64>>, Text> {
    let n = s.a.nrows();
    if n < 2 {
        return Ok(List::new());
    }
    let cb = s.cb();
    let ca = &s.c * &s.a;
    let a_eq = &s.a - &s.b * (ca / cb);
    if a_eq.iter().any(|v| !v.is_finite()) {
        return Err(text!(
            "A - B (C*B)^-1 C*A overflows: C*B is too small against |C| |B| ({} of it)",
            Readable(cb.abs() / (s.c.norm() * s.b.norm()))
        ));
    }
    let p = (0..n)
        .max_by(|&i, &j| s.c[i].abs().total_cmp(&s.c[j].abs()))
        .unwrap_or(0);
    let others: List<usize> = (0..n).filter(|&j| j != p).collect();
    let coefficient: List<f64> = others.iter().map(|&j| s.c[j] / s.c[p]).collect();
    let restricted = DMatrix::from_fn(n - 1, n - 1, |i, k| {
        // `get`: no panic path (i, k < n - 1 = the lists' length).
        match (others.get(i), others.get(k), coefficient.get(k)) {
            (Some(&row), Some(&col), Some(&ck)) => a_eq[(row, col)] - a_eq[(row, p)] * ck,
            _ => f64::NAN,
        }
    });
    if restricted.iter().any(|v| !v.is_finite()) {
        return Err("the zero dynamics restricted to ker C overflow".into());
    }
    eigenvalues(restricted)
}

/// The eigenvalues of `m` (finite entries): balanced, then the real Schur form by the QR
/// iteration, with every iteration bounded. Before balancing, `m` is only scaled down, and only
/// if its row sums could overflow: scaling it to unit size would push its small entries, which
/// balancing brings back into range, below the smallest double.
pub fn eigenvalues(m: DMatrix<f64>) -> Result<List<Complex<f64>>, Text> {
    let dim = m.nrows();
    let headroom = 1000 - (usize::BITS - dim.leading_zeros()) as i32 * 2;
    let e = (unit_exponent(m.iter()) - headroom).max(0);
    let mut m = m.map(|v| ldexp(v, -e));
    balance(&mut m);
    if m.iter().any(|v| !v.is_finite()) {
        return Err("balancing the zero dynamics overflowed".into());
    }
    let sweeps = SWEEPS_PER_EIGENVALUE * dim.max(1);
    for attempt in 0..EIGENVALUE_ATTEMPTS {
        let candidate = if attempt == 0 {
            m.clone()
        } else {
            let h = reflection(dim, attempt);
            &h * &m * &h
        };
        if let Some(schur) = candidate.try_schur(f64::EPSILON, sweeps) {
            let values: List<Complex<f64>> = schur
                .complex_eigenvalues()
                .iter()
                .map(|z| Complex::new(ldexp(z.re, e), ldexp(z.im, e)))
                .collect();
            if values
                .iter()
                .any(|z| !(z.re.is_finite() && z.im.is_finite()))
            {
                return Err("the eigenvalue computation produced a non-finite value".into());
            }
            return Ok(values);
        }
    }
    Err(text!(
        "the eigenvalue iteration did not converge ({EIGENVALUE_ATTEMPTS} attempts of {sweeps} QR sweeps)"
    ))
}

/// The Householder reflection `I − 2 v vᵀ` for a fixed, well spread unit vector `v` (the
/// `seed`-th): an orthogonal similarity that moves a stalled matrix off its symmetry.
fn reflection(n: usize, seed: usize) -> DMatrix<f64> {
    let v = DVector::from_fn(n, |i, _| {
        libm::sin((i * 7 + seed * 13 + 1) as f64 * 0.754_877_666)
    });
    let v = &v / v.norm();
    DMatrix::identity(n, n) - 2.0 * &v * v.transpose()
}

/// The most sweeps [`balance`] makes (it converges in a few for any finite matrix).
const BALANCE_SWEEPS: usize = 100;

/// Balancing (Parlett and Reinsch, as LAPACK's `dgebal` without permutations): a similarity
/// `D⁻¹ M D` with `D` diagonal powers of two (exact) that makes each row and column of about
/// the same size, so that the QR iteration's errors, relative to `|M|`, are small against
/// each eigenvalue. A scaling never makes a row or column sum larger than the largest one
/// before it (it moves the two sums of an index towards their geometric mean), so nothing
/// overflows if the row sums of `m` do not.
fn balance(m: &mut DMatrix<f64>) {
    let n = m.nrows();
    // The exponent range of doubles bounds every useful scaling (and each loop below).
    const MAX_SHIFT: i32 = 2200;
    let mut scales = filled(0_i32, n);
    for _ in 0..BALANCE_SWEEPS {
        let mut changed = false;
        for (i, scale) in scales.iter_mut().enumerate() {
            let column: f64 = (0..n).filter(|&k| k != i).map(|k| m[(k, i)].abs()).sum();
            let row: f64 = (0..n).filter(|&k| k != i).map(|k| m[(i, k)].abs()).sum();
            if column == 0.0 || row == 0.0 {
                continue;
            }
            let (mut c, mut r, mut k) = (column, row, 0_i32);
            while c < r / 2.0 && *scale + k < MAX_SHIFT {
                c *= 2.0;
                r /= 2.0;
                k += 1;
            }
            while c >= r * 2.0 && *scale + k > -MAX_SHIFT {
                c /= 2.0;
                r *= 2.0;
                k -= 1;
            }
            if k != 0 && c + r < 0.95 * (column + row) {
                changed = true;
                *scale += k;
                for j in 0..n {
                    m[(j, i)] = ldexp(m[(j, i)], k);
                    m[(i, j)] = ldexp(m[(i, j)], -k);
                }
            }
        }
        if !changed {
            break;
        }
    }
}

/// Controllability by the orthogonal staircase (Arnoldi with full reorthogonalisation): the
/// Krylov space of `(Ã, B̃)` is built one orthonormal direction at a time, and if `Ã` maps
/// it into itself up to `RANK_TOL·|Ã|` before it reaches dimension `n`, a perturbation of
/// that size makes `(A, B)` uncontrollable. Unlike the rank of `[B, AB, …, Aⁿ⁻¹B]`, whose
/// columns all turn towards the dominant eigenvector (and overflow for large `A`), each step
/// is measured on its own.
fn check_controllable(s: &Scaled) -> Result<(), DesignError> {
    let n = s.a.nrows();
    let mut basis: List<DVector<f64>> = List::with_capacity(n);
    basis.push(&s.b / s.b.norm());
    let tolerance = RANK_TOL * s.a_norm;
    while basis.len() < n {
        let Some(last) = basis.last() else { break };
        let mut w = &s.a * last;
        // Twice: one Gram-Schmidt pass loses orthogonality when w is nearly in the span.
        for _ in 0..2 {
            for q in &basis {
                let projection = q.dot(&w);
                w.axpy(-projection, q, 1.0);
            }
        }
        let step = w.norm();
        if step <= tolerance {
            let relative = if s.a_norm > 0.0 { step / s.a_norm } else { 0.0 };
            return Err(DesignError::NotControllable {
                rank: basis.len(),
                n,
                relative,
            });
        }
        basis.push(w / step);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(v: &[f64]) -> RowDVector<f64> {
        RowDVector::from_row_slice(v)
    }

    #[test]
    fn paper_example_derived_quantities() {
        let d = Design::paper_example();
        assert_eq!(d.cb(), 1.0);
        let zeros = d.zeros();
        assert_eq!(zeros.len(), 1);
        assert!((zeros[0].re + 1.0).abs() < 1e-12 && zeros[0].im.abs() < 1e-12);
        assert!((d.estimator_bandwidth() - 102.4).abs() < 1e-12);
    }

    #[test]
    fn rejects_zero_cb() {
        let e = Design::new(paper_a(), paper_b(), row(&[0.0, 1.0]), Gains::PAPER, 0.0);
        assert!(matches!(e, Err(DesignError::ZeroCB { .. })), "{e:?}");
    }

    #[test]
    fn rejects_non_minimum_phase() {
        // C = [1, -1]: zero of A − B C A on ker C at +1.
        let e = Design::new(paper_a(), paper_b(), row(&[1.0, -1.0]), Gains::PAPER, 0.0);
        match e {
            Err(DesignError::NonMinimumPhase { zeros }) => {
                assert!((zeros[0].re - 1.0).abs() < 1e-9, "{zeros:?}")
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn rejects_zero_on_imaginary_axis() {
        // C = [1, 0]: the zero sits at the origin, which is not in the open left half plane.
        let e = Design::new(paper_a(), paper_b(), row(&[1.0, 0.0]), Gains::PAPER, 0.0);
        assert!(
            matches!(e, Err(DesignError::NonMinimumPhase { .. })),
            "{e:?}"
        );
    }

    #[test]
    fn rejects_uncontrollable() {
        // x2 is decoupled from the input and stable, so the zero is fine but (A, B) is not controllable.
        let a = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -3.0]);
        let e = Design::new(a, paper_b(), row(&[1.0, 1.0]), Gains::PAPER, 0.0);
        assert!(
            matches!(e, Err(DesignError::NotControllable { rank: 1, n: 2, .. })),
            "{e:?}"
        );
    }

    #[test]
    fn rejects_non_positive_gains() {
        for name in ["lambda", "gamma", "delta", "beta", "rho", "epsilon"] {
            for bad in [0.0, -1.0] {
                let mut g = Gains::PAPER;
                match name {
                    "lambda" => g.lambda = bad,
                    "gamma" => g.gamma = bad,
                    "delta" => g.delta = bad,
                    "beta" => g.beta = bad,
                    "rho" => g.rho = bad,
                    _ => g.epsilon = bad,
                }
                let e = Design::new(paper_a(), paper_b(), row(&[1.0, 1.0]), g, 0.0);
                assert_eq!(
                    e,
                    Err(DesignError::NonPositiveGain { name, value: bad }),
                    "{name}"
                );
            }
        }
    }

    #[test]
    fn rejects_size_mismatches() {
        let a3 = DMatrix::<f64>::identity(3, 3);
        let e = Design::new(a3, paper_b(), row(&[1.0, 1.0]), Gains::PAPER, 0.0);
        assert!(matches!(
            e,
            Err(DesignError::SizeMismatch { field: "B", .. })
        ));
        let e = Design::new(
            paper_a(),
            paper_b(),
            row(&[1.0, 1.0, 1.0]),
            Gains::PAPER,
            0.0,
        );
        assert!(matches!(
            e,
            Err(DesignError::SizeMismatch { field: "C", .. })
        ));
        let rect = DMatrix::<f64>::zeros(2, 3);
        let e = Design::new(rect, paper_b(), row(&[1.0, 1.0]), Gains::PAPER, 0.0);
        assert!(matches!(
            e,
            Err(DesignError::SizeMismatch { field: "A", .. })
        ));
        let e = Design::new(
            DMatrix::zeros(0, 0),
            DVector::zeros(0),
            RowDVector::zeros(0),
            Gains::PAPER,
            0.0,
        );
        assert_eq!(e, Err(DesignError::Empty));
    }

    #[test]
    fn rejects_nan_and_inf() {
        let mut a = paper_a();
        a[(1, 0)] = f64::NAN;
        let e = Design::new(a, paper_b(), row(&[1.0, 1.0]), Gains::PAPER, 0.0);
        assert_eq!(
            e,
            Err(DesignError::NotFinite {
                field: "A[2,1]".into()
            })
        );
        let e = Design::new(
            paper_a(),
            paper_b(),
            row(&[1.0, f64::INFINITY]),
            Gains::PAPER,
            0.0,
        );
        assert_eq!(
            e,
            Err(DesignError::NotFinite {
                field: "C[2]".into()
            })
        );
        let mut g = Gains::PAPER;
        g.rho = f64::NAN;
        let e = Design::new(paper_a(), paper_b(), row(&[1.0, 1.0]), g, 0.0);
        assert_eq!(
            e,
            Err(DesignError::NotFinite {
                field: "rho".into()
            })
        );
        let e = Design::new(
            paper_a(),
            paper_b(),
            row(&[1.0, 1.0]),
            Gains::PAPER,
            f64::NAN,
        );
        assert_eq!(e, Err(DesignError::NotFinite { field: "u0".into() }));
    }

    #[test]
    fn sample_period_limits() {
        let d = Design::paper_example();
        let a = d.estimator_bandwidth();
        assert_eq!(d.check_sample_period(1e-3), Ok(None));
        assert!(matches!(
            d.check_sample_period(1.5 / a),
            Ok(Some(SampleWarning::EstimatorOscillates { .. }))
        ));
        assert!(matches!(
            d.check_sample_period(2.0 / a),
            Err(DesignError::EstimatorUnstable { .. })
        ));
        // The messages name every value Ts*a is made of, in numbers for people.
        let e = d.check_sample_period(0.02).unwrap_err().to_string();
        assert!(
            e.contains("sample period 0.02 s")
                && e.contains("Ts*(beta + |CB|*rho/epsilon) = 0.02*(100 + 1*1.2/0.5) = 2.048 >= 2")
                && e.contains("below 0.0195312 s"),
            "{e}"
        );
        let w = d.check_sample_period(0.015).unwrap().unwrap().to_string();
        assert!(
            w.contains("= 1.536 >= 1") && w.contains("below 0.00976562 s"),
            "{w}"
        );
        assert!(matches!(
            d.check_sample_period(0.0),
            Err(DesignError::BadSamplePeriod { .. })
        ));
        assert!(matches!(
            d.check_sample_period(f64::NAN),
            Err(DesignError::BadSamplePeriod { .. })
        ));
    }

    #[test]
    fn third_order_design_zeros() {
        // Triple integrator with C = [1, 3, 2] has zeros at the roots of 2s² + 3s + 1: −0.5 and −1.
        let a = DMatrix::from_row_slice(3, 3, &[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
        let b = DVector::from_column_slice(&[1.0, 0.0, 0.0]);
        let d = Design::new(a, b, row(&[2.0, 3.0, 1.0]), Gains::PAPER, 0.0).unwrap();
        let mut re: Vec<f64> = d.zeros().iter().map(|z| z.re).collect();
        re.sort_by(f64::total_cmp);
        assert!(
            (re[0] + 1.0).abs() < 1e-9 && (re[1] + 0.5).abs() < 1e-9,
            "{re:?}"
        );
    }
}
