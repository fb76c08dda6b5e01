//! The proptest harness (tests/common/harness.rs) driven by libFuzzer: arbitrary sequences of
//! FMI calls against FSMC and Plant instances; the harness returns an error (and this target
//! panics) when a status is not one the standard allows, a getter returns a non-finite value,
//! or a reset does not reproduce the clean run.
#![no_main]
use libfuzzer_sys::fuzz_target;

#[path = "../../tests/common/mod.rs"]
mod common;

use common::harness::{Op, check_sequence};
use common::Fixture;
use std::sync::OnceLock;

#[derive(arbitrary::Arbitrary, Debug)]
enum RawOp {
    Setup(f64),
    Enter,
    Exit,
    Terminate,
    Reset,
    SetReal(u32, f64, u8),
    GetReal(u32, u8),
    SetInteger(u32, i32),
    GetInteger(u32),
    DoStep(f64, u8),
    GetFmuState,
    SetFmuState(u8),
    FreeFmuState(u8),
    Reserialize(u8, u16, u8),
    SetDebugLogging(bool),
    Status(u32),
    Unsupported(u8),
    NullArray(u8),
}

impl From<RawOp> for Op {
    fn from(r: RawOp) -> Op {
        match r {
            RawOp::Setup(t) => Op::Setup(t),
            RawOp::Enter => Op::Enter,
            RawOp::Exit => Op::Exit,
            RawOp::Terminate => Op::Terminate,
            RawOp::Reset => Op::Reset,
            RawOp::SetReal(vr, v, n) => Op::SetReal(vr % 64, v, n % 3),
            RawOp::GetReal(vr, n) => Op::GetReal(vr % 64, n % 3),
            RawOp::SetInteger(vr, v) => Op::SetInteger(vr, v),
            RawOp::GetInteger(vr) => Op::GetInteger(vr),
            RawOp::DoStep(h, t) => Op::DoStep(h, t % 4),
            RawOp::GetFmuState => Op::GetFmuState,
            RawOp::SetFmuState(i) => Op::SetFmuState(i),
            RawOp::FreeFmuState(i) => Op::FreeFmuState(i),
            RawOp::Reserialize(i, at, x) => Op::Reserialize(i, at, x),
            RawOp::SetDebugLogging(b) => Op::SetDebugLogging(b),
            RawOp::Status(k) => Op::Status(k),
            RawOp::Unsupported(w) => Op::Unsupported(w),
            RawOp::NullArray(w) => Op::NullArray(w),
        }
    }
}

fn fixtures() -> &'static (Fixture, Fixture) {
    static F: OnceLock<(Fixture, Fixture)> = OnceLock::new();
    F.get_or_init(|| (Fixture::new("FSMC"), Fixture::new("Plant")))
}

fuzz_target!(|input: (bool, Vec<RawOp>)| {
    let (use_plant, ops) = input;
    let ops: Vec<Op> = ops.into_iter().take(2000).map(Op::from).collect();
    let (fsmc, plant) = fixtures();
    let fx = if use_plant { plant } else { fsmc };
    if let Err(e) = check_sequence(fx, &ops) {
        panic!("{e}");
    }
});
