"""Certified (tunnelling-free) motion checks over a distance backend (``backends``).

The certificate: if the body's distance to every obstacle at the pose with motion
parameter s is at least d, and no body point moves more than B per unit of motion
parameter (B = ``geometry.pose.displacement_bound``, linear in s), then every pose in
[s - d/B, s + d/B] is free. ``certify_curve`` covers [0, 1] with such intervals for any
curve with such a bound (``MotionCurve``), ``certify_motion`` for the standard motion:

* method ``"advance"`` (conservative advancement from both ends) uses a backend's
  distance lower bound ``clearance_lb(pose)``;
* method ``"margin"`` uses a backend's threshold test ``clear_by(pose, delta)`` (is the
  distance at least delta?), covering the motion with balls of radius delta / B,
  delta growing after a passed test and shrinking after a failed one.

A cheap discrete pre-check (plain collide calls at a coarse body-point spacing) runs
first so colliding motions are rejected early. A pose in contact (distance 0) can never
certify anything, so a motion that starts or ends touching is reported not free with
``s_collision`` at that end. The workbench (half-space z <= bench_z) is exact in every
backend (lowest placed convex-hull vertex).

The world is only seen through ``geometry.collision.queries.WorldQueries``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from geometry.collision.backends import CertifyBackend
from geometry.collision.queries import WorldQueries
from geometry.pose import MotionInterpolator, interpolate, reference_point_world, se3_metric

Array = NDArray[np.float64]

#: distances below this (mm) count as contact: nothing can be certified from such a pose
CONTACT_TOL_MM = 1e-9
#: relative safety factor applied to every certified step (guards float rounding)
STEP_SAFETY = 1.0 - 1e-9
#: default body-point spacing (mm) of the discrete pre-check inside ``certify_motion``
PRECHECK_RESOLUTION_MM = 2.0
#: give up (report not certified) after this many distance/threshold queries
MAX_QUERIES = 200_000


@dataclass(frozen=True)
class MotionCheck:
    """Result of a motion check.

    ``free``: every pose of the motion was certified free (or, for the discrete check,
    every checked pose was free). ``s_collision``: motion parameter of the first colliding
    (or uncertifiable) pose found, else None; ``pose_collision`` that pose. ``min_clearance``:
    smallest certified distance lower bound (mm) seen at the checked poses (0.0 when
    colliding; NaN for discrete checks, which measure no distances). ``checks``: poses
    checked; ``distance_queries``: distance / threshold queries made.
    """

    free: bool
    s_collision: float | None
    pose_collision: Array | None
    min_clearance: float
    checks: int
    distance_queries: int
    certified_margin: float = 0.0

    def to_json(self) -> dict[str, Any]:
        """Return a JSON-ready dict."""
        return {
            "free": self.free,
            "s_collision": self.s_collision,
            "pose_collision": None
            if self.pose_collision is None
            else np.asarray(self.pose_collision).tolist(),
            "min_clearance": self.min_clearance,
            "checks": self.checks,
            "distance_queries": self.distance_queries,
            "certified_margin": self.certified_margin,
        }


# ---------------------------------------------------------------------------------------
# motions


class MotionCurve:
    """A curve s -> pose, s in [0, 1], of the world's body with a bound ``bound`` (mm) on
    how far any body point moves per unit of s, plus the query counters of its check.

    Subclasses give ``pose(s)`` and ``poses(s)``; ``StraightMotion`` is the standard
    interpolation, ``planner.smooth`` certifies its corner blends as curves too.
    """

    def __init__(self, world: WorldQueries, a: Array, b: Array, bound: float) -> None:
        """The curve from pose ``a`` (s = 0) to pose ``b`` (s = 1) in ``world``."""
        self.world = world
        self.a = a
        self.b = b
        self.bound = bound
        self.checks = 0
        self.queries = 0
        self.min_clearance = math.inf

    def pose(self, s: float) -> Array:
        """The pose at parameter s."""
        raise NotImplementedError

    def poses(self, s: NDArray[np.float64]) -> Array:
        """The poses (N, 7) at an array of parameters."""
        raise NotImplementedError

    def collides(self, s: float, pose: Array | None = None) -> bool:
        """One plain collision check of the pose at s (or of ``pose``, that pose)."""
        self.checks += 1
        return not self.world.is_free(self.pose(s) if pose is None else pose)

    def first_collision(self, s: NDArray[np.float64]) -> float | None:
        """The first s (in the given order) whose pose collides, else None."""
        for si, pose in zip(s, self.poses(s), strict=True):
            if self.collides(float(si), pose):
                return float(si)
        return None

    def result(self, free: bool, s: float | None, margin: float = 0.0) -> MotionCheck:
        """The check's result: free or the failing parameter s, with the counters."""
        pose = None if s is None else self.pose(s).copy()
        mc = (
            0.0
            if not free and s is not None and math.isinf(self.min_clearance)
            else self.min_clearance
        )
        return MotionCheck(
            free, s, pose, float(mc), self.checks, self.queries, margin if free else 0.0
        )


class StraightMotion(MotionCurve):
    """The standard motion a -> b (``geometry.pose.interpolate``), B its displacement bound."""

    def __init__(self, world: WorldQueries, a: ArrayLike, b: ArrayLike) -> None:
        """The motion between poses a and b of ``world``'s body."""
        pa = np.asarray(a, dtype=np.float64).reshape(7)
        pb = np.asarray(b, dtype=np.float64).reshape(7)
        ref = world.reference_point
        self._ca = reference_point_world(pa, ref)
        self._cb = reference_point_world(pb, ref)
        # B as ``displacement_bound`` computes it (the end reference points kept for the
        # poses); a tiny relative pad keeps B an upper bound under rounding
        bound = float(
            se3_metric(self._ca, pa[3:7], self._cb, pb[3:7], world.radius * (1.0 + 1e-12))
        )
        super().__init__(world, pa, pb, bound * (1.0 + 1e-12))
        self._line = MotionInterpolator(pa, pb, ref, self._ca, self._cb)

    def pose(self, s: float) -> Array:
        """The pose at motion parameter s (the exact end poses at s <= 0 and s >= 1)."""
        if s <= 0.0:
            return self.a
        if s >= 1.0:
            return self.b
        return self._line.pose(s)

    def poses(self, s: NDArray[np.float64]) -> Array:
        """Poses at an array of parameters (one vectorised interpolation)."""
        ref = self.world.reference_point
        out = interpolate(self.a, self.b, s, ref, self._ca, self._cb).reshape(-1, 7)
        out[s <= 0.0] = self.a
        out[s >= 1.0] = self.b
        return out


def discrete_motion(
    world: WorldQueries, a: ArrayLike, b: ArrayLike, resolution_mm: float
) -> MotionCheck:
    """Check poses at s = i/n in order, n chosen so that no body point moves more than
    ``resolution_mm`` (mm) between consecutive checks; stops at the first collision."""
    if not resolution_mm > 0.0:
        raise ValueError("resolution_mm must be positive")
    m = StraightMotion(world, a, b)
    m.min_clearance = math.nan
    n = max(1, math.ceil(m.bound / resolution_mm))
    hit = m.first_collision(np.arange(n + 1) / n)
    return m.result(hit is None, hit)


def _precheck(m: MotionCurve, resolution_mm: float) -> float | None:
    """Plain collide calls at s = 0, then the interior at the given spacing, then s = 1;
    return the first colliding s found (the smallest among the checked ones) or None."""
    n = max(1, math.ceil(m.bound / resolution_mm)) if resolution_mm > 0 else 1
    order = np.concatenate([[0.0], np.arange(1, n) / n, [1.0]])
    return m.first_collision(order)


def certify_curve(
    m: MotionCurve,
    backend: CertifyBackend,
    method: str | None = None,
    margin: float = 0.0,
    precheck_resolution_mm: float = PRECHECK_RESOLUTION_MM,
    max_queries: int = MAX_QUERIES,
    deadline: float | None = None,
) -> MotionCheck:
    """Prove that every pose of the curve ``m`` has distance > ``margin`` (mm) to every
    obstacle, or return the first colliding / uncertifiable parameter found.

    A discrete pre-check at ``precheck_resolution_mm`` of body-point spacing first, then
    ``method`` ("advance" or "margin"; default: the backend's first) with at most
    ``max_queries`` distance or threshold queries, and (``deadline``, a
    ``time.perf_counter()`` value) until then: past it the check stops like past its
    budget. The result's ``free`` is True only with a complete certificate over [0, 1].
    """
    method = method or backend.methods[0]
    hit = _precheck(m, precheck_resolution_mm)
    if hit is not None:
        return m.result(False, hit)
    if method == "advance":
        s_fail = _advance(m, backend.clearance_lb, margin, max_queries, deadline)
    elif method == "margin":
        slack = getattr(backend, "slack_mm", 0.0)
        native = getattr(backend, "native", None) if type(m) is StraightMotion else None
        s_fail = _margin_sweep(m, backend.clear_by, margin, max_queries, slack, deadline, native)
    else:
        raise ValueError(f"unknown certification method {method!r}")
    return m.result(s_fail is None, s_fail, margin)


def certify_motion(
    world: WorldQueries, a: ArrayLike, b: ArrayLike, backend: CertifyBackend, **options: Any
) -> MotionCheck:
    """``certify_curve`` of the standard motion a -> b of ``world``'s body; ``options`` are
    ``certify_curve``'s (``method``, ``margin``, ``precheck_resolution_mm``, ``max_queries``,
    ``deadline``)."""
    return certify_curve(StraightMotion(world, a, b), backend, **options)


def _spent(m: MotionCurve, max_queries: int, deadline: float | None) -> bool:
    """True when the query budget or the deadline (``time.perf_counter``) is used up."""
    return m.queries >= max_queries or _past(deadline)


def _past(deadline: float | None) -> bool:
    """True once ``time.perf_counter()`` is past ``deadline`` (None: never)."""
    return deadline is not None and time.perf_counter() > deadline


def _advance(
    m: MotionCurve,
    dist: Callable[[Array], float],
    margin: float,
    max_queries: int,
    deadline: float | None = None,
) -> float | None:
    """Conservative advancement from both ends; return the failing s or None (certified)."""

    def measure(s: float) -> float:
        m.queries += 1
        m.checks += 1
        d = dist(m.pose(s))
        m.min_clearance = min(m.min_clearance, d)
        return d - margin

    # invariant: [0, reach_lo] and [reach_hi, 1] are certified free
    d_a = measure(0.0)
    if d_a <= CONTACT_TOL_MM:
        return 0.0
    if m.bound == 0.0:
        return None
    reach_lo = d_a / m.bound * STEP_SAFETY
    d_b = measure(1.0)
    if d_b <= CONTACT_TOL_MM:
        return 1.0
    reach_hi = 1.0 - d_b / m.bound * STEP_SAFETY
    while reach_lo < reach_hi:
        if _spent(m, max_queries, deadline):
            return reach_lo
        d = measure(reach_lo)
        if d <= CONTACT_TOL_MM:
            return reach_lo
        reach_lo += d / m.bound * STEP_SAFETY
        if reach_lo >= reach_hi:
            break
        d = measure(reach_hi)
        if d <= CONTACT_TOL_MM:
            return reach_hi
        reach_hi -= d / m.bound * STEP_SAFETY
    return None


#: first threshold (mm above the margin) of the margin sweep
MARGIN_DELTA_MM = 8.0
#: after a passed test the next threshold grows by GROW (up to MAX_DELTA_MM); after a
#: failed one it shrinks by SHRINK. Measured on the 82 motions the planner certified over
#: seeds 1-20 (replayed side by side): 0.89 s against 1.26 s for the earlier fixed
#: 8 / 2 / 0.5 mm refinement levels (3,429 queries against 5,536), same verdicts.
GROW = 1.25
SHRINK = 2.0
MAX_DELTA_MM = 16.0
#: for a body of radius r (about its reference point) under 50 mm, both thresholds shrink
#: to these fractions of r (r / 6.25 and r / 3.125: 8 and 16 mm at r = 50). A threshold
#: test costs little when the distance is well above it and explodes as the distance
#: nears it (coal must then descend almost every pair of bounding volumes in the band):
#: a ball of 20 mm radius over a 26 mm hole, 16.07 mm from its rim, took 94 s for one
#: test at 16 mm and 1.6 ms at 8; its certified descent 31 s, now 0.4 s.
FIRST_DELTA_PER_RADIUS = 1.0 / 6.25
MAX_DELTA_PER_RADIUS = 1.0 / 3.125
#: passed tests the native sweep makes between two looks at the deadline
NATIVE_PASSES = 64


def sweep_deltas(radius: float) -> tuple[float, float]:
    """The margin sweep's first and largest threshold (mm above the margin) for a body of
    ``radius`` mm: 8 and 16 mm, or r / 6.25 and r / 3.125 below r = 50 (at least 1e-3)."""
    r = max(float(radius), 0.0)
    first = max(min(MARGIN_DELTA_MM, FIRST_DELTA_PER_RADIUS * r), 1e-3)
    return first, max(min(MAX_DELTA_MM, MAX_DELTA_PER_RADIUS * r), first)


def _margin_sweep(
    m: MotionCurve,
    clear_by: Callable[[Array, float], tuple[bool, float]],
    margin: float,
    max_queries: int,
    slack: float = 0.0,
    deadline: float | None = None,
    native: Any = None,
) -> float | None:
    """Sweep [0, 1] left to right with threshold tests of an adaptive size.

    With certified reach r and threshold margin + delta, the test sits at
    c = r + rho (rho = (delta - slack) / B): if the distance at c is at least
    margin + delta (or the backend's larger lower bound lb), every pose within
    (lb - slack - margin) / B of c is clear by the margin, which covers [r, c + that].
    ``slack`` (mm) is the error allowed in the backend's verdicts. delta starts at the
    first of ``sweep_deltas`` (of the world's body radius); a passed test grows it by
    GROW (up to the second), a failed one shrinks it by SHRINK; a colliding
    test pose, delta near the contact tolerance, the query budget or the deadline ends
    the sweep (the budget is looked at after a failed test, the deadline after every
    test: a passed one can take long where the distance is just above its threshold).
    ``native`` (a ``geometry.collision.native.NativeSweep`` of ``clear_by``'s
    backend, for a ``StraightMotion``) runs the passed tests in native code, the same
    poses, tests and arithmetic; the rest stays here.
    Returns the failing s or None (certified).
    """
    if m.bound == 0.0:
        m.queries += 1
        ok, _ = clear_by(m.a, margin + slack + CONTACT_TOL_MM)
        return None if ok else 0.0
    floor = max(CONTACT_TOL_MM, 2.0 * slack)
    first, largest = sweep_deltas(m.world.radius)
    delta = min(first, max(m.bound / 2.0, 1e-3))
    reach = 0.0
    while reach < 1.0:
        if native is not None:
            code, c, reach, delta, pose = _native_tests(
                native, m, margin, slack, reach, delta, largest
            )
            if code == 0:
                return None
            if code == 3:  # NATIVE_PASSES passed: the deadline is looked at between chunks
                if _past(deadline):
                    return reach
                continue
            if code == 1:  # the test at c failed (delta shrunk): as below
                if m.collides(c, pose) or delta <= floor or _spent(m, max_queries, deadline):
                    return c
                continue
            native = None  # near the bench: the hull's test is numpy's, so on in Python
        c = min(reach + (delta - slack) / m.bound * STEP_SAFETY, 1.0)
        pose = m.pose(c)
        m.queries += 1
        m.checks += 1
        ok, lb = clear_by(pose, margin + delta)
        if ok:
            lb = max(lb, margin + delta) - slack
            m.min_clearance = min(m.min_clearance, lb)
            reach = c + (lb - margin) / m.bound * STEP_SAFETY
            delta = min(delta * GROW, largest)
            if reach < 1.0 and _past(deadline):
                return reach
            continue
        delta /= SHRINK
        if m.collides(c, pose) or delta <= floor or _spent(m, max_queries, deadline):
            return c
    return None


def _native_tests(
    native: Any,
    m: StraightMotion,
    margin: float,
    slack: float,
    reach: float,
    delta: float,
    largest: float,
) -> tuple[int, float, float, float, Any]:
    """``_margin_sweep``'s tests from (reach, delta) in native code, until the motion is
    certified (code 0), a test fails (1: its s and pose, delta shrunk), a pose is near
    the bench (2: reach and delta as they were, that test not made) or NATIVE_PASSES tests
    passed (3: for a look at the deadline; reach and delta to go on from), delta up to
    ``largest``; the counters of ``m`` and the world's ``margin_checks`` updated:
    (code, c, reach, delta, pose)."""
    code, c, reach, delta, queries, m.min_clearance, pose = native.run(
        (m.a, m.b, m._ca, m._cb),
        (m.bound, margin, slack),
        (STEP_SAFETY, GROW, SHRINK, largest, NATIVE_PASSES),
        (reach, delta, m.min_clearance),
    )
    m.queries += queries
    m.checks += queries
    m.world.stats["margin_checks"] += queries
    return code, c, reach, delta, pose
