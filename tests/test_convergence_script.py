"""scripts/convergence.py: its errors against the finest edge, the table it writes for the picker, its model choices."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from flexland_env.config import ConfigError

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))

import convergence as study  # noqa: E402

from flexland_env.probe.convergence import pick_edge_length, read_table  # noqa: E402


def _row(edge, rebound, material=2.0, collision=10.0, scene="drop", modulus=1e6, status="ok"):
    return {"scene": scene, "young_modulus_pa": modulus, "bending": "hinge", "contact_law": "per_point",
            "edge_length_m": edge, "status": status, "rebound_kinetic_energy_j": rebound,
            "rebound_com_kinetic_energy_j": 0.5 * rebound, "material_dissipation_j": material,
            "collision_dissipation_j": collision, "peak_elastic_energy_j": 1.0, "contact_duration_s": 0.1}


def test_errors_are_against_the_finest_edge_of_the_same_group():
    rows = study.add_errors([_row(0.4, 1.2, material=2.6), _row(0.2, 1.05), _row(0.1, 1.0),
                             _row(0.2, 3.0, modulus=1e7), _row(0.1, 2.0, modulus=1e7, status="failed: x")])
    coarse, middle, fine, other, failed = rows
    assert fine["error"] == 0.0 and fine["reference_edge_m"] == 0.1
    assert coarse["rebound_kinetic_energy_j_error"] == pytest.approx(0.2)
    assert coarse["material_dissipation_j_error"] == pytest.approx(0.6 / 12.0)  # of the reference's dissipation
    assert coarse["error"] == pytest.approx(0.2) and middle["error"] == pytest.approx(0.05)
    assert other["error"] == 0.0 and other["reference_edge_m"] == 0.2  # its own group's finest run that worked
    assert "error" not in failed


def test_the_written_table_is_what_the_picker_reads(tmp_path):
    rows = study.add_errors([_row(0.4, 1.2), _row(0.2, 1.03), _row(0.1, 1.0)])
    path = tmp_path / "table.csv"
    study.write_table(rows, path)
    table = read_table(path)
    assert [r["edge_length_m"] for r in table] == [0.4, 0.2, 0.1]
    assert pick_edge_length(1e6, "hinge", "per_point", 0.05, table).edge_length == 0.2


def test_the_bending_variants_and_a_law_the_configuration_does_not_accept():
    assert study.model_overrides("koiter-average", "area") == {"probe.bending": "koiter", "probe.midedge": "average",
                                                                "contact.law": "area"}
    assert study.model_overrides("hinge", "per_point")["probe.bending"] == "hinge"
    with pytest.raises(ConfigError, match="contact.law"):
        study.model_overrides("hinge", "no_such_law")


def test_help():
    done = subprocess.run([sys.executable, str(ROOT / "scripts" / "convergence.py"), "--help"], capture_output=True,
                          text=True, check=True)
    assert "--quick" in done.stdout and "--write-table" in done.stdout
