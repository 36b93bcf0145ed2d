"""The chassis edge length a tolerance allows (``probe.edge_length: auto``), from the measured convergence table.

The table (``convergence_table.csv`` beside this module, written by ``scripts/convergence.py --write-table``)
holds, per scene of the convergence study (a flat drop onto a plane, the paper's first contact), chassis
Young's modulus [Pa], bending model, contact law and edge length [m], the run's ``error``: the largest
relative difference of its rebound kinetic energies, dissipations, peak elastic energy and contact duration
from the run at ``reference_edge_m``, the finest edge measured for that scene, modulus, bending model and law
(docs/SPEED_ACCURACY.md, section "Chassis rung").

:func:`pick_edge_length` takes the scene's modulus, bending model and contact law and returns the coarsest
edge whose error is within the tolerance, conservatively:

* for each edge, the error is the largest over the table's scenes;
* a modulus between two measured ones takes, at each edge, the worse of the two (the table is not
  interpolated in log modulus: its two neighbours bound it); a measured modulus takes its own;
* only edges measured for every scene at those moduli count; when none of them is within the tolerance (the
  moduli's reference edges differ, and the finest common edge is off), the finest edge measured at either
  modulus, with a warning saying so.

What the table does not hold is refused with :class:`EdgeLengthError` naming what is missing and what the
table has: a bending model and contact law never measured together, or a modulus outside the measured range
(no extrapolation: give the edge length instead).
"""

from __future__ import annotations

import csv
import dataclasses
import warnings
from pathlib import Path

__all__ = ["TABLE", "TABLE_COLUMNS", "EdgeChoice", "EdgeLengthError", "pick_edge_length", "read_table"]

#: the packaged table.
TABLE = Path(__file__).with_name("convergence_table.csv")
TABLE_COLUMNS = ("scene", "young_modulus_pa", "bending", "contact_law", "edge_length_m", "reference_edge_m", "error")
_TEXT = ("scene", "bending", "contact_law")


class EdgeLengthError(ValueError):
    """The convergence table has no measurement for what was asked."""


@dataclasses.dataclass(frozen=True)
class EdgeChoice:
    """The picked ``edge_length`` [m], its ``error`` (the conservative one, see the module docstring) and
    ``reason``: which edge, why, against which reference, and the next coarser edge's error."""

    edge_length: float
    error: float
    reason: str


def bending_variant(bending: str, midedge: str) -> str:
    """The table's name of a bending model: ``hinge``, ``koiter`` (``probe.midedge: director``) or
    ``koiter-average`` (``probe.midedge: average``)."""
    if bending == "hinge":
        return "hinge"
    return "koiter" if midedge == "director" else "koiter-average"


def read_table(path: str | Path = TABLE) -> list[dict]:
    """The table's rows, numbers as floats; a clear error for a missing column."""
    with open(path, newline="") as handle:
        reader = csv.DictReader(handle)
        missing = [c for c in TABLE_COLUMNS if c not in (reader.fieldnames or [])]
        if missing:
            raise EdgeLengthError(f"{path}: the convergence table lacks the column(s) {missing}")
        return [{k: (r[k] if k in _TEXT else float(r[k])) for k in TABLE_COLUMNS} for r in reader]


def pick_edge_length(young_modulus: float, bending: str, contact_law: str, tolerance: float,
                     table: list[dict] | None = None) -> EdgeChoice:
    """The coarsest edge [m] whose measured error is within ``tolerance`` for a chassis of ``young_modulus``
    [Pa] with ``bending`` and ``contact_law`` (``table``: rows as :func:`read_table` gives; None: the packaged
    table)."""
    if not (isinstance(tolerance, (int, float)) and 0.0 < tolerance):
        raise ValueError(f"tolerance = {tolerance!r} is outside the allowed range (0, inf)")
    rows = read_table() if table is None else table
    mine = [r for r in rows if r["bending"] == bending and r["contact_law"] == contact_law]
    if not mine:
        held = sorted({(r["bending"], r["contact_law"]) for r in rows})
        raise EdgeLengthError(f"the convergence table has no runs of bending {bending!r} with contact law "
                              f"{contact_law!r}; it holds (bending, law) {held}")
    moduli = sorted({r["young_modulus_pa"] for r in mine})
    if not moduli[0] <= young_modulus <= moduli[-1]:
        raise EdgeLengthError(f"Young's modulus {young_modulus:.4g} Pa is outside the moduli the convergence "
                              f"table measured for {bending}, {contact_law}: {moduli}")
    below = max(m for m in moduli if m <= young_modulus)
    above = min(m for m in moduli if m >= young_modulus)
    near = [r for r in mine if r["young_modulus_pa"] in (below, above)]
    cells = {(r["scene"], r["young_modulus_pa"]) for r in near}
    errors: dict[float, dict[tuple, dict]] = {}
    for r in near:
        errors.setdefault(r["edge_length_m"], {})[(r["scene"], r["young_modulus_pa"])] = r
    complete = {edge: by_cell for edge, by_cell in errors.items() if set(by_cell) == cells}
    worst = {edge: max(by_cell.values(), key=lambda r: r["error"]) for edge, by_cell in errors.items()}
    edges = sorted(complete, reverse=True)
    where = (f"E = {young_modulus:.3g} Pa" if below == above
             else f"E = {young_modulus:.3g} Pa, between the measured {below:.3g} and {above:.3g} Pa (the worse counts)")
    head = f"probe.edge_length auto: {{edge:g}} m for {where}, {bending}, {contact_law}, probe.tolerance {tolerance:g}: "
    edge = next((e for e in edges if worst[e]["error"] <= tolerance), None)
    if edge is None:  # no edge measured everywhere is within: the finest edge measured anywhere there
        edge = min(errors)
        pick = worst[edge]
        reason = head.format(edge=edge) + (f"no edge measured in every scene is within the tolerance; the finest edge "
                                           f"measured, its largest known error {pick['error']:.2g} ({pick['scene']} "
                                           f"scene at {pick['young_modulus_pa']:.3g} Pa)")
        warnings.warn(reason, stacklevel=2)
        return EdgeChoice(edge, pick["error"], reason)
    pick = worst[edge]
    if pick["error"] == 0.0:
        reason = head.format(edge=edge) + "the finest edge measured, the reference of every scene there"
    else:
        reason = head.format(edge=edge) + (f"the coarsest edge within the tolerance, largest error {pick['error']:.2g} "
                                           f"({pick['scene']} scene at {pick['young_modulus_pa']:.3g} Pa, against "
                                           f"its {pick['reference_edge_m']:g} m mesh)")
    coarser = [e for e in edges if e > edge]
    if coarser:
        next_edge = min(coarser)
        reason += f"; {next_edge:g} m has {worst[next_edge]['error']:.2g} ({worst[next_edge]['scene']} scene)"
    return EdgeChoice(edge, pick["error"], reason)
