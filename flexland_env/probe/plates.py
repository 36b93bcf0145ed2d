"""Kirchhoff plate checks of the discrete shell: circular and square plates, simply supported or clamped, under a
uniform load or a central point load, against the classical solutions (small deflection).

References (Timoshenko & Woinowsky-Krieger, *Theory of Plates and Shells*, 2nd ed., 1959), with
``D = E h^3 / (12 (1 - nu^2))``, ``a`` the radius of a circular plate or the side of a square one, ``q`` the
pressure [Pa], ``P`` the point load [N]; the centre deflection is ``w = alpha q a^4 / D`` or ``alpha P a^2 / D``:

* circle, uniform: simply supported ``alpha = (5 + nu) / (64 (1 + nu))``, clamped ``1 / 64``;
* circle, point: simply supported ``(3 + nu) / (16 pi (1 + nu))``, clamped ``1 / (16 pi)``;
* square, simply supported: Navier's double series, uniform
  ``alpha = 16 / pi^6 sum_{m, n odd} (-1)^((m + n)/2 - 1) / (m n (m^2 + n^2)^2)`` (0.00406235), point
  ``4 / pi^4 sum_{m, n odd} 1 / (m^2 + n^2)^2`` (0.0116008, summed here to m, n < 4000 with the tail estimated);
* square, clamped: uniform 0.00126532 (the converged series of Taylor & Govindjee, Int. J. Numer. Meth.
  Biomed. Eng. 2004; the book's table gives 0.00126), point 0.00560 (the book's table).

Meshes: the circle is the chassis' ring mesh (:func:`~flexland_env.probe.chassis.disk_mesh`, ``n`` rings, edge
``a / n``); the square is :func:`~flexland_env.probe.structure.strip_mesh` with ``n x n`` cells and one of its
diagonal patterns. Supports: ``"simple"`` holds the boundary's displacements (its rotation free), ``"clamped"``
holds displacements and rotation (:meth:`~flexland_env.probe.structure.ShellStructure.clamp`, Koiter bending
only), ``"ghost_ring"`` pins the boundary and one more ring (or row) of vertices outside it (the clamp of a model
without rotational degrees of freedom; it moves the clamp by up to one cell).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from .chassis import disk_mesh
from .materials import Material
from .shell import DiscreteShell
from .structure import DIAGONALS, ShellStructure, strip_mesh

__all__ = ["PLATE_LOADS", "PLATE_SHAPES", "PLATE_SUPPORTS", "DomeCheck", "PlateCheck", "dome_check", "plate_check",
           "plate_coefficient"]

PLATE_SHAPES = ("circle", "square")
PLATE_SUPPORTS = ("simple", "clamped", "ghost_ring")
PLATE_LOADS = ("uniform", "point")
PLATE_MATERIAL = Material("plate", 1e9, 0.3, 1000.0)  # linear checks: E and h only scale the deflection
PLATE_THICKNESS = 0.01  # m
DEFLECTION = 1e-4  # reference centre deflection, in thicknesses (linear range)


def _navier_point_series(terms: int = 4000) -> float:
    """``sum_{m, n odd} 1 / (m^2 + n^2)^2`` with the tail beyond ``m, n < terms`` estimated by its integral."""
    odd = np.arange(1, terms, 2, dtype=float)
    total = 0.0
    for m in odd:
        total += float(np.sum(1.0 / (m * m + odd * odd) ** 2))
    # the odd lattice beyond radius R has density 1/4: tail ~ (1/4) int_R^inf 2 pi r / (2 r^4) ... over a quadrant
    radius = float(terms)
    return total + (math.pi / 2.0) / 4.0 / (2.0 * radius**2)


def plate_coefficient(shape: str, support: str, load: str, poisson_ratio: float) -> float:
    """``alpha`` of the centre deflection ``w = alpha q a^4 / D`` (uniform) or ``alpha P a^2 / D`` (point);
    ``support`` is ``"simple"`` or ``"clamped"`` (a ghost ring is a clamp)."""
    nu = poisson_ratio
    clamped = support != "simple"
    if shape == "circle":
        if load == "uniform":
            return 1.0 / 64.0 if clamped else (5.0 + nu) / (64.0 * (1.0 + nu))
        return 1.0 / (16.0 * math.pi) if clamped else (3.0 + nu) / (16.0 * math.pi * (1.0 + nu))
    if clamped:
        return 0.00126532 if load == "uniform" else 0.00560
    if load == "uniform":
        m = np.arange(1, 400, 2, dtype=float)
        mm, nn = np.meshgrid(m, m, indexing="ij")
        sign = (-1.0) ** ((mm + nn) / 2.0 - 1.0)
        return float(16.0 / math.pi**6 * np.sum(sign / (mm * nn * (mm**2 + nn**2) ** 2)))
    return 4.0 / math.pi**4 * _navier_point_series()


@dataclass(frozen=True)
class PlateCheck:
    """One plate solve: centre deflection ``w`` [m] against ``w_reference`` [m], ``error`` (relative), the mesh
    (``vertices``, ``triangles``, ``edge_length`` [m] = the cell size), the unknowns and the solve's wall time [s]."""

    shape: str
    support: str
    load: str
    mesh: str
    n: int
    bending: str
    w: float
    w_reference: float
    error: float
    edge_length: float
    vertices: int
    triangles: int
    unknowns: int
    wall_s: float


def _plate_mesh(shape: str, mesh: str, n: int, ghost: bool):
    """Vertices, triangles, boundary vertices, ghost vertices (outside the boundary), centre vertex."""
    a = 1.0
    cell = a / n
    if shape == "circle":
        if mesh != "ring":
            raise ValueError(f"mesh = {mesh!r}: the circle has the ring mesh only ('ring')")
        v, t = disk_mesh(a + (cell if ghost else 0.0), cell)
        r = np.hypot(v[:, 0], v[:, 1])
        boundary = np.flatnonzero(np.abs(r - a) < 1e-9)
        outside = np.flatnonzero(r > a + 1e-9)
    else:
        if mesh not in DIAGONALS:
            raise ValueError(f"mesh = {mesh!r}; allowed for the square: {DIAGONALS}")
        if n % 2:
            raise ValueError(f"n = {n}: the square needs an even number of cells (a vertex at the centre)")
        k = n + 2 if ghost else n
        side = a + (2 * cell if ghost else 0.0)
        v, t = strip_mesh(side, side, k, k, start=-0.5 * side, diagonals=mesh)
        r = np.maximum(np.abs(v[:, 0]), np.abs(v[:, 1]))
        boundary = np.flatnonzero(np.abs(r - 0.5 * a) < 1e-9)
        outside = np.flatnonzero(r > 0.5 * a + 1e-9)
    centre = int(np.argmin(np.hypot(v[:, 0], v[:, 1])))
    return v, t, boundary, outside, centre


def plate_check(shape: str, support: str, load: str, mesh: str, n: int, bending: str = "koiter",
                midedge: str = "director", curvature: str = "tan") -> PlateCheck:
    """Solve one plate problem (radius or side 1 m, :data:`PLATE_MATERIAL`, :data:`PLATE_THICKNESS`) and compare
    its centre deflection with :func:`plate_coefficient`. ``n``: rings (circle) or cells per side (square);
    ``bending``: ``"hinge"`` or ``"koiter"`` (``midedge``, ``curvature`` as in
    :class:`~flexland_env.probe.shell.DiscreteShell`)."""
    for name, value, allowed in (("shape", shape, PLATE_SHAPES), ("support", support, PLATE_SUPPORTS),
                                 ("load", load, PLATE_LOADS)):
        if value not in allowed:
            raise ValueError(f"{name} = {value!r}; allowed: {allowed}")
    if not (isinstance(n, (int, np.integer)) and n >= 2):
        raise ValueError(f"n = {n!r}; allowed: an integer >= 2")
    if support == "clamped" and bending != "koiter":
        raise ValueError("support = 'clamped' needs bending = 'koiter' (use 'ghost_ring' for the hinge model)")
    v, t, boundary, outside, centre = _plate_mesh(shape, mesh, n, support == "ghost_ring")
    mat, h = PLATE_MATERIAL, PLATE_THICKNESS
    d = mat.bending_stiffness(h)
    start = time.perf_counter()
    shell = DiscreteShell(v, t, mat, h, curvature=curvature, bending=bending, midedge=midedge)
    structure = ShellStructure(shell)
    if support == "clamped":
        structure.clamp(boundary)
    else:
        structure.pin(np.r_[boundary, outside])
    alpha = plate_coefficient(shape, support, load, mat.poisson_ratio)
    w_reference = DEFLECTION * h
    if load == "uniform":
        q = w_reference * d / alpha  # a = 1 m
        inside = ~np.isin(t, outside).any(axis=1)
        nodal = np.bincount(t[inside].ravel(), np.repeat(shell.rest_areas[inside] / 3.0, 3), minlength=len(v))
        structure.add_load(np.arange(len(v)), -q * nodal[:, None] * np.array([0.0, 0.0, 1.0]))
    else:
        structure.add_load([centre], [0.0, 0.0, -w_reference * d / alpha])
    result = structure.solve_static()
    wall = time.perf_counter() - start
    w = -float(result.displacements[centre, 2])
    unknowns = int((~structure.fixed).sum() + (~structure.fixed_directors).sum())
    return PlateCheck(shape, support, load, mesh, int(n), bending if bending == "hinge" else f"koiter-{midedge}", w,
                      w_reference, w / w_reference - 1.0, 1.0 / n, len(v), len(t), unknowns, wall)


@dataclass(frozen=True)
class DomeCheck:
    """The point-load stiffness of a spherical cap at its apex against Reissner's: ``ratio = k / k_Reissner``."""

    edge_length: float
    bending: str
    stiffness: float
    reissner: float
    ratio: float
    vertices: int
    wall_s: float


def dome_check(edge_length: float, bending: str = "koiter", midedge: str = "director", curvature: str = "tan",
               height: float = 0.3) -> DomeCheck:
    """A 0.3 m dome over the chassis' 1 m rim circle (sphere radius 1.82 m; 2 cm, 1 MPa, Poisson 0.4), rim pinned,
    a small load at its apex, against Reissner's stiffness of a point-loaded spherical shell
    ``k = 4 E h^2 / (R sqrt(3 (1 - nu^2)))`` (Reissner 1946; e.g. Vella et al., Proc. R. Soc. A 468, 2012,
    Eq. 1.1). The bending length ``sqrt(R h) / (12 (1 - nu^2))^(1/4)`` is 0.11 m, the rim 10 of them away."""
    from .chassis import CHASSIS_RADIUS, cap_sphere_radius, dome_mesh

    young, nu, h = 1e6, 0.4, 0.02
    mat = Material("dome", young, nu, 1000.0)
    sphere = cap_sphere_radius(CHASSIS_RADIUS, height)
    reissner = 4.0 * young * h**2 / (sphere * math.sqrt(3.0 * (1.0 - nu**2)))
    start = time.perf_counter()
    vertices, triangles = dome_mesh(CHASSIS_RADIUS, height, edge_length)
    structure = ShellStructure(DiscreteShell(vertices, triangles, mat, h, curvature=curvature, bending=bending,
                                             midedge=midedge))
    structure.pin(np.flatnonzero(vertices[:, 2] == 0.0))
    apex = int(np.argmax(vertices[:, 2]))
    load = 1e-4 * reissner * h  # a deflection of 1e-4 thicknesses: linear
    structure.add_load([apex], [0.0, 0.0, -load])
    deflection = -structure.solve_static(tol=1e-14).displacements[apex, 2]
    k = load / deflection
    return DomeCheck(edge_length, bending if bending == "hinge" else f"koiter-{midedge}", k, reissner, k / reissner,
                     len(vertices), time.perf_counter() - start)
