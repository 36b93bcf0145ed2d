"""The scene compiled once into an immutable model: the asteroid's rungs, the probe's arrays, the contact constants
and the kernels' named tuples, with what is derived from them (mass shares, rim, compliance, exact gravity).

    model = SceneModel(load_scene("configs/paper_silicone.yaml"))
    state = model.initial_state(model.scene.initial)
    work = Workspace(model)
    model.refresh(state, work)          # right-hand side and sample reads at the state, into the workspace

What changes during a run is elsewhere: the :class:`~flexland_env.dynamics.state.State` (what the steppers
integrate) and the :class:`~flexland_env.dynamics.workspace.Workspace` (scratch, jets, anchor, clearances).
"""

from __future__ import annotations

from functools import cached_property

import numpy as np

from ..asteroid.body import Asteroid
from ..asteroid.fields import anchor_gravity, gravity_bundle, needs_anchor
from ..asteroid.gravity import PolyhedronGravity
from ..config import InitialConfig, SceneConfig
from ..probe.model import ProbeModel, build_probe_model
from ..rotations import quaternion_multiply, rotation_matrix
from .compliance import point_compliance
from .core import Core
from .forces import evaluate
from .frame import centrifugal_potential
from .sample import MassShares, rim_normal, rim_rows, sample_reads
from .state import State, mass_centre
from .threads import one_blas_thread


class SceneModel:
    """A scene compiled for the dynamics core (see the module docstring); nothing of it changes during a run.

    ``scene`` is the scene it was compiled from (its ``initial`` section only places the local rungs' site: a state
    starts from any ``initial``), ``asteroid`` the body with its gravity and surface rungs, ``probe`` the probe's
    arrays (:class:`~flexland_env.probe.model.ProbeModel`), ``core`` the kernels' named tuples
    (:class:`~flexland_env.dynamics.core.Core`), ``gravity`` the gravity rung's
    (:class:`~flexland_env.asteroid.fields.Gravity`) as built, with no anchor yet: each workspace takes its own copy.
    """

    def __init__(self, scene: SceneConfig):
        self.scene = scene
        start = np.asarray(scene.initial.position, dtype=float)
        # on one BLAS thread: the sums of the body's least-squares surface fit are ordered by BLAS's thread
        # count, and the body is built once per process and shared (Asteroid.from_config), so a body built on
        # more threads would give every later scene of the process other bits than a process that built it on one
        with one_blas_thread():
            self.asteroid = Asteroid.from_config(scene.asteroid, site_direction=start)
            self.probe: ProbeModel = build_probe_model(scene.probe, scene.contact)
            self.core = Core.build(self.probe, self.asteroid, scene.contact)
        self.gravity = gravity_bundle(self.asteroid.gravity)

    @property
    def spin_rate(self) -> float:
        """The asteroid's spin rate [rad/s] about +z."""
        return self.core.spin

    def initial_state(self, initial: InitialConfig) -> State:
        """The state an ``initial`` section gives: the probe's rest shape turned by the attitude, placed and moving."""
        probe = self.probe
        rotation = rotation_matrix(initial.attitude)
        omega = np.asarray(initial.angular_velocity, dtype=float)
        velocity = np.asarray(initial.velocity, dtype=float)
        position = probe.rest_position @ rotation.T
        centre = probe.block_rest_centre @ rotation.T
        attitude = np.array([quaternion_multiply(initial.attitude, q) for q in probe.block_rest_attitude]).reshape(-1, 4)
        rate = np.empty((probe.n_blocks, 3))
        for b in range(probe.n_blocks):
            absolute = omega + np.array([0.0, 0.0, self.spin_rate])
            rate[b] = rotation_matrix(attitude[b]).T @ absolute
        return State(
            time=0.0,
            origin=np.asarray(initial.position, dtype=float).copy(),
            position=position,
            velocity=velocity + np.cross(omega, position),
            block_centre=centre,
            block_velocity=velocity + np.cross(omega, centre),
            block_attitude=attitude,
            block_rate=rate,
            spring=np.zeros_like(position),
            integrals=np.zeros(3),
            directors=np.zeros(len(probe.shell.koiter.edges) if probe.shell.koiter is not None else 0),
        )

    # ------------------------------------------------------------------ derived, once
    @cached_property
    def mass_shares(self) -> MassShares:
        """Each point's and each block's share of the probe's mass
        (:class:`~flexland_env.dynamics.sample.MassShares`)."""
        free = self.probe.point_block < 0
        total = self.probe.point_mass[free].sum() + self.probe.block_mass.sum()
        return MassShares(np.where(free, self.probe.point_mass, 0.0) / total, self.probe.block_mass / total)

    @cached_property
    def rim_edges(self) -> np.ndarray:
        """The chassis' boundary edges (2, n_rim): start and end points, directed as its triangles run (each
        interior edge is run both ways by its two triangles, a boundary edge once)."""
        tri = self.probe.shell.triangles
        start, end = tri.ravel(), np.roll(tri, -1, axis=1).ravel()
        n = self.probe.n_points
        once = ~np.isin(start * n + end, end * n + start)
        return np.array((start[once], end[once]))

    @cached_property
    def point_compliance(self) -> np.ndarray:
        """Each point's free-free compliance c_i [m^2/J] (:func:`compliance.point_compliance`: vibration
        energy E moves chassis point i at most sqrt(2 E c_i) from the best-fit rigid pose), on first use, on one
        BLAS thread (its band routines gain nothing from a second one, which would only spin)."""
        with one_blas_thread():
            return point_compliance(self.probe)

    @property
    def exact_gravity(self) -> PolyhedronGravity:
        """The exact polyhedron of the scene's body (whatever rung the dynamics use; the body's, built once)."""
        return self.asteroid.exact_gravity

    # ------------------------------------------------------------------ reading a state
    def centre_of_mass(self, state: State) -> tuple[np.ndarray, np.ndarray]:
        """The probe's centre of mass [m] and its velocity [m/s], body frame."""
        shares = self.mass_shares
        return mass_centre(state.origin, shares.points, shares.blocks, state.position, state.velocity,
                           state.block_centre, state.block_velocity)

    def up_direction(self, state: State) -> np.ndarray:
        """The chassis' area-weighted mean normal (its +z in the probe frame), unit vector.

        The sum over the triangles of (x1 - x0) x (x2 - x0) = x0 x x1 + x1 x x2 + x2 x x0 is the sum of
        x_i x x_j over the directed edges, where the interior ones cancel: the sum over the rim's edges
        (:func:`rim_normal`).
        """
        return rim_normal(rim_rows(state.position.take(self.rim_edges, axis=0)))

    def effective_potential(self, r) -> float:
        """Gravitational plus centrifugal potential [J/kg] at ``r`` (3,) [m], exact polyhedron."""
        r = np.asarray(r, dtype=float)
        return float(self.exact_gravity.potential(r) + centrifugal_potential(self.spin_rate, r))

    def anchor(self, state: State, work) -> None:
        """Re-anchor the workspace's anchored gravity at the probe's centre of mass when it has moved too far."""
        gravity = work.gravity
        centre = self.centre_of_mass(state)[0]
        if needs_anchor(gravity.code, centre, gravity.field):
            anchor_gravity(centre, gravity.polyhedron, gravity.field)

    def refresh(self, state: State, work) -> None:
        """Evaluate the right-hand side at ``state`` into ``work`` (energies, contacts, bound points: every point
        queried) and what a sample reads there (:func:`sample_reads`), the gravity re-anchored first if due."""
        core, s = self.core, state
        self.anchor(s, work)
        evaluate(s.arrays(), np.zeros(self.probe.n_points), core, work.gravity, work.jets, work.outputs, s.velocity,
                 0.0, work.in_contact)
        sample_reads(s.origin, s.position, s.velocity, s.block_centre, s.block_velocity, work.in_contact,
                     self.mass_shares, self.rim_edges, core.surface, work.reads, work.rim_ends)
