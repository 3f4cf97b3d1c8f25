//! The ACC case study of the demo: Cases 1–3, their figures (2–8), tables and data.

use crate::plot::{self, Figure, Panel, Series};
use crate::report::{esc, table, Section};
use crate::{write_file, CliError};
use boundwatch::io::SystemFile;
use boundwatch::scenario::acc::study::{true_gap, AccStudy, FaultChannel};
use boundwatch::scenario::acc::{study, AccRun, CHANNELS, FAULT_DURATION_S, FAULT_ONSETS_S, H_SAFE, P_E, P_L};
use indicatif::ProgressBar;
use std::fmt::Write as _;
use std::path::Path;

/// The ACC study and the report sections made from it.
pub struct AccOutcome {
    pub study: AccStudy,
    pub sections: Vec<Section>,
}

fn write_csv(path: &Path, r: &AccRun) -> Result<(), CliError> {
    let mut s = String::from("t");
    for c in CHANNELS {
        let _ = write!(s, ",{c},{c}_measured,{c}_lower,{c}_upper,{c}_fault");
    }
    s.push_str(",gap_pred_lower,ego_command,alert\n");
    for k in 0..r.time.len() {
        let _ = write!(s, "{}", r.time[k]);
        for i in 0..6 {
            let _ = write!(
                s,
                ",{},{},{},{},{}",
                r.truth[k][i], r.measured[k][i], r.lower[k][i], r.upper[k][i], r.faults[k][i] as u8
            );
        }
        let _ = writeln!(s, ",{},{},{}", r.gap_pred_lower[k], r.ego_command[k], r.alerts[k] as u8);
    }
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

/// Figures 5–7: around the fault onsets, the measured output against its predicted interval,
/// as residual y − midpoint and half-width; detections marked.
fn fault_figure(case: &FaultChannel, title: &str, unit: &str) -> Figure {
    let (r, channel) = (&case.run, case.index);
    let y_pred: Vec<(f64, f64)> = r.y_lower.iter().zip(&r.y_upper).map(|(l, u)| (l[channel], u[channel])).collect();
    let keep: Vec<usize> = (0..r.time.len()).filter(|&k| r.time[k] >= 195.0 && r.time[k] <= 230.0).collect();
    let time: Vec<f64> = keep.iter().map(|&k| r.time[k]).collect();
    let residual: Vec<f64> = keep.iter().map(|&k| r.measured[k][channel] - 0.5 * (y_pred[k].0 + y_pred[k].1)).collect();
    let half: Vec<f64> = keep.iter().map(|&k| 0.5 * (y_pred[k].1 - y_pred[k].0)).collect();
    let detections: Vec<f64> = keep.iter().filter(|&&k| r.faults[k][channel]).map(|&k| r.time[k]).collect();
    let name = CHANNELS[channel];
    Figure {
        title: title.into(),
        panels: vec![Panel {
            title: format!(
                "{name}: measurement against its predicted interval (faults switched on at 200, 210, 220 s)"
            ),
            y_label: format!("{name} − interval midpoint ({unit})"),
            time,
            series: vec![
                Series::Band {
                    name: "predicted output interval".into(),
                    lower: half.iter().map(|h| -h).collect(),
                    upper: half,
                    color: plot::OBSERVER,
                    fill: 0.35,
                },
                Series::Line { name: "measured output".into(), values: residual, color: plot::TRUTH, width: 1 },
                Series::Events { name: "fault detected".into(), times: detections, color: plot::ALERT },
            ],
            y_range: None,
        }],
    }
}

/// Runs the study, writes its CSV data and figures into `out`, and makes the report sections.
pub fn run_all(spec: &SystemFile, out: &Path, bar: &ProgressBar) -> Result<AccOutcome, CliError> {
    let study = study(spec, &|_| bar.inc(1))?;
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
        let title = format!("Figure {}: detection of faults on the lead vehicle's {}", 5 + k, c.channel);
        let fig = fault_figure(c, &title, ["m", "m/s", "m/s²"][k % 3]);
        figs_case2.push(plot::write(&fig, &out.join(format!("figure{}", 5 + k))).map_err(CliError::Msg)?);
    }
    let c3 = &study.case3;
    write_csv(&out.join("acc_case3_without_monitor.csv"), &c3.without_monitor.run)?;
    write_csv(&out.join("acc_case3_with_monitor.csv"), &c3.paper_rule.run)?;
    write_csv(&out.join("acc_case3_horizon.csv"), &c3.horizon_rule.run)?;
    let fig8 = plot::write(&braking_figure(&study), &out.join("figure8")).map_err(CliError::Msg)?;
    let sections = report_sections(&study, figs_case1, figs_case2, fig8);
    Ok(AccOutcome { study, sections })
}

/// Figure 8: the gap and the ego's command with and without the alert.
fn braking_figure(study: &AccStudy) -> Figure {
    let (without, with) = (&study.case3.without_monitor.run, &study.case3.paper_rule.run);
    let len = with.time.len();
    Figure {
        title: "Figure 8: relative position and ego acceleration with and without the safety alert".into(),
        panels: vec![
            Panel {
                title: "gap h = p_l − p_e (the run without monitor ends at the collision)".into(),
                y_label: "h (m)".into(),
                time: with.time.clone(),
                series: vec![
                    Series::Line {
                        name: "h, with alert and braking".into(),
                        values: true_gap(with),
                        color: plot::OBSERVER,
                        width: 2,
                    },
                    Series::Line {
                        name: "h, without monitor".into(),
                        values: true_gap(without),
                        color: plot::COMPARISON,
                        width: 2,
                    },
                    Series::Line {
                        name: "predicted lower bound of h[t+1]".into(),
                        values: with.gap_pred_lower.clone(),
                        color: plot::OTHER,
                        width: 1,
                    },
                    Series::Line {
                        name: "h_safe = 5 m".into(),
                        values: vec![H_SAFE; len],
                        color: plot::ALERT,
                        width: 1,
                    },
                    Series::Events { name: "alert raised".into(), times: with.alert_times.clone(), color: plot::ALERT },
                ],
                y_range: Some((-5.0, 60.0)),
            },
            Panel {
                title: "ego acceleration command".into(),
                y_label: "a_e command (m/s²)".into(),
                time: with.time.clone(),
                series: vec![
                    Series::Line {
                        name: "with alert and braking".into(),
                        values: with.ego_command.clone(),
                        color: plot::OBSERVER,
                        width: 2,
                    },
                    Series::Line {
                        name: "without monitor".into(),
                        values: without.ego_command.clone(),
                        color: plot::COMPARISON,
                        width: 1,
                    },
                ],
                y_range: Some((-3.5, 2.5)),
            },
        ],
    }
}

fn report_sections(study: &AccStudy, figs_case1: Vec<String>, figs_case2: Vec<String>, fig8: String) -> Vec<Section> {
    let gain = &study.gain;
    let checks = &study.checks;
    let diag =
        |m: &nalgebra::DMatrix<f64>| (0..m.nrows()).map(|i| format!("{:.4}", m[(i, i)])).collect::<Vec<_>>().join(", ");
    let design_rows = vec![
        vec!["ρ (Theorem 4)".into(), gain.rho.map(|r| format!("{r:.5}")).unwrap_or_default(), "not reported".into()],
        vec!["H∞ gain of the width dynamics".into(), format!("{:.5}", gain.hinf_gain), "≤ √ρ".into()],
        vec!["diag(L⁺)".into(), diag(&gain.l_pos), "0.5, 0.5, 0.45, 0.5, 0.5, 0.45".into()],
        vec!["spectral radius of A − LC".into(), format!("{:.2e}", gain.spectral_radius), "< 1".into()],
        vec!["min entry of A − LC".into(), format!("{:.2e}", gain.min_ao), "≥ 0".into()],
    ];
    let widths: Vec<String> = study.case1.mean_widths.iter().map(|(name, w)| format!("{name}: {w:.4}")).collect();
    let case1_html = format!(
        "<p>{}</p>{}<p>{}</p>",
        esc("Six states, zero-order hold at 0.05 s, y = x + v with |v| ≤ 0.001. The lead's command (unknown to the observer, bounded in [−3, 2] m/s²) is 0.6 sin(2πt/40) + 0.3 sin(2πt/13) m/s²; the ego follows its network controller, clipped to [−3, 2] m/s²."),
        table(&["design quantity", "boundwatch", "paper"], &design_rows),
        esc(&format!(
            "Soundness checks over every run where the assumptions hold (Cases 1 and 3 whole, Case 2 before its first fault): {} containment violations in {} sample × state checks, {} false alarms in {} sample × channel checks. Case 1 alone: {} violations, {} false alarms in {} samples. Mean interval widths (after the first second): {}.",
            checks.violations,
            checks.containment_checks,
            checks.false_alarms,
            checks.alarm_checks,
            study.case1.violations,
            study.case1.false_alarms,
            study.case1.samples,
            widths.join(", ")
        ))
    );
    let faults: Vec<&boundwatch::scenario::acc::FaultOutcome> = study.case2.iter().flat_map(|c| &c.faults).collect();
    let smallest: Vec<(String, f64)> = study.case2.iter().map(|c| (c.channel.clone(), c.smallest_detectable)).collect();
    let under_faults: Vec<String> = study
        .case2
        .iter()
        .map(|c| {
            format!(
                "{}: {} containment violations, other channels flagged in {} samples",
                c.channel, c.nominal_violations_under_faults, c.other_channels_flagged
            )
        })
        .collect();
    let fault_rows: Vec<Vec<String>> = faults
        .iter()
        .map(|f| {
            vec![
                f.channel.clone(),
                format!("{}", f.magnitude),
                format!("{}", f.onset_s),
                if f.detected { "yes".into() } else { "no".into() },
                f.detected_at_s.map(|t| format!("{t:.2}")).unwrap_or_else(|| "—".into()),
                if f.paper_detected { "yes".into() } else { "no".into() },
            ]
        })
        .collect();
    let sweep_rows: Vec<Vec<String>> = smallest.iter().map(|(c, m)| vec![c.clone(), format!("{m:.4}")]).collect();
    let case2_html = format!(
        "<p>{}</p>{}<p>{}</p>{}",
        esc(&format!(
            "Constant offsets on one channel of the lead's V2V data, each on for {FAULT_DURATION_S} s from {:?} s. A fault is certain when the measurement leaves its predicted output interval (eq. 19).",
            FAULT_ONSETS_S
        )),
        table(&["channel", "magnitude", "onset (s)", "detected", "detected at (s)", "paper: detected"], &fault_rows),
        esc("Smallest positive offset detected at onset (bisection to 0.1 %). The observer's predicted intervals are much narrower than the paper's (whose a_l interval stays [−3, 2] m/s²), so it detects faults the paper misses:"),
        table(&["channel", "smallest detectable offset"], &sweep_rows),
    ) + &format!(
        "<p>{}</p>",
        esc(&format!(
            "From the first fault on, the nominal observer keeps using the faulty measurement, whose noise bound no longer holds; its intervals are then not guaranteed, and it may flag healthy channels. Measured over the rest of each run: {}.",
            under_faults.join("; ")
        ))
    );
    let yes_no = |r: &AccRun| {
        if r.collided {
            format!("yes, at {:.2} s", r.collision_time.unwrap_or(0.0))
        } else {
            "no".into()
        }
    };
    let alerts = |r: &AccRun| {
        let first: Vec<String> = r.alert_times.iter().take(6).map(|t| format!("{t:.2}")).collect();
        let more =
            if r.alert_times.len() > 6 { format!(" … ({} alerts)", r.alert_times.len()) } else { String::new() };
        format!("{}{more}", first.join(", "))
    };
    let (without, with, with_horizon) =
        (&study.case3.without_monitor.run, &study.case3.paper_rule.run, &study.case3.horizon_rule.run);
    let horizon_s = study.case3.alert_horizon_steps as f64 * 0.05;
    let case3_rows = vec![
        vec!["collision".into(), yes_no(without), yes_no(with), yes_no(with_horizon), "without: yes; with: no".into()],
        vec![
            "minimum gap (m)".into(),
            format!("{:.2}", without.min_gap),
            format!("{:.2}", with.min_gap),
            format!("{:.2}", with_horizon.min_gap),
            "—".into(),
        ],
        vec!["alert times (s)".into(), "—".into(), alerts(with), alerts(with_horizon), "≈ 21, 66, 69".into()],
    ];
    let case3_html = format!(
        "<p>{}</p>{}<p>{}</p>",
        esc("Alert when the predicted lower bound of h[t+1] is ≤ 5 m; on alert the ego brakes at −3 m/s². The lead drives stop-and-go and brakes at −3 m/s², harder than the comfort-limited controller (−2 m/s²). The paper's lead profile is not published; alert times differ accordingly."),
        table(
            &[
                "",
                "without monitor",
                "alert on h[t+1] (paper's rule)",
                &format!("alert on h[t+1..t+{}] ({horizon_s} s)", study.case3.alert_horizon_steps),
                "paper"
            ],
            &case3_rows
        ),
        esc(&format!("The {horizon_s} s column predicts {} steps ahead without measurements, for any ego command in [−3, 2] m/s² (sound, METHOD §7): earlier alerts, at the price of repeated alerts while the vehicles stand close together. The figure shows the paper's rule.", study.case3.alert_horizon_steps))
    );
    vec![
        Section {
            heading: "ACC, Case 1: sound intervals (paper Figs. 2–4)".into(),
            html: case1_html,
            figures: figs_case1,
        },
        Section {
            heading: "ACC, Case 2: sensor faults on the lead's data (paper Figs. 5–7)".into(),
            html: case2_html,
            figures: figs_case2,
        },
        Section {
            heading: "ACC, Case 3: predictive alert and emergency braking (paper Fig. 8)".into(),
            html: case3_html,
            figures: vec![fig8],
        },
    ]
}
