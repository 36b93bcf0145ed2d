"""The damped kick near and in contact (``integrator.contact_damping: implicit``,
flexland_env.dynamics.steppers.damped_kick.ContactDampedKick): its split of the damping between kick and stage
against the single-mode theory, its convergence to kick-drift through a contact, its ledger, when it is taken."""

import numpy as np
import pytest

from flexland_env.config import ConfigError, load_scene
from flexland_env.dynamics import Simulator
from flexland_env.dynamics.metrics import contact_spells
from flexland_env.dynamics.scenarios import flat_drop, step_damped_mode
from flexland_env.dynamics.stability import damped_kick_amplification, damped_kick_scheme_dissipation, damped_limit
from flexland_env.dynamics.steppers.damped_kick import CONTACT_DAMPING_THETA, ContactDampedKick

#: the coarsest chassis with the hinge bending (its damping matrix is tau K element by element), full model throughout.
COARSE = {"probe.edge_length": 0.2, "probe.bending": "hinge", "integrator.fast_flight": False,
          "integrator.free_dt": 0.005}


@pytest.mark.parametrize("mode, zeta, omega_h", [(-1, 3.0, 1.5), (-1, 3.0, 1.95), (-1, 0.3, 1.9), (-40, 0.5, 1.8),
                                                  (-1, 3.0, 2.2)])
def test_one_damped_mode_follows_the_split_schemes_amplification_matrix(mode, zeta, omega_h):
    # one Kelvin-Voigt damped mode of the free shell (one loss time, so the modes decouple), stepped by the damped
    # kick in contact (no contact here, so its contact law plays no part): after n steps the state is the split
    # matrix^n of the start; with half the damping in the stage the scheme is stable up to omega h = 2 whatever the
    # damping (beyond kick-drift's damped limit) and grows beyond it. The amplitude is 1e-5 m: the kick's share of the
    # damping is the full kernels' at the start positions, and at 1e-4 m their terms beyond the linear ones move the
    # scheme dissipation (a small difference of the stage's energies) by about 1% (by 1e-4 at 1e-5 m)
    n_steps = 6
    sim, start, end = step_damped_mode(ContactDampedKick, mode, zeta, omega_h, n_steps, 1e-5)
    matrix = damped_kick_amplification(omega_h, zeta, CONTACT_DAMPING_THETA)
    expected = np.linalg.matrix_power(matrix, n_steps) @ start
    assert np.allclose(end, expected, rtol=2e-3, atol=2e-3 * np.abs(start).max()), (end, expected)
    growth = np.abs(np.linalg.eigvals(matrix)).max()
    assert (growth <= 1.0 + 1e-12) == (omega_h <= 2.0), growth
    if omega_h < 2.0:
        assert omega_h > damped_limit(1.0, zeta), "beyond kick-drift's limit"
    # the scheme dissipation the ledger counts apart: the stage's kinetic-energy loss beyond its damping work,
    # |u* - u|^2 / 2 per step (mass-normalised) on the same recurrence
    numerical = damped_kick_scheme_dissipation(start, omega_h, zeta, n_steps, CONTACT_DAMPING_THETA)
    assert sim.scheme_dissipation == pytest.approx(numerical, rel=1e-2)


def drop(damping: str, safety: float) -> Simulator:
    """The coarse chassis dropped flat onto a plane at 0.5 m/s, run through its first contact spell (0.3 s)."""
    base = {**COARSE, "integrator.contact_damping": damping, "integrator.safety": safety}
    sim = Simulator(load_scene(None, {**base, **flat_drop(base, 0.06, 0.5)}))
    sim.run(0.3)
    return sim


def rebound(sim: Simulator) -> float:
    """Kinetic energy [J] when the first contact spell ends."""
    spells = contact_spells(sim.events)
    assert spells and spells[0][1] is not None, "the first contact spell ends within the run"
    return sim.events[spells[0][3]][3]


def test_through_a_contact_the_damped_kick_converges_to_kick_drift_and_its_ledger_balances():
    reference = drop("explicit", 0.25)
    assert reference.contact_kick is None
    expected = rebound(reference)
    errors = []
    for safety in (0.5, 0.25):
        sim = drop("implicit", safety)
        kick = sim.contact_kick
        assert kick is not None and sim.integrator.steps == 0, "every step near the surface a damped kick"
        assert kick.dt == pytest.approx(safety * min(sim.stability["contact"], sim.stability["combined"]))
        assert kick.steps > 0 and sim.ring_down.steps > 0, "damped kicks in contact, then clear of the surface"
        errors.append(abs(rebound(sim) / expected - 1.0))
        ledger = sim.ledger()
        dissipated = ledger.material_dissipation + ledger.collision_dissipation
        assert abs(ledger.balance) < 2e-3 * dissipated, (ledger.balance, dissipated)
        assert ledger.scheme_dissipation > 0.0
        assert ledger.material_dissipation == pytest.approx(reference.ledger().material_dissipation, rel=0.1)
    # second order in the step (the contact law's lead and onset correction): halving it cuts the error 2.5 times
    assert errors[1] < errors[0] / 2.5, errors
    assert errors[1] < 0.06, errors


def test_the_damped_kick_in_contact_is_taken_only_when_asked_and_worth_it():
    explicit = Simulator(load_scene(None, COARSE))
    assert explicit.contact_kick is None
    implicit = Simulator(load_scene(None, {**COARSE, "integrator.contact_damping": "implicit"}))
    assert implicit.contact_kick.dt >= 4.0 * implicit.integrator.dt
    # an undamped chassis: kick-drift's step is the elastic limit already, the damped kick would not be longer
    elastic = Simulator(load_scene(None, {**COARSE, "integrator.contact_damping": "implicit",
                                          "probe.loss_time": 0.0}))
    assert elastic.contact_kick is None
    with pytest.raises(ConfigError, match="integrator.contact_damping"):
        load_scene(None, {"integrator.contact_damping": "backward"})
    with pytest.raises(ValueError, match="integrator.contact_dt"):
        Simulator(load_scene(None, {**COARSE, "integrator.contact_damping": "implicit",
                                    "integrator.contact_dt": 1.0}))


def test_a_run_after_reset_state_is_bit_for_bit_a_fresh_simulators():
    base = {**COARSE, "integrator.contact_damping": "implicit"}
    scene = load_scene(None, {**base, **flat_drop(base, 0.04, 0.5)})
    fresh = Simulator(scene)
    fresh.run(0.15)
    reused = Simulator(scene)
    reused.run(0.1)
    reused.reset_state(scene.initial)
    reused.run(0.15)
    assert reused.contact_kick.steps > 0
    for name in ("position", "velocity", "block_centre", "block_attitude", "spring", "integrals"):
        assert np.array_equal(getattr(reused.state, name), getattr(fresh.state, name)), name
    assert len(reused.events) == len(fresh.events) > 0
    for a, b in zip(reused.events, fresh.events):
        assert a[0] == b[0] and a[1] == b[1] and np.array_equal(a[2], b[2]) and a[3] == b[3]
