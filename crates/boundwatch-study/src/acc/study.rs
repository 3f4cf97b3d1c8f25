//! The whole ACC study (docs/method.md §6.2, Cases 1–3) and its accounting: which samples are
//! soundness checks, what counts as a false alarm, the interval widths, and the verdict.
//!
//! What is checked, and under which assumption (every count is over the whole of each run):
//! - **containment of the paper's observer** (sample × state): the true state lies in its
//!   interval. A soundness check wherever Assumption 1 holds: the fault-free runs of Cases 1
//!   and 3, and each Case 2 run before its first fault. During and after a sensor fault its
//!   assumption (y = Cx + v, |v| ≤ v̄) is broken, so its count there is information, not a
//!   check;
//! - **containment of the fault-tolerant estimate** (sample × state) of the bank of observers
//!   over the whole of every Case 2 run, faults included: a soundness check under the fault
//!   assumption (at most `max_faulty` faulty sensor units at a time, which Case 2 satisfies);
//! - **isolation** (sample × healthy channel): the bank never proves a healthy channel faulty;
//! - **false alarms** (sample × channel): a fault flag where no fault is injected, in the
//!   fault-free runs and before the first fault of each Case 2 run;
//! - **the shield** (Case 3, every controller): the true gap never falls below h_safe, every
//!   step is certified, the simulated lead never reverses (the declared invariant);
//! - **collisions**: the true gap h = p_l − p_e reached 0.

use super::campaign::{AccShieldRunner, ShieldSummary};
use super::{
    case1, case3, fault_case, paper_faults, smallest_detectable, AccLoop, AccRun, Assurance, FaultOutcome,
    HorizonInput, CHANNELS, FAULT_ONSETS_S, H_SAFE, P_E, P_L,
};
use boundwatch::config::SystemFile;
use boundwatch::design::{design, Gain, GainReport};
use boundwatch::network::Network;
use boundwatch::observer::bank::Bank;
use boundwatch::shield::{Shield, ShieldSpec};
use boundwatch::{Error, Result};
use rayon::prelude::*;
use serde::Serialize;

/// A controller for Case 3 besides the system file's own.
#[derive(Debug, Clone)]
pub struct Controller {
    /// Its name in the report.
    pub name: String,
    /// The network, with the same inputs and outputs as the file's.
    pub network: Network,
}

/// The study's inputs that come from the system file's `[simulation]` section.
#[derive(Debug, Clone, PartialEq)]
pub struct StudySettings {
    /// The true initial state x\[0\] (inside `bounds.x0`).
    pub x0: Vec<f64>,
    /// Steps of the multi-step alert (docs/method.md §7); 1 is the paper's rule only.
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
    /// The run behind the numbers (not serialised).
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
    /// Containment violations of the bank's fault-tolerant estimate over the whole run; a
    /// soundness check under the fault assumption (must be 0).
    pub tolerant_violations: usize,
    /// Containment violations of the bank's nominal estimate (the member using every channel
    /// not excluded) over the whole run; information (it trusts a faulty channel until the
    /// channel is proven).
    pub bank_nominal_violations: usize,
    /// Samples × channels where the bank proved a healthy channel faulty (must be 0).
    pub wrongly_named: usize,
    /// Samples where the fault assumption was refuted (0 expected: one faulty channel).
    pub assumption_refuted: usize,
    /// Mean width per state of the tolerant estimate over the whole run after the first second.
    pub tolerant_mean_widths: Vec<(String, f64)>,
    /// The run behind the numbers (not serialised).
    #[serde(skip)]
    pub run: AccRun,
}

impl FaultChannel {
    /// Samples × states of the fault-tolerant estimate checked (the whole run).
    pub fn tolerant_checks(&self) -> usize {
        6 * self.run.time.len()
    }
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
    /// Samples where the true gap was below h_safe.
    pub gap_violations: usize,
    /// Rising edges of the alert.
    pub alert_times_s: Vec<f64>,
    /// Intervention episodes: the applied command is not the controller's.
    pub interventions: usize,
    /// Their total duration (s).
    pub intervention_s: f64,
    /// Containment violations (sample × state); must be 0.
    pub violations: usize,
    /// Steps the shield could not certify (must be 0 with the shield).
    pub uncertified_steps: usize,
    /// Steps where the simulated lead reversed (must be 0).
    pub invariant_violations: usize,
    /// The run behind the numbers (not serialised).
    #[serde(skip)]
    pub run: AccRun,
}

impl BrakingRun {
    fn new(run: AccRun, ts: f64) -> Self {
        let edges = run.interventions.iter().zip(std::iter::once(&false).chain(&run.interventions));
        BrakingRun {
            collided: run.collided,
            collision_time_s: run.collision_time,
            min_gap_m: run.min_gap,
            gap_violations: true_gap(&run).iter().filter(|h| **h < H_SAFE).count(),
            alert_times_s: run.alert_times.clone(),
            interventions: edges.filter(|(now, before)| **now && !**before).count(),
            intervention_s: run.interventions.iter().filter(|i| **i).count() as f64 * ts,
            violations: run.violations,
            uncertified_steps: run.uncertified_steps,
            invariant_violations: run.invariant_violations,
            run,
        }
    }
}

/// Case 3 for one controller: the stop-and-go lead without a monitor, with the paper's
/// one-step alert, with the multi-step alert, and with the shield.
#[derive(Debug, Clone, Serialize)]
pub struct ControllerRuns {
    /// The controller's name.
    pub controller: String,
    /// The controller alone.
    pub without_monitor: BrakingRun,
    /// With the paper's one-step alert and braking.
    pub paper_rule: BrakingRun,
    /// With the multi-step alert (the controller bounded over the predicted states) and
    /// braking.
    pub horizon_rule: BrakingRun,
    /// With the multi-step alert assuming any command in the actuator range, and braking.
    pub horizon_actuator_range: BrakingRun,
    /// With the shield.
    pub shield: BrakingRun,
}

impl ControllerRuns {
    /// The five runs, in the order of the fields.
    pub fn runs(&self) -> [&BrakingRun; 5] {
        [&self.without_monitor, &self.paper_rule, &self.horizon_rule, &self.horizon_actuator_range, &self.shield]
    }
}

/// Case 3 for every controller.
#[derive(Debug, Clone, Serialize)]
pub struct Case3 {
    /// Steps of the multi-step alert.
    pub alert_horizon_steps: usize,
    /// The system file's controller first.
    pub controllers: Vec<ControllerRuns>,
}

/// Runs and steps of the study's randomised-lead campaign (per controller and assurance).
pub const CAMPAIGN_RUNS: u64 = 200;
/// Steps per campaign run (20 s).
pub const CAMPAIGN_STEPS: u64 = 400;
/// Seed of the campaign.
pub const CAMPAIGN_SEED: u64 = 2024;

/// One controller against [`CAMPAIGN_RUNS`] randomised leads (stop-and-go, hard braking to a
/// stop at random times, small recoverable initial gaps, noise at its bounds): the same runs
/// with the shield, the paper's rule and no assurance (`boundwatch campaign FILE --shield`
/// runs more).
#[derive(Debug, Clone, Serialize)]
pub struct Campaign {
    /// The controller's name.
    pub controller: String,
    /// With the shield.
    pub shield: ShieldSummary,
    /// With the paper's rule.
    pub paper_rule: ShieldSummary,
    /// Without assurance.
    pub none: ShieldSummary,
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
    /// Samples × states of the fault-tolerant estimate checked (whole Case 2 runs).
    pub tolerant_checks: usize,
    /// Of those, how many failed; must be 0.
    pub tolerant_violations: usize,
    /// Samples × healthy channels checked for a wrong isolation (whole Case 2 runs).
    pub isolation_checks: usize,
    /// Of those, how many were proven faulty; must be 0.
    pub wrong_isolations: usize,
    /// Steps of the shielded runs (Case 3 and the campaign, every controller).
    pub shield_steps: usize,
    /// Shielded steps with the true gap below h_safe, uncertified, with the lead reversing,
    /// or with the truth outside the observer's interval; must be 0.
    pub shield_failures: usize,
}

impl Checks {
    /// The soundness accounting over every run whose assumptions hold.
    fn count(case1: &Case1, case2: &[FaultChannel], case3: &Case3, campaign: &[Campaign]) -> Checks {
        let first_onset = FAULT_ONSETS_S[0];
        let case3_runs: Vec<&BrakingRun> = case3.controllers.iter().flat_map(|c| c.runs()).collect();
        let pre_fault = |c: &FaultChannel| c.run.time.iter().filter(|t| **t < first_onset).count();
        let fault_free_samples = case1.samples
            + case3_runs.iter().map(|r| r.run.time.len()).sum::<usize>()
            + case2.iter().map(pre_fault).sum::<usize>();
        let case2_samples: usize = case2.iter().map(|c| c.run.time.len()).sum();
        let tolerant_checks = case2.iter().map(FaultChannel::tolerant_checks).sum();
        let shield_runs = case3.controllers.iter().map(|c| &c.shield);
        Checks {
            containment_checks: 6 * fault_free_samples,
            violations: case1.violations
                + case2.iter().map(|c| c.violations_before_faults).sum::<usize>()
                + case3_runs.iter().map(|r| r.violations).sum::<usize>(),
            alarm_checks: 6 * fault_free_samples,
            false_alarms: case1.false_alarms
                + case2.iter().map(|c| c.false_alarms_before_faults).sum::<usize>()
                + case3_runs.iter().map(|r| flags_before(&r.run, f64::INFINITY)).sum::<usize>(),
            tolerant_checks,
            tolerant_violations: case2.iter().map(|c| c.tolerant_violations).sum(),
            isolation_checks: 5 * case2_samples,
            wrong_isolations: case2.iter().map(|c| c.wrongly_named).sum(),
            shield_steps: shield_runs.clone().map(|r| r.run.time.len()).sum::<usize>()
                + campaign.iter().map(|c| c.shield.steps as usize).sum::<usize>(),
            shield_failures: shield_runs
                .map(|r| r.gap_violations + r.uncertified_steps + r.invariant_violations + usize::from(r.collided))
                .sum::<usize>()
                + campaign
                    .iter()
                    .map(|c| {
                        let s = &c.shield;
                        (s.safety_violations
                            + s.collisions
                            + s.uncertified_steps
                            + s.invariant_violations
                            + s.containment_violations) as usize
                    })
                    .sum::<usize>(),
        }
    }

    /// Every check passed.
    pub fn passed(&self) -> bool {
        self.violations == 0
            && self.false_alarms == 0
            && self.tolerant_violations == 0
            && self.wrong_isolations == 0
            && self.shield_failures == 0
    }
}

/// The whole ACC study.
#[derive(Debug, Clone, Serialize)]
pub struct AccStudy {
    /// The verified gain.
    pub design: GainReport,
    /// Case 1: the fault-free loop.
    pub case1: Case1,
    /// Case 2: sensor faults, one run per faulty channel.
    pub case2: Vec<FaultChannel>,
    /// Case 3: alerts, braking and the shield, per controller.
    pub case3: Case3,
    /// The randomised-lead campaign, per controller.
    pub campaign: Vec<Campaign>,
    /// The soundness checks over all runs.
    pub checks: Checks,
    /// The verified gain (not serialised).
    #[serde(skip)]
    pub gain: Gain,
    /// The model's sampling period ts (s; not serialised).
    #[serde(skip)]
    pub ts: f64,
}

impl AccStudy {
    /// How far the multi-step alert of Case 3 looks ahead (s).
    pub fn alert_horizon_s(&self) -> f64 {
        self.case3.alert_horizon_steps as f64 * self.ts
    }

    /// The length of one campaign run (s).
    pub fn campaign_run_s(&self) -> f64 {
        CAMPAIGN_STEPS as f64 * self.ts
    }
}

/// Fault flags (sample × channel) in the samples before `until` (s).
fn flags_before(run: &AccRun, until: f64) -> usize {
    run.time.iter().zip(&run.faults).filter(|(t, _)| **t < until).map(|(_, f)| f.iter().filter(|x| **x).count()).sum()
}

/// Mean width per state of the intervals [lower, upper] over the samples after the first `skip`.
fn mean_widths(lower: &[[f64; 6]], upper: &[[f64; 6]], skip: usize) -> Vec<(String, f64)> {
    let count = lower.len().saturating_sub(skip).max(1) as f64;
    (0..6)
        .map(|i| {
            let sum: f64 = lower.iter().zip(upper).skip(skip).map(|(l, u)| u[i] - l[i]).sum();
            (CHANNELS[i].to_string(), sum / count)
        })
        .collect()
}

/// Case 3 for one controller (`setup` carries it, its gain and its shield): the five runs.
fn controller_runs(name: &str, setup: &AccLoop, x0: &[f64], horizon: usize) -> Result<ControllerRuns> {
    let ts = setup.model.ts;
    let one = |assurance, steps, input| case3(setup, x0, assurance, steps, input).map(|r| BrakingRun::new(r, ts));
    Ok(ControllerRuns {
        controller: name.to_string(),
        without_monitor: one(Assurance::None, 1, HorizonInput::Controller)?,
        paper_rule: one(Assurance::PaperRule, 1, HorizonInput::Controller)?,
        horizon_rule: one(Assurance::PaperRule, horizon, HorizonInput::Controller)?,
        horizon_actuator_range: one(Assurance::PaperRule, horizon, HorizonInput::ActuatorRange)?,
        shield: one(Assurance::Shield, 1, HorizonInput::Controller)?,
    })
}

/// The campaign of one controller: the same [`CAMPAIGN_RUNS`] runs for each assurance, in
/// parallel.
fn campaign(spec: &SystemFile, shield_spec: &ShieldSpec, name: &str, setup: &AccLoop) -> Result<Campaign> {
    let runner = AccShieldRunner::new(&setup.model, &setup.gain, setup.options, &spec.safety, shield_spec)?;
    let one = |assurance| -> Result<ShieldSummary> {
        let runs = (0..CAMPAIGN_RUNS)
            .into_par_iter()
            .map_init(|| runner.clone(), |r, index| r.run(CAMPAIGN_SEED, index, CAMPAIGN_STEPS, assurance))
            .collect::<Result<Vec<ShieldSummary>>>()?;
        Ok(runs.iter().fold(ShieldSummary::default(), |acc, s| acc.merge(s)))
    };
    Ok(Campaign {
        controller: name.to_string(),
        shield: one(Assurance::Shield)?,
        paper_rule: one(Assurance::PaperRule)?,
        none: one(Assurance::None)?,
    })
}

/// Runs Cases 1–3 for the system file (the ACC model with its controller, named `primary`
/// in the report; Case 3 also for every controller of `compare`) and does the accounting.
/// `progress` is called with a short label after each part (for a progress bar): once for
/// Case 1, once per Case 2 channel, once per controller for the campaign and once for Case 3.
pub fn study(
    spec: &SystemFile,
    primary: &str,
    compare: &[Controller],
    progress: &(dyn Fn(&str) + Sync),
) -> Result<AccStudy> {
    let settings = StudySettings::from_spec(spec)?;
    let shield_spec = spec.shield.as_ref().ok_or_else(|| {
        Error::invalid("shield", "the ACC study needs a [shield] section (runtime assurance, Case 3)")
    })?;
    let gain = design(&spec.model, &spec.design)?;
    let x0 = &settings.x0[..];
    let setup = AccLoop::new(&spec.model, &gain, spec.options)?;

    let case1 = case1_summary(&setup, x0)?;
    progress("case 1");
    let case2 = case2_channels(spec, &gain, &setup, x0, progress)?;
    let loops = shielded_loops(spec, shield_spec, primary, compare, &setup)?;
    let horizon = settings.alert_horizon_steps;
    let campaign = loops
        .iter()
        .map(|(name, l)| {
            let c = campaign(spec, shield_spec, name, l);
            progress("campaign");
            c
        })
        .collect::<Result<Vec<Campaign>>>()?;
    let controllers = loops
        .into_par_iter()
        .map(|(name, l)| {
            let runs = controller_runs(&name, &l, x0, horizon);
            progress("case 3");
            runs
        })
        .collect::<Result<Vec<ControllerRuns>>>()?;
    let case3 = Case3 { alert_horizon_steps: horizon, controllers };
    let checks = Checks::count(&case1, &case2, &case3, &campaign);
    Ok(AccStudy { design: GainReport::from(&gain), case1, case2, case3, campaign, checks, gain, ts: spec.model.ts })
}

/// Case 1: the run and its counts.
fn case1_summary(setup: &AccLoop, x0: &[f64]) -> Result<Case1> {
    let run1 = case1(setup, x0)?;
    let samples = run1.time.len();
    Ok(Case1 {
        samples,
        violations: run1.violations,
        false_alarms: flags_before(&run1, f64::INFINITY),
        mean_widths: mean_widths(&run1.lower, &run1.upper, 20),
        run: run1,
    })
}

/// Case 2: the paper's faults on each lead channel in parallel, with the bank (designed for
/// the file's `[faults]`, or one faulty channel without it) and the smallest detectable offset.
fn case2_channels(
    spec: &SystemFile,
    gain: &Gain,
    setup: &AccLoop,
    x0: &[f64],
    progress: &(dyn Fn(&str) + Sync),
) -> Result<Vec<FaultChannel>> {
    let first_onset = FAULT_ONSETS_S[0];
    let faults = spec.faults.clone().unwrap_or_default();
    let bank = Bank::design(&spec.model, gain, &spec.design, spec.options, &faults)?;
    let faulty = setup.clone().with_bank(bank);
    paper_faults()
        .into_par_iter()
        .map(|(channel, magnitudes, paper)| {
            let (run, faults) = fault_case(&faulty, x0, channel, &magnitudes, &paper)?;
            let smallest = smallest_detectable(setup, x0, channel)?;
            let other = run
                .time
                .iter()
                .zip(&run.faults)
                .filter(|(t, f)| **t >= first_onset && f.iter().enumerate().any(|(k, x)| *x && k != channel))
                .count();
            let all = (f64::NEG_INFINITY, f64::INFINITY);
            let wrongly_named =
                run.proven.iter().map(|p| p.iter().enumerate().filter(|(c, x)| **x && *c != channel).count()).sum();
            progress("case 2");
            Ok(FaultChannel {
                channel: CHANNELS[channel].to_string(),
                index: channel,
                faults,
                smallest_detectable: smallest,
                violations_before_faults: run.violations_before(first_onset),
                false_alarms_before_faults: flags_before(&run, first_onset),
                nominal_violations_under_faults: run.violations_between(&run.lower, &run.upper, first_onset, all.1),
                other_channels_flagged: other,
                tolerant_violations: run.violations_between(&run.tolerant_lower, &run.tolerant_upper, all.0, all.1),
                bank_nominal_violations: run.violations_between(&run.bank_lower, &run.bank_upper, all.0, all.1),
                wrongly_named,
                assumption_refuted: run.assumption_refuted.iter().filter(|r| **r).count(),
                tolerant_mean_widths: mean_widths(&run.tolerant_lower, &run.tolerant_upper, 20),
                run,
            })
        })
        .collect::<Result<Vec<FaultChannel>>>()
}

/// The shielded loops of Case 3 and the campaign: the file's controller (`primary`), then
/// each of `compare` with its own verified gain.
fn shielded_loops(
    spec: &SystemFile,
    shield_spec: &ShieldSpec,
    primary: &str,
    compare: &[Controller],
    setup: &AccLoop,
) -> Result<Vec<(String, AccLoop)>> {
    let shielded = |l: AccLoop| -> Result<AccLoop> {
        let shield = Shield::new(&l.model, &spec.safety, shield_spec)?;
        Ok(l.with_shield(shield))
    };
    let mut loops = vec![(primary.to_string(), shielded(setup.clone())?)];
    for c in compare {
        let model = spec.model.with_network(c.network.clone()).map_err(|e| match Error::from(e) {
            Error::Invalid { at, problem } => Error::invalid(format!("{at} ({})", c.name), problem),
            other => other,
        })?;
        let g = design(&model, &spec.design)?;
        loops.push((c.name.clone(), shielded(AccLoop::new(&model, &g, spec.options)?)?));
    }
    Ok(loops)
}

/// The true gap h = p_l − p_e of every sample of a run.
pub fn true_gap(run: &AccRun) -> Vec<f64> {
    run.truth.iter().map(|x| x[P_L] - x[P_E]).collect()
}
