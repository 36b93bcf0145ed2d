"""``scripts/calibrate_sequence.py`` (``flexland_env.paper.calibrate``): hops, the fit, the table, bad inputs.

The fit is checked on a rigid probe dropped flat on a plane, whose hop grows with the restitution.
"""

from __future__ import annotations

import json

import pytest

from flexland_env.config import load_scene
from flexland_env.dynamics import Simulator
from flexland_env.dynamics.scenarios import flat_drop, levelled
from flexland_env.paper import calibrate
from flexland_env.paper.reproduce import calibration_of


def test_hops_are_the_flights_of_at_least_hop_min_between_spells():
    spells = [(8.4, 9.9, 0, 1), (10.7, 10.9, 2, 3), (185.0, 186.5, 4, 5), (235.0, None, 6, -1)]
    assert calibrate.hops(spells) == [(10.9, 185.0), (186.5, 235.0)]
    assert calibrate.hops(spells[:2]) == [] and calibrate.hops([]) == []
    assert calibrate.TARGET_HOP == 179.0


def test_the_fit_brings_a_flat_rigid_drop_to_the_target_hop():
    """A rigid probe dropped flat on a plane at 1 cm/s: its hop grows with e, and the fitted e, run again,
    hops for the target's 20 s."""
    base = {"probe.model": "rigid", "probe.edge_length": 0.15}
    scene = {**base, **flat_drop(base, 0.05, 0.01)}
    scene["initial.attitude"] = levelled(Simulator(load_scene(None, scene)))
    target = 20.0
    result = calibrate.fit(None, False, (0.02, 0.3), progress=False, extra=scene, target=target)
    hops = sorted((r["restitution"], r["hop_s"]) for r in result["evaluations"])
    assert len(hops) >= 4 and all(a[1] < b[1] for a, b in zip(hops, hops[1:])), "on a plane the hop grows with e"
    again = calibrate.first_hop(None, result["fitted"], False, scene)
    assert again["landed"] and again["hop_s"] == pytest.approx(target, rel=0.01)


def test_the_table_sets_each_run_beside_the_paper():
    run = {"restitution": 0.3, "first_contact_time": 8.42, "hops_s": [[10.9, 185.5]], "later_contact_times": [10.7],
           "rest_time": None, "drift": None, "overturned": None}
    rows = {r["claim"]: r for r in calibrate.sequence_table(run, None)}
    assert rows["first contact [s]"]["paper"] == "6" and rows["first contact [s]"]["default"] == "8.42"
    assert rows["hop landings [s]"]["default"] == "185.5" and rows["at rest from [s]"]["default"] == "none in the run"
    assert rows["overturned"]["default"] == "in flight at the end"
    assert all(r["calibrated"] == "no fit" for r in rows.values())


def test_outputs_are_named_by_the_scene_and_read_back_by_the_paper_summary(tmp_path):
    assert calibrate.output_prefix("paper_silicone", False) == "paper_"
    assert calibrate.output_prefix("paper_silicone", True) == "paper_quick_"
    assert calibrate.output_prefix("paper_literal", False) == "paper_literal_"
    assert calibration_of(tmp_path, True) is None
    (tmp_path / "paper_quick_calibration.json").write_text(json.dumps({"fit": {"fitted": None}}))
    assert calibration_of(tmp_path, True) == {"fit": {"fitted": None}}


@pytest.mark.parametrize(("argv", "message"), [
    (["--bracket", "0.3", "0.1"], "--bracket 0.3 0.1: need"),
    (["--set", "contact.restitution=0.1"], "it is the parameter fitted"),
    (["--set", "probe.matrial=steel"], "did you mean 'material'"),
    (["--out", "no/such/folder"], "--out no/such/folder: no such folder"),
])
def test_bad_inputs_are_refused_naming_them(argv, message, capsys):
    with pytest.raises(SystemExit) as stop:
        calibrate.main(argv)
    assert stop.value.code == 2 and message in capsys.readouterr().err
