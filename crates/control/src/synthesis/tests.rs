//! The synthesis against analytic values: Ackermann's surface for the paper's plant and the
//! shipped heading autopilot, against the direct formula; the logarithm against closed-form
//! exponentials; the identification against an exactly discretised plant; the refusals.

use super::gains::{DisturbanceBounds, Spec};
use super::identify::{
    self, AmplitudeSearch, Channels, Excitation, Experiment, IdentifyError, OperatingPoint, Records,
};
use super::linalg::logm;
use super::surface::{SurfaceError, ackermann};
use super::{SynthesisError, synthesise};
use nalgebra::{Complex, DMatrix, DVector, RowDVector};

fn real(zeros: &[f64]) -> Vec<Complex<f64>> {
    zeros.iter().map(|z| Complex::new(*z, 0.0)).collect()
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn paper_plant_with_zero_minus_one_gives_c_one_one() {
    // By hand: K = [[1, 2], [0, 1]], e_n' K^-1 = [0, 1], p(A) = A + I = [[3, 0], [1, 1]].
    let a = DMatrix::from_row_slice(2, 2, &[2.0, 0.0, 1.0, 0.0]);
    let b = DVector::from_column_slice(&[1.0, 0.0]);
    let s = ackermann(&a, &b, &real(&[-1.0])).unwrap();
    assert!(max_abs_diff(s.c.as_slice(), &[1.0, 1.0]) < 1e-14, "{}", s.c);
    assert!((s.achieved[0] - Complex::new(-1.0, 0.0)).norm() < 1e-12);
}

#[test]
fn paper_gains_follow_the_rules() {
    // D = 1, R = 2, zero -1: lambda = 2, CAB = 3, delta = 1.5 (|3 + 2| 1 + 2) = 10.5;
    // Ts = 1 ms: a = 500, beta = 400, rho = 1.2, epsilon = 1.2 / 100.
    let a = DMatrix::from_row_slice(2, 2, &[2.0, 0.0, 1.0, 0.0]);
    let b = DVector::from_column_slice(&[1.0, 0.0]);
    let spec = Spec {
        zeros: Some(real(&[-1.0])),
        disturbance: Some(DisturbanceBounds {
            bound: 1.0,
            rate_bound: 2.0,
            matching: 1.0,
        }),
        ..Spec::new(1e-3)
    };
    let s = synthesise(&a, &b, &spec).unwrap();
    let t = &s.tuning;
    let got = [
        t.lambda.value,
        t.gamma.value,
        t.delta.value,
        t.beta.value,
        t.rho.value,
        t.epsilon.value,
    ];
    assert!(
        max_abs_diff(&got, &[2.0, 2.0, 10.5, 400.0, 1.2, 0.012]) < 1e-12,
        "{got:?}"
    );
    assert!((t.bandwidth * 1e-3 - 0.5).abs() < 1e-12);
}

#[test]
fn shipped_heading_surface_is_reproduced() {
    // fmu/FSMC_Heading.toml: C = [0, -1, -0.4], zeros -0.4 and the sway zero a11 - a21 b1/b2;
    // Ackermann normalises to CB = 1, i.e. the shipped C divided by its CB.
    let a = DMatrix::from_row_slice(
        3,
        3,
        &[
            -0.781912423507731,
            -0.5887900184744687,
            0.0,
            -4.502892074114036,
            -0.49656239323598134,
            0.0,
            0.0,
            1.0,
            0.0,
        ],
    );
    let b = DVector::from_column_slice(&[0.28205636315841054, -1.595814071921281, 0.0]);
    let sway = a[(0, 0)] - a[(1, 0)] * b[0] / b[1];
    let s = ackermann(&a, &b, &real(&[-0.4, sway])).unwrap();
    let shipped = RowDVector::from_row_slice(&[0.0, -1.0, -0.4]);
    let cb = shipped.dot(&b.transpose());
    let expected: Vec<f64> = shipped.iter().map(|v| v / cb).collect();
    assert!(
        max_abs_diff(s.c.as_slice(), &expected) < 1e-12,
        "{} vs {expected:?}",
        s.c
    );
}

/// A reproducible pseudo-random number in [-1, 1).
fn uniform(state: &mut u64) -> f64 {
    *state = state
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    ((*state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
}

#[test]
fn hessenberg_ackermann_agrees_with_the_direct_formula() {
    let mut seed = 7;
    for n in 2..=6 {
        for _ in 0..5 {
            let a = DMatrix::from_fn(n, n, |_, _| uniform(&mut seed));
            let b = DVector::from_fn(n, |_, _| uniform(&mut seed));
            let zeros: Vec<Complex<f64>> = (0..n - 1)
                .map(|k| Complex::new(-1.0 - 0.5 * k as f64, 0.0))
                .collect();
            let s = ackermann(&a, &b, &zeros).unwrap();
            // Direct: C = e_n' K^-1 p(A).
            let mut k = DMatrix::zeros(n, n);
            let mut column = b.clone();
            for j in 0..n {
                k.set_column(j, &column);
                column = &a * column;
            }
            let mut p = DMatrix::identity(n, n);
            for z in &zeros {
                p = &p * (&a - DMatrix::identity(n, n) * z.re);
            }
            let last =
                k.transpose().lu().solve(&DVector::from_fn(
                    n,
                    |i, _| {
                        if i == n - 1 { 1.0 } else { 0.0 }
                    },
                ));
            let direct = last.unwrap().transpose() * p;
            let scale = direct.norm();
            let diff = (&s.c - &direct).norm() / scale;
            assert!(diff < 1e-9, "n = {n}: relative difference {diff:e}");
        }
    }
}

#[test]
fn logarithm_of_a_double_integrator_step() {
    // e^{A Ts} for A = [[0, 1], [0, 0]] with the input column: [[1, Ts, Ts^2/2], [0, 1, Ts], [0, 0, 1]]
    // (a Jordan block at 1: the augmented matrix of an integrator chain).
    for ts in [1e-3, 0.05, 0.5] {
        let m =
            DMatrix::from_row_slice(3, 3, &[1.0, ts, ts * ts / 2.0, 0.0, 1.0, ts, 0.0, 0.0, 1.0]);
        let log = logm(&m).unwrap() / ts;
        let expected = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0];
        assert!(
            max_abs_diff(log.as_slice(), &expected) < 1e-13,
            "Ts = {ts}: {log}"
        );
    }
}

#[test]
fn logarithm_of_a_rotation() {
    // e^{[[0, w], [-w, 0]] t} = [[cos wt, sin wt], [-sin wt, cos wt]].
    let wt: f64 = 0.7;
    let m = DMatrix::from_row_slice(2, 2, &[wt.cos(), wt.sin(), -wt.sin(), wt.cos()]);
    let log = logm(&m).unwrap();
    assert!(
        max_abs_diff(log.as_slice(), &[0.0, -wt, wt, 0.0]) < 1e-14,
        "{log}"
    );
}

#[test]
fn logarithm_refuses_a_negative_eigenvalue() {
    let m = DMatrix::from_row_slice(2, 2, &[-0.5, 0.0, 0.0, 0.9]);
    let e = logm(&m).unwrap_err().to_string();
    assert!(e.contains("negative real axis"), "{e}");
}

/// Exact zero-order-hold discretisation of `A = [[0, 1], [-2, -3]]` (eigenvalues -1, -2),
/// `B = [0, 1]` by Sylvester's formula: `e^{AT} = c0 I + c1 A` with
/// `c1 = (e^{-T} - e^{-2T})`, `c0 = 2 e^{-T} - e^{-2T}`, and `Γ = A^-1 (Φ - I) B`.
fn analytic_plant(t: f64) -> (DMatrix<f64>, DVector<f64>) {
    let (e1, e2) = ((-t).exp(), (-2.0 * t).exp());
    let c1 = e1 - e2;
    let c0 = 2.0 * e1 - e2;
    let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -2.0, -3.0]);
    let phi = DMatrix::identity(2, 2) * c0 + &a * c1;
    // A^-1 = [[-1.5, -0.5], [1, 0]]; (Φ - I) B is the second column of Φ - I.
    let a_inv = DMatrix::from_row_slice(2, 2, &[-1.5, -0.5, 1.0, 0.0]);
    let gamma = a_inv * (&phi - DMatrix::identity(2, 2)).column(1);
    (phi, gamma)
}

fn records(amplitude: f64, hidden: bool) -> Records {
    let step = 0.01;
    let (phi, gamma) = analytic_plant(step);
    let mut experiments = Vec::new();
    for e in 0..6 {
        let mut signs = Excitation::new(11 + e);
        let mut x = DVector::from_column_slice(&[0.0, 0.0]);
        let mut xs = vec![x.clone()];
        let mut us = Vec::new();
        for _ in 0..200 {
            let u = amplitude * signs.sign();
            x = &phi * &x + &gamma * u;
            xs.push(x.clone());
            us.push(u);
        }
        let xs = if hidden {
            xs.iter()
                .map(|x| DVector::from_column_slice(&[x[0]]))
                .collect()
        } else {
            xs
        };
        experiments.push(Experiment {
            x: xs,
            u: us,
            d: Vec::new(),
        });
    }
    let states = if hidden {
        vec!["x[1]".to_string()]
    } else {
        vec!["x[1]".into(), "x[2]".into()]
    };
    let n = states.len();
    Records {
        channels: Channels {
            states,
            input: "u".into(),
            disturbance: None,
        },
        operating_point: OperatingPoint {
            x: DVector::zeros(n),
            u: 0.0,
            d: None,
        },
        step,
        amplitude,
        experiments,
    }
}

#[test]
fn identification_recovers_an_analytic_plant() {
    let mut search = AmplitudeSearch::new(1.0).unwrap();
    let identified = loop {
        let amplitude = search.next_amplitude().unwrap();
        let fit = identify::fit(&records(amplitude, false)).unwrap();
        if let Some(identified) = search.push(fit).unwrap() {
            break identified;
        }
    };
    let m = &identified.fit.model;
    assert!(
        max_abs_diff(m.a.as_slice(), &[0.0, -2.0, 1.0, -3.0]) < 1e-9,
        "A = {}",
        m.a
    );
    assert!(
        max_abs_diff(m.b.as_slice(), &[0.0, 1.0]) < 1e-9,
        "B = {}",
        m.b
    );
    assert!(identified.fit.residual < 1e-9);
}

#[test]
fn identification_refuses_hidden_states() {
    let mut search = AmplitudeSearch::new(1.0).unwrap();
    let error = loop {
        let amplitude = search.next_amplitude().unwrap();
        let fit = identify::fit(&records(amplitude, true)).unwrap();
        match search.push(fit) {
            Ok(None) => continue,
            Ok(Some(_)) => panic!("a fit with a hidden state was accepted"),
            Err(e) => break e,
        }
    };
    assert!(matches!(error, IdentifyError::Residual { .. }), "{error}");
    assert!(
        error.to_string().contains("do not predict the next state"),
        "{error}"
    );
}

#[test]
fn refusals_name_the_reason() {
    let a = DMatrix::from_row_slice(2, 2, &[2.0, 0.0, 1.0, 0.0]);
    let b = DVector::from_column_slice(&[1.0, 0.0]);
    let with_zeros = |z: Vec<Complex<f64>>| {
        synthesise(
            &a,
            &b,
            &Spec {
                zeros: Some(z),
                ..Spec::new(1e-3)
            },
        )
        .unwrap_err()
        .to_string()
    };
    assert!(with_zeros(real(&[0.5])).contains("not in the open left half plane"));
    assert!(with_zeros(real(&[-1.0, -2.0])).contains("needs n - 1 = 1"));
    let uncontrollable = synthesise(
        &DMatrix::from_row_slice(2, 2, &[-1.0, 0.0, 0.0, -0.5]),
        &DVector::from_column_slice(&[1.0, 0.0]),
        &Spec::new(1e-3),
    )
    .unwrap_err();
    assert!(
        matches!(
            uncontrollable,
            SynthesisError::Surface(SurfaceError::NotControllable { rank: 1, n: 2, .. })
        ),
        "{uncontrollable}"
    );
    // R/D = 100 rad/s needs a >= 1000 rad/s: Ts = 10 ms gives Ts a_min = 10 > 0.5.
    let slow = synthesise(
        &a,
        &b,
        &Spec {
            zeros: Some(real(&[-1.0])),
            disturbance: Some(DisturbanceBounds {
                bound: 1.0,
                rate_bound: 100.0,
                matching: 1.0,
            }),
            ..Spec::new(0.01)
        },
    )
    .unwrap_err()
    .to_string();
    assert!(
        slow.contains("too long for the estimator") && slow.contains("use Ts <= 0.0005 s"),
        "{slow}"
    );
}
