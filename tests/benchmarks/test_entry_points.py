"""Every benchmark entry point answers a bad option with one line and exit 2, as the
commands do (``geometry.arguments.ArgumentParser``), not argparse's usage block."""

from __future__ import annotations

import subprocess
import sys

import pytest

ENTRY_POINTS = (
    "benchmarks.meshes",
    "benchmarks.race",
    "benchmarks.race.profile",
    "benchmarks.race.worker",
    "benchmarks.narrow",
    "benchmarks.measure_cpp",
    "benchmarks.fuzz",
    "benchmarks.trajectory",
    "benchmarks.renders",
    "benchmarks.collision",
    "benchmarks.nesting_depth",
    "benchmarks.suite",
    "benchmarks.suite.compare",
    "benchmarks.native",
)


@pytest.mark.parametrize("module", ENTRY_POINTS)
def test_a_bad_option_is_one_line_and_exit_2(module: str) -> None:
    proc = subprocess.run(
        [sys.executable, "-m", module, "--no-such-option"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert ": error: " in lines[0]  # unrecognized option, or a missing positional first
    assert "(see " in lines[0] and "--help)" in lines[0]
    assert not lines[0].startswith("__main__")
