//! The fixed-step Jacobi co-simulation loop, connections between participants and the
//! recorded trajectory.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;

use super::MasterError;
use super::fmu::{Fmu, Instance};
use super::model_description::{ModelDescription, ScalarVariable, VariableKind};

/// One FMU instance taking part in a co-simulation.
pub struct Participant<'a> {
    /// The instance name, e.g. "FSMC"; also the prefix of its columns in the trajectory.
    pub name: String,
    /// The loaded FMU.
    pub fmu: &'a Fmu,
    /// Variables set by name after fmi2SetupExperiment, before initialization: Real ones with
    /// fmi2SetReal, Integer and Enumeration ones with fmi2SetInteger (the value must then be
    /// an integer in the `i32` range). [`Participant::add_parameter`] adds one given as text,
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
/// else). The variable must exist.
pub fn parameter_value(
    description: &ModelDescription,
    variable: &str,
    text: &str,
) -> Result<f64, String> {
    let Some(found) = description.variable(variable) else {
        return Err("no such variable in the model description".into());
    };
    let text = text.trim();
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

/// `value` as an `fmi2Integer`, if it is an integer in its 32-bit range.
fn fmi_integer(value: f64) -> Option<i32> {
    (value.fract() == 0.0 && value.abs() <= f64::from(i32::MAX)).then_some(value as i32)
}

/// Output `from` of one participant feeds input `to` (participant index, value reference).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Connection {
    /// (participant index, value reference of a Real output)
    pub from: (usize, u32),
    /// (participant index, value reference of a Real input)
    pub to: (usize, u32),
}

/// Simulation options of [`run_jacobi`].
pub struct Options {
    /// Start time.
    pub start: f64,
    /// Stop time.
    pub stop: f64,
    /// Communication step size.
    pub step: f64,
    /// Called after each recorded row with the fraction done (0 to 1).
    pub progress: Option<Box<dyn FnMut(f64)>>,
}

/// The most memory a run's trajectory may take: a run that would need more is refused before
/// it starts, with its size, instead of ending in an allocation failure (which aborts the
/// process) or the out-of-memory killer hours later.
pub const MAX_TRAJECTORY_BYTES: u64 = 4 << 30;

/// An empty trajectory with room for `rows` rows of `names`, or why there is none.
fn reserve_trajectory(names: Vec<String>, rows: u64) -> Result<Trajectory, MasterError> {
    let outputs = names.len();
    let columns = outputs as u64 + 1;
    let bytes = rows.saturating_mul(columns).saturating_mul(8);
    let too_big = |what: &str| MasterError::Options {
        message: format!(
            "{rows} communication points of {columns} values (time and {outputs} outputs) need {:.1} GiB, {what}: use a larger step or a shorter run",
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

    /// Writes `"time","A.x",...` then one line per row, values in Rust's shortest round-trip
    /// formatting.
    pub fn write_csv(&self, path: &Path) -> std::io::Result<()> {
        let file = std::fs::File::create(path)?;
        let mut out = std::io::BufWriter::new(file);
        let mut line = String::from("\"time\"");
        for name in &self.names {
            // CSV quoting: a quote inside a field is doubled.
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
        out.flush()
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

fn real_outputs(description: &ModelDescription) -> impl Iterator<Item = &ScalarVariable> {
    description
        .outputs()
        .filter(|v| v.kind == VariableKind::Real)
}

/// Connects every Real output of each participant to the Real input of the same name of every
/// *other* participant. Order: source participant, then output order, then destination
/// participant.
pub fn connect_by_name(participants: &[Participant]) -> Vec<Connection> {
    let descriptions: Vec<&ModelDescription> =
        participants.iter().map(|p| p.fmu.description()).collect();
    connect_descriptions_by_name(&descriptions)
}

/// [`connect_by_name`] on bare model descriptions (participant i = `descriptions[i]`).
pub fn connect_descriptions_by_name(descriptions: &[&ModelDescription]) -> Vec<Connection> {
    let mut connections = Vec::new();
    for (i, source) in descriptions.iter().enumerate() {
        for output in real_outputs(source) {
            for (j, destination) in descriptions.iter().enumerate() {
                if i == j {
                    continue;
                }
                if let Some(input) = destination.variable(&output.name)
                    && input.causality == "input"
                    && input.kind == VariableKind::Real
                {
                    connections.push(Connection {
                        from: (i, output.value_reference),
                        to: (j, input.value_reference),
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
    if found.kind != VariableKind::Real {
        return Err(format!(
            "{participant}.{variable} is a {:?} variable; only Real variables can be connected",
            found.kind
        ));
    }
    Ok((index, found))
}

/// Parses `Plant.x[1]=FSMC.x[1]`: a Real output of one participant feeds a Real input.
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
    if from.causality != "output" {
        return Err(error(format!(
            "the source {:?} has causality {:?}, expected output",
            from.name, from.causality
        )));
    }
    if to.causality != "input" {
        return Err(error(format!(
            "the destination {:?} has causality {:?}, expected input",
            to.name, to.causality
        )));
    }
    Ok(Connection {
        from: (from_index, from.value_reference),
        to: (to_index, to.value_reference),
    })
}

/// The Real outputs of one participant: their value references (modelDescription order).
struct Recorded {
    vrs: Vec<u32>,
    values: Vec<f64>,
    /// Indices (into `vrs`) of the outputs that feed some input.
    connected: Vec<usize>,
}

/// The connected inputs of one participant.
#[derive(Default)]
struct Inputs {
    /// Input value references, in connection order.
    vrs: Vec<u32>,
    /// For each: (source participant, index among its recorded outputs).
    sources: Vec<(usize, usize)>,
}

/// Sets the inputs of `destination` to the recorded outputs they are connected to
/// (`buffer` is reused between calls, so that a step allocates nothing).
fn set_inputs(
    instance: &mut Instance<'_>,
    destination: &Inputs,
    recorded: &[Recorded],
    buffer: &mut Vec<f64>,
) -> Result<(), MasterError> {
    buffer.clear();
    buffer.extend(
        destination
            .sources
            .iter()
            .map(|&(i, at)| recorded[i].values[at]),
    );
    instance.set_real(&destination.vrs, buffer)
}

/// Runs the fixed-step Jacobi scheme; see the module documentation of [`super`] for the exact
/// sequence of FMI calls.
pub fn run_jacobi(
    participants: &[Participant],
    connections: &[Connection],
    options: Options,
) -> Result<Trajectory, MasterError> {
    let Options {
        start,
        stop,
        step,
        mut progress,
    } = options;
    if !(start.is_finite() && stop.is_finite() && step.is_finite()) {
        return Err(MasterError::Options {
            message: format!("start={start}, stop={stop} and step={step} must be finite"),
        });
    }
    if step <= 0.0 {
        return Err(MasterError::Options {
            message: format!("the step size must be positive, got {step}"),
        });
    }
    if stop < start {
        return Err(MasterError::Options {
            message: format!("the stop time {stop} is before the start time {start}"),
        });
    }
    let steps = ((stop - start) / step).round();
    if steps > u32::MAX as f64 {
        return Err(MasterError::Options {
            message: format!("{steps} steps are too many"),
        });
    }
    let steps = steps as u64;

    // Column layout and where each connection's source value sits.
    let mut names = Vec::new();
    let mut recorded = Vec::with_capacity(participants.len());
    for participant in participants {
        let vrs: Vec<u32> = real_outputs(participant.fmu.description())
            .map(|v| {
                names.push(format!("{}.{}", participant.name, v.name));
                v.value_reference
            })
            .collect();
        recorded.push(Recorded {
            values: vec![0.0; vrs.len()],
            vrs,
            connected: Vec::new(),
        });
    }
    let mut inputs: Vec<Inputs> = (0..participants.len()).map(|_| Inputs::default()).collect();
    for connection in connections {
        let describe = || {
            format!(
                "{}:{} -> {}:{}",
                connection.from.0, connection.from.1, connection.to.0, connection.to.1
            )
        };
        let (i, vr) = connection.from;
        let (j, input_vr) = connection.to;
        if i >= participants.len() || j >= participants.len() {
            return Err(MasterError::Connection {
                spec: describe(),
                message: format!("there are only {} participants", participants.len()),
            });
        }
        let Some(position) = recorded[i].vrs.iter().position(|&v| v == vr) else {
            return Err(MasterError::Connection {
                spec: describe(),
                message: format!(
                    "value reference {vr} is not a Real output of {}",
                    participants[i].name
                ),
            });
        };
        let destination = &mut inputs[j];
        if destination.vrs.contains(&input_vr) {
            return Err(MasterError::Connection {
                spec: describe(),
                message: format!(
                    "input value reference {input_vr} of {} is connected twice",
                    participants[j].name
                ),
            });
        }
        destination.vrs.push(input_vr);
        destination.sources.push((i, position));
        if !recorded[i].connected.contains(&position) {
            recorded[i].connected.push(position);
        }
    }

    let mut instances: Vec<Instance<'_>> = Vec::with_capacity(participants.len());
    for participant in participants {
        let mut instance = participant.fmu.instantiate(&participant.name, false)?;
        instance.setup_experiment(start, None)?;
        for (name, value) in &participant.parameters {
            let origin = || participant.origin();
            let Some(variable) = participant.fmu.description().variable(name) else {
                return Err(MasterError::Variable {
                    origin: origin(),
                    variable: name.clone(),
                    message: "no such variable in the model description".into(),
                });
            };
            match variable.kind {
                VariableKind::Real => instance.set_real(&[variable.value_reference], &[*value])?,
                VariableKind::Integer | VariableKind::Enumeration => {
                    let Some(integer) = fmi_integer(*value) else {
                        return Err(MasterError::Variable {
                            origin: origin(),
                            variable: name.clone(),
                            message: format!(
                                "is {:?}: {value} is not an integer in the 32-bit range",
                                variable.kind
                            ),
                        });
                    };
                    instance.set_integer(&[variable.value_reference], &[integer])?
                }
                kind => {
                    return Err(MasterError::Variable {
                        origin: origin(),
                        variable: name.clone(),
                        message: format!(
                            "is {kind:?}; only Real, Integer and Enumeration parameters can be set"
                        ),
                    });
                }
            }
        }
        instance.enter_initialization_mode()?;
        instance.exit_initialization_mode()?;
        instances.push(instance);
    }

    let mut row = Vec::with_capacity(names.len());
    let mut trajectory = reserve_trajectory(names, steps + 1)?;
    let mut input_values = Vec::new();
    let mut previous = Vec::new();
    let mut changed = vec![false; participants.len()];
    for k in 0..=steps {
        let t = start + k as f64 * step;
        for (instance, outputs) in instances.iter_mut().zip(&mut recorded) {
            instance.get_real(&outputs.vrs, &mut outputs.values)?;
        }
        for (instance, destination) in instances.iter_mut().zip(&inputs) {
            if destination.vrs.is_empty() {
                continue;
            }
            set_inputs(instance, destination, &recorded, &mut input_values)?;
        }
        // Read again after the inputs of t_k are set: outputs with direct feedthrough then
        // belong to the inputs of t_k. If a connected output changed by that (feedthrough, e.g.
        // a static control law's u(x_k)), pass the new values on and read again, at most once
        // per participant (enough for any chain of feedthrough without an algebraic loop), so
        // that what a participant holds over the step is what is recorded.
        for pass in 0..participants.len() {
            changed.iter_mut().for_each(|c| *c = false);
            for ((instance, outputs), changed) in
                instances.iter_mut().zip(&mut recorded).zip(&mut changed)
            {
                previous.clear();
                previous.extend_from_slice(&outputs.values);
                instance.get_real(&outputs.vrs, &mut outputs.values)?;
                *changed = outputs
                    .connected
                    .iter()
                    .any(|&at| previous[at].to_bits() != outputs.values[at].to_bits());
            }
            if pass + 1 == participants.len() {
                break;
            }
            let mut again = false;
            for (instance, destination) in instances.iter_mut().zip(&inputs) {
                if !destination.sources.iter().any(|&(i, _)| changed[i]) {
                    continue;
                }
                set_inputs(instance, destination, &recorded, &mut input_values)?;
                again = true;
            }
            if !again {
                break;
            }
        }
        row.clear();
        for outputs in &recorded {
            row.extend_from_slice(&outputs.values);
        }
        trajectory.push_row(t, &row);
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
        for instance in &mut instances {
            instance.do_step(t, step)?;
        }
    }
    for instance in &mut instances {
        instance.terminate()?;
    }
    Ok(trajectory)
}
