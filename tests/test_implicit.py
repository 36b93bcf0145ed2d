"""The stiff-stable implicit integrator: stability where kick-drift fails, convergence, steel, numerical damping."""

import math

import numpy as np
import pytest

from flexland_env.config import ConfigError, load_scene
from flexland_env.dynamics import SimulationError, Simulator
from flexland_env.dynamics.scenarios import flat_drop, run_free_mode
from flexland_env.dynamics.steppers.implicit import theta_amplification

#: the coarse chassis (180 points) with the silicone's Kelvin-Voigt damping, full model throughout.
COARSE = {"probe.edge_length": 0.15, "integrator.fast_flight": False}
#: tumbling free flight far above the surface under exact point-mass gravity.
TUMBLING = {"asteroid.gravity.model": "point_mass", "initial.position": [0.0, 0.0, 400.0],
            "initial.velocity": [0.05, 0.0, 0.02], "initial.angular_velocity": [0.3, 0.2, 1.0]}
IMPLICIT = {"integrator.method": "implicit"}


def test_the_implicit_scheme_stays_stable_where_kick_drift_diverges():
    # theory: kick-drift diverges above 2 (sqrt(1 + zeta^2) - zeta) / omega_max (the Kelvin-Voigt damped
    # limit, 0.25 ms here); the implicit midpoint rule is unconditionally stable on the shell
    explicit = Simulator(load_scene(None, {**COARSE, **TUMBLING}))
    limit = explicit.stability["shell"]
    unsafe = Simulator(load_scene(None, {**COARSE, **TUMBLING, "integrator.dt": 1.3 * limit, "integrator.unsafe": True}))
    # diverged: the state blows up (with the Koiter bending a point may be thrown through the surface first)
    with pytest.raises(SimulationError, match=r"non-finite|energy ledger|folded|inside the surface"):
        unsafe.run(0.5)
    explicit.run(0.5)
    reference = explicit.ledger()
    for ratio in (1.3, 10.0, 100.0):
        sim = Simulator(load_scene(None, {**COARSE, **TUMBLING, **IMPLICIT, "integrator.dt": ratio * limit}))
        sim.run(0.5)
        ledger = sim.ledger()
        assert sim.state.time == pytest.approx(0.5)
        # stable: the ledger closes (an unstable mode breaks it) and the shell's elastic energy stays bounded
        assert abs(ledger.balance) < 1e-3 * ledger.kinetic
        assert ledger.membrane + ledger.bending < 1.5 * (reference.membrane + reference.bending)
        # the same tumble (the step's error on the centre of mass and the kinetic energy is small even at 25 ms)
        assert ledger.kinetic == pytest.approx(reference.kinetic, rel=1e-3)
        assert np.linalg.norm(sim.centre_of_mass()[0] - explicit.centre_of_mass()[0]) < 1e-4
        if ratio < 2.0:  # near the explicit limit the implicit scheme resolves the damped shell as kick-drift does
            assert ledger.material_dissipation == pytest.approx(reference.material_dissipation, rel=1e-3)


def test_the_implicit_scheme_converges_to_kick_drift_on_a_silicone_drop_with_first_order():
    # a drop onto a plane (the blocks' bottoms 5 mm above it) with sideways speed: two contact spells with friction,
    # the Kelvin-Voigt damping and gravity. The outside forces are a first-order kick, so the error against a fine
    # kick-drift reference (12.5 us, its own error about 1e-3 in kinetic energy) must halve with the step. Under the
    # per-point contact law (the area law's stiffer footprints on this mesh make three spells)
    base = {**COARSE, "contact.law": "per_point"}
    scene = {**base, **flat_drop(base, 0.04, 0.3, 0.05)}
    until = 0.25
    reference = Simulator(load_scene(None, {**scene, "integrator.safety": 0.05}))
    reference.run(until)
    assert len(reference.events) == 4 and reference.work.in_contact.sum() == 0, "two spells, then in flight"
    kinetic_errors, position_errors = [], []
    for step in (5e-4, 2.5e-4, 1.25e-4):
        sim = Simulator(load_scene(None, {**scene, **IMPLICIT, "integrator.contact_dt": step}))
        sim.run(until)
        kinetic_errors.append(abs(sim.ledger().kinetic - reference.ledger().kinetic) / reference.ledger().kinetic)
        position_errors.append(float(np.linalg.norm(sim.centre_of_mass()[0] - reference.centre_of_mass()[0])))
        assert abs(sim.ledger().balance) < 2e-5 * sim.ledger().collision_dissipation
    order_kinetic = math.log2(kinetic_errors[0] / kinetic_errors[2]) / 2
    order_position = math.log2(position_errors[0] / position_errors[2]) / 2
    assert 0.7 < order_position < 1.5, position_errors
    assert 0.7 < order_kinetic < 1.5, kinetic_errors
    assert kinetic_errors[2] < 0.03 and position_errors[2] < 5e-4


def test_newton_failure_is_reported_as_a_simulation_error():
    sim = Simulator(load_scene(None, {**COARSE, **TUMBLING, **IMPLICIT, "integrator.dt": 0.02,
                                      "integrator.newton_max_iterations": 1, "integrator.newton_tol": 1e-14}))
    with pytest.raises(SimulationError, match=r"Newton (did not converge|diverged) in \d+ iterations"):
        sim.run(0.2)


@pytest.mark.parametrize("field, value", [("theta", 0.4), ("theta", 1.5), ("newton_tol", 0.0),
                                          ("newton_max_iterations", 0), ("contact_dt", -1e-3)])
def test_implicit_settings_are_validated(field, value):
    with pytest.raises(ConfigError, match=f"integrator.{field}"):
        load_scene(None, {f"integrator.{field}": value})


@pytest.mark.parametrize("omega_h", [0.1, 1.0, 10.0])
def test_numerical_dissipation_of_a_shell_mode_matches_the_theta_method_theory(omega_h):
    # a linear mode (1e-4 m against the 2 cm thickness: linear to about 1e-5) under the theta-method keeps |lambda|^2 of its energy per step (lambda the amplification factor):
    # 1 for the implicit midpoint rule at every omega h, less for theta > 1/2
    n_steps = max(int(round(2 * 2 * math.pi / omega_h)), 4)  # two periods
    for theta in (0.5, 0.6):
        sim, start, _ = run_free_mode(theta, omega_h, n_steps)
        ledger = sim.ledger()
        end = ledger.kinetic + ledger.membrane + ledger.bending
        expected = abs(theta_amplification(omega_h, theta)) ** (2 * n_steps)
        assert ledger.material_dissipation == 0.0
        assert -ledger.balance == pytest.approx(start - end, rel=1e-6, abs=1e-6 * start)  # the ledger shows it
        assert end / start == pytest.approx(expected, rel=2e-3), (theta, end / start, expected)
        if theta > 0.5:
            assert expected < 0.9, "the damped scheme must lose energy measurably here"


def test_material_dissipation_is_counted_apart_from_the_scheme():
    # with the Kelvin-Voigt damping on (the top mode lives in the steel footprints, damping ratio about 20), the
    # implicit midpoint rule's ledger puts the lost energy in the material dissipation, not in the balance (the
    # scheme itself dissipates nothing, as above)
    sim, start, omega = run_free_mode(0.5, 1.0, 40, damped=True)
    ledger = sim.ledger()
    end = ledger.kinetic + ledger.membrane + ledger.bending
    lost = start - end
    assert lost > 0.3 * start
    assert ledger.material_dissipation == pytest.approx(lost, rel=1e-3)
    assert abs(ledger.balance) < 1e-3 * lost


@pytest.mark.parametrize("law", ["per_point", "area"])
def test_a_steel_chassis_drops_at_millisecond_steps_and_rebounds_as_the_rigid_rung_less_its_vibration(law):
    # 201 GPa: kick-drift needs 0.13 us steps on this mesh; the implicit scheme takes 0.5 and 1 ms (the latter above
    # its contact limit, 0.77 ms under the per-point law: unsafe)
    base = {**COARSE, "probe.material": "steel", "contact.law": law}
    elastic = {**base, **flat_drop(base, 0.036, 0.3), "contact.restitution": 1.0}
    rigid = Simulator(load_scene(None, {**elastic, "probe.model": "rigid", "integrator.safety": 0.2}))
    rigid.run(0.05)
    normal = rigid.asteroid.surface.normal
    rebound = rigid.centre_of_mass()[1] @ normal
    assert rebound == pytest.approx(0.3, rel=1e-3)  # the rigid rung with e = 1
    # its contact is not exactly elastic: what it took out is in its rebound, so it comes off the flexible chassis'
    # account (per point it gives 7.7 mJ, 0.15% of the kinetic energy but 11% of what the flexible one keeps or
    # dissipates; by area it takes 0.7 mJ)
    rigid_collision = rigid.ledger().collision_dissipation
    for step in (5e-4, 1e-3):
        sim = Simulator(load_scene(None, {**elastic, **IMPLICIT, "integrator.contact_dt": step,
                                          "integrator.unsafe": True}))
        sim.run(0.05)
        ledger = sim.ledger()
        assert sim.work.in_contact.sum() == 0 and len(sim.events) == 2
        # what the flexible chassis rebounds with less than the rigid one, it keeps as vibration (elastic and
        # kinetic energy beyond the centre of mass' motion) or dissipated in the material and the contact
        translational = 0.5 * sim.probe.total_mass * float(sim.centre_of_mass()[1] @ sim.centre_of_mass()[1])
        kept = ledger.kinetic - translational + ledger.membrane + ledger.bending
        missing = 0.5 * sim.probe.total_mass * (rebound ** 2 - (sim.centre_of_mass()[1] @ normal) ** 2)
        assert missing == pytest.approx(kept + ledger.material_dissipation + ledger.collision_dissipation
                                        - rigid_collision, rel=0.05)
        # measured per point: 0.2983 (0.5 ms) and 0.3001 m/s (1 ms) against 0.3002 (at 1 ms, past the contact
        # limit, the contact gives back about what the material dissipates); by area 0.2976 and 0.2963 against
        # 0.3000: the chassis keeps or dissipates 1.3 to 2.5% of the energy
        assert sim.centre_of_mass()[1] @ normal == pytest.approx(rebound, rel=0.02)
        assert abs(ledger.balance) < 1e-3 * missing


def test_a_reset_implicit_run_is_bit_for_bit_a_new_one():
    scene = {**COARSE, **TUMBLING, **IMPLICIT, "integrator.dt": 2e-3}
    sim = Simulator(load_scene(None, scene))
    sim.run(0.05)
    sim.reset_state(sim.scene.initial)
    sim.run(0.05)
    fresh = Simulator(load_scene(None, scene))
    fresh.run(0.05)
    assert np.array_equal(sim.state.position, fresh.state.position)
    assert np.array_equal(sim.state.block_rate, fresh.state.block_rate)


def test_steel_blocks_as_shell_regions_run_at_millisecond_steps():
    # the paper's way (steel footprints in the shell): kick-drift needs steps of microseconds (3.3 us on this mesh:
    # the shell's stiffest mode, 61 krad/s, over-damped, zeta 4.9, by the limit 2 (sqrt(1 + zeta^2) - zeta) / omega);
    # the implicit scheme takes its default contact step (half the contact limit, 1.3 ms, over two orders of
    # magnitude longer) through a drop and a rebound. Measured under the per-point contact law, where the two steps'
    # first bounces differ by 5.1% (under the area law, at its 1.4 ms contact step, by 9.5%)
    base = {**COARSE, "probe.blocks": "shell", "contact.law": "per_point"}
    scene = {**base, **flat_drop(base, 0.04, 0.3, 0.05)}
    explicit_limit = Simulator(load_scene(None, scene)).stability["limit"]
    assert explicit_limit < 1e-5
    coarse = Simulator(load_scene(None, {**scene, **IMPLICIT}))
    assert coarse.integrator.contact_dt > 1e-3 and coarse.integrator.contact_dt > 100 * explicit_limit
    fine = Simulator(load_scene(None, {**scene, **IMPLICIT, "integrator.contact_dt": 2.5e-4}))
    for sim in (coarse, fine):
        sim.run(0.15)
        assert len(sim.events) >= 2 and sim.events[1][0] == -1.0, "landed and lifted off"
        assert abs(sim.ledger().balance) < 1e-4 * sim.ledger().collision_dissipation
    # the same first bounce (kinetic energy at the first lift-off) to the first-order error of a 5 times larger step
    assert coarse.events[1][3] == pytest.approx(fine.events[1][3], rel=0.1)
