"""The fast path's ring-down (flexland_env.dynamics.steppers.fast_flight): relaxing the vibrating chassis before a long hop."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from flexland_env.config import ConfigError, load_scene
from flexland_env.dynamics import Simulator
from flexland_env.dynamics.steppers.fast_flight import (FLIGHT_STEP, ballistic_flight_time, hand_back_gap, lowest_frequency,
                                          point_gaps, relax, rest_fit, ring_down, vibration_amplitude)
from flexland_env.dynamics.core import empty_shell
from flexland_env.dynamics.forces import evaluate
from flexland_env.dynamics.state import contact_centroid
from flexland_env.dynamics.steppers.base import OK, SimulationError
from flexland_env.dynamics.workspace import Workspace
from flexland_env.rotations import quaternion_from_matrix, rotation_matrix
from flexland_env.dynamics.steppers.rigid import RigidContact, RigidProbe, rigid_contact_steps
from flexland_env.dynamics.sample import NORMAL, sample_reads
from flexland_env.dynamics.stability import shell_modes

#: far above the pole of the built-in body, rising at 0.1 m/s (a hop of about 2500 s), tumbling slowly
HIGH = {"probe.edge_length": 0.15, "initial.position": [0.0, 0.0, 300.0], "initial.velocity": [0.02, 0.0, 0.1],
        "initial.angular_velocity": [0.01, -0.02, 0.03]}


def vibrating(moving: bool = True, shake: float = 0.01, **overrides) -> Simulator:
    """The probe of ``HIGH`` with its free chassis points bent (a saddle) and (``moving``) moving relative to it
    (``shake`` x y [m/s] along z)."""
    sim = Simulator(load_scene(None, {**HIGH, **overrides}))
    s, free = sim.state, sim.probe.point_block < 0
    x, y = s.position[free, 0], s.position[free, 1]
    s.position[free, 2] += 0.02 * (x * x - y * y)
    if moving:
        s.velocity[free, 2] += shake * x * y
    sim._refresh()
    sim.initial_energy, sim.initial_kinetic = sim.ledger().mechanical, sim.ledger().kinetic  # the ledger's start
    return sim


def angular_momentum(sim) -> np.ndarray:
    """Angular momentum [kg m^2/s] about the centre of mass relative to the rotating frame, from the points
    and blocks themselves (independent of RigidProbe's inertia)."""
    s, probe = sim.state, sim.probe
    free = probe.point_block < 0
    centre, velocity = sim.centre_of_mass()
    r = np.concatenate([s.position[free], s.block_centre]) + s.origin - centre
    v = np.concatenate([s.velocity[free], s.block_velocity]) - velocity
    m = np.concatenate([probe.point_mass[free], probe.block_mass])
    total = (m[:, None] * np.cross(r, v)).sum(axis=0)
    spin = np.array([0.0, 0.0, sim.asteroid.spin_rate])
    for b in range(probe.n_blocks):
        rot = rotation_matrix(s.block_attitude[b])
        total += rot @ np.diag(probe.block_inertia[b]) @ (s.block_rate[b] - rot.T @ spin)
    return total


def test_quaternion_from_matrix_inverts_rotation_matrix():
    rng = np.random.default_rng(3)
    turns = list(Rotation.random(50, random_state=rng).as_matrix()) + [np.diag([1.0, -1.0, -1.0]),
                                                                       np.diag([-1.0, 1.0, -1.0])]
    for turn in turns:
        np.testing.assert_allclose(rotation_matrix(quaternion_from_matrix(turn)), turn, atol=1e-12)


@pytest.mark.parametrize("blocks", ["rigid", "shell"])
def test_relaxing_keeps_the_motion_and_books_the_energy(blocks):
    sim = vibrating(**{"probe.blocks": blocks})
    before = sim.ledger()
    centre, velocity = sim.centre_of_mass()
    momentum = angular_momentum(sim)
    assert before.membrane + before.bending > 1e-3, "the chassis must be bent to start with"
    relax(RigidProbe(sim.model, sim.state, sim.work))
    after = sim.ledger()
    # the rest shape: no elastic energy, every chassis distance as at rest
    assert after.membrane + after.bending < 1e-9 * (before.membrane + before.bending)
    free = sim.probe.point_block < 0
    rest, now = sim.probe.rest_position[free], sim.state.position[free]
    np.testing.assert_allclose(np.linalg.norm(now[1:] - now[0], axis=1), np.linalg.norm(rest[1:] - rest[0], axis=1),
                               atol=1e-12)
    # the same centre of mass, velocity and angular momentum
    new_centre, new_velocity = sim.centre_of_mass()
    np.testing.assert_allclose(new_centre, centre, atol=1e-12)
    np.testing.assert_allclose(new_velocity, velocity, atol=1e-14)
    np.testing.assert_allclose(angular_momentum(sim), momentum, rtol=1e-10, atol=1e-14)
    # what left is booked, so the ledger still balances
    assert sim.flight_freeze == pytest.approx(before.mechanical - after.mechanical, rel=1e-12)
    assert abs(after.balance - before.balance) < 1e-12 * abs(before.mechanical) + 1e-15


def test_a_ring_down_flies_the_centre_of_mass_the_vibrating_full_model_flies():
    """Internal forces move neither the centre of mass nor the angular momentum: 5 s after the start, the
    relaxed fast path and the full model (vibrating all along) agree."""
    fast = vibrating()
    full = vibrating(**{"integrator.fast_flight": False})
    for sim in (fast, full):
        sim.advance(5.0)
    assert fast.flight_time == pytest.approx(5.0) and fast.flight_freeze > 0.0, "the ring-down must have happened"
    for a, b in zip(fast.centre_of_mass(), full.centre_of_mass()):
        np.testing.assert_allclose(a, b, atol=1e-6)
    np.testing.assert_allclose(angular_momentum(fast), angular_momentum(full), rtol=1e-3, atol=1e-6)


def test_no_ring_down_on_a_short_hop():
    """Rising at 1 cm/s the hop lasts some 250 s, shorter than 5 ring-down times of the silicone chassis."""
    sim = vibrating(**{"initial.velocity": [0.0, 0.0, 0.01]})
    sim.advance(0.5)
    assert sim.flight_freeze == 0.0 and sim.flight_time == 0.0


@pytest.mark.parametrize("material", ["silicone_rubber", "vulcanised_rubber"])
def test_the_lowest_frequency_estimate_lies_below_the_shells_own_lowest_mode(material):
    """The estimate that sets the ring-down time (the smaller, the longer the hop it asks for) against the
    free shell's eigenmodes (blocks as steel shell patches, so no point is held)."""
    sim = Simulator(load_scene(None, {"probe.edge_length": 0.15, "probe.blocks": "shell", "probe.material": material}))
    omega, _ = shell_modes(sim.probe)
    elastic = omega[6]  # after the six rigid-body modes
    assert omega[5] < 1e-3 * elastic
    assert lowest_frequency(sim.model) < elastic < 3.0 * lowest_frequency(sim.model)


def test_a_probe_at_rest_high_above_the_surface_falls_on_the_fast_path():
    """No speed at all (the steps' bound of travel is 0): the fast path still starts and steps."""
    sim = Simulator(load_scene(None, {**HIGH, "initial.velocity": [0.0, 0.0, 0.0],
                                      "initial.angular_velocity": [0.0, 0.0, 0.0]}))
    sim.advance(2.0)
    assert sim.flight_time == pytest.approx(2.0)
    assert sim.centre_of_mass()[1] @ sim.asteroid.surface.query(sim.centre_of_mass()[0]).normal[0] < 0.0


def test_a_bent_chassis_near_the_surface_stays_on_the_full_model():
    """Bent but momentarily still (no vibration kinetic energy), 0.1 m above the pole: frozen, it would
    not swing, but the real chassis would swing by more than its gap, so the fast path must not start."""
    low = {"initial.position": [0.0, 0.0, 255.2], "initial.velocity": [0.0, 0.0, -0.01],
           "initial.angular_velocity": [0.0, 0.0, 0.0]}
    sim = vibrating(moving=False, **low)
    gap = float(np.min(point_gaps(sim.model, sim.state.origin, sim.state.position)))
    ledger = sim.ledger()
    assert 0.02 < gap < vibration_amplitude(sim.model, ledger.membrane + ledger.bending)
    sim.advance(0.2)
    assert sim.flight_time == 0.0


@pytest.mark.parametrize("beyond", [False, True])
def test_the_ring_down_guard_is_each_points_swing_about_the_rest_pose(beyond):
    """No point of the rest shape, placed as the ring-down would place it, may come within the hand-back gap
    plus sqrt(2 E c_i) of the surface: here one point (the highest) is given all the compliance, just enough
    or just not enough to swing down to that gap, E the vibration (kinetic relative to the rigid motion plus
    elastic) energy."""
    sim = vibrating(shake=0.1)  # enough to need a ring-down
    flight = RigidProbe(sim.model, sim.state, sim.work)
    ledger = sim.ledger()
    energy = flight.removed + ledger.membrane + ledger.bending
    turn, rest_centre = rest_fit(flight)
    pose = flight.centre + (sim.probe.rest_position - rest_centre) @ turn.T
    gaps = point_gaps(sim.model, sim.state.origin, pose)
    top = int(np.argmax(np.where(np.isfinite(gaps), gaps, -np.inf)))
    room = gaps[top] - hand_back_gap(flight, sim.asteroid.spin_rate)
    compliance = np.zeros(sim.probe.n_points)
    compliance[top] = (room * (1.0 + (1e-6 if beyond else -1e-6))) ** 2 / (2.0 * energy)
    sim.model.point_compliance = compliance  # a stand-in compliance for this probe
    assert ring_down(flight) is not beyond
    assert (sim.flight_freeze > 0.0) is not beyond


def test_the_predicted_hop_uses_the_scenes_own_gravity():
    """Rising at 0.1 m/s: 2 v / g with the anchored field's pull below the probe; without gravity, no end near."""
    sim = vibrating()
    flight = RigidProbe(sim.model, sim.state, sim.work)
    centre = sim.state.origin + flight.centre
    normal = sim.asteroid.surface.query(centre).normal[0]
    g = -sim.exact_gravity.acceleration(centre[None])[0] @ normal  # the exact polyhedron, independently
    assert ballistic_flight_time(flight) == pytest.approx(2.0 * flight.velocity @ normal / g, rel=2e-3)
    free = vibrating(**{"asteroid.gravity.model": "uniform", "asteroid.gravity.uniform_acceleration": [0.0, 0.0, 0.0]})
    assert ballistic_flight_time(RigidProbe(free.model, free.state, free.work)) > 1e6  # above the pole: only the tiny centrifugal pull


def test_a_ring_down_setting_that_is_not_a_bool_is_refused_naming_the_field():
    with pytest.raises(ConfigError, match="integrator.ring_down"):
        load_scene(None, {"integrator.ring_down": "yes"})


def test_the_kept_flights_right_hand_side_is_the_full_one():
    """On the path the sample's right-hand side leaves the shell out and keeps the frozen shape's elastic
    energy: every ledger term must be what the full right-hand side gives at the written state."""
    sim = vibrating(moving=False)  # bent and still: the path starts with the bend frozen
    sim.advance(0.3)
    sim.advance(0.6)
    assert sim.flight is not None and sim.flight_time == pytest.approx(0.6)
    kept, contacts = sim.ledger(), sim.work.in_contact.copy()
    assert kept.membrane + kept.bending > 1e-3, "the frozen shape must be bent"
    sim._refresh()  # the full right-hand side, every point queried
    full = sim.ledger()
    for name in ("kinetic", "membrane", "bending", "gravitational", "centrifugal", "contact_spring"):
        assert getattr(kept, name) == pytest.approx(getattr(full, name), rel=1e-9, abs=1e-12), name
    np.testing.assert_array_equal(contacts, sim.work.in_contact)


def test_a_kept_flight_goes_on_only_while_the_state_and_jets_are_untouched():
    """The flight is kept from one advance to the next; a state written by a caller or new jets start a new
    one from the state, so the run is the one that freezes the probe afresh at every sample (to rounding)."""
    kept = Simulator(load_scene(None, HIGH))
    fresh = Simulator(load_scene(None, HIGH))
    flights = []
    for k in range(1, 16):
        fresh.fast_flight.kept = None  # the probe frozen afresh from the state at every sample
        for sim in (kept, fresh):
            if k == 5:
                sim.state.velocity[:] += [0.0, 0.02, 0.0]  # a caller pushes the whole probe
            if k == 10:
                sim.set_jets(np.tile([0.0, 0.0, 2.0], (sim.probe.n_blocks, 1)))
            sim.advance(0.1 * k)
        flights.append(kept.flight)
    assert all(f is not None for f in flights) and fresh.flight_time == pytest.approx(1.5)
    assert [flights[k] is flights[k - 1] for k in range(1, 15)] == [k not in (4, 9) for k in range(1, 15)]
    for a, b in zip(kept.centre_of_mass(), fresh.centre_of_mass()):
        np.testing.assert_allclose(a, b, rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(angular_momentum(kept), angular_momentum(fresh), rtol=1e-10, atol=1e-14)
    assert kept.ledger().balance == pytest.approx(fresh.ledger().balance, abs=1e-12)
    assert kept.ledger().jet_work > 0.0


def test_the_up_direction_from_the_rim_is_the_triangles_mean_normal():
    """The samples' chassis normal sums x_i x x_j over the rim's edges: the sum of every triangle's
    (x1 - x0) x (x2 - x0), for a crumpled chassis as for a flat one."""
    sim = vibrating(moving=False)
    sim.state.position += 0.05 * np.random.default_rng(4).standard_normal(sim.state.position.shape)
    x, tri = sim.state.position, sim.probe.shell.triangles
    normal = np.cross(x[tri[:, 1]] - x[tri[:, 0]], x[tri[:, 2]] - x[tri[:, 0]]).sum(axis=0)
    np.testing.assert_allclose(sim.up_direction(), normal / np.linalg.norm(normal), rtol=0.0, atol=1e-13)
    assert sim.model.rim_edges.shape[1] < len(tri) / 2  # the rim only


def on_the_path() -> Simulator:
    """The probe of ``HIGH`` two samples into a kept flight."""
    sim = Simulator(load_scene(None, HIGH))
    sim.advance(0.1)
    sim.advance(0.2)
    assert sim.flight is not None and sim.flight.current(sim.state)
    return sim


@pytest.mark.parametrize("field", ["origin", "position", "velocity", "block_centre", "block_velocity",
                                   "block_attitude", "block_rate", "spring", "integrals"])
def test_one_element_written_by_a_caller_ends_the_kept_flight(field):
    """A single element of any state array changed in place (by a tiny step, or to NaN) is seen; the same
    value written back is not."""
    sim = on_the_path()
    array = getattr(sim.state, field).reshape(-1)
    index = array.size // 2
    value = array[index]
    array[index] = value
    assert sim.flight.current(sim.state)
    array[index] = np.nextafter(value, np.inf)
    assert not sim.flight.current(sim.state)
    array[index] = np.nan
    assert not sim.flight.current(sim.state)
    array[index] = value
    assert sim.flight.current(sim.state)
    sim.state.time += 1e-9
    assert not sim.flight.current(sim.state)


def test_a_kept_flight_does_nothing_for_a_state_it_did_not_leave():
    """Flight.advance compares the state with its copy in the compiled call: after a caller's write it steps
    nothing and says so (None), and the simulator starts a new flight from the state."""
    sim = on_the_path()
    flight, time = sim.flight, sim.state.time
    centre, integrals = flight.body.centre.copy(), sim.state.integrals.copy()
    sim.state.velocity[0, 0] += 1e-9
    assert flight.advance(sim.state, time + 0.1) is None
    assert sim.state.time == time and np.array_equal(flight.body.centre, centre)
    np.testing.assert_array_equal(sim.state.integrals, integrals)
    sim.advance(time + 0.1)
    assert sim.flight is not None and sim.flight is not flight and sim.state.time == pytest.approx(time + 0.1)


def test_a_jet_or_a_new_state_object_ends_the_kept_flight():
    sim = on_the_path()
    sim.work.jet_force[0, 2] = 1e-12
    assert not sim.flight.current(sim.state)
    sim.work.jet_force[:] = 0.0
    assert sim.flight.current(sim.state)
    sim.state = sim.state.copy()
    assert not sim.flight.current(sim.state)


def test_refresh_recomputes_the_right_hand_side_of_a_state_it_did_not_write():
    """After advance the right-hand side is there (refresh has nothing to do); for a copy of the state put in
    its place, refresh computes it again: the same energies and contacts, from zeroed outputs."""
    sim = on_the_path()
    energies = sim.work.energies.copy()
    sim.work.energies[:] = 0.0
    sim.flight.refresh(sim.state)
    assert np.all(sim.work.energies == 0.0)
    sim.state = sim.state.copy()
    sim.work.in_contact[:] = 1
    sim.flight.refresh(sim.state)
    np.testing.assert_array_equal(sim.work.energies, energies)
    assert not sim.work.in_contact.any()
    assert sim.flight.current(sim.state)


def full_rhs_without_the_shell(sim) -> tuple:
    """:func:`evaluate` at copies of the state's arrays with the shell left out (:func:`empty_shell`) and no point
    queried (the full evaluation that :func:`frozen_rhs` stands in for on the path): the state arrays
    it writes (the bound points placed) and its outputs."""
    s, core = sim.state.copy(), sim.core
    shell = empty_shell(core.shell)
    work = Workspace(sim.model)
    evaluate(s.arrays(), np.full(sim.probe.n_points, np.inf), core._replace(shell=shell), sim.work.gravity,
             sim.work.jets, work.outputs, s.velocity, 0.0, work.in_contact)
    return s, work


@pytest.mark.parametrize("overrides", [{}, {"probe.blocks": "shell"}, {"asteroid.gravity.model": "point_mass"},
                                       {"asteroid.gravity.model": "uniform"}])
def test_the_samples_right_hand_side_is_the_full_one_without_the_shell_bit_for_bit(overrides):
    """frozen_rhs sums what evaluate sums, in its order: at a kept flight's state (bent, tumbling, jets on), the
    energies (the elastic ones the frozen shape's), the bound points' placing and the contacts are evaluate's
    without the shell, bit for bit; the outputs it leaves out are NaN, not stale numbers."""
    sim = vibrating(moving=False, **overrides)
    sim.set_jets(np.tile([0.0, 0.5, 1.0], (len(sim.work.jet_force), 1)))
    sim.advance(0.3)
    sim.advance(0.6)
    assert sim.flight is not None and sim.flight.current(sim.state)
    bent = sim.flight.elastic.copy()
    assert bent.sum() > 1e-3
    placed, work = full_rhs_without_the_shell(sim)
    # the bound points were put where evaluate puts them, from arbitrary values
    bound = sim.probe.point_block >= 0
    sim.state.position[bound] = np.nan
    sim.state.velocity[bound] = 0.0
    sim.state = sim.state.copy()  # refresh computes again
    sim.flight.refresh(sim.state)
    expected = work.energies.copy()
    expected[1:3] = bent
    np.testing.assert_array_equal(sim.work.energies, expected)
    for name in ("position", "velocity", "block_attitude", "block_rate"):
        np.testing.assert_array_equal(getattr(sim.state, name), getattr(placed, name), err_msg=name)
    np.testing.assert_array_equal(sim.work.rotations, work.rotations)
    np.testing.assert_array_equal(sim.work.in_contact, work.in_contact)
    np.testing.assert_array_equal(sim.work.penetration, work.penetration)
    assert np.all(np.isnan(sim.work.acc)) and np.all(np.isnan(sim.work.powers))


def test_the_compiled_rigid_write_is_the_rigid_motion():
    """RigidProbe.write against the rigid motion written out with NumPy and SciPy's rotations: positions
    c + R p, velocities v + w x (R p), block attitudes q * q0_b, block rates R_b^T (w + Omega)."""
    sim = vibrating()
    body = RigidProbe(sim.model, sim.state, sim.work)
    rng = np.random.default_rng(7)
    body.attitude[:] = Rotation.random(random_state=rng).as_quat(scalar_first=True)
    body.omega[:] = rng.normal(size=3) * 0.1
    body.velocity[:] = rng.normal(size=3) * 0.1
    body.centre[:] += rng.normal(size=3)
    body.write()
    s, spin = sim.state, np.array([0.0, 0.0, sim.asteroid.spin_rate])
    turn = Rotation.from_quat(body.attitude, scalar_first=True)
    w = turn.apply(body.omega) - spin
    np.testing.assert_allclose(s.position, body.centre + turn.apply(body.points), rtol=0.0, atol=1e-14)
    np.testing.assert_allclose(s.velocity, body.velocity + np.cross(w, turn.apply(body.points)), rtol=0.0,
                               atol=1e-14)
    np.testing.assert_allclose(s.block_centre, body.centre + turn.apply(body.blocks), rtol=0.0, atol=1e-14)
    np.testing.assert_allclose(s.block_velocity, body.velocity + np.cross(w, turn.apply(body.blocks)), rtol=0.0,
                               atol=1e-14)
    for b in range(sim.probe.n_blocks):
        block = turn * Rotation.from_quat(body.block_attitude0[b], scalar_first=True)
        np.testing.assert_allclose(s.block_attitude[b], block.as_quat(scalar_first=True, canonical=False),
                                   rtol=0.0, atol=1e-14)
        np.testing.assert_allclose(s.block_rate[b], block.inv().apply(w + spin), rtol=0.0, atol=1e-14)
    assert np.all(s.spring == 0.0)


def test_a_rigid_step_with_no_point_placed_moves_the_probe_as_one_that_queries_every_point():
    """High above the surface, jets on: steps whose broad phase rules every point out (no contact scratch written)
    and steps that place and query every point (none touches) move the rigid probe and book the jets' work bit for
    bit alike, the springs zero in both."""
    sim = Simulator(load_scene(None, HIGH))
    sim.set_jets(np.tile([0.3, 0.0, 1.0], (len(sim.work.jet_force), 1)))
    n = sim.probe.n_points
    runs = []
    for clearance in (np.inf, 0.0):
        body, stepper = RigidProbe(sim.model, sim.state, sim.work), RigidContact(sim.model, sim.work, FLIGHT_STEP)
        springs, integrals, bounds = np.full((n, 3), np.nan), np.zeros(3), np.zeros(n)
        for _ in range(20):
            bounds[:] = clearance
            motion = body.motion()._replace(springs=springs, clearance=bounds, integrals=integrals)
            status, done, _, contacts, _ = rigid_contact_steps(
                1, FLIGHT_STEP, 0.0, body.kernel_body(), motion, stepper.surroundings(), stepper.scratch,
                sim.work.events, 0)
            assert (status, done, contacts) == (OK, 1, 0)
        assert np.all(springs == 0.0)
        runs.append((body.centre, body.velocity, body.attitude, body.omega, integrals))
    assert runs[0][4][2] > 0.0, "the jets must do work"
    for lean, queried in zip(*runs):
        np.testing.assert_array_equal(lean, queried)


def test_a_non_finite_flight_stops_with_a_simulation_error():
    sim = on_the_path()
    sim.flight.body.velocity[0] = np.nan
    with pytest.raises(SimulationError, match="non-finite rigid-probe state"):
        sim.flight.advance(sim.state, 0.3)


def read_in_python(sim) -> dict:
    """What a sample reads of the simulator now, read in Python from its state (the reads the compiled
    ``sample_reads`` must equal bit for bit): the centre of mass and its speed, the contacts, and the chassis normal's (summed over the
    rim's edges with NumPy's dot products) component along the surface normal under the centre of mass."""
    s, surface = sim.state, sim.asteroid.surface
    com, velocity = sim.centre_of_mass()
    point, normal, scratch = np.empty(3), np.empty(3), np.empty((3, 3))
    contacts = contact_centroid(s.origin, s.position, sim.work.in_contact, point)
    surface.kernel(com, surface.kernel_args, normal, *scratch)
    start, end = sim.model.rim_edges
    a0, a1, a2 = s.position.take(start, axis=0).T
    b0, b1, b2 = s.position.take(end, axis=0).T
    up = np.array([a1.dot(b2) - a2.dot(b1), a2.dot(b0) - a0.dot(b2), a0.dot(b1) - a1.dot(b0)])
    up /= math.sqrt(up.dot(up))
    return {"com": com, "com_speed": math.sqrt(velocity.dot(velocity)), "contacts": contacts,
            "contact_point": point if contacts else com, "up_dot_normal": float(up.dot(normal))}


def test_every_sample_is_what_the_state_reads_then_bit_for_bit():
    """The samples' reads, computed where the right-hand side is refreshed (compiled, on the fast path inside the
    flight's call), are those read in Python from the state each sample leaves, bit for bit: in free fall, in
    contact, after the ring-down and on the path (the paper landing's first 14 s)."""
    sim = Simulator("configs/paper_silicone.yaml")
    interval, seen = sim.scene.simulation.sample_interval, set()
    while sim.state.time < 14.0:
        sim.advance(sim.state.time + interval)
        sample, expected = sim._samples[-1], read_in_python(sim)
        for key, value in expected.items():
            assert np.array_equal(sample[key], value), (sim.state.time, key, sample[key], value)
        seen.add("path" if sim.flight is not None else "contact" if sample["contacts"] else "full model")
    assert seen == {"full model", "contact", "path"}


def test_a_non_finite_centre_of_mass_stops_the_sample_naming_it():
    """Reads of a state whose centre of mass is not finite leave the surface unqueried (NaN normal), and the
    sample is refused, naming the centre of mass."""
    sim = on_the_path()
    s = sim.state
    position = np.full_like(s.position, np.nan)
    sample_reads(s.origin, position, s.velocity, s.block_centre, s.block_velocity, sim.work.in_contact,
                 sim.model.mass_shares, sim.model.rim_edges, sim.core.surface, sim.work.reads, sim.work.rim_ends)
    assert np.all(np.isnan(sim.work.reads[NORMAL:NORMAL + 3]))
    with pytest.raises(SimulationError, match="centre of mass is not finite"):
        sim._record_sample(sim.ledger())
