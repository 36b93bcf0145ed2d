"""Koiter director angles on the chassis: what condensing them per step costs, and what they do to the stable step.

For each material, on the chassis (``make_chassis(edge)``, 2 cm) at a random deformed state with the directors at
their minimum: the director block of the Hessian (its extreme eigenvalues and condition number); a step of the
positions (``speed * dt`` per coordinate) followed by Newton on the director block with a frozen factorisation
(the residual after each iteration, the cost of one iteration and of the factorisation) and by Jacobi-
preconditioned conjugate gradients of 5 iterations per Newton step (the residuals); the largest angular frequency
of the bending alone (hinge model; Koiter with the directors condensed: the Schur complement), of the membrane,
and of the directors if they carried the rotary inertia ``rho h^3 / 12`` of the area they stand for, with the
kick-drift stable step ``2 / omega`` of each. Timings are medians of ``--repeats`` on a shared machine.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from flexland_env.probe import DiscreteShell, make_chassis
from flexland_env.probe.materials import material


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--edge", type=float, default=0.1, help="chassis edge length [m] (default 0.1)")
    parser.add_argument("--materials", nargs="+", default=["silicone_rubber", "steel"],
                        help="material presets (default silicone_rubber steel)")
    parser.add_argument("--amplitude", type=float, default=0.05,
                        help="random displacement, in units of the edge length (default 0.05)")
    parser.add_argument("--speed", type=float, default=0.1, help="velocity scale of the position step [m/s]")
    parser.add_argument("--dt", type=float, default=1e-4, help="time step of the position step [s] (default 1e-4)")
    parser.add_argument("--repeats", type=int, default=7, help="timed repeats (default 7)")
    parser.add_argument("--seed", type=int, default=0, help="random seed")


def _largest_eigenvalue(matrix) -> float:
    return float(spla.eigsh(matrix, k=1, which="LA", return_eigenvectors=False)[0])


def _measure(name: str, chassis, args) -> dict:
    rng = np.random.default_rng(args.seed)
    koiter = DiscreteShell(chassis.vertices, chassis.triangles, name, chassis.thickness, bending="koiter",
                           midedge="director")
    hinge = DiscreteShell(chassis.vertices, chassis.triangles, name, chassis.thickness)
    n, ne = 3 * koiter.n_vertices, koiter.n_directors
    x = chassis.vertices + args.amplitude * args.edge * rng.standard_normal(chassis.vertices.shape)
    theta = np.zeros(ne)
    for _ in range(8):  # the directors' minimum at x
        g = -koiter.generalized_forces(x, theta)[1]
        theta -= spla.spsolve(koiter.hessian(x, theta)[n:, n:].tocsc(), g)
    block = koiter.hessian(x, theta)[n:, n:].tocsc()
    eigs = np.linalg.eigvalsh(block.toarray())
    x_next = x + args.speed * args.dt * rng.standard_normal(x.shape)
    lu_times, newton_times = [], []
    for _ in range(args.repeats):
        start = time.perf_counter()
        lu = spla.splu(block)
        lu_times.append(time.perf_counter() - start)
        t = theta.copy()
        start = time.perf_counter()
        t -= lu.solve(-koiter.generalized_forces(x_next, t)[1])
        newton_times.append(time.perf_counter() - start)
    newton, jacobi_cg = [], []
    t = theta.copy()
    for _ in range(4):
        g = -koiter.generalized_forces(x_next, t)[1]
        newton.append(float(np.abs(g).max()))
        t -= lu.solve(g)
    diagonal = block.diagonal()
    preconditioner = spla.LinearOperator(block.shape, matvec=lambda v: v / diagonal)
    t = theta.copy()
    for _ in range(4):
        g = -koiter.generalized_forces(x_next, t)[1]
        jacobi_cg.append(float(np.abs(g).max()))
        t -= spla.cg(block, g, maxiter=5, M=preconditioner)[0]
    # angular frequencies at the rest shape (lumped masses)
    rest = chassis.vertices
    scale = sp.diags(1.0 / np.sqrt(np.repeat(hinge.masses, 3)))
    full = koiter.hessian(rest).tocsc()
    bend = koiter.koiter.hessian(rest).tocsc()
    membrane = full[:n, :n] - bend[:n, :n]
    hinge_bend = hinge.hessian(rest) - membrane
    kxt, ktt = bend[:n, n:], bend[n:, n:]
    condensed = sp.csr_matrix(bend[:n, :n] - kxt @ spla.spsolve(ktt, kxt.T.tocsc()))
    rho, h = material(name).density, chassis.thickness
    area = np.bincount(koiter.koiter.tri_edges.ravel(), np.repeat(koiter.rest_areas / 3.0, 3), minlength=ne)
    inertia = rho * h**3 / 12.0 * area  # kg m^2 per edge
    j_scale = sp.diags(1.0 / np.sqrt(inertia))
    omega = {
        "bending_hinge": np.sqrt(_largest_eigenvalue(scale @ hinge_bend @ scale)),
        "bending_koiter_condensed": np.sqrt(_largest_eigenvalue(scale @ condensed @ scale)),
        "membrane": np.sqrt(_largest_eigenvalue(scale @ membrane @ scale)),
        "directors_with_rotary_inertia": np.sqrt(_largest_eigenvalue(j_scale @ ktt @ j_scale)),
    }
    return {
        "directors": ne,
        "director_block_eigenvalues_J": [float(eigs[0]), float(eigs[-1])],
        "director_block_condition": float(eigs[-1] / eigs[0]),
        "newton_residuals_after_step_J": newton,
        "jacobi_cg5_residuals_after_step_J": jacobi_cg,
        "factorisation_ms": 1e3 * statistics.median(lu_times),
        "newton_iteration_ms (force + solve, Python)": 1e3 * statistics.median(newton_times),
        "omega_max_rad_per_s": {k: float(v) for k, v in omega.items()},
        "stable_step_s (2 / omega)": {k: float(2.0 / v) for k, v in omega.items()},
        "rotary_inertia_per_edge_kg_m2 (mean)": float(inertia.mean()),
    }


def run(args: argparse.Namespace) -> dict:
    chassis = make_chassis(args.edge)
    return {"edge_m": args.edge, "speed_m_per_s": args.speed, "dt_s": args.dt, "repeats": args.repeats,
            "materials": {name: _measure(name, chassis, args) for name in args.materials}}
