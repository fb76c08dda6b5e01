//! The exporter: design file → `.fmu` (modelDescription.xml, binary, resources, documentation).

pub mod model_description;
pub mod model_description3;
pub mod platforms;
pub mod ssp;
mod xml_parts;

use crate::{DESIGN_RESOURCE, DesignFile, build_model, guid};
pub use fsmc_fmi_slave::fmi3::Form;
use fsmc_fmi_slave::variables::VarType;
use fsmc_fmi_slave::{Causality, FmiVersion, Instance, LogSink, Model, Status, VariableTable};
pub use model_description::FmuInfo;
use model_description::{model_description, xml_double};
use model_description3::model_description3;
pub use platforms::{Binaries, Platform, Requested};
use quick_xml::escape::escape;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
pub use xml_parts::enumeration_setter;
use zip::write::SimpleFileOptions;

/// The file name cargo gives the cdylib that goes into every FMU (on this machine: linux64).
pub const LIBRARY_FILE: &str = "libfsmc.so";

/// Where `fsmc export --platforms` looks for the binaries by default, relative to the working
/// directory: the cross build's `<folder>/<library file>` tree (see [`Binaries::from_dir`]).
pub const CROSS_BINARIES_DIR: &str = "target/cross/binaries";

/// What an export wrote.
#[derive(Debug, Clone)]
pub struct Exported {
    pub path: PathBuf,
    pub model_identifier: String,
    pub guid: String,
    pub variables: usize,
    /// What the trial run of the FMU's first step logged as warnings (the FMU will warn
    /// so at run time too).
    pub warnings: Vec<String>,
    /// The platforms it carries binaries for.
    pub platforms: Vec<Platform>,
    /// The FMI version of its modelDescription.xml (for 3.0, `guid` is the instantiation
    /// token and the binaries are in the 3.0 folders, [`Platform::folders3`]).
    pub fmi_version: fsmc_fmi_slave::FmiVersion,
}

/// The designs in `fmu/` that `export` ships, by file stem (= modelIdentifier).
pub const SHIPPED: [&str; 5] = [
    "FSMC",
    "Plant",
    "RemusSteering",
    "FSMC_Heading",
    "FSMC_Heading_Integral",
];

/// Exports every shipped design from `design_dir` into `out_dir` as `<id>.fmu`, and the
/// FSMC + Plant closed loop as `ClosedLoop.ssp` (wired by name, for SSP hosts), with the
/// linux64 binary `library`.
pub fn export_shipped(
    library: &Path,
    design_dir: &Path,
    out_dir: &Path,
) -> Result<Shipped, String> {
    export_shipped_with(&Binaries::linux64(library), design_dir, out_dir)
}

/// [`export_shipped`] with a binary for each of several platforms.
pub fn export_shipped_with(
    binaries: &Binaries,
    design_dir: &Path,
    out_dir: &Path,
) -> Result<Shipped, String> {
    // Everything is checked and assembled before the first file is written: a design or a
    // binary that fails leaves the output directory as it was.
    let mut designs = Vec::new();
    let mut prepared = Vec::new();
    for name in SHIPPED {
        let design = DesignFile::load(&design_dir.join(format!("{name}.toml")))
            .map_err(|e| e.to_string())?;
        let out = out_dir.join(format!("{}.fmu", design.model_identifier()));
        prepared.push(prepare_fmu(&design, binaries, &out)?);
        designs.push(design);
    }
    for design in &designs {
        for (form, dir) in [
            (Form::Arrays, fmi3_dir(out_dir)),
            (Form::Scalars, fmi3_scalar_dir(out_dir)),
        ] {
            let out = dir.join(format!("{}.fmu", design.model_identifier()));
            prepared.push(prepare_fmu3(design, binaries, form, &out)?);
        }
    }
    // The clocked flavour of the controller whose design is the paper's example.
    let fsmc = designs
        .iter()
        .find(|d| d.model_identifier() == "FSMC")
        .expect("FSMC is shipped");
    let out = fmi3_clocked_dir(out_dir).join("FSMC.fmu");
    prepared.push(prepare_fmu3(fsmc, binaries, Form::Clocked, &out)?);
    let pair: Vec<&DesignFile> = designs
        .iter()
        .filter(|d| ["FSMC", "Plant"].contains(&d.model_identifier().as_str()))
        .collect();
    let models = pair
        .iter()
        .map(|d| build_model(d))
        .collect::<Result<Vec<_>, _>>()?;
    let mut fmus = Vec::new();
    let mut fmi3 = Vec::new();
    for fmu in prepared {
        let exported = fmu.write()?;
        match exported.fmi_version {
            FmiVersion::V2 => fmus.push(exported),
            FmiVersion::V3 => fmi3.push(exported),
        }
    }
    // The SSP packs the FSMC and Plant FMUs just written.
    let components: Vec<_> = pair
        .iter()
        .zip(&models)
        .map(|(d, m)| {
            let e = fmus
                .iter()
                .find(|e| e.model_identifier == d.model_identifier())
                .expect("written above");
            ssp::SspComponent {
                name: &e.model_identifier,
                fmu: &e.path,
                table: m.variables(),
            }
        })
        .collect();
    let experiment = pair[0]
        .experiment()
        .map_or((0.0, 10.0), |e| (e.start, e.stop));
    let ssp_path = out_dir.join("ClosedLoop.ssp");
    ssp::export_ssp("ClosedLoop", &components, experiment, &ssp_path)?;
    Ok(Shipped {
        fmus,
        ssp: ssp_path,
        fmi3,
    })
}

/// What [`export_shipped`] wrote.
#[derive(Debug, Clone)]
pub struct Shipped {
    pub fmus: Vec<Exported>,
    /// `ClosedLoop.ssp`: FSMC and Plant connected by name.
    pub ssp: PathBuf,
    /// The same designs as FMI 3.0 FMUs: arrays in [`fmi3_dir`], scalars in
    /// [`fmi3_scalar_dir`].
    pub fmi3: Vec<Exported>,
}

/// Where the FMI 3.0 FMUs of an export into `out_dir` go: `<out_dir>/fmi3`.
pub fn fmi3_dir(out_dir: &Path) -> PathBuf {
    out_dir.join("fmi3")
}

/// The FMI 3.0 controller with its sample as an input clock: `<out_dir>/fmi3/clocked`.
pub fn fmi3_clocked_dir(out_dir: &Path) -> PathBuf {
    fmi3_dir(out_dir).join("clocked")
}

/// The FMI 3.0 FMUs in the scalar form (`x[1]`, `x[2]` ... for hosts without arrays):
/// `<out_dir>/fmi3/scalar`.
pub fn fmi3_scalar_dir(out_dir: &Path) -> PathBuf {
    fmi3_dir(out_dir).join("scalar")
}

/// `<fmu_dir>/<name>.fmu` for a shipped design, exported from `<design_dir>/<name>.toml` first
/// if it does not exist yet. Returns the path and whether it was exported now.
pub fn ensure_shipped(
    name: &str,
    library: Option<&Path>,
    design_dir: &Path,
    fmu_dir: &Path,
) -> Result<(PathBuf, bool), String> {
    let path = fmu_dir.join(format!("{name}.fmu"));
    if path.exists() {
        return Ok((path, false));
    }
    let library = match library {
        Some(l) => l.to_path_buf(),
        None => find_library()?,
    };
    let design =
        DesignFile::load(&design_dir.join(format!("{name}.toml"))).map_err(|e| e.to_string())?;
    export_fmu(&design, &library, &path)?;
    Ok((path, true))
}

/// Finds the FMU binary: `$FSMC_LIBRARY`, else `libfsmc.so` beside the running executable
/// (or one level up, where test binaries in `deps/` find it).
pub fn find_library() -> Result<PathBuf, String> {
    if let Some(p) = std::env::var_os("FSMC_LIBRARY") {
        let p = PathBuf::from(p);
        return if p.is_file() {
            Ok(p)
        } else {
            Err(format!("FSMC_LIBRARY={} is not a file", p.display()))
        };
    }
    let exe = std::env::current_exe().map_err(|e| format!("cannot locate the executable: {e}"))?;
    let mut dir = exe.parent();
    for _ in 0..2 {
        if let Some(d) = dir {
            let candidate = d.join(LIBRARY_FILE);
            if candidate.is_file() {
                return Ok(candidate);
            }
            dir = d.parent();
        }
    }
    Err(format!(
        "{LIBRARY_FILE} not found beside {}: build it with `cargo build --release` or set FSMC_LIBRARY",
        exe.display()
    ))
}

/// The functions every FMI 2.0 Co-Simulation binary exports (the common and the
/// Co-Simulation functions of `fmi2Functions.h`), whether the FMU supports them or not.
pub const FMI2_CS_FUNCTIONS: [&str; 34] = [
    "fmi2GetTypesPlatform",
    "fmi2GetVersion",
    "fmi2SetDebugLogging",
    "fmi2Instantiate",
    "fmi2FreeInstance",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2Terminate",
    "fmi2Reset",
    "fmi2GetReal",
    "fmi2GetInteger",
    "fmi2GetBoolean",
    "fmi2GetString",
    "fmi2SetReal",
    "fmi2SetInteger",
    "fmi2SetBoolean",
    "fmi2SetString",
    "fmi2GetFMUstate",
    "fmi2SetFMUstate",
    "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize",
    "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative",
    "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives",
    "fmi2DoStep",
    "fmi2CancelStep",
    "fmi2GetStatus",
    "fmi2GetRealStatus",
    "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus",
    "fmi2GetStringStatus",
];

/// Refuses a `binaries/linux64` binary that hosts could not load: it must be a 64-bit
/// x86-64 ELF shared object that exports every function of [`FMI2_CS_FUNCTIONS`].
pub fn check_library(path: &Path, bytes: &[u8]) -> Result<(), String> {
    check_elf_library(
        path,
        bytes,
        object::Architecture::X86_64,
        "binaries/linux64 needs a 64-bit x86-64 ELF shared object exporting the FMI 2.0 functions (the libfsmc.so of `cargo build --release`)",
    )
}

/// [`check_library`] for the ELF of any architecture: `needs` says what the folder needs, in
/// the message of a refusal.
pub(crate) fn check_elf_library(
    path: &Path,
    bytes: &[u8],
    architecture: object::Architecture,
    needs: &str,
) -> Result<(), String> {
    use object::{BinaryFormat, Object, ObjectKind, ObjectSymbol};
    let refuse = |why: String| Err(format!("the FMU binary {} {why}: {needs}", path.display()));
    let file = match object::File::parse(bytes) {
        Ok(file) => file,
        Err(e) => return refuse(format!("is not an object file ({e})")),
    };
    if file.format() != BinaryFormat::Elf {
        return refuse(format!("is a {:?} file, not ELF", file.format()));
    }
    // A position-independent executable is ELF "dynamic" too, but has a program interpreter.
    if file.kind() != ObjectKind::Dynamic || file.section_by_name(".interp").is_some() {
        return refuse(format!(
            "is an ELF {} file, not a shared object",
            if file.kind() == ObjectKind::Dynamic {
                "executable".to_string()
            } else {
                format!("{:?}", file.kind()).to_lowercase()
            }
        ));
    }
    if file.architecture() != architecture || !file.is_64() {
        return refuse(format!("is built for {:?}", file.architecture()));
    }
    let exported: std::collections::HashSet<&str> = file
        .dynamic_symbols()
        .filter(|s| s.is_definition() && s.is_global())
        .filter_map(|s| s.name().ok())
        .collect();
    let missing: Vec<&str> = FMI2_CS_FUNCTIONS
        .iter()
        .copied()
        .filter(|f| !exported.contains(f))
        .collect();
    if !missing.is_empty() {
        return refuse(format!(
            "does not export {} of the {} FMI 2.0 Co-Simulation functions ({})",
            missing.len(),
            FMI2_CS_FUNCTIONS.len(),
            missing.join(", ")
        ));
    }
    Ok(())
}

/// Collects what an instance logs, for the trial run.
struct Collected(Arc<Mutex<Vec<(Status, String)>>>);

impl LogSink for Collected {
    fn log(&mut self, status: Status, _category: &'static str, message: &str) {
        if status != Status::Ok {
            self.0
                .lock()
                .unwrap_or_else(|poisoned| poisoned.into_inner())
                .push((status, message.to_string()));
        }
    }
}

/// Runs the model exactly as the FMU binary will at the start of its DefaultExperiment
/// (`start`, `stop`, `step`), twice: with the start values, and with the inputs away from any
/// set point (see [`Inputs`]). Each run is fmi2SetupExperiment, fmi2EnterInitializationMode,
/// fmi2ExitInitializationMode (the model's own parameter and design checks), fmi2GetReal of
/// every output, one fmi2DoStep of `step` (its step checks: the controller's sample period,
/// the plant's substep budget, outputs that leave the finite range), fmi2GetReal again. An
/// FMU that fails there would fail at every run, so the export is refused with the FMU's own
/// message. Returns the warnings it logged.
fn trial_run(design: &DesignFile, experiment: (f64, f64, f64)) -> Result<Vec<String>, String> {
    let warnings = trial_step(design, experiment, Inputs::Start)?;
    trial_step(design, experiment, Inputs::Distinct)?;
    Ok(warnings)
}

/// The inputs of a trial step.
#[derive(Clone, Copy, PartialEq)]
enum Inputs {
    /// Their start values (for a controller: at its set point).
    Start,
    /// 1, 2, 3, ... in value-reference order: of size 1 and all different, so a controller's
    /// state differs from its reference. An FMU whose outputs overflow there overflows at
    /// any state that is not tiny.
    Distinct,
}

fn trial_step(
    design: &DesignFile,
    (start, stop, step): (f64, f64, f64),
    inputs: Inputs,
) -> Result<Vec<String>, String> {
    let model = build_model(design)?;
    let real = |causality: Causality| -> Vec<u32> {
        model
            .variables()
            .iter()
            .filter(|(_, v)| v.causality == causality && v.ty == VarType::Real)
            .map(|(vr, _)| vr)
            .collect()
    };
    let outputs = real(Causality::Output);
    let input_vrs = real(Causality::Input);
    let log = Arc::new(Mutex::new(Vec::new()));
    let mut instance = Instance::new(
        "export check",
        model,
        Box::new(Collected(log.clone())),
        false,
    );
    let logged = |worse_than: Status| -> Vec<String> {
        log.lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
            .iter()
            .filter(|(s, _)| *s > worse_than)
            .map(|(_, m)| m.clone())
            .collect()
    };
    let with = match inputs {
        Inputs::Start => "start values".to_string(),
        Inputs::Distinct => format!(
            "inputs 1 to {} in value-reference order, the other start values",
            input_vrs.len()
        ),
    };
    let check = |what: &str, status: Status| -> Result<(), String> {
        if status <= Status::Warning {
            return Ok(());
        }
        let messages = logged(Status::Warning);
        Err(format!(
            "the FMU would fail at every run: {what} ({with}, DefaultExperiment t = {start}, step {step}) returns {status:?}: {}",
            if messages.is_empty() {
                "no message".to_string()
            } else {
                messages.join("; ")
            }
        ))
    };
    let mut values = vec![0.0; outputs.len()];
    check(
        "fmi2SetupExperiment",
        instance.setup_experiment(None, start, Some(stop)),
    )?;
    check(
        "fmi2EnterInitializationMode",
        instance.enter_initialization_mode(),
    )?;
    check(
        "fmi2ExitInitializationMode",
        instance.exit_initialization_mode(),
    )?;
    if inputs == Inputs::Distinct && !input_vrs.is_empty() {
        let distinct: Vec<f64> = (1..=input_vrs.len()).map(|k| k as f64).collect();
        check(
            "fmi2SetReal of the inputs",
            instance.set_real(&input_vrs, &distinct),
        )?;
    }
    check(
        "fmi2GetReal of the outputs after initialization",
        instance.get_real(&outputs, &mut values),
    )?;
    check("fmi2DoStep", instance.do_step(start, step))?;
    check(
        "fmi2GetReal of the outputs after the first step",
        instance.get_real(&outputs, &mut values),
    )?;
    Ok(logged(Status::Ok))
}

/// Writes the `.fmu` for a checked design with the linux64 binary `library`. Nothing is
/// written unless every part is ready and the FMU passes its own checks for its
/// DefaultExperiment ([`trial_run`]); the archive is assembled in a temporary file and renamed
/// into place.
pub fn export_fmu(design: &DesignFile, library: &Path, out: &Path) -> Result<Exported, String> {
    export_fmu_with(design, &Binaries::linux64(library), out)
}

/// [`export_fmu`] with a binary for each of several platforms: one modelDescription.xml and
/// one set of resources, `binaries/<folder>/<modelIdentifier>.<extension>` per platform that
/// FMI 2.0 has a folder for (the others, aarch64 Linux, go into FMI 3.0 FMUs only).
pub fn export_fmu_with(
    design: &DesignFile,
    binaries: &Binaries,
    out: &Path,
) -> Result<Exported, String> {
    prepare_fmu(design, binaries, out)?.write()
}

/// An FMU checked and assembled in memory ([`prepare_fmu`], [`prepare_fmu3`]), not written
/// yet: an export of several FMUs prepares them all first, so that a bad input fails the
/// export before any file is written.
pub struct PreparedFmu {
    xml: String,
    html: String,
    binaries: Vec<PackedBinary>,
    design_toml: String,
    exported: Exported,
}

impl PreparedFmu {
    /// Writes the archive (through a temporary file renamed into place).
    pub fn write(self) -> Result<Exported, String> {
        write_archive(
            &self.xml,
            &self.html,
            &self.binaries,
            &[(DESIGN_RESOURCE, self.design_toml.as_bytes())],
            &self.exported.path,
        )?;
        Ok(self.exported)
    }
}

/// Everything [`export_fmu_with`] checks and assembles, without writing.
pub fn prepare_fmu(
    design: &DesignFile,
    binaries: &Binaries,
    out: &Path,
) -> Result<PreparedFmu, String> {
    check_binaries_are_not(binaries, out)?;
    let binaries = &binaries.fmi2()?;
    let model = build_model(design)?;
    let table = model.variables();
    let design_toml = design.to_toml();
    let guid = guid(&design_toml, table);
    let id = design.model_identifier();
    let description = design.description();
    let experiment = design
        .experiment()
        .map(|e| (e.start, e.stop, e.step))
        .or(Some((0.0, 10.0, 1e-3)));
    let info = FmuInfo {
        model_name: &id,
        model_identifier: &id,
        guid: &guid,
        description: &description,
        default_experiment: experiment,
    };
    let packed = read_binaries(binaries, &id)?;
    let warnings = trial_run(design, experiment.expect("a default experiment"))?;
    let xml = model_description(&info, table);
    let platforms: Vec<Platform> = packed.iter().map(|(platform, _, _)| *platform).collect();
    let html = documentation(&info, &design.about(FmiVersion::V2), table, &platforms);
    Ok(PreparedFmu {
        xml,
        html,
        binaries: packed,
        exported: Exported {
            path: out.to_path_buf(),
            model_identifier: id,
            guid,
            variables: table.len(),
            warnings,
            platforms,
            fmi_version: FmiVersion::V2,
        },
        design_toml,
    })
}

/// Writes the FMI 3.0 `.fmu` of a checked design: the same model, resources and binary as
/// [`export_fmu_with`], the FMI 3.0 modelDescription.xml ([`Form`]: arrays or scalars) and the
/// binaries in the 3.0 folders (`binaries/x86_64-linux/<id>.so` ...).
pub fn export_fmu3_with(
    design: &DesignFile,
    binaries: &Binaries,
    form: Form,
    out: &Path,
) -> Result<Exported, String> {
    prepare_fmu3(design, binaries, form, out)?.write()
}

/// Everything [`export_fmu3_with`] checks and assembles, without writing.
pub fn prepare_fmu3(
    design: &DesignFile,
    binaries: &Binaries,
    form: Form,
    out: &Path,
) -> Result<PreparedFmu, String> {
    check_binaries_are_not(binaries, out)?;
    let model = build_model(design)?;
    let table = model.variables();
    if form == Form::Clocked {
        let period = table
            .sample_period()
            .and_then(|vr| table.get(vr))
            .and_then(|v| v.start);
        match period {
            None => {
                return Err(format!(
                    "{}: the clocked form needs a model with a sample period of its own (the FSMC controllers); this one has none",
                    design.model_identifier()
                ));
            }
            Some(ts) if ts <= 0.0 => {
                return Err(format!(
                    "{}: sample_period = {ts:e}: the clocked form needs a positive sample period (it becomes the clock's interval)",
                    design.model_identifier()
                ));
            }
            Some(_) => {}
        }
    }
    let design_toml = design.to_toml();
    let guid = guid(&design_toml, table);
    let token = fsmc_fmi_slave::fmi3::instantiation_token(&guid, form);
    let id = design.model_identifier();
    let description = design.description();
    let experiment = design
        .experiment()
        .map(|e| (e.start, e.stop, e.step))
        .or(Some((0.0, 10.0, 1e-3)));
    let info = FmuInfo {
        model_name: &id,
        model_identifier: &id,
        guid: &token,
        description: &description,
        default_experiment: experiment,
    };
    let packed = read_binaries(binaries, &id)?;
    for (platform, _, bytes) in &packed {
        let (_, library) = binaries
            .iter()
            .find(|(p, _)| p == platform)
            .expect("packed from binaries");
        platforms::check_exports(library, bytes, FmiVersion::V3)?;
    }
    let mut packed3 = Vec::new();
    for (platform, _, bytes) in &packed {
        for folder in platform.folders3() {
            let name = format!("binaries/{folder}/{id}.{}", platform.extension());
            packed3.push((*platform, name, bytes.clone()));
        }
    }
    let warnings = trial_run(design, experiment.expect("a default experiment"))?;
    let xml = model_description3(&info, table, form);
    let platforms: Vec<Platform> = packed.iter().map(|(p, _, _)| *p).collect();
    let folders: Vec<&str> = platforms
        .iter()
        .flat_map(|p| p.folders3().iter().copied())
        .collect();
    let version_line = format!(
        "FMI 3.0 Co-Simulation ({}), binaries for {}, instantiation token <code>{token}</code>",
        match form {
            Form::Arrays => "vectors and matrices as arrays",
            Form::Scalars => "every element a scalar variable",
            Form::Clocked => "the sample as an input clock, in Event Mode",
        },
        folders.join(", ")
    );
    let html = documentation_page(
        &info,
        &design.about(FmiVersion::V3),
        table,
        FmiVersion::V3,
        &version_line,
    );
    Ok(PreparedFmu {
        xml,
        html,
        binaries: packed3,
        exported: Exported {
            path: out.to_path_buf(),
            model_identifier: id,
            guid: token,
            variables: table.len(),
            warnings,
            platforms,
            fmi_version: FmiVersion::V3,
        },
        design_toml,
    })
}

/// A binary read for packing: its platform, its name in the archive
/// (`binaries/<folder>/<id>.<extension>`) and its bytes.
pub type PackedBinary = (Platform, String, Vec<u8>);

/// The binaries of an FMU, read and checked, one per platform of `binaries`, each named by
/// [`Platform::folder`] (the FMI 2.0 folder; the FMI 3.0 export renames them).
pub fn read_binaries(binaries: &Binaries, id: &str) -> Result<Vec<PackedBinary>, String> {
    let mut packed = Vec::new();
    for (platform, library) in binaries.iter() {
        let bytes = std::fs::read(library)
            .map_err(|e| format!("cannot read the FMU binary {}: {e}", library.display()))?;
        platform.check_binary(library, &bytes)?;
        let name = format!(
            "binaries/{}/{id}.{}",
            platform.folder(),
            platform.extension()
        );
        packed.push((platform, name, bytes));
    }
    Ok(packed)
}

/// Writes the FMU `out` of any [`Model`]'s variable table: modelDescription.xml from `table`
/// and `info`, the binaries ([`read_binaries`]), `resources/<name>` for each of `resources`,
/// and documentation/index.html (`about`, an HTML paragraph, then the table of variables).
/// The archive is assembled in a temporary file and renamed into place. Returns the
/// platforms packed.
pub fn write_fmu(
    info: &FmuInfo,
    table: &VariableTable,
    about: &str,
    binaries: &[PackedBinary],
    resources: &[(&str, &[u8])],
    out: &Path,
) -> Result<Vec<Platform>, String> {
    let xml = model_description(info, table);
    let platforms: Vec<Platform> = binaries.iter().map(|(platform, _, _)| *platform).collect();
    let html = documentation(info, about, table, &platforms);
    write_archive(&xml, &html, binaries, resources, out)?;
    Ok(platforms)
}

/// The archive of an FMU: modelDescription.xml, the binaries, `resources/<name>` for each of
/// `resources`, documentation/index.html; assembled in a temporary file and renamed into
/// place.
fn write_archive(
    xml: &str,
    html: &str,
    binaries: &[PackedBinary],
    resources: &[(&str, &[u8])],
    out: &Path,
) -> Result<(), String> {
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    }
    let resource_names: Vec<String> = resources
        .iter()
        .map(|(name, _)| format!("resources/{name}"))
        .collect();
    let mut entries: Vec<(&str, &[u8], u32)> =
        vec![("modelDescription.xml", xml.as_bytes(), 0o644)];
    for (_, name, bytes) in binaries {
        entries.push((name, bytes, 0o755));
    }
    for (name, (_, bytes)) in resource_names.iter().zip(resources) {
        entries.push((name, bytes, 0o644));
    }
    entries.push(("documentation/index.html", html.as_bytes(), 0o644));
    let result = fsmc_files::write_via_temporary(out, |partial| write_zip(partial, &entries));
    if let Err(e) = result {
        return Err(format!("cannot write {}: {e}", out.display()));
    }
    Ok(())
}

/// [`read_binaries`] and [`write_fmu`], after checking that `out` is none of the binaries:
/// the exporter of a user's own [`Model`] (whose binary invokes
/// `fsmc_fmi_slave::export_fmu!`).
pub fn export_model(
    info: &FmuInfo,
    table: &VariableTable,
    about: &str,
    binaries: &Binaries,
    resources: &[(&str, &[u8])],
    out: &Path,
) -> Result<Vec<Platform>, String> {
    check_binaries_are_not(binaries, out)?;
    let packed = read_binaries(&binaries.fmi2()?, info.model_identifier)?;
    write_fmu(info, table, about, &packed, resources, out)
}

/// Refuses an output path that is one of the input binaries.
fn check_binaries_are_not(binaries: &Binaries, out: &Path) -> Result<(), String> {
    let roles: Vec<String> = binaries
        .iter()
        .map(|(p, _)| format!("the {} FMU binary", p.folder()))
        .collect();
    let inputs: Vec<fsmc_files::Role> = binaries
        .iter()
        .zip(&roles)
        .map(|((_, path), role)| fsmc_files::Role::new(role, path))
        .collect();
    fsmc_files::check_outputs(&inputs, &[fsmc_files::Role::new("the FMU", out)])
}

fn write_zip(path: &Path, entries: &[(&str, &[u8], u32)]) -> std::io::Result<()> {
    let file = std::fs::File::create(path)?;
    let mut zip = zip::ZipWriter::new(file);
    for (name, bytes, mode) in entries {
        let options = SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated)
            .unix_permissions(*mode);
        zip.start_file(*name, options)
            .map_err(std::io::Error::other)?;
        zip.write_all(bytes)?;
    }
    zip.finish().map_err(std::io::Error::other)?;
    Ok(())
}

/// `documentation/index.html`: what the FMU is and a table of its variables.
fn documentation(
    info: &FmuInfo,
    about: &str,
    table: &VariableTable,
    platforms: &[Platform],
) -> String {
    let version_line = format!(
        "FMI 2.0 Co-Simulation, binaries for {}, GUID <code>{}</code>",
        platforms
            .iter()
            .map(|p| p.folder())
            .collect::<Vec<_>>()
            .join(", "),
        info.guid
    );
    documentation_page(info, about, table, FmiVersion::V2, &version_line)
}

/// The page of [`documentation`], with the line that says what the FMU is (version,
/// binaries, GUID or token).
fn documentation_page(
    info: &FmuInfo,
    about: &str,
    table: &VariableTable,
    version: FmiVersion,
    version_line: &str,
) -> String {
    let mut rows = String::new();
    for (vr, v) in table.iter() {
        rows.push_str(&format!(
            "<tr><td><code>{}</code></td><td>{vr}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
            escape(v.name.as_str()),
            v.causality.as_str(),
            v.variability.as_str(),
            v.start.map(xml_double).unwrap_or_default(),
            escape(v.unit.map_or("", |u| u.name)),
            escape(xml_parts::description(v, version).as_ref()),
        ));
    }
    format!(
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>{name}</title>\
        <style>body{{font-family:sans-serif;max-width:60em;margin:auto}}table{{border-collapse:collapse}}\
        td,th{{border:1px solid #ccc;padding:2px 6px;text-align:left}}</style></head><body>\n\
        <h1>{name}</h1>\n<p>{description}</p>\n{about}\n\
        <p>{version_line}, generated by fsmc {version}. \
        The design this FMU was built from is in <code>resources/{DESIGN_RESOURCE}</code>.</p>\n\
        <h2>Variables</h2>\n<table><tr><th>name</th><th>value reference</th><th>causality</th><th>variability</th>\
        <th>start</th><th>unit</th><th>description</th></tr>\n{rows}</table>\n</body></html>\n",
        name = escape(info.model_name),
        description = escape(info.description),
        version = env!("CARGO_PKG_VERSION"),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use fsmc_control::Law;
    use std::io::Read;

    fn shipped_design(name: &str) -> DesignFile {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fmu");
        DesignFile::load(&dir.join(format!("{name}.toml"))).unwrap()
    }

    /// The smallest win64 and darwin64 binaries the checks accept (headers and export tables
    /// of both versions' functions), each followed by its folder's name (linux64's check
    /// parses a real ELF file: tests/export_checks.rs).
    fn fake_binaries(dir: &Path) -> Binaries {
        fake_binaries_exporting(dir, &platforms::fake::fmi_functions())
    }

    fn fake_binaries_exporting(dir: &Path, names: &[&str]) -> Binaries {
        use platforms::fake;
        let pe = fake::pe(0x8664, 0x2022, names);
        let mach_o = fake::mach_o(0x0100_0007, 6, names);
        let platforms = [Platform::Win64, Platform::Darwin64];
        for (platform, mut bytes) in platforms.into_iter().zip([pe, mach_o]) {
            bytes.extend(platform.folder().as_bytes());
            let sub = dir.join(platform.folder());
            std::fs::create_dir_all(&sub).unwrap();
            std::fs::write(sub.join(platform.library_file()), bytes).unwrap();
        }
        Binaries::from_dir(dir, &platforms).unwrap()
    }

    /// Binaries with the FMI 2.0 functions only: an FMI 2.0 FMU takes them, the FMI 3.0
    /// export refuses them and writes nothing.
    #[test]
    fn an_fmi3_fmu_needs_the_fmi3_functions_on_every_platform() {
        let dir = temp_dir("fmi3-exports");
        let fmi2_only = platforms::required_functions(FmiVersion::V2);
        let binaries = fake_binaries_exporting(&dir.join("binaries"), fmi2_only);
        export_fmu_with(&shipped_design("FSMC"), &binaries, &dir.join("FSMC.fmu")).unwrap();
        let out = dir.join("FSMC3.fmu");
        let e =
            export_fmu3_with(&shipped_design("FSMC"), &binaries, Form::Arrays, &out).unwrap_err();
        assert!(
            e.contains("win64/fsmc.dll does not export 75 of the 75 FMI 3.0 functions"),
            "{e}"
        );
        assert!(!out.exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    fn temp_dir(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("fsmc-export-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn one_description_and_a_binary_per_platform() {
        let dir = temp_dir("platforms");
        let binaries = fake_binaries(&dir.join("binaries"));
        let out = dir.join("FSMC.fmu");
        let exported = export_fmu_with(&shipped_design("FSMC"), &binaries, &out).unwrap();
        assert_eq!(exported.platforms, [Platform::Win64, Platform::Darwin64]);
        let mut zip = zip::ZipArchive::new(std::fs::File::open(&out).unwrap()).unwrap();
        let names: Vec<String> = (0..zip.len())
            .map(|i| zip.by_index(i).unwrap().name().unwrap().to_string())
            .collect();
        for (platform, library) in binaries.iter() {
            let entry = format!(
                "binaries/{}/FSMC.{}",
                platform.folder(),
                platform.extension()
            );
            let mut packed = Vec::new();
            zip.by_name(&entry)
                .unwrap_or_else(|_| panic!("no {entry} in {names:?}"))
                .read_to_end(&mut packed)
                .unwrap();
            assert_eq!(packed, std::fs::read(library).unwrap(), "{entry}");
        }
        let binaries_entries = names.iter().filter(|n| n.starts_with("binaries/")).count();
        assert_eq!(binaries_entries, 2, "{names:?}");
        assert_eq!(
            names
                .iter()
                .filter(|n| *n == "modelDescription.xml")
                .count(),
            1
        );
        let mut html = String::new();
        zip.by_name("documentation/index.html")
            .unwrap()
            .read_to_string(&mut html)
            .unwrap();
        assert!(html.contains("binaries for win64, darwin64"), "{html}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn an_fmi2_fmu_leaves_the_aarch64_linux_binary_out() {
        let dir = temp_dir("fmi2-aarch64");
        let bins = dir.join("binaries");
        fake_binaries(&bins);
        // Not an ELF file: an FMI 2.0 export must not even read it.
        std::fs::create_dir_all(bins.join("aarch64-linux")).unwrap();
        std::fs::write(bins.join("aarch64-linux/libfsmc.so"), b"not read").unwrap();
        let binaries = Binaries::from_dir(
            &bins,
            &[Platform::Win64, Platform::Darwin64, Platform::Aarch64Linux],
        )
        .unwrap();
        let out = dir.join("FSMC.fmu");
        let exported = export_fmu_with(&shipped_design("FSMC"), &binaries, &out).unwrap();
        assert_eq!(exported.platforms, [Platform::Win64, Platform::Darwin64]);
        let mut zip = zip::ZipArchive::new(std::fs::File::open(&out).unwrap()).unwrap();
        let binaries_entries: Vec<String> = (0..zip.len())
            .map(|i| zip.by_index(i).unwrap().name().unwrap().to_string())
            .filter(|n| n.starts_with("binaries/"))
            .collect();
        assert_eq!(binaries_entries.len(), 2, "{binaries_entries:?}");
        // With nothing else left, the FMI 2.0 export is refused and writes nothing.
        let only = Binaries::from_dir(&bins, &[Platform::Aarch64Linux]).unwrap();
        let out = dir.join("Only.fmu");
        let e = export_fmu_with(&shipped_design("FSMC"), &only, &out).unwrap_err();
        assert!(e.contains("no binary for the FMI 2.0 FMUs"), "{e}");
        assert!(!out.exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_binary_in_the_wrong_folder_writes_nothing() {
        let dir = temp_dir("wrong-folder");
        let bins = dir.join("binaries");
        fake_binaries(&bins);
        // The DLL where the dylib should be.
        std::fs::copy(
            bins.join("win64/fsmc.dll"),
            bins.join("darwin64/libfsmc.dylib"),
        )
        .unwrap();
        let binaries = Binaries::from_dir(&bins, &[Platform::Win64, Platform::Darwin64]).unwrap();
        let out = dir.join("FSMC.fmu");
        let e = export_fmu_with(&shipped_design("FSMC"), &binaries, &out).unwrap_err();
        assert!(
            e.contains("libfsmc.dylib is not a darwin64 binary") && e.contains("Mach-O"),
            "{e}"
        );
        assert!(!out.exists() && !out.with_extension("fmu.partial").exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// The XML and the documentation of the FSMC in both versions, from one design.
    fn fsmc_texts() -> [(FmiVersion, String, String); 2] {
        let design = shipped_design("FSMC");
        let model = build_model(&design).unwrap();
        let table = model.variables();
        let info = FmuInfo {
            model_name: "FSMC",
            model_identifier: "FSMC",
            guid: "{g}",
            description: "d",
            default_experiment: None,
        };
        let about2 = design.about(FmiVersion::V2);
        let about3 = design.about(FmiVersion::V3);
        [
            (
                FmiVersion::V2,
                model_description(&info, table),
                documentation(&info, &about2, table, &[Platform::Linux64]),
            ),
            (
                FmiVersion::V3,
                model_description3(&info, table, Form::Arrays),
                documentation_page(&info, &about3, table, FmiVersion::V3, "v"),
            ),
        ]
    }

    #[test]
    fn each_version_names_its_own_functions() {
        for (version, xml, html) in fsmc_texts() {
            let (own, other, setter) = match version {
                FmiVersion::V2 => ("fmi2", "fmi3", "fmi2SetInteger"),
                FmiVersion::V3 => ("fmi3", "fmi2", "fmi3SetInt64"),
            };
            let law = xml
                .lines()
                .find(|l| l.contains("name=\"law\""))
                .expect("a law parameter");
            assert!(
                law.contains(&format!("implicit_super_twisting = 6 ({setter})")),
                "{law}"
            );
            for text in [&xml, &html] {
                assert!(!text.contains(other), "{version:?}: {other} in {text}");
            }
            for function in ["ExitInitializationMode", "DoStep", "OK", "Error"] {
                assert!(
                    html.contains(&format!("{own}{function}")),
                    "{version:?} {function}"
                );
            }
            assert!(html.contains(&format!("chosen with {setter}")), "{html}");
        }
    }

    #[test]
    fn every_law_is_named_where_the_laws_are_listed() {
        for (version, xml, html) in fsmc_texts() {
            let u = xml
                .lines()
                .find(|l| l.contains("name=\"u\""))
                .expect("the output u");
            for law in Law::ALL {
                assert!(u.contains(law.name()), "{version:?}: {law} not in {u}");
                let item = format!("<code>{}</code> ({}", law.name(), law.value());
                assert!(html.contains(&item), "{version:?}: {item} not in the page");
            }
        }
    }

    #[test]
    fn the_set_point_array_keeps_its_whole_description() {
        let [_, (_, xml, _)] = fsmc_texts();
        assert!(
            xml.contains(
                "name=\"x_ref\" valueReference=\"6\" description=\"set point of the plant state; the law acts on x - x_ref\""
            ),
            "{xml}"
        );
    }

    /// An enumeration that gains an item changes the GUID (a host may now set that value).
    #[test]
    fn the_guid_covers_the_enumeration_items() {
        use fsmc_fmi_slave::Variable;
        use fsmc_fmi_slave::variables::EnumerationType;
        let table_with = |items: usize| {
            let mut t = VariableTable::new();
            let e = t.declare_enumeration(EnumerationType {
                name: "Law".into(),
                description: "laws".into(),
                items: (1..=items as i32)
                    .map(|v| (format!("law{v}"), v, String::new()))
                    .collect(),
            });
            t.push(Variable::enumeration_parameter("law", e, 1, "the law"));
            t
        };
        assert_eq!(guid("d", &table_with(2)), guid("d", &table_with(2)));
        assert_ne!(guid("d", &table_with(2)), guid("d", &table_with(3)));
    }
}
