"""What a probe's steps change besides its state: the right-hand side's scratch and outputs, the jets' forces,
the anchored gravity's anchor, the broad phase's clearances, the events buffer and what a sample reads.

One workspace per probe, made from its :class:`~flexland_env.dynamics.scene.SceneModel` (which it does not
change); the steppers and :meth:`SceneModel.refresh` write into it.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .forces import N_ENERGIES, N_POWERS
from .sample import N_READS, rim_rows

#: an event: kind (1 contact starts, -1 contact ends), time [s], point [m], kinetic energy [J].
EVENT_CAPACITY = 256


class Jets(NamedTuple):
    """The jets as the kernels take them: each block's ``force`` (B,3) [N, body frame], spread over its jet
    ``points`` (B,k) (indices) with ``weights`` (B,k)."""

    force: np.ndarray
    points: np.ndarray
    weights: np.ndarray


class Outputs(NamedTuple):
    """What :func:`flexland_env.dynamics.forces.evaluate` writes (SI units): the free points' ``acc`` (np,3), the
    blocks' ``bacc`` and ``balpha`` (B,3), the tangential springs turned into the tangent plane ``spring_out`` and
    their rates ``spring_rate`` (np,3), ``in_contact`` (np,) int8, ``penetration`` (np,), the ``energies`` and
    ``powers`` of the ledger, the ``nonconservative`` forces (3,np,3), the Koiter ``director_solves`` (3,) int64
    (:func:`~flexland_env.dynamics.forces.add_shell_forces`: solves, Newton iterations, failures; counted up);
    ``force`` (np,3) and ``rotations`` (B,3,3)
    are its scratch (``rotations`` the blocks' attitudes on return)."""

    acc: np.ndarray
    bacc: np.ndarray
    balpha: np.ndarray
    spring_out: np.ndarray
    spring_rate: np.ndarray
    in_contact: np.ndarray
    penetration: np.ndarray
    energies: np.ndarray
    powers: np.ndarray
    nonconservative: np.ndarray
    director_solves: np.ndarray
    force: np.ndarray
    rotations: np.ndarray


class Workspace:
    """Scratch and output arrays of the right-hand side, allocated once per probe (SI units).

    ``jet_force`` (B,3) [N, body frame] holds the jets' forces (the simulator's ``set_jets`` writes it);
    ``jets`` (:class:`Jets`) and ``gravity`` (:class:`~flexland_env.asteroid.fields.Gravity`) are what the kernels
    take of them: the gravity's field (17,) holds the anchored rung's anchor, which moves with the probe;
    ``outputs`` (:class:`Outputs`) the right-hand side's outputs, the arrays named alike here. ``reads`` (13,) and
    ``rim_ends`` (2, n_rim, 3) receive what a sample reads
    (:func:`flexland_env.dynamics.sample.sample_reads`).
    """

    def __init__(self, model):
        n_points, n_blocks = model.probe.n_points, model.probe.n_blocks
        self.acc = np.zeros((n_points, 3))
        self.bacc = np.zeros((n_blocks, 3))
        self.balpha = np.zeros((n_blocks, 3))
        self.spring_out = np.zeros((n_points, 3))
        self.spring_rate = np.zeros((n_points, 3))
        self.in_contact = np.zeros(n_points, dtype=np.int8)
        self.penetration = np.zeros(n_points)
        self.energies = np.zeros(N_ENERGIES)
        self.powers = np.zeros(N_POWERS)
        self.nonconservative = np.zeros((N_POWERS, n_points, 3))
        self.director_solves = np.zeros(3, dtype=np.int64)
        self.force = np.zeros((n_points, 3))
        self.rotations = np.zeros((n_blocks, 3, 3))
        self.clearance = np.zeros(n_points)
        self.events = np.zeros((EVENT_CAPACITY, 6))  # kind, time, x, y, z, kinetic energy
        self.jet_force = np.zeros((len(model.probe.jet_point), 3))
        self.jets = Jets(self.jet_force, model.probe.jet_point, model.probe.jet_weight)
        self.gravity = model.gravity.copy()
        self.outputs = Outputs(self.acc, self.bacc, self.balpha, self.spring_out, self.spring_rate, self.in_contact,
                               self.penetration, self.energies, self.powers, self.nonconservative,
                               self.director_solves, self.force,
                               self.rotations)
        self.reads = np.full(N_READS, np.nan)
        self.rim_ends = np.zeros((2, model.rim_edges.shape[1], 3))
        self.rim_rows = rim_rows(self.rim_ends)

    @property
    def field(self) -> np.ndarray:
        """The gravity rung's field (17,): its parameters and the anchored rung's anchor."""
        return self.gravity.field
