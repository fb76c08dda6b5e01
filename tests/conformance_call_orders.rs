//! The FSMC FMU through the `extern "C"` functions under the call orders real hosts use, each
//! against the bare control law (`control::Fsmc`, no FMI layer) fed the same inputs: every
//! output must be bit for bit the law's. This pins the FMI layer's shortcuts (the evaluation
//! a step reuses, outputs kept when a host sets the inputs it set before) to the semantics of
//! a plain evaluate-then-advance.

mod common;

use common::*;
use fsmc::control::{Design, Fsmc, Signals};
use fsmc::models::DesignFile;

const H: f64 = 1e-3;
const SAMPLES: usize = 400;

/// The host's measurement at sample k: held for 5 samples at a time (a slower sensor, or a
/// host that sets unchanged inputs again), with a sign change of x[1] so the switching term
/// flips.
fn measurement(k: usize) -> [f64; 2] {
    let held = (k / 5) as f64;
    [
        0.4 * (0.9 * held * 5.0 * H * 10.0).cos(),
        -0.3 + 1e-3 * held,
    ]
}

#[derive(Clone, Copy, Debug)]
enum Order {
    /// set inputs, get outputs, step (the Jacobi masters: libcosim, this project's).
    SetGetStep,
    /// set inputs, step, get outputs (fmpy's loop, many hand-written hosts).
    SetStepGet,
    /// set the inputs twice, get twice, step.
    Repeated,
}

/// The controller design of the shipped FSMC.fmu (`fmu/FSMC.toml`).
fn shipped_design() -> Design {
    DesignFile::load(&root().join("fmu/FSMC.toml"))
        .unwrap()
        .as_fsmc()
        .unwrap()
        .controller_design()
        .unwrap()
}

fn bits(s: &Signals) -> [u64; 4] {
    [s.u, s.omega, s.sigma_hat, s.d_hat].map(f64::to_bits)
}

#[test]
fn every_call_order_gives_the_bare_law_bit_for_bit() {
    let fx = Fixture::new("FSMC");
    let design = shipped_design();
    let inputs = [fx.vr("x[1]"), fx.vr("x[2]")];
    let outputs = [
        fx.vr("u"),
        fx.vr("omega"),
        fx.vr("sigma_hat"),
        fx.vr("d_hat"),
    ];
    let x_ref = [0.0; 2];
    for order in [Order::SetGetStep, Order::SetStepGet, Order::Repeated] {
        let mut law = Fsmc::new(&design);
        let mut fmu = fx.instantiate("orders");
        fmu.init(0.0);
        let mut y = [0.0; 4];
        for k in 0..SAMPLES {
            let t = k as f64 * H;
            let x = measurement(k);
            let get = |fmu: &mut Inst, y: &mut [f64; 4]| {
                assert_eq!(
                    fmu.get(&outputs, y),
                    OK,
                    "{order:?} get at {k}: {}",
                    fmu.log_text()
                );
                let [u, omega, sigma_hat, d_hat] = *y;
                Signals {
                    u,
                    omega,
                    sigma_hat,
                    d_hat,
                }
            };
            assert_eq!(fmu.set(&inputs, &x), OK, "{order:?} set at {k}");
            match order {
                Order::SetGetStep => {
                    let read = get(&mut fmu, &mut y);
                    let expected = law.step(&x, &x_ref, H);
                    assert_eq!(bits(&read), bits(&expected), "{order:?} at sample {k}");
                    assert_eq!(fmu.step(t, H), OK);
                }
                Order::SetStepGet => {
                    assert_eq!(fmu.step(t, H), OK);
                    law.step(&x, &x_ref, H);
                    // After the step: the new state, evaluated at the inputs still held.
                    let read = get(&mut fmu, &mut y);
                    let expected = law.evaluate(&x, &x_ref).signals;
                    assert_eq!(bits(&read), bits(&expected), "{order:?} at sample {k}");
                }
                Order::Repeated => {
                    assert_eq!(fmu.set(&inputs, &x), OK);
                    let first = get(&mut fmu, &mut y);
                    let second = get(&mut fmu, &mut y);
                    let expected = law.step(&x, &x_ref, H);
                    assert_eq!(bits(&first), bits(&expected), "{order:?} at sample {k}");
                    assert_eq!(bits(&second), bits(&expected), "{order:?} again at {k}");
                    assert_eq!(fmu.step(t, H), OK);
                }
            }
        }
        assert_eq!(fmu.terminate(), OK);
    }
}

/// Setting an input to a new value after the outputs were read must be seen by the step:
/// the evaluation kept from the read belongs to the old value.
#[test]
fn a_changed_input_after_a_read_is_used_by_the_step() {
    let fx = Fixture::new("FSMC");
    let design = shipped_design();
    let inputs = [fx.vr("x[1]"), fx.vr("x[2]")];
    let u = [fx.vr("u")];
    let mut law = Fsmc::new(&design);
    let mut fmu = fx.instantiate("changed");
    fmu.init(0.0);
    let mut y = [0.0];
    for k in 0..50 {
        let early = [0.5, 0.1];
        let late = [0.5 - 0.01 * k as f64, -0.2];
        assert_eq!(fmu.set(&inputs, &early), OK);
        assert_eq!(fmu.get(&u, &mut y), OK);
        assert_eq!(fmu.set(&inputs, &late), OK);
        assert_eq!(fmu.step(k as f64 * H, H), OK);
        law.step(&late, &[0.0; 2], H);
        assert_eq!(fmu.get(&u, &mut y), OK);
        let expected = law.evaluate(&late, &[0.0; 2]).signals.u;
        assert_eq!(y[0].to_bits(), expected.to_bits(), "sample {k}");
    }
}

struct Quiet;
impl fsmc_fmi_slave::Log for Quiet {
    fn warning(&mut self, _: &str) {}
    fn info(&mut self, _: &str) {}
}

/// The FMI layer saves, checks and restores only the calculated variables around
/// `Model::calculate` (outputs, locals, calculated parameters): every shipped model must
/// leave its parameters and inputs alone there.
#[test]
fn calculate_writes_only_calculated_variables() {
    use fsmc_fmi_slave::{Causality, Model};
    let mut checked = 0;
    for entry in std::fs::read_dir(root().join("fmu")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let design = DesignFile::load(&path).unwrap();
        let mut model = fsmc::models::build_model(&design).unwrap();
        let mut values = model.variables().start_values();
        model.configure(&values, &mut Quiet).unwrap();
        let table = model.variables().clone();
        let fixed: Vec<u32> = table
            .iter()
            .filter(|(_, v)| matches!(v.causality, Causality::Parameter | Causality::Input))
            .map(|(vr, _)| vr)
            .collect();
        for &vr in &fixed {
            if table.get(vr).unwrap().causality == Causality::Input {
                values[vr as usize] = 0.25 + 0.01 * vr as f64;
            }
        }
        let before = values.clone();
        model.calculate(0.5, &mut values);
        for &vr in &fixed {
            assert_eq!(
                values[vr as usize].to_bits(),
                before[vr as usize].to_bits(),
                "{}: calculate changed {}",
                path.display(),
                table.get(vr).unwrap().name
            );
        }
        checked += 1;
    }
    assert!(checked >= 4, "only {checked} designs under fmu/");
}
