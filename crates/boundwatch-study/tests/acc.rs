//! The ACC case study (paper §5.2) with the project's controller and, when present, the
//! paper's own controller from ../shared/models.

use boundwatch::config::SystemFile;
use boundwatch::design::{design, Gain};
use boundwatch::io::load_network;
use boundwatch_study::acc::{study, AccStudy, Controller, FAULT_DURATION_S};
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

/// The project's ReLU controller, compared in Case 3.
fn relu_controller() -> Controller {
    let network = load_network(&examples().join("acc_controller_relu.json")).expect("the ReLU controller loads");
    Controller { name: "project ReLU".into(), network }
}

/// The demo's own study: every soundness check passes (the paper's observer where its
/// assumptions hold, the fault-tolerant estimate over whole Case 2 runs, isolation, the shield
/// for every controller), every offset at least as large as the smallest detectable one is
/// detected at or after its onset, and the counts add up.
fn case_study(network: Option<&Path>) -> AccStudy {
    let (s, _) = setup(network);
    if network.is_none() {
        // the embedded inputs the demo runs are the example files
        let embedded = boundwatch_study::acc::inputs::system_file(None).expect("the embedded ACC file parses");
        assert_eq!(embedded.model, s.model);
        assert_eq!(relu_controller().network, boundwatch_study::acc::inputs::relu_controller().unwrap().network);
    }
    let study = study(&s, "file's controller", &[relu_controller()], &|_| ()).expect("the ACC study runs");
    assert!(study.gain.spectral_radius() < 1.0 && study.gain.min_ao() >= 0.0);
    let checks = study.checks;
    assert!(checks.passed(), "{checks:?}");
    assert_eq!(study.case1.violations, 0);
    assert_eq!(study.case1.false_alarms, 0);
    assert!(!study.case1.run.collided);
    // 250 s of Case 1, three Case 2 runs up to 200 s, and the four Case 3 runs per controller
    assert_eq!(study.case3.controllers.len(), 2);
    let case3: usize = study.case3.controllers.iter().flat_map(|c| c.runs()).map(|r| r.run.time.len()).sum();
    assert_eq!(checks.containment_checks, 6 * (5000 + 3 * 4000 + case3));
    // the bank over the whole of every Case 2 run
    assert_eq!(checks.tolerant_checks, 6 * 3 * 5000);
    assert_eq!(checks.tolerant_checks, study.case2.iter().map(|c| c.tolerant_checks()).sum::<usize>());
    assert_eq!(study.ts, s.model.ts);
    assert_eq!(checks.isolation_checks, 5 * 3 * 5000);
    assert_eq!(study.case2.len(), 3);
    for c in &study.case2 {
        assert_eq!(c.violations_before_faults, 0, "{}", c.channel);
        assert_eq!(c.false_alarms_before_faults, 0, "{}", c.channel);
        assert_eq!(c.tolerant_violations, 0, "{}", c.channel);
        assert_eq!(c.wrongly_named, 0, "{}", c.channel);
        assert_eq!(c.assumption_refuted, 0, "{}", c.channel);
        assert!(c.smallest_detectable > 0.0 && c.smallest_detectable.is_finite());
        for row in &c.faults {
            if row.magnitude.abs() >= c.smallest_detectable * 1.01 && row.magnitude > 0.0 {
                assert!(row.detected, "{row:?}");
            }
            if let Some(at) = row.detected_at_s {
                assert!(at >= row.onset_s && at < row.onset_s + FAULT_DURATION_S, "{row:?}");
            }
            // only the faulty channel is ever proven faulty, and never before its onset
            assert!(row.channels_named.iter().all(|n| *n == c.channel), "{row:?}");
            if let Some(at) = row.isolated_at_s {
                assert!(at >= row.onset_s, "{row:?}");
                assert!(row.readmitted_at_s.is_some_and(|r| r > at), "{row:?}");
            }
        }
    }
    // the a_l offsets are large: each one is isolated at its onset and re-admitted after it ends
    let a_l = study.case2.iter().find(|c| c.channel == "a_l").expect("a_l runs");
    for row in &a_l.faults {
        assert_eq!(row.isolated_at_s, Some(row.onset_s), "{row:?}");
        let back = row.readmitted_at_s.expect("re-admitted");
        assert!(back >= row.onset_s + FAULT_DURATION_S && back <= row.onset_s + FAULT_DURATION_S + 2.0, "{row:?}");
    }
    // the shield: no run below h_safe, every step certified, the lead never reverses
    for c in &study.case3.controllers {
        let sh = &c.shield;
        assert!(!sh.collided && sh.min_gap_m >= 5.0, "{}: {:?}", c.controller, sh.min_gap_m);
        assert_eq!((sh.gap_violations, sh.uncertified_steps, sh.invariant_violations), (0, 0, 0), "{}", c.controller);
        assert!(sh.interventions > 0 && sh.intervention_s < 20.0, "{}: {}", c.controller, sh.interventions);
        assert!(c.runs().iter().all(|r| r.invariant_violations == 0 && r.violations == 0), "{}", c.controller);
    }
    assert!(checks.shield_steps >= 2 * 2400 - 1);
    // the summary is the serialised study
    let json = serde_json::to_value(&study).unwrap();
    assert_eq!(json["checks"]["violations"], 0);
    assert_eq!(json["checks"]["tolerant_violations"], 0);
    assert_eq!(json["case2"].as_array().map(|a| a.len()), Some(3));
    assert_eq!(json["case3"]["controllers"].as_array().map(|a| a.len()), Some(2));
    study
}

#[test]
fn acc_case_study_with_project_controller() {
    let study = case_study(None);
    // Case 3 with the project controllers: without a monitor both collide; the paper's rule
    // saves the tanh controller but not the ReLU one; the shield saves both
    let tanh = &study.case3.controllers[0];
    let relu = &study.case3.controllers[1];
    assert!(tanh.without_monitor.collided && relu.without_monitor.collided);
    assert!(!tanh.paper_rule.collided && tanh.paper_rule.min_gap_m > 0.0);
    assert!(relu.paper_rule.collided);
    assert!(!tanh.paper_rule.alert_times_s.is_empty());
    assert_eq!(study.case3.alert_horizon_steps, 40);
    assert!((study.alert_horizon_s() - 40.0 * study.ts).abs() < 1e-12 && study.ts > 0.0);
    assert!(!tanh.horizon_rule.collided && tanh.horizon_rule.min_gap_m > 0.0);
}

#[test]
#[ignore = "needs ../shared/models/acc_tanh20_xiang.onnx; CI runs it with --ignored where present"]
fn acc_case_study_with_paper_controller() {
    let path = shared_controller().expect("../shared/models/acc_tanh20_xiang.onnx is present");
    let study = case_study(Some(&path));
    let c3 = &study.case3.controllers[0];
    assert!(c3.without_monitor.collided);
    assert!(!c3.shield.collided);
}

/// The multi-step prediction contains the true state k steps later for k = 1..=40, both when
/// it assumes only that the ego's command stays in [a_min, a_max] (it does: the controller's
/// output is clipped) and when it bounds the controller over the predicted states (the loop
/// applies the controller's command); the second is never wider where both are finite and
/// tighter on the ego's speed.
#[test]
fn multi_step_prediction_contains_the_future() {
    use boundwatch::observer::{Ahead, Observer};
    use boundwatch::scenario::{count_outside, next_state_with_effect, Rng};
    use boundwatch_study::acc::{LeadGuard, LeadProfile, A_MAX, A_MIN};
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
    let mut closed_loop: Vec<Vec<(Vec<f64>, Vec<f64>)>> = Vec::new();
    let mut x = x0;
    for k in 0..steps {
        let t = k as f64 * model.ts;
        let y: Vec<f64> =
            (0..6).map(|i| x[i] + rng.uniform(model.bounds.v.lower[i], model.bounds.v.upper[i])).collect();
        let command = model.network_output(&y, &u)[0];
        obs.step_with_applied_output(&y, &u, &u, &[command]).unwrap();
        let mut ahead = Vec::new();
        obs.predict_ahead(K, Ahead::Outputs { lower: &[A_MIN], upper: &[A_MAX] }, |_, x| {
            ahead.push((x.lower().to_vec(), x.upper().to_vec()))
        })
        .unwrap();
        predictions.push(ahead);
        let mut ahead = Vec::new();
        let network = Ahead::Network { u_lower: &u, u_upper: &u, also: None };
        obs.predict_ahead(K, network, |_, x| ahead.push((x.lower().to_vec(), x.upper().to_vec()))).unwrap();
        closed_loop.push(ahead);
        let lead = LeadGuard::new(model).command(LeadProfile::stop_and_go().wish(t), x[1], x[2]);
        let effect: Vec<f64> = (0..6).map(|i| model.coupling.b[(i, 0)] * command).collect();
        let w: Vec<f64> = (0..6).map(|i| rng.uniform(model.bounds.w.lower[i], model.bounds.w.upper[i])).collect();
        x = next_state_with_effect(model, &x, &effect, &[lead], &w);
        truth.push(x.clone());
    }
    let (mut checked, mut tighter) = (0, 0);
    for (k, (ahead, closed)) in predictions.iter().zip(&closed_loop).enumerate() {
        for (j, ((lo, hi), (cl, ch))) in ahead.iter().zip(closed).enumerate() {
            if let Some(future) = truth.get(k + j + 1) {
                assert_eq!(count_outside(future, lo, hi), 0, "step {k}, {} ahead", j + 1);
                assert_eq!(count_outside(future, cl, ch), 0, "closed loop: step {k}, {} ahead", j + 1);
                checked += 1;
            }
            tighter += usize::from(ch[4] - cl[4] < 0.5 * (hi[4] - lo[4]));
        }
    }
    assert!(checked > 50_000, "{checked}");
    // 40 steps ahead the open command range dominates the ego's speed; the controller does not
    assert!(tighter > 20_000, "{tighter}");
}
