"""The containment campaign from Python equals the CLI's `campaign --shard i/N` runs, its shards
add up to the whole campaign, and the dask example's sums equal the CLI's."""

import json
import os
import subprocess
import sys

import pytest

import boundwatch as bw
from conftest import EXAMPLES, ROOT

RUNS, STEPS, SHARDS, SEED = 30, 200, 3, 7
KEYS = {"runs", "steps", "violations", "false_alarms", "worst_margin"}


def cli_campaign(cli, *extra):
    out = subprocess.run(
        [cli, "campaign", str(EXAMPLES / "acc.toml"), "--runs", str(RUNS), "--steps", str(STEPS)]
        + ["--seed", str(SEED), "--json", *extra],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    summary = json.loads(out)
    # the CLI adds its timing
    return {k: v for k, v in summary.items() if k not in ("steps_per_second", "seconds")}


def add_up(parts):
    return {
        "runs": sum(p["runs"] for p in parts),
        "steps": sum(p["steps"] for p in parts),
        "violations": sum(p["violations"] for p in parts),
        "false_alarms": sum(p["false_alarms"] for p in parts),
        "worst_margin": min(p["worst_margin"] for p in parts),
    }


@pytest.fixture(scope="module")
def cli_shards(cli):
    return [cli_campaign(cli, "--shard", f"{i}/{SHARDS}") for i in range(SHARDS)]


def test_python_shards_equal_the_cli_shards(acc, cli, cli_shards):
    system, gain = acc
    parts = [bw.campaign(system, RUNS, STEPS, seed=SEED, shard=(i, SHARDS), gain=gain) for i in range(SHARDS)]
    assert parts == cli_shards
    assert set(parts[0]) == KEYS
    whole = bw.campaign(system, RUNS, STEPS, seed=SEED)  # gain designed as the CLI does
    assert add_up(parts) == whole == cli_campaign(cli)
    assert whole["runs"] == RUNS and whole["steps"] == RUNS * STEPS
    assert whole["violations"] == 0 and whole["false_alarms"] == 0 and whole["worst_margin"] >= 0


def test_campaign_arguments_are_checked(acc):
    system, gain = acc
    for shard in [(3, 3), (0, 0)]:
        with pytest.raises(bw.InputError, match="shard"):
            bw.campaign(system, 10, 10, shard=shard)
    empty = bw.campaign(system, 0, 10, gain=gain)
    assert empty["runs"] == 0 and empty["worst_margin"] is None


def dask_available():
    try:
        import dask.distributed  # noqa: F401
    except ImportError:
        return False
    return True


def test_dask_campaign_sums_equal_the_cli(cli_shards):
    if not dask_available():
        if os.environ.get("BOUNDWATCH_REQUIRE_DASK"):
            pytest.fail("BOUNDWATCH_REQUIRE_DASK is set but dask.distributed is not installed")
        pytest.skip('dask.distributed is not installed (pip install "dask[distributed]")')
    result = subprocess.run(
        [sys.executable, ROOT / "examples" / "python" / "campaign_dask.py", EXAMPLES / "acc.toml"]
        + ["--runs", str(RUNS), "--steps", str(STEPS), "--seed", str(SEED), "--shards", str(SHARDS)]
        + ["--workers", "2", "--json"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    out = json.loads(result.stdout.strip().splitlines()[-1])
    assert out["shards"] == cli_shards
    assert out["total"] == add_up(cli_shards)
