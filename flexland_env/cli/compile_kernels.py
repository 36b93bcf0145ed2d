"""Compile flexland's kernels ahead of use, into Numba's cache.

    flexland compile [--clean] [--json [FILE]]

Runs one short case of each path (a landing's flight, contact on kick-drift and on the implicit
scheme, the environment and its native vector form; :mod:`flexland_env.compilation`), about a
minute the first time; afterwards every tool starts without compiling. Prints how many kernels
were cached before and after and the seconds of each case. ``--clean`` discards the cached machine code
first: Numba checks a cached kernel against its own source file only, so after editing a kernel that kernels
of other files call, those keep stale code until cleared.
"""

from __future__ import annotations

import argparse

from . import common

HELP = "compile the kernels ahead of use (about a minute, once)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    common.add_json(parser)
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--clean", action="store_true", help="discard the cached machine code first (after editing "
                        "a kernel that other files' kernels call: their cache does not see the edit)")


def run(args: argparse.Namespace) -> int:
    from ..compilation import compile_kernels

    common.check_output(args.json, "--json")
    result = compile_kernels(progress=not args.no_progress, clean=args.clean)
    common.emit_json(result, args.json or "-")
    return 0
