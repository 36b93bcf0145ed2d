"""Campaign speed: landings per second in a plain loop and on Ray with 1 and 2 workers (one JSON object).

    python scripts/bench_campaign.py [--campaign configs/campaign_rigid.yaml] [--landings 50] [--batch 25]
        [--repeats 3] [--set FIELD=VALUE ...]

The same landings (0 .. landings - 1 of the campaign, full landings up to its time limit) run, in each
repeat, in a plain loop in this process (one core), on a local Ray instance of two CPUs with one task at
a time (one worker) and with two at a time (two workers), the three sides alternated; the Ray instance
is started once and both its workers are warmed up (imports, compiled kernels loaded) before the first
repeat. Printed: each side's wall times and the medians; landings/s; the 2-worker speed-up over 1 worker
(median of the per-repeat ratios); Ray's overhead, the 1-worker wall time over the plain loop's, minus 1
(median of the per-repeat ratios); the CPU seconds the landings took in their processes (the rows' ``cpu_s``)
and landings per CPU second, which another job's load changes far less than the wall times; and the load
average before and after (the machine may be shared: read every figure beside it). The tables of all three sides are checked equal.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from flexland_env.campaign import load_campaign  # noqa: E402
from flexland_env.campaign.runner import run_campaign, start_ray  # noqa: E402
from flexland_env.campaign.store import Store, landing_columns  # noqa: E402
from flexland_env.config import parse_set  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--campaign", default="configs/campaign_rigid.yaml", help="the campaign file")
    parser.add_argument("--landings", type=int, default=50, help="landings per side and repeat")
    parser.add_argument("--batch", type=int, default=25, help="landings per task (the campaign file's batch)")
    parser.add_argument("--repeats", type=int, default=3, help="alternated repeats of the three sides")
    parser.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE", help="campaign field")
    args = parser.parse_args(argv)
    overrides = {**parse_set(args.set), "landings": args.landings, "batch": args.batch}
    campaign = load_campaign(args.campaign, overrides)
    load_before = os.getloadavg()
    ray, _ = start_ray(2, None)
    walls: dict = {"plain": [], "ray_1_worker": [], "ray_2_workers": []}
    cpu: dict = {side: [] for side in walls}  # CPU seconds the landings took in their processes (rows' cpu_s)
    tables = {}
    with tempfile.TemporaryDirectory() as scratch:
        warm = load_campaign(args.campaign, {**overrides, "landings": 2, "batch": 1, "time_limit": 5.0})
        run_campaign(warm, Path(scratch) / "warm", workers=2, progress=False)
        run_campaign(warm, Path(scratch) / "warm_plain", workers=0, progress=False)
        for r in range(args.repeats):
            for side, workers in (("plain", 0), ("ray_1_worker", 1), ("ray_2_workers", 2)):
                out = Path(scratch) / f"{side}_{r}"
                began = time.perf_counter()
                run_campaign(campaign, out, workers=workers, progress=False)
                walls[side].append(time.perf_counter() - began)
                table = Store(out, campaign).table()
                cpu[side].append(sum(table.column("cpu_s").to_pylist()))
                tables[side] = landing_columns(table)
                print(f"repeat {r} {side}: {walls[side][-1]:.2f} s", file=sys.stderr)
    ray.shutdown()
    same = all(t.equals(tables["plain"]) for t in tables.values())
    medians = {side: statistics.median(w) for side, w in walls.items()}
    speedup = statistics.median(a / b for a, b in zip(walls["ray_1_worker"], walls["ray_2_workers"]))
    overhead = statistics.median(a / b - 1.0 for a, b in zip(walls["ray_1_worker"], walls["plain"]))
    outcome = tables["plain"].column("outcome").to_pylist()
    print(json.dumps({
        "command": " ".join(["python scripts/bench_campaign.py", *(argv if argv is not None else sys.argv[1:])]),
        "campaign": campaign.name, "model": campaign.model, "landings": args.landings, "batch": args.batch,
        "time_limit_s": campaign.time_limit, "outcomes": {o: outcome.count(o) for o in sorted(set(outcome))},
        "wall_s": walls, "median_wall_s": medians,
        "landings_per_s": {side: args.landings / m for side, m in medians.items()},
        "cpu_s": cpu, "landings_per_cpu_s": {side: args.landings / statistics.median(c) for side, c in cpu.items()},
        "speedup_2_vs_1_worker": speedup, "ray_overhead_vs_plain": overhead, "tables_equal": same,
        "cpus": os.cpu_count(), "load_average_before": load_before, "load_average_after": os.getloadavg(),
        "note": "the machine is shared with other jobs: read the figures beside the load averages",
    }, indent=2))
    return 0 if same else 1


if __name__ == "__main__":
    raise SystemExit(main())
