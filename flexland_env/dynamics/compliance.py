"""How far vibration energy can move a chassis point from the best-fit rigid pose: the free-free compliance.

The linearised chassis about its rest shape has generalised coordinates q: three displacements per
free vertex and, per rigid block, its centre's translation and a small rotation theta (a bound
vertex moves by t_b + theta_b x (r_i - c_b), the block's own mass and inertia riding on t_b and
theta_b). K = T^T H T is the rest Hessian of membrane + bending in these coordinates (H the
shell's on the vertices, T the map from q to the vertex displacements), M the mass matrix; K
vanishes on the six rigid-body modes R. A vibration of energy E (kinetic + elastic, both
measured relative to the rigid motion: the part of q M-orthogonal to R) keeps, while it lasts
and however its modes combine, 1/2 q^T K q <= E: its elastic part can never hold more than E.
So the displacement of vertex i along a unit vector n obeys

    n . u_i = a^T q <= sqrt(2 E a^T G a),    a = T_i^T n,

G the compliance of the free-free chassis (K's inverse on the subspace M-orthogonal to R: with
mass-normalised elastic modes phi_k of frequencies omega_k, G = sum_k phi_k phi_k^T / omega_k^2).
The bound is attained: by the static deflection under a point load at i along n, balanced by
the inertia of the rigid motion it would start (q = G a f). The largest over directions is
sqrt(2 E c_i), c_i the largest eigenvalue of the 3 x 3 block T_i G T_i^T: :func:`point_compliance`.

With the Koiter bending the shell's energy also depends on its edge director angles, which the dynamics
condense out (each evaluation puts them at their minimum): the energy the points see is the condensed one, whose
Hessian is the Schur complement of the director block, softer than the Hessian with the directors held (which
would make c_i too small, not a bound). So q also holds the director angles (the shell's unknown ones): massless
and left alone by a rigid motion (zero rows of R and M), their rows of K the Hessian's director block; K's inverse
on the other coordinates is then the condensed stiffness' inverse, and G's block there the condensed chassis'
compliance, while K stays a sparse mesh matrix (the condensed Hessian is dense).

The vibration's kinetic part must be in E: a chassis passing through its rest shape holds no
elastic energy now but swings later (``tests/test_compliance.py`` has such a case).

Where it holds: for the linearised chassis (small strains and rotations about the rest shape; the
rigid pose itself may be any). At the paper landing's lift-off the rim is bent by more than the
chassis' thickness and the linearised energy of the actual shapes is not the true one (the
in-plane shortening of a bent plate counts as membrane strain there), so this is no proof there.
The bound is used anyway, with no extra margin, on two grounds: for a flat chassis the
out-of-plane deflection's bending energy is at most the total (stretching only adds energy, as in
von Karman plate theory), and the full model after the paper's lift-off (0.62 J, 1.5 s) swings to
0.21 of the bound at most (``tests/test_compliance.py``); the hand-back gap's ``GAP_MARGIN``
(0.01 m) covers the in-plane shortening r theta^2 / 2 of a bend of slope theta at radius r
(0.005 m for 0.1 rad at the 1 m rim).

G is computed here without an eigen-decomposition (so the tests can check it against the modes) and
without a dense inverse: six coordinates S are held (a statically determinate support, the six on
which the rigid modes R are best conditioned: pivoted QR of R^T), which leaves K_c, K without the
rows and columns S, positive definite (a q with K q = 0 is rigid, and a rigid q with q_S = 0 is 0).
A = K_c^{-1}, with zero rows and columns at S, solves K q = f for any balanced load f (R^T f = 0):
the residual K A f - f vanishes off S, and R_S^T times it at S is R^T (K A f - f) = 0, R_S (6, 6)
being regular. The load f - M R R^T f is balanced and G must be M-orthogonal to R, so, with
P = I - R R^T M,

    G = P A P^T = A - B R^T - R B^T + R (R^T M B) R^T,    B = A M R,

and vertex i's block T_i G T_i^T needs only T_i R, T_i B (six solves) and the diagonal block of A
on vertex i's own coordinates (its three, or its rigid block's six). K_c is a mesh matrix: after a
reverse Cuthill-McKee ordering (of its pattern and those diagonal blocks) it is banded, of width w;
its band Cholesky factor (LAPACK dpbtrf) gives A inside the band by the Takahashi recursion, in
O(n w^2) like the factorisation, instead of the O(n^3) of a dense inverse. Round-off: the held chassis
is softer than the free one (A up to about 40 times G on a vertex; its lowest frequency about 3 times below the
free chassis'), so c_i carries 2.4-13 eps times K_c's condition number omega_max^2 / omega_1^2 (2-3e-9 with rigid
blocks, 1-5e-5 with the steel shell patches), where the dense inverse of the saddle-point system [[K, M R], [R^T M, 0]] (the test's reference) keeps
1e-13 to 3e-9 (``tests/test_compliance.py`` checks the two against each other).
Units SI: c_i [m^2/J].
"""

from __future__ import annotations

import numpy as np
import scipy.linalg
import scipy.sparse as sp
from scipy.linalg import lapack
from scipy.sparse.csgraph import reverse_cuthill_mckee

from ..probe.model import ProbeModel
from ..rotations import cross_matrix, rotation_matrix

#: the column blocks of the Takahashi recursion (:func:`band_inverse`; 32 is the fastest of 16-96 on the chassis).
TAKAHASHI_BLOCK = 32


def vertex_coordinates(probe: ProbeModel) -> tuple[np.ndarray, np.ndarray, int]:
    """``(index, local, nq)``: vertex i's displacement [m] is ``local[i] @ q[index[i]]``, index (nv, 6) its
    generalised coordinates (a free vertex's three, then three times nq, a coordinate that is not there;
    a bound vertex's block's translation and rotation), local (nv, 3, 6) [1, m] (I, or [I, -(r_i - c_b) x]),
    nq the number of coordinates (module docstring: the free vertices', the blocks', then the director angles
    :func:`director_dofs` [rad])."""
    nv = probe.n_vertices
    block = probe.point_block[:nv]
    free, bound = np.flatnonzero(block < 0), np.flatnonzero(block >= 0)
    n_free = len(free)
    nq = 3 * n_free + 6 * probe.n_blocks + len(director_dofs(probe))
    index = np.full((nv, 6), nq, dtype=np.int64)
    local = np.zeros((nv, 3, 6))
    index[free, :3] = 3 * np.arange(n_free)[:, None] + np.arange(3)
    local[free, :, :3] = np.eye(3)
    index[bound] = 3 * n_free + 6 * block[bound][:, None] + np.arange(6)
    local[bound, :, :3] = np.eye(3)
    arms = probe.rest_position[bound] - probe.block_rest_centre[block[bound]]
    local[bound, :, 3:] = np.reshape([-cross_matrix(d) for d in arms], (len(bound), 3, 3))
    return index, local, nq


def director_dofs(probe: ProbeModel) -> np.ndarray:
    """The shell's unknown Koiter director angles, indices into its directors (none for the hinge bending, or the
    Koiter bending with the mid-edge normals averaged)."""
    shell = probe.shell
    return shell.koiter.director_dofs if shell.koiter is not None and shell.n_directors else np.zeros(0, np.int64)


def reduced_coordinates(probe: ProbeModel) -> tuple[sp.csr_matrix, sp.csr_matrix, np.ndarray]:
    """``(T, M, R)`` of the linearised chassis (module docstring): T (3 nv, nq) sparse, from q to the vertex
    displacements [m], M (nq, nq) sparse, the mass matrix [kg, kg m^2], R (nq, 6) the rigid-body modes
    (translations x, y, z, then rotations about the centre of mass), mass-normalised (R^T M R = 1); the director
    angles' columns of T and rows of M and R zero."""
    nv = probe.n_vertices
    index, local, nq = vertex_coordinates(probe)
    rows = np.broadcast_to(np.arange(3 * nv).reshape(nv, 3, 1), local.shape)
    cols = np.broadcast_to(index[:, None, :], local.shape)
    used = local != 0.0
    t = sp.csr_matrix((local[used], (rows[used], cols[used])), shape=(3 * nv, nq))
    block = probe.point_block[:nv]
    free = np.flatnonzero(block < 0)
    n_free = len(free)
    centre = probe.point_mass @ probe.rest_position / probe.total_mass
    rigid = np.zeros((nq, 6))
    rigid[:3 * n_free] = np.concatenate([np.broadcast_to(np.eye(3), (n_free, 3, 3)),
                                         [-cross_matrix(d) for d in probe.rest_position[free] - centre]], axis=2
                                        ).reshape(-1, 6)
    mass = [sp.diags(np.repeat(probe.point_mass[free], 3))]
    for b in range(probe.n_blocks):
        start = 3 * n_free + 6 * b
        axes = rotation_matrix(probe.block_rest_attitude[b])  # block principal frame -> probe frame
        mass.append(scipy.linalg.block_diag(probe.block_mass[b] * np.eye(3),
                                            axes @ np.diag(probe.block_inertia[b]) @ axes.T))
        rigid[start:start + 3, :3] = np.eye(3)
        rigid[start:start + 3, 3:] = -cross_matrix(probe.block_rest_centre[b] - centre)
        rigid[start + 3:start + 6, 3:] = np.eye(3)
    n_directors = len(director_dofs(probe))
    if n_directors:
        mass.append(sp.csr_matrix((n_directors, n_directors)))
    mass = sp.block_diag(mass, format="csr")
    rigid = rigid @ np.linalg.inv(np.linalg.cholesky(rigid.T @ (mass @ rigid))).T
    return t, mass, rigid


def stiffness(probe: ProbeModel, t: sp.csr_matrix) -> sp.csr_matrix:
    """K = E^T H E [N/m, N, J in q's units], sparse (nq, nq), H the shell's rest Hessian over the positions and
    the director angles, E the map from q to them (T, and the identity from q's director angles to the shell's
    unknown ones), symmetrised (the hinge bending's part comes from central differences)."""
    shell = probe.shell
    h = shell.hessian(shell.rest_positions)
    dofs = director_dofs(probe)
    nd, nq, n = len(dofs), t.shape[1], 3 * probe.n_vertices
    if h.shape[0] > n:
        pick = sp.csr_matrix((np.ones(nd), (dofs, np.arange(nq - nd, nq))), shape=(h.shape[0] - n, nq))
        t = sp.vstack([t, pick], format="csr")
    k = (t.T @ h @ t).tocsr()
    return 0.5 * (k + k.T)


def band_inverse(u: np.ndarray) -> np.ndarray:
    """The inverse Z of U^T U inside its band, by the Takahashi recursion, ``u`` (w + 1, n) the upper band
    factor U of LAPACK's dpbtrf: (n + w, n + w), Z_ij for |i - j| <= w (the entries farther out are left zero
    or partial; the last w rows and columns zero).

    U Z = U^{-T} is lower triangular with diagonal 1 / U_jj; by column blocks J from the last, I the w
    indices after J (U_JI holds all of U's band right of U_JJ): Z_JI = -U_JJ^{-1} U_JI Z_II and
    Z_JJ = U_JJ^{-1} (U_JJ^{-T} - U_JI Z_IJ), Z_II already known inside the band.
    """
    w, n = u.shape[0] - 1, u.shape[1]
    upper = np.zeros((n, n + w))  # U dense, padded on the right
    rows, offsets = np.meshgrid(np.arange(n), np.arange(w + 1), indexing="ij")
    cols = rows + offsets
    inside = cols < n
    upper[rows[inside], cols[inside]] = u[w - offsets[inside], cols[inside]]
    z = np.zeros((n + w, n + w))
    for j0 in range(((n - 1) // TAKAHASHI_BLOCK) * TAKAHASHI_BLOCK, -1, -TAKAHASHI_BLOCK):
        j1 = min(j0 + TAKAHASHI_BLOCK, n)
        inverse = lapack.dtrtri(upper[j0:j1, j0:j1])[0]
        right = upper[j0:j1, j1:j1 + w]
        zi = -inverse @ (right @ z[j1:j1 + w, j1:j1 + w])
        z[j0:j1, j1:j1 + w], z[j1:j1 + w, j0:j1] = zi, zi.T
        z[j0:j1, j0:j1] = inverse @ (inverse.T - right @ zi.T)
    return z


def point_compliance(probe: ProbeModel) -> np.ndarray:
    """c_i [m^2/J] per point: the largest eigenvalue of vertex i's 3 x 3 compliance T_i G T_i^T, so that
    vibration energy E moves vertex i at most sqrt(2 E c_i) [m] from the best-fit rigid pose (module
    docstring: the six coordinates held, K_c's band Cholesky factor, A's diagonal blocks by Takahashi's
    recursion); 0 for the points that are not chassis vertices (the blocks' own mass points)."""
    t, mass, rigid = reduced_coordinates(probe)
    k = stiffness(probe, t).tocoo()
    index, local, nq = vertex_coordinates(probe)
    kept = np.ones(nq + 1, dtype=bool)  # the coordinates not held (index nq, a free vertex's missing ones, too)
    kept[scipy.linalg.qr(rigid.T, mode="r", pivoting=True)[1][:6]] = False
    kept[nq] = False
    n = nq - 6
    # K_c's pattern and each vertex's own coordinates' (so that A's diagonal blocks lie inside the band)
    rows = np.concatenate([k.row, np.broadcast_to(index[:, :, None], (len(index), 6, 6)).ravel()])
    cols = np.concatenate([k.col, np.broadcast_to(index[:, None, :], (len(index), 6, 6)).ravel()])
    inside = kept[rows] & kept[cols]
    number = np.cumsum(kept) - 1  # among the kept
    graph = sp.csr_matrix((np.ones(int(inside.sum())), (number[rows[inside]], number[cols[inside]])), shape=(n, n))
    order = np.flatnonzero(kept)[reverse_cuthill_mckee(graph, symmetric_mode=True)]  # the band's coordinates
    position = np.full(nq + 1, n)  # in the band; the held coordinates and the missing one at n, a zero row of A
    position[order] = np.arange(n)
    width = int(np.abs(position[rows[inside]] - position[cols[inside]]).max())
    row, col = position[k.row], position[k.col]
    upper = (row <= col) & (col < n)
    band = np.zeros((width + 1, n))
    band[width + row[upper] - col[upper], col[upper]] = k.data[upper]
    factor, info = lapack.dpbtrf(band)
    if info != 0:
        raise np.linalg.LinAlgError(f"the chassis' stiffness with six coordinates held is not positive definite "
                                    f"(LAPACK dpbtrf: {info}): it has a mechanism beside the six rigid-body modes")
    a = band_inverse(factor)
    mr = mass @ rigid
    b = np.zeros((nq, 6))
    b[order] = lapack.dpbtrs(factor, mr[order])[0]  # B = A M R
    nv = probe.n_vertices
    p = position[index]
    tr, tb = (t @ rigid).reshape(nv, 3, 6), (t @ b).reshape(nv, 3, 6)
    blocks = local @ a[p[:, :, None], p[:, None, :]] @ local.transpose(0, 2, 1)
    cross = tb @ tr.transpose(0, 2, 1)
    blocks += tr @ (mr.T @ b) @ tr.transpose(0, 2, 1) - cross - cross.transpose(0, 2, 1)
    out = np.zeros(probe.n_points)
    out[:nv] = np.linalg.eigvalsh(0.5 * (blocks + blocks.transpose(0, 2, 1)))[:, -1]
    return out
