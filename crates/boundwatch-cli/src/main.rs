//! The `boundwatch` command: a thin layer over the library.

#![allow(clippy::needless_range_loop)]

mod acc;
mod campaign;
mod demo;
mod numerical;
mod plot;
mod report;

use boundwatch::bounds::{compute_bounds, BoundMethod};
use boundwatch::design::{design, GainReport};
use boundwatch::io::{load_network, SystemFile};
use boundwatch::network::Precision;
use clap::{Parser, Subcommand};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "boundwatch",
    version,
    about = "Sound interval observers and run-time monitors for neural-network-enabled control systems"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Design (or verify) the observer gain of a system file and print it.
    #[command(
        after_help = "The system file is TOML (docs/system-file.md); --network takes .json, .onnx or .nnet.\n\nExample:\n  boundwatch design examples/acc.toml --json"
    )]
    Design {
        /// System file (TOML).
        file: PathBuf,
        /// Replace the file's network.
        #[arg(long)]
        network: Option<PathBuf>,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Simulate the system file's [simulation] with the observer and the open-loop comparison.
    #[command(
        after_help = "Writes <out>/simulation.csv, simulation.svg/.png and summary.json.\n\nExample:\n  boundwatch simulate examples/numerical.toml --steps 2000 --out sim"
    )]
    Simulate {
        file: PathBuf,
        #[arg(long)]
        network: Option<PathBuf>,
        /// Number of steps (default: the file's simulation.steps).
        #[arg(long)]
        steps: Option<usize>,
        /// Output folder for CSV, figures and summary.
        #[arg(long, default_value = "boundwatch-sim")]
        out: PathBuf,
    },
    /// Sound output bounds of a network over an input box (--lower/--upper, or --spec).
    #[command(
        after_help = "Networks: .json (this project's format), .onnx (dense Gemm/MatMul/Add and activations), .nnet.\n\nExamples:\n  boundwatch bounds examples/acc_controller.json --lower 30,1.4,20,40,-1 --upper 30,1.4,21,41,1\n  boundwatch bounds net.onnx --spec prop.vnnlib --method crown --json\n  boundwatch bounds net.onnx --lower 1,0 --upper 1.175,0.2 --method crown --precision f32"
    )]
    Bounds {
        /// Network file: .json, .onnx or .nnet (chosen by extension).
        network: PathBuf,
        /// Lower corner, comma-separated (negative values and spaces allowed: "-1, 0, 2.5").
        #[arg(long, value_delimiter = ',', allow_hyphen_values = true, value_parser = parse_number,
              required_unless_present = "spec")]
        lower: Vec<f64>,
        /// Upper corner, comma-separated.
        #[arg(long, value_delimiter = ',', allow_hyphen_values = true, value_parser = parse_number,
              required_unless_present = "spec")]
        upper: Vec<f64>,
        /// Take the box from a VNN-LIB property's input constraints instead.
        #[arg(long, conflicts_with_all = ["lower", "upper"])]
        spec: Option<PathBuf>,
        /// Bound method: ibp or crown.
        #[arg(long, default_value = "ibp")]
        method: String,
        /// What the bounds contain: f64, the real-valued network with the file's weights, or
        /// f32, every float32 evaluation of it (any summation order, with or without FMA).
        #[arg(long, default_value = "f64")]
        precision: String,
        #[arg(long)]
        json: bool,
    },
    /// Monitor a measurement stream: CSV rows t,y1..yp[,u1..um] in, one JSON line per row out.
    #[command(
        after_help = "Input: CSV t,y1..yp[,u1..um] with an optional header and # comments (docs/system-file.md).\nWith [faults] in the file the bank of observers runs (x_tolerant, suspects, excluded); with [shield],\nheader columns candidate[0].. carry the candidate commands and each record the shield's decision.\nOutput: one JSON record per row, or {\"line\": N, \"error\": ...} for a rejected row.\n\nExample:\n  boundwatch simulate examples/acc.toml --out sim && boundwatch monitor examples/acc.toml --input sim/measurements.csv"
    )]
    Monitor {
        /// System file (TOML).
        file: PathBuf,
        #[arg(long)]
        network: Option<PathBuf>,
        /// CSV input, or - for standard input.
        #[arg(long)]
        input: String,
        /// JSON-lines output, or - for standard output (the default).
        #[arg(long, default_value = "-")]
        output: String,
    },
    /// Run every paper experiment and write the report.
    #[command(
        after_help = "--controller and --compare take .json, .onnx or .nnet. Case 3 (runtime assurance) always \
compares the file's controller with the project's ReLU controller (examples/acc_controller_relu.json).\n\n\
Examples:\n  boundwatch demo --out boundwatch-demo\n  \
boundwatch demo --compare ../shared/models/acc_tanh20_xiang.onnx\n  \
boundwatch demo --out boundwatch-demo --controller ../shared/models/acc_tanh20_xiang.onnx"
    )]
    Demo {
        /// Output folder.
        #[arg(long, default_value = "boundwatch-demo")]
        out: PathBuf,
        /// Run the ACC case study with this controller network instead of the shipped one
        /// (for example the paper's, as .onnx, .nnet or .json).
        #[arg(long, alias = "network")]
        controller: Option<PathBuf>,
        /// Also run Case 3 (alerts and the shield) with this controller; repeatable.
        #[arg(long, value_name = "PATH")]
        compare: Vec<PathBuf>,
    },
    /// Random closed-loop runs: containment of the observer, or with --shield the ACC's
    /// runtime assurance against randomised leads.
    Campaign(campaign::CampaignArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Design { file, network, json } => cmd_design(&file, network.as_deref(), json),
        Command::Simulate { file, network, steps, out } => {
            numerical::cmd_simulate(&file, network.as_deref(), steps, &out)
        }
        Command::Bounds { network, lower, upper, spec, method, precision, json } => {
            cmd_bounds(&network, &lower, &upper, spec.as_deref(), &method, &precision, json)
        }
        Command::Monitor { file, network, input, output } => cmd_monitor(&file, network.as_deref(), &input, &output),
        Command::Demo { out, controller, compare } => demo::run(&out, controller.as_deref(), &compare),
        Command::Campaign(args) => campaign::run(&args),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

/// A number of a comma-separated list; spaces around it are allowed.
fn parse_number(text: &str) -> Result<f64, String> {
    let t = text.trim();
    t.parse::<f64>().map_err(|_| format!("'{t}' is not a number"))
}

/// Errors of the CLI: the library's, or a message of its own.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    #[error(transparent)]
    Lib(#[from] boundwatch::Error),
    #[error("{0}")]
    Msg(String),
}

pub type CliResult = Result<ExitCode, CliError>;

/// Writes `text` to `path`, naming the path on failure.
pub fn write_file(path: &Path, text: &str) -> Result<(), CliError> {
    std::fs::write(path, text).map_err(|e| CliError::Msg(format!("{}: {e}", path.display())))
}

/// Creates the output folder.
pub fn make_dir(path: &Path) -> Result<(), CliError> {
    std::fs::create_dir_all(path).map_err(|e| CliError::Msg(format!("{}: {e}", path.display())))
}

fn cmd_design(file: &Path, network: Option<&Path>, json: bool) -> CliResult {
    let spec = SystemFile::load(file, network)?;
    let gain = design(&spec.model, &spec.design)?;
    let report = GainReport::from(&gain);
    if json {
        println!("{}", serde_json::to_string_pretty(&report).map_err(|e| CliError::Msg(e.to_string()))?);
    } else {
        println!("{}", if spec.name.is_empty() { file.display().to_string() } else { spec.name.clone() });
        println!("gain L (n×p):");
        for row in &report.gain {
            println!("  {}", row.iter().map(|v| format!("{v:>10.5}")).collect::<Vec<_>>().join(" "));
        }
        if let Some(rho) = report.rho {
            println!("rho = {rho:.5}   (H∞ gain ≤ √ρ = {:.5})", rho.sqrt());
        }
        println!("A − LC (n×n):");
        for row in &report.ao {
            println!("  {}", row.iter().map(|v| format!("{v:>11.4e}")).collect::<Vec<_>>().join(" "));
        }
        println!("spectral radius of |A − LC| ≤ {:.4e} (certified upper bound)", report.spectral_radius);
        println!("spectral radius with the network coupling ≤ {:.4e}", report.coupled_spectral_radius);
        println!("min entry of A − LC = {:.3e}", report.min_ao);
        if let Some(gamma) = report.gamma {
            println!("gamma = {gamma:.5}   (ℓ1 gain of the width dynamics < γ)");
        }
        if let Some(s) = &report.solve {
            println!(
                "solver: {}{} {} after {} iterations ({} attempt(s){}, {:.3} s)",
                s.method,
                s.formulation.as_ref().map(|f| format!(" ({f})")).unwrap_or_default(),
                s.status,
                s.iterations,
                s.attempts,
                if s.balanced { ", balanced plant" } else { "" },
                s.solve_seconds
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn cmd_bounds(
    network: &Path,
    lower: &[f64],
    upper: &[f64],
    spec: Option<&Path>,
    method: &str,
    precision: &str,
    json: bool,
) -> CliResult {
    let method = BoundMethod::from_name(method, "--method")?;
    let precision = Precision::from_name(precision, "--precision")?;
    let net = load_network(network)?.with_precision(precision);
    let (lower, upper, source) = match spec {
        Some(path) => {
            let b = boundwatch::io::vnnlib::load_vnnlib(path)?;
            (b.lower, b.upper, path.display().to_string())
        }
        None => (lower.to_vec(), upper.to_vec(), "--lower/--upper".to_string()),
    };
    let (lo, hi) = compute_bounds(&net, &lower, &upper, method).map_err(|e| match e {
        boundwatch::Error::Invalid { at, problem } => CliError::Msg(format!("{source} ({at}): {problem}")),
        other => CliError::Lib(other),
    })?;
    if json {
        println!("{}", serde_json::json!({"lower": lo, "upper": hi}));
    } else {
        for (i, (l, u)) in lo.iter().zip(&hi).enumerate() {
            println!("output {i}: [{l:.9}, {u:.9}]");
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn cmd_monitor(file: &Path, network: Option<&Path>, input: &str, output: &str) -> CliResult {
    let spec = SystemFile::load(file, network)?;
    let gain = design(&spec.model, &spec.design)?;
    // the bank of observers runs when the file declares [faults]
    let runtime = boundwatch::runtime::Runtime::from_system_file(&spec, &gain)?;
    let reader: Box<dyn std::io::Read> = if input == "-" {
        Box::new(std::io::stdin().lock())
    } else {
        Box::new(std::fs::File::open(input).map_err(|e| CliError::Msg(format!("{input}: {e}")))?)
    };
    let writer: Box<dyn std::io::Write> = if output == "-" {
        Box::new(std::io::stdout().lock())
    } else {
        Box::new(std::fs::File::create(output).map_err(|e| CliError::Msg(format!("{output}: {e}")))?)
    };
    let reader = std::io::BufReader::with_capacity(1 << 16, reader);
    let writer = std::io::BufWriter::with_capacity(1 << 16, writer);
    let stats = boundwatch::runtime::run_stream_with(runtime, reader, writer).map_err(|e| match e {
        // a header the monitor cannot follow, a line too long: name the input
        boundwatch::Error::Parse { at, problem } => CliError::Msg(format!("{input}, {at}: {problem}")),
        other => CliError::Lib(other),
    })?;
    eprintln!("{} records, {} rows rejected", stats.records, stats.errors);
    Ok(ExitCode::SUCCESS)
}
