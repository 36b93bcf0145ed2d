"""The right-hand side of the landing dynamics (paper Eq. 16) in one Numba kernel.

``evaluate`` takes the state (free points, rigid blocks, tangential springs) and returns the
accelerations, the springs' rates, the energies and the powers of the ledger. Forces, per
mass point, in the rotating body frame:

* internal: membrane and bending of the discrete shell (``-dW/dx``) and the Kelvin-Voigt material damping
  (:func:`add_shell_forces`: the hinge bending of :mod:`flexland_env.probe.shell_kernels` or the Koiter bending of
  :mod:`flexland_env.probe.koiter_kernels`, its director angles condensed out);
* gravity of the scene's rung (:mod:`flexland_env.asteroid.fields`);
* contact (:mod:`flexland_env.contact`) with the scene's surface;
* the jets, one 3-D force [N] per block, spread over the block's jet points;
* Coriolis and centrifugal on free points and on block centres of mass
  (:mod:`flexland_env.dynamics.frame`); a block's rotation obeys Euler's equations in its
  principal frame with its absolute angular velocity (no fictitious torques).

Arguments: named tuples, each built in one place and read by name: the state's arrays
(:class:`~flexland_env.dynamics.state.StateArrays`), the model's (:class:`~flexland_env.dynamics.core.Core`:
spin, points, shell, blocks, surface, contact), the workspace's gravity
(:class:`~flexland_env.asteroid.fields.Gravity`), jets and outputs
(:class:`~flexland_env.dynamics.workspace.Jets`, :class:`~flexland_env.dynamics.workspace.Outputs`).

Energies written to ``energies`` [J]: 0 kinetic (relative to the rotating frame), 1 membrane,
2 bending, 3 gravitational, 4 centrifugal, 5 contact springs (normal 1/2 K d^2 and tangential
1/2 K_t |s|^2). Powers written to ``powers`` [W], the work rates F.v of: 0 the material damping
forces (<= 0), 1 the contact forces, 2 the jets.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..contact import friction_force, hertz_secant_stiffness, normal_force, turn_into_tangent_plane
from ..probe.koiter_kernels import add_koiter_damping_forces, add_koiter_dynamics, koiter_scratch
from ..probe.shell_kernels import (add_bending_damping_forces_at, add_bending_forces_with_damping,
                                   add_membrane_damping_forces, add_membrane_forces_with_damping)
from ..asteroid.grid_kernels import grid_point
from ..asteroid.mesh_kernels import mesh_point
from ..asteroid.sh_kernels import sh_point
from ..asteroid.surface_kernels import plane_point
from ..asteroid.fields import GRID, HARMONICS, MESH, add_gravity_forces
from .core import BENDING_KOITER
from .frame import centrifugal_potential, frame_acceleration
from ..rotations import euler_rate, quaternion_to_matrix

N_ENERGIES = 6
N_POWERS = 3
#: entries of ``Outputs.director_solves``: the evaluations that solved the Koiter directors, their Newton
#: iterations, and those whose solve did not converge.
DIRECTOR_SOLVES, DIRECTOR_ITERATIONS, DIRECTOR_FAILURES = 0, 1, 2


@njit(cache=True)
def add_shell_forces(pos, vel, shell, koiter, directors, force, damping, solves):
    """The shell's elastic forces [N] into ``force`` and its Kelvin-Voigt damping forces [N] into ``damping``
    (may be ``force``) at positions ``pos`` [m] and velocities ``vel`` [m/s]: the membrane, then the bending of
    ``shell.bending``'s model (the hinges, or the Koiter bending of ``koiter`` with the triangles' loss times,
    its ``directors`` (ne,) [rad] solved in place and the solve counted in ``solves`` (3,) int64:
    :data:`DIRECTOR_SOLVES`, :data:`DIRECTOR_ITERATIONS`, :data:`DIRECTOR_FAILURES`). Returns (membrane energy
    [J], bending energy [J], dissipated power [W])."""
    membrane, dissipated = add_membrane_forces_with_damping(pos, vel, shell.triangles, shell.tri_rest_sq,
                                                            shell.tri_stiffness, shell.tri_loss_time, force, damping)
    if shell.bending == BENDING_KOITER:
        bending, power, iterations = add_koiter_dynamics(pos, vel, directors, koiter, shell.tri_loss_time,
                                                         koiter_scratch(koiter), force, damping)
        if koiter.edge_director_weight.shape[0] > 0 and koiter.edge_director_weight.max() > 0.0:
            solves[DIRECTOR_SOLVES] += 1
            solves[DIRECTOR_ITERATIONS] += abs(iterations)
            if iterations < 0:
                solves[DIRECTOR_FAILURES] += 1
    else:
        bending, power = add_bending_forces_with_damping(pos, vel, shell.hinges, shell.hinge_stiffness,
                                                         shell.hinge_rest_phi, shell.curvature,
                                                         shell.hinge_loss_time, force, damping)
    return membrane, bending, dissipated + power


@njit(cache=True)
def add_shell_damping_forces(pos, vel, shell, koiter, directors, gradients, force):
    """The shell's Kelvin-Voigt damping forces [N] alone into ``force`` at positions ``pos`` (the hinges' rate
    ``gradients`` (nh,4,3) there, :func:`~flexland_env.probe.shell_kernels.hinge_rate_gradients`; the Koiter
    bending's ``directors`` as given, not solved) and velocities ``vel``; returns the dissipated power [W]."""
    power = add_membrane_damping_forces(pos, vel, shell.triangles, shell.tri_stiffness, shell.tri_loss_time, force)
    if shell.bending == BENDING_KOITER:
        return power + add_koiter_damping_forces(pos, vel, directors, koiter, shell.tri_loss_time,
                                                 koiter_scratch(koiter), force)
    return power + add_bending_damping_forces_at(gradients, vel, shell.hinges, shell.hinge_stiffness,
                                                 shell.hinge_loss_time, force)


@njit(cache=True)
def bound_velocities(vel, pos, block_of, bc, bv, bw, rotations, spin):
    """Velocities of bound points from their blocks' rates at the current poses.

    A bound point's velocity relative to the rotating frame is v_c + w_rel x (x - c), with
    w_rel = R w_abs - Omega (``rotations`` (B,3,3) block -> body frame).
    """
    for i in range(pos.shape[0]):
        b = block_of[i]
        if b < 0:
            continue
        r = rotations[b]
        w0 = r[0, 0] * bw[b, 0] + r[0, 1] * bw[b, 1] + r[0, 2] * bw[b, 2]
        w1 = r[1, 0] * bw[b, 0] + r[1, 1] * bw[b, 1] + r[1, 2] * bw[b, 2]
        w2 = r[2, 0] * bw[b, 0] + r[2, 1] * bw[b, 1] + r[2, 2] * bw[b, 2] - spin
        d0, d1, d2 = pos[i, 0] - bc[b, 0], pos[i, 1] - bc[b, 1], pos[i, 2] - bc[b, 2]
        vel[i, 0] = bv[b, 0] + w1 * d2 - w2 * d1
        vel[i, 1] = bv[b, 1] + w2 * d0 - w0 * d2
        vel[i, 2] = bv[b, 2] + w0 * d1 - w1 * d0


@njit(cache=True)
def place_bound_points(pos, vel, block_of, offset, bc, bv, bq, bw, spin, rotations):
    """Set the positions and velocities of points bound to blocks from the blocks' poses.

    ``rotations`` (B,3,3) receives each block's rotation matrix (block -> body frame); a bound
    point sits at c + R rho (``offset`` rho in the block frame).
    """
    for b in range(bc.shape[0]):
        quaternion_to_matrix(bq[b], rotations[b])
    for i in range(pos.shape[0]):
        b = block_of[i]
        if b < 0:
            continue
        r = rotations[b]
        for k in range(3):
            pos[i, k] = bc[b, k] + r[k, 0] * offset[i, 0] + r[k, 1] * offset[i, 1] + r[k, 2] * offset[i, 2]
    bound_velocities(vel, pos, block_of, bc, bv, bw, rotations, spin)


@njit(cache=True)
def query_contacts(origin, pos, clearance, points, surface, depth, normals, radii):
    """Surface queries of the contact points the broad phase cannot rule out.

    A point is queried only when its ``clearance`` (a lower bound of its distance to contact,
    kept by the caller's broad phase) is not positive; the new clearance is written back for
    points found outside. Writes per point its penetration ``depth`` [m] (the surface depth
    plus its contact radius; 0 where not queried or outside), the surface ``normals`` (np,3)
    and the surface's radius of curvature ``radii`` [m] there. Each point calls its surface
    model's kernel directly (not :func:`surface_at`, whose arguments would hand every model's
    arrays over at every call: 0.5 us a point).
    """
    contact_offset = points.contact_offset
    code, harmonics, grid, mesh, plane = surface.code, surface.harmonics, surface.grid, surface.mesh, surface.plane
    t1, t2, foot, x, normal = np.empty(3), np.empty(3), np.empty(3), np.empty(3), np.empty(3)
    for i in range(pos.shape[0]):
        depth[i] = 0.0
        if contact_offset[i] < 0.0 or clearance[i] > 0.0:
            continue
        for k in range(3):
            x[k] = origin[k] + pos[i, k]
        if code == HARMONICS:
            surface_depth, radii[i] = sh_point(x, harmonics, normal, t1, t2, foot)
        elif code == GRID:
            surface_depth, radii[i] = grid_point(x, grid, normal, t1, t2, foot)
        elif code == MESH:
            surface_depth, radii[i] = mesh_point(x, mesh, normal, t1, t2, foot)
        else:
            surface_depth, radii[i] = plane_point(x, plane, normal, t1, t2, foot)
        d = surface_depth + contact_offset[i]
        if d <= 0.0:
            clearance[i] = -d
            continue
        depth[i] = d
        for k in range(3):
            normals[i, k] = normal[k]


@njit(cache=True)
def onset_time(depth, depth_rate, dt):
    """Time [s] since a point entered contact within the last drift of ``dt`` [s]: ``depth`` [m] over
    ``depth_rate`` [m/s] (exact for a straight drift into a plane), at most ``dt``; ``dt / 2`` (no
    correction) for a point moving out, whose depth came from the surface's shape, not its approach.

    Kick-drift's kick at time t applies a force over the interval (t - dt/2, t + dt/2) (the
    leapfrog's cell); a point that entered at t - s should get the dashpots' force for s + dt/2 of
    it (for s > dt/2, the part of the previous cell it missed is added here, one step late: an
    error of second order). So the kick weights the point's contact force by 1/2 + s/dt, and its
    tangential spring starts stretched by s v_t; the spring forces, which start from zero, are
    weighted too, at an error of second order.
    """
    if depth_rate * dt > depth:
        return depth / depth_rate
    return dt if depth_rate > 0.0 else 0.5 * dt


@njit(cache=True)
def contact_forces(vel, springs, points, contact, depth, normals, radii, force, spring_out, spring_rate, in_contact,
                   penetration, onset_dt, touching):
    """Contact forces of the points with a positive ``depth`` (from :func:`query_contacts`) into ``force``.

    Returns (F.v power, spring energy). ``spring_out`` gets the springs turned into the tangent
    plane, ``spring_rate`` their rates, ``in_contact`` 1 or 0, ``penetration`` d [m] (0 out of
    contact).

    Each point's Hertz spring is weighted by its ``contact_weight`` (the contact law's area share), its dashpot
    is 2 zeta sqrt(K m) on its ``contact_mass``.

    ``onset_dt`` [s] > 0 is kick-drift's step, whose kick applies these forces for ``onset_dt``:
    a point in contact now but not at the previous step's evaluation (``touching`` 0) is then
    corrected for its onset within that step (:func:`onset_time`), which would otherwise make
    a first-order error of the dashpots' impulse. 0 (every other caller): no correction,
    ``touching`` unread.
    """
    contact_mass, e_star, weight_of = points.contact_mass, points.e_star, points.contact_weight
    zeta, kt_ratio, ct_ratio, mu = (contact.zeta, contact.tangential_stiffness_ratio, contact.tangential_damping_ratio,
                                    contact.friction)
    point_radius, reference = contact.point_radius, contact.reference_penetration
    normal, spring, v_t, f_t, rate = np.empty(3), np.empty(3), np.empty(3), np.empty(3), np.empty(3)
    power = 0.0
    energy = 0.0
    for i in range(vel.shape[0]):
        in_contact[i] = 0
        penetration[i] = 0.0
        for k in range(3):
            spring_out[i, k] = 0.0
            spring_rate[i, k] = 0.0
        d = depth[i]
        if d <= 0.0:
            continue
        for k in range(3):
            normal[k] = normals[i, k]
        stiffness = hertz_secant_stiffness(e_star[i], radii[i], point_radius, reference) * weight_of[i]
        damping = 2.0 * zeta * math.sqrt(stiffness * contact_mass[i])
        vn = vel[i, 0] * normal[0] + vel[i, 1] * normal[1] + vel[i, 2] * normal[2]
        n_force = normal_force(d, -vn, stiffness, damping)
        for k in range(3):
            spring[k] = springs[i, k]
            v_t[k] = vel[i, k] - vn * normal[k]
        turn_into_tangent_plane(spring, normal)
        weight = 1.0
        if onset_dt > 0.0 and touching[i] == 0:
            since = onset_time(d, -vn, onset_dt)
            weight = 0.5 + since / onset_dt
            for k in range(3):
                spring[k] += since * v_t[k]  # stretched since the onset; zero when it was out of contact
        kt = kt_ratio * stiffness
        friction_force(spring, v_t, n_force, kt, ct_ratio * damping, mu, f_t, rate)
        s2 = 0.0
        for k in range(3):
            fk = weight * (n_force * normal[k] + f_t[k])
            force[i, k] += fk
            power += fk * vel[i, k]
            spring_out[i, k] = spring[k]
            spring_rate[i, k] = rate[k]
            s2 += spring[k] * spring[k]
        energy += 0.5 * stiffness * d * d + 0.5 * kt * s2
        in_contact[i] = 1
        penetration[i] = d
    return power, energy


@njit(cache=True)
def add_contact_forces(origin, pos, vel, springs, clearance, points, surface, contact, force, spring_out,
                       spring_rate, in_contact, penetration, onset_dt, touching):
    """Contact forces of every contact point into ``force``: :func:`query_contacts` then
    :func:`contact_forces` (outputs and onset correction as there); returns (F.v power, spring energy)."""
    n = pos.shape[0]
    depth, normals, radii = np.empty(n), np.empty((n, 3)), np.empty(n)
    query_contacts(origin, pos, clearance, points, surface, depth, normals, radii)
    return contact_forces(vel, springs, points, contact, depth, normals, radii, force, spring_out, spring_rate,
                          in_contact, penetration, onset_dt, touching)


@njit(cache=True)
def kinetic_and_centrifugal(origin, pos, vel, mass, block_of, bc, bv, bw, block_mass, block_inertia, rotations, spin):
    """``(kinetic, centrifugal)`` energies [J] of the state (arguments as in :func:`evaluate`; ``rotations`` the
    blocks' attitudes): the kinetic energy relative to the rotating frame (free points, then each block's
    translation and its rotation relative to the frame, R^T Omega) and the centrifugal potential energy, summed
    in that order."""
    kinetic = 0.0
    centrifugal = 0.0
    x = np.empty(3)
    for i in range(pos.shape[0]):
        if block_of[i] >= 0:
            continue
        for k in range(3):
            x[k] = origin[k] + pos[i, k]
        kinetic += 0.5 * mass[i] * (vel[i, 0] ** 2 + vel[i, 1] ** 2 + vel[i, 2] ** 2)
        centrifugal += mass[i] * centrifugal_potential(spin, x)
    for b in range(bc.shape[0]):
        r = rotations[b]
        for k in range(3):
            x[k] = origin[k] + bc[b, k]
        rotational = 0.0
        spin_energy = 0.0
        for k in range(3):
            spin_local = r[2, k] * spin  # R^T Omega
            w_rel = bw[b, k] - spin_local
            rotational += block_inertia[b, k] * w_rel * w_rel
            spin_energy += block_inertia[b, k] * spin_local * spin_local
        kinetic += 0.5 * block_mass[b] * (bv[b, 0] ** 2 + bv[b, 1] ** 2 + bv[b, 2] ** 2) + 0.5 * rotational
        centrifugal += block_mass[b] * centrifugal_potential(spin, x) - 0.5 * spin_energy
    return kinetic, centrifugal


@njit(cache=True)
def evaluate(state, clearance, core, gravity, jets, out, contact_velocity, onset_dt, touching):
    """Accelerations, spring rates, energies and powers at one state (see the module docstring).

    Positions are kept relative to ``state.origin`` (3,) [m], a point near the probe, so that the
    shell sees its deformation at full precision (260 m from the centre, absolute coordinates
    would quantise a steel chassis' strain). ``state.position``, ``state.velocity`` (np,3): positions [m]
    relative to the origin and velocities [m/s] of the points; those of bound points are overwritten from the
    blocks' state (:class:`~flexland_env.dynamics.state.StateArrays`); its ``integrals`` are not read.
    ``clearance`` (np,) [m] broad-phase bounds (zeros: query every point). ``out``
    (:class:`~flexland_env.dynamics.workspace.Outputs`): ``acc`` (np,3) [m/s^2] (zero for bound points),
    ``bacc`` (B,3) [m/s^2], ``balpha`` (B,3) [rad/s^2], the contact outputs of :func:`add_contact_forces`, and
    ``nonconservative`` (3,np,3) [N]: per point the material damping, contact and jet forces (for the
    steppers' exact work accounting), ``director_solves`` the Koiter director solves' counts
    (:func:`add_shell_forces`); its ``force`` (np,3) and ``rotations`` (B,3,3) are scratch. ``state.directors``:
    the Koiter bending's director angles, solved in place.

    The contact law (its dashpots and friction) sees the velocities ``contact_velocity`` (np,3)
    [m/s]: ``vel`` itself (the same array) for every caller but kick-drift, which passes its
    velocities extrapolated to the time of the positions (:func:`symplectic_euler_steps`), with
    its step ``onset_dt`` [s] and ``touching`` (np,) int8 for the contact onset correction
    (:func:`contact_forces`; ``onset_dt`` 0: none).
    """
    origin, pos, vel, bc, bv, bq, bw, springs = (state.origin, state.position, state.velocity, state.block_centre,
                                                 state.block_velocity, state.block_attitude, state.block_rate,
                                                 state.spring)
    spin, points, shell, surface, contact = core.spin, core.points, core.shell, core.surface, core.contact
    mass, block_of, offset = points.mass, points.block, points.offset
    block_mass, block_inertia = core.blocks.mass, core.blocks.inertia
    g_code, poly, field = gravity.code, gravity.polyhedron, gravity.field
    jet_force, jet_points, jet_weights = jets.force, jets.points, jets.weights
    acc, bacc, balpha, spring_out, spring_rate = out.acc, out.bacc, out.balpha, out.spring_out, out.spring_rate
    in_contact, penetration, energies, powers = out.in_contact, out.penetration, out.energies, out.powers
    nonconservative, force, rotations = out.nonconservative, out.force, out.rotations
    n_points, n_blocks = pos.shape[0], bc.shape[0]

    place_bound_points(pos, vel, block_of, offset, bc, bv, bq, bw, spin, rotations)
    force[:, :] = 0.0
    nonconservative[:, :, :] = 0.0
    damping, contact_force, jet_force_at = nonconservative[0], nonconservative[1], nonconservative[2]
    membrane, bending, dissipated = add_shell_forces(pos, vel, shell, core.koiter, state.directors, force, damping,
                                                     out.director_solves)

    potential = add_gravity_forces(g_code, origin, pos, mass, poly, field, force)

    contact_power, contact_energy = add_contact_forces(origin, pos, contact_velocity, springs, clearance, points,
                                                       surface, contact, contact_force, spring_out, spring_rate,
                                                       in_contact, penetration, onset_dt, touching)
    jet_power = 0.0
    for b in range(jet_points.shape[0]):
        for j in range(jet_points.shape[1]):
            i = jet_points[b, j]
            for k in range(3):
                fk = jet_weights[b, j] * jet_force[b, k]
                jet_force_at[i, k] += fk
                jet_power += fk * vel[i, k]
    for c in range(3):
        for i in range(n_points):
            for k in range(3):
                force[i, k] += nonconservative[c, i, k]

    frame, x = np.empty(3), np.empty(3)
    for i in range(n_points):
        if block_of[i] >= 0:
            acc[i, 0] = acc[i, 1] = acc[i, 2] = 0.0
            continue
        for k in range(3):
            x[k] = origin[k] + pos[i, k]
        frame_acceleration(spin, x, vel[i], frame)
        for k in range(3):
            acc[i, k] = force[i, k] / mass[i] + frame[k]

    total_force = np.zeros((n_blocks, 3))
    torque = np.zeros((n_blocks, 3))
    for i in range(n_points):
        b = block_of[i]
        if b < 0:
            continue
        d0, d1, d2 = pos[i, 0] - bc[b, 0], pos[i, 1] - bc[b, 1], pos[i, 2] - bc[b, 2]
        f0, f1, f2 = force[i, 0], force[i, 1], force[i, 2]
        total_force[b, 0] += f0
        total_force[b, 1] += f1
        total_force[b, 2] += f2
        torque[b, 0] += d1 * f2 - d2 * f1
        torque[b, 1] += d2 * f0 - d0 * f2
        torque[b, 2] += d0 * f1 - d1 * f0
    local_torque, rate = np.empty(3), np.empty(3)
    for b in range(n_blocks):
        r = rotations[b]
        for k in range(3):
            x[k] = origin[k] + bc[b, k]
        frame_acceleration(spin, x, bv[b], frame)
        for k in range(3):
            bacc[b, k] = total_force[b, k] / block_mass[b] + frame[k]
            local_torque[k] = r[0, k] * torque[b, 0] + r[1, k] * torque[b, 1] + r[2, k] * torque[b, 2]
        euler_rate(block_inertia[b], bw[b], local_torque, rate)
        for k in range(3):
            balpha[b, k] = rate[k]

    kinetic, centrifugal = kinetic_and_centrifugal(origin, pos, vel, mass, block_of, bc, bv, bw, block_mass,
                                                   block_inertia, rotations, spin)
    energies[0] = kinetic
    energies[1] = membrane
    energies[2] = bending
    energies[3] = potential
    energies[4] = centrifugal
    energies[5] = contact_energy
    powers[0] = -dissipated
    powers[1] = contact_power
    powers[2] = jet_power
