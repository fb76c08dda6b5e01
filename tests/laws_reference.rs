//! The baseline laws of the controller FMU against independent references written here from
//! docs/maths.md ("The baseline laws"), for the paper's plant `A = [[2,0],[1,0]]`,
//! `B = [1,0]ᵀ`, surface `s = Cx`, `C = [1,1]`, gains `k = 2`, `δc = 1.5`, `φ = 0.05`,
//! `L = 5` (the FMU's defaults), `x(0) = (1,1)`, 0 to 10 s:
//!
//! 1. the sampled-data closed loop (the law evaluated at each communication point, `u` held
//!    over the step, the plant integrated by RK4 at 1e-5 s, `w` by Euler per sample) written
//!    as one monolithic loop: the co-simulation of the two FMUs through the project's master
//!    must agree with it to 1e-9 in `x` and `u` at every point (measured: ≤ 4.2e-11, and
//!    ≤ 6e-12 with a 1e-4 internal step; the FMUs' plant integrates with RK4 on the shipped
//!    `internal_step`, 1 ms, that and rounding are the only differences, and
//!    tests/plant_accuracy.rs bounds the plant's part by 1e-9);
//! 2. the continuous-time closed loop (the law applied continuously, RK4 at 1e-5 s, `w` a
//!    state): the sampled run at h = 1 ms stays within 4e-3 of it in `x` (measured: ≤ 2.6e-3)
//!    and the distance shrinks at least 5-fold from h = 10 ms to 1 ms (measured: 10-fold, first
//!    order in h).

mod laws_support;

use fsmc::control::Law;
use fsmc::report::Disturbance;
use laws_support::{COS_2T, run};
use nalgebra::{Matrix2, RowVector2, Vector2};

const K: f64 = 2.0;
const DELTA_C: f64 = 1.5;
const PHI: f64 = 0.05;
const L: f64 = 5.0;

fn sgn(v: f64) -> f64 {
    if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    }
}

struct Plant {
    a: Matrix2<f64>,
    b: Vector2<f64>,
    c: RowVector2<f64>,
}

impl Plant {
    fn paper() -> Plant {
        Plant {
            a: Matrix2::new(2.0, 0.0, 1.0, 0.0),
            b: Vector2::new(1.0, 0.0),
            c: RowVector2::new(1.0, 1.0),
        }
    }

    /// The law's `u` for state `x` and super-twisting state `w`.
    fn law(&self, law: Law, x: &Vector2<f64>, w: f64) -> f64 {
        let s = (self.c * x)[0];
        let cax = (self.c * self.a * x)[0];
        let cb = (self.c * self.b)[0];
        match law {
            Law::Smc => -(cax + K * s + DELTA_C * sgn(s)) / cb,
            Law::BoundaryLayer => -(cax + K * s + DELTA_C * (s / PHI).clamp(-1.0, 1.0)) / cb,
            Law::SuperTwisting => {
                let k1 = 1.5 * L.sqrt();
                (-cax - K * s - k1 * s.abs().sqrt() * sgn(s) + w) / cb
            }
            Law::Fsmc | Law::ImplicitFsmc | Law::ImplicitSuperTwisting => {
                unreachable!(
                    "these laws have their own references (maths_reference.rs, implicit_targets.rs)"
                )
            }
        }
    }

    fn rate(&self, x: &Vector2<f64>, u: f64, d: f64) -> Vector2<f64> {
        self.a * x + self.b * (u + d)
    }
}

fn disturbance(d: &Disturbance, t: f64) -> f64 {
    d.amplitude * (d.frequency * t + d.phase).sin()
}

/// Reference 1: the sampled-data loop, `(x(t_k), u_k)` for k = 0..=N.
fn sampled_reference(law: Law, d: &Disturbance, h: f64) -> Vec<(Vector2<f64>, f64)> {
    let p = Plant::paper();
    let dt = 1e-5;
    let per = (h / dt).round() as usize;
    let n = (10.0 / h).round() as usize;
    let (mut x, mut w) = (Vector2::new(1.0, 1.0), 0.0);
    let mut out = Vec::with_capacity(n + 1);
    for k in 0..=n {
        let u = p.law(law, &x, w);
        out.push((x, u));
        for j in 0..per {
            let t = k as f64 * h + j as f64 * dt;
            let f = |t: f64, x: &Vector2<f64>| p.rate(x, u, disturbance(d, t));
            let k1 = f(t, &x);
            let k2 = f(t + dt / 2.0, &(x + k1 * (dt / 2.0)));
            let k3 = f(t + dt / 2.0, &(x + k2 * (dt / 2.0)));
            let k4 = f(t + dt, &(x + k3 * dt));
            x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (dt / 6.0);
        }
        if law == Law::SuperTwisting {
            w -= h * 1.1 * L * sgn((p.c * out[k].0)[0]);
        }
    }
    out
}

/// Reference 2: the continuous-time loop, `x` at multiples of `sample`.
fn continuous_reference(law: Law, d: &Disturbance, sample: f64) -> Vec<Vector2<f64>> {
    let p = Plant::paper();
    let dt = 1e-5;
    let per = (sample / dt).round() as usize;
    let n = (10.0 / sample).round() as usize;
    // State (x, w).
    let f = |t: f64, x: &Vector2<f64>, w: f64| -> (Vector2<f64>, f64) {
        let u = p.law(law, x, w);
        let w_rate = if law == Law::SuperTwisting {
            -1.1 * L * sgn((p.c * x)[0])
        } else {
            0.0
        };
        (p.rate(x, u, disturbance(d, t)), w_rate)
    };
    let (mut x, mut w) = (Vector2::new(1.0, 1.0), 0.0);
    let mut out = vec![x];
    for k in 0..n {
        for j in 0..per {
            let t = k as f64 * sample + j as f64 * dt;
            let (a1, b1) = f(t, &x, w);
            let (a2, b2) = f(t + dt / 2.0, &(x + a1 * (dt / 2.0)), w + b1 * dt / 2.0);
            let (a3, b3) = f(t + dt / 2.0, &(x + a2 * (dt / 2.0)), w + b2 * dt / 2.0);
            let (a4, b4) = f(t + dt, &(x + a3 * dt), w + b3 * dt);
            x += (a1 + a2 * 2.0 + a3 * 2.0 + a4) * (dt / 6.0);
            w += (b1 + b2 * 2.0 + b3 * 2.0 + b4) * (dt / 6.0);
        }
        out.push(x);
    }
    out
}

const BASELINES: [Law; 3] = [Law::Smc, Law::BoundaryLayer, Law::SuperTwisting];
const ZERO: Disturbance = fsmc::report::DISTURBANCES[0];

#[test]
fn fmus_match_the_sampled_data_reference() {
    for law in BASELINES {
        for d in [ZERO, COS_2T] {
            let h = 1e-3;
            let run = run(law, d, h, None);
            let reference = sampled_reference(law, &d, h);
            assert_eq!(run.time.len(), reference.len());
            let mut worst: f64 = 0.0;
            for (k, (x, u)) in reference.iter().enumerate() {
                let e = (run.states[0][k] - x[0])
                    .abs()
                    .max((run.states[1][k] - x[1]).abs())
                    .max((run.u[k] - u).abs());
                worst = worst.max(e);
                assert!(
                    e <= 1e-9,
                    "law {law}, {}: |FMU - sampled reference| = {e:.3e} at t = {} (x = {:?}, u = {u}; FMU x = ({}, {}), u = {})",
                    d.label,
                    run.time[k],
                    x,
                    run.states[0][k],
                    run.states[1][k],
                    run.u[k]
                );
            }
            // The FMU's sliding variable is s = Cx and its d_hat is 0 for these laws.
            for k in 0..run.time.len() {
                assert!((run.sigma[k] - (run.states[0][k] + run.states[1][k])).abs() < 1e-12);
                assert_eq!(run.d_hat[k], 0.0);
            }
            println!(
                "law {law}, {}: max |FMU - sampled reference| = {worst:.3e}",
                d.label
            );
        }
    }
}

/// The O(h) band of each law around the continuous-time loop at h = 1 ms (max over 0..10 s of
/// max(|Δx1|, |Δx2|)), stated with margin over what the implementation gives.
fn band(law: Law) -> f64 {
    match law {
        Law::Smc => 4e-3,
        Law::BoundaryLayer => 4e-3,
        Law::SuperTwisting => 4e-3,
        Law::Fsmc | Law::ImplicitFsmc | Law::ImplicitSuperTwisting => unreachable!(),
    }
}

#[test]
fn sampled_runs_approach_the_continuous_loop() {
    for law in BASELINES {
        for d in [ZERO, COS_2T] {
            let reference = continuous_reference(law, &d, 1e-3);
            let mut errors = Vec::new();
            for h in [1e-2, 1e-3] {
                let run = run(law, d, h, None);
                let stride = (h / 1e-3).round() as usize;
                let e = (0..run.time.len())
                    .map(|k| {
                        let x = &reference[k * stride];
                        (run.states[0][k] - x[0])
                            .abs()
                            .max((run.states[1][k] - x[1]).abs())
                    })
                    .fold(0.0, f64::max);
                errors.push(e);
            }
            println!(
                "law {law}, {}: max |x - continuous| = {:.3e} (h = 10 ms), {:.3e} (h = 1 ms)",
                d.label, errors[0], errors[1]
            );
            assert!(
                errors[1] <= band(law),
                "law {law}, {}: {:.3e} > {:.1e}",
                d.label,
                errors[1],
                band(law)
            );
            assert!(
                errors[1] < 0.2 * errors[0],
                "law {law}, {}: no convergence in h: {errors:?}",
                d.label
            );
        }
    }
}
