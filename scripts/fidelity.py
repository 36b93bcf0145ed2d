#!/usr/bin/env python
"""Fidelity ladder: each cheaper rung's error against the top rung, and its cost, on the paper's landing.

    python scripts/fidelity.py [--duration 360] [--rungs anchored_20m point_mass grid ...]

Scene: ``configs/paper_silicone.yaml`` (on the Bennu radar model unless ``--shape``). The top rung is the
scene with gravity anchored every 1 m (median acceleration error 4e-5 at 1 m, docs/GRAVITY.md;
the per-point polyhedron costs 35 ms a step) and the other defaults; each rung changes one
piece (docs/DESIGN.md section 3). For each: wall time (after short compiling runs of the rung: numba compiles each
gravity and surface model's kernels on first use), first contact time, rebound kinetic energy,
rest time and drift (when the probe rests within the run), and the centre of mass at the end
against the top rung's. Writes ``docs/figures/fidelity.csv`` and ``.png`` and prints the table.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from flexland_env.bench.landing import warm_simulator
from flexland_env.constants import BUILTIN_SHAPES
from flexland_env.plotting import print_table, pyplot, write_csv

ROOT = Path(__file__).resolve().parents[1]
TOP = {"asteroid.gravity.model": "anchored", "asteroid.gravity.anchor_radius": 1.0}
#: rung name -> overrides on top of TOP.
RUNGS = {
    "top": {},
    "anchored_5m": {"asteroid.gravity.anchor_radius": 5.0},  # the default
    "anchored_20m": {"asteroid.gravity.anchor_radius": 20.0},
    "point_mass": {"asteroid.gravity.model": "point_mass"},
    "uniform": {"asteroid.gravity.model": "uniform"},
    "grid": {"asteroid.surface.model": "grid"},
    "mesh": {"asteroid.surface.model": "mesh"},
    "plane": {"asteroid.surface.model": "plane"},
    "chassis_0.15m": {"probe.edge_length": 0.15},
}


def run_rung(overrides: dict, duration: float, shape: str | None) -> dict:
    scene = {**TOP, **overrides}
    if shape:
        scene["asteroid.shape" if shape in BUILTIN_SHAPES else "asteroid.shape_file"] = shape
    sim = warm_simulator(str(ROOT / "configs" / "paper_silicone.yaml"), scene)  # this rung's kernels compiled
    start = time.perf_counter()
    sim.run(duration)
    wall = time.perf_counter() - start
    m = sim.metrics()
    return {"wall_s": wall, "first_contact_s": m.first_contact_time, "rebound_kinetic_energy_j": m.rebound_kinetic_energy,
            "rest_time_s": m.rest_time, "drift_m": m.drift, "com": sim.centre_of_mass()[0]}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--duration", type=float, default=360.0, help="simulated seconds (default %(default)s)")
    parser.add_argument("--rungs", nargs="+", default=list(RUNGS), choices=list(RUNGS), help="rungs to run")
    parser.add_argument("--shape", metavar="NAME|FILE", help="a built-in body or a shape-model file (km) instead of "
                        "the scene's body (bennu-radar)")
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "figures", help="folder for CSV and PNG")
    args = parser.parse_args(argv)

    names = ["top"] + [r for r in args.rungs if r != "top"]
    results = {}
    for name in tqdm(names, unit="rung"):
        results[name] = run_rung(RUNGS[name], args.duration, args.shape)
    top = results["top"]
    rows = []
    for name, r in results.items():
        def difference(key):
            if r[key] is None or top[key] is None:
                return float("nan")
            return r[key] - top[key]

        rows.append({
            "rung": name, "wall_s": r["wall_s"], "speed_vs_top": top["wall_s"] / r["wall_s"],
            "first_contact_s": r["first_contact_s"] if r["first_contact_s"] is not None else float("nan"),
            "first_contact_error_s": difference("first_contact_s"),
            "rebound_kinetic_energy_j": r["rebound_kinetic_energy_j"] if r["rebound_kinetic_energy_j"] is not None
            else float("nan"),
            "rebound_error_rel": difference("rebound_kinetic_energy_j") / top["rebound_kinetic_energy_j"]
            if top["rebound_kinetic_energy_j"] else float("nan"),
            "rest_time_error_s": difference("rest_time_s"), "drift_error_m": difference("drift_m"),
            "end_position_error_m": float(np.linalg.norm(r["com"] - top["com"])),
        })
    write_csv(rows, args.out / "fidelity.csv")
    print_table(rows, [("rung", "rung", "s"), ("wall [s]", "wall_s", ".1f"), ("speed vs top", "speed_vs_top", ".2f"),
                       ("first contact [s]", "first_contact_s", ".3f"),
                       ("rebound KE [J]", "rebound_kinetic_energy_j", ".4f"),
                       ("rebound error", "rebound_error_rel", ".1e"),
                       ("rest time error [s]", "rest_time_error_s", ".1f"), ("drift error [m]", "drift_error_m", ".2f"),
                       ("end position error [m]", "end_position_error_m", ".2e")])
    plot(rows, args.out / "fidelity.png")
    return 0


def plot(rows: list[dict], path: Path) -> None:
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 5))
    for r in rows[1:]:
        ax.scatter(r["wall_s"], max(abs(r["rebound_error_rel"]), 1e-6), s=50)
        ax.annotate(r["rung"], (r["wall_s"], max(abs(r["rebound_error_rel"]), 1e-6)), fontsize=8,
                    xytext=(4, 4), textcoords="offset points")
    ax.axvline(rows[0]["wall_s"], color="k", ls="--", lw=0.8, label="top rung's wall time")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("wall time [s]")
    ax.set_ylabel("relative error of the rebound kinetic energy vs the top rung")
    ax.set_title("fidelity ladder on the paper's landing")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)


if __name__ == "__main__":
    raise SystemExit(main())
