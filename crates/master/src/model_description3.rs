//! Parsing of an FMI 3.0 `modelDescription.xml` into the master's [`ModelDescription`].
//!
//! FMI 3.0 names each variable by its type (`<Float64>`, `<Int32>`, `<Enumeration>` ...), may
//! make it an array (`<Dimension start="n"/>`, or `<Dimension valueReference="vr"/>` naming a
//! structural parameter), and gives an array's start values as one row-major list. The master
//! connects and records scalars, so every array is listed element by element (`x[1]`,
//! `A[1,2]`), each with its own start value; [`Fmi3Description`] keeps the declarations, which
//! the instance needs to pack `fmi3Get/SetFloat64`'s values. Unknown elements (units, log
//! categories, annotations, ...) are skipped; every error names the source and the line.

use std::collections::{HashMap, HashSet};

use super::MasterError;
use super::model_description::{
    Element, EndTag, Fmi3Description, Fmi3Element, Fmi3Variable, ModelDescription, Parser, ROOT,
    Reader, ScalarVariable, Tag, TypeDefinitions, VariableKind, is_path,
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
    unit: Option<String>,
    dimensions: Vec<(usize, Dimension)>,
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

/// What only the FMI 3.0 reader knows: variables named by their type, with `<Dimension>`s;
/// `<Float64Type>` ... `<EnumerationType>`; `<ModelStructure>`; `hasEventMode`.
#[derive(Default)]
struct Reader3 {
    declared: Vec<Pending>,
    pending: Option<Pending>,
    types: TypeDefinitions,
    /// `<Output>` and `<InitialUnknown>`: line, value reference, dependencies.
    outputs: Vec<Unknown>,
    initial_unknowns: Vec<Unknown>,
    has_event_mode: bool,
}

/// An `<Output>` or `<InitialUnknown>` as written: its line, value reference, dependencies.
type Unknown = (usize, u32, Option<Vec<u32>>);

impl Reader for Reader3 {
    const VERSION: FmiVersion = FmiVersion::V3;
    const TOKEN: &'static str = "instantiationToken";
    /// `fmiModelDescription/ModelVariables/Float64`.
    const DEEPEST_KNOWN_PATH: usize = 3;
    const FMU_STATE_ATTRIBUTES: [&'static str; 2] =
        ["canGetAndSetFMUState", "canSerializeFMUState"];

    fn start(&mut self, parser: &Parser<'_>, tag: Tag<'_>) -> Result<(), MasterError> {
        let (element, is_empty) = (tag.element, tag.is_empty);
        match (tag.path, element.name.as_str()) {
            ([ROOT], "CoSimulation") => {
                self.has_event_mode = parser.boolean(element, "hasEventMode")?.unwrap_or(false);
            }
            ([ROOT, "TypeDefinitions"], type_element) => {
                if let Some(kind) = kind_of_type(type_element) {
                    self.types.open(parser, element, Some(kind), is_empty)?;
                }
            }
            ([ROOT, "TypeDefinitions", "EnumerationType"], "Item") => {
                self.types.item(parser, element)?;
            }
            ([ROOT, "ModelVariables"], variable_element) => {
                if let Some(kind) = kind_of_variable(variable_element) {
                    let variable = start_variable(parser, element, kind)?;
                    if is_empty {
                        self.declared.push(variable);
                    } else {
                        self.pending = Some(variable);
                    }
                }
            }
            ([ROOT, "ModelVariables", _], "Dimension") => {
                if let Some(variable) = self.pending.as_mut() {
                    let dimension = dimension(parser, element, &variable.name)?;
                    variable.dimensions.push((element.line, dimension));
                }
            }
            ([ROOT, "ModelStructure"], unknown @ ("Output" | "InitialUnknown")) => {
                let vr = parser.value_reference(element, &format!("<{unknown}>"))?;
                let dependencies = element
                    .get("dependencies")
                    .map(|text| {
                        text.split_ascii_whitespace()
                            .map(|t| {
                                t.parse::<u32>().map_err(|_| {
                                    parser.error(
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
                let list = if unknown == "Output" {
                    &mut self.outputs
                } else {
                    &mut self.initial_unknowns
                };
                list.push((element.line, vr, dependencies));
            }
            _ => {}
        }
        Ok(())
    }

    fn end(&mut self, parser: &Parser<'_>, tag: EndTag<'_>) -> Result<(), MasterError> {
        let stack = tag.stack;
        if is_path(stack, &[ROOT, "ModelVariables"])
            && let Some(variable) = self.pending.take()
        {
            self.declared.push(variable);
        }
        if is_path(stack, &[ROOT, "TypeDefinitions"]) {
            self.types.close(parser)?;
        }
        Ok(())
    }
}

impl Parser<'_> {
    pub(super) fn parse3(&self) -> Result<ModelDescription, MasterError> {
        let mut reader = Reader3::default();
        let document = self.walk(&mut reader)?;
        let (variables, fmi3_declared, clocks) = self.flatten(reader.declared)?;
        // Every <Output> and <InitialUnknown> names a declared variable.
        let by_vr: HashMap<u32, &Fmi3Variable> = fmi3_declared
            .iter()
            .map(|v| (v.value_reference, v))
            .collect();
        let check = |list: Vec<Unknown>, what: &str| {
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
        let outputs = check(reader.outputs, "Output")?;
        let initial_unknowns = check(reader.initial_unknowns, "InitialUnknown")?;
        let fmi3 = Fmi3Description {
            declared: fmi3_declared,
            has_event_mode: reader.has_event_mode,
            clocks,
            outputs,
            initial_unknowns,
        };
        Ok(document.describe::<Reader3>(reader.types, variables, Some(fmi3)))
    }
}

fn start_variable(
    parser: &Parser<'_>,
    element: &Element,
    kind: VariableKind,
) -> Result<Pending, MasterError> {
    let attributes = parser.variable_attributes(element)?;
    Ok(Pending {
        line: attributes.line,
        element: element.name.clone(),
        name: attributes.name,
        value_reference: attributes.value_reference,
        kind,
        causality: attributes.causality,
        variability: attributes
            .variability
            .unwrap_or(default_variability(kind, attributes.causality)),
        description: attributes.description,
        start: element.text("start"),
        declared_type: element.text("declaredType"),
        unit: element.text("unit"),
        dimensions: Vec::new(),
    })
}

fn dimension(
    parser: &Parser<'_>,
    element: &Element,
    variable: &str,
) -> Result<Dimension, MasterError> {
    match (element.get("start"), element.get("valueReference")) {
        (Some(start), None) => start.trim().parse::<u64>().map(Dimension::Fixed).map_err(|_| {
            parser.error(
                element.line,
                format!("variable {variable:?}: <Dimension start={start:?}> is not a size (an unsigned integer)"),
            )
        }),
        (None, Some(_)) => Ok(Dimension::Parameter(
            parser.value_reference(element, &format!("variable {variable:?}: <Dimension>"))?,
        )),
        _ => Err(parser.error(
            element.line,
            format!(
                "variable {variable:?}: a <Dimension> needs exactly one of start and valueReference"
            ),
        )),
    }
}

impl Parser<'_> {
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
                self.unique(&mut names, &name, variable.line, "variable")?;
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
                    unit: variable.unit.clone(),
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
        assert_eq!(md.variable("time").unwrap().unit.as_deref(), Some("s"));
        assert_eq!(md.variable("u").unwrap().unit, None);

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
