"""What every ``flexland`` subcommand shares: the help format, the common flags, JSON output and errors.

The flags mean the same everywhere: ``--config NAME|FILE`` (a YAML file or a built-in config's
name), ``--set FIELD=VALUE`` (a dotted field over it, the value read as YAML; repeatable),
``--json [FILE]`` (the results as JSON: to FILE, or printed when no FILE is given) and
``--rerun FILE.rrd`` (a rerun recording of the run; ``--rerun spawn`` streams it live to a new
rerun viewer, ``--rerun serve`` serves it for viewers that connect). A wrong input ends the command with one line
on standard error naming what is wrong and exit status 2, before anything is written.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from ..config import ConfigError, builtin_configs, parse_set

#: exit status of a wrong input (argparse's own).
USAGE = 2


class UsageError(Exception):
    """A wrong input that is not a config field (a missing file, an output that cannot be written, ...)."""


class Formatter(argparse.RawDescriptionHelpFormatter):
    """The module docstring as written, and each option's default in its help (unless it has none, is off, or
    the help says it already)."""

    def _get_help_string(self, action):
        text = action.help or ""
        default = action.default
        if "(default" in text or default is None or default is False or default == [] or \
                default == argparse.SUPPRESS or not action.option_strings:
            return text
        return f"{text} (default: %(default)s)"


def add_config(parser: argparse.ArgumentParser, kind: str, default: str | None) -> None:
    """``--config NAME|FILE``: a ``kind`` config file or the name of a built-in one."""
    parser.add_argument("--config", default=default, metavar="NAME|FILE",
                        help=f"{kind}: a YAML file or a built-in config's name ({', '.join(builtin_configs())})")


def add_set(parser: argparse.ArgumentParser, what: str, example: str) -> None:
    """``--set FIELD=VALUE``, repeatable: dotted fields of ``what``."""
    parser.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                        help=f"set a field of the {what} (value read as YAML; repeatable), e.g. --set {example}")


def add_json(parser: argparse.ArgumentParser) -> None:
    """``--json [FILE]``."""
    parser.add_argument("--json", nargs="?", const="-", metavar="FILE",
                        help="the results as JSON: written to FILE, or printed when FILE is left out")


def add_rerun(parser: argparse.ArgumentParser, what: str) -> None:
    """``--rerun FILE.rrd``: a recording, or a live view ("spawn", "serve" or a viewer's address)."""
    parser.add_argument("--rerun", metavar="FILE.rrd",
                        help=f"record {what} to this rerun file (open it with: flexland view FILE.rrd), or watch "
                             f"live: 'spawn' starts a rerun viewer, 'serve' serves the stream, or a running viewer's "
                             f"rerun+http:// address")


def overrides(items: list[str]) -> dict:
    """The ``--set`` items as dotted fields (a malformed item raises :class:`ConfigError`)."""
    return parse_set(items)


def check_output(path: str | None, flag: str) -> None:
    """Refuse, before any work, an output file whose folder does not exist (``-`` is standard output)."""
    if path is None or path == "-":
        return
    folder = Path(path).expanduser().resolve().parent
    if not folder.is_dir():
        raise UsageError(f"{flag} {path}: the folder {folder} does not exist")


def check_rerun(path: str | None) -> None:
    """``--rerun``: the recording extra is installed and the file can be written."""
    if path is None:
        return
    if path not in ("spawn", "serve") and not path.startswith("rerun+http://"):
        check_output(path, "--rerun")
    try:
        import rerun  # noqa: F401
    except ImportError:
        raise UsageError("--rerun needs the rerun SDK: pip install 'flexland-env[viz]'") from None


def check_matplotlib(path: str | None, flag: str) -> None:
    """A figure output: its folder exists and matplotlib is installed."""
    if path is None:
        return
    check_output(path, flag)
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        raise UsageError(f"{flag} needs matplotlib: pip install 'flexland-env[viz]'") from None


def emit_json(result: dict, target: str | None) -> None:
    """Write ``result`` as JSON to ``target`` (``-``: print it); nothing when ``target`` is None."""
    if target is None:
        return
    text = json.dumps(result, indent=2, default=str)
    if target == "-":
        print(text)
    else:
        Path(target).write_text(text + "\n")


def fail(command: str, error: BaseException | str) -> int:
    """Print ``flexland COMMAND: error: ...`` as one line on standard error; the exit status of a wrong input."""
    message = " ".join(str(error).split())  # one line, whatever the message's own line breaks
    print(f"flexland {command}: error: {message}", file=sys.stderr)
    return USAGE


#: the errors a subcommand turns into one line and exit status 2.
INPUT_ERRORS = (ConfigError, UsageError)
