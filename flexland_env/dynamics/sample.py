"""What a sample reads of the state, compiled: the centre of mass, the contacts and the surface normal under it.

:func:`sample_reads` runs where the right-hand side a sample reads is refreshed (``Simulator._refresh`` after
the full model's :func:`evaluate`, :func:`flexland_env.dynamics.steppers.fast_flight.frozen_rhs` on the fast path, in the
flight's compiled call), so that a sample is recorded from numbers already computed. Its arithmetic is the
one ``Simulator`` used in Python, kernel for kernel (:func:`mass_centre`, :func:`contact_centroid`, the surface
model's point kernel): the samples are the same bit for bit. The chassis normal is summed in Python
(:func:`rim_normal`) from the rim's end points gathered here: its six dot products are NumPy's over strided
rows, which a compiled loop (or the compiled ``np.dot``, over copied rows) would sum in another order.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from ..asteroid.fields import surface_at
from .state import contact_centroid, mass_centre

#: where the reads (13,) :func:`sample_reads` writes start: the centre of mass (3) [m, body frame], its velocity
#: (3) [m/s], the centroid of the points in contact (3) [m, body frame] (the centre of mass when none is), the
#: outward surface normal under the centre of mass (3) (NaN when that is not finite), the number of points in contact.
COM, COM_VELOCITY, CONTACT_POINT, NORMAL, CONTACTS = 0, 3, 6, 9, 12
N_READS = 13


class MassShares(NamedTuple):
    """Each point's (np,) and each block's (B,) share of the probe's mass (bound points 0: their block has it)."""

    points: np.ndarray
    blocks: np.ndarray


@njit(cache=True)
def sample_reads(origin, position, velocity, block_centre, block_velocity, in_contact, shares, rim, surface, reads,
                 rim_ends):
    """What a sample reads of a state, in place: ``reads`` (13,) from ``COM`` ... ``CONTACTS`` on.

    The state's ``origin`` (3,) [m], points' ``position`` and ``velocity`` (np,3) [m, m/s, relative to the origin
    and the rotating frame], blocks' ``block_centre`` and ``block_velocity`` (B,3), ``in_contact`` (np,) flags;
    ``shares`` (:class:`MassShares`) each point's and block's share of the mass (bound points 0); ``rim``
    (2, n_rim) the chassis' boundary edges (start, end point indices); ``surface`` the surface bundle
    (:func:`surface_bundle`). ``rim_ends`` (2, n_rim, 3) [m] receives the positions of the rim edges' start and
    end points (:func:`rim_normal` sums them).
    """
    com, com_velocity = mass_centre(origin, shares.points, shares.blocks, position, velocity, block_centre,
                                    block_velocity)
    reads[COM:COM + 3] = com
    reads[COM_VELOCITY:COM_VELOCITY + 3] = com_velocity
    contacts = contact_centroid(origin, position, in_contact, reads[CONTACT_POINT:CONTACT_POINT + 3])
    if contacts == 0:
        reads[CONTACT_POINT:CONTACT_POINT + 3] = com
    reads[CONTACTS] = contacts
    if math.isfinite(com[0] + com[1] + com[2]):  # the surface kernels index their tables by the point
        scratch = np.empty((3, 3))
        surface_at(surface.code, com, surface.harmonics, surface.grid, surface.mesh, surface.plane,
                   reads[NORMAL:NORMAL + 3], scratch[0], scratch[1], scratch[2])
    else:
        reads[NORMAL:NORMAL + 3] = np.nan
    for end in range(2):
        for i in range(rim.shape[1]):
            for k in range(3):
                rim_ends[end, i, k] = position[rim[end, i], k]


def rim_rows(rim_ends: np.ndarray) -> tuple:
    """The coordinate rows (strided views) of ``rim_ends`` (2, n_rim, 3) that :func:`rim_normal` sums:
    (x, y, z of the starts, x, y, z of the ends)."""
    return (*rim_ends[0].T, *rim_ends[1].T)


def rim_normal(rows: tuple) -> np.ndarray:
    """The chassis' area-weighted mean normal (unit vector) from its rim's :func:`rim_rows`: the sum of
    x_i x x_j over the rim's directed edges (i, j) (``Simulator.up_direction``), normalised."""
    a0, a1, a2, b0, b1, b2 = rows
    normal = np.array([a1.dot(b2) - a2.dot(b1), a2.dot(b0) - a0.dot(b2), a0.dot(b1) - a1.dot(b0)])
    return normal / math.sqrt(normal.dot(normal))
