#!/usr/bin/env python
"""Run a landing scene and print its landing metrics.

    python scripts/land.py --config configs/paper_silicone.yaml [--until SECONDS] [--json]
    python scripts/land.py --config configs/paper_silicone.yaml --shape Bennu-Radar.obj
    python scripts/land.py --until 12 --rerun landing.rrd        # then: rerun landing.rrd

Metrics (definitions in flexland_env/dynamics/metrics.py): first contact time and point,
later contact times, rebound kinetic energy after the first contact and the escape energy
at the site, rest time, drift from the first contact point to the rest point, overturned,
plus the energy ledger at the end.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

from flexland_env.config import ConfigError, load_scene, parse_set  # parse_set: the scripts' --set parser
from flexland_env.dynamics import SimulationError, Simulator


def plot_landing(sim: Simulator, path: str) -> None:
    """Height above the surface, displacement of the centre of mass and the energy terms against time."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise SystemExit("--plot needs matplotlib: pip install -e '.[viz]'") from None
    from _figures import plot_height_and_displacement  # scripts/ is on the path when land.py runs

    samples = sim.samples()
    t, com = samples["time"], samples["com"]
    height = -sim.asteroid.surface.query(com).depth
    fig, axes = plt.subplots(3, 1, figsize=(8, 9), sharex=True)
    plot_height_and_displacement(axes[:2], t, height, com)
    axes[2].plot(t, samples["kinetic"], label="kinetic (rotating frame)")
    axes[2].plot(t, samples["material_dissipation"], label="material dissipation")
    axes[2].plot(t, samples["collision_dissipation"], label="collision dissipation")
    axes[2].set_ylabel("energy [J]")
    axes[2].set_xlabel("time [s]")
    axes[2].legend()
    for start in [e[1] for e in sim.events if e[0] > 0]:
        for ax in axes:
            ax.axvline(start, color="0.8", lw=0.5, zorder=0)
    body = sim.asteroid.shape.name + (" (synthetic)" if sim.asteroid.shape.synthetic else "")
    fig.suptitle(f"{sim.scene.name}: {sim.probe.material.name} chassis on {body}")
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--config", default="configs/paper_silicone.yaml", help="scene YAML (default: %(default)s)")
    parser.add_argument("--until", type=float, help="simulated seconds (default: the scene's duration)")
    parser.add_argument("--shape", help="shape model file for the asteroid (km), e.g. Bennu-Radar.obj")
    parser.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                        help="override a scene field, e.g. --set probe.material=steel (repeatable)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--plot", metavar="FILE.png", help="write a figure: height, displacement, energies vs time")
    parser.add_argument("--rerun", metavar="FILE.rrd", help="write a rerun recording of the run (open it: rerun FILE.rrd)")
    parser.add_argument("--rerun-every", type=float, metavar="SECONDS",
                        help="simulated seconds between recorded frames (default: the scene's sample interval)")
    args = parser.parse_args(argv)
    if args.rerun_every is not None and not args.rerun_every > 0:
        parser.error(f"--rerun-every {args.rerun_every}: must be a positive number of seconds")

    try:
        overrides = parse_set(args.set)
    except ConfigError as exc:
        parser.error(str(exc))
    if args.shape:
        overrides["asteroid.shape_file"] = args.shape
    try:
        scene = load_scene(args.config, overrides)
        started = time.perf_counter()
        sim = Simulator(scene)
        built = time.perf_counter()
        progress = not args.no_progress and not args.json
        if args.rerun:
            from flexland_env.recording import Recording, run_recorded

            with Recording(args.rerun, sim) as recording:
                run_recorded(sim, recording, args.until, args.rerun_every, progress=progress)
        else:
            sim.run(args.until, progress=progress)
    except (ConfigError, ImportError, FileNotFoundError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except SimulationError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 3
    finished = time.perf_counter()
    metrics = sim.metrics().as_dict()
    ledger = sim.ledger().as_dict()
    free = getattr(sim.integrator, "free", None)  # kick-drift's damped kicks clear of the surface
    report = {
        "scene": scene.name,
        "asteroid": sim.asteroid.shape.name + (" (SYNTHETIC built-in body)" if sim.asteroid.shape.synthetic else ""),
        "material": sim.probe.material.name,
        "integrator": sim.integrator.name,
        "dt": sim.dt,
        "steps": sim.integrator.steps,
        "free_dt": free.dt if free else None,
        "free_steps": free.steps if free else 0,
        "fast_path_s": sim.flight_time,
        "build_seconds": built - started,
        "run_seconds": finished - built,
        "metrics": metrics,
        "ledger": ledger,
    }
    if args.plot:
        plot_landing(sim, args.plot)
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        print(f"scene {report['scene']} on {report['asteroid']}, chassis {report['material']}, "
              f"{report['integrator']} dt={'adaptive' if sim.dt is None else f'{sim.dt:.3g} s'}, {report['steps']} steps"
              + (f" and {report['free_steps']} damped kicks of {report['free_dt']:.3g} s" if free else "")
              + f", fast path {report['fast_path_s']:.1f} s, in {report['run_seconds']:.1f} s")
        for key, value in metrics.items():
            print(f"  {key:24s} {value}")
        print(f"  {'ledger balance [J]':24s} {ledger['balance']:.3e} (mechanical {ledger['mechanical']:.4f} J)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
