"""Small structural interface for the shell checks: supports, nodal loads, static equilibrium.

    s = ShellStructure(DiscreteShell(vertices, triangles, "steel", 0.01))
    s.pin(held_vertices)                    # all three components
    s.pin(support_line, components="z")     # a simply supported line
    s.clamp(boundary_line)                  # displacements and rotation held (bending="koiter")
    s.add_load(tip_vertices, [0, 0, -1.0])  # N per vertex
    result = s.solve_static()
    w = result.displacements[:, 2]

:meth:`ShellStructure.solve_static` minimises ``W(x) - f . (x - X)`` over the free
degrees of freedom by Newton's method with the sparse shell Hessian, a backtracking line
search and load stepping (the increment halves when a step does not converge).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse.linalg as spla

from .materials import material as lookup_material
from .shell import DiscreteShell

__all__ = ["BeamCheck", "ShellStructure", "StaticResult", "beam_check", "elastica_tip_deflection", "strip_mesh"]

_AXES = {"x": 0, "y": 1, "z": 2}


@dataclass(frozen=True)
class StaticResult:
    """Static equilibrium: positions [m], displacements [m] (both (n, 3)), Newton
    iterations in total, final residual norm on the free dofs (includes the round-off
    floor of the membrane forces), load steps used, and the edge director angles [rad]
    (empty unless the shell has them)."""

    positions: np.ndarray
    displacements: np.ndarray
    iterations: int
    residual: float
    load_steps: int
    directors: np.ndarray = field(default_factory=lambda: np.zeros(0))


class ShellStructure:
    """A :class:`DiscreteShell` with supports (pinned displacement components, clamped boundaries) and nodal
    loads. The unknowns are the positions and, for the Koiter bending's director variant, the edge director
    angles (minimised over: they carry no load)."""

    def __init__(self, shell: DiscreteShell):
        self.shell = shell
        n = shell.n_vertices
        self.fixed = np.zeros((n, 3), dtype=bool)
        self.fixed_directors = np.zeros(shell.n_directors, dtype=bool)
        if shell.koiter is not None and shell.n_directors:
            self.fixed_directors[:] = True
            self.fixed_directors[shell.koiter.director_dofs] = False
        self.loads = np.zeros((n, 3))
        self.displacements = np.zeros((n, 3))

    def _vertices(self, vertices) -> np.ndarray:
        idx = np.atleast_1d(np.asarray(vertices, dtype=np.int64))
        n = self.shell.n_vertices
        if idx.size and (idx.min() < 0 or idx.max() >= n):
            raise ValueError(f"vertex indices span [{idx.min()}, {idx.max()}]; allowed [0, {n - 1}]")
        return idx

    def pin(self, vertices, components: str = "xyz") -> None:
        """Hold the given displacement components (any of ``"xyz"``) of ``vertices`` at zero (a simple support:
        the rotation stays free)."""
        bad = set(components) - set(_AXES)
        if bad or not components:
            raise ValueError(f"components = {components!r}; allowed: a non-empty subset of 'xyz'")
        idx = self._vertices(vertices)
        for c in components:
            self.fixed[idx, _AXES[c]] = True

    def clamp(self, vertices) -> np.ndarray:
        """Clamp ``vertices`` (a boundary line): their displacements are held at zero and so is the rotation of
        every boundary edge between two of them (its mid-edge normal keeps its rest direction; its director
        angle, if any, leaves the unknowns). Needs ``bending="koiter"``: the hinge model has no boundary rotation
        (hold it there by pinning a ghost row of vertices outside the boundary). Returns the clamped edges."""
        if self.shell.koiter is None:
            raise ValueError("clamp needs a shell with bending='koiter': the hinge model has no boundary rotation "
                             "to hold (pin a ghost row of vertices outside the boundary instead)")
        idx = self._vertices(vertices)
        koiter = self.shell.koiter
        boundary = koiter.edges[koiter.n_interior:, :2]
        if not np.isin(boundary, idx).all(axis=1).any():
            raise ValueError("clamp: no boundary edge joins two of the given vertices (a clamp holds a boundary "
                             "line; use pin for other vertices)")
        self.fixed[idx, :] = True
        edges = koiter.clamp_edges(idx)
        if self.shell.n_directors:
            self.fixed_directors[edges] = True
        return edges

    def add_load(self, vertices, force) -> None:
        """Add a nodal force [N] (a 3-vector, or one 3-vector per vertex) to ``vertices``."""
        idx = self._vertices(vertices)
        np.add.at(self.loads, idx, np.broadcast_to(np.asarray(force, dtype=float), (len(idx), 3)))

    def _split(self, q):
        n = 3 * self.shell.n_vertices
        return q[:n].reshape(-1, 3), (q[n:] if self.shell.n_directors else None)

    def _newton(self, q, load, free, tol, max_iter):
        """Newton iterations at fixed ``load`` (over the packed unknowns ``q``: positions, then directors);
        converged when the Newton decrement ``-r . step`` falls below ``tol`` times the load work ``|f . u|``.
        (A residual-force test would stall at the round-off floor of stiff membranes: squared edge lengths
        of a steel strip carry force noise far above a small-deflection load.)"""
        shell, rest = self.shell, self.shell.rest_positions
        nd = shell.n_directors
        load_q = np.r_[load.ravel(), np.zeros(nd)]

        def potential(y):
            x, d = self._split(y)
            return shell.energy(x, d) - np.sum(load * (x - rest))

        def residual(y):  # dPi/dq on the free dofs
            f, g = shell.generalized_forces(*self._split(y))
            return (-np.r_[f.ravel(), g] - load_q)[free]

        r = residual(q)
        for it in range(1, max_iter + 1):
            step = spla.spsolve(shell.hessian(*self._split(q))[free][:, free].tocsc(), -r)
            slope = r @ step
            if not np.isfinite(slope) or slope >= 0:  # indefinite Hessian: retry with a smaller load step
                return q, it, np.linalg.norm(r), False
            trial = q.copy()
            trial[free] += step
            work = abs(np.sum(load * (self._split(trial)[0] - rest)))
            if -slope <= tol * work:
                return trial, it, np.linalg.norm(residual(trial)), True
            pi0, alpha = potential(q), 1.0
            for _ in range(30):
                trial = q.copy()
                trial[free] += alpha * step
                if potential(trial) <= pi0 + 1e-4 * alpha * slope:
                    break
                alpha *= 0.5
            else:
                return q, it, np.linalg.norm(r), False
            q, r = trial, residual(trial)
        return q, max_iter, np.linalg.norm(r), False

    def solve_static(self, tol: float = 1e-12, max_iter: int = 30, max_load_steps: int = 64) -> StaticResult:
        """Static equilibrium under the current loads and supports.

        ``tol`` bounds the Newton decrement relative to the load work (the relative
        displacement error is about its square root).  Raises ``RuntimeError`` when full
        load is not reached within ``max_load_steps`` Newton solves.
        """
        free = np.flatnonzero(~np.r_[self.fixed.ravel(), self.fixed_directors])
        q = np.r_[self.shell.rest_positions.ravel(), np.zeros(self.shell.n_directors)]
        done, increment, iterations, steps = 0.0, 1.0, 0, 0
        while done < 1.0:
            target = min(1.0, done + increment)
            q_new, it, res, ok = self._newton(q, target * self.loads, free, tol, max_iter)
            iterations += it
            steps += 1
            if ok:
                q, done = q_new, target
            else:
                increment *= 0.5
            if steps > max_load_steps:
                raise RuntimeError(f"static solve did not converge: residual {res:.3e} at load fraction {target:.4f}")
        x, d = self._split(q)
        self.displacements = x - self.shell.rest_positions
        return StaticResult(x.copy(), self.displacements.copy(), iterations, res, steps,
                            d.copy() if d is not None else np.zeros(0))


DIAGONALS = ("rows", "uniform", "checkerboard", "crossed")


def strip_mesh(length: float, width: float, n_length: int, n_width: int, start: float = 0.0,
               diagonals: str = "rows"):
    """Structured triangle mesh of the flat strip [start, start + length] x [-width/2, width/2]
    in the plane z = 0: ``n_length x n_width`` rectangular cells split by diagonals.

    ``diagonals="rows"`` (default): the diagonal direction alternates from one row (along
    the length) to the next; with ``n_width`` even the mesh is mirror-symmetric about the
    centre line, so it has no bending–twist coupling.  ``"uniform"`` (all diagonals alike)
    and ``"checkerboard"`` (alternating from cell to cell: the union-jack pattern) make the hinge shell
    markedly too soft under a tip load (docs/SHELL.md); they are kept to measure that. ``"crossed"``: both
    diagonals, each cell cut into four triangles by a vertex at its centre (appended after the grid vertices).

    Returns ``vertices (n, 3)`` [m] and ``triangles (nt, 3)`` (counter-clockwise seen from +z);
    vertex ``(i, j)`` (i along the length, j across) has index ``i * (n_width + 1) + j``.
    """
    if n_length < 1 or n_width < 1:
        raise ValueError(f"n_length = {n_length}, n_width = {n_width}; allowed: integers >= 1")
    if length <= 0 or width <= 0:
        raise ValueError(f"length = {length}, width = {width}; allowed range (0, inf)")
    xs = start + np.linspace(0.0, length, n_length + 1)
    ys = np.linspace(-0.5 * width, 0.5 * width, n_width + 1)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    vertices = np.column_stack((gx.ravel(), gy.ravel(), np.zeros(gx.size)))
    i, j = np.meshgrid(np.arange(n_length), np.arange(n_width), indexing="ij")
    i, j = i.ravel(), j.ravel()
    a = i * (n_width + 1) + j  # corners a (i, j), b (i+1, j), c (i+1, j+1), d (i, j+1)
    b, c, d = a + n_width + 1, a + n_width + 2, a + 1
    if diagonals not in DIAGONALS:
        raise ValueError(f"diagonals = {diagonals!r}; allowed: {DIAGONALS}")
    if diagonals == "crossed":
        centres = 0.25 * (vertices[a] + vertices[b] + vertices[c] + vertices[d])
        m = len(vertices) + np.arange(len(a))
        triangles = np.vstack([np.column_stack(p) for p in ((a, b, m), (b, c, m), (c, d, m), (d, a, m))])
        return np.vstack((vertices, centres)), triangles
    even = {"rows": j % 2 == 0, "uniform": np.ones(len(i), bool), "checkerboard": (i + j) % 2 == 0}[diagonals]
    t1 = np.where(even[:, None], np.column_stack((a, b, c)), np.column_stack((a, b, d)))
    t2 = np.where(even[:, None], np.column_stack((a, c, d)), np.column_stack((b, c, d)))
    return vertices, np.vstack((t1, t2))


@dataclass(frozen=True)
class BeamCheck:
    """A strip problem against beam theory with the plate stiffness D b (small deflection).

    ``x`` [m] stations of the vertex columns, ``w_shell`` [m] the shell deflection (mean over
    each cross-section line, positive along the load), ``w_beam`` [m] the beam formula,
    ``error`` the relative error at the tip (cantilever) or the centre (simply supported)."""

    kind: str
    n_length: int
    n_width: int
    x: np.ndarray
    w_shell: np.ndarray
    w_beam: np.ndarray
    error: float


def beam_check(kind: str, mat, n_length: int, n_width: int, length: float = 1.0, width: float = 0.1,
               thickness: float = 0.01, deflection_ratio: float = 1e-3, diagonals: str = "rows") -> BeamCheck:
    """Solve a strip of ``length`` x ``width`` x ``thickness`` [m] and compare with beam theory.

    ``kind = "cantilever"``: clamped at x = 0 (the first two vertex columns, at -dx/2 and
    +dx/2, are held), tip line load P; ``w = P x^2 (3 L - x) / (6 D b)`` (paper Fig. 9).
    ``kind = "simply_supported"``: line supports at both ends (z held at both, x at one
    end), central line load P; ``w = P x (3 L^2 - 4 x^2) / (48 D b)`` for x <= L/2 (Fig. 10).
    P is chosen so the reference tip / central deflection is ``deflection_ratio * L``.
    ``n_width`` must be even (mirror-symmetric mesh), ``n_length`` even for the central load;
    ``diagonals`` as in :func:`strip_mesh`.
    """
    if kind not in ("cantilever", "simply_supported"):
        raise ValueError(f"kind = {kind!r}; allowed: 'cantilever', 'simply_supported'")
    if n_width % 2 or (kind == "simply_supported" and n_length % 2):
        raise ValueError(f"n_length = {n_length}, n_width = {n_width}: n_width (and n_length for a central load) must be even")
    stiffness = lookup_material(mat).bending_stiffness(thickness) * width  # D b = E I / (1 - nu^2)
    ny1 = n_width + 1
    weights = np.ones(ny1)
    weights[[0, -1]] = 0.5
    weights /= weights.sum()

    def column(i):
        return np.arange(i * ny1, (i + 1) * ny1)

    if kind == "cantilever":
        dx = length / (n_length - 0.5)
        v, t = strip_mesh(n_length * dx, width, n_length, n_width, start=-0.5 * dx, diagonals=diagonals)
        s = ShellStructure(DiscreteShell(v, t, mat, thickness))
        s.pin(np.r_[column(0), column(1)])
        load = deflection_ratio * length * 3 * stiffness / length**3
        loaded = n_length
    else:
        v, t = strip_mesh(length, width, n_length, n_width, diagonals=diagonals)
        s = ShellStructure(DiscreteShell(v, t, mat, thickness))
        s.pin(column(0), "xz")
        s.pin(column(n_length), "z")
        s.pin([n_width // 2], "y")
        load = deflection_ratio * length * 48 * stiffness / length**3
        loaded = n_length // 2
    s.add_load(column(loaded), -load * weights[:, None] * np.array([0.0, 0.0, 1.0]))
    w_shell = -s.solve_static().displacements[:, 2].reshape(-1, ny1).mean(axis=1)
    x = v[::ny1, 0]
    if kind == "cantilever":
        xc = np.clip(x, 0.0, None)
        w_beam = load * xc**2 * (3 * length - xc) / (6 * stiffness)
    else:
        xs = np.minimum(x, length - x)
        w_beam = load * xs * (3 * length**2 - 4 * xs**2) / (48 * stiffness)
    return BeamCheck(kind, n_length, n_width, x, w_shell, w_beam, w_shell[loaded] / w_beam[loaded] - 1)


def elastica_tip_deflection(load_parameter: float) -> float:
    """Reference: tip deflection / L of the inextensible elastica clamped at s = 0 under a
    dead tip load, ``theta'' = -a cos(theta)``, ``theta(0) = 0``, ``theta'(L) = 0``,
    ``a = P L^2 / (E I)`` (0.30172 at a = 1), solved by shooting on the root curvature."""
    from scipy.integrate import solve_ivp
    from scipy.optimize import brentq

    if not (load_parameter > 0):
        raise ValueError(f"load_parameter = {load_parameter!r} is outside the allowed range (0, inf)")

    def rhs(s, y):
        return [y[1], -load_parameter * np.cos(y[0]), np.sin(y[0])]

    def shoot(k0):
        return solve_ivp(rhs, (0.0, 1.0), [0.0, k0, 0.0], rtol=1e-11, atol=1e-12).y[:, -1]

    return float(shoot(brentq(lambda k: shoot(k)[1], 1e-3, 10.0 * load_parameter))[2])
