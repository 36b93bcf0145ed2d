"""Discrete shell on a triangle mesh (paper Sec. III.B, Eq. 7-12): rest data and evaluation.

:class:`DiscreteShell` owns the rest data of :mod:`flexland_env.probe.shell_kernels` and
evaluates energies [J], internal forces [N], Kelvin–Voigt damping and the sparse Hessian
through the Numba kernels.

Bending constant (the ambiguity of Eq. 9)
-----------------------------------------
Per hinge ``e`` (edge length ``l``, ``A_e`` the summed rest area of its two triangles)
the bending strain is the rank-one tensor ``eps_b = (Phi - Phi_rest) l / A_e  s (x) s``.
Eq. 11 with that tensor, ``W_e = A_e (D / 2) [(1 - nu) tr(eps_b^2) + nu tr(eps_b)^2]``,
``D = E h^3 / (12 (1 - nu^2))``, gives ``W_e = k_e (Phi - Phi_rest)^2`` with

    k_e = (D / 2) l^2 / A_e .

Poisson's ratio enters only through ``D``: for a rank-one ``eps_b``,
``tr(eps_b^2) = tr(eps_b)^2``.  The constant is fixed by uniform (cylindrical) bending of
curvature ``kappa``: on a mesh whose triangles each span two neighbouring generator
lines, only the hinges along the generators bend, each by exactly ``psi = kappa d``
(``d`` the spacing of the generator lines), with ``A_e = l d``, so
``sum_e k_e psi^2 = (D / 2) kappa^2 sum_e l d = (D / 2) kappa^2 A`` (for ``Phi = psi``;
2 sin and 2 tan differ at order ``psi^3``).  ``tests/test_shell_structures.py`` measures it.
Because each hinge carries a rank-one curvature, hinges of different directions do not
couple: the model has no anticlastic (Poisson) relaxation, so a free strip of width
``b`` bends with the plate stiffness ``D b = E I / (1 - nu^2)``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from . import koiter_kernels as KK
from . import shell_kernels as K
from .koiter import MIDEDGE_VARIANTS, KoiterBending
from .materials import Material, material as lookup_material

__all__ = ["BENDING_MODELS", "DiscreteShell", "EdgeTopology", "edge_topology"]

BENDING_MODELS = ("hinge", "koiter")


@dataclass(frozen=True)
class EdgeTopology:
    """The edges of a consistently oriented manifold triangle mesh, as entries ``j = 3 t + i`` (edge ``i`` of
    triangle ``t``, opposite its vertex ``i``, running ``tails[j] -> heads[j]``; ``owner[j] = t``,
    ``opposite[j]`` its vertex ``i``): each interior edge is the pair of entries ``first[k]``, ``second[k]``
    (``first`` traverses it ``tails -> heads``), each boundary edge the single entry ``boundary[k]``."""

    tails: np.ndarray
    heads: np.ndarray
    owner: np.ndarray
    opposite: np.ndarray
    first: np.ndarray
    second: np.ndarray
    boundary: np.ndarray


def edge_topology(triangles: np.ndarray, n_vertices: int) -> EdgeTopology:
    """Pair up the triangles' edges; raises ``ValueError`` for a non-manifold or inconsistently oriented mesh."""
    tri = triangles
    nt = len(tri)
    tails = tri[:, [1, 2, 0]].ravel()  # edge i of triangle t runs tails -> heads
    heads = tri[:, [2, 0, 1]].ravel()
    owner = np.repeat(np.arange(nt), 3)
    opposite = tri.ravel()
    key = np.minimum(tails, heads) * n_vertices + np.maximum(tails, heads)
    order = np.argsort(key, kind="stable")
    ks = key[order]
    counts = np.bincount(np.unique(ks, return_inverse=True)[1])
    if counts.max() > 2:
        raise ValueError("mesh is not manifold: an edge has more than two triangles")
    same_next = np.r_[ks[1:] == ks[:-1], False]
    same_prev = np.r_[False, ks[1:] == ks[:-1]]
    first = order[np.flatnonzero(same_next)]
    second = order[np.flatnonzero(same_prev)]
    if np.any(tails[first] != heads[second]):
        raise ValueError("mesh is not consistently oriented: two triangles traverse a shared edge the same way")
    boundary = order[np.flatnonzero(~same_next & ~same_prev)]
    return EdgeTopology(tails, heads, owner, opposite, first, second, boundary)


def _per_triangle(name: str, value, n: int) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,):
        raise ValueError(f"{name} has shape {arr.shape}; expected a scalar or one value per triangle ({n},)")
    return arr


class DiscreteShell:
    """Discrete shell (membrane + hinge bending + Kelvin–Voigt damping) on a triangle mesh.

    Args:
        vertices: (n, 3) rest positions of the mid-surface [m].
        triangles: (nt, 3) vertex indices, consistently oriented, manifold.
        material: a :class:`Material`, preset name or Young's modulus [Pa]
            (see :func:`~flexland_env.probe.materials.material`), or a sequence with one
            entry per triangle (e.g. steel block regions in a rubber chassis).
        thickness: shell thickness h [m], scalar or per triangle.
        curvature: ``"tan"`` (Phi = 2 tan(psi/2), the paper's), ``"sin"`` or ``"angle"``.
        bending: ``"hinge"`` (the rank-one hinge energy below) or ``"koiter"`` (Eq. 11 per triangle from the
            mid-edge second fundamental form, :class:`~flexland_env.probe.koiter.KoiterBending`).
        midedge: with ``bending="koiter"``: ``"director"`` (a director angle per edge, extra degrees of
            freedom) or ``"average"`` (bisecting mid-edge normals).

    Rest-data attributes (the kernel arguments): ``triangles``, ``tri_rest_sq``,
    ``tri_stiffness``, ``tri_loss_time``, ``hinges``, ``hinge_stiffness``,
    ``hinge_rest_phi``, ``hinge_loss_time``, ``curvature_code``; and ``rest_positions``,
    ``rest_areas`` [m^2], ``masses`` [kg] (lumped: density * h * area / 3 per vertex); ``koiter`` (the
    :class:`~flexland_env.probe.koiter.KoiterBending` with ``bending="koiter"``, else ``None``).

    Degrees of freedom: the positions (n, 3) and, with ``bending="koiter", midedge="director"``,
    ``n_directors`` edge director angles [rad] (``directors`` arguments; ``None`` means all zero, the rest
    value). The hinge model's kernels and arrays are built either way.
    """

    def __init__(self, vertices, triangles, material, thickness, curvature: str = "tan", bending: str = "hinge",
                 midedge: str = "director"):
        x = np.ascontiguousarray(vertices, dtype=float)
        tri = np.ascontiguousarray(triangles, dtype=np.int64)
        if x.ndim != 2 or x.shape[1] != 3:
            raise ValueError(f"vertices has shape {x.shape}; expected (n, 3)")
        if tri.ndim != 2 or tri.shape[1] != 3 or len(tri) == 0:
            raise ValueError(f"triangles has shape {tri.shape}; expected (nt >= 1, 3)")
        if tri.min() < 0 or tri.max() >= len(x):
            raise ValueError(f"triangles index vertices in [{tri.min()}, {tri.max()}]; allowed [0, {len(x) - 1}]")
        if curvature not in K.CURVATURE_CODES:
            raise ValueError(f"curvature = {curvature!r}; allowed: {sorted(K.CURVATURE_CODES)}")
        if bending not in BENDING_MODELS:
            raise ValueError(f"bending = {bending!r}; allowed: {BENDING_MODELS}")
        if midedge not in MIDEDGE_VARIANTS:
            raise ValueError(f"midedge = {midedge!r}; allowed: {MIDEDGE_VARIANTS}")
        nt = len(tri)
        mats = self._materials(material, nt)
        h = _per_triangle("thickness", thickness, nt)
        if not np.all(h > 0):
            raise ValueError(f"thickness = {float(h[~(h > 0)][0])!r} is outside the allowed range (0, inf)")
        self.rest_positions = x
        self.triangles = tri
        self.curvature = curvature
        self.curvature_code = K.CURVATURE_CODES[curvature]
        young = np.array([m.young_modulus for m in mats])
        nu = np.array([m.poisson_ratio for m in mats])
        self.thickness = h
        self.tri_loss_time = np.array([m.loss_time for m in mats])
        self._build_membrane(young, nu, h)
        bending_model, bending = bending, young * h**3 / (12.0 * (1.0 - nu**2))
        self._build_hinges(bending)
        self.bending = bending_model
        self.koiter = None
        if bending_model == "koiter":
            self.koiter = KoiterBending(x, tri, edge_topology(tri, len(x)), bending, nu, self.curvature_code, midedge)
        rho = np.array([m.density for m in mats])
        self.masses = np.bincount(tri.ravel(), np.repeat(rho * h * self.rest_areas / 3.0, 3), minlength=len(x))

    @staticmethod
    def _materials(material, nt: int) -> list[Material]:
        if isinstance(material, (str, float, int, Material)):
            return [lookup_material(material)] * nt
        if not isinstance(material, Sequence) or len(material) != nt:
            raise ValueError(f"material: expected one material or a sequence of {nt} (one per triangle)")
        return [lookup_material(m) for m in material]

    @property
    def n_vertices(self) -> int:
        return len(self.rest_positions)

    # ------------------------------------------------------------------ rest data
    def _build_membrane(self, young, nu, h):
        p = self.rest_positions[self.triangles]  # (nt, 3 vertices, 3)
        e = p[:, [2, 0, 1]] - p[:, [1, 2, 0]]  # edge i opposite vertex i
        normal = np.cross(e[:, 2], -e[:, 1])
        area2 = np.linalg.norm(normal, axis=1)
        if not np.all(area2 > 1e-300):
            bad = int(np.argmin(area2))
            raise ValueError(f"triangle {bad} {self.triangles[bad].tolist()} is degenerate (zero area)")
        u = e[:, 0] / np.linalg.norm(e[:, 0], axis=1)[:, None]
        w = np.cross(normal / area2[:, None], u)
        e2d = np.stack((np.einsum("tik,tk->ti", e, u), np.einsum("tik,tk->ti", e, w)), axis=-1)
        self.rest_areas = 0.5 * area2
        self.tri_rest_sq = np.ascontiguousarray(np.einsum("tik,tik->ti", e, e))
        self.tri_stiffness = np.ascontiguousarray(K.membrane_quadratic_form(e2d, self.rest_areas, young, nu, h))

    def _build_hinges(self, bending):
        topo = edge_topology(self.triangles, self.n_vertices)
        tails, heads, owner, opposite, first, second = (topo.tails, topo.heads, topo.owner, topo.opposite,
                                                        topo.first, topo.second)
        self.hinges = np.ascontiguousarray(
            np.column_stack((tails[first], heads[first], opposite[first], opposite[second])), dtype=np.int64
        )
        self.n_boundary_edges = len(topo.boundary)
        ta, tb = owner[first], owner[second]
        area = self.rest_areas[ta] + self.rest_areas[tb]
        l2 = self.tri_rest_sq.ravel()[first]
        d_sum = bending[ta] + bending[tb]
        self.hinge_stiffness = np.ascontiguousarray(0.25 * d_sum * l2 / area)  # (D/2) l^2 / A_e, D averaged
        self.hinge_loss_time = np.ascontiguousarray(
            (self.tri_loss_time[ta] * bending[ta] + self.tri_loss_time[tb] * bending[tb]) / d_sum
        )
        self.hinge_rest_phi = K.hinge_curvatures(self.rest_positions, self.hinges, self.curvature_code)

    # ----------------------------------------------------------------- evaluation
    def _x(self, x) -> np.ndarray:
        x = np.ascontiguousarray(x, dtype=float)
        if x.shape != self.rest_positions.shape:
            raise ValueError(f"positions have shape {x.shape}; expected {self.rest_positions.shape}")
        return x

    def membrane_energy(self, x) -> float:
        """Membrane energy W_m [J] at positions x [m]."""
        return K.membrane_energy(self._x(x), self.triangles, self.tri_rest_sq, self.tri_stiffness)

    @property
    def n_directors(self) -> int:
        """Edge director angles among the degrees of freedom (0 unless ``bending="koiter", midedge="director"``)."""
        return self.koiter.n_directors if self.koiter is not None else 0

    def _no_directors(self, directors) -> None:
        if directors is not None and self.koiter is None:
            raise ValueError("directors given, but the hinge bending model has no director angles")

    def bending_energy(self, x, directors=None) -> float:
        """Bending energy W_b [J] at positions x [m] (and director angles [rad], Koiter director variant)."""
        self._no_directors(directors)
        if self.koiter is not None:
            return self.koiter.energy(self._x(x), directors)
        return K.bending_energy(self._x(x), self.hinges, self.hinge_stiffness, self.hinge_rest_phi, self.curvature_code)

    def energy(self, x, directors=None) -> float:
        """Total elastic energy W_m + W_b [J] (Eq. 12)."""
        return self.membrane_energy(x) + self.bending_energy(x, directors)

    def hinge_angles(self, x) -> np.ndarray:
        """Signed bend angles psi = pi - theta [rad] per hinge."""
        return K.hinge_angles(self._x(x), self.hinges)

    def forces(self, x, directors=None) -> np.ndarray:
        """Internal elastic forces -dW/dx [N], shape (n, 3)."""
        return self.generalized_forces(x, directors)[0]

    def generalized_forces(self, x, directors=None) -> tuple[np.ndarray, np.ndarray]:
        """``(-dW/dx [N] (n, 3), -dW/dtheta [J] (n_directors,))``."""
        self._no_directors(directors)
        x = self._x(x)
        f = np.zeros_like(x)
        K.add_membrane_forces(x, self.triangles, self.tri_rest_sq, self.tri_stiffness, f)
        if self.koiter is not None:
            return f, self.koiter.add_forces(x, directors, f)[1]
        K.add_bending_forces(x, self.hinges, self.hinge_stiffness, self.hinge_rest_phi, self.curvature_code, f)
        return f, np.zeros(0)

    def _damping(self, x, v, directors):
        self._no_directors(directors)
        x = self._x(x)
        v = self._x(v)
        f = np.zeros_like(x)
        power = K.add_membrane_damping_forces(x, v, self.triangles, self.tri_stiffness, self.tri_loss_time, f)
        if self.koiter is not None:
            k = self.koiter
            power += KK.add_koiter_damping_forces(x, v, k._directors(directors), k.kernel_arrays, self.tri_loss_time,
                                                  KK.koiter_scratch(k.kernel_arrays), f)
            return f, power
        power += K.add_bending_damping_forces(
            x, v, self.hinges, self.hinge_stiffness, self.curvature_code, self.hinge_loss_time, f
        )
        return f, power

    def damping_forces(self, x, v, directors=None) -> np.ndarray:
        """Kelvin–Voigt damping forces [N] at positions x [m], velocities v [m/s] (and the Koiter director angles
        [rad]; the directors' rates are those that minimise the dissipation)."""
        return self._damping(x, v, directors)[0]

    def dissipated_power(self, x, v, directors=None) -> float:
        """Power dissipated by material damping [W] (>= 0; twice the Rayleigh function at its minimum over the
        directors' rates)."""
        return self._damping(x, v, directors)[1]

    def position_hessian(self, x, directors=None) -> sp.csr_matrix:
        """The Hessian over the positions alone, (3n, 3n) [N/m], sparse: :meth:`hessian`'s position block, the
        director angles held at ``directors`` (Koiter director variant). Held directors make the shell stiffer
        than with them condensed out (:meth:`condensed_hessian`, which the dynamics see)."""
        n = 3 * self.n_vertices
        h = self.hessian(x, directors)
        return h[:n, :n].tocsr() if h.shape[0] > n else h

    def condensed_hessian(self, x, directors=None, dense: bool = False):
        """The Hessian of the condensed energy ``W*(x) = min_theta W(x, theta)`` [N/m] at positions ``x`` and the
        director angles at their minimum there (``directors``: given at the minimum, e.g. ``None`` at rest):
        the Schur complement ``H_xx - H_xt H_tt^-1 H_tx``, as a :class:`scipy.sparse.linalg.LinearOperator`
        (``H_tt`` factorised once) or, with ``dense``, an array. Without directors: :meth:`position_hessian`."""
        n = 3 * self.n_vertices
        h = self.hessian(x, directors).tocsc()
        if h.shape[0] == n:
            return h.toarray() if dense else spla.aslinearoperator(h)
        d = self.koiter.director_dofs + n
        hxx, hxt, htt = h[:n, :n], h[:n][:, d].tocsc(), h[d][:, d].tocsc()
        lu = spla.splu(htt)
        if dense:
            return hxx.toarray() - hxt @ lu.solve(hxt.T.toarray())
        return spla.LinearOperator((n, n), matvec=lambda v: hxx @ v - hxt @ lu.solve(hxt.T @ v), dtype=float)

    def hessian(self, x, directors=None) -> sp.csr_matrix:
        """Sparse Hessian d^2 W / dq^2, (3n + n_directors) square: positions first (dof 3 * vertex + component)
        [N/m], then the director angles [J]. Membrane: analytic; hinge bending: element-local central
        differences of the analytic hinge gradients; Koiter bending: analytic."""
        self._no_directors(directors)
        x = self._x(x)
        nt, nh = len(self.triangles), len(self.hinges)
        n = 3 * self.n_vertices
        m = 81 * nt
        rows = np.empty(m if self.koiter is not None else 81 * nt + 144 * nh, dtype=np.int64)
        cols = np.empty_like(rows)
        vals = np.empty(len(rows))
        K.membrane_hessian_triplets(x, self.triangles, self.tri_rest_sq, self.tri_stiffness, rows[:m], cols[:m], vals[:m])
        if self.koiter is not None:
            size = n + self.n_directors
            membrane = sp.coo_matrix((vals, (rows, cols)), shape=(size, size)).tocsr()
            return membrane + self.koiter.hessian(x, directors)
        K.bending_hessian_triplets(
            x, self.hinges, self.hinge_stiffness, self.hinge_rest_phi, self.curvature_code, rows[m:], cols[m:], vals[m:]
        )
        return sp.coo_matrix((vals, (rows, cols)), shape=(n, n)).tocsr()
