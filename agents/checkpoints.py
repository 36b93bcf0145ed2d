"""Checkpoints of a PPO run, written atomically: ``runs/NAME/checkpoints/step_<N>/``.

Each checkpoint directory holds ``model.zip`` (the SB3 PPO model, with its step counter),
``vecnormalize.pkl`` (the observation and return statistics), ``config.yaml`` (the run config)
and ``progress.json`` (steps, training wall time, the evaluation history). It is written under a
temporary name and renamed into place when complete, so a run killed at any moment leaves only
complete checkpoints (a half-written one keeps its temporary name and is ignored and removed).
"""

from __future__ import annotations

import json
import os
import re
import shutil
from pathlib import Path

FILES = ("model.zip", "vecnormalize.pkl", "config.yaml", "progress.json")
_STEP = re.compile(r"^step_(\d+)$")
_TEMP_PREFIX = ".tmp-"


def _fsync_tree(directory: Path) -> None:
    for name in os.listdir(directory):
        with open(directory / name, "rb") as f:
            os.fsync(f.fileno())


def write_directory(target: Path, write) -> Path:
    """Create directory ``target`` atomically: ``write(tmp_dir)`` fills a temporary sibling, which is then
    renamed to ``target`` (an existing ``target`` is replaced)."""
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.parent / f"{_TEMP_PREFIX}{target.name}-{os.getpid()}"
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir()
    write(tmp)
    _fsync_tree(tmp)
    if target.exists():
        old = target.parent / f"{_TEMP_PREFIX}old-{target.name}-{os.getpid()}"
        os.rename(target, old)
        os.rename(tmp, target)
        shutil.rmtree(old)
    else:
        os.rename(tmp, target)
    return target


def save_checkpoint(run_dir: Path, step: int, model, vecnormalize, config, progress: dict, keep: int) -> Path:
    """Write checkpoint ``step`` of the run, then drop all but the newest ``keep`` and any temporary leftovers."""
    root = Path(run_dir) / "checkpoints"

    def write(tmp: Path) -> None:
        save_policy(tmp, model, vecnormalize, config, progress)

    path = write_directory(root / f"step_{step:012d}", write)
    for old in list_checkpoints(run_dir)[:-keep]:
        shutil.rmtree(old)
    for leftover in root.glob(f"{_TEMP_PREFIX}*"):
        shutil.rmtree(leftover, ignore_errors=True)
    return path


def save_policy(directory: Path, model, vecnormalize, config, progress: dict) -> None:
    """The four checkpoint files into an existing ``directory`` (not atomic by itself)."""
    directory = Path(directory)
    model.save(directory / "model.zip")
    vecnormalize.save(str(directory / "vecnormalize.pkl"))
    config.dump(directory / "config.yaml")
    (directory / "progress.json").write_text(json.dumps(progress, indent=2) + "\n")


def list_checkpoints(run_dir: Path) -> list[Path]:
    """The run's complete checkpoints, oldest first."""
    root = Path(run_dir) / "checkpoints"
    if not root.is_dir():
        return []
    found = [(int(m.group(1)), p) for p in root.iterdir()
             if (m := _STEP.match(p.name)) and p.is_dir() and all((p / f).is_file() for f in FILES)]
    return [p for _, p in sorted(found)]


def latest_checkpoint(run_dir: Path) -> Path | None:
    """The newest complete checkpoint of the run, or None."""
    found = list_checkpoints(run_dir)
    return found[-1] if found else None


def read_progress(directory: Path) -> dict:
    return json.loads((Path(directory) / "progress.json").read_text())
