"""The landing benchmarks, ratios measured in one run.

* ``landing``: the paper's silicone landing at the default fidelity (fast path on), on the scene's own body
  (the Bennu radar model), CPU time
  for ``--duration`` simulated seconds, the real-time factor, and where the full model's
  time went (the simulated spans off the fast path);
* ``rebound``: release through the first rebound (``--window`` s) with the default
  configuration (kick-drift with the damped kick clear of the surface, fast path on), with
  kick-drift with the fast path off, and with
  the paper's method (scipy RK45 at ``--rtol``, same model, fast path off, as the paper has
  none); their CPU times, speed ratios, and their errors against the work-precision chart's
  reference (``--reference``: the silicone row of ``scripts/work_precision.py``'s CSV): the
  relative error of the rebound kinetic energy and the centre of mass' distance at the
  reference's end time;
* ``steel``: the steel-chassis probe over the same window, on the rigid rung and on the
  flexible chassis with the implicit scheme at ``--steel-step``, their real-time factors.
``rebound`` and ``steel`` run on the body of the work-precision chart and its reference
(``REFERENCE_BODY``, the synthetic body), whatever the scene's own.
Each run is preceded by a short warm-up so compilation is not timed (the landing by one untimed landing: kernels
first called late in it, the damped kick's and the ring-down's, would otherwise load inside the timing); times are CPU seconds
(``time.process_time``) with the wall seconds beside them.
"""

from __future__ import annotations

import argparse
import csv
import time
from pathlib import Path

import numpy as np

from flexland_env.config import load_scene
from flexland_env.dynamics import Simulator
from flexland_env.resources import PACKAGE

SCENE = "paper_silicone"
#: the body of the work-precision chart (``scripts/work_precision.py``) and so of its reference, which the
#: ``rebound`` runs are measured against (and of the ``steel`` runs beside them).
REFERENCE_BODY = {"asteroid.shape": "synthetic-bennu-top"}
REFERENCE = PACKAGE.parent / "docs" / "figures" / "work_precision.csv"  # in a checkout


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--config", default=SCENE, help="scene YAML (default %(default)s)")
    parser.add_argument("--duration", type=float, default=360.0, help="landing length [s] (default %(default)s)")
    parser.add_argument("--window", type=float, default=12.0, help="release through first rebound [s]")
    parser.add_argument("--rtol", type=float, default=1e-4, help="RK45 relative tolerance (default %(default)s; "
                        "atol = rtol * 1e-3 m)")
    parser.add_argument("--reference", type=Path, default=REFERENCE,
                        help="work-precision CSV whose 1 MPa reference row the rebound runs are checked against")
    parser.add_argument("--steel-step", type=float, default=1e-3, help="implicit step of the flexible steel run [s]")
    parser.add_argument("--skip", nargs="*", default=[], choices=["landing", "rebound", "steel"],
                        help="parts to leave out")


def warm_simulator(config: str, overrides: dict, through: float = 0.0) -> Simulator:
    """A new simulator after short compiling runs of three others: one as configured, one with the fast path off
    and one with the damped kick off too (else the fast path or the damped kick takes the warm-up's few steps and
    the full model's kick-drift compiles inside the timing); with ``through`` [s] > 0 the configured one then runs
    on to that time, so that the kernels only a landing's later phases call (the damped kick's, the ring-down's)
    are compiled too (a kernel's first call in a process loads its machine code from numba's cache: on the paper
    landing 0.1 s for five kernels, which the short warm-up left inside the timing)."""
    for warm_up in ({}, {"integrator.fast_flight": False}, {"integrator.fast_flight": False, "integrator.free_dt": None}):
        warm = Simulator(load_scene(config, {**overrides, **warm_up}))
        warm.advance(2 * (warm.dt or 1e-4))
        if through > 0.0 and not warm_up:
            warm.run(through)
    return Simulator(load_scene(config, overrides))


def _timed(sim: Simulator, until: float) -> tuple[float, float]:
    """Run ``sim`` to ``until`` [s]; (CPU, wall) seconds."""
    cpu, wall = time.process_time(), time.perf_counter()
    sim.run(until)
    return time.process_time() - cpu, time.perf_counter() - wall


def _steps(sim: Simulator) -> dict:
    """The integrator's step counts: its own steps and (kick-drift) the damped kicks clear of the surface."""
    free = sim.ring_down
    return {"steps": sim.integrator.steps, "damped_kicks": free.steps if free else 0,
            "damped_kick_dt": free.dt if free else None}


def _reference(path: Path) -> dict:
    """The 1 MPa reference of the work-precision CSV: rebound energy [J], end time [s], centre of mass [m]."""
    if not path.exists():
        raise FileNotFoundError(f"--reference {path} does not exist: run scripts/work_precision.py first")
    with open(path) as handle:
        rows = [r for r in csv.DictReader(handle) if r["method"] == "reference" and float(r["young_modulus_pa"]) == 1e6]
    if not rows:
        raise ValueError(f"--reference {path} has no reference row for a 1e6 Pa chassis")
    r = rows[0]
    return {"setting": r["setting"], "rebound": float(r["rebound_kinetic_energy_j"]), "end": float(r["end_time_s"]),
            "com": np.array([float(r["com_x_m"]), float(r["com_y_m"]), float(r["com_z_m"])])}


def _rebound_run(config: str, overrides: dict, window: float, reference: dict) -> dict:
    """Release through the first rebound; cost, rebound energy and errors against ``reference``."""
    sim = warm_simulator(config, overrides)
    cpu, wall = _timed(sim, reference["end"])
    com = sim.centre_of_mass()[0]
    more_cpu, more_wall = _timed(sim, window)
    rebound = sim.metrics().rebound_kinetic_energy
    return {"cpu_s": cpu + more_cpu, "wall_s": wall + more_wall, **_steps(sim),
            "fast_path_s": sim.flight_time, "rebound_kinetic_energy": rebound,
            "rebound_error": abs(rebound - reference["rebound"]) / reference["rebound"],
            "position_error_m": float(np.linalg.norm(com - reference["com"]))}


def run(args: argparse.Namespace) -> dict:
    out: dict = {"scene": args.config, "times": "CPU seconds (time.process_time), wall beside"}
    if "landing" not in args.skip:
        sim = warm_simulator(args.config, {}, through=args.duration)  # one untimed landing first
        interval = sim.scene.simulation.sample_interval
        spans, start, cpu, wall = [], None, time.process_time(), time.perf_counter()
        while sim.state.time < args.duration - 1e-9:
            before, flown = sim.state.time, sim.flight_time
            sim.advance(min(args.duration, before + interval))
            full = sim.state.time - before - (sim.flight_time - flown) > 1e-9
            if full and start is None:
                start = before
            elif not full and start is not None:
                spans.append([round(start, 2), round(before, 2)])
                start = None
        cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
        if start is not None:
            spans.append([round(start, 2), round(sim.state.time, 2)])
        metrics = sim.metrics()
        out["landing"] = {"simulated_s": args.duration, "cpu_s": cpu, "wall_s": wall,
                          "real_time_factor": args.duration / cpu, "fast_path_s": sim.flight_time,
                          "full_model_spans_s": spans, **_steps(sim), "dt": sim.dt,
                          "rest_time": metrics.rest_time, "drift": metrics.drift,
                          "rebound_kinetic_energy": metrics.rebound_kinetic_energy}
    if "rebound" not in args.skip:
        reference = _reference(args.reference)
        off = {"integrator.fast_flight": False}
        body = REFERENCE_BODY
        runs = {"default": _rebound_run(args.config, body, args.window, reference),
                "kick_drift_fast_path_off": _rebound_run(args.config, {**body, **off}, args.window, reference),
                "rk45": _rebound_run(args.config, {**body, **off, "integrator.method": "rk45",
                                                   "integrator.rtol": args.rtol, "integrator.atol": args.rtol * 1e-3},
                                     args.window, reference)}
        rk45 = runs["rk45"]
        out["rebound"] = {
            "window_s": args.window, "rk45_rtol": args.rtol, "reference": reference["setting"],
            "reference_rebound_kinetic_energy": reference["rebound"], "reference_end_s": reference["end"], **runs,
            "speed_ratio_default": rk45["cpu_s"] / runs["default"]["cpu_s"],
            "speed_ratio_fast_path_off": rk45["cpu_s"] / runs["kick_drift_fast_path_off"]["cpu_s"],
            "rk45_at_least_as_accurate_as_default": bool(
                rk45["rebound_error"] <= runs["default"]["rebound_error"]
                and rk45["position_error_m"] <= runs["default"]["position_error_m"]),
        }
    if "steel" not in args.skip:
        out["steel"] = {}
        for name, overrides in (("rigid", {"probe.model": "rigid"}),
                                ("implicit", {"integrator.method": "implicit", "integrator.contact_dt": args.steel_step,
                                              "integrator.unsafe": True})):
            sim = warm_simulator(args.config, {**REFERENCE_BODY, "probe.material": "steel", **overrides})
            cpu, wall = _timed(sim, args.window)
            out["steel"][name] = {"window_s": args.window, "cpu_s": cpu, "wall_s": wall,
                                  "real_time_factor": args.window / cpu, "dt": sim.dt, "steps": sim.integrator.steps,
                                  "rebound_kinetic_energy": sim.metrics().rebound_kinetic_energy}
    return out
