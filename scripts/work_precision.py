#!/usr/bin/env python
"""Work-precision chart: error against wall time for every integrator over its step or tolerance sweep.

    python scripts/work_precision.py [--moduli 1e6 1e7] [--window 12] [--out docs/figures]

Scene: the paper's silicone landing (``configs/paper_silicone.yaml``) from release through the
first rebound (``--window`` s), with the chassis modulus of each ``--moduli`` value; the fast
path in flight is on for every method (it is exact until the probe nears the surface, and the
same for all). Methods (``--methods``): kick-drift at ``--safeties`` times its stability limit,
scipy's RK45 (the paper's method) at each of ``--rtols``, the implicit scheme at each of
``--implicit-steps`` (its step near and in contact). Errors, against a reference run (RK45 at
``--reference-rtol``, or with ``--reference implicit`` the implicit scheme at
``--reference-step``, for chassis too stiff for the explicit methods; far tighter than any
point on the chart either way): the relative error of the
kinetic energy at the end of the window (the rebound energy) and the distance between the
centres of mass at the end [m]. Writes ``work_precision.csv`` and ``.png`` in ``--out``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from _figures import print_table, pyplot, write_csv
from flexland_env.config import load_scene
from flexland_env.dynamics import Simulator

ROOT = Path(__file__).resolve().parents[1]


def run_once(modulus: float, window: float, overrides: dict) -> dict:
    """Run the window once (after a short compiling warm-up); returns wall time and end state."""
    scene = {"probe.material": modulus, **overrides}
    Simulator(load_scene(ROOT / "configs" / "paper_silicone.yaml", scene)).advance(1e-3)
    sim = Simulator(load_scene(ROOT / "configs" / "paper_silicone.yaml", scene))
    start = time.perf_counter()
    sim.run(window)
    wall = time.perf_counter() - start
    com, _ = sim.centre_of_mass()
    return {"wall_s": wall, "kinetic": sim.ledger().kinetic, "com": com,
            "steps": sim.integrator.steps, "balance": sim.ledger().balance}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--moduli", type=float, nargs="+", default=[1e6, 1e7], help="chassis E [Pa]")
    parser.add_argument("--window", type=float, default=12.0, help="release through first rebound [s]")
    parser.add_argument("--safeties", type=float, nargs="+", default=[0.9, 0.5, 0.25, 0.125],
                        help="kick-drift steps as fractions of the stability limit")
    parser.add_argument("--rtols", type=float, nargs="+", default=[1e-4, 1e-5, 1e-6, 1e-7],
                        help="RK45 relative tolerances (atol = rtol * 1e-3)")
    parser.add_argument("--implicit-steps", type=float, nargs="+", default=[2e-3, 1e-3, 5e-4, 2.5e-4],
                        help="implicit steps near and in contact [s]")
    parser.add_argument("--methods", nargs="+", default=["kick-drift", "rk45", "implicit"],
                        choices=["kick-drift", "rk45", "implicit"], help="methods on the chart")
    parser.add_argument("--reference", default="rk45", choices=["rk45", "implicit"], help="reference method")
    parser.add_argument("--reference-rtol", type=float, default=1e-9, help="reference RK45 tolerance")
    parser.add_argument("--reference-step", type=float, default=2.5e-5, help="reference implicit step [s]")
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "figures", help="folder for CSV and PNG")
    args = parser.parse_args(argv)

    def rk45(rtol):
        return {"integrator.method": "rk45", "integrator.rtol": rtol, "integrator.atol": rtol * 1e-3}

    def implicit(step):
        return {"integrator.method": "implicit", "integrator.contact_dt": step, "integrator.unsafe": True}

    sweeps = {"kick-drift": [(s, {"integrator.safety": s}) for s in args.safeties],
              "rk45": [(r, rk45(r)) for r in args.rtols],
              "implicit": [(h, implicit(h)) for h in args.implicit_steps]}
    runs = [(method, setting, overrides) for method in args.methods for setting, overrides in sweeps[method]]
    rows = []
    with tqdm(total=len(args.moduli) * (1 + len(runs)), unit="run") as bar:
        for modulus in args.moduli:
            reference = run_once(modulus, args.window, rk45(args.reference_rtol) if args.reference == "rk45"
                                 else implicit(args.reference_step))
            bar.update()
            for method, setting, overrides in runs:
                result = run_once(modulus, args.window, overrides)
                rows.append({
                    "young_modulus_pa": modulus, "method": method, "setting": setting,
                    "wall_s": result["wall_s"], "steps": result["steps"],
                    "kinetic_energy_error": abs(result["kinetic"] - reference["kinetic"]) / reference["kinetic"],
                    "position_error_m": float(np.linalg.norm(result["com"] - reference["com"])),
                    "ledger_balance_j": result["balance"], "reference_wall_s": reference["wall_s"],
                })
                bar.update()
    write_csv(rows, args.out / "work_precision.csv")
    print_table(rows, [("E [Pa]", "young_modulus_pa", ".0e"), ("method", "method", "s"), ("step or rtol", "setting", "g"),
                       ("wall [s]", "wall_s", ".2f"), ("KE error", "kinetic_energy_error", ".1e"),
                       ("position error [m]", "position_error_m", ".1e")])
    plot(rows, args.out / "work_precision.png")
    return 0


def plot(rows: list[dict], path: Path) -> None:
    plt = pyplot()

    moduli = sorted({r["young_modulus_pa"] for r in rows})
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5))
    for modulus in moduli:
        for method, marker in (("kick-drift", "o-"), ("rk45", "s--"), ("implicit", "D-.")):
            pts = sorted((r["wall_s"], r["kinetic_energy_error"], r["position_error_m"]) for r in rows
                         if r["young_modulus_pa"] == modulus and r["method"] == method)
            if not pts:
                continue
            wall, ke, pos = zip(*pts)
            label = f"{method}, E = {modulus:.0e} Pa"
            axes[0].loglog(wall, ke, marker, label=label)
            axes[1].loglog(wall, pos, marker, label=label)
    axes[0].set_ylabel("relative error of the rebound kinetic energy")
    axes[1].set_ylabel("centre-of-mass position error [m]")
    for ax in axes:
        ax.set_xlabel("wall time [s]")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle("work-precision, release through the first rebound")
    fig.tight_layout()
    fig.savefig(path, dpi=120)


if __name__ == "__main__":
    raise SystemExit(main())
