//! The reports: the paper's claims ([`paper`]) and the AUV heading loop ([`auv`]), each run
//! through the project's master on the exported FMUs.

pub mod auv;
pub mod paper;

pub use auv::*;
pub use paper::*;
