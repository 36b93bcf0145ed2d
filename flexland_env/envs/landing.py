"""``FlexProbeLanding-v0``: land the flexible probe with its jets and make it stay (one environment)."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from scipy.spatial.transform import Rotation

from ..config import ConfigError, InitialConfig, SceneConfig, load_scene
from .backends import READINGS, Backend, SimulationError, Simulator, make_backend
from .config import EnvConfig, load_env_config
from .episodes import OBSERVATION_HIGH, OBSERVATION_LOW, OBSERVATION_NAMES, Episodes, non_finite_names
from .step_kernels import RUNNING, SETTLED

__all__ = ["FlexProbeLanding", "OBSERVATION_NAMES"]

#: draws of the start before a reset gives up on finding one clear of the surface.
MAX_DRAWS = 100
#: how far [m] a given site (``reset(options={"site": ...})``) may lie off the surface.
SITE_TOLERANCE = 1e-3


class FlexProbeLanding(gym.Env):
    """
    ## Description

    A 2 m flexible probe (the silicone-rubber chassis of *A Numerical Research on a New Type of
    Asteroid Flexible Probe*, with three rigid steel mass blocks) is released half a metre above a
    landing site on a Bennu-like asteroid. In a gravity of about 8e-5 m/s^2 a touchdown at a few
    centimetres per second rebounds into a hop that lasts minutes, and the probe drifts away from
    its site or tumbles onto its back. The jets on the mass blocks can press the probe onto the
    surface, brake its sliding and keep it upright until it settles, with a limited propellant
    budget. The dynamics are :class:`flexland_env.dynamics.Simulator` (discrete shell, contact with
    friction, polyhedron gravity in the rotating frame); this class only turns actions into jet
    forces and the simulator's state into observations and rewards.

    Fidelity: by default the probe is the *rigid rung* (`scene.probe.model: rigid`): one rigid
    body touching the ground at the chassis rim and block footprints, stepped in compiled code
    (:class:`flexland_env.dynamics.steppers.landers.Landers`, flight steps up to 20 ms), some hundred
    times faster than the flexible chassis. It is a different task: from the same seeds the
    passive outcome agrees with the flexible chassis' in 3 of 6 episodes (docs/ENV.md). `overrides={"scene.probe.model": "flexible"}` steps the full shell
    model instead (a few steps per second); the elastic-energy observation is 0 on the rigid rung.
    The native vector form is :class:`flexland_env.envs.vector.FlexProbeLandingVector`.

    All vectors are in the **site frame**: the local surface frame of the target landing site,
    axes (tangent1, tangent2, normal) of the surface model at the site, origin at the site. The
    frame is fixed for the episode and rotates with the asteroid.

    ## Action Space

    `Box(-1, 1, (9,), float32)`: for each mass block b = 0, 1, 2, entries 3b .. 3b+2 are the
    throttles of the block's three pairs of opposed thrusters along tangent1, tangent2 and normal
    of the site frame; the jet force on block b is `max_thrust * a[3b:3b+3]` [N] (the probe's
    valve logic points the nozzles; attitude does not limit the direction). Values outside
    [-1, 1] are clipped; a non-finite value or a wrong shape raises `ValueError`.

    Thrust class: cold-gas thrusters cover about 4.5 mN to 10 N (University of Stuttgart,
    *Spacecraft Propulsion Systems*, lecture notes S.1, ch. 1, "main performance of cold gas
    systems"); the default `max_thrust` = 1 N per thruster lies in the middle of that class
    (0.025 m/s^2 for three on the 118 kg probe, some 300 times the local gravity). Budget: the default
    `total_impulse` = 333 N s is 0.5 kg of nitrogen at the specific impulse of 68 s that nitrogen
    reaches in vacuum (Wikipedia, "Cold gas thruster"): 0.5 kg x 68 s x 9.80665 m/s^2. Every step
    draws sum |F| x dt over the nine thrusters from it; when it runs out, that step's thrust is
    scaled to spend exactly what is left, and later steps have none. All nine at full throttle
    last 37 s.

    ## Observation Space

    `Box(float32)` of shape (17,), never NaN:

    | index | observation | unit | range |
    |-------|-------------|------|-------|
    | 0-2   | centre of mass relative to the site (tangent1, tangent2, normal) | m | [-1000, 1000] |
    | 3-5   | centre-of-mass velocity relative to the asteroid, site frame | m/s | [-10, 10] |
    | 6-8   | chassis up direction (its mean normal), site frame | - | [-1, 1] |
    | 9-11  | angular velocity relative to the asteroid (mean of the blocks), site frame | rad/s | [-10, 10] |
    | 12    | height of the centre of mass above the surface below it | m | [-1000, 1000] |
    | 13    | fraction of the probe's mass points in contact | - | [0, 1] |
    | 14    | elastic energy of the chassis (membrane + bending), the deformation measure | J | [0, 10000] |
    | 15    | propellant left, fraction of `total_impulse` | - | [0, 1] |
    | 16    | time left, fraction of `time_limit` | - | [0, 1] |

    Values beyond the ranges are clipped to them (a probe that gets there has escaped long before;
    the bounds are finite so that learning libraries can normalise).
    The names are in `OBSERVATION_NAMES`.

    ## Rewards

    Per step, with rho the horizontal distance [m] of the centre of mass from the site, v its
    speed [m/s], dt the control interval [s] and J the impulse spent in the step [N s]:

        r = R_settle 1[settled] - R_fail 1[escaped or overturned]
            - k_drift (rho_t - rho_{t-1}) - k_speed |v| dt - k_prop J

    Defaults (`reward` in the config): R_settle = 100, R_fail = 100, k_drift = 10 per m, k_speed = 1
    per m of travel at speed |v| over dt, k_prop = 0.05 per N s. The drift term sums over an episode
    to -k_drift (rho_end - rho_start): ending near the site is what pays. After each step
    `info["reward_terms"]` holds the five terms (keys `settle`, `failure`, `drift`, `speed`,
    `propellant`); they sum to the reward (the dict is empty after `reset`).

    ## Starting State

    The last half metre before touchdown, drawn from `reset` in the config
    (`configs/env_default.yaml`, all uniform): the chassis centre 0.2-0.6 m above the site and up
    to 1 m off it horizontally; descending at 0-0.1 m/s (a spring push-off from a hovering
    spacecraft: MASCOT left Hayabusa2 at about 5 cm/s) with up to 0.05 m/s sideways; the chassis
    normal tilted up to 10 deg from the site normal, any yaw; each component of the angular
    velocity within +-0.01 rad/s; the site anywhere within 30 deg of the scene's site (above the
    +z pole on the default scene); the chassis silicone rubber (1 MPa) or a 2 MPa rubber (the
    material matters to the flexible chassis only; `info["material"]` names it). Gravity
    is about 8e-5 m/s^2, so a probe touching down at a few cm/s rebounds (the regolith's
    restitution is 0.3) into a series of hops lasting minutes: without thrust it comes to rest,
    if at all, after several minutes. With `paper_case=True` every reset is the scene's own
    deterministic start: on the default scene the paper's case, [0, 0, 260] m at
    [0.1, 0.1, -0.5] m/s, chassis parallel to the equator, silicone rubber; the site is the surface
    point below the start. A drawn start with some point already touching the surface is drawn
    again.

    A given start: `reset(options={"start": initial, "site": site})` places the probe at `initial`
    (a `flexland_env.config.InitialConfig`: position [m], velocity [m/s] relative to the asteroid,
    attitude quaternion (w, x, y, z) and angular velocity [rad/s] relative to the asteroid, all in
    the body frame) with the site `site` (3,) [m, body frame], a point of the surface, instead of
    drawing; the chassis is the scene's own material. A start touching the surface, a site off the
    surface (by more than 1 mm) or another option key raises `ValueError` (landing campaigns start their
    policy-flown landings so, `flexland_env.campaign`). The vector env passes `options` to every
    sub-environment it resets.

    ## Episode Termination

    Terminated when the probe has
    1. *settled*: some point in contact and the centre of mass slower than the scene's
       `simulation.rest_speed` (env default 3 mm/s) for `simulation.rest_duration` (5 s) without a
       break (the landing metrics' rest test, `flexland_env.dynamics.metrics`) and upright;
    2. *overturned*: settled like that, but the chassis up direction points into the surface;
    3. *escaped*: no contact, moving away from the surface, and a kinetic energy relative to the
       asteroid above the escape energy at the site, E_esc = -M (U + U_cf) (gravitational plus
       centrifugal potential; `flexland_env.dynamics.metrics`); or the centre of mass more than
       `escape_altitude` (500 m) above the surface.

    Truncated at `time_limit` (300 s of simulated time), or when the simulator fails numerically
    (`SimulationError`, or a non-finite observation): `info["failure"]` then gives the reason and
    the observation is the last finite one. `info["outcome"]` is "settled", "overturned",
    "escaped", "time_limit" or "failure" at the end of an episode (None before), and
    `info["landing"]` the simulator's landing metrics (first contact, drift, rest time, ...);
    `info["is_success"]` (at the end of an episode only) is True when it settled, the key
    Stable-Baselines3's logger, `EvalCallback` and RL Zoo read a success rate from.

    ## Arguments

    ```python
    import gymnasium as gym
    import flexland_env  # registers FlexProbeLanding-v0

    env = gym.make("FlexProbeLanding-v0", render_mode="rgb_array", config=None,
                   overrides={"time_limit": 600.0, "scene.probe.edge_length": 0.1}, paper_case=False)
    ```

    * `render_mode`: None, "rgb_array" (a side view in the site frame: the chassis, the ground
      under and around it, the blocks, the points touching it, jet arrows; `flexland_env.envs.render`)
      or "human" (every reset and step streamed to a rerun viewer: the chassis, contacts, jets and the
      energy ledger; needs the `viz` extra).
    * `render_target`: where "human" streams: "spawn" (start a rerun viewer, the default; without a
      display it serves the stream instead), "serve" (serve over gRPC for `rerun --connect`), "memory",
      or a running viewer's `rerun+http://` address.
    * `config`: an env YAML (None: the defaults, written out in `configs/env_default.yaml`).
    * `overrides`: dotted fields of the env config set over it: `control_interval` [s],
      `time_limit` [s], `escape_altitude` [m], `thrusters.max_thrust` [N],
      `thrusters.total_impulse` [N s], `reward.*`, `reset.*`, `scene_file`, and `scene.<scene
      field>` for any field of the scene (e.g. `scene.asteroid.surface.model`).
    * `paper_case`: reset to the scene's own start instead of drawing (overrides the config).

    Unknown arguments raise `TypeError`; a bad config or scene raises
    `flexland_env.config.ConfigError` naming the field, at the call.

    ## Version History

    * v0: first version.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 2}

    def __init__(self, render_mode: str | None = None, config: str | Path | None = None,
                 overrides: dict | None = None, paper_case: bool | None = None, render_target: str = "spawn"):
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"render_mode={render_mode!r}: must be None or one of {self.metadata['render_modes']}")
        self.render_target, self._live = render_target, None
        if overrides is not None and not isinstance(overrides, dict):
            raise TypeError(f"overrides must be a dict of dotted config fields, got {type(overrides).__name__}")
        self.render_mode = render_mode
        self.config: EnvConfig = load_env_config(config, overrides)
        if paper_case is not None:
            self.config = dataclasses.replace(self.config, paper_case=paper_case)
        self.scene = load_scene(self.config.scene_file, self.config.scene_overrides())
        local = self.scene.asteroid.surface.model == "plane" or self.scene.asteroid.gravity.model == "uniform"
        if local and self.config.reset.site_angle > 0 and not self.config.paper_case:
            raise ConfigError(f"reset.site_angle={self.config.reset.site_angle!r}: must be 0 with a local surface "
                              f"or gravity rung ({self.scene.asteroid.surface.model} surface, "
                              f"{self.scene.asteroid.gravity.model} gravity), whose site is fixed")
        #: what steps the probe (:data:`flexland_env.envs.backends.BACKENDS`, by ``scene.probe.model``)
        self.backend: Backend = make_backend(self._scene_of,
                                             None if self.config.paper_case else self.config.reset.materials[0])
        self.n_blocks = self.backend.n_blocks
        self.action_space = spaces.Box(-1.0, 1.0, (3 * self.n_blocks,), np.float32)
        self.observation_space = spaces.Box(OBSERVATION_LOW, OBSERVATION_HIGH, dtype=np.float32)
        self.attach(self.backend, Episodes(self.config, self.scene.simulation.rest_speed,
                                           self.scene.simulation.rest_duration, 1, self.n_blocks), 0)

    def _scene_of(self, material) -> SceneConfig:
        """The env's scene with the chassis ``material`` (None: the scene's own)."""
        if material is None:
            return self.scene
        return load_scene(self.config.scene_file, {**self.config.scene_overrides(), "probe.material": material})

    def attach(self, backend: Backend, episodes: Episodes, row: int) -> None:
        """Step this env's probe as row ``row`` of ``backend`` and keep its episode in row ``row`` of ``episodes``
        (a vector env shares both among its sub-environments); the next step needs a reset."""
        self.backend, self._episodes = backend, episodes
        self.row, self._rows = int(row), np.array([row], dtype=np.int64)
        self._active = np.zeros(backend.n, dtype=np.bool_)  # the rows an advance moves: this env's
        self._active[self.row] = True
        episodes.running[self.row] = False

    @property
    def sim(self) -> Simulator:
        """A simulator whose state is the probe now (for the rigid rung, its pose written into the state)."""
        return self.backend.simulator(self.row)

    @property
    def impulse_left(self) -> float:
        """Propellant left [N s]."""
        return float(self._episodes.impulse_left[self.row])

    @property
    def jets(self) -> np.ndarray:
        """The jet forces (B, 3) [N] of the last step, site frame (zero after a reset)."""
        return self._episodes.jets_local[self.row].copy()

    def quantity(self, name: str):
        """The last observed value of a :data:`flexland_env.envs.backends.READINGS` column (site frame)."""
        return self._episodes.quantities[self.row, READINGS[name]]

    # ------------------------------------------------------------------ episode
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        backend = self.backend
        options = options or {}
        if options:
            initial, site = self._given_start(options)
            self._material = self.scene.probe.material
            backend.select(self.row, None)
            if backend.reset(self.row, initial):
                raise ValueError(f"options['start']: the probe touches the surface at {initial}")
        elif self.config.paper_case:
            self._material = self.scene.probe.material
            backend.select(self.row, None)
            site = backend.asteroid.site.copy()
            backend.reset(self.row, self.scene.initial)
        else:
            for _ in range(MAX_DRAWS):
                initial, site = self._draw_start()
                if not backend.reset(self.row, initial):
                    break
            else:
                raise ConfigError(f"reset: {MAX_DRAWS} draws in a row started the probe touching the surface; "
                                  f"raise reset.height ({self.config.reset.height}) or lower reset.tilt")
        surface = backend.asteroid.surface.query(site)
        frame = np.stack([surface.tangent1[0], surface.tangent2[0], surface.normal[0]])
        self._episodes.start(self.row, site, frame, backend.escape_energy(site), self._material)
        quantities, elastic = self._read()
        finite, values = self._episodes.observe(self._rows, quantities, elastic, backend.time(self._rows),
                                                np.zeros(1, np.bool_), samples=backend.needs_samples)
        if not finite[0]:
            raise SimulationError(0.0, f"non-finite observation at reset: {non_finite_names(values[0])}")
        if self.render_mode == "human":
            self.render()
        return self._episodes.observations[self.row].copy(), self._info(RUNNING, {}, 0.0)

    @property
    def site(self) -> np.ndarray:
        """The episode's landing site (3,) [m, body frame]."""
        return self._episodes.sites[self.row]

    @property
    def frame(self) -> np.ndarray:
        """The site frame of the episode (3, 3): rows tangent1, tangent2, normal of the site in the body frame
        (a site-frame vector = frame @ body-frame vector)."""
        return self._episodes.frames[self.row]

    @property
    def escape_energy(self) -> float:
        """The escape energy [J] at the episode's site (see Episode Termination)."""
        return float(self._episodes.escape_energy[self.row])

    def _given_start(self, options: dict) -> tuple[InitialConfig, np.ndarray]:
        """The start and site of ``reset(options={"start": ..., "site": ...})`` (see Starting State), checked."""
        if set(options) != {"start", "site"}:
            raise ValueError(f"options: got the keys {sorted(options)}; a given start takes exactly 'start' (an "
                             f"InitialConfig) and 'site' (a surface point [m], body frame)")
        initial, site = options["start"], np.asarray(options["site"], dtype=float)
        if not isinstance(initial, InitialConfig):
            raise ValueError(f"options['start'] must be an InitialConfig, got {type(initial).__name__}")
        if site.shape != (3,) or not np.all(np.isfinite(site)):
            raise ValueError(f"options['site'] must be a finite point (3,) [m], got {options['site']!r}")
        depth = float(self.backend.asteroid.surface.query(site).depth[0])
        if abs(depth) > SITE_TOLERANCE:
            raise ValueError(f"options['site']={site.tolist()} is {abs(depth):.3g} m off the surface (at most "
                             f"{SITE_TOLERANCE} m)")
        return initial, site.copy()

    def _draw_start(self) -> tuple[InitialConfig, np.ndarray]:
        """Draw the material, site and initial state from ``config.reset`` (see the docstring)."""
        r, rng = self.config.reset, self.np_random
        self._material = r.materials[int(rng.integers(len(r.materials)))]
        self.backend.select(self.row, self._material)
        asteroid = self.backend.asteroid
        site = asteroid.site.copy()
        if r.site_angle > 0:
            axis = site / np.linalg.norm(site)
            e1 = np.cross(axis, [1.0, 0.0, 0.0] if abs(axis[0]) < 0.9 else [0.0, 1.0, 0.0])
            e1 /= np.linalg.norm(e1)
            e2 = np.cross(axis, e1)
            cos_angle = rng.uniform(math.cos(math.radians(r.site_angle)), 1.0)
            azimuth = rng.uniform(0.0, 2.0 * math.pi)
            sin_angle = math.sqrt(max(0.0, 1.0 - cos_angle * cos_angle))
            direction = cos_angle * axis + sin_angle * (math.cos(azimuth) * e1 + math.sin(azimuth) * e2)
            site = asteroid.surface.query(direction * np.linalg.norm(site)).foot[0]
        q = asteroid.surface.query(site)
        t1, t2, n = q.tangent1[0], q.tangent2[0], q.normal[0]

        def in_disk(radius):  # uniform over a disk of ``radius`` in the tangent plane
            rho, angle = radius * math.sqrt(rng.uniform()), rng.uniform(0.0, 2.0 * math.pi)
            return rho * (math.cos(angle) * t1 + math.sin(angle) * t2)

        position = site + rng.uniform(*r.height) * n + in_disk(r.lateral_offset)
        velocity = -rng.uniform(*r.descent_speed) * n + in_disk(r.lateral_speed)
        tilt = math.radians(r.tilt) * rng.uniform()
        tilt_axis, yaw = rng.uniform(0.0, 2.0 * math.pi, 2)
        local = (Rotation.from_rotvec(tilt * np.array([math.cos(tilt_axis), math.sin(tilt_axis), 0.0]))
                 * Rotation.from_rotvec([0.0, 0.0, yaw]))
        to_body = Rotation.from_matrix(np.column_stack([t1, t2, n]))  # site frame -> body frame
        x, y, z, w = (to_body * local).as_quat()
        spin = rng.uniform(-r.spin, r.spin, 3) @ np.stack([t1, t2, n])
        initial = InitialConfig(position=tuple(map(float, position)), velocity=tuple(map(float, velocity)),
                                attitude=tuple(map(float, np.array([w, x, y, z]) / math.hypot(w, x, y, z))),
                                angular_velocity=tuple(map(float, spin)))
        return initial, site

    def step(self, action):
        if not self._episodes.running[self.row]:
            raise RuntimeError("call reset() before step()")
        action = np.asarray(action)
        if action.shape != self.action_space.shape:
            raise ValueError(f"action must have shape {self.action_space.shape} (a 3-D throttle per block), "
                             f"got shape {action.shape}")
        if not np.all(np.isfinite(action)):
            raise ValueError(f"action must be finite, got {action.tolist()}")
        force, impulse = self._episodes.throttle(self._rows, action[None])
        self.backend.set_jets(self._rows, force)
        self.backend.advance(float(self._episodes.until(self._rows)[0]), self._active)
        result = self._finish(impulse, self.backend.failure(self.row))
        if self.render_mode == "human":
            self.render()
        return result

    def _finish(self, impulse: np.ndarray, failure: str | None):
        """Observation, reward, ends and info of the step just simulated (``impulse`` (1,) [N s] its spending,
        ``failure``: why the simulation failed, or None)."""
        failed = np.array([failure is not None])
        quantities, elastic = self._read() if failure is None else (self._episodes.quantities[self._rows],
                                                                     self._episodes.elastic[self._rows])
        step = self._episodes.finish(self._rows, quantities, elastic, impulse, failed, self.backend.time(self._rows),
                                     lambda i: self.metrics().overturned, samples=self.backend.needs_samples)
        if 0 in step["non_finite"]:
            failure = f"non-finite observation: {step['non_finite'][0]}"
        terminated, truncated = bool(step["terminated"][0]), bool(step["truncated"][0])
        info = self._info(int(step["outcome"][0]), {k: float(v[0]) for k, v in step["terms"].items()},
                          float(impulse[0]))
        if failure is not None:
            info["failure"] = failure
        return step["observation"][0].copy(), float(step["reward"][0]), terminated, truncated, info

    def _time(self) -> float:
        return float(self.backend.time(self._rows)[0])

    def metrics(self):
        """The landing metrics of the episode so far (:mod:`flexland_env.dynamics.metrics`; ``info["landing"]``
        holds them at the episode's end)."""
        return self.backend.metrics(self.row, self._episodes.sample_arrays(self.row))

    # ------------------------------------------------------------------ reading
    def _read(self) -> tuple[np.ndarray, np.ndarray]:
        """The probe's quantities now, a (1, N_READINGS) row of :data:`READINGS` columns in the site frame,
        and its chassis' elastic energy (1,) [J] (0 on the rigid rung): :meth:`Backend.read`."""
        return self.backend.read(self._rows, self._episodes.frames, self._episodes.sites)

    def _info(self, outcome: int, terms: dict, impulse: float) -> dict:
        """The step's (or reset's) info: the entries of :meth:`Episodes.infos` (``outcome``: its code), the reward
        terms, and the landing metrics when the episode ends."""
        arrays = self._episodes.infos(self._rows, np.array([self._time()]), np.array([outcome]), np.array([impulse]),
                                      terms)
        info = {key: value if isinstance(value, dict) else value[0] if value.dtype == object else value[0].item()
                for key, value in arrays.items()}
        if outcome != RUNNING:
            info["landing"] = self.metrics().as_dict()
            info["is_success"] = outcome == SETTLED
        return info

    def render(self):
        """``rgb_array``: the side view of :mod:`flexland_env.envs.render` ((400, 600, 3) uint8); ``human``: the
        state streamed to a rerun viewer (:class:`flexland_env.recording.live.LiveView`, at ``render_target``),
        which ``reset`` and ``step`` do themselves; otherwise None."""
        if self.render_mode == "human":
            if self._live is None:
                from ..recording.live import LiveView

                self._live = LiveView(self.render_target)
            self._live.show(self)
            return None
        if self.render_mode != "rgb_array":
            return None
        from .render import draw_side_view

        return draw_side_view(self.sim, self.site, self.frame, self.jets)

    def close(self):
        if self._live is not None:
            self._live.close()
            self._live = None
        super().close()
