//! Baseline sliding mode laws beside the FSMC (docs/maths.md, "The baseline laws"), all on
//! the surface `s = Cξ`, `ξ = x − x_ref`, of the same design:
//!
//! * `smc`: classic first-order SMC, `u = −(CB)⁻¹ (CAξ + k s + δc sgn s)`;
//! * `boundary_layer`: the same with `sat(s/φ)` in place of `sgn s`;
//! * `super_twisting`: `u = (CB)⁻¹ (−CAξ − k s − k₁ |s|^½ sgn s + w)`, `ẇ = −k₂ sgn s`,
//!   `k₁ = 1.5 √L`, `k₂ = 1.1 L` (explicit Euler for `w` over each sample);
//! * `implicit_super_twisting`: the same gains, discretised implicitly
//!   ([`super::implicit::implicit_sta_solve`]).
//!
//! These laws are static in `x` (except `w`): `u` at a sample is computed from `x` at that
//! sample and held over it. [`Controller`] puts them and the [`Fsmc`] behind one interface
//! with the same [`Signals`]:
//!
//! * `u`: the control held over the sample;
//! * `omega`: for the FSMC `u̇ = ω`; for the static laws the backward difference
//!   `(u_k − u_{k−1}) / Ts` of the sampled `u` (0 at the first sample);
//! * `sigma_hat`: the law's sliding variable: `σ̂` for the FSMC, `s = Cξ` for the others;
//! * `d_hat`: the FSMC's estimate `d̂`; 0 for the others (they have no estimator).

use super::design::Design;
use super::fsmc::{Evaluation, Fsmc, Signals, sgn};
#[cfg(feature = "std")]
use super::implicit::ImplicitFsmc;
use super::implicit::{PredictorGains, implicit_sta_solve};
#[cfg(feature = "std")]
use super::integral::{IntegralAction, IntegralFsmc};
use crate::storage::{Row, Text};
use core::fmt;
use fsmc_numbers::Readable;

/// Which law a controller runs; the discriminant is the FMI enumeration value.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Law {
    #[default]
    Fsmc = 1,
    Smc = 2,
    BoundaryLayer = 3,
    SuperTwisting = 4,
    ImplicitFsmc = 5,
    ImplicitSuperTwisting = 6,
}

impl Law {
    pub const ALL: [Law; 6] = [
        Law::Fsmc,
        Law::Smc,
        Law::BoundaryLayer,
        Law::SuperTwisting,
        Law::ImplicitFsmc,
        Law::ImplicitSuperTwisting,
    ];

    /// The enumeration item name.
    pub fn name(self) -> &'static str {
        match self {
            Law::Fsmc => "fsmc",
            Law::Smc => "smc",
            Law::BoundaryLayer => "boundary_layer",
            Law::SuperTwisting => "super_twisting",
            Law::ImplicitFsmc => "implicit_fsmc",
            Law::ImplicitSuperTwisting => "implicit_super_twisting",
        }
    }

    pub fn description(self) -> &'static str {
        match self {
            Law::Fsmc => "filtered SMC: integrator du/dt = omega, disturbance estimator",
            Law::Smc => "classic first-order SMC on s = Cx: u = -(CA x + k s + delta_c sgn s)/CB",
            Law::BoundaryLayer => "first-order SMC with sat(s/phi) in place of sgn(s)",
            Law::SuperTwisting => {
                "super-twisting: u = (-CA x - k s - k1 |s|^0.5 sgn s + w)/CB, dw/dt = -k2 sgn s"
            }
            Law::ImplicitFsmc => {
                "FSMC with the switching term discretised implicitly (proj[-1,1] of the next \
                 sigma_hat) and a lag-compensating disturbance predictor"
            }
            Law::ImplicitSuperTwisting => {
                "super-twisting discretised implicitly (s, w and sgn s at the next sample)"
            }
        }
    }

    /// Does the law run the FSMC's disturbance estimator (and so its sample period check)?
    pub fn has_estimator(self) -> bool {
        matches!(self, Law::Fsmc | Law::ImplicitFsmc)
    }

    /// The names of all laws, for messages: `fsmc, smc, ...`.
    #[cfg(feature = "std")]
    pub fn names() -> String {
        Law::ALL.map(|l| l.name()).join(", ")
    }

    pub fn value(self) -> i32 {
        self as i32
    }

    /// Whether this build runs the law: `implicit_fsmc` needs `std` (its one-step model is
    /// a matrix function of the design's order).
    pub fn available(self) -> bool {
        cfg!(feature = "std") || self != Law::ImplicitFsmc
    }

    /// The law of this FMI enumeration value, if this build runs it.
    pub fn from_value(value: i32) -> Option<Law> {
        Law::ALL
            .into_iter()
            .find(|l| l.value() == value && l.available())
    }

    /// The law of this name, if this build runs it.
    pub fn from_name(name: &str) -> Option<Law> {
        Law::ALL
            .into_iter()
            .find(|l| l.name() == name && l.available())
    }
}

impl fmt::Display for Law {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Gains of the baseline laws.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BaselineGains {
    /// Linear gain on `s`.
    pub k: f64,
    /// Switching gain of `smc` and `boundary_layer`.
    pub delta_c: f64,
    /// Boundary layer width.
    pub phi: f64,
    /// Super-twisting: Lipschitz bound `L` of the perturbation; `k₁ = 1.5√L`, `k₂ = 1.1L`.
    pub sta_l: f64,
}

impl BaselineGains {
    pub const DEFAULT: BaselineGains = BaselineGains {
        k: 2.0,
        delta_c: 1.5,
        phi: 0.05,
        sta_l: 5.0,
    };

    /// `(name, value)` as the FMU's parameters are named.
    pub fn named(&self) -> [(&'static str, f64); 4] {
        [
            ("k", self.k),
            ("delta_c", self.delta_c),
            ("phi", self.phi),
            ("sta_L", self.sta_l),
        ]
    }

    /// `k ≥ 0`, the others `> 0`, all finite; the error names the gain.
    pub fn validate(&self) -> Result<(), Text> {
        for (name, value) in self.named() {
            let ok = value.is_finite()
                && if name == "k" {
                    value >= 0.0
                } else {
                    value > 0.0
                };
            if !ok {
                return Err(text!(
                    "{name} = {value}: must be finite and {}",
                    if name == "k" { ">= 0" } else { "> 0" }
                ));
            }
        }
        Ok(())
    }

    pub fn k1(&self) -> f64 {
        1.5 * libm::sqrt(self.sta_l)
    }

    pub fn k2(&self) -> f64 {
        1.1 * self.sta_l
    }
}

impl Default for BaselineGains {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// `sat(v) = v` clipped to `[−1, 1]`.
pub fn sat(v: f64) -> f64 {
    v.clamp(-1.0, 1.0)
}

/// A static sliding mode law (`smc`, `boundary_layer`, `super_twisting`) on `s = Cξ`.
#[derive(Clone, Debug)]
pub struct Baseline {
    law: Law,
    c: Row,
    ca: Row,
    cb: f64,
    gains: BaselineGains,
    /// Super-twisting integral state.
    w: f64,
    /// Actuator limits on `u` (±∞: none).
    u_min: f64,
    u_max: f64,
    /// The design's `u0`, checked against the limits.
    u0: f64,
    /// `u` of the previous sample and the period after it, for `omega`.
    u_prev: f64,
    ts_prev: f64,
    started: bool,
    /// `implicit_super_twisting`: the period of the coming sample (see [`Baseline::prepare`]).
    period: f64,
}

fn dot_error(row: &[f64], x: &[f64], x_ref: &[f64]) -> f64 {
    row.iter()
        .zip(x.iter().zip(x_ref))
        .map(|(r, (x, xr))| r * (x - xr))
        .sum()
}

impl Baseline {
    /// `law` must not be an FSMC (use [`Controller::new`]).
    pub fn new(design: &Design, law: Law, gains: BaselineGains) -> Baseline {
        // A contract, not a check: a panic site must not reach the embedded build.
        debug_assert!(!law.has_estimator(), "{law} is not a baseline law");
        Baseline {
            law,
            c: design.c().iter().copied().collect(),
            ca: design.law_terms().ca.iter().copied().collect(),
            cb: design.cb(),
            gains,
            w: 0.0,
            u_min: f64::NEG_INFINITY,
            u_max: f64::INFINITY,
            u0: design.u0(),
            u_prev: 0.0,
            ts_prev: 0.0,
            started: false,
            period: 1e-3,
        }
    }

    /// The period of the coming sample (`implicit_super_twisting` computes `u` for it);
    /// ignored unless finite and > 0.
    pub fn prepare(&mut self, ts: f64) {
        if ts.is_finite() && ts > 0.0 {
            self.period = ts;
        }
    }

    /// Actuator limits: `u` is clamped to `[u_min, u_max]`. The design's `u0` must lie within
    /// them (the rule of the FSMC, whose integrator starts there: one parameter set, one rule
    /// for every law).
    pub fn set_u_limits(&mut self, u_min: f64, u_max: f64) -> Result<(), Text> {
        crate::fsmc::check_limits(u_min, u_max)?;
        crate::fsmc::check_u0_within(self.u0, u_min, u_max)?;
        self.u_min = u_min;
        self.u_max = u_max;
        Ok(())
    }

    #[inline]
    pub fn law(&self) -> Law {
        self.law
    }

    pub fn reset(&mut self) {
        self.w = 0.0;
        self.u_prev = 0.0;
        self.ts_prev = 0.0;
        self.started = false;
    }

    /// `(w, u_prev, ts_prev, started)` as numbers.
    pub fn state(&self) -> [f64; 4] {
        [
            self.w,
            self.u_prev,
            self.ts_prev,
            if self.started { 1.0 } else { 0.0 },
        ]
    }

    /// Restores a state taken with [`Baseline::state`]; refuses one this law cannot be in
    /// (a non-finite number, `u_prev` outside the limits, a negative period, `started` not 0
    /// or 1, anything but zeros before the first sample) and then changes nothing.
    pub fn set_state(&mut self, state: [f64; 4]) -> Result<(), Text> {
        let [w, u_prev, ts_prev, started] = state;
        let consistent = state.iter().all(|v| v.is_finite())
            && (self.u_min..=self.u_max).contains(&u_prev)
            && ts_prev >= 0.0
            && (started == 1.0 || (started == 0.0 && w == 0.0 && u_prev == 0.0 && ts_prev == 0.0));
        if !consistent {
            return Err(text!(
                "{} state (w, u_prev, ts_prev, started) = ({}, {}, {}, {}) is not one the law can be in",
                self.law,
                Readable(w),
                Readable(u_prev),
                Readable(ts_prev),
                Readable(started)
            ));
        }
        self.w = w;
        self.u_prev = u_prev;
        self.ts_prev = ts_prev;
        self.started = started == 1.0;
        Ok(())
    }

    /// The super-twisting state `w`.
    pub fn w(&self) -> f64 {
        self.w
    }

    pub fn signals(&self, x: &[f64], x_ref: &[f64]) -> Signals {
        debug_assert_eq!(x.len(), self.c.len());
        let s = dot_error(&self.c, x, x_ref);
        let cax = dot_error(&self.ca, x, x_ref);
        let g = &self.gains;
        let u = match self.law {
            Law::Smc => -(cax + g.k * s + g.delta_c * sgn(s)) / self.cb,
            Law::BoundaryLayer => -(cax + g.k * s + g.delta_c * sat(s / g.phi)) / self.cb,
            Law::SuperTwisting => {
                (-cax - g.k * s - g.k1() * libm::sqrt(s.abs()) * sgn(s) + self.w) / self.cb
            }
            Law::ImplicitSuperTwisting => {
                let t = self.period;
                let (s_plus, _) = implicit_sta_solve(s + t * self.w, t, g.k, g.k1(), g.k2());
                (-cax + (s_plus - s) / t) / self.cb
            }
            // Never held (Baseline::new's contract); no panic site for the embedded build.
            Law::Fsmc | Law::ImplicitFsmc => 0.0,
        }
        .clamp(self.u_min, self.u_max);
        let omega = if self.started && self.ts_prev > 0.0 {
            (u - self.u_prev) / self.ts_prev
        } else {
            0.0
        };
        Signals {
            u,
            omega,
            sigma_hat: s,
            d_hat: 0.0,
        }
    }

    /// One sample: the signals for `x`, then `w ← w − Ts k₂ sgn s` unless `u` is at a limit
    /// and the change would push it further out (conditional integration: no wind-up).
    pub fn step(&mut self, x: &[f64], x_ref: &[f64], ts: f64) -> Signals {
        let signals = self.signals(x, x_ref);
        self.advance(&signals, ts)
    }

    /// Advances the state by `ts` with the signals of the current state
    /// ([`Baseline::signals`], not advanced since): `step(x, x_ref, ts)` is
    /// `advance(&signals(x, x_ref), ts)`. Returns `signals`.
    #[inline]
    pub fn advance(&mut self, signals: &Signals, ts: f64) -> Signals {
        let signals = *signals;
        let dw = match self.law {
            Law::SuperTwisting => Some(-ts * self.gains.k2() * sgn(signals.sigma_hat)),
            Law::ImplicitSuperTwisting => {
                let g = &self.gains;
                let q = signals.sigma_hat + ts * self.w;
                let (_, nu) = implicit_sta_solve(q, ts, g.k, g.k1(), g.k2());
                Some(-ts * g.k2() * nu)
            }
            _ => None,
        };
        if let Some(dw) = dw {
            // `w` enters `u` as `w / CB`: at a limit, stop integrating towards the outside,
            // so that `u` leaves the limit as soon as `s` changes sign.
            let du = dw / self.cb;
            let winds_up =
                (signals.u >= self.u_max && du > 0.0) || (signals.u <= self.u_min && du < 0.0);
            if !winds_up {
                self.w += dw;
            }
        }
        self.u_prev = signals.u;
        self.ts_prev = ts;
        self.started = true;
        signals
    }
}

/// Any of the laws behind one interface.
#[derive(Clone, Debug)]
#[repr(u8)]
pub enum Controller {
    Fsmc(Fsmc),
    #[cfg(feature = "std")]
    Implicit(Box<ImplicitFsmc>),
    /// The FSMC with integral action.
    #[cfg(feature = "std")]
    Integral(Box<IntegralFsmc>),
    Baseline(Baseline),
}

impl Controller {
    pub fn new(design: &Design, law: Law, gains: BaselineGains) -> Controller {
        match law {
            Law::Fsmc => Controller::Fsmc(Fsmc::new(design)),
            #[cfg(feature = "std")]
            Law::ImplicitFsmc => Controller::Implicit(Box::new(ImplicitFsmc::new(design))),
            // Law::available refuses implicit_fsmc in this build before a controller is made;
            // the explicit FSMC rather than a panic site the embedded build must not contain.
            #[cfg(not(feature = "std"))]
            Law::ImplicitFsmc => Controller::Fsmc(Fsmc::new(design)),
            _ => Controller::Baseline(Baseline::new(design, law, gains)),
        }
    }

    /// The FSMC with integral action ([`IntegralAction`]); the error says why the augmented
    /// design is refused.
    #[cfg(feature = "std")]
    pub fn fsmc_with_integral(
        design: &Design,
        action: IntegralAction,
    ) -> Result<Controller, String> {
        Ok(Controller::Integral(Box::new(IntegralFsmc::new(
            design, action,
        )?)))
    }

    /// The predictor of `implicit_fsmc` (ignored by the other laws).
    #[allow(unused_variables)]
    pub fn set_predictor(&mut self, predictor: PredictorGains) {
        #[cfg(feature = "std")]
        if let Controller::Implicit(c) = self {
            c.set_predictor(predictor);
        }
    }

    /// The period of the coming sample, for the laws whose result depends on it (the
    /// implicit ones); [`Controller::step`] calls it itself.
    #[inline]
    pub fn prepare(&mut self, ts: f64) {
        match self {
            Controller::Fsmc(_) => {}
            #[cfg(feature = "std")]
            Controller::Implicit(c) => c.prepare(ts),
            #[cfg(feature = "std")]
            Controller::Integral(_) => {}
            Controller::Baseline(c) => c.prepare(ts),
        }
    }

    #[inline]
    pub fn law(&self) -> Law {
        match self {
            Controller::Fsmc(_) => Law::Fsmc,
            #[cfg(feature = "std")]
            Controller::Implicit(_) => Law::ImplicitFsmc,
            #[cfg(feature = "std")]
            Controller::Integral(_) => Law::Fsmc,
            Controller::Baseline(b) => b.law(),
        }
    }

    pub fn signals(&self, x: &[f64], x_ref: &[f64]) -> Signals {
        match self {
            Controller::Fsmc(c) => c.signals(x, x_ref),
            #[cfg(feature = "std")]
            Controller::Implicit(c) => c.signals(x, x_ref),
            #[cfg(feature = "std")]
            Controller::Integral(c) => c.signals(x, x_ref),
            Controller::Baseline(c) => c.signals(x, x_ref),
        }
    }

    pub fn step(&mut self, x: &[f64], x_ref: &[f64], ts: f64) -> Signals {
        match self {
            Controller::Fsmc(c) => c.step(x, x_ref, ts),
            #[cfg(feature = "std")]
            Controller::Implicit(c) => c.step(x, x_ref, ts),
            #[cfg(feature = "std")]
            Controller::Integral(c) => c.step(x, x_ref, ts),
            Controller::Baseline(c) => {
                c.prepare(ts);
                c.step(x, x_ref, ts)
            }
        }
    }

    /// The law at the current state for `x`, without advancing: `signals(x, x_ref)` is
    /// `evaluate(x, x_ref).signals`. Keep it to [`Controller::advance`] the state later
    /// without evaluating the law again. The FSMC's law is inlined into the caller (an FMU's
    /// sample: its result then stays in registers, docs/performance.md); the other laws are
    /// one call away.
    #[inline(always)]
    pub fn evaluate(&self, x: &[f64], x_ref: &[f64]) -> Evaluation {
        match self {
            Controller::Fsmc(c) => c.evaluate(x, x_ref),
            other => other.evaluate_other(x, x_ref),
        }
    }

    /// [`Controller::evaluate`] with `x` and `x_ref` side by side, `n` each, at the start of
    /// `inputs` ([`Fsmc::evaluate_side_by_side`]).
    #[inline(always)]
    pub fn evaluate_side_by_side(&self, inputs: &[f64], n: usize) -> Evaluation {
        match self {
            Controller::Fsmc(c) => c.evaluate_side_by_side(inputs),
            other => {
                let (x, x_ref) = inputs[..2 * n].split_at(n);
                other.evaluate_other(x, x_ref)
            }
        }
    }

    #[inline(never)]
    fn evaluate_other(&self, x: &[f64], x_ref: &[f64]) -> Evaluation {
        match self {
            Controller::Fsmc(c) => c.evaluate(x, x_ref),
            #[cfg(feature = "std")]
            Controller::Implicit(c) => c.evaluate(x, x_ref),
            #[cfg(feature = "std")]
            Controller::Integral(c) => c.evaluate(x, x_ref),
            Controller::Baseline(c) => Evaluation {
                signals: c.signals(x, x_ref),
                period: if c.law() == Law::ImplicitSuperTwisting {
                    c.period
                } else {
                    0.0
                },
                ..Evaluation::default()
            },
        }
    }

    /// Advances the state by `ts` with an evaluation of the current state (made by
    /// [`Controller::evaluate`] on this controller, not advanced since):
    /// `step(x, x_ref, ts)` is `advance(&evaluate(x, x_ref), ts)`, bit for bit.
    #[inline]
    pub fn advance(&mut self, evaluation: &Evaluation, ts: f64) -> Signals {
        match self {
            Controller::Fsmc(c) => c.advance(evaluation, ts),
            #[cfg(feature = "std")]
            Controller::Implicit(c) => c.advance(evaluation, ts),
            #[cfg(feature = "std")]
            Controller::Integral(c) => c.advance(evaluation, ts),
            Controller::Baseline(c) => c.advance(&evaluation.signals, ts),
        }
    }

    pub fn reset(&mut self) {
        match self {
            Controller::Fsmc(c) => c.reset(),
            #[cfg(feature = "std")]
            Controller::Implicit(c) => c.reset(),
            #[cfg(feature = "std")]
            Controller::Integral(c) => c.reset(),
            Controller::Baseline(c) => c.reset(),
        }
    }

    /// The dynamic state as [`Controller::STATE_LEN`] numbers, unused ones 0 (FSMC:
    /// `u, ẑ, started`; with integral action `u, ẑ, started, q`; implicit FSMC:
    /// `u, ẑ, started, p, r, c, d_p, elapsed`; baselines:
    /// `w, u_prev, ts_prev, started`).
    pub fn state(&self) -> [f64; Self::STATE_LEN] {
        let mut out = [0.0; Self::STATE_LEN];
        match self {
            Controller::Fsmc(c) => out[..3].copy_from_slice(&c.state()),
            #[cfg(feature = "std")]
            Controller::Implicit(c) => out.copy_from_slice(&c.state()),
            #[cfg(feature = "std")]
            Controller::Integral(c) => out[..4].copy_from_slice(&c.state()),
            Controller::Baseline(c) => out[..4].copy_from_slice(&c.state()),
        }
        out
    }

    pub const STATE_LEN: usize = 8;

    /// Restores a state taken with [`Controller::state`], or refuses one this controller
    /// cannot be in (and changes nothing).
    pub fn set_state(&mut self, state: [f64; Self::STATE_LEN]) -> Result<(), Text> {
        let used = match self {
            Controller::Fsmc(_) => 3,
            #[cfg(feature = "std")]
            Controller::Implicit(_) => Self::STATE_LEN,
            #[cfg(feature = "std")]
            Controller::Integral(_) => 4,
            Controller::Baseline(_) => 4,
        };
        if let Some(unused) = state[used..].iter().find(|v| **v != 0.0) {
            return Err(text!(
                "{} state has {} in an unused number (0 expected)",
                self.law(),
                Readable(*unused)
            ));
        }
        match self {
            Controller::Fsmc(c) => c.set_state([state[0], state[1], state[2]]),
            #[cfg(feature = "std")]
            Controller::Implicit(c) => c.set_state(state),
            #[cfg(feature = "std")]
            Controller::Integral(c) => c.set_state([state[0], state[1], state[2], state[3]]),
            Controller::Baseline(c) => c.set_state([state[0], state[1], state[2], state[3]]),
        }
    }

    /// Actuator limits on `u`. The FSMC's integrator and the super-twisting `w` stop at a
    /// limit (no wind-up); the static laws clamp their output.
    pub fn set_u_limits(&mut self, u_min: f64, u_max: f64) -> Result<(), Text> {
        match self {
            Controller::Fsmc(c) => c.set_u_limits(u_min, u_max),
            #[cfg(feature = "std")]
            Controller::Implicit(c) => c.set_u_limits(u_min, u_max),
            #[cfg(feature = "std")]
            Controller::Integral(c) => c.set_u_limits(u_min, u_max),
            Controller::Baseline(c) => c.set_u_limits(u_min, u_max),
        }
    }

    /// Does `u` at a sample depend directly on `x` at that sample?
    pub fn has_feedthrough(&self) -> bool {
        matches!(self, Controller::Baseline(_))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn laws_by_value_and_name() {
        for law in Law::ALL {
            // Without `std` the build refuses the law it cannot run.
            let expected = law.available().then_some(law);
            assert_eq!(Law::from_value(law.value()), expected);
            assert_eq!(Law::from_name(law.name()), expected);
        }
        assert_eq!(
            Law::ImplicitFsmc.available(),
            cfg!(feature = "std"),
            "implicit_fsmc needs std"
        );
        assert_eq!(Law::from_value(0), None);
        assert_eq!(Law::from_value(7), None);
        assert_eq!(Law::default(), Law::Fsmc);
    }

    #[test]
    fn gains_are_checked() {
        assert!(BaselineGains::DEFAULT.validate().is_ok());
        let bad = BaselineGains {
            phi: 0.0,
            ..BaselineGains::DEFAULT
        };
        assert!(bad.validate().unwrap_err().starts_with("phi"));
        let bad = BaselineGains {
            k: -1.0,
            ..BaselineGains::DEFAULT
        };
        assert!(bad.validate().unwrap_err().starts_with("k "));
    }

    #[test]
    fn static_laws_on_the_paper_example() {
        // CB = 1, CA = [3, 0], s = x1 + x2.
        let design = Design::paper_example();
        let g = BaselineGains::DEFAULT;
        let x = [0.3, -0.1];
        let zero = [0.0, 0.0];
        let s = 0.2;
        let smc = Baseline::new(&design, Law::Smc, g).signals(&x, &zero);
        assert!((smc.u - -(0.9 + 2.0 * s + 1.5)).abs() < 1e-12);
        assert!((smc.sigma_hat - s).abs() < 1e-15);
        assert_eq!(smc.d_hat, 0.0);
        let bl = Baseline::new(&design, Law::BoundaryLayer, g).signals(&[0.01, 0.0], &zero);
        assert!((bl.u - -(0.03 + 0.02 + 1.5 * 0.2)).abs() < 1e-12);
        let mut sta = Baseline::new(&design, Law::SuperTwisting, g);
        let first = sta.step(&x, &zero, 0.01);
        let k1 = 1.5 * 5f64.sqrt();
        assert!((first.u - (-0.9 - 2.0 * s - k1 * s.sqrt())).abs() < 1e-12);
        assert_eq!(first.omega, 0.0);
        assert!((sta.w() - -0.01 * 5.5).abs() < 1e-15);
        let second = sta.signals(&x, &zero);
        assert!((second.u - (first.u - 0.055)).abs() < 1e-12);
        assert!((second.omega - -5.5).abs() < 1e-9);
        // State round trip.
        let saved = sta.state();
        sta.step(&x, &zero, 0.01);
        sta.set_state(saved).unwrap();
        assert_eq!(sta.signals(&x, &zero), second);
    }

    /// At a limit, `w` stops integrating towards the outside, and integrates again from the
    /// moment `s` changes sign; unlimited, it integrates as before.
    #[test]
    fn super_twisting_does_not_wind_up_at_a_limit() {
        // CB = 1, s = x1 + x2 = 0.2 > 0: u is driven down, w decreases by Ts k2 per sample.
        let design = Design::paper_example();
        let g = BaselineGains::DEFAULT;
        let (x, zero, ts) = ([0.3, -0.1], [0.0; 2], 0.01);
        let mut limited = Baseline::new(&design, Law::SuperTwisting, g);
        limited.set_u_limits(-1.0, 1.0).unwrap();
        let mut free = Baseline::new(&design, Law::SuperTwisting, g);
        for _ in 0..500 {
            assert_eq!(limited.step(&x, &zero, ts).u, -1.0);
            free.step(&x, &zero, ts);
        }
        assert_eq!(limited.w(), 0.0, "w wound up at the lower limit");
        assert!((free.w() - -500.0 * ts * g.k2()).abs() < 1e-9);
        // s < 0 now pushes u up, back inside: w integrates again at once.
        let back = [-0.05, 0.03];
        let u = limited.step(&back, &zero, ts).u;
        assert!(u > -1.0 && u <= 1.0, "u = {u}");
        assert!((limited.w() - ts * g.k2()).abs() < 1e-15);
        // Inside the limits the limited law is the free one.
        let (mut a, mut b) = (
            Baseline::new(&design, Law::SuperTwisting, g),
            Baseline::new(&design, Law::SuperTwisting, g),
        );
        a.set_u_limits(-100.0, 100.0).unwrap();
        let small = [0.01, -0.005];
        for _ in 0..50 {
            assert_eq!(a.step(&small, &zero, ts), b.step(&small, &zero, ts));
        }
    }
}
