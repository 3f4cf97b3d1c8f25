//! `boundwatch limit`: the exact hull of x[K] (docs/method.md §9.1) beside the monitor's widths.

use crate::{CliError, CliResult};
use boundwatch::config::SystemFile;
use boundwatch::design::design;
use boundwatch::limit::{limit, Limit, LimitSettings, Sample};
use boundwatch::runtime::{collect_stream, Runtime};
use serde::Serialize;
use std::path::Path;
use std::process::ExitCode;

/// Widths of one estimate beside the hull's, per state.
#[derive(Serialize)]
struct Comparison {
    /// Hull widths (primal values).
    limit: Vec<f64>,
    /// The monitor's widths.
    monitor: Vec<f64>,
    /// monitor / limit.
    ratio: Vec<f64>,
}

impl Comparison {
    fn new(limit: Vec<f64>, monitor: Vec<f64>) -> Comparison {
        let ratio = monitor.iter().zip(&limit).map(|(m, l)| m / l).collect();
        Comparison { limit, monitor, ratio }
    }
}

/// One K of the report.
#[derive(Serialize)]
struct AtK {
    k: u64,
    /// Nominal: the hull with every channel trusted against the record's `x`.
    x: Option<Comparison>,
    /// With [faults]: the hull over "unit i ignored" against `x_tolerant`.
    x_tolerant: Option<Comparison>,
    /// The full LP output (ends with their dual values, violations, statuses).
    detail: Limit,
}

#[derive(Serialize)]
struct Report {
    states: Vec<String>,
    /// The units whose "ignored" hypotheses the tolerant hull covers.
    units: Vec<String>,
    at: Vec<AtK>,
}

fn widths(lower: &[f64], upper: &[f64]) -> Vec<f64> {
    lower.iter().zip(upper).map(|(l, u)| u - l).collect()
}

/// Runs the monitor over `input`, then the limit at every K of `at`.
pub fn run(file: &Path, network: Option<&Path>, input: &str, at: &[u64], json: bool) -> CliResult {
    let spec = SystemFile::load(file, network)?;
    let gain = design(&spec.model, &spec.design)?;
    let runtime = Runtime::from_system_file(&spec, &gain)?;
    let reader: Box<dyn std::io::Read> = if input == "-" {
        Box::new(std::io::stdin().lock())
    } else {
        Box::new(std::fs::File::open(input).map_err(|e| CliError::Msg(format!("{input}: {e}")))?)
    };
    let (rows, stats) = collect_stream(runtime, std::io::BufReader::new(reader)).map_err(|e| match e {
        boundwatch::Error::Parse { at, problem } => CliError::Msg(format!("{input}, {at}: {problem}")),
        other => CliError::Lib(other),
    })?;
    if stats.errors > 0 {
        eprintln!("{input}: {} rows rejected (treated as missing samples)", stats.errors);
    }
    let samples: Vec<Sample> = rows.iter().map(|r| r.sample.clone()).collect();
    // the hypotheses of one faulty unit: the [faults] groups and every other channel
    let p = spec.model.p();
    let mut units: Vec<(String, Vec<usize>)> = Vec::new();
    if let Some(faults) = &spec.faults {
        units.extend(faults.groups.iter().map(|g| (g.name.clone(), g.channels.clone())));
    }
    for c in 0..p {
        if !units.iter().any(|(_, ch)| ch.contains(&c)) {
            units.push((spec.output_names[c].clone(), vec![c]));
        }
    }
    let channels: Vec<Vec<usize>> = units.iter().map(|(_, c)| c.clone()).collect();
    let settings = LimitSettings::default();
    let mut report = Report {
        states: spec.state_names.clone(),
        units: units.iter().map(|(n, _)| n.clone()).collect(),
        at: Vec::new(),
    };
    for &k in at {
        let record = rows
            .iter()
            .find(|r| r.record.index() == k)
            .map(|r| &r.record)
            .ok_or_else(|| CliError::Msg(format!("--at {k}: the input has no accepted row at sample {k}")))?;
        let started = std::time::Instant::now();
        let lim = limit(&spec.model, &samples, k, &channels, &settings)?;
        eprintln!(
            "K = {k}: {} LPs in {:.2} s",
            (channels.len() + 1) * (2 * spec.model.n() + 1),
            started.elapsed().as_secs_f64()
        );
        let x =
            lim.nominal.as_ref().map(|h| Comparison::new(h.widths(), widths(record.x().lower(), record.x().upper())));
        let x_tolerant = match (record.x_tolerant(), lim.tolerant()) {
            (Some(t), Some((lo, hi))) => Some(Comparison::new(widths(&lo, &hi), widths(t.lower(), t.upper()))),
            _ => None,
        };
        report.at.push(AtK { k, x, x_tolerant, detail: lim });
    }
    if json {
        println!("{}", serde_json::to_string_pretty(&report).map_err(|e| CliError::Msg(e.to_string()))?);
        return Ok(ExitCode::SUCCESS);
    }
    for entry in &report.at {
        println!("K = {} (the hull of x[{}] given samples 0..{})", entry.k, entry.k, entry.k.saturating_sub(1));
        let print = |label: &str, c: &Option<Comparison>, missing: &str| match c {
            None => println!("  {label}: {missing}"),
            Some(c) => {
                println!("  {label:<12} {:>12} {:>12} {:>9}", "limit", "monitor", "ratio");
                for (i, name) in report.states.iter().enumerate() {
                    println!("  {name:<12} {:>12.4e} {:>12.4e} {:>9.2}", c.limit[i], c.monitor[i], c.ratio[i]);
                }
            }
        };
        print("x", &entry.x, "the data contradict the model (no consistent history)");
        if spec.faults.is_some() {
            print("x_tolerant", &entry.x_tolerant, "every hypothesis of one faulty unit is refuted");
        }
        let worst = entry
            .detail
            .nominal
            .iter()
            .chain(entry.detail.ignoring.iter().filter_map(|(_, h)| h.as_ref()))
            .map(|h| h.violation())
            .fold(0.0, f64::max);
        let unsolved = entry
            .detail
            .nominal
            .iter()
            .chain(entry.detail.ignoring.iter().filter_map(|(_, h)| h.as_ref()))
            .any(|h| !h.solved());
        println!(
            "  LP accuracy: largest constraint violation {worst:.1e}{}",
            if unsolved { "; some LPs did not reach the requested accuracy (see --json)" } else { "" }
        );
    }
    Ok(ExitCode::SUCCESS)
}
