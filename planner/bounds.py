"""Planning bounds on the moving body's reference point, derived from the scene."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["default_bounds", "body_length"]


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
