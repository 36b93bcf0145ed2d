"""RL Zoo (rl_zoo3, a test extra): hyperparams/ppo.yml is configs/ppo.yaml's PPO, RL Zoo trains with it
and reports a success rate from ``info["is_success"]``, and ``rl_zoo3.enjoy`` finds and flies the committed
policy."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from agents.ppo_config import load_run_config
from agents.zoo import ZOO_EXPERIMENT, ZOO_FOLDER, committed_config_text, hyperparams_text

ROOT = Path(__file__).resolve().parents[1]
ZOO = ["--algo", "ppo", "--env", "FlexProbeLanding-v0", "--gym-packages", "flexland_env", "--num-threads", "1"]


def zoo(module: str, *args, cwd: Path) -> str:
    pytest.importorskip("rl_zoo3", reason="RL Zoo is a test extra: pip install -e '.[dev]'")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    done = subprocess.run([sys.executable, "-m", f"rl_zoo3.{module}", *ZOO, *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    return done.stdout


def test_the_zoo_files_are_the_run_configs():
    assert (ROOT / "hyperparams" / "ppo.yml").read_text() == hyperparams_text(load_run_config("ppo"))
    committed = load_run_config(ROOT / "policies" / "ppo50" / "config.yaml")
    assert (ROOT / ZOO_FOLDER / "FlexProbeLanding-v0" / "config.yml").read_text() == committed_config_text(committed)
    for link in ("FlexProbeLanding-v0.zip", "FlexProbeLanding-v0/vecnormalize.pkl"):
        path = ROOT / ZOO_FOLDER / link
        assert path.is_symlink() and path.resolve().parent == (ROOT / "policies" / "ppo50").resolve()


def test_rl_zoo_trains_with_the_hyperparams_and_reports_the_success_rate(tmp_path):
    out = zoo("train", "-conf", str(ROOT / "hyperparams" / "ppo.yml"), "-n", "2048", "--eval-freq", "-1",
              "-f", str(tmp_path), "--seed", "0", "--hyperparams", "n_envs:4", "n_steps:256", "batch_size:256",
              "--env-kwargs", "overrides:{'time_limit':20.0}", cwd=tmp_path)
    assert (tmp_path / "ppo" / "FlexProbeLanding-v0_1" / "FlexProbeLanding-v0.zip").is_file()
    assert re.search(r"success_rate\s*\|\s*[0-9.]+", out), out[-2000:]


def test_rl_zoo_enjoy_flies_the_committed_policy(tmp_path):
    out = zoo("enjoy", "-f", str(ROOT / "policies" / "rl_zoo"), "--exp-id", str(ZOO_EXPERIMENT), "--no-render",
              "--deterministic", "-n", "200", cwd=tmp_path)
    success = re.search(r"Success rate: ([0-9.]+)%", out)
    episodes = re.search(r"(\d+) Episodes", out)
    assert success and episodes, out[-2000:]
    assert int(episodes.group(1)) >= 5 and float(success.group(1)) == 100.0, out[-2000:]
