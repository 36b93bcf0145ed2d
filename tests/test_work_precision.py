"""scripts/work_precision.py: the common pre-contact state and the run specifications."""

import argparse
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))

import work_precision as wp

from flexland_env.config import load_scene
from flexland_env.dynamics import Simulator


def test_run_specifications_are_parsed_and_bad_ones_named():
    assert wp.parse_run("rk45:1e-10") == ("rk45", 1e-10)
    with pytest.raises(argparse.ArgumentTypeError, match="METHOD one of"):
        wp.parse_run("euler:0.5")
    with pytest.raises(argparse.ArgumentTypeError, match="'x' is not a number"):
        wp.parse_run("implicit:x")


def test_the_pre_contact_state_puts_the_flexible_chassis_where_the_rigid_rung_flew_it():
    base = {"probe.material": 1e6, "probe.edge_length": 0.15}
    start = 2.0
    initial = wp.pre_contact_state(base, start)
    rung = Simulator(load_scene(wp.SCENE, {**wp.BODY, **base, "probe.model": "rigid"}))
    rung.run(start)
    flexible = Simulator(load_scene(wp.SCENE, {**wp.BODY, **base, **wp.initial_overrides(initial)}))
    x_rung = rung.state.origin + rung.state.position
    x_flex = flexible.state.origin + flexible.state.position
    assert np.abs(x_flex - x_rung).max() < 1e-9
    assert np.abs(flexible.state.velocity - rung.state.velocity).max() < 1e-9
    assert np.abs(flexible.state.block_centre + flexible.state.origin
                  - rung.state.block_centre - rung.state.origin).max() < 1e-9
    # it has flown: about 1 m down at 0.5 m/s, not the release state
    assert np.linalg.norm(flexible.centre_of_mass()[0] - Simulator(load_scene(wp.SCENE, {**wp.BODY, **base})).centre_of_mass()[0]) > 0.9
    ledger = flexible.ledger()
    assert ledger.membrane + ledger.bending < 1e-12


def test_a_start_after_the_first_contact_is_refused():
    with pytest.raises(ValueError, match="after the first contact"):
        wp.pre_contact_state({"probe.material": 1e6, "probe.edge_length": 0.15}, 10.5)


def test_rows_hold_the_errors_against_the_reference_and_the_plot_merges_csvs(tmp_path):
    from flexland_env.plotting import write_csv

    reference = {"cpu_s": 2.0, "steps": 10, "rebound_kinetic_energy_j": 0.8, "spell_start_s": 0.02,
                 "spell_end_s": 0.15, "com": np.array([0.0, 0.0, 255.0]), "ledger_balance_j": 0.0}
    run = {**reference, "rebound_kinetic_energy_j": 0.76, "com": np.array([3e-4, 4e-4, 255.0])}
    rows = [wp.row(1e6, "reference", "rk45:1e-10", reference, reference, 9.8, 0.2),
            wp.row(1e6, "kick-drift", 0.5, run, reference, 9.8, 0.2),
            wp.row(1e6, "rk45", 1e-3, None, reference, 9.8, 0.2, "not run: about 3.0e+06 kick-drift steps")]
    assert rows[1]["kinetic_energy_error"] == pytest.approx(0.05)
    assert rows[1]["position_error_m"] == pytest.approx(5e-4)
    assert rows[1]["end_time_s"] == pytest.approx(10.0) and rows[1]["spell_end_s"] == pytest.approx(9.95)
    assert np.isnan(rows[2]["kinetic_energy_error"])
    write_csv(rows[:2], tmp_path / "a.csv")
    write_csv(rows[2:], tmp_path / "b.csv")
    assert wp.main(["--plot", str(tmp_path / "a.csv"), str(tmp_path / "b.csv"), "--out", str(tmp_path / "out")]) == 0
    merged = wp.read_csv(tmp_path / "out" / "work_precision.csv")
    assert [r["method"] for r in merged] == ["reference", "kick-drift", "rk45"]
    assert merged[1]["kinetic_energy_error"] == pytest.approx(0.05)
    assert (tmp_path / "out" / "work_precision.png").stat().st_size > 10_000
