#!/usr/bin/env python
"""``flexland bench``, run by path from a checkout: ``python scripts/bench.py ARGS`` is ``flexland bench ARGS``."""

import sys

from flexland_env.cli import main

if __name__ == "__main__":
    raise SystemExit(main(["bench", *sys.argv[1:]]))
