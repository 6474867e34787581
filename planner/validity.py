"""State validity: the collision world behind small protocols, and the certificate's options.

The planner talks to any object with the ``WorldLike`` methods below; the pipeline needs
the larger ``SceneWorld`` (contacts, piece overlaps, distances per obstacle). The real one
is ``geometry.collision.CollisionWorld``, tests pass small fakes (``tests/planner/fakes.py``).
States need no bounds test: samples are drawn inside the bounds and motions between two
poses inside the (convex) bounds stay inside, the reference point moving on a line.

``CertifyOptions`` is what the planner asks of a certified motion check (the keyword
options of ``WorldLike.motion_is_free``), typed and frozen instead of a loose dict.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any, Protocol

import numpy as np
import trimesh
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "CertifyOptions",
    "WorldLike",
    "SceneWorld",
    "MotionResult",
    "ContactSummary",
    "PieceOverlapLike",
]


@dataclass(frozen=True)
class CertifyOptions:
    """Options of a certified motion check (``world.motion_is_free``).

    ``margin``: every pose of the motion must be farther than this (mm) from every obstacle
    and the bench; ``precheck_resolution_mm``: spacing of the world's own discrete
    pre-check (0: the two ends only, for motions the planner has checked discretely
    already; None: the world's default); ``max_queries``: a query budget past which the
    motion counts as not certified (None: the world's default); ``deadline``: a
    ``time.perf_counter()`` value past which the check stops, not certified (None: none;
    the search's time limit).
    """

    margin: float = 0.0
    precheck_resolution_mm: float | None = None
    max_queries: int | None = None
    deadline: float | None = None

    def __post_init__(self) -> None:
        if not float(self.margin) >= 0.0:
            raise ValueError(f"margin must be >= 0, got {self.margin!r}")
        if self.precheck_resolution_mm is not None and not self.precheck_resolution_mm >= 0:
            raise ValueError(
                f"precheck_resolution_mm must be >= 0, got {self.precheck_resolution_mm!r}"
            )
        if self.max_queries is not None and self.max_queries < 1:
            raise ValueError(f"max_queries must be >= 1, got {self.max_queries!r}")

    @classmethod
    def after_discrete(cls, clearance: float = 0.0) -> CertifyOptions:
        """For motions that passed the planner's discrete check already: the world's own
        pre-check is skipped (ends only), ``clearance`` (mm) is the margin."""
        return cls(margin=float(clearance), precheck_resolution_mm=0.0)

    def with_budget(self, max_queries: int | None) -> CertifyOptions:
        """The same options with the query budget ``max_queries`` (None: unchanged)."""
        return self if max_queries is None else replace(self, max_queries=int(max_queries))

    def kwargs(self) -> dict[str, Any]:
        """The keyword arguments of ``motion_is_free``: None fields and a zero margin are
        left to the world's defaults."""
        out: dict[str, Any] = {}
        if self.margin:
            out["margin"] = float(self.margin)
        if self.precheck_resolution_mm is not None:
            out["precheck_resolution_mm"] = float(self.precheck_resolution_mm)
        if self.max_queries is not None:
            out["max_queries"] = int(self.max_queries)
        if self.deadline is not None:
            out["deadline"] = float(self.deadline)
        return out


class MotionResult(Protocol):
    """What a motion check returns (``geometry.collision.MotionCheck`` satisfies it)."""

    free: bool
    s_collision: float | None
    min_clearance: float
    checks: int
    distance_queries: int


class WorldLike(Protocol):
    """The part of ``CollisionWorld`` the search uses."""

    reference_point: NDArray[np.float64]
    radius: float

    def is_free(self, pose: ArrayLike) -> bool:
        """True when the moving body at ``pose`` touches nothing."""
        ...

    def is_free_batch(self, poses: ArrayLike) -> NDArray[np.bool_]:
        """``is_free`` for each row of an (N, 7) array."""
        ...

    def motion_is_free(
        self,
        a: ArrayLike,
        b: ArrayLike,
        *,
        margin: float = 0.0,
        precheck_resolution_mm: float = ...,
        max_queries: int = ...,
    ) -> MotionResult:
        """Certified check of the interpolated motion a -> b (``CertifyOptions.kwargs``)."""
        ...

    def clearance(self, pose: ArrayLike) -> float:
        """Minimum distance (mm) to any obstacle, 0 when touching."""
        ...

    def is_clear_by(self, pose: ArrayLike, delta: float) -> bool:
        """True when the body at ``pose`` is at least ``delta`` mm from every obstacle."""
        ...


class ContactSummary(Protocol):
    """A contact report at a pose (``geometry.collision.ContactReport``)."""

    @property
    def colliding(self) -> list[str]:
        """Names of the obstacles touched or penetrated."""
        ...

    @property
    def intersection_volume_mm3(self) -> float:
        """Total exact intersection volume (mm^3)."""
        ...

    def to_json(self) -> dict[str, Any]:
        """Plain data for plan.json's ``start_contact``."""
        ...


class PieceOverlapLike(Protocol):
    """A body piece sharing volume with an obstacle piece (``PieceOverlap``)."""

    def describe(self) -> str:
        """One clause naming both pieces, for an error message."""
        ...


class SceneWorld(WorldLike, Protocol):
    """The world of a scene, as the pipeline uses it: the search's queries plus the
    moving body, the bench, the scene's start pose, contacts, piece overlaps and the
    distance to each obstacle."""

    moving_mesh: trimesh.Trimesh
    bench_z: float
    #: False when the scene has no workbench (``[world] workbench = false``)
    workbench: bool
    start_pose: NDArray[np.float64]
    stats: dict[str, int]

    def contacts(self, pose: ArrayLike) -> ContactSummary:
        """Which obstacles the body touches or penetrates at ``pose``."""
        ...

    def piece_overlaps(self, pose: ArrayLike, tol_mm3: float) -> Sequence[PieceOverlapLike]:
        """Body and obstacle pieces sharing more than ``tol_mm3`` mm^3 at ``pose``."""
        ...

    def obstacle_distances(self, pose: ArrayLike) -> dict[str, float]:
        """Exact distance (mm) from the body at ``pose`` to each obstacle and the bench."""
        ...
