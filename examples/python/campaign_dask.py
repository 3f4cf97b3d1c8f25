"""A containment campaign on a dask.distributed cluster: shard i of N on any worker, summed.

The campaign is the CLI's `boundwatch campaign FILE`: random closed-loop runs with the
disturbances, the noise and the initial state at the vertices of their boxes, on a face or
uniform, the truth checked against the observer's interval at every step. Run r depends only
on (system, gain, seed, r, steps), so `bw.campaign(..., shard=(i, N))` on any machine computes
exactly the runs of `boundwatch campaign FILE --shard i/N`, and the N shards add up to the
whole campaign.

The system and the gain are designed here and sent to the workers pickled (the system as its
TOML text with the network embedded, the gain verified again when a worker unpickles it), so
the workers need no files, only the same boundwatch wheel.

    python examples/python/campaign_dask.py [FILE] [--runs R] [--steps S] [--seed K]
        [--shards N] [--workers W] [--scheduler ADDRESS] [--json]

Without --scheduler it starts a LocalCluster of W worker processes on this machine; with
--scheduler tcp://HOST:8786 it uses that cluster (see the package README for a cluster of
several machines).
"""

import argparse
import json
import pathlib
import sys
import time

import boundwatch as bw

EXAMPLES = pathlib.Path(__file__).resolve().parents[1]


def run_shard(system, gain, runs, steps, seed, shard, shards):
    """Shard `shard` of `shards` of the campaign, on whichever worker dask picks (one core)."""
    return bw.campaign(system, runs=runs, steps=steps, seed=seed, shard=(shard, shards), gain=gain)


def add_up(summaries):
    """The summary of disjoint shards: counts add up, the worst margin is the smallest (None,
    the JSON of +inf, for a shard without runs)."""
    total = {"runs": 0, "steps": 0, "violations": 0, "false_alarms": 0, "worst_margin": None}
    for s in summaries:
        if set(s) != set(total):
            raise ValueError(f"unexpected summary keys {sorted(s)}")
        for key in ["runs", "steps", "violations", "false_alarms"]:
            total[key] += s[key]
        margins = [m for m in (total["worst_margin"], s["worst_margin"]) if m is not None]
        total["worst_margin"] = min(margins) if margins else None
    return total


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("file", nargs="?", default=str(EXAMPLES / "acc.toml"), help="system file (TOML)")
    parser.add_argument("--runs", type=int, default=1000)
    parser.add_argument("--steps", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--shards", type=int, default=8, help="number of shards N (tasks)")
    parser.add_argument("--workers", type=int, default=2, help="LocalCluster worker processes")
    parser.add_argument("--scheduler", help="address of a running dask scheduler (tcp://HOST:8786)")
    parser.add_argument("--json", action="store_true", help="print the summed summary as JSON")
    args = parser.parse_args()
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        sys.exit('this example needs dask.distributed: pip install "dask[distributed]"')

    system = bw.System.load(args.file)
    gain = system.design()
    if args.scheduler:
        cluster, client = None, Client(args.scheduler)
    else:
        # loopback only, no dashboard: a cluster private to this run
        cluster = LocalCluster(
            n_workers=args.workers, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
        )
        client = Client(cluster)
    try:
        start = time.perf_counter()
        # the system and the gain travel once to every worker, then each task refers to them
        shared_system, shared_gain = client.scatter([system, gain], broadcast=True)
        futures = [
            client.submit(
                run_shard, shared_system, shared_gain, args.runs, args.steps, args.seed, i, args.shards, pure=False
            )
            for i in range(args.shards)
        ]
        summaries = client.gather(futures)
        seconds = time.perf_counter() - start
        workers = len(client.scheduler_info()["workers"])
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    total = add_up(summaries)
    if args.json:
        print(json.dumps({"total": total, "shards": summaries}))
    else:
        print(f"containment campaign: {args.file}, {args.shards} shards on {workers} dask workers")
        print(f"{total['runs']} runs, {total['steps']} steps in {seconds:.1f} s")
        print(f"violations: {total['violations']}   false alarms: {total['false_alarms']}")
        margin = "none (no runs)" if total["worst_margin"] is None else f"{total['worst_margin']:.3e}"
        print(f"worst margin of the truth inside its interval: {margin}")
    sys.exit(0 if total["violations"] == 0 and total["false_alarms"] == 0 else 1)


if __name__ == "__main__":
    main()
