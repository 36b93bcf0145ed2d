#!/usr/bin/env python
"""Summarise a rerun recording (.rrd) without the viewer: per entity, frames on sim_time and time span.

    python scripts/rrd_summary.py landing.rrd [--json]

Reads the file with rerun-sdk's own reader (``rerun.chunk.RrdReader``), also a file whose writer
never finished. Entities with static parts (the asteroid, the site patch, the chassis triangles) show
``static``. With ``--last`` it also prints the last logged value of every scalar and the last frame's
chassis extent.
"""

from __future__ import annotations

import argparse
import json
import os
import sys

import numpy as np

from flexland_env.recording import summarise
from flexland_env.recording.readback import values


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("path", help="the .rrd file")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--last", action="store_true", help="also the last value of every scalar")
    args = parser.parse_args(argv)
    if not os.path.isfile(args.path):
        print(f"error: {args.path!r} is not a file", file=sys.stderr)
        return 2
    summary = summarise(args.path)
    report = {"path": args.path, "bytes": os.path.getsize(args.path), "entities": {}}
    for entity in sorted(summary):
        entry = summary[entity]
        times = entry["times"]
        row = {"static": entry["static"], "frames": entry["frames"],
               "first_time": times[0] if times else None, "last_time": times[-1] if times else None,
               "components": entry["components"]}
        if args.last and entry["frames"] and "Scalars:scalars" in entry["components"]:
            row["last"] = values(args.path, entity, "Scalars:scalars")[-1].tolist()
        if args.last and entry["frames"] and entity.endswith("probe/chassis"):
            chassis = values(args.path, entity, "Mesh3D:vertex_positions")[-1]
            row["last_chassis_min_max"] = [chassis.min(axis=0).tolist(), chassis.max(axis=0).tolist()]
        report["entities"][entity] = row
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    print(f"{args.path}: {report['bytes'] / 1e6:.2f} MB, {len(report['entities'])} entities")
    for entity, row in report["entities"].items():
        span = (f"{row['frames']:5d} frames, t = {row['first_time']:.2f} .. {row['last_time']:.2f} s"
                if row["frames"] else "")
        kind = "static " if row["static"] else "       "
        extra = f"  last {np.round(row['last'], 4).tolist()}" if "last" in row else ""
        print(f"  {entity:48s} {kind}{span}{extra}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
