"""The local controller: from a tree vertex toward a target along the interpolated motion."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from planner.se3 import SE3Space

__all__ = ["steer"]


def steer(
    space: SE3Space,
    a: ArrayLike,
    b: ArrayLike,
    step: float,
    dist: float | None = None,
    ca: ArrayLike | None = None,
    cb: ArrayLike | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64], bool, float]:
    """The pose reached from a toward b after at most ``step`` mm of body displacement.

    Returns ``(pose, its reference point, reached, distance travelled)``; ``reached`` is
    True when b itself is within ``step`` (then the pose is exactly b). ``dist`` (the
    metric distance a-b) and the centres ``ca``/``cb`` may be passed in to save work.
    """
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    ca = space.center(a) if ca is None else np.asarray(ca, dtype=np.float64)
    cb = space.center(b) if cb is None else np.asarray(cb, dtype=np.float64)
    d = space.distance(a, b, ca, cb) if dist is None else float(dist)
    if d <= step:
        return b.copy(), cb.copy(), True, d
    pose, c = space.interpolate_point(a, b, step / d, ca, cb)
    return pose, c, False, step
