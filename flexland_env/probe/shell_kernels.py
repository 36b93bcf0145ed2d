"""Numba kernels of the discrete shell (paper Eq. 7-12): energies, forces, damping, Hessians.

Every kernel is a plain function over arrays; positions ``x`` and velocities ``v`` are
``(n_vertices, 3)`` float64 arrays [m], [m/s].  Force kernels *add* into ``f`` (so a
simulator can sum several force fields into one buffer without allocating) and return the
energy [J] (or the dissipated power [W]) of what they added.  Rest data are built once by
:class:`flexland_env.probe.shell.DiscreteShell`:

``triangles (nt, 3) int64``
    vertex indices; edge ``i`` of a triangle is the edge opposite its vertex ``i``,
    running from vertex ``(i+1) % 3`` to vertex ``(i+2) % 3``.
``tri_rest_sq (nt, 3) float64``
    rest squared edge lengths [m^2].
``tri_stiffness (nt, 3, 3) float64``
    membrane quadratic form ``K`` [N/m^3]: ``W_m = delta^T K delta`` with
    ``delta_i = l_i^2 - rest_l_i^2`` (Eq. 7-8, see :func:`membrane_quadratic_form`).
``hinges (nh, 4) int64``
    ``(v0, v1, v2, v3)``: shared edge ``v0 -> v1``, triangle A = ``(v0, v1, v2)`` and
    triangle B = ``(v1, v0, v3)`` in the mesh orientation.
``hinge_stiffness (nh,) float64``
    ``k_e`` [J]: ``W_b = k_e (Phi(psi) - rest_phi)^2`` (Eq. 9-11).
``hinge_rest_phi (nh,) float64``
    ``Phi`` of the rest bend angle.
``tri_loss_time (nt,)``, ``hinge_loss_time (nh,)`` float64
    Kelvin–Voigt retardation times [s].
``curvature int``
    which ``Phi`` of Eq. 10: :data:`CURVATURE_ANGLE`, :data:`CURVATURE_SIN`,
    :data:`CURVATURE_TAN` (the paper's default).

Bend angle: ``psi = pi - theta`` with ``theta`` the dihedral angle of Eq. 9-10 (flat =
pi), signed: ``psi > 0`` when the normals of A and B turn positively about ``v0 -> v1``.

Damping (Kelvin–Voigt): the Rayleigh function is ``R = sum_t tau_t dd^T K_t dd +
sum_e tau_e k_e (dPhi/dt)^2`` with ``dd_i = d(l_i^2)/dt``; damping force ``-dR/dv``,
dissipated power ``2 R >= 0``.  Both rates vanish for rigid motions.

Fused kernels: :func:`add_membrane_forces_with_damping` and
:func:`add_bending_forces_with_damping` do the elastic and the damping force of an element in
one pass (one gather, shared geometry; the two forces may go to two arrays) and return ``(energy, power)``.

Hessians: the membrane Hessian is analytic; the hinge Hessian is an element-local
central finite difference of the analytic hinge gradient (12 x 12 per hinge,
symmetrised).  They are written as COO triplets (dof = 3 * vertex + component).
"""

from __future__ import annotations

import numpy as np
from numba import njit

# error_model="numpy": a collapsed triangle or a hinge folded flat gives inf / nan instead of
# raising inside a compiled loop, so the integrator can say at which step and point it happened.
CURVATURE_ANGLE = 0  # Phi = pi - theta
CURVATURE_SIN = 1  # Phi = 2 sin((pi - theta) / 2)
CURVATURE_TAN = 2  # Phi = 2 tan((pi - theta) / 2), the paper's choice
CURVATURE_CODES = {"angle": CURVATURE_ANGLE, "sin": CURVATURE_SIN, "tan": CURVATURE_TAN}

_HESSIAN_REL_STEP = 6e-6  # finite-difference step of the hinge Hessian, relative to the edge length


# ---------------------------------------------------------------------------- rest data
def membrane_quadratic_form(rest_edges_2d, area, young_modulus, poisson_ratio, thickness):
    """Membrane quadratic forms ``K`` (nt, 3, 3) of triangles, Eq. 7-8 (NumPy, rest data).

    The Green strain of a triangle is linear in the squared-length changes
    ``delta_i``: ``eps = sum_i delta_i M_i`` with ``M_i = -(t_j t_k^T + t_k t_j^T) / (16 A^2)``
    (``t_i`` the rest edge vector ``i`` turned by 90 degrees, ``|t_i| = l_i``, ``(i, j, k)`` a
    cyclic permutation), which satisfies ``e_j^T eps e_j = delta_j / 2``.  (The printed
    Eq. 7 has ``1 / (8 A^2)``: that is twice the Green strain.)  Then Eq. 8,
    ``W = A E h / (2 (1 - nu^2)) [(1 - nu) tr(eps^2) + nu tr(eps)^2] = delta^T K delta``.

    Args:
        rest_edges_2d: (nt, 3, 2) rest edge vectors in an in-plane orthonormal frame [m].
        area: (nt,) rest areas [m^2]; young_modulus [Pa], poisson_ratio [-],
            thickness [m]: scalars or (nt,) arrays.
    """
    t = np.stack((-rest_edges_2d[..., 1], rest_edges_2d[..., 0]), axis=-1)
    tj = t[:, [1, 2, 0]]
    tk = t[:, [2, 0, 1]]
    m = -(np.einsum("tia,tib->tiab", tj, tk) + np.einsum("tia,tib->tiab", tk, tj))
    m /= 16.0 * area[:, None, None, None] ** 2
    tr = np.einsum("tiaa->ti", m)
    trmm = np.einsum("tiab,tjba->tij", m, m)
    nu = np.broadcast_to(poisson_ratio, area.shape)[:, None, None]
    scale = area * young_modulus * thickness / (2.0 * (1.0 - np.asarray(poisson_ratio) ** 2))
    return scale[:, None, None] * ((1.0 - nu) * trmm + nu * np.einsum("ti,tj->tij", tr, tr))


# ------------------------------------------------------------------- element helpers
# Small vectors are 3-tuples of floats: Numba keeps them in registers, so the element loops
# below touch memory only to read x, v and the rest data and to add into f.  The hinge
# helpers are inlined by Numba (``inline="always"``): LLVM left them as calls, which made
# add_bending_forces 2.4x slower on the chassis (52 against 22 us per call, measured as in
# scripts/bench.py shell).  Numba's cache does not see edits of inlined callees: after
# editing them, delete the __pycache__ *.nbi / *.nbc files.
@njit(cache=True, error_model="numpy")
def _row(x, i):
    """Row ``i`` of an (n, 3) array as a 3-tuple."""
    return x[i, 0], x[i, 1], x[i, 2]


@njit(cache=True, error_model="numpy")
def _sub(a, b):
    return a[0] - b[0], a[1] - b[1], a[2] - b[2]


@njit(cache=True, error_model="numpy")
def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@njit(cache=True, error_model="numpy")
def _cross(a, b):
    return a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]


@njit(cache=True, error_model="numpy")
def _scaled(c, a):
    return c * a[0], c * a[1], c * a[2]


@njit(cache=True, error_model="numpy")
def _add_scaled(f, i, c, a):
    """``f[i] += c * a``."""
    f[i, 0] += c * a[0]
    f[i, 1] += c * a[1]
    f[i, 2] += c * a[2]


@njit(cache=True, error_model="numpy")
def _triangle_edges(x, triangles, t):
    """Edge vectors ``(e0, e1, e2)`` of triangle ``t`` in ``x`` (positions [m] or velocities
    [m/s]): ``e_i = x[(i+2)%3] - x[(i+1)%3]``, the edge opposite vertex ``i``."""
    p0 = _row(x, triangles[t, 0])
    p1 = _row(x, triangles[t, 1])
    p2 = _row(x, triangles[t, 2])
    return _sub(p2, p1), _sub(p0, p2), _sub(p1, p0)


@njit(cache=True, error_model="numpy")
def _quadratic_form_gradient(kmat, t, d):
    """``(d^T K_t d, s)`` with ``s = 2 K_t d`` (the derivative of ``d^T K_t d``), ``d`` a 3-tuple."""
    a0 = kmat[t, 0, 0] * d[0] + kmat[t, 0, 1] * d[1] + kmat[t, 0, 2] * d[2]
    a1 = kmat[t, 1, 0] * d[0] + kmat[t, 1, 1] * d[1] + kmat[t, 1, 2] * d[2]
    a2 = kmat[t, 2, 0] * d[0] + kmat[t, 2, 1] * d[1] + kmat[t, 2, 2] * d[2]
    return a0 * d[0] + a1 * d[1] + a2 * d[2], (2.0 * a0, 2.0 * a1, 2.0 * a2)


@njit(cache=True, error_model="numpy")
def _membrane_element(x, triangles, tri_rest_sq, tri_stiffness, t):
    """Membrane energy [J] of triangle ``t``, its edge vectors ``e`` [m] and the conjugate
    ``s = dW/d(delta)`` [N/m] of the squared-length changes ``delta``."""
    e = _triangle_edges(x, triangles, t)
    delta = (_dot(e[0], e[0]) - tri_rest_sq[t, 0], _dot(e[1], e[1]) - tri_rest_sq[t, 1],
             _dot(e[2], e[2]) - tri_rest_sq[t, 2])
    w, s = _quadratic_form_gradient(tri_stiffness, t, delta)
    return w, e, s


@njit(cache=True, error_model="numpy")
def _membrane_damping_element(v, triangles, tri_stiffness, t, e):
    """``(dd^T K_t dd [W/s], s = 2 K_t dd [N/(m s)])`` of triangle ``t`` with edges ``e`` [m];
    ``dd_i = d(l_i^2)/dt = 2 e_i . (v_head - v_tail)`` [m^2/s]."""
    du = _triangle_edges(v, triangles, t)
    dd = (2.0 * _dot(e[0], du[0]), 2.0 * _dot(e[1], du[1]), 2.0 * _dot(e[2], du[2]))
    return _quadratic_form_gradient(tri_stiffness, t, dd)


@njit(cache=True, error_model="numpy")
def _add_edge_forces(f, triangles, t, e, s, scale):
    """``f += scale * sum_i s_i d(l_i^2)/dx`` over triangle ``t`` (``d(l_i^2)/dx = +-2 e_i`` at
    the head and tail of edge ``i``)."""
    for k in range(3):
        c0 = 2.0 * s[0] * e[0][k]
        c1 = 2.0 * s[1] * e[1][k]
        c2 = 2.0 * s[2] * e[2][k]
        f[triangles[t, 0], k] += scale * (c1 - c2)
        f[triangles[t, 1], k] += scale * (c2 - c0)
        f[triangles[t, 2], k] += scale * (c0 - c1)


@njit(cache=True, inline="always", error_model="numpy")
def _hinge_geometry(x, hinges, h):
    """Bend angle and its gradient of hinge ``h`` at positions ``x`` [m].

    Returns ``(sin_part, cos_part, g)``: ``psi = atan2(sin_part, cos_part)`` with
    ``sin_part = |nA| |nB| sin(psi)``, ``cos_part = |nA| |nB| cos(psi)`` [m^4], and
    ``g = (dpsi/dp0, ..., dpsi/dp3)`` [1/m] (``p_a`` the position of vertex ``hinges[h, a]``).
    With ``e = p1 - p0``, ``nA = e x (p2 - p0)``,
    ``nB = (p3 - p0) x e``: ``dpsi/dp2 = -|e| nA / |nA|^2``, ``dpsi/dp3 = -|e| nB / |nB|^2``
    and the edge vertices take ``-(1 - s)`` and ``-s`` of them, ``s`` the projection of the
    opposite vertex on the edge in units of ``|e|`` (the hinge-angle gradient of
    Wardetzky et al. 2007 / Tamstorf & Grinspun 2013).
    """
    p0 = _row(x, hinges[h, 0])
    e = _sub(_row(x, hinges[h, 1]), p0)
    a = _sub(_row(x, hinges[h, 2]), p0)
    b = _sub(_row(x, hinges[h, 3]), p0)
    na = _cross(e, a)
    nb = _cross(b, e)
    e2 = _dot(e, e)
    inv_e2 = 1.0 / e2
    elen = np.sqrt(e2)
    sin_part = _dot(_cross(na, nb), e) * (elen * inv_e2)
    cos_part = _dot(na, nb)
    sa = _dot(a, e) * inv_e2
    sb = _dot(b, e) * inv_e2
    g2 = _scaled(-elen / _dot(na, na), na)
    g3 = _scaled(-elen / _dot(nb, nb), nb)
    g0 = (-(1.0 - sa) * g2[0] - (1.0 - sb) * g3[0], -(1.0 - sa) * g2[1] - (1.0 - sb) * g3[1],
          -(1.0 - sa) * g2[2] - (1.0 - sb) * g3[2])
    g1 = (-sa * g2[0] - sb * g3[0], -sa * g2[1] - sb * g3[1], -sa * g2[2] - sb * g3[2])
    return sin_part, cos_part, (g0, g1, g2, g3)


@njit(cache=True, inline="always", error_model="numpy")
def _curvature(sin_part, cos_part, curvature):
    """``(Phi, dPhi/dpsi)`` of Eq. 10 at the bend angle ``psi = atan2(sin_part, cos_part)``.

    For ``2 tan(psi / 2)`` no trigonometry: with ``r = hypot(sin_part, cos_part)``,
    ``tan(psi / 2) = sin_part / (r + cos_part) = (r - cos_part) / sin_part`` (the form without
    cancellation is taken) and ``dPhi/dpsi = 1 / cos^2(psi / 2) = 1 + tan^2(psi / 2)``.
    """
    if curvature == CURVATURE_TAN:
        r = np.sqrt(sin_part * sin_part + cos_part * cos_part)
        if cos_part >= 0.0:
            half_tan = sin_part / (r + cos_part)
        else:
            half_tan = (r - cos_part) / sin_part
        return 2.0 * half_tan, 1.0 + half_tan * half_tan
    psi = np.arctan2(sin_part, cos_part)
    if curvature == CURVATURE_SIN:
        return 2.0 * np.sin(0.5 * psi), np.cos(0.5 * psi)
    return psi, 1.0


@njit(cache=True, inline="always", error_model="numpy")
def _bending_element(x, hinges, h, k_e, rest_phi, curvature):
    """Energy [J] of hinge ``h`` at positions ``x`` [m], ``dW/dpsi`` [J] and the bend-angle
    gradient ``g`` [1/m] (so that ``dW/dp_a = dW/dpsi g_a``)."""
    sin_part, cos_part, g = _hinge_geometry(x, hinges, h)
    phi, dphi_dpsi = _curvature(sin_part, cos_part, curvature)
    dphi = phi - rest_phi
    return k_e * dphi * dphi, 2.0 * k_e * dphi * dphi_dpsi, g


@njit(cache=True, error_model="numpy")
def _add_hinge_forces(f, hinges, h, g, scale):
    """``f[hinges[h, a]] += scale * g_a`` for the four vertices of hinge ``h``."""
    for a in range(4):
        _add_scaled(f, hinges[h, a], scale, g[a])


# ----------------------------------------------------------------------- membrane
@njit(cache=True, error_model="numpy")
def membrane_energy(x, triangles, tri_rest_sq, tri_stiffness):
    """Total membrane energy W_m [J] (Eq. 7-8)."""
    w = 0.0
    for t in range(triangles.shape[0]):
        w += _membrane_element(x, triangles, tri_rest_sq, tri_stiffness, t)[0]
    return w


@njit(cache=True, error_model="numpy")
def add_membrane_forces(x, triangles, tri_rest_sq, tri_stiffness, f):
    """Add the membrane force -dW_m/dx [N] into ``f``; return W_m [J]."""
    w = 0.0
    for t in range(triangles.shape[0]):
        wt, e, s = _membrane_element(x, triangles, tri_rest_sq, tri_stiffness, t)
        w += wt
        _add_edge_forces(f, triangles, t, e, s, -1.0)
    return w


@njit(cache=True, error_model="numpy")
def add_membrane_damping_forces(x, v, triangles, tri_stiffness, tri_loss_time, f):
    """Add the Kelvin–Voigt membrane damping force [N] into ``f``; return the dissipated
    power [W] (>= 0).  Strain rate: ``d(l_i^2)/dt = 2 e_i . (v_head - v_tail)``."""
    power = 0.0
    for t in range(triangles.shape[0]):
        e = _triangle_edges(x, triangles, t)
        r, s = _membrane_damping_element(v, triangles, tri_stiffness, t, e)
        tau = tri_loss_time[t]
        power += 2.0 * tau * r
        _add_edge_forces(f, triangles, t, e, s, -tau)
    return power


@njit(cache=True, error_model="numpy")
def add_membrane_forces_with_damping(x, v, triangles, tri_rest_sq, tri_stiffness, tri_loss_time, f, f_damping):
    """One pass over the triangles doing :func:`add_membrane_forces` and
    :func:`add_membrane_damping_forces`: adds the membrane force -dW_m/dx [N] into ``f`` and the
    Kelvin–Voigt membrane damping force [N] into ``f_damping`` (which may be ``f`` itself: then
    each element's two forces are summed and added once); returns ``(W_m [J], dissipated power
    [W])``.  Equal to the two separate calls up to round-off."""
    one = _same_array(f, f_damping)
    w = 0.0
    power = 0.0
    for t in range(triangles.shape[0]):
        wt, e, s = _membrane_element(x, triangles, tri_rest_sq, tri_stiffness, t)
        r, sd = _membrane_damping_element(v, triangles, tri_stiffness, t, e)
        tau = tri_loss_time[t]
        w += wt
        power += 2.0 * tau * r
        if one:
            _add_edge_forces(f, triangles, t, e, (s[0] + tau * sd[0], s[1] + tau * sd[1], s[2] + tau * sd[2]), -1.0)
        else:
            _add_edge_forces(f, triangles, t, e, s, -1.0)
            _add_edge_forces(f_damping, triangles, t, e, sd, -tau)
    return w, power


@njit(cache=True, error_model="numpy")
def membrane_hessian_triplets(x, triangles, tri_rest_sq, tri_stiffness, rows, cols, vals):
    """Analytic membrane Hessian d^2 W_m / dx^2 as COO triplets, 81 per triangle
    (``rows``, ``cols``, ``vals`` of length 81 nt).  ``H = sum_ij 2 K_ij grad(delta_i)
    grad(delta_j)^T + sum_i s_i hess(delta_i)`` with ``s = 2 K delta``."""
    gd = np.zeros((3, 9))  # grad(delta_i) in local dofs
    h = np.empty((9, 9))
    for t in range(triangles.shape[0]):
        _, e, s = _membrane_element(x, triangles, tri_rest_sq, tri_stiffness, t)
        gd[:, :] = 0.0
        for i in range(3):
            hd, tl = (i + 2) % 3, (i + 1) % 3
            for k in range(3):
                gd[i, 3 * hd + k] = 2.0 * e[i][k]
                gd[i, 3 * tl + k] = -2.0 * e[i][k]
        for a in range(9):
            for b in range(9):
                acc = 0.0
                for i in range(3):
                    for j in range(3):
                        acc += 2.0 * tri_stiffness[t, i, j] * gd[i, a] * gd[j, b]
                h[a, b] = acc
        for i in range(3):
            hd, tl = (i + 2) % 3, (i + 1) % 3
            c = 2.0 * s[i]
            for k in range(3):
                h[3 * hd + k, 3 * hd + k] += c
                h[3 * tl + k, 3 * tl + k] += c
                h[3 * hd + k, 3 * tl + k] -= c
                h[3 * tl + k, 3 * hd + k] -= c
        base = 81 * t
        for a in range(9):
            for b in range(9):
                rows[base + 9 * a + b] = 3 * triangles[t, a // 3] + a % 3
                cols[base + 9 * a + b] = 3 * triangles[t, b // 3] + b % 3
                vals[base + 9 * a + b] = h[a, b]


# ------------------------------------------------------------------------ bending
@njit(cache=True, error_model="numpy")
def hinge_angles(x, hinges):
    """Signed bend angles psi = pi - theta [rad] of all hinges (allocates the result)."""
    out = np.empty(hinges.shape[0])
    for h in range(hinges.shape[0]):
        sin_part, cos_part, _ = _hinge_geometry(x, hinges, h)
        out[h] = np.arctan2(sin_part, cos_part)
    return out


@njit(cache=True, error_model="numpy")
def hinge_curvatures(x, hinges, curvature):
    """``Phi`` of Eq. 10 of all hinges (allocates the result), computed as the force kernels
    do, so that rest data built from it give exactly zero bending force at rest."""
    out = np.empty(hinges.shape[0])
    for h in range(hinges.shape[0]):
        sin_part, cos_part, _ = _hinge_geometry(x, hinges, h)
        out[h] = _curvature(sin_part, cos_part, curvature)[0]
    return out


@njit(cache=True, error_model="numpy")
def bending_energy(x, hinges, hinge_stiffness, hinge_rest_phi, curvature):
    """Total bending energy W_b [J] (Eq. 9-11)."""
    total = 0.0
    for h in range(hinges.shape[0]):
        total += _bending_element(x, hinges, h, hinge_stiffness[h], hinge_rest_phi[h], curvature)[0]
    return total


@njit(cache=True, error_model="numpy")
def add_bending_forces(x, hinges, hinge_stiffness, hinge_rest_phi, curvature, f):
    """Add the bending force -dW_b/dx [N] into ``f``; return W_b [J]."""
    total = 0.0
    for h in range(hinges.shape[0]):
        w, dw_dpsi, g = _bending_element(x, hinges, h, hinge_stiffness[h], hinge_rest_phi[h], curvature)
        total += w
        _add_hinge_forces(f, hinges, h, g, -dw_dpsi)
    return total


@njit(cache=True, inline="always", error_model="numpy")
def _hinge_damping(v, hinges, h, g, dphi_dpsi, coefficient):
    """Hinge ``h``'s Kelvin–Voigt damping: with ``g`` its bend-angle gradient [1/m] (or any rows
    indexable as ``g[a][k]``), its rate ``dPhi/dt = dphi_dpsi sum_a g_a . v_a`` (velocities relative
    to ``v0``: ``g`` sums to zero, so a translation gives exactly zero) and ``c = coefficient dPhi/dt``
    (coefficient ``2 tau_e k_e``); returns ``(dissipated power c dPhi/dt [W], c)``, the force being
    ``-c dphi_dpsi g_a`` on vertex ``a``."""
    i0 = hinges[h, 0]
    rate = 0.0
    for a in range(1, 4):
        i = hinges[h, a]
        rate += g[a][0] * (v[i, 0] - v[i0, 0]) + g[a][1] * (v[i, 1] - v[i0, 1]) + g[a][2] * (v[i, 2] - v[i0, 2])
    rate *= dphi_dpsi
    c = coefficient * rate
    return c * rate, c


@njit(cache=True, inline="always", error_model="numpy")
def _add_hinge_damping(f, v, hinges, h, g, dphi_dpsi, coefficient):
    """Add hinge ``h``'s Kelvin–Voigt damping force (:func:`_hinge_damping`) into ``f``; returns its power [W]."""
    power, c = _hinge_damping(v, hinges, h, g, dphi_dpsi, coefficient)
    for a in range(4):
        i = hinges[h, a]
        for k in range(3):
            f[i, k] -= c * dphi_dpsi * g[a][k]
    return power


@njit(cache=True, inline="always")
def _same_array(a, b):
    """True when ``a`` and ``b`` are views of the same memory (the fused kernels' one-array case)."""
    return a.ctypes.data == b.ctypes.data


@njit(cache=True, error_model="numpy")
def add_bending_damping_forces(x, v, hinges, hinge_stiffness, curvature, hinge_loss_time, f):
    """Add the Kelvin–Voigt bending damping force [N] into ``f``; return the dissipated
    power [W] (>= 0).  Rate: ``dPhi/dt = Phi'(psi) grad(psi) . v``."""
    power = 0.0
    for h in range(hinges.shape[0]):
        sin_part, cos_part, g = _hinge_geometry(x, hinges, h)
        dphi_dpsi = _curvature(sin_part, cos_part, curvature)[1]
        power += _add_hinge_damping(f, v, hinges, h, g, dphi_dpsi, 2.0 * hinge_loss_time[h] * hinge_stiffness[h])
    return power


@njit(cache=True, error_model="numpy")
def hinge_rate_gradients(x, hinges, curvature, out):
    """Each hinge's ``dPhi/dx`` at positions ``x`` [m] into ``out`` (nh, 4, 3) [1/m]: ``Phi'(psi) grad(psi)`` at
    its four vertices, so that its rate is ``dPhi/dt = sum_a out[h, a] . v_a`` (:func:`add_bending_damping_forces_at`)."""
    for h in range(hinges.shape[0]):
        sin_part, cos_part, g = _hinge_geometry(x, hinges, h)
        dphi_dpsi = _curvature(sin_part, cos_part, curvature)[1]
        for a in range(4):
            for k in range(3):
                out[h, a, k] = dphi_dpsi * g[a][k]


@njit(cache=True, error_model="numpy")
def add_bending_damping_forces_at(gradients, v, hinges, hinge_stiffness, hinge_loss_time, f):
    """:func:`add_bending_damping_forces` at the positions whose :func:`hinge_rate_gradients` are ``gradients``:
    the force is linear in the velocities ``v`` there, so a solver that evaluates it at many velocities and the
    same positions computes the hinges' geometry once. Returns the dissipated power [W]."""
    power = 0.0
    for h in range(hinges.shape[0]):
        power += _add_hinge_damping(f, v, hinges, h, gradients[h], 1.0, 2.0 * hinge_loss_time[h] * hinge_stiffness[h])
    return power


@njit(cache=True, error_model="numpy")
def add_bending_forces_with_damping(x, v, hinges, hinge_stiffness, hinge_rest_phi, curvature, hinge_loss_time, f,
                                    f_damping):
    """One pass over the hinges doing :func:`add_bending_forces` and
    :func:`add_bending_damping_forces`: adds the bending force -dW_b/dx [N] into ``f`` and the
    Kelvin–Voigt bending damping force [N] into ``f_damping`` (which may be ``f`` itself: then
    each hinge's two forces are summed and added once); returns ``(W_b [J], dissipated power
    [W])``.  Equal to the two separate calls up to round-off."""
    one = _same_array(f, f_damping)
    total = 0.0
    power = 0.0
    for h in range(hinges.shape[0]):
        sin_part, cos_part, g = _hinge_geometry(x, hinges, h)
        phi, dphi_dpsi = _curvature(sin_part, cos_part, curvature)
        k_e = hinge_stiffness[h]
        dphi = phi - hinge_rest_phi[h]
        total += k_e * dphi * dphi
        if one:
            p, c = _hinge_damping(v, hinges, h, g, dphi_dpsi, 2.0 * hinge_loss_time[h] * k_e)
            _add_hinge_forces(f, hinges, h, g, -(2.0 * k_e * dphi + c) * dphi_dpsi)
        else:
            _add_hinge_forces(f, hinges, h, g, -2.0 * k_e * dphi * dphi_dpsi)
            p = _add_hinge_damping(f_damping, v, hinges, h, g, dphi_dpsi, 2.0 * hinge_loss_time[h] * k_e)
        power += p
    return total, power


@njit(cache=True, error_model="numpy")
def bending_hessian_triplets(x, hinges, hinge_stiffness, hinge_rest_phi, curvature, rows, cols, vals):
    """Bending Hessian d^2 W_b / dx^2 as COO triplets, 144 per hinge: element-local
    central differences of the analytic hinge gradient, symmetrised."""
    p = np.empty((4, 3))  # the hinge's positions, perturbed one coordinate at a time
    local = np.arange(4).reshape(1, 4)  # hinge (0, 1, 2, 3) of p
    h12 = np.empty((12, 12))
    for hh in range(hinges.shape[0]):
        for a in range(4):
            for k in range(3):
                p[a, k] = x[hinges[hh, a], k]
        edge = _sub(_row(p, 1), _row(p, 0))
        step = _HESSIAN_REL_STEP * np.sqrt(_dot(edge, edge))
        k_e, rest_phi = hinge_stiffness[hh], hinge_rest_phi[hh]
        for b in range(12):
            vb, kb = b // 3, b % 3
            x0 = p[vb, kb]
            p[vb, kb] = x0 + step
            _, dw_plus, g_plus = _bending_element(p, local, 0, k_e, rest_phi, curvature)
            p[vb, kb] = x0 - step
            _, dw_minus, g_minus = _bending_element(p, local, 0, k_e, rest_phi, curvature)
            p[vb, kb] = x0
            for a in range(12):
                h12[a, b] = (dw_plus * g_plus[a // 3][a % 3] - dw_minus * g_minus[a // 3][a % 3]) / (2.0 * step)
        base = 144 * hh
        for a in range(12):
            for b in range(12):
                rows[base + 12 * a + b] = 3 * hinges[hh, a // 3] + a % 3
                cols[base + 12 * a + b] = 3 * hinges[hh, b // 3] + b % 3
                vals[base + 12 * a + b] = 0.5 * (h12[a, b] + h12[b, a])
