//! The linear plant `ẋ = A x + B (u + d)` with a sinusoidal matched disturbance. Each
//! communication step (`u` and `d_ext` held constant) is exact ([`super::exact_plant`]); the
//! classic RK4 on internal substeps it replaced stays as [`LinearPlant::advance_rk4`], the
//! baseline of the benchmarks and a cross-check in the tests.

use super::Readable;
use super::exact_plant::{ExactStep, ExactStepError, Phase, first_non_finite};
use nalgebra::{DMatrix, DVector};

/// `d(t) = amplitude · sin(frequency · t + phase)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sinusoid {
    pub amplitude: f64,
    /// rad/s
    pub frequency: f64,
    /// rad
    pub phase: f64,
}

impl Sinusoid {
    /// The paper's `d = cos 2t`.
    pub const PAPER: Sinusoid = Sinusoid {
        amplitude: 1.0,
        frequency: 2.0,
        phase: std::f64::consts::FRAC_PI_2,
    };
    pub const ZERO: Sinusoid = Sinusoid {
        amplitude: 0.0,
        frequency: 0.0,
        phase: 0.0,
    };
    pub fn at(&self, t: f64) -> f64 {
        if self.amplitude == 0.0 {
            0.0
        } else {
            self.amplitude * (self.frequency * t + self.phase).sin()
        }
    }
}

/// Why a plant cannot be built.
#[derive(Clone, Debug, PartialEq)]
pub enum PlantError {
    Size(String),
    NotFinite(String),
    BadInternalStep(f64),
}

impl std::fmt::Display for PlantError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PlantError::Size(s) => write!(f, "{s}"),
            PlantError::NotFinite(field) => write!(f, "{field} is not a finite number"),
            PlantError::BadInternalStep(h) => {
                write!(f, "internal_step = {h} must be a positive finite number")
            }
        }
    }
}

impl std::error::Error for PlantError {}

/// The most floating-point operations one `advance` (one `fmi2DoStep`) may take: about
/// 0.05 s on one core (docs/reliability.md). The count of a step is its RK4 substeps
/// times the operations of one substep, which grow with the plant's order (`8n²` for the
/// linear plant), so the bound is on the work, not on the substeps: a host chooses the
/// communication step size `h` and, through `internal_step`, `A` and the disturbance, the
/// substep length, and without a bound a step of h = 1e90 (found by `cargo fuzz run
/// fmi_calls`) never returns. The shipped FMUs take 1 (Plant, 1 ms) and 10 (RemusSteering,
/// 10 ms) substeps per step, 10⁵ times below the budget.
pub const WORK_BUDGET: f64 = 1e8;

/// Why [`LinearPlant::advance`] refuses a step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StepError {
    /// The exact step's terms cannot be computed.
    Exact(ExactStepError),
    /// The RK4 step taken instead (the exact terms too costly) needs too many substeps.
    Substeps(TooManySubsteps),
    /// The new state's entry `index` (from 0) would be `value`, not finite.
    NotFinite { index: usize, value: f64 },
}

impl std::fmt::Display for StepError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StepError::Exact(e) => e.fmt(f),
            StepError::Substeps(e) => e.fmt(f),
            StepError::NotFinite { index, value } => write!(
                f,
                "x[{}] would become {}: the step is refused, the state is as before it",
                index + 1,
                Readable(*value)
            ),
        }
    }
}

impl std::error::Error for StepError {}

/// What bounds the RK4 substep of a plant.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SubstepBound {
    /// The `internal_step` parameter.
    InternalStep,
    /// `0.1 / ‖A‖∞`: the fastest mode of `A`.
    FastDynamics,
    /// `0.1 / |frequency|` of a sinusoidal disturbance.
    Disturbance,
}

impl SubstepBound {
    fn remedy(self) -> &'static str {
        match self {
            SubstepBound::InternalStep => {
                "use a shorter communication step or a larger internal_step"
            }
            SubstepBound::FastDynamics => {
                "use a shorter communication step (the substep is bound to 0.1/|A|inf by the fastest mode of A, whatever internal_step is)"
            }
            SubstepBound::Disturbance => {
                "use a shorter communication step (the substep is bound to 0.1/frequency by the disturbance, whatever internal_step is)"
            }
        }
    }
}

/// A step of `h` seconds whose substeps would take more than [`WORK_BUDGET`] operations.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TooManySubsteps {
    pub h: f64,
    pub substep: f64,
    pub bound: SubstepBound,
    /// Floating-point operations of one substep.
    pub substep_flops: f64,
}

impl std::fmt::Display for TooManySubsteps {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let substeps = (self.h / self.substep).ceil();
        write!(
            f,
            "communication step size {:e} s needs {substeps:e} RK4 substeps of {:e} s, about {:e} floating-point operations, more than the {WORK_BUDGET:e} one fmi2DoStep may take: {}",
            self.h,
            self.substep,
            substeps * self.substep_flops,
            self.bound.remedy()
        )
    }
}

impl std::error::Error for TooManySubsteps {}

/// The number of substeps of at most `substep` seconds in a step of `h` (at least 1), or
/// [`TooManySubsteps`] if `parts` pieces of the step (each rounded up to whole substeps) would
/// take more than [`WORK_BUDGET`] operations at `substep_flops` each.
pub fn count_substeps(
    h: f64,
    substep: f64,
    bound: SubstepBound,
    substep_flops: f64,
    parts: usize,
) -> Result<usize, TooManySubsteps> {
    let needed = (h / substep).ceil();
    // NaN-safe: the comparison is false for a NaN count.
    if (needed + parts as f64 - 1.0) * substep_flops <= WORK_BUDGET {
        Ok(substeps_in(h, substep))
    } else {
        Err(TooManySubsteps {
            h,
            substep,
            bound,
            substep_flops,
        })
    }
}

/// `ceil(h / substep)`, at least 1, for a step already checked by [`count_substeps`] (or a
/// part of one).
pub fn substeps_in(h: f64, substep: f64) -> usize {
    ((h / substep).ceil() as usize).max(1)
}

/// A linear plant with its state and the RK4 work vectors (allocated once). The step works
/// on plain slices: for the small n of a plant, loops beat nalgebra's general gemv.
#[derive(Clone, Debug)]
pub struct LinearPlant {
    a: DMatrix<f64>,
    b: DVector<f64>,
    x0: DVector<f64>,
    pub disturbance: Sinusoid,
    /// Upper bound for one RK4 substep, seconds.
    internal_step: f64,
    /// `A` row-major, for the step.
    a_rows: Vec<f64>,
    /// `‖A‖∞`, which bounds the substep.
    a_norm: f64,
    /// [`LinearPlant::substep_flops`], computed once.
    substep_flops: f64,
    x: Vec<f64>,
    /// k1, k2, k3, k4 and the stage state, `n` each.
    work: Vec<f64>,
    /// The state before an RK4 step, put back if the step leaves the finite range.
    before_rk4: Vec<f64>,
    /// The terms of the exact step for the last step size.
    exact: Option<ExactStep>,
    /// The step size and disturbance (amplitude, frequency) whose exact terms would cost more
    /// than [`WORK_BUDGET`]: those steps are taken with RK4.
    rk4_for: Option<(f64, f64, f64)>,
    /// The disturbance's `sin`/`cos` carried from step to step.
    phase: Phase,
}

impl LinearPlant {
    pub fn new(
        a: DMatrix<f64>,
        b: DVector<f64>,
        x0: DVector<f64>,
        disturbance: Sinusoid,
        internal_step: f64,
    ) -> Result<LinearPlant, PlantError> {
        let n = a.nrows();
        if n == 0 || a.ncols() != n {
            return Err(PlantError::Size(format!(
                "A must be square and non-empty, found {}x{}",
                a.nrows(),
                a.ncols()
            )));
        }
        if b.len() != n {
            return Err(PlantError::Size(format!(
                "B has {} entries, expected {n}",
                b.len()
            )));
        }
        if x0.len() != n {
            return Err(PlantError::Size(format!(
                "x0 has {} entries, expected {n}",
                x0.len()
            )));
        }
        for i in 0..n {
            for j in 0..n {
                finite(&format!("A[{},{}]", i + 1, j + 1), a[(i, j)])?;
            }
            finite(&format!("B[{}]", i + 1), b[i])?;
            finite(&format!("x0[{}]", i + 1), x0[i])?;
        }
        finite("d_amplitude", disturbance.amplitude)?;
        finite("d_frequency", disturbance.frequency)?;
        finite("d_phase", disturbance.phase)?;
        if !(internal_step.is_finite() && internal_step > 0.0) {
            return Err(PlantError::BadInternalStep(internal_step));
        }
        let a_rows: Vec<f64> = (0..n)
            .flat_map(|i| (0..n).map(move |j| (i, j)))
            .map(|(i, j)| a[(i, j)])
            .collect();
        let a_norm = a_rows
            .chunks(n)
            .map(|r| r.iter().map(|v| v.abs()).sum::<f64>())
            .fold(0.0, f64::max);
        Ok(LinearPlant {
            x: x0.iter().copied().collect(),
            a,
            b,
            x0,
            disturbance,
            internal_step,
            a_rows,
            a_norm,
            substep_flops: 8.0 * (n * n) as f64 + 22.0 * n as f64 + 60.0,
            work: vec![0.0; 5 * n],
            before_rk4: vec![0.0; n],
            exact: None,
            rk4_for: None,
            phase: Phase::NONE,
        })
    }

    pub fn order(&self) -> usize {
        self.x.len()
    }
    pub fn a(&self) -> &DMatrix<f64> {
        &self.a
    }
    pub fn b(&self) -> &DVector<f64> {
        &self.b
    }
    pub fn x0(&self) -> &[f64] {
        self.x0.as_slice()
    }
    pub fn internal_step(&self) -> f64 {
        self.internal_step
    }

    pub fn state(&self) -> &[f64] {
        &self.x
    }

    /// Overwrites the state (snapshots); `x` must have `order()` entries.
    pub fn set_state(&mut self, x: &[f64]) {
        self.x.copy_from_slice(x);
    }

    pub fn reset(&mut self) {
        self.x.copy_from_slice(self.x0.as_slice());
        self.phase = Phase::NONE;
    }

    /// The disturbance's carried phase (part of a snapshot with [`Self::state`]).
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// Puts back a phase from [`Self::phase`] after checking it against `d_frequency` and
    /// `d_phase`: carried values more than 1e-9 away from `sin`/`cos` of `ω t + φ` are not
    /// this plant's (a snapshot of other parameters, or corrupted).
    pub fn set_phase(&mut self, phase: Phase) -> Result<(), String> {
        if phase.time.is_nan() {
            self.phase = Phase::NONE;
            return Ok(());
        }
        let d = self.disturbance;
        let (sin, cos) = (d.frequency * phase.time + d.phase).sin_cos();
        let off = (phase.sin - sin).abs().max((phase.cos - cos).abs());
        // NaN-safe: a NaN entry fails the comparison.
        if phase.time.is_finite() && off <= 1e-9 {
            self.phase = phase;
            Ok(())
        } else {
            Err(format!(
                "the disturbance's phase (sin, cos) = ({}, {}) at t = {} s does not match sin/cos(d_frequency*t + d_phase) = ({}, {})",
                super::Readable(phase.sin),
                super::Readable(phase.cos),
                super::Readable(phase.time),
                super::Readable(sin),
                super::Readable(cos)
            ))
        }
    }

    /// Total matched disturbance `d(t) + d_ext` (from the carried phase when it is for `t`).
    pub fn disturbance_at(&self, t: f64, d_ext: f64) -> f64 {
        if self.phase.time == t && self.disturbance.amplitude != 0.0 {
            self.disturbance.amplitude * self.phase.sin + d_ext
        } else {
            self.disturbance.at(t) + d_ext
        }
    }

    /// The longest RK4 substep: at most `internal_step`, and short enough against the fastest
    /// mode (`|A|∞·dt ≤ 0.1`) and the disturbance period.
    pub fn substep_length(&self) -> f64 {
        self.substep_bound().0
    }

    /// [`Self::substep_length`] and what sets it.
    fn substep_bound(&self) -> (f64, SubstepBound) {
        let mut bound = (self.internal_step, SubstepBound::InternalStep);
        if self.a_norm > 0.0 && 0.1 / self.a_norm < bound.0 {
            bound = (0.1 / self.a_norm, SubstepBound::FastDynamics);
        }
        let d = self.disturbance;
        if d.amplitude != 0.0 && d.frequency != 0.0 && 0.1 / d.frequency.abs() < bound.0 {
            bound = (0.1 / d.frequency.abs(), SubstepBound::Disturbance);
        }
        bound
    }

    /// Floating-point operations of one RK4 substep: four evaluations of `A x + B·input`
    /// (`2n² + 2n` each), the stage and final sums, three disturbance values.
    pub fn substep_flops(&self) -> f64 {
        self.substep_flops
    }

    /// Number of RK4 substeps for a step of length `h` (see [`Self::substep_length`]), or
    /// why the step is refused (more work than [`WORK_BUDGET`]).
    pub fn substeps(&self, h: f64) -> Result<usize, TooManySubsteps> {
        let (substep, bound) = self.substep_bound();
        count_substeps(h, substep, bound, self.substep_flops(), 1)
    }

    /// Advances the state exactly from `t` to `t + h` with `u` and `d_ext` held constant. The
    /// step's terms are computed on the first step of each size `h` (or after a change of
    /// the disturbance). Where they would take more than [`WORK_BUDGET`] operations (a plant
    /// of more than about 140 states, or a huge `‖A‖·h`), the step is taken with RK4
    /// ([`Self::advance_rk4`]) instead; a step that neither can take (the exponential not
    /// finite, or too many RK4 substeps), or whose new state would not be finite, is refused and
    /// changes nothing.
    pub fn advance(&mut self, t: f64, h: f64, u: f64, d_ext: f64) -> Result<(), StepError> {
        let d = self.disturbance;
        if !self
            .exact
            .as_ref()
            .is_some_and(|e| e.is_for(h, d.amplitude, d.frequency))
        {
            if self.rk4_for == Some((h, d.amplitude, d.frequency)) {
                return self.rk4_instead(t, h, u, d_ext);
            }
            match ExactStep::new(&self.a_rows, self.b.as_slice(), d.amplitude, d.frequency, h) {
                Ok(terms) => self.exact = Some(terms),
                Err(ExactStepError::TooMuchWork { .. }) => {
                    self.rk4_for = Some((h, d.amplitude, d.frequency));
                    return self.rk4_instead(t, h, u, d_ext);
                }
                Err(e) => return Err(StepError::Exact(e)),
            }
        }
        let Some(exact) = &self.exact else {
            unreachable!("set above")
        };
        let (sin, cos) = if d.amplitude == 0.0 {
            (0.0, 0.0)
        } else {
            self.phase.at(t, d.frequency, d.phase)
        };
        exact
            .step_in_place(&mut self.x, u + d_ext, sin, cos, &mut self.work)
            .map_err(|(index, value)| StepError::NotFinite { index, value })?;
        if d.amplitude != 0.0 {
            self.phase.rotate(exact.rotation, t + h);
        }
        Ok(())
    }

    /// The RK4 step where the exact terms cost too much; the carried phase is dropped. A
    /// state that leaves the finite range is put back.
    #[cold]
    fn rk4_instead(&mut self, t: f64, h: f64, u: f64, d_ext: f64) -> Result<(), StepError> {
        self.phase = Phase::NONE;
        self.before_rk4.copy_from_slice(&self.x);
        self.advance_rk4(t, h, u, d_ext)
            .map_err(StepError::Substeps)?;
        if let Err((index, value)) = first_non_finite(&self.x) {
            self.x.copy_from_slice(&self.before_rk4);
            return Err(StepError::NotFinite { index, value });
        }
        Ok(())
    }

    /// Advances the state from `t` to `t + h` with classic RK4 on substeps of at most
    /// [`Self::substep_length`]; a step that would take more than [`WORK_BUDGET`] operations
    /// is refused and changes nothing.
    pub fn advance_rk4(
        &mut self,
        t: f64,
        h: f64,
        u: f64,
        d_ext: f64,
    ) -> Result<(), TooManySubsteps> {
        let m = self.substeps(h)?;
        let dt = h / m as f64;
        for k in 0..m {
            self.rk4(t + k as f64 * dt, dt, u, d_ext);
        }
        Ok(())
    }

    fn rk4(&mut self, t: f64, dt: f64, u: f64, d_ext: f64) {
        let n = self.x.len();
        let (k1, rest) = self.work.split_at_mut(n);
        let (k2, rest) = rest.split_at_mut(n);
        let (k3, rest) = rest.split_at_mut(n);
        let (k4, stage) = rest.split_at_mut(n);
        let (a, b, x) = (&self.a_rows, self.b.as_slice(), &mut self.x);
        let input_start = u + d_ext + self.disturbance.at(t);
        let input_mid = u + d_ext + self.disturbance.at(t + 0.5 * dt);
        let input_end = u + d_ext + self.disturbance.at(t + dt);
        rate(a, b, x, input_start, k1);
        combine(stage, x, 0.5 * dt, k1);
        rate(a, b, stage, input_mid, k2);
        combine(stage, x, 0.5 * dt, k2);
        rate(a, b, stage, input_mid, k3);
        combine(stage, x, dt, k3);
        rate(a, b, stage, input_end, k4);
        for i in 0..n {
            x[i] += dt / 6.0 * k1[i];
            x[i] += dt / 3.0 * k2[i];
            x[i] += dt / 3.0 * k3[i];
            x[i] += dt / 6.0 * k4[i];
        }
    }
}

/// `out = A x + B·input`, `A` row-major.
fn rate(a: &[f64], b: &[f64], x: &[f64], input: f64, out: &mut [f64]) {
    let n = x.len();
    for (i, o) in out.iter_mut().enumerate() {
        let row = &a[i * n..(i + 1) * n];
        let ax: f64 = row.iter().zip(x).fold(0.0, |acc, (a, x)| acc + a * x);
        *o = b[i] * input + ax;
    }
}

/// `out = x + c·k`
fn combine(out: &mut [f64], x: &[f64], c: f64, k: &[f64]) {
    for ((o, x), k) in out.iter_mut().zip(x).zip(k) {
        *o = c * k + x;
    }
}

fn finite(field: &str, v: f64) -> Result<(), PlantError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(PlantError::NotFinite(field.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Exact zero-order-hold step from the matrix exponential of `[[A, B], [0, 0]]·h`.
    fn exact_step(
        a: &DMatrix<f64>,
        b: &DVector<f64>,
        x: &DVector<f64>,
        u: f64,
        h: f64,
    ) -> DVector<f64> {
        let n = a.nrows();
        let mut m = DMatrix::zeros(n + 1, n + 1);
        m.view_mut((0, 0), (n, n)).copy_from(&(a * h));
        m.view_mut((0, n), (n, 1)).copy_from(&(b * h));
        let e = m.exp();
        e.view((0, 0), (n, n)) * x + e.view((0, n), (n, 1)) * DVector::from_element(1, u)
    }

    fn check_against_expm(a: DMatrix<f64>, b: DVector<f64>, x0: DVector<f64>) {
        let mut plant =
            LinearPlant::new(a.clone(), b.clone(), x0.clone(), Sinusoid::ZERO, 1e-4).unwrap();
        let mut x = x0;
        let h = 1e-3;
        for k in 0..2000 {
            let u = (k as f64 * 0.37).sin();
            plant
                .advance(k as f64 * h, h, u, 0.0)
                .expect("a step within WORK_BUDGET");
            x = exact_step(&a, &b, &x, u, h);
            let err = (DVector::from_column_slice(plant.state()) - &x).amax();
            assert!(err < 1e-10 * x.amax().max(1.0), "step {k}: error {err:e}");
        }
    }

    #[test]
    fn matches_matrix_exponential_paper_plant() {
        check_against_expm(
            crate::design::paper_a(),
            crate::design::paper_b(),
            DVector::from_column_slice(&[1.0, 1.0]),
        );
    }

    #[test]
    fn matches_matrix_exponential_third_order() {
        let a = DMatrix::from_row_slice(3, 3, &[-1.0, 2.0, 0.0, -2.0, -1.0, 0.5, 0.0, 1.0, -4.0]);
        let b = DVector::from_column_slice(&[0.0, 1.0, 1.0]);
        check_against_expm(a, b, DVector::from_column_slice(&[1.0, -1.0, 0.5]));
    }

    #[test]
    fn disturbance_enters_with_b() {
        // With A = 0, x(t) = x0 + B ∫ d: for d = sin t over [0, π], the integral is 2.
        let mut plant = LinearPlant::new(
            DMatrix::zeros(1, 1),
            DVector::from_element(1, 1.0),
            DVector::from_element(1, 0.0),
            Sinusoid {
                amplitude: 1.0,
                frequency: 1.0,
                phase: 0.0,
            },
            1e-3,
        )
        .unwrap();
        let steps = 1000;
        let h = std::f64::consts::PI / steps as f64;
        for k in 0..steps {
            plant
                .advance(k as f64 * h, h, 0.0, 0.0)
                .expect("a step within WORK_BUDGET");
        }
        assert!((plant.state()[0] - 2.0).abs() < 1e-10);
    }

    #[test]
    fn rejects_bad_plants() {
        let a = crate::design::paper_a();
        let b = crate::design::paper_b();
        let x0 = DVector::from_column_slice(&[1.0, f64::NAN]);
        let e = LinearPlant::new(a.clone(), b.clone(), x0, Sinusoid::PAPER, 1e-4).unwrap_err();
        assert_eq!(e, PlantError::NotFinite("x0[2]".into()));
        let x0 = DVector::from_column_slice(&[1.0, 1.0]);
        let e = LinearPlant::new(a, b, x0, Sinusoid::PAPER, 0.0).unwrap_err();
        assert_eq!(e, PlantError::BadInternalStep(0.0));
    }
    /// A step whose new state would overflow is refused with the entry and its value, and
    /// changes neither the state nor the disturbance's carried phase; the next finite step
    /// is the step from the old state. Orders 2 (the fixed-size path) and 6 (the general
    /// one), exact terms, and 150 states (RK4: the exact terms cost too much).
    #[test]
    fn a_step_that_would_leave_the_finite_range_changes_nothing() {
        for n in [2, 6, 150] {
            let a = DMatrix::from_diagonal_element(n, n, 1.0);
            let b = DVector::from_element(n, 1.0);
            let mut x0 = DVector::from_element(n, 1.0);
            x0[n - 1] = 1.7e308;
            let mut plant = LinearPlant::new(a, b, x0.clone(), Sinusoid::PAPER, 1e-3).unwrap();
            plant.advance(0.0, 1e-3, 0.0, 0.0).expect("a finite step");
            let (state, phase) = (plant.state().to_vec(), plant.phase());
            let refused = plant.advance(1e-3, 0.2, 0.0, 0.0).unwrap_err();
            let StepError::NotFinite { index, value } = refused else {
                panic!("n = {n}: {refused}")
            };
            // Exactly, only the last entry overflows; in RK4 its stages reach the others.
            assert!(index < n && !value.is_finite(), "n = {n}: {refused}");
            assert!(n == 150 || index == n - 1, "n = {n}: {refused}");
            let text = refused.to_string();
            assert!(
                text.contains(&format!("x[{}] would become", index + 1)),
                "{text}"
            );
            assert_eq!(plant.state(), &state[..], "n = {n}");
            // (Debug: no phase carried yet is a NaN time.)
            assert_eq!(
                format!("{:?}", plant.phase()),
                format!("{phase:?}"),
                "n = {n}"
            );
            // The next step is the one a plant that was never refused takes, bit for bit.
            let mut never_refused = LinearPlant::new(
                DMatrix::from_diagonal_element(n, n, 1.0),
                DVector::from_element(n, 1.0),
                x0,
                Sinusoid::PAPER,
                1e-3,
            )
            .unwrap();
            never_refused
                .advance(0.0, 1e-3, 0.0, 0.0)
                .expect("a finite step");
            for p in [&mut plant, &mut never_refused] {
                p.advance(1e-3, 1e-3, 0.0, 0.0).expect("a finite step");
            }
            let bits = |p: &LinearPlant| p.state().iter().map(|v| v.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&plant), bits(&never_refused), "n = {n}");
        }
    }
}
