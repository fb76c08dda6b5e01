//! FSMC: a filtered sliding mode controller as FMI 2.0 Co-Simulation FMUs.
//!
//! Layers, each readable alone: [`control`] (the maths), [`fmi2`] (a generic FMI 2.0 CS
//! implementation that knows nothing about sliding modes), [`models`] (the FSMC and plant
//! adapters that give the FMI layer a variable table), [`export`] (design file → `.fmu`)
//! and [`master`] (a co-simulation master that loads any FMI 2.0 CS FMU).

pub mod control;
pub mod master;
