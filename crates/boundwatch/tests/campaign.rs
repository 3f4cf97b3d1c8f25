//! The campaign runners: containment on the ACC and on random systems (0 violations, 0 false
//! alarms), sharding that partitions the runs, and samples that reach the vertices.

#![allow(clippy::needless_range_loop)]

use boundwatch::config::SystemFile;
use boundwatch::scenario::campaign::{
    random_system, run_seed, shard_runs, ContainmentRunner, ContainmentSummary, Sampling,
};
use boundwatch::scenario::Rng;

#[test]
fn acc_containment_runs_are_sound_and_reproducible() {
    let spec = SystemFile::load("../../examples/acc.toml".as_ref(), None).unwrap();
    let gain = boundwatch::design::design(&spec.model, &spec.design).unwrap();
    let mut runner = ContainmentRunner::new(&spec.model, &gain, spec.options).unwrap();
    let mut total = ContainmentSummary::default();
    for index in 0..6 {
        let out = runner.run(9, index, 2000).unwrap();
        assert_eq!(out.violations, 0, "run {index}: {out:?}");
        assert_eq!(out.false_alarms, 0, "run {index}: {out:?}");
        total = total.merge(&out);
    }
    assert_eq!((total.runs, total.steps), (6, 12_000));
    assert!(total.worst_margin >= 0.0 && total.worst_margin < 1e-2, "{}", total.worst_margin);
    // a run is a function of (seed, index) alone
    let again = runner.run(9, 4, 2000).unwrap();
    let fresh = ContainmentRunner::new(&spec.model, &gain, spec.options).unwrap().run(9, 4, 2000).unwrap();
    assert_eq!(again, fresh);
}

#[test]
fn random_system_containment() {
    for (n, p, seed) in [(2, 1, 1), (4, 2, 2), (6, 6, 3), (12, 5, 4)] {
        let (model, gain) = random_system(n, p, seed).unwrap();
        let mut runner = ContainmentRunner::new(&model, &gain, Default::default()).unwrap();
        for index in 0..3 {
            let out = runner.run(seed, index, 500).unwrap();
            assert_eq!((out.violations, out.false_alarms), (0, 0), "n = {n}, p = {p}, run {index}: {out:?}");
        }
    }
    assert!(random_system(3, 4, 1).is_err());
    assert!(random_system(0, 0, 1).is_err());
}

#[test]
fn shards_partition_the_runs() {
    let mut all: Vec<u64> = (0..3).flat_map(|i| shard_runs(100, i, 3).unwrap()).collect();
    all.sort();
    assert_eq!(all, (0..100).collect::<Vec<_>>());
    assert!(shard_runs(10, 3, 3).is_err());
    assert!(shard_runs(10, 0, 0).is_err());
    assert_ne!(run_seed(1, 0), run_seed(1, 1));
}

#[test]
fn vertex_samples_sit_at_the_bounds() {
    let mut rng = Rng::new(3);
    let (lo, hi) = ([-1.0, 0.0, 5.0], [1.0, 2.0, 5.0]);
    let mut out = [0.0; 3];
    for _ in 0..100 {
        Sampling::Vertex.sample(&mut rng, &lo, &hi, &mut out);
        for i in 0..3 {
            let w = hi[i] - lo[i];
            assert!(out[i] >= lo[i] && out[i] <= hi[i]);
            assert!(out[i] - lo[i] <= 1e-4 * w + 1e-15 || hi[i] - out[i] <= 1e-4 * w + 1e-15);
        }
        Sampling::Face.sample(&mut rng, &lo, &hi, &mut out);
        assert!((0..3).all(|i| out[i] >= lo[i] && out[i] <= hi[i]));
    }
    assert_eq!(Sampling::of_run(0), Sampling::Vertex);
    assert_eq!(Sampling::of_run(2), Sampling::Uniform);
}
