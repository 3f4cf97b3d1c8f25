"""A validation campaign sharded across processes with the standard library.

`validate_scenario` is a plain function of one scenario (picklable in, picklable out), so any
executor maps it: `concurrent.futures.ProcessPoolExecutor` here, `multiprocessing.Pool.map`, or
a cluster engine (campaign_dask.py runs the CLI's containment campaign on dask.distributed).
boundwatch adds no distribution layer of its own: a `System`
pickles as its TOML text with the network embedded, so workers need no shared files, and each
scenario builds its own observer (observers hold state; they are not shared).

    python examples/python/campaign.py [--workers N]
"""

import argparse
import os
import pathlib
import sys
from concurrent.futures import ProcessPoolExecutor

import numpy as np

import boundwatch as bw

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from monitor_acc import simulate_log  # noqa: E402

EXAMPLES = pathlib.Path(__file__).resolve().parents[1]


def scenarios(system, seeds=range(4), magnitudes=(0.0, 0.05, 0.5)):
    """Every (seed, fault on p_l of the given size from t = 10 s) combination."""
    return [
        {"system": system, "seed": seed, "fault": (0, m, 10.0) if m else None, "seconds": 20.0}
        for seed in seeds
        for m in magnitudes
    ]


def validate_scenario(scenario):
    """Simulates one scenario, runs the observer over it and summarises: containment
    violations before any fault (0 when sound), false alarms, and when the fault was flagged."""
    system = scenario["system"]
    gain = system.design()
    truth, measured = simulate_log(system, scenario["seconds"], scenario["seed"], scenario["fault"])
    run = bw.Observer(system, gain).run(measured)
    t = np.arange(len(run)) * system.ts
    onset = scenario["fault"][2] if scenario["fault"] else np.inf
    before = t < onset
    outside = (run.x_lower > truth) | (truth > run.x_upper)
    flagged = np.flatnonzero(run.faults.any(axis=1))
    return {
        "seed": scenario["seed"],
        "fault": scenario["fault"],
        "violations": int(np.count_nonzero(outside[before])),
        "false_alarms": int(np.count_nonzero(run.faults[before])),
        "detected_at": float(t[flagged[0]]) if flagged.size else None,
        "mean_width": float((run.x_upper - run.x_lower).mean()),
    }


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=os.cpu_count())
    args = parser.parse_args()
    system = bw.System.load(EXAMPLES / "acc.toml")
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        results = list(pool.map(validate_scenario, scenarios(system)))
    for r in results:
        print(r)
    assert all(r["violations"] == 0 and r["false_alarms"] == 0 for r in results)


if __name__ == "__main__":
    main()
