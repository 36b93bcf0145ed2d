"""Kick-drift (semi-implicit Euler): fixed steps in one Numba loop.

Block attitudes advance with the exact exponential of the relative rate over the step; the contact law sees the
velocities led by half a step and corrects a contact's onset within a step (:func:`symplectic_euler_steps`).
Explicit: the step must stay below the model's stability limit (:mod:`flexland_env.dynamics.stability`). With a
damped-kick step configured, the simulator takes its longer steps instead clear of the surface
(:mod:`flexland_env.dynamics.steppers.damped_kick`).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from ...asteroid.fields import anchor_gravity, needs_anchor
from ...rotations import rotate_quaternion
from ..forces import evaluate
from ..stability import fixed_step, stable_time_step
from ..state import State, centre_of_mass
from .base import (EVENTS_FULL, FOLD_CHECK_INTERVAL, FOLD_LIMIT, FOLDED, NON_FINITE, OK, PENETRATION_LIMIT, TOO_DEEP,
                   StepHistory, Stepper, events_list, step_error)
from .kernels import (advance_springs_and_clearance, first_folded_hinge, first_non_finite, kick, lead_velocities,
                      record_contact_change, recentre)



@njit(cache=True)
def symplectic_euler_steps(n_steps, dt, time, state, core, gravity, jets, out, clearance, history, events,
                           contacts_before):
    """Advance ``n_steps`` kick-drift steps of ``dt`` [s] in place.

    ``state`` (:class:`~flexland_env.dynamics.state.StateArrays`) is moved in place; ``core``, ``gravity``,
    ``jets`` and ``out`` (:attr:`Workspace.outputs`) as :func:`evaluate` takes them; ``clearance`` the broad-phase
    bounds (kept across calls); ``events`` the event buffer; ``contacts_before`` the number of points in contact
    before the first step. Returns ``(status, steps_done, n_events, contacts_after, where)``,
    ``where`` the index of the offending point when the status is not OK (else -1).

    Two first-order errors of the contact law are removed here (kick-drift is second order for
    forces of the positions alone):
    * it sees the velocities led to the positions' time (:func:`lead_velocities`); its
      dashpots would otherwise lag half a step;
    * a point that entered contact within the last drift gets the onset correction of
      :func:`flexland_env.dynamics.forces.contact_forces`.
    ``history`` (:class:`KickDriftRecord`, kept across calls) holds what both need of the
    last step: which points were in contact at its evaluation and the velocities before its kick.
    The shell's own Kelvin-Voigt damping keeps the lagging velocities, and with them the
    stability limit of :mod:`flexland_env.dynamics.stability`.
    """
    origin, pos, vel, bc, bv, bq, bw = (state.origin, state.position, state.velocity, state.block_centre,
                                        state.block_velocity, state.block_attitude, state.block_rate)
    springs, integrals, spin = state.spring, state.integrals, core.spin
    acc, bacc, balpha, spring_out, spring_rate = out.acc, out.bacc, out.balpha, out.spring_out, out.spring_rate
    in_contact, penetration, energies = out.in_contact, out.penetration, out.energies
    nonconservative, rotations = out.nonconservative, out.rotations
    new_velocity, led = np.empty_like(vel), np.empty_like(vel)
    led_bv, led_bw = np.empty_like(bv), np.empty_like(bw)
    touching, previous, previous_bv, previous_bw = (history.touching, history.velocity, history.block_velocity,
                                                    history.block_rate)
    mass, block_of, offset = core.points.mass, core.points.block, core.points.offset
    block_mass = core.blocks.mass
    g_code, poly, field = gravity.code, gravity.polyhedron, gravity.field
    centre, point, rel = np.empty(3), np.empty(3), np.empty(3)
    n_events = 0
    contacts = contacts_before
    for step in range(n_steps):
        if step % FOLD_CHECK_INTERVAL == 0:
            folded = first_folded_hinge(pos, core.shell.hinges, math.cos(FOLD_LIMIT))
            if folded >= 0:
                return FOLDED, step, n_events, contacts, folded
        centre_of_mass(origin, pos, mass, block_of, bc, block_mass, centre)
        if needs_anchor(g_code, centre, field):
            anchor_gravity(centre, poly, field)
        lead_velocities(pos, vel, bc, bv, bq, bw, history, block_of, offset, spin, rotations, led, led_bv, led_bw)
        evaluate(state, clearance, core, gravity, jets, out, led, dt, touching)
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


class KickDriftRecord(NamedTuple):
    """What kick-drift's contact law keeps of its last step: ``touching`` (np,) int8, in contact at its
    evaluation; the ``velocity`` (np,3) [m/s], ``block_velocity`` (B,3) [m/s] and ``block_rate`` (B,3) [rad/s]
    before its kick."""

    touching: np.ndarray
    velocity: np.ndarray
    block_velocity: np.ndarray
    block_rate: np.ndarray


class KickDriftHistory(StepHistory):
    """What kick-drift's contact law needs of its last step (:func:`symplectic_euler_steps`): ``arrays``
    (:class:`KickDriftRecord`), valid for the state it left at the time it left it."""

    def __init__(self, n_points: int, n_blocks: int):
        super().__init__()
        self.arrays = KickDriftRecord(np.zeros(n_points, dtype=np.int8), np.zeros((n_points, 3)),
                                      np.zeros((n_blocks, 3)), np.zeros((n_blocks, 3)))

    def start(self, state: State, in_contact: np.ndarray) -> None:
        """No last step: the contacts ``in_contact`` the state starts with are no onsets and its velocities lead
        themselves."""
        record = self.arrays
        record.touching[:] = in_contact
        record.velocity[:] = state.velocity
        record.block_velocity[:] = state.block_velocity
        record.block_rate[:] = state.block_rate


class SymplecticEuler(Stepper):
    """Fixed-step kick-drift integrator (see the module docstring).

    ``steps`` counts the kick-drift steps. ``history`` (:class:`KickDriftHistory`) carries the contact law's view
    of the last step across calls, and starts afresh whenever something else has moved the state.
    """

    name = "symplectic_euler"

    @classmethod
    def from_scene(cls, model, work) -> "SymplecticEuler":
        """Kick-drift at the scene's fixed step (default: ``safety`` times the stable step,
        :func:`~flexland_env.dynamics.stability.stable_time_step`)."""
        stability = stable_time_step(model.probe, model.scene.contact)
        limits = ", ".join(f"{k} {stability[k]:.3g} s" for k in ("shell", "contact", "combined"))
        stepper = cls(model, work, fixed_step(model.scene.integrator, stability,
                                              f"the model's stable explicit step (limits: {limits})"))
        stepper.stability, stepper.fixed_dt = stability, stepper.dt
        return stepper

    def __init__(self, model, work, dt: float):
        self.model, self.core, self.work, self.dt = model, model.core, work, float(dt)
        self.contacts = 0
        self.steps = 0
        self.history = KickDriftHistory(work.in_contact.shape[0], work.bacc.shape[0])

    def reset(self) -> None:
        self.contacts = 0

    def advance(self, state: State, until: float) -> list:
        """Step up to ``until`` [s], the last step shortened to land on it."""
        return self._fixed(state, until)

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
                n_steps, dt, state.time, state.arrays(), core, work.gravity, work.jets, work.outputs, work.clearance,
                self.history.arrays, work.events, self.contacts)
            self.steps += done
            state.time += done * dt
            events += events_list(work.events, n_events)
            if status in (NON_FINITE, FOLDED, TOO_DEEP):
                raise step_error(state.time, status, where, dt, core.shell.hinges, work.penetration,
                                 "the explicit step is above the stability limit, or a force blew up")
            n_steps -= done
        self.history.stepped(state)
        return events
