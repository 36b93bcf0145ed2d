"""Chassis mesh and mass blocks of the flexible probe (paper Sec. III.A, Fig. 4-6).

Chassis: a disk of radius 1 m (2 m diameter), 2 cm thick, 44 kg, meshed on its
mid-surface (the plane z = 0 of the probe frame, normal +z) by :func:`chassis_mesh`, which conforms to
the three block footprints: each footprint circle is meshed on its own (its centre and concentric rings,
the outer one on the circle, at least 6 nodes), the disk's concentric rings of nodes (ring spacing and
in-ring spacing both close to the target edge length, alternate rings turned by half a spacing) lose the
nodes inside a footprint or within ``FOOTPRINT_MARGIN`` edge lengths of its circle, the disk's nodes but
for its centre and its two outer rings are smoothed, and the whole is Delaunay-triangulated with
``scipy.spatial.Delaunay``. So every vertex on or inside a footprint circle belongs to that footprint's own
pattern, at every edge length from 0.05 to 0.4 m (the worst triangles: 24 degrees and aspect ratio 2.0 up
to 0.15 m edges; 19 degrees and 2.9 coarser, ``tests/test_chassis.py``). :func:`disk_mesh` is the plain
ring disk (no footprints), for plate checks.

Dome (the paper's Fig. 11 "straw hat", ``dome_height > 0``): the mid-surface is a spherical
cap over the same 1 m rim circle (rim in the plane z = 0, apex at z = ``dome_height`` on +z,
normal outward). :func:`dome_mesh` maps the disk mesh of radius equal to the cap's meridian
length onto the cap, each ring to the cap at its arc length from the apex, so meridian edges keep
their length; the chassis' dome is :func:`chassis_mesh`'s mesh of that disk mapped the same way, its
footprints placed so that they land on their circles seen from +z. Its 44 kg are lumped by the
triangles' true (curved-mesh) areas. The three
blocks stay, at the same horizontal places, their tops flush with the cap's top surface at
their centres (the cylinder axes stay along +z; the cap there slopes by
``asin(0.6 / R_sphere)``, 19 degrees for a 0.3 m dome).

Mass blocks (the paper gives only their distance from the centre, 0.6 m, and "embedded
in the chassis through the bottom", Fig. 5; the rest is chosen here):

* three blocks, 74 kg together (74/3 kg each), centred 0.6 m from the chassis centre at
  azimuths 0, 120 and 240 degrees about +z (block 0 on +x);
* each block a solid steel cylinder (7850 kg/m^3) of footprint radius 0.15 m, whose
  height follows from its mass: ``H = m / (rho pi r^2) = 44.4 mm``; its top face is flush
  with the chassis top (z = +h/2), so it fills the chassis thickness and protrudes
  ``H - h = 24.4 mm`` below it; centre of mass at ``z = h/2 - H/2``;
* the block is attached to the chassis vertices on and inside its footprint circle
  (``block_vertices``): as a rigid body bound to those vertices (cheap, exactly rigid),
  or, as in the paper, as steel shell triangles (``block_triangles``, centroid inside the
  footprint) with the block mass lumped on ``block_vertices`` (``block_vertex_masses``).

Masses: ``chassis_masses`` (lumped area / 3, scaled) sum to exactly 44 kg, ``block_masses``
and ``block_vertex_masses`` each to exactly 74 kg (``math.fsum``; the last bit is
corrected on one entry).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial import Delaunay

from .materials import PRESETS

__all__ = ["Chassis", "MeshQuality", "cap_meridian", "cap_sphere_radius", "chassis_mesh", "disk_mesh", "dome_mesh",
           "make_chassis", "mesh_quality"]

CHASSIS_RADIUS = 1.0  # m
CHASSIS_THICKNESS = 0.02  # m
CHASSIS_MASS = 44.0  # kg
BLOCKS_MASS = 74.0  # kg, the three blocks together
BLOCK_OFFSET = 0.6  # m, block centre from the chassis centre
BLOCK_RADIUS = 0.15  # m, footprint radius (chosen)
BLOCK_AZIMUTHS = np.deg2rad([0.0, 120.0, 240.0])
FOOTPRINT_MARGIN = 0.3  # of the edge length: disk nodes closer to a footprint circle are dropped (chassis_mesh)
FOOTPRINT_ROUNDING = 1e-9  # relative: a vertex this close outside a footprint circle lies on it
SMOOTHING_PASSES = 5  # Laplacian passes over the disk's nodes off the footprints and the outer rings (chassis_mesh)
#: the disk's outer rings that smoothing leaves in place: the rim and the ring inside it (smoothed, that ring
#: moves towards the rim, and the rim vertices' small lumped masses halve the stable step at 0.1 m edges).
RIM_RINGS_KEPT = 2


@dataclass(frozen=True)
class MeshQuality:
    """Triangle quality: angles [deg], aspect ratio (longest edge / (2 sqrt(3) inradius),
    1 for equilateral) and edge lengths [m]."""

    min_angle: float
    max_angle: float
    max_aspect: float
    mean_edge: float
    min_edge: float
    max_edge: float


def mesh_quality(vertices, triangles) -> MeshQuality:
    """Quality of a triangle mesh (vertices (n, 3) [m], triangles (nt, 3))."""
    p = np.asarray(vertices, float)[np.asarray(triangles)]
    e = p[:, [2, 0, 1]] - p[:, [1, 2, 0]]
    lengths = np.linalg.norm(e, axis=2)
    cosines = np.stack([-(e[:, (i + 1) % 3] * e[:, (i + 2) % 3]).sum(1) for i in range(3)], 1)
    angles = np.degrees(np.arccos(np.clip(cosines / (lengths[:, [1, 2, 0]] * lengths[:, [2, 0, 1]]), -1, 1)))
    area = 0.5 * np.linalg.norm(np.cross(e[:, 0], e[:, 1]), axis=1)
    inradius = 2.0 * area / lengths.sum(1)
    aspect = lengths.max(1) / (2.0 * math.sqrt(3.0) * inradius)
    return MeshQuality(angles.min(), angles.max(), aspect.max(), lengths.mean(), lengths.min(), lengths.max())


def _ring_points(radius: float, edge_length: float, node_spacing: float | None = None) -> np.ndarray:
    """Concentric rings of a disk of ``radius`` [m] about the origin, ``(n, 2)`` [m]: the centre, then
    ``round(radius / edge_length)`` rings (at least one) evenly spaced out to ``radius``, each with nodes about
    ``node_spacing`` [m] apart (None: the ring spacing; at least 6 nodes), odd rings turned by half a node
    spacing."""
    n_rings = max(1, round(radius / edge_length))
    spacing = radius / n_rings
    along = spacing if node_spacing is None else node_spacing
    points = [np.zeros((1, 2))]
    for k in range(1, n_rings + 1):
        r = k * spacing
        n = max(6, round(2.0 * math.pi * r / along))
        phi = (np.arange(n) + 0.5 * (k % 2)) * (2.0 * math.pi / n)
        points.append(np.column_stack((r * np.cos(phi), r * np.sin(phi))))
    return np.vstack(points)


def _triangulate(xy: np.ndarray) -> np.ndarray:
    """Delaunay triangles ``(nt, 3)`` of the points ``xy (n, 2)``, counter-clockwise (normal +z)."""
    tri = Delaunay(xy).simplices.astype(np.int64)
    a, b, c = xy[tri[:, 0]], xy[tri[:, 1]], xy[tri[:, 2]]
    clockwise = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]) < 0
    tri[clockwise] = tri[clockwise][:, [0, 2, 1]]
    return tri


def disk_mesh(radius: float, edge_length: float):
    """Triangulated disk in the plane z = 0: ``vertices (n, 3)`` [m] and counter-clockwise
    ``triangles (nt, 3)`` (normal +z); ring spacing ``radius / round(radius / edge_length)``."""
    if not (radius > 0):
        raise ValueError(f"radius = {radius!r} is outside the allowed range (0, inf)")
    if not (0 < edge_length <= radius):
        raise ValueError(f"edge_length = {edge_length!r} is outside the allowed range (0, radius = {radius}]")
    xy = _ring_points(radius, edge_length)
    return np.column_stack((xy, np.zeros(len(xy)))), _triangulate(xy)


def cap_sphere_radius(radius: float, height: float) -> float:
    """Radius [m] of the sphere whose cap over a rim circle of ``radius`` [m] rises ``height`` [m]."""
    return (radius**2 + height**2) / (2.0 * height)


def dome_mesh(radius: float, height: float, edge_length: float):
    """Triangulated spherical cap: rim circle of ``radius`` [m] in the plane z = 0, apex at
    z = ``height`` [m] (``0 < height <= radius``: at most a hemisphere); ``vertices (n, 3)`` [m]
    and ``triangles (nt, 3)`` counter-clockwise seen from outside (normal away from the sphere's
    centre, +z at the apex).

    The disk mesh of radius ``R phi0`` (the cap's meridian length: sphere radius ``R``, half
    angle ``phi0``) with ``edge_length`` is mapped point by point: a point at distance ``s`` from
    the centre at azimuth ``a`` goes to polar angle ``s / R`` on the sphere at the same azimuth
    (rings stay rings, the rim ring lands on the rim circle; azimuthal edges shrink by
    ``sin(s/R) / (s/R)``, to 0.64 at a hemisphere's rim).
    """
    if not (radius > 0):
        raise ValueError(f"radius = {radius!r} is outside the allowed range (0, inf)")
    if not (0 < height <= radius):
        raise ValueError(f"height = {height!r} is outside the allowed range (0, radius = {radius}] (at most a hemisphere)")
    flat, triangles = disk_mesh(cap_meridian(radius, height), edge_length)
    return _cap_points(flat[:, :2], radius, height), triangles


def cap_meridian(radius: float, height: float) -> float:
    """Arc length [m] from the apex to the rim of the cap of rim ``radius`` [m] rising ``height`` [m]."""
    sphere = cap_sphere_radius(radius, height)
    return sphere * math.atan2(radius, sphere - height)


def _cap_points(flat: np.ndarray, radius: float, height: float) -> np.ndarray:
    """Points ``flat (n, 2)`` [m] of the disk of radius :func:`cap_meridian` mapped onto the cap (``(n, 3)`` [m]):
    distance ``s`` from the centre to polar angle ``s / R`` at the same azimuth; the rim exactly in z = 0."""
    sphere = cap_sphere_radius(radius, height)
    s = np.hypot(flat[:, 0], flat[:, 1])
    polar = s / sphere
    azimuth = np.arctan2(flat[:, 1], flat[:, 0])
    vertices = np.column_stack((sphere * np.sin(polar) * np.cos(azimuth), sphere * np.sin(polar) * np.sin(azimuth),
                                sphere * np.cos(polar) - (sphere - height)))
    rim = np.isclose(s, cap_meridian(radius, height), rtol=0.0, atol=1e-12 * sphere)
    vertices[rim, 2] = 0.0  # the rim exactly in z = 0 (cos(phi0) R - (R - h) is zero up to round-off)
    return vertices


def chassis_mesh(edge_length: float, block_radius: float = BLOCK_RADIUS, dome_height: float = 0.0):
    """The chassis mid-surface meshed to conform to the three block footprints: ``vertices (n, 3)`` [m] and
    counter-clockwise ``triangles (nt, 3)`` (normal +z, outward on a dome).

    Each footprint (the circle of ``block_radius`` [m] about a block's centre, seen from +z) is meshed on its
    own as a small ring disk (:func:`disk_mesh`'s rings, their nodes ``min(edge_length, block_radius)`` apart
    along each ring: its centre and at least one ring of at least 6 nodes on its circle), turned with its
    block's azimuth so that the three are alike. The disk's rings (of radius 1 m, or the dome's meridian
    length) lose every node inside a footprint or closer than ``FOOTPRINT_MARGIN * edge_length`` to its
    circle; the nodes left, but for the centre (a dome's apex) and the ``RIM_RINGS_KEPT`` outer rings, are
    moved ``SMOOTHING_PASSES`` times to the mean of their Delaunay neighbours (the footprints stay), and the
    points are Delaunay-triangulated. A dome is the same construction on the disk of its meridian length,
    mapped onto the cap as :func:`dome_mesh` maps it, the footprints placed so that they land on their
    circles seen from +z. The vertices on and inside a footprint circle are then that footprint's own nodes
    (the smoothed nodes stay more than 0.3 edge lengths outside it at every edge of ``tests/test_chassis.py``).
    """
    if not (0 < edge_length <= CHASSIS_RADIUS):
        raise ValueError(f"edge_length = {edge_length!r} is outside the allowed range (0, {CHASSIS_RADIUS}] m")
    if dome_height > 0.0:
        sphere = cap_sphere_radius(CHASSIS_RADIUS, dome_height)
        extent = cap_meridian(CHASSIS_RADIUS, dome_height)

        def seen_from_above(flat):  # the horizontal position of a flat point once on the cap
            s = np.hypot(flat[:, 0], flat[:, 1])
            return flat * np.divide(sphere * np.sin(s / sphere), s, out=np.ones_like(s), where=s > 0)[:, None]

        def flattened(horizontal):  # its inverse
            rho = np.hypot(horizontal[:, 0], horizontal[:, 1])
            return horizontal * np.divide(sphere * np.arcsin(rho / sphere), rho, out=np.ones_like(rho),
                                          where=rho > 0)[:, None]
    else:
        extent = CHASSIS_RADIUS

        def seen_from_above(flat):
            return flat

        flattened = seen_from_above
    outer = _ring_points(extent, edge_length)
    above = seen_from_above(outer)
    keep = np.ones(len(outer), dtype=bool)
    footprints = []
    for azimuth in BLOCK_AZIMUTHS:
        centre = BLOCK_OFFSET * np.array([math.cos(azimuth), math.sin(azimuth)])
        keep &= np.hypot(*(above - centre).T) >= block_radius + FOOTPRINT_MARGIN * edge_length
        turn = azimuth + math.pi / 6.0
        rotation = np.array([[math.cos(turn), -math.sin(turn)], [math.sin(turn), math.cos(turn)]])
        ring_disk = _ring_points(block_radius, min(edge_length, block_radius), min(edge_length, block_radius))
        footprints.append(flattened(ring_disk @ rotation.T + centre))
    xy = np.vstack([outer[keep], *footprints])
    movable = np.zeros(len(xy), dtype=bool)
    spacing = extent / max(1, round(extent / edge_length))  # of the disk's rings
    radial = np.hypot(*outer[keep].T)
    movable[: keep.sum()] = (radial > 0.0) & (radial < extent - (RIM_RINGS_KEPT - 0.5) * spacing)  # not the centre
    for _ in range(SMOOTHING_PASSES):
        edges = np.unique(np.sort(_triangulate(xy)[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1), axis=0)
        total = np.zeros_like(xy)
        np.add.at(total, edges[:, 0], xy[edges[:, 1]])
        np.add.at(total, edges[:, 1], xy[edges[:, 0]])
        count = np.bincount(edges.ravel(), minlength=len(xy))
        xy[movable] = total[movable] / count[movable, None]
    triangles = _triangulate(xy)
    if dome_height > 0.0:
        return _cap_points(xy, CHASSIS_RADIUS, dome_height), triangles
    return np.column_stack((xy, np.zeros(len(xy)))), triangles


def _exact_sum(masses: np.ndarray, total: float) -> np.ndarray:
    """Scale ``masses`` to sum to ``total`` and fix the last bits so ``math.fsum`` is exact."""
    m = masses * (total / masses.sum())
    k = int(np.argmax(m))
    for _ in range(8):
        error = total - math.fsum(m)
        if error == 0.0:
            return m
        m[k] += error
    raise ArithmeticError("could not make the masses sum exactly")  # pragma: no cover


@dataclass(frozen=True)
class Chassis:
    """The probe's chassis mesh, masses and mass blocks (probe frame, SI units).

    Attributes:
        vertices (n, 3) [m], triangles (nt, 3): mid-surface mesh, normal +z (outward on a dome).
        thickness [m], radius [m] (of the rim circle), dome_height [m] (0: the flat disk).
        chassis_masses (n,) [kg]: lumped chassis mass, fsum exactly 44 kg.
        block_centres (3, 3) [m]: block centres of mass.
        block_masses (3,) [kg]: fsum exactly 74 kg.
        block_inertia (3, 3) [kg m^2]: inertia of one block about its centre of mass,
            axes of the probe frame (cylinder axis along z).
        block_radius, block_height [m].
        block_vertices: tuple of three index arrays, the vertices on and inside each footprint circle.
        block_triangles: tuple of three index arrays, the triangles whose centroid is
            inside each footprint (steel shell regions).
        block_vertex_masses (n,) [kg]: the block masses lumped on ``block_vertices``
            (by vertex area), fsum exactly 74 kg.
    """

    vertices: np.ndarray
    triangles: np.ndarray
    thickness: float
    radius: float
    dome_height: float
    chassis_masses: np.ndarray
    block_centres: np.ndarray
    block_masses: np.ndarray
    block_inertia: np.ndarray
    block_radius: float
    block_height: float
    block_vertices: tuple
    block_triangles: tuple
    block_vertex_masses: np.ndarray

    @property
    def total_mass(self) -> float:
        """Chassis + blocks [kg]."""
        return math.fsum(self.chassis_masses) + math.fsum(self.block_masses)


def make_chassis(edge_length: float = 0.1, block_radius: float = BLOCK_RADIUS, dome_height: float = 0.0) -> Chassis:
    """Build the chassis mesh (:func:`chassis_mesh`) with target ``edge_length`` [m] and the three mass blocks.

    ``dome_height`` [m]: 0 for the flat disk, in (0, 1] for a spherical cap rising that much
    over its rim. The mesh conforms to the footprints of ``block_radius`` [m], so every edge length up to the
    chassis radius carries the blocks, each bound to the vertices on and inside its footprint circle.
    """
    if not (0 < block_radius < CHASSIS_RADIUS - BLOCK_OFFSET):
        raise ValueError(f"block_radius = {block_radius!r} is outside the allowed range (0, {CHASSIS_RADIUS - BLOCK_OFFSET})")
    if not (0.0 <= dome_height <= CHASSIS_RADIUS):
        raise ValueError(f"dome_height = {dome_height!r} is outside the allowed range [0, {CHASSIS_RADIUS}] m")
    vertices, triangles = chassis_mesh(edge_length, block_radius, dome_height)
    if dome_height > 0.0:
        sphere = cap_sphere_radius(CHASSIS_RADIUS, dome_height)
        block_top = math.sqrt(sphere**2 - BLOCK_OFFSET**2) - (sphere - dome_height)  # the cap above a block centre
    else:
        block_top = 0.0
    p = vertices[triangles]
    area = 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)
    vertex_area = np.bincount(triangles.ravel(), np.repeat(area / 3.0, 3), minlength=len(vertices))
    chassis_masses = _exact_sum(vertex_area, CHASSIS_MASS)

    steel = PRESETS["steel"]
    block_mass = BLOCKS_MASS / 3.0
    height = block_mass / (steel.density * math.pi * block_radius**2)
    z_c = block_top + 0.5 * CHASSIS_THICKNESS - 0.5 * height
    centres = np.column_stack(
        (BLOCK_OFFSET * np.cos(BLOCK_AZIMUTHS), BLOCK_OFFSET * np.sin(BLOCK_AZIMUTHS), np.full(3, z_c))
    )
    centroids = p.mean(axis=1)
    block_vertices, block_triangles = [], []
    lumped = np.zeros(len(vertices))
    for c in centres:
        # on the circle up to round-off (the footprint's ring nodes), or inside it
        inside = np.flatnonzero(np.hypot(*(vertices[:, :2] - c[:2]).T) <= block_radius * (1.0 + FOOTPRINT_ROUNDING))
        block_vertices.append(inside)
        block_triangles.append(np.flatnonzero(np.hypot(*(centroids[:, :2] - c[:2]).T) <= block_radius))
        lumped[inside] += block_mass * vertex_area[inside] / vertex_area[inside].sum()
    inertia = np.diag(
        [block_mass * (3 * block_radius**2 + height**2) / 12.0] * 2 + [0.5 * block_mass * block_radius**2]
    )
    nonzero = lumped > 0
    lumped[nonzero] = _exact_sum(lumped[nonzero], BLOCKS_MASS)
    return Chassis(
        vertices=vertices,
        triangles=triangles,
        thickness=CHASSIS_THICKNESS,
        radius=CHASSIS_RADIUS,
        dome_height=float(dome_height),
        chassis_masses=chassis_masses,
        block_centres=centres,
        block_masses=_exact_sum(np.full(3, block_mass), BLOCKS_MASS),
        block_inertia=inertia,
        block_radius=block_radius,
        block_height=height,
        block_vertices=tuple(block_vertices),
        block_triangles=tuple(block_triangles),
        block_vertex_masses=lumped,
    )
