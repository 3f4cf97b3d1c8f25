"""Networks: ONNX bytes in memory (as torch.onnx.export writes them), JSON files, and sound
bounds checked against the network's values at random points and at the box's vertices."""

import io
import itertools

import numpy as np
import pytest

import boundwatch as bw
from conftest import EXAMPLES, ROOT, onnx_model


def random_layers(rng, widths):
    return [(rng.normal(size=(o, i)), rng.normal(size=o)) for i, o in zip(widths, widths[1:])]


def numpy_forward(layers, z):
    for k, (w, b) in enumerate(layers):
        z = w @ z + b
        if k + 1 < len(layers):
            z = np.tanh(z)
    return z


@pytest.mark.parametrize("seed", range(4))
def test_onnx_bytes_load_and_evaluate(seed):
    rng = np.random.default_rng(seed)
    layers = random_layers(rng, [3, 8, 5, 2])
    data = onnx_model(layers)
    for source in (data, bytearray(data), memoryview(data), io.BytesIO(data)):
        network = bw.load_network(source)
        assert (network.inputs, network.outputs) == (3, 2)
        assert [layer[2] for layer in network.layers][0] == "tanh"
    z = rng.normal(size=3)
    assert np.allclose(network.eval(z), numpy_forward(layers, z), rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("seed", range(8))
def test_bounds_contain_the_network_over_the_box(seed):
    rng = np.random.default_rng(100 + seed)
    layers = random_layers(rng, [4, 10, 3])
    network = bw.load_network(io.BytesIO(onnx_model(layers)))
    centre, radius = rng.normal(size=4), rng.uniform(0.0, 0.5, size=4)
    lower, upper = centre - radius, centre + radius
    out_lo, out_hi = bw.bounds(network, lower, upper)
    vertices = np.array(list(itertools.product(*zip(lower, upper))))
    inside = rng.uniform(lower, upper, size=(2000, 4))
    for z in np.vstack([vertices, inside]):
        value = network.eval(z)
        assert (out_lo <= value).all() and (value <= out_hi).all()
    # a batch of boxes gives the rows of single calls
    batch_lo, batch_hi = bw.bounds(network, np.vstack([lower, lower - 1]), np.vstack([upper, upper + 1]))
    assert batch_lo.shape == (2, 3) and np.array_equal(batch_lo[0], out_lo) and np.array_equal(batch_hi[0], out_hi)
    assert (batch_lo[1] <= out_lo).all() and (out_hi <= batch_hi[1]).all()
    assert np.array_equal(network.bounds(lower, upper, method="ibp")[0], out_lo)


def float32_forward(layers, z):
    """A plain numpy float32 evaluation (float32 weights, inputs, matmul and tanh)."""
    z = np.asarray(z, dtype=np.float32)
    for k, (w, b) in enumerate(layers):
        z = w.astype(np.float32) @ z + b.astype(np.float32)
        if k + 1 < len(layers):
            z = np.tanh(z)
    return z.astype(np.float64)


@pytest.mark.parametrize("seed", range(4))
def test_f32_bounds_contain_float32_evaluations(seed):
    rng = np.random.default_rng(200 + seed)
    layers = random_layers(rng, [3, 16, 16, 2])
    network = bw.load_network(io.BytesIO(onnx_model(layers)))
    centre, radius = rng.normal(size=3), rng.uniform(0.0, 0.3, size=3)
    lower, upper = centre - radius, centre + radius
    vertices = np.array(list(itertools.product(*zip(lower, upper))))
    points = np.vstack([vertices, rng.uniform(lower, upper, size=(500, 3))])
    for method in ("ibp", "crown"):
        lo64, hi64 = bw.bounds(network, lower, upper, method=method)
        lo32, hi32 = bw.bounds(network, lower, upper, method=method, precision="f32")
        assert (lo32 <= lo64).all() and (hi64 <= hi32).all()
        for z in points:
            value = float32_forward(layers, z)
            assert (lo32 <= value).all() and (value <= hi32).all()
        # at a point: the f32 bounds contain the float32 value, the f64 ones need not
        z = points[0]
        lo, hi = network.bounds(z, z, method=method, precision="f32")
        value = float32_forward(layers, z)
        assert (lo <= value).all() and (value <= hi).all()
    with pytest.raises(ValueError, match="precision"):
        bw.bounds(network, lower, upper, precision="f16")


def test_system_with_a_network_from_bytes(numerical):
    system, gain = numerical
    json_net = bw.load_network(EXAMPLES / "numerical_net.json")
    text = (EXAMPLES / "numerical.toml").read_text()
    for network in (json_net, json_net.to_json().encode()):
        kwargs = {"network": network} if isinstance(network, bw.Network) else {}
        if not kwargs:
            again = bw.load_network(network, format="json")
            kwargs = {"network": again}
        other = bw.System.from_toml(text, "/nonexistent", **kwargs)
        assert np.array_equal(other.design().matrix, gain.matrix)
    loaded = bw.System.load(EXAMPLES / "numerical.toml", network=json_net)
    measured = system.simulate(50).measured
    a = bw.Observer(system, gain).run(measured)
    b = bw.Observer(loaded, loaded.design()).run(measured)
    assert np.array_equal(a.x_lower, b.x_lower)


def test_the_papers_onnx_controller_matches_its_json_twin():
    # ../shared beside the checkout (CI), or beside the folder of worktrees
    candidates = [base / "shared" / "models" / "acc_tanh20_xiang.onnx" for base in ROOT.parents[:2]]
    onnx = next((c for c in candidates if c.exists()), None)
    if onnx is None:
        pytest.skip("the paper's ONNX controller (../shared/models) is not present")
    from_file = bw.load_network(onnx)
    from_bytes = bw.load_network(onnx.read_bytes())
    lower, upper = [30.0, 1.4, 20.0, 40.0, -1.0], [30.0, 1.4, 21.0, 41.0, 1.0]
    a, b = bw.bounds(from_file, lower, upper), bw.bounds(from_bytes, lower, upper)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
    system = bw.System.load(EXAMPLES / "acc.toml", network=onnx.read_bytes())
    assert system.network.inputs == 5
