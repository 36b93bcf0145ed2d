"""The kernels' arguments that do not change during a run, built once from the scene's models into named tuples
(Numba compiles a named tuple as a record: its fields are read by name at no cost). What changes during a run
(the jets' forces, the anchored gravity's anchor, the right-hand side's outputs) is in the
:class:`~flexland_env.dynamics.workspace.Workspace`."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..asteroid.body import Asteroid
from ..asteroid.fields import Surface, surface_bundle
from ..contact import ContactParameters
from ..probe.koiter_kernels import KoiterArrays
from ..probe.model import ProbeModel

#: the shell's bending model codes (:attr:`Shell.bending`): the hinge energy and the per-triangle Koiter bending.
BENDING_HINGE, BENDING_KOITER = 0, 1
BENDING_CODES = {"hinge": BENDING_HINGE, "koiter": BENDING_KOITER}


class Points(NamedTuple):
    """Per mass point (np,): ``mass`` [kg], ``block`` (index of the rigid block it is bound to, -1 free),
    ``offset`` (np,3) [m] its place in its block's frame, ``contact_offset`` [m] its contact radius (negative: not
    a contact point), ``contact_mass`` [kg] the mass its contact damper acts on, ``e_star`` [Pa] its contact
    modulus, ``contact_weight`` the factor on its Hertz spring (the contact law's area share,
    :mod:`flexland_env.contact`)."""

    mass: np.ndarray
    block: np.ndarray
    offset: np.ndarray
    contact_offset: np.ndarray
    contact_mass: np.ndarray
    e_star: np.ndarray
    contact_weight: np.ndarray


class Shell(NamedTuple):
    """The discrete shell's elements (:mod:`flexland_env.probe.shell_kernels`): the ``triangles`` (nt,3) with their
    rest edge lengths squared ``tri_rest_sq`` (nt,3) [m^2], membrane stiffness and Kelvin-Voigt loss time [s]; the
    ``hinges`` (nh,4) with their bending stiffness, rest angle [rad] and loss time [s]; the ``curvature`` code of
    the bending energy; the ``bending`` model's code (:data:`BENDING_HINGE`, or :data:`BENDING_KOITER`: the
    :class:`Core`'s ``koiter`` arrays, with the triangles' loss times)."""

    triangles: np.ndarray
    tri_rest_sq: np.ndarray
    tri_stiffness: np.ndarray
    tri_loss_time: np.ndarray
    hinges: np.ndarray
    hinge_stiffness: np.ndarray
    hinge_rest_phi: np.ndarray
    hinge_loss_time: np.ndarray
    curvature: int
    bending: int


class Blocks(NamedTuple):
    """The rigid blocks (B,): ``mass`` [kg] and principal moments of ``inertia`` (B,3) [kg m^2]."""

    mass: np.ndarray
    inertia: np.ndarray


class Contact(NamedTuple):
    """The contact law's constants (:class:`flexland_env.contact.ContactParameters`): damping ratio, tangential
    stiffness and damping ratios, friction coefficient, ``point_radius`` [m], ``reference_penetration`` [m] and
    ``share_mass``: the rigid rung shares the probe's mass over the points pressed (``damping_mass: shared``)."""

    zeta: float
    tangential_stiffness_ratio: float
    tangential_damping_ratio: float
    friction: float
    point_radius: float
    reference_penetration: float
    share_mass: bool


class Core(NamedTuple):
    """What :func:`flexland_env.dynamics.forces.evaluate` needs of the model besides the workspace's gravity and
    jets: the frame's ``spin`` [rad/s] and the probe's, surface's and contact law's named tuples; ``koiter`` the
    Koiter bending's arrays (:class:`~flexland_env.probe.koiter_kernels.KoiterArrays`; empty with the hinge
    model)."""

    spin: float
    points: Points
    shell: Shell
    koiter: KoiterArrays
    blocks: Blocks
    surface: Surface
    contact: Contact

    @classmethod
    def build(cls, probe: ProbeModel, asteroid: Asteroid, contact: ContactParameters) -> "Core":
        s = probe.shell
        points = Points(probe.point_mass, probe.point_block, probe.point_offset, probe.contact_offset,
                        probe.contact_mass, probe.e_star, probe.contact_weight)
        shell = Shell(s.triangles, s.tri_rest_sq, s.tri_stiffness, s.tri_loss_time, s.hinges, s.hinge_stiffness,
                      s.hinge_rest_phi, s.hinge_loss_time, np.int64(s.curvature_code), np.int64(BENDING_CODES[s.bending]))
        contact_args = Contact(contact.damping_ratio, contact.tangential_stiffness_ratio,
                               contact.tangential_damping_ratio, contact.friction, contact.point_radius,
                               contact.reference_penetration, contact.damping_mass == "shared")
        return cls(spin=float(asteroid.spin_rate), points=points, shell=shell, koiter=koiter_arrays(s),
                   blocks=Blocks(probe.block_mass, probe.block_inertia), surface=surface_bundle(asteroid.surface),
                   contact=contact_args)


def empty_shell(shell: Shell) -> Shell:
    """``shell`` with no triangles and no hinges (same dtypes) and the hinge bending's code (so the Koiter arrays
    are not read either): :func:`~flexland_env.dynamics.forces.evaluate` without the shell."""
    return shell._make(np.ascontiguousarray(a[:0]) if isinstance(a, np.ndarray) else a
                       for a in shell)._replace(bending=np.int64(BENDING_HINGE))


def koiter_arrays(shell) -> KoiterArrays:
    """The Koiter arrays of a :class:`~flexland_env.probe.shell.DiscreteShell` (empty ones, of the same types, for
    the hinge model)."""
    if shell.koiter is None:
        return KoiterArrays(np.zeros((0, 4), np.int64), np.zeros(0, np.int64), np.zeros((0, 3)), np.zeros(0),
                            np.zeros(0), np.zeros((0, 3), np.int64), np.zeros((0, 3)), np.zeros((0, 3, 3)),
                            np.zeros((0, 3)), np.int64(shell.curvature_code))
    return shell.koiter.kernel_arrays
