"""The paper's qualitative claims (Sec. IV) on the quick path of ``flexland reproduce-paper``.

Quick path: coarse chassis (0.15 m edges), the radar model when present, moduli 1 MPa, 3 MPa
(flexible shell) and steel (rigid rung), and the silicone probe's 360 s landing. A claim that
does not reproduce is a strict expected failure whose reason holds the measured numbers, so the
test reports when it starts to hold. Full-resolution numbers: docs/PAPER.md.
"""

from __future__ import annotations

import numpy as np
import pytest

from flexland_env.config import load_scene
from flexland_env.dynamics import Simulator
from flexland_env.paper import reproduce as paper
from flexland_env.probe.model import chassis_material


@pytest.fixture(scope="module")
def cache_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("paper_cache")


@pytest.fixture(scope="module")
def quick(cache_dir):
    """The quick path's sweep and landing, run once for the module."""
    body, label = paper.resolve_body(None)
    sweep, series, landed, missing = paper.run_all(True, body, paper.RunCache(cache_dir))
    assert missing == []
    return {"body": body, "label": label, "sweep": sweep, "series": series, "landed": landed,
            "by_label": {s["label"]: s for s in sweep}}


def _rebounds(quick) -> str:
    return ", ".join(f"{s['label']} {s['rebound_kinetic_energy']:.3f} J" for s in quick["sweep"])


@pytest.mark.xfail(strict=True, reason="measured on the quick path (radar model, 0.15 m chassis): rebound "
                   "1.036 J at 1 MPa, 0.669 J at 3 MPa, 0.353 J for rigid steel: it rises as the modulus falls")
def test_rebound_energy_falls_as_the_modulus_falls(quick):
    rebounds = [s["rebound_kinetic_energy"] for s in quick["sweep"]]
    assert all(a < b for a, b in zip(rebounds, rebounds[1:])), _rebounds(quick)


def test_the_rubber_chassis_rebound_below_the_escape_energy(quick):
    rubbers = [s for s in quick["sweep"] if s["model"] == "flexible"]
    assert len(rubbers) == 2
    for run in rubbers:
        assert run["rebound_kinetic_energy"] < run["escape_energy"], _rebounds(quick)
        assert not run["escaped"]


@pytest.mark.xfail(strict=True, reason="measured on the quick path: rigid steel rebounds with 0.353 J against "
                   "an escape energy of 2.251 J (captured, like the rubbers)")
def test_the_steel_chassis_rebounds_above_the_escape_energy(quick):
    steel = quick["by_label"]["steel"]
    assert steel["rebound_kinetic_energy"] > steel["escape_energy"]


@pytest.mark.xfail(strict=True, reason="measured on the quick path: the silicone probe leaves the first contact "
                   "(8.42 s) with 1.031 J and is still rising, 28.0 m above the surface, at 360 s: no rest")
def test_the_silicone_probe_rests_within_360_s_without_overturning(quick):
    landing = quick["landed"]["summary"]
    assert landing["rest_time"] is not None and landing["rest_time"] <= 360.0
    assert landing["overturned"] is False


def test_the_runs_balance_their_energy(quick):
    """Conserved quantity: the ledger's balance is a small fraction of the energy dissipated."""
    for run in quick["sweep"]:
        dissipated = run["material_dissipation_j"] + run["collision_dissipation_j"]
        assert dissipated > 1.0
        assert abs(run["ledger_balance_j"]) < 1e-3 * dissipated, run["label"]


def test_starting_at_the_approach_matches_the_run_from_release(quick):
    """The sweep's silicone run starts 0.1 m above the surface after a rigid flight; the landing is released.

    The two differ only in how the last metres of the fall are integrated (rigid rung against
    the full model): measured +0.5% on the rebound (1.0358 against 1.0306 J); held to 1%.
    """
    approach = quick["by_label"]["silicone_rubber"]
    released = quick["landed"]["summary"]
    assert approach["start_s"] > 0.0
    assert approach["first_contact_time"] == pytest.approx(released["first_contact_time"], abs=0.01)
    assert approach["rebound_kinetic_energy"] == pytest.approx(released["rebound_kinetic_energy"], rel=0.01)


def test_stopping_once_the_rebound_is_clear_does_not_change_it(quick):
    """The sweep's early stop against the same run continued 5 s longer (rigid steel: cheap)."""
    steel = quick["by_label"]["steel"]
    scene = paper.MATERIALS["steel"][0]
    overrides = {**quick["body"], "probe.edge_length": paper.QUICK_EDGE}
    t0, start = paper.approach(scene, overrides)
    sim = Simulator(load_scene(paper.scene_path(scene), {**overrides, **start}))
    longer = sim.run(steel["duration"] - t0 + 5.0)
    assert longer.rebound_kinetic_energy == pytest.approx(steel["rebound_kinetic_energy"], rel=1e-9)
    assert longer.first_contact_time + t0 == pytest.approx(steel["first_contact_time"], rel=1e-9)
    assert longer.later_contact_times == [t - t0 for t in steel["later_contact_times"]]


def test_a_rerun_computes_nothing_and_reports_the_same(quick, cache_dir, monkeypatch):
    def refuse(*args, **kwargs):
        raise AssertionError("a cached run was computed again")

    monkeypatch.setattr(paper, "first_rebound", refuse)
    monkeypatch.setattr(paper, "landing", refuse)
    sweep, _, landed, _ = paper.run_all(True, quick["body"], paper.RunCache(cache_dir))
    assert [s["rebound_kinetic_energy"] for s in sweep] == [s["rebound_kinetic_energy"] for s in quick["sweep"]]
    assert landed["summary"] == quick["landed"]["summary"]


def test_every_figure_has_its_csv_and_the_summary_states_the_body(quick, tmp_path):
    summary = paper.report(quick["sweep"], quick["series"], quick["landed"], quick["label"], True, tmp_path)
    pngs = sorted(tmp_path.glob("*.png"))
    assert len(pngs) == 5
    for png in pngs:
        assert png.with_suffix(".csv").is_file(), png.name
    assert summary["asteroid"] == quick["label"]
    assert (tmp_path / "paper_quick_summary.json").is_file()


def test_the_body_is_the_scenes_radar_model_unless_another_is_named(tmp_path):
    overrides, label = paper.resolve_body(None)
    assert overrides == {} and label.startswith("bennu-radar (") and "Nolan" in label
    overrides, label = paper.resolve_body("synthetic-bennu-top")
    assert overrides == {"asteroid.shape": "synthetic-bennu-top"} and "SYNTHETIC" in label
    with pytest.raises(SystemExit, match="nope.obj"):
        paper.resolve_body(str(tmp_path / "nope.obj"))


def test_the_centre_of_mass_rebound_energy_of_a_ballistic_series():
    """A centre of mass moving at a known constant velocity: exactly M v^2 / 2 with M = 118 kg."""
    t = np.arange(0.0, 3.0001, 0.1)
    v = np.array([0.03, -0.02, 0.05])
    x = np.array([1.0, 2.0, 255.0]) + t[:, None] * v
    series = {"time_s": t, "com_x_m": x[:, 0], "com_y_m": x[:, 1], "com_z_m": x[:, 2]}
    assert paper.centre_of_mass_rebound_energy(series) == pytest.approx(0.5 * 118.0 * v @ v, rel=1e-9)


def test_the_centre_of_mass_takes_no_more_than_the_rebound_energy(quick):
    """Rotation and vibration are >= 0, so the centre of mass's part cannot exceed the total."""
    for run in quick["sweep"]:
        part = paper.centre_of_mass_rebound_energy(quick["series"][run["label"]])
        assert 0.0 < part <= run["rebound_kinetic_energy"], run["label"]


def test_the_full_plan_runs_12_moduli_and_the_100_mpa_chassis_on_the_implicit_scheme():
    """Explicit below IMPLICIT_FROM, implicit from there to FLEXIBLE_MAX, the rigid rung above; the checks implicit."""
    plan = paper.sweep_plan(False, {})
    moduli = []
    for label, scene_file, overrides, role in plan:
        scene = load_scene(paper.scene_path(scene_file), overrides)
        modulus = chassis_material(scene.probe).young_modulus
        if role == "check":
            assert scene.integrator.method == "implicit" and scene.probe.model == "flexible", label
            continue
        moduli.append(modulus)
        if modulus > paper.FLEXIBLE_MAX:
            assert scene.probe.model == "rigid", label
        else:
            assert scene.probe.model == "flexible", label
            assert (scene.integrator.method == "implicit") == (modulus >= paper.IMPLICIT_FROM), label
    assert len(moduli) >= 12 and 1e8 in moduli
    assert len([role for *_, role in plan if role == "check"]) == len(paper.IMPLICIT_CHECKS)
    assert all(role == "sweep" for *_, role in paper.sweep_plan(True, {}))


def test_the_claims_leave_the_cross_checks_out():
    def run(label, modulus, rebound, role="sweep"):
        return {"label": label, "young_modulus_pa": modulus, "rebound_kinetic_energy": rebound, "escaped": False,
                "role": role}

    sweep = [run("a", 1e6, 0.1), run("b", 2e6, 0.2), run("check", 2e6, 0.05, "check"), run("steel", 2.01e11, 0.3)]
    assert paper.claims(sweep, {})["rebound_falls_with_modulus"] is True
    sweep[2]["role"] = "sweep"
    assert paper.claims(sweep, {})["rebound_falls_with_modulus"] is False
