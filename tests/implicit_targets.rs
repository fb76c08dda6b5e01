//! The implicit laws against the targets of docs/implicit.md, each checked on a monolithic
//! sampled-data loop written here: the paper plant `ẋ = Ax + κB(u + d)`, `A = [[2,0],[1,0]]`,
//! `B = [1,0]ᵀ`, integrated by RK4 at 1e-5 s with `u` held over each sample, `x(0) = (1, 1)`.
//!
//! At every sample the loop evaluates an independent reference of the law (written here from
//! docs/maths.md, with the plant's exact zero-order-hold one-step model in closed form) and the
//! library's law on the same measurement, applies the library's `u`, and requires the two to
//! agree to 1e-9 (relative to `1 + |u|`): the targets are then the library law's numbers and the
//! reference's (their difference is rounding, measured ≤ 1e-12).
//!
//! Tolerances are the targets themselves; the numbers the method gives (same loop, exact plant
//! instead of RK4: they agree to < 1e-10) are in the comments and in docs/implicit.md.
//!
//! The tables of docs/implicit.md are printed by the ignored tests:
//! `cargo test --release --test implicit_targets -- --ignored --nocapture`.

mod laws_support;

use fsmc::control::design::{paper_a, paper_b};
use fsmc::control::implicit::{ImplicitFsmc, PredictorGains, Variant};
use fsmc::control::{BaselineGains, Controller, Design, Gains, Law};
use nalgebra::RowDVector;

const LAMBDA: f64 = 15.0;
const GAMMA: f64 = 20.0;
const OBSERVER: f64 = 80.0;
const RATE_MAX: f64 = 10.0;
const RK4_STEP: f64 = 1e-5;

/// `d = amplitude · sin(frequency · t + phase)`.
#[derive(Clone, Copy)]
struct Dist(f64, f64, f64);
const D0: Dist = Dist(0.0, 0.0, 0.0);
const COS_2T: Dist = Dist(1.0, 2.0, std::f64::consts::FRAC_PI_2);
const SIN_628T: Dist = Dist(0.9, 628.0, 0.0);

fn sgn(v: f64) -> f64 {
    if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    }
}

fn implicit_design(lambda: f64, gamma: f64) -> Design {
    Design::new(
        paper_a(),
        paper_b(),
        RowDVector::from_row_slice(&[1.0, 1.0]),
        Gains {
            lambda,
            gamma,
            ..Gains::PAPER
        },
        0.0,
    )
    .unwrap()
}

/// The reference implicit FSMC for the paper plant (`C = [1, 1]`, `CB = 1`, `CA = [3, 0]`),
/// written from docs/maths.md.
struct ReferenceImplicit {
    lambda: f64,
    gamma: f64,
    delta: f64,
    beta: f64,
    rho: f64,
    epsilon: f64,
    u: f64,
    z_hat: f64,
    started: bool,
    obs: [f64; 3],
    d_p: f64,
}

impl ReferenceImplicit {
    fn new(lambda: f64, gamma: f64) -> Self {
        let g = Gains::PAPER;
        ReferenceImplicit {
            lambda,
            gamma,
            delta: g.delta,
            beta: g.beta,
            rho: g.rho,
            epsilon: g.epsilon,
            u: 0.0,
            z_hat: 0.0,
            started: false,
            obs: [0.0; 3],
            d_p: 0.0,
        }
    }

    /// `u_k` for measurement `x_k`, then the state moves on by `t`.
    fn step(&mut self, x: [f64; 2], t: f64) -> f64 {
        let z = x[0] + x[1];
        if !self.started {
            self.z_hat = z;
        }
        let e = z - self.z_hat;
        let v = self.rho * e / (e.abs() + self.epsilon);
        let d_hat = self.beta * e + v;
        if !self.started {
            self.obs = [d_hat, 0.0, 0.0];
            self.d_p = d_hat;
        } else {
            let th = (-OBSERVER * t).exp();
            let (l1, l2, l3) = (
                1.0 - th.powi(3),
                1.5 * (1.0 - th).powi(2) * (1.0 + th) / t,
                (1.0 - th).powi(3) / (t * t),
            );
            let [p, r, c] = self.obs;
            let pm = p + t * r + 0.5 * t * t * c;
            let nu = d_hat - pm;
            self.obs = [pm + l1 * nu, r + t * c + l2 * nu, c + l3 * nu];
            let [p, r, c] = self.obs;
            let a = self.beta + self.rho / self.epsilon;
            let (ti, th) = (1.0 / a - t, 2.0 * t);
            let target = p + (ti + th) * r + (ti * th - 0.5 * ti * t + 0.5 * th * th) * c;
            self.d_p += (target - self.d_p).clamp(-RATE_MAX * t, RATE_MAX * t);
        }
        let s = [3.0 + self.lambda, self.lambda];
        let w = self.u + self.d_p;
        let sigma = s[0] * x[0] + s[1] * x[1] + w;
        // Exact one-step model of the paper plant: x1 ← e^{2t} x1 + (e^{2t} − 1) w/2,
        // x2 ← x2 + (e^{2t} − 1) x1/2 + (e^{2t} − 1 − 2t) w/4, the last factor by its series
        // (it is 2t² + ..., formed from numbers near 1 it would lose 10 digits).
        let g1 = (2.0 * t).exp_m1();
        let mut g2 = 0.0;
        let mut term = 2.0 * t;
        for k in 2..25 {
            term *= 2.0 * t / k as f64;
            g2 += term;
        }
        let next = [
            x[0] + g1 * x[0] + 0.5 * g1 * w,
            x[1] + 0.5 * g1 * x[0] + 0.25 * g2 * w,
        ];
        let a_k = s[0] * next[0] + s[1] * next[1] + w;
        let band = t * self.delta;
        let target = if sigma.abs() <= band {
            0.0
        } else {
            (sigma - band * sgn(sigma)) / (1.0 + t * self.gamma)
        };
        let omega = (target - a_k) / t;
        let u = self.u;
        self.u += t * omega;
        self.z_hat += t * (3.0 * x[0] + self.beta * e + u + v);
        self.started = true;
        u
    }
}

/// The reference implicit super-twisting law (`k = 2`, `L = 5`).
struct ReferenceSta {
    w: f64,
}

impl ReferenceSta {
    fn step(&mut self, x: [f64; 2], t: f64) -> f64 {
        let (k, l) = (2.0, 5.0);
        let (k1, k2) = (1.5 * f64::sqrt(l), 1.1 * l);
        let s = x[0] + x[1];
        let q = s + t * self.w;
        let c2 = t * t * k2;
        let (s_plus, nu) = if q.abs() <= c2 {
            (0.0, q / c2)
        } else {
            // (1 + tk) ρ² + t k1 ρ = |q| − c2, ρ = √|s⁺|.
            let (a, b, rest) = (1.0 + t * k, t * k1, q.abs() - c2);
            let rho = (-b + (b * b + 4.0 * a * rest).sqrt()) / (2.0 * a);
            (sgn(q) * rho * rho, sgn(q))
        };
        self.w -= t * k2 * nu;
        -3.0 * x[0] + (s_plus - s) / t
    }
}

enum Reference {
    Implicit(ReferenceImplicit),
    Sta(ReferenceSta),
    None,
}

/// One run: the sampled states, `u`, and times.
struct Run {
    t: Vec<f64>,
    x: Vec<[f64; 2]>,
    u: Vec<f64>,
}

#[derive(Clone, Copy)]
struct Setup {
    dist: Dist,
    h: f64,
    stop: f64,
    x0: [f64; 2],
    /// Plant `B` = κ·[1, 0]: the design keeps κ = 1.
    kappa: f64,
    /// Standard deviation of the noise on each measured state.
    noise: f64,
    seed: u64,
}

const NOMINAL: Setup = Setup {
    dist: COS_2T,
    h: 1e-3,
    stop: 10.0,
    x0: [1.0, 1.0],
    kappa: 1.0,
    noise: 0.0,
    seed: 1,
};

/// Gaussian numbers (Box–Muller on a 64-bit LCG): the test needs no crate for them.
struct Noise(u64);
impl Noise {
    fn uniform(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        (-2.0 * self.uniform().ln()).sqrt() * (std::f64::consts::TAU * self.uniform()).cos()
    }
}

/// RK4 over one sample with `u` held.
fn advance(x: &mut [f64; 2], u: f64, t: f64, setup: &Setup) {
    let substeps = (setup.h / RK4_STEP).round() as usize;
    let dt = setup.h / substeps as f64;
    let Dist(amplitude, frequency, phase) = setup.dist;
    let kappa = setup.kappa;
    let f = |x: [f64; 2], s: f64| {
        [
            2.0 * x[0] + kappa * (u + amplitude * (frequency * s + phase).sin()),
            x[0],
        ]
    };
    for j in 0..substeps {
        let s = t + j as f64 * dt;
        let k1 = f(*x, s);
        let k2 = f(
            [x[0] + 0.5 * dt * k1[0], x[1] + 0.5 * dt * k1[1]],
            s + 0.5 * dt,
        );
        let k3 = f(
            [x[0] + 0.5 * dt * k2[0], x[1] + 0.5 * dt * k2[1]],
            s + 0.5 * dt,
        );
        let k4 = f([x[0] + dt * k3[0], x[1] + dt * k3[1]], s + dt);
        for i in 0..2 {
            x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
}

/// The library's law in its loop and, beside it, the reference in a loop of its own (same
/// plant, same noise): at every sample both `x` and `u` agree to 1e-9.
fn run(controller: &mut Controller, reference: &mut Reference, setup: Setup) -> Run {
    let mut rng = Noise(setup.seed);
    let samples = (setup.stop / setup.h).round() as usize;
    let (mut x, mut x_ref_loop) = (setup.x0, setup.x0);
    let mut out = Run {
        t: Vec::with_capacity(samples + 1),
        x: Vec::with_capacity(samples + 1),
        u: Vec::with_capacity(samples + 1),
    };
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * (1.0 + a.abs());
    for k in 0..=samples {
        let t = k as f64 * setup.h;
        let n = if setup.noise > 0.0 {
            [setup.noise * rng.normal(), setup.noise * rng.normal()]
        } else {
            [0.0; 2]
        };
        let u = controller
            .step(&[x[0] + n[0], x[1] + n[1]], &[0.0, 0.0], setup.h)
            .u;
        let measured_ref = [x_ref_loop[0] + n[0], x_ref_loop[1] + n[1]];
        let expected = match reference {
            Reference::Implicit(r) => Some(r.step(measured_ref, setup.h)),
            Reference::Sta(r) => Some(r.step(measured_ref, setup.h)),
            Reference::None => None,
        };
        if let Some(expected) = expected {
            assert!(
                close(u, expected) && close(x[0], x_ref_loop[0]) && close(x[1], x_ref_loop[1]),
                "{}: library u = {u}, x = {x:?}; reference u = {expected}, x = {x_ref_loop:?} at t = {t}",
                controller.law()
            );
            advance(&mut x_ref_loop, expected, t, &setup);
        }
        out.t.push(t);
        out.x.push(x);
        out.u.push(u);
        advance(&mut x, u, t, &setup);
    }
    out
}

impl Run {
    fn norm(&self, k: usize) -> f64 {
        self.x[k][0].hypot(self.x[k][1])
    }
    /// `Σ|u_{k+1} − u_k|` over 5 ≤ t ≤ 10 s, per second.
    fn tv(&self) -> f64 {
        let idx: Vec<usize> = (0..self.t.len())
            .filter(|&k| (5.0..=10.0 + 1e-9).contains(&self.t[k]))
            .collect();
        let sum: f64 = idx
            .windows(2)
            .map(|w| (self.u[w[1]] - self.u[w[0]]).abs())
            .sum();
        sum / (self.t[*idx.last().unwrap()] - self.t[idx[0]])
    }
    /// max |x| over a ≤ t ≤ b.
    fn max_norm(&self, a: f64, b: f64) -> f64 {
        (0..self.t.len())
            .filter(|&k| self.t[k] >= a - 1e-9 && self.t[k] <= b + 1e-9)
            .map(|k| self.norm(k))
            .fold(0.0, f64::max)
    }
    /// The time from which |x| < thr on the first 10 s (the sample after the last one at or
    /// above it); `None` if the last sample of the window is at or above it.
    fn below_from(&self, thr: f64) -> Option<f64> {
        let last = (0..self.t.len())
            .rfind(|&k| self.t[k] <= 10.0 + 1e-9)
            .unwrap();
        match (0..=last).rfind(|&k| self.norm(k) >= thr) {
            None => Some(self.t[0]),
            Some(k) if k == last => None,
            Some(k) => Some(self.t[k + 1]),
        }
    }
    fn peak_u(&self) -> f64 {
        (0..self.t.len())
            .filter(|&k| self.t[k] <= 10.0 + 1e-9)
            .map(|k| self.u[k].abs())
            .fold(0.0, f64::max)
    }
}

fn implicit_fsmc() -> (Controller, Reference) {
    (
        Controller::new(
            &implicit_design(LAMBDA, GAMMA),
            Law::ImplicitFsmc,
            BaselineGains::DEFAULT,
        ),
        Reference::Implicit(ReferenceImplicit::new(LAMBDA, GAMMA)),
    )
}

fn run_implicit(setup: Setup) -> Run {
    let (mut c, mut r) = implicit_fsmc();
    run(&mut c, &mut r, setup)
}

/// d = cos 2t, h = 1 ms, 20 s: TV(u)/s ≤ 1.5 (method: 1.289), max|x| on 9–10 s ≤ 2.35e-4
/// (2.21e-4), on 19–20 s ≤ 1e-5 (5.3e-6), |x| < 0.01 from ≤ 5.25 s (5.189 s).
#[test]
fn cos_2t_targets() {
    let r = run_implicit(Setup {
        stop: 20.0,
        ..NOMINAL
    });
    let (tv, r10, r20, from) = (
        r.tv(),
        r.max_norm(9.0, 10.0),
        r.max_norm(19.0, 20.0),
        r.below_from(0.01).unwrap(),
    );
    println!("TV {tv}, 9-10 s {r10:e}, 19-20 s {r20:e}, |x| < 0.01 from {from} s");
    assert!(tv <= 1.5, "TV(u)/s = {tv}");
    assert!(r10 <= 2.35e-4, "max |x| on 9-10 s = {r10:e}");
    assert!(r20 <= 1e-5, "max |x| on 19-20 s = {r20:e}");
    assert!(from <= 5.25, "|x| < 0.01 from {from} s");
}

/// d = 0: TV(u)/s ≤ 0.05 (method: 0.005); d = 0.9 sin 628t: TV(u)/s ≤ 20 (10.3); h = 10 ms,
/// d = cos 2t: max|x| on 9–10 s ≤ 5e-4 (2.7e-4).
#[test]
fn other_disturbances_and_10_ms() {
    let calm = run_implicit(Setup {
        dist: D0,
        ..NOMINAL
    })
    .tv();
    assert!(calm <= 0.05, "d = 0: TV(u)/s = {calm}");
    let fast = run_implicit(Setup {
        dist: SIN_628T,
        ..NOMINAL
    })
    .tv();
    assert!(fast <= 20.0, "d = 0.9 sin 628t: TV(u)/s = {fast}");
    let slow = run_implicit(Setup { h: 1e-2, ..NOMINAL }).max_norm(9.0, 10.0);
    assert!(slow <= 5e-4, "h = 10 ms: max |x| on 9-10 s = {slow:e}");
}

/// All 80 starts of the 9×9 grid on [−2, 2]² (without the origin) reach |x| < 0.01 within
/// 10 s and stay there (d = cos 2t, h = 1 ms).
#[test]
fn all_80_grid_starts_converge() {
    let mut converged = 0;
    for i in 0..9 {
        for j in 0..9 {
            if i == 4 && j == 4 {
                continue;
            }
            let x0 = [-2.0 + 0.5 * i as f64, -2.0 + 0.5 * j as f64];
            let r = run_implicit(Setup { x0, ..NOMINAL });
            match r.below_from(0.01) {
                Some(_) => converged += 1,
                None => println!("start {x0:?} does not converge"),
            }
        }
    }
    assert_eq!(converged, 80);
}

/// The implicit super-twisting law against its reference: chattering-free (TV(u)/s ≤ 1.5 at
/// d = cos 2t, method 1.292; ≤ 0.05 at d = 0), and, as derived in docs/maths.md, only
/// first-order accurate: its 9–10 s residual is within [1e-4, 3e-3] (method: 7.8e-4), worse
/// than the explicit super-twisting law's (measured in the same loop).
#[test]
fn implicit_super_twisting_is_chattering_free_and_first_order() {
    let design = Design::paper_example();
    let mut c = Controller::new(&design, Law::ImplicitSuperTwisting, BaselineGains::DEFAULT);
    let r = run(
        &mut c,
        &mut Reference::Sta(ReferenceSta { w: 0.0 }),
        NOMINAL,
    );
    let (tv, resid) = (r.tv(), r.max_norm(9.0, 10.0));
    assert!(tv <= 1.5, "TV(u)/s = {tv}");
    assert!((1e-4..=3e-3).contains(&resid), "residual {resid:e}");
    let mut c = Controller::new(&design, Law::ImplicitSuperTwisting, BaselineGains::DEFAULT);
    let calm = run(
        &mut c,
        &mut Reference::Sta(ReferenceSta { w: 0.0 }),
        Setup {
            dist: D0,
            ..NOMINAL
        },
    );
    assert!(calm.tv() <= 0.05, "d = 0: TV(u)/s = {}", calm.tv());
    let mut sta = Controller::new(&design, Law::SuperTwisting, BaselineGains::DEFAULT);
    let explicit = run(&mut sta, &mut Reference::None, NOMINAL).max_norm(9.0, 10.0);
    assert!(
        explicit < resid,
        "explicit STA {explicit:e}, implicit {resid:e}"
    );
}

/// The state of the law survives a save and restore mid-run (the FMU's snapshots use it).
#[test]
fn state_round_trip_mid_run() {
    let (mut c, _) = implicit_fsmc();
    let mut x = [1.0, 1.0];
    for _ in 0..300 {
        let u = c.step(&x, &[0.0; 2], 1e-3).u;
        x = [x[0] + 1e-3 * (2.0 * x[0] + u), x[1] + 1e-3 * x[0]];
    }
    let saved = c.state();
    let a = c.step(&x, &[0.0; 2], 1e-3);
    c.set_state(saved).unwrap();
    let b = c.step(&x, &[0.0; 2], 1e-3);
    assert_eq!(a, b);
    assert_eq!(c.state().len(), Controller::STATE_LEN);
}

/// The shipped FSMC.fmu and Plant.fmu through the project's master (as `report` runs them:
/// `law` set, and for `implicit_fsmc` `lambda = 15`, `gamma = 20`) against the monolithic loop:
/// x and u agree to 1e-8 at every communication point (the Plant FMU integrates by RK4 on its
/// 1 ms internal step, the loop at 1e-5 s; the FMU state, the sample clock and the law's
/// period handling are the FMU's own).
#[test]
fn fmus_through_the_master_agree_with_the_loop() {
    for law in [Law::ImplicitFsmc, Law::ImplicitSuperTwisting] {
        let fmu = laws_support::run(law, laws_support::COS_2T, 1e-3, None);
        let mut controller = match law {
            Law::ImplicitFsmc => implicit_fsmc().0,
            _ => Controller::new(&Design::paper_example(), law, BaselineGains::DEFAULT),
        };
        let mine = run(&mut controller, &mut Reference::None, NOMINAL);
        assert_eq!(fmu.time.len(), mine.t.len(), "{law}");
        let mut worst: f64 = 0.0;
        for k in 0..mine.t.len() {
            assert!((fmu.time[k] - mine.t[k]).abs() < 1e-12);
            for i in 0..2 {
                worst = worst.max((fmu.states[i][k] - mine.x[k][i]).abs());
            }
            worst = worst.max((fmu.u[k] - mine.u[k]).abs() / (1.0 + mine.u[k].abs()));
        }
        println!("{law}: FMUs against the loop: {worst:e}");
        assert!(
            worst <= 1e-8,
            "{law}: FMUs differ from the loop by {worst:e}"
        );
    }
}

// ----------------------------------------------------------------------------- tables

fn e(v: f64) -> String {
    format!("{v:.2e}")
}

/// Benchmark table of docs/implicit.md (every law, same loop): the targets and the costs.
#[test]
#[ignore = "prints the benchmark table of docs/implicit.md (about a minute)"]
fn benchmark_table() {
    fn paper(law: Law) -> Controller {
        Controller::new(&Design::paper_example(), law, BaselineGains::DEFAULT)
    }
    type Make = fn() -> Controller;
    let laws: [(&str, Make); 4] = [
        ("fsmc (paper)", || paper(Law::Fsmc)),
        ("super_twisting", || paper(Law::SuperTwisting)),
        ("implicit_super_twisting", || {
            paper(Law::ImplicitSuperTwisting)
        }),
        ("implicit_fsmc (λ 15, γ 20)", || implicit_fsmc().0),
    ];
    println!(
        "| law | TV(u)/s | max\\|x\\| 9–10 s | 19–20 s | \\|x\\|<0.01 from [s] | grid (of 80) | TV d = 0 | TV 0.9 sin 628t | 10 ms: 9–10 s | peak \\|u\\| | noise: 9–10 s | noise: 19–20 s | noise: TV | CB×0.5: 19–20 s | TV | CB×2: 19–20 s | TV |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for (name, make) in &laws {
        let go = |setup: Setup| run(&mut make(), &mut Reference::None, setup);
        let r = go(Setup {
            stop: 20.0,
            ..NOMINAL
        });
        let mut grid = 0;
        for i in 0..9 {
            for j in 0..9 {
                if i == 4 && j == 4 {
                    continue;
                }
                let x0 = [-2.0 + 0.5 * i as f64, -2.0 + 0.5 * j as f64];
                grid += go(Setup { x0, ..NOMINAL }).below_from(0.01).is_some() as u32;
            }
        }
        let calm = go(Setup {
            dist: D0,
            ..NOMINAL
        })
        .tv();
        let fast = go(Setup {
            dist: SIN_628T,
            ..NOMINAL
        })
        .tv();
        let slow = go(Setup { h: 1e-2, ..NOMINAL }).max_norm(9.0, 10.0);
        // Noise: the mean over three seeds.
        let noisy: Vec<Run> = (1..=3)
            .map(|seed| {
                go(Setup {
                    stop: 20.0,
                    noise: 1e-4,
                    seed,
                    ..NOMINAL
                })
            })
            .collect();
        let mean = |f: &dyn Fn(&Run) -> f64| noisy.iter().map(f).sum::<f64>() / 3.0;
        let half = go(Setup {
            stop: 20.0,
            kappa: 0.5,
            ..NOMINAL
        });
        let double = go(Setup {
            stop: 20.0,
            kappa: 2.0,
            ..NOMINAL
        });
        println!(
            "| {name} | {:.3} | {} | {} | {} | {grid} | {:.4} | {:.2} | {} | {:.2} | {} | {} | {:.2} | {} | {:.2} | {} | {:.2} |",
            r.tv(),
            e(r.max_norm(9.0, 10.0)),
            e(r.max_norm(19.0, 20.0)),
            r.below_from(0.01)
                .map_or("never".into(), |t| format!("{t:.3}")),
            calm,
            fast,
            e(slow),
            r.peak_u(),
            e(mean(&|r| r.max_norm(9.0, 10.0))),
            e(mean(&|r| r.max_norm(19.0, 20.0))),
            mean(&|r| r.tv()),
            e(half.max_norm(19.0, 20.0)),
            half.tv(),
            e(double.max_norm(19.0, 20.0)),
            double.tv(),
        );
    }
}

/// Ablation table of docs/implicit.md: what each part of `implicit_fsmc` contributes.
#[test]
#[ignore = "prints the ablation table of docs/implicit.md"]
fn ablation_table() {
    let inf = f64::INFINITY;
    let full = Variant::FULL;
    let rows: [(&str, f64, f64, f64, Variant); 9] = [
        (
            "implicit step only (λ 2, γ 2, raw d̂)",
            2.0,
            2.0,
            RATE_MAX,
            Variant {
                predictor: false,
                ..full
            },
        ),
        (
            "+ fast surface and reaching (λ 15, γ 20), raw d̂",
            LAMBDA,
            GAMMA,
            RATE_MAX,
            Variant {
                predictor: false,
                ..full
            },
        ),
        (
            "implicit step + predictor (λ 2, γ 2)",
            2.0,
            2.0,
            RATE_MAX,
            full,
        ),
        ("fast + predictor, no rate bound", LAMBDA, GAMMA, inf, full),
        (
            "explicit sgn + fast + predictor + bound",
            LAMBDA,
            GAMMA,
            RATE_MAX,
            Variant {
                implicit_step: false,
                ..full
            },
        ),
        (
            "final, Euler one-step model",
            LAMBDA,
            GAMMA,
            RATE_MAX,
            Variant {
                exact_model: false,
                ..full
            },
        ),
        ("final but γ 2", LAMBDA, 2.0, RATE_MAX, full),
        ("λ 20, γ 15", 20.0, 15.0, RATE_MAX, full),
        (
            "**final** (λ 15, γ 20, ω_o 80, R 10)",
            LAMBDA,
            GAMMA,
            RATE_MAX,
            full,
        ),
    ];
    println!(
        "| variant | TV(u)/s | max\\|x\\| 9–10 s | 19–20 s | \\|x\\|<0.01 from [s] | TV 628 rad/s | 10 ms: 9–10 s | noise: 19–20 s | noise: TV | peak \\|u\\| |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for (name, lambda, gamma, rate_max, variant) in rows {
        let make = || {
            let predictor = PredictorGains {
                bandwidth: OBSERVER,
                rate_max,
            };
            Controller::Implicit(Box::new(ImplicitFsmc::with_variant(
                &implicit_design(lambda, gamma),
                predictor,
                variant,
            )))
        };
        let go = |setup: Setup| run(&mut make(), &mut Reference::None, setup);
        let r = go(Setup {
            stop: 20.0,
            ..NOMINAL
        });
        let noisy = go(Setup {
            stop: 20.0,
            noise: 1e-4,
            ..NOMINAL
        });
        println!(
            "| {name} | {:.3} | {} | {} | {} | {:.2} | {} | {} | {:.2} | {:.2} |",
            r.tv(),
            e(r.max_norm(9.0, 10.0)),
            e(r.max_norm(19.0, 20.0)),
            r.below_from(0.01)
                .map_or("never".into(), |t| format!("{t:.3}")),
            go(Setup {
                dist: SIN_628T,
                ..NOMINAL
            })
            .tv(),
            e(go(Setup { h: 1e-2, ..NOMINAL }).max_norm(9.0, 10.0)),
            e(noisy.max_norm(19.0, 20.0)),
            noisy.tv(),
            r.peak_u(),
        );
    }
}
