"""Reproduce the paper's Sec. IV and its Fig. 11: the runs, Figs. 11-16 and the landing table.

    flexland reproduce-paper [--out docs/figures] [--quick] [--physics default|literal|both]
                             [--shape NAME | --shape FILE.obj] [--only-cached]

Every run is cached (``--cache``); a rerun computes only what is missing. What each run is and how
the figures are made: :mod:`flexland_env.paper.reproduce`.
"""

from __future__ import annotations

import argparse

HELP = "reproduce the paper's Sec. IV and Fig. 11 (figures, tables, cached runs)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from ..paper.reproduce import add_arguments as paper_arguments

    paper_arguments(parser)


def run(args: argparse.Namespace) -> int:
    from ..compilation import announce
    from ..paper.reproduce import run as reproduce

    announce()
    return reproduce(args)
