//! The sampled filtered sliding mode controller (docs/maths.md, "Sampled time").
//!
//! Per sample, with `ξ = x − x_ref`, `z = Cξ`, `e = z − ẑ`:
//! `v = sgn(CB) ρ e/(|e|+ε)`, `d̂ = βe/CB + v`, `σ̂ = (CA+λC)ξ + CB(u + d̂)`,
//! `ω = (1/CB)[−(CA²+λCA)ξ − (CAB+λCB)u − γσ̂ − δ sgn σ̂]`, then explicit Euler:
//! `u ← u + Ts ω`, `ẑ ← ẑ + Ts (CAξ + βe + CB(u + v))`.

use super::design::Design;
use crate::storage::{List, Text};
use fsmc_numbers::Readable;

/// What the controller produces at one sample.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Signals {
    /// Control sent to the plant (the integrator state, held over the sample).
    pub u: f64,
    /// The switching signal, `u̇`.
    pub omega: f64,
    /// Estimated sliding variable.
    pub sigma_hat: f64,
    /// Estimated matched disturbance.
    pub d_hat: f64,
}

/// One evaluation of the law at a controller state ([`Fsmc::evaluate`]): the signals and
/// what advancing the state needs. Baseline laws use only `signals`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Evaluation {
    pub signals: Signals,
    /// The estimator state `ẑ` the evaluation used (`Cξ` at the first sample).
    pub z_hat: f64,
    /// `ẑ̇` at this sample.
    pub z_hat_rate: f64,
    /// `implicit_fsmc`: the predictor's next `(p, r, c, d_p)`.
    pub predictor: [f64; 4],
    /// The sample period the evaluation is for (laws that need it; 0 for the others).
    pub period: f64,
    /// Integral action: the clipped integrand of this sample.
    pub integrand: f64,
}

/// Controller state and the row vectors precomputed from the design, so that a sample
/// is a handful of dot products and no allocation.
#[derive(Clone, Debug)]
pub struct Fsmc {
    /// Per state `i`, the law's four rows side by side: `[C, C A + λ C, C A² + λ C A, C A]`
    /// at column `i`, so that a sample reads them in one pass.
    rows: List<[f64; 4]>,
    cb: f64,
    /// `C A B + λ C B`
    surface_rate_u: f64,
    delta: f64,
    beta: f64,
    /// `sgn(CB) ρ`, the first factor of the estimator's switching term (computed once).
    signed_rho: f64,
    epsilon: f64,
    /// Not next to `surface_rate_u`: the compiler paired the adjacent two in one packed
    /// multiplication (`CAB + λCB` times `u`, `γ` times `σ̂`), which put shuffles of `σ̂` on
    /// the sample's critical path.
    gamma: f64,
    u0: f64,
    u: f64,
    z_hat: f64,
    /// `ẑ` is set to `Cξ` at the first sample, so that `e(0) = 0`.
    started: bool,
    /// Actuator limits (±∞ when unlimited): see [`Fsmc::set_u_limits`].
    u_min: f64,
    u_max: f64,
}

/// `u_min < u_max`, neither NaN (infinite bounds mean no limit).
pub fn check_limits(u_min: f64, u_max: f64) -> Result<(), Text> {
    if u_min < u_max {
        Ok(())
    } else {
        Err(text!(
            "the actuator limits u_min = {}, u_max = {} need u_min < u_max",
            Readable(u_min),
            Readable(u_max)
        ))
    }
}

/// `u_min ≤ u0 ≤ u_max`: the integrator starts where the actuator can be (a `u0` outside
/// would be sent to the plant as it is at the first sample, beyond the limit).
pub fn check_u0_within(u0: f64, u_min: f64, u_max: f64) -> Result<(), Text> {
    if (u_min..=u_max).contains(&u0) {
        Ok(())
    } else {
        Err(text!(
            "u0 = {} lies outside the actuator limits [u_min, u_max] = [{}, {}]",
            Readable(u0),
            Readable(u_min),
            Readable(u_max)
        ))
    }
}

/// Sign with `sgn(0) = 0` (unlike `f64::signum`).
#[inline]
pub fn sgn(v: f64) -> f64 {
    if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// `δ sgn(σ̂)` for a gain `δ > 0` (checked with the design), without the multiplication:
/// `±δ` by the sign of `σ̂`, 0 at `σ̂ = ±0` and NaN, bit for bit `δ · sgn(σ̂)`. The product
/// made the compiler pair `sgn(σ̂)` with `γ σ̂` in one packed multiplication, so `γ σ̂`
/// waited for the sign on the sample's critical path. Two tests of the sign (as gcc compiles
/// the C build's product) rather than `copysign` behind a test of `σ̂ = 0`: the branch is
/// off the chain, where the sign copy's logic operations were on it.
#[inline(always)]
fn switching_term(delta: f64, sigma_hat: f64) -> f64 {
    if sigma_hat > 0.0 {
        delta
    } else if sigma_hat < 0.0 {
        -delta
    } else {
        0.0
    }
}

/// `(C ξ, (CA + λC) ξ, (CA² + λCA) ξ, CA ξ)` for `ξ = x − x_ref`: the law's four products
/// in one pass over the states (one subtraction per state, not four loops). Each sum runs
/// over the states in order from −0, as `Iterator::sum` does, so the result is bit for bit
/// that of four separate sums. Orders up to 4 take the same sums unrolled (their length
/// known, no loop).
#[inline(always)]
fn error_products(rows: &[[f64; 4]], x: &[f64], x_ref: &[f64]) -> [f64; 4] {
    match rows.len() {
        1 => products_of_order::<1>(rows, x, x_ref),
        2 => products_of_order::<2>(rows, x, x_ref),
        3 => products_of_order::<3>(rows, x, x_ref),
        4 => products_of_order::<4>(rows, x, x_ref),
        _ => products(rows, x, x_ref),
    }
}

#[inline(always)]
fn products_of_order<const N: usize>(rows: &[[f64; 4]], x: &[f64], x_ref: &[f64]) -> [f64; 4] {
    match (
        <&[[f64; 4]; N]>::try_from(rows),
        <&[f64; N]>::try_from(x),
        <&[f64; N]>::try_from(x_ref),
    ) {
        (Ok(rows), Ok(x), Ok(x_ref)) => products(rows, x, x_ref),
        _ => products(rows, x, x_ref),
    }
}

/// [`error_products`] of order `N` with `x` then `x_ref` at the start of `inputs`.
#[inline(always)]
fn products_side_by_side<const N: usize>(rows: &[[f64; 4]], inputs: &[f64]) -> [f64; 4] {
    // One length test for both: after it, the lengths of `x` and `x_ref` are known.
    let (Ok(rows), Some(inputs)) = (<&[[f64; 4]; N]>::try_from(rows), inputs.get(..2 * N)) else {
        panic!("order {N}: {} rows, {} inputs", rows.len(), inputs.len());
    };
    let (x, x_ref) = inputs.split_at(N);
    match (<&[f64; N]>::try_from(x), <&[f64; N]>::try_from(x_ref)) {
        (Ok(x), Ok(x_ref)) => products(rows, x, x_ref),
        _ => unreachable!("2N inputs split at N"),
    }
}

/// [`products_side_by_side`] for an order other than 2 (out of line: the usual order is
/// told from the others by one test).
#[inline(never)]
fn products_of_any_order(rows: &[[f64; 4]], inputs: &[f64]) -> [f64; 4] {
    match rows.len() {
        1 => products_side_by_side::<1>(rows, inputs),
        3 => products_side_by_side::<3>(rows, inputs),
        4 => products_side_by_side::<4>(rows, inputs),
        n => {
            let (x, x_ref) = inputs[..2 * n].split_at(n);
            products(rows, x, x_ref)
        }
    }
}

#[inline(always)]
fn products(rows: &[[f64; 4]], x: &[f64], x_ref: &[f64]) -> [f64; 4] {
    let mut sums = [-0.0; 4];
    for (row, (x, xr)) in rows.iter().zip(x.iter().zip(x_ref)) {
        let xi = x - xr;
        for (sum, r) in sums.iter_mut().zip(row) {
            *sum += r * xi;
        }
    }
    sums
}

impl Fsmc {
    pub fn new(design: &Design) -> Fsmc {
        let g = design.gains();
        let terms = design.law_terms();
        Fsmc {
            rows: (design.c().iter().zip(terms.surface.iter()))
                .zip(terms.surface_rate.iter().zip(terms.ca.iter()))
                .map(|((c, s), (r, a))| [*c, *s, *r, *a])
                .collect(),
            cb: terms.cb,
            surface_rate_u: terms.surface_rate_u,
            gamma: g.gamma,
            delta: g.delta,
            beta: g.beta,
            signed_rho: sgn(terms.cb) * g.rho,
            epsilon: g.epsilon,
            u0: design.u0(),
            u: design.u0(),
            z_hat: 0.0,
            started: false,
            u_min: f64::NEG_INFINITY,
            u_max: f64::INFINITY,
        }
    }

    /// Actuator limits: after each sample `u` is clamped to `[u_min, u_max]`, so the integrator
    /// stops at a limit (no wind-up) and leaves it as soon as `ω` points back inside. The
    /// estimator sees the clamped `u`, which is what the plant receives. `u0` must lie within
    /// the limits.
    pub fn set_u_limits(&mut self, u_min: f64, u_max: f64) -> Result<(), Text> {
        check_limits(u_min, u_max)?;
        check_u0_within(self.u0, u_min, u_max)?;
        self.u_min = u_min;
        self.u_max = u_max;
        Ok(())
    }

    /// Number of plant states the controller expects.
    pub fn order(&self) -> usize {
        self.rows.len()
    }

    /// Back to the state before the first sample.
    pub fn reset(&mut self) {
        self.u = self.u0;
        self.z_hat = 0.0;
        self.started = false;
    }

    /// The integrator state `u`.
    pub fn u(&self) -> f64 {
        self.u
    }

    /// The estimator state `ẑ` (equal to `Cξ` before the first sample).
    pub fn z_hat(&self) -> Option<f64> {
        self.started.then_some(self.z_hat)
    }

    /// The dynamic state `(u, ẑ, started)` as numbers, for snapshots.
    pub fn state(&self) -> [f64; 3] {
        [self.u, self.z_hat, if self.started { 1.0 } else { 0.0 }]
    }

    /// Restores a state taken with [`Fsmc::state`]; refuses one this controller cannot be in
    /// (`u` outside the limits, a non-finite number, `started` not 0 or 1, `ẑ ≠ 0` before
    /// the first sample) and then changes nothing.
    pub fn set_state(&mut self, state: [f64; 3]) -> Result<(), Text> {
        let [u, z_hat, started] = state;
        if !(u.is_finite() && z_hat.is_finite()) {
            return Err(text!(
                "FSMC state u = {}, z_hat = {} is not finite",
                Readable(u),
                Readable(z_hat)
            ));
        }
        if !(self.u_min..=self.u_max).contains(&u) {
            return Err(text!(
                "FSMC state u = {} lies outside [u_min, u_max] = [{}, {}]",
                Readable(u),
                Readable(self.u_min),
                Readable(self.u_max)
            ));
        }
        if !(started == 0.0 || started == 1.0) || (started == 0.0 && z_hat != 0.0) {
            return Err(text!(
                "FSMC state started = {}, z_hat = {} is not one the controller can be in",
                Readable(started),
                Readable(z_hat)
            ));
        }
        self.u = u;
        self.z_hat = z_hat;
        self.started = started == 1.0;
        Ok(())
    }

    /// The signals at the current sample for measurement `x`, without advancing.
    pub fn signals(&self, x: &[f64], x_ref: &[f64]) -> Signals {
        self.evaluate(x, x_ref).signals
    }

    /// One sample: computes the signals for measurement `x` and advances `u` and `ẑ` by `ts`.
    /// Returns the signals of this sample (with `u` as applied during it).
    pub fn step(&mut self, x: &[f64], x_ref: &[f64], ts: f64) -> Signals {
        let evaluation = self.evaluate(x, x_ref);
        self.advance(&evaluation, ts)
    }

    /// Advances `u` and `ẑ` by `ts` with an evaluation of the current state
    /// ([`Fsmc::evaluate`], not advanced since): `step(x, x_ref, ts)` is
    /// `advance(&evaluate(x, x_ref), ts)`. Returns the evaluation's signals.
    #[inline]
    pub fn advance(&mut self, evaluation: &Evaluation, ts: f64) -> Signals {
        let Evaluation {
            signals,
            z_hat,
            z_hat_rate,
            ..
        } = *evaluation;
        // `clamp` without its panic check of the limits' order (set_u_limits ensures
        // u_min < u_max), as two selects that each compile to one `maxsd`/`minsd` instead of
        // branches on the sample's critical path. The same value as the chained `if`s: below
        // u_min the second select keeps u_min (< u_max); a NaN `u` passes both unchanged.
        let u = self.u + ts * signals.omega;
        let u = if u < self.u_min { self.u_min } else { u };
        self.u = if u > self.u_max { self.u_max } else { u };
        self.z_hat = z_hat + ts * z_hat_rate;
        self.started = true;
        signals
    }

    /// The law at the current state for measurement `x`: signals, the estimator state used,
    /// and `ẑ̇` (what [`Fsmc::advance`] needs). Does not change the controller.
    #[inline(always)]
    pub fn evaluate(&self, x: &[f64], x_ref: &[f64]) -> Evaluation {
        debug_assert_eq!(x.len(), self.rows.len());
        debug_assert_eq!(x_ref.len(), self.rows.len());
        self.evaluate_with(error_products(&self.rows, x, x_ref))
    }

    /// [`Fsmc::evaluate`] with `x` and `x_ref` side by side: `inputs` starts with `x` and then
    /// `x_ref` (as an FMU's value store holds them; it may go on after them). For orders up to
    /// 4 the order is matched once and the inputs are read at offsets known to the compiler,
    /// one length test for both. Panics if `inputs` holds fewer than twice the order.
    #[inline(always)]
    pub fn evaluate_side_by_side(&self, inputs: &[f64]) -> Evaluation {
        let products = if self.rows.len() == 2 {
            products_side_by_side::<2>(&self.rows, inputs)
        } else {
            products_of_any_order(&self.rows, inputs)
        };
        self.evaluate_with(products)
    }

    /// The law from the four products of [`error_products`].
    #[inline(always)]
    fn evaluate_with(&self, [z, surface_x, surface_rate_x, ca_x]: [f64; 4]) -> Evaluation {
        let z_hat = if self.started { self.z_hat } else { z };
        let e = z - z_hat;
        let v = self.signed_rho * e / (e.abs() + self.epsilon);
        let d_hat = self.beta * e / self.cb + v;
        let sigma_hat = surface_x + self.cb * (self.u + d_hat);
        let omega = (-surface_rate_x
            - self.surface_rate_u * self.u
            - self.gamma * sigma_hat
            - switching_term(self.delta, sigma_hat))
            / self.cb;
        let z_hat_rate = ca_x + self.beta * e + self.cb * (self.u + v);
        Evaluation {
            signals: Signals {
                u: self.u,
                omega,
                sigma_hat,
                d_hat,
            },
            z_hat,
            z_hat_rate,
            ..Evaluation::default()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Gains;
    use nalgebra::{DMatrix, DVector, RowDVector};

    /// A stable, controllable design of order `n` (`A = −diag(1..n)` with a 0.1 coupling to
    /// the next state and 1e-3 elsewhere, `B = 1`, `C = 1/n`).
    fn design(n: usize) -> Design {
        let a = DMatrix::from_fn(n, n, |i, j| {
            if i == j {
                -((i + 1) as f64)
            } else if j == i + 1 {
                0.1
            } else {
                1e-3
            }
        });
        let c = RowDVector::from_element(n, 1.0 / n as f64);
        Design::new(a, DVector::from_element(n, 1.0), c, Gains::PAPER, 0.0).expect("design")
    }

    fn bits(e: &Evaluation) -> [u64; 6] {
        let s = e.signals;
        [s.u, s.omega, s.sigma_hat, s.d_hat, e.z_hat, e.z_hat_rate].map(f64::to_bits)
    }

    #[test]
    fn side_by_side_inputs_give_the_law_of_separate_ones_bit_for_bit() {
        // Orders 1 to 4 take the unrolled path, 5 and 6 the loop; the store goes on after
        // x_ref (parameters), which must not be read.
        for n in 1..=6 {
            let mut fsmc = Fsmc::new(&design(n));
            for k in 0..5 {
                let x: Vec<f64> = (0..n)
                    .map(|i| 0.3 * (k + 1) as f64 - 0.17 * i as f64)
                    .collect();
                let x_ref: Vec<f64> = (0..n).map(|i| 0.05 * i as f64 - 0.01 * k as f64).collect();
                let mut store = [x.as_slice(), &x_ref, &[f64::NAN, 7.0]].concat();
                let separate = fsmc.evaluate(&x, &x_ref);
                let side_by_side = fsmc.evaluate_side_by_side(&store);
                assert_eq!(
                    bits(&side_by_side),
                    bits(&separate),
                    "order {n}, sample {k}"
                );
                store.truncate(2 * n);
                assert_eq!(bits(&fsmc.evaluate_side_by_side(&store)), bits(&separate));
                fsmc.advance(&separate, 1e-3);
            }
        }
    }

    /// `switching_term(δ, σ̂)` is `δ · sgn(σ̂)` bit for bit, for positive gains and every
    /// kind of `σ̂` (signed zeros, subnormals, huge values, infinities, NaN).
    #[test]
    fn the_switching_term_is_delta_times_the_sign() {
        let sigmas = [
            0.0,
            -0.0,
            f64::MIN_POSITIVE / 4.0,
            -f64::MIN_POSITIVE / 4.0,
            1e-300,
            -3.5,
            2.0,
            f64::MAX,
            -f64::MAX,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            -f64::NAN,
        ];
        for delta in [16.08, 1e-300, f64::MIN_POSITIVE, 1.0, 1e300, f64::MAX] {
            for sigma in sigmas {
                assert_eq!(
                    switching_term(delta, sigma).to_bits(),
                    (delta * sgn(sigma)).to_bits(),
                    "delta {delta:e}, sigma {sigma:e}"
                );
            }
        }
    }

    #[test]
    #[should_panic]
    fn side_by_side_inputs_shorter_than_twice_the_order_panic() {
        let fsmc = Fsmc::new(&design(2));
        fsmc.evaluate_side_by_side(&[1.0, 2.0, 3.0]);
    }
}
