"""The report's figures: the dispersion map over the site, the outcome CDFs, the sensitivity bars."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .report import SENSITIVITY_OUTPUTS

COLOURS = {"settled": "tab:green", "overturned": "tab:red", "escaped": "tab:purple", "time_limit": "0.6",
           "failure": "black"}


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def draw_figures(campaign, columns: dict, summary: dict, folder: Path) -> list[Path]:
    """Write ``dispersion.png``, ``cdfs.png`` and ``sensitivity.png`` into ``folder``; returns their paths."""
    return [_dispersion(columns, summary, folder / "dispersion.png"), _cdfs(columns, folder / "cdfs.png"),
            _sensitivity(summary, folder / "sensitivity.png")]


def _dispersion(columns: dict, summary: dict, path: Path) -> Path:
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 6.0))
    outcome = np.array(columns["outcome"], dtype=object)
    for name in ("time_limit", "escaped", "failure"):
        mask = outcome == name
        if mask.any():
            ax.plot(np.array(columns["end_x"], float)[mask], np.array(columns["end_y"], float)[mask], "x", ms=3,
                    color=COLOURS[name], alpha=0.5, label=f"{name} (end) n={int(mask.sum())}")
    for name in ("settled", "overturned"):
        mask = outcome == name
        if mask.any():
            ax.plot(np.array(columns["rest_x"], float)[mask], np.array(columns["rest_y"], float)[mask], "o", ms=3,
                    color=COLOURS[name], alpha=0.6, label=f"{name} (rest) n={int(mask.sum())}")
    e = summary["dispersion"]["ellipse"]
    if "semi_major" in e:
        t = np.linspace(0.0, 2.0 * math.pi, 200)
        a, b, angle = e["semi_major"], e["semi_minor"], math.radians(e["angle_deg"])
        x, y = a * np.cos(t), b * np.sin(t)
        ax.plot(e["mean"][0] + x * math.cos(angle) - y * math.sin(angle),
                e["mean"][1] + x * math.sin(angle) + y * math.cos(angle), "-", color="tab:blue",
                label=f"2-sigma ellipse of the rest points ({a:.2f} x {b:.2f} m)")
    radius = summary["success_radius_m"]
    if radius:
        t = np.linspace(0.0, 2.0 * math.pi, 200)
        ax.plot(radius * np.cos(t), radius * np.sin(t), "--", color="k", lw=0.8, label=f"success radius {radius:g} m")
    ax.plot([0.0], [0.0], "k+", ms=12, mew=2, label="site")
    ax.set_xlabel("tangent1 [m]")
    ax.set_ylabel("tangent2 [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper right")
    ax.set_title(f"{summary['campaign']}: where {summary['landings']} landings ended (site frame)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def _cdfs(columns: dict, path: Path) -> Path:
    plt = _pyplot()
    outcome = np.array(columns["outcome"], dtype=object)
    settled = outcome == "settled"
    panels = (("drift", "drift, settled [m]", settled), ("rest_time", "time to rest, settled [s]", settled),
              ("contact_spells", "contact spells, every landing", np.ones(len(outcome), dtype=bool)))
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    for ax, (name, label, mask) in zip(axes, panels):
        v = np.sort([x for x, m in zip(columns[name], mask) if m and x is not None]).astype(float)
        if v.size:
            ax.step(v, np.arange(1, v.size + 1) / v.size, where="post")
        else:
            ax.text(0.5, 0.5, "none", transform=ax.transAxes, ha="center")
        ax.set_xlabel(label)
        ax.set_ylabel("fraction <=")
        ax.set_ylim(0, 1.02)
        ax.grid(alpha=0.3)
        ax.set_title(f"n = {v.size}")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def _sensitivity(summary: dict, path: Path) -> Path:
    plt = _pyplot()
    s = summary["sensitivity"]
    outputs = {k: v for k, v in (s.get("outputs") or {}).items() if "note" not in v}
    fig, ax = plt.subplots(figsize=(8, 0.9 + 0.35 * max(1, len(next(iter(outputs.values()), {}))) * max(1, len(outputs)) / 2))
    if not outputs:
        ax.text(0.5, 0.5, "no sensitivity: constant outputs or too few landings", ha="center", transform=ax.transAxes)
    else:
        names = list(next(iter(outputs.values())))
        key = "ST" if s["method"] == "sobol" else "median"
        width = 0.8 / len(outputs)
        for k, (out, values) in enumerate(outputs.items()):
            y = np.arange(len(names)) + k * width
            ax.barh(y, [values[n][key] for n in names], height=width, label=SENSITIVITY_OUTPUTS[out])
        ax.set_yticks(np.arange(len(names)) + 0.4 - width / 2, names, fontsize=7)
        ax.invert_yaxis()
        ax.set_xlabel("total Sobol' index ST" if key == "ST" else "PAWN index (median KS distance)")
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3, axis="x")
    ax.set_title(f"sensitivity of the outcomes to the drawn parameters ({s.get('method')})")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
