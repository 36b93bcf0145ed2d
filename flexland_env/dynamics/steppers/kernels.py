"""Numba kernels the explicit steppers share: the kick, the led velocities, springs and clearances after a step,
contact events, the origin's recentring and the fold check. Units SI."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..forces import bound_velocities, place_bound_points
from ..state import contact_centroid
from .base import CLEARANCE_SAFETY, RECENTRE_DISTANCE


@njit(cache=True)
def add_step_work(integrals, nonconservative, old_velocity, new_velocity, dt):
    """Add the work of each non-conservative force over one kick-drift step [J].

    With the mean of the velocities before and after the kick, the work equals the kinetic
    energy the force gives the points in that step exactly (m v_mean . dv = F . v_mean dt), so
    the ledger closes to the error of the conservative part alone.
    """
    for c in range(nonconservative.shape[0]):
        work = 0.0
        for i in range(old_velocity.shape[0]):
            for k in range(3):
                work += nonconservative[c, i, k] * (old_velocity[i, k] + new_velocity[i, k])
        integrals[c] += 0.5 * dt * work


@njit(cache=True)
def first_folded_hinge(pos, hinges, cos_limit):
    """Index of the first hinge whose triangles' normals make an angle beyond ``acos(cos_limit)`` (-1 if none)."""
    for h in range(hinges.shape[0]):
        i0, i1, i2, i3 = hinges[h, 0], hinges[h, 1], hinges[h, 2], hinges[h, 3]
        e0, e1, e2 = pos[i1, 0] - pos[i0, 0], pos[i1, 1] - pos[i0, 1], pos[i1, 2] - pos[i0, 2]
        a0, a1, a2 = pos[i2, 0] - pos[i0, 0], pos[i2, 1] - pos[i0, 1], pos[i2, 2] - pos[i0, 2]
        b0, b1, b2 = pos[i3, 0] - pos[i0, 0], pos[i3, 1] - pos[i0, 1], pos[i3, 2] - pos[i0, 2]
        na0, na1, na2 = e1 * a2 - e2 * a1, e2 * a0 - e0 * a2, e0 * a1 - e1 * a0  # e x a
        nb0, nb1, nb2 = b1 * e2 - b2 * e1, b2 * e0 - b0 * e2, b0 * e1 - b1 * e0  # b x e
        dot = na0 * nb0 + na1 * nb1 + na2 * nb2
        norms = math.sqrt((na0 * na0 + na1 * na1 + na2 * na2) * (nb0 * nb0 + nb1 * nb1 + nb2 * nb2))
        if dot < cos_limit * norms:
            return h
    return -1


@njit(cache=True)
def first_non_finite(pos, vel):
    """Index of the first point whose position or velocity is not finite (-1 if none)."""
    for i in range(pos.shape[0]):
        for k in range(3):
            if not (math.isfinite(pos[i, k]) and math.isfinite(vel[i, k])):
                return i
    return -1


@njit(cache=True)
def record_event(events, n_events, kind, time, point, kinetic):
    events[n_events, 0] = kind
    events[n_events, 1] = time
    events[n_events, 2:5] = point
    events[n_events, 5] = kinetic
    return n_events + 1


@njit(cache=True)
def kick(dt, pos, vel, new_velocity, acc, block_of, bc, bv, bw, bacc, balpha, rotations, spin, integrals,
         nonconservative):
    """Kick: free points' velocities ``vel + dt acc`` into ``new_velocity``, blocks' rates in place,
    bound points' velocities from their blocks; adds the non-conservative forces' work over it."""
    for i in range(pos.shape[0]):
        if block_of[i] < 0:
            for k in range(3):
                new_velocity[i, k] = vel[i, k] + dt * acc[i, k]
    for b in range(bc.shape[0]):
        for k in range(3):
            bv[b, k] += dt * bacc[b, k]
            bw[b, k] += dt * balpha[b, k]
    bound_velocities(new_velocity, pos, block_of, bc, bv, bw, rotations, spin)
    add_step_work(integrals, nonconservative, vel, new_velocity, dt)


@njit(cache=True)
def advance_springs_and_clearance(dt, vel, springs, spring_out, spring_rate, clearance):
    """After a step of ``dt`` [s] at velocities ``vel``: tangential springs advanced by their rates,
    broad-phase clearances lowered by ``CLEARANCE_SAFETY`` times each point's travel."""
    for i in range(vel.shape[0]):
        speed = math.sqrt(vel[i, 0] ** 2 + vel[i, 1] ** 2 + vel[i, 2] ** 2)
        clearance[i] -= CLEARANCE_SAFETY * speed * dt
        for k in range(3):
            springs[i, k] = spring_out[i, k] + dt * spring_rate[i, k]


@njit(cache=True)
def record_contact_change(events, n_events, contacts, time, origin, pos, in_contact, centre, kinetic, point):
    """Record a contact start (or end, at the centre of mass ``centre``) when the number of points
    in contact goes from zero to some (or back); returns ``(n_events, contacts now)``."""
    now = 0
    for i in range(pos.shape[0]):
        now += in_contact[i]
    if (now > 0) != (contacts > 0):
        contact_centroid(origin, pos, in_contact, point)
        if now == 0:
            for k in range(3):
                point[k] = centre[k]
        n_events = record_event(events, n_events, 1.0 if now > 0 else -1.0, time, point, kinetic)
    return n_events, now


@njit(cache=True)
def recentre(origin, pos, bc):
    """Move ``origin`` onto point 0 once it drifts beyond ``RECENTRE_DISTANCE`` (positions follow)."""
    if abs(pos[0, 0]) + abs(pos[0, 1]) + abs(pos[0, 2]) > RECENTRE_DISTANCE:
        for k in range(3):
            shift = pos[0, k]
            origin[k] += shift
            for i in range(pos.shape[0]):
                pos[i, k] -= shift
            for b in range(bc.shape[0]):
                bc[b, k] -= shift


@njit(cache=True)
def lead(value, previous):
    """A kick-drift velocity (or rate) ``value`` led by half a step: ``(3 value - previous) / 2``, ``previous`` its
    value before the last kick (:func:`lead_velocities`)."""
    return 1.5 * value - 0.5 * previous


@njit(cache=True)
def lead_velocities(pos, vel, bc, bv, bq, bw, history, block_of, offset, spin, rotations, out, out_bv, out_bw):
    """Kick-drift's velocities led by half a step into ``out`` (np,3) [m/s], ``out_bv``, ``out_bw`` (B,3):
    ``(3 v - v_previous) / 2`` for the free points and the blocks' rates (``history`` of :class:`KickDriftHistory`:
    the velocities before the last kick), the bound points' from the blocks' led rates at their current poses
    (``rotations`` (B,3,3) is scratch).

    Kick-drift's velocity lags its positions by half of the last step h; the last kick changed it by h times the
    acceleration, so adding half that change brings it to the positions' time to second order, whatever h was.
    """
    previous, previous_bv, previous_bw = history.velocity, history.block_velocity, history.block_rate
    for i in range(pos.shape[0]):
        for k in range(3):
            out[i, k] = lead(vel[i, k], previous[i, k])
    for b in range(bc.shape[0]):
        for k in range(3):
            out_bv[b, k] = lead(bv[b, k], previous_bv[b, k])
            out_bw[b, k] = lead(bw[b, k], previous_bw[b, k])
    place_bound_points(pos, out, block_of, offset, bc, out_bv, bq, out_bw, spin, rotations)
