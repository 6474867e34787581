"""Path shortening by random and partial shortcuts, each new edge certified.

Deterministic for a seed: a fixed number of attempts, no clock, and a query budget for
each certificate (a shortcut is optional; one that passes an obstacle closely along a long
stretch could otherwise spend up to the certificate's 200,000 queries: one on the SM-465,
seed 9, took 16,488, minutes on a loaded machine). A *random* shortcut joins two waypoints
i < j directly; a *partial* shortcut joins a point inside segment i to a point inside
segment j (the kept pieces of segments i and j are sub-motions of certified
motions, so they are free too: the same poses, re-parameterised). A shortcut is kept only
when it is shorter under the metric, passes a discrete check and then the certified check.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from geometry.schema import MAX_LENGTH_MM, Integer, Number, check_fields, option, to_table
from planner.motion import MotionValidator
from planner.se3 import SE3Space

__all__ = ["ShortcutOptions", "ShortcutStats", "shortcut", "path_length", "MAX_SHORTCUTS"]

#: the most shortcut attempts an option may ask for (each may certify a motion)
MAX_SHORTCUTS = 100_000


@dataclass(frozen=True)
class ShortcutOptions:
    """Shortcutting (``[shortcut]`` of a problem file), each option declared once
    (``geometry.schema``)."""

    iterations: int = option(
        "iterations",
        60,
        Integer(0, MAX_SHORTCUTS, hi_open=False),
        help="shortcut attempts (a fixed number, no clock: runs are deterministic)",
    )
    partial_fraction: float = option(
        "partial_fraction",
        0.5,
        Number(0.0, 1.0),
        help="share of partial shortcuts (between points inside segments) against "
        "waypoint-to-waypoint ones",
    )
    min_gain: float = option(
        "min_gain_mm",
        1.0,
        Number(0.0, MAX_LENGTH_MM),
        unit="mm",
        help="a shortcut is kept only when it shortens the path by more than this",
    )
    budget: int = option(
        "budget",
        2000,
        Integer(1, 10_000_000, hi_open=False),
        help="distance queries one shortcut's certificate may spend (past it the shortcut "
        "is refused, as a failed one: a shortcut grazing an obstacle along a long stretch "
        "could otherwise spend up to the certificate's 200,000)",
    )

    def __post_init__(self) -> None:
        check_fields(self)

    def to_json(self) -> dict[str, Any]:
        """plan.json's ``options.shortcut``: the problem-file table."""
        return to_table(self)


@dataclass
class ShortcutStats:
    """Attempts, accepted shortcuts and certification calls spent."""

    attempts: int = 0
    accepted: int = 0
    certify_calls: int = 0


def path_length(space: SE3Space, path: NDArray[np.float64]) -> float:
    """Sum of the metric lengths (mm) of the path's segments."""
    return float(sum(space.distance(path[i], path[i + 1]) for i in range(len(path) - 1)))


def _seg_lengths(space: SE3Space, path: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.array([space.distance(path[i], path[i + 1]) for i in range(len(path) - 1)])


def shortcut(
    path: NDArray[np.float64],
    space: SE3Space,
    motion: MotionValidator,
    rng: np.random.Generator,
    opts: ShortcutOptions = ShortcutOptions(),
) -> tuple[NDArray[np.float64], ShortcutStats]:
    """Shorten ``path`` (its first and last poses fixed); every new edge is certified."""
    path = np.array(path, dtype=np.float64)
    stats = ShortcutStats()
    for _ in range(opts.iterations):
        n = len(path)
        if n < 3:
            break
        stats.attempts += 1
        lens = _seg_lengths(space, path)
        cum = np.concatenate([[0.0], np.cumsum(lens)])
        if rng.random() < opts.partial_fraction:
            # two points along the path by arc length
            u = np.sort(rng.random(2)) * cum[-1]
            ia = int(np.clip(np.searchsorted(cum, u[0], side="right") - 1, 0, n - 2))
            ib = int(np.clip(np.searchsorted(cum, u[1], side="right") - 1, 0, n - 2))
            if ia == ib:
                continue
            ta = (u[0] - cum[ia]) / lens[ia] if lens[ia] > 0 else 0.0
            tb = (u[1] - cum[ib]) / lens[ib] if lens[ib] > 0 else 0.0
            pa = path[ia] if ta <= 0 else space.interpolate(path[ia], path[ia + 1], ta)
            pb = path[ib + 1] if tb >= 1 else space.interpolate(path[ib], path[ib + 1], tb)
            old = (cum[ib] + tb * lens[ib]) - (cum[ia] + ta * lens[ia])
            head = list(path[: ia + 1]) + ([pa] if ta > 0 else [])
            tail = ([pb] if tb < 1 else []) + list(path[ib + 1 :])
        else:
            i, j = np.sort(rng.choice(n, size=2, replace=False))
            if j - i < 2:
                continue
            pa, pb = path[i], path[j]
            old = cum[j] - cum[i]
            head = list(path[: i + 1])
            tail = list(path[j:])
        d = space.distance(pa, pb)
        if d > old - opts.min_gain:
            continue
        if not motion.discrete(pa, pb, d):
            continue
        stats.certify_calls += 1
        if not motion.certify(pa, pb, opts.budget).free:
            continue
        path = np.array(head + tail)
        stats.accepted += 1
    return path, stats
