//! `campaign`: the containment campaign of `boundwatch campaign FILE` (random closed-loop runs
//! with disturbances, noise and initial states at the vertices of their boxes, on a face or
//! uniform), the whole campaign or one shard of it, with the GIL released.
//!
//! Run r is a pure function of (system, gain, seed, r, steps), so shards computed anywhere —
//! threads, processes, the machines of a cluster — add up to the whole campaign, and each
//! shard equals the CLI's `--shard i/N` run of the same file.

use crate::error::{invalid, IntoPyResult};
use crate::system::{Gain, System};
use boundwatch::design;
use boundwatch::scenario::campaign::{shard_runs, ContainmentRunner, ContainmentSummary};
use pyo3::prelude::*;

/// Runs the containment campaign of `system` — all `runs` runs, or with `shard=(i, N)` the
/// runs i, i + N, … — of `steps` steps each, seeded `seed`, with `gain` (default: designed
/// with the file's `[design]`, as the CLI does). Returns the CLI's JSON summary as a dict:
/// `{"runs", "steps", "violations", "false_alarms", "worst_margin"}` (violations and false
/// alarms must be 0; `worst_margin` is None for no runs). Runs on one core without the GIL.
#[pyfunction]
#[pyo3(signature = (system, runs = 10_000, steps = 1000, seed = 1, shard = None, gain = None))]
pub fn campaign<'py>(
    py: Python<'py>,
    system: &System,
    runs: u64,
    steps: u64,
    seed: u64,
    shard: Option<(u64, u64)>,
    gain: Option<&Gain>,
) -> PyResult<Bound<'py, PyAny>> {
    let (shard, shards) = shard.unwrap_or((0, 1));
    if shards == 0 || shard >= shards {
        return Err(invalid("shard", format!("needs (i, N) with 0 ≤ i < N, got ({shard}, {shards})")));
    }
    let spec = system.spec.clone();
    let given = gain.map(|g| g.gain.clone());
    let summary = py
        .detach(|| {
            let designed;
            let gain = match &given {
                Some(g) => g.as_ref(),
                None => {
                    designed = design::design(&spec.model, &spec.design)?;
                    &designed
                }
            };
            let mut runner = ContainmentRunner::new(&spec.model, gain, spec.options)?;
            let mut total = ContainmentSummary::default();
            for index in shard_runs(runs, shard, shards)? {
                total = total.merge(&runner.run(seed, index, steps)?);
            }
            Ok::<_, boundwatch::Error>(total)
        })
        .py()?;
    // the CLI's own serialisation, so both carry the same keys and float bits
    let text = serde_json::to_string(&summary).map_err(|e| invalid("campaign", e.to_string()))?;
    py.import("json")?.call_method1("loads", (text,))
}
