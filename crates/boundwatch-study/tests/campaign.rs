//! The ACC assurance campaign: its leads keep the declared invariant v_l ≥ 0 even when they
//! brake as hard as they can, and with the shield no run violates the gap.

use boundwatch::config::SystemFile;
use boundwatch::design::Gain;
use boundwatch::observer::ObserverOptions;
use boundwatch::scenario::Rng;
use boundwatch_study::acc::{AccShieldRunner, Assurance, LeadDriver, A_MIN};

fn acc() -> (SystemFile, Gain) {
    let spec = SystemFile::load("../../examples/acc.toml".as_ref(), None).unwrap();
    let gain = boundwatch::design::design(&spec.model, &spec.design).unwrap();
    (spec, gain)
}

/// The lead's guard: whatever phase it draws (hard braking to a stop included), its speed
/// stays ≥ 0 at every step, with the model's own lead dynamics.
#[test]
fn leads_never_reverse() {
    let spec = SystemFile::load("../../examples/acc.toml".as_ref(), None).unwrap();
    let m = &spec.model;
    for seed in 0..40 {
        let mut rng = Rng::new(seed);
        let mut driver = LeadDriver::new(m);
        let (mut v, mut a) = (rng.uniform(1.0, 30.0), rng.uniform(-0.5, 0.5));
        for k in 0..3000 {
            let d = driver.command(&mut rng, k, v, a);
            assert!((A_MIN..=2.0).contains(&d), "command {d}");
            let (v1, a1) = (m.a[(1, 1)] * v + m.a[(1, 2)] * a + m.e[(1, 0)] * d, m.a[(2, 2)] * a + m.e[(2, 0)] * d);
            (v, a) = (v1, a1);
            assert!(v >= 0.0, "seed {seed}, step {k}: v_l = {v}");
        }
    }
}

/// The ACC: with the shield no run violates the gap, the leads keep the declared invariant,
/// and the observer stays sound; without assurance some of the same runs do collide or
/// violate the gap (the adversarial leads are adversarial enough).
#[test]
fn acc_shield_keeps_the_gap_with_random_leads() {
    let (spec, gain) = acc();
    let shield = spec.shield.clone().unwrap();
    let mut runner =
        AccShieldRunner::new(&spec.model, &gain, ObserverOptions::default(), &spec.safety, &shield).unwrap();
    let (mut shielded, mut bare) = (Vec::new(), Vec::new());
    for index in 0..24 {
        shielded.push(runner.run(42, index, 1200, Assurance::Shield).unwrap());
        bare.push(runner.run(42, index, 1200, Assurance::None).unwrap());
    }
    for (i, s) in shielded.iter().enumerate() {
        assert_eq!(s.safety_violations, 0, "run {i}: {s:?}");
        assert_eq!(s.collisions, 0, "run {i}");
        assert_eq!(s.invariant_violations, 0, "run {i}");
        assert_eq!(s.containment_violations, 0, "run {i}");
        assert_eq!(s.uncertified_steps, 0, "run {i}");
        assert!(s.min_margin >= 0.0);
    }
    for (i, s) in bare.iter().enumerate() {
        assert_eq!(s.invariant_violations, 0, "run {i}: the lead broke v_l ≥ 0");
    }
    assert!(bare.iter().any(|s| s.safety_violations > 0), "no unprotected run came within h_safe");
    assert!(shielded.iter().any(|s| s.interventions > 0));
}
