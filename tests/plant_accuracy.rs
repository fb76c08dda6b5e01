//! The plant's RK4 (`LinearPlant::advance`) against the exact solution of
//! `ẋ = A x + B (u + d_ext + a·sin(ω t + φ))` over each communication step, with `u` and
//! `d_ext` held over the step.
//!
//! The exact step comes from the matrix exponential of an augmented linear system with state
//! `[x; p; q; c]`: `ṗ = ω q`, `q̇ = −ω p`, `ċ = 0`, `ẋ = A x + B (c + a p)`, started from
//! `p = sin(ω t_k + φ)`, `q = cos(ω t_k + φ)`, `c = u_k + d_ext,k`. Then `p(t) = sin(ω t + φ)`
//! exactly, and `x(t_k + h)` is the first `n` entries of `exp(M h)·z(t_k)`. Nothing of the
//! plant's code is used for the reference.
//!
//! Two errors are measured, both relative to `max(1, ‖x‖∞)` so that they are absolute errors
//! while `|x| ≤ 1` and relative errors on the open-loop paper plant, which grows like `e^{2t}`
//! (to about 8e8 at 10 s):
//!
//! * **global**: the plant and the exact solution each run on their own for the whole run;
//! * **local**: at every step the exact step is taken from the plant's own state, so this is
//!   the error of one communication step.
//!
//! Tolerances. RK4's error per substep of length `dt` is about `(L·dt)^5 / 5!` relative to the
//! state, with `L = max(‖A‖∞, |ω|)`: the first term of `e^z` that the 4th-order Taylor
//! polynomial `R(z)` of RK4 leaves out. For the paper's plant (`L = 2`) at `dt ≤ 1 ms` that is
//! ≤ 2.7e-16, at the rounding level. It has the same sign at every step, though, so on the
//! unstable mode (`λ = 2`, which carries relative errors along undamped) it adds up to about
//! 10⁴ × 2.7e-16 ≈ 3e-12 over 10 s. The tolerance is 1e-9: more than two orders above that,
//! and far below the error of a plausible defect (d held over the step instead of evaluated
//! at the stage times: ~ω·a·dt²/2 = 1e-6 per step; a 2nd-order scheme: (L dt)³/6 ≈ 1.3e-9
//! per step, ~1e-5 over 10 s). For the fast plants, see `fast_plants_keep_accuracy`.
//!
//! Each case runs with the shipped `internal_step` (`fmu/Plant.toml`) and with 1e-4; both
//! must pass. Run with `--nocapture` to see the measured errors.

use fsmc::control::{LinearPlant, Sinusoid};
use fsmc::models::DesignFile;
use nalgebra::{DMatrix, DVector};

/// The exact map over one step of length `h` with `c = u + d_ext` held.
struct ExactStep {
    n: usize,
    phi: DMatrix<f64>,
    d: Sinusoid,
}

impl ExactStep {
    fn new(a: &DMatrix<f64>, b: &DVector<f64>, d: Sinusoid, h: f64) -> ExactStep {
        let n = a.nrows();
        let (p, q, c) = (n, n + 1, n + 2);
        let mut m = DMatrix::zeros(n + 3, n + 3);
        m.view_mut((0, 0), (n, n)).copy_from(a);
        for i in 0..n {
            m[(i, p)] = b[i] * d.amplitude;
            m[(i, c)] = b[i];
        }
        m[(p, q)] = d.frequency;
        m[(q, p)] = -d.frequency;
        ExactStep {
            n,
            phi: (m * h).exp(),
            d,
        }
    }

    fn step(&self, x: &[f64], t: f64, c: f64) -> DVector<f64> {
        let arg = self.d.frequency * t + self.d.phase;
        let mut z = DVector::zeros(self.n + 3);
        z.rows_mut(0, self.n).copy_from_slice(x);
        z[self.n] = arg.sin();
        z[self.n + 1] = arg.cos();
        z[self.n + 2] = c;
        (&self.phi * z).rows(0, self.n).into_owned()
    }
}

fn sgn(v: f64) -> f64 {
    if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// The held input at `t_k`: smooth part plus jumps, `u_k = sin 3t + 0.5 sgn(sin 7t) − K x_k`
/// (`K` empty: open loop), and `d_ext,k = 0.2 cos 5t`.
fn inputs(t: f64, x: &[f64], k: &[f64]) -> (f64, f64) {
    let feedback: f64 = k.iter().zip(x).map(|(k, x)| k * x).sum();
    (
        (3.0 * t).sin() + 0.5 * sgn((7.0 * t).sin()) - feedback,
        0.2 * (5.0 * t).cos(),
    )
}

#[derive(Debug)]
struct Errors {
    global: f64,
    local: f64,
    substeps: usize,
    largest_x: f64,
}

/// Runs `plant` and the exact solution from the plant's `x0` for `stop` seconds at step `h`.
fn compare(mut plant: LinearPlant, h: f64, stop: f64, k: &[f64]) -> Errors {
    let exact = ExactStep::new(plant.a(), plant.b(), plant.disturbance, h);
    let mut x = DVector::from_column_slice(plant.x0());
    let scale = |v: &DVector<f64>| v.amax().max(1.0);
    let mut e = Errors {
        global: 0.0,
        local: 0.0,
        substeps: plant.substeps(h).expect("a step within WORK_BUDGET"),
        largest_x: x.amax(),
    };
    let steps = (stop / h).round() as usize;
    for step in 0..steps {
        let t = step as f64 * h;
        let (u, d_ext) = inputs(t, plant.state(), k);
        let one_step = exact.step(plant.state(), t, u + d_ext);
        plant
            .advance(t, h, u, d_ext)
            .expect("a step within WORK_BUDGET");
        let (u, d_ext) = inputs(t, x.as_slice(), k);
        x = exact.step(x.as_slice(), t, u + d_ext);
        let p = DVector::from_column_slice(plant.state());
        e.local = e.local.max((&p - &one_step).amax() / scale(&one_step));
        e.global = e.global.max((&p - &x).amax() / scale(&x));
        e.largest_x = e.largest_x.max(x.amax());
    }
    e
}

fn shipped_plant() -> LinearPlant {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fmu/Plant.toml");
    DesignFile::load(&path)
        .expect("fmu/Plant.toml")
        .as_plant()
        .expect("a plant design")
        .linear_plant()
        .expect("the shipped plant")
}

fn with_internal_step(p: &LinearPlant, internal_step: f64) -> LinearPlant {
    LinearPlant::new(
        p.a().clone(),
        p.b().clone(),
        DVector::from_column_slice(p.x0()),
        p.disturbance,
        internal_step,
    )
    .unwrap()
}

/// Stabilises the paper's plant: `A − B K` has the poles −1 and −2.
const K_PAPER: [f64; 2] = [5.0, 2.0];

/// Checks `plant` (shipped internal step) and the same plant at 1e-4 against `tol`.
fn check(name: &str, plant: LinearPlant, h: f64, k: &[f64], tol: f64) {
    let fine = with_internal_step(&plant, 1e-4);
    for (which, p) in [("shipped", plant), ("1e-4", fine)] {
        let internal_step = p.internal_step();
        let e = compare(p, h, 10.0, k);
        println!(
            "{name}, h = {h:e}, internal_step = {internal_step:e} ({which}), {} substeps: \
             global {:.2e}, local {:.2e} (max |x| {:.2e}; tolerance {tol:e})",
            e.substeps, e.global, e.local, e.largest_x
        );
        assert!(
            e.global <= tol && e.local <= tol,
            "{name}, h = {h}, internal_step = {internal_step}: {e:?} exceeds {tol:e}"
        );
    }
}

#[test]
fn exact_reference_is_right() {
    // A = 0, B = 1: x(t + h) = x + c h + (a/ω)(cos(ωt + φ) − cos(ω(t + h) + φ)).
    let d = Sinusoid {
        amplitude: 0.7,
        frequency: 3.0,
        phase: 0.4,
    };
    let (h, t, x, c) = (0.3, 1.1, 0.25, -0.6);
    let exact = ExactStep::new(&DMatrix::zeros(1, 1), &DVector::from_element(1, 1.0), d, h);
    let closed_form = x
        + c * h
        + d.amplitude / d.frequency * ((3.0 * t + 0.4f64).cos() - (3.0 * (t + h) + 0.4f64).cos());
    let got = exact.step(&[x], t, c)[0];
    assert!((got - closed_form).abs() < 1e-14, "{got} vs {closed_form}");
    // A = −λ, d = 0: x(t + h) = e^{−λh} x + (1 − e^{−λh}) c / λ.
    let lambda = 4.0;
    let exact = ExactStep::new(
        &DMatrix::from_element(1, 1, -lambda),
        &DVector::from_element(1, 1.0),
        Sinusoid::ZERO,
        h,
    );
    let e = (-lambda * h).exp();
    let closed_form = e * x + (1.0 - e) * c / lambda;
    let got = exact.step(&[x], t, c)[0];
    assert!((got - closed_form).abs() < 1e-14, "{got} vs {closed_form}");
}

#[test]
fn shipped_plant_matches_exact_solution_at_1ms() {
    let plant = shipped_plant();
    // Open loop: x grows to ~1e9; the error is relative (see the top of the file).
    check("paper plant, open loop", plant.clone(), 1e-3, &[], 1e-9);
    // Under a stabilising state feedback x stays O(1): an absolute error.
    check("paper plant, u = w - Kx", plant, 1e-3, &K_PAPER, 1e-9);
}

#[test]
fn shipped_plant_matches_exact_solution_at_10ms() {
    // A longer communication step: the substep cap (internal_step) splits it, so the
    // substeps are as long as at 1 ms.
    let plant = shipped_plant();
    check("paper plant, open loop", plant.clone(), 1e-2, &[], 1e-9);
    check("paper plant, u = w - Kx", plant, 1e-2, &K_PAPER, 1e-9);
}

#[test]
fn fast_plants_keep_accuracy() {
    let shipped = shipped_plant();
    let plant = |a: &[f64], d: Sinusoid| {
        LinearPlant::new(
            DMatrix::from_row_slice(2, 2, a),
            DVector::from_column_slice(&[1.0, 0.5]),
            DVector::from_column_slice(&[1.0, -1.0]),
            d,
            shipped.internal_step(),
        )
        .unwrap()
    };
    let d = shipped.disturbance;
    // The tolerances: a damped mode with decay rate σ forgets an error after about 1/(σ·dt)
    // substeps, so the global error is bounded by about the per-substep error (‖A‖∞·dt)⁵/5!
    // times 1/(σ·dt).
    //
    // ‖A‖∞ = 50 (eigenvalues −30 ± 20i). 0.1/‖A‖∞ = 2 ms, so a 1e-3 internal step is what
    // caps the substep: ‖A‖∞·dt = 0.05, (0.05)⁵/5! = 2.6e-9 per substep, σ·dt = 0.03:
    // 2.6e-9 / 0.03 ≈ 9e-8, tolerance 1e-7.
    check(
        "|A| = 50",
        plant(&[-30.0, 20.0, -20.0, -30.0], d),
        1e-3,
        &[],
        1e-7,
    );
    // ‖A‖∞ = 500 (−300 ± 200i): the automatic bound 0.1/‖A‖∞ = 0.2 ms is shorter than a
    // 1e-3 internal step, so ‖A‖∞·dt = 0.1: 0.1⁵/5! = 8.3e-8 per substep, σ·dt = 0.06:
    // 1.4e-6, tolerance 2e-6. (Without that bound, dt = 1 ms gives ‖A‖∞·dt = 0.5, where
    // e^z − R(z) is already 2.4e-4 for z = −0.5.)
    check(
        "|A| = 500",
        plant(&[-300.0, 200.0, -200.0, -300.0], d),
        1e-3,
        &[],
        2e-6,
    );
    // A fast disturbance, sin(400 t + 0.3), on a slow damped plant (−1 ± 2i): the bound
    // 0.1/|ω| = 0.25 ms applies. RK4 integrates the forcing like Simpson's rule, with an
    // error per substep of about dt⁵·a·ω⁴/2880 = dt·a·(ω·dt)⁴/2880 ≈ 8.7e-12. These errors
    // change sign with the disturbance, so they cancel over each period (2π/ω = 63 substeps)
    // instead of adding up over 1/(σ·dt) = 4000 substeps: about 63 × 8.7e-12 ≈ 5.5e-10 at
    // most, tolerance 1e-8.
    let fast_d = Sinusoid {
        amplitude: 1.0,
        frequency: 400.0,
        phase: 0.3,
    };
    check(
        "d = sin(400t + 0.3)",
        plant(&[-1.0, 2.0, -2.0, -1.0], fast_d),
        1e-3,
        &[],
        1e-8,
    );
}
