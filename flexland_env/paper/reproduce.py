"""Reproduce the paper's Sec. IV results and its Fig. 11: Figs. 11-16 and the landing table.

    flexland reproduce-paper [--out docs/figures] [--quick] [--physics default|literal|both]
                             [--shape NAME | --shape FILE.obj]

* Fig. 12: rebound kinetic energy after the first contact against the chassis Young's
  modulus (1 MPa .. 300 GPa), with the escape energy at the first contact site.
* Fig. 13: silicone (1 MPa), vulcanised rubber (10 MPa), polyurethane (100 MPa) and steel
  (201 GPa): displacement of the probe's centre of mass (total, x, y, z) and material and
  collision dissipation against time, from 0.1 m above the surface until the rebound is clear.
* Figs. 14-16: the silicone probe's 360 s landing: trajectory, distance of the centre of
  mass above the surface, displacement against time, and the probe at 0, 6.5, 150, 360 s.
* Fig. 11: the flexible dome ("straw hat", ``configs/paper_dome.yaml``: the silicone probe with a
  spherical-cap chassis) from 0.1 m above the surface until its rebound is clear: snapshots,
  its deformation and energies against time, and a rerun recording (``paper_fig11_dome.rrd``,
  in the cache folder unless ``--recording`` says otherwise: 2.3 MB, kept out of git).
* a table and ``paper_summary.json`` side by side with the paper's numbers (DESIGN.md section 2), with the
  landing sequence's calibration of each model (``calibration``: {"default", "literal"}: what
  ``scripts/calibrate_sequence.py`` wrote to the same folder, or null; the quick path runs its quick path).

Two models (``--physics``): the scenes as they are ("default": Koiter bending, the area contact law,
kick-drift), and the paper's own as printed ("literal": the switches ``LITERAL_SWITCHES`` of
``configs/paper_literal.yaml``, Eq. 9's hinge bending, the per-point contact law with each point's own
mass in Eq. 14, over each paper scene, so each material and modulus keeps its scene). The literal
model's flexible chassis up to ``RK45_MAX`` run on the paper's RK45 (``paper_literal.yaml``'s
tolerances); stiffer ones on the integrator their scene uses, and ``LITERAL_CHECK``'s run is made on
kick-drift too, to measure that integrator against RK45. The literal model's runs make a second
series on Fig. 12 (one CSV, column ``physics``), its landing Figs. 14-16 named ``paper[_quick]_literal_*``
and ``summary["literal"]`` (its claims, table, Fig. 12 rows and landing).

How each run is made: the built-in scenes ``configs/paper_<material>.yaml`` (the sweep's other
moduli override ``probe.material`` of ``paper_silicone.yaml``). Chassis below
``IMPLICIT_FROM`` are the flexible shell on the explicit step (Kelvin-Voigt-limited, 58 us at
1 MPa, proportional to 1/E); from ``IMPLICIT_FROM`` up to ``FLEXIBLE_MAX`` (the 100 MPa
polyurethane chassis) the flexible shell on the implicit scheme, with the integrator section of
``paper_polyurethane.yaml``; stiffer chassis use the rigid rung ``probe.model: rigid``, the
stiff limit (no chassis deformation). The full path adds cross-checks of the implicit scheme
(``IMPLICIT_CHECKS``): the 1, 20 and 50 MPa chassis on it, against their explicit runs, and the
100 MPa chassis at half its contact step. Each sweep run (and the dome) flies the probe from
release as one rigid body until it is ``APPROACH_GAP`` above the surface (:func:`approach`), runs
the scene's model from there and ends once the first contact spell is over, i.e. the probe has been clear of the surface for
``SPELL_GAP`` s (flexland_env/dynamics/metrics.py), or ``REBOUND_WAIT`` s after the first
contact. The landing runs the silicone scene from release for 360 s.

Every run is cached (one summary row in ``<cache>/runs.csv`` and its time series in
``<cache>/<run id>.csv``); a rerun computes only what is missing. ``--quick`` uses the coarse
chassis (``probe.edge_length: 0.15``), three moduli, the landing and the dome, both models, and
calibrates both models' landing sequence on their quick path; its outputs are named ``paper_quick_*``. The body is the scenes' own, the Bennu radar model (``bennu-radar``), unless
``--shape`` names another built-in body or a shape file; the output, the JSON and every figure
title say which.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import hashlib
import json
import shutil
import sys
import time
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation
from tqdm import tqdm

from ..plotting import print_table, write_csv
from .figures import plot_fig11, plot_fig12, plot_fig13, plot_landing_figures
from ..config import config_path, load_scene
from ..dynamics import Simulator
from ..dynamics.metrics import SPELL_GAP, contact_spells
from ..dynamics.steppers.rigid import RigidProbe
from ..probe.chassis import BLOCKS_MASS, CHASSIS_MASS
from ..recording.geometry import fit_rotation
from ..asteroid.builtin import builtin_label
from ..constants import BUILTIN_SHAPES

#: every run keeps kick-drift's step throughout (the scenes' damped kick clear of the surface off): the figures
#: in docs/PAPER.md were made so, and the damped kick's energy error on the paper landing (1.5e-3 of the energy
#: dissipated, docs/SPEED_ACCURACY.md "Damped kick") is above the 1e-3 balance this reproduction is held to.
KICK_DRIFT = {"integrator.free_dt": None}
#: the four materials of Fig. 13 and their scene files (built-in configs: :func:`scene_path`; the names are part
#: of the run cache's digests).
MATERIALS = {
    "silicone_rubber": ("configs/paper_silicone.yaml", 1.0e6),
    "vulcanised_rubber": ("configs/paper_vulcanised_rubber.yaml", 1.0e7),
    "polyurethane": ("configs/paper_polyurethane.yaml", 1.0e8),
    "steel": ("configs/paper_steel.yaml", 2.01e11),
}
#: Fig. 12's moduli [Pa]: 1-2-5 per decade on the flexible model, decades on the rigid rung.
SWEEP_FULL = (1e6, 2e6, 5e6, 1e7, 2e7, 5e7, 1e8, 1e9, 1e10, 1e11, 2.01e11, 3e11)
SWEEP_QUICK = (1e6, 3e6, 2.01e11)
#: the stiffest chassis [Pa] run on the flexible model (stiffer: the rigid rung).
FLEXIBLE_MAX = 1.0e8
#: flexible chassis this stiff [Pa] or stiffer run on the implicit scheme (the explicit step would be 0.58 us).
IMPLICIT_FROM = 1.0e8
#: the full path's cross-checks of the implicit scheme: (modulus [Pa], integrator.safety); the
#: implicit contact step is ``safety`` times the per-point contact limit (paper_polyurethane.yaml: 0.5,
#: 0.23 ms at 100 MPa; the limit grows as the chassis softens: 0.083 gives 1 MPa the same 0.23 ms).
IMPLICIT_CHECKS = ((1e6, 0.083), (2e7, 0.5), (5e7, 0.5), (1e8, 0.25))
#: a sweep run stops this long [s] after its first contact when the probe has not left by then.
REBOUND_WAIT = 20.0
#: a sweep run starts when the probe's lowest contact point is this far [m] above the surface (0.2 s at 0.5 m/s).
APPROACH_GAP = 0.1
#: the Fig. 11 scene (the flexible dome).
DOME_SCENE = "configs/paper_dome.yaml"
#: the paper's own model as printed: the switches of this scene (``LITERAL_SWITCHES``, and its RK45 where
#: ``RK45_MAX`` allows) set over each paper scene, so each material and modulus keeps its scene.
LITERAL_SCENE = "configs/paper_literal.yaml"
#: the fields that make the literal model: Eq. 9's hinge bending, Eqs. 13-15 per mass point, Eq. 14's m the point's.
LITERAL_SWITCHES = ("probe.bending", "contact.law", "contact.damping_mass")
#: the physics of each model of the reproduction: "default" the scenes as they are, "literal" the paper's own.
PHYSICS = ("default", "literal")
#: the literal model's flexible chassis up to this modulus [Pa] run on its RK45 (the 1 MPa sweep point and the
#: 360 s landing); stiffer ones (RK45's step falls as 1/E, as kick-drift's, and each of its steps costs six
#: right-hand sides and scipy's overhead: at 1 MPa it takes 16 times kick-drift's time on the quick path) on the
#: integrator the default model uses for that modulus, kick-drift's step or the implicit scheme, whose
#: agreement with RK45 ``LITERAL_CHECK`` measures.
RK45_MAX = 1.0e6
#: the literal model's cross-check of kick-drift's step against RK45: this material's run made both ways.
LITERAL_CHECK = "silicone_rubber"


def scene_path(scene: str) -> Path:
    """The built-in scene file of a ``configs/<name>.yaml`` entry of :data:`MATERIALS` or :data:`DOME_SCENE`."""
    return config_path(Path(scene).stem)
#: the Fig. 15 snapshot times [s] of the paper.
SNAPSHOT_TIMES = (0.0, 6.5, 150.0, 360.0)
#: the quick path's chassis edge [m] (the default is 0.1 m).
QUICK_EDGE = 0.15
#: the paper's Sec. IV.B numbers (DESIGN.md section 2).
PAPER = {"first_contact_s": 6.0, "later_contacts_s": [185.0, 235.0, 270.0, 310.0], "rest_s": 325.0,
         "drift_m": 19.0366, "overturned": False,
         "escapes": {"silicone_rubber": False, "vulcanised_rubber": False, "polyurethane": False, "steel": True}}


# ---------------------------------------------------------------------------------------- body
def resolve_body(shape: str | None) -> tuple[dict, str]:
    """Scene overrides for the body and a label saying which body it is.

    ``shape``: None (the scenes' own body), a built-in body's name or a shape-model file (km).
    """
    if shape is None:
        return {}, builtin_label(load_scene(scene_path(MATERIALS["silicone_rubber"][0])).asteroid.body)
    if shape in BUILTIN_SHAPES:
        return {"asteroid.shape": shape}, builtin_label(shape)
    path = Path(shape)
    if not path.is_file():
        raise SystemExit(f"--shape {shape}: neither a built-in body ({', '.join(BUILTIN_SHAPES)}) nor a file")
    return {"asteroid.shape_file": str(path.resolve()), "asteroid.units": "km"}, f"{path.name} (shape file, km)"


# ---------------------------------------------------------------------------------------- runs
class RunCache:
    """Finished runs: one summary row each in ``runs.csv``, their tables in ``<run id>[_<table>].csv``."""

    def __init__(self, folder: Path, fresh: bool = False):
        self.folder = folder
        self.fresh = fresh  # serve only the runs this cache stored itself
        self.stored = set()
        self.rows = {} if fresh else self._read_index()

    def _read_index(self) -> dict:
        index = self.folder / "runs.csv"
        if not index.is_file():
            return {}
        with open(index, newline="") as handle:
            return {row["run_id"]: row for row in csv.DictReader(handle)}

    @staticmethod
    def run_id(label: str, scene: str, overrides: dict) -> str:
        """``label`` plus a digest of the scene file (name and text) and the overrides."""
        text = scene_path(scene).read_text()
        digest = hashlib.sha1(json.dumps([scene, text, overrides], sort_keys=True).encode()).hexdigest()[:10]
        return f"{label}_{digest}"

    def _path(self, run_id: str, table: str) -> Path:
        return self.folder / (f"{run_id}.csv" if table == "series" else f"{run_id}_{table}.csv")

    def get(self, run_id: str, tables: tuple = ("series",)) -> tuple[dict, dict] | None:
        """(summary, {table: columns}) of a cached run, or None when any part is missing."""
        if run_id not in self.rows or (self.fresh and run_id not in self.stored) \
                or not all(self._path(run_id, t).is_file() for t in tables):
            return None
        loaded = {}
        for table in tables:
            with open(self._path(run_id, table), newline="") as handle:
                rows = list(csv.reader(handle))
            loaded[table] = {k: np.array([float(r[i]) for r in rows[1:]]) for i, k in enumerate(rows[0])}
        row = self.rows[run_id]
        return {k: json.loads(v) for k, v in row.items() if k != "run_id" and v != ""}, loaded

    def put(self, run_id: str, summary: dict, tables: dict) -> None:
        """Store a run's summary and its tables (each a dict of equal-length columns).

        The index is read again first, so that runs another process stored meanwhile stay in it.
        """
        for table, columns in tables.items():
            write_csv([dict(zip(columns, values)) for values in zip(*columns.values())], self._path(run_id, table))
        self.rows = {**self._read_index(), **self.rows}
        self.rows[run_id] = {"run_id": run_id, **{k: json.dumps(v) for k, v in summary.items()}}
        self.stored.add(run_id)
        keys = sorted({k for row in self.rows.values() for k in row}, key=lambda k: (k != "run_id", k))
        write_csv([{k: row.get(k, "") for k in keys} for row in self.rows.values()], self.folder / "runs.csv")


def series_of(sim: Simulator) -> dict:
    """The recorded samples as flat columns: time, centre of mass, energies, contacts."""
    s = sim.samples()
    com = s["com"]
    return {"time_s": s["time"], "com_x_m": com[:, 0], "com_y_m": com[:, 1], "com_z_m": com[:, 2],
            "height_m": -sim.asteroid.surface.query(com).depth, "kinetic_j": s["kinetic"],
            "material_dissipation_j": s["material_dissipation"],
            "collision_dissipation_j": s["collision_dissipation"], "contacts": s["contacts"],
            "up_dot_normal": s["up_dot_normal"]}


def summary_of(sim: Simulator, wall: float, stop: str) -> dict:
    """What one run measured (landing metrics, ledger, cost) as JSON-able values."""
    metrics = sim.metrics().as_dict()
    ledger = sim.ledger()
    return {**metrics, "material": sim.probe.material.name, "young_modulus_pa": sim.probe.material.young_modulus,
            "model": sim.scene.probe.model, "edge_length_m": sim.scene.probe.edge_length,
            "integrator": sim.integrator.name, "dt_s": sim.dt, "steps": int(sim.integrator.steps),
            "wall_s": wall, "stop": stop, "ledger_balance_j": ledger.balance,
            "material_dissipation_j": ledger.material_dissipation,
            "collision_dissipation_j": ledger.collision_dissipation}


def rebound_is_clear(sim: Simulator) -> bool:
    """True once the first contact spell has ended ``SPELL_GAP`` s ago (its rebound energy is then known)."""
    spells = contact_spells(sim.events)
    if not spells:
        return False
    end = spells[0][1]
    return end is not None and (len(spells) > 1 or sim.state.time - end >= SPELL_GAP)


def lowest_clearance(sim: Simulator) -> float:
    """Distance [m] of the chassis' lowest contact surface (its bottom, or a block's) above the surface."""
    n = len(sim.probe.chassis.vertices)
    depth = sim.asteroid.surface.query(sim.state.origin + sim.state.position[:n]).depth
    return float(-np.max(depth + sim.probe.contact_offset[:n]))


def approach(scene_file: str, overrides: dict) -> tuple[float, dict]:
    """Fly the probe as a rigid body from release until it is ``APPROACH_GAP`` above the surface.

    Returns the time [s] reached and ``initial.*`` overrides that start a run there: chassis
    centre, its velocity, attitude and angular velocity relative to the rotating frame. In flight
    the flexible model is rigid too (its fast path), so this is the state it would reach; the
    rigid rung only avoids the full model's small step over the last metres of the fall.
    """
    sim = Simulator(load_scene(scene_path(scene_file), {**overrides, "probe.model": "rigid"}))
    while lowest_clearance(sim) > APPROACH_GAP:
        if contact_spells(sim.events):
            raise RuntimeError(f"{scene_file}: contact before the approach gap {APPROACH_GAP} m was reached")
        sim.advance(sim.state.time + 0.01)
    n = len(sim.probe.chassis.vertices)
    rest, now = sim.probe.rest_position[:n], sim.state.position[:n]
    u, _, vt = np.linalg.svd((rest - rest.mean(axis=0)).T @ (now - now.mean(axis=0)))
    rotation = vt.T @ np.diag([1.0, 1.0, np.linalg.det(vt.T @ u.T)]) @ u.T  # rest -> now (Kabsch)
    centre = now.mean(axis=0) - rotation @ rest.mean(axis=0)  # the chassis centre, relative to the origin
    body = RigidProbe(sim.model, sim.state, sim.work)
    rate = body.omega - np.array([0.0, 0.0, sim.asteroid.spin_rate])  # relative to the rotating frame
    x, y, z, w = Rotation.from_matrix(rotation).as_quat()
    return sim.state.time, {
        "initial.position": (sim.state.origin + centre).tolist(),
        "initial.velocity": (body.velocity + np.cross(rate, centre - body.centre)).tolist(),
        "initial.attitude": [float(w), float(x), float(y), float(z)], "initial.angular_velocity": rate.tolist()}


def first_rebound(scene_file: str, overrides: dict, cap: float) -> tuple[dict, dict]:
    """Run from the approach (:func:`approach`) until the rebound is clear.

    Or until ``REBOUND_WAIT`` s after the first contact, or ``cap`` [s]. Times in the summary
    and the series are from release (the approach time added back).
    """
    t0, start_state = approach(scene_file, overrides)
    sim = Simulator(load_scene(scene_path(scene_file), {**overrides, **start_state}))
    interval = sim.scene.simulation.sample_interval
    start = time.perf_counter()
    stop = "cap"
    bar = tqdm(total=cap, unit="s sim", leave=False, desc=f"{sim.probe.material.name} {sim.scene.probe.model}",
               bar_format="{desc}: {n:.1f}/{total:.0f} s [{elapsed}]")
    while sim.state.time < cap - 1e-9:
        before = sim.state.time
        sim.advance(min(cap, before + interval))
        bar.update(sim.state.time - before)
        if rebound_is_clear(sim):
            stop = "rebound clear"
            break
        spells = contact_spells(sim.events)
        if spells and sim.state.time - spells[0][0] >= REBOUND_WAIT:
            stop = f"no rebound within {REBOUND_WAIT:g} s of the first contact"
            break
    bar.close()
    summary, series = summary_of(sim, time.perf_counter() - start, stop), series_of(sim)
    return shift_times(summary, series, t0)


def shift_summary(summary: dict, t0: float) -> dict:
    """The summary's times of a run started at ``t0`` [s] after release, counted from release."""
    summary = {**summary, "start_s": t0, "duration": summary["duration"] + t0,
               "later_contact_times": [t + t0 for t in summary["later_contact_times"]]}
    for key in ("first_contact_time", "rest_time"):
        if summary[key] is not None:
            summary[key] += t0
    return summary


def shift_times(summary: dict, series: dict, t0: float) -> tuple[dict, dict]:
    """Times of a run started at ``t0`` [s] after release, counted from release."""
    return shift_summary(summary, t0), {**series, "time_s": series["time_s"] + t0}


def landing(scene_file: str, overrides: dict) -> tuple[dict, dict, dict]:
    """The 360 s landing: summary, samples, and the chassis vertices [m, body frame] at ``SNAPSHOT_TIMES``."""
    sim = Simulator(load_scene(scene_path(scene_file), overrides))
    start = time.perf_counter()
    snapshots = []
    bar = tqdm(total=SNAPSHOT_TIMES[-1], unit="s sim", leave=False, desc="360 s landing",
               bar_format="{desc}: {n:.1f}/{total:.0f} s [{elapsed}<{remaining}]")
    for t in SNAPSHOT_TIMES:
        while sim.state.time < t - 1e-9:
            before = sim.state.time
            sim.advance(min(t, before + sim.scene.simulation.sample_interval))
            bar.update(sim.state.time - before)
        vertices = sim.state.origin + sim.state.position[: len(sim.probe.chassis.vertices)]
        snapshots.append({"time_s": np.full(len(vertices), sim.state.time), "vertex": np.arange(len(vertices)),
                          "x_m": vertices[:, 0], "y_m": vertices[:, 1], "z_m": vertices[:, 2]})
    bar.close()
    snapshot_table = {k: np.concatenate([snap[k] for snap in snapshots]) for k in snapshots[0]}
    return summary_of(sim, time.perf_counter() - start, "duration"), series_of(sim), snapshot_table


def integrator_of(scene_file: str) -> dict:
    """The integrator section of a built-in scene as ``integrator.*`` overrides."""
    section = load_scene(scene_path(scene_file)).integrator
    return {f"integrator.{f.name}": getattr(section, f.name) for f in dataclasses.fields(section)}


def implicit_integrator() -> dict:
    """The implicit scheme's settings of ``paper_polyurethane.yaml`` as ``integrator.*`` overrides."""
    section = integrator_of(MATERIALS["polyurethane"][0])
    assert section["integrator.method"] == "implicit", \
        "paper_polyurethane.yaml: the 100 MPa chassis runs on the implicit scheme"
    return section


def rk45_integrator() -> dict:
    """The paper's integrator, ``paper_literal.yaml``'s (RK45), as ``integrator.*`` overrides."""
    section = integrator_of(LITERAL_SCENE)
    assert section["integrator.method"] == "rk45", "paper_literal.yaml: the paper's model runs on RK45"
    return section


def literal_switches() -> dict:
    """``LITERAL_SWITCHES`` as ``paper_literal.yaml`` sets them, as overrides."""
    scene = load_scene(scene_path(LITERAL_SCENE))
    return {field: getattr(getattr(scene, field.split(".")[0]), field.split(".")[1]) for field in LITERAL_SWITCHES}


def dome_deformation(sim: Simulator) -> tuple[float, float, float]:
    """How far the chassis is from its rest shape moved rigidly: (largest and RMS vertex distance [m]
    from the best-fitting rigid motion of the rest mesh (Kabsch), and the rise [m] of the apex over
    the rim centroid along the fitted axis; at rest: 0, 0 and the dome height)."""
    n = sim.probe.n_vertices
    rest, now = sim.probe.rest_position[:n], sim.state.position[:n]
    rotation = fit_rotation(rest, now)
    residual = (now - now.mean(axis=0)) - (rest - rest.mean(axis=0)) @ rotation.T
    distance = np.linalg.norm(residual, axis=1)
    apex = int(np.argmax(rest[:, 2]))
    rim = rest[:, 2] == 0.0
    rise = float((now[apex] - now[rim].mean(axis=0)) @ rotation[:, 2])
    return float(distance.max()), float(np.sqrt(np.mean(distance**2))), rise


def dome_run(scene_file: str, overrides: dict, recording: Path | None) -> tuple[dict, dict, dict]:
    """Fig. 11: the dome from the approach (:func:`approach`) until its rebound is clear (or the scene's duration).

    A frame of the rerun ``recording`` (None: none) and a sample per ``simulation.sample_interval``.
    Returns the summary (times from release), the series (time, deformation, energies) and the
    chassis vertices [m, body frame] at the first contact, the largest elastic energy, the end of
    the first contact spell and the last sample.
    """
    t0, start_state = approach(scene_file, overrides)
    sim = Simulator(load_scene(scene_path(scene_file), {**overrides, **start_state}))
    until = sim.scene.simulation.duration
    rows, shapes = [], []
    context = None
    if recording is not None:
        from flexland_env.recording import Recording

        context = Recording(recording, sim, run="dome")
    start = time.perf_counter()
    stop = "duration"
    with tqdm(total=until, unit="s sim", leave=False, desc="Fig. 11 dome",
              bar_format="{desc}: {n:.2f}/{total:.0f} s [{elapsed}]") as bar:
        while True:
            ledger = sim.ledger()
            largest, rms, rise = dome_deformation(sim)
            com = sim.centre_of_mass()[0]
            rows.append({"time_s": sim.state.time + t0, "com_x_m": com[0], "com_y_m": com[1], "com_z_m": com[2],
                         "deformation_max_m": largest, "deformation_rms_m": rms,
                         "rise_m": rise, "kinetic_j": ledger.kinetic, "elastic_j": ledger.membrane + ledger.bending,
                         "material_dissipation_j": ledger.material_dissipation,
                         "collision_dissipation_j": ledger.collision_dissipation, "balance_j": ledger.balance,
                         "contacts": int(np.sum(sim.work.in_contact))})
            shapes.append(sim.state.origin + sim.state.position[: sim.probe.n_vertices])
            if context is not None:
                context.frame()
            if rebound_is_clear(sim):
                stop = "rebound clear"
                break
            if sim.state.time >= until - 1e-9:
                break
            before = sim.state.time
            sim.advance(min(until, before + sim.scene.simulation.sample_interval))
            bar.update(sim.state.time - before)
    if context is not None:
        context.close()
    series = {k: np.array([r[k] for r in rows], dtype=float) for k in rows[0]}
    spells = contact_spells(sim.events)
    picks = [("first contact", spells[0][0] + t0 if spells else series["time_s"][0]),
             ("largest elastic energy", series["time_s"][int(np.argmax(series["elastic_j"]))]),
             ("end of the first contact", spells[0][1] + t0 if spells and spells[0][1] is not None
              else series["time_s"][-1]),
             ("last sample", series["time_s"][-1])]
    snapshots = []
    for name, when in picks:
        k = int(np.argmin(np.abs(series["time_s"] - when)))
        x = shapes[k]
        snapshots.append({"time_s": np.full(len(x), series["time_s"][k]), "vertex": np.arange(len(x)),
                          "x_m": x[:, 0], "y_m": x[:, 1], "z_m": x[:, 2]})
    summary = shift_summary(summary_of(sim, time.perf_counter() - start, stop), t0)
    summary.update(dome_height_m=sim.scene.probe.dome_height, snapshot_names=[name for name, _ in picks],
                   largest_deformation_m=float(series["deformation_max_m"].max()),
                   smallest_rise_m=float(series["rise_m"].min()), largest_elastic_j=float(series["elastic_j"].max()),
                   centre_of_mass_rebound_energy_j=centre_of_mass_rebound_energy(series) if stop == "rebound clear"
                   else None)
    return summary, series, {k: np.concatenate([snap[k] for snap in snapshots]) for k in snapshots[0]}


def run_dome(quick: bool, body: dict, cache: RunCache, recording: Path | None, only_cached: bool = False) -> dict:
    """Run (or load) Fig. 11's dome: {"summary", "series", "snapshots"}, or {} when not cached and ``only_cached``.

    A run is computed again when ``recording`` [.rrd] is asked for and absent (it is not cached).
    """
    overrides = {**body, **KICK_DRIFT, **({"probe.edge_length": QUICK_EDGE} if quick else {})}
    run_id = cache.run_id("dome", DOME_SCENE, {**overrides, "start": "approach"})
    cached = cache.get(run_id, ("series", "snapshots"))
    if cached is None or (recording is not None and not recording.is_file()):
        if only_cached:
            print("missing (not in the cache, not run): dome", file=sys.stderr)
            return {}
        summary, series, snapshots = dome_run(DOME_SCENE, overrides, recording)
        cache.put(run_id, summary, {"series": series, "snapshots": snapshots})
        cached = cache.get(run_id, ("series", "snapshots"))
    summary, loaded = cached
    return {"summary": {"label": "dome", "run_id": run_id, **summary}, **loaded}


def write_fig11(dome: dict, body_label: str, out: Path, prefix: str) -> None:
    """Fig. 11's CSV (the series; the snapshots in ``..._snapshots.csv``) and PNG."""
    col, snap = dome["series"], dome["snapshots"]
    write_csv([dict(zip(col, values)) for values in zip(*col.values())], out / f"{prefix}fig11_dome.csv")
    write_csv([dict(zip(snap, values)) for values in zip(*snap.values())], out / f"{prefix}fig11_dome_snapshots.csv")
    plot_fig11(dome, body_label, out / f"{prefix}fig11_dome.png")


def sweep_plan(quick: bool, body: dict, physics: str = "default") -> list[tuple[str, str, dict, str]]:
    """Fig. 12's runs as (label, scene file, overrides, role): the material scenes at their moduli, else
    silicone's; role "sweep", or "check" for the cross-checks (the default model's of the implicit scheme, on
    the full path; the literal model's of kick-drift's step against RK45).

    ``physics`` "literal": the paper's own model (``literal_switches``) over each scene, its flexible chassis
    up to ``RK45_MAX`` on RK45, the others on the integrator their scene (default model) uses.
    """
    literal = physics == "literal"
    common = {**body, **KICK_DRIFT, **({"probe.edge_length": QUICK_EDGE} if quick else {}),
              **(literal_switches() if literal else {})}
    plan = []
    for modulus in SWEEP_QUICK if quick else SWEEP_FULL:
        named = [name for name, (_, e) in MATERIALS.items() if e == modulus]
        scene = MATERIALS[named[0]][0] if named else MATERIALS["silicone_rubber"][0]
        overrides = dict(common) if named else {**common, "probe.material": modulus}
        if not named and modulus > FLEXIBLE_MAX:
            overrides["probe.model"] = "rigid"
        elif not named and modulus >= IMPLICIT_FROM:
            overrides.update(implicit_integrator())
        if literal and modulus <= RK45_MAX:
            overrides.update(rk45_integrator())
        plan.append((named[0] if named else f"E{modulus:.3g}", scene, overrides, "sweep"))
    if literal:
        label, scene, overrides, _ = next(run for run in plan if run[0] == LITERAL_CHECK)
        return plan + [(f"{label}_kick_drift", scene, {**overrides, **integrator_of(scene), **KICK_DRIFT}, "check")]
    for modulus, safety in () if quick else IMPLICIT_CHECKS:
        overrides = {**common, "probe.material": modulus, **implicit_integrator(), "integrator.safety": safety}
        plan.append((f"E{modulus:.3g}_implicit_safety{safety:g}", MATERIALS["silicone_rubber"][0], overrides,
                     "check"))
    return plan


def expected_cost(job: tuple) -> tuple:
    """Sort key: the rigid runs; then the paper's four materials and the landing; then the other moduli.

    Within each group by cost: a flexible run's steps grow as E (the step is ~ 1/E); the 360 s landing
    keeps the full model on for about 120 s of its hop (the chassis vibrates too much for the fast
    path), as much work as a 1 MPa rebound run fifteen times over.
    """
    label, scene, overrides, kind, role = job
    if kind == "landing":
        return (1, 15.0)
    if overrides.get("probe.model") == "rigid" or "steel" in scene:
        return (0, 0.0)
    modulus = overrides.get("probe.material", MATERIALS.get(label, (None, 1e6))[1])
    return (1 if label in MATERIALS else 2 if role == "sweep" else 3, modulus / 1e6)


def run_all(quick: bool, body: dict, cache: RunCache, only_cached: bool = False,
            physics: str = "default") -> tuple[list[dict], dict, dict, list]:
    """Run (or load) the sweep and the landing of one model (``physics``, one of :data:`PHYSICS`), cheap runs first.

    Returns the sweep's summaries (by modulus), their series by label, and the landing
    (summary, series, snapshots; empty when missing), and the labels of the missing runs.
    ``only_cached``: compute nothing, use what the cache holds. The landing is the sweep's silicone run's
    scene and overrides from release (for the literal model: on RK45).
    """
    plan = sweep_plan(quick, body, physics)
    silicone = [(scene, o) for label, scene, o, role in plan if label == "silicone_rubber" and role == "sweep"][0]
    jobs = [(label, scene, overrides, "rebound", role) for label, scene, overrides, role in plan]
    jobs.append(("landing_360s", *silicone, "landing", "landing"))
    jobs.sort(key=expected_cost)  # cheap runs first: an interrupted run leaves the most figures
    sweep, series, landed, missing = [], {}, {}, []
    prefix = "" if physics == "default" else f"{physics}_"
    for label, scene, overrides, kind, role in tqdm(jobs, unit="run", desc=f"paper runs ({physics})"):
        run_id = cache.run_id(prefix + label, scene,
                              overrides if kind == "landing" else {**overrides, "start": "approach"})
        tables = ("series", "snapshots") if kind == "landing" else ("series",)
        cached = cache.get(run_id, tables)
        if cached is None and only_cached:
            missing.append(prefix + label)
            continue
        if cached is None:
            if kind == "landing":
                summary, samples, snapshots = landing(scene, overrides)
                cache.put(run_id, summary, {"series": samples, "snapshots": snapshots})
            else:
                summary, samples = first_rebound(scene, overrides, cap=load_scene(scene_path(scene)).simulation.duration)
                cache.put(run_id, summary, {"series": samples})
            cached = cache.get(run_id, tables)
        summary, loaded = cached
        summary = {"label": label, "run_id": run_id, "role": role, **summary}
        if kind == "landing":
            landed = {"summary": summary, **loaded}
        else:
            sweep.append(summary)
            series[label] = loaded["series"]
    sweep.sort(key=lambda s: s["young_modulus_pa"])
    if missing:
        print(f"missing (not in the cache, not run): {', '.join(missing)}", file=sys.stderr)
    return sweep, series, landed, missing


def claims(sweep: list[dict], landed: dict) -> dict:
    """The paper's qualitative claims: True or False as measured here, None when the runs are missing.

    * rebound_falls_with_modulus: the rebound kinetic energy rises strictly from each modulus to
      the next stiffer one, over the sweep's runs (the cross-checks left out).
    * rubbers_captured: every chassis up to 100 MPa rebounds below the escape energy.
    * steel_escapes: the 201 GPa chassis rebounds above the escape energy.
    * silicone_rests_upright: the silicone probe is at rest within 360 s and not overturned.
    """
    sweep = [s for s in sweep if s["role"] == "sweep"]
    rebounds = [s["rebound_kinetic_energy"] for s in sweep]
    steel = [s for s in sweep if s["label"] == "steel"]
    rubbers = [s for s in sweep if s["young_modulus_pa"] <= FLEXIBLE_MAX]
    landing = landed.get("summary")
    return {
        "rebound_falls_with_modulus": None if len(rebounds) < 2 or None in rebounds
        else all(a < b for a, b in zip(rebounds, rebounds[1:])),
        "rubbers_captured": all(not s["escaped"] for s in rubbers) if rubbers else None,
        "steel_escapes": steel[0]["escaped"] if steel else None,
        "silicone_rests_upright": None if landing is None else landing["rest_time"] is not None
        and landing["rest_time"] <= SNAPSHOT_TIMES[-1] and landing["overturned"] is False,
    }


def _shown(value, spec: str = ".2f") -> str:
    if value is None:
        return "none in the run"
    if isinstance(value, list):
        return ", ".join(format(v, ".1f") for v in value) if value else "none"
    return format(value, spec) if isinstance(value, float) else str(value)


def landing_table(sweep: list[dict], landed: dict) -> list[dict]:
    """Rows (quantity, paper, here) comparing the 360 s landing and the escapes with the paper."""
    rows = []
    if landed:
        s = landed["summary"]
        rows = [
            {"quantity": "first contact [s]", "paper": _shown(PAPER["first_contact_s"], ".0f"),
             "here": _shown(s["first_contact_time"])},
            {"quantity": "later contacts [s]", "paper": _shown(PAPER["later_contacts_s"]),
             "here": _shown(s["later_contact_times"])},
            {"quantity": "rebound kinetic energy after the first contact [J]", "paper": "below the escape energy",
             "here": _shown(s["rebound_kinetic_energy"], ".3f")},
            {"quantity": "escape energy at the first contact site [J]", "paper": "not given",
             "here": _shown(s["escape_energy"], ".3f")},
            {"quantity": "at rest from [s]", "paper": _shown(PAPER["rest_s"], ".0f"), "here": _shown(s["rest_time"])},
            {"quantity": "drift, first contact to rest point [m]", "paper": _shown(PAPER["drift_m"], ".4f"),
             "here": _shown(s["drift"])},
            {"quantity": "overturned", "paper": "no",
             "here": {True: "yes", False: "no", None: "in flight at 360 s"}[s["overturned"]]},
        ]
    for run in sweep:
        if run["label"] in PAPER["escapes"]:
            rows.append({"quantity": f"{run['label']} escapes", "paper": "yes" if PAPER["escapes"][run["label"]]
                         else "no", "here": "yes" if run["escaped"] else "no"})
    return rows


def centre_of_mass_rebound_energy(series: dict) -> float:
    """``M v^2 / 2`` [J] of the centre of mass over the run's last ``SPELL_GAP`` s (the free flight after the rebound).

    ``v`` is the mean velocity of that second (position difference over time): in free flight it is
    the velocity half-way through, within ``g SPELL_GAP`` (8e-5 m/s on Bennu) of the rebound's.
    The rest of the rebound kinetic energy is the probe's rotation and vibration.
    """
    t = series["time_s"]
    i = int(np.searchsorted(t, t[-1] - SPELL_GAP - 1e-9))
    x = np.column_stack([series["com_x_m"], series["com_y_m"], series["com_z_m"]])
    v = (x[-1] - x[i]) / (t[-1] - t[i])
    return float(0.5 * (CHASSIS_MASS + BLOCKS_MASS) * v @ v)


def fig12_rows(sweep: list[dict], series: dict, physics: str) -> list[dict]:
    """Fig. 12's rows of one model's sweep (``physics``, one of :data:`PHYSICS`)."""
    return [{"physics": physics, "label": s["label"], "role": s["role"], "young_modulus_pa": s["young_modulus_pa"],
             "model": s["model"], "integrator": s["integrator"], "dt_s": s["dt_s"],
             "rebound_kinetic_energy_j": s["rebound_kinetic_energy"],
             "centre_of_mass_rebound_energy_j": centre_of_mass_rebound_energy(series[s["label"]])
             if s["stop"] == "rebound clear" else None,
             "escape_energy_j": s["escape_energy"], "escaped": s["escaped"],
             "first_contact_s": s["first_contact_time"], "material_dissipation_j": s["material_dissipation_j"],
             "collision_dissipation_j": s["collision_dissipation_j"], "steps": s["steps"], "wall_s": s["wall_s"],
             "stop": s["stop"]} for s in sweep]


def write_fig12(rows: list[dict], body_label: str, out: Path, prefix: str) -> None:
    """Fig. 12's CSV, PNG and printed table from the rows of both models (:func:`fig12_rows`)."""
    write_csv(rows, out / f"{prefix}fig12_rebound_vs_modulus.csv")
    plot_fig12(rows, body_label, out / f"{prefix}fig12_rebound_vs_modulus.png")
    print_table(rows, [("model", "physics", "s"), ("run", "label", "s"), ("E [Pa]", "young_modulus_pa", ".3g"),
                       ("chassis", "model", "s"), ("integrator", "integrator", "s"), ("step [s]", "dt_s", ".3g"),
                       ("rebound KE [J]", "rebound_kinetic_energy_j", ".4f"),
                       ("of it centre of mass [J]", "centre_of_mass_rebound_energy_j", ".4f"),
                       ("escape energy [J]", "escape_energy_j", ".3f"), ("escaped", "escaped", ""),
                       ("material dissipation [J]", "material_dissipation_j", ".3f"),
                       ("collision dissipation [J]", "collision_dissipation_j", ".3f"), ("steps", "steps", "d"),
                       ("wall [s]", "wall_s", ".1f")])


def write_fig13(sweep: list[dict], series: dict, body_label: str, out: Path, prefix: str) -> None:
    """Fig. 13's CSV and PNG: the four materials' displacement since the run's start and dissipation."""
    four = [s["label"] for s in sweep if s["label"] in MATERIALS]
    rows = []
    for label in four:
        col = series[label]
        d = np.column_stack([col["com_x_m"], col["com_y_m"], col["com_z_m"]])
        d = d - d[0]
        rows += [{"material": label, "time_s": t, "dx_m": a, "dy_m": b, "dz_m": c,
                  "displacement_m": float(np.linalg.norm([a, b, c])), "material_dissipation_j": m,
                  "collision_dissipation_j": k}
                 for t, (a, b, c), m, k in zip(col["time_s"], d, col["material_dissipation_j"],
                                                col["collision_dissipation_j"])]
    if rows:
        write_csv(rows, out / f"{prefix}fig13_materials.csv")
        plot_fig13(rows, four, body_label, out / f"{prefix}fig13_materials.png")


def write_landing(landed: dict, body_label: str, out: Path, prefix: str, model: str) -> None:
    """Figs. 14-16's CSVs and PNGs from the 360 s landing; ``model`` names the model in the titles."""
    col = landed["series"]
    com = np.column_stack([col["com_x_m"], col["com_y_m"], col["com_z_m"]])
    d = com - com[0]
    write_csv([{"time_s": t, "x_m": x, "y_m": y, "z_m": z} for t, (x, y, z) in zip(col["time_s"], com)],
              out / f"{prefix}fig14_trajectory.csv")
    write_csv([{"time_s": t, "height_m": h, "dx_m": a, "dy_m": b, "dz_m": c,
                "displacement_m": float(np.linalg.norm([a, b, c])), "contacts": n}
               for t, h, (a, b, c), n in zip(col["time_s"], col["height_m"], d, col["contacts"])],
              out / f"{prefix}fig16_distance_displacement.csv")
    snap = landed["snapshots"]
    write_csv([dict(zip(snap, values)) for values in zip(*snap.values())], out / f"{prefix}fig15_snapshots.csv")
    plot_landing_figures(landed, f"{model}, {body_label}", out, prefix)


#: the scene each model's landing sequence is calibrated on (``scripts/calibrate_sequence.py --config``).
CALIBRATED = {"default": "paper_silicone", "literal": "paper_literal"}
#: how the figures' titles name each model.
MODEL_NAMES = {"default": "default model", "literal": "the paper's model (hinge bending, per-point contact)"}


def calibration_of(out: Path, quick: bool, scene: str = CALIBRATED["default"]) -> dict | None:
    """The landing sequence's calibration of ``scene`` (``scripts/calibrate_sequence.py``) as written to ``out``,
    or None when it has not been run there."""
    from .calibrate import output_prefix

    path = out / f"{output_prefix(scene, quick)}calibration.json"
    return json.loads(path.read_text()) if path.is_file() else None


def calibrate_quick(out: Path, cache: RunCache, only_cached: bool = False) -> dict:
    """The quick path's calibration of each model (:data:`CALIBRATED`, ``calibrate_sequence.py --quick``):
    {physics: the calibration's JSON, or None when not cached and ``only_cached``}.

    Each is cached in a folder of the cache named by its scene's digest, and its JSON, CSV and PNG copied to ``out``.
    """
    from . import calibrate

    results = {}
    for physics, scene in CALIBRATED.items():
        folder = cache.folder / cache.run_id(f"calibration_{physics}", f"configs/{scene}.yaml", {"quick": True})
        prefix = calibrate.output_prefix(scene, True)
        if not (folder / f"{prefix}calibration.json").is_file():
            if only_cached:
                results[physics] = None
                continue
            folder.mkdir(parents=True, exist_ok=True)
            calibrate.write_outputs(calibrate.calibrate(scene, quick=True), folder)
        for suffix in ("json", "csv", "png"):
            if (folder / f"{prefix}calibration.{suffix}").is_file():
                shutil.copyfile(folder / f"{prefix}calibration.{suffix}", out / f"{prefix}calibration.{suffix}")
        results[physics] = calibration_of(out, True, scene)
    return results


def report(sweep: list[dict], series: dict, landed: dict, body_label: str, quick: bool, out: Path,
           missing: list | None = None, dome: dict | None = None, literal: dict | None = None,
           calibration: dict | None = None) -> dict:
    """Write the figures, their CSVs and ``paper[_quick]_summary.json``; print the tables; return the summary.

    ``literal``: the literal model's runs, ``{"sweep", "series", "landed", "missing"}`` as :func:`run_all`
    returns them (None: not run); ``calibration``: {physics: calibration JSON or None} (None: what
    ``scripts/calibrate_sequence.py`` wrote to ``out`` for each model).
    """
    prefix = "paper_quick_" if quick else "paper_"
    out.mkdir(parents=True, exist_ok=True)
    if dome:
        write_fig11(dome, body_label, out, prefix)
    rows12 = fig12_rows(sweep, series, "default")
    rows12_literal = fig12_rows(literal["sweep"], literal["series"], "literal") if literal else []
    if rows12 or rows12_literal:
        write_fig12(rows12 + rows12_literal, body_label, out, prefix)
    write_fig13(sweep, series, body_label, out, prefix)
    if landed:
        write_landing(landed, body_label, out, prefix, MODEL_NAMES["default"])
    if literal and literal["landed"]:
        write_landing(literal["landed"], body_label, out, f"{prefix}literal_", MODEL_NAMES["literal"])
    table = landing_table(sweep, landed)
    print()
    print_table(table, [("quantity", "quantity", "s"), ("paper", "paper", "s"), ("default model", "here", "s")])
    literal_summary = None
    if literal:
        literal_table = landing_table(literal["sweep"], literal["landed"])
        print_table(literal_table, [("quantity", "quantity", "s"), ("paper", "paper", "s"),
                                    ("literal model", "here", "s")])
        literal_summary = {"scene": LITERAL_SCENE, "switches": literal_switches(), "rk45_max_pa": RK45_MAX,
                           "missing_runs": literal["missing"], "claims": claims(literal["sweep"], literal["landed"]),
                           "table": literal_table, "fig12": rows12_literal,
                           "landing": literal["landed"].get("summary")}
    if calibration is None:
        calibration = {physics: calibration_of(out, quick, scene) for physics, scene in CALIBRATED.items()}
    walls = [s["wall_s"] for s in sweep] + ([landed["summary"]["wall_s"]] if landed else [])
    if literal:
        walls += [s["wall_s"] for s in literal["sweep"]] + \
            ([literal["landed"]["summary"]["wall_s"]] if literal["landed"] else [])
    summary = {"asteroid": body_label, "quick": quick, "edge_length_m": QUICK_EDGE if quick else 0.1,
               "missing_runs": missing or [], "paper": PAPER, "claims": claims(sweep, landed), "table": table,
               "literal": literal_summary, "calibration": calibration,
               "fig12": rows12, "landing": landed.get("summary"), "dome": dome.get("summary") if dome else None,
               "wall_s_total": float(sum(walls))}
    with open(out / f"{prefix}summary.json", "w") as handle:
        json.dump(summary, handle, indent=2)
    print(json.dumps({"claims": summary["claims"], "literal_claims": literal_summary and literal_summary["claims"],
                      "missing_runs": summary["missing_runs"], "wall_s_total": summary["wall_s_total"]}, indent=2))
    return summary


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``flexland reproduce-paper``."""
    parser.add_argument("--out", type=Path, default=Path("docs") / "figures", help="folder for PNG, CSV, JSON")
    parser.add_argument("--quick", action="store_true", help=f"coarse chassis ({QUICK_EDGE} m), moduli "
                        f"{', '.join(f'{e:.3g}' for e in SWEEP_QUICK)} Pa; outputs named paper_quick_*")
    parser.add_argument("--shape", metavar="NAME|FILE", help="the asteroid: a built-in body "
                        f"({', '.join(BUILTIN_SHAPES)}) or a shape-model file (km) (default: the scenes' own, "
                        "bennu-radar)")
    parser.add_argument("--cache", type=Path, default=Path("runs") / "reproduce_paper", help="folder of cached runs")
    parser.add_argument("--fresh", action="store_true", help="ignore the cache and run everything again")
    parser.add_argument("--only-cached", action="store_true", help="run nothing: draw what the cache holds and "
                        "name the missing runs")
    parser.add_argument("--physics", choices=(*PHYSICS, "both"), default="both",
                        help="the model of the runs: the scenes as they are (default), the paper's own "
                        f"({LITERAL_SCENE}'s switches over each scene: literal), or both (the default)")
    parser.add_argument("--recording", type=Path, help="the Fig. 11 dome's rerun recording (default: "
                        "paper[_quick]_fig11_dome.rrd in the cache folder; open it with: flexland view FILE.rrd)")


def run(args: argparse.Namespace) -> int:
    """``flexland reproduce-paper``: every run (or what is missing from the cache), then the figures and tables.

    The quick path also calibrates each model's landing sequence (:func:`calibrate_quick`); the full path reads
    the calibrations ``scripts/calibrate_sequence.py`` wrote to ``--out``.
    """
    body, body_label = resolve_body(args.shape)
    print(f"asteroid: {body_label}", file=sys.stderr)
    cache = RunCache(args.cache, fresh=args.fresh)
    if not args.only_cached:
        Simulator(load_scene(scene_path(MATERIALS["silicone_rubber"][0]), body)).advance(1e-3)  # compile untimed
    recording = args.recording or args.cache / f"paper{'_quick' if args.quick else ''}_fig11_dome.rrd"
    args.cache.mkdir(parents=True, exist_ok=True)
    args.out.mkdir(parents=True, exist_ok=True)
    empty = ([], {}, {}, [])
    sweep, series, landed, missing = empty
    dome = {}
    if args.physics in ("default", "both"):
        dome = run_dome(args.quick, body, cache, None if args.only_cached else recording, args.only_cached)
        sweep, series, landed, missing = run_all(args.quick, body, cache, args.only_cached)
        missing = missing + ([] if dome else ["dome"])
    literal = None
    if args.physics in ("literal", "both"):
        literal = dict(zip(("sweep", "series", "landed", "missing"),
                           run_all(args.quick, body, cache, args.only_cached, "literal")))
    calibration = None  # the full path: what scripts/calibrate_sequence.py wrote to --out
    if body:  # the calibrations are of the scenes' own body
        calibration = {physics: None for physics in CALIBRATED}
    elif args.quick:
        calibration = calibrate_quick(args.out, cache, args.only_cached)
    report(sweep, series, landed, body_label, args.quick, args.out, missing, dome, literal, calibration)
    return 0
