//! The heading autopilot with integral action, `fmu/FSMC_Heading_Integral.toml`, on the
//! nonlinear REMUS 100 steering plant (40°/s rudder servo, ±30° rudder) at 10 ms, 60 s.
//!
//! Each run is a monolithic sampled loop written here: the library's controller in one loop
//! and, in a loop of its own, a reference of the law written here from docs/maths.md (the
//! sampled FSMC on the augmented state `(v, r, e, q)`, `q` the clipped integral of the
//! heading error, frozen while `u` is at a limit); both loops agree to 1e-9 in `u` and the
//! heading at every sample.
//!
//! Targets: with a constant 5 N sway force from ψ = 0 the heading offset is below 0.01°
//! (method: 1.1e-3° on 20–60 s, 8.5e-4° on 40–60 s; the shipped autopilot without the integral
//! leaves 0.30°); the criteria of the shipped autopilot's tests hold (20° start: |e| < 0.5° from
//! 20 s; the disturbance set of tests/python/test_auv.py: residual < 1°); the rudder never
//! reaches its limit in the nominal cases.

use fsmc::control::remus::{Load, SteeringParameters, SteeringPlant};
use fsmc::control::{Controller, Sinusoid};
use fsmc::models::DesignFile;
use fsmc::models::fsmc::design::FsmcDesign;
use std::path::Path;

const DEG: f64 = std::f64::consts::PI / 180.0;
const H: f64 = 0.01;
const STOP: f64 = 60.0;

fn shipped(name: &str) -> FsmcDesign {
    let file =
        DesignFile::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("fmu").join(name)).unwrap();
    file.as_fsmc().expect("kind = fsmc").clone()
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

/// The reference: the sampled FSMC on `ξ_a = (v, r, ψ − ψ_ref, q)` with
/// `A_a = [[A, 0], [0 0 1 0]]`, `B_a = [B; 0]`, `C_a = [C, c_I]`.
struct Reference {
    a: [[f64; 4]; 4],
    b: [f64; 4],
    c: [f64; 4],
    lambda: f64,
    gamma: f64,
    delta: f64,
    beta: f64,
    rho: f64,
    epsilon: f64,
    limit: f64,
    u_lim: f64,
    u: f64,
    z_hat: Option<f64>,
    q: f64,
}

impl Reference {
    fn new(file: &FsmcDesign) -> Reference {
        let p = file.plant.clone();
        let c = file.controller.clone().unwrap();
        let mut a = [[0.0; 4]; 4];
        for (row, plant_row) in a.iter_mut().zip(&p.A) {
            row[..3].copy_from_slice(&plant_row[..3]);
        }
        a[3][2] = 1.0;
        Reference {
            a,
            b: [p.B[0], p.B[1], p.B[2], 0.0],
            c: [c.C[0], c.C[1], c.C[2], c.integral_gain.unwrap()],
            lambda: c.lambda,
            gamma: c.gamma,
            delta: c.delta,
            beta: c.beta,
            rho: c.rho,
            epsilon: c.epsilon,
            limit: c.integral_limit.unwrap(),
            u_lim: c.u_max.unwrap(),
            u: c.u0,
            z_hat: None,
            q: 0.0,
        }
    }

    fn row_times_a(&self, row: [f64; 4]) -> [f64; 4] {
        let mut out = [0.0; 4];
        for (j, o) in out.iter_mut().enumerate() {
            *o = (0..4).map(|i| row[i] * self.a[i][j]).sum();
        }
        out
    }

    fn step(&mut self, x: [f64; 3], psi_ref: f64) -> f64 {
        let dot = |r: [f64; 4], v: [f64; 4]| (0..4).map(|i| r[i] * v[i]).sum::<f64>();
        let err = x[2] - psi_ref;
        let xi = [x[0], x[1], err, self.q];
        let cb = dot(self.c, self.b);
        let ca = self.row_times_a(self.c);
        let mut surface = ca;
        for (s, c) in surface.iter_mut().zip(self.c) {
            *s += self.lambda * c;
        }
        let caa = self.row_times_a(ca);
        let surface_rate: [f64; 4] = std::array::from_fn(|i| caa[i] + self.lambda * ca[i]);
        let surface_rate_u = dot(ca, self.b) + self.lambda * cb;
        let z = dot(self.c, xi);
        let z_hat = *self.z_hat.get_or_insert(z);
        let e = z - z_hat;
        let v = sgn(cb) * self.rho * e / (e.abs() + self.epsilon);
        let d_hat = self.beta * e / cb + v;
        let sigma = dot(surface, xi) + cb * (self.u + d_hat);
        let omega = (-dot(surface_rate, xi)
            - surface_rate_u * self.u
            - self.gamma * sigma
            - self.delta * sgn(sigma))
            / cb;
        let u = self.u;
        self.u = (u + H * omega).clamp(-self.u_lim, self.u_lim);
        self.z_hat = Some(z_hat + H * (dot(ca, xi) + self.beta * e + cb * (u + v)));
        if u.abs() < self.u_lim {
            self.q += H * err.clamp(-self.limit, self.limit);
        }
        u
    }
}

fn plant(x0: [f64; 3], sway: Load, yaw: Load) -> SteeringPlant {
    SteeringPlant::new(SteeringParameters {
        x0,
        sway_force: sway,
        yaw_moment: yaw,
        ..SteeringParameters::DEFAULT
    })
    .unwrap()
}

struct Run {
    t: Vec<f64>,
    error: Vec<f64>,
    u: Vec<f64>,
    rudder: Vec<f64>,
}

impl Run {
    fn max_error(&self, from: f64) -> f64 {
        (0..self.t.len())
            .filter(|&k| self.t[k] >= from - 1e-9)
            .map(|k| self.error[k].abs())
            .fold(0.0, f64::max)
    }
}

/// The design file's controller in a loop on the plant, and (with `check`) the reference in
/// a loop of its own.
fn run(name: &str, x0: [f64; 3], sway: Load, yaw: Load, check: bool) -> Run {
    let file = shipped(name);
    let design = file.controller_design().unwrap();
    let mut controller = match file.controller_integral().unwrap() {
        Some(action) => Controller::fsmc_with_integral(&design, action).unwrap(),
        None => Controller::new(&design, fsmc::control::Law::Fsmc, Default::default()),
    };
    let (lo, hi) = file.controller_limits().unwrap();
    controller.set_u_limits(lo, hi).unwrap();
    let mut reference = check.then(|| Reference::new(&file));
    let (mut p, mut p_ref) = (plant(x0, sway, yaw), plant(x0, sway, yaw));
    let mut out = Run {
        t: Vec::new(),
        error: Vec::new(),
        u: Vec::new(),
        rudder: Vec::new(),
    };
    let samples = (STOP / H).round() as usize;
    for k in 0..=samples {
        let t = k as f64 * H;
        let x = p.state();
        let u = controller.step(&x, &[0.0; 3], H).u;
        if let Some(r) = &mut reference {
            let x_ref_loop = p_ref.state();
            let expected = r.step(x_ref_loop, 0.0);
            assert!(
                (u - expected).abs() <= 1e-9 && (x[2] - x_ref_loop[2]).abs() <= 1e-9,
                "{name}: u = {u}, reference {expected}; psi = {}, reference {} at t = {t}",
                x[2],
                x_ref_loop[2]
            );
            p_ref.advance(t, H, expected).unwrap();
        }
        out.t.push(t);
        out.error.push(x[2]);
        out.u.push(u);
        out.rudder.push(p.rudder());
        p.advance(t, H, u).unwrap();
    }
    out
}

fn constant(v: f64) -> Load {
    Load {
        constant: v,
        sinusoid: Sinusoid::ZERO,
    }
}

fn load(constant: f64, amplitude: f64, frequency: f64) -> Load {
    Load {
        constant,
        sinusoid: Sinusoid {
            amplitude,
            frequency,
            phase: 0.0,
        },
    }
}

#[test]
fn constant_sway_force_leaves_no_heading_offset() {
    let integral = run(
        "FSMC_Heading_Integral.toml",
        [0.0; 3],
        constant(5.0),
        Load::ZERO,
        true,
    );
    let late = integral.max_error(40.0) / DEG;
    let settled = integral.max_error(20.0) / DEG;
    println!("5 N sway: max |e| on 20-60 s {settled:.5} deg, on 40-60 s {late:.5} deg");
    assert!(late < 0.01, "max |e| on 40-60 s = {late} deg");
    assert!(settled < 0.01, "max |e| on 20-60 s = {settled} deg");
    let max_u = integral.u.iter().fold(0.0f64, |m, u| m.max(u.abs())) / DEG;
    assert!(
        max_u < 30.0 - 1e-6,
        "the rudder command reaches its limit: {max_u} deg"
    );
    // Without the integral the same force leaves the sampled offset.
    let shipped = run(
        "FSMC_Heading.toml",
        [0.0; 3],
        constant(5.0),
        Load::ZERO,
        false,
    );
    let offset = shipped.max_error(40.0) / DEG;
    assert!(offset > 0.2, "shipped autopilot offset {offset} deg");
}

#[test]
fn heading_criteria_of_the_shipped_autopilot_hold() {
    // 20° initial heading error, calm: |e| < 0.5° from 20 s; the rudder below its limit.
    let calm = run(
        "FSMC_Heading_Integral.toml",
        [0.0, 0.0, 20.0 * DEG],
        Load::ZERO,
        Load::ZERO,
        true,
    );
    let late = calm.max_error(20.0) / DEG;
    assert!(late < 0.5, "calm: max |e| from 20 s = {late} deg");
    let max_rudder = calm.rudder.iter().fold(0.0f64, |m, r| m.max(r.abs())) / DEG;
    assert!(max_rudder < 30.0 - 1e-6, "calm: rudder {max_rudder} deg");
    // The disturbance set of tests/python/test_auv.py: residual below 1°.
    let disturbed = run(
        "FSMC_Heading_Integral.toml",
        [0.0, 0.0, 20.0 * DEG],
        load(5.0, 2.0, 0.5),
        load(1.0, 0.5, 1.0),
        true,
    );
    let residual = disturbed.max_error(20.0) / DEG;
    println!(
        "calm: {late:.4} deg, rudder {max_rudder:.2} deg; disturbed residual {residual:.4} deg"
    );
    assert!(
        residual < 1.0,
        "disturbed: max |e| from 20 s = {residual} deg"
    );
}

/// Anti-windup: a rudder limited to 5° against a 5 N sway force (which needs about 5.3°) for
/// 30 s, then the force goes: with q frozen at the limit the heading recovers (< 0.5° from
/// 60 s; with q integrating at the limit it is 2.9° off then).
#[test]
fn integral_does_not_wind_up_at_the_rudder_limit() {
    let file = shipped("FSMC_Heading_Integral.toml");
    let design = file.controller_design().unwrap();
    let action = file.controller_integral().unwrap().unwrap();
    let mut controller = Controller::fsmc_with_integral(&design, action).unwrap();
    controller.set_u_limits(-5.0 * DEG, 5.0 * DEG).unwrap();
    let sway = Load {
        constant: 5.0,
        sinusoid: Sinusoid::ZERO,
    };
    let mut p = plant([0.0; 3], sway, Load::ZERO);
    let mut p_free = plant([0.0; 3], Load::ZERO, Load::ZERO);
    let mut worst_late: f64 = 0.0;
    for k in 0..8000 {
        let t = k as f64 * H;
        if k == 3000 {
            // The force goes: continue from the same state on a calm plant.
            p_free.restore(p.snapshot()).unwrap();
        }
        let x = if k < 3000 { p.state() } else { p_free.state() };
        let u = controller.step(&x, &[0.0; 3], H).u;
        if k < 3000 {
            p.advance(t, H, u).unwrap();
        } else {
            p_free.advance(t, H, u).unwrap();
        }
        if t >= 60.0 {
            worst_late = worst_late.max(x[2].abs());
        }
    }
    assert!(
        worst_late / DEG < 0.5,
        "after the limit: |e| = {} deg",
        worst_late / DEG
    );
}
