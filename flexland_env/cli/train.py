"""Train a PPO policy on FlexProbeLanding-v0 (Stable-Baselines3), with checkpoints and resume.

    flexland train [--config ppo] [--set FIELD=VALUE ...] [--name NAME] [--resume] [--runs-dir runs]
                   [--json [FILE]]

Everything of a run goes under ``runs/NAME/`` (config, checkpoints, final policy, evaluations,
TensorBoard logs; :mod:`agents.train_ppo`). The whole config, the env it builds included, is
checked before the run directory is made. ``--resume`` continues from the newest checkpoint with
the run's saved config (``--set`` applies on top). Prints a JSON summary at the end.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from . import common

HELP = "train a PPO policy (checkpoints, resume, TensorBoard)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    common.add_config(parser, "PPO run config (with --resume: the run's saved config.yaml)", "ppo")
    common.add_set(parser, "run config", "ppo.gamma=0.99 --set env.overrides.time_limit=20")
    parser.add_argument("--name", help="run name: the directory runs/NAME (default: the config's name)")
    parser.add_argument("--resume", action="store_true", help="continue the run from its newest checkpoint")
    parser.add_argument("--runs-dir", default="runs", metavar="DIR", help="parent of the run directories")
    common.add_json(parser)


def run(args: argparse.Namespace) -> int:
    overrides = common.overrides(args.set)
    if args.name is not None:
        overrides["name"] = args.name
    try:
        from agents.ppo_config import load_run_config
        from agents.train_ppo import train
    except ImportError as error:
        raise common.UsageError(f"train needs the training extra ({error}): pip install 'flexland-env[train]'") \
            from None
    from ..compilation import ENV_KERNELS, announce

    cfg = load_run_config(args.config, overrides)
    saved = Path(args.runs_dir) / cfg.name / "config.yaml"
    if args.resume and saved.is_file():
        if args.config != "ppo":
            print(f"--resume: using the run's saved config {saved} (not {args.config}); --set applies on top",
                  file=sys.stderr)
        cfg = load_run_config(saved, overrides)
    run_dir = Path(args.runs_dir) / cfg.name
    if not args.resume and run_dir.exists():
        raise common.UsageError(f"{run_dir} already exists; pass --resume to continue that run or --name to start "
                                f"another")
    common.check_output(args.json, "--json")
    announce(ENV_KERNELS)
    try:
        summary = train(cfg, run_dir, args.resume)
    except KeyboardInterrupt as stop:
        common.emit_json(stop.args[0] if stop.args else {"interrupted": True}, args.json or "-")
        return 130
    common.emit_json(summary, args.json or "-")
    return 0
