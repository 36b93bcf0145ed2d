"""The landing reward: settling and drift, as named terms that sum to the reward.

    r = R_settle 1[settled] - R_fail 1[escaped or overturned]
        - k_drift (rho_t - rho_{t-1}) - k_speed |v_t| dt - k_prop J_t

rho [m] is the horizontal distance of the centre of mass from the landing site (in the site's
tangent plane), v [m/s] the centre-of-mass velocity relative to the asteroid, dt [s] the control
interval and J [N s] the impulse the jets spent in the step. The drift term is a difference of a
potential, so over an episode it adds up to -k_drift (rho_end - rho_start): the probe is paid for
ending near the site, not for how it got there.
"""

from __future__ import annotations

import numpy as np

from .config import RewardConfig

#: the names of the terms, in the order they are reported.
TERMS = ("settle", "failure", "drift", "speed", "propellant")


def reward_terms(weights: RewardConfig, *, settled, failed, drift_before, drift_after, speed, interval: float,
                 impulse) -> dict[str, np.ndarray]:
    """The reward's terms (see the module docstring), element by element over arrays of steps
    (``settled``, ``failed``: bools; drifts [m], speeds [m/s], impulses [N s])."""
    return {
        "settle": np.where(settled, weights.settle_bonus, 0.0),
        "failure": np.where(failed, -weights.failure_penalty, 0.0),
        "drift": -weights.drift * (drift_after - drift_before),
        "speed": -weights.speed * speed * interval,
        "propellant": -weights.propellant * impulse,
    }


def reward_sum(terms: dict[str, np.ndarray]) -> np.ndarray:
    """The reward: the terms added in the order of :data:`TERMS`."""
    total = terms[TERMS[0]]
    for name in TERMS[1:]:
        total = total + terms[name]
    return total
