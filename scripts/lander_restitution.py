"""The environment's landers dropped flat onto a plane: the rebound against the configured restitution.

    python scripts/lander_restitution.py [--safety 0.5 0.2 0.1 0.05 0.02] [--restitution 0.3] [--law area]

For each ``integrator.safety`` (the step as a fraction of the landers' stable contact step), the flat drop of
:func:`flexland_env.dynamics.scenarios.lander_flat_drop` (steel footprints, 0.3 m/s, no gravity) as the env steps
it (flight steps down to the surface, calls of 0.05 s), then with every step the contact step and the time grid
moved by quarter steps, with the footprint as the scene leaves it (24 urad off the plane: its points touch over
28 um) and levelled (all at once); beside them the range of one mass on the same spring-dashpot stepped alike
(:func:`flexland_env.dynamics.scenarios.one_point_spread`) at the step's fraction of the footprint's contact
period, under the contact law ``--law`` (``contact.law``). Rebounds in units of the restitution. Prints one JSON
object.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from flexland_env.contact import CONTACT_LAWS  # noqa: E402
from flexland_env.dynamics.scenarios import lander_flat_drop, one_point_spread  # noqa: E402

SHIFTS = (0.0, 0.25, 0.5, 0.75)


def drops(safety: float, restitution: float, law: str) -> dict:
    """The rebounds of one step (see the module docstring)."""
    overrides = {"contact.law": law}
    env = lander_flat_drop(safety, restitution, overrides=overrides)
    row = {"safety": safety, "dt_s": env["dt"], "step_over_period": env["fraction"], "env_steps": env["rebound"]}
    for name, level in (("as_placed", False), ("levelled", True)):
        rebounds = [lander_flat_drop(safety, restitution, shift=s, level=level, overrides=overrides)["rebound"]
                    for s in SHIFTS]
        row[f"grid_shifted_{name}"] = {"min": min(rebounds), "max": max(rebounds), "each": rebounds}
    spread = one_point_spread(restitution, env["fraction"])
    row["one_mass"] = {"min": float(spread.min()), "max": float(spread.max()), "mean": float(spread.mean())}
    return row


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--safety", type=float, nargs="+", default=[0.5, 0.2, 0.1, 0.05, 0.02],
                        help="steps as fractions of the stable contact step (default 0.5 0.2 0.1 0.05 0.02)")
    parser.add_argument("--restitution", type=float, default=0.3, help="contact.restitution (default 0.3)")
    parser.add_argument("--law", choices=CONTACT_LAWS, default="area", help="contact.law (default area)")
    args = parser.parse_args(argv)
    rows = [drops(safety, args.restitution, args.law) for safety in args.safety]
    print(json.dumps({"restitution": args.restitution, "law": args.law, "shifts_steps": SHIFTS, "drops": rows},
                     indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
