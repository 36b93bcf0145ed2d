"""Numba kernels of the per-triangle Koiter bending (paper Eq. 10-11 with the mid-edge second fundamental form).

Every kernel is a plain function over arrays. Positions ``x`` are ``(n_vertices, 3)`` [m]; director angles
``directors`` are ``(n_edges,)`` [rad]. Rest data are built by :class:`flexland_env.probe.koiter.KoiterBending`:

``edges (ne, 4) int64``
    ``(v0, v1, v2, v3)``: edge ``v0 -> v1``, side A = ``(v0, v1, v2)`` and side B = ``(v1, v0, v3)`` in the mesh
    orientation; ``v3 = -1`` on the boundary (side A only).
``edge_kind (ne,) int64``
    :data:`EDGE_INTERIOR`, :data:`EDGE_FREE` (boundary, no support of its rotation) or :data:`EDGE_CLAMPED`
    (boundary whose mid-edge normal is held at the normal of the fixed point ``edge_ghost[k]`` side).
``edge_ghost (ne, 3) float64``
    the fixed point that spans the clamp plane with a clamped edge [m] (unused for other kinds).
``edge_psi_weight (ne,)``, ``edge_director_weight (ne,) float64``
    the half angle of side A is ``beta = w_psi psi + sign w_dir theta``: ``w_psi`` is 1/2 on interior edges (the
    mid-edge normal bisects the two faces), 1 on clamped edges (the normal is the clamp plane's), 0 on free edges;
    ``w_dir`` is 1 where the edge has a free director angle, 0 otherwise (the average-normal variant, clamped
    edges).
``tri_edges (nt, 3) int64``, ``tri_edge_sign (nt, 3) float64``
    the edge opposite each vertex of a triangle and +1 (the triangle is that edge's side A) or -1 (side B).
``tri_bending_form (nt, 3, 3) float64``
    the quadratic form ``C`` [J] of the triangle: ``W_t = dPhi^T C dPhi`` (see :mod:`flexland_env.probe.koiter`).
``tri_rest_phi (nt, 3) float64``
    ``Phi`` of each triangle's three edges at rest.
``curvature int``
    Eq. 10's function of the half angle, ``Phi = 2 beta`` (:data:`CURVATURE_ANGLE`), ``2 sin(beta)``
    (:data:`CURVATURE_SIN`) or ``2 tan(beta)`` (:data:`CURVATURE_TAN`): with ``beta = psi / 2`` these are the
    hinge model's ``psi``, ``2 sin(psi/2)``, ``2 tan(psi/2)``.

Edge angle ``psi`` (signed, flat = 0, the hinge model's convention) with ``e = p1 - p0``, ``a = p2 - p0``,
``b = p3 - p0``: ``psi = atan2(Y, X)``, ``X = nA . nB = (e.a)(e.b) - |e|^2 (a.b)`` and
``Y = (nA x nB) . e/|e| = -|e| det(e, a, b)`` (``nA = e x a``, ``nB = b x e``). Both are polynomials in ``e, a, b``
(with ``|e|``), so the gradient and the Hessian of ``psi`` follow in closed form from those of ``X`` and ``Y``.

Hessians are written as COO triplets over the degrees of freedom ``3 * vertex + component`` and
``3 * n_vertices + edge`` (director angles); an unused slot has row and column ``-1``.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from .shell_kernels import CURVATURE_SIN, CURVATURE_TAN, _cross, _dot, _row, _sub

__all__ = ["EDGE_CLAMPED", "EDGE_FREE", "EDGE_INTERIOR", "KoiterArrays", "KoiterScratch", "add_koiter_damping_forces",
           "add_koiter_dynamics", "add_koiter_forces", "edge_angle_derivatives", "koiter_energy",
           "koiter_hessian_triplets", "koiter_scratch", "solve_directors", "triangle_curvatures"]

EDGE_INTERIOR = 0
EDGE_FREE = 1
EDGE_CLAMPED = 2
HESSIAN_SLOTS = 21  # local dofs of a triangle: its 3 vertices, the 3 opposite vertices, its 3 director angles


# ------------------------------------------------------------------------------------------- edge angle
@njit(cache=True, inline="always", error_model="numpy")
def _eps(k, q, v):
    """``sum_m eps_klm v_m`` (Levi-Civita contraction)."""
    if k == q:
        return 0.0
    m = 3 - k - q
    return v[m] if (q - k) % 3 == 1 else -v[m]


@njit(cache=True, error_model="numpy")
def _edge_angle(p0, p1, p2, p3, g, hess, want_hessian, gx, gy, hx, hy):
    """Signed angle ``psi`` [rad] at the edge ``p0 -> p1`` between the faces ``(p0, p1, p2)`` and ``(p1, p0, p3)``.

    Writes ``dpsi/dp_a`` into ``g`` (4, 3) [1/m] and, when ``want_hessian``, ``d^2 psi / dp_a dp_b`` into
    ``hess`` (12, 12) [1/m^2] (index ``3 a + component``). ``gx, gy`` (9,) and ``hx, hy`` (9, 9) are scratch:
    the derivatives of ``X`` and ``Y`` with respect to ``(e, a, b)``.
    """
    e = _sub(p1, p0)
    a = _sub(p2, p0)
    b = _sub(p3, p0)
    ea, eb, ee, ab = _dot(e, a), _dot(e, b), _dot(e, e), _dot(a, b)
    axb, bxe, exa = _cross(a, b), _cross(b, e), _cross(e, a)
    big_x = ea * eb - ee * ab
    det = _dot(e, axb)
    length = np.sqrt(ee)
    big_y = -length * det
    r2 = big_x * big_x + big_y * big_y
    for k in range(3):
        gx[k] = a[k] * eb + b[k] * ea - 2.0 * e[k] * ab
        gx[3 + k] = e[k] * eb - ee * b[k]
        gx[6 + k] = e[k] * ea - ee * a[k]
        gy[k] = -(det * e[k] / length + length * axb[k])
        gy[3 + k] = -length * bxe[k]
        gy[6 + k] = -length * exa[k]
    for k in range(3):
        ge, ga, gb = ((big_x * gy[k] - big_y * gx[k]) / r2, (big_x * gy[3 + k] - big_y * gx[3 + k]) / r2,
                      (big_x * gy[6 + k] - big_y * gx[6 + k]) / r2)
        g[0, k] = -(ge + ga + gb)
        g[1, k] = ge
        g[2, k] = ga
        g[3, k] = gb
    if want_hessian:
        for k in range(3):
            for q in range(3):
                d = 1.0 if k == q else 0.0
                hx[k, q] = a[k] * b[q] + b[k] * a[q] - 2.0 * ab * d
                hx[k, 3 + q] = d * eb + b[k] * e[q] - 2.0 * e[k] * b[q]
                hx[k, 6 + q] = a[k] * e[q] + d * ea - 2.0 * e[k] * a[q]
                hx[3 + k, 6 + q] = e[k] * e[q] - ee * d
                hx[3 + k, 3 + q] = 0.0
                hx[6 + k, 6 + q] = 0.0
                # Y = -|e| T, T = det(e, a, b): d2Y = -(T d2|e| + d|e| dT^T + dT d|e|^T + |e| d2T)
                hl = (d - e[k] * e[q] / ee) / length
                hy[k, q] = -(det * hl + (e[k] * axb[q] + axb[k] * e[q]) / length)
                hy[k, 3 + q] = -(e[k] / length * bxe[q] + length * _eps(k, q, b))
                hy[k, 6 + q] = -(e[k] / length * exa[q] - length * _eps(k, q, a))
                hy[3 + k, 6 + q] = -length * _eps(k, q, e)
                hy[3 + k, 3 + q] = 0.0
                hy[6 + k, 6 + q] = 0.0
        for i in range(3, 9):
            for j in range(i):
                hx[i, j] = hx[j, i]
                hy[i, j] = hy[j, i]
        # d2 psi = [X d2Y - Y d2X + dY dX^T - dX dY^T] / r2 - 2 dpsi (X dX + Y dY)^T / r2, in (e, a, b)
        for i in range(9):
            gi = (big_x * gy[i] - big_y * gx[i]) / r2
            for j in range(9):
                hx[i, j] = ((big_x * hy[i, j] - big_y * hx[i, j] + gy[i] * gx[j] - gx[i] * gy[j])
                            - 2.0 * gi * (big_x * gx[j] + big_y * gy[j])) / r2
        # to the four points: p0 = -(e + a + b) + ..., p1 -> e, p2 -> a, p3 -> b (scratch hx now holds d2 psi)
        for k in range(3):
            for q in range(3):
                s00 = 0.0
                for bi in range(3):
                    for bj in range(3):
                        s00 += hx[3 * bi + k, 3 * bj + q]
                hess[k, q] = s00
                for bj in range(3):
                    col = 0.0
                    for bi in range(3):
                        col += hx[3 * bi + k, 3 * bj + q]
                    hess[k, 3 * (bj + 1) + q] = -col
                    hess[3 * (bj + 1) + q, k] = -col
                for bi in range(3):
                    for bj in range(3):
                        hess[3 * (bi + 1) + k, 3 * (bj + 1) + q] = 0.5 * (hx[3 * bi + k, 3 * bj + q]
                                                                          + hx[3 * bj + q, 3 * bi + k])
        for i in range(12):  # exact symmetry (the 9 x 9 form is symmetric up to round-off)
            for j in range(i):
                m = 0.5 * (hess[i, j] + hess[j, i])
                hess[i, j] = m
                hess[j, i] = m
    return np.arctan2(big_y, big_x)


@njit(cache=True, error_model="numpy")
def edge_angle_derivatives(x, edges, edge_kind, edge_ghost, psi, grad, hess, want_hessian):
    """Each edge's angle ``psi`` [rad] into ``psi`` (ne,), its gradient into ``grad`` (ne, 4, 3) [1/m] and, when
    ``want_hessian``, its Hessian into ``hess`` (ne, 12, 12) [1/m^2].

    Interior edges: the angle between their two faces. Clamped edges: the angle between their face and the
    clamp plane through the edge and ``edge_ghost`` (a fixed point: its derivatives are written but unused).
    Free edges: 0 (no angle).
    """
    gx = np.empty(9)
    gy = np.empty(9)
    hx = np.empty((9, 9))
    hy = np.empty((9, 9))
    for k in range(edges.shape[0]):
        kind = edge_kind[k]
        if kind == EDGE_FREE:
            psi[k] = 0.0
            grad[k, :, :] = 0.0
            if want_hessian:
                hess[k, :, :] = 0.0
            continue
        p3 = _row(edge_ghost, k) if kind == EDGE_CLAMPED else _row(x, edges[k, 3])
        psi[k] = _edge_angle(_row(x, edges[k, 0]), _row(x, edges[k, 1]), _row(x, edges[k, 2]), p3, grad[k],
                             hess[k], want_hessian, gx, gy, hx, hy)


# ---------------------------------------------------------------------------------------- per triangle
@njit(cache=True, inline="always", error_model="numpy")
def _phi(beta, curvature):
    """``(Phi, dPhi/dbeta, d2Phi/dbeta2)`` of Eq. 10 at the half angle ``beta`` [rad]."""
    if curvature == CURVATURE_TAN:
        t = np.tan(beta)
        return 2.0 * t, 2.0 * (1.0 + t * t), 4.0 * t * (1.0 + t * t)
    if curvature == CURVATURE_SIN:
        s, c = np.sin(beta), np.cos(beta)
        return 2.0 * s, 2.0 * c, -2.0 * s
    return 2.0 * beta, 2.0, 0.0


@njit(cache=True, inline="always", error_model="numpy")
def _half_angle(psi, directors, edge_psi_weight, edge_director_weight, tri_edges, tri_edge_sign, t, i):
    """Half angle ``beta`` [rad] between triangle ``t``'s normal and the mid-edge normal of its edge ``i``."""
    k = tri_edges[t, i]
    return edge_psi_weight[k] * psi[k] + tri_edge_sign[t, i] * edge_director_weight[k] * directors[k]


@njit(cache=True, error_model="numpy")
def triangle_curvatures(psi, directors, edge_psi_weight, edge_director_weight, tri_edges, tri_edge_sign, curvature,
                        out):
    """``Phi`` (Eq. 10) of each triangle's three edges into ``out`` (nt, 3), from the edge angles ``psi``."""
    for t in range(tri_edges.shape[0]):
        for i in range(3):
            beta = _half_angle(psi, directors, edge_psi_weight, edge_director_weight, tri_edges, tri_edge_sign, t, i)
            out[t, i] = _phi(beta, curvature)[0]


@njit(cache=True, error_model="numpy")
def _triangle_element(psi, directors, edge_psi_weight, edge_director_weight, tri_edges, tri_edge_sign,
                      tri_bending_form, tri_rest_phi, curvature, t):
    """Energy [J] of triangle ``t``, ``c = dW/dbeta`` [J] and ``(Phi', Phi'')`` of its three edges (3-tuples),
    and ``s = 2 C dPhi`` [J]."""
    b0 = _half_angle(psi, directors, edge_psi_weight, edge_director_weight, tri_edges, tri_edge_sign, t, 0)
    b1 = _half_angle(psi, directors, edge_psi_weight, edge_director_weight, tri_edges, tri_edge_sign, t, 1)
    b2 = _half_angle(psi, directors, edge_psi_weight, edge_director_weight, tri_edges, tri_edge_sign, t, 2)
    f0, d0, dd0 = _phi(b0, curvature)
    f1, d1, dd1 = _phi(b1, curvature)
    f2, d2, dd2 = _phi(b2, curvature)
    q0, q1, q2 = f0 - tri_rest_phi[t, 0], f1 - tri_rest_phi[t, 1], f2 - tri_rest_phi[t, 2]
    c = tri_bending_form
    a0 = c[t, 0, 0] * q0 + c[t, 0, 1] * q1 + c[t, 0, 2] * q2
    a1 = c[t, 1, 0] * q0 + c[t, 1, 1] * q1 + c[t, 1, 2] * q2
    a2 = c[t, 2, 0] * q0 + c[t, 2, 1] * q1 + c[t, 2, 2] * q2
    w = a0 * q0 + a1 * q1 + a2 * q2
    s = (2.0 * a0, 2.0 * a1, 2.0 * a2)
    return w, (s[0] * d0, s[1] * d1, s[2] * d2), (d0, d1, d2), (dd0, dd1, dd2), s


@njit(cache=True, error_model="numpy")
def koiter_energy(psi, directors, edge_psi_weight, edge_director_weight, tri_edges, tri_edge_sign, tri_bending_form,
                  tri_rest_phi, curvature):
    """Total Koiter bending energy [J] (Eq. 11 per triangle) from the edge angles ``psi`` and the directors."""
    w = 0.0
    for t in range(tri_edges.shape[0]):
        w += _triangle_element(psi, directors, edge_psi_weight, edge_director_weight, tri_edges, tri_edge_sign,
                               tri_bending_form, tri_rest_phi, curvature, t)[0]
    return w


@njit(cache=True, error_model="numpy")
def koiter_edge_conjugates(psi, directors, edge_psi_weight, edge_director_weight, tri_edges, tri_edge_sign,
                           tri_bending_form, tri_rest_phi, curvature, dw_dpsi, dw_dtheta):
    """``dW/dpsi`` [J] and ``dW/dtheta`` [J] of every edge into ``dw_dpsi``, ``dw_dtheta`` (ne,) (overwritten);
    returns the bending energy [J]."""
    dw_dpsi[:] = 0.0
    dw_dtheta[:] = 0.0
    w = 0.0
    for t in range(tri_edges.shape[0]):
        wt, c, _, _, _ = _triangle_element(psi, directors, edge_psi_weight, edge_director_weight, tri_edges,
                                           tri_edge_sign, tri_bending_form, tri_rest_phi, curvature, t)
        w += wt
        for i in range(3):
            k = tri_edges[t, i]
            dw_dpsi[k] += c[i] * edge_psi_weight[k]
            dw_dtheta[k] += c[i] * tri_edge_sign[t, i] * edge_director_weight[k]
    return w


@njit(cache=True, error_model="numpy")
def add_edge_angle_forces(edges, edge_kind, grad, dw_dpsi, f):
    """``f -= dW/dpsi_k dpsi_k/dx`` over every edge (the clamp's fixed point takes nothing)."""
    for k in range(edges.shape[0]):
        c = dw_dpsi[k]
        if c == 0.0:
            continue
        top = 4 if edge_kind[k] == EDGE_INTERIOR else 3
        for a in range(top):
            v = edges[k, a]
            for j in range(3):
                f[v, j] -= c * grad[k, a, j]


@njit(cache=True, error_model="numpy")
def add_koiter_forces(x, directors, koiter, scratch, f):
    """Add the Koiter bending force ``-dW/dx`` [N] of ``koiter`` (:class:`KoiterArrays`) at positions ``x`` [m] and
    ``directors`` [rad] (not solved) into ``f``; ``-dW/dtheta`` [J] (the directors' generalised force) is left in
    ``scratch.dw_dtheta`` with the opposite sign (``dW/dtheta``). ``scratch`` (:class:`KoiterScratch`): its ``psi``,
    ``grad``, ``dw_dpsi`` and ``dw_dtheta`` are written. Returns the bending energy [J]."""
    s = scratch
    edge_angle_derivatives(x, koiter.edges, koiter.edge_kind, koiter.edge_ghost, s.psi, s.grad, s.grad, False)
    w = koiter_edge_conjugates(s.psi, directors, koiter.edge_psi_weight, koiter.edge_director_weight,
                               koiter.tri_edges, koiter.tri_edge_sign, koiter.tri_bending_form, koiter.tri_rest_phi,
                               koiter.curvature, s.dw_dpsi, s.dw_dtheta)
    add_edge_angle_forces(koiter.edges, koiter.edge_kind, s.grad, s.dw_dpsi, f)
    return w


# -------------------------------------------------------------------------------------------- Hessian
@njit(cache=True, error_model="numpy")
def koiter_hessian_triplets(psi, grad, hess, directors, koiter, n_vertices, rows, cols, vals):
    """Analytic Hessian of the Koiter bending energy of ``koiter`` (:class:`KoiterArrays`) at ``directors`` [rad] as
    COO triplets, ``21 * 21`` per triangle, into ``rows``, ``cols``, ``vals`` (dofs: 3 per vertex of the
    ``n_vertices``, then the directors).

    ``psi``, ``grad``, ``hess``: the edge angles and their derivatives (:func:`edge_angle_derivatives` with
    ``want_hessian``). Per triangle, with ``beta_i`` its half angles, ``Phi_i = Phi(beta_i)`` and
    ``s = 2 C dPhi``: ``H = sum_ij 2 C_ij Phi'_i Phi'_j grad(beta_i) grad(beta_j)^T + sum_i s_i (Phi''_i
    grad(beta_i) grad(beta_i)^T + Phi'_i hess(beta_i))``, ``beta_i = w_psi psi + sign w_dir theta`` (linear in
    ``psi`` and ``theta``). Local dofs: the triangle's vertices (slots 0-2), the vertex across each edge (3-5),
    the edges' director angles (18-20); unused slots get row and column -1.
    """
    edges, edge_kind, tri_edges, tri_edge_sign = koiter.edges, koiter.edge_kind, koiter.tri_edges, koiter.tri_edge_sign
    edge_psi_weight, edge_director_weight = koiter.edge_psi_weight, koiter.edge_director_weight
    tri_bending_form, tri_rest_phi, curvature = koiter.tri_bending_form, koiter.tri_rest_phi, koiter.curvature
    dofs = np.empty(HESSIAN_SLOTS, dtype=np.int64)
    gb = np.empty((3, HESSIAN_SLOTS))  # grad(beta_i) in local dofs
    local = np.empty((3, 4), dtype=np.int64)  # edge slot -> local vertex slot (-1: the clamp's fixed point)
    h = np.empty((HESSIAN_SLOTS, HESSIAN_SLOTS))
    n = HESSIAN_SLOTS
    for t in range(tri_edges.shape[0]):
        _, _, d1, d2, s = _triangle_element(psi, directors, edge_psi_weight, edge_director_weight, tri_edges,
                                            tri_edge_sign, tri_bending_form, tri_rest_phi, curvature, t)
        for i in range(n):
            dofs[i] = -1
        # the triangle's own vertices, in its order, from its first edge (edge 0 runs vertex 1 -> vertex 2)
        k0 = tri_edges[t, 0]
        if tri_edge_sign[t, 0] > 0:
            tv1, tv2, tv0 = edges[k0, 0], edges[k0, 1], edges[k0, 2]
        else:
            tv1, tv2, tv0 = edges[k0, 1], edges[k0, 0], edges[k0, 3]
        verts = (tv0, tv1, tv2)
        for a in range(3):
            for j in range(3):
                dofs[3 * a + j] = 3 * verts[a] + j
        gb[:, :] = 0.0
        for i in range(3):
            k = tri_edges[t, i]
            for a in range(4):
                v = edges[k, a]
                if a == 3 and edge_kind[k] != EDGE_INTERIOR:
                    slot = -1
                elif v == tv0:
                    slot = 0
                elif v == tv1:
                    slot = 1
                elif v == tv2:
                    slot = 2
                else:
                    slot = 3 + i
                    for j in range(3):
                        dofs[3 * slot + j] = 3 * v + j
                local[i, a] = slot
                if slot >= 0:
                    for j in range(3):
                        gb[i, 3 * slot + j] += edge_psi_weight[k] * grad[k, a, j]
            wd = edge_director_weight[k]
            if wd != 0.0:
                dofs[18 + i] = 3 * n_vertices + k
                gb[i, 18 + i] = tri_edge_sign[t, i] * wd
        for p in range(n):
            for q in range(n):
                acc = 0.0
                for i in range(3):
                    for j in range(3):
                        acc += 2.0 * tri_bending_form[t, i, j] * d1[i] * d1[j] * gb[i, p] * gb[j, q]
                for i in range(3):
                    acc += s[i] * d2[i] * gb[i, p] * gb[i, q]
                h[p, q] = acc
        for i in range(3):
            k = tri_edges[t, i]
            c = s[i] * d1[i] * edge_psi_weight[k]
            if c == 0.0:
                continue
            for a in range(4):
                sa = local[i, a]
                if sa < 0:
                    continue
                for b in range(4):
                    sb = local[i, b]
                    if sb < 0:
                        continue
                    for ja in range(3):
                        for jb in range(3):
                            h[3 * sa + ja, 3 * sb + jb] += c * hess[k, 3 * a + ja, 3 * b + jb]
        base = n * n * t
        for p in range(n):
            for q in range(n):
                ok = dofs[p] >= 0 and dofs[q] >= 0
                rows[base + n * p + q] = dofs[p] if ok else -1
                cols[base + n * p + q] = dofs[q] if ok else -1
                vals[base + n * p + q] = h[p, q] if ok else 0.0


# ------------------------------------------------------------------------------------------- dynamics
class KoiterArrays(NamedTuple):
    """The Koiter bending's rest data as the dynamics kernels take them (the arrays of the module docstring, from
    :class:`flexland_env.probe.koiter.KoiterBending`): ``edges``, ``edge_kind``, ``edge_ghost``, ``edge_psi_weight``,
    ``edge_director_weight``, ``tri_edges``, ``tri_edge_sign``, ``tri_bending_form`` [J], ``tri_rest_phi`` and the
    ``curvature`` code."""

    edges: np.ndarray
    edge_kind: np.ndarray
    edge_ghost: np.ndarray
    edge_psi_weight: np.ndarray
    edge_director_weight: np.ndarray
    tri_edges: np.ndarray
    tri_edge_sign: np.ndarray
    tri_bending_form: np.ndarray
    tri_rest_phi: np.ndarray
    curvature: int


#: the director solve is converged when every director's residual over its diagonal stiffness, max |g_k / H_kk|, is
#: below this [rad] (the director block is well conditioned, condition about 10: the angles are then that close), or
#: when below DIRECTOR_FLOOR it no longer halves in an iteration (round-off). So tight that the force's error from
#: the solve stays below the implicit scheme's Newton tolerance on a steel chassis.
DIRECTOR_TOLERANCE = 1e-15
#: the scaled residual [rad] below which a Newton iteration that does not halve it ends the director solve.
DIRECTOR_FLOOR = 1e-13
#: each Newton system of the director solve is solved to this fraction of the residual (inexact Newton).
DIRECTOR_FORCING = 1e-6
#: the directors' rates that minimise the Rayleigh function are solved to this fraction of their start residual.
DIRECTOR_RATE_RTOL = 1e-10
#: Newton iterations of the director solve after which it is reported as not converged.
DIRECTOR_MAX_ITERATIONS = 30
#: conjugate-gradient iterations of one director (or director-rate) linear solve at most.
DIRECTOR_MAX_CG = 2000


@njit(cache=True, error_model="numpy")
def _director_weights(koiter, t, i):
    """``sign * w_dir`` of edge ``i`` of triangle ``t``: d(beta_i)/d(theta_k)."""
    return koiter.tri_edge_sign[t, i] * koiter.edge_director_weight[koiter.tri_edges[t, i]]


@njit(cache=True, error_model="numpy")
def director_system(psi, directors, koiter, gradient, blocks):
    """``dW/dtheta`` [J] per edge into ``gradient`` (ne,) and each triangle's 3 x 3 block of ``d2W/dtheta2`` [J]
    into ``blocks`` (nt, 3, 3) (signs and weights included: ``H = sum_t P_t^T blocks[t] P_t``); returns W [J]."""
    gradient[:] = 0.0
    c = koiter.tri_bending_form
    w = 0.0
    for t in range(koiter.tri_edges.shape[0]):
        wt, conj, d1, d2, s = _triangle_element(psi, directors, koiter.edge_psi_weight, koiter.edge_director_weight,
                                                koiter.tri_edges, koiter.tri_edge_sign, c, koiter.tri_rest_phi,
                                                koiter.curvature, t)
        w += wt
        for i in range(3):
            gi = _director_weights(koiter, t, i)
            gradient[koiter.tri_edges[t, i]] += conj[i] * gi
            for j in range(3):
                blocks[t, i, j] = 2.0 * c[t, i, j] * d1[i] * d1[j] * gi * _director_weights(koiter, t, j)
            blocks[t, i, i] += s[i] * d2[i] * gi * gi
    return w


@njit(cache=True, error_model="numpy")
def _block_product(tri_edges, blocks, v, out):
    """``out = sum_t P_t^T blocks[t] P_t v`` over the edge unknowns."""
    out[:] = 0.0
    for t in range(tri_edges.shape[0]):
        k0, k1, k2 = tri_edges[t, 0], tri_edges[t, 1], tri_edges[t, 2]
        v0, v1, v2 = v[k0], v[k1], v[k2]
        out[k0] += blocks[t, 0, 0] * v0 + blocks[t, 0, 1] * v1 + blocks[t, 0, 2] * v2
        out[k1] += blocks[t, 1, 0] * v0 + blocks[t, 1, 1] * v1 + blocks[t, 1, 2] * v2
        out[k2] += blocks[t, 2, 0] * v0 + blocks[t, 2, 1] * v1 + blocks[t, 2, 2] * v2


@njit(cache=True, error_model="numpy")
def block_diagonal(tri_edges, blocks, out):
    """The diagonal of ``sum_t P_t^T blocks[t] P_t`` into ``out`` (ne,)."""
    out[:] = 0.0
    for t in range(tri_edges.shape[0]):
        for i in range(3):
            out[tri_edges[t, i]] += blocks[t, i, i]


@njit(cache=True, error_model="numpy")
def scaled_residual(residual, diagonal):
    """``max_k |residual_k / diagonal_k|`` over the unknowns with a positive diagonal (the others are not unknowns)."""
    worst = 0.0
    for k in range(residual.shape[0]):
        if diagonal[k] > 0.0:
            r = abs(residual[k] / diagonal[k])
            if not r <= worst:  # NaN propagates
                worst = r
    return worst


@njit(cache=True, error_model="numpy")
def block_cg(tri_edges, blocks, diagonal, rhs, x, scratch, tolerance):
    """Solve ``(sum_t P_t^T blocks[t] P_t) x = rhs`` by Jacobi-preconditioned conjugate gradients from ``x = 0``
    until ``max |r_k / H_kk| <= tolerance``; unknowns with a zero diagonal stay 0. ``scratch`` (4, ne). Returns the
    iterations (negative: not converged in :data:`DIRECTOR_MAX_CG`)."""
    r, z, p, q = scratch[0], scratch[1], scratch[2], scratch[3]
    n = rhs.shape[0]
    rz = 0.0
    for k in range(n):
        x[k] = 0.0
        r[k] = rhs[k]
        z[k] = r[k] / diagonal[k] if diagonal[k] > 0.0 else 0.0
        p[k] = z[k]
        rz += r[k] * z[k]
    for it in range(DIRECTOR_MAX_CG):
        if scaled_residual(r, diagonal) <= tolerance:
            return it
        _block_product(tri_edges, blocks, p, q)
        pq = 0.0
        for k in range(n):
            pq += p[k] * q[k]
        if not pq > 0.0:
            return -it - 1
        alpha = rz / pq
        rz_new = 0.0
        for k in range(n):
            x[k] += alpha * p[k]
            r[k] -= alpha * q[k]
            z[k] = r[k] / diagonal[k] if diagonal[k] > 0.0 else 0.0
            rz_new += r[k] * z[k]
        beta = rz_new / rz
        rz = rz_new
        for k in range(n):
            p[k] = z[k] + beta * p[k]
    return -DIRECTOR_MAX_CG if scaled_residual(r, diagonal) > tolerance else DIRECTOR_MAX_CG


@njit(cache=True, error_model="numpy")
def solve_directors(psi, directors, koiter, gradient, blocks, diagonal, step, scratch):
    """Minimise the bending energy over the director angles at fixed edge angles ``psi``: Newton from the given
    ``directors`` (ne,) [rad] (updated in place), each Newton system by :func:`block_cg`, until
    ``max |dW/dtheta_k / H_kk| <= DIRECTOR_TOLERANCE`` [rad] (or its round-off floor, :data:`DIRECTOR_FLOOR`).
    ``gradient``, ``diagonal``, ``step`` (ne,),
    ``blocks`` (nt,3,3) and ``scratch`` (4,ne) are workspace. Returns the Newton iterations taken (negative: not
    converged in :data:`DIRECTOR_MAX_ITERATIONS`)."""
    previous = np.inf
    for it in range(DIRECTOR_MAX_ITERATIONS + 1):
        director_system(psi, directors, koiter, gradient, blocks)
        block_diagonal(koiter.tri_edges, blocks, diagonal)
        residual = scaled_residual(gradient, diagonal)
        if residual <= DIRECTOR_TOLERANCE or (residual < DIRECTOR_FLOOR and residual > 0.5 * previous):
            return it
        previous = residual
        if it == DIRECTOR_MAX_ITERATIONS:
            break
        for k in range(gradient.shape[0]):
            gradient[k] = -gradient[k]
        block_cg(koiter.tri_edges, blocks, diagonal, gradient, step, scratch,
                 max(DIRECTOR_FORCING * residual, 0.1 * DIRECTOR_TOLERANCE))
        for k in range(directors.shape[0]):
            directors[k] += step[k]
    return -DIRECTOR_MAX_ITERATIONS


@njit(cache=True, error_model="numpy")
def _curvature_slopes(psi, directors, koiter, slopes):
    """``Phi'(beta)`` of each triangle's three edges into ``slopes`` (nt, 3)."""
    for t in range(koiter.tri_edges.shape[0]):
        for i in range(3):
            beta = _half_angle(psi, directors, koiter.edge_psi_weight, koiter.edge_director_weight, koiter.tri_edges,
                               koiter.tri_edge_sign, t, i)
            slopes[t, i] = _phi(beta, koiter.curvature)[1]


@njit(cache=True, error_model="numpy")
def _edge_rates(v, koiter, grad, psi_rate):
    """``dpsi/dt = grad(psi) . v`` of every edge into ``psi_rate`` (ne,) [rad/s] (velocities relative to the edge's
    first vertex: a translation gives exactly zero)."""
    edges = koiter.edges
    for k in range(edges.shape[0]):
        if koiter.edge_kind[k] == EDGE_FREE:
            psi_rate[k] = 0.0
            continue
        top = 4 if koiter.edge_kind[k] == EDGE_INTERIOR else 3
        i0 = edges[k, 0]
        rate = 0.0
        for a in range(1, top):
            i = edges[k, a]
            for j in range(3):
                rate += grad[k, a, j] * (v[i, j] - v[i0, j])
        if top == 3:  # a clamped edge: its fixed point does not move, so v0's share is not relative
            for j in range(3):
                rate += (grad[k, 0, j] + grad[k, 1, j] + grad[k, 2, j]) * v[i0, j]
        psi_rate[k] = rate


@njit(cache=True, error_model="numpy")
def _rate_conjugates(psi_rate, director_rate, koiter, slopes, loss_time, dr_dpsi_rate, dr_dtheta_rate):
    """The Rayleigh function ``R = sum_t tau_t dPhi'^T C dPhi'`` [W/2] (``dPhi'_i = Phi'_i dbeta_i/dt``) and its
    derivatives by the edge and director rates into ``dr_dpsi_rate``, ``dr_dtheta_rate`` (ne,) [J s]."""
    dr_dpsi_rate[:] = 0.0
    dr_dtheta_rate[:] = 0.0
    c = koiter.tri_bending_form
    total = 0.0
    for t in range(koiter.tri_edges.shape[0]):
        tau = loss_time[t]
        if tau == 0.0:
            continue
        r0, r1, r2 = 0.0, 0.0, 0.0
        for i in range(3):
            k = koiter.tri_edges[t, i]
            rate = slopes[t, i] * (koiter.edge_psi_weight[k] * psi_rate[k]
                                   + _director_weights(koiter, t, i) * director_rate[k])
            if i == 0:
                r0 = rate
            elif i == 1:
                r1 = rate
            else:
                r2 = rate
        for i in range(3):
            a = 2.0 * tau * (c[t, i, 0] * r0 + c[t, i, 1] * r1 + c[t, i, 2] * r2)
            ri = r0 if i == 0 else (r1 if i == 1 else r2)
            total += 0.5 * a * ri
            k = koiter.tri_edges[t, i]
            dr_dpsi_rate[k] += a * slopes[t, i] * koiter.edge_psi_weight[k]
            dr_dtheta_rate[k] += a * slopes[t, i] * _director_weights(koiter, t, i)
    return total


@njit(cache=True, error_model="numpy")
def _rate_blocks(koiter, slopes, loss_time, blocks):
    """Each triangle's 3 x 3 block of ``d2R / dtheta'^2`` [J s] into ``blocks`` (nt, 3, 3)."""
    c = koiter.tri_bending_form
    for t in range(koiter.tri_edges.shape[0]):
        for i in range(3):
            gi = slopes[t, i] * _director_weights(koiter, t, i)
            for j in range(3):
                blocks[t, i, j] = 2.0 * loss_time[t] * c[t, i, j] * gi * slopes[t, j] * _director_weights(koiter, t, j)


class KoiterScratch(NamedTuple):
    """Workspace of :func:`add_koiter_dynamics` (ne edges, nt triangles): ``psi``, ``grad`` (ne,4,3) [1/m],
    ``dw_dpsi``, ``dw_dtheta``, ``psi_rate``, ``director_rate``, ``diagonal``, ``step`` (ne,), ``slopes`` (nt,3),
    ``blocks`` (nt,3,3), ``cg`` (4,ne)."""

    psi: np.ndarray
    grad: np.ndarray
    dw_dpsi: np.ndarray
    dw_dtheta: np.ndarray
    psi_rate: np.ndarray
    director_rate: np.ndarray
    diagonal: np.ndarray
    step: np.ndarray
    slopes: np.ndarray
    blocks: np.ndarray
    cg: np.ndarray


@njit(cache=True, error_model="numpy")
def koiter_scratch(koiter):
    """A :class:`KoiterScratch` for ``koiter``'s mesh."""
    ne, nt = koiter.edges.shape[0], koiter.tri_edges.shape[0]
    return KoiterScratch(np.empty(ne), np.empty((ne, 4, 3)), np.empty(ne), np.empty(ne), np.empty(ne), np.empty(ne),
                         np.empty(ne), np.empty(ne), np.empty((nt, 3)), np.empty((nt, 3, 3)), np.empty((4, ne)))


@njit(cache=True, error_model="numpy")
def _add_koiter_damping(v, directors, koiter, loss_time, scratch, f_damping):
    """The Kelvin-Voigt damping of the Koiter bending at the edge angles and gradients in ``scratch`` (see
    :func:`add_koiter_dynamics`) into ``f_damping``; returns ``(dissipated power [W], CG iterations)``."""
    s = scratch
    has_loss = False
    for t in range(loss_time.shape[0]):
        if loss_time[t] > 0.0:
            has_loss = True
            break
    if not has_loss:
        return 0.0, 0
    _curvature_slopes(s.psi, directors, koiter, s.slopes)
    _edge_rates(v, koiter, s.grad, s.psi_rate)
    s.director_rate[:] = 0.0
    iterations = 0
    _rate_conjugates(s.psi_rate, s.director_rate, koiter, s.slopes, loss_time, s.dw_dpsi, s.dw_dtheta)
    _rate_blocks(koiter, s.slopes, loss_time, s.blocks)
    block_diagonal(koiter.tri_edges, s.blocks, s.diagonal)
    start = scaled_residual(s.dw_dtheta, s.diagonal)
    if start > 0.0:  # the directors' rates minimise R
        for k in range(s.dw_dtheta.shape[0]):
            s.dw_dtheta[k] = -s.dw_dtheta[k]
        iterations = block_cg(koiter.tri_edges, s.blocks, s.diagonal, s.dw_dtheta, s.director_rate, s.cg,
                              DIRECTOR_RATE_RTOL * start)
        _rate_conjugates(s.psi_rate, s.director_rate, koiter, s.slopes, loss_time, s.dw_dpsi, s.dw_dtheta)
    before = 0.0
    for k in range(koiter.edges.shape[0]):
        before += s.dw_dpsi[k] * s.psi_rate[k]
    add_edge_angle_forces(koiter.edges, koiter.edge_kind, s.grad, s.dw_dpsi, f_damping)
    return before, iterations


@njit(cache=True, error_model="numpy")
def add_koiter_dynamics(x, v, directors, koiter, loss_time, scratch, f, f_damping):
    """The Koiter bending as the dynamics see it: adds the elastic force ``-dW*/dx`` [N] into ``f`` and the
    Kelvin-Voigt damping force [N] into ``f_damping`` (may be ``f``); returns ``(W* [J], dissipated power [W] >= 0,
    director Newton iterations (negative: not converged))``.

    Directors (``edge_director_weight`` 1): massless, so the points see the condensed energy
    ``W*(x) = min_theta W(x, theta)``: ``directors`` (ne,) [rad] (the warm start, updated in place) are solved by
    :func:`solve_directors`, and by the envelope theorem the force is ``-dW/dx`` at the solution. Damping:
    ``R = sum_t tau_t dPhi'^T C dPhi'`` (``loss_time`` (nt,) [s] the triangles' ``tau``, ``C`` the bending form,
    ``dPhi'_i = Phi'(beta_i) dbeta_i/dt``), minimised over the directors' rates (the massless directors' viscous
    balance ``dR/dtheta' = 0``), force ``-dR/dv`` there, power ``-F . v = dR/dv . v``. Edge angles and director
    rates vanish for rigid motions, so does the damping. ``scratch``: :func:`koiter_scratch`.
    """
    s = scratch
    edge_angle_derivatives(x, koiter.edges, koiter.edge_kind, koiter.edge_ghost, s.psi, s.grad, s.grad, False)
    iterations = 0
    for k in range(koiter.edges.shape[0]):
        if koiter.edge_director_weight[k] != 0.0:
            iterations = solve_directors(s.psi, directors, koiter, s.dw_dtheta, s.blocks, s.diagonal, s.step, s.cg)
            break
    w = koiter_edge_conjugates(s.psi, directors, koiter.edge_psi_weight, koiter.edge_director_weight,
                               koiter.tri_edges, koiter.tri_edge_sign, koiter.tri_bending_form, koiter.tri_rest_phi,
                               koiter.curvature, s.dw_dpsi, s.dw_dtheta)
    add_edge_angle_forces(koiter.edges, koiter.edge_kind, s.grad, s.dw_dpsi, f)
    power = _add_koiter_damping(v, directors, koiter, loss_time, scratch, f_damping)[0]
    return w, power, iterations


@njit(cache=True, error_model="numpy")
def add_koiter_damping_forces(x, v, directors, koiter, loss_time, scratch, f):
    """The Koiter bending's Kelvin-Voigt damping force alone (:func:`add_koiter_dynamics`) at positions ``x``,
    velocities ``v`` and the given ``directors`` (not solved) into ``f``; returns the dissipated power [W]."""
    edge_angle_derivatives(x, koiter.edges, koiter.edge_kind, koiter.edge_ghost, scratch.psi, scratch.grad,
                           scratch.grad, False)
    return _add_koiter_damping(v, directors, koiter, loss_time, scratch, f)[0]
