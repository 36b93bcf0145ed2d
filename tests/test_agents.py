"""agents/: the SB3 adapter over Gymnasium vector envs, the PPO config, checkpoints, and a train-kill-resume-evaluate smoke run.

The adapter is checked against Stable-Baselines3's own ``DummyVecEnv`` over the same seeded envs
(an independent reference for autoreset, ``terminal_observation`` and ``TimeLimit.truncated``),
on CartPole with a short time limit so that episodes end both ways. The smoke run trains PPO on
the cheap rigid rung with 20 s episodes in subprocesses, kills one with SIGKILL and resumes it.
"""

import importlib.util
import json
import math
import os
import signal
import subprocess
import sys
import time
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

pytest.importorskip("stable_baselines3")
from stable_baselines3.common.vec_env import DummyVecEnv  # noqa: E402

from agents.checkpoints import latest_checkpoint, list_checkpoints, write_directory  # noqa: E402
from agents.ppo_config import RunConfig, load_run_config  # noqa: E402
from agents.sb3_vec import GymnasiumVecEnv, split_infos  # noqa: E402
from flexland_env.config import ConfigError  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
N_ENVS = 3


def cartpole():
    return gym.make("CartPole-v1", max_episode_steps=20)


def run(vec_env, actions):
    """Observations, rewards, dones and infos of ``vec_env`` seeded 7 (env i: 7 + i) under ``actions``."""
    vec_env.seed(7)
    out = [(vec_env.reset(), None, None, None)]
    for a in actions:
        out.append(vec_env.step(a))
    return out


@pytest.mark.parametrize("mode", list(AutoresetMode))
def test_adapter_steps_like_sb3s_own_vec_env(mode):
    actions = np.random.default_rng(0).integers(0, 2, (100, N_ENVS))
    ours = run(GymnasiumVecEnv(gym.vector.SyncVectorEnv([cartpole] * N_ENVS, autoreset_mode=mode)), actions)
    reference = run(DummyVecEnv([cartpole] * N_ENVS), actions)
    truncations = terminations = mixed = 0
    for k, ((obs, rew, done, info), (obs_r, rew_r, done_r, info_r)) in enumerate(zip(ours, reference)):
        np.testing.assert_array_equal(obs, obs_r, err_msg=f"step {k}")
        if k == 0:
            continue
        np.testing.assert_array_equal(rew, rew_r)
        np.testing.assert_array_equal(done, done_r)
        mixed += done.any() and not done.all()
        for i in range(N_ENVS):
            assert info[i]["TimeLimit.truncated"] == info_r[i]["TimeLimit.truncated"]
            assert ("terminal_observation" in info[i]) == bool(done[i])
            if done[i]:
                np.testing.assert_array_equal(info[i]["terminal_observation"], info_r[i]["terminal_observation"])
                truncations += info[i]["TimeLimit.truncated"]
                terminations += not info[i]["TimeLimit.truncated"]
    assert truncations > 0 and terminations > 0, "the run must end episodes both ways to test anything"
    assert mixed > 0, "some steps must end some episodes and not others (a partial reset)"


def test_adapter_seeds_env_i_with_seed_plus_i():
    venv = GymnasiumVecEnv(gym.vector.SyncVectorEnv([cartpole] * N_ENVS))
    venv.seed(11)
    obs = venv.reset()
    for i in range(N_ENVS):
        np.testing.assert_array_equal(obs[i], cartpole().reset(seed=11 + i)[0])
    assert not np.array_equal(obs[0], obs[1])


class ResetsEverything(gym.vector.SyncVectorEnv):
    """A vector env that ignores Gymnasium's partial reset (``options["reset_mask"]``)."""

    def reset(self, *, seed=None, options=None):
        return super().reset(seed=seed)


def test_adapter_detects_a_vector_env_that_ignores_the_reset_mask():
    venv = GymnasiumVecEnv(ResetsEverything([cartpole] * N_ENVS))
    venv.seed(7)
    venv.reset()
    with pytest.raises(RuntimeError, match="ignored options\\['reset_mask'\\]"):
        for a in np.random.default_rng(0).integers(0, 2, (100, N_ENVS)):
            venv.step(a)


def test_adapter_reads_the_declared_autoreset_mode():
    venv = gym.vector.SyncVectorEnv([cartpole] * 2, autoreset_mode=AutoresetMode.SAME_STEP)
    assert GymnasiumVecEnv(venv).mode is AutoresetMode.SAME_STEP
    venv.metadata = {**venv.metadata, "autoreset_mode": "SameStep"}  # the enum's value is accepted too
    assert GymnasiumVecEnv(venv).mode is AutoresetMode.SAME_STEP
    venv.metadata = {k: v for k, v in venv.metadata.items() if k != "autoreset_mode"}
    with pytest.warns(UserWarning, match="assuming NEXT_STEP"):
        assert GymnasiumVecEnv(venv).mode is AutoresetMode.NEXT_STEP
    venv.metadata = {**venv.metadata, "autoreset_mode": "sometimes"}
    with pytest.raises(ValueError, match="autoreset_mode"):
        GymnasiumVecEnv(venv)


def test_adapter_refuses_what_it_cannot_bridge():
    with pytest.raises(TypeError, match="VectorEnv"):
        GymnasiumVecEnv(cartpole())
    with pytest.raises(TypeError, match="Box observation"):
        GymnasiumVecEnv(gym.vector.SyncVectorEnv([lambda: gym.make("Blackjack-v1")] * 2))


def test_split_infos_follows_the_masks_into_nested_dicts():
    infos = {"a": np.array([1.0, 0.0, 3.0]), "_a": np.array([True, False, True]),
             "nested": {"b": np.array([0, 5, 0]), "_b": np.array([False, True, False])},
             "_nested": np.array([False, True, False])}
    assert split_infos(infos, 3) == [{"a": 1.0}, {"nested": {"b": 5}}, {"a": 3.0}]


# ---------------------------------------------------------------------------------------------- config
def test_run_config_errors_name_the_field():
    cfg = load_run_config(ROOT / "configs" / "ppo.yaml")
    assert cfg.vectorization_mode == "vector_entry_point" and cfg.ppo.net_arch == (64, 64)
    assert cfg == RunConfig(), "configs/ppo.yaml writes out the defaults of agents/ppo_config.py"
    with pytest.raises(ConfigError, match=r"ppo: unknown field 'gama' \(did you mean 'gamma'\?\)"):
        load_run_config(ROOT / "configs" / "ppo.yaml", {"ppo.gama": 0.9})
    with pytest.raises(ConfigError, match="ppo.gamma=1.5"):
        load_run_config(None, {"ppo.gamma": 1.5})
    with pytest.raises(ConfigError, match="vectorization_mode='fast'"):
        load_run_config(None, {"vectorization_mode": "fast"})
    with pytest.raises(ConfigError, match="ppo.batch_size=100: must be a divisor of n_envs x ppo.n_steps = 4096"):
        load_run_config(None, {"ppo.batch_size": 100})
    with pytest.raises(ConfigError, match="env.config"):
        load_run_config(None, {"env.config": "/no/such/env.yaml"})
    with pytest.raises(ConfigError, match="not found"):
        load_run_config("/no/such/ppo.yaml")


def test_run_config_survives_its_own_yaml(tmp_path):
    cfg = load_run_config(ROOT / "configs" / "ppo.yaml", {"ppo.net_arch": [32, 16], "max_wall_seconds": None,
                                                          "env.overrides": {"scene.probe.model": "rigid"}})
    cfg.dump(tmp_path / "run.yaml")
    assert load_run_config(tmp_path / "run.yaml") == cfg
    assert cfg.env.kwargs()["overrides"] == {"scene.probe.model": "rigid"}
    nested = load_run_config(None, {"env.overrides.scene.probe.model": "rigid"})  # --set env.overrides.a.b=...
    assert nested.env.kwargs() == cfg.env.kwargs()


# ---------------------------------------------------------------------------------------------- checkpoints
def test_checkpoints_are_complete_or_ignored(tmp_path):
    def files(d):
        for name in ("model.zip", "vecnormalize.pkl", "config.yaml", "progress.json"):
            (d / name).write_text(name)

    write_directory(tmp_path / "checkpoints" / "step_000000000100", files)
    write_directory(tmp_path / "checkpoints" / "step_000000000020", files)
    (tmp_path / "checkpoints" / ".tmp-step_000000000300-1").mkdir()  # a writer killed midway
    files(tmp_path / "checkpoints" / ".tmp-step_000000000300-1")
    (tmp_path / "checkpoints" / "step_000000000200").mkdir()  # incomplete (not written by write_directory)
    assert [p.name for p in list_checkpoints(tmp_path)] == ["step_000000000020", "step_000000000100"]
    assert latest_checkpoint(tmp_path).name == "step_000000000100"

    def fails(d):
        (d / "model.zip").write_text("half")
        raise OSError("disk full")

    with pytest.raises(OSError):
        write_directory(tmp_path / "checkpoints" / "step_000000000100", fails)
    assert (tmp_path / "checkpoints" / "step_000000000100" / "model.zip").read_text() == "model.zip"


# ---------------------------------------------------------------------------------------------- smoke run
CHEAP = ["--set", "env.overrides={scene.probe.model: rigid, time_limit: 20.0}", "--set", "n_envs=2",
         "--set", "vectorization_mode=sync",
         "--set", "ppo.n_steps=32", "--set", "ppo.batch_size=32", "--set", "evaluation.n_envs=1",
         "--set", "evaluation.episodes=1", "--set", "checkpoint.every_steps=64", "--set", "max_wall_seconds=null"]


def agents_command(module, *args):
    return [sys.executable, "-m", f"agents.{module}", *args]


def finite_numbers(value):
    """Every number in a JSON value, which must all be finite."""
    if isinstance(value, dict):
        return [x for v in value.values() for x in finite_numbers(v)]
    if isinstance(value, list):
        return [x for v in value for x in finite_numbers(v)]
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        assert math.isfinite(value), value
        return [value]
    return []


@pytest.mark.filterwarnings("ignore::DeprecationWarning")
def test_train_kill_resume_and_evaluate(tmp_path, capsys):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    run_dir = tmp_path / "smoke"
    # 1. train "forever" and kill the process outright once two checkpoints are written
    first = subprocess.Popen(agents_command("train_ppo", "--runs-dir", str(tmp_path), "--name", "smoke", *CHEAP,
                                            "--set", "total_timesteps=100000", "--set", "evaluation.every_steps=100000"),
                             cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 240
    while (latest_checkpoint(run_dir) is None or int(latest_checkpoint(run_dir).name[5:]) < 128) \
            and first.poll() is None and time.monotonic() < deadline:
        time.sleep(0.2)
    first.send_signal(signal.SIGKILL)
    _, err = first.communicate()
    assert first.returncode == -signal.SIGKILL, err.decode()[-2000:]
    killed_at = latest_checkpoint(run_dir)
    assert killed_at is not None and not (run_dir / "final").exists()
    step = json.loads((killed_at / "progress.json").read_text())["num_timesteps"]
    assert step == int(killed_at.name[5:]) >= 128

    # 2. resume: the step counter continues from the checkpoint, with an evaluation on the way
    #    (in this process from here on: the simulator's kernels compile once for resume and evaluation)
    from agents import evaluate, train_ppo

    capsys.readouterr()
    assert train_ppo.main(["--runs-dir", str(tmp_path), "--name", "smoke", "--resume",
                           "--set", f"total_timesteps={step + 128}", "--set", "evaluation.every_steps=64"]) == 0
    printed = capsys.readouterr().out
    summary = json.loads(printed[printed.index("{"):])
    assert summary["start_timesteps"] == step and summary["num_timesteps"] >= step + 128
    progress = json.loads((run_dir / "final" / "progress.json").read_text())
    assert progress["resumed_from"] == [step] and progress["num_timesteps"] == summary["num_timesteps"]
    assert progress["evaluations"] and all(e["num_timesteps"] > step for e in progress["evaluations"])
    finite_numbers(progress)
    for name in ("model.zip", "vecnormalize.pkl", "config.yaml"):
        assert (run_dir / "final" / name).is_file()
    assert list((run_dir / "tb").glob("PPO_1/events.out.tfevents.*")), "TensorBoard logs continue in one run"
    assert load_run_config(run_dir / "config.yaml").total_timesteps == step + 128

    # 3. evaluate against the passive probe on the same starts (recorded to rerun when rerun-sdk is installed)
    out, rrd = tmp_path / "eval.json", tmp_path / "eval.rrd"
    rerun = ["--rerun", str(rrd)] if importlib.util.find_spec("rerun") else []
    assert evaluate.main(["--policy", str(run_dir / "final"), "--episodes", "2", "--seed", "3", "--json", str(out),
                          "--figure", str(tmp_path / "e.png"), *rerun]) == 0
    result = json.loads(out.read_text())
    finite_numbers(result)
    assert (tmp_path / "e.png").stat().st_size > 10_000
    for name in ("policy", "passive"):
        s = result["summary"][name]
        assert s["episodes"] == 2 and 0.0 <= s["success_rate"] <= 1.0
        assert [e["seed"] for e in result["episodes"][name]] == [3, 4]
    assert result["summary"]["passive"]["propellant_used_Ns"]["mean"] == 0.0
    assert set(result["goal"]) == {"success_rate_ok", "mean_drift_ok", "met"}
    if rerun:
        from flexland_env.recording import summarise

        entities = summarise(rrd)
        for name in ("policy", "passive"):
            for i, episode in enumerate(result["episodes"][name]):
                assert entities[f"/{name}_{i}/probe/chassis"]["frames"] == episode["steps"] + 1  # reset + steps
    # the passive side is agents.passive's own episode
    from agents.passive import run_episode

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        single = gym.make("FlexProbeLanding-v0", overrides={"scene.probe.model": "rigid", "time_limit": 20.0})
    passive = run_episode(single, 3)
    recorded = {k: v for k, v in result["episodes"]["passive"][0].items() if k != "propellant_used"}
    assert recorded == json.loads(json.dumps(passive))
    # 4. --set changes the env under the policy: a 5 s time limit ends both controllers' episodes within 10 steps
    short = tmp_path / "short.json"
    assert evaluate.main(["--policy", str(run_dir / "final"), "--episodes", "1", "--seed", "3", "--json", str(short),
                          "--set", "time_limit=5.0"]) == 0
    result = json.loads(short.read_text())
    assert result["env"]["overrides"]["time_limit"] == 5.0
    assert all(e["steps"] <= 10 for name in ("policy", "passive") for e in result["episodes"][name])


def test_cli_errors_name_what_is_wrong(tmp_path):
    bad = subprocess.run(agents_command("train_ppo", "--runs-dir", str(tmp_path), "--set", "ppo.n_epochs=0"),
                         cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and "ppo.n_epochs=0" in bad.stderr
    malformed = subprocess.run(agents_command("evaluate", "--policy", str(tmp_path), "--set", "time_limit"),
                               cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert malformed.returncode == 2 and "expected FIELD=VALUE" in malformed.stderr, malformed.stderr
    for policy, message in ((tmp_path / "nothing", "no such policy directory"), (tmp_path, "model.zip is missing")):
        missing = subprocess.run(agents_command("evaluate", "--policy", str(policy)),
                                 cwd=ROOT, capture_output=True, text=True, timeout=120)
        assert missing.returncode == 2 and message in missing.stderr, missing.stderr


@pytest.mark.filterwarnings("ignore::DeprecationWarning")
def test_training_logs_the_task_figures_to_tensorboard(tmp_path):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    from agents.train_ppo import train

    cfg = load_run_config("ppo", {"n_envs": 4, "total_timesteps": 2048, "max_wall_seconds": None,
                                  "evaluation.every_steps": 100_000, "checkpoint.every_steps": 100_000,
                                  "env.overrides": {"time_limit": 20.0}})
    train(cfg, tmp_path / "run", resume=False)
    events, = (tmp_path / "run" / "tb").rglob("events.out.tfevents.*")
    tags = EventAccumulator(str(events)).Reload().Tags()["scalars"]
    for tag in ("task/success_rate", "task/escaped_rate", "task/overturned_rate", "task/distance_from_site_m",
                "task/propellant_used_Ns", "task/episodes", "rollout/success_rate"):
        assert tag in tags, (tag, tags)
    accumulator = EventAccumulator(str(events)).Reload()
    episodes = [e.value for e in accumulator.Scalars("task/episodes")]
    used = [e.value for e in accumulator.Scalars("task/propellant_used_Ns")]
    assert sum(episodes) >= 4 and all(0.0 < u <= 333.0 for u in used)  # 20 s episodes of a random policy end
