"""Shape-model loading, checks, mass properties and the body frame."""

import numpy as np
import pytest

from flexland_env.asteroid import MeshError, ShapeFileError, builtin, load_shape
from flexland_env.asteroid.builtin import BUILTIN_BODIES, icosphere
from flexland_env.asteroid.mass_properties import centre_of_mass, inertia_tensor, signed_volume
from flexland_env.constants import BENNU_RADAR_SHA256, BENNU_VOLUME, BUILTIN_SHAPES, DEFAULT_BUILTIN_SHAPE


def write_obj(path, vertices, faces):
    lines = [f"v {x:.17g} {y:.17g} {z:.17g}" for x, y, z in vertices]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in faces]
    path.write_text("\n".join(lines) + "\n")
    return path


def box_mesh(size, offset=(0.0, 0.0, 0.0)):
    """A closed, outward box of ``size`` [m] centred at ``offset``: 8 vertices, 12 faces."""
    corners = np.array([[x, y, z] for x in (-0.5, 0.5) for y in (-0.5, 0.5) for z in (-0.5, 0.5)])
    vertices = corners * np.asarray(size) + np.asarray(offset)
    faces = np.array([
        [0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5],  # x = -, x = +
        [0, 4, 5], [0, 5, 1], [2, 3, 7], [2, 7, 6],  # y = -, y = +
        [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3],  # z = -, z = +
    ])
    return vertices, faces


def test_box_mass_properties_match_the_analytic_box():
    size, offset = (3.0, 2.0, 1.0), (0.3, -0.2, 0.7)
    v, f = box_mesh(size, offset)
    assert signed_volume(v, f) == pytest.approx(6.0, rel=1e-14)
    np.testing.assert_allclose(centre_of_mass(v, f), offset, atol=1e-14)
    a, b, c = size
    expected = 6.0 / 12.0 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])
    np.testing.assert_allclose(inertia_tensor(v - offset, f), expected, rtol=1e-13, atol=1e-13)


def test_box_file_is_moved_to_its_principal_frame(tmp_path):
    # the box's long side lies along the file's z; in the body frame it must lie along x
    v, f = box_mesh((1.0, 2.0, 3.0), offset=(10.0, 20.0, 30.0))
    shape = load_shape(write_obj(tmp_path / "box.obj", v, f), units="m", star_directions=0)
    np.testing.assert_allclose(shape.extents, [3.0, 2.0, 1.0], atol=1e-12)
    rotation, origin = shape.file_to_body
    np.testing.assert_allclose(origin, [10.0, 20.0, 30.0], atol=1e-12)
    assert np.linalg.det(rotation) == pytest.approx(1.0)
    np.testing.assert_allclose(shape.vertices, (v - origin) @ rotation.T, atol=1e-12)


def test_bennu_radar_model_loads_in_metres_in_its_body_frame(bennu_radar_path):
    shape = load_shape(bennu_radar_path, units="km", star_directions=0)
    assert (len(shape.vertices), len(shape.faces), len(shape.edges)) == (1348, 2692, 4038)
    assert shape.sha256 == BENNU_RADAR_SHA256 and shape.is_bennu_radar_model
    # volume and extents as measured independently of this code (the reference data, docs/DESIGN.md section 5)
    assert shape.volume == pytest.approx(0.0622656e9, rel=1e-5)
    np.testing.assert_allclose(np.sort(shape.extents), np.sort([566.4, 535.9, 508.8]), atol=1.0)
    np.testing.assert_allclose(centre_of_mass(shape.vertices, shape.faces), 0.0, atol=1e-9)
    inertia = inertia_tensor(shape.vertices, shape.faces)
    off_diagonal = inertia - np.diag(np.diag(inertia))
    assert np.abs(off_diagonal).max() < 1e-9 * np.abs(inertia).max()
    assert np.all(np.diff(np.diag(inertia)) > 0), "x must be the minimum- and z the maximum-inertia axis"
    rotation, _ = shape.file_to_body
    assert np.linalg.det(rotation) == pytest.approx(1.0)
    assert rotation[2, 2] > 0.999, "the radar model's spin axis is its file z axis"


def test_the_builtin_radar_model_is_the_packaged_file_checked_like_any_shape(bennu_radar_path):
    """``load_shape("bennu-radar")``: the packaged file, in the same body frame as when read as a file, the
    mesh checks run (closed, outward, star-shaped), its sha256 that of the OSIRIS-REx distribution."""
    shape = load_shape("bennu-radar")
    assert (shape.name, shape.source, shape.synthetic, shape.sha256) == ("bennu-radar", "builtin", False,
                                                                          BENNU_RADAR_SHA256)
    assert shape.is_bennu_radar_model and "Nolan et al. 2013" in shape.label
    assert shape.report.errors == [] and shape.report.star_shaped and shape.report.star_directions_tested == 4096
    as_file = load_shape(bennu_radar_path, units="km")
    np.testing.assert_array_equal(shape.vertices, as_file.vertices)
    np.testing.assert_array_equal(shape.faces, as_file.faces)


def test_a_damaged_packaged_radar_model_is_refused_naming_the_hashes(monkeypatch, tmp_path, bennu_radar_path):
    damaged = tmp_path / "bennu_radar_nolan2013.obj"
    text = bennu_radar_path.read_bytes()
    damaged.write_bytes(text.replace(b"v 0.000000 0.000000 0.253214", b"v 0.000000 0.000000 0.253215"))
    monkeypatch.setattr(builtin, "BENNU_RADAR_FILE", damaged)
    with pytest.raises(ShapeFileError, match=f"sha256 [0-9a-f]{{64}} is not the Bennu radar model's {BENNU_RADAR_SHA256}"):
        load_shape("bennu-radar")
    monkeypatch.setattr(builtin, "BENNU_RADAR_FILE", tmp_path / "absent.obj")
    with pytest.raises(ShapeFileError, match="the packaged Bennu radar model is missing"):
        load_shape("bennu-radar")


def test_the_builtin_bodies_are_the_names_the_schema_knows():
    assert tuple(BUILTIN_BODIES) == BUILTIN_SHAPES and DEFAULT_BUILTIN_SHAPE in BUILTIN_SHAPES
    assert load_shape(star_directions=0).name == DEFAULT_BUILTIN_SHAPE
    with pytest.raises(FileNotFoundError, match="'bennu' is neither a shape-model file nor a built-in body"):
        load_shape("bennu")


def test_units_scale_the_model(bennu_radar_path, tmp_path):
    km = load_shape(bennu_radar_path, units="km", star_directions=0)
    v, f = km.vertices / 1000.0, km.faces
    metres = load_shape(write_obj(tmp_path / "b.obj", v * 1000.0, f), units="m", star_directions=0)
    np.testing.assert_allclose(metres.vertices, km.vertices, atol=1e-9)
    with pytest.raises(ValueError, match="units='miles'"):
        load_shape(bennu_radar_path, units="miles")


def test_pds_plate_table_equals_its_obj_copy(eros_tab_path, eros_obj_path):
    tab = load_shape(eros_tab_path, units="km", star_directions=0)
    obj = load_shape(eros_obj_path, units="km", star_directions=0)
    assert (len(tab.vertices), len(tab.faces)) == (856, 1708)
    np.testing.assert_array_equal(tab.faces, obj.faces)
    np.testing.assert_allclose(tab.vertices, obj.vertices, atol=1e-9)
    assert tab.volume == pytest.approx(2491.616e9, rel=1e-6)


def test_builtin_body_is_deterministic_synthetic_and_bennu_sized():
    first, second = load_shape(star_directions=0), load_shape(star_directions=0)
    np.testing.assert_array_equal(first.vertices, second.vertices)
    assert first.synthetic and first.source == "builtin" and "synthetic" in first.name
    assert first.volume == pytest.approx(BENNU_VOLUME, rel=1e-9)
    np.testing.assert_allclose(first.extents, [565.0, 535.0, 508.0], atol=1.0)
    assert np.all(np.diff(first.principal_moments) > 0)
    # the ridge: radius at the equator exceeds the ellipsoid through the same extents
    radius = np.linalg.norm(first.vertices, axis=1)
    latitude = np.arcsin(first.vertices[:, 2] / radius)
    assert radius[np.abs(latitude) < 0.05].mean() > radius[np.abs(np.abs(latitude) - 0.6) < 0.05].mean() + 20.0


# ---- bad meshes: each error names the problem and where it is ----------------------------


def sphere_obj(tmp_path, faces_edit=None, name="s.obj"):
    v, f = icosphere(1)
    if faces_edit is not None:
        f = faces_edit(f.copy())
    return write_obj(tmp_path / name, v * 100.0, f)


def test_open_mesh_is_refused_naming_the_edges(tmp_path):
    path = sphere_obj(tmp_path, lambda f: f[1:])
    with pytest.raises(MeshError, match="not a closed two-manifold: 3 edges"):
        load_shape(path, units="m")


def test_flipped_face_is_refused_naming_it_and_healed_on_request(tmp_path):
    def flip(f):
        f[7] = f[7, ::-1]
        return f

    path = sphere_obj(tmp_path, flip)
    with pytest.raises(MeshError, match=r"inconsistent orientation.*faces: .*\b7\b"):
        load_shape(path, units="m")
    healed = load_shape(path, units="m", check="heal", star_directions=0)
    assert healed.report.healed == ["flipped 1 faces to a consistent winding"]
    assert healed.volume > 0


def test_inward_mesh_is_refused_and_healed_on_request(tmp_path):
    path = sphere_obj(tmp_path, lambda f: f[:, ::-1])
    with pytest.raises(MeshError, match="oriented inward"):
        load_shape(path, units="m")
    healed = load_shape(path, units="m", check="heal", star_directions=0)
    assert healed.volume > 0 and any("outward" in h for h in healed.report.healed)


def test_degenerate_facet_is_refused(tmp_path):
    v, f = icosphere(1)
    v = v * 100.0
    a, b, c = f[0]
    v[c] = 0.5 * (v[a] + v[b])  # face 0 now has zero area
    path = write_obj(tmp_path / "d.obj", v, f)
    with pytest.raises(MeshError, match=r"degenerate \(zero-area\) facets \(faces: 0"):
        load_shape(path, units="m")


def test_pinched_vertex_is_refused(tmp_path):
    # two tetrahedra sharing one vertex: every edge has two faces, but the vertex is not a disk
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [-1, 0, 0], [0, -1, 0], [0, 0, -1]], float)
    f = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3], [0, 4, 5], [0, 6, 4], [0, 5, 6], [4, 6, 5]])
    with pytest.raises(MeshError, match=r"vertices join separate fans \(vertices: 0\)"):
        load_shape(write_obj(tmp_path / "p.obj", v, f), units="m")


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3 4\n", "face has 4 corners"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n", "outside 0..2"),
        ("v 0 0 zero\nf 1 2 3\n", ":1: bad vertex coordinate"),
        ("# nothing\n", "found 0 vertices and 0 faces"),
    ],
)
def test_malformed_files_name_the_problem(tmp_path, text, message):
    path = tmp_path / "bad.obj"
    path.write_text(text)
    with pytest.raises(ShapeFileError, match=message):
        load_shape(path, units="m")


def test_missing_file_unknown_format_and_check_mode(tmp_path):
    with pytest.raises(FileNotFoundError, match="nope.obj"):
        load_shape(tmp_path / "nope.obj")
    (tmp_path / "x.stl").write_text("solid")
    with pytest.raises(ShapeFileError, match="unknown shape-model format '.stl'"):
        load_shape(tmp_path / "x.stl")
    with pytest.raises(ValueError, match="check='fix'"):
        load_shape(check="fix")


def torus_mesh(major=100.0, minor=30.0, n_major=48, n_minor=24):
    """A closed, outward torus around z: its centre of mass lies in the hole."""
    u = np.arange(n_major) * 2 * np.pi / n_major
    w = np.arange(n_minor) * 2 * np.pi / n_minor
    uu, ww = np.meshgrid(u, w, indexing="ij")
    ring = major + minor * np.cos(ww)
    vertices = np.column_stack([(ring * np.cos(uu)).ravel(), (ring * np.sin(uu)).ravel(), (minor * np.sin(ww)).ravel()])
    index = lambda i, j: (i % n_major) * n_minor + (j % n_minor)  # noqa: E731
    faces = []
    for i in range(n_major):
        for j in range(n_minor):
            a, b, c, d = index(i, j), index(i + 1, j), index(i + 1, j + 1), index(i, j + 1)
            faces += [(a, b, c), (a, c, d)]
    return vertices, np.array(faces)


def test_star_shape_is_reported_with_the_failing_directions(tmp_path, bennu_radar_path):
    assert load_shape(bennu_radar_path).report.star_shaped
    v, f = torus_mesh()
    shape = load_shape(write_obj(tmp_path / "torus.obj", v, f), units="m", star_directions=512)
    assert not shape.report.star_shaped
    failing = shape.report.non_star_directions
    # every ray from the centre of the hole misses the torus or crosses it twice: all fail
    assert len(failing) == 512
    assert any("not star-shaped" in w and "512 of 512" in w for w in shape.report.warnings)
