//! The FMUs this project ships: each design file kind becomes a [`Model`] with its variable
//! table. The FMU binary is the same for all of them; `resources/design.toml` says which
//! model an instance is, and the GUID ties that file to the modelDescription.xml.

pub mod design_file;
pub mod fsmc;
pub mod plant;
pub mod remus;

pub use design_file::{DesignFile, DesignFileError, Kind};

use crate::fmi2::{Log, Model, Step, VariableTable};
use std::path::Path;

/// Where the design sits inside an FMU.
pub const DESIGN_RESOURCE: &str = "design.toml";

/// The GUID of an FMU: a name-based UUID of the crate version and the exact bytes of its
/// `resources/design.toml`, so a modelDescription.xml and a design (or a binary of another
/// version) that do not belong together are refused at instantiation.
pub fn guid(design_toml: &str, table: &VariableTable) -> String {
    let namespace = uuid::Uuid::NAMESPACE_URL;
    let mut name = format!("fsmc-fmu/{}/{}\n", env!("CARGO_PKG_VERSION"), design_toml);
    // The variable layout the binary will run: a binary whose table differs from the one the
    // modelDescription.xml was written from must not accept that XML's value references.
    for (vr, v) in table.iter() {
        name.push_str(&format!(
            "{vr} {} {:?} {} {}\n",
            v.name,
            v.ty,
            v.causality.as_str(),
            v.variability.as_str()
        ));
    }
    format!("{{{}}}", uuid::Uuid::new_v5(&namespace, name.as_bytes()))
}

/// The GUID an FMU exported from this design text gets (parses and builds the model).
pub fn design_guid(design_toml: &str) -> Result<String, String> {
    let design = DesignFile::parse(design_toml, DESIGN_RESOURCE).map_err(|e| e.to_string())?;
    Ok(guid(design_toml, build_model(&design)?.variables()))
}

/// One of the shipped models. An enum rather than `Box<dyn Model>`: the FMI layer is generic
/// over its model, so a `match` replaces the virtual calls and the models' `calculate` and
/// `do_step` inline into `fmi2GetReal` and `fmi2DoStep` (the per-sample cost, benchmark (2)
/// of docs/performance.md).
pub enum AnyModel {
    Fsmc(fsmc::FsmcModel),
    Plant(plant::PlantModel),
    Remus(remus::RemusModel),
}

/// `$call` on whichever model `$self` holds.
macro_rules! each_model {
    ($self:expr, $m:ident => $call:expr) => {
        match $self {
            AnyModel::Fsmc($m) => $call,
            AnyModel::Plant($m) => $call,
            AnyModel::Remus($m) => $call,
        }
    };
}

impl Model for AnyModel {
    fn variables(&self) -> &VariableTable {
        each_model!(self, m => m.variables())
    }
    fn configure(&mut self, values: &[f64], log: &mut dyn Log) -> Result<(), String> {
        each_model!(self, m => m.configure(values, log))
    }
    #[inline]
    fn calculate(&mut self, time: f64, values: &mut [f64]) {
        each_model!(self, m => m.calculate(time, values))
    }
    fn calculate_initial(&mut self, time: f64, values: &mut [f64]) {
        each_model!(self, m => m.calculate_initial(time, values))
    }
    fn save_state(&self, out: &mut Vec<f64>) {
        each_model!(self, m => m.save_state(out))
    }
    fn restore_state(&mut self, state: &[f64]) -> Result<(), String> {
        each_model!(self, m => m.restore_state(state))
    }
    #[inline]
    fn do_step(
        &mut self,
        step: Step,
        values: &[f64],
        calculated: bool,
        log: &mut dyn Log,
    ) -> Result<(), String> {
        each_model!(self, m => m.do_step(step, values, calculated, log))
    }
}

/// The model a checked design file describes.
pub fn build_model(design: &DesignFile) -> Result<AnyModel, String> {
    let err = |(field, reason): (String, String)| format!("{field}: {reason}");
    match design.kind {
        Kind::Fsmc => {
            let d = design.controller_design().map_err(err)?;
            let (law, gains) = design.controller_law().map_err(err)?;
            let limits = design.controller_limits().map_err(err)?;
            let sample_period = design.sample_period();
            let predictor = design.controller_predictor().map_err(err)?;
            Ok(AnyModel::Fsmc(
                fsmc::FsmcModel::with_options(&d, law, &gains, limits, sample_period)
                    .with_predictor(predictor)
                    .with_integral(design.controller_integral().map_err(err)?),
            ))
        }
        Kind::Plant => {
            let p = design.linear_plant().map_err(err)?;
            Ok(AnyModel::Plant(plant::PlantModel::new(&p)))
        }
        Kind::Remus => {
            let p = design.remus_parameters().map_err(err)?;
            Ok(AnyModel::Remus(remus::RemusModel::new(&p)))
        }
    }
}

/// The [`crate::fmi2::ModelFactory`] of the FMU binary.
pub fn create_model(guid_from_host: &str, resources: Option<&Path>) -> Result<AnyModel, String> {
    let dir = resources.ok_or_else(|| {
        format!("fmuResourceLocation is NULL: this FMU reads its design from resources/{DESIGN_RESOURCE}")
    })?;
    let path = dir.join(DESIGN_RESOURCE);
    let text = std::fs::read_to_string(&path)
        .map_err(|e| format!("cannot read the design {}: {e}", path.display()))?;
    let design =
        DesignFile::parse(&text, &path.display().to_string()).map_err(|e| e.to_string())?;
    let model = build_model(&design)?;
    let expected = guid(&text, model.variables());
    if guid_from_host != expected {
        return Err(format!(
            "GUID mismatch: the host passed {guid_from_host}, but {} and this binary give {expected} (modelDescription.xml, resources and binary do not belong together)",
            path.display()
        ));
    }
    Ok(model)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn resources_with(text: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!(
            "fsmc-models-{}-{:x}",
            std::process::id(),
            text.len() ^ text.as_ptr() as usize
        ));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join(DESIGN_RESOURCE), text).unwrap();
        dir
    }

    fn shipped(name: &str) -> String {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("fmu")
            .join(name);
        DesignFile::load(&path).unwrap().to_toml()
    }

    #[test]
    fn instantiates_with_the_matching_guid_only() {
        let text = shipped("FSMC.toml");
        let dir = resources_with(&text);
        let model = create_model(&design_guid(&text).unwrap(), Some(&dir)).unwrap();
        // 4 outputs, 2 + 2 inputs, 4 + 2 + 2 matrix entries, 7 FSMC gains, `law`, the
        // 4 baseline-law gains, the 2 actuator limits and the sample period.
        assert_eq!(model.variables().len(), 31);
        assert!(model.variables().by_name("x_ref[2]").is_some());
        let e = create_model("{00000000-0000-0000-0000-000000000000}", Some(&dir))
            .err()
            .unwrap();
        assert!(e.contains("GUID mismatch"), "{e}");
        // A design edited after export no longer matches the GUID in modelDescription.xml.
        let edited = text.replace("delta = 16.08", "delta = 20.0");
        assert_ne!(edited, text);
        std::fs::write(dir.join(DESIGN_RESOURCE), &edited).unwrap();
        assert!(create_model(&design_guid(&text).unwrap(), Some(&dir)).is_err());
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn missing_or_malformed_resources_are_reported() {
        let e = create_model("{x}", None).err().unwrap();
        assert!(e.contains("fmuResourceLocation is NULL"), "{e}");
        let e = create_model("{x}", Some(std::path::Path::new("/nonexistent/resources")))
            .err()
            .unwrap();
        assert!(e.contains("cannot read the design"), "{e}");
        let broken = "kind = \"fsmc\"\n[plant]\nA = [[1.0]]\n";
        let dir = resources_with(broken);
        let e = create_model("{x}", Some(&dir)).err().unwrap();
        assert!(e.contains("design.toml") && e.contains("B"), "{e}");
        std::fs::remove_dir_all(dir).unwrap();
    }

    /// The shipped plants at their own communication steps use a tiny part of the work one
    /// fmi2DoStep may take (the budget is for hostile steps, not for these).
    #[test]
    fn shipped_steps_are_far_inside_the_work_budget() {
        use crate::control::plant::WORK_BUDGET;
        use crate::control::remus::SteeringPlant;
        let plant = DesignFile::load(
            &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fmu/Plant.toml"),
        )
        .unwrap();
        let h = plant.experiment.as_ref().unwrap().step;
        let p = plant.linear_plant().unwrap();
        let work = p.substeps(h).unwrap() as f64 * p.substep_flops();
        assert!(work < 1e-4 * WORK_BUDGET, "Plant: {work:e}");
        let remus = DesignFile::load(
            &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fmu/RemusSteering.toml"),
        )
        .unwrap();
        let h = remus.experiment.as_ref().unwrap().step;
        let r = SteeringPlant::new(remus.remus_parameters().unwrap()).unwrap();
        let work = ((h / r.substep_length()).ceil() + 1.0) * SteeringPlant::SUBSTEP_FLOPS;
        assert!(work < 1e-4 * WORK_BUDGET, "RemusSteering: {work:e}");
    }

    #[test]
    fn guid_is_stable_and_content_addressed() {
        let t = VariableTable::new();
        assert_eq!(guid("a", &t), guid("a", &t));
        assert_ne!(guid("a", &t), guid("b", &t));
        assert!(guid("a", &t).starts_with('{') && guid("a", &t).len() == 38);
        // The same design with another variable layout (another binary) gets another GUID.
        let mut other = VariableTable::new();
        other.push(crate::fmi2::Variable::input("x", 0.0, ""));
        assert_ne!(guid("a", &t), guid("a", &other));
    }
}
