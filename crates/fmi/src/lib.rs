//! The words of the FMI standard that the slave layer (`fsmc-fmi-slave`), the exporter and the
//! master all use, defined once: status codes, the attributes of a variable, the base types,
//! the platform folders of both versions. Nothing here knows a model or touches a pointer.
#![forbid(unsafe_code)]

mod attributes;
mod platform;
mod status;
mod types;

pub use attributes::{Causality, DependencyKind, Initial, UnknownName, Variability};
pub use platform::{Arch, Os, binary_folder};
pub use status::Status;
pub use types::{BaseType2, BaseType3};

/// The two versions of the standard this project speaks.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum FmiVersion {
    V2,
    V3,
}

impl FmiVersion {
    /// The `fmiVersion` attribute of modelDescription.xml (and `fmi2GetVersion` /
    /// `fmi3GetVersion`).
    pub fn as_str(self) -> &'static str {
        match self {
            FmiVersion::V2 => "2.0",
            FmiVersion::V3 => "3.0",
        }
    }

    /// The prefix of the C functions: `fmi2` or `fmi3`.
    pub fn prefix(self) -> &'static str {
        match self {
            FmiVersion::V2 => "fmi2",
            FmiVersion::V3 => "fmi3",
        }
    }

    /// The version of an `fmiVersion` attribute: `2.0`, `3.0`, `3.0.1`, `3.0-rc.1` ...
    pub fn from_attribute(value: &str) -> Option<FmiVersion> {
        let major = value.split(['.', '-']).next()?;
        let rest = &value[major.len()..];
        if !rest.starts_with('.') {
            return None;
        }
        match major {
            "2" => Some(FmiVersion::V2),
            "3" => Some(FmiVersion::V3),
            _ => None,
        }
    }
}

impl std::str::FromStr for FmiVersion {
    type Err = UnknownName;
    /// `2`, `2.0`, `3`, `3.0` (what a user writes on the command line or in a design file).
    fn from_str(s: &str) -> Result<FmiVersion, UnknownName> {
        match s.trim() {
            "2" | "2.0" => Ok(FmiVersion::V2),
            "3" | "3.0" => Ok(FmiVersion::V3),
            other => Err(UnknownName::new(
                "FMI version",
                other,
                &["2", "2.0", "3", "3.0"],
            )),
        }
    }
}

impl std::fmt::Display for FmiVersion {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn versions() {
        assert_eq!("3".parse::<FmiVersion>().unwrap(), FmiVersion::V3);
        assert_eq!("2.0".parse::<FmiVersion>().unwrap(), FmiVersion::V2);
        let e = "4".parse::<FmiVersion>().unwrap_err().to_string();
        assert!(e.contains("\"4\"") && e.contains("3.0"), "{e}");
        assert_eq!(FmiVersion::from_attribute("3.0.1"), Some(FmiVersion::V3));
        assert_eq!(FmiVersion::from_attribute("3.0-rc.1"), Some(FmiVersion::V3));
        assert_eq!(FmiVersion::from_attribute("2.0"), Some(FmiVersion::V2));
        assert_eq!(FmiVersion::from_attribute("30"), None);
        assert_eq!(FmiVersion::from_attribute("1.0"), None);
    }
}
