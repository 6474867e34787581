"""A tiny analytic world for planner unit tests: a ball-shaped body among boxes.

``is_free`` (the discrete check) sees only the ``visible`` boxes; the certified
``motion_is_free`` (sampled very densely) also sees the ``hidden`` ones, so tests can make
lazy certification fail. Boxes are ``(centre, half-extents)``; the body is a ball of
``radius`` mm around its reference point (the local origin).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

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


def fake_setup(
    folder: Path,
    world: FakeWorld,
    start: np.ndarray,
    goal: np.ndarray,
    planner: str = "",
    bounds: float = 100.0,
):  # noqa: ANN201 -- a planner.setup.Setup
    """A ``planner.setup.Setup`` over ``world`` (no scene is read): the problem file gives
    the ``[planner]`` lines ``planner``; the bounds are a cube of half-side ``bounds``."""
    from planner.problem import load_problem
    from planner.se3 import SE3Space
    from planner.setup import Setup

    folder.mkdir(parents=True, exist_ok=True)
    problem = folder / "fake.toml"
    problem.write_text(f'scene = "unused.json"\nmoving = "ball"\n[planner]\n{planner}\n')
    lo, hi = np.full(3, -bounds), np.full(3, bounds)
    return Setup(
        problem=load_problem(problem),
        world=world,
        space=SE3Space(world.reference_point, world.radius, lo, hi),
        start=np.asarray(start, dtype=np.float64),
        start_contact={},
        release=None,
        plan_start=np.asarray(start, dtype=np.float64),
        goal=np.asarray(goal, dtype=np.float64),
        approach=None,
        box=(lo, hi),
    )
