"""Motion validation: discrete checks at a resolution while growing, certified checks for paths.

``discrete`` checks poses along a -> b so that no body point moves more than
``resolution`` mm between checked poses; it is fast but not a proof. ``certify`` calls the
world's certified (tunnelling-free) ``motion_is_free``. The planner's edge policy
(``PlannerOptions.edge_policy``) picks which one guards tree edges; every edge of a
returned path is certified either way.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike

from planner.se3 import SE3Space
from planner.validity import CertifyOptions, MotionResult, WorldLike

__all__ = ["MotionValidator", "bisection_order"]


@lru_cache(maxsize=512)
def bisection_order(n: int) -> tuple[int, ...]:
    """Indices 1..n (pose k at s = k/n): the end first, then coarse-to-fine midpoints."""
    order = [n]
    seen = {0, n}
    queue = [(0, n)]
    while queue:
        nxt = []
        for lo, hi in queue:
            if hi - lo < 2:
                continue
            mid = (lo + hi) // 2
            if mid not in seen:
                seen.add(mid)
                order.append(mid)
            nxt.append((lo, mid))
            nxt.append((mid, hi))
        queue = nxt
    return tuple(order)


@dataclass
class MotionValidator:
    """Discrete and certified motion checks over a world, with counters; ``certify_options``
    holds the options of every certified check."""

    world: WorldLike
    space: SE3Space
    resolution: float
    certify_options: CertifyOptions = field(default_factory=CertifyOptions)
    discrete_checks: int = field(default=0, init=False)
    certify_calls: int = field(default=0, init=False)
    certify_failures: int = field(default=0, init=False)
    certify_distance_queries: int = field(default=0, init=False)
    certify_time_s: float = field(default=0.0, init=False)
    min_clearance: float = field(default=np.inf, init=False)

    def n_steps(self, dist: float) -> int:
        """Number of checked poses for a motion of body displacement ``dist`` (mm)."""
        return max(1, math.ceil(dist / self.resolution - 1e-9))

    def discrete(
        self,
        a: ArrayLike,
        b: ArrayLike,
        dist: float | None = None,
        ca: ArrayLike | None = None,
        cb: ArrayLike | None = None,
        end_known_free: bool = False,
    ) -> bool:
        """True when every checked pose of a -> b (a excluded) is free, bisection order.

        ``dist`` (the metric distance) and the end centres ``ca``/``cb`` may be passed in;
        ``end_known_free`` skips the check of b (a tree vertex, checked when it was added).
        """
        d = self.space.distance(a, b, ca, cb) if dist is None else dist
        checker = getattr(self.world, "native_checker", None)
        if checker is not None:  # the same poses, verdicts and counts in native code
            n = self.n_steps(d)
            if n <= checker.max_steps:
                free, checked = checker.motion_free(a, b, ca, cb, n, end_known_free)
                self.discrete_checks += checked
                return free
        is_free = self.world.is_free
        if not end_known_free:
            self.discrete_checks += 1
            if not is_free(b):  # the end first: most failing motions fail there
                return False
        n = self.n_steps(d)
        if n == 1:
            return True
        # each pose when its turn comes (most failing motions fail at the first ones)
        poses = self.space.motion_samples(a, b, n, ca, cb)
        for k in bisection_order(n)[1:]:
            self.discrete_checks += 1
            if not is_free(poses.pose(k)):
                return False
        return True

    def certify(self, a: ArrayLike, b: ArrayLike, budget: int | None = None) -> MotionResult:
        """The world's certified check of a -> b; records counters and the minimum clearance.

        ``budget`` caps the check's distance queries (``max_queries``): past it the motion
        counts as not certified. Used for optional motions (shortcuts), never for tree edges.
        """
        import time

        kwargs = self.certify_options.with_budget(budget).kwargs()
        t0 = time.perf_counter()
        res = self.world.motion_is_free(a, b, **kwargs)
        self.certify_time_s += time.perf_counter() - t0
        self.certify_calls += 1
        self.certify_distance_queries += int(getattr(res, "distance_queries", 0))
        if res.free:
            self.min_clearance = min(self.min_clearance, float(res.min_clearance))
        else:
            self.certify_failures += 1
        return res
