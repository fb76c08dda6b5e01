//! A system to co-simulate: loaded FMUs with their participant names, start values and
//! connections, from FMU files or from an SSP. Loaded once, it can be run many times (each
//! run instantiates the FMUs afresh), with other start values in between.

use fsmc_fmi::Causality;
use std::path::{Path, PathBuf};

use super::MasterError;
use super::cosim::{
    Connection, Options, Participant, RunError, Trajectory, connect_by_name, parameter_value,
    parse_connection, run_jacobi,
};
use super::fmu::{Fmu, LoadOptions};
use super::model_description::VariableKind;
use super::ssp::Ssp;

/// FMUs, their names, start values and connections: everything a run needs but the times.
#[derive(Debug)]
pub struct System {
    /// The system's name (the SSP's, or "system").
    pub name: String,
    fmus: Vec<Fmu>,
    names: Vec<String>,
    /// Per participant: (variable, value), in the order they are set; one entry per variable.
    parameters: Vec<Vec<(String, f64)>>,
    connections: Vec<Connection>,
    /// The start and stop time the system suggests: the SSP's DefaultExperiment, else the
    /// first FMU's.
    pub start_time: Option<f64>,
    pub stop_time: Option<f64>,
    /// The step size the first FMU suggests (SSP 1.0 has none).
    pub step_size: Option<f64>,
}

impl System {
    /// Loads FMU files; each participant is named by its modelIdentifier (`_2`, `_3`, ...
    /// appended to repeated ones) and every Real output is connected to the Real input of the
    /// same name of every other participant ([`connect_by_name`]; [`System::connect`]
    /// replaces that).
    pub fn from_fmus(paths: &[PathBuf], options: &LoadOptions) -> Result<System, MasterError> {
        if paths.is_empty() {
            return Err(MasterError::Options {
                message: "no FMU given".into(),
            });
        }
        let fmus = paths
            .iter()
            .map(|p| Fmu::load_with(p, options))
            .collect::<Result<Vec<_>, _>>()?;
        let mut names: Vec<String> = Vec::new();
        for fmu in &fmus {
            let base = fmu.description().model_identifier.clone();
            let mut name = base.clone();
            let mut k = 2;
            while names.contains(&name) {
                name = format!("{base}_{k}");
                k += 1;
            }
            names.push(name);
        }
        let experiment = fmus[0].description().default_experiment;
        let mut system = System {
            name: "system".into(),
            parameters: vec![Vec::new(); fmus.len()],
            fmus,
            names,
            connections: Vec::new(),
            start_time: experiment.as_ref().and_then(|e| e.start_time),
            stop_time: experiment.as_ref().and_then(|e| e.stop_time),
            step_size: experiment.as_ref().and_then(|e| e.step_size),
        };
        system.connections = connect_by_name(&system.participants());
        Ok(system)
    }

    /// Loads an SSP 1.0 file: its components (FMUs) as participants named as in the SSP, its
    /// connections, its parameter values, its DefaultExperiment (docs/ssp.md).
    pub fn from_ssp(path: &Path, options: &LoadOptions) -> Result<System, MasterError> {
        let ssp = Ssp::open(path, &options.limits)?;
        let mut fmus = Vec::new();
        for component in &ssp.components {
            let extracted = ssp.fmu_path(component);
            let inside = PathBuf::from(format!("{}!{}", ssp.path.display(), component.source));
            let mut fmu = Fmu::load_with(&extracted, options).map_err(|e| {
                // Named by its place in the SSP, not by the temporary file.
                let message = e.to_string().replace(
                    &extracted.display().to_string(),
                    &inside.display().to_string(),
                );
                ssp.error(
                    component.line,
                    format!(
                        "<Component name={:?}>: its FMU {} cannot be loaded: {message}",
                        component.name, component.source
                    ),
                )
            })?;
            fmu.set_path(inside);
            fmus.push(fmu);
        }
        // Every connector must be a variable of its FMU, of the same causality and type.
        for (component, fmu) in ssp.components.iter().zip(&fmus) {
            for connector in &component.connectors {
                let at = |message: String| {
                    ssp.error(
                        connector.line,
                        format!(
                            "<Connector name={:?}> of component {:?}: {message}",
                            connector.name, component.name
                        ),
                    )
                };
                let Some(variable) = fmu.description().variable(&connector.name) else {
                    return Err(at(format!(
                        "unknown connector: {} has no variable of that name",
                        component.source
                    )));
                };
                if connector.kind == "inout" {
                    return Err(at(
                        "kind \"inout\" is not supported by this master (docs/ssp.md)".into(),
                    ));
                }
                if connector.kind != variable.causality.as_str() {
                    return Err(at(format!(
                        "its kind {:?} differs from the variable's causality {:?}",
                        connector.kind,
                        variable.causality.as_str()
                    )));
                }
                if let Some(type_name) = &connector.type_name {
                    let matches = matches!(
                        (type_name.as_str(), variable.kind),
                        ("Real", VariableKind::Real)
                            | ("Integer", VariableKind::Integer)
                            | ("Boolean", VariableKind::Boolean)
                            | ("String", VariableKind::String)
                            | ("Enumeration", VariableKind::Enumeration)
                    );
                    if !matches {
                        return Err(at(format!(
                            "its type {type_name} differs from the variable's type {:?}",
                            variable.kind
                        )));
                    }
                }
            }
        }
        ssp.check_connections()?;
        let names: Vec<String> = ssp.components.iter().map(|c| c.name.clone()).collect();
        let mut connections = Vec::new();
        for c in &ssp.connections {
            let i = names
                .iter()
                .position(|n| *n == c.start_element)
                .expect("checked");
            let j = names
                .iter()
                .position(|n| *n == c.end_element)
                .expect("checked");
            let from = fmus[i]
                .description()
                .variable(&c.start_connector)
                .expect("checked");
            let to = fmus[j]
                .description()
                .variable(&c.end_connector)
                .expect("checked");
            let group = |kind| match kind {
                VariableKind::Enumeration => VariableKind::Integer,
                kind => kind,
            };
            if from.kind == VariableKind::String || group(from.kind) != group(to.kind) {
                return Err(ssp.error(
                    c.line,
                    format!(
                        "<Connection {}.{} -> {}.{}>: a connection from a {:?} to a {:?} variable is not supported by this master (Real, Integer/Enumeration or Boolean on both ends; docs/ssp.md)",
                        c.start_element, c.start_connector, c.end_element, c.end_connector, from.kind, to.kind
                    ),
                ));
            }
            // The master passes numbers as they are: a value in one unit read as another
            // would be wrong by a factor nobody sees.
            if let (Some(from_unit), Some(to_unit)) = (&from.unit, &to.unit)
                && from_unit != to_unit
            {
                return Err(ssp.error(
                    c.line,
                    format!(
                        "<Connection {}.{} -> {}.{}>: the units differ: {}.{} is in {from_unit:?}, {}.{} in {to_unit:?}; this master does not convert units (connect variables of one unit, or give one of them no unit; docs/ssp.md)",
                        c.start_element, c.start_connector, c.end_element, c.end_connector,
                        c.start_element, c.start_connector, c.end_element, c.end_connector
                    ),
                ));
            }
            connections.push(Connection {
                from: (i, from.value_reference),
                to: (j, to.value_reference),
                kind: from.kind,
            });
        }
        let experiment = fmus[0].description().default_experiment;
        let mut system = System {
            name: ssp.name.clone(),
            parameters: vec![Vec::new(); fmus.len()],
            fmus,
            names,
            connections,
            start_time: ssp
                .start_time
                .or(experiment.as_ref().and_then(|e| e.start_time)),
            stop_time: ssp
                .stop_time
                .or(experiment.as_ref().and_then(|e| e.stop_time)),
            step_size: experiment.as_ref().and_then(|e| e.step_size),
        };
        for p in &ssp.parameters {
            let Some(i) = system.names.iter().position(|n| *n == p.component) else {
                return Err(MasterError::Ssp {
                    ssp: ssp.path.clone(),
                    file: p.origin.clone(),
                    line: 0,
                    message: format!(
                        "parameter {}.{}: no component {:?} (components: {})",
                        p.component,
                        p.variable,
                        p.component,
                        system.names.join(", ")
                    ),
                });
            };
            let causality = system.fmus[i]
                .description()
                .variable(&p.variable)
                .map(|v| v.causality);
            let refused = match causality {
                Some(Causality::Parameter | Causality::Input) | None => None,
                Some(other) => Some(format!(
                    "is of causality {other}: parameter values go to parameters and inputs"
                )),
            };
            let result = match refused {
                Some(message) => Err(message),
                None => parameter_value(system.fmus[i].description(), &p.variable, &p.value)
                    .map(|value| system.set_parameter_value(i, &p.variable, value)),
            };
            result.map_err(|message| MasterError::Ssp {
                ssp: ssp.path.clone(),
                file: p.origin.clone(),
                line: 0,
                message: format!(
                    "parameter {}.{} = {:?}: {message}",
                    p.component, p.variable, p.value
                ),
            })?;
        }
        Ok(system)
    }

    /// The participants' names, in order.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The loaded FMUs, in participant order.
    pub fn fmus(&self) -> &[Fmu] {
        &self.fmus
    }

    /// The connections of a run.
    pub fn connections(&self) -> &[Connection] {
        &self.connections
    }

    /// Replaces the connections by these `From.output=To.input` ones ([`parse_connection`]).
    pub fn connect(&mut self, specs: &[String]) -> Result<(), MasterError> {
        let participants = self.participants();
        let connections = specs
            .iter()
            .map(|spec| parse_connection(spec, &participants))
            .collect::<Result<Vec<_>, _>>()?;
        self.connections = connections;
        Ok(())
    }

    /// Sets a start value of a participant's variable, given as text ([`parameter_value`]:
    /// a number, an enumeration item's name, `true`/`false`), replacing an earlier value of
    /// the same variable. Applied before initialization in every later run.
    pub fn set_parameter(
        &mut self,
        participant: &str,
        variable: &str,
        text: &str,
    ) -> Result<(), MasterError> {
        let Some(i) = self.names.iter().position(|n| n == participant) else {
            return Err(MasterError::Variable {
                origin: format!("system {}", self.name),
                variable: format!("{participant}.{variable}"),
                message: format!(
                    "no participant named {participant:?} (participants: {})",
                    self.names.join(", ")
                ),
            });
        };
        let value =
            parameter_value(self.fmus[i].description(), variable, text).map_err(|message| {
                MasterError::Variable {
                    origin: format!(
                        "{} (participant {participant})",
                        self.fmus[i].path().display()
                    ),
                    variable: variable.to_string(),
                    message,
                }
            })?;
        self.set_parameter_value(i, variable, value);
        Ok(())
    }

    /// Sets a start value by participant index and number (see [`System::set_parameter`]);
    /// the number is checked against the variable's type when a run starts.
    pub fn set_parameter_value(&mut self, participant: usize, variable: &str, value: f64) {
        let values = &mut self.parameters[participant];
        match values.iter_mut().find(|(name, _)| name == variable) {
            Some(entry) => entry.1 = value,
            None => values.push((variable.to_string(), value)),
        }
    }

    /// The start values set so far of a participant.
    pub fn parameters(&self, participant: usize) -> &[(String, f64)] {
        &self.parameters[participant]
    }

    /// The participants of a run, with the start values set so far (a caller may add more).
    pub fn participants(&self) -> Vec<Participant<'_>> {
        self.fmus
            .iter()
            .zip(&self.names)
            .zip(&self.parameters)
            .map(|((fmu, name), parameters)| Participant {
                name: name.clone(),
                fmu,
                parameters: parameters.clone(),
            })
            .collect()
    }

    /// The Options of a run over the system's suggested times: `start` / `stop` / `step`
    /// where given, else the system's, else 0 s, 10 s and 1 ms.
    pub fn options(&self, start: Option<f64>, stop: Option<f64>, step: Option<f64>) -> Options {
        Options::new(
            start.or(self.start_time).unwrap_or(0.0),
            stop.or(self.stop_time).unwrap_or(10.0),
            step.or(self.step_size).unwrap_or(1e-3),
        )
    }

    /// One run ([`run_jacobi`]) of the participants and connections of the system.
    pub fn run(&self, options: Options) -> Result<Trajectory, Box<RunError>> {
        run_jacobi(&self.participants(), &self.connections, options)
    }
}
