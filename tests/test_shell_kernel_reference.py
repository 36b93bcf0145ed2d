"""Discrete-shell step kernels against a straightforward NumPy reference (to round-off), and the
fused kernels against the separate ones."""

import numpy as np
import pytest

from flexland_env.probe import shell_kernels as K
from flexland_env.probe.chassis import disk_mesh
from flexland_env.probe.materials import Material
from flexland_env.probe.shell import DiscreteShell

RUBBER = Material("test_rubber", 5.0e6, 0.35, 1100.0, 0.02)
EXTRA_ROWS = 3  # rows past the shell's vertices, as the simulator's extra mass points
TOL = 1e-12


def _state(curvature, seed=1):
    """Curved irregular disk shell; positions and velocities with extra (unused) rows."""
    rng = np.random.default_rng(seed)
    v, t = disk_mesh(1.0, 0.3)
    v[:, 2] = 0.05 * rng.standard_normal(len(v))
    shell = DiscreteShell(v, t, RUBBER, 0.02, curvature=curvature)
    x = np.vstack((shell.rest_positions + 0.05 * rng.standard_normal(v.shape), rng.standard_normal((EXTRA_ROWS, 3))))
    return shell, x, rng.standard_normal(x.shape)


def _reference_membrane(shell, x, v):
    """(W_m, elastic force, damping power, damping force), vectorised over triangles."""
    tri = shell.triangles
    head, tail = tri[:, [2, 0, 1]], tri[:, [1, 2, 0]]  # edge i runs from vertex (i+1)%3 to (i+2)%3
    e, du = x[head] - x[tail], v[head] - v[tail]
    delta = np.einsum("tik,tik->ti", e, e) - shell.tri_rest_sq
    rate = 2.0 * np.einsum("tik,tik->ti", e, du)
    out = []
    for d, scale in ((delta, np.ones(len(tri))), (rate, shell.tri_loss_time)):
        kd = np.einsum("tij,tj->ti", shell.tri_stiffness, d)
        edge_force = -scale[:, None, None] * 4.0 * kd[:, :, None] * e  # -scale dW/d(l_i^2) d(l_i^2)/dx_head
        f = np.zeros_like(x)
        np.add.at(f, head, edge_force)
        np.add.at(f, tail, -edge_force)
        out += [np.sum(scale * np.einsum("ti,ti->t", d, kd)), f]
    w, f_elastic, r, f_damping = out
    return w, f_elastic, 2.0 * r, f_damping


def _reference_bending(shell, x, v):
    """(W_b, elastic force, damping power, damping force) with the trigonometric Phi of Eq. 10."""
    p = x[shell.hinges]
    e, a, b = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0], p[:, 3] - p[:, 0]
    na, nb = np.cross(e, a), np.cross(b, e)
    elen = np.linalg.norm(e, axis=1)
    psi = np.arctan2(np.einsum("hk,hk->h", np.cross(na, nb), e) / elen, np.einsum("hk,hk->h", na, nb))
    g2 = -(elen / np.einsum("hk,hk->h", na, na))[:, None] * na
    g3 = -(elen / np.einsum("hk,hk->h", nb, nb))[:, None] * nb
    sa = (np.einsum("hk,hk->h", a, e) / elen**2)[:, None]
    sb = (np.einsum("hk,hk->h", b, e) / elen**2)[:, None]
    grad = np.stack((-(1 - sa) * g2 - (1 - sb) * g3, -sa * g2 - sb * g3, g2, g3), axis=1)
    phi, dphi = {
        "angle": (psi, np.ones_like(psi)),
        "sin": (2.0 * np.sin(psi / 2), np.cos(psi / 2)),
        "tan": (2.0 * np.tan(psi / 2), 1.0 / np.cos(psi / 2) ** 2),
    }[shell.curvature]
    k = shell.hinge_stiffness
    rate = dphi * np.einsum("hak,hak->h", grad, v[shell.hinges])
    out = [np.sum(k * (phi - shell.hinge_rest_phi) ** 2), None, np.sum(2.0 * shell.hinge_loss_time * k * rate**2), None]
    for slot, coefficient in ((1, 2.0 * k * (phi - shell.hinge_rest_phi)), (3, 2.0 * shell.hinge_loss_time * k * rate)):
        f = np.zeros_like(x)
        np.add.at(f, shell.hinges, -(coefficient * dphi)[:, None, None] * grad)
        out[slot] = f
    return tuple(out)


def _separate(shell, x, v):
    """The four step kernels, each into its own buffer: (W_m, f), (W_b, f), (P_m, f), (P_b, f)."""
    s = shell
    calls = (
        (K.add_membrane_forces, (x, s.triangles, s.tri_rest_sq, s.tri_stiffness)),
        (K.add_bending_forces, (x, s.hinges, s.hinge_stiffness, s.hinge_rest_phi, s.curvature_code)),
        (K.add_membrane_damping_forces, (x, v, s.triangles, s.tri_stiffness, s.tri_loss_time)),
        (K.add_bending_damping_forces, (x, v, s.hinges, s.hinge_stiffness, s.curvature_code, s.hinge_loss_time)),
    )
    out = []
    for kernel, args in calls:
        f = np.zeros_like(x)
        out.append((kernel(*args, f), f))
    return out


def _assert_close(value, reference):
    scale = np.abs(reference).max()
    assert scale > 0
    assert np.abs(value - reference).max() <= TOL * scale


@pytest.mark.parametrize("curvature", ["angle", "sin", "tan"])
def test_step_kernels_match_numpy_reference(curvature):
    shell, x, v = _state(curvature)
    assert np.abs(shell.hinge_rest_phi).max() > 0.01  # curved rest shape: Phi_rest enters
    (w_m, f_m), (w_b, f_b), (p_m, fd_m), (p_b, fd_b) = _separate(shell, x, v)
    ref_m, ref_b = _reference_membrane(shell, x, v), _reference_bending(shell, x, v)
    for value, reference in ((w_m, ref_m[0]), (w_b, ref_b[0]), (p_m, ref_m[2]), (p_b, ref_b[2])):
        assert value == pytest.approx(reference, rel=TOL)
    for value, reference in ((f_m, ref_m[1]), (f_b, ref_b[1]), (fd_m, ref_m[3]), (fd_b, ref_b[3])):
        _assert_close(value, reference)
        assert np.all(value[shell.n_vertices:] == 0.0)  # extra rows untouched


def test_rest_shape_gives_exactly_zero_bending_force():
    shell = _state("tan")[0]
    f = np.zeros_like(shell.rest_positions)
    assert K.add_bending_forces(shell.rest_positions, shell.hinges, shell.hinge_stiffness, shell.hinge_rest_phi,
                                shell.curvature_code, f) == 0.0
    assert np.all(f == 0.0)


@pytest.mark.parametrize("curvature", ["angle", "sin", "tan"])
def test_fused_kernels_equal_sum_of_separate_ones(curvature):
    shell, x, v = _state(curvature)
    s = shell
    (w_m, f_m), (w_b, f_b), (p_m, fd_m), (p_b, fd_b) = _separate(shell, x, v)
    f_membrane, f_bending, fd_membrane, fd_bending = (np.zeros_like(x) for _ in range(4))
    fused_m = K.add_membrane_forces_with_damping(x, v, s.triangles, s.tri_rest_sq, s.tri_stiffness, s.tri_loss_time,
                                                 f_membrane, fd_membrane)
    fused_b = K.add_bending_forces_with_damping(x, v, s.hinges, s.hinge_stiffness, s.hinge_rest_phi, s.curvature_code,
                                                s.hinge_loss_time, f_bending, fd_bending)
    assert fused_m == pytest.approx((w_m, p_m), rel=TOL)
    assert fused_b == pytest.approx((w_b, p_b), rel=TOL)
    for fused, separate in ((f_membrane, f_m), (fd_membrane, fd_m), (f_bending, f_b), (fd_bending, fd_b)):
        _assert_close(fused, separate)
    one_m, one_b = np.zeros_like(x), np.zeros_like(x)  # both forces into one array (its own branch)
    assert K.add_membrane_forces_with_damping(x, v, s.triangles, s.tri_rest_sq, s.tri_stiffness, s.tri_loss_time,
                                              one_m, one_m) == pytest.approx((w_m, p_m), rel=TOL)
    assert K.add_bending_forces_with_damping(x, v, s.hinges, s.hinge_stiffness, s.hinge_rest_phi, s.curvature_code,
                                             s.hinge_loss_time, one_b, one_b) == pytest.approx((w_b, p_b), rel=TOL)
    _assert_close(one_m, f_m + fd_m)
    _assert_close(one_b, f_b + fd_b)


@pytest.mark.parametrize("curvature", ["angle", "sin", "tan"])
def test_bending_damping_from_the_rate_gradients_matches_the_numpy_reference(curvature):
    # the damping stage's form: the hinges' dPhi/dx computed once at the positions, the force then linear in v
    shell, x, v = _state(curvature)
    s = shell
    gradients = np.zeros((len(s.hinges), 4, 3))
    K.hinge_rate_gradients(x, s.hinges, s.curvature_code, gradients)
    _, _, power, force = _reference_bending(shell, x, v)
    for velocities in (v, -2.0 * v):  # linear in the velocities, quadratic in the power
        f = np.zeros_like(x)
        got = K.add_bending_damping_forces_at(gradients, velocities, s.hinges, s.hinge_stiffness, s.hinge_loss_time, f)
        scale = velocities[0, 0] / v[0, 0]
        assert got == pytest.approx(scale ** 2 * power, rel=TOL)
        _assert_close(f, scale * force)
