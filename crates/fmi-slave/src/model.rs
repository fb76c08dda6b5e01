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

/// The position of the first NaN or infinity in `block`. The usual block of four finite
/// values is one test: each `|v| <= f64::MAX` (false for NaN and ±∞), the four combined
/// without branches (two absolute values, two compares and a mask of packed pairs); the
/// position is looked for only when it fails. The compares' short chain matters: the
/// check follows the law's last division, and the call cannot finish before it.
#[inline(always)]
pub(crate) fn first_non_finite(block: &[f64]) -> Option<usize> {
    if let Ok([a, b, c, d]) = <&[f64; 4]>::try_from(block) {
        let max = f64::MAX;
        if (a.abs() <= max) & (b.abs() <= max) & (c.abs() <= max) & (d.abs() <= max) {
            return None;
        }
    }
    position_of_non_finite(block)
}

/// Where [`first_non_finite`] looks once its one test failed (cold, so that the usual
/// block of finite values falls through).
#[cold]
#[inline(never)]
fn position_of_non_finite(block: &[f64]) -> Option<usize> {
    block.iter().position(|value| !value.is_finite())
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

    /// [`Model::calculate`], then the position of the first of the store's first four
    /// values that is not finite (the FMI layer's check of a model whose calculated values
    /// are those four). A model does not implement this; a type that holds several models
    /// (an enum of them) forwards it to each, so that the check is compiled beside each
    /// model's calculation and tests the values it left in registers instead of reading
    /// them back from the store.
    #[inline(always)]
    fn calculate_first_four(&mut self, time: f64, values: &mut [f64]) -> Option<usize> {
        self.calculate(time, values);
        values.first_chunk::<4>().and_then(|b| first_non_finite(b))
    }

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

#[cfg(test)]
mod tests {
    use super::first_non_finite;

    #[test]
    fn first_non_finite_finds_nan_and_both_infinities_and_passes_every_finite_value() {
        let finite = [
            0.0,
            -0.0,
            1.0,
            -f64::MAX,
            f64::MAX,
            f64::MIN_POSITIVE,
            5e-324,
            -5e-324,
        ];
        let bad = [f64::NAN, -f64::NAN, f64::INFINITY, f64::NEG_INFINITY];
        for &a in &finite {
            assert_eq!(first_non_finite(&[a, 1.0, -2.0, a]), None, "{a:e}");
            for (k, &b) in bad.iter().enumerate() {
                for position in 0..4 {
                    let mut block = [a; 4];
                    block[position] = b;
                    block[(position + 1 + k) % 4] = bad[(k + 1) % 4];
                    let first = position.min((position + 1 + k) % 4);
                    assert_eq!(first_non_finite(&block), Some(first), "{block:?}");
                }
            }
        }
        // Blocks of other lengths take the general search.
        assert_eq!(first_non_finite(&[1.0, 2.0, f64::NAN]), Some(2));
        assert_eq!(first_non_finite(&[1.0; 7]), None);
    }
}
