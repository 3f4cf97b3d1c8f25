//! The `boundwatch` command: a thin layer over the library.

#![allow(clippy::needless_range_loop)]

mod acc;
mod campaign;
mod demo;
mod limit;
mod numerical;
mod plot;
mod report;
mod tightness;

use boundwatch::bounds::{compute_bounds, BoundMethod};
use boundwatch::config::SystemFile;
use boundwatch::design::{
    design, design_width, steady_width, DesignMethod, Formulation, GainReport, SteadyWidth, WidthSettings,
};
use boundwatch::io::load_network;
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
        /// How Theorem 4's (9c) is given to the solver, replacing the file's [design]
        /// formulation ("lmi" needs a build with the `lmi` feature).
        #[arg(long, value_parser = ["socp", "lmi"])]
        formulation: Option<String>,
    },
    /// Simulate the system file's [simulation] with the observer and the open-loop comparison.
    #[command(
        after_help = "Writes <out>/simulation.csv, simulation.svg/.png, measurements.csv and summary.json.\n\nExamples:\n  boundwatch simulate examples/numerical.toml --steps 2000 --out sim\n  boundwatch simulate examples/acc_jitter.toml --jitter 0.002 --out sim"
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
        /// Sample at k·ts + δ, δ uniform in ±SECONDS (the first sample at 0).
        #[arg(long, value_parser = parse_number, conflicts_with = "intervals")]
        jitter: Option<f64>,
        /// Sample at intervals drawn uniformly in [SHORTEST, LONGEST] seconds.
        #[arg(long, value_delimiter = ',', value_parser = parse_number, value_name = "SHORTEST,LONGEST")]
        intervals: Option<Vec<f64>>,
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
    /// Write the verified monitor as constant arrays and a state struct of known size, so that
    /// firmware runs the step with no allocator.
    #[command(
        after_help = "Covers the nominal interval observer (network bounds by IBP in f64), its verdicts, alerts and\n\
faults, and with [faults] the bank of interval observers (every member); a file with [shield],\n\
kind = \"zonotope\", CROWN or float32 bounds or a range of sampling intervals is refused with the key\n\
named. Prints the plan's constant and state bytes.\n\n\
Examples:\n  boundwatch export examples/acc_nominal.toml --format rust --out plan\n  \
boundwatch export examples/acc_nominal.toml --format c --out plan\n  \
boundwatch export examples/acc_bank.toml --format c --out bank"
    )]
    Export {
        /// System file (TOML).
        file: PathBuf,
        #[arg(long)]
        network: Option<PathBuf>,
        /// rust: boundwatch_plan.rs (static arrays, PLAN, PlanState); c: boundwatch_plan.h and
        /// boundwatch_plan.c (const arrays, boundwatch_plan, boundwatch_plan_buffers).
        #[arg(long)]
        format: String,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
    },
    /// The exact limit: the interval hull of x[K] over every history consistent with the data
    /// (a sparse LP), beside the monitor's widths and their ratios.
    #[command(
        after_help = "For plants whose network reads measured values (source = \"measurement\") or without a network.\n\
The hull of x[K] uses the samples 0..K-1; the monitor's widths are those of its record at sample K (x, and with\n\
[faults] x_tolerant against the hull over \"one unit ignored\").\n\nExample:\n  \
boundwatch simulate examples/acc.toml --steps 2000 --out sim && boundwatch limit examples/acc.toml --input sim/measurements.csv --at 150,300"
    )]
    Limit {
        /// System file (TOML).
        file: PathBuf,
        #[arg(long)]
        network: Option<PathBuf>,
        /// CSV input as the monitor reads it, or - for standard input.
        #[arg(long)]
        input: String,
        /// Sample indices K (comma-separated).
        #[arg(long, value_delimiter = ',', required = true)]
        at: Vec<u64>,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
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
        Command::Design { file, network, json, formulation } => {
            cmd_design(&file, network.as_deref(), json, formulation.as_deref())
        }
        Command::Simulate { file, network, steps, out, jitter, intervals } => {
            sample_times(jitter, intervals.as_deref())
                .and_then(|times| numerical::cmd_simulate(&file, network.as_deref(), steps, &out, times))
        }
        Command::Bounds { network, lower, upper, spec, method, precision, json } => {
            cmd_bounds(&network, &lower, &upper, spec.as_deref(), &method, &precision, json)
        }
        Command::Monitor { file, network, input, output } => cmd_monitor(&file, network.as_deref(), &input, &output),
        Command::Export { file, network, format, out } => cmd_export(&file, network.as_deref(), &format, &out),
        Command::Limit { file, network, input, at, json } => limit::run(&file, network.as_deref(), &input, &at, json),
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

impl From<boundwatch::check::InputError> for CliError {
    fn from(e: boundwatch::check::InputError) -> Self {
        CliError::Lib(e.into())
    }
}

impl From<boundwatch::design::Failure> for CliError {
    fn from(e: boundwatch::design::Failure) -> Self {
        CliError::Lib(e.into())
    }
}

pub type CliResult = Result<ExitCode, CliError>;

/// Writes `text` to `path`, naming the path on failure.
pub fn write_file(path: &Path, text: &str) -> Result<(), CliError> {
    std::fs::write(path, text).map_err(|e| CliError::Msg(format!("{}: {e}", path.display())))
}

/// CSV text of `rows` (the header first): RFC 4180, a field with a comma, a quote or a line
/// break quoted (a state named `x,1` stays one column).
pub fn csv_text<I, R>(rows: I) -> Result<String, CliError>
where
    I: IntoIterator<Item = R>,
    R: IntoIterator,
    R::Item: AsRef<[u8]>,
{
    let mut writer = csv::WriterBuilder::new().flexible(false).from_writer(Vec::new());
    for row in rows {
        writer.write_record(row).map_err(|e| CliError::Msg(format!("CSV: {e}")))?;
    }
    let bytes = writer.into_inner().map_err(|e| CliError::Msg(format!("CSV: {e}")))?;
    String::from_utf8(bytes).map_err(|e| CliError::Msg(format!("CSV: {e}")))
}

/// Creates the output folder.
pub fn make_dir(path: &Path) -> Result<(), CliError> {
    std::fs::create_dir_all(path).map_err(|e| CliError::Msg(format!("{}: {e}", path.display())))
}

/// The sampling instants `simulate` uses: `--jitter` or `--intervals SHORTEST,LONGEST`.
fn sample_times(jitter: Option<f64>, intervals: Option<&[f64]>) -> Result<boundwatch::scenario::SampleTimes, CliError> {
    use boundwatch::scenario::SampleTimes;
    match (jitter, intervals) {
        (Some(j), _) => Ok(SampleTimes::Jitter(j)),
        (None, Some([lo, hi])) => Ok(SampleTimes::Intervals(*lo, *hi)),
        (None, Some(other)) => {
            Err(CliError::Msg(format!("--intervals needs two numbers SHORTEST,LONGEST (seconds), got {}", other.len())))
        }
        (None, None) => Ok(SampleTimes::Regular),
    }
}

/// The steady widths of the Luenberger/zonotope error (docs/method.md §9.3) with the interval
/// observer's gain and with a gain designed for width, as `design` reports them.
/// `design` reports steady widths for plants with n·p up to this.
const WIDTH_REPORT_MAX: usize = 400;

struct WidthReport {
    /// The certified steady width with the interval observer's gain L (or why none).
    current: Result<SteadyWidth, String>,
    /// The gain designed for width (rows) and its certified steady width (or why none).
    designed: Result<(Vec<Vec<f64>>, SteadyWidth), String>,
}

impl WidthReport {
    /// `{"current": {...} | {"error": ...}, "designed": {"gain": [...], ...} | {"error": ...}}`.
    fn to_json(&self) -> serde_json::Value {
        let current = match &self.current {
            Ok(s) => serde_json::to_value(s).unwrap_or_default(),
            Err(e) => serde_json::json!({ "error": e }),
        };
        let designed = match &self.designed {
            Ok((l, s)) => {
                let mut v = serde_json::to_value(s).unwrap_or_default();
                v["gain"] = serde_json::json!(l);
                v
            }
            Err(e) => serde_json::json!({ "error": e }),
        };
        serde_json::json!({ "current": current, "designed": designed })
    }
}

fn width_report(model: &boundwatch::system::Model, l: &nalgebra::DMatrix<f64>) -> WidthReport {
    if model.n() * model.p() > WIDTH_REPORT_MAX {
        let skipped = format!(
            "not computed for n·p = {} > {WIDTH_REPORT_MAX} (the compass search is for small plants)",
            model.n() * model.p()
        );
        return WidthReport { current: Err(skipped.clone()), designed: Err(skipped) };
    }
    let settings = WidthSettings { start: Some(l.clone()), ..WidthSettings::default() };
    let rows = |m: &nalgebra::DMatrix<f64>| (0..m.nrows()).map(|r| m.row(r).iter().copied().collect()).collect();
    WidthReport {
        current: steady_width(model, l, settings.max_terms).map_err(|e| e.to_string()),
        designed: design_width(model, &settings).map(|g| (rows(&g.l), g.steady)).map_err(|e| e.to_string()),
    }
}

fn cmd_design(file: &Path, network: Option<&Path>, json: bool, formulation: Option<&str>) -> CliResult {
    let mut spec = SystemFile::load(file, network)?;
    if let Some(name) = formulation {
        let chosen = match name {
            "socp" => Formulation::Socp,
            "lmi" => Formulation::Lmi,
            other => return Err(CliError::Msg(format!("--formulation: \"{other}\" is neither \"socp\" nor \"lmi\""))),
        };
        chosen.check_available("--formulation")?;
        match &mut spec.design {
            DesignMethod::Hinf(s) => s.formulation = chosen,
            _ => {
                return Err(CliError::Msg(format!(
                    "--formulation: is only used with [design] method = \"hinf\" ({})",
                    file.display()
                )))
            }
        }
    }
    let gain = design(&spec.model, &spec.design)?;
    let report = GainReport::from(&gain);
    let widths = width_report(&spec.model, gain.l());
    if json {
        let mut value = serde_json::to_value(&report).map_err(|e| CliError::Msg(e.to_string()))?;
        value["steady_width"] = widths.to_json();
        println!("{}", serde_json::to_string_pretty(&value).map_err(|e| CliError::Msg(e.to_string()))?);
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
            if !s.fallback_from.is_empty() {
                println!("  (a fallback: {} gave no gain that verifies)", s.fallback_from.join(", "));
            }
        }
    }
    if !json {
        print_widths(&spec.state_names, &widths);
    }
    Ok(ExitCode::SUCCESS)
}

fn print_widths(states: &[String], widths: &WidthReport) {
    println!("steady-state interval width of the Luenberger/zonotope error e⁺ = (A − LC) e + w + E d − L v");
    println!("(certified upper bounds, the tail after the summed powers included):");
    match &widths.designed {
        Ok((l, _)) => {
            println!("gain designed for width (no sign condition on A − LC):");
            for row in l {
                println!("  {}", row.iter().map(|v| format!("{v:>10.5}")).collect::<Vec<_>>().join(" "));
            }
        }
        Err(e) => println!("gain designed for width: none ({e})"),
    }
    println!("  {:<12} {:>14} {:>14}", "state", "this gain", "width gain");
    let show = |w: &Result<SteadyWidth, String>, i: usize| match w {
        Ok(s) => format!("{:>14.4e}", s.width[i]),
        Err(_) => format!("{:>14}", "unbounded"),
    };
    let designed = widths.designed.as_ref().map(|(_, s)| s.clone()).map_err(|e| e.clone());
    for (i, name) in states.iter().enumerate() {
        println!("  {name:<12} {} {}", show(&widths.current, i), show(&designed, i));
    }
    for (label, w) in [("this gain", &widths.current), ("width gain", &designed)] {
        match w {
            Ok(s) => println!(
                "  {label}: {} powers, ‖|M^T|‖∞ ≤ {:.3e}, spectral radius of A − LC ≤ {:.4e}",
                s.terms, s.tail_norm, s.spectral_radius
            ),
            Err(e) => println!("  {label}: {e}"),
        }
    }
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
            (b.lower().to_vec(), b.upper().to_vec(), path.display().to_string())
        }
        None => (lower.to_vec(), upper.to_vec(), "--lower/--upper".to_string()),
    };
    let (lo, hi) = compute_bounds(&net, &lower, &upper, method).map_err(|e| match e {
        boundwatch::check::InputError::Invalid { at, problem } => CliError::Msg(format!("{source} ({at}): {problem}")),
        other => CliError::from(other),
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

fn cmd_export(file: &Path, network: Option<&Path>, format: &str, out: &Path) -> CliResult {
    if format != "rust" && format != "c" {
        return Err(CliError::Msg(format!("--format: unknown format '{format}' (known: rust, c)")));
    }
    let spec = SystemFile::load(file, network)?;
    let gain = design(&spec.model, &spec.design)?;
    let export = boundwatch::plan::export::Export::new(&spec, &gain)?;
    if format == "c" && export.has_shield() {
        return Err(CliError::Msg("shield: export --format c does not write the shield yet: use --format rust".into()));
    }
    let source = file.file_name().map_or_else(|| file.display().to_string(), |n| n.to_string_lossy().into_owned());
    make_dir(out)?;
    let (constants, state) = if format == "rust" {
        let path = out.join("boundwatch_plan.rs");
        write_file(&path, &export.rust_source(&source))?;
        println!("wrote {}", path.display());
        export.memory()
    } else {
        let c = boundwatch_plan_c::write::c_source(&export, &source);
        for (name, text) in [("boundwatch_plan.h", &c.header), ("boundwatch_plan.c", &c.source)] {
            let path = out.join(name);
            write_file(&path, text)?;
            println!("wrote {}", path.display());
        }
        (c.constant_bytes, c.state_bytes)
    };
    println!("constant bytes: {constants}");
    println!("state bytes: {state}");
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
    // (the stream's output is Send, as the library can write it from a second thread: stdout
    // unlocked, locked per 64 KiB write)
    let writer: Box<dyn std::io::Write + Send> = if output == "-" {
        Box::new(std::io::stdout())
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
