"""The implicit integrator's cost: wall time per step and per simulated second, silicone and steel chassis.

A flat drop onto the site's tangent plane (blocks' bottoms 5 mm above it, 0.3 m/s down, 5 cm/s
sideways), ``--window`` seconds through the contact and the rebound, fast path off; each case
is run ``--repeats`` times after a warm-up run (compilation) and the median wall time reported:

* silicone: kick-drift at its default step (half its limit) and the implicit scheme at
  ``--silicone-steps``; steel (201 GPa): the implicit scheme at ``--steel-steps`` and the rigid
  rung; reported with the rebound speed along the normal at the end of the window;
* the linear solve: one SuperLU solve of the last Newton matrix of each implicit case against
  scipy's conjugate gradients with a Jacobi preconditioner to the same accuracy.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import cg
from tqdm import tqdm

from flexland_env.config import load_scene
from flexland_env.dynamics import Simulator
from flexland_env.dynamics.scenarios import flat_drop


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--edge", type=float, default=0.1, help="chassis edge length [m] (default %(default)s)")
    parser.add_argument("--window", type=float, default=0.15, help="simulated seconds per run (default %(default)s)")
    parser.add_argument("--repeats", type=int, default=3, help="timed runs per case, median (default %(default)s)")
    parser.add_argument("--silicone-steps", type=float, nargs="+", default=[1e-3], help="implicit steps [s]")
    parser.add_argument("--steel-steps", type=float, nargs="+", default=[5e-4, 1e-3], help="implicit steps [s]")


def _cases(args) -> list[tuple[str, dict]]:
    silicone = {"probe.edge_length": args.edge, "integrator.fast_flight": False}
    steel = {**silicone, "probe.material": "steel"}
    silicone, steel = {**silicone, **flat_drop(silicone, 0.04, 0.3, 0.05)}, {**steel, **flat_drop(steel, 0.04, 0.3, 0.05)}
    implicit = {"integrator.method": "implicit", "integrator.unsafe": True}
    cases = [("silicone kick-drift", silicone)]
    cases += [(f"silicone implicit {h:g} s", {**silicone, **implicit, "integrator.contact_dt": h})
              for h in args.silicone_steps]
    cases += [(f"steel implicit {h:g} s", {**steel, **implicit, "integrator.contact_dt": h}) for h in args.steel_steps]
    cases.append(("steel rigid rung", {**steel, "probe.model": "rigid"}))
    return cases


def _solve_times(sim: Simulator, repeats: int = 20) -> dict:
    """SuperLU solve against Jacobi-preconditioned CG on the last Newton matrix (medians, microseconds)."""
    integrator = sim.integrator
    matrix = integrator.matrix
    rhs = np.random.default_rng(0).standard_normal(matrix.shape[0]) * integrator.mass
    exact = integrator.factors.solve(rhs)
    jacobi = sp.diags(1.0 / matrix.diagonal())
    lu_times, cg_times, iterations = [], [], []
    for _ in range(repeats):
        start = time.perf_counter()
        integrator.factors.solve(rhs)
        lu_times.append(time.perf_counter() - start)
        count = []
        start = time.perf_counter()
        x, info = cg(matrix, rhs, rtol=1e-10, maxiter=20000, M=jacobi, callback=lambda _: count.append(1))
        cg_times.append(time.perf_counter() - start)
        iterations.append(len(count))
    return {"superlu_solve_us": statistics.median(lu_times) * 1e6, "cg_jacobi_us": statistics.median(cg_times) * 1e6,
            "cg_iterations": int(statistics.median(iterations)), "cg_converged": info == 0,
            "cg_error": float(np.abs(x - exact).max() / np.abs(exact).max()), "unknowns": matrix.shape[0]}


def run(args: argparse.Namespace) -> dict:
    out = {"edge_m": args.edge, "window_s": args.window, "repeats": args.repeats, "cases": {}}
    for name, overrides in tqdm(_cases(args), desc="cases"):
        Simulator(load_scene(None, overrides)).run(min(args.window, 0.06))  # warm-up: compile
        walls = []
        for _ in range(args.repeats):
            sim = Simulator(load_scene(None, overrides))
            start = time.perf_counter()
            sim.run(args.window)
            walls.append(time.perf_counter() - start)
        wall = statistics.median(walls)
        steps = sim.integrator.steps
        normal = sim.asteroid.surface.normal
        entry = {"points": sim.probe.n_points, "step_s": sim.dt, "steps": steps, "wall_s": wall,
                 "wall_per_step_us": wall / steps * 1e6, "wall_per_simulated_s": wall / args.window,
                 "rebound_normal_speed": float(sim.centre_of_mass()[1] @ normal),
                 "ledger_balance_J": sim.ledger().balance, "material_dissipation_J": sim.ledger().material_dissipation}
        if sim.integrator.name == "implicit":
            entry.update(newton_per_step=sim.integrator.newton_iterations / steps,
                         factorisations=sim.integrator.factorisations, linear_solve=_solve_times(sim))
        out["cases"][name] = entry
    return out
