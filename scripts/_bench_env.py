"""FlexProbeLanding-v0: env steps per second over passive episodes, the native vector env against
Gymnasium's SyncVectorEnv, and memory.

Part 1, one environment (the class itself, without gym.make's checking wrappers; build time
reported apart): ``--episodes`` zero-thrust episodes seeded ``seed, seed+1, ...`` from the reset
distribution, each cut after ``--max-steps`` steps; steps per wall second and per CPU second of
the process (the machine is shared: CPU time is what the code costs), the simulated seconds per
wall second, the median over episodes of each, and the peak resident memory (torch not loaded).

Part 2, ``--num-envs`` N environments (0: skip): the native vector env
(``vectorization_mode="vector_entry_point"``) and ``SyncVectorEnv`` over N single envs, each
stepped ``--vector-steps`` times with zero thrust from the same seed (autoreset on), alternated
``--repeats`` times in this one run; steps per second summed over the N envs, the median of
each and their ratio.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import sys
import time

import gymnasium as gym
import numpy as np

import flexland_env  # noqa: F401  (registers FlexProbeLanding-v0)
from flexland_env.envs import FlexProbeLanding
from land import parse_set  # scripts/land.py: --set FIELD=VALUE items read as YAML


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--episodes", type=int, default=8, help="passive episodes of one env (default 8)")
    parser.add_argument("--max-steps", type=int, default=600, help="steps at most per episode (default 600)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the first episode")
    parser.add_argument("--num-envs", type=int, default=16, help="envs of the vector comparison (0: skip)")
    parser.add_argument("--vector-steps", type=int, default=100, help="vector steps per repeat (default 100)")
    parser.add_argument("--repeats", type=int, default=3, help="alternated repeats of the comparison")
    parser.add_argument("--config", help="env YAML (default: the defaults of configs/env_default.yaml)")
    parser.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                        help="override an env config field (YAML value), e.g. --set scene.probe.model=flexible")


def single_env(args, overrides: dict) -> dict:
    start = time.perf_counter()
    env = FlexProbeLanding(config=args.config, overrides=overrides)
    env.reset(seed=args.seed)
    env.step(np.zeros(env.action_space.shape, dtype=np.float32))  # compile outside the timing
    build = time.perf_counter() - start
    zero = np.zeros(env.action_space.shape, dtype=np.float32)
    rates, cpu_rates, realtime, outcomes, steps_total = [], [], [], [], 0
    for i in range(args.episodes):
        env.reset(seed=args.seed + i)
        wall = cpu = 0.0
        steps = 0
        for _ in range(args.max_steps):
            before, before_cpu = time.perf_counter(), time.process_time()
            _, _, terminated, truncated, info = env.step(zero)
            wall += time.perf_counter() - before
            cpu += time.process_time() - before_cpu
            steps += 1
            if terminated or truncated:
                break
        steps_total += steps
        rates.append(steps / wall)
        cpu_rates.append(steps / cpu)
        realtime.append(info["time"] / wall)
        outcomes.append(info["outcome"])
    return {"build_seconds": build, "episodes": args.episodes, "steps": steps_total, "outcomes": outcomes,
            "steps_per_second_median": statistics.median(rates), "steps_per_cpu_second_median":
            statistics.median(cpu_rates), "simulated_seconds_per_wall_second_median": statistics.median(realtime),
            "control_interval_s": env.config.control_interval, "model": env.scene.probe.model,
            "integrator_dt_s": env.backend.dt, "contact_points": env.backend.n_contact_points}


def vector_rate(envs, steps: int, seed: int) -> float:
    """Env steps per second (summed over the sub-envs) of ``steps`` zero-thrust vector steps."""
    envs.reset(seed=seed)
    zero = np.zeros(envs.action_space.shape, dtype=np.float32)
    envs.step(zero)
    start = time.perf_counter()
    for _ in range(steps):
        envs.step(zero)
    return steps * envs.num_envs / (time.perf_counter() - start)


def vector_comparison(args, overrides: dict) -> dict:
    n = args.num_envs
    kwargs = {"config": args.config, "overrides": overrides}
    native = gym.make_vec("FlexProbeLanding-v0", num_envs=n, vectorization_mode="vector_entry_point", **kwargs)
    sync = gym.vector.SyncVectorEnv([lambda: FlexProbeLanding(**kwargs) for _ in range(n)])
    native_rates, sync_rates = [], []
    for r in range(args.repeats):
        native_rates.append(vector_rate(native, args.vector_steps, args.seed + 1000 * r))
        sync_rates.append(vector_rate(sync, args.vector_steps, args.seed + 1000 * r))
    return {"num_envs": n, "vector_steps": args.vector_steps, "repeats": args.repeats,
            "native_steps_per_second": native_rates, "sync_steps_per_second": sync_rates,
            "native_median": statistics.median(native_rates), "sync_median": statistics.median(sync_rates),
            "native_over_sync": statistics.median(native_rates) / statistics.median(sync_rates),
            "threads": native.unwrapped.backend.threads}


def run(args: argparse.Namespace) -> dict:
    overrides = parse_set(args.set)
    # what else the machine was doing: a ratio needs both cores free
    result = {"load_average_before": os.getloadavg()[0], "single": single_env(args, overrides)}
    result["peak_rss_mb_one_env"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # kB on Linux
    result["torch_loaded"] = "torch" in sys.modules
    if args.num_envs > 0:
        result["vector"] = vector_comparison(args, overrides)
    result["load_average_after"] = os.getloadavg()[0]
    return result
