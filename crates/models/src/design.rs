//! The TOML design files of `fmu/` (and of users), and the checks every kind shares. Each
//! model's own section and checks live in its folder (`fsmc/design.rs`, ...); the list of
//! kinds is in `lib.rs`. The exporter writes the normalised file to `resources/design.toml`;
//! the FMU binary reads it back at instantiation.

use crate::{DesignFile, Kind};
use fsmc_fmi_slave::{FmiVersion, Model};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// What a model's design file gives the exporter and the FMU binary: implemented by each
/// model's design type (one `kind`).
pub trait ModelDesign {
    /// The model it builds.
    type Model: Model;
    /// The modelIdentifier when the design names none.
    const DEFAULT_IDENTIFIER: &'static str;
    /// The sections (TOML tables) this kind reads.
    const SECTIONS: &'static [&'static str];
    /// What documentation/index.html says about the model (HTML), before its variables, for
    /// an FMU of FMI `version` (it may name the version's functions).
    fn about(version: FmiVersion) -> String;

    fn model_identifier(&self) -> Option<&str>;
    fn description(&self) -> Option<&str>;
    fn experiment(&self) -> Option<&ExperimentSection>;
    /// The modelDescription's description when the design gives none.
    fn default_description(&self) -> String;
    /// The model's own checks, as `(field, reason)`.
    fn check(&self) -> Result<(), (String, String)>;
    /// Checks that need the `[experiment]` checked first.
    fn check_with_experiment(&self) -> Result<(), (String, String)> {
        Ok(())
    }
    /// Findings worth a warning that do not stop an export (printed by `fsmc export`).
    fn warnings(&self) -> Vec<String> {
        Vec::new()
    }
    /// The model this checked design describes.
    fn build(&self) -> Result<Self::Model, (String, String)>;
}

/// `<DefaultExperiment>`
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExperimentSection {
    #[serde(default)]
    pub start: f64,
    pub stop: f64,
    pub step: f64,
}

/// A design file that failed to load or check: says which file and which field.
#[derive(Clone, Debug, PartialEq)]
pub struct DesignFileError {
    pub file: String,
    pub field: String,
    pub reason: String,
}

impl std::fmt::Display for DesignFileError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.field.is_empty() {
            write!(f, "{}: {}", self.file, self.reason)
        } else {
            write!(f, "{}: {}: {}", self.file, self.field, self.reason)
        }
    }
}

impl std::error::Error for DesignFileError {}

/// The `kind` key alone (the rest is read by the kind's own type).
#[derive(Deserialize)]
struct KindKey {
    kind: Kind,
}

impl DesignFile {
    /// Reads and checks a design file.
    pub fn load(path: &Path) -> Result<DesignFile, DesignFileError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| DesignFileError {
            file: file.clone(),
            field: String::new(),
            reason: format!("cannot read: {e}"),
        })?;
        DesignFile::parse(&text, &file)
    }

    /// Parses and checks design text; `file` names it in errors.
    pub fn parse(text: &str, file: &str) -> Result<DesignFile, DesignFileError> {
        let error = |field: String, reason: String| DesignFileError {
            file: file.to_string(),
            field,
            reason,
        };
        let syntax =
            |e: toml::de::Error| error(String::new(), e.to_string().trim_end().to_string());
        let kind = toml::from_str::<KindKey>(text).map_err(syntax)?.kind;
        // A section of another kind is a mistake worth naming as such (before the kind's
        // own type refuses it as an unknown field).
        let table: toml::Table = text.parse().map_err(syntax)?;
        if let Some(section) = table
            .keys()
            .find(|key| Kind::is_section(key) && !kind.sections().contains(&key.as_str()))
        {
            return Err(error(
                format!("[{section}]"),
                format!("does not belong to a {} design", kind.name()),
            ));
        }
        let design = DesignFile::read(kind, text).map_err(syntax)?;
        design
            .check()
            .map_err(|(field, reason)| error(field, reason))?;
        Ok(design)
    }

    /// The normalised TOML that goes into `resources/design.toml`.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a design file serialises")
    }

    /// Which model this design is.
    pub fn kind(&self) -> Kind {
        each_design!(self, _d => Kind::of(self))
    }

    pub fn model_identifier(&self) -> String {
        each_design!(self, d => d.model_identifier().map_or_else(|| kind_default_identifier(d), str::to_string))
    }

    /// The modelDescription's description: the design's, else its kind's default.
    pub fn description(&self) -> String {
        each_design!(self, d => d.description().map_or_else(|| d.default_description(), str::to_string))
    }

    pub fn experiment(&self) -> Option<&ExperimentSection> {
        each_design!(self, d => d.experiment())
    }

    /// Findings worth a warning that do not stop an export (printed by `fsmc export`).
    pub fn warnings(&self) -> Vec<String> {
        each_design!(self, d => d.warnings())
    }

    /// What documentation/index.html says about the model.
    pub fn about(&self, version: FmiVersion) -> String {
        each_design!(self, d => about_of(d, version))
    }

    /// Every check of the design, the estimator's limit at its sample period included.
    fn check(&self) -> Result<(), (String, String)> {
        let id = self.model_identifier();
        if id.is_empty()
            || !id
                .chars()
                .next()
                .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
            || !id.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
        {
            return Err((
                "model_identifier".into(),
                format!(
                    "{:?} must be a C identifier (letters, digits, _): FMI 2.0 uses it as the prefix of the C functions of a source FMU and as the name of the binary",
                    shortened(&id)
                ),
            ));
        }
        if id.len() > MAX_MODEL_IDENTIFIER {
            return Err((
                "model_identifier".into(),
                format!(
                    "{:?} has {} characters, more than {MAX_MODEL_IDENTIFIER}: it names the files binaries/<platform>/<id>.so|.dll|.dylib and <id>.fmu, whose names must stay within 255 bytes, and whose full path within the 260 characters of Windows hosts that unpack FMUs into their temporary directory",
                    shortened(&id),
                    id.len()
                ),
            ));
        }
        if let Some(description) = each_design!(self, d => d.description()) {
            check_xml_text(description).map_err(|reason| ("description".to_string(), reason))?;
        }
        each_design!(self, d => d.check())?;
        if let Some(e) = self.experiment() {
            // Finite: they become the DefaultExperiment's xs:double attributes.
            let finite = e.start.is_finite() && e.stop.is_finite() && e.step.is_finite();
            if !(finite && e.step > 0.0 && e.stop > e.start) {
                return Err((
                    "experiment".into(),
                    "needs finite start < stop and a positive, finite step".into(),
                ));
            }
        }
        each_design!(self, d => d.check_with_experiment())
    }
}

fn kind_default_identifier<D: ModelDesign>(_: &D) -> String {
    D::DEFAULT_IDENTIFIER.to_string()
}

fn about_of<D: ModelDesign>(_: &D, version: FmiVersion) -> String {
    D::about(version)
}

/// The longest modelIdentifier accepted (see the message in [`DesignFile::check`]).
pub const MAX_MODEL_IDENTIFIER: usize = 64;

/// The first 40 characters of a long text, for messages.
fn shortened(text: &str) -> String {
    match text.char_indices().nth(40) {
        Some((at, _)) => format!("{}...", &text[..at]),
        None => text.to_string(),
    }
}

/// Refuses text an XML 1.0 document cannot carry (it goes into modelDescription.xml as an
/// attribute): control characters other than tab, line feed and carriage return, which are
/// not allowed even as character references, and U+FFFE/U+FFFF.
fn check_xml_text(text: &str) -> Result<(), String> {
    let bad = text.char_indices().find(|&(_, c)| {
        (c < ' ' && !matches!(c, '\t' | '\n' | '\r')) || matches!(c, '\u{FFFE}' | '\u{FFFF}')
    });
    match bad {
        None => Ok(()),
        Some((at, c)) => Err(format!(
            "contains the control character U+{:04X} at byte {at}, which XML 1.0 cannot carry (not even escaped): remove it",
            u32::from(c)
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fsmc_control::{BaselineGains, Design, Law};

    const FSMC: &str = r#"
kind = "fsmc"
[plant]
A = [[2.0, 0.0], [1.0, 0.0]]
B = [1.0, 0.0]
[controller]
C = [1.0, 1.0]
"#;

    #[test]
    fn defaults_are_the_paper_gains() {
        let d = DesignFile::parse(FSMC, "x.toml").unwrap();
        assert_eq!(
            d.as_fsmc().unwrap().controller_design().unwrap(),
            Design::paper_example()
        );
        // The normalised form round-trips.
        assert_eq!(DesignFile::parse(&d.to_toml(), "y").unwrap(), d);
    }

    #[test]
    fn law_and_baseline_gains() {
        let d = DesignFile::parse(FSMC, "x.toml").unwrap();
        assert_eq!(
            d.as_fsmc().unwrap().controller_law().unwrap(),
            (Law::Fsmc, BaselineGains::DEFAULT)
        );
        assert!(!d.to_toml().contains("law"), "{}", d.to_toml());
        let smc = FSMC.replace("C = [1.0, 1.0]", "C = [1.0, 1.0]\nlaw = \"smc\"\nphi = 0.1");
        let d = DesignFile::parse(&smc, "x.toml").unwrap();
        let (law, gains) = d.as_fsmc().unwrap().controller_law().unwrap();
        assert_eq!((law, gains.phi, gains.k), (Law::Smc, 0.1, 2.0));
        assert_eq!(DesignFile::parse(&d.to_toml(), "y").unwrap(), d);
        let bad = FSMC.replace("C = [1.0, 1.0]", "C = [1.0, 1.0]\nlaw = \"pid\"");
        assert_eq!(
            DesignFile::parse(&bad, "x").unwrap_err().field,
            "controller.law"
        );
        let bad = FSMC.replace("C = [1.0, 1.0]", "C = [1.0, 1.0]\nsta_L = 0.0");
        assert_eq!(
            DesignFile::parse(&bad, "x").unwrap_err().field,
            "controller.sta_L"
        );
    }

    #[test]
    fn sample_period_defaults_and_checks() {
        let with = |line: &str, experiment: &str| {
            let text = FSMC.replace("C = [1.0, 1.0]", &format!("C = [1.0, 1.0]\n{line}"));
            DesignFile::parse(&format!("{text}\n{experiment}"), "x.toml")
        };
        let step = |h: f64| format!("[experiment]\nstop = 10.0\nstep = {h}\n");
        // Neither given: 1 ms; only an experiment step: that step.
        assert_eq!(
            with("", "").unwrap().as_fsmc().unwrap().sample_period(),
            1e-3
        );
        assert_eq!(
            with("", &step(0.005))
                .unwrap()
                .as_fsmc()
                .unwrap()
                .sample_period(),
            0.005
        );
        // Given: the experiment's step (50 ms here) is the host's business.
        let d = with("sample_period = 0.002", &step(0.05)).unwrap();
        assert_eq!(d.as_fsmc().unwrap().sample_period(), 0.002);
        assert!(d.warnings().is_empty());
        assert_eq!(DesignFile::parse(&d.to_toml(), "y").unwrap(), d);
        // 20 ms: Ts*a = 2.048, refused naming every value; 15 ms: 1.536, a warning.
        let e = with("sample_period = 0.02", "").unwrap_err();
        assert_eq!(e.field, "controller.sample_period");
        assert!(
            e.reason.contains("0.02*(100 + 1*1.2/0.5) = 2.048 >= 2")
                && e.reason.contains("diverges"),
            "{e}"
        );
        let d = with("sample_period = 0.015", "").unwrap();
        let w = d.warnings();
        assert!(
            w.len() == 1 && w[0].contains("= 1.536 >= 1") && w[0].contains("oscillates"),
            "{w:?}"
        );
        // The baseline laws have no estimator.
        assert!(with("sample_period = 0.02\nlaw = \"smc\"", "").is_ok());
        for bad in ["-0.001", "nan", "inf"] {
            let e = with(&format!("sample_period = {bad}"), "").unwrap_err();
            assert_eq!(e.field, "controller.sample_period", "{bad}: {e}");
        }
        // 0: every communication step is one sample, so the experiment's step is checked.
        assert!(with("sample_period = 0.0", "").is_ok());
        let e = with("sample_period = 0.0", &step(0.05)).unwrap_err();
        assert_eq!(e.field, "experiment.step");
    }

    #[test]
    fn errors_name_file_and_field() {
        let bad = FSMC.replace("C = [1.0, 1.0]", "C = [0.0, 1.0]");
        let e = DesignFile::parse(&bad, "my.toml").unwrap_err();
        assert_eq!(e.file, "my.toml");
        assert_eq!(e.field, "controller.C");
        assert!(e.reason.contains("C*B"), "{e}");

        let bad = FSMC.replace("C = [1.0, 1.0]", "C = [1.0, 1.0]\nepsilon = -0.5");
        let e = DesignFile::parse(&bad, "my.toml").unwrap_err();
        assert_eq!(e.field, "controller.epsilon");

        let bad = FSMC.replace("B = [1.0, 0.0]", "B = [1.0]");
        let e = DesignFile::parse(&bad, "my.toml").unwrap_err();
        assert_eq!(e.field, "plant.B");

        let bad = FSMC.replace("kind = \"fsmc\"", "kind = \"pid\"");
        let e = DesignFile::parse(&bad, "my.toml").unwrap_err();
        assert!(
            e.to_string().starts_with("my.toml: ") && e.reason.contains("kind"),
            "{e}"
        );

        let bad = format!("{FSMC}\n[experiment]\nstop = inf\nstep = 0.001\n");
        let e = DesignFile::parse(&bad, "my.toml").unwrap_err();
        assert_eq!(e.field, "experiment");
        assert!(e.reason.contains("finite"), "{e}");

        let bad = format!("description = \"a\\u0001b\"\n{FSMC}");
        let e = DesignFile::parse(&bad, "my.toml").unwrap_err();
        assert_eq!(e.field, "description");
        assert!(e.reason.contains("U+0001 at byte 1"), "{e}");
        let fine = format!("description = \"tab\\tand\\nlines\"\n{FSMC}");
        DesignFile::parse(&fine, "my.toml").unwrap();

        let long = "M".repeat(300);
        let bad = format!("model_identifier = \"{long}\"\n{FSMC}");
        let e = DesignFile::parse(&bad, "my.toml").unwrap_err();
        assert_eq!(e.field, "model_identifier");
        assert!(
            e.reason.contains("300 characters, more than 64") && e.reason.len() < 500,
            "{e}"
        );
        let edge = format!("model_identifier = \"{}\"\n{FSMC}", "M".repeat(64));
        DesignFile::parse(&edge, "my.toml").unwrap();
        let bad = format!("model_identifier = \"a-b\"\n{FSMC}");
        let e = DesignFile::parse(&bad, "my.toml").unwrap_err();
        assert!(e.reason.contains("C identifier"), "{e}");

        let bad = format!("{FSMC}\n[experiment]\nstop = 10.0\nstep = 0.05\n");
        let e = DesignFile::parse(&bad, "my.toml").unwrap_err();
        assert_eq!(e.field, "experiment.step");
        assert!(e.reason.contains("diverges"), "{e}");
    }
}
