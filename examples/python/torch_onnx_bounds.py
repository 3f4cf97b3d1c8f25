"""A PyTorch network exported to ONNX in memory and bounded soundly.

Builds a small controller (5 inputs, 20 tanh units, 1 output) in PyTorch, exports it with
`torch.onnx.export` into a BytesIO, loads the bytes with `boundwatch.load_network` (no file),
and bounds it over an input box; checks the bounds against PyTorch's own outputs at random
points of the box. Prints that it is skipped (and exits 0) where torch is not installed.

    python examples/python/torch_onnx_bounds.py
"""

import io
import sys

import numpy as np

import boundwatch as bw


def main():
    try:
        import torch
    except ImportError:
        print("skipped: torch is not installed (pip install torch to run this example)")
        return 0
    torch.manual_seed(0)
    model = torch.nn.Sequential(torch.nn.Linear(5, 20), torch.nn.Tanh(), torch.nn.Linear(20, 1)).double()
    buffer = io.BytesIO()
    dummy = torch.zeros(1, 5, dtype=torch.float64)
    try:  # newer torch: the TorchScript exporter is the one that needs no extra package
        torch.onnx.export(model, (dummy,), buffer, dynamo=False)
    except TypeError:
        torch.onnx.export(model, (dummy,), buffer)
    network = bw.load_network(buffer)  # the BytesIO itself (or buffer.getvalue())
    print(f"loaded {network} from {len(buffer.getvalue())} bytes of ONNX")

    lower = np.array([30.0, 1.4, 20.0, 40.0, -1.0])
    upper = np.array([30.0, 1.4, 21.0, 41.0, 1.0])
    out_lower, out_upper = bw.bounds(network, lower, upper, method="ibp")
    print(f"output ∈ [{out_lower[0]:.6f}, {out_upper[0]:.6f}] over the box")

    rng = np.random.default_rng(1)
    points = rng.uniform(lower, upper, size=(10000, 5))
    with torch.no_grad():
        values = model(torch.from_numpy(points)).numpy()
    inside = (out_lower <= values) & (values <= out_upper)
    print(f"PyTorch's outputs at {len(points)} random points: all inside = {inside.all()}")
    return 0 if inside.all() else 1


if __name__ == "__main__":
    sys.exit(main())
