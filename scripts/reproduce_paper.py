#!/usr/bin/env python
"""``flexland reproduce-paper``, run by path from a checkout: ``python scripts/reproduce_paper.py ARGS`` is
``flexland reproduce-paper ARGS``."""

import sys

from flexland_env.cli import main

if __name__ == "__main__":
    raise SystemExit(main(["reproduce-paper", *sys.argv[1:]]))
