"""FlexProbeLanding-v0's native vector form (flexland_env.envs.vector) and Stable-Baselines3's env checker."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import flexland_env  # noqa: F401  (registers FlexProbeLanding-v0)
from flexland_env.config import ConfigError
from flexland_env.envs import FlexProbeLanding
from flexland_env.envs.vector import FlexProbeLandingVector, batch_infos

#: short episodes that end in every way within a few dozen steps
SHORT = {"time_limit": 20.0, "reset.height": [0.1, 0.3], "scene.simulation.rest_duration": 2.0}


def actions(seed: int, n: int, steps: int) -> np.ndarray:
    """Random throttles, small enough that some episodes settle and some run out of time."""
    return (np.random.default_rng(seed).uniform(-1.0, 1.0, (steps, n, 9)) * 0.3).astype(np.float32)


def test_make_vec_gives_the_native_env_with_its_autoreset_mode():
    envs = gym.make_vec("FlexProbeLanding-v0", num_envs=3, vectorization_mode="vector_entry_point", overrides=SHORT)
    assert isinstance(envs.unwrapped, FlexProbeLandingVector)
    assert envs.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    obs, info = envs.reset(seed=1)
    assert obs.shape == (3, 17) and obs.dtype == np.float32 and envs.observation_space.contains(obs)
    assert envs.action_space.shape == (3, 9)
    assert envs.metadata["render_fps"] == gym.spec("FlexProbeLanding-v0").make().metadata["render_fps"] == 2
    envs.close()
    with pytest.raises(ValueError, match="render_mode='human'"):
        gym.make_vec("FlexProbeLanding-v0", num_envs=2, vectorization_mode="vector_entry_point", render_mode="human")


def same_infos(a: dict, b: dict, path: str = "") -> None:
    """Two batched info dicts hold the same keys in the same order, arrays of the same dtype, shape and values."""
    assert list(a) == list(b), path
    for key in a:
        if isinstance(a[key], dict):
            same_infos(a[key], b[key], f"{path}.{key}")
        else:
            assert a[key].dtype == b[key].dtype and a[key].shape == b[key].shape, f"{path}.{key}"
            assert all(x == y if not isinstance(x, np.ndarray) else np.array_equal(x, y)
                       for x, y in zip(a[key], b[key])), f"{path}.{key}"


def test_episode_i_of_the_vector_env_is_a_single_env_seeded_seed_plus_i():
    """Observations, rewards and ends bit for bit, and the vector env's infos are the single envs' infos
    batched the way Gymnasium batches them (batch_infos, checked against _add_info below)."""
    n, steps = 3, 60
    acts = actions(0, n, steps)
    vector = FlexProbeLandingVector(num_envs=n, overrides=SHORT, threads=2)
    singles = [FlexProbeLanding(overrides=SHORT) for _ in range(n)]
    obs, infos = vector.reset(seed=5)
    firsts = [env.reset(seed=5 + i) for i, env in enumerate(singles)]
    assert np.array_equal(obs, np.stack([o for o, _ in firsts]))
    same_infos(infos, batch_infos([info for _, info in firsts]))
    done = np.zeros(n, dtype=np.bool_)
    ended = 0
    for k in range(steps):
        obs, reward, terminated, truncated, infos = vector.step(acts[k])
        expected = []
        for i, env in enumerate(singles):
            if done[i]:  # NEXT_STEP: the vector env's step k is the reset of the next episode
                single_obs, info = env.reset()
                single_reward, single_done = 0.0, False
            else:
                single_obs, single_reward, single_terminated, single_truncated, info = env.step(acts[k][i])
                single_done = single_terminated or single_truncated
            assert np.array_equal(single_obs, obs[i]), (i, k)
            assert single_reward == reward[i] and single_done == (terminated[i] or truncated[i]), (i, k)
            expected.append(info)
        same_infos(infos, batch_infos(expected), f"step {k}")
        done = terminated | truncated
        ended += int(done.sum())
    assert ended > 0, "some episode ended (and the next step reset it)"


def test_reset_mask_resets_only_the_masked_envs():
    vector = FlexProbeLandingVector(num_envs=2, overrides=SHORT)
    first, _ = vector.reset(seed=0)
    moved, *_ = vector.step(np.zeros((2, 9), np.float32))
    again, info = vector.reset(options={"reset_mask": np.array([False, True])})
    assert np.array_equal(again[0], moved[0]) and not np.array_equal(again[1], moved[1])
    assert list(info["_time"]) == [False, True]
    with pytest.raises(ValueError, match="reset_mask"):
        vector.reset(options={"reset_mask": np.array([True])})


def test_bad_input_is_named():
    vector = FlexProbeLandingVector(num_envs=2, overrides=SHORT)
    with pytest.raises(RuntimeError, match="reset"):
        vector.step(np.zeros((2, 9), np.float32))
    vector.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        vector.step(np.zeros(9, np.float32))
    with pytest.raises(ValueError, match="finite"):
        vector.step(np.full((2, 9), np.nan, np.float32))
    with pytest.raises(ValueError, match="num_envs"):
        FlexProbeLandingVector(num_envs=0)
    with pytest.raises(ConfigError, match="vectorization_mode='sync'"):
        FlexProbeLandingVector(num_envs=2, overrides={"scene.probe.model": "flexible"})


def test_stable_baselines3_check_env_passes_without_warnings():
    sb3_env_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    env = FlexProbeLanding(overrides=SHORT)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sb3_env_checker.check_env(env, warn=True)


def test_the_sb3_adapter_trains_on_the_native_env():
    pytest.importorskip("stable_baselines3")
    from agents.sb3_vec import GymnasiumVecEnv

    venv = GymnasiumVecEnv(FlexProbeLandingVector(num_envs=2, overrides=SHORT))
    venv.seed(3)
    obs = venv.reset()
    ends = 0
    for a in actions(1, 2, 80):
        obs, reward, done, infos = venv.step(a)
        assert obs.shape == (2, 17) and np.all(np.isfinite(obs))
        for d, info in zip(done, infos):
            if d:
                ends += 1
                assert "terminal_observation" in info
    assert ends >= 1


def test_infos_are_batched_as_gymnasiums_add_info_batches_them():
    """batch_infos against Gymnasium's own VectorEnv._add_info, env by env, on infos with missing keys,
    None, strings, nested (and empty nested) dicts, numpy scalars and arrays."""
    infos = [
        {"time": 0.5, "outcome": None, "reward_terms": {}, "material": "silicone_rubber"},
        {},
        {"time": 1.0, "outcome": "settled", "reward_terms": {"drift": -0.1, "settle": 100.0}, "material": "2e6",
         "landing": {"drift": 0.3, "overturned": False}, "count": np.int64(3), "point": np.arange(3.0)},
        {"time": 1.5, "outcome": None, "reward_terms": {"drift": 0.2}, "failure": "non-finite", "count": np.int64(4)},
    ]
    reference = FlexProbeLandingVector.__new__(FlexProbeLandingVector)
    reference.num_envs = len(infos)
    expected: dict = {}
    for i, info in enumerate(infos):
        expected = reference._add_info(expected, info, i)
    same_infos(batch_infos(infos), expected)


def test_the_actions_of_envs_being_reset_are_not_used():
    """NEXT_STEP: the step after an episode ends resets that env; its action, even a NaN, is ignored."""
    vector = FlexProbeLandingVector(num_envs=2, overrides=SHORT)
    vector.reset(seed=0)
    for a in actions(2, 2, 200):
        *_, terminated, truncated, _ = vector.step(a)
        done = terminated | truncated
        if done.any():
            break
    assert done.any()
    nan = np.zeros((2, 9), np.float32)
    nan[done] = np.nan
    vector.step(nan)  # the ended env resets
    with pytest.raises(ValueError, match="finite"):
        vector.step(nan)  # now it steps
