"""The paper's qualitative claims (Sec. IV) on the quick path of ``flexland reproduce-paper``, on both models.

Quick path: coarse chassis (0.15 m edges), the radar model when present, moduli 1 MPa, 3 MPa
(flexible shell) and steel (rigid rung), and the silicone probe's 360 s landing, each on the default
model and on the paper's literal model (hinge bending, per-point contact with each point's own mass in
Eq. 14; RK45 at 1 MPa). A claim that does not reproduce is a strict expected failure whose reason holds
the measured numbers, so the test reports when it starts to hold. Full-resolution numbers: docs/PAPER.md.
"""

from __future__ import annotations

import numpy as np
import pytest

from flexland_env.config import load_scene
from flexland_env.dynamics import Simulator
from flexland_env.paper import reproduce as paper
from flexland_env.plotting import read_csv
from flexland_env.probe.model import chassis_material


@pytest.fixture(scope="module")
def cache_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("paper_cache")


def _quick_runs(cache_dir, physics):
    body, label = paper.resolve_body(None)
    sweep, series, landed, missing = paper.run_all(True, body, paper.RunCache(cache_dir), physics=physics)
    assert missing == []
    return {"body": body, "label": label, "sweep": sweep, "series": series, "landed": landed,
            "by_label": {s["label"]: s for s in sweep}}


@pytest.fixture(scope="module")
def quick(cache_dir):
    """The quick path's sweep and landing on the default model, run once for the module."""
    return _quick_runs(cache_dir, "default")


@pytest.fixture(scope="module")
def literal(cache_dir):
    """The quick path's sweep and landing on the paper's literal model, run once for the module."""
    return _quick_runs(cache_dir, "literal")


def _rebounds(runs) -> str:
    return ", ".join(f"{s['label']} {s['rebound_kinetic_energy']:.3f} J" for s in runs["sweep"])


@pytest.fixture
def runs(request):
    """The quick path's runs of the model named by the parameter (the fixture ``quick`` or ``literal``)."""
    return request.getfixturevalue(request.param)


def _sweep(runs) -> list[dict]:
    return [s for s in runs["sweep"] if s["role"] == "sweep"]


@pytest.mark.parametrize("runs", [
    pytest.param("quick", marks=pytest.mark.xfail(strict=True, reason="default model, measured on the quick path (radar model, 0.15 m chassis): rebound "
                       "0.615 J at 1 MPa, 0.278 J at 3 MPa, 0.310 J for rigid steel: it falls from 1 to 3 MPa")),
    pytest.param("literal", marks=pytest.mark.xfail(strict=True, reason="literal model, measured on the quick path: rebound 0.651 J at 1 MPa "
                       "(RK45), 0.427 J at 3 MPa, 7.657 J for rigid steel: it falls from 1 to 3 MPa")),
], indirect=True)
def test_rebound_energy_falls_as_the_modulus_falls(runs):
    rebounds = [s["rebound_kinetic_energy"] for s in _sweep(runs)]
    assert all(a < b for a, b in zip(rebounds, rebounds[1:])), _rebounds(runs)


@pytest.mark.parametrize("runs", ["quick", "literal"], indirect=True)
def test_the_rubber_chassis_rebound_below_the_escape_energy(runs):
    rubbers = [s for s in _sweep(runs) if s["model"] == "flexible"]
    assert len(rubbers) == 2
    for run in rubbers:
        assert run["rebound_kinetic_energy"] < run["escape_energy"], _rebounds(runs)
        assert not run["escaped"]


@pytest.mark.parametrize("runs", [
    pytest.param("quick", marks=pytest.mark.xfail(strict=True, reason="default model, measured on the quick path: rigid steel rebounds with "
                       "0.310 J against an escape energy of 2.251 J (captured, like the rubbers)")),
    "literal",
], indirect=True)
def test_the_steel_chassis_rebounds_above_the_escape_energy(runs):
    """On the literal model it does: measured on the quick path, rigid steel rebounds with 7.657 J against 2.251 J.

    Eq. 14's damper on each contact point's own mass (``contact.damping_mass: point``) is much weaker for a
    stiff probe, whose points all move with the whole body, than the restitution asks for the body (the
    default model shares the body's mass over the pressed points and rebounds with 0.310 J).
    """
    steel = runs["by_label"]["steel"]
    assert steel["rebound_kinetic_energy"] > steel["escape_energy"]
    assert steel["escaped"] is True


@pytest.mark.parametrize("runs", [
    pytest.param("quick", marks=pytest.mark.xfail(strict=True, reason="default model, measured on the quick path: the silicone probe leaves "
                       "the first contact (8.42 s) with 0.615 J and is still rising, 18.9 m above the surface, at 360 s")),
    pytest.param("literal", marks=pytest.mark.xfail(strict=True, reason="literal model (RK45), measured on the quick path: the silicone probe "
                       "leaves the first contact (8.42 s) with 0.651 J and is still rising, 18.9 m up, at 360 s")),
], indirect=True)
def test_the_silicone_probe_rests_within_360_s_without_overturning(runs):
    landing = runs["landed"]["summary"]
    assert landing["rest_time"] is not None and landing["rest_time"] <= 360.0
    assert landing["overturned"] is False


@pytest.mark.parametrize("runs", ["quick", "literal"], indirect=True)
def test_the_runs_balance_their_energy(runs):
    """Conserved quantity: the ledger's balance is a small fraction of the energy dissipated (RK45 included)."""
    for run in runs["sweep"]:
        dissipated = run["material_dissipation_j"] + run["collision_dissipation_j"]
        assert dissipated > 1.0
        assert abs(run["ledger_balance_j"]) < 1e-3 * dissipated, run["label"]


def test_the_literal_model_on_kick_drift_agrees_with_rk45(literal):
    """The literal model's stiffer chassis run on kick-drift's step: on the silicone chassis the two integrators
    are measured against each other: on the quick path kick-drift's rebound is 0.6524 J against RK45's 0.6505 J
    (+0.3%), the dissipations within 0.1%; held to 1%."""
    rk45 = literal["by_label"][paper.LITERAL_CHECK]
    kick = literal["by_label"][f"{paper.LITERAL_CHECK}_kick_drift"]
    assert rk45["integrator"] == "rk45" and kick["integrator"] == "symplectic_euler"
    assert kick["first_contact_time"] == pytest.approx(rk45["first_contact_time"], abs=1e-3)
    for key in ("rebound_kinetic_energy", "material_dissipation_j", "collision_dissipation_j"):
        assert kick[key] == pytest.approx(rk45[key], rel=0.01), key


@pytest.mark.parametrize("runs", ["quick", "literal"], indirect=True)
def test_starting_at_the_approach_matches_the_run_from_release(runs):
    """The sweep's silicone run starts 0.1 m above the surface after a rigid flight; the landing is released.

    The two differ only in how the last metres of the fall are integrated (rigid rung against
    the full model): measured -0.02% on the rebound on the default model (0.6150 against 0.6151 J), -0.14% on
    the literal one (0.6505 against 0.6514 J, RK45); held to 1%.
    """
    approach = runs["by_label"]["silicone_rubber"]
    released = runs["landed"]["summary"]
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


def test_a_rerun_computes_nothing_and_reports_the_same(quick, literal, cache_dir, monkeypatch):
    def refuse(*args, **kwargs):
        raise AssertionError("a cached run was computed again")

    monkeypatch.setattr(paper, "first_rebound", refuse)
    monkeypatch.setattr(paper, "landing", refuse)
    for runs, physics in ((quick, "default"), (literal, "literal")):
        sweep, _, landed, _ = paper.run_all(True, runs["body"], paper.RunCache(cache_dir), physics=physics)
        assert [s["rebound_kinetic_energy"] for s in sweep] == [s["rebound_kinetic_energy"] for s in runs["sweep"]]
        assert landed["summary"] == runs["landed"]["summary"]


def test_every_figure_has_its_csv_and_the_summary_states_both_models(quick, literal, tmp_path):
    calibration = {"default": {"fit": {"fitted": None}}, "literal": None}
    summary = paper.report(quick["sweep"], quick["series"], quick["landed"], quick["label"], True, tmp_path,
                           literal={k: literal[k] for k in ("sweep", "series", "landed")} | {"missing": []},
                           calibration=calibration)
    pngs = sorted(p.name for p in tmp_path.glob("*.png"))
    assert len(pngs) == 8 and "paper_quick_literal_fig16_distance_displacement.png" in pngs, pngs
    for png in tmp_path.glob("*.png"):
        assert png.with_suffix(".csv").is_file(), png.name
    assert summary["asteroid"] == quick["label"]
    assert (tmp_path / "paper_quick_summary.json").is_file()
    assert summary["calibration"] == calibration
    assert summary["literal"]["claims"] == paper.claims(literal["sweep"], literal["landed"])
    assert summary["literal"]["switches"] == {"probe.bending": "hinge", "contact.law": "per_point",
                                              "contact.damping_mass": "point"}
    physics = {r["physics"] for r in read_csv(tmp_path / "paper_quick_fig12_rebound_vs_modulus.csv", ("physics",))}
    assert physics == {"default", "literal"}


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


@pytest.mark.parametrize("runs", ["quick", "literal"], indirect=True)
def test_the_centre_of_mass_takes_no_more_than_the_rebound_energy(runs):
    """Rotation and vibration are >= 0, so the centre of mass's part cannot exceed the total."""
    for run in runs["sweep"]:
        part = paper.centre_of_mass_rebound_energy(runs["series"][run["label"]])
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


@pytest.mark.parametrize("quick_path", [True, False])
def test_the_literal_plan_sets_the_papers_switches_over_each_scene(quick_path):
    """Every literal run keeps its scene's material and chassis model, with the hinge bending and the per-point
    contact; RK45 on the flexible chassis up to RK45_MAX, the default plan's integrator elsewhere, and the one
    check on kick-drift."""
    default = {label: (f, o) for label, f, o, role in paper.sweep_plan(quick_path, {}) if role == "sweep"}
    plan = paper.sweep_plan(quick_path, {}, "literal")
    assert [label for label, *_, role in plan if role == "sweep"] == list(default)
    for label, scene_file, overrides, role in plan:
        scene = load_scene(paper.scene_path(scene_file), overrides)
        assert (scene.probe.bending, scene.contact.law, scene.contact.damping_mass) == ("hinge", "per_point", "point")
        if role == "check":
            assert label == f"{paper.LITERAL_CHECK}_kick_drift" and scene.integrator.method == "symplectic_euler"
            continue
        reference = load_scene(paper.scene_path(default[label][0]), default[label][1])
        assert scene.probe.model == reference.probe.model, label
        assert chassis_material(scene.probe) == chassis_material(reference.probe), label
        modulus = chassis_material(scene.probe).young_modulus
        if scene.probe.model == "flexible" and modulus <= paper.RK45_MAX:
            assert (scene.integrator.method, scene.integrator.rtol) == ("rk45", 1e-4), label
        else:
            assert scene.integrator == reference.integrator, label


def test_the_claims_leave_the_cross_checks_out():
    def run(label, modulus, rebound, role="sweep"):
        return {"label": label, "young_modulus_pa": modulus, "rebound_kinetic_energy": rebound, "escaped": False,
                "role": role}

    sweep = [run("a", 1e6, 0.1), run("b", 2e6, 0.2), run("check", 2e6, 0.05, "check"), run("steel", 2.01e11, 0.3)]
    assert paper.claims(sweep, {})["rebound_falls_with_modulus"] is True
    sweep[2]["role"] = "sweep"
    assert paper.claims(sweep, {})["rebound_falls_with_modulus"] is False
