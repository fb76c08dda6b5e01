//! Where the FMUs' log messages go: the run's [`LogOutput`] and each instance's
//! [`LogEnvironment`], the same for both FMI versions (whose status codes agree).

use std::sync::Mutex;

use super::fmi2_api::Status;

/// Writes `text` to stderr and ignores a failure: a closed or full stderr (`2>&-`, a reader
/// that has gone) has nowhere left to report to, and `eprintln!` would panic, which inside an
/// FMU's logger callback aborts the process.
pub fn write_stderr(text: std::fmt::Arguments) {
    use std::io::Write;
    let _ = std::io::stderr().lock().write_fmt(text);
}

/// Which messages reach the log output: each level includes the ones above it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum LogLevel {
    /// fmi2Error, fmi2Fatal (and what the master reports as errors).
    Error,
    /// ... and fmi2Warning, fmi2Discard, and the master's warnings (an FMI function that
    /// returned fmi2Warning, a NaN let through).
    Warning,
    /// ... and everything the FMU logs with fmi2OK, which the master then asks for
    /// (`loggingOn` = fmi2True in fmi2Instantiate).
    Info,
}

impl LogLevel {
    /// `error`, `warning` or `info`.
    pub fn from_name(name: &str) -> Option<LogLevel> {
        match name {
            "error" => Some(LogLevel::Error),
            "warning" => Some(LogLevel::Warning),
            "info" => Some(LogLevel::Info),
            _ => None,
        }
    }

    /// The level of a message of this status (the codes of both versions are the same).
    fn of_status(status: Status) -> LogLevel {
        use fsmc_fmi::{FmiVersion, Status};
        match Status::from_c(status, FmiVersion::V2) {
            Some(Status::Ok) => LogLevel::Info,
            Some(Status::Warning | Status::Discard | Status::Pending) => LogLevel::Warning,
            _ => LogLevel::Error,
        }
    }
}

/// Receives each log line (without its newline).
pub type LineSink = Box<dyn FnMut(&str) + Send>;

/// Where the log messages of a run go as they arrive, at most `level`: one line each, to
/// stderr or a file. Shared by every instance of a run; nothing is kept here.
pub struct LogOutput {
    level: LogLevel,
    /// Receives each line (without its newline).
    sink: Mutex<LineSink>,
    written: std::sync::atomic::AtomicU64,
}

impl std::fmt::Debug for LogOutput {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LogOutput")
            .field("level", &self.level)
            .field("written", &self.written())
            .finish_non_exhaustive()
    }
}

impl LogOutput {
    /// Lines go to `sink`.
    pub fn new(level: LogLevel, sink: LineSink) -> LogOutput {
        LogOutput {
            level,
            sink: Mutex::new(sink),
            written: std::sync::atomic::AtomicU64::new(0),
        }
    }

    /// Lines go to stderr.
    pub fn stderr(level: LogLevel) -> LogOutput {
        LogOutput::new(
            level,
            Box::new(|line| write_stderr(format_args!("{line}\n"))),
        )
    }

    /// Lines go to the file `path` (created or truncated), written as they arrive.
    pub fn file(level: LogLevel, path: &std::path::Path) -> std::io::Result<LogOutput> {
        use std::io::Write;
        let mut file = std::io::LineWriter::new(std::fs::File::create(path)?);
        Ok(LogOutput::new(
            level,
            Box::new(move |line| {
                // A full disk must not stop the run; the line is lost, the count says so.
                let _ = writeln!(file, "{line}");
            }),
        ))
    }

    /// The level passed.
    pub fn level(&self) -> LogLevel {
        self.level
    }

    /// Whether a message of this level is written.
    pub fn passes(&self, level: LogLevel) -> bool {
        level <= self.level
    }

    /// Writes `line` if `level` passes.
    pub fn write(&self, level: LogLevel, line: &str) {
        if !self.passes(level) {
            return;
        }
        let mut sink = self
            .sink
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        sink(line);
        self.written
            .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    }

    /// How many lines were written.
    pub fn written(&self) -> u64 {
        self.written.load(std::sync::atomic::Ordering::Relaxed)
    }
}

/// How many of an instance's most recent log messages are kept (to quote in an error).
pub(crate) const RETAINED_LOG_MESSAGES: usize = 20;

/// Per-instance state reachable from the logger through `componentEnvironment`: the
/// messages go to the run's [`LogOutput`] as they arrive; only the most recent
/// [`RETAINED_LOG_MESSAGES`] are kept, so an FMU that logs at every step costs no memory.
#[derive(Debug)]
pub(crate) struct LogEnvironment {
    recent: Mutex<std::collections::VecDeque<String>>,
    /// Every message the FMU logged.
    total: std::sync::atomic::AtomicU64,
    pub output: std::sync::Arc<LogOutput>,
    /// The instance's name, for the FMI 3.0 log callback (which is not given it).
    pub instance_name: String,
}

impl LogEnvironment {
    pub(crate) fn new(output: std::sync::Arc<LogOutput>) -> LogEnvironment {
        LogEnvironment {
            recent: Mutex::new(std::collections::VecDeque::with_capacity(
                RETAINED_LOG_MESSAGES,
            )),
            total: std::sync::atomic::AtomicU64::new(0),
            output,
            instance_name: String::new(),
        }
    }

    /// The most recent messages, oldest first, with a first line saying how many earlier
    /// ones are not kept.
    pub(crate) fn messages(&self) -> Vec<String> {
        let recent = self
            .recent
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        let dropped = self.total().saturating_sub(recent.len() as u64);
        let mut messages = Vec::with_capacity(recent.len() + 1);
        if dropped > 0 {
            messages.push(format!("({dropped} earlier messages not kept)"));
        }
        messages.extend(recent.iter().cloned());
        messages
    }

    /// How many messages the FMU logged in all.
    pub(crate) fn total(&self) -> u64 {
        self.total.load(std::sync::atomic::Ordering::Relaxed)
    }

    /// How many messages are kept in memory now (at most [`RETAINED_LOG_MESSAGES`]).
    pub(crate) fn retained(&self) -> usize {
        self.recent
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
            .len()
    }

    pub(crate) fn push(&self, status: Status, message: String) {
        self.output.write(LogLevel::of_status(status), &message);
        let mut recent = self
            .recent
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        if recent.len() == RETAINED_LOG_MESSAGES {
            recent.pop_front();
        }
        recent.push_back(message);
        self.total
            .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    }
}

#[cfg(test)]
mod tests {
    use super::super::fmi2_api::{FMI2_OK, FMI2_WARNING};
    use super::*;

    #[test]
    fn the_log_is_streamed_by_level_and_only_the_latest_are_kept() {
        let lines = std::sync::Arc::new(Mutex::new(Vec::new()));
        let seen = lines.clone();
        let output = std::sync::Arc::new(LogOutput::new(
            LogLevel::Warning,
            Box::new(move |line| seen.lock().unwrap().push(line.to_string())),
        ));
        let environment = LogEnvironment::new(output.clone());
        for k in 0..1000 {
            // Every third message is a warning, the others fmi2OK (info).
            let status = if k % 3 == 0 { FMI2_WARNING } else { FMI2_OK };
            environment.push(status, format!("message {k}"));
        }
        assert_eq!(environment.total(), 1000);
        assert_eq!(environment.retained(), RETAINED_LOG_MESSAGES);
        let kept = environment.messages();
        assert_eq!(kept[0], "(980 earlier messages not kept)");
        assert_eq!(kept.last().unwrap(), "message 999");
        assert_eq!(kept.len(), RETAINED_LOG_MESSAGES + 1);
        // 334 warnings (k = 0, 3, ..., 999) were written, the info messages were not.
        assert_eq!(output.written(), 334);
        let lines = lines.lock().unwrap();
        assert_eq!(lines.len(), 334);
        assert_eq!(
            (lines[0].as_str(), lines[333].as_str()),
            ("message 0", "message 999")
        );
        assert!(LogLevel::Error < LogLevel::Warning && LogLevel::Warning < LogLevel::Info);
        assert_eq!(LogLevel::from_name("info"), Some(LogLevel::Info));
        assert_eq!(LogLevel::from_name("debug"), None);
    }
}
