#!/usr/bin/env python
"""Stability map: chassis Young's modulus against time step, kick-drift, the damped kick and the implicit scheme.

    python scripts/stability_map.py [--moduli 1e6 1e7 1e8] [--ratios 0.5 0.9 1.1 2] [--steps 2000]
                                    [--methods symplectic_euler damped_kick implicit]

For each modulus the model's predicted explicit stable step (``flexland_env.dynamics.stability``: the
shell's highest frequency, its Kelvin-Voigt damping and the contact spring) is computed, and the
damped kick's (``stability["free"]``: the same mode with its damping by backward Euler); the
probe, tumbling in free flight (the centrifugal load of the tumble excites its modes), is then
run for ``--steps`` steps at each multiple of its method's limit (``integrator.unsafe``) by each of
``--methods`` (the implicit scheme's step clear of the surface is ``integrator.dt``, measured
against the explicit limit; the damped kick's is ``integrator.free_dt``, every step of it one
clear of the surface). A run is
*unstable* when the simulator stops it (non-finite state or ledger off by more than 2%),
*stable but inaccurate* when its energy ledger is off by more than ``--tolerance`` of the
energy in play, *stable* otherwise. Writes ``docs/figures/stability_map.csv`` and ``.png``
(markers per run, the predicted limit drawn as a line) and prints the table.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from tqdm import tqdm

from flexland_env.plotting import print_table, pyplot, write_csv
from flexland_env.config import load_scene
from flexland_env.dynamics import SimulationError, Simulator

OUT = Path(__file__).resolve().parents[1] / "docs" / "figures"


def scene(modulus: float, dt: float | None, edge: float, method: str = "symplectic_euler") -> dict:
    """Overrides of a free-flight scene far from the surface (full model, unsafe steps allowed)."""
    damped = method == "damped_kick"
    overrides = {"integrator.method": "symplectic_euler" if damped else method, "probe.material": modulus,
                 "probe.edge_length": edge, "integrator.fast_flight": False,
                 "integrator.unsafe": True, "initial.position": [0.0, 0.0, 400.0],
                 "initial.velocity": [0.0, 0.0, 0.0], "initial.angular_velocity": [0.3, 0.2, 0.5],
                 "asteroid.gravity.model": "point_mass"}
    if dt is not None:
        overrides["integrator.free_dt" if damped else "integrator.dt"] = dt
    return overrides


def predicted_limit(modulus: float, edge: float, method: str) -> float:
    """The step [s] the method's runs are measured against: the damped kick's own limit, else the explicit one."""
    stability = Simulator(load_scene(None, scene(modulus, None, edge))).stability
    return stability["free"] if method == "damped_kick" else stability["limit"]


def classify(modulus: float, dt: float, steps: int, edge: float, tolerance: float,
             method: str = "symplectic_euler") -> tuple[str, float]:
    """Run one point of the map; returns (verdict, relative ledger error)."""
    sim = Simulator(load_scene(None, scene(modulus, dt, edge, method)))
    try:
        sim.advance(steps * dt)
    except SimulationError:
        return "unstable", float("nan")
    ledger = sim.ledger()
    error = abs(ledger.balance) / (ledger.kinetic + ledger.material_dissipation + 1e-12)
    return ("inaccurate" if error > tolerance else "stable"), error


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--moduli", type=float, nargs="+", default=[1e6, 1e7, 1e8], help="chassis E [Pa]")
    parser.add_argument("--ratios", type=float, nargs="+", default=[0.5, 0.9, 1.1, 1.5, 2.0],
                        help="time steps as multiples of the predicted limit")
    parser.add_argument("--steps", type=int, default=2000, help="steps per run (default %(default)s)")
    parser.add_argument("--edge", type=float, default=0.15, help="chassis edge length [m] (default %(default)s)")
    parser.add_argument("--tolerance", type=float, default=1e-3,
                        help="ledger error beyond which a stable run counts as inaccurate (default %(default)s)")
    parser.add_argument("--methods", nargs="+", default=["symplectic_euler"], choices=["symplectic_euler", "damped_kick", "implicit"],
                        help="integrators to map (default %(default)s)")
    parser.add_argument("--out", type=Path, default=OUT, help="folder for the CSV and PNG (default docs/figures)")
    args = parser.parse_args(argv)

    rows = []
    with tqdm(total=len(args.moduli) * len(args.ratios) * len(args.methods), unit="run") as bar:
        for modulus in args.moduli:
            for method in args.methods:
                limit = predicted_limit(modulus, args.edge, method)
                for ratio in args.ratios:
                    verdict, error = classify(modulus, ratio * limit, args.steps, args.edge, args.tolerance, method)
                    rows.append({"method": method, "young_modulus_pa": modulus, "predicted_limit_s": limit,
                                 "ratio": ratio, "dt_s": ratio * limit, "verdict": verdict, "ledger_error": error})
                    bar.update()
    write_csv(rows, args.out / "stability_map.csv")
    print_table(rows, [("method", "method", "s"), ("E [Pa]", "young_modulus_pa", ".0e"), ("predicted limit [s]", "predicted_limit_s", ".3g"),
                       ("dt / limit", "ratio", ".2f"), ("verdict", "verdict", "s"), ("ledger error", "ledger_error", ".1e")])
    plot(rows, args.out / "stability_map.png")
    return 0


def plot(rows: list[dict], path: Path) -> None:
    plt = pyplot()

    colours = {"stable": "tab:green", "inaccurate": "tab:orange", "unstable": "tab:red"}
    # per method a marker and a small sideways offset, so both methods' points at one modulus show
    methods = {"symplectic_euler": ("o", 1 / 1.12, "kick-drift"), "damped_kick": ("s", 1.0, "damped kick"),
               "implicit": ("D", 1.12, "implicit")}
    fig, ax = plt.subplots(figsize=(7, 5))
    for method, (marker, shift, name) in methods.items():
        for verdict, colour in colours.items():
            pts = [(r["young_modulus_pa"] * shift, r["dt_s"]) for r in rows
                   if r["verdict"] == verdict and r.get("method", "symplectic_euler") == method]
            if pts:
                ax.scatter(*zip(*pts), marker=marker, color=colour, label=f"{name}: {verdict}", s=50)
    for method, style, name in (("symplectic_euler", "k--", "predicted explicit limit"),
                                ("damped_kick", "k:", "predicted damped-kick limit")):
        moduli = sorted({r["young_modulus_pa"] for r in rows if r.get("method", "symplectic_euler") == method})
        limits = [next(r["predicted_limit_s"] for r in rows if r["young_modulus_pa"] == e
                       and r.get("method", "symplectic_euler") == method) for e in moduli]
        if moduli:
            ax.plot(moduli, limits, style, label=name)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("chassis Young's modulus [Pa]")
    ax.set_ylabel("time step [s]")
    ax.set_title("stability against the predicted limits")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)


if __name__ == "__main__":
    raise SystemExit(main())
