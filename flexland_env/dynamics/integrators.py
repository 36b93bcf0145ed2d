"""Time integrators of the landing dynamics, each a small class with one interface.

``integrator.advance(state, until)`` moves the state forward to ``until`` [s] (at most), and
returns the time reached; ``events`` collects probe contact starts and ends on the way.
Picked by name from :data:`INTEGRATORS` (DESIGN.md section 5: adding a method touches
nothing else).

* ``symplectic_euler``: fixed step, kick-drift (semi-implicit Euler) in one Numba loop;
  block attitudes advance with the exact exponential of the relative rate over the step; the
  contact law sees the velocities led by half a step and corrects a contact's onset within a
  step (:func:`symplectic_euler_steps`).
  Explicit: the step must stay below the model's stability limit (``stable_time_step``).
* ``rk45``: the paper's method, scipy's Dormand-Prince RK45 (the class ``solve_ivp`` uses)
  stepped one accepted step at a time over the same Numba right-hand side. Between accepted
  steps the quaternions are renormalised, springs of points out of contact reset, and the
  anchored gravity re-anchored (the right-hand side is then re-evaluated); every point is
  queried against the surface there, and within the next step only the points that could
  reach it (clearance less than four times their travel over the step) are.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from scipy.integrate import RK45

from .fields import anchor_gravity, needs_anchor
from .forces import N_ENERGIES, N_POWERS, bound_velocities, evaluate, place_bound_points
from .rigid import rotate_quaternion
from .state import State
from .threads import one_blas_thread

#: status codes of the Numba loop.
OK, NON_FINITE, EVENTS_FULL, TOO_DEEP, FOLDED = 0, 1, 2, 3, 4
#: a point this far inside the surface [m] means the contact model has failed (impact far
#: beyond its design, or an unstable step): the run stops (a sound impact sinks millimetres).
PENETRATION_LIMIT = 0.1
#: two neighbouring shell triangles bent further than this [rad] against each other mean the mesh
#: has folded or inverted (a landing bends the chassis smoothly): the run stops.
FOLD_LIMIT = 0.9 * math.pi
#: steps between two fold checks.
FOLD_CHECK_INTERVAL = 64
#: an event: kind (1 contact starts, -1 contact ends), time [s], point [m], kinetic energy [J].
EVENT_CAPACITY = 256
#: broad phase: a point's clearance shrinks by this factor times its travel (the depth of a
#: surface model changes at most about this fast along a path).
CLEARANCE_SAFETY = 2.0
#: the origin follows the probe when the first point drifts this far from it [m].
RECENTRE_DISTANCE = 1.0
#: with a damped-kick step configured, kick-drift steps between two looks at whether it may be taken.
FREE_CHECK_STEPS = 16


class Workspace:
    """Scratch and output arrays of the right-hand side, allocated once per simulator."""

    def __init__(self, n_points: int, n_blocks: int):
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
        self.force = np.zeros((n_points, 3))
        self.rotations = np.zeros((n_blocks, 3, 3))
        self.clearance = np.zeros(n_points)
        self.events = np.zeros((EVENT_CAPACITY, 6))  # kind, time, x, y, z, kinetic energy

    def outputs(self) -> tuple:
        return (self.acc, self.bacc, self.balpha, self.spring_out, self.spring_rate, self.in_contact,
                self.penetration, self.energies, self.powers, self.nonconservative, self.force, self.rotations)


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
    previous, previous_bv, previous_bw = history[1], history[2], history[3]
    for i in range(pos.shape[0]):
        for k in range(3):
            out[i, k] = lead(vel[i, k], previous[i, k])
    for b in range(bc.shape[0]):
        for k in range(3):
            out_bv[b, k] = lead(bv[b, k], previous_bv[b, k])
            out_bw[b, k] = lead(bw[b, k], previous_bw[b, k])
    place_bound_points(pos, out, block_of, offset, bc, out_bv, bq, out_bw, spin, rotations)


@njit(cache=True)
def symplectic_euler_steps(n_steps, dt, time, origin, pos, vel, bc, bv, bq, bw, springs, integrals, spin,
                           points, shell, blocks, gravity, surface, contact, jets, work, clearance, history, events,
                           contacts_before):
    """Advance ``n_steps`` kick-drift steps of ``dt`` [s] in place.

    ``work`` is :meth:`Workspace.outputs`; ``clearance`` the broad-phase bounds (kept across
    calls); ``events`` the event buffer; ``contacts_before`` the number of points in contact
    before the first step. Returns ``(status, steps_done, n_events, contacts_after, where)``,
    ``where`` the index of the offending point when the status is not OK (else -1).

    Two first-order errors of the contact law are removed here (kick-drift is second order for
    forces of the positions alone):
    * it sees the velocities led to the positions' time (:func:`lead_velocities`); its
      dashpots would otherwise lag half a step;
    * a point that entered contact within the last drift gets the onset correction of
      :func:`flexland_env.dynamics.forces.contact_forces`.
    ``history`` (:meth:`KickDriftHistory.arrays`, kept across calls) holds what both need of the
    last step: which points were in contact at its evaluation and the velocities before its kick.
    The shell's own Kelvin-Voigt damping keeps the lagging velocities, and with them the
    stability limit of :mod:`flexland_env.dynamics.stability`.
    """
    acc, bacc, balpha, spring_out, spring_rate, in_contact, penetration, energies, powers, nonconservative, force, \
        rotations = work
    new_velocity, led = np.empty_like(vel), np.empty_like(vel)
    led_bv, led_bw = np.empty_like(bv), np.empty_like(bw)
    touching, previous, previous_bv, previous_bw = history
    mass, block_of = points[0], points[1]
    block_mass = blocks[0]
    g_code, poly, field = gravity
    centre, point, rel = np.empty(3), np.empty(3), np.empty(3)
    n_events = 0
    contacts = contacts_before
    for step in range(n_steps):
        if step % FOLD_CHECK_INTERVAL == 0:
            folded = first_folded_hinge(pos, shell[4], math.cos(FOLD_LIMIT))
            if folded >= 0:
                return FOLDED, step, n_events, contacts, folded
        centre_of_mass(origin, pos, mass, block_of, bc, block_mass, centre)
        if needs_anchor(g_code, centre, field):
            anchor_gravity(centre, poly, field)
        lead_velocities(pos, vel, bc, bv, bq, bw, history, block_of, points[2], spin, rotations, led, led_bv, led_bw)
        evaluate(origin, pos, vel, bc, bv, bq, bw, springs, clearance, spin, points, shell, blocks, gravity,
                 surface, contact, jets, acc, bacc, balpha, spring_out, spring_rate, in_contact, penetration,
                 energies, powers, nonconservative, force, rotations, led, dt, touching)
        touching[:] = in_contact
        previous[:, :] = vel
        previous_bv[:, :] = bv
        previous_bw[:, :] = bw
        kick(dt, pos, vel, new_velocity, acc, block_of, bc, bv, bw, bacc, balpha, rotations, spin, integrals,
             nonconservative)
        # drift
        for i in range(pos.shape[0]):
            for k in range(3):
                vel[i, k] = new_velocity[i, k]
            if block_of[i] < 0:
                for k in range(3):
                    pos[i, k] += dt * vel[i, k]
        advance_springs_and_clearance(dt, vel, springs, spring_out, spring_rate, clearance)
        for b in range(bc.shape[0]):
            for k in range(3):
                bc[b, k] += dt * bv[b, k]
                rel[k] = bw[b, k] - rotations[b, 2, k] * spin
            rotate_quaternion(bq[b], rel, dt)
        time += dt
        if not (math.isfinite(energies[0]) and math.isfinite(energies[3])):  # sums over every point
            return NON_FINITE, step + 1, n_events, contacts, first_non_finite(pos, vel)
        deepest = np.argmax(penetration)
        if penetration[deepest] > PENETRATION_LIMIT:
            return TOO_DEEP, step + 1, n_events, contacts, deepest
        n_events, contacts = record_contact_change(events, n_events, contacts, time, origin, pos, in_contact, centre,
                                                   energies[0], point)
        recentre(origin, pos, bc)
        if n_events >= events.shape[0] - 1:
            return EVENTS_FULL, step + 1, n_events, contacts, -1
    return OK, n_steps, n_events, contacts, -1


class SimulationError(RuntimeError):
    """The integration failed; ``time`` [s] and ``reason`` say when and why."""

    def __init__(self, time: float, reason: str):
        super().__init__(f"simulation failed at t = {time:.6g} s: {reason}")
        self.time = time
        self.reason = reason


def step_error(time: float, status: int, where: int, dt: float, hinges: np.ndarray, penetration: np.ndarray,
               non_finite_cause: str) -> SimulationError:
    """The :class:`SimulationError` of a step's failure ``status`` (``NON_FINITE``, ``FOLDED`` or ``TOO_DEEP``) at
    point or hinge ``where`` at ``time`` [s] with step ``dt`` [s]; ``hinges`` and ``penetration`` [m] name the
    folded hinge's vertices and the point's depth, ``non_finite_cause`` says what a non-finite state means."""
    if status == NON_FINITE:
        return SimulationError(time, f"non-finite position or velocity of point {where} ({non_finite_cause}; "
                               f"dt = {dt:.3g} s)")
    if status == FOLDED:
        return SimulationError(time, f"the shell folded at hinge {where} (vertices {hinges[where].tolist()}): "
                               f"neighbouring triangles bent by more than {math.degrees(FOLD_LIMIT):.0f} degrees "
                               f"(dt = {dt:.3g} s)")
    return SimulationError(time, f"point {where} is {penetration[where]:.3g} m inside the surface (limit "
                           f"{PENETRATION_LIMIT} m): the contact model has failed (dt = {dt:.3g} s)")


def events_list(buffer: np.ndarray, n: int) -> list:
    return [(float(e[0]), float(e[1]), e[2:5].copy(), float(e[5])) for e in buffer[:n]]


class StepHistory:
    """What a kick-drift contact law keeps of its last step is valid for the state the steps left at the time they
    left it: :meth:`stepped` records them, :meth:`continues` checks them (for :class:`KickDriftHistory` and the
    rigid rung's :class:`flexland_env.dynamics.rigid_probe.RigidHistory`)."""

    def __init__(self):
        self.forget()

    def continues(self, state: State) -> bool:
        """True when ``state`` is where the last kick-drift steps left it (nothing else has moved it since)."""
        return state is self._state and state.time == self._time

    def stepped(self, state: State) -> None:
        """The steps have left ``state`` at its time."""
        self._state, self._time = state, state.time

    def forget(self) -> None:
        """Something else has moved the state the steps left: the next steps start afresh."""
        self._state, self._time = None, math.nan


class KickDriftHistory(StepHistory):
    """What kick-drift's contact law needs of its last step (:func:`symplectic_euler_steps`): ``arrays`` =
    (touching (np,) int8: in contact at its evaluation; the velocities (np,3) [m/s], block velocities (B,3) [m/s] and
    block rates (B,3) [rad/s] before its kick), valid for the state it left at the time it left it."""

    def __init__(self, n_points: int, n_blocks: int):
        super().__init__()
        self.arrays = (np.zeros(n_points, dtype=np.int8), np.zeros((n_points, 3)), np.zeros((n_blocks, 3)),
                       np.zeros((n_blocks, 3)))

    def start(self, state: State, in_contact: np.ndarray) -> None:
        """No last step: the contacts ``in_contact`` the state starts with are no onsets and its velocities lead
        themselves."""
        touching, previous, previous_bv, previous_bw = self.arrays
        touching[:] = in_contact
        previous[:] = state.velocity
        previous_bv[:] = state.block_velocity
        previous_bw[:] = state.block_rate


class SymplecticEuler:
    """Fixed-step kick-drift integrator (see the module docstring).

    ``free``: optional :class:`flexland_env.dynamics.damped.DampedKick`, whose longer steps (the damping
    implicit) are taken instead while no point is near the surface (:meth:`DampedKick.near_surface`) and
    none has touched it for ``free.settle`` seconds; that is checked every ``FREE_CHECK_STEPS`` kick-drift
    steps. ``steps`` counts the kick-drift steps,
    ``free.steps`` the others. ``history`` (:class:`KickDriftHistory`) carries the contact law's view of the last
    kick-drift step across calls, and starts afresh whenever something else has moved the state.
    """

    name = "symplectic_euler"

    def __init__(self, core, work: Workspace, dt: float, free=None):
        self.core, self.work, self.dt = core, work, float(dt)
        self.free = free
        self.contacts = 0
        self.steps = 0
        self._state, self._last_contact = None, -math.inf  # the state advanced and when a point last touched [s]
        self.history = KickDriftHistory(work.in_contact.shape[0], work.bacc.shape[0])

    def advance(self, state: State, until: float) -> list:
        """Step up to ``until`` [s], the last step shortened to land on it; returns events."""
        if state is not self._state:
            self._state, self._last_contact = state, -math.inf
        if self.free is None:
            return self._fixed(state, until)
        events = []
        with one_blas_thread():  # the damped kick's band solves: one core, no spinning
            while state.time < until - 1e-9 * self.dt:
                events += self._next(state, until)
        return events

    def _next(self, state: State, until: float) -> list:
        """Kick-drift steps near the surface and for ``free.settle`` seconds after a contact, else one damped kick
        (of equal steps of at most ``free.dt`` to until)."""
        self.free.contacts = self.contacts
        if state.time < self._last_contact + self.free.settle or self.free.near_surface(state):
            events = self._fixed(state, min(until, state.time + FREE_CHECK_STEPS * self.dt))
            if self.contacts > 0 or events:
                self._last_contact = state.time
            return events
        steps = math.ceil((until - state.time) / self.free.dt - 1e-9)  # their sizes barely change between calls
        events = self.free.advance(state, state.time + (until - state.time) / steps)
        self.contacts = self.free.contacts
        return events

    def _fixed(self, state: State, until: float) -> list:
        """Kick-drift steps of ``dt`` up to ``until`` [s], the last one shortened to land on it."""
        n_full = int(math.floor((until - state.time) / self.dt + 1e-9))
        events = self._steps(state, n_full, self.dt)
        remainder = until - state.time
        if remainder > 1e-9 * self.dt:
            events += self._steps(state, 1, remainder)
        return events

    def _steps(self, state: State, n_steps: int, dt: float) -> list:
        core, work = self.core, self.work
        if not self.history.continues(state):
            self.history.start(state, work.in_contact)
        events = []
        while n_steps > 0:
            status, done, n_events, self.contacts, where = symplectic_euler_steps(
                n_steps, dt, state.time, state.origin, state.position, state.velocity, state.block_centre,
                state.block_velocity, state.block_attitude, state.block_rate, state.spring, state.integrals,
                core.spin, core.points, core.shell, core.blocks, core.gravity, core.surface, core.contact,
                core.jets, work.outputs(), work.clearance, self.history.arrays, work.events, self.contacts)
            self.steps += done
            state.time += done * dt
            events += events_list(work.events, n_events)
            if status in (NON_FINITE, FOLDED, TOO_DEEP):
                raise step_error(state.time, status, where, dt, core.shell[4], work.penetration,
                                 "the explicit step is above the stability limit, or a force blew up")
            n_steps -= done
        self.history.stepped(state)
        return events


class ScipyRK45:
    """The paper's RK45 (scipy's Dormand-Prince pair) on the Numba right-hand side."""

    name = "rk45"

    def __init__(self, core, work: Workspace, rtol: float, atol: float):
        self.core, self.work, self.rtol, self.atol = core, work, rtol, atol
        self.contacts = 0
        self.steps = 0
        self.evaluations = 0
        # broad phase: clearances found at the last accepted point, less the travel a step can make
        self._accepted_clearance = np.zeros_like(work.clearance)
        self._clearance = np.zeros_like(work.clearance)

    def _rhs(self, state: State):
        core, work = self.core, self.work
        positions = self._positions = np.empty_like(state.position)
        velocities = self._velocities = np.empty_like(state.velocity)

        def rhs(t, y):
            v = state.views(y)
            positions[:] = v["position"]
            velocities[:] = v["velocity"]
            self._clearance[:] = self._accepted_clearance  # the contact kernel writes clearances back
            evaluate(state.origin, positions, velocities, v["block_centre"], v["block_velocity"],
                     v["block_attitude"], v["block_rate"], v["spring"], self._clearance, core.spin, core.points,
                     core.shell, core.blocks, core.gravity, core.surface, core.contact, core.jets, *work.outputs(),
                     velocities, 0.0, work.in_contact)
            self.evaluations += 1
            dy = np.zeros_like(y)
            d = state.views(dy)
            free = core.points[1] < 0
            d["position"][free] = velocities[free]
            d["velocity"][:] = work.acc
            d["block_centre"][:] = v["block_velocity"]
            d["block_velocity"][:] = work.bacc
            d["block_rate"][:] = work.balpha
            q = v["block_attitude"]
            rel = v["block_rate"] - work.rotations[:, 2, :] * core.spin  # w_abs - R^T Omega
            d["block_attitude"][:] = 0.5 * np.column_stack([
                -(q[:, 1] * rel[:, 0] + q[:, 2] * rel[:, 1] + q[:, 3] * rel[:, 2]),
                q[:, 0] * rel[:, 0] + q[:, 2] * rel[:, 2] - q[:, 3] * rel[:, 1],
                q[:, 0] * rel[:, 1] - q[:, 1] * rel[:, 2] + q[:, 3] * rel[:, 0],
                q[:, 0] * rel[:, 2] + q[:, 1] * rel[:, 1] - q[:, 2] * rel[:, 0]])
            d["spring"][:] = work.spring_rate
            d["integrals"][:] = work.powers
            return dy

        return rhs

    def advance(self, state: State, until: float) -> list:
        """Integrate to ``until`` [s] with adaptive steps; returns the contact events."""
        if until <= state.time:
            return []
        shift = state.position[0].copy()  # keep the origin near the probe
        state.origin += shift
        state.position -= shift
        state.block_centre -= shift
        rhs = self._rhs(state)
        solver = RK45(rhs, state.time, state.to_vector(), until, rtol=self.rtol, atol=self.atol)
        centre = np.empty(3)
        events = []
        while solver.status == "running":
            message = solver.step()
            if solver.status == "failed":
                raise SimulationError(solver.t, f"RK45 failed: {message}")
            self.steps += 1
            y = solver.y
            v = state.views(y)
            v["block_attitude"] /= np.linalg.norm(v["block_attitude"], axis=1)[:, None]
            self._accepted_clearance[:] = 0.0
            rhs(solver.t, y)  # every point queried: contact state, turned springs, bound points, clearances
            v["spring"][:] = self.work.spring_out
            v["position"][:] = self._positions
            v["velocity"][:] = self._velocities
            centre_of_mass(state.origin, v["position"], self.core.points[0], self.core.points[1],
                           v["block_centre"], self.core.blocks[0], centre)
            g_code, poly, field = self.core.gravity
            if needs_anchor(g_code, centre, field):
                anchor_gravity(centre, poly, field)
            travel = CLEARANCE_SAFETY * 2.0 * np.linalg.norm(self._velocities, axis=1) * solver.h_abs
            self._accepted_clearance[:] = self._clearance - travel  # positive: cannot touch within the next step
            solver.f = rhs(solver.t, y)
            if not np.all(np.isfinite(y)):
                raise SimulationError(solver.t, "non-finite state in RK45")
            now = int(self.work.in_contact.sum())
            if (now > 0) != (self.contacts > 0):
                point = np.empty(3)
                contact_centroid(state.origin, v["position"], self.work.in_contact, point)
                events.append((1.0 if now else -1.0, float(solver.t), point if now else centre.copy(),
                               float(self.work.energies[0])))
            self.contacts = now
        state.from_vector(solver.y)
        state.time = solver.t
        return events
