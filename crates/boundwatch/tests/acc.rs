//! The ACC case study (paper §5.2) with the project's controller and, when present, the
//! paper's own controller from ../shared/models.

use boundwatch::design::{design, Gain};
use boundwatch::io::SystemFile;
use boundwatch::scenario::acc::{study, AccStudy, FAULT_DURATION_S};
use std::path::{Path, PathBuf};

fn examples() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples")
}

fn shared_controller() -> Option<PathBuf> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/models/acc_tanh20_xiang.onnx");
    p.exists().then_some(p)
}

fn setup(network: Option<&Path>) -> (SystemFile, Gain) {
    let spec = SystemFile::load(&examples().join("acc.toml"), network).expect("acc.toml loads");
    let gain = design(&spec.model, &spec.design).expect("ACC design");
    (spec, gain)
}

/// The demo's own study: every soundness check passes, every offset at least as large as the
/// smallest detectable one is detected at or after its onset, and the counts add up.
fn case_study(network: Option<&Path>) -> AccStudy {
    let (s, _) = setup(network);
    let study = study(&s, &|_| ()).expect("the ACC study runs");
    assert!(study.gain.spectral_radius < 1.0 && study.gain.min_ao >= 0.0);
    let checks = study.checks;
    assert!(checks.passed(), "{checks:?}");
    assert_eq!(study.case1.violations, 0);
    assert_eq!(study.case1.false_alarms, 0);
    assert!(!study.case1.run.collided);
    // 250 s of Case 1, three Case 2 runs up to 200 s, and the three Case 3 runs
    let case3: usize = [&study.case3.without_monitor, &study.case3.paper_rule, &study.case3.horizon_rule]
        .iter()
        .map(|r| r.run.time.len())
        .sum();
    assert_eq!(checks.containment_checks, 6 * (5000 + 3 * 4000 + case3));
    assert_eq!(study.case2.len(), 3);
    for c in &study.case2 {
        assert_eq!(c.violations_before_faults, 0, "{}", c.channel);
        assert_eq!(c.false_alarms_before_faults, 0, "{}", c.channel);
        assert!(c.smallest_detectable > 0.0 && c.smallest_detectable.is_finite());
        for row in &c.faults {
            if row.magnitude.abs() >= c.smallest_detectable * 1.01 && row.magnitude > 0.0 {
                assert!(row.detected, "{row:?}");
            }
            if let Some(at) = row.detected_at_s {
                assert!(at >= row.onset_s && at < row.onset_s + FAULT_DURATION_S, "{row:?}");
            }
        }
    }
    // the summary is the serialised study
    let json = serde_json::to_value(&study).unwrap();
    assert_eq!(json["checks"]["violations"], 0);
    assert_eq!(json["case2"].as_array().map(|a| a.len()), Some(3));
    study
}

#[test]
fn acc_case_study_with_project_controller() {
    let study = case_study(None);
    // Case 3 with the project controller: the unmonitored loop collides, the monitored does not
    let c3 = &study.case3;
    assert!(c3.without_monitor.collided);
    assert!(!c3.paper_rule.collided && c3.paper_rule.min_gap_m > 0.0);
    assert!(!c3.paper_rule.alert_times_s.is_empty());
    assert_eq!(c3.alert_horizon_steps, 40);
    assert!(!c3.horizon_rule.collided && c3.horizon_rule.min_gap_m > 0.0);
}

#[test]
#[ignore = "needs ../shared/models/acc_tanh20_xiang.onnx; CI runs it with --ignored where present"]
fn acc_case_study_with_paper_controller() {
    let path = shared_controller().expect("../shared/models/acc_tanh20_xiang.onnx is present");
    let study = case_study(Some(&path));
    let c3 = &study.case3;
    assert!(c3.without_monitor.collided);
    assert!(!c3.horizon_rule.collided && c3.horizon_rule.min_gap_m > 0.0, "{:?}", c3.horizon_rule.min_gap_m);
}

/// The multi-step prediction contains the true state k steps later for k = 1..=40 when the
/// ego's command stays in [a_min, a_max] (it does: the controller's output is clipped).
#[test]
fn multi_step_prediction_contains_the_future() {
    use boundwatch::observer::Observer;
    use boundwatch::scenario::acc::{LeadProfile, A_MAX, A_MIN};
    use boundwatch::scenario::{count_outside, next_state_with_effect, Rng};
    let (s, gain) = setup(None);
    let model = &s.model;
    let mut obs = Observer::new(model, &gain, s.options).unwrap();
    let mut rng = Rng::new(9);
    let u = model.bounds.u.lower.clone();
    const K: usize = 40;
    let steps = 1500;
    let x0 = s.simulation.as_ref().expect("acc.toml has [simulation]").x0.clone();
    let mut truth = vec![x0.clone()];
    let mut predictions: Vec<Vec<(Vec<f64>, Vec<f64>)>> = Vec::new();
    let mut x = x0;
    for k in 0..steps {
        let t = k as f64 * model.ts;
        let y: Vec<f64> =
            (0..6).map(|i| x[i] + rng.uniform(model.bounds.v.lower[i], model.bounds.v.upper[i])).collect();
        let command = model.network_output(&y, &u)[0];
        obs.step_with_applied_output(&y, &u, &u, &[command]).unwrap();
        let mut ahead = Vec::new();
        obs.predict_ahead(K, &[A_MIN], &[A_MAX], |_, x| ahead.push((x.lower().to_vec(), x.upper().to_vec()))).unwrap();
        predictions.push(ahead);
        let lead = LeadProfile::stop_and_go().command(t, x[1]);
        let effect: Vec<f64> = (0..6).map(|i| model.coupling.output_matrix[(i, 0)] * command).collect();
        let w: Vec<f64> = (0..6).map(|i| rng.uniform(model.bounds.w.lower[i], model.bounds.w.upper[i])).collect();
        x = next_state_with_effect(model, &x, &effect, &[lead], &w);
        truth.push(x.clone());
    }
    let mut checked = 0;
    for (k, ahead) in predictions.iter().enumerate() {
        for (j, (lo, hi)) in ahead.iter().enumerate() {
            if let Some(future) = truth.get(k + j + 1) {
                assert_eq!(count_outside(future, lo, hi), 0, "step {k}, {} ahead", j + 1);
                checked += 1;
            }
        }
    }
    assert!(checked > 50_000, "{checked}");
}
