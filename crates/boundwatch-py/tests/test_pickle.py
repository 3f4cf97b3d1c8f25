"""Every object a user may send to another process pickles, and the copy is as trustworthy as the
original: a gain is verified again on unpickling, an observer continues bit for bit, results keep
their bits; a Runtime refuses with a TypeError saying what to send instead."""

import json
import multiprocessing
import pickle
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest

import boundwatch as bw
from conftest import EXAMPLES, acc_log, float_bits


def same_bits(a, b):
    return np.array_equal(float_bits(a), float_bits(b))


def designed_alike(a, b):
    """Two certificates of the same design (the solver's wall time aside)."""
    strip = lambda c: {**c, "solve": {k: v for k, v in c["solve"].items() if k != "solve_seconds"}}
    return strip(a.certificate) == strip(b.certificate)


def round_trip(obj):
    return pickle.loads(pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL))


def run_fields_equal(a, b):
    return all(
        same_bits(getattr(a, f), getattr(b, f)) if f != "faults" else np.array_equal(a.faults, b.faults)
        for f in bw.Run._fields
    )


@pytest.fixture(scope="module")
def log(acc):
    system, _ = acc
    return acc_log(system, 300, seed=11)


def test_system_round_trip_keeps_the_model(acc):
    system, gain = acc
    copy = round_trip(system)
    assert repr(copy) == repr(system)
    for name in ["A", "B", "C", "E"]:
        assert same_bits(getattr(copy, name), getattr(system, name))
    assert designed_alike(copy.design(), gain)


def test_gain_round_trip_is_verified_again_and_identical(acc, log):
    system, gain = acc
    copy = round_trip(gain)
    assert copy.certificate == gain.certificate
    assert repr(copy) == repr(gain)
    assert same_bits(copy.matrix, gain.matrix) and same_bits(copy.ao, gain.ao)
    assert copy.rho == gain.rho and copy.rho is not None
    # the system travels with the gain; pickled together they stay one object
    assert repr(copy.system) == repr(system)
    s2, g2 = round_trip((system, gain))
    assert g2.system is s2
    _, measured = log
    assert run_fields_equal(bw.Observer(s2, g2).run(measured), bw.Observer(system, gain).run(measured))


def test_a_verified_fixed_gain_round_trips(numerical):
    system, gain = numerical
    fixed = bw.Gain.verify(system, gain.matrix)
    copy = round_trip(fixed)
    assert copy.rho is None and copy.certificate == fixed.certificate


def tampered(gain, change):
    rebuild, (system, certificate) = gain.__reduce__()
    report = json.loads(certificate)
    change(report)
    return rebuild, system, json.dumps(report)


def test_an_unpickled_gain_that_does_not_verify_is_refused(acc):
    _, gain = acc

    def negative_ao(report):
        # a large entry of L makes A − L C negative: the verification of the copy rejects it
        report["gain"][0][0] = 1.0e3

    rebuild, system, text = tampered(gain, negative_ao)
    with pytest.raises(bw.DesignError):
        rebuild(system, text)


def test_an_unpickled_gain_claims_only_what_verification_shows(acc):
    _, gain = acc

    def forged_radius(report):
        # derived fields are recomputed, never read from the pickle
        report["spectral_radius"] = 0.0

    rebuild, system, text = tampered(gain, forged_radius)
    copy = rebuild(system, text)
    assert copy.spectral_radius == gain.spectral_radius
    assert same_bits(copy.ao, gain.ao)

    def forged_ao(report):
        report["ao"] = [[0.0] * len(row) for row in report["ao"]]

    # an A − L C that is not the one recomputed from L is refused, not carried over
    rebuild, system, text = tampered(gain, forged_ao)
    with pytest.raises(bw.InputError, match=r"gain\.ao"):
        rebuild(system, text)


def test_a_malformed_gain_pickle_names_the_problem(acc):
    system, gain = acc
    rebuild, _ = gain.__reduce__()
    with pytest.raises(bw.InputError, match="pickled gain"):
        rebuild(system, "{not json")
    rebuild, system, text = tampered(gain, lambda r: r["gain"].pop())
    with pytest.raises(bw.InputError, match="6×6"):
        rebuild(system, text)


def test_observer_continues_bit_for_bit(acc, log):
    system, gain = acc
    _, measured = log
    original = bw.Observer(system, gain)
    original.run(measured[:100])
    copy = round_trip(original)
    assert copy.steps == original.steps == 100
    assert all(same_bits(a, b) for a, b in zip(copy.state, original.state))
    assert repr(copy) == repr(original)
    assert run_fields_equal(copy.run(measured[100:]), original.run(measured[100:]))
    # refine travels too
    refined = round_trip(bw.Observer(system, gain, refine=True))
    assert "refine=True" in repr(refined)


def test_an_observer_pickle_with_a_bad_state_is_refused(acc):
    system, gain = acc
    rebuild, args = bw.Observer(system, gain).__reduce__()
    system, gain, refine, lower, upper, steps = args
    with pytest.raises(bw.InputError, match="state"):
        rebuild(system, gain, refine, upper + 1.0, lower, steps)
    with pytest.raises(bw.InputError, match="state lower"):
        rebuild(system, gain, refine, lower[:-1], upper, steps)


def test_results_keep_their_bits(acc, log):
    system, gain = acc
    _, measured = log
    step = bw.Observer(system, gain).step(measured[0])
    copy = round_trip(step)
    assert all(same_bits(getattr(copy, f), getattr(step, f)) for f in bw.Step._fields if f != "faults")
    assert np.array_equal(copy.faults, step.faults) and repr(copy) == repr(step)
    run = bw.Observer(system, gain).run(measured)
    assert run_fields_equal(round_trip(run), run) and len(round_trip(run)) == len(run)
    sim = bw.System.load(EXAMPLES / "numerical.toml").simulate(steps=50)
    sim2 = round_trip(sim)
    for name in ["time", "truth", "measured", "lower", "upper", "open_lower", "open_upper"]:
        assert same_bits(getattr(sim2, name), getattr(sim, name))
    assert (sim2.violations, sim2.mean_width, sim2.mean_width_ratio) == (
        sim.violations,
        sim.mean_width,
        sim.mean_width_ratio,
    )
    monitor = round_trip(bw.Monitor(system))
    assert monitor.constraint_names == system.constraint_names
    assert monitor.evaluate(step) == bw.Monitor(system).evaluate(step)


def test_result_pickles_are_checked(acc, log):
    system, gain = acc
    _, measured = log
    run = bw.Observer(system, gain).run(measured[:5])
    rebuild, arrays = run.__reduce__()
    with pytest.raises(bw.InputError, match="x_upper"):
        rebuild(arrays[0], arrays[1][:3], *arrays[2:])
    with pytest.raises(bw.InputError, match="faults"):
        rebuild(*arrays[:8], arrays[8].astype(float))
    step = bw.Observer(system, gain).step(measured[0])
    rebuild, (n, p, values, faults) = step.__reduce__()
    with pytest.raises(bw.InputError, match="values"):
        rebuild(n, p, values[:-1], faults)
    bad = values.copy()
    bad[0], bad[n] = 1.0, -1.0  # x_lower > x_upper
    with pytest.raises(bw.InputError):
        rebuild(n, p, bad, faults)


def test_runtime_refuses_to_pickle_and_says_what_to_send(acc):
    system, gain = acc
    with pytest.raises(TypeError, match="send the System and the Gain"):
        pickle.dumps(bw.Runtime(system, gain))


def observe_in_worker(system, gain, measured):
    """Runs in a fresh process: everything arrives pickled and goes back pickled."""
    observer = bw.Observer(system, gain)
    first = observer.run(measured[:150])
    step = bw.Observer(system, gain).step(measured[0])
    return system, gain, observer, first, step, bw.Monitor(system), system.simulate(steps=20), system.network


def test_objects_travel_to_a_spawned_process_and_back(acc, log):
    system, gain = acc
    _, measured = log
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=1, mp_context=context) as pool:
        back = pool.submit(observe_in_worker, system, gain, measured).result()
    s2, g2, observer, first, step, monitor, sim, network = back
    assert g2.certificate == gain.certificate and repr(s2) == repr(system)
    local = bw.Observer(system, gain)
    assert run_fields_equal(first, local.run(measured[:150]))
    # the observer came back mid-stream and continues exactly like the local one
    assert run_fields_equal(observer.run(measured[150:]), local.run(measured[150:]))
    local_step = bw.Observer(system, gain).step(measured[0])
    assert all(same_bits(getattr(step, f), getattr(local_step, f)) for f in bw.Step._fields if f != "faults")
    assert monitor.constraint_names == system.constraint_names
    assert monitor.evaluate(step) == bw.Monitor(system).evaluate(local_step)
    assert sim.violations == 0 and sim.truth.shape == (20, system.n)
    assert network.to_json() == system.network.to_json()
