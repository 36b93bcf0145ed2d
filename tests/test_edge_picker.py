"""``probe.edge_length: auto``: the picker on a synthetic convergence table, and the config field."""

from __future__ import annotations

import logging

import pytest

from flexland_env.config import ConfigError, load_scene
from flexland_env.probe.convergence import TABLE, EdgeLengthError, bending_variant, pick_edge_length, read_table

#: (scene, modulus, edge) -> error; the reference (finest) edges have 0.
ERRORS = {
    ("drop", 1e6): {0.4: 0.30, 0.3: 0.12, 0.2: 0.04, 0.1: 0.0},
    ("paper", 1e6): {0.4: 0.20, 0.3: 0.06, 0.2: 0.03, 0.1: 0.0},
    ("drop", 1e8): {0.4: 0.02, 0.3: 0.01, 0.2: 0.08, 0.1: 0.0},
    ("paper", 1e8): {0.4: 0.03, 0.3: 0.02, 0.2: 0.01, 0.1: 0.0},
}


def _table(errors=ERRORS, bending="hinge", law="per_point"):
    return [{"scene": scene, "young_modulus_pa": modulus, "bending": bending, "contact_law": law,
             "edge_length_m": edge, "reference_edge_m": min(by_edge), "error": error}
            for (scene, modulus), by_edge in errors.items() for edge, error in by_edge.items()]


def test_a_measured_modulus_takes_the_coarsest_edge_within_the_tolerance_over_both_scenes():
    choice = pick_edge_length(1e6, "hinge", "per_point", 0.05, _table())
    assert choice.edge_length == 0.2 and choice.error == 0.04  # 0.3 m: the drop's 0.12
    assert "0.2 m" in choice.reason and "drop scene" in choice.reason and "0.3 m has 0.12" in choice.reason
    assert pick_edge_length(1e6, "hinge", "per_point", 0.2, _table()).edge_length == 0.3
    assert pick_edge_length(1e6, "hinge", "per_point", 0.3, _table()).edge_length == 0.4
    # 100 MPa: 0.4 m is within 0.05 on both scenes, though 0.2 m is not
    assert pick_edge_length(1e8, "hinge", "per_point", 0.05, _table()).edge_length == 0.4


def test_between_measured_moduli_the_worse_neighbour_counts():
    choice = pick_edge_length(1e7, "hinge", "per_point", 0.05, _table())
    assert choice.edge_length == 0.1  # 0.2 m: 1 MPa's 0.04 but 100 MPa's 0.08; coarser: 1 MPa's 0.12 and 0.30
    assert "between the measured 1e+06 and 1e+08 Pa" in choice.reason and "the finest edge" in choice.reason
    assert pick_edge_length(1e7, "hinge", "per_point", 0.1, _table()).edge_length == 0.2


def test_only_edges_measured_in_every_scene_count():
    errors = {key: dict(by_edge) for key, by_edge in ERRORS.items()}
    del errors[("paper", 1e6)][0.2]
    assert pick_edge_length(1e6, "hinge", "per_point", 0.05, _table(errors)).edge_length == 0.1


def test_what_the_table_does_not_hold_is_refused_naming_it():
    with pytest.raises(EdgeLengthError, match=r"no runs of bending 'koiter' with contact law 'per_point'.*'hinge'"):
        pick_edge_length(1e6, "koiter", "per_point", 0.05, _table())
    with pytest.raises(EdgeLengthError, match=r"2.01e\+11 Pa is outside the moduli.*\[1000000.0, 100000000.0\]"):
        pick_edge_length(2.01e11, "hinge", "per_point", 0.05, _table())
    with pytest.raises(ValueError, match="tolerance = 0.0 is outside"):
        pick_edge_length(1e6, "hinge", "per_point", 0.0, _table())


def test_no_common_edge_within_the_tolerance_gives_the_finest_measured_with_a_warning():
    """1 MPa measured down to 0.2 m, 100 MPa to 0.1 m: at 10 MPa neither common edge is within, so 0.1 m."""
    errors = {("drop", 1e6): {0.4: 0.3, 0.2: 0.0}, ("drop", 1e8): {0.4: 0.2, 0.2: 0.1, 0.1: 0.0}}
    with pytest.warns(UserWarning, match="no edge measured in every scene is within the tolerance"):
        choice = pick_edge_length(1e7, "hinge", "per_point", 0.05, _table(errors))
    assert choice.edge_length == 0.1 and choice.error == 0.0
    assert pick_edge_length(1e7, "hinge", "per_point", 0.1, _table(errors)).edge_length == 0.2


def test_the_packaged_table_is_read_and_holds_the_reference_runs():
    rows = read_table(TABLE)
    assert rows and {r["bending"] for r in rows} >= {"hinge"} and {r["contact_law"] for r in rows} >= {"per_point"}
    assert all(r["error"] == 0.0 for r in rows if r["edge_length_m"] == r["reference_edge_m"])
    assert all(r["error"] >= 0.0 and r["edge_length_m"] >= r["reference_edge_m"] for r in rows)


def test_the_config_field_picks_and_logs_and_refuses_what_it_cannot(caplog):
    rows = read_table(TABLE)
    default = load_scene(None)
    expected = pick_edge_length(1e6, bending_variant(default.probe.bending, default.probe.midedge),
                                default.contact.law, 0.05, rows)
    with caplog.at_level(logging.INFO, logger="flexland_env.probe.convergence"):
        scene = load_scene(None, {"probe.edge_length": "auto"})
    assert scene.probe.edge_length == expected.edge_length
    assert expected.reason in caplog.text
    loose = load_scene(None, {"probe.edge_length": "auto", "probe.tolerance": 0.9}).probe.edge_length
    assert loose >= expected.edge_length
    with pytest.raises(ConfigError, match=r"probe.edge_length='auto': Young's modulus 2.01e\+11 Pa is outside"):
        load_scene(None, {"probe.edge_length": "auto", "probe.material": "steel"})
    with pytest.raises(ConfigError, match=r"probe.tolerance=0.0: must be a relative error in \(0, 1\]"):
        load_scene(None, {"probe.edge_length": "auto", "probe.tolerance": 0.0})
    with pytest.raises(ConfigError, match=r"probe.edge_length='fine': must be in \[0.02, 0.5\] m or \"auto\""):
        load_scene(None, {"probe.edge_length": "fine"})
