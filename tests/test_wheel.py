"""The wheel as a new user gets it: built, installed in a fresh venv, used from an empty folder.

Slow (a build, a venv and a first compilation of the kernels at the venv's paths): marked
``wheel`` (``pytest -m wheel`` selects it, ``-m "not wheel"`` leaves it out); it runs with the
rest of the suite by default. The venv sees this interpreter's packages
(``--system-site-packages``), so nothing is downloaded; the wheel itself installs with
``--no-index``, its dependencies satisfied from there.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

pytestmark = pytest.mark.wheel


def run(command: list, cwd: Path, timeout: float = 3600) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "NUMBA_CACHE_DIR")}
    done = subprocess.run([str(c) for c in command], cwd=cwd, env=env, capture_output=True, text=True,
                          timeout=timeout)
    assert done.returncode == 0, f"{command}: {done.returncode}\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}"
    return done


@pytest.fixture(scope="module")
def venv(tmp_path_factory) -> Path:
    """A fresh venv with the wheel built from this checkout installed."""
    pytest.importorskip("setuptools", minversion="77")
    base = tmp_path_factory.mktemp("wheel")
    run([sys.executable, "-m", "pip", "wheel", ROOT, "--no-deps", "--no-build-isolation", "-w", base / "dist"], base)
    wheel, = (base / "dist").glob("flexland_env-*.whl")
    run([sys.executable, "-m", "venv", "--system-site-packages", base / "venv"], base)
    run([base / "venv" / "bin" / "python", "-m", "pip", "install", "--no-index", wheel], base)
    return base / "venv"


@pytest.fixture()
def empty(tmp_path) -> Path:
    folder = tmp_path / "empty"
    folder.mkdir()
    return folder


def test_the_installed_package_is_the_wheel_with_its_files(venv, empty):
    code = ("import flexland_env, agents, agents.sb3_vec; from flexland_env.resources import builtin_folder; "
            "print(flexland_env.__file__); print(agents.__file__); print(builtin_folder('configs')); "
            "print(builtin_folder('policies'))")
    lines = run([venv / "bin" / "python", "-c", code], empty).stdout.split()
    assert all(line.startswith(str(venv)) for line in lines), lines


def test_land_from_an_empty_folder(venv, empty):
    run([venv / "bin" / "flexland", "land", "--until", "1", "--no-progress", "--json", "land.json"], empty)
    report = json.loads((empty / "land.json").read_text())
    assert report["scene"] == "paper_silicone" and report["metrics"]["first_contact_time"] is None
    assert report["asteroid"] == "bennu-radar", "the packaged radar model is in the wheel"
    assert abs(report["ledger"]["balance"]) < 1e-3


def test_gym_make_with_a_named_config(venv, empty):
    code = ("import gymnasium as gym, numpy as np, flexland_env; "
            "env = gym.make('FlexProbeLanding-v0', config='env_default', overrides={'time_limit': 10.0}); "
            "obs, info = env.reset(seed=0); obs, r, term, trunc, info = env.step(np.zeros(9, np.float32)); "
            "print(env.unwrapped.config.time_limit, obs.shape, np.isfinite(obs).all())")
    assert run([venv / "bin" / "python", "-c", code], empty).stdout.split() == ["10.0", "(17,)", "True"]


def test_evaluate_the_committed_policy(venv, empty):
    run([venv / "bin" / "flexland", "evaluate", "--policy", "ppo50", "--episodes", "2", "--json", "eval.json"], empty)
    result = json.loads((empty / "eval.json").read_text())
    assert result["summary"]["policy"]["episodes"] == 2
    assert result["policy"].startswith(str(venv))


def test_train_a_few_thousand_steps(venv, empty):
    run([venv / "bin" / "flexland", "train", "--name", "tiny", "--set", "total_timesteps=2048", "--set", "n_envs=4",
         "--set", "evaluation.every_steps=100000", "--set", "env.overrides.time_limit=20.0"], empty)
    assert (empty / "runs" / "tiny" / "final" / "model.zip").is_file()


def test_watch_a_landing_live(venv, empty):
    pytest.importorskip("rerun", reason="the live view needs the viz extra")
    done = run([venv / "bin" / "flexland", "land", "--until", "0.3", "--no-progress", "--rerun", "serve"], empty)
    assert "serving the recording at rerun+http://" in done.stdout


def test_the_convergence_table_ships_and_auto_picks_from_it(venv, empty):
    code = ("from flexland_env.config import load_scene; from flexland_env.probe.convergence import TABLE; "
            "print(TABLE, TABLE.is_file(), load_scene(None, {'probe.edge_length': 'auto'}).probe.edge_length > 0)")
    table, shipped, picked = run([venv / "bin" / "python", "-c", code], empty).stdout.split()
    assert table.startswith(str(venv)) and shipped == "True" and picked == "True"
