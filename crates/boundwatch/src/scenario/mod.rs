//! Closed-loop simulation: the true plant driven by signals that respect the model's bounds,
//! with an observer (and the open-loop comparison) running beside it and every step checked
//! for containment.

pub mod campaign;

pub use crate::system::signal::{Rng, Signal, SimulationSpec};

use crate::config::ContinuousPlant;
use crate::design::Gain;
use crate::error::{Error, Result};
use crate::observer::{Observer, ObserverOptions};
use crate::system::Model;
use serde::Serialize;

/// When a simulation samples the plant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum SampleTimes {
    /// t_k = k·ts.
    #[default]
    Regular,
    /// t_k = k·ts + δ_k, δ_k uniform in [−jitter, jitter] (δ_0 = 0: the first sample is the
    /// grid's origin, as the monitor's grid rule takes it).
    Jitter(f64),
    /// t_{k+1} = t_k + τ_k, τ_k uniform in [shortest, longest] (t_0 = 0).
    Intervals(f64, f64),
}

impl SampleTimes {
    /// The first `steps` sampling instants, drawn with `seed` (independent of the signals).
    /// Errors: a jitter not in [0, ts/2) or an interval range not 0 < shortest ≤ longest.
    pub fn instants(&self, ts: f64, steps: usize, seed: u64) -> Result<Vec<f64>> {
        let mut rng = Rng::new(seed ^ 0x5A3D_11E7_0000_0001);
        match *self {
            SampleTimes::Regular => Ok((0..steps).map(|k| k as f64 * ts).collect()),
            SampleTimes::Jitter(j) => {
                if !(j.is_finite() && j >= 0.0 && j < 0.5 * ts) {
                    return Err(Error::invalid(
                        "jitter",
                        format!("must be ≥ 0 and below ts/2 = {}, got {j}", 0.5 * ts),
                    ));
                }
                Ok((0..steps).map(|k| if k == 0 { 0.0 } else { k as f64 * ts + rng.uniform(-j, j) }).collect())
            }
            SampleTimes::Intervals(lo, hi) => {
                if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && lo <= hi) {
                    return Err(Error::invalid(
                        "intervals",
                        format!("need finite 0 < shortest ≤ longest, got [{lo}, {hi}]"),
                    ));
                }
                let mut t = 0.0;
                Ok((0..steps)
                    .map(|k| {
                        if k > 0 {
                            t += rng.uniform(lo, hi);
                        }
                        t
                    })
                    .collect())
            }
        }
    }
}

/// Time series of one simulated run.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Trace {
    /// Time in seconds: the sampling instants (step · ts when sampled regularly).
    pub time: Vec<f64>,
    /// True state per step.
    pub truth: Vec<Vec<f64>>,
    /// Measured output per step.
    pub measured: Vec<Vec<f64>>,
    /// Observer interval per step.
    pub lower: Vec<Vec<f64>>,
    /// Upper bounds of the observer's interval, per step.
    pub upper: Vec<Vec<f64>>,
    /// Open-loop (L = 0, no measurement) interval per step.
    pub open_lower: Vec<Vec<f64>>,
    /// Upper bounds of the open-loop interval, per step.
    pub open_upper: Vec<Vec<f64>>,
}

/// Outcome of [`simulate`].
#[derive(Debug, Clone, Serialize)]
pub struct Simulation {
    /// The time series.
    pub trace: Trace,
    /// Steps × states where the truth left the observer interval (must be 0).
    pub violations: usize,
    /// Same for the open-loop comparison (must be 0).
    pub open_violations: usize,
    /// Mean over steps and states of the observer width.
    pub mean_width: f64,
    /// Mean over steps and states of the open-loop width.
    pub open_mean_width: f64,
    /// mean_width / open_mean_width.
    pub mean_width_ratio: f64,
}

/// Counts entries of `x` outside [lower, upper].
pub fn count_outside(x: &[f64], lower: &[f64], upper: &[f64]) -> usize {
    x.iter().zip(lower.iter().zip(upper)).filter(|(v, (l, u))| *v < *l || *v > *u).count()
}

/// Runs the true plant with `spec`'s signals for `steps` steps, the observer with `gain`, and
/// the open-loop propagation beside it.
pub fn simulate(
    model: &Model,
    gain: &Gain,
    options: ObserverOptions,
    spec: &SimulationSpec,
    steps: usize,
) -> Result<Simulation> {
    simulate_at(model, gain, options, spec, steps, &(0..steps).map(|k| k as f64 * model.ts).collect::<Vec<_>>(), None)
}

/// [`simulate`] at the sampling instants `times` (`steps` of them, increasing): with
/// `continuous` (the plant the model was sampled from), the truth advances by the actual
/// interval between instants, x⁺ = A(τ) x + B(τ) clip(f(z)) + E(τ) d + w, the command held
/// over it; without, by the model's matrices (a discrete plant has no state between samples,
/// so its measurements are taken at the samples whatever the times say). The observers
/// run on `model`, which must hold for every interval in `times` (the model of a system file
/// whose `[stream]` admits them).
pub fn simulate_at(
    model: &Model,
    gain: &Gain,
    options: ObserverOptions,
    spec: &SimulationSpec,
    steps: usize,
    times: &[f64],
    continuous: Option<&ContinuousPlant>,
) -> Result<Simulation> {
    if times.len() != steps || times.iter().any(|t| !t.is_finite()) || times.windows(2).any(|w| w[1] <= w[0]) {
        return Err(Error::invalid("times", format!("need {steps} finite increasing instants, got {}", times.len())));
    }
    let mut observer = Observer::new(model, gain, options)?;
    let mut open = Observer::new(model, gain, options)?;
    let mut rng = Rng::new(spec.seed);
    let (n, b) = (model.n(), &model.bounds);
    let mut x = spec.x0.clone();
    let mut trace = Trace::default();
    let (mut violations, mut open_violations) = (0, 0);
    let (mut width, mut open_width) = (0.0, 0.0);
    for t in 0..steps {
        let v = spec.v.sample(t, &b.v, &mut rng);
        let u = spec.u.sample(t, &b.u, &mut rng);
        let w = spec.w.sample(t, &b.w, &mut rng);
        let d = spec.d.sample(t, &b.d, &mut rng);
        let y = model.output(&x, &v);
        let step = observer.step(&y, &b.u.lower, &b.u.upper)?;
        let open_step = open.step_without_measurement(&b.u.lower, &b.u.upper)?;
        violations += count_outside(&x, step.x().lower(), step.x().upper());
        open_violations += count_outside(&x, open_step.x().lower(), open_step.x().upper());
        width += step.x().iter().map(|(l, u)| u - l).sum::<f64>();
        open_width += open_step.x().iter().map(|(l, u)| u - l).sum::<f64>();
        trace.time.push(times[t]);
        trace.truth.push(x.clone());
        trace.measured.push(y.clone());
        trace.lower.push(step.x().lower().to_vec());
        trace.upper.push(step.x().upper().to_vec());
        trace.open_lower.push(open_step.x().lower().to_vec());
        trace.open_upper.push(open_step.x().upper().to_vec());
        x = match (continuous, times.get(t + 1)) {
            (Some(plant), Some(next)) => {
                let (a, b, e) = plant.sampled(next - times[t])?;
                let out = model.network_output(&y, &u);
                (0..n)
                    .map(|i| {
                        let ax: f64 = (0..n).map(|j| a[(i, j)] * x[j]).sum();
                        let bf: f64 = (0..out.len()).map(|j| b[(i, j)] * out[j]).sum();
                        let ed: f64 = (0..d.len()).map(|j| e[(i, j)] * d[j]).sum();
                        ax + bf + ed + w[i]
                    })
                    .collect()
            }
            _ => next_state(model, &x, &y, &u, &d, &w),
        };
    }
    let count = (steps * n).max(1) as f64;
    let (mean_width, open_mean_width) = (width / count, open_width / count);
    Ok(Simulation {
        trace,
        violations,
        open_violations,
        mean_width,
        open_mean_width,
        mean_width_ratio: mean_width / open_mean_width,
    })
}

/// The true next state x⁺ = A x + B clip(f(z)) + E d + w, z from the measured y and u.
pub fn next_state(model: &Model, x: &[f64], y: &[f64], u: &[f64], d: &[f64], w: &[f64]) -> Vec<f64> {
    let f = model.network_effect(y, u);
    next_state_with_effect(model, x, &f, d, w)
}

/// x⁺ = A x + f + E d + w for a given network effect f (n).
pub fn next_state_with_effect(model: &Model, x: &[f64], f: &[f64], d: &[f64], w: &[f64]) -> Vec<f64> {
    let n = model.n();
    (0..n)
        .map(|i| {
            let ax: f64 = (0..n).map(|j| model.a[(i, j)] * x[j]).sum();
            let ed: f64 = (0..d.len()).map(|j| model.e[(i, j)] * d[j]).sum();
            ax + f[i] + ed + w[i]
        })
        .collect()
}
