//! The adaptive-cruise-control case study (docs/method.md §6.2): the reference ACC law the shipped
//! controller imitates, the lead's command profiles, and the closed loop with the
//! observer, the monitor, sensor faults and emergency braking.
//!
//! State x = [p_l, v_l, a_l, p_e, v_e, a_e]; y = x + v (+ a sensor fault on one channel).
//! The lead's command d ∈ [−3, 2] m/s² is exogenous; the ego's command is the controller's
//! output clipped to [−3, 2], unless an assurance overrides it: −3 (emergency braking) after
//! an alert, or the [`Shield`]'s backup. Case 2 runs a fault [`Bank`] beside the paper's
//! observer.

pub mod campaign;
pub mod inputs;
pub mod study;

pub use campaign::{AccShieldRunner, LeadDriver, ShieldSummary};
pub use study::{study, AccStudy, Controller};

use boundwatch::design::Gain;
use boundwatch::interval::Intervals;
use boundwatch::monitor::{linear_range, Constraint, ConstraintKind, Verdict};
use boundwatch::observer::bank::Bank;
use boundwatch::observer::{Ahead, Observer, ObserverOptions};
use boundwatch::scenario::{count_outside, next_state_with_effect, Rng};
use boundwatch::shield::Shield;
use boundwatch::system::{BoxBounds, Model};
use boundwatch::{Error, Result};
use serde::Serialize;

/// Indices of the state.
pub const P_L: usize = 0;
/// Lead speed v_l (m/s).
pub const V_L: usize = 1;
/// Lead acceleration a_l (m/s²).
pub const A_L: usize = 2;
/// Ego position p_e (m).
pub const P_E: usize = 3;
/// Ego speed v_e (m/s).
pub const V_E: usize = 4;
/// Ego acceleration a_e (m/s²).
pub const A_E: usize = 5;
/// Channel names, in state order.
pub const CHANNELS: [&str; 6] = ["p_l", "v_l", "a_l", "p_e", "v_e", "a_e"];
/// The unit of each channel's values, in state order.
pub const UNITS: [&str; 6] = ["m", "m/s", "m/s²", "m", "m/s", "m/s²"];

/// Parameters of the paper (§5.2).
pub const T_GAP: f64 = 1.4;
/// Standstill distance of the ACC law (m).
pub const D_STILL: f64 = 10.0;
/// Set speed of the ACC law (m/s).
pub const V_SET: f64 = 30.0;
/// Lowest command of either vehicle (m/s²): full braking.
pub const A_MIN: f64 = -3.0;
/// Highest command of either vehicle (m/s²).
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

/// The lead vehicle's command profile: what the lead wants (m/s², within [−3, 2]); a
/// [`LeadGuard`] turns the wish into a command under which the lead never reverses.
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
    /// to a standstill, waits, speeds up to 15.75 m/s, cruises and brakes to a standstill once
    /// more. −3 m/s² is harder than the comfort-limited ACC law brakes (−2 m/s²).
    pub fn stop_and_go() -> Self {
        LeadProfile::Phases(vec![
            (15.0, -0.5),
            (40.0, 0.0),
            (45.5, -3.0),
            (55.0, 0.0),
            (65.5, 1.5),
            (90.0, 0.0),
            (100.0, -3.0),
        ])
    }

    /// The lead's wish at time t (s), clamped to [a_min, a_max].
    pub fn wish(&self, t: f64) -> f64 {
        let a = match self {
            LeadProfile::Cruise => {
                0.6 * (2.0 * std::f64::consts::PI * t / 40.0).sin()
                    + 0.3 * (2.0 * std::f64::consts::PI * t / 13.0).sin()
            }
            LeadProfile::Phases(phases) => phases.iter().find(|(end, _)| t < *end).map(|(_, a)| *a).unwrap_or(0.0),
        };
        a.clamp(A_MIN, A_MAX)
    }
}

/// The speed a [`LeadGuard`] keeps in reserve (m/s) against the measurement-free
/// continuous-time approximation of its reserve formula.
const RESERVE: f64 = 0.02;

/// Keeps the simulated lead from reversing (the declared invariant v_l ≥ 0 of the
/// `[shield]` section): the lead takes the hardest command towards its wish for which full
/// acceleration (d = a_max) afterwards could still keep v_l ≥ 0.02 m/s. A real lead stops
/// and stays stopped; the linear model alone would let it drive backwards under d < 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LeadGuard {
    /// v⁺ = av·v + aa·a + bd·d and a⁺ = ea·a + ed·d: the model's lead rows.
    av: f64,
    aa: f64,
    bd: f64,
    ea: f64,
    ed: f64,
}

impl LeadGuard {
    /// The guard for the ACC `model` (state order of [`CHANNELS`], the lead's command through E).
    pub fn new(model: &Model) -> Self {
        LeadGuard {
            av: model.a[(V_L, V_L)],
            aa: model.a[(V_L, A_L)],
            bd: model.e[(V_L, 0)],
            ea: model.a[(A_L, A_L)],
            ed: model.e[(A_L, 0)],
        }
    }

    /// Lowest speed reachable from (v, a) with full acceleration d = 2 (continuous time,
    /// ȧ = −2a + 2d): v + a/2 + ln(1 − a/2) for a < 0.
    fn reserve(v: f64, a: f64) -> f64 {
        if a >= 0.0 {
            v
        } else {
            v + 0.5 * a + (1.0 - 0.5 * a).ln()
        }
    }

    fn admissible(&self, v: f64, a: f64, d: f64) -> bool {
        let (v1, a1) = (self.av * v + self.aa * a + self.bd * d, self.ea * a + self.ed * d);
        v1 >= RESERVE && Self::reserve(v1, a1) >= RESERVE
    }

    /// The command closest to `wish` (from above) that keeps the lead's speed v (acceleration
    /// a) from falling below the reserve; a_max when none does.
    pub fn command(&self, wish: f64, v: f64, a: f64) -> f64 {
        if self.admissible(v, a, wish) {
            return wish;
        }
        // the smallest admissible command above the wish (admissibility grows with d)
        let (mut lo, mut hi) = (wish, A_MAX);
        if !self.admissible(v, a, hi) {
            return A_MAX;
        }
        for _ in 0..30 {
            let mid = 0.5 * (lo + hi);
            if self.admissible(v, a, mid) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        hi
    }
}

/// A constant sensor offset on one channel for a time window.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Fault {
    /// The faulty output channel.
    pub channel: usize,
    /// The offset added to its measurement.
    pub magnitude: f64,
    /// When it starts (s).
    pub onset_s: f64,
    /// How long it lasts (s).
    pub duration_s: f64,
}

/// How the ego's command is protected in a closed-loop run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Assurance {
    /// The controller's command, always.
    None,
    /// The paper's rule: brake at −3 m/s² for the step after an alert (the predicted lower
    /// bound of the gap ≤ h_safe within the run's alert horizon).
    PaperRule,
    /// The [`Shield`] of the loop.
    Shield,
}

/// One closed-loop configuration.
#[derive(Debug, Clone)]
pub struct AccConfig {
    /// Length of the run (s).
    pub duration_s: f64,
    /// What the lead wants to do.
    pub lead: LeadProfile,
    /// Sensor faults injected into the measurements.
    pub faults: Vec<Fault>,
    /// What protects the ego's command.
    pub assurance: Assurance,
    /// Prediction horizon of the alert in steps: 1 is the paper's rule (h[t+1]); k > 1 also
    /// checks h[t+2..=t+k] (docs/method.md §7), with the command bounded as `horizon_input` says.
    /// Only without assurance or with the paper's rule (the commands the prediction assumes:
    /// the clipped controller output, or braking at a_min); ignored under the shield.
    pub horizon_steps: usize,
    /// How the multi-step alert bounds the ego's command beyond the next step.
    pub horizon_input: HorizonInput,
    /// Seed of the noise and disturbance draws.
    pub seed: u64,
}

/// How the multi-step alert bounds the ego's command at t+2, t+3, …
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum HorizonInput {
    /// The controller bounded over the predicted states, hulled with braking at a_min (the
    /// rule's override): sound for the closed loop as it runs.
    Controller,
    /// Any command the plant can receive, whatever the controller does: the network's output
    /// clip hulled with a_min (unbounded without a clip). Sound for every controller, and wider.
    ActuatorRange,
}

/// Checks that `model` is the ACC's: 6 states, C = I, one lead input, a one-output controller.
pub fn check_model(model: &Model) -> Result<()> {
    let identity = (0..6).all(|i| (0..6).all(|j| model.c.get((i, j)) == Some(&if i == j { 1.0 } else { 0.0 })));
    if model.n() != 6 || model.p() != 6 || !identity || model.e.ncols() != 1 || model.coupling.network.outputs() != 1 {
        return Err(Error::invalid("acc", "needs 6 states, C = I, one lead input and a one-output controller"));
    }
    Ok(())
}

/// The sound box of x\[t\] for C = I: the observer's prediction `prior` ∋ x\[t\] intersected
/// with the measurement box [y − v̄, y − v̲] (rounded outward). Sound when the measurement is
/// healthy (|v| within its bounds); an empty intersection (a fault) keeps `prior`.
pub fn measured_state_box(prior: Intervals<'_>, y: &[f64], v: &BoxBounds, lower: &mut [f64], upper: &mut [f64]) {
    let (lo, hi) = (prior.lower(), prior.upper());
    for i in 0..lower.len() {
        let (ml, mh) = ((y[i] - v.upper[i]).next_down(), (y[i] - v.lower[i]).next_up());
        let (l, h) = (lo[i].max(ml), hi[i].min(mh));
        (lower[i], upper[i]) = if l <= h { (l, h) } else { (lo[i], hi[i]) };
    }
}

/// One controller's closed loop, designed once: the ACC model with that controller, its
/// verified gain, the observer options, and optionally the fault bank ([`Bank`], Case 2) and
/// the [`Shield`] (Case 3). Runs clone the stateful parts, so one loop serves many runs.
#[derive(Debug, Clone)]
pub struct AccLoop {
    /// The ACC model with this loop's controller.
    pub model: Model,
    /// Its verified gain.
    pub gain: Gain,
    /// The observer options.
    pub options: ObserverOptions,
    bank: Option<Bank>,
    shield: Option<Shield>,
}

impl AccLoop {
    /// The loop without bank and shield; errors when `model` is not the ACC's ([`check_model`]).
    pub fn new(model: &Model, gain: &Gain, options: ObserverOptions) -> Result<Self> {
        check_model(model)?;
        Ok(AccLoop { model: model.clone(), gain: gain.clone(), options, bank: None, shield: None })
    }

    /// Runs also record the fault bank's estimates (a bank for this loop's model).
    pub fn with_bank(mut self, bank: Bank) -> Self {
        self.bank = Some(bank);
        self
    }

    /// [`Assurance::Shield`] runs use this shield (one for this loop's model).
    pub fn with_shield(mut self, shield: Shield) -> Self {
        self.shield = Some(shield);
        self
    }
}

/// What a closed-loop run recorded, one entry per sample.
#[derive(Debug, Clone, Default, Serialize)]
pub struct AccRun {
    /// Sample times (s).
    pub time: Vec<f64>,
    /// The true state.
    pub truth: Vec<[f64; 6]>,
    /// The measurement y (faults included).
    pub measured: Vec<[f64; 6]>,
    /// The observer's interval of x\[t\] (the paper's observer: every channel, always).
    pub lower: Vec<[f64; 6]>,
    /// Upper bounds of the paper's observer's interval of x\[t\].
    pub upper: Vec<[f64; 6]>,
    /// The interval each measurement y\[t\] was predicted to lie in (the fault test).
    pub y_lower: Vec<[f64; 6]>,
    /// Upper bounds of that interval.
    pub y_upper: Vec<[f64; 6]>,
    /// Predicted lower bound of h[t+1].
    pub gap_pred_lower: Vec<f64>,
    /// The controller's command (before any assurance).
    pub candidate_command: Vec<f64>,
    /// The command applied.
    pub ego_command: Vec<f64>,
    /// The applied command is not the controller's (the rule's braking or the shield's backup).
    pub interventions: Vec<bool>,
    /// The alert (the predicted gap may fall below h_safe) after each sample.
    pub alerts: Vec<bool>,
    /// Eq. 19 of the paper's observer, per channel.
    pub faults: Vec<[bool; 6]>,
    /// Times where an alert starts (rising edges).
    pub alert_times: Vec<f64>,
    /// Containment violations (sample × state) of the paper's observer over the run.
    pub violations: usize,
    /// Smallest true gap (m).
    pub min_gap: f64,
    /// The true gap reached 0 (the run ends there).
    pub collided: bool,
    /// When it did (s).
    pub collision_time: Option<f64>,
    /// Steps the shield could not certify (0 from a recoverable start).
    pub uncertified_steps: usize,
    /// Steps where the simulated lead drove backwards (v_l < 0; 0 with the lead's guard).
    pub invariant_violations: usize,
    /// With the fault bank: its fault-tolerant estimate of x\[t\] (sound under the fault
    /// assumption), its nominal estimate (the member using every channel not excluded), and
    /// per channel whether the channel's unit is proven faulty, excluded, or a suspect.
    pub tolerant_lower: Vec<[f64; 6]>,
    /// Upper bounds of the fault-tolerant estimate.
    pub tolerant_upper: Vec<[f64; 6]>,
    /// Lower bounds of the bank's nominal estimate.
    pub bank_lower: Vec<[f64; 6]>,
    /// Upper bounds of the bank's nominal estimate.
    pub bank_upper: Vec<[f64; 6]>,
    /// Per channel: its unit is proven faulty at this sample.
    pub proven: Vec<[bool; 6]>,
    /// Per channel: its unit is excluded (proven, not yet re-admitted).
    pub excluded: Vec<[bool; 6]>,
    /// Per channel: its unit is a suspect.
    pub suspects: Vec<[bool; 6]>,
    /// The hypothesis "every sensor is healthy" stood refuted at this sample.
    pub nominal_refuted: Vec<bool>,
    /// The fault assumption was refuted (more faulty units than it allows).
    pub assumption_refuted: Vec<bool>,
}

impl AccRun {
    /// Containment violations (sample × state) of the paper's observer before time `t` (s).
    pub fn violations_before(&self, t: f64) -> usize {
        self.violations_between(&self.lower, &self.upper, f64::NEG_INFINITY, t)
    }

    /// Containment violations (sample × state) of the interval series `lower`/`upper` over
    /// the samples with from ≤ t < until.
    pub fn violations_between(&self, lower: &[[f64; 6]], upper: &[[f64; 6]], from: f64, until: f64) -> usize {
        self.time
            .iter()
            .zip(self.truth.iter().zip(lower.iter().zip(upper)))
            .filter(|(time, _)| **time >= from && **time < until)
            .map(|(_, (x, (l, u)))| count_outside(x, l, u))
            .sum()
    }
}

/// The gap h = p_l − p_e as a row of the state.
pub const GAP_ROW: [f64; 6] = [1.0, 0.0, 0.0, -1.0, 0.0, 0.0];

/// The gap constraint h = p_l − p_e ≥ h_safe.
pub fn gap_constraint(h_safe: f64) -> Constraint {
    Constraint { name: "gap".into(), kind: ConstraintKind::Linear { c: GAP_ROW.to_vec(), d: h_safe } }
}

fn arr6<T: Copy + Default>(s: &[T]) -> [T; 6] {
    let mut out = [T::default(); 6];
    out.copy_from_slice(&s[..6]);
    out
}

/// Per channel, the flag of the channel's unit.
fn per_channel(flags: &[bool], unit_of: &[usize]) -> [bool; 6] {
    let mut out = [false; 6];
    for (c, u) in unit_of.iter().enumerate() {
        out[c] = flags[*u];
    }
    out
}

/// Runs the closed loop of `setup` from the true state `x0`: per sample, the measurement y
/// (with the configured sensor faults), the controller's candidate on it, the assurance's
/// decision, the paper's observer (and the bank, if the loop has one) stepping with the applied
/// command, the alert, the true gap, and the plant's update. The run ends early at a collision.
pub fn run(setup: &AccLoop, x0: &[f64], config: &AccConfig) -> Result<AccRun> {
    let mut closed = ClosedLoop::new(setup, x0, config)?;
    let ts = setup.model.ts;
    let steps = (config.duration_s / ts).round() as usize;
    for k in 0..steps {
        // k·ts to the nearest nanosecond: 98.05, not 98.05000000000001, in the records
        let t = (k as f64 * ts * 1e9).round() / 1e9;
        let y = closed.measure(t);
        let candidate = setup.model.network_output(&y, &closed.u)[0];
        let (command, intervened) = closed.assure(&y, candidate)?;
        let mut alert = closed.observe(&y, command)?;
        if let Some(bank_alert) = closed.observe_bank(&y, command)? {
            alert = bank_alert;
        }
        closed.run.candidate_command.push(candidate);
        closed.run.ego_command.push(command);
        closed.run.interventions.push(intervened);
        if !alert && closed.looks_ahead() {
            alert = closed.alert_ahead()?;
        }
        closed.record_alert(t, alert);
        if closed.record_gap(t) {
            break;
        }
        closed.advance(t, command);
    }
    Ok(closed.run)
}

/// One closed-loop run between samples: the true state, the estimators and the assurance
/// with their state, the noise stream, and the record so far.
struct ClosedLoop<'a> {
    model: &'a Model,
    config: &'a AccConfig,
    observer: Observer,
    bank: Option<Bank>,
    /// Per channel, the bank's unit that holds it.
    unit_of: Vec<usize>,
    /// The shield, under [`Assurance::Shield`] only.
    shield: Option<Shield>,
    gap: Constraint,
    guard: LeadGuard,
    rng: Rng,
    /// The known input u the controller reads (the lower end of its box).
    u: Vec<f64>,
    /// The true state x\[t\].
    x: Vec<f64>,
    /// The alert raised at the previous sample.
    alert: bool,
    box_lower: [f64; 6],
    box_upper: [f64; 6],
    run: AccRun,
}

impl<'a> ClosedLoop<'a> {
    /// The loop at t = 0: fresh estimators (the bank and the shield reset), the noise stream
    /// of the configuration's seed. Errors: the shield is asked for but `setup` has none.
    fn new(setup: &'a AccLoop, x0: &[f64], config: &'a AccConfig) -> Result<Self> {
        let model = &setup.model;
        let mut bank = setup.bank.clone();
        let mut unit_of = vec![0; 6];
        if let Some(b) = bank.as_mut() {
            b.reset();
            for (u, channels) in b.units().iter().enumerate() {
                channels.iter().for_each(|&c| unit_of[c] = u);
            }
        }
        let shield = match config.assurance {
            Assurance::Shield => {
                let mut s = setup.shield.clone().ok_or_else(|| {
                    Error::invalid("shield", "the run asks for the shield, but the system file has no [shield] section")
                })?;
                s.reset();
                Some(s)
            }
            _ => None,
        };
        Ok(ClosedLoop {
            model,
            config,
            observer: Observer::new(model, &setup.gain, setup.options)?,
            bank,
            unit_of,
            shield,
            gap: gap_constraint(H_SAFE),
            guard: LeadGuard::new(model),
            rng: Rng::new(config.seed),
            u: model.bounds.u.lower.clone(),
            x: x0.to_vec(),
            alert: false,
            box_lower: [0.0; 6],
            box_upper: [0.0; 6],
            run: AccRun { min_gap: f64::INFINITY, ..Default::default() },
        })
    }

    /// The measurement y = C x + v at time t, v drawn within its bounds, plus every
    /// configured fault active at t.
    fn measure(&mut self, t: f64) -> Vec<f64> {
        let v_box = &self.model.bounds.v;
        let v: Vec<f64> = (0..6).map(|i| self.rng.uniform(v_box.lower[i], v_box.upper[i])).collect();
        let mut y = self.model.output(&self.x, &v);
        for f in &self.config.faults {
            if t >= f.onset_s - 1e-9 && t < f.onset_s + f.duration_s - 1e-9 {
                y[f.channel] += f.magnitude;
            }
        }
        y
    }

    /// The assurance's decision on the controller's `candidate`: the command applied and
    /// whether it overrides the candidate (the rule's braking after an alert, or the shield's
    /// backup). Counts the steps the shield cannot certify.
    fn assure(&mut self, y: &[f64], candidate: f64) -> Result<(f64, bool)> {
        Ok(match (self.config.assurance, self.shield.as_mut()) {
            (Assurance::PaperRule, _) if self.alert => (A_MIN, true),
            (Assurance::Shield, Some(s)) => {
                let v_box = &self.model.bounds.v;
                measured_state_box(self.observer.state(), y, v_box, &mut self.box_lower, &mut self.box_upper);
                let decision = s.decide(&self.box_lower, &self.box_upper, &[candidate])?;
                self.run.uncertified_steps += usize::from(!decision.certified);
                (decision.command[0], !decision.accept)
            }
            _ => (candidate, false),
        })
    }

    /// Steps the paper's observer with the applied `command` and records the sample (truth,
    /// measurement, intervals, fault flags, the predicted gap); returns its alert (the gap
    /// constraint not proven at t+1).
    fn observe(&mut self, y: &[f64], command: f64) -> Result<bool> {
        let b = &self.model.bounds;
        let step = self.observer.step_with_applied_output(y, &b.u.lower, &b.u.upper, &[command])?;
        let run = &mut self.run;
        run.violations += count_outside(&self.x, step.x().lower(), step.x().upper());
        run.truth.push(arr6(&self.x));
        run.measured.push(arr6(y));
        run.lower.push(arr6(step.x().lower()));
        run.upper.push(arr6(step.x().upper()));
        run.y_lower.push(arr6(step.y().lower()));
        run.y_upper.push(arr6(step.y().upper()));
        run.faults.push(arr6(step.faults()));
        run.gap_pred_lower.push(linear_range(&GAP_ROW, step.x_pred()).0);
        Ok(self.gap.verdict(step.x_pred(), step.y_pred()) != Verdict::Safe)
    }

    /// With a bank: steps it with the applied `command`, records its estimates and flags, and
    /// returns the alert on the estimate it says to trust (which replaces the observer's).
    fn observe_bank(&mut self, y: &[f64], command: f64) -> Result<Option<bool>> {
        let Some(bank) = self.bank.as_mut() else {
            return Ok(None);
        };
        let b = &self.model.bounds;
        let s = bank.step_with_applied_output(y, &b.u.lower, &b.u.upper, &[command])?;
        let (run, unit_of) = (&mut self.run, &self.unit_of);
        run.tolerant_lower.push(arr6(s.tolerant.x().lower()));
        run.tolerant_upper.push(arr6(s.tolerant.x().upper()));
        run.bank_lower.push(arr6(s.nominal.x().lower()));
        run.bank_upper.push(arr6(s.nominal.x().upper()));
        run.proven.push(per_channel(s.faults, unit_of));
        run.excluded.push(per_channel(s.excluded, unit_of));
        run.suspects.push(per_channel(s.suspects, unit_of));
        run.nominal_refuted.push(s.nominal_refuted);
        run.assumption_refuted.push(s.assumption_refuted);
        let e = s.for_verdicts();
        Ok(Some(self.gap.verdict(e.x_pred(), e.y_pred()) != Verdict::Safe))
    }

    /// The alert looks beyond t+1: a horizon above one step, and an assurance whose commands
    /// the prediction can bound (not the shield's).
    fn looks_ahead(&self) -> bool {
        self.config.horizon_steps > 1 && self.config.assurance != Assurance::Shield
    }

    /// The multi-step alert: the gap constraint not proven at some t+2..=t+k of the
    /// observer's prediction without measurements, the ego's command bounded as the
    /// configuration's [`HorizonInput`] says.
    fn alert_ahead(&mut self) -> Result<bool> {
        let u = &self.model.bounds.u;
        // the commands the plant can receive: the clipped controller output, or braking at a_min
        let (clip_lo, clip_hi) = self.model.coupling.output_clip.unwrap_or((f64::NEG_INFINITY, f64::INFINITY));
        let (command_lo, command_hi) = ([clip_lo.min(A_MIN)], [clip_hi.max(A_MIN)]);
        let ahead = match self.config.horizon_input {
            // the controller over the predicted states, or the rule's braking
            HorizonInput::Controller => {
                Ahead::Network { u_lower: &u.lower, u_upper: &u.upper, also: Some((&[A_MIN], &[A_MIN])) }
            }
            HorizonInput::ActuatorRange => Ahead::Outputs { lower: &command_lo, upper: &command_hi },
        };
        let (gap, mut alert) = (&self.gap, false);
        self.observer.predict_ahead(self.config.horizon_steps, ahead, |_, x| {
            // a linear constraint reads only the state interval
            alert |= gap.verdict(x, Default::default()) != Verdict::Safe;
        })?;
        Ok(alert)
    }

    /// Records the sample's time and alert, and the alert's rising edge.
    fn record_alert(&mut self, t: f64, alert: bool) {
        if alert && !self.alert {
            self.run.alert_times.push(t);
        }
        self.alert = alert;
        self.run.time.push(t);
        self.run.alerts.push(alert);
    }

    /// Records the true gap and the lead's invariant at t; true at a collision (gap ≤ 0).
    fn record_gap(&mut self, t: f64) -> bool {
        let h = self.x[P_L] - self.x[P_E];
        self.run.min_gap = self.run.min_gap.min(h);
        self.run.invariant_violations += usize::from(self.x[V_L] < 0.0);
        if h <= 0.0 {
            self.run.collided = true;
            self.run.collision_time = Some(t);
        }
        self.run.collided
    }

    /// The plant's update from t: the lead's guarded wish, the applied ego `command`, and a
    /// disturbance w drawn within its bounds.
    fn advance(&mut self, t: f64, command: f64) {
        let model = self.model;
        let lead = self.guard.command(self.config.lead.wish(t), self.x[V_L], self.x[A_L]);
        let effect: Vec<f64> = (0..6).map(|i| model.coupling.b[(i, 0)] * command).collect();
        let w_box = &model.bounds.w;
        let w: Vec<f64> = (0..6).map(|i| self.rng.uniform(w_box.lower[i], w_box.upper[i])).collect();
        self.x = next_state_with_effect(model, &self.x, &effect, &[lead], &w);
    }
}

/// Case 1: the fault-free closed loop over [`CASE_DURATION_S`] with the cruising lead.
pub fn case1(setup: &AccLoop, x0: &[f64]) -> Result<AccRun> {
    let config = AccConfig {
        duration_s: CASE_DURATION_S,
        lead: LeadProfile::Cruise,
        faults: vec![],
        assurance: Assurance::None,
        horizon_steps: 1,
        horizon_input: HorizonInput::Controller,
        seed: 3,
    };
    run(setup, x0, &config)
}

/// Length of the Case 3 runs.
pub const CASE3_DURATION_S: f64 = 120.0;

/// Case 3: the stop-and-go lead for [`CASE3_DURATION_S`] with the given assurance, the alert
/// looking `horizon_steps` ahead (1: the paper's rule).
pub fn case3(
    setup: &AccLoop,
    x0: &[f64],
    assurance: Assurance,
    horizon_steps: usize,
    horizon_input: HorizonInput,
) -> Result<AccRun> {
    let config = AccConfig {
        duration_s: CASE3_DURATION_S,
        lead: LeadProfile::stop_and_go(),
        faults: vec![],
        assurance,
        horizon_steps,
        horizon_input,
        seed: 5,
    };
    run(setup, x0, &config)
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

/// One row of the fault table: one injected offset, and what the paper's observer and the
/// fault bank made of it over its window (from its onset to the next fault's, or the end).
#[derive(Debug, Clone, Serialize)]
pub struct FaultOutcome {
    /// The faulty channel's name.
    pub channel: String,
    /// The offset.
    pub magnitude: f64,
    /// When it starts (s).
    pub onset_s: f64,
    /// Eq. 19 of the paper's observer flagged the channel while the offset was on.
    pub detected: bool,
    /// When eq. 19 first flagged it.
    pub detected_at_s: Option<f64>,
    /// Whether the source paper reports it detected.
    pub paper_detected: bool,
    /// First sample at which the bank refuted "every sensor is healthy".
    pub bank_detected_at_s: Option<f64>,
    /// First sample at which the bank proved the channel faulty (every hypothesis leaving it
    /// healthy refuted).
    pub isolated_at_s: Option<f64>,
    /// Every channel the bank proved faulty in the window (under the fault assumption only
    /// the faulty one can be).
    pub channels_named: Vec<String>,
    /// Every channel the bank named as a possible culprit in the window (the hypotheses still
    /// standing once "every sensor is healthy" is refuted).
    pub channels_suspected: Vec<String>,
    /// The last sample in the window at which the channel's exclusion ended.
    pub readmitted_at_s: Option<f64>,
}

/// First time in [onset, onset + duration) where `channel` is flagged.
pub fn detection_time(run: &AccRun, channel: usize, onset_s: f64, duration_s: f64) -> Option<f64> {
    first_time(run, &run.faults, channel, onset_s, onset_s + duration_s)
}

/// First time t ∈ [from, until) where `flags[k][channel]`.
fn first_time(run: &AccRun, flags: &[[bool; 6]], channel: usize, from: f64, until: f64) -> Option<f64> {
    run.time.iter().zip(flags).find(|(t, f)| **t >= from - 1e-9 && **t < until - 1e-9 && f[channel]).map(|(t, _)| *t)
}

/// The offsets of Case 2 on `channel`: one per magnitude, at [`FAULT_ONSETS_S`].
fn offsets(channel: usize, magnitudes: &[f64; 3]) -> Vec<Fault> {
    magnitudes
        .iter()
        .zip(FAULT_ONSETS_S)
        .map(|(m, onset)| Fault { channel, magnitude: *m, onset_s: onset, duration_s: FAULT_DURATION_S })
        .collect()
}

/// Case 2 on one channel: the three offsets, the run, and the table rows. With a bank in
/// `setup` the rows carry its detection, isolation and re-admission.
pub fn fault_case(
    setup: &AccLoop,
    x0: &[f64],
    channel: usize,
    magnitudes: &[f64; 3],
    paper: &[bool; 3],
) -> Result<(AccRun, Vec<FaultOutcome>)> {
    let faults = offsets(channel, magnitudes);
    let config = AccConfig {
        duration_s: CASE_DURATION_S,
        lead: LeadProfile::Cruise,
        faults: faults.clone(),
        assurance: Assurance::None,
        horizon_steps: 1,
        horizon_input: HorizonInput::Controller,
        seed: 11 + channel as u64,
    };
    let run = run(setup, x0, &config)?;
    let refuted: Vec<[bool; 6]> = run.nominal_refuted.iter().map(|r| [*r; 6]).collect();
    let rows = faults
        .iter()
        .zip(paper)
        .enumerate()
        .map(|(j, (f, p))| {
            let at = detection_time(&run, channel, f.onset_s, f.duration_s);
            let window_end = FAULT_ONSETS_S.get(j + 1).copied().unwrap_or(f64::INFINITY);
            let in_window = |flags: &[[bool; 6]]| -> Vec<String> {
                (0..6)
                    .filter(|&c| first_time(&run, flags, c, f.onset_s, window_end).is_some())
                    .map(|c| CHANNELS[c].to_string())
                    .collect()
            };
            // the last end of an exclusion of the channel in the window
            let readmitted = (1..run.time.len())
                .filter(|&k| run.time[k] > f.onset_s && run.time[k] < window_end - 1e-9)
                .rfind(|&k| run.excluded[k - 1][channel] && !run.excluded[k][channel])
                .map(|k| run.time[k]);
            FaultOutcome {
                channel: CHANNELS[channel].to_string(),
                magnitude: f.magnitude,
                onset_s: f.onset_s,
                detected: at.is_some(),
                detected_at_s: at,
                paper_detected: *p,
                bank_detected_at_s: first_time(&run, &refuted, channel, f.onset_s, window_end),
                isolated_at_s: first_time(&run, &run.proven, channel, f.onset_s, window_end),
                channels_named: in_window(&run.proven),
                channels_suspected: in_window(&run.suspects),
                readmitted_at_s: readmitted,
            }
        })
        .collect();
    Ok((run, rows))
}

/// The smallest positive offset on `channel` that the paper's observer detects at onset
/// (200 s), by bisection to 0.1 % (the bank, if any, is not run).
pub fn smallest_detectable(setup: &AccLoop, x0: &[f64], channel: usize) -> Result<f64> {
    let plain = AccLoop { bank: None, shield: None, ..setup.clone() };
    let detected = |m: f64| -> Result<bool> {
        let config = AccConfig {
            duration_s: FAULT_ONSETS_S[0] + 1.0,
            lead: LeadProfile::Cruise,
            faults: vec![Fault { channel, magnitude: m, onset_s: FAULT_ONSETS_S[0], duration_s: 1.0 }],
            assurance: Assurance::None,
            horizon_steps: 1,
            horizon_input: HorizonInput::Controller,
            seed: 11 + channel as u64,
        };
        let r = run(&plain, x0, &config)?;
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
