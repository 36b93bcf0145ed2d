"""Shared output of the figure scripts: the CSV behind each chart, a markdown table, matplotlib off-screen."""

from __future__ import annotations

import csv
from pathlib import Path


def write_csv(rows: list[dict], path: Path) -> None:
    """Write ``rows`` (dicts with the same keys) as CSV, creating the folder."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


def read_csv(path: Path, text: tuple[str, ...], drop_empty: bool = False) -> list[dict]:
    """Rows of a CSV written by :func:`write_csv`: the ``text`` columns as strings, the others as floats where
    they parse (as strings where not); ``drop_empty`` leaves out empty cells."""
    def value(key, cell):
        if key in text:
            return cell
        try:
            return float(cell)
        except ValueError:
            return cell

    with open(path) as handle:
        return [{k: value(k, v) for k, v in r.items() if not (drop_empty and v == "")} for r in csv.DictReader(handle)]


def print_table(rows: list[dict], columns: list[tuple[str, str, str]]) -> None:
    """Print a markdown table; ``columns`` are (header, key, format spec); a None cell prints as ``-``."""
    print("| " + " | ".join(header for header, _, _ in columns) + " |")
    print("|" + "---|" * len(columns))
    for row in rows:
        cells = ("-" if row[key] is None else format(row[key], spec) for _, key, spec in columns)
        print("| " + " | ".join(cells) + " |")


def plot_height_and_displacement(axes, t, height, com) -> None:
    """On two axes: ``height`` [m] above the surface, and the displacement of ``com`` (n, 3) [m]
    from its first sample (x, y, z and total), against time ``t`` [s]."""
    import numpy as np

    axes[0].plot(t, height)
    axes[0].set_ylabel("centre of mass above surface [m]")
    displacement = com - com[0]
    for k, name in enumerate("xyz"):
        axes[1].plot(t, displacement[:, k], label=name)
    axes[1].plot(t, np.linalg.norm(displacement, axis=1), "k", label="total")
    axes[1].set_ylabel("displacement [m]")
    axes[1].legend()


def pyplot():
    """matplotlib.pyplot on the off-screen Agg backend."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt
