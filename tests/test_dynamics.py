"""Landing dynamics: rotating frame, energy conservation and ledger, integrators, metrics."""

import math

import numpy as np
import pytest

from flexland_env.config import load_scene
from flexland_env.dynamics import SimulationError, Simulator
from flexland_env.dynamics.metrics import contact_spells, rest_start

#: a coarse, undamped chassis (180 points, explicit step about 1.3 ms), full model throughout.
COARSE = {"probe.edge_length": 0.15, "probe.loss_time": 0.0, "integrator.fast_flight": False}


def simulator(**overrides) -> Simulator:
    return Simulator(load_scene(None, {**COARSE, **overrides}))


def test_free_probe_follows_the_straight_line_it_has_in_the_inertial_frame():
    # no gravity, far from the surface: only Coriolis and centrifugal act in the rotating frame
    sim = simulator(**{"initial.position": [0.0, 150.0, 400.0], "initial.velocity": [0.3, -0.2, 0.1],
                       "asteroid.gravity.model": "uniform", "asteroid.gravity.uniform_acceleration": [0.0, 0.0, 0.0]})
    r0, v0 = sim.centre_of_mass()
    spin = np.array([0.0, 0.0, sim.asteroid.spin_rate])
    v_inertial = v0 + np.cross(spin, r0)
    duration = 100.0
    sim.advance(duration)
    t = sim.state.time
    angle = -spin[2] * t  # inertial -> rotating frame
    c, s = math.cos(angle), math.sin(angle)
    to_rotating = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    expected = to_rotating @ (r0 + v_inertial * t)
    r, _ = sim.centre_of_mass()
    straight = r0 + v0 * t  # where it would be without the frame terms
    assert np.linalg.norm(expected - straight) > 1.0, "the test must see the frame terms"
    assert np.linalg.norm(r - expected) < 1e-3 * np.linalg.norm(expected - straight)


@pytest.mark.parametrize("bending", ["koiter", "hinge"])
def test_rotating_frame_energy_is_conserved_without_damping_contact_or_jets(bending):
    # a tumbling, elastically vibrating probe far above the surface, exact (point-mass) gravity;
    # kick-drift is first order here (explicit gyroscopic and Coriolis terms), so the energy error must
    # be small and halve with the step: that is integration error, not a missing force. The error oscillates with the
    # vibration about zero (its amplitude first order in the step), so its size is its rms over the run, sampled
    # every 0.25 s: the value at one instant is one phase of it (at 10 s, near a zero crossing on the hinge bending,
    # it falls 3.5 times on halving the step, against 2.0 times for the rms)
    drift = []
    for safety in (0.5, 0.25):
        sim = simulator(**{"probe.bending": bending, "asteroid.gravity.model": "point_mass",
                           "initial.position": [0.0, 0.0, 400.0],
                           "initial.velocity": [0.05, 0.0, 0.02], "initial.angular_velocity": [0.3, 0.2, 1.0],
                           "integrator.safety": safety})
        start = sim.ledger()
        error = []
        for k in range(1, 41):
            sim.advance(0.25 * k)
            error.append((sim.ledger().mechanical - start.mechanical) / start.kinetic)
        end = sim.ledger()
        assert end.material_dissipation == 0.0 and end.collision_dissipation == 0.0 and end.jet_work == 0.0
        assert end.membrane + end.bending > 1e-3, "the tumbling chassis must deform"
        drift.append(float(np.sqrt(np.mean(np.square(error)))))
    assert drift[0] < 2e-5
    assert 1.6 < drift[0] / drift[1] < 2.4


def test_ledger_balances_with_damping_contact_friction_and_jets():
    # silicone with its Kelvin-Voigt damping, dropped 20 cm onto a plane with a sideways velocity
    # under the site's gravity, jets pushing sideways: every ledger term is active
    sim = Simulator(load_scene(None, {
        "probe.edge_length": 0.15, "integrator.fast_flight": False, "asteroid.surface.model": "plane",
        "asteroid.gravity.model": "uniform",
        "initial.position": [0.0, 0.0, 255.25], "initial.velocity": [0.05, 0.0, -0.3]}))
    sim.set_jets(np.tile([0.5, 0.2, 0.0], (sim.probe.n_blocks, 1)))
    sim.advance(1.5)
    ledger = sim.ledger()
    assert sim.metrics().first_contact_time is not None
    for term in (ledger.material_dissipation, ledger.collision_dissipation, ledger.jet_work):
        assert term > 1e-3
    exchanged = ledger.material_dissipation + ledger.collision_dissipation + abs(ledger.jet_work)
    # the work of the non-conservative forces is accounted exactly per step; what is left is the
    # conservative part's integration error (7.6e-6 of the exchanged energy measured at safety 0.5)
    assert abs(ledger.balance) < 5e-5 * exchanged


def test_a_step_above_the_stability_limit_is_refused():
    probe = load_scene(None, COARSE)
    limit = Simulator(probe).stability["limit"]
    with pytest.raises(ValueError, match="above the model's stable explicit step"):
        Simulator(load_scene(None, {**COARSE, "integrator.dt": 1.5 * limit}))


def test_rk45_and_symplectic_euler_agree_in_flight():
    kwargs = {"asteroid.gravity.model": "point_mass", "initial.angular_velocity": [0.0, 0.0, 0.5]}
    euler = simulator(**kwargs)
    rk45 = simulator(**kwargs, **{"integrator.method": "rk45", "integrator.rtol": 1e-8, "integrator.atol": 1e-10})
    for sim in (euler, rk45):
        sim.advance(2.0)
    r_euler, v_euler = euler.centre_of_mass()
    r_rk, v_rk = rk45.centre_of_mass()
    assert np.linalg.norm(r_euler - r_rk) < 1e-6
    assert np.linalg.norm(v_euler - v_rk) < 1e-6
    np.testing.assert_allclose(euler.state.block_attitude, rk45.state.block_attitude, atol=1e-5)


def test_jets_must_be_finite_and_one_per_block():
    sim = simulator()
    with pytest.raises(ValueError, match="jet forces must be a finite"):
        sim.set_jets(np.zeros((2, 3)))
    with pytest.raises(ValueError, match="jet forces must be a finite"):
        sim.set_jets(np.full((3, 3), np.nan))


def test_contact_spells_merge_flicker_and_rest_needs_a_quiet_spell():
    point = np.zeros(3)
    events = [(1, 6.0, point, 10.0), (-1, 6.2, point, 9.0), (1, 6.5, point, 8.0), (-1, 7.0, point, 2.0),
              (1, 185.0, point, 1.0), (-1, 186.0, point, 0.5), (1, 235.0, point, 0.2)]
    spells = contact_spells(events)
    assert [s[0] for s in spells] == [6.0, 185.0, 235.0]
    assert spells[0][1] == 7.0 and spells[-1][1] is None
    times = np.arange(0.0, 30.0, 1.0)
    speeds = np.where(times < 12.0, 1.0, 1e-4)
    contacts = np.ones_like(times)
    assert rest_start(times, speeds, contacts, 1e-3, 10.0) == 12
    assert rest_start(times, speeds, contacts, 1e-3, 20.0) is None


def test_drift_is_the_ground_distance_of_the_centre_of_mass_not_of_the_contact_points():
    """Touchdown on the rim 1 m off centre at t = 2.5 s (between samples), then 0.3 m of sliding in x and
    rest: the drift is the centre of mass's 0.3 m, whatever the contact points do."""
    from flexland_env.dynamics.metrics import landing_metrics

    times = np.arange(0.0, 20.0, 1.0)
    x = np.minimum(0.3, 0.1 * (times - 2.5))  # 10 cm/s in x before and after touchdown, then rest
    com = np.column_stack([x, np.zeros_like(times), np.full_like(times, 250.0)])
    moving = (times < 6.0)
    samples = {"time": times, "com": com, "com_speed": np.where(moving, 0.1, 0.0), "contacts": (times > 2.5) * 5,
               "contact_point": com + [0.0, 0.0, -0.02], "up_dot_normal": np.ones_like(times)}
    events = [(1.0, 2.5, np.array([-1.0, 0.0, 249.9]), 1.0)]
    metrics = landing_metrics(events, samples, 100.0, lambda r: -1.0, 1e-3, 5.0)
    assert metrics.rest_time == 6.0
    assert metrics.drift == pytest.approx(0.3, abs=1e-6)  # across the radial: 0.3 - 2e-7


def test_overturn_is_judged_at_rest_or_in_contact_never_mid_flight():
    from flexland_env.dynamics.metrics import _overturned

    samples = {"up_dot_normal": np.array([1.0, -0.5, -0.9]), "contacts": np.array([1, 0, 0])}
    assert _overturned(samples, None) is None  # tumbling in flight at the end
    assert _overturned(samples, 0) is True  # mostly upside down from the rest time on
    assert _overturned({"up_dot_normal": np.array([0.9, -0.8]), "contacts": np.array([0, 3])}, None) is True
    assert _overturned({"up_dot_normal": np.array([0.9, 0.8]), "contacts": np.array([2, 3])}, 0) is False


@pytest.mark.parametrize("surface", ["spherical_harmonics", "grid", "mesh", "plane"])
def test_contact_works_on_every_surface_model(surface):
    def released(height):
        return simulator(**{"asteroid.surface.model": surface, "initial.position": [0.0, 0.0, height],
                            "initial.velocity": [0.02, 0.0, -0.3]})

    sim = released(255.4)
    gap = -sim.asteroid.surface.query([0.0, 0.0, 255.4]).depth[0]
    if gap > 0.4:  # the mesh's pole lies lower than the fitted harmonics': release 0.3 m above it
        sim = released(255.4 - gap + 0.3)
    sim.advance(1.2)
    metrics = sim.metrics()
    assert metrics.first_contact_time is not None and metrics.first_contact_time < 1.2
    depth = sim.asteroid.surface.query(sim.state.absolute_positions()[: sim.probe.n_vertices]).depth
    assert depth.max() < 0.05, "no point may sink deeper than a few centimetres"


def test_blocks_as_steel_shell_regions_keep_the_mass_and_run():
    sim = simulator(**{"probe.blocks": "shell"})
    assert sim.probe.n_blocks == 0 and sim.probe.total_mass == pytest.approx(118.0, abs=1e-12)
    rigid = simulator()
    # steel footprints set a far smaller explicit step than rigid blocks (the stiff case the implicit scheme is for)
    assert sim.stability["limit"] < 0.1 * rigid.stability["limit"]
    sim.advance(200 * sim.dt)
    assert sim.integrator.steps == 200 and np.isfinite(sim.ledger().mechanical)


def test_fast_flight_hands_back_before_contact_and_matches_the_full_model():
    kwargs = {"initial.position": [0.0, 0.0, 258.0], "initial.velocity": [0.05, 0.02, -0.4]}
    full = simulator(**kwargs)
    fast = simulator(**kwargs, **{"integrator.fast_flight": True})
    for sim in (full, fast):
        sim.run(8.0)
    assert fast.flight_time > 2.0, "the fast path must carry most of the descent"
    a, b = full.metrics(), fast.metrics()
    assert a.first_contact_time is not None
    assert b.first_contact_time == pytest.approx(a.first_contact_time, abs=2e-3)
    assert np.linalg.norm(np.subtract(b.first_contact_point, a.first_contact_point)) < 2e-3
    ledger = fast.ledger()
    # the rigid flight adds next to nothing to the full model's own integration error
    assert abs(ledger.balance - full.ledger().balance) < 1e-4 * (ledger.collision_dissipation + ledger.kinetic)


def test_fast_flight_keeps_a_tumbling_probe_on_the_full_model_trajectory():
    kwargs = {"initial.position": [30.0, 0.0, 400.0], "initial.velocity": [0.1, 0.0, 0.05],
              "initial.angular_velocity": [0.05, 0.02, 0.3]}
    full = simulator(**kwargs)
    fast = simulator(**kwargs, **{"integrator.fast_flight": True})
    for sim in (full, fast):
        sim.advance(10.0)
    assert fast.flight_time == pytest.approx(10.0)
    r_full, v_full = full.centre_of_mass()
    r_fast, v_fast = fast.centre_of_mass()
    assert np.linalg.norm(r_fast - r_full) < 1e-4
    # the blocks sit where the tumbling full model puts them (the chassis barely deforms)
    assert np.abs(fast.state.block_centre + fast.state.origin - full.state.block_centre - full.state.origin).max() < 5e-3


def test_explicit_step_above_its_limit_diverges_and_is_reported_not_passed_on():
    # theory: kick-drift is unstable above 2 (sqrt(1 + zeta^2) - zeta) / omega_max; at 1.3 times
    # the shell's limit the run must stop with a SimulationError saying when and why
    probe = simulator()
    limit = probe.stability["limit"]
    # in free flight the shell's own limit is the one that binds (the contact's may be lower, but nothing touches)
    sim = simulator(**{"integrator.dt": 1.3 * probe.stability["shell"], "integrator.unsafe": True})
    with pytest.raises(SimulationError, match=r"simulation failed at t = .*(non-finite|energy ledger|inside the surface)"):
        sim.run(5.0)
    # and just below the limit the same scene runs and balances
    sim = simulator(**{"integrator.dt": 0.9 * limit})
    sim.run(1.0)
    assert abs(sim.ledger().balance) < 1e-6 * sim.ledger().kinetic


def test_rk45_and_symplectic_euler_agree_through_a_contact():
    # the paper's method and ours on the same bounce (plane, 20 cm drop with sideways speed)
    scene = {"probe.edge_length": 0.15, "integrator.fast_flight": False, "asteroid.surface.model": "plane",
             "asteroid.gravity.model": "uniform", "initial.position": [0.0, 0.0, 255.2],
             "initial.velocity": [0.05, 0.0, -0.3]}
    euler = Simulator(load_scene(None, {**scene, "integrator.safety": 0.25}))
    rk45 = Simulator(load_scene(None, {**scene, "integrator.method": "rk45", "integrator.rtol": 1e-6,
                                        "integrator.atol": 1e-9}))
    for sim in (euler, rk45):
        sim.advance(1.2)
    assert euler.metrics().first_contact_time == pytest.approx(rk45.metrics().first_contact_time, abs=1e-3)
    assert np.linalg.norm(euler.centre_of_mass()[0] - rk45.centre_of_mass()[0]) < 1e-3
    a, b = euler.ledger(), rk45.ledger()
    assert a.kinetic == pytest.approx(b.kinetic, rel=1e-2)
    assert a.collision_dissipation == pytest.approx(b.collision_dissipation, rel=1e-2)
    assert a.material_dissipation == pytest.approx(b.material_dissipation, rel=1e-2)
    assert abs(b.balance) < 1e-5 * b.collision_dissipation


def flat_over_the_site(base: dict) -> dict:
    """Overrides placing the chassis parallel to the plane at the site, 10 cm above it, falling at 0.3 m/s."""
    plane = Simulator(load_scene(None, base)).asteroid.surface
    n, site = plane.normal, plane.point
    axis = np.cross([0.0, 0.0, 1.0], n)
    angle = math.acos(n[2])
    attitude = [math.cos(angle / 2), *(math.sin(angle / 2) * axis / np.linalg.norm(axis))]
    return {"initial.attitude": attitude, "initial.position": list(site + 0.1 * n),
            "initial.velocity": list(-0.3 * n)}


@pytest.mark.parametrize("restitution", [0.3, 0.7])
def test_rigid_probe_landing_flat_rebounds_with_the_configured_restitution(restitution):
    base = {"probe.material": "steel", "probe.model": "rigid", "asteroid.surface.model": "plane",
            "asteroid.gravity.model": "uniform", "asteroid.gravity.uniform_acceleration": [0.0, 0.0, 0.0],
            "integrator.fast_flight": False, "integrator.safety": 0.2, "contact.restitution": restitution}
    sim = Simulator(load_scene(None, {**base, **flat_over_the_site(base)}))
    sim.run(1.0)
    normal = sim.asteroid.surface.normal
    velocity = sim.centre_of_mass()[1]
    assert len(sim.events) == 2, "one touchdown, one lift-off"
    assert velocity @ normal / 0.3 == pytest.approx(restitution, rel=1e-2)
    assert abs(sim.ledger().balance) < 1e-9


def test_the_rigid_rung_steps_at_the_contact_limit_for_a_steel_chassis():
    steel = Simulator(load_scene(None, {"probe.material": "steel", "probe.model": "rigid"}))
    flexible = Simulator(load_scene(None, {"probe.material": "steel", "integrator.fast_flight": False}))
    assert steel.stability["limit"] > 1e3 * flexible.stability["limit"]
    steel.run(12.0)
    metrics = steel.metrics()
    assert metrics.first_contact_time is not None and metrics.rebound_kinetic_energy is not None
    assert abs(steel.ledger().balance) < 1e-4 * steel.ledger().collision_dissipation


def test_a_folded_shell_stops_the_run_naming_the_hinge():
    sim = simulator(**{"initial.position": [0.0, 0.0, 400.0], "asteroid.gravity.model": "point_mass"})
    free = np.flatnonzero(sim.probe.point_block < 0)
    hinge = next(h for h in sim.probe.shell.hinges if set(h) <= set(free))
    v0, v1, v2, v3 = hinge
    # fold triangle B onto triangle A: move v3 across the hinge edge, next to v2
    sim.state.position[v3] = sim.state.position[v2] + 0.2 * (sim.state.position[v2] - sim.state.position[v0])
    with pytest.raises(SimulationError, match=r"the shell folded at hinge \d+ .*bent by more than 162 degrees"):
        sim.advance(0.01)


def test_the_stable_step_is_the_same_bit_for_bit_in_every_process():
    # reproducible runs need the same step: the eigenvalue solver starts from a fixed vector
    import subprocess
    import sys

    code = ("from flexland_env.config import load_scene; from flexland_env.dynamics import Simulator; "
            "print(repr(Simulator(load_scene(None, {'probe.edge_length': 0.15})).dt))")
    steps = {subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
             for _ in range(2)}
    assert len(steps) == 1
