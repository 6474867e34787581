"""Contact reports: which obstacles the moving body touches or penetrates at a pose, where
(contact points and their clustered regions) and how much (exact intersection volume).

A volume exists only between closed solids: when the body or an obstacle is an open
surface (a triangle soup), the entry's ``intersection_volume_mm3`` is None (not
computed) and the report cannot tell touching from penetrating; it says so instead of
claiming 0. The workbench is a half-space: its penetration depth is exact for any body."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

#: contact points listed per obstacle in a report's JSON
REPORT_POINTS = 64
#: contact points closer than this (mm) join one region
REGION_LINK_MM = 10.0

__all__ = ["ContactReport", "ObstacleContact", "contact_regions"]


@dataclass(frozen=True)
class ObstacleContact:
    """Contact facts between the moving body and one obstacle at one pose (mm, mm^3).

    ``region_min``/``region_max`` bound all contact points; ``regions`` splits them into
    clusters (points closer than REGION_LINK_MM join a cluster), each with its box and count.
    ``intersection_volume_mm3`` is None when it is undefined (an open surface involved);
    ``depth_mm`` is how far the body reaches below the workbench top (its entry only).
    """

    name: str
    in_collision: bool
    distance_mm: float
    intersection_volume_mm3: float | None
    contact_count: int = 0
    contact_points: Array = field(default_factory=lambda: np.zeros((0, 3)))
    region_min: Array | None = None
    region_max: Array | None = None
    nearest_points: Array | None = None
    regions: tuple[dict[str, Any], ...] = ()
    depth_mm: float | None = None

    def to_json(self) -> dict[str, Any]:
        """Return a JSON-ready dict (contact points capped at a few dozen)."""

        def _list(a: Array | None) -> list[Any] | None:
            return None if a is None else np.asarray(a, dtype=float).round(6).tolist()

        vol = self.intersection_volume_mm3
        out = {
            "name": self.name,
            "in_collision": bool(self.in_collision),
            "distance_mm": float(self.distance_mm),
            "intersection_volume_mm3": None if vol is None else float(vol),
            "contact_count": int(self.contact_count),
            "contact_points": _list(self.contact_points[:REPORT_POINTS]),
            "region_min": _list(self.region_min),
            "region_max": _list(self.region_max),
            "regions": [
                {"min": _list(r["min"]), "max": _list(r["max"]), "count": r["count"]}
                for r in self.regions
            ],
            "nearest_points": _list(self.nearest_points),
        }
        if self.depth_mm is not None:
            out["depth_mm"] = float(self.depth_mm)
        return out


@dataclass(frozen=True)
class ContactReport:
    """Which obstacles the moving body touches or penetrates at a pose, where and how much."""

    pose: Array
    obstacles: tuple[ObstacleContact, ...]

    @property
    def in_collision(self) -> bool:
        """True when any obstacle touches or penetrates the body."""
        return any(o.in_collision for o in self.obstacles)

    @property
    def colliding(self) -> list[str]:
        """Names of the obstacles in contact (touching or penetrating)."""
        return [o.name for o in self.obstacles if o.in_collision]

    @property
    def intersection_volume_mm3(self) -> float | None:
        """Total exact intersection volume (mm^3) over all obstacles; None when an obstacle
        in contact has no defined volume (an open surface is involved)."""
        vols = [o.intersection_volume_mm3 for o in self.obstacles if o.in_collision]
        if any(v is None for v in vols):
            return None
        return float(sum(v for v in vols if v is not None))

    @property
    def clearance_mm(self) -> float:
        """Minimum distance to any obstacle (0.0 when in contact)."""
        return float(min(o.distance_mm for o in self.obstacles))

    def get(self, name: str) -> ObstacleContact:
        """Return the entry of obstacle ``name``; KeyError if there is none."""
        for o in self.obstacles:
            if o.name == name:
                return o
        raise KeyError(name)

    def to_json(self) -> dict[str, Any]:
        """Return a JSON-ready dict: pose, in_collision, colliding names, volumes, per obstacle
        (``touching_only`` and the volume None when an open surface leaves them unknown)."""
        vol = self.intersection_volume_mm3
        return {
            "pose": np.asarray(self.pose, dtype=float).tolist(),
            "in_collision": self.in_collision,
            "colliding": self.colliding,
            "touching_only": None if vol is None else (self.in_collision and vol <= 0.0),
            "intersection_volume_mm3": vol,
            "clearance_mm": self.clearance_mm,
            "obstacles": [o.to_json() for o in self.obstacles],
        }


def contact_regions(points: Array, link_mm: float = REGION_LINK_MM) -> tuple[dict[str, Any], ...]:
    """Cluster contact points (single linkage at ``link_mm``); each cluster's box and count,
    largest first."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    if len(pts) == 0:
        return ()
    if len(pts) == 1:
        labels = np.zeros(1, dtype=int)
    else:
        from scipy.cluster.hierarchy import fcluster, linkage

        labels = fcluster(linkage(pts, method="single"), t=link_mm, criterion="distance")
    out = []
    for lab in np.unique(labels):
        sel = pts[labels == lab]
        out.append({"min": sel.min(axis=0), "max": sel.max(axis=0), "count": int(len(sel))})
    return tuple(sorted(out, key=lambda r: -r["count"]))
