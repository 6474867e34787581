"""Shared fixtures: the SM-465 scene built once per test session by our own interpreter."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import settings

REPO = Path(__file__).resolve().parents[1]
SCAD_DIR = REPO / "scad"
ASSEMBLED_SCAD = SCAD_DIR / "sm465_assembled.scad"


@pytest.fixture(scope="session")
def sm465_scene(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Path to a scene.json (and its meshes) of the assembled SM-465, built in a temp dir."""
    from geometry.openscad import build_scene

    out = tmp_path_factory.mktemp("sm465_build")
    return build_scene(ASSEMBLED_SCAD, out)


# Property tests (hypothesis): no deadline (the machines are shared and noisy), a fixed
# seed so every run checks the same examples, and no example database in the tree.
settings.register_profile("repo", deadline=None, derandomize=True, database=None)
settings.load_profile("repo")
