//! The one error type of the master. Every message names the file involved (the FMU or the
//! modelDescription source), and the FMI function or the variable that failed.

use std::fmt;
use std::path::PathBuf;

use fsmc_fmi::{FmiVersion, Status};

/// Everything that can go wrong while importing an FMU or running a co-simulation.
#[derive(Debug)]
pub enum MasterError {
    /// A file system operation failed.
    Io {
        /// The file or directory the operation was about.
        path: PathBuf,
        /// What was being done, e.g. "reading" or "creating the extraction directory".
        action: String,
        /// The underlying error.
        error: std::io::Error,
    },
    /// The FMU is not a readable zip archive.
    Zip {
        /// The FMU file.
        fmu: PathBuf,
        /// What the zip reader said.
        message: String,
    },
    /// A zip entry would be written outside the extraction directory, is a symbolic link, or is
    /// otherwise refused.
    UnsafeEntry {
        /// The FMU file.
        fmu: PathBuf,
        /// The entry name as stored in the archive.
        entry: String,
        /// Why it is refused.
        reason: String,
    },
    /// modelDescription.xml is not well-formed or not a valid FMI 2.0 model description.
    ModelDescription {
        /// The source the XML came from (a file path or a description of it).
        source: String,
        /// 1-based line number of the offending markup.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// The shared library could not be loaded or a symbol is missing.
    Library {
        /// The FMU file.
        fmu: PathBuf,
        /// What failed, including the library path or the symbol name.
        message: String,
    },
    /// `fmi2Instantiate` (`fmi3InstantiateCoSimulation`) returned NULL.
    Instantiate {
        /// The FMU file.
        fmu: PathBuf,
        /// The instance name.
        instance: String,
        /// The function that returned NULL.
        function: &'static str,
        /// The FMU's log messages so far (the most recent ones are quoted in the message).
        log: Vec<String>,
    },
    /// An FMI function returned a status other than fmi2OK or fmi2Warning (fmi3OK,
    /// fmi3Warning).
    Fmi {
        /// The FMU file.
        fmu: PathBuf,
        /// The instance name.
        instance: String,
        /// The FMI function, e.g. "fmi2DoStep".
        function: &'static str,
        /// The raw `fmi2Status` (`fmi3Status`) value (2 = Discard, 3 = Error, ...).
        status: i32,
        /// Extra context, e.g. " at t=1.234" (starts with a space or is empty).
        context: String,
        /// The FMU's log messages so far (the most recent ones are quoted in the message).
        log: Vec<String>,
    },
    /// An FMI 3.0 FMU asked for what the master does not do (Event Mode, stopping the run,
    /// an early return) or reported a step it did not take.
    Unsupported {
        /// The FMU file.
        fmu: PathBuf,
        /// The instance name.
        instance: String,
        /// The FMI function whose result says so, e.g. "fmi3DoStep".
        function: &'static str,
        /// What the FMU asked for or reported, and why the run cannot go on.
        message: String,
    },
    /// A variable is unknown, has the wrong type or causality, or is used inconsistently.
    Variable {
        /// Where: the FMU file or the participant.
        origin: String,
        /// The variable name (or value reference when no name is known).
        variable: String,
        /// What is wrong.
        message: String,
    },
    /// A connection specification or a connection is invalid.
    Connection {
        /// The connection as given.
        spec: String,
        /// What is wrong.
        message: String,
    },
    /// An FMU handed out NaN or an infinity (with the master's default policy, an error).
    NonFinite {
        /// The FMU file.
        fmu: PathBuf,
        /// The instance name.
        instance: String,
        /// The output variable.
        variable: String,
        /// The communication point at which it was read.
        time: f64,
        /// The value read.
        value: f64,
    },
    /// The run was stopped by a signal (SIGINT, SIGTERM or SIGHUP) before this
    /// communication point.
    Interrupted {
        /// The last communication point reached.
        time: f64,
    },
    /// An SSP file cannot be used: not well-formed, inconsistent, or a feature this master
    /// does not support.
    Ssp {
        /// The `.ssp` file.
        ssp: PathBuf,
        /// The file inside it (`SystemStructure.ssd`, an `.ssv`), possibly with `:line`.
        file: String,
        /// 1-based line in `file` (0: none).
        line: usize,
        /// What is wrong, naming the element.
        message: String,
    },
    /// The simulation options are invalid.
    Options {
        /// What is wrong.
        message: String,
    },
}

/// Appends the FMU's most recent log messages, if any (the instance keeps only the last few).
fn write_log(f: &mut fmt::Formatter<'_>, log: &[String]) -> fmt::Result {
    if !log.is_empty() {
        write!(f, "; FMU log:")?;
        for message in log {
            write!(f, "\n  {message}")?;
        }
    }
    Ok(())
}

impl fmt::Display for MasterError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MasterError::Io {
                path,
                action,
                error,
            } => write!(f, "{}: {action} failed: {error}", path.display()),
            MasterError::Zip { fmu, message } => {
                write!(
                    f,
                    "{}: not a readable zip archive: {message}",
                    fmu.display()
                )
            }
            MasterError::UnsafeEntry { fmu, entry, reason } => write!(
                f,
                "{}: refusing zip entry {entry:?}: {reason}",
                fmu.display()
            ),
            MasterError::ModelDescription {
                source,
                line,
                message,
            } => write!(f, "{source}:{line}: {message}"),
            MasterError::Library { fmu, message } => write!(f, "{}: {message}", fmu.display()),
            MasterError::Instantiate {
                fmu,
                instance,
                function,
                log,
            } => {
                write!(
                    f,
                    "{}: instance {instance:?}: {function} returned NULL",
                    fmu.display()
                )?;
                write_log(f, log)
            }
            MasterError::Fmi {
                fmu,
                instance,
                function,
                status,
                context,
                log,
            } => {
                write!(
                    f,
                    "{}: instance {instance:?}: {function} returned {}{context}",
                    fmu.display(),
                    Status::describe(
                        *status,
                        if function.starts_with("fmi3") {
                            FmiVersion::V3
                        } else {
                            FmiVersion::V2
                        }
                    )
                )?;
                write_log(f, log)
            }
            MasterError::Unsupported {
                fmu,
                instance,
                function,
                message,
            } => write!(
                f,
                "{}: instance {instance:?}: {function}: {message}",
                fmu.display()
            ),
            MasterError::Variable {
                origin,
                variable,
                message,
            } => write!(f, "{origin}: variable {variable:?}: {message}"),
            MasterError::Connection { spec, message } => {
                write!(f, "connection {spec:?}: {message}")
            }
            MasterError::NonFinite {
                fmu,
                instance,
                variable,
                time,
                value,
            } => write!(
                f,
                "{}: instance {instance:?}: output {variable:?} is {value} at t = {time}: the FMU left its valid range (--non-finite warn lets such values through)",
                fmu.display()
            ),
            MasterError::Interrupted { time } => {
                write!(f, "interrupted by a signal at t = {time}")
            }
            MasterError::Ssp {
                ssp,
                file,
                line,
                message,
            } => match line {
                0 => write!(f, "{}!{file}: {message}", ssp.display()),
                line => write!(f, "{}!{file}:{line}: {message}", ssp.display()),
            },
            MasterError::Options { message } => write!(f, "invalid simulation options: {message}"),
        }
    }
}

impl std::error::Error for MasterError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            MasterError::Io { error, .. } => Some(error),
            _ => None,
        }
    }
}
