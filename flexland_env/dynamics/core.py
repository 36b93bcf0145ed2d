"""The argument tuples of the Numba dynamics core that do not change during a run, built once from the scene's
models (the jets' forces and the anchored gravity's anchor change: they are in the
:class:`~flexland_env.dynamics.workspace.Workspace`)."""

from __future__ import annotations

import dataclasses

import numpy as np

from ..asteroid.body import Asteroid
from ..asteroid.fields import gravity_bundle, surface_bundle
from ..contact import ContactParameters
from ..probe.model import ProbeModel


@dataclasses.dataclass(frozen=True)
class Core:
    """What :func:`flexland_env.dynamics.forces.evaluate` needs besides the state and the workspace.

    ``gravity`` is the rung's (code, polyhedron, field) with the field as built (no anchor yet): each workspace
    takes its own copy.
    """

    spin: float
    points: tuple
    shell: tuple
    blocks: tuple
    gravity: tuple
    surface: tuple
    contact: tuple

    @classmethod
    def build(cls, probe: ProbeModel, asteroid: Asteroid, contact: ContactParameters) -> "Core":
        s = probe.shell
        points = (probe.point_mass, probe.point_block, probe.point_offset, probe.contact_offset,
                  probe.contact_mass, probe.e_star)
        shell = (s.triangles, s.tri_rest_sq, s.tri_stiffness, s.tri_loss_time, s.hinges, s.hinge_stiffness,
                 s.hinge_rest_phi, s.hinge_loss_time, np.int64(s.curvature_code))
        contact_args = (contact.damping_ratio, contact.tangential_stiffness_ratio, contact.tangential_damping_ratio,
                        contact.friction, contact.point_radius, contact.reference_penetration)
        return cls(spin=float(asteroid.spin_rate), points=points, shell=shell,
                   blocks=(probe.block_mass, probe.block_inertia), gravity=gravity_bundle(asteroid.gravity),
                   surface=surface_bundle(asteroid.surface), contact=contact_args)
