"""examples/rllib_reach.py: RLlib's PPO trains the reach agent (FlattenObservations connector), as a user runs it."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.slow
def test_rllib_example_trains_a_few_iterations(tmp_path: Path) -> None:
    pytest.importorskip("ray.rllib", reason="the [ray] extra")
    cmd = [sys.executable, str(ROOT / "examples" / "rllib_reach.py"), "--iterations", "2", "--batch", "16"]
    cmd += ["--episode-steps", "60"]
    env = {k: v for k, v in os.environ.items() if k != "RAY_ADDRESS"}  # a local cluster of its own
    done = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=400)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-4000:]
    rows = re.findall(r"^iteration (\d+): (\d+) decisions, mean episode return (\S+), \d+ s$", done.stdout, re.M)
    assert [(int(i), int(n)) for i, n, _ in rows] == [(1, 16), (2, 32)]  # the batch of decisions per iteration
    assert all(float(r) == float(r) for _, _, r in rows)  # not NaN: episodes finished in every iteration


def test_rllib_example_refuses_bad_arguments() -> None:
    cmd = [sys.executable, str(ROOT / "examples" / "rllib_reach.py"), "--iterations", "0"]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
    assert done.returncode == 1 and "--iterations: expected a positive number, got 0" in done.stderr
