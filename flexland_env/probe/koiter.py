"""Koiter bending per triangle from the mid-edge second fundamental form (paper Eq. 10-11): rest data, supports,
evaluation.

Per triangle (rest area ``A``, rest edge lengths ``l_i``, ``m_i`` the unit in-plane normal of edge ``i``), the
bending strain is the change of the discrete second fundamental form

    b = sum_i Phi_i l_i / (2 A) m_i m_i^T ,

the Crouzeix-Raviart interpolation of the three mid-edge normals (``grad`` of the basis function of edge ``i``
is ``l_i m_i / A``, and a mid-edge normal at half angle ``beta_i`` from the face has the in-plane part
``sin(beta_i) m_i``; ``Phi = 2 sin(beta)`` is that exactly, ``2 beta`` and ``2 tan(beta)`` are Eq. 10's other
two functions). Eq. 11 per triangle, ``W_t = A (D / 2) [(1 - nu) tr(db^2) + nu tr(db)^2]``,
``D = E h^3 / (12 (1 - nu^2))``, is then a quadratic form in the three changes ``dPhi_i = Phi_i - rest Phi_i``:

    W_t = dPhi^T C dPhi,   C_ij = D l_i l_j / (8 A) [(1 - nu) (m_i . m_j)^2 + nu] .

The half angle ``beta`` of each edge (:mod:`flexland_env.probe.koiter_kernels`):

* ``midedge="average"``: the mid-edge normal bisects the two faces, ``beta = psi / 2`` on both sides
  (``psi`` the bend angle of the hinge model); on a free boundary edge it is the face normal (``beta = 0``);
* ``midedge="director"``: a director angle ``theta`` per edge (an extra degree of freedom) turns it about the
  edge, ``beta = psi / 2 + theta`` on side A and ``psi / 2 - theta`` on side B; on a free boundary edge
  ``beta = theta``. The directors carry no inertia: a static solution minimises over them;
* a clamped boundary edge (:meth:`KoiterBending.clamp_edges`): the mid-edge normal is held at the rest normal
  of its face, ``beta`` is the angle between the face and that fixed plane.

Small-strain limit: for a triangle inscribed in a sphere of curvature ``kappa`` with exact mid-edge normals,
``beta_i = kappa d_i`` (``d_i`` the distance of edge ``i`` from the circumcentre) and the divergence theorem
gives ``sum_i l_i d_i m_i m_i^T = A I``, so ``b = kappa I`` exactly and ``W_t = A (D/2) 2 (1 + nu) kappa^2``;
on a cylinder meshed by chord planes ``b = kappa e e^T`` and ``W_t = A (D/2) kappa^2`` (tested).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from . import koiter_kernels as KK

__all__ = ["MIDEDGE_VARIANTS", "KoiterBending"]

MIDEDGE_VARIANTS = ("director", "average")


class KoiterBending:
    """Rest data and evaluation of the per-triangle Koiter bending energy.

    Args:
        rest_positions: (n, 3) [m]; triangles: (nt, 3); topology: their
            :class:`~flexland_env.probe.shell.EdgeTopology`.
        bending_stiffness: (nt,) plate rigidity D [N m]; poisson_ratio: (nt,).
        curvature: Eq. 10's function code (:data:`~flexland_env.probe.shell_kernels.CURVATURE_CODES`).
        midedge: ``"director"`` (a director angle per edge) or ``"average"`` (bisecting mid-edge normals).

    Attributes: the kernel arguments of :mod:`flexland_env.probe.koiter_kernels` (``edges``, ``edge_kind``,
    ``edge_ghost``, ``edge_psi_weight``, ``edge_director_weight``, ``tri_edges``, ``tri_edge_sign``,
    ``tri_bending_form``, ``tri_rest_phi``, ``curvature_code``), ``n_interior`` (the first edges, in the order
    of the hinge model's hinges) and ``n_directors`` (the director angles: one per edge, or none).
    """

    def __init__(self, rest_positions, triangles, topology, bending_stiffness, poisson_ratio, curvature_code: int,
                 midedge: str = "director"):
        if midedge not in MIDEDGE_VARIANTS:
            raise ValueError(f"midedge = {midedge!r}; allowed: {MIDEDGE_VARIANTS}")
        self.rest_positions = rest_positions
        self.triangles = triangles
        self.midedge = midedge
        self.curvature_code = int(curvature_code)
        top = topology
        ni, nb = len(top.first), len(top.boundary)
        ne = ni + nb
        self.n_interior = ni
        self.edges = np.ascontiguousarray(np.vstack((
            np.column_stack((top.tails[top.first], top.heads[top.first], top.opposite[top.first],
                             top.opposite[top.second])),
            np.column_stack((top.tails[top.boundary], top.heads[top.boundary], top.opposite[top.boundary],
                             np.full(nb, -1))))), dtype=np.int64)
        tri_edges = np.empty(3 * len(triangles), dtype=np.int64)
        sign = np.empty(3 * len(triangles))
        tri_edges[top.first] = np.arange(ni)
        tri_edges[top.second] = np.arange(ni)
        tri_edges[top.boundary] = ni + np.arange(nb)
        sign[top.first] = 1.0
        sign[top.second] = -1.0
        sign[top.boundary] = 1.0
        self.tri_edges = tri_edges.reshape(-1, 3)
        self.tri_edge_sign = sign.reshape(-1, 3)
        self.edge_kind = np.r_[np.full(ni, KK.EDGE_INTERIOR), np.full(nb, KK.EDGE_FREE)].astype(np.int64)
        self.edge_ghost = np.zeros((ne, 3))
        self.edge_psi_weight = np.r_[np.full(ni, 0.5), np.zeros(nb)]
        self.edge_director_weight = np.full(ne, 1.0 if midedge == "director" else 0.0)
        self.tri_bending_form = np.ascontiguousarray(self._bending_form(bending_stiffness, poisson_ratio))
        self._set_rest_phi()

    def _bending_form(self, d, nu) -> np.ndarray:
        """``C`` (nt, 3, 3) [J]: ``C_ij = D l_i l_j / (8 A) [(1 - nu) (m_i . m_j)^2 + nu]``."""
        p = self.rest_positions[self.triangles]
        e = p[:, [2, 0, 1]] - p[:, [1, 2, 0]]
        area = 0.5 * np.linalg.norm(np.cross(e[:, 0], e[:, 1]), axis=1)
        length = np.linalg.norm(e, axis=2)
        cos = np.einsum("tik,tjk->tij", e, e) / (length[:, :, None] * length[:, None, :])
        nu = np.asarray(nu, dtype=float)[:, None, None]
        scale = (np.asarray(d, dtype=float) / (8.0 * area))[:, None, None]
        return scale * length[:, :, None] * length[:, None, :] * ((1.0 - nu) * cos**2 + nu)

    def _set_rest_phi(self) -> None:
        psi = self.edge_angles(self.rest_positions)
        self.tri_rest_phi = np.empty((len(self.triangles), 3))
        KK.triangle_curvatures(psi, np.zeros(len(self.edges)), self.edge_psi_weight, self.edge_director_weight,
                               self.tri_edges, self.tri_edge_sign, self.curvature_code, self.tri_rest_phi)

    @property
    def kernel_arrays(self) -> KK.KoiterArrays:
        """The rest data as the dynamics kernels take them (:class:`~flexland_env.probe.koiter_kernels.KoiterArrays`)."""
        return KK.KoiterArrays(self.edges, self.edge_kind, self.edge_ghost, self.edge_psi_weight,
                               self.edge_director_weight, self.tri_edges, self.tri_edge_sign, self.tri_bending_form,
                               self.tri_rest_phi, np.int64(self.curvature_code))

    def condense_directors(self, x, directors=None) -> tuple[np.ndarray, int]:
        """The director angles [rad] (``n_directors``,) that minimise the energy at positions ``x`` (Newton from
        ``directors``, :func:`~flexland_env.probe.koiter_kernels.solve_directors`) and the Newton iterations it
        took (negative: not converged); none for ``midedge="average"``."""
        ne, nt = len(self.edges), len(self.triangles)
        theta = np.array(self._directors(directors), dtype=float)
        if not self.n_directors:
            return np.zeros(0), 0
        psi = self.edge_angles(x)
        iterations = KK.solve_directors(psi, theta, self.kernel_arrays, np.empty(ne), np.empty((nt, 3, 3)),
                                        np.empty(ne), np.empty(ne), np.empty((4, ne)))
        return theta, int(iterations)

    @property
    def n_directors(self) -> int:
        return len(self.edges) if self.midedge == "director" else 0

    @property
    def director_dofs(self) -> np.ndarray:
        """Edges whose director angle enters the energy (all but the clamped ones; none for ``average``)."""
        return np.flatnonzero(self.edge_director_weight != 0.0) if self.n_directors else np.zeros(0, np.int64)

    # ---------------------------------------------------------------------------------------- supports
    def clamp_edges(self, vertices) -> np.ndarray:
        """Clamp the boundary edges whose two ends are both in ``vertices``: their mid-edge normal is held at the
        rest normal of their face (a fixed plane through the edge and the rest mirror image of the opposite
        vertex), and their director angle leaves the energy. Returns the clamped edge indices."""
        held = np.zeros(len(self.rest_positions), dtype=bool)
        held[np.asarray(vertices, dtype=np.int64)] = True
        boundary = np.arange(self.n_interior, len(self.edges))
        e = self.edges[boundary]
        chosen = boundary[held[e[:, 0]] & held[e[:, 1]]]
        x = self.rest_positions
        p0, p1, p2 = x[self.edges[chosen, 0]], x[self.edges[chosen, 1]], x[self.edges[chosen, 2]]
        u = (p1 - p0) / np.linalg.norm(p1 - p0, axis=1)[:, None]
        foot = p0 + np.einsum("ij,ij->i", p2 - p0, u)[:, None] * u
        self.edge_ghost[chosen] = 2.0 * foot - p2
        self.edge_kind[chosen] = KK.EDGE_CLAMPED
        self.edge_psi_weight[chosen] = 1.0
        self.edge_director_weight[chosen] = 0.0
        self._set_rest_phi()
        return chosen

    # -------------------------------------------------------------------------------------- evaluation
    def _directors(self, directors) -> np.ndarray:
        ne = len(self.edges)
        if directors is None:
            return np.zeros(ne)
        d = np.ascontiguousarray(directors, dtype=float)
        if d.shape != (self.n_directors,):
            raise ValueError(f"directors have shape {d.shape}; expected ({self.n_directors},) "
                             f"(midedge = {self.midedge!r})")
        return d if self.n_directors else np.zeros(ne)

    def edge_angles(self, x) -> np.ndarray:
        """Per edge: the bend angle (interior), the angle to the clamp plane (clamped), 0 (free) [rad]."""
        ne = len(self.edges)
        psi, grad = np.empty(ne), np.empty((ne, 4, 3))
        KK.edge_angle_derivatives(x, self.edges, self.edge_kind, self.edge_ghost, psi, grad, grad, False)
        return psi

    def energy(self, x, directors=None) -> float:
        """Bending energy [J] at positions x [m] and director angles [rad]."""
        return KK.koiter_energy(self.edge_angles(x), self._directors(directors), self.edge_psi_weight,
                                self.edge_director_weight, self.tri_edges, self.tri_edge_sign, self.tri_bending_form,
                                self.tri_rest_phi, self.curvature_code)

    def add_forces(self, x, directors, f) -> tuple[float, np.ndarray]:
        """Add ``-dW/dx`` [N] into ``f`` (n, 3); return ``(W [J], -dW/dtheta [J] per director)``."""
        arrays = self.kernel_arrays
        scratch = KK.koiter_scratch(arrays)
        w = KK.add_koiter_forces(x, self._directors(directors), arrays, scratch, f)
        return w, -scratch.dw_dtheta[: self.n_directors]

    def hessian(self, x, directors=None) -> sp.csr_matrix:
        """Analytic Hessian [N/m, N, J] over the positions (3n) and the director angles (``n_directors``)."""
        ne, nt, n = len(self.edges), len(self.triangles), len(self.rest_positions)
        psi, grad, hess = np.empty(ne), np.empty((ne, 4, 3)), np.empty((ne, 12, 12))
        KK.edge_angle_derivatives(x, self.edges, self.edge_kind, self.edge_ghost, psi, grad, hess, True)
        m = KK.HESSIAN_SLOTS**2 * nt
        rows, cols, vals = np.empty(m, np.int64), np.empty(m, np.int64), np.empty(m)
        KK.koiter_hessian_triplets(psi, grad, hess, self._directors(directors), self.kernel_arrays, n, rows, cols, vals)
        keep = rows >= 0
        size = 3 * n + self.n_directors
        return sp.coo_matrix((vals[keep], (rows[keep], cols[keep])), shape=(size, size)).tocsr()
