#!/usr/bin/env python
"""Work-precision chart: error against CPU time for every integrator over its step or tolerance sweep.

    python scripts/work_precision.py                       # the full chart (1 MPa, 100 MPa, 201 GPa)
    python scripts/work_precision.py --moduli 1e6 --out wp   # one modulus
    python scripts/work_precision.py --plot a.csv b.csv    # redraw (and merge) charts from CSVs

Scene: the paper's silicone landing (``configs/paper_silicone.yaml``) on the synthetic body (``BODY``,
``flexland_env.bench.landing.REFERENCE_BODY``: ``flexland bench landing`` measures against this chart's
reference) with only the chassis' Young's modulus changed to each ``--moduli`` value (density, Poisson
ratio and loss time stay the silicone's; the chassis mass is 44 kg in every case), through its first contact and
rebound. To keep the stiff chassis affordable, every method starts from one common
pre-contact state: the rigid rung (``probe.model: rigid``, kick-drift at 0.31 ms, no contact
yet) carries the probe from release to ``--start`` s (the probe's lowest point is then about
1 cm above the surface, first contact is at 9.82 s), and the rigid pose and rates there
become the ``initial`` section of every run, which then covers ``--window`` s (the first
contact spell ends at 9.95 s on the silicone chassis). The fast path stays on (the scene's
default); it cannot start in this window (too close, then vibrating).

Methods (``--methods``): kick-drift at ``--safeties`` times its stability limit; ``damped-contact``, the same
with the shell's damping implicit near and in contact too (``integrator.contact_damping: implicit``) at
``--damped-safeties`` times its own limit (the contact's and the undamped shell's); scipy's RK45
(the paper's method) at each of ``--rtols`` (atol = rtol * 1e-3 m); the implicit scheme at each
of ``--implicit-steps`` (its step near and in contact); the rigid rung at ``--rigid-safeties``
times its contact limit (a model rung: its error is the chassis' deformation it leaves out);
``default``: the default configuration (kick-drift at 0.5 of its limit, fast path on) from
release itself, so its error includes the fast path's, to the same end time. A run whose
explicit steps would exceed ``--max-steps`` (estimated from the model's stability limit; RK45
counted as six evaluations per step at the limit) is not run: it is listed with its estimate,
in the CSV and on the chart.

Errors, against a reference run per modulus (``--references``, METHOD:SETTING, one per modulus)
checked by a second run of another kind or step (``--checks``): the relative error of the
rebound kinetic energy (the kinetic energy when the first contact spell ends) and the distance
between the centres of mass at the end of the window [m]. The chart draws the reference-check
difference as a dotted line: points near it are limited by the reference, not the method.
Cost: CPU time (``time.process_time``) of the run after a compiling warm-up.
Writes ``work_precision.csv`` and ``work_precision.png`` in ``--out``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from flexland_env import plotting
from flexland_env.plotting import print_table, pyplot, write_csv
from tqdm import tqdm

from flexland_env.bench.landing import REFERENCE_BODY
from flexland_env.config import InitialConfig, load_scene
from flexland_env.dynamics import Simulator
from flexland_env.dynamics import SimulationError
from flexland_env.dynamics.metrics import contact_spells
from flexland_env.rotations import quaternion_from_matrix

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "configs" / "paper_silicone.yaml"
#: the body of every run (the synthetic body; the paper scene's own is the radar model).
BODY = REFERENCE_BODY
METHODS = ("kick-drift", "damped-contact", "rk45", "implicit", "rigid", "default")
#: the methods a reference or check may be (METHOD:SETTING).
RUN_METHODS = ("kick-drift", "rk45", "implicit", "rigid")
#: RK45 right-hand sides per accepted step (six stages plus the refresh), in kick-drift steps.
RK45_STEP_COST = 6.0


def overrides_for(method: str, setting: float) -> dict:
    """Scene overrides of one chart point: ``setting`` is a safety factor, an rtol or a step [s]."""
    if method == "kick-drift":
        return {"integrator.safety": setting}
    if method == "damped-contact":
        return {"integrator.safety": setting, "integrator.contact_damping": "implicit"}
    if method == "rk45":
        return {"integrator.method": "rk45", "integrator.rtol": setting, "integrator.atol": setting * 1e-3}
    if method == "implicit":
        return {"integrator.method": "implicit", "integrator.contact_dt": setting, "integrator.unsafe": True}
    if method == "rigid":
        return {"probe.model": "rigid", "integrator.safety": setting}
    if method == "default":
        return {}
    raise ValueError(f"method {method!r} is not one of {METHODS}")


def parse_run(text: str) -> tuple[str, float]:
    """``"rk45:1e-10"`` -> ("rk45", 1e-10); a clear error for anything else."""
    method, _, setting = text.partition(":")
    if method not in RUN_METHODS or not setting:
        raise argparse.ArgumentTypeError(f"{text!r}: expected METHOD:SETTING with METHOD one of {RUN_METHODS}")
    try:
        return method, float(setting)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: the setting {setting!r} is not a number") from None


def pre_contact_state(base: dict, start: float) -> InitialConfig:
    """The rigid rung's pose and rates at ``start`` [s] after release, as an ``initial`` section.

    The rung moves the rest shape rigidly, so its points fit one rotation and one angular
    velocity exactly; the fit is checked against the rung's state (1e-9 m, 1e-9 m/s).
    """
    sim = Simulator(load_scene(SCENE, {**BODY, **base, "probe.model": "rigid"}))
    sim.run(start)
    if sim.events:
        raise ValueError(f"--start {start} s is after the first contact ({sim.events[0][1]:.4f} s)")
    s = sim.state
    x = s.origin + s.position
    rest = sim.probe.rest_position
    u, _, vt = np.linalg.svd((rest - rest.mean(axis=0)).T @ (x - x.mean(axis=0)))
    rotation = (u @ np.diag([1.0, 1.0, np.linalg.det(u @ vt)]) @ vt).T
    centre = x.mean(axis=0) - rotation @ rest.mean(axis=0)
    arm = x - x.mean(axis=0)
    relative = s.velocity - s.velocity.mean(axis=0)
    # v_i - mean v = omega x arm_i, solved for omega in the least-squares sense
    matrix = np.concatenate([np.cross(np.eye(3)[k], arm)[:, :, None] for k in range(3)], axis=2).reshape(-1, 3)
    omega = np.linalg.lstsq(matrix, relative.ravel(), rcond=None)[0]
    velocity = s.velocity.mean(axis=0) - np.cross(omega, x.mean(axis=0) - centre)
    initial = InitialConfig(position=tuple(centre), velocity=tuple(velocity),
                            attitude=tuple(quaternion_from_matrix(rotation)), angular_velocity=tuple(omega))
    check = Simulator(load_scene(SCENE, {**BODY, **base, "probe.model": "rigid", **initial_overrides(initial)})).state
    position_gap = np.abs(check.origin + check.position - x).max()
    velocity_gap = np.abs(check.velocity - s.velocity).max()
    if position_gap > 1e-9 or velocity_gap > 1e-9:
        raise RuntimeError(f"the rigid pose does not reproduce the rung's state: {position_gap:.2g} m, "
                           f"{velocity_gap:.2g} m/s")
    return initial


def initial_overrides(initial: InitialConfig) -> dict:
    return {f"initial.{name}": list(map(float, getattr(initial, name)))
            for name in ("position", "velocity", "attitude", "angular_velocity")}


def estimated_steps(method: str, setting: float, base: dict, explicit_time: float) -> float:
    """Kick-drift steps' worth of work an explicit run needs over ``explicit_time`` [s] (0 for others)."""
    if method not in ("kick-drift", "damped-contact", "rk45", "default"):
        return 0.0
    scene = load_scene(SCENE, {**BODY, **base, "integrator.fast_flight": False})
    stability = Simulator(scene).stability
    limit = stability["limit"]
    if method == "damped-contact":  # its steps, each a kick-drift step's evaluation and a damping stage or more
        return explicit_time / (setting * min(stability["contact"], stability["combined"]))
    if method == "rk45":
        return RK45_STEP_COST * explicit_time / limit
    safety = setting if method == "kick-drift" else scene.integrator.safety
    return explicit_time / (safety * limit)


def run_once(overrides: dict, until: float) -> dict:
    """Run a scene to ``until`` [s] after a compiling warm-up; CPU time, rebound energy, end centre of mass."""
    scene = load_scene(SCENE, {**BODY, **overrides})
    Simulator(scene).advance(1e-3)
    sim = Simulator(scene)
    start = time.process_time()
    sim.run(until)
    cpu = time.process_time() - start
    spells = contact_spells(sim.events)
    if not spells or spells[0][1] is None or len(spells) > 1:
        raise SimulationError(sim.state.time, "the window does not hold exactly one finished contact spell")
    com, _ = sim.centre_of_mass()
    near = sim.contact_kick or sim.integrator  # the steps near and in contact
    return {"cpu_s": cpu, "steps": near.steps, "rebound_kinetic_energy_j": float(sim.events[spells[0][3]][3]),
            "spell_start_s": spells[0][0], "spell_end_s": spells[0][1], "com": com,
            "ledger_balance_j": sim.ledger().balance}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--moduli", type=float, nargs="+", default=[1e6, 1e8, 2.01e11], help="chassis E [Pa]")
    parser.add_argument("--edge", type=float, default=0.1, help="chassis edge length [m] (default %(default)s)")
    parser.add_argument("--start", type=float, default=9.80, help="common pre-contact time after release [s]")
    parser.add_argument("--window", type=float, default=0.2, help="from --start through the first rebound [s]")
    parser.add_argument("--methods", nargs="+", default=list(METHODS), choices=METHODS, help="methods on the chart")
    parser.add_argument("--safeties", type=float, nargs="+", default=[0.9, 0.5, 0.25, 0.125, 1 / 16, 1 / 32],
                        help="kick-drift steps as fractions of the stability limit")
    parser.add_argument("--damped-safeties", type=float, nargs="+", default=[0.9, 0.5, 0.25, 0.125],
                        help="damped-contact steps as fractions of its limit (contact, undamped shell)")
    parser.add_argument("--rtols", type=float, nargs="+", default=[1e-3, 1e-5, 1e-7],
                        help="RK45 relative tolerances (atol = rtol * 1e-3 m)")
    parser.add_argument("--implicit-steps", type=float, nargs="+", default=[2e-3, 1e-3, 5e-4, 2.5e-4, 1.25e-4, 6.25e-5, 3.125e-5],
                        help="implicit steps near and in contact [s]")
    parser.add_argument("--rigid-safeties", type=float, nargs="+", default=[0.5, 0.125],
                        help="rigid-rung steps as fractions of its contact limit")
    parser.add_argument("--references", type=parse_run, nargs="+",
                        default=[("rk45", 1e-10), ("rk45", 1e-10), ("implicit", 3.90625e-6)],
                        help="reference run per modulus, METHOD:SETTING")
    parser.add_argument("--checks", type=parse_run, nargs="+",
                        default=[("kick-drift", 1 / 128), ("implicit", 3.90625e-6), ("implicit", 7.8125e-6)],
                        help="second reference per modulus (another kind, or twice the step), METHOD:SETTING")
    parser.add_argument("--max-steps", type=float, default=2e6,
                        help="explicit runs needing more kick-drift steps' worth of work are not run")
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "figures", help="folder for CSV and PNG")
    parser.add_argument("--plot", type=Path, nargs="+",
                        help="only merge these CSVs into --out's CSV and redraw the chart")
    args = parser.parse_args(argv)
    if args.plot:
        rows = [r for path in args.plot for r in read_csv(path)]
        write_csv(rows, args.out / "work_precision.csv")
        plot(rows, args.out / "work_precision.png")
        return 0
    if not (len(args.references) == len(args.checks) == len(args.moduli)):
        parser.error(f"--references ({len(args.references)}) and --checks ({len(args.checks)}) need one entry "
                     f"per modulus ({len(args.moduli)})")
    if not 0 < args.start or not 0 < args.window:
        parser.error(f"--start {args.start} and --window {args.window} must be positive [s]")

    sweeps = {"kick-drift": args.safeties, "damped-contact": args.damped_safeties, "rk45": args.rtols, "implicit": args.implicit_steps,
              "rigid": args.rigid_safeties, "default": [0.5]}
    runs = [(method, setting) for method in args.methods for setting in sweeps[method]]
    rows = []
    with tqdm(total=len(args.moduli) * (3 + len(runs)), unit="run") as bar:
        for modulus, reference, check in zip(args.moduli, args.references, args.checks):
            base = {"probe.material": modulus, "probe.edge_length": args.edge}
            window = {**base, **initial_overrides(pre_contact_state(base, args.start))}
            bar.update()
            results = {}
            for kind, (method, setting) in (("reference", reference), ("check", check)):
                results[kind] = run_once({**window, **overrides_for(method, setting)}, args.window)
                rows.append(row(modulus, kind, f"{method}:{setting:g}", results[kind], results["reference"],
                                args.start, args.window))
                bar.update()
            for method, setting in runs:
                bar.set_postfix_str(f"E={modulus:.0e} {method} {setting:g}")
                from_release = method == "default"
                explicit_time = args.window + (args.start if from_release else 0.0)  # an upper bound
                needed = estimated_steps(method, setting, {**base, **overrides_for(method, setting)}, explicit_time)
                if needed > args.max_steps:
                    rows.append(row(modulus, method, setting, None, results["reference"], args.start, args.window,
                                    f"not run: about {needed:.1e} kick-drift steps"))
                else:
                    overrides = {**(base if from_release else window), **overrides_for(method, setting)}
                    try:
                        result = run_once(overrides, args.window + (args.start if from_release else 0.0))
                        if from_release:  # same time origin as the window's reference
                            result = {**result, "spell_start_s": result["spell_start_s"] - args.start,
                                      "spell_end_s": result["spell_end_s"] - args.start}
                        rows.append(row(modulus, method, setting, result, results["reference"], args.start,
                                        args.window))
                    except SimulationError as error:
                        rows.append(row(modulus, method, setting, None, results["reference"], args.start,
                                        args.window, f"failed: {error}"))
                bar.update()
    write_csv(rows, args.out / "work_precision.csv")
    print_table(rows, [("E [Pa]", "young_modulus_pa", ".0e"), ("method", "method", "s"), ("setting", "setting", "s"),
                       ("CPU [s]", "cpu_s", ".3g"), ("steps", "steps", ".0f"), ("rebound KE [J]", "rebound_kinetic_energy_j", ".5f"),
                       ("KE error", "kinetic_energy_error", ".2e"), ("position error [m]", "position_error_m", ".2e"),
                       ("status", "status", "s")])
    plot(rows, args.out / "work_precision.png")
    return 0


def row(modulus: float, method: str, setting, result: dict | None, reference: dict | None, start: float,
        window: float, status: str = "ok") -> dict:
    """One CSV row; errors against ``reference``; NaN where the run was not made; times [s] from release."""
    nan = float("nan")
    result = result or {}
    com = result.get("com", np.full(3, nan))
    ke = result.get("rebound_kinetic_energy_j", nan)
    ref_ke = reference["rebound_kinetic_energy_j"] if reference else ke
    return {
        "young_modulus_pa": modulus, "method": method, "setting": format(setting, "g") if isinstance(setting, float)
        else setting, "status": status, "cpu_s": result.get("cpu_s", nan), "steps": result.get("steps", nan),
        "rebound_kinetic_energy_j": ke, "kinetic_energy_error": abs(ke - ref_ke) / ref_ke,
        "position_error_m": float(np.linalg.norm(com - reference["com"])) if reference else 0.0,
        "spell_start_s": result.get("spell_start_s", nan) + start, "spell_end_s": result.get("spell_end_s", nan) + start,
        "end_time_s": start + window, "com_x_m": com[0], "com_y_m": com[1], "com_z_m": com[2],
        "ledger_balance_j": result.get("ledger_balance_j", nan),
    }


def read_csv(path: Path) -> list[dict]:
    """Rows of a chart CSV, numbers as floats."""
    return plotting.read_csv(path, ("method", "setting", "status"))


STYLE = {"kick-drift": ("o-", "C0"), "damped-contact": ("v-", "C5"), "rk45": ("s--", "C1"), "implicit": ("D-.", "C2"), "rigid": ("^:", "C4"),
         "default": ("*", "C3")}


def plot(rows: list[dict], path: Path) -> None:
    """Two rows (rebound-energy error, position error) by one column per modulus, against CPU time."""
    plt = pyplot()
    moduli = sorted({r["young_modulus_pa"] for r in rows})
    done_kd = [r for r in rows if r["method"] == "kick-drift" and r["status"] == "ok"]
    per_step = sum(r["cpu_s"] for r in done_kd) / sum(r["steps"] for r in done_kd) if done_kd else float("nan")
    fig, axes = plt.subplots(2, len(moduli), figsize=(5.2 * len(moduli), 8.5), squeeze=False)
    for col, modulus in enumerate(moduli):
        mine = [r for r in rows if r["young_modulus_pa"] == modulus]
        check = next((r for r in mine if r["method"] == "check"), None)
        reference = next((r for r in mine if r["method"] == "reference"), None)
        missing = []
        for method, (marker, colour) in STYLE.items():
            done = sorted((r for r in mine if r["method"] == method and r["status"] == "ok"),
                          key=lambda r: -float(r["setting"]))  # along the sweep, coarse to fine
            skipped = [r for r in mine if r["method"] == method and r["status"] != "ok"]
            not_run = [r for r in skipped if r["status"].startswith("not run")]
            if not_run:
                steps = min(float(r["status"].split("about ")[1].split()[0]) for r in not_run)
                missing.append(f"{method} {', '.join(r['setting'] for r in not_run)}: not run (>= {steps:.1e} steps, "
                               f">= {steps * per_step / 3600:.2g} h CPU)")
            missing += [f"{method} {r['setting']}: {r['status'].replace('simulation failed ', '')[:62]}"
                        for r in skipped if not r["status"].startswith("not run")]
            if not done:
                continue
            label = {"default": "default configuration (kick-drift 0.5, fast path) from release",
                     "rigid": "rigid rung (a model rung)"}.get(method, method)
            for ax, key in zip(axes[:, col], ("kinetic_energy_error", "position_error_m")):
                ax.loglog([r["cpu_s"] for r in done], [max(r[key], 1e-12) for r in done], marker, color=colour,
                          markersize=14 if method == "default" else 6, label=label)
                for r in done:
                    ax.annotate(r["setting"], (r["cpu_s"], max(r[key], 1e-12)), fontsize=6, xytext=(3, 3),
                                textcoords="offset points")
        for ax, key in zip(axes[:, col], ("kinetic_energy_error", "position_error_m")):
            if check is not None and check[key] > 0:
                ax.axhline(check[key], color="k", ls=":", lw=1,
                           label=f"reference {reference['setting']} vs check {check['setting']}")
            ax.set_xlabel("CPU time [s]")
            ax.grid(True, which="both", alpha=0.3)
        axes[0, col].set_title(f"E = {modulus:.3g} Pa")
        axes[0, col].set_ylabel("relative error of the rebound kinetic energy")
        axes[1, col].set_ylabel("centre-of-mass error at the window's end [m]")
        axes[0, col].legend(fontsize=7, loc="best")
        if missing:
            axes[1, col].text(0.98, 0.98, "\n".join(missing), transform=axes[1, col].transAxes, fontsize=6.5,
                              va="top", ha="right", bbox={"facecolor": "white", "alpha": 0.85, "edgecolor": "0.7"})
    end = max(r["end_time_s"] for r in rows)
    fig.suptitle(f"work-precision on the paper's scene: a common pre-contact state through the first rebound "
                 f"(to {end:.2f} s after release)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)


if __name__ == "__main__":
    raise SystemExit(main())
