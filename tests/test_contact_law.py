"""The contact law over the chassis (contact.law, contact.damping_mass): a pressure law whose patches keep their
stiffness and damping whatever the mesh, the per-point law, the dampers' mass, and their validation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flexland_env.config import ConfigError, ProbeConfig, load_scene
from flexland_env.contact import ContactParameters, hertz_secant_stiffness
from flexland_env.dynamics.scenarios import lander_flat_drop
from flexland_env.dynamics.stability import contact_max_frequency, plane_contact_stiffness
from flexland_env.probe.model import build_probe_model


def model(edge: float, law: str = "area", damping_mass: str = "shared", blocks: str = "rigid"):
    contact = ContactParameters(law=law, damping_mass=damping_mass)
    return build_probe_model(ProbeConfig(edge_length=edge, blocks=blocks), contact), contact


def mask_of(probe, vertices) -> np.ndarray:
    mask = np.zeros(probe.n_points, dtype=bool)
    mask[vertices] = True
    return mask


def footprint_patches(probe, contact) -> list[tuple[float, float, float]]:
    """Per block: its footprint's summed normal stiffness [N/m] and damping [N s/m] on a plane and the block's mass
    [kg]."""
    out = []
    for b, vertices in enumerate(probe.chassis.block_vertices):
        mask = mask_of(probe, vertices)
        k = plane_contact_stiffness(probe, contact, mask)
        c = 2.0 * contact.damping_ratio * np.sqrt(k * probe.contact_mass[mask])
        out.append((math.fsum(k), math.fsum(c), float(probe.block_mass[b])))
    return out


def lumped_areas(chassis) -> np.ndarray:
    """Each vertex's lumped area [m^2] (a third of each of its triangles' areas), from the chassis' vertices."""
    p = chassis.vertices[chassis.triangles]
    area = 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)
    per_vertex = np.zeros(len(chassis.vertices))
    for corner in range(3):
        np.add.at(per_vertex, chassis.triangles[:, corner], area / 3.0)
    return per_vertex


def plane_hertz(probe, contact, mask) -> np.ndarray:
    return np.array([hertz_secant_stiffness(e, math.inf, contact.point_radius, contact.reference_penetration)
                     for e in probe.e_star[mask]])


def test_the_area_laws_footprint_patches_keep_their_stiffness_and_damping_ratio_on_every_mesh():
    """A block's footprint is its flat steel bottom: kappa pi r_b^2 on any mesh (to round-off), while the per-point
    law's patch grows with the footprint's vertex count. Its damping is 2 zeta sqrt(K M_b): the patch keeps its
    damping ratio; M_b holds the chassis' mass over the footprint (its lumped vertex area's), so between meshes the
    damping follows sqrt(M_b), within 2%."""
    patches, expected = {}, {}
    for edge in (0.15, 0.1, 0.05):
        probe, contact = model(edge)
        first = probe.chassis.block_vertices[0][:1]
        k_steel = plane_hertz(probe, contact, mask_of(probe, first))[0]
        expected[edge] = k_steel * math.pi * probe.chassis.block_radius ** 2 / contact.reference_area
        patches[edge] = footprint_patches(probe, contact)
        for k, c, m in patches[edge]:
            assert k == pytest.approx(expected[edge], rel=1e-12), edge
            assert c == pytest.approx(2.0 * contact.damping_ratio * math.sqrt(k * m), rel=1e-12), edge
    assert expected[0.15] == expected[0.1] == expected[0.05]
    for edge in (0.15, 0.05):
        for (k, c, m), (k0, c0, m0) in zip(patches[edge], patches[0.1]):
            assert c / c0 == pytest.approx(math.sqrt(m / m0), rel=1e-12)
            assert abs(c / c0 - 1.0) < 0.02, (edge, c, c0)
    per_point = {edge: (footprint_patches(*model(edge, "per_point")),
                        [len(v) for v in model(edge)[0].chassis.block_vertices]) for edge in (0.1, 0.05)}
    for b in range(3):
        ratio = per_point[0.05][0][b][0] / per_point[0.1][0][b][0]
        assert ratio == pytest.approx(per_point[0.05][1][b] / per_point[0.1][1][b], rel=1e-12)
        assert ratio > 3.0


def test_the_area_laws_chassis_stiffness_follows_the_chassis_area_not_its_vertex_count():
    """Every contact point pressed (the flat chassis on a plane): with the area law the springs sum to kappa times
    the contact area, the mesh's area (the chassis' springs kappa_chassis times it less the blocks' bottoms); two
    meshes then differ as their areas do (the inscribed polygon's, 0.12% between 0.1 and 0.05 m), while the
    per-point law's sum is the vertex count's (3.8 times)."""
    areas, mesh = {}, {}
    for edge in (0.1, 0.05):
        probe, contact = model(edge)
        chassis = probe.chassis
        every = probe.contact_offset >= 0
        k = plane_contact_stiffness(probe, contact, every)
        weight = k / plane_hertz(probe, contact, every)
        areas[edge] = math.fsum(weight) * contact.reference_area
        mesh[edge] = math.fsum(lumped_areas(chassis))
        assert areas[edge] == pytest.approx(mesh[edge], rel=1e-12), edge
        bottoms = 3 * math.pi * chassis.block_radius ** 2
        silicone = probe.e_star[every] == probe.e_star[0]
        assert math.fsum(weight[silicone]) * contact.reference_area == pytest.approx(mesh[edge] - bottoms, rel=1e-12)
    assert areas[0.05] / areas[0.1] == pytest.approx(mesh[0.05] / mesh[0.1], rel=1e-12)
    assert abs(areas[0.05] / areas[0.1] - 1.0) < 2e-3
    counts = {}
    for edge in (0.1, 0.05):
        probe, contact = model(edge, "per_point")
        every = probe.contact_offset >= 0
        assert math.fsum(plane_contact_stiffness(probe, contact, every)) == math.fsum(plane_hertz(probe, contact,
                                                                                                   every))
        counts[edge] = int(every.sum())
    assert counts[0.05] / counts[0.1] > 3.5


def test_at_the_default_mesh_the_area_law_gives_the_per_point_laws_chassis_stiffness_within_three_percent():
    """The reference area is the default mesh's mean vertex area (its area over its 348 vertices), so there the
    two laws nearly agree over the silicone chassis (2.2%: the blocks' bottoms take 6.8% of the area and 8.6% of
    the vertices). The footprints are the exception: the mesh conforms to them and puts n_f = 10 vertices on each
    bottom, pi r_b^2 = 7.85 A_ref, so a per-point footprint has n_f K_n against the area law's
    K_n pi r_b^2 / A_ref, and with the same masses behind the dampers sqrt of that ratio of the damping."""
    area, per_point = (model(0.1, law) for law in ("area", "per_point"))
    probe, contact = area
    chassis = probe.chassis
    assert contact.reference_area == pytest.approx(math.fsum(lumped_areas(chassis)) / probe.n_vertices, rel=5e-3)
    bottom = math.pi * chassis.block_radius ** 2 / contact.reference_area
    for vertices, (k, c, m), (k0, c0, m0) in zip(chassis.block_vertices, footprint_patches(*area),
                                                  footprint_patches(*per_point)):
        assert len(vertices) == 10
        assert k / k0 == pytest.approx(bottom / len(vertices), rel=1e-12)
        assert m == m0 and c / c0 == pytest.approx(math.sqrt(bottom / len(vertices)), rel=1e-12)
    silicone = probe.contact_offset >= 0
    silicone[np.concatenate(chassis.block_vertices)] = False
    total = [math.fsum(plane_contact_stiffness(p, c, silicone)) for p, c in (area, per_point)]
    assert abs(total[0] / total[1] - 1.0) < 0.03, total


def test_the_area_laws_explicit_contact_limit_does_not_shrink_with_the_mesh():
    """K_i / m_i is the same on every mesh under the area law (the stiffness and the damped mass both follow the
    area); under the per-point law the contact frequency grows as the points' masses shrink."""
    omega = {(law, edge): contact_max_frequency(*model(edge, law)) for law in ("area", "per_point")
             for edge in (0.1, 0.05)}
    assert omega["area", 0.05] == pytest.approx(omega["area", 0.1], rel=0.05), omega
    assert omega["per_point", 0.05] > 1.5 * omega["per_point", 0.1], omega


def test_the_per_point_law_weighs_every_point_alike_and_shares_a_blocks_mass_equally():
    probe, _ = model(0.1, "per_point")
    chassis = np.arange(probe.n_vertices)
    assert np.all(probe.contact_weight[chassis] == 1.0)
    for b, vertices in enumerate(probe.chassis.block_vertices):
        assert np.all(probe.contact_mass[vertices] == probe.block_mass[b] / len(vertices))
    area, _ = model(0.1)
    for b, vertices in enumerate(area.chassis.block_vertices):
        assert math.fsum(area.contact_mass[vertices]) == pytest.approx(area.block_mass[b], rel=1e-12)
        shares = area.contact_mass[vertices] / area.contact_weight[vertices]
        assert np.allclose(shares, shares[0], rtol=1e-12, atol=0.0)


@pytest.mark.parametrize("blocks", ["rigid", "shell"])
def test_point_damping_mass_is_the_papers_lumped_mass_of_each_point(blocks):
    """damping_mass: point: each contact point's damper on its own lumped mass, the chassis' and the block's
    lumped on the footprint (Eq. 14 literally); with shell blocks it is the point's mass, as shared."""
    probe, _ = model(0.1, damping_mass="point", blocks=blocks)
    chassis = probe.chassis
    lumped = chassis.chassis_masses + chassis.block_vertex_masses
    assert np.array_equal(probe.contact_mass[:probe.n_vertices], lumped)
    assert math.fsum(probe.contact_mass[:probe.n_vertices]) == pytest.approx(chassis.total_mass, rel=1e-12)
    shared, _ = model(0.1, blocks=blocks)
    if blocks == "shell":
        assert np.array_equal(shared.contact_mass, probe.contact_mass)
    else:
        assert not np.array_equal(shared.contact_mass[:probe.n_vertices], lumped)


@pytest.mark.parametrize("law", ["area", "per_point"])
def test_a_rigid_flat_drop_rebounds_with_the_set_restitution_under_either_law(law):
    """The env's landers dropped flat (levelled) onto a plane at 0.3 m/s, a fiftieth of the stable step: the
    footprint's dampers share the probe's mass by stiffness, so the rebound is e within 1% under either law."""
    for restitution in (0.3, 0.7):
        drop = lander_flat_drop(0.02, restitution, level=True, overrides={"contact.law": law})
        assert drop["events"] == [1.0, -1.0]
        assert drop["rebound"] == pytest.approx(1.0, abs=1e-2), (law, restitution, drop)


@pytest.mark.parametrize("field, value, message", [
    ("law", "hertz", r"contact.law='hertz': must be one of area, per_point"),
    ("law", None, r"contact.law=None: must be one of area, per_point"),
    ("damping_mass", "block", r"contact.damping_mass='block': must be one of shared, point"),
    ("reference_area", 0.0, r"contact.reference_area=0.0: must be > 0 m\^2"),
    ("reference_area", -1e-3, r"contact.reference_area=-0.001: must be > 0 m\^2"),
    ("reference_area", math.nan, r"contact.reference_area=nan: must be > 0 m\^2"),
])
def test_bad_contact_law_values_are_refused_naming_the_field_the_value_and_the_choices(field, value, message):
    with pytest.raises(ValueError, match=message):
        ContactParameters(**{field: value})
    with pytest.raises(ConfigError, match=message):
        load_scene(None, {f"contact.{field}": value})


def test_the_default_scene_takes_the_area_law_and_the_shared_damping_mass():
    contact = load_scene(None).contact
    assert (contact.law, contact.damping_mass, contact.reference_area) == ("area", "shared", 9.0e-3)
    scene = load_scene(None, {"contact.law": "per_point", "contact.damping_mass": "point"})
    assert (scene.contact.law, scene.contact.damping_mass) == ("per_point", "point")
