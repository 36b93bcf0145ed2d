"""flexland's benchmarks: one subcommand per benchmark, one JSON object out.

    flexland bench gravity [--points N] [--repeats K]
    flexland bench surface [--queries N]
    flexland bench shell
    flexland bench directors [--edge H] [--materials ...]
    flexland bench step [--config SCENE] [--bending koiter|hinge] [--midedge director|average]
    flexland bench env [--episodes N] [--max-steps K] [--num-envs N] [--set FIELD=VALUE]
    flexland bench landing [--rtol R] [--reference CSV] [--skip landing rebound steel]
    flexland bench implicit [--edge H] [--window S] [--silicone-steps ...] [--steel-steps ...]
    flexland bench render [--frames N]
    flexland bench mujoco [--edges H ...] [--repeats K] [--timeconst S] [--dampratio Z] [--mujoco-dt S]

Each benchmark warms up (compiles) first, times repeats inside the same run and reports medians
and ratios (:mod:`flexland_env.bench`), so figures taken on a shared, noisy machine stay
comparable. ``--json FILE`` also writes the object to FILE.
"""

from __future__ import annotations

import argparse
import importlib

from . import common

HELP = "benchmarks (gravity, surface, shell, directors, step, env, landing, implicit, render, mujoco): one JSON object"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from ..bench import BENCHMARKS

    sub = parser.add_subparsers(dest="benchmark", required=True, metavar="BENCHMARK")
    for name, module_name in BENCHMARKS.items():
        module = importlib.import_module(f"flexland_env.bench.{module_name}")
        child = sub.add_parser(name, help=(module.__doc__ or "").strip().splitlines()[0], description=module.__doc__,
                               formatter_class=common.Formatter)
        module.add_arguments(child)
        common.add_json(child)
        child.set_defaults(bench_module=module)


def run(args: argparse.Namespace) -> int:
    common.check_output(args.json, "--json")
    result = {"benchmark": args.benchmark, **args.bench_module.run(args)}
    common.emit_json(result, "-")
    if args.json not in (None, "-"):
        common.emit_json(result, args.json)
    return 0
