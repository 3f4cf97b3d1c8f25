"""Monitor the adaptive cruise control from Python.

Loads examples/acc.toml, designs the observer gain, simulates a closed-loop log (the lead
brakes and accelerates; sensor noise at the edges of its bounds; a sensor fault on the lead's
position from t = 20 s), runs the observer over the whole log in one call and reports the
sound gap bounds, the alerts and the fault detection. Plots the bounds with matplotlib when it
is installed (skipped otherwise).

    python examples/python/monitor_acc.py [--out DIR]
"""

import argparse
import pathlib
import time

import numpy as np

import boundwatch as bw

EXAMPLES = pathlib.Path(__file__).resolve().parents[1]


def lead_command(t):
    """The lead's acceleration command (m/s²): cruise, brake hard, recover, cruise."""
    if 8.0 <= t < 11.0:
        return -3.0
    if 14.0 <= t < 17.0:
        return 1.5
    return 0.0


def simulate_log(system, seconds=30.0, seed=0, fault=None):
    """A closed-loop log: true states (T × n) and measurements (T × p).

    The plant is the system's own model (System.next_state), the lead's command stays in its
    bounds d, the sensor noise is drawn at the vertices of its bounds v. `fault` is
    (channel, magnitude, onset in s): a constant offset on that sensor from the onset on.
    """
    rng = np.random.default_rng(seed)
    b = system.bounds
    steps = int(round(seconds / system.ts))
    x = np.array([50.0, 20.0, 0.0, 10.0, 20.0, 0.0])
    truth, measured = np.empty((steps, system.n)), np.empty((steps, system.p))
    for k in range(steps):
        t = k * system.ts
        v = np.where(rng.random(system.p) < 0.5, b["v"][0], b["v"][1])
        y = system.C @ x + v
        truth[k] = x
        measured[k] = y
        if fault is not None and t >= fault[2]:
            measured[k, fault[0]] += fault[1]
        d = np.clip([lead_command(t)], b["d"][0], b["d"][1])
        # the controller reads the measurement the plant really produced (before the fault)
        x = system.next_state(x, y, d=d)
    return truth, measured


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="boundwatch-python", help="folder for the figure")
    args = parser.parse_args()

    system = bw.System.load(EXAMPLES / "acc.toml")
    gain = system.design()
    print(f"{system.name}: n={system.n}, p={system.p}, rho={gain.rho:.5f}, "
          f"spectral radius {gain.spectral_radius:.3g}")

    truth, measured = simulate_log(system, fault=(0, 0.1, 20.0))
    start = time.perf_counter()
    run = bw.Observer(system, gain).run(measured)  # the whole log, one call
    elapsed = time.perf_counter() - start
    T = len(run)
    t = np.arange(T) * system.ts
    print(f"observer over {T} samples in {elapsed * 1e3:.2f} ms")

    before = t < 20.0
    inside = (run.x_lower <= truth) & (truth <= run.x_upper)
    print(f"containment before the fault: {inside[before].all()} "
          f"({np.count_nonzero(~inside[before])} violations)")
    gap_lower = run.x_lower[:, 0] - run.x_upper[:, 3]  # p_l − p_e ≥ this, soundly
    gap_pred_lower = run.x_pred_lower[:, 0] - run.x_pred_upper[:, 3]
    print(f"smallest certain gap: {gap_lower.min():.2f} m, smallest predicted: {gap_pred_lower.min():.2f} m")
    flagged = np.flatnonzero(run.faults[:, 0])
    if flagged.size:
        print(f"fault on {system.output_names[0]} detected at t = {t[flagged[0]]:.2f} s (onset 20.00 s)")
    else:
        print(f"fault on {system.output_names[0]} not detected")
    assert inside[before].all(), "an interval missed the truth: the assumptions must have failed"

    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: skipping the plot")
        return
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(3, 2, figsize=(10, 8), sharex=True)
    for i, ax in enumerate(axes.flat):
        ax.fill_between(t, run.x_lower[:, i], run.x_upper[:, i], color="tab:blue", alpha=0.3, label="bounds")
        ax.plot(t, truth[:, i], color="black", linewidth=0.8, label="truth")
        ax.set_title(system.state_names[i])
    axes[0, 0].legend()
    axes[-1, 0].set_xlabel("t (s)")
    axes[-1, 1].set_xlabel("t (s)")
    fig.tight_layout()
    fig.savefig(out / "acc_bounds.png", dpi=100)
    print(f"wrote {out / 'acc_bounds.png'}")


if __name__ == "__main__":
    main()
