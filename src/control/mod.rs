//! Control maths: pure Rust, no FFI, no allocation per step.

pub mod design;
pub mod exact_plant;
pub mod fsmc;
pub mod implicit;
pub mod integral;
pub mod laws;
pub mod numbers;
pub mod plant;
pub mod readable;
pub mod remus;
pub mod sample_clock;
pub mod synthesis;

pub use design::{Design, DesignError, Gains, LawTerms, SampleWarning};
pub use fsmc::{Fsmc, Signals};
pub use implicit::{ImplicitFsmc, PredictorGains};
pub use integral::{IntegralAction, IntegralFsmc};
pub use laws::{Baseline, BaselineGains, Controller, Law};
pub use plant::{LinearPlant, PlantError, Sinusoid, StepError};
pub use readable::Readable;
pub use sample_clock::{SampleClock, TooManySamples};
