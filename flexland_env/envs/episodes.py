"""The episodes of N ``FlexProbeLanding`` environments as arrays, and one step's logic over rows of them.

A single environment is row 0 of an :class:`Episodes` of one; the native vector env
(:mod:`flexland_env.envs.vector`) keeps one :class:`Episodes` for all its sub-environments and
runs :meth:`Episodes.throttle` and :meth:`Episodes.finish` once per step over every stepping row,
so that nothing of a step is a loop over Python environments. What is per environment and rare
(drawing a start, the landing metrics when an episode ends) stays with the environment object.

The quantities a step is judged by come in as rows of :data:`flexland_env.envs.backends.READINGS`
columns (what the env's backend reads, :meth:`flexland_env.envs.backends.Backend.read`) plus the
chassis' elastic energy.
"""

from __future__ import annotations

import math

import numpy as np

from .backends import N_READINGS, READINGS
from .config import EnvConfig
from .reward import reward_sum, reward_terms
from .step_kernels import (AT_REST, ESCAPED, OVERTURNED, SETTLED, TIME_LIMIT, KeptRows, ObservationBounds, judge_rows,
                           observe_rows, throttle_rows)

#: the observation's bounds (the table in the FlexProbeLanding docstring); values beyond are clipped to them.
OBSERVATION_HIGH = np.array([1e3] * 3 + [10.0] * 3 + [1.0] * 3 + [10.0] * 3 + [1e3, 1.0, 1e4, 1.0, 1.0],
                            dtype=np.float32)
OBSERVATION_LOW = np.array([-1e3] * 3 + [-10.0] * 3 + [-1.0] * 3 + [-10.0] * 3 + [-1e3, 0.0, 0.0, 0.0, 0.0],
                           dtype=np.float32)
#: both bounds, as the observation kernel takes them.
OBSERVATION_BOUNDS = ObservationBounds(OBSERVATION_LOW, OBSERVATION_HIGH)
#: the observation's entries, in order (the table in the FlexProbeLanding docstring).
OBSERVATION_NAMES = (
    "x", "y", "z", "vx", "vy", "vz", "up_x", "up_y", "up_z", "rate_x", "rate_y", "rate_z",
    "height", "contact_fraction", "elastic_energy", "propellant_left", "time_left",
)
#: the names ``info["outcome"]`` gives the outcome codes of :mod:`flexland_env.envs.step_kernels`.
OUTCOMES = np.array([None, "settled", "overturned", "escaped", "time_limit", "failure"], dtype=object)
#: the columns of a sample the landing metrics read (:func:`flexland_env.dynamics.metrics.landing_metrics`).
SAMPLE_COLUMNS = {"time": 0, "com": slice(1, 4), "com_speed": 4, "contacts": 5, "contact_point": slice(6, 9),
                  "up_dot_normal": 9}
N_SAMPLE = 10
#: the READINGS columns a sample's columns after "time" are copied from, in order.
SAMPLE_SOURCES = np.concatenate([np.arange(READINGS[name].start, READINGS[name].stop) if isinstance(READINGS[name], slice)
                                 else [READINGS[name]] for name in ("com", "speed", "contacts", "contact_point",
                                                                    "up_dot_normal")])
#: room for this many samples per episode at first (the buffer doubles when an episode needs more).
SAMPLES_AT_FIRST = 1024


def non_finite_names(values: np.ndarray) -> list[str]:
    """The names of the non-finite entries of one raw (float64) observation."""
    return [name for name, v in zip(OBSERVATION_NAMES, values) if not math.isfinite(v)]


class Episodes:
    """N episodes of one env configuration (see the module docstring).

    Per row i: whether its episode is running (from :meth:`start` to the step that ends it), the
    propellant left [N s], the steps taken, when the probe last came to rest [s]
    (NaN when not resting), the site [m] and its escape energy [J], the site frame (rows: tangent1,
    tangent2, normal in the body frame), the jets of the last step [N, site frame], the last
    quantities and observation, the chassis material's name, and the samples of the episode for
    its landing metrics (one per step and the start; room for ``SAMPLES_AT_FIRST`` or the time limit's
    steps at first, doubled when it runs out).
    """

    def __init__(self, config: EnvConfig, rest_speed: float, rest_duration: float, n: int, n_blocks: int):
        self.config, self.rest_speed, self.rest_duration, self.n = config, rest_speed, rest_duration, n
        self.running = np.zeros(n, dtype=np.bool_)
        self.impulse_left = np.zeros(n)
        self.steps = np.zeros(n, dtype=np.int64)
        self.rest_since = np.full(n, np.nan)
        self.escape_energy = np.zeros(n)
        self.frames = np.tile(np.eye(3), (n, 1, 1))
        self.sites = np.zeros((n, 3))
        self.jets_local = np.zeros((n, n_blocks, 3))
        self.quantities = np.zeros((n, N_READINGS))
        self.elastic = np.zeros(n)
        self.observations = np.zeros((n, len(OBSERVATION_NAMES)), dtype=np.float32)
        self.material = np.full(n, None, dtype=object)
        capacity = min(int(math.ceil(config.time_limit / config.control_interval - 1e-9)) + 1, SAMPLES_AT_FIRST)
        self.samples = np.zeros((n, capacity, N_SAMPLE))
        self.n_samples = np.zeros(n, dtype=np.int64)

    def start(self, i: int, site: np.ndarray, frame: np.ndarray, escape_energy: float, material) -> None:
        """Begin episode ``i`` at ``site`` [m, body frame] of local ``frame`` with a full tank (its first
        quantities follow from :meth:`observe`)."""
        self.running[i] = True
        self.impulse_left[i] = self.config.thrusters.total_impulse
        self.steps[i] = 0
        self.rest_since[i] = np.nan
        self.escape_energy[i] = escape_energy
        self.sites[i] = site
        self.frames[i] = frame
        self.jets_local[i] = 0.0
        self.material[i] = str(material)
        self.n_samples[i] = 0

    def until(self, rows: np.ndarray) -> np.ndarray:
        """The simulated time [s] the rows' current steps end at."""
        return self.steps[rows] * self.config.control_interval

    # ------------------------------------------------------------------ a step
    def throttle(self, rows: np.ndarray, actions) -> tuple[np.ndarray, np.ndarray]:
        """Turn the rows' ``actions`` (k, 3B) into jet forces, draw their impulse from the tank and count the step.

        Returns the forces (k, B, 3) [N] in the body frame and the impulses (k,) [N s]. Throttles
        are clipped to [-1, 1]; a step that would overdraw the tank is scaled to spend what is left
        (:func:`flexland_env.envs.step_kernels.throttle_rows`).
        """
        k, n_blocks = len(rows), self.jets_local.shape[1]
        actions = np.ascontiguousarray(actions, dtype=np.float64)
        if actions.shape != (k, 3 * n_blocks):
            raise ValueError(f"throttles must have shape ({k}, {3 * n_blocks}), got {actions.shape}")
        force, impulse = np.empty((k, n_blocks, 3)), np.empty(k)
        throttle_rows(rows, actions, self.config.thrusters.max_thrust, self.config.control_interval, self.impulse_left,
                      self.frames, self.jets_local, self.steps, force, impulse)
        return force, impulse

    def observe(self, rows: np.ndarray, quantities: np.ndarray, elastic: np.ndarray, times: np.ndarray,
                failed: np.ndarray, samples: bool) -> tuple[np.ndarray, np.ndarray]:
        """Observe the rows from their ``quantities`` (k, N_READINGS) and ``elastic`` energies (k,) [J] at ``times``
        (k,) [s], keeping observation, quantities and (``samples``: the rigid rung) a sample of each row that is
        finite and whose simulation did not fail (``failed`` (k,)); returns which rows were finite and their raw
        observations (k, 17) in float64 (:func:`flexland_env.envs.step_kernels.observe_rows`)."""
        k = len(rows)
        finite, values = np.empty(k, dtype=np.bool_), np.empty((k, len(OBSERVATION_NAMES)))
        if samples and k and self.n_samples[rows].max() >= self.samples.shape[1]:
            self.samples = np.concatenate([self.samples, np.zeros_like(self.samples)], axis=1)
        table = KeptRows(self.observations, self.quantities, self.elastic, self.samples, self.n_samples)
        observe_rows(rows, quantities, elastic, times, failed, self.impulse_left, self.config.thrusters.total_impulse,
                     self.config.time_limit, OBSERVATION_BOUNDS, table, SAMPLE_SOURCES, samples, values, finite)
        return finite, values

    def sample_arrays(self, i: int) -> dict:
        """Episode ``i``'s samples as the dict of arrays the landing metrics read."""
        taken = self.samples[i, :self.n_samples[i]]
        out = {name: taken[:, column] for name, column in SAMPLE_COLUMNS.items()}
        out["contacts"] = out["contacts"].astype(np.int64)
        return out

    def finish(self, rows: np.ndarray, quantities: np.ndarray, elastic: np.ndarray, impulse: np.ndarray,
               failed: np.ndarray, times: np.ndarray, overturned, samples: bool) -> dict:
        """Judge the step just simulated for each row: observation, reward and its terms, ends.

        ``quantities`` (k, N_READINGS) and ``elastic`` (k,) [J] are the rows' state after the step,
        ``impulse`` (k,) [N s] what it spent, ``failed`` (k,) which rows' simulation failed (their
        quantities are ignored), ``times`` (k,) [s] the simulated time; ``overturned(i)`` tells
        whether probe i, come to rest, lies on its back (the landing metrics; called only then).
        Returns a dict over the rows: ``observation``, ``reward``, ``terms`` (a dict of arrays,
        :data:`flexland_env.envs.reward.TERMS`), ``terminated``, ``truncated``, ``outcome`` (codes) and
        ``non_finite``: for each row j whose observation was not finite (the simulation having gone
        well), the names of its non-finite entries. The rows whose episode ended stop ``running``.
        """
        cfg = self.config
        before = self.quantities[rows, READINGS["drift"]]
        finite, values = self.observe(rows, quantities, elastic, times, failed, samples)
        ok = finite & ~failed
        k = len(rows)
        outcome, drift, speed = np.empty(k, dtype=np.int64), np.empty(k), np.empty(k)
        judge_rows(rows, times, ok, self.quantities, self.rest_since, self.rest_speed, self.rest_duration,
                   self.escape_energy, cfg.escape_altitude, cfg.time_limit, outcome, drift, speed)
        for j in np.flatnonzero(outcome == AT_REST):
            outcome[j] = OVERTURNED if overturned(int(rows[j])) else SETTLED
        terms = reward_terms(cfg.reward, settled=outcome == SETTLED, failed=(outcome == ESCAPED) | (outcome == OVERTURNED),
                             drift_before=np.where(ok, before, 0.0), drift_after=drift, speed=speed,
                             interval=cfg.control_interval, impulse=impulse)
        non_finite = {}
        if not finite.all():
            non_finite = {j: non_finite_names(values[j]) for j in np.flatnonzero(~finite & ~failed)}
        terminated, truncated = (outcome >= SETTLED) & (outcome <= ESCAPED), outcome >= TIME_LIMIT
        self.running[rows[terminated | truncated]] = False
        return {"observation": self.observations[rows], "reward": reward_sum(terms), "terms": terms,
                "terminated": terminated, "truncated": truncated, "outcome": outcome, "non_finite": non_finite}

    def infos(self, rows: np.ndarray, times: np.ndarray, outcome: np.ndarray, impulse: np.ndarray, terms) -> dict:
        """The info entries every step and reset gives, as arrays over ``rows`` (at ``times`` [s], outcome codes,
        impulses [N s]), in their order of ``info``, with ``terms`` as ``reward_terms``; ``landing`` and
        ``failure`` are the caller's."""
        q = self.quantities[rows]
        return {"time": times, "outcome": OUTCOMES[outcome], "reward_terms": terms, "impulse_spent": impulse,
                "propellant_left": self.impulse_left[rows].copy(), "drift_from_site": q[:, READINGS["drift"]],
                "speed": q[:, READINGS["speed"]], "height": q[:, READINGS["height"]],
                "kinetic_energy": q[:, READINGS["kinetic_energy"]], "escape_energy": self.escape_energy[rows].copy(),
                "contact_fraction": q[:, READINGS["contact_fraction"]], "material": self.material[rows]}
