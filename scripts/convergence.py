#!/usr/bin/env python
"""Chassis convergence study: the landing's answers against the chassis mesh's edge length, and their cost.

    python scripts/convergence.py --quick                       # coarse edges, silicone only, a few CPU minutes
    python scripts/convergence.py --write-table                 # the full study; writes the package's table
    python scripts/convergence.py --moduli 1e6 --edges 0.4 0.2 0.1 --scenes drop
    python scripts/convergence.py --plot a.csv b.csv --write-table   # merge CSVs, redraw, rewrite the table

Scenes (``--scenes``):

* ``drop``: the chassis flat over the site's tangent plane, its mid-surface 5 cm up (the blocks' bottoms
  1.55 cm above the plane), falling at 0.5 m/s, the site's uniform gravity, for 2 s
  (:func:`flexland_env.dynamics.scenarios.flat_drop`);
* ``paper``: the paper's scene (``configs/paper_silicone.yaml``) from release through the first contact and
  rebound, to 11.2 s (first contact at 9.82 s; the contact spell counts as ended after 1 s without contact).

Each run changes the chassis' Young's modulus (``--moduli``; density, Poisson ratio and loss time stay the
elastomer's, the chassis weighs 44 kg in every case), the edge length (``--edges``), the bending model
(``--bending``: ``hinge``, ``koiter`` with ``probe.midedge: director``, ``koiter-average`` with ``average``) and
the contact law (``--laws``, ``contact.law``; one the configuration does not accept is refused). The integrator is the scene's
default (kick-drift near the surface, the damped kick and the fast path clear of it), or for moduli of at
least ``--implicit-from`` the implicit scheme at ``--implicit-dt`` near and in contact.

Measured per run: the rebound kinetic energy (when the first contact spell ends) and the centre of mass'
part of it, the material and the collision dissipation at the run's end, the peak elastic (membrane +
bending) energy (read every ``--chunk`` s through the contact), the first spell's duration, and the CPU time
of the run (``time.process_time``, after an untimed run of the 0.4 m edge in the same process compiled
what it calls). Errors are against the finest edge measured for the same scene, modulus, bending model and
contact law: relative for the rebound energies, the peak elastic energy and the contact duration; the
dissipations relative to the reference's total dissipation. ``error`` is the largest of them.

Writes ``convergence.csv`` and ``convergence.png`` in ``--out``; with ``--write-table`` the table that
``probe.edge_length: auto`` picks from (``flexland_env/probe/convergence_table.csv``: per scene, modulus,
bending model, contact law and edge, the error and the reference edge).
"""

from __future__ import annotations

import argparse
import csv
import math
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from flexland_env.config import ConfigError, load_scene
from flexland_env.dynamics import SimulationError, Simulator
from flexland_env.dynamics.metrics import contact_spells
from flexland_env.dynamics.scenarios import flat_drop
from flexland_env import plotting
from flexland_env.plotting import print_table, pyplot, write_csv
from flexland_env.probe.convergence import TABLE, TABLE_COLUMNS

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "configs" / "paper_silicone.yaml"
EDGES = (0.4, 0.3, 0.2, 0.15, 0.1, 0.07, 0.05)
QUICK_EDGES = (0.4, 0.3, 0.2, 0.15, 0.1)
MODULI = (1e6, 1e7, 1e8)
SCENES = ("drop", "paper")
#: scene -> (end of the run [s], the window [s] read every chunk: the contact and the rebound).
TIMING = {"drop": (2.0, (0.0, 0.6)), "paper": (11.2, (9.7, 10.5))}
#: measured quantity -> what its error is relative to ("self": its reference value; "dissipated": the
#: reference's material + collision dissipation).
QUANTITIES = {"rebound_kinetic_energy_j": "self", "rebound_com_kinetic_energy_j": "self",
              "material_dissipation_j": "dissipated", "collision_dissipation_j": "dissipated",
              "peak_elastic_energy_j": "self", "contact_duration_s": "self"}
#: the energy budget's quantities (the chart's third panel).
BUDGET = ("material_dissipation_j", "collision_dissipation_j", "peak_elastic_energy_j")
#: the bending models of the study: ``probe.bending`` with, for the Koiter bending, its ``probe.midedge``
#: variant (the names of :func:`flexland_env.probe.convergence.bending_variant`).
BENDINGS = {"hinge": {"probe.bending": "hinge"},
            "koiter": {"probe.bending": "koiter", "probe.midedge": "director"},
            "koiter-average": {"probe.bending": "koiter", "probe.midedge": "average"}}


def model_overrides(bending: str, law: str) -> dict:
    """The overrides selecting the bending model ``bending`` (a key of :data:`BENDINGS`) and contact law ``law``
    (``contact.law``); a ConfigError for a law the configuration does not accept."""
    overrides = {**BENDINGS[bending], "contact.law": law}
    load_scene(None, overrides)
    return overrides


def scene_for(scene: str, edge: float, modulus: float, models: dict, implicit: tuple[float, float]):
    """(scene config, end time [s], chunked window [s]) of one run."""
    base = {"probe.edge_length": edge, "probe.material": modulus, **models}
    if modulus >= implicit[0]:
        base.update({"integrator.method": "implicit", "integrator.contact_dt": implicit[1]})
    if scene == "drop":
        config = load_scene(None, {**base, **flat_drop(base, 0.05, 0.5)})
    else:
        config = load_scene(PAPER, base)
    return config, *TIMING[scene]


def measure(config, until: float, window: tuple[float, float], chunk: float) -> dict:
    """Run one scene and read what the study compares (see the module docstring)."""
    sim = Simulator(config)
    start = time.process_time()
    if window[0] > 0:
        sim.advance(window[0])
    peak, reads = 0.0, []
    t = window[0]
    while t < window[1] - 1e-12:
        t = min(window[1], t + chunk)
        sim.advance(t)
        ledger = sim.ledger()
        peak = max(peak, ledger.membrane + ledger.bending)
        reads.append((sim.state.time, sim.centre_of_mass()[1].copy()))
    sim.advance(until)
    cpu = time.process_time() - start
    spells = contact_spells(sim.events)
    if not spells or spells[0][1] is None:
        raise SimulationError(sim.state.time, "the first contact spell did not end within the run")
    begin, end, _, last = spells[0]
    after = next((v for t, v in reads if t >= end), None)
    if after is None:
        raise SimulationError(end, f"the first contact spell ended after the chunked window {window} s")
    ledger = sim.ledger()
    return {"cpu_s": cpu, "steps": sim.integrator.steps, "vertices": sim.probe.n_vertices,
            "rebound_kinetic_energy_j": float(sim.events[last][3]),
            "rebound_com_kinetic_energy_j": 0.5 * sim.probe.total_mass * float(after @ after),
            "material_dissipation_j": ledger.material_dissipation,
            "collision_dissipation_j": ledger.collision_dissipation, "peak_elastic_energy_j": peak,
            "contact_duration_s": end - begin, "contact_spells": len(spells), "ledger_balance_j": ledger.balance}


def add_errors(rows: list[dict]) -> list[dict]:
    """Each run's errors against the finest edge of its scene, modulus, bending model and contact law."""
    done = [r for r in rows if r["status"] == "ok"]
    for r in rows:
        group = [g for g in done if all(g[k] == r[k] for k in ("scene", "young_modulus_pa", "bending", "contact_law"))]
        if r["status"] != "ok" or not group:
            continue
        ref = min(group, key=lambda g: g["edge_length_m"])
        dissipated = ref["material_dissipation_j"] + ref["collision_dissipation_j"]
        errors = {}
        for name, relative_to in QUANTITIES.items():
            scale = abs(ref[name]) if relative_to == "self" else dissipated
            errors[f"{name}_error"] = abs(r[name] - ref[name]) / scale
        r.update(errors, reference_edge_m=ref["edge_length_m"], error=max(errors.values()))
    return rows


def write_table(rows: list[dict], path: Path) -> None:
    """The picker's table: the rows with an error (their reference measured), in ``TABLE_COLUMNS``."""
    kept = [{k: r[k] for k in TABLE_COLUMNS} for r in rows if r["status"] == "ok" and "error" in r]
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=TABLE_COLUMNS)
        writer.writeheader()
        writer.writerows(kept)


def read_csv(path: Path) -> list[dict]:
    """Rows of a study CSV, numbers as floats, empty cells left out."""
    return plotting.read_csv(path, ("scene", "bending", "contact_law", "method", "status"), drop_empty=True)


def plot(rows: list[dict], path: Path, tolerance: float) -> None:
    """Rebound kinetic energy, the largest error, the energy budget's largest error (dissipations, peak elastic
    energy) and the CPU time against the edge length, a line per scene, modulus, bending model and law."""
    plt = pyplot()
    fig, axes = plt.subplots(1, 4, figsize=(21, 5.2))
    done = [r for r in rows if r["status"] == "ok"]
    groups = sorted({(r["scene"], r["young_modulus_pa"], r["bending"], r["contact_law"]) for r in done})
    for i, key in enumerate(groups):
        mine = sorted((r for r in done if (r["scene"], r["young_modulus_pa"], r["bending"], r["contact_law"]) == key),
                      key=lambda r: r["edge_length_m"])
        edges = [r["edge_length_m"] for r in mine]
        style = {"color": f"C{i % 10}", "marker": "o" if key[0] == "drop" else "s",
                 "ls": "-" if key[0] == "drop" else "--",
                 "label": f"{key[0]}, E = {key[1]:.0e} Pa, {key[2]}, {key[3]}"}
        axes[0].plot(edges, [r["rebound_kinetic_energy_j"] for r in mine], **style)
        with_error = [r for r in mine if r["edge_length_m"] > r["reference_edge_m"]]
        axes[1].loglog([r["edge_length_m"] for r in with_error], [max(r["error"], 1e-6) for r in with_error], **style)
        budget = [max(r[f"{name}_error"] for name in BUDGET) for r in with_error]
        axes[2].loglog([r["edge_length_m"] for r in with_error], [max(b, 1e-6) for b in budget], **style)
        axes[3].loglog(edges, [r["cpu_s"] for r in mine], **style)
    for ax in axes[1:3]:
        ax.axhline(tolerance, color="k", ls=":", lw=1, label=f"probe.tolerance default ({tolerance:g})")
    axes[0].set_ylabel("rebound kinetic energy [J]")
    axes[1].set_ylabel("largest relative error against the finest edge")
    axes[2].set_ylabel("largest error of the dissipations and the peak elastic energy")
    axes[3].set_ylabel("CPU time of the run [s]")
    for ax in axes:
        ax.set_xlabel("chassis edge length [m]")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_xscale("log")
    axes[0].legend(fontsize=6.5)
    axes[1].legend(fontsize=6.5)
    fig.suptitle("chassis convergence: flat drop on a plane (0.5 m/s, 2 s) and the paper's first contact")
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--edges", type=float, nargs="+", help=f"edge lengths [m] (default {list(EDGES)})")
    parser.add_argument("--moduli", type=float, nargs="+", help=f"chassis Young's moduli [Pa] (default {list(MODULI)})")
    parser.add_argument("--scenes", nargs="+", choices=SCENES, default=list(SCENES), help="scenes (default both)")
    parser.add_argument("--bending", nargs="+", default=["hinge", "koiter", "koiter-average"], choices=sorted(BENDINGS),
                        help="bending models: probe.bending, and for koiter its probe.midedge (koiter: director, "
                             "koiter-average: average)")
    parser.add_argument("--laws", nargs="+", default=["per_point", "area"], help="contact laws (contact.law)")
    parser.add_argument("--quick", action="store_true",
                        help=f"edges {list(QUICK_EDGES)} and 1 MPa only (unless --edges / --moduli say otherwise)")
    parser.add_argument("--implicit-from", type=float, default=1e8,
                        help="moduli [Pa] from this on run the implicit scheme near and in contact (default %(default)g)")
    parser.add_argument("--implicit-dt", type=float, default=1.25e-4,
                        help="the implicit scheme's step near and in contact [s] (default %(default)g)")
    parser.add_argument("--chunk", type=float, default=2e-3, help="read interval through the contact [s] (default %(default)g)")
    parser.add_argument("--tolerance", type=float, default=0.05, help="the tolerance line on the chart (default %(default)g)")
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "figures", help="folder for the CSV and PNG")
    parser.add_argument("--write-table", action="store_true", help=f"write the picker's table ({TABLE.name} in the package)")
    parser.add_argument("--plot", type=Path, nargs="+", help="only merge these CSVs into --out's CSV and redraw")
    args = parser.parse_args(argv)
    if args.plot:
        rows = add_errors([r for p in args.plot for r in read_csv(p)])
    else:
        edges = sorted(args.edges or (QUICK_EDGES if args.quick else EDGES), reverse=True)
        moduli = args.moduli or ((1e6,) if args.quick else MODULI)
        if not all(0.02 <= e <= 0.5 for e in edges) or not all(m > 0 for m in moduli):
            parser.error(f"--edges {edges} must lie in [0.02, 0.5] m and --moduli {moduli} be positive")
        combos = []
        for bending in args.bending:
            for law in args.laws:
                try:
                    combos.append((bending, law, model_overrides(bending, law)))
                except ConfigError as error:
                    parser.error(f"--laws {law!r}: {error}")
        rows = []
        runs = [(s, m, c, e) for s in args.scenes for m in moduli for c in combos for e in edges]
        warmed = set()
        with tqdm(runs, unit="run") as bar:
            for scene, modulus, (bending, law, models), edge in bar:
                bar.set_postfix_str(f"{scene} E={modulus:.0e} {bending} {law} {edge} m")
                implicit = (args.implicit_from, args.implicit_dt)
                key = (scene, modulus >= args.implicit_from, bending, law)
                if key not in warmed:  # compile what this kind of run calls, untimed
                    measure(*scene_for(scene, max(EDGES), modulus, models, implicit), args.chunk)
                    warmed.add(key)
                row = {"scene": scene, "young_modulus_pa": modulus, "bending": bending, "contact_law": law,
                       "edge_length_m": edge, "method": "implicit" if modulus >= args.implicit_from else "default"}
                try:
                    rows.append({**row, "status": "ok", **measure(*scene_for(scene, edge, modulus, models, implicit),
                                                                  args.chunk)})
                except SimulationError as error:
                    rows.append({**row, "status": f"failed: {error}"})
        add_errors(rows)
    args.out.mkdir(parents=True, exist_ok=True)
    write_csv(rows, args.out / "convergence.csv")
    print_table(rows, [("scene", "scene", "s"), ("E [Pa]", "young_modulus_pa", ".0e"), ("bending", "bending", "s"),
                       ("law", "contact_law", "s"), ("edge [m]", "edge_length_m", "g"), ("CPU [s]", "cpu_s", ".3g"),
                       ("rebound KE [J]", "rebound_kinetic_energy_j", ".4f"),
                       ("COM KE [J]", "rebound_com_kinetic_energy_j", ".4f"),
                       ("material [J]", "material_dissipation_j", ".3f"),
                       ("collision [J]", "collision_dissipation_j", ".3f"),
                       ("peak elastic [J]", "peak_elastic_energy_j", ".4f"), ("contact [s]", "contact_duration_s", ".4f"),
                       ("error", "error", ".2e"), ("status", "status", "s")])
    plot(rows, args.out / "convergence.png", args.tolerance)
    if args.write_table:
        write_table(rows, TABLE)
        print(f"wrote {TABLE}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
