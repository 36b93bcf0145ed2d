#!/usr/bin/env python
"""Numerical damping of the implicit scheme: one free shell mode, measured against the theta-method's theory.

    python scripts/numerical_damping.py [--thetas 0.5 0.55 0.6] [--omega-h 0.1 1 10] [--periods 2] [--json]

The highest mode of the free, undamped coarse shell (``flexland_env.dynamics.scenarios``,
1e-4 m amplitude, linear to about 1e-5) is stepped for ``--periods`` periods (at least 4 steps)
at each ``omega h``. Reported per run: the measured energy ratio over the run and per period
(``2 pi / (omega h)`` steps; per step where a period is shorter than a step), the theory
``|lambda|^2`` per step of :func:`flexland_env.dynamics.steppers.implicit.theta_amplification` raised
to the same power, the equivalent damping ratio of the loss per period (``-ln(ratio) / (4 pi)``),
the Kelvin-Voigt (material) dissipation of the run (zero here) and the ledger's balance.
"""

from __future__ import annotations

import argparse
import json
import math

from tqdm import tqdm

from _figures import print_table
from flexland_env.dynamics.steppers.implicit import theta_amplification
from flexland_env.dynamics.scenarios import run_free_mode


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--thetas", type=float, nargs="+", default=[0.5, 0.55, 0.6], help="theta values")
    parser.add_argument("--omega-h", type=float, nargs="+", default=[0.1, 1.0, 10.0], help="omega h values")
    parser.add_argument("--periods", type=float, default=2.0, help="periods per run (default %(default)s)")
    parser.add_argument("--json", action="store_true", help="print one JSON object instead of the table")
    args = parser.parse_args(argv)
    rows = []
    runs = [(theta, w) for theta in args.thetas for w in args.omega_h]
    for theta, omega_h in tqdm(runs, unit="run"):
        steps_per_period = 2.0 * math.pi / omega_h
        n_steps = max(int(round(args.periods * steps_per_period)), 4)
        sim, start, omega = run_free_mode(theta, omega_h, n_steps)
        ledger = sim.ledger()
        ratio = (ledger.kinetic + ledger.membrane + ledger.bending) / start
        per = max(steps_per_period, 1.0)  # steps per period, or per step
        theory_step = abs(theta_amplification(omega_h, theta)) ** 2
        measured_period = ratio ** (per / n_steps)
        rows.append({"theta": theta, "omega_h": omega_h, "omega_rad_s": omega, "steps": n_steps,
                     "energy_ratio": ratio, "theory_ratio": theory_step ** n_steps,
                     "loss_unit": "period" if steps_per_period >= 1 else "step",
                     "loss_per_period_or_step": 1.0 - measured_period, "theory_loss": 1.0 - theory_step ** per,
                     "damping_ratio": -math.log(measured_period) / (4 * math.pi) if steps_per_period >= 1 else None,
                     "material_dissipation_J": ledger.material_dissipation, "balance_J": ledger.balance,
                     "initial_energy_J": start})
    if args.json:
        print(json.dumps({"runs": rows}, indent=2))
    else:
        print_table(rows, [("theta", "theta", ".2f"), ("omega h", "omega_h", "g"), ("steps", "steps", "d"),
                           ("energy ratio", "energy_ratio", ".6f"), ("theory", "theory_ratio", ".6f"),
                           ("loss per", "loss_unit", "s"), ("loss", "loss_per_period_or_step", ".3e"),
                           ("theory loss", "theory_loss", ".3e"), ("material [J]", "material_dissipation_J", ".1e"),
                           ("balance [J]", "balance_J", ".2e")])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
