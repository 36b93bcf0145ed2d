"""Gravity models of the asteroid, from the exact polyhedron down to a uniform field.

Every model has one interface, in the body frame, SI units:

* ``potential(points)`` -> (n,) [J/kg], negative outside the body;
* ``acceleration(points)`` -> (n,3) [m/s^2], ``-grad U`` (gravity attracts);
* ``gradient(points)`` -> (n,3,3) [1/s^2], ``d acceleration / d position``;
* ``evaluate(points)`` -> ``(U, a, T)`` together.

``points`` is an (n,3) array of positions [m] (a single (3,) point gives unbatched results).
The rungs (docs/DESIGN.md section 3), by name in :data:`GRAVITY_MODELS` / :func:`make_gravity`:
``"polyhedron"`` (exact, Werner & Scheeres), ``"anchored"`` (polyhedron at an anchor point
plus its gradient tensor), ``"point_mass"`` and ``"uniform"``.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from ..constants import G
from . import gravity_kernels as kernels
from .mass_properties import signed_volume
from .mesh_checks import unique_edges

#: smallest batch sent to the parallel kernel; smaller ones run on one thread (a parallel launch
#: costs more than it saves there, and far more when other processes hold the cores).
PARALLEL_MIN_POINTS = 64


def _as_points(points) -> tuple[np.ndarray, bool]:
    """Points as a contiguous (n,3) float64 array, and whether a single (3,) point was given."""
    arr = np.asarray(points, dtype=np.float64)
    single = arr.shape == (3,)
    if single:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f"points must have shape (n, 3) or (3,), got {np.shape(points)}")
    if not np.all(np.isfinite(arr)):
        bad = np.argwhere(~np.isfinite(arr).all(axis=1)).ravel()
        raise ValueError(f"points must be finite; rows {bad[:5].tolist()} are not, e.g. {arr[bad[0]].tolist()}")
    return np.ascontiguousarray(arr), single


def _positive(name: str, value) -> float:
    value = float(value)
    if not np.isfinite(value) or value <= 0.0:
        raise ValueError(f"{name} must be a finite number > 0, got {value}")
    return value


class GravityModel:
    """Base of the gravity rungs: subclasses implement ``_evaluate`` on (n,3) points."""

    def _evaluate(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        raise NotImplementedError

    def evaluate(self, points):
        """Potential [J/kg], acceleration [m/s^2] and gradient tensor [1/s^2] at ``points`` [m]."""
        pts, single = _as_points(points)
        u, a, t = self._evaluate(pts)
        return (u[0], a[0], t[0]) if single else (u, a, t)

    def potential(self, points):
        """Potential [J/kg] at ``points`` [m], shape (n,) (scalar for one point)."""
        return self.evaluate(points)[0]

    def acceleration(self, points):
        """Acceleration [m/s^2] at ``points`` [m], shape (n,3) (or (3,))."""
        return self.evaluate(points)[1]

    def gradient(self, points):
        """Gravity-gradient tensor d a / d x [1/s^2] at ``points`` [m], shape (n,3,3) (or (3,3))."""
        return self.evaluate(points)[2]


def _polyhedron_arrays(vertices: np.ndarray, faces: np.ndarray) -> dict:
    """Per-body constants of the polyhedron kernel: unique edges, edge and face dyads.

    Raises ValueError naming the first offenders when an edge is not shared by exactly two
    faces, when two faces walk a shared edge in the same direction (inconsistent winding), or
    when a face has zero area.
    """
    edges, inverse, counts = unique_edges(faces)
    if np.any(counts != 2):
        bad = edges[counts != 2]
        raise ValueError(f"shape: {len(bad)} edges are not shared by exactly two faces, e.g. {bad[:3].tolist()}")
    tails = faces.reshape(-1)
    heads = np.roll(faces, -1, axis=1).reshape(-1)
    directed, repeats = np.unique(np.stack([tails, heads], axis=1), axis=0, return_counts=True)
    if np.any(repeats > 1):
        raise ValueError(f"shape: faces are not consistently wound; directed edges used twice, e.g. "
                         f"{directed[repeats > 1][:3].tolist()}")
    a, b, c = (vertices[faces[:, j]] for j in range(3))
    normal = np.cross(b - a, c - a)
    double_area = np.linalg.norm(normal, axis=1)
    if np.any(double_area <= 0.0):
        raise ValueError(f"shape: faces {np.flatnonzero(double_area <= 0.0)[:5].tolist()} have zero area")
    normal /= double_area[:, None]

    face_of_side = np.repeat(np.arange(len(faces)), 3)
    n_side = normal[face_of_side]
    m_side = np.cross(vertices[heads] - vertices[tails], n_side)
    m_side /= np.linalg.norm(m_side, axis=1)[:, None]
    dyad = np.zeros((len(edges), 3, 3))
    np.add.at(dyad, inverse, n_side[:, :, None] * m_side[:, None, :])
    dyad = 0.5 * (dyad + dyad.transpose(0, 2, 1))  # symmetric for a closed mesh; drop rounding
    return {
        "vertices": np.ascontiguousarray(vertices, dtype=np.float64),
        "edges": np.ascontiguousarray(edges, dtype=np.int64),
        "edge_lengths": np.linalg.norm(vertices[edges[:, 1]] - vertices[edges[:, 0]], axis=1),
        "edge_dyads": np.ascontiguousarray(dyad[:, [0, 1, 2, 0, 0, 1], [0, 1, 2, 1, 2, 2]]),
        "faces": np.ascontiguousarray(faces, dtype=np.int64),
        "face_normals": np.ascontiguousarray(normal),
        "face_double_areas": double_area,
    }


class PolyhedronGravity(GravityModel):
    """Exact gravity of a constant-density closed polyhedron (Werner & Scheeres 1997).

    Args:
        shape: object with ``.vertices`` (n,3) [m] and ``.faces`` (m,3) int, closed,
            counter-clockwise seen from outside, in the body frame.
        density: bulk density [kg/m^3], > 0.
        parallel: evaluate batches of at least :data:`PARALLEL_MIN_POINTS` points on all numba
            threads (True) or everything on one (False: use it inside multi-process training
            or on a loaded machine, where waiting for a descheduled thread costs milliseconds).

    Sign convention: U < 0 outside, a = -grad U points inwards, T = d a / d x (trace
    -4 pi G rho inside, 0 outside). Finite on faces, edges and vertices; see
    :mod:`gravity_kernels` for the tensor's convention there.
    """

    def __init__(self, shape, density: float, *, parallel: bool = True):
        vertices = np.asarray(shape.vertices, dtype=np.float64)
        faces = np.asarray(shape.faces)
        if vertices.ndim != 2 or vertices.shape[1] != 3 or not np.all(np.isfinite(vertices)):
            raise ValueError(f"shape.vertices must be a finite (n, 3) array, got shape {vertices.shape}")
        if faces.ndim != 2 or faces.shape[1] != 3 or not np.issubdtype(faces.dtype, np.integer):
            raise ValueError(f"shape.faces must be an (m, 3) integer array, got {faces.shape} {faces.dtype}")
        if len(faces) < 4:
            raise ValueError(f"shape.faces must hold at least 4 faces to close a solid, got {len(faces)}")
        if faces.min() < 0 or faces.max() >= len(vertices):
            raise ValueError(f"shape.faces indices must lie in [0, {len(vertices) - 1}], got "
                             f"[{faces.min()}, {faces.max()}]")
        self._density = _positive("density", density)
        self._arrays = _polyhedron_arrays(vertices, faces)
        self._volume = signed_volume(vertices, faces)
        if self._volume <= 0.0:
            raise ValueError(f"shape: enclosed volume {self._volume:.6g} m^3 <= 0; faces must wind "
                             "counter-clockwise seen from outside")
        self.parallel = bool(parallel)

    @classmethod
    def from_gm(cls, shape, gm: float, *, parallel: bool = True) -> "PolyhedronGravity":
        """The polyhedron whose uniform density gives the gravitational parameter ``gm`` [m^3/s^2]."""
        gm = _positive("gm", gm)
        volume = signed_volume(np.asarray(shape.vertices, dtype=np.float64), np.asarray(shape.faces))
        if volume <= 0.0:
            raise ValueError(f"shape: enclosed volume {volume:.6g} m^3 <= 0")
        return cls(shape, gm / (G * volume), parallel=parallel)

    @property
    def density(self) -> float:
        """Bulk density [kg/m^3]."""
        return self._density

    @property
    def volume(self) -> float:
        """Enclosed volume [m^3]."""
        return self._volume

    @property
    def mass(self) -> float:
        """Mass [kg]."""
        return self._density * self._volume

    @property
    def gm(self) -> float:
        """Gravitational parameter G M [m^3/s^2]."""
        return G * self.mass

    @property
    def kernel_arrays(self) -> tuple:
        """The body's arguments of :func:`gravity_kernels.polyhedron_point`, in its order:
        ``(vertices, edges, edge_lengths, edge_dyads, faces, face_normals, face_double_areas,
        g_rho)``, for callers that run the kernel inside their own Numba code."""
        arr = self._arrays
        return (arr["vertices"], arr["edges"], arr["edge_lengths"], arr["edge_dyads"], arr["faces"],
                arr["face_normals"], arr["face_double_areas"], G * self._density)

    def _evaluate(self, points):
        n = len(points)
        u, a, t = np.empty(n), np.empty((n, 3)), np.empty((n, 3, 3))
        parallel = self.parallel and n >= PARALLEL_MIN_POINTS
        kernel = kernels.polyhedron_batch_parallel if parallel else kernels.polyhedron_batch
        kernel(points, *self.kernel_arrays, u, a, t)
        return u, a, t


class AnchoredGravity(GravityModel):
    """A base model evaluated once at an anchor point, extrapolated with its gradient tensor.

    For ``d = x - x0``: ``a(x) = a0 + T0 d`` (first order in acceleration) and
    ``U(x) = U0 - a0.d - d.T0.d / 2`` (the consistent second order in potential); the
    gradient returned is ``T0``. Errors grow like ``|d|^2`` in acceleration.

    Stateful: the first query sets the anchor; a query point farther than ``anchor_radius``
    [m] from the current anchor moves the anchor to that point (points of a batch are taken
    in order). ``reanchor_count`` counts the anchor moves after the first; ``anchor`` is the
    current anchor point [m] (None before the first query).
    """

    def __init__(self, base: GravityModel, anchor_radius: float):
        if not isinstance(base, GravityModel):
            raise ValueError(f"base must be a GravityModel, got {type(base).__name__}")
        self.base = base
        self.anchor_radius = _positive("anchor_radius", anchor_radius)
        self.anchor: np.ndarray | None = None
        self.reanchor_count = 0
        self._u0 = 0.0
        self._a0 = np.zeros(3)
        self._t0 = np.zeros((3, 3))

    def set_anchor(self, point) -> None:
        """Anchor at ``point`` (3,) [m] now (does not count as a re-anchor)."""
        pts, _ = _as_points(point)
        u, a, t = self.base.evaluate(pts)
        self.anchor, self._u0, self._a0, self._t0 = pts[0].copy(), u[0], a[0], t[0]

    def _evaluate(self, points):
        n = len(points)
        u, a, t = np.empty(n), np.empty((n, 3)), np.empty((n, 3, 3))
        start = 0
        while start < n:
            if self.anchor is None:
                self.set_anchor(points[start])
            far = np.linalg.norm(points[start:] - self.anchor, axis=1) > self.anchor_radius
            stop = start + int(np.argmax(far)) if far.any() else n
            if stop == start:
                self.set_anchor(points[start])
                self.reanchor_count += 1
                continue
            d = points[start:stop] - self.anchor
            td = d @ self._t0.T
            a[start:stop] = self._a0 + td
            u[start:stop] = self._u0 - d @ self._a0 - 0.5 * np.einsum("ij,ij->i", d, td)
            t[start:stop] = self._t0
            start = stop
        return u, a, t


class PointMassGravity(GravityModel):
    """A point mass ``gm`` [m^3/s^2] at the origin: U = -gm/r, a = -gm r/|r|^3.

    Undefined at the origin itself: a point there raises ValueError.
    """

    def __init__(self, gm: float):
        self.gm = _positive("gm", gm)

    def _evaluate(self, points):
        r2 = np.einsum("ij,ij->i", points, points)
        if np.any(r2 == 0.0):
            raise ValueError("points: the point-mass model is singular at the origin [0, 0, 0]")
        r = np.sqrt(r2)
        u = -self.gm / r
        a = -self.gm * points / (r2 * r)[:, None]
        outer = points[:, :, None] * points[:, None, :]
        t = self.gm * (3.0 * outer - r2[:, None, None] * np.eye(3)) / (r2 * r2 * r)[:, None, None]
        return u, a, t


class UniformGravity(GravityModel):
    """A uniform field ``acceleration_vector`` [m/s^2]: U = -g.x, a = g, T = 0."""

    def __init__(self, acceleration_vector):
        g = np.asarray(acceleration_vector, dtype=np.float64)
        if g.shape != (3,) or not np.all(np.isfinite(g)):
            raise ValueError(f"acceleration_vector must be a finite (3,) vector, got {acceleration_vector!r}")
        self.acceleration_vector = g

    def _evaluate(self, points):
        n = len(points)
        return -points @ self.acceleration_vector, np.tile(self.acceleration_vector, (n, 1)), np.zeros((n, 3, 3))


def _polyhedron(shape, density=None, gm=None, parallel=True) -> PolyhedronGravity:
    if (density is None) == (gm is None):
        raise ValueError(f"give exactly one of density or gm, got density={density}, gm={gm}")
    if gm is not None:
        return PolyhedronGravity.from_gm(shape, gm, parallel=parallel)
    return PolyhedronGravity(shape, density, parallel=parallel)


def _anchored(shape, density=None, gm=None, anchor_radius=10.0, parallel=True) -> AnchoredGravity:
    return AnchoredGravity(_polyhedron(shape, density, gm, parallel), anchor_radius)


def _point_mass(shape, density=None, gm=None) -> PointMassGravity:
    if gm is None:
        gm = _polyhedron(shape, density, gm).gm
    return PointMassGravity(gm)


def _uniform(shape, density=None, gm=None, acceleration_vector=None, at=None) -> UniformGravity:
    if (acceleration_vector is None) == (at is None):
        raise ValueError("uniform gravity needs exactly one of acceleration_vector [m/s^2] or at "
                         f"(a point [m] where the polyhedron sets it), got {acceleration_vector!r}, {at!r}")
    if at is not None:
        acceleration_vector = _polyhedron(shape, density, gm).acceleration(at)
    return UniformGravity(acceleration_vector)


#: rung name -> factory(shape, **parameters) building that gravity model.
GRAVITY_MODELS: dict[str, Callable[..., GravityModel]] = {
    "polyhedron": _polyhedron,
    "anchored": _anchored,
    "point_mass": _point_mass,
    "uniform": _uniform,
}


def make_gravity(name: str, shape, **parameters) -> GravityModel:
    """Build the gravity rung ``name`` for ``shape``.

    Parameters by rung: ``polyhedron``: ``density`` [kg/m^3] or ``gm`` [m^3/s^2], ``parallel``;
    ``anchored``: those plus ``anchor_radius`` [m] (default 10); ``point_mass``: ``gm``, or
    ``density`` to take the polyhedron's mass; ``uniform``: ``acceleration_vector`` [m/s^2], or
    ``at`` (a point [m]) with ``density``/``gm`` to take the polyhedron's acceleration there.
    """
    if name not in GRAVITY_MODELS:
        raise ValueError(f"gravity model {name!r} is unknown; choose one of {sorted(GRAVITY_MODELS)}")
    return GRAVITY_MODELS[name](shape, **parameters)
