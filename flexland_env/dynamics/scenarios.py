"""Small scenes of the integrator tests and benchmarks: a flat drop onto a plane, one free shell mode."""

from __future__ import annotations

import math

import numpy as np

from ..config import load_scene
from .simulator import Simulator
from .stability import shell_modes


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


def free_mode_scene(theta: float, edge: float = 0.15) -> dict:
    """A free, spinless, weightless shell (blocks as steel shell regions, no rigid bodies) far from any surface,
    on the implicit scheme with ``theta``."""
    return {"probe.edge_length": edge, "integrator.fast_flight": False, "integrator.method": "implicit",
            "probe.blocks": "shell", "integrator.theta": theta, "asteroid.gravity.model": "uniform",
            "asteroid.gravity.uniform_acceleration": (0.0, 0.0, 0.0), "asteroid.rotation_period": 1e15,
            "initial.position": [0.0, 0.0, 400.0], "initial.velocity": [0.0, 0.0, 0.0]}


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
