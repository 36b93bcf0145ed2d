"""Gravity rungs: the polyhedron against polyhedral-gravity, physics identities, cheaper rungs.

polyhedral-gravity uses the geodesy sign (V > 0, g = +grad V, tensor = grad grad V), so its
V is our -U, its g our a and its tensor our T. Shape files come from the reference data folder
(docs/DESIGN.md section 5; skipped when absent); no test needs the network.
"""

from __future__ import annotations


import numpy as np
import pytest

from flexland_env.asteroid import load_shape
from flexland_env.asteroid.gravity import (
    GRAVITY_MODELS,
    PARALLEL_MIN_POINTS,
    AnchoredGravity,
    PointMassGravity,
    PolyhedronGravity,
    UniformGravity,
    make_gravity,
)
from flexland_env.asteroid.gravity_kernels import polyhedron_point
from flexland_env.asteroid.mass_properties import inertia_tensor
from flexland_env.constants import BENNU_DENSITY, BENNU_GM, G

from conftest import BENNU_RADAR, DATA

BODIES = {
    # name: (file, density [kg/m^3])
    "bennu": (BENNU_RADAR, BENNU_DENSITY),
    "eros": (DATA / "eros" / "eros001708.tab", 2670.0),
}
REL_TOL = 1e-9
TENSOR_ORDER = [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)]  # polyhedral-gravity's order


def _load(name: str):
    path, density = BODIES[name]
    if not path.exists():
        pytest.skip(f"shape file {path} not present (see docs/DESIGN.md section 5)")
    return load_shape(path, units="km", star_directions=0), density


@pytest.fixture(scope="module", params=sorted(BODIES))
def body(request):
    shape, density = _load(request.param)
    return shape, density, PolyhedronGravity(shape, density, parallel=False)


@pytest.fixture(scope="module")
def bennu():
    shape, density = _load("bennu")
    return shape, PolyhedronGravity(shape, density, parallel=False)


def _reference(shape, density, points):
    """polyhedral-gravity at ``points``, converted to our sign: (U, a, T)."""
    pg = pytest.importorskip("polyhedral_gravity")
    poly = pg.Polyhedron((shape.vertices, shape.faces), density,
                         integrity_check=pg.PolyhedronIntegrity.DISABLE)
    results = pg.GravityEvaluable(poly)(points, parallel=False)
    u = -np.array([r[0] for r in results])
    a = np.array([r[1] for r in results])
    t6 = np.array([r[2] for r in results])
    t = np.empty((len(points), 3, 3))
    for c, (i, j) in enumerate(TENSOR_ORDER):
        t[:, i, j] = t[:, j, i] = t6[:, c]
    return u, a, t


def _surface_points(shape, n, rng):
    faces = rng.integers(0, len(shape.faces), n)
    weights = rng.dirichlet([1.0, 1.0, 1.0], n)
    return np.einsum("ij,ijk->ik", weights, shape.vertices[shape.faces[faces]])


def _sample(shape, rng, n=6):
    """Points outside (1.05..2 bounding radii: farther out polyhedral-gravity's own tensor loses
    precision, see test_far_tensor_matches_long_double), inside (surface points scaled 0.3..0.9,
    the bodies are star-shaped from the centre) and on the surface."""
    r_max = np.linalg.norm(shape.vertices, axis=1).max()
    dirs = rng.normal(size=(n, 3))
    dirs /= np.linalg.norm(dirs, axis=1)[:, None]
    outside = dirs * r_max * rng.uniform(1.05, 2.0, (n, 1))
    inside = _surface_points(shape, n, rng) * rng.uniform(0.3, 0.9, (n, 1))
    return {"outside": outside, "inside": inside, "surface": _surface_points(shape, n, rng)}


def _rel(x, ref, axis=None):
    return np.linalg.norm(x - ref, axis=axis) / np.linalg.norm(ref, axis=axis)


def test_agrees_with_polyhedral_gravity(body):
    shape, density, model = body
    for where, points in _sample(shape, np.random.default_rng(7)).items():
        u, a, t = model.evaluate(points)
        u_ref, a_ref, t_ref = _reference(shape, density, points)
        assert np.all(u < 0), where
        assert np.max(np.abs(u - u_ref) / np.abs(u_ref)) <= REL_TOL, where
        assert np.max(_rel(a, a_ref, axis=1)) <= REL_TOL, where
        if where != "surface":  # on a face the tensor jumps: its value there is a convention
            assert np.max(_rel(t, t_ref, axis=(1, 2))) <= REL_TOL, where


def _long_double_tensor(model, point):
    """The Werner-Scheeres tensor sums in numpy long double (80-bit on x86), from the model's
    own edge and face tables: a rounding reference, not an independent formula."""
    ld = np.longdouble
    arr = model._arrays
    vertices = arr["vertices"].astype(ld)
    r = vertices - np.asarray(point, dtype=ld)
    rn = np.sqrt((r * r).sum(axis=1))
    i, j = arr["edges"].T
    length = np.sqrt(((vertices[j] - vertices[i]) ** 2).sum(axis=1))
    s = rn[i] + rn[j]
    edge_factor = np.log((s + length) / (s - length))
    f = arr["faces"]
    r1, r2, r3 = r[f[:, 0]], r[f[:, 1]], r[f[:, 2]]
    a, b, c = rn[f[:, 0]], rn[f[:, 1]], rn[f[:, 2]]
    triple = (r1 * np.cross(r2, r3)).sum(axis=1)
    den = a * b * c + a * (r2 * r3).sum(axis=1) + b * (r3 * r1).sum(axis=1) + c * (r1 * r2).sum(axis=1)
    omega = 2 * np.arctan2(triple, den)
    n = arr["face_normals"].astype(ld)
    e6 = arr["edge_dyads"].astype(ld)
    t = np.empty((3, 3), dtype=ld)
    for c6, (p, q) in enumerate(TENSOR_ORDER):
        t[p, q] = t[q, p] = (e6[:, c6] * edge_factor).sum() - (n[:, p] * n[:, q] * omega).sum()
    return (t * ld(G * model.density)).astype(np.float64)


def test_far_tensor_matches_long_double(body):
    """Far out the sums cancel heavily; the float64 kernel must stay at rounding level."""
    shape, _, model = body
    r_max = np.linalg.norm(shape.vertices, axis=1).max()
    for factor, direction in [(3.4, [1.0, 0.3, 0.2]), (10.0, [-0.2, 1.0, 0.5])]:
        point = factor * r_max * np.array(direction) / np.linalg.norm(direction)
        assert _rel(model.gradient(point), _long_double_tensor(model, point)) <= 1e-11


def test_gravity_attracts(bennu):
    shape, model = bennu
    points = _sample(shape, np.random.default_rng(3))["outside"]
    radial = np.einsum("ij,ij->i", model.acceleration(points), points)
    assert np.all(radial < 0)


def test_finite_and_continuous_on_face_edge_vertex(body):
    shape, density, model = body
    tri = shape.vertices[shape.faces[0]]
    special = np.array([tri.mean(axis=0), 0.5 * (tri[0] + tri[1]), tri[0]])
    u, a, t = model.evaluate(special)
    assert np.all(np.isfinite(u)) and np.all(np.isfinite(a)) and np.all(np.isfinite(t))
    # the reference is singular on edges and vertices (it can give NaN there): where it does, its limit from
    # just outside (1e-12 of the radius, far below REL_TOL for a potential and a bounded acceleration)
    u_ref, a_ref, _ = _reference(shape, density, special[:2])
    singular = ~(np.isfinite(u_ref) & np.all(np.isfinite(a_ref), axis=1))
    if singular.any():
        u_ref[singular], a_ref[singular], _ = _reference(shape, density, special[:2][singular] * (1.0 + 1e-12))
    assert np.max(np.abs(u[:2] - u_ref) / np.abs(u_ref)) <= REL_TOL
    assert np.max(_rel(a[:2], a_ref, axis=1)) <= REL_TOL
    # the potential and the acceleration are continuous across the surface
    outward = special * (1.0 + 1e-9)
    assert np.max(_rel(model.acceleration(outward), a, axis=1)) <= 1e-6


def test_near_an_edge(bennu):
    """Approaching an edge (down to 1e-11 m) the acceleration keeps agreeing with
    polyhedral-gravity, and down to 1e-7 m the trace stays exact on both sides. Closer in, the
    float64 coordinates themselves (eps |p| ~ 6e-14 m at Bennu's surface) blur where the point
    lies, and the solid angles of the two faces sharing the edge lose digits accordingly."""
    shape, model = bennu
    tri = shape.vertices[shape.faces[5]]
    mid = 0.5 * (tri[0] + tri[1])
    offsets = np.array([1e-3, 1e-5, 1e-7, 1e-9, 1e-11])
    outward = mid / np.linalg.norm(mid)
    for side, expected_trace in [(1.0, 0.0), (-1.0, -4.0 * np.pi * G * model.density)]:
        points = mid + side * offsets[:, None] * outward
        _, a, t = model.evaluate(points)
        _, a_ref, _ = _reference(shape, model.density, points)
        assert np.max(_rel(a, a_ref, axis=1)) <= REL_TOL
        trace = np.trace(t, axis1=1, axis2=2)[offsets >= 1e-7]
        np.testing.assert_allclose(trace, expected_trace, atol=1e-8 * 4.0 * np.pi * G * model.density)
        assert np.all(np.isfinite(t))


def test_tensor_trace_is_minus_four_pi_g_rho_inside_zero_outside(body):
    shape, density, model = body
    points = _sample(shape, np.random.default_rng(11), n=20)
    four_pi_g_rho = 4.0 * np.pi * G * density
    trace = {k: np.trace(model.gradient(p), axis1=1, axis2=2) for k, p in points.items()}
    np.testing.assert_allclose(trace["inside"], -four_pi_g_rho, rtol=1e-10)
    np.testing.assert_allclose(trace["outside"], 0.0, atol=1e-10 * four_pi_g_rho)
    # on a face the tensor takes the value seen from outside
    np.testing.assert_allclose(trace["surface"], 0.0, atol=1e-10 * four_pi_g_rho)
    t = model.gradient(points["inside"])
    np.testing.assert_allclose(t, t.transpose(0, 2, 1), rtol=0, atol=1e-14)


def test_derivatives_match_finite_differences(bennu):
    shape, model = bennu
    points = np.concatenate([_sample(shape, np.random.default_rng(5), n=2)[k] for k in ("outside", "inside")])
    h = 1e-2  # [m]
    for p in points:
        _, a, t = model.evaluate(p)
        steps = h * np.eye(3)
        du = (model.potential(p + steps) - model.potential(p - steps)) / (2 * h)
        da = (model.acceleration(p + steps) - model.acceleration(p - steps)) / (2 * h)
        np.testing.assert_allclose(-du, a, rtol=1e-6, atol=1e-8 * np.linalg.norm(a))
        np.testing.assert_allclose(da.T, t, rtol=1e-5, atol=1e-6 * np.linalg.norm(t))


def test_far_field_is_point_mass_plus_quadrupole(bennu):
    """At r = 20 bounding radii (q = R_max/r = 0.05), origin at the centre of mass (no dipole).

    Expanding 1/|x - s| for mass elements at |s| <= R_max, the degree-l term of the potential
    is at most GM/r q^l, and of the acceleration at most (2l + 1) GM/r^2 q^l (radial part
    (l + 1), tangential part sqrt(l (l + 1)) with |P_l^1| <= sqrt(l (l + 1))). So the point mass
    is within the sums from l = 2, and point mass plus MacCullagh's quadrupole
    U_2 = -G (tr I - 3 I_rr) / (2 r^3) is within the sums from l = 3.
    """
    shape, model = bennu
    r_max = np.linalg.norm(shape.vertices, axis=1).max()
    q = 0.05
    dirs = np.random.default_rng(2).normal(size=(8, 3))
    dirs /= np.linalg.norm(dirs, axis=1)[:, None]
    x = dirs * r_max / q
    r = np.linalg.norm(x, axis=1)
    gm = model.gm
    u, a, _ = model.evaluate(x)
    inertia = model.density * inertia_tensor(shape.vertices, shape.faces)
    x_i_x = np.einsum("ij,jk,ik->i", x, inertia, x)
    u_pm, a_pm = -gm / r, -gm * x / r[:, None] ** 3
    u_quad = -G * np.trace(inertia) / (2 * r**3) + 1.5 * G * x_i_x / r**5
    a_quad = -(1.5 * G * np.trace(inertia) * x / r[:, None] ** 5 + 3 * G * x @ inertia / r[:, None] ** 5
               - 7.5 * G * x_i_x[:, None] * x / r[:, None] ** 7)
    # sums over l >= l0 of (2 l + 1) q^l (acceleration) and q^l (potential)
    acc_tail = {l0: (1 + q) / (1 - q) ** 2 - sum((2 * l + 1) * q**l for l in range(l0)) for l0 in (2, 3)}
    pot_tail = {l0: q**l0 / (1 - q) for l0 in (2, 3)}

    da_pm = np.linalg.norm(a - a_pm, axis=1) / (gm / r**2)
    da_quad = np.linalg.norm(a - a_pm - a_quad, axis=1) / (gm / r**2)
    du_pm = np.abs(u - u_pm) / (gm / r)
    du_quad = np.abs(u - u_pm - u_quad) / (gm / r)
    assert np.all(da_pm <= acc_tail[2]) and np.all(du_pm <= pot_tail[2])
    assert np.all(da_quad <= acc_tail[3]) and np.all(du_quad <= pot_tail[3])
    # the quadrupole explains the deviation from the point mass
    assert np.linalg.norm(da_quad) < 0.1 * np.linalg.norm(da_pm)
    assert np.linalg.norm(du_quad) < 0.1 * np.linalg.norm(du_pm)


def test_from_gm_and_mass_properties(bennu):
    shape, model = bennu
    from_gm = PolyhedronGravity.from_gm(shape, BENNU_GM)
    assert from_gm.gm == pytest.approx(BENNU_GM, rel=1e-12)
    assert from_gm.mass == pytest.approx(BENNU_GM / G, rel=1e-12)
    assert model.mass == pytest.approx(model.density * shape.volume, rel=1e-12)


def test_parallel_equals_serial(bennu):
    shape, model = bennu
    points = _sample(shape, np.random.default_rng(9), n=PARALLEL_MIN_POINTS)["outside"]
    parallel = PolyhedronGravity(shape, model.density, parallel=True)
    for x, y in zip(parallel.evaluate(points), model.evaluate(points)):
        np.testing.assert_array_equal(x, y)


def test_kernel_arrays_drive_the_point_kernel(bennu):
    _, model = bennu
    point = np.array([10.0, -20.0, 300.0])
    n = len(model.kernel_arrays[0])
    out_a, out_t = np.empty(3), np.empty((3, 3))
    u = polyhedron_point(point, *model.kernel_arrays, np.empty((n, 3)), np.empty(n), out_a, out_t)
    u_ref, a_ref, t_ref = model.evaluate(point)
    assert u == u_ref
    np.testing.assert_array_equal(out_a, a_ref)
    np.testing.assert_array_equal(out_t, t_ref)


def test_single_point_gives_unbatched_shapes(bennu):
    _, model = bennu
    u, a, t = model.evaluate([0.0, 0.0, 400.0])
    assert np.ndim(u) == 0 and a.shape == (3,) and t.shape == (3, 3)
    assert model.acceleration(np.zeros((4, 3))).shape == (4, 3)


def test_anchored_error_falls_like_distance_squared_and_reanchors(bennu):
    shape, model = bennu
    anchor = np.array([0.0, 0.0, 1.2 * shape.vertices[:, 2].max()])
    step = np.array([0.6, -0.3, 0.74]) / np.linalg.norm([0.6, -0.3, 0.74])
    distances = np.array([2.0, 4.0, 8.0, 16.0])
    anchored = AnchoredGravity(model, anchor_radius=100.0)
    anchored.set_anchor(anchor)
    queries = anchor + distances[:, None] * step
    err = _rel(anchored.acceleration(queries), model.acceleration(queries), axis=1)
    slopes = np.diff(np.log(err)) / np.diff(np.log(distances))
    np.testing.assert_allclose(slopes, 2.0, atol=0.3)
    assert anchored.reanchor_count == 0
    # potential: consistent second order, error falls like distance^3
    u_err = np.abs(anchored.potential(queries) - model.potential(queries))
    np.testing.assert_allclose(np.diff(np.log(u_err)) / np.diff(np.log(distances)), 3.0, atol=0.3)

    anchored = AnchoredGravity(model, anchor_radius=5.0)
    u, a, t = anchored.evaluate(queries)  # 2 m within reach of the first anchor; 4, 8, 16 m not
    assert anchored.reanchor_count == 2  # anchors at 2 m, then at 8 m (4 m is near enough)
    np.testing.assert_allclose(anchored.anchor, queries[3])
    np.testing.assert_allclose(a[[0, 2, 3]], model.acceleration(queries[[0, 2, 3]]), rtol=1e-14)


def test_point_mass_field():
    gm, r = 4.892, 700.0
    u, a, t = PointMassGravity(gm).evaluate([r, 0.0, 0.0])
    assert u == pytest.approx(-gm / r)
    np.testing.assert_allclose(a, [-gm / r**2, 0.0, 0.0])
    np.testing.assert_allclose(t, gm / r**3 * np.diag([2.0, -1.0, -1.0]))
    with pytest.raises(ValueError, match="origin"):
        PointMassGravity(gm).acceleration([0.0, 0.0, 0.0])


def test_uniform_field():
    g = np.array([0.0, 1e-5, -6e-5])
    points = np.array([[1.0, 2.0, 3.0], [-5.0, 0.0, 250.0]])
    u, a, t = UniformGravity(g).evaluate(points)
    np.testing.assert_allclose(u, -points @ g)
    np.testing.assert_allclose(a, np.tile(g, (2, 1)))
    assert not np.any(t)


def test_make_gravity_builds_every_rung(bennu):
    shape, model = bennu
    probe = np.array([0.0, 0.0, 300.0])
    expected = model.acceleration(probe)
    models = {
        "polyhedron": make_gravity("polyhedron", shape, density=model.density),
        "anchored": make_gravity("anchored", shape, density=model.density, anchor_radius=1.0),
        "point_mass": make_gravity("point_mass", shape, density=model.density),
        "uniform": make_gravity("uniform", shape, density=model.density, at=probe),
    }
    assert set(models) == set(GRAVITY_MODELS)
    for name, m in models.items():
        assert _rel(m.acceleration(probe), expected) <= (0.1 if name == "point_mass" else 1e-12), name
    with pytest.raises(ValueError, match="unknown"):
        make_gravity("spherical_harmonics", shape)


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda s: PolyhedronGravity(s, 0.0), "density"),
        (lambda s: PolyhedronGravity(s, float("nan")), "density"),
        (lambda s: PolyhedronGravity.from_gm(s, -1.0), "gm"),
        (lambda s: PolyhedronGravity(s, 1190.0).acceleration([[0.0, np.inf, 0.0]]), "finite"),
        (lambda s: PolyhedronGravity(s, 1190.0).acceleration(np.zeros((2, 2))), "shape"),
        (lambda s: AnchoredGravity(PolyhedronGravity(s, 1190.0), -1.0), "anchor_radius"),
        (lambda s: UniformGravity([1.0, 2.0]), "acceleration_vector"),
        (lambda s: make_gravity("polyhedron", s), "exactly one"),
    ],
)
def test_bad_input_raises(bennu, call, match):
    with pytest.raises(ValueError, match=match):
        call(bennu[0])


@pytest.mark.parametrize(
    "faces_of, match",
    [
        (lambda f: f[1:], "two faces"),  # a hole
        (lambda f: np.concatenate([f[:1, ::-1], f[1:]]), "consistently wound"),  # one face flipped
        (lambda f: f[:, ::-1], "volume"),  # all faces inward
    ],
)
def test_bad_mesh_is_rejected(bennu, faces_of, match):
    shape, _ = bennu

    class Mesh:
        vertices = shape.vertices
        faces = faces_of(np.asarray(shape.faces))

    with pytest.raises(ValueError, match=match):
        PolyhedronGravity(Mesh, 1190.0)
