"""Build hook: the wheel carries the top-level static/, templates/ and data/ as app/_bundled/.

All metadata lives in pyproject.toml; this file only extends ``build_py`` so that an installed
GloveLab finds its page, assets and demo data through ``app.resources`` (which looks in
``app/_bundled/`` when the checkout folders are absent).
"""

from __future__ import annotations

import shutil
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

_ROOT = Path(__file__).resolve().parent
_BUNDLED = ("static", "templates", "data")


class BuildPyWithResources(build_py):
    """``build_py`` that also copies the resource folders into ``<build_lib>/app/_bundled/``."""

    def run(self) -> None:
        super().run()
        if self.editable_mode:  # an editable install reads the checkout folders directly
            return
        target = Path(self.build_lib) / "app" / "_bundled"
        for name in _BUNDLED:
            source = _ROOT / name
            if not source.is_dir():
                raise FileNotFoundError(f"cannot bundle {name}/: {source} is not a folder")
            shutil.rmtree(target / name, ignore_errors=True)
            shutil.copytree(
                source, target / name, ignore=shutil.ignore_patterns("__pycache__", "*.py[co]")
            )


setup(cmdclass={"build_py": BuildPyWithResources})
