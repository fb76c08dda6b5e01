//! The FMI 2.0 Co-Simulation state machine, exhaustively: every one of the 34 functions in
//! every state this FMU can be in, through the `extern "C"` entry points, against the table of
//! the FMI 2.0.4 standard (section 4.2.4, "State Machine of Calling Sequence from Master to
//! Slave"), written out here independently of `Function::allowed_states`.
//!
//! States covered: Instantiated, InitializationMode, StepComplete, Terminated, Error.
//! StepInProgress, StepFailed and StepCanceled are only entered by an FMU whose fmi2DoStep
//! returns fmi2Pending or fmi2Discard; ours completes every step synchronously
//! (canRunAsynchronuously = false) and never discards, so they are unreachable through the API.
//! Fatal is not reachable either, by design: the standard reserves fmi2Fatal for "the model
//! computations are irreparably corrupted for all FMU instances"; this FMU has no state shared
//! between instances, and a panic inside one instance is caught at the C boundary and puts that
//! instance in Error, from which fmi2Reset rebuilds everything (see `panic_free_error_recovery`).

mod common;

use common::fmu::*;
use common::*;
use std::ffi::{CStr, c_char};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum S {
    Instantiated,
    Init,
    StepComplete,
    Terminated,
    Error,
}

const STATES: [S; 5] = [
    S::Instantiated,
    S::Init,
    S::StepComplete,
    S::Terminated,
    S::Error,
];

impl S {
    fn name(self) -> &'static str {
        match self {
            S::Instantiated => "Instantiated",
            S::Init => "InitializationMode",
            S::StepComplete => "StepComplete",
            S::Terminated => "Terminated",
            S::Error => "Error",
        }
    }
}

/// The standard's table, for the five reachable states (I N C T E).
/// Each row: function, states where the call is allowed.
fn allowed(f: &str) -> &'static [S] {
    use S::*;
    const ALL: &[S] = &[Instantiated, Init, StepComplete, Terminated, Error];
    const GET: &[S] = &[Init, StepComplete, Terminated, Error];
    const SET: &[S] = &[Instantiated, Init, StepComplete];
    match f {
        "fmi2GetTypesPlatform" | "fmi2GetVersion" => ALL,
        "fmi2SetDebugLogging" | "fmi2FreeInstance" | "fmi2Reset" => ALL,
        "fmi2SetupExperiment" | "fmi2EnterInitializationMode" => &[Instantiated],
        "fmi2ExitInitializationMode" => &[Init],
        "fmi2Terminate" => &[StepComplete],
        "fmi2GetReal" | "fmi2GetInteger" | "fmi2GetBoolean" | "fmi2GetString" => GET,
        "fmi2SetReal" | "fmi2SetInteger" | "fmi2SetBoolean" | "fmi2SetString" => SET,
        "fmi2GetFMUstate"
        | "fmi2SetFMUstate"
        | "fmi2FreeFMUstate"
        | "fmi2SerializedFMUstateSize"
        | "fmi2SerializeFMUstate"
        | "fmi2DeSerializeFMUstate" => ALL,
        "fmi2GetDirectionalDerivative" => GET,
        "fmi2SetRealInputDerivatives" => SET,
        "fmi2GetRealOutputDerivatives" => &[StepComplete, Terminated, Error],
        "fmi2DoStep" => &[StepComplete],
        "fmi2CancelStep" => &[],
        "fmi2GetStatus"
        | "fmi2GetRealStatus"
        | "fmi2GetIntegerStatus"
        | "fmi2GetBooleanStatus"
        | "fmi2GetStringStatus" => &[StepComplete, Terminated],
        other => panic!("no table row for {other}"),
    }
}

/// The 34 functions of fmi2Functions.h that a Co-Simulation FMU exports.
const FUNCTIONS: [&str; 34] = [
    "fmi2GetTypesPlatform",
    "fmi2GetVersion",
    "fmi2SetDebugLogging",
    "fmi2Instantiate",
    "fmi2FreeInstance",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2Terminate",
    "fmi2Reset",
    "fmi2GetReal",
    "fmi2GetInteger",
    "fmi2GetBoolean",
    "fmi2GetString",
    "fmi2SetReal",
    "fmi2SetInteger",
    "fmi2SetBoolean",
    "fmi2SetString",
    "fmi2GetFMUstate",
    "fmi2SetFMUstate",
    "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize",
    "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative",
    "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives",
    "fmi2DoStep",
    "fmi2CancelStep",
    "fmi2GetStatus",
    "fmi2GetRealStatus",
    "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus",
    "fmi2GetStringStatus",
];

/// An instance driven into `state`, with an FMU state taken right after instantiation.
struct InState {
    inst: Inst,
    saved: Fmi2FmuState,
    /// A serialized form of `saved`.
    bytes: Vec<u8>,
}

fn drive(fx: &Fixture, state: S) -> InState {
    let mut inst = fx.instantiate("table");
    let mut saved: Fmi2FmuState = std::ptr::null_mut();
    // SAFETY: live instance, valid out-pointers and buffers.
    let bytes = unsafe {
        assert_eq!(
            fmi2GetFMUstate(inst.c, &mut saved),
            OK,
            "{}",
            inst.log_text()
        );
        let mut size = 0usize;
        assert_eq!(fmi2SerializedFMUstateSize(inst.c, saved, &mut size), OK);
        let mut bytes = vec![0u8; size];
        assert_eq!(
            fmi2SerializeFMUstate(inst.c, saved, bytes.as_mut_ptr() as *mut c_char, size),
            OK
        );
        bytes
    };
    match state {
        S::Instantiated => {}
        S::Init => {
            assert_eq!(inst.setup(0.0), OK);
            assert_eq!(inst.enter(), OK);
        }
        S::StepComplete => inst.init(0.0),
        S::Terminated => {
            inst.init(0.0);
            assert_eq!(inst.terminate(), OK);
        }
        S::Error => {
            inst.init(0.0);
            // An illegal call: a step at the wrong communication point.
            assert_eq!(inst.step(5.0, 1e-3), ERROR);
        }
    }
    assert_eq!(
        inst.probe_state_keep(fx),
        state.name(),
        "driving to {state:?}"
    );
    inst.clear_log();
    InState { inst, saved, bytes }
}

trait ProbeKeep {
    fn probe_state_keep(&mut self, fx: &Fixture) -> String;
}

impl ProbeKeep for Inst {
    /// Reads the state without disturbing it: through an FMU state saved and restored around
    /// the probe (the probe itself moves the instance to Error).
    fn probe_state_keep(&mut self, _fx: &Fixture) -> String {
        let mut s: Fmi2FmuState = std::ptr::null_mut();
        // SAFETY: live instance, valid out-pointer.
        unsafe {
            assert_eq!(fmi2GetFMUstate(self.c, &mut s), OK, "{}", self.log_text());
        }
        let state = self.probe_state();
        // SAFETY: `s` is this instance's FMU state.
        unsafe {
            assert_eq!(fmi2SetFMUstate(self.c, s), OK, "{}", self.log_text());
            assert_eq!(fmi2FreeFMUstate(self.c, &mut s), OK);
        }
        assert!(s.is_null(), "fmi2FreeFMUstate sets the pointer to NULL");
        state
    }
}

/// Calls `f` with valid arguments; the status (None for the void functions).
fn call(fx: &Fixture, st: &mut InState, f: &str) -> Option<u32> {
    let c = st.inst.c;
    let x1 = fx.vr("x[1]");
    let u = fx.vr("u");
    let mut real = [0.0f64; 1];
    let mut int = [0i32; 1];
    let mut status_out = 0u32;
    let no_vr: [u32; 0] = [];
    // SAFETY: every pointer is valid for the call as the standard requires.
    unsafe {
        Some(match f {
            "fmi2GetTypesPlatform" => {
                assert_eq!(CStr::from_ptr(fmi2GetTypesPlatform()), c"default");
                return None;
            }
            "fmi2GetVersion" => {
                assert_eq!(CStr::from_ptr(fmi2GetVersion()), c"2.0");
                return None;
            }
            "fmi2Instantiate" => {
                // Always allowed (it creates another instance): checked in its own tests.
                return None;
            }
            "fmi2FreeInstance" => {
                // Checked separately (it ends the instance).
                return None;
            }
            "fmi2SetDebugLogging" => fmi2SetDebugLogging(c, FMI2_TRUE, 0, std::ptr::null()),
            "fmi2SetupExperiment" => fmi2SetupExperiment(c, FMI2_FALSE, 0.0, 0.0, FMI2_FALSE, 0.0),
            "fmi2EnterInitializationMode" => fmi2EnterInitializationMode(c),
            "fmi2ExitInitializationMode" => fmi2ExitInitializationMode(c),
            "fmi2Terminate" => fmi2Terminate(c),
            "fmi2Reset" => fmi2Reset(c),
            "fmi2GetReal" => fmi2GetReal(c, &u, 1, real.as_mut_ptr()),
            "fmi2GetInteger" => fmi2GetInteger(c, no_vr.as_ptr(), 0, int.as_mut_ptr()),
            "fmi2GetBoolean" => fmi2GetBoolean(c, no_vr.as_ptr(), 0, int.as_mut_ptr()),
            "fmi2GetString" => {
                let mut s: [Fmi2String; 1] = [std::ptr::null()];
                fmi2GetString(c, no_vr.as_ptr(), 0, s.as_mut_ptr())
            }
            "fmi2SetReal" => fmi2SetReal(c, &x1, 1, [0.5].as_ptr()),
            "fmi2SetInteger" => fmi2SetInteger(c, no_vr.as_ptr(), 0, int.as_ptr()),
            "fmi2SetBoolean" => fmi2SetBoolean(c, no_vr.as_ptr(), 0, int.as_ptr()),
            "fmi2SetString" => fmi2SetString(c, no_vr.as_ptr(), 0, std::ptr::null()),
            "fmi2GetFMUstate" => {
                let mut s: Fmi2FmuState = std::ptr::null_mut();
                let status = fmi2GetFMUstate(c, &mut s);
                if status == OK {
                    assert!(!s.is_null());
                    assert_eq!(fmi2FreeFMUstate(c, &mut s), OK);
                }
                status
            }
            "fmi2SetFMUstate" => fmi2SetFMUstate(c, st.saved),
            "fmi2FreeFMUstate" => {
                let status = fmi2FreeFMUstate(c, &mut st.saved);
                if status == OK {
                    assert!(st.saved.is_null());
                }
                status
            }
            "fmi2SerializedFMUstateSize" => {
                let mut size = 0usize;
                let status = fmi2SerializedFMUstateSize(c, st.saved, &mut size);
                if status == OK {
                    assert_eq!(size, st.bytes.len());
                }
                status
            }
            "fmi2SerializeFMUstate" => {
                let mut buf = vec![0u8; st.bytes.len()];
                let status =
                    fmi2SerializeFMUstate(c, st.saved, buf.as_mut_ptr() as *mut c_char, buf.len());
                if status == OK {
                    assert_eq!(buf, st.bytes);
                }
                status
            }
            "fmi2DeSerializeFMUstate" => {
                let mut s: Fmi2FmuState = std::ptr::null_mut();
                let status = fmi2DeSerializeFMUstate(
                    c,
                    st.bytes.as_ptr() as *const c_char,
                    st.bytes.len(),
                    &mut s,
                );
                if status == OK {
                    assert_eq!(fmi2FreeFMUstate(c, &mut s), OK);
                }
                status
            }
            "fmi2GetDirectionalDerivative" => {
                fmi2GetDirectionalDerivative(c, &u, 1, &x1, 1, [1.0].as_ptr(), real.as_mut_ptr())
            }
            "fmi2SetRealInputDerivatives" => {
                fmi2SetRealInputDerivatives(c, &x1, 1, [1].as_ptr(), [0.0].as_ptr())
            }
            "fmi2GetRealOutputDerivatives" => {
                fmi2GetRealOutputDerivatives(c, &u, 1, [1].as_ptr(), real.as_mut_ptr())
            }
            "fmi2DoStep" => fmi2DoStep(c, 0.0, 1e-3, FMI2_TRUE),
            "fmi2CancelStep" => fmi2CancelStep(c),
            "fmi2GetStatus" => fmi2GetStatus(c, 0, &mut status_out),
            "fmi2GetRealStatus" => fmi2GetRealStatus(c, 2, real.as_mut_ptr()),
            "fmi2GetIntegerStatus" => fmi2GetIntegerStatus(c, 0, int.as_mut_ptr()),
            "fmi2GetBooleanStatus" => fmi2GetBooleanStatus(c, 3, int.as_mut_ptr()),
            "fmi2GetStringStatus" => {
                let mut s: Fmi2String = std::ptr::null();
                fmi2GetStringStatus(c, 0, &mut s)
            }
            other => panic!("unknown function {other}"),
        })
    }
}

/// What a legal call returns, and the state it leaves (None: state unchanged).
fn legal_outcome(f: &str, from: S) -> (u32, Option<S>) {
    match f {
        "fmi2SetupExperiment" | "fmi2SetDebugLogging" => (OK, None),
        "fmi2EnterInitializationMode" => (OK, Some(S::Init)),
        "fmi2ExitInitializationMode" => (OK, Some(S::StepComplete)),
        "fmi2Terminate" => (OK, Some(S::Terminated)),
        "fmi2Reset" => (OK, Some(S::Instantiated)),
        // The FMU state saved right after instantiation: restoring it goes back there.
        "fmi2SetFMUstate" => (OK, Some(S::Instantiated)),
        // Capability flags false (providesDirectionalDerivative, canInterpolateInputs,
        // maxOutputDerivativeOrder = 0): fmi2Error with a "not supported" message.
        "fmi2GetDirectionalDerivative"
        | "fmi2SetRealInputDerivatives"
        | "fmi2GetRealOutputDerivatives" => (ERROR, Some(S::Error)),
        // fmi2Discard: "the slave is not able to return the required status information".
        "fmi2GetStatus" | "fmi2GetIntegerStatus" | "fmi2GetStringStatus" => (DISCARD, None),
        // fmi2LastSuccessfulTime and fmi2Terminated have values.
        "fmi2GetRealStatus" | "fmi2GetBooleanStatus" => (OK, None),
        "fmi2DoStep" if from == S::StepComplete => (OK, None),
        _ => (OK, None),
    }
}

#[test]
fn every_function_in_every_state() {
    let fx = Fixture::new("FSMC");
    let mut checked = 0;
    for f in FUNCTIONS {
        for state in STATES {
            let mut st = drive(&fx, state);
            let Some(status) = call(&fx, &mut st, f) else {
                continue;
            };
            checked += 1;
            let log = st.inst.log_text();
            let legal = allowed(f).contains(&state);
            let after = st.inst.probe_state_keep(&fx);
            if legal {
                let (expected, next) = legal_outcome(f, state);
                assert_eq!(status, expected, "{f} in {state:?}: {log}");
                if expected == ERROR {
                    assert!(
                        log.contains(&format!("{f}: not supported")),
                        "{f} in {state:?}: {log}"
                    );
                }
                assert_eq!(
                    after,
                    next.unwrap_or(state).name(),
                    "{f} in {state:?}: {log}"
                );
            } else {
                assert_eq!(status, ERROR, "{f} is illegal in {state:?}: {log}");
                let expected = format!("{f}: illegal call in state {}", state.name());
                assert!(log.contains(&expected), "{f} in {state:?}: {log:?}");
                assert_eq!(after, "Error", "{f} in {state:?}");
                // After fmi2Error: fmi2Reset works and brings the instance back.
                assert_eq!(st.inst.reset(), OK, "{}", st.inst.log_text());
                assert_eq!(st.inst.probe_state_keep(&fx), "Instantiated");
                st.inst.init(0.0);
            }
            // SAFETY: live instance; `saved` is its FMU state or NULL (freed above).
            unsafe {
                assert_eq!(fmi2FreeFMUstate(st.inst.c, &mut st.saved), OK);
            }
            // fmi2FreeInstance works in every state (Drop of `st.inst`).
        }
    }
    assert_eq!(checked, 30 * STATES.len());
}

#[test]
fn free_instance_in_every_state() {
    let fx = Fixture::new("FSMC");
    for state in STATES {
        let st = drive(&fx, state);
        // An FMU state left allocated is freed with the instance (valgrind sees no leak).
        drop(st.inst);
    }
    // SAFETY: NULL is ignored.
    unsafe { fmi2FreeInstance(std::ptr::null_mut()) };
}

/// Every function with a NULL component: fmi2Error (or nothing, for the void one), no crash.
#[test]
fn null_component() {
    let n = std::ptr::null_mut();
    let mut real = [0.0];
    let mut int = [0];
    let mut s: Fmi2FmuState = std::ptr::null_mut();
    let mut size = 0usize;
    let vr = [0u32];
    // SAFETY: the FMU must check the component before touching anything else.
    unsafe {
        fmi2FreeInstance(n);
        let statuses = [
            fmi2SetDebugLogging(n, 1, 0, std::ptr::null()),
            fmi2SetupExperiment(n, 0, 0.0, 0.0, 0, 0.0),
            fmi2EnterInitializationMode(n),
            fmi2ExitInitializationMode(n),
            fmi2Terminate(n),
            fmi2Reset(n),
            fmi2GetReal(n, vr.as_ptr(), 1, real.as_mut_ptr()),
            fmi2GetInteger(n, vr.as_ptr(), 1, int.as_mut_ptr()),
            fmi2GetBoolean(n, vr.as_ptr(), 1, int.as_mut_ptr()),
            fmi2GetString(n, vr.as_ptr(), 1, std::ptr::null_mut()),
            fmi2SetReal(n, vr.as_ptr(), 1, real.as_ptr()),
            fmi2SetInteger(n, vr.as_ptr(), 1, int.as_ptr()),
            fmi2SetBoolean(n, vr.as_ptr(), 1, int.as_ptr()),
            fmi2SetString(n, vr.as_ptr(), 1, std::ptr::null()),
            fmi2GetFMUstate(n, &mut s),
            fmi2SetFMUstate(n, s),
            fmi2FreeFMUstate(n, &mut s),
            fmi2SerializedFMUstateSize(n, s, &mut size),
            fmi2SerializeFMUstate(n, s, std::ptr::null_mut(), 0),
            fmi2DeSerializeFMUstate(n, std::ptr::null(), 0, &mut s),
            fmi2GetDirectionalDerivative(
                n,
                vr.as_ptr(),
                1,
                vr.as_ptr(),
                1,
                real.as_ptr(),
                real.as_mut_ptr(),
            ),
            fmi2SetRealInputDerivatives(n, vr.as_ptr(), 1, int.as_ptr(), real.as_ptr()),
            fmi2GetRealOutputDerivatives(n, vr.as_ptr(), 1, int.as_ptr(), real.as_mut_ptr()),
            fmi2DoStep(n, 0.0, 1e-3, 1),
            fmi2CancelStep(n),
            fmi2GetStatus(n, 0, &mut 0u32),
            fmi2GetRealStatus(n, 2, &mut real[0]),
            fmi2GetIntegerStatus(n, 0, &mut int[0]),
            fmi2GetBooleanStatus(n, 3, &mut int[0]),
            fmi2GetStringStatus(n, 0, std::ptr::null_mut()),
        ];
        assert!(statuses.iter().all(|&s| s == ERROR), "{statuses:?}");
    }
}

/// Reset after an error really resets: the run after it equals a run of a fresh instance.
#[test]
fn panic_free_error_recovery() {
    let fsmc = Fixture::new("FSMC");
    let plant = Fixture::new("Plant");
    let h = 1e-3;
    let clean = Loop::new(&fsmc, &plant).run(0, 200, h);
    let mut lp = Loop::new(&fsmc, &plant);
    lp.run(0, 100, h);
    // Provoke errors in both: wrong communication point, then an illegal call.
    assert_eq!(lp.ctrl.step(3.0, h), ERROR);
    assert_eq!(lp.plant.step(0.0, -h), ERROR);
    assert!(lp.ctrl.last_log().contains("does not match the FMU's time"));
    assert!(lp.plant.last_log().contains("must be positive"));
    for inst in [&mut lp.ctrl, &mut lp.plant] {
        assert_eq!(inst.reset(), OK);
        inst.init(0.0);
    }
    let again = lp.run(0, 200, h);
    assert_bit_identical(&clean, &again, "after reset");
}
