"""The environment's rigid rung against the flexible chassis: passive episodes from the same seeds.

    python scripts/env_fidelity.py --episodes 6 --seed 0 [--out docs/figures] [--set FIELD=VALUE ...]

Runs zero-thrust episodes of FlexProbeLanding-v0 with ``scene.probe.model`` rigid (the env default)
and flexible, seeded alike (so the same start, site and material), and writes per episode the
outcome, first contact, first rebound energy, drift, rest time and end distance from the site of
each, their wall times and the ratio, to ``env_fidelity.csv`` and ``env_fidelity.json`` under
``--out``. The flexible runs take minutes each (a few env steps per second): this is the measurement
behind docs/ENV.md, not a test.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from agents.passive import episode_record, rollout  # noqa: E402
from flexland_env.envs import FlexProbeLanding  # noqa: E402
from flexland_env.config import parse_set  # noqa: E402

MODELS = ("rigid", "flexible")
COLUMNS = ("seed", "model", "outcome", "first_contact_time", "rebound_kinetic_energy", "drift", "rest_time",
           "drift_from_site", "wall_seconds")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--episodes", type=int, default=6, help="episodes per model (default 6)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the first episode (then seed+1, ...)")
    parser.add_argument("--out", default="docs/figures", help="folder of the CSV and JSON (default docs/figures)")
    parser.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                        help="override an env config field for both models (YAML value)")
    args = parser.parse_args(argv)
    overrides = parse_set(args.set)
    rows = []
    for model in MODELS:
        env = FlexProbeLanding(overrides={**overrides, "scene.probe.model": model})
        for seed in tqdm(range(args.seed, args.seed + args.episodes), desc=model, unit="episode"):
            start = time.perf_counter()
            total, steps, info = rollout(env, seed)
            episode, landing = episode_record(seed, total, steps, info), info["landing"]
            rows.append({"seed": seed, "model": model, "outcome": episode["outcome"],
                         "first_contact_time": episode["first_contact_time"],
                         "rebound_kinetic_energy": landing["rebound_kinetic_energy"],
                         "drift": episode["drift"], "rest_time": episode["rest_time"],
                         "drift_from_site": episode["drift_from_site"],
                         "wall_seconds": time.perf_counter() - start})
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "env_fidelity.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=COLUMNS)
        writer.writeheader()
        writer.writerows(rows)
    wall = {m: float(np.sum([r["wall_seconds"] for r in rows if r["model"] == m])) for m in MODELS}
    same = sum(a["outcome"] == b["outcome"] for a, b in zip(rows[:args.episodes], rows[args.episodes:]))
    summary = {"command": " ".join(["python", "scripts/env_fidelity.py", *(argv or sys.argv[1:])]),
               "episodes": args.episodes, "same_outcome": same, "wall_seconds": wall,
               "speedup": wall["flexible"] / wall["rigid"], "rows": rows}
    (out / "env_fidelity.json").write_text(json.dumps(summary, indent=2))
    print(json.dumps({k: v for k, v in summary.items() if k != "rows"}, indent=2))
    for r in rows:
        print({k: r[k] for k in COLUMNS})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
