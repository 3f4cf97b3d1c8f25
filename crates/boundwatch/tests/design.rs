//! Theorem 4 on random systems: a solved design always passes verification, an infeasible
//! one names the condition; user gains are verified the same way.

use boundwatch::design::Failure;
use boundwatch::design::{
    design, spectral_radius, Check, Constraint, DesignError, DesignMethod, Formulation, Gain, HinfSettings, LpSettings,
    SolveStatus,
};
use boundwatch::scenario::Rng;
use boundwatch::system::Model;
use nalgebra::DMatrix;

#[path = "support/plant.rs"]
mod plant;
use plant::model;

#[test]
fn random_designs_are_verified_or_explained() {
    let mut rng = Rng::new(42);
    let (mut solved, mut failed) = (0, 0);
    for _ in 0..40 {
        let n = 2 + (rng.next_u64() % 4) as usize;
        let p = 1 + (rng.next_u64() % n as u64) as usize;
        let mut a = DMatrix::from_fn(n, n, |_, _| rng.uniform(-1.0, 1.0));
        a *= rng.uniform(0.3, 1.2) / spectral_radius(&a).max(1e-9);
        let full = rng.next_u64().is_multiple_of(2);
        let p = if full { n } else { p };
        let c = DMatrix::from_fn(p, n, |i, j| {
            if i == j {
                1.0
            } else if !full && rng.next_u64().is_multiple_of(3) {
                rng.uniform(-1.0, 1.0)
            } else {
                0.0
            }
        });
        if boundwatch::system::observability_rank(&a, &c) < n {
            continue;
        }
        let m = model(a, c);
        match design(&m, &DesignMethod::Hinf(HinfSettings::default())) {
            Ok(g) => {
                solved += 1;
                assert!(g.min_ao() >= -1e-9 * m.a.amax().max(1.0));
                assert!(g.spectral_radius() < 1.0);
                let solve = g.solve().expect("a designed gain records its solve");
                assert!(solve.status == SolveStatus::Solved || solve.status == SolveStatus::AlmostSolved);
                assert!(solve.iterations > 0 && solve.iterations <= 200);
                if solve.method == "hinf" {
                    assert!(g.rho().is_some() != solve.balanced && g.rho().is_none_or(|r| r > 0.0));
                } else {
                    // the LP fallback after Theorem 4 gave no gain
                    assert!(g.rho().is_none() && !solve.fallback_from.is_empty());
                }
                // L⁺ − L⁻ = L and both non-negative
                assert_eq!(&(g.l_pos() - g.l_neg()), g.l());
                assert!(g.l_pos().min() >= 0.0 && g.l_neg().min() >= 0.0);
            }
            Err(Failure::Design(DesignError::Infeasible { constraint, .. })) => {
                // only a certified infeasibility is acceptable: a solver breakdown fails the test
                failed += 1;
                println!("infeasible: {constraint}");
            }
            Err(other) => panic!("unexpected error {other}"),
        }
    }
    println!("{solved} solved, {failed} infeasible");
    assert!(solved >= 10);
}

#[test]
fn six_state_design_solves() {
    let mut rng = Rng::new(6);
    let mut a = DMatrix::from_fn(6, 6, |_, _| rng.uniform(0.0, 1.0));
    a *= 0.95 / spectral_radius(&a);
    let g = design(&model(a, DMatrix::identity(6, 6)), &DesignMethod::default()).unwrap();
    assert!(g.rho().unwrap() > 2.0);
}

#[test]
fn infeasible_nonnegativity_is_named() {
    // y = x1 only; A has a negative entry in a column C cannot touch: (9b) is impossible.
    let a = DMatrix::from_row_slice(2, 2, &[0.5, -0.3, 0.4, 0.2]);
    let c = DMatrix::from_row_slice(1, 2, &[1.0, 0.0]);
    for method in [DesignMethod::default(), DesignMethod::Lp(LpSettings::default())] {
        match design(&model(a.clone(), c.clone()), &method) {
            Err(Failure::Design(DesignError::Infeasible { constraint: Constraint::Nonnegativity, .. })) => {}
            other => panic!("expected the (9b) infeasibility, got {other:?}"),
        }
    }
}

#[test]
fn infeasible_stability_is_named() {
    // y = x1; x2 is unmeasured with a⁺ = 1.5 a, not reachable by the gain: every A − L C ≥ 0
    // keeps the eigenvalue 1.5
    let a = DMatrix::from_row_slice(2, 2, &[0.5, 0.3, 0.0, 1.5]);
    let c = DMatrix::from_row_slice(1, 2, &[1.0, 0.0]);
    for method in [DesignMethod::default(), DesignMethod::Lp(LpSettings::default())] {
        match design(&model(a.clone(), c.clone()), &method) {
            Err(Failure::Design(DesignError::Infeasible { constraint: Constraint::Stability, .. })) => {}
            other => panic!("expected the stability infeasibility, got {other:?}"),
        }
    }
}

#[test]
fn user_gains_are_checked() {
    let a = DMatrix::from_row_slice(2, 2, &[0.9, 0.05, 0.15, 0.75]);
    let m = model(a.clone(), DMatrix::identity(2, 2));
    match Gain::verify(&m, DMatrix::from_element(2, 2, 0.5)) {
        Err(Failure::Design(DesignError::Rejected(Check::Negative { row: 0, col: 1, value }))) => {
            assert_eq!(value, 0.05 - 0.5)
        }
        other => panic!("expected entry (0, 1) to be rejected, got {other:?}"),
    }
    let err = Gain::verify(&m, DMatrix::zeros(3, 2)).unwrap_err().to_string();
    assert!(err.contains("must be 2×2"), "{err}");
    let unstable = model(DMatrix::from_row_slice(2, 2, &[1.2, 0.0, 0.0, 0.5]), DMatrix::identity(2, 2));
    match Gain::verify(&unstable, DMatrix::zeros(2, 2)) {
        Err(Failure::Design(DesignError::Rejected(Check::Unstable { upper, lower }))) => {
            // the certified matrix is |Ao| + its rounding-error bound, hence the 1e-12
            assert!((lower - 1.2).abs() <= 1e-12 && 1.2 <= upper && upper - lower <= 1e-9, "[{lower}, {upper}]")
        }
        other => panic!("expected an unstable rejection, got {other:?}"),
    }
    let mut nan = DMatrix::zeros(2, 2);
    nan[(1, 0)] = f64::NAN;
    assert!(Gain::verify(&m, nan).unwrap_err().to_string().contains("gain[1][0]"));
    // an exact deadbeat gain is accepted with Ao = 0
    let g = Gain::verify(&m, a).unwrap();
    assert_eq!(g.ao().amax(), 0.0);
}

/// Issue 12 item 4: gains whose A − L C has repeated eigenvalues (0.25 I) made the eigenvalue
/// iteration run forever; the certificate now terminates with the exact radius.
#[test]
fn repeated_eigenvalues_verify_quickly() {
    let started = std::time::Instant::now();
    let a3 = DMatrix::from_row_slice(3, 3, &[-1.0, -1.0, -1.0, -1.0, -1.0, -1.0, -1.0, -1.0, 0.0]);
    // a 5-state signed permutation
    let a5 = DMatrix::from_fn(5, 5, |i, j| {
        if j == (i + 2) % 5 {
            if i % 2 == 0 {
                -1.0
            } else {
                1.0
            }
        } else {
            0.0
        }
    });
    for a in [a3, a5] {
        let n = a.nrows();
        let m = model(a.clone(), DMatrix::identity(n, n));
        let l = &a - DMatrix::from_diagonal_element(n, n, 0.25);
        let g = Gain::verify(&m, l).unwrap();
        assert!(g.spectral_radius() >= 0.25 && g.spectral_radius() < 0.25 * (1.0 + 1e-9), "{}", g.spectral_radius());
        assert_eq!(g.min_ao(), 0.0);
        // the general estimate terminates on the same matrices
        assert!((spectral_radius(g.ao()) - 0.25).abs() < 1e-9);
        assert!(spectral_radius(&a).is_finite());
    }
    assert!(started.elapsed().as_secs_f64() < 2.0, "{:?}", started.elapsed());
}

#[test]
fn lp_designs_verify_and_record_their_solve() {
    let mut rng = Rng::new(7);
    for n in [2usize, 4, 6] {
        let mut a = DMatrix::from_fn(n, n, |_, _| rng.uniform(0.0, 1.0));
        a *= 0.95 / spectral_radius(&a);
        let m = model(a, DMatrix::identity(n, n));
        let g = design(&m, &DesignMethod::Lp(LpSettings::default())).unwrap();
        assert!(g.spectral_radius() < 1.0 && g.min_ao() >= -1e-9);
        let solve = g.solve().unwrap();
        assert_eq!(solve.method, "lp");
        assert_eq!(solve.formulation, None);
        assert!(solve.status.has_solution() && solve.iterations > 0);
        // γ bounds the ℓ1 gain: γ > max λ ≥ 1, and the DC gain column sums of (I − |Ao|)⁻¹[I, |L|, I]
        let gamma = g.gamma().unwrap();
        let abs_ao = g.ao().abs();
        let inv = (DMatrix::identity(n, n) - &abs_ao).try_inverse().unwrap();
        let mut big = DMatrix::zeros(n, 3 * n);
        big.view_mut((0, 0), (n, n)).fill_with_identity();
        big.view_mut((0, n), (n, n)).copy_from(&g.l().abs());
        big.view_mut((0, 2 * n), (n, n)).fill_with_identity();
        let dc = inv * big;
        let l1 = (0..3 * n).map(|j| dc.column(j).sum()).fold(0.0, f64::max);
        assert!(l1 <= gamma * (1.0 + 1e-6), "ℓ1 gain {l1} > γ {gamma}");
    }
}

/// A badly scaled plant with a known gain (issue 12 item 6): A = T B T⁻¹ with B ≥ 0 small,
/// T diagonal with entries up to 1e5 and random signs of the off-diagonal coupling undone by
/// the gain, C = I; L = A − D for a small non-negative D gives A − L C = D (ρ(D) < 1).
fn badly_scaled_plant(seed: u64) -> Model {
    let mut rng = Rng::new(seed);
    let n = 2 + (rng.next_u64() % 4) as usize;
    let t: Vec<f64> = (0..n).map(|_| 10f64.powf(rng.uniform(-2.5, 2.5))).collect();
    let a = DMatrix::from_fn(n, n, |i, j| {
        let b = if rng.uniform(0.0, 1.0) < 0.3 { 0.0 } else { rng.uniform(-1.0, 1.0) };
        b * t[i] / t[j]
    });
    model(a, DMatrix::identity(n, n))
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(24))]

    /// Where a gain exists, the design finds one that verifies; a typed infeasibility would have
    /// to be true, and here it never is (a gain is known), so any error fails.
    #[test]
    fn badly_scaled_plants_with_a_known_gain_are_designed(seed in proptest::prelude::any::<u64>()) {
        let m = badly_scaled_plant(seed);
        let n = m.n();
        // the known gain: L = A − D, D = 0.2 I (≥ 0, ρ = 0.2)
        let known = &m.a - DMatrix::from_diagonal_element(n, n, 0.2);
        Gain::verify(&m, known).expect("the known gain verifies");
        for method in [DesignMethod::default(), DesignMethod::Lp(LpSettings::default())] {
            match design(&m, &method) {
                Ok(g) => {
                    proptest::prop_assert!(g.spectral_radius() < 1.0);
                    proptest::prop_assert!(g.min_ao() >= -1e-9 * m.a.amax().max(1.0));
                }
                Err(e) => proptest::prop_assert!(false, "{method:?} failed on a plant with a known gain: {e}\nA = {}", m.a),
            }
        }
    }
}

/// A random plant for the formulation comparison: n in [smallest, largest] states, p ≤ n
/// outputs, A of both signs with structural zeros, C of both signs (full rank by a unit
/// diagonal).
#[cfg(feature = "lmi")]
fn random_plant(seed: u64, smallest: usize, largest: usize) -> Model {
    let mut rng = Rng::new(seed);
    let n = smallest + (rng.next_u64() % (largest - smallest + 1) as u64) as usize;
    let p = 1 + (rng.next_u64() % n as u64) as usize;
    let mut a = DMatrix::from_fn(n, n, |_, _| if rng.uniform(0.0, 1.0) < 0.3 { 0.0 } else { rng.uniform(-1.0, 1.0) });
    a *= rng.uniform(0.3, 1.3) / spectral_radius(&a).max(1e-9);
    let c = DMatrix::from_fn(p, n, |i, j| {
        if i == j {
            1.0
        } else if rng.uniform(0.0, 1.0) < 0.3 {
            rng.uniform(-1.0, 1.0)
        } else {
            0.0
        }
    });
    model(a, c)
}

/// The second-order-cone form of (9c) and the LMI have the same feasible set, over 400 random
/// plants: where both find a gain their ρ agree to 1e-4 relative and each gain's true H∞ gain is
/// within its bound (hinf_gain² ≤ ρ); a certified infeasibility is the same for both (the LP
/// that certifies it does not depend on the formulation); where only one returns a gain, the
/// other stopped at the edge of feasibility without a gain that verifies (a solver status),
/// and the SOCP does so no more often than the LMI.
#[cfg(feature = "lmi")]
#[test]
fn both_formulations_of_theorem_4_agree() {
    let socp_settings = HinfSettings { fallback_formulation: false, fallback_lp: false, ..HinfSettings::default() };
    let lmi_settings = HinfSettings { formulation: Formulation::Lmi, ..socp_settings.clone() };
    let (mut both, mut only_socp, mut only_lmi, mut infeasible) = (0, 0, 0, 0);
    for seed in 0..400 {
        let m = random_plant(seed, 2, 7);
        let socp = design(&m, &DesignMethod::Hinf(socp_settings.clone()));
        let lmi = design(&m, &DesignMethod::Hinf(lmi_settings.clone()));
        let context = || format!("seed {seed}\nA = {}C = {}", m.a, m.c);
        for g in [&socp, &lmi].into_iter().flatten() {
            assert!(g.spectral_radius() < 1.0, "{}", context());
            if let Some(rho) = g.rho() {
                assert!(
                    g.hinf_gain() * g.hinf_gain() <= rho * (1.0 + 1e-6),
                    "{} > √{rho}: {}",
                    g.hinf_gain(),
                    context()
                );
            }
        }
        match (&socp, &lmi) {
            (Ok(s), Ok(l)) => {
                both += 1;
                if let (Some(rs), Some(rl)) = (s.rho(), l.rho()) {
                    assert!((rs - rl).abs() <= 1e-4 * rl, "ρ: socp {rs}, lmi {rl}: {}", context());
                }
            }
            (
                Err(Failure::Design(DesignError::Infeasible { constraint: cs, .. })),
                Err(Failure::Design(DesignError::Infeasible { constraint: cl, .. })),
            ) => {
                assert_eq!(cs, cl, "{}", context());
                infeasible += 1;
            }
            (Ok(_), Err(Failure::Design(DesignError::Solver { .. }))) => only_socp += 1,
            (Err(Failure::Design(DesignError::Solver { .. })), Ok(_)) => only_lmi += 1,
            (Err(Failure::Design(DesignError::Solver { .. })), Err(Failure::Design(DesignError::Solver { .. }))) => {}
            _ => panic!("socp {socp:?}\nlmi {lmi:?}\n{}", context()),
        }
    }
    println!("both {both}, only socp {only_socp}, only lmi {only_lmi}, infeasible {infeasible}");
    assert!(both >= 150 && infeasible >= 100, "{both} of 400 plants designed by both, {infeasible} infeasible");
    assert!(only_socp >= only_lmi, "socp alone {only_socp}, lmi alone {only_lmi}");
}

/// The same agreement on 12 larger plants (8 to 14 states, C = I so that a gain exists), where
/// the LMI's cone has dimension up to 56.
#[cfg(feature = "lmi")]
#[test]
fn both_formulations_agree_on_larger_plants() {
    let socp_settings = HinfSettings { fallback_formulation: false, fallback_lp: false, ..HinfSettings::default() };
    let lmi_settings = HinfSettings { formulation: Formulation::Lmi, ..socp_settings.clone() };
    let mut compared = 0;
    for seed in 0..12 {
        let mut rng = Rng::new(7000 + seed);
        let n = 8 + (rng.next_u64() % 7) as usize;
        let mut a =
            DMatrix::from_fn(n, n, |_, _| if rng.uniform(0.0, 1.0) < 0.4 { 0.0 } else { rng.uniform(-1.0, 1.0) });
        a *= rng.uniform(0.5, 1.2) / spectral_radius(&a).max(1e-9);
        let m = model(a, DMatrix::identity(n, n));
        let socp = design(&m, &DesignMethod::Hinf(socp_settings.clone())).expect("SOCP design");
        let lmi = design(&m, &DesignMethod::Hinf(lmi_settings.clone())).expect("LMI design");
        let recorded = |g: &Gain| g.solve().and_then(|s| s.formulation.clone());
        assert_eq!((recorded(&socp).as_deref(), recorded(&lmi).as_deref()), (Some("socp"), Some("lmi")));
        if let (Some(rs), Some(rl)) = (socp.rho(), lmi.rho()) {
            assert!((rs - rl).abs() <= 1e-4 * rl, "n = {n}: ρ socp {rs}, lmi {rl}");
            assert!(socp.hinf_gain() * socp.hinf_gain() <= rs * (1.0 + 1e-6));
            compared += 1;
        }
    }
    assert!(compared >= 8, "only {compared} of 12 plants solved as given by both");
}

/// With the `lmi` feature both formulations are available, the SOCP first, and each names
/// itself in the gain's solve record.
#[cfg(feature = "lmi")]
#[test]
fn the_lmi_build_offers_both_formulations() {
    assert_eq!(Formulation::available(), [Formulation::Socp, Formulation::Lmi]);
    assert!(Formulation::Lmi.is_available() && Formulation::Lmi.check_available("design.formulation").is_ok());
    let m = model(DMatrix::from_row_slice(2, 2, &[0.5, 0.2, 0.1, 0.4]), DMatrix::identity(2, 2));
    let settings = HinfSettings { formulation: Formulation::Lmi, ..HinfSettings::default() };
    let g = design(&m, &DesignMethod::Hinf(settings)).unwrap();
    assert_eq!(g.solve().and_then(|s| s.formulation.as_deref()), Some("lmi"));
}

/// Without the `lmi` feature the LMI form is not compiled: only the SOCP is available, and
/// requesting the LMI (with or without fallbacks) is an error at `design.formulation` that
/// names the feature, never a silent switch to the SOCP; the default design still designs.
#[cfg(not(feature = "lmi"))]
#[test]
fn the_lmi_formulation_needs_the_lmi_feature() {
    assert_eq!(Formulation::available(), [Formulation::Socp]);
    assert!(!Formulation::Lmi.is_available() && Formulation::Socp.is_available());
    let m = model(DMatrix::from_row_slice(2, 2, &[0.5, 0.2, 0.1, 0.4]), DMatrix::identity(2, 2));
    for fallback in [true, false] {
        let settings = HinfSettings {
            formulation: Formulation::Lmi,
            fallback_formulation: fallback,
            fallback_lp: fallback,
            ..HinfSettings::default()
        };
        match design(&m, &DesignMethod::Hinf(settings)) {
            Err(Failure::Input(boundwatch::check::InputError::Invalid { at, problem })) => {
                assert_eq!(at, "design.formulation");
                assert!(problem.contains("\"lmi\"") && problem.contains("`lmi` feature"), "{problem}");
            }
            other => panic!("expected the missing feature to be named, got {other:?}"),
        }
    }
    let g = design(&m, &DesignMethod::default()).unwrap();
    assert_eq!(g.solve().and_then(|s| s.formulation.as_deref()), Some("socp"));
}
