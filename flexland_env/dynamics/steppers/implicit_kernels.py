"""Numba kernels of the implicit integrator (:mod:`flexland_env.dynamics.steppers.implicit`).

The implicit part of a step solves for the generalised velocity ``u`` at the stage
``t0 + theta h``: one 3-vector [m/s] per free point, then per rigid block its centre-of-mass
velocity [m/s] and its absolute angular velocity in the block frame [rad/s] (6 numbers).
Layout: free point ``free[k]`` owns entries ``3k .. 3k+2``; block ``b`` owns
``3 nf + 6b .. 3 nf + 6b + 5`` (translation first). Positions at the stage are those of the
start moved by ``theta h`` times ``u`` (blocks: ``c0 + theta h u_c`` and the attitude turned by
the relative rate ``u_w - R0^T Omega`` over ``theta h``); bound points follow their blocks.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from ...asteroid.fields import anchor_gravity, needs_anchor
from ...rotations import rotate_quaternion
from ..forces import add_shell_damping_forces, add_shell_forces, evaluate, place_bound_points, query_contacts
from ..state import DAMPING_WORK, centre_of_mass
from .base import CLEARANCE_SAFETY, FOLDED, NON_FINITE, OK, PENETRATION_LIMIT, TOO_DEEP
from .kernels import advance_springs_and_clearance, first_folded_hinge, kick, record_contact_change, recentre


class Unknowns(NamedTuple):
    """The generalised unknowns (module docstring's layout): their masses ``mass`` (ngen,) [kg, kg m^2], the
    ``free`` points (nf,) (indices), the probe's points (:class:`~flexland_env.dynamics.core.Points`: each bound
    point's block and offset), its shell (:class:`~flexland_env.dynamics.core.Shell`), the Koiter bending's arrays
    (:class:`~flexland_env.probe.koiter_kernels.KoiterArrays`) and the director solves' counts (3,) int64
    (:func:`~flexland_env.dynamics.forces.add_shell_forces`)."""

    mass: np.ndarray
    free: np.ndarray
    points: tuple
    shell: tuple
    koiter: tuple
    director_solves: np.ndarray


class Start(NamedTuple):
    """A step's start as :func:`start_step` writes it: the points' ``position`` (np,3) [m], the blocks' centres
    (B,3) [m], attitudes (B,4) and ``rotations`` (B,3,3); the centre of mass ``centre`` (3,) [m]; scratch: the
    kicked velocities ``new_velocity`` (np,3) [m/s] and an event's ``point`` (3,) [m]."""

    position: np.ndarray
    block_centre: np.ndarray
    block_attitude: np.ndarray
    rotations: np.ndarray
    centre: np.ndarray
    new_velocity: np.ndarray
    point: np.ndarray


class ContactView(NamedTuple):
    """What the contact law sees at a step's start (:func:`start_step`, :func:`evaluate`'s last three arguments): the
    points' ``velocity`` (np,3) [m/s], the step ``onset_dt`` [s] for the contact onset correction (0: none) and the
    points ``touching`` (np,) int8 at the last evaluation."""

    velocity: np.ndarray
    onset_dt: float
    touching: np.ndarray


class Stage(NamedTuple):
    """The implicit stage's arrays: the points' ``position`` and ``velocity`` (np,3), the blocks' centres,
    velocities (B,3), attitudes (B,4), rates (B,3) and ``rotations`` (B,3,3) at the stage (:func:`stage_state`),
    the point forces ``force`` (np,3) [N], their ``generalised`` forces (ngen,) and the hinges' rate
    ``gradients`` (nh,4,3) [1/m] (:func:`hinge_rate_gradients`, the damped kick's) at the step's start, and the
    Koiter bending's ``directors`` (ne,) [rad] at the stage (solved in place by each residual)."""

    position: np.ndarray
    velocity: np.ndarray
    block_centre: np.ndarray
    block_velocity: np.ndarray
    block_attitude: np.ndarray
    block_rate: np.ndarray
    rotations: np.ndarray
    force: np.ndarray
    generalised: np.ndarray
    gradients: np.ndarray
    directors: np.ndarray


@njit(cache=True)
def stage_state(u, step, start, unknowns, spin, target, rotations):
    """Positions [m] and velocities [m/s] of every point ``step`` [s] after the ``start`` (:class:`Start`) at rate
    ``u``, into ``target``'s ``position``, ``velocity``, ``block_centre``, ``block_velocity`` (= u_c),
    ``block_attitude`` and ``block_rate`` (= u_w) (a :class:`Stage` or a state's arrays) and ``rotations``.
    """
    pos0, bc0, bq0, rotations0 = start.position, start.block_centre, start.block_attitude, start.rotations
    pos, vel, bc, bv, bq, bw = (target.position, target.velocity, target.block_centre, target.block_velocity,
                                target.block_attitude, target.block_rate)
    free, block_of, offset = unknowns.free, unknowns.points.block, unknowns.points.offset
    nf = free.shape[0]
    rel = np.empty(3)
    for k in range(nf):
        i = free[k]
        for a in range(3):
            vel[i, a] = u[3 * k + a]
            pos[i, a] = pos0[i, a] + step * u[3 * k + a]
    for b in range(bc0.shape[0]):
        base = 3 * nf + 6 * b
        for a in range(3):
            bv[b, a] = u[base + a]
            bw[b, a] = u[base + 3 + a]
            bc[b, a] = bc0[b, a] + step * u[base + a]
            rel[a] = u[base + 3 + a] - rotations0[b, 2, a] * spin  # w_abs - R0^T Omega
        for a in range(4):
            bq[b, a] = bq0[b, a]
        rotate_quaternion(bq[b], rel, step)
    place_bound_points(pos, vel, block_of, offset, bc, bv, bq, bw, spin, rotations)


@njit(cache=True)
def generalised_force(force, pos, bc, rotations, free, block_of, out):
    """Point forces [N] (np, 3) as generalised forces ``J^T F``: free points' forces, each
    block's total force [N] and its torque about its centre [N m] in the block frame."""
    nf = free.shape[0]
    for k in range(nf):
        for a in range(3):
            out[3 * k + a] = force[free[k], a]
    out[3 * nf:] = 0.0
    for i in range(pos.shape[0]):
        b = block_of[i]
        if b < 0:
            continue
        base = 3 * nf + 6 * b
        d0, d1, d2 = pos[i, 0] - bc[b, 0], pos[i, 1] - bc[b, 1], pos[i, 2] - bc[b, 2]
        f0, f1, f2 = force[i, 0], force[i, 1], force[i, 2]
        t0, t1, t2 = d1 * f2 - d2 * f1, d2 * f0 - d0 * f2, d0 * f1 - d1 * f0
        out[base] += f0
        out[base + 1] += f1
        out[base + 2] += f2
        r = rotations[b]
        for a in range(3):
            out[base + 3 + a] += r[0, a] * t0 + r[1, a] * t1 + r[2, a] * t2  # R^T tau


@njit(cache=True)
def internal_residual(u, u_start, theta_h, unknowns, spin, start, stage, residual):
    """Residual ``M (u - u_start) - theta h J^T F_int(x_theta, v_theta)`` of the implicit stage.

    ``F_int`` is the shell's membrane and bending force plus its Kelvin-Voigt damping force; ``M`` the
    ``unknowns``' masses (:class:`Unknowns`). Fills the ``stage`` arrays (:class:`Stage`: :func:`stage_state` from
    the ``start``, ``force`` [N], ``generalised``); returns ``(elastic energy [J], dissipated power [W] >= 0)``
    at the stage.
    """
    shell = unknowns.shell
    pos, vel, force = stage.position, stage.velocity, stage.force
    stage_state(u, theta_h, start, unknowns, spin, stage, stage.rotations)
    force[:, :] = 0.0
    w_m, w_b, power = add_shell_forces(pos, vel, shell, unknowns.koiter, stage.directors, force, force,
                                       unknowns.director_solves)
    stage_residual(u, u_start, theta_h, unknowns, stage, residual)
    return w_m + w_b, power


@njit(cache=True)
def damping_residual(u, u_start, h, unknowns, spin, start, stage, residual):
    """Residual ``M (u - u_start) - h J^T F_damp(x0, u)`` of the backward-Euler damping stage
    (:class:`flexland_env.dynamics.steppers.damped_kick.DampedKick`): the Kelvin-Voigt damping force of the shell at
    the start positions moving at the end rate ``u``. Same arguments and stage arrays as
    :func:`internal_residual` (the positions stay those of the start), ``stage.gradients`` the hinges'
    :func:`hinge_rate_gradients` at the start positions, ``stage.directors`` the Koiter directors there; returns
    ``(0, dissipated power [W] >= 0)`` at ``u``.
    """
    shell = unknowns.shell
    pos, vel, force = stage.position, stage.velocity, stage.force
    stage_state(u, 0.0, start, unknowns, spin, stage, stage.rotations)
    force[:, :] = 0.0
    power = add_shell_damping_forces(pos, vel, shell, unknowns.koiter, stage.directors, stage.gradients, force)
    stage_residual(u, u_start, h, unknowns, stage, residual)
    return 0.0, power


@njit(cache=True)
def stage_residual(u, u_start, step, unknowns, stage, residual):
    """``residual = M (u - u_start) - step J^T force``, ``stage.generalised`` = J^T ``stage.force``."""
    mass, generalised = unknowns.mass, stage.generalised
    generalised_force(stage.force, stage.position, stage.block_centre, stage.rotations, unknowns.free,
                      unknowns.points.block, generalised)
    for j in range(u.shape[0]):
        residual[j] = mass[j] * (u[j] - u_start[j]) - step * generalised[j]


@njit(cache=True)
def scaled_residual_norm(residual, mass, tolerance):
    """max_j |residual_j / mass_j| / tolerance_j: the residual as a velocity [m/s] (rad/s for block
    rotations) against each unknown's tolerance (NaN when the residual is not finite)."""
    worst = 0.0
    for j in range(residual.shape[0]):
        r = abs(residual[j] / mass[j]) / tolerance[j]
        if r != r:
            return r
        if r > worst:
            worst = r
    return worst


@njit(cache=True)
def finish_step(u, u_start, theta, h, start, unknowns, spin, target, rotations):
    """End of the step from the converged stage rate ``u``: positions moved by ``h u`` from the ``start``,
    velocities ``u_start + (u - u_start) / theta`` (blocks likewise), bound points placed on their blocks, into
    ``target`` (a state's arrays) and ``rotations``."""
    end = np.empty_like(u)
    for j in range(u.shape[0]):
        end[j] = u_start[j] + (u[j] - u_start[j]) / theta
    free, block_of, offset = unknowns.free, unknowns.points.block, unknowns.points.offset
    pos, vel, bc, bv, bq, bw = (target.position, target.velocity, target.block_centre, target.block_velocity,
                                target.block_attitude, target.block_rate)
    bc0 = start.block_centre
    nf = free.shape[0]
    stage_state(u, h, start, unknowns, spin, target, rotations)
    for k in range(nf):
        for a in range(3):
            vel[free[k], a] = end[3 * k + a]
    for b in range(bc0.shape[0]):
        base = 3 * nf + 6 * b
        for a in range(3):
            bv[b, a] = end[base + a]
            bw[b, a] = end[base + 3 + a]
    place_bound_points(pos, vel, block_of, offset, bc, bv, bq, bw, spin, rotations)


@njit(cache=True)
def vertex_frames(pos, triangles, neighbour, vertices, out):
    """Orthonormal frames of the chassis at the listed ``vertices`` (nk,): ``out`` (nk, 3, 3), columns the
    tangent (towards the vertex's ``neighbour``, projected into the tangent plane), normal x tangent and
    the normal (the area-weighted mean of its triangles' normals), at positions ``pos`` (np, 3) [m] of
    the mesh ``triangles`` (nt, 3). A rigid rotation Q of the positions turns every frame into Q F."""
    normal = np.zeros((pos.shape[0], 3))
    for t in range(triangles.shape[0]):
        i, j, k = triangles[t, 0], triangles[t, 1], triangles[t, 2]
        a0, a1, a2 = pos[j, 0] - pos[i, 0], pos[j, 1] - pos[i, 1], pos[j, 2] - pos[i, 2]
        b0, b1, b2 = pos[k, 0] - pos[i, 0], pos[k, 1] - pos[i, 1], pos[k, 2] - pos[i, 2]
        n0, n1, n2 = a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0
        for v in (i, j, k):
            normal[v, 0] += n0
            normal[v, 1] += n1
            normal[v, 2] += n2
    for m in range(vertices.shape[0]):
        v, w = vertices[m], neighbour[vertices[m]]
        n0, n1, n2 = normal[v, 0], normal[v, 1], normal[v, 2]
        size = math.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
        n0, n1, n2 = n0 / size, n1 / size, n2 / size
        t0, t1, t2 = pos[w, 0] - pos[v, 0], pos[w, 1] - pos[v, 1], pos[w, 2] - pos[v, 2]
        along = t0 * n0 + t1 * n1 + t2 * n2
        t0, t1, t2 = t0 - along * n0, t1 - along * n1, t2 - along * n2
        size = math.sqrt(t0 * t0 + t1 * t1 + t2 * t2)
        t0, t1, t2 = t0 / size, t1 / size, t2 / size
        out[m, 0, 0], out[m, 1, 0], out[m, 2, 0] = t0, t1, t2
        out[m, 0, 1], out[m, 1, 1], out[m, 2, 1] = n1 * t2 - n2 * t1, n2 * t0 - n0 * t2, n0 * t1 - n1 * t0
        out[m, 0, 2], out[m, 1, 2], out[m, 2, 2] = n0, n1, n2


@njit(cache=True)
def frame_turns(now, reference, out):
    """The rotations ``out[k] = now[k] reference[k]^T`` (k, 3, 3) that take each ``reference`` frame (or rotation
    matrix) into the one ``now``."""
    for m in range(now.shape[0]):
        for a in range(3):
            for b in range(3):
                out[m, a, b] = now[m, a, 0] * reference[m, b, 0] + now[m, a, 1] * reference[m, b, 1] \
                    + now[m, a, 2] * reference[m, b, 2]


@njit(cache=True)
def turn_generalised(turn_free, turn_block, vector, transpose, out):
    """``out`` = Q ``vector`` (Q^T with ``transpose``) for a generalised vector (module docstring's layout): each
    free point's 3-vector turned by its ``turn_free`` (nf, 3, 3), each block's translation by its ``turn_block``
    (nb, 3, 3); a block's rotational part is in the block's own frame and is left as it is."""
    nf = turn_free.shape[0]
    for k in range(nf + turn_block.shape[0]):
        q = turn_free[k] if k < nf else turn_block[k - nf]
        base = 3 * k if k < nf else 3 * nf + 6 * (k - nf)
        x0, x1, x2 = vector[base], vector[base + 1], vector[base + 2]
        for a in range(3):
            if transpose:
                out[base + a] = q[0, a] * x0 + q[1, a] * x1 + q[2, a] * x2
            else:
                out[base + a] = q[a, 0] * x0 + q[a, 1] * x1 + q[a, 2] * x2
        if k >= nf:
            for a in range(3, 6):
                out[base + a] = vector[base + a]


@njit(cache=True)
def precondition(band_solve, preconditioner, r, out):
    """``out`` = Q A^{-1} Q^T ``r``, the damped kick's co-rotated preconditioner
    (:class:`flexland_env.dynamics.steppers.implicit.CorotatedFactors`).

    ``band_solve`` is LAPACK's dpbtrs (a ctypes function); ``preconditioner`` = (factor (n, w + 1): A's upper band
    Cholesky factor in LAPACK's band storage, read as C-ordered rows (column j of the LAPACK array is row j here),
    order (n,): A's unknowns in the factor's order, turn_free (nf, 3, 3) and turn_block (nb, 3, 3): the co-rotation
    Q (:func:`turn_generalised`), turned (n,) scratch, lapack (6,) int32 scratch, uplo (1,) uint8 the letter U).
    """
    factor, order, turn_free, turn_block, turned, lapack, uplo = preconditioner
    turn_generalised(turn_free, turn_block, r, True, turned)
    n = order.shape[0]
    for j in range(n):
        out[j] = turned[order[j]]
    lapack[0], lapack[1], lapack[2], lapack[3], lapack[4] = n, factor.shape[1] - 1, 1, factor.shape[1], n
    band_solve(uplo.ctypes, lapack[0:1].ctypes, lapack[1:2].ctypes, lapack[2:3].ctypes, factor.ctypes,
               lapack[3:4].ctypes, out.ctypes, lapack[4:5].ctypes, lapack[5:6].ctypes)
    for j in range(n):
        turned[order[j]] = out[j]
    turn_generalised(turn_free, turn_block, turned, False, out)


@njit(cache=True)
def damping_stage_cg(band_solve, u, u_start, h, unknowns, spin, start, stage, preconditioner, scratch, tolerance,
                     max_iterations):
    """The damped kick's damping stage ``R(u) = 0`` (:func:`damping_residual`) by preconditioned conjugate gradients
    from ``u`` (in place), at most ``max_iterations + 1`` of them.

    ``R`` is affine in ``u`` (the frame's rotation adds a constant to the bound points' velocities): its matrix
    times ``p`` is ``R`` at ``p`` with no start rate and no frame rotation. ``unknowns``, ``start`` and ``stage`` as
    :func:`damping_residual` takes them (``stage.gradients`` computed by the caller); ``preconditioner`` and
    ``band_solve`` as :func:`precondition`; ``scratch`` six (n,) arrays; converged when the residual as a velocity
    is below ``tolerance`` (n,) [m/s, rad/s] (:func:`scaled_residual_norm`). Returns ``(converged, iterations,
    dissipated power [W] at u, the last residual's scaled norm)``.
    """
    mass = unknowns.mass
    residual, r, z, p, q, no_rate = scratch
    no_rate[:] = 0.0
    _, power = damping_residual(u, u_start, h, unknowns, spin, start, stage, residual)
    r[:] = -residual
    precondition(band_solve, preconditioner, r, z)
    p[:] = z
    rz = np.dot(r, z)
    for iterations in range(max_iterations + 1):
        if scaled_residual_norm(r, mass, tolerance) <= 1.0:
            if iterations > 0:
                _, power = damping_residual(u, u_start, h, unknowns, spin, start, stage, residual)
            return True, iterations, power, scaled_residual_norm(r, mass, tolerance)
        damping_residual(p, no_rate, h, unknowns, 0.0, start, stage, q)
        alpha = rz / np.dot(p, q)
        for j in range(u.shape[0]):
            u[j] += alpha * p[j]
            r[j] -= alpha * q[j]
        precondition(band_solve, preconditioner, r, z)
        rz, rz_old = np.dot(r, z), rz
        beta = rz / rz_old
        for j in range(u.shape[0]):
            p[j] = z[j] + beta * p[j]
    return False, max_iterations + 1, 0.0, scaled_residual_norm(r, mass, tolerance)


@njit(cache=True)
def start_step(h, theta, state, core, gravity, jets, outputs, clearance, cos_fold, free, stage_rate, start, u_start,
               u, seen):
    """The implicit schemes' step of ``h`` [s] up to their implicit stage, in place (``Implicit._step``).

    Checks the shell (``FOLDED``: a hinge bent beyond ``acos(cos_fold)``), re-anchors the gravity at the centre of
    mass when it must be, evaluates the right-hand side with ``core.shell`` (the outside forces' shell: none, or
    the elastic forces alone; :func:`evaluate`'s arguments, ``outputs`` the workspace's outputs; the contact law
    seeing ``seen``, a :class:`ContactView`), checks it
    (``NON_FINITE``, ``TOO_DEEP``), kicks the velocities by it (:func:`kick`) and writes ``start``
    (:class:`Start`): the step's start positions, block centres, attitudes and rotations, the centre of mass;
    ``u_start`` the generalised velocities after the kick and ``u`` the first guess of the stage rate,
    ``u_start + theta h stage_rate``. Returns ``(status, where)``: ``OK`` or the failure, ``where`` its hinge or
    point.
    """
    origin, pos, vel, bc, bv, bq, bw = (state.origin, state.position, state.velocity, state.block_centre,
                                        state.block_velocity, state.block_attitude, state.block_rate)
    acc, bacc, balpha, penetration = outputs.acc, outputs.bacc, outputs.balpha, outputs.penetration
    energies, nonconservative, rotations = outputs.energies, outputs.nonconservative, outputs.rotations
    centre, new_velocity = start.centre, start.new_velocity
    spin, block_of = core.spin, core.points.block
    folded = first_folded_hinge(pos, core.shell.hinges, cos_fold)
    if folded >= 0:
        return FOLDED, folded
    centre_of_mass(origin, pos, core.points.mass, block_of, bc, core.blocks.mass, centre)
    if needs_anchor(gravity.code, centre, gravity.field):
        anchor_gravity(centre, gravity.polyhedron, gravity.field)
    evaluate(state, clearance, core, gravity, jets, outputs, seen.velocity, seen.onset_dt, seen.touching)
    if not (math.isfinite(energies[0]) and math.isfinite(energies[3])):
        return NON_FINITE, -1
    deepest = np.argmax(penetration)
    if penetration[deepest] > PENETRATION_LIMIT:
        return TOO_DEEP, deepest
    kick(h, pos, vel, new_velocity, acc, block_of, bc, bv, bw, bacc, balpha, rotations, spin, state.integrals,
         nonconservative)
    vel[:, :] = new_velocity
    nf = free.shape[0]
    for k in range(nf):
        for a in range(3):
            u_start[3 * k + a] = vel[free[k], a]
    for b in range(bc.shape[0]):
        for a in range(3):
            u_start[3 * nf + 6 * b + a] = bv[b, a]
            u_start[3 * nf + 6 * b + 3 + a] = bw[b, a]
    for j in range(u.shape[0]):
        u[j] = u_start[j] + theta * h * stage_rate[j]
    start.position[:, :] = pos
    start.block_centre[:, :] = bc
    start.block_attitude[:, :] = bq
    start.rotations[:, :, :] = rotations
    return OK, -1


@njit(cache=True)
def end_step(h, theta, u, u_start, power, time, state, unknowns, spin, outputs, clearance, start, stage_rate, events,
             contacts):
    """The implicit schemes' step after the stage rate ``u`` has converged, in place (``Implicit._step``): the
    damping work ``h power`` [J] counted, the next first guess's ``stage_rate`` kept, the ``state``'s positions and
    velocities finished (:func:`finish_step`), the tangential springs and broad phase advanced, a contact change at
    the step's end ``time`` [s] recorded in ``events`` (into ``start.point`` scratch) and the origin recentred.
    ``start`` as :func:`start_step` left it. Returns ``(events recorded, contacts now)``."""
    origin, pos, vel, bc = state.origin, state.position, state.velocity, state.block_centre
    state.integrals[DAMPING_WORK] -= h * power
    for j in range(u.shape[0]):
        stage_rate[j] = (u[j] - u_start[j]) / (theta * h)
    finish_step(u, u_start, theta, h, start, unknowns, spin, state, outputs.rotations)
    advance_springs_and_clearance(h, vel, state.spring, outputs.spring_out, outputs.spring_rate, clearance)
    n_events, contacts = record_contact_change(events, 0, contacts, time, origin, pos, outputs.in_contact,
                                               start.centre, outputs.energies[0], start.point)
    recentre(origin, pos, bc)
    return n_events, contacts


@njit(cache=True)
def relative_kinetic(u, mass, rotations, spin, nf):
    """Kinetic energy [J] of the generalised velocities ``u`` relative to the rotating frame, as the ledger counts it:
    a block's rotation relative to the frame's spin R^T Omega (``rotations`` its matrices, ``spin`` [rad/s], ``nf``
    free points first)."""
    kinetic = 0.0
    for j in range(3 * nf):
        kinetic += mass[j] * u[j] * u[j]
    for b in range(rotations.shape[0]):
        for a in range(6):
            j = 3 * nf + 6 * b + a
            w = u[j] - (rotations[b, 2, a - 3] * spin if a >= 3 else 0.0)
            kinetic += mass[j] * w * w
    return 0.5 * kinetic


@njit(cache=True)
def within_reach(h, vel, clearance, i):
    """True when point ``i`` could reach the surface within ``h`` [s] as the broad phase counts it: its clearance
    [m] at most ``CLEARANCE_SAFETY`` times its travel at its speed now (``vel`` (np,3) [m/s])."""
    return clearance[i] <= CLEARANCE_SAFETY * math.sqrt(vel[i, 0] ** 2 + vel[i, 1] ** 2 + vel[i, 2] ** 2) * h


@njit(cache=True)
def any_within_reach(h, vel, clearance, contact_points):
    """True when one of the ``contact_points`` (indices) is :func:`within_reach`."""
    for i in contact_points:
        if within_reach(h, vel, clearance, i):
            return True
    return False


@njit(cache=True)
def surface_within_reach(h, origin, pos, vel, clearance, contact_points, points, surface, depth, normals, radii):
    """:func:`any_within_reach`, the bounds that stand in the way first replaced by a fresh surface query of their
    points (:func:`query_contacts`, its scratch ``depth``, ``normals``, ``radii``): the bounds only shrink
    between queries, and a stale one would hold the short step long after the point has moved away."""
    low = False
    for i in contact_points:
        if within_reach(h, vel, clearance, i):
            clearance[i] = 0.0
            low = True
    if not low:
        return False
    query_contacts(origin, pos, clearance, points, surface, depth, normals, radii)
    return any_within_reach(h, vel, clearance, contact_points)
