"""The query layer of a collision world: what the certificate and its backends need.

``geometry.collision.world.CollisionWorld`` builds a world and implements these queries;
the certificate (``certificate``) and the distance backends (``backends``) are written
against this protocol only, so neither imports the world (no import cycle) and a test or
another world implementation can stand in.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Protocol

import numpy as np
import trimesh
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]

__all__ = ["WorldQueries"]


class WorldQueries(Protocol):
    """A moving body's pose queries against its obstacles and the workbench (mm)."""

    #: interpolation reference point of the moving body (local mm)
    reference_point: Array
    #: largest distance of a moving-body vertex from the reference point (mm)
    radius: float
    #: query counters (``collide_calls``, ``distance_calls``, ``margin_checks``, ...)
    stats: dict[str, int]
    #: the moving body's mesh in its local frame
    moving_mesh: trimesh.Trimesh

    @property
    def obstacle_meshes(self) -> Mapping[str, trimesh.Trimesh]:
        """The mesh obstacles (world frame, the workbench excluded), in the world's order."""
        ...

    def is_free(self, pose: ArrayLike) -> bool:
        """True when the body at ``pose`` neither touches nor penetrates anything."""
        ...

    def clearance(self, pose: ArrayLike) -> float:
        """Exact minimum distance to every obstacle and the bench; 0.0 in contact."""
        ...

    def bench_distance(self, pose: ArrayLike) -> float:
        """Signed distance from the body's lowest point to the bench top."""
        ...

    def bench_distance_lb(self, pose: ArrayLike) -> float:
        """A cheap lower bound on ``bench_distance``."""
        ...
