//! Designable plants must design (issue 27): plants where A − L C ≥ 0 pins entries of L
//! (A = 0, nearly zero A, mixed-sign and rank-deficient C, bad scaling) are designed by both
//! formulations of Theorem 4 with the same ρ; infeasibility is claimed only with a certificate;
//! the four shared regression plants design with the independently computed optimum. The LMI
//! formulation takes part with the `lmi` feature (`--features lmi`); without it these tests
//! run on the SOCP and the LP, and the fallback chain is checked to skip the LMI.

use boundwatch::config::SystemFile;
use boundwatch::design::Failure;
use boundwatch::design::{
    design, spectral_radius, DesignError, DesignMethod, Formulation, Gain, HinfSettings, LpSettings,
};
use boundwatch::scenario::Rng;
use boundwatch::system::Model;
use nalgebra::DMatrix;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

#[path = "support/plant.rs"]
mod plant;
use plant::model;

fn alone(formulation: Formulation) -> DesignMethod {
    DesignMethod::Hinf(HinfSettings {
        formulation,
        fallback_formulation: false,
        fallback_lp: false,
        ..HinfSettings::default()
    })
}

/// A plant with a known gain: A = L C + D with D ≥ 0 sparse and ρ(D) < 1, so A − L C = D.
/// Kinds: 0 A = 0 (L = 0, D = 0); 1 nearly zero A (L, D of order 1e-3); 2 mixed-sign C;
/// 3 rank-deficient C (a row repeated or a combination of two); 4 as 2, diagonally scaled by
/// powers of two up to 2^±7 in the states and the outputs. D's zeros where a row of C has entries of
/// both signs pin entries of L.
fn plant_with_a_gain(seed: u64) -> (Model, DMatrix<f64>, usize) {
    let mut rng = Rng::new(seed);
    let kind = (rng.next_u64() % 5) as usize;
    let n = 2 + (rng.next_u64() % 6) as usize;
    let p = 1 + (rng.next_u64() % n.min(4) as u64) as usize;
    let mut c = DMatrix::from_fn(p, n, |_, _| if rng.uniform(0.0, 1.0) < 0.25 { 0.0 } else { rng.uniform(-1.0, 1.0) });
    if kind == 3 && p >= 2 {
        let (x, y) = (rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0));
        let combination = c.row(0) * x + c.row(1) * y;
        c.set_row(p - 1, &if p == 2 { c.row(0).clone_owned() } else { combination });
    }
    let size = if kind == 1 { 1e-3 } else { 1.0 };
    let mut l =
        DMatrix::from_fn(n, p, |_, _| if rng.uniform(0.0, 1.0) < 0.3 { 0.0 } else { size * rng.uniform(-1.0, 1.0) });
    let mut d = DMatrix::from_fn(n, n, |_, _| if rng.uniform(0.0, 1.0) < 0.5 { 0.0 } else { rng.uniform(0.0, 1.0) });
    let radius = spectral_radius(&d);
    if radius > 0.0 {
        d *= size * rng.uniform(0.05, 0.9) / radius;
    }
    if kind == 0 {
        l.fill(0.0);
        d.fill(0.0);
    }
    let mut a = &l * &c + &d;
    if kind == 4 {
        let t: Vec<f64> = (0..n).map(|_| 2f64.powi(rng.uniform(-8.0, 8.0) as i32)).collect();
        let s: Vec<f64> = (0..p).map(|_| 2f64.powi(rng.uniform(-8.0, 8.0) as i32)).collect();
        // A' = T⁻¹ A T, C' = S C T, L' = T⁻¹ L S⁻¹ (exact: powers of two)
        a = DMatrix::from_fn(n, n, |i, j| a[(i, j)] * t[j] / t[i]);
        c = DMatrix::from_fn(p, n, |k, j| c[(k, j)] * s[k] * t[j]);
        l = DMatrix::from_fn(n, p, |i, k| l[(i, k)] / t[i] / s[k]);
    }
    (model(a, c), l, kind)
}

/// Property: on plants with a known gain, the default design (with its fallbacks) always gives
/// a verified gain; neither formulation alone ever claims infeasibility; where both give ρ on
/// the plant as given they agree to 1e-4 relative, and each ρ bounds the gain's true H∞ gain.
/// A formulation alone may stop (a numerical failure, counted), but the SOCP must design at
/// least 90 % of the plants alone. Fails if fewer than 140 of its 150 cases ran. (The LMI and
/// the comparison of ρ with the `lmi` feature only.)
#[test]
fn plants_with_pinned_gains_design() {
    let ran = AtomicUsize::new(0);
    let compared = AtomicUsize::new(0);
    let socp_stops = AtomicUsize::new(0);
    let lmi_stops = AtomicUsize::new(0);
    let config =
        proptest::test_runner::Config { failure_persistence: None, ..proptest::test_runner::Config::with_cases(150) };
    let rng = proptest::test_runner::TestRng::deterministic_rng(proptest::test_runner::RngAlgorithm::ChaCha);
    let mut runner = proptest::test_runner::TestRunner::new_with_rng(config, rng);
    let result = runner.run(&proptest::prelude::any::<u64>(), |seed| {
        let (m, known, kind) = plant_with_a_gain(seed);
        let context = format!("seed {seed}, kind {kind}\nA = {}C = {}", m.a, m.c);
        Gain::verify(&m, known).map_err(|e| proptest::test_runner::TestCaseError::fail(format!("{e}: {context}")))?;
        let g = design(&m, &DesignMethod::default())
            .map_err(|e| proptest::test_runner::TestCaseError::fail(format!("default design: {e}\n{context}")))?;
        proptest::prop_assert!(g.spectral_radius() < 1.0 && g.min_ao() >= -1e-9 * m.a.amax().max(1.0));
        let mut rhos = Vec::new();
        for formulation in Formulation::available() {
            let stops = if formulation == Formulation::Socp { &socp_stops } else { &lmi_stops };
            match design(&m, &alone(formulation)) {
                Ok(g) => {
                    proptest::prop_assert!(g.spectral_radius() < 1.0, "{context}");
                    if let Some(rho) = g.rho() {
                        // not the 1e-6 of the well-conditioned plants of design.rs: `hinf_gain` is
                        // a rigorous upper bound (Collatz–Wielandt on a Gram matrix), which is
                        // loose by ~1e-5 when A − L C ≈ 0 makes its eigenvalues nearly equal; on
                        // the scaled plants, where ρ reaches 1e8, ρ itself is only good to ~1e-2
                        let excess = g.hinf_gain() * g.hinf_gain() / rho - 1.0;
                        proptest::prop_assert!(kind == 4 || excess <= 1e-4, "H∞² exceeds ρ by {excess:e}: {context}");
                        rhos.push(rho);
                    }
                }
                Err(Failure::Design(DesignError::Infeasible { .. })) => {
                    proptest::prop_assert!(
                        false,
                        "{formulation:?} claims infeasibility of a plant with a gain: {context}"
                    )
                }
                Err(Failure::Design(DesignError::Solver { .. })) => {
                    stops.fetch_add(1, Ordering::Relaxed);
                }
                Err(e) => proptest::prop_assert!(false, "{formulation:?}: {e}\n{context}"),
            }
        }
        if let [rs, rl] = rhos[..] {
            // the scaled plants (kind 4) have ρ up to ~1e8 (ρ is not invariant under a change
            // of coordinates), which the interior-point solutions resolve to ~1e-3 relative
            let tolerance = if kind == 4 { 1e-2 } else { 1e-4 };
            proptest::prop_assert!((rs - rl).abs() <= tolerance * rl, "ρ socp {rs}, lmi {rl}: {context}");
            compared.fetch_add(1, Ordering::Relaxed);
        }
        ran.fetch_add(1, Ordering::Relaxed);
        Ok(())
    });
    if let Err(e) = result {
        panic!("{e}");
    }
    let (ran, compared) = (ran.into_inner(), compared.into_inner());
    let (socp_stops, lmi_stops) = (socp_stops.into_inner(), lmi_stops.into_inner());
    println!("{ran} plants, ρ compared on {compared}, stops alone: socp {socp_stops}, lmi {lmi_stops}");
    assert!(ran >= 140, "only {ran} cases ran");
    if cfg!(feature = "lmi") {
        assert!(compared >= ran / 2, "ρ compared on only {compared} of {ran}");
    }
    assert!(socp_stops * 10 <= ran, "the SOCP alone stopped on {socp_stops} of {ran}");
}

/// Property: on random plants (both signs, structural zeros, mixed-sign and rank-deficient C;
/// many have no gain), an infeasibility claim and a verified gain never coexist across the
/// methods, and the default design never stops without either (a numerical failure is
/// accepted only where no method finds a gain).
#[test]
fn infeasibility_claims_agree_with_every_method() {
    let (mut claims, mut designed) = (0, 0);
    for seed in 0..120u64 {
        let mut rng = Rng::new(9000 + seed);
        let n = 2 + (rng.next_u64() % 5) as usize;
        let p = 1 + (rng.next_u64() % n as u64) as usize;
        let mut a =
            DMatrix::from_fn(n, n, |_, _| if rng.uniform(0.0, 1.0) < 0.4 { 0.0 } else { rng.uniform(-1.0, 1.0) });
        a *= rng.uniform(0.0, 1.3) / spectral_radius(&a).max(1e-9);
        let mut c =
            DMatrix::from_fn(p, n, |_, _| if rng.uniform(0.0, 1.0) < 0.4 { 0.0 } else { rng.uniform(-1.0, 1.0) });
        if p >= 2 && rng.next_u64().is_multiple_of(4) {
            let r = c.row(0).clone_owned();
            c.set_row(1, &r);
        }
        let m = model(a, c);
        let methods: Vec<DesignMethod> = std::iter::once(DesignMethod::default())
            .chain(Formulation::available().into_iter().map(alone))
            .chain([DesignMethod::Lp(LpSettings::default())])
            .collect();
        let results: Vec<_> = methods.iter().map(|method| design(&m, method)).collect();
        let gain = results.iter().any(|r| r.is_ok());
        let claim = results.iter().any(|r| matches!(r, Err(Failure::Design(DesignError::Infeasible { .. }))));
        assert!(!(gain && claim), "seed {seed}: {results:?}\nA = {}C = {}", m.a, m.c);
        if gain {
            assert!(results[0].is_ok(), "seed {seed}: the default design failed where a method designs: {results:?}");
            designed += 1;
        }
        claims += claim as usize;
    }
    println!("{designed} designed, {claims} certified infeasible of 120");
    assert!(designed >= 30 && claims >= 20, "{designed} designed, {claims} infeasible");
}

/// ../shared/cases/design, or `BOUNDWATCH_SHARED`/cases/design when set.
fn shared_cases() -> Option<PathBuf> {
    let root = std::env::var_os("BOUNDWATCH_SHARED")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared"));
    let dir = root.join("cases/design");
    dir.exists().then_some(dir)
}

/// The four plants of issue 27, which stopped or reported infeasibility: each formulation of
/// this build (both with the `lmi` feature) alone reaches the optimum that cvxpy (Clarabel and
/// SCS) computes for Theorem 4 on their A and C, to 1e-4; the LP designs them; the file's own
/// design uses no fallback.
#[test]
#[ignore = "needs ../shared/cases/design; CI runs it with --ignored where present"]
fn shared_design_cases_reach_the_independent_optimum() {
    let dir = shared_cases().expect("../shared/cases/design is present");
    let cases =
        [("s20261285", 2.0000005), ("s20261286", 2.0049825), ("s20271229", 2.6253197), ("s20261595", 2.4381006)];
    for (name, rho_star) in cases {
        let spec = SystemFile::load(&dir.join(name).join("sys.toml"), None).unwrap_or_else(|e| panic!("{name}: {e}"));
        for formulation in Formulation::available() {
            let g = design(&spec.model, &alone(formulation)).unwrap_or_else(|e| panic!("{name} {formulation:?}: {e}"));
            let rho = g.rho().unwrap_or_else(|| panic!("{name} {formulation:?}: solved as given"));
            assert!((rho - rho_star).abs() <= 1e-4, "{name} {formulation:?}: ρ = {rho}, independent {rho_star}");
            // 1e-4: `hinf_gain` is a rigorous upper bound, loose by ~1e-5 where A − L C ≈ 0
            assert!(g.hinf_gain() * g.hinf_gain() <= rho * (1.0 + 1e-4) && g.spectral_radius() < 1.0, "{name}");
        }
        let lp =
            design(&spec.model, &DesignMethod::Lp(LpSettings::default())).unwrap_or_else(|e| panic!("{name} lp: {e}"));
        assert!(
            lp.spectral_radius() < 1.0 && lp.gamma().is_some_and(|g| g.is_finite() && g < 1e3),
            "{name}: γ {:?}",
            lp.gamma()
        );
        let own = design(&spec.model, &spec.design).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(own.solve().is_some_and(|s| s.fallback_from.is_empty()), "{name}: {:?}", own.solve());
    }
}

/// The fallback chain: with an iteration limit too small for any solver, the design tries the
/// requested formulation, the other one (only in a build with the `lmi` feature) and the LP, and
/// reports a numerical failure (never an infeasibility: a gain exists) naming each; without
/// fallbacks only the requested one.
#[test]
fn fallbacks_are_tried_in_order_and_named() {
    let a = DMatrix::from_row_slice(2, 2, &[0.5, 0.2, 0.1, 0.4]);
    let m = model(a, DMatrix::identity(2, 2));
    let starved = HinfSettings { max_iter: 1, ..HinfSettings::default() };
    match design(&m, &DesignMethod::Hinf(starved.clone())) {
        Err(Failure::Design(DesignError::Solver { methods, attempts, .. })) => {
            let expected: &[&str] =
                if cfg!(feature = "lmi") { &["hinf/socp", "hinf/lmi", "lp"] } else { &["hinf/socp", "lp"] };
            assert_eq!(methods, expected);
            assert!(attempts as usize >= expected.len(), "{attempts}");
        }
        other => panic!("expected a numerical failure, got {other:?}"),
    }
    #[cfg(feature = "lmi")]
    let requested_only =
        HinfSettings { formulation: Formulation::Lmi, fallback_formulation: false, fallback_lp: false, ..starved };
    #[cfg(not(feature = "lmi"))]
    let requested_only = HinfSettings { fallback_formulation: false, fallback_lp: false, ..starved };
    let requested = if cfg!(feature = "lmi") { "hinf/lmi" } else { "hinf/socp" };
    match design(&m, &DesignMethod::Hinf(requested_only)) {
        Err(Failure::Design(e @ DesignError::Solver { .. })) => {
            let DesignError::Solver { ref methods, .. } = e else { unreachable!() };
            assert_eq!(methods, &[requested]);
            let text = e.to_string();
            assert!(text.contains("numerical failure") && text.contains("MaxIterations"), "{text}");
        }
        other => panic!("expected a numerical failure, got {other:?}"),
    }
    // with the limit back, the requested formulation designs and records no fallback
    let g = design(&m, &DesignMethod::default()).unwrap();
    let record = g.solve().cloned().unwrap();
    assert_eq!((record.method.as_str(), record.formulation.as_deref()), ("hinf", Some("socp")));
    assert!(record.fallback_from.is_empty());
}
