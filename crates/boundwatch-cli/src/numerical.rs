//! `simulate`, and the files, figure and summary of a simulation (the demo's numerical example,
//! Figure 1, among them).

use crate::plot::{self, Figure, Panel, Series};
use crate::{csv_text, make_dir, write_file, CliError, CliResult};
use boundwatch::config::SystemFile;
use boundwatch::design::{design, Gain};
use boundwatch::scenario::{simulate_at, SampleTimes, Simulation};
use std::path::Path;
use std::process::ExitCode;

/// The result of one simulated system file, for the report.
pub struct Outcome {
    pub gain: Gain,
    pub sim: Simulation,
    pub svg: String,
}

/// Designs, simulates `steps` steps (the `[simulation]` section's count without) with the plant
/// sampled at `times` (the truth of a continuous plant advances by the actual intervals) and
/// [`write`]s the outputs into `out`.
pub fn run_at(
    spec: SystemFile,
    steps: Option<usize>,
    out: &Path,
    prefix: &str,
    title: &str,
    times: SampleTimes,
) -> Result<Outcome, CliError> {
    let sim_spec = spec.simulation.clone().ok_or_else(|| {
        CliError::Msg(format!("{title}: the system file has no [simulation] section (see docs/system-file.md)"))
    })?;
    let steps = steps.unwrap_or(sim_spec.steps);
    if steps == 0 {
        return Err(CliError::Msg("--steps must be at least 1".into()));
    }
    let gain = design(&spec.model, &spec.design)?;
    let instants = times.instants(spec.model.ts, steps, sim_spec.seed)?;
    let sim = simulate_at(&spec.model, &gain, spec.options, &sim_spec, steps, &instants, spec.continuous.as_ref())?;
    let svg = write(&spec, &sim, out, prefix, title)?;
    Ok(Outcome { gain, sim, svg })
}

/// Writes a simulation of `spec` into `out`: `<prefix>.csv`, `measurements.csv` and the figure
/// `<prefix>.svg/.png`; returns the figure's SVG.
pub fn write(spec: &SystemFile, sim: &Simulation, out: &Path, prefix: &str, title: &str) -> Result<String, CliError> {
    make_dir(out)?;
    write_file(&out.join(format!("{prefix}.csv")), &csv(spec, sim)?)?;
    write_file(&out.join("measurements.csv"), &measurements(spec, sim)?)?;
    let fig = figure(spec, sim, title);
    plot::write(&fig, &out.join(prefix)).map_err(CliError::Msg)
}

/// The measured outputs as the `monitor` command reads them: `t,y1,…,yp` (u is left to its
/// bounds, as the simulation's observer does); names are quoted where CSV needs it.
fn measurements(spec: &SystemFile, sim: &Simulation) -> Result<String, CliError> {
    let header = std::iter::once("t".to_string()).chain(spec.output_names.iter().cloned()).collect::<Vec<_>>();
    let tr = &sim.trace;
    let rows =
        tr.time.iter().zip(&tr.measured).map(|(t, y)| {
            std::iter::once(format!("{t:?}")).chain(y.iter().map(|v| format!("{v:?}"))).collect::<Vec<_>>()
        });
    csv_text(std::iter::once(header).chain(rows))
}

fn csv(spec: &SystemFile, sim: &Simulation) -> Result<String, CliError> {
    let mut header = vec!["t".to_string()];
    for name in &spec.state_names {
        for suffix in ["", "_lower", "_upper", "_open_lower", "_open_upper"] {
            header.push(format!("{name}{suffix}"));
        }
    }
    let tr = &sim.trace;
    let rows = (0..tr.time.len()).map(|k| {
        let mut row = vec![tr.time[k].to_string()];
        for i in 0..spec.state_names.len() {
            for v in [tr.truth[k][i], tr.lower[k][i], tr.upper[k][i], tr.open_lower[k][i], tr.open_upper[k][i]] {
                row.push(v.to_string());
            }
        }
        row
    });
    csv_text(std::iter::once(header).chain(rows))
}

fn figure(spec: &SystemFile, sim: &Simulation, title: &str) -> Figure {
    let tr = &sim.trace;
    let panels = spec
        .state_names
        .iter()
        .enumerate()
        .map(|(i, name)| Panel {
            title: format!("{name}: true state and sound intervals"),
            y_label: format!("{name} (state units)"),
            time: tr.time.clone(),
            series: vec![
                Series::Band {
                    name: "open loop (L = 0)".into(),
                    lower: plot::column(&tr.open_lower, i),
                    upper: plot::column(&tr.open_upper, i),
                    color: plot::COMPARISON,
                    fill: 0.15,
                },
                Series::Band {
                    name: "interval observer".into(),
                    lower: plot::column(&tr.lower, i),
                    upper: plot::column(&tr.upper, i),
                    color: plot::OBSERVER,
                    fill: 0.35,
                },
                Series::Line {
                    name: "true state".into(),
                    values: plot::column(&tr.truth, i),
                    color: plot::TRUTH,
                    width: 1,
                },
            ],
            y_range: None,
        })
        .collect();
    Figure { title: title.to_string(), panels }
}

/// Prints the design and simulation numbers.
pub fn print_summary(o: &Outcome) {
    if let Some(rho) = o.gain.rho() {
        println!(
            "  design: rho = {rho:.5}, spectral radius |A − LC| = {:.3e}, with network coupling = {:.4}",
            o.gain.spectral_radius(),
            o.gain.coupled_spectral_radius()
        );
    }
    println!(
        "  simulation: {} steps, {} containment violations (open loop: {}), mean width {:.4} vs open loop {:.4} (ratio {:.4})",
        o.sim.trace.time.len(),
        o.sim.violations,
        o.sim.open_violations,
        o.sim.mean_width,
        o.sim.open_mean_width,
        o.sim.mean_width_ratio
    );
}

pub fn cmd_simulate(
    file: &Path,
    network: Option<&Path>,
    steps: Option<usize>,
    out: &Path,
    times: SampleTimes,
) -> CliResult {
    let spec = SystemFile::load(file, network)?;
    let title = if spec.name.is_empty() { file.display().to_string() } else { spec.name.clone() };
    let o = run_at(spec, steps, out, "simulation", &title, times)?;
    let summary = serde_json::json!({
        "violations": o.sim.violations,
        "open_loop_violations": o.sim.open_violations,
        "mean_width": o.sim.mean_width,
        "open_loop_mean_width": o.sim.open_mean_width,
        "mean_width_ratio_vs_open_loop": o.sim.mean_width_ratio,
        "rho": o.gain.rho(),
        "spectral_radius": o.gain.spectral_radius(),
    });
    write_file(&out.join("summary.json"), &format!("{summary:#}\n"))?;
    println!("{title}");
    print_summary(&o);
    println!(
        "  wrote {}, simulation.svg, simulation.png, measurements.csv (for `boundwatch monitor`), summary.json",
        out.join("simulation.csv").display()
    );
    Ok(if o.sim.violations == 0 && o.sim.open_violations == 0 { ExitCode::SUCCESS } else { ExitCode::FAILURE })
}
