"""A tiny analytic world for planner unit tests: a ball-shaped body among boxes.

``is_free`` (the discrete check) sees only the ``visible`` boxes; the certified
``motion_is_free`` (sampled very densely) also sees the ``hidden`` ones, so tests can make
lazy certification fail. Boxes are ``(centre, half-extents)``; the body is a ball of
``radius`` mm around its reference point (the local origin).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from geometry import pose as P

Box = tuple[tuple[float, float, float], tuple[float, float, float]]


@dataclass(frozen=True)
class FakeCheck:
    """Shaped like ``geometry.collision.certificate.MotionCheck``."""

    free: bool
    s_collision: float | None
    min_clearance: float
    checks: int = 1
    distance_queries: int = 1


def _arrays(boxes: list[Box]) -> tuple[np.ndarray, np.ndarray]:
    if not boxes:
        return np.zeros((0, 3)), np.zeros((0, 3))
    return (
        np.array([b[0] for b in boxes], dtype=float),
        np.array([b[1] for b in boxes], dtype=float),
    )


@dataclass
class FakeWorld:
    """A ball body among axis-aligned boxes."""

    visible: list[Box]
    hidden: list[Box] = field(default_factory=list)
    radius: float = 5.0
    reference_point: np.ndarray = field(default_factory=lambda: np.zeros(3))
    certify_calls: int = 0

    def _gap(self, centres: np.ndarray, hidden: bool) -> np.ndarray:
        boxes = self.visible + (self.hidden if hidden else [])
        c, h = _arrays(boxes)
        if len(c) == 0:
            return np.full(len(centres), np.inf)
        d = np.maximum(np.abs(centres[:, None, :] - c[None]) - h[None], 0.0)
        return np.linalg.norm(d, axis=2).min(axis=1) - self.radius

    def is_free(self, pose: np.ndarray) -> bool:
        return bool(self._gap(np.asarray(pose)[None, :3], False)[0] > 0)

    def is_free_batch(self, poses: np.ndarray) -> np.ndarray:
        return self._gap(np.asarray(poses)[:, :3], False) > 0

    def clearance(self, pose: np.ndarray) -> float:
        return max(0.0, float(self._gap(np.asarray(pose)[None, :3], True)[0]))

    def is_clear_by(self, pose: np.ndarray, delta: float) -> bool:
        return self.clearance(pose) >= delta

    def motion_is_free(self, a: np.ndarray, b: np.ndarray, **_: object) -> FakeCheck:
        self.certify_calls += 1
        s = np.linspace(0.0, 1.0, 2001)
        poses = P.interpolate(a, b, s, self.reference_point)
        gaps = self._gap(poses[:, :3], True)
        bad = np.flatnonzero(gaps <= 0)
        if bad.size:
            return FakeCheck(False, float(s[bad[0]]), 0.0)
        return FakeCheck(True, None, float(gaps.min()))


@dataclass
class RecordingWorld(FakeWorld):
    """A FakeWorld that records the keyword options of every certified check."""

    seen: list[dict[str, object]] = field(default_factory=list)

    def motion_is_free(self, a: np.ndarray, b: np.ndarray, **options: object) -> FakeCheck:
        self.seen.append(dict(options))
        return super().motion_is_free(a, b)
