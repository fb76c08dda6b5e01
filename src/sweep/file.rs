//! The sweep file (TOML): the system, the time grid, the varied quantities, the metrics and
//! the pass criteria, checked against the FMUs' model descriptions before any run starts.
//! Every error names the file, the field and the reason.

use crate::master::{
    Causality, Connection, Fmu, LoadOptions, ModelDescription, Participant, Variability,
    VariableKind, connect_by_name, parameter_value, parse_connection,
};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawStudy {
    start: Option<f64>,
    stop: f64,
    step: f64,
    #[serde(default)]
    seed: u64,
    samples: Option<u64>,
    /// An SSP file as the system (instead of `participant` and `connections`).
    ssp: Option<PathBuf>,
    #[serde(rename = "participant", default)]
    participants: Vec<RawParticipant>,
    #[serde(default)]
    connections: Vec<String>,
    #[serde(default)]
    vary: Vec<RawVary>,
    #[serde(default)]
    schedule: Vec<RawSchedule>,
    #[serde(rename = "metric", default)]
    metrics: Vec<RawMetric>,
    #[serde(rename = "pass", default)]
    criteria: Vec<RawCriterion>,
    figures: Option<RawFigures>,
    warm_start: Option<RawWarmStart>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawWarmStart {
    until: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawParticipant {
    name: String,
    fmu: PathBuf,
    #[serde(default)]
    parameters: BTreeMap<String, toml::Value>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawVary {
    variable: String,
    uniform: Option<[f64; 2]>,
    log_uniform: Option<[f64; 2]>,
    normal: Option<RawNormal>,
    grid: Option<RawGrid>,
    list: Option<Vec<toml::Value>>,
    /// The drawn number multiplies the variable's start value in its model description.
    #[serde(default)]
    relative: bool,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSchedule {
    variable: String,
    on: String,
    reference: f64,
    power: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawNormal {
    mean: f64,
    sigma: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGrid {
    from: f64,
    to: f64,
    points: u64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMetric {
    name: String,
    variable: String,
    kind: String,
    from: Option<f64>,
    to: Option<f64>,
    scale: Option<f64>,
    threshold: Option<f64>,
    cutoff: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCriterion {
    metric: String,
    below: Option<f64>,
    at_most: Option<f64>,
    above: Option<f64>,
    at_least: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFigures {
    #[serde(default)]
    envelope: Vec<RawTrace>,
    points: Option<usize>,
    group: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTrace {
    variable: String,
    scale: Option<f64>,
    label: Option<String>,
}

/// One FMU of the system with its fixed start values.
#[derive(Clone, Debug)]
pub struct ParticipantSpec {
    pub name: String,
    pub fmu: PathBuf,
    /// Fixed start values (by name), already converted to numbers.
    pub parameters: Vec<(String, f64)>,
}

/// How a varied quantity takes its values.
#[derive(Clone, Debug, PartialEq)]
pub enum Distribution {
    Uniform {
        low: f64,
        high: f64,
    },
    LogUniform {
        low: f64,
        high: f64,
    },
    Normal {
        mean: f64,
        sigma: f64,
    },
    /// Equally spaced points, ends included.
    Grid(Vec<f64>),
    /// Given values; `(label in the table, value)`.
    List(Vec<(String, f64)>),
}

impl Distribution {
    /// Grid and list quantities span a product of runs; the others are drawn.
    pub fn points(&self) -> Option<usize> {
        match self {
            Distribution::Grid(v) => Some(v.len()),
            Distribution::List(v) => Some(v.len()),
            _ => None,
        }
    }
}

/// A varied start value of one participant.
#[derive(Clone, Debug)]
pub struct Quantity {
    /// `Participant.variable`: the column of the table.
    pub column: String,
    pub participant: usize,
    pub variable: String,
    pub distribution: Distribution,
    /// The start value the drawn number multiplies, for a relative quantity.
    pub nominal: Option<f64>,
}

/// A start value that follows a varied quantity `q` of the run: `nominal · (q / reference)^power`
/// (gain scheduling, e.g. a controller's model of the plant on the surge speed).
#[derive(Clone, Debug)]
pub struct Schedule {
    pub participant: usize,
    pub variable: String,
    /// Index into [`Study::quantities`].
    pub on: usize,
    pub reference: f64,
    pub power: f64,
    /// The variable's start value (the fixed value of the study, else the model
    /// description's).
    pub nominal: f64,
}

impl Schedule {
    pub fn value(&self, on: f64) -> f64 {
        self.nominal * (on / self.reference).powf(self.power)
    }
}

/// What a metric computes on one recorded variable (the functions of [`crate::metrics`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MetricKind {
    MaxAbs,
    Max,
    Min,
    Mean,
    Rms,
    Final,
    TotalVariationPerSecond,
    MaxRate,
    HighFrequencyRms {
        cutoff: f64,
    },
    /// The time from which `|value| < threshold` holds to the end (infinite if never).
    SettlingTime {
        threshold: f64,
    },
}

const METRIC_KINDS: &str = "max_abs, max, min, mean, rms, final, total_variation, max_rate, high_frequency_rms (with cutoff, Hz), settling_time (with threshold)";

#[derive(Clone, Debug)]
pub struct Metric {
    pub name: String,
    /// `Participant.variable`, a column of the recorded trajectory.
    pub column: String,
    pub kind: MetricKind,
    pub from: f64,
    pub to: f64,
    /// The recorded values are multiplied by this first (e.g. rad to degrees).
    pub scale: f64,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Comparison {
    Below,
    AtMost,
    Above,
    AtLeast,
}

#[derive(Clone, Debug)]
pub struct Criterion {
    /// Index into [`Study::metrics`].
    pub metric: usize,
    pub comparison: Comparison,
    pub limit: f64,
}

impl Criterion {
    /// Whether a metric value passes (NaN never does).
    pub fn passes(&self, value: f64) -> bool {
        match self.comparison {
            Comparison::Below => value < self.limit,
            Comparison::AtMost => value <= self.limit,
            Comparison::Above => value > self.limit,
            Comparison::AtLeast => value >= self.limit,
        }
    }

    /// How far a value is on the wrong side of the limit, relative to the limit (negative
    /// when it passes; infinite for NaN): how the worst runs are ranked.
    pub fn excess(&self, value: f64) -> f64 {
        if value.is_nan() {
            return f64::INFINITY;
        }
        let scale = self.limit.abs().max(f64::MIN_POSITIVE);
        match self.comparison {
            Comparison::Below | Comparison::AtMost => (value - self.limit) / scale,
            Comparison::Above | Comparison::AtLeast => (self.limit - value) / scale,
        }
    }

    pub fn describe(&self, metrics: &[Metric]) -> String {
        let op = match self.comparison {
            Comparison::Below => "<",
            Comparison::AtMost => "≤",
            Comparison::Above => ">",
            Comparison::AtLeast => "≥",
        };
        format!("{} {op} {}", metrics[self.metric].name, self.limit)
    }
}

/// A variable whose trajectories are drawn (envelope, worst run).
#[derive(Clone, Debug)]
pub struct Trace {
    pub column: String,
    pub scale: f64,
    pub label: String,
}

/// A checked sweep file.
#[derive(Clone, Debug)]
pub struct Study {
    pub path: PathBuf,
    /// The file's bytes (part of the study's fingerprint).
    pub text: String,
    pub start: f64,
    pub stop: f64,
    pub step: f64,
    pub seed: u64,
    pub samples: u64,
    pub participants: Vec<ParticipantSpec>,
    /// The connections as given, `From.output=To.input` (none: by name, as `fsmc cosim`).
    pub connection_specs: Vec<String>,
    /// The SSP file the system comes from, if it does.
    pub ssp: Option<PathBuf>,
    pub quantities: Vec<Quantity>,
    pub schedules: Vec<Schedule>,
    pub metrics: Vec<Metric>,
    pub criteria: Vec<Criterion>,
    pub traces: Vec<Trace>,
    /// Points per trace kept for the envelope figure.
    pub trace_points: usize,
    /// A grid or list quantity whose values split the summary and the figures.
    pub group: Option<usize>,
    /// Warm start: the system runs once with the nominal values from `start` to this time,
    /// every participant's state is serialized there, and each run continues from it with
    /// its varied values (inputs and tunable parameters only); runs are recorded from it on.
    pub warm_start: Option<f64>,
}

impl Study {
    /// Reads and checks a sweep file (loading its FMUs to check the names it uses).
    pub fn load(path: &Path) -> Result<Study, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
        Study::parse(path, text)
    }

    /// Checks the text of a sweep file; `path` names it in messages and anchors relative
    /// FMU paths.
    pub fn parse(path: &Path, text: String) -> Result<Study, String> {
        let file = path.display().to_string();
        let raw: RawStudy =
            toml::from_str(&text).map_err(|e| format!("{file}: {}", e.to_string().trim_end()))?;
        let fail = |field: &str, reason: String| format!("{file}: {field}: {reason}");
        let base = path.parent().unwrap_or(Path::new("."));

        let start = raw.start.unwrap_or(0.0);
        for (field, v) in [("start", start), ("stop", raw.stop), ("step", raw.step)] {
            if !v.is_finite() {
                return Err(fail(field, format!("{v} is not a finite number")));
            }
        }
        if raw.step <= 0.0 {
            return Err(fail("step", format!("{:e} must be positive", raw.step)));
        }
        if raw.stop <= start {
            return Err(fail(
                "stop",
                format!("{:e} must be after the start time {start:e}", raw.stop),
            ));
        }
        // The system: FMUs and connections given here, or an SSP file (its FMUs, connections
        // and parameter values).
        let mut specs = Vec::new();
        let ssp_system;
        let loaded_fmus;
        let fmus: &[Fmu];
        let mut connections: Vec<Connection> = Vec::new();
        let ssp_path = raw.ssp.as_ref().map(|p| base.join(p));
        if let Some(ssp) = &ssp_path {
            if !raw.participants.is_empty() || !raw.connections.is_empty() {
                return Err(fail(
                    "ssp",
                    "give the system either as an SSP file or as [[participant]] tables and connections, not both".into(),
                ));
            }
            let system = crate::master::System::from_ssp(ssp, &LoadOptions::default())
                .map_err(|e| fail("ssp", e.to_string()))?;
            for (i, name) in system.names().iter().enumerate() {
                specs.push(ParticipantSpec {
                    name: name.clone(),
                    fmu: ssp.clone(),
                    parameters: system.parameters(i).to_vec(),
                });
            }
            connections = system.connections().to_vec();
            ssp_system = system;
            fmus = ssp_system.fmus();
        } else {
            if raw.participants.is_empty() {
                return Err(fail(
                    "participant",
                    "no [[participant]] (name and fmu) and no ssp is given".into(),
                ));
            }
            let mut loaded = Vec::new();
            for (i, p) in raw.participants.iter().enumerate() {
                let field = format!("participant[{i}]");
                if p.name.is_empty() || p.name.contains('.') || p.name.contains('=') {
                    return Err(fail(
                        &format!("{field}.name"),
                        format!("{:?}: a name must be non-empty, without '.' or '='", p.name),
                    ));
                }
                if specs.iter().any(|s: &ParticipantSpec| s.name == p.name) {
                    return Err(fail(
                        &format!("{field}.name"),
                        format!("{:?} is the name of an earlier participant", p.name),
                    ));
                }
                let fmu_path = base.join(&p.fmu);
                let fmu = Fmu::load(&fmu_path)
                    .map_err(|e| fail(&format!("{field}.fmu"), e.to_string()))?;
                specs.push(ParticipantSpec {
                    name: p.name.clone(),
                    fmu: fmu_path,
                    parameters: Vec::new(),
                });
                loaded.push(fmu);
            }
            loaded_fmus = loaded;
            fmus = &loaded_fmus;
        }
        for (i, p) in raw.participants.iter().enumerate() {
            let field = format!("participant[{i}]");
            let fmu = &fmus[i];
            let fmu_path = &specs[i].fmu;
            let mut parameters = Vec::new();
            for (name, value) in &p.parameters {
                let text = match value {
                    toml::Value::String(s) => s.clone(),
                    toml::Value::Integer(i) => i.to_string(),
                    toml::Value::Float(f) => format!("{f:e}"),
                    toml::Value::Boolean(b) => u8::from(*b).to_string(),
                    other => {
                        return Err(fail(
                            &format!("{field}.parameters.{name}"),
                            format!("{other} is not a number or an item name"),
                        ));
                    }
                };
                let field = format!("{field}.parameters.\"{name}\"");
                check_settable(fmu.description(), name).map_err(|e| fail(&field, e))?;
                let number = parameter_value(fmu.description(), name, &text)
                    .map_err(|e| fail(&field, format!("in {}: {e}", fmu_path.display())))?;
                parameters.push((name.clone(), number));
            }
            specs[i].parameters = parameters;
        }
        let participants: Vec<Participant> = specs
            .iter()
            .zip(fmus)
            .map(|(s, fmu)| Participant {
                name: s.name.clone(),
                fmu,
                parameters: Vec::new(),
            })
            .collect();
        if ssp_path.is_none() {
            for (i, spec) in raw.connections.iter().enumerate() {
                let connection = parse_connection(spec, &participants)
                    .map_err(|e| fail(&format!("connections[{i}]"), format!("{spec:?}: {e}")))?;
                connections.push(connection);
            }
            if raw.connections.is_empty() {
                // As `fsmc cosim`: without connections, outputs feed the inputs of the same name.
                connections = connect_by_name(&participants);
            }
        }
        let find = |field: &str, target: &str| -> Result<(usize, String), String> {
            let Some((who, variable)) = target.split_once('.') else {
                return Err(fail(
                    field,
                    format!("{target:?}: expected Participant.variable"),
                ));
            };
            let Some(index) = specs.iter().position(|s| s.name == who) else {
                let names: Vec<&str> = specs.iter().map(|s| s.name.as_str()).collect();
                return Err(fail(
                    field,
                    format!(
                        "{target:?}: no participant named {who:?} (the participants: {})",
                        names.join(", ")
                    ),
                ));
            };
            Ok((index, variable.to_string()))
        };

        let mut quantities: Vec<Quantity> = Vec::new();
        for (i, v) in raw.vary.iter().enumerate() {
            let field = format!("vary[{i}]");
            let (participant, variable) = find(&format!("{field}.variable"), &v.variable)?;
            let description = fmus[participant].description();
            let origin = || {
                format!(
                    "{} ({})",
                    specs[participant].name,
                    specs[participant].fmu.display()
                )
            };
            check_settable(description, &variable).map_err(|e| {
                fail(
                    &format!("{field}.variable"),
                    format!("{:?} of {}: {e}", variable, origin()),
                )
            })?;
            let found = description.variable(&variable).expect("checked above");
            if let Some(vr) = (found.causality == Causality::Input).then_some(found.value_reference)
                && let Some(c) = connections
                    .iter()
                    .find(|c| c.to == (participant, vr) && c.kind == found.kind)
            {
                let (source, source_vr) = c.from;
                let source_name = fmus[source]
                    .description()
                    .variables
                    .iter()
                    .find(|x| {
                        x.value_reference == source_vr
                            && x.causality == Causality::Output
                            && x.kind == c.kind
                    })
                    .map_or("?", |x| x.name.as_str());
                return Err(fail(
                    &format!("{field}.variable"),
                    format!(
                        "{:?} is a connected input (fed by {}.{source_name}): the master sets it at every communication point, so a start value would have no effect",
                        v.variable, specs[source].name
                    ),
                ));
            }
            if quantities.iter().any(|q| q.column == v.variable) {
                return Err(fail(
                    &format!("{field}.variable"),
                    format!("{:?} is varied by an earlier [[vary]] already", v.variable),
                ));
            }
            let given: Vec<&str> = [
                ("uniform", v.uniform.is_some()),
                ("log_uniform", v.log_uniform.is_some()),
                ("normal", v.normal.is_some()),
                ("grid", v.grid.is_some()),
                ("list", v.list.is_some()),
            ]
            .iter()
            .filter(|(_, set)| *set)
            .map(|(name, _)| *name)
            .collect();
            if given.len() != 1 {
                return Err(fail(
                    &field,
                    format!(
                        "give exactly one of uniform, log_uniform, normal, grid, list (given: {})",
                        if given.is_empty() {
                            "none".into()
                        } else {
                            given.join(", ")
                        }
                    ),
                ));
            }
            let integral = matches!(
                found.kind,
                VariableKind::Integer | VariableKind::Enumeration
            );
            let finite = |name: &str, x: f64| {
                if x.is_finite() {
                    Ok(())
                } else {
                    Err(fail(
                        &format!("{field}.{name}"),
                        format!("{x} is not a finite number"),
                    ))
                }
            };
            let distribution = if let Some([low, high]) = v.uniform {
                finite("uniform", low)?;
                finite("uniform", high)?;
                if low >= high {
                    return Err(fail(
                        &format!("{field}.uniform"),
                        format!("[{low:e}, {high:e}]: the low end must be below the high end"),
                    ));
                }
                Distribution::Uniform { low, high }
            } else if let Some([low, high]) = v.log_uniform {
                finite("log_uniform", low)?;
                finite("log_uniform", high)?;
                if low <= 0.0 {
                    return Err(fail(
                        &format!("{field}.log_uniform"),
                        format!(
                            "[{low:e}, {high:e}]: a log-uniform distribution needs a positive low end"
                        ),
                    ));
                }
                if low >= high {
                    return Err(fail(
                        &format!("{field}.log_uniform"),
                        format!("[{low:e}, {high:e}]: the low end must be below the high end"),
                    ));
                }
                Distribution::LogUniform { low, high }
            } else if let Some(RawNormal { mean, sigma }) = v.normal {
                finite("normal.mean", mean)?;
                finite("normal.sigma", sigma)?;
                if sigma <= 0.0 {
                    return Err(fail(
                        &format!("{field}.normal.sigma"),
                        format!("{sigma:e}: the standard deviation must be positive"),
                    ));
                }
                Distribution::Normal { mean, sigma }
            } else if let Some(RawGrid { from, to, points }) = v.grid {
                finite("grid.from", from)?;
                finite("grid.to", to)?;
                if points == 0 || points > 1_000_000 {
                    return Err(fail(
                        &format!("{field}.grid.points"),
                        format!("{points}: a grid has 1 to 1000000 points"),
                    ));
                }
                if points > 1 && from >= to {
                    return Err(fail(
                        &format!("{field}.grid"),
                        format!("from = {from:e}, to = {to:e}: from must be below to"),
                    ));
                }
                let values: Vec<f64> = (0..points)
                    .map(|k| {
                        if points == 1 {
                            from
                        } else if k + 1 == points {
                            to
                        } else {
                            from + (to - from) * k as f64 / (points - 1) as f64
                        }
                    })
                    .collect();
                Distribution::Grid(values)
            } else {
                let items = v.list.as_ref().expect("one is given");
                if items.is_empty() {
                    return Err(fail(
                        &format!("{field}.list"),
                        "an empty list gives no runs".into(),
                    ));
                }
                let mut values = Vec::new();
                for (k, item) in items.iter().enumerate() {
                    let item_field = format!("{field}.list[{k}]");
                    let (label, text) = match item {
                        toml::Value::String(s) => (s.clone(), s.clone()),
                        toml::Value::Integer(n) => (n.to_string(), n.to_string()),
                        toml::Value::Float(x) => (super::table::number(*x), format!("{x:e}")),
                        other => {
                            return Err(fail(
                                &item_field,
                                format!("{other} is not a number or an item name"),
                            ));
                        }
                    };
                    if label.contains([',', '"', '\n']) {
                        return Err(fail(
                            &item_field,
                            format!("{label:?}: a label may not hold ',', '\"' or a line break"),
                        ));
                    }
                    let value = if v.relative {
                        text.parse::<f64>().map_err(|_| {
                            fail(
                                &item_field,
                                format!("{text:?}: a relative list takes numbers (factors)"),
                            )
                        })?
                    } else {
                        parameter_value(description, &variable, &text).map_err(|e| {
                            fail(&item_field, format!("{:?} of {}: {e}", variable, origin()))
                        })?
                    };
                    values.push((label, value));
                }
                Distribution::List(values)
            };
            if integral && distribution.points().is_none() {
                return Err(fail(
                    &field,
                    format!(
                        "{:?} is {:?}: only Real variables take drawn values (use grid or list)",
                        v.variable, found.kind
                    ),
                ));
            }
            let nominal = if v.relative {
                if found.kind != VariableKind::Real {
                    return Err(fail(
                        &format!("{field}.relative"),
                        format!(
                            "{:?} is {:?}: only a Real variable can be varied relative to its start value",
                            v.variable, found.kind
                        ),
                    ));
                }
                let fixed = specs[participant]
                    .parameters
                    .iter()
                    .find(|(n, _)| *n == variable)
                    .map(|(_, x)| *x);
                let start =
                    fixed.or_else(|| found.start.as_deref().and_then(|s| s.trim().parse().ok()));
                match start {
                    Some(x) if f64::is_finite(x) => Some(x),
                    _ => {
                        return Err(fail(
                            &format!("{field}.relative"),
                            format!(
                                "{:?} has no start value in {} to be relative to",
                                v.variable,
                                specs[participant].fmu.display()
                            ),
                        ));
                    }
                }
            } else {
                None
            };
            quantities.push(Quantity {
                column: v.variable.clone(),
                participant,
                variable,
                distribution,
                nominal,
            });
        }

        let mut schedules: Vec<Schedule> = Vec::new();
        for (i, r) in raw.schedule.iter().enumerate() {
            let field = format!("schedule[{i}]");
            let (participant, variable) = find(&format!("{field}.variable"), &r.variable)?;
            let description = fmus[participant].description();
            check_settable(description, &variable).map_err(|e| {
                fail(
                    &format!("{field}.variable"),
                    format!("{:?}: {e}", r.variable),
                )
            })?;
            let found = description.variable(&variable).expect("checked above");
            if found.kind != VariableKind::Real {
                return Err(fail(
                    &format!("{field}.variable"),
                    format!(
                        "{:?} is {:?}: only Real variables can be scheduled",
                        r.variable, found.kind
                    ),
                ));
            }
            if quantities.iter().any(|q| q.column == r.variable)
                || schedules
                    .iter()
                    .any(|s| s.participant == participant && s.variable == variable)
            {
                return Err(fail(
                    &format!("{field}.variable"),
                    format!("{:?} is varied or scheduled already", r.variable),
                ));
            }
            let Some(on) = quantities.iter().position(|q| q.column == r.on) else {
                return Err(fail(
                    &format!("{field}.on"),
                    format!("{:?} is not a [[vary]] variable of the study", r.on),
                ));
            };
            if !(r.reference.is_finite() && r.reference > 0.0) {
                return Err(fail(
                    &format!("{field}.reference"),
                    format!("{:e} must be positive", r.reference),
                ));
            }
            if !r.power.is_finite() {
                return Err(fail(
                    &format!("{field}.power"),
                    format!("{} is not a finite number", r.power),
                ));
            }
            let fixed = specs[participant]
                .parameters
                .iter()
                .find(|(n, _)| *n == variable)
                .map(|(_, x)| *x);
            let Some(nominal) = fixed
                .or_else(|| found.start.as_deref().and_then(|s| s.trim().parse().ok()))
                .filter(|x: &f64| x.is_finite())
            else {
                return Err(fail(
                    &format!("{field}.variable"),
                    format!("{:?} has no start value to schedule", r.variable),
                ));
            };
            schedules.push(Schedule {
                participant,
                variable,
                on,
                reference: r.reference,
                power: r.power,
                nominal,
            });
        }

        let drawn = quantities.iter().any(|q| q.distribution.points().is_none());
        let samples = match (raw.samples, drawn) {
            (Some(0), _) => {
                return Err(fail("samples", "0: the study has no runs".into()));
            }
            (Some(n), _) => n,
            (None, true) => {
                return Err(fail(
                    "samples",
                    "missing: the study draws random values, give how many samples".into(),
                ));
            }
            (None, false) => 1,
        };
        let grid_points = quantities
            .iter()
            .filter_map(|q| q.distribution.points())
            .try_fold(1u64, |acc, n| acc.checked_mul(n as u64));
        match grid_points.and_then(|g| g.checked_mul(samples)) {
            Some(n) if n <= MAX_RUNS => {}
            _ => {
                return Err(fail(
                    "samples",
                    format!(
                        "{samples} samples times the grid and list points give more than {MAX_RUNS} runs"
                    ),
                ));
            }
        }

        // The recorded columns: the Real outputs of every participant.
        let recorded = |field: &str, column: &str| -> Result<(), String> {
            let (participant, variable) = find(field, column)?;
            let description = fmus[participant].description();
            match description.variable(&variable) {
                Some(v) if v.kind == VariableKind::Real && v.causality == Causality::Output => {
                    Ok(())
                }
                found => {
                    let outputs: Vec<&str> = description
                        .variables
                        .iter()
                        .filter(|v| {
                            v.kind == VariableKind::Real && v.causality == Causality::Output
                        })
                        .map(|v| v.name.as_str())
                        .collect();
                    Err(fail(
                        field,
                        format!(
                            "{column:?}: {} of {} (the recorded variables are its Real outputs: {})",
                            if found.is_some() {
                                "not a Real output"
                            } else {
                                "no such variable"
                            },
                            specs[participant].fmu.display(),
                            outputs.join(", ")
                        ),
                    ))
                }
            }
        };
        let mut metrics: Vec<Metric> = Vec::new();
        for (i, m) in raw.metrics.iter().enumerate() {
            let field = format!("metric[{i}]");
            if m.name.is_empty() || m.name.contains([',', '"', '\n']) {
                return Err(fail(
                    &format!("{field}.name"),
                    format!(
                        "{:?}: a name must be non-empty, without ',', '\"' or a line break",
                        m.name
                    ),
                ));
            }
            if metrics.iter().any(|x| x.name == m.name)
                || quantities.iter().any(|q| q.column == m.name)
                || ["run", "pass", "status"].contains(&m.name.as_str())
            {
                return Err(fail(
                    &format!("{field}.name"),
                    format!("{:?} is the name of another column", m.name),
                ));
            }
            recorded(&format!("{field}.variable"), &m.variable)?;
            let needs = |what: Option<f64>, name: &str| -> Result<f64, String> {
                match what {
                    Some(x) if x.is_finite() && x > 0.0 => Ok(x),
                    Some(x) => Err(fail(
                        &format!("{field}.{name}"),
                        format!("{x:e} must be positive"),
                    )),
                    None => Err(fail(
                        &format!("{field}.{name}"),
                        format!("missing: the kind {:?} needs it", m.kind),
                    )),
                }
            };
            let kind = match m.kind.as_str() {
                "max_abs" => MetricKind::MaxAbs,
                "max" => MetricKind::Max,
                "min" => MetricKind::Min,
                "mean" => MetricKind::Mean,
                "rms" => MetricKind::Rms,
                "final" => MetricKind::Final,
                "total_variation" => MetricKind::TotalVariationPerSecond,
                "max_rate" => MetricKind::MaxRate,
                "high_frequency_rms" => MetricKind::HighFrequencyRms {
                    cutoff: needs(m.cutoff, "cutoff")?,
                },
                "settling_time" => MetricKind::SettlingTime {
                    threshold: needs(m.threshold, "threshold")?,
                },
                other => {
                    return Err(fail(
                        &format!("{field}.kind"),
                        format!("{other:?} is not a metric (the metrics: {METRIC_KINDS})"),
                    ));
                }
            };
            let from = m.from.unwrap_or(start);
            let to = m.to.unwrap_or(raw.stop);
            if !(from.is_finite() && to.is_finite() && start <= from && from < to && to <= raw.stop)
            {
                return Err(fail(
                    &field,
                    format!(
                        "the window from = {from:e} to = {to:e} must lie in the run ({start:e} to {:e}) with from < to",
                        raw.stop
                    ),
                ));
            }
            let scale = m.scale.unwrap_or(1.0);
            if !(scale.is_finite() && scale != 0.0) {
                return Err(fail(
                    &format!("{field}.scale"),
                    format!("{scale:e} must be a finite non-zero number"),
                ));
            }
            metrics.push(Metric {
                name: m.name.clone(),
                column: m.variable.clone(),
                kind,
                from,
                to,
                scale,
            });
        }
        let mut criteria = Vec::new();
        for (i, c) in raw.criteria.iter().enumerate() {
            let field = format!("pass[{i}]");
            let Some(metric) = metrics.iter().position(|m| m.name == c.metric) else {
                let names: Vec<&str> = metrics.iter().map(|m| m.name.as_str()).collect();
                return Err(fail(
                    &format!("{field}.metric"),
                    format!(
                        "{:?} is not a [[metric]] of the study (the metrics: {})",
                        c.metric,
                        names.join(", ")
                    ),
                ));
            };
            let given: Vec<(Comparison, f64)> = [
                (Comparison::Below, c.below),
                (Comparison::AtMost, c.at_most),
                (Comparison::Above, c.above),
                (Comparison::AtLeast, c.at_least),
            ]
            .into_iter()
            .filter_map(|(k, v)| v.map(|v| (k, v)))
            .collect();
            let &[(comparison, limit)] = &given[..] else {
                return Err(fail(
                    &field,
                    "give exactly one of below, at_most, above, at_least".into(),
                ));
            };
            if !limit.is_finite() {
                return Err(fail(
                    &field,
                    format!("the limit {limit} is not a finite number"),
                ));
            }
            criteria.push(Criterion {
                metric,
                comparison,
                limit,
            });
        }

        let figures = raw.figures.unwrap_or(RawFigures {
            envelope: Vec::new(),
            points: None,
            group: None,
        });
        let mut traces = Vec::new();
        for (i, t) in figures.envelope.iter().enumerate() {
            let field = format!("figures.envelope[{i}]");
            recorded(&format!("{field}.variable"), &t.variable)?;
            let scale = t.scale.unwrap_or(1.0);
            if !(scale.is_finite() && scale != 0.0) {
                return Err(fail(
                    &format!("{field}.scale"),
                    format!("{scale:e} must be a finite non-zero number"),
                ));
            }
            traces.push(Trace {
                column: t.variable.clone(),
                scale,
                label: t.label.clone().unwrap_or_else(|| t.variable.clone()),
            });
        }
        let trace_points = figures.points.unwrap_or(300);
        if !(2..=100_000).contains(&trace_points) {
            return Err(fail(
                "figures.points",
                format!("{trace_points}: between 2 and 100000"),
            ));
        }
        let group = match &figures.group {
            None => None,
            Some(g) => match quantities.iter().position(|q| q.column == *g) {
                Some(q) if quantities[q].distribution.points().is_some() => Some(q),
                _ => {
                    return Err(fail(
                        "figures.group",
                        format!("{g:?} is not a [[vary]] variable with a grid or a list"),
                    ));
                }
            },
        };
        let warm_start = match &raw.warm_start {
            None => None,
            Some(warm) => {
                let until = warm.until;
                let steps = (until - start) / raw.step;
                if !(until.is_finite() && start < until && until < raw.stop) {
                    return Err(fail(
                        "warm_start.until",
                        format!(
                            "{until:e} must lie strictly between the start ({start:e} s) and the stop time ({:e} s)",
                            raw.stop
                        ),
                    ));
                }
                if (steps - steps.round()).abs() > 1e-6 * steps.round().max(1.0) {
                    return Err(fail(
                        "warm_start.until",
                        format!(
                            "{until:e} s is not a communication point: it must be the start plus a whole number of steps of {:e} s",
                            raw.step
                        ),
                    ));
                }
                for (spec, fmu) in specs.iter().zip(fmus) {
                    let d = fmu.description();
                    if !(d.can_get_and_set_fmu_state && d.can_serialize_fmu_state) {
                        return Err(fail(
                            "warm_start",
                            format!(
                                "participant {} ({}) does not declare {}=\"true\" in its modelDescription.xml: its state cannot be serialized, so the runs cannot start from a shared state (remove [warm_start])",
                                spec.name,
                                spec.fmu.display(),
                                fsmc_master::state_attributes(d.version)
                            ),
                        ));
                    }
                }
                let changed = quantities
                    .iter()
                    .enumerate()
                    .map(|(i, q)| (format!("vary[{i}].variable"), q.participant, &q.variable))
                    .chain(schedules.iter().enumerate().map(|(i, r)| {
                        (
                            format!("schedule[{i}].variable"),
                            r.participant,
                            &r.variable,
                        )
                    }));
                for (field, participant, variable) in changed {
                    let found = fmus[participant]
                        .description()
                        .variable(variable)
                        .expect("checked above");
                    let tunable = found.causality == Causality::Input
                        || (found.causality == Causality::Parameter
                            && found.variability == Variability::Tunable);
                    if !tunable {
                        return Err(fail(
                            &field,
                            format!(
                                "\"{}.{variable}\" is a {} {} of {}: with [warm_start] a varied quantity is set after the shared start at {until:e} s, which FMI allows only for inputs and tunable parameters; a {} {} cannot change after the shared transient (vary it without [warm_start])",
                                specs[participant].name,
                                found.variability,
                                found.causality,
                                specs[participant].fmu.display(),
                                found.variability,
                                found.causality,
                            ),
                        ));
                    }
                }
                for (i, (m, raw_metric)) in metrics.iter().zip(&raw.metrics).enumerate() {
                    if m.from < until {
                        let given = if raw_metric.from.is_some() {
                            "from"
                        } else {
                            "from (not given: the start time)"
                        };
                        return Err(fail(
                            &format!("metric[{i}].from"),
                            format!(
                                "{given} = {:e} s is before warm_start.until = {until:e} s: warm-started runs are recorded from {until:e} s on; give from = {until:e} or later",
                                m.from
                            ),
                        ));
                    }
                }
                Some(until)
            }
        };
        Ok(Study {
            warm_start,
            path: path.to_path_buf(),
            text,
            start,
            stop: raw.stop,
            step: raw.step,
            seed: raw.seed,
            samples,
            participants: specs,
            connection_specs: raw.connections,
            ssp: ssp_path,
            quantities,
            schedules,
            metrics,
            criteria,
            traces,
            trace_points,
            group,
        })
    }

    /// The number of grid and list combinations (1 without any).
    pub fn grid_points(&self) -> u64 {
        self.quantities
            .iter()
            .filter_map(|q| q.distribution.points())
            .map(|n| n as u64)
            .product()
    }

    /// The time from which each run is recorded: the warm start's, else the start time.
    pub fn recorded_from(&self) -> f64 {
        self.warm_start.unwrap_or(self.start)
    }

    /// The number of runs: samples × grid points.
    pub fn runs(&self) -> u64 {
        self.samples * self.grid_points()
    }
}

/// The most runs a study may have.
pub const MAX_RUNS: u64 = 1 << 32;

/// A variable a study may give a start value: a parameter or an input (not an output, a
/// calculated parameter, a local or a constant).
fn check_settable(description: &ModelDescription, name: &str) -> Result<(), String> {
    let Some(v) = description.variable(name) else {
        return Err("no such variable in the model description".into());
    };
    if v.variability == Variability::Constant {
        return Err("is a constant".into());
    }
    match v.causality {
        Causality::Parameter | Causality::Input => Ok(()),
        other => Err(format!(
            "is a variable of causality \"{other}\": only parameters and inputs take start values"
        )),
    }
}
