"""Small scenes of the integrator tests and benchmarks: a flat drop onto a plane (of the full model or of the
environment's landers), one free shell mode."""

from __future__ import annotations

import math

import numpy as np

from ..config import ContactParameters, load_scene
from .forces import onset_time
from ..rotations import quaternion_multiply
from .steppers.kernels import lead
from .steppers.landers import Landers
from .simulator import Simulator
from .stability import rigid_time_step, shell_modes

#: a steel rigid probe without gravity over the plane at the site (the landers' flat drop, :func:`lander_flat_drop`).
LANDER_DROP = {"probe.material": "steel", "probe.model": "rigid",
               "asteroid.gravity.uniform_acceleration": [0.0, 0.0, 0.0]}
#: the contact points within this height [m] of the lowest make the touchdown of :func:`lander_flat_drop`.
FOOTPRINT_DEPTH = 1e-3


def flat_drop(base: dict, height: float, speed: float, sideways: float = 0.0) -> dict:
    """Scene overrides (added to ``base``) for the chassis flat over the site's tangent plane.

    The chassis mid-surface starts ``height`` [m] above the plane (its blocks' bottoms protrude
    34.5 mm below it with the default 2 cm chassis), falling at ``speed`` [m/s] along the normal
    and moving ``sideways`` [m/s] along the plane; plane surface, the site's uniform gravity.
    """
    local = {"asteroid.surface.model": "plane", "asteroid.gravity.model": "uniform"}
    plane = Simulator(load_scene(None, {**base, **local, "probe.model": "rigid"})).asteroid.surface
    n, site = plane.normal, plane.point
    axis = np.cross([0.0, 0.0, 1.0], n)
    angle = math.acos(n[2])
    along = np.cross(n, axis) / np.linalg.norm(axis)
    return {**local, "initial.attitude": [math.cos(angle / 2), *(math.sin(angle / 2) * axis / np.linalg.norm(axis))],
            "initial.position": list(site + height * n), "initial.velocity": list(-speed * n + sideways * along)}


def footprint(sim: Simulator) -> np.ndarray:
    """Indices of the contact points of ``sim``'s state within ``FOOTPRINT_DEPTH`` of the lowest along the plane's
    normal (a flat drop's touchdown points: the blocks' bottoms)."""
    height = sim.state.position @ sim.asteroid.surface.normal - sim.probe.contact_offset
    contact = sim.probe.contact_offset >= 0.0
    return np.flatnonzero(contact & (height <= height[contact].min() + FOOTPRINT_DEPTH))


def levelled(sim: Simulator) -> list:
    """The scene's initial attitude turned so that the plane through the footprint
    points (:func:`footprint`, fitted) is parallel to the surface: they then all touch at once. (flat_drop's
    attitude leaves the footprint of the default probe 24 urad off, which spreads its touchdown over 28 um.)"""
    points = sim.state.position[footprint(sim)]
    normal = sim.asteroid.surface.normal
    fitted = np.linalg.svd(points - points.mean(axis=0))[2][2]
    fitted *= np.sign(fitted @ normal)
    axis = np.cross(fitted, normal)
    angle = math.asin(min(1.0, float(np.linalg.norm(axis))))
    turn = [math.cos(angle / 2), *(math.sin(angle / 2) * axis / max(np.linalg.norm(axis), 1e-300))]
    return list(quaternion_multiply(turn, sim.scene.initial.attitude))


def lander_flat_drop(safety: float, restitution: float = 0.3, shift: float | None = None, level: bool = False,
                     speed: float = 0.3, duration: float = 1.0, interval: float = 0.05,
                     overrides: dict | None = None) -> dict:
    """One of the environment's landers (:class:`flexland_env.dynamics.steppers.landers.Landers`) dropped flat onto the plane
    at the site at ``speed`` [m/s] from 10 cm, without gravity (``LANDER_DROP``), its step ``safety`` times its
    stable contact step, advanced in calls of ``interval`` [s] (each call's last step shortened to land on it)
    for ``duration`` [s]; ``overrides`` (dotted scene fields, e.g. ``{"contact.law": "per_point"}``) on top.

    ``shift`` None: the landers' own steps (flight steps shrinking towards the surface, as in the env); a number:
    every step the contact step, the time grid (and the calls) first moved by ``shift`` steps. ``level``: the
    footprint turned parallel to the plane (:func:`levelled`). Returns ``rebound`` (the normal velocity after
    the bounce over ``speed`` times ``restitution``), the events' kinds, ``dt`` [s] and ``fraction``, the step
    over the translational contact period of the footprint (:func:`footprint`) pressed alone.
    """
    base = {**LANDER_DROP, "integrator.safety": safety, "contact.restitution": restitution, **(overrides or {})}
    overrides = {**base, **flat_drop(base, 0.1, speed)}
    sim = Simulator(load_scene(None, overrides))
    if level:
        sim = Simulator(load_scene(None, {**overrides, "initial.attitude": levelled(sim)}))
    touching = footprint(sim)
    omega = rigid_time_step(sim.probe, sim.scene.contact, touching)["omega_translation"]
    landers = Landers(sim.model, 1, **({} if shift is None else {"dt_flight": 0.0}))
    landers.reset(0, sim.scene.initial)
    start = 0.0 if shift is None else shift * landers.dt
    events = landers.advance(start)[0] if start > 0.0 else []
    for k in range(1, int(round(duration / interval)) + 1):
        events += landers.advance(start + k * interval)[0]
        if landers.failure(0) is not None:
            raise landers.failure(0)
    rebound = landers.velocity[0] @ sim.asteroid.surface.normal / (speed * restitution)
    return {"rebound": float(rebound), "events": [e[0] for e in events], "dt": landers.dt,
            "fraction": landers.dt * omega / (2.0 * math.pi)}


def one_point_restitution(restitution: float, step_fraction: float, phase: float) -> float:
    """Rebound speed over impact speed of one mass on the contact law's spring-dashpot (clipped, with
    the damping ratio that gives ``restitution`` exactly in continuous time), stepped by kick-drift
    at ``step_fraction`` of the undamped period, first touching ``phase`` of a step after a step starts.

    Stepped as the rigid probe is (:func:`flexland_env.dynamics.steppers.rigid.rigid_step`): the dashpot sees the
    velocity led by half a step, (3 v - v_previous) / 2, and the force of the first step in contact is weighted
    by 1/2 + s/dt, s the time since the touchdown (:func:`flexland_env.dynamics.forces.onset_time`)."""
    damping = 2.0 * ContactParameters(restitution=restitution).damping_ratio  # omega = m = 1
    dt = step_fraction * 2.0 * math.pi
    depth, speed = -phase * dt, 1.0  # speed into the surface
    previous, touching = speed, False  # the speed before the last kick; in contact at the last step
    while depth > 0.0 or speed > 0.0:
        force = 0.0
        if depth > 0.0:
            led = lead(speed, previous)
            force = min(0.0, -(depth + damping * led))
            if not touching:
                force *= 0.5 + onset_time(depth, led, dt) / dt
        touching = depth > 0.0
        previous = speed
        speed += dt * force
        depth += dt * speed
    return -speed / restitution


def one_point_spread(restitution: float, step_fraction: float) -> np.ndarray:
    """:func:`one_point_restitution` over 40 phases of the touchdown in a step."""
    return np.array([one_point_restitution(restitution, step_fraction, phase)
                     for phase in np.linspace(0.0, 1.0, 41)[:-1]])


def free_mode_scene(theta: float, edge: float = 0.15) -> dict:
    """A free, spinless, weightless shell (blocks as steel shell regions, no rigid bodies) far from any surface,
    on the implicit scheme with ``theta``."""
    return {"probe.edge_length": edge, "integrator.fast_flight": False, "integrator.method": "implicit",
            "probe.blocks": "shell", "integrator.theta": theta, "asteroid.gravity.model": "uniform",
            "asteroid.gravity.uniform_acceleration": (0.0, 0.0, 0.0), "asteroid.rotation_period": 1e15,
            "initial.position": [0.0, 0.0, 400.0], "initial.velocity": [0.0, 0.0, 0.0]}


def modal_coordinates(sim: Simulator, shape: np.ndarray, rest: np.ndarray) -> np.ndarray:
    """(q, q') of the mass-normalised mode ``shape`` (nv,3) in ``sim``'s state, q = sum_i m_i shape_i . (x_i - rest_i)
    [kg^1/2 m], ``rest`` the positions it is measured from."""
    n = len(shape)
    m = sim.probe.point_mass[:n, None]
    q = float((m * shape * (sim.state.position[:n] - rest[:n])).sum())
    v = float((m * shape * sim.state.velocity[:n]).sum())
    return np.array([q, v])


def step_damped_mode(stepper_class, mode: int, zeta: float, omega_h: float, n_steps: int,
                     amplitude: float) -> tuple[Simulator, np.ndarray, np.ndarray]:
    """One mode of the free shell (:func:`free_mode_scene`, the hinge bending: its damping matrix is tau K at rest
    element by element) with one loss time everywhere, chosen so that mode ``mode`` has damping ratio ``zeta`` (the
    modes then decouple), excited to ``amplitude`` [m] at its largest displacement and stepped ``n_steps`` steps of
    ``omega_h / omega`` by ``stepper_class(model, work, h, 1e-12)`` (a damped kick). Returns the simulator and the
    mode's ``(omega q, q')`` before and after (:func:`modal_coordinates`)."""
    sim = Simulator(load_scene(None, {**free_mode_scene(0.5), "integrator.method": "symplectic_euler",
                                      "probe.bending": "hinge"}))
    omega, shapes = shell_modes(sim.probe)
    tau = 2.0 * zeta / omega[mode]
    sim.probe.shell.tri_loss_time[:] = tau
    sim.probe.shell.hinge_loss_time[:] = tau
    shape = shapes[mode]
    rest = sim.state.position.copy()
    sim.state.position[:len(shape)] += shape / np.abs(shape).max() * amplitude
    scale = np.array([omega[mode], 1.0])
    start = modal_coordinates(sim, shape, rest) * scale
    h = omega_h / omega[mode]
    stepper_class(sim.model, sim.work, h, 1e-12).advance(sim.state, n_steps * h)
    return sim, start, modal_coordinates(sim, shape, rest) * scale


def run_free_mode(theta: float, omega_h: float, n_steps: int, damped: bool = False, mode: int = -1,
                  amplitude: float = 1e-4, edge: float = 0.15) -> tuple[Simulator, float, float]:
    """Excite one mode of the free shell (:func:`flexland_env.dynamics.stability.shell_modes`, default the
    highest) to ``amplitude`` [m] at its largest displacement and step it ``n_steps`` implicit steps of
    ``omega_h / omega``.

    Returns the simulator (ledger refreshed at the end), the initial energy [J] (the shell's own
    energy function at the displaced shape) and the mode's omega [rad/s]. Undamped: no Kelvin-Voigt
    damping anywhere (the steel regions' loss time is zeroed too); damped: the materials' own. The
    integrator is stepped alone: the simulator's 2% ledger check would stop a run of a damping
    ``theta > 1/2``, whose numerical dissipation is what is measured here.
    """
    sim = Simulator(load_scene(None, free_mode_scene(theta, edge)))
    if not damped:
        sim.probe.shell.tri_loss_time[:] = 0.0
        sim.probe.shell.hinge_loss_time[:] = 0.0
    omega, shapes = shell_modes(sim.probe)
    sim.state.position += shapes[mode] / np.abs(shapes[mode]).max() * amplitude
    start = sim.probe.shell.energy(sim.state.position)
    sim._refresh()  # the ledger starts from the displaced shell
    sim.initial_energy = sim.ledger().mechanical
    sim.integrator.dt = sim.integrator.contact_dt = omega_h / omega[mode]
    sim.integrator.advance(sim.state, n_steps * sim.integrator.dt)
    sim._refresh()
    return sim, start, float(omega[mode])
