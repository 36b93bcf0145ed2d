"""``FlexProbeLanding-v0`` as a native vector environment: N probes stepped in one compiled call.

``gym.make_vec("FlexProbeLanding-v0", num_envs=N, vectorization_mode="vector_entry_point", **kwargs)``
returns :class:`FlexProbeLandingVector`. Each sub-environment is a :class:`FlexProbeLanding`
(same keyword arguments, same reset draws, rewards and ends), but their probes are the rows of one
backend of N rows (:mod:`flexland_env.envs.backends`; the rigid rung's advances all N in compiled code
spread over threads, the kernel releasing the GIL) instead of one Python ``step`` after another, and
their episodes the rows of one :class:`flexland_env.envs.episodes.Episodes`, whose throttle, observation and
judgement run once per step over all stepping rows. Only resets (drawing a start) and the
landing metrics at an episode's end are per sub-environment. Episode i of a vector env reset
with ``seed`` equals a single env reset with ``seed + i`` (as ``SyncVectorEnv`` seeds them),
bit for bit.

Needs the rigid rung (``scene.probe.model: rigid``, the env default); for the flexible chassis
use ``vectorization_mode="sync"``. Autoreset: ``AutoresetMode.NEXT_STEP`` (Gymnasium's default):
the step after an episode ends resets that sub-environment and returns its first observation
with reward 0 and neither flag set; ``reset(options={"reset_mask": mask})`` resets only the
masked ones (what an SB3 adapter does right after an episode ends). Infos are Gymnasium's dict
of arrays with ``_key`` masks.
"""

from __future__ import annotations

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from .episodes import Episodes
from .landing import FlexProbeLanding
from .reward import TERMS
from .step_kernels import RUNNING


def batch_infos(infos: list[dict]) -> dict:
    """One info dict per sub-environment batched the way ``VectorEnv._add_info`` batches them one at a time
    (an array per key, typed by the first env that has it, with its ``_key`` mask; dicts batched
    alike, recursively), built key by key instead of env by env."""
    n = len(infos)
    batched: dict = {}
    for key in dict.fromkeys(k for info in infos for k in info):
        present = [i for i, info in enumerate(infos) if key in info]
        first = infos[present[0]][key]
        if isinstance(first, dict):
            array = batch_infos([info.get(key, {}) for info in infos])
        else:
            if type(first) in (int, float, bool) or isinstance(first, np.number):
                array = np.zeros(n, dtype=type(first))
            elif isinstance(first, np.ndarray):
                array = np.zeros((n, *first.shape), dtype=first.dtype)
            else:
                array = np.full(n, None, dtype=object)
            for i in present:
                array[i] = infos[i][key]
        mask = np.zeros(n, dtype=np.bool_)
        mask[present] = True
        batched[key], batched[f"_{key}"] = array, mask
    return batched


class FlexProbeLandingVector(VectorEnv):
    """N ``FlexProbeLanding`` environments whose rigid probes step together (see the module docstring).

    Arguments: ``num_envs`` and the keyword arguments of :class:`FlexProbeLanding` (``config``,
    ``overrides``, ``paper_case``, ``render_mode``); ``threads`` (default: the CPU count, at
    most ``num_envs``) sets how many threads advance the probes.
    """

    metadata = {"render_modes": ["rgb_array"], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 1, threads: int | None = None, **kwargs):
        if not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs={num_envs!r}: must be a positive integer")
        self.num_envs = int(num_envs)
        self.envs = [FlexProbeLanding(**kwargs) for _ in range(self.num_envs)]
        first = self.envs[0]
        #: the probes of all sub-environments, row i env i's (ConfigError for a model that steps one probe at a time)
        self.backend = first.backend.stack([env.backend for env in self.envs], threads=threads)
        self.episodes = Episodes(first.config, first.scene.simulation.rest_speed, first.scene.simulation.rest_duration,
                                 self.num_envs, first.n_blocks)
        for i, env in enumerate(self.envs):
            env.attach(self.backend, self.episodes, i)
        self.render_mode = first.render_mode
        self.single_action_space = first.action_space
        self.single_observation_space = first.observation_space
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.spec = None
        self._needs_reset = np.zeros(self.num_envs, dtype=np.bool_)
        self._observations = np.zeros((self.num_envs, *self.single_observation_space.shape), dtype=np.float32)

    def reset(self, *, seed: int | list[int | None] | None = None, options: dict | None = None):
        """Reset every sub-environment, or those of ``options["reset_mask"]`` (a bool per env).

        ``seed``: an int s seeds sub-environment i with s + i; a list gives one seed (or None)
        each; None draws fresh seeds.
        """
        if seed is None or isinstance(seed, (int, np.integer)):
            super().reset(seed=seed)
            seeds = [None if seed is None else int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed: got {len(seeds)} seeds for {self.num_envs} environments")
        options = dict(options or {})
        mask = np.asarray(options.pop("reset_mask", np.ones(self.num_envs, dtype=np.bool_)))
        if mask.shape != (self.num_envs,) or mask.dtype != np.bool_:
            raise ValueError(f"options['reset_mask'] must be a bool array of shape ({self.num_envs},), got {mask!r}")
        infos: list[dict] = [{} for _ in range(self.num_envs)]
        for i in np.flatnonzero(mask):
            self._observations[i], infos[i] = self.envs[i].reset(seed=seeds[i], options=options or None)
        self._needs_reset[mask] = False
        return self._observations.copy(), batch_infos(infos)

    def step(self, actions):
        """One step of every sub-environment: the throttles, the advance of all probes and the step's judgement
        each run once over all the stepping rows (:class:`flexland_env.envs.episodes.Episodes`); the
        sub-environments whose episode ended at the last step are reset instead."""
        actions = np.asarray(actions)
        if actions.shape != self.action_space.shape:
            raise ValueError(f"actions must have shape {self.action_space.shape} (num_envs x 9 throttles), "
                             f"got shape {actions.shape}")
        episodes, backend, n = self.episodes, self.backend, self.num_envs
        stepping = ~self._needs_reset
        rows = np.flatnonzero(stepping)
        if not episodes.running[rows].all():
            raise RuntimeError("call reset() before step()")
        if not np.all(np.isfinite(actions[rows])):  # the actions of envs being reset are not used
            bad = sorted({int(rows[j]) for j in np.argwhere(~np.isfinite(actions[rows]))[:, 0]})
            raise ValueError(f"actions must be finite, got non-finite throttles for environments {bad}")
        force, impulse = episodes.throttle(rows, actions[rows])
        backend.set_jets(rows, force)
        backend.advance(episodes.until(np.arange(n)), stepping)
        quantities, elastic = backend.read(rows, episodes.frames, episodes.sites)  # every stepped probe's at once
        failed = backend.failed(rows)
        step = episodes.finish(rows, quantities, elastic, impulse, failed, backend.time(rows),
                               lambda i: self.envs[i].metrics().overturned, samples=backend.needs_samples)
        rewards = np.zeros(n)
        terminated = np.zeros(n, dtype=np.bool_)
        truncated = np.zeros(n, dtype=np.bool_)
        outcome = np.full(n, RUNNING, dtype=np.int64)
        spent = np.zeros(n)
        self._observations[rows] = step["observation"]
        rewards[rows], terminated[rows], truncated[rows] = step["reward"], step["terminated"], step["truncated"]
        outcome[rows], spent[rows] = step["outcome"], impulse
        for i in np.flatnonzero(self._needs_reset):
            self._observations[i], _ = self.envs[i].reset()
        ended = terminated | truncated
        extras: list[dict] = [{} for _ in range(n)]  # the rare entries: landing metrics and failures
        for j in np.flatnonzero(ended[rows]):
            i = rows[j]
            extras[i]["landing"] = self.envs[i].metrics().as_dict()
            if failed[j]:
                extras[i]["failure"] = backend.failure(i)
            elif j in step["non_finite"]:
                extras[i]["failure"] = f"non-finite observation: {step['non_finite'][j]}"
        terms: dict = {}
        if len(rows):
            for name in TERMS:
                terms[name] = np.zeros(n)
                terms[name][rows] = step["terms"][name]
                terms[f"_{name}"] = stepping.copy()
        infos = {}
        for key, value in episodes.infos(np.arange(n), backend.time(np.arange(n)), outcome, spent, terms).items():
            infos[key], infos[f"_{key}"] = value, np.ones(n, dtype=np.bool_)
        infos.update(batch_infos(extras))
        self._needs_reset = ended
        return self._observations.copy(), rewards, terminated, truncated, infos

    def render(self):
        """A tuple of every sub-environment's picture (``render_mode="rgb_array"``), else None."""
        if self.render_mode != "rgb_array":
            return None
        return tuple(env.render() for env in self.envs)

    def close_extras(self, **kwargs):
        for env in self.envs:
            env.close()
