"""The observer from Python: run equals repeated step, soundness over random closed loops with
disturbances at the vertices of their boxes, array handling (strides, dtypes, shapes)."""

import numpy as np
import pytest

import boundwatch as bw
from conftest import acc_log, float_bits

FIELDS = ["x_lower", "x_upper", "x_pred_lower", "x_pred_upper", "y_pred_lower", "y_pred_upper", "y_lower", "y_upper"]


def assert_run_equals_steps(run, steps):
    for key in FIELDS:
        stacked = np.array([getattr(s, key) for s in steps])
        assert np.array_equal(float_bits(getattr(run, key)), float_bits(stacked)), key
    assert np.array_equal(run.faults, np.array([s.faults for s in steps]))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_run_equals_repeated_step_acc(acc, seed):
    system, gain = acc
    _, measured = acc_log(system, 250, seed)
    # inject a sensor fault so that fault flags are exercised too
    measured[120:140, 0] += 0.5
    u = np.array([30.0, 1.4])
    stepper = bw.Observer(system, gain)
    steps = [stepper.step(y, u) for y in measured]
    run = bw.Observer(system, gain).run(measured, u)
    assert_run_equals_steps(run, steps)
    assert len(run) == 250 and run.x_lower.shape == (250, 6) and run.y_pred_lower.shape == (250, 6)
    assert run.faults[120:140, 0].any() and not run.faults[:120].any()
    assert stepper.steps == 250


def test_run_equals_step_with_input_boxes_per_row(numerical):
    system, gain = numerical
    sim = system.simulate(200)
    rng = np.random.default_rng(5)
    u_lo = rng.uniform(-10.0, 0.0, size=(200, 1))
    u_hi = u_lo + rng.uniform(0.0, 10.0, size=(200, 1))
    stepper = bw.Observer(system, gain)
    steps = [stepper.step(y, lo, hi) for y, lo, hi in zip(sim.measured, u_lo, u_hi)]
    assert_run_equals_steps(bw.Observer(system, gain).run(sim.measured, u_lo, u_hi), steps)


def test_run_continues_from_the_observer_state(numerical):
    system, gain = numerical
    measured = system.simulate(100).measured
    whole = bw.Observer(system, gain).run(measured)
    split = bw.Observer(system, gain)
    first, second = split.run(measured[:60]), split.run(measured[60:])
    assert np.array_equal(np.vstack([first.x_lower, second.x_lower]), whole.x_lower)
    split.reset()
    assert split.steps == 0
    assert np.array_equal(split.run(measured).x_upper, whole.x_upper)


@pytest.mark.parametrize("seed", range(6))
def test_soundness_acc_disturbances_at_vertices(acc, seed):
    system, gain = acc
    truth, measured = acc_log(system, 1500, seed)
    for refine in (False, True):
        run = bw.Observer(system, gain, refine=refine).run(measured)
        assert (run.x_lower <= truth).all() and (truth <= run.x_upper).all()
        assert (run.x_pred_lower[:-1] <= truth[1:]).all() and (truth[1:] <= run.x_pred_upper[:-1]).all()
        assert not run.faults.any()  # no false alarm under the assumptions
    # bounded widths: the designed gain keeps the interval tight
    assert (run.x_upper - run.x_lower)[-100:].max() < 1.0


@pytest.mark.parametrize("seed", range(4))
def test_soundness_numerical_random_initial_state(numerical, seed):
    system, gain = numerical
    rng = np.random.default_rng(seed)
    b = system.bounds
    x = rng.choice([0, 1], size=2) * (b["x0"][1] - b["x0"][0]) + b["x0"][0]  # a vertex of x0
    truth, measured, inputs = [], [], []
    for t in range(800):
        v = np.where(rng.random(2) < 0.5, b["v"][0], b["v"][1])
        u = rng.uniform(b["u"][0], b["u"][1])
        w = np.where(rng.random(2) < 0.5, b["w"][0], b["w"][1])
        y = system.C @ x + v
        truth.append(x)
        measured.append(y)
        inputs.append(u)
        x = system.next_state(x, y, u, w=w)
    truth, measured, inputs = map(np.array, (truth, measured, inputs))
    for u_lo, u_hi in [(None, None), (inputs, inputs)]:
        run = bw.Observer(system, gain).run(measured, u_lo, u_hi)
        assert (run.x_lower <= truth).all() and (truth <= run.x_upper).all()


def test_non_contiguous_inputs_give_the_same_numbers(acc):
    system, gain = acc
    _, measured = acc_log(system, 80, 9)
    reference = bw.Observer(system, gain).run(measured)
    wide = np.zeros((80, 12))
    wide[:, ::2] = measured
    for view in [wide[:, ::2], np.asfortranarray(measured), measured.T.copy().T]:
        assert not view.flags.c_contiguous or view is measured
        run = bw.Observer(system, gain).run(view)
        assert np.array_equal(run.x_lower, reference.x_lower) and np.array_equal(run.x_upper, reference.x_upper)
    stepped = bw.Observer(system, gain).step(wide[0, ::2])
    assert np.array_equal(stepped.x_lower, reference.x_lower[0])
    # lists work too
    listed = bw.Observer(system, gain).step(measured[0].tolist(), [30.0, 1.4])
    assert np.array_equal(listed.x_upper, reference.x_upper[0])


def test_wrong_shapes_and_dtypes_are_rejected_clearly(acc):
    system, gain = acc
    observer = bw.Observer(system, gain)
    with pytest.raises(bw.InputError, match=r"Y: expected shape \(T, 6\), got \(10, 5\)"):
        observer.run(np.zeros((10, 5)))
    with pytest.raises(bw.InputError, match=r"Y: expected shape \(T, 6\), got \(6,\)"):
        observer.run(np.zeros(6))
    with pytest.raises(bw.InputError, match=r"y: expected shape \(6,\), got \(2, 3\)"):
        observer.step(np.zeros((2, 3)))
    with pytest.raises(bw.InputError, match=r"U_lower: expected shape \(10, 2\) or \(2,\), got \(9, 2\)"):
        observer.run(np.zeros((10, 6)), np.zeros((9, 2)))
    with pytest.raises(TypeError, match=r"Y: expected a float64 array, got dtype int64"):
        observer.run(np.zeros((10, 6), dtype=np.int64))
    with pytest.raises(TypeError, match=r"y: expected a float64 array, got dtype float32"):
        observer.step(np.zeros(6, dtype=np.float32))
    with pytest.raises(bw.InputError, match=r"Y: is not an array of numbers"):
        observer.run([["a"] * 6])
    with pytest.raises(bw.InputError, match=r"u_upper: given without u_lower"):
        observer.step(np.zeros(6), u_upper=np.zeros(2))
    assert observer.steps == 0  # nothing was applied


def test_bad_values_name_the_row_and_leave_earlier_steps(acc):
    system, gain = acc
    _, measured = acc_log(system, 20, 4)
    measured[7, 3] = np.nan
    observer = bw.Observer(system, gain)
    with pytest.raises(bw.InputError, match=r"row 7: y\[3\]: must be finite") as info:
        observer.run(measured)
    assert info.value.at == "row 7: y[3]" and "finite" in info.value.problem
    assert observer.steps == 7
    with pytest.raises(ValueError, match=r"u\[0\]: lower bound 2 exceeds upper bound 1"):
        observer.step(measured[0], [2.0, 1.4], [1.0, 1.4])
    assert observer.steps == 7


def test_step_fields_and_state(acc):
    system, gain = acc
    observer = bw.Observer(system, gain)
    lo, hi = observer.state
    assert np.array_equal(lo, system.bounds["x0"][0]) and np.array_equal(hi, system.bounds["x0"][1])
    step = observer.step(np.array([50.0, 20.0, 0.0, 10.0, 20.0, 0.0]))
    assert step._fields == tuple(FIELDS + ["faults"])
    d = step._asdict()
    assert list(d) == list(step._fields)
    assert step.faults.dtype == np.bool_ and step.x_lower.dtype == np.float64
    assert (step.x_lower <= step.x_upper).all() and (step.x_pred_lower <= step.x_pred_upper).all()
    missing = observer.step_without_measurement()
    assert not missing.faults.any() and (missing.x_pred_lower <= missing.x_pred_upper).all()
