"""One time step of the landing dynamics: microseconds for the right-hand side and the kick-drift step.

Builds the scene (default: the built-in default scene), advances it ``--settle`` seconds, then
times ``evaluate`` (all forces, energies and powers) in a compiled loop and the integrator's
kick-drift steps, alternating within each repeat; medians over ``--repeats``. ``--bending`` and ``--midedge``
pick the bending model; the Koiter directors' Newton iterations per evaluation are counted over the runs
(``evaluate``'s repeated calls at one state find them converged: the kick-drift steps are the figure to read). The probe is in
flight at the default settle time, so contact queries are skipped by the broad phase.
"""

from __future__ import annotations

import argparse
import statistics
import time

from numba import njit

from flexland_env.config import load_scene
from flexland_env.dynamics import Simulator
from flexland_env.dynamics.forces import evaluate


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--config", help="scene YAML (default: the built-in default scene)")
    parser.add_argument("--settle", type=float, default=0.05, help="seconds simulated before timing")
    parser.add_argument("--steps", type=int, default=2000, help="steps per timed repeat (default 2000)")
    parser.add_argument("--repeats", type=int, default=5, help="timed repeats, median reported (default 5)")
    parser.add_argument("--bending", choices=("koiter", "hinge"), help="probe.bending (default: the scene's)")
    parser.add_argument("--midedge", choices=("director", "average"), help="probe.midedge (default: the scene's)")


@njit(cache=True)
def _evaluate_repeatedly(n, args):
    for _ in range(n):
        evaluate(*args)


def run(args: argparse.Namespace) -> dict:
    overrides = {"integrator.fast_flight": False}
    overrides.update({f"probe.{name}": getattr(args, name) for name in ("bending", "midedge")
                      if getattr(args, name, None) is not None})
    sim = Simulator(load_scene(args.config, overrides))
    sim.advance(args.settle)
    s, c, w = sim.state, sim.core, sim.work
    velocity = s.velocity.copy()
    arrays = s.arrays()._replace(position=s.position.copy(), velocity=velocity)
    rhs_args = (arrays, w.clearance.copy(), c, w.gravity, w.jets, w.outputs, velocity, 0.0, w.in_contact)
    _evaluate_repeatedly(1, rhs_args)
    rhs, step = [], []
    solves_before = w.director_solves.copy()
    for _ in range(args.repeats):
        start = time.perf_counter()
        _evaluate_repeatedly(args.steps, rhs_args)
        rhs.append((time.perf_counter() - start) / args.steps * 1e6)
        start = time.perf_counter()
        sim.advance(sim.state.time + args.steps * sim.dt)
        step.append((time.perf_counter() - start) / args.steps * 1e6)
    solves = w.director_solves - solves_before
    return {
        "scene": sim.scene.name,
        "bending": sim.scene.probe.bending,
        "midedge": sim.scene.probe.midedge,
        "points": sim.probe.n_points,
        "dt_s": sim.dt,
        "rhs_us": statistics.median(rhs),
        "step_us": statistics.median(step),
        "simulated_seconds_per_wall_second": sim.dt / (statistics.median(step) * 1e-6),
        "repeats": args.repeats,
        "director_newton_iterations_per_evaluation": (float(solves[1] / solves[0]) if solves[0] else 0.0),
    }
