"""Many rigid probes stepped together in compiled code: the environment's fast rung.

:class:`Landers` holds N copies of the rigid rung (:mod:`flexland_env.dynamics.steppers.rigid`:
the probe as one rigid body, Hertz spring-dashpot contact with stick-slip friction at its
contact points) in flat arrays and advances all of them to a common time in one compiled call,
the environments spread over threads (the kernel releases the GIL). It models no more than a
landing under jets needs when the chassis' deformation does not matter to the outcome, and
it differs from the rigid rung in two ways, both measured in ``tests/test_lander.py``:

* **Contact points**: only the points that can touch a smooth surface first, those within
  ``CANDIDATE_MARGIN`` of the probe's lowest point in some direction (its hull: the chassis
  rim and the block footprints). A point deeper inside the hull can touch only a surface that
  bends by more than the margin across the probe (the radius of curvature of the spherical
  harmonic surface at the probe scale is hundreds of metres; the 2 m probe sags 2 mm into it).
* **Steps**: the contact step ``dt`` while any point may reach the surface within a step,
  otherwise flight steps up to ``dt_flight`` so long that no point can cross its broad-phase
  clearance (kept by :func:`flexland_env.dynamics.forces.query_contacts`) in one step. A
  hop of minutes costs a few hundred steps instead of a hundred thousand.

Units SI; positions relative to each probe's ``origin`` in the asteroid's body frame.
"""

from __future__ import annotations

import dataclasses
import math
from functools import cached_property
import os
from concurrent.futures import ThreadPoolExecutor
from typing import NamedTuple

import numpy as np
from numba import njit, types
from numba.experimental import structref

from ...asteroid.fields import ANCHORED, Gravity, anchor_gravity, surface_at
from ..core import Contact, Points
from ...rotations import quaternion_to_matrix
from ..stability import fixed_step, rigid_time_step
from ..workspace import Workspace
from .base import CLEARANCE_SAFETY, EVENTS_FULL, NON_FINITE, OK, PENETRATION_LIMIT, TOO_DEEP, SimulationError
from .rigid import (RigidBody, RigidMotion, RigidProbe, RigidScratch, Surroundings, arm_lengths,
                    record_contact_change, rigid_kinetic_energy, rigid_scratch, rigid_step)

#: a point is a contact point when it lies within this distance [m] of the probe's lowest point
#: in some direction (see the module docstring).
CANDIDATE_MARGIN = 0.01
#: directions sampled for the hull test (a Fibonacci sphere).
CANDIDATE_DIRECTIONS = 4096
#: the longest flight step [s] (the fast path's, :data:`flexland_env.dynamics.steppers.fast_flight.FLIGHT_STEP`).
FLIGHT_STEP = 0.02
#: events one probe may record in one call before the call returns to be drained.
EVENT_CAPACITY = 64


def contact_candidates(shape: np.ndarray, contact_offset: np.ndarray, margin: float = CANDIDATE_MARGIN,
                       n_directions: int = CANDIDATE_DIRECTIONS) -> np.ndarray:
    """Indices of the points that can touch first: within ``margin`` [m] of the lowest in some direction.

    ``shape`` (n,3) [m] point positions; ``contact_offset`` (n,) their contact radii [m]
    (negative: not a contact point). The support of point i in direction u is
    ``shape[i] . u + contact_offset[i]``.
    """
    k = np.arange(n_directions) + 0.5
    polar = np.arccos(1.0 - 2.0 * k / n_directions)
    azimuth = math.pi * (1.0 + 5.0 ** 0.5) * k
    directions = np.column_stack([np.sin(polar) * np.cos(azimuth), np.sin(polar) * np.sin(azimuth), np.cos(polar)])
    touching = contact_offset >= 0.0
    support = shape[touching] @ directions.T + contact_offset[touching, None]
    near = (support >= support.max(axis=0) - margin).any(axis=1)
    return np.flatnonzero(touching)[near]


@njit(cache=True)
def flight_reach(clearance, velocity, omega_rel_norm, radius):
    """The longest time [s] in which no point can use up its clearance (0 when one has none)."""
    speed = math.sqrt(velocity[0] ** 2 + velocity[1] ** 2 + velocity[2] ** 2) + omega_rel_norm * radius
    least = np.inf
    for i in range(clearance.shape[0]):
        if clearance[i] < least:
            least = clearance[i]
    if least <= 0.0:
        return 0.0
    return least / (CLEARANCE_SAFETY * speed + 1e-300)


class LanderRows(NamedTuple):
    """Each probe's own arrays, a leading axis N: ``time`` [s], ``origin``, ``centre`` (relative to it) [m],
    ``velocity`` [m/s], ``attitude`` (N,4), ``omega`` [rad/s], ``previous`` (N,2,3) its velocity and omega before its
    last kick (as :attr:`flexland_env.dynamics.steppers.rigid.RigidProbe.previous`), the contact points'
    ``springs`` (N,nc,3) [m] and ``clearance`` (N,nc) [m], the ledger's ``integrals`` (N,3) [J], its share of the
    mass over its contact points ``contact_mass`` (N,nc) [kg], its gravity ``fields`` (N,17)
    (:class:`flexland_env.asteroid.fields.Gravity`), its jets' forces ``jet_force`` (N,B,3) [N], and its contact:
    the law's constants ``laws`` (N,6) (the fields of :class:`flexland_env.dynamics.core.Contact` in their order,
    :func:`contact_law`), the contact points' moduli ``e_star`` (N,nc) [Pa] and the contact step ``dt`` (N,) [s]."""

    time: np.ndarray
    origin: np.ndarray
    centre: np.ndarray
    velocity: np.ndarray
    attitude: np.ndarray
    omega: np.ndarray
    previous: np.ndarray
    springs: np.ndarray
    clearance: np.ndarray
    integrals: np.ndarray
    contact_mass: np.ndarray
    fields: np.ndarray
    jet_force: np.ndarray
    laws: np.ndarray
    e_star: np.ndarray
    dt: np.ndarray


@njit(cache=True, inline="always")
def contact_law(values):
    """The :class:`flexland_env.dynamics.core.Contact` whose fields are ``values`` (7,) in their order
    (a row of :attr:`LanderRows.laws`; the last, ``share_mass``, 1.0 or 0.0)."""
    return Contact(values[0], values[1], values[2], values[3], values[4], values[5], values[6] != 0.0)


class LanderLog(NamedTuple):
    """What each probe's advance reports, a leading axis N: its ``events`` (N, capacity, 6) and their count
    ``n_events``, the points in ``contacts`` now, its ``status``, the point ``where`` it failed and the ``steps``
    it took."""

    events: np.ndarray
    n_events: np.ndarray
    contacts: np.ndarray
    status: np.ndarray
    where: np.ndarray
    steps: np.ndarray


@structref.register
class LanderArraysType(types.StructRef):
    """The numba type of :class:`LanderArrays`."""

    def preprocess_fields(self, fields):
        return tuple((name, types.unliteral(typ)) for name, typ in fields)


class LanderArrays(structref.StructRefProxy):
    """Everything :func:`advance_landers` and :func:`read_landers` take of the landers besides a call's own
    arguments, in one object built once (:func:`lander_arrays`): a call hands a named tuple's arrays over one at a
    time, and these would cost each call some hundred microseconds. ``body`` the frozen probe
    (:class:`~flexland_env.dynamics.steppers.rigid.RigidBody`), ``shared`` what acts on every probe alike
    (:class:`~flexland_env.dynamics.steppers.rigid.Surroundings`), ``rows`` each probe's arrays
    (:class:`LanderRows`), ``work`` their scratch (:class:`~flexland_env.dynamics.steppers.rigid.RigidScratch`),
    ``log`` their reports (:class:`LanderLog`).
    """


structref.define_proxy(LanderArrays, LanderArraysType, ["body", "shared", "rows", "work", "log"])


@njit(cache=True)
def lander_arrays(body, shared, rows, work, log):
    """A :class:`LanderArrays` of these (built in a cached compiled call: the proxy's own constructor is compiled
    afresh in every process)."""
    return LanderArrays(body, shared, rows, work, log)


@njit(cache=True)
def advance_lander(until, dt, dt_flight, time, body, motion, around, work, events, contacts, rotation, scratch,
                   point):
    """Advance one rigid probe from ``time`` to ``until`` [s] (arguments of :func:`rigid_step`).

    Steps ``dt`` in contact or near it, up to ``dt_flight`` in flight (see the module
    docstring; ``dt_flight <= dt``: every step ``dt``); ``body.radius`` [m] bounds the points' distance from the
    centre of mass. Returns
    ``(status, time, n_events, contacts, where, steps)``; the status is not OK on a failure or when
    ``events`` is full (call again to go on).
    """
    n_events = 0
    steps = 0
    rel = scratch[7]
    attitude, omega, velocity, clearance = motion.attitude, motion.omega, motion.velocity, motion.clearance
    spin = around.spin
    while time < until - 1e-12:
        h = dt
        if contacts == 0 and dt_flight > dt:
            quaternion_to_matrix(attitude, rotation)
            for k in range(3):
                rel[k] = omega[k] - rotation[2, k] * spin
            reach = flight_reach(clearance, velocity, math.sqrt(rel[0] ** 2 + rel[1] ** 2 + rel[2] ** 2),
                                 body.radius)
            if reach > dt:
                h = min(dt_flight, reach)
        h = min(h, until - time)
        status, now, where = rigid_step(h, body, motion, around, work, rotation, scratch)
        time += h
        steps += 1
        if status != OK:
            return status, time, n_events, contacts, where, steps
        if (now > 0) != (contacts > 0):
            kinetic = rigid_kinetic_energy(body.mass, velocity, body.inertia, rel)
            n_events = record_contact_change(events, n_events, now, time, motion.origin, motion.centre, work.pos,
                                             work.in_contact, kinetic, point)
        contacts = now
        if n_events >= events.shape[0] - 1:
            return EVENTS_FULL, time, n_events, contacts, -1, steps
    return OK, time, n_events, contacts, -1, steps


@njit(cache=True, nogil=True)
def advance_landers(order, until, active, dt_flight, arrays):
    """Advance every ``active`` probe i of ``order`` (indices) to ``until[i]`` [s] (:func:`advance_lander`, at its
    own contact step ``rows.dt[i]``).

    Releases the GIL, so threads can advance disjoint sets of probes at once. ``arrays`` (:class:`LanderArrays`):
    ``rows`` (:class:`LanderRows`) and ``work`` (:class:`~flexland_env.dynamics.steppers.rigid.RigidScratch`) hold each probe's arrays (a leading
    axis N); the frozen probe ``body`` (:class:`~flexland_env.dynamics.steppers.rigid.RigidBody`) and the
    :class:`~flexland_env.dynamics.steppers.rigid.Surroundings` ``shared`` (spin, the contact points' arrays,
    surface, gravity rung) are the same for all (a probe's own contact law, contact moduli, contact mass, gravity
    field and jets are in its rows). Writes each probe's ``rows.time`` and its ``log`` (:class:`LanderLog`), whose
    ``steps`` it adds to.
    """
    body, shared, rows, work, log = arrays.body, arrays.shared, arrays.rows, arrays.work, arrays.log
    time, origin, centre, velocity, attitude, omega = (rows.time, rows.origin, rows.centre, rows.velocity,
                                                       rows.attitude, rows.omega)
    previous, springs, clearance, integrals, contact_mass = (rows.previous, rows.springs, rows.clearance,
                                                             rows.integrals, rows.contact_mass)
    pos, vel, force, spring_out, spring_rate = work.pos, work.vel, work.force, work.spring_out, work.spring_rate
    in_contact, penetration, depth, normals, radii = (work.in_contact, work.penetration, work.depth, work.normals,
                                                      work.radii)
    placed, touching, led = work.placed, work.touching, work.led
    p, g = shared.points, shared.gravity
    for j in range(order.shape[0]):
        i = order[j]
        if not active[i]:
            continue
        rotation = np.empty((3, 3))
        scratch = np.empty((13, 3))
        point = np.empty(3)
        # the probe steps on copies of its rows, written back at the end: rows of the (N, ...) arrays
        # share cache lines, and threads writing them at every step would slow each other down
        motion = RigidMotion(origin[i], centre[i].copy(), velocity[i].copy(), attitude[i].copy(), omega[i].copy(),
                             previous[i].copy(), springs[i].copy(), clearance[i].copy(), integrals[i].copy())
        mine = RigidScratch(pos[i].copy(), vel[i].copy(), force[i].copy(), spring_out[i].copy(),
                            spring_rate[i].copy(), in_contact[i].copy(), penetration[i].copy(), depth[i].copy(),
                            normals[i].copy(), radii[i].copy(), placed[i].copy(), touching[i].copy(), led[i].copy())
        points = Points(p.mass, p.block, p.offset, p.contact_offset, contact_mass[i].copy(), rows.e_star[i],
                        p.contact_weight)
        around = Surroundings(shared.spin, points, shared.surface, contact_law(rows.laws[i]),
                              Gravity(g.code, g.polyhedron, rows.fields[i]), rows.jet_force[i])
        s, t, n, c, w, k = advance_lander(until[i], rows.dt[i], dt_flight, time[i], body, motion, around, mine,
                                          log.events[i], log.contacts[i], rotation, scratch, point)
        centre[i], velocity[i], attitude[i], omega[i] = motion.centre, motion.velocity, motion.attitude, motion.omega
        springs[i], clearance[i], integrals[i] = motion.springs, motion.clearance, motion.integrals
        contact_mass[i], previous[i] = points.contact_mass, motion.previous
        pos[i], vel[i], force[i], spring_out[i], spring_rate[i] = (mine.pos, mine.vel, mine.force, mine.spring_out,
                                                                   mine.spring_rate)
        in_contact[i], penetration[i], depth[i], normals[i], radii[i] = (mine.in_contact, mine.penetration,
                                                                         mine.depth, mine.normals, mine.radii)
        placed[i], touching[i], led[i] = mine.placed, mine.touching, mine.led
        time[i], log.n_events[i], log.contacts[i], log.status[i], log.where[i] = t, n, c, s, w
        log.steps[i] += k


#: the columns of :attr:`Landers.readings` (each probe's row, written by :meth:`Landers.read`).
READINGS = {"position": slice(0, 3), "velocity": slice(3, 6), "up": slice(6, 9), "rate": slice(9, 12),
            "height": 12, "contact_fraction": 13, "kinetic_energy": 14, "speed": 15, "drift": 16,
            "up_dot_normal": 17, "com": slice(18, 21), "contact_point": slice(21, 24), "contacts": 24}
N_READINGS = 25


@njit(cache=True)
def read_landers(order, arrays, up_shape, frames, sites, readings):
    """What an observer reads off each probe i of ``order`` into ``readings[i]`` (columns :data:`READINGS`).

    In probe i's local frame ``frames[i]`` (rows: its axes in the body frame) about ``sites[i]`` [m]:
    the centre of mass [m], its velocity [m/s], the chassis normal ``up_shape`` (probe frame) turned
    with the probe, the angular velocity relative to the asteroid [rad/s]; then the height of the
    centre of mass above the surface below it [m], the fraction of the contact points touching, the
    kinetic energy relative to the asteroid [J], the speed [m/s], the drift (horizontal distance from
    the site in the local frame) [m], the up direction's cosine with the surface normal below, the
    centre of mass and the mean of the touching points (the centre of mass when none) in the body
    frame [m], and the number of points touching. ``arrays`` (:class:`LanderArrays`) as :func:`advance_landers`
    leaves them: each probe's rows, the frozen probe's mass and inertia, its contacts and placed points, the
    surface and the frame's spin.
    """
    rows, body, work = arrays.rows, arrays.body, arrays.work
    surface, spin = arrays.shared.surface, arrays.shared.spin
    origin, centre, velocity, attitude, omega = rows.origin, rows.centre, rows.velocity, rows.attitude, rows.omega
    inertia, mass, in_contact, pos = body.inertia, body.mass, work.in_contact, work.pos
    rotation = np.empty((3, 3))
    rate, rate_probe, x, d, up = np.empty(3), np.empty(3), np.empty(3), np.empty(3), np.empty(3)
    normal, t1, t2, foot = np.empty(3), np.empty(3), np.empty(3), np.empty(3)
    n_points = in_contact.shape[1]
    for j in range(order.shape[0]):
        i = order[j]
        row, frame = readings[i], frames[i]
        quaternion_to_matrix(attitude[i], rotation)
        for k in range(3):
            rate[k] = rotation[k, 0] * omega[i, 0] + rotation[k, 1] * omega[i, 1] + rotation[k, 2] * omega[i, 2]
        rate[2] -= spin
        for k in range(3):
            rate_probe[k] = rotation[0, k] * rate[0] + rotation[1, k] * rate[1] + rotation[2, k] * rate[2]
            x[k] = origin[i, k] + centre[i, k]
            d[k] = x[k] - sites[i, k]
        for k in range(3):
            up[k] = rotation[k, 0] * up_shape[0] + rotation[k, 1] * up_shape[1] + rotation[k, 2] * up_shape[2]
            row[18 + k] = x[k]
        for r in range(3):
            row[r] = frame[r, 0] * d[0] + frame[r, 1] * d[1] + frame[r, 2] * d[2]
            row[3 + r] = frame[r, 0] * velocity[i, 0] + frame[r, 1] * velocity[i, 1] + frame[r, 2] * velocity[i, 2]
            row[6 + r] = frame[r, 0] * up[0] + frame[r, 1] * up[1] + frame[r, 2] * up[2]
            row[9 + r] = frame[r, 0] * rate[0] + frame[r, 1] * rate[1] + frame[r, 2] * rate[2]
        depth, _ = surface_at(surface.code, x, surface.harmonics, surface.grid, surface.mesh, surface.plane, normal, t1,
                              t2, foot)
        row[12] = -depth
        row[14] = rigid_kinetic_energy(mass, velocity[i], inertia, rate_probe)
        row[15] = math.sqrt(velocity[i, 0] ** 2 + velocity[i, 1] ** 2 + velocity[i, 2] ** 2)
        row[16] = math.hypot(row[0], row[1])
        row[17] = up[0] * normal[0] + up[1] * normal[1] + up[2] * normal[2]
        touching = 0
        for k in range(3):
            row[21 + k] = 0.0
        for p in range(n_points):
            if in_contact[i, p]:
                touching += 1
                for k in range(3):
                    row[21 + k] += pos[i, p, k]
        for k in range(3):
            row[21 + k] = origin[i, k] + row[21 + k] / touching if touching > 0 else x[k]
        row[13] = touching / n_points
        row[24] = touching


class Landers:
    """N rigid probes of one scene, advanced together in compiled code.

    The batched sibling of the steppers (:data:`~flexland_env.dynamics.steppers.STEPPERS` ``"landers"``): it
    advances N probes' own arrays, not one :class:`~flexland_env.dynamics.state.State`.

    Built from a scene's :class:`~flexland_env.dynamics.scene.SceneModel` (its probe, asteroid rungs, contact
    parameters and integrator settings; the scene must have ``probe.model: rigid``); the contact step ``dt`` is the
    scene's fixed step against the limit of the contact points kept (``stability``).
    The probe's rest shape is frozen once; each probe i has its own pose, rates, friction springs
    and broad-phase clearances, and may have a contact law of its own (``reset``'s ``contact_model``: the
    landings of a campaign whose regolith is drawn share one landers object). ``reset(i, initial)`` places probe
    i; ``advance(until)`` moves every active probe; the read-outs (``centre_of_mass(i)``, ``rotation(i)`` ...) are
    per probe.
    ``dt_flight`` [s] is the longest flight step, ``threads`` how many threads share the probes
    (default: the CPU count, at most N; each advance deals the probes out to them by their cost),
    ``margin`` [m] that of :func:`contact_candidates`
    (``inf``: every contact point).
    """

    name = "landers"

    def __init__(self, model, n: int, dt_flight: float = FLIGHT_STEP, threads: int | None = None,
                 margin: float = CANDIDATE_MARGIN):
        scene = model.scene
        if scene.probe.model != "rigid":
            raise ValueError(f"Landers needs a scene with probe.model: rigid, got {scene.probe.model!r}")
        if n < 1:
            raise ValueError(f"n = {n!r}: need at least one probe")
        self.model, self.n, self.dt_flight = model, int(n), float(dt_flight)
        threads = min(self.n, os.cpu_count() or 1) if threads is None else int(threads)
        if threads < 1:
            raise ValueError(f"threads = {threads!r}: need at least one")
        self.threads = min(threads, self.n)
        self._pool = ThreadPoolExecutor(self.threads) if self.threads > 1 else None
        core = model.core
        self._work = Workspace(model)  # where a start is placed and refreshed (reset)
        # the rest shape at the body's centre, unrotated: the same arrays whatever the scene's start
        identity = dataclasses.replace(scene.initial, position=(0.0, 0.0, 0.0), velocity=(0.0, 0.0, 0.0),
                                       attitude=(1.0, 0.0, 0.0, 0.0), angular_velocity=(0.0, 0.0, 0.0))
        rest = self._start(identity)
        body = RigidProbe(model, rest, self._work)  # rest shape in the probe frame, about the centre of mass
        self._body = body  # its hand_back_to writes a probe's pose into a simulator (write_pose)
        mass, block, offset, contact_offset, contact_mass, e_star, contact_weight = core.points
        keep = contact_candidates(body.points, contact_offset, margin)
        self.candidates = keep
        # the contact limit of these points alone (the scene's integrator.dt / safety / unsafe apply)
        self.stability = rigid_time_step(model.probe, scene.contact, keep)
        self._dt = self._contact_step(model)
        self.shape = np.ascontiguousarray(body.points[keep])
        self.contact_arrays = tuple(np.ascontiguousarray(a[keep]) for a in (mass, block, offset, contact_offset,
                                                                             e_star, contact_weight))
        self.mass, self.inertia, self.inverse_inertia = body.mass, body.inertia, body.inverse_inertia
        self.radius = float(np.max(np.linalg.norm(self.shape, axis=1)) + contact_offset[keep].max())
        self.jet_arms = body.jet_arms()
        self.up_shape = model.up_direction(rest)  # the chassis normal in the probe frame
        self.spin = float(core.spin)
        nc = keep.size
        self.time = np.zeros(n)
        self.origin, self.centre, self.velocity = np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3))
        self.attitude, self.omega = np.zeros((n, 4)), np.zeros((n, 3))
        self.attitude[:, 0] = 1.0
        self.previous = np.zeros((n, 2, 3))  # each probe's velocity and omega before its last kick (RigidProbe's)
        self.springs, self.clearance = np.zeros((n, nc, 3)), np.zeros((n, nc))
        self.integrals = np.zeros((n, 3))
        self.fields = np.tile(self._work.field, (n, 1))  # each probe anchors its own gravity field
        self.jet_force = np.zeros((n, model.probe.n_blocks, 3))
        self.contact_mass = np.tile(contact_mass[keep], (n, 1))  # rewritten by share_mass (damping_mass: shared)
        # each probe's contact: the scene's until a reset gives it another (reset's contact_model)
        self.laws = np.tile(np.array(tuple(core.contact), dtype=float), (n, 1))
        self.e_star = np.tile(self.contact_arrays[4], (n, 1))
        self.contact_dt = np.full(n, self._dt)
        self.work = rigid_scratch(nc, (n,))
        self.events = np.zeros((n, EVENT_CAPACITY, 6))
        self.n_events = np.zeros(n, dtype=np.int64)
        self.contacts = np.zeros(n, dtype=np.int64)
        self.status = np.zeros(n, dtype=np.int64)
        self.where = np.zeros(n, dtype=np.int64)
        self.steps = np.zeros(n, dtype=np.int64)  # steps each probe took in the last advance (its cost)
        self.readings = np.zeros((n, N_READINGS))
        self._costs = np.zeros(n, dtype=np.int64)

    def _shares(self, active: np.ndarray) -> list[np.ndarray]:
        """The ``active`` probes as tasks for the threads, the costliest first (a probe's cost: its steps in the
        last advance; contact steps are ten times shorter than flight steps, and a probe's state changes
        slowly from one env step to the next): each thread takes the next task when it is done with its
        last, so a probe that costs more than foreseen holds up only its own thread. The cheapest probes
        go in pairs (each task costs a compiled call's argument unboxing, some 25 us)."""
        order = np.flatnonzero(active)
        order = order[np.argsort(-self._costs[order], kind="stable")]
        alone = max(1, len(order) // 2)
        tasks = [order[k:k + 1] for k in range(alone)]
        return tasks + [order[k:k + 2] for k in range(alone, len(order), 2)]

    @property
    def n_contact_points(self) -> int:
        return int(self.candidates.size)

    @property
    def dt(self) -> float:
        """The contact step [s] of the landers' scene (a probe reset with another contact law steps at that law's:
        ``contact_dt``). Setting it sets every probe's step."""
        return self._dt

    @dt.setter
    def dt(self, value: float) -> None:
        self._dt = float(value)
        self.contact_dt[:] = self._dt

    def _contact_step(self, model) -> float:
        """The contact step [s] of ``model``'s contact law on the contact points kept (the scene's integrator.dt /
        safety / unsafe apply)."""
        stability = rigid_time_step(model.probe, model.scene.contact, self.candidates)
        return float(fixed_step(model.scene.integrator, stability,
                                "the rigid probe's stable contact step on its hull points"))

    def _start(self, initial):
        """The state ``initial`` gives, refreshed in the landers' workspace as a new simulator's start is: jets off,
        every point queried, the anchored gravity anchored at its centre of mass."""
        state, work = self.model.initial_state(initial), self._work
        work.jet_force[:] = 0.0
        work.clearance[:] = 0.0
        code, poly, field = work.gravity
        if code == ANCHORED:
            anchor_gravity(self.model.centre_of_mass(state)[0], poly, field)
        self.model.refresh(state, work)
        return state

    def reset(self, i: int, initial, contact_model=None) -> None:
        """Place probe ``i`` at ``initial`` (an :class:`flexland_env.config.InitialConfig`), springs unloaded, its
        contact law's history started afresh (no last kick, the contacts it starts with no onsets).

        ``contact_model``: the :class:`~flexland_env.dynamics.scene.SceneModel` of a scene that differs from the
        landers' own in its ``contact`` section only (regolith, restitution, friction, ...): probe ``i`` then
        touches the ground with that law and its contact moduli, at that law's stable step (ValueError for a
        scene that differs in more, or in ``contact.law`` or ``contact.damping_mass``). None: the landers' own scene (its ``dt``)."""
        if contact_model is None:
            contact_model, dt = self.model, self._dt
        else:
            own = self.model.scene
            if dataclasses.replace(contact_model.scene, contact=own.contact) != own:
                raise ValueError("contact_model: its scene differs from the landers' scene in more than its contact "
                                 "section")
            for field in ("law", "damping_mass"):  # they shape the shared points' weights and damper masses
                if getattr(contact_model.scene.contact, field) != getattr(own.contact, field):
                    raise ValueError(f"contact_model: contact.{field} = {getattr(contact_model.scene.contact, field)!r}"
                                     f" differs from the landers' {getattr(own.contact, field)!r}; one landers object"
                                     " holds one contact law and one damper mass")
            dt = self._contact_step(contact_model)
        self.laws[i] = tuple(contact_model.core.contact)
        self.e_star[i] = contact_model.probe.e_star[self.candidates]
        self.contact_dt[i] = dt
        state = self._start(initial)
        body = RigidProbe(self.model, state, self._work)
        q = np.asarray(initial.attitude, dtype=float)
        q = q / np.linalg.norm(q)
        to_body = np.empty((3, 3))
        quaternion_to_matrix(q, to_body)
        self.time[i] = state.time
        self.origin[i] = state.origin
        self.centre[i] = body.centre
        self.velocity[i] = body.velocity
        self.attitude[i] = q
        self.omega[i] = to_body.T @ body.omega  # body.omega is in the body frame at the reset
        self.previous[i] = self.velocity[i], self.omega[i]  # no last kick: the velocities lead themselves
        self.springs[i] = 0.0
        self.clearance[i] = 0.0
        self.integrals[i] = 0.0
        self.fields[i] = self._work.field  # anchored at this start
        self.jet_force[i] = 0.0
        self.contacts[i] = 0
        self.work.in_contact[i] = self._work.in_contact[self.candidates]  # the contacts it starts with are no onsets

    def advance(self, until, active: np.ndarray | None = None) -> list[list]:
        """Advance the ``active`` probes (default all) to ``until`` [s] (a number or one per probe).

        Returns each probe's new events (kind, time, point, kinetic energy) as lists.
        Raises nothing: a failed probe gets a non-OK ``status`` and ``failure(i)`` says why; the
        others go on.
        """
        active = np.ones(self.n, dtype=np.bool_) if active is None else np.asarray(active, dtype=np.bool_).copy()
        until = np.broadcast_to(np.asarray(until, dtype=float), (self.n,)).copy()
        new_events: list[list] = [[] for _ in range(self.n)]
        self.status[:] = OK
        self._costs = self.steps.copy()  # the last advance's steps: what each probe will cost now
        self.steps[:] = 0
        while active.any():
            arguments = (until, active, self.dt_flight, self._arrays)
            if self._pool is None:
                advance_landers(np.flatnonzero(active), *arguments)
            else:
                list(self._pool.map(lambda order: advance_landers(order, *arguments), self._shares(active)))
            for i in np.flatnonzero(active):
                for e in self.events[i, :self.n_events[i]]:
                    new_events[i].append((float(e[0]), float(e[1]), e[2:5].copy(), float(e[5])))
            active &= self.status == EVENTS_FULL
        return new_events

    @cached_property
    def _arrays(self) -> LanderArrays:
        """The kernels' :class:`LanderArrays` of the landers' arrays (the same arrays: they stay those they were
        made, written in place)."""
        body = RigidBody(self.shape, arm_lengths(self.shape), self.inertia, self.inverse_inertia, self.mass,
                         self.jet_arms, self.radius)
        return lander_arrays(body, self._shared(), self._rows(), self.work, self._log())

    def _shared(self) -> Surroundings:
        """What acts on every probe alike: the spin, the contact points' arrays (each probe's own contact mass and
        moduli are in its rows), the surface, the scene's contact law (each probe's own in its rows) and the gravity
        rung (each probe's own field in its rows)."""
        core = self.model.core
        mass_c, block_c, offset_c, contact_offset_c, e_star_c, weight_c = self.contact_arrays
        gravity = self._work.gravity
        return Surroundings(self.spin, Points(mass_c, block_c, offset_c, contact_offset_c, self.contact_mass[0],
                                              e_star_c, weight_c), core.surface, core.contact,
                            Gravity(gravity.code, gravity.polyhedron, self.fields[0]), self.jet_force[0])

    def _rows(self) -> LanderRows:
        """Each probe's own arrays (the same arrays) as the kernels take them."""
        return LanderRows(self.time, self.origin, self.centre, self.velocity, self.attitude, self.omega, self.previous,
                          self.springs, self.clearance, self.integrals, self.contact_mass, self.fields, self.jet_force,
                          self.laws, self.e_star, self.contact_dt)

    def _log(self) -> LanderLog:
        """Each probe's report arrays (the same arrays) as the kernels write them."""
        return LanderLog(self.events, self.n_events, self.contacts, self.status, self.where, self.steps)

    def failed(self, rows: np.ndarray) -> np.ndarray:
        """Which of the probes ``rows`` (indices) failed in the last advance (``failure(i)`` says why)."""
        return self.status[rows] != OK

    def failure(self, i: int) -> SimulationError | None:
        """The error of probe ``i``'s last advance (None when it went well)."""
        code = int(self.status[i])
        if code == NON_FINITE:
            return SimulationError(float(self.time[i]), "non-finite rigid-probe state (a force blew up)")
        if code == TOO_DEEP:
            depth = float(self.work.penetration[i, self.where[i]])
            return SimulationError(float(self.time[i]), f"contact point {int(self.where[i])} is {depth:.3g} m inside "
                                   f"the surface (limit {PENETRATION_LIMIT} m): the contact model has failed")
        return None

    # ------------------------------------------------------------------ read-outs
    def read(self, order: np.ndarray, frames: np.ndarray, sites: np.ndarray) -> np.ndarray:
        """Fill the ``readings`` rows of the probes in ``order`` (indices; :func:`read_landers`, each in its local
        frame ``frames[i]`` (rows: axes in the body frame) about ``sites[i]`` [m]) and return ``readings``."""
        read_landers(np.asarray(order, dtype=np.int64), self._arrays, self.up_shape, frames, sites, self.readings)
        return self.readings

    def centre_of_mass(self, i: int) -> np.ndarray:
        """(3,) [m] probe ``i``'s centre of mass in the body frame."""
        return self.origin[i] + self.centre[i]

    def write_pose(self, i: int, sim) -> None:
        """Put probe ``i``'s pose, time, jets and work integrals into ``sim`` (a
        :class:`~flexland_env.dynamics.Simulator` of the same scene; its ledger and contact flags follow), so that
        code reading a simulator (pictures, recordings, metrics) sees it."""
        body = self._body
        body.centre, body.velocity = self.centre[i].copy(), self.velocity[i].copy()
        body.attitude, body.omega = self.attitude[i].copy(), self.omega[i].copy()
        sim.state.origin[:] = self.origin[i]
        sim.state.time = float(self.time[i])
        sim.state.integrals[:] = self.integrals[i]
        sim.work.jet_force[:] = self.jet_force[i]
        body.hand_back_to(sim.state, sim.work)
        sim.written()  # the rigid rung's steps did not leave this state
