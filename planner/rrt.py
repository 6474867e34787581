"""The search loop: a planner variant (``planner.variants``) over the shared core
(``planner.search.Search``) until a certified path, the iteration limit or the time limit.

Both built-in variants grow trees of poses (``planner.graph.Tree``) with exact nearest
neighbours (``planner.nn``), the local controller (``planner.steer``) and a motion
validator (``planner.motion``); a returned path is certified edge by edge.

Runs are deterministic for a seed: the only clock use is the time limit.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from planner.graph import Tree
from planner.options import PlannerOptions
from planner.se3 import SE3Space
from planner.search import Search
from planner.validity import CertifyOptions, WorldLike
from planner.variants import VARIANTS

__all__ = ["PlannerOptions", "PlanResult", "Progress", "solve"]


@dataclass(frozen=True)
class Progress:
    """A snapshot handed to the progress callback."""

    iterations: int
    start_tree: int
    goal_tree: int
    checks: int
    certify_calls: int
    elapsed_s: float


@dataclass
class PlanResult:
    """What a planner run produced. ``path`` is certified edge by edge when ``solved``."""

    solved: bool
    path: NDArray[np.float64] | None
    start_tree: Tree
    goal_tree: Tree
    iterations: int
    time_to_path_s: float | None
    time_to_certified_s: float | None
    elapsed_s: float
    counts: dict[str, int] = field(default_factory=dict)
    min_clearance_mm: float = float("inf")
    first_raw_path: NDArray[np.float64] | None = None


def solve(
    world: WorldLike,
    space: SE3Space,
    start: ArrayLike,
    goal: ArrayLike,
    opts: PlannerOptions,
    progress: Callable[[Progress], None] | None = None,
    progress_every: int = 25,
    certify: CertifyOptions | None = None,
) -> PlanResult:
    """Plan from ``start`` to ``goal`` (both free poses) with the variant ``opts.planner``.

    Stops at the first certified path, at ``opts.max_iterations`` or at ``opts.time_limit``
    seconds. ``progress`` is called every ``progress_every`` iterations. ``certify`` holds
    the options of every certified check (e.g. ``CertifyOptions.after_discrete``).
    """
    start = np.asarray(start, dtype=np.float64)
    goal = np.asarray(goal, dtype=np.float64)
    t0 = time.perf_counter()
    s = Search(world, space, start, goal, opts, certify, started=t0)
    step = VARIANTS[opts.planner].step
    it = 0
    while it < opts.max_iterations:
        if time.perf_counter() - t0 > opts.time_limit:
            break
        it += 1
        if opts.escape and it == opts.escape_after + 1:
            # a tight start (or goal) that random sampling has not got out of yet
            for k in (0, 1):
                s.add_escape_chains(k)
        if progress is not None and it % progress_every == 0:
            m = s.motion
            progress(
                Progress(
                    it,
                    len(s.trees[0]),
                    len(s.trees[1]),
                    m.discrete_checks,
                    m.certify_calls,
                    time.perf_counter() - t0,
                )
            )
        if step(s, it):
            break
    elapsed = time.perf_counter() - t0
    solved = s.path is not None
    return PlanResult(
        solved=solved,
        path=s.path,
        start_tree=s.trees[0],
        goal_tree=s.trees[1],
        iterations=it,
        time_to_path_s=s.time_to_path,
        time_to_certified_s=elapsed if solved else None,
        elapsed_s=elapsed,
        counts=s.counts(it),
        min_clearance_mm=s.motion.min_clearance,
        first_raw_path=s.first_raw_path,
    )
