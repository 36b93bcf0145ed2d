"""What steps the env's probes: one backend per ``scene.probe.model``, all behind one small protocol.

A backend holds ``n`` rows, one probe each, of one scene. The single env
(:class:`flexland_env.envs.landing.FlexProbeLanding`) drives a backend of one row; the native vector
env (:class:`flexland_env.envs.vector.FlexProbeLandingVector`) one of N rows stacked from its
sub-environments' backends, each sub-environment resetting its own row. The env sees a backend only through :class:`Backend`:

* ``select(row, material)``, ``asteroid``, ``reset(row, initial)``, ``escape_energy(site)``: start an
  episode (the chassis material, the scene's asteroid to draw a site on, the start, and whether it
  touches the surface);
* ``set_jets(rows, forces)``, ``advance(until, active)``, ``failed(rows)``, ``failure(row)``: step;
* ``read(rows, frames, sites)``, ``time(rows)``: what the step is judged by, as rows of :data:`READINGS`
  columns (site frame) and the chassis' elastic energy;
* ``metrics(row, samples)``: the landing metrics of the row's episode so far;
* ``simulator(row)``: a :class:`flexland_env.dynamics.Simulator` showing the row's probe (pictures,
  recordings);
* ``stack(backends, threads)``: one backend whose rows are the probes of one-row backends of one scene
  (the native vector env's, of its sub-environments' backends).

:data:`BACKENDS` maps each probe model to its class; :func:`make_backend` picks it from the scene.
This module is the env's one door into :mod:`flexland_env.dynamics`: the reading columns
(:data:`READINGS`, :data:`N_READINGS`), :class:`SimulationError` and :data:`ESCAPE_ALTITUDE` are
re-exported from it.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Callable

import numpy as np

from ..config import ConfigError, InitialConfig, SceneConfig
from ..dynamics import SimulationError, Simulator
from ..dynamics.steppers.landers import N_READINGS, READINGS, Landers
from ..dynamics.metrics import ESCAPE_ALTITUDE, LandingMetrics, landing_metrics
from ..rotations import rotation_matrix

__all__ = ["BACKENDS", "ESCAPE_ALTITUDE", "N_READINGS", "READINGS", "Backend", "FlexibleBackend", "RigidBackend",
           "SimulationError", "Simulator", "make_backend", "read_simulator"]

#: a scene of the env's configuration for a chassis material (None: the scene's own).
SceneOf = Callable[[object], SceneConfig]


class Backend(ABC):
    """``n`` probes of one scene, one per row (the protocol of the module docstring).

    Attributes: ``n`` rows; ``n_blocks`` mass blocks per probe; ``dt`` [s] the contact step;
    ``n_contact_points`` the points that can touch the surface; ``threads`` that share the rows'
    advance; ``needs_samples``: True when :meth:`metrics` reads the samples the env keeps of each
    step's readings (:class:`flexland_env.envs.episodes.Episodes`), False when the backend samples
    its probe itself. ``_sim`` is the simulator of the row's current chassis material.
    """

    n: int
    n_blocks: int
    threads: int
    needs_samples: bool
    _sim: Simulator

    @property
    def asteroid(self):
        """The scene's asteroid (:class:`flexland_env.asteroid.body.Asteroid`: its ``site``, ``surface``)."""
        return self._sim.asteroid

    def escape_energy(self, site: np.ndarray) -> float:
        """The escape energy [J] at ``site`` (3,) [m, body frame]: E_esc = -M (U + U_cf), the probe's mass
        times the gravitational plus centrifugal potential of the exact polyhedron."""
        return -self._sim.probe.total_mass * self._sim.effective_potential(site)

    @classmethod
    @abstractmethod
    def from_scene(cls, scene_of: SceneOf, material) -> "Backend":
        """The backend of one row on the scene ``scene_of(material)`` of the chassis ``material`` (None: the
        scene's own); ``scene_of`` gives the scene of any other material."""

    @abstractmethod
    def select(self, row: int, material) -> None:
        """Make ``material`` (a preset name or Young's modulus [Pa]; None: the scene's own) the chassis of row
        ``row``'s next episode."""

    @abstractmethod
    def reset(self, row: int, initial: InitialConfig) -> bool:
        """Place row ``row``'s probe at ``initial`` at t = 0 with its jets off and its events cleared; returns
        whether some point of the probe touches the surface there."""

    @abstractmethod
    def set_jets(self, rows: np.ndarray, forces: np.ndarray) -> None:
        """The jet forces (k, B, 3) [N, body frame] of the probes ``rows`` (k,), kept until changed."""

    @abstractmethod
    def advance(self, until, active: np.ndarray) -> None:
        """Advance the probes of the ``active`` rows (bool (n,)) to ``until`` [s] (a number or one per row).
        Raises nothing: a row whose simulation fails is :meth:`failed`, and :meth:`failure` says why."""

    @abstractmethod
    def failed(self, rows: np.ndarray) -> np.ndarray:
        """Which of ``rows`` (k,) failed in the last advance (bool (k,))."""

    @abstractmethod
    def failure(self, row: int) -> str | None:
        """Why row ``row``'s last advance failed (None when it went well)."""

    @abstractmethod
    def read(self, rows: np.ndarray, frames: np.ndarray, sites: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The probes of ``rows`` (k,) now: (k, N_READINGS) rows of :data:`READINGS` columns in row i's site
        frame ``frames[i]`` (rows: tangent1, tangent2, normal in the body frame) about ``sites[i]`` [m], and
        their chassis' elastic energy (k,) [J]."""

    @abstractmethod
    def time(self, rows: np.ndarray) -> np.ndarray:
        """The simulated time (k,) [s] of the probes ``rows`` (k,)."""

    @abstractmethod
    def metrics(self, row: int, samples: dict) -> LandingMetrics:
        """The landing metrics of row ``row``'s episode so far (:mod:`flexland_env.dynamics.metrics`);
        ``samples``: the env's samples of the episode (:meth:`Episodes.sample_arrays`), read when
        ``needs_samples``."""

    @abstractmethod
    def simulator(self, row: int) -> Simulator:
        """A simulator whose state is row ``row``'s probe now (for code that reads a Simulator)."""

    @classmethod
    @abstractmethod
    def stack(cls, backends: list["Backend"], threads: int | None = None) -> "Backend":
        """One backend whose row i is the probe of ``backends[i]`` (one-row backends of this class and one scene),
        its advance shared by ``threads`` threads (default: the CPU count, at most the rows); raises
        ``ConfigError`` when the model steps one probe at a time."""


class RigidBackend(Backend):
    """The rigid rung (``scene.probe.model: rigid``): the rows are the probes of one
    :class:`flexland_env.dynamics.steppers.landers.Landers`, advanced together in compiled code. Each
    row has a simulator of the scene (``simulators[i]``, of the first chassis material: a rigid body has no
    stiffness, so the material an episode draws does not change its motion), reset to each start of the
    row and written with the row's pose for :meth:`simulator`. The landing metrics read the env's samples
    and the events kept here."""

    needs_samples = True

    def __init__(self, simulators: list[Simulator], threads: int | None = None):
        self._simulators, self._sim = list(simulators), simulators[0]
        self.landers = Landers(self._sim.model, len(self._simulators), threads=threads)
        self.n, self.n_blocks, self.threads = self.landers.n, self._sim.probe.n_blocks, self.landers.threads
        self.dt, self.n_contact_points = self.landers.dt, self.landers.n_contact_points
        self._events: list[list] = [[] for _ in range(self.n)]  # each row's contact events since its reset

    @classmethod
    def from_scene(cls, scene_of: SceneOf, material) -> "RigidBackend":
        return cls([Simulator(scene_of(material))])

    @classmethod
    def stack(cls, backends: list[Backend], threads: int | None = None) -> "RigidBackend":
        return cls([sim for backend in backends for sim in backend._simulators], threads)

    def select(self, row: int, material) -> None:
        pass  # the rigid body is the same whatever the chassis material

    def reset(self, row: int, initial: InitialConfig) -> bool:
        sim = self._simulators[row]
        sim.reset_state(initial)
        touching = bool(sim.work.in_contact.any())
        self.landers.reset(row, initial)
        self._events[row] = []
        return touching

    def set_jets(self, rows: np.ndarray, forces: np.ndarray) -> None:
        self.landers.jet_force[rows] = forces

    def advance(self, until, active: np.ndarray) -> None:
        for events, new in zip(self._events, self.landers.advance(until, active=active)):
            events += new

    def failed(self, rows: np.ndarray) -> np.ndarray:
        return self.landers.failed(rows)

    def failure(self, row: int) -> str | None:
        error = self.landers.failure(row)
        return None if error is None else error.reason

    def read(self, rows: np.ndarray, frames: np.ndarray, sites: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`Backend.read` in one compiled call (:func:`flexland_env.dynamics.steppers.landers.read_landers`); the
        rigid body stores no elastic energy."""
        return self.landers.read(rows, frames, sites)[rows], np.zeros(len(rows))

    def time(self, rows: np.ndarray) -> np.ndarray:
        return self.landers.time[rows]

    def metrics(self, row: int, samples: dict) -> LandingMetrics:
        simulation = self._sim.scene.simulation
        return landing_metrics(self._events[row], samples, self.landers.mass, self._sim.effective_potential,
                               simulation.rest_speed, simulation.rest_duration)

    def simulator(self, row: int) -> Simulator:
        sim = self._simulators[row]
        self.landers.write_pose(row, sim)
        return sim


class FlexibleBackend(Backend):
    """The flexible chassis (``scene.probe.model: flexible``): one row, stepped by a
    :class:`flexland_env.dynamics.Simulator` of the row's chassis material (one simulator per
    material, built on first use and reused), which samples its run and keeps its events itself."""

    needs_samples = False
    n, threads = 1, 1

    def __init__(self, scene_of: SceneOf, material):
        self._scene_of = scene_of
        self._simulators: dict[str, Simulator] = {}
        self.select(0, material)
        self.n_blocks = self._sim.probe.n_blocks
        self._failure: str | None = None

    @classmethod
    def from_scene(cls, scene_of: SceneOf, material) -> "FlexibleBackend":
        return cls(scene_of, material)

    @property
    def dt(self) -> float | None:
        """The current simulator's step [s] (None for an adaptive integrator)."""
        return self._sim.dt

    @property
    def n_contact_points(self) -> int:
        return self._sim.probe.n_points

    def select(self, row: int, material) -> None:
        key = repr(material)
        if key not in self._simulators:
            self._simulators[key] = Simulator(self._scene_of(material))
        self._sim = self._simulators[key]

    def reset(self, row: int, initial: InitialConfig) -> bool:
        self._sim.reset_state(initial)
        self._failure = None
        return bool(self._sim.work.in_contact.any())

    def set_jets(self, rows: np.ndarray, forces: np.ndarray) -> None:
        self._sim.set_jets(forces[0])

    def advance(self, until, active: np.ndarray) -> None:
        if not active[0]:
            return
        self._failure = None
        try:
            self._sim.advance(float(np.broadcast_to(until, (1,))[0]))
        except SimulationError as error:
            self._failure = error.reason

    def failed(self, rows: np.ndarray) -> np.ndarray:
        return np.full(len(rows), self._failure is not None)

    def failure(self, row: int) -> str | None:
        return self._failure

    def read(self, rows: np.ndarray, frames: np.ndarray, sites: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return read_simulator(self._sim, frames[rows[0]], sites[rows[0]])

    def time(self, rows: np.ndarray) -> np.ndarray:
        return np.full(len(rows), self._sim.state.time)

    def metrics(self, row: int, samples: dict) -> LandingMetrics:
        return self._sim.metrics()

    def simulator(self, row: int) -> Simulator:
        return self._sim

    @classmethod
    def stack(cls, backends: list[Backend], threads: int | None = None) -> "Backend":
        raise ConfigError("scene.probe.model='flexible': the native vector env steps the rigid rung only; use "
                          "gym.make_vec(..., vectorization_mode='sync') for the flexible chassis")


#: the backend class of each ``scene.probe.model`` (:data:`flexland_env.config.ProbeConfig.MODELS`).
BACKENDS: dict[str, type[Backend]] = {"rigid": RigidBackend, "flexible": FlexibleBackend}


def make_backend(scene_of: SceneOf, material) -> Backend:
    """The one-row backend of ``scene_of(material)``'s probe model (:data:`BACKENDS`), on the scene of the
    chassis ``material`` (None: the scene's own); ``scene_of`` gives the scene of another material."""
    scene = scene_of(material)
    return BACKENDS[scene.probe.model].from_scene(scene_of, material)


def read_simulator(sim: Simulator, frame: np.ndarray, site: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:meth:`Backend.read` of the probe in ``sim``'s point state, in the site frame ``frame`` (3, 3) about
    ``site`` (3,) [m]: a (1, N_READINGS) row with the columns from "position" to "drift" (the rest 0), and the
    chassis' elastic energy (1,) [J] (membrane + bending)."""
    com, velocity = sim.centre_of_mass()
    spin = np.array([0.0, 0.0, sim.asteroid.spin_rate])
    rate = np.mean([rotation_matrix(q) @ w for q, w in zip(sim.state.block_attitude, sim.state.block_rate)],
                   axis=0) - spin
    ledger = sim.ledger()
    relative = frame @ (com - site)
    row = np.zeros((1, N_READINGS))
    for name, value in (("position", relative), ("velocity", frame @ velocity), ("up", frame @ sim.up_direction()),
                        ("rate", frame @ rate), ("height", -sim.asteroid.surface.query(com).depth[0]),
                        ("contact_fraction", np.mean(sim.work.in_contact > 0)), ("kinetic_energy", ledger.kinetic),
                        ("speed", np.linalg.norm(velocity)), ("drift", np.hypot(relative[0], relative[1]))):
        row[0, READINGS[name]] = value
    return row, np.array([ledger.membrane + ledger.bending])
