//! Property-based: random sequences of FMI calls with random arguments (at least 100 000 calls
//! per run) against FSMC and Plant instances. The process never crashes; every status is one
//! the standard allows for the call (fmi2Error whenever the call is illegal in the state a
//! shadow of the standard's state machine predicts); no getter returns a non-finite value; and
//! after fmi2Reset a valid sequence reproduces the clean run of a fresh instance bit for bit.
//!
//! The harness is `pub` in `tests/common/harness.rs`, shared with the `cargo fuzz` target.

mod common;

use common::harness::{Op, check_sequence};
use common::*;
use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};
use std::sync::atomic::{AtomicUsize, Ordering};

fn op() -> impl Strategy<Value = Op> {
    let value = prop_oneof![
        8 => -3.0f64..3.0,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => prop::sample::select(vec![0.0, -0.0, 1e300, -1e-300, f64::MIN_POSITIVE]),
    ];
    let step = prop_oneof![
        6 => Just(1e-3),
        2 => 1e-4f64..2e-2,
        1 => prop::sample::select(vec![0.0, -1e-3, f64::NAN, f64::INFINITY]),
    ];
    prop_oneof![
        2 => (-1.0f64..1.0).prop_map(Op::Setup),
        2 => Just(Op::Enter),
        2 => Just(Op::Exit),
        1 => Just(Op::Terminate),
        1 => Just(Op::Reset),
        6 => (0u32..40, value, 0u8..3).prop_map(|(vr, v, n)| Op::SetReal(vr, v, n)),
        6 => (0u32..40, 0u8..3).prop_map(|(vr, n)| Op::GetReal(vr, n)),
        1 => (0u32..40, any::<i32>()).prop_map(|(vr, v)| Op::SetInteger(vr, v)),
        1 => (0u32..40).prop_map(Op::GetInteger),
        8 => (step, 0u8..4).prop_map(|(h, t)| Op::DoStep(h, t)),
        2 => Just(Op::GetFmuState),
        2 => (0u8..4).prop_map(Op::SetFmuState),
        1 => (0u8..4).prop_map(Op::FreeFmuState),
        1 => (0u8..4, 0u16..200, any::<u8>()).prop_map(|(i, at, x)| Op::Reserialize(i, at, x)),
        1 => any::<bool>().prop_map(Op::SetDebugLogging),
        1 => (0u32..5).prop_map(Op::Status),
        1 => (0u8..4).prop_map(Op::Unsupported),
        1 => (0u8..6).prop_map(Op::NullArray),
    ]
}

#[test]
fn random_call_sequences() {
    let fsmc = Fixture::new("FSMC");
    let plant = Fixture::new("Plant");
    let calls = AtomicUsize::new(0);
    let mut runner = TestRunner::new(Config {
        cases: 256,
        failure_persistence: None,
        ..Config::default()
    });
    let strategy = (any::<bool>(), prop::collection::vec(op(), 380..=420));
    runner
        .run(&strategy, |(use_plant, ops)| {
            let fx = if use_plant { &plant } else { &fsmc };
            let n = check_sequence(fx, &ops).map_err(TestCaseError::fail)?;
            calls.fetch_add(n, Ordering::Relaxed);
            Ok(())
        })
        .unwrap();
    let total = calls.load(Ordering::Relaxed);
    assert!(total >= 100_000, "only {total} FMI calls");
    eprintln!("{total} FMI calls in random sequences");
}
