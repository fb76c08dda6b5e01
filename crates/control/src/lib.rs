//! Control maths: pure Rust, no FFI, no allocation per step.
//!
//! Without the default feature `std` (a microcontroller's build: `#![no_std]`, no heap) the
//! FSMC, the baseline laws and the design checks remain, on fixed-capacity storage for at
//! most [`MAX_ORDER`] states (see `storage`); the plants, the sample clock, `implicit_fsmc`,
//! the integral action and the gain synthesis need `std`.
// Tests run with std either way: `--no-default-features` tests the fixed storage.
#![cfg_attr(not(any(feature = "std", test)), no_std)]
#![forbid(unsafe_code)]
// Without a heap the errors carry their texts inline (a few hundred bytes): they are built
// by the design checks at `fsmc_create`, never per sample. The fixed-capacity matrices are
// `Copy`; the source is shared with the heap types, which need the `&` and the `clone`.
#![cfg_attr(
    not(feature = "std"),
    allow(
        clippy::large_enum_variant,
        clippy::result_large_err,
        clippy::op_ref,
        clippy::clone_on_copy
    )
)]

/// `format!` into the build's [`Text`] (a `String` with `std`, a fixed buffer without).
macro_rules! text {
    ($($arg:tt)*) => {{
        #[allow(unused_imports)]
        use core::fmt::Write as _;
        let mut text = $crate::storage::Text::new();
        let _ = write!(text, $($arg)*);
        text
    }};
}

pub mod design;
#[cfg(feature = "std")]
pub mod exact_plant;
pub mod fixed;
pub mod fsmc;
/// The implicit laws; `implicit_fsmc` itself (its one-step model `ψ(AT)`) needs `std`.
pub mod implicit;
#[cfg(feature = "std")]
pub mod integral;
pub mod laws;
#[cfg(feature = "std")]
pub mod plant;
#[cfg(feature = "std")]
pub mod remus;
#[cfg(feature = "std")]
pub mod sample_clock;
pub mod storage;
#[cfg(feature = "std")]
pub mod synthesis;

pub use design::{Design, DesignError, Gains, LawTerms, SampleWarning};
pub use fixed::MAX_ORDER;
pub use fsmc::{Fsmc, Signals};
/// Numbers in messages (re-exported: the maths' messages use them).
pub use fsmc_numbers as numbers;
pub use fsmc_numbers::Readable;
#[cfg(feature = "std")]
pub use implicit::ImplicitFsmc;
pub use implicit::PredictorGains;
#[cfg(feature = "std")]
pub use integral::{IntegralAction, IntegralFsmc};
pub use laws::{Baseline, BaselineGains, Controller, Law};
#[cfg(feature = "std")]
pub use plant::{LinearPlant, PlantError, Sinusoid, StepError};
#[cfg(feature = "std")]
pub use sample_clock::{ClockStep, SampleClock, TooManySamples};
pub use storage::{Row, Text};
