"""Our planner on an OMPL.app problem, to a certified path.

The problem is the cfg's: the world of ``geometry.omplapp_world`` (robot frame = OMPL.app's
recentred frame, OMPL's interpolation), the cfg's start and goal, its volume bounding the
robot frame's origin as OMPL.app's bounds do. The planner runs with the options ``make
plan`` gives a problem that sets none: its defaults, the lengths scaled to the robot and
the workspace (``our_options``: the one place where the suite chooses them), seeded, with
the run's time limit. Its time is the time to the first *certified* path.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

from numpy.typing import ArrayLike

from planner.options import PlannerOptions


def our_options(
    seed: int, time_limit: float, radius: float, lo: ArrayLike, hi: ArrayLike
) -> PlannerOptions:
    """The options the suite gives our planner: its defaults with the lengths derived from
    the body's ``radius`` and the bounds ``lo``..``hi`` as ``make plan`` derives them for a
    problem that gives none (``planner.scale_defaults``), seeded, with the time limit."""
    from planner.scale_defaults import Scale, derive

    base = replace(PlannerOptions(), seed=int(seed), time_limit=float(time_limit))
    return derive(base, frozenset(), Scale.of(radius, lo, hi)).planner


def run_ours(world: Any, problem: Any, seed: int, time_limit: float) -> dict[str, Any]:
    """Plan ``problem`` (``geometry.omplapp.OmplAppProblem``) in ``world`` with our planner;
    returns status, solved, time_s (to the certified path), time_to_path_s (to the first,
    uncertified one), checks (discrete pose checks), graph_states, iterations and the
    path (N, 7) or None."""
    from planner.pipeline import certify_options
    from planner.rrt import solve
    from planner.se3 import SE3Space

    space = SE3Space(world.reference_point, world.radius, problem.bounds_min, problem.bounds_max)
    opts = our_options(seed, time_limit, space.radius, space.lo, space.hi)
    res = solve(
        world,
        space,
        problem.start_state,
        problem.goal_state,
        opts,
        certify=certify_options(),
    )
    counts = dict(res.counts)
    return {
        "status": "Exact solution" if res.solved else "Timeout",
        "solved": bool(res.solved),
        "time_s": float(res.time_to_certified_s if res.solved else res.elapsed_s),
        "time_to_path_s": res.time_to_path_s,
        "checks": int(counts.get("discrete_checks", 0)),
        "graph_states": int(
            counts.get("start_tree_vertices", 0) + counts.get("goal_tree_vertices", 0)
        ),
        "iterations": int(res.iterations),
        "path": res.path if res.solved else None,
        "counts": counts,
    }


__all__ = ["our_options", "run_ours"]
