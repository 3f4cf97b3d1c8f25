//! The ACC case study (paper §5.2) with the project's controller and, when present, the
//! paper's own controller from ../shared/models.

use boundwatch::design::{design, Gain};
use boundwatch::io::SystemFile;
use boundwatch::scenario::acc::{case1, case3, fault_case, paper_faults, smallest_detectable};
use std::path::{Path, PathBuf};

const X0: [f64; 6] = [50.0, 20.0, 0.0, 10.0, 20.0, 0.0];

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

fn case_study(network: Option<&Path>) {
    let (s, gain) = setup(network);
    assert!(gain.spectral_radius < 1.0 && gain.min_ao >= 0.0);
    // Case 1: sound over the whole run
    let r = case1(&s.model, &gain, s.options, &X0).unwrap();
    assert_eq!(r.violations, 0);
    assert!(!r.collided);
    // fault-free: no alarm at all
    assert!(r.faults.iter().all(|f| f.iter().all(|x| !x)), "false alarm");
    // Case 2: every offset at least as large as the smallest detectable one is detected
    for (channel, mags, paper) in paper_faults() {
        let (run2, rows) = fault_case(&s.model, &gain, s.options, &X0, channel, &mags, &paper).unwrap();
        assert_eq!(run2.violations_before(200.0), 0);
        let min = smallest_detectable(&s.model, &gain, s.options, &X0, channel).unwrap();
        println!(
            "channel {channel}: smallest detectable {min:.4}; {:?}",
            rows.iter().map(|r| (r.magnitude, r.detected_at_s)).collect::<Vec<_>>()
        );
        for row in &rows {
            if row.magnitude.abs() >= min * 1.01 && row.magnitude > 0.0 {
                assert!(row.detected, "{row:?}");
            }
            if row.detected {
                assert!(row.detected_at_s.unwrap() >= row.onset_s);
            }
        }
    }
}

#[test]
fn acc_case_study_with_project_controller() {
    case_study(None);
    // Case 3 with the project controller: the unmonitored loop collides, the monitored does not
    let (s, gain) = setup(None);
    let (without, with) = case3(&s.model, &gain, s.options, &X0, 1).unwrap();
    println!(
        "without: collision {:?}; with: min gap {:.3}, alerts {:?}",
        without.collision_time, with.min_gap, with.alert_times
    );
    assert!(without.collided);
    assert!(!with.collided && with.min_gap > 0.0);
    assert!(!with.alert_times.is_empty());
    assert_eq!(without.violations + with.violations, 0);
}

#[test]
fn acc_case_study_with_paper_controller() {
    let Some(path) = shared_controller() else {
        eprintln!("skipped: ../shared/models not present");
        return;
    };
    case_study(Some(&path));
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
    let mut truth = vec![X0.to_vec()];
    let mut predictions: Vec<Vec<(Vec<f64>, Vec<f64>)>> = Vec::new();
    let mut x = X0.to_vec();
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

#[test]
fn a_two_second_alert_horizon_avoids_the_collision_with_either_controller() {
    let horizon = 40;
    let (s, gain) = setup(None);
    let (_, with) = case3(&s.model, &gain, s.options, &X0, horizon).unwrap();
    assert!(!with.collided && with.min_gap > 0.0);
    if let Some(path) = shared_controller() {
        let (s, gain) = setup(Some(&path));
        let (without, with) = case3(&s.model, &gain, s.options, &X0, horizon).unwrap();
        assert!(without.collided);
        assert!(!with.collided && with.min_gap > 0.0, "min gap {}", with.min_gap);
        assert_eq!(without.violations + with.violations, 0);
    }
}
