"""The landing simulator: a scene in, a trajectory, an energy ledger, events and metrics out.

    sim = Simulator("configs/paper_silicone.yaml")   # or Simulator() for the default scene
    sim.run(until=360.0)                              # progress bar with progress=True
    sim.metrics().as_dict(), sim.ledger().balance, sim.events

The simulator knows nothing of Gymnasium; set the jets with ``sim.set_jets(forces)``
(B x 3 newtons in the body frame) between calls to ``advance``.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np

from ..config import InitialConfig, SceneConfig, load_scene
from ..asteroid.fields import ANCHORED, anchor_gravity
from ..probe.koiter_kernels import DIRECTOR_MAX_ITERATIONS, DIRECTOR_TOLERANCE
from .forces import DIRECTOR_FAILURES
from .ledger import EnergyLedger
from .metrics import LandingMetrics, landing_metrics
from .sample import COM, COM_VELOCITY, CONTACT_POINT, CONTACTS, NORMAL, rim_normal
from .scene import SceneModel
from .state import CONTACT_WORK, DAMPING_WORK, JET_WORK
from .steppers import STEPPERS
from .steppers.base import SimulationError
from .threads import one_blas_thread
from .workspace import Workspace

__all__ = ["SimulationError", "Simulator"]

#: with a damped kick configured, kick-drift steps between two looks at whether it may be taken.
RING_DOWN_CHECK_STEPS = 16
#: the ledger's balance may reach this fraction of the energy in play before the run is stopped
#: (a stable run stays below 1e-4, see docs/DYNAMICS.md).
ENERGY_TOLERANCE = 0.02


class Simulator:
    """Flexible-probe landing on the scene's asteroid (see the module docstring).

    The scene is compiled once into :attr:`model` (:class:`~flexland_env.dynamics.scene.SceneModel`); the
    simulator holds the :attr:`state`, the probe's :attr:`work` space and the steppers of the scene's methods
    (:data:`~flexland_env.dynamics.steppers.STEPPERS`): :attr:`fast_flight` while no point is near the surface
    (``integrator.fast_flight``), :attr:`ring_down` (the damped kick of ``integrator.free_dt``) for kick-drift's
    steps clear of the surface and after a contact's ring-down, else :attr:`integrator`, the scene's method. It
    samples, keeps the ledger and the events.

    Args:
        scene: a :class:`SceneConfig`, a path to a scene YAML, or None for the default scene.
    """

    def __init__(self, scene: SceneConfig | str | Path | None = None):
        self.scene = scene if isinstance(scene, SceneConfig) else load_scene(scene)
        self.model = SceneModel(self.scene)
        self.work = Workspace(self.model)
        config = self.scene.integrator
        method = "rigid" if self.scene.probe.model == "rigid" else config.method
        self.integrator = STEPPERS[method].from_scene(self.model, self.work)
        self.stability, self.dt = self.integrator.stability, self.integrator.fixed_dt
        explicit = method == "symplectic_euler"
        self.ring_down = STEPPERS["damped_kick"].ring_down_of(self.model, self.work, self.integrator) \
            if explicit else None
        self.contact_kick = STEPPERS["contact_damped_kick"].in_contact_of(self.model, self.work, self.integrator) \
            if explicit else None
        self.fast_flight = STEPPERS["fast_flight"].from_scene(self.model, self.work) if config.fast_flight else None
        self.reset_state(self.scene.initial)

    # ------------------------------------------------------------------ the compiled scene
    @property
    def asteroid(self):
        """The scene's asteroid (shape, gravity rung, surface model, spin, ``site``)."""
        return self.model.asteroid

    @property
    def probe(self):
        """The probe's arrays (:class:`~flexland_env.probe.model.ProbeModel`; ``n_points``, masses, shell)."""
        return self.model.probe

    @property
    def core(self):
        """The kernels' named tuples that do not change (:class:`~flexland_env.dynamics.core.Core`)."""
        return self.model.core

    @property
    def point_compliance(self) -> np.ndarray:
        """Each point's free-free compliance [m^2/J] (:attr:`SceneModel.point_compliance`)."""
        return self.model.point_compliance

    @property
    def exact_gravity(self):
        """The exact polyhedron of the scene's body (:attr:`SceneModel.exact_gravity`)."""
        return self.model.exact_gravity

    def effective_potential(self, r) -> float:
        """Gravitational plus centrifugal potential [J/kg] at ``r`` (3,) [m], exact polyhedron."""
        return self.model.effective_potential(r)

    @property
    def flight(self):
        """The fast path's flight kept between ``advance`` calls (None off the path or without the fast path)."""
        return None if self.fast_flight is None else self.fast_flight.kept

    @property
    def flight_time(self) -> float:
        """Simulated seconds spent on the fast path [s]."""
        return 0.0 if self.fast_flight is None else self.fast_flight.time

    @property
    def flight_freeze(self) -> float:
        """Vibration energy removed by the fast path [J]."""
        return self.state.flight_freeze

    @property
    def scheme_dissipation(self) -> float:
        """The damped kick's numerical dissipation [J]."""
        return self.state.scheme_dissipation

    def reset_state(self, initial: InitialConfig) -> None:
        """Start again from ``initial`` at t = 0, keeping the asteroid, probe model and step.

        Everything a run accumulates is cleared (events, samples, ledger integrals, jets, the
        broad phase's clearances, what the steppers keep) and the anchored gravity is re-anchored at
        the new centre of mass, so the run that follows is bit for bit the one a new Simulator of the
        scene with this ``initial`` section would make. The local rungs (plane surface, uniform gravity)
        keep the site they were built for.
        """
        self.scene = dataclasses.replace(self.scene, initial=initial)
        self.state = self.model.initial_state(initial)
        self.work.jet_force[:] = 0.0
        self.work.clearance[:] = 0.0
        if self.fast_flight is not None:
            self.fast_flight.reset()
        self._near().reset()
        self._last_contact = -math.inf  # when a point last touched the surface [s] (the ring-down's settle time)
        gravity = self.work.gravity
        if gravity.code == ANCHORED:
            anchor_gravity(self.centre_of_mass()[0], gravity.polyhedron, gravity.field)
        self.events: list = []
        self._samples: list[dict] = []
        self._refresh()
        start = self._ledger_now()
        self.initial_energy, self.initial_kinetic = start.mechanical, start.kinetic
        self._record_sample(self._ledger_now())  # its balance from the initial energy just set

    def written(self) -> None:
        """The state (or the jets) was written from outside: the steppers forget what they kept of their last
        steps, and the right-hand side is refreshed at the state (energies, contact flags, sample reads)."""
        self._near().reset()
        self._refresh()

    # ------------------------------------------------------------------ stepping
    def set_jets(self, forces) -> None:
        """Jet forces (B,3) [N, body frame], applied until changed."""
        forces = np.asarray(forces, dtype=float)
        jet_force = self.work.jet_force
        if forces.shape != jet_force.shape or not np.all(np.isfinite(forces)):
            raise ValueError(f"jet forces must be a finite {jet_force.shape} array [N], got "
                             f"{forces.shape} {forces if forces.size < 20 else ''}")
        jet_force[:] = forces

    def advance(self, until: float) -> None:
        """Integrate to ``until`` [s]; records events (and one sample at the end)."""
        if not math.isfinite(until):
            raise ValueError(f"until={until!r} must be finite")
        on_path = False
        if self.fast_flight is not None:
            self.fast_flight.advance(self.state, until)
            on_path = self.fast_flight.kept is not None
        if on_path:  # at until on the fast path: the frozen probe's right-hand side, no shell, no queries
            self.fast_flight.refresh(self.state)
        else:
            self.events += self._advance_full(until)
            self._refresh()
        self._check_directors()
        ledger = self._ledger_now()
        self._record_sample(ledger)
        self._check_energy(ledger)

    def _check_directors(self) -> None:
        """Stop when a Koiter director solve did not converge (:func:`~flexland_env.dynamics.forces.add_shell_forces`):
        the chassis is folded beyond what the bending model holds, or the state has blown up."""
        failures = int(self.work.director_solves[DIRECTOR_FAILURES])
        if failures:
            raise SimulationError(self.state.time, f"the Koiter director solve did not converge in {failures} "
                                  f"evaluation(s) ({DIRECTOR_MAX_ITERATIONS} Newton iterations to "
                                  f"{DIRECTOR_TOLERANCE:.0e} rad): the shell has folded or the state has blown up")

    def _near(self):
        """The stepper of the steps near and in contact: the damped kick in contact when configured
        (:attr:`contact_kick`), else the scene's method."""
        return self.contact_kick or self.integrator

    def _advance_full(self, until: float) -> list:
        """The full model to ``until`` [s]: the scene's method (or the damped kick in contact), and with a damped
        kick configured, its steps wherever no point is near the surface and none has touched it for
        ``ring_down.settle`` seconds (checked every ``RING_DOWN_CHECK_STEPS`` steps near the surface); the
        events."""
        if self.ring_down is None and self.contact_kick is None:
            return self.integrator.advance(self.state, until)
        events = []
        with one_blas_thread():  # the damped kick's band solves: one core, no spinning
            if self.ring_down is None:
                return self.contact_kick.advance(self.state, until)
            while self.state.time < until - 1e-9 * self._near().dt:
                events += self._next_phase(until)
        return events

    def _next_phase(self, until: float) -> list:
        """Steps near the surface (:meth:`_near`'s) and for ``ring_down.settle`` seconds after a contact, else one
        damped kick clear of it (of equal steps of at most ``ring_down.dt`` to until)."""
        state, near, damped = self.state, self._near(), self.ring_down
        damped.contacts = near.contacts
        if state.time < self._last_contact + damped.settle or damped.near_surface(state):
            events = near.advance(state, min(until, state.time + RING_DOWN_CHECK_STEPS * near.dt))
            if near.contacts > 0 or events:
                self._last_contact = state.time
            return events
        steps = math.ceil((until - state.time) / damped.dt - 1e-9)  # their sizes barely change between calls
        events = damped.advance(state, state.time + (until - state.time) / steps)
        near.contacts = damped.contacts
        return events

    def _check_energy(self, ledger: EnergyLedger) -> None:
        """Stop when ``ledger`` (the ledger now) stops balancing: the energy grew (or vanished) beyond the
        tolerance."""
        scale = (max(self.initial_kinetic, ledger.kinetic) + ledger.membrane + ledger.bending + abs(ledger.jet_work)
                 + ledger.material_dissipation + ledger.collision_dissipation + 1e-9)
        if not abs(ledger.balance) <= ENERGY_TOLERANCE * scale:
            raise SimulationError(self.state.time, f"the energy ledger is off by {ledger.balance:.3g} J "
                                  f"({ledger.balance / scale:.1%} of the energy in play; tolerance "
                                  f"{ENERGY_TOLERANCE:.0%}): the integration has diverged")

    def run(self, until: float | None = None, progress: bool = False) -> LandingMetrics:
        """Run to ``until`` [s] (default: the scene's duration), sampling every sample interval."""
        until = self.scene.simulation.duration if until is None else until
        interval = self.scene.simulation.sample_interval
        bar = None
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=until, unit="s sim", bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} s [{elapsed}<{remaining}]")
        while self.state.time < until - 1e-9:
            before = self.state.time
            self.advance(min(until, self.state.time + interval))
            if bar is not None:
                bar.update(self.state.time - before)
        if bar is not None:
            bar.close()
        return self.metrics()

    # ------------------------------------------------------------------ reading
    def _refresh(self) -> None:
        """Evaluate the right-hand side at the current state (energies, contacts, bound points) and what a sample
        reads there (:meth:`SceneModel.refresh`)."""
        self.model.refresh(self.state, self.work)

    def _ledger_now(self) -> EnergyLedger:
        e, integrals = self.work.energies.tolist(), self.state.integrals.tolist()
        contact_spring = e[5]
        return EnergyLedger(
            time=self.state.time, kinetic=e[0], membrane=e[1], bending=e[2],
            gravitational=e[3], centrifugal=e[4], contact_spring=contact_spring,
            material_dissipation=-integrals[DAMPING_WORK],
            collision_dissipation=-integrals[CONTACT_WORK] - contact_spring,
            jet_work=integrals[JET_WORK],
            initial_energy=getattr(self, "initial_energy", float("nan")),
            flight_freeze=self.state.flight_freeze, scheme_dissipation=self.state.scheme_dissipation,
        )

    def ledger(self) -> EnergyLedger:
        """The energy ledger now (see :mod:`flexland_env.dynamics.ledger`)."""
        return self._ledger_now()

    def centre_of_mass(self) -> tuple[np.ndarray, np.ndarray]:
        """Probe centre of mass [m] and its velocity [m/s], body frame."""
        return self.model.centre_of_mass(self.state)

    def up_direction(self) -> np.ndarray:
        """The chassis' area-weighted mean normal (its +z in the probe frame), unit vector
        (:meth:`SceneModel.up_direction`)."""
        return self.model.up_direction(self.state)

    def _record_sample(self, ledger: EnergyLedger) -> None:
        """Append the sample of the state now to the samples, ``ledger`` the ledger now, from what the last
        refresh read there (:func:`sample_reads`; the chassis normal summed from its rim's end points)."""
        reads = self.work.reads
        com, velocity = reads[COM:COM + 3].copy(), reads[COM_VELOCITY:COM_VELOCITY + 3]
        if not math.isfinite(com[0] + com[1] + com[2]):
            raise SimulationError(self.state.time, f"the probe's centre of mass is not finite: {com}")
        self._samples.append({
            "time": self.state.time, "com": com, "com_speed": math.sqrt(velocity.dot(velocity)),
            "contacts": int(reads[CONTACTS]), "contact_point": reads[CONTACT_POINT:CONTACT_POINT + 3].copy(),
            "up_dot_normal": float(rim_normal(self.work.rim_rows).dot(reads[NORMAL:NORMAL + 3])),
            "kinetic": ledger.kinetic, "balance": ledger.balance,
            "material_dissipation": ledger.material_dissipation,
            "collision_dissipation": ledger.collision_dissipation,
        })

    def samples(self) -> dict:
        """The recorded samples as arrays keyed by name."""
        keys = self._samples[0].keys()
        return {k: np.array([s[k] for s in self._samples]) for k in keys}

    def metrics(self) -> LandingMetrics:
        """Landing metrics of the run so far (definitions in :mod:`flexland_env.dynamics.metrics`)."""
        sim = self.scene.simulation
        return landing_metrics(self.events, self.samples(), self.probe.total_mass, self.effective_potential,
                               sim.rest_speed, sim.rest_duration)
