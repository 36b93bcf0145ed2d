"""Compiled kernels of an env step's judgement over rows of :class:`flexland_env.envs.episodes.Episodes`.

Row j of the inputs belongs to environment ``rows[j]``; quantities are rows of
:data:`flexland_env.envs.backends.READINGS` columns (site frame, SI units). One call serves a
single environment (one row) and a vector env (all its stepping rows) alike.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from .backends import READINGS

#: outcome codes (``info["outcome"]``: :data:`flexland_env.envs.episodes.OUTCOMES`); ``AT_REST`` is the
#: judgement's own: come to rest, upright or not is for the landing metrics to say.
RUNNING, SETTLED, OVERTURNED, ESCAPED, TIME_LIMIT, FAILURE, AT_REST = range(7)
_SPEED, _CONTACT, _HEIGHT = READINGS["speed"], READINGS["contact_fraction"], READINGS["height"]
_KINETIC, _DRIFT, _NORMAL_VELOCITY = READINGS["kinetic_energy"], READINGS["drift"], READINGS["velocity"].start + 2
#: the observation's entries taken as they are from the quantities (position .. contact fraction)
_OBSERVED = READINGS["contact_fraction"] + 1


class ObservationBounds(NamedTuple):
    """The observation space's bounds (17,) float32, each observation clipped to them."""

    low: np.ndarray
    high: np.ndarray


class KeptRows(NamedTuple):
    """What the episodes table keeps of each row's last observation (rows i of the table): ``observations``
    (N, 17) float32, ``quantities`` (N, N_READINGS) and ``elastic`` (N,) [J] of its probe, and its samples
    ``samples`` (N, capacity, columns) with their count ``n_samples`` (N,)."""

    observations: np.ndarray
    quantities: np.ndarray
    elastic: np.ndarray
    samples: np.ndarray
    n_samples: np.ndarray


@njit(cache=True)
def observe_rows(rows, quantities, elastic, times, failed, impulse_left, total_impulse, time_limit, bounds,
                 table, sources, record_samples, values, finite):
    """Observe each row's probe and keep what a later step needs.

    The observation of row j (the FlexProbeLanding table): the quantities' first entries, the
    elastic energy [J], the propellant left (a fraction of ``total_impulse`` [N s]) and the time
    left (a fraction of ``time_limit`` [s]), written to ``values[j]`` (float64), then cast to float32 and
    clipped to ``bounds`` (:class:`ObservationBounds`).
    ``finite[j]`` says whether all were finite; for the rows that were and whose simulation did not
    fail (``failed[j]``), the observation goes to ``table.observations[i]``, the quantities and elastic
    energy to ``table.quantities[i]`` and ``table.elastic[i]`` and, with ``record_samples``, a sample (time,
    then the quantities' columns ``sources``) is appended to ``table.samples[i]`` (``table.n_samples[i]``
    counts them; ``table`` a :class:`KeptRows`).
    """
    low, high = bounds.low, bounds.high
    observations, kept, kept_elastic, samples, n_samples = (table.observations, table.quantities, table.elastic,
                                                            table.samples, table.n_samples)
    for j in range(rows.shape[0]):
        i = rows[j]
        row = values[j]
        for c in range(_OBSERVED):
            row[c] = quantities[j, c]
        row[_OBSERVED] = elastic[j]
        row[_OBSERVED + 1] = impulse_left[i] / total_impulse if total_impulse > 0 else 0.0
        row[_OBSERVED + 2] = max(0.0, 1.0 - times[j] / time_limit)
        good = True
        for c in range(row.shape[0]):
            good &= math.isfinite(row[c])
        finite[j] = good
        if failed[j] or not good:
            continue
        for c in range(row.shape[0]):
            observations[i, c] = min(max(np.float32(row[c]), low[c]), high[c])
        kept[i, :] = quantities[j]
        kept_elastic[i] = elastic[j]
        if record_samples:
            at = n_samples[i]
            samples[i, at, 0] = times[j]
            for c in range(sources.shape[0]):
                samples[i, at, 1 + c] = quantities[j, sources[c]]
            n_samples[i] = at + 1


@njit(cache=True)
def judge_rows(rows, times, ok, kept, rest_since, rest_speed, rest_duration, escape_energy, escape_altitude,
               time_limit, outcome, drift, speed):
    """How each row's episode stands after its step, from its kept quantities (``ok[j]``: its step and
    observation went well; else ``FAILURE``).

    At rest (``AT_REST``): in contact and slower than ``rest_speed`` [m/s] since a step at least
    ``rest_duration`` [s] before (``rest_since[i]`` [s] is when the rest began, NaN when not resting;
    updated here). Escaped: moving away from the surface, in no contact, with a kinetic energy above
    ``escape_energy[i]`` [J], or higher than ``escape_altitude`` [m]. Else ``TIME_LIMIT`` from
    ``time_limit`` [s] on, else ``RUNNING``. Writes the rows' drift [m] and speed [m/s] for the reward
    (0 on a failure: a failed step is paid its propellant only).
    """
    for j in range(rows.shape[0]):
        i = rows[j]
        if not ok[j]:
            outcome[j], drift[j], speed[j] = FAILURE, 0.0, 0.0
            continue
        q = kept[i]
        drift[j], speed[j] = q[_DRIFT], q[_SPEED]
        resting = q[_CONTACT] > 0 and q[_SPEED] < rest_speed
        since = rest_since[i]
        if not resting:
            rest_since[i] = np.nan
        elif math.isnan(since):
            rest_since[i] = times[j]
        if resting and not math.isnan(since) and times[j] - since >= rest_duration - 1e-9:
            outcome[j] = AT_REST
        elif ((q[_CONTACT] == 0 and q[_NORMAL_VELOCITY] > 0 and q[_KINETIC] > escape_energy[i])
              or q[_HEIGHT] > escape_altitude):
            outcome[j] = ESCAPED
        elif times[j] >= time_limit - 1e-9:
            outcome[j] = TIME_LIMIT
        else:
            outcome[j] = RUNNING


@njit(cache=True)
def throttle_rows(rows, actions, max_thrust, interval, impulse_left, frames, jets_local, steps, force, impulse):
    """Turn each row's throttles ``actions[j]`` (3B,) into jet forces for the coming step and count the step.

    Throttles are clipped to [-1, 1] and scaled by ``max_thrust`` [N]; the step's impulse
    sum |F| ``interval`` [N s] is drawn from ``impulse_left[i]``, and a step that would overdraw it is
    scaled to spend exactly what is left. Writes the site-frame forces to ``jets_local[i]`` (B, 3),
    the body-frame forces (through ``frames[i]``, rows the site axes in the body frame) to
    ``force[j]`` (B, 3) [N] and the impulse to ``impulse[j]``; adds one to ``steps[i]``.
    """
    n_blocks = jets_local.shape[1]
    for j in range(rows.shape[0]):
        i = rows[j]
        spent = 0.0
        for b in range(n_blocks):
            for k in range(3):
                local = min(max(float(actions[j, 3 * b + k]), -1.0), 1.0) * max_thrust
                jets_local[i, b, k] = local
                spent += abs(local)
        spent *= interval
        if spent > impulse_left[i]:
            scale = impulse_left[i] / spent
            for b in range(n_blocks):
                for k in range(3):
                    jets_local[i, b, k] *= scale
            spent = impulse_left[i]
        impulse_left[i] -= spent
        impulse[j] = spent
        for b in range(n_blocks):
            for m in range(3):
                force[j, b, m] = (jets_local[i, b, 0] * frames[i, 0, m] + jets_local[i, b, 1] * frames[i, 1, m]
                                  + jets_local[i, b, 2] * frames[i, 2, m])
        steps[i] += 1
