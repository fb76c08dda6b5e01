//! The controllers' own sample clock (docs/sample-clock.md), through the FMI functions as a
//! host calls them, against independent computations:
//!
//! * `u` changes only at the sample instants `k·Ts` when the host steps finer (h = 0.1 ms
//!   against 1 ms; 1 ms against the heading autopilot's 10 ms);
//! * at every step that divides `Ts` the closed loop agrees at the sample instants with the run
//!   at `h = Ts` to 1e-10 (only the plant's RK4 substeps differ), and the controller alone is
//!   bit-identical where its inputs are, whatever the host sets between samples; at 2.5 ms
//!   against 1 ms it takes the samples that integer arithmetic assigns to each step;
//! * a monolithic sampled-data loop written here (the FSMC at `Ts` = 1 ms from the formulas of
//!   docs/sample-clock.md's sources, the plant by RK4 at 1e-5 s) agrees with the h = 0.1 ms
//!   co-simulation at the sample instants to 1e-9 in `x` and `u`;
//! * steps longer than `Ts` give fmi2OK at every call, and the loops do what
//!   docs/sample-clock.md reports;
//! * `sample_period = 0` is one sample per communication step, bit for bit the run with
//!   `sample_period = h`, and there the step is judged against the estimator's limit;
//! * an FMU state saved between two samples continues bit for bit;
//! * the FMUs' own clock: an absolute communication-point tolerance tied to the step, steps
//!   below the resolution of t refused, the stop time of fmi2SetupExperiment kept.

mod common;

use common::fmu::*;
use common::*;
use std::ffi::c_char;

/// Two instances coupled as a host does at each communication point: the plant's outputs to
/// the controller's inputs, then the controller's outputs to the plant's inputs (the plants
/// have no direct feedthrough, so this order also resolves a static law's), the row recorded
/// after the inputs are set, then both step.
struct Pair {
    ctrl: Inst,
    plant: Inst,
    to_ctrl: Vec<(u32, u32)>,
    to_plant: Vec<(u32, u32)>,
    /// Recorded: the controller's outputs, then the plant's.
    record: (Vec<u32>, Vec<u32>),
}

/// The paper's loop: FSMC + Plant.
fn paper() -> (Fixture, Fixture, Vec<(&'static str, &'static str)>) {
    let c = vec![("x[1]", "x[1]"), ("x[2]", "x[2]")];
    (Fixture::new("FSMC"), Fixture::new("Plant"), c)
}

/// The heading loop: FSMC_Heading + RemusSteering.
fn heading() -> (Fixture, Fixture, Vec<(&'static str, &'static str)>) {
    let c = vec![("x[1]", "x[1]"), ("x[2]", "x[2]"), ("x[3]", "x[3]")];
    (
        Fixture::new("FSMC_Heading"),
        Fixture::new("RemusSteering"),
        c,
    )
}

impl Pair {
    /// `to_ctrl`: plant output → controller input; the controller's `u` goes to the plant's
    /// `u` or `rudder`. `parameters` are set on the controller before initialization.
    fn new(
        ctrl: &Fixture,
        plant: &Fixture,
        to_ctrl: &[(&str, &str)],
        parameters: &[(&str, f64)],
    ) -> Pair {
        let mut c = ctrl.instantiate("ctrl");
        let mut p = plant.instantiate("plant");
        assert_eq!(c.setup(0.0), OK);
        for (name, value) in parameters {
            assert_eq!(c.set(&[ctrl.vr(name)], &[*value]), OK, "{}", c.log_text());
        }
        assert_eq!(c.enter(), OK);
        assert_eq!(c.exit(), OK, "{}", c.log_text());
        p.init(0.0);
        let plant_input = if plant.vr.contains_key("rudder") {
            "rudder"
        } else {
            "u"
        };
        Pair {
            ctrl: c,
            plant: p,
            to_ctrl: to_ctrl
                .iter()
                .map(|(o, i)| (plant.vr(o), ctrl.vr(i)))
                .collect(),
            to_plant: vec![(ctrl.vr("u"), plant.vr(plant_input))],
            record: (ctrl.outputs.clone(), plant.outputs.clone()),
        }
    }

    /// Exchanges at `t` and returns the row `[t, controller outputs…, plant outputs…]`.
    fn exchange(&mut self, t: f64) -> Vec<f64> {
        for &(o, i) in &self.to_ctrl {
            let v = self.plant.get_vec(&[o]);
            assert_eq!(self.ctrl.set(&[i], &v), OK, "{}", self.ctrl.log_text());
        }
        for &(o, i) in &self.to_plant {
            let v = self.ctrl.get_vec(&[o]);
            assert_eq!(self.plant.set(&[i], &v), OK, "{}", self.plant.log_text());
        }
        let mut row = vec![t];
        row.extend(self.ctrl.get_vec(&self.record.0.clone()));
        row.extend(self.plant.get_vec(&self.record.1.clone()));
        row
    }

    fn step(&mut self, t: f64, h: f64) {
        assert_eq!(
            self.ctrl.step(t, h),
            OK,
            "t = {t}: {}",
            self.ctrl.log_text()
        );
        assert_eq!(
            self.plant.step(t, h),
            OK,
            "t = {t}: {}",
            self.plant.log_text()
        );
    }

    /// `steps` steps of `h` from 0 (t_j = j·h, h_j = t_{j+1} − t_j as floating point gives
    /// it); the rows of t_0 … t_steps.
    fn run(&mut self, steps: usize, h: f64) -> Vec<Vec<f64>> {
        self.run_on(steps, |j| {
            let t = j as f64 * h;
            (t, (j + 1) as f64 * h - t)
        })
    }

    /// `steps` steps of the grid `(t_j, h_j)`; the rows of t_0 … t_steps.
    fn run_on(&mut self, steps: usize, grid: impl Fn(usize) -> (f64, f64)) -> Vec<Vec<f64>> {
        let mut rows = Vec::with_capacity(steps + 1);
        for j in 0..=steps {
            let (t, h) = grid(j);
            rows.push(self.exchange(t));
            if j < steps {
                self.step(t, h);
            }
        }
        rows
    }
}

/// Columns of a row: 0 time, 1 u, 2 omega, 3 sigma_hat, 4 d_hat, then the plant's.
const CONTROLLER_COLUMNS: std::ops::Range<usize> = 1..5;

#[test]
fn u_changes_only_at_multiples_of_the_sample_period() {
    for ((ctrl, plant, c), h, per_sample, stop) in
        [(paper(), 1e-4f64, 10, 2.0f64), (heading(), 1e-3, 10, 10.0)]
    {
        let mut pair = Pair::new(&ctrl, &plant, &c, &[]);
        let steps = (stop / h).round() as usize;
        let rows = pair.run(steps, h);
        let mut changes = 0;
        for j in 1..rows.len() {
            let same = CONTROLLER_COLUMNS
                .clone()
                .all(|c| rows[j][c].to_bits() == rows[j - 1][c].to_bits());
            if j % per_sample != 0 {
                assert!(
                    same,
                    "{}: the outputs changed between samples at t = {}",
                    ctrl.id, rows[j][0]
                );
            } else if rows[j][1] != rows[j - 1][1] {
                changes += 1;
            }
        }
        // u moves at every sample instant (by Ts·omega, never exactly 0 here).
        assert_eq!(changes, steps / per_sample, "{}", ctrl.id);
    }
}

/// The largest difference per column between `fine` at every `stride`-th row and `coarse`.
fn largest_differences(fine: &[Vec<f64>], coarse: &[Vec<f64>], stride: usize) -> Vec<f64> {
    assert_eq!((fine.len() - 1) / stride, coarse.len() - 1);
    let mut worst = vec![0.0f64; coarse[0].len()];
    for (k, row) in coarse.iter().enumerate() {
        for (c, v) in row.iter().enumerate() {
            worst[c] = worst[c].max((fine[k * stride][c] - v).abs());
        }
    }
    worst
}

#[test]
fn divisor_steps_agree_with_the_run_at_the_sample_period() {
    for ((ctrl, plant, c), ts, stop, divisors) in [
        (paper(), 1e-3f64, 10.0f64, vec![10usize, 5, 4, 2]),
        (heading(), 1e-2, 60.0, vec![10, 4, 2]),
    ] {
        let reference = Pair::new(&ctrl, &plant, &c, &[]).run((stop / ts).round() as usize, ts);
        for n in divisors {
            let h = ts / n as f64;
            let rows = Pair::new(&ctrl, &plant, &c, &[]).run((stop / h).round() as usize, h);
            let worst = largest_differences(&rows, &reference, n);
            println!(
                "{}: h = Ts/{n}: largest differences per column {worst:?}",
                ctrl.id
            );
            for (column, w) in worst.iter().enumerate() {
                assert!(
                    *w <= 1e-10,
                    "{}: h = Ts/{n}, column {column}: {w:e}",
                    ctrl.id
                );
            }
        }
    }
}

/// The controller alone, every law: outputs at every communication point of a host stepping
/// by `h` from 0 for `stop` s, with the measurement `x(t)` set at the sample instants and
/// `garbage` set at the other points.
fn controller_alone(
    fx: &Fixture,
    law: i32,
    ts: f64,
    h: f64,
    stop: f64,
    garbage: bool,
) -> Vec<Vec<f64>> {
    let mut inst = fx.instantiate("alone");
    assert_eq!(inst.setup(0.0), OK);
    // SAFETY: a live instance, arrays of length 1.
    assert_eq!(
        unsafe { fmi2SetInteger(inst.c, &fx.vr("law"), 1, &law) },
        OK
    );
    assert_eq!(inst.enter(), OK);
    assert_eq!(inst.exit(), OK, "{}", inst.log_text());
    let x = [fx.vr("x[1]"), fx.vr("x[2]")];
    let per = (ts / h).round() as usize;
    let steps = (stop / h).round() as usize;
    let mut rows = Vec::new();
    for j in 0..=steps {
        let t = j as f64 * h;
        let value = if j % per == 0 {
            let tk = (j / per) as f64 * ts;
            [0.4 * (3.0 * tk).cos(), -0.3 * (2.0 * tk).sin()]
        } else if garbage {
            [1e3 + j as f64, -7.0]
        } else {
            continue;
        };
        assert_eq!(inst.set(&x, &value), OK);
        rows.push(inst.get_vec(&fx.outputs));
        if j < steps {
            assert_eq!(
                inst.step(t, (j + 1) as f64 * h - t),
                OK,
                "{}",
                inst.log_text()
            );
        }
    }
    rows
}

#[test]
fn the_controller_alone_is_bit_identical_where_its_inputs_are() {
    let fx = Fixture::new("FSMC");
    let ts = 1e-3;
    for law in 1..=4 {
        let reference = controller_alone(&fx, law, ts, ts, 1.0, false);
        for n in [10, 4, 2] {
            let rows = controller_alone(&fx, law, ts, ts / n as f64, 1.0, true);
            for (j, row) in rows.iter().enumerate() {
                // At a sample instant: that sample's outputs; between samples: held.
                let expected = &reference[j / n];
                let bits = |r: &[f64]| r.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
                assert_eq!(
                    bits(row),
                    bits(expected),
                    "law {law}, h = Ts/{n}, point {j}"
                );
            }
        }
    }
}

/// A step that is no multiple of Ts (2.5 ms against 1 ms): each sample `k` is taken with the
/// inputs of the communication point before it, `j = floor(2k/5)` (integers), which the
/// controller maths (`fsmc::control::Controller`) reproduces bit for bit.
#[test]
fn non_multiple_steps_take_each_sample_with_the_inputs_before_it() {
    use fsmc::control::{BaselineGains, Controller, Design, Law};
    let fx = Fixture::new("FSMC");
    let (ts, h) = (1e-3, 2.5e-3);
    let x_at = |j: usize| {
        let t = j as f64 * h;
        [0.4 * (3.0 * t).cos(), -0.3 * (2.0 * t).sin()]
    };
    for law in Law::ALL {
        let mut inst = fx.instantiate("h2.5");
        assert_eq!(inst.setup(0.0), OK);
        // SAFETY: a live instance, arrays of length 1.
        assert_eq!(
            unsafe { fmi2SetInteger(inst.c, &fx.vr("law"), 1, &law.value()) },
            OK
        );
        assert_eq!(inst.enter(), OK);
        assert_eq!(inst.exit(), OK);
        let mut controller = Controller::new(&Design::paper_example(), law, BaselineGains::DEFAULT);
        let x = [fx.vr("x[1]"), fx.vr("x[2]")];
        let mut next_sample = 0usize;
        let mut held = None;
        for j in 0..400usize {
            assert_eq!(inst.set(&x, &x_at(j)), OK);
            let got = inst.get_vec(&fx.outputs);
            // The point j·h is a sample instant when 5j/2 is a whole number.
            let expected = if (5 * j) % 2 == 0 && 5 * j / 2 == next_sample {
                controller.signals(&x_at(j), &[0.0; 2])
            } else {
                held.unwrap()
            };
            let e = [
                expected.u,
                expected.omega,
                expected.sigma_hat,
                expected.d_hat,
            ];
            assert_eq!(got, e.map(|v| v + 0.0), "law {law}, point {j}");
            assert_eq!(
                inst.step(j as f64 * h, (j + 1) as f64 * h - j as f64 * h),
                OK
            );
            // Samples k with k·Ts in [j·h, (j+1)·h): 2k ≥ 5j and 2k < 5(j+1).
            while 2 * next_sample < 5 * (j + 1) {
                held = Some(controller.step(&x_at(j), &[0.0; 2], ts));
                next_sample += 1;
            }
        }
    }
}

/// The sampled FSMC of the paper's example (fsmc-math's formulas: n = 2, `C = [1, 1]`,
/// `A = [[2, 0], [1, 0]]`, `B = [1, 0]`, the paper's gains), written out here.
struct SampledFsmc {
    u: f64,
    z_hat: Option<f64>,
}

impl SampledFsmc {
    const LAMBDA: f64 = 2.0;
    const GAMMA: f64 = 2.0;
    const DELTA: f64 = 16.08;
    const BETA: f64 = 100.0;
    const RHO: f64 = 1.2;
    const EPSILON: f64 = 0.5;

    /// One sample at measurement `x`: returns the `u` applied until the next sample.
    fn sample(&mut self, x: [f64; 2], ts: f64) -> f64 {
        let sgn = |v: f64| {
            if v > 0.0 {
                1.0
            } else if v < 0.0 {
                -1.0
            } else {
                0.0
            }
        };
        // z = Cx, CA = [3, 0], CB = 1, CA² = [6, 0], CAB = 3.
        let z = x[0] + x[1];
        let ca_x = 3.0 * x[0];
        let z_hat = self.z_hat.unwrap_or(z);
        let e = z - z_hat;
        let v = Self::RHO * e / (e.abs() + Self::EPSILON);
        let d_hat = Self::BETA * e + v;
        let sigma_hat = ca_x + Self::LAMBDA * z + (self.u + d_hat);
        let omega = -(6.0 * x[0] + Self::LAMBDA * ca_x)
            - (3.0 + Self::LAMBDA) * self.u
            - Self::GAMMA * sigma_hat
            - Self::DELTA * sgn(sigma_hat);
        let applied = self.u;
        self.z_hat = Some(z_hat + ts * (ca_x + Self::BETA * e + (self.u + v)));
        self.u += ts * omega;
        applied
    }
}

#[test]
fn a_monolithic_sampled_data_loop_agrees_with_the_fine_step_run() {
    let ts = 1e-3;
    let dt = 1e-5;
    let n = 10_000;
    // The reference: x(t_k) and u_k, the plant x' = A x + B (u + cos 2t) by RK4 at 1e-5 s.
    let mut fsmc = SampledFsmc {
        u: 0.0,
        z_hat: None,
    };
    let mut x = [1.0f64, 1.0];
    let mut reference = Vec::with_capacity(n + 1);
    for k in 0..=n {
        let u = fsmc.sample(x, ts);
        reference.push((x, u));
        let f = |t: f64, x: [f64; 2]| [2.0 * x[0] + u + (2.0 * t).cos(), x[0]];
        for m in 0..100 {
            let t = k as f64 * ts + m as f64 * dt;
            let add = |a: [f64; 2], b: [f64; 2], s: f64| [a[0] + s * b[0], a[1] + s * b[1]];
            let k1 = f(t, x);
            let k2 = f(t + dt / 2.0, add(x, k1, dt / 2.0));
            let k3 = f(t + dt / 2.0, add(x, k2, dt / 2.0));
            let k4 = f(t + dt, add(x, k3, dt));
            for i in 0..2 {
                x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
    }
    let (ctrl, plant, c) = paper();
    let h = 1e-4;
    let rows = Pair::new(&ctrl, &plant, &c, &[]).run(n * 10, h);
    let (ux, x1, x2) = (1, 5, 6);
    let mut worst = (0.0f64, 0.0f64);
    for (k, (x, u)) in reference.iter().enumerate() {
        let row = &rows[k * 10];
        worst.0 = worst
            .0
            .max((row[x1] - x[0]).abs().max((row[x2] - x[1]).abs()));
        worst.1 = worst.1.max((row[ux] - u).abs());
    }
    println!(
        "h = 0.1 ms against the monolithic loop: max |dx| = {:.1e}, max |du| = {:.1e}",
        worst.0, worst.1
    );
    assert!(worst.0 <= 1e-9 && worst.1 <= 1e-9, "{worst:?}");
}

/// `|x| < threshold` from the returned time on, if it holds at the end.
fn settles(rows: &[Vec<f64>], norm: impl Fn(&[f64]) -> f64, threshold: f64) -> Option<f64> {
    match rows.iter().rposition(|r| norm(r) >= threshold) {
        None => Some(0.0),
        Some(k) if k + 1 < rows.len() => Some(rows[k + 1][0]),
        Some(_) => None,
    }
}

/// The outcomes docs/sample-clock.md reports for steps longer than Ts, each call fmi2OK.
#[test]
fn steps_longer_than_the_sample_period_run_and_do_what_the_docs_say() {
    let (ctrl, plant, c) = paper();
    let norm = |r: &[f64]| r[5].hypot(r[6]);
    let residual = |rows: &[Vec<f64>]| {
        rows.iter()
            .filter(|r| r[0] >= 9.0 - 1e-9)
            .map(|r| norm(r))
            .fold(0.0, f64::max)
    };
    for (h, settled_by, residual_range) in [
        (2.5e-3f64, Some(7.6), (0.0, 0.01)),
        (1e-2, Some(7.6), (0.0, 0.01)),
        (2e-2, None, (0.01, 0.05)),
        (0.1, None, (0.5, 2.0)),
    ] {
        let rows = Pair::new(&ctrl, &plant, &c, &[]).run((10.0 / h).round() as usize, h);
        let settle = settles(&rows, norm, 0.01);
        let r = residual(&rows);
        println!("paper loop, h = {h}: |x| < 0.01 from {settle:?}, max |x| last 1 s {r:.4}");
        match settled_by {
            Some(limit) => assert!(settle.is_some_and(|t| t <= limit), "h = {h}: {settle:?}"),
            None => assert_eq!(settle, None, "h = {h}"),
        }
        assert!(
            r >= residual_range.0 && r < residual_range.1,
            "h = {h}: {r}"
        );
    }
    let (ctrl, plant, c) = heading();
    let error = |r: &[f64]| (r[7] / std::f64::consts::PI * 180.0).abs();
    for h in [2e-2f64, 0.1] {
        let rows = Pair::new(&ctrl, &plant, &c, &[]).run((60.0 / h).round() as usize, h);
        let settle = settles(&rows, error, 0.5);
        let late = rows
            .iter()
            .filter(|r| r[0] >= 20.0)
            .map(|r| error(r))
            .fold(0.0, f64::max);
        println!(
            "heading loop, h = {h}: |error| < 0.5 deg from {settle:?}, max after 20 s {late:.3} deg"
        );
        assert!(settle.is_some_and(|t| t <= 12.0), "h = {h}: {settle:?}");
        assert!(late < 0.25, "h = {h}: {late}");
    }
}

#[test]
fn sample_period_zero_is_one_sample_per_communication_step() {
    let (ctrl, plant, c) = paper();
    // The host passes the same h at every step (with t_{j+1} − t_j, the per-step mode's
    // sample period would follow the last bits of each step).
    for h in [1e-3, 1e-2] {
        let grid = |j: usize| (j as f64 * h, h);
        let clocked = Pair::new(&ctrl, &plant, &c, &[("sample_period", h)]).run_on(500, grid);
        let per_step = Pair::new(&ctrl, &plant, &c, &[("sample_period", 0.0)]).run_on(500, grid);
        assert_bit_identical(&clocked, &per_step, &format!("h = {h}"));
    }
    // There the step is the sample period: 20 ms is beyond the estimator's limit (an error
    // naming the values), 15 ms near it (one logStatusWarning message, fmi2OK).
    let mut pair = Pair::new(&ctrl, &plant, &c, &[("sample_period", 0.0)]);
    pair.exchange(0.0);
    assert_eq!(pair.ctrl.step(0.0, 0.02), ERROR);
    let log = pair.ctrl.last_log();
    assert!(log.contains("0.02*(100 + 1*1.2/0.5) = 2.048 >= 2"), "{log}");
    let mut pair = Pair::new(&ctrl, &plant, &c, &[("sample_period", 0.0)]);
    for j in 0..3 {
        pair.exchange(j as f64 * 0.015);
        pair.step(j as f64 * 0.015, 0.015);
    }
    let warnings: Vec<String> = pair
        .ctrl
        .log
        .lock()
        .unwrap()
        .iter()
        .filter(|l| l.contains("logStatusWarning"))
        .cloned()
        .collect();
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    assert!(warnings[0].contains("oscillates"), "{warnings:?}");
}

#[test]
fn a_step_spanning_several_samples_is_logged_once_and_returns_ok() {
    let fx = Fixture::new("FSMC");
    let mut inst = fx.instantiate("coarse");
    inst.init(0.0);
    for j in 0..5 {
        assert_eq!(inst.step(j as f64 * 0.01, 0.01), OK);
    }
    let log = inst.log_text();
    assert_eq!(log.matches("spans 10 samples").count(), 1, "{log}");
    assert!(log.contains("1 logStatusWarning"), "{log}");
}

fn get_state(inst: &Inst) -> Fmi2FmuState {
    let mut s: Fmi2FmuState = std::ptr::null_mut();
    // SAFETY: live instance, valid out-pointer.
    assert_eq!(
        unsafe { fmi2GetFMUstate(inst.c, &mut s) },
        OK,
        "{}",
        inst.log_text()
    );
    s
}

fn serialize(inst: &Inst, s: Fmi2FmuState) -> Vec<u8> {
    let mut size = 0usize;
    // SAFETY: live instance, its own FMU state, buffers of the stated sizes.
    unsafe {
        assert_eq!(fmi2SerializedFMUstateSize(inst.c, s, &mut size), OK);
        let mut bytes = vec![0u8; size];
        assert_eq!(
            fmi2SerializeFMUstate(inst.c, s, bytes.as_mut_ptr() as *mut c_char, size),
            OK
        );
        bytes
    }
}

fn restore_serialized(inst: &Inst, bytes: &[u8]) -> u32 {
    let mut s: Fmi2FmuState = std::ptr::null_mut();
    // SAFETY: live instance, buffer of the stated size, valid out-pointer.
    unsafe {
        let status =
            fmi2DeSerializeFMUstate(inst.c, bytes.as_ptr() as *const c_char, bytes.len(), &mut s);
        if status != OK {
            return status;
        }
        let status = fmi2SetFMUstate(inst.c, s);
        assert_eq!(fmi2FreeFMUstate(inst.c, &mut s), OK);
        status
    }
}

/// Saved between two samples (h = 0.25 ms), the controller continues bit for bit, in the same
/// instance and, through serialization, in a fresh one.
#[test]
fn an_fmu_state_between_samples_continues_bit_for_bit() {
    let fx = Fixture::new("FSMC");
    let h = 2.5e-4;
    let x = [fx.vr("x[1]"), fx.vr("x[2]")];
    let drive = |inst: &mut Inst, from: usize, to: usize| -> Vec<Vec<f64>> {
        (from..to)
            .map(|j| {
                let t = j as f64 * h;
                assert_eq!(inst.set(&x, &[(3.0 * t).cos(), t.sin()]), OK);
                let row = inst.get_vec(&fx.outputs);
                assert_eq!(inst.step(t, (j + 1) as f64 * h - t), OK);
                row
            })
            .collect()
    };
    let mut a = fx.instantiate("a");
    a.init(0.0);
    drive(&mut a, 0, 4001);
    // t = 1.00025 s: one step after the sample at 1 s.
    let state = get_state(&a);
    let bytes = serialize(&a, state);
    let first = drive(&mut a, 4001, 6000);
    // SAFETY: a live instance, its own FMU state.
    assert_eq!(unsafe { fmi2SetFMUstate(a.c, state) }, OK);
    assert_bit_identical(&first, &drive(&mut a, 4001, 6000), "restored");
    let mut b = fx.instantiate("b");
    b.init(0.0);
    assert_eq!(restore_serialized(&b, &bytes), OK, "{}", b.log_text());
    assert_bit_identical(&first, &drive(&mut b, 4001, 6000), "deserialized");
}

fn setup_with_stop(inst: &mut Inst, start: f64, stop: f64) -> u32 {
    // SAFETY: live instance.
    unsafe { fmi2SetupExperiment(inst.c, FMI2_FALSE, 0.0, start, FMI2_TRUE, stop) }
}

#[test]
fn communication_points_are_checked_with_a_tolerance_tied_to_the_step() {
    for id in ["FSMC", "Plant", "RemusSteering"] {
        let fx = Fixture::new(id);
        let t0 = 1e7;
        let h = 1e-3;
        // A host at t0 + j·h, with the step as floating point gives it: every point fits.
        let mut inst = fx.instantiate("late");
        inst.init(t0);
        for j in 0..1000u32 {
            let (t, next) = (t0 + j as f64 * h, t0 + (j + 1) as f64 * h);
            assert_eq!(
                inst.step(t, next - t),
                OK,
                "{id} step {j}: {}",
                inst.log_text()
            );
        }
        // A point 9 ms off is not rounding: refused (it was accepted with 1e-9·|t|).
        let t = t0 + 1000.0 * h;
        assert_eq!(inst.step(t + 9e-3, h), ERROR, "{id}");
        assert!(
            inst.last_log().contains("does not match the FMU's time"),
            "{}",
            inst.last_log()
        );
        // A point a few units in the last place off is accepted.
        let mut inst = fx.instantiate("ulp");
        inst.init(t0);
        assert_eq!(inst.step(t0, h), OK);
        let next = t0 + h;
        let off = f64::from_bits(next.to_bits() + 2);
        assert_eq!(inst.step(off, h), OK, "{id}: {}", inst.log_text());
    }
}

#[test]
fn steps_below_the_resolution_of_t_are_refused() {
    for id in ["FSMC", "Plant"] {
        let fx = Fixture::new(id);
        let mut inst = fx.instantiate("resolution");
        inst.init(1e12);
        // ulp(1e12) = 1.2e-4: t + 1e-6 == t.
        assert_eq!(1e12 + 1e-6, 1e12);
        assert_eq!(inst.step(1e12, 1e-6), ERROR, "{id}");
        let log = inst.last_log();
        assert!(
            log.contains("below the resolution of the time 1e12"),
            "{log}"
        );
        let mut inst = fx.instantiate("resolution");
        inst.init(1e12);
        assert_eq!(inst.step(1e12, 0.01), OK, "{id}: {}", inst.log_text());
    }
}

#[test]
fn the_stop_time_of_setup_experiment_is_kept() {
    let fx = Fixture::new("Plant");
    let mut inst = fx.instantiate("stop");
    assert_eq!(setup_with_stop(&mut inst, 0.0, 1.0), OK);
    assert_eq!(inst.enter(), OK);
    assert_eq!(inst.exit(), OK);
    // Ten steps of 0.1 end at 1.0 within rounding: accepted.
    for j in 0..10 {
        let (t, next) = (j as f64 * 0.1, (j + 1) as f64 * 0.1);
        assert_eq!(inst.step(t, next - t), OK, "{}", inst.log_text());
    }
    let saved = get_state(&inst);
    let bytes = serialize(&inst, saved);
    assert_eq!(inst.step(1.0, 0.1), ERROR);
    let log = inst.last_log();
    assert!(
        log.contains("stop time of fmi2SetupExperiment is 1e0"),
        "{log}"
    );
    // The stop time is part of the FMU state: a fresh instance without one refuses too.
    let mut fresh = fx.instantiate("fresh");
    fresh.init(0.0);
    assert_eq!(
        restore_serialized(&fresh, &bytes),
        OK,
        "{}",
        fresh.log_text()
    );
    assert_eq!(fresh.step(1.0, 0.1), ERROR);
    // fmi2Reset forgets it.
    assert_eq!(fresh.reset(), OK);
    fresh.init(0.0);
    assert_eq!(fresh.step(0.0, 1.5), OK, "{}", fresh.log_text());
}
