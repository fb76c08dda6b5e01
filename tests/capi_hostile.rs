//! The C API (`fsmc_*`) with hostile numbers and pointers: no call returns `FSMC_OK` with a NaN
//! or an infinity, a refused step changes nothing, and the header says what is checked about a
//! controller pointer and what is undefined behaviour.

use fsmc::control::Gains;
use fsmc_capi::*;
use std::ffi::CStr;

const A: [f64; 4] = [2.0, 0.0, 1.0, 0.0];
const B: [f64; 2] = [1.0, 0.0];
const C: [f64; 2] = [1.0, 1.0];

fn paper() -> FsmcDesign {
    let g = Gains::PAPER;
    FsmcDesign {
        n: 2,
        a: A.as_ptr(),
        b: B.as_ptr(),
        c: C.as_ptr(),
        lambda: g.lambda,
        gamma: g.gamma,
        delta: g.delta,
        beta: g.beta,
        rho: g.rho,
        epsilon: g.epsilon,
        u0: 0.0,
    }
}

fn create(d: &FsmcDesign) -> Option<*mut FsmcController> {
    let mut c = std::ptr::null_mut();
    // SAFETY: valid design arrays and out-pointer.
    let status = unsafe { fsmc_create(d, 1e-3, &mut c) };
    (status == FsmcStatus::FSMC_OK || status == FsmcStatus::FSMC_WARNING).then_some(c)
}

fn step(c: *mut FsmcController, x: &[f64; 2]) -> (FsmcStatus, FsmcSignals) {
    let mut out = FsmcSignals::default();
    // SAFETY: a live controller, arrays of 2.
    let status = unsafe { fsmc_step(c, x.as_ptr(), std::ptr::null(), 2, &mut out) };
    (status, out)
}

fn signals(c: *mut FsmcController) -> FsmcSignals {
    let mut out = FsmcSignals::default();
    // SAFETY: a live controller.
    assert_eq!(unsafe { fsmc_signals(c, &mut out) }, FsmcStatus::FSMC_OK);
    out
}

fn finite(s: &FsmcSignals) -> bool {
    [s.u, s.omega, s.sigma_hat, s.d_hat]
        .iter()
        .all(|v| v.is_finite())
}

fn last_error() -> String {
    // SAFETY: never NULL, NUL-terminated.
    unsafe { CStr::from_ptr(fsmc_last_error()) }
        .to_string_lossy()
        .into_owned()
}

/// Huge measurements, gains and u0: every call either succeeds with finite signals or fails
/// with a message, and a failed step leaves the controller exactly as it was (it then steps
/// bit for bit like a twin that never saw the call).
#[test]
fn no_ok_with_nan_and_a_refused_step_changes_nothing() {
    let mut designs = vec![("paper", paper())];
    let mut d = paper();
    d.gamma = 1e308;
    designs.push(("gamma = 1e308", d));
    let mut d = paper();
    d.u0 = 1e308;
    designs.push(("u0 = 1e308", d));
    let mut d = paper();
    d.delta = 1e308;
    designs.push(("delta = 1e308", d));
    let hostile = [
        [1e308, 1e308],
        [-1e308, 1e308],
        [1e200, 0.0],
        [0.0, -1e300],
        [1e155, 1e155],
    ];
    for (name, design) in &designs {
        let Some(c) = create(design) else {
            let e = last_error();
            assert!(e.starts_with("fsmc_create:"), "{name}: {e}");
            continue;
        };
        let twin = create(design).unwrap();
        let mut refused = 0;
        let mut x = [0.3, -0.2];
        for k in 0..200 {
            for bad in &hostile {
                let before = signals(c);
                let (status, out) = step(c, bad);
                if status == FsmcStatus::FSMC_OK {
                    assert!(finite(&out), "{name}: FSMC_OK with {out:?} at x = {bad:?}");
                } else {
                    refused += 1;
                    assert_eq!(
                        signals(c),
                        before,
                        "{name}: a refused step changed the signals"
                    );
                    // SAFETY: a live controller.
                    let m = unsafe { CStr::from_ptr(fsmc_message(c)) }
                        .to_string_lossy()
                        .into_owned();
                    assert!(m.contains("nothing changed"), "{name}: {m}");
                    assert!(!m.contains("00000000000000000000"), "{name}: {m}");
                }
                // Keep the twin in step with every call that succeeded.
                if status == FsmcStatus::FSMC_OK {
                    step(twin, bad);
                }
            }
            let (status, out) = step(c, &x);
            let (twin_status, twin_out) = step(twin, &x);
            assert_eq!(status, twin_status, "{name} at sample {k}");
            if status == FsmcStatus::FSMC_OK {
                assert!(finite(&out), "{name}: FSMC_OK with {out:?}");
                assert_eq!(
                    [out.u, out.omega].map(f64::to_bits),
                    [twin_out.u, twin_out.omega].map(f64::to_bits),
                    "{name} at sample {k}"
                );
            }
            x = [
                x[0] * 0.99 + 1e-3 * out.u.clamp(-1e3, 1e3),
                x[1] + 1e-3 * x[0],
            ];
        }
        assert!(refused > 0, "{name}: no hostile measurement was refused");
        // SAFETY: live controllers, freed once.
        unsafe {
            fsmc_free(c);
            fsmc_free(twin);
        }
    }
}

/// u0 = 1e308 makes the law infinite at the set point already: refused at fsmc_create.
#[test]
fn parameters_that_overflow_at_the_set_point_are_refused_at_create() {
    let mut d = paper();
    d.u0 = 1e308;
    assert!(create(&d).is_none());
    assert!(last_error().contains("set point"), "{}", last_error());
}

/// What the header promises about controller pointers, and the checks it names.
#[test]
fn the_header_says_what_is_checked_and_what_is_undefined() {
    let header =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/include/fsmc.h")).unwrap();
    for needle in [
        "magic number",
        "aligned",
        "best-effort",
        "Undefined behaviour",
        "two threads",
        "fsmc_free",
    ] {
        assert!(
            header.contains(needle),
            "include/fsmc.h does not say {needle:?}"
        );
    }
    assert!(!header.contains("anything that is not a live controller is ignored"));
    // The checks it names: NULL, misaligned, an aligned block without the magic number.
    let zeros = vec![0u64; 64];
    let block = zeros.as_ptr() as *mut FsmcController;
    let misaligned = (zeros.as_ptr() as usize + 1) as *mut FsmcController;
    for p in [std::ptr::null_mut(), block, misaligned] {
        let x = [0.0, 0.0];
        let mut out = FsmcSignals::default();
        // SAFETY: `p` is NULL or points into `zeros`, which is readable; the library must
        // refuse it after its checks, without writing.
        unsafe {
            assert_eq!(
                fsmc_step(p, x.as_ptr(), std::ptr::null(), 2, &mut out),
                FsmcStatus::FSMC_INVALID_ARGUMENT
            );
            assert_eq!(fsmc_reset(p), FsmcStatus::FSMC_INVALID_ARGUMENT);
            assert_eq!(fsmc_order(p), 0);
            assert!(fsmc_sample_period(p).is_nan());
            fsmc_free(p);
        }
    }
    assert!(
        zeros.iter().all(|&v| v == 0),
        "a refused pointer was written to"
    );
}
