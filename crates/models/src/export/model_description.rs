//! modelDescription.xml from the variable table (quick-xml; no hand-written XML).

use fsmc_fmi_slave::variables::VarType;
use fsmc_fmi_slave::{Causality, Initial, LOG_CATEGORIES, Unit, VariableTable};
use quick_xml::Writer;
use quick_xml::events::{BytesDecl, Event};
use std::io;

/// What the XML says about the FMU besides its variables.
pub struct FmuInfo<'a> {
    pub model_name: &'a str,
    pub model_identifier: &'a str,
    pub guid: &'a str,
    pub description: &'a str,
    /// `(start, stop, step)` for `<DefaultExperiment>`.
    pub default_experiment: Option<(f64, f64, f64)>,
}

/// A number as xs:double, shortest form that reads back to the same f64.
pub fn xml_double(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 || (1e-5..1e15).contains(&a) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// A `dependencies` list: the 1-based ScalarVariable indices of value references `vrs`.
fn indices(vrs: &[u32]) -> String {
    vrs.iter()
        .map(|vr| (vr + 1).to_string())
        .collect::<Vec<_>>()
        .join(" ")
}

pub fn model_description(info: &FmuInfo, table: &VariableTable) -> String {
    write(info, table).expect("writing XML into memory cannot fail")
}

fn write(info: &FmuInfo, table: &VariableTable) -> io::Result<String> {
    let mut w = Writer::new_with_indent(Vec::new(), b' ', 2);
    w.write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)))?;
    let generation_tool = format!("fsmc {}", env!("CARGO_PKG_VERSION"));
    w.create_element("fmiModelDescription")
        .with_attributes([
            ("fmiVersion", "2.0"),
            ("modelName", info.model_name),
            ("guid", info.guid),
            ("description", info.description),
            ("generationTool", generation_tool.as_str()),
            ("variableNamingConvention", "structured"),
            ("numberOfEventIndicators", "0"),
        ])
        .write_inner_content(|w| {
            w.create_element("CoSimulation")
                .with_attributes([
                    ("modelIdentifier", info.model_identifier),
                    ("needsExecutionTool", "false"),
                    ("canHandleVariableCommunicationStepSize", "true"),
                    ("canInterpolateInputs", "false"),
                    ("maxOutputDerivativeOrder", "0"),
                    ("canRunAsynchronuously", "false"),
                    ("canBeInstantiatedOnlyOncePerProcess", "false"),
                    ("canNotUseMemoryManagementFunctions", "true"),
                    ("canGetAndSetFMUstate", "true"),
                    ("canSerializeFMUstate", "true"),
                    ("providesDirectionalDerivative", "false"),
                ])
                .write_empty()?;
            let mut units: Vec<Unit> = table.iter().filter_map(|(_, v)| v.unit).collect();
            units.sort_unstable_by_key(|u| u.name);
            units.dedup();
            if !units.is_empty() {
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
            }
            if !table.enumerations().is_empty() {
                w.create_element("TypeDefinitions")
                    .write_inner_content(|w| {
                        for e in table.enumerations() {
                            w.create_element("SimpleType")
                                .with_attributes([
                                    ("name", e.name.as_str()),
                                    ("description", e.description.as_str()),
                                ])
                                .write_inner_content(|w| {
                                    w.create_element("Enumeration").write_inner_content(|w| {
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
                                    })?;
                                    Ok(())
                                })?;
                        }
                        Ok(())
                    })?;
            }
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
            w.create_element("ModelVariables")
                .write_inner_content(|w| {
                    for (vr, v) in table.iter() {
                        let vr_text = vr.to_string();
                        let mut attributes = vec![
                            ("name", v.name.as_str()),
                            ("valueReference", vr_text.as_str()),
                        ];
                        if !v.description.is_empty() {
                            attributes.push(("description", v.description.as_str()));
                        }
                        attributes.push(("causality", v.causality.as_str()));
                        attributes.push(("variability", v.variability.as_str()));
                        if let Some(initial) = v.initial {
                            attributes.push(("initial", initial.as_str()));
                        }
                        let (element, start) = match v.ty {
                            VarType::Real => ("Real", v.start.map(xml_double)),
                            VarType::Integer => {
                                ("Integer", v.start.map(|s| (s as i32).to_string()))
                            }
                            VarType::Enumeration(_) => {
                                ("Enumeration", v.start.map(|s| (s as i32).to_string()))
                            }
                        };
                        let mut typed = Vec::new();
                        if let VarType::Enumeration(e) = v.ty {
                            typed.push(("declaredType", table.enumerations()[e].name.as_str()));
                        }
                        if let Some(unit) = v.unit {
                            typed.push(("unit", unit.name));
                        }
                        if let Some(start) = &start {
                            typed.push(("start", start.as_str()));
                        }
                        w.create_element("ScalarVariable")
                            .with_attributes(attributes)
                            .write_inner_content(|w| {
                                w.create_element(element)
                                    .with_attributes(typed)
                                    .write_empty()?;
                                Ok(())
                            })?;
                    }
                    Ok(())
                })?;
            w.create_element("ModelStructure")
                .write_inner_content(|w| {
                    let outputs: Vec<_> = table
                        .iter()
                        .filter(|(_, v)| v.causality == Causality::Output)
                        .collect();
                    if !outputs.is_empty() {
                        w.create_element("Outputs").write_inner_content(|w| {
                            for (vr, v) in &outputs {
                                let index = (vr + 1).to_string();
                                let mut on = v.depends_on.clone();
                                on.sort_unstable();
                                let dependencies = indices(&on);
                                w.create_element("Unknown")
                                    .with_attributes([
                                        ("index", index.as_str()),
                                        ("dependencies", dependencies.as_str()),
                                    ])
                                    .write_empty()?;
                            }
                            Ok(())
                        })?;
                    }
                    // Outputs with initial = calculated/approx and calculated parameters, each
                    // with its explicit dependencies in Initialization Mode.
                    let initial_unknowns: Vec<_> = table
                        .iter()
                        .filter(|(_, v)| {
                            (v.causality == Causality::Output
                                && matches!(v.initial, Some(Initial::Calculated | Initial::Approx)))
                                || v.causality == Causality::CalculatedParameter
                        })
                        .collect();
                    if !initial_unknowns.is_empty() {
                        w.create_element("InitialUnknowns")
                            .write_inner_content(|w| {
                                for (vr, v) in &initial_unknowns {
                                    let index = (vr + 1).to_string();
                                    let mut on = v.initial_depends_on.clone();
                                    on.sort_unstable_by_key(|(vr, _)| *vr);
                                    let vrs: Vec<u32> = on.iter().map(|(vr, _)| *vr).collect();
                                    let dependencies = indices(&vrs);
                                    let kinds = on
                                        .iter()
                                        .map(|(_, kind)| kind.as_str())
                                        .collect::<Vec<_>>()
                                        .join(" ");
                                    let mut attributes = vec![
                                        ("index", index.as_str()),
                                        ("dependencies", dependencies.as_str()),
                                    ];
                                    if !on.is_empty() {
                                        attributes.push(("dependenciesKind", kinds.as_str()));
                                    }
                                    w.create_element("Unknown")
                                        .with_attributes(attributes)
                                        .write_empty()?;
                                }
                                Ok(())
                            })?;
                    }
                    Ok(())
                })?;
            Ok(())
        })?;
    let mut bytes = w.into_inner();
    bytes.push(b'\n');
    Ok(String::from_utf8(bytes).expect("quick-xml writes UTF-8"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn doubles_read_back_exactly() {
        for v in [
            0.0,
            1.0,
            -2.5,
            std::f64::consts::FRAC_PI_2,
            1e-4,
            1e-10,
            16.08,
            1e300,
            -3e-7,
        ] {
            assert_eq!(xml_double(v).parse::<f64>().unwrap(), v);
        }
    }
}
