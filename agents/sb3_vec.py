"""Stable-Baselines3's ``VecEnv`` interface over any Gymnasium ``VectorEnv``.

SB3 (2.x) steps its own ``VecEnv`` type and does not accept Gymnasium's vector environments. The
two differ in three ways that :class:`GymnasiumVecEnv` bridges:

* **Autoreset.** SB3 expects a finished sub-environment to be reset inside the step that ended
  it: the step returns the *new* episode's first observation, ``done=True``, and the last
  observation of the old episode in ``info["terminal_observation"]``. A Gymnasium vector env
  declares its behaviour in ``metadata["autoreset_mode"]``:

  - ``SAME_STEP``: already so; the last observation and info come in ``infos["final_obs"]`` and
    ``infos["final_info"]``.
  - ``NEXT_STEP`` (Gymnasium's default, assumed with a warning when the key is missing) and
    ``DISABLED``: the step returns the last observation; the adapter then resets the finished
    sub-environments at once with ``reset(options={"reset_mask": done})`` (Gymnasium's partial
    reset, which also cancels the pending next-step reset), so the vector env must support it; one
    that resets the other sub-environments too is detected and stops the run with an error.
* **Infos.** Gymnasium returns one dict of arrays with ``"_key"`` masks; SB3 one dict per
  sub-environment. ``info["TimeLimit.truncated"]`` is ``truncated and not terminated`` (SB3
  bootstraps the value of such steps).
* **Seeds.** ``seed(s)`` (SB3 calls it from ``model.set_random_seed``) gives sub-environment i the
  seed ``s + i`` at the next ``reset()``, as SB3's own vector envs do (passed to Gymnasium as the
  int ``s``, which means the same); later episodes continue each sub-environment's generator.

Only ``Box`` observation spaces are handled (FlexProbeLanding's); others raise ``TypeError``.
"""

from __future__ import annotations

import warnings
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env import VecEnv


def autoreset_mode(venv: gym.vector.VectorEnv) -> AutoresetMode:
    """The vector env's declared autoreset mode (NEXT_STEP, with a warning, when it declares none)."""
    declared = venv.metadata.get("autoreset_mode")
    if declared is None:
        warnings.warn(f"{venv} declares no metadata['autoreset_mode']; assuming NEXT_STEP (Gymnasium's default)",
                      stacklevel=3)
        return AutoresetMode.NEXT_STEP
    try:
        return AutoresetMode(declared)
    except ValueError:
        raise ValueError(f"metadata['autoreset_mode']={declared!r}: must be one of "
                         f"{[m.value for m in AutoresetMode]}") from None


def split_infos(infos: dict, num_envs: int) -> list[dict]:
    """Gymnasium's batched info dict (arrays with ``"_key"`` masks, nested dicts alike) as one dict per env."""
    out: list[dict] = [{} for _ in range(num_envs)]
    for key, value in infos.items():
        if key.startswith("_") and key[1:] in infos:
            continue
        mask = infos.get(f"_{key}", np.ones(num_envs, dtype=bool))
        per_env = split_infos(value, num_envs) if isinstance(value, dict) else value
        for i in np.flatnonzero(mask):
            item = per_env[i]
            out[i][key] = item.item() if isinstance(item, np.generic) else item
    return out


class GymnasiumVecEnv(VecEnv):
    """SB3 ``VecEnv`` over the Gymnasium vector env ``venv`` (see the module docstring)."""

    def __init__(self, venv: gym.vector.VectorEnv):
        if not isinstance(venv, gym.vector.VectorEnv):
            raise TypeError(f"venv must be a gymnasium.vector.VectorEnv, got {type(venv).__name__}")
        if not isinstance(venv.single_observation_space, gym.spaces.Box):
            raise TypeError(f"only Box observation spaces are supported, got {venv.single_observation_space}")
        self.venv = venv
        self.mode = autoreset_mode(venv)
        self._actions: np.ndarray | None = None
        super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)

    # ------------------------------------------------------------------ stepping
    def reset(self) -> np.ndarray:
        seeds = _as_gymnasium_seed(self._seeds)
        options = self._options[0] if self._options[0] else None
        if any(o != self._options[0] for o in self._options):
            raise ValueError("per-environment reset options differ; a Gymnasium vector env takes one options dict")
        obs, infos = self.venv.reset(seed=seeds, options=options)
        self.reset_infos = split_infos(infos, self.num_envs)
        self._reset_seeds()
        self._reset_options()
        return np.asarray(obs)

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self):
        if self._actions is None:
            raise RuntimeError("step_wait() without step_async()")
        obs, rewards, terminated, truncated, infos = self.venv.step(self._actions)
        self._actions = None
        obs = np.array(obs)
        terminated, truncated = np.asarray(terminated, dtype=bool), np.asarray(truncated, dtype=bool)
        dones = terminated | truncated
        if self.mode is AutoresetMode.SAME_STEP:
            final_obs, final_info = infos.pop("final_obs", None), infos.pop("final_info", None)
            infos.pop("_final_obs", None), infos.pop("_final_info", None)
            per_env = split_infos(infos, self.num_envs)
            finals = split_infos(final_info, self.num_envs) if final_info is not None else per_env
            for i in np.flatnonzero(dones):
                self.reset_infos[i] = per_env[i]  # the new episode's reset info
                per_env[i] = {**finals[i], "terminal_observation": np.asarray(final_obs[i])}
        else:
            per_env = split_infos(infos, self.num_envs)
            if dones.any():
                for i in np.flatnonzero(dones):
                    per_env[i]["terminal_observation"] = obs[i].copy()
                new_obs, reset_infos = self.venv.reset(options={"reset_mask": dones.copy()})
                new_obs, reset_infos = np.asarray(new_obs), split_infos(reset_infos, self.num_envs)
                if not np.array_equal(new_obs[~dones], obs[~dones]):
                    raise RuntimeError(f"{type(self.venv).__name__} ignored options['reset_mask']: a partial reset "
                                       f"changed sub-environments that had not ended; a {self.mode.name} vector env "
                                       f"must support Gymnasium's partial reset (or declare SAME_STEP autoreset)")
                for i in np.flatnonzero(dones):
                    obs[i] = new_obs[i]
                    self.reset_infos[i] = reset_infos[i]
        for i in range(self.num_envs):
            per_env[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
        return obs, np.asarray(rewards, dtype=np.float32), dones, per_env

    def close(self) -> None:
        self.venv.close()

    def get_images(self):
        frames = self.venv.render()
        return [None] * self.num_envs if frames is None else list(frames)

    # ------------------------------------------------------------------ attributes
    def _indices(self, indices) -> list[int]:
        return list(self._get_indices(indices))

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        """Per-env attributes where the vector env has ``get_attr`` (Sync/Async), else its own, repeated."""
        idx = self._indices(indices)
        if hasattr(self.venv, "get_attr"):
            values = self.venv.get_attr(attr_name)
            return [values[i] for i in idx]
        return [getattr(self.venv, attr_name)] * len(idx)

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        if not hasattr(self.venv, "set_attr"):
            raise AttributeError(f"{type(self.venv).__name__} has no per-environment set_attr")
        if indices is not None and sorted(self._indices(indices)) != list(range(self.num_envs)):
            raise ValueError("set_attr on a Gymnasium vector env sets every sub-environment; pass indices=None")
        self.venv.set_attr(attr_name, value)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list[Any]:
        if not hasattr(self.venv, "call"):
            raise AttributeError(f"{type(self.venv).__name__} has no per-environment call()")
        results = self.venv.call(method_name, *method_args, **method_kwargs)
        return [results[i] for i in self._indices(indices)]

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices=None) -> list[bool]:
        envs = getattr(self.venv, "envs", None)  # SyncVectorEnv holds its envs; others cannot be asked
        idx = self._indices(indices)
        if envs is None:
            return [False] * len(idx)
        return [_is_wrapped(envs[i], wrapper_class) for i in idx]


def _as_gymnasium_seed(seeds: list) -> int | list | None:
    """SB3's per-env seeds as Gymnasium's ``reset(seed=...)``: None, an int s (env i gets s + i) when they are
    consecutive (every vector env takes that form), else the list."""
    if all(s is None for s in seeds):
        return None
    if all(s is not None for s in seeds) and list(seeds) == list(range(seeds[0], seeds[0] + len(seeds))):
        return int(seeds[0])
    return list(seeds)


def _is_wrapped(env: gym.Env, wrapper_class: type[gym.Wrapper]) -> bool:
    while isinstance(env, gym.Wrapper):
        if isinstance(env, wrapper_class):
            return True
        env = env.env
    return False
