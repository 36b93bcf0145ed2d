"""Asteroid surface models with one interface, for the contact model (docs/DESIGN.md sections 2-3).

Every model answers ``surface.query(points) -> SurfaceQuery`` for (n, 3) body-frame points (m):

* ``depth`` (n,) m, positive INSIDE the surface (penetration), negative outside;
* ``normal`` (n, 3) outward unit normal; ``tangent1``, ``tangent2`` (n, 3) unit, with
  (tangent1, tangent2, normal) right-handed orthonormal;
* ``foot`` (n, 3) m, the surface point the depth is measured to;
* ``curvature_radius`` (n,) m, the signed mean-curvature radius 1/H, H = (k1 + k2)/2: positive convex,
  negative concave, ``+inf`` flat. For Hertz contact (Eq. 14) combine it with the mass-point radius
  r_p as 1/R* = 1/r_p + 1/curvature_radius (valid while |curvature_radius| > r_p).

and exposes the same thing to njit code: ``surface.kernel`` is the single-point kernel
``depth, curvature_radius = kernel(x, surface.kernel_args, normal, tangent1, tangent2, foot)``
(outputs (3,) arrays, see ``surface_kernels``), ``surface.batch_kernel`` its loop over points.

Models (docs/DESIGN.md section 3, top rung first):

* ``SphericalHarmonicSurface`` - radius function R(theta, phi) fitted to the shape model (Eq. 3-5),
  exact evaluation;
* ``GridSurface`` - the same function tabulated on a (theta, phi) grid and interpolated;
* ``MeshSurface`` - the polyhedral shape model itself, exact signed distance;
* ``PlaneSurface`` - a plane, for local scenes.

Conventions of the radius-function models (spherical harmonics, grid): the foot is the radial surface
point R(u) u, u = x/|x|, and the depth is (R(u) - |x|) (n . u), the paper's radial depth of Eq. 13
projected on the normal, i.e. the distance to the tangent plane at the foot (first order in the depth).
The normal is grad F / |grad F| for F(x) = |x| - R(x/|x|), evaluated without spherical-coordinate
derivatives, so it is finite and continuous at and near the poles where Eq. 6 degenerates
(d/dphi vanishes there). A radius function cannot represent overhangs: where a ray from the origin
crosses the shape model more than once, the fit takes the outermost crossing and the surface bridges
the overhang.
"""

from dataclasses import dataclass

import numpy as np

from flexland_env.asteroid.grid_kernels import N_FIELDS, grid_point, grid_query, grid_tabulate
from flexland_env.asteroid.mesh_geometry import build_bvh, pseudonormals, vertex_mean_curvature
from flexland_env.asteroid.mesh_kernels import mesh_point, mesh_query
from flexland_env.asteroid.raycast import cast_from_origin, fibonacci_directions
from flexland_env.asteroid.sh_kernels import (recurrence_tables, sh_design_matrix, sh_point,
                                              sh_query, sh_radius)
from flexland_env.asteroid.surface_kernels import plane_point, plane_query

MAX_DEGREE = 150  # the qbar_nm recurrence stays finite well beyond this; larger fits make no sense


@dataclass(frozen=True)
class SurfaceQuery:
    """Answer of ``Surface.query`` for n points (see the module docstring for the conventions)."""

    depth: np.ndarray
    normal: np.ndarray
    tangent1: np.ndarray
    tangent2: np.ndarray
    foot: np.ndarray
    curvature_radius: np.ndarray


def as_points(points, name="points"):
    """``points`` as a C-contiguous float64 (n, 3) array of finite values, or ValueError."""
    try:
        arr = np.ascontiguousarray(points, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be an (n, 3) array of numbers, got {points!r}") from exc
    if arr.ndim == 1 and arr.shape == (3,):
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f"{name} must have shape (n, 3) or (3,), got {np.shape(points)}")
    if not np.all(np.isfinite(arr)):
        bad = int(np.argwhere(~np.isfinite(arr))[0, 0])
        raise ValueError(f"{name} must be finite; {name}[{bad}] = {arr[bad].tolist()}")
    return arr


def _unit_vector(vector, name):
    arr = np.asarray(vector, dtype=np.float64)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)) or not np.linalg.norm(arr) > 0.0:
        raise ValueError(f"{name} must be a finite non-zero 3-vector, got {vector!r}")
    return arr / np.linalg.norm(arr)


class Surface:
    """Base class: holds ``kernel``, ``batch_kernel`` and ``kernel_args``; implements ``query``."""

    kernel = None
    batch_kernel = None
    kernel_args = ()

    def query(self, points):
        """Contact geometry at (n, 3) or (3,) body-frame ``points`` (m) -> :class:`SurfaceQuery`."""
        pts = as_points(points)
        n = len(pts)
        out = SurfaceQuery(np.empty(n), np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3)),
                           np.empty((n, 3)), np.empty(n))
        type(self).batch_kernel(pts, self.kernel_args, out.depth, out.normal, out.tangent1,
                                out.tangent2, out.foot, out.curvature_radius)
        return out


class SphericalHarmonicSurface(Surface):
    """Star-shaped surface |x| = R(theta, phi) given by real spherical harmonics (Eq. 3-5).

    R = sum_{n<=L} sum_{m<=n} Pbar_nm(cos theta) (C_nm cos m phi + S_nm sin m phi) in metres, with the
    4 pi-normalised associated Legendre functions Pbar_nm (geodesy convention, no Condon-Shortley
    phase; every basis function has mean square 1 on the sphere, C_00 is the mean radius). theta is the
    colatitude from +z, phi the longitude from +x (body frame). Evaluation: ``sh_kernels`` (pole-regular
    Cartesian form, stable recurrences, finite to degree 150).

    A radius function cannot represent overhangs (see the module docstring).

    ``coef_c``, ``coef_s``: (L+1, L+1) arrays, m; only the lower triangle (m <= n) is used and
    ``coef_s[:, 0]`` must be zero.
    """

    kernel = staticmethod(sh_point)
    batch_kernel = staticmethod(sh_query)

    def __init__(self, coef_c, coef_s):
        coef_c = np.ascontiguousarray(coef_c, dtype=np.float64)
        coef_s = np.ascontiguousarray(coef_s, dtype=np.float64)
        if coef_c.ndim != 2 or coef_c.shape[0] != coef_c.shape[1] or coef_s.shape != coef_c.shape:
            raise ValueError(f"coef_c and coef_s must both be (L+1, L+1); got {coef_c.shape}, {coef_s.shape}")
        if not (np.all(np.isfinite(coef_c)) and np.all(np.isfinite(coef_s))):
            raise ValueError("coef_c and coef_s must be finite")
        if np.any(coef_s[:, 0] != 0.0):
            raise ValueError(f"coef_s[:, 0] must be zero (no sin(0 phi) term), got {coef_s[:, 0]}")
        if not coef_c[0, 0] > 0.0:
            raise ValueError(f"coef_c[0, 0] (mean radius, m) must be positive, got {coef_c[0, 0]}")
        self.degree = coef_c.shape[0] - 1
        self.coef_c = np.tril(coef_c)
        self.coef_s = np.tril(coef_s)
        self.rec_a, self.rec_b, self.sectoral = recurrence_tables(self.degree)
        self.kernel_args = (self.coef_c, self.coef_s, self.rec_a, self.rec_b, self.sectoral)
        self.fit_info = {}

    @classmethod
    def fit_radii(cls, directions, radii, degree):
        """Least-squares fit of degree ``degree`` to ``radii`` (m) sampled at unit ``directions`` (k, 3).

        Needs k >= (degree+1)^2 well-spread directions (use >= 3 times that for a stable fit).
        ``fit_info`` gets the number of directions and the RMS / max residual (m).
        """
        degree = _check_degree(degree)
        directions = as_points(directions, "directions")
        radii = np.asarray(radii, dtype=np.float64)
        if radii.shape != (len(directions),) or not np.all(np.isfinite(radii)):
            raise ValueError(f"radii must be {len(directions)} finite values, got shape {radii.shape}")
        n_coef = (degree + 1) ** 2
        if len(directions) < n_coef:
            raise ValueError(f"directions: {len(directions)} samples cannot fit degree {degree} "
                             f"({n_coef} coefficients)")
        rec_a, rec_b, sectoral = recurrence_tables(degree)
        design = np.empty((len(directions), n_coef))
        sh_design_matrix(directions, rec_a, rec_b, sectoral, design)
        coef, *_ = np.linalg.lstsq(design, radii, rcond=None)
        coef_c, coef_s = unpack_coefficients(coef, degree)
        surface = cls(coef_c, coef_s)
        residual = design @ coef - radii
        surface.fit_info = {"directions": len(directions), "rms_residual_m": float(np.sqrt(np.mean(residual ** 2))),
                            "max_residual_m": float(np.abs(residual).max())}
        return surface

    @classmethod
    def fit(cls, shape, degree, n_directions=None, oversampling=4):
        """Fit to a shape model: radii from :func:`cast_from_origin` on a Fibonacci set of directions.

        ``shape`` has ``.vertices`` (n, 3) m and ``.faces`` (m, 3); ``n_directions`` defaults to
        ``oversampling * (degree+1)^2`` (at least 3 times the number of coefficients is sensible).
        Where a ray crosses the mesh more than once (overhang) the outermost crossing is used;
        ``fit_info["non_star_directions"]`` counts those directions.
        """
        degree = _check_degree(degree)
        if n_directions is None:
            if not oversampling >= 1:
                raise ValueError(f"oversampling must be >= 1, got {oversampling!r}")
            n_directions = int(np.ceil(oversampling * (degree + 1) ** 2))
        vertices, faces = shape_arrays(shape)
        directions = fibonacci_directions(n_directions)
        count, radii = cast_from_origin(vertices, faces, directions)
        if np.any(count == 0):
            raise ValueError(f"shape: {int(np.sum(count == 0))} rays from the origin miss the mesh; "
                             "the origin must lie inside the body")
        surface = cls.fit_radii(directions, radii, degree)
        surface.fit_info["non_star_directions"] = int(np.sum(count > 1))
        return surface

    def radius(self, directions):
        """R (m) along unit ``directions`` (k, 3)."""
        directions = as_points(directions, "directions")
        out = np.empty(len(directions))
        sh_radius(directions, self.coef_c, self.coef_s, self.rec_a, self.rec_b, self.sectoral, out)
        return out


def unpack_coefficients(coef, degree):
    """(coef_c, coef_s) (L+1, L+1) from the flat vector in ``sh_design_matrix`` column order."""
    size = degree + 1
    coef_c = np.zeros((size, size))
    coef_s = np.zeros((size, size))
    col = 0
    for m in range(size):
        coef_c[m:, m] = coef[col:col + size - m]
        col += size - m
        if m > 0:
            coef_s[m:, m] = coef[col:col + size - m]
            col += size - m
    return coef_c, coef_s


def shape_arrays(shape):
    """``(vertices (n,3) float64 m, faces (m,3) int64)`` of a shape model, or ValueError."""
    try:
        vertices = np.ascontiguousarray(shape.vertices, dtype=np.float64)
        faces = np.ascontiguousarray(shape.faces, dtype=np.int64)
    except AttributeError as exc:
        raise ValueError(f"shape must have .vertices and .faces, got {type(shape).__name__}") from exc
    if vertices.ndim != 2 or vertices.shape[1] != 3 or faces.ndim != 2 or faces.shape[1] != 3:
        raise ValueError(f"shape must have vertices (n, 3) and faces (m, 3), got {vertices.shape} and {faces.shape}")
    if not np.all(np.isfinite(vertices)):
        raise ValueError("shape.vertices must be finite")
    return vertices, faces


def _check_degree(degree):
    if isinstance(degree, bool) or int(degree) != degree or not 0 <= degree <= MAX_DEGREE:
        raise ValueError(f"degree must be an integer in [0, {MAX_DEGREE}], got {degree!r}")
    return int(degree)


class GridSurface(Surface):
    """A spherical-harmonic surface tabulated on a (theta, phi) grid and interpolated (Catmull-Rom).

    Tabulates R, its tangential gradient (Cartesian components) and the mean curvature at
    (n_theta+1) x n_phi nodes (both poles included; layout in ``grid_kernels``); much cheaper per
    query than the exact sum at high degree, with an interpolation error that falls as the cube of
    the spacing (measured in docs/SURFACE.md). Same conventions as :class:`SphericalHarmonicSurface`.
    Default ``n_theta``: ``max(64, 8 * degree)``, ``n_phi = 2 n_theta``.
    """

    kernel = staticmethod(grid_point)
    batch_kernel = staticmethod(grid_query)

    def __init__(self, harmonics, n_theta=None, n_phi=None):
        if not isinstance(harmonics, SphericalHarmonicSurface):
            raise ValueError(f"harmonics must be a SphericalHarmonicSurface, got {type(harmonics).__name__}")
        if n_theta is None:
            n_theta = max(64, 8 * harmonics.degree)
        if n_phi is None:
            n_phi = 2 * n_theta
        if int(n_theta) != n_theta or n_theta < 4:
            raise ValueError(f"n_theta must be an integer >= 4, got {n_theta!r}")
        if int(n_phi) != n_phi or n_phi < 4 or n_phi % 2:
            raise ValueError(f"n_phi must be an even integer >= 4, got {n_phi!r}")
        self.harmonics = harmonics
        self.table = np.empty((int(n_theta) + 1, int(n_phi), N_FIELDS))
        grid_tabulate(*harmonics.kernel_args, self.table)
        self.kernel_args = (self.table,)


class MeshSurface(Surface):
    """The polyhedral shape model itself as the exact surface.

    Depth is the exact signed distance to the mesh (positive inside; sign from angle-weighted
    pseudonormals, so the mesh must be closed and consistently outward oriented, as ``load_shape``
    checks), foot the closest surface point, found through a bounding-box hierarchy
    (``leaf_size`` faces per leaf), so a query costs O(log m) box tests, not O(m).
    The curvature radius is 1/H with H interpolated from a per-vertex cotangent-Laplacian estimate
    (``mesh_geometry.vertex_mean_curvature``): a local, mesh-resolution estimate.
    """

    kernel = staticmethod(mesh_point)
    batch_kernel = staticmethod(mesh_query)

    def __init__(self, shape, leaf_size=4):
        vertices, faces = shape_arrays(shape)
        fn, face_edges, edge_normals, vertex_normals = pseudonormals(vertices, faces)
        curvature = vertex_mean_curvature(vertices, faces, vertex_normals)
        bvh = build_bvh(vertices, faces, leaf_size)
        self.vertices, self.faces = vertices, faces
        self.kernel_args = (vertices, faces, fn, face_edges, edge_normals, vertex_normals, curvature) + bvh


class PlaneSurface(Surface):
    """The plane through ``point`` (m) with outward ``normal``: exact depth, foot and frame.

    Depth -normal . (x - point) (positive below the plane), curvature radius +inf.
    """

    kernel = staticmethod(plane_point)
    batch_kernel = staticmethod(plane_query)

    def __init__(self, point, normal):
        point = np.asarray(point, dtype=np.float64)
        if point.shape != (3,) or not np.all(np.isfinite(point)):
            raise ValueError(f"point must be a finite 3-vector, got {point!r}")
        self.point = np.ascontiguousarray(point)
        self.normal = _unit_vector(normal, "normal")
        self.kernel_args = (self.point, self.normal)


SURFACE_MODELS = ("spherical_harmonics", "grid", "mesh", "plane")
_FIT_OPTIONS = ("degree", "n_directions", "oversampling")
_OPTIONS = {"spherical_harmonics": _FIT_OPTIONS, "grid": _FIT_OPTIONS + ("n_theta", "n_phi"),
            "mesh": ("leaf_size",), "plane": ("point", "normal")}


def make_surface(name, shape=None, **options):
    """Build a surface model by name (``SURFACE_MODELS``).

    * ``"spherical_harmonics"``: ``degree`` (default 16), optional ``n_directions``, ``oversampling``;
    * ``"grid"``: as above plus ``n_theta``, ``n_phi``;
    * ``"mesh"``: optional ``leaf_size``;
    * ``"plane"``: ``point`` and ``normal`` (``shape`` unused).
    """
    if name not in SURFACE_MODELS:
        raise ValueError(f"name must be one of {SURFACE_MODELS}, got {name!r}")
    unknown = sorted(set(options) - set(_OPTIONS[name]))
    if unknown:
        raise ValueError(f"options {unknown} do not apply to the {name!r} surface (allowed: {_OPTIONS[name]})")
    if name == "plane":
        return PlaneSurface(**options)
    if shape is None:
        raise ValueError(f"shape is required for the {name!r} surface, got None")
    if name == "mesh":
        return MeshSurface(shape, **options)
    grid_options = {k: options.pop(k) for k in ("n_theta", "n_phi") if k in options}
    harmonics = SphericalHarmonicSurface.fit(shape, options.pop("degree", 16), **options)
    return GridSurface(harmonics, **grid_options) if name == "grid" else harmonics
