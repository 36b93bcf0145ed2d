"""Polyhedron gravity: microseconds per point, ours against polyhedral-gravity, 1 thread and all.

Both codes return potential, acceleration and gradient tensor together and are timed through
their Python interfaces on the same points in the same run, after a warm-up call (numba
compilation excluded). Figures are medians over ``--repeats``. ``rungs`` gives, for every
gravity rung through the same Python interface (one thread), the cost of a one-point call and
the cost per point of a ``--points`` batch. The JSON also gives the largest
relative differences between the two codes in potential, acceleration and tensor at
``--check-points`` points outside, inside and on the surface (tensor not compared on the
surface, where it jumps and its value is a convention).
"""

from __future__ import annotations

import argparse
import statistics
import time

import numba
import numpy as np

from flexland_env.asteroid import load_shape
from flexland_env.asteroid.gravity import PolyhedronGravity, make_gravity
from flexland_env.constants import BENNU_DENSITY
#: the body benchmarked unless --shape names another: the packaged Bennu radar model.
DEFAULT_SHAPE = "bennu-radar"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--points", type=int, default=200, help="query points per repeat (default 200)")
    parser.add_argument("--repeats", type=int, default=5, help="timed repeats, median reported (default 5)")
    parser.add_argument("--shape", default=None, metavar="NAME|FILE",
                        help="a built-in body or a shape file in km (default: bennu-radar, the Bennu radar model)")
    parser.add_argument("--density", type=float, default=BENNU_DENSITY, help="density [kg/m^3] (default Bennu's)")
    parser.add_argument("--check-points", type=int, default=50,
                        help="points per region (outside, inside, surface) for the agreement check (default 50)")
    parser.add_argument("--seed", type=int, default=0, help="random seed of the query points")


def _median_us_per_point(calls: dict, points: np.ndarray, repeats: int) -> dict[str, float]:
    """Median microseconds per point of each ``name: (call, numba_threads)``; the calls take
    turns within every repeat so that load from other processes hits them alike."""
    times = {name: [] for name in calls}
    for call, threads in calls.values():
        numba.set_num_threads(threads)
        call(points)  # warm-up (compiles)
    for _ in range(repeats):
        for name, (call, threads) in calls.items():
            numba.set_num_threads(threads)
            start = time.perf_counter()
            call(points)
            times[name].append(time.perf_counter() - start)
    return {name: statistics.median(t) / len(points) * 1e6 for name, t in times.items()}


def _query_points(vertices: np.ndarray, n: int, seed: int) -> np.ndarray:
    """Points 1.0..1.5 bounding radii from the centre, random directions (landing range)."""
    rng = np.random.default_rng(seed)
    dirs = rng.normal(size=(n, 3))
    dirs /= np.linalg.norm(dirs, axis=1)[:, None]
    return dirs * np.linalg.norm(vertices, axis=1).max() * rng.uniform(1.0, 1.5, (n, 1))


def _check_points(shape, n: int, seed: int) -> dict[str, np.ndarray]:
    """Points outside (1.05..3.5 bounding radii), inside (surface points scaled by 0.3..0.9;
    inside for a body star-shaped from its centre) and on random faces."""
    rng = np.random.default_rng(seed)

    def on_surface():
        corners = shape.vertices[shape.faces[rng.integers(0, len(shape.faces), n)]]
        return np.einsum("ij,ijk->ik", rng.dirichlet([1.0, 1.0, 1.0], n), corners)

    outside = _query_points(shape.vertices, n, seed + 1) * rng.uniform(1.05, 2.3, (n, 1))
    return {"outside": outside, "inside": on_surface() * rng.uniform(0.3, 0.9, (n, 1)), "surface": on_surface()}


def _rung_costs(shape, density: float, queries: np.ndarray, repeats: int) -> dict:
    """Microseconds of a 1-point call and per point of a batch call, for every gravity rung."""
    numba.set_num_threads(1)
    site = queries[0]
    rungs = {
        "polyhedron": make_gravity("polyhedron", shape, density=density, parallel=False),
        "anchored": make_gravity("anchored", shape, density=density, parallel=False,
                                 anchor_radius=10.0 * float(np.ptp(queries))),
        "point_mass": make_gravity("point_mass", shape, density=density),
        "uniform": make_gravity("uniform", shape, density=density, at=site),
    }
    out = {}
    for name, model in rungs.items():
        model.acceleration(queries)  # warm-up; the anchored rung anchors here once
        one = statistics.median(_wall_us(lambda: model.evaluate(site)) for _ in range(repeats))
        batch = statistics.median(_wall_us(lambda: model.evaluate(queries)) for _ in range(repeats))
        out[name] = {"one_point_call_us": one, "batch_us_per_point": batch / len(queries)}
    return out


def _wall_us(call) -> float:
    """Wall time of one call [us]."""
    start = time.perf_counter()
    call()
    return (time.perf_counter() - start) * 1e6


def _frobenius6(t6: np.ndarray) -> np.ndarray:
    """Frobenius norms of symmetric tensors given as (n,6) components (xx, yy, zz, xy, xz, yz)."""
    return np.sqrt((t6[:, :3] ** 2).sum(axis=1) + 2.0 * (t6[:, 3:] ** 2).sum(axis=1))


def _agreement(model: PolyhedronGravity, reference, points: dict[str, np.ndarray]) -> dict:
    """Largest relative differences (ours against polyhedral-gravity, signs converted) per region."""
    out = {}
    for region, p in points.items():
        u, a, t = model.evaluate(p)
        ref = reference(p)
        u_ref = -np.array([r[0] for r in ref])
        a_ref = np.array([r[1] for r in ref])
        t_ref = np.array([r[2] for r in ref])
        t6 = t[:, [0, 1, 2, 0, 0, 1], [0, 1, 2, 1, 2, 2]]
        row = {
            "potential": float(np.max(np.abs(u - u_ref) / np.abs(u_ref))),
            "acceleration": float(np.max(np.linalg.norm(a - a_ref, axis=1) / np.linalg.norm(a_ref, axis=1))),
        }
        if region != "surface":
            row["tensor"] = float(np.max(_frobenius6(t6 - t_ref) / _frobenius6(t_ref)))
        out[region] = row
    return out


def _reference_calls(shape, density: float):
    """polyhedral-gravity's evaluator as (single-thread call, all-cores call), or None if absent."""
    try:
        import polyhedral_gravity as pg
    except ImportError:
        return None
    poly = pg.Polyhedron((shape.vertices, shape.faces), density, integrity_check=pg.PolyhedronIntegrity.DISABLE)
    evaluable = pg.GravityEvaluable(poly)
    return (lambda p: evaluable(p, parallel=False)), (lambda p: evaluable(p, parallel=True)), pg.__version__


def run(args: argparse.Namespace) -> dict:
    path = args.shape if args.shape is not None else DEFAULT_SHAPE
    shape = load_shape(path, star_directions=0)
    points = _query_points(shape.vertices, args.points, args.seed)
    serial = PolyhedronGravity(shape, args.density, parallel=False)
    parallel = PolyhedronGravity(shape, args.density, parallel=True)
    all_threads = numba.config.NUMBA_NUM_THREADS
    calls = {"ours_single": (serial.evaluate, 1), "ours_all_cores": (parallel.evaluate, all_threads)}
    reference = _reference_calls(shape, args.density)
    if reference is not None:
        calls["polyhedral_gravity_single"] = (reference[0], 1)
        calls["polyhedral_gravity_all_cores"] = (reference[1], all_threads)
    us = _median_us_per_point(calls, points, args.repeats)
    rungs = _rung_costs(shape, args.density, points, args.repeats)
    numba.set_num_threads(all_threads)
    result = {
        "shape": shape.name,
        "vertices": len(shape.vertices),
        "faces": len(shape.faces),
        "edges": len(shape.edges),
        "points": args.points,
        "repeats": args.repeats,
        "threads_all_cores": all_threads,
        **{f"{name}_us_per_point": value for name, value in us.items()},
        "rungs": rungs,
    }
    if reference is None:
        result["polyhedral_gravity"] = "not installed"
        return result
    result.update({
        "polyhedral_gravity_version": reference[2],
        "speedup_single (theirs / ours)": us["polyhedral_gravity_single"] / us["ours_single"],
        "speedup_all_cores (theirs / ours)": us["polyhedral_gravity_all_cores"] / us["ours_all_cores"],
        "max_rel_difference": _agreement(serial, reference[0], _check_points(shape, args.check_points, args.seed)),
    })
    return result
