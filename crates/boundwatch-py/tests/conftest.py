"""Shared fixtures: the repository's example files, the CLI binary, and helpers."""

import os
import pathlib
import shutil
import struct
import subprocess

import numpy as np
import pytest

import boundwatch as bw

ROOT = pathlib.Path(__file__).resolve().parents[3]
EXAMPLES = ROOT / "examples"


@pytest.fixture(scope="session")
def cli():
    """The `boundwatch` command of this checkout (BOUNDWATCH_CLI, or built with cargo into
    its target directory, CARGO_TARGET_DIR when set)."""
    given = os.environ.get("BOUNDWATCH_CLI")
    if given:
        return given
    # cargo puts its artifacts under CARGO_TARGET_DIR when set (relative to cargo's working
    # directory, ROOT here), else under ROOT/target
    target = ROOT / os.environ.get("CARGO_TARGET_DIR", "target")
    binary = target / "release" / "boundwatch"
    cargo = shutil.which("cargo")
    if cargo is None and not binary.exists():
        pytest.fail("the CLI comparison needs cargo or BOUNDWATCH_CLI")
    if cargo is not None:
        # a no-op when `cargo test --release` has built it
        subprocess.run([cargo, "build", "--release", "-q", "-p", "boundwatch-cli"], cwd=ROOT, check=True)
    return str(binary)


@pytest.fixture(scope="session")
def numerical():
    system = bw.System.load(EXAMPLES / "numerical.toml")
    return system, system.design()


@pytest.fixture(scope="session")
def acc():
    system = bw.System.load(EXAMPLES / "acc.toml")
    return system, system.design()


def acc_log(system, steps, seed, noise=True):
    """A closed-loop ACC log: the true states and measurements, with the lead's command and
    the sensor noise drawn at the vertices of their boxes (the hardest case for soundness)."""
    rng = np.random.default_rng(seed)
    b = system.bounds
    x = np.array([50.0, 20.0, 0.0, 10.0, 20.0, 0.0])
    truth, measured = [], []
    for _ in range(steps):
        v = np.where(rng.random(system.p) < 0.5, b["v"][0], b["v"][1]) if noise else np.zeros(system.p)
        y = system.C @ x + v
        d = np.where(rng.random(1) < 0.5, b["d"][0], b["d"][1])
        w = rng.uniform(b["w"][0], b["w"][1])
        truth.append(x)
        measured.append(y)
        x = system.next_state(x, y, d=d, w=w)
    return np.array(truth), np.array(measured)


def onnx_model(layers):
    """The bytes of an ONNX model x → … (MatMul, Add, then tanh except after the last layer),
    with float64 initializers: a minimal protobuf encoder, so no onnx package is needed.
    `layers` is a list of (W, b) with W of shape (outputs, inputs)."""

    def varint(n):
        out = bytearray()
        while True:
            byte = n & 0x7F
            n >>= 7
            out.append(byte | (0x80 if n else 0))
            if not n:
                return bytes(out)

    def field(tag, payload):  # length-delimited
        return varint(tag << 3 | 2) + varint(len(payload)) + payload

    def number(tag, n):
        return varint(tag << 3) + varint(n)

    def text(tag, s):
        return field(tag, s.encode())

    def tensor(name, array):
        array = np.ascontiguousarray(array, dtype="<f8")
        dims = b"".join(number(1, d) for d in array.shape)
        return dims + number(2, 11) + text(8, name) + field(9, array.tobytes())

    def value_info(name, size):
        dim = field(1, number(1, 1)) + field(1, number(1, size))
        return text(1, name) + field(2, field(1, number(1, 1) + field(2, dim)))

    def node(op, inputs, output):
        return b"".join(text(1, i) for i in inputs) + text(2, output) + text(3, f"{op}_{output}") + text(4, op)

    nodes, inits, current = [], [], "x"
    for k, (w, bias) in enumerate(layers):
        w = np.asarray(w, dtype=float)
        inits += [tensor(f"W{k}", w.T), tensor(f"b{k}", np.asarray(bias, dtype=float))]
        nodes += [node("MatMul", [current, f"W{k}"], f"m{k}"), node("Add", [f"m{k}", f"b{k}"], f"a{k}")]
        current = f"a{k}"
        if k + 1 < len(layers):
            nodes.append(node("Tanh", [current], f"t{k}"))
            current = f"t{k}"
    inputs = np.asarray(layers[0][0]).shape[1]
    outputs = np.asarray(layers[-1][0]).shape[0]
    graph = b"".join(field(1, n) for n in nodes) + text(2, "g")
    graph += b"".join(field(5, t) for t in inits)
    graph += field(11, value_info("x", inputs)) + field(12, value_info(current, outputs))
    return number(1, 8) + field(7, graph)


def float_bits(a):
    """The bit patterns of a float64 array (for exact comparisons that also tell -0.0 from 0.0)."""
    return np.ascontiguousarray(a, dtype=np.float64).view(np.uint64)


__all__ = ["ROOT", "EXAMPLES", "acc_log", "onnx_model", "float_bits", "struct"]
