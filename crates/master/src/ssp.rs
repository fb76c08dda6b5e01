//! Reading an SSP 1.0 archive (System Structure and Parameterization): `SystemStructure.ssd`
//! at its root, the FMUs it names (usually under `resources/`), parameter values inline or in
//! `.ssv` files. What is supported and what is refused is listed in docs/ssp.md; everything
//! refused gets an error naming the archive, the file inside it, the line and the element.
//!
//! Elements are recognised by their local names (`ssd:Component` and `Component` alike);
//! presentation (geometry, annotations, units, enumerations, meta data, signatures) is
//! skipped.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use quick_xml::XmlVersion;
use quick_xml::events::Event;

use super::MasterError;
use super::model_description::MAX_NESTING;
use super::unzip::{self, EXTRACTION_PREFIX, ExtractionLimits, TempDir};

/// One component (an FMU) of an SSP system.
#[derive(Debug, Clone, PartialEq)]
pub struct SspComponent {
    /// Its name in the system: the participant's name and the prefix of its columns.
    pub name: String,
    /// Where its FMU is inside the archive, e.g. `resources/FSMC.fmu`.
    pub source: String,
    /// The connectors it declares: (name, kind, type), e.g. ("u", "input", "Real").
    pub connectors: Vec<SspConnector>,
    /// Its line in `SystemStructure.ssd`, for messages.
    pub line: usize,
}

/// A connector of a component.
#[derive(Debug, Clone, PartialEq)]
pub struct SspConnector {
    pub name: String,
    /// `input`, `output`, `parameter`, `calculatedParameter` or `inout`.
    pub kind: String,
    /// The type element: `Real`, `Integer`, `Boolean`, `String`, `Enumeration` or `Binary`
    /// (None if it declares none).
    pub type_name: Option<String>,
    pub line: usize,
}

/// A connection `startElement.startConnector -> endElement.endConnector`.
#[derive(Debug, Clone, PartialEq)]
pub struct SspConnection {
    pub start_element: String,
    pub start_connector: String,
    pub end_element: String,
    pub end_connector: String,
    pub line: usize,
}

/// A parameter value from a ParameterBinding: component, variable and the value as text
/// (`true`/`false` for a Boolean, the item name or number for an Enumeration).
#[derive(Debug, Clone, PartialEq)]
pub struct SspParameter {
    pub component: String,
    pub variable: String,
    pub value: String,
    /// Where it was given: `SystemStructure.ssd:12` or `resources/values.ssv:4`.
    pub origin: String,
}

/// The system of an SSP file, parsed, with its FMUs extracted to a temporary directory
/// (removed on drop): what [`super::System::from_ssp`] loads.
#[derive(Debug)]
pub struct Ssp {
    /// The `.ssp` file.
    pub path: PathBuf,
    /// The system's name.
    pub name: String,
    pub components: Vec<SspComponent>,
    pub connections: Vec<SspConnection>,
    /// In the order given; a later value of the same variable wins.
    pub parameters: Vec<SspParameter>,
    /// `DefaultExperiment` start and stop time (SSP 1.0 has no step size).
    pub start_time: Option<f64>,
    pub stop_time: Option<f64>,
    directory: TempDir,
}

/// An XML element of a small document, with its children.
#[derive(Debug)]
struct Node {
    /// The local name (without namespace prefix).
    name: String,
    attributes: Vec<(String, String)>,
    children: Vec<Node>,
    line: usize,
}

impl Node {
    fn get(&self, key: &str) -> Option<&str> {
        self.attributes
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }

    fn children<'n>(&'n self, name: &'n str) -> impl Iterator<Item = &'n Node> + 'n {
        self.children.iter().filter(move |c| c.name == name)
    }
}

/// The local part of a qualified XML name.
fn local(name: &str) -> String {
    match name.rsplit_once(':') {
        Some((_, local)) => local.to_string(),
        None => name.to_string(),
    }
}

/// Where a part of an SSP is, for messages: the archive, a file in it.
struct Place<'a> {
    ssp: &'a Path,
    file: &'a str,
}

impl Place<'_> {
    fn error(&self, line: usize, message: impl Into<String>) -> MasterError {
        MasterError::Ssp {
            ssp: self.ssp.to_path_buf(),
            file: self.file.to_string(),
            line,
            message: message.into(),
        }
    }

    fn required<'n>(&self, node: &'n Node, key: &str) -> Result<&'n str, MasterError> {
        node.get(key).ok_or_else(|| {
            self.error(
                node.line,
                format!("<{}> lacks the required attribute {key}", node.name),
            )
        })
    }

    fn unsupported(&self, node: &Node, what: &str) -> MasterError {
        self.error(
            node.line,
            format!(
                "<{}>: {what} is not supported by this master (docs/ssp.md)",
                node.name
            ),
        )
    }

    /// Parses a whole XML document into a tree.
    fn parse(&self, xml: &str) -> Result<Node, MasterError> {
        let xml = xml.strip_prefix('\u{feff}').unwrap_or(xml);
        let line_of = |byte: u64| {
            let end = usize::try_from(byte).unwrap_or(usize::MAX).min(xml.len());
            1 + xml.as_bytes()[..end]
                .iter()
                .filter(|&&b| b == b'\n')
                .count()
        };
        let mut reader = quick_xml::Reader::from_str(xml);
        reader.config_mut().check_end_names = true;
        let mut stack: Vec<Node> = Vec::new();
        let mut root = None;
        loop {
            let before = reader.buffer_position();
            let event = reader.read_event().map_err(|e| {
                self.error(
                    line_of(reader.error_position()),
                    format!("not well-formed XML: {e}"),
                )
            })?;
            let (tag, empty) = match event {
                Event::Start(tag) => (tag, false),
                Event::Empty(tag) => (tag, true),
                Event::End(_) => {
                    let node = stack.pop().expect("quick-xml checks end names");
                    match stack.last_mut() {
                        Some(parent) => parent.children.push(node),
                        None => root = Some(node),
                    }
                    continue;
                }
                Event::Eof => break,
                _ => continue,
            };
            let line = line_of(before + 1);
            let mut node = Node {
                name: local(tag.name().as_ref()),
                attributes: Vec::new(),
                children: Vec::new(),
                line,
            };
            if root.is_some() {
                return Err(self.error(line, format!("second root element <{}>", node.name)));
            }
            for attribute in tag.attributes() {
                let attribute = attribute.map_err(|e| {
                    self.error(line, format!("malformed attribute in <{}>: {e}", node.name))
                })?;
                let value = attribute
                    .normalized_value(XmlVersion::Implicit1_0)
                    .map_err(|e| {
                        self.error(line, format!("bad attribute value in <{}>: {e}", node.name))
                    })?
                    .into_owned();
                node.attributes.push((local(attribute.key.as_ref()), value));
            }
            if empty {
                match stack.last_mut() {
                    Some(parent) => parent.children.push(node),
                    None => root = Some(node),
                }
            } else {
                if stack.len() == MAX_NESTING {
                    return Err(self.error(
                        line,
                        format!("nested more than {MAX_NESTING} elements deep"),
                    ));
                }
                stack.push(node);
            }
        }
        if let Some(open) = stack.last() {
            return Err(self.error(open.line, format!("<{}> is not closed", open.name)));
        }
        root.ok_or_else(|| self.error(1, "no root element"))
    }
}

/// The name of a file inside the archive, checked: relative, no `..`, no URI scheme.
fn archive_path<'s>(place: &Place, node: &Node, source: &'s str) -> Result<&'s str, MasterError> {
    if source.contains("://") || source.starts_with("file:") || source.contains('#') {
        return Err(place.unsupported(
            node,
            &format!("source {source:?} (only a relative path inside the archive)"),
        ));
    }
    let path = source.strip_prefix("./").unwrap_or(source);
    if path.starts_with('/') || path.split('/').any(|p| p == "..") || path.contains('\\') {
        return Err(place.error(
            node.line,
            format!(
                "<{}>: source {source:?} leaves the archive (a relative path inside it is needed)",
                node.name
            ),
        ));
    }
    Ok(path)
}

fn read_text(ssp: &Path, root: &Path, file: &str) -> Result<Option<String>, MasterError> {
    let path = root.join(file);
    if !path.is_file() {
        return Ok(None);
    }
    let bytes = std::fs::read(&path).map_err(|error| MasterError::Io {
        path: ssp.to_path_buf(),
        action: format!("reading {file} from the SSP"),
        error,
    })?;
    String::from_utf8(bytes)
        .map(Some)
        .map_err(|_| MasterError::Ssp {
            ssp: ssp.to_path_buf(),
            file: file.to_string(),
            line: 1,
            message: "not valid UTF-8".into(),
        })
}

impl Ssp {
    /// Extracts the archive (within `limits`) and parses `SystemStructure.ssd` and the `.ssv`
    /// files it names. The FMUs are checked to be in the archive, not loaded.
    pub fn open(path: &Path, limits: &ExtractionLimits) -> Result<Ssp, MasterError> {
        let directory = TempDir::new(EXTRACTION_PREFIX).map_err(|error| MasterError::Io {
            path: std::env::temp_dir(),
            action: format!("creating an extraction directory for {}", path.display()),
            error,
        })?;
        unzip::extract(path, directory.path(), limits)?;
        let ssd_file = "SystemStructure.ssd";
        let place = Place {
            ssp: path,
            file: ssd_file,
        };
        let Some(xml) = read_text(path, directory.path(), ssd_file)? else {
            return Err(place.error(0, "the archive has no SystemStructure.ssd at its root"));
        };
        let root = place.parse(&xml)?;
        if root.name != "SystemStructureDescription" {
            return Err(place.error(
                root.line,
                format!(
                    "the root element is <{}>, not <ssd:SystemStructureDescription>",
                    root.name
                ),
            ));
        }
        let version = place.required(&root, "version")?;
        if version != "1.0" {
            return Err(place.error(
                root.line,
                format!("version {version:?} is not supported (SSP 1.0 only)"),
            ));
        }
        let mut systems = root.children("System");
        let Some(system) = systems.next() else {
            return Err(place.error(root.line, "no <ssd:System>"));
        };
        if let Some(second) = systems.next() {
            return Err(place.error(second.line, "a second <ssd:System>"));
        }
        let mut ssp = Ssp {
            path: path.to_path_buf(),
            name: root
                .get("name")
                .or(system.get("name"))
                .unwrap_or("system")
                .to_string(),
            components: Vec::new(),
            connections: Vec::new(),
            parameters: Vec::new(),
            start_time: None,
            stop_time: None,
            directory,
        };
        if let Some(experiment) = root.children("DefaultExperiment").next() {
            let time = |key: &str| -> Result<Option<f64>, MasterError> {
                experiment
                    .get(key)
                    .map(|text| {
                        text.trim()
                            .parse::<f64>()
                            .ok()
                            .filter(|t| t.is_finite())
                            .ok_or_else(|| {
                                place.error(
                                    experiment.line,
                                    format!(
                                        "<DefaultExperiment>: {key}={text:?} is not a finite number"
                                    ),
                                )
                            })
                    })
                    .transpose()
            };
            ssp.start_time = time("startTime")?;
            ssp.stop_time = time("stopTime")?;
        }
        ssp.read_system(&place, system)?;
        Ok(ssp)
    }

    /// The extracted file of a component's FMU.
    pub fn fmu_path(&self, component: &SspComponent) -> PathBuf {
        self.directory.path().join(&component.source)
    }

    fn read_system(&mut self, place: &Place, system: &Node) -> Result<(), MasterError> {
        for child in &system.children {
            match child.name.as_str() {
                "Elements" => {
                    for element in &child.children {
                        match element.name.as_str() {
                            "Component" => self.read_component(place, element)?,
                            "System" => return Err(place.unsupported(element, "a nested system")),
                            "SignalDictionaryReference" => {
                                return Err(place.unsupported(element, "a signal dictionary"));
                            }
                            _ => {}
                        }
                    }
                }
                "Connections" => {
                    for connection in child.children("Connection") {
                        self.read_connection(place, connection)?;
                    }
                }
                "ParameterBindings" => {
                    for binding in child.children("ParameterBinding") {
                        self.read_binding(place, binding, None)?;
                    }
                }
                "SignalDictionaries" if !child.children.is_empty() => {
                    return Err(place.unsupported(child, "a signal dictionary"));
                }
                // The system's own connectors are its interface to an enclosing system;
                // connections to them are refused in `read_connection`.
                _ => {}
            }
        }
        if self.components.is_empty() {
            return Err(place.error(system.line, "the system has no <ssd:Component>"));
        }
        Ok(())
    }

    fn read_component(&mut self, place: &Place, node: &Node) -> Result<(), MasterError> {
        let name = place.required(node, "name")?.to_string();
        if name.is_empty() || name.contains('.') {
            return Err(place.error(
                node.line,
                format!(
                    "<Component name={name:?}>: a component name must be non-empty and without '.' (it names the columns as Component.variable)"
                ),
            ));
        }
        if let Some(earlier) = self.components.iter().find(|c| c.name == name) {
            return Err(place.error(
                node.line,
                format!(
                    "<Component name={name:?}>: the name is taken by the component of line {}",
                    earlier.line
                ),
            ));
        }
        let kind = node
            .get("type")
            .unwrap_or("application/x-fmu-sharedlibrary");
        if kind != "application/x-fmu-sharedlibrary" {
            return Err(place.unsupported(
                node,
                &format!("component {name:?} of type {kind:?} (FMUs only)"),
            ));
        }
        if let Some(implementation) = node.get("implementation")
            && !matches!(implementation, "CoSimulation" | "any")
        {
            return Err(place.unsupported(
                node,
                &format!(
                    "component {name:?} with implementation {implementation:?} (Co-Simulation only)"
                ),
            ));
        }
        let source = archive_path(place, node, place.required(node, "source")?)?.to_string();
        if !self.directory.path().join(&source).is_file() {
            return Err(place.error(
                node.line,
                format!("<Component name={name:?}>: its FMU {source:?} is not in the archive"),
            ));
        }
        let mut connectors = Vec::new();
        for connector in node
            .children("Connectors")
            .flat_map(|c| c.children("Connector"))
        {
            let connector_name = place.required(connector, "name")?.to_string();
            if connectors
                .iter()
                .any(|c: &SspConnector| c.name == connector_name)
            {
                return Err(place.error(
                    connector.line,
                    format!("component {name:?} declares connector {connector_name:?} twice"),
                ));
            }
            connectors.push(SspConnector {
                name: connector_name,
                kind: place.required(connector, "kind")?.to_string(),
                type_name: connector.children.first().map(|t| t.name.clone()),
                line: connector.line,
            });
        }
        self.components.push(SspComponent {
            name: name.clone(),
            source,
            connectors,
            line: node.line,
        });
        for binding in node
            .children("ParameterBindings")
            .flat_map(|b| b.children("ParameterBinding"))
        {
            self.read_binding(place, binding, Some(&name))?;
        }
        Ok(())
    }

    fn read_connection(&mut self, place: &Place, node: &Node) -> Result<(), MasterError> {
        let (Some(start_element), Some(end_element)) =
            (node.get("startElement"), node.get("endElement"))
        else {
            return Err(place.unsupported(
                node,
                "a connection to a connector of the system itself (no startElement or endElement)",
            ));
        };
        if let Some(transformation) = node
            .children
            .iter()
            .find(|c| c.name.ends_with("Transformation"))
        {
            return Err(
                place.unsupported(transformation, "a transformation of a connection's value")
            );
        }
        self.connections.push(SspConnection {
            start_element: start_element.to_string(),
            start_connector: place.required(node, "startConnector")?.to_string(),
            end_element: end_element.to_string(),
            end_connector: place.required(node, "endConnector")?.to_string(),
            line: node.line,
        });
        Ok(())
    }

    /// A `<ParameterBinding>` of a component (`component` = Some, names are its variables)
    /// or of the system (names are `Component.variable`).
    fn read_binding(
        &mut self,
        place: &Place,
        node: &Node,
        component: Option<&str>,
    ) -> Result<(), MasterError> {
        if let Some(mapping) = node.children("ParameterMapping").next() {
            return Err(place.unsupported(mapping, "a parameter mapping"));
        }
        if node.get("sourceBase").is_some_and(|b| b != "SSD") {
            return Err(place.unsupported(node, "sourceBase=\"component\" (an .ssv inside an FMU)"));
        }
        let prefix = node.get("prefix").unwrap_or("");
        let inline = node.children("ParameterValues").next();
        let (file, set) = match (node.get("source"), inline) {
            (Some(_), Some(_)) => {
                return Err(place.error(
                    node.line,
                    "<ParameterBinding> has both a source and inline ParameterValues",
                ));
            }
            (None, None) => return Ok(()),
            (None, Some(values)) => {
                let Some(set) = values.children("ParameterSet").next() else {
                    return Err(
                        place.error(values.line, "<ParameterValues> holds no <ssv:ParameterSet>")
                    );
                };
                self.read_parameter_set(place, set, component, prefix)?;
                return Ok(());
            }
            (Some(source), None) => {
                let file = archive_path(place, node, source)?.to_string();
                let Some(xml) = read_text(place.ssp, self.directory.path(), &file)? else {
                    return Err(place.error(
                        node.line,
                        format!("<ParameterBinding>: its source {file:?} is not in the archive"),
                    ));
                };
                (file, xml)
            }
        };
        let ssv = Place {
            ssp: place.ssp,
            file: &file,
        };
        let root = ssv.parse(&set)?;
        if root.name != "ParameterSet" {
            return Err(ssv.error(
                root.line,
                format!(
                    "the root element is <{}>, not <ssv:ParameterSet>",
                    root.name
                ),
            ));
        }
        self.read_parameter_set(&ssv, &root, component, prefix)
    }

    fn read_parameter_set(
        &mut self,
        place: &Place,
        set: &Node,
        component: Option<&str>,
        prefix: &str,
    ) -> Result<(), MasterError> {
        for parameter in set
            .children("Parameters")
            .flat_map(|p| p.children("Parameter"))
        {
            let name = format!("{prefix}{}", place.required(parameter, "name")?);
            let Some(typed) = parameter.children.iter().find(|c| {
                matches!(
                    c.name.as_str(),
                    "Real" | "Integer" | "Boolean" | "String" | "Enumeration" | "Binary"
                )
            }) else {
                return Err(place.error(
                    parameter.line,
                    format!(
                        "<Parameter name={name:?}> has no value element (<ssv:Real value=...>, ...)"
                    ),
                ));
            };
            if matches!(typed.name.as_str(), "String" | "Binary") {
                return Err(
                    place.unsupported(typed, &format!("parameter {name:?} of type {}", typed.name))
                );
            }
            let value = place.required(typed, "value")?.to_string();
            let (who, variable) = match component {
                Some(component) => (component.to_string(), name),
                None => {
                    let Some((who, variable)) = name.split_once('.') else {
                        return Err(place.error(
                            parameter.line,
                            format!(
                                "<Parameter name={name:?}> of the system must be named Component.variable"
                            ),
                        ));
                    };
                    (who.to_string(), variable.to_string())
                }
            };
            self.parameters.push(SspParameter {
                component: who,
                variable,
                value,
                origin: format!("{}:{}", place.file, parameter.line),
            });
        }
        Ok(())
    }

    /// The connections checked against the components' connectors: both ends are declared
    /// connectors (of kind output at the start, input at the end), and no input is fed twice.
    pub(crate) fn check_connections(&self) -> Result<(), MasterError> {
        let place = Place {
            ssp: &self.path,
            file: "SystemStructure.ssd",
        };
        let mut fed: HashMap<(&str, &str), usize> = HashMap::new();
        for c in &self.connections {
            let describe = format!(
                "<Connection {}.{} -> {}.{}>",
                c.start_element, c.start_connector, c.end_element, c.end_connector
            );
            // Connections of parameters (values propagated before initialization) are not
            // run by this master: outputs feed inputs.
            for (element, connector, kind) in [
                (&c.start_element, &c.start_connector, "output"),
                (&c.end_element, &c.end_connector, "input"),
            ] {
                let Some(component) = self.components.iter().find(|k| &k.name == element) else {
                    let known: Vec<&str> =
                        self.components.iter().map(|k| k.name.as_str()).collect();
                    return Err(place.error(
                        c.line,
                        format!(
                            "{describe}: no component {element:?} (components: {})",
                            known.join(", ")
                        ),
                    ));
                };
                let Some(found) = component.connectors.iter().find(|k| &k.name == connector) else {
                    return Err(place.error(
                        c.line,
                        format!(
                            "{describe}: component {element:?} declares no connector {connector:?}"
                        ),
                    ));
                };
                if found.kind != kind {
                    return Err(place.error(
                        c.line,
                        format!(
                            "{describe}: connector {element}.{connector} is of kind {:?}, expected {kind:?} (this master connects outputs to inputs only)",
                            found.kind
                        ),
                    ));
                }
            }
            if let Some(earlier) =
                fed.insert((c.end_element.as_str(), c.end_connector.as_str()), c.line)
            {
                return Err(place.error(
                    c.line,
                    format!(
                        "{describe}: the input {}.{} is connected twice (also by the connection of line {earlier})",
                        c.end_element, c.end_connector
                    ),
                ));
            }
        }
        Ok(())
    }

    /// An error about this SSP's `SystemStructure.ssd` at `line`.
    pub(crate) fn error(&self, line: usize, message: String) -> MasterError {
        MasterError::Ssp {
            ssp: self.path.clone(),
            file: "SystemStructure.ssd".into(),
            line,
            message,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    /// An SSP of this ssd, `resources/A.fmu` (not a real FMU: `Ssp::open` does not load it)
    /// and the other files.
    fn open(ssd: &str, files: &[(&str, &str)]) -> Result<Ssp, String> {
        let dir = TempDir::new("fsmc-ssp-test-").unwrap();
        let path = dir.path().join("t.ssp");
        let mut writer = zip::ZipWriter::new(std::fs::File::create(&path).unwrap());
        let options = zip::write::SimpleFileOptions::default();
        for (name, content) in [("SystemStructure.ssd", ssd), ("resources/A.fmu", "fmu")]
            .iter()
            .chain(files)
        {
            writer.start_file(*name, options).unwrap();
            writer.write_all(content.as_bytes()).unwrap();
        }
        writer.finish().unwrap();
        Ssp::open(&path, &ExtractionLimits::default()).map_err(|e| e.to_string())
    }

    fn ssd(component: &str, system: &str) -> String {
        format!(
            r#"<?xml version="1.0"?>
<ssd:SystemStructureDescription xmlns:ssd="x" xmlns:ssv="y" version="1.0" name="S">
  <ssd:System name="S">
    <ssd:Elements>
      <ssd:Component name="A" source="resources/A.fmu">{component}</ssd:Component>
    </ssd:Elements>
    {system}
  </ssd:System>
  <ssd:DefaultExperiment startTime="1" stopTime="4"/>
</ssd:SystemStructureDescription>"#
        )
    }

    const SET: &str = r#"<ssv:ParameterSet version="1.0" name="p"><ssv:Parameters>
        <ssv:Parameter name="k"><ssv:Integer value="3"/></ssv:Parameter>
        <ssv:Parameter name="on"><ssv:Boolean value="true"/></ssv:Parameter>
      </ssv:Parameters></ssv:ParameterSet>"#;

    #[test]
    fn values_with_a_prefix_on_components_and_on_the_system() {
        let component = format!(
            r#"<ssd:ParameterBindings><ssd:ParameterBinding prefix="sub."><ssd:ParameterValues>{SET}</ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>"#
        );
        let system = r#"<ssd:ParameterBindings><ssd:ParameterBinding source="./values.ssv"/></ssd:ParameterBindings>"#;
        let values = r#"<ssv:ParameterSet xmlns:ssv="y" version="1.0" name="v"><ssv:Parameters>
            <ssv:Parameter name="A.gain"><ssv:Real value="-2.5"/></ssv:Parameter>
          </ssv:Parameters></ssv:ParameterSet>"#;
        let ssp = open(&ssd(&component, system), &[("values.ssv", values)]).unwrap();
        assert_eq!(ssp.name, "S");
        assert_eq!((ssp.start_time, ssp.stop_time), (Some(1.0), Some(4.0)));
        let got: Vec<(&str, &str, &str, &str)> = ssp
            .parameters
            .iter()
            .map(|p| {
                (
                    p.component.as_str(),
                    p.variable.as_str(),
                    p.value.as_str(),
                    p.origin.as_str(),
                )
            })
            .collect();
        assert_eq!(
            got,
            [
                ("A", "sub.k", "3", "SystemStructure.ssd:6"),
                ("A", "sub.on", "true", "SystemStructure.ssd:7"),
                ("A", "gain", "-2.5", "values.ssv:2"),
            ]
        );
    }

    #[test]
    fn refusals_name_the_element_and_the_reason() {
        let binding = |attributes: &str, inner: &str| {
            format!(
                r#"<ssd:ParameterBindings><ssd:ParameterBinding {attributes}>{inner}</ssd:ParameterBinding></ssd:ParameterBindings>"#
            )
        };
        for (component, system, expected) in [
            (
                binding(r#"source="p.ssv" sourceBase="component""#, ""),
                String::new(),
                "t.ssp!SystemStructure.ssd:5: <ParameterBinding>: sourceBase=\"component\" (an .ssv inside an FMU) is not supported",
            ),
            (
                binding("", "<ssd:ParameterMapping/>"),
                String::new(),
                "<ParameterMapping>: a parameter mapping is not supported",
            ),
            (
                binding(r#"source="file:///etc/p.ssv""#, ""),
                String::new(),
                "source \"file:///etc/p.ssv\" (only a relative path inside the archive) is not supported",
            ),
            (
                binding(r#"source="../p.ssv""#, ""),
                String::new(),
                "source \"../p.ssv\" leaves the archive",
            ),
            (
                String::new(),
                binding("", &format!("<ssd:ParameterValues>{SET}</ssd:ParameterValues>")),
                "<Parameter name=\"k\"> of the system must be named Component.variable",
            ),
            (
                String::new(),
                r#"<ssd:Connections><ssd:Connection startConnector="y" endElement="A" endConnector="u"/></ssd:Connections>"#.to_string(),
                "a connection to a connector of the system itself",
            ),
        ] {
            let error = open(&ssd(&component, &system), &[]).unwrap_err();
            assert!(error.contains(expected), "expected {expected:?} in {error}");
        }
        let twice = ssd("", "").replace(
            "</ssd:Elements>",
            r#"<ssd:Component name="A" source="resources/A.fmu"/></ssd:Elements>"#,
        );
        let error = open(&twice, &[]).unwrap_err();
        assert!(
            error.contains("<Component name=\"A\">: the name is taken by the component of line 5"),
            "{error}"
        );
        let other =
            ssd("", "").replace("source=", r#"type="application/x-ssp-definition" source="#);
        let error = open(&other, &[]).unwrap_err();
        assert!(
            error.contains("of type \"application/x-ssp-definition\" (FMUs only)"),
            "{error}"
        );
    }
}
