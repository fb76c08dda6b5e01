//! The exact step of the linear plant `ẋ = A x + B (u + d_ext + a·sin(ω t + φ))` over a
//! communication step of length `h` with `u` and `d_ext` held (docs/maths.md, the plant).
//!
//! The sinusoid is the first entry of the rotation `ṗ = ω q`, `q̇ = −ω p`, so the plant and
//! its disturbance form one linear system with state `z = [x; p; q; c]` (`c = u + d_ext`,
//! `ċ = 0`) and `z(t + h) = exp(M h) z(t)`. From the first `n` rows of `exp(M h)`:
//!
//! `x(t + h) = Φ x + Γ c + S_p sin(ω t + φ) + S_q cos(ω t + φ)`,
//!
//! and the phase moves on by the rotation by `ω h`. The terms depend only on `A`, `B`, `a`,
//! `ω` and `h`: they are computed once per step size, and the step is `n² + 3n` multiply-adds
//! and a rotation, with no `sin` per step. The augmented form also covers resonance
//! (`±iω` an eigenvalue of `A`) and `ω = 0` without special cases.

use super::plant::WORK_BUDGET;
use fsmc_numbers::Readable;

/// Why a step cannot be taken exactly.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ExactStepError {
    /// The matrix exponential needs more than [`WORK_BUDGET`] operations (a huge `‖M‖·h`
    /// on a large plant).
    TooMuchWork { h: f64, norm: f64, flops: f64 },
    /// `exp(M h)` leaves the range of `f64` (an unstable plant over a long step), or
    /// `M h` itself does.
    Overflow { h: f64, norm: f64 },
}

impl std::fmt::Display for ExactStepError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            ExactStepError::TooMuchWork { h, norm, flops } => write!(
                f,
                "communication step size {} s: the plant's exact step exp(M*h) (|M*h|1 = {}) needs about {:e} floating-point operations, more than the {WORK_BUDGET:e} one fmi2DoStep may take: use a shorter communication step",
                Readable(h),
                Readable(norm),
                flops
            ),
            ExactStepError::Overflow { h, norm } => write!(
                f,
                "communication step size {} s: the plant's exact step exp(M*h) (|M*h|1 = {}) is not finite in double precision: use a shorter communication step",
                Readable(h),
                Readable(norm)
            ),
        }
    }
}

impl std::error::Error for ExactStepError {}

/// Degree of the Taylor polynomial on the scaled matrix (`‖X‖₁ ≤ 1/2`): the first term left
/// out is below `0.5¹⁹/19! ≈ 1.6e-23`, far below rounding.
const TAYLOR_DEGREE: u32 = 18;

/// Floating-point operations of [`expm`] for an `m×m` matrix after `squarings` squarings.
pub fn expm_flops(m: usize, squarings: u32) -> f64 {
    let product = 2.0 * (m as f64).powi(3);
    (TAYLOR_DEGREE + squarings) as f64 * product
}

/// `exp(X)` of the row-major `m×m` matrix `x` by scaling and squaring: `X / 2^s` with
/// `‖X / 2^s‖₁ ≤ 1/2`, its Taylor polynomial of degree [`TAYLOR_DEGREE`] (Horner), squared `s`
/// times. Every loop is bounded: `s ≤ 1100` for any finite `‖X‖₁`, and the work is checked
/// against `budget` before it starts. `h` only names the step in the errors.
pub fn expm(x: &[f64], m: usize, h: f64, budget: f64) -> Result<Vec<f64>, ExactStepError> {
    debug_assert_eq!(x.len(), m * m);
    let norm = norm1(x, m);
    if !norm.is_finite() {
        return Err(ExactStepError::Overflow { h, norm });
    }
    let mut squarings = 0u32;
    let mut scaled = norm;
    // Bounded: a finite norm is below 2^1024, so this ends after at most 1025 halvings.
    while scaled > 0.5 && squarings < 1100 {
        scaled *= 0.5;
        squarings += 1;
    }
    let flops = expm_flops(m, squarings);
    // NaN-safe: a NaN count is not within the budget.
    let within_budget = flops <= budget;
    if !within_budget {
        return Err(ExactStepError::TooMuchWork { h, norm, flops });
    }
    // 2^-s in two factors, each a normal number (2^-1100 alone would be subnormal).
    let half = squarings / 2;
    let (f1, f2) = (
        0.5f64.powi(half as i32),
        0.5f64.powi((squarings - half) as i32),
    );
    let xs: Vec<f64> = x.iter().map(|v| v * f1 * f2).collect();
    // Horner: T = I + X(I + X/2(I + X/3(... (I + X/18)))).
    let mut t = identity(m);
    let mut product = vec![0.0; m * m];
    for k in (1..=TAYLOR_DEGREE).rev() {
        matmul(&xs, &t, &mut product, m);
        let inv_k = 1.0 / k as f64;
        for (i, (ti, pi)) in t.iter_mut().zip(&product).enumerate() {
            *ti = pi * inv_k + if i % (m + 1) == 0 { 1.0 } else { 0.0 };
        }
    }
    for _ in 0..squarings {
        matmul(&t, &t, &mut product, m);
        std::mem::swap(&mut t, &mut product);
    }
    if t.iter().all(|v| v.is_finite()) {
        Ok(t)
    } else {
        Err(ExactStepError::Overflow { h, norm })
    }
}

fn norm1(x: &[f64], m: usize) -> f64 {
    (0..m)
        .map(|j| (0..m).map(|i| x[i * m + j].abs()).sum::<f64>())
        .fold(0.0, |a: f64, b| if b > a || b.is_nan() { b } else { a })
}

fn identity(m: usize) -> Vec<f64> {
    let mut e = vec![0.0; m * m];
    for i in 0..m {
        e[i * m + i] = 1.0;
    }
    e
}

/// `out = a·b`, all row-major `m×m`.
fn matmul(a: &[f64], b: &[f64], out: &mut [f64], m: usize) {
    out.fill(0.0);
    for i in 0..m {
        for k in 0..m {
            let aik = a[i * m + k];
            let (row_out, row_b) = (&mut out[i * m..(i + 1) * m], &b[k * m..(k + 1) * m]);
            for (o, bkj) in row_out.iter_mut().zip(row_b) {
                *o += aik * bkj;
            }
        }
    }
}

/// The terms of the exact step for one step size and one set of parameters.
#[derive(Clone, Debug)]
pub struct ExactStep {
    /// The step size and the parameters the terms were computed for: a step with any other
    /// computes them again.
    pub h: f64,
    pub amplitude: f64,
    pub frequency: f64,
    /// `[Φ | Γ | S_p | S_q]` row by row: `n + 3` numbers per row, so that one pass over a row
    /// gives one entry of the new state.
    rows: Vec<f64>,
    /// `cos(ω h)`, `sin(ω h)`: the rotation of the phase over one step.
    pub rotation: (f64, f64),
}

impl ExactStep {
    /// The terms for `A` (row-major `n×n`), `B`, `a·sin(ω t + φ)` and a step of `h`.
    pub fn new(
        a_rows: &[f64],
        b: &[f64],
        amplitude: f64,
        frequency: f64,
        h: f64,
    ) -> Result<ExactStep, ExactStepError> {
        let n = b.len();
        let m = n + 3;
        let (p, q, c) = (n, n + 1, n + 2);
        let mut mh = vec![0.0; m * m];
        for i in 0..n {
            for j in 0..n {
                mh[i * m + j] = a_rows[i * n + j] * h;
            }
            mh[i * m + p] = b[i] * amplitude * h;
            mh[i * m + c] = b[i] * h;
        }
        mh[p * m + q] = frequency * h;
        mh[q * m + p] = -frequency * h;
        let e = expm(&mh, m, h, WORK_BUDGET)?;
        let mut rows = Vec::with_capacity(n * m);
        for i in 0..n {
            let row = &e[i * m..(i + 1) * m];
            // [Φ | Γ | S_p | S_q]
            rows.extend_from_slice(&row[..n]);
            rows.extend_from_slice(&[row[c], row[p], row[q]]);
        }
        let (sin, cos) = (frequency * h).sin_cos();
        Ok(ExactStep {
            h,
            amplitude,
            frequency,
            rows,
            rotation: (cos, sin),
        })
    }

    /// Whether these terms are the ones for a step of `h` with this disturbance.
    pub fn is_for(&self, h: f64, amplitude: f64, frequency: f64) -> bool {
        self.h == h && self.amplitude == amplitude && self.frequency == frequency
    }

    /// `x ← Φ x + Γ c + S_p sin + S_q cos`, with `work` (at least `x.len()` long) for the
    /// new state of a plant of more than four states. Orders 1 to 4 (the shipped plants)
    /// take loops of a length the compiler knows, without a division for the rows or a
    /// copy through `work`; the sums are the same, in the same order, as [`Self::apply`]'s.
    /// A new state that is not finite is not written: the index of its first such entry
    /// and the entry are returned, and `x` is as it was.
    #[inline]
    pub fn step_in_place(
        &self,
        x: &mut [f64],
        c: f64,
        sin: f64,
        cos: f64,
        work: &mut [f64],
    ) -> Result<(), (usize, f64)> {
        match x.len() {
            1 => self.step_of_order::<1, 4>(x, c, sin, cos),
            2 => self.step_of_order::<2, 5>(x, c, sin, cos),
            3 => self.step_of_order::<3, 6>(x, c, sin, cos),
            4 => self.step_of_order::<4, 7>(x, c, sin, cos),
            n => {
                let next = &mut work[..n];
                self.apply(x, c, sin, cos, next);
                first_non_finite(next)?;
                x.copy_from_slice(next);
                Ok(())
            }
        }
    }

    /// [`Self::step_in_place`] for `N` states, `M = N + 3` numbers per row.
    #[inline(always)]
    fn step_of_order<const N: usize, const M: usize>(
        &self,
        x: &mut [f64],
        c: f64,
        sin: f64,
        cos: f64,
    ) -> Result<(), (usize, f64)> {
        let x: &mut [f64; N] = x.try_into().expect("a state of the plant's order");
        let rows = self.rows[..N * M].chunks_exact(M);
        let mut next = [0.0; N];
        for (o, row) in next.iter_mut().zip(rows) {
            let row: &[f64; M] = row.try_into().expect("a row of M numbers");
            let ax = row[..N]
                .iter()
                .zip(x.iter())
                .fold(0.0, |acc, (a, x)| acc + a * x);
            *o = ax + row[N] * c + row[N + 1] * sin + row[N + 2] * cos;
        }
        first_non_finite(&next)?;
        *x = next;
        Ok(())
    }

    /// `out = Φ x + Γ c + S_p sin + S_q cos`.
    #[inline]
    pub fn apply(&self, x: &[f64], c: f64, sin: f64, cos: f64, out: &mut [f64]) {
        let n = x.len();
        for (o, row) in out.iter_mut().zip(self.rows.chunks_exact(n + 3)) {
            let (phi, rest) = row.split_at(n);
            let ax = phi.iter().zip(x).fold(0.0, |acc, (a, x)| acc + a * x);
            *o = ax + rest[0] * c + rest[1] * sin + rest[2] * cos;
        }
    }
}

/// The first entry of `values` that is not finite, with its index, as an error.
#[inline(always)]
pub fn first_non_finite(values: &[f64]) -> Result<(), (usize, f64)> {
    // One test of all entries on the usual path; the index is looked for only on failure.
    // (`v * 0` is ±0 for a finite `v`, NaN for an infinite or NaN one.)
    if values.iter().fold(0.0, |acc, v| acc + v * 0.0) == 0.0 {
        return Ok(());
    }
    let k = values.iter().position(|v| !v.is_finite()).unwrap_or(0);
    Err((k, values[k]))
}

/// After this many rotations the phase is taken from `sin_cos` again, so that rounding cannot
/// build up: a rotation by `ω h` adds about 1e-16, and the host's time, summed step by step,
/// moves by up to half an ulp of `t` per step more or less than `h` (at t = 10 s: 8.9e-16 s).
/// Over 100 steps that is at most `ω · 100 · ulp(t) / 2` (1.8e-13 for the paper's ω = 2 at
/// 10 s), and one `sin_cos` per 100 steps costs under 1 ns a step.
pub const ROTATIONS_BEFORE_RESYNC: u32 = 100;

/// How many units in the last place of `t` a carried phase may be off the time it is asked
/// for (a host's `k·h` against the sum of its steps: about one).
pub const PHASE_TIME_ULPS: f64 = 4.0;

/// `sin` and `cos` of the disturbance's argument `ω t + φ` at `time`, carried from step to
/// step by the rotation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Phase {
    /// The time these values are for; NaN: none yet.
    pub time: f64,
    pub sin: f64,
    pub cos: f64,
    /// Rotations since the last `sin_cos`.
    pub rotations: u32,
}

impl Phase {
    pub const NONE: Phase = Phase {
        time: f64::NAN,
        sin: 0.0,
        cos: 1.0,
        rotations: 0,
    };

    /// `sin`, `cos` of `ω t + φ`: the carried values when they are for `t`, else computed.
    /// "For `t`" is within [`PHASE_TIME_ULPS`] units in the last place of `t`: a host that
    /// passes `t_k = k·h` meets the carried `t_(k-1) + h` only to the last bit, and such a
    /// step takes the carried values as `t`'s (the time moves by those few ulps, the angle by
    /// `ω` times them, and the next `sin_cos` at most [`ROTATIONS_BEFORE_RESYNC`] steps later
    /// puts it back).
    #[inline]
    pub fn at(&mut self, t: f64, frequency: f64, phase: f64) -> (f64, f64) {
        let near = PHASE_TIME_ULPS * f64::EPSILON * t.abs();
        // False for a NaN time (none carried yet).
        let carried = (self.time - t).abs() <= near;
        if !carried || self.rotations >= ROTATIONS_BEFORE_RESYNC {
            let (sin, cos) = (frequency * t + phase).sin_cos();
            *self = Phase {
                time: t,
                sin,
                cos,
                rotations: 0,
            };
        }
        (self.sin, self.cos)
    }

    /// Moves the phase from its time to `time_after` by the rotation `(cos ωh, sin ωh)`.
    #[inline]
    pub fn rotate(&mut self, (cos_h, sin_h): (f64, f64), time_after: f64) {
        let (s, c) = (self.sin, self.cos);
        self.sin = s * cos_h + c * sin_h;
        self.cos = c * cos_h - s * sin_h;
        self.time = time_after;
        self.rotations += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: &[f64], b: &[f64], tol: f64) -> bool {
        a.iter()
            .zip(b)
            .all(|(x, y)| (x - y).abs() <= tol * y.abs().max(1.0))
    }

    #[test]
    fn expm_of_diagonal_and_rotation() {
        // diag(1, -3) and the rotation by 0.7 rad: closed forms.
        let e = expm(&[1.0, 0.0, 0.0, -3.0], 2, 1.0, 1e9).unwrap();
        assert!(close(&e, &[1f64.exp(), 0.0, 0.0, (-3f64).exp()], 1e-15));
        let e = expm(&[0.0, 0.7, -0.7, 0.0], 2, 1.0, 1e9).unwrap();
        let (s, c) = 0.7f64.sin_cos();
        assert!(close(&e, &[c, s, -s, c], 1e-15), "{e:?}");
        // A nilpotent Jordan block: exp([[0, 5], [0, 0]]) = [[1, 5], [0, 1]].
        let e = expm(&[0.0, 5.0, 0.0, 0.0], 2, 1.0, 1e9).unwrap();
        assert!(close(&e, &[1.0, 5.0, 0.0, 1.0], 1e-15), "{e:?}");
        // Large norm, many squarings: exp(-40 I) and exp(30 I).
        let e = expm(&[-40.0, 0.0, 0.0, -40.0], 2, 1.0, 1e9).unwrap();
        assert!((e[0] - (-40f64).exp()).abs() <= 1e-13 * (-40f64).exp());
        let e = expm(&[30.0, 0.0, 0.0, 30.0], 2, 1.0, 1e9).unwrap();
        assert!((e[0] - 30f64.exp()).abs() <= 1e-13 * 30f64.exp());
    }

    #[test]
    fn expm_terminates_and_refuses_on_any_finite_input() {
        // Overflowing result: exp(1000).
        let e = expm(&[1000.0], 1, 5.0, 1e9).unwrap_err();
        assert!(matches!(e, ExactStepError::Overflow { .. }), "{e:?}");
        // The largest finite entries: a finite matrix whose norm overflows.
        let e = expm(&[f64::MAX, f64::MAX, f64::MAX, f64::MAX], 2, 1.0, 1e9).unwrap_err();
        assert!(matches!(e, ExactStepError::Overflow { .. }), "{e:?}");
        // f64::MAX alone: 1025 squarings, within the budget for a 1×1 matrix, overflows.
        let e = expm(&[f64::MAX], 1, 1.0, 1e9).unwrap_err();
        assert!(matches!(e, ExactStepError::Overflow { .. }), "{e:?}");
        // -f64::MAX: exp is 0, finite.
        let e = expm(&[-f64::MAX], 1, 1.0, 1e9).unwrap();
        assert_eq!(e, vec![0.0]);
        // A stable rotation over a huge step stays bounded (an orthogonal matrix).
        let e = expm(&[0.0, 1e12, -1e12, 0.0], 2, 1.0, 1e9).unwrap();
        assert!(e.iter().all(|v| v.abs() <= 1.0 + 1e-3), "{e:?}");
        // The budget: a 53×53 matrix with norm 1e300 needs ~1000 squarings.
        let big = vec![1e300 / 53.0; 53 * 53];
        let e = expm(&big, 53, 2.0, WORK_BUDGET).unwrap_err();
        assert!(matches!(e, ExactStepError::TooMuchWork { .. }), "{e:?}");
        let text = e.to_string();
        assert!(text.contains("2 s") && text.contains("e"), "{text}");
        // Tiny and zero matrices: no squaring at all.
        assert_eq!(expm(&[0.0], 1, 1.0, 1e9).unwrap(), vec![1.0]);
        assert_eq!(expm(&[5e-324], 1, 1.0, 1e9).unwrap(), vec![1.0]);
    }

    #[test]
    fn phase_rotation_follows_sin() {
        let (w, phi, h): (f64, f64, f64) = (2.0, 0.3, 1e-3);
        let mut phase = Phase::NONE;
        let rotation = {
            let (s, c) = (w * h).sin_cos();
            (c, s)
        };
        let mut t = 0.0;
        let mut worst = 0.0f64;
        for _ in 0..10_000 {
            let (s, c) = phase.at(t, w, phi);
            worst = worst
                .max((s - (w * t + phi).sin()).abs())
                .max((c - (w * t + phi).cos()).abs());
            let next = t + h;
            phase.rotate(rotation, next);
            t = next;
        }
        // ω · ROTATIONS_BEFORE_RESYNC · ulp(10 s) / 2 = 1.8e-13 (see the constant), plus the
        // rotations' own rounding.
        assert!(worst < 3e-13, "{worst:e}");
    }

    /// A host that passes `t_k = k·h` (not the sum of its steps) still gets the rotation: one
    /// `sin_cos` per [`ROTATIONS_BEFORE_RESYNC`] steps, and the values within the same bound
    /// of `sin` and `cos` at the host's times.
    #[test]
    fn a_host_at_k_times_h_gets_the_rotation() {
        let (w, phi, h): (f64, f64, f64) = (2.0, 0.3, 1e-3);
        let mut phase = Phase::NONE;
        let rotation = {
            let (s, c) = (w * h).sin_cos();
            (c, s)
        };
        let (mut worst, mut computed, mut off_the_sum) = (0.0f64, 0, 0);
        for k in 0..10_000u32 {
            let t = f64::from(k) * h;
            off_the_sum += u32::from(!phase.time.is_nan() && phase.time != t);
            computed +=
                u32::from(phase.rotations >= ROTATIONS_BEFORE_RESYNC || phase.time.is_nan());
            let (s, c) = phase.at(t, w, phi);
            worst = worst
                .max((s - (w * t + phi).sin()).abs())
                .max((c - (w * t + phi).cos()).abs());
            phase.rotate(rotation, t + h);
        }
        assert!(
            off_the_sum > 1000,
            "the host's times differ from the sums: {off_the_sum}"
        );
        assert_eq!(
            computed, 100,
            "one sin_cos per {ROTATIONS_BEFORE_RESYNC} steps"
        );
        assert!(worst < 3e-13, "{worst:e}");
        // A time further off than a few ulps is not the carried one.
        let mut far = Phase::NONE;
        far.at(1.0, w, phi);
        far.rotate(rotation, 1.0 + h);
        far.at(1.0 + h + 1e-12, w, phi);
        assert_eq!(far.rotations, 0, "computed afresh");
    }
}
