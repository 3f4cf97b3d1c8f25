"""The package behaves like a native Python library: every class has an informative repr, and the
calls that take more than a few microseconds release the GIL (another thread keeps running
Python while one is inside them)."""

import threading
import time

import numpy as np
import pytest

import boundwatch as bw
from conftest import EXAMPLES, acc_log


def test_every_class_has_an_informative_repr(acc, numerical):
    system, gain = acc
    y = system.C @ np.array([50.0, 20.0, 0.0, 10.0, 20.0, 0.0])
    observer = bw.Observer(system, gain)
    step = observer.step(y)
    run = bw.Observer(system, gain).run(np.tile(y, (4, 1)))
    runtime = bw.Runtime(system, gain)
    runtime.update(0.0, y)
    sim = numerical[0].simulate(steps=10)
    expected = {
        system: ["System(", "n=6", "p=6", "ts=0.05", "network=", "design="],
        gain: ["Gain(6×6", "method=", "rho=", "spectral_radius="],
        system.network: ["Network(", "-", "activations="],
        observer: ["Observer(", "n=6", "rho=", "refine=", "steps=1"],
        step: ["Step(", "x_lower=", "faults="],
        run: ["Run(", "steps=4", "n=6", "p=6", "faults="],
        bw.Monitor(system): ["Monitor(", "constraints=", "outputs="],
        runtime: ["Runtime(", "n=6", "constraints=", "bank=", "shield=True", "samples=1"],
        sim: ["Simulation(", "steps=10", "n=2", "violations=0", "mean_width="],
    }
    classes = {type(obj) for obj in expected}
    public = {getattr(bw, name) for name in bw.__all__ if isinstance(getattr(bw, name), type)}
    # every class of the package is covered (the exceptions are Python's own)
    assert public - classes == {bw.InputError, bw.DesignError}
    for obj, parts in expected.items():
        text = repr(obj)
        assert type(obj).__repr__ is not object.__repr__
        assert all(part in text for part in parts), (text, parts)


def gaps_inside(call):
    """Runs `call` in a thread while this thread keeps executing Python; returns the call's
    duration and the longest stretch within it in which this thread made no progress."""
    window = {}
    done = threading.Event()

    def worker():
        window["start"] = time.perf_counter()
        call()
        window["end"] = time.perf_counter()
        done.set()

    stamps = []
    thread = threading.Thread(target=worker)
    thread.start()
    while not done.is_set():
        stamps.append(time.perf_counter())
    thread.join()
    start, end = window["start"], window["end"]
    inside = [start] + [s for s in stamps if start < s < end] + [end]
    return end - start, max(b - a for a, b in zip(inside, inside[1:]))


def assert_releases_gil(call, minimum=0.05):
    duration, gap = gaps_inside(call)
    assert duration > minimum, f"the call took {duration:.3f} s: too short to tell"
    # holding the GIL would stall this thread for the whole call
    assert gap < 0.5 * duration, f"no Python ran for {gap:.3f} s of a {duration:.3f} s call"


def test_the_measure_sees_a_call_that_holds_the_gil():
    # the builtin sum over a range runs in C without releasing the GIL; the same threshold as
    # assert_releases_gil's (a loaded machine may hand this thread a few switch intervals)
    duration, gap = gaps_inside(lambda: sum(range(10_000_000)))
    assert gap > 0.5 * duration, f"only {gap:.3f} s without Python in a {duration:.3f} s call"


def large_system(n):
    """A chain of n states (C = I) with a 2-8-1 tanh network reading two outputs: a design
    problem whose size makes the solver take a while."""
    rng = np.random.default_rng(5)
    a = np.diag(np.full(n, 0.5)) + np.diag(np.full(n - 1, 0.2), 1)
    rows = lambda m: "[" + ", ".join("[" + ", ".join(repr(float(v)) for v in r) + "]" for r in m) + "]"
    from conftest import onnx_model

    net = onnx_model([(rng.uniform(-1, 1, (8, 2)), np.zeros(8)), (rng.uniform(-1, 1, (1, 8)), np.zeros(1))])
    from_y = np.zeros((2, n))
    from_y[0, 0] = from_y[1, 1] = 1.0
    b = np.zeros((n, 1))
    b[-1, 0] = 0.01
    box = lambda r, k: f"{{ lower = {[-r] * k}, upper = {[r] * k} }}"
    text = f"""
[plant]
a = {rows(a)}
c = {rows(np.eye(n))}
ts = 0.1
b = {rows(b)}

[network]
source = "measurement"
from_y = {rows(from_y)}

[bounds]
x0 = {box(1.0, n)}
w = {box(0.01, n)}
v = {box(0.01, n)}
"""
    return bw.System.from_toml(text, network=net)


def test_design_releases_the_gil():
    system = large_system(25)
    assert_releases_gil(system.design)


def test_runtime_construction_releases_the_gil(acc):
    system, gain = acc  # [faults]: the bank designs its gains in the constructor
    assert_releases_gil(lambda: bw.Runtime(system, gain), minimum=0.02)


def test_batched_bounds_releases_the_gil(acc):
    net = acc[0].network
    rng = np.random.default_rng(1)
    centre = rng.uniform(-5, 5, (30_000, net.inputs))
    assert_releases_gil(lambda: bw.bounds(net, centre - 0.1, centre + 0.1))


def test_observer_run_releases_the_gil(acc):
    system, gain = acc
    _, measured = acc_log(system, 2000, seed=3)
    log = np.tile(measured, (100, 1))
    assert_releases_gil(lambda: bw.Observer(system, gain).run(log))


def test_simulate_releases_the_gil():
    system = bw.System.load(EXAMPLES / "numerical.toml")
    gain = system.design()
    assert_releases_gil(lambda: system.simulate(steps=50_000, gain=gain))


def test_campaign_releases_the_gil(acc):
    system, gain = acc
    assert_releases_gil(lambda: bw.campaign(system, runs=100, steps=1000, gain=gain))


@pytest.mark.parametrize("threads", [2])
def test_threads_run_campaign_shards_side_by_side(acc, threads):
    """Shards run in threads give the whole campaign (the GIL is no obstacle to threads)."""
    system, gain = acc
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(max_workers=threads) as pool:
        parts = list(pool.map(lambda i: bw.campaign(system, 40, 100, shard=(i, threads), gain=gain), range(threads)))
    whole = bw.campaign(system, 40, 100, gain=gain)
    assert sum(p["runs"] for p in parts) == whole["runs"] == 40
    assert sum(p["steps"] for p in parts) == whole["steps"]
    assert min(p["worst_margin"] for p in parts) == whole["worst_margin"]
