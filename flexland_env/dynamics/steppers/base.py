"""The stepper interface of the dynamics core, and what its methods share.

A stepper advances one probe's :class:`~flexland_env.dynamics.state.State` in time. It is built once from the
scene's compiled model (:class:`~flexland_env.dynamics.scene.SceneModel`), a
:class:`~flexland_env.dynamics.workspace.Workspace` (the right-hand side's scratch and outputs) and its own
settings, and it is handed the state at each call::

    stepper = STEPPERS["symplectic_euler"](model, workspace, dt=1e-4)
    events = stepper.advance(state, until)      # the state moved in place to ``until`` [s]

``advance`` returns the contact events on the way, ``(kind, time [s], point (3,) [m], kinetic energy [J])`` (kind 1
a contact starts, -1 it ends). The ledger's integrals are part of the state: the work of the non-conservative forces
(``State.integrals``) and what a method itself takes out (``State.flight_freeze``, the fast path's frozen vibration,
and ``State.scheme_dissipation``, the damped kick's numerical dissipation) [J]. A stepper never reaches into a
simulator; it keeps only what it needs of its own last call (and forgets it in
:meth:`Stepper.reset`, or on its own when something else has moved the state since). ``steps`` counts its steps.
A failure raises :class:`SimulationError` naming the time, the point and the reason.

The registry :data:`flexland_env.dynamics.steppers.STEPPERS` maps each name to its class; adding a method touches
nothing but its module and that registry.
"""

from __future__ import annotations

import math

import numpy as np

from ..state import State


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


class Stepper:
    """The interface every stepping method implements (see the module docstring)."""

    #: the method's name in :data:`~flexland_env.dynamics.steppers.STEPPERS`.
    name = ""
    #: the model's stability limits the step is checked against (:mod:`flexland_env.dynamics.stability`).
    stability: dict = {}
    #: the fixed step [s] the scene gives it (None for a method that picks its own).
    fixed_dt: float | None = None

    @classmethod
    def from_scene(cls, model, work) -> "Stepper":
        """The stepper the scene's ``integrator`` section asks for (its limits in :attr:`stability`, its step in
        :attr:`fixed_dt`, refused above the limit unless ``integrator.unsafe``)."""
        raise NotImplementedError(f"{cls.__name__} is not built from a scene's integrator section")

    def advance(self, state: State, until: float) -> list:
        """Move ``state`` in place to ``until`` [s] (at most); the contact events on the way."""
        raise NotImplementedError

    def reset(self) -> None:
        """Forget what the stepper keeps of its earlier calls (a new run starts)."""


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
    rigid rung's :class:`flexland_env.dynamics.steppers.rigid.RigidHistory`)."""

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
