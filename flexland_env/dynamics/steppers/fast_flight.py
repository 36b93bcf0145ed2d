"""The fast path in flight: while no point is near the surface, move the probe as a rigid body.

In flight only gravity, the frame terms and the jets act from outside; the full model then
spends its time on the shell's elastic vibration at the explicit step (tens of microseconds).
The fast path freezes the probe's current shape and advances its centre of mass and attitude
with steps of ``FLIGHT_STEP`` (kick-drift; the attitude by the exact exponential of its
relative rate), then hands the probe back to the full model, rigidly moved, before any point
can reach the surface.

When: the path starts when the vibration kinetic energy is below ``VIBRATION_LIMIT`` of the
probe's kinetic energy (so it never removes more than that) and every contact point is clear of
the surface by more than it can travel in ``HAND_BACK_STEPS`` flight steps (twice its speed
bound, as the broad phase counts it) plus ``GAP_MARGIN`` plus the swing its vibration energy
could give it (:func:`vibration_amplitude`: the frozen chassis does not swing, the real one
would); it hands back as soon as a point's gap falls to that (the swing then of the elastic
energy it keeps frozen). The gaps are the surface model's radial gaps of the points themselves,
so the terrain under the probe needs no margin.

Ring-down (``integrator.ring_down``): after a lift-off into a long hop, the silicone chassis'
slowest modes ring down over tens of seconds (Kelvin-Voigt damping is weak at low frequency),
and the full model would have to follow them before the fast path may start. When the hop is
ballistically predicted to last ``RING_DOWN_FACTOR`` times the slowest mode's ring-down time
(:func:`ring_down_time`) and no point can swing into the surface (each contact point of the rest
shape, in the pose the ring-down gives it, clear of the surface by the hand-back gap plus
sqrt(2 E c_i), E the vibration energy and c_i the point's free-free compliance:
:mod:`flexland_env.dynamics.compliance`), the vibration is let die at once: the probe is put in
its rest shape, best fitted to its current pose, with the same centre of mass, velocity and
angular momentum. Internal forces move neither the centre of mass nor the angular momentum, so
the flight is the one the damped chassis would fly; what changes is when the vibration energy
leaves (all at once instead of over the hop).

Between calls: a flight that reaches the call's end on the path is kept (:class:`Flight`) with its frozen probe and broad-phase clearances, its state written for every
reader; the next call goes on with it while the state and the jets are exactly what it left,
and the sample's right-hand side is only what a sample reads: the energies, the elastic ones the
frozen shape's, no contact, and the sample's reads of the state (:meth:`Flight.refresh`, :func:`frozen_rhs`,
:func:`flexland_env.dynamics.sample.sample_reads`), all in the flight's one compiled call (:func:`flight_steps`,
its fixed arrays held in one :class:`FlightArrays`).

What the fast path changes, and how the ledger shows it: the kinetic energy of the probe's
motion relative to its rigid motion (its vibration) is removed when the path starts, the elastic
energy stays frozen (or, on a ring-down, goes with the vibration); everything removed is
reported as ``flight_freeze`` [J] in the ledger. Gravity acts at the centre of mass (the
gravity-gradient torque on a 2 m probe is neglected); its error against the full model is
measured like any other rung (``docs/DYNAMICS.md``).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import literal_unroll, njit, types
from numba.experimental import structref

from ...asteroid.fields import add_gravity_forces, anchor_gravity, gravity_at, needs_anchor
from ...rotations import quaternion_from_matrix, quaternion_multiply, quaternion_to_matrix, rotation_matrix
from ..forces import kinetic_and_centrifugal, place_bound_points
from ..ledger import mechanical_energy
from ..sample import sample_reads
from .base import CLEARANCE_SAFETY, NON_FINITE, TOO_DEEP, Stepper
from .rigid import RigidBody, RigidContact, RigidMotion, RigidProbe, Surroundings, rigid_contact_steps, write_rigid

#: the rigid step [s] in flight.
FLIGHT_STEP = 0.02
#: the full model takes over when a point could reach the surface within this many flight steps.
HAND_BACK_STEPS = 2
#: extra gap [m] kept from the surface by every contact point on the fast path.
GAP_MARGIN = 0.01
#: the fast path starts only when the vibration kinetic energy is below this fraction of the kinetic energy.
VIBRATION_LIMIT = 1e-3
#: a ring-down needs a hop predicted to last this many ring-down times (the vibration energy left
#: after the hop is then below exp(-2 x 5) of what it was, had it been followed).
RING_DOWN_FACTOR = 5.0
#: lambda^2 of the lowest mode of a thin free circular plate (two nodal diameters, no nodal circle):
#: omega = lambda^2 / R^2 sqrt(D / (rho h)) (A. W. Leissa, Vibration of Plates, NASA SP-160, 1969, ch. 2).
FREE_DISK_LAMBDA2 = 5.253


def point_gaps(model, origin, positions) -> np.ndarray:
    """Radial gaps [m] of the scene ``model``'s contact points at ``positions`` (np,3) relative to ``origin``
    (inf for the points that make no contact)."""
    offset = model.probe.contact_offset
    gaps = np.full(len(positions), np.inf)
    touching = offset >= 0.0
    query = model.asteroid.surface.query(origin + positions[touching])
    gaps[touching] = -(query.depth + offset[touching])
    return gaps


@njit(cache=True)
def travel_bound(velocity, omega, attitude, spin, radius):
    """:func:`step_travel` [m] of a rigid probe: centre-of-mass ``velocity`` (3,) [m/s], absolute angular
    velocity ``omega`` (3,) [rad/s, shape frame], ``attitude`` (4,), frame ``spin`` [rad/s], ``radius`` [m]."""
    rotation = np.empty((3, 3))
    quaternion_to_matrix(attitude, rotation)
    rate = omega - spin * rotation[2]  # omega - R^T Omega
    reach = math.sqrt(np.dot(velocity, velocity)) + math.sqrt(np.dot(rate, rate)) * radius
    return CLEARANCE_SAFETY * reach * FLIGHT_STEP


def step_travel(flight: RigidProbe, spin: float) -> float:
    """How far [m] a point may get towards the surface in one flight step, as the broad phase counts it
    (``CLEARANCE_SAFETY`` times its speed bound |v| + |w| r)."""
    return travel_bound(flight.velocity, flight.omega, flight.attitude, spin, flight.radius)


@njit(cache=True)
def travel_gap(travel: float, swing: float = 0.0) -> float:
    """The hand-back gap [m] of a probe whose points may travel ``travel`` [m] in one flight step
    (:func:`step_travel`), with ``swing`` [m]: :func:`hand_back_gap`."""
    return HAND_BACK_STEPS * travel + GAP_MARGIN + swing


def hand_back_gap(flight: RigidProbe, spin: float, swing: float = 0.0) -> float:
    """The gap [m] below which a point may reach the surface within ``HAND_BACK_STEPS`` flight steps, or
    within ``swing`` [m] of it (:func:`vibration_amplitude`)."""
    return travel_gap(step_travel(flight, spin), swing)


def lowest_frequency(model) -> float:
    """A low estimate [rad/s] of the chassis' lowest elastic mode: the free thin disk's, with the whole
    probe's mass spread over it (the blocks' mass lowers it; their stiffening, left out, would raise it)."""
    material, probe = model.probe.material, model.probe
    thickness = model.scene.probe.thickness
    radius = float(np.max(np.hypot(probe.rest_position[:, 0], probe.rest_position[:, 1])))
    rigidity = material.young_modulus * thickness ** 3 / (12.0 * (1.0 - material.poisson_ratio ** 2))
    areal_mass = probe.total_mass / (math.pi * radius ** 2)
    return FREE_DISK_LAMBDA2 / radius ** 2 * math.sqrt(rigidity / areal_mass)


def ring_down_time(model) -> float:
    """The e-folding time [s] of the slowest vibration's amplitude under Kelvin-Voigt damping, 2 / (omega^2 tau)
    (modal damping 2 zeta omega = tau omega^2, tau the chassis' loss time; inf for an elastic chassis)."""
    loss_time = model.probe.material.loss_time
    if loss_time <= 0.0:
        return math.inf
    return 2.0 / (lowest_frequency(model) ** 2 * loss_time)


def vibration_amplitude(model, energy: float) -> float:
    """A bound [m] of how far a point swings from the rigid pose with vibration ``energy`` [J] in the lowest
    mode: 2 sqrt(2 E / (m omega^2)), m the chassis' own mass, the 2 the rim's share of a plate mode."""
    chassis = float(model.probe.point_mass[model.probe.point_block < 0].sum())
    return 2.0 * math.sqrt(2.0 * max(energy, 0.0) / (chassis * lowest_frequency(model) ** 2))


def ballistic_flight_time(flight: RigidProbe) -> float:
    """Predicted time [s] to come back down: 2 v_n / g_n along the surface normal below the centre of mass, g the
    scene's own gravity rung plus the centrifugal acceleration there (0 when moving towards the surface, inf when
    nothing pulls it back)."""
    model = flight.model
    centre = flight.state.origin + flight.centre
    normal = model.asteroid.surface.query(centre).normal[0]
    rising = float(flight.velocity @ normal)
    if rising <= 0.0:
        return 0.0
    g_code, poly, field = flight.work.gravity
    pull = np.empty(3)
    gravity_at(g_code, centre, poly, field, pull)
    pull[:2] += model.spin_rate ** 2 * centre[:2]
    down = -float(pull @ normal)
    return 2.0 * rising / down if down > 0.0 else math.inf


def ring_down(flight: RigidProbe) -> bool:
    """Let the vibration die at once when the coming hop allows it (module docstring); True when done.

    The swing guard: with vibration energy E (the kinetic energy relative to the rigid motion plus the
    elastic energy), no contact point of the rest shape in the pose the ring-down would give it may come
    within ``hand_back_gap`` plus sqrt(2 E c_i) of the surface, c_i the point's free-free compliance
    (:mod:`flexland_env.dynamics.compliance`: as far as E can move it from that pose, however the
    vibration's modes combine).
    """
    model, work = flight.model, flight.work
    if work.in_contact.any() or np.any(work.jet_force != 0.0):  # thrust holds the chassis bent
        return False
    kinetic, membrane, bending = work.energies[:3].tolist()
    if flight.removed <= VIBRATION_LIMIT * kinetic:  # still enough for the plain fast path
        return False
    vibration = flight.removed + membrane + bending
    if ballistic_flight_time(flight) < RING_DOWN_FACTOR * ring_down_time(model):
        return False
    turn, rest_centre = rest_fit(flight)
    pose = flight.centre + (model.probe.rest_position - rest_centre) @ turn.T
    swing = np.sqrt(2.0 * vibration * model.point_compliance)
    if np.min(point_gaps(model, flight.state.origin, pose) - swing) <= hand_back_gap(flight, model.spin_rate):
        return False
    relax(flight)
    return True


def rest_fit(flight: RigidProbe) -> tuple[np.ndarray, np.ndarray]:
    """The rest shape's best (mass-weighted) fit to the probe's current pose: ``(turn, rest_centre)``, the
    rotation (3,3) from the probe frame to the body frame and the rest shape's centre of mass [m, probe
    frame], so that ``flight.centre + (rest - rest_centre) @ turn.T`` places the rest positions."""
    probe, s = flight.model.probe, flight.state
    free = probe.point_block < 0
    weights = np.concatenate([probe.point_mass[free], probe.block_mass])
    rest = np.concatenate([probe.rest_position[free], probe.block_rest_centre])
    now = np.concatenate([s.position[free], s.block_centre]) - flight.centre
    rest_centre = weights @ rest / weights.sum()
    u, _, vt = np.linalg.svd((weights[:, None] * (rest - rest_centre)).T @ now)  # Kabsch: rest -> now
    return vt.T @ np.diag([1.0, 1.0, np.sign(np.linalg.det(vt.T @ u.T))]) @ u.T, rest_centre


def relax(flight: RigidProbe) -> None:
    """Put the probe in its rest shape, best fitted (mass-weighted) to its current pose (:func:`rest_fit`),
    with the same centre of mass, velocity and angular momentum; the mechanical energy this removes goes
    to ``flight_freeze``."""
    model, s, work = flight.model, flight.state, flight.work
    probe = model.probe
    before = mechanical_energy(work.energies)
    turn, rest_centre = rest_fit(flight)
    spin = np.array([0.0, 0.0, model.spin_rate])
    momentum = flight.inertia @ (flight.omega - spin)  # relative angular momentum, body frame
    s.position[:] = flight.centre + (probe.rest_position - rest_centre) @ turn.T
    s.block_centre[:] = flight.centre + (probe.block_rest_centre - rest_centre) @ turn.T
    attitude = quaternion_from_matrix(turn)
    for b in range(probe.n_blocks):
        s.block_attitude[b] = quaternion_multiply(attitude, probe.block_rest_attitude[b])
        s.block_rate[b] = rotation_matrix(s.block_attitude[b]).T @ spin
    s.velocity[:] = flight.velocity
    s.block_velocity[:] = flight.velocity
    relaxed = RigidProbe(model, s, work)  # the rest shape's inertia
    relaxed.omega = relaxed.inverse_inertia @ momentum + spin
    relaxed.hand_back()
    model.refresh(s, work)
    s.flight_freeze += before - mechanical_energy(work.energies)


#: what :func:`flight_steps` returns besides the failures of :func:`rigid_contact_steps`: at ``until`` on the
#: path (the probe written), a point's bound fell to the hand-back gap, or (nothing done) the state is not the one
#: the flight kept.
REACHED, BOUND_LOW, NOT_KEPT = 100, 101, 102


class FlightScene(NamedTuple):
    """What the flight's steps and :func:`frozen_rhs` take of the model and the workspace: the frame's ``spin``
    [rad/s], the ``blocks`` (:class:`~flexland_env.dynamics.core.Blocks`), the workspace's ``gravity``, the
    ``surface``, the ``contact`` law and the jets' forces ``jet_force`` (B,3) [N]."""

    spin: float
    blocks: tuple
    gravity: tuple
    surface: tuple
    contact: tuple
    jet_force: np.ndarray


@njit(cache=True)
def frozen_rhs(origin, centre, position, velocity, block_centre, block_velocity, block_attitude, block_rate, points,
               scene, sample):
    """What a sample reads of the right-hand side at a state of the frozen probe on the path (:meth:`Flight.refresh`),
    in place: the numbers :func:`evaluate` gives there without the shell and with no point queried, bit for bit.

    The state's arrays as in :func:`evaluate` (``centre`` (3,) the frozen probe's centre of mass [m, relative to
    ``origin``], where the anchored gravity is re-anchored when it must be); ``points`` :func:`evaluate`'s (only the
    masses, blocks and offsets are read); ``scene`` = (spin [rad/s], blocks (mass, inertia), gravity, surface,
    contact, jet forces) as :class:`Flight` holds them; ``sample`` = (elastic (2,) [J] the frozen shape's membrane
    and bending energies, then the workspace's energies, in_contact, penetration, force and rotations, then the
    simulator's ``read_args`` but the surface: mass shares, rim, reads, rim ends). The bound
    points are placed from their blocks (positions, velocities, ``rotations``) and the six energies [J] written
    as :func:`evaluate` sums them, with its kernels: kinetic and centrifugal (:func:`kinetic_and_centrifugal`), the
    frozen elastic energies, gravitational (every point, through :func:`add_gravity_forces`, which leaves m g in
    ``force``), contact springs (0); no point is in contact. Then what a sample reads there (:func:`sample_reads`).
    The accelerations, spring rates and powers, which no sample reads, are not computed.
    """
    spin, block_mass, block_inertia = scene.spin, scene.blocks.mass, scene.blocks.inertia
    g_code, poly, field = scene.gravity.code, scene.gravity.polyhedron, scene.gravity.field
    elastic, energies, in_contact, penetration, force, rotations, shares, rim, reads, rim_ends = sample
    mass, block_of, offset = points.mass, points.block, points.offset
    x = np.empty(3)  # a point's position [m], body frame
    for k in range(3):
        x[k] = origin[k] + centre[k]
    if needs_anchor(g_code, x, field):
        anchor_gravity(x, poly, field)
    place_bound_points(position, velocity, block_of, offset, block_centre, block_velocity, block_attitude, block_rate,
                       spin, rotations)
    force[:, :] = 0.0
    potential = add_gravity_forces(g_code, origin, position, mass, poly, field, force)
    kinetic, centrifugal = kinetic_and_centrifugal(origin, position, velocity, mass, block_of, block_centre,
                                                   block_velocity, block_rate, block_mass, block_inertia, rotations,
                                                   spin)
    in_contact[:] = 0
    penetration[:] = 0.0
    energies[0] = kinetic
    energies[1] = elastic[0]
    energies[2] = elastic[1]
    energies[3] = potential
    energies[4] = centrifugal
    energies[5] = 0.0
    sample_reads(origin, position, velocity, block_centre, block_velocity, in_contact, shares, rim, scene.surface,
                 reads, rim_ends)


@structref.register
class FlightArraysType(types.StructRef):
    """The numba type of :class:`FlightArrays`."""

    def preprocess_fields(self, fields):
        return tuple((name, types.unliteral(typ)) for name, typ in fields)


class FlightArrays(structref.StructRefProxy):
    """What a kept flight hands :func:`flight_steps` at every call and that stays the same while it is kept,
    in one object (a call's arguments are unboxed one array at a time: these would cost it some 6 us):

    ``body`` = (centre (3,) [m, relative to the origin], velocity (3,) [m/s], attitude (4,), omega (3,) [rad/s,
    shape frame], previous (2,3) the velocity and omega before the last kick (:attr:`RigidProbe.previous`), shape
    (np,3) [m] about the centre of mass and its arm_length (np,) [m], blocks (B,3) [m] about
    the centre of mass, block_attitude0 (B,4), inertia and
    its inverse (3,3) [kg m^2, shape frame], mass [kg], radius [m] (:func:`travel_bound`), jet_arms (B,3) [m],
    swing [m]) the frozen probe (:class:`RigidProbe`, updated in place); ``stepper`` = (points, scratch, events,
    clearance) the rigid loop's contact arrays and work arrays (:class:`RigidContact`), the simulator's event
    buffer and broad-phase clearances [m]; ``scene`` and ``sample`` as :func:`frozen_rhs` takes them; ``kept``
    the copy of the watched arrays (:func:`keep_or_match_state`). Built by :func:`flight_arrays`.
    """


structref.define_proxy(FlightArrays, FlightArraysType, ["body", "stepper", "scene", "sample", "kept"])


@njit(cache=True)
def flight_arrays(body, stepper, scene, sample, kept):
    """A :class:`FlightArrays` of these tuples and ``kept`` (built in a cached compiled call: the proxy's own
    constructor is compiled afresh in every process)."""
    return FlightArrays(body, stepper, scene, sample, kept)


@njit(cache=True)
def flight_steps(until, time, arrays, origin, position, point_velocity, block_centre, block_velocity, block_attitude,
                 block_rate, springs, integrals, contacts, check):
    """The flight's rigid steps from ``time`` towards ``until`` [s] (:meth:`Flight.advance`), in place.

    ``arrays`` the flight's :class:`FlightArrays`; the state's origin and integrated arrays; ``contacts`` the
    points in contact before. With ``check``, first ``NOT_KEPT`` (nothing done) unless the state's watched
    arrays are the copy in ``kept`` (:func:`keep_or_match_state`). Steps of ``FLIGHT_STEP`` (the last one
    shortened to land on ``until``), as many at a time as cannot take any point's broad-phase bound below the
    hand-back gap with the flight's ``swing`` [m] (half of them: the speed may grow), through
    :func:`rigid_contact_steps` (the body's and stepper's arrays, ``contacts`` its ``contacts_before``; the
    spin, gravity, surface, contact and jet forces those in ``scene``); the body's ``radius`` [m] the frozen
    shape's reach (:func:`travel_bound`). At ``until`` the rigidly moved probe is written into the state's
    arrays (:func:`write_rigid`, the springs reset), the right-hand side a sample reads refreshed there
    (:func:`frozen_rhs` with the stepper's ``points``, ``scene``, ``sample``) and the state's watched arrays
    copied into ``kept``. Returns ``(status, steps, time, threshold, contacts, where, dt)``: ``REACHED``,
    ``BOUND_LOW`` when a bound fell to the hand-back gap ``threshold`` [m] (nothing written), or the failure
    of :func:`rigid_contact_steps` at point ``where`` with step ``dt`` [s]; ``steps`` done and the new
    ``time`` [s].
    """
    centre, velocity, attitude, omega, previous, shape, arm_length, blocks, block_attitude0, inertia, \
        inverse_inertia, mass, radius, jet_arms, swing = arrays.body
    points, work, events, clearance = arrays.stepper
    scene, sample, kept = arrays.scene, arrays.sample, arrays.kept
    spin, jet_force = scene.spin, scene.jet_force
    rigid = RigidBody(shape, arm_length, inertia, inverse_inertia, mass, jet_arms, radius)
    motion = RigidMotion(origin, centre, velocity, attitude, omega, previous, springs, clearance, integrals)
    around = Surroundings(spin, points, scene.surface, scene.contact, scene.gravity, jet_force)
    if check and not keep_or_match_state(kept, False, origin, position, point_velocity, block_centre, block_velocity,
                                         block_attitude, block_rate, springs, integrals, jet_force):
        return NOT_KEPT, 0, time, 0.0, contacts, -1, FLIGHT_STEP
    travel, lowest = travel_bound(velocity, omega, attitude, spin, radius), clearance.min()
    done_total, threshold = 0, 0.0
    while time < until - 1e-12:
        room = 0.5 * (lowest - travel_gap(travel, swing))
        steps = max(1, int(min(room / travel, 1e9))) if travel > 0.0 else 10 ** 9
        steps = min(steps, int((until - time) / FLIGHT_STEP))  # whole steps only: never past until
        n, dt = (steps, FLIGHT_STEP) if steps > 0 else (1, until - time)
        while n > 0:
            status, done, _, contacts, where = rigid_contact_steps(n, dt, time, rigid, motion, around, work, events,
                                                                   contacts)
            done_total += done
            time += done * dt
            if status == NON_FINITE or status == TOO_DEEP:
                return status, done_total, time, threshold, contacts, where, dt
            n -= done
        travel, lowest = travel_bound(velocity, omega, attitude, spin, radius), clearance.min()
        threshold = travel_gap(travel, swing)
        if lowest <= threshold:
            return BOUND_LOW, done_total, time, threshold, contacts, -1, FLIGHT_STEP
    write_rigid(centre, velocity, attitude, omega, shape, blocks, block_attitude0, spin, position, point_velocity,
                block_centre, block_velocity, block_attitude, block_rate)
    springs[:] = 0.0
    frozen_rhs(origin, centre, position, point_velocity, block_centre, block_velocity, block_attitude, block_rate,
               points, scene, sample)
    keep_or_match_state(kept, True, origin, position, point_velocity, block_centre, block_velocity, block_attitude,
                        block_rate, springs, integrals, jet_force)
    return REACHED, done_total, time, threshold, contacts, -1, FLIGHT_STEP


@njit(cache=True)
def keep_or_match(kept, arrays, copy):
    """Copy the elements of the ``arrays`` (a tuple of float arrays) one after the other into ``kept`` (1-D)
    when ``copy``, else compare them with it: True when every element equals its copy (as
    ``np.array_equal``: a NaN never does) and the sizes add up to ``kept``'s."""
    start = 0
    for a in literal_unroll(arrays):
        flat = a.ravel()
        n = flat.shape[0]
        if start + n > kept.shape[0]:
            return False
        part = kept[start:start + n]
        if copy:
            for i in range(n):  # a loop: numba's slice assignment costs a fifth more
                part[i] = flat[i]
        else:
            same = True  # without an early exit, which would keep the loop from vectorising
            for i in range(n):
                same &= part[i] == flat[i]
            if not same:
                return False
        start += n
    return start == kept.shape[0]


@njit(cache=True)
def keep_or_match_state(kept, copy, origin, position, velocity, block_centre, block_velocity, block_attitude,
                        block_rate, spring, integrals, jet_force):
    """:func:`keep_or_match` of the arrays a kept flight watches, in this order (:meth:`Flight.watched`): the
    state's origin and integrated arrays (those of :class:`State`), and the jets (B,3) [N]."""
    return keep_or_match(kept, (origin, position, velocity, block_centre, block_velocity, block_attitude, block_rate,
                                spring, integrals, jet_force), copy)


class Flight:
    """A flight on the fast path, kept from one :meth:`FastFlight.advance` call to the next.

    At the end of every call on the path the rigidly moved probe is written into the state (so every reader sees
    it) and a copy of it is kept; the next call goes on with the same frozen probe, its broad-phase clearances and
    its swing only while the state, the jets and the state object are exactly what the flight left
    (:meth:`current`), else the path starts afresh from the state (:func:`start_flight`). A call's steps,
    hand-back checks, write, the right-hand side a sample reads (:meth:`refresh`) and the copy of the state run in
    one compiled call (:func:`flight_steps`).
    """

    def __init__(self, body: RigidProbe, swing: float):
        self.body = body
        model, work = body.model, body.work
        self.work = work
        self.stepper = RigidContact(model, work, FLIGHT_STEP)  # the rigid rung's loop; no point is near the surface
        core = model.core
        self.elastic = work.energies[1:3].copy()  # membrane, bending of the frozen shape [J]
        # the steps' and frozen_rhs' scene, and what frozen_rhs writes of the workspace
        self.scene = FlightScene(core.spin, core.blocks, work.gravity, core.surface, core.contact, work.jet_force)
        self.sample = (self.elastic, work.energies, work.in_contact, work.penetration, work.force, work.rotations,
                       model.mass_shares, model.rim_edges, work.reads, work.rim_ends)
        # the outputs no sample reads are not computed on the path: NaN until the full model evaluates again
        for unread in (work.acc, work.bacc, work.balpha, work.spring_out, work.spring_rate, work.powers,
                       work.nonconservative):
            unread.fill(np.nan)
        self.written = None  # (state object, time) at the last refresh, None until then
        self.kept = np.empty(sum(a.size for a in self.watched(body.state)))  # the copy of the watched arrays then
        self.arrays = flight_arrays(
            (body.centre, body.velocity, body.attitude, body.omega, body.previous, body.points, body.arm_length,
             body.blocks,
             body.block_attitude0, body.inertia, body.inverse_inertia, body.mass, body.radius, body.jet_arms(), swing),
            (self.stepper.points, self.stepper.scratch, work.events, work.clearance), self.scene, self.sample,
            self.kept)

    def advance(self, s, until: float) -> bool | None:
        """Fly the state ``s`` towards ``until`` [s]; True when it got there on the path (the state written, its
        right-hand side refreshed and kept), False when a point came within the hand-back gap (the probe handed
        back to the full model at that time), None (nothing done) when the flight was kept and is not
        :meth:`current` (the state compared in the compiled call)."""
        flight, stepper = self.body, self.stepper
        clearance = self.work.clearance
        check = self.written is not None
        if check and not self.written_now(s):
            return None
        while True:
            status, done, s.time, threshold, stepper.contacts, where, dt = flight_steps(
                until, s.time, self.arrays, s.origin, s.position, s.velocity, s.block_centre, s.block_velocity,
                s.block_attitude, s.block_rate, s.spring, s.integrals, stepper.contacts, check)
            if status == NOT_KEPT:
                return None
            check = False  # the steps went on from the kept state
            stepper.steps += done
            stepper.check(status, where, dt, s.time)
            if status == REACHED:  # and refreshed, and the watched arrays kept
                self.written = (s, s.time)
                return True
            # a bound ran low: look again at where the points are
            shape = flight.points @ rotation_matrix(flight.attitude).T
            clearance[:] = point_gaps(flight.model, s.origin + flight.centre, shape)
            if clearance.min() <= threshold:
                flight.hand_back()
                return False

    def watched(self, s) -> tuple:
        """The arrays :meth:`current` watches, in :func:`keep_or_match_state`'s order: the state's origin and
        integrated arrays, and the jets."""
        return (s.origin, *[getattr(s, name) for name in s._VECTOR_FIELDS], self.work.jet_force)

    def written_now(self, s) -> bool:
        """True while ``s`` is the state object of the last refresh, at its time."""
        return self.written is not None and self.written[0] is s and self.written[1] == s.time

    def current(self, s) -> bool:
        """True while the state ``s``, the jets and the state object are what the last refresh left."""
        return self.written_now(s) and keep_or_match_state(self.kept, False, *self.watched(s))

    def refresh(self, s) -> None:
        """What a sample reads of the right-hand side at the written state ``s`` (:func:`frozen_rhs`: the
        energies, the elastic ones the frozen shape's, no contact: none is near the surface on the path, and the
        sample's reads).
        :meth:`advance` computes it when it reaches its ``until`` (in the same compiled call); here it is computed
        again only when the state object or its time changed since."""
        if self.written_now(s):
            return
        frozen_rhs(s.origin, self.body.centre, s.position, s.velocity, s.block_centre, s.block_velocity,
                   s.block_attitude, s.block_rate, self.stepper.points, self.scene, self.sample)
        self.keep(s)

    def keep(self, s) -> None:
        """Take the copy of the refreshed state ``s`` that :meth:`current` compares with."""
        keep_or_match_state(self.kept, True, *self.watched(s))
        self.written = (s, s.time)


def start_flight(model, state, work, ring_down_allowed: bool) -> Flight | None:
    """A new flight from ``state`` (``work`` refreshed at it), or None when the probe is in contact, vibrates too
    much or a point is too close to the surface (after a ring-down, when ``ring_down_allowed``)."""
    if work.in_contact.any():
        return None
    flight = RigidProbe(model, state, work)
    if ring_down_allowed and ring_down(flight):
        flight = RigidProbe(model, state, work)
    kinetic, membrane, bending = work.energies[:3].tolist()
    if kinetic > 0 and flight.removed > VIBRATION_LIMIT * kinetic:
        return None
    spin = model.spin_rate
    # the frozen chassis does not swing, the real one would: no point may come within the swing of its
    # vibration energy of the surface (on the path, of the elastic energy it keeps frozen)
    elastic = membrane + bending
    gaps = point_gaps(model, state.origin, state.position)
    if gaps.min() <= hand_back_gap(flight, spin, vibration_amplitude(model, flight.removed + elastic)):
        return None
    state.flight_freeze += flight.removed
    work.clearance[:] = gaps  # the broad phase's bounds start from the true gaps
    return Flight(flight, vibration_amplitude(model, elastic))


class FastFlight(Stepper):
    """The fast path (module docstring) as a stepper: ``advance(state, until)`` flies the state towards ``until``
    while it may, and leaves it where the full model must go on (``state.time`` may then be short of ``until``).

    ``kept`` is the :class:`Flight` kept when the last call reached its ``until`` on the path (None off it): the
    next call goes on with it, and :meth:`refresh` then stands for the full right-hand side. ``ring_down``: let the
    vibration die at once before a long hop (``integrator.ring_down``). ``time`` counts the simulated seconds
    spent on the path [s].
    """

    name = "fast_flight"

    @classmethod
    def from_scene(cls, model, work) -> "FastFlight":
        """The fast path with the scene's ``integrator.ring_down``."""
        return cls(model, work, model.scene.integrator.ring_down)

    def __init__(self, model, work, ring_down: bool = True):
        self.model, self.work, self.ring_down = model, work, bool(ring_down)
        self.kept: Flight | None = None
        self.time = 0.0

    @property
    def steps(self) -> int:
        """The flight steps of the kept flight (0 off the path)."""
        return 0 if self.kept is None else self.kept.stepper.steps

    def reset(self) -> None:
        self.kept = None
        self.time = 0.0

    def advance(self, state, until: float) -> list:
        """Go on with the kept flight while it is :meth:`Flight.current` (:meth:`Flight.advance` finds out); else
        (or with none kept) start one, which does nothing when the probe vibrates too much or a point is too close
        to the surface. No contact happens on the path: no events."""
        before = state.time
        flight, self.kept = self.kept, None
        reached = None if flight is None else flight.advance(state, until)
        if reached is None:  # none kept, or kept for a state that has changed since
            if flight is not None:
                self.work.clearance[:] = 0.0  # its bounds were for the state it left
            flight = start_flight(self.model, state, self.work, self.ring_down)
            reached = flight is not None and flight.advance(state, until)
        if reached:
            self.kept = flight
        self.time += state.time - before
        return []

    def refresh(self, state) -> None:
        """What a sample reads at ``state`` on the path (:meth:`Flight.refresh`); only while a flight is kept."""
        self.kept.refresh(state)
