#!/usr/bin/env python
"""Fit error and cost per query of the spherical-harmonic and grid surfaces on a shape model.

For each degree, fits R(theta, phi) to the mesh radii on a Fibonacci set of directions
(``--oversampling`` times the number of coefficients), then measures the radial error R_fit - R_mesh
on ``--test-directions`` random directions drawn independently of the fit directions (RMS and max, m),
the angle between the fitted surface's normal and the mesh facet normal at the same directions
(median and 95th percentile, degrees),
and the cost per query (ns, compiled batch kernel, median of ``--repeats``, points near the surface).
The grid row tabulates the ``--grid-degree`` fit. Writes a CSV and prints a markdown table.

    python scripts/surface_fit_table.py            # Bennu radar model, docs/figures/surface_fit.csv
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from flexland_env.bench.surface import DEFAULT_SHAPE, median_ns_per_query, near_surface_points  # noqa: E402

from flexland_env.asteroid import load_shape  # noqa: E402
from flexland_env.asteroid.raycast import cast_from_origin  # noqa: E402
from flexland_env.asteroid.surface import GridSurface, MeshSurface, SphericalHarmonicSurface  # noqa: E402

COLUMNS = ["model", "degree", "coefficients", "fit_directions", "rms_radial_error_m", "max_radial_error_m",
           "median_normal_angle_deg", "p95_normal_angle_deg", "ns_per_query"]


def parse_args(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--shape", default=DEFAULT_SHAPE, metavar="NAME|FILE",
                        help="a built-in body or a shape file in km (default: bennu-radar, the Bennu radar model)")
    parser.add_argument("--degrees", type=int, nargs="+", default=[4, 8, 12, 16, 20, 30])
    parser.add_argument("--grid-degree", type=int, default=16, help="degree tabulated by the grid row (default 16)")
    parser.add_argument("--oversampling", type=float, default=4.0,
                        help="fit directions per coefficient (default 4)")
    parser.add_argument("--test-directions", type=int, default=20000, help="independent test directions")
    parser.add_argument("--queries", type=int, default=20000, help="points timed per repeat")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--csv", type=Path, default=Path(__file__).resolve().parents[1] / "docs" / "figures" / "surface_fit.csv")
    return parser.parse_args(argv)


def surface_errors(surface, directions, mesh_radius, mesh_normal):
    """RMS and max radial error (m), median and 95th-percentile normal angle (deg) against the mesh."""
    q = surface.query(directions * mesh_radius[:, None])
    err = np.linalg.norm(q.foot, axis=1) - mesh_radius
    angle = np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", q.normal, mesh_normal), -1.0, 1.0)))
    return [float(np.sqrt(np.mean(err ** 2))), float(np.abs(err).max()), float(np.median(angle)),
            float(np.percentile(angle, 95))]


def main(argv=None) -> int:
    args = parse_args(argv)
    shape = load_shape(args.shape, units="km")
    rng = np.random.default_rng(args.seed)
    test_dirs = rng.normal(size=(args.test_directions, 3))
    test_dirs /= np.linalg.norm(test_dirs, axis=1)[:, None]
    _, mesh_radius = cast_from_origin(shape.vertices, shape.faces, test_dirs)
    mesh_normal = MeshSurface(shape).query(test_dirs * mesh_radius[:, None]).normal
    points = near_surface_points(shape, args.queries, args.seed + 1)
    rows = []
    fits = {}
    for degree in sorted(set(args.degrees) | {args.grid_degree}):
        fits[degree] = SphericalHarmonicSurface.fit(shape, degree, oversampling=args.oversampling)
    for degree in args.degrees:
        sh = fits[degree]
        rows.append(["spherical_harmonics", degree, (degree + 1) ** 2, sh.fit_info["directions"],
                     *surface_errors(sh, test_dirs, mesh_radius, mesh_normal),
                     median_ns_per_query(sh, points, args.repeats)])
    grid = GridSurface(fits[args.grid_degree])
    n_theta, n_phi = grid.table.shape[0] - 1, grid.table.shape[1]
    rows.append([f"grid {n_theta}x{n_phi}", args.grid_degree, (args.grid_degree + 1) ** 2,
                 fits[args.grid_degree].fit_info["directions"],
                 *surface_errors(grid, test_dirs, mesh_radius, mesh_normal),
                 median_ns_per_query(grid, points, args.repeats)])
    exact, tabulated = fits[args.grid_degree].query(points), grid.query(points)
    interp_radius = np.abs(np.linalg.norm(tabulated.foot, axis=1) - np.linalg.norm(exact.foot, axis=1)).max()
    interp_angle = np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", tabulated.normal, exact.normal), -1, 1))).max()
    args.csv.parent.mkdir(parents=True, exist_ok=True)
    with args.csv.open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(COLUMNS)
        writer.writerows(rows)
    edges = np.unique(np.sort(np.concatenate([shape.faces[:, [0, 1]], shape.faces[:, [1, 2]],
                                              shape.faces[:, [2, 0]]]), axis=1), axis=0)
    edge_length = np.linalg.norm(shape.vertices[edges[:, 0]] - shape.vertices[edges[:, 1]], axis=1).mean()
    print(f"shape: {shape.name} ({len(shape.faces)} faces, mean edge {edge_length:.1f} m, degree-0 "
          f"radius C00 {fits[min(fits)].coef_c[0, 0]:.1f} m); {args.test_directions} independent test "
          f"directions; cost: compiled batch kernel, 1 thread, median of {args.repeats}\n")
    print("| model | degree | coefficients | fit directions | RMS radial error (m) | max radial error (m) "
          "| normal angle to mesh, median / 95 % (deg) | ns/query |")
    print("|---|---|---|---|---|---|---|---|")
    for model, degree, n_coef, n_dirs, rms, worst, angle50, angle95, ns in rows:
        print(f"| {model} | {degree} | {n_coef} | {n_dirs} | {rms:.2f} | {worst:.2f} | {angle50:.1f} / {angle95:.1f} "
              f"| {ns:.0f} |")
    print(f"\ngrid against the exact degree-{args.grid_degree} surface at {args.queries} points: max radius "
          f"difference {interp_radius * 100:.2f} cm, max normal angle {interp_angle:.3f} deg")
    print(f"\nwrote {args.csv}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
