"""The free-free compliance bound (flexland_env.dynamics.compliance) against the chassis' own modes and the
nonlinear full model."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

from flexland_env.config import load_scene
from flexland_env.dynamics import Simulator
from flexland_env.dynamics import compliance
from flexland_env.dynamics.compliance import point_compliance, reduced_coordinates, stiffness
from flexland_env.dynamics.metrics import contact_spells
from flexland_env.dynamics.steppers.fast_flight import rest_fit
from flexland_env.dynamics.steppers.rigid import RigidProbe

#: a coarse chassis far from any surface, in free space (no gravity) and without the fast path; the hinge bending,
#: whose position Hessian the modes below take (the Koiter bending's condensed compliance has its own test)
FREE = {"probe.bending": "hinge", "probe.edge_length": 0.15, "initial.position": [0.0, 0.0, 300.0],
        "initial.velocity": [0.0, 0.0, 0.0],
        "initial.angular_velocity": [0.0, 0.0, 0.0], "asteroid.gravity.model": "uniform",
        "asteroid.gravity.uniform_acceleration": [0.0, 0.0, 0.0], "integrator.fast_flight": False}


def modes(probe):
    """Elastic modes of the linearised chassis by a dense generalised eigen-decomposition (not the saddle-point
    solve of the module): omega^2 (nk,), mode shapes in q (nq, nk) mass-normalised, and the map T."""
    t, mass = (m.toarray() for m in reduced_coordinates(probe)[:2])
    k = t.T @ probe.shell.position_hessian(probe.shell.rest_positions).toarray() @ t
    lam, phi = scipy.linalg.eigh(0.5 * (k + k.T), mass)
    assert lam[5] < 1e-6 * lam[6], "six rigid-body modes first"
    return lam[6:], phi[:, 6:], t


@pytest.fixture(scope="module", params=["rigid", "shell"])
def chassis(request):
    probe = Simulator(load_scene(None, {**FREE, "probe.blocks": request.param})).probe
    return probe, point_compliance(probe), *modes(probe)


def test_no_vibration_of_energy_e_moves_a_point_beyond_the_bound(chassis):
    """Random vibrations (positions and velocities in random modes, energy E split into kinetic and elastic),
    followed in time by their modal solution: no vertex ever leaves sqrt(2 E c_i) of the rigid pose, and the
    elastic energy alone (the kinetic part left out) would not bound it."""
    probe, c, lam, phi, t = chassis
    nv, omega = probe.n_vertices, np.sqrt(lam)
    rng = np.random.default_rng(1)
    energy, worst, beyond_elastic = 0.3, 0.0, False
    for trial in range(40):
        weights = rng.standard_normal(len(lam)) * (rng.random(len(lam)) < (0.05 if trial % 2 else 1.0))
        amplitude = weights / omega  # modal amplitudes of energy 1/2 |weights|^2
        amplitude *= np.sqrt(2.0 * energy) / np.linalg.norm(weights)
        phase = rng.uniform(0.0, 2.0 * np.pi, len(lam)) if trial else np.full(len(lam), 0.5 * np.pi)  # all kinetic
        elastic_now = 0.5 * np.sum(lam * (amplitude * np.cos(phase)) ** 2)
        for time in rng.uniform(0.0, 50.0, 20):
            q = phi @ (amplitude * np.cos(omega * time + phase))
            u = np.linalg.norm((t @ q).reshape(nv, 3), axis=1)
            worst = max(worst, float(np.max(u / np.sqrt(2.0 * energy * c[:nv]))))
            beyond_elastic |= bool(np.any(u > np.sqrt(2.0 * elastic_now * c[:nv])))
    assert worst <= 1.0 + 1e-9
    assert beyond_elastic, "a vibration that is all kinetic now moves the points later"


def test_the_bound_is_attained_by_the_static_deflection_under_a_point_load(chassis):
    """A point load on a rim vertex along its most compliant direction, balanced by the rigid motion it would
    start: the deflection (summed over the modes) reaches sqrt(2 E c_i) exactly."""
    probe, c, lam, phi, t = chassis
    nv = probe.n_vertices
    rim = int(np.argmax(np.hypot(probe.rest_position[:nv, 0], probe.rest_position[:nv, 1])))
    rows = t[3 * rim:3 * rim + 3]  # (3, nq)
    block = (rows @ phi / lam) @ (rows @ phi).T  # T_i G T_i^T from the modes
    values, vectors = np.linalg.eigh(block)
    assert c[rim] == pytest.approx(values[-1], rel=1e-5)  # two routes; steel patches: K's condition ~1e12
    load = rows.T @ vectors[:, -1]
    q = phi @ ((phi.T @ load) / lam)  # unit load
    energy = 0.5 * np.sum(lam * (phi.T @ load / lam) ** 2)
    scale = np.sqrt(0.3 / energy)  # the load that stores 0.3 J
    assert vectors[:, -1] @ rows @ (scale * q) == pytest.approx(np.sqrt(2.0 * 0.3 * values[-1]), rel=1e-9)


def saddle_point_compliance(probe) -> np.ndarray:
    """c_i from the dense inverse of the saddle-point matrix [[K, M R], [R^T M, 0]], whose top-left block is G
    (the dense route, against which the module's band solve is checked)."""
    t, mass, rigid = reduced_coordinates(probe)
    mr = mass @ rigid
    saddle = np.block([[stiffness(probe, t).toarray(), mr], [mr.T, np.zeros((6, 6))]])
    t = t.toarray().reshape(probe.n_vertices, 3, -1)
    g = np.linalg.inv(saddle)[:-6, :-6]
    return np.linalg.eigvalsh(t @ g @ t.transpose(0, 2, 1))[:, -1]


def held_condition(probe) -> float:
    """omega_max^2 / omega_1^2 of the chassis with the band route's six coordinates held (the pivoted QR of R^T, as
    :func:`point_compliance` holds them), by a dense generalised eigen-decomposition of K_c and M_c."""
    t, mass, rigid = reduced_coordinates(probe)
    kept = np.setdiff1d(np.arange(t.shape[1]), scipy.linalg.qr(rigid.T, mode="r", pivoting=True)[1][:6])
    k, m = stiffness(probe, t).toarray()[np.ix_(kept, kept)], mass.toarray()[np.ix_(kept, kept)]
    lam = scipy.linalg.eigh(k, m, eigvals_only=True)
    return lam[-1] / lam[0]


@pytest.mark.parametrize("edge", [0.15, None])
def test_the_band_route_agrees_with_the_dense_saddle_point_inverse(chassis, edge):
    """Every vertex's c_i, the six coordinates held and a band solve, against the dense saddle-point inverse, on
    the coarse chassis and the default 0.1 m one, to round-off at the condition number of the matrix the band route
    factorises, the held chassis' K_c: omega_max^2 / omega_1^2 of the chassis on its six held coordinates, whose
    lowest frequency is about 3 times below the free chassis' (measured 2.4-13 eps times it: 2-3e-9 with rigid
    blocks, 1-5e-5 with the steel shell patches, the dense reference itself far closer: 2e-10 of an extended-precision
    refinement on the steel patches' worst vertices); the blocks' own mass points get 0."""
    probe, c = chassis[:2]
    if edge is None:
        probe = Simulator(load_scene(None, {**FREE, "probe.blocks": "rigid" if probe.n_blocks else "shell",
                                            "probe.edge_length": 0.1})).probe
        c = point_compliance(probe)
    nv = probe.n_vertices
    reference = saddle_point_compliance(probe)
    assert np.all(c[nv:] == 0.0) and len(c) == probe.n_points
    assert np.max(np.abs(c[:nv] / reference - 1.0)) < 30.0 * np.finfo(float).eps * held_condition(probe)


@pytest.mark.parametrize("blocks", ["rigid", "shell"])
def test_with_the_koiter_directors_the_compliance_is_the_condensed_chassis(blocks):
    """With the Koiter bending the band route (the director angles among its coordinates) gives the compliance of
    the condensed stiffness, the Schur complement of the director block the dynamics see, from a dense
    eigen-decomposition of it: to round-off (1.7e-11 with rigid blocks, 2e-8 with the steel patches); the
    directors held instead, the chassis is stiffer and its c_i (0.59-0.92 of the condensed) no bound."""
    probe = Simulator(load_scene(None, {**FREE, "probe.bending": "koiter", "probe.blocks": blocks})).probe
    nd, nv, shell = len(compliance.director_dofs(probe)), probe.n_vertices, probe.shell
    assert nd > 0
    t, mass = (m.toarray() for m in reduced_coordinates(probe)[:2])
    t, mass = t[:, :-nd], mass[:-nd, :-nd]

    def modal(hessian):
        k = t.T @ hessian @ t
        lam, phi = scipy.linalg.eigh(0.5 * (k + k.T), mass)
        assert lam[5] < 1e-6 * lam[6], "six rigid-body modes first"
        shapes = (t @ phi[:, 6:]).reshape(nv, 3, -1)
        return np.linalg.eigvalsh(np.einsum("iak,k,ibk->iab", shapes, 1.0 / lam[6:], shapes))[:, -1]

    c = point_compliance(probe)[:nv]
    assert np.max(np.abs(c / modal(shell.condensed_hessian(shell.rest_positions, dense=True)) - 1.0)) < 1e-6
    assert np.all(modal(shell.position_hessian(shell.rest_positions).toarray()) < c)


def test_a_chassis_with_a_mechanism_beside_the_rigid_modes_is_refused(chassis, monkeypatch):
    """A free vertex cut loose from the shell along z (its row and column of K zero): a seventh zero-energy mode, no
    support of six coordinates makes K positive definite, and the error says so."""
    probe = chassis[0]
    whole = compliance.stiffness
    loose = 3 * int(np.flatnonzero(probe.point_block[:probe.n_vertices] < 0)[0]) + 2  # its first free vertex's z

    def cut(probe, t):
        k = whole(probe, t).tolil()
        k[loose, :] = 0.0
        k[:, loose] = 0.0
        return k.tocsr()

    monkeypatch.setattr(compliance, "stiffness", cut)
    with pytest.raises(np.linalg.LinAlgError, match="mechanism beside the six rigid-body modes"):
        point_compliance(probe)


def test_the_chassis_after_the_paper_lift_off_swings_within_the_bound():
    """The full model (geometrically nonlinear shell, rigid blocks) just after the paper landing's lift-off
    (0.62 J of vibration, the rim bent by more than the chassis' thickness): for 1.5 s every vertex stays
    within sqrt(2 E c_i) of the rest shape best fitted to its pose, E the vibration energy at the start. On the
    synthetic body, whose lift-off leaves that much vibration (the radar model's 0.28 J). The first contact spell
    (its touches and leaves, two of each on the footprint-conforming mesh) is over by 10 s, and nothing touches
    while the swing is watched."""
    sim = Simulator(load_scene("configs/paper_silicone.yaml", {"integrator.ring_down": False,
                                                               "asteroid.shape": "synthetic-bennu-top"}))
    sim.run(10.0)
    spells, events = contact_spells(sim.events), len(sim.events)
    assert len(spells) == 1 and spells[0][1] is not None and not sim.work.in_contact.any(), \
        "off the surface after the first contact spell"
    s, nv = sim.state, sim.probe.n_vertices

    def swing() -> np.ndarray:
        flight = RigidProbe(sim.model, sim.state, sim.work)
        turn, rest_centre = rest_fit(flight)
        pose = flight.centre + (sim.probe.rest_position - rest_centre) @ turn.T
        return np.linalg.norm(s.position[:nv] - pose[:nv], axis=1)

    ledger = sim.ledger()
    energy = RigidProbe(sim.model, sim.state, sim.work).removed + ledger.membrane + ledger.bending
    reach = np.sqrt(2.0 * energy * sim.point_compliance[:nv])
    assert energy > 0.3 and swing().max() > sim.scene.probe.thickness, "a large vibration"
    worst, flown = 0.0, sim.flight_time
    while sim.state.time < 11.5 - 1e-9:
        sim.advance(sim.state.time + 0.05)
        worst = max(worst, float(np.max(swing() / reach)))
    assert len(sim.events) == events, "no contact while the swing is watched"
    assert sim.flight_time == flown and worst < 1.0  # the full model all along; measured 0.21
