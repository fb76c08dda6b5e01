//! `fmi2Status` and `fmi3Status`: the same codes 0 to 4; FMI 2.0 adds `fmi2Pending` (5) for
//! asynchronous steps, which FMI 3.0 removed.

use crate::FmiVersion;
use std::ffi::c_int;

/// The status a function returns. The discriminants are the C values of both versions
/// (`fmi2OK` = `fmi3OK` = 0 ...), so `status as c_int` (or `as c_uint`, the type GCC gives the
/// C enum) is what crosses the C boundary.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[repr(i32)]
pub enum Status {
    Ok = 0,
    Warning = 1,
    Discard = 2,
    Error = 3,
    Fatal = 4,
    /// FMI 2.0 only (`fmi2Pending`, asynchronous `fmi2DoStep`).
    Pending = 5,
}

impl Status {
    /// The C value.
    pub fn as_c(self) -> c_int {
        self as c_int
    }

    /// The status of a C value returned by a function of `version` (`None` for a value the
    /// version does not define, such as 5 from an FMI 3.0 function).
    pub fn from_c(value: c_int, version: FmiVersion) -> Option<Status> {
        let status = match value {
            0 => Status::Ok,
            1 => Status::Warning,
            2 => Status::Discard,
            3 => Status::Error,
            4 => Status::Fatal,
            5 if version == FmiVersion::V2 => Status::Pending,
            _ => return None,
        };
        Some(status)
    }

    /// The name in the standard's C headers: `fmi2OK`, `fmi3Error` ...
    pub fn name(self, version: FmiVersion) -> String {
        let suffix = match self {
            Status::Ok => "OK",
            Status::Warning => "Warning",
            Status::Discard => "Discard",
            Status::Error => "Error",
            Status::Fatal => "Fatal",
            Status::Pending => "Pending",
        };
        format!("{}{suffix}", version.prefix())
    }

    /// The name of any C value, for messages about what a host or an FMU returned
    /// (`fmi3Error`, or `unknown status 7`).
    pub fn describe(value: c_int, version: FmiVersion) -> String {
        match Status::from_c(value, version) {
            Some(status) => status.name(version),
            None => format!("unknown status {value}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_and_names() {
        for (code, status) in [
            (0, Status::Ok),
            (1, Status::Warning),
            (2, Status::Discard),
            (3, Status::Error),
            (4, Status::Fatal),
        ] {
            assert_eq!(status.as_c(), code);
            assert_eq!(Status::from_c(code, FmiVersion::V2), Some(status));
            assert_eq!(Status::from_c(code, FmiVersion::V3), Some(status));
        }
        assert_eq!(Status::from_c(5, FmiVersion::V2), Some(Status::Pending));
        assert_eq!(Status::from_c(5, FmiVersion::V3), None);
        assert_eq!(Status::Error.name(FmiVersion::V3), "fmi3Error");
        assert_eq!(Status::Ok.name(FmiVersion::V2), "fmi2OK");
        assert_eq!(Status::describe(9, FmiVersion::V2), "unknown status 9");
    }
}
