"""The env step's bookkeeping over rows (flexland_env.envs.episodes, flexland_env.envs.step_kernels)."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from flexland_env.envs import load_env_config
from flexland_env.envs.backends import N_READINGS, READINGS
from flexland_env.envs.episodes import Episodes


def episodes(n: int, **overrides) -> Episodes:
    return Episodes(load_env_config(None, overrides), rest_speed=0.003, rest_duration=5.0, n=n, n_blocks=3)


def test_throttle_clips_scales_to_the_tank_and_turns_into_the_body_frame():
    """Against the same rules written with numpy: clip, |F| dt drawn from the tank, an overdraw scaled to
    what is left, site -> body frame by each row's own frame."""
    n = 5
    ep = episodes(n, **{"thrusters.total_impulse": 6.0, "thrusters.max_thrust": 2.0})
    rng = np.random.default_rng(0)
    frames = Rotation.random(n, random_state=1).as_matrix()
    for i in range(n):
        ep.start(i, np.zeros(3), frames[i], escape_energy=1.0, material="silicone_rubber")
    ep.impulse_left[:] = [6.0, 0.5, 6.0, 0.0, 3.0]
    actions = rng.uniform(-3.0, 3.0, (n, 9)).astype(np.float32)
    rows = np.array([4, 0, 1, 3, 2])
    left = ep.impulse_left[rows].copy()
    force, impulse = ep.throttle(rows, actions)
    local = np.clip(actions.astype(np.float64), -1.0, 1.0) * 2.0
    wanted = np.abs(local).sum(axis=1) * 0.5
    scale = np.where(wanted > left, left / np.where(wanted > 0, wanted, 1.0), 1.0)
    local *= scale[:, None]
    np.testing.assert_allclose(impulse, np.minimum(wanted, left), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(ep.impulse_left[rows], left - np.minimum(wanted, left), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(ep.jets_local[rows], local.reshape(n, 3, 3), rtol=1e-12, atol=1e-15)
    expected = np.einsum("jbk,jkm->jbm", local.reshape(n, 3, 3), frames[rows])
    np.testing.assert_allclose(force, expected, rtol=1e-12, atol=1e-15)
    assert list(ep.steps) == [1] * n
    assert ep.impulse_left[3] == 0.0 and impulse[3] == 0.0  # an empty tank gives no thrust


def test_samples_beyond_the_time_limit_find_room():
    """A row that takes more steps than its time limit allows (here: steps that do not move the clock)
    keeps every sample instead of writing past its buffer."""
    ep = episodes(2, time_limit=1.0, control_interval=0.5)
    ep.start(0, np.zeros(3), np.eye(3), escape_energy=1.0, material="silicone_rubber")
    capacity = ep.samples.shape[1]
    rows = np.array([0])
    for k in range(4 * capacity):
        quantities = np.zeros((1, N_READINGS))
        quantities[0, READINGS["com"]] = [k, 0.0, 0.0]
        finite = ep.observe(rows, quantities, np.zeros(1), np.array([0.25]), np.zeros(1, np.bool_), samples=True)
        assert finite[0]
    samples = ep.sample_arrays(0)
    assert ep.n_samples[0] == 4 * capacity and list(samples["com"][:, 0]) == list(range(4 * capacity))
    assert ep.n_samples[1] == 0
