"""Shared fixtures."""

from __future__ import annotations

import importlib.util
from pathlib import Path
from types import ModuleType

import pytest


@pytest.fixture(scope="session")
def repo_root() -> Path:
    """The project checkout: the directory holding pyproject.toml, found from this file."""
    for d in Path(__file__).resolve().parents:
        if (d / "pyproject.toml").is_file() and (d / "des_swarm").is_dir():
            return d
    raise RuntimeError("repository root not found above tests/")


@pytest.fixture(scope="session")
def nonconvex_scenes(repo_root: Path) -> ModuleType:
    """``experiments/nonconvex_scenes.py``, the seeded generator of non-convex scenes."""
    spec = importlib.util.spec_from_file_location(
        "nonconvex_scenes", repo_root / "experiments" / "nonconvex_scenes.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module
