//! `iodsim`: the command line of iodsim.

use clap::{Parser, Subcommand, ValueEnum};
use iodsim_scenarios::run::{run, RunOptions};
use iodsim_scenarios::scenario::{build, jsonc, load, Options};
use iodsim_scenarios::{introspection, resolve_paths, Format};
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "iodsim", version, about = "Internet of Drones simulator (IoD-Sim compatible)")]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scenario file (without FILE: the built-in default mission) and write its results folder.
    Run {
        /// The scenario file (JSON with comments); omit to run the default mission.
        file: Option<std::path::PathBuf>,
        /// Put the results folder under DIR instead of the file's resultsPath.
        #[arg(long, value_name = "DIR")]
        results_dir: Option<std::path::PathBuf>,
        /// Global seed (RngSeed; IoD-Sim uses 33).
        #[arg(long, default_value_t = 33)]
        seed: u32,
        /// Run number (RngRun).
        #[arg(long, default_value_t = 1)]
        run: u64,
        /// No progress lines.
        #[arg(long)]
        quiet: bool,
        /// Reproduce IoD-Sim's mobility and energy numerics, defects included (docs/differences.md).
        #[arg(long)]
        reference_compat: bool,
    },
    /// Read and validate an IoD-Sim scenario file without running it; lists every problem.
    Check {
        /// The scenario file (JSON with comments).
        file: std::path::PathBuf,
    },
    /// List every registered type with its attributes and trace sources.
    Introspect {
        /// Output format.
        #[arg(long, value_enum, default_value = "text")]
        format: FormatArg,
        /// Resolve a config path on the built-in example world and print the matches instead.
        #[arg(long, value_name = "PATH")]
        paths: Option<String>,
    },
}

#[derive(Clone, Copy, ValueEnum)]
enum FormatArg {
    Text,
    Json,
    Markdown,
}

/// The default mission, embedded in the binary.
const DEFAULT_SCENARIO: &str = include_str!("../default.json");

fn run_scenario(file: Option<&std::path::Path>, options: RunOptions, scenario_options: Options) -> ExitCode {
    let label = file.map_or_else(|| "<default mission>".to_string(), |f| f.display().to_string());
    let built = match file {
        Some(f) => load(f, scenario_options).map_err(|e| e.to_string()),
        None => jsonc::parse(DEFAULT_SCENARIO).map_err(|e| format!("{label}: {e}")).and_then(|doc| {
            build(&doc, std::path::Path::new(&label), scenario_options).map_err(|e| e.to_string())
        }),
    };
    let mut scenario = match built {
        Ok(s) => s,
        Err(e) => {
            eprint!("{e}");
            return ExitCode::FAILURE;
        }
    };
    if scenario.dry_run {
        println!("{label}: dry run, scenario {:?} built; nothing simulated", scenario.name);
        return ExitCode::SUCCESS;
    }
    let name = scenario.name.clone();
    match run(&mut scenario, &options) {
        Ok(summary) => {
            // Every file is complete and the process ends next: taking the world apart object
            // by object would only delay the exit (a few tenths of a millisecond in paper_s1).
            std::mem::forget(scenario);
            println!(
                "{name}: {:.1} simulated seconds, {} events in {:.3} s wall time",
                summary.simulated_seconds, summary.events, summary.wall_seconds
            );
            println!("results in {}", summary.results.display());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: cannot write the results: {e}");
            ExitCode::FAILURE
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Some(Command::Check { file }) => match load(&file, Options::default()) {
            Ok(s) => {
                println!(
                    "{}: scenario {:?} is valid ({}, {}, {}, {} s)",
                    file.display(),
                    s.name,
                    count(s.drones.len(), "drone"),
                    count(s.zsps.len(), "ZSP"),
                    count(s.remotes.len(), "remote"),
                    s.duration.as_secs_f64()
                );
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprint!("{e}");
                ExitCode::FAILURE
            }
        },
        Some(Command::Introspect { paths: Some(path), .. }) => match resolve_paths(&path) {
            Ok(out) => {
                print!("{out}");
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::FAILURE
            }
        },
        Some(Command::Introspect { format, paths: None }) => {
            let format = match format {
                FormatArg::Text => Format::Text,
                FormatArg::Json => Format::Json,
                FormatArg::Markdown => Format::Markdown,
            };
            print!("{}", introspection(format));
            ExitCode::SUCCESS
        }
        Some(Command::Run { file, results_dir, seed, run, quiet, reference_compat }) => run_scenario(
            file.as_deref(),
            RunOptions { results_dir, progress: !quiet, ..RunOptions::default() },
            Options { seed, run, reference_compat },
        ),
        None => run_scenario(None, RunOptions::default(), Options::default()),
    }
}

/// `1 drone`, `3 drones`.
fn count(n: usize, noun: &str) -> String {
    format!("{n} {noun}{}", if n == 1 { "" } else { "s" })
}
