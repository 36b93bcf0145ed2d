"""The environment's fast rung: N rigid probes in one compiled call (flexland_env.dynamics.steppers.landers)."""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest

from flexland_env.config import load_scene
from flexland_env.dynamics import Simulator
from flexland_env.dynamics.steppers.landers import Landers, contact_candidates
from flexland_env.dynamics.scenarios import LANDER_DROP, flat_drop, footprint, lander_flat_drop, one_point_spread
from flexland_env.dynamics.stability import damped_limit, rigid_time_step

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
    every = Landers(simulator.model, 1, margin=np.inf, dt_flight=0.0)
    hull = Landers(simulator.model, 1, dt_flight=0.0)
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
    fixed = Landers(simulator.model, 1, dt_flight=0.0)  # every step the contact step
    flying = Landers(simulator.model, 1)
    for landers in (fixed, flying):
        landers.reset(0, simulator.scene.initial)
    events_fixed, _ = run(fixed, 40.0)
    events_flying, _ = run(flying, 40.0)
    first_fixed, first_flying = events_fixed[0], events_flying[0]
    assert first_fixed[0] == first_flying[0] == 1.0
    # touchdown within two contact steps, at the same place (kick-drift's first-order error), and the same
    # bounce: the same energy at lift-off (the energy recorded at touchdown follows the first contact kick, whose
    # onset-weighted impulse stands for the contact since the touchdown: it depends on where that fell in the step)
    assert abs(first_fixed[1] - first_flying[1]) < 2 * fixed.dt
    assert np.linalg.norm(first_fixed[2] - first_flying[2]) < 2e-3
    assert events_fixed[1][0] == events_flying[1][0] == -1.0
    assert events_flying[1][3] == pytest.approx(events_fixed[1][3], rel=2e-3)


@pytest.mark.parametrize("restitution", [0.3, 0.7])
def test_one_mass_stepped_like_the_probe_rebounds_alike_wherever_the_touchdown_falls_and_at_second_order(restitution):
    # without the lead and the onset correction the rebound spans 0.80-1.10 e at 0.0456 of the period (e = 0.3) and
    # the span halves with the step; with them it spans 0.92-0.95 e, and span and error fall 3.5-3.9 times
    wide, narrow = one_point_spread(restitution, 0.0456), one_point_spread(restitution, 0.0228)
    assert np.ptp(wide) < 0.05, wide
    assert np.ptp(narrow) < 0.3 * np.ptp(wide), (wide, narrow)
    assert abs(narrow.mean() - 1.0) < 0.3 * abs(wide.mean() - 1.0), (wide, narrow)


def test_a_levelled_flat_drops_rebound_neither_depends_on_where_the_time_grid_falls_nor_stays_first_order():
    """The landers' flat drop, every point of the footprint touching at once, its time grid moved by quarter steps.
    Without the contact law's corrections the rebound spans 0.91-1.03 e at safety 0.5 and 0.95-1.01 e at half
    of it; with them 0.989-0.993 e, then 0.9987-0.9999 e."""
    spans = {}
    for safety in (0.5, 0.25):
        rebounds = [lander_flat_drop(safety, shift=shift, level=True)["rebound"] for shift in (0.0, 0.25, 0.5, 0.75)]
        spans[safety] = (np.ptp(rebounds), max(abs(r - 1.0) for r in rebounds))
    assert spans[0.5][0] < 0.01, spans
    assert spans[0.25][0] < 0.4 * spans[0.5][0], spans
    assert spans[0.25][1] < 0.4 * spans[0.5][1], spans


@functools.lru_cache
def converged_rebound(restitution: float) -> float:
    """The levelled flat drop's rebound [e] at a step a hundredth of the env's (safety 0.005): the probe's own value
    to 1e-4 (the rigid probe is not quite one mass: it converges to 1.002 e, the one-mass model to e)."""
    return lander_flat_drop(0.005, restitution, level=True)["rebound"]


@pytest.mark.parametrize("restitution, safety", [(0.3, 0.5), (0.3, 0.2), (0.3, 0.05), (0.3, 0.02), (0.7, 0.5)])
def test_a_flat_drop_rebounds_as_kick_drift_does_on_one_spring_dashpot(restitution, safety):
    """Flat onto a plane without gravity at 0.3 m/s, the footprint levelled: its points share the mass by
    stiffness, so the probe should rebound like one mass on one spring-dashpot of their summed stiffness and
    damping, stepped alike: the step's error (from the probe's converged rebound) within the range that model's
    error spans over the touchdown's phase in a step (at the env's safety 0.5, -1.5% to -0.8% at e = 0.3), and the
    rebound within 1% of e at the smallest step."""
    drop = lander_flat_drop(safety, restitution, level=True)
    assert drop["events"] == [1.0, -1.0], "one touchdown, one lift-off"
    error = drop["rebound"] - converged_rebound(restitution)
    spread = one_point_spread(restitution, drop["fraction"]) - 1.0
    assert spread.min() - 2e-3 <= error <= spread.max() + 2e-3, (drop, error, spread.min(), spread.max())
    if safety <= 0.02:
        assert drop["rebound"] == pytest.approx(1.0, abs=1e-2)


def test_the_led_dashpots_stable_step_holds_a_probe_resting_on_its_footprint():
    """Pressed onto the plane by 1 m/s^2, on the footprint alone: at 0.98 of the rigid rung's stable step for those
    points (rigid_time_step, with the led dashpots' limit) the probe comes to rest; at the limit of dashpots that
    do not lead (1.41 times longer) it chatters on the plane."""
    base = {**LANDER_DROP, "contact.restitution": 0.3}
    drop = flat_drop(base, 0.04, 0.0)
    normal = Simulator(load_scene(None, {**base, **drop})).asteroid.surface.normal
    sim = Simulator(load_scene(None, {**base, **drop, "asteroid.gravity.uniform_acceleration": list(-normal)}))
    limits = rigid_time_step(sim.probe, sim.scene.contact, footprint(sim))
    unled = damped_limit(max(limits["omega_translation"], limits["omega_rotation"]), limits["zeta_contact"])
    speeds = []
    for dt in (0.98 * limits["limit"], unled):
        landers = Landers(sim.model, 1, dt_flight=0.0)
        landers.dt = dt
        landers.reset(0, sim.scene.initial)
        landers.advance(3.0)
        assert landers.failure(0) is None
        touching = set(np.flatnonzero(landers.work.in_contact[0]))
        assert touching <= set(np.searchsorted(landers.candidates, footprint(sim)))
        speeds.append(abs(landers.velocity[0] @ normal))
    assert speeds[0] < 1e-9 < 1e-5 < speeds[1], speeds


def test_probes_are_independent_of_each_other_and_of_the_threads(simulator):
    """Four probes on two threads, one of them blowing up: each equals its own single-probe run."""
    starts = [dict(LANDING, **{"initial.velocity": [0.02 * k, 0.0, -0.05]}) for k in range(4)]
    initials = [load_scene(None, s).initial for s in starts]
    together = Landers(simulator.model, 4, threads=2)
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
        alone = Landers(simulator.model, 1, threads=1)
        alone.reset(0, initials[i])
        for k in range(1, 81):
            alone.advance(0.5 * k)
        assert np.array_equal(alone.centre[0], together.centre[i])
        assert np.array_equal(alone.omega[0], together.omega[i])


def test_a_probe_reset_with_another_contact_law_lands_as_the_landers_of_that_law(simulator):
    """Three probes of one landers object, two reset with the contact law of scenes whose regolith, restitution and
    friction differ: each lands bit for bit as a landers object built on its own scene (its contact step
    included); a scene that differs in more than its contact section is refused."""
    laws = [{}, {"contact.restitution": 0.15, "contact.friction": 0.4},
            {"contact.regolith_young_modulus": 2e7, "contact.restitution": 0.5}]
    models = [Simulator(load_scene(None, {**LANDING, **law})).model for law in laws]
    together = Landers(simulator.model, 3, threads=1)
    for i, model in enumerate(models):
        together.reset(i, simulator.scene.initial, None if i == 0 else model)
    for k in range(1, 61):
        together.advance(0.5 * k)
    assert len(set(together.contact_dt)) == 3  # the regolith sets the stable step
    tracks = set()
    for i, model in enumerate(models):
        alone = Landers(model, 1, threads=1)
        alone.reset(0, simulator.scene.initial)
        for k in range(1, 61):
            alone.advance(0.5 * k)
        assert alone.dt == together.contact_dt[i]
        assert np.array_equal(alone.centre[0], together.centre[i]) and np.array_equal(alone.omega[0], together.omega[i])
        tracks.add(tuple(alone.centre[0]))
    assert len(tracks) == 3, "the contact laws should land the probe differently"
    other = Simulator(load_scene(None, {**LANDING, "integrator.safety": 0.3})).model
    with pytest.raises(ValueError, match="more than its contact section"):
        together.reset(0, simulator.scene.initial, other)


def test_a_scene_with_a_flexible_probe_is_refused():
    with pytest.raises(ValueError, match="probe.model: rigid"):
        Landers(Simulator(load_scene(None, {"probe.edge_length": 0.15})).model, 2)
