//! Parsing of an FMI 2.0 `modelDescription.xml`: the parts a Co-Simulation master needs.
//! [`ModelDescription::parse`] reads the root's `fmiVersion` and hands FMI 3.0 documents to
//! the 3.0 reader (`model_description3.rs`), which fills the same [`ModelDescription`].
//!
//! Unknown elements (unit definitions, model structure, vendor annotations, ...) are skipped;
//! of `<TypeDefinitions>` the type names, kinds and enumeration items are kept. Every error
//! names the source and the 1-based line of the offending markup.

use quick_xml::XmlVersion;
use quick_xml::events::{BytesStart, Event};
use std::collections::{HashMap, HashSet};
use std::fmt::Write as _;

use super::MasterError;
use fsmc_fmi::{Causality, FmiVersion, Variability};

/// The type of a scalar variable (the child element of `<ScalarVariable>`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VariableKind {
    /// `<Real>`
    Real,
    /// `<Integer>`
    Integer,
    /// `<Boolean>`
    Boolean,
    /// `<String>`
    String,
    /// `<Enumeration>`
    Enumeration,
    /// `<Int64>` (FMI 3.0 only)
    Int64,
    /// A FMI 3.0 type the master lists but does not read or write (`<Float32>`, `<Int8>` ...
    /// `<UInt64>` other than `<Int32>`/`<Int64>`, `<Binary>`, `<Clock>`).
    Other,
}

impl VariableKind {
    fn from_element(name: &str) -> Option<VariableKind> {
        match name {
            "Real" => Some(VariableKind::Real),
            "Integer" => Some(VariableKind::Integer),
            "Boolean" => Some(VariableKind::Boolean),
            "String" => Some(VariableKind::String),
            "Enumeration" => Some(VariableKind::Enumeration),
            _ => None,
        }
    }
}

/// One `<ScalarVariable>` (FMI 2.0), or one scalar element of an FMI 3.0 variable: an FMI
/// 3.0 array `x` with `<Dimension start="2"/>` is listed as `x[1]` and `x[2]`, `A` of 2×2 as
/// `A[1,1]`, `A[1,2]`, `A[2,1]`, `A[2,2]` (row-major, 1-based, the names FMI 2.0 FMUs use
/// for the same elements).
#[derive(Debug, Clone, PartialEq)]
pub struct ScalarVariable {
    /// The unique variable name, e.g. `x[1]`.
    pub name: String,
    /// The number the master's [`InstanceHandle`](crate::Instance) calls take for this variable:
    /// for FMI 2.0 its value reference; for FMI 3.0, where the elements of an array share one
    /// value reference, the variable's position in [`ModelDescription::variables`] (the FMI
    /// value reference and the element are in [`ScalarVariable::fmi3`]).
    pub value_reference: u32,
    /// `causality` (default `local`).
    pub causality: Causality,
    /// `variability` (default: FMI 2.0 `continuous`; FMI 3.0 `fixed` for parameters,
    /// `continuous` for Float64, `discrete` for the other types).
    pub variability: Variability,
    /// The type element.
    pub kind: VariableKind,
    /// The `start` attribute of the type element, unparsed.
    pub start: Option<String>,
    /// The `declaredType` attribute of the type element: the name of a [`SimpleType`] in
    /// `<TypeDefinitions>` (required for an Enumeration).
    pub declared_type: Option<String>,
    /// The `description` attribute.
    pub description: Option<String>,
    /// The unit: the type element's `unit` attribute, else that of its declared type.
    pub unit: Option<String>,
    /// FMI 3.0 only: which declared variable and which of its elements this is.
    pub fmi3: Option<Fmi3Element>,
}

/// Where an FMI 3.0 scalar sits: the declared variable and the element's row-major index.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Fmi3Element {
    /// The FMI value reference of the declared variable (the array as a whole).
    pub value_reference: u32,
    /// The position of the declared variable in [`Fmi3Description::declared`].
    pub declared: usize,
    /// The element's 0-based row-major index (0 for a scalar).
    pub index: usize,
}

/// One `<Item>` of an enumeration type.
#[derive(Debug, Clone, PartialEq)]
pub struct EnumerationItem {
    /// `name`, e.g. `smc`.
    pub name: String,
    /// `value`: what fmi2SetInteger/fmi2GetInteger pass for this item.
    pub value: i32,
    /// `description`
    pub description: Option<String>,
}

/// One `<SimpleType>` of `<TypeDefinitions>`.
#[derive(Debug, Clone, PartialEq)]
pub struct SimpleType {
    /// `name`, unique among the type definitions, e.g. `Law`.
    pub name: String,
    /// `description`
    pub description: Option<String>,
    /// The type element (`<Real>`, `<Integer>`, ..., `<Enumeration>`).
    pub kind: VariableKind,
    /// The `unit` attribute of the type element.
    pub unit: Option<String>,
    /// The `<Item>`s of an Enumeration in document order (empty for the other kinds).
    pub items: Vec<EnumerationItem>,
}

impl SimpleType {
    /// The item with this exact name.
    pub fn item(&self, name: &str) -> Option<&EnumerationItem> {
        self.items.iter().find(|i| i.name == name)
    }

    /// The items as `fsmc = 1, smc = 2` (for messages), or `no items`.
    pub fn items_list(&self) -> String {
        if self.items.is_empty() {
            return "no items".into();
        }
        let mut list = String::new();
        for (k, item) in self.items.iter().enumerate() {
            let separator = if k == 0 { "" } else { ", " };
            let _ = write!(list, "{separator}{} = {}", item.name, item.value);
        }
        list
    }
}

/// `<DefaultExperiment>`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DefaultExperiment {
    /// `startTime`
    pub start_time: Option<f64>,
    /// `stopTime`
    pub stop_time: Option<f64>,
    /// `stepSize`
    pub step_size: Option<f64>,
    /// `tolerance`
    pub tolerance: Option<f64>,
}

/// What the master knows about an FMU from its `modelDescription.xml`.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelDescription {
    /// `fmiVersion` as written, e.g. `2.0`, `3.0.1`.
    pub fmi_version: String,
    /// The version of the standard it follows.
    pub version: FmiVersion,
    /// `modelName`
    pub model_name: String,
    /// `guid`, passed to fmi2Instantiate.
    pub guid: String,
    /// `modelIdentifier` of `<CoSimulation>`: the shared library's base name.
    pub model_identifier: String,
    /// `canHandleVariableCommunicationStepSize` of `<CoSimulation>`.
    pub can_handle_variable_step: bool,
    /// `canGetAndSetFMUstate` of `<CoSimulation>`: fmi2GetFMUstate, fmi2SetFMUstate and
    /// fmi2FreeFMUstate work.
    pub can_get_and_set_fmu_state: bool,
    /// `canSerializeFMUstate` of `<CoSimulation>`: fmi2SerializedFMUstateSize,
    /// fmi2SerializeFMUstate and fmi2DeSerializeFMUstate work.
    pub can_serialize_fmu_state: bool,
    /// `<TypeDefinitions>` in document order.
    pub type_definitions: Vec<SimpleType>,
    /// All scalar variables in document order.
    pub variables: Vec<ScalarVariable>,
    /// `<DefaultExperiment>`, if present.
    pub default_experiment: Option<DefaultExperiment>,
    /// What only an FMI 3.0 description has (None for FMI 2.0).
    pub fmi3: Option<Fmi3Description>,
}

/// One variable as an FMI 3.0 description declares it (an array is one of these).
#[derive(Debug, Clone, PartialEq)]
pub struct Fmi3Variable {
    /// `name`, e.g. `x`.
    pub name: String,
    /// `valueReference`
    pub value_reference: u32,
    /// The element type.
    pub kind: VariableKind,
    /// `causality`
    pub causality: Causality,
    /// The size of each `<Dimension>`, outermost first (empty for a scalar); a dimension given
    /// by a structural parameter has that parameter's start value.
    pub dimensions: Vec<u64>,
    /// The position of its first element in [`ModelDescription::variables`].
    pub first: usize,
    /// The number of elements (1 for a scalar).
    pub count: usize,
}

/// What an FMI 3.0 description says beyond the variables the master lists.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Fmi3Description {
    /// Every variable as declared, in document order.
    pub declared: Vec<Fmi3Variable>,
    /// `hasEventMode` of `<CoSimulation>`.
    pub has_event_mode: bool,
    /// The names of the `<Clock>` variables (they need Event Mode, which the master does not
    /// use).
    pub clocks: Vec<String>,
    /// `<ModelStructure>`: the value reference of each `<Output>` with its `dependencies`
    /// (None: the attribute is absent, i.e. it depends on every input).
    pub outputs: Vec<(u32, Option<Vec<u32>>)>,
    /// `<ModelStructure>`: each `<InitialUnknown>`, as `outputs`.
    pub initial_unknowns: Vec<(u32, Option<Vec<u32>>)>,
}

impl ModelDescription {
    /// Parses a model description, FMI 2.0 or 3.0 by its `fmiVersion`. `source` names where
    /// the XML came from (used in errors).
    pub fn parse(xml: &str, source: &str) -> Result<ModelDescription, MasterError> {
        let parser = Parser::new(xml, source);
        match parser
            .root_version()?
            .as_deref()
            .map(FmiVersion::from_attribute)
        {
            Some(Some(FmiVersion::V3)) => parser.parse3(),
            _ => parser.parse2(),
        }
    }

    /// Whether this is an FMI 3.0 description.
    pub fn is_fmi3(&self) -> bool {
        self.version == FmiVersion::V3
    }

    /// The variable with this exact name.
    pub fn variable(&self, name: &str) -> Option<&ScalarVariable> {
        self.variables.iter().find(|v| v.name == name)
    }

    /// The type definition of this name.
    pub fn simple_type(&self, name: &str) -> Option<&SimpleType> {
        self.type_definitions.iter().find(|t| t.name == name)
    }

    /// The type definition a variable declares (`declaredType`), if it has one and it exists.
    pub fn declared_type(&self, variable: &ScalarVariable) -> Option<&SimpleType> {
        self.simple_type(variable.declared_type.as_deref()?)
    }

    /// Variables with causality `output`, in document order.
    pub fn outputs(&self) -> impl Iterator<Item = &ScalarVariable> {
        self.variables
            .iter()
            .filter(|v| v.causality == Causality::Output)
    }

    /// Variables with causality `input`, in document order.
    pub fn inputs(&self) -> impl Iterator<Item = &ScalarVariable> {
        self.variables
            .iter()
            .filter(|v| v.causality == Causality::Input)
    }
}

/// The attributes of one element, decoded, with the element's line for error messages.
pub(super) struct Element {
    pub(super) name: String,
    pub(super) line: usize,
    attributes: Vec<(String, String)>,
}

impl Element {
    pub(super) fn get(&self, key: &str) -> Option<&str> {
        self.attributes
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }

    /// An optional text attribute, owned.
    pub(super) fn text(&self, key: &str) -> Option<String> {
        self.get(key).map(str::to_string)
    }
}

/// The root element's name.
pub(super) const ROOT: &str = "fmiModelDescription";

/// How deeply elements may nest. The schema needs 5 levels (`<Item>` inside
/// `<Enumeration>`, `<SimpleType>`, `<TypeDefinitions>`, the root); vendor annotations may
/// carry their own XML, so the limit is generous, but a document nested deeper is refused
/// instead of keeping a stack of its depth.
pub const MAX_NESTING: usize = 256;

/// The open elements are exactly `path`, outermost first.
pub(super) fn is_path(stack: &[String], path: &[&str]) -> bool {
    stack.len() == path.len() && stack.iter().zip(path).all(|(open, p)| open == p)
}

/// The attributes every variable has in both versions.
pub(super) struct VariableAttributes {
    pub(super) line: usize,
    pub(super) name: String,
    pub(super) value_reference: u32,
    pub(super) causality: Causality,
    /// None: not given (the versions' defaults differ).
    pub(super) variability: Option<Variability>,
    pub(super) description: Option<String>,
}

/// What one version's reader makes of the elements that [`Parser::walk`] hands it: the loop,
/// the well-formedness checks, the root and `<CoSimulation>`/`<DefaultExperiment>` are shared;
/// the variables and types are each version's own.
pub(super) trait Reader {
    /// The version this reader reads.
    const VERSION: FmiVersion;
    /// The root attribute passed to instantiation (`guid`, `instantiationToken`).
    const TOKEN: &'static str;
    /// The most open elements above a recognised one: deeper down every element is skipped
    /// without looking at its path.
    const DEEPEST_KNOWN_PATH: usize;
    /// How `<CoSimulation>` spells the FMU-state capabilities (`canGetAndSetFMUstate`,
    /// `canSerializeFMUstate`; FMI 3.0 writes `FMUState`).
    const FMU_STATE_ATTRIBUTES: [&'static str; 2];
    /// A start or empty tag below the root.
    fn start(&mut self, parser: &Parser<'_>, tag: Tag<'_>) -> Result<(), MasterError>;
    /// An end tag.
    fn end(&mut self, parser: &Parser<'_>, tag: EndTag<'_>) -> Result<(), MasterError>;
}

/// A start or empty tag as [`Parser::walk`] hands it to a [`Reader`].
#[derive(Clone, Copy)]
pub(super) struct Tag<'t> {
    /// The open elements around it, outermost first.
    pub(super) path: &'t [&'t str],
    pub(super) element: &'t Element,
    pub(super) is_empty: bool,
}

/// An end tag: its name and line, and the elements still open around it.
#[derive(Clone, Copy)]
pub(super) struct EndTag<'t> {
    pub(super) stack: &'t [String],
    pub(super) name: &'t str,
    pub(super) line: usize,
}

/// What both versions read the same way: the root, `<CoSimulation>`, `<DefaultExperiment>`.
pub(super) struct Document {
    root: Element,
    model_identifier: String,
    can_handle_variable_step: bool,
    can_get_and_set_fmu_state: bool,
    can_serialize_fmu_state: bool,
    default_experiment: Option<DefaultExperiment>,
}

impl Document {
    /// The description of this document with what the version's reader `R` found.
    pub(super) fn describe<R: Reader>(
        self,
        types: TypeDefinitions,
        variables: Vec<ScalarVariable>,
        fmi3: Option<Fmi3Description>,
    ) -> ModelDescription {
        let mut variables = variables;
        let units: HashMap<&str, &str> = types
            .list
            .iter()
            .filter_map(|t| Some((t.name.as_str(), t.unit.as_deref()?)))
            .collect();
        for variable in &mut variables {
            if variable.unit.is_none()
                && let Some(declared) = variable.declared_type.as_deref()
            {
                variable.unit = units.get(declared).map(|u| u.to_string());
            }
        }
        let attribute = |key: &str| self.root.get(key).unwrap_or_default().to_string();
        ModelDescription {
            fmi_version: attribute("fmiVersion"),
            version: R::VERSION,
            model_name: attribute("modelName"),
            guid: attribute(R::TOKEN),
            model_identifier: self.model_identifier,
            can_handle_variable_step: self.can_handle_variable_step,
            can_get_and_set_fmu_state: self.can_get_and_set_fmu_state,
            can_serialize_fmu_state: self.can_serialize_fmu_state,
            type_definitions: types.list,
            variables,
            default_experiment: self.default_experiment,
            fmi3,
        }
    }
}

/// A type definition whose end tag has not been seen yet.
struct PendingType {
    line: usize,
    name: String,
    description: Option<String>,
    /// FMI 2.0 names the kind by a child element, FMI 3.0 by the element itself.
    kind: Option<VariableKind>,
    /// Likewise the `unit`.
    unit: Option<String>,
    items: Vec<EnumerationItem>,
    /// The names in `items`.
    item_names: HashSet<String>,
}

/// `<TypeDefinitions>` as read so far: the finished types, their names, the open one.
#[derive(Default)]
pub(super) struct TypeDefinitions {
    list: Vec<SimpleType>,
    names: HashSet<String>,
    pending: Option<PendingType>,
}

impl TypeDefinitions {
    /// A type definition element with its `name` and `description`; an empty one is finished
    /// at once.
    pub(super) fn open(
        &mut self,
        parser: &Parser<'_>,
        element: &Element,
        kind: Option<VariableKind>,
        is_empty: bool,
    ) -> Result<(), MasterError> {
        let pending = PendingType {
            line: element.line,
            name: parser.required(element, "name")?.to_string(),
            description: element.text("description"),
            kind,
            unit: element.text("unit"),
            items: Vec::new(),
            item_names: HashSet::new(),
        };
        if is_empty {
            self.finish(parser, pending)
        } else {
            self.pending = Some(pending);
            Ok(())
        }
    }

    /// The kind of the open type, given by a child element (FMI 2.0).
    pub(super) fn set_kind(
        &mut self,
        parser: &Parser<'_>,
        element: &Element,
        kind: VariableKind,
    ) -> Result<(), MasterError> {
        let Some(pending) = self.pending.as_mut() else {
            return Ok(());
        };
        if pending.kind.is_some() {
            return Err(parser.error(
                element.line,
                format!(
                    "type {:?} has a second type element <{}>",
                    pending.name, element.name
                ),
            ));
        }
        pending.kind = Some(kind);
        pending.unit = element.text("unit");
        Ok(())
    }

    /// One `<Item name=".." value=".."/>` of the open enumeration type.
    pub(super) fn item(
        &mut self,
        parser: &Parser<'_>,
        element: &Element,
    ) -> Result<(), MasterError> {
        let Some(pending) = self.pending.as_mut() else {
            return Ok(());
        };
        let name = parser.required(element, "name")?.to_string();
        let text = parser.required(element, "value")?;
        let value = text.trim().parse::<i32>().map_err(|_| {
            parser.error(
                element.line,
                format!(
                    "item {name:?} of type {:?}: value={text:?} is not an integer in the 32-bit range",
                    pending.name
                ),
            )
        })?;
        if !pending.item_names.insert(name.clone()) {
            return Err(parser.error(
                element.line,
                format!(
                    "item name {name:?} is used twice in type {:?}",
                    pending.name
                ),
            ));
        }
        pending.items.push(EnumerationItem {
            name,
            value,
            description: element.text("description"),
        });
        Ok(())
    }

    /// The end tag of the open type (none is open after a type element the reader skips).
    pub(super) fn close(&mut self, parser: &Parser<'_>) -> Result<(), MasterError> {
        match self.pending.take() {
            Some(pending) => self.finish(parser, pending),
            None => Ok(()),
        }
    }

    fn finish(&mut self, parser: &Parser<'_>, pending: PendingType) -> Result<(), MasterError> {
        let Some(kind) = pending.kind else {
            return Err(parser.no_type_element(pending.line, "type", &pending.name));
        };
        parser.unique(&mut self.names, &pending.name, pending.line, "type")?;
        self.list.push(SimpleType {
            name: pending.name,
            description: pending.description,
            kind,
            unit: pending.unit,
            items: pending.items,
        });
        Ok(())
    }
}

pub(super) struct Parser<'a> {
    pub(super) xml: &'a str,
    source: &'a str,
    /// The byte offset of every `\n`, in order: the line of an offset is found by a binary
    /// search, so that naming lines keeps the parse linear in the document's size.
    newlines: Vec<usize>,
}

impl<'a> Parser<'a> {
    fn new(xml: &'a str, source: &'a str) -> Self {
        let xml = xml.strip_prefix('\u{feff}').unwrap_or(xml);
        let newlines = xml
            .bytes()
            .enumerate()
            .filter(|&(_, b)| b == b'\n')
            .map(|(at, _)| at)
            .collect();
        Parser {
            xml,
            source,
            newlines,
        }
    }

    /// The 1-based line of the byte at offset `byte`.
    pub(super) fn line_of(&self, byte: u64) -> usize {
        let end = usize::try_from(byte)
            .unwrap_or(usize::MAX)
            .min(self.xml.len());
        1 + self.newlines.partition_point(|&at| at < end)
    }

    pub(super) fn error(&self, line: usize, message: impl Into<String>) -> MasterError {
        MasterError::ModelDescription {
            source: self.source.to_string(),
            line,
            message: message.into(),
        }
    }

    /// Decodes a start or empty tag that ended at byte `end`.
    pub(super) fn element(&self, tag: &BytesStart<'_>, end: u64) -> Result<Element, MasterError> {
        let end = usize::try_from(end)
            .unwrap_or(usize::MAX)
            .min(self.xml.len());
        // `<` cannot occur inside attribute values of well-formed XML, so the last `<` before
        // the end of the tag is where the tag starts.
        let start = self.xml[..end].rfind('<').unwrap_or(0);
        let line = self.line_of(start as u64);
        let name = tag.name().as_ref().to_string();
        let mut attributes = Vec::new();
        // quick-xml's own duplicate check compares each attribute with all before it; a set
        // keeps an element with very many attributes linear.
        let mut keys = HashSet::new();
        for attribute in tag.attributes().with_checks(false) {
            let attribute = attribute
                .map_err(|e| self.error(line, format!("malformed attribute in <{name}>: {e}")))?;
            let key = attribute.key.as_ref().to_string();
            if !keys.insert(key.clone()) {
                return Err(self.error(
                    line,
                    format!("malformed attribute in <{name}>: attribute {key} is given twice"),
                ));
            }
            let value = attribute
                .normalized_value(XmlVersion::Implicit1_0)
                .map_err(|e| {
                    self.error(
                        line,
                        format!("bad value of attribute {key} in <{name}>: {e}"),
                    )
                })?
                .into_owned();
            attributes.push((key, value));
        }
        Ok(Element {
            name,
            line,
            attributes,
        })
    }

    pub(super) fn required<'e>(
        &self,
        element: &'e Element,
        key: &str,
    ) -> Result<&'e str, MasterError> {
        element.get(key).ok_or_else(|| {
            self.error(
                element.line,
                format!("<{}> lacks the required attribute {key}", element.name),
            )
        })
    }

    pub(super) fn real(&self, element: &Element, key: &str) -> Result<Option<f64>, MasterError> {
        element
            .get(key)
            .map(|text| {
                text.trim().parse::<f64>().map_err(|_| {
                    self.error(
                        element.line,
                        format!(
                            "attribute {key}={text:?} of <{}> is not a real number",
                            element.name
                        ),
                    )
                })
            })
            .transpose()
    }

    /// An attribute that is one of the standard's words (`causality="output"`), if present.
    pub(super) fn word<T: std::str::FromStr<Err = fsmc_fmi::UnknownName>>(
        &self,
        element: &Element,
        key: &str,
        variable: &str,
    ) -> Result<Option<T>, MasterError> {
        element
            .get(key)
            .map(|text| {
                text.parse::<T>()
                    .map_err(|e| self.error(element.line, format!("variable {variable:?}: {e}")))
            })
            .transpose()
    }

    pub(super) fn boolean(
        &self,
        element: &Element,
        key: &str,
    ) -> Result<Option<bool>, MasterError> {
        element
            .get(key)
            .map(|text| match text.trim() {
                "true" | "1" => Ok(true),
                "false" | "0" => Ok(false),
                _ => Err(self.error(
                    element.line,
                    format!(
                        "attribute {key}={text:?} of <{}> is not a boolean",
                        element.name
                    ),
                )),
            })
            .transpose()
    }

    /// The next event and the byte offset after it.
    fn next_event<'x>(
        &self,
        reader: &mut quick_xml::Reader<&'x [u8]>,
    ) -> Result<(Event<'x>, u64), MasterError> {
        let event = reader.read_event().map_err(|e| {
            self.error(
                self.line_of(reader.error_position()),
                format!("not well-formed XML: {e}"),
            )
        })?;
        Ok((event, reader.buffer_position()))
    }

    /// The `fmiVersion` of the first element, if it is the root and has one (the 2.0 reader
    /// reports every other case).
    fn root_version(&self) -> Result<Option<String>, MasterError> {
        let mut reader = quick_xml::Reader::from_str(self.xml);
        loop {
            match self.next_event(&mut reader)? {
                (Event::Start(tag) | Event::Empty(tag), end) => {
                    let element = self.element(&tag, end)?;
                    if element.name != ROOT {
                        return Ok(None);
                    }
                    return Ok(element.text("fmiVersion"));
                }
                (Event::Eof, _) => return Ok(None),
                _ => {}
            }
        }
    }

    /// An attribute `valueReference`, required; `what` names the element in the error.
    pub(super) fn value_reference(
        &self,
        element: &Element,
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

    /// The attributes every variable has in both versions.
    pub(super) fn variable_attributes(
        &self,
        element: &Element,
    ) -> Result<VariableAttributes, MasterError> {
        let name = self.required(element, "name")?.to_string();
        let value_reference = self.value_reference(element, &format!("variable {name:?}"))?;
        let causality = self
            .word(element, "causality", &name)?
            .unwrap_or(Causality::DEFAULT);
        let variability = self.word(element, "variability", &name)?;
        Ok(VariableAttributes {
            line: element.line,
            name,
            value_reference,
            causality,
            variability,
            description: element.text("description"),
        })
    }

    /// Adds `name` to `names`, or says that the `what` (`variable`, `type`) at `line` repeats
    /// one.
    pub(super) fn unique(
        &self,
        names: &mut HashSet<String>,
        name: &str,
        line: usize,
        what: &str,
    ) -> Result<(), MasterError> {
        if names.insert(name.to_string()) {
            Ok(())
        } else {
            Err(self.error(line, format!("{what} name {name:?} is used twice")))
        }
    }

    /// The error for a variable or type (`what`) without a type element.
    pub(super) fn no_type_element(&self, line: usize, what: &str, name: &str) -> MasterError {
        self.error(
            line,
            format!(
                "{what} {name:?} has no type element (<Real>, <Integer>, <Boolean>, <String> or <Enumeration>)"
            ),
        )
    }

    /// Reads the whole document: well-formedness, one root `<fmiModelDescription>`, the
    /// nesting limit, `<CoSimulation>` and `<DefaultExperiment>` here; every element at most
    /// `R::DEEPEST_KNOWN_PATH` deep goes to `reader` with its path, every end tag too.
    pub(super) fn walk<R: Reader>(&self, reader: &mut R) -> Result<Document, MasterError> {
        let mut xml = quick_xml::Reader::from_str(self.xml);
        xml.config_mut().check_end_names = true;

        // Names of the open elements, outermost first.
        let mut stack: Vec<String> = Vec::new();
        let mut root: Option<Element> = None;
        let mut co_simulation: Option<(String, [bool; 3])> = None;
        let mut default_experiment = None;
        let mut seen_root_end = false;
        loop {
            let (event, end) = self.next_event(&mut xml)?;
            let (tag, is_empty) = match event {
                Event::Start(tag) => (tag, false),
                Event::Empty(tag) => (tag, true),
                Event::End(tag) => {
                    let name = tag.name().as_ref().to_string();
                    let line = self.line_of(end);
                    if stack.pop().as_deref() != Some(name.as_str()) {
                        return Err(self.error(line, format!("unexpected </{name}>")));
                    }
                    let tag = EndTag {
                        stack: &stack,
                        name: &name,
                        line,
                    };
                    reader.end(self, tag)?;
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
            let is_root = stack.is_empty();
            if seen_root_end {
                return Err(self.error(
                    element.line,
                    format!("second root element <{}>", element.name),
                ));
            }
            if !is_empty && stack.len() == MAX_NESTING {
                return Err(self.error(
                    element.line,
                    format!(
                        "<{}> is nested {} elements deep, more than the {MAX_NESTING} this reader accepts",
                        element.name,
                        stack.len() + 1
                    ),
                ));
            }
            // The element is recognised by its full path from the root, not by its parent
            // alone: a <ModelVariables> or <TypeDefinitions> nested anywhere else (inside a
            // <ScalarVariable>, an <Enumeration>, ...) is an unknown element and skipped.
            // (Deeper down nothing is recognised, so the path is not even looked at there.)
            if stack.len() <= R::DEEPEST_KNOWN_PATH {
                let path: Vec<&str> = stack.iter().map(String::as_str).collect();
                match (path.as_slice(), element.name.as_str()) {
                    ([], ROOT) => {
                        let version = self.required(&element, "fmiVersion")?;
                        if FmiVersion::from_attribute(version) != Some(R::VERSION) {
                            return Err(self.error(
                                element.line,
                                format!(
                                    "fmiVersion {version:?} is not supported (FMI 2.0 and 3.0 only)"
                                ),
                            ));
                        }
                        self.required(&element, "modelName")?;
                        self.required(&element, R::TOKEN)?;
                    }
                    ([], other) => {
                        return Err(self.error(
                            element.line,
                            format!("the root element is <{other}>, expected <{ROOT}>"),
                        ));
                    }
                    ([ROOT], "CoSimulation") => {
                        let flag = |key: &str| -> Result<bool, MasterError> {
                            Ok(self.boolean(&element, key)?.unwrap_or(false))
                        };
                        let [get_and_set, serialize] = R::FMU_STATE_ATTRIBUTES;
                        co_simulation = Some((
                            self.required(&element, "modelIdentifier")?.to_string(),
                            [
                                flag("canHandleVariableCommunicationStepSize")?,
                                flag(get_and_set)?,
                                flag(serialize)?,
                            ],
                        ));
                    }
                    ([ROOT], "DefaultExperiment") => {
                        default_experiment = Some(DefaultExperiment {
                            start_time: self.real(&element, "startTime")?,
                            stop_time: self.real(&element, "stopTime")?,
                            step_size: self.real(&element, "stepSize")?,
                            tolerance: self.real(&element, "tolerance")?,
                        });
                    }
                    _ => {}
                }
                if !is_root {
                    let tag = Tag {
                        path: &path,
                        element: &element,
                        is_empty,
                    };
                    reader.start(self, tag)?;
                }
            }
            if !is_empty {
                stack.push(element.name.clone());
            }
            if is_root {
                seen_root_end = is_empty;
                root = Some(element);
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
        let Some((model_identifier, [variable_step, get_and_set, serialize])) = co_simulation
        else {
            return Err(self.error(
                root.line,
                "no <CoSimulation> element: this FMU does not support Co-Simulation",
            ));
        };
        Ok(Document {
            root,
            model_identifier,
            can_handle_variable_step: variable_step,
            can_get_and_set_fmu_state: get_and_set,
            can_serialize_fmu_state: serialize,
            default_experiment,
        })
    }
}

/// A `<ScalarVariable>` whose type element has not been seen yet.
struct PendingVariable {
    attributes: VariableAttributes,
    /// The type element.
    kind: Option<TypeElement>,
}

/// The type element of a `<ScalarVariable>`: its kind, `start`, `declaredType` and `unit`.
struct TypeElement {
    kind: VariableKind,
    start: Option<String>,
    declared_type: Option<String>,
    unit: Option<String>,
}

/// What only the FMI 2.0 reader knows: `<ScalarVariable>` with a type element inside, and
/// `<SimpleType>` likewise.
#[derive(Default)]
struct Reader2 {
    variables: Vec<ScalarVariable>,
    names: HashSet<String>,
    pending: Option<PendingVariable>,
    types: TypeDefinitions,
}

impl Reader for Reader2 {
    const VERSION: FmiVersion = FmiVersion::V2;
    const TOKEN: &'static str = "guid";
    /// `fmiModelDescription/TypeDefinitions/SimpleType/Enumeration`.
    const DEEPEST_KNOWN_PATH: usize = 4;
    const FMU_STATE_ATTRIBUTES: [&'static str; 2] =
        ["canGetAndSetFMUstate", "canSerializeFMUstate"];

    fn start(&mut self, parser: &Parser<'_>, tag: Tag<'_>) -> Result<(), MasterError> {
        let (element, is_empty) = (tag.element, tag.is_empty);
        match (tag.path, element.name.as_str()) {
            ([ROOT, "ModelVariables"], "ScalarVariable") => {
                let variable = PendingVariable {
                    attributes: parser.variable_attributes(element)?,
                    kind: None,
                };
                if is_empty {
                    self.finish_variable(parser, variable)?;
                } else {
                    self.pending = Some(variable);
                }
            }
            ([ROOT, "ModelVariables", "ScalarVariable"], type_name) => {
                if let (Some(kind), Some(variable)) =
                    (VariableKind::from_element(type_name), self.pending.as_mut())
                {
                    if variable.kind.is_some() {
                        return Err(parser.error(
                            element.line,
                            format!(
                                "variable {:?} has a second type element <{type_name}>",
                                variable.attributes.name
                            ),
                        ));
                    }
                    variable.kind = Some(TypeElement {
                        kind,
                        start: element.text("start"),
                        declared_type: element.text("declaredType"),
                        unit: element.text("unit"),
                    });
                }
            }
            ([ROOT, "TypeDefinitions"], "SimpleType") => {
                self.types.open(parser, element, None, is_empty)?;
            }
            ([ROOT, "TypeDefinitions", "SimpleType"], type_name) => {
                if let Some(kind) = VariableKind::from_element(type_name) {
                    self.types.set_kind(parser, element, kind)?;
                }
            }
            ([ROOT, "TypeDefinitions", "SimpleType", "Enumeration"], "Item") => {
                self.types.item(parser, element)?;
            }
            _ => {}
        }
        Ok(())
    }

    fn end(&mut self, parser: &Parser<'_>, tag: EndTag<'_>) -> Result<(), MasterError> {
        let EndTag { stack, name, line } = tag;
        // Only at these exact paths was a pending variable or type opened (an element of the
        // same name deeper down, e.g. inside an annotation, is skipped like any unknown one).
        if name == "ScalarVariable" && is_path(stack, &[ROOT, "ModelVariables"]) {
            let Some(variable) = self.pending.take() else {
                return Err(parser.error(line, "</ScalarVariable> without its start tag"));
            };
            self.finish_variable(parser, variable)?;
        }
        if name == "SimpleType" && is_path(stack, &[ROOT, "TypeDefinitions"]) {
            self.types.close(parser)?;
        }
        Ok(())
    }
}

impl Reader2 {
    fn finish_variable(
        &mut self,
        parser: &Parser<'_>,
        variable: PendingVariable,
    ) -> Result<(), MasterError> {
        let PendingVariable { attributes, kind } = variable;
        let Some(TypeElement {
            kind,
            start,
            declared_type,
            unit,
        }) = kind
        else {
            return Err(parser.no_type_element(attributes.line, "variable", &attributes.name));
        };
        parser.unique(
            &mut self.names,
            &attributes.name,
            attributes.line,
            "variable",
        )?;
        self.variables.push(ScalarVariable {
            name: attributes.name,
            value_reference: attributes.value_reference,
            causality: attributes.causality,
            variability: attributes.variability.unwrap_or(Variability::Continuous),
            kind,
            start,
            declared_type,
            description: attributes.description,
            unit,
            fmi3: None,
        });
        Ok(())
    }
}

impl Parser<'_> {
    /// Reads an FMI 2.0 description.
    fn parse2(&self) -> Result<ModelDescription, MasterError> {
        let mut reader = Reader2::default();
        let document = self.walk(&mut reader)?;
        Ok(document.describe::<Reader2>(reader.types, reader.variables, None))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Plant" guid="{abc}"
  generationTool="test">
  <CoSimulation modelIdentifier="plant" canHandleVariableCommunicationStepSize="true"/>
  <UnitDefinitions><Unit name="m"/></UnitDefinitions>
  <DefaultExperiment startTime="0" stopTime="10" stepSize="1e-3"/>
  <ModelVariables>
    <ScalarVariable name="u" valueReference="0" causality="input" description="force &amp; more">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="x[1]" valueReference="1" causality="output"><Real/></ScalarVariable>
    <ScalarVariable name="n" valueReference="0" causality="parameter" variability="fixed">
      <Integer start="3"/>
      <Annotations><Tool name="t"><Real/></Tool></Annotations>
    </ScalarVariable>
    <ScalarVariable name="on" valueReference="1"><Boolean/></ScalarVariable>
  </ModelVariables>
  <ModelStructure><Outputs><Unknown index="2"/></Outputs></ModelStructure>
</fmiModelDescription>
"#;

    fn error_of(xml: &str) -> (usize, String) {
        match ModelDescription::parse(xml, "test.xml") {
            Err(MasterError::ModelDescription {
                source,
                line,
                message,
            }) => {
                assert_eq!(source, "test.xml");
                (line, message)
            }
            other => panic!("expected a model description error, got {other:?}"),
        }
    }

    #[test]
    fn parses_a_complete_description() {
        let md = ModelDescription::parse(GOOD, "test.xml").unwrap();
        assert_eq!(md.fmi_version, "2.0");
        assert_eq!(md.model_name, "Plant");
        assert_eq!(md.guid, "{abc}");
        assert_eq!(md.model_identifier, "plant");
        assert!(md.can_handle_variable_step);
        // Not declared: FMU states are not available.
        assert!(!md.can_get_and_set_fmu_state && !md.can_serialize_fmu_state);
        let with_states = GOOD.replace(
            "canHandleVariableCommunicationStepSize=\"true\"",
            "canHandleVariableCommunicationStepSize=\"true\" canGetAndSetFMUstate=\"true\" canSerializeFMUstate=\"true\"",
        );
        let md_states = ModelDescription::parse(&with_states, "test.xml").unwrap();
        assert!(md_states.can_get_and_set_fmu_state && md_states.can_serialize_fmu_state);
        assert_eq!(
            md.default_experiment,
            Some(DefaultExperiment {
                start_time: Some(0.0),
                stop_time: Some(10.0),
                step_size: Some(1e-3),
                tolerance: None
            })
        );
        assert_eq!(md.variables.len(), 4);
        let u = md.variable("u").unwrap();
        assert_eq!(u.kind, VariableKind::Real);
        assert_eq!(u.start.as_deref(), Some("0"));
        assert_eq!(u.description.as_deref(), Some("force & more"));
        assert_eq!(u.variability, Variability::Continuous);
        let n = md.variable("n").unwrap();
        assert_eq!(n.kind, VariableKind::Integer);
        assert_eq!(n.start.as_deref(), Some("3"));
        let on = md.variable("on").unwrap();
        assert_eq!(on.causality, Causality::Local);
        assert_eq!(on.kind, VariableKind::Boolean);
        let outputs: Vec<_> = md.outputs().map(|v| v.name.as_str()).collect();
        assert_eq!(outputs, ["x[1]"]);
        let inputs: Vec<_> = md.inputs().map(|v| v.name.as_str()).collect();
        assert_eq!(inputs, ["u"]);
        assert!(md.variable("nope").is_none());
    }

    #[test]
    fn malformed_xml_names_the_line() {
        let xml = "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"m\" guid=\"g\">\n\
                   <CoSimulation modelIdentifier=\"m\"/>\n\
                   <ModelVariables>\n\
                   </ModelVariablez>\n\
                   </fmiModelDescription>\n";
        let (line, message) = error_of(xml);
        assert_eq!(line, 4, "{message}");
        let (line, _) = error_of(
            "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"m\" guid=\"g\">\n\
             <CoSimulation modelIdentifier=\"m\" modelIdentifier=\"n\"/>\n</fmiModelDescription>",
        );
        assert_eq!(line, 2);
        let (line, message) = error_of(
            "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"m\" guid=\"g\">\n<CoSimulation modelIdentifier=\"m\"/>\n",
        );
        assert!(message.contains("not closed"), "{message}");
        assert_eq!(line, 3);
        let (_, message) = error_of("");
        assert!(message.contains("no <fmiModelDescription>"), "{message}");
    }

    #[test]
    fn missing_required_attributes_name_the_line() {
        let (line, message) = error_of(&GOOD.replace(" guid=\"{abc}\"", ""));
        assert_eq!(line, 2);
        assert!(message.contains("guid"), "{message}");

        let (line, message) = error_of(&GOOD.replace("modelIdentifier=\"plant\" ", ""));
        assert_eq!(line, 4);
        assert!(message.contains("modelIdentifier"), "{message}");

        let (line, message) = error_of(&GOOD.replace("name=\"x[1]\" ", ""));
        assert_eq!(line, 11);
        assert!(message.contains("name"), "{message}");

        let (line, message) = error_of(&GOOD.replace(
            "valueReference=\"1\" causality=\"output\"",
            "causality=\"output\"",
        ));
        assert_eq!(line, 11);
        assert!(message.contains("valueReference"), "{message}");

        let (line, message) = error_of(&GOOD.replace(
            "valueReference=\"1\" causality",
            "valueReference=\"1.5\" causality",
        ));
        assert_eq!(line, 11);
        assert!(
            message.contains("1.5") && message.contains("x[1]"),
            "{message}"
        );

        let (line, message) = error_of(&GOOD.replace(
            "valueReference=\"1\" causality",
            "valueReference=\"-1\" causality",
        ));
        assert_eq!(line, 11, "{message}");
    }

    #[test]
    fn semantic_errors() {
        let (line, message) =
            error_of(&GOOD.replace("<Real/></ScalarVariable>", "</ScalarVariable>"));
        assert_eq!(line, 11);
        assert!(message.contains("no type element"), "{message}");

        let (line, message) = error_of(&GOOD.replace("name=\"on\"", "name=\"u\""));
        assert_eq!(line, 16);
        assert!(message.contains("twice"), "{message}");

        let (line, message) = error_of(&GOOD.replace(
            "  <CoSimulation modelIdentifier=\"plant\" canHandleVariableCommunicationStepSize=\"true\"/>\n",
            "",
        ));
        assert_eq!(line, 2);
        assert!(message.contains("CoSimulation"), "{message}");

        let (line, message) = error_of(&GOOD.replace("fmiVersion=\"2.0\"", "fmiVersion=\"4.0\""));
        assert_eq!(line, 2);
        assert!(message.contains("4.0"), "{message}");

        let (line, message) = error_of(&GOOD.replace(
            "causality=\"output\"><Real/>",
            "causality=\"Output\"><Real/>",
        ));
        assert_eq!(line, 11);
        assert!(
            message.contains("\"x[1]\"") && message.contains("unknown causality \"Output\""),
            "{message}"
        );

        let (line, message) = error_of(&GOOD.replace("stepSize=\"1e-3\"", "stepSize=\"small\""));
        assert_eq!(line, 6);
        assert!(message.contains("stepSize"), "{message}");

        let (line, message) = error_of(&GOOD.replace(
            "canHandleVariableCommunicationStepSize=\"true\"",
            "canHandleVariableCommunicationStepSize=\"yes\"",
        ));
        assert_eq!(line, 4);
        assert!(message.contains("boolean"), "{message}");
    }

    const TYPES: &str = r#"<fmiModelDescription fmiVersion="2.0" modelName="C" guid="g">
  <CoSimulation modelIdentifier="C"/>
  <TypeDefinitions>
    <SimpleType name="Law" description="the control law">
      <Enumeration>
        <Item name="fsmc" value="1" description="filtered"/>
        <Item name="smc" value=" 2 "/>
      </Enumeration>
    </SimpleType>
    <SimpleType name="Angle"><Real unit="rad"/></SimpleType>
  </TypeDefinitions>
  <ModelVariables>
    <ScalarVariable name="law" valueReference="0" causality="parameter" variability="fixed">
      <Enumeration declaredType="Law" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="psi" valueReference="1" causality="output">
      <Real declaredType="Angle"/>
    </ScalarVariable>
    <ScalarVariable name="n" valueReference="2" causality="parameter"><Integer/></ScalarVariable>
  </ModelVariables>
</fmiModelDescription>
"#;

    #[test]
    fn keeps_type_definitions_and_enumeration_items() {
        let md = ModelDescription::parse(TYPES, "types.xml").unwrap();
        assert_eq!(md.type_definitions.len(), 2);
        let law = md.simple_type("Law").unwrap();
        assert_eq!(law.kind, VariableKind::Enumeration);
        assert_eq!(law.description.as_deref(), Some("the control law"));
        assert_eq!(
            law.items,
            [
                EnumerationItem {
                    name: "fsmc".into(),
                    value: 1,
                    description: Some("filtered".into())
                },
                EnumerationItem {
                    name: "smc".into(),
                    value: 2,
                    description: None
                }
            ]
        );
        assert_eq!(law.item("smc").map(|i| i.value), Some(2));
        assert!(law.item("SMC").is_none());
        assert_eq!(law.items_list(), "fsmc = 1, smc = 2");
        let angle = md.simple_type("Angle").unwrap();
        assert_eq!((angle.kind, angle.items.len()), (VariableKind::Real, 0));
        assert_eq!(angle.items_list(), "no items");

        let variable = md.variable("law").unwrap();
        assert_eq!(variable.declared_type.as_deref(), Some("Law"));
        assert_eq!(md.declared_type(variable), Some(law));
        assert_eq!(md.declared_type(md.variable("psi").unwrap()), Some(angle));
        // The unit comes from the declared type unless the variable gives its own.
        assert_eq!(angle.unit.as_deref(), Some("rad"));
        assert_eq!(md.variable("psi").unwrap().unit.as_deref(), Some("rad"));
        let own = ModelDescription::parse(
            &TYPES.replace(
                "<Real declaredType=\"Angle\"/>",
                "<Real declaredType=\"Angle\" unit=\"deg\"/>",
            ),
            "types.xml",
        )
        .unwrap();
        assert_eq!(own.variable("psi").unwrap().unit.as_deref(), Some("deg"));
        assert_eq!(md.variable("law").unwrap().unit, None);
        let n = md.variable("n").unwrap();
        assert_eq!(
            (n.declared_type.as_deref(), md.declared_type(n)),
            (None, None)
        );
        // The model without type definitions (GOOD) has none.
        assert!(
            ModelDescription::parse(GOOD, "test.xml")
                .unwrap()
                .type_definitions
                .is_empty()
        );
    }

    #[test]
    fn type_definition_errors_name_the_line() {
        let (line, message) = error_of(&TYPES.replace("value=\" 2 \"", "value=\"two\""));
        assert_eq!(line, 7);
        assert!(
            message.contains("\"smc\"") && message.contains("Law") && message.contains("two"),
            "{message}"
        );
        let (line, message) = error_of(&TYPES.replace("<Item name=\"smc\" ", "<Item "));
        assert_eq!(line, 7);
        assert!(message.contains("name"), "{message}");
        let (line, message) = error_of(&TYPES.replace("name=\"smc\"", "name=\"fsmc\""));
        assert_eq!(line, 7);
        assert!(message.contains("twice"), "{message}");
        let (line, message) = error_of(&TYPES.replace("name=\"Angle\"", "name=\"Law\""));
        assert_eq!(line, 10);
        assert!(message.contains("\"Law\" is used twice"), "{message}");
        let (line, message) = error_of(&TYPES.replace("<Real unit=\"rad\"/>", ""));
        assert_eq!(line, 10);
        assert!(message.contains("no type element"), "{message}");
        let (line, message) = error_of(&TYPES.replace("<Real unit=\"rad\"/>", "<Real/><Integer/>"));
        assert_eq!(line, 10);
        assert!(message.contains("second type element"), "{message}");
        let (line, message) = error_of(&TYPES.replace(" name=\"Angle\"", ""));
        assert_eq!(line, 10);
        assert!(message.contains("name"), "{message}");
    }

    /// Found by `cargo fuzz run model_description`: a <TypeDefinitions> or <ModelVariables>
    /// nested inside the element it opens (not schema-valid) replaced the pending type or
    /// variable, and the outer end tag then hit an `expect` and panicked.
    #[test]
    fn nested_type_definitions_and_model_variables_do_not_panic() {
        let nested_types = r#"<fmiModelDescription fmiVersion="2.0" modelName="m" guid="g">
<CoSimulation modelIdentifier="m"/>
<TypeDefinitions><SimpleType name="Law"><Enumeration><Item name="a" value="1"/>
<TypeDefinitions><SimpleType name="Inner"><Enumeration><Item name="b" value="2"/></Enumeration></SimpleType></TypeDefinitions>
</Enumeration></SimpleType></TypeDefinitions>
</fmiModelDescription>"#;
        // The inner copy is at no position the schema defines: skipped like an unknown element.
        let md = ModelDescription::parse(nested_types, "nested.xml").unwrap();
        assert_eq!(md.type_definitions.len(), 1);
        assert_eq!(md.simple_type("Law").unwrap().items_list(), "a = 1");
        assert!(md.simple_type("Inner").is_none());

        let nested_variables = r#"<fmiModelDescription fmiVersion="2.0" modelName="m" guid="g">
<CoSimulation modelIdentifier="m"/>
<ModelVariables>
<ScalarVariable name="a" valueReference="0"><Real/>
<ModelVariables><ScalarVariable name="b" valueReference="1"><Real/></ScalarVariable></ModelVariables>
</ScalarVariable>
</ModelVariables>
</fmiModelDescription>"#;
        let md = ModelDescription::parse(nested_variables, "nested.xml").unwrap();
        let names: Vec<_> = md.variables.iter().map(|v| v.name.as_str()).collect();
        assert_eq!(names, ["a"]);
        // Without its own type element the outer variable is an error, not a panic.
        let (line, message) = error_of(&nested_variables.replace("<Real/>\n", "\n"));
        assert_eq!(line, 4);
        assert!(
            message.contains("\"a\"") && message.contains("no type element"),
            "{message}"
        );
    }

    /// A description of `variables` scalar variables, each with a description and an
    /// annotation, and `empty` unknown empty elements: about 120 bytes per variable.
    fn large_description(variables: usize, empty: usize) -> String {
        let mut xml = String::from(
            "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"big\" guid=\"g\">\n\
             <CoSimulation modelIdentifier=\"big\"/>\n<VendorAnnotations>\n",
        );
        for _ in 0..empty {
            xml.push_str("<e/>\n");
        }
        xml.push_str("</VendorAnnotations>\n<ModelVariables>\n");
        for k in 0..variables {
            let _ = writeln!(
                xml,
                "<ScalarVariable name=\"A[{k}]\" valueReference=\"{k}\" causality=\"parameter\" description=\"entry {k}\"><Real start=\"1e-3\"/></ScalarVariable>"
            );
        }
        xml.push_str("</ModelVariables>\n</fmiModelDescription>\n");
        xml
    }

    /// Parses and returns the seconds it took (one run: the bounds below are so generous
    /// that a loaded machine passes, while a parser quadratic in the size takes minutes).
    /// The fastest of three parses of `xml`, in seconds.
    fn seconds_to_parse(xml: &str) -> (ModelDescription, f64) {
        let mut best = f64::INFINITY;
        let mut parsed = None;
        for _ in 0..3 {
            let started = std::time::Instant::now();
            let md = ModelDescription::parse(xml, "big.xml").unwrap();
            best = best.min(started.elapsed().as_secs_f64());
            parsed = Some(md);
        }
        (parsed.unwrap(), best)
    }

    /// Parsing is linear: sixteen times the input takes far less than 256 times as long (the
    /// quadratic parser this replaced took 63 s for 160k elements). A ratio, not a time, so
    /// that a loaded machine does not fail it; the bound 4x over linear (64, a quarter of
    /// quadratic) leaves room for this VM's cores switching between a fast and a slow mode
    /// (2x) and for other jobs beside the test.
    fn assert_linear(what: &str, small: &str, large: &str) {
        let (_, t_small) = seconds_to_parse(small);
        let (_, t_large) = seconds_to_parse(large);
        let growth = large.len() as f64 / small.len() as f64;
        let ratio = t_large / t_small.max(1e-4);
        assert!(
            ratio < 4.0 * growth,
            "{what}: {} bytes took {t_large:.3} s, {} bytes {t_small:.3} s: {ratio:.1}x for {growth:.1}x the input",
            large.len(),
            small.len()
        );
    }

    #[test]
    fn ten_megabytes_parse_in_linear_time() {
        // 80k variables (about 10 MB): the line index and the name sets keep this linear.
        let xml = large_description(80_000, 0);
        assert!(xml.len() > 9_000_000, "{} bytes", xml.len());
        let (md, _) = seconds_to_parse(&xml);
        assert_eq!(md.variables.len(), 80_000);
        assert_eq!(md.variables[79_999].name, "A[79999]");
        assert_linear("variables", &large_description(5_000, 0), &xml);
        // 2.5 million empty unknown elements (10 MB).
        let xml = large_description(0, 2_500_000);
        assert!(xml.len() > 9_000_000);
        assert_linear("unknowns", &large_description(0, 156_250), &xml);
        // One element with many attributes: duplicates are found by a set.
        let attributes = |count: usize| {
            let mut xml = String::from(
                "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"m\" guid=\"g\">\n\
                 <CoSimulation modelIdentifier=\"m\"/>\n<Vendor",
            );
            for k in 0..count {
                let _ = write!(xml, " a{k}=\"\"");
            }
            xml.push_str("/>\n</fmiModelDescription>\n");
            xml
        };
        let xml = attributes(250_000);
        assert_linear("attributes", &attributes(15_625), &xml);
        // ... and a duplicate among them is still refused, with the line.
        let duplicated = xml.replace(" a249999=", " a0=");
        let (line, message) = error_of(&duplicated);
        assert_eq!(line, 3);
        assert!(message.contains("a0 is given twice"), "{message}");
    }

    #[test]
    fn deep_nesting_is_refused_at_the_stated_limit() {
        let nested = |depth: usize| {
            let mut xml = String::from(
                "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"m\" guid=\"g\">\n\
                 <CoSimulation modelIdentifier=\"m\"/>\n",
            );
            // The root is one level: `depth - 1` elements inside it.
            xml.push_str(&"<a>".repeat(depth - 1));
            xml.push_str(&"</a>".repeat(depth - 1));
            xml.push_str("\n</fmiModelDescription>\n");
            xml
        };
        ModelDescription::parse(&nested(MAX_NESTING), "deep.xml").unwrap();
        let (line, message) = error_of(&nested(MAX_NESTING + 1));
        assert_eq!(line, 3);
        assert_eq!(
            message,
            format!(
                "<a> is nested 257 elements deep, more than the {MAX_NESTING} this reader accepts"
            )
        );
        // 40 000 levels: refused at once (the stack never grows past the limit).
        let started = std::time::Instant::now();
        let (_, message) = error_of(&nested(40_000));
        assert!(message.contains("nested 257 elements deep"), "{message}");
        assert!(started.elapsed().as_secs_f64() < 5.0);
    }

    #[test]
    fn error_display_names_source_and_line() {
        let err = ModelDescription::parse("<x/>", "/tmp/a.fmu!modelDescription.xml").unwrap_err();
        let text = err.to_string();
        assert!(
            text.starts_with("/tmp/a.fmu!modelDescription.xml:1: "),
            "{text}"
        );
    }
}
