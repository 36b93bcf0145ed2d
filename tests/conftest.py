"""Shared fixtures: the reference shape models.

The Bennu radar model is the package's own (``flexland_env/asteroid/data``). Eros 1708 is kept outside the
repository (tests that need it are skipped when it is absent), looked for in ``$FLEXLAND_SHARED_DATA``, then
``../shared/data`` beside the checkout (docs/DESIGN.md section 5); no test needs the network.
"""

import os
from pathlib import Path

import pytest

from flexland_env.asteroid.builtin import BENNU_RADAR_FILE

_CANDIDATES = [os.environ.get("FLEXLAND_SHARED_DATA"), Path(__file__).resolve().parents[2] / "shared" / "data",
               "/work/shared/data"]
DATA = next((Path(p) for p in _CANDIDATES if p and (Path(p) / "eros").is_dir()), Path(_CANDIDATES[1]))
BENNU_RADAR = BENNU_RADAR_FILE
EROS_TAB = DATA / "eros" / "eros001708.tab"
EROS_OBJ = DATA / "eros" / "eros001708.obj"


def _require(path: Path) -> Path:
    if not path.is_file():
        pytest.skip(f"reference shape model not present: {path}")
    return path


@pytest.fixture(scope="session")
def bennu_radar_path() -> Path:
    return _require(BENNU_RADAR)


@pytest.fixture(scope="session")
def eros_tab_path() -> Path:
    return _require(EROS_TAB)


@pytest.fixture(scope="session")
def eros_obj_path() -> Path:
    return _require(EROS_OBJ)
