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
from functools import cached_property
from pathlib import Path

import numpy as np

from ..asteroid.body import Asteroid
from ..asteroid.gravity import PolyhedronGravity
from ..config import InitialConfig, SceneConfig, load_scene
from .compliance import point_compliance
from .damped import FREE_OMEGA_H, FREE_STEP_RATIO, DampedKick
from .core import Core
from .fields import ANCHORED, anchor_gravity, needs_anchor
from .flight import fly
from .forces import evaluate
from .frame import centrifugal_potential
from .implicit import Implicit
from .integrators import ScipyRK45, SimulationError, SymplecticEuler, Workspace
from .ledger import EnergyLedger
from .metrics import LandingMetrics, landing_metrics
from .model import ProbeModel, build_probe_model, quaternion_multiply, rotation_matrix
from .rigid_probe import RigidContact
from .sample import COM, COM_VELOCITY, CONTACT_POINT, CONTACTS, N_READS, NORMAL, rim_normal, rim_rows, sample_reads
from .stability import implicit_time_step, rigid_time_step, stable_time_step
from .state import CONTACT_WORK, DAMPING_WORK, JET_WORK, State, mass_centre
from .threads import one_blas_thread

__all__ = ["SimulationError", "Simulator"]

#: the ledger's balance may reach this fraction of the energy in play before the run is stopped
#: (a stable run stays below 1e-4, see docs/DYNAMICS.md).
ENERGY_TOLERANCE = 0.02


def initial_state(probe: ProbeModel, scene: SceneConfig, spin: float) -> State:
    """The scene's initial state: probe rest shape turned by the attitude, placed and moving."""
    init = scene.initial
    rotation = rotation_matrix(init.attitude)
    omega = np.asarray(init.angular_velocity, dtype=float)
    velocity = np.asarray(init.velocity, dtype=float)
    position = probe.rest_position @ rotation.T
    centre = probe.block_rest_centre @ rotation.T
    attitude = np.array([quaternion_multiply(init.attitude, q) for q in probe.block_rest_attitude]).reshape(-1, 4)
    rate = np.empty((probe.n_blocks, 3))
    for b in range(probe.n_blocks):
        absolute = omega + np.array([0.0, 0.0, spin])
        rate[b] = rotation_matrix(attitude[b]).T @ absolute
    return State(
        time=0.0,
        origin=np.asarray(init.position, dtype=float).copy(),
        position=position,
        velocity=velocity + np.cross(omega, position),
        block_centre=centre,
        block_velocity=velocity + np.cross(omega, centre),
        block_attitude=attitude,
        block_rate=rate,
        spring=np.zeros_like(position),
        integrals=np.zeros(3),
    )


class Simulator:
    """Flexible-probe landing on the scene's asteroid (see the module docstring).

    Args:
        scene: a :class:`SceneConfig`, a path to a scene YAML, or None for the default scene.
    """

    def __init__(self, scene: SceneConfig | str | Path | None = None):
        self.scene = scene if isinstance(scene, SceneConfig) else load_scene(scene)
        start = np.asarray(self.scene.initial.position, dtype=float)
        self.asteroid = Asteroid.from_config(self.scene.asteroid, site_direction=start)
        self.probe = build_probe_model(self.scene.probe, self.scene.contact)
        self.core = Core.build(self.probe, self.asteroid, self.scene.contact)
        self.work = Workspace(self.probe.n_points, self.probe.n_blocks)
        # what a sample reads, written where the right-hand side is refreshed (sample.sample_reads): its arguments
        # after the state's and the contact flags are (mass shares, rim edges, surface, reads, rim end points)
        self._rim_edges = np.array(self._rim)  # (2, n_rim): the rim edges' start and end points
        self._reads, self._rim_ends = np.full(N_READS, np.nan), np.zeros((2, self._rim_edges.shape[1], 3))
        self._rim_rows = rim_rows(self._rim_ends)
        self.read_args = (self._mass_shares, self._rim_edges, self.core.surface, self._reads, self._rim_ends)
        config = self.scene.integrator
        self.dt = None
        if self.scene.probe.model == "rigid":
            self.stability = rigid_time_step(self.probe, self.scene.contact)
            self.integrator = RigidContact(self, self._fixed_step("the rigid probe's stable contact step"))
        elif config.method == "implicit":
            self.stability = implicit_time_step(self.probe, self.scene.contact)
            contact_dt = self._fixed_step("the contact limit of the implicit scheme (contact is explicit)",
                                          "contact_dt")
            self.integrator = Implicit(self, config.dt if config.dt is not None else contact_dt, contact_dt,
                                       config.theta, config.newton_tol, config.newton_max_iterations)
        else:
            self.stability = stable_time_step(self.probe, self.scene.contact)
            if config.method == "rk45":
                self.integrator = ScipyRK45(self.core, self.work, config.rtol, config.atol)
            else:
                dt = self._fixed_step(f"the model's stable explicit step (limits: {self._limits_text()})")
                self.integrator = SymplecticEuler(self.core, self.work, dt, self._damped_kick(dt))
        self.reset_state(self.scene.initial)

    def reset_state(self, initial: InitialConfig) -> None:
        """Start again from ``initial`` at t = 0, keeping the asteroid, probe model and step.

        Everything a run accumulates is cleared (events, samples, ledger integrals, jets, the
        broad phase's clearances) and the anchored gravity is re-anchored at the new centre of
        mass, so the run that follows is bit for bit the one a new Simulator of the scene with
        this ``initial`` section would make. The local rungs (plane surface, uniform gravity)
        keep the site they were built for.
        """
        self.scene = dataclasses.replace(self.scene, initial=initial)
        self.state = initial_state(self.probe, self.scene, self.asteroid.spin_rate)
        self.core.jet_force[:] = 0.0
        self.work.clearance[:] = 0.0
        self.flight = None  # the fast path's flight kept between advance calls (flight.Flight), None off it
        self.integrator.contacts = 0
        g_code, poly, field = self.core.gravity
        if g_code == ANCHORED:
            anchor_gravity(self.centre_of_mass()[0], poly, field)
        self.events: list = []
        self.flight_freeze = 0.0  # vibration energy removed by the fast path [J]
        self.scheme_dissipation = 0.0  # the damped kick's numerical dissipation [J]
        self.flight_time = 0.0  # simulated seconds spent on the fast path
        self._samples: list[dict] = []
        self._refresh()
        start = self._ledger_now()
        self.initial_energy, self.initial_kinetic = start.mechanical, start.kinetic
        self._record_sample(self._ledger_now())  # its balance from the initial energy just set

    def _fixed_step(self, what: str, field: str = "dt") -> float:
        """The scene's fixed step ``integrator.<field>`` (or ``safety`` times the limit), refused above the
        limit unless unsafe."""
        config = self.scene.integrator
        step = getattr(config, field)
        self.dt = step if step is not None else config.safety * self.stability["limit"]
        if self.dt > self.stability["limit"] and not config.unsafe:
            raise ValueError(f"integrator.{field}={self.dt:.3g} s is above {what}: {self.stability['limit']:.3g} s; "
                             "set integrator.unsafe: true to run it anyway")
        return self.dt

    def _damped_kick(self, dt: float) -> DampedKick | None:
        """The kick-drift integrator's steps clear of the surface: the shortest of ``integrator.free_dt``,
        ``safety`` times their stability limit (``stability["free"]``) and ``FREE_OMEGA_H`` over the shell's
        highest frequency (unsafe: ``free_dt`` as given);
        None when unset or when that is less than ``FREE_STEP_RATIO`` kick-drift steps (its solve would cost
        more than the steps it saves)."""
        config = self.scene.integrator
        if config.free_dt is None:
            return None
        step = config.free_dt if config.unsafe else min(config.free_dt, config.safety * self.stability["free"],
                                                         FREE_OMEGA_H / self.stability["omega_shell"])
        return DampedKick(self, step, config.newton_tol) \
            if step >= FREE_STEP_RATIO * dt else None

    def _limits_text(self) -> str:
        return ", ".join(f"{k} {self.stability[k]:.3g} s" for k in ("shell", "contact", "combined"))

    # ------------------------------------------------------------------ stepping
    def set_jets(self, forces) -> None:
        """Jet forces (B,3) [N, body frame], applied until changed."""
        forces = np.asarray(forces, dtype=float)
        if forces.shape != self.core.jet_force.shape or not np.all(np.isfinite(forces)):
            raise ValueError(f"jet forces must be a finite {self.core.jet_force.shape} array [N], got "
                             f"{forces.shape} {forces if forces.size < 20 else ''}")
        self.core.jet_force[:] = forces

    def advance(self, until: float) -> None:
        """Integrate to ``until`` [s]; records events (and one sample at the end)."""
        if not math.isfinite(until):
            raise ValueError(f"until={until!r} must be finite")
        on_path = False
        if self.scene.integrator.fast_flight:
            before = self.state.time
            on_path = fly(self, until)
            self.flight_time += self.state.time - before
        if on_path:  # at until on the fast path: the frozen probe's right-hand side, no shell, no queries
            self.flight.refresh()
        else:
            self.events += self.integrator.advance(self.state, until)
            self._refresh()
        ledger = self._ledger_now()
        self._record_sample(ledger)
        self._check_energy(ledger)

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
        reads there (:func:`sample_reads`)."""
        s, core = self.state, self.core
        g_code, poly, field = core.gravity
        centre = self.centre_of_mass()[0]
        if needs_anchor(g_code, centre, field):
            anchor_gravity(centre, poly, field)
        evaluate(s.origin, s.position, s.velocity, s.block_centre, s.block_velocity, s.block_attitude,
                 s.block_rate, s.spring, np.zeros(self.probe.n_points), core.spin, core.points, core.shell,
                 core.blocks, core.gravity, core.surface, core.contact, core.jets, *self.work.outputs(), s.velocity,
                 0.0, self.work.in_contact)
        sample_reads(s.origin, s.position, s.velocity, s.block_centre, s.block_velocity, self.work.in_contact,
                     *self.read_args)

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
            flight_freeze=self.flight_freeze, scheme_dissipation=self.scheme_dissipation,
        )

    def ledger(self) -> EnergyLedger:
        """The energy ledger now (see :mod:`flexland_env.dynamics.ledger`)."""
        return self._ledger_now()

    @cached_property
    def _mass_shares(self) -> tuple[np.ndarray, np.ndarray]:
        """Each point's and each block's share of the probe's mass (bound points 0: their block has it)."""
        free = self.probe.point_block < 0
        total = self.probe.point_mass[free].sum() + self.probe.block_mass.sum()
        return np.where(free, self.probe.point_mass, 0.0) / total, self.probe.block_mass / total

    def centre_of_mass(self) -> tuple[np.ndarray, np.ndarray]:
        """Probe centre of mass [m] and its velocity [m/s], body frame."""
        s = self.state
        points, blocks = self._mass_shares
        return mass_centre(s.origin, points, blocks, s.position, s.velocity, s.block_centre, s.block_velocity)

    @cached_property
    def _rim(self) -> tuple[np.ndarray, np.ndarray]:
        """The chassis' boundary edges (i, j), directed as its triangles run (each interior edge is run
        both ways by its two triangles, a boundary edge once)."""
        tri = self.probe.shell.triangles
        start, end = tri.ravel(), np.roll(tri, -1, axis=1).ravel()
        n = self.probe.n_points
        once = ~np.isin(start * n + end, end * n + start)
        return start[once], end[once]

    def up_direction(self) -> np.ndarray:
        """The chassis' area-weighted mean normal (its +z in the probe frame), unit vector.

        The sum over the triangles of (x1 - x0) x (x2 - x0) = x0 x x1 + x1 x x2 + x2 x x0 is the sum of
        x_i x x_j over the directed edges, where the interior ones cancel: the sum over the rim's edges
        (:func:`rim_normal`).
        """
        return rim_normal(rim_rows(self.state.position.take(self._rim_edges, axis=0)))

    def _record_sample(self, ledger: EnergyLedger) -> None:
        """Append the sample of the state now to the samples, ``ledger`` the ledger now, from what the last
        refresh read there (:func:`sample_reads`; the chassis normal summed from its rim's end points)."""
        reads = self._reads
        com, velocity = reads[COM:COM + 3].copy(), reads[COM_VELOCITY:COM_VELOCITY + 3]
        if not math.isfinite(com[0] + com[1] + com[2]):
            raise SimulationError(self.state.time, f"the probe's centre of mass is not finite: {com}")
        self._samples.append({
            "time": self.state.time, "com": com, "com_speed": math.sqrt(velocity.dot(velocity)),
            "contacts": int(reads[CONTACTS]), "contact_point": reads[CONTACT_POINT:CONTACT_POINT + 3].copy(),
            "up_dot_normal": float(rim_normal(self._rim_rows).dot(reads[NORMAL:NORMAL + 3])),
            "kinetic": ledger.kinetic, "balance": ledger.balance,
            "material_dissipation": ledger.material_dissipation,
            "collision_dissipation": ledger.collision_dissipation,
        })

    def samples(self) -> dict:
        """The recorded samples as arrays keyed by name."""
        keys = self._samples[0].keys()
        return {k: np.array([s[k] for s in self._samples]) for k in keys}

    @cached_property
    def point_compliance(self) -> np.ndarray:
        """Each point's free-free compliance c_i [m^2/J] (:func:`compliance.point_compliance`: vibration
        energy E moves chassis point i at most sqrt(2 E c_i) from the best-fit rigid pose), on first use, on one
        BLAS thread (its band routines gain nothing from a second one, which would only spin)."""
        with one_blas_thread():
            return point_compliance(self.probe)

    @cached_property
    def exact_gravity(self) -> PolyhedronGravity:
        """The exact polyhedron of the scene's body (whatever rung the dynamics use)."""
        return PolyhedronGravity.from_gm(self.asteroid.shape, self.asteroid.gm)

    def effective_potential(self, r) -> float:
        """Gravitational plus centrifugal potential [J/kg] at ``r`` (3,) [m], exact polyhedron."""
        r = np.asarray(r, dtype=float)
        return float(self.exact_gravity.potential(r) + centrifugal_potential(self.asteroid.spin_rate, r))

    def metrics(self) -> LandingMetrics:
        """Landing metrics of the run so far (definitions in :mod:`flexland_env.dynamics.metrics`)."""
        sim = self.scene.simulation
        return landing_metrics(self.events, self.samples(), self.probe.total_mass, self.effective_potential,
                               sim.rest_speed, sim.rest_duration)
