"""The env's backends (flexland_env.envs.backends): one per probe model, the env's one door into the dynamics."""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np

from flexland_env.config import ProbeConfig
from flexland_env.envs.backends import BACKENDS, Backend
from flexland_env.envs.vector import FlexProbeLandingVector

ENVS = Path(__file__).resolve().parents[1] / "flexland_env" / "envs"


def test_every_probe_model_has_a_backend():
    assert set(BACKENDS) == set(ProbeConfig.MODELS)
    assert all(issubclass(cls, Backend) for cls in BACKENDS.values())


def dynamics_imports(path: Path) -> list[str]:
    """The modules of flexland_env.dynamics that ``path`` imports (relative or absolute)."""
    found = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            module = node.module or ""
            absolute = module if node.level == 0 else "flexland_env." + module if node.level == 2 else ""
            if absolute.startswith("flexland_env.dynamics"):
                found.append(absolute)
        elif isinstance(node, ast.Import):
            found += [alias.name for alias in node.names if alias.name.startswith("flexland_env.dynamics")]
    return found


def test_the_env_modules_reach_the_dynamics_through_the_backends_only():
    modules = sorted(ENVS.glob("*.py"))
    assert ENVS / "backends.py" in modules and dynamics_imports(ENVS / "backends.py")
    crossing = {path.name: dynamics_imports(path) for path in modules if path.name != "backends.py"}
    assert all(not imports for imports in crossing.values()), crossing


def test_the_sub_environments_are_the_rows_of_one_backend():
    """Each sub-environment steps its own row of the vector env's backend: its simulator (the row's pose
    written into the state) shows the probe its observation describes."""
    vector = FlexProbeLandingVector(num_envs=3, overrides={"time_limit": 20.0}, threads=2)
    obs, _ = vector.reset(seed=7)
    for _ in range(4):
        obs, *_ = vector.step(np.zeros((3, 9), np.float32))
    assert vector.backend.n == 3
    positions = []
    for i, env in enumerate(vector.envs):
        assert env.backend is vector.backend and env.row == i
        com = env.sim.centre_of_mass()[0]
        positions.append(env.frame @ (com - env.site))
        np.testing.assert_allclose(positions[-1], obs[i, :3], rtol=1e-6, atol=1e-6)
    assert not np.allclose(positions[0], positions[1]), "different seeds draw different starts"

