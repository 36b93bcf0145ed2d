"""A campaign folder's report: outcome probabilities, dispersion, distributions, sensitivity, figures.

:func:`write_report` reads the folder's landings (:class:`flexland_env.campaign.store.Store`) and writes
``DIR/summary.json`` and ``DIR/figures/`` (``dispersion.png``, ``cdfs.png``, ``sensitivity.png``):

* **probabilities** of success, settled, escaped, overturned, time limit and failure, each with its 95%
  Wilson score interval (:func:`wilson`; the method is named in the JSON);
* **drift** (the landing metrics' drift, first contact to rest) and the rest point's distance from the site,
  percentiles over the settled landings;
* **dispersion** of the rest points (settled and overturned landings) on the site's tangent plane: their
  mean, covariance and 2-sigma ellipse (:func:`ellipse`);
* **time to rest** (settled landings) and **contact spells** (every landing), percentiles and histogram;
* **sensitivity** of each outcome (:data:`SENSITIVITY_OUTPUTS`) to each drawn parameter (SALib): Sobol'
  first-order and total indices with bootstrap 95% intervals when the campaign's sampling is ``sobol``
  (on its first N (D + 2) landings), else PAWN (the median Kolmogorov-Smirnov distance between the
  output's distribution given a slice of the parameter and its whole distribution: a rank-based measure
  for any sample), with a dummy parameter beside the drawn ones: a uniform draw no outcome depends on,
  whose index is the level of the estimate's noise.
"""

from __future__ import annotations

import json
import math
import warnings
from pathlib import Path

import numpy as np

from .engine import OUTCOMES
from .store import Store, atomic_write

#: the normal quantile of a two-sided 95% interval.
Z95 = 1.959963984540054
PERCENTILES = (5, 25, 50, 75, 90, 95, 99)
#: the outputs the sensitivity analysis explains: every landing has them.
SENSITIVITY_OUTPUTS = {"success": "success (0/1)", "contact_spells": "contact spells",
                       "duration": "time to rest or to the end [s]", "distance_from_site": "distance from site [m]"}
#: the name of the PAWN analysis' dummy parameter (see :func:`sensitivity`).
DUMMY = "(dummy)"
#: a 2-sigma ellipse holds this share of a bivariate normal (1 - exp(-2^2 / 2)).
ELLIPSE_SHARE = 1.0 - math.exp(-2.0)


def wilson(k: int, n: int, z: float = Z95) -> dict:
    """The Wilson score interval of ``k`` successes in ``n`` trials (95% for the default ``z``)."""
    if n == 0:
        return {"low": None, "high": None, "confidence": 0.95, "method": "wilson"}
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    low = 0.0 if k == 0 else max(0.0, centre - half)  # exactly 0 and 1 at the ends (centre = half there)
    high = 1.0 if k == n else min(1.0, centre + half)
    return {"low": low, "high": high, "confidence": 0.95, "method": "wilson"}


def probability(flags: np.ndarray) -> dict:
    k, n = int(np.sum(flags)), int(len(flags))
    return {"p": k / n if n else None, "k": k, "n": n, "interval": wilson(k, n)}


def spread(values) -> dict:
    """Count, mean and :data:`PERCENTILES` of ``values`` (None entries left out)."""
    v = np.array([x for x in values if x is not None], dtype=float)
    if v.size == 0:
        return {"n": 0}
    return {"n": int(v.size), "mean": float(v.mean()),
            **{f"p{q}": float(np.percentile(v, q)) for q in PERCENTILES}}


def ellipse(points: np.ndarray, sigma: float = 2.0) -> dict:
    """The ``sigma`` covariance ellipse of ``points`` (n, 2) [m]: the points at Mahalanobis distance ``sigma``
    from their mean (a 2-sigma ellipse holds 86.5% of a bivariate normal). Semi-axes [m], the major axis'
    angle from the first axis [deg], and the share of the points inside."""
    points = np.asarray(points, dtype=float)
    if len(points) < 3:
        return {"n": int(len(points)), "sigma": sigma}
    mean = points.mean(axis=0)
    cov = np.cov(points, rowvar=False)
    values, vectors = np.linalg.eigh(cov)
    major = vectors[:, 1]
    inside = None
    if values[0] > 0:
        d = points - mean
        inside = float(np.mean(np.einsum("ij,jk,ik->i", d, np.linalg.inv(cov), d) <= sigma * sigma))
    return {"n": int(len(points)), "sigma": sigma, "mean": mean.tolist(), "covariance": cov.tolist(),
            "semi_major": float(sigma * math.sqrt(max(values[1], 0.0))),
            "semi_minor": float(sigma * math.sqrt(max(values[0], 0.0))),
            "angle_deg": float(math.degrees(math.atan2(major[1], major[0])) % 180.0),
            "inside": inside, "normal_share": ELLIPSE_SHARE,
            "method": f"{sigma:g}-sigma covariance ellipse (Mahalanobis radius {sigma:g})"}


def _codes(campaign, name: str, column: list) -> np.ndarray:
    """A drawn parameter's values as numbers (a choice: the index of its value)."""
    d = campaign.parameters[name]
    if d.kind == "choice":
        labels = [str(v) for v in d.args]
        return np.array([labels.index(v) if isinstance(v, str) else labels.index(str(v)) for v in column], dtype=float)
    return np.asarray(column, dtype=float)


def sensitivity(campaign, columns: dict) -> dict:
    """Each :data:`SENSITIVITY_OUTPUTS` output's sensitivity to each drawn parameter (see the module docstring)."""
    names = sorted(campaign.drawn)  # the Sobol' design's order of dimensions
    if not names:
        return {"method": None, "note": "no drawn parameters"}
    problem = {"num_vars": len(names), "names": names, "bounds": [[0.0, 1.0]] * len(names)}
    n = len(columns["landing"])
    outputs = {}
    if campaign.sampling == "sobol":
        from SALib.analyze import sobol

        block = len(names) + 2
        used = (n // block) * block
        method = "sobol"
        for out in SENSITIVITY_OUTPUTS:
            y = np.asarray(columns[out][:used], dtype=float)
            if used < 2 * block or np.ptp(y) == 0:
                outputs[out] = {"note": "constant output or too few landings"}
                continue
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                s = sobol.analyze(problem, y, calc_second_order=False, seed=campaign.seed)
            outputs[out] = {name: {"S1": float(s["S1"][k]), "S1_conf": float(s["S1_conf"][k]),
                                   "ST": float(s["ST"][k]), "ST_conf": float(s["ST_conf"][k])}
                            for k, name in enumerate(names)}
        return {"method": method, "landings_used": used, "confidence": 0.95,
                "index": "first-order S1 and total ST Sobol' indices, bootstrap intervals (SALib)",
                "outputs": outputs}
    from SALib.analyze import pawn

    # a dummy parameter that no outcome depends on: its index is the level of the estimate's noise
    names = names + [DUMMY]
    problem = {"num_vars": len(names), "names": names}
    x = np.column_stack([_codes(campaign, name, columns[name]) for name in names[:-1]]
                        + [np.random.default_rng(campaign.seed).random(n)])
    slices = max(2, min(10, n // 20))
    for out in SENSITIVITY_OUTPUTS:
        y = np.asarray(columns[out], dtype=float)
        if n < 20 or np.ptp(y) == 0:
            outputs[out] = {"note": "constant output or fewer than 20 landings"}
            continue
        problem["bounds"] = [[float(x[:, k].min()), float(x[:, k].max()) + 1e-12] for k in range(len(names))]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            s = pawn.analyze(problem, x, y, S=slices, seed=campaign.seed)
        outputs[out] = {name: {"median": float(s["median"][k]), "maximum": float(s["maximum"][k])}
                        for k, name in enumerate(names)}
    return {"method": "pawn", "landings_used": n, "slices": slices,
            "index": "PAWN: Kolmogorov-Smirnov distance between the output's conditional and unconditional "
                     "distributions over slices of the parameter (median and maximum over slices; SALib)",
            "dummy": f"'{DUMMY}' is a uniform draw no outcome depends on: an index at or below its index is noise",
            "outputs": outputs}


def summarise(campaign, columns: dict) -> dict:
    """The summary (see the module docstring) of a campaign's table as a dict of column lists."""
    outcome = np.array(columns["outcome"], dtype=object)
    settled = outcome == "settled"
    at_rest = settled | (outcome == "overturned")
    probabilities = {"success": probability(np.array(columns["success"], dtype=bool))}
    probabilities.update({o: probability(outcome == o) for o in OUTCOMES})
    rest = np.array([[x, y] for x, y, r in zip(columns["rest_x"], columns["rest_y"], at_rest) if r], dtype=float)
    spells = np.asarray(columns["contact_spells"], dtype=int)
    hist = {int(k): int(c) for k, c in zip(*np.unique(spells, return_counts=True))}

    def over(name, mask):
        return spread([v for v, m in zip(columns[name], mask) if m])

    return {
        "campaign": campaign.name, "landings": len(outcome), "model": campaign.model, "sampling": campaign.sampling,
        "seed": campaign.seed, "success_radius_m": campaign.outcomes["success_radius"],
        "probabilities": probabilities,
        "drift_m": over("drift", settled), "distance_from_site_m": over("distance_from_site", settled),
        "dispersion": {"points": "rest points of the settled and overturned landings on the site's tangent plane "
                                 "(tangent1, tangent2) [m]", "ellipse": ellipse(rest)},
        "time_to_rest_s": over("rest_time", settled),
        "contact_spells": {**spread(spells.tolist()), "histogram": hist},
        "failures": sorted({f for f in columns["failure"] if f is not None}),
        "sensitivity": sensitivity(campaign, columns),
        "run": {"wall_s_sum": float(np.sum(columns["wall_s"])), "cpu_s_sum": float(np.sum(columns["cpu_s"])),
                "workers": len(set(columns["worker"])),
                "hosts": sorted(set(columns["host"]))},
    }


def headline(summary: dict) -> dict:
    """The summary's main figures, for the terminal."""
    def p(name):
        q = summary["probabilities"][name]
        return f"{q['p']:.3f} [{q['interval']['low']:.3f}, {q['interval']['high']:.3f}] (wilson 95%)"

    e = summary["dispersion"]["ellipse"]
    return {"campaign": summary["campaign"], "landings": summary["landings"],
            **{f"P({o})": p(o) for o in ("success", "escaped", "overturned", "time_limit", "failure")},
            "drift_m_p50_p90": [summary["drift_m"].get("p50"), summary["drift_m"].get("p90")],
            "ellipse_2sigma_m": [e.get("semi_major"), e.get("semi_minor")]}


def write_report(root: str | Path, figures: bool = True) -> dict:
    """Write ``root/summary.json`` (and the figures) for a campaign folder; returns the summary with its
    ``headline``."""
    root = Path(root)
    campaign = Store.stored_campaign(root)
    table = Store(root, campaign).table()
    columns = table.to_pydict()
    summary = summarise(campaign, columns)
    summary["headline"] = headline(summary)
    text = json.dumps(summary, indent=2) + "\n"
    atomic_write(root / "summary.json", lambda tmp: tmp.write_text(text))
    if figures:
        from .figures import draw_figures

        (root / "figures").mkdir(exist_ok=True)
        draw_figures(campaign, columns, summary, root / "figures")
    return summary

