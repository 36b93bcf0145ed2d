"""Run a landing scene and print its landing metrics.

    flexland land [--config paper_silicone] [--until SECONDS] [--set FIELD=VALUE ...] [--json [FILE]]
    flexland land --shape synthetic-bennu-top             # a built-in body instead of the scene's (bennu-radar)
    flexland land --shape model.obj                       # a shape-model file (km)
    flexland land --until 12 --rerun landing.rrd          # then: flexland view landing.rrd

Metrics (definitions in flexland_env/dynamics/metrics.py): first contact time and point, later
contact times, rebound kinetic energy after the first contact and the escape energy at the site,
rest time, drift from the first contact point to the rest point, overturned, plus the energy
ledger at the end. Exit status 3 when the simulation fails numerically (the message says where).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from ..constants import BUILTIN_SHAPES
from . import common

HELP = "run a landing scene and print its landing metrics"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    common.add_config(parser, "scene", "paper_silicone")
    parser.add_argument("--until", type=float, help="simulated seconds (default: the scene's duration)")
    parser.add_argument("--shape", metavar="NAME|FILE", help="the asteroid: a built-in body "
                        f"({', '.join(BUILTIN_SHAPES)}) or a shape-model file (km) (default: the scene's; "
                        "the paper scenes: bennu-radar)")
    common.add_set(parser, "scene", "probe.material=steel")
    common.add_json(parser)
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--plot", metavar="FILE.png", help="write a figure: height, displacement, energies vs time")
    common.add_rerun(parser, "the run")
    parser.add_argument("--rerun-every", type=float, metavar="SECONDS",
                        help="simulated seconds between recorded frames (default: the scene's sample interval)")


def plot_landing(sim, path: str) -> None:
    """Height above the surface, displacement of the centre of mass and the energy terms against time."""
    from ..plotting import plot_height_and_displacement, pyplot

    plt = pyplot()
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
    body = sim.asteroid.shape.label
    fig.suptitle(f"{sim.scene.name}: {sim.probe.material.name} chassis on {body}")
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def run(args: argparse.Namespace) -> int:
    from ..compilation import announce
    from ..config import load_scene
    from ..dynamics import SimulationError, Simulator

    if args.rerun_every is not None and not args.rerun_every > 0:
        raise common.UsageError(f"--rerun-every {args.rerun_every}: must be a positive number of seconds")
    if args.until is not None and not args.until > 0:
        raise common.UsageError(f"--until {args.until}: must be a positive number of seconds")
    overrides = common.overrides(args.set)
    if args.shape:
        if args.shape not in BUILTIN_SHAPES and not Path(args.shape).is_file():
            raise common.UsageError(f"--shape {args.shape}: neither a built-in body ({', '.join(BUILTIN_SHAPES)}) "
                                    "nor a file")
        overrides["asteroid.shape" if args.shape in BUILTIN_SHAPES else "asteroid.shape_file"] = args.shape
    scene = load_scene(args.config, overrides)
    common.check_output(args.json, "--json")
    common.check_matplotlib(args.plot, "--plot")
    common.check_rerun(args.rerun)
    printing_json = args.json == "-"
    progress = not args.no_progress and not printing_json
    announce()
    started = time.perf_counter()
    sim = Simulator(scene)
    built = time.perf_counter()
    try:
        if args.rerun:
            from ..recording import Recording, run_recorded

            with Recording(args.rerun, sim) as recording:
                run_recorded(sim, recording, args.until, args.rerun_every, progress=progress)
        else:
            sim.run(args.until, progress=progress)
    except SimulationError as exc:
        print(f"flexland land: simulation failed: {exc}", file=sys.stderr)
        return 3
    finished = time.perf_counter()
    metrics = sim.metrics().as_dict()
    ledger = sim.ledger().as_dict()
    free = getattr(sim.integrator, "free", None)  # kick-drift's damped kicks clear of the surface
    report = {
        "scene": scene.name,
        "asteroid": sim.asteroid.shape.name,
        "asteroid_source": sim.asteroid.shape.source,
        "asteroid_synthetic": sim.asteroid.shape.synthetic,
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
    common.emit_json(report, args.json)
    if not printing_json:
        step = "adaptive" if sim.dt is None else f"{sim.dt:.3g} s"
        print(f"scene {report['scene']} on {sim.asteroid.shape.label}, chassis {report['material']}, "
              f"{report['integrator']} dt={step}, {report['steps']} steps"
              + (f" and {report['free_steps']} damped kicks of {report['free_dt']:.3g} s" if free else "")
              + f", fast path {report['fast_path_s']:.1f} s, in {report['run_seconds']:.1f} s")
        for key, value in metrics.items():
            print(f"  {key:24s} {value}")
        print(f"  {'ledger balance [J]':24s} {ledger['balance']:.3e} (mechanical {ledger['mechanical']:.4f} J)")
    return 0
