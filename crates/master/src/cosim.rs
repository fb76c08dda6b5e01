//! The fixed-step Jacobi co-simulation loop, connections between participants and the
//! recorded trajectory.

use std::collections::HashMap;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use super::MasterError;
use super::fmu::{Fmu, InstanceHandle};
use super::log::{LogLevel, LogOutput};
use super::model_description::{ModelDescription, ScalarVariable, VariableKind};
use fsmc_fmi::{Causality, Variability};

/// One FMU instance taking part in a co-simulation.
pub struct Participant<'a> {
    /// The instance name, e.g. "FSMC"; also the prefix of its columns in the trajectory.
    pub name: String,
    /// The loaded FMU.
    pub fmu: &'a Fmu,
    /// Variables set by name after fmi2SetupExperiment, before initialization: Real ones with
    /// fmi2SetReal, Integer and Enumeration ones with fmi2SetInteger (the value must then be
    /// an integer in the `i32` range), Boolean ones with fmi2SetBoolean (1 or 0). [`Participant::add_parameter`] adds one given as text,
    /// e.g. an enumeration item by name.
    pub parameters: Vec<(String, f64)>,
}

impl Participant<'_> {
    /// The FMU file and the participant, for messages.
    fn origin(&self) -> String {
        format!("{} (participant {})", self.fmu.path().display(), self.name)
    }

    /// Adds a start value given as text, as on the command line: a number, or for an
    /// Enumeration variable the name of an item of its declared type (`law=smc`); see
    /// [`parameter_value`]. The error names the FMU file, the variable and, for an
    /// enumeration, its items.
    pub fn add_parameter(&mut self, variable: &str, text: &str) -> Result<(), MasterError> {
        let value = parameter_value(self.fmu.description(), variable, text).map_err(|message| {
            MasterError::Variable {
                origin: self.origin(),
                variable: variable.to_string(),
                message,
            }
        })?;
        self.parameters.push((variable.to_string(), value));
        Ok(())
    }
}

/// The number a start value given as text stands for. For an Enumeration variable whose
/// declared type has an item of that name, the item's value; otherwise the text must be a
/// number: an integer (in the range of `fmi2Integer`) for an Integer or Enumeration, and for
/// an Enumeration with known items the value of one of them (an Enumeration holds nothing
/// else). A Boolean takes `true`/`false` or `1`/`0` (1 and 0 returned). The variable must
/// exist.
pub fn parameter_value(
    description: &ModelDescription,
    variable: &str,
    text: &str,
) -> Result<f64, String> {
    let Some(found) = description.variable(variable) else {
        return Err("no such variable in the model description".into());
    };
    let text = text.trim();
    if found.kind == VariableKind::Boolean {
        return match text {
            "true" | "1" => Ok(1.0),
            "false" | "0" => Ok(0.0),
            _ => Err(format!(
                "{text:?} is not a Boolean value (true, false, 1 or 0)"
            )),
        };
    }
    if found.kind == VariableKind::String {
        return Err(
            "is a String variable; the master sets Real, Integer, Enumeration, Boolean and Int64 ones"
                .into(),
        );
    }
    let simple_type = description.declared_type(found);
    if found.kind == VariableKind::Enumeration
        && let Some(item) = simple_type.and_then(|t| t.item(text))
    {
        return Ok(item.value.into());
    }
    if let Ok(number) = text.parse::<f64>() {
        let integral = matches!(
            found.kind,
            VariableKind::Integer | VariableKind::Enumeration
        );
        if integral && fmi_integer(number).is_none() {
            return Err(format!(
                "{text:?} is not an integer (the variable is {:?})",
                found.kind
            ));
        }
        // The text, not the double: "9007199254740993" rounds to an integer, but another one.
        if found.kind == VariableKind::Int64
            && text
                .parse::<i64>()
                .map_or(exact_int64(number).is_none(), |i| {
                    i.unsigned_abs() > EXACT_IN_A_DOUBLE
                })
        {
            return Err(format!(
                "{text:?} is not an integer of at most 2^53 in magnitude (the variable is Int64; a value given to the master is a double, exact only up to 2^53)"
            ));
        }
        if let (VariableKind::Enumeration, Some(simple_type)) = (found.kind, simple_type)
            && !simple_type
                .items
                .iter()
                .any(|i| f64::from(i.value) == number)
        {
            return Err(format!(
                "{text} is not the value of an item of {} ({})",
                simple_type.name,
                simple_type.items_list()
            ));
        }
        return Ok(number);
    }
    Err(
        match (found.kind, simple_type, found.declared_type.as_deref()) {
            (VariableKind::Enumeration, Some(simple_type), _) => format!(
                "{text:?} is not an item of {} ({}), nor a number",
                simple_type.name,
                simple_type.items_list()
            ),
            (VariableKind::Enumeration, None, Some(declared)) => format!(
                "{text:?} is not a number, and the declared type {declared:?} is not in the TypeDefinitions"
            ),
            (VariableKind::Enumeration, None, None) => {
                format!("{text:?} is not a number, and the variable declares no type with items")
            }
            (kind, _, _) => format!("{text:?} is not a number (the variable is {kind:?})"),
        },
    )
}

/// `value` as an `fmi3Int64`, if it is an integer a double holds exactly (at most 2^53 in
/// magnitude: above, the double may already be another integer than the one written).
fn exact_int64(value: f64) -> Option<i64> {
    (value.fract() == 0.0 && value.abs() <= EXACT_IN_A_DOUBLE as f64).then_some(value as i64)
}

/// `value` as an `fmi2Integer`, if it is an integer in its 32-bit range.
fn fmi_integer(value: f64) -> Option<i32> {
    (value.fract() == 0.0 && value.abs() <= f64::from(i32::MAX)).then_some(value as i32)
}

/// Output `from` of one participant feeds input `to` (participant index, value reference).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Connection {
    /// (participant index, value reference of an output)
    pub from: (usize, u32),
    /// (participant index, value reference of an input)
    pub to: (usize, u32),
    /// The type of both ends (FMI 2.0 value references are unique per type only): Real,
    /// Integer or Enumeration (passed with fmi2GetInteger / fmi2SetInteger, the two may be
    /// mixed), or Boolean.
    pub kind: VariableKind,
}

impl Connection {
    /// A connection between Real variables.
    pub fn real(from: (usize, u32), to: (usize, u32)) -> Connection {
        Connection {
            from,
            to,
            kind: VariableKind::Real,
        }
    }
}

/// How the master passes a value: which FMI get/set pair carries it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
enum Transport {
    Real,
    Integer,
    /// FMI 3.0 Int64 variables, carried as `i64` (exact).
    Int64,
    Boolean,
}

impl Transport {
    /// None for String variables, which are neither recorded nor connected.
    fn of(kind: VariableKind) -> Option<Transport> {
        match kind {
            VariableKind::Real => Some(Transport::Real),
            VariableKind::Integer | VariableKind::Enumeration => Some(Transport::Integer),
            VariableKind::Int64 => Some(Transport::Int64),
            VariableKind::Boolean => Some(Transport::Boolean),
            // The other FMI 3.0 types are listed only.
            VariableKind::String | VariableKind::Other => None,
        }
    }
}

/// What the master does when an FMU hands out NaN or an infinity.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum NonFinite {
    /// The run stops with an error naming the FMU, the variable and the time (the rows before
    /// it are kept): a NaN passed on to connected inputs would poison every other FMU and
    /// the rest of the trajectory, and is almost always a model that left its valid range.
    #[default]
    Error,
    /// The value is recorded and passed on; the first NaN or infinity of each variable is
    /// reported on the log output.
    Warn,
}

/// Simulation options of [`run_jacobi`]; [`Options::new`] gives the defaults.
pub struct Options {
    /// Start time.
    pub start: f64,
    /// Stop time: the last communication point (see [`TimeGrid`]).
    pub stop: f64,
    /// Communication step size.
    pub step: f64,
    /// Called after each recorded row with the fraction done (0 to 1).
    pub progress: Option<Box<dyn FnMut(f64)>>,
    /// NaN and infinite outputs.
    pub non_finite: NonFinite,
    /// Treat an FMI function's fmi2Warning as an error (a strict host). Otherwise it is
    /// reported on the log output and the run goes on.
    pub warnings_are_errors: bool,
    /// Where the FMUs' log messages and the master's warnings go (default: stderr, warnings
    /// and errors).
    pub log: Arc<LogOutput>,
    /// When set (e.g. by a signal handler), the run stops before the next step with
    /// [`MasterError::Interrupted`], keeping the rows computed so far.
    pub cancel: Option<Arc<AtomicBool>>,
    /// The recorded columns, `Participant.variable` each (any Real, Integer, Enumeration,
    /// Boolean or Int64 variable, of any causality), in this order. `None`: every such output
    /// of every participant. A column holds doubles: an Int64 beyond 2^53 is recorded as the
    /// nearest one (and reported once); connections pass Int64 values exactly.
    pub record: Option<Vec<String>>,
    /// Record every this many seconds instead of at every communication point: a whole
    /// number of steps (else the run is refused); the stop time is always recorded.
    pub output_interval: Option<f64>,
}

impl Options {
    /// A run from `start` to `stop` with steps of `step`; errors on NaN, warnings reported,
    /// the log to stderr.
    pub fn new(start: f64, stop: f64, step: f64) -> Options {
        Options {
            start,
            stop,
            step,
            progress: None,
            non_finite: NonFinite::Error,
            warnings_are_errors: false,
            log: Arc::new(LogOutput::stderr(LogLevel::Warning)),
            cancel: None,
            record: None,
            output_interval: None,
        }
    }
}

/// A run that failed, with what it computed before: the rows of the communication points
/// that were complete (empty if it failed before the first).
#[derive(Debug)]
pub struct RunError {
    /// Why the run failed.
    pub error: MasterError,
    /// The rows recorded before the failure.
    pub partial: Trajectory,
    /// Whether every communication point was recorded (the failure came at
    /// `fmi2Terminate`).
    pub completed: bool,
}

impl std::fmt::Display for RunError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.error.fmt(f)
    }
}

impl std::error::Error for RunError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        Some(&self.error)
    }
}

impl From<MasterError> for Box<RunError> {
    /// A failure before the first communication point.
    fn from(error: MasterError) -> Box<RunError> {
        Box::new(RunError {
            error,
            partial: Trajectory::default(),
            completed: false,
        })
    }
}

/// The smallest communication step, in units in the last place of the largest time of the
/// run: shorter steps would put time stamps `t_k = start + k·h` off by more than 0.05 % of
/// the step (and below one unit no two of them would differ at all).
pub const MIN_STEP_IN_ULPS: f64 = 1024.0;

/// The spacing of doubles at `x`.
fn ulp(x: f64) -> f64 {
    let x = x.abs();
    if x < f64::MIN_POSITIVE {
        return f64::from_bits(1);
    }
    f64::from_bits(x.to_bits() + 1) - x
}

/// The communication points of a run: `t_k = start + k·step` for `k = 0..full_steps`,
/// computed from the integer `k` (no accumulated rounding), and the stop time as the last
/// point, reached by a full step when `stop − start` is a multiple of the step (to rounding),
/// else by one shorter last step, which only FMUs that declare
/// `canHandleVariableCommunicationStepSize` get.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimeGrid {
    pub start: f64,
    pub stop: f64,
    pub step: f64,
    /// The number of steps of length `step`.
    pub full_steps: u64,
    /// The shorter last step, if `stop − start` is not a multiple of `step`.
    pub last_step: Option<f64>,
}

impl TimeGrid {
    /// The grid from `start` to `stop`, or why there is none. `variable_steps`: whether every
    /// FMU can take a shorter last step (otherwise a stop time between two points is
    /// refused, with the steps that would fit).
    pub fn new(start: f64, stop: f64, step: f64, variable_steps: bool) -> Result<TimeGrid, String> {
        if !(start.is_finite() && stop.is_finite() && step.is_finite()) {
            return Err(format!(
                "start = {start:e}, stop = {stop:e} and step = {step:e} must be finite"
            ));
        }
        if step <= 0.0 {
            return Err(format!("the step size must be positive, got {step:e}"));
        }
        if stop < start {
            return Err(format!(
                "the stop time {stop:e} is before the start time {start:e}"
            ));
        }
        let resolution = ulp(start.abs().max(stop.abs()));
        if step < MIN_STEP_IN_ULPS * resolution {
            return Err(format!(
                "the step {step:e} s is below the resolution of the time around {:e} s (doubles there are {resolution:e} s apart; a step must be at least {MIN_STEP_IN_ULPS} times that, {:e} s, for the time stamps to be right)",
                start.abs().max(stop.abs()),
                MIN_STEP_IN_ULPS * resolution
            ));
        }
        let span = stop - start;
        let ratio = (span / step).floor();
        if ratio > f64::from(u32::MAX) {
            return Err(format!(
                "{ratio:e} steps of {step:e} s from {start:e} to {stop:e} are too many"
            ));
        }
        // Rounding, not a step: a millionth of the step plus a few units in the last place.
        let tolerance = 1e-6 * step + 4.0 * resolution;
        let mut full_steps = ratio as u64;
        let mut remainder = stop - (start + full_steps as f64 * step);
        if (remainder - step).abs() <= tolerance {
            full_steps += 1;
            remainder = 0.0;
        }
        if remainder.abs() <= tolerance {
            return Ok(TimeGrid {
                start,
                stop,
                step,
                full_steps,
                last_step: None,
            });
        }
        if !variable_steps {
            let steps = full_steps + 1;
            return Err(format!(
                "stop − start = {span:e} s is not a multiple of the step {step:e} s ({full_steps} steps end at {:e} s), and a shorter last step to the stop time needs every FMU to declare canHandleVariableCommunicationStepSize: use a step that divides it, e.g. {:e} s ({steps} steps)",
                start + full_steps as f64 * step,
                span / steps as f64
            ));
        }
        if remainder < MIN_STEP_IN_ULPS * resolution {
            return Err(format!(
                "the last step to the stop time {stop:e} s would be {remainder:e} s, below the resolution of the time there: give a stop time that is a multiple of the step"
            ));
        }
        Ok(TimeGrid {
            start,
            stop,
            step,
            full_steps,
            last_step: Some(remainder),
        })
    }

    /// The number of steps (and one less than the number of communication points).
    pub fn steps(&self) -> u64 {
        self.full_steps + u64::from(self.last_step.is_some())
    }

    /// Communication point `k` (`0..=steps()`): the last is the stop time exactly.
    pub fn time(&self, k: u64) -> f64 {
        if k >= self.steps() {
            self.stop
        } else {
            // `k` < 2^32 here (`new` refuses more steps), so through i64 is the same value,
            // converted with one instruction instead of the unsigned conversion's branches.
            self.start + k as i64 as f64 * self.step
        }
    }

    /// The length of step `k` (from point `k` to `k + 1`).
    pub fn step_size(&self, k: u64) -> f64 {
        match self.last_step {
            Some(last) if k == self.full_steps => last,
            _ => self.step,
        }
    }
}

/// The most memory a run's trajectory may take: a run that would need more is refused before
/// it starts, with its size, instead of ending in an allocation failure (which aborts the
/// process) or the out-of-memory killer hours later.
pub const MAX_TRAJECTORY_BYTES: u64 = 4 << 30;

/// An empty trajectory with room for `rows` rows of `names`, or why there is none.
fn reserve_trajectory(names: Vec<String>, rows: u64) -> Result<Trajectory, MasterError> {
    let recorded = names.len();
    let columns = recorded as u64 + 1;
    let bytes = rows.saturating_mul(columns).saturating_mul(8);
    let too_big = |what: &str| MasterError::Options {
        message: format!(
            "{rows} communication points of {columns} values (time and {recorded} variables) need {:.1} GiB, {what}: use a larger step or a shorter run",
            bytes as f64 / (1u64 << 30) as f64
        ),
    };
    if bytes > MAX_TRAJECTORY_BYTES {
        return Err(too_big(&format!(
            "more than the {} GiB a trajectory may take",
            MAX_TRAJECTORY_BYTES >> 30
        )));
    }
    Trajectory::try_with_capacity(names, rows as usize)
        .map_err(|_| too_big("which this machine cannot allocate"))
}

/// The Real outputs of all participants at every communication point: one row of
/// `names().len()` values per time point, stored row-major in one flat buffer (one allocation
/// for a whole run when the number of rows is known, see [`Trajectory::try_with_capacity`]).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Trajectory {
    /// "Participant.variable" of every column, participant order then modelDescription order.
    names: Vec<String>,
    /// The time points, one per row (for a run: t_k = start + k·step).
    time: Vec<f64>,
    /// Row k is `values[k·names.len()..(k + 1)·names.len()]`.
    values: Vec<f64>,
}

impl Trajectory {
    /// An empty trajectory with these columns.
    pub fn new(names: Vec<String>) -> Self {
        Trajectory {
            names,
            time: Vec::new(),
            values: Vec::new(),
        }
    }

    /// An empty trajectory with these columns and room for `rows` rows, or the allocation
    /// error (a caller can refuse a run too large for memory instead of aborting).
    pub fn try_with_capacity(
        names: Vec<String>,
        rows: usize,
    ) -> Result<Self, std::collections::TryReserveError> {
        let mut trajectory = Self::new(names);
        trajectory
            .values
            .try_reserve_exact(rows.saturating_mul(trajectory.names.len()))?;
        trajectory.time.try_reserve_exact(rows)?;
        Ok(trajectory)
    }

    /// The column names, without "time".
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The time point of every row.
    pub fn time(&self) -> &[f64] {
        &self.time
    }

    /// The number of rows (time points).
    pub fn len(&self) -> usize {
        self.time.len()
    }

    /// Whether there is no row.
    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }

    /// Row `k`: one value per name. Panics if `k >= len()`.
    pub fn row(&self, k: usize) -> &[f64] {
        assert!(
            k < self.len(),
            "row {k} of a trajectory of {} rows",
            self.len()
        );
        let width = self.names.len();
        &self.values[k * width..(k + 1) * width]
    }

    /// The rows in time order.
    pub fn rows(&self) -> impl ExactSizeIterator<Item = &[f64]> + DoubleEndedIterator + '_ {
        // Not `chunks_exact`: a trajectory without columns still has rows.
        (0..self.len()).map(|k| self.row(k))
    }

    /// Appends the row of time `t`. Panics unless `row` has one value per name.
    pub fn push_row(&mut self, t: f64, row: &[f64]) {
        assert_eq!(
            row.len(),
            self.names.len(),
            "a row of {} values for {} columns",
            row.len(),
            self.names.len()
        );
        self.time.push(t);
        self.values.extend_from_slice(row);
    }

    /// Appends the row of time `t` from its values in column order, without a copy in
    /// between. Panics unless there is one value per name.
    #[inline]
    pub fn push_row_values(&mut self, t: f64, values: impl Iterator<Item = f64>) {
        let before = self.values.len();
        self.values.extend(values);
        assert_eq!(
            self.values.len() - before,
            self.names.len(),
            "a row of {} values for {} columns",
            self.values.len() - before,
            self.names.len()
        );
        self.time.push(t);
    }

    /// Appends the row of time `t` from the values read: `reals`, the run's row of Real
    /// values, and the other types' values in `recorded` (reserved capacity: no allocation).
    /// Inlined into the step loop: out of line it costs a tenth of the master's own work.
    #[inline(always)]
    fn push_row_pieces(&mut self, t: f64, pieces: &[Piece], reals: &[f64], recorded: &[Recorded]) {
        let before = self.values.len();
        for piece in pieces {
            match *piece {
                Piece::Reals { start, len } => {
                    self.values.extend_from_slice(&reals[start..start + len])
                }
                Piece::Single(participant, slot) => {
                    self.values.push(recorded[participant].value(slot))
                }
            }
        }
        debug_assert_eq!(self.values.len() - before, self.names.len());
        self.time.push(t);
    }

    /// Appends a row given in pieces (one per participant), without a copy in between.
    #[inline]
    pub fn push_row_from<'a>(&mut self, t: f64, pieces: impl Iterator<Item = &'a [f64]>) {
        let before = self.values.len();
        for piece in pieces {
            self.values.extend_from_slice(piece);
        }
        assert_eq!(
            self.values.len() - before,
            self.names.len(),
            "a row of {} values for {} columns",
            self.values.len() - before,
            self.names.len()
        );
        self.time.push(t);
    }

    /// Writes `"time","A.x",...` then one line per row, values in Rust's shortest round-trip
    /// formatting (`NaN`, `inf` and `-inf` for the non-finite ones). The names are quoted as
    /// RFC 4180 says: a quote is doubled, and a comma or a line break inside the quotes is
    /// part of the name (pandas and Python's csv module read it so, and so does
    /// `fsmc::regression::read_csv`). The file is written to a temporary name and renamed
    /// into place when complete.
    pub fn write_csv(&self, path: &Path) -> std::io::Result<()> {
        fsmc_files::write_atomically(path, |out| {
            let mut line = String::from("\"time\"");
            for name in &self.names {
                let _ = write!(line, ",\"{}\"", name.replace('"', "\"\""));
            }
            writeln!(out, "{line}")?;
            for (t, row) in self.time.iter().zip(self.rows()) {
                line.clear();
                let _ = write!(line, "{t}");
                for value in row {
                    let _ = write!(line, ",{value}");
                }
                writeln!(out, "{line}")?;
            }
            Ok(())
        })
    }

    /// The column of this name ("time" gives the time points).
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        if name == "time" {
            return Some(self.time.clone());
        }
        let index = self.names.iter().position(|n| n == name)?;
        let width = self.names.len();
        Some(
            self.values
                .iter()
                .skip(index)
                .step_by(width)
                .copied()
                .collect(),
        )
    }
}

/// Connects every output of each participant to the input of the same name and type (Real;
/// Integer or Enumeration; Boolean) of every *other* participant. Order: source participant,
/// then output order, then destination participant.
pub fn connect_by_name(participants: &[Participant]) -> Vec<Connection> {
    let descriptions: Vec<&ModelDescription> =
        participants.iter().map(|p| p.fmu.description()).collect();
    connect_descriptions_by_name(&descriptions)
}

/// [`connect_by_name`] on bare model descriptions (participant i = `descriptions[i]`).
pub fn connect_descriptions_by_name(descriptions: &[&ModelDescription]) -> Vec<Connection> {
    // The inputs of each participant by name (a lookup per output, not a scan).
    let inputs: Vec<HashMap<&str, &ScalarVariable>> = descriptions
        .iter()
        .map(|d| d.inputs().map(|v| (v.name.as_str(), v)).collect())
        .collect();
    let mut connections = Vec::new();
    for (i, source) in descriptions.iter().enumerate() {
        for output in source.outputs() {
            let Some(transport) = Transport::of(output.kind) else {
                continue;
            };
            for (j, destination) in inputs.iter().enumerate() {
                if i == j {
                    continue;
                }
                if let Some(input) = destination.get(output.name.as_str())
                    && Transport::of(input.kind) == Some(transport)
                {
                    connections.push(Connection {
                        from: (i, output.value_reference),
                        to: (j, input.value_reference),
                        kind: output.kind,
                    });
                }
            }
        }
    }
    connections
}

/// Resolves "Participant.variable" to (index, variable), or says why not.
fn resolve<'p>(
    side: &str,
    participants: &[(&str, &'p ModelDescription)],
) -> Result<(usize, &'p ScalarVariable), String> {
    let side = side.trim();
    let Some((participant, variable)) = side.split_once('.') else {
        return Err(format!("{side:?} is not of the form Participant.variable"));
    };
    let Some(index) = participants.iter().position(|(n, _)| *n == participant) else {
        let known: Vec<&str> = participants.iter().map(|(n, _)| *n).collect();
        return Err(format!(
            "no participant named {participant:?} (participants: {})",
            known.join(", ")
        ));
    };
    let description = participants[index].1;
    let Some(found) = description.variable(variable) else {
        return Err(format!(
            "{participant} (model {}) has no variable {variable:?}",
            description.model_name
        ));
    };
    if found.kind == VariableKind::String {
        return Err(format!(
            "{participant}.{variable} is a String variable; Real, Integer, Enumeration, Boolean and Int64 variables can be connected"
        ));
    }
    Ok((index, found))
}

/// Parses `Plant.x[1]=FSMC.x[1]`: an output of one participant feeds an input of the same
/// type (Real; Integer or Enumeration; Boolean).
/// Participant names never contain '.', variable names may (and may even contain '=': the
/// split is the one `=` at which both sides resolve).
pub fn parse_connection(
    spec: &str,
    participants: &[Participant],
) -> Result<Connection, MasterError> {
    let table: Vec<(&str, &ModelDescription)> = participants
        .iter()
        .map(|p| (p.name.as_str(), p.fmu.description()))
        .collect();
    parse_connection_between(spec, &table)
}

/// [`parse_connection`] on (participant name, model description) pairs.
pub fn parse_connection_between(
    spec: &str,
    participants: &[(&str, &ModelDescription)],
) -> Result<Connection, MasterError> {
    let error = |message: String| MasterError::Connection {
        spec: spec.to_string(),
        message,
    };
    let splits: Vec<usize> = spec.match_indices('=').map(|(i, _)| i).collect();
    if splits.is_empty() {
        return Err(error("expected Source.output=Destination.input".into()));
    }
    let mut first_error = None;
    let mut found = Vec::new();
    for &at in &splits {
        match (
            resolve(&spec[..at], participants),
            resolve(&spec[at + 1..], participants),
        ) {
            (Ok(from), Ok(to)) => found.push((from, to)),
            (Err(e), _) | (_, Err(e)) => {
                first_error.get_or_insert(e);
            }
        }
    }
    let ((from_index, from), (to_index, to)) = match found.len() {
        1 => found.pop().expect("one element"),
        0 => return Err(error(first_error.unwrap_or_default())),
        _ => {
            return Err(error(
                "ambiguous: more than one '=' splits it into two variables".into(),
            ));
        }
    };
    if from.causality != Causality::Output {
        return Err(error(format!(
            "the source {:?} has causality {}, expected output",
            from.name, from.causality
        )));
    }
    if to.causality != Causality::Input {
        return Err(error(format!(
            "the destination {:?} has causality {}, expected input",
            to.name, to.causality
        )));
    }
    if Transport::of(from.kind) != Transport::of(to.kind) {
        return Err(error(format!(
            "the source {:?} is {:?} and the destination {:?} is {:?}: only variables of one type are connected (Integer and Enumeration count as one)",
            from.name, from.kind, to.name, to.kind
        )));
    }
    if let (Some(from_unit), Some(to_unit)) = (&from.unit, &to.unit)
        && from_unit != to_unit
    {
        return Err(error(format!(
            "the units differ: the source {:?} is in {from_unit:?}, the destination {:?} in {to_unit:?}; the master does not convert units",
            from.name, to.name
        )));
    }
    Ok(Connection {
        from: (from_index, from.value_reference),
        to: (to_index, to.value_reference),
        kind: from.kind,
    })
}

/// What the master reads of one participant at every communication point: the Real outputs
/// that feed inputs and every recorded variable, one FMI call per type.
struct Recorded {
    /// Real variables: value references (first the recorded ones, in column order, then
    /// connected outputs that are not recorded).
    vrs: Vec<u32>,
    /// Their names, for messages.
    names: Vec<String>,
    /// Where their values sit in the run's row of Real values, which holds every
    /// participant's in turn (set by [`lay_out`] before the loop): the value of `vrs[k]` is
    /// `row[offset + k]`. One row for all makes the recorded columns of FMUs with Real
    /// outputs only one run of values, copied at once.
    offset: usize,
    /// The Real outputs that feed some input (indices into `vrs`), and the others.
    connected: Vec<usize>,
    connected_other: Vec<Slot>,
    /// One per value of `vrs`: all ones for a connected output, zero for the others (set by
    /// [`lay_out`]), so that a read again compares the connected values in the same pass
    /// that checks and stores them all.
    connected_mask: Vec<u64>,
    /// What a read again reads into (one per value of `vrs`, sized before the loop), before
    /// it is compared with the row and stored there.
    fresh: Vec<f64>,
    /// The connected outputs of the other types before a read again (one per
    /// `connected_other`, sized before the loop), to see whether the read changed them.
    previous_other: Vec<i64>,
    /// Whether a non-finite value of each was reported already.
    reported: Vec<bool>,
    /// Recorded Integer and Enumeration variables (read with fmi2GetInteger).
    integer_vrs: Vec<u32>,
    integers: Vec<i32>,
    /// Recorded Boolean variables (read with fmi2GetBoolean).
    boolean_vrs: Vec<u32>,
    booleans: Vec<i32>,
    /// Int64 variables (FMI 3.0, read with fmi3GetInt64), their names, and whether a value
    /// beyond 2^53 (which a column of doubles cannot hold exactly) was reported already.
    int64_vrs: Vec<u32>,
    int64s: Vec<i64>,
    int64_names: Vec<String>,
    int64_reported: Vec<bool>,
}

impl Recorded {
    fn new() -> Recorded {
        Recorded {
            vrs: Vec::new(),
            names: Vec::new(),
            offset: 0,
            connected: Vec::new(),
            connected_other: Vec::new(),
            connected_mask: Vec::new(),
            fresh: Vec::new(),
            previous_other: Vec::new(),
            reported: Vec::new(),
            integer_vrs: Vec::new(),
            integers: Vec::new(),
            boolean_vrs: Vec::new(),
            booleans: Vec::new(),
            int64_vrs: Vec::new(),
            int64s: Vec::new(),
            int64_names: Vec::new(),
            int64_reported: Vec::new(),
        }
    }

    /// Adds a variable to the read set (once) and returns where its value sits.
    fn add(&mut self, variable: &ScalarVariable) -> Slot {
        let vr = variable.value_reference;
        match variable.kind {
            VariableKind::Integer | VariableKind::Enumeration => {
                let (at, new) = position_or_push(&mut self.integer_vrs, vr);
                if new {
                    self.integers.push(0);
                }
                Slot::Integer(at)
            }
            VariableKind::Boolean => {
                let (at, new) = position_or_push(&mut self.boolean_vrs, vr);
                if new {
                    self.booleans.push(0);
                }
                Slot::Boolean(at)
            }
            VariableKind::Int64 => {
                let (at, new) = position_or_push(&mut self.int64_vrs, vr);
                if new {
                    self.int64s.push(0);
                    self.int64_names.push(variable.name.clone());
                    self.int64_reported.push(false);
                }
                Slot::Int64(at)
            }
            // Strings are refused before (`recorded_columns`).
            _ => {
                let (at, new) = position_or_push(&mut self.vrs, vr);
                if new {
                    self.names.push(variable.name.clone());
                    self.reported.push(false);
                }
                Slot::Real(at)
            }
        }
    }

    /// Whether Integer, Enumeration, Boolean or Int64 variables are read.
    fn reads_other_types(&self) -> bool {
        !(self.integer_vrs.is_empty() && self.boolean_vrs.is_empty() && self.int64_vrs.is_empty())
    }

    /// The value in an Integer, Boolean or Int64 `slot`, exact.
    #[inline(always)]
    fn integer(&self, slot: Slot) -> i64 {
        match slot {
            Slot::Integer(at) => self.integers[at].into(),
            Slot::Boolean(at) => self.booleans[at].into(),
            Slot::Int64(at) => self.int64s[at],
            Slot::Real(_) => unreachable!("a Real slot feeds a Real input"),
        }
    }

    /// The value in an Integer, Boolean or Int64 `slot`, as a number of the trajectory
    /// (integers and booleans are exact); Real values are in the run's row.
    #[inline(always)]
    fn value(&self, slot: Slot) -> f64 {
        match slot {
            Slot::Real(_) => unreachable!("Real values are recorded from the row"),
            Slot::Integer(at) => f64::from(self.integers[at]),
            Slot::Boolean(at) => f64::from(u8::from(self.booleans[at] != 0)),
            // The nearest double: exact up to 2^53 (larger values are reported).
            Slot::Int64(at) => self.int64s[at] as f64,
        }
    }
}

/// The index of `vr` in `vrs`, appended if it is not there, and whether it was.
fn position_or_push(vrs: &mut Vec<u32>, vr: u32) -> (usize, bool) {
    match vrs.iter().position(|&v| v == vr) {
        Some(at) => (at, false),
        None => {
            vrs.push(vr);
            (vrs.len() - 1, true)
        }
    }
}

/// Places every participant's Real values in the run's row of Real values (participant
/// order, each in the order of its `vrs`), and points the connections into it; returns the
/// row's length. After every variable is added, before the loop.
fn lay_out(recorded: &mut [Recorded], inputs: &mut [Inputs]) -> usize {
    let mut offset = 0;
    for outputs in recorded.iter_mut() {
        outputs.offset = offset;
        offset += outputs.vrs.len();
        outputs.connected_mask = vec![0; outputs.vrs.len()];
        for &at in &outputs.connected {
            outputs.connected_mask[at] = u64::MAX;
        }
        outputs.fresh = vec![0.0; outputs.vrs.len()];
        outputs.previous_other = vec![0; outputs.connected_other.len()];
    }
    for destination in inputs.iter_mut() {
        destination.real_from = RowPositions::new(
            (destination.real.sources.iter()).map(|&(i, at)| recorded[i].offset + at),
        );
    }
    offset
}

/// Where a participant's Real inputs come from in the run's row of Real values. Usually
/// that is one run of consecutive positions in the inputs' order (a participant's outputs as
/// they are laid out), which the set call takes as it is, a slice of the row; otherwise the
/// values are gathered from their positions first.
#[derive(Debug, Clone, PartialEq, Eq)]
enum RowPositions {
    Run { start: usize, len: usize },
    Scattered(Vec<usize>),
}

impl Default for RowPositions {
    fn default() -> Self {
        RowPositions::Run { start: 0, len: 0 }
    }
}

impl RowPositions {
    fn new(positions: impl Iterator<Item = usize>) -> RowPositions {
        let positions: Vec<usize> = positions.collect();
        match positions.first() {
            None => RowPositions::default(),
            Some(&start) if positions.iter().zip(start..).all(|(&at, next)| at == next) => {
                RowPositions::Run {
                    start,
                    len: positions.len(),
                }
            }
            Some(_) => RowPositions::Scattered(positions),
        }
    }
}

/// A recorded column: its participant and where its value sits.
type Column = (usize, Slot);

/// Consecutive columns of a row: a run of the run's row of Real values (copied as one
/// slice; the default columns of FMUs with Real outputs only are one such run), or one
/// Integer or Boolean value.
#[derive(Debug, Clone, Copy)]
enum Piece {
    Reals { start: usize, len: usize },
    Single(usize, Slot),
}

/// The columns as pieces, runs of Real values merged (after [`lay_out`]).
fn pieces(columns: &[Column], recorded: &[Recorded]) -> Vec<Piece> {
    let mut pieces: Vec<Piece> = Vec::new();
    for &(i, slot) in columns {
        let in_row = match slot {
            Slot::Real(at) => recorded[i].offset + at,
            slot => {
                pieces.push(Piece::Single(i, slot));
                continue;
            }
        };
        if let Some(Piece::Reals { start, len }) = pieces.last_mut()
            && *start + *len == in_row
        {
            *len += 1;
            continue;
        }
        pieces.push(Piece::Reals {
            start: in_row,
            len: 1,
        });
    }
    pieces
}

/// Where a recorded column's value sits in its participant's [`Recorded`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Slot {
    Real(usize),
    Integer(usize),
    Boolean(usize),
    Int64(usize),
}

/// The connected inputs of one participant of one type.
struct Feed<S, T> {
    /// Input value references, in connection order.
    vrs: Vec<u32>,
    /// For each: (source participant, where its value sits).
    sources: Vec<(usize, S)>,
    /// The values passed in the set call, one per input: sized with the feed, then written in
    /// place at every communication point (no allocation and no resizing in the loop).
    values: Vec<T>,
}

impl<S, T: Default> Feed<S, T> {
    fn push(&mut self, vr: u32, source: (usize, S)) {
        self.vrs.push(vr);
        self.sources.push(source);
        self.values.push(T::default());
    }
}

impl<S, T> Default for Feed<S, T> {
    fn default() -> Self {
        Feed {
            vrs: Vec::new(),
            sources: Vec::new(),
            values: Vec::new(),
        }
    }
}

/// The connected inputs of one participant.
#[derive(Default)]
struct Inputs {
    /// Real inputs: the sources are indices into the source's Real values.
    real: Feed<usize, f64>,
    /// The Real inputs' sources as positions in the run's row of Real values (set by
    /// [`lay_out`]).
    real_from: RowPositions,
    integer: Feed<Slot, i32>,
    boolean: Feed<Slot, i32>,
    int64: Feed<Slot, i64>,
    /// (type, input value reference) → its source, to refuse a second one.
    by_vr: HashMap<(Transport, u32), (usize, Slot)>,
    /// The participants that feed these inputs, each once.
    source_participants: Vec<usize>,
}

impl Inputs {
    fn is_empty(&self) -> bool {
        self.by_vr.is_empty()
    }

    /// Whether any input is an Integer, Enumeration, Boolean or Int64 one.
    fn has_other_types(&self) -> bool {
        !(self.integer.vrs.is_empty() && self.boolean.vrs.is_empty() && self.int64.vrs.is_empty())
    }
}

/// Sets the inputs of `destination` to the recorded outputs they are connected to. Without
/// `OTHER_TYPES` (no Integer, Boolean or Int64 feed in the whole run, decided once before the
/// loop) only the Real feed is looked at.
#[inline(always)]
fn set_inputs<const OTHER_TYPES: bool>(
    instance: &mut InstanceHandle<'_>,
    destination: &mut Inputs,
    reals: &[f64],
    recorded: &[Recorded],
) -> Result<(), MasterError> {
    let real = &mut destination.real;
    if !real.vrs.is_empty() {
        match &destination.real_from {
            // The values are in the row already, in the inputs' order: no copy.
            &RowPositions::Run { start, len } => {
                instance.set_real(&real.vrs, &reals[start..][..len])?
            }
            RowPositions::Scattered(from) => {
                for (value, &at) in real.values.iter_mut().zip(from) {
                    *value = reals[at];
                }
                instance.set_real(&real.vrs, &real.values)?;
            }
        }
    }
    if !OTHER_TYPES {
        return Ok(());
    }
    if !destination.integer.vrs.is_empty() {
        integer_values(&mut destination.integer, recorded);
        instance.set_integer(&destination.integer.vrs, &destination.integer.values)?;
    }
    if !destination.boolean.vrs.is_empty() {
        integer_values(&mut destination.boolean, recorded);
        instance.set_boolean(&destination.boolean.vrs, &destination.boolean.values)?;
    }
    if !destination.int64.vrs.is_empty() {
        integer_values(&mut destination.int64, recorded);
        instance.set_int64(&destination.int64.vrs, &destination.int64.values)?;
    }
    Ok(())
}

/// The values of an Integer, Boolean or Int64 feed, into its buffer. A feed's sources are of
/// its own transport, so each value fits `T`.
#[inline(always)]
fn integer_values<T: TryFrom<i64>>(feed: &mut Feed<Slot, T>, recorded: &[Recorded]) {
    for (value, &(i, slot)) in feed.values.iter_mut().zip(&feed.sources) {
        *value = T::try_from(recorded[i].integer(slot))
            .unwrap_or_else(|_| unreachable!("an Integer or Boolean source holds an i32"));
    }
}

/// Reads the variables of `instance` in `outputs` at time `t` and applies the policy for
/// non-finite values. Without `OTHER_TYPES` (no participant reads Integer, Boolean or Int64
/// variables, decided once before the loop) only `fmi2GetReal` is called.
#[inline(always)]
fn read_outputs<const OTHER_TYPES: bool>(
    instance: &mut InstanceHandle<'_>,
    outputs: &mut Recorded,
    reals: &mut [f64],
    t: f64,
    policy: NonFinite,
) -> Result<(), MasterError> {
    let values = &mut reals[outputs.offset..][..outputs.vrs.len()];
    instance.get_real(&outputs.vrs, values)?;
    if OTHER_TYPES {
        read_other_types(instance, outputs, t)?;
    }
    // Without an early exit: a few values, tested branch-free, then one branch.
    if values.iter().fold(false, |any, v| any | !v.is_finite()) {
        non_finite_outputs(instance, outputs, values, t, policy)
    } else {
        Ok(())
    }
}

/// Reads the Integer, Boolean and Int64 variables of `instance` in `outputs` at time `t`.
#[inline(always)]
fn read_other_types(
    instance: &mut InstanceHandle<'_>,
    outputs: &mut Recorded,
    t: f64,
) -> Result<(), MasterError> {
    if !outputs.integer_vrs.is_empty() {
        instance.get_integer(&outputs.integer_vrs, &mut outputs.integers)?;
    }
    if !outputs.boolean_vrs.is_empty() {
        instance.get_boolean(&outputs.boolean_vrs, &mut outputs.booleans)?;
    }
    if !outputs.int64_vrs.is_empty() {
        instance.get_int64(&outputs.int64_vrs, &mut outputs.int64s)?;
        if outputs
            .int64s
            .iter()
            .any(|v| v.unsigned_abs() > EXACT_IN_A_DOUBLE)
        {
            beyond_a_double(instance, outputs, t);
        }
    }
    Ok(())
}

/// The largest magnitude up to which every integer is a double: 2^53.
const EXACT_IN_A_DOUBLE: u64 = 1 << 53;

/// Reports (once per variable) Int64 values that a column of the trajectory, which holds
/// doubles, can only hold rounded; connections pass them on exactly.
#[cold]
#[inline(never)]
fn beyond_a_double(instance: &InstanceHandle<'_>, outputs: &mut Recorded, t: f64) {
    for (at, &value) in outputs.int64s.iter().enumerate() {
        if value.unsigned_abs() <= EXACT_IN_A_DOUBLE || outputs.int64_reported[at] {
            continue;
        }
        outputs.int64_reported[at] = true;
        let line = format!(
            "warning: {}: instance {:?}: Int64 {:?} is {value} at t = {t}, beyond 2^53: a recorded column holds it as the nearest double, {:e} (connected inputs get it exactly; reported once per variable)",
            instance.fmu().path().display(),
            instance.name(),
            outputs.int64_names[at],
            value as f64
        );
        instance.log_output().write(LogLevel::Warning, &line);
    }
}

#[cold]
#[inline(never)]
fn non_finite_outputs(
    instance: &mut InstanceHandle<'_>,
    outputs: &mut Recorded,
    values: &[f64],
    t: f64,
    policy: NonFinite,
) -> Result<(), MasterError> {
    for (at, &value) in values.iter().enumerate() {
        if value.is_finite() {
            continue;
        }
        if policy == NonFinite::Error {
            return Err(MasterError::NonFinite {
                fmu: instance.fmu().path().to_path_buf(),
                instance: instance.name().to_string(),
                variable: outputs.names[at].clone(),
                time: t,
                value,
            });
        }
        if !outputs.reported[at] {
            outputs.reported[at] = true;
            let line = format!(
                "warning: {}: instance {:?}: output {:?} is {value} at t = {t} (passed on as it is; reported once per variable)",
                instance.fmu().path().display(),
                instance.name(),
                outputs.names[at]
            );
            instance.log_output().write(LogLevel::Warning, &line);
        }
    }
    Ok(())
}

/// The name of the variable of participant `i` with this type, value reference and
/// causality, for messages.
fn variable_name(
    participants: &[Participant],
    i: usize,
    kind: VariableKind,
    vr: u32,
    causality: Causality,
) -> String {
    participants[i]
        .fmu
        .description()
        .variables
        .iter()
        .find(|v| {
            v.value_reference == vr
                && Transport::of(v.kind) == Transport::of(kind)
                && v.causality == causality
        })
        .map_or_else(|| format!("<value reference {vr}>"), |v| v.name.clone())
}

/// `Source.output -> Destination.input` of a connection, by names.
fn describe_connection(participants: &[Participant], connection: &Connection) -> String {
    let side = |(i, vr): (usize, u32), causality: Causality| match participants.get(i) {
        Some(p) => format!(
            "{}.{}",
            p.name,
            variable_name(participants, i, connection.kind, vr, causality)
        ),
        None => format!("<participant #{}>.<value reference {vr}>", i + 1),
    };
    format!(
        "{} -> {}",
        side(connection.from, Causality::Output),
        side(connection.to, Causality::Input)
    )
}

/// Runs the fixed-step Jacobi scheme; see the module documentation of [`super`] for the exact
/// sequence of FMI calls. A failure after the first communication point keeps the rows
/// recorded so far ([`RunError::partial`]).
pub fn run_jacobi(
    participants: &[Participant],
    connections: &[Connection],
    options: Options,
) -> Result<Trajectory, Box<RunError>> {
    jacobi(participants, connections, options, Phase::Whole).map(|(trajectory, _)| trajectory)
}

/// The serialized FMU states of every participant of a run at one communication point
/// ([`snapshot_jacobi`]), from which [`run_jacobi_from`] continues the run.
#[derive(Clone, Debug, PartialEq)]
pub struct Snapshot {
    /// The run's start time and step: its communication points are `start + k·step`.
    pub start: f64,
    pub step: f64,
    /// The communication point of the states: `start + index·step`.
    pub time: f64,
    pub index: u64,
    /// Per participant: its name, its FMU's GUID and its state (`fmi2SerializeFMUstate`),
    /// taken after the step that reached `time`, before the inputs of `time` were set.
    pub states: Vec<(String, String, Vec<u8>)>,
}

/// Runs like [`run_jacobi`] from `options.start` up to the communication point `until` (a
/// whole number of steps after the start, before `options.stop`) and serializes every
/// participant's state there: a [`Snapshot`] that [`run_jacobi_from`] continues from, as
/// often as wanted, in this process or another. The trajectory holds the rows before
/// `until`. Every participant must declare `canGetAndSetFMUstate` and
/// `canSerializeFMUstate`.
pub fn snapshot_jacobi(
    participants: &[Participant],
    connections: &[Connection],
    options: Options,
    until: f64,
) -> Result<(Trajectory, Snapshot), Box<RunError>> {
    let (trajectory, snapshot) = jacobi(participants, connections, options, Phase::Until(until))?;
    Ok((
        trajectory,
        snapshot.expect("a run to a snapshot returns the snapshot"),
    ))
}

/// Continues a run from a [`snapshot_jacobi`] snapshot to `options.stop`: each participant
/// is instantiated and initialized as in [`run_jacobi`] (its `parameters` set before
/// initialization, as for the snapshot), put into its serialized state
/// (`fmi2DeSerializeFMUstate`, `fmi2SetFMUstate`), and then given the values `changes[i]`
/// (participant `i`): inputs and tunable parameters only, which FMI allows to change after
/// initialization. The loop then goes on from the snapshot's communication point exactly as
/// the run that took it would have (the same time grid), with the changed values; the
/// trajectory starts at that point. `options.start` and `options.step` must be the
/// snapshot's.
pub fn run_jacobi_from(
    participants: &[Participant],
    connections: &[Connection],
    snapshot: &Snapshot,
    changes: &[Vec<(String, f64)>],
    options: Options,
) -> Result<Trajectory, Box<RunError>> {
    jacobi(
        participants,
        connections,
        options,
        Phase::From { snapshot, changes },
    )
    .map(|(trajectory, _)| trajectory)
}

/// Which part of a run [`jacobi`] does.
enum Phase<'s> {
    /// From the start to the stop time.
    Whole,
    /// From the start to this communication point, and the states there.
    Until(f64),
    /// From the snapshot's point to the stop time, with these values changed there.
    From {
        snapshot: &'s Snapshot,
        changes: &'s [Vec<(String, f64)>],
    },
}

/// The loop of [`run_jacobi`], [`snapshot_jacobi`] and [`run_jacobi_from`].
fn jacobi(
    participants: &[Participant],
    connections: &[Connection],
    options: Options,
    phase: Phase<'_>,
) -> Result<(Trajectory, Option<Snapshot>), Box<RunError>> {
    let Options {
        start,
        stop,
        step,
        mut progress,
        non_finite,
        warnings_are_errors,
        log,
        cancel,
        record,
        output_interval,
    } = options;
    let fixed_step: Vec<&str> = participants
        .iter()
        .filter(|p| !p.fmu.description().can_handle_variable_step)
        .map(|p| p.name.as_str())
        .collect();
    let grid = TimeGrid::new(start, stop, step, fixed_step.is_empty()).map_err(|message| {
        let message = if fixed_step.is_empty() {
            message
        } else {
            format!("{message} (fixed steps only: {})", fixed_step.join(", "))
        };
        MasterError::Options { message }
    })?;
    let stride = match output_interval {
        Some(interval) => {
            output_stride(interval, step).map_err(|message| MasterError::Options {
                message: format!("output interval: {message}"),
            })?
        }
        None => 1,
    };

    // Column layout: what is read of each participant, and where each column's value sits.
    let mut recorded: Vec<Recorded> = participants.iter().map(|_| Recorded::new()).collect();
    let (names, columns) = recorded_columns(participants, record.as_deref(), &mut recorded)?;
    let mut inputs: Vec<Inputs> = (0..participants.len()).map(|_| Inputs::default()).collect();
    for connection in connections {
        let describe = || describe_connection(participants, connection);
        let (i, vr) = connection.from;
        let (j, input_vr) = connection.to;
        if i >= participants.len() || j >= participants.len() {
            return Err(MasterError::Connection {
                spec: describe(),
                message: format!("there are only {} participants", participants.len()),
            }
            .into());
        }
        let Some(transport) = Transport::of(connection.kind) else {
            return Err(MasterError::Connection {
                spec: describe(),
                message: "String variables cannot be connected".into(),
            }
            .into());
        };
        let Some(output) = participants[i]
            .fmu
            .description()
            .outputs()
            .find(|v| Transport::of(v.kind) == Some(transport) && v.value_reference == vr)
        else {
            return Err(MasterError::Connection {
                spec: describe(),
                message: format!(
                    "value reference {vr} is not a {:?} output of {}",
                    connection.kind, participants[i].name
                ),
            }
            .into());
        };
        let slot = recorded[i].add(output);
        let destination = &mut inputs[j];
        if let Some(&(source, _)) = destination.by_vr.get(&(transport, input_vr)) {
            let earlier = connections
                .iter()
                .find(|c| {
                    c.to == (j, input_vr)
                        && Transport::of(c.kind) == Some(transport)
                        && c.from.0 == source
                })
                .map_or_else(String::new, |c| {
                    variable_name(participants, source, c.kind, c.from.1, Causality::Output)
                });
            return Err(MasterError::Connection {
                spec: describe(),
                message: format!(
                    "{}.{} is connected twice: it is fed by {}.{earlier} already",
                    participants[j].name,
                    variable_name(participants, j, connection.kind, input_vr, Causality::Input),
                    participants[source].name,
                ),
            }
            .into());
        }
        destination.by_vr.insert((transport, input_vr), (i, slot));
        match (transport, slot) {
            (Transport::Real, Slot::Real(at)) => destination.real.push(input_vr, (i, at)),
            (Transport::Integer, _) => destination.integer.push(input_vr, (i, slot)),
            (Transport::Int64, _) => destination.int64.push(input_vr, (i, slot)),
            _ => destination.boolean.push(input_vr, (i, slot)),
        }
        if !destination.source_participants.contains(&i) {
            destination.source_participants.push(i);
        }
        match slot {
            Slot::Real(at) if !recorded[i].connected.contains(&at) => {
                recorded[i].connected.push(at)
            }
            Slot::Integer(_) | Slot::Boolean(_) | Slot::Int64(_)
                if !recorded[i].connected_other.contains(&slot) =>
            {
                recorded[i].connected_other.push(slot)
            }
            _ => {}
        }
    }
    // A start value for a connected input would be overwritten before it could matter: the
    // master sets every connected input at every communication point, the first included.
    for (j, participant) in participants.iter().enumerate() {
        for (name, _) in &participant.parameters {
            let Some(variable) = participant.fmu.description().variable(name) else {
                continue;
            };
            if variable.causality != Causality::Input {
                continue;
            }
            let Some(transport) = Transport::of(variable.kind) else {
                continue;
            };
            if let Some(&(source, _)) = inputs[j].by_vr.get(&(transport, variable.value_reference))
            {
                let output = connections
                    .iter()
                    .find(|c| {
                        c.to == (j, variable.value_reference)
                            && Transport::of(c.kind) == Some(transport)
                    })
                    .map_or_else(String::new, |c| {
                        variable_name(participants, source, c.kind, c.from.1, Causality::Output)
                    });
                return Err(MasterError::Variable {
                    origin: participant.origin(),
                    variable: name.clone(),
                    message: format!(
                        "is a connected input (fed by {}.{output}): the master sets it at every communication point, so a value given for it would have no effect; remove the connection or the value",
                        participants[source].name
                    ),
                }
                .into());
            }
        }
    }

    let steps = grid.steps();
    // The communication points exchanged: `first..end`.
    let (first, end) = match &phase {
        Phase::Whole => (0, steps + 1),
        Phase::Until(until) => (0, snapshot_index(&grid, *until)?),
        Phase::From { snapshot, changes } => {
            check_snapshot(participants, &grid, snapshot)?;
            check_changes(participants, &inputs, changes)?;
            (snapshot.index, steps + 1)
        }
    };
    if let Phase::Until(_) = phase {
        for participant in participants {
            let description = participant.fmu.description();
            if !(description.can_get_and_set_fmu_state && description.can_serialize_fmu_state) {
                return Err(MasterError::Library {
                    fmu: participant.fmu.path().to_path_buf(),
                    message: format!(
                        "participant {}: the FMU does not declare {}=\"true\" in its modelDescription.xml, so its state cannot be saved for a warm start",
                        participant.name,
                        state_attributes(description.version)
                    ),
                }
                .into());
            }
        }
    }

    let mut instances: Vec<InstanceHandle<'_>> = Vec::with_capacity(participants.len());
    for (i, participant) in participants.iter().enumerate() {
        let mut instance = participant
            .fmu
            .instantiate(&participant.name, log.clone())?;
        instance.set_warnings_are_errors(warnings_are_errors);
        instance.setup_experiment(grid.start, Some(grid.stop))?;
        for (name, value) in &participant.parameters {
            set_parameter(&mut instance, participant, name, *value)?;
        }
        instance.enter_initialization_mode()?;
        instance.exit_initialization_mode()?;
        if let Phase::From { snapshot, changes } = &phase {
            instance.restore_state(&snapshot.states[i].2)?;
            // FMI 3.0 forbids reading outputs after a set in Step Mode without a step: the
            // changes then go in with the inputs of the snapshot's point, after its outputs
            // are read (as a call-by-call run that changes them there would do).
            if instance.outputs_follow_inputs() {
                for (name, value) in changes.get(i).map_or(&[][..], |c| &c[..]) {
                    set_parameter(&mut instance, participant, name, *value)?;
                }
            }
        }
        instances.push(instance);
    }
    let mut deferred_changes = |instances: &mut [InstanceHandle<'_>]| {
        let Phase::From { changes, .. } = &phase else {
            return Ok(());
        };
        for ((instance, participant), changed) in
            instances.iter_mut().zip(participants).zip(*changes)
        {
            if instance.outputs_follow_inputs() {
                continue;
            }
            for (name, value) in changed {
                set_parameter(instance, participant, name, *value)?;
            }
        }
        Ok(())
    };

    // Every `stride`-th point, and the stop time.
    let multiples = |k: u64| k.div_ceil(stride);
    let rows = multiples(end) - multiples(first)
        + u64::from(steps % stride != 0 && (first..end).contains(&steps));
    let mut trajectory = reserve_trajectory(names, rows)?;
    let reals = lay_out(&mut recorded, &mut inputs);
    let pieces = pieces(&columns, &recorded);
    let stepped = step_through(
        &grid,
        first..end,
        &mut instances,
        &mut recorded,
        &mut inputs,
        Recording {
            pieces: &pieces,
            reals,
            stride,
            trajectory: &mut trajectory,
        },
        non_finite,
        cancel.as_deref(),
        &mut progress,
        &mut deferred_changes,
    );
    if let Err(error) = stepped {
        return Err(Box::new(RunError {
            error,
            partial: trajectory,
            completed: false,
        }));
    }
    let snapshot = match phase {
        Phase::Until(_) => {
            let mut states = Vec::with_capacity(instances.len());
            for (instance, participant) in instances.iter_mut().zip(participants) {
                match instance.save_state() {
                    Ok(bytes) => states.push((
                        participant.name.clone(),
                        participant.fmu.description().guid.clone(),
                        bytes,
                    )),
                    Err(error) => {
                        return Err(Box::new(RunError {
                            error,
                            partial: trajectory,
                            completed: false,
                        }));
                    }
                }
            }
            Some(Snapshot {
                start: grid.start,
                step: grid.step,
                time: grid.time(end),
                index: end,
                states,
            })
        }
        _ => None,
    };
    for instance in &mut instances {
        if let Err(error) = instance.terminate() {
            return Err(Box::new(RunError {
                error,
                partial: trajectory,
                completed: true,
            }));
        }
    }
    Ok((trajectory, snapshot))
}

/// The model description attributes that make an FMU's state serializable, as the version
/// spells them.
pub fn state_attributes(version: fsmc_fmi::FmiVersion) -> &'static str {
    match version {
        fsmc_fmi::FmiVersion::V2 => "canGetAndSetFMUstate and canSerializeFMUstate",
        fsmc_fmi::FmiVersion::V3 => "canGetAndSetFMUState and canSerializeFMUState",
    }
}

/// The index of the communication point `until`, which must be one (to a millionth of a
/// step) strictly between the start and the stop time.
fn snapshot_index(grid: &TimeGrid, until: f64) -> Result<u64, MasterError> {
    let refuse = |reason: String| MasterError::Options {
        message: format!("snapshot time {until:e} s: {reason}"),
    };
    if !(until.is_finite() && until > grid.start && until < grid.stop) {
        return Err(refuse(format!(
            "must lie strictly between the start ({:e} s) and the stop time ({:e} s)",
            grid.start, grid.stop
        )));
    }
    let ratio = (until - grid.start) / grid.step;
    let k = ratio.round();
    if (ratio - k).abs() > 1e-6 * k.max(1.0) || k < 1.0 || k as u64 >= grid.steps() {
        return Err(refuse(format!(
            "is not a communication point (start + a whole number of steps of {:e} s; it is {} steps)",
            grid.step,
            short(ratio)
        )));
    }
    Ok(k as u64)
}

/// A snapshot fits the run: the same time grid, participants and FMUs.
fn check_snapshot(
    participants: &[Participant],
    grid: &TimeGrid,
    snapshot: &Snapshot,
) -> Result<(), MasterError> {
    let refuse = |message: String| MasterError::Options {
        message: format!("the snapshot at {:e} s: {message}", snapshot.time),
    };
    if snapshot.start.to_bits() != grid.start.to_bits()
        || snapshot.step.to_bits() != grid.step.to_bits()
    {
        return Err(refuse(format!(
            "was taken on the time grid {:e} s + k·{:e} s, the run is on {:e} s + k·{:e} s",
            snapshot.start, snapshot.step, grid.start, grid.step
        )));
    }
    if snapshot.index >= grid.steps()
        || grid.time(snapshot.index).to_bits() != snapshot.time.to_bits()
    {
        return Err(refuse(format!(
            "is not a communication point before the stop time {:e} s",
            grid.stop
        )));
    }
    if snapshot.states.len() != participants.len() {
        return Err(refuse(format!(
            "holds {} participants, the run has {}",
            snapshot.states.len(),
            participants.len()
        )));
    }
    for ((name, guid, _), participant) in snapshot.states.iter().zip(participants) {
        if *name != participant.name || *guid != participant.fmu.description().guid {
            return Err(refuse(format!(
                "holds participant {name} (GUID {guid}), the run has {} (GUID {}) in its place",
                participant.name,
                participant.fmu.description().guid
            )));
        }
    }
    Ok(())
}

/// The values changed after a snapshot: variables of inputs that are not connected, or of
/// tunable parameters (FMI 2.0 allows no other variable to be set after initialization).
fn check_changes(
    participants: &[Participant],
    inputs: &[Inputs],
    changes: &[Vec<(String, f64)>],
) -> Result<(), MasterError> {
    if changes.len() > participants.len() {
        return Err(MasterError::Options {
            message: format!(
                "changes for {} participants, the run has {}",
                changes.len(),
                participants.len()
            ),
        });
    }
    for (j, (participant, changed)) in participants.iter().zip(changes).enumerate() {
        for (name, _) in changed {
            let refuse = |message: String| MasterError::Variable {
                origin: participant.origin(),
                variable: name.clone(),
                message,
            };
            let Some(variable) = participant.fmu.description().variable(name) else {
                return Err(refuse("no such variable in the model description".into()));
            };
            let settable = match variable.causality {
                Causality::Input => variable.variability != Variability::Constant,
                Causality::Parameter => variable.variability == Variability::Tunable,
                _ => false,
            };
            if !settable {
                return Err(refuse(format!(
                    "is a {} {} variable: only inputs and tunable parameters can change after initialization, so it cannot take another value after the shared start (a fixed parameter is part of the snapshot)",
                    variable.variability, variable.causality
                )));
            }
            if let Some(transport) = Transport::of(variable.kind)
                && inputs[j]
                    .by_vr
                    .contains_key(&(transport, variable.value_reference))
            {
                return Err(refuse(
                    "is a connected input: the master sets it from its source at every communication point".into(),
                ));
            }
        }
    }
    Ok(())
}

/// Sets one start value before initialization, by the variable's type.
fn set_parameter(
    instance: &mut InstanceHandle<'_>,
    participant: &Participant,
    name: &str,
    value: f64,
) -> Result<(), MasterError> {
    let origin = || participant.origin();
    let Some(variable) = participant.fmu.description().variable(name) else {
        return Err(MasterError::Variable {
            origin: origin(),
            variable: name.to_string(),
            message: "no such variable in the model description".into(),
        });
    };
    let vr = [variable.value_reference];
    match variable.kind {
        VariableKind::Real => instance.set_real(&vr, &[value]),
        VariableKind::Integer | VariableKind::Enumeration => {
            let Some(integer) = fmi_integer(value) else {
                return Err(MasterError::Variable {
                    origin: origin(),
                    variable: name.to_string(),
                    message: format!(
                        "is {:?}: {value} is not an integer in the 32-bit range",
                        variable.kind
                    ),
                });
            };
            instance.set_integer(&vr, &[integer])
        }
        VariableKind::Boolean if value == 0.0 || value == 1.0 => {
            instance.set_boolean(&vr, &[i32::from(value == 1.0)])
        }
        VariableKind::Boolean => Err(MasterError::Variable {
            origin: origin(),
            variable: name.to_string(),
            message: format!("is Boolean: {value} is neither 0 (false) nor 1 (true)"),
        }),
        VariableKind::Int64 => {
            let Some(integer) = exact_int64(value) else {
                return Err(MasterError::Variable {
                    origin: origin(),
                    variable: name.to_string(),
                    message: format!(
                        "is Int64: {value:e} is not an integer of at most 2^53 in magnitude (a value given to the master is a double, exact only up to 2^53)"
                    ),
                });
            };
            instance.set_int64(&vr, &[integer])
        }
        kind => Err(MasterError::Variable {
            origin: origin(),
            variable: name.to_string(),
            message: format!(
                "is {kind:?}; only Real, Integer, Enumeration, Boolean and Int64 parameters can be set"
            ),
        }),
    }
}

/// `x` in `{:e}` style to 10 significant digits, for messages (`3e-1`, not
/// `3.0000000000000004e-1`).
fn short(x: f64) -> String {
    let text = format!("{x:.9e}");
    match text.split_once('e') {
        Some((mantissa, exponent)) if mantissa.contains('.') => {
            format!(
                "{}e{exponent}",
                mantissa.trim_end_matches('0').trim_end_matches('.')
            )
        }
        _ => text,
    }
}

/// How many communication steps one output interval spans: it must be a whole number of
/// steps (to a millionth of a step), at least one.
pub fn output_stride(interval: f64, step: f64) -> Result<u64, String> {
    if !(interval.is_finite() && interval > 0.0) {
        return Err(format!("{interval:e} s must be positive and finite"));
    }
    let ratio = interval / step;
    let whole = ratio.round();
    if whole < 1.0 || (ratio - whole).abs() > 1e-6 * whole.max(1.0) {
        let below = short(ratio.floor().max(1.0) * step);
        let above = short((ratio.floor() + 1.0) * step);
        return Err(format!(
            "{interval:e} s is not a whole number of communication steps of {step:e} s ({} steps): the master records at communication points only; use a multiple of the step, e.g. {below} s or {above} s",
            short(ratio)
        ));
    }
    if whole > f64::from(u32::MAX) {
        return Err(format!("{interval:e} s is {whole:e} steps, too many"));
    }
    Ok(whole as u64)
}

/// The recorded columns: by default every Real, Integer, Enumeration, Boolean and Int64 output of
/// each participant (participant order, then modelDescription order); else the named
/// `Participant.variable`s, in the order given. Adds each to its participant's read set.
fn recorded_columns(
    participants: &[Participant],
    record: Option<&[String]>,
    recorded: &mut [Recorded],
) -> Result<(Vec<String>, Vec<Column>), MasterError> {
    let recordable = |v: &ScalarVariable| {
        matches!(
            v.kind,
            VariableKind::Real
                | VariableKind::Integer
                | VariableKind::Enumeration
                | VariableKind::Boolean
                | VariableKind::Int64
        )
    };
    let mut names = Vec::new();
    let mut columns = Vec::new();
    let Some(record) = record else {
        for (i, participant) in participants.iter().enumerate() {
            for v in participant.fmu.description().outputs() {
                if recordable(v) {
                    names.push(format!("{}.{}", participant.name, v.name));
                    columns.push((i, recorded[i].add(v)));
                }
            }
        }
        return Ok((names, columns));
    };
    for full in record {
        let error = |message: String| MasterError::Variable {
            origin: "the recorded variables".into(),
            variable: full.clone(),
            message,
        };
        let Some((who, variable)) = full.split_once('.') else {
            return Err(error("expected Participant.variable".into()));
        };
        let Some(i) = participants.iter().position(|p| p.name == who) else {
            let known: Vec<&str> = participants.iter().map(|p| p.name.as_str()).collect();
            return Err(error(format!(
                "no participant named {who:?} (participants: {})",
                known.join(", ")
            )));
        };
        let description = participants[i].fmu.description();
        let Some(found) = description.variable(variable) else {
            return Err(error(format!(
                "{} ({}) has no variable {variable:?}",
                who,
                participants[i].fmu.path().display()
            )));
        };
        if !recordable(found) {
            return Err(error(format!(
                "is a {:?} variable; Real, Integer, Enumeration, Boolean and Int64 ones can be recorded",
                found.kind
            )));
        }
        if names.contains(full) {
            return Err(error("is named twice".into()));
        }
        names.push(full.clone());
        columns.push((i, recorded[i].add(found)));
    }
    Ok((names, columns))
}

/// Which rows [`step_through`] records, and where.
struct Recording<'r> {
    /// The columns, as runs of values.
    pieces: &'r [Piece],
    /// The length of the run's row of Real values ([`lay_out`]).
    reals: usize,
    /// Every `stride`-th communication point is recorded (and the last one).
    stride: u64,
    trajectory: &'r mut Trajectory,
}

/// The loop over the communication points of `grid`, recording rows into the trajectory as
/// it goes (so that on an error the rows before it are there). Whether any Integer, Boolean
/// or Int64 variable is read or set cannot change in the loop: it is decided here, once, and
/// a run of Real variables only takes a loop without those calls' tests.
#[allow(clippy::too_many_arguments)]
fn step_through(
    grid: &TimeGrid,
    points: std::ops::Range<u64>,
    instances: &mut [InstanceHandle<'_>],
    recorded: &mut [Recorded],
    inputs: &mut [Inputs],
    recording: Recording<'_>,
    non_finite: NonFinite,
    cancel: Option<&AtomicBool>,
    progress: &mut Option<Box<dyn FnMut(f64)>>,
    at_first_point: &mut dyn FnMut(&mut [InstanceHandle<'_>]) -> Result<(), MasterError>,
) -> Result<(), MasterError> {
    let other_types = inputs.iter().any(Inputs::has_other_types)
        || recorded.iter().any(Recorded::reads_other_types);
    let run = if other_types {
        step_through_with::<true>
    } else {
        step_through_with::<false>
    };
    run(
        grid,
        points,
        instances,
        recorded,
        inputs,
        recording,
        non_finite,
        cancel,
        progress,
        at_first_point,
    )
}

/// [`step_through`]'s loop; `OTHER_TYPES`: whether Integer, Boolean or Int64 variables are
/// read or set.
#[allow(clippy::too_many_arguments)]
fn step_through_with<const OTHER_TYPES: bool>(
    grid: &TimeGrid,
    points: std::ops::Range<u64>,
    instances: &mut [InstanceHandle<'_>],
    recorded: &mut [Recorded],
    inputs: &mut [Inputs],
    recording: Recording<'_>,
    non_finite: NonFinite,
    cancel: Option<&AtomicBool>,
    progress: &mut Option<Box<dyn FnMut(f64)>>,
    at_first_point: &mut dyn FnMut(&mut [InstanceHandle<'_>]) -> Result<(), MasterError>,
) -> Result<(), MasterError> {
    let Recording {
        pieces,
        reals,
        stride,
        trajectory,
    } = recording;
    // What was read last of every participant's Real variables, in one row.
    let mut reals = vec![0.0; reals];
    let steps = grid.steps();
    let participants = instances.len();
    let mut changed = vec![false; participants];
    // Whether a participant's inputs were set since its outputs were last read: outputs
    // change only with the inputs between two steps, so only these are read again.
    let mut inputs_set = vec![false; participants];
    // The next recorded point (every `stride`-th, and the last).
    let mut next_row = points.start.div_ceil(stride) * stride;
    let first = points.start;
    for k in points {
        let t = grid.time(k);
        for (instance, outputs) in instances.iter_mut().zip(recorded.iter_mut()) {
            read_outputs::<OTHER_TYPES>(instance, outputs, &mut reals, t, non_finite)?;
        }
        if k == first {
            at_first_point(instances)?;
        }
        for ((instance, destination), set) in instances
            .iter_mut()
            .zip(inputs.iter_mut())
            .zip(&mut inputs_set)
        {
            if destination.is_empty() {
                continue;
            }
            set_inputs::<OTHER_TYPES>(instance, destination, &reals, recorded)?;
            // FMI 3.0 in Step Mode: read again only after the step.
            *set = instance.outputs_follow_inputs();
        }
        // Read again after the inputs of t_k are set: outputs with direct feedthrough then
        // belong to the inputs of t_k. If a connected output changed by that (feedthrough, e.g.
        // a static control law's u(x_k)), pass the new values on and read again, at most once
        // per participant (enough for any chain of feedthrough without an algebraic loop), so
        // that what a participant holds over the step is what is recorded.
        for pass in 0..participants {
            let mut any_changed = false;
            for (((instance, outputs), changed), set) in instances
                .iter_mut()
                .zip(recorded.iter_mut())
                .zip(&mut changed)
                .zip(&mut inputs_set)
            {
                *changed = *set
                    && read_again::<OTHER_TYPES>(instance, outputs, &mut reals, t, non_finite)?;
                *set = false;
                any_changed |= *changed;
            }
            if !any_changed || pass + 1 == participants {
                break;
            }
            for ((instance, destination), set) in instances
                .iter_mut()
                .zip(inputs.iter_mut())
                .zip(&mut inputs_set)
            {
                if !destination.source_participants.iter().any(|&i| changed[i]) {
                    continue;
                }
                set_inputs::<OTHER_TYPES>(instance, destination, &reals, recorded)?;
                *set = instance.outputs_follow_inputs();
            }
        }
        if k == next_row || k == steps {
            trajectory.push_row_pieces(t, pieces, &reals, recorded);
            next_row += stride;
        }
        if let Some(progress) = progress.as_mut() {
            progress(if steps == 0 {
                1.0
            } else {
                k as f64 / steps as f64
            });
        }
        if k == steps {
            break;
        }
        if cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
            return Err(MasterError::Interrupted { time: t });
        }
        let h = grid.step_size(k);
        for instance in instances.iter_mut() {
            instance.do_step(t, h)?;
        }
    }
    Ok(())
}

/// Reads the outputs of `instance` again and tells whether a connected one changed by that
/// (compared bit for bit: a NaN that stays a NaN is no change).
#[inline(always)]
fn read_again<const OTHER_TYPES: bool>(
    instance: &mut InstanceHandle<'_>,
    outputs: &mut Recorded,
    reals: &mut [f64],
    t: f64,
    non_finite_policy: NonFinite,
) -> Result<bool, MasterError> {
    if OTHER_TYPES {
        // Taken out for the loop (a move, no allocation): `integer` borrows all of `outputs`.
        let mut previous_other = std::mem::take(&mut outputs.previous_other);
        for (before, &slot) in previous_other.iter_mut().zip(&outputs.connected_other) {
            *before = outputs.integer(slot);
        }
        outputs.previous_other = previous_other;
    }
    instance.get_real(&outputs.vrs, &mut outputs.fresh)?;
    if OTHER_TYPES {
        read_other_types(instance, outputs, t)?;
    }
    // One pass: the finiteness test of every value, the bit-for-bit comparison of the
    // connected ones with what the row held, and the store into the row.
    let values = &mut reals[outputs.offset..][..outputs.vrs.len()];
    let (non_finite, differ) = store_fresh(values, &outputs.fresh, &outputs.connected_mask);
    if non_finite {
        non_finite_outputs(instance, outputs, values, t, non_finite_policy)?;
    }
    let mut changed = differ;
    if OTHER_TYPES {
        for (&before, &slot) in outputs.previous_other.iter().zip(&outputs.connected_other) {
            changed |= before != outputs.integer(slot);
        }
    }
    Ok(changed)
}

/// [`read_again`]'s pass: stores `fresh` into `values` and tells whether a value is not
/// finite and whether a connected one (`mask` all ones) changed, bit for bit. Out of line,
/// the three slices are known not to overlap, so the loop has no test for that.
#[inline(never)]
fn store_fresh(values: &mut [f64], fresh: &[f64], mask: &[u64]) -> (bool, bool) {
    let mut non_finite = false;
    let mut differ = 0;
    for ((value, &fresh), &connected) in values.iter_mut().zip(fresh).zip(mask) {
        non_finite |= !fresh.is_finite();
        differ |= (value.to_bits() ^ fresh.to_bits()) & connected;
        *value = fresh;
    }
    (non_finite, differ != 0)
}
