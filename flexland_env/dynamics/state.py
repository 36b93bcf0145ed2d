"""The simulator's state: mass points, rigid blocks, tangential springs and ledger integrals.

Positions are relative to ``origin`` [m] (a point kept near the probe, see
:func:`flexland_env.dynamics.forces.evaluate`); velocities are relative to the rotating body
frame [m/s]. Blocks: centre of mass ``block_centre`` (relative to ``origin``) [m], velocity
[m/s], attitude quaternion (w, x, y, z) block -> body frame, absolute angular velocity in the
block frame [rad/s]. ``directors`` [rad]: the Koiter bending's director angle per edge (massless: each evaluation
of the forces solves them, warm-started from these, and writes them back; zeros for ``midedge: average``, empty
for the hinge model); they are not integrated. ``integrals`` [J]: the work done since the start by the material damping
forces (<= 0), by the contact forces and by the jets; ``flight_freeze`` and ``scheme_dissipation`` [J]: the
energy the cheaper steps have taken out since the start (the fast path's frozen vibration, the damped kick's
numerical dissipation), the ledger's last two terms.
"""

from __future__ import annotations

import dataclasses
from typing import NamedTuple

import numpy as np
from numba import njit


@njit(cache=True)
def contact_centroid(origin, pos, in_contact, out):
    """Mean body-frame position of the points in contact into ``out``; returns their count."""
    count = 0
    out[:] = 0.0
    for i in range(pos.shape[0]):
        if in_contact[i]:
            count += 1
            for k in range(3):
                out[k] += origin[k] + pos[i, k]
    if count:
        for k in range(3):
            out[k] /= count
    return count


@njit(cache=True)
def centre_of_mass(origin, pos, mass, block_of, bc, block_mass, out):
    """Probe centre of mass in the body frame into ``out`` (3,)."""
    total = 0.0
    out[:] = 0.0
    for i in range(pos.shape[0]):
        if block_of[i] < 0:
            total += mass[i]
            for k in range(3):
                out[k] += mass[i] * pos[i, k]
    for b in range(bc.shape[0]):
        total += block_mass[b]
        for k in range(3):
            out[k] += block_mass[b] * bc[b, k]
    for k in range(3):
        out[k] = origin[k] + out[k] / total


#: indices into ``State.integrals``.
DAMPING_WORK, CONTACT_WORK, JET_WORK = 0, 1, 2


@njit(cache=True)
def mass_centre(origin, point_share, block_share, position, velocity, block_centre, block_velocity):
    """The centre of mass [m, body frame] and its velocity [m/s] of a state's points and blocks: ``origin`` (3,)
    plus the ``point_share`` (np,) and ``block_share`` (B,) weighted sums (the shares of the total mass) of the
    positions (np,3), (B,3) relative to it, and of the velocities. (Matrix products as in NumPy, through BLAS.)"""
    return (origin + np.dot(point_share, position) + np.dot(block_share, block_centre),
            np.dot(point_share, velocity) + np.dot(block_share, block_velocity))


class StateArrays(NamedTuple):
    """A state's arrays as the kernels take them (:meth:`State.arrays`; or views of a flat vector of them, or a
    stage's arrays): ``origin`` (3,) [m], the points' ``position`` (np,3) [m] relative to it and ``velocity`` (np,3)
    [m/s], the blocks' centres (B,3) [m], velocities (B,3) [m/s], attitudes (B,4) and absolute rates in the block
    frame (B,3) [rad/s], the tangential springs (np,3) [m], the ledger's ``integrals`` (3,) [J] and the Koiter
    bending's ``directors`` (ne,) [rad] (the forces' warm start, written back)."""

    origin: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    block_centre: np.ndarray
    block_velocity: np.ndarray
    block_attitude: np.ndarray
    block_rate: np.ndarray
    spring: np.ndarray
    integrals: np.ndarray
    directors: np.ndarray


@dataclasses.dataclass
class State:
    """Everything the steppers advance (arrays are owned and updated in place)."""

    time: float
    origin: np.ndarray  # (3,)
    position: np.ndarray  # (np, 3)
    velocity: np.ndarray  # (np, 3)
    block_centre: np.ndarray  # (B, 3)
    block_velocity: np.ndarray  # (B, 3)
    block_attitude: np.ndarray  # (B, 4)
    block_rate: np.ndarray  # (B, 3)
    spring: np.ndarray  # (np, 3)
    integrals: np.ndarray  # (3,)
    directors: np.ndarray  # (ne,) Koiter director angles [rad], solved at each evaluation (not integrated)
    flight_freeze: float = 0.0  # the vibration energy the fast path has removed [J]
    scheme_dissipation: float = 0.0  # the damped kick's numerical dissipation [J]

    def copy(self) -> "State":
        return dataclasses.replace(self, **{f.name: np.copy(getattr(self, f.name))
                                            for f in dataclasses.fields(self)
                                            if isinstance(getattr(self, f.name), np.ndarray)})

    def arrays(self) -> StateArrays:
        """The state's arrays (the same arrays, not copies) as the kernels take them."""
        return StateArrays(self.origin, self.position, self.velocity, self.block_centre, self.block_velocity,
                           self.block_attitude, self.block_rate, self.spring, self.integrals, self.directors)

    def absolute_positions(self) -> np.ndarray:
        """Point positions in the body frame [m], (np, 3)."""
        return self.origin + self.position

    # -- flat vector for scipy's RK45 ------------------------------------------------------
    _VECTOR_FIELDS = ("position", "velocity", "block_centre", "block_velocity", "block_attitude", "block_rate",
                      "spring", "integrals")

    def to_vector(self) -> np.ndarray:
        """The integrated arrays as one flat vector (``origin`` and ``time`` stay outside)."""
        return np.concatenate([getattr(self, name).ravel() for name in self._VECTOR_FIELDS])

    def from_vector(self, y: np.ndarray) -> None:
        """Copy a flat vector made by :meth:`to_vector` back into the arrays."""
        start = 0
        for name in self._VECTOR_FIELDS:
            target = getattr(self, name)
            target.ravel()[:] = y[start:start + target.size]
            start += target.size

    def views(self, y: np.ndarray) -> dict:
        """Views into a flat vector shaped like the arrays (no copies)."""
        out, start = {}, 0
        for name in self._VECTOR_FIELDS:
            shape = getattr(self, name).shape
            size = int(np.prod(shape))
            out[name] = y[start:start + size].reshape(shape)
            start += size
        return out
