"""Surface models: nanoseconds per query (depth, normal, tangents, foot, curvature) per model.

Times each model's compiled batch kernel (``surface.batch_kernel``, the loop the simulator's njit code
would run, outputs preallocated) on the same points near the surface (0.9..1.1 times the mesh radius
along random directions), after a warm-up call, median over ``--repeats``. Models: spherical
harmonics fitted at each ``--degrees``, the grid tabulated from the ``--grid-degree`` fit, the
polyhedral mesh, the plane. Also: the origin ray caster's cost per ray-triangle test (``--rays``
rays against every face) and the grid's build time (tabulation only, compiled).
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from flexland_env.asteroid import load_shape
from flexland_env.asteroid.raycast import cast_from_origin, fibonacci_directions
from flexland_env.asteroid.surface import GridSurface, MeshSurface, PlaneSurface, SphericalHarmonicSurface
#: the body benchmarked unless --shape names another: the packaged Bennu radar model.
DEFAULT_SHAPE = "bennu-radar"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--queries", type=int, default=20000, help="query points per repeat (default 20000)")
    parser.add_argument("--repeats", type=int, default=5, help="timed repeats, median reported (default 5)")
    parser.add_argument("--degrees", type=int, nargs="+", default=[4, 8, 16, 30],
                        help="spherical-harmonic degrees to time (default 4 8 16 30)")
    parser.add_argument("--grid-degree", type=int, default=16, help="degree tabulated by the grid (default 16)")
    parser.add_argument("--shape", default=None, metavar="NAME|FILE",
                        help="a built-in body or a shape file in km (default: bennu-radar, the Bennu radar model)")
    parser.add_argument("--rays", type=int, default=4000, help="rays timed for the ray caster (default 4000)")
    parser.add_argument("--seed", type=int, default=0, help="random seed of the query points")


def near_surface_points(shape, n: int, seed: int) -> np.ndarray:
    """``n`` points at 0.9..1.1 times the mesh radius along random directions (m)."""
    rng = np.random.default_rng(seed)
    dirs = rng.normal(size=(n, 3))
    dirs /= np.linalg.norm(dirs, axis=1)[:, None]
    _, radius = cast_from_origin(shape.vertices, shape.faces, dirs)
    return dirs * (radius * rng.uniform(0.9, 1.1, n))[:, None]


def median_ns_per_query(surface, points: np.ndarray, repeats: int) -> float:
    """Median wall time per point (ns) of ``surface.batch_kernel`` over ``points``, warmed up."""
    n = len(points)
    outputs = (np.empty(n), np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3)), np.empty(n))
    kernel = type(surface).batch_kernel
    kernel(points[:4], surface.kernel_args, *(o[:4] for o in outputs))  # warm-up (compile / load cache)
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        kernel(points, surface.kernel_args, *outputs)
        times.append(time.perf_counter() - start)
    return statistics.median(times) / n * 1e9


def median_seconds(call, repeats: int) -> float:
    """Median wall time (s) of ``call()`` over ``repeats``, after one warm-up call."""
    call()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        call()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def run(args: argparse.Namespace) -> dict:
    path = args.shape if args.shape is not None else DEFAULT_SHAPE
    shape = load_shape(path, units="km")
    points = near_surface_points(shape, args.queries, args.seed)
    models = {}
    harmonics = {}
    for degree in sorted(set(args.degrees) | {args.grid_degree}):
        harmonics[degree] = SphericalHarmonicSurface.fit(shape, degree)
    for degree in args.degrees:
        models[f"spherical_harmonics_L{degree}"] = harmonics[degree]
    grid = GridSurface(harmonics[args.grid_degree])
    grid_build_s = median_seconds(lambda: GridSurface(harmonics[args.grid_degree]), args.repeats)
    rays = fibonacci_directions(args.rays)
    cast_s = median_seconds(lambda: cast_from_origin(shape.vertices, shape.faces, rays), args.repeats)
    models[f"grid_L{args.grid_degree}_{grid.table.shape[0] - 1}x{grid.table.shape[1]}"] = grid
    models["mesh"] = MeshSurface(shape)
    models["plane"] = PlaneSurface([0.0, 0.0, 250.0], [0.0, 0.0, 1.0])
    return {
        "shape": str(path),
        "faces": int(len(shape.faces)),
        "queries": args.queries,
        "repeats": args.repeats,
        "threads": 1,
        "ns_per_query": {name: round(median_ns_per_query(s, points, args.repeats), 1)
                         for name, s in models.items()},
        "grid_build_s": round(grid_build_s, 3),
        "raycast_rays": args.rays,
        "raycast_s": round(cast_s, 3),
        "raycast_ns_per_ray_triangle": round(cast_s / (args.rays * len(shape.faces)) * 1e9, 2),
    }
