"""FlexProbeLanding-v0's rgb_array picture: milliseconds per frame, wall and CPU, on the rigid rung and the
flexible chassis.

Each env is stepped ``--steps`` times under a pressing-down throttle (so that the probe is on or
near the ground, its jets firing), then ``--frames`` frames are drawn after one untimed warm-up;
reported: the median and the least wall time per frame and the median CPU time per frame of the
process (on a shared machine the CPU time is what the drawing costs), the frame's size and how
many distinct colours it holds.
"""

from __future__ import annotations

import argparse
import statistics
import time

import gymnasium as gym
import numpy as np

import flexland_env  # noqa: F401  (registers FlexProbeLanding-v0)

CASES = {"rigid": {}, "flexible": {"scene.probe.model": "flexible", "time_limit": 20.0}}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--frames", type=int, default=200, help="frames timed per env")
    parser.add_argument("--steps", type=int, default=8, help="env steps before the frames")


def frame_costs(overrides: dict, steps: int, frames: int) -> dict:
    env = gym.make("FlexProbeLanding-v0", render_mode="rgb_array", overrides=overrides)
    env.reset(seed=0)
    for _ in range(steps):
        env.step(np.array([0.2, 0.0, -1.0] * 3, np.float32))
    picture = env.render()  # warm-up
    wall, cpu = [], []
    for _ in range(frames):
        start, start_cpu = time.perf_counter(), time.process_time()
        env.render()
        wall.append(time.perf_counter() - start)
        cpu.append(time.process_time() - start_cpu)
    env.close()
    return {"wall_ms_median": 1e3 * statistics.median(wall), "wall_ms_min": 1e3 * min(wall),
            "cpu_ms_median": 1e3 * statistics.median(cpu), "shape": list(picture.shape),
            "colours": int(len(np.unique(picture.reshape(-1, 3), axis=0)))}


def run(args: argparse.Namespace) -> dict:
    return {"frames": args.frames, **{name: frame_costs(overrides, args.steps, args.frames)
                                      for name, overrides in CASES.items()}}
