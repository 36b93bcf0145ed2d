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

The vibration's kinetic part must be in E: a chassis passing through its rest shape holds no
elastic energy now but swings later (``tests/test_compliance.py`` has such a case).

Where it holds: for the linearised chassis (small strains and rotations about the rest shape; the
rigid pose itself may be any). At the paper landing's lift-off the rim is bent by more than the
chassis' thickness and the linearised energy of the actual shapes is not the true one (the
in-plane shortening of a bent plate counts as membrane strain there), so this is no proof there.
The bound is used anyway, with no extra margin, on two grounds: for a flat chassis the
out-of-plane deflection's bending energy is at most the total (stretching only adds energy, as in
von Karman plate theory), and the full model after the paper's lift-off (0.67 J, 1.5 s) swings to
0.19 of the bound at most (``tests/test_compliance.py``); the hand-back gap's ``GAP_MARGIN``
(0.01 m) covers the in-plane shortening r theta^2 / 2 of a bend of slope theta at radius r
(0.005 m for 0.1 rad at the 1 m rim).

G is computed here from the saddle-point system of K with the rigid-mode constraints
R^T M q = 0 (no eigen-decomposition), so the tests can check it against the modes.
Units SI: c_i [m^2/J].
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from .model import ProbeModel, cross_matrix, rotation_matrix


def reduced_coordinates(probe: ProbeModel) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(T, M, R)`` of the linearised chassis (module docstring): T (3 nv, nq) from q to the vertex
    displacements [m], M (nq, nq) the mass matrix [kg, kg m^2], R (nq, 6) the rigid-body modes
    (translations x, y, z, then rotations about the centre of mass), mass-normalised (R^T M R = 1)."""
    nv = probe.n_vertices
    block = probe.point_block[:nv]
    rest = probe.rest_position[:nv]
    free = np.flatnonzero(block < 0)
    n_free, n_blocks = len(free), probe.n_blocks
    nq = 3 * n_free + 6 * n_blocks
    t = np.zeros((nv, 3, nq))
    mass = np.zeros((nq, nq))
    for j, i in enumerate(free):
        t[i, :, 3 * j:3 * j + 3] = np.eye(3)
        mass[3 * j:3 * j + 3, 3 * j:3 * j + 3] = probe.point_mass[i] * np.eye(3)
    for b in range(n_blocks):
        start = 3 * n_free + 6 * b
        centre = probe.block_rest_centre[b]
        for i in np.flatnonzero(block == b):
            d = rest[i] - centre
            t[i, :, start:start + 3] = np.eye(3)
            t[i, :, start + 3:start + 6] = -cross_matrix(d)
        axes = rotation_matrix(probe.block_rest_attitude[b])  # block principal frame -> probe frame
        mass[start:start + 3, start:start + 3] = probe.block_mass[b] * np.eye(3)
        mass[start + 3:start + 6, start + 3:start + 6] = axes @ np.diag(probe.block_inertia[b]) @ axes.T
    total = probe.total_mass
    centre = probe.point_mass @ probe.rest_position / total
    rigid = np.zeros((nq, 6))
    for j, i in enumerate(free):
        d = rest[i] - centre
        rigid[3 * j:3 * j + 3, :3] = np.eye(3)
        rigid[3 * j:3 * j + 3, 3:] = -cross_matrix(d)
    for b in range(n_blocks):
        start = 3 * n_free + 6 * b
        d = probe.block_rest_centre[b] - centre
        rigid[start:start + 3, :3] = np.eye(3)
        rigid[start:start + 3, 3:] = -cross_matrix(d)
        rigid[start + 3:start + 6, 3:] = np.eye(3)
    rigid = rigid @ np.linalg.inv(np.linalg.cholesky(rigid.T @ mass @ rigid)).T
    return t.reshape(3 * nv, nq), mass, rigid


def free_compliance(probe: ProbeModel) -> tuple[np.ndarray, np.ndarray]:
    """``(G, T)``: the free-free compliance G (nq, nq) [1/N in q's units] of the linearised chassis and the
    map T (3 nv, nq) of :func:`reduced_coordinates`.

    G f is the q with K q = f - M R R^T f (the load less what accelerates the rigid modes) and
    R^T M q = 0: the top-left block of the inverse of [[K, M R], [R^T M, 0]].
    """
    t, mass, rigid = reduced_coordinates(probe)
    sparse = sp.csr_matrix(t)
    k = (sparse.T @ probe.shell.hessian(probe.shell.rest_positions) @ sparse).toarray()
    k = 0.5 * (k + k.T)  # the bending part comes from central differences
    nq = k.shape[0]
    mr = mass @ rigid
    saddle = np.block([[k, mr], [mr.T, np.zeros((6, 6))]])
    return np.linalg.inv(saddle)[:nq, :nq], t


def point_compliance(probe: ProbeModel) -> np.ndarray:
    """c_i [m^2/J] per point: the largest eigenvalue of vertex i's 3 x 3 compliance T_i G T_i^T, so that
    vibration energy E moves vertex i at most sqrt(2 E c_i) [m] from the best-fit rigid pose (module
    docstring); 0 for the points that are not chassis vertices (the blocks' own mass points)."""
    g, t = free_compliance(probe)
    nv = probe.n_vertices
    t3 = t.reshape(nv, 3, -1)
    blocks = np.empty((nv, 3, 3))
    for i in range(nv):
        cols = np.flatnonzero(np.any(t3[i] != 0.0, axis=0))  # its own three, or its block's six coordinates
        ti = t3[i][:, cols]
        blocks[i] = ti @ g[np.ix_(cols, cols)] @ ti.T
    out = np.zeros(probe.n_points)
    out[:nv] = np.linalg.eigvalsh(0.5 * (blocks + blocks.transpose(0, 2, 1)))[:, -1]
    return out
