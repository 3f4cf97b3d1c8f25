//! The checks every gain passes before it is used, and the gain's report.
//!
//! A [`Gain`] is only ever built by [`Gain::verify`]: whatever produced L (a conic or LP solver,
//! a file), the observer runs on L as stored, with Ao = A − L C recomputed with a rigorous
//! rounding-error bound, L⁺/L⁻ the exact positive and negative parts of L, Ao checked to be
//! non-negative (tiny negative round-off tolerated and handled by interval arithmetic) and
//! |Ao| + (its error bound) certified Schur stable by a rigorous upper bound on its spectral
//! radius ([`spectral_radius_bound`], which always terminates).
//!
//! A gain is bound to the model it was verified for: it records that model's
//! [`ModelFingerprint`] (A, ΔA, C and the network coupling), its fields are private, and
//! [`Gain::check_model`] — called by every observer built on it — refuses another model. A
//! serialised gain ([`GainReport`]) becomes a `Gain` again only through [`Gain::from_report`],
//! which checks the fingerprint and verifies L anew on the model.

use super::outcome::{Check, DesignError, SolveRecord};
use super::spectral::{positive_hinf_gain, spectral_radius_bound};
use super::{Failure, Result};
use crate::bounds::{BoundMethod, NetworkBounds};
#[cfg(not(feature = "std"))]
use crate::float::CoreFloat as _;
use crate::interval::product_with_error;
use crate::system::{check_matrix, row_major, Model, ModelFingerprint, NetworkInput};
use alloc::{format, vec::Vec};
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// Entries of A − L C in [−NEGATIVE_TOLERANCE · max(1, max|A|), 0) are accepted as round-off
/// (the observer's interval arithmetic carries them soundly).
pub const NEGATIVE_TOLERANCE: f64 = 1e-9;

/// A verified observer gain, bound to the model it was verified for.
///
/// Invariant: `spectral_radius < 1` is a rigorous upper bound on ρ(|Ao_exact|) for the exact
/// A − L C of the stored L (so the width dynamics (7) are stable), and `min_ao ≥ −1e-9 ·
/// max(1, max|A|)`, for the model whose fingerprint is [`Gain::model`]. The fields are
/// private: a `Gain` is built only by [`Gain::verify`] (and [`Gain::verify_nonnegative`],
/// [`Gain::from_report`], the designs), and read through its accessors.
#[derive(Debug, Clone, PartialEq)]
pub struct Gain {
    l: DMatrix<f64>,
    l_pos: DMatrix<f64>,
    l_neg: DMatrix<f64>,
    ao: DMatrix<f64>,
    ao_error: DMatrix<f64>,
    min_ao: f64,
    spectral_radius: f64,
    coupled_spectral_radius: f64,
    rho: Option<f64>,
    gamma: Option<f64>,
    hinf_gain: f64,
    repaired_entries: usize,
    solve: Option<SolveRecord>,
    model: ModelFingerprint,
}

/// Read access (the verified values cannot be changed).
impl Gain {
    /// L (n × p).
    pub fn l(&self) -> &DMatrix<f64> {
        &self.l
    }
    /// L⁺ = max(L, 0).
    pub fn l_pos(&self) -> &DMatrix<f64> {
        &self.l_pos
    }
    /// L⁻ = max(−L, 0).
    pub fn l_neg(&self) -> &DMatrix<f64> {
        &self.l_neg
    }
    /// Ao = A − L C as computed in f64.
    pub fn ao(&self) -> &DMatrix<f64> {
        &self.ao
    }
    /// Elementwise bound on |Ao − (A − L C)_exact| for every A within the model's radius
    /// `a_error` (the rounding of A − L C plus that radius).
    pub fn ao_error(&self) -> &DMatrix<f64> {
        &self.ao_error
    }
    /// Smallest entry of Ao.
    pub fn min_ao(&self) -> f64 {
        self.min_ao
    }
    /// Rigorous upper bound on the spectral radius of |Ao| (< 1: the width dynamics (7) are
    /// stable).
    pub fn spectral_radius(&self) -> f64 {
        self.spectral_radius
    }
    /// Rigorous upper bound on the spectral radius of |Ao| + Γ_x, Γ_x the network's interval
    /// gain from the state interval (docs/method.md §3 caveat); < 1 certifies bounded widths with the
    /// coupling included.
    pub fn coupled_spectral_radius(&self) -> f64 {
        self.coupled_spectral_radius
    }
    /// ρ of Theorem 4 (H∞ gain ≤ √ρ for the solver's P, G±), when the gain came from it.
    pub fn rho(&self) -> Option<f64> {
        self.rho
    }
    /// γ of the LP design (ℓ1 gain bound of the width dynamics), when the gain came from it.
    pub fn gamma(&self) -> Option<f64> {
        self.gamma
    }
    /// The H∞ gain of the width dynamics (7) with this L: δx⁺ = |Ao| δx + [I, |L|, I] ξ is a
    /// positive system, so its H∞ norm is reached at zero frequency:
    /// ‖(I − |Ao|)⁻¹ [I, |L|, I]‖₂ (the spectral norm); infinite when `spectral_radius ≥ 1`.
    pub fn hinf_gain(&self) -> f64 {
        self.hinf_gain
    }
    /// Entries of Ao in [−tolerance, 0) that were accepted as round-off.
    pub fn repaired_entries(&self) -> usize {
        self.repaired_entries
    }
    /// How the solver obtained L (status, iterations, scaling); `None` for a fixed gain.
    pub fn solve(&self) -> Option<&SolveRecord> {
        self.solve.as_ref()
    }
    /// The fingerprint of the model the gain was verified for.
    pub fn model(&self) -> ModelFingerprint {
        self.model
    }

    /// Ok when the gain was verified for `model` (the same A, ΔA, C and network coupling, bit
    /// for bit; the bounds may differ). Errors: `Failure::Input` at "gain", naming what differs.
    pub fn check_model(&self, model: &Model) -> Result<()> {
        let theirs = ModelFingerprint::of(model);
        match self.model.difference(&theirs) {
            None => Ok(()),
            Some(what) => Err(Failure::invalid(
                "gain",
                format!(
                    "was verified for another model: {what} differ (gain verified for {}, this model is {}); \
                     design or verify the gain on this model",
                    self.model, theirs
                ),
            )),
        }
    }

    /// The gain with ρ of Theorem 4 recorded (the designs).
    pub(crate) fn with_rho(mut self, rho: Option<f64>) -> Gain {
        self.rho = rho;
        self
    }
    /// The gain with γ of the LP design recorded.
    pub(crate) fn with_gamma(mut self, gamma: Option<f64>) -> Gain {
        self.gamma = gamma;
        self
    }
    /// The gain with its solver record.
    pub(crate) fn with_solve(mut self, solve: Option<SolveRecord>) -> Gain {
        self.solve = solve;
        self
    }
}

impl Gain {
    /// Verifies `l` for `model`: sizes, finiteness, Ao ≥ 0 up to round-off, ρ(|Ao|) < 1
    /// (certified by a rigorous upper bound).
    ///
    /// Errors: `Failure::Input` for a wrong size or a non-finite entry (naming the entry),
    /// `Failure::Design(DesignError::Rejected(check))` when a check fails.
    pub fn verify(model: &Model, l: DMatrix<f64>) -> Result<Gain> {
        Gain::verify_with(model, l, true)
    }

    /// [`Gain::verify`] without the stability requirement (so the invariant's
    /// `spectral_radius < 1` may fail: it is only reported, and `hinf_gain` is infinite when
    /// it is ≥ 1). The observer stays sound with such a gain (soundness needs Ao ≥ 0 at most,
    /// not stability); its widths may grow. For a pair with an undetectable mode, where no
    /// stable gain exists (the bank of observers, [`crate::observer::bank`]).
    pub fn verify_nonnegative(model: &Model, l: DMatrix<f64>) -> Result<Gain> {
        Gain::verify_with(model, l, false)
    }

    fn verify_with(model: &Model, l: DMatrix<f64>, require_stable: bool) -> Result<Gain> {
        let (n, p) = (model.n(), model.p());
        if l.nrows() != n || l.ncols() != p {
            return Err(Failure::invalid(
                "gain",
                format!("must be {n}×{p} (states × outputs), got {}×{}", l.nrows(), l.ncols()),
            ));
        }
        check_matrix("gain", &l)?;
        let (lc, lc_err) = product_with_error(&row_major(&l), &[], &row_major(&model.c), &[], n, p, n);
        let mut ao = DMatrix::zeros(n, n);
        let mut ao_error = DMatrix::zeros(n, n);
        for i in 0..n {
            for j in 0..n {
                let v = model.a[(i, j)] - lc[i * n + j];
                ao[(i, j)] = v;
                // the rounding of A − L C, plus the model's own error radius of A
                let rounding = crate::interval::widen_up(lc_err[i * n + j] + v.abs() * f64::EPSILON, 0.0);
                ao_error[(i, j)] = crate::interval::widen_up(rounding + model.a_error[(i, j)], 0.0);
            }
        }
        let tolerance = NEGATIVE_TOLERANCE * model.a.amax().max(1.0);
        let mut repaired = 0;
        for i in 0..n {
            for j in 0..n {
                let value = ao[(i, j)];
                if value < -tolerance {
                    return Err(DesignError::Rejected(Check::Negative { row: i, col: j, value }).into());
                }
                if value < 0.0 {
                    repaired += 1;
                }
            }
        }
        let abs_ao = ao.abs() + &ao_error;
        let bound = spectral_radius_bound(&abs_ao)?;
        if require_stable && (bound.upper.is_nan() || bound.upper >= 1.0) {
            return Err(DesignError::Rejected(Check::Unstable { upper: bound.upper, lower: bound.lower }).into());
        }
        let coupled_spectral_radius = match model.coupling.source {
            NetworkInput::Measurement => bound.upper,
            NetworkInput::StateInterval => {
                let chain = model.plant_network(NetworkInput::StateInterval)?;
                let gamma = NetworkBounds::new(&chain, BoundMethod::Ibp).interval_gain();
                let cols = chain.inputs();
                let gx = DMatrix::from_fn(n, n, |i, j| gamma[i * cols + j].abs());
                spectral_radius_bound(&(abs_ao.clone() + gx))?.upper
            }
        };
        let min_ao = ao.min();
        let hinf_gain = if bound.upper < 1.0 { positive_hinf_gain(&abs_ao, &l.abs()) } else { f64::INFINITY };
        Ok(Gain {
            hinf_gain,
            l_pos: l.map(|v| v.max(0.0)),
            l_neg: l.map(|v| (-v).max(0.0)),
            l,
            ao,
            ao_error,
            min_ao,
            spectral_radius: bound.upper,
            coupled_spectral_radius,
            rho: None,
            gamma: None,
            repaired_entries: repaired,
            solve: None,
            model: ModelFingerprint::of(model),
        })
    }

    /// The gain of a report (for example `design --json` read back with serde) for `model`:
    /// the report's fingerprint must be `model`'s, and its L is verified anew on `model` (with
    /// the stability requirement when the report certified ρ(|Ao|) < 1), so nothing but L and
    /// the design's record (ρ, γ, solve) is taken from the report. The report's A − L C,
    /// L⁺ and L⁻ must be the ones recomputed, bit for bit.
    ///
    /// Errors: `Failure::Input` at "gain.model" for another model (or a report without a
    /// fingerprint), at "gain.gain" for a ragged L, at "gain.ao" / "gain.gain_pos" /
    /// "gain.gain_neg" for values that do not match; those of [`Gain::verify`].
    pub fn from_report(model: &Model, report: &GainReport) -> Result<Gain> {
        let Some(fingerprint) = report.model else {
            return Err(Failure::invalid("gain.model", "is missing: the report does not say which model it is for"));
        };
        let theirs = ModelFingerprint::of(model);
        if let Some(what) = fingerprint.difference(&theirs) {
            return Err(Failure::invalid(
                "gain.model",
                format!("is {fingerprint}, this model is {theirs}: {what} differ"),
            ));
        }
        let l = crate::system::matrix_from_rows("gain.gain", &report.gain)?;
        let gain = Gain::verify_with(model, l, report.spectral_radius < 1.0)?;
        let matches = |at: &str, rows: &[Vec<f64>], m: &DMatrix<f64>| -> Result<()> {
            let same = rows.len() == m.nrows()
                && rows.iter().enumerate().all(|(r, row)| {
                    row.len() == m.ncols() && row.iter().enumerate().all(|(c, v)| v.to_bits() == m[(r, c)].to_bits())
                });
            if same {
                Ok(())
            } else {
                Err(Failure::invalid(at, "does not match the value recomputed from the gain on this model"))
            }
        };
        matches("gain.ao", &report.ao, &gain.ao)?;
        matches("gain.gain_pos", &report.gain_pos, &gain.l_pos)?;
        matches("gain.gain_neg", &report.gain_neg, &gain.l_neg)?;
        Ok(gain.with_rho(report.rho).with_gamma(report.gamma).with_solve(report.solve.clone()))
    }
}

/// The verified gain and how it was obtained, as the CLI's JSON output.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct GainReport {
    /// L (rows).
    pub gain: Vec<Vec<f64>>,
    /// L⁺ (rows).
    pub gain_pos: Vec<Vec<f64>>,
    /// L⁻ (rows).
    pub gain_neg: Vec<Vec<f64>>,
    /// A − L C (rows).
    pub ao: Vec<Vec<f64>>,
    /// ρ of Theorem 4.
    pub rho: Option<f64>,
    /// √ρ, the H∞ bound of Theorem 4.
    pub hinf_bound: Option<f64>,
    /// γ of the LP design.
    pub gamma: Option<f64>,
    /// The exact positive-system H∞ gain of the width dynamics with this L.
    pub hinf_gain: f64,
    /// Rigorous upper bound on ρ(|A − L C|).
    pub spectral_radius: f64,
    /// Rigorous upper bound on ρ(|A − L C| + Γ_x).
    pub coupled_spectral_radius: f64,
    /// Smallest entry of A − L C.
    pub min_ao: f64,
    /// Entries of A − L C accepted as round-off.
    pub repaired_entries: usize,
    /// Solver status, iterations and scaling of the design (absent for a fixed gain).
    pub solve: Option<SolveRecord>,
    /// The fingerprint of the model the gain was verified for ([`Gain::from_report`] refuses
    /// another model); absent in a report written without one.
    #[serde(default)]
    pub model: Option<ModelFingerprint>,
}

impl From<&Gain> for GainReport {
    fn from(g: &Gain) -> Self {
        let rows = |m: &DMatrix<f64>| (0..m.nrows()).map(|r| m.row(r).iter().copied().collect()).collect();
        GainReport {
            gain: rows(&g.l),
            gain_pos: rows(&g.l_pos),
            gain_neg: rows(&g.l_neg),
            ao: rows(&g.ao),
            rho: g.rho,
            hinf_bound: g.rho.map(|rho| rho.sqrt()),
            gamma: g.gamma,
            hinf_gain: g.hinf_gain,
            spectral_radius: g.spectral_radius,
            coupled_spectral_radius: g.coupled_spectral_radius,
            min_ao: g.min_ao,
            repaired_entries: g.repaired_entries,
            solve: g.solve.clone(),
            model: Some(g.model),
        }
    }
}
