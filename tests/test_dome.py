"""The flexible dome (the paper's Fig. 11 "straw hat"): scene field, curved rest mesh, its physics.

Independent references: the sphere the cap lies on, its area pi (a^2 + H^2); zero internal force
at the curved rest shape; the mechanical energy of a free, undamped, tumbling dome (kick-drift,
no contact); Reissner's stiffness of a spherical shell under a point load at its apex,
``k = 4 E h^2 / (R sqrt(3 (1 - nu^2)))`` (Reissner 1946; e.g. Vella et al., Proc. R. Soc. A 468,
2012, Eq. 1.1); and the Fig. 11 run of ``flexland reproduce-paper`` on its quick path.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from flexland_env.config import ConfigError, load_scene
from flexland_env.dynamics import Simulator
from flexland_env.probe.chassis import (
    CHASSIS_RADIUS,
    cap_sphere_radius,
    dome_mesh,
    make_chassis,
    mesh_quality,
)
from flexland_env.probe.materials import material
from flexland_env.probe.shell import DiscreteShell
from flexland_env.probe.structure import ShellStructure

ROOT = Path(__file__).resolve().parents[1]


# ---------------------------------------------------------------------------------------- scene field
@pytest.mark.parametrize("overrides, message", [
    ({"probe.shape": "cone"}, "probe.shape='cone': must be one of ['disk', 'dome']"),
    ({"probe.shape": "dome"}, "probe.dome_height=None: must be a number in (0, 1] m"),
    ({"probe.shape": "dome", "probe.dome_height": 0.0}, "probe.dome_height=0.0"),
    ({"probe.shape": "dome", "probe.dome_height": 1.5}, "probe.dome_height=1.5"),
    ({"probe.shape": "dome", "probe.dome_height": True}, "probe.dome_height=True"),
    ({"probe.dome_height": 0.3}, "probe.dome_height=0.3: must be left out unless probe.shape is dome"),
])
def test_a_wrong_shape_field_names_the_field_and_what_is_allowed(overrides, message):
    with pytest.raises(ConfigError) as error:
        load_scene(None, overrides)
    assert message in str(error.value)


def test_the_dome_scene_builds_a_curved_chassis():
    scene = load_scene(ROOT / "configs" / "paper_dome.yaml")
    assert (scene.probe.shape, scene.probe.dome_height) == ("dome", 0.3)
    sim = Simulator(scene)
    assert sim.probe.chassis.dome_height == 0.3
    assert sim.probe.rest_position[: sim.probe.n_vertices, 2].max() == pytest.approx(0.3, abs=1e-12)


# ---------------------------------------------------------------------------------------- rest mesh
@pytest.mark.parametrize("height", [0.1, 0.3, 1.0])
def test_the_dome_mesh_lies_on_its_sphere_with_its_rim_on_the_rim_circle(height):
    vertices, triangles = dome_mesh(CHASSIS_RADIUS, height, 0.1)
    sphere = cap_sphere_radius(CHASSIS_RADIUS, height)
    centre = np.array([0.0, 0.0, height - sphere])
    assert np.abs(np.linalg.norm(vertices - centre, axis=1) - sphere).max() < 1e-12
    rim = vertices[:, 2] == 0.0
    assert rim.sum() > 30 and np.allclose(np.hypot(vertices[rim, 0], vertices[rim, 1]), CHASSIS_RADIUS, atol=1e-12)
    assert vertices[:, 2].min() >= 0.0 and vertices[:, 2].max() == pytest.approx(height, abs=1e-12)
    p = vertices[triangles]
    outward = np.einsum("ij,ij->i", np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), p.mean(axis=1) - centre)
    assert np.all(outward > 0.0)
    quality = mesh_quality(vertices, triangles)
    assert quality.min_angle > 30.0 and quality.max_edge < 1.5 * 0.1


@pytest.mark.parametrize("height", [0.3, 1.0])
def test_the_dome_area_converges_to_the_caps_and_its_masses_are_exact(height):
    """The cap's area is pi (a^2 + H^2); the inscribed mesh is smaller, by O(edge^2)."""
    exact = math.pi * (CHASSIS_RADIUS**2 + height**2)
    errors = []
    for edge in (0.15, 0.075):
        chassis = make_chassis(edge, dome_height=height)
        area = DiscreteShell(chassis.vertices, chassis.triangles, "silicone_rubber", 0.02).rest_areas.sum()
        errors.append((exact - area) / exact)
        assert math.fsum(chassis.chassis_masses) == 44.0
        assert math.fsum(chassis.block_vertex_masses) == 74.0 and math.fsum(chassis.block_masses) == 74.0
    assert 0.0 < errors[1] < errors[0] / 3.0 and errors[1] < 5e-3, errors


def test_the_blocks_sit_on_the_dome():
    """Each block's top is flush with the cap's top surface above its centre (0.6 m out)."""
    chassis = make_chassis(0.1, dome_height=0.3)
    sphere = cap_sphere_radius(CHASSIS_RADIUS, 0.3)
    surface = math.sqrt(sphere**2 - 0.6**2) - (sphere - 0.3)
    top = chassis.block_centres[:, 2] + 0.5 * chassis.block_height
    assert np.allclose(top, surface + 0.5 * chassis.thickness, atol=1e-12)
    for footprint, centre in zip(chassis.block_vertices, chassis.block_centres):
        assert len(footprint) >= 3
        assert np.all(np.hypot(*(chassis.vertices[footprint, :2] - centre[:2]).T) <= chassis.block_radius * (1 + 1e-12))


def test_the_curved_rest_shape_is_in_equilibrium():
    """Zero internal force at the dome's rest shape; a shell with the flat disk as rest shape pushes hard there."""
    chassis = make_chassis(0.1, dome_height=0.3)
    dome = DiscreteShell(chassis.vertices, chassis.triangles, "silicone_rubber", 0.02)
    # the same mesh pressed flat (its vertices' x and y kept) as the rest shape
    source = DiscreteShell(np.column_stack([chassis.vertices[:, :2], np.zeros(len(chassis.vertices))]),
                           chassis.triangles, "silicone_rubber", 0.02)
    at_rest = np.abs(dome.forces(chassis.vertices)).max()
    bent = np.abs(source.forces(chassis.vertices)).max()
    assert np.abs(dome.hinge_rest_phi).max() > 0.04  # the rest hinges are bent
    assert dome.energy(chassis.vertices) < 1e-20
    assert bent > 1.0 and at_rest < 1e-10 * bent, (at_rest, bent)


# ---------------------------------------------------------------------------------------- dynamics
def _tumbling_dome(safety: float) -> tuple[float, float, float]:
    """A free, undamped dome spinning at 1.8 rad/s, 0.4 s of kick-drift at ``safety`` times its stable step:
    (initial energy, largest change of the mechanical energy, swing of the elastic energy) [J]."""
    scene = load_scene(ROOT / "configs" / "paper_dome.yaml", {
        "probe.edge_length": 0.15, "probe.loss_time": 0.0, "integrator.fast_flight": False,
        "integrator.safety": safety, "asteroid.gravity.model": "uniform",
        "asteroid.gravity.uniform_acceleration": [0.0, 0.0, 0.0], "asteroid.rotation_period": 1e15,
        "initial.position": [0.0, 0.0, 400.0], "initial.velocity": [0.0, 0.0, 0.0],
        "initial.angular_velocity": [1.5, 0.0, 1.0]})
    sim = Simulator(scene)
    start = sim.ledger().kinetic  # at rest shape: no elastic energy
    energies, elastic = [], []
    for k in range(40):
        sim.advance((k + 1) * 0.01)
        ledger = sim.ledger()
        assert ledger.material_dissipation == 0.0 and ledger.collision_dissipation == 0.0
        energies.append(ledger.kinetic + ledger.membrane + ledger.bending)
        elastic.append(ledger.membrane + ledger.bending)
    return start, float(np.abs(np.array(energies) - start).max()), max(elastic) - min(elastic)


def test_a_free_undamped_tumbling_dome_conserves_its_energy():
    """No gravity, no spin of the frame, no contact, no material damping: the mechanical energy
    (kinetic + membrane + bending) is conserved to the first-order error of kick-drift (symplectic
    Euler): measured 3.6e-3 J of 57.8 J at 1.3 ms, halving with the step, while the spin moves 0.55 J
    in and out of the shell."""
    total, error, swing = _tumbling_dome(0.5)
    _, finer, _ = _tumbling_dome(0.25)
    assert swing > 0.1  # the spin loads the shell: energy moves between kinetic and elastic
    assert error < 1e-4 * total and error < 0.01 * swing, (error, total, swing)
    assert 1.8 < error / finer < 2.2, (error, finer)  # first order in the step


@pytest.mark.parametrize("edges", [(0.04, 0.03)])
def test_the_domes_point_load_stiffness_approaches_reissners(edges):
    """A clamped 0.3 m dome (sphere radius 1.82 m, 2 cm, 1 MPa, Poisson 0.4) under a small load at its apex.

    The bending length sqrt(R h) / (12 (1 - nu^2))^(1/4) is 0.11 m, the clamped rim 10 of them
    away: Reissner's infinite-shell stiffness applies. Measured k / k_Reissner 0.870, 0.896,
    0.912, 0.926 at 0.06, 0.04, 0.03, 0.02 m edges (a fit a - c e^p of the four: limit 0.97);
    held here: rising with refinement and within 12% at 0.03 m (a wrong bending or membrane
    constant by a factor 2 moves k by 41%: k ~ sqrt(D * membrane stiffness)).
    """
    young, nu, h, height = 1e6, 0.4, 0.02, 0.3
    chassis_material = dataclasses.replace(material(young), poisson_ratio=nu)
    sphere = cap_sphere_radius(CHASSIS_RADIUS, height)
    reissner = 4.0 * young * h**2 / (sphere * math.sqrt(3.0 * (1.0 - nu**2)))
    ratios = []
    for edge in edges:
        vertices, triangles = dome_mesh(CHASSIS_RADIUS, height, edge)
        structure = ShellStructure(DiscreteShell(vertices, triangles, chassis_material, h))
        structure.pin(np.flatnonzero(vertices[:, 2] == 0.0))
        apex = int(np.argmax(vertices[:, 2]))
        load = 1e-4 * reissner * h  # a deflection of 1e-4 thicknesses: linear
        structure.add_load([apex], [0.0, 0.0, -load])
        deflection = -structure.solve_static(tol=1e-14).displacements[apex, 2]
        ratios.append(load / deflection / reissner)
    assert ratios[0] < ratios[1] < 1.0 and abs(ratios[1] - 1.0) < 0.12, ratios


def test_fig11_on_the_quick_path(tmp_path):
    """The dome falls on the radar model (when present), deforms and leaves; the ledger balances;
    the rerun recording holds the deforming chassis; the figure has its CSVs."""
    pytest.importorskip("rerun", reason="rerun recordings need the viz extra: pip install -e .[viz]")
    from flexland_env.paper import reproduce as paper

    from flexland_env.recording.readback import summarise

    body, label = paper.resolve_body(None)
    recording = tmp_path / "dome.rrd"
    dome = paper.run_dome(True, body, paper.RunCache(tmp_path / "cache"), recording)
    summary, series = dome["summary"], dome["series"]
    assert summary["stop"] == "rebound clear" and summary["first_contact_time"] is not None
    dissipated = summary["material_dissipation_j"] + summary["collision_dissipation_j"]
    assert dissipated > 1.0 and abs(summary["ledger_balance_j"]) < 1e-3 * dissipated
    assert series["deformation_max_m"][0] < 1e-9 and series["rise_m"][0] == pytest.approx(0.3, abs=1e-9)
    assert summary["largest_deformation_m"] > 0.02 and summary["smallest_rise_m"] < 0.3 - 0.02
    assert 0.0 < summary["centre_of_mass_rebound_energy_j"] <= summary["rebound_kinetic_energy"]
    frames = summarise(recording)["/dome/probe/chassis"]["frames"]
    assert frames == len(series["time_s"])
    paper.write_fig11(dome, label, tmp_path, "paper_quick_")
    for name in ("paper_quick_fig11_dome.png", "paper_quick_fig11_dome.csv", "paper_quick_fig11_dome_snapshots.csv"):
        assert (tmp_path / name).is_file(), name
    again = paper.run_dome(True, body, paper.RunCache(tmp_path / "cache"), recording)  # served from the cache
    assert again["summary"]["wall_s"] == summary["wall_s"]
