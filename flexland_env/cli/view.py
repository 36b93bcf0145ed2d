"""Open a rerun recording in the rerun viewer.

    flexland view FILE.rrd [FILE.rrd ...]

Starts the viewer of the installed rerun SDK (the ``viz`` extra) on the files; it opens on the
layout the recording carries (a tab per run with a close-up of the site, the energy plot, the
scalars and the events). For a file's contents without a viewer: ``scripts/rrd_summary.py`` in the
repository, or :func:`flexland_env.recording.readback.summarise`.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
from pathlib import Path

from . import common

HELP = "open a rerun recording (.rrd) in the rerun viewer"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("files", nargs="+", metavar="FILE.rrd", help="recordings to open")


def viewer_command(files: list[str]) -> list[str]:
    """The command that opens ``files`` in the rerun viewer (the SDK's ``rerun`` program)."""
    program = shutil.which("rerun")
    if program is None:
        raise common.UsageError("view needs the rerun viewer: pip install 'flexland-env[viz]'")
    return [program, *files]


def run(args: argparse.Namespace) -> int:
    for name in args.files:
        if not Path(name).is_file():
            raise common.UsageError(f"{name}: no such recording")
    return subprocess.call(viewer_command(args.files))
