"""Kick-drift with the Kelvin-Voigt damping by backward Euler (flexland_env.dynamics.steppers.damped_kick): its stability theory,
its convergence to kick-drift, the switch to kick-drift near the surface."""

import math

import numpy as np
import pytest

from flexland_env.config import ConfigError, load_scene
from flexland_env.dynamics import SimulationError, Simulator
from flexland_env.dynamics.steppers import damped_kick
from flexland_env.dynamics.steppers.damped_kick import DampedKick
from flexland_env.dynamics.steppers.implicit import CorotatedFactors, frame_neighbours
from flexland_env.dynamics.steppers.implicit_kernels import frame_turns, turn_generalised, vertex_frames
from flexland_env.rotations import quaternion_multiply, rotation_matrix
from flexland_env.dynamics.scenarios import flat_drop, step_damped_mode
from flexland_env.dynamics.stability import (damped_kick_amplification, damped_kick_limit, damped_kick_scheme_dissipation,
                                             damped_limit)

#: the coarse chassis (180 points) with the silicone's Kelvin-Voigt damping, full model throughout.
COARSE = {"probe.edge_length": 0.15, "integrator.fast_flight": False}
#: tumbling free flight far above the surface under exact point-mass gravity.
TUMBLING = {"asteroid.gravity.model": "point_mass", "initial.position": [0.0, 0.0, 400.0],
            "initial.velocity": [0.05, 0.0, 0.02], "initial.angular_velocity": [0.3, 0.2, 1.0]}


@pytest.mark.parametrize("mode, zeta, omega_h", [(-1, 3.0, 5.0), (-1, 3.0, 10.0), (-1, 3.0, 14.0), (-1, 0.3, 2.5),
                                                  (-1, 0.3, 3.0), (-40, 0.5, 1.8)])
def test_one_damped_mode_follows_the_schemes_amplification_matrix(mode, zeta, omega_h):
    # one Kelvin-Voigt damped mode of the free shell (one loss time everywhere, so C = tau K at rest and the modes
    # decouple) stepped at omega h beyond kick-drift's limit: the state after n steps is the scheme matrix^n of the
    # start, stable below 2 (sqrt(1 + zeta^2) + zeta) and growing above it, as the analysis says
    # the hinge bending: its damping matrix is tau K at rest exactly, element by element (with the Koiter bending
    # the condensed damping equals tau times the condensed stiffness too, but the scheme dissipation of mode -40 comes
    # out 4.5 % high: an open difference)
    n_steps = 6
    sim, start, end = step_damped_mode(DampedKick, mode, zeta, omega_h, n_steps, 1e-4)
    expected = np.linalg.matrix_power(damped_kick_amplification(omega_h, zeta), n_steps) @ start
    assert omega_h > damped_limit(1.0, zeta), "beyond kick-drift's limit"
    assert np.allclose(end, expected, rtol=2e-3, atol=2e-3 * np.abs(start).max()), (end, expected)
    # the ledger's scheme dissipation is the stage's kinetic energy beyond the mode's own dissipation, |v1 - v*|^2 / 2
    # (mass-normalised), summed over the steps of the same recurrence: a sum of squared velocity changes of states
    # that match the recurrence to 2e-3 of their largest entry, so to about 1e-2
    numerical = damped_kick_scheme_dissipation(start, omega_h, zeta, n_steps)
    assert sim.scheme_dissipation == pytest.approx(numerical, rel=1e-2)
    growth = np.abs(np.linalg.eigvals(damped_kick_amplification(omega_h, zeta))).max()
    assert (growth < 1.0) == (omega_h < damped_kick_limit(1.0, zeta))


def test_the_damped_kick_follows_kick_drift_in_a_tumbling_free_flight_and_converges_with_the_step():
    # clear of any surface every step is a damped kick; the centre of mass and the kinetic energy match
    # kick-drift at its own step, and the vibration (the chassis' points about the rigid motion), the material
    # dissipation and the ledger's balance (the scheme's own energy error) converge to kick-drift's as the step falls
    reference = Simulator(load_scene(None, {**COARSE, **TUMBLING}))
    reference.run(0.4)
    expected = reference.ledger()
    points, dissipation, balance = [], [], []
    for step in (4e-3, 2e-3, 1e-3):
        sim = Simulator(load_scene(None, {**COARSE, **TUMBLING, "integrator.free_dt": step}))
        sim.run(0.4)
        assert sim.ring_down.dt == step and sim.integrator.steps == 0, "every step a damped kick"
        assert sim.ring_down.steps == round(0.4 / step)
        ledger = sim.ledger()
        assert np.linalg.norm(sim.centre_of_mass()[0] - reference.centre_of_mass()[0]) < 1e-6
        assert ledger.kinetic == pytest.approx(expected.kinetic, rel=1e-3)
        points.append(np.abs(sim.state.position - reference.state.position).max())
        dissipation.append(abs(ledger.material_dissipation - expected.material_dissipation))
        balance.append(abs(ledger.balance))
    order = math.log2(points[0] / points[2]) / 2
    assert 0.7 < order < 1.5, points
    assert dissipation[2] < dissipation[1] < dissipation[0] < 0.3 * expected.material_dissipation, dissipation
    assert dissipation[2] < 0.01 * expected.material_dissipation
    # the balance (the scheme's numerical dissipation counted apart) is the straight drift's error on the turning
    # chassis, about h^2.5 (docs/SPEED_ACCURACY.md, "Damped kick"): at least 3 times smaller per halved step
    assert balance[0] > 3 * balance[1] > 9 * balance[2], balance
    assert balance[2] < 0.02 * expected.material_dissipation, balance


def test_near_the_surface_the_steps_are_kick_drifts_and_the_drop_rebounds_as_with_kick_drift_alone():
    # a drop onto a plane: damped kicks in the air, kick-drift from where a point could reach the surface within
    # a damped step, through the contact spells and for SETTLE_LOSS_TIMES loss times after each, damped kicks
    # again then. The damped kicks in flight may add to the lift-off times no more than 1 ms and to the energies at
    # the events no more than 1%, converging with their step. The end energy: kick-drift's own step error (safety
    # 0.5 against 0.25) is 0.08% of it, the damped kicks' 1.2% at 5 ms and 0.17% at 1 ms (first order in their step).
    # Under the per-point contact law, whose drop on this mesh makes two contact spells within the 0.25 s (the area
    # law's stiffer footprints on this mesh make three).
    base = {**COARSE, "contact.law": "per_point"}
    scene = {**base, **flat_drop(base, 0.04, 0.3, 0.05)}
    reference = Simulator(load_scene(None, scene))
    reference.run(0.25)
    finer = Simulator(load_scene(None, {**scene, "integrator.safety": 0.25}))
    finer.run(0.25)
    own_error = abs(finer.ledger().kinetic - reference.ledger().kinetic)  # kick-drift's own, in the end energy
    last_lift_off, end_error = [], []
    for step in (5e-3, 1e-3):
        sim = Simulator(load_scene(None, {**scene, "integrator.free_dt": step}))
        free, kicks = sim.ring_down, []
        advance = free.advance
        free.advance = lambda state, until: kicks.append(state.time) or advance(state, until)
        sim.run(0.25)
        assert len(sim.events) == len(reference.events) == 4
        assert len(kicks) == free.steps > 10 and 0 < sim.integrator.steps < reference.integrator.steps
        for (kind, time, _, kinetic), (kind_r, time_r, _, kinetic_r) in zip(sim.events, reference.events):
            assert kind == kind_r and time == pytest.approx(time_r, abs=1e-3)
            assert kinetic == pytest.approx(kinetic_r, rel=0.01)
        spells = [(sim.events[i][1], sim.events[i + 1][1]) for i in (0, 2)]
        assert free.settle == pytest.approx(3.0 * sim.probe.shell.tri_loss_time.max())
        for start, end in spells:  # no damped kick starts in a spell or within the settling time after it
            assert not any(start - step <= t < end + free.settle - 1e-3 for t in kicks), (start, end, kicks)
        end_error.append(abs(sim.ledger().kinetic - reference.ledger().kinetic))
        last_lift_off.append(abs(sim.events[-1][1] - reference.events[-1][1]))
    assert last_lift_off[1] <= last_lift_off[0]
    assert own_error < end_error[1] < 0.3 * end_error[0] < 0.005 * reference.ledger().kinetic, (own_error, end_error)


def test_free_dt_is_validated_and_capped_by_its_stability_limit():
    with pytest.raises(ConfigError, match="integrator.free_dt"):
        load_scene(None, {"integrator.free_dt": -1e-3})
    sim = Simulator(load_scene(None, {**COARSE, "integrator.free_dt": 10.0}))
    assert sim.ring_down.dt == pytest.approx(min(0.5 * sim.stability["free"], 6.0 / sim.stability["omega_shell"]))
    stiff = Simulator(load_scene(None, {**COARSE, "integrator.free_dt": 10.0, "probe.material": 1e8}))
    assert stiff.ring_down.dt == pytest.approx(6.0 / stiff.stability["omega_shell"])  # the drift's strain cap
    unsafe = Simulator(load_scene(None, {**COARSE, "integrator.free_dt": 10.0, "integrator.unsafe": True}))
    assert unsafe.ring_down.dt == 10.0
    # a step of fewer than four kick-drift steps is not worth its solve
    assert Simulator(load_scene(None, {**COARSE, "integrator.free_dt": 2 * sim.dt})).ring_down is None

def random_turn(rng, angle: float) -> tuple[np.ndarray, np.ndarray]:
    """A rotation by ``angle`` [rad] about a random axis: its matrix and its quaternion."""
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    quaternion = np.concatenate([[math.cos(angle / 2)], math.sin(angle / 2) * axis])
    return rotation_matrix(quaternion), quaternion


def test_vertex_frames_turn_with_the_chassis_and_the_generalised_turn_is_orthogonal():
    sim = Simulator(load_scene(None, COARSE))
    stepper = DampedKick(sim.model, sim.work, 4e-3, 1e-9)
    rng = np.random.default_rng(3)
    position = sim.state.position + rng.normal(scale=0.01, size=sim.state.position.shape)  # a little bent
    turn, _ = random_turn(rng, 0.7)
    frames, turned = np.empty((2, len(stepper.free), 3, 3))
    triangles = sim.core.shell.triangles
    neighbour = frame_neighbours(triangles, len(position))
    vertex_frames(position, triangles, neighbour, stepper.free, frames)
    vertex_frames(position @ turn.T, triangles, neighbour, stepper.free, turned)
    assert np.allclose(np.einsum("kji,kjl->kil", frames, frames), np.eye(3), atol=1e-12)  # orthonormal
    assert np.allclose(np.linalg.det(frames), 1.0)
    assert np.allclose(turned, turn @ frames, atol=1e-12)
    turns = np.empty_like(frames)
    frame_turns(turned, frames, turns)
    assert np.allclose(turns, turn, atol=1e-12)
    blocks = np.broadcast_to(turn, (sim.probe.n_blocks, 3, 3)).copy()
    vector = rng.normal(size=stepper.n_gen)
    forth, back = np.empty_like(vector), np.empty_like(vector)
    turn_generalised(turns, blocks, vector, False, forth)
    turn_generalised(turns, blocks, forth, True, back)
    assert np.allclose(back, vector, atol=1e-13) and np.linalg.norm(forth) == pytest.approx(np.linalg.norm(vector))
    nf = len(stepper.free)
    rates = np.s_[3 * nf + 3::6], np.s_[3 * nf + 4::6], np.s_[3 * nf + 5::6]
    assert all(np.array_equal(forth[r], vector[r]) for r in rates), "a block's own-frame rate is not turned"
    assert np.allclose(forth[:3 * nf].reshape(-1, 3), vector[:3 * nf].reshape(-1, 3) @ turn.T)


def turn_the_probe(sim, angle: float) -> None:
    """Turn the whole state rigidly by ``angle`` [rad] about a random axis through the centre of mass."""
    turn, quaternion = random_turn(np.random.default_rng(5), angle)
    s, centre = sim.state, sim.centre_of_mass()[0] - sim.state.origin
    s.position[:] = centre + (s.position - centre) @ turn.T
    s.velocity[:] = s.velocity @ turn.T
    s.block_centre[:] = centre + (s.block_centre - centre) @ turn.T
    s.block_velocity[:] = s.block_velocity @ turn.T
    s.block_attitude[:] = [quaternion_multiply(quaternion, q) for q in s.block_attitude]


@pytest.mark.parametrize("method", ["damped_kick", "implicit"])
@pytest.mark.parametrize("co_rotated", [True, False])
def test_the_co_rotated_factors_stay_good_when_the_chassis_turns(method, co_rotated, monkeypatch):
    # the stage's matrix turns with a rigidly turned chassis (Q A Q^T), so its co-rotated factors stay exact: after a
    # turn of 0.5 rad the damped kick's conjugate gradients converge on the old factor in as many iterations as the
    # same step of the chassis left where it was (the factor is a few steps old: its deformation since, not the turn,
    # sets them, 1 to 2 per step on this mesh), and the implicit scheme's modified Newton needs no new one; left
    # unturned (the control) both must be renewed
    if not co_rotated:
        def unturned(self, positions, rotations):
            self.turn_free[:] = np.eye(3)
            self.turn_block[:] = np.eye(3)
        monkeypatch.setattr(CorotatedFactors, "turn_to", unturned)
    step = 4e-3
    scheme = {"integrator.free_dt": step} if method == "damped_kick" else \
        {"integrator.method": "implicit", "integrator.dt": step, "integrator.newton_tol": 1e-9}
    # the hinge bending, whose damping matrix the preconditioner is exactly (with the Koiter bending the preconditioner
    # holds the directors' rates, and the conjugate gradients take 3 iterations after the turn against 2 for the same
    # step unturned)
    def counted_step(turned: bool):
        """The stepper, its factorisations before and its iterations over one step after 5 steps (and the turn)."""
        sim = Simulator(load_scene(None, {**COARSE, **TUMBLING, **scheme, "probe.bending": "hinge"}))
        sim.run(5 * step)
        stepper = sim.ring_down if method == "damped_kick" else sim.integrator
        factorisations, iterations = stepper.factorisations, stepper.newton_iterations
        if turned:
            turn_the_probe(sim, 0.5)
        stepper.advance(sim.state, sim.state.time + step)
        return stepper, factorisations, stepper.newton_iterations - iterations

    stepper, factorisations, iterations = counted_step(True)
    if co_rotated:
        assert stepper.factorisations == factorisations
        if method == "damped_kick":
            twin, twin_factorisations, twin_iterations = counted_step(False)  # the same step, not turned
            assert twin.factorisations == twin_factorisations and iterations == twin_iterations
    else:
        assert stepper.factorisations == factorisations + 1


def test_a_fresh_newton_matrix_is_used_unturned():
    # the implicit scheme factorises at the first guess' stage (x0 + theta h u), and co-rotates to that same stage:
    # a fresh matrix gets no turn (turned to the step's start instead, by theta h times the tumble's rate, a stiff
    # chassis' fresh matrix can make Newton diverge)
    sim = Simulator(load_scene(None, {**COARSE, **TUMBLING, "integrator.method": "implicit", "integrator.dt": 4e-3}))
    sim.integrator._state = sim.state
    sim.integrator._step(sim.state, 4e-3)  # one step, its matrix made fresh
    assert sim.integrator.steps == 1 and sim.integrator.factorisations == 1
    factors = sim.integrator.factors
    assert np.abs(factors.turn_free - np.eye(3)).max() < 1e-12
    assert np.abs(factors.turn_block - np.eye(3)).max() < 1e-12


def test_a_damping_stage_that_does_not_converge_stops_the_run_with_a_simulation_error(monkeypatch):
    monkeypatch.setattr(damped_kick, "REFACTOR_CG_ITERATIONS", 0)
    monkeypatch.setattr(damped_kick, "STAGE_RTOL", 1e-16)
    sim = Simulator(load_scene(None, {**COARSE, **TUMBLING, "integrator.free_dt": 4e-3, "integrator.newton_tol": 1e-30}))
    with pytest.raises(SimulationError, match="the damping stage did not converge in 1 conjugate-gradient iterations"):
        sim.run(0.1)
