"""The paper's method: scipy's Dormand-Prince RK45 (the class ``solve_ivp`` uses) stepped one accepted step at a
time over the Numba right-hand side.

Between accepted steps the quaternions are renormalised, springs of points out of contact reset, and the anchored
gravity re-anchored (the right-hand side is then re-evaluated); every point is queried against the surface there,
and within the next step only the points that could reach it (clearance less than four times their travel over the
step) are.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import RK45

from ...asteroid.fields import anchor_gravity, needs_anchor
from ..forces import evaluate
from ..stability import stable_time_step
from ..state import State, StateArrays, centre_of_mass, contact_centroid
from .base import CLEARANCE_SAFETY, SimulationError, Stepper


class ScipyRK45(Stepper):
    """The paper's RK45 (scipy's Dormand-Prince pair) on the Numba right-hand side (see the module docstring)."""

    name = "rk45"

    @classmethod
    def from_scene(cls, model, work) -> "ScipyRK45":
        """RK45 at the scene's ``rtol`` and ``atol``; its :attr:`stability` the explicit limits, for reference."""
        config = model.scene.integrator
        stepper = cls(model, work, config.rtol, config.atol)
        stepper.stability = stable_time_step(model.probe, model.scene.contact)
        return stepper

    def __init__(self, model, work, rtol: float, atol: float):
        self.core, self.work, self.rtol, self.atol = model.core, work, rtol, atol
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
            arrays = StateArrays(state.origin, positions, velocities, v["block_centre"], v["block_velocity"],
                                 v["block_attitude"], v["block_rate"], v["spring"], v["integrals"], state.directors)
            evaluate(arrays, self._clearance, core, work.gravity, work.jets, work.outputs, velocities, 0.0,
                     work.in_contact)
            self.evaluations += 1
            dy = np.zeros_like(y)
            d = state.views(dy)
            free = core.points.block < 0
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

    def reset(self) -> None:
        self.contacts = 0

    def advance(self, state: State, until: float) -> list:
        """Integrate to ``until`` [s] with adaptive steps."""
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
            points, gravity = self.core.points, self.work.gravity
            centre_of_mass(state.origin, v["position"], points.mass, points.block, v["block_centre"],
                           self.core.blocks.mass, centre)
            if needs_anchor(gravity.code, centre, gravity.field):
                anchor_gravity(centre, gravity.polyhedron, gravity.field)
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
