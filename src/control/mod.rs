//! Control maths: pure Rust, no FFI, no allocation per step.

pub mod design;
pub mod fsmc;
pub mod plant;
pub mod remus;

pub use design::{Design, DesignError, Gains, SampleWarning};
pub use fsmc::{Fsmc, Signals};
pub use plant::{LinearPlant, PlantError, Sinusoid};
