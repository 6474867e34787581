"""State validity: the collision world behind a small protocol.

The planner talks to any object with the ``WorldLike`` methods below; the real one is
``geometry.collision.CollisionWorld``, tests pass small fakes (``tests/planner/fakes.py``).
States need no bounds test: samples are drawn inside the bounds and motions between two
poses inside the (convex) bounds stay inside, the reference point moving on a line.
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["WorldLike", "MotionResult"]


class MotionResult(Protocol):
    """What a motion check returns (``geometry.collision.MotionCheck`` satisfies it)."""

    free: bool
    s_collision: float | None
    min_clearance: float
    checks: int
    distance_queries: int


class WorldLike(Protocol):
    """The part of ``CollisionWorld`` the planner uses."""

    reference_point: NDArray[np.float64]
    radius: float

    def is_free(self, pose: ArrayLike) -> bool:
        """True when the moving body at ``pose`` touches nothing."""

    def is_free_batch(self, poses: ArrayLike) -> NDArray[np.bool_]:
        """``is_free`` for each row of an (N, 7) array."""

    def motion_is_free(self, a: ArrayLike, b: ArrayLike, **options: Any) -> Any:
        """Certified check of the interpolated motion a -> b (a ``MotionResult``); options
        such as ``max_queries`` (a query budget) are passed through."""

    def clearance(self, pose: ArrayLike) -> float:
        """Minimum distance (mm) to any obstacle, 0 when touching."""

    def is_clear_by(self, pose: ArrayLike, delta: float) -> bool:
        """True when the body at ``pose`` is at least ``delta`` mm from every obstacle."""
