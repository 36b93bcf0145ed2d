#!/usr/bin/env python
"""The paper's landing sequence put to the test: ``python scripts/calibrate_sequence.py [--quick] [--json [FILE]]``.

What it does and writes: :mod:`flexland_env.paper.calibrate`."""

import sys

from flexland_env.paper.calibrate import main

if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
