"""The asteroid's fields as the Numba dynamics core sees them: gravity and surface by code.

Numba cannot cache a kernel that takes another kernel as an argument, so the core is
compiled once for all models: it receives an integer code and the argument tuples of every
model (placeholders of the right types for the ones not in use) and branches. The bundles
are built here from the Python models of :mod:`flexland_env.asteroid`; the kernels called are
theirs, nothing is re-implemented.

Gravity codes (docs/DESIGN.md section 3): ``POLYHEDRON`` per point; ``ANCHORED`` the polyhedron
at an anchor plus its gradient tensor (the anchor is moved by the integrator when the probe
has travelled more than the anchor radius); ``POINT_MASS``; ``UNIFORM``.
Surface codes: ``HARMONICS``, ``GRID``, ``MESH``, ``PLANE``.
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import NamedTuple

import numpy as np
from numba import njit

from .builtin import icosphere
from .gravity import AnchoredGravity, PointMassGravity, PolyhedronGravity, UniformGravity
from .gravity_kernels import polyhedron_point
from .grid_kernels import grid_point
from .mesh_kernels import mesh_point
from .sh_kernels import sh_point
from .surface import GridSurface, MeshSurface, PlaneSurface, SphericalHarmonicSurface
from .surface_kernels import plane_point

POLYHEDRON, ANCHORED, POINT_MASS, UNIFORM = 0, 1, 2, 3
HARMONICS, GRID, MESH, PLANE = 0, 1, 2, 3


# --------------------------------------------------------------------------- gravity
class Polyhedron(NamedTuple):
    """The arguments of :func:`polyhedron_point` after the field point: the body's arrays
    (:attr:`PolyhedronGravity.kernel_arrays`, in its order) and the kernel's scratch, ``acceleration`` (3,) and
    ``tensor`` (3,3) receiving the acceleration [m/s^2] and the gradient tensor [1/s^2] of the last call."""

    vertices: np.ndarray
    edges: np.ndarray
    edge_lengths: np.ndarray
    edge_dyads: np.ndarray
    faces: np.ndarray
    face_normals: np.ndarray
    face_double_areas: np.ndarray
    g_rho: float
    r: np.ndarray
    rn: np.ndarray
    acceleration: np.ndarray
    tensor: np.ndarray


class Gravity(NamedTuple):
    """A gravity rung as the dynamics core sees it: its ``code``, the ``polyhedron`` (:class:`Polyhedron`, a
    one-tetrahedron placeholder when no polyhedron is involved) and the ``field`` (17,) float64: the parameters
    of the cheap rungs and the anchor state, [0] GM or U0, [1:4] a0, [4:13] T0 (row-major), [13:16] anchor
    point, [16] anchor radius."""

    code: int
    polyhedron: Polyhedron
    field: np.ndarray

    def copy(self) -> "Gravity":
        """The same rung with a field of its own (the anchor moves with one probe)."""
        return Gravity(self.code, self.polyhedron, self.field.copy())


def gravity_bundle(gravity) -> Gravity:
    """The :class:`Gravity` of a gravity model of :mod:`flexland_env.asteroid.gravity`."""
    field = np.zeros(17)
    if isinstance(gravity, PolyhedronGravity):
        return Gravity(POLYHEDRON, polyhedron_args(gravity), field)
    if isinstance(gravity, AnchoredGravity):
        field[16] = gravity.anchor_radius
        field[13:16] = np.nan  # no anchor yet: the integrator anchors before the first step
        return Gravity(ANCHORED, polyhedron_args(gravity.base), field)
    if isinstance(gravity, PointMassGravity):
        field[0] = gravity.gm
        return Gravity(POINT_MASS, _placeholder_polyhedron(), field)
    if isinstance(gravity, UniformGravity):
        field[1:4] = gravity.acceleration_vector
        return Gravity(UNIFORM, _placeholder_polyhedron(), field)
    raise TypeError(f"gravity model {type(gravity).__name__} has no dynamics-core kernel")


def polyhedron_args(gravity: PolyhedronGravity) -> Polyhedron:
    """The :class:`Polyhedron` of ``gravity`` (scratch arrays included)."""
    arrays = gravity.kernel_arrays
    n = len(arrays[0])
    return Polyhedron(*arrays, np.empty((n, 3)), np.empty(n), np.empty(3), np.empty((3, 3)))


@lru_cache(maxsize=1)
def _placeholder_shape():
    class Tiny:
        vertices, faces = icosphere(0)

    return Tiny


def _placeholder_polyhedron() -> Polyhedron:
    return polyhedron_args(PolyhedronGravity(_placeholder_shape(), 1.0))


@njit(cache=True)
def anchor_gravity(point, poly, field):
    """Move the anchor of ``field`` to ``point`` (3,) [m]: evaluate the polyhedron there."""
    out_a, out_t = poly.acceleration, poly.tensor
    field[0] = polyhedron_point(point, poly.vertices, poly.edges, poly.edge_lengths, poly.edge_dyads, poly.faces,
                                poly.face_normals, poly.face_double_areas, poly.g_rho, poly.r, poly.rn, out_a, out_t)
    for i in range(3):
        field[1 + i] = out_a[i]
        field[13 + i] = point[i]
        for j in range(3):
            field[4 + 3 * i + j] = out_t[i, j]


@njit(cache=True)
def needs_anchor(code, point, field):
    """True when the anchored rung must re-anchor for a probe centred at ``point``."""
    if code != ANCHORED:
        return False
    if math.isnan(field[13]):
        return True
    d2 = (point[0] - field[13]) ** 2 + (point[1] - field[14]) ** 2 + (point[2] - field[15]) ** 2
    return d2 > field[16] * field[16]


@njit(cache=True, inline="always")
def cheap_gravity_at(code, x, field, out):
    """Acceleration [m/s^2] into ``out`` at ``x`` for the rungs below the polyhedron; returns U [J/kg]."""
    if code == ANCHORED:
        d0, d1, d2 = x[0] - field[13], x[1] - field[14], x[2] - field[15]
        td = 0.0
        for k in range(3):
            out[k] = field[1 + k] + field[4 + 3 * k] * d0 + field[5 + 3 * k] * d1 + field[6 + 3 * k] * d2
            td += (x[k] - field[13 + k]) * (out[k] - field[1 + k])
        # U = U0 - a0.d - d.T0.d / 2
        return field[0] - (field[1] * d0 + field[2] * d1 + field[3] * d2) - 0.5 * td
    if code == POINT_MASS:
        r2 = x[0] * x[0] + x[1] * x[1] + x[2] * x[2]
        r = math.sqrt(r2)
        for k in range(3):
            out[k] = -field[0] * x[k] / (r2 * r)
        return -field[0] / r
    for k in range(3):
        out[k] = field[1 + k]
    return -(field[1] * x[0] + field[2] * x[1] + field[3] * x[2])


@njit(cache=True)
def gravity_at(code, x, poly, field, out):
    """Gravitational acceleration [m/s^2] into ``out`` (3,) at ``x`` (3,); returns U [J/kg]."""
    if code == POLYHEDRON:
        u = polyhedron_point(x, poly.vertices, poly.edges, poly.edge_lengths, poly.edge_dyads, poly.faces,
                             poly.face_normals, poly.face_double_areas, poly.g_rho, poly.r, poly.rn, poly.acceleration,
                             poly.tensor)
        for k in range(3):
            out[k] = poly.acceleration[k]
        return u
    return cheap_gravity_at(code, x, field, out)


@njit(cache=True)
def add_gravity_forces(code, origin, pos, mass, poly, field, force):
    """Add m g(x) to ``force`` for every point (positions relative to ``origin``); returns sum m U [J].

    The rung is chosen once, outside the loop over points.
    """
    g, x = np.empty(3), np.empty(3)
    potential = 0.0
    polyhedron = code == POLYHEDRON
    for i in range(pos.shape[0]):
        for k in range(3):
            x[k] = origin[k] + pos[i, k]
        if polyhedron:
            u = gravity_at(code, x, poly, field, g)
        else:
            u = cheap_gravity_at(code, x, field, g)
        potential += mass[i] * u
        for k in range(3):
            force[i, k] += mass[i] * g[k]
    return potential


# --------------------------------------------------------------------------- surface
@lru_cache(maxsize=1)
def _placeholder_surfaces() -> tuple:
    harmonics = SphericalHarmonicSurface(np.ones((1, 1)), np.zeros((1, 1)))
    return (harmonics.kernel_args, GridSurface(harmonics, n_theta=4, n_phi=4).kernel_args,
            MeshSurface(_placeholder_shape()).kernel_args,
            PlaneSurface([0.0, 0.0, 0.0], [0.0, 0.0, 1.0]).kernel_args)


class Surface(NamedTuple):
    """A surface model as the dynamics core sees it: its ``code`` and every model's kernel arguments (the
    placeholders of :func:`_placeholder_surfaces` for the models not in use)."""

    code: int
    harmonics: tuple
    grid: tuple
    mesh: tuple
    plane: tuple


def surface_bundle(surface) -> Surface:
    """The :class:`Surface` of a surface model of :mod:`flexland_env.asteroid.surface`."""
    args = list(_placeholder_surfaces())
    for code, kind in ((GRID, GridSurface), (HARMONICS, SphericalHarmonicSurface), (MESH, MeshSurface),
                       (PLANE, PlaneSurface)):
        if isinstance(surface, kind):
            args[code] = surface.kernel_args
            return Surface(code, *args)
    raise TypeError(f"surface model {type(surface).__name__} has no dynamics-core kernel")


@njit(cache=True, inline="always")
def surface_at(code, x, harmonics, grid, mesh, plane, normal, tangent1, tangent2, foot):
    """Contact geometry at ``x``: returns ``(depth [m] (positive inside), curvature radius [m])``
    and writes the outward normal, the tangents and the foot point (3,) arrays."""
    if code == HARMONICS:
        return sh_point(x, harmonics, normal, tangent1, tangent2, foot)
    if code == GRID:
        return grid_point(x, grid, normal, tangent1, tangent2, foot)
    if code == MESH:
        return mesh_point(x, mesh, normal, tangent1, tangent2, foot)
    return plane_point(x, plane, normal, tangent1, tangent2, foot)
