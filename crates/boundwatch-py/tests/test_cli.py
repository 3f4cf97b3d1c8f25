"""The Python package gives the numbers of the command line, bit for bit: design, simulation
and observer directly, the monitor's records through their directed decimal text (the safe
neighbour of each bound, which reads back exactly)."""

import csv
import math
import json
import subprocess
from decimal import Decimal

import numpy as np
import pytest

import boundwatch as bw
from conftest import EXAMPLES, acc_log, float_bits


def cli_json(cli, *args):
    out = subprocess.run([cli, *map(str, args)], check=True, capture_output=True, text=True).stdout
    return json.loads(out)


@pytest.mark.parametrize("name", ["numerical", "acc"])
def test_design_matches_cli(cli, name):
    system = bw.System.load(EXAMPLES / f"{name}.toml")
    gain = system.design()
    report = cli_json(cli, "design", EXAMPLES / f"{name}.toml", "--json")
    ours = gain.certificate
    # every key and float bit (shortest round-trip text), except the solver's wall-clock time
    for timed in (ours, report):
        timed.get("solve", {}).pop("solve_seconds", None)
    # the CLI adds its steady-width analysis beside the certificate
    assert "steady_width" in report
    report.pop("steady_width")
    assert ours == report
    assert np.array_equal(float_bits(gain.matrix), float_bits(np.array(report["gain"])))
    assert gain.rho == report["rho"] and gain.spectral_radius == report["spectral_radius"]
    assert gain.spectral_radius < 1.0


def test_numerical_simulation_matches_cli(cli, numerical, tmp_path):
    system, gain = numerical
    steps = 400
    subprocess.run(
        [cli, "simulate", EXAMPLES / "numerical.toml", "--steps", str(steps), "--out", tmp_path],
        check=True,
        capture_output=True,
    )
    with open(tmp_path / "simulation.csv") as f:
        rows = list(csv.reader(f))
    header, rows = rows[0], np.array([[float(v) for v in r] for r in rows[1:]])
    assert rows.shape == (steps, 1 + 5 * system.n)
    sim = system.simulate(steps)
    assert sim.violations == 0 and sim.open_violations == 0
    for i, name in enumerate(system.state_names):
        for key, series in [
            ("", sim.truth),
            ("_lower", sim.lower),
            ("_upper", sim.upper),
            ("_open_lower", sim.open_lower),
            ("_open_upper", sim.open_upper),
        ]:
            column = rows[:, header.index(name + key)]
            assert np.array_equal(float_bits(column), float_bits(series[:, i])), name + key
    # the observer over the simulated measurements is the simulation's observer, bit for bit
    run = bw.Observer(system, gain).run(sim.measured)
    assert np.array_equal(float_bits(run.x_lower), float_bits(sim.lower))
    assert np.array_equal(float_bits(run.x_upper), float_bits(sim.upper))


def directed_text(text, value, direction):
    """`text` is the monitor's text of `value` (docs of io/decimal.rs): an integer below 2⁵³
    exactly, any other float as the shortest text of its neighbour on the safe side — so the
    text reads back to exactly that float, and lies on the safe side of `value` as a decimal."""
    v = float(value)
    toward = -math.inf if direction == "down" else math.inf
    expected = v if v.is_integer() and abs(v) < 2**53 else math.nextafter(v, toward)
    safe = Decimal(text) <= Decimal(v) if direction == "down" else Decimal(text) >= Decimal(v)
    return safe and float(text) == expected


def test_acc_monitor_matches_cli(cli, acc, tmp_path):
    system, gain = acc
    steps = 300
    _, measured = acc_log(system, steps, seed=3)
    log = tmp_path / "log.csv"
    with open(log, "w") as f:
        f.write("t," + ",".join(system.output_names) + "\n")
        for k, y in enumerate(measured):
            # repr: the shortest text that reads back as the same float
            f.write(repr(k * system.ts) + "," + ",".join(repr(float(v)) for v in y) + "\n")
    out = subprocess.run(
        [cli, "monitor", EXAMPLES / "acc.toml", "--input", log], check=True, capture_output=True, text=True
    ).stdout
    records = [json.loads(line, parse_float=Decimal) for line in out.splitlines()]
    assert len(records) == steps and not any("error" in r for r in records)

    observer, monitor = bw.Observer(system, gain), bw.Monitor(system)
    run = bw.Observer(system, gain).run(measured)
    for k, record in enumerate(records):
        step = observer.step(measured[k])
        report = monitor.evaluate(step)
        for key in ["x_lower", "x_pred_lower", "y_pred_lower", "x_upper", "x_pred_upper", "y_pred_upper"]:
            ours = getattr(step, key)
            assert np.array_equal(float_bits(ours), float_bits(getattr(run, key)[k]))
            direction = "down" if key.endswith("lower") else "up"
            for text, value in zip(record[key], ours):
                assert directed_text(str(text), value, direction), (k, key, text, value)
        assert report["verdicts"] == record["verdicts"]
        assert report["alerts"] == record["alerts"]
        assert report["faults"] == record["faults"]
        assert not record["degraded"]


def test_bounds_match_cli(cli):
    network = bw.load_network(EXAMPLES / "acc_controller.json")
    lower, upper = [30.0, 1.4, 20.0, 40.0, -1.0], [30.0, 1.4, 21.0, 41.0, 1.0]
    ours = bw.bounds(network, np.array(lower), np.array(upper))
    report = cli_json(
        cli,
        "bounds",
        EXAMPLES / "acc_controller.json",
        "--lower=" + ",".join(map(repr, lower)),
        "--upper=" + ",".join(map(repr, upper)),
        "--json",
    )
    assert np.array_equal(float_bits(ours[0]), float_bits(np.array(report["lower"])))
    assert np.array_equal(float_bits(ours[1]), float_bits(np.array(report["upper"])))


def fields(*parts):
    """The record's keys for the given parts of the schema, in order."""
    return [name for name, when, _ in bw.RECORD_FIELDS if when in parts]


def test_runtime_update_matches_run_and_the_cli_monitor(cli, acc, tmp_path):
    system, gain = acc
    _, measured = acc_log(system, 120, seed=8)
    log = tmp_path / "log.csv"
    with open(log, "w") as f:
        for k, y in enumerate(measured):
            f.write(repr(k * system.ts) + "," + ",".join(repr(float(v)) for v in y) + "\n")
    out = subprocess.run(
        [cli, "monitor", EXAMPLES / "acc.toml", "--input", log], check=True, capture_output=True, text=True
    ).stdout
    records = [json.loads(line, parse_float=Decimal) for line in out.splitlines()]
    run = bw.Observer(system, gain).run(measured)
    runtime = bw.Runtime(system, gain)
    for k, y in enumerate(measured):
        record = runtime.update(k * system.ts, y)
        # one schema: the same keys in the same order as the JSON line, those of RECORD_FIELDS
        assert list(record) == list(records[k]) == fields("always", "bank")
        assert record["index"] == k and not record["degraded"]
        assert np.array_equal(float_bits(record["x_lower"]), float_bits(run.x_lower[k]))
        assert np.array_equal(float_bits(record["x_pred_upper"]), float_bits(run.x_pred_upper[k]))
        for key in ("verdicts", "alerts", "faults"):
            assert record[key] == records[k][key]
    # a missing sample is predicted through: the next record is degraded, still sound
    record = runtime.update(122 * system.ts, measured[-1])
    assert record["degraded"] and record["missed"] == 2
    with pytest.raises(bw.InputError):
        runtime.update(0.0, measured[0])  # time does not advance
    with pytest.raises(bw.InputError, match=r"y: expected shape \(6,\)"):
        runtime.update(200.0, measured[0][:3])


def test_runtime_runs_the_bank_and_the_shield_like_the_cli_monitor(cli, acc, tmp_path):
    # examples/acc.toml declares [faults] and [shield]: the records carry the tolerant
    # interval, and a sample with a candidate command gets the shield's decision
    system, gain = acc
    _, measured = acc_log(system, 60, seed=3)
    candidates = [2.0 if k % 7 else -1.0 for k in range(len(measured))]
    log = tmp_path / "log.csv"
    with open(log, "w") as f:
        f.write("t," + ",".join(system.output_names) + ",candidate[0]\n")
        for k, (y, c) in enumerate(zip(measured, candidates)):
            f.write(repr(k * system.ts) + "," + ",".join(repr(float(v)) for v in y) + "," + repr(c) + "\n")
    out = subprocess.run(
        [cli, "monitor", EXAMPLES / "acc.toml", "--input", log], check=True, capture_output=True, text=True
    ).stdout
    records = [json.loads(line) for line in out.splitlines()]
    runtime = bw.Runtime(system, gain)
    for k, (y, c) in enumerate(zip(measured, candidates)):
        record = runtime.update(k * system.ts, y, candidate=[c])
        written = records[k]
        assert list(record) == list(written) == fields("always", "bank", "shield")
        for key in ("suspects", "excluded", "assumption_refuted", "alerts", "faults"):
            assert record[key] == written[key], key
        # the text is rounded outward from the same bounds
        assert np.all(np.array(written["x_tolerant_lower"]) <= record["x_tolerant_lower"])
        assert np.all(np.array(written["x_tolerant_upper"]) >= record["x_tolerant_upper"])
        assert np.all(record["x_tolerant_lower"] <= record["x_tolerant_upper"])
        # every hypothesis of the bank, nominal first, as the JSON line has it
        assert len(record["hypotheses"]) == len(written["hypotheses"]) == 7
        for ours, theirs in zip(record["hypotheses"], written["hypotheses"]):
            for key in ("ignores", "refuted", "since"):
                assert ours[key] == theirs[key], key
            assert np.all(np.array(theirs["x_lower"]) <= ours["x_lower"])
            assert np.all(np.array(theirs["x_upper"]) >= ours["x_upper"])
        shield = record["shield"]
        assert shield["accept"] == written["shield"]["accept"]
        assert shield["certified"] == written["shield"]["certified"]
        assert shield["command"].tolist() == written["shield"]["command"]
        assert -3.0 <= shield["command"][0] <= 2.0
    # without a candidate, no decision; a candidate without [shield] is an error
    assert "shield" not in runtime.update(len(measured) * system.ts, measured[-1])
    numerical = bw.System.load(EXAMPLES / "numerical.toml")
    plain = bw.Runtime(numerical, numerical.design())
    assert list(plain.update(0.0, [0.0, 0.0])) == fields("always")
    with pytest.raises(bw.InputError, match=r"candidate.*\[shield\]"):
        plain.update(numerical.ts, [0.0, 0.0], candidate=[0.0])
