//! `boundwatch demo`: every paper experiment, the report, the figures, the data, the summary.

use crate::report::{count, esc, page, table, Section};
use crate::{acc, numerical};
use crate::{make_dir, write_file, CliError, CliResult};
use boundwatch::config::SystemFile;
use boundwatch::io::load_network;
use boundwatch_study as study;
use boundwatch_study::acc::{Controller, H_SAFE};
use boundwatch_study::numerical::{PAPER_L_POS, PAPER_RHO};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

fn fmt_rows(m: &nalgebra::DMatrix<f64>) -> String {
    (0..m.nrows())
        .map(|r| format!("[{}]", m.row(r).iter().map(|v| format!("{v:.5}")).collect::<Vec<_>>().join(", ")))
        .collect::<Vec<_>>()
        .join("; ")
}

/// A matrix the paper prints, scaled: "[a, b; c, d]".
fn fmt_paper(m: &[[f64; 2]; 2], scale: f64) -> String {
    let rows: Vec<String> =
        m.iter().map(|r| r.iter().map(|v| (scale * v).to_string()).collect::<Vec<_>>().join(", ")).collect();
    format!("[{}]", rows.join("; "))
}

pub fn run(out: &Path, controller: Option<&Path>, compare: &[PathBuf]) -> CliResult {
    // every input is checked before anything is written
    let (acc_spec, primary, controllers) = acc_inputs(controller, compare)?;
    make_dir(out)?;
    let bar = ProgressBar::new(2 + 3 + 2 * (1 + controllers.len() as u64));
    bar.set_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} {msg}").unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar.set_message("numerical example");
    let spec = study::numerical::system_file()?;
    let example = study::numerical::run(&spec)?;
    let svg = numerical::write(
        &spec,
        &example.sim,
        out,
        "figure1",
        "Figure 1: numerical example, states and their intervals",
    )?;
    let numerical_passed = example.passed();
    let num = numerical::Outcome { gain: example.gain, sim: example.sim, svg };
    bar.inc(1);
    let mut sections = vec![numerical_section(&num)];
    bar.set_message("ACC case study");
    let acc = acc::run_all(&acc_spec, &primary, &controllers, out, &bar)?;
    sections.extend(acc.sections);
    bar.finish_and_clear();
    sections.push(crate::tightness::run(&acc_spec, &num, &acc.study, out)?);
    let g = &num.gain;
    let study = &acc.study;
    let summary = serde_json::json!({
        "numerical": {
            "violations": num.sim.violations,
            "open_loop_violations": num.sim.open_violations,
            "mean_width_ratio_vs_open_loop": num.sim.mean_width_ratio,
            "rho": g.rho(),
            "spectral_radius": g.spectral_radius(),
        },
        "acc": {
            "controller": controller.map(|p| p.display().to_string()).unwrap_or_else(|| study::acc::inputs::CONTROLLER_PATH.into()),
            "study": study,
        }
    });
    write_file(&out.join("summary.json"), &format!("{summary:#}\n"))?;
    let intro = format!(
        "<p>{}</p>",
        esc("Every interval below is sound: it contains the true value whenever the stated bounds hold, with floating-point \
             rounding accounted for. Figures are also written as PNG and SVG files; the data behind them as CSV.")
    );
    write_file(&out.join("report.html"), &page("boundwatch: the paper's experiments", &intro, &sections))?;

    println!("Numerical example (paper §5.1)");
    numerical::print_summary(&num);
    print_acc(study);
    println!("wrote {}/report.html, summary.json, figures (.svg, .png) and the CSV data", out.display());
    let sound = numerical_passed && study.checks.passed();
    if sound {
        Ok(ExitCode::SUCCESS)
    } else {
        Err(CliError::Msg("a soundness check failed (see the summary above)".into()))
    }
}

/// The ACC system file with the chosen controller, its name, and the controllers Case 3
/// compares it with (the project's ReLU controller and every `--compare`), all checked.
fn acc_inputs(
    controller: Option<&Path>,
    compare: &[PathBuf],
) -> Result<(SystemFile, String, Vec<Controller>), CliError> {
    let acc_spec = study::acc::inputs::system_file(controller.map(load_network).transpose()?)?;
    let primary = match controller {
        Some(path) => path.display().to_string(),
        None => study::acc::inputs::CONTROLLER_NAME.to_string(),
    };
    let mut controllers = vec![study::acc::inputs::relu_controller()?];
    for path in compare {
        let network = load_network(path)?;
        // the same shape as the file's controller, checked before anything is written
        acc_spec
            .model
            .with_network(network.clone())
            .map_err(|e| CliError::Msg(format!("--compare {}: {e}", path.display())))?;
        controllers.push(Controller { name: path.display().to_string(), network });
    }
    Ok((acc_spec, primary, controllers))
}

/// The report's section of the numerical example: Theorem 4's numbers beside the paper's.
fn numerical_section(num: &numerical::Outcome) -> Section {
    let g = &num.gain;
    let rows = vec![
        vec!["ρ (Theorem 4)".into(), g.rho().map(|r| format!("{r:.5}")).unwrap_or_default(), PAPER_RHO.to_string()],
        vec!["H∞ gain of the width dynamics".into(), format!("{:.5}", g.hinf_gain()), "≤ √ρ".into()],
        vec!["L⁺".into(), fmt_rows(g.l_pos()), fmt_paper(&PAPER_L_POS, 1.0)],
        vec![
            "L = L⁺ − L⁻".into(),
            fmt_rows(g.l()),
            format!("2·L⁺ = {} (its printed L⁻ is −L⁺)", fmt_paper(&PAPER_L_POS, 2.0)),
        ],
        vec!["A − LC (min entry)".into(), format!("{:.2e}", g.min_ao()), "≥ 0".into()],
        vec!["spectral radius of A − LC".into(), format!("{:.2e}", g.spectral_radius()), "< 1".into()],
        vec![
            "spectral radius with the network coupling (docs/method.md §3)".into(),
            format!("{:.4}", g.coupled_spectral_radius()),
            "not reported".into(),
        ],
        vec![
            format!("containment violations ({} steps)", num.sim.trace.time.len()),
            num.sim.violations.to_string(),
            "0 (sound)".into(),
        ],
        vec![
            "mean width, observer / open loop".into(),
            format!("{:.4} / {:.4} = {:.4}", num.sim.mean_width, num.sim.open_mean_width, num.sim.mean_width_ratio),
            "tighter than the existing method".into(),
        ],
    ];
    Section {
        heading: "Numerical example (paper §5.1, Fig. 1)".into(),
        html: format!(
            "<p>{}</p>{}",
            esc("A = [0.9, 0.05; 0.15, 0.75], C = I, f = 0.05·Φ(y, u) with a 3-5-2 tanh network made by the project \
                 (the paper's weights are not published), u = 10 sin(0.25 t), w = 0.1 cos(0.1π t), |v| ≤ 0.01. \
                 The comparison is open-loop interval propagation (L = 0). The paper's L⁺ comes from its own network and \
                 sign convention; the structure (L ≈ A, A − LC ≈ 0) is the same."),
            table(&["quantity", "boundwatch", "paper"], &rows)
        ),
        figures: vec![num.svg.clone()],
    }
}

/// The ACC study's summary on the console: the design, the soundness counts, every fault,
/// Case 3 per controller and the campaigns.
fn print_acc(study: &boundwatch_study::acc::study::AccStudy) {
    println!("ACC (paper §5.2)");
    println!("  design: rho = {:.5}, H∞ gain {:.5}", study.gain.rho().unwrap_or(f64::NAN), study.gain.hinf_gain());
    let checks = &study.checks;
    println!(
        "  soundness of the paper's observer (Cases 1, 3 and Case 2 before its faults): {} containment violations in {} checks, {} false alarms in {} checks",
        checks.violations, checks.containment_checks, checks.false_alarms, checks.alarm_checks
    );
    let at = |t: Option<f64>| t.map(|t| format!("{t:.2} s")).unwrap_or_else(|| "—".into());
    for (channel, f) in study.case2.iter().flat_map(|c| c.faults.iter().map(move |f| (c.index, f))) {
        println!(
            "  case 2: {} offset {} at {} s: detected at {} (paper: {}); bank: isolated at {}, proven faulty [{}], suspects [{}], re-admitted at {}",
            f.channel,
            acc::with_unit(f.magnitude, channel),
            f.onset_s,
            at(f.detected_at_s),
            if f.paper_detected { "detected" } else { "not detected" },
            at(f.isolated_at_s),
            f.channels_named.join(", "),
            f.channels_suspected.join(", "),
            at(f.readmitted_at_s),
        );
    }
    println!(
        "  case 2, bank of observers (whole runs, faults included): {} violations of the fault-tolerant estimate in {} checks, {} healthy channels proven faulty in {} checks",
        checks.tolerant_violations, checks.tolerant_checks, checks.wrong_isolations, checks.isolation_checks
    );
    let outcome = |r: &boundwatch_study::acc::study::BrakingRun| {
        if r.collided {
            format!("collides at {:.2} s", r.collision_time_s.unwrap_or(0.0))
        } else {
            format!("min gap {:.2} m", r.min_gap_m)
        }
    };
    for c in &study.case3.controllers {
        println!("  case 3, {}:", c.controller);
        println!(
            "    without monitor: {}; paper's rule: {} ({}); {}-step alert: {} ({}; any command in the actuator range: {}, {}); shield: {} ({}, {:.2} s)",
            outcome(&c.without_monitor),
            outcome(&c.paper_rule),
            count(c.paper_rule.alert_times_s.len(), "alert"),
            study.case3.alert_horizon_steps,
            outcome(&c.horizon_rule),
            count(c.horizon_rule.alert_times_s.len(), "alert"),
            outcome(&c.horizon_actuator_range),
            count(c.horizon_actuator_range.alert_times_s.len(), "alert"),
            outcome(&c.shield),
            count(c.shield.interventions, "intervention"),
            c.shield.intervention_s
        );
    }
    for c in &study.campaign {
        println!(
            "  campaign, {}: shield {} collisions, {} unsafe steps, {} interventions; paper's rule {} collisions; none {} collisions",
            c.controller,
            c.shield.collisions,
            c.shield.safety_violations,
            c.shield.interventions,
            c.paper_rule.collisions,
            c.none.collisions
        );
    }
    println!(
        "  shield: {} steps over all controllers, {} with the gap below {H_SAFE} m, uncertified or a reversing lead",
        checks.shield_steps, checks.shield_failures
    );
}
