//! modelDescription.xml of FMI 3.0 from the same variable table as 2.0 (quick-xml): Float64
//! variables, vectors and matrices as arrays (`<Dimension>`) or as scalars
//! ([`Form`]), units through `<Float64Type>` and `declaredType` (rust-fmi 0.8 refuses `unit=`
//! on a variable), the independent variable `time`, and `<ModelStructure>` with an `<Output>`
//! and an `<InitialUnknown>` per output, dependencies by value reference.

use super::model_description::{FmuInfo, xml_double};
use super::xml_parts::{
    UnknownNaming, description, document, enumeration_items, is_initial_unknown,
    log_categories_and_experiment, unit_definitions, unknown,
};
use fsmc_fmi_slave::fmi3::view::base_type;
use fsmc_fmi_slave::fmi3::{Form, View3};
use fsmc_fmi_slave::variables::VarType;
use fsmc_fmi_slave::{Causality, DependencyKind, FmiVersion, Unit, VariableTable};
use std::collections::BTreeMap;
use std::io;

/// The declared type of a unit: the quantity's name where it is a common one.
pub fn unit_type_name(unit: &Unit) -> String {
    match unit.name {
        "s" => "Time".into(),
        "rad" => "Angle".into(),
        "rad/s" => "AngularVelocity".into(),
        "m/s" => "Velocity".into(),
        "N" => "Force".into(),
        "N.m" => "Torque".into(),
        // `/` spelled out: `kg.m` and `kg/m` must not both become `Float64_kg_m`.
        other => format!(
            "Float64_{}",
            other
                .replace('/', "_per_")
                .replace(|c: char| !c.is_ascii_alphanumeric(), "_")
        ),
    }
}

/// The `<Float64Type>` of a unit has a `quantity` only for the named ones.
fn unit_quantity(unit: &Unit) -> Option<String> {
    let name = unit_type_name(unit);
    (!name.starts_with("Float64_")).then_some(name)
}

/// The FMI 3.0 value references an FMI 3.0 variable's elements depend on, each once, with
/// their kinds merged (a known reached through elements of different kinds: `dependent`).
fn merge(
    view: &View3,
    deps: impl Iterator<Item = (u32, DependencyKind)>,
) -> Vec<(u32, DependencyKind)> {
    let mut merged: BTreeMap<u32, DependencyKind> = BTreeMap::new();
    for (index, kind) in deps {
        let vr = view.variable_of(index).vr;
        merged
            .entry(vr)
            .and_modify(|k| {
                if *k != kind {
                    *k = DependencyKind::Dependent
                }
            })
            .or_insert(kind);
    }
    merged.into_iter().collect()
}

/// FMI 3.0 names an unknown and its dependencies by value reference (the [`View3`]'s, already
/// mapped from the table by [`merge`]).
const VALUE_REFERENCE: UnknownNaming = UnknownNaming {
    attribute: "valueReference",
    reference: |vr| vr,
};

fn join(items: impl Iterator<Item = String>) -> String {
    items.collect::<Vec<_>>().join(" ")
}

/// The XML; `info.guid` is the instantiation token
/// ([`fsmc_fmi_slave::fmi3::instantiation_token`]).
pub fn model_description3(info: &FmuInfo, table: &VariableTable, form: Form) -> String {
    write(info, table, form).expect("writing XML into memory cannot fail")
}

fn write(info: &FmuInfo, table: &VariableTable, form: Form) -> io::Result<String> {
    let view = View3::new(table, form);
    let clock = view.clock();
    let clock_vr = clock.map(|(vr, _)| vr.to_string());
    // In the clocked form the inputs and outputs belong to the clock.
    let clocked = |causality: Causality| {
        clock.is_some() && matches!(causality, Causality::Input | Causality::Output)
    };
    let has_event_mode = if clock.is_some() { "true" } else { "false" };
    document("3.0", "instantiationToken", info, &[], |w| {
        w.create_element("CoSimulation")
            .with_attributes([
                ("modelIdentifier", info.model_identifier),
                ("needsExecutionTool", "false"),
                ("canBeInstantiatedOnlyOncePerProcess", "false"),
                ("canGetAndSetFMUState", "true"),
                ("canSerializeFMUState", "true"),
                ("providesDirectionalDerivatives", "false"),
                ("providesAdjointDerivatives", "false"),
                ("providesPerElementDependencies", "false"),
                ("canHandleVariableCommunicationStepSize", "true"),
                ("maxOutputDerivativeOrder", "0"),
                ("providesIntermediateUpdate", "false"),
                ("mightReturnEarlyFromDoStep", "false"),
                ("canReturnEarlyAfterIntermediateUpdate", "false"),
                ("hasEventMode", has_event_mode),
                ("providesEvaluateDiscreteStates", "false"),
            ])
            .write_empty()?;
        // `time` has the unit s.
        let mut units: Vec<Unit> = table.iter().filter_map(|(_, v)| v.unit).collect();
        units.push(Unit::SECOND);
        units.sort_unstable_by_key(|u| u.name);
        units.dedup();
        unit_definitions(w, &units)?;
        w.create_element("TypeDefinitions")
            .write_inner_content(|w| {
                for unit in &units {
                    let name = unit_type_name(unit);
                    let quantity = unit_quantity(unit);
                    let mut attributes = vec![("name", name.as_str())];
                    if let Some(q) = &quantity {
                        attributes.push(("quantity", q.as_str()));
                    }
                    attributes.push(("unit", unit.name));
                    w.create_element("Float64Type")
                        .with_attributes(attributes)
                        .write_empty()?;
                }
                for e in table.enumerations() {
                    w.create_element("EnumerationType")
                        .with_attributes([
                            ("name", e.name.as_str()),
                            ("description", e.description.as_str()),
                        ])
                        .write_inner_content(|w| enumeration_items(w, e))?;
                }
                Ok(())
            })?;
        log_categories_and_experiment(w, info)?;
        w.create_element("ModelVariables")
                .write_inner_content(|w| {
                    let time_vr = view.time_vr().to_string();
                    let time_type = unit_type_name(&Unit::SECOND);
                    w.create_element("Float64")
                        .with_attributes([
                            ("name", "time"),
                            ("valueReference", time_vr.as_str()),
                            ("description", "simulation time"),
                            ("causality", Causality::Independent.as_str()),
                            ("variability", "continuous"),
                            ("declaredType", time_type.as_str()),
                        ])
                        .write_empty()?;
                    for var in view.variables() {
                        let v = table.get(var.first).expect("in the table");
                        let vr = var.vr.to_string();
                        let mut attributes =
                            vec![("name", var.name.clone()), ("valueReference", vr)];
                        // A scalar's is its variable's (an enumeration's names its setter).
                        let text = if var.dims.is_empty() {
                            description(v, FmiVersion::V3).into_owned()
                        } else {
                            var.description.clone()
                        };
                        if !text.is_empty() {
                            attributes.push(("description", text));
                        }
                        attributes.push(("causality", v.causality.as_str().into()));
                        if clocked(v.causality) {
                            attributes.push(("variability", "discrete".into()));
                        } else {
                            attributes.push(("variability", v.variability.as_str().into()));
                        }
                        if let Some(initial) = v.initial {
                            attributes.push(("initial", initial.as_str().into()));
                        }
                        if let (true, Some(clock_vr)) = (clocked(v.causality), &clock_vr) {
                            attributes.push(("clocks", clock_vr.clone()));
                        }
                        match v.ty {
                            VarType::Enumeration(e) => attributes
                                .push(("declaredType", table.enumerations()[e].name.clone())),
                            _ => {
                                if let Some(unit) = v.unit {
                                    attributes.push(("declaredType", unit_type_name(&unit)));
                                }
                            }
                        }
                        if v.start.is_some() {
                            let starts = (var.first..var.first + var.len()).map(|k| {
                                let start = table.get(k).and_then(|e| e.start).unwrap_or(0.0);
                                match v.ty {
                                    VarType::Real => xml_double(start),
                                    VarType::Integer | VarType::Enumeration(_) => {
                                        (start as i32).to_string()
                                    }
                                }
                            });
                            attributes.push(("start", join(starts)));
                        }
                        let element = base_type(v);
                        let attributes: Vec<(&str, &str)> =
                            attributes.iter().map(|(k, v)| (*k, v.as_str())).collect();
                        let start = w
                            .create_element(element.as_str())
                            .with_attributes(attributes);
                        if var.dims.is_empty() {
                            start.write_empty()?;
                        } else {
                            start.write_inner_content(|w| {
                                for d in &var.dims {
                                    let d = d.to_string();
                                    w.create_element("Dimension")
                                        .with_attribute(("start", d.as_str()))
                                        .write_empty()?;
                                }
                                Ok(())
                            })?;
                        }
                    }
                    if let Some((vr, sample_period)) = clock {
                        let vr = vr.to_string();
                        let period = table.get(sample_period).and_then(|v| v.start).unwrap_or(0.0);
                        let interval = xml_double(period);
                        w.create_element("Clock")
                            .with_attributes([
                                ("name", "sample"),
                                ("valueReference", vr.as_str()),
                                (
                                    "description",
                                    "the controller's sample: ticks at startTime + k*intervalDecimal; the host sets x and x_ref, activates it in Event Mode and reads the sample's outputs",
                                ),
                                ("causality", "input"),
                                ("variability", "discrete"),
                                ("intervalVariability", "constant"),
                                ("intervalDecimal", interval.as_str()),
                            ])
                            .write_empty()?;
                    }
                    Ok(())
                })?;
        w.create_element("ModelStructure")
            .write_inner_content(|w| {
                let elements = |var: &fsmc_fmi_slave::fmi3::Variable3| {
                    (var.first..var.first + var.len()).map(|k| table.get(k).expect("in the table"))
                };
                let outputs: Vec<_> = view
                    .variables()
                    .iter()
                    .filter(|var| {
                        table.get(var.first).expect("in the table").causality == Causality::Output
                    })
                    .collect();
                for var in &outputs {
                    let on = merge(
                        &view,
                        elements(var).flat_map(|e| {
                            e.depends_on.iter().map(|&d| (d, DependencyKind::Dependent))
                        }),
                    );
                    let vrs: Vec<u32> = on.iter().map(|(vr, _)| *vr).collect();
                    unknown(w, "Output", &VALUE_REFERENCE, var.vr, &vrs, None)?;
                }
                // Outputs with initial = calculated/approx and calculated parameters.
                for var in view.variables() {
                    let v = table.get(var.first).expect("in the table");
                    if !is_initial_unknown(v, clocked(v.causality)) {
                        continue;
                    }
                    let on = merge(
                        &view,
                        elements(var).flat_map(|e| e.initial_depends_on.iter().copied()),
                    );
                    let (vrs, kinds): (Vec<u32>, Vec<_>) = on.into_iter().unzip();
                    unknown(
                        w,
                        "InitialUnknown",
                        &VALUE_REFERENCE,
                        var.vr,
                        &vrs,
                        Some(&kinds),
                    )?;
                }
                Ok(())
            })?;
        Ok(())
    })
}
