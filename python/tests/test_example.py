"""The Stable-Baselines3 example runs (its --smoke mode: a budget of 1,000
CartPole steps, of which SB3 takes 1,024 in rollouts of 256, and 24 HI-target
updates, every env step's action counted in the belief).

Skipped where stable-baselines3 is not installed: CI does not install it (it
pulls in torch, several GB); `HIRL_TEST_SB3=1 scripts/test-python-package.sh`
installs it and runs this test."""

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLE = Path(__file__).parents[1] / "examples" / "sb3_dqn_hi_target.py"


def test_sb3_dqn_example_smoke(tmp_path):
    pytest.importorskip("stable_baselines3", reason="stable-baselines3 is not installed")
    done = subprocess.run(
        [sys.executable, str(EXAMPLE), "--smoke"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=1800,
    )
    assert done.returncode == 0, done.stderr[-4000:]
    assert "1,024 steps, 24 updates, 1024 actions counted" in done.stdout, done.stdout
