"""Discrete-shell step kernels: microseconds per call on the chassis at a random deformed state.

Times the four kernels the simulator calls once per time step (membrane and bending forces,
membrane and bending Kelvin–Voigt damping), all four in sequence, and the two fused kernels
(membrane and bending, each elastic + damping in one pass), on the chassis shell
(``make_chassis(edge)``, silicone rubber, 2 cm) for each ``--edges`` length. The calls run in a
compiled loop, as the simulator calls them from its compiled right-hand side (no Python
dispatch). It also times the Koiter bending force (:mod:`flexland_env.probe.koiter_kernels`, director-angle and
average-normal variants, all three kernels of a force evaluation) and the bending Hessians (the hinge model's
element-local differences against the Koiter analytic Hessian, triplets only, no sparse assembly).
``x`` and ``v`` carry a few extra rows like the simulator's extra mass points. Each
kernel is warmed up (compiled) first; within every repeat the kernels take turns so that load
from other processes hits them alike; figures are medians over ``--repeats``.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
from numba import njit

from flexland_env.probe import DiscreteShell, make_chassis
from flexland_env.probe import koiter_kernels as KK
from flexland_env.probe import shell_kernels as K

EXTRA_ROWS = 4  # rows of x, v, f past the shell's vertices (the simulator's extra mass points)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--edges", type=float, nargs="+", default=[0.1, 0.05],
                        help="chassis edge lengths [m] (default 0.1 0.05)")
    parser.add_argument("--calls", type=int, default=2000, help="calls per timed repeat (default 2000)")
    parser.add_argument("--repeats", type=int, default=7, help="timed repeats, median reported (default 7)")
    parser.add_argument("--amplitude", type=float, default=0.05,
                        help="random displacement, in units of the edge length (default 0.05)")
    parser.add_argument("--speed", type=float, default=0.1, help="random velocity scale [m/s] (default 0.1)")
    parser.add_argument("--seed", type=int, default=0, help="random seed of the state")


@njit(cache=True)
def _call_repeatedly(kernel, calls, args):
    """Call ``kernel(*args)`` ``calls`` times in compiled code; return the sum of the results."""
    total = 0.0
    for _ in range(calls):
        total += kernel(*args)
    return total


@njit(cache=True)
def _step(x, v, triangles, tri_rest_sq, tri_stiffness, tri_loss_time, hinges, hinge_stiffness, hinge_rest_phi,
          curvature, hinge_loss_time, f):
    """The simulator's per-step sequence of the four separate kernels; returns W_m + W_b + power."""
    total = K.add_membrane_forces(x, triangles, tri_rest_sq, tri_stiffness, f)
    total += K.add_bending_forces(x, hinges, hinge_stiffness, hinge_rest_phi, curvature, f)
    total += K.add_membrane_damping_forces(x, v, triangles, tri_stiffness, tri_loss_time, f)
    return total + K.add_bending_damping_forces(x, v, hinges, hinge_stiffness, curvature, hinge_loss_time, f)


@njit(cache=True)
def _fused_step(x, v, triangles, tri_rest_sq, tri_stiffness, tri_loss_time, hinges, hinge_stiffness, hinge_rest_phi,
                curvature, hinge_loss_time, f):
    """The same forces through the two fused kernels; returns W_m + W_b + power."""
    w_m, p_m = K.add_membrane_forces_with_damping(x, v, triangles, tri_rest_sq, tri_stiffness, tri_loss_time, f, f)
    w_b, p_b = K.add_bending_forces_with_damping(x, v, hinges, hinge_stiffness, hinge_rest_phi, curvature,
                                                 hinge_loss_time, f, f)
    return w_m + p_m + w_b + p_b


@njit(cache=True)
def _hinge_hessian(x, hinges, hinge_stiffness, hinge_rest_phi, curvature, rows, cols, vals):
    """The hinge model's bending Hessian triplets; returns 0."""
    K.bending_hessian_triplets(x, hinges, hinge_stiffness, hinge_rest_phi, curvature, rows, cols, vals)
    return 0.0


@njit(cache=True)
def _koiter_hessian(x, directors, koiter, n_vertices, psi, grad, hess, rows, cols, vals):
    """The Koiter bending Hessian triplets (the two compiled kernels: edge angle derivatives, then the per-triangle
    assembly); returns 0."""
    KK.edge_angle_derivatives(x, koiter.edges, koiter.edge_kind, koiter.edge_ghost, psi, grad, hess, True)
    KK.koiter_hessian_triplets(psi, grad, hess, directors, koiter, n_vertices, rows, cols, vals)
    return 0.0


def _koiter_calls(chassis, x, f, seed: int) -> dict:
    """name -> (kernel, args) of the Koiter bending force (both variants) and the two bending Hessians."""
    calls = {}
    rng = np.random.default_rng(seed)
    for variant in ("director", "average"):
        shell = DiscreteShell(chassis.vertices, chassis.triangles, "silicone_rubber", 0.02, bending="koiter",
                              midedge=variant)
        k = shell.koiter
        ne, nt = len(k.edges), len(k.triangles)
        directors = 0.01 * rng.standard_normal(ne) if variant == "director" else np.zeros(ne)
        rest = (directors, k.kernel_arrays)
        calls[f"koiter_{variant}_forces"] = (KK.add_koiter_forces, (x,) + rest + (KK.koiter_scratch(k.kernel_arrays),
                                                                                   f))
        if variant == "director":
            m = KK.HESSIAN_SLOTS**2 * nt
            calls["koiter_director_hessian"] = (_koiter_hessian, (x,) + rest + (
                shell.n_vertices, np.empty(ne), np.empty((ne, 4, 3)), np.empty((ne, 12, 12)), np.empty(m, np.int64),
                np.empty(m, np.int64), np.empty(m)))
            nh = len(shell.hinges)
            calls["hinge_hessian"] = (_hinge_hessian, (x, shell.hinges, shell.hinge_stiffness, shell.hinge_rest_phi,
                                                       shell.curvature_code, np.empty(144 * nh, np.int64),
                                                       np.empty(144 * nh, np.int64), np.empty(144 * nh)))
    return calls


def _state(edge: float, amplitude: float, speed: float, seed: int):
    """Shell, positions [m] and velocities [m/s] (with ``EXTRA_ROWS`` extra rows), force buffer."""
    chassis = make_chassis(edge)
    shell = DiscreteShell(chassis.vertices, chassis.triangles, "silicone_rubber", 0.02)
    rng = np.random.default_rng(seed)
    n = shell.n_vertices + EXTRA_ROWS
    x = np.vstack((shell.rest_positions, rng.standard_normal((EXTRA_ROWS, 3))))
    x[: shell.n_vertices] += amplitude * edge * rng.standard_normal((shell.n_vertices, 3))
    v = speed * rng.standard_normal((n, 3))
    return shell, x, v, np.zeros((n, 3))


def _kernel_calls(shell: DiscreteShell, x, v, f) -> dict:
    """name -> (compiled kernel, its argument tuple)."""
    s = shell
    step_args = (x, v, s.triangles, s.tri_rest_sq, s.tri_stiffness, s.tri_loss_time, s.hinges, s.hinge_stiffness,
                 s.hinge_rest_phi, s.curvature_code, s.hinge_loss_time, f)
    return {
        "membrane_forces": (K.add_membrane_forces, (x, s.triangles, s.tri_rest_sq, s.tri_stiffness, f)),
        "bending_forces": (K.add_bending_forces,
                           (x, s.hinges, s.hinge_stiffness, s.hinge_rest_phi, s.curvature_code, f)),
        "membrane_damping": (K.add_membrane_damping_forces,
                             (x, v, s.triangles, s.tri_stiffness, s.tri_loss_time, f)),
        "bending_damping": (K.add_bending_damping_forces,
                            (x, v, s.hinges, s.hinge_stiffness, s.curvature_code, s.hinge_loss_time, f)),
        "all_four": (_step, step_args),
        "fused_pair": (_fused_step, step_args),
    }


def _median_us_per_call(calls: dict, n_calls: int, repeats: int, f: np.ndarray) -> dict[str, float]:
    """Median microseconds per call of each ``name: (kernel, args)``, kernels taking turns."""
    for kernel, args in calls.values():
        _call_repeatedly(kernel, 1, args)  # warm-up (compiles)
    times = {name: [] for name in calls}
    for _ in range(repeats):
        for name, (kernel, args) in calls.items():
            f[:] = 0.0
            start = time.perf_counter()
            _call_repeatedly(kernel, n_calls, args)
            times[name].append(time.perf_counter() - start)
    return {name: statistics.median(t) / n_calls * 1e6 for name, t in times.items()}


def run(args: argparse.Namespace) -> dict:
    out = {"calls": args.calls, "repeats": args.repeats, "amplitude_edge_lengths": args.amplitude,
           "speed_m_per_s": args.speed, "seed": args.seed, "chassis": {}}
    for edge in args.edges:
        shell, x, v, f = _state(edge, args.amplitude, args.speed, args.seed)
        calls = {**_kernel_calls(shell, x, v, f), **_koiter_calls(make_chassis(edge), x, f, args.seed)}
        us = _median_us_per_call(calls, args.calls, args.repeats, f)
        out["chassis"][f"edge_{edge:g}"] = {
            "vertices": shell.n_vertices,
            "triangles": len(shell.triangles),
            "hinges": len(shell.hinges),
            **{f"{name}_us": value for name, value in us.items()},
            "fused_speedup (all_four / fused_pair)": us["all_four"] / us["fused_pair"],
            "koiter_director_forces / bending_forces": us["koiter_director_forces"] / us["bending_forces"],
            "koiter_average_forces / bending_forces": us["koiter_average_forces"] / us["bending_forces"],
            "koiter_director_hessian / hinge_hessian": us["koiter_director_hessian"] / us["hinge_hessian"],
        }
    return out
