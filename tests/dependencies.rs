//! The ModelStructure of every FMU this project ships (`fmu/*.toml` and `fmu/examples/*.toml`):
//!
//! * every `<Outputs>` and `<InitialUnknowns>` entry has an explicit `dependencies` list
//!   (a missing one means "depends on every known", which makes hosts such as OMSimulator see
//!   algebraic loops that are not there);
//! * each list is right, checked numerically on a real instance: every known (each input, and
//!   for the InitialUnknowns each exact parameter, the `law` enumeration included) is
//!   perturbed in a fresh instance, for every `law`, and no unknown outside the list of that
//!   known may change; every listed dependency must change its unknown for some `law` (no
//!   list says more than the FMU does, so hosts keep the freedom to order calls);
//! * the connected systems FSMC + Plant and FSMC_Heading + RemusSteering have no algebraic loop
//!   in Initialization Mode or at a communication point, judged from the XML alone as a host
//!   does; the same check finds the loop when a plant's lists are left out.
//!
//! The XML is the exporter's (`model_description`, the function `fsmc export` writes into
//! the FMU) and is parsed here with quick-xml, independently of the project's master.

mod common;

use common::fmu::fmi2SetInteger;
use common::*;
use fsmc::export::model_description::{FmuInfo, model_description};
use fsmc::models::{DesignFile, build_model};
use fsmc_fmi_slave::{Causality, Initial, Model};
use quick_xml::events::Event;
use quick_xml::{Reader, XmlVersion};
use std::collections::{BTreeMap, BTreeSet};
use std::path::PathBuf;

/// `<Unknown>` entries of one list: value reference → the value references it depends on.
type Unknowns = BTreeMap<u32, BTreeSet<u32>>;

struct Structure {
    outputs: Unknowns,
    initial: Unknowns,
}

/// Parses `<ModelStructure>`; panics on an `<Unknown>` without `dependencies`.
fn structure(xml: &str, what: &str) -> Structure {
    let mut reader = Reader::from_str(xml);
    let (mut outputs, mut initial) = (Unknowns::new(), Unknowns::new());
    let mut list = "";
    loop {
        match reader.read_event().unwrap() {
            Event::Start(e) | Event::Empty(e) => match e.name().as_ref() {
                "Outputs" => list = "Outputs",
                "InitialUnknowns" => list = "InitialUnknowns",
                "Derivatives" => list = "Derivatives",
                "Unknown" => {
                    let attributes: BTreeMap<String, String> = e
                        .attributes()
                        .map(|a| {
                            let a = a.unwrap();
                            let value = a.normalized_value(XmlVersion::Implicit1_0).unwrap();
                            (a.key.as_ref().to_string(), value.into_owned())
                        })
                        .collect();
                    let attr = |name: &str| attributes.get(name).cloned();
                    let index: u32 = attr("index").unwrap().parse().unwrap();
                    let dependencies = attr("dependencies").unwrap_or_else(|| {
                        panic!("{what}: {list} Unknown index {index} has no dependencies attribute")
                    });
                    let vrs: BTreeSet<u32> = dependencies
                        .split_whitespace()
                        .map(|i| i.parse::<u32>().unwrap() - 1)
                        .collect();
                    if let Some(kinds) = attr("dependenciesKind") {
                        assert_eq!(kinds.split_whitespace().count(), vrs.len(), "{what}");
                    }
                    let target = match list {
                        "Outputs" => &mut outputs,
                        "InitialUnknowns" => &mut initial,
                        other => panic!("{what}: an Unknown in {other}"),
                    };
                    target.insert(index - 1, vrs);
                }
                _ => {}
            },
            Event::Eof => break,
            _ => {}
        }
    }
    Structure { outputs, initial }
}

/// Every design the project ships.
fn designs() -> Vec<(String, DesignFile)> {
    let mut out = Vec::new();
    for dir in ["fmu", "fmu/examples"] {
        let mut paths: Vec<PathBuf> = std::fs::read_dir(root().join(dir))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "toml"))
            .collect();
        paths.sort();
        for p in paths {
            let design = DesignFile::load(&p).unwrap();
            out.push((design.model_identifier(), design));
        }
    }
    assert_eq!(out.len(), 7, "the shipped designs and the two examples");
    out
}

fn xml_of(design: &DesignFile) -> String {
    let model = build_model(design).unwrap();
    let id = design.model_identifier();
    let info = FmuInfo {
        model_name: &id,
        model_identifier: &id,
        guid: "{test}",
        description: "",
        default_experiment: None,
    };
    model_description(&info, model.variables())
}

/// What a fresh instance is set up with before a perturbation.
#[derive(Clone, Copy)]
struct Base {
    /// The `law` enumeration's value, for a controller.
    law: Option<i32>,
}

const START: f64 = 0.5;

/// A value different from `v`, for perturbing a known (`law`: another item).
fn perturbed(name: &str, v: f64) -> f64 {
    if name == "law" {
        return (v as i32 % 4 + 1) as f64;
    }
    v + 1e-3 * v.abs().max(1.0)
}

/// The base inputs: distinct, non-zero values (zero inputs hide dependencies through
/// products), small enough that no law is at an actuator limit (where `u` stops depending on
/// the state).
fn base_inputs(fx: &Fixture) -> Vec<f64> {
    (0..fx.inputs.len())
        .map(|i| 3e-3 - 7e-4 * i as f64)
        .collect()
}

fn set_integer(inst: &mut Inst, vr: u32, value: i32) -> u32 {
    // SAFETY: a live instance, arrays of length 1.
    unsafe { fmi2SetInteger(inst.c, &vr, 1, &value) }
}

/// A fresh instance in Initialization Mode at `START` with the base and `change` (a known set
/// to a perturbed value) applied, returning its values of `unknowns`.
fn initial_values(fx: &Fixture, base: Base, change: Option<u32>, unknowns: &[u32]) -> Vec<f64> {
    let mut inst = fx.instantiate("dependencies");
    assert_eq!(inst.setup(START), OK);
    let start_values = fsmc_start_values(fx);
    if let (Some(law), Some(&vr)) = (base.law, fx.vr.get("law")) {
        assert_eq!(set_integer(&mut inst, vr, law), OK, "{}", inst.log_text());
    }
    let inputs = base_inputs(fx);
    let apply = |inst: &mut Inst, phase_inputs: bool| {
        if let Some(vr) = change {
            let is_input = fx.inputs.contains(&vr);
            if is_input != phase_inputs {
                return;
            }
            let name = &fx.names[vr as usize];
            let current = if is_input {
                inputs[fx.inputs.iter().position(|&i| i == vr).unwrap()]
            } else if name == "law" {
                base.law.unwrap() as f64
            } else {
                start_values[vr as usize]
            };
            let value = perturbed(name, current);
            let status = if name == "law" {
                set_integer(inst, vr, value as i32)
            } else {
                inst.set(&[vr], &[value])
            };
            assert_eq!(status, OK, "{}: {name}: {}", fx.id, inst.log_text());
        }
    };
    apply(&mut inst, false);
    assert_eq!(inst.enter(), OK);
    assert_eq!(inst.set(&fx.inputs, &inputs), OK);
    apply(&mut inst, true);
    let mut out = vec![0.0; unknowns.len()];
    assert_eq!(
        inst.get(unknowns, &mut out),
        OK,
        "{} with {:?} changed: {}",
        fx.id,
        change.map(|vr| &fx.names[vr as usize]),
        inst.log_text()
    );
    out
}

fn fsmc_start_values(fx: &Fixture) -> Vec<f64> {
    let design = DesignFile::parse(
        &std::fs::read_to_string(fx.resources.join("design.toml")).unwrap(),
        "design.toml",
    )
    .unwrap();
    build_model(&design).unwrap().variables().start_values()
}

/// The laws to try: every item of `law` for a controller, else the model as it is.
fn bases(fx: &Fixture) -> Vec<Base> {
    if fx.vr.contains_key("law") {
        (1..=4).map(|law| Base { law: Some(law) }).collect()
    } else {
        vec![Base { law: None }]
    }
}

/// Which `(unknown, known)` pairs change together when each known is perturbed, over all
/// bases, checked against `declared` (`unknown → knowns`) on the way.
fn observe(
    fx: &Fixture,
    what: &str,
    declared: &Unknowns,
    knowns: &[u32],
    values: impl Fn(Base, Option<u32>, &[u32]) -> Vec<f64>,
) -> BTreeSet<(u32, u32)> {
    let unknowns: Vec<u32> = declared.keys().copied().collect();
    let mut observed: BTreeSet<(u32, u32)> = BTreeSet::new();
    for base in bases(fx) {
        let reference = values(base, None, &unknowns);
        for &known in knowns {
            let changed = values(base, Some(known), &unknowns);
            for (k, &unknown) in unknowns.iter().enumerate() {
                if changed[k].to_bits() == reference[k].to_bits() {
                    continue;
                }
                assert!(
                    declared[&unknown].contains(&known),
                    "{}: {what}: {} changes when {} changes (law {:?}), but its dependencies are {:?}",
                    fx.id,
                    fx.names[unknown as usize],
                    fx.names[known as usize],
                    base.law,
                    declared[&unknown]
                        .iter()
                        .map(|&d| &fx.names[d as usize])
                        .collect::<Vec<_>>()
                );
                observed.insert((unknown, known));
            }
        }
    }
    observed
}

/// Every declared dependency was seen to act, except those `structural` says this design's
/// parameter values rule out (the list must hold for every value of the parameters).
fn assert_all_observed(
    fx: &Fixture,
    what: &str,
    declared: &Unknowns,
    observed: &BTreeSet<(u32, u32)>,
    structural: impl Fn(&str, &str) -> bool,
) {
    for (&unknown, knowns) in declared {
        for &known in knowns {
            let (u, k) = (&fx.names[unknown as usize], &fx.names[known as usize]);
            assert!(
                observed.contains(&(unknown, known)) || structural(u, k),
                "{}: {what}: {} lists {}, but no law makes it change with it",
                fx.id,
                fx.names[unknown as usize],
                fx.names[known as usize]
            );
        }
    }
}

#[test]
fn initial_unknowns_list_exactly_what_they_depend_on() {
    for (id, design) in designs() {
        let fx = Fixture::from_design(&id, &design);
        let s = structure(&xml_of(&design), &id);
        let model = build_model(&design).unwrap();
        let table = model.variables();
        // The standard's set of InitialUnknowns (fmpy validate checks it too): every output.
        let expected: BTreeSet<u32> = fx.outputs.iter().copied().collect();
        assert_eq!(
            s.initial.keys().copied().collect::<BTreeSet<_>>(),
            expected,
            "{id}"
        );
        // The knowns of Initialization Mode: inputs and exact parameters.
        let knowns: Vec<u32> = table
            .iter()
            .filter(|(_, v)| {
                v.causality == Causality::Input
                    || (v.causality == Causality::Parameter && v.initial == Some(Initial::Exact))
            })
            .map(|(vr, _)| vr)
            .collect();
        for deps in s.initial.values() {
            assert!(deps.iter().all(|d| knowns.contains(d)), "{id}: {deps:?}");
        }
        let observed = observe(
            &fx,
            "InitialUnknowns",
            &s.initial,
            &knowns,
            |base, change, u| initial_values(&fx, base, change, u),
        );
        assert_all_observed(&fx, "InitialUnknowns", &s.initial, &observed, |_, _| false);
    }
}

/// A fresh instance past initialization, stepped `steps` times by `h` from `START` with the
/// base inputs, then `change` (an input) perturbed; its values of `unknowns`.
fn step_values(
    fx: &Fixture,
    base: Base,
    (steps, h): (usize, f64),
    change: Option<u32>,
    unknowns: &[u32],
) -> Vec<f64> {
    let mut inst = fx.instantiate("outputs");
    assert_eq!(inst.setup(START), OK);
    if let (Some(law), Some(&vr)) = (base.law, fx.vr.get("law")) {
        assert_eq!(set_integer(&mut inst, vr, law), OK);
    }
    assert_eq!(inst.enter(), OK);
    assert_eq!(inst.exit(), OK, "{}", inst.log_text());
    let mut inputs = base_inputs(fx);
    for k in 0..steps {
        assert_eq!(inst.set(&fx.inputs, &inputs), OK);
        assert_eq!(
            inst.step(START + k as f64 * h, h),
            OK,
            "{}",
            inst.log_text()
        );
    }
    assert_eq!(inst.set(&fx.inputs, &inputs), OK);
    // The outputs are read once before the change, as a host does.
    let _ = inst.get_vec(unknowns);
    if let Some(vr) = change {
        let i = fx.inputs.iter().position(|&i| i == vr).unwrap();
        inputs[i] = perturbed("", inputs[i]);
        assert_eq!(inst.set(&fx.inputs, &inputs), OK);
    }
    inst.get_vec(unknowns)
}

#[test]
fn outputs_list_exactly_the_inputs_they_depend_on_at_a_communication_point() {
    for (id, design) in designs() {
        let fx = Fixture::from_design(&id, &design);
        let s = structure(&xml_of(&design), &id);
        let expected: BTreeSet<u32> = fx.outputs.iter().copied().collect();
        assert_eq!(
            s.outputs.keys().copied().collect::<BTreeSet<_>>(),
            expected,
            "{id}"
        );
        for deps in s.outputs.values() {
            assert!(deps.iter().all(|d| fx.inputs.contains(d)), "{id}: {deps:?}");
        }
        let period = fx
            .vr
            .get("sample_period")
            .map(|&vr| fsmc_start_values(&fx)[vr as usize]);
        // At the first sample instant and after three samples (where the estimator and the
        // baseline laws' rate have started), at a sample instant of the controller.
        let h = period.unwrap_or(1e-3);
        let mut observed = BTreeSet::new();
        for steps in [0, 3] {
            observed.extend(observe(
                &fx,
                "Outputs",
                &s.outputs,
                &fx.inputs,
                |base, change, u| step_values(&fx, base, (steps, h), change, u),
            ));
        }
        // The estimator sees the state only through z = C (x - x_ref): where this design's
        // C[j] is 0 (the heading autopilot has no sway term), d_hat does not react to x[j] at
        // the sample, but would for another C (a parameter).
        let start_values = fsmc_start_values(&fx);
        let c_is_zero = |input: &str| {
            let j = input.trim_end_matches(']').rsplit('[').next().unwrap_or("");
            fx.vr
                .get(&format!("C[{j}]"))
                .is_some_and(|&vr| start_values[vr as usize] == 0.0)
        };
        assert_all_observed(&fx, "Outputs", &s.outputs, &observed, |output, input| {
            output == "d_hat" && c_is_zero(input)
        });
        // Between two samples the controller's outputs hold: no input reaches them.
        if let Some(ts) = period {
            let unknowns: Vec<u32> = fx.outputs.clone();
            for base in bases(&fx) {
                for &input in &fx.inputs {
                    let reference = step_values(&fx, base, (3, ts / 2.0), None, &unknowns);
                    let changed = step_values(&fx, base, (3, ts / 2.0), Some(input), &unknowns);
                    assert_eq!(reference, changed, "{id}: between samples, {input}");
                }
            }
        }
    }
}

/// A connected system as a host sees it: the variables of each FMU and the edges that
/// make one value depend on another.
#[derive(Default)]
struct Graph {
    edges: BTreeMap<String, BTreeSet<String>>,
}

impl Graph {
    fn edge(&mut self, from: String, to: String) {
        self.edges.entry(from).or_default().insert(to);
    }

    /// A cycle, if there is one (depth-first search).
    fn cycle(&self) -> Option<Vec<String>> {
        fn visit<'a>(
            g: &'a Graph,
            node: &'a str,
            path: &mut Vec<&'a str>,
            done: &mut BTreeSet<&'a str>,
        ) -> Option<Vec<String>> {
            if let Some(at) = path.iter().position(|n| *n == node) {
                return Some(path[at..].iter().map(|s| s.to_string()).collect());
            }
            if done.contains(node) {
                return None;
            }
            path.push(node);
            for next in g.edges.get(node).into_iter().flatten() {
                if let Some(c) = visit(g, next, path, done) {
                    return Some(c);
                }
            }
            path.pop();
            done.insert(node);
            None
        }
        let mut done = BTreeSet::new();
        for node in self.edges.keys() {
            if let Some(c) = visit(self, node, &mut Vec::new(), &mut done) {
                return Some(c);
            }
        }
        None
    }
}

/// One participant: its name, the names of its variables, its ModelStructure.
struct Part {
    name: &'static str,
    names: Vec<String>,
    structure: Structure,
}

fn part(name: &'static str, design: &DesignFile) -> Part {
    let model = build_model(design).unwrap();
    Part {
        name,
        names: model
            .variables()
            .iter()
            .map(|(_, v)| v.name.clone())
            .collect(),
        structure: structure(&xml_of(design), name),
    }
}

/// The dependency graph of `parts` connected by `connections` ("A.out=B.in"), with the
/// intra-FMU edges of `<Outputs>` (at a communication point) or `<InitialUnknowns>`.
fn graph(parts: &[&Part], connections: &[&str], initialization: bool) -> Graph {
    let mut g = Graph::default();
    for p in parts {
        let lists = if initialization {
            &p.structure.initial
        } else {
            &p.structure.outputs
        };
        for (unknown, knowns) in lists {
            for known in knowns {
                g.edge(
                    format!("{}.{}", p.name, p.names[*known as usize]),
                    format!("{}.{}", p.name, p.names[*unknown as usize]),
                );
            }
        }
    }
    for c in connections {
        let (from, to) = c.split_once('=').unwrap();
        g.edge(from.to_string(), to.to_string());
    }
    g
}

fn shipped(id: &str) -> DesignFile {
    DesignFile::load(&root().join(format!("fmu/{id}.toml"))).unwrap()
}

#[test]
fn the_connected_loops_have_no_algebraic_loop() {
    let paper = [
        "Plant.x[1]=FSMC.x[1]",
        "Plant.x[2]=FSMC.x[2]",
        "FSMC.u=Plant.u",
    ];
    let heading = [
        "FSMC_Heading.u=RemusSteering.rudder",
        "RemusSteering.x[1]=FSMC_Heading.x[1]",
        "RemusSteering.x[2]=FSMC_Heading.x[2]",
        "RemusSteering.x[3]=FSMC_Heading.x[3]",
    ];
    let (fsmc, plant) = (
        part("FSMC", &shipped("FSMC")),
        part("Plant", &shipped("Plant")),
    );
    let (autopilot, vehicle) = (
        part("FSMC_Heading", &shipped("FSMC_Heading")),
        part("RemusSteering", &shipped("RemusSteering")),
    );
    for initialization in [true, false] {
        for (parts, connections) in [
            (vec![&fsmc, &plant], &paper[..]),
            (vec![&autopilot, &vehicle], &heading[..]),
        ] {
            let g = graph(&parts, connections, initialization);
            assert_eq!(
                g.cycle(),
                None,
                "an algebraic loop (initialization: {initialization})"
            );
        }
    }
    // The check finds the loop a host sees when a plant's lists are missing ("depends on
    // every known"): Plant.x[i] on Plant.u.
    let mut careless = part("Plant", &shipped("Plant"));
    let u = careless.names.iter().position(|n| n == "u").unwrap() as u32;
    for deps in careless.structure.outputs.values_mut() {
        deps.insert(u);
    }
    let cycle = graph(&[&fsmc, &careless], &paper, false).cycle().unwrap();
    assert!(cycle.contains(&"FSMC.u".to_string()), "{cycle:?}");
}
