"""The build step that ships the repository's ``configs/`` and ``policies/`` inside the package.

A wheel holds them as ``flexland_env/configs/`` and ``flexland_env/policies/``, where
:mod:`flexland_env.resources` finds them; a checkout (and an editable install) reads the top-level
folders themselves. Everything else is in ``pyproject.toml``.
"""

import shutil
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

#: top-level folder -> the files of it that the wheel ships (links are shipped as the files they point to).
SHIPPED = {"configs": ("*.yaml",), "policies": ("**/*",)}


class BuildWithShippedFiles(build_py):
    """``build_py`` that also copies :data:`SHIPPED` into the built package."""

    def run(self):
        super().run()
        if getattr(self, "editable_mode", False):
            return
        root = Path(__file__).resolve().parent
        for folder, patterns in SHIPPED.items():
            for pattern in patterns:
                for source in sorted(p for p in (root / folder).glob(pattern) if p.is_file()):
                    target = Path(self.build_lib) / "flexland_env" / folder / source.relative_to(root / folder)
                    target.parent.mkdir(parents=True, exist_ok=True)
                    shutil.copy2(source, target)


setup(cmdclass={"build_py": BuildWithShippedFiles})
