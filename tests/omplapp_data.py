"""Where the tests find OMPL.app's shared problems and the C++ runner, or why they skip.

The problems are read from ``../shared/benchmarks/omplapp`` beside the repository (never
copied into it: non-commercial licence); ``OMPLAPP_SUITE`` overrides the folder.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SUITE = Path(os.environ.get("OMPLAPP_SUITE", REPO.parent / "shared" / "benchmarks" / "omplapp"))
PROBLEMS = ("Abstract", "Easy", "Home", "Twistycool", "bugtrap", "cubicles")
#: problems whose environment box is exactly the cfg's volume (OMPL.app inferred it)
VOLUME_IS_ENV_BOX = ("cubicles", "Abstract", "Home", "Easy")
STORED_PATHS = ("Easy", "Twistycool", "cubicles")


def suite_file(name: str) -> Path:
    """A file of the shared suite; skips the test (with the reason) when it is absent."""
    path = SUITE / name
    if not path.is_file():
        pytest.skip(f"OMPL.app problems not found at {SUITE} (set OMPLAPP_SUITE)")
    return path


def runner_binary() -> Path:
    """The built C++ runner; skips the test with the build's one-line reason otherwise."""
    from benchmarks.ompl_build import RunnerUnavailable, build_runner

    try:
        return build_runner()
    except RunnerUnavailable as exc:
        pytest.skip(str(exc))
