//! Gains chosen for width (docs/method.md §9.3): L without the sign condition A − L C ≥ 0, for an
//! estimator with a Luenberger centre x̂⁺ = A x̂ + B u + L (y − C x̂) and a zonotopic error.
//!
//! The error obeys e⁺ = M e + w + E d − L v with M = A − L C (any sign), so with the centred
//! boxes w ∈ w_c ⊕ R_w, d ∈ d_c ⊕ R_d, v ∈ v_c ⊕ R_v (R: diagonal radii) its steady set is
//! the zonotope ⊕_{i ≥ 0} M^i N [−1, 1], N = [R_w, E R_d, L R_v], whose interval hull has the
//! radius S = Σ_{i ≥ 0} |M^i N| 1 and the width 2 S: the steady width of that estimator.
//!
//! **Design.** [`design_width`] minimises Σ_j ln S_j (the log-volume of the steady box: every
//! state's relative width counts alike, whatever its units) over L, the sum truncated where
//! ‖M^i‖₁ < 10⁻¹², by a compass search (each entry of L moved by its own growing or shrinking
//! step; the objective is not smooth where an entry of M^i N vanishes, as at a deadbeat gain,
//! so no gradient is used), from the least-squares deadbeat gain A C⁺ and from a given start
//! gain. The objective is not convex; the result is a local optimum, and only its certificate
//! matters.
//!
//! **Certificate.** [`steady_width`] bounds S rigorously for a given L: M is enclosed with the
//! rounding of A − L C and the model's radius ΔA; the powers Ĝ_i = fl(M̂ Ĝ_{i−1}) (Ĝ_0 = N)
//! and P̂_i = fl(M̂ P̂_{i−1}) (P̂_0 = I) are computed in plain floating point with a bound
//! δ_i on each product's error (its rounding and the enclosure radius of M), and the exact
//! powers are bounded through the errors' propagation (a discrete Gronwall inequality,
//! a_k = ‖P̂_k‖∞ + Σ_j a_{k−j} δ_j ≥ ‖M^k‖∞), which stays tight where an elementwise interval
//! product would blow up (|M| may have a spectral radius above 1 while M's is below). Once
//! q = a_T < 1 (which proves ρ(M) ≤ q^{1/T} < 1) the tail is bounded through
//! Σ_{i ≥ T} |M^i N| 1 ≤ |M^T| S, S ≤ S_T + |M^T| S, started from ‖S‖∞ ≤ ‖S_T‖∞ / (1 − q);
//! every sum of non-negative terms is rounded upward. The noise boxes include the
//! model's ΔB·|f| and ΔE·|d| (as for the interval observer); the term (A − Â) x̂ of a plant
//! known only to within ΔA depends on the trajectory and is the estimator's to carry.

use super::outcome::{Check, DesignError};
use super::spectral::spectral_radius;
use super::{Failure, Result};
use crate::interval::{dot_allowance, product_with_error, widen_up};
use crate::system::{check_matrix, row_major, Model};
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// Settings of [`design_width`], with documented defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct WidthSettings {
    /// Sweeps of the compass search over the entries of L. Default 400.
    pub max_iter: usize,
    /// Powers of M summed at most (design and certificate). Default 20 000.
    pub max_terms: usize,
    /// A start gain besides A C⁺ (for example the interval observer's). Default none.
    pub start: Option<DMatrix<f64>>,
}

impl Default for WidthSettings {
    fn default() -> Self {
        WidthSettings { max_iter: 400, max_terms: 20_000, start: None }
    }
}

/// A rigorous upper bound on the steady-state interval width of the Luenberger/zonotope
/// error with gain L.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SteadyWidth {
    /// 2 S, per state: no steady error hull is wider (rounded upward, the tail included).
    pub width: Vec<f64>,
    /// Powers of M summed before the tail bound.
    pub terms: usize,
    /// q: an upper bound on ‖|M^terms|‖∞ (< 1).
    pub tail_norm: f64,
    /// q^{1/terms} rounded upward: an upper bound on the spectral radius of M (at most 1;
    /// ρ(M) < 1 is proven by `tail_norm` < 1).
    pub spectral_radius: f64,
}

/// A gain designed for width, with its certificate.
#[derive(Debug, Clone, PartialEq)]
pub struct WidthGain {
    /// L (n × p).
    pub l: DMatrix<f64>,
    /// M = A − L C as computed in f64.
    pub m: DMatrix<f64>,
    /// The certified steady width.
    pub steady: SteadyWidth,
    /// Sweeps of the compass search taken.
    pub iterations: usize,
}

/// The radii N = [R_w, E R_d, L R_v] of the error's drive, column blocks of an n × (n + q + p)
/// matrix; R_w includes ΔB·|f| + ΔE·|d| (rounded upward).
fn drive(model: &Model, l: &DMatrix<f64>) -> DMatrix<f64> {
    let (n, p, q) = (model.n(), model.p(), model.e.ncols());
    let b = &model.bounds;
    let radius = |lo: f64, hi: f64| widen_up(0.5 * (hi - lo), 0.0);
    let d_size: Vec<f64> = b.d.lower.iter().zip(&b.d.upper).map(|(l, u)| l.abs().max(u.abs())).collect();
    let f_size = model.network_output_bound();
    let mut nmat = DMatrix::zeros(n, n + q + p);
    for i in 0..n {
        let mut r = radius(b.w.lower[i], b.w.upper[i]);
        for (j, size) in d_size.iter().enumerate() {
            r = widen_up(r + model.e_error[(i, j)] * size, 0.0);
        }
        if let Some(g) = &f_size {
            for (j, size) in g.iter().enumerate() {
                r = widen_up(r + model.b_error[(i, j)] * size, 0.0);
            }
        }
        nmat[(i, i)] = r;
        for j in 0..q {
            nmat[(i, n + j)] = model.e[(i, j)] * radius(b.d.lower[j], b.d.upper[j]);
        }
        for k in 0..p {
            nmat[(i, n + q + k)] = l[(i, k)] * radius(b.v.lower[k], b.v.upper[k]);
        }
    }
    nmat
}

/// Certifies the steady width of gain `l` for `model` (see the module documentation).
///
/// Errors: `Failure::Input` for a wrong size or a non-finite entry; `DesignError::Rejected`
/// (`Check::Unstable`) when ‖|M^T|‖∞ < 1 is not reached within `max_terms` powers (M is then
/// not proven Schur stable; `lower` is an estimate of ρ(M)).
pub fn steady_width(model: &Model, l: &DMatrix<f64>, max_terms: usize) -> Result<SteadyWidth> {
    let (n, p) = (model.n(), model.p());
    if l.nrows() != n || l.ncols() != p {
        return Err(Failure::invalid(
            "gain",
            format!("must be {n}×{p} (states × outputs), got {}×{}", l.nrows(), l.ncols()),
        ));
    }
    check_matrix("gain", l)?;
    // M = A − L C with its error bound (rounding and ΔA)
    let (lc, lc_err) = product_with_error(&row_major(l), &[], &row_major(&model.c), &[], n, p, n);
    let mut m = vec![0.0; n * n];
    let mut m_err = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..n {
            let v = model.a[(i, j)] - lc[i * n + j];
            m[i * n + j] = v;
            m_err[i * n + j] = widen_up(lc_err[i * n + j] + v.abs() * f64::EPSILON + model.a_error[(i, j)], 0.0);
        }
    }
    let nmat = drive(model, l);
    let cols = nmat.ncols();
    let allow = dot_allowance(n);
    let up = |v: f64| widen_up(v, 0.0);
    // |Δ| ≤ (γ|M̂| + ΔM(1 + γ)) |X̂| for X̂⁺ = fl(M̂ X̂): the error of one product, including
    // the enclosure radius of M itself; the bound as a row-major matrix
    let step_err: Vec<f64> = (0..n * n).map(|k| up(up(allow * m[k].abs()) + up(m_err[k] * (1.0 + allow)))).collect();
    // ‖|Δ| 1‖∞ for the product M̂ X̂ (X̂ row-major, `width` columns), rounded upward
    let product_error = |x: &[f64], width: usize| -> f64 {
        let row_abs: Vec<f64> =
            (0..n).map(|j| (0..width).fold(0.0, |acc, c| up(acc + x[j * width + c].abs()))).collect();
        (0..n).map(|i| (0..n).fold(0.0, |acc, j| up(acc + up(step_err[i * n + j] * row_abs[j])))).fold(0.0, f64::max)
    };
    let norm_inf = |x: &[f64], width: usize| -> f64 {
        (0..n).map(|i| (0..width).fold(0.0, |acc, c| up(acc + x[i * width + c].abs()))).fold(0.0, f64::max)
    };
    let multiply = |x: &[f64], width: usize| -> Vec<f64> {
        let mut out = vec![0.0; n * width];
        for i in 0..n {
            for j in 0..n {
                let mij = m[i * n + j];
                if mij != 0.0 {
                    for c in 0..width {
                        out[i * width + c] += mij * x[j * width + c];
                    }
                }
            }
        }
        out
    };
    // Ĝ_i = fl(M̂ Ĝ_{i−1}) from Ĝ_0 = N̂ (its own rounding: ε|N̂|), P̂_i = fl(M̂ P̂_{i−1}) from I
    let mut g: Vec<f64> = (0..n * cols).map(|k| nmat[(k / cols, k % cols)]).collect();
    let mut pw: Vec<f64> = (0..n * n).map(|k| if k / n == k % n { 1.0 } else { 0.0 }).collect();
    let mut sum = vec![0.0; n];
    let mut g_errors = up(norm_inf(&g, cols) * f64::EPSILON);
    // a_k ≥ ‖M^k‖∞ for the exact M (discrete Gronwall: M^k = P̂_k − Σ_j M^{k−j} Δ'_j),
    // δ_j ≥ ‖Δ'_j‖∞
    let mut a = vec![1.0];
    let mut delta = vec![0.0];
    let terms_cap = max_terms.max(1);
    for terms in 1..=terms_cap {
        for i in 0..n {
            sum[i] = (0..cols).fold(sum[i], |acc, c| up(acc + g[i * cols + c].abs()));
        }
        g_errors = up(g_errors + product_error(&g, cols));
        delta.push(product_error(&pw, n));
        g = multiply(&g, cols);
        pw = multiply(&pw, n);
        if g.iter().chain(&pw).any(|v| !v.is_finite()) {
            break;
        }
        let mut bound = norm_inf(&pw, n);
        for j in 1..=terms {
            bound = up(bound + up(a[terms - j] * delta[j]));
        }
        a.push(bound);
        let q = bound;
        // stop once the tail is at most 10⁻⁶ of the sum (or at the last power)
        if q < 1.0 && (q / (1.0 - q) <= 1e-6 || terms == terms_cap) {
            // Σ_{i<T} |G_i| 1 ≤ Σ |Ĝ_i| 1 + (Σ_j ‖|Δ_j| 1‖∞) Σ_{k<T} ‖M^k‖∞
            let norms: f64 = a[..terms].iter().fold(0.0, |acc, v| up(acc + v));
            let spread = up(g_errors * norms);
            let partial: Vec<f64> = sum.iter().map(|s| up(s + spread)).collect();
            // |M^T| ≤ |P̂_T| + e_T (every entry), e_T = Σ_j a_{T−j} δ_j
            let e_t = (1..=terms).fold(0.0, |acc, j| up(acc + up(a[terms - j] * delta[j])));
            // S ≤ U for U = S_T + |M^T| U's solution: from ‖S‖∞ ≤ ‖S_T‖∞ / (1 − q), refined by
            // U ← S_T + |M^T| U (each step keeps S ≤ U)
            let total = partial.iter().copied().fold(0.0, f64::max);
            let scale = up(total / (1.0 - q).next_down());
            let mut upper: Vec<f64> = partial.iter().map(|s| up(s + up(q * scale))).collect();
            for _ in 0..20 {
                let next: Vec<f64> = (0..n)
                    .map(|i| (0..n).fold(partial[i], |acc, j| up(acc + up(up(pw[i * n + j].abs() + e_t) * upper[j]))))
                    .collect();
                upper = next.iter().zip(&upper).map(|(x, y)| x.min(*y)).collect();
            }
            let width = upper.iter().map(|u| up(2.0 * u)).collect();
            // ρ(M)^T ≤ ‖M^T‖∞ ≤ q; powf is within a few ulps
            let radius = up(q.powf(1.0 / terms as f64) * (1.0 + 8.0 * f64::EPSILON)).min(1.0);
            return Ok(SteadyWidth { width, terms, tail_norm: q, spectral_radius: radius });
        }
    }
    let estimate = spectral_radius(&DMatrix::from_row_slice(n, n, &m));
    Err(DesignError::Rejected(Check::Unstable { upper: f64::INFINITY, lower: estimate }).into())
}

/// Σ_j ln S_j of the steady radius S truncated where ‖M^i‖₁ < 10⁻¹² (plain floating point);
/// `None` when M's powers do not decay that far within `max_terms` (not a usable gain).
fn objective(model: &Model, l: &DMatrix<f64>, max_terms: usize) -> Option<f64> {
    let n = model.n();
    let m = &model.a - l * &model.c;
    let mut g = drive(model, l);
    let mut s = g.abs().column_sum();
    let mut mi = DMatrix::<f64>::identity(n, n);
    for _ in 1..max_terms {
        mi = &m * &mi;
        let norm = mi.abs().column_sum().max();
        if !norm.is_finite() {
            return None;
        }
        if norm < 1e-12 {
            return Some(s.iter().map(|v| v.max(1e-300).ln()).sum());
        }
        g = &m * &g;
        s += g.abs().column_sum();
    }
    None
}

/// Compass search on the exact objective: each entry of L in turn moves by ± its own step;
/// a step that improves grows, one that does not shrinks, until every step is below 10⁻⁹
/// relative or `max_iter` sweeps are done. Returns the gain, its objective and the sweeps.
fn compass(model: &Model, mut l: DMatrix<f64>, mut value: f64, settings: &WidthSettings) -> (DMatrix<f64>, f64, usize) {
    let scale = l.amax().max(1e-3);
    let mut steps = DMatrix::from_element(l.nrows(), l.ncols(), 0.1 * scale);
    let mut sweeps = 0;
    while sweeps < settings.max_iter {
        sweeps += 1;
        for k in 0..l.len() {
            let mut improved = false;
            for sign in [-1.0, 1.0] {
                let mut trial = l.clone();
                trial[k] += sign * steps[k];
                if let Some(v) = objective(model, &trial, settings.max_terms) {
                    if v < value {
                        l = trial;
                        value = v;
                        improved = true;
                        break;
                    }
                }
            }
            steps[k] *= if improved { 2.0 } else { 0.5 };
        }
        if steps.iter().zip(l.iter()).all(|(s, v)| *s <= 1e-9 * (scale + v.abs())) {
            break;
        }
    }
    (l, value, sweeps)
}

/// Designs L for the smallest steady width of the Luenberger/zonotope error (see the module
/// documentation) and certifies it.
///
/// Errors: `Failure::Input` for a start gain of the wrong size; `DesignError::Rejected` when no
/// start gives a Schur-stable M (for example an undetectable pair: an unmeasured integrator).
pub fn design_width(model: &Model, settings: &WidthSettings) -> Result<WidthGain> {
    let (n, p) = (model.n(), model.p());
    let mut starts = Vec::new();
    if let Some(l) = &settings.start {
        if l.nrows() != n || l.ncols() != p {
            return Err(Failure::invalid("start gain", format!("must be {n}×{p}, got {}×{}", l.nrows(), l.ncols())));
        }
        check_matrix("start gain", l)?;
        starts.push(l.clone());
    }
    if let Ok(c_pinv) = model.c.clone().pseudo_inverse(1e-12) {
        starts.push(&model.a * c_pinv);
    }
    let mut best: Option<(f64, DMatrix<f64>, usize)> = None;
    for start in starts {
        let Some(value) = objective(model, &start, settings.max_terms) else { continue };
        let (l, value, sweeps) = compass(model, start, value, settings);
        if best.as_ref().is_none_or(|(v, _, _)| value < *v) {
            best = Some((value, l, sweeps));
        }
    }
    let Some((_, l, iterations)) = best else {
        let estimate = spectral_radius(&model.a);
        return Err(DesignError::Rejected(Check::Unstable { upper: f64::INFINITY, lower: estimate }).into());
    };
    let steady = steady_width(model, &l, settings.max_terms)?;
    let m = &model.a - &l * &model.c;
    Ok(WidthGain { l, m, steady, iterations })
}
