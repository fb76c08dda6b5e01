//! The FMI 3.0 Co-Simulation layer through its `extern "C"` functions, as a C host calls them
//! (emitted into this test by the same macro line as crates/fmu emits them into libfsmc.so):
//!
//! * the state machine exhaustively: every one of the 75 functions in every state this FMU can
//!   be in (Instantiated, InitializationMode, StepMode, Terminated after fmi3Terminate and
//!   Terminated after an fmi3Error), against the table of the FMI 3.0 standard written out
//!   here independently of `Function3::allowed_states` (EventMode, the configuration modes and
//!   IntermediateUpdateMode are unreachable: no clocks, no structural parameters, no
//!   intermediate update); the state after each call is probed;
//! * bad input: NULL and foreign instances, unknown and inner value references, nValues that
//!   do not count the values, NaN, the enumeration out of its items, NULL arrays and outputs;
//! * FMU states: round trips, every corrupted byte, truncated and foreign buffers, freed
//!   pointers, the way back after an error;
//! * random call sequences (proptest) against a shadow of the standard's state machine;
//! * no allocation in the loop of a host (set, step, get, the enumeration), as in 2.0.

mod common;
#[path = "common/counting_alloc.rs"]
mod counting_alloc;

use common::{ERROR, Fixture, OK};
use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};
use std::ffi::{CStr, CString, c_char, c_void};
use std::ptr::{null, null_mut};
use std::sync::Mutex;

fsmc_fmi_slave::export_fmu3!(fsmc::models::AnyModel, fsmc::models::create_model);

type Log = Mutex<Vec<String>>;

unsafe extern "C" fn logger(
    env: *mut c_void,
    _status: u32,
    _category: *const c_char,
    message: *const c_char,
) {
    // SAFETY: env is the test's Log; message a NUL-terminated string from the FMU.
    let log = unsafe { &*(env as *const Log) };
    let text = unsafe { CStr::from_ptr(message) }
        .to_string_lossy()
        .into_owned();
    log.lock().unwrap().push(text);
}

/// One FMI 3.0 instance with its log.
struct Inst {
    c: *mut c_void,
    log: Box<Log>,
}

/// The array form's value references of FSMC (n = 2), read from the FMI 3.0 view of its table.
struct Vrs {
    u: u32,
    outputs: Vec<u32>,
    x: u32,
    lambda: u32,
    law: u32,
    time: u32,
}

fn vrs(fx: &Fixture) -> Vrs {
    // In the array form an array has the value reference of its first element, time comes
    // last: the same numbers as the 2.0 names' (checked against the XML in the export tests).
    Vrs {
        u: fx.vr("u"),
        outputs: ["u", "omega", "sigma_hat", "d_hat"]
            .map(|n| fx.vr(n))
            .to_vec(),
        x: fx.vr("x[1]"),
        lambda: fx.vr("lambda"),
        law: fx.vr("law"),
        time: fx.names.len() as u32,
    }
}

impl Inst {
    fn with_token(fx: &Fixture, token: &str) -> Result<Inst, String> {
        let log: Box<Log> = Box::default();
        let name = CString::new("fsmc3").unwrap();
        let token = CString::new(token).unwrap();
        let resources = CString::new(fx.resources.display().to_string()).unwrap();
        // SAFETY: valid strings, the log outlives the instance.
        let c = unsafe {
            fmi3InstantiateCoSimulation(
                name.as_ptr(),
                token.as_ptr(),
                resources.as_ptr(),
                false,
                false,
                false,
                false,
                null(),
                0,
                &*log as *const Log as *mut c_void,
                Some(logger),
                None,
            )
        };
        if c.is_null() {
            Err(log.lock().unwrap().join("\n"))
        } else {
            Ok(Inst { c, log })
        }
    }

    fn new(fx: &Fixture) -> Inst {
        Inst::with_token(fx, &fx.guid).unwrap_or_else(|e| panic!("instantiate: {e}"))
    }

    fn last_log(&self) -> String {
        self.log.lock().unwrap().last().cloned().unwrap_or_default()
    }

    fn enter(&mut self) -> u32 {
        unsafe { fmi3EnterInitializationMode(self.c, false, 0.0, 0.0, false, 0.0) }
    }
    fn exit(&mut self) -> u32 {
        unsafe { fmi3ExitInitializationMode(self.c) }
    }
    fn get(&mut self, vrs: &[u32], out: &mut [f64]) -> u32 {
        unsafe { fmi3GetFloat64(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), out.len()) }
    }
    fn set(&mut self, vrs: &[u32], values: &[f64]) -> u32 {
        unsafe {
            fmi3SetFloat64(
                self.c,
                vrs.as_ptr(),
                vrs.len(),
                values.as_ptr(),
                values.len(),
            )
        }
    }
    fn step(&mut self, t: f64, h: f64) -> (u32, [bool; 3], f64) {
        let (mut a, mut b, mut e, mut last) = (true, true, true, f64::NAN);
        let s = unsafe { fmi3DoStep(self.c, t, h, true, &mut a, &mut b, &mut e, &mut last) };
        (s, [a, b, e], last)
    }
    fn time(&mut self, vrs: &Vrs) -> f64 {
        let mut t = [f64::NAN];
        assert_eq!(self.get(&[vrs.time], &mut t), OK, "{}", self.last_log());
        t[0]
    }
}

impl Drop for Inst {
    fn drop(&mut self) {
        // SAFETY: ours; NULL after a FreeInstance test.
        unsafe { fmi3FreeInstance(self.c) }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum S {
    Instantiated,
    Init,
    Step,
    /// Terminated by fmi3Terminate.
    Terminated,
    /// Terminated because a call returned fmi3Error.
    Failed,
}

const STATES: [S; 5] = [S::Instantiated, S::Init, S::Step, S::Terminated, S::Failed];

/// An instance in state `s`, at t = 0.001 in Step Mode.
fn in_state(fx: &Fixture, s: S) -> Inst {
    let mut i = Inst::new(fx);
    if s == S::Instantiated {
        return i;
    }
    assert_eq!(i.enter(), OK);
    if s == S::Init {
        return i;
    }
    assert_eq!(i.exit(), OK, "{}", i.last_log());
    assert_eq!(i.step(0.0, 1e-3).0, OK);
    match s {
        S::Terminated => assert_eq!(unsafe { fmi3Terminate(i.c) }, OK),
        S::Failed => assert_eq!(i.step(5.0, 1e-3).0, ERROR, "a wrong communication point"),
        _ => {}
    }
    i
}

/// The standard's table for the reachable states (FMI 3.0.1, common state machine and the
/// Co-Simulation one; Terminated counts for both kinds of S::Terminated / S::Failed), and
/// whether this FMU implements the function (its capability flags): an allowed call of an
/// unimplemented function is fmi3Error too, but with "not supported" instead of "illegal call".
fn allowed(f: &str) -> (&'static [S], bool) {
    use S::*;
    const ALL: &[S] = &[Instantiated, Init, Step, Terminated, Failed];
    const NONE: &[S] = &[];
    match f {
        "fmi3SetDebugLogging" | "fmi3Reset" => (ALL, true),
        "fmi3GetFMUState"
        | "fmi3SetFMUState"
        | "fmi3FreeFMUState"
        | "fmi3SerializedFMUStateSize"
        | "fmi3SerializeFMUState"
        | "fmi3DeserializeFMUState" => (ALL, true),
        "fmi3EnterInitializationMode" => (&[Instantiated], true),
        "fmi3ExitInitializationMode" => (&[Init], true),
        "fmi3Terminate" => (&[Step], true),
        "fmi3DoStep" => (&[Step], true),
        _ if f.starts_with("fmi3Get") && TYPES.iter().any(|t| f == format!("fmi3Get{t}")) => {
            (ALL, true)
        }
        _ if f.starts_with("fmi3Set") && TYPES.iter().any(|t| f == format!("fmi3Set{t}")) => {
            (&[Instantiated, Init, Step], true)
        }
        // Allowed in reachable states, but this FMU does not provide them.
        "fmi3GetNumberOfVariableDependencies" | "fmi3GetVariableDependencies" => (ALL, false),
        "fmi3GetDirectionalDerivative" | "fmi3GetAdjointDerivative" => {
            (&[Init, Step, Terminated, Failed], false)
        }
        "fmi3EnterConfigurationMode" => (&[Instantiated, Step], false),
        "fmi3GetIntervalDecimal"
        | "fmi3GetIntervalFraction"
        | "fmi3GetShiftDecimal"
        | "fmi3GetShiftFraction"
        | "fmi3SetIntervalDecimal"
        | "fmi3SetIntervalFraction"
        | "fmi3SetShiftDecimal"
        | "fmi3SetShiftFraction" => (&[Init], false),
        "fmi3GetOutputDerivatives" => (&[Step, Terminated, Failed], false),
        "fmi3EnterEventMode" => (&[Step], false),
        // Event Mode, configuration modes, Model Exchange, Scheduled Execution: never here.
        "fmi3GetClock"
        | "fmi3SetClock"
        | "fmi3ExitConfigurationMode"
        | "fmi3EvaluateDiscreteStates"
        | "fmi3UpdateDiscreteStates"
        | "fmi3EnterStepMode"
        | "fmi3EnterContinuousTimeMode"
        | "fmi3CompletedIntegratorStep"
        | "fmi3SetTime"
        | "fmi3SetContinuousStates"
        | "fmi3GetContinuousStateDerivatives"
        | "fmi3GetEventIndicators"
        | "fmi3GetContinuousStates"
        | "fmi3GetNominalsOfContinuousStates"
        | "fmi3GetNumberOfEventIndicators"
        | "fmi3GetNumberOfContinuousStates"
        | "fmi3ActivateModelPartition" => (NONE, false),
        other => panic!("no row for {other}"),
    }
}

const TYPES: [&str; 13] = [
    "Float32", "Float64", "Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32", "Int64", "UInt64",
    "Boolean", "String", "Binary",
];

/// Calls `f` on `i` with valid arguments (typed Get/Set with no value references: the state
/// machine alone decides).
fn call(i: &mut Inst, f: &str, vr: &Vrs) -> u32 {
    let c = i.c;
    let (mut b1, mut b2, mut b3, mut b4, mut b5) = (false, false, false, false, false);
    let (mut d, mut n) = (0.0f64, 0usize);
    let mut u = [0u64; 1];
    let mut q = [0u32; 1];
    let mut dv = [0.0f64; 1];
    let one = [vr.u];
    // SAFETY: every pointer is valid for the length passed.
    unsafe {
        macro_rules! typed {
            ($get:ident, $set:ident, $t:ty) => {{
                let mut out: [$t; 1] = [Default::default()];
                if f.starts_with("fmi3Get") {
                    $get(c, null(), 0, out.as_mut_ptr(), 0)
                } else {
                    $set(c, null(), 0, out.as_ptr(), 0)
                }
            }};
        }
        match f {
            "fmi3SetDebugLogging" => fmi3SetDebugLogging(c, true, 0, null()),
            "fmi3EnterInitializationMode" => {
                fmi3EnterInitializationMode(c, false, 0.0, 0.0, true, 10.0)
            }
            "fmi3ExitInitializationMode" => fmi3ExitInitializationMode(c),
            "fmi3EnterEventMode" => fmi3EnterEventMode(c),
            "fmi3Terminate" => fmi3Terminate(c),
            "fmi3Reset" => fmi3Reset(c),
            "fmi3GetFloat32" | "fmi3SetFloat32" => typed!(fmi3GetFloat32, fmi3SetFloat32, f32),
            "fmi3GetFloat64" | "fmi3SetFloat64" => typed!(fmi3GetFloat64, fmi3SetFloat64, f64),
            "fmi3GetInt8" | "fmi3SetInt8" => typed!(fmi3GetInt8, fmi3SetInt8, i8),
            "fmi3GetUInt8" | "fmi3SetUInt8" => typed!(fmi3GetUInt8, fmi3SetUInt8, u8),
            "fmi3GetInt16" | "fmi3SetInt16" => typed!(fmi3GetInt16, fmi3SetInt16, i16),
            "fmi3GetUInt16" | "fmi3SetUInt16" => typed!(fmi3GetUInt16, fmi3SetUInt16, u16),
            "fmi3GetInt32" | "fmi3SetInt32" => typed!(fmi3GetInt32, fmi3SetInt32, i32),
            "fmi3GetUInt32" | "fmi3SetUInt32" => typed!(fmi3GetUInt32, fmi3SetUInt32, u32),
            "fmi3GetInt64" | "fmi3SetInt64" => typed!(fmi3GetInt64, fmi3SetInt64, i64),
            "fmi3GetUInt64" | "fmi3SetUInt64" => typed!(fmi3GetUInt64, fmi3SetUInt64, u64),
            "fmi3GetBoolean" | "fmi3SetBoolean" => typed!(fmi3GetBoolean, fmi3SetBoolean, bool),
            "fmi3GetString" => fmi3GetString(c, null(), 0, [null(); 1].as_mut_ptr(), 0),
            "fmi3SetString" => fmi3SetString(c, null(), 0, [null(); 1].as_ptr(), 0),
            "fmi3GetBinary" => fmi3GetBinary(
                c,
                null(),
                0,
                [0usize].as_mut_ptr(),
                [null(); 1].as_mut_ptr(),
                0,
            ),
            "fmi3SetBinary" => {
                fmi3SetBinary(c, null(), 0, [0usize].as_ptr(), [null(); 1].as_ptr(), 0)
            }
            "fmi3GetClock" => fmi3GetClock(c, null(), 0, [false].as_mut_ptr()),
            "fmi3SetClock" => fmi3SetClock(c, null(), 0, [false].as_ptr()),
            "fmi3GetNumberOfVariableDependencies" => {
                fmi3GetNumberOfVariableDependencies(c, vr.u, &mut n)
            }
            "fmi3GetVariableDependencies" => fmi3GetVariableDependencies(
                c,
                vr.u,
                [0].as_mut_ptr(),
                [0].as_mut_ptr(),
                [0].as_mut_ptr(),
                [0].as_mut_ptr(),
                0,
            ),
            "fmi3GetFMUState" => {
                let mut s = null_mut();
                fmi3GetFMUState(c, &mut s)
            }
            "fmi3SetFMUState"
            | "fmi3FreeFMUState"
            | "fmi3SerializedFMUStateSize"
            | "fmi3SerializeFMUState"
            | "fmi3DeserializeFMUState" => {
                // A state of this instance, taken now (allowed in every state).
                let mut s = null_mut();
                let got = fmi3GetFMUState(c, &mut s);
                if got != OK {
                    return got;
                }
                let mut size = 0;
                match f {
                    "fmi3SetFMUState" => fmi3SetFMUState(c, s),
                    "fmi3FreeFMUState" => fmi3FreeFMUState(c, &mut s),
                    "fmi3SerializedFMUStateSize" => fmi3SerializedFMUStateSize(c, s, &mut size),
                    "fmi3SerializeFMUState" => {
                        assert_eq!(fmi3SerializedFMUStateSize(c, s, &mut size), OK);
                        let mut bytes = vec![0u8; size];
                        fmi3SerializeFMUState(c, s, bytes.as_mut_ptr(), size)
                    }
                    _ => {
                        assert_eq!(fmi3SerializedFMUStateSize(c, s, &mut size), OK);
                        let mut bytes = vec![0u8; size];
                        assert_eq!(fmi3SerializeFMUState(c, s, bytes.as_mut_ptr(), size), OK);
                        let mut other = null_mut();
                        fmi3DeserializeFMUState(c, bytes.as_ptr(), size, &mut other)
                    }
                }
            }
            "fmi3GetDirectionalDerivative" => fmi3GetDirectionalDerivative(
                c,
                one.as_ptr(),
                1,
                one.as_ptr(),
                1,
                [1.0].as_ptr(),
                1,
                dv.as_mut_ptr(),
                1,
            ),
            "fmi3GetAdjointDerivative" => fmi3GetAdjointDerivative(
                c,
                one.as_ptr(),
                1,
                one.as_ptr(),
                1,
                [1.0].as_ptr(),
                1,
                dv.as_mut_ptr(),
                1,
            ),
            "fmi3EnterConfigurationMode" => fmi3EnterConfigurationMode(c),
            "fmi3ExitConfigurationMode" => fmi3ExitConfigurationMode(c),
            "fmi3GetIntervalDecimal" => {
                fmi3GetIntervalDecimal(c, null(), 0, dv.as_mut_ptr(), q.as_mut_ptr())
            }
            "fmi3GetIntervalFraction" => fmi3GetIntervalFraction(
                c,
                null(),
                0,
                u.as_mut_ptr(),
                u.as_mut_ptr(),
                q.as_mut_ptr(),
            ),
            "fmi3GetShiftDecimal" => fmi3GetShiftDecimal(c, null(), 0, dv.as_mut_ptr()),
            "fmi3GetShiftFraction" => {
                fmi3GetShiftFraction(c, null(), 0, u.as_mut_ptr(), u.as_mut_ptr())
            }
            "fmi3SetIntervalDecimal" => fmi3SetIntervalDecimal(c, null(), 0, dv.as_ptr()),
            "fmi3SetIntervalFraction" => {
                fmi3SetIntervalFraction(c, null(), 0, u.as_ptr(), u.as_ptr())
            }
            "fmi3SetShiftDecimal" => fmi3SetShiftDecimal(c, null(), 0, dv.as_ptr()),
            "fmi3SetShiftFraction" => fmi3SetShiftFraction(c, null(), 0, u.as_ptr(), u.as_ptr()),
            "fmi3EvaluateDiscreteStates" => fmi3EvaluateDiscreteStates(c),
            "fmi3UpdateDiscreteStates" => {
                fmi3UpdateDiscreteStates(c, &mut b1, &mut b2, &mut b3, &mut b4, &mut b5, &mut d)
            }
            "fmi3EnterContinuousTimeMode" => fmi3EnterContinuousTimeMode(c),
            "fmi3CompletedIntegratorStep" => fmi3CompletedIntegratorStep(c, true, &mut b1, &mut b2),
            "fmi3SetTime" => fmi3SetTime(c, 0.0),
            "fmi3SetContinuousStates" => fmi3SetContinuousStates(c, dv.as_ptr(), 0),
            "fmi3GetContinuousStateDerivatives" => {
                fmi3GetContinuousStateDerivatives(c, dv.as_mut_ptr(), 0)
            }
            "fmi3GetEventIndicators" => fmi3GetEventIndicators(c, dv.as_mut_ptr(), 0),
            "fmi3GetContinuousStates" => fmi3GetContinuousStates(c, dv.as_mut_ptr(), 0),
            "fmi3GetNominalsOfContinuousStates" => {
                fmi3GetNominalsOfContinuousStates(c, dv.as_mut_ptr(), 0)
            }
            "fmi3GetNumberOfEventIndicators" => fmi3GetNumberOfEventIndicators(c, &mut n),
            "fmi3GetNumberOfContinuousStates" => fmi3GetNumberOfContinuousStates(c, &mut n),
            "fmi3EnterStepMode" => fmi3EnterStepMode(c),
            "fmi3GetOutputDerivatives" => {
                fmi3GetOutputDerivatives(c, one.as_ptr(), 1, [1].as_ptr(), dv.as_mut_ptr(), 1)
            }
            // The instances in Step Mode are at t = 0.001 (in_state made one step).
            "fmi3DoStep" => fmi3DoStep(c, 1e-3, 1e-3, true, &mut b1, &mut b2, &mut b3, &mut d),
            "fmi3ActivateModelPartition" => fmi3ActivateModelPartition(c, 0, 0.0),
            other => panic!("no call for {other}"),
        }
    }
}

/// The state an instance is in, found by calls that succeed in one state only, each on the
/// instance as it was (restored from an FMU state after a probe that failed).
fn probe(i: &mut Inst, vr: &Vrs) -> S {
    let c = i.c;
    // SAFETY: valid pointers; the FMU state belongs to this instance.
    unsafe {
        // Set is refused only in Terminated (no value references: the state machine alone).
        if fmi3SetFloat64(c, null(), 0, null(), 0) != OK {
            return S::Terminated;
        }
        let mut saved = null_mut();
        assert_eq!(fmi3GetFMUState(c, &mut saved), OK);
        let t = i.time(vr);
        let found = if i.step(t, 1e-3).0 == OK {
            S::Step
        } else {
            assert_eq!(fmi3SetFMUState(c, saved), OK, "{}", i.last_log());
            if fmi3ExitInitializationMode(c) == OK {
                S::Init
            } else {
                assert_eq!(fmi3SetFMUState(c, saved), OK, "{}", i.last_log());
                assert_eq!(i.enter(), OK, "not Instantiated either: {}", i.last_log());
                S::Instantiated
            }
        };
        fmi3FreeFMUState(c, &mut saved);
        found
    }
}

fn functions() -> Vec<&'static str> {
    fsmc_fmi_slave::ffi3::FMI3_FUNCTIONS
        .iter()
        .copied()
        .filter(|f| {
            !matches!(*f, "fmi3GetVersion" | "fmi3FreeInstance")
                && !f.starts_with("fmi3Instantiate")
        })
        .collect()
}

#[test]
fn every_function_in_every_state() {
    let fx = Fixture::new("FSMC");
    let vr = vrs(&fx);
    let mut checked = 0;
    for f in functions() {
        let (states, implemented) = allowed(f);
        for s in STATES {
            let mut i = in_state(&fx, s);
            i.log.lock().unwrap().clear();
            let status = call(&mut i, f, &vr);
            let legal = states.contains(&s);
            let expected = if legal && implemented { OK } else { ERROR };
            assert_eq!(status, expected, "{f} in {s:?}: {}", i.last_log());
            let log = i.log.lock().unwrap().join("\n");
            if !legal {
                assert!(
                    log.contains(&format!("{f}: illegal call in state")),
                    "{f} in {s:?}: {log}"
                );
            } else if !implemented {
                assert!(
                    log.contains(&format!("{f}: not supported")),
                    "{f} in {s:?}: {log}"
                );
            }
            let after = if expected == ERROR {
                S::Terminated
            } else {
                match (f, s) {
                    ("fmi3Reset", _) => S::Instantiated,
                    ("fmi3EnterInitializationMode", _) => S::Init,
                    ("fmi3ExitInitializationMode", _) => S::Step,
                    ("fmi3Terminate", _) => S::Terminated,
                    (_, S::Failed) => S::Terminated,
                    (_, s) => s,
                }
            };
            assert_eq!(probe(&mut i, &vr), after, "state after {f} in {s:?}");
            checked += 1;
        }
    }
    // 75 functions less fmi3GetVersion, fmi3FreeInstance and the three instantiate functions.
    assert_eq!(checked, 70 * 5);
    // fmi3FreeInstance in every state, with FMU states still held (freed with the instance:
    // valgrind's leak check covers it).
    for s in STATES {
        let mut i = in_state(&fx, s);
        let mut held = null_mut();
        assert_eq!(unsafe { fmi3GetFMUState(i.c, &mut held) }, OK);
        unsafe { fmi3FreeInstance(i.c) };
        i.c = null_mut();
    }
}

#[test]
fn null_and_foreign_instances_are_refused() {
    let fx = Fixture::new("FSMC");
    let vr = vrs(&fx);
    let mut garbage = vec![0u64; 64];
    for c in [null_mut(), garbage.as_mut_ptr() as *mut c_void] {
        let mut i = Inst {
            c,
            log: Box::default(),
        };
        for f in functions() {
            assert_eq!(call(&mut i, f, &vr), ERROR, "{f} on {c:p}");
        }
        // SAFETY: NULL and foreign pointers are ignored.
        unsafe { fmi3FreeInstance(c) };
        i.c = null_mut();
    }
    let version = unsafe { CStr::from_ptr(fmi3GetVersion()) };
    assert_eq!(version.to_str().unwrap(), "3.0");
}

#[test]
fn instantiation_checks_token_and_options() {
    let fx = Fixture::new("FSMC");
    let e = Inst::with_token(&fx, "{00000000-0000-0000-0000-000000000000}")
        .err()
        .unwrap();
    assert!(e.contains("GUID mismatch"), "{e}");
    // The scalar form's token names the same design.
    let scalar = format!("{}{}", fx.guid, fsmc_fmi_slave::fmi3::SCALAR_SUFFIX);
    let mut s = Inst::with_token(&fx, &scalar).unwrap();
    let x2 = fx.vr("x[2]");
    assert_eq!(
        s.set(&[x2], &[0.5]),
        OK,
        "x[2] is a variable of its own in the scalar form"
    );
    // Event mode and intermediate variables are refused: NULL with a message.
    let log: Box<Log> = Box::default();
    let name = CString::new("e").unwrap();
    let token = CString::new(fx.guid.clone()).unwrap();
    let res = CString::new(fx.resources.display().to_string()).unwrap();
    for (event_mode, n_required) in [(true, 0), (false, 1)] {
        let c = unsafe {
            fmi3InstantiateCoSimulation(
                name.as_ptr(),
                token.as_ptr(),
                res.as_ptr(),
                false,
                false,
                event_mode,
                false,
                [0u32].as_ptr(),
                n_required,
                &*log as *const Log as *mut c_void,
                Some(logger),
                None,
            )
        };
        assert!(c.is_null());
    }
    let text = log.lock().unwrap().join("\n");
    assert!(
        text.contains("eventModeUsed = true, but this FMU has no Event Mode"),
        "{text}"
    );
    assert!(text.contains("1 required intermediate variables"), "{text}");
    // resourcePath with and without the trailing separator (fmpy / rust-fmi).
    let with_sep = CString::new(format!("{}/", fx.resources.display())).unwrap();
    let c = unsafe {
        fmi3InstantiateCoSimulation(
            name.as_ptr(),
            token.as_ptr(),
            with_sep.as_ptr(),
            false,
            false,
            false,
            false,
            null(),
            0,
            &*log as *const Log as *mut c_void,
            Some(logger),
            None,
        )
    };
    assert!(!c.is_null());
    unsafe { fmi3FreeInstance(c) };
    for f in [
        "fmi3InstantiateModelExchange",
        "fmi3InstantiateScheduledExecution",
    ] {
        let c = unsafe {
            if f.ends_with("ModelExchange") {
                fmi3InstantiateModelExchange(
                    name.as_ptr(),
                    token.as_ptr(),
                    res.as_ptr(),
                    false,
                    false,
                    &*log as *const Log as *mut c_void,
                    Some(logger),
                )
            } else {
                fmi3InstantiateScheduledExecution(
                    name.as_ptr(),
                    token.as_ptr(),
                    res.as_ptr(),
                    false,
                    false,
                    &*log as *const Log as *mut c_void,
                    Some(logger),
                    None,
                    None,
                    None,
                )
            }
        };
        assert!(c.is_null(), "{f}");
    }
    assert!(
        log.lock()
            .unwrap()
            .last()
            .unwrap()
            .contains("Co-Simulation only")
    );
}

#[test]
fn bad_values_and_value_references_are_refused_with_the_reason() {
    let fx = Fixture::new("FSMC");
    let vr = vrs(&fx);
    type Case<'a> = (&'a str, Box<dyn Fn(&mut Inst) -> u32 + 'a>);
    let cases: Vec<Case> = vec![
        (
            "nValues = 1, but the 1 value references have 2 values (x has 2)",
            Box::new(|i: &mut Inst| i.set(&[vr.x], &[1.0])),
        ),
        (
            "nValues = 3, but the 1 value references have 2 values",
            Box::new(|i: &mut Inst| i.set(&[vr.x], &[1.0, 2.0, 3.0])),
        ),
        (
            "unknown value reference 5: it is inside the array x (vr 4, 2 values)",
            Box::new(|i: &mut Inst| i.set(&[vr.x + 1], &[1.0])),
        ),
        (
            "unknown value reference 999",
            Box::new(|i: &mut Inst| i.set(&[999], &[1.0])),
        ),
        (
            "value NaN is not finite",
            Box::new(|i: &mut Inst| i.set(&[vr.x], &[f64::NAN, 0.0])),
        ),
        (
            "value inf is not finite",
            Box::new(|i: &mut Inst| i.set(&[vr.lambda], &[f64::INFINITY])),
        ),
        (
            "is a Enumeration variable, not Float64 (use fmi3SetInt64)",
            Box::new(|i: &mut Inst| i.set(&[vr.law], &[1.0])),
        ),
        (
            "is the independent variable: it cannot be set",
            Box::new(|i: &mut Inst| i.set(&[vr.time], &[1.0])),
        ),
        (
            "7 is not an item of Law",
            Box::new(|i: &mut Inst| unsafe {
                fmi3SetInt64(i.c, [vr.law].as_ptr(), 1, [7i64].as_ptr(), 1)
            }),
        ),
        (
            "is not a value of the variable",
            Box::new(|i: &mut Inst| unsafe {
                fmi3SetInt64(i.c, [vr.law].as_ptr(), 1, [1i64 << 33].as_ptr(), 1)
            }),
        ),
        (
            "u (vr 0) is a Float64 variable; the model has no Boolean variables",
            Box::new(|i: &mut Inst| unsafe {
                fmi3SetBoolean(i.c, [vr.u].as_ptr(), 1, [true].as_ptr(), 1)
            }),
        ),
        (
            "valueReferences is NULL but its length is 2",
            Box::new(|i: &mut Inst| unsafe {
                fmi3SetFloat64(i.c, null(), 2, [0.0; 2].as_ptr(), 2)
            }),
        ),
        (
            "values is NULL but its length is 2",
            Box::new(|i: &mut Inst| unsafe { fmi3SetFloat64(i.c, [vr.x].as_ptr(), 1, null(), 2) }),
        ),
        (
            "u (vr 0) has no start value",
            Box::new(|i: &mut Inst| i.get(&[vr.u], &mut [0.0])),
        ),
    ];
    for (expected, case) in cases {
        let mut i = Inst::new(&fx);
        assert_eq!(case(&mut i), ERROR, "{expected}");
        assert!(
            i.last_log().contains(expected),
            "expected {expected:?}, got {:?}",
            i.last_log()
        );
        assert_eq!(
            probe(&mut i, &vr),
            S::Terminated,
            "every fmi3Error ends in Terminated"
        );
    }
    // Arrays of the right size are fine, row by row, and mixed with time.
    let mut i = in_state(&fx, S::Step);
    assert_eq!(i.set(&[vr.x], &[1.0, 1.0]), OK);
    let mut v = [0.0; 4];
    assert_eq!(i.get(&[vr.x, vr.time, vr.lambda], &mut v), OK);
    assert_eq!(v, [1.0, 1.0, 1e-3, 2.0]);
    // DoStep with a NULL output is refused before the step.
    let mut b = false;
    let s = unsafe {
        fmi3DoStep(
            i.c,
            1e-3,
            1e-3,
            true,
            &mut b,
            null_mut(),
            &mut b,
            null_mut(),
        )
    };
    assert_eq!(s, ERROR);
    assert!(i.last_log().contains("is NULL"), "{}", i.last_log());
}

#[test]
fn do_step_reports_its_results() {
    let fx = Fixture::new("FSMC");
    let mut i = in_state(&fx, S::Step);
    for k in 1..100 {
        let t = k as f64 * 1e-3;
        let (s, flags, last) = i.step(t, 1e-3);
        assert_eq!(s, OK, "{}", i.last_log());
        assert_eq!(
            flags, [false; 3],
            "eventHandlingNeeded, terminateSimulation, earlyReturn"
        );
        assert_eq!(last, t + 1e-3);
    }
}

/// Serialized state of an instance at t = 0.05 with x = (1, -1).
fn serialized(i: &mut Inst) -> Vec<u8> {
    unsafe {
        let mut s = null_mut();
        assert_eq!(fmi3GetFMUState(i.c, &mut s), OK);
        let mut size = 0;
        assert_eq!(fmi3SerializedFMUStateSize(i.c, s, &mut size), OK);
        let mut bytes = vec![0u8; size];
        assert_eq!(fmi3SerializeFMUState(i.c, s, bytes.as_mut_ptr(), size), OK);
        assert_eq!(fmi3FreeFMUState(i.c, &mut s), OK);
        assert!(s.is_null());
        bytes
    }
}

fn run(i: &mut Inst, vr: &Vrs, k0: usize, k1: usize) -> Vec<f64> {
    let mut out = Vec::new();
    for k in k0..k1 {
        let t = 1e-3 * k as f64;
        assert_eq!(i.set(&[vr.x], &[t.sin(), (3.0 * t).cos()]), OK);
        assert_eq!(i.step(t, 1e-3).0, OK, "{}", i.last_log());
        let mut v = [0.0; 4];
        assert_eq!(i.get(&vr.outputs, &mut v), OK);
        out.extend(v);
    }
    out
}

#[test]
fn fmu_states_round_trip_and_refuse_what_is_not_theirs() {
    let fx = Fixture::new("FSMC");
    let vr = vrs(&fx);
    let mut i = in_state(&fx, S::Instantiated);
    i.enter();
    i.exit();
    run(&mut i, &vr, 0, 50);
    let bytes = serialized(&mut i);
    let first = run(&mut i, &vr, 50, 100);
    unsafe {
        let mut s = null_mut();
        assert_eq!(
            fmi3DeserializeFMUState(i.c, bytes.as_ptr(), bytes.len(), &mut s),
            OK,
            "{}",
            i.last_log()
        );
        // After an error (Terminated), the state leads back to Step Mode.
        assert_eq!(i.step(99.0, 1e-3).0, ERROR);
        assert_eq!(fmi3SetFMUState(i.c, s), OK, "{}", i.last_log());
        assert_eq!(run(&mut i, &vr, 50, 100), first, "the same run to the bit");
        // A freed state is refused.
        let mut freed = s;
        assert_eq!(fmi3FreeFMUState(i.c, &mut freed), OK);
        assert_eq!(fmi3SetFMUState(i.c, s), ERROR);
        assert!(
            i.last_log()
                .contains("was not created by this instance or was already freed")
        );
    }
    // Every flipped byte, a truncated buffer and another FMU's buffer are refused.
    let i = in_state(&fx, S::Step);
    for k in 0..bytes.len() {
        let mut bad = bytes.clone();
        bad[k] ^= 0x01;
        let mut s = null_mut();
        let status = unsafe { fmi3DeserializeFMUState(i.c, bad.as_ptr(), bad.len(), &mut s) };
        assert_eq!(status, ERROR, "byte {k} flipped");
        assert!(s.is_null());
        assert_eq!(unsafe { fmi3Reset(i.c) }, OK);
    }
    for len in [0, 1, 8, bytes.len() / 2, bytes.len() - 1] {
        let mut s = null_mut();
        let status = unsafe { fmi3DeserializeFMUState(i.c, bytes.as_ptr(), len, &mut s) };
        assert_eq!(status, ERROR, "{len} bytes");
        assert_eq!(unsafe { fmi3Reset(i.c) }, OK);
    }
    let plant = Fixture::new("Plant");
    let mut p = in_state(&plant, S::Step);
    let plant_bytes = serialized(&mut p);
    let mut s = null_mut();
    assert_eq!(
        unsafe { fmi3DeserializeFMUState(i.c, plant_bytes.as_ptr(), plant_bytes.len(), &mut s) },
        ERROR
    );
    assert!(i.last_log().contains("another FMU"), "{}", i.last_log());
    // A buffer too short for serializing is refused with the size it needs.
    let i = in_state(&fx, S::Step);
    unsafe {
        let mut s = null_mut();
        fmi3GetFMUState(i.c, &mut s);
        let mut small = [0u8; 16];
        assert_eq!(
            fmi3SerializeFMUState(i.c, s, small.as_mut_ptr(), small.len()),
            ERROR
        );
        assert!(
            i.last_log().contains("see fmi3SerializedFMUStateSize"),
            "{}",
            i.last_log()
        );
    }
}

/// The calls of the random sequences.
#[derive(Clone, Debug)]
enum Op {
    Enter,
    Exit,
    Step(f64),
    Terminate,
    Reset,
    SetX(f64, usize),
    GetOutputs,
    SetLaw(i64),
    Save,
    Restore,
}

/// The standard's state machine (and this FMU's rules), as the test expects them.
#[derive(Clone, Debug)]
struct Shadow {
    state: S,
    time: f64,
    saved: Option<(S, f64)>,
}

fn expected(shadow: &mut Shadow, op: &Op) -> u32 {
    use S::*;
    let terminated = |shadow: &mut Shadow| {
        shadow.state = Terminated;
        ERROR
    };
    let s = if shadow.state == Failed {
        Terminated
    } else {
        shadow.state
    };
    match op {
        Op::Enter if s == Instantiated => {
            shadow.state = Init;
            OK
        }
        Op::Exit if s == Init => {
            shadow.state = Step;
            OK
        }
        Op::Step(h) if s == Step && *h > 0.0 => {
            shadow.time += h;
            OK
        }
        Op::Terminate if s == Step => {
            shadow.state = Terminated;
            OK
        }
        Op::Reset => {
            shadow.state = Instantiated;
            shadow.time = 0.0;
            OK
        }
        Op::SetX(v, n) if s != Terminated && *n == 2 && v.is_finite() => OK,
        Op::GetOutputs if s != Instantiated => OK,
        Op::SetLaw(l) if matches!(s, Instantiated | Init) && *l == 1 => OK,
        Op::Save => {
            shadow.saved = Some((shadow.state, shadow.time));
            OK
        }
        Op::Restore => match shadow.saved {
            Some((state, time)) => {
                shadow.state = state;
                shadow.time = time;
                OK
            }
            None => terminated(shadow),
        },
        _ => terminated(shadow),
    }
}

fn apply(i: &mut Inst, vr: &Vrs, saved: &mut *mut c_void, shadow: &Shadow, op: &Op) -> u32 {
    unsafe {
        match op {
            Op::Enter => i.enter(),
            Op::Exit => i.exit(),
            Op::Step(h) => i.step(shadow.time, *h).0,
            Op::Terminate => fmi3Terminate(i.c),
            Op::Reset => fmi3Reset(i.c),
            Op::SetX(v, n) => i.set(&[vr.x], &vec![*v; *n]),
            Op::GetOutputs => {
                let mut out = [f64::NAN; 4];
                let s = i.get(&vr.outputs, &mut out);
                if s == OK {
                    assert!(out.iter().all(|v| v.is_finite()), "{out:?}");
                }
                s
            }
            Op::SetLaw(l) => fmi3SetInt64(i.c, [vr.law].as_ptr(), 1, [*l].as_ptr(), 1),
            Op::Save => fmi3GetFMUState(i.c, saved),
            Op::Restore => fmi3SetFMUState(i.c, *saved),
        }
    }
}

#[test]
fn random_call_sequences_follow_the_state_machine() {
    let fx = Fixture::new("FSMC");
    let vr = vrs(&fx);
    let op = prop_oneof![
        2 => Just(Op::Enter),
        2 => Just(Op::Exit),
        8 => prop_oneof![4 => Just(1e-3), 1 => 1e-4f64..1e-2, 1 => Just(0.0), 1 => Just(-1e-3)].prop_map(Op::Step),
        1 => Just(Op::Terminate),
        1 => Just(Op::Reset),
        4 => (prop_oneof![6 => -2.0f64..2.0, 1 => Just(f64::NAN)], 1usize..4).prop_map(|(v, n)| Op::SetX(v, n)),
        4 => Just(Op::GetOutputs),
        1 => prop_oneof![Just(1i64), Just(0), Just(99)].prop_map(Op::SetLaw),
        1 => Just(Op::Save),
        1 => Just(Op::Restore),
    ];
    let mut runner = TestRunner::new(Config {
        cases: 64,
        ..Config::default()
    });
    runner
        .run(&prop::collection::vec(op, 1..120), |ops| {
            let mut i = Inst::new(&fx);
            let mut shadow = Shadow {
                state: S::Instantiated,
                time: 0.0,
                saved: None,
            };
            let mut saved = null_mut();
            for (k, op) in ops.iter().enumerate() {
                let before = shadow.clone();
                let want = expected(&mut shadow, op);
                let got = apply(&mut i, &vr, &mut saved, &before, op);
                prop_assert_eq!(
                    got,
                    want,
                    "call {} {:?} from {:?}: {}",
                    k,
                    op,
                    before,
                    i.last_log()
                );
            }
            Ok(())
        })
        .unwrap();
}

/// The clocked form: Event Mode is reachable, the clock functions work there, and its rules.
#[test]
fn the_clocked_form_drives_its_sample_in_event_mode() {
    let fx = Fixture::new("FSMC");
    let vr = vrs(&fx);
    let token = format!("{}{}", fx.guid, fsmc_fmi_slave::fmi3::CLOCKED_SUFFIX);
    let clock = vr.time + 1;
    let ts = 1e-3;
    // eventModeUsed = false is refused for a clocked FMU.
    let log: Box<Log> = Box::default();
    let name = CString::new("c").unwrap();
    let tok = CString::new(token.clone()).unwrap();
    let res = CString::new(fx.resources.display().to_string()).unwrap();
    let open = |event_mode: bool| unsafe {
        fmi3InstantiateCoSimulation(
            name.as_ptr(),
            tok.as_ptr(),
            res.as_ptr(),
            false,
            false,
            event_mode,
            false,
            null(),
            0,
            &*log as *const Log as *mut c_void,
            Some(logger),
            None,
        )
    };
    assert!(open(false).is_null());
    assert!(
        log.lock()
            .unwrap()
            .last()
            .unwrap()
            .contains("needs Event Mode")
    );
    let mut i = Inst {
        c: open(true),
        log: Box::default(),
    };
    assert!(!i.c.is_null());
    // The instance logs to `log`; read it from there.
    let last = |log: &Log| log.lock().unwrap().last().cloned().unwrap_or_default();
    let (mut a, mut b, mut c, mut d, mut e, mut next) = (true, true, true, true, true, 1.0);
    unsafe {
        assert_eq!(i.enter(), OK);
        let (mut interval, mut q) = ([0.0], [0u32]);
        assert_eq!(
            fmi3GetIntervalDecimal(
                i.c,
                [clock].as_ptr(),
                1,
                interval.as_mut_ptr(),
                q.as_mut_ptr()
            ),
            OK
        );
        assert_eq!((interval[0], q[0]), (ts, 1));
        assert_eq!(i.exit(), OK, "{}", last(&log));
        // Event Mode at t = 0: DoStep is illegal here, the clock is set at its tick.
        assert_eq!(i.set(&[vr.x], &[1.0, 1.0]), OK);
        let mut on = [false];
        assert_eq!(fmi3GetClock(i.c, [clock].as_ptr(), 1, on.as_mut_ptr()), OK);
        assert!(!on[0]);
        assert_eq!(
            fmi3SetClock(i.c, [clock].as_ptr(), 1, [true].as_ptr()),
            OK,
            "{}",
            last(&log)
        );
        assert_eq!(fmi3GetClock(i.c, [clock].as_ptr(), 1, on.as_mut_ptr()), OK);
        assert!(on[0]);
        let mut out = [0.0; 4];
        assert_eq!(i.get(&vr.outputs, &mut out), OK);
        assert!(
            (out[1] + 42.08).abs() < 1e-12 && (out[2] - 7.0).abs() < 1e-12,
            "{out:?}: the hand values"
        );
        // A state taken with the clock active comes back with it.
        let mut saved = null_mut();
        assert_eq!(fmi3GetFMUState(i.c, &mut saved), OK);
        assert_eq!(fmi3EnterStepMode(i.c), ERROR, "the clock is still active");
        assert!(
            last(&log).contains("fmi3UpdateDiscreteStates takes its sample"),
            "{}",
            last(&log)
        );
        assert_eq!(fmi3SetFMUState(i.c, saved), OK, "{}", last(&log));
        assert_eq!(fmi3GetClock(i.c, [clock].as_ptr(), 1, on.as_mut_ptr()), OK);
        assert!(on[0], "restored with the clock active");
        assert_eq!(
            fmi3UpdateDiscreteStates(i.c, &mut a, &mut b, &mut c, &mut d, &mut e, &mut next),
            OK
        );
        assert!(!(a || b || c || d || e), "every flag false");
        assert_eq!(fmi3EnterStepMode(i.c), OK);
        // Step Mode: the clocked inputs are not set here; steps up to the next tick.
        assert_eq!(i.set(&[vr.x], &[0.0, 0.0]), ERROR);
        assert!(last(&log).contains("set in Event Mode"), "{}", last(&log));
        assert_eq!(fmi3SetFMUState(i.c, saved), OK);
        assert_eq!(
            fmi3UpdateDiscreteStates(i.c, &mut a, &mut b, &mut c, &mut d, &mut e, &mut next),
            OK
        );
        assert_eq!(fmi3EnterStepMode(i.c), OK);
        assert_eq!(i.step(0.0, ts / 2.0).0, OK);
        assert_eq!(i.step(ts / 2.0, ts / 2.0).0, OK);
        // At the tick again: not stepped over without activation.
        assert_eq!(i.step(ts, ts / 2.0).0, ERROR);
        assert!(
            last(&log).contains("which was not activated"),
            "{}",
            last(&log)
        );
        // The serialized state carries the clock: every flipped byte is refused.
        assert_eq!(fmi3SetFMUState(i.c, saved), OK);
        let bytes = serialized(&mut i);
        for k in 0..bytes.len() {
            let mut bad = bytes.clone();
            bad[k] ^= 0x01;
            let mut s = null_mut();
            assert_eq!(
                fmi3DeserializeFMUState(i.c, bad.as_ptr(), bad.len(), &mut s),
                ERROR,
                "byte {k}"
            );
            assert_eq!(fmi3Reset(i.c), OK);
        }
        // An unclocked FMU's state is another FMU's.
        let mut plain = in_state(&fx, S::Step);
        let other = serialized(&mut plain);
        let mut s = null_mut();
        assert_eq!(
            fmi3DeserializeFMUState(i.c, other.as_ptr(), other.len(), &mut s),
            ERROR
        );
        fmi3FreeFMUState(i.c, &mut saved);
    }
}

#[test]
fn the_host_loop_does_not_allocate() {
    let fx = Fixture::new("FSMC");
    let vr = vrs(&fx);
    let mut i = in_state(&fx, S::Step);
    let mut law = [0i64];
    let mut out = [0.0; 4];
    let mut x = [0.0; 3];
    let mut failed = 0;
    let mut steps = |i: &mut Inst, ks: std::ops::Range<usize>| {
        for k in ks {
            let t = 1e-3 * k as f64;
            failed += (i.set(&[vr.x], &[t.sin(), (3.0 * t).cos()]) != OK) as u32;
            failed += (i.step(t, 1e-3).0 != OK) as u32;
            failed += (i.get(&vr.outputs, &mut out) != OK) as u32;
            failed += (i.get(&[vr.x, vr.time], &mut x) != OK) as u32;
            let s = unsafe { fmi3GetInt64(i.c, [vr.law].as_ptr(), 1, law.as_mut_ptr(), 1) };
            failed += (s != OK) as u32;
        }
    };
    // The first step warms up: the scratch buffers of the calls grow once.
    steps(&mut i, 1..2);
    let n = counting_alloc::allocations(|| steps(&mut i, 2..2002));
    assert_eq!(failed, 0, "{}", i.last_log());
    assert_eq!(n, 0, "allocations in 2000 steps of the FMI 3.0 loop");
    assert_eq!(law, [1]);
}
