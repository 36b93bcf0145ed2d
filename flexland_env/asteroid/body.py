"""The asteroid as a scene uses it: shape, gravity rung, surface model and spin, built from a scene's
``asteroid`` section (any object with the fields and the ``body`` of :class:`flexland_env.config.AsteroidConfig`:
the asteroid room imports no configuration code)."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np

from .gravity import GravityModel, PolyhedronGravity, make_gravity
from .shape import ShapeModel, load_shape
from .surface import GridSurface, Surface, make_surface

if TYPE_CHECKING:
    from ..config import AsteroidConfig

#: where the built-in scenes land when no site is given: above the +z pole (the paper's case).
DEFAULT_SITE_DIRECTION = np.array([0.0, 0.0, 1.0])


@dataclass
class Asteroid:
    """Shape, gravity, surface and spin of the body, all in the rotating body frame (SI).

    ``site`` [m] is the landing site on the surface, used by the local rungs (the tangent
    plane of the "plane" surface, the frozen field of "uniform" gravity).
    """

    shape: ShapeModel
    gravity: GravityModel
    surface: Surface
    spin_rate: float
    gm: float
    site: np.ndarray

    @classmethod
    def from_config(cls, config: AsteroidConfig, site_direction=DEFAULT_SITE_DIRECTION) -> "Asteroid":
        """The body a scene describes; ``site_direction`` is the unit direction of the site.

        Built once per process for each (config, direction) and shared (loading, checking and
        fitting a shape takes seconds; environments build many simulators of one body). The body
        is read-only once built: the dynamics core copies the state it changes (the anchor).
        """
        return _from_config(cls, config, tuple(float(v) for v in site_direction))

    @classmethod
    def build(cls, config: AsteroidConfig, site_direction) -> "Asteroid":
        """Build the body a scene describes (uncached; see :meth:`from_config`)."""
        shape = load_shape(config.body, units=config.units)
        mass = {"gm": config.effective_gm} if config.effective_gm is not None else {"density": config.density}
        exact = make_gravity("polyhedron", shape, **mass)
        harmonics = make_surface("spherical_harmonics", shape, degree=config.surface.degree)
        direction = np.asarray(site_direction, dtype=float) / np.linalg.norm(site_direction)
        site = harmonics.radius(direction[None, :])[0] * direction
        gravity = {
            "polyhedron": lambda: exact,
            "anchored": lambda: make_gravity("anchored", shape, anchor_radius=config.gravity.anchor_radius, **mass),
            "point_mass": lambda: make_gravity("point_mass", shape, gm=exact.gm),
            "uniform": lambda: make_gravity("uniform", shape, acceleration_vector=(
                exact.acceleration(site) if config.gravity.uniform_acceleration is None
                else config.gravity.uniform_acceleration)),
        }[config.gravity.model]()
        surface = {
            "spherical_harmonics": lambda: harmonics,
            "grid": lambda: GridSurface(harmonics),
            "mesh": lambda: make_surface("mesh", shape),
            "plane": lambda: make_surface("plane", point=site, normal=harmonics.query(site).normal[0]),
        }[config.surface.model]()
        return cls(shape=shape, gravity=gravity, surface=surface, spin_rate=config.spin_rate, gm=exact.gm, site=site)

    @cached_property
    def exact_gravity(self) -> PolyhedronGravity:
        """The exact polyhedron of the body with its ``gm`` (whatever its gravity rung), built on first use and kept
        with the body (building it takes tens of milliseconds; it holds no state)."""
        return PolyhedronGravity.from_gm(self.shape, self.gm)

    @property
    def spin_vector(self) -> np.ndarray:
        """Angular velocity of the body frame [rad/s], along +z."""
        return np.array([0.0, 0.0, self.spin_rate])


#: bodies built so far in this process, by the repr of (config, site direction) (configs may hold lists)
_BUILT: dict[str, Asteroid] = {}
#: at most this many are kept (the oldest goes first)
_KEEP = 8


def _from_config(cls, config: AsteroidConfig, site_direction: tuple) -> Asteroid:
    key = repr((cls, config, site_direction))
    if key not in _BUILT:
        if len(_BUILT) >= _KEEP:
            del _BUILT[next(iter(_BUILT))]
        _BUILT[key] = cls.build(config, site_direction)
    return _BUILT[key]
