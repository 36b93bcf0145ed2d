"""The ``flexland`` command: a subcommand for each thing users do.

    flexland land             run a landing scene, print its metrics
    flexland passive          the passive baseline over the env's reset distribution
    flexland train            train a PPO policy
    flexland evaluate         a trained (or committed) policy against the passive probe
    flexland reproduce-paper  the paper's Sec. IV and Fig. 11
    flexland bench            the benchmarks, one JSON object each
    flexland view             open a rerun recording
    flexland compile          compile the kernels ahead of use
    flexland campaign         campaigns of landings (the campaign extra)

``flexland COMMAND --help`` gives each one's options and their defaults. The flags ``--config``,
``--set FIELD=VALUE``, ``--json [FILE]`` and ``--rerun FILE.rrd`` mean the same in every command
(:mod:`flexland_env.cli.common`); a wrong input ends with one line naming it and exit status 2,
before anything is written. The full reference: ``docs/CLI.md``.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from .. import __version__
from . import common

#: subcommand -> module of this package with HELP, ``add_arguments(parser)`` and ``run(args) -> int``.
COMMANDS = {
    "land": "land",
    "passive": "passive",
    "train": "train",
    "evaluate": "evaluate",
    "reproduce-paper": "reproduce_paper",
    "bench": "bench",
    "view": "view",
    "compile": "compile_kernels",
}


def parser() -> argparse.ArgumentParser:
    """The whole command line: ``flexland [--version] COMMAND ...``."""
    top = argparse.ArgumentParser(prog="flexland", description=__doc__, formatter_class=common.Formatter)
    top.add_argument("--version", action="version", version=f"flexland {__version__}")
    sub = top.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, module_name in COMMANDS.items():
        module = importlib.import_module(f"{__name__}.{module_name}")
        child = sub.add_parser(name, help=module.HELP, description=module.__doc__, formatter_class=common.Formatter)
        module.add_arguments(child)
        child.set_defaults(run=module.run)
    from . import campaign

    sub.add_parser("campaign", help=campaign.HELP, add_help=False)  # its arguments: flexland_env.campaign.cli
    return top


def main(argv: list[str] | None = None) -> int:
    """Run ``flexland ARGV`` (None: the process's arguments); returns the exit status."""
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv and argv[0] == "campaign":
        from .campaign import forward

        return forward(argv[1:])
    args = parser().parse_args(argv)
    args.command_line = " ".join(["flexland", *argv])
    try:
        return args.run(args)
    except common.INPUT_ERRORS as error:
        return common.fail(args.command, error)
