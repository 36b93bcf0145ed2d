#!/usr/bin/env python
"""``flexland land``, run by path from a checkout: ``python scripts/land.py ARGS`` is ``flexland land ARGS``."""

import sys

from flexland_env.cli import main

if __name__ == "__main__":
    raise SystemExit(main(["land", *sys.argv[1:]]))
