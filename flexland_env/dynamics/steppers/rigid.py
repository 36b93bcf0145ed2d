"""The probe as one rigid body: for the fast path in flight and for stiff chassis in contact.

:class:`RigidProbe` freezes the simulator's probe (its current shape, centre of mass,
inertia, attitude and angular momentum) and writes a rigidly moved probe back. Gravity acts at
the centre of mass (the gravity-gradient torque on a 2 m probe is neglected); the frame terms
act on the centre of mass; a rotation obeys Euler's equations with the absolute angular
velocity. Units SI.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from ...asteroid.fields import POLYHEDRON, anchor_gravity, cheap_gravity_at, gravity_at, needs_anchor
from ..forces import contact_forces, query_contacts
from ..frame import frame_acceleration
from ..stability import fixed_step, rigid_time_step
from ..state import contact_centroid
from .base import (CLEARANCE_SAFETY, EVENTS_FULL, NON_FINITE, OK, PENETRATION_LIMIT, TOO_DEEP, SimulationError, StepHistory, Stepper, events_list)
from .kernels import lead, record_event
from ...rotations import cross_matrix, quaternion_multiply, quaternion_to_matrix, rotate_quaternion, rotation_matrix

#: the model's cross-product matrix and quaternion product, compiled for :func:`write_rigid` (the same arithmetic).
compiled_cross_matrix = njit(cache=True)(cross_matrix)
compiled_quaternion_multiply = njit(cache=True)(quaternion_multiply)


class RigidBody(NamedTuple):
    """The frozen probe as :func:`rigid_step` takes it: the ``shape`` (np,3) [m], its points' offsets from the centre
    of mass in the shape frame, and their :func:`arm_lengths` [m]; the ``inertia`` (3,3) [kg m^2] about the centre
    of mass in the shape frame and its inverse; the ``mass`` [kg]; where each block's jet acts, ``jet_arms`` (B,3)
    [m, shape frame]; ``radius`` [m] a bound of the points' reach from the centre of mass (contact radii
    included)."""

    shape: np.ndarray
    arm_length: np.ndarray
    inertia: np.ndarray
    inverse_inertia: np.ndarray
    mass: float
    jet_arms: np.ndarray
    radius: float


class RigidMotion(NamedTuple):
    """What :func:`rigid_step` moves of the rigid probe, in place: the ``origin`` (3,) [m]; the ``centre`` of mass
    (3,) [m, relative to the origin], its ``velocity`` (3,) [m/s]; the ``attitude`` (4,) frozen shape -> body frame,
    ``omega`` (3,) the absolute angular velocity in the shape frame [rad/s]; ``previous`` (2,3) the velocity and
    omega before the last step's kick; the contact points' tangential ``springs`` (np,3) [m] and broad-phase
    ``clearance`` (np,) [m]; the ledger's ``integrals`` (3,) [J]."""

    origin: np.ndarray
    centre: np.ndarray
    velocity: np.ndarray
    attitude: np.ndarray
    omega: np.ndarray
    previous: np.ndarray
    springs: np.ndarray
    clearance: np.ndarray
    integrals: np.ndarray


class Surroundings(NamedTuple):
    """What acts on the rigid probe: the frame's ``spin`` [rad/s], its contact ``points``
    (:class:`~flexland_env.dynamics.core.Points`, whose ``contact_mass`` :func:`share_mass` rewrites), the
    ``surface``, the ``contact`` law, the ``gravity`` rung and the jets' forces ``jet_force`` (B,3) [N, body
    frame]."""

    spin: float
    points: tuple
    surface: tuple
    contact: tuple
    gravity: tuple
    jet_force: np.ndarray


class RigidScratch(NamedTuple):
    """Per contact point work arrays of :func:`rigid_step` (:func:`rigid_scratch`): placed positions ``pos`` [m],
    velocities ``vel`` [m/s], contact ``force`` [N], turned springs ``spring_out`` and their ``spring_rate``,
    ``in_contact`` (int8; the last step's contacts on entry), ``penetration`` [m], the surface queries' ``depth``,
    ``normals`` and curvature ``radii``, ``placed`` (bool), ``touching`` (int8) and the ``led`` velocities."""

    pos: np.ndarray
    vel: np.ndarray
    force: np.ndarray
    spring_out: np.ndarray
    spring_rate: np.ndarray
    in_contact: np.ndarray
    penetration: np.ndarray
    depth: np.ndarray
    normals: np.ndarray
    radii: np.ndarray
    placed: np.ndarray
    touching: np.ndarray
    led: np.ndarray


class RigidProbe:
    """The probe frozen into a rigid body: its shape relative to the centre of mass, pose and rates.

    Built from a state of the scene's model and the workspace refreshed at it (any deformation is kept as the
    frozen shape, the
    motion relative to the rigid motion is dropped and measured as ``removed`` [J]); positions are
    relative to the state's origin; ``attitude`` turns the frozen shape into the body frame,
    ``omega`` is the absolute angular velocity in the frozen-shape frame [rad/s]; ``previous`` (2,3) the velocity
    [m/s] and ``omega`` before the last kick of :func:`rigid_step` (at first the current ones: no last kick).
    """

    def __init__(self, model, state, work):
        self.model, self.state, self.work = model, state, work
        s, probe = state, model.probe
        free = probe.point_block < 0
        self.free = free
        mass = probe.point_mass
        bm = probe.block_mass
        self.mass = float(mass[free].sum() + bm.sum())
        centre, velocity = model.centre_of_mass(s)
        self.centre = centre - s.origin  # relative to the origin, like the state
        self.velocity = velocity.copy()
        # shape relative to the centre of mass
        self.points = s.position - self.centre
        self.blocks = s.block_centre - self.centre
        self.block_attitude0 = s.block_attitude.copy()
        spin = np.array([0.0, 0.0, model.spin_rate])

        def point_inertia(r, m):
            return (m * (r * r).sum(axis=1)).sum() * np.eye(3) - np.einsum("i,ij,ik->jk", m, r, r)

        r_free, m_free = self.points[free], mass[free]
        inertia = point_inertia(r_free, m_free) + point_inertia(self.blocks, bm)
        momentum = np.einsum("i,ij->j", m_free, np.cross(r_free, s.velocity[free] - velocity))
        momentum += np.einsum("i,ij->j", bm, np.cross(self.blocks, s.block_velocity - velocity))
        for b in range(probe.n_blocks):
            rot = rotation_matrix(s.block_attitude[b])
            own = rot @ np.diag(probe.block_inertia[b]) @ rot.T
            inertia += own
            momentum += own @ (rot @ (s.block_rate[b] - rot.T @ spin))
        self.inertia = inertia  # about the centre of mass, in the frame of the frozen shape [kg m^2]
        self.inverse_inertia = np.linalg.inv(inertia)
        rate = self.inverse_inertia @ momentum  # relative angular velocity, body frame
        self.omega = rate + spin  # absolute angular velocity, frozen-shape frame (= body frame now)
        self.attitude = np.array([1.0, 0.0, 0.0, 0.0])  # frozen shape -> body frame since the start
        self.previous = np.array([self.velocity, self.omega])
        rigid = 0.5 * self.mass * velocity @ velocity + 0.5 * rate @ inertia @ rate
        self.removed = float(work.energies[0]) - rigid  # vibration kinetic energy [J] (the refreshed kinetic)
        self.radius = float(np.max(np.linalg.norm(self.points, axis=1)) + probe.contact_offset.max())
        self.arm_length = arm_lengths(self.points)  # each point's distance from the centre of mass [m]
        self._jet_arms = None  # jet_arms(), on first use

    def kernel_body(self) -> RigidBody:
        """The frozen probe as the kernels take it (:class:`RigidBody`)."""
        return RigidBody(self.points, self.arm_length, self.inertia, self.inverse_inertia, self.mass, self.jet_arms(),
                         self.radius)

    def motion(self) -> RigidMotion:
        """Its pose and rates with the state's origin, springs, work integrals and the workspace's clearances (the
        same arrays) as the kernels move them (:class:`RigidMotion`)."""
        s = self.state
        return RigidMotion(s.origin, self.centre, self.velocity, self.attitude, self.omega, self.previous, s.spring,
                           self.work.clearance, s.integrals)

    def jet_arms(self) -> np.ndarray:
        """Where each block's jet acts, relative to the centre of mass, frozen-shape frame (B,3) [m] (computed
        once: the frozen shape does not change)."""
        if self._jet_arms is None:
            probe = self.model.probe
            self._jet_arms = np.einsum("bk,bkj->bj", probe.jet_weight, self.points[probe.jet_point])
        return self._jet_arms

    def write(self, reset_springs: bool = True) -> None:
        """Write the rigidly moved probe into its state (springs reset unless told); the broad
        phase's clearances are left as they are (:meth:`hand_back` clears them)."""
        s = self.state
        write_rigid(self.centre, self.velocity, self.attitude, self.omega, self.points, self.blocks,
                    self.block_attitude0, self.model.spin_rate, s.position, s.velocity, s.block_centre,
                    s.block_velocity, s.block_attitude, s.block_rate)
        if reset_springs:
            s.spring[:] = 0.0

    def hand_back(self, reset_springs: bool = True) -> None:
        """Write the rigidly moved probe into its state (springs reset unless told) for another
        integrator: the broad phase's clearances are cleared (every point is queried at its next step)."""
        self.write(reset_springs)
        self.work.clearance[:] = 0.0

    def hand_back_to(self, state, work) -> None:
        """:meth:`hand_back` into another probe's ``state`` and ``work`` (of the same scene model), springs
        reset."""
        self.state, self.work = state, work
        self.hand_back()


@njit(cache=True)
def add_to_rows(vector, rows, out):
    """``out`` (n,3) = ``vector`` (3,) + ``rows`` (n,3), row by row (NumPy's broadcast sum; a loop, which numba
    compiles to a fraction of its broadcasting's cost)."""
    for i in range(rows.shape[0]):
        for k in range(3):
            out[i, k] = vector[k] + rows[i, k]


@njit(cache=True)
def write_rigid(centre, velocity, attitude, omega, points, blocks, block_attitude0, spin, position, point_velocity,
                block_centre, block_velocity, block_attitude, block_rate):
    """The rigid motion of :class:`RigidProbe` written into the state's arrays, in place.

    ``centre`` (3,) [m, relative to the origin], ``velocity`` (3,) [m/s], ``attitude`` (4,) frozen shape ->
    body frame, ``omega`` (3,) absolute angular velocity in the shape frame [rad/s]; ``points`` (np,3) and
    ``blocks`` (B,3) [m] the frozen shape about the centre of mass, ``block_attitude0`` (B,4) the blocks'
    attitudes when it froze; ``spin`` [rad/s] the frame's. Written: the points' ``position`` (np,3) [m] and
    ``point_velocity`` (np,3) [m/s] relative to the rotating frame, the blocks' centres, velocities,
    attitudes and absolute rates in the block frame. (Matrix products as in NumPy, through BLAS.)
    """
    rotation = np.empty((3, 3))
    quaternion_to_matrix(attitude, rotation)
    frame = np.array([0.0, 0.0, spin])
    w = rotation @ omega - frame  # rate relative to the rotating frame, body frame
    cross = compiled_cross_matrix(w)  # r @ cross.T = w x r
    arms = points @ rotation.T
    add_to_rows(centre, arms, position)
    add_to_rows(velocity, arms @ cross.T, point_velocity)
    arms = blocks @ rotation.T
    add_to_rows(centre, arms, block_centre)
    add_to_rows(velocity, arms @ cross.T, block_velocity)
    turn = np.empty((3, 3))
    absolute = w + frame  # the absolute angular velocity, body frame
    for b in range(block_attitude0.shape[0]):
        block_attitude[b] = compiled_quaternion_multiply(attitude, block_attitude0[b])
        quaternion_to_matrix(block_attitude[b], turn)
        block_rate[b] = turn.T @ absolute


def rigid_scratch(n: int, batch: tuple = ()) -> RigidScratch:
    """Zeroed work arrays of :func:`rigid_step` for ``n`` points (with leading axes ``batch``)."""
    vectors = [np.zeros((*batch, n, 3)) for _ in range(5)]
    return RigidScratch(*vectors, np.zeros((*batch, n), dtype=np.int8), np.zeros((*batch, n)), np.zeros((*batch, n)),
            np.zeros((*batch, n, 3)), np.zeros((*batch, n)), np.zeros((*batch, n), dtype=np.bool_),
            np.zeros((*batch, n), dtype=np.int8), np.zeros((*batch, n, 3)))


@njit(cache=True)
def share_mass(mass, in_contact, points):
    """Share the body's ``mass`` [kg] over the points in contact in proportion to their stiffness, into
    ``points.contact_mass``.

    A point's damper acts on M K_i / sum K (K_i proportional to E*_i times its ``contact_weight``), so that a
    landing on any set of points pressed alike rebounds with exactly the configured restitution.
    """
    contact_offset, e_star, weight, contact_mass = (points.contact_offset, points.e_star, points.contact_weight,
                                                    points.contact_mass)
    total = 0.0
    for i in range(in_contact.shape[0]):
        if in_contact[i]:
            total += e_star[i] * weight[i]
    for i in range(contact_mass.shape[0]):
        if contact_offset[i] >= 0.0:
            contact_mass[i] = mass * (e_star[i] * weight[i]) / total if total > 0.0 else mass


@njit(cache=True)
def arm_lengths(shape):
    """Each point's distance [m] from the centre of mass, |shape_i| (np,), of the ``shape`` (np,3) [m] of
    :func:`rigid_step` (whose broad phase bounds a point's travel by |v| + |w| |shape_i|)."""
    out = np.empty(shape.shape[0])
    for i in range(shape.shape[0]):
        out[i] = math.sqrt(shape[i, 0] ** 2 + shape[i, 1] ** 2 + shape[i, 2] ** 2)
    return out


@njit(cache=True)
def rigid_step(dt, body, motion, around, work, rotation, scratch):
    """One kick-drift step of ``dt`` [s] of the rigid probe with contact, in place.

    Arguments as :func:`rigid_contact_steps`; ``rotation`` (3,3) and ``scratch`` (13,3) are
    scratch; on return ``rotation`` is the attitude's matrix at the start of the step and
    ``scratch[7]`` the relative rate omega - R^T Omega [rad/s, shape frame] used to turn the
    attitude. Returns ``(status, contacts_now, where)``.

    The contact law is kick-drift's of the flexible model (:func:`flexland_env.dynamics.steppers.kick_drift.
    symplectic_euler_steps`): its dashpots see the point velocities led by half a step, those of the centre
    velocity and omega led by :func:`flexland_env.dynamics.steppers.kernels.lead` from ``previous`` (written here for
    the next step), and a point not in contact at the last step's evaluation (``in_contact`` on entry) gets the
    onset correction of :func:`flexland_env.dynamics.forces.contact_forces` for this step of ``dt``.
    """
    pos, vel, force, spring_out, spring_rate = work.pos, work.vel, work.force, work.spring_out, work.spring_rate
    in_contact, penetration, depth, normals, radii = (work.in_contact, work.penetration, work.depth, work.normals,
                                                      work.radii)
    placed, touching, led = work.placed, work.touching, work.led
    shape, arm_length, inertia, inverse_inertia = body.shape, body.arm_length, body.inertia, body.inverse_inertia
    mass, jet_arms = body.mass, body.jet_arms
    origin, centre, velocity, attitude, omega, previous = (motion.origin, motion.centre, motion.velocity,
                                                           motion.attitude, motion.omega, motion.previous)
    springs, clearance, integrals = motion.springs, motion.clearance, motion.integrals
    spin, points, surface, contact, jet_force = around.spin, around.points, around.surface, around.contact, \
        around.jet_force
    g_code, poly, field = around.gravity.code, around.gravity.polyhedron, around.gravity.field
    arm, f_total, torque, g, frame, x, rel = (scratch[0], scratch[1], scratch[2], scratch[3], scratch[4],
                                              scratch[5], scratch[7])
    w_old, w_new, new_velocity, led_centre, w_led = scratch[8], scratch[9], scratch[10], scratch[11], scratch[12]
    n_points = shape.shape[0]
    quaternion_to_matrix(attitude, rotation)
    for k in range(3):
        x[k] = origin[k] + centre[k]
    if needs_anchor(g_code, x, field):
        anchor_gravity(x, poly, field)
    # rate relative to the rotating frame, in the body frame: R omega - Omega
    for k in range(3):
        w_old[k] = rotation[k, 0] * omega[0] + rotation[k, 1] * omega[1] + rotation[k, 2] * omega[2]
    w_old[2] -= spin
    # the contact law's led centre velocity and rate relative to the rotating frame, body frame (rel: led omega)
    for k in range(3):
        led_centre[k] = lead(velocity[k], previous[0, k])
        rel[k] = lead(omega[k], previous[1, k])
    for k in range(3):
        w_led[k] = rotation[k, 0] * rel[0] + rotation[k, 1] * rel[1] + rotation[k, 2] * rel[2]
    w_led[2] -= spin
    # broad phase: only the points it cannot rule out are placed and queried; at the end of the step the
    # others' clearance falls by a bound of their travel, (|v| + |w| |r|) dt, the placed ones' by their own
    speed_centre = math.sqrt(velocity[0] ** 2 + velocity[1] ** 2 + velocity[2] ** 2)
    rate_old = math.sqrt(w_old[0] ** 2 + w_old[1] ** 2 + w_old[2] ** 2)
    queried = False
    for i in range(n_points):
        placed[i] = clearance[i] <= 0.0
        if not placed[i]:
            continue
        queried = True
        for k in range(3):
            arm[k] = rotation[k, 0] * shape[i, 0] + rotation[k, 1] * shape[i, 1] + rotation[k, 2] * shape[i, 2]
            pos[i, k] = centre[k] + arm[k]
        vel[i, 0] = velocity[0] + w_old[1] * arm[2] - w_old[2] * arm[1]
        vel[i, 1] = velocity[1] + w_old[2] * arm[0] - w_old[0] * arm[2]
        vel[i, 2] = velocity[2] + w_old[0] * arm[1] - w_old[1] * arm[0]
        led[i, 0] = led_centre[0] + w_led[1] * arm[2] - w_led[2] * arm[1]
        led[i, 1] = led_centre[1] + w_led[2] * arm[0] - w_led[0] * arm[2]
        led[i, 2] = led_centre[2] + w_led[0] * arm[1] - w_led[1] * arm[0]
    # which points press; then their share of the mass; then the forces. With no point placed none presses, and
    # the step reads nothing of the contact scratch but the contacts (none): the forces, springs' rates and
    # penetrations are neither computed nor read, the loops over the points below skip them
    if queried:
        query_contacts(origin, pos, clearance, points, surface, depth, normals, radii)
        for i in range(n_points):
            touching[i] = in_contact[i]  # the last step's contacts: a point not among them may have just touched
            in_contact[i] = 1 if depth[i] > 0.0 else 0
        if contact.share_mass:
            share_mass(mass, in_contact, points)
        force[:, :] = 0.0
        contact_forces(led, springs, points, contact, depth, normals, radii, force, spring_out, spring_rate,
                       in_contact, penetration, dt, touching)
    else:
        in_contact[:] = 0
    if g_code == POLYHEDRON:
        gravity_at(g_code, x, poly, field, g)
    else:  # without handing the polyhedron's arrays over at every step
        cheap_gravity_at(g_code, x, field, g)
    frame_acceleration(spin, x, velocity, frame)
    f_total[:] = 0.0
    torque[:] = 0.0
    for i in range(n_points if queried else 0):
        if not in_contact[i]:
            continue
        for k in range(3):
            f_total[k] += force[i, k]
            arm[k] = pos[i, k] - centre[k]
        torque[0] += arm[1] * force[i, 2] - arm[2] * force[i, 1]
        torque[1] += arm[2] * force[i, 0] - arm[0] * force[i, 2]
        torque[2] += arm[0] * force[i, 1] - arm[1] * force[i, 0]
    for b in range(jet_force.shape[0]):
        for k in range(3):
            f_total[k] += jet_force[b, k]
            arm[k] = rotation[k, 0] * jet_arms[b, 0] + rotation[k, 1] * jet_arms[b, 1] + rotation[k, 2] * jet_arms[b, 2]
        torque[0] += arm[1] * jet_force[b, 2] - arm[2] * jet_force[b, 1]
        torque[1] += arm[2] * jet_force[b, 0] - arm[0] * jet_force[b, 2]
        torque[2] += arm[0] * jet_force[b, 1] - arm[1] * jet_force[b, 0]
    # kick: translation, then Euler's equations in the shape frame (what it starts from kept for the next lead)
    for k in range(3):
        previous[0, k] = velocity[k]
        previous[1, k] = omega[k]
    for k in range(3):
        new_velocity[k] = velocity[k] + dt * (f_total[k] / mass + g[k] + frame[k])
        rel[k] = rotation[0, k] * torque[0] + rotation[1, k] * torque[1] + rotation[2, k] * torque[2]
    l0 = inertia[0, 0] * omega[0] + inertia[0, 1] * omega[1] + inertia[0, 2] * omega[2]
    l1 = inertia[1, 0] * omega[0] + inertia[1, 1] * omega[1] + inertia[1, 2] * omega[2]
    l2 = inertia[2, 0] * omega[0] + inertia[2, 1] * omega[1] + inertia[2, 2] * omega[2]
    rel[0] -= omega[1] * l2 - omega[2] * l1
    rel[1] -= omega[2] * l0 - omega[0] * l2
    rel[2] -= omega[0] * l1 - omega[1] * l0
    for k in range(3):
        omega[k] += dt * (inverse_inertia[k, 0] * rel[0] + inverse_inertia[k, 1] * rel[1]
                          + inverse_inertia[k, 2] * rel[2])
    for k in range(3):
        w_new[k] = rotation[k, 0] * omega[0] + rotation[k, 1] * omega[1] + rotation[k, 2] * omega[2]
    w_new[2] -= spin
    # exact work of the contact forces and jets over the step (mean point velocities)
    contact_work = 0.0
    for i in range(n_points if queried else 0):
        if not in_contact[i]:
            continue
        for k in range(3):
            arm[k] = pos[i, k] - centre[k]
        v0 = new_velocity[0] + w_new[1] * arm[2] - w_new[2] * arm[1]
        v1 = new_velocity[1] + w_new[2] * arm[0] - w_new[0] * arm[2]
        v2 = new_velocity[2] + w_new[0] * arm[1] - w_new[1] * arm[0]
        contact_work += force[i, 0] * (vel[i, 0] + v0) + force[i, 1] * (vel[i, 1] + v1) \
            + force[i, 2] * (vel[i, 2] + v2)
    jet_work = 0.0
    for b in range(jet_force.shape[0]):
        for k in range(3):
            arm[k] = rotation[k, 0] * jet_arms[b, 0] + rotation[k, 1] * jet_arms[b, 1] + rotation[k, 2] * jet_arms[b, 2]
        for k in range(3):
            old_k = velocity[k] + w_old[(k + 1) % 3] * arm[(k + 2) % 3] - w_old[(k + 2) % 3] * arm[(k + 1) % 3]
            new_k = new_velocity[k] + w_new[(k + 1) % 3] * arm[(k + 2) % 3] - w_new[(k + 2) % 3] * arm[(k + 1) % 3]
            jet_work += jet_force[b, k] * (old_k + new_k)
    integrals[1] += 0.5 * dt * contact_work
    integrals[2] += 0.5 * dt * jet_work
    # drift
    for k in range(3):
        velocity[k] = new_velocity[k]
        centre[k] += dt * velocity[k]
        rel[k] = omega[k] - (rotation[2, k] * spin)  # omega - R^T Omega, shape frame
    rotate_quaternion(attitude, rel, dt)
    for i in range(n_points):
        if queried and placed[i]:  # (the loop-invariant test first: without a point placed the loop has no branch)
            speed = math.sqrt(vel[i, 0] ** 2 + vel[i, 1] ** 2 + vel[i, 2] ** 2)
        else:
            speed = speed_centre + rate_old * arm_length[i]
        clearance[i] -= CLEARANCE_SAFETY * speed * dt
    if queried:
        for i in range(n_points):
            for k in range(3):
                springs[i, k] = spring_out[i, k] + dt * spring_rate[i, k]
    else:
        springs[:, :] = 0.0  # what spring_out + dt spring_rate is with no point placed
    if not (math.isfinite(centre[0]) and math.isfinite(omega[0]) and math.isfinite(f_total[0])):
        return NON_FINITE, 0, -1
    if not queried:
        return OK, 0, -1
    deepest = np.argmax(penetration)
    if penetration[deepest] > PENETRATION_LIMIT:
        return TOO_DEEP, 0, deepest
    now = 0
    for i in range(n_points):
        now += in_contact[i]
    return OK, now, -1


@njit(cache=True)
def rigid_kinetic_energy(mass, velocity, inertia, rate):
    """Kinetic energy [J] of the rigid probe: ``rate`` the relative rate in the shape frame [rad/s]."""
    kinetic = 0.5 * mass * (velocity[0] ** 2 + velocity[1] ** 2 + velocity[2] ** 2)
    for k in range(3):
        kinetic += 0.5 * rate[k] * (inertia[k, 0] * rate[0] + inertia[k, 1] * rate[1] + inertia[k, 2] * rate[2])
    return kinetic


@njit(cache=True)
def record_contact_change(events, n_events, now, time, origin, centre, pos, in_contact, kinetic, point):
    """Record a contact start (``now`` > 0) or end at ``time`` [s]; returns the new event count."""
    contact_centroid(origin, pos, in_contact, point)
    if now == 0:
        for k in range(3):
            point[k] = origin[k] + centre[k]
    return record_event(events, n_events, 1.0 if now > 0 else -1.0, time, point, kinetic)


@njit(cache=True)
def rigid_contact_steps(n_steps, dt, time, body, motion, around, work, events, contacts_before):
    """Advance the rigid probe ``n_steps`` kick-drift steps of ``dt`` [s] with contact, in place.

    ``body`` the frozen probe (:class:`RigidBody`: shape, arm lengths, inertia, mass, jet arms), ``motion`` what the
    steps move (:class:`RigidMotion`), ``around`` what acts on it (:class:`Surroundings`: the jets' forces at the
    body's jet arms, the contact forces of every contact point with the flexible model's contact arrays, whose
    ``contact_mass`` :func:`share_mass` rewrites every step, gravity at the centre of mass); the contact forces'
    work is added to ``motion.integrals[1]`` with the mean point velocities of each step, the jets' to
    ``motion.integrals[2]``. ``work`` (:class:`RigidScratch`) has the contact points' scratch, whose ``in_contact``
    (the last step's contacts, which the contact law's onset correction reads) is kept across calls. Returns
    ``(status, steps_done, n_events, contacts_after, where)`` with the codes of
    :mod:`flexland_env.dynamics.steppers.kick_drift`. ``placed`` flags the points placed and queried in a step:
    those whose ``clearance`` is not positive.
    """
    rotation = np.empty((3, 3))
    scratch = np.empty((13, 3))
    point = np.empty(3)
    n_events = 0
    contacts = contacts_before
    for step in range(n_steps):
        status, now, where = rigid_step(dt, body, motion, around, work, rotation, scratch)
        time += dt
        if status != OK:
            return status, step + 1, n_events, contacts, where
        if (now > 0) != (contacts > 0):
            kinetic = rigid_kinetic_energy(body.mass, motion.velocity, body.inertia, scratch[7])
            n_events = record_contact_change(events, n_events, now, time, motion.origin, motion.centre, work.pos,
                                             work.in_contact, kinetic, point)
        contacts = now
        if n_events >= events.shape[0] - 1:
            return EVENTS_FULL, step + 1, n_events, contacts, -1
    return OK, n_steps, n_events, contacts, -1


class RigidHistory(StepHistory):
    """What the rigid rung's contact law keeps of its last step from one ``advance`` call to the next
    (:class:`RigidContact`): ``previous`` (2,3), the centre velocity [m/s] and the absolute angular velocity
    [rad/s] before its kick, the latter in the body frame (the frozen-shape frame of a :class:`RigidProbe` built
    from the state it left); the contacts of its evaluation stay in the stepper's scratch."""

    def __init__(self):
        super().__init__()
        self.previous = np.zeros((2, 3))

    def keep(self, body: RigidProbe, state) -> None:
        """Keep ``body``'s :attr:`RigidProbe.previous` in the body frame, for ``state`` as the steps left it."""
        self.previous[0] = body.previous[0]
        self.previous[1] = rotation_matrix(body.attitude) @ body.previous[1]
        self.stepped(state)


class RigidContact(Stepper):
    """The rigid rung: the whole probe as one rigid body, contact at every chassis point.

    For chassis so stiff that their deformation does not matter to the landing (steel): the
    step is set by the contact springs (``stability.rigid_time_step``), not by the shell. The
    shape is the probe's shape when each ``advance`` starts (the rest shape for a run that is
    rigid from the start). ``history`` (:class:`RigidHistory`) carries the contact law's view of the
    last step across calls, and starts afresh whenever something else has moved the state.
    """

    name = "rigid"

    @classmethod
    def from_scene(cls, model, work) -> "RigidContact":
        """The rigid rung at the scene's fixed contact step (:func:`~flexland_env.dynamics.stability.rigid_time_step`)."""
        stability = rigid_time_step(model.probe, model.scene.contact)
        stepper = cls(model, work, fixed_step(model.scene.integrator, stability,
                                              "the rigid probe's stable contact step"))
        stepper.stability, stepper.fixed_dt = stability, stepper.dt
        return stepper

    def __init__(self, model, work, dt: float):
        self.model, self.work, self.dt = model, work, float(dt)
        self.contacts = 0
        self.steps = 0
        n = model.probe.n_points
        self.points = self.contact_points(model)
        self.scratch = rigid_scratch(n)
        self.history = RigidHistory()

    @staticmethod
    def contact_points(model):
        """The contact arrays (:class:`~flexland_env.dynamics.core.Points`) with a writable ``contact_mass`` (the
        loop shares the body's mass)."""
        points = model.core.points
        return points._replace(contact_mass=points.contact_mass.copy())

    def reset(self) -> None:
        self.contacts = 0
        self.history.forget()

    def advance(self, state, until: float) -> list:
        """Step ``dt`` up to ``until`` [s] (the last step shortened to land on it); returns events."""
        body = RigidProbe(self.model, state, self.work)
        if self.history.continues(state):
            body.previous[:] = self.history.previous
        else:  # no last step: the contacts the state starts with are no onsets, its velocities lead themselves
            self.scratch.in_contact[:] = self.work.in_contact
        n_full = int(math.floor((until - state.time) / self.dt + 1e-9))
        events = self.advance_body(body, n_full, self.dt)
        remainder = until - state.time
        if remainder > 1e-9 * self.dt:
            events += self.advance_body(body, 1, remainder)
        body.hand_back(reset_springs=False)
        self.history.keep(body, state)
        return events

    def advance_body(self, body: RigidProbe, n_steps: int, dt: float) -> list:
        """Advance ``body`` ``n_steps`` steps of ``dt`` [s] in its state; returns events."""
        state, work = body.state, self.work
        kernel_body, motion, around = body.kernel_body(), body.motion(), self.surroundings()
        events = []
        while n_steps > 0:
            status, done, n_events, self.contacts, where = rigid_contact_steps(
                n_steps, dt, state.time, kernel_body, motion, around, self.scratch, work.events, self.contacts)
            self.steps += done
            state.time += done * dt
            events += events_list(work.events, n_events)
            self.check(status, where, dt, state.time)
            n_steps -= done
        return events

    def surroundings(self) -> Surroundings:
        """What acts on the rigid probe (:class:`Surroundings`): the model's and the workspace's."""
        core, work = self.model.core, self.work
        return Surroundings(core.spin, self.points, core.surface, core.contact, work.gravity, work.jet_force)

    def check(self, status: int, where: int, dt: float, time: float) -> None:
        """Raise the :class:`SimulationError` of a failed :func:`rigid_contact_steps` (``status`` NON_FINITE, or
        TOO_DEEP at point ``where``; ``dt`` [s] its step) at ``time`` [s]; nothing for the other codes."""
        if status == NON_FINITE:
            raise SimulationError(time, f"non-finite rigid-probe state (dt = {dt:.3g} s above the "
                                  "contact stability limit, or a force blew up)")
        if status == TOO_DEEP:
            raise SimulationError(time, f"point {where} is {self.scratch.penetration[where]:.3g} m inside "
                                  f"the surface (limit {PENETRATION_LIMIT} m): the contact model has failed")
