"""The paper's landing sequence put to the test: the regolith's restitution fitted to the first hop, the rest predicted.

    python scripts/calibrate_sequence.py [--config paper_silicone] [--quick] [--json [FILE]] [--out docs/figures]

The paper's silicone probe (Sec. IV.B) touches Bennu first at about 6 s, again near 185, 235, 270 and 310 s,
is at rest by 325 s, 19.04 m from its first contact point, upright. Of the contact parameters the paper leaves
open, the one that decides how high the probe hops is the regolith's normal restitution ``contact.restitution``
(each mass point's Eq. 14 damping is set from it): the rebound's normal speed, so the hop's length, grows with it.
So it is the calibration parameter, and the paper's *first hop only* is the calibration target:

* **fit**: the first hop's length ``T(e)``, from the first contact to the first contact spell that follows a
  flight of at least ``HOP_MIN`` s (shorter flights are the probe rocking on its rim and blocks after a touch), is
  brought to the paper's 185 - 6 = 179 s by Brent's method (``scipy.optimize.brentq``) on ``e`` within a bracket
  whose ends give hops on either side of 179 s (widened towards ``BRACKET_LIMITS`` when they do not);
* **prediction**: the scene is run at the fitted ``e`` over its 360 s, nothing else changed, and the later
  contacts, the hop landings, the rest time, the drift and the overturn verdict are set beside the paper's.
  The scene at its own ``e`` (the main job) is run beside it.

Scene: ``--config``, by default ``paper_silicone`` as it is (the Bennu radar model, the silicone chassis at 0.1 m
edges, kick-drift with the damped kick clear of the surface and the rigid fast path in flight; ``paper_literal``
is the paper's own model); ``--quick`` takes the coarse 0.15 m chassis and a looser tolerance on ``e``. Each
evaluation of ``T(e)`` stops at the hop's landing, at ``FIT_HORIZON`` s (a hop still longer than the target) or
once the probe has stayed down ``SETTLED`` s (no hop); metrics as in ``flexland_env/dynamics/metrics.py``. Outputs in ``--out``:
``<prefix>calibration.json`` (``<prefix>``: ``paper_``, ``paper_quick_``, and the scene's name after ``paper_``
for another scene than the default; every evaluation, the fit, the predictions, the paper's numbers, the table),
``.csv`` (the evaluations) and ``.png`` (the hop length against ``e``, and the heights of the two landings against
time with the paper's contacts marked); ``--json`` prints or writes the same JSON.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
from scipy.optimize import brentq
from tqdm import tqdm

from ..asteroid.builtin import builtin_label
from ..config import ConfigError, load_scene, parse_set
from ..dynamics import Simulator
from ..dynamics.metrics import contact_spells
from ..plotting import print_table, write_csv
from .reproduce import PAPER, QUICK_EDGE

#: the scene calibrated unless ``--config`` names another (the main job's).
SCENE = "paper_silicone"
#: the calibration parameter.
PARAMETER = "contact.restitution"
#: a flight at least this long [s] between two contact spells is a hop; the paper's shortest is 35 s.
HOP_MIN = 5.0
#: the paper's first hop [s]: first contact to the next contact.
TARGET_HOP = PAPER["later_contacts_s"][0] - PAPER["first_contact_s"]
#: the first bracket of ``e`` tried, and how far it may be widened.
BRACKET = (0.02, 0.3)
BRACKET_LIMITS = (1e-3, 1.0)
#: a fit's run stops here [s] when the hop has not landed: the hop is then longer than the target.
FIT_HORIZON = 3000.0
#: a fit's run also stops once the probe has been in contact this long [s] without a hop: it stays down.
SETTLED = 20.0
#: tolerance on ``e`` (absolute) of the fit, full and quick.
XTOL, XTOL_QUICK = 2e-4, 1e-3
#: what is known of the normal restitution of low-speed impacts on small bodies' regolith (for the report).
KNOWN_RESTITUTION = [
    {"what": "laboratory: cm-sized projectiles into simulated regolith (JSC-1) in microgravity, COLLIDE on the "
             "Space Shuttle, 1-120 cm/s",
     "restitution": "about 0.05", "source": "Colwell, J.E., Taylor, M. (1999), Icarus 138, 241-248"},
    {"what": "laboratory: PRIME (parabolic flights) and COLLIDE, 1-230 cm/s; at 1e-2 g the projectile only embeds, "
             "below 1e-4 g the slowest impacts rebound",
     "restitution": "0 (embedding); rebounds only at the lowest energies in microgravity",
     "source": "Brisset, J., et al. (2018), Progress in Earth and Planetary Science 5, 73"},
    {"what": "laboratory: a 10 cm sphere into quartz sand at 2-40 cm/s, effective gravity 0.2-1 m/s^2",
     "restitution": "0 (no rebound observed)", "source": "Murdoch, N., et al. (2017), MNRAS; arXiv:1702.05980"},
    {"what": "MASCOT (10 kg) on Ryugu, released 41 m up: after its first contact it bounced for 663 s, with four "
             "intermediate contacts, before it came to rest",
     "restitution": "hops of minutes in Ryugu's gravity: a fair fraction of the impact speed kept",
     "source": "Scholten, F., et al. (2019), A&A, doi:10.1051/0004-6361/201936757"},
    {"what": "Philae on 67P: its first touchdown was followed by a hop of almost two hours",
     "restitution": "a fair fraction of the impact speed kept (lander, damper and ground together)",
     "source": "Biele, J., et al. (2015), Science 349, aaa9816"},
]


def scene_overrides(quick: bool, restitution: float | None, extra: dict | None = None) -> dict:
    """The scene's overrides of a run: ``extra`` (``--set``), the quick path's chassis and the restitution (None:
    the scene's own)."""
    overrides = {**(extra or {}), **({"probe.edge_length": QUICK_EDGE} if quick else {})}
    if restitution is not None:
        overrides[PARAMETER] = float(restitution)
    return overrides


def hops(spells: list) -> list[tuple[float, float]]:
    """The hops between ``contact_spells``: (lift-off, landing) [s] of each flight of at least ``HOP_MIN`` s."""
    return [(spells[k - 1][1], spells[k][0]) for k in range(1, len(spells))
            if spells[k - 1][1] is not None and spells[k][0] - spells[k - 1][1] >= HOP_MIN]


def first_hop(config: str, restitution: float, quick: bool, extra: dict | None = None) -> dict:
    """Run the scene ``config`` at ``restitution`` until its first hop lands (or ``FIT_HORIZON``); the hop's length [s].

    ``hop_s`` is from the first contact to the hop's landing; when the hop has not landed by the horizon it is
    the horizon less the first contact (a lower bound), with ``landed`` False; when the probe stays in contact
    ``SETTLED`` s without a hop it is 0 (``settled`` True).
    """
    sim = Simulator(load_scene(config, scene_overrides(quick, restitution, extra)))
    interval = sim.scene.simulation.sample_interval
    cpu = time.process_time()
    landing, settled = None, False
    while sim.state.time < FIT_HORIZON - 1e-9:
        sim.advance(min(FIT_HORIZON, sim.state.time + interval))
        spells = contact_spells(sim.events)
        found = hops(spells)
        if found:
            landing = found[0][1]
            break
        if spells and spells[-1][1] is None and sim.state.time - spells[-1][0] >= SETTLED:
            settled = True
            break
    spells = contact_spells(sim.events)
    first = spells[0][0] if spells else None
    if first is None:
        raise RuntimeError(f"{PARAMETER}={restitution}: no contact within {FIT_HORIZON:g} s")
    end = landing if landing is not None else first if settled else sim.state.time
    return {"restitution": float(restitution), "first_contact_s": first, "landed": landing is not None,
            "settled": settled, "hop_landing_s": landing, "hop_s": end - first, "cpu_s": time.process_time() - cpu,
            "rebound_kinetic_energy_j": sim.metrics().rebound_kinetic_energy}


def fit(config: str, quick: bool, bracket: tuple[float, float], progress: bool = True,
        extra: dict | None = None, target: float = TARGET_HOP) -> dict:
    """Fit ``e`` so that the first hop lasts ``target`` [s]: every evaluation, the bracket used and the root.

    Returns ``{"evaluations", "bracket", "fitted"}``; ``fitted`` is None when no bracket within
    ``BRACKET_LIMITS`` straddles the target (the evaluations then say which way every ``e`` misses).
    """
    runs: dict[float, dict] = {}
    bar = tqdm(unit="run", desc="fit of the first hop", disable=not progress)

    def excess(e: float) -> float:
        if e not in runs:  # brentq evaluates the bracket's ends again
            runs[e] = first_hop(config, e, quick, extra)
            bar.update(1)
            bar.set_postfix_str(f"e={e:.4f} hop={runs[e]['hop_s']:.1f} s")
        return runs[e]["hop_s"] - target

    low, high = bracket
    f_low, f_high = excess(low), excess(high)
    while f_low > 0 and low > BRACKET_LIMITS[0] * (1 + 1e-9):
        low, high, f_high = max(low / 3.0, BRACKET_LIMITS[0]), low, f_low
        f_low = excess(low)
    while f_high < 0 and high < BRACKET_LIMITS[1] * (1 - 1e-9):
        low, f_low, high = high, f_high, min(high * 2.0, BRACKET_LIMITS[1])
        f_high = excess(high)
    fitted = None
    if f_low <= 0 <= f_high:
        fitted = float(brentq(excess, low, high, xtol=XTOL_QUICK if quick else XTOL, rtol=1e-6))
    bar.close()
    return {"evaluations": list(runs.values()), "bracket": [low, high], "fitted": fitted}


def landing(config: str, restitution: float | None, quick: bool, label: str, progress: bool = True,
            extra: dict | None = None) -> dict:
    """The scene ``config`` over its duration at ``restitution`` (None: the scene's own): its metrics, hops and
    heights above the surface."""
    sim = Simulator(load_scene(config, scene_overrides(quick, restitution, extra)))
    until = sim.scene.simulation.duration
    cpu = time.process_time()
    with tqdm(total=until, unit="s sim", desc=label, disable=not progress, leave=False,
              bar_format="{desc}: {n:.0f}/{total:.0f} s [{elapsed}]") as bar:
        while sim.state.time < until - 1e-9:
            before = sim.state.time
            sim.advance(min(until, before + sim.scene.simulation.sample_interval))
            bar.update(sim.state.time - before)
    metrics = sim.metrics().as_dict()
    samples = sim.samples()
    return {"label": label, "restitution": sim.scene.contact.restitution, "cpu_s": time.process_time() - cpu,
            **metrics, "hops_s": [list(h) for h in hops(contact_spells(sim.events))],
            "time_s": samples["time"].tolist(),
            "height_m": (-sim.asteroid.surface.query(samples["com"]).depth).tolist()}


def _times(values: list) -> str:
    return ", ".join(f"{v:.1f}" for v in values) if values else "none"


def _value(value, spec: str) -> str:
    return "none in the run" if value is None else format(value, spec)


def sequence_table(default: dict, calibrated: dict | None) -> list[dict]:
    """Rows (claim, paper, default, calibrated) of the landing sequence."""
    runs = {"default": default, "calibrated": calibrated}

    def row(claim: str, paper: str, read) -> dict:
        return {"claim": claim, "paper": paper,
                **{k: ("no fit" if r is None else read(r)) for k, r in runs.items()}}

    def overturn(r):
        return {True: "yes", False: "no", None: "in flight at the end"}[r["overturned"]]

    return [
        row("normal restitution e", "not given", lambda r: f"{r['restitution']:.4g}"),
        row("first contact [s]", f"{PAPER['first_contact_s']:.0f}", lambda r: _value(r["first_contact_time"], ".2f")),
        row("hop landings [s]", _times(PAPER["later_contacts_s"]), lambda r: _times([h[1] for h in r["hops_s"]])),
        row("all later contact spells [s]", _times(PAPER["later_contacts_s"]),
            lambda r: _times(r["later_contact_times"])),
        row("at rest from [s]", f"{PAPER['rest_s']:.0f}", lambda r: _value(r["rest_time"], ".1f")),
        row("drift, first contact to rest [m]", f"{PAPER['drift_m']:.2f}", lambda r: _value(r["drift"], ".2f")),
        row("overturned", "no", overturn),
    ]


def plot(result: dict, path: Path) -> None:
    """The hop length against ``e`` (the fit's evaluations), and the two landings' heights against time."""
    from ..plotting import pyplot

    plt = pyplot()
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 4.5))
    runs = sorted(result["fit"]["evaluations"], key=lambda r: r["restitution"])
    ax1.plot([r["restitution"] for r in runs], [r["hop_s"] for r in runs], "o-", label="first hop, this model")
    for r in runs:
        if not r["landed"]:
            ax1.annotate("not landed", (r["restitution"], r["hop_s"]), fontsize=7)
    ax1.axhline(TARGET_HOP, color="k", ls="--", lw=0.8, label=f"paper: {TARGET_HOP:.0f} s")
    if result["fit"]["fitted"] is not None:
        ax1.axvline(result["fit"]["fitted"], color="C3", lw=0.8, label=f"fitted e = {result['fit']['fitted']:.4f}")
    ax1.set_xscale("log")
    ax1.set_xlabel("normal restitution e")
    ax1.set_ylabel("first hop [s]")
    ax1.legend(fontsize=8)
    for key, colour in (("default", "C0"), ("calibrated", "C3")):
        run = result[key]
        if run:
            ax2.plot(run["time_s"], run["height_m"], color=colour, lw=0.8,
                     label=f"{key} (e = {run['restitution']:.4g})")
    for t in [PAPER["first_contact_s"], *PAPER["later_contacts_s"]]:
        ax2.axvline(t, color="k", ls=":", lw=0.8)
    ax2.axvline(PAPER["rest_s"], color="k", ls="--", lw=0.8, label="paper: contacts (dotted), rest (dashed)")
    ax2.set_yscale("symlog", linthresh=0.1)
    ax2.set_ylim(bottom=0.0)
    ax2.set_xlabel("time [s]")
    ax2.set_ylabel("centre of mass above the surface [m]")
    ax2.legend(fontsize=8)
    fig.suptitle(f"{result['scene']} on {result['asteroid']}: the landing sequence"
                 + (" (quick: 0.15 m chassis)" if result["quick"] else ""))
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def calibrate(config: str = SCENE, quick: bool = False, bracket: tuple[float, float] = BRACKET,
              progress: bool = True, extra: dict | None = None) -> dict:
    """Fit, then predict, on the scene ``config`` with the overrides ``extra``: the whole result (JSON-able)."""
    started = time.perf_counter()
    scene = load_scene(config, scene_overrides(quick, None, extra))
    fitted = fit(config, quick, bracket, progress, extra)
    default = landing(config, None, quick, "default landing", progress, extra)
    calibrated = (None if fitted["fitted"] is None
                  else landing(config, fitted["fitted"], quick, "calibrated landing", progress, extra))
    return {"scene": scene.name, "asteroid": scene.asteroid.body if scene.asteroid.shape_file else
            builtin_label(scene.asteroid.body), "quick": quick, "overrides": extra or {},
            "edge_length_m": QUICK_EDGE if quick else scene.probe.edge_length, "parameter": PARAMETER,
            "scene_restitution": scene.contact.restitution, "paper": PAPER, "target_first_hop_s": TARGET_HOP,
            "hop_min_s": HOP_MIN, "fit": fitted, "default": default, "calibrated": calibrated,
            "table": sequence_table(default, calibrated), "known_restitution": KNOWN_RESTITUTION,
            "wall_s_total": time.perf_counter() - started}


def summary_of(result: dict) -> dict:
    """The result without the landings' time series (what the paper reproduction's summary embeds)."""
    return {**result, **{k: {n: v for n, v in result[k].items() if n not in ("time_s", "height_m")}
                         for k in ("default", "calibrated") if result[k] is not None}}


def output_prefix(scene_name: str, quick: bool) -> str:
    """``paper_`` (``paper_quick_``) for the default scene, else ``paper_<scene>_`` with ``paper_`` not repeated."""
    own = "" if scene_name == SCENE else scene_name.removeprefix("paper_") + "_"
    return f"paper_{'quick_' if quick else ''}{own}"


def write_outputs(result: dict, out: Path) -> dict:
    """``<prefix>calibration.json`` (the result without the landings' time series, returned), ``.csv`` (the
    evaluations) and ``.png`` (:func:`plot`) in the folder ``out``."""
    prefix = output_prefix(result["scene"], result["quick"])
    summary = summary_of(result)
    (out / f"{prefix}calibration.json").write_text(json.dumps(summary, indent=2) + "\n")
    write_csv(result["fit"]["evaluations"], out / f"{prefix}calibration.csv")
    try:
        plot(result, out / f"{prefix}calibration.png")
    except ImportError:
        print("no figure: matplotlib is missing (pip install flexland-env[plot])", file=sys.stderr)
    return summary


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--config", default=SCENE, metavar="NAME|FILE",
                        help=f"the scene calibrated (default {SCENE}; paper_literal: the paper's own model)")
    parser.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                        help="override a scene field in every run, e.g. integrator.method=symplectic_euler "
                             "(repeatable)")
    parser.add_argument("--quick", action="store_true", help=f"coarse chassis ({QUICK_EDGE} m edges) and e to "
                        f"{XTOL_QUICK:g} (default: the scene's chassis, e to {XTOL:g})")
    parser.add_argument("--bracket", nargs=2, type=float, default=list(BRACKET), metavar=("LO", "HI"),
                        help=f"first bracket of e (default {BRACKET[0]:g} {BRACKET[1]:g}; widened within "
                             f"{BRACKET_LIMITS[0]:g}-{BRACKET_LIMITS[1]:g} when it does not straddle the target)")
    parser.add_argument("--out", type=Path, default=Path("docs") / "figures",
                        help="folder for <prefix>calibration.json, .csv and .png (default docs/figures)")
    parser.add_argument("--json", nargs="?", const="-", metavar="FILE",
                        help="the result as JSON: written to FILE, or printed when FILE is left out")
    parser.add_argument("--no-progress", action="store_true", help="no progress bars")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="calibrate_sequence", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    add_arguments(parser)
    args = parser.parse_args(argv)
    low, high = args.bracket
    if not BRACKET_LIMITS[0] <= low < high <= BRACKET_LIMITS[1]:
        parser.error(f"--bracket {low:g} {high:g}: need {BRACKET_LIMITS[0]:g} <= LO < HI <= {BRACKET_LIMITS[1]:g}")
    if not args.out.is_dir():
        parser.error(f"--out {args.out}: no such folder")
    if args.json not in (None, "-") and not Path(args.json).resolve().parent.is_dir():
        parser.error(f"--json {args.json}: the folder does not exist")
    try:
        extra = parse_set(args.set)
        if PARAMETER in extra:
            raise ConfigError(f"--set {PARAMETER}: it is the parameter fitted")
        load_scene(args.config, extra)
    except ConfigError as exc:
        parser.error(str(exc))
    result = calibrate(args.config, args.quick, (low, high), progress=not args.no_progress, extra=extra)
    summary = write_outputs(result, args.out)
    if args.json == "-":
        print(json.dumps(summary, indent=2))
    else:
        if args.json:
            Path(args.json).write_text(json.dumps(summary, indent=2) + "\n")
        print_table(result["table"], [("claim", "claim", "s"), ("paper", "paper", "s"),
                                      ("default", "default", "s"), ("calibrated", "calibrated", "s")])
        fitted = result["fit"]["fitted"]
        print(f"fitted {PARAMETER} = {fitted:.5g}" if fitted is not None else
              f"no {PARAMETER} within {BRACKET_LIMITS} gives a first hop of {TARGET_HOP:g} s")
    return 0
