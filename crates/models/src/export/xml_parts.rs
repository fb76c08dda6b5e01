//! The parts of modelDescription.xml that FMI 2.0 and 3.0 write alike: unit definitions,
//! enumeration items, log categories, the default experiment, and the `<ModelStructure>`
//! rules (which variables are initial unknowns, how an unknown lists its dependencies).
//! Each version's writer names its own elements and value-reference scheme around them.

use super::model_description::{FmuInfo, xml_double};
use fsmc_fmi_slave::FmiVersion;
use fsmc_fmi_slave::variables::{EnumerationType, VarType};
use fsmc_fmi_slave::{Causality, DependencyKind, Initial, LOG_CATEGORIES, Unit, Variable};
use quick_xml::Writer;
use quick_xml::events::{BytesDecl, Event};
use std::borrow::Cow;
use std::io;

/// The function a host sets an enumeration variable with: `fmi2SetInteger`, `fmi3SetInt64`.
pub fn enumeration_setter(version: FmiVersion) -> &'static str {
    match version {
        FmiVersion::V2 => "fmi2SetInteger",
        FmiVersion::V3 => "fmi3SetInt64",
    }
}

/// A variable's description as `version`'s modelDescription.xml and documentation give it:
/// an enumeration's names the function that sets it.
pub(crate) fn description(v: &Variable, version: FmiVersion) -> Cow<'_, str> {
    match v.ty {
        VarType::Enumeration(_) if !v.description.is_empty() => Cow::Owned(format!(
            "{} ({})",
            v.description,
            enumeration_setter(version)
        )),
        _ => Cow::Borrowed(&v.description),
    }
}

pub(crate) type XmlWriter = Writer<Vec<u8>>;

/// `<UnitDefinitions>` with a `<Unit>` and its `<BaseUnit>` per unit.
pub(crate) fn unit_definitions(w: &mut XmlWriter, units: &[Unit]) -> io::Result<()> {
    w.create_element("UnitDefinitions")
        .write_inner_content(|w| {
            for unit in units {
                w.create_element("Unit")
                    .with_attribute(("name", unit.name))
                    .write_inner_content(|w| {
                        w.create_element("BaseUnit")
                            .with_attributes(unit.base.iter().copied())
                            .write_empty()?;
                        Ok(())
                    })?;
            }
            Ok(())
        })?;
    Ok(())
}

/// The `<Item>`s of an enumeration type.
pub(crate) fn enumeration_items(w: &mut XmlWriter, e: &EnumerationType) -> io::Result<()> {
    for (name, value, description) in &e.items {
        let value = value.to_string();
        w.create_element("Item")
            .with_attributes([
                ("name", name.as_str()),
                ("value", value.as_str()),
                ("description", description.as_str()),
            ])
            .write_empty()?;
    }
    Ok(())
}

/// `<LogCategories>` and, if `info` has one, `<DefaultExperiment>` (they follow each other in
/// both versions).
pub(crate) fn log_categories_and_experiment(w: &mut XmlWriter, info: &FmuInfo) -> io::Result<()> {
    w.create_element("LogCategories").write_inner_content(|w| {
        for (name, description) in LOG_CATEGORIES {
            w.create_element("Category")
                .with_attributes([("name", name), ("description", description)])
                .write_empty()?;
        }
        Ok(())
    })?;
    if let Some((start, stop, step)) = info.default_experiment {
        w.create_element("DefaultExperiment")
            .with_attributes([
                ("startTime", xml_double(start).as_str()),
                ("stopTime", xml_double(stop).as_str()),
                ("stepSize", xml_double(step).as_str()),
            ])
            .write_empty()?;
    }
    Ok(())
}

/// Whether a variable is an initial unknown: an output with initial = calculated or approx,
/// or a calculated parameter. `clocked`: it belongs to a clock (computed at the ticks only,
/// so an output is none).
pub(crate) fn is_initial_unknown(v: &Variable, clocked: bool) -> bool {
    (v.causality == Causality::Output
        && !clocked
        && matches!(v.initial, Some(Initial::Calculated | Initial::Approx)))
        || v.causality == Causality::CalculatedParameter
}

/// How an unknown names itself: FMI 2.0 `index` (1-based ScalarVariable index), FMI 3.0
/// `valueReference`.
pub(crate) struct UnknownNaming {
    pub attribute: &'static str,
    /// The reference of table index `vr` (of the unknown or of one it depends on).
    pub reference: fn(u32) -> u32,
}

/// One `<Unknown>`/`<Output>`/`<InitialUnknown>` element: `unknown` depends on `on` (in the
/// order given), with `dependenciesKind` where kinds are given and `on` is not empty.
pub(crate) fn unknown(
    w: &mut XmlWriter,
    element: &str,
    naming: &UnknownNaming,
    unknown: u32,
    on: &[u32],
    kinds: Option<&[DependencyKind]>,
) -> io::Result<()> {
    let reference = (naming.reference)(unknown).to_string();
    let dependencies = on
        .iter()
        .map(|&vr| (naming.reference)(vr).to_string())
        .collect::<Vec<_>>()
        .join(" ");
    let kinds = kinds.map(|kinds| {
        kinds
            .iter()
            .map(|k| k.as_str())
            .collect::<Vec<_>>()
            .join(" ")
    });
    let mut attributes = vec![
        (naming.attribute, reference.as_str()),
        ("dependencies", dependencies.as_str()),
    ];
    if let (Some(kinds), false) = (&kinds, on.is_empty()) {
        attributes.push(("dependenciesKind", kinds.as_str()));
    }
    w.create_element(element)
        .with_attributes(attributes)
        .write_empty()?;
    Ok(())
}

/// The whole document: the XML declaration, `<fmiModelDescription>` with the attributes both
/// versions give it (`fmiVersion`, `modelName`, the GUID or instantiation token under
/// `token_attribute`, `description`, `generationTool`, `variableNamingConvention`), then
/// `extra`, its content from `body`, and a final newline.
pub(crate) fn document(
    fmi_version: &str,
    token_attribute: &str,
    info: &FmuInfo,
    extra: &[(&str, &str)],
    body: impl FnOnce(&mut XmlWriter) -> io::Result<()>,
) -> io::Result<String> {
    let mut w = Writer::new_with_indent(Vec::new(), b' ', 2);
    w.write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)))?;
    let generation_tool = format!("fsmc {}", env!("CARGO_PKG_VERSION"));
    let mut attributes = vec![
        ("fmiVersion", fmi_version),
        ("modelName", info.model_name),
        (token_attribute, info.guid),
        ("description", info.description),
        ("generationTool", generation_tool.as_str()),
        ("variableNamingConvention", "structured"),
    ];
    attributes.extend_from_slice(extra);
    w.create_element("fmiModelDescription")
        .with_attributes(attributes)
        .write_inner_content(|w| body(w))?;
    let mut bytes = w.into_inner();
    bytes.push(b'\n');
    Ok(String::from_utf8(bytes).expect("quick-xml writes UTF-8"))
}
