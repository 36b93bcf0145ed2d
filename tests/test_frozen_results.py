"""Every stepping method's results on short scenes are the frozen ones, bit for bit (scripts/freeze_results.py).

A refactoring of the dynamics core, the env or the agents must leave them unchanged; a change of the physics
records them anew (``python scripts/freeze_results.py --write``) and says why in docs/CHANGELOG.md. Bit for bit
holds on the machine and libraries that recorded them; elsewhere the cases are skipped, saying so.
"""

import json
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))

import freeze_results as fr


@pytest.fixture(scope="module")
def frozen():
    with np.load(fr.FROZEN) as data:
        return {k: data[k] for k in data.files}


@pytest.mark.parametrize("case", sorted(fr.CASES))
def test_a_case_gives_its_frozen_results_bit_for_bit(case, frozen):
    recorded = fr.recorded_machine(frozen)
    if recorded != fr.machine():
        pytest.skip(f"frozen on another machine or with other libraries ({recorded}); this one is {fr.machine()}: "
                    "python scripts/freeze_results.py --write records them here")
    mine = {k: v for k, v in frozen.items() if k.split("/")[0] == case}
    assert mine, f"no frozen results for {case}: run scripts/freeze_results.py --write --cases {case}"
    assert fr.compare(fr.compute([case], progress=False), mine) == []


def test_the_machine_record_is_read_back_and_is_not_a_result():
    record = {fr.MACHINE_KEY: np.array(json.dumps(fr.machine())), "a/x": np.array([1.0])}
    assert fr.recorded_machine(record) == fr.machine()
    assert fr.recorded_machine({"a/x": np.array([1.0])}) is None
    assert fr.compare({"a/x": np.array([1.0])}, record) == []


def test_the_comparison_names_a_changed_array():
    frozen = {"a/x": np.array([1.0, 2.0]), "a/y": np.array([1.0])}
    now = {"a/x": np.array([1.0, 2.0 + 1e-15]), "a/z": np.array([0.0])}
    problems = fr.compare(now, frozen)
    assert any(p.startswith("a/x: differs") for p in problems)
    assert any(p.startswith("a/y: only in the frozen") for p in problems)
    assert any(p.startswith("a/z: only in the new") for p in problems)
