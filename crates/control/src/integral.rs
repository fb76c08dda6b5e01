//! Integral action for the FSMC (docs/maths.md, "Integral action"): an internal state `q`
//! integrates one component of `ξ = x − x_ref` (the AUV's heading error), and the FSMC runs
//! unchanged on the augmented design
//!
//! `ξ_a = (ξ, q)`, `A_a = [[A, 0], [H, 0]]`, `B_a = [B; 0]`, `C_a = [C, c_I]`,
//!
//! with `H` selecting the integrated component. At any equilibrium `q̇ = 0` forces that
//! component to 0 exactly, whatever the sampled estimator's offset. Anti-windup: the integrand
//! is clipped to `±limit`, and `q` is frozen while `u` is at an actuator limit.

use super::design::Design;
use super::fsmc::{Evaluation, Fsmc, Signals};
use fsmc_numbers::Readable;
use nalgebra::{DMatrix, DVector, RowDVector};

/// The integral option of a design.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IntegralAction {
    /// Which component of `ξ` is integrated (0-based).
    pub state: usize,
    /// `c_I`, the coefficient of `q` in `z = Cξ + c_I q` (not 0).
    pub gain: f64,
    /// Bound on the integrand, `|ξ_state|` clipped to it (> 0; may be `+∞`).
    pub limit: f64,
}

/// The largest plant order the option supports (the augmented state lives on the stack).
pub const MAX_ORDER: usize = 15;

/// The FSMC on the augmented design, with the integral state.
#[derive(Clone, Debug)]
pub struct IntegralFsmc {
    inner: Fsmc,
    action: IntegralAction,
    n: usize,
    u_min: f64,
    u_max: f64,
    q: f64,
}

impl IntegralFsmc {
    /// The augmented design must pass every design check (it is minimum phase when the roots
    /// of the surface's own polynomial are); the error says which failed.
    pub fn new(design: &Design, action: IntegralAction) -> Result<IntegralFsmc, String> {
        let n = design.order();
        if n > MAX_ORDER {
            return Err(format!(
                "integral action supports plants of order up to {MAX_ORDER}, this one has {n}"
            ));
        }
        if action.state >= n {
            return Err(format!(
                "integral_state = {}: the plant has states 1 to {n}",
                action.state + 1
            ));
        }
        if !(action.gain.is_finite() && action.gain != 0.0) {
            return Err(format!(
                "integral_gain = {}: must be finite and not 0",
                Readable(action.gain)
            ));
        }
        if action.limit.is_nan() || action.limit <= 0.0 {
            return Err(format!(
                "integral_limit = {}: must be > 0 (inf: no clipping)",
                Readable(action.limit)
            ));
        }
        let mut a = DMatrix::zeros(n + 1, n + 1);
        a.view_mut((0, 0), (n, n)).copy_from(design.a());
        a[(n, action.state)] = 1.0;
        let b = DVector::from_fn(n + 1, |i, _| if i < n { design.b()[i] } else { 0.0 });
        let c = RowDVector::from_fn(
            n + 1,
            |_, j| {
                if j < n { design.c()[j] } else { action.gain }
            },
        );
        let augmented = Design::new(a, b, c, *design.gains(), design.u0())
            .map_err(|e| format!("the design with integral action: {e}"))?;
        Ok(IntegralFsmc {
            inner: Fsmc::new(&augmented),
            action,
            n,
            u_min: f64::NEG_INFINITY,
            u_max: f64::INFINITY,
            q: 0.0,
        })
    }

    pub fn set_u_limits(&mut self, u_min: f64, u_max: f64) -> Result<(), String> {
        self.inner.set_u_limits(u_min, u_max)?;
        self.u_min = u_min;
        self.u_max = u_max;
        Ok(())
    }

    pub fn reset(&mut self) {
        self.inner.reset();
        self.q = 0.0;
    }

    /// The integral state `q`.
    pub fn q(&self) -> f64 {
        self.q
    }

    /// `(u, ẑ, started, q)`.
    pub fn state(&self) -> [f64; 4] {
        let [u, z_hat, started] = self.inner.state();
        [u, z_hat, started, self.q]
    }

    /// Restores a state of [`IntegralFsmc::state`]; refuses one the controller cannot be in
    /// (the FSMC's checks, a non-finite `q`, `q ≠ 0` before the first sample).
    pub fn set_state(&mut self, state: [f64; 4]) -> Result<(), String> {
        let [u, z_hat, started, q] = state;
        if !q.is_finite() || (started == 0.0 && q != 0.0) {
            return Err(format!(
                "FSMC integral state q = {} is not one the controller can be in (started = {})",
                Readable(q),
                Readable(started)
            ));
        }
        self.inner.set_state([u, z_hat, started])?;
        self.q = q;
        Ok(())
    }

    #[inline]
    pub fn evaluate(&self, x: &[f64], x_ref: &[f64]) -> Evaluation {
        let n = self.n;
        let (mut xa, mut ra) = ([0.0; MAX_ORDER + 1], [0.0; MAX_ORDER + 1]);
        xa[..n].copy_from_slice(x);
        ra[..n].copy_from_slice(x_ref);
        xa[n] = self.q;
        let mut evaluation = self.inner.evaluate(&xa[..=n], &ra[..=n]);
        let error = x[self.action.state] - x_ref[self.action.state];
        evaluation.integrand = error.clamp(-self.action.limit, self.action.limit);
        evaluation
    }

    pub fn signals(&self, x: &[f64], x_ref: &[f64]) -> Signals {
        self.evaluate(x, x_ref).signals
    }

    /// Advances `u`, `ẑ` and `q` by `ts`; `q` stays while the applied `u` is at a limit.
    #[inline]
    pub fn advance(&mut self, evaluation: &Evaluation, ts: f64) -> Signals {
        let u = evaluation.signals.u;
        if !(u <= self.u_min || u >= self.u_max) {
            self.q += ts * evaluation.integrand;
        }
        self.inner.advance(evaluation, ts)
    }

    pub fn step(&mut self, x: &[f64], x_ref: &[f64], ts: f64) -> Signals {
        let evaluation = self.evaluate(x, x_ref);
        self.advance(&evaluation, ts)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// On the paper's example the integral of x₂ with gain c_I: the law is the FSMC on the
    /// augmented row [1, 1, c_I]; q integrates the clipped x₂ and stops at a limit.
    #[test]
    fn integral_state_integrates_the_clipped_error_and_freezes_at_limits() {
        let design = Design::paper_example();
        let action = IntegralAction {
            state: 1,
            gain: 0.5,
            limit: 0.1,
        };
        let mut law = IntegralFsmc::new(&design, action).unwrap();
        let ts = 1e-3;
        law.step(&[0.0, 0.05], &[0.0; 2], ts);
        assert!((law.q() - 0.05 * ts).abs() < 1e-18);
        law.step(&[0.0, 3.0], &[0.0; 2], ts);
        assert!((law.q() - (0.05 + 0.1) * ts).abs() < 1e-18, "clipped");
        let saved = law.state();
        law.set_u_limits(-1e-9, 1e-9).unwrap();
        for _ in 0..10 {
            law.step(&[5.0, 3.0], &[0.0; 2], ts);
        }
        assert!(law.signals(&[5.0, 3.0], &[0.0; 2]).u <= -1e-9);
        let frozen = law.q();
        law.step(&[5.0, 3.0], &[0.0; 2], ts);
        assert_eq!(law.q(), frozen, "q integrates while u is at a limit");
        // The saved u lies outside these limits: refused, then accepted without them.
        assert!(law.set_state(saved).is_err());
        law.set_u_limits(f64::NEG_INFINITY, f64::INFINITY).unwrap();
        law.set_state(saved).unwrap();
        assert_eq!(law.state(), saved);
        let bad = [saved[0], saved[1], saved[2], f64::NAN];
        assert!(law.set_state(bad).is_err());
        // The law is the FSMC on the augmented design, built here by hand.
        let plain = Fsmc::new(
            &Design::new(
                DMatrix::from_row_slice(3, 3, &[2.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0]),
                DVector::from_row_slice(&[1.0, 0.0, 0.0]),
                RowDVector::from_row_slice(&[1.0, 1.0, 0.5]),
                *design.gains(),
                0.0,
            )
            .unwrap(),
        );
        let fresh = IntegralFsmc::new(&design, action).unwrap();
        assert_eq!(
            fresh.signals(&[0.3, -0.2], &[0.0; 2]),
            plain.signals(&[0.3, -0.2, 0.0], &[0.0; 3])
        );
        assert!(
            IntegralFsmc::new(&design, IntegralAction { state: 2, ..action })
                .unwrap_err()
                .contains("integral_state = 3")
        );
    }
}
