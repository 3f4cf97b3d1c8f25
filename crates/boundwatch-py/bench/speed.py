"""Speed of the Python package on the ACC: `Observer.run` over 10⁶ samples and the per-call
overhead of `Observer.step`.

    python crates/boundwatch-py/bench/speed.py [--steps 1000000] [--save Y.f64]

The log is a consistent closed-loop simulation (examples/python/monitor_acc.py's), cached in
target/; `--save` also writes it as raw little-endian float64 (T × 6, row-major) so that a Rust
loop can time the same steps.
"""

import argparse
import pathlib
import sys
import time

import numpy as np

import boundwatch as bw

ROOT = pathlib.Path(__file__).resolve().parents[3]
sys.path.insert(0, str(ROOT / "examples" / "python"))
from monitor_acc import simulate_log  # noqa: E402


def best(f, repeat):
    """The smallest CPU time of `repeat` calls (CPU time, not wall time: on a shared machine
    the wall clock also counts the time other processes held the core)."""
    times = []
    for _ in range(repeat):
        start = time.process_time()
        f()
        times.append(time.process_time() - start)
    return min(times)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--steps", type=int, default=1_000_000)
    parser.add_argument("--save", type=pathlib.Path)
    args = parser.parse_args()
    system = bw.System.load(ROOT / "examples" / "acc.toml")
    gain = system.design()
    cache = ROOT / "target" / f"acc_log_{args.steps}.npy"
    if cache.exists():
        measured = np.load(cache)
    else:
        _, measured = simulate_log(system, seconds=args.steps * system.ts, seed=0)
        cache.parent.mkdir(exist_ok=True)
        np.save(cache, measured)
    if args.save:
        measured.astype("<f8").tofile(args.save)

    observer = bw.Observer(system, gain)

    def run():
        observer.reset()
        observer.run(measured)

    t_run = best(run, 3)
    print(f"Observer.run, {len(measured)} steps: {t_run:.3f} s CPU ({t_run / len(measured) * 1e9:.0f} ns/step)")

    calls = min(len(measured), 100_000)
    rows = [measured[k] for k in range(calls)]

    def steps():
        observer.reset()
        for y in rows:
            observer.step(y)

    t_step = best(steps, 3) / calls
    t_inner = t_run / len(measured)
    print(f"Observer.step: {t_step * 1e6:.2f} µs per call, of which Python-call overhead "
          f"≈ {(t_step - t_inner) * 1e6:.2f} µs (step minus run's per-step time)")
    s = observer.step(rows[0])
    t_field = best(lambda: [s.x_lower for _ in range(100_000)], 3) / 100_000
    print(f"reading one Step field (a new numpy array): {t_field * 1e6:.2f} µs")


if __name__ == "__main__":
    main()
