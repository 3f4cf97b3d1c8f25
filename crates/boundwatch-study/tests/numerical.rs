//! The paper's numerical example (§5.1) end to end: design numbers and a sound simulation.

use boundwatch::config::SystemFile;
use boundwatch::design::design;
use boundwatch::scenario::simulate;
use std::path::Path;

fn example() -> SystemFile {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/numerical.toml");
    SystemFile::load(&path, None).expect("numerical.toml loads")
}

#[test]
fn theorem4_gain_matches_paper_structure() {
    let spec = example();
    let gain = design(&spec.model, &spec.design).expect("design succeeds");
    let rho = gain.rho().expect("rho reported");
    println!("rho = {rho:.5}, L = {}, Ao = {}", gain.l(), gain.ao());
    // ρ = 2 + σ_max(A)² at Ao = 0 is 2.9054; the paper reports 2.905.
    assert!((rho - 2.905).abs() < 2e-3, "rho = {rho}");
    assert!(gain.min_ao() >= -1e-9);
    assert!(gain.spectral_radius() < 1.0);
    // L close to A (Ao ≈ 0, deadbeat-like)
    assert!((gain.l() - &spec.model.a).amax() < 0.05, "L = {}", gain.l());
}

#[test]
fn simulation_is_sound_and_tighter_than_open_loop() {
    let spec = example();
    let gain = design(&spec.model, &spec.design).unwrap();
    let sim_spec = spec.simulation.clone().unwrap();
    let sim = simulate(&spec.model, &gain, spec.options, &sim_spec, 2000).unwrap();
    println!("mean width {} vs open loop {} (ratio {})", sim.mean_width, sim.open_mean_width, sim.mean_width_ratio);
    assert_eq!(sim.violations, 0);
    assert_eq!(sim.open_violations, 0);
    assert!(sim.mean_width_ratio < 1.0);
}

/// The study's embedded copy is the example file with its network, and its run is the
/// simulation of the file's `[simulation]` section: sound, and as long as the section says.
#[test]
fn the_study_runs_the_example_file() {
    use boundwatch_study::numerical::{run, system_file};
    let (embedded, file) = (system_file().expect("the embedded example parses"), example());
    assert_eq!(embedded.model, file.model);
    let outcome = run(&embedded).expect("the example runs");
    assert!(outcome.passed(), "{} / {}", outcome.sim.violations, outcome.sim.open_violations);
    assert_eq!(outcome.steps(), file.simulation.as_ref().map(|s| s.steps).unwrap());
    let rho = outcome.gain.rho().expect("rho reported");
    assert!((rho - boundwatch_study::numerical::PAPER_RHO).abs() < 2e-3, "rho = {rho}");
}
