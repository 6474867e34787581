"""The local controller: from a tree vertex toward a target along the interpolated motion."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from planner.se3 import SE3Space

__all__ = ["steer", "march"]


def steer(space: SE3Space, a: ArrayLike, b: ArrayLike, step: float,
          dist: float | None = None) -> tuple[NDArray[np.float64], bool]:
    """Pose reached from a toward b after at most ``step`` mm of body displacement.

    Returns ``(pose, reached)``; ``reached`` is True when b itself is within ``step``
    (then ``pose`` is exactly b). ``dist`` may pass a precomputed ``space.distance(a, b)``.
    """
    d = space.distance(a, b) if dist is None else dist
    if d <= step:
        return np.array(b, dtype=np.float64), True
    return space.interpolate(a, b, step / d), False


def march(space: SE3Space, a: ArrayLike, b: ArrayLike, step: float,
          dist: float | None = None) -> NDArray[np.float64]:
    """Poses every ``step`` mm along a -> b, ending exactly at b (a excluded): shape (k, 7)."""
    d = space.distance(a, b) if dist is None else dist
    k = max(1, int(np.ceil(d / step - 1e-9)))
    s = np.arange(1, k + 1, dtype=np.float64) / k
    out = space.interpolate(a, b, s)
    out[-1] = b
    return out
