#!/usr/bin/env python
"""Mesh convergence of the contact law: the flexible probe dropped flat onto a plane at several chassis meshes.

    python scripts/contact_convergence.py [--edges 0.15 0.1 0.07 0.05] [--laws area per_point]
                                          [--speed 0.5] [--duration 2] [--damping-mass shared]
                                          [--restitution 0.3] [--output docs/figures/contact_convergence]

Scene: the default scene (silicone chassis, rigid blocks, kick-drift) over the site's tangent plane with the
site's uniform gravity (:func:`flexland_env.dynamics.scenarios.flat_drop`), the chassis mid-surface 6 cm above
the plane (the blocks' bottoms 2.5 cm), falling at ``--speed`` [m/s], run ``--duration`` [s]. For each contact
law (``contact.law``) and chassis edge length (``probe.edge_length``): the first-rebound kinetic energy, the
total normal stiffness and damping of the patch a flat drop lands on (the three blocks' footprints, on a
plane: sum K_i and sum 2 zeta sqrt(K_i m_i)), the whole chassis' stiffness, the collision and material
(Kelvin-Voigt) dissipation at the end and the material dissipation at the first lift-off, the step and the
wall time. Writes ``docs/figures/contact_convergence.csv``
and ``.png`` and prints the table.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from flexland_env.config import load_scene  # noqa: E402
from flexland_env.dynamics import Simulator  # noqa: E402
from flexland_env.dynamics.metrics import contact_spells  # noqa: E402
from flexland_env.dynamics.scenarios import flat_drop  # noqa: E402
from flexland_env.dynamics.stability import plane_contact_stiffness  # noqa: E402
from flexland_env.plotting import print_table, pyplot, write_csv  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
FIGURES = ROOT / "docs" / "figures"
#: the chassis mid-surface's height [m] over the plane at the start (the blocks protrude 34.5 mm below it).
HEIGHT = 0.06


def patch(sim: Simulator) -> dict:
    """The normal stiffness [N/m] and damping [N s/m] on a plane of the footprint points (the patch of a flat
    drop) and the stiffness of every contact point."""
    probe, contact = sim.probe, sim.scene.contact
    footprint = np.zeros(probe.n_points, dtype=bool)
    for vertices in probe.chassis.block_vertices:
        footprint[vertices] = True
    stiffness = plane_contact_stiffness(probe, contact, footprint)
    damping = 2.0 * contact.damping_ratio * np.sqrt(stiffness * probe.contact_mass[footprint])
    every = plane_contact_stiffness(probe, contact, probe.contact_offset >= 0)
    return {"footprint_points": int(footprint.sum()), "patch_stiffness_n_per_m": float(stiffness.sum()),
            "patch_damping_ns_per_m": float(damping.sum()), "chassis_stiffness_n_per_m": float(every.sum())}


def drop(law: str, edge: float, speed: float, duration: float, damping_mass: str, restitution: float) -> dict:
    """One drop (see the module docstring)."""
    base = {"probe.edge_length": edge, "contact.law": law, "contact.damping_mass": damping_mass,
            "contact.restitution": restitution}
    sim = Simulator(load_scene(None, {**base, **flat_drop(base, HEIGHT, speed)}))
    start_kinetic = sim.ledger().kinetic
    start = time.perf_counter()
    sim.run(duration)
    wall = time.perf_counter() - start
    ledger, metrics, samples = sim.ledger(), sim.metrics(), sim.samples()
    spells = contact_spells(sim.events)
    lift_off = spells[0][1] if spells and spells[0][1] is not None else float("nan")
    return {"law": law, "edge_m": edge, "points": sim.probe.n_vertices, **patch(sim), "dt_s": sim.integrator.dt,
            "impact_kinetic_j": start_kinetic,
            "rebound_kinetic_j": float("nan") if metrics.rebound_kinetic_energy is None
            else metrics.rebound_kinetic_energy,
            "collision_dissipation_j": ledger.collision_dissipation,
            "material_dissipation_j": ledger.material_dissipation,
            "material_at_lift_off_j": float(np.interp(lift_off, samples["time"], samples["material_dissipation"])),
            "lift_off_s": lift_off, "balance_j": ledger.balance, "wall_s": wall}


def plot(rows: list[dict], path: Path) -> None:
    """Rebound energy, patch stiffness and the dissipation split against the edge length, per law."""
    plt = pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    for law in dict.fromkeys(r["law"] for r in rows):
        mine = [r for r in rows if r["law"] == law]
        edge = [r["edge_m"] for r in mine]
        axes[0].plot(edge, [r["rebound_kinetic_j"] for r in mine], "o-", label=law)
        axes[1].plot(edge, [r["patch_stiffness_n_per_m"] for r in mine], "o-", label=law)
        axes[2].plot(edge, [r["material_dissipation_j"] for r in mine], "o-", label=f"{law}: material")
        axes[2].plot(edge, [r["collision_dissipation_j"] for r in mine], "s--", label=f"{law}: collision")
    for ax, label in zip(axes, ("first-rebound kinetic energy [J]", "footprint patch stiffness [N/m]",
                                "dissipation at the end [J]")):
        ax.set_xlabel("chassis edge length [m]")
        ax.set_ylabel(label)
        ax.invert_xaxis()
        ax.legend(fontsize=8)
    axes[1].set_yscale("log")
    fig.suptitle("flat drop of the flexible probe onto a plane: contact.law against the mesh")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--edges", type=float, nargs="+", default=[0.15, 0.1, 0.07, 0.05],
                        help="chassis edge lengths [m] (default 0.15 0.1 0.07 0.05)")
    parser.add_argument("--laws", nargs="+", default=["area", "per_point"], help="contact laws (default both)")
    parser.add_argument("--speed", type=float, default=0.5, help="impact speed [m/s] (default 0.5)")
    parser.add_argument("--duration", type=float, default=2.0, help="simulated time [s] (default 2)")
    parser.add_argument("--damping-mass", default="shared", help="contact.damping_mass (default shared)")
    parser.add_argument("--restitution", type=float, default=0.3, help="contact.restitution (default 0.3)")
    parser.add_argument("--output", type=Path, default=FIGURES / "contact_convergence",
                        help="CSV and PNG path without suffix (default docs/figures/contact_convergence)")
    args = parser.parse_args(argv)
    cases = [(law, edge) for law in args.laws for edge in args.edges]
    rows = [drop(law, edge, args.speed, args.duration, args.damping_mass, args.restitution)
            for law, edge in tqdm(cases, desc="drops", unit="drop")]
    write_csv(rows, args.output.with_suffix(".csv"))
    plot(rows, args.output.with_suffix(".png"))
    print_table(rows, [("law", "law", "s"), ("edge [m]", "edge_m", ".2f"), ("points", "points", "d"),
                       ("footprint points", "footprint_points", "d"),
                       ("patch K [N/m]", "patch_stiffness_n_per_m", ".3e"),
                       ("patch C [N s/m]", "patch_damping_ns_per_m", ".3e"),
                       ("chassis K [N/m]", "chassis_stiffness_n_per_m", ".3e"), ("dt [s]", "dt_s", ".2e"),
                       ("rebound KE [J]", "rebound_kinetic_j", ".3f"),
                       ("collision [J]", "collision_dissipation_j", ".3f"),
                       ("material [J]", "material_dissipation_j", ".3f"),
                       ("material at lift-off [J]", "material_at_lift_off_j", ".3f"), ("wall [s]", "wall_s", ".0f")])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
