//! The command line: every command is a call into the library.

use clap::{Parser, Subcommand, ValueEnum};
use fsmc::control::Law;
use fsmc::experiments::{CosimRequest, cosim, paper_example, write_outputs_titled};
use fsmc::export::{Binaries, Form, Requested, export_fmu_with, find_library};
use fsmc::files::{Role, check_outputs};
use fsmc::master::{ExtractionLimits, LogLevel, NonFinite};
use fsmc::models::DesignFile;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicI32, Ordering};

/// `--non-finite`
#[derive(Clone, Copy, Debug, ValueEnum)]
enum NonFiniteArg {
    /// Stop the run with an error naming the FMU, the variable and the time.
    Error,
    /// Record the value, pass it on, and report the first one of each variable.
    Warn,
}

/// `--log-level`
#[derive(Clone, Copy, Debug, ValueEnum)]
enum LogLevelArg {
    Error,
    Warning,
    /// Everything, also the FMUs' fmi2OK messages (the FMUs are instantiated with loggingOn).
    Info,
}

#[derive(Parser)]
#[command(
    version,
    about = "Filtered sliding mode controller FMUs: export and co-simulate"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// The main job: export FSMC.fmu and Plant.fmu, co-simulate the paper's example
    /// (x0 = (1, 1), d = cos 2t, h = 1 ms, 10 s), print the metrics, write CSV and SVG.
    Demo {
        /// Where the CSV and the figure go.
        #[arg(long, default_value = "target/demo")]
        out_dir: PathBuf,
        /// The FMU binary (default: libfsmc.so beside this executable).
        #[arg(long)]
        library: Option<PathBuf>,
    },
    /// Co-simulate FMI 2.0 CS FMUs (any, not only ours), or an SSP 1.0 system of them, with
    /// fixed-step Jacobi coupling.
    Cosim {
        /// The FMUs (default: target/fmu/FSMC.fmu target/fmu/Plant.fmu), each participant
        /// named by its modelIdentifier; or one SSP file (`ClosedLoop.ssp`): its components,
        /// connections, parameter values and DefaultExperiment (docs/ssp.md).
        fmus: Vec<PathBuf>,
        /// Start time (default: the SSP's or the first FMU's DefaultExperiment, else 0).
        #[arg(long, allow_negative_numbers = true)]
        start: Option<f64>,
        /// Stop time (default: the SSP's or the first FMU's DefaultExperiment, else 10): the last
        /// communication point, reached by a shorter last step if the step does not divide
        /// the interval (FMUs that cannot take one make that an error).
        #[arg(long, allow_negative_numbers = true)]
        stop: Option<f64>,
        /// Communication step (default: the first FMU's DefaultExperiment, else 0.001).
        #[arg(long, allow_negative_numbers = true)]
        step: Option<f64>,
        /// A connection `From.output=To.input` (repeatable). Without any: the SSP's
        /// connections, or every output connected to the input of the same name of another
        /// FMU. Given with an SSP, they replace its connections.
        #[arg(long = "connect")]
        connections: Vec<String>,
        /// A start value `Name.parameter=value` (repeatable; over an SSP's value): a number,
        /// `true`/`false` for a Boolean, or for an Enumeration the name of one of its items
        /// (`FSMC.law=smc`).
        #[arg(long = "param")]
        parameters: Vec<String>,
        /// The variables to record, `Name.variable` (repeatable, or comma-separated; a comma
        /// inside [...] belongs to the name): any Real, Integer, Enumeration or Boolean
        /// variable, in this column order. Default: every Real, Integer, Enumeration and
        /// Boolean output (Booleans as 0/1).
        #[arg(long = "record")]
        record: Vec<String>,
        /// Record every this many seconds instead of at every communication step: a whole
        /// number of steps, else the run is refused. The stop time is always recorded.
        #[arg(long, allow_negative_numbers = true)]
        output_interval: Option<f64>,
        /// The CSV to write. A run that fails writes what it computed to
        /// `<name>.partial.csv` instead (same format) and exits non-zero.
        #[arg(short, long, default_value = "target/cosim/result.csv")]
        out: PathBuf,
        /// Do not write the SVG figure beside the CSV.
        #[arg(long)]
        no_plot: bool,
        /// What a NaN or infinite output of an FMU does.
        #[arg(long, value_enum, default_value = "error")]
        non_finite: NonFiniteArg,
        /// Fail on fmi2Warning from any FMI function, as strict hosts do (default: report it
        /// and go on).
        #[arg(long)]
        warnings_are_errors: bool,
        /// Which FMU log messages (and master warnings) are written.
        #[arg(long, value_enum, default_value = "warning")]
        log_level: LogLevelArg,
        /// Write them to this file instead of stderr.
        #[arg(long)]
        log_file: Option<PathBuf>,
        /// The most an FMU may unpack to, MiB in all.
        #[arg(long, default_value_t = ExtractionLimits::default().total_bytes >> 20)]
        max_unpacked_mib: u64,
        /// The most one file of an FMU may unpack to, MiB.
        #[arg(long, default_value_t = ExtractionLimits::default().entry_bytes >> 20)]
        max_entry_mib: u64,
        /// A stored trajectory (CSV as this command writes it) to compare the run with: every
        /// column of it at every time point of it must satisfy
        /// |run - reference| <= atol + rtol*|reference|; the first deviation is reported and
        /// the command fails.
        #[arg(long)]
        reference: Option<PathBuf>,
        /// Relative tolerance of --reference.
        #[arg(
            long,
            default_value_t = 1e-6,
            requires = "reference",
            allow_negative_numbers = true
        )]
        rtol: f64,
        /// Absolute tolerance of --reference.
        #[arg(
            long,
            default_value_t = 1e-9,
            requires = "reference",
            allow_negative_numbers = true
        )]
        atol: f64,
    },
    /// The paper's claims as numbers: every law of the controller FMU for d = 0, cos 2t and
    /// 0.9 sin 628t at each step, and a grid of starts on [-2, 2]^2 (FSMC, d = cos 2t,
    /// h = 1 ms), through the project's master, in parallel; and the AUV section: the heading
    /// autopilot FSMC_Heading.fmu on RemusSteering.fmu, fsmc against smc, from a 20 deg heading
    /// error, h = 10 ms, 60 s, with and without disturbances. Writes report.md (the metrics
    /// tables) and SVG figures.
    Report {
        /// The controller FMU (with the `law` enumeration), default target/fmu/FSMC.fmu
        /// (exported from fmu/FSMC.toml if missing).
        #[arg(long)]
        controller: Option<PathBuf>,
        /// The plant FMU, default target/fmu/Plant.fmu (exported if missing).
        #[arg(long)]
        plant: Option<PathBuf>,
        #[arg(long, default_value = "target/report")]
        out_dir: PathBuf,
        /// Communication steps of the law comparison.
        #[arg(long, value_delimiter = ',', default_value = "0.001,0.01")]
        steps: Vec<f64>,
        /// Laws to compare (fsmc, smc, boundary_layer, super_twisting, implicit_fsmc,
        /// implicit_super_twisting).
        #[arg(
            long,
            value_delimiter = ',',
            default_value = "fsmc,smc,boundary_layer,super_twisting,implicit_fsmc,implicit_super_twisting"
        )]
        laws: Vec<String>,
        #[arg(long, default_value_t = 10.0)]
        stop: f64,
        /// n for the n x n grid of starts (0: none).
        #[arg(long, default_value_t = 9)]
        grid: usize,
        /// The FMU binary for exporting missing default FMUs.
        #[arg(long)]
        library: Option<PathBuf>,
        /// Leave out the AUV section (target/fmu/FSMC_Heading.fmu on
        /// target/fmu/RemusSteering.fmu, both exported if missing).
        #[arg(long)]
        no_auv: bool,
    },
    /// The controllers' own sample clock measured: exports the shipped FMUs to target/fmu,
    /// runs the paper's loop (FSMC + Plant, 10 s) and the heading loop (FSMC_Heading +
    /// RemusSteering, 60 s) at communication steps from 0.1 ms to 0.1 s, prints the metrics
    /// (table.md) and draws u at h = 0.1 ms and 10 ms (sample_clock_u.svg).
    SampleClock {
        #[arg(long, default_value = "target/sample-clock")]
        out_dir: PathBuf,
        /// The FMU binary (default: libfsmc.so beside this executable).
        #[arg(long)]
        library: Option<PathBuf>,
    },
    /// From a plant FMU (or matrices) to a tuned FSMC: identify the plant through FMI, place
    /// the sliding-mode zeros, choose the gains, write the design file (every number with its
    /// reason), export the controller FMU and verify it against the plant FMU (docs/design.md).
    /// Exit status 2: input refused; 1: the verification does not meet the specification.
    Design(Box<fsmc::design::cli::DesignArgs>),
    /// A study: many co-simulations of FMUs with varied start values (a sweep file, TOML:
    /// the system, the grid, the varied quantities, the metrics, the pass criteria), run in
    /// parallel, reproducible (the same seed gives the same table on any number of threads)
    /// and resumable (rows are appended to <out>/runs.csv as runs finish; the same command
    /// after a kill skips them). Writes <out>/table.csv, summary.md and SVG figures
    /// (docs/sweeps.md).
    Sweep {
        /// The sweep file.
        study: PathBuf,
        /// The output directory (default: <study>-sweep beside the current directory).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Only the runs a..b (a shard, e.g. of a Dask study): writes its rows and table.csv.
        #[arg(long, value_parser = parse_runs)]
        runs: Option<std::ops::Range<u64>>,
        /// Worker threads (default: one per core).
        #[arg(long)]
        threads: Option<usize>,
        /// Take over the rows of these shard output directories of the same study first.
        #[arg(long, num_args = 1..)]
        merge: Vec<PathBuf>,
        /// No progress bar.
        #[arg(long)]
        no_progress: bool,
        /// Check the sweep file, print its number of runs and exit.
        #[arg(long)]
        count: bool,
    },
    /// Export FMUs. Without --design: every design in fmu/ to target/fmu/<id>.fmu.
    Export {
        /// A design file (TOML) to export instead of the shipped ones.
        #[arg(long)]
        design: Option<PathBuf>,
        /// Output .fmu path (with --design; default target/fmu/<model_identifier>.fmu).
        #[arg(short, long)]
        output: Option<PathBuf>,
        /// Where the shipped FMUs and ClosedLoop.ssp go (without --design).
        #[arg(long, default_value = "target/fmu", conflicts_with = "design")]
        out_dir: PathBuf,
        /// The linux64 FMU binary of an export without --platforms (default: libfsmc.so
        /// beside this executable).
        #[arg(long, conflicts_with_all = ["platforms", "library_dir"])]
        library: Option<PathBuf>,
        /// The binaries to pack, e.g. `linux64,win64,darwin64,aarch64-linux` or `all`, each
        /// taken from --library-dir (the release FMUs; docs/platforms.md). aarch64-linux goes
        /// into FMI 3.0 FMUs only (FMI 2.0 has no folder for it; `all` in an FMI 2.0 FMU means
        /// linux64, win64, darwin64). Without it: linux64 only.
        #[arg(long)]
        platforms: Option<String>,
        /// Where --platforms finds `<folder>/<library file>` (e.g. `win64/fsmc.dll`); default
        /// $FSMC_LIBRARY_DIR, else target/cross/binaries (written by tests/cross/build.sh).
        #[arg(long, requires = "platforms")]
        library_dir: Option<PathBuf>,
        /// The FMI version of the FMU of --design: 2 (default) or 3. The shipped set is
        /// always written in both (3.0 into <out-dir>/fmi3/, the scalar form into
        /// <out-dir>/fmi3/scalar/).
        #[arg(long, default_value = "2", requires = "design")]
        fmi: fsmc_fmi::FmiVersion,
        /// FMI 3.0: declare vectors and matrices as arrays (default) or every element as a
        /// scalar (`x[1]`, `x[2]` ..., for hosts without arrays such as OMSimulator).
        /// `clocked`: arrays, and the controller's sample as an input clock (Event Mode).
        #[arg(long, value_parser = ["arrays", "scalars", "clocked"], requires = "design")]
        form: Option<String>,
    },
}

fn main() -> ExitCode {
    let cli = match Cli::parse().command {
        Command::Design(args) => return design(&args),
        command => Cli { command },
    };
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            fsmc::errln!("error: {e}");
            match signals::received() {
                // The shell's convention for a process ended by a signal.
                Some(signal) => ExitCode::from(128 + signal as u8),
                None => ExitCode::FAILURE,
            }
        }
    }
}

/// `fsmc design`, with its own exit statuses (2: refused input, 1: specification not met).
fn design(args: &fsmc::design::cli::DesignArgs) -> ExitCode {
    let command: Vec<String> = std::env::args().collect();
    match fsmc::design::cli::run_design(args, &command.join(" ")) {
        Ok(_) => ExitCode::SUCCESS,
        Err(failure) => {
            fsmc::errln!("error: {failure}");
            ExitCode::from(failure.exit_status())
        }
    }
}

/// SIGINT, SIGTERM and SIGHUP during a co-simulation: the run stops before its next step and
/// writes what it computed (a partial CSV), and the extraction directories are removed as the
/// FMUs are dropped. If the process is not done within [`signals::GRACE`] (an FMU that does
/// not return from a call), or at a second signal, the directories are removed here and the
/// process exits at once. A SIGKILL, a crash or an `exit()` inside an FMU cannot be caught:
/// the directories left then are removed at the next start.
mod signals {
    use super::*;
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};

    /// How long a run may take to stop after a signal before it is ended.
    pub const GRACE: std::time::Duration = std::time::Duration::from_secs(3);

    static RECEIVED: AtomicI32 = AtomicI32::new(0);

    /// The signal that stopped the run, if one did.
    pub fn received() -> Option<i32> {
        match RECEIVED.load(Ordering::Relaxed) {
            0 => None,
            signal => Some(signal),
        }
    }

    /// Installs the handler; the flag is set at the first signal (a command whose run does
    /// not watch it is ended after the grace, its directories removed).
    pub fn install() -> Result<Arc<AtomicBool>, String> {
        let cancel = Arc::new(AtomicBool::new(false));
        let mut signals = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP])
            .map_err(|e| format!("cannot install the signal handler: {e}"))?;
        let flag = cancel.clone();
        std::thread::spawn(move || {
            let mut first = None;
            loop {
                let signal = match first {
                    // Waiting for the run to stop: a second signal or the end of the grace.
                    Some(_) => {
                        std::thread::sleep(std::time::Duration::from_millis(50));
                        let again = signals.pending().next();
                        let waited = first.is_some_and(|t: std::time::Instant| t.elapsed() > GRACE);
                        match again {
                            Some(signal) => Some(signal),
                            None if waited => Some(RECEIVED.load(Ordering::Relaxed)),
                            None => continue,
                        }
                    }
                    None => signals.forever().next(),
                };
                let Some(signal) = signal else { return };
                if first.is_none() {
                    RECEIVED.store(signal, Ordering::Relaxed);
                    flag.store(true, Ordering::Relaxed);
                    first = Some(std::time::Instant::now());
                    continue;
                }
                fsmc::errln!(
                    "error: interrupted, and the run did not stop within {} s (an FMU that did not return): removing the extraction directories and exiting",
                    GRACE.as_secs()
                );
                fsmc::master::remove_live_extraction_dirs();
                std::process::exit(128 + RECEIVED.load(Ordering::Relaxed));
            }
        });
        Ok(cancel)
    }
}

/// `--runs a..b`
fn parse_runs(text: &str) -> Result<std::ops::Range<u64>, String> {
    let (a, b) = text
        .split_once("..")
        .ok_or_else(|| format!("{text:?}: expected a..b (run indices, b not included)"))?;
    let number = |s: &str| {
        s.trim()
            .parse::<u64>()
            .map_err(|_| format!("{text:?}: {s:?} is not a run index"))
    };
    let (a, b) = (number(a)?, number(b)?);
    if a >= b {
        return Err(format!("{text:?}: the range is empty"));
    }
    Ok(a..b)
}

/// `x.csv` → `x.partial.csv`: where a failed run's rows go.
fn partial_path(path: &Path, extension: &str) -> PathBuf {
    let stem = path.file_stem().unwrap_or_default().to_string_lossy();
    path.with_file_name(format!("{stem}.partial.{extension}"))
}

/// `A.x,B.y[1,2]` → `A.x`, `B.y[1,2]`: split at the commas outside brackets.
fn split_names(list: &str) -> Vec<String> {
    let mut names = Vec::new();
    let (mut depth, mut start) = (0usize, 0);
    for (at, c) in list.char_indices() {
        match c {
            '[' => depth += 1,
            ']' => depth = depth.saturating_sub(1),
            ',' if depth == 0 => {
                names.push(list[start..at].trim().to_string());
                start = at + 1;
            }
            _ => {}
        }
    }
    names.push(list[start..].trim().to_string());
    names.retain(|n| !n.is_empty());
    names
}

/// A tolerance of `--reference`: finite and not negative.
fn check_tolerance(name: &str, value: f64) -> Result<(), String> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(format!(
            "{name} {value}: a tolerance must be finite and not negative"
        ))
    }
}

fn print_exported(e: &fsmc::export::Exported) {
    if e.fmi_version == fsmc_fmi::FmiVersion::V3 {
        let folders: Vec<_> = e
            .platforms
            .iter()
            .flat_map(|p| p.folders3().iter().copied())
            .collect();
        fsmc::outln!(
            "wrote {} (FMI 3.0, modelIdentifier {}, {} values, instantiation token {}, binaries {})",
            e.path.display(),
            e.model_identifier,
            e.variables,
            e.guid,
            folders.join(", ")
        );
    } else {
        let platforms: Vec<_> = e.platforms.iter().map(|p| p.folder()).collect();
        fsmc::outln!(
            "wrote {} (modelIdentifier {}, {} variables, GUID {}, binaries {})",
            e.path.display(),
            e.model_identifier,
            e.variables,
            e.guid,
            platforms.join(", ")
        );
    }
    for warning in &e.warnings {
        fsmc::errln!(
            "warning: {}: its first step logs: {warning}",
            e.path.display()
        );
    }
}

/// `--library`, else the binary beside this executable.
fn library_or_default(library: Option<PathBuf>) -> Result<PathBuf, String> {
    library.map_or_else(find_library, Ok)
}

fn run(cli: Cli) -> Result<(), String> {
    match cli.command {
        Command::Demo { out_dir, library } => {
            // Its run is not stopped early: a signal removes the extraction directories
            // after the grace and exits.
            signals::install()?;
            let library = library_or_default(library)?;
            let (csv, svg) = (
                out_dir.join("paper_example.csv"),
                out_dir.join("paper_example.svg"),
            );
            check_outputs(
                &[Role::new("--library", &library)],
                &[Role::new("the CSV", &csv), Role::new("the figure", &svg)],
            )?;
            let summary = paper_example(
                &library,
                &PathBuf::from("fmu"),
                &PathBuf::from("target/fmu"),
                &out_dir,
            )?;
            for e in &summary.exported {
                fsmc::outln!("exported {} ({} variables)", e.path.display(), e.variables);
            }
            fsmc::outln!("exported {}", summary.ssp.display());
            let time = |t: Option<f64>| {
                t.map_or("not within the run".to_string(), |t| format!("{t:.3} s"))
            };
            fsmc::outln!(
                "paper example: x0 = (1, 1), d = cos 2t, h = 1 ms, 10 s (FSMC.fmu + Plant.fmu in the project's master)"
            );
            fsmc::outln!(
                "  sigma_hat first reaches 0 at   {}",
                time(summary.reaching_time)
            );
            fsmc::outln!(
                "  |x| < 0.05 for good after      {}",
                time(summary.settle_005)
            );
            fsmc::outln!(
                "  |x| < 0.01 for good after      {}",
                time(summary.settle_001)
            );
            fsmc::outln!("  max |u|                        {:.4}", summary.max_abs_u);
            match summary.tv_per_second {
                Some(tv) => fsmc::outln!(
                    "  TV(u)/s on 5-10 s              {tv:.3} (delta = {})",
                    summary.delta
                ),
                None => fsmc::outln!("  TV(u)/s on 5-10 s              n/a"),
            }
            fsmc::outln!(
                "wrote {} and {}",
                summary.csv.display(),
                summary.svg.display()
            );
            Ok(())
        }
        Command::Cosim {
            fmus,
            start,
            stop,
            step,
            connections,
            parameters,
            record,
            output_interval,
            out,
            no_plot,
            reference,
            rtol,
            atol,
            non_finite,
            warnings_are_errors,
            log_level,
            log_file,
            max_unpacked_mib,
            max_entry_mib,
        } => {
            let fmus = if fmus.is_empty() {
                vec![
                    PathBuf::from("target/fmu/FSMC.fmu"),
                    PathBuf::from("target/fmu/Plant.fmu"),
                ]
            } else {
                fmus
            };
            check_tolerance("--rtol", rtol)?;
            check_tolerance("--atol", atol)?;
            let svg = (!no_plot).then(|| out.with_extension("svg"));
            let partial_csv = partial_path(&out, "csv");
            let partial_svg = svg.as_ref().map(|_| partial_path(&out, "svg"));
            let mut inputs: Vec<Role> = fmus
                .iter()
                .map(|f| {
                    let what = if fsmc::experiments::is_ssp(f) {
                        "the SSP"
                    } else {
                        "the FMU"
                    };
                    Role::new(what, f)
                })
                .collect();
            if let Some(reference) = &reference {
                inputs.push(Role::new("--reference", reference));
            }
            let mut outputs = vec![
                Role::new("--out", &out),
                Role::new("the partial CSV", &partial_csv),
            ];
            if let (Some(svg), Some(partial_svg)) = (&svg, &partial_svg) {
                outputs.push(Role::new("the figure", svg));
                outputs.push(Role::new("the partial figure", partial_svg));
            }
            if let Some(log) = &log_file {
                outputs.push(Role::new("--log-file", log));
            }
            check_outputs(&inputs, &outputs)?;
            // The reference first: a run is not worth starting against an unusable one.
            let stored = match &reference {
                Some(path) => Some(fsmc::regression::read_reference(path)?),
                None => None,
            };
            let limits = ExtractionLimits {
                total_bytes: max_unpacked_mib.saturating_mul(1 << 20),
                entry_bytes: max_entry_mib.saturating_mul(1 << 20),
                ..ExtractionLimits::default()
            };
            let request = CosimRequest {
                start,
                stop,
                step,
                connections,
                parameters,
                record: (!record.is_empty())
                    .then(|| record.iter().flat_map(|r| split_names(r)).collect()),
                output_interval,
                progress: true,
                non_finite: match non_finite {
                    NonFiniteArg::Error => NonFinite::Error,
                    NonFiniteArg::Warn => NonFinite::Warn,
                },
                warnings_are_errors,
                log_level: match log_level {
                    LogLevelArg::Error => LogLevel::Error,
                    LogLevelArg::Warning => LogLevel::Warning,
                    LogLevelArg::Info => LogLevel::Info,
                },
                log_file,
                limits,
                cancel: Some(signals::install()?),
                ..CosimRequest::new(fmus)
            };
            let trajectory = match cosim(&request) {
                Ok(trajectory) => trajectory,
                Err(failure) => {
                    let Some(partial) = &failure.partial else {
                        return Err(failure.message);
                    };
                    write_outputs_titled(
                        partial,
                        &partial_csv,
                        partial_svg.as_deref(),
                        "co-simulation (partial: the run failed)",
                    )?;
                    let done = if failure.completed {
                        "every communication point was computed, then the run failed".to_string()
                    } else {
                        format!(
                            "the run failed after t = {}",
                            partial.time().last().copied().unwrap_or(f64::NAN)
                        )
                    };
                    return Err(format!(
                        "{}\n{done}: wrote the {} rows computed to {}{} (the same format as a complete result; {} was not written)",
                        failure.message,
                        partial.len(),
                        partial_csv.display(),
                        partial_svg
                            .as_ref()
                            .map_or(String::new(), |p| format!(" and {}", p.display())),
                        out.display()
                    ));
                }
            };
            write_outputs_titled(&trajectory, &out, svg.as_deref(), "co-simulation")?;
            // A partial result of an earlier failed run beside a complete one would mislead.
            for stale in [Some(&partial_csv), partial_svg.as_ref()]
                .into_iter()
                .flatten()
            {
                let _ = std::fs::remove_file(stale);
            }
            fsmc::outln!(
                "{} rows, {} columns: wrote {}{}",
                trajectory.len(),
                trajectory.names().len() + 1,
                out.display(),
                svg.as_ref()
                    .map_or(String::new(), |svg| format!(" and {}", svg.display()))
            );
            if let (Some(reference), Some(stored)) = (reference, stored) {
                let c = fsmc::regression::compare(&trajectory, &stored, rtol, atol)?;
                match (&c.first, &c.worst) {
                    (Some(first), Some(worst)) => {
                        return Err(format!(
                            "the run deviates from {} (rtol {rtol}, atol {atol}) at {} of {} points x {} columns; first: {first}; largest relative to the tolerance: {worst}",
                            reference.display(),
                            c.failures,
                            c.points,
                            c.columns
                        ));
                    }
                    _ => fsmc::outln!(
                        "matches {} within rtol {rtol}, atol {atol} ({} points x {} columns)",
                        reference.display(),
                        c.points,
                        c.columns
                    ),
                }
            }
            Ok(())
        }
        Command::Report {
            controller,
            plant,
            out_dir,
            steps,
            laws,
            stop,
            grid,
            library,
            no_auv,
        } => {
            let laws = laws
                .iter()
                .map(|name| {
                    Law::from_name(name.trim())
                        .ok_or_else(|| format!("--laws: unknown law {name:?} ({})", Law::names()))
                })
                .collect::<Result<Vec<_>, _>>()?;
            // The user's FMUs where given, else the shipped ones in target/fmu; a missing one
            // is exported into <out-dir>/fmu, so that nothing is written outside --out-dir.
            let fmu = |given: Option<PathBuf>, name: &str| -> Result<PathBuf, String> {
                if let Some(p) = given {
                    return Ok(p);
                }
                let built = Path::new("target/fmu").join(format!("{name}.fmu"));
                if built.is_file() {
                    return Ok(built);
                }
                let (p, exported) = fsmc::export::ensure_shipped(
                    name,
                    library.as_deref(),
                    Path::new("fmu"),
                    &out_dir.join("fmu"),
                )?;
                if exported {
                    fsmc::outln!("exported {}", p.display());
                }
                Ok(p)
            };
            let controller = fmu(controller, "FSMC")?;
            let plant = fmu(plant, "Plant")?;
            let auv = if no_auv {
                None
            } else {
                Some(fsmc::report::AuvRequest::new(
                    fmu(None, "FSMC_Heading")?,
                    fmu(None, "RemusSteering")?,
                ))
            };
            let table = out_dir.join("report.md");
            let mut inputs = vec![
                Role::new("--controller", &controller),
                Role::new("--plant", &plant),
            ];
            if let Some(auv) = &auv {
                inputs.push(Role::new("the AUV controller", &auv.controller));
                inputs.push(Role::new("the AUV plant", &auv.plant));
            }
            check_outputs(&inputs, &[Role::new("the report", &table)])?;
            signals::install()?;
            let request = fsmc::report::ReportRequest {
                steps,
                laws,
                stop,
                grid,
                auv,
                ..fsmc::report::ReportRequest::full(controller, plant, out_dir)
            };
            let started = std::time::Instant::now();
            let report = fsmc::report::run_report(&request)?;
            fsmc::outln!("{}", fsmc::report::metrics_table(&report.cases));
            if let Some(auv) = &request.auv {
                fsmc::outln!("{}", fsmc::report::auv_table(&report.auv, auv));
            }
            fsmc::outln!(
                "{} runs in {:.1} s; wrote {} and {} figures in {}",
                report.cases.len() + report.grid.len() + report.auv.len(),
                started.elapsed().as_secs_f64(),
                report.table.display(),
                report.figures.len() + report.auv_figures.len(),
                request.out_dir.display()
            );
            Ok(())
        }
        Command::SampleClock { out_dir, library } => {
            let library = library_or_default(library)?;
            let fmu_dir = Path::new("target/fmu");
            fsmc::export::export_shipped(&library, Path::new("fmu"), fmu_dir)?;
            let study = fsmc::sample_study::study(fmu_dir, &out_dir)?;
            fsmc::out!("{}", study.table);
            fsmc::outln!(
                "wrote {} and {}",
                out_dir.join("table.md").display(),
                study.figure.display()
            );
            Ok(())
        }
        // main() runs it for its exit statuses; here with the plain one.
        Command::Design(args) => fsmc::design::cli::run_design(&args, "fsmc design")
            .map(|_| ())
            .map_err(|e| e.to_string()),
        Command::Sweep {
            study,
            out,
            runs,
            threads,
            merge,
            no_progress,
            count,
        } => {
            if threads == Some(0) {
                return Err("--threads 0: give at least one thread".into());
            }
            let study = fsmc::sweep::Study::load(&study)?;
            if count {
                fsmc::outln!("{}", study.runs());
                return Ok(());
            }
            let out = out.unwrap_or_else(|| {
                let stem = study.path.file_stem().unwrap_or_default().to_string_lossy();
                PathBuf::from(format!("{stem}-sweep"))
            });
            let cancel = signals::install()?;
            let options = fsmc::sweep::SweepOptions {
                out,
                runs,
                threads,
                progress: !no_progress,
                merge,
                cancel: Some(cancel),
            };
            let outcome = fsmc::sweep::run_sweep(&study, &options)?;
            fsmc::outln!(
                "{} runs ({} computed now): {} passed ({:.4})",
                outcome.total,
                outcome.executed,
                outcome.passed,
                outcome.passed as f64 / outcome.total as f64
            );
            for path in outcome.written {
                fsmc::outln!("wrote {}", path.display());
            }
            Ok(())
        }
        Command::Export {
            design,
            output,
            out_dir,
            library,
            platforms,
            library_dir,
            fmi,
            form,
        } => {
            let form = match form.as_deref() {
                None | Some("arrays") => Form::Arrays,
                Some("clocked") => Form::Clocked,
                Some(_) => Form::Scalars,
            };
            if form != Form::Arrays && fmi != fsmc_fmi::FmiVersion::V3 {
                return Err(format!(
                    "--form {} needs --fmi 3 (FMI 2.0 has scalars only, and no clocks)",
                    if form == Form::Clocked {
                        "clocked"
                    } else {
                        "scalars"
                    }
                ));
            }
            let from_dir = platforms.is_some();
            let binaries = match platforms {
                None => Binaries::linux64(&library_or_default(library)?),
                Some(list) => {
                    let requested = Requested::parse(&list)?;
                    let platforms = match (&design, fmi) {
                        (Some(_), fsmc_fmi::FmiVersion::V2) => requested.fmi2()?,
                        _ => requested.platforms.clone(),
                    };
                    if design.is_none() {
                        for p in requested.named.iter().filter(|p| p.fmi2_folder().is_none()) {
                            fsmc::errln!(
                                "note: {} goes into the FMI 3.0 FMUs only (FMI 2.0 has no folder for it)",
                                p.folder()
                            );
                        }
                    }
                    let dir = library_dir
                        .or_else(|| std::env::var_os("FSMC_LIBRARY_DIR").map(PathBuf::from))
                        .unwrap_or_else(|| PathBuf::from(fsmc::export::CROSS_BINARIES_DIR));
                    Binaries::from_dir(&dir, &platforms)?
                }
            };
            let Some(design) = design else {
                if output.is_some() {
                    return Err("--output needs --design".into());
                }
                let shipped =
                    fsmc::export::export_shipped_with(&binaries, Path::new("fmu"), &out_dir)?;
                for e in &shipped.fmus {
                    print_exported(e);
                }
                fsmc::outln!(
                    "wrote {} (FSMC + Plant, connected by name)",
                    shipped.ssp.display()
                );
                for e in &shipped.fmi3 {
                    print_exported(e);
                }
                return Ok(());
            };
            let design_file = DesignFile::load(&design).map_err(|e| e.to_string())?;
            for warning in design_file.warnings() {
                fsmc::errln!("warning: {}: {warning}", design.display());
            }
            let out = output.unwrap_or_else(|| {
                let dir = Path::new("target/fmu");
                let dir = match (fmi, form) {
                    (fsmc_fmi::FmiVersion::V2, _) => dir.to_path_buf(),
                    (_, Form::Arrays) => fsmc::export::fmi3_dir(dir),
                    (_, Form::Scalars) => fsmc::export::fmi3_scalar_dir(dir),
                    (_, Form::Clocked) => fsmc::export::fmi3_clocked_dir(dir),
                };
                dir.join(format!("{}.fmu", design_file.model_identifier()))
            });
            let mut roles = vec![("--design".to_string(), design.clone())];
            for (platform, path) in binaries.iter() {
                let what = if from_dir {
                    format!("the {} binary in --library-dir", platform.folder())
                } else {
                    "--library".to_string()
                };
                roles.push((what, path.to_path_buf()));
            }
            let inputs: Vec<Role> = roles.iter().map(|(w, p)| Role::new(w, p)).collect();
            check_outputs(&inputs, &[Role::new("--output", &out)])?;
            let exported = match fmi {
                fsmc_fmi::FmiVersion::V2 => export_fmu_with(&design_file, &binaries, &out)?,
                fsmc_fmi::FmiVersion::V3 => {
                    fsmc::export::export_fmu3_with(&design_file, &binaries, form, &out)?
                }
            };
            print_exported(&exported);
            Ok(())
        }
    }
}
