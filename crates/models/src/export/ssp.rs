//! An SSP 1.0 archive (System Structure and Parameterization) of connected FMUs:
//! `SystemStructure.ssd` (generated with quick-xml) and the FMUs under `resources/`.
//! Hosts that read SSP (fmpy's `simulate_ssp`, libcosim) then wire the FMUs themselves.

use super::write_zip;
use fsmc_fmi_slave::{Causality, VariableTable};
use quick_xml::Writer;
use quick_xml::events::{BytesDecl, Event};
use std::io;
use std::path::Path;

/// One FMU in the system.
pub struct SspComponent<'a> {
    /// Element name in the system (also the instance name hosts give it).
    pub name: &'a str,
    /// The `.fmu` to pack as `resources/<name>.fmu`.
    pub fmu: &'a Path,
    /// Its variables: inputs and outputs become connectors.
    pub table: &'a VariableTable,
}

/// `(start element, start connector, end element, end connector)`.
pub type SspConnection = (String, String, String, String);

/// Connects every output of one component to the input of the same name of another.
pub fn connect_by_name(components: &[SspComponent]) -> Vec<SspConnection> {
    let mut out = Vec::new();
    for from in components {
        for (_, v) in from.table.iter() {
            if v.causality != Causality::Output {
                continue;
            }
            for to in components.iter().filter(|c| c.name != from.name) {
                let matches = to
                    .table
                    .iter()
                    .any(|(_, w)| w.causality == Causality::Input && w.name == v.name);
                if matches {
                    out.push((
                        from.name.to_string(),
                        v.name.clone(),
                        to.name.to_string(),
                        v.name.clone(),
                    ));
                }
            }
        }
    }
    out
}

/// `SystemStructure.ssd` for `components` and `connections`.
pub fn system_structure(
    name: &str,
    components: &[SspComponent],
    connections: &[SspConnection],
    experiment: (f64, f64),
) -> String {
    write_ssd(name, components, connections, experiment).expect("writing XML into memory")
}

fn write_ssd(
    name: &str,
    components: &[SspComponent],
    connections: &[SspConnection],
    (start, stop): (f64, f64),
) -> io::Result<String> {
    let mut w = Writer::new_with_indent(Vec::new(), b' ', 2);
    w.write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)))?;
    let start = super::model_description::xml_double(start);
    let stop = super::model_description::xml_double(stop);
    w.create_element("ssd:SystemStructureDescription")
        .with_attributes([
            (
                "xmlns:ssc",
                "http://ssp-standard.org/SSP1/SystemStructureCommon",
            ),
            (
                "xmlns:ssd",
                "http://ssp-standard.org/SSP1/SystemStructureDescription",
            ),
            ("version", "1.0"),
            ("name", name),
        ])
        .write_inner_content(|w| {
            w.create_element("ssd:System")
                .with_attribute(("name", name))
                .write_inner_content(|w| {
                    w.create_element("ssd:Elements").write_inner_content(|w| {
                        for c in components {
                            let source = format!("resources/{}.fmu", c.name);
                            w.create_element("ssd:Component")
                                .with_attributes([
                                    ("name", c.name),
                                    ("type", "application/x-fmu-sharedlibrary"),
                                    ("source", source.as_str()),
                                ])
                                .write_inner_content(|w| connectors(w, c, connections))?;
                        }
                        Ok(())
                    })?;
                    w.create_element("ssd:Connections")
                        .write_inner_content(|w| {
                            for (se, sc, ee, ec) in connections {
                                w.create_element("ssd:Connection")
                                    .with_attributes([
                                        ("startElement", se.as_str()),
                                        ("startConnector", sc.as_str()),
                                        ("endElement", ee.as_str()),
                                        ("endConnector", ec.as_str()),
                                    ])
                                    .write_empty()?;
                            }
                            Ok(())
                        })?;
                    Ok(())
                })?;
            w.create_element("ssd:DefaultExperiment")
                .with_attributes([("startTime", start.as_str()), ("stopTime", stop.as_str())])
                .write_empty()?;
            Ok(())
        })?;
    let mut xml = String::from_utf8(w.into_inner()).expect("UTF-8");
    xml.push('\n');
    Ok(xml)
}

/// The connectors of one component: every output, and the inputs that a connection feeds.
///
/// An input connected to nothing is left out on purpose (SSP does not require a connector for
/// every FMU variable; the FMU keeps its start value in every host). fmpy 0.3 mis-wires a
/// declared but unconnected input: `get_connections` in `fmpy/ssp/ssd.py` (lines 688-710 in
/// 0.3.32) looks up the connection of every input connector with a `for ... break` loop that
/// has no "not found" branch, so the input gets the `start_p` left over from the previous
/// input, i.e. the source of another connection (Plant.d_ext would receive FSMC.u), or an
/// `UnboundLocalError` when no input came before it.
fn connectors<W: io::Write>(
    w: &mut Writer<W>,
    component: &SspComponent,
    connections: &[SspConnection],
) -> io::Result<()> {
    let connected = |input: &str| {
        connections
            .iter()
            .any(|(_, _, ee, ec)| ee == component.name && ec == input)
    };
    w.create_element("ssd:Connectors")
        .write_inner_content(|w| {
            for (_, v) in component.table.iter() {
                let kind = match v.causality {
                    Causality::Input if connected(&v.name) => "input",
                    Causality::Output => "output",
                    _ => continue,
                };
                w.create_element("ssd:Connector")
                    .with_attributes([("name", v.name.as_str()), ("kind", kind)])
                    .write_inner_content(|w| {
                        w.create_element("ssc:Real").write_empty()?;
                        Ok(())
                    })?;
            }
            Ok(())
        })?;
    Ok(())
}

/// Writes the `.ssp`: `SystemStructure.ssd` at the root, the FMUs under `resources/`.
pub fn export_ssp(
    name: &str,
    components: &[SspComponent],
    experiment: (f64, f64),
    out: &Path,
) -> Result<(), String> {
    let connections = connect_by_name(components);
    let ssd = system_structure(name, components, &connections, experiment);
    let mut files = Vec::new();
    for c in components {
        let bytes =
            std::fs::read(c.fmu).map_err(|e| format!("cannot read {}: {e}", c.fmu.display()))?;
        files.push((format!("resources/{}.fmu", c.name), bytes));
    }
    let mut entries: Vec<(&str, &[u8], u32)> = vec![("SystemStructure.ssd", ssd.as_bytes(), 0o644)];
    for (path, bytes) in &files {
        entries.push((path.as_str(), bytes.as_slice(), 0o644));
    }
    let result = fsmc_files::write_via_temporary(out, |partial| write_zip(partial, &entries));
    if let Err(e) = result {
        return Err(format!("cannot write {}: {e}", out.display()));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use fsmc_fmi_slave::Variable;

    #[test]
    fn connectors_and_connections_by_name() {
        let mut ctrl = VariableTable::new();
        ctrl.push(Variable::output("u", "", vec![]));
        ctrl.push(Variable::input("x[1]", 0.0, ""));
        ctrl.push(Variable::parameter("k", 1.0, ""));
        let mut plant = VariableTable::new();
        plant.push(Variable::input("u", 0.0, ""));
        plant.push(Variable::input("d_ext", 0.0, ""));
        plant.push(Variable::output("x[1]", "", vec![]));
        let p = Path::new("unused.fmu");
        let comps = [
            SspComponent {
                name: "FSMC",
                fmu: p,
                table: &ctrl,
            },
            SspComponent {
                name: "Plant",
                fmu: p,
                table: &plant,
            },
        ];
        let conns = connect_by_name(&comps);
        assert_eq!(
            conns,
            vec![
                ("FSMC".into(), "u".into(), "Plant".into(), "u".into()),
                ("Plant".into(), "x[1]".into(), "FSMC".into(), "x[1]".into()),
            ]
        );
        let xml = system_structure("Loop", &comps, &conns, (0.0, 10.0));
        assert!(xml.contains(r#"<ssd:Component name="FSMC" type="application/x-fmu-sharedlibrary" source="resources/FSMC.fmu">"#), "{xml}");
        assert!(
            xml.contains(r#"<ssd:Connector name="x[1]" kind="input">"#),
            "{xml}"
        );
        assert!(!xml.contains(r#"name="k""#), "parameters are no connectors");
        // An unconnected input is no connector (fmpy 0.3 would wire it to another source).
        assert!(!xml.contains(r#"name="d_ext""#), "{xml}");
        assert!(
            xml.contains(r#"<ssd:Connector name="u" kind="input">"#),
            "{xml}"
        );
        assert!(xml.contains(r#"<ssd:Connection startElement="Plant" startConnector="x[1]" endElement="FSMC" endConnector="x[1]"/>"#), "{xml}");
        assert!(
            xml.contains(r#"<ssd:DefaultExperiment startTime="0" stopTime="10"/>"#),
            "{xml}"
        );
    }
}
