#!/usr/bin/env python
"""Error of the anchored gravity rung against the exact polyhedron, by distance from the anchor.

Anchors sit ``--altitude`` metres radially above randomly chosen vertices of the shape model
(Bennu's radar model by default). From each anchor, query points lie at distances 0.1 m to
100 m in random directions that do not point into the body (points that still end up inside
it are dropped). For each distance the script reports the median and maximum over all samples
of the relative acceleration error |a_anchored - a_exact| / |a_exact|, writes a CSV and a
log-log figure, and prints the table.
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import numpy as np

from flexland_env.asteroid import load_shape
from flexland_env.asteroid.gravity import AnchoredGravity, PolyhedronGravity
from flexland_env.constants import BENNU_DENSITY, G

REPO = Path(__file__).resolve().parents[1]
DEFAULT_SHAPE = "bennu-radar"
COLUMNS = ("distance_m", "median_rel_error", "max_rel_error", "samples")


def parse_args(argv=None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--shape", default=DEFAULT_SHAPE, metavar="NAME|FILE",
                        help="a built-in body or a shape file in km (default: bennu-radar, the Bennu radar model)")
    parser.add_argument("--density", type=float, default=BENNU_DENSITY, help="density [kg/m^3] (default Bennu's)")
    parser.add_argument("--altitude", type=float, default=5.0, help="anchor height above a vertex [m] (default 5)")
    parser.add_argument("--sites", type=int, default=16, help="number of anchor sites (default 16)")
    parser.add_argument("--directions", type=int, default=16, help="query directions per site and distance (default 16)")
    parser.add_argument("--min-distance", type=float, default=0.1, help="smallest distance from the anchor [m]")
    parser.add_argument("--max-distance", type=float, default=100.0, help="largest distance from the anchor [m]")
    parser.add_argument("--steps", type=int, default=13, help="distances, log-spaced (default 13)")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--out", type=Path, default=REPO / "docs" / "figures" / "anchored_gravity_error",
                        help="output path without suffix; .csv and .png are written")
    return parser.parse_args(argv)


def anchor_sites(vertices: np.ndarray, count: int, altitude: float, rng) -> np.ndarray:
    """``count`` points ``altitude`` [m] radially above random vertices [m]."""
    chosen = vertices[rng.choice(len(vertices), count, replace=False)]
    radius = np.linalg.norm(chosen, axis=1)[:, None]
    return chosen * (1.0 + altitude / radius)


def outward_directions(anchor: np.ndarray, count: int, rng) -> np.ndarray:
    """Random unit vectors with a non-negative component along the anchor's radial direction."""
    dirs = rng.normal(size=(count, 3))
    dirs /= np.linalg.norm(dirs, axis=1)[:, None]
    flip = dirs @ anchor < 0.0
    dirs[flip] *= -1.0
    return dirs


def error_table(exact: PolyhedronGravity, sites: np.ndarray, distances: np.ndarray, n_dirs: int, rng) -> list[dict]:
    """Median and max relative acceleration error of the anchored rung at each distance."""
    errors = {d: [] for d in distances}
    inside_trace = -4.0 * np.pi * G * exact.density
    for anchor in sites:
        anchored = AnchoredGravity(exact, anchor_radius=2.0 * distances.max())
        anchored.set_anchor(anchor)
        dirs = outward_directions(anchor, n_dirs, rng)
        for d in distances:
            queries = anchor + d * dirs
            _, a_exact, t_exact = exact.evaluate(queries)
            outside = np.trace(t_exact, axis1=1, axis2=2) > 0.5 * inside_trace
            a_anchored = anchored.acceleration(queries[outside])
            rel = np.linalg.norm(a_anchored - a_exact[outside], axis=1) / np.linalg.norm(a_exact[outside], axis=1)
            errors[d].extend(rel.tolist())
    return [{"distance_m": float(d), "median_rel_error": float(np.median(e)), "max_rel_error": float(np.max(e)),
             "samples": len(e)} for d, e in errors.items()]


def write_outputs(rows: list[dict], out: Path, title: str) -> None:
    out.parent.mkdir(parents=True, exist_ok=True)
    with open(out.with_suffix(".csv"), "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=COLUMNS)
        writer.writeheader()
        writer.writerows(rows)

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    d = np.array([r["distance_m"] for r in rows])
    med = np.array([r["median_rel_error"] for r in rows])
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.loglog(d, med, "o-", label="median")
    ax.loglog(d, [r["max_rel_error"] for r in rows], "s--", label="max")
    ax.loglog(d, med[0] * (d / d[0]) ** 2, ":", color="grey", label="slope 2")
    ax.set_xlabel("distance from anchor [m]")
    ax.set_ylabel("relative acceleration error")
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(out.with_suffix(".png"), dpi=120)
    plt.close(fig)


def main(argv=None) -> int:
    args = parse_args(argv)
    if not 0.0 < args.min_distance < args.max_distance:
        raise SystemExit(f"need 0 < --min-distance < --max-distance, got {args.min_distance}, {args.max_distance}")
    rng = np.random.default_rng(args.seed)
    shape = load_shape(args.shape, star_directions=0)
    exact = PolyhedronGravity(shape, args.density)
    sites = anchor_sites(shape.vertices, args.sites, args.altitude, rng)
    distances = np.geomspace(args.min_distance, args.max_distance, args.steps)
    rows = error_table(exact, sites, distances, args.directions, rng)
    write_outputs(rows, args.out, f"anchored gravity, {shape.name}, anchors {args.altitude:g} m up")
    print(f"{'distance [m]':>12} {'median rel err':>15} {'max rel err':>12} {'samples':>8}")
    for r in rows:
        print(f"{r['distance_m']:12.3g} {r['median_rel_error']:15.3e} {r['max_rel_error']:12.3e} {r['samples']:8d}")
    print(f"wrote {args.out.with_suffix('.csv')} and {args.out.with_suffix('.png')}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
