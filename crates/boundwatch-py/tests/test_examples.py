"""The examples run, and a campaign sharded across processes gives the sequential results."""

import multiprocessing
import subprocess
import sys
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor

import pytest

import boundwatch as bw
from conftest import EXAMPLES, ROOT

sys.path.insert(0, str(ROOT / "examples" / "python"))
import campaign  # noqa: E402


def test_monitor_acc_example(tmp_path):
    out = subprocess.run(
        [sys.executable, ROOT / "examples" / "python" / "monitor_acc.py", "--out", tmp_path],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    assert "containment before the fault: True (0 violations)" in out
    assert "fault on p_l detected at t = 20.00 s" in out
    try:
        import matplotlib  # noqa: F401

        assert (tmp_path / "acc_bounds.png").stat().st_size > 0
    except ImportError:
        assert "skipping the plot" in out


def test_torch_example_runs_or_says_it_is_skipped():
    result = subprocess.run(
        [sys.executable, ROOT / "examples" / "python" / "torch_onnx_bounds.py"], capture_output=True, text=True
    )
    assert result.returncode == 0, result.stdout + result.stderr
    try:
        import torch  # noqa: F401

        assert "all inside = True" in result.stdout
    except ImportError:
        assert result.stdout.startswith("skipped: torch is not installed")


@pytest.fixture(scope="module")
def work():
    system = bw.System.load(EXAMPLES / "acc.toml")
    return campaign.scenarios(system, seeds=range(3), magnitudes=(0.0, 0.1))


def test_campaign_across_processes_equals_sequential(work):
    sequential = [campaign.validate_scenario(s) for s in work]
    # spawn: the worker starts from nothing, so the System really travels by pickling
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=2, mp_context=context) as pool:
        sharded = list(pool.map(campaign.validate_scenario, work))
    assert sharded == sequential
    assert all(r["violations"] == 0 and r["false_alarms"] == 0 for r in sharded)
    assert all((r["detected_at"] is not None) == (r["fault"] is not None) for r in sharded)


def test_campaign_across_threads_equals_sequential(work):
    sequential = [campaign.validate_scenario(s) for s in work[:2]]
    with ThreadPoolExecutor(max_workers=2) as pool:
        assert list(pool.map(campaign.validate_scenario, work[:2])) == sequential
