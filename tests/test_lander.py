"""The environment's fast rung: N rigid probes in one compiled call (flexland_env.dynamics.lander)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flexland_env.config import ContactParameters, load_scene
from flexland_env.dynamics import Simulator
from flexland_env.dynamics.lander import Landers, contact_candidates
from test_dynamics import flat_over_the_site

TILT = [math.cos(math.radians(4.0)), math.sin(math.radians(4.0)), 0.0, 0.0]  # 8 deg about x
#: a tilted, sliding touchdown 0.3 m above the pole of the built-in body: rim and blocks both touch
LANDING = {"probe.model": "rigid", "probe.edge_length": 0.15, "initial.position": [0.0, 0.0, 255.5],
           "initial.velocity": [0.02, 0.0, -0.05], "initial.attitude": TILT,
           "initial.angular_velocity": [0.0, 0.01, 0.0]}


@pytest.fixture(scope="module")
def simulator():
    return Simulator(load_scene(None, LANDING))


def run(landers, until, interval=0.5):
    """Advance probe 0 in steps of ``interval`` [s] to ``until``; its events and (time, com) samples."""
    events, track = [], []
    t = landers.time[0]
    while t < until - 1e-9:
        t = min(until, t + interval)
        events += landers.advance(t)[0]
        assert landers.failure(0) is None
        track.append(landers.centre_of_mass(0).copy())
    return events, np.array(track)


def test_the_candidates_hold_the_lowest_point_of_every_direction():
    rng = np.random.default_rng(1)
    shape = rng.normal(size=(300, 3)) * [1.0, 1.0, 0.1]
    radius = rng.uniform(0.0, 0.02, 300)
    keep = contact_candidates(shape, radius, margin=0.0)
    assert 3 < keep.size < 150
    for u in rng.normal(size=(200, 3)):
        u /= np.linalg.norm(u)
        lowest = np.argmax(shape @ u + radius)
        support = shape[keep] @ u + radius[keep]
        assert support.max() >= shape[lowest] @ u + radius[lowest] - 2e-3  # 4096 directions: within a sliver


def test_dropping_the_inner_points_changes_nothing_on_a_smooth_surface(simulator):
    """Every point (margin inf) against the hull points: bit for bit the same landing, as the inner
    points never reach the ground."""
    every = Landers(simulator, 1, margin=np.inf, dt_flight=0.0)
    hull = Landers(simulator, 1, dt_flight=0.0)
    assert hull.n_contact_points < 0.5 * every.n_contact_points
    hull.dt = every.dt  # the same step (the hull's own limit is larger)
    for landers in (every, hull):
        landers.reset(0, simulator.scene.initial)
    events_every, track_every = run(every, 45.0)
    events_hull, track_hull = run(hull, 45.0)
    assert len(events_every) >= 2  # touched down and bounced
    assert np.array_equal(track_every, track_hull)
    assert [e[1] for e in events_every] == [e[1] for e in events_hull]


def test_flight_steps_reach_the_same_touchdown_as_contact_steps(simulator):
    fixed = Landers(simulator, 1, dt_flight=0.0)  # every step the contact step
    flying = Landers(simulator, 1)
    for landers in (fixed, flying):
        landers.reset(0, simulator.scene.initial)
    events_fixed, _ = run(fixed, 40.0)
    events_flying, _ = run(flying, 40.0)
    first_fixed, first_flying = events_fixed[0], events_flying[0]
    assert first_fixed[0] == first_flying[0] == 1.0
    # touchdown within two contact steps, at the same place and energy (kick-drift's first-order error)
    assert abs(first_fixed[1] - first_flying[1]) < 2 * fixed.dt
    assert np.linalg.norm(first_fixed[2] - first_flying[2]) < 2e-3
    assert first_flying[3] == pytest.approx(first_fixed[3], rel=2e-3)


def one_point_restitution(restitution: float, step_fraction: float, phase: float) -> float:
    """Rebound speed over impact speed of one mass on the contact law's spring-dashpot (clipped, with
    the damping ratio that gives ``restitution`` exactly in continuous time), stepped by kick-drift
    at ``step_fraction`` of the undamped period, first touching ``phase`` of a step after a step starts.

    The explicit scheme's error at the dashpot's force jump on touchdown is first order in the step
    and depends on where in the step the touchdown falls."""
    damping = 2.0 * ContactParameters(restitution=restitution).damping_ratio  # omega = m = 1
    dt = step_fraction * 2.0 * math.pi
    depth, speed = -phase * dt, 1.0  # speed into the surface
    while depth > 0.0 or speed > 0.0:
        force = min(0.0, -(depth + damping * speed)) if depth > 0.0 else 0.0
        speed += dt * force
        depth += dt * speed
    return -speed / restitution


@pytest.mark.parametrize("restitution, safety", [(0.3, 0.5), (0.3, 0.2), (0.3, 0.05), (0.3, 0.02), (0.7, 0.5)])
def test_a_flat_drop_rebounds_as_kick_drift_does_on_one_spring_dashpot(restitution, safety):
    """Flat onto a plane without gravity at 0.3 m/s: the hull points share the mass by stiffness, so the
    probe should rebound like one mass on one spring-dashpot of the summed stiffness and damping,
    stepped alike: within the range that model spans over the touchdown's phase in a step (at the
    env's safety 0.5, 0.73-1.16 e at e = 0.3), and within 1% of e at the smallest step."""
    base = {"probe.material": "steel", "probe.model": "rigid", "asteroid.surface.model": "plane",
            "asteroid.gravity.model": "uniform", "asteroid.gravity.uniform_acceleration": [0.0, 0.0, 0.0],
            "integrator.safety": safety, "contact.restitution": restitution}
    scene = load_scene(None, {**base, **flat_over_the_site(base)})
    sim = Simulator(scene)
    landers = Landers(sim, 1)
    landers.reset(0, scene.initial)
    events, _ = run(landers, 1.0, interval=0.05)
    assert [e[0] for e in events] == [1.0, -1.0], "one touchdown, one lift-off"
    normal = sim.asteroid.surface.normal
    measured = landers.velocity[0] @ normal / 0.3 / restitution
    fraction = landers.dt * landers.stability["omega_translation"] / (2.0 * math.pi)
    spread = [one_point_restitution(restitution, fraction, phase) for phase in np.linspace(0.0, 1.0, 41)[:-1]]
    assert min(spread) - 2e-3 <= measured <= max(spread) + 2e-3
    if safety <= 0.02:
        assert measured == pytest.approx(1.0, abs=1e-2)


def test_probes_are_independent_of_each_other_and_of_the_threads(simulator):
    """Four probes on two threads, one of them blowing up: each equals its own single-probe run."""
    starts = [dict(LANDING, **{"initial.velocity": [0.02 * k, 0.0, -0.05]}) for k in range(4)]
    initials = [load_scene(None, s).initial for s in starts]
    together = Landers(simulator, 4, threads=2)
    for i, initial in enumerate(initials):
        together.reset(i, initial)
    together.jet_force[3] = [[0.0, 0.0, -1e5]] * 3  # drives probe 3 deep into the ground
    active, failures = np.ones(4, dtype=bool), []
    for k in range(1, 81):
        together.advance(0.5 * k, active=active)
        for i in np.flatnonzero(active):
            if together.failure(i) is not None:
                failures.append((i, together.failure(i).reason))
                active[i] = False
    assert len(failures) == 1 and failures[0][0] == 3 and "inside the surface" in failures[0][1]
    for i in range(3):
        alone = Landers(simulator, 1, threads=1)
        alone.reset(0, initials[i])
        for k in range(1, 81):
            alone.advance(0.5 * k)
        assert np.array_equal(alone.centre[0], together.centre[i])
        assert np.array_equal(alone.omega[0], together.omega[i])


def test_a_scene_with_a_flexible_probe_is_refused():
    with pytest.raises(ValueError, match="probe.model: rigid"):
        Landers(Simulator(load_scene(None, {"probe.edge_length": 0.15})), 2)
