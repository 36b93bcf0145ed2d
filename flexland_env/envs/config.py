"""Typed configuration of :class:`~flexland_env.envs.landing.FlexProbeLanding`, validated at load.

The defaults below are the environment's defaults; ``configs/env_default.yaml`` writes the same
values out with their reasons (a test keeps the two equal). Like the scene files
(:mod:`flexland_env.config`), unknown keys are refused and a wrong value fails naming the field,
its value and the allowed range.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

from ..config import ConfigError, apply_overrides, build, read_yaml, require, require_positive
from .backends import ESCAPE_ALTITUDE

#: the env's default scene fields: the rigid rung (the probe as one rigid body, stepped by
#: flexland_env.envs.backends.RigidBackend; a hundred times faster than the flexible chassis, and a different
#: task: docs/ENV.md) on the coarse chassis (its 60 hull points touch the ground), and a rest test an episode can reach
#: (3 mm/s for 5 s), its contact step 0.7 of its stability limit (docs/ENV.md, "Restitution"). The flexible chassis:
#: overrides={"scene.probe.model": "flexible"} (with "scene.integrator.safety": 0.5 for the scene's own step).
_DEFAULT_SCENE = {"probe": {"edge_length": 0.15, "model": "rigid"}, "integrator": {"safety": 0.7},
                  "simulation": {"rest_speed": 0.003, "rest_duration": 5.0}}


def _range(field: str, value, low: float = 0.0) -> None:
    require(isinstance(value, (list, tuple)) and len(value) == 2
            and all(isinstance(v, (int, float)) and math.isfinite(v) for v in value)
            and low <= value[0] <= value[1], field, value, f"[low, high] with {low} <= low <= high")


def _non_negative(field: str, value) -> None:
    require(isinstance(value, (int, float)) and math.isfinite(value) and value >= 0, field, value,
            "a finite number >= 0")


@dataclasses.dataclass(frozen=True)
class ThrusterConfig:
    """The jets on the three mass blocks.

    Each block carries three pairs of opposed cold-gas thrusters along the landing site's
    tangent1, tangent2 and normal; one action component throttles one pair (-1 .. 1) up to
    ``max_thrust`` [N]. ``total_impulse`` [N s] is the whole probe's propellant budget; the sum
    of the thrusters' |force| x time is drawn from it and thrust is cut when it is spent.
    """

    max_thrust: float = 1.0
    total_impulse: float = 333.0

    def __post_init__(self) -> None:
        require_positive("thrusters.max_thrust", self.max_thrust)
        _non_negative("thrusters.total_impulse", self.total_impulse)


@dataclasses.dataclass(frozen=True)
class RewardConfig:
    """Weights of the reward terms (formula in the FlexProbeLanding docstring).

    settle_bonus and failure_penalty are paid once; drift [1/m] weighs the change of the
    horizontal distance from the site; speed [s/m per s] the centre-of-mass speed times the
    control interval; propellant [1/(N s)] the impulse spent.
    """

    settle_bonus: float = 100.0
    failure_penalty: float = 100.0
    drift: float = 10.0
    speed: float = 1.0
    propellant: float = 0.05

    def __post_init__(self) -> None:
        for name in ("settle_bonus", "failure_penalty", "drift", "speed", "propellant"):
            _non_negative(f"reward.{name}", getattr(self, name))


@dataclasses.dataclass(frozen=True)
class ResetConfig:
    """The reset distribution, in the local surface frame of the drawn landing site.

    height [m]: chassis-centre height above the site, uniform in [low, high];
    lateral_offset [m]: horizontal start offset, uniform over a disk of this radius;
    descent_speed [m/s]: speed towards the surface, uniform in [low, high];
    lateral_speed [m/s]: horizontal speed, uniform over a disk of this radius;
    tilt [deg]: angle of the chassis normal from the site normal, uniform in [0, tilt] about a
    uniformly drawn horizontal axis (the yaw about the normal is uniform);
    spin [rad/s]: each component of the angular velocity relative to the asteroid, uniform in
    [-spin, spin];
    site_angle [deg]: the landing site is drawn uniformly over the spherical cap of this
    half-angle around the scene's site (the surface point below the scene's start);
    materials: chassis materials (presets or Young's moduli [Pa]) drawn with equal probability.
    """

    height: tuple = (0.2, 0.6)
    lateral_offset: float = 1.0
    descent_speed: tuple = (0.0, 0.1)
    lateral_speed: float = 0.05
    tilt: float = 10.0
    spin: float = 0.01
    site_angle: float = 30.0
    materials: tuple = ("silicone_rubber", 2.0e6)

    def __post_init__(self) -> None:
        _range("reset.height", self.height)
        _range("reset.descent_speed", self.descent_speed)
        for name in ("lateral_offset", "lateral_speed", "spin"):
            _non_negative(f"reset.{name}", getattr(self, name))
        require(isinstance(self.tilt, (int, float)) and 0 <= self.tilt <= 180, "reset.tilt", self.tilt,
                "in [0, 180] degrees")
        require(isinstance(self.site_angle, (int, float)) and 0 <= self.site_angle < 90, "reset.site_angle",
                self.site_angle, "in [0, 90) degrees")
        require(isinstance(self.materials, (list, tuple)) and len(self.materials) > 0, "reset.materials",
                self.materials, "a non-empty list of chassis materials")


@dataclasses.dataclass(frozen=True)
class EnvConfig:
    """FlexProbeLanding's settings.

    scene_file: scene YAML (None: the built-in default scene); scene: a mapping of scene
    fields merged over it (e.g. ``{probe: {edge_length: 0.15}}``); control_interval [s] of
    simulated time per env step; time_limit [s] of an episode; escape_altitude [m] of the
    centre of mass above the surface beyond which the probe has escaped (default: the landing
    metrics' ``ESCAPE_ALTITUDE``, 500 m); paper_case: reset to
    the scene's own initial state and material (the paper's case on the default scene) instead
    of drawing from ``reset``.
    """

    scene_file: str | None = None
    scene: dict = dataclasses.field(default_factory=lambda: _deep_copy(_DEFAULT_SCENE))
    control_interval: float = 0.5
    time_limit: float = 300.0
    escape_altitude: float = ESCAPE_ALTITUDE
    paper_case: bool = False
    thrusters: ThrusterConfig = dataclasses.field(default_factory=ThrusterConfig)
    reward: RewardConfig = dataclasses.field(default_factory=RewardConfig)
    reset: ResetConfig = dataclasses.field(default_factory=ResetConfig)

    def __post_init__(self) -> None:
        require(self.scene_file is None or Path(self.scene_file).is_file(), "scene_file", self.scene_file,
                "an existing scene YAML or null")
        require(isinstance(self.scene, dict), "scene", self.scene, "a mapping of scene fields")
        require_positive("control_interval", self.control_interval)
        require_positive("time_limit", self.time_limit)
        require(self.time_limit >= self.control_interval, "time_limit", self.time_limit,
                f"at least control_interval ({self.control_interval} s)")
        require_positive("escape_altitude", self.escape_altitude)
        require(isinstance(self.paper_case, bool), "paper_case", self.paper_case, "true or false")

    def scene_overrides(self) -> dict:
        """``scene`` as the dotted overrides :func:`flexland_env.config.load_scene` takes."""
        return _flatten(self.scene)


def _flatten(mapping: dict, prefix: str = "") -> dict:
    flat = {}
    for key, value in mapping.items():
        dotted = f"{prefix}{key}"
        if isinstance(value, dict):
            flat.update(_flatten(value, dotted + "."))
        else:
            flat[dotted] = value
    return flat


def _as_tuples(data):
    """YAML lists as tuples (the dataclasses are frozen and compared by value)."""
    if isinstance(data, dict):
        return {k: v if k == "scene" else _as_tuples(v) for k, v in data.items()}
    if isinstance(data, list):
        return tuple(_as_tuples(v) for v in data)
    return data


def load_env_config(path: str | Path | None = None, overrides: dict | None = None) -> EnvConfig:
    """Load an env YAML (None: the defaults) and apply dotted ``overrides``
    (``{"reset.height": [1, 2], "scene.probe.edge_length": 0.2}``); errors name the field."""
    where = str(path) if path is not None else "env defaults"
    data = read_yaml(path) if path is not None else {}
    if path is not None and isinstance(data.get("scene_file"), str):
        scene = Path(data["scene_file"]).expanduser()
        data["scene_file"] = str(scene if scene.is_absolute() else (Path(path).parent / scene).resolve())
    scene = data.get("scene", _DEFAULT_SCENE)
    data["scene"] = _deep_copy(scene) if isinstance(scene, dict) else scene
    try:
        if overrides:
            apply_overrides(data, dict(overrides))
        return build(EnvConfig, _as_tuples(data))
    except ConfigError as exc:
        raise ConfigError(f"{where}: {exc}") from None


def _deep_copy(mapping: dict) -> dict:
    """A copy of a nested mapping (so overrides never change the original)."""
    return {k: _deep_copy(v) if isinstance(v, dict) else v for k, v in mapping.items()}
