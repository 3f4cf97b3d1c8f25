//! The ACC assurance campaign: the ACC with randomised lead profiles (stop-and-go, hard
//! braking to a stop at random times, small recoverable initial gaps, noise at its bounds),
//! the ego driven by the controller without assurance, with the paper's rule, or with the
//! [`Shield`]; counts steps where the true state leaves an enforced constraint. Each run is a
//! pure function of (settings, run index), like the core library's campaigns
//! ([`boundwatch::scenario::campaign`]), so it shards the same way.

use super::{check_model, measured_state_box, Assurance, LeadGuard, A_MAX, A_MIN, GAP_ROW, H_SAFE, P_E, P_L, V_L};
use boundwatch::design::Gain;
use boundwatch::error::Result;
use boundwatch::interval::Intervals;
use boundwatch::monitor::{linear_range, Constraint, Verdict};
use boundwatch::observer::{Observer, ObserverOptions};
use boundwatch::scenario::campaign::{constraint_margin, run_seed, Plant, Sampling};
use boundwatch::scenario::{count_outside, Rng};
use boundwatch::shield::{Shield, ShieldSpec};
use boundwatch::system::{BoxBounds, Model};
use serde::Serialize;

/// The outcome of one or many ACC assurance runs (JSON keys of `boundwatch campaign --shield`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ShieldSummary {
    /// Runs summed.
    pub runs: u64,
    /// Steps summed.
    pub steps: u64,
    /// Steps where the true state violates an enforced constraint (the gap ≥ h_safe).
    pub safety_violations: u64,
    /// Runs that ended in a collision (gap ≤ 0).
    pub collisions: u64,
    /// Intervention episodes (the backup's, or the rule's braking, taking over).
    pub interventions: u64,
    /// Steps with an intervention.
    pub intervention_steps: u64,
    /// The smallest margin of the true state to an enforced constraint (gap − h_safe).
    pub min_margin: f64,
    /// Steps where the simulated lead broke a declared invariant (must be 0).
    pub invariant_violations: u64,
    /// Steps the shield could not certify (an unrecoverable start; 0 expected).
    pub uncertified_steps: u64,
    /// Steps × states where the truth left the observer's interval (must be 0).
    pub containment_violations: u64,
}

impl Default for ShieldSummary {
    fn default() -> Self {
        ShieldSummary {
            runs: 0,
            steps: 0,
            safety_violations: 0,
            collisions: 0,
            interventions: 0,
            intervention_steps: 0,
            min_margin: f64::INFINITY,
            invariant_violations: 0,
            uncertified_steps: 0,
            containment_violations: 0,
        }
    }
}

impl ShieldSummary {
    /// The share of the steps with an intervention, in percent (0 without steps).
    pub fn intervention_percent(&self) -> f64 {
        100.0 * self.intervention_steps as f64 / self.steps.max(1) as f64
    }

    /// The runs kept safe: no step below an enforced constraint, no collision, and no lead
    /// breaking its declared invariant (which the guarantee assumes).
    pub fn kept_safe(&self) -> bool {
        self.safety_violations == 0 && self.collisions == 0 && self.invariant_violations == 0
    }

    /// The summary of two disjoint sets of runs.
    pub fn merge(mut self, other: &ShieldSummary) -> Self {
        self.runs += other.runs;
        self.steps += other.steps;
        self.safety_violations += other.safety_violations;
        self.collisions += other.collisions;
        self.interventions += other.interventions;
        self.intervention_steps += other.intervention_steps;
        self.min_margin = self.min_margin.min(other.min_margin);
        self.invariant_violations += other.invariant_violations;
        self.uncertified_steps += other.uncertified_steps;
        self.containment_violations += other.containment_violations;
        self
    }
}

/// The phases of a randomised lead: what the lead wants to do for how long.
#[derive(Debug, Clone, Copy, PartialEq)]
enum LeadPhase {
    /// A constant command (cruise, speed up, brake).
    Command(f64),
    /// Brake at `command` to a standstill and stay stopped.
    Stop(f64),
}

/// A randomised lead vehicle of the ACC model whose speed never becomes negative (the
/// declared invariant v_l ≥ 0): random phases of what the lead wants, turned into commands by
/// a [`LeadGuard`].
#[derive(Debug, Clone)]
pub struct LeadDriver {
    phase: LeadPhase,
    phase_end: usize,
    guard: LeadGuard,
    ts: f64,
}

impl LeadDriver {
    /// The driver for the ACC `model` (6 states, the lead's command through E).
    pub fn new(model: &Model) -> Self {
        LeadDriver { phase: LeadPhase::Command(0.0), phase_end: 0, guard: LeadGuard::new(model), ts: model.ts }
    }

    /// The lead's command at step k given its speed v and acceleration a.
    pub fn command(&mut self, rng: &mut Rng, k: usize, v: f64, a: f64) -> f64 {
        if k >= self.phase_end {
            let seconds = rng.uniform(1.0, 12.0);
            self.phase_end = k + (seconds / self.ts) as usize + 1;
            self.phase = match rng.next_u64() % 6 {
                0 => LeadPhase::Command(rng.uniform(-0.3, 0.3)),
                1 => LeadPhase::Command(rng.uniform(0.3, A_MAX)),
                2 => LeadPhase::Command(rng.uniform(-2.0, -0.3)),
                3 => LeadPhase::Stop(A_MIN),
                4 => LeadPhase::Stop(rng.uniform(A_MIN, -1.0)),
                _ => LeadPhase::Command(if v < 5.0 { rng.uniform(0.5, A_MAX) } else { 0.0 }),
            };
        }
        let wish = match self.phase {
            LeadPhase::Command(d) => d,
            LeadPhase::Stop(d) => d,
        };
        self.guard.command(wish, v, a)
    }
}

/// ACC runs with randomised leads, with or without assurance (one runner per thread).
#[derive(Debug, Clone)]
pub struct AccShieldRunner {
    model: Model,
    gain: Gain,
    options: ObserverOptions,
    observer: Observer,
    shield: Shield,
    plant: Plant,
    lead: LeadDriver,
    invariants: Vec<Constraint>,
    x: Vec<f64>,
    y: Vec<f64>,
    vk: Vec<f64>,
    wk: Vec<f64>,
    x_lo: Vec<f64>,
    x_hi: Vec<f64>,
    command: Vec<f64>,
}

impl AccShieldRunner {
    /// A runner for the ACC `model` (6 states, C = I, one lead input, one command) with the
    /// shield of `spec` over `safety`.
    pub fn new(
        model: &Model,
        gain: &Gain,
        options: ObserverOptions,
        safety: &[Constraint],
        spec: &ShieldSpec,
    ) -> Result<Self> {
        check_model(model)?;
        Ok(AccShieldRunner {
            observer: Observer::new(model, gain, options)?,
            shield: Shield::new(model, safety, spec)?,
            plant: Plant::new(model),
            lead: LeadDriver::new(model),
            invariants: spec.invariants.clone(),
            model: model.clone(),
            gain: gain.clone(),
            options,
            x: vec![0.0; 6],
            y: vec![0.0; 6],
            vk: vec![0.0; 6],
            wk: vec![0.0; 6],
            x_lo: vec![0.0; 6],
            x_hi: vec![0.0; 6],
            command: vec![0.0; 1],
        })
    }

    /// The shield (for its enforced constraints).
    pub fn shield(&self) -> &Shield {
        &self.shield
    }

    /// The sound box of x[t] ([`measured_state_box`]) into x_lo/x_hi.
    fn state_box(&mut self) {
        measured_state_box(self.observer.state(), &self.y, &self.model.bounds.v, &mut self.x_lo, &mut self.x_hi);
    }

    /// A random initial state with a small gap that the backup can recover from: speeds in
    /// [5, 30] m/s, accelerations near 0, the gap grown from h_safe until recoverable.
    fn initial_state(&mut self, rng: &mut Rng, sampling: Sampling) -> Result<()> {
        let (v_l, v_e) = (rng.uniform(5.0, 30.0), rng.uniform(5.0, 30.0));
        let mut gap = H_SAFE + rng.uniform(0.5, 15.0);
        let (a_l, a_e) = (rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5));
        let r = 0.01;
        loop {
            self.x.copy_from_slice(&[gap, v_l, a_l, 0.0, v_e, a_e]);
            let lower: Vec<f64> = self.x.iter().map(|v| v - r).collect();
            let upper: Vec<f64> = self.x.iter().map(|v| v + r).collect();
            if self.shield.recoverable(&lower, &upper)? || gap > 500.0 {
                // the observer starts from this box (a model whose x0 bound it is)
                let mut model = self.model.clone();
                model.bounds.x0 = BoxBounds { lower, upper };
                self.observer = Observer::new(&model, &self.gain, self.options)?;
                // the truth anywhere in the initial box, by the run's sampling
                let mut offset = [0.0; 6];
                sampling.sample(rng, &[-r; 6], &[r; 6], &mut offset);
                self.x.iter_mut().zip(offset).for_each(|(x, o)| *x += o);
                return Ok(());
            }
            gap += 1.0;
        }
    }

    /// Run `index` of a campaign seeded `seed`: `steps` steps of the closed loop.
    pub fn run(&mut self, seed: u64, index: u64, steps: u64, assurance: Assurance) -> Result<ShieldSummary> {
        let sampling = Sampling::of_run(index);
        let mut rng = Rng::new(run_seed(seed, index));
        self.shield.reset();
        self.lead = LeadDriver::new(&self.model);
        self.initial_state(&mut rng, sampling)?;
        let u = self.model.bounds.u.lower.clone();
        let (v_box, w_box) = (self.model.bounds.v.clone(), self.model.bounds.w.clone());
        let mut out = ShieldSummary { runs: 1, ..Default::default() };
        let (mut intervening, mut alert) = (false, false);
        for k in 0..steps {
            out.steps += 1;
            sampling.sample(&mut rng, &v_box.lower, &v_box.upper, &mut self.vk);
            self.plant.output(&self.x, &self.vk, &mut self.y);
            self.plant.command(&self.y, &u, &mut self.command);
            let mut intervene = false;
            match assurance {
                Assurance::None => {}
                Assurance::PaperRule => {
                    if alert {
                        self.command[0] = A_MIN;
                        intervene = true;
                    }
                }
                Assurance::Shield => {
                    self.state_box();
                    let decision = self.shield.decide(&self.x_lo, &self.x_hi, &self.command)?;
                    intervene = !decision.accept;
                    out.uncertified_steps += u64::from(!decision.certified);
                    self.command[0] = decision.command[0];
                }
            }
            out.interventions += u64::from(intervene && !intervening);
            out.intervention_steps += u64::from(intervene);
            intervening = intervene;
            let step = self.observer.step_with_applied_output(&self.y, &u, &u, &self.command)?;
            out.containment_violations += count_outside(&self.x, step.x().lower(), step.x().upper()) as u64;
            let (h_pred, _) = linear_range(&GAP_ROW, step.x_pred());
            alert = h_pred <= H_SAFE;
            // the truth against the enforced constraints and the declared invariants
            let margin = self
                .shield
                .enforced()
                .iter()
                .map(|c| constraint_margin(c, &self.x, &self.y))
                .fold(f64::INFINITY, f64::min);
            out.min_margin = out.min_margin.min(margin);
            out.safety_violations += u64::from(margin < 0.0);
            let (truth, measured) =
                (Intervals::new("true state", &self.x, &self.x)?, Intervals::new("output", &self.y, &self.y)?);
            out.invariant_violations +=
                u64::from(self.invariants.iter().any(|c| c.verdict(truth, measured) != Verdict::Safe));
            if self.x[P_L] - self.x[P_E] <= 0.0 {
                out.collisions += 1;
                break;
            }
            let lead = self.lead.command(&mut rng, k as usize, self.x[V_L], self.x[V_L + 1]);
            sampling.sample(&mut rng, &w_box.lower, &w_box.upper, &mut self.wk);
            let applied = [self.command[0]];
            self.plant.advance(&mut self.x, &applied, &[lead], &self.wk);
        }
        Ok(out)
    }
}
