"""Planning bounds on the moving body's reference point: given (``[bounds]`` of a problem
file) or derived from the scene."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from geometry.schema import MAX_LENGTH_MM, Names, Number, Vector, check_fields, option

__all__ = ["BoundsSpec", "default_bounds", "body_length"]


@dataclass(frozen=True, eq=False)
class BoundsSpec:
    """Reference-point bounds (``[bounds]``): ``lo`` and ``hi`` (both or neither), else the
    box of the static bodies ``around`` grown by ``margin``; each option declared once."""

    lo: NDArray[np.float64] | None = option(
        "lo",
        None,
        Vector(3),
        unit="mm",
        help="lowest reference-point position (x, y, z); with hi",
        none_means="derived from the scene",
    )
    hi: NDArray[np.float64] | None = option(
        "hi",
        None,
        Vector(3),
        unit="mm",
        help="highest reference-point position; with lo",
        none_means="derived from the scene",
    )
    around: tuple[str, ...] | None = option(
        "around",
        None,
        Names(),
        help="the static bodies whose box is grown (without lo and hi)",
        none_means="every static body",
    )
    margin: float | None = option(
        "margin_mm",
        None,
        Number(0.0, MAX_LENGTH_MM, lo_open=True),
        unit="mm",
        help="how far that box is grown on every side (never below the bench)",
        none_means="the moving body's length",
    )

    def __post_init__(self) -> None:
        check_fields(self)
        if (self.lo is None) != (self.hi is None):
            missing = "hi" if self.hi is None else "lo"
            raise ValueError(f"missing bounds.{missing} (bounds.lo and bounds.hi go together)")
        if self.lo is not None and self.hi is not None and not np.all(self.hi > self.lo):
            raise ValueError(
                "bounds.hi must exceed bounds.lo on every axis, "
                f"got lo={self.lo.tolist()!r} hi={self.hi.tolist()!r}"
            )

    @property
    def given(self) -> bool:
        """True when ``lo`` and ``hi`` are given."""
        return self.lo is not None and self.hi is not None


def body_length(vertices: ArrayLike) -> float:
    """The body's length (mm): the largest edge of its local axis-aligned bounding box."""
    v = np.asarray(vertices, dtype=np.float64)
    return float(np.max(v.max(axis=0) - v.min(axis=0)))


def default_bounds(
    case_lo: ArrayLike, case_hi: ArrayLike, length: float, bench_z: float | None
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The case's box grown by ``length`` (mm) on every side, never below the bench top.

    Returns ``(lo, hi)`` world bounds for the body's reference point.
    """
    lo = np.asarray(case_lo, dtype=np.float64) - length
    hi = np.asarray(case_hi, dtype=np.float64) + length
    if bench_z is not None:
        lo[2] = max(lo[2], float(bench_z))
    return lo, hi
