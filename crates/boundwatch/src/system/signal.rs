//! Exogenous signals for simulations, each kept inside its bound box, and the `[simulation]`
//! section of a system file that chooses them.

use crate::check::{check_finite, InputError, Result};
use crate::system::{BoxBounds, Model};
use serde::{Deserialize, Serialize};

/// A small deterministic generator (SplitMix64): the same seed gives the same run everywhere.
#[derive(Debug, Clone)]
pub struct Rng(u64);

impl Rng {
    /// The generator for `seed`.
    pub fn new(seed: u64) -> Self {
        Rng(seed ^ 0x9E37_79B9_7F4A_7C15)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1].
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / ((1u64 << 53) - 1) as f64
    }

    /// Uniform in [lo, hi], never outside.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        (lo + (hi - lo) * self.unit()).clamp(lo, hi)
    }
}

/// A signal kept inside its box.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind", deny_unknown_fields)]
pub enum Signal {
    /// Independent uniform samples in the box each step.
    #[default]
    Uniform,
    /// A random vertex of the box each step (the extreme case).
    Vertices,
    /// A constant value.
    Constant {
        /// The value (one entry per component).
        value: Vec<f64>,
    },
    /// offset + amplitude · sin(omega · t + phase), t the step index.
    Sine {
        /// Amplitude per component.
        amplitude: Vec<f64>,
        /// Angular frequency per step.
        omega: f64,
        /// Phase (rad).
        #[serde(default)]
        phase: f64,
        /// Offset per component (0 when absent).
        #[serde(default)]
        offset: Vec<f64>,
    },
}

impl Signal {
    /// Checks the signal never leaves `bounds`.
    pub fn validate(&self, bounds: &BoxBounds, at: &str) -> Result<()> {
        let len = bounds.len();
        let check_len = |key: &str, v: &[f64]| {
            if v.len() != len {
                Err(InputError::invalid(format!("{at}.{key}"), format!("has {} entries, expected {len}", v.len())))
            } else {
                check_finite(&format!("{at}.{key}"), v)
            }
        };
        match self {
            Signal::Uniform | Signal::Vertices => Ok(()),
            Signal::Constant { value } => {
                check_len("value", value)?;
                if !bounds.contains(value) {
                    return Err(InputError::invalid(format!("{at}.value"), "lies outside the bounds"));
                }
                Ok(())
            }
            Signal::Sine { amplitude, omega, phase, offset } => {
                check_len("amplitude", amplitude)?;
                if !offset.is_empty() {
                    check_len("offset", offset)?;
                }
                check_finite(&format!("{at}.omega"), &[*omega, *phase])?;
                for i in 0..len {
                    let o = offset.get(i).copied().unwrap_or(0.0);
                    let a = amplitude[i].abs();
                    if o - a < bounds.lower[i] || o + a > bounds.upper[i] {
                        return Err(InputError::invalid(
                            format!("{at}.amplitude[{i}]"),
                            format!(
                                "the sine reaches [{}, {}], outside the bounds [{}, {}]",
                                o - a,
                                o + a,
                                bounds.lower[i],
                                bounds.upper[i]
                            ),
                        ));
                    }
                }
                Ok(())
            }
        }
    }

    /// The value at step t (inside `bounds` once validated).
    pub fn sample(&self, t: usize, bounds: &BoxBounds, rng: &mut Rng) -> Vec<f64> {
        let len = bounds.len();
        match self {
            Signal::Uniform => (0..len).map(|i| rng.uniform(bounds.lower[i], bounds.upper[i])).collect(),
            Signal::Vertices => {
                (0..len).map(|i| if rng.next_u64() & 1 == 0 { bounds.lower[i] } else { bounds.upper[i] }).collect()
            }
            Signal::Constant { value } => value.clone(),
            Signal::Sine { amplitude, omega, phase, offset } => (0..len)
                .map(|i| {
                    let o = offset.get(i).copied().unwrap_or(0.0);
                    (o + amplitude[i] * (omega * t as f64 + phase).sin()).clamp(bounds.lower[i], bounds.upper[i])
                })
                .collect(),
        }
    }
}

/// The `[simulation]` section of a system file: the true initial state and the signals.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulationSpec {
    /// Steps to simulate (default 2000).
    #[serde(default = "default_steps")]
    pub steps: usize,
    /// The true x\[0\]; must lie in bounds.x0.
    pub x0: Vec<f64>,
    /// Seed of the random signals.
    #[serde(default)]
    pub seed: u64,
    /// The known input u.
    #[serde(default)]
    pub u: Signal,
    /// The process disturbance w.
    #[serde(default)]
    pub w: Signal,
    /// The measurement noise v.
    #[serde(default)]
    pub v: Signal,
    /// The exogenous input d.
    #[serde(default)]
    pub d: Signal,
    /// Steps of a multi-step alert in closed-loop studies (docs/method.md §7): the ACC study's
    /// Case 3 also alerts when the gap may fall below h_safe within this many steps. 1 (the
    /// default) is the paper's one-step rule.
    #[serde(default = "default_horizon")]
    pub alert_horizon_steps: usize,
}

fn default_steps() -> usize {
    2000
}

fn default_horizon() -> usize {
    1
}

impl SimulationSpec {
    /// Checks that the true initial state and every signal respect the model's bounds.
    pub fn validate(&self, model: &Model, at: &str) -> Result<()> {
        let b = &model.bounds;
        if self.x0.len() != model.n() {
            return Err(InputError::invalid(
                format!("{at}.x0"),
                format!("has {} entries, expected {}", self.x0.len(), model.n()),
            ));
        }
        check_finite(&format!("{at}.x0"), &self.x0)?;
        if self.alert_horizon_steps == 0 {
            return Err(InputError::invalid(format!("{at}.alert_horizon_steps"), "must be at least 1"));
        }
        if !b.x0.contains(&self.x0) {
            return Err(InputError::invalid(
                format!("{at}.x0"),
                "lies outside bounds.x0: the observer's assumption would not hold",
            ));
        }
        self.u.validate(&b.u, &format!("{at}.u"))?;
        self.w.validate(&b.w, &format!("{at}.w"))?;
        self.v.validate(&b.v, &format!("{at}.v"))?;
        self.d.validate(&b.d, &format!("{at}.d"))
    }
}
