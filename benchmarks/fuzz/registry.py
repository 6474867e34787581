"""Every input kind of the fuzz harness by name (``benchmarks.fuzz.kinds.InputKind``)."""

from __future__ import annotations

from benchmarks.fuzz import files, scad
from benchmarks.fuzz.kinds import InputKind


def kinds() -> dict[str, InputKind]:
    """Every kind by name."""
    return {k.name: k for k in (scad.KIND, *files.KINDS)}
