"""The coarse chassis meshes (0.2-0.4 m edges) downstream of the mesh: the probe model's rigid blocks, the
stability limits, the shell's rest data (hinge and Koiter), and short landings.

Independent checks: the blocks' union mass properties against the kinetic energy of the union turning
rigidly (point masses plus the steel cylinder, summed directly); the shell's forces against finite
differences of its energy; the energy ledger of each landing (its balance against the energy dissipated).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from flexland_env.config import load_scene
from flexland_env.dynamics import Simulator
from flexland_env.dynamics.metrics import contact_spells
from flexland_env.dynamics.scenarios import flat_drop
from flexland_env.probe.shell import DiscreteShell
from flexland_env.rotations import rotation_matrix

COARSE = [0.2, 0.3, 0.4]


def _probe(edge: float):
    return Simulator(load_scene(None, {"probe.edge_length": edge})).probe


@pytest.mark.parametrize("edge", COARSE)
def test_the_rigid_blocks_carry_their_footprints_and_the_union_turns_as_its_parts(edge):
    probe = _probe(edge)
    chassis = probe.chassis
    assert math.fsum(probe.point_mass) == 118.0
    rng = np.random.default_rng(7)
    for b, footprint in enumerate(chassis.block_vertices):
        assert probe.block_mass[b] == pytest.approx(74.0 / 3.0 + chassis.chassis_masses[footprint].sum(), rel=1e-14)
        members = np.flatnonzero(probe.point_block == b)
        assert set(members) == set(footprint) | {probe.n_vertices + b}
        # 1/2 w.I w of the union about its centre, from the principal moments and the attitude ...
        axes = rotation_matrix(probe.block_rest_attitude[b])  # block frame -> probe frame
        inertia = axes @ np.diag(probe.block_inertia[b]) @ axes.T
        centre = probe.block_rest_centre[b]
        for omega in rng.standard_normal((3, 3)):
            # ... against the parts turning about it: the chassis points and the cylinder (own inertia + its mass)
            arms = probe.rest_position[footprint] - centre
            parts = 0.5 * (chassis.chassis_masses[footprint] * (np.cross(omega, arms) ** 2).sum(axis=1)).sum()
            cylinder = probe.rest_position[probe.n_vertices + b] - centre
            parts += 0.5 * omega @ chassis.block_inertia @ omega
            parts += 0.5 * chassis.block_masses[b] * (np.cross(omega, cylinder) ** 2).sum()
            assert 0.5 * omega @ inertia @ omega == pytest.approx(parts, rel=1e-12)


def test_the_stable_step_grows_with_the_edge():
    limits = [Simulator(load_scene(None, {"probe.edge_length": edge, "integrator.fast_flight": False})).stability
              for edge in (0.15, *COARSE)]
    shell = [s["shell"] for s in limits]
    assert all(math.isfinite(s["limit"]) and s["limit"] > 0 for s in limits)
    # the damped shell's limit grows about as the edge squared (overdamped top modes): at least linearly
    assert shell == sorted(shell) and shell[-1] / shell[0] > 0.4 / 0.15, shell


@pytest.mark.parametrize("bending", ["hinge", "koiter"])
@pytest.mark.parametrize("edge", COARSE)
def test_the_shell_rest_data_at_a_coarse_mesh(edge, bending):
    """At rest no energy and no force; bent, the forces are minus the energy's gradient (central differences);
    the mesh is a disk (Euler characteristic 1) whose every interior edge is a hinge."""
    chassis = _probe(edge).chassis
    v, t = chassis.vertices, chassis.triangles
    options = {"bending": "koiter", "midedge": "average"} if bending == "koiter" else {}
    shell = DiscreteShell(v, t, "silicone_rubber", 0.02, **options)
    edges = np.unique(np.sort(t[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1), axis=0)
    assert len(v) - len(edges) + len(t) == 1
    boundary = np.count_nonzero(np.isclose(np.hypot(v[:, 0], v[:, 1]), 1.0))
    assert len(shell.hinge_rest_phi) == len(edges) - boundary
    assert shell.energy(v) == 0.0 and np.abs(shell.forces(v)).max() < 1e-9
    rng = np.random.default_rng(3)
    bent = v + 0.01 * rng.standard_normal(v.shape)
    forces = shell.forces(bent)
    step = 1e-7
    for i in rng.choice(v.size, 12, replace=False):
        plus, minus = bent.copy(), bent.copy()
        plus.flat[i] += step
        minus.flat[i] -= step
        derivative = (shell.energy(plus) - shell.energy(minus)) / (2 * step)
        assert -forces.flat[i] == pytest.approx(derivative, rel=1e-5, abs=1e-6 * np.abs(forces).max())


@pytest.mark.parametrize("edge", COARSE)
def test_a_flat_drop_at_a_coarse_mesh_rebounds_and_balances(edge):
    base = {"probe.edge_length": edge, "integrator.fast_flight": False}
    sim = Simulator(load_scene(None, {**base, **flat_drop(base, 0.05, 0.5)}))
    impact = 0.5 * sim.probe.total_mass * 0.5**2
    sim.run(0.6)
    ledger = sim.ledger()
    spells = contact_spells(sim.events)
    assert len(spells) == 1 and spells[0][1] is not None  # touched down and lifted off
    assert np.isfinite(sim.state.position).all() and np.isfinite(sim.state.velocity).all()
    assert 0.0 < ledger.kinetic < 0.2 * impact
    dissipated = ledger.material_dissipation + ledger.collision_dissipation
    assert 0.7 * impact < dissipated < 1.1 * impact
    assert abs(ledger.balance) < 1e-4 * dissipated, ledger.balance


@pytest.mark.parametrize("edge", COARSE)
def test_the_papers_first_contact_at_a_coarse_mesh(edge):
    """The paper's scene from release through the first rebound (fast path, damped kick and kick-drift). It lands
    on the Bennu radar model, whose surface lies 4.2 m below the chassis at release: first contact at 8.4228 s on
    the default 0.1 m mesh (docs/PAPER.md); a coarser mesh moves it by its rim's shape alone, milliseconds."""
    sim = Simulator(load_scene("paper_silicone", {"probe.edge_length": edge}))
    metrics = sim.run(11.2)
    ledger = sim.ledger()
    assert metrics.first_contact_time == pytest.approx(8.42, abs=0.01)
    assert 0.3 < metrics.rebound_kinetic_energy < 1.5
    dissipated = ledger.material_dissipation + ledger.collision_dissipation
    assert abs(ledger.balance) < 2e-3 * dissipated, ledger.balance
