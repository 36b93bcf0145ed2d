"""Evaluate a trained PPO policy against the passive probe on the same initial conditions.

    flexland evaluate --policy ppo50 [--episodes 20] [--seed 0] [--set FIELD=VALUE ...] [--json [FILE]]
                      [--figure FILE.png] [--rerun FILE.rrd]

``--policy``: a policy directory written by ``flexland train`` (``runs/NAME/final`` or a checkpoint),
the ``model.zip`` in one, or a committed policy's name (``ppo50``). Episode i of both controllers
is reset with seed ``seed + i``; the policy acts deterministically. ``--set`` sets env config fields
over the policy's own (e.g. ``--set scene.probe.model=flexible`` flies a policy trained on the rigid
rung on the flexible chassis). Details: :mod:`agents.evaluate`.
"""

from __future__ import annotations

import argparse
import json
import time

from . import common

HELP = "evaluate a trained policy against the passive probe on the same starts"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--policy", required=True, metavar="PATH|NAME",
                        help="policy directory, its model.zip, or a committed policy's name (ppo50)")
    parser.add_argument("--episodes", type=int, default=20, help="episodes per controller")
    parser.add_argument("--seed", type=int, default=0, help="seed of the first episode (then seed+1, ...)")
    common.add_set(parser, "env config (over the policy's own)", "scene.probe.model=flexible")
    common.add_json(parser)
    parser.add_argument("--figure", metavar="FILE.png", help="draw the drift and time-to-rest distributions here")
    common.add_rerun(parser, "both controllers' episodes")


def run(args: argparse.Namespace) -> int:
    if args.episodes < 1:
        raise common.UsageError(f"--episodes {args.episodes}: must be at least 1")
    overrides = common.overrides(args.set)
    common.check_output(args.json, "--json")
    common.check_matplotlib(args.figure, "--figure")
    common.check_rerun(args.rerun)
    try:
        from agents.evaluate import Policy, env_kwargs, evaluate, plot, table
    except ImportError as error:
        raise common.UsageError(f"evaluate needs the training extra ({error}): pip install 'flexland-env[train]'") \
            from None
    from ..compilation import ENV_KERNELS, announce

    start = time.perf_counter()
    try:
        policy = Policy(args.policy)
    except FileNotFoundError as error:
        raise common.UsageError(str(error)) from None
    kwargs = env_kwargs(policy, overrides)  # checked before anything runs
    announce(ENV_KERNELS)
    result = evaluate(policy, args.episodes, args.seed, args.rerun, overrides)
    result = {"command": args.command_line, "policy": str(policy.directory), "env": kwargs, "seed": args.seed,
              **result, "wall_seconds": time.perf_counter() - start}
    if args.json != "-":
        print(table(result["summary"]))
        print(json.dumps({"goal": result["goal"], "wall_seconds": result["wall_seconds"]}))
    common.emit_json(result, args.json)
    if args.figure:
        plot(result["episodes"], args.figure)
    return 0
