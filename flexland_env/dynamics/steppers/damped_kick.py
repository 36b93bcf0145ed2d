"""Kick-drift with the Kelvin-Voigt damping implicit: the explicit scheme's step clear of the surface.

On a soft chassis the kick-drift step is set by the Kelvin-Voigt damping of the mesh-scale modes
(silicone: 58 µs at safety 0.5, against 1.93 ms for the same shell undamped). Clear of the
surface, :class:`DampedKick` takes steps ``free_dt`` of

1. the **kick** by every force but the shell's damping, evaluated at the start of the step (the
   right-hand side :func:`flexland_env.dynamics.forces.evaluate` with the shell's loss times set to
   zero: the membrane and bending forces, gravity, frame terms, jets, contact);
2. the **damping stage**, backward Euler at the start positions: ``M (u - u*) = h J^T F_damp(x0, u)``,
   ``u*`` the generalised velocities after the kick (free points' 3, each rigid block's 6), the
   damping force linear in ``u``; solved by conjugate gradients preconditioned with the matrix
   ``M + h J^T C(x) J`` of an earlier step (band Cholesky, co-rotated to the chassis' pose now:
   :class:`flexland_env.dynamics.steppers.implicit.CorotatedFactors`; refactorised when the iteration gets
   slow) to ``STAGE_RTOL`` of the largest rate;
3. the **drift** of the positions by ``h u`` (blocks: centre and attitude), as kick-drift.

Stability: on a mode of frequency omega [rad/s] and damping ratio zeta the step is stable while
``(omega h)^2 < 4 + 4 zeta omega h`` (the amplification matrix of steps 1-3; for kick-drift with the
damping explicit the same mode needs ``(omega h)^2 < 4 - 4 zeta omega h``), that is
``h < 2 (sqrt(1 + zeta^2) + zeta) / omega``
(:func:`flexland_env.dynamics.stability.damped_kick_limit`, the model's ``stability["free"]``): the damping that bounds
the explicit step widens this one. With one loss time tau (zeta = omega tau / 2) every mode is
stable for ``h < tau + sqrt(tau^2 + (2 / omega_max)^2)``: 32 ms on silicone. An overdamped mode
creeps by the right amount (backward Euler is L-stable: the velocity the damping kills within
the step is not carried into the drift), which a frozen-position explicit damping stage gets
wrong (``docs/SPEED_ACCURACY.md``, "Damping-limited step").

Contact stays explicit and its springs are stiff: the integrator takes these steps only while no
point is in contact and none can reach the surface within the step (the broad phase's bound, as
the implicit scheme's ``dt``), and none has touched it for ``SETTLE_LOSS_TIMES`` loss times (the
mesh modes a contact rings are overdamped; while they hold energy, the long elastic kicks add to it),
and kick-drift's ``dt`` otherwise
(:class:`flexland_env.dynamics.steppers.kick_drift.SymplecticEuler`).

Ledger: the kick's work as in kick-drift; the damping work is ``h F_damp(x0, u) . u`` (the
material's dissipation function over the step), and the stage's remaining kinetic-energy loss
(``|u - u*|_M^2 / 2`` per step for the linear stage) is the scheme's numerical dissipation, counted
apart as the ledger's ``scheme_dissipation`` so that it is never taken for the material's
(measured in ``tests/test_damped.py`` and ``docs/SPEED_ACCURACY.md``).
"""

from __future__ import annotations

import ctypes

import numpy as np
import scipy.sparse as sp
from scipy.linalg import lapack
from numba.extending import get_cython_function_address
from scipy.sparse.csgraph import reverse_cuthill_mckee

from ...probe.shell_kernels import hinge_rate_gradients
from ..core import Shell
from .implicit import ROUNDOFF_FACTOR, Implicit
from .implicit_kernels import ContactView, damping_residual, damping_stage_cg, relative_kinetic, surface_within_reach
from .kernels import lead_velocities
from .kick_drift import KickDriftHistory
from ..stability import fixed_step
from ..state import State
from .base import SimulationError


#: the damped kick's step is at most this over the shell's highest frequency [rad/s]: the drift moves the free
#: points along straight lines, which stretches a chassis turning at W by (W h)^2 / 2 per step; with this cap a
#: stiffer chassis takes shorter steps, and the energy that spurious strain puts in (E (W h)^4, h ~ 1 / sqrt(E))
#: is never more than the silicone chassis' at 5 ms (docs/SPEED_ACCURACY.md, "Damped kick").
FREE_OMEGA_H = 6.0
#: after a contact the damped kick waits this many loss times (docs/SPEED_ACCURACY.md, "Damped kick": on the paper
#: landing 3 of them, 48 ms, halve its energy error after the lift-off, from +0.049 to +0.020 J, for 0.04 s of CPU).
SETTLE_LOSS_TIMES = 3.0
#: the damped kick is taken only when its step is at least this many kick-drift steps.
FREE_STEP_RATIO = 4.0
#: the damped kick in contact takes this share of the shell's damping in its implicit stage and the rest in its kick
#: (at the step's start velocities): 1/2 is second order, larger damps the stiffest modes faster (ContactDampedKick).
CONTACT_DAMPING_THETA = 0.5
#: conjugate-gradient iterations of one damping stage beyond which the preconditioner is refactorised.
REFACTOR_CG_ITERATIONS = 8
#: the damping stage is solved to this fraction of the step's largest start rate (or ``newton_tol`` [m/s], if
#: larger): a velocity error that small for one step is far below the step's own error (``docs/SPEED_ACCURACY.md``).
STAGE_RTOL = 1e-6
#: LAPACK's band Cholesky solve, dpbtrs (uplo, n, kd, nrhs, ab, ldab, b, ldb, info: all pointers), as the compiled
#: conjugate gradients call it (:func:`flexland_env.dynamics.steppers.implicit_kernels.precondition`), and its uplo argument.
DPBTRS = ctypes.CFUNCTYPE(None, *[ctypes.c_void_p] * 9)(
    get_cython_function_address("scipy.linalg.cython_lapack", "dpbtrs"))
LAPACK_UPPER = np.array([ord("U")], dtype=np.uint8)


def _damping_scaled(shell: Shell, share: float) -> Shell:
    """The core's :class:`~flexland_env.dynamics.core.Shell` with the loss times times ``share``: :func:`evaluate`
    then gives its elastic forces and that share of its Kelvin-Voigt damping (0: the elastic forces only)."""
    return shell._replace(tri_loss_time=share * shell.tri_loss_time, hinge_loss_time=share * shell.hinge_loss_time)


class BandedCholesky:
    """Cholesky factors of a sparse symmetric positive definite matrix in band form after its reverse
    Cuthill-McKee reordering (the shell's mesh gives a narrow band: LAPACK's band solve takes about half
    SuperLU's time on it): ``factor`` the upper factor in LAPACK's band storage, (w + 1, n) in Fortran order,
    ``order`` (n,) the matrix' unknowns in the factor's order; the compiled conjugate gradients solve with
    them (:func:`flexland_env.dynamics.steppers.implicit_kernels.precondition`). The ordering is the matrix' own: a flat
    shell's damping matrix has exact zeros that a bent one fills in."""

    def __init__(self, matrix: sp.spmatrix):
        matrix = matrix.tocsr()
        self.order = reverse_cuthill_mckee(matrix, symmetric_mode=True)
        reordered = matrix[self.order][:, self.order].tocoo()
        upper = reordered.col >= reordered.row
        rows, cols, values = reordered.row[upper], reordered.col[upper], reordered.data[upper]
        width = int((cols - rows).max())
        band = np.zeros((width + 1, matrix.shape[0]))
        band[width + rows - cols, cols] = values
        self.factor, info = lapack.dpbtrf(band)
        if info != 0:
            raise np.linalg.LinAlgError(f"the damping stage's matrix is not positive definite (LAPACK dpbtrf: {info})")
        self.factor = np.asfortranarray(self.factor)  # its transpose the C-ordered rows precondition() reads


class DampedKick(Implicit):
    """Kick-drift steps of ``dt`` [s] with the shell's damping by backward Euler (module docstring).

    Args:
        model, work: the scene's model and the probe's workspace; dt: the step [s]; newton_tol [m/s]: the damping stage's residual as a velocity
        (or ``STAGE_RTOL`` of the largest rate, if larger). ``max_iterations`` is ``REFACTOR_CG_ITERATIONS``.
    """

    name = "damped_kick"
    #: the preconditioner is the damping matrix with the Koiter directors' rates held (its band Cholesky covers the
    #: generalised unknowns alone): the conjugate gradients converge to the condensed damping all the same.
    CONDENSE_DIRECTORS = False

    @classmethod
    def ring_down_of(cls, model, work, kick_drift) -> "DampedKick | None":
        """The damped kick that takes ``kick_drift``'s steps clear of the surface: its step the shortest of
        ``integrator.free_dt``, ``safety`` times its stability limit (``stability["free"]``) and ``FREE_OMEGA_H``
        over the shell's highest frequency (unsafe: ``free_dt`` as given); None when unset or when that is less
        than ``FREE_STEP_RATIO`` kick-drift steps (its solve would cost more than the steps it saves)."""
        config, stability = model.scene.integrator, kick_drift.stability
        if config.free_dt is None:
            return None
        step = config.free_dt if config.unsafe else min(config.free_dt, config.safety * stability["free"],
                                                         FREE_OMEGA_H / stability["omega_shell"])
        return cls(model, work, step, config.newton_tol) if step >= FREE_STEP_RATIO * kick_drift.dt else None

    def __init__(self, model, work, dt: float, newton_tol: float, damping_theta: float = 1.0):
        super().__init__(model, work, dt, dt, 1.0, newton_tol, REFACTOR_CG_ITERATIONS)
        self.damping_theta = float(damping_theta)  # the damping stage's share of the damping (the rest: in the kick)
        # after a contact, kick-drift's steps until the mesh modes it rang have died (they are overdamped and decay
        # at about 1 / tau): the long elastic kicks put energy into them while they hold it
        self.settle = SETTLE_LOSS_TIMES * float(max(model.probe.shell.tri_loss_time.max(), 0.0))
        # the kick's: the elastic forces and the damping's explicit share (none but in contact)
        self.external_core = self.core._replace(shell=_damping_scaled(self.core.shell, 1.0 - self.damping_theta))
        self._speed = 0.0  # the largest start rate of the step being solved, for the round-off floor
        n = model.probe.n_points
        self._depth, self._normals, self._radii = np.zeros(n), np.zeros((n, 3)), np.zeros(n)
        self._lapack = np.zeros(6, dtype=np.int32)  # dpbtrs' integer arguments
        self._cg_scratch = tuple(np.zeros(self.n_gen) for _ in range(6))

    def near_surface(self, state: State) -> bool:
        """:meth:`Implicit.near_surface`, its bounds that stand in the way first replaced by a fresh surface query
        of their points (:func:`surface_within_reach`)."""
        return self.contacts > 0 or surface_within_reach(
            self.dt, state.origin, state.position, state.velocity, self.work.clearance, self._contact_points,
            self.core.points, self.core.surface, self._depth, self._normals, self._radii)

    def _step_size(self, state: State) -> float:
        """``dt``: whoever advances it has found the surface out of reach (:meth:`near_surface`)."""
        return self.dt

    def _factors_of(self, matrix: sp.csc_matrix) -> BandedCholesky:
        """The band Cholesky factors of ``matrix``, M + h J^T C J at the stage arrays (co-rotated by
        :class:`CorotatedFactors`, which :meth:`Implicit._factorise` wraps them in)."""
        try:
            return BandedCholesky(matrix)
        except np.linalg.LinAlgError as error:  # M + h C is positive definite unless the state is broken
            raise SimulationError(self._state.time, f"the damping stage's preconditioner: {error}") from error

    def _shell_matrix_values(self, h: float) -> np.ndarray:
        """h C at the start positions (the stage arrays)."""
        return h * self._damping_triplets(self._pos)

    def _roundoff_floor(self, matrix, h: float) -> np.ndarray:
        """Residual round-off floor [m/s, rad/s] per unknown: rates carry eps |u| of error, the damping force
        that error times h C (the matrix' diagonal beyond the mass)."""
        return ROUNDOFF_FACTOR * np.finfo(float).eps * self._speed * (matrix.diagonal() - self.mass) / self.mass

    def _solve(self, state: State, u, u_start, h) -> float:
        """The damping stage's linear system by compiled conjugate gradients (:func:`damping_stage_cg`),
        preconditioned with the last factorised ``M + h' J^T C J`` co-rotated to the step's start (refactorised
        when it needs more than ``max_iterations``); ``u`` in place; returns the dissipated power [W] at the
        solution times ``damping_theta`` (the stage solves with ``damping_theta h`` in place of ``h``: module
        docstring of :class:`ContactDampedKick`).

        The system is ``R(u) = 0``, ``R`` :func:`damping_residual` (affine in ``u``: the frame's rotation
        adds a constant to the bound points' velocities); its matrix times ``p`` is ``R`` at ``p`` with no
        start rate and no frame rotation."""
        core, start, stage = self.core, self._start, self._stage
        pos0, rot0 = start.position, start.rotations
        h = self.damping_theta * h
        hinge_rate_gradients(pos0, core.shell.hinges, core.shell.curvature, stage.gradients)  # stage positions: pos0
        self._speed = float(np.abs(u_start).max())
        fresh = self.factors is None
        if fresh:
            damping_residual(u, u_start, h, self.unknowns, core.spin, start, stage, self._residual)
            self._factorise(h)
        self.factors.turn_to(pos0, rot0)
        while True:
            tolerance = np.maximum(self._tolerance, STAGE_RTOL * self._speed)
            band, turns = self.factors.factors, self.factors
            preconditioner = (band.factor.T, band.order, turns.turn_free, turns.turn_block, turns.turned,
                              self._lapack, LAPACK_UPPER)
            converged, iterations, power, norm = damping_stage_cg(
                DPBTRS, u, u_start, h, self.unknowns, core.spin, start, stage, preconditioner, self._cg_scratch,
                tolerance, self.max_iterations)
            self.newton_iterations += iterations
            if converged:
                nf, spin = len(self.free), core.spin
                state.scheme_dissipation += relative_kinetic(u_start, self.mass, rot0, spin, nf) \
                    - relative_kinetic(u, self.mass, rot0, spin, nf) - h * power
                return self.damping_theta * power
            if fresh:
                raise SimulationError(state.time, f"the damping stage did not converge in {self.max_iterations + 1} "
                                      f"conjugate-gradient iterations with a fresh preconditioner (residual "
                                      f"{norm:.3g} times its tolerance: newton_tol = {self.newton_tol:.3g} m/s, "
                                      f"{STAGE_RTOL:.0e} of the largest rate or the round-off floor; dt = {h:.3g} s)")
            self._factorise(h)  # at the stage arrays of the last residual: the start positions
            self.factors.turn_to(pos0, rot0)
            fresh = True



class ContactDampedKick(DampedKick):
    """Damped kicks of ``dt`` [s] near and in contact (``integrator.contact_damping: implicit``): the steps of
    :class:`DampedKick` with the contact law of kick-drift, which sees the velocities led by half a step and
    corrects a contact's onset within a step (:func:`flexland_env.dynamics.steppers.kick_drift.symplectic_euler_steps`,
    its :class:`~flexland_env.dynamics.steppers.kick_drift.KickDriftHistory`).

    The shell's Kelvin-Voigt damping, which bounds kick-drift's step on a soft chassis, is implicit; the elastic
    and contact forces stay explicit, so the step is ``safety`` times the shorter of the contact spring's limit
    with its led dashpot and the undamped limit of the shell and the contact spring together
    (``stability["contact"]``, ``stability["combined"]`` of
    :func:`~flexland_env.dynamics.stability.stable_time_step`), or ``integrator.contact_dt``.
    """

    name = "contact_damped_kick"

    @classmethod
    def in_contact_of(cls, model, work, kick_drift) -> "ContactDampedKick | None":
        """The damped kick that takes ``kick_drift``'s steps near and in contact, when the scene asks for it
        (``integrator.contact_damping: implicit``); None otherwise or when its step is less than
        ``FREE_STEP_RATIO`` kick-drift steps (a stiff chassis, whose damping does not bound kick-drift's step)."""
        config, stability = model.scene.integrator, kick_drift.stability
        if config.contact_damping != "implicit":
            return None
        limit = {"limit": min(stability["contact"], stability["combined"])}
        step = fixed_step(config, limit, "the contact and elastic limit of the damped kick in contact "
                          "(stability: contact, combined)", "contact_dt")
        return cls(model, work, step, config.newton_tol) if step >= FREE_STEP_RATIO * kick_drift.dt else None

    def __init__(self, model, work, dt: float, newton_tol: float):
        super().__init__(model, work, dt, newton_tol, CONTACT_DAMPING_THETA)
        n, nb = model.probe.n_points, model.probe.n_blocks
        self.history = KickDriftHistory(n, nb)
        self._led, self._led_bv, self._led_bw = np.zeros((n, 3)), np.zeros((nb, 3)), np.zeros((nb, 3))
        self._lead_rotations = np.zeros((nb, 3, 3))

    def reset(self) -> None:
        """No contacts on record, and the next step's contact law starts afresh (the state was set from outside)."""
        self.contacts = 0
        self.history.forget()

    def near_surface(self, state: State) -> bool:
        """Always: this stepper is the one for the surface."""
        return True

    def _contact_view(self, state: State, h: float) -> ContactView:
        """Kick-drift's view for a step of ``h`` [s]: the velocities led by half of the last step (none when
        something else moved the state since), the onset correction over ``h``; the velocities before the kick
        kept for the next lead."""
        history, work, points = self.history, self.work, self.core.points
        if not history.continues(state):
            history.start(state, work.in_contact)
        record = history.arrays
        lead_velocities(state.position, state.velocity, state.block_centre, state.block_velocity,
                        state.block_attitude, state.block_rate, record, points.block, points.offset, self.core.spin,
                        self._lead_rotations, self._led, self._led_bv, self._led_bw)
        record.velocity[:] = state.velocity
        record.block_velocity[:] = state.block_velocity
        record.block_rate[:] = state.block_rate
        return ContactView(self._led, h, record.touching)

    def _step(self, state: State, h: float) -> list:
        """One damped kick (:meth:`Implicit._step`), then what the next one's contact law reads of it."""
        events = super()._step(state, h)
        self.history.arrays.touching[:] = self.work.in_contact
        self.history.stepped(state)
        return events
