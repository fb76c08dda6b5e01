//! The command line: every command is a call into the library.

use clap::{Parser, Subcommand};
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

fn run(cli: Cli) -> Result<(), String> {
    match cli.command {
        Command::Export {
            design,
            output,
            library,
        } => {
            let library = match library {
                Some(l) => l,
                None => find_library()?,
            };
            let designs = match design {
                Some(d) => vec![d],
                None => vec![
                    PathBuf::from("fmu/FSMC.toml"),
                    PathBuf::from("fmu/Plant.toml"),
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
