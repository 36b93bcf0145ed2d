"""Typed scene configuration, loaded from YAML and validated at load.

Every section is a frozen dataclass whose ``__post_init__`` checks its values; a wrong value
fails at load with a :class:`ConfigError` naming the field (as a dotted path such as
``asteroid.gravity.model``), its value and what is allowed. Unknown keys are refused (with the
closest allowed name), so a typo never silently falls back to a default; ``true``/``false`` are
refused where a number is expected. :func:`build` reports every error of a file at once.

A config is a file path or the name of a built-in one (``paper_silicone``, ``env_default``,
``ppo``: :func:`config_path`), the files of the repository's ``configs/`` folder, which the wheel
ships inside the package (:mod:`flexland_env.resources`).
"""

from __future__ import annotations

import contextvars
import dataclasses
import difflib
import logging
import math
import re
import types
import typing
from pathlib import Path
from typing import Any

import yaml

from .constants import BENNU_GM, BENNU_ROTATION_PERIOD, BUILTIN_SHAPES, DEFAULT_BUILTIN_SHAPE
from .contact import ContactParameters
from .resources import builtin_folder

#: the chassis material presets a scene may name (the materials table, ``flexland_env.probe.materials.PRESETS``,
#: holds their properties; a test keeps the two equal).
MATERIAL_PRESETS = ("polyurethane", "silicone_rubber", "steel", "vulcanised_rubber")


class ConfigError(ValueError):
    """A scene file or override is wrong; the message names the field, value and allowed range."""


#: the errors :func:`require` collects while :func:`build` validates a section (None: raise at once).
_COLLECTED: contextvars.ContextVar[list | None] = contextvars.ContextVar("config_errors", default=None)


def require(condition: bool, field: str, value: Any, allowed: str) -> None:
    """Unless ``condition``: the error "field=value: must be allowed", raised as a :class:`ConfigError`, or
    collected while :func:`build` validates a section (so that a file's errors are reported together)."""
    if condition:
        return
    message = f"{field}={value!r}: must be {allowed}"
    collected = _COLLECTED.get()
    if collected is None:
        raise ConfigError(message)
    collected.append(message)


def is_number(value: Any) -> bool:
    """True for an int or float that is not a bool (YAML's ``true`` is no number)."""
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def require_positive(field: str, value: float) -> None:
    require(is_number(value) and math.isfinite(value) and value > 0, field, value, "a finite number > 0")


def require_choice(field: str, value: Any, choices: tuple) -> None:
    require(value in choices, field, value, f"one of {list(choices)}")


def require_vector(field: str, value: Any, length: int = 3) -> None:
    require(isinstance(value, (list, tuple)) and len(value) == length
            and all(is_number(c) and math.isfinite(c) for c in value),
            field, value, f"a list of {length} finite numbers")


@dataclasses.dataclass(frozen=True)
class GravityConfig:
    """Which gravity rung to use (docs/DESIGN.md section 3).

    model: "polyhedron" (exact constant-density polyhedron), "anchored" (polyhedron at an
    anchor point plus its gradient tensor, re-anchored beyond ``anchor_radius`` [m]),
    "point_mass" (GM / r^2) or "uniform" (the polyhedron's acceleration at the landing site,
    frozen, or ``uniform_acceleration`` [m/s^2] when given, e.g. [0, 0, 0] for free flight).
    """

    model: str = "anchored"
    anchor_radius: float = 5.0
    uniform_acceleration: tuple | None = None

    MODELS = ("polyhedron", "anchored", "point_mass", "uniform")

    def __post_init__(self) -> None:
        require_choice("asteroid.gravity.model", self.model, self.MODELS)
        require_positive("asteroid.gravity.anchor_radius", self.anchor_radius)
        if self.uniform_acceleration is not None:
            require_vector("asteroid.gravity.uniform_acceleration", self.uniform_acceleration)
            require(self.model == "uniform", "asteroid.gravity.uniform_acceleration", self.uniform_acceleration,
                    "given only with model: uniform")


@dataclasses.dataclass(frozen=True)
class SurfaceConfig:
    """Which surface model to use for contact.

    model: "spherical_harmonics" (exact R(theta, phi) of ``degree``), "grid" (the same,
    tabulated), "mesh" (the polyhedral mesh itself) or "plane" (tangent plane at the
    landing site). ``degree`` is the spherical-harmonic degree (0..60).
    """

    model: str = "spherical_harmonics"
    degree: int = 16

    MODELS = ("spherical_harmonics", "grid", "mesh", "plane")

    def __post_init__(self) -> None:
        require_choice("asteroid.surface.model", self.model, self.MODELS)
        require(isinstance(self.degree, int) and not isinstance(self.degree, bool) and 0 <= self.degree <= 60,
                "asteroid.surface.degree", self.degree, "an integer in [0, 60]")


@dataclasses.dataclass(frozen=True)
class AsteroidConfig:
    """The body: shape, mass, spin, gravity and surface models.

    shape: a built-in body by name: "bennu-radar" (the Bennu radar model of Nolan et al. 2013, shipped
    with the package) or "synthetic-bennu-top" (the synthetic Bennu-like body);
    shape_file: path to a ``.obj`` / ``.tab`` shape model (relative paths are taken from the
    scene file's folder). Give at most one of the two; with neither, the synthetic body.
    units: unit of the shape file's coordinates, "km" or "m".
    gm [m^3/s^2] or density [kg/m^3]: give at most one; the other follows from the
    polyhedron's volume. Default: Bennu's GM, 4.892 m^3/s^2.
    rotation_period [s]: sidereal period of the uniform spin about +z (Bennu: 15465.8 s).
    """

    shape: str | None = None
    shape_file: str | None = None
    units: str = "km"
    gm: float | None = None
    density: float | None = None
    rotation_period: float = BENNU_ROTATION_PERIOD
    gravity: GravityConfig = dataclasses.field(default_factory=GravityConfig)
    surface: SurfaceConfig = dataclasses.field(default_factory=SurfaceConfig)

    def __post_init__(self) -> None:
        require_choice("asteroid.units", self.units, ("km", "m"))
        require(self.gm is None or self.density is None, "asteroid.density", self.density,
                "left out when asteroid.gm is given (one fixes the other)")
        if self.gm is not None:
            require_positive("asteroid.gm", self.gm)
        if self.density is not None:
            require_positive("asteroid.density", self.density)
        require_positive("asteroid.rotation_period", self.rotation_period)
        if self.shape is not None:
            require_choice("asteroid.shape", self.shape, BUILTIN_SHAPES)
            require(self.shape_file is None, "asteroid.shape_file", self.shape_file,
                    f"left out when asteroid.shape is given (asteroid.shape={self.shape!r} names a built-in body)")
        if self.shape_file is not None:
            require(Path(self.shape_file).is_file(), "asteroid.shape_file", self.shape_file, "an existing file")

    @property
    def body(self) -> str:
        """What :func:`flexland_env.asteroid.load_shape` loads: the shape file, else the built-in body's name."""
        return self.shape_file if self.shape_file is not None else self.shape or DEFAULT_BUILTIN_SHAPE

    @property
    def spin_rate(self) -> float:
        """Angular speed of the body frame about +z [rad/s]."""
        return 2.0 * math.pi / self.rotation_period

    @property
    def effective_gm(self) -> float | None:
        """GM when fixed by the scene (None when the density is given instead)."""
        return BENNU_GM if self.gm is None and self.density is None else self.gm


def _expects_number(kind: Any) -> bool:
    """True when a field's type admits an int or a float but not a bool (``float``, ``float | None``, ...)."""
    options = typing.get_args(kind) if isinstance(kind, types.UnionType) or typing.get_origin(kind) is typing.Union \
        else (kind,)
    return bool({int, float} & set(options)) and bool not in options


def unknown_fields(where: str, names: list, allowed: list[str]) -> str:
    """The error of the unknown fields ``names`` of section ``where``, each with its closest allowed names."""
    described = []
    for name in names:
        close = difflib.get_close_matches(str(name), allowed, n=2, cutoff=0.6)
        described.append(repr(name) + (f" (did you mean {' or '.join(repr(c) for c in close)}?)" if close else ""))
    return f"{where}: unknown field{'s' if len(names) > 1 else ''} {', '.join(described)}; allowed: {allowed}"


def build(cls, data: Any, where: str = "", label: str = "scene"):
    """Build dataclass ``cls`` from a mapping, refusing unknown keys; nested sections recurse.

    ``where`` is the dotted path of the section ("" for the top level, called ``label`` in errors).
    Every error found (unknown fields, booleans given for numbers, each section's own checks) is
    reported at once, in one :class:`ConfigError` whose message joins them with "; ".
    """
    errors: list[str] = []
    built = _build(cls, data, where, label, errors)
    if errors:
        raise ConfigError(errors[0] if len(errors) == 1 else f"{len(errors)} errors: " + "; ".join(errors))
    return built


def _build(cls, data: Any, where: str, label: str, errors: list[str]):
    """:func:`build` with the errors appended to ``errors``; returns None when the section is wrong."""
    section = where or label
    if data is None:
        data = {}
    if not isinstance(data, dict):
        errors.append(f"{section}: expected a mapping of fields, got {type(data).__name__} {data!r}")
        return None
    fields = sorted(f.name for f in dataclasses.fields(cls))
    hints = typing.get_type_hints(cls)
    values, count = {}, len(errors)
    unknown = [name for name in data if name not in fields]
    if unknown:
        errors.append(unknown_fields(section, unknown, fields))
    for name, value in data.items():
        path = f"{where}.{name}" if where else str(name)
        if name in unknown:
            continue
        if dataclasses.is_dataclass(hints[name]):
            nested = _build(hints[name], value, path, label, errors)
            if nested is not None:
                values[name] = nested
        elif isinstance(value, bool) and _expects_number(hints[name]):
            errors.append(f"{path}={value!r}: must be a number, not true/false")
        else:
            values[name] = value
    collected: list[str] = []
    token = _COLLECTED.set(collected)
    try:
        built = cls(**values)
    except ConfigError as exc:
        collected.append(str(exc))
    except (TypeError, ValueError) as exc:  # a section validating itself (ContactParameters) or a wrong kind
        if not collected:  # else a consequence of the errors collected so far
            collected.append(f"{section}: {exc}")
    finally:
        _COLLECTED.reset(token)
    errors += collected
    return built if len(errors) == count else None


def resolve_paths(data: dict, base: Path) -> dict:
    """Make ``asteroid.shape_file`` relative to the scene file's folder."""
    asteroid = data.get("asteroid")
    if isinstance(asteroid, dict) and isinstance(asteroid.get("shape_file"), str):
        shape = Path(asteroid["shape_file"]).expanduser()
        asteroid["shape_file"] = str(shape if shape.is_absolute() else (base / shape).resolve())
    return data


class _SceneLoader(yaml.SafeLoader):
    """``yaml.SafeLoader`` that also reads ``1e6`` and ``1.0e6`` as numbers (YAML 1.2 floats;
    PyYAML's YAML 1.1 rules would read them as strings)."""


_SceneLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)


def parse_value(text: str) -> Any:
    """A command-line value read as YAML with the scene files' rules (``1e7`` is a number)."""
    return yaml.load(text, Loader=_SceneLoader)  # noqa: S506 (a SafeLoader)


def parse_set(items: list[str]) -> dict:
    """Command-line ``--set FIELD=VALUE`` items (e.g. ``probe.material=steel``) as a dict of dotted fields,
    the values read by :func:`parse_value`; an item without ``=`` raises :class:`ConfigError`."""
    overrides = {}
    for item in items:
        if "=" not in item:
            raise ConfigError(f"--set {item!r}: expected FIELD=VALUE, e.g. probe.material=steel")
        key, value = item.split("=", 1)
        overrides[key.strip()] = parse_value(value)
    return overrides


def builtin_configs() -> list[str]:
    """The names of the built-in configs (the ``.yaml`` files of ``configs/``)."""
    return sorted(p.stem for p in builtin_folder("configs").glob("*.yaml"))


def config_path(name_or_path: str | Path, kind: str = "scene") -> Path:
    """The file of a config: ``name_or_path`` itself when it is a file, else the built-in config of that name
    (``paper_silicone`` or ``paper_silicone.yaml``, from :func:`builtin_configs`); a :class:`ConfigError` naming
    ``kind`` ("scene", "env config", ...), the closest built-in names and the others."""
    path = Path(name_or_path).expanduser()
    if path.is_file():
        return path
    names = builtin_configs()
    name = path.stem if path.suffix in ("", ".yaml") else path.name
    if path.parent == Path(".") and name in names:
        return builtin_folder("configs") / f"{name}.yaml"
    close = difflib.get_close_matches(name, names, n=2, cutoff=0.6)
    hint = f"; did you mean {' or '.join(close)}?" if close and path.parent == Path(".") else ""
    raise ConfigError(f"{kind} file not found: {name_or_path}{hint} (built-in configs by name: {', '.join(names)})")


def read_yaml(path: str | Path, kind: str = "scene") -> dict:
    """Read a YAML mapping (a file or a built-in config's name, :func:`config_path`) with a safe loader;
    errors name the file. Relative ``asteroid.shape_file`` paths are taken from the file's folder."""
    path = config_path(path, kind)
    try:
        data = yaml.load(path.read_text(), Loader=_SceneLoader)  # noqa: S506 (a SafeLoader)
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: not valid YAML: {exc}") from None
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping at the top level, got {type(data).__name__}")
    return resolve_paths(data, path.parent)


@dataclasses.dataclass(frozen=True)
class ProbeConfig:
    """The flexible probe (paper Sec. III.A, IV).

    material: chassis preset ("silicone_rubber" 1 MPa, "vulcanised_rubber" 10 MPa,
    "polyurethane" 100 MPa, "steel" 201 GPa) or a Young's modulus [Pa];
    young_modulus [Pa], poisson_ratio, loss_time [s]: override the preset's values;
    thickness [m] of the chassis (2 cm); edge_length [m]: target edge of the chassis mesh, or "auto":
    the coarsest edge whose measured error is within tolerance (a relative error, default 0.05), picked by
    the scene when it is built from the packaged convergence table for the chassis' Young's modulus, bending
    model and contact law (``flexland_env.probe.convergence``; a combination the table does not hold fails
    there, naming it);
    blocks: "rigid" (rigid bodies bound to the chassis, the default) or "shell" (steel shell
    regions, as the paper); curvature: the bending function of Eq. 10 ("tan", "sin", "angle");
    bending: the shell's bending model, "koiter" (per triangle from the mid-edge second fundamental form, the
    default) or "hinge" (the rank-one hinge energy of Eq. 9 as printed); midedge: the Koiter bending's mid-edge
    normals, "director" (a massless director angle per edge, condensed out: the default) or "average" (bisecting
    the two faces);
    model: "flexible" (the discrete shell, the default) or "rigid" (the whole probe one rigid
    body, for chassis too stiff to deform, e.g. steel: the step is then set by contact alone);
    shape: "disk" (the paper's flat chassis, the default) or "dome" (a spherical cap over the
    same 1 m rim, apex up, the paper's Fig. 11 "straw hat"), with dome_height [m] the apex's
    rise over the rim, in (0, 1] (1: a hemisphere), given with "dome" only.
    """

    material: str | float = "silicone_rubber"
    young_modulus: float | None = None
    poisson_ratio: float | None = None
    loss_time: float | None = None
    thickness: float = 0.02
    edge_length: float | str = 0.1
    tolerance: float = 0.05
    blocks: str = "rigid"
    curvature: str = "tan"
    bending: str = "koiter"
    midedge: str = "director"
    model: str = "flexible"
    shape: str = "disk"
    dome_height: float | None = None

    BLOCK_MODES = ("rigid", "shell")
    MODELS = ("flexible", "rigid")
    CURVATURES = ("tan", "sin", "angle")
    BENDINGS = ("koiter", "hinge")
    MIDEDGES = ("director", "average")
    SHAPES = ("disk", "dome")

    def __post_init__(self) -> None:
        if not isinstance(self.material, str):
            require(is_number(self.material) and math.isfinite(self.material) and self.material > 0,
                    "probe.material", self.material, "a preset name or a Young's modulus [Pa] > 0")
        else:
            key = self.material.strip().lower().replace(" ", "_").replace("-", "_")
            require(key in MATERIAL_PRESETS, "probe.material", self.material,
                    f"one of {list(MATERIAL_PRESETS)} or a number [Pa]")
        if self.young_modulus is not None:
            require_positive("probe.young_modulus", self.young_modulus)
        if self.poisson_ratio is not None:
            require(is_number(self.poisson_ratio) and -1.0 < self.poisson_ratio < 0.5,
                    "probe.poisson_ratio", self.poisson_ratio, "in (-1, 0.5)")
        if self.loss_time is not None:
            require(is_number(self.loss_time) and 0.0 <= self.loss_time < math.inf,
                    "probe.loss_time", self.loss_time, "a finite number >= 0 [s]")
        require_positive("probe.thickness", self.thickness)
        require(not is_number(self.thickness) or self.thickness <= 0.2, "probe.thickness", self.thickness,
                "at most 0.2 m (a shell)")
        require(self.edge_length == "auto" or (is_number(self.edge_length) and 0.02 <= self.edge_length <= 0.5),
                "probe.edge_length", self.edge_length, "in [0.02, 0.5] m or \"auto\"")
        require(is_number(self.tolerance) and 0.0 < self.tolerance <= 1.0, "probe.tolerance", self.tolerance,
                "a relative error in (0, 1]")
        require_choice("probe.blocks", self.blocks, self.BLOCK_MODES)
        require_choice("probe.curvature", self.curvature, self.CURVATURES)
        require_choice("probe.bending", self.bending, self.BENDINGS)
        require_choice("probe.midedge", self.midedge, self.MIDEDGES)
        require_choice("probe.model", self.model, self.MODELS)
        require_choice("probe.shape", self.shape, self.SHAPES)
        if self.shape == "dome":
            require(is_number(self.dome_height) and 0.0 < self.dome_height <= 1.0, "probe.dome_height",
                    self.dome_height, "a number in (0, 1] m with probe.shape: dome (the apex's rise over the 1 m rim)")
        else:
            require(self.dome_height is None, "probe.dome_height", self.dome_height,
                    "left out unless probe.shape is dome")


@dataclasses.dataclass(frozen=True)
class InitialConfig:
    """Initial state, in the asteroid body frame (SI).

    position [m] of the chassis centre; velocity [m/s] relative to the rotating frame;
    attitude: the probe's rotation as a unit quaternion (w, x, y, z) from the probe frame
    (chassis in its x-y plane, +z up) to the body frame (identity: chassis parallel to the
    equator, the paper's case); angular_velocity [rad/s] relative to the rotating frame.
    """

    position: tuple = (0.0, 0.0, 260.0)
    velocity: tuple = (0.1, 0.1, -0.5)
    attitude: tuple = (1.0, 0.0, 0.0, 0.0)
    angular_velocity: tuple = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        require_vector("initial.position", self.position)
        require_vector("initial.velocity", self.velocity)
        require_vector("initial.attitude", self.attitude, 4)
        require(not all(is_number(c) for c in self.attitude)
                or abs(math.sqrt(sum(c * c for c in self.attitude)) - 1.0) < 1e-6, "initial.attitude",
                self.attitude, "a unit quaternion (w, x, y, z)")
        require_vector("initial.angular_velocity", self.angular_velocity)


@dataclasses.dataclass(frozen=True)
class IntegratorConfig:
    """Time integration.

    method: "symplectic_euler" (fixed step, Numba), "rk45" (the paper's method, scipy's
    RK45 with the Numba right-hand side) or "implicit" (stiff-stable: explicit kick by the
    outside forces, implicit theta-method with Newton on the shell,
    ``flexland_env.dynamics.steppers.implicit``); dt [s]: the fixed step, or null to take ``safety``
    times the model's stable step (for "implicit": the step clear of the surface, null for
    the contact step); rtol, atol: RK45 tolerances; fast_flight: move the probe as a rigid
    body while it is clear of the surface and barely vibrating
    (``flexland_env.dynamics.steppers.fast_flight``); ring_down: on the fast path, let the chassis' vibration die
    at once after a lift-off into a hop long enough for it to ring down (same module); unsafe:
    allow a fixed step above the stability limit (for stability studies: divergence is then
    detected and reported).

    "symplectic_euler" only: free_dt [s] the longest step while no point is near the surface,
    with the shell's Kelvin-Voigt damping by backward Euler (``flexland_env.dynamics.steppers.damped_kick``):
    the step is the shortest of free_dt, ``safety`` times that scheme's own stability limit and
    6 over the shell's highest frequency (unsafe: free_dt as given), and is taken only when it is
    at least four kick-drift steps (null: every step is kick-drift's ``dt``). contact_damping: "explicit" (near
    and in contact, kick-drift's steps) or "implicit" (there too the shell's Kelvin-Voigt damping by backward Euler,
    the contact law kick-drift's: ``ContactDampedKick`` of the same module, at ``contact_dt`` or ``safety`` times
    the limit of the contact and the undamped shell, taken when that is at least four kick-drift steps).

    "implicit" (and "symplectic_euler" with contact_damping "implicit"): contact_dt [s] the step while a point is
    in or near contact (null: ``safety`` times the contact limit); "implicit" only: theta in [0.5, 1] (0.5: implicit midpoint, no
    numerical damping; larger damps high frequencies); newton_tol [m/s] the Newton residual
    as a velocity; newton_max_iterations.
    """

    method: str = "symplectic_euler"
    dt: float | None = None
    safety: float = 0.5
    rtol: float = 1e-6
    atol: float = 1e-9
    fast_flight: bool = True
    ring_down: bool = True
    unsafe: bool = False
    contact_dt: float | None = None
    free_dt: float | None = None
    contact_damping: str = "explicit"
    theta: float = 0.5
    newton_tol: float = 1e-9
    newton_max_iterations: int = 30

    METHODS = ("symplectic_euler", "rk45", "implicit")
    CONTACT_DAMPING = ("explicit", "implicit")

    def __post_init__(self) -> None:
        require_choice("integrator.method", self.method, self.METHODS)
        if self.dt is not None:
            require_positive("integrator.dt", self.dt)
        require(is_number(self.safety) and 0.0 < self.safety <= 1.0, "integrator.safety",
                self.safety, "in (0, 1]")
        require_positive("integrator.rtol", self.rtol)
        require_positive("integrator.atol", self.atol)
        require(isinstance(self.fast_flight, bool), "integrator.fast_flight", self.fast_flight, "true or false")
        require(isinstance(self.ring_down, bool), "integrator.ring_down", self.ring_down, "true or false")
        require(isinstance(self.unsafe, bool), "integrator.unsafe", self.unsafe, "true or false")
        if self.contact_dt is not None:
            require_positive("integrator.contact_dt", self.contact_dt)
        if self.free_dt is not None:
            require_positive("integrator.free_dt", self.free_dt)
        require_choice("integrator.contact_damping", self.contact_damping, self.CONTACT_DAMPING)
        require(is_number(self.theta) and 0.5 <= self.theta <= 1.0, "integrator.theta", self.theta,
                "in [0.5, 1]")
        require_positive("integrator.newton_tol", self.newton_tol)
        require(isinstance(self.newton_max_iterations, int) and not isinstance(self.newton_max_iterations, bool)
                and self.newton_max_iterations >= 1, "integrator.newton_max_iterations", self.newton_max_iterations,
                "an integer >= 1")


@dataclasses.dataclass(frozen=True)
class SimulationConfig:
    """Run length and the landing metrics' thresholds.

    duration [s]; sample_interval [s] between recorded samples; at rest: the chassis centre
    moves slower than rest_speed [m/s] relative to the surface, with some point in contact,
    for rest_duration [s] without interruption (the rest time is the start of that spell).
    """

    duration: float = 360.0
    sample_interval: float = 0.1
    rest_speed: float = 2e-3
    rest_duration: float = 10.0

    def __post_init__(self) -> None:
        require_positive("simulation.duration", self.duration)
        require_positive("simulation.sample_interval", self.sample_interval)
        require_positive("simulation.rest_speed", self.rest_speed)
        require_positive("simulation.rest_duration", self.rest_duration)


@dataclasses.dataclass(frozen=True)
class SceneConfig:
    """A whole scene: ``name`` labels outputs; one section per part of the model."""

    name: str = "default"
    asteroid: AsteroidConfig = dataclasses.field(default_factory=AsteroidConfig)
    probe: ProbeConfig = dataclasses.field(default_factory=ProbeConfig)
    contact: ContactParameters = dataclasses.field(default_factory=ContactParameters)
    initial: InitialConfig = dataclasses.field(default_factory=InitialConfig)
    integrator: IntegratorConfig = dataclasses.field(default_factory=IntegratorConfig)
    simulation: SimulationConfig = dataclasses.field(default_factory=SimulationConfig)

    def __post_init__(self) -> None:
        if self.probe.edge_length == "auto":
            object.__setattr__(self, "probe", dataclasses.replace(self.probe, edge_length=auto_edge_length(self)))


def auto_edge_length(scene: SceneConfig) -> float:
    """The edge [m] that ``probe.edge_length: auto`` picks for ``scene`` (:mod:`flexland_env.probe.convergence`),
    its reason logged (logger ``flexland_env.probe.convergence``, level INFO); a combination the table does not
    hold is a :class:`ConfigError` naming the field."""
    from .probe.convergence import EdgeLengthError, bending_variant, pick_edge_length
    from .probe.model import chassis_material

    modulus = chassis_material(scene.probe).young_modulus
    bending, law = bending_variant(scene.probe.bending, scene.probe.midedge), scene.contact.law
    try:
        choice = pick_edge_length(modulus, bending, law, scene.probe.tolerance)
    except EdgeLengthError as error:
        raise ConfigError(f"probe.edge_length='auto': {error}") from None
    logging.getLogger("flexland_env.probe.convergence").info(choice.reason)
    return choice.edge_length


def apply_overrides(data: dict, overrides: dict) -> dict:
    """Set dotted fields (``{"probe.material": "steel"}``) in a scene mapping, in place."""
    for dotted, value in overrides.items():
        keys = dotted.split(".")
        node = data
        for key in keys[:-1]:
            child = node.setdefault(key, {})
            if not isinstance(child, dict):
                raise ConfigError(f"override {dotted!r}: {key!r} is not a section")
            node = child
        node[keys[-1]] = value
    return data


def load_scene(path: str | Path | None = None, overrides: dict | None = None) -> SceneConfig:
    """Load and validate a scene file (``None``: the built-in default scene), then apply
    ``overrides`` of dotted field names (relative shape paths in overrides are taken from the
    current folder; an override of one of ``asteroid.shape`` and ``asteroid.shape_file`` clears the other)."""
    where = str(path) if path is not None else "default scene"
    data = read_yaml(path) if path is not None else {}
    try:
        if overrides:
            overrides = dict(overrides)
            if isinstance(overrides.get("asteroid.shape_file"), str):
                overrides["asteroid.shape_file"] = str(Path(overrides["asteroid.shape_file"]).expanduser().resolve())
            for given, other in (("asteroid.shape", "asteroid.shape_file"), ("asteroid.shape_file", "asteroid.shape")):
                if overrides.get(given) is not None and other not in overrides:
                    overrides[other] = None
            apply_overrides(data, overrides)
        return build(SceneConfig, data)
    except ConfigError as exc:
        if str(exc).startswith(where):
            raise
        raise ConfigError(f"{where}: {exc}") from None
