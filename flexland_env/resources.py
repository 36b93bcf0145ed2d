"""Where the files shipped with flexland are: the built-in configs and the committed policies.

In the repository they are the top-level folders ``configs/`` and ``policies/``; a wheel ships
them inside the package, as ``flexland_env/configs/`` and ``flexland_env/policies/`` (the build
step in ``setup.py`` copies them there). :func:`builtin_folder` finds either.
"""

from __future__ import annotations

from pathlib import Path

PACKAGE = Path(__file__).resolve().parent
#: the folders a wheel ships inside the package.
SHIPPED = ("configs", "policies")


def builtin_folder(kind: str) -> Path:
    """The folder of ``kind`` ("configs" or "policies"): inside the installed package, else the checkout's."""
    if kind not in SHIPPED:
        raise ValueError(f"kind={kind!r}: must be one of {list(SHIPPED)}")
    for folder in (PACKAGE / kind, PACKAGE.parent / kind):
        if folder.is_dir():
            return folder
    raise FileNotFoundError(f"the built-in {kind} folder is missing: neither {PACKAGE / kind} (an installed wheel) "
                            f"nor {PACKAGE.parent / kind} (a checkout) exists; reinstall flexland-env")


def builtin_policy(name: str) -> Path | None:
    """The folder of the committed policy ``name`` (e.g. "ppo50"), or None when there is none of that name."""
    folder = builtin_folder("policies") / name
    return folder if "/" not in name and (folder / "model.zip").is_file() else None


def builtin_policies() -> list[str]:
    """The names of the committed policies."""
    return sorted(p.parent.name for p in builtin_folder("policies").glob("*/model.zip"))

