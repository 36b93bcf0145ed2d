"""The episodes of N ``FlexProbeLanding`` environments as arrays, and one step's logic over rows of them.

A single environment is row 0 of an :class:`Episodes` of one; the native vector env
(:mod:`flexland_env.envs.vector`) keeps one :class:`Episodes` for all its sub-environments and
runs :meth:`Episodes.throttle` and :meth:`Episodes.finish` once per step over every stepping row,
so that nothing of a step is a loop over Python environments. What is per environment and rare
(drawing a start, the landing metrics when an episode ends) stays with the environment object.

The quantities a step is judged by come in as rows of :data:`flexland_env.dynamics.lander.READINGS`
columns (what :func:`flexland_env.dynamics.lander.read_landers` writes for the rigid rung; the
flexible chassis fills the first 17 columns from its simulator) plus the chassis' elastic energy.
"""

from __future__ import annotations

import math

import numpy as np

from ..dynamics.lander import N_READINGS, READINGS
from .config import EnvConfig
from .reward import reward_sum, reward_terms

#: the observation's bounds (the table in the FlexProbeLanding docstring); values beyond are clipped to them.
OBSERVATION_HIGH = np.array([1e3] * 3 + [10.0] * 3 + [1.0] * 3 + [10.0] * 3 + [1e3, 1.0, 1e4, 1.0, 1.0],
                            dtype=np.float32)
OBSERVATION_LOW = np.array([-1e3] * 3 + [-10.0] * 3 + [-1.0] * 3 + [-10.0] * 3 + [-1e3, 0.0, 0.0, 0.0, 0.0],
                           dtype=np.float32)
#: the observation's entries, in order (the table in the FlexProbeLanding docstring).
OBSERVATION_NAMES = (
    "x", "y", "z", "vx", "vy", "vz", "up_x", "up_y", "up_z", "rate_x", "rate_y", "rate_z",
    "height", "contact_fraction", "elastic_energy", "propellant_left", "time_left",
)
#: how an episode ended (``Episodes.finish``'s codes) and the names ``info["outcome"]`` gives them.
RUNNING, SETTLED, OVERTURNED, ESCAPED, TIME_LIMIT, FAILURE = range(6)
OUTCOMES = np.array([None, "settled", "overturned", "escaped", "time_limit", "failure"], dtype=object)
#: the columns of a sample the landing metrics read (:func:`flexland_env.dynamics.metrics.landing_metrics`).
SAMPLE_COLUMNS = {"time": 0, "com": slice(1, 4), "com_speed": 4, "contacts": 5, "contact_point": slice(6, 9),
                  "up_dot_normal": 9}
N_SAMPLE = 10
#: the info entries read off the quantities: info key -> READINGS column.
INFO_QUANTITIES = {"drift_from_site": "drift", "speed": "speed", "height": "height",
                   "kinetic_energy": "kinetic_energy", "contact_fraction": "contact_fraction"}


class Episodes:
    """N episodes of one env configuration (see the module docstring).

    Per row i: the propellant left [N s], the steps taken, when the probe last came to rest [s]
    (NaN when not resting), the escape energy of its site [J], the site frame (rows: tangent1,
    tangent2, normal in the body frame), the jets of the last step [N, site frame], the last
    quantities and observation, the chassis material's name, and the samples of the episode for
    its landing metrics (``capacity`` of them: one per step and the start).
    """

    def __init__(self, config: EnvConfig, rest_speed: float, rest_duration: float, n: int, n_blocks: int):
        self.config, self.rest_speed, self.rest_duration, self.n = config, rest_speed, rest_duration, n
        self.impulse_left = np.zeros(n)
        self.steps = np.zeros(n, dtype=np.int64)
        self.rest_since = np.full(n, np.nan)
        self.escape_energy = np.zeros(n)
        self.frames = np.tile(np.eye(3), (n, 1, 1))
        self.jets_local = np.zeros((n, n_blocks, 3))
        self.quantities = np.zeros((n, N_READINGS))
        self.elastic = np.zeros(n)
        self.observations = np.zeros((n, len(OBSERVATION_NAMES)), dtype=np.float32)
        self.material = np.full(n, None, dtype=object)
        capacity = int(math.ceil(config.time_limit / config.control_interval - 1e-9)) + 1
        self.samples = np.zeros((n, capacity, N_SAMPLE))
        self.n_samples = np.zeros(n, dtype=np.int64)

    def start(self, i: int, frame: np.ndarray, escape_energy: float, material) -> None:
        """Begin episode ``i`` at a site of local ``frame`` with a full tank (its first quantities follow
        from :meth:`observe`)."""
        self.impulse_left[i] = self.config.thrusters.total_impulse
        self.steps[i] = 0
        self.rest_since[i] = np.nan
        self.escape_energy[i] = escape_energy
        self.frames[i] = frame
        self.jets_local[i] = 0.0
        self.material[i] = str(material)
        self.n_samples[i] = 0

    def until(self, rows: np.ndarray) -> np.ndarray:
        """The simulated time [s] the rows' current steps end at."""
        return self.steps[rows] * self.config.control_interval

    # ------------------------------------------------------------------ a step
    def throttle(self, rows: np.ndarray, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Turn the rows' ``actions`` (k, 3B) into jet forces, draw their impulse from the tank and count the step.

        Returns the forces (k, B, 3) [N] in the body frame and the impulses (k,) [N s]. Throttles
        are clipped to [-1, 1]; a step that would overdraw the tank is scaled to spend what is left.
        """
        cfg = self.config
        dt = cfg.control_interval
        throttle = np.clip(actions.astype(np.float64), -1.0, 1.0)
        force = throttle * cfg.thrusters.max_thrust
        impulse = np.abs(force).sum(axis=1) * dt
        left = self.impulse_left[rows]
        over = impulse > left
        if over.any():
            force[over] *= (left[over] / impulse[over])[:, None]
            impulse[over] = left[over]
        self.impulse_left[rows] = left - impulse
        local = force.reshape(len(rows), self.jets_local.shape[1], 3)
        self.jets_local[rows] = local
        self.steps[rows] += 1
        return np.matmul(local, self.frames[rows]), impulse

    def observe(self, rows: np.ndarray, quantities: np.ndarray, elastic: np.ndarray,
                times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The rows' observations (k, 17) from their ``quantities`` (k, N_READINGS), ``elastic`` energies (k,)
        [J] at ``times`` (k,) [s], and which rows are finite (k,); the observations are clipped to their
        bounds (the values of a non-finite row are meaningless)."""
        cfg = self.config
        total = cfg.thrusters.total_impulse
        values = np.empty((len(rows), len(OBSERVATION_NAMES)))
        values[:, :14] = quantities[:, :14]
        values[:, 14] = elastic
        values[:, 15] = self.impulse_left[rows] / total if total > 0 else 0.0
        values[:, 16] = np.maximum(0.0, 1.0 - times / cfg.time_limit)
        finite = np.isfinite(values).all(axis=1)
        return np.clip(values.astype(np.float32), OBSERVATION_LOW, OBSERVATION_HIGH), finite

    def record(self, rows: np.ndarray, quantities: np.ndarray, elastic: np.ndarray, times: np.ndarray,
               observations: np.ndarray, samples: bool) -> None:
        """Keep the rows' new quantities and observations, and (``samples``: the rigid rung) their samples."""
        self.quantities[rows] = quantities
        self.elastic[rows] = elastic
        self.observations[rows] = observations
        if samples:
            at = self.n_samples[rows]
            sample = self.samples[rows, at]
            sample[:, SAMPLE_COLUMNS["time"]] = times
            sample[:, SAMPLE_COLUMNS["com"]] = quantities[:, READINGS["com"]]
            sample[:, SAMPLE_COLUMNS["com_speed"]] = quantities[:, READINGS["speed"]]
            sample[:, SAMPLE_COLUMNS["contacts"]] = quantities[:, READINGS["contacts"]]
            sample[:, SAMPLE_COLUMNS["contact_point"]] = quantities[:, READINGS["contact_point"]]
            sample[:, SAMPLE_COLUMNS["up_dot_normal"]] = quantities[:, READINGS["up_dot_normal"]]
            self.samples[rows, at] = sample
            self.n_samples[rows] = at + 1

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
        well), the names of its non-finite entries.
        """
        cfg = self.config
        observations, finite = self.observe(rows, quantities, elastic, times)
        failure = failed | ~finite
        ok = ~failure
        kept = rows[ok]
        before = self.quantities[rows, READINGS["drift"]]
        self.record(kept, quantities[ok], elastic[ok], times[ok], observations[ok], samples)
        q = self.quantities[rows]
        # the rest test: resting now, and since an earlier step for rest_duration
        speed, contact = q[:, READINGS["speed"]], q[:, READINGS["contact_fraction"]]
        resting = ok & (contact > 0) & (speed < self.rest_speed)
        since = self.rest_since[rows]
        at_rest = resting & ~np.isnan(since) & (times - since >= self.rest_duration - 1e-9)
        self.rest_since[rows] = np.where(resting, np.where(np.isnan(since), times, since), np.nan)
        outcome = np.full(len(rows), RUNNING, dtype=np.int64)
        for j in np.flatnonzero(at_rest):
            outcome[j] = OVERTURNED if overturned(int(rows[j])) else SETTLED
        leaving = (contact == 0) & (q[:, READINGS["velocity"]][:, 2] > 0)
        escaped = ok & ~at_rest & ((leaving & (q[:, READINGS["kinetic_energy"]] > self.escape_energy[rows]))
                                   | (q[:, READINGS["height"]] > cfg.escape_altitude))
        outcome[escaped] = ESCAPED
        terminated = outcome != RUNNING
        truncated = ~terminated & (times >= cfg.time_limit - 1e-9)
        outcome[truncated] = TIME_LIMIT
        outcome[failure] = FAILURE
        truncated |= failure
        # a failed step is paid its propellant only
        terms = reward_terms(cfg.reward, settled=outcome == SETTLED, failed=(outcome == ESCAPED) | (outcome == OVERTURNED),
                             drift_before=np.where(failure, 0.0, before),
                             drift_after=np.where(failure, 0.0, q[:, READINGS["drift"]]),
                             speed=np.where(failure, 0.0, speed), interval=cfg.control_interval, impulse=impulse)
        non_finite = {}
        for j in np.flatnonzero(~finite & ~failed):
            values = np.concatenate([quantities[j, :14], [elastic[j]]])
            non_finite[j] = [name for name, v in zip(OBSERVATION_NAMES, values) if not math.isfinite(v)]
        return {"observation": self.observations[rows], "reward": reward_sum(terms), "terms": terms,
                "terminated": terminated, "truncated": truncated, "outcome": outcome, "non_finite": non_finite}

    def infos(self, rows: np.ndarray, times: np.ndarray, outcome: np.ndarray, impulse: np.ndarray, terms) -> dict:
        """The info entries every step and reset gives, as arrays over ``rows`` (at ``times`` [s], outcome codes,
        impulses [N s]), in their order of ``info``, with ``terms`` as ``reward_terms``; ``landing`` and
        ``failure`` are the caller's."""
        q = self.quantities[rows]
        info = {"time": times, "outcome": OUTCOMES[outcome], "reward_terms": terms, "impulse_spent": impulse,
                "propellant_left": self.impulse_left[rows].copy()}
        for key, column in INFO_QUANTITIES.items():
            info[key] = q[:, READINGS[column]]
        info["escape_energy"] = self.escape_energy[rows].copy()
        info["material"] = self.material[rows]
        return info
