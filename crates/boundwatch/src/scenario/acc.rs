//! The adaptive-cruise-control case study (METHOD §6.2): the reference ACC law the shipped
//! controller imitates, the lead's command profiles, and the closed loop with the
//! observer, the monitor, sensor faults and emergency braking.
//!
//! State x = [p_l, v_l, a_l, p_e, v_e, a_e]; y = x + v (+ a sensor fault on one channel).
//! The lead's command d ∈ [−3, 2] m/s² is exogenous; the ego's command is the controller's
//! output clipped to [−3, 2], or −3 (emergency braking) while an alert is raised.

pub mod study;

pub use study::{study, AccStudy};

use super::signal::Rng;
use crate::design::Gain;
use crate::error::{Error, Result};
use crate::monitor::{Constraint, ConstraintKind, Verdict};
use crate::observer::{Observer, ObserverOptions};
use crate::system::Model;
use serde::Serialize;

/// Indices of the state.
pub const P_L: usize = 0;
pub const V_L: usize = 1;
pub const A_L: usize = 2;
pub const P_E: usize = 3;
pub const V_E: usize = 4;
pub const A_E: usize = 5;
/// Channel names, in state order.
pub const CHANNELS: [&str; 6] = ["p_l", "v_l", "a_l", "p_e", "v_e", "a_e"];

/// Parameters of the paper (§5.2).
pub const T_GAP: f64 = 1.4;
pub const D_STILL: f64 = 10.0;
pub const V_SET: f64 = 30.0;
pub const A_MIN: f64 = -3.0;
pub const A_MAX: f64 = 2.0;
/// The alert threshold on the predicted gap h[t+1].
pub const H_SAFE: f64 = 5.0;

/// The reference ACC law the shipped controller imitates, on the network's input order
/// [v_set, t_gap, v_ego, d_rel, v_rel]: speed mode a = 0.4 (v_set − v_e) while the gap
/// exceeds d_safe = t_gap v_e + d_still, spacing mode a = 0.2 (h − d_safe) + 0.8 ṽ otherwise
/// (the smaller of the two), limited to comfortable braking: a ≥ −2 m/s². Emergency braking
/// beyond that is the monitor's job.
pub fn acc_law(z: &[f64]) -> f64 {
    let (v_set, t_gap, v_ego, d_rel, v_rel) = (z[0], z[1], z[2], z[3], z[4]);
    let d_safe = t_gap * v_ego + D_STILL;
    let speed = 0.4 * (v_set - v_ego);
    let spacing = 0.2 * (d_rel - d_safe) + 0.8 * v_rel;
    speed.min(spacing).clamp(-2.0, A_MAX)
}

/// One training input [v_set, t_gap, v_ego, d_rel, v_rel] for imitating [`acc_law`]: the
/// paper's v_set and t_gap 70 % of the time, otherwise nearby values; speeds, gaps and relative
/// speeds uniform over the ranges the ACC study visits.
pub fn imitation_input(rng: &mut Rng) -> [f64; 5] {
    [
        if rng.unit() < 0.7 { V_SET } else { rng.uniform(20.0, 35.0) },
        if rng.unit() < 0.7 { T_GAP } else { rng.uniform(1.0, 1.8) },
        rng.uniform(0.0, 40.0),
        rng.uniform(0.0, 120.0),
        rng.uniform(-10.0, 10.0),
    ]
}

/// The lead vehicle's command profile (m/s², always within [−3, 2]).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LeadProfile {
    /// Gentle speed changes: 0.6 sin(2πt/40) + 0.3 sin(2πt/13).
    Cruise,
    /// Piecewise-constant phases (end time in s, command in m/s²); 0 after the last phase.
    Phases(Vec<(f64, f64)>),
}

impl LeadProfile {
    /// Stop-and-go traffic: the lead slows from 20 to 12.5 m/s, cruises, brakes at −3 m/s²
    /// to a standstill, waits, speeds up to 12.5 m/s again and brakes to a standstill once
    /// more. −3 m/s² is harder than the comfort-limited ACC law brakes (−2 m/s²).
    pub fn stop_and_go() -> Self {
        LeadProfile::Phases(vec![
            (15.0, -0.5),
            (40.0, 0.0),
            (45.5, -3.0),
            (55.0, 0.0),
            (63.34, 1.5),
            (85.0, 0.0),
            (90.5, -3.0),
        ])
    }

    /// The lead's command at time t (s) given its current speed (no reversing).
    pub fn command(&self, t: f64, v_lead: f64) -> f64 {
        let a = match self {
            LeadProfile::Cruise => {
                0.6 * (2.0 * std::f64::consts::PI * t / 40.0).sin()
                    + 0.3 * (2.0 * std::f64::consts::PI * t / 13.0).sin()
            }
            LeadProfile::Phases(phases) => phases.iter().find(|(end, _)| t < *end).map(|(_, a)| *a).unwrap_or(0.0),
        };
        if v_lead <= 0.0 && a < 0.0 {
            0.0
        } else {
            a.clamp(A_MIN, A_MAX)
        }
    }
}

/// A constant sensor offset on one channel for a time window.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Fault {
    pub channel: usize,
    pub magnitude: f64,
    pub onset_s: f64,
    pub duration_s: f64,
}

/// One closed-loop configuration.
#[derive(Debug, Clone)]
pub struct AccConfig {
    pub duration_s: f64,
    pub lead: LeadProfile,
    pub faults: Vec<Fault>,
    /// Brake at −3 m/s² while the predicted gap may be ≤ h_safe.
    pub emergency_braking: bool,
    /// Prediction horizon of the alert in steps: 1 is the paper's rule (h[t+1]); k > 1 also
    /// checks h[t+2..=t+k] for any ego command in [a_min, a_max] (METHOD §7).
    pub horizon_steps: usize,
    pub seed: u64,
}

/// What a closed-loop run recorded.
#[derive(Debug, Clone, Default, Serialize)]
pub struct AccRun {
    pub time: Vec<f64>,
    pub truth: Vec<[f64; 6]>,
    pub measured: Vec<[f64; 6]>,
    pub lower: Vec<[f64; 6]>,
    pub upper: Vec<[f64; 6]>,
    /// The interval each measurement y[t] was predicted to lie in (the fault test).
    pub y_lower: Vec<[f64; 6]>,
    pub y_upper: Vec<[f64; 6]>,
    /// Predicted lower bound of h[t+1].
    pub gap_pred_lower: Vec<f64>,
    pub ego_command: Vec<f64>,
    pub alerts: Vec<bool>,
    pub faults: Vec<[bool; 6]>,
    /// Times where an alert starts (rising edges).
    pub alert_times: Vec<f64>,
    pub violations: usize,
    pub min_gap: f64,
    pub collided: bool,
    pub collision_time: Option<f64>,
}

impl AccRun {
    /// Containment violations before time `t` (s).
    pub fn violations_before(&self, t: f64) -> usize {
        self.time
            .iter()
            .zip(self.truth.iter().zip(self.lower.iter().zip(&self.upper)))
            .filter(|(time, _)| **time < t)
            .map(|(_, (x, (l, u)))| super::count_outside(x, l, u))
            .sum()
    }
}

/// The gap constraint h = p_l − p_e ≥ h_safe.
pub fn gap_constraint(h_safe: f64) -> Constraint {
    Constraint {
        name: "gap".into(),
        kind: ConstraintKind::Linear { c: vec![1.0, 0.0, 0.0, -1.0, 0.0, 0.0], d: h_safe },
    }
}

/// Runs the closed loop. The model must have 6 states and 6 outputs, a network reading
/// [v_set, t_gap, v_ego, d_rel, v_rel] through the measurement, and one exogenous input
/// (the lead's command) through E.
pub fn run(model: &Model, gain: &Gain, options: ObserverOptions, x0: &[f64], config: &AccConfig) -> Result<AccRun> {
    if model.n() != 6 || model.p() != 6 || model.e.ncols() != 1 || model.coupling.network.outputs() != 1 {
        return Err(Error::invalid("acc", "needs 6 states, 6 outputs, one lead input and a one-output controller"));
    }
    let mut observer = Observer::new(model, gain, options)?;
    let gap = gap_constraint(H_SAFE);
    let mut rng = Rng::new(config.seed);
    let b = &model.bounds;
    let (u_lo, u_hi) = (&b.u.lower, &b.u.upper);
    let u = b.u.lower.clone();
    let steps = (config.duration_s / model.ts).round() as usize;
    let mut x: Vec<f64> = x0.to_vec();
    let mut run = AccRun { min_gap: f64::INFINITY, ..Default::default() };
    let mut alert = false;
    for k in 0..steps {
        let t = k as f64 * model.ts;
        let v: Vec<f64> = (0..6).map(|i| rng.uniform(b.v.lower[i], b.v.upper[i])).collect();
        let mut y = model.output(&x, &v);
        for f in &config.faults {
            if t >= f.onset_s - 1e-9 && t < f.onset_s + f.duration_s - 1e-9 {
                y[f.channel] += f.magnitude;
            }
        }
        // the ego's command: the controller on the measured data, or emergency braking
        let command = if config.emergency_braking && alert { A_MIN } else { model.network_output(&y, &u)[0] };
        let step = observer.step_with_applied_output(&y, u_lo, u_hi, &[command])?;
        run.violations += super::count_outside(&x, step.x.lower(), step.x.upper());
        let pred = gap.verdict(step.x_pred, step.y_pred);
        let (h_pred_lo, _) = crate::monitor::linear_range(&[1.0, 0.0, 0.0, -1.0, 0.0, 0.0], step.x_pred);
        let arr = |s: &[f64]| -> [f64; 6] { [s[0], s[1], s[2], s[3], s[4], s[5]] };
        run.time.push(t);
        run.truth.push(arr(&x));
        run.measured.push(arr(&y));
        run.lower.push(arr(step.x.lower()));
        run.upper.push(arr(step.x.upper()));
        run.y_lower.push(arr(step.y.lower()));
        run.y_upper.push(arr(step.y.upper()));
        run.faults.push([
            step.faults[0],
            step.faults[1],
            step.faults[2],
            step.faults[3],
            step.faults[4],
            step.faults[5],
        ]);
        run.gap_pred_lower.push(h_pred_lo);
        run.ego_command.push(command);
        let mut new_alert = pred != Verdict::Safe;
        if config.horizon_steps > 1 && !new_alert {
            observer.predict_ahead(config.horizon_steps, &[A_MIN], &[A_MAX], |_, x| {
                // a linear constraint reads only the state interval
                new_alert |= gap.verdict(x, Default::default()) != Verdict::Safe;
            })?;
        }
        if new_alert && !alert {
            run.alert_times.push(t);
        }
        alert = new_alert;
        run.alerts.push(alert);
        let h = x[P_L] - x[P_E];
        run.min_gap = run.min_gap.min(h);
        if h <= 0.0 {
            run.collided = true;
            run.collision_time = Some(t);
            break;
        }
        let lead = config.lead.command(t, x[V_L]);
        let effect: Vec<f64> = (0..6).map(|i| model.coupling.output_matrix[(i, 0)] * command).collect();
        let w: Vec<f64> = (0..6).map(|i| rng.uniform(b.w.lower[i], b.w.upper[i])).collect();
        x = super::next_state_with_effect(model, &x, &effect, &[lead], &w);
    }
    Ok(run)
}

/// Case 1: the fault-free closed loop over [`CASE_DURATION_S`] with the cruising lead.
pub fn case1(model: &Model, gain: &Gain, options: ObserverOptions, x0: &[f64]) -> Result<AccRun> {
    let config = AccConfig {
        duration_s: CASE_DURATION_S,
        lead: LeadProfile::Cruise,
        faults: vec![],
        emergency_braking: false,
        horizon_steps: 1,
        seed: 3,
    };
    run(model, gain, options, x0, &config)
}

/// Case 3: the stop-and-go lead for 120 s, without and with the alert and emergency braking,
/// the alert looking `horizon_steps` ahead (1: the paper's rule).
pub fn case3(
    model: &Model,
    gain: &Gain,
    options: ObserverOptions,
    x0: &[f64],
    horizon_steps: usize,
) -> Result<(AccRun, AccRun)> {
    let mut config = AccConfig {
        duration_s: 120.0,
        lead: LeadProfile::stop_and_go(),
        faults: vec![],
        emergency_braking: false,
        horizon_steps,
        seed: 5,
    };
    let without = run(model, gain, options, x0, &config)?;
    config.emergency_braking = true;
    Ok((without, run(model, gain, options, x0, &config)?))
}

/// The paper's fault experiment (Case 2): offsets switched on at 200, 210 and 220 s.
pub const FAULT_ONSETS_S: [f64; 3] = [200.0, 210.0, 220.0];
/// How long each offset stays on (the paper does not say; each is a separate 5 s pulse).
pub const FAULT_DURATION_S: f64 = 5.0;
/// Length of the Case 1 and Case 2 runs.
pub const CASE_DURATION_S: f64 = 250.0;

/// The paper's faults per channel: (channel, magnitudes, detected in the paper).
pub fn paper_faults() -> [(usize, [f64; 3], [bool; 3]); 3] {
    [
        (P_L, [0.05, 0.1, 0.5], [true, true, true]),
        (V_L, [0.09, 0.12, 0.2], [false, true, true]),
        (A_L, [1.0, 2.0, -3.0], [false, false, false]),
    ]
}

/// One row of the fault table.
#[derive(Debug, Clone, Serialize)]
pub struct FaultOutcome {
    pub channel: String,
    pub magnitude: f64,
    pub onset_s: f64,
    pub detected: bool,
    pub detected_at_s: Option<f64>,
    pub paper_detected: bool,
}

/// First time in [onset, onset + duration) where `channel` is flagged.
pub fn detection_time(run: &AccRun, channel: usize, onset_s: f64, duration_s: f64) -> Option<f64> {
    run.time
        .iter()
        .zip(&run.faults)
        .find(|(t, f)| **t >= onset_s - 1e-9 && **t < onset_s + duration_s - 1e-9 && f[channel])
        .map(|(t, _)| *t)
}

/// Case 2 on one channel: the three offsets, the run, and the table rows.
pub fn fault_case(
    model: &Model,
    gain: &Gain,
    options: ObserverOptions,
    x0: &[f64],
    channel: usize,
    magnitudes: &[f64; 3],
    paper: &[bool; 3],
) -> Result<(AccRun, Vec<FaultOutcome>)> {
    let faults: Vec<Fault> = magnitudes
        .iter()
        .zip(FAULT_ONSETS_S)
        .map(|(m, onset)| Fault { channel, magnitude: *m, onset_s: onset, duration_s: FAULT_DURATION_S })
        .collect();
    let config = AccConfig {
        duration_s: CASE_DURATION_S,
        lead: LeadProfile::Cruise,
        faults: faults.clone(),
        emergency_braking: false,
        horizon_steps: 1,
        seed: 11 + channel as u64,
    };
    let run = run(model, gain, options, x0, &config)?;
    let rows = faults
        .iter()
        .zip(paper)
        .map(|(f, p)| {
            let at = detection_time(&run, channel, f.onset_s, f.duration_s);
            FaultOutcome {
                channel: CHANNELS[channel].to_string(),
                magnitude: f.magnitude,
                onset_s: f.onset_s,
                detected: at.is_some(),
                detected_at_s: at,
                paper_detected: *p,
            }
        })
        .collect();
    Ok((run, rows))
}

/// The smallest positive offset on `channel` detected at onset (200 s), by bisection to 0.1 %.
pub fn smallest_detectable(
    model: &Model,
    gain: &Gain,
    options: ObserverOptions,
    x0: &[f64],
    channel: usize,
) -> Result<f64> {
    let detected = |m: f64| -> Result<bool> {
        let config = AccConfig {
            duration_s: FAULT_ONSETS_S[0] + 1.0,
            lead: LeadProfile::Cruise,
            faults: vec![Fault { channel, magnitude: m, onset_s: FAULT_ONSETS_S[0], duration_s: 1.0 }],
            emergency_braking: false,
            horizon_steps: 1,
            seed: 11 + channel as u64,
        };
        let r = run(model, gain, options, x0, &config)?;
        Ok(detection_time(&r, channel, FAULT_ONSETS_S[0], 1.0).is_some())
    };
    let (mut lo, mut hi) = (0.0, 1e-3);
    while !detected(hi)? {
        lo = hi;
        hi *= 2.0;
        if hi > 1e4 {
            return Ok(f64::INFINITY);
        }
    }
    while hi - lo > 1e-3 * hi {
        let mid = 0.5 * (lo + hi);
        if detected(mid)? {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Ok(hi)
}
