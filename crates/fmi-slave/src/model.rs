//! What a model gives the generic FMI layer.

use super::time;
use super::variables::VariableTable;
use std::path::Path;

/// One communication step `[time, time + h)` as the FMI layer accepted it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Step {
    pub time: f64,
    pub h: f64,
    /// The tolerance the layer compared the communication point with
    /// ([`time::tolerance`]): a model that compares times with the step uses the same.
    pub tolerance: f64,
}

impl Step {
    #[inline]
    pub fn new(time: f64, h: f64) -> Step {
        Step {
            time,
            h,
            tolerance: time::tolerance(time, h),
        }
    }
}

/// Messages a model wants the host to see. Only called when something happens, so it may
/// allocate.
pub trait Log {
    fn warning(&mut self, message: &str);
    fn info(&mut self, message: &str);
}

/// A co-simulation model behind the FMI layer. The layer owns the value store
/// (`values[vr]`, laid out by [`Model::variables`]) and the state machine; the model owns its
/// internal state.
pub trait Model: Send {
    /// The table that also produced the modelDescription.xml.
    fn variables(&self) -> &VariableTable;

    /// Builds the internal state from the parameters in `values` (start of a run).
    /// A parameter set the model cannot use gives the reason.
    fn configure(&mut self, values: &[f64], log: &mut dyn Log) -> Result<(), String>;

    /// Writes every calculated output into `values` from the internal state, the inputs in
    /// `values` and `time`. It may keep what it computed for [`Model::do_step`] (see
    /// `calculated` there) but must not change the model's state otherwise. Must not
    /// allocate.
    fn calculate(&mut self, time: f64, values: &mut [f64]);

    /// Writes the outputs in Initialization Mode (the InitialUnknowns) into `values`, from the
    /// parameters and inputs in `values` alone (and `time`, the start time): the model is not
    /// configured in Initialization Mode (its parameters may still be inconsistent while the
    /// host sets them one by one; `configure` checks them at fmi2ExitInitializationMode).
    /// Must not allocate. The default is [`Model::calculate`].
    fn calculate_initial(&mut self, time: f64, values: &mut [f64]) {
        self.calculate(time, values);
    }

    /// Appends the internal state (what `configure` does not rebuild from the parameters) to
    /// `out` as numbers, for FMU state snapshots and their serialization.
    fn save_state(&self, out: &mut Vec<f64>);

    /// Restores a state written by `save_state`, after `configure` with the same parameters,
    /// for an instance at `times`. The state comes from the host and may be forged: it must
    /// be checked as strictly as the model checks its own inputs (and against `times`: a
    /// state that the steps from the start time to the time cannot have produced is refused).
    fn restore_state(&mut self, state: &[f64], times: RestoredTimes) -> Result<(), String>;

    /// Advances the internal state over `step` (from `time` to `time + h`) with the inputs
    /// in `values`. `calculated` is true when the last [`Model::calculate`] ran at this state
    /// with exactly these `values` (the outputs the host just read belong to them): a model
    /// may then reuse what it computed there instead of computing it again.
    /// Must not allocate on the normal path.
    fn do_step(
        &mut self,
        step: Step,
        values: &[f64],
        calculated: bool,
        log: &mut dyn Log,
    ) -> Result<(), String>;
}

/// The times of the instance whose FMU state is restored.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RestoredTimes {
    /// The start time of `fmi2SetupExperiment`.
    pub start: f64,
    /// The time the state was saved at (the start time before the first step).
    pub time: f64,
}

/// Creates models at `fmi2Instantiate`: checks the GUID against the resources it reads.
pub type ModelFactory<M> = fn(guid: &str, resources: Option<&Path>) -> Result<M, String>;
