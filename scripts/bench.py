#!/usr/bin/env python
"""flexland benchmarks: one entry point, one subcommand per benchmark, one JSON object out.

    python scripts/bench.py gravity [--points N] [--repeats K]
    python scripts/bench.py surface [--queries N]
    python scripts/bench.py shell
    python scripts/bench.py directors [--edge H] [--materials ...]
    python scripts/bench.py step [--config SCENE]
    python scripts/bench.py env [--episodes N] [--max-steps K] [--num-envs N] [--set FIELD=VALUE]
    python scripts/bench.py landing [--rtol R] [--reference CSV] [--skip landing rebound steel]
    python scripts/bench.py implicit [--edge H] [--window S] [--silicone-steps ...] [--steel-steps ...]

Each subcommand warms up (compiles) first, times repeats inside the same run and reports
medians and ratios, so figures taken on a shared, noisy machine stay comparable.
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys
from pathlib import Path

#: subcommand -> module in this folder with ``add_arguments(parser)`` and ``run(args) -> dict``.
BENCHMARKS = {
    "gravity": "_bench_gravity",
    "surface": "_bench_surface",
    "shell": "_bench_shell",
    "directors": "_bench_directors",
    "step": "_bench_step",
    "env": "_bench_env",
    "landing": "_bench_landing",
    "implicit": "_bench_implicit",
}


def main(argv: list[str] | None = None) -> int:
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="benchmark", required=True, metavar="BENCHMARK")
    modules = {}
    for name, module_name in BENCHMARKS.items():
        module = importlib.import_module(module_name)
        modules[name] = module
        module.add_arguments(sub.add_parser(name, help=(module.__doc__ or "").strip().splitlines()[0]))
    args = parser.parse_args(argv)
    result = {"benchmark": args.benchmark, **modules[args.benchmark].run(args)}
    print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
