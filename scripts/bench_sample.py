#!/usr/bin/env python
"""Per-sample CPU cost of ``Simulator.advance`` on the fast path in flight, one JSON object out.

    python scripts/bench_sample.py [--config SCENE] [--start S] [--samples N] [--profile]
    python scripts/bench_sample.py --compare PATH_A PATH_B [--rounds K]

Runs the scene to ``--start`` seconds (the numba kernels warm, the probe on the path after the
paper landing's lift-off), then times ``sim.advance(t + interval)`` for ``--samples`` samples
(process time, one sample each) and reports the median and mean [ms]. ``--profile`` prints the
cProfile table of the timed samples to stderr. ``--compare`` runs the measurement in
subprocesses with ``PYTHONPATH`` set to each of the given source trees in turn, ``--rounds``
times alternated, and reports each tree's per-round medians, their median and the ratio of the
first tree's to the second's in every round (so a noisy machine slows both alike).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path


def measure(config: str, start: float, samples: int, profile: bool) -> dict:
    """Median and mean CPU time [ms] of one sample on the path (see the module docstring)."""
    import numpy as np

    import flexland_env
    from flexland_env.dynamics import Simulator

    sim = Simulator(config)
    interval = sim.scene.simulation.sample_interval
    while sim.state.time < start - 1e-9:
        sim.advance(sim.state.time + interval)
    if sim.flight is None:
        raise SystemExit(f"the probe is not on the fast path at t = {sim.state.time:.2f} s: choose another --start")
    profiler = None
    if profile:
        import cProfile

        profiler = cProfile.Profile()
        profiler.enable()
    times = []
    for _ in range(samples):
        before = time.process_time()
        sim.advance(sim.state.time + interval)
        times.append(time.process_time() - before)
    if profiler is not None:
        import pstats

        profiler.disable()
        pstats.Stats(profiler, stream=sys.stderr).sort_stats("tottime").print_stats(25)
    return {"source": str(Path(flexland_env.__file__).parent), "config": config, "start_s": start,
            "samples": samples, "median_ms": 1e3 * float(np.median(times)), "mean_ms": 1e3 * float(np.mean(times)),
            "on_path_at_end": sim.flight is not None}


def compare(trees: list[str], rounds: int, passed: list[str]) -> dict:
    """The measurement in subprocesses, one per tree and round, alternated."""
    medians: dict[str, list[float]] = {tree: [] for tree in trees}
    for _ in range(rounds):
        for tree in trees:
            env = dict(os.environ, PYTHONPATH=str(Path(tree).resolve()))
            out = subprocess.run([sys.executable, __file__, *passed], env=env, cwd=tree, capture_output=True,
                                 text=True, check=True).stdout
            medians[tree].append(json.loads(out)["median_ms"])
    result = {tree: {"median_ms_per_round": values, "median_ms": statistics.median(values)}
              for tree, values in medians.items()}
    if len(trees) == 2:
        ratios = [a / b for a, b in zip(*medians.values())]
        result["ratio_first_to_second_per_round"] = ratios
        result["ratio_first_to_second_median"] = statistics.median(ratios)
    return result


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--config", default="configs/paper_silicone.yaml", help="scene YAML (relative to the tree)")
    parser.add_argument("--start", type=float, default=14.0, help="simulated time [s] where the timing starts")
    parser.add_argument("--samples", type=int, default=300, help="samples timed")
    parser.add_argument("--profile", action="store_true", help="cProfile table of the timed samples on stderr")
    parser.add_argument("--compare", nargs="+", metavar="TREE", help="source trees to alternate (subprocesses)")
    parser.add_argument("--rounds", type=int, default=5, help="alternations with --compare")
    args = parser.parse_args(argv)
    if args.compare:
        passed = ["--config", args.config, "--start", str(args.start), "--samples", str(args.samples)]
        result = compare(args.compare, args.rounds, passed)
    else:
        result = measure(args.config, args.start, args.samples, args.profile)
    print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
