#!/usr/bin/env python
"""Cost of rerun recording: the same run with and without it, alternated, medians; prints one JSON object.

    python scripts/bench_recording.py landing [--config SCENE.yaml] [--until 3] [--repeats 3]
    python scripts/bench_recording.py env [--steps 20] [--repeats 3] [--set scene.probe.model=rigid]

``landing``: ``Simulator.run(until)`` against ``run_recorded`` (a frame per sample) on one simulator,
reset between runs. ``env``: ``--steps`` zero-thrust steps of FlexProbeLanding-v0 (seed 0) bare and
inside ``RerunRecorder``. Reported: median wall and process CPU seconds of each (CPU time, all
threads, is the steadier figure on a shared machine), their ratios, the median wall milliseconds
of one ``Recording.frame`` call, frames, file size, and bytes per frame beyond the
static part (the file of a recording with no frames). An untimed run of the same window first
compiles what the Numba cache does not hold.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import tempfile
import time

import numpy as np
from tqdm import tqdm

from flexland_env.config import parse_set
from flexland_env.recording import Recording, RerunRecorder, run_recorded


class TimedRecording(Recording):
    """A Recording that keeps the wall time of every ``frame`` call [s]."""

    def __init__(self, *args, **kwargs):
        self.frame_seconds: list[float] = []
        super().__init__(*args, **kwargs)

    def frame(self, *args, **kwargs):
        start = time.perf_counter()
        super().frame(*args, **kwargs)
        self.frame_seconds.append(time.perf_counter() - start)


def static_bytes(folder: str, sim, site=None) -> int:
    """Size of a recording holding only the static part (asteroid, site patch, chassis triangles)."""
    path = os.path.join(folder, "static.rrd")
    with Recording(path, sim, site=site):
        pass
    return os.path.getsize(path)


def bench_landing(args, folder: str) -> dict:
    from flexland_env.config import load_scene
    from flexland_env.dynamics import Simulator

    sim = Simulator(load_scene(args.config, parse_set(args.set)))
    initial = sim.scene.initial
    sim.run(args.until)  # compiles what the cache does not hold (also kernels first met at touchdown), untimed
    plain, recorded, frame_ms, path = [], [], [], os.path.join(folder, "landing.rrd")
    for _ in tqdm(range(args.repeats), unit="pair"):
        sim.reset_state(initial)
        start = clocks()
        sim.run(args.until)
        plain.append(clocks() - start)
        sim.reset_state(initial)
        start = clocks()
        with TimedRecording(path, sim) as rec:
            run_recorded(sim, rec, args.until)
        recorded.append(clocks() - start)
        frame_ms.extend(1e3 * np.array(rec.frame_seconds))
    return summary(plain, recorded, frame_ms, rec.frames["landing"], path, static_bytes(folder, sim),
                   scene=sim.scene.name, until=args.until)


def bench_env(args, folder: str) -> dict:
    import gymnasium as gym

    import flexland_env  # noqa: F401  (registers FlexProbeLanding-v0)

    overrides = parse_set(args.set)
    plain, recorded, frame_ms, path = [], [], [], os.path.join(folder, "env.rrd")
    bare = gym.make("FlexProbeLanding-v0", overrides=overrides)
    zero = np.zeros(bare.action_space.shape, dtype=np.float32)

    def steps(env) -> np.ndarray:
        env.reset(seed=0)
        start = clocks()
        for _ in range(args.steps):
            if any(env.step(zero)[2:4]):
                raise SystemExit(f"the episode ended before {args.steps} steps: use fewer --steps")
        return clocks() - start

    steps(bare)  # compiles what the cache does not hold, untimed
    for _ in tqdm(range(args.repeats), unit="pair"):
        plain.append(steps(bare))
        rec = TimedRecording(path)
        wrapped = RerunRecorder(bare, rec)
        recorded.append(steps(wrapped))
        rec.close()
        frame_ms.extend(1e3 * np.array(rec.frame_seconds[1:]))  # the steps' frames, not the reset's
    base = bare.unwrapped
    return summary(plain, recorded, frame_ms, args.steps + 1, path, static_bytes(folder, base.sim, base.site),
                   steps=args.steps, overrides=overrides)


def clocks() -> np.ndarray:
    """Wall and process CPU time now [s]."""
    return np.array([time.perf_counter(), time.process_time()])


def summary(plain, recorded, frame_ms, frames, path, static, **what) -> dict:
    size = os.path.getsize(path)
    out = {**what, "repeats": len(plain)}
    for k, clock in enumerate(("wall", "cpu")):
        a, b = statistics.median(p[k] for p in plain), statistics.median(r[k] for r in recorded)
        out.update({f"plain_{clock}_seconds_median": a, f"recorded_{clock}_seconds_median": b,
                    f"ratio_recorded_to_plain_{clock}": b / a})
    return {**out, "frame_ms_median": statistics.median(frame_ms), "frames": frames, "file_bytes": size,
            "static_bytes": static, "bytes_per_frame": (size - static) / frames}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("mode", choices=("landing", "env"))
    parser.add_argument("--config", default="configs/paper_silicone.yaml", help="landing: scene YAML (%(default)s)")
    parser.add_argument("--until", type=float, default=3.0, help="landing: simulated seconds (%(default)s)")
    parser.add_argument("--steps", type=int, default=20, help="env: steps per episode (%(default)s)")
    parser.add_argument("--repeats", type=int, default=3, help="pairs of runs, alternated (%(default)s)")
    parser.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                        help="landing: a scene field; env: an env override (repeatable)")
    args = parser.parse_args(argv)
    if args.repeats < 1 or args.steps < 1 or not args.until > 0:
        parser.error("--repeats and --steps must be at least 1, --until positive")
    with tempfile.TemporaryDirectory() as folder:
        result = bench_landing(args, folder) if args.mode == "landing" else bench_env(args, folder)
    print(json.dumps({"mode": args.mode, **result}, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
