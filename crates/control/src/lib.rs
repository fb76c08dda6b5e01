//! Control maths: pure Rust, no FFI, no allocation per step.

#![forbid(unsafe_code)]

pub mod design;
pub mod fsmc;
pub mod laws;
pub mod plant;
pub mod remus;
pub mod sample_clock;

pub use design::{Design, DesignError, Gains, LawTerms, SampleWarning};
pub use fsmc::{Fsmc, Signals};
/// Numbers in messages (re-exported: the maths' messages use them).
pub use fsmc_numbers as numbers;
pub use fsmc_numbers::Readable;
pub use laws::{Baseline, BaselineGains, Controller, Law};
pub use plant::{LinearPlant, PlantError, Sinusoid};
pub use sample_clock::{SampleClock, TooManySamples};
