"""State validity: the collision world behind a small protocol, plus bounds and counters.

The planner talks to any object with the ``WorldLike`` methods below; the real one is
``geometry.collision.CollisionWorld``, tests may pass small fakes.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from planner.se3 import SE3Space

__all__ = ["WorldLike", "MotionResult", "StateValidator"]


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

    def motion_is_free(self, a: ArrayLike, b: ArrayLike) -> Any:
        """Certified check of the interpolated motion a -> b (a ``MotionResult``)."""

    def clearance(self, pose: ArrayLike) -> float:
        """Minimum distance (mm) to any obstacle, 0 when touching."""


@dataclass
class StateValidator:
    """``is_free`` within the space's bounds, counting calls."""

    world: WorldLike
    space: SE3Space
    checks: int = 0

    def is_valid(self, pose: ArrayLike) -> bool:
        """True when ``pose`` is inside the bounds and collision-free."""
        if not self.space.contains(pose):
            return False
        self.checks += 1
        return bool(self.world.is_free(pose))

    def are_free(self, poses: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Collision verdicts for rows of ``poses`` (no bounds test), counted."""
        self.checks += len(poses)
        return np.asarray(self.world.is_free_batch(poses), dtype=bool)
