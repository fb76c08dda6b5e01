//! modelDescription.xml from the variable table (quick-xml; no hand-written XML).

use super::xml_parts::{
    UnknownNaming, description, document, enumeration_items, is_initial_unknown,
    log_categories_and_experiment, unit_definitions, unknown,
};
use fsmc_fmi_slave::variables::VarType;
use fsmc_fmi_slave::{Causality, FmiVersion, Unit, VariableTable};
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

/// FMI 2.0 names an unknown and its dependencies by the 1-based ScalarVariable index.
const INDEX: UnknownNaming = UnknownNaming {
    attribute: "index",
    reference: |vr| vr + 1,
};

pub fn model_description(info: &FmuInfo, table: &VariableTable) -> String {
    write(info, table).expect("writing XML into memory cannot fail")
}

fn write(info: &FmuInfo, table: &VariableTable) -> io::Result<String> {
    let extra = [("numberOfEventIndicators", "0")];
    document("2.0", "guid", info, &extra, |w| {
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
            unit_definitions(w, &units)?;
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
                                w.create_element("Enumeration")
                                    .write_inner_content(|w| enumeration_items(w, e))?;
                                Ok(())
                            })?;
                    }
                    Ok(())
                })?;
        }
        log_categories_and_experiment(w, info)?;
        w.create_element("ModelVariables")
            .write_inner_content(|w| {
                for (vr, v) in table.iter() {
                    let vr_text = vr.to_string();
                    let description = description(v, FmiVersion::V2);
                    let mut attributes = vec![
                        ("name", v.name.as_str()),
                        ("valueReference", vr_text.as_str()),
                    ];
                    if !description.is_empty() {
                        attributes.push(("description", &description));
                    }
                    attributes.push(("causality", v.causality.as_str()));
                    attributes.push(("variability", v.variability.as_str()));
                    if let Some(initial) = v.initial {
                        attributes.push(("initial", initial.as_str()));
                    }
                    let (element, start) = match v.ty {
                        VarType::Real => ("Real", v.start.map(xml_double)),
                        VarType::Integer => ("Integer", v.start.map(|s| (s as i32).to_string())),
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
                            let mut on = v.depends_on.clone();
                            on.sort_unstable();
                            unknown(w, "Unknown", &INDEX, *vr, &on, None)?;
                        }
                        Ok(())
                    })?;
                }
                // The initial unknowns, each with its explicit dependencies in Initialization Mode.
                let initial_unknowns: Vec<_> = table
                    .iter()
                    .filter(|(_, v)| is_initial_unknown(v, false))
                    .collect();
                if !initial_unknowns.is_empty() {
                    w.create_element("InitialUnknowns")
                        .write_inner_content(|w| {
                            for (vr, v) in &initial_unknowns {
                                let mut on = v.initial_depends_on.clone();
                                on.sort_unstable_by_key(|(vr, _)| *vr);
                                let (vrs, kinds): (Vec<u32>, Vec<_>) = on.into_iter().unzip();
                                unknown(w, "Unknown", &INDEX, *vr, &vrs, Some(&kinds))?;
                            }
                            Ok(())
                        })?;
                }
                Ok(())
            })?;
        Ok(())
    })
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
