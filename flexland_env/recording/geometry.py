"""What a recording reads from the simulator (and the env): every access to their attributes is here.

:class:`ProbeGeometry` holds what does not change during a run (chassis triangles, the blocks'
footprints and cylinder size, the site and its surface frame); :func:`read_frame` turns the
simulator's current state into a :class:`Frame` of body-frame arrays [m] and scalars. All
positions are in the asteroid's rotating body frame, ``state.origin + state.position`` (see
:mod:`flexland_env.dynamics.state`). To adapt the recording to a changed simulator, change
this module only.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy.spatial.transform import Rotation

#: ledger terms logged as the series of ``scalars/energy`` [J] (:mod:`flexland_env.dynamics.ledger`).
LEDGER_TERMS = ("kinetic", "membrane", "bending", "gravitational", "centrifugal", "contact_spring",
                "material_dissipation", "collision_dissipation", "jet_work", "flight_freeze", "scheme_dissipation", "mechanical",
                "balance")


@dataclasses.dataclass(frozen=True)
class ProbeGeometry:
    """The fixed geometry of a simulator's probe and landing site (SI units, body frame).

    ``triangles`` (nt, 3) index the chassis vertices 0..nv-1 of ``state.position``;
    ``footprints[b]`` are the chassis vertices inside block b's footprint, ``footprint_rest[b]``
    their rest positions and ``cylinder_rest[b]`` the block cylinder's centre, both in the probe
    frame; ``site`` (3,) the landing site and ``site_normal`` (3,) the surface normal there.
    """

    n_vertices: int
    triangles: np.ndarray
    footprints: tuple
    footprint_rest: tuple
    cylinder_rest: np.ndarray
    block_radius: float
    block_height: float
    site: np.ndarray
    site_normal: np.ndarray
    site_tangents: np.ndarray  # (2, 3): tangent1, tangent2 of the surface at the site

    @classmethod
    def of(cls, sim, site=None) -> "ProbeGeometry":
        """The geometry of ``sim`` (a :class:`flexland_env.dynamics.Simulator`); ``site`` [m] defaults
        to the scene's site ``sim.asteroid.site`` (the surface point below the start)."""
        chassis = sim.probe.chassis
        site = np.array(sim.asteroid.site if site is None else site, dtype=float)
        if site.shape != (3,) or not np.all(np.isfinite(site)):
            raise ValueError(f"site must be a finite (3,) body-frame point [m], got {site!r}")
        q = sim.asteroid.surface.query(site)
        footprints = tuple(np.asarray(f, dtype=np.int64) for f in chassis.block_vertices)
        return cls(n_vertices=sim.probe.n_vertices, triangles=np.asarray(sim.probe.shell.triangles, dtype=np.uint32),
                   footprints=footprints, footprint_rest=tuple(chassis.vertices[f] for f in footprints),
                   cylinder_rest=np.asarray(chassis.block_centres, dtype=float),
                   block_radius=float(chassis.block_radius), block_height=float(chassis.block_height),
                   site=site, site_normal=q.normal[0].copy(),
                   site_tangents=np.stack([q.tangent1[0], q.tangent2[0]]))


@dataclasses.dataclass(frozen=True)
class Frame:
    """One instant of a run: body-frame positions [m], jet forces [N], scalars.

    ``chassis`` (nv, 3) vertex positions and ``normals`` (nv, 3) unit vertex normals
    (area-weighted); ``block_centres`` (B, 3) cylinder centres and ``block_quaternions`` (B, 4)
    their attitudes (x, y, z, w; the cylinder axis is the quaternion's local z);
    ``com`` (3,) centre of mass; ``contacts`` (k, 3) the points in contact; ``jets`` (B, 3) the
    jet force on each block [N, body frame]; ``scalars`` name -> value (``energy/<term>`` [J],
    ``height`` [m] of the centre of mass above the surface, ``drift`` [m] its horizontal
    distance from the site, ``speed`` [m/s] relative to the asteroid, ``contact_fraction``) and
    ``energy`` the ledger terms [J] in the order of ``LEDGER_TERMS``.
    """

    time: float
    chassis: np.ndarray
    normals: np.ndarray
    block_centres: np.ndarray
    block_quaternions: np.ndarray
    com: np.ndarray
    contacts: np.ndarray
    jets: np.ndarray
    scalars: dict
    energy: np.ndarray


def vertex_normals(points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Area-weighted unit vertex normals (n, 3) of counter-clockwise ``triangles`` over ``points``."""
    p = points[triangles]
    face = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])  # twice the area times the unit normal
    corners = triangles.ravel()
    normals = np.stack([np.bincount(corners, np.repeat(face[:, k], 3), minlength=len(points)) for k in range(3)],
                       axis=1)
    length = np.linalg.norm(normals, axis=1)
    return normals / np.where(length > 0.0, length, 1.0)[:, None]


def fit_rotation(rest: np.ndarray, now: np.ndarray) -> np.ndarray:
    """The proper rotation (3, 3) that best maps ``rest`` (k, 3) onto ``now`` (k, 3) after removing
    their centroids (least squares, Kabsch's method; exact for a rigidly moved point set)."""
    a = rest - rest.mean(axis=0)
    b = now - now.mean(axis=0)
    u, _, vt = np.linalg.svd(a.T @ b)
    d = np.sign(np.linalg.det(vt.T @ u.T)) or 1.0
    return vt.T @ np.diag([1.0, 1.0, d]) @ u.T


def read_frame(sim, geometry: ProbeGeometry, jets=None) -> Frame:
    """The current state of ``sim`` as a :class:`Frame`; ``jets`` (B, 3) [N, body frame] defaults to
    the force the simulator applies now (``sim.work.jet_force``)."""
    state = sim.state
    points = state.origin + state.position
    chassis = points[:geometry.n_vertices]
    centres, rotations = [], []
    for footprint, rest, cylinder in zip(geometry.footprints, geometry.footprint_rest, geometry.cylinder_rest):
        now = chassis[footprint]
        rotation = fit_rotation(rest, now)
        centres.append(now.mean(axis=0) + rotation @ (cylinder - rest.mean(axis=0)))
        rotations.append(rotation)
    quaternions = Rotation.from_matrix(np.array(rotations)).as_quat() if rotations else np.zeros((0, 4))
    jets = np.array(sim.work.jet_force if jets is None else jets, dtype=float)
    if jets.shape != (len(centres), 3) or not np.all(np.isfinite(jets)):
        raise ValueError(f"jets must be a finite ({len(centres)}, 3) array of forces [N, body frame], "
                         f"got shape {jets.shape}")
    com, velocity = sim.centre_of_mass()
    offset = com - geometry.site
    horizontal = offset - (offset @ geometry.site_normal) * geometry.site_normal
    in_contact = np.asarray(sim.work.in_contact) > 0
    ledger = sim.ledger().as_dict()
    scalars = {"height": float(-sim.asteroid.surface.query(com).depth[0]), "drift": float(np.linalg.norm(horizontal)),
               "speed": float(np.linalg.norm(velocity)), "contact_fraction": float(in_contact.mean())}
    return Frame(time=float(state.time), chassis=chassis, normals=vertex_normals(chassis, geometry.triangles),
                 block_centres=np.array(centres).reshape(-1, 3), block_quaternions=quaternions,
                 com=com, contacts=points[in_contact], jets=jets, scalars=scalars,
                 energy=np.array([ledger[name] for name in LEDGER_TERMS], dtype=float))


def site_patch(sim, geometry: ProbeGeometry, half_width: float, spacing: float) -> tuple:
    """The scene's contact surface (its surface model, not the shape mesh) around the site: a grid
    of ``spacing`` [m] over a square of ``half_width`` [m] in the site's tangent plane, projected
    onto the surface. Returns (vertices (n, 3), triangles (m, 3), normals (n, 3))."""
    if not (spacing > 0 and half_width >= spacing):
        raise ValueError(f"site patch: need 0 < spacing ({spacing!r}) <= half_width ({half_width!r}) [m]")
    s = np.arange(-half_width, half_width + 0.5 * spacing, spacing)
    u, v = np.meshgrid(s, s, indexing="ij")
    grid = geometry.site + u.reshape(-1, 1) * geometry.site_tangents[0] + v.reshape(-1, 1) * geometry.site_tangents[1]
    q = sim.asteroid.surface.query(grid)
    n = len(s)
    corner = (np.arange(n - 1)[:, None] * n + np.arange(n - 1)[None, :]).ravel()
    triangles = np.concatenate([np.stack([corner, corner + n, corner + n + 1], axis=1),
                                np.stack([corner, corner + n + 1, corner + 1], axis=1)])
    return q.foot.copy(), triangles.astype(np.uint32), q.normal.copy()


def shape_mesh(sim) -> tuple:
    """The asteroid's shape model: (vertices (n, 3) [m, body frame], faces (m, 3), name)."""
    shape = sim.asteroid.shape
    return np.asarray(shape.vertices, dtype=float), np.asarray(shape.faces, dtype=np.uint32), shape.name


def env_jets(env) -> np.ndarray:
    """The jet forces (B, 3) [N, body frame] a FlexProbeLanding env (unwrapped) applied in its last
    step: its site-frame forces turned into the body frame. The env keeps them for its picture; the
    rigid rung steps outside ``sim.core``, so the simulator's own jet array does not hold them."""
    return np.asarray(env.jets, dtype=float) @ np.asarray(env.frame, dtype=float)


def run_events(sim, since: int) -> list:
    """Contact events after the first ``since``: (time [s], "touchdown" or "lift-off", point (3,))."""
    return [(float(t), "touchdown" if sign > 0 else "lift-off", np.asarray(point, dtype=float))
            for sign, t, point, *_ in sim.events[since:]]
