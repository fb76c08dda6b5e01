//! Parsing of an FMI 3.0 `modelDescription.xml` into the master's [`ModelDescription`].
//!
//! FMI 3.0 names each variable by its type (`<Float64>`, `<Int32>`, `<Enumeration>` ...), may
//! make it an array (`<Dimension start="n"/>`, or `<Dimension valueReference="vr"/>` naming a
//! structural parameter), and gives an array's start values as one row-major list. The master
//! connects and records scalars, so every array is listed element by element (`x[1]`,
//! `A[1,2]`), each with its own start value; [`Fmi3Description`] keeps the declarations, which
//! the instance needs to pack `fmi3Get/SetFloat64`'s values. Unknown elements (units, log
//! categories, annotations, ...) are skipped; every error names the source and the line.

use quick_xml::events::Event;
use std::collections::{HashMap, HashSet};

use super::MasterError;
use super::model_description::{
    DefaultExperiment, EnumerationItem, Fmi3Description, Fmi3Element, Fmi3Variable,
    ModelDescription, Parser, ROOT, ScalarVariable, SimpleType, VariableKind, is_path,
};
use fsmc_fmi::{BaseType3, Causality, FmiVersion, Variability};

/// The most scalar elements (all arrays together) a description may list: each costs the
/// master about 200 bytes, and a `<Dimension start="4000000000"/>` must be an error, not an
/// allocation failure.
pub const MAX_ELEMENTS: u64 = 1_000_000;

/// The variable element names of FMI 3.0 and what the master makes of them.
fn kind_of_variable(element: &str) -> Option<VariableKind> {
    Some(match element.parse::<BaseType3>().ok()? {
        BaseType3::Float64 => VariableKind::Real,
        BaseType3::Int32 => VariableKind::Integer,
        BaseType3::Int64 => VariableKind::Int64,
        BaseType3::Boolean => VariableKind::Boolean,
        BaseType3::String => VariableKind::String,
        BaseType3::Enumeration => VariableKind::Enumeration,
        _ => VariableKind::Other,
    })
}

/// The type definition element names of FMI 3.0 (`<Float64Type>` ...).
fn kind_of_type(element: &str) -> Option<VariableKind> {
    kind_of_variable(element.strip_suffix("Type")?)
}

/// One dimension as written.
enum Dimension {
    /// `start="n"`
    Fixed(u64),
    /// `valueReference="vr"`: the size is that structural parameter's value.
    Parameter(u32),
}

/// A variable whose end tag has not been seen yet.
struct Pending {
    line: usize,
    element: String,
    name: String,
    value_reference: u32,
    kind: VariableKind,
    causality: Causality,
    variability: Variability,
    start: Option<String>,
    declared_type: Option<String>,
    description: Option<String>,
    dimensions: Vec<(usize, Dimension)>,
}

/// An `<EnumerationType>` (or other type definition) whose end tag has not been seen yet.
struct PendingType {
    line: usize,
    simple_type: SimpleType,
    item_names: HashSet<String>,
}

/// The default variability FMI 3.0 gives a variable without the attribute.
fn default_variability(kind: VariableKind, causality: Causality) -> Variability {
    match (causality, kind) {
        (
            Causality::Parameter | Causality::CalculatedParameter | Causality::StructuralParameter,
            _,
        ) => Variability::Fixed,
        (_, VariableKind::Real) => Variability::Continuous,
        _ => Variability::Discrete,
    }
}

impl Parser<'_> {
    pub(super) fn parse3(&self) -> Result<ModelDescription, MasterError> {
        let mut reader = quick_xml::Reader::from_str(self.xml);
        reader.config_mut().check_end_names = true;

        let mut stack: Vec<String> = Vec::new();
        let mut root = None;
        let mut model_identifier: Option<String> = None;
        let mut can_handle_variable_step = false;
        let mut has_event_mode = false;
        let mut default_experiment = None;
        let mut declared: Vec<Pending> = Vec::new();
        let mut pending: Option<Pending> = None;
        let mut type_definitions: Vec<SimpleType> = Vec::new();
        let mut type_names = HashSet::new();
        let mut pending_type: Option<PendingType> = None;
        let mut outputs = Vec::new();
        let mut initial_unknowns = Vec::new();
        let mut seen_root_end = false;

        loop {
            let event = reader.read_event().map_err(|e| {
                self.error(
                    self.line_of(reader.error_position()),
                    format!("not well-formed XML: {e}"),
                )
            })?;
            let end = reader.buffer_position();
            let (tag, is_empty) = match event {
                Event::Start(tag) => (tag, false),
                Event::Empty(tag) => (tag, true),
                Event::End(tag) => {
                    let name = tag.name().as_ref().to_string();
                    let line = self.line_of(end);
                    if stack.pop().as_deref() != Some(name.as_str()) {
                        return Err(self.error(line, format!("unexpected </{name}>")));
                    }
                    if is_path(&stack, &[ROOT, "ModelVariables"])
                        && let Some(variable) = pending.take()
                    {
                        declared.push(variable);
                    }
                    if is_path(&stack, &[ROOT, "TypeDefinitions"])
                        && let Some(simple_type) = pending_type.take()
                    {
                        self.finish_type3(simple_type, &mut type_definitions, &mut type_names)?;
                    }
                    if stack.is_empty() {
                        seen_root_end = true;
                    }
                    continue;
                }
                Event::Eof => break,
                Event::Text(text) => {
                    if stack.is_empty() && !text.trim().is_empty() {
                        return Err(self.error(self.line_of(end), "text outside the root element"));
                    }
                    continue;
                }
                _ => continue,
            };
            let element = self.element(&tag, end)?;
            if seen_root_end {
                return Err(self.error(
                    element.line,
                    format!("second root element <{}>", element.name),
                ));
            }
            let open_name = (!is_empty).then(|| element.name.clone());
            if open_name.is_some() && stack.len() == super::MAX_NESTING {
                return Err(self.error(
                    element.line,
                    format!(
                        "<{}> is nested {} elements deep, more than the {} this reader accepts",
                        element.name,
                        stack.len() + 1,
                        super::MAX_NESTING
                    ),
                ));
            }
            let path: Vec<&str> = if stack.len() <= 3 {
                stack.iter().map(String::as_str).collect()
            } else {
                Vec::new()
            };
            match (path.as_slice(), element.name.as_str()) {
                (_, _) if stack.len() > 3 => {}
                ([], ROOT) => {
                    let version = self.required(&element, "fmiVersion")?;
                    if FmiVersion::from_attribute(version) != Some(FmiVersion::V3) {
                        return Err(self.error(
                            element.line,
                            format!("fmiVersion {version:?} is not FMI 3.0"),
                        ));
                    }
                    self.required(&element, "modelName")?;
                    self.required(&element, "instantiationToken")?;
                    root = Some(element);
                }
                ([], other) => {
                    return Err(self.error(
                        element.line,
                        format!("the root element is <{other}>, expected <{ROOT}>"),
                    ));
                }
                ([ROOT], "CoSimulation") => {
                    model_identifier =
                        Some(self.required(&element, "modelIdentifier")?.to_string());
                    can_handle_variable_step = self
                        .boolean(&element, "canHandleVariableCommunicationStepSize")?
                        .unwrap_or(false);
                    has_event_mode = self.boolean(&element, "hasEventMode")?.unwrap_or(false);
                }
                ([ROOT], "DefaultExperiment") => {
                    default_experiment = Some(DefaultExperiment {
                        start_time: self.real(&element, "startTime")?,
                        stop_time: self.real(&element, "stopTime")?,
                        step_size: self.real(&element, "stepSize")?,
                        tolerance: self.real(&element, "tolerance")?,
                    });
                }
                ([ROOT, "TypeDefinitions"], type_element) => {
                    if let Some(kind) = kind_of_type(type_element) {
                        let simple_type = PendingType {
                            line: element.line,
                            simple_type: SimpleType {
                                name: self.required(&element, "name")?.to_string(),
                                description: element.get("description").map(str::to_string),
                                kind,
                                items: Vec::new(),
                            },
                            item_names: HashSet::new(),
                        };
                        if is_empty {
                            self.finish_type3(simple_type, &mut type_definitions, &mut type_names)?;
                        } else {
                            pending_type = Some(simple_type);
                        }
                    }
                }
                ([ROOT, "TypeDefinitions", "EnumerationType"], "Item") => {
                    if let Some(pending) = pending_type.as_mut() {
                        let item = self.item3(&element, pending)?;
                        pending.item_names.insert(item.name.clone());
                        pending.simple_type.items.push(item);
                    }
                }
                ([ROOT, "ModelVariables"], variable_element) => {
                    if let Some(kind) = kind_of_variable(variable_element) {
                        let variable = self.start_variable3(&element, kind)?;
                        if is_empty {
                            declared.push(variable);
                        } else {
                            pending = Some(variable);
                        }
                    }
                }
                ([ROOT, "ModelVariables", _], "Dimension") => {
                    if let Some(variable) = pending.as_mut() {
                        let dimension = self.dimension(&element, &variable.name)?;
                        variable.dimensions.push((element.line, dimension));
                    }
                }
                ([ROOT, "ModelStructure"], unknown) => {
                    let list = match unknown {
                        "Output" => &mut outputs,
                        "InitialUnknown" => &mut initial_unknowns,
                        _ => {
                            if let Some(name) = open_name {
                                stack.push(name);
                            }
                            continue;
                        }
                    };
                    let vr = self.value_reference(&element, &format!("<{unknown}>"))?;
                    let dependencies = element
                        .get("dependencies")
                        .map(|text| {
                            text.split_ascii_whitespace()
                                .map(|t| {
                                    t.parse::<u32>().map_err(|_| {
                                        self.error(
                                            element.line,
                                            format!(
                                                "<{unknown} valueReference=\"{vr}\">: dependency {t:?} is not a value reference"
                                            ),
                                        )
                                    })
                                })
                                .collect::<Result<Vec<u32>, _>>()
                        })
                        .transpose()?;
                    list.push((element.line, vr, dependencies));
                }
                _ => {}
            }
            if let Some(name) = open_name {
                stack.push(name);
            }
        }

        let last_line = self.line_of(self.xml.len() as u64);
        if let Some(open) = stack.last() {
            return Err(self.error(
                last_line,
                format!("unexpected end of file: <{open}> is not closed"),
            ));
        }
        let Some(root) = root else {
            return Err(self.error(last_line, format!("no <{ROOT}> element")));
        };
        let Some(model_identifier) = model_identifier else {
            return Err(self.error(
                root.line,
                "no <CoSimulation> element: this FMU does not support Co-Simulation",
            ));
        };
        let (variables, fmi3_declared, clocks) = self.flatten(declared)?;
        // Every <Output> and <InitialUnknown> names a declared variable.
        let by_vr: HashMap<u32, &Fmi3Variable> = fmi3_declared
            .iter()
            .map(|v| (v.value_reference, v))
            .collect();
        let check = |list: Vec<(usize, u32, Option<Vec<u32>>)>, what: &str| {
            let mut checked = Vec::with_capacity(list.len());
            for (line, vr, dependencies) in list {
                match by_vr.get(&vr) {
                    None => {
                        return Err(self.error(
                            line,
                            format!("<{what} valueReference=\"{vr}\"> names no variable"),
                        ));
                    }
                    Some(v) if what == "Output" && v.causality != Causality::Output => {
                        return Err(self.error(
                            line,
                            format!(
                                "<Output valueReference=\"{vr}\"> names {:?}, whose causality is {}, not output",
                                v.name, v.causality
                            ),
                        ));
                    }
                    Some(_) => {}
                }
                if let Some(unknown) = dependencies
                    .iter()
                    .flatten()
                    .find(|d| !by_vr.contains_key(d))
                {
                    return Err(self.error(
                        line,
                        format!(
                            "<{what} valueReference=\"{vr}\">: dependency {unknown} names no variable"
                        ),
                    ));
                }
                checked.push((vr, dependencies));
            }
            Ok(checked)
        };
        let outputs = check(outputs, "Output")?;
        let initial_unknowns = check(initial_unknowns, "InitialUnknown")?;
        let attribute = |key: &str| root.get(key).unwrap_or_default().to_string();
        Ok(ModelDescription {
            fmi_version: attribute("fmiVersion"),
            version: FmiVersion::V3,
            model_name: attribute("modelName"),
            guid: attribute("instantiationToken"),
            model_identifier,
            can_handle_variable_step,
            // FMU states of FMI 3.0 FMUs are not used by this master.
            can_get_and_set_fmu_state: false,
            can_serialize_fmu_state: false,
            type_definitions,
            variables,
            default_experiment,
            fmi3: Some(Fmi3Description {
                declared: fmi3_declared,
                has_event_mode,
                clocks,
                outputs,
                initial_unknowns,
            }),
        })
    }

    fn value_reference(
        &self,
        element: &super::model_description::Element,
        what: &str,
    ) -> Result<u32, MasterError> {
        let text = self.required(element, "valueReference")?;
        text.trim().parse::<u32>().map_err(|_| {
            self.error(
                element.line,
                format!("{what}: valueReference={text:?} is not an unsigned 32-bit integer"),
            )
        })
    }

    fn start_variable3(
        &self,
        element: &super::model_description::Element,
        kind: VariableKind,
    ) -> Result<Pending, MasterError> {
        let name = self.required(element, "name")?.to_string();
        let value_reference = self.value_reference(element, &format!("variable {name:?}"))?;
        let causality = self
            .word(element, "causality", &name)?
            .unwrap_or(Causality::DEFAULT);
        let variability = self
            .word(element, "variability", &name)?
            .unwrap_or(default_variability(kind, causality));
        Ok(Pending {
            line: element.line,
            element: element.name.clone(),
            name,
            value_reference,
            kind,
            causality,
            variability,
            start: element.get("start").map(str::to_string),
            declared_type: element.get("declaredType").map(str::to_string),
            description: element.get("description").map(str::to_string),
            dimensions: Vec::new(),
        })
    }

    fn dimension(
        &self,
        element: &super::model_description::Element,
        variable: &str,
    ) -> Result<Dimension, MasterError> {
        match (element.get("start"), element.get("valueReference")) {
            (Some(start), None) => start.trim().parse::<u64>().map(Dimension::Fixed).map_err(|_| {
                self.error(
                    element.line,
                    format!("variable {variable:?}: <Dimension start={start:?}> is not a size (an unsigned integer)"),
                )
            }),
            (None, Some(_)) => Ok(Dimension::Parameter(
                self.value_reference(element, &format!("variable {variable:?}: <Dimension>"))?,
            )),
            _ => Err(self.error(
                element.line,
                format!(
                    "variable {variable:?}: a <Dimension> needs exactly one of start and valueReference"
                ),
            )),
        }
    }

    fn item3(
        &self,
        element: &super::model_description::Element,
        pending: &PendingType,
    ) -> Result<EnumerationItem, MasterError> {
        let name = self.required(element, "name")?.to_string();
        let text = self.required(element, "value")?;
        let type_name = &pending.simple_type.name;
        let value = text.trim().parse::<i32>().map_err(|_| {
            self.error(
                element.line,
                format!(
                    "item {name:?} of type {type_name:?}: value={text:?} is not an integer in the 32-bit range"
                ),
            )
        })?;
        if pending.item_names.contains(&name) {
            return Err(self.error(
                element.line,
                format!("item name {name:?} is used twice in type {type_name:?}"),
            ));
        }
        Ok(EnumerationItem {
            name,
            value,
            description: element.get("description").map(str::to_string),
        })
    }

    fn finish_type3(
        &self,
        pending: PendingType,
        type_definitions: &mut Vec<SimpleType>,
        type_names: &mut HashSet<String>,
    ) -> Result<(), MasterError> {
        if !type_names.insert(pending.simple_type.name.clone()) {
            return Err(self.error(
                pending.line,
                format!("type name {:?} is used twice", pending.simple_type.name),
            ));
        }
        type_definitions.push(pending.simple_type);
        Ok(())
    }

    /// The declared variables as scalars, the declarations with their resolved sizes, and
    /// the clocks' names.
    #[allow(clippy::type_complexity)]
    fn flatten(
        &self,
        declared: Vec<Pending>,
    ) -> Result<(Vec<ScalarVariable>, Vec<Fmi3Variable>, Vec<String>), MasterError> {
        // Structural parameters by value reference: their start values size the arrays.
        let mut by_vr: HashMap<u32, &Pending> = HashMap::with_capacity(declared.len());
        for variable in &declared {
            if let Some(earlier) = by_vr.insert(variable.value_reference, variable) {
                return Err(self.error(
                    variable.line,
                    format!(
                        "variable {:?} has valueReference {}, which {:?} has already",
                        variable.name, variable.value_reference, earlier.name
                    ),
                ));
            }
        }
        let mut sizes = Vec::with_capacity(declared.len());
        let mut total: u64 = 0;
        for variable in &declared {
            let mut dimensions = Vec::with_capacity(variable.dimensions.len());
            for (line, dimension) in &variable.dimensions {
                let size = match *dimension {
                    Dimension::Fixed(size) => size,
                    Dimension::Parameter(vr) => {
                        let Some(parameter) = by_vr.get(&vr) else {
                            return Err(self.error(
                                *line,
                                format!(
                                    "variable {:?}: <Dimension valueReference=\"{vr}\"> names no variable",
                                    variable.name
                                ),
                            ));
                        };
                        let size = (parameter.causality == Causality::StructuralParameter
                            && parameter.dimensions.is_empty()
                            && matches!(
                                parameter.element.as_str(),
                                "UInt64" | "UInt32" | "UInt16" | "UInt8" | "Int64" | "Int32"
                            ))
                        .then(|| parameter.start.as_deref()?.trim().parse::<u64>().ok())
                        .flatten();
                        let Some(size) = size else {
                            return Err(self.error(
                                *line,
                                format!(
                                    "variable {:?}: <Dimension valueReference=\"{vr}\"> names {:?}, which is not a scalar integer structuralParameter with a start value that is a size",
                                    variable.name, parameter.name
                                ),
                            ));
                        };
                        size
                    }
                };
                dimensions.push(size);
            }
            let count = dimensions
                .iter()
                .try_fold(1u64, |n, &d| n.checked_mul(d))
                .filter(|&n| n <= MAX_ELEMENTS);
            let Some(count) = count else {
                return Err(self.error(
                    variable.line,
                    format!(
                        "variable {:?} has dimensions {dimensions:?}: more than the {MAX_ELEMENTS} elements the master accepts",
                        variable.name
                    ),
                ));
            };
            total += count;
            if total > MAX_ELEMENTS {
                return Err(self.error(
                    variable.line,
                    format!(
                        "the variables up to {:?} have {total} elements in all, more than the {MAX_ELEMENTS} the master accepts",
                        variable.name
                    ),
                ));
            }
            sizes.push(dimensions);
        }

        let mut variables = Vec::with_capacity(total as usize);
        let mut names = HashSet::with_capacity(total as usize);
        let mut fmi3_declared = Vec::with_capacity(declared.len());
        let mut clocks = Vec::new();
        for (position, (variable, dimensions)) in declared.into_iter().zip(sizes).enumerate() {
            if variable.element == "Clock" {
                clocks.push(variable.name.clone());
            }
            let count = dimensions.iter().product::<u64>() as usize;
            let starts: Option<Vec<&str>> = variable
                .start
                .as_deref()
                .map(|s| s.split_ascii_whitespace().collect());
            let is_array = !variable.dimensions.is_empty();
            if let Some(starts) = &starts
                && is_array
                && starts.len() != count
            {
                return Err(self.error(
                    variable.line,
                    format!(
                        "array {:?} has {count} elements (dimensions {dimensions:?}) but {} start values",
                        variable.name,
                        starts.len()
                    ),
                ));
            }
            let first = variables.len();
            for index in 0..count {
                let name = if is_array {
                    element_name(&variable.name, &dimensions, index)
                } else {
                    variable.name.clone()
                };
                if !names.insert(name.clone()) {
                    return Err(self.error(
                        variable.line,
                        format!("variable name {name:?} is used twice"),
                    ));
                }
                let start = match (&starts, is_array) {
                    (Some(starts), true) => Some(starts[index].to_string()),
                    (Some(_), false) => variable.start.clone(),
                    (None, _) => None,
                };
                let handle = u32::try_from(variables.len()).expect("at most MAX_ELEMENTS");
                variables.push(ScalarVariable {
                    name,
                    value_reference: handle,
                    causality: variable.causality,
                    variability: variable.variability,
                    kind: variable.kind,
                    start,
                    declared_type: variable.declared_type.clone(),
                    description: variable.description.clone(),
                    fmi3: Some(Fmi3Element {
                        value_reference: variable.value_reference,
                        declared: position,
                        index,
                    }),
                });
            }
            fmi3_declared.push(Fmi3Variable {
                name: variable.name,
                value_reference: variable.value_reference,
                kind: variable.kind,
                causality: variable.causality,
                dimensions,
                first,
                count,
            });
        }
        Ok((variables, fmi3_declared, clocks))
    }
}

/// `x[2]`, `A[1,2]`: the 1-based indices of row-major element `index` of an array of these
/// dimensions.
fn element_name(name: &str, dimensions: &[u64], index: usize) -> String {
    let mut indices = vec![0u64; dimensions.len()];
    let mut rest = index as u64;
    for (slot, &size) in indices.iter_mut().zip(dimensions).rev() {
        *slot = rest % size + 1;
        rest /= size;
    }
    let list: Vec<String> = indices.iter().map(u64::to_string).collect();
    format!("{name}[{}]", list.join(","))
}

#[cfg(test)]
mod tests {
    use super::*;

    const ARRAYS: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="C" instantiationToken="{token}">
  <CoSimulation modelIdentifier="C" canHandleVariableCommunicationStepSize="true"/>
  <TypeDefinitions>
    <Float64Type name="Time" unit="s"/>
    <EnumerationType name="Law">
      <Item name="fsmc" value="1"/>
      <Item name="smc" value="2"/>
    </EnumerationType>
  </TypeDefinitions>
  <DefaultExperiment startTime="0" stopTime="10" stepSize="0.001"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" declaredType="Time"/>
    <Float64 name="u" valueReference="1" causality="output"/>
    <Float64 name="x" valueReference="5" causality="input" start="0.5 -1">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="A" valueReference="7" causality="parameter" variability="fixed" start="2 0 1 0 3 4">
      <Dimension start="2"/>
      <Dimension valueReference="30"/>
    </Float64>
    <UInt64 name="m" valueReference="30" causality="structuralParameter" variability="fixed" start="3"/>
    <Enumeration name="law" valueReference="17" causality="parameter" declaredType="Law" start="1"/>
    <Int32 name="n" valueReference="18" causality="output"/>
    <Int64 name="big" valueReference="19" causality="parameter" start="7"/>
    <Boolean name="on" valueReference="20" causality="output"/>
    <Clock name="tick" valueReference="21" causality="input" intervalVariability="constant" intervalDecimal="0.1"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="1" dependencies="5"/>
    <Output valueReference="18"/>
    <Output valueReference="20" dependencies=""/>
    <InitialUnknown valueReference="1" dependencies=""/>
  </ModelStructure>
</fmiModelDescription>
"#;

    fn error_of(xml: &str) -> (usize, String) {
        match ModelDescription::parse(xml, "test.xml") {
            Err(MasterError::ModelDescription { line, message, .. }) => (line, message),
            other => panic!("expected a model description error, got {other:?}"),
        }
    }

    #[test]
    fn arrays_are_listed_element_by_element_with_their_start_values() {
        let md = ModelDescription::parse(ARRAYS, "test.xml").unwrap();
        assert!(md.is_fmi3());
        assert_eq!(md.fmi_version, "3.0");
        assert_eq!(md.guid, "{token}");
        assert_eq!(md.model_identifier, "C");
        assert!(md.can_handle_variable_step);
        assert_eq!(md.default_experiment.unwrap().step_size, Some(1e-3));
        let names: Vec<&str> = md.variables.iter().map(|v| v.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "time", "u", "x[1]", "x[2]", "A[1,1]", "A[1,2]", "A[1,3]", "A[2,1]", "A[2,2]",
                "A[2,3]", "m", "law", "n", "big", "on", "tick"
            ]
        );
        // Handles are positions; the FMI value reference and the element are kept.
        for (k, v) in md.variables.iter().enumerate() {
            assert_eq!(v.value_reference as usize, k);
        }
        let a23 = md.variable("A[2,3]").unwrap();
        assert_eq!(a23.start.as_deref(), Some("4"));
        assert_eq!(
            a23.fmi3.unwrap(),
            Fmi3Element {
                value_reference: 7,
                declared: 3,
                index: 5
            }
        );
        assert_eq!(md.variable("x[2]").unwrap().start.as_deref(), Some("-1"));
        assert_eq!(md.variable("x[1]").unwrap().causality, Causality::Input);
        assert_eq!(md.variable("A[1,2]").unwrap().kind, VariableKind::Real);
        assert_eq!(md.variable("law").unwrap().kind, VariableKind::Enumeration);
        assert_eq!(md.variable("law").unwrap().variability, Variability::Fixed);
        assert_eq!(md.variable("n").unwrap().kind, VariableKind::Integer);
        assert_eq!(md.variable("n").unwrap().variability, Variability::Discrete);
        assert_eq!(md.variable("big").unwrap().kind, VariableKind::Int64);
        assert_eq!(md.variable("on").unwrap().kind, VariableKind::Boolean);
        assert_eq!(md.variable("tick").unwrap().kind, VariableKind::Other);
        assert_eq!(
            md.variable("u").unwrap().variability,
            Variability::Continuous
        );
        let law = md.declared_type(md.variable("law").unwrap()).unwrap();
        assert_eq!(law.items_list(), "fsmc = 1, smc = 2");
        assert_eq!(md.simple_type("Time").unwrap().kind, VariableKind::Real);

        let fmi3 = md.fmi3.as_ref().unwrap();
        assert_eq!(fmi3.clocks, ["tick"]);
        assert!(!fmi3.has_event_mode);
        let a = &fmi3.declared[3];
        assert_eq!(
            (a.name.as_str(), a.dimensions.as_slice(), a.first, a.count),
            ("A", &[2u64, 3][..], 4, 6)
        );
        assert_eq!(
            fmi3.outputs,
            [(1, Some(vec![5])), (18, None), (20, Some(vec![]))]
        );
        assert_eq!(fmi3.initial_unknowns, [(1, Some(vec![]))]);
        assert_eq!(md.outputs().count(), 3);
        assert_eq!(md.inputs().count(), 3);
    }

    #[test]
    fn errors_name_the_line_and_the_reason() {
        let (line, message) = error_of(&ARRAYS.replace("start=\"0.5 -1\"", "start=\"0.5\""));
        assert_eq!(line, 15);
        assert!(
            message.contains("\"x\" has 2 elements") && message.contains("1 start values"),
            "{message}"
        );
        let (line, message) = error_of(&ARRAYS.replace(
            "<Dimension start=\"2\"/>\n    </Float64>",
            "<Dimension start=\"two\"/>\n    </Float64>",
        ));
        assert_eq!(line, 16);
        assert!(message.contains("\"two\""), "{message}");
        let (line, message) = error_of(&ARRAYS.replace(
            "causality=\"structuralParameter\"",
            "causality=\"parameter\"",
        ));
        assert_eq!(line, 20);
        assert!(
            message.contains("\"m\"") && message.contains("structuralParameter"),
            "{message}"
        );
        let (_, message) = error_of(&ARRAYS.replace(
            "<Dimension valueReference=\"30\"/>",
            "<Dimension valueReference=\"99\"/>",
        ));
        assert!(message.contains("names no variable"), "{message}");
        let (line, message) = error_of(&ARRAYS.replace(
            "valueReference=\"18\" causality",
            "valueReference=\"17\" causality",
        ));
        assert_eq!(line, 24);
        assert!(message.contains("\"law\" has already"), "{message}");
        let (line, message) = error_of(&ARRAYS.replace(" instantiationToken=\"{token}\"", ""));
        assert_eq!(line, 2);
        assert!(message.contains("instantiationToken"), "{message}");
        let (line, message) = error_of(&ARRAYS.replace(
            "<Output valueReference=\"18\"/>",
            "<Output valueReference=\"17\"/>",
        ));
        assert_eq!(line, 31);
        assert!(
            message.contains("\"law\"") && message.contains("parameter"),
            "{message}"
        );
        let (_, message) = error_of(&ARRAYS.replace("dependencies=\"5\"", "dependencies=\"5 99\""));
        assert!(message.contains("dependency 99"), "{message}");
        let (_, message) = error_of(&ARRAYS.replace(
            "<Dimension start=\"2\"/>\n    </Float64>",
            "<Dimension start=\"4000000000\"/>\n    </Float64>",
        ));
        assert!(message.contains("1000000"), "{message}");
        let (_, message) = error_of(&ARRAYS.replace("name=\"n\"", "name=\"x[1]\""));
        assert!(message.contains("\"x[1]\" is used twice"), "{message}");
        let (_, message) = error_of(&ARRAYS.replace("fmiVersion=\"3.0\"", "fmiVersion=\"4.0\""));
        assert!(message.contains("4.0"), "{message}");
    }

    #[test]
    fn element_names_are_row_major_and_one_based() {
        assert_eq!(element_name("x", &[3], 2), "x[3]");
        assert_eq!(element_name("A", &[2, 3], 3), "A[2,1]");
        assert_eq!(element_name("T", &[2, 2, 2], 5), "T[2,1,2]");
    }
}
