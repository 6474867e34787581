"""Certified smoothing: the jerk-limited motion of ``planner.trajectory`` with every corner
blend proven free, shrunk where the world is close, and a stop where it cannot be proven.

Tube. The blend at waypoint k may stray at most ``allow_k = TUBE_FRACTION * d_k`` from the
path (body-point mm; ``planner.trajectory`` bounds the deviation), with d_k a certified lower
bound on the clearance above the margin m at the waypoint, from a few threshold tests
(``CLEARANCE_LADDER``; below the clearance itself). That is the plan, a guess that the
path near the corner is about as clear as the corner; the certificate is the proof.
Only the waypoints that may blend get a tube (``planner.trajectory.corner_waypoints``):
rests need none, and an in-line waypoint is passed on its two segments with no blend at
all, however close the world is there, so it never stops for want of a tube.

Certificate. A blend is a curve, not a straight motion, but the interval argument of
``geometry.collision.certificate`` needs only a bound on how fast body points move along
it: no point moves faster than the blend's speed bound B (``planner.blend``), so the
blend's time window is certified by the same threshold sweep (or conservative
advancement) with bound ``B * duration`` per unit of the curve's parameter
(``certify_curve`` of a ``BlendCurve``). A blend that
fails gets a tube half as wide; after ``MAX_SHRINKS`` failures the body stops at that
waypoint instead (the motion into and out of it lies on the certified segments). Every
other piece lies on the path's segments, which the caller has certified.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from geometry.collision.certificate import MotionCheck, MotionCurve, certify_curve
from planner.blend import Blend
from planner.se3 import SE3Space
from planner.trajectory import (
    Motion,
    Trajectory,
    TrajectoryOptions,
    corner_waypoints,
    plan_motion,
    sample_motion,
)

if TYPE_CHECKING:
    from geometry.collision import CollisionWorld

__all__ = ["SmoothReport", "certify_blend", "smooth_trajectory", "TUBE_FRACTION"]

Array = NDArray[np.float64]
#: share of a waypoint's clearance lower bound (above the margin) its blend may stray.
#: Measured on seeds 1-20 (median duration / rest-to-rest): 0.8 -> 0.605, 0.9 -> 0.601,
#: 1.0 -> 0.599, 1.2 -> 0.598: larger tubes fail their certificates more often (slower)
TUBE_FRACTION = 1.0
#: failed certificates at one waypoint before the body stops there instead
MAX_SHRINKS = 3
#: query budget of one blend certificate
BLEND_MAX_QUERIES = 20_000


class BlendCurve(MotionCurve):
    """A blend as the curve ``s -> pose(t0 + s * duration)``, s in [0, 1], with the bound
    ``speed * duration`` on body-point motion per unit of s."""

    def __init__(self, world: CollisionWorld, space: SE3Space, blend: Blend) -> None:
        """The curve of ``blend`` (in ``space``) in ``world``."""
        self.space = space
        self.blend = blend
        a, b = self.pose(0.0), self.pose(1.0)
        super().__init__(world, a, b, blend.speed * blend.duration * (1.0 + 1e-9))

    def pose(self, s: float) -> Array:
        """The pose at curve parameter s (clamped to [0, 1])."""
        t = self.blend.t0 + self.blend.duration * min(max(float(s), 0.0), 1.0)
        return self.blend.pose_at(self.space, t)

    def poses(self, s: NDArray[np.float64]) -> Array:
        """The poses at curve parameters s (clamped to [0, 1])."""
        t = self.blend.t0 + self.blend.duration * np.clip(np.asarray(s, dtype=np.float64), 0, 1)
        return self.blend.poses(self.space, t)


def certify_blend(
    world: CollisionWorld,
    space: SE3Space,
    blend: Blend,
    margin: float = 0.0,
    max_queries: int = BLEND_MAX_QUERIES,
) -> MotionCheck:
    """Prove every pose of ``blend`` farther than ``margin`` (mm) from every obstacle and
    the bench (the world's certification backend and method), or return the first
    colliding or uncertifiable parameter found."""
    return certify_curve(
        BlendCurve(world, space, blend),
        world.backend,
        margin=margin,
        precheck_resolution_mm=BLEND_PRECHECK_MM,
        max_queries=max_queries,
    )


@dataclass
class SmoothReport:
    """What smoothing did: rounds of plan-and-certify, the blends (waypoint, tube and
    deviation in mm, certified lower bound on the clearance), the waypoints whose blend had
    to shrink or became a stop, queries made and seconds spent."""

    rounds: int = 0
    blends: list[dict[str, Any]] = field(default_factory=list)
    shrunk: list[int] = field(default_factory=list)
    stopped: list[int] = field(default_factory=list)
    certificates: int = 0
    distance_queries: int = 0
    seconds: float = 0.0
    cpu_seconds: float = 0.0

    @property
    def min_clearance(self) -> float:
        """Smallest certified clearance lower bound over the blends (inf: no blend)."""
        return min((b["min_clearance_mm"] for b in self.blends), default=math.inf)


#: clearances (mm above the margin) tried at each waypoint, by bisection over the ladder
#: (1/16 mm to 16 mm in steps of 2^(1/4); a wider tube is never needed at these limits,
#: and threshold tests at large margins cost the most)
CLEARANCE_LADDER = tuple(float(2.0 ** (k / 4.0)) for k in range(-16, 17))
#: body-point spacing (mm) of the discrete pre-check before a blend's certificate (a
#: filter only: the planner's discrete resolution)
BLEND_PRECHECK_MM = 8.0


def _clearance_above(world: CollisionWorld, pose: Array, margin: float) -> tuple[float, int]:
    """A certified lower bound on the clearance above ``margin`` at ``pose`` (mm; 0 when
    not even the ladder's first rung clears) from a few cheap threshold tests, and the
    number of tests made."""
    lo, hi, best, tests = 0, len(CLEARANCE_LADDER) - 1, 0.0, 0
    while lo <= hi:
        mid = (lo + hi) // 2
        ok, lb = world.backend.clear_by(pose, margin + CLEARANCE_LADDER[mid])
        tests += 1
        if ok:
            best = max(best, float(lb) - margin)
            lo = mid + 1
        else:
            hi = mid - 1
    return best, tests


def _corner_allowances(
    world: CollisionWorld, path: Array, margin: float, corners: list[int] | None = None
) -> tuple[Array, int]:
    """``TUBE_FRACTION`` of the certified clearance above the margin at each of the
    ``corners`` (default: every interior waypoint; 0 elsewhere), and the threshold tests
    made."""
    allow = np.zeros(len(path))
    tests = 0
    for k in range(1, len(path) - 1) if corners is None else corners:
        d, n = _clearance_above(world, path[k], margin)
        allow[k] = TUBE_FRACTION * d
        tests += n
    return allow, tests


def smooth_trajectory(
    world: CollisionWorld,
    space: SE3Space,
    path: Array,
    opts: TrajectoryOptions,
    *,
    head: int = 0,
    tail: int = 0,
    margin: float = 0.0,
) -> tuple[Trajectory, SmoothReport]:
    """The certified smooth trajectory along ``path`` (whose segments are certified free by
    the caller): ``head``/``tail`` protected segments as ``planner.trajectory.plan_motion``;
    every blend proven farther than ``margin`` mm from everything."""
    t0, c0 = time.perf_counter(), time.process_time()
    path = np.asarray(path, dtype=np.float64)
    report = SmoothReport()
    # only where a blend may turn: rests and in-line waypoints never read their tube
    corners = corner_waypoints(space, path, head=head, tail=tail)
    allow, tests = _corner_allowances(world, path, margin, corners)
    report.distance_queries += tests
    shrinks = np.zeros(len(path), dtype=np.int64)
    rest: set[int] = set()
    cache: dict[tuple[Any, ...], MotionCheck] = {}
    motion: Motion | None = None
    results: list[tuple[Blend, MotionCheck]] = []
    for rounds in range(1, len(path) * (MAX_SHRINKS + 1) + 2):
        report.rounds = rounds
        motion = plan_motion(space, path, opts, head=head, tail=tail, rest=rest, allow=allow)
        results = []
        failed = []
        for b in motion.blends:
            key = (b.waypoints, b.speed, b.profile)
            if key not in cache:
                cache[key] = certify_blend(world, space, b, margin)
                report.certificates += 1
                report.distance_queries += cache[key].distance_queries
            results.append((b, cache[key]))
            if not cache[key].free:
                failed += list(b.waypoints)
        if not failed:
            break
        for k in failed:
            shrinks[k] += 1
            if k not in report.shrunk:
                report.shrunk.append(k)
            if shrinks[k] > MAX_SHRINKS:
                rest.add(k)
                report.stopped.append(k)
            else:
                allow[k] /= 2.0
    assert motion is not None
    for b, res in results:
        if not res.free:  # cannot happen: the loop ends only when every blend certified
            raise RuntimeError(f"internal error: the blend at waypoint {b.waypoint} failed")
        report.blends.append(
            {
                "waypoints": list(b.waypoints),
                "tube_mm": float(np.min(allow[list(b.waypoints)])),
                "deviation_bound_mm": float(b.deviation),
                "speed_mm_s": float(b.speed),
                "duration_s": float(b.duration),
                "min_clearance_mm": float(res.min_clearance),
            }
        )
    traj = sample_motion(space, path, motion, opts)
    report.seconds = time.perf_counter() - t0
    report.cpu_seconds = time.process_time() - c0
    return traj, report
