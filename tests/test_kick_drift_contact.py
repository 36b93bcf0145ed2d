"""Kick-drift through a contact: the onset correction and the led velocities of the contact law
(flexland_env.dynamics.steppers.kick_drift.symplectic_euler_steps, forces.contact_forces), and their stability limit."""

import math

import numpy as np
import pytest

from flexland_env.config import load_scene
from flexland_env.dynamics import Simulator
from flexland_env.dynamics.forces import onset_time
from flexland_env.dynamics.steppers.kernels import lead_velocities
from flexland_env.dynamics.steppers.kick_drift import KickDriftHistory
from flexland_env.rotations import quaternion_to_matrix
from flexland_env.dynamics.scenarios import flat_drop
from flexland_env.dynamics.stability import damped_limit, led_damped_limit

#: the coarse chassis (180 points) dropped flat on a plane at SPEED [m/s]: every block vertex touches in one step.
COARSE = {"probe.edge_length": 0.15, "integrator.fast_flight": False}
SPEED = 0.3
DROP = {**COARSE, **flat_drop(COARSE, 0.04, SPEED, 0.05)}
#: through the first contact spell (18-35 ms) and into the flight after it [s].
END = 0.12


def _end_state(overrides: dict, shift: float = 0.0) -> tuple[float, np.ndarray, float]:
    """Kinetic energy [J] and centre of mass [m] at ``END``, the kick-drift time grid first moved by ``shift``
    steps (one shortened step), and the step [s]."""
    sim = Simulator(load_scene(None, {**DROP, **overrides}))
    if shift:
        sim.advance(shift * sim.dt)
    sim.run(END)
    return sim.ledger().kinetic, sim.centre_of_mass()[0], sim.dt


#: the bound on 0.6 times the centre of mass' error at safety 0.5, in steps' travel at the drop speed
#: (SPEED dt): the error is first order in the step. Measured: 1.07 of them per point, 1.15 by area (37 and
#: 40 um at the 116 us step, half the shell's limit under both laws); the mesh conforms to the footprints, whose
#: 21 per-point springs and the area law's 3 pi r_b^2 / A_ref = 23.6 make patches 12% apart, so one bound.
POSITION_BOUND = 1.0


@pytest.mark.parametrize("law", ["per_point", "area"])
def test_a_flat_drops_error_neither_depends_on_where_the_time_grid_falls_nor_stays_first_order(law):
    # Against RK45 at 1e-9, per-point law. Without the onset correction the end energy's error at safety 0.5 moves
    # between -1.0e-2 and -3.3e-2 as the grid moves by quarter steps (the dashpots switch on mid-step); with it alone
    # it is -1.7e-2 wherever the grid falls and halves with the step (the dashpots lag half a step); with both it is
    # -2.5e-3 to -3.3e-3 and falls 4 times for a halved step (per point, 0.15 m conforming mesh). The centre of
    # mass' error is first order: 37 um, then 18 um per point (by area 40 um).
    energy, centre, _ = _end_state({"integrator.method": "rk45", "integrator.rtol": 1e-9, "integrator.atol": 1e-12,
                                    "contact.law": law})
    errors, positions, steps = {}, {}, {}
    for safety in (0.5, 0.25):
        runs = [_end_state({"integrator.safety": safety, "contact.law": law}, shift)
                for shift in (0.0, 0.25, 0.5, 0.75)]
        errors[safety] = np.array([(e - energy) / energy for e, _, _ in runs])
        positions[safety] = max(float(np.linalg.norm(c - centre)) for _, c, _ in runs)
        steps[safety] = runs[0][2]
    for safety, error in errors.items():
        assert np.ptp(error) < 0.5 * np.abs(error).mean(), (safety, error)
    assert np.abs(errors[0.25]).max() < 0.4 * np.abs(errors[0.5]).min(), errors
    assert np.abs(errors[0.5]).max() < 5e-3, errors  # a tenth of the uncorrected scheme's worst
    assert positions[0.25] < 0.6 * positions[0.5] < POSITION_BOUND * SPEED * steps[0.5], positions


def _spectral_radius_of_run(omega_h: float, zeta: float, steps: int = 4000) -> float:
    """Growth per step of the scheme itself run on x'' = -x - 2 zeta x' (omega = 1): kick-drift whose damper
    sees (3 v_(n-1/2) - v_(n-3/2)) / 2; over the second half of the run, the state rescaled every step (linear)."""
    x, v, v_old = 1.0, 0.0, 0.0
    log_growth = 0.0
    for step in range(steps):
        led = 1.5 * v - 0.5 * v_old
        v_old, v = v, v + omega_h * (-x - 2.0 * zeta * led)
        x += omega_h * v
        norm = math.sqrt(x * x + v * v + v_old * v_old)
        x, v, v_old = x / norm, v / norm, v_old / norm
        if step >= steps // 2:
            log_growth += math.log(norm)
    return math.exp(log_growth / (steps - steps // 2))


@pytest.mark.parametrize("zeta", [0.0, 0.1, 0.5, 1.0, 3.0])
def test_the_led_dashpots_stability_limit_is_where_the_scheme_starts_to_grow(zeta):
    limit = led_damped_limit(1.0, zeta)
    assert limit <= damped_limit(1.0, zeta)
    # 2% on either side: at most the undamped case's bounded swing of the norm (2e-4 per step), against growth by
    # 2.7% per step at least
    assert _spectral_radius_of_run(0.98 * limit, zeta) < 1.001
    assert _spectral_radius_of_run(1.02 * limit, zeta) > 1.01


def test_led_velocities_are_half_the_last_kick_on_for_free_points_and_through_the_blocks_rates():
    sim = Simulator(load_scene(None, {**DROP, "initial.angular_velocity": [0.2, -0.1, 0.3]}))
    s, probe = sim.state, sim.probe
    rng = np.random.default_rng(1)
    history = KickDriftHistory(probe.n_points, probe.n_blocks)
    history.start(s, sim.work.in_contact)
    kicked = rng.normal(size=s.velocity.shape), rng.normal(size=(3, 3)), rng.normal(size=(3, 3))  # the last kick
    velocity, block_velocity, block_rate = s.velocity + kicked[0], s.block_velocity + kicked[1], s.block_rate + kicked[2]
    pos, out = s.position.copy(), np.empty_like(s.velocity)
    out_bv, out_bw, rotations = np.empty((3, 3)), np.empty((3, 3)), np.empty((3, 3, 3))
    lead_velocities(pos, velocity, s.block_centre, block_velocity, s.block_attitude, block_rate, history.arrays,
                    probe.point_block, sim.core.points.offset, sim.asteroid.spin_rate, rotations, out, out_bv, out_bw)
    free = probe.point_block < 0
    assert np.allclose(out[free], (velocity + 0.5 * kicked[0])[free], rtol=0, atol=1e-12)
    spin = np.array([0.0, 0.0, sim.asteroid.spin_rate])
    for b in range(probe.n_blocks):
        turn = np.empty((3, 3))
        quaternion_to_matrix(s.block_attitude[b], turn)
        w_rel = turn @ (block_rate[b] + 0.5 * kicked[2][b]) - spin
        bound = np.flatnonzero(probe.point_block == b)
        expected = block_velocity[b] + 0.5 * kicked[1][b] + np.cross(w_rel, pos[bound] - s.block_centre[b])
        assert np.allclose(out[bound], expected, rtol=0, atol=1e-12)


def test_the_onset_time_is_the_depth_over_its_rate_within_the_drift():
    dt = 1e-4
    assert onset_time(3e-6, 0.1, dt) == pytest.approx(3e-5, rel=1e-12)  # entered 30 us ago at 0.1 m/s
    assert onset_time(2e-5, 0.1, dt) == dt  # deeper than the drift explains: at its start
    assert onset_time(1e-6, -0.1, dt) == 0.5 * dt  # moving out: the surface's shape, no estimate


#: the rigid rung's flat drop (the steel chassis as one rigid body, RigidContact).
RIGID_DROP = {**COARSE, "probe.model": "rigid", "probe.material": "steel",
              **flat_drop({**COARSE, "probe.model": "rigid"}, 0.04, 0.3, 0.05)}


def _rigid_drop(sim: Simulator, steps_per_call: int, forget: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Centre of mass [m] and its velocity [m/s] of the rigid rung's drop at ``END`` (to a step), advanced
    ``steps_per_call`` steps per call; ``forget``: its contact history dropped before every call."""
    while sim.state.time < END:
        if forget:
            sim.integrator.history.forget()
        sim.advance(sim.state.time + steps_per_call * sim.dt)
    assert [e[0] for e in sim.events][:2] == [1.0, -1.0], "touched down and lifted off"
    return sim.centre_of_mass()


def test_the_rigid_rungs_contact_history_carries_over_from_call_to_call_and_starts_afresh_after_a_reset():
    sim = Simulator(load_scene(None, RIGID_DROP))
    steps = 3 * int(math.ceil(END / sim.dt / 3))  # the same steps as in calls of three
    centre, velocity = _rigid_drop(sim, steps)
    sim.reset_state(sim.scene.initial)
    again = _rigid_drop(sim, steps)
    assert np.array_equal(again[0], centre) and np.array_equal(again[1], velocity), "a reset starts afresh"
    sim.reset_state(sim.scene.initial)
    split = _rigid_drop(sim, 3)  # calls of three steps: the history goes on (to the rounding of each call's body)
    sim.reset_state(sim.scene.initial)
    forgotten = _rigid_drop(sim, 3, forget=True)  # the lead lost at every call, and the onsets of its contacts
    assert np.allclose(split[1], velocity, rtol=0, atol=1e-12), (split[1], velocity)
    assert np.linalg.norm(forgotten[1] - velocity) > 1e-6, (forgotten[1], velocity)
