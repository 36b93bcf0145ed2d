"""Chassis mesh, mass blocks and materials."""

import math

import numpy as np
import pytest

from flexland_env.probe.chassis import make_chassis, mesh_quality
from flexland_env.probe.materials import PRESETS, Material, material


EDGES = [0.05, 0.07, 0.1, 0.15, 0.2, 0.3, 0.4]
#: the worst triangles of the chassis mesh over EDGES (min angle [deg], max aspect ratio), flat disk and
#: domes of 0.3 m and 1 m: the 0.3 m dome's 0.3 m mesh is the worst (19.07 deg, 2.85).
WORST_MIN_ANGLE, WORST_ASPECT = 19.0, 2.9


@pytest.mark.parametrize("dome_height", [0.0, 0.3, 1.0])
@pytest.mark.parametrize("edge_length", EDGES)
def test_chassis_masses_sum_exactly_and_mesh_is_well_shaped(edge_length, dome_height):
    c = make_chassis(edge_length, dome_height=dome_height)
    assert math.fsum(c.chassis_masses) == 44.0
    assert math.fsum(c.block_masses) == 74.0
    assert math.fsum(c.block_vertex_masses) == 74.0
    assert c.total_mass == 118.0
    assert np.all(c.chassis_masses > 0)
    q = mesh_quality(c.vertices, c.triangles)
    assert q.min_angle > WORST_MIN_ANGLE and q.max_aspect < WORST_ASPECT
    if edge_length <= 0.2:  # coarser, the footprints' 0.15 m circles and the gaps between them set edges
        assert 0.9 * edge_length < q.mean_edge < 1.2 * edge_length
    if edge_length <= 0.15:
        assert q.min_angle > 24.0 and q.max_aspect < 2.0
    assert np.hypot(c.vertices[:, 0], c.vertices[:, 1]).max() == pytest.approx(1.0)
    normals = np.cross(c.vertices[c.triangles[:, 1]] - c.vertices[c.triangles[:, 0]],
                       c.vertices[c.triangles[:, 2]] - c.vertices[c.triangles[:, 0]])
    assert np.all(normals[:, 2] > 0.0)  # oriented +z (outward on a dome up to a hemisphere's rim)


@pytest.mark.parametrize("dome_height", [0.0, 0.3])
@pytest.mark.parametrize("edge_length", EDGES)
def test_the_mesh_conforms_to_the_block_footprints(edge_length, dome_height):
    """Each footprint is a ring disk of its own: the bound vertices are its centre and its rings (the outer one
    on the footprint circle, seen from +z), the footprint's triangles tile exactly the polygon of that outer ring,
    and no other vertex comes within a margin of the circle."""
    c = make_chassis(edge_length, dome_height=dome_height)
    p = c.vertices[c.triangles][:, :, :2]
    for verts, tris, centre in zip(c.block_vertices, c.block_triangles, c.block_centres):
        d = np.hypot(*(c.vertices[verts, :2] - centre[:2]).T)
        on_circle = np.isclose(d, c.block_radius, rtol=1e-12, atol=0.0)
        n = on_circle.sum()
        assert n >= 6 and np.isclose(d, 0.0, atol=1e-12).sum() == 1
        assert n == max(6, round(2 * math.pi * c.block_radius / min(edge_length, c.block_radius)))
        assert np.all(d[~on_circle] < c.block_radius * (1 - 0.1 / n))
        area = 0.5 * np.abs((p[tris, 1, 0] - p[tris, 0, 0]) * (p[tris, 2, 1] - p[tris, 0, 1])
                            - (p[tris, 1, 1] - p[tris, 0, 1]) * (p[tris, 2, 0] - p[tris, 0, 0])).sum()
        polygon = 0.5 * n * c.block_radius**2 * math.sin(2 * math.pi / n)
        assert area == pytest.approx(polygon, rel=1e-12)
        assert set(np.unique(c.triangles[tris])) == set(verts)  # the block's triangles use its vertices only
        others = np.setdiff1d(np.arange(len(c.vertices)), np.concatenate(c.block_vertices))
        gap = np.hypot(*(c.vertices[others, :2] - centre[:2]).T).min() - c.block_radius
        assert gap > 0.3 * edge_length


def test_blocks_are_placed_as_in_the_paper():
    c = make_chassis(0.05)
    r = np.hypot(c.block_centres[:, 0], c.block_centres[:, 1])
    assert r == pytest.approx([0.6] * 3)
    azimuth = np.degrees(np.arctan2(c.block_centres[:, 1], c.block_centres[:, 0])) % 360
    assert azimuth == pytest.approx([0, 120, 240], abs=1e-9)
    for j, verts in enumerate(c.block_vertices):
        d = np.hypot(*(c.vertices[verts, :2] - c.block_centres[j, :2]).T)
        assert len(verts) >= 3 and d.max() <= c.block_radius * (1 + 1e-12)
        assert np.all(c.block_vertex_masses[verts] > 0)
        assert len(c.block_triangles[j]) > 0
    # steel cylinder of mass 74/3 kg
    steel = PRESETS["steel"]
    assert steel.density * math.pi * c.block_radius**2 * c.block_height == pytest.approx(74 / 3)


@pytest.mark.parametrize("edge_length", [0.4, 0.1])
def test_the_three_footprints_are_alike(edge_length):
    """The footprints are one pattern turned by 120 degrees: their vertices' offsets from their centres, in
    each block's radial frame, agree."""
    c = make_chassis(edge_length)
    patterns = []
    for verts, centre, azimuth in zip(c.block_vertices, c.block_centres, np.deg2rad([0.0, 120.0, 240.0])):
        d = c.vertices[verts, :2] - centre[:2]
        turn = np.array([[math.cos(azimuth), math.sin(azimuth)], [-math.sin(azimuth), math.cos(azimuth)]])
        patterns.append(np.array(sorted(map(tuple, np.round(d @ turn.T, 12)))))
    assert np.allclose(patterns[0], patterns[1], atol=1e-11) and np.allclose(patterns[0], patterns[2], atol=1e-11)


def test_a_bad_edge_length_is_refused():
    with pytest.raises(ValueError, match="edge_length = 0.0 is outside the allowed range"):
        make_chassis(0.0)
    with pytest.raises(ValueError, match="edge_length = 1.5 is outside the allowed range"):
        make_chassis(1.5)


def test_material_validation_names_field_value_and_range():
    with pytest.raises(ValueError, match=r"young_modulus = -1.0 is outside the allowed range \(0.0, inf\)"):
        Material("bad", -1.0, 0.3, 1000.0)
    with pytest.raises(ValueError, match=r"poisson_ratio = 0.5 .*\(-1.0, 0.5\)"):
        Material("bad", 1e6, 0.5, 1000.0)
    with pytest.raises(ValueError, match="loss_time"):
        Material("bad", 1e6, 0.3, 1000.0, -1.0)


def test_material_lookup():
    assert material("Silicone rubber").young_modulus == 1e6
    assert material("vulcanised-rubber").young_modulus == 10e6
    assert material("polyurethane").young_modulus == 100e6
    steel = material("steel")
    assert (steel.young_modulus, steel.poisson_ratio) == (201e9, 0.28)
    assert material(3e9).young_modulus == 3e9 and material(3e9).poisson_ratio == 0.4
    with pytest.raises(ValueError, match="not a preset"):
        material("unobtainium")


def test_chassis_shell_with_steel_block_regions():
    """The paper's variant: block footprints as steel shell triangles in a rubber chassis."""
    from flexland_env.probe.shell import DiscreteShell

    c = make_chassis(0.1)
    mats = [material("silicone_rubber")] * len(c.triangles)
    for tris in c.block_triangles:
        for t in tris:
            mats[t] = material("steel")
    shell = DiscreteShell(c.vertices, c.triangles, mats, c.thickness)
    steel_tris = np.concatenate(c.block_triangles)
    assert shell.tri_loss_time[steel_tris] == pytest.approx(material("steel").loss_time)
    ratio = shell.tri_stiffness[steel_tris].max() / shell.tri_stiffness.max(axis=(1, 2)).min()
    assert ratio > 1e4
    assert shell.energy(c.vertices) == 0.0
