//! The plant's exact step (`LinearPlant::advance`) against closed-form solutions written out
//! by hand (no matrix exponential in the reference), and its refusals.
//!
//! References. For `ẋ = −λ x + c + a sin(ω t + φ)` with `c` held over a step from `t_k`:
//! `x(s) = (x_k − c/λ − x_p(t_k)) e^{−λ(s − t_k)} + c/λ + x_p(s)`, with the particular
//! solution `x_p = α sin θ + β cos θ`, `θ = ω s + φ`, `α = aλ/(λ² + ω²)`, `β = −aω/(λ² + ω²)`.
//! For the paper's plant `ẋ₁ = 2 x₁ + c + a sin θ`, `ẋ₂ = x₁` with `c` constant over the run:
//! `x₁ = K e^{2t} − c/2 + x_p(t)`, `α = −2a/(4 + ω²)`, `β = −aω/(4 + ω²)`,
//! `K = x₁(0) + c/2 − x_p(0)`, and `x₂ = x₂(0) + K (e^{2t} − 1)/2 − c t/2 + [(−α cos θ + β sin θ)/ω]₀ᵗ`.
//!
//! Tolerances. The exact step's only error is rounding: a few ulps per step in `Φ`, and the
//! carried phase, which follows `k·h` while the time summed step by step drifts from it by up
//! to half an ulp of `t` per step; the phase is recomputed every 100 steps, so it is off by at
//! most `δ = ω · 100 · ulp(10 s)/2 = 4.4e-13` (ω = 5). On the stable scalar plant an error `δ`
//! in `d` moves `x` by about `a·δ/λ ≈ 1.2e-13`, and rounding errors are forgotten at the
//! rate λ: tolerance 5e-13. On the open-loop paper plant the unstable mode (λ = 2) carries relative
//! errors along undamped, 10⁴ steps at 1 ms: ≤ 10⁴ × a few 1e-16 ≈ 1e-12 relative, tolerance
//! 1e-11, a hundred times below the 1e-9 the RK4 integration was held to.

use fsmc::control::exact_plant::{ExactStepError, Phase};
use fsmc::control::{LinearPlant, Sinusoid, StepError};
use nalgebra::{DMatrix, DVector};

fn sgn(v: f64) -> f64 {
    if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// The stable scalar plant `ẋ = −λ x + u + d_ext + a sin(ω t + φ)` for 10 s at step `h`, the
/// input switching like a sliding-mode law (`u = −sgn(x) + sin 3t`), against the closed form.
fn scalar_against_closed_form(h: f64, alternate_with: Option<f64>) -> f64 {
    let (lambda, d) = (
        3.0,
        Sinusoid {
            amplitude: 0.8,
            frequency: 5.0,
            phase: 0.4,
        },
    );
    let mut plant = LinearPlant::new(
        DMatrix::from_element(1, 1, -lambda),
        DVector::from_element(1, 1.0),
        DVector::from_element(1, 0.7),
        d,
        1e-3,
    )
    .unwrap();
    let den = lambda * lambda + d.frequency * d.frequency;
    let (alpha, beta) = (d.amplitude * lambda / den, -d.amplitude * d.frequency / den);
    let xp = |s: f64| {
        let (sin, cos) = (d.frequency * s + d.phase).sin_cos();
        alpha * sin + beta * cos
    };
    let (mut t, mut x, mut worst) = (0.0f64, 0.7f64, 0.0f64);
    let mut k = 0;
    while t < 10.0 - 1e-12 {
        // With `alternate_with`, every other step has another size: the terms are computed
        // again whenever h changes.
        let step = match alternate_with {
            Some(other) if k % 2 == 1 => other,
            _ => h,
        };
        let (u, d_ext) = (-sgn(x) + (3.0 * t).sin(), 0.1 * (2.0 * t).cos());
        let c = u + d_ext;
        plant.advance(t, step, u, d_ext).expect("a finite step");
        let next = t + step;
        x = (x - c / lambda - xp(t)) * (-lambda * step).exp() + c / lambda + xp(next);
        t = next;
        k += 1;
        worst = worst.max((plant.state()[0] - x).abs() / x.abs().max(1.0));
        // The output d uses the carried phase: it must equal the sinusoid at the step's end.
        let d_out = plant.disturbance_at(t, 0.0);
        assert!(
            (d_out - d.at(t)).abs() < 1e-12,
            "d at t = {t}: {d_out} vs {}",
            d.at(t)
        );
    }
    worst
}

#[test]
fn stable_plant_matches_closed_form_at_1ms_and_10ms() {
    for h in [1e-3, 1e-2] {
        let e = scalar_against_closed_form(h, None);
        println!("scalar plant, h = {h:e}: worst error {e:.2e} (tolerance 5e-13)");
        assert!(e < 5e-13, "h = {h}: {e:e}");
    }
    let e = scalar_against_closed_form(1e-3, Some(2.5e-3));
    println!("scalar plant, h = 1e-3 and 2.5e-3 alternating: worst error {e:.2e}");
    assert!(e < 5e-13, "alternating steps: {e:e}");
}

#[test]
fn paper_plant_open_loop_matches_closed_form() {
    let d = Sinusoid::PAPER;
    let c = 0.3;
    let (x10, x20) = (1.0, 1.0);
    let w = d.frequency;
    let den = 4.0 + w * w;
    let (alpha, beta) = (-2.0 * d.amplitude / den, -d.amplitude * w / den);
    let theta = |t: f64| w * t + d.phase;
    let xp = |t: f64| alpha * theta(t).sin() + beta * theta(t).cos();
    let xp_integral = |t: f64| (-alpha * theta(t).cos() + beta * theta(t).sin()) / w;
    let kk = x10 + c / 2.0 - xp(0.0);
    let exact = |t: f64| {
        let e2t = (2.0 * t).exp();
        [
            kk * e2t - c / 2.0 + xp(t),
            x20 + kk * (e2t - 1.0) / 2.0 - c * t / 2.0 + xp_integral(t) - xp_integral(0.0),
        ]
    };
    for h in [1e-3f64, 1e-2] {
        let mut plant = LinearPlant::new(
            DMatrix::from_row_slice(2, 2, &[2.0, 0.0, 1.0, 0.0]),
            DVector::from_column_slice(&[1.0, 0.0]),
            DVector::from_column_slice(&[x10, x20]),
            d,
            1e-3,
        )
        .unwrap();
        let steps = (10.0 / h).round() as usize;
        let mut worst = 0.0f64;
        for k in 0..steps {
            let t = k as f64 * h;
            // u + d_ext = c, split between them.
            plant.advance(t, h, c - 0.1, 0.1).expect("a finite step");
            let x = exact((k + 1) as f64 * h);
            let scale = x[0].abs().max(x[1].abs()).max(1.0);
            for (p, e) in plant.state().iter().zip(x) {
                worst = worst.max((p - e).abs() / scale);
            }
        }
        println!(
            "paper plant, open loop, h = {h:e}: worst relative error {worst:.2e} (tolerance 1e-11)"
        );
        assert!(worst < 1e-11, "h = {h}: {worst:e}");
    }
}

#[test]
fn exact_and_fine_rk4_agree() {
    // The exact step and the RK4 it replaced (internal_step 1e-4), on a third-order plant
    // with a fast disturbance: the same trajectory to RK4's own error.
    let a = DMatrix::from_row_slice(3, 3, &[-1.0, 2.0, 0.0, -2.0, -1.0, 0.5, 0.0, 1.0, -4.0]);
    let b = DVector::from_column_slice(&[0.0, 1.0, 1.0]);
    let x0 = DVector::from_column_slice(&[1.0, -1.0, 0.5]);
    let d = Sinusoid {
        amplitude: 0.5,
        frequency: 40.0,
        phase: 0.2,
    };
    let mut exact = LinearPlant::new(a.clone(), b.clone(), x0.clone(), d, 1e-4).unwrap();
    let mut rk4 = LinearPlant::new(a, b, x0, d, 1e-4).unwrap();
    let h = 1e-3;
    for k in 0..5000 {
        let t = k as f64 * h;
        let u = (3.0 * t).sin();
        exact.advance(t, h, u, 0.0).unwrap();
        rk4.advance_rk4(t, h, u, 0.0).unwrap();
    }
    let diff = exact
        .state()
        .iter()
        .zip(rk4.state())
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    // RK4 at dt = 1e-4 with ω dt = 4e-3: a global error of order 1e-13.
    assert!(diff < 1e-10, "{diff:e}");
}

#[test]
fn steps_that_cannot_be_exact_are_refused_and_change_nothing() {
    let mut plant = LinearPlant::new(
        DMatrix::from_row_slice(2, 2, &[2.0, 0.0, 1.0, 0.0]),
        DVector::from_column_slice(&[1.0, 0.0]),
        DVector::from_column_slice(&[1.0, 1.0]),
        Sinusoid::PAPER,
        1e-3,
    )
    .unwrap();
    plant.advance(0.0, 1e-3, 0.0, 0.0).unwrap();
    let before = plant.state().to_vec();
    // e^{2·1000} overflows; h = 1e300 and f64::MAX make M·h overflow.
    for h in [1e3, 1e300, f64::MAX] {
        let e = plant.advance(1e-3, h, 0.0, 0.0).unwrap_err();
        assert!(
            matches!(e, StepError::Exact(ExactStepError::Overflow { .. })),
            "{e:?}"
        );
        let text = e.to_string();
        assert!(
            text.contains("communication step size") && text.contains("shorter"),
            "{text}"
        );
        assert!(text.len() < 300, "{text}");
        assert_eq!(plant.state(), &before[..]);
    }
    // A step that is still exact after the refusals.
    plant.advance(1e-3, 1e-3, 0.0, 0.0).unwrap();
    assert!(plant.state().iter().all(|v| v.is_finite()));
    // A stable plant takes a very long step: the state decays to the forced response.
    let mut stable = LinearPlant::new(
        DMatrix::from_element(1, 1, -1.0),
        DVector::from_element(1, 1.0),
        DVector::from_element(1, 5.0),
        Sinusoid::ZERO,
        1e-3,
    )
    .unwrap();
    stable.advance(0.0, 1e6, 2.0, 0.0).unwrap();
    assert!(
        (stable.state()[0] - 2.0).abs() < 1e-12,
        "{}",
        stable.state()[0]
    );
}

#[test]
fn a_phase_of_other_parameters_is_refused() {
    let mut plant = LinearPlant::new(
        DMatrix::from_element(1, 1, -1.0),
        DVector::from_element(1, 1.0),
        DVector::from_element(1, 0.0),
        Sinusoid::PAPER,
        1e-3,
    )
    .unwrap();
    for k in 0..10 {
        plant.advance(k as f64 * 1e-3, 1e-3, 0.0, 0.0).unwrap();
    }
    let saved = plant.phase();
    assert!((saved.time - 1e-2).abs() < 1e-15, "{}", saved.time);
    plant.set_phase(saved).unwrap();
    plant.set_phase(Phase::NONE).unwrap();
    let wrong = Phase {
        sin: saved.sin + 1e-6,
        ..saved
    };
    let e = plant.set_phase(wrong).unwrap_err();
    assert!(e.contains("does not match"), "{e}");
    let e = plant
        .set_phase(Phase {
            time: f64::INFINITY,
            ..saved
        })
        .unwrap_err();
    assert!(e.contains("does not match"), "{e}");
}

#[test]
fn plants_too_large_for_the_exponential_take_rk4_steps() {
    // n = 150: exp of the 153×153 augmented matrix would take about 18·2·153³ = 1.3e8
    // operations, more than one fmi2DoStep may take; the step is RK4's, bit for bit.
    let n = 150;
    let a = DMatrix::from_fn(n, n, |i, j| {
        if i == j {
            -1.0
        } else if j == i + 1 {
            0.5
        } else {
            0.0
        }
    });
    let b = DVector::from_element(n, 1.0);
    let x0 = DVector::from_element(n, 1.0);
    let mut plant =
        LinearPlant::new(a.clone(), b.clone(), x0.clone(), Sinusoid::PAPER, 1e-3).unwrap();
    let mut rk4 = LinearPlant::new(a, b, x0, Sinusoid::PAPER, 1e-3).unwrap();
    for k in 0..20 {
        let t = k as f64 * 1e-3;
        plant.advance(t, 1e-3, 0.2, 0.0).unwrap();
        rk4.advance_rk4(t, 1e-3, 0.2, 0.0).unwrap();
    }
    assert_eq!(plant.state(), rk4.state());
    // A step too long for RK4's budget as well is refused with RK4's reason.
    let e = plant.advance(0.02, 1e6, 0.0, 0.0).unwrap_err();
    assert!(matches!(e, StepError::Substeps(_)), "{e:?}");
    assert!(e.to_string().contains("RK4 substeps"), "{e}");
}
