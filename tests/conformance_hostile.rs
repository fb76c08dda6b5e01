//! Hostile use of the FMUs through the `extern "C"` functions: work per fmi2DoStep bounded by a
//! budget that grows with the plant's order; u0 outside the actuator limits; the design checks
//! after fmi2SetReal of A; crafted serialized FMU states (valid checksum, forged fields);
//! unknown log categories; transiently inconsistent parameters in Initialization Mode.

mod common;

use common::fmu::*;
use common::*;
use fsmc::models::DesignFile;
use std::ffi::{CString, c_char};
use std::sync::mpsc;
use std::time::Duration;

/// Runs `f(inst)` on its own thread; panics if it has not returned within 30 s (a watchdog for
/// calls that used to run for minutes or forever, not a measurement).
fn within_30_s<T: Send + 'static>(
    what: &str,
    inst: Inst,
    f: impl FnOnce(&mut Inst) -> T + Send + 'static,
) -> (Inst, T) {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let mut inst = inst;
        let out = f(&mut inst);
        let _ = tx.send((inst, out));
    });
    rx.recv_timeout(Duration::from_secs(30))
        .unwrap_or_else(|_| panic!("{what}: no answer within 30 s"))
}

fn design_fixture(id: &str, text: &str) -> Fixture {
    let design = DesignFile::parse(text, &format!("{id}.toml")).unwrap_or_else(|e| panic!("{e}"));
    Fixture::from_design(id, &design)
}

/// A stable plant of order `n`: `A = -0.5 I`, `B = e1`.
fn plant_of_order(n: usize) -> Fixture {
    let rows: Vec<String> = (0..n)
        .map(|i| {
            let row: Vec<&str> = (0..n)
                .map(|j| if i == j { "-0.5" } else { "0.0" })
                .collect();
            format!("[{}]", row.join(", "))
        })
        .collect();
    let b: Vec<&str> = (0..n).map(|i| if i == 0 { "1.0" } else { "0.0" }).collect();
    let text = format!(
        "kind = \"plant\"\nmodel_identifier = \"Plant{n}\"\n[plant]\nA = [{}]\nB = [{}]\n",
        rows.join(", "),
        b.join(", ")
    );
    design_fixture(&format!("Plant{n}"), &text)
}

fn assert_refused(inst: &Inst, status: u32, needles: &[&str]) {
    let log = inst.last_log();
    assert_eq!(status, ERROR, "{log}");
    for n in needles {
        assert!(log.contains(n), "{n:?} not in {log:?}");
    }
}

/// The linear plant's exact step costs one matrix exponential per step size, whose work grows
/// with the order (`(18 + s)·2(n+3)³` for `s` squarings): a step of 100 s runs for the paper's
/// plant and for the order-50 plant, a step of 1e300 s (about 1000 squarings) is cheap at n = 2
/// and refused at n = 50, with the remedy. REMUS (RK4) with internal_step = 1e-9 (10⁷ substeps
/// per 10 ms step) is refused.
#[test]
fn work_per_step_is_bounded_by_a_budget_that_grows_with_the_order() {
    let small = Fixture::new("Plant");
    let (_, status) = within_30_s("n = 2", small.instantiate("n2"), |i| {
        i.init(0.0);
        i.step(0.0, 100.0)
    });
    assert_eq!(status, OK);

    let stable_small = plant_of_order(2);
    let (_, status) = within_30_s("n = 2, 1e300 s", stable_small.instantiate("n2 huge"), |i| {
        i.init(0.0);
        i.step(0.0, 1e300)
    });
    assert_eq!(status, OK);

    let large = plant_of_order(50);
    let (_, status) = within_30_s("n = 50", large.instantiate("n50"), |i| {
        i.init(0.0);
        i.step(0.0, 100.0)
    });
    assert_eq!(status, OK);
    let (inst, status) = within_30_s("n = 50, 1e300 s", large.instantiate("n50 huge"), |i| {
        i.init(0.0);
        i.step(0.0, 1e300)
    });
    assert_refused(
        &inst,
        status,
        &[
            "fmi2DoStep",
            "floating-point operations",
            "shorter communication step",
        ],
    );

    let remus = Fixture::new("RemusSteering");
    let mut inst = remus.instantiate("remus fine");
    assert_eq!(inst.set(&[remus.vr("internal_step")], &[1e-9]), OK);
    let (inst, status) = within_30_s("REMUS", inst, |i| {
        i.init(0.0);
        i.step(0.0, 0.01)
    });
    assert_refused(&inst, status, &["fmi2DoStep", "larger internal_step"]);
}

/// u0 set outside [u_min, u_max] before initialization: fmi2ExitInitializationMode fails and
/// names the values.
#[test]
fn u0_outside_the_limits_fails_at_exit_initialization() {
    let fx = Fixture::new("FSMC_Heading");
    let mut inst = fx.instantiate("u0");
    assert_eq!(inst.set(&[fx.vr("u0")], &[1.0]), OK);
    assert_eq!(inst.setup(0.0), OK);
    assert_eq!(inst.enter(), OK);
    let status = inst.exit();
    assert_refused(
        &inst,
        status,
        &["fmi2ExitInitializationMode", "u0 = 1", "[u_min, u_max]"],
    );
}

/// A of the FSMC set to 1e308 everywhere through fmi2SetReal: fmi2ExitInitializationMode
/// answers (with the exporter's reason), it does not spin.
#[test]
fn huge_a_set_by_the_host_is_refused_at_exit_initialization() {
    let fx = Fixture::new("FSMC");
    let mut inst = fx.instantiate("huge A");
    let a: Vec<u32> = ["A[1,1]", "A[1,2]", "A[2,1]", "A[2,2]"]
        .iter()
        .map(|n| fx.vr(n))
        .collect();
    assert_eq!(inst.set(&a, &[1e308; 4]), OK);
    let (inst, status) = within_30_s("exit", inst, |i| {
        assert_eq!(i.setup(0.0), OK);
        assert_eq!(i.enter(), OK);
        i.exit()
    });
    assert_refused(&inst, status, &["fmi2ExitInitializationMode", "overflows"]);
}

/// fmi2SetDebugLogging with unknown categories (or a NULL list): fmi2Error for the call, the
/// instance stays where it was and steps on.
#[test]
fn an_unknown_log_category_refuses_the_call_only() {
    let fx = Fixture::new("FSMC");
    let mut inst = fx.instantiate("logging");
    inst.init(0.0);
    for name in ["logAll", ""] {
        let category = CString::new(name).unwrap();
        let list = [category.as_ptr()];
        // SAFETY: live instance, one valid C string.
        let status = unsafe { fmi2SetDebugLogging(inst.c, FMI2_TRUE, 1, list.as_ptr()) };
        assert_refused(
            &inst,
            status,
            &["fmi2SetDebugLogging", "unknown log category"],
        );
    }
    // SAFETY: live instance; the NULL list with a positive count must be refused.
    let status = unsafe { fmi2SetDebugLogging(inst.c, FMI2_TRUE, 2, std::ptr::null()) };
    assert_refused(&inst, status, &["fmi2SetDebugLogging"]);
    assert_eq!(inst.step(0.0, 1e-3), OK, "{}", inst.log_text());
    let category = CString::new("logEvents").unwrap();
    // SAFETY: live instance, one valid C string.
    let status = unsafe { fmi2SetDebugLogging(inst.c, FMI2_TRUE, 1, [category.as_ptr()].as_ptr()) };
    assert_eq!(status, OK);
}

/// In Initialization Mode a host sets u_min above the old u_max before it sets u_max: reading
/// the outputs in between gives fmi2OK and the initial values (u = u0, the rest 0), and the
/// design checks do not run (the design is not logged) until fmi2ExitInitializationMode, which
/// fails if the set is still inconsistent. The Plant reads x = x0 while its internal_step is
/// invalid.
#[test]
fn transiently_inconsistent_parameters_in_initialization_mode() {
    let fx = Fixture::new("FSMC_Heading");
    let outputs = fx.outputs.clone();
    let mut inst = fx.instantiate("init");
    let events = CString::new("logEvents").unwrap();
    // SAFETY: live instance, one valid C string.
    let status = unsafe { fmi2SetDebugLogging(inst.c, FMI2_TRUE, 1, [events.as_ptr()].as_ptr()) };
    assert_eq!(status, OK);
    assert_eq!(inst.setup(0.0), OK);
    assert_eq!(inst.enter(), OK);
    let x = [fx.vr("x[1]"), fx.vr("x[2]"), fx.vr("x[3]")];
    assert_eq!(inst.set(&x, &[0.1, 0.02, -0.3]), OK);
    assert_eq!(inst.set(&[fx.vr("u0")], &[0.6]), OK);
    assert_eq!(inst.set(&[fx.vr("u_min")], &[0.55]), OK);
    let mut v = vec![0.0; outputs.len()];
    assert_eq!(inst.get(&outputs, &mut v), OK, "{}", inst.log_text());
    assert_eq!(
        v,
        [0.6, 0.0, 0.0, 0.0],
        "initial values while u_min > u_max"
    );
    assert_eq!(inst.set(&[fx.vr("u_max")], &[0.7]), OK);
    assert_eq!(inst.get(&outputs, &mut v), OK, "{}", inst.log_text());
    assert_eq!(v, [0.6, 0.0, 0.0, 0.0]);
    assert!(
        !inst.log_text().contains("design:"),
        "checked in Initialization Mode: {}",
        inst.log_text()
    );
    assert_eq!(inst.exit(), OK, "{}", inst.log_text());
    assert_eq!(
        inst.log_text().matches("design:").count(),
        1,
        "{}",
        inst.log_text()
    );
    // After initialization the outputs are the first sample's, computed from x.
    assert_eq!(inst.get(&outputs, &mut v), OK);
    assert!(v[1] != 0.0 && v[2] != 0.0, "{v:?}");

    // Left inconsistent: fmi2ExitInitializationMode fails with the reason.
    let mut inst = fx.instantiate("init2");
    assert_eq!(inst.setup(0.0), OK);
    assert_eq!(inst.enter(), OK);
    assert_eq!(inst.set(&[fx.vr("u_min")], &[1.0]), OK);
    assert_eq!(inst.get(&outputs, &mut v), OK, "{}", inst.log_text());
    let status = inst.exit();
    assert_refused(&inst, status, &["fmi2ExitInitializationMode", "u_min"]);

    let plant = Fixture::new("Plant");
    let mut inst = plant.instantiate("plant init");
    assert_eq!(inst.setup(0.0), OK);
    assert_eq!(inst.enter(), OK);
    assert_eq!(inst.set(&[plant.vr("internal_step")], &[-1.0]), OK);
    let xs = [plant.vr("x[1]"), plant.vr("x[2]")];
    let mut x = [0.0; 2];
    assert_eq!(inst.get(&xs, &mut x), OK, "{}", inst.log_text());
    assert_eq!(x, [1.0, 1.0], "x0 of the Plant");
    assert_eq!(inst.set(&[plant.vr("internal_step")], &[1e-3]), OK);
    assert_eq!(inst.exit(), OK, "{}", inst.log_text());
}

// ---- crafted FMU states ------------------------------------------------------------------

/// FNV-1a 64 (the published algorithm), to recompute a forged buffer's checksum.
fn fnv1a(bytes: &[u8]) -> u64 {
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        hash ^= b as u64;
        hash = hash.wrapping_mul(0x0100_0000_01b3);
    }
    hash
}

/// Offsets in the serialized form (crates/fmi-slave/src/fmu_state.rs documents the layout).
const STATE_AT: usize = 20;
const FLAGS_AT: usize = 22;
const TIME_AT: usize = 31;
const LAST_TIME_AT: usize = 39;
const VALUES_AT: usize = 59;

/// Offsets in the FSMC's model state: the controller's eight numbers, then the sample clock
/// (start, counter, due flag), then the four held outputs (u first).
const CLOCK_START: usize = 64;
const CLOCK_COUNTER: usize = 72;
const CLOCK_DUE: usize = 80;
const HELD_U: usize = 88;

fn model_state_at(bytes: &[u8]) -> usize {
    let n = u32::from_le_bytes(bytes[VALUES_AT - 4..VALUES_AT].try_into().unwrap()) as usize;
    VALUES_AT + 8 * n + 4
}

fn put_f64(bytes: &mut [u8], at: usize, v: f64) {
    bytes[at..at + 8].copy_from_slice(&v.to_le_bytes());
}

/// Applies `edit` and recomputes the checksum, as an attacker would.
fn forge(bytes: &[u8], edit: impl FnOnce(&mut Vec<u8>)) -> Vec<u8> {
    let mut b = bytes.to_vec();
    edit(&mut b);
    let end = b.len() - 8;
    let sum = fnv1a(&b[..end]);
    b[end..].copy_from_slice(&sum.to_le_bytes());
    b
}

fn serialized_state(inst: &Inst) -> Vec<u8> {
    let mut s: Fmi2FmuState = std::ptr::null_mut();
    let mut size = 0usize;
    // SAFETY: live instance, valid out-pointers, a buffer of the stated size.
    unsafe {
        assert_eq!(fmi2GetFMUstate(inst.c, &mut s), OK);
        assert_eq!(fmi2SerializedFMUstateSize(inst.c, s, &mut size), OK);
        let mut bytes = vec![0u8; size];
        assert_eq!(
            fmi2SerializeFMUstate(inst.c, s, bytes.as_mut_ptr() as *mut c_char, size),
            OK
        );
        assert_eq!(fmi2FreeFMUstate(inst.c, &mut s), OK);
        bytes
    }
}

/// Deserializes and restores `bytes`: the status of the call that refused it, or OK.
fn restore_bytes(inst: &Inst, bytes: &[u8]) -> u32 {
    let mut s: Fmi2FmuState = std::ptr::null_mut();
    // SAFETY: live instance, a buffer of the stated size, valid out-pointer.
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

/// An instance of `fx` after `steps` steps of 10 ms with fixed inputs.
fn run(fx: &Fixture, name: &str, steps: usize) -> Inst {
    let mut inst = fx.instantiate(name);
    inst.init(0.0);
    let inputs = fx.inputs.clone();
    let values: Vec<f64> = (0..inputs.len()).map(|k| 0.05 + 0.01 * k as f64).collect();
    assert_eq!(inst.set(&inputs, &values), OK);
    for k in 0..steps {
        assert_eq!(inst.step(k as f64 * 0.01, 0.01), OK, "{}", inst.log_text());
    }
    inst
}

/// Every forged buffer is refused with fmi2Error, and the instance is unchanged: it goes on
/// exactly as an untouched twin (bit for bit), and fmi2FreeInstance works.
#[test]
fn crafted_fmu_states_are_refused_and_change_nothing() {
    let fx = Fixture::new("FSMC_Heading");
    let steps = 20;
    // The outputs read last, so the buffer says they are current (flags 0).
    let mut source = run(&fx, "source", steps);
    source.get_vec(&fx.outputs);
    let genuine = serialized_state(&source);
    assert_eq!(genuine[FLAGS_AT], 0);
    let u = fx.vr("u") as usize;
    let m = model_state_at(&genuine);
    type Edit = Box<dyn Fn(&mut Vec<u8>)>;
    let set_state = |bits: u16| -> Edit {
        Box::new(move |b: &mut Vec<u8>| {
            b[STATE_AT..STATE_AT + 2].copy_from_slice(&bits.to_le_bytes())
        })
    };
    // Each forgery, what its refusal must say (one refused for another reason did not test
    // its check), and the edit.
    let forgeries: Vec<(&str, &str, Edit)> = vec![
        (
            "state Fatal",
            "not one an instance of this FMU can save",
            set_state(1 << 8),
        ),
        (
            "state StepInProgress",
            "not one an instance of this FMU can save",
            set_state(1 << 3),
        ),
        (
            "state StepFailed",
            "not one an instance of this FMU can save",
            set_state(1 << 4),
        ),
        (
            "state StepCanceled",
            "not one an instance of this FMU can save",
            set_state(1 << 5),
        ),
        (
            "Instantiated with a configured model",
            "in state Instantiated",
            set_state(1),
        ),
        (
            "last successful time apart from the time",
            "last successful time 5e-1 differs",
            Box::new(|b| put_f64(b, LAST_TIME_AT, 0.5)),
        ),
        (
            "time before the start",
            "time -1e0 in state StepComplete",
            Box::new(|b| {
                put_f64(b, TIME_AT, -1.0);
                put_f64(b, LAST_TIME_AT, -1.0);
            }),
        ),
        (
            "time NaN",
            "not finite",
            Box::new(|b| put_f64(b, TIME_AT, f64::NAN)),
        ),
        (
            "model state without a model",
            "a model state without a configured model",
            Box::new(|b| b[FLAGS_AT] |= 1),
        ),
        (
            "a forged output",
            "is not what its model state gives",
            Box::new(move |b| put_f64(b, VALUES_AT + 8 * u, 0.123)),
        ),
        (
            "u beyond u_max",
            "u = 5 lies outside [u_min, u_max]",
            Box::new(move |b| put_f64(b, m, 5.0)),
        ),
        (
            "u NaN",
            "u = NaN",
            Box::new(move |b| put_f64(b, m, f64::NAN)),
        ),
        (
            "started = 0.5",
            "started = 0.5",
            Box::new(move |b| put_f64(b, m + 16, 0.5)),
        ),
        (
            "a sample counter that is no whole number",
            "sample counter 2.05e1 is not a whole number",
            Box::new(move |b| put_f64(b, m + CLOCK_COUNTER, 20.5)),
        ),
        (
            "a sample clock flag 2",
            "sample clock flag 2 is neither 0 nor 1",
            Box::new(move |b| put_f64(b, m + CLOCK_DUE, 2.0)),
        ),
        (
            "a sample clock started long after the start time",
            "sample clock started at 1e3",
            Box::new(move |b| put_f64(b, m + CLOCK_START, 1000.0)),
        ),
        (
            "a sample clock started a sample period early",
            "sample clock started at -1e-2",
            Box::new(move |b| put_f64(b, m + CLOCK_START, -0.01)),
        ),
        (
            "a sample counter that does not belong to the time",
            "sample counter 3 (next sample",
            Box::new(move |b| put_f64(b, m + CLOCK_COUNTER, 3.0)),
        ),
        (
            "the sample due at the time marked not due",
            "due: false) does not belong to time",
            Box::new(move |b| put_f64(b, m + CLOCK_DUE, 0.0)),
        ),
        (
            "a held output NaN",
            "a held output is NaN",
            Box::new(move |b| put_f64(b, m + HELD_U, f64::NAN)),
        ),
        (
            "C with C*B = 0",
            "C*B = 0",
            Box::new(move |b| {
                for name in ["C[1]", "C[2]", "C[3]"] {
                    put_f64(b, VALUES_AT + 8 * fx_vr_static(name), 0.0);
                }
            }),
        ),
        (
            "law = 7",
            ") = 7 is not a value of type Integer",
            Box::new(|b| put_f64(b, VALUES_AT + 8 * fx_vr_static("law"), 7.0)),
        ),
        (
            "u0 outside the limits",
            "u0 = 3 lies outside the actuator limits",
            Box::new(|b| put_f64(b, VALUES_AT + 8 * fx_vr_static("u0"), 3.0)),
        ),
    ];
    let outputs = fx.outputs.clone();
    for (what, reason, edit) in &forgeries {
        let forged = forge(&genuine, |b| edit(b));
        let mut target = run(&fx, "target", steps / 2);
        let mut twin = run(&fx, "twin", steps / 2);
        let status = restore_bytes(&target, &forged);
        assert_eq!(status, ERROR, "{what}: accepted: {}", target.log_text());
        assert!(
            target.last_log().contains(reason),
            "{what}: refused for another reason than \"{reason}\": {}",
            target.last_log()
        );
        assert_eq!(target.get_vec(&outputs), twin.get_vec(&outputs), "{what}");
        for k in steps / 2..steps / 2 + 5 {
            let t = k as f64 * 0.01;
            assert_eq!(target.step(t, 0.01), OK, "{what}: {}", target.log_text());
            assert_eq!(twin.step(t, 0.01), OK);
            let (a, b) = (target.get_vec(&outputs), twin.get_vec(&outputs));
            assert!(
                a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()),
                "{what}: {a:?} vs {b:?}"
            );
        }
    }
    // The genuine buffer is accepted, and the restored controller goes on with its own clock:
    // a host step of 0.5 s is 50 samples of 10 ms (the estimator's limit is a design check,
    // not a judgement of the host's step).
    let mut target = run(&fx, "target", 0);
    assert_eq!(
        restore_bytes(&target, &genuine),
        OK,
        "{}",
        target.log_text()
    );
    let t = steps as f64 * 0.01;
    assert_eq!(target.step(t, 0.5), OK, "{}", target.log_text());
}

/// A sample clock whose flag does not fit the time is refused by the clock's own check, also
/// when no output read pins the flag (the outputs stale, so the layer recomputes them).
#[test]
fn a_sample_clock_flag_that_does_not_fit_the_time_is_refused() {
    let fx = Fixture::new("FSMC_Heading");
    // Steps of the sample period: after each, the next sample is due at its end.
    let source = run(&fx, "source", 20);
    let genuine = serialized_state(&source);
    assert_ne!(genuine[FLAGS_AT], 0, "the outputs are stale");
    let m = model_state_at(&genuine);
    let target = run(&fx, "target", 0);
    assert_eq!(
        restore_bytes(&target, &genuine),
        OK,
        "{}",
        target.log_text()
    );
    let forged = forge(&genuine, |b| put_f64(b, m + CLOCK_DUE, 0.0));
    let target = run(&fx, "target", 0);
    assert_eq!(restore_bytes(&target, &forged), ERROR);
    assert!(
        target.last_log().contains("does not belong to time"),
        "{}",
        target.log_text()
    );
}

/// Value references of FSMC_Heading by name (for the closures above).
fn fx_vr_static(name: &str) -> usize {
    thread_local! {
        static FX: Fixture = Fixture::new("FSMC_Heading");
    }
    FX.with(|fx| fx.vr(name) as usize)
}

/// A step at finite inputs whose result is not finite is refused (fmi2Error, the reason) and
/// leaves the model state as before: the controller at x = 1e308 (its omega overflows, which
/// the actuator clamp would hide behind a finite u), the unstable Plant over 700 s (x grows
/// past 1e308 to inf and NaN). The state saved afterwards is finite, so a fresh instance
/// restores it.
#[test]
fn a_step_that_overflows_is_refused_and_rolled_back() {
    let fsmc = Fixture::new("FSMC");
    let mut inst = fsmc.instantiate("overflow");
    inst.init(0.0);
    assert_eq!(inst.set(&[fsmc.vr("x[1]")], &[1e308]), OK);
    let status = inst.step(0.0, 1e-3);
    assert_refused(
        &inst,
        status,
        &["fmi2DoStep", "not finite", "nothing changed"],
    );

    let plant = Fixture::new("Plant");
    let mut inst = plant.instantiate("overflow");
    inst.init(0.0);
    // e^{2·700} overflows: the exact step's terms are refused before x is touched.
    let status = inst.step(0.0, 700.0);
    assert_refused(
        &inst,
        status,
        &[
            "fmi2DoStep",
            "700 s",
            "not finite",
            "shorter communication step",
        ],
    );
    // Finite terms (e^{2·10} ≈ 4.9e8) on x0 = 1e300: x leaves the range in the step.
    let mut inst = plant.instantiate("overflow x");
    assert_eq!(inst.set(&[plant.vr("x0[1]")], &[1e300]), OK);
    inst.init(0.0);
    let status = inst.step(0.0, 10.0);
    assert_refused(&inst, status, &["fmi2DoStep", "x[1] became", "as before"]);
    let saved = serialized_state(&inst);
    let fresh = plant.instantiate("fresh");
    assert_eq!(restore_bytes(&fresh, &saved), OK, "{}", fresh.log_text());
}
