"""The PPO run configuration (``configs/ppo.yaml``), validated at load, and the vector envs it builds.

Unknown keys are refused and a wrong value fails naming the field (``ConfigError``, the scene
files' rules of :mod:`flexland_env.config`). ``--set ppo.gamma=0.99``-style overrides are dotted
fields over the file.
"""

from __future__ import annotations

import dataclasses
import math
import os
from pathlib import Path

import gymnasium as gym
import yaml
from gymnasium.vector import AutoresetMode

from flexland_env.config import ConfigError, apply_overrides, build, config_path, read_yaml, require, require_choice
from flexland_env.envs.config import _flatten, load_env_config

from .sb3_vec import GymnasiumVecEnv

ENV_ID = "FlexProbeLanding-v0"
VECTORIZATION_MODES = ("vector_entry_point", "sync", "async")


def _positive_int(field: str, value) -> None:
    require(isinstance(value, int) and not isinstance(value, bool) and value > 0, field, value, "an integer > 0")


def _finite(field: str, value, low: float, high: float, closed_low: bool = True) -> None:
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
    ok = ok and (low <= value if closed_low else low < value) and value <= high
    require(ok, field, value, f"a number in {'[' if closed_low else '('}{low}, {high}]")


@dataclasses.dataclass(frozen=True)
class EnvSection:
    """config: an env YAML (None: the env's defaults); overrides: its dotted fields (``time_limit``,
    ``scene.probe.model``, ...), as for ``gym.make("FlexProbeLanding-v0", overrides=...)``."""

    config: str | None = None
    overrides: dict = dataclasses.field(default_factory=dict)

    def __post_init__(self) -> None:
        require(self.config is None or isinstance(self.config, str), "env.config", self.config,
                "an env YAML, the name of a built-in one, or null")
        require(isinstance(self.overrides, dict), "env.overrides", self.overrides, "a mapping of env fields")
        if (self.config is None or isinstance(self.config, str)) and isinstance(self.overrides, dict):
            try:  # the env this section builds, checked before a run writes anything
                load_env_config(self.config, _flatten(self.overrides))
            except ConfigError as exc:
                raise ConfigError(f"env (env.config, env.overrides): {exc}") from None

    def kwargs(self) -> dict:
        """Keyword arguments of ``gym.make`` / ``gym.make_vec`` (nested overrides flattened to dotted fields)."""
        return {"config": self.config, "overrides": _flatten(self.overrides)}


@dataclasses.dataclass(frozen=True)
class PPOSection:
    """Stable-Baselines3 PPO hyperparameters (names as in ``stable_baselines3.PPO``); ``net_arch``
    the hidden layer widths of the policy and value MLPs; ``log_std_init`` the initial log standard
    deviation of the Gaussian actions."""

    learning_rate: float = 3e-4
    n_steps: int = 256
    batch_size: int = 256
    n_epochs: int = 10
    gamma: float = 0.995
    gae_lambda: float = 0.95
    clip_range: float = 0.2
    ent_coef: float = 0.0
    vf_coef: float = 0.5
    max_grad_norm: float = 0.5
    target_kl: float | None = 0.03
    net_arch: tuple = (64, 64)
    log_std_init: float = -1.0

    def __post_init__(self) -> None:
        _finite("ppo.learning_rate", self.learning_rate, 0.0, 1.0, closed_low=False)
        for name in ("n_steps", "batch_size", "n_epochs"):
            _positive_int(f"ppo.{name}", getattr(self, name))
        for name in ("gamma", "gae_lambda"):
            _finite(f"ppo.{name}", getattr(self, name), 0.0, 1.0)
        _finite("ppo.clip_range", self.clip_range, 0.0, 1.0, closed_low=False)
        _finite("ppo.ent_coef", self.ent_coef, 0.0, 1.0)
        _finite("ppo.vf_coef", self.vf_coef, 0.0, 10.0)
        _finite("ppo.max_grad_norm", self.max_grad_norm, 0.0, 1e3, closed_low=False)
        if self.target_kl is not None:
            _finite("ppo.target_kl", self.target_kl, 0.0, 1.0, closed_low=False)
        require(isinstance(self.net_arch, (list, tuple)) and len(self.net_arch) > 0
                and all(isinstance(w, int) and w > 0 for w in self.net_arch), "ppo.net_arch", self.net_arch,
                "a non-empty list of positive layer widths")
        object.__setattr__(self, "net_arch", tuple(self.net_arch))  # YAML gives a list; compare by value
        _finite("ppo.log_std_init", self.log_std_init, -10.0, 2.0)


@dataclasses.dataclass(frozen=True)
class NormalizeSection:
    """VecNormalize: running mean/variance of the observations and of the discounted return, clipped
    to +-clip_obs and +-clip_reward (in standard deviations)."""

    observation: bool = True
    reward: bool = True
    clip_obs: float = 10.0
    clip_reward: float = 10.0

    def __post_init__(self) -> None:
        for name in ("observation", "reward"):
            require(isinstance(getattr(self, name), bool), f"normalize.{name}", getattr(self, name), "true or false")
        for name in ("clip_obs", "clip_reward"):
            _finite(f"normalize.{name}", getattr(self, name), 0.0, 1e6, closed_low=False)


@dataclasses.dataclass(frozen=True)
class EvaluationSection:
    """Periodic deterministic evaluation on a separate vector env of ``n_envs`` envs: ``episodes``
    episodes every ``every_steps`` training steps."""

    every_steps: int = 100_000
    episodes: int = 8
    n_envs: int = 4

    def __post_init__(self) -> None:
        for name in ("every_steps", "episodes", "n_envs"):
            _positive_int(f"evaluation.{name}", getattr(self, name))


@dataclasses.dataclass(frozen=True)
class CheckpointSection:
    """A checkpoint (model, VecNormalize statistics, progress JSON) every ``every_steps`` training
    steps; the newest ``keep`` are kept."""

    every_steps: int = 50_000
    keep: int = 3

    def __post_init__(self) -> None:
        _positive_int("checkpoint.every_steps", self.every_steps)
        _positive_int("checkpoint.keep", self.keep)


@dataclasses.dataclass(frozen=True)
class RunConfig:
    """A PPO training run. name: the run directory ``runs/NAME``; seed: of the policy, the optimiser
    and the envs (env i starts from seed + i); total_timesteps: env steps over all envs;
    max_wall_seconds: training wall time [s] after which the run stops with a checkpoint (None: no
    limit; summed over resumes); n_envs: training envs; vectorization_mode: how ``gym.make_vec``
    builds them; torch_threads: torch's intra-op threads; device: torch device."""

    name: str = "ppo"
    seed: int = 0
    total_timesteps: int = 3_000_000
    max_wall_seconds: float | None = 3600.0
    n_envs: int = 16
    vectorization_mode: str = "vector_entry_point"
    torch_threads: int = 1
    device: str = "cpu"
    env: EnvSection = dataclasses.field(default_factory=EnvSection)
    ppo: PPOSection = dataclasses.field(default_factory=PPOSection)
    normalize: NormalizeSection = dataclasses.field(default_factory=NormalizeSection)
    evaluation: EvaluationSection = dataclasses.field(default_factory=EvaluationSection)
    checkpoint: CheckpointSection = dataclasses.field(default_factory=CheckpointSection)

    def __post_init__(self) -> None:
        require(isinstance(self.name, str) and self.name and "/" not in self.name and not self.name.startswith("."),
                "name", self.name, "a non-empty directory name without '/'")
        require(isinstance(self.seed, int) and not isinstance(self.seed, bool) and self.seed >= 0, "seed", self.seed,
                "an integer >= 0")
        _positive_int("total_timesteps", self.total_timesteps)
        if self.max_wall_seconds is not None:
            _finite("max_wall_seconds", self.max_wall_seconds, 0.0, 1e9, closed_low=False)
        _positive_int("n_envs", self.n_envs)
        require_choice("vectorization_mode", self.vectorization_mode, VECTORIZATION_MODES)
        _positive_int("torch_threads", self.torch_threads)
        require(isinstance(self.device, str), "device", self.device, "a torch device name such as 'cpu'")
        require((self.n_envs * self.ppo.n_steps) % self.ppo.batch_size == 0, "ppo.batch_size", self.ppo.batch_size,
                f"a divisor of n_envs x ppo.n_steps = {self.n_envs * self.ppo.n_steps}")

    def as_dict(self) -> dict:
        """Plain mapping (lists, not tuples) that :func:`load_run_config` reads back."""
        def plain(value):
            if isinstance(value, dict):
                return {k: plain(v) for k, v in value.items()}
            if isinstance(value, (list, tuple)):
                return [plain(v) for v in value]
            return value
        return plain(dataclasses.asdict(self))

    def dump(self, path: str | Path) -> None:
        """Write the config as YAML, atomically (a temporary file renamed over ``path``)."""
        path = Path(path)
        tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
        tmp.write_text(yaml.safe_dump(self.as_dict(), sort_keys=False))
        os.replace(tmp, path)


def load_run_config(path: str | Path | None, overrides: dict | None = None) -> RunConfig:
    """Load a PPO run YAML (a file or a built-in config's name, e.g. "ppo"; None: the defaults) and apply
    dotted ``overrides``; errors start with "PPO config" and name every wrong field.

    ``env.config`` is taken relative to the YAML's folder when such a file is there (else as given: a path
    from the current folder or a built-in config's name).
    """
    where = "PPO config" if path is None else f"PPO config {path}"
    if path is not None:
        path = config_path(path, "PPO config")
    data = read_yaml(path, "PPO config") if path is not None else {}
    try:
        if overrides:
            apply_overrides(data, dict(overrides))
        env = data.get("env")
        if path is not None and isinstance(env, dict) and isinstance(env.get("config"), str):
            env_file = Path(env["config"]).expanduser()
            beside = env_file if env_file.is_absolute() else Path(path).parent / env_file
            if beside.is_file():
                env["config"] = str(beside.resolve())
        return build(RunConfig, data, label=where)
    except ConfigError as exc:
        raise ConfigError(str(exc) if str(exc).startswith(where) else f"{where}: {exc}") from None


def make_vector_env(cfg: RunConfig, num_envs: int) -> GymnasiumVecEnv:
    """``num_envs`` FlexProbeLanding envs as an SB3 VecEnv, built the way ``cfg.vectorization_mode`` says
    ("vector_entry_point": the env's native batched form; "sync"/"async": Gymnasium's, same-step autoreset)."""
    mode = cfg.vectorization_mode
    per_env = {} if mode == "vector_entry_point" else {"vector_kwargs": {"autoreset_mode": AutoresetMode.SAME_STEP}}
    venv = gym.make_vec(ENV_ID, num_envs=num_envs, vectorization_mode=mode, **per_env, **cfg.env.kwargs())
    return GymnasiumVecEnv(venv)
