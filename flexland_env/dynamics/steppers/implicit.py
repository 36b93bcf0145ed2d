"""The stiff-stable integrator: explicit kick by the outside forces, implicit theta-method on the shell.

``integrator.method: implicit``. One step of ``h`` [s] is a Lie splitting of two maps:

1. **Kick** by everything but the shell (contact normal force and friction, gravity, Coriolis
   and centrifugal terms, jets; for the blocks their share of those and the gyroscopic term
   of Euler's equations), evaluated once at the start of the step by the one right-hand side
   :func:`flexland_env.dynamics.forces.evaluate` with the shell left out; the tangential springs
   and the broad phase advance as in kick-drift. This is the kick of
   ``symplectic_euler`` (:func:`flexland_env.dynamics.steppers.kernels.kick`).
2. **Implicit shell step**: the shell's membrane and bending forces and its Kelvin-Voigt
   damping, with the free points' 3 and each rigid block's 6 degrees of freedom, by the
   one-leg theta-method: the stage rate ``u`` (velocity at ``t + theta h``) solves
   ``M (u - u*) = theta h J^T F_int(x0 + theta h u, u)`` (``u*`` the velocities after the
   kick, ``J`` the bound points' 3x6 Jacobians ``[I, -[r]x R]``); then ``x1 = x0 + h u`` and
   ``v1 = u* + (u - u*) / theta``. ``theta = 1/2`` is the implicit midpoint rule: second order
   for the shell, no numerical dissipation of a linear undamped mode at any ``omega h`` (the
   amplification factor has modulus 1); ``theta > 1/2`` damps, with the analytic factor
   :func:`theta_amplification`.

Newton: modified Newton on ``u`` with the matrix ``M + J^T (theta h C + theta^2 h^2 K) J``
(``K`` the shell Hessian, ``C`` the Kelvin-Voigt damping matrix, both from
:mod:`flexland_env.probe.shell_kernels`; the damping force's dependence on positions and the
bound points' geometric terms are left out of the matrix, which changes the convergence rate
only, not the converged answer). It is factorised once (``scipy.sparse.linalg.splu``),
co-rotated to the chassis' pose at each step (:class:`CorotatedFactors`) and reused across
steps until a step needs more than :data:`REFACTOR_ITERATIONS` iterations or the step size changes, or its iteration grows or passes ``newton_max_iterations`` (then it is
refreshed at the first guess and the step restarted). Converged when the residual as a
velocity (``max |r_j / M_j|``) is below ``newton_tol`` [m/s] or, per unknown, below its
round-off floor (:data:`ROUNDOFF_FACTOR`); a step that does not converge even with a fresh
matrix stops the run with a :class:`SimulationError` ("Newton did not converge" / "diverged").

Contact is explicit, so its springs bound the step: while a contact point is in contact or
could reach the surface within one step (broad phase), the step drops to
``contact_dt`` (``safety`` times the contact limit of
:func:`flexland_env.dynamics.stability.implicit_time_step`); clear of the surface the
step is ``dt``.

Ledger: the kick's work is added exactly as in kick-drift; the Kelvin-Voigt work of the
implicit step is ``h F_damp(x_theta, u) . u`` (the damping force times the step's
displacement), so the material dissipation is counted separately and exactly. For
``theta = 1/2`` the kinetic-energy change of the implicit step equals ``h F_int . u``
exactly, and what is left in the ledger's balance is the elastic energy's quadrature error;
for ``theta > 1/2`` the balance also holds the scheme's numerical dissipation,
``(theta - 1/2) (|dv|_M^2 + |dx|_K^2)`` per step for a linear shell (measured in
``tests/test_implicit.py``, ``docs/DYNAMICS.md`` section 8).
"""

from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import splu

from ...probe import koiter_kernels as KK
from ...probe.shell_kernels import bending_hessian_triplets, hinge_curvatures, membrane_hessian_triplets
from ..core import empty_shell
from .implicit_kernels import (ContactView, Stage, Start, Unknowns, any_within_reach, end_step, frame_turns,
                               internal_residual, scaled_residual_norm, start_step, turn_generalised, vertex_frames)
from ..stability import fixed_step, implicit_time_step
from ..state import State
from .base import FOLD_LIMIT, NON_FINITE, OK, SimulationError, Stepper, events_list, step_error
from .kernels import first_non_finite

#: a step needing more Newton iterations than this refactorises the matrix for the next one.
REFACTOR_ITERATIONS = 6
#: factorisations kept, one per step size.
KEPT_FACTORISATIONS = 3
#: the residual's round-off floor per unknown, in units of eps |x| theta h K_jj / M_j (the velocity error of one
#: position rounded): a steel chassis at rest stalls at about 10 of them, so 32 leaves a margin.
ROUNDOFF_FACTOR = 32.0


def theta_amplification(omega_h: float, theta: float) -> complex:
    """Amplification factor of the one-leg theta-method on x'' = -omega^2 x for ``omega_h`` = omega h.

    The two eigenvalues are this and its conjugate: lambda = (1 + (1 - theta) i w) / (1 - theta i w)
    with w = omega h; |lambda| = 1 for theta = 1/2, and the modal energy is multiplied by
    |lambda|^2 per step.
    """
    w = complex(0.0, omega_h)
    return (1.0 + (1.0 - theta) * w) / (1.0 - theta * w)


class CorotatedFactors:
    """Factors of a stage matrix, co-rotated from the chassis' pose at the factorisation to its pose now.

    The thin shell's stiffness and damping are stiff along its surface and soft across it (membrane against
    bending), so a factor whose elements have turned by a small angle e since it was made mixes the stiff
    directions into the soft ones with an error of order e times their ratio: modified Newton and the conjugate
    gradients slow down within tens of milliseconds of a flapping or tumbling chassis' motion and the matrix must
    be renewed. With Q the rotations that take each free vertex's frame (:func:`vertex_frames`: its normal and the
    direction to a neighbour) and each block's rotation at the factorisation into the ones now (:meth:`turn_to`),
    the matrix used is Q A Q^T (the lumped masses are isotropic, so Q leaves M as it is): :meth:`solve`, or the
    compiled :func:`flexland_env.dynamics.steppers.implicit_kernels.precondition` with ``turn_free`` and ``turn_block``.
    Measured in ``docs/SPEED_ACCURACY.md`` ("Damped kick", "Landing benchmarks").

    Args: ``factors`` of A (with ``solve(r)`` for :meth:`solve`); the stage's ``positions`` (np,3) [m] and block
    ``rotations`` (B,3,3) A was made at; the mesh ``triangles``, each vertex's frame ``neighbour`` (np,) and the
    ``free`` points (the generalised vector's, :mod:`flexland_env.dynamics.steppers.implicit_kernels`).
    """

    def __init__(self, factors, positions, rotations, triangles, neighbour, free):
        self.factors = factors
        self._mesh = (triangles, neighbour, free)
        self.frames = np.empty((len(free), 3, 3))
        vertex_frames(positions, triangles, neighbour, free, self.frames)
        self.rotations = rotations.copy()
        self.turn_free, self.turn_block = np.empty_like(self.frames), np.empty_like(self.rotations)
        self._now = np.empty_like(self.frames)
        self.turned = np.empty(3 * len(free) + 6 * len(rotations))  # Q^T r, scratch of the solves (and precondition)
        self.turn_to(positions, rotations)

    def turn_to(self, positions: np.ndarray, rotations: np.ndarray) -> None:
        """Co-rotate to the chassis at ``positions`` (np,3) [m] with block ``rotations`` (B,3,3)."""
        triangles, neighbour, free = self._mesh
        vertex_frames(positions, triangles, neighbour, free, self._now)
        frame_turns(self._now, self.frames, self.turn_free)
        frame_turns(rotations, self.rotations, self.turn_block)

    def solve(self, r: np.ndarray) -> np.ndarray:
        """Q A^{-1} Q^T ``r``."""
        turn_generalised(self.turn_free, self.turn_block, r, True, self.turned)
        z = self.factors.solve(self.turned)
        turn_generalised(self.turn_free, self.turn_block, z, False, z)
        return z


class CondensedFactors:
    """The factors ``lu`` (with ``solve``) of an augmented matrix ``[[A, B], [B^T, D]]`` over ``n`` unknowns and
    the Koiter directors after them: :meth:`solve` applies ``(A - B D^-1 B^T)^-1``, the directors condensed out."""

    def __init__(self, lu, n: int):
        self.lu, self.n = lu, n
        self._padded = np.zeros(lu.shape[0])

    def solve(self, r: np.ndarray) -> np.ndarray:
        self._padded[:self.n] = r
        self._padded[self.n:] = 0.0
        return self.lu.solve(self._padded)[:self.n]


def frame_neighbours(triangles: np.ndarray, n_points: int) -> np.ndarray:
    """For each point, a vertex it shares a triangle with (the direction of its frame's tangent:
    :func:`vertex_frames`; 0 for the points in no triangle)."""
    neighbour = np.zeros(n_points, dtype=np.int64)
    neighbour[triangles[::-1].ravel()] = np.roll(triangles[::-1], -1, axis=1).ravel()
    return neighbour


class Implicit(Stepper):
    """Stiff-stable integrator (see the module docstring).

    Args:
        model: the scene's :class:`~flexland_env.dynamics.scene.SceneModel`; work: the probe's
            :class:`~flexland_env.dynamics.workspace.Workspace`.
        dt: the step clear of the surface [s]; contact_dt: the step near or in contact [s].
        theta: in [1/2, 1]; newton_tol [m/s]; newton_max_iterations.
    """

    name = "implicit"
    #: the Newton matrix condenses the Koiter directors out (:meth:`_factorise`).
    CONDENSE_DIRECTORS = True

    @classmethod
    def from_scene(cls, model, work) -> "Implicit":
        """The scheme at the scene's steps: ``integrator.dt`` clear of the surface (default: the contact step) and
        ``contact_dt`` (default: ``safety`` times the explicit contact's limit,
        :func:`~flexland_env.dynamics.stability.implicit_time_step`); :attr:`fixed_dt` is the contact step."""
        config = model.scene.integrator
        stability = implicit_time_step(model.probe, model.scene.contact)
        contact_dt = fixed_step(config, stability, "the contact limit of the implicit scheme (contact is explicit)",
                                "contact_dt")
        stepper = cls(model, work, config.dt if config.dt is not None else contact_dt, contact_dt, config.theta,
                      config.newton_tol, config.newton_max_iterations)
        stepper.stability, stepper.fixed_dt = stability, contact_dt
        return stepper

    def __init__(self, model, work, dt: float, contact_dt: float, theta: float, newton_tol: float,
                 newton_max_iterations: int):
        self.core, self.work, probe = model.core, work, model.probe
        self.dt, self.contact_dt = float(dt), float(min(dt, contact_dt))
        self.theta, self.newton_tol, self.max_iterations = float(theta), float(newton_tol), int(newton_max_iterations)
        self.contacts = 0
        self.steps = 0
        self.newton_iterations = 0
        self.factorisations = 0
        block_of = probe.point_block
        self.free = np.flatnonzero(block_of < 0).astype(np.int64)
        nf, nb = len(self.free), probe.n_blocks
        self.n_gen = 3 * nf + 6 * nb
        self.mass = np.concatenate([np.repeat(probe.point_mass[self.free], 3),
                                    np.concatenate([np.concatenate([np.full(3, m), i])
                                                    for m, i in zip(probe.block_mass, probe.block_inertia)])
                                    if nb else np.zeros(0)])
        self.external_core = self.core._replace(shell=empty_shell(self.core.shell))  # the kick's: no shell
        self.unknowns = Unknowns(self.mass, self.free, self.core.points, self.core.shell, self.core.koiter,
                                 work.director_solves)
        self._contact_points = np.flatnonzero(probe.contact_offset >= 0)  # the points that make contact
        s = probe.shell
        n, nt, nh = probe.n_points, len(s.triangles), len(s.hinges)
        self._koiter = s.koiter  # the Koiter bending (None: the hinges)
        self._condensed = self.CONDENSE_DIRECTORS and s.n_directors > 0
        self._n_condensed = len(s.koiter.edges) if self._condensed else 0  # directors in the Newton matrix
        bending_slots = KK.HESSIAN_SLOTS**2 * nt if s.koiter is not None else 144 * nh
        self._rows = np.empty(81 * nt + bending_slots, dtype=np.int64)
        self._cols = np.empty_like(self._rows)
        self._elastic = np.empty(len(self._rows))
        self._damping = np.empty(len(self._rows))
        self.matrix, self.factors = None, None
        self._factors = {}  # step [s] -> (CorotatedFactors, tolerances) of the last few step sizes (so a short
        # last step before a sample keeps the main step's)
        self._stage_rate = np.zeros(self.n_gen)  # last step's (u - u*) / (theta h): the next guess
        self._state = None  # the state last advanced
        # stage scratch
        self._pos, self._vel = np.zeros((n, 3)), np.zeros((n, 3))
        self._bc, self._bv, self._bq, self._bw = np.zeros((nb, 3)), np.zeros((nb, 3)), np.zeros((nb, 4)), np.zeros((nb, 3))
        self._rot, self._force = np.zeros((nb, 3, 3)), np.zeros((n, 3))
        self._generalised, self._residual = np.zeros(self.n_gen), np.zeros(self.n_gen)
        self._gradients = np.zeros((nh, 4, 3))  # the hinges' dPhi/dx [1/m] (the damped kick's)
        self._stage = Stage(self._pos, self._vel, self._bc, self._bv, self._bq, self._bw, self._rot, self._force,
                            self._generalised, self._gradients, np.zeros(len(model.core.koiter.edges)))
        self._start = Start(np.zeros((n, 3)), np.zeros((nb, 3)), np.zeros((nb, 4)), np.zeros((nb, 3, 3)), np.zeros(3),
                            np.zeros((n, 3)), np.zeros(3))
        self._u_start, self._u = np.zeros(self.n_gen), np.zeros(self.n_gen)  # after the kick; the stage rate
        # the co-rotation's vertex frames (CorotatedFactors)
        self._neighbour = frame_neighbours(self.core.shell.triangles, n)

    # ------------------------------------------------------------------ Newton matrix
    def _jacobian(self) -> sp.csr_matrix:
        """J (3 np x n_gen) at the stage arrays: identity on free points, [I, -[r]x R] on bound ones."""
        probe_block = self.core.points.block
        nf = len(self.free)
        rows = [(3 * self.free[:, None] + np.arange(3)).ravel()]
        cols = [np.arange(3 * nf)]
        vals = [np.ones(3 * nf)]
        bound = np.flatnonzero(probe_block >= 0)
        if len(bound):
            b = probe_block[bound]
            base = 3 * nf + 6 * b
            r = self._pos[bound] - self._bc[b]
            cross = np.zeros((len(bound), 3, 3))  # [r]x
            cross[:, 0, 1], cross[:, 0, 2], cross[:, 1, 2] = -r[:, 2], r[:, 1], -r[:, 0]
            cross[:, 1, 0], cross[:, 2, 0], cross[:, 2, 1] = r[:, 2], -r[:, 1], r[:, 0]
            rot_block = -np.einsum("pij,pjk->pik", cross, self._rot[b])
            point_rows = 3 * bound[:, None] + np.arange(3)
            rows += [point_rows.ravel(), np.repeat(point_rows, 3, axis=1).ravel()]
            cols += [(base[:, None] + np.arange(3)).ravel(),
                     np.tile(base[:, None] + 3 + np.arange(3), (1, 3)).ravel()]
            vals += [np.ones(3 * len(bound)), rot_block.ravel()]
        n = 3 * len(probe_block)
        return sp.coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                             shape=(n, self.n_gen)).tocsr()

    def _damping_triplets(self, x) -> np.ndarray:
        """The Kelvin-Voigt damping matrix C's triplet values at positions ``x`` (rows and columns in
        ``self._rows``/``_cols``): the Gauss-Newton part of the elastic Hessians with tau-scaled stiffness,
        taken about the current shape (rest lengths and angles set to the current ones, so the stress terms
        vanish)."""
        shell = self.core.shell
        triangles, tri_stiffness, tri_loss_time = shell.triangles, shell.tri_stiffness, shell.tri_loss_time
        hinges, hinge_stiffness, hinge_loss_time, curvature = (shell.hinges, shell.hinge_stiffness,
                                                               shell.hinge_loss_time, shell.curvature)
        m = 81 * len(triangles)
        e = x[triangles[:, [2, 0, 1]]] - x[triangles[:, [1, 2, 0]]]
        current_sq = np.ascontiguousarray(np.einsum("tik,tik->ti", e, e))
        tri_damping = np.ascontiguousarray(tri_stiffness * tri_loss_time[:, None, None])
        membrane_hessian_triplets(x, triangles, current_sq, tri_damping, self._rows[:m], self._cols[:m],
                                  self._damping[:m])
        if self._koiter is not None:
            self._koiter_triplets(x, self._damping[m:], tri_loss_time)
            return self._damping
        bending_hessian_triplets(x, hinges, hinge_stiffness * hinge_loss_time, hinge_curvatures(x, hinges, curvature),
                                 curvature, self._rows[m:], self._cols[m:], self._damping[m:])
        return self._damping

    def _koiter_triplets(self, x, values, loss_time=None) -> None:
        """The Koiter bending's Hessian at ``x`` and the stage's directors into ``values`` (rows and columns into
        ``self._rows``/``_cols`` after the membrane's; with :attr:`CONDENSE_DIRECTORS` over the positions and the
        directors, dofs ``3 np + edge``, else the position block ``H_xx`` alone, the directors held). With
        ``loss_time`` (nt,) [s]: the Kelvin-Voigt damping matrix's likewise, the Gauss-Newton part with tau-scaled
        bending forms about the current shape."""
        k, n = self._koiter, self._pos.shape[0]
        m = 81 * len(k.triangles)
        ne = len(k.edges)
        psi, grad, hess = np.empty(ne), np.empty((ne, 4, 3)), np.empty((ne, 12, 12))
        KK.edge_angle_derivatives(x, k.edges, k.edge_kind, k.edge_ghost, psi, grad, hess, True)
        directors = self._stage.directors
        form, rest = k.tri_bending_form, k.tri_rest_phi
        if loss_time is not None:
            form = np.ascontiguousarray(form * loss_time[:, None, None])
            rest = np.empty_like(rest)
            KK.triangle_curvatures(psi, directors, k.edge_psi_weight, k.edge_director_weight, k.tri_edges,
                                   k.tri_edge_sign, k.curvature_code, rest)
        rows, cols = self._rows[m:], self._cols[m:]
        arrays = k.kernel_arrays._replace(tri_bending_form=form, tri_rest_phi=rest)
        KK.koiter_hessian_triplets(psi, grad, hess, directors, arrays, n, rows, cols, values)
        unused = rows < 0
        if not self._condensed:
            unused |= (rows >= 3 * n) | (cols >= 3 * n)  # the directors' rows and columns
        rows[unused], cols[unused], values[unused] = 0, 0, 0.0

    def _shell_matrix_values(self, h: float) -> np.ndarray:
        """Triplet values of the shell's part of the Newton matrix at the stage arrays, theta h C + theta^2 h^2 K."""
        shell = self.core.shell
        triangles, tri_rest_sq, tri_stiffness = shell.triangles, shell.tri_rest_sq, shell.tri_stiffness
        hinges, hinge_stiffness, hinge_rest_phi, curvature = (shell.hinges, shell.hinge_stiffness,
                                                              shell.hinge_rest_phi, shell.curvature)
        x = self._pos
        m = 81 * len(triangles)
        rows, cols = self._rows, self._cols
        membrane_hessian_triplets(x, triangles, tri_rest_sq, tri_stiffness, rows[:m], cols[:m], self._elastic[:m])
        if self._koiter is not None:
            self._koiter_triplets(x, self._elastic[m:])
        else:
            bending_hessian_triplets(x, hinges, hinge_stiffness, hinge_rest_phi, curvature, rows[m:], cols[m:],
                                     self._elastic[m:])
        th = self.theta * h
        return th * th * self._elastic + th * self._damping_triplets(x)

    def _roundoff_floor(self, matrix, h: float) -> np.ndarray:
        """Each unknown's residual round-off floor [m/s, rad/s]: positions carry eps |x| of error, the forces
        that error times the stiffness (the matrix' diagonal beyond the mass); a stiff shell cannot be solved
        below it."""
        th = self.theta * h
        stiffness = (matrix.diagonal()[:self.n_gen] - self.mass) / (th * th)
        return ROUNDOFF_FACTOR * np.finfo(float).eps * np.abs(self._pos).max() * th * np.abs(stiffness) / self.mass

    def _factorise(self, h: float) -> None:
        """Factorise M + J^T A J at the current stage arrays, A the shell's part (:meth:`_shell_matrix_values`).

        With the Koiter directors (:attr:`CONDENSE_DIRECTORS`) the matrix is the augmented one over the generalised
        unknowns and the directors, ``[[M + J^T A_xx J, J^T A_xt], [A_tx J, A_tt]]``, whose solve with a zero
        director part applies the inverse of its Schur complement, the condensed matrix
        ``M + J^T (A_xx - A_xt A_tt^-1 A_tx) J`` (:class:`CondensedFactors`)."""
        n = 3 * self._pos.shape[0] + self._n_condensed
        a = sp.coo_matrix((self._shell_matrix_values(h), (self._rows, self._cols)), shape=(n, n)).tocsr()
        jac = self._jacobian()
        mass = self.mass
        if self._n_condensed:
            jac = sp.block_diag((jac, sp.identity(self._n_condensed)), format="csr")
            mass = np.concatenate([self.mass, np.zeros(self._n_condensed)])
        matrix = (sp.diags(mass) + jac.T @ a @ jac).tocsc()
        self._tolerance = np.maximum(self.newton_tol, self._roundoff_floor(matrix, h))
        self.matrix = matrix  # the last factorised Newton matrix and (below) its factors, for diagnostics
        self.factors = CorotatedFactors(self._factors_of(matrix), self._pos, self._rot, self.core.shell.triangles,
                                        self._neighbour, self.free)
        self._factors.pop(h, None)
        if len(self._factors) >= KEPT_FACTORISATIONS:
            del self._factors[next(iter(self._factors))]  # the least recently used
        self._factors[h] = (self.factors, self._tolerance)
        self.factorisations += 1

    def _factors_of(self, matrix: sp.csc_matrix):
        """Factors of the Newton matrix, with a ``solve(r)`` method: SuperLU's LU (of the augmented matrix with the
        Koiter directors, solved through :class:`CondensedFactors`)."""
        lu = splu(matrix, permc_spec="MMD_AT_PLUS_A")  # symmetric: the least fill-in of SuperLU's orderings
        return CondensedFactors(lu, self.n_gen) if self._n_condensed else lu

    # ------------------------------------------------------------------ stepping
    def reset(self) -> None:
        self.contacts = 0

    def advance(self, state: State, until: float) -> list:
        """Step up to ``until`` [s] (the last step shortened to land on it).

        A new state object (the simulator's ``reset_state``) starts from a clean slate: no first guess
        from the last step and no kept factorisations, so a run after a reset is bit for bit a new one."""
        if state is not self._state:
            self._state = state
            self._stage_rate[:] = 0.0
            self._factors.clear()
            self.factors = None
        events = []
        while state.time < until - 1e-12:
            h = self._step_size(state)
            if state.time + h > until - 1e-9 * h:
                h = until - state.time
            events += self._step(state, h)
        return events

    def near_surface(self, state: State) -> bool:
        """True while a point is in contact or its broad-phase bound says it could reach the surface within
        ``dt`` (:func:`any_within_reach`)."""
        return self.contacts > 0 or any_within_reach(self.dt, state.velocity, self.work.clearance,
                                                     self._contact_points)

    def _step_size(self, state: State) -> float:
        """``dt`` clear of the surface, ``contact_dt`` in contact or when a point could reach it within ``dt``."""
        return self.contact_dt if self.near_surface(state) else self.dt

    def _step(self, state: State, h: float) -> list:
        """One step of ``h`` [s] (module docstring): the compiled start (checks, kick, first guess:
        :func:`start_step`), the stage (:meth:`_solve`) and the compiled end (:func:`end_step`)."""
        core, work = self.core, self.work
        outputs, arrays = work.outputs, state.arrays()
        u_start, u = self._u_start, self._u
        status, where = start_step(h, self.theta, arrays, self.external_core, work.gravity, work.jets, outputs,
                                   work.clearance, math.cos(FOLD_LIMIT), self.free, self._stage_rate, self._start,
                                   u_start, u, self._contact_view(state, h))
        if status != OK:
            if status == NON_FINITE:
                where = first_non_finite(state.position, state.velocity)
            raise step_error(state.time, status, where, h, core.shell.hinges, work.penetration, "the step diverged")
        self._stage.directors[:] = state.directors  # the Koiter directors' warm start, solved at the stage
        power = self._solve(state, u, u_start, h)
        state.directors[:] = self._stage.directors
        state.time += h
        self.steps += 1
        n_events, self.contacts = end_step(h, self.theta, u, u_start, power, state.time, arrays, self.unknowns,
                                           core.spin, outputs, work.clearance, self._start, self._stage_rate,
                                           work.events, self.contacts)
        return events_list(work.events, n_events)

    def _contact_view(self, state: State, h: float) -> ContactView:
        """What the contact law sees at the start of a step of ``h`` [s]: the state's velocities, no onset
        correction."""
        return ContactView(state.velocity, 0.0, self.work.in_contact)

    def _solve(self, state: State, u, u_start, h) -> float:
        """Modified Newton on the stage rate ``u`` (in place) from the step's start (``_start``); returns the
        dissipated power [W] at the stage.

        A stale matrix whose iteration grows or stalls is refreshed at the first guess and the
        iteration restarted; with a fresh matrix that fails too, the run stops."""
        args = (self.unknowns, self.core.spin, self._start, self._stage, self._residual)
        theta_h = self.theta * h
        guess = u.copy()
        fresh = False
        self.factors, self._tolerance = self._factors.pop(h, (None, None))
        if self.factors is not None:
            self._factors[h] = (self.factors, self._tolerance)  # the most recently used last
        else:
            internal_residual(u, u_start, theta_h, *args)
            self._factorise(h)
            fresh = True
        iterations, previous = 0, math.inf
        while True:
            _, power = internal_residual(u, u_start, theta_h, *args)
            if iterations == 0:  # co-rotated to the first guess' stage (a fresh matrix was made there: no turn)
                self.factors.turn_to(self._pos, self._rot)
            norm = scaled_residual_norm(self._residual, self.mass, self._tolerance)
            if norm <= 1.0:
                break
            diverging = not math.isfinite(norm) or norm > previous
            if diverging or iterations >= self.max_iterations:
                if fresh:
                    raise SimulationError(state.time, f"Newton {'diverged' if diverging else 'did not converge'} "
                                          f"in {iterations} iterations (residual {norm:.3g} times its tolerance, "
                                          f"newton_tol = {self.newton_tol:.3g} m/s or the round-off floor; "
                                          f"dt = {h:.3g} s): the step is too large for this deformation")
                u[:] = guess  # a stale matrix: refresh it at the first guess and start again
                internal_residual(u, u_start, theta_h, *args)
                self._factorise(h)
                fresh, iterations, previous = True, 0, math.inf
                continue
            u -= self.factors.solve(self._residual)
            iterations += 1
            previous = norm
            self.newton_iterations += 1
        if iterations > REFACTOR_ITERATIONS:
            del self._factors[h]
        return power
