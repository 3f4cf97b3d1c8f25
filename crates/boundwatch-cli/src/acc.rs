//! The ACC case study of the demo: Cases 1–3, their figures (2–8), tables and data.

use crate::plot::{self, Figure, Panel, Series};
use crate::report::{count, esc, table, Section};
use crate::{csv_text, write_file, CliError};
use boundwatch::config::SystemFile;
use boundwatch_study::acc::study::{true_gap, AccStudy, BrakingRun, ControllerRuns, FaultChannel, CAMPAIGN_RUNS};
use boundwatch_study::acc::{
    study, AccRun, Controller, CHANNELS, FAULT_DURATION_S, FAULT_ONSETS_S, H_SAFE, P_E, P_L, UNITS,
};
use indicatif::ProgressBar;
use std::path::Path;

/// The ACC study and the report sections made from it.
pub struct AccOutcome {
    pub study: AccStudy,
    pub sections: Vec<Section>,
}

fn write_csv(path: &Path, r: &AccRun) -> Result<(), CliError> {
    let bank = !r.tolerant_lower.is_empty();
    let mut header = vec!["t".to_string()];
    for c in CHANNELS {
        for suffix in ["", "_measured", "_lower", "_upper", "_fault"] {
            header.push(format!("{c}{suffix}"));
        }
        if bank {
            for suffix in ["_tolerant_lower", "_tolerant_upper", "_proven", "_excluded"] {
                header.push(format!("{c}{suffix}"));
            }
        }
    }
    header.extend(["gap_pred_lower", "candidate_command", "ego_command", "intervention", "alert"].map(String::from));
    if bank {
        header.push("nominal_refuted".into());
    }
    let flag = |b: bool| u8::from(b).to_string();
    let rows = (0..r.time.len()).map(|k| {
        let mut row = vec![r.time[k].to_string()];
        for i in 0..6 {
            row.extend([r.truth[k][i], r.measured[k][i], r.lower[k][i], r.upper[k][i]].map(|v| v.to_string()));
            row.push(flag(r.faults[k][i]));
            if bank {
                row.extend([r.tolerant_lower[k][i], r.tolerant_upper[k][i]].map(|v| v.to_string()));
                row.extend([flag(r.proven[k][i]), flag(r.excluded[k][i])]);
            }
        }
        row.extend([r.gap_pred_lower[k], r.candidate_command[k], r.ego_command[k]].map(|v| v.to_string()));
        row.extend([flag(r.interventions[k]), flag(r.alerts[k])]);
        if bank {
            row.push(flag(r.nominal_refuted[k]));
        }
        row
    });
    let s = csv_text(std::iter::once(header).chain(rows))?;
    write_file(path, &s)
}

/// Figures 2–4: each state with its interval, and the interval relative to the truth.
fn state_figure(r: &AccRun, title: &str, states: [usize; 2], unit: &str) -> Figure {
    let mut panels = Vec::new();
    for &i in &states {
        let truth = plot::column(&r.truth, i);
        panels.push(Panel {
            title: format!("{}: true value and sound interval", CHANNELS[i]),
            y_label: format!("{} ({unit})", CHANNELS[i]),
            time: r.time.clone(),
            series: vec![
                Series::Band {
                    name: "interval observer".into(),
                    lower: plot::column(&r.lower, i),
                    upper: plot::column(&r.upper, i),
                    color: plot::OBSERVER,
                    fill: 0.35,
                },
                Series::Line { name: "true value".into(), values: truth.clone(), color: plot::TRUTH, width: 1 },
            ],
            y_range: None,
        });
        // from t = 1 s on: the initial box (±1) would hide the steady widths
        let skip = r.time.iter().position(|t| *t >= 1.0).unwrap_or(0);
        let rel = |v: &[[f64; 6]]| v.iter().zip(&truth).skip(skip).map(|(b, t)| b[i] - t).collect::<Vec<f64>>();
        panels.push(Panel {
            title: format!("{}: interval minus true value from t = 1 s (the truth is the zero line)", CHANNELS[i]),
            y_label: format!("bound − {} ({unit})", CHANNELS[i]),
            time: r.time[skip..].to_vec(),
            series: vec![
                Series::Band {
                    name: "interval − truth".into(),
                    lower: rel(&r.lower),
                    upper: rel(&r.upper),
                    color: plot::OBSERVER,
                    fill: 0.35,
                },
                Series::Line {
                    name: "truth".into(),
                    values: vec![0.0; truth.len() - skip],
                    color: plot::TRUTH,
                    width: 1,
                },
            ],
            y_range: None,
        });
    }
    Figure { title: title.into(), panels }
}

/// Figures 5–7: around the fault onsets, (top) the measured output against the interval the
/// paper's observer predicted for it, as residual y − midpoint and half-width, detections
/// marked; (bottom) the faulty channel's state interval of the paper's observer and of the
/// bank's fault-tolerant estimate, relative to the truth, with the channel's exclusion shaded.
fn fault_figure(case: &FaultChannel, title: &str, unit: &str, ts: f64) -> Figure {
    let (r, channel) = (&case.run, case.index);
    let y_pred: Vec<(f64, f64)> = r.y_lower.iter().zip(&r.y_upper).map(|(l, u)| (l[channel], u[channel])).collect();
    let keep: Vec<usize> = (0..r.time.len()).filter(|&k| r.time[k] >= 195.0 && r.time[k] <= 230.0).collect();
    let time: Vec<f64> = keep.iter().map(|&k| r.time[k]).collect();
    let residual: Vec<f64> = keep.iter().map(|&k| r.measured[k][channel] - 0.5 * (y_pred[k].0 + y_pred[k].1)).collect();
    let half: Vec<f64> = keep.iter().map(|&k| 0.5 * (y_pred[k].1 - y_pred[k].0)).collect();
    let detections: Vec<f64> = keep.iter().filter(|&&k| r.faults[k][channel]).map(|&k| r.time[k]).collect();
    let excluded = plot::spans(&time, keep.iter().map(|&k| r.excluded[k][channel]), ts);
    let name = CHANNELS[channel];
    let rel = |v: &[[f64; 6]]| keep.iter().map(|&k| v[k][channel] - r.truth[k][channel]).collect::<Vec<f64>>();
    let (tol_lo, tol_hi) = (rel(&r.tolerant_lower), rel(&r.tolerant_upper));
    let (paper_lo, paper_hi) = (rel(&r.lower), rel(&r.upper));
    let max_abs = |a: &[f64], b: &[f64]| a.iter().chain(b).fold(0.0f64, |m, v| m.max(v.abs())).max(1e-9);
    // the scale of the paper's observer; a wider tolerant band is clipped at the edges
    let extent = max_abs(&paper_lo, &paper_hi) * 2.5;
    let tol_extent = max_abs(&tol_lo, &tol_hi);
    // clipped, the band covers the whole panel: lighter, so that the exclusion stays legible
    let (tolerant_name, tolerant_fill) = if tol_extent > extent {
        (format!("fault-tolerant estimate (bank; clipped, up to ±{tol_extent:.3} {unit})"), 0.12)
    } else {
        ("fault-tolerant estimate (bank of observers)".to_string(), 0.3)
    };
    // the axis at the band's scale (the band fills the middle half): a fault's jump leaves the
    // panel, which is what detection means
    let residual_extent = half.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-9) * 2.0;
    Figure {
        title: title.into(),
        panels: vec![
            Panel {
                title: format!(
                    "{name}: measurement against the paper's observer's predicted interval (faults on at 200, 210, 220 s; a jump out of the band leaves the panel)"
                ),
                y_label: format!("{name} − interval midpoint ({unit})"),
                time: time.clone(),
                series: vec![
                    Series::Spans { name: "channel excluded by the bank".into(), spans: excluded.clone(), color: plot::ALERT },
                    Series::Band {
                        name: "predicted output interval".into(),
                        lower: half.iter().map(|h| -h).collect(),
                        upper: half,
                        color: plot::OBSERVER,
                        fill: 0.35,
                    },
                    Series::Line { name: "measured output".into(), values: residual, color: plot::TRUTH, width: 1 },
                    Series::Marks { name: "fault detected (eq. 19)".into(), times: detections, color: plot::DETECTION },
                ],
                y_range: Some((-residual_extent, residual_extent)),
            },
            Panel {
                title: format!("{name}: state intervals minus the true value (the truth is the zero line)"),
                y_label: format!("bound − {name} ({unit})"),
                time: time.clone(),
                series: vec![
                    Series::Spans { name: "channel excluded by the bank".into(), spans: excluded, color: plot::ALERT },
                    Series::Band { name: tolerant_name, lower: tol_lo, upper: tol_hi, color: plot::OBSERVER, fill: tolerant_fill },
                    Series::Band {
                        name: "paper's observer (uses the faulty sensor)".into(),
                        lower: paper_lo,
                        upper: paper_hi,
                        color: plot::COMPARISON,
                        fill: 0.45,
                    },
                    Series::Line { name: "truth".into(), values: vec![0.0; time.len()], color: plot::TRUTH, width: 1 },
                ],
                y_range: Some((-extent, extent)),
            },
        ],
    }
}

/// Runs the study (Case 3 also for the controllers of `compare`), writes its CSV data and
/// figures into `out`, and makes the report sections.
pub fn run_all(
    spec: &SystemFile,
    primary: &str,
    compare: &[Controller],
    out: &Path,
    bar: &ProgressBar,
) -> Result<AccOutcome, CliError> {
    let study = study(spec, primary, compare, &|_| bar.inc(1))?;
    let case1 = &study.case1.run;
    write_csv(&out.join("acc_case1.csv"), case1)?;
    let mut figs_case1 = Vec::new();
    for (k, (what, states, unit)) in
        [("positions", [P_L, P_E], "m"), ("velocities", [1, 4], "m/s"), ("accelerations", [2, 5], "m/s²")]
            .into_iter()
            .enumerate()
    {
        let title = format!("Figure {}: vehicle {what} and their intervals", 2 + k);
        let fig = state_figure(case1, &title, states, unit);
        figs_case1.push(plot::write(&fig, &out.join(format!("figure{}", 2 + k))).map_err(CliError::Msg)?);
    }
    let mut figs_case2 = Vec::new();
    for (k, c) in study.case2.iter().enumerate() {
        write_csv(&out.join(format!("acc_case2_{}.csv", c.channel)), &c.run)?;
        let title = format!("Figure {}: faults on the lead vehicle's {}: detection and isolation", 5 + k, c.channel);
        let fig = fault_figure(c, &title, unit(c.index), study.ts);
        figs_case2.push(plot::write(&fig, &out.join(format!("figure{}", 5 + k))).map_err(CliError::Msg)?);
    }
    let mut figs_case3 = Vec::new();
    for (k, c) in study.case3.controllers.iter().enumerate() {
        let base = if k == 0 { "acc_case3".to_string() } else { format!("acc_case3_controller{}", k + 1) };
        for (what, r) in [
            ("without_monitor", &c.without_monitor),
            ("with_monitor", &c.paper_rule),
            ("horizon", &c.horizon_rule),
            ("horizon_actuator_range", &c.horizon_actuator_range),
            ("shield", &c.shield),
        ] {
            write_csv(&out.join(format!("{base}_{what}.csv")), &r.run)?;
        }
    }
    let primary_runs =
        study.case3.controllers.first().ok_or_else(|| CliError::Msg("Case 3 has no controller".into()))?;
    figs_case3.push(plot::write(&braking_figure(primary_runs, study.ts), &out.join("figure8")).map_err(CliError::Msg)?);
    for (k, c) in study.case3.controllers.iter().enumerate() {
        let fig = shield_figure(c, &format!("Figure {}: runtime assurance with {}", 9 + k, c.controller), study.ts);
        figs_case3.push(plot::write(&fig, &out.join(format!("figure{}", 9 + k))).map_err(CliError::Msg)?);
    }
    let sections = report_sections(&study, figs_case1, figs_case2, figs_case3);
    Ok(AccOutcome { study, sections })
}

/// Figure 8 (the paper's): the gap and the ego's command with and without the alert.
fn braking_figure(c: &ControllerRuns, ts: f64) -> Figure {
    let (without, with) = (&c.without_monitor.run, &c.paper_rule.run);
    let collision: Vec<f64> = without.collision_time.into_iter().collect();
    let (gap_without, gap_with) = (true_gap(without), true_gap(with));
    Figure {
        title: "Figure 8: relative position and ego acceleration with and without the safety alert".into(),
        panels: vec![
            Panel {
                title: "gap h = p_l − p_e (the run without monitor ends at the collision)".into(),
                y_label: "h (m)".into(),
                time: with.time.clone(),
                series: vec![
                    // the comparison first and the run with the alert over it, so that where
                    // they coincide one clean curve shows
                    Series::Line {
                        name: "h, without monitor".into(),
                        values: gap_without.clone(),
                        color: plot::COMPARISON,
                        width: 2,
                    },
                    Series::Line {
                        name: "h, with alert and braking".into(),
                        values: gap_with.clone(),
                        color: plot::OBSERVER,
                        width: 2,
                    },
                    Series::Dashed {
                        name: "predicted lower bound of h[t+1]".into(),
                        values: with.gap_pred_lower.clone(),
                        color: plot::OTHER,
                    },
                    Series::Threshold { name: format!("h_safe = {H_SAFE} m"), value: H_SAFE, color: plot::ALERT },
                    Series::Events { name: "alert raised".into(), times: with.alert_times.clone(), color: plot::ALERT },
                    Series::Events {
                        name: "collision without monitor".into(),
                        times: collision.clone(),
                        color: plot::TRUTH,
                    },
                ],
                y_range: Some((-5.0, 60.0)),
            },
            zoom_panel(with, &gap_without, &gap_with, &collision, ts),
            Panel {
                title: "ego acceleration command".into(),
                y_label: "a_e command (m/s²)".into(),
                time: with.time.clone(),
                series: vec![
                    Series::Line {
                        name: "without monitor".into(),
                        values: without.ego_command.clone(),
                        color: plot::COMPARISON,
                        width: 2,
                    },
                    Series::Line {
                        name: "with alert and braking".into(),
                        values: with.ego_command.clone(),
                        color: plot::OBSERVER,
                        width: 2,
                    },
                ],
                y_range: Some((-3.5, 2.5)),
            },
        ],
    }
}

/// Figure 8's zoom on the closest approach of the run with the alert: 6 s before it to 4 s
/// after, the minimum gap and the collision without monitor marked.
fn zoom_panel(with: &AccRun, gap_without: &[f64], gap: &[f64], collision: &[f64], ts: f64) -> Panel {
    let k = (0..gap.len()).min_by(|&i, &j| gap[i].total_cmp(&gap[j])).unwrap_or(0);
    let steps = |s: f64| (s / ts).round() as usize;
    let (i0, i1) = (k.saturating_sub(steps(6.0)), (k + steps(4.0)).min(gap.len()));
    let cut = |v: &[f64]| v[i0.min(v.len())..i1.min(v.len())].to_vec();
    let t_min = with.time.get(k).copied().unwrap_or(0.0);
    Panel {
        title: format!(
            "closest approach with the alert: h = {:.2} m at {t_min:.2} s",
            gap.get(k).copied().unwrap_or(0.0)
        ),
        y_label: "h (m)".into(),
        time: cut(&with.time),
        series: vec![
            Series::Line {
                name: "h, without monitor".into(),
                values: cut(gap_without),
                color: plot::COMPARISON,
                width: 2,
            },
            Series::Line {
                name: "h, with alert and braking".into(),
                values: cut(gap),
                color: plot::OBSERVER,
                width: 2,
            },
            Series::Dashed {
                name: "predicted lower bound of h[t+1]".into(),
                values: cut(&with.gap_pred_lower),
                color: plot::OTHER,
            },
            Series::Threshold { name: format!("h_safe = {H_SAFE} m"), value: H_SAFE, color: plot::ALERT },
            Series::Events { name: "minimum gap with the alert".into(), times: vec![t_min], color: plot::DETECTION },
            Series::Events { name: "collision without monitor".into(), times: collision.to_vec(), color: plot::TRUTH },
        ],
        y_range: None,
    }
}

/// Figures 9–: one controller under the shield, against the paper's rule and no monitor:
/// the gap, the commands, and the shield's interventions shaded.
fn shield_figure(c: &ControllerRuns, title: &str, ts: f64) -> Figure {
    let shield = &c.shield.run;
    let interventions = plot::spans(&shield.time, shield.interventions.iter().copied(), ts);
    let gap_line = |name: &str, r: &BrakingRun, color, width| Series::Line {
        name: name.into(),
        values: true_gap(&r.run),
        color,
        width,
    };
    let mut collisions: Vec<f64> =
        [&c.without_monitor, &c.paper_rule].iter().filter_map(|r| r.collision_time_s).collect();
    collisions.sort_by(f64::total_cmp);
    Figure {
        title: title.into(),
        panels: vec![
            Panel {
                title: "gap h = p_l − p_e (runs that collide end there); shaded: the shield applies the backup".into(),
                y_label: "h (m)".into(),
                time: shield.time.clone(),
                series: vec![
                    Series::Spans {
                        name: "shield intervenes".into(),
                        spans: interventions.clone(),
                        color: plot::ALERT,
                    },
                    // the shielded run last, over the others: where they coincide it shows
                    gap_line("h, without monitor", &c.without_monitor, plot::COMPARISON, 2),
                    gap_line("h, paper's rule", &c.paper_rule, plot::OTHER, 2),
                    gap_line("h, with the shield", &c.shield, plot::OBSERVER, 2),
                    Series::Threshold { name: format!("h_safe = {H_SAFE} m"), value: H_SAFE, color: plot::ALERT },
                    Series::Events { name: "collision".into(), times: collisions, color: plot::TRUTH },
                ],
                y_range: Some((-5.0, 60.0)),
            },
            Panel {
                title: "ego acceleration: the controller's command and the command applied under the shield".into(),
                y_label: "a_e command (m/s²)".into(),
                time: shield.time.clone(),
                series: vec![
                    Series::Spans { name: "shield intervenes".into(), spans: interventions, color: plot::ALERT },
                    Series::Line {
                        name: "controller's command".into(),
                        values: shield.candidate_command.clone(),
                        color: plot::COMPARISON,
                        width: 2,
                    },
                    Series::Line {
                        name: "applied".into(),
                        values: shield.ego_command.clone(),
                        color: plot::OBSERVER,
                        width: 2,
                    },
                ],
                y_range: Some((-3.5, 2.5)),
            },
        ],
    }
}

/// The unit of a channel's values (p, v, a of the lead, then of the ego).
pub fn unit(channel: usize) -> &'static str {
    UNITS.get(channel).copied().unwrap_or("")
}

/// A value with its unit, negative with a true minus sign: "−3 m/s²".
pub fn with_unit(value: f64, channel: usize) -> String {
    let text = format!("{value}");
    let text = text.strip_prefix('-').map(|rest| format!("−{rest}")).unwrap_or(text);
    format!("{text} {}", unit(channel))
}

fn time_or_dash(t: Option<f64>) -> String {
    t.map(|t| format!("{t:.2}")).unwrap_or_else(|| "—".into())
}

fn report_sections(
    study: &AccStudy,
    figs_case1: Vec<String>,
    figs_case2: Vec<String>,
    figs_case3: Vec<String>,
) -> Vec<Section> {
    vec![
        Section {
            heading: "ACC, Case 1: sound intervals (paper Figs. 2–4)".into(),
            html: case1_html(study),
            figures: figs_case1,
        },
        Section {
            heading: "ACC, Case 2: sensor faults on the lead's data, detected and isolated (paper Figs. 5–7)".into(),
            html: case2_html(study),
            figures: figs_case2,
        },
        Section {
            heading: "ACC, Case 3: predictive alert, emergency braking and the shield (paper Fig. 8)".into(),
            html: case3_html(study),
            figures: figs_case3,
        },
    ]
}

/// Case 1: the design against the paper's, and the soundness checks.
fn case1_html(study: &AccStudy) -> String {
    let gain = &study.gain;
    let checks = &study.checks;
    let diag =
        |m: &nalgebra::DMatrix<f64>| (0..m.nrows()).map(|i| format!("{:.4}", m[(i, i)])).collect::<Vec<_>>().join(", ");
    let design_rows = vec![
        vec!["ρ (Theorem 4)".into(), gain.rho().map(|r| format!("{r:.5}")).unwrap_or_default(), "not reported".into()],
        vec!["H∞ gain of the width dynamics".into(), format!("{:.5}", gain.hinf_gain()), "≤ √ρ".into()],
        vec!["diag(L⁺)".into(), diag(gain.l_pos()), "0.5, 0.5, 0.45, 0.5, 0.5, 0.45".into()],
        vec!["spectral radius of A − LC".into(), format!("{:.2e}", gain.spectral_radius()), "< 1".into()],
        vec!["min entry of A − LC".into(), format!("{:.2e}", gain.min_ao()), "≥ 0".into()],
    ];
    let widths: Vec<String> = study
        .case1
        .mean_widths
        .iter()
        .enumerate()
        .map(|(i, (name, w))| format!("{name}: {w:.4} {}", unit(i)))
        .collect();
    format!(
        "<p>{}</p>{}<p>{}</p>",
        esc(&format!("Six states, zero-order hold at {} s, y = x + v with |v| ≤ 0.001. The lead's command (unknown to the observer, bounded in [−3, 2] m/s²) is 0.6 sin(2πt/40) + 0.3 sin(2πt/13) m/s²; the ego follows its network controller, clipped to [−3, 2] m/s².", study.ts)),
        table(&["design quantity", "boundwatch", "paper"], &design_rows),
        esc(&format!(
            "Soundness checks of the paper's observer over every run where its assumptions hold (Cases 1 and 3 whole, for every controller, and Case 2 before its first fault): {} containment violations in {} sample × state checks, {} false alarms in {} sample × channel checks. Case 1 alone: {} violations, {} false alarms in {} samples. Mean interval widths (after the first second): {}.",
            checks.violations,
            checks.containment_checks,
            checks.false_alarms,
            checks.alarm_checks,
            study.case1.violations,
            study.case1.false_alarms,
            study.case1.samples,
            widths.join(", ")
        ))
    )
}

/// Case 2: the faults, the bank's isolation and the containment under faults.
fn case2_html(study: &AccStudy) -> String {
    let checks = &study.checks;
    let fault_rows: Vec<Vec<String>> = study
        .case2
        .iter()
        .flat_map(|c| c.faults.iter().map(move |f| (c.index, f)))
        .map(|(channel, f)| {
            vec![
                f.channel.clone(),
                with_unit(f.magnitude, channel),
                format!("{}", f.onset_s),
                f.detected_at_s.map(|t| format!("yes, {t:.2}")).unwrap_or_else(|| "no".into()),
                if f.paper_detected { "yes".into() } else { "no".into() },
                time_or_dash(f.bank_detected_at_s),
                time_or_dash(f.isolated_at_s),
                if f.channels_named.is_empty() { "—".into() } else { f.channels_named.join(", ") },
                if f.channels_suspected.is_empty() { "—".into() } else { f.channels_suspected.join(", ") },
                time_or_dash(f.readmitted_at_s),
            ]
        })
        .collect();
    let sweep_rows: Vec<Vec<String>> = study
        .case2
        .iter()
        .map(|c| vec![c.channel.clone(), format!("{:.4} {}", c.smallest_detectable, unit(c.index))])
        .collect();
    let containment_rows: Vec<Vec<String>> = study
        .case2
        .iter()
        .map(|c| {
            vec![
                c.channel.clone(),
                format!("{} in {}", c.tolerant_violations, c.tolerant_checks()),
                c.wrongly_named.to_string(),
                c.bank_nominal_violations.to_string(),
                c.nominal_violations_under_faults.to_string(),
                c.other_channels_flagged.to_string(),
            ]
        })
        .collect();
    format!(
        "<p>{}</p>{}<p>{}</p>{}<p>{}</p>{}<p>{}</p>",
        esc(&format!(
            "Constant offsets on one channel of the lead's V2V data, each on for {FAULT_DURATION_S} s from {:?} s. The paper's observer flags a fault when the measurement leaves its predicted output interval (eq. 19). Beside it runs a bank of observers (docs/method.md §8.1): one per hypothesis \"at most this channel is faulty\" (7 for the six channels), each never using its channel. A hypothesis is refuted when a channel it trusts leaves its predicted output interval; a channel is proven faulty when every hypothesis leaving it healthy is refuted, and is then excluded until it has been consistent for the configured number of samples.",
            FAULT_ONSETS_S
        )),
        table(
            &[
                "channel",
                "offset",
                "onset (s)",
                "paper's observer: detected, at (s)",
                "paper: detected",
                "bank: fault detected at (s)",
                "isolated at (s)",
                "channels proven faulty",
                "suspects",
                "re-admitted at (s)"
            ],
            &fault_rows
        ),
        esc("Containment over the whole of every Case 2 run, during the faults too. The fault-tolerant estimate (the hull of the hypotheses not refuted) is guaranteed under the assumption that at most one sensor channel is faulty at a time, which these runs satisfy; the bank's nominal estimate and the paper's observer trust the faulty channel until it is proven, so their counts are information, not checks:"),
        table(
            &[
                "faulty channel",
                "fault-tolerant estimate: violations (sample × state)",
                "healthy channels proven faulty",
                "bank's nominal estimate: violations",
                "paper's observer from 200 s: violations",
                "paper's observer from 200 s: samples with a healthy channel flagged"
            ],
            &containment_rows
        ),
        esc("Smallest positive offset the paper's observer detects at onset (bisection to 0.1 %). Its predicted intervals are much narrower than the paper's (whose a_l interval stays [−3, 2] m/s²), so it detects faults the paper misses:"),
        table(&["channel", "smallest detectable offset"], &sweep_rows),
        esc(&format!(
            "Over all three runs: {} violations of the fault-tolerant estimate in {} sample × state checks, {} healthy channels proven faulty in {} sample × channel checks.",
            checks.tolerant_violations, checks.tolerant_checks, checks.wrong_isolations, checks.isolation_checks
        )),
    )
}

/// Case 3: the alert rules and the shield, and the campaign.
fn case3_html(study: &AccStudy) -> String {
    let checks = &study.checks;
    let outcome = |r: &BrakingRun| {
        if r.collided {
            format!("collides at {:.2} s", r.collision_time_s.unwrap_or(0.0))
        } else {
            format!("min gap {:.2} m", r.min_gap_m)
        }
    };
    let alerts = |r: &BrakingRun| {
        format!("{}; {}, braking {:.2} s", outcome(r), count(r.alert_times_s.len(), "alert"), r.intervention_s)
    };
    let horizon_s = study.alert_horizon_s();
    let case3_rows: Vec<Vec<String>> = study
        .case3
        .controllers
        .iter()
        .map(|c| {
            vec![
                c.controller.clone(),
                outcome(&c.without_monitor),
                alerts(&c.paper_rule),
                alerts(&c.horizon_rule),
                alerts(&c.horizon_actuator_range),
                format!(
                    "{}; {}, {:.2} s in total",
                    outcome(&c.shield),
                    count(c.shield.interventions, "intervention"),
                    c.shield.intervention_s
                ),
            ]
        })
        .collect();
    let primary_alerts = study
        .case3
        .controllers
        .first()
        .map(|c| c.paper_rule.alert_times_s.iter().take(8).map(|t| format!("{t:.2}")).collect::<Vec<_>>().join(", "))
        .unwrap_or_default();
    let campaign_rows: Vec<Vec<String>> = study
        .campaign
        .iter()
        .map(|c| {
            let s = &c.shield;
            vec![
                c.controller.clone(),
                format!("{} / {}", s.collisions, s.safety_violations),
                format!("{} ({} steps, {:.1} %)", s.interventions, s.intervention_steps, s.intervention_percent()),
                format!("{:.3} m", s.min_margin),
                format!("{} / {}", c.paper_rule.collisions, c.paper_rule.safety_violations),
                format!("{} / {}", c.none.collisions, c.none.safety_violations),
            ]
        })
        .collect();
    let campaign_html = format!(
        "<p>{}</p>{}",
        esc(&format!(
            "Campaign: {CAMPAIGN_RUNS} randomised leads of {} s per controller (stop-and-go, hard braking to a stop at random times, small recoverable initial gaps, noise at its bounds; the same runs for each assurance). `boundwatch campaign examples/acc.toml --shield [--network PATH] --runs N` runs more.",
            study.campaign_run_s()
        )),
        table(
            &[
                "controller",
                "shield: collisions / steps with gap < 5 m",
                "shield: interventions",
                "shield: min margin to the 5 m gap",
                "paper's rule: collisions / steps with gap < 5 m",
                "none: collisions / steps with gap < 5 m"
            ],
            &campaign_rows
        )
    );
    campaign_html
        + &format!(
        "<p>{}</p>{}<p>{}</p>",
        esc("The lead drives stop-and-go and brakes at −3 m/s², harder than the comfort-limited controller (−2 m/s²); it stops and stays stopped (it never reverses, the invariant the shield is told). The paper's rule alerts when the predicted lower bound of h[t+1] is ≤ 5 m and then brakes at −3 m/s² for one step. The shield (docs/method.md §8.2, the [shield] section of examples/acc.toml) applies the controller's command only when \"this command now, full braking afterwards\" provably keeps the gap ≥ 5 m until the ego has stopped, for every lead command in [−3, 2] m/s²; otherwise it brakes."),
        table(
            &[
                "controller",
                "without monitor",
                "paper's rule (alert on h[t+1])",
                &format!("alert on h[t+1..t+{}] ({horizon_s} s), controller bounded", study.case3.alert_horizon_steps),
                "the same, any command in the actuator range",
                "shield"
            ],
            &case3_rows
        ),
        esc(&format!(
            "Guarantee of the shield (stated with its assumptions in the documentation of boundwatch::shield): whenever the observer's intervals are sound (the model's bounds hold), the lead never reverses, and the start is recoverable, the true gap stays ≥ 5 m for any controller. Over the shielded runs of every controller: {} steps, {} with the gap below 5 m, uncertified or with a reversing lead. The paper's rule is not a guarantee: it reacts one step ahead. Alert times of the paper's rule with the first controller (s): {primary_alerts}. The {horizon_s} s column predicts {} steps ahead without measurements (sound, docs/method.md §7), the controller bounded over the predicted states (its input from the predicted measurement box), or braking at −3 m/s² where the rule overrides it: earlier alerts than the one-step rule. The next column assumes any command in the actuator range [−3, 2] m/s² instead (sound for every controller, wider, more alerts). The paper's lead profile is not published; its alerts were at ≈ 21, 66, 69 s.",
            checks.shield_steps, checks.shield_failures, study.case3.alert_horizon_steps
        ))
    )
}
