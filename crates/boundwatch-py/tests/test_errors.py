"""Error paths: files → OSError, invalid content → InputError (a ValueError) naming the file and
the key, failed designs → DesignError; never a panic across the boundary."""

import errno
import json
import pickle

import numpy as np
import pytest

import boundwatch as bw
from conftest import EXAMPLES

NUMERICAL = (EXAMPLES / "numerical.toml").read_text()


def test_missing_files_raise_oserror(tmp_path):
    with pytest.raises(FileNotFoundError) as info:
        bw.System.load(tmp_path / "nope.toml")
    assert info.value.errno == errno.ENOENT and info.value.filename.endswith("nope.toml")
    with pytest.raises(OSError):
        bw.load_network(tmp_path / "nope.onnx")
    with pytest.raises(OSError):
        bw.System.load(EXAMPLES / "acc.toml", network=tmp_path / "missing.json")


def test_unknown_key_names_file_and_key(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(NUMERICAL.replace("ts = 0.05", "ts = 0.05\nspeed = 3"))
    with pytest.raises(bw.InputError, match=r"(?s)bad\.toml: TOML parse error.*unknown field `speed`") as info:
        bw.System.load(path, network=EXAMPLES / "numerical_net.json")
    assert isinstance(info.value, ValueError) and "bad.toml" in info.value.at


def test_bad_dimensions_name_the_key():
    text = NUMERICAL.replace("x0 = { lower = [-0.6, -0.6]", "x0 = { lower = [-0.6]")
    with pytest.raises(bw.InputError, match=r"bounds\.x0\.lower") as info:
        bw.System.from_toml(text, EXAMPLES)
    assert "expected 2" in info.value.problem


def test_network_errors():
    with pytest.raises(bw.InputError, match=r"network bytes: not a valid ONNX file"):
        bw.load_network(b"\x01\x02 certainly not onnx")
    with pytest.raises(bw.InputError, match=r"unknown network format '\.txt'"):
        bw.load_network("x.txt")
    with pytest.raises(bw.InputError, match=r"format: unknown network format 'xml'"):
        bw.load_network(b"<net/>", format="xml")
    with pytest.raises(TypeError, match=r"expected a path or bytes, got int"):
        bw.load_network(3)
    network = bw.load_network(EXAMPLES / "numerical_net.json")
    with pytest.raises(bw.InputError, match=r"method: unknown bound method 'crown-ish'"):
        bw.bounds(network, np.zeros(3), np.ones(3), method="crown-ish")
    with pytest.raises(bw.InputError, match=r"input\[1\]: lower bound 2 exceeds upper bound 1"):
        bw.bounds(network, [0.0, 2.0, 0.0], [1.0, 1.0, 1.0])
    with pytest.raises(bw.InputError, match=r"row 1: input\.upper\[0\]: must be finite"):
        bw.bounds(network, np.zeros((2, 3)), np.array([[1.0, 1, 1], [np.inf, 1, 1]]))
    with pytest.raises(bw.InputError, match=r"z: must be finite|z\[0\]: must be finite"):
        network.eval([np.nan, 0.0, 0.0])


def test_design_and_gain_errors(numerical):
    system, gain = numerical
    # a gain that makes Ao = A − LC negative somewhere is refused by the verification
    with pytest.raises(bw.DesignError) as info:
        bw.Gain.verify(system, np.array([[2.0, 0.0], [0.0, 2.0]]))
    assert info.value.condition
    with pytest.raises(bw.InputError, match=r"matrix: expected shape \(2, 2\), got \(3, 2\)"):
        bw.Gain.verify(system, np.zeros((3, 2)))
    same = bw.Gain.verify(system, gain.matrix)
    assert np.array_equal(same.matrix, gain.matrix) and same.rho is None


def test_simulate_without_section_and_next_state_arguments(acc):
    system, _ = acc
    without = bw.System.from_toml(NUMERICAL.split("[simulation]")[0], EXAMPLES)
    with pytest.raises(bw.InputError, match=r"system file: has no \[simulation\] section"):
        without.simulate()
    with pytest.raises(bw.InputError, match=r"d: expected shape \(1,\)"):
        system.next_state(np.zeros(6), np.zeros(6), d=np.zeros(2))


def test_pickle_round_trip(acc, numerical):
    for system, gain in (acc, numerical):
        again = pickle.loads(pickle.dumps(system))
        assert again.state_names == system.state_names and again.n == system.n
        assert np.array_equal(again.design().matrix, gain.matrix)
        assert np.array_equal(again.A, system.A)
    net = bw.load_network(EXAMPLES / "acc_controller.json")
    net2 = pickle.loads(pickle.dumps(net))
    z = np.array([30.0, 1.4, 20.0, 40.0, 0.5])
    assert np.array_equal(net.eval(z), net2.eval(z))


def test_a_gain_or_step_of_another_system_is_refused(numerical):
    system, gain = numerical
    # the same n, p and network, another A: the gain's A − LC is not this system's
    other = bw.System.from_toml(NUMERICAL.replace("a = [[0.9, 0.05], [0.15, 0.75]]", "a = [[0.9, 0.04], [0.15, 0.75]]"), EXAMPLES)
    assert (other.n, other.p, other.m) == (system.n, system.p, system.m)
    for build in (lambda: bw.Observer(other, gain), lambda: bw.Runtime(other, gain), lambda: other.simulate(10, gain)):
        with pytest.raises(ValueError, match="another model"):
            build()
    bw.Observer(other, other.design())
    # a certificate comes back as a gain for its own system only, verified anew
    again = bw.Gain.from_certificate(system, gain.certificate)
    assert np.array_equal(again.matrix, gain.matrix) and again.rho == gain.rho
    assert np.array_equal(bw.Gain.from_certificate(system, json.dumps(gain.certificate)).ao, gain.ao)
    with pytest.raises(ValueError, match=r"gain\.model: .*A, ΔA or C differ"):
        bw.Gain.from_certificate(other, gain.certificate)
    edited = dict(gain.certificate, ao=[[0.5, 0.0], [0.0, 0.5]])
    with pytest.raises(ValueError, match=r"gain\.ao: does not match"):
        bw.Gain.from_certificate(system, edited)
    # a step of a 6-state system is an error for the numerical system's monitor, not a panic
    acc = bw.System.load(EXAMPLES / "acc.toml")
    step = bw.Observer(acc, acc.design()).step(np.zeros(acc.p))
    with pytest.raises(ValueError, match="step: has 6 states and 6 outputs"):
        bw.Monitor(system).evaluate(step)
