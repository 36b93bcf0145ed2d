"""The repository cites only files it holds and its text reads as a reference (scripts/check_docs.py)."""

import importlib.util
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "scripts" / "check_docs.py"

spec = importlib.util.spec_from_file_location("check_docs", SCRIPT)
check_docs = importlib.util.module_from_spec(spec)
spec.loader.exec_module(check_docs)


def test_the_repository_is_clean():
    findings = check_docs.run_checks(ROOT)
    assert findings == {name: [] for name in check_docs.CHECKS}, "\n".join(
        line for lines in findings.values() for line in lines)


@pytest.fixture()
def tree(tmp_path):
    """A small copy of the repository's shape: README, docs, a package module and a script."""
    (tmp_path / "docs" / "figures").mkdir(parents=True)
    (tmp_path / "flexland_env" / "dynamics").mkdir(parents=True)
    (tmp_path / "scripts").mkdir()
    (tmp_path / "docs" / "figures" / "landing.png").write_bytes(b"")
    (tmp_path / "docs" / "DESIGN.md").write_text("# Design\n")
    (tmp_path / "flexland_env" / "__init__.py").write_text("")
    (tmp_path / "flexland_env" / "dynamics" / "__init__.py").write_text("from .simulator import Simulator\n")
    (tmp_path / "flexland_env" / "dynamics" / "simulator.py").write_text("class Simulator:\n    pass\n")
    (tmp_path / "scripts" / "land.py").write_text('"""Land (docs/DESIGN.md section 2)."""\n')
    (tmp_path / "README.md").write_text(
        "# x\n\n![landing](docs/figures/landing.png)\n\n`python scripts/land.py` runs "
        "`flexland_env.dynamics.Simulator`; data in `../shared/data`; see [design](docs/DESIGN.md).\n")
    return tmp_path


def test_a_clean_tree_has_no_findings(tree):
    assert check_docs.run_checks(tree) == {name: [] for name in check_docs.CHECKS}


@pytest.mark.parametrize("text, check, named", [
    ("the figures in `docs/figures/missing.png`\n", "paths", "docs/figures/missing.png"),
    ("the `viz/` folder lives in `flexland_env/viz/`\n", "paths", "flexland_env/viz/"),
    ("[the changes](CHANGELOG.md#gravity)\n", "paths", "CHANGELOG.md"),
    ("pick one from `flexland_env.dynamics.INTEGRATORS`\n", "modules", "flexland_env.dynamics.INTEGRATORS"),
    ("`flexland_env.steppers.rk45` steps\n", "modules", "flexland_env.steppers.rk45"),
    ("measured in session 7 by a helper's job\n", "history", "session 7"),
    ("before issue 5's goals were met\n", "history", "issue 5"),
    ("run `source /tmp/venv/bin/activate` first\n", "history", "/tmp/venv"),
])
def test_a_stale_signpost_in_a_docs_page_is_found(tree, text, check, named):
    page = tree / "docs" / "PAGE.md"
    page.write_text("# Page\n\n" + text)
    findings = check_docs.run_checks(tree)
    assert [line for line in findings[check] if line.startswith("docs/PAGE.md:3:")], findings
    assert any(named.rstrip("/") in line for line in findings[check])


def test_a_docstring_citing_a_missing_page_is_found(tree):
    (tree / "flexland_env" / "dynamics" / "simulator.py").write_text(
        '"""The simulator (DESIGN.md section 4; ../shared/DESIGN.md)."""\nclass Simulator:\n    pass\n')
    findings = check_docs.run_checks(tree)["citations"]
    assert any("simulator.py:1" in line and "../shared/DESIGN.md" in line for line in findings)
    # DESIGN.md alone resolves to docs/DESIGN.md, which the tree holds
    assert not any(line.endswith(": DESIGN.md") for line in findings)
    shutil.rmtree(tree / "docs")
    (tree / "docs").mkdir()
    assert any(line.endswith(": DESIGN.md") for line in check_docs.run_checks(tree)["citations"])


def test_the_command_fails_on_findings_and_names_them(tree):
    (tree / "docs" / "PAGE.md").write_text("see `scripts/gone.py`\n")
    done = subprocess.run([sys.executable, str(SCRIPT), "--root", str(tree)], capture_output=True, text=True)
    assert done.returncode == 1
    assert "docs/PAGE.md:1: cites a path the repository does not hold: scripts/gone.py" in done.stdout
    (tree / "docs" / "PAGE.md").write_text("see `scripts/land.py`\n")
    done = subprocess.run([sys.executable, str(SCRIPT), "--root", str(tree)], capture_output=True, text=True)
    assert done.returncode == 0, done.stdout


def test_a_root_that_is_not_a_checkout_is_refused(tmp_path):
    done = subprocess.run([sys.executable, str(SCRIPT), "--root", str(tmp_path)], capture_output=True, text=True)
    assert done.returncode == 2 and "not a checkout" in done.stderr


def test_a_machine_path_in_a_result_record_is_found(tree):
    (tree / "docs" / "results.json").write_text('{"command": "python -m agents.evaluate --json /tmp/eval.json"}\n')
    findings = check_docs.run_checks(tree)["history"]
    assert any(line.startswith("docs/results.json:1:") and "absolute path" in line for line in findings)
