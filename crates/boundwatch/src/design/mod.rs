//! Observer gain design and the checks every gain passes before it is used.
//!
//! A [`Gain`] is only ever built by [`Gain::verify`]: whatever produced L (an SDP solver,
//! a file), the observer runs on L as stored, with Ao = A − L C recomputed with a rigorous
//! rounding-error bound, L⁺/L⁻ the exact positive and negative parts of L, Ao checked to
//! be non-negative (tiny negative round-off tolerated and handled by interval arithmetic)
//! and |Ao| checked to be Schur stable.

mod hinf;

pub use hinf::{design_hinf, HinfSettings};

use crate::bounds::{BoundMethod, NetworkBounds};
use crate::error::{Error, Result};
use crate::interval::product_with_error;
use crate::system::{check_matrix, row_major, Model, NetworkInput};
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// How the gain is obtained.
#[derive(Debug, Clone, PartialEq)]
pub enum DesignMethod {
    /// Theorem 4: minimise the H∞ bound ρ over diagonal P and G± ≥ 0 (an SDP).
    Hinf(HinfSettings),
    /// A gain given by the user (n × p), verified like a designed one.
    Fixed(DMatrix<f64>),
}

impl Default for DesignMethod {
    fn default() -> Self {
        DesignMethod::Hinf(HinfSettings::default())
    }
}

/// A verified observer gain.
#[derive(Debug, Clone, PartialEq)]
pub struct Gain {
    /// L (n × p).
    pub l: DMatrix<f64>,
    /// L⁺ = max(L, 0).
    pub l_pos: DMatrix<f64>,
    /// L⁻ = max(−L, 0).
    pub l_neg: DMatrix<f64>,
    /// Ao = A − L C as computed in f64.
    pub ao: DMatrix<f64>,
    /// Elementwise bound on |Ao − (A − L C)_exact|.
    pub ao_error: DMatrix<f64>,
    /// Smallest entry of Ao.
    pub min_ao: f64,
    /// Spectral radius of |Ao| (< 1: the width dynamics (7) are stable).
    pub spectral_radius: f64,
    /// Spectral radius of |Ao| + Γ_x, Γ_x the network's interval gain from the state interval
    /// (METHOD §3 caveat); < 1 certifies bounded widths with the coupling included.
    pub coupled_spectral_radius: f64,
    /// ρ of Theorem 4 (H∞ gain ≤ √ρ for the solver's P, G±), when the gain came from it.
    pub rho: Option<f64>,
    /// The H∞ gain of the width dynamics (7) with this L: δx⁺ = |Ao| δx + [I, |L|, I] ξ is a
    /// positive system, so its H∞ norm is reached at zero frequency:
    /// ‖(I − |Ao|)⁻¹ [I, |L|, I]‖₂ (the spectral norm).
    pub hinf_gain: f64,
    /// Entries of Ao in [−tolerance, 0) that were accepted as round-off.
    pub repaired_entries: usize,
}

impl Gain {
    /// Verifies `l` for `model`: sizes, finiteness, Ao ≥ 0 up to round-off, ρ(|Ao|) < 1.
    pub fn verify(model: &Model, l: DMatrix<f64>) -> Result<Gain> {
        let gain = Gain::verify_nonnegative(model, l)?;
        let spectral_radius = gain.spectral_radius;
        if spectral_radius.is_nan() || spectral_radius >= 1.0 {
            return Err(Error::design(format!(
                "the spectral radius of A − L C is {spectral_radius:.6} ≥ 1: the interval widths would not stay bounded"
            )));
        }
        Ok(gain)
    }

    /// [`Gain::verify`] without the stability requirement: sizes, finiteness and Ao ≥ 0 up to
    /// round-off are checked, ρ(|Ao|) is only reported (`hinf_gain` is infinite when it is
    /// ≥ 1). The observer stays sound with such a gain (soundness needs no stability); its
    /// widths may grow. For a pair with an undetectable mode, where no stable gain exists.
    pub fn verify_nonnegative(model: &Model, l: DMatrix<f64>) -> Result<Gain> {
        let (n, p) = (model.n(), model.p());
        if l.nrows() != n || l.ncols() != p {
            return Err(Error::invalid(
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
                ao_error[(i, j)] = crate::interval::widen_up(lc_err[i * n + j] + v.abs() * f64::EPSILON, 0.0);
            }
        }
        let scale = model.a.amax().max(1.0);
        let tolerance = 1e-9 * scale;
        let mut repaired = 0;
        for i in 0..n {
            for j in 0..n {
                let v = ao[(i, j)];
                if v < -tolerance {
                    return Err(Error::design(format!(
                        "A − L C must be elementwise non-negative (9b), but entry ({i}, {j}) is {v:.6e}"
                    )));
                }
                if v < 0.0 {
                    repaired += 1;
                }
            }
        }
        let abs_ao = ao.map(f64::abs) + &ao_error;
        let spectral_radius = spectral_radius(&abs_ao);
        let coupled_spectral_radius = match model.coupling.source {
            NetworkInput::Measurement => spectral_radius,
            NetworkInput::StateInterval => {
                let chain = model.plant_network(NetworkInput::StateInterval)?;
                let gamma = NetworkBounds::new(&chain, BoundMethod::Ibp).interval_gain();
                let cols = chain.inputs();
                let gx = DMatrix::from_fn(n, n, |i, j| gamma[i * cols + j]);
                self::spectral_radius(&(abs_ao.clone() + gx))
            }
        };
        let min_ao = ao.min();
        let hinf_gain =
            if spectral_radius < 1.0 { positive_hinf_gain(&abs_ao, &l.map(f64::abs)) } else { f64::INFINITY };
        Ok(Gain {
            hinf_gain,
            l_pos: l.map(|v| v.max(0.0)),
            l_neg: l.map(|v| (-v).max(0.0)),
            l,
            ao,
            ao_error,
            min_ao,
            spectral_radius,
            coupled_spectral_radius,
            rho: None,
            repaired_entries: repaired,
        })
    }

    /// The zero gain (open-loop interval propagation), verified.
    pub fn zero(model: &Model) -> Result<Gain> {
        Gain::verify(model, DMatrix::zeros(model.n(), model.p()))
    }
}

/// Designs and verifies a gain with `method`.
pub fn design(model: &Model, method: &DesignMethod) -> Result<Gain> {
    match method {
        DesignMethod::Hinf(settings) => design_hinf(model, settings),
        DesignMethod::Fixed(l) => Gain::verify(model, l.clone()),
    }
}

/// ‖(I − M)⁻¹ [I, K, I]‖₂ for M ≥ 0 with ρ(M) < 1 (the zero-frequency gain of a positive
/// system, which is its H∞ norm); infinity if I − M is singular.
pub fn positive_hinf_gain(m: &DMatrix<f64>, k: &DMatrix<f64>) -> f64 {
    let n = m.nrows();
    let Some(inv) = (DMatrix::identity(n, n) - m).try_inverse() else {
        return f64::INFINITY;
    };
    let p = k.ncols();
    let mut d = DMatrix::zeros(n, 2 * n + p);
    d.view_mut((0, 0), (n, n)).copy_from(&DMatrix::identity(n, n));
    d.view_mut((0, n), (n, p)).copy_from(k);
    d.view_mut((0, n + p), (n, n)).copy_from(&DMatrix::identity(n, n));
    (inv * d).singular_values().iter().cloned().fold(0.0, f64::max)
}

/// Largest modulus of the eigenvalues of a square matrix.
pub fn spectral_radius(m: &DMatrix<f64>) -> f64 {
    if m.iter().any(|v| !v.is_finite()) {
        return f64::INFINITY;
    }
    m.complex_eigenvalues().iter().map(|z| z.norm()).fold(0.0, f64::max)
}

/// Settings and outcome summary shared by the CLI's JSON output.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct GainReport {
    pub gain: Vec<Vec<f64>>,
    pub gain_pos: Vec<Vec<f64>>,
    pub gain_neg: Vec<Vec<f64>>,
    pub ao: Vec<Vec<f64>>,
    pub rho: Option<f64>,
    pub hinf_bound: Option<f64>,
    pub hinf_gain: f64,
    pub spectral_radius: f64,
    pub coupled_spectral_radius: f64,
    pub min_ao: f64,
    pub repaired_entries: usize,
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
            hinf_bound: g.rho.map(f64::sqrt),
            hinf_gain: g.hinf_gain,
            spectral_radius: g.spectral_radius,
            coupled_spectral_radius: g.coupled_spectral_radius,
            min_ao: g.min_ao,
            repaired_entries: g.repaired_entries,
        }
    }
}
