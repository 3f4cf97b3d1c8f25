//! The ACC case study of the demo: Cases 1–3, their figures (2–8), tables and data.

use crate::plot::{self, Figure, Panel, Series};
use crate::report::{esc, table, Section};
use crate::{write_file, CliError};
use boundwatch::design::{design, Gain};
use boundwatch::io::SystemFile;
use boundwatch::scenario::acc::{
    case1, case3, fault_case, paper_faults, smallest_detectable, AccRun, FaultOutcome, CHANNELS, FAULT_DURATION_S,
    FAULT_ONSETS_S, H_SAFE, P_E, P_L,
};
use indicatif::ProgressBar;
use rayon::prelude::*;
use std::fmt::Write as _;
use std::path::Path;

/// The multi-step alert's horizon: 40 steps of 0.05 s.
pub const HORIZON_STEPS: usize = 40;

/// The paper's initial state.
pub const X0: [f64; 6] = [50.0, 20.0, 0.0, 10.0, 20.0, 0.0];

/// Everything the report and the summary need from the ACC study.
pub struct AccOutcome {
    pub gain: Gain,
    pub violations: usize,
    pub false_alarms: usize,
    pub faults: Vec<FaultOutcome>,
    pub smallest: Vec<(String, f64)>,
    pub collision_without: bool,
    pub collision_time_without: Option<f64>,
    pub collision_with: bool,
    pub min_gap_with: f64,
    pub min_gap_without: f64,
    pub alert_times: Vec<f64>,
    /// Case 3 with the 2 s horizon alert: collided, minimum gap, alert times.
    pub horizon: (bool, f64, Vec<f64>),
    pub sections: Vec<Section>,
}

/// One channel of Case 2: its run, table rows, smallest detectable offset, and the
/// predicted output interval of the channel at every step.
struct FaultCase {
    channel: usize,
    run: AccRun,
    rows: Vec<FaultOutcome>,
    smallest: f64,
    y_pred: Vec<(f64, f64)>,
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
fn fault_figure(r: &AccRun, channel: usize, title: &str, unit: &str, y_pred: &[(f64, f64)]) -> Figure {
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

/// Runs the three cases; `controller` replaces the shipped controller network.
pub fn run_all(spec: &SystemFile, out: &Path, bar: &ProgressBar) -> Result<AccOutcome, CliError> {
    let gain = design(&spec.model, &spec.design)?;
    let (model, options) = (&spec.model, spec.options);
    // Case 1
    let case1 = case1(model, &gain, options, &X0)?;
    bar.inc(1);
    write_csv(&out.join("acc_case1.csv"), &case1)?;
    let false_alarms: usize = case1.faults.iter().map(|f| f.iter().filter(|x| **x).count()).sum();
    let fig2 = plot::write(
        &state_figure(&case1, "Figure 2: vehicle positions and their intervals", [P_L, P_E], "m"),
        &out.join("figure2"),
    )
    .map_err(CliError::Msg)?;
    let fig3 = plot::write(
        &state_figure(&case1, "Figure 3: vehicle velocities and their intervals", [1, 4], "m/s"),
        &out.join("figure3"),
    )
    .map_err(CliError::Msg)?;
    let fig4 = plot::write(
        &state_figure(&case1, "Figure 4: vehicle accelerations and their intervals", [2, 5], "m/s²"),
        &out.join("figure4"),
    )
    .map_err(CliError::Msg)?;
    bar.inc(1);

    // Case 2 (channels in parallel)
    let results: Vec<Result<FaultCase, CliError>> = paper_faults()
        .into_par_iter()
        .map(|(channel, mags, paper)| {
            let (r, rows) = fault_case(model, &gain, options, &X0, channel, &mags, &paper)?;
            let min = smallest_detectable(model, &gain, options, &X0, channel)?;
            let y_pred: Vec<(f64, f64)> =
                r.y_lower.iter().zip(&r.y_upper).map(|(l, u)| (l[channel], u[channel])).collect();
            bar.inc(1);
            Ok(FaultCase { channel, run: r, rows, smallest: min, y_pred })
        })
        .collect();
    let mut faults = Vec::new();
    let mut smallest = Vec::new();
    let mut fault_figs = Vec::new();
    let mut violations = case1.violations;
    for (k, res) in results.into_iter().enumerate() {
        let FaultCase { channel, run: r, rows, smallest: min, y_pred } = res?;
        // after the first fault the measurement model no longer holds: only the fault-free
        // part of the run is a soundness check
        violations += r.violations_before(FAULT_ONSETS_S[0]);
        write_csv(&out.join(format!("acc_case2_{}.csv", CHANNELS[channel])), &r)?;
        let unit = ["m", "m/s", "m/s²"][k];
        let fig = fault_figure(
            &r,
            channel,
            &format!("Figure {}: detection of faults on the lead vehicle's {}", 5 + k, CHANNELS[channel]),
            unit,
            &y_pred,
        );
        fault_figs.push(plot::write(&fig, &out.join(format!("figure{}", 5 + k))).map_err(CliError::Msg)?);
        faults.extend(rows);
        smallest.push((CHANNELS[channel].to_string(), min));
    }

    // Case 3
    let (without, with) = case3(model, &gain, options, &X0, 1)?;
    // the same with a 2 s prediction horizon (METHOD §7): any ego command in [a_min, a_max]
    let (_, with_horizon) = case3(model, &gain, options, &X0, HORIZON_STEPS)?;
    violations += with_horizon.violations;
    bar.inc(1);
    violations += without.violations + with.violations;
    write_csv(&out.join("acc_case3_without_monitor.csv"), &without)?;
    write_csv(&out.join("acc_case3_with_monitor.csv"), &with)?;
    let gap = |r: &AccRun| r.truth.iter().map(|x| x[P_L] - x[P_E]).collect::<Vec<f64>>();
    let len = with.time.len();
    let fig8 = Figure {
        title: "Figure 8: relative position and ego acceleration with and without the safety alert".into(),
        panels: vec![
            Panel {
                title: "gap h = p_l − p_e (the run without monitor ends at the collision)".into(),
                y_label: "h (m)".into(),
                time: with.time.clone(),
                series: vec![
                    Series::Line {
                        name: "h, with alert and braking".into(),
                        values: gap(&with),
                        color: plot::OBSERVER,
                        width: 2,
                    },
                    Series::Line {
                        name: "h, without monitor".into(),
                        values: gap(&without),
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
    };
    let fig8_svg = plot::write(&fig8, &out.join("figure8")).map_err(CliError::Msg)?;

    let sections = report_sections(
        &gain,
        &case1,
        violations,
        false_alarms,
        &faults,
        &smallest,
        &without,
        &with,
        &with_horizon,
        [fig2, fig3, fig4],
        fault_figs,
        fig8_svg,
    );
    Ok(AccOutcome {
        gain,
        violations,
        false_alarms,
        faults,
        smallest,
        collision_without: without.collided,
        collision_time_without: without.collision_time,
        collision_with: with.collided,
        min_gap_with: with.min_gap,
        min_gap_without: without.min_gap,
        alert_times: with.alert_times.clone(),
        horizon: (with_horizon.collided, with_horizon.min_gap, with_horizon.alert_times.clone()),
        sections,
    })
}

#[allow(clippy::too_many_arguments)]
fn report_sections(
    gain: &Gain,
    case1: &AccRun,
    violations: usize,
    false_alarms: usize,
    faults: &[FaultOutcome],
    smallest: &[(String, f64)],
    without: &AccRun,
    with: &AccRun,
    with_horizon: &AccRun,
    figs_case1: [String; 3],
    figs_case2: Vec<String>,
    fig8: String,
) -> Vec<Section> {
    let diag =
        |m: &nalgebra::DMatrix<f64>| (0..m.nrows()).map(|i| format!("{:.4}", m[(i, i)])).collect::<Vec<_>>().join(", ");
    let design_rows = vec![
        vec!["ρ (Theorem 4)".into(), gain.rho.map(|r| format!("{r:.5}")).unwrap_or_default(), "not reported".into()],
        vec!["H∞ gain of the width dynamics".into(), format!("{:.5}", gain.hinf_gain), "≤ √ρ".into()],
        vec!["diag(L⁺)".into(), diag(&gain.l_pos), "0.5, 0.5, 0.45, 0.5, 0.5, 0.45".into()],
        vec!["spectral radius of A − LC".into(), format!("{:.2e}", gain.spectral_radius), "< 1".into()],
        vec!["min entry of A − LC".into(), format!("{:.2e}", gain.min_ao), "≥ 0".into()],
    ];
    let widths: Vec<String> = (0..6)
        .map(|i| {
            let w: f64 = case1.lower.iter().zip(&case1.upper).skip(20).map(|(l, u)| u[i] - l[i]).sum::<f64>()
                / (case1.time.len().saturating_sub(20).max(1)) as f64;
            format!("{}: {w:.4}", CHANNELS[i])
        })
        .collect();
    let case1_html = format!(
        "<p>{}</p>{}<p>{}</p>",
        esc("Six states, zero-order hold at 0.05 s, y = x + v with |v| ≤ 0.001. The lead's command (unknown to the observer, bounded in [−3, 2] m/s²) is 0.6 sin(2πt/40) + 0.3 sin(2πt/13) m/s²; the ego follows its network controller, clipped to [−3, 2] m/s²."),
        table(&["design quantity", "boundwatch", "paper"], &design_rows),
        esc(&format!(
            "Containment violations over all ACC runs: {violations}. False alarms in the fault-free 250 s run: {false_alarms}. Mean interval widths (after the first second): {}.",
            widths.join(", ")
        ))
    );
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
        table(&["channel", "smallest detectable offset"], &sweep_rows)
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
        table(&["", "without monitor", "alert on h[t+1] (paper's rule)", "alert on h[t+1..t+40] (2 s)", "paper"], &case3_rows),
        esc("The 2 s column predicts 40 steps ahead without measurements, for any ego command in [−3, 2] m/s² (sound, METHOD §7): earlier alerts, at the price of repeated alerts while the vehicles stand close together. The figure shows the paper's rule.")
    );
    vec![
        Section {
            heading: "ACC, Case 1: sound intervals (paper Figs. 2–4)".into(),
            html: case1_html,
            figures: figs_case1.to_vec(),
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
