//! Implicit (backward-Euler) discretisations of the switching term (docs/maths.md,
//! "The implicit FSMC" and "The implicit super-twisting law"; ablation in docs/implicit.md).
//!
//! * `implicit_fsmc`: the FSMC's estimator, a lag-compensating rate-bounded disturbance
//!   predictor `d_p`, and the reaching law `σ̂̇ = −γσ̂ − δ Sgn σ̂` discretised with `σ̂` and the
//!   set-valued `Sgn` both at the next sample, on the exact zero-order-hold one-step model of
//!   `σ̂`. Closed form: `s_k = proj[−1,1](σ̂_k/(Tδ))`; the next `σ̂` is 0 inside the band
//!   `|σ̂_k| ≤ Tδ` and `(σ̂_k − Tδ s_k)/(1 + Tγ)` outside it.
//! * `implicit_super_twisting`: the super-twisting law on `s = Cξ` with `s`, `w` and `Sgn s`
//!   at the next sample, solved in closed form (a quadratic in `√|s⁺|`).
//!
//! Both laws need the period `T` of the sample they compute for: [`ImplicitFsmc::prepare`]
//! sets it (the FMU does so before each sample; `step` does so itself).

#[cfg(feature = "std")]
use super::design::Design;
use super::fsmc::sgn;
#[cfg(feature = "std")]
use super::fsmc::{Evaluation, Signals, check_limits, check_u0_within};
use crate::storage::Text;
use fsmc_numbers::Readable;
#[cfg(feature = "std")]
use nalgebra::DMatrix;

/// The disturbance predictor of `implicit_fsmc`: a type-3 tracking observer on the
/// estimator's `d̂` (triple pole at `e^{−bandwidth·T}`), whose polynomial is evaluated through
/// the exact inverse of the estimator's lag and two samples ahead, then rate-bounded.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PredictorGains {
    /// Observer bandwidth `ω_o`, rad/s (> 0).
    pub bandwidth: f64,
    /// Bound `R` on the rate of the predicted disturbance, units of `d` per second (> 0;
    /// `+∞`: no bound). It must exceed the largest `|ḋ|` the loop is to follow.
    pub rate_max: f64,
}

impl PredictorGains {
    /// The values the benchmark of docs/implicit.md is tuned with.
    pub const DEFAULT: PredictorGains = PredictorGains {
        bandwidth: 80.0,
        rate_max: 10.0,
    };

    /// `bandwidth` finite and > 0, `rate_max` > 0 (may be `+∞`); the error names the field.
    pub fn validate(&self) -> Result<(), Text> {
        if !(self.bandwidth.is_finite() && self.bandwidth > 0.0) {
            return Err(text!(
                "predictor_bandwidth = {}: must be finite and > 0 (rad/s)",
                Readable(self.bandwidth)
            ));
        }
        if self.rate_max.is_nan() || self.rate_max <= 0.0 {
            return Err(text!(
                "d_rate_max = {}: must be > 0 (units of d per second; inf: no bound)",
                Readable(self.rate_max)
            ));
        }
        Ok(())
    }
}

impl Default for PredictorGains {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// `(λ, γ)` of the benchmark of docs/implicit.md (the paper's design has 2, 2): the implicit
/// law's transient targets need the faster surface and reaching; `report` runs
/// `implicit_fsmc` with them.
pub const BENCHMARK_SURFACE: (f64, f64) = (15.0, 20.0);

/// The closed form of the implicit switching step: with the band `band = Tδ > 0` and
/// `growth = 1 + Tγ ≥ 1`, the unique `(s, σ⁺)` with `s ∈ Sgn(σ⁺)` and
/// `growth·σ⁺ = σ̂ − band·s`. Inside the band `σ⁺` is exactly 0.
#[inline]
pub fn implicit_switching(sigma_hat: f64, band: f64, growth: f64) -> (f64, f64) {
    if sigma_hat.abs() <= band {
        (sigma_hat / band, 0.0)
    } else {
        let s = sgn(sigma_hat);
        (s, (sigma_hat - band * s) / growth)
    }
}

/// The closed form of the implicit super-twisting step: the unique `(s⁺, ν)` with
/// `ν ∈ Sgn(s⁺)` and `(1 + Tk) s⁺ + T k₁ |s⁺|^½ sgn s⁺ + T² k₂ ν = q`.
#[inline]
pub fn implicit_sta_solve(q: f64, ts: f64, k: f64, k1: f64, k2: f64) -> (f64, f64) {
    let c2 = ts * ts * k2;
    if q.abs() <= c2 {
        return (0.0, q / c2);
    }
    let a = 1.0 + ts * k;
    let b = ts * k1;
    let rest = q.abs() - c2;
    // ρ = √|s⁺| > 0 solves a ρ² + b ρ − rest = 0; this form has no cancellation.
    let rho = 2.0 * rest / (b + libm::sqrt(b * b + 4.0 * a * rest));
    (sgn(q) * rho * rho, sgn(q))
}

#[cfg(feature = "std")]
/// Which parts of `implicit_fsmc` run: all of them in the law; the others for the ablation
/// of docs/implicit.md.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Variant {
    /// The implicit switching step (else the paper's explicit `ω` with `sgn σ̂`).
    pub implicit_step: bool,
    /// The predictor `d_p` (else the estimator's raw `d̂`).
    pub predictor: bool,
    /// The exact zero-order-hold one-step model (else its Euler approximation).
    pub exact_model: bool,
}

#[cfg(feature = "std")]
impl Variant {
    pub const FULL: Variant = Variant {
        implicit_step: true,
        predictor: true,
        exact_model: true,
    };
}

#[cfg(feature = "std")]
/// The implicit FSMC's state and the rows precomputed from the design.
#[derive(Clone, Debug)]
pub struct ImplicitFsmc {
    a: DMatrix<f64>,
    b: Vec<f64>,
    c: Vec<f64>,
    ca: Vec<f64>,
    /// `S = C A + λ C`
    surface: Vec<f64>,
    /// `C A² + λ C A`, `C A B + λ C B`: the explicit variant's rate terms.
    surface_rate: Vec<f64>,
    surface_rate_u: f64,
    cb: f64,
    gamma: f64,
    delta: f64,
    beta: f64,
    rho: f64,
    epsilon: f64,
    /// The estimator's linear-regime bandwidth `β + |CB|ρ/ε`.
    estimator_bandwidth: f64,
    predictor: PredictorGains,
    variant: Variant,
    u0: f64,
    u_min: f64,
    u_max: f64,
    /// The period `T` the next evaluation is for, and the one-step rows at it:
    /// `S(Φ − I)/T` and `SΓ/T` (exact zero-order hold, or `SA`, `SB` for Euler).
    period: f64,
    step_row: Vec<f64>,
    step_u: f64,
    // Dynamic state.
    u: f64,
    z_hat: f64,
    /// Observer value, rate, acceleration; the predicted disturbance `d_p`.
    p: f64,
    r: f64,
    acc: f64,
    d_p: f64,
    /// The period of the last sample taken (the observer's propagation step).
    elapsed: f64,
    started: bool,
}

#[cfg(feature = "std")]
fn dot_error(row: &[f64], x: &[f64], x_ref: &[f64]) -> f64 {
    row.iter()
        .zip(x.iter().zip(x_ref))
        .map(|(r, (x, xr))| r * (x - xr))
        .sum()
}

#[cfg(feature = "std")]
/// `ψ(AT) = Σ_k (AT)^k/(k+1)!` (so that `e^{AT} = I + ATψ` and `∫₀^T e^{As} ds = Tψ`):
/// Taylor series at `AT/2^s` with `|AT/2^s| ≤ 1/2`, then `s` doublings
/// `ψ(2X) = ψ(X)(I + e^X)/2`, `e^{2X} = (e^X)²`.
fn phi_function(a: &DMatrix<f64>, ts: f64) -> DMatrix<f64> {
    let n = a.nrows();
    let norm = a.abs().row_sum().max() * ts;
    let mut doublings = 0;
    while norm / 2f64.powi(doublings) > 0.5 && doublings < 1000 {
        doublings += 1;
    }
    let x = a * (ts / 2f64.powi(doublings));
    let identity = DMatrix::<f64>::identity(n, n);
    let mut term = identity.clone();
    let mut psi = identity.clone();
    for k in 1..30 {
        term = &term * &x / (k as f64 + 1.0);
        psi += &term;
    }
    let mut exp = &identity + &x * &psi;
    for _ in 0..doublings {
        psi = &psi * (&identity + &exp) * 0.5;
        exp = &exp * &exp;
    }
    psi
}

#[cfg(feature = "std")]
/// The period the law assumes before it is told one (the FMU's default sample period).
const DEFAULT_PERIOD: f64 = 1e-3;

#[cfg(feature = "std")]
impl ImplicitFsmc {
    pub fn new(design: &Design) -> ImplicitFsmc {
        Self::with_variant(design, PredictorGains::DEFAULT, Variant::FULL)
    }

    pub fn with_variant(
        design: &Design,
        predictor: PredictorGains,
        variant: Variant,
    ) -> ImplicitFsmc {
        let g = design.gains();
        let terms = design.law_terms();
        let mut law = ImplicitFsmc {
            a: design.a().clone(),
            b: design.b().iter().copied().collect(),
            c: design.c().iter().copied().collect(),
            ca: terms.ca.iter().copied().collect(),
            surface: terms.surface.iter().copied().collect(),
            surface_rate: terms.surface_rate.iter().copied().collect(),
            surface_rate_u: terms.surface_rate_u,
            cb: terms.cb,
            gamma: g.gamma,
            delta: g.delta,
            beta: g.beta,
            rho: g.rho,
            epsilon: g.epsilon,
            estimator_bandwidth: design.estimator_bandwidth(),
            predictor,
            variant,
            u0: design.u0(),
            u_min: f64::NEG_INFINITY,
            u_max: f64::INFINITY,
            period: f64::NAN,
            step_row: vec![0.0; design.order()],
            step_u: 0.0,
            u: design.u0(),
            z_hat: 0.0,
            p: 0.0,
            r: 0.0,
            acc: 0.0,
            d_p: 0.0,
            elapsed: 0.0,
            started: false,
        };
        law.prepare(DEFAULT_PERIOD);
        law
    }

    /// The predictor's gains (validated by the caller: [`PredictorGains::validate`]).
    pub fn set_predictor(&mut self, predictor: PredictorGains) {
        self.predictor = predictor;
    }

    pub fn set_u_limits(&mut self, u_min: f64, u_max: f64) -> Result<(), String> {
        check_limits(u_min, u_max)?;
        check_u0_within(self.u0, u_min, u_max)?;
        self.u_min = u_min;
        self.u_max = u_max;
        Ok(())
    }

    /// The period `T` of the coming sample. Recomputes the one-step model when `T` changes
    /// (a matrix exponential; only then does this allocate). `T` must be finite and > 0.
    pub fn prepare(&mut self, ts: f64) {
        if ts == self.period || !(ts.is_finite() && ts > 0.0) {
            return;
        }
        self.period = ts;
        if self.variant.exact_model {
            // Φ − I = A T ψ(AT) and Γ = T ψ(AT) B: the rows are S A ψ and S ψ B, without
            // the cancellation of forming Φ − I.
            let psi = phi_function(&self.a, ts);
            let surface = nalgebra::RowDVector::from_row_slice(&self.surface);
            let row = &surface * &self.a * &psi;
            self.step_row.copy_from_slice(row.as_slice());
            let b = nalgebra::DVector::from_row_slice(&self.b);
            self.step_u = (&surface * &psi * &b)[0];
        } else {
            self.step_row.copy_from_slice(&self.surface_rate);
            self.step_u = self.surface_rate_u;
        }
    }

    /// The period the next evaluation is for.
    pub fn period(&self) -> f64 {
        self.period
    }

    pub fn reset(&mut self) {
        self.u = self.u0;
        self.z_hat = 0.0;
        self.p = 0.0;
        self.r = 0.0;
        self.acc = 0.0;
        self.d_p = 0.0;
        self.elapsed = 0.0;
        self.started = false;
    }

    /// `(u, ẑ, started, p, r, c, d_p, elapsed)` as numbers, for snapshots.
    pub fn state(&self) -> [f64; 8] {
        [
            self.u,
            self.z_hat,
            if self.started { 1.0 } else { 0.0 },
            self.p,
            self.r,
            self.acc,
            self.d_p,
            self.elapsed,
        ]
    }

    /// Restores a state taken with [`ImplicitFsmc::state`]; refuses one the law cannot be in
    /// (a non-finite number, `u` outside the limits, `started` not 0 or 1, a negative
    /// period, anything but `u0` and zeros before the first sample) and then changes nothing.
    pub fn set_state(&mut self, state: [f64; 8]) -> Result<(), String> {
        let [u, z_hat, started, p, r, acc, d_p, elapsed] = state;
        let before_first = started == 0.0
            && [z_hat, p, r, acc, d_p, elapsed].iter().all(|v| *v == 0.0)
            && u == self.u0;
        let consistent = state.iter().all(|v| v.is_finite())
            && (self.u_min..=self.u_max).contains(&u)
            && elapsed >= 0.0
            && (before_first || (started == 1.0 && elapsed > 0.0));
        if !consistent {
            return Err(format!(
                "implicit_fsmc state (u, z_hat, started, p, r, c, d_p, elapsed) = ({}) is not one the law can be in",
                state.map(|v| Readable(v).to_string()).join(", ")
            ));
        }
        self.u = u;
        self.z_hat = z_hat;
        self.started = started == 1.0;
        self.p = p;
        self.r = r;
        self.acc = acc;
        self.d_p = d_p;
        self.elapsed = elapsed;
        Ok(())
    }

    pub fn signals(&self, x: &[f64], x_ref: &[f64]) -> Signals {
        self.evaluate(x, x_ref).signals
    }

    /// One sample of `ts` seconds: [`ImplicitFsmc::prepare`], evaluate, advance.
    pub fn step(&mut self, x: &[f64], x_ref: &[f64], ts: f64) -> Signals {
        self.prepare(ts);
        let evaluation = self.evaluate(x, x_ref);
        self.advance(&evaluation, ts)
    }

    /// The law at the current state for `x` and the prepared period. Does not change the
    /// controller.
    #[inline]
    pub fn evaluate(&self, x: &[f64], x_ref: &[f64]) -> Evaluation {
        debug_assert_eq!(x.len(), self.c.len());
        let t = self.period;
        let z = dot_error(&self.c, x, x_ref);
        let z_hat = if self.started { self.z_hat } else { z };
        let e = z - z_hat;
        let v = sgn(self.cb) * self.rho * e / (e.abs() + self.epsilon);
        let d_hat = self.beta * e / self.cb + v;
        let predictor = self.predict(d_hat, t);
        let d_p = if self.variant.predictor {
            predictor[3]
        } else {
            d_hat
        };
        let sigma_hat = dot_error(&self.surface, x, x_ref) + self.cb * (self.u + d_p);
        let omega = if self.variant.implicit_step {
            // The next σ̂ with ω = 0 (ξ moves under the held u and d_p; u_{k+1} = u_k):
            // a = σ̂_k + S(Φ − I)ξ + SΓ(u + d_p); with ω it is a + T·CB·ω.
            let next_without_omega = sigma_hat
                + t * (dot_error(&self.step_row, x, x_ref) + self.step_u * (self.u + d_p));
            let (_, next) = implicit_switching(sigma_hat, t * self.delta, 1.0 + t * self.gamma);
            (next - next_without_omega) / (t * self.cb)
        } else {
            (-dot_error(&self.surface_rate, x, x_ref)
                - self.surface_rate_u * self.u
                - self.gamma * sigma_hat
                - self.delta * sgn(sigma_hat))
                / self.cb
        };
        let z_hat_rate = dot_error(&self.ca, x, x_ref) + self.beta * e + self.cb * (self.u + v);
        Evaluation {
            signals: Signals {
                u: self.u,
                omega,
                sigma_hat,
                d_hat,
            },
            z_hat,
            z_hat_rate,
            predictor,
            period: t,
            ..Evaluation::default()
        }
    }

    /// The observer `(p, r, c)` updated with `d̂_k` and the predicted `d_p`, for a sample of
    /// period `t`.
    #[inline]
    fn predict(&self, d_hat: f64, t: f64) -> [f64; 4] {
        if !self.started {
            return [d_hat, 0.0, 0.0, d_hat];
        }
        let h = self.elapsed;
        let theta = (-self.predictor.bandwidth * h).exp();
        let one = 1.0 - theta;
        // Gains placing the observer's three poles at θ.
        let l1 = 1.0 - theta * theta * theta;
        let l2 = 1.5 * one * one * (1.0 + theta) / h;
        let l3 = one * one * one / (h * h);
        let p_pred = self.p + h * self.r + 0.5 * h * h * self.acc;
        let r_pred = self.r + h * self.acc;
        let innovation = d_hat - p_pred;
        let p = p_pred + l1 * innovation;
        let r = r_pred + l2 * innovation;
        let acc = self.acc + l3 * innovation;
        // The estimator lags d by a first-order filter of bandwidth a: its exact sampled
        // inverse is a lead of (1 − aT)/a; u chosen now acts over the next sample, centred
        // 2T after the newest information (d over the last sample).
        let a = self.estimator_bandwidth;
        let lead = (1.0 - a * h) / a;
        let horizon = 2.0 * t;
        let target = p
            + (lead + horizon) * r
            + (lead * horizon - 0.5 * lead * h + 0.5 * horizon * horizon) * acc;
        let bound = self.predictor.rate_max * h;
        let d_p = self.d_p + (target - self.d_p).clamp(-bound, bound);
        [p, r, acc, d_p]
    }

    /// Advances the state by `ts` (the period the evaluation was made for) with an
    /// evaluation of the current state. Returns the evaluation's signals.
    #[inline]
    pub fn advance(&mut self, evaluation: &Evaluation, ts: f64) -> Signals {
        debug_assert!(ts == evaluation.period, "advance with the prepared period");
        let signals = evaluation.signals;
        self.u = (self.u + ts * signals.omega).clamp(self.u_min, self.u_max);
        self.z_hat = evaluation.z_hat + ts * evaluation.z_hat_rate;
        [self.p, self.r, self.acc, self.d_p] = evaluation.predictor;
        self.elapsed = ts;
        self.started = true;
        signals
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A tiny deterministic generator (the tests need no crate for it).
    struct Lcg(u64);
    impl Lcg {
        fn uniform(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
        fn range(&mut self, lo: f64, hi: f64) -> f64 {
            lo + (hi - lo) * self.uniform()
        }
    }

    fn proj(v: f64) -> f64 {
        v.clamp(-1.0, 1.0)
    }

    /// Bisection on a strictly decreasing function `f`, from a doubling bracket.
    fn bisect_decreasing(f: impl Fn(f64) -> f64) -> f64 {
        let mut span = 1.0;
        while f(-span) <= 0.0 || f(span) >= 0.0 {
            span *= 2.0;
            assert!(span < 1e300, "no bracket");
        }
        let (mut lo, mut hi) = (-span, span);
        for _ in 0..400 {
            let mid = 0.5 * (lo + hi);
            if mid == lo || mid == hi {
                break;
            }
            if f(mid) > 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }

    /// The implicit switching relation `growth·y = σ̂ − band·s`, `s ∈ Sgn(y)`, solved by a
    /// root finder on its projection form `s = proj(s + y/band)` (which does not use the
    /// closed form): with `s(y) = (σ̂ − growth·y)/band`, `R(y) = s(y) − proj(s(y) + y/band)`
    /// is strictly decreasing in `y`.
    fn switching_by_bisection(sigma_hat: f64, band: f64, growth: f64) -> f64 {
        bisect_decreasing(|y| {
            let s = (sigma_hat - growth * y) / band;
            s - proj(s + y / band)
        })
    }

    /// The closed form against the root finder at random states (about a third inside the
    /// band); a mutant (the explicit `sgn`, or a doubled band) is told apart by orders of
    /// magnitude on the same scale.
    #[test]
    fn switching_closed_form_solves_the_implicit_relation() {
        let mut rng = Lcg(7);
        let (mut worst, mut inside, mut worst_explicit, mut worst_doubled) =
            (0.0f64, 0, 0.0f64, 0.0f64);
        for case in 0..5000 {
            let ts = 10f64.powf(rng.range(-4.0, -1.3));
            let delta = 10f64.powf(rng.range(-1.0, 2.0));
            let gamma = rng.range(0.0, 50.0);
            let scale = if case % 2 == 0 {
                1.0
            } else {
                10f64.powf(rng.range(-7.0, -2.0))
            };
            let sigma_hat = rng.range(-5.0, 5.0) * scale;
            let (band, growth) = (ts * delta, 1.0 + ts * gamma);
            let (s, next) = implicit_switching(sigma_hat, band, growth);
            let reference = switching_by_bisection(sigma_hat, band, growth);
            let scale_free = |y: f64| (y - reference).abs() / (1.0 + sigma_hat.abs());
            worst = worst.max(scale_free(next));
            // The relation itself, and s ∈ Sgn(σ⁺).
            assert!(
                (growth * next - (sigma_hat - band * s)).abs() <= 1e-14 * (1.0 + sigma_hat.abs())
            );
            if sigma_hat.abs() <= band {
                inside += 1;
                assert_eq!(next, 0.0);
                assert!(s.abs() <= 1.0);
            } else {
                assert_eq!(s, sgn(next));
            }
            let explicit = (sigma_hat - band * sgn(sigma_hat)) / growth;
            worst_explicit = worst_explicit.max(scale_free(explicit));
            worst_doubled = worst_doubled.max(scale_free(
                implicit_switching(sigma_hat, 2.0 * band, growth).1,
            ));
        }
        assert!(worst <= 1e-13, "closed form vs root finder: {worst:e}");
        assert!(
            inside > 1000 && inside < 4000,
            "{inside} of 5000 inside the band"
        );
        assert!(
            worst_explicit > 1e-6 && worst_doubled > 1e-6,
            "{worst_explicit:e} {worst_doubled:e}"
        );
    }

    /// The implicit super-twisting relation solved by bisection on its projection form:
    /// `ν(y) = (q − (1 + Tk) y − T k₁ |y|^½ sgn y)/(T² k₂)`, `R(y) = ν(y) − proj(ν(y) + y)`.
    #[test]
    fn super_twisting_closed_form_solves_the_implicit_relation() {
        let mut rng = Lcg(11);
        let (mut worst, mut inside) = (0.0f64, 0);
        for _ in 0..5000 {
            let ts = 10f64.powf(rng.range(-4.0, -1.3));
            let k = rng.range(0.0, 10.0);
            let l = 10f64.powf(rng.range(-1.0, 2.0));
            let (k1, k2) = (1.5 * l.sqrt(), 1.1 * l);
            let q = rng.range(-1.0, 1.0) * 10f64.powf(rng.range(-9.0, 1.0));
            let (s_plus, nu) = implicit_sta_solve(q, ts, k, k1, k2);
            let c2 = ts * ts * k2;
            let nu_of = |y: f64| (q - (1.0 + ts * k) * y - ts * k1 * y.abs().sqrt() * sgn(y)) / c2;
            let reference = bisect_decreasing(|y| nu_of(y) - proj(nu_of(y) + y));
            worst = worst.max((s_plus - reference).abs() / (1.0 + q.abs()));
            // ν at the closed form's s⁺ (|s|^½ is not Lipschitz at 0: the bisection's last
            // bracket around an exact 0 would not do).
            let nu_error = (nu - proj(nu_of(s_plus))).abs() * c2 / (1.0 + q.abs());
            assert!(
                nu_error <= 1e-13,
                "nu: {nu_error:e} at q = {q:e}, T = {ts:e}"
            );
            if s_plus == 0.0 {
                inside += 1;
                assert!(nu.abs() <= 1.0);
            } else {
                assert_eq!(nu, sgn(s_plus));
            }
        }
        assert!(worst <= 1e-13, "closed form vs root finder: {worst:e}");
        assert!(inside > 500, "{inside} inside");
    }

    /// The law's ω places the predicted next σ̂ where the closed form says, for the exact
    /// one-step model: σ̂_{k+1}(ω) = a + T·CB·ω is checked by stepping the one-step model
    /// itself (Φ, Γ from a fine RK4 integration of the paper plant).
    #[test]
    #[cfg(feature = "std")]
    fn omega_reaches_the_implicit_next_sigma() {
        let design = Design::paper_example();
        let mut law = ImplicitFsmc::new(&design);
        let ts = 2e-3;
        law.prepare(ts);
        let (x, x_ref) = ([0.3, -0.2], [0.0, 0.0]);
        let ev = law.evaluate(&x, &x_ref);
        // At the first sample d_p = d̂ = 0, u = u0 = 0: ξ_{k+1} = Φ ξ_k.
        let mut xi = [x[0], x[1]];
        let substeps = 2000;
        let h = ts / substeps as f64;
        let f = |v: [f64; 2]| [2.0 * v[0], v[0]];
        for _ in 0..substeps {
            let k1 = f(xi);
            let k2 = f([xi[0] + 0.5 * h * k1[0], xi[1] + 0.5 * h * k1[1]]);
            let k3 = f([xi[0] + 0.5 * h * k2[0], xi[1] + 0.5 * h * k2[1]]);
            let k4 = f([xi[0] + h * k3[0], xi[1] + h * k3[1]]);
            for i in 0..2 {
                xi[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
        // S = CA + λC = [3 + λ, λ] with λ = 2; CB = 1.
        let u_next = ts * ev.signals.omega;
        let next = 5.0 * xi[0] + 2.0 * xi[1] + u_next;
        let sigma = ev.signals.sigma_hat;
        let (_, expected) = implicit_switching(sigma, ts * 16.08, 1.0 + ts * 2.0);
        assert!((next - expected).abs() < 1e-11, "{next} vs {expected}");
    }

    #[test]
    #[cfg(feature = "std")]
    fn state_round_trips_and_is_checked() {
        let design = Design::paper_example();
        let mut law = ImplicitFsmc::new(&design);
        assert!(law.set_state(law.state()).is_ok());
        for k in 0..5 {
            law.step(&[0.1 * k as f64, 0.2], &[0.0; 2], 1e-3);
        }
        let saved = law.state();
        let next = law.signals(&[0.4, 0.2], &[0.0; 2]);
        law.step(&[0.4, 0.2], &[0.0; 2], 1e-3);
        law.set_state(saved).unwrap();
        assert_eq!(law.signals(&[0.4, 0.2], &[0.0; 2]), next);
        let mut bad = saved;
        bad[7] = -1.0;
        assert!(
            law.set_state(bad)
                .unwrap_err()
                .contains("implicit_fsmc state")
        );
        bad = saved;
        bad[4] = f64::NAN;
        assert!(law.set_state(bad).is_err());
        assert_eq!(law.state(), saved);
        assert!(PredictorGains::DEFAULT.validate().is_ok());
        let no_bound = PredictorGains {
            rate_max: f64::INFINITY,
            ..PredictorGains::DEFAULT
        };
        assert!(no_bound.validate().is_ok());
        let bad = PredictorGains {
            bandwidth: 0.0,
            ..PredictorGains::DEFAULT
        };
        assert!(
            bad.validate()
                .unwrap_err()
                .starts_with("predictor_bandwidth")
        );
    }
}
