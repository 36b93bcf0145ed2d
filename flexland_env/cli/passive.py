"""The passive baseline: zero thrust over the env's reset distribution, and the paper's case.

    flexland passive [--episodes 20] [--seed 0] [--config env_default] [--set FIELD=VALUE ...]
                     [--json [FILE]] [--rerun FILE.rrd]

Prints the outcome rates (settled, overturned, escaped, time limit, failure), the drift of the
settled episodes (the centre of mass's ground distance from first contact to rest) as mean,
median and 90th percentile, the time to rest and the distance from the site at the end of every
episode (:func:`agents.passive.passive_baseline`). ``--rerun`` records every step of every episode
(runs ``/episode_<k>``, the paper's case ``/paper_case_0``).
"""

from __future__ import annotations

import argparse
import json

from . import common

HELP = "the passive baseline: zero thrust over the reset distribution, and the paper's case"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--episodes", type=int, default=20, help="episodes over the reset distribution")
    parser.add_argument("--seed", type=int, default=0, help="seed of the first episode (then seed+1, ...)")
    common.add_config(parser, "env config", None)
    common.add_set(parser, "env config", "time_limit=60")
    common.add_json(parser)
    common.add_rerun(parser, "every episode")


def run(args: argparse.Namespace) -> int:
    from ..compilation import ENV_KERNELS, announce
    from ..envs.config import load_env_config

    if args.episodes < 1:
        raise common.UsageError(f"--episodes {args.episodes}: must be at least 1")
    overrides = common.overrides(args.set)
    load_env_config(args.config, overrides)
    common.check_output(args.json, "--json")
    common.check_rerun(args.rerun)
    from agents.passive import passive_baseline

    announce(ENV_KERNELS)
    result = passive_baseline(args.episodes, args.seed, args.config, overrides, args.rerun)
    result = {"command": args.command_line, **result}
    common.emit_json(result, args.json)
    if args.json != "-":
        print(json.dumps({k: result[k] for k in ("distribution", "paper_case", "wall_seconds")}, indent=2))
    return 0
