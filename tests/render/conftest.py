"""Fixtures: a synthetic plan folder, and the same folder rendered once per session."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from tests.render.synthetic import write_synthetic

DURATION_S = 1.0
FPS = 10


@pytest.fixture(scope="session")
def synthetic_root(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A pristine synthetic build/ + out/ (do not modify; copy with ``plan_copy``)."""
    root = tmp_path_factory.mktemp("synthetic")
    write_synthetic(root)
    return root


@pytest.fixture
def plan_copy(synthetic_root: Path, tmp_path: Path) -> Path:
    """A private copy of the synthetic plan folder (returns its out/)."""
    return _copy(synthetic_root, tmp_path)


def _copy(src: Path, dst: Path) -> Path:
    """Copy build/ and out/, pointing the copy's plan.json at the copied scene."""
    from dataclasses import replace

    from geometry.formats.plan_json import read_plan, write_plan

    shutil.copytree(src / "build", dst / "build")
    shutil.copytree(src / "out", dst / "out")
    plan_path = dst / "out" / "plan.json"
    plan = read_plan(plan_path)
    write_plan(plan_path, replace(plan, scene=str((dst / "build" / "scene.json").resolve())))
    return dst / "out"


@pytest.fixture(scope="session")
def rendered(synthetic_root: Path, tmp_path_factory: pytest.TempPathFactory) -> dict:
    """render_all on a copy of the synthetic plan (1 s at 10 fps); returns files and timings."""
    from render.offscreen import OffscreenUnavailable, ensure_offscreen
    from render.pipeline import render_all

    try:
        ensure_offscreen()
    except OffscreenUnavailable as exc:  # pragma: no cover - depends on the machine
        pytest.skip(str(exc))
    root = tmp_path_factory.mktemp("rendered")
    _copy(synthetic_root, root)
    timings: dict[str, float] = {}
    files = render_all(
        root / "out", duration_s=DURATION_S, fps=FPS, progress=False, timings=timings
    )
    return {"out": root / "out", "files": files, "timings": timings}
