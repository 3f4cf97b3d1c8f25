//! The whole ACC study (METHOD §6.2, Cases 1–3) and its accounting: which samples are
//! soundness checks, what counts as a false alarm, the interval widths, and the verdict.
//!
//! What is checked, and under which assumption (every count is over the whole of each run):
//! - **containment** (sample × state): the true state lies in the observer's interval. This is
//!   a soundness check wherever Assumption 1 holds: the fault-free runs of Cases 1 and 3, and
//!   the part of each Case 2 run before its first fault. During and after a sensor fault the
//!   nominal observer's assumption (y = Cx + v, |v| ≤ v̄) is broken, so its containment count
//!   there is reported separately, as information, not as a check;
//! - **false alarms** (sample × channel): a fault flag where no fault is injected, in the
//!   fault-free runs and before the first fault of each Case 2 run;
//! - **collisions**: the true gap h = p_l − p_e reached 0.

use super::{
    case1, case3, fault_case, paper_faults, smallest_detectable, AccRun, FaultOutcome, CHANNELS, FAULT_ONSETS_S, P_E,
    P_L,
};
use crate::design::{design, Gain, GainReport};
use crate::error::{Error, Result};
use crate::io::SystemFile;
use crate::scenario::count_outside;
use rayon::prelude::*;
use serde::Serialize;

/// The study's inputs that come from the system file's `[simulation]` section.
#[derive(Debug, Clone, PartialEq)]
pub struct StudySettings {
    /// The true initial state x[0] (inside `bounds.x0`).
    pub x0: Vec<f64>,
    /// Steps of the multi-step alert (METHOD §7); 1 is the paper's rule only.
    pub alert_horizon_steps: usize,
}

impl StudySettings {
    /// Reads the settings from the system file (`[simulation] x0`, `alert_horizon_steps`).
    pub fn from_spec(spec: &SystemFile) -> Result<Self> {
        let sim = spec.simulation.as_ref().ok_or_else(|| {
            Error::invalid("simulation", "the ACC study needs a [simulation] section with the true x0")
        })?;
        Ok(StudySettings { x0: sim.x0.clone(), alert_horizon_steps: sim.alert_horizon_steps })
    }
}

/// Case 1: the fault-free closed loop with the cruising lead.
#[derive(Debug, Clone, Serialize)]
pub struct Case1 {
    /// Samples in the run.
    pub samples: usize,
    /// Containment violations (sample × state); must be 0.
    pub violations: usize,
    /// Fault flags (sample × channel) in the fault-free run; must be 0.
    pub false_alarms: usize,
    /// Mean interval width per state after the first second (state name, width).
    pub mean_widths: Vec<(String, f64)>,
    #[serde(skip)]
    pub run: AccRun,
}

/// Case 2 on one channel: three offsets switched on in turn.
#[derive(Debug, Clone, Serialize)]
pub struct FaultChannel {
    /// The faulty channel's name.
    pub channel: String,
    /// The channel's index.
    pub index: usize,
    /// One row per injected offset.
    pub faults: Vec<FaultOutcome>,
    /// The smallest positive offset detected at its onset (bisection to 0.1 %).
    pub smallest_detectable: f64,
    /// Containment violations before the first fault (a soundness check; must be 0).
    pub violations_before_faults: usize,
    /// Fault flags before the first fault (false alarms; must be 0).
    pub false_alarms_before_faults: usize,
    /// Containment violations of the nominal observer from the first fault on. Not a
    /// soundness check: the faults break the assumption the nominal observer relies on.
    pub nominal_violations_under_faults: usize,
    /// Samples from the first fault on where another channel than the faulty one is
    /// flagged (the nominal observer has absorbed the faulty measurement).
    pub other_channels_flagged: usize,
    #[serde(skip)]
    pub run: AccRun,
}

/// Outcome of one Case 3 run.
#[derive(Debug, Clone, Serialize)]
pub struct BrakingRun {
    /// The true gap reached 0.
    pub collided: bool,
    /// When it did.
    pub collision_time_s: Option<f64>,
    /// Smallest true gap over the run (m).
    pub min_gap_m: f64,
    /// Rising edges of the alert.
    pub alert_times_s: Vec<f64>,
    /// Containment violations (sample × state); must be 0.
    pub violations: usize,
    #[serde(skip)]
    pub run: AccRun,
}

impl BrakingRun {
    fn new(run: AccRun) -> Self {
        BrakingRun {
            collided: run.collided,
            collision_time_s: run.collision_time,
            min_gap_m: run.min_gap,
            alert_times_s: run.alert_times.clone(),
            violations: run.violations,
            run,
        }
    }
}

/// Case 3: the stop-and-go lead without a monitor, with the paper's one-step alert, and with
/// the multi-step alert.
#[derive(Debug, Clone, Serialize)]
pub struct Case3 {
    /// Steps of the multi-step alert.
    pub alert_horizon_steps: usize,
    pub without_monitor: BrakingRun,
    pub paper_rule: BrakingRun,
    pub horizon_rule: BrakingRun,
}

/// The soundness checks of the whole study, summed over every run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Checks {
    /// Samples × states checked for containment where the assumptions hold.
    pub containment_checks: usize,
    /// Of those, how many failed; must be 0.
    pub violations: usize,
    /// Samples × channels checked for false alarms.
    pub alarm_checks: usize,
    /// Of those, how many were flagged; must be 0.
    pub false_alarms: usize,
}

impl Checks {
    /// Every check passed.
    pub fn passed(&self) -> bool {
        self.violations == 0 && self.false_alarms == 0
    }
}

/// The whole ACC study.
#[derive(Debug, Clone, Serialize)]
pub struct AccStudy {
    /// The verified gain.
    pub design: GainReport,
    pub case1: Case1,
    pub case2: Vec<FaultChannel>,
    pub case3: Case3,
    /// The soundness checks over all runs.
    pub checks: Checks,
    #[serde(skip)]
    pub gain: Gain,
}

/// Fault flags (sample × channel) in the samples before `until` (s).
fn flags_before(run: &AccRun, until: f64) -> usize {
    run.time.iter().zip(&run.faults).filter(|(t, _)| **t < until).map(|(_, f)| f.iter().filter(|x| **x).count()).sum()
}

/// Mean width per state over the samples after the first `skip`.
fn mean_widths(run: &AccRun, skip: usize) -> Vec<(String, f64)> {
    let count = run.time.len().saturating_sub(skip).max(1) as f64;
    (0..6)
        .map(|i| {
            let sum: f64 = run.lower.iter().zip(&run.upper).skip(skip).map(|(l, u)| u[i] - l[i]).sum();
            (CHANNELS[i].to_string(), sum / count)
        })
        .collect()
}

/// Runs Cases 1–3 for the system file (the ACC model with its controller) and does the
/// accounting. `progress` is called with a short label after each part (for a progress bar).
pub fn study(spec: &SystemFile, progress: &(dyn Fn(&str) + Sync)) -> Result<AccStudy> {
    let settings = StudySettings::from_spec(spec)?;
    let gain = design(&spec.model, &spec.design)?;
    let (model, options, x0) = (&spec.model, spec.options, &settings.x0[..]);

    let run1 = case1(model, &gain, options, x0)?;
    progress("case 1");
    let samples = run1.time.len();
    let case1 = Case1 {
        samples,
        violations: run1.violations,
        false_alarms: flags_before(&run1, f64::INFINITY),
        mean_widths: mean_widths(&run1, 20),
        run: run1,
    };

    let first_onset = FAULT_ONSETS_S[0];
    let case2 = paper_faults()
        .into_par_iter()
        .map(|(channel, magnitudes, paper)| {
            let (run, faults) = fault_case(model, &gain, options, x0, channel, &magnitudes, &paper)?;
            let smallest = smallest_detectable(model, &gain, options, x0, channel)?;
            let under_faults: usize = run
                .time
                .iter()
                .zip(run.truth.iter().zip(run.lower.iter().zip(&run.upper)))
                .filter(|(t, _)| **t >= first_onset)
                .map(|(_, (x, (l, u)))| count_outside(x, l, u))
                .sum();
            let other = run
                .time
                .iter()
                .zip(&run.faults)
                .filter(|(t, f)| **t >= first_onset && f.iter().enumerate().any(|(k, x)| *x && k != channel))
                .count();
            progress("case 2");
            Ok(FaultChannel {
                channel: CHANNELS[channel].to_string(),
                index: channel,
                faults,
                smallest_detectable: smallest,
                violations_before_faults: run.violations_before(first_onset),
                false_alarms_before_faults: flags_before(&run, first_onset),
                nominal_violations_under_faults: under_faults,
                other_channels_flagged: other,
                run,
            })
        })
        .collect::<Result<Vec<FaultChannel>>>()?;

    let (without, with) = case3(model, &gain, options, x0, 1)?;
    let (_, with_horizon) = case3(model, &gain, options, x0, settings.alert_horizon_steps)?;
    progress("case 3");
    let case3 = Case3 {
        alert_horizon_steps: settings.alert_horizon_steps,
        without_monitor: BrakingRun::new(without),
        paper_rule: BrakingRun::new(with),
        horizon_rule: BrakingRun::new(with_horizon),
    };

    let case3_runs = [&case3.without_monitor.run, &case3.paper_rule.run, &case3.horizon_rule.run];
    let pre_fault = |c: &FaultChannel| c.run.time.iter().filter(|t| **t < first_onset).count();
    let fault_free_samples = case1.samples
        + case3_runs.iter().map(|r| r.time.len()).sum::<usize>()
        + case2.iter().map(pre_fault).sum::<usize>();
    let checks = Checks {
        containment_checks: 6 * fault_free_samples,
        violations: case1.violations
            + case2.iter().map(|c| c.violations_before_faults).sum::<usize>()
            + case3_runs.iter().map(|r| r.violations).sum::<usize>(),
        alarm_checks: 6 * fault_free_samples,
        false_alarms: case1.false_alarms
            + case2.iter().map(|c| c.false_alarms_before_faults).sum::<usize>()
            + case3_runs.iter().map(|r| flags_before(r, f64::INFINITY)).sum::<usize>(),
    };
    Ok(AccStudy { design: GainReport::from(&gain), case1, case2, case3, checks, gain })
}

/// The true gap h = p_l − p_e of every sample of a run.
pub fn true_gap(run: &AccRun) -> Vec<f64> {
    run.truth.iter().map(|x| x[P_L] - x[P_E]).collect()
}
