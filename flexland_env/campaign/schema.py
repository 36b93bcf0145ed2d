"""The campaign file: what to land, how often, from which distributions, and how to judge it.

A campaign file (``configs/campaign_*.yaml``) is validated at load like a scene file: unknown keys are
refused and a wrong value fails with :class:`flexland_env.config.ConfigError` naming the field. Fields:

* ``name``: a label for the outputs.
* ``model``: the fidelity rung. ``probe``: ``rigid`` (one rigid body touching at its hull) or
  ``flexible`` (the discrete shell); ``edge_length`` [m]: the chassis mesh; ``surface``: the surface
  rung (``spherical_harmonics``, ``grid``, ``mesh``, ``plane``: scene field ``asteroid.surface.model``).
* ``engine``: how the landings are stepped. ``auto``: the batched landers (``landers_class``) for the
  rigid probe, one :class:`flexland_env.dynamics.Simulator` per landing for the flexible one;
  ``landers``: always ``landers_class`` (``module:Class``, built as ``Class(scene_model, n, threads=1)``
  with the interface of :class:`flexland_env.dynamics.steppers.landers.Landers`, whose ``reset`` takes each
  landing's ``contact_model``); ``simulator``: always the simulator.
* ``scene_file`` (null: the built-in default scene) and ``scene``: scene fields set over it, nested.
* ``controller``: ``passive`` (every jet off), or ``policy NAME``: a trained policy flies each landing in the env
  (:class:`flexland_env.envs.landing.FlexProbeLanding`, reset at the landing's release state and site, the
  policy's own env settings with the campaign's scene and time limit, its control interval the sampling
  interval); NAME is a committed policy (``ppo50``) or a policy directory written by ``flexland train``
  (``model.zip``, ``vecnormalize.pkl``, ``config.yaml``). ``engine`` and ``sample_interval`` apply to the
  passive probe only.
* ``landings``: how many; ``seed``: landing i depends only on (seed, i); ``sampling``: ``random`` or
  ``sobol`` (:mod:`flexland_env.campaign.distributions`).
* ``time_limit`` [s] of simulated time per landing; ``sample_interval`` [s]: how often the probe's
  state is sampled for the landing metrics (rest test, overturn) on the batched landers.
* ``batch``: landings per task (a task is one unit of work for a worker and one chunk file).
* ``outcomes``: ``success_radius`` [m]: a settled landing whose rest point lies within this horizontal
  distance of the site counts as a success (null: every settled landing does).
* ``parameters``: a mapping from a parameter name to a distribution or a constant
  (:mod:`flexland_env.campaign.distributions`). The names are :data:`RELEASE` (the release state and
  site, in the site frame) and ``scene.<dotted scene field>`` for any field of the scene, e.g.
  ``scene.contact.restitution``, ``scene.contact.friction``, ``scene.contact.regolith_young_modulus``,
  ``scene.probe.material``, ``scene.probe.young_modulus``.
"""

from __future__ import annotations

import dataclasses
import importlib
import math
from pathlib import Path

from ..config import ConfigError, load_scene, read_yaml
from ..resources import builtin_policies, builtin_policy
from .distributions import Distribution, parse_distribution

#: the release parameters, their defaults (used when a campaign does not name them) and units. The site
#: lies ``site.angle`` from the scene's site (the surface point below the scene's start) towards
#: ``site.azimuth``; the release point is ``release.height`` above it along its normal and ``release.x``,
#: ``release.y`` along its tangents; velocity and angular velocity are relative to the asteroid in the site
#: frame (``release.vz`` < 0 descends); the chassis normal is tilted ``attitude.tilt`` from the site normal
#: about the horizontal axis at ``attitude.tilt_axis``, after a turn ``attitude.yaw`` about it.
RELEASE = {
    "site.angle": (0.0, "deg"), "site.azimuth": (0.0, "deg"),
    "release.height": (0.4, "m"), "release.x": (0.0, "m"), "release.y": (0.0, "m"),
    "release.vx": (0.0, "m/s"), "release.vy": (0.0, "m/s"), "release.vz": (-0.05, "m/s"),
    "attitude.tilt": (0.0, "deg"), "attitude.tilt_axis": (0.0, "deg"), "attitude.yaw": (0.0, "deg"),
    "rate.x": (0.0, "rad/s"), "rate.y": (0.0, "rad/s"), "rate.z": (0.0, "rad/s"),
}
PROBES = ("rigid", "flexible")
SURFACES = ("spherical_harmonics", "grid", "mesh", "plane")
ENGINES = ("auto", "landers", "simulator")
SAMPLINGS = ("random", "sobol")
#: the controllers: ``passive``, or ``policy NAME`` (see the module docstring).
CONTROLLERS = ("passive", "policy")
#: the files of a policy directory.
POLICY_FILES = ("model.zip", "vecnormalize.pkl", "config.yaml")
#: the batched landers the ``auto`` engine uses for the rigid probe.
DEFAULT_LANDERS = "flexland_env.dynamics.steppers.landers:Landers"
#: the fields of a campaign, in the order they are written out.
FIELDS = ("name", "model", "engine", "landers_class", "scene_file", "scene", "controller", "landings", "seed",
          "sampling", "time_limit", "sample_interval", "batch", "outcomes", "parameters")


def _integer(field: str, value, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        raise ConfigError(f"{field}={value!r}: must be an integer >= {low}")
    return value


def _positive(field: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
        raise ConfigError(f"{field}={value!r}: must be a finite number > 0")
    return float(value)


def _choice(field: str, value, choices: tuple) -> str:
    if value not in choices:
        raise ConfigError(f"{field}={value!r}: must be one of {list(choices)}")
    return value


def _flatten(mapping: dict, prefix: str = "") -> dict:
    flat = {}
    for key, value in mapping.items():
        if isinstance(value, dict):
            flat.update(_flatten(value, f"{prefix}{key}."))
        else:
            flat[f"{prefix}{key}"] = value
    return flat


def load_landers_class(path: str):
    """The class named ``module:Class`` (the batched landers)."""
    module, _, name = path.partition(":")
    try:
        return getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError, ValueError) as error:
        raise ConfigError(f"landers_class={path!r}: cannot be imported ({error})") from None


@dataclasses.dataclass(frozen=True)
class Campaign:
    """A validated campaign (fields: the module docstring). ``parameters`` maps every release parameter
    (defaults filled in) and every named scene parameter to its :class:`Distribution`."""

    name: str
    model: dict
    engine: str
    landers_class: str
    scene_file: str | None
    scene: dict
    controller: str
    landings: int
    seed: int
    sampling: str
    time_limit: float
    sample_interval: float
    batch: int
    outcomes: dict
    parameters: dict

    @property
    def drawn(self) -> list[str]:
        """The names of the drawn (not constant) parameters, in the file's order."""
        return [name for name, d in self.parameters.items() if d.drawn]

    @property
    def batched(self) -> bool:
        """True when the passive landings are stepped by the batched landers."""
        return self.engine == "landers" or (self.engine == "auto" and self.model["probe"] == "rigid")

    @property
    def policy(self) -> str | None:
        """The NAME of ``controller: policy NAME`` (None: the passive probe)."""
        return self.controller.split(None, 1)[1] if self.controller.startswith("policy ") else None

    def scene_overrides(self, values: dict | None = None) -> dict:
        """The dotted scene overrides of the campaign's scene, with a landing's scene parameters ``values``
        (``{"scene.contact.restitution": 0.2, ...}``) set over them."""
        base = {**_flatten(self.scene), "probe.model": self.model["probe"],
                "probe.edge_length": self.model["edge_length"], "asteroid.surface.model": self.model["surface"],
                "simulation.duration": self.time_limit}
        for name, d in self.parameters.items():
            if name.startswith("scene.") and not d.drawn:
                base[name[len("scene."):]] = d.args[0]
        for name, value in (values or {}).items():
            base[name[len("scene."):]] = value
        return base

    def load_scene(self, values: dict | None = None):
        return load_scene(self.scene_file, self.scene_overrides(values))

    def as_dict(self) -> dict:
        """The campaign as a campaign file's mapping (what ``DIR/campaign.yaml`` holds)."""
        out = {name: getattr(self, name) for name in FIELDS}
        out["model"], out["scene"], out["outcomes"] = dict(self.model), dict(self.scene), dict(self.outcomes)
        out["parameters"] = {name: d.describe() for name, d in self.parameters.items()}
        return out


def _model(value) -> dict:
    if not isinstance(value, dict):
        raise ConfigError(f"model={value!r}: must be a mapping with probe, edge_length, surface")
    unknown = sorted(set(value) - {"probe", "edge_length", "surface"})
    if unknown:
        raise ConfigError(f"model: unknown field(s) {unknown}; allowed: ['edge_length', 'probe', 'surface']")
    return {"probe": _choice("model.probe", value.get("probe", "rigid"), PROBES),
            "edge_length": _positive("model.edge_length", value.get("edge_length", 0.15)),
            "surface": _choice("model.surface", value.get("surface", "spherical_harmonics"), SURFACES)}


def _controller(value) -> str:
    """``passive`` or ``policy NAME`` with NAME a committed policy or a policy directory (see the module docstring)."""
    kind, _, name = value.partition(" ") if isinstance(value, str) else ("", "", "")
    if kind not in CONTROLLERS or (kind == "passive") != (name == ""):
        raise ConfigError(f"controller={value!r}: must be 'passive' or 'policy NAME' (NAME: a committed policy, "
                          f"one of {builtin_policies()}, or a policy directory)")
    name = name.strip()
    if kind == "policy" and builtin_policy(name) is None:
        missing = [f for f in POLICY_FILES if not (Path(name) / f).is_file()]
        if missing:
            raise ConfigError(f"controller={value!r}: {name!r} is neither a committed policy ({builtin_policies()}) "
                              f"nor a policy directory (missing {missing})")
    return f"{kind} {name}" if kind == "policy" else kind


def _parameters(value) -> dict:
    if not isinstance(value, dict):
        raise ConfigError(f"parameters={value!r}: must be a mapping of parameter names to distributions")
    parameters = {}
    for name, spec in value.items():
        field = f"parameters.{name}"
        if not isinstance(name, str) or (name not in RELEASE and not name.startswith("scene.")):
            raise ConfigError(f"{field}: unknown parameter; allowed: {sorted(RELEASE)} or scene.<scene field>")
        d = parse_distribution(field, spec)
        if name in RELEASE and not d.numeric:
            raise ConfigError(f"{field}={spec!r}: a release parameter must be numeric")
        parameters[name] = d
    for name, (default, _) in RELEASE.items():
        parameters.setdefault(name, Distribution("constant", (default,)))
    if parameters["release.height"].drawn or parameters["release.height"].args[0] <= 0:
        low = min(parameters["release.height"].extremes())
        if low <= 0:
            raise ConfigError(f"parameters.release.height={parameters['release.height'].describe()!r}: "
                              f"reaches {low}: the release must lie above the surface (> 0 m)")
    return parameters


def build_campaign(data: dict, where: str = "campaign") -> Campaign:
    """A :class:`Campaign` from a campaign file's mapping; every error names the field."""
    try:
        return _build(data)
    except ConfigError as error:
        raise ConfigError(f"{where}: {error}") from None


def _build(data: dict) -> Campaign:
    if not isinstance(data, dict):
        raise ConfigError(f"expected a mapping of campaign fields, got {type(data).__name__}")
    unknown = sorted(set(data) - set(FIELDS))
    if unknown:
        raise ConfigError(f"unknown field(s) {unknown}; allowed: {sorted(FIELDS)}")
    name = data.get("name", "campaign")
    if not isinstance(name, str) or not name:
        raise ConfigError(f"name={name!r}: must be a non-empty string")
    scene = data.get("scene") or {}
    if not isinstance(scene, dict):
        raise ConfigError(f"scene={scene!r}: must be a mapping of scene fields")
    scene_file = data.get("scene_file")
    if scene_file is not None and not (isinstance(scene_file, str) and Path(scene_file).is_file()):
        raise ConfigError(f"scene_file={scene_file!r}: must be an existing scene YAML or null")
    outcomes = data.get("outcomes") or {}
    if not isinstance(outcomes, dict) or sorted(set(outcomes) - {"success_radius"}):
        raise ConfigError(f"outcomes={outcomes!r}: must be a mapping with success_radius only")
    radius = outcomes.get("success_radius")
    if radius is not None:
        _positive("outcomes.success_radius", radius)
    landers_class = data.get("landers_class", DEFAULT_LANDERS)
    if not isinstance(landers_class, str) or ":" not in landers_class:
        raise ConfigError(f"landers_class={landers_class!r}: must name a class as 'module:Class'")
    campaign = Campaign(
        name=name, model=_model(data.get("model", {})), engine=_choice("engine", data.get("engine", "auto"), ENGINES),
        landers_class=landers_class, scene_file=scene_file, scene=scene,
        controller=_controller(data.get("controller", "passive")),
        landings=_integer("landings", data.get("landings", 100), 1), seed=_integer("seed", data.get("seed", 0), 0),
        sampling=_choice("sampling", data.get("sampling", "random"), SAMPLINGS),
        time_limit=_positive("time_limit", data.get("time_limit", 300.0)),
        sample_interval=_positive("sample_interval", data.get("sample_interval", 0.5)),
        batch=_integer("batch", data.get("batch", 16), 1), outcomes={"success_radius": radius},
        parameters=_parameters(data.get("parameters", {})))
    if campaign.sample_interval > campaign.time_limit:
        raise ConfigError(f"sample_interval={campaign.sample_interval!r}: must be at most time_limit "
                          f"({campaign.time_limit} s)")
    if campaign.batched and campaign.policy is None:
        load_landers_class(campaign.landers_class)
    _check_scene(campaign)
    return campaign


def _check_scene(campaign: Campaign) -> None:
    """Load the scene with every scene parameter at each of its extremes, so that a distribution reaching
    beyond its field's limits fails here, naming the parameter, instead of in some landing."""
    try:
        scene = campaign.load_scene()
    except ConfigError as error:
        raise ConfigError(f"scene: {error}") from None
    if campaign.model["surface"] == "plane" or scene.asteroid.gravity.model == "uniform":
        angle = campaign.parameters["site.angle"]
        if any(v != 0 for v in angle.extremes()):
            raise ConfigError(f"parameters.site.angle={angle.describe()!r}: must be 0 with a local surface or "
                              f"gravity rung, whose site is fixed")
    for name, d in campaign.parameters.items():
        if not name.startswith("scene.") or not d.drawn:
            continue
        for value in d.extremes():
            try:
                campaign.load_scene({name: value})
            except ConfigError as error:
                raise ConfigError(f"parameters.{name}={d.describe()!r}: the value {value!r} is refused by the "
                                  f"scene ({error})") from None


def load_campaign(path: str | Path, overrides: dict | None = None) -> Campaign:
    """Load a campaign file and set ``overrides`` over it (dotted fields, e.g. ``{"landings": 40, "seed": 7,
    "parameters.release.height": {"uniform": [0.1, 0.3]}}``: a parameter's name follows ``parameters.``
    whole); errors name the file and the field."""
    if not Path(path).is_file():
        raise ConfigError(f"{path}: campaign file not found")
    data = read_yaml(path)
    if isinstance(data.get("scene_file"), str):
        scene = Path(data["scene_file"]).expanduser()
        data["scene_file"] = str(scene if scene.is_absolute() else (Path(path).parent / scene).resolve())
    for dotted, value in (overrides or {}).items():
        if dotted.startswith("parameters."):
            params = data.setdefault("parameters", {})
            if not isinstance(params, dict):
                raise ConfigError(f"{path}: parameters must be a mapping")
            params[dotted[len("parameters."):]] = value
            continue
        keys = dotted.split(".")
        node = data
        for key in keys[:-1]:
            child = node.setdefault(key, {})
            if not isinstance(child, dict):
                raise ConfigError(f"{path}: --set {dotted}: {key!r} is not a section")
            node = child
        node[keys[-1]] = value
    return build_campaign(data, str(path))
