//! The command line: every command is a call into the library.

use clap::{Parser, Subcommand};
use fsmc::experiments::{CosimRequest, cosim, paper_example, write_outputs};
use fsmc::export::{export_fmu, find_library};
use fsmc::models::DesignFile;
use std::path::PathBuf;
use std::process::ExitCode;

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
    /// Co-simulate FMI 2.0 CS FMUs (any, not only ours) with fixed-step Jacobi coupling.
    Cosim {
        /// The FMUs (default: target/fmu/FSMC.fmu target/fmu/Plant.fmu). Each participant is
        /// named by its modelIdentifier.
        fmus: Vec<PathBuf>,
        #[arg(long, default_value_t = 0.0)]
        start: f64,
        /// Stop time (default: the first FMU's DefaultExperiment, else 10).
        #[arg(long)]
        stop: Option<f64>,
        /// Communication step (default: the first FMU's DefaultExperiment, else 0.001).
        #[arg(long)]
        step: Option<f64>,
        /// A connection `From.output=To.input` (repeatable). Without any: every output is
        /// connected to the input of the same name of another FMU.
        #[arg(long = "connect")]
        connections: Vec<String>,
        /// A start value `Name.parameter=value` (repeatable).
        #[arg(long = "param")]
        parameters: Vec<String>,
        /// The CSV to write.
        #[arg(short, long, default_value = "target/cosim/result.csv")]
        out: PathBuf,
        /// Do not write the SVG figure beside the CSV.
        #[arg(long)]
        no_plot: bool,
    },
    /// Export FMUs. Without --design: every design in fmu/ to target/fmu/<id>.fmu.
    Export {
        /// A design file (TOML) to export instead of the shipped ones.
        #[arg(long)]
        design: Option<PathBuf>,
        /// Output .fmu path (with --design; default target/fmu/<model_identifier>.fmu).
        #[arg(short, long)]
        output: Option<PathBuf>,
        /// The FMU binary (default: libfsmc.so beside this executable).
        #[arg(long)]
        library: Option<PathBuf>,
    },
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// `--library`, else the binary beside this executable.
fn library_or_default(library: Option<PathBuf>) -> Result<PathBuf, String> {
    library.map_or_else(find_library, Ok)
}

fn run(cli: Cli) -> Result<(), String> {
    match cli.command {
        Command::Demo { out_dir, library } => {
            let library = library_or_default(library)?;
            let summary = paper_example(
                &library,
                &PathBuf::from("fmu"),
                &PathBuf::from("target/fmu"),
                &out_dir,
            )?;
            for e in &summary.exported {
                println!("exported {} ({} variables)", e.path.display(), e.variables);
            }
            let time = |t: Option<f64>| {
                t.map_or("not within the run".to_string(), |t| format!("{t:.3} s"))
            };
            println!(
                "paper example: x0 = (1, 1), d = cos 2t, h = 1 ms, 10 s (FSMC.fmu + Plant.fmu in the project's master)"
            );
            println!(
                "  sigma_hat first reaches 0 at   {}",
                time(summary.reaching_time)
            );
            println!(
                "  |x| < 0.05 for good after      {}",
                time(summary.settle_005)
            );
            println!(
                "  |x| < 0.01 for good after      {}",
                time(summary.settle_001)
            );
            println!("  max |u|                        {:.4}", summary.max_abs_u);
            match summary.tv_per_second {
                Some(tv) => println!("  TV(u)/s on 5-10 s              {tv:.3} (delta = 16.08)"),
                None => println!("  TV(u)/s on 5-10 s              n/a"),
            }
            println!(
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
            out,
            no_plot,
        } => {
            let fmus = if fmus.is_empty() {
                vec![
                    PathBuf::from("target/fmu/FSMC.fmu"),
                    PathBuf::from("target/fmu/Plant.fmu"),
                ]
            } else {
                fmus
            };
            let request = CosimRequest {
                fmus,
                start,
                stop,
                step,
                connections,
                parameters,
                progress: true,
            };
            let trajectory = cosim(&request)?;
            let svg = out.with_extension("svg");
            write_outputs(&trajectory, &out, (!no_plot).then_some(svg.as_path()))?;
            println!(
                "{} steps, {} columns: wrote {}{}",
                trajectory.time.len().saturating_sub(1),
                trajectory.names.len() + 1,
                out.display(),
                if no_plot {
                    String::new()
                } else {
                    format!(" and {}", svg.display())
                }
            );
            Ok(())
        }
        Command::Export {
            design,
            output,
            library,
        } => {
            let library = library_or_default(library)?;
            let designs = match design {
                Some(d) => vec![d],
                None => vec![
                    PathBuf::from("fmu/FSMC.toml"),
                    PathBuf::from("fmu/Plant.toml"),
                    PathBuf::from("fmu/RemusSteering.toml"),
                    PathBuf::from("fmu/FSMC_Heading.toml"),
                ],
            };
            if output.is_some() && designs.len() != 1 {
                return Err("--output needs --design".into());
            }
            for path in designs {
                let design = DesignFile::load(&path).map_err(|e| e.to_string())?;
                let out = output.clone().unwrap_or_else(|| {
                    PathBuf::from(format!("target/fmu/{}.fmu", design.model_identifier()))
                });
                let exported = export_fmu(&design, &library, &out)?;
                println!(
                    "wrote {} (modelIdentifier {}, {} variables, GUID {})",
                    exported.path.display(),
                    exported.model_identifier,
                    exported.variables,
                    exported.guid
                );
            }
            Ok(())
        }
    }
}
