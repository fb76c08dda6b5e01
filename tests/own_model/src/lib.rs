//! A first-order lag `T dy/dt = k u - y`, `y(0) = y0`: a model that is not part of the project,
//! exported through the generic FMI layer exactly as the shipped models are.

#![forbid(unsafe_code)]

use fsmc_fmi_slave::{DependencyKind, Log, Model, Step, Variable, VariableTable};
use std::path::Path;

/// The GUID of this model's modelDescription.xml (fixed: the model has no design file).
pub const GUID: &str = "{6d1f0c6e-3c1b-4d0e-9a57-0c4f1a2b3c4d}";

/// Value references.
pub const Y: u32 = 0;
pub const U: u32 = 1;
pub const TIME_CONSTANT: u32 = 2;
pub const GAIN: u32 = 3;
pub const Y0: u32 = 4;

pub struct Lag {
    table: VariableTable,
    y: f64,
    time_constant: f64,
    gain: f64,
}

/// The variables, in value-reference order.
pub fn variables() -> VariableTable {
    let mut t = VariableTable::new();
    let y = t.push(
        Variable::output("y", "lag output", vec![])
            .with_initial_dependencies(vec![(Y0, DependencyKind::Constant)]),
    );
    let u = t.push(Variable::input("u", 0.0, "lag input"));
    let tc = t.push(Variable::parameter("T", 0.5, "time constant").with_unit("s"));
    let k = t.push(Variable::parameter("k", 2.0, "static gain"));
    let y0 = t.push(Variable::parameter("y0", 0.0, "initial output"));
    assert_eq!((y, u, tc, k, y0), (Y, U, TIME_CONSTANT, GAIN, Y0));
    t
}

/// The factory `fmi2Instantiate` calls: no resources needed, the GUID must match.
pub fn create(guid: &str, _resources: Option<&Path>) -> Result<Lag, String> {
    if guid != GUID {
        return Err(format!("GUID mismatch: {guid} is not {GUID}"));
    }
    Ok(Lag {
        table: variables(),
        y: 0.0,
        time_constant: 1.0,
        gain: 1.0,
    })
}

impl Model for Lag {
    fn variables(&self) -> &VariableTable {
        &self.table
    }

    fn configure(&mut self, values: &[f64], _log: &mut dyn Log) -> Result<(), String> {
        let tc = values[TIME_CONSTANT as usize];
        if !(tc > 0.0 && tc.is_finite()) {
            return Err(format!("T = {tc:e} must be positive and finite"));
        }
        self.time_constant = tc;
        self.gain = values[GAIN as usize];
        self.y = values[Y0 as usize];
        Ok(())
    }

    fn calculate(&mut self, _time: f64, values: &mut [f64]) {
        values[Y as usize] = self.y;
    }

    fn calculate_initial(&mut self, _time: f64, values: &mut [f64]) {
        values[Y as usize] = values[Y0 as usize];
    }

    fn save_state(&self, out: &mut Vec<f64>) {
        out.push(self.y);
    }

    fn restore_state(&mut self, state: &[f64]) -> Result<(), String> {
        match state {
            [y] if y.is_finite() => {
                self.y = *y;
                Ok(())
            }
            _ => Err("the lag's state is one finite number".into()),
        }
    }

    fn do_step(
        &mut self,
        step: Step,
        values: &[f64],
        _calculated: bool,
        _log: &mut dyn Log,
    ) -> Result<(), String> {
        // Exact for an input held over the step.
        let target = self.gain * values[U as usize];
        self.y = target + (self.y - target) * (-step.h / self.time_constant).exp();
        Ok(())
    }
}

fsmc_fmi_slave::export_fmu!(Lag, create);
