"""Koiter bending per triangle (mid-edge second fundamental form): derivatives against finite differences,
rest equilibrium, rigid invariance, and the small-strain limit against the continuum plate energy."""

from __future__ import annotations

import zlib

import numpy as np
import pytest

from flexland_env.probe import koiter_kernels as KK
from flexland_env.probe.chassis import disk_mesh
from flexland_env.probe.materials import material
from flexland_env.probe.shell import DiscreteShell
from flexland_env.probe.structure import strip_mesh

SILICONE = material("silicone_rubber")
CURVATURES = ("angle", "sin", "tan")
VARIANTS = ("director", "average")


def _curved_mesh(kind: str, rng):
    """A small mesh with a curved (random) rest shape."""
    if kind == "disk":
        v, t = disk_mesh(1.0, 0.45)
    else:
        v, t = strip_mesh(1.0, 0.8, 4, 3, diagonals=kind)
    v = v + 0.04 * rng.standard_normal(v.shape)
    return v, t


def _state(shell, rng, amplitude=0.06):
    x = shell.rest_positions + amplitude * rng.standard_normal(shell.rest_positions.shape)
    d = 0.2 * rng.standard_normal(shell.n_directors)
    return x, d


def _pack(x, d):
    return np.r_[x.ravel(), d]


def _unpack(shell, q):
    n = 3 * shell.n_vertices
    return q[:n].reshape(-1, 3), (q[n:] if shell.n_directors else None)


def _gradient(shell, q):
    x, d = _unpack(shell, q)
    f, g = shell.generalized_forces(x, d)
    return -_pack(f, g)


@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize("curvature", CURVATURES)
@pytest.mark.parametrize("mesh", ["disk", "uniform", "checkerboard"])
@pytest.mark.parametrize("clamped", [False, True])
def test_gradient_and_hessian_match_finite_differences(variant, curvature, mesh, clamped):
    rng = np.random.default_rng(zlib.crc32(f"{variant}{curvature}{mesh}{clamped}".encode()))
    v, t = _curved_mesh(mesh, rng)
    shell = DiscreteShell(v, t, SILICONE, 0.02, curvature=curvature, bending="koiter", midedge=variant)
    if clamped:  # clamp a part of the boundary (its edges get the clamp's angle)
        boundary = np.unique(shell.koiter.edges[shell.koiter.n_interior:, :2])
        assert len(shell.koiter.clamp_edges(boundary[: len(boundary) // 2])) > 0
    x, d = _state(shell, rng)
    q = _pack(x, d)
    n = len(q)
    # every dof's central difference of the energy against the analytic gradient
    g = _gradient(shell, q)
    step = 1e-6
    fd = np.empty(n)
    for i in range(n):
        qp, qm = q.copy(), q.copy()
        qp[i] += step
        qm[i] -= step
        fd[i] = (shell.bending_energy(*_unpack(shell, qp)) - shell.bending_energy(*_unpack(shell, qm))) / (2 * step)
    fd_membrane = np.empty(n)
    for i in range(n):
        qp, qm = q.copy(), q.copy()
        qp[i] += step
        qm[i] -= step
        fd_membrane[i] = (shell.membrane_energy(_unpack(shell, qp)[0])
                          - shell.membrane_energy(_unpack(shell, qm)[0])) / (2 * step)
    total = fd + fd_membrane
    assert np.abs(fd).max() > 1e-3  # the bending energy is loaded
    assert np.abs(g - total).max() < 1e-6 * np.abs(total).max(), np.abs(g - total).max()
    # the Hessian's columns against central differences of the analytic gradient
    hess = shell.hessian(*_unpack(shell, q)).toarray()
    assert np.abs(hess - hess.T).max() < 1e-10 * np.abs(hess).max()
    step = 1e-6
    cols = rng.choice(n, size=min(n, 40), replace=False)
    for i in cols:
        qp, qm = q.copy(), q.copy()
        qp[i] += step
        qm[i] -= step
        column = (_gradient(shell, qp) - _gradient(shell, qm)) / (2 * step)
        assert np.abs(hess[:, i] - column).max() < 2e-5 * np.abs(hess).max(), (i, np.abs(hess[:, i] - column).max())


@pytest.mark.parametrize("variant", VARIANTS)
def test_rest_is_equilibrium_and_rigid_motion_costs_nothing(variant):
    rng = np.random.default_rng(1)
    v, t = _curved_mesh("disk", rng)
    shell = DiscreteShell(v, t, SILICONE, 0.02, bending="koiter", midedge=variant)
    q_rot = np.linalg.qr(rng.standard_normal((3, 3)))[0]
    q_rot *= np.sign(np.linalg.det(q_rot))
    moved = v @ q_rot.T + np.array([3.0, -2.0, 7.0])
    assert shell.bending_energy(v) == 0.0
    f, g = shell.generalized_forces(v)
    assert np.abs(f).max() < 1e-9 and (g.size == 0 or np.abs(g).max() < 1e-12)  # membrane round-off only
    assert shell.bending_energy(v, g if g.size else None) == 0.0
    assert shell.bending_energy(moved) < 1e-20
    bent = v + 0.05 * rng.standard_normal(v.shape)
    d = 0.1 * rng.standard_normal(shell.n_directors) if shell.n_directors else None
    assert shell.bending_energy(bent, d) == pytest.approx(shell.bending_energy(bent @ q_rot.T + 5.0, d), rel=1e-10)


def _director_minimum(shell, x):
    """The bending energy minimised over the director angles (Newton on the director block; quadratic to
    first order, a few steps)."""
    n = 3 * shell.n_vertices
    d = np.zeros(shell.n_directors)
    active = shell.koiter.director_dofs
    for _ in range(8):
        g = -shell.generalized_forces(x, d)[1]
        h = shell.hessian(x, d)[n:, n:].tocsc()[active][:, active]
        from scipy.sparse.linalg import spsolve

        d[active] -= spsolve(h.tocsc(), g[active])
    return shell.bending_energy(x, d)


def _on_cylinder(v, kappa):
    u = v[:, 0]
    return np.column_stack((np.sin(kappa * u) / kappa, v[:, 1], (1 - np.cos(kappa * u)) / kappa))


def _on_sphere(v, kappa):
    r = np.hypot(v[:, 0], v[:, 1])
    scale = np.where(r > 0, np.sin(kappa * r) / (kappa * np.maximum(r, 1e-300)), 1.0)
    return np.column_stack((v[:, 0] * scale, v[:, 1] * scale, (1 - np.cos(kappa * r)) / kappa))


def _energy_per_triangle(shell, x, d):
    k = shell.koiter
    phi = np.empty((len(k.triangles), 3))
    KK.triangle_curvatures(k.edge_angles(x), d, k.edge_psi_weight, k.edge_director_weight, k.tri_edges,
                           k.tri_edge_sign, k.curvature_code, phi)
    dphi = phi - k.tri_rest_phi
    return np.einsum("ti,tij,tj->t", dphi, k.tri_bending_form, dphi)


def _inner(shell):
    """Triangles with no vertex on the boundary."""
    k = shell.koiter
    on_boundary = np.zeros(shell.n_vertices, dtype=bool)
    on_boundary[k.edges[k.n_interior:, :2].ravel()] = True
    return ~on_boundary[shell.triangles].any(axis=1)


def _mesh(kind: str, edge: float):
    if kind == "disk":
        return disk_mesh(1.0, edge)
    n = round(2.0 / edge)
    return strip_mesh(2.0, 2.0, n, n, start=-1.0, diagonals=kind)


@pytest.mark.parametrize("curvature", CURVATURES)
@pytest.mark.parametrize("variant", VARIANTS)
def test_chord_plane_cylinder_stores_exactly_the_plate_energy(curvature, variant):
    """Chord-plane cylinder mesh (rows pattern, rest directors): each inner triangle has b = kappa e e^T and
    stores (D/2) kappa^2 A, whatever Poisson's ratio (the open ends miss 1 / n of it: free edges)."""
    kappa, h = 0.2, 0.02
    v, t = strip_mesh(1.0, 0.5, 40, 10)
    shell = DiscreteShell(v, t, SILICONE, h, curvature=curvature, bending="koiter", midedge=variant)
    w = _energy_per_triangle(shell, _on_cylinder(v, kappa), np.zeros(len(shell.koiter.edges)))
    inner = _inner(shell)
    exact = 0.5 * SILICONE.bending_stiffness(h) * kappa**2 * shell.rest_areas[inner].sum()
    assert w[inner].sum() == pytest.approx(exact, rel=2e-4)


def _circumcentre_distances(x, edges, kappa):
    """Exact half angles on a sphere of curvature kappa: beta = -kappa d, d the signed distance of the edge
    from the circumcentre of its side-A face."""
    p0, p1, p2 = x[edges[:, 0]], x[edges[:, 1]], x[edges[:, 2]]
    ab, ac = p1 - p0, p2 - p0
    n = np.cross(ab, ac)
    centre = p0 + (np.cross(n, ab) * np.sum(ac * ac, 1)[:, None] + np.cross(ac, n) * np.sum(ab * ab, 1)[:, None]) \
        / (2.0 * np.sum(n * n, 1))[:, None]
    mid = 0.5 * (p0 + p1)
    d = np.linalg.norm(mid - centre, axis=1) * np.sign(np.sum((p2 - mid) * (centre - mid), 1))
    return -kappa * d


@pytest.mark.parametrize("mesh", ["disk", "rows", "uniform", "checkerboard", "crossed"])
def test_exact_directors_on_a_sphere_store_the_continuum_energy(mesh):
    """Any mesh inscribed in a sphere, directors at the exact mid-edge normals (half angle kappa d_i):
    sum_i l_i d_i m_i m_i^T = A I makes b = kappa I, so W = (D/2) 2 (1 + nu) kappa^2 A (both terms of Eq. 11);
    and that director field is stationary (dW/dtheta = 0) on every interior edge."""
    kappa, h, nu = 0.2, 0.02, SILICONE.poisson_ratio
    v, t = _mesh(mesh, 0.1)
    shell = DiscreteShell(v, t, SILICONE, h, curvature="angle", bending="koiter", midedge="director")
    k = shell.koiter
    x = _on_sphere(v, kappa)
    d = _circumcentre_distances(x, k.edges, kappa) - k.edge_psi_weight * k.edge_angles(x)
    w = _energy_per_triangle(shell, x, d)
    exact = 0.5 * SILICONE.bending_stiffness(h) * 2.0 * (1.0 + nu) * kappa**2 * shell.rest_areas
    assert w.sum() / exact.sum() - 1.0 == pytest.approx(0.0, abs=5e-3)
    assert np.abs(w / exact - 1.0).max() < 0.02
    moment = shell.generalized_forces(x, d)[1]
    assert np.abs(moment[: k.n_interior]).max() < 1e-2 * np.abs(moment[k.n_interior:]).max()


@pytest.mark.parametrize("shape", ["cylinder", "sphere"])
def test_director_minimum_converges_on_the_ring_mesh(shape):
    """A uniform bending imposed on the chassis' ring mesh, directors at their minimum: the free boundary
    directors relax a boundary layer a few cells wide, an O(h) energy deficit (first order: halves with the
    edge). The hinge model is +10 % for cylinders and -48 % for spheres on this mesh, not converging."""
    kappa, h, nu = 0.2, 0.02, SILICONE.poisson_ratio
    errors = []
    for edge in (0.1, 0.05):
        v, t = disk_mesh(1.0, edge)
        shell = DiscreteShell(v, t, SILICONE, h, curvature="angle", bending="koiter", midedge="director")
        x = _on_cylinder(v, kappa) if shape == "cylinder" else _on_sphere(v, kappa)
        factor = 1.0 if shape == "cylinder" else 2.0 * (1.0 + nu)
        exact = 0.5 * SILICONE.bending_stiffness(h) * factor * kappa**2 * shell.rest_areas.sum()
        errors.append(_director_minimum(shell, x) / exact - 1.0)
    assert -0.1 < errors[0] < errors[1] < 0.0 and 1.7 < errors[0] / errors[1] < 2.3, errors


def test_bad_input_is_refused():
    v, t = strip_mesh(1.0, 0.5, 2, 2)
    with pytest.raises(ValueError, match="bending = 'plate'"):
        DiscreteShell(v, t, SILICONE, 0.02, bending="plate")
    with pytest.raises(ValueError, match="midedge = 'normal'"):
        DiscreteShell(v, t, SILICONE, 0.02, bending="koiter", midedge="normal")
    shell = DiscreteShell(v, t, SILICONE, 0.02, bending="koiter")
    with pytest.raises(ValueError, match="directors have shape"):
        shell.bending_energy(v, np.zeros(3))
    with pytest.raises(ValueError, match="hinge bending model has no director"):
        DiscreteShell(v, t, SILICONE, 0.02).bending_energy(v, np.zeros(3))
    with pytest.raises(ValueError, match="directors have shape"):
        shell.damping_forces(v, np.zeros_like(v), np.zeros(3))
    with pytest.raises(ValueError, match="hinge bending model has no director"):
        DiscreteShell(v, t, SILICONE, 0.02).damping_forces(v, np.zeros_like(v), np.zeros(3))
