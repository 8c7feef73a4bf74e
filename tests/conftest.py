"""Shared fixtures."""

from __future__ import annotations

from pathlib import Path

import pytest


@pytest.fixture(scope="session")
def repo_root() -> Path:
    """The project checkout: the directory holding pyproject.toml, found from this file."""
    for d in Path(__file__).resolve().parents:
        if (d / "pyproject.toml").is_file() and (d / "des_swarm").is_dir():
            return d
    raise RuntimeError("repository root not found above tests/")
