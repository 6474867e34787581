"""Our rows of ``make bench``: the default planner (``ours``) and the OR-parallel race.

Both run the planner exactly as ``make plan`` does (``planner.pipeline.prepare`` and
``run``: plan from ``plan_start``, the release's (or its lift-off's) free end, to the
approach pose,
shortcut, add the release and set-down segments, re-certify), with the seed and time
limit of the run. The benchmark's task is read from the same ``Setup``
(:func:`bench_problem_from_file`), so it follows whatever release and goal the pipeline
resolves, and OMPL gets the very same start, goal and set-down. Times start from the
planner's own: its first path from ``plan_start`` to the approach pose (before lazy
certification) and its first certified one; the set-down is then charged as for every
planner (:func:`benchmarks.race.common.record_task`), and the benchmark re-certifies the
returned paths with the same check it applies to OMPL's.
"""

from __future__ import annotations

import os
import time
from dataclasses import asdict, is_dataclass
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.race.common import BenchProblem, empty_run, path_lengths, record_task


def _prepare(problem_file: str, seed: int | None = None, time_limit: float | None = None) -> Any:
    from planner.pipeline import prepare
    from planner.problem import apply_overrides, load_problem

    problem = apply_overrides(load_problem(problem_file), seed=seed, time_limit=time_limit)
    return prepare(problem)


def _prefix(setup: Any) -> Any:
    """The poses the pipeline puts before ``plan_start`` (the start and the release)."""
    from planner.pipeline import full_path

    return full_path(setup, setup.plan_start[None, :], with_goal=False)[:-1]


def _plan_goal(setup: Any) -> Any:
    """Where the pipeline's planner plans to: the approach pose, else the goal."""
    return setup.approach if setup.approach is not None else setup.goal


def bench_problem_from_file(problem_file: str) -> BenchProblem:
    """The shared benchmark task of a planner problem file, as ``make plan`` resolves it
    (``planner.pipeline.prepare``): start, release, ``plan_start``, approach and goal."""
    setup = _prepare(problem_file)
    world = setup.world
    release = setup.release
    return BenchProblem(
        scene=str(Path(setup.problem.scene).resolve()),
        moving=setup.problem.moving,
        problem_file=str(Path(problem_file).resolve()),
        start_pose=[float(v) for v in setup.start],
        prefix=_prefix(setup).tolist(),
        plan_start=[float(v) for v in setup.plan_start],
        plan_goal=[float(v) for v in _plan_goal(setup)],
        goal_pose=[float(v) for v in setup.goal],
        # as planner.pipeline.post_process: the release segment is not re-certified
        flagged_segments=1 if release is not None else 0,
        bounds_low=[float(v) for v in setup.space.lo],
        bounds_high=[float(v) for v in setup.space.hi],
        reference_point=[float(v) for v in world.reference_point],
        radius=float(world.radius),
        discrete_step_mm=float(setup.problem.planner.resolution),
        release=release.to_json() if release is not None else {},
    )


def ours_config() -> dict[str, Any]:
    """Our default planner options (from ``planner.rrt.PlannerOptions``)."""
    from planner.rrt import PlannerOptions

    return {
        "options": PlannerOptions().to_json(),
        "parallel_k": int(os.environ.get("SM465_BENCH_PARALLEL_K", "2")),
    }


def _check_same_problem(problem: BenchProblem, setup: Any) -> None:
    """The planner must solve the very problem OMPL gets; refuse to bench anything else."""
    if len(problem.prefix) != len(_prefix(setup)):
        raise ValueError("benchmark problem and planner setup differ in the release poses")
    for name, a, b in (
        ("start", problem.start_pose, setup.start),
        ("release poses", problem.prefix, _prefix(setup)),
        ("planning start", problem.plan_start, setup.plan_start),
        ("planning goal", problem.plan_goal, _plan_goal(setup)),
        ("goal", problem.goal_pose, setup.goal),
        ("bounds low", problem.bounds_low, setup.space.lo),
        ("bounds high", problem.bounds_high, setup.space.hi),
        ("reference point", problem.reference_point, setup.world.reference_point),
    ):
        if not np.allclose(np.asarray(a, float), np.asarray(b, float), atol=1e-9):
            raise ValueError(f"benchmark problem and planner setup differ in the {name}")


def run_ours(
    problem: BenchProblem, world: Any, planner: str, seed: int, time_limit: float
) -> dict[str, Any]:
    """Run ``ours`` or ``ours-parallel`` on ``problem`` and return a run record.

    ``world`` is unused for the planning itself (the pipeline loads its own from the same
    scene) but does the benchmark's independent re-certification.
    """
    if problem.problem_file is None:
        raise ValueError("our planner needs the problem file (problem.json has none)")
    setup = _prepare(problem.problem_file, seed=seed, time_limit=time_limit)
    _check_same_problem(problem, setup)
    run = empty_run(planner, seed)
    run["planned_from"] = setup.plan_start.tolist()
    run["planned_to"] = _plan_goal(setup).tolist()
    stats0 = dict(setup.world.stats)
    t0 = time.perf_counter()
    if planner == "ours":
        from planner.pipeline import run as pipeline_run

        outcome = pipeline_run(setup)
        run.update(_outcome_fields(setup, outcome))
    elif planner == "ours-parallel":
        run.update(_run_parallel(setup, seed, time_limit))
        outcome = run.pop("_outcome", None)
    else:
        raise ValueError(f"unknown planner {planner!r}")
    run["run_s"] = time.perf_counter() - t0
    run["world_stats"] = {
        k: setup.world.stats.get(k, 0) - stats0.get(k, 0) for k in setup.world.stats
    }
    first = run.pop("_first", None)
    if first is not None:
        run["first_path_length_mm"], run["first_path_rotation_deg"] = path_lengths(
            first, np.asarray(problem.reference_point, dtype=np.float64)
        )
    raw = run.pop("_raw", None)
    short = run.pop("_short", None)
    if raw is None or short is None:
        run["solved"] = False
        run["time_to_certified_s"] = None
        run["certified"] = False
        return run
    # The planner's times cover its middle; the set-down is charged as for OMPL. A path
    # our re-check refuses has no certified time, whatever the planner said.
    record_task(run, problem, world, raw, short, run["time_to_path_s"], run["time_to_certified_s"])
    del outcome
    return run


def _outcome_fields(setup: Any, outcome: Any) -> dict[str, Any]:
    """Run-record fields of a ``planner.pipeline.Outcome``."""
    res = outcome.result
    counts = dict(res.counts)
    fields: dict[str, Any] = {
        "solved": bool(res.solved and outcome.path is not None),
        "time_to_path_s": res.time_to_path_s,
        "time_to_certified_s": res.time_to_certified_s if res.solved else None,
        "checks": counts.get("discrete_checks"),
        "vertices": counts.get("start_tree_vertices", 0) + counts.get("goal_tree_vertices", 0),
        "iterations": res.iterations,
        "planner_counts": counts,
        "planner_timings": dict(outcome.timings),
        "planner_min_clearance_mm": outcome.min_clearance_mm,
    }
    if outcome.shortcut_stats is not None:
        st = outcome.shortcut_stats
        fields["shortcut_stats"] = asdict(st) if is_dataclass(st) else str(st)
    first = getattr(res, "first_raw_path", None)
    if first is not None and len(first) > 1:
        # The tree path as first found, before pre-smoothing and lazy certification
        # (comparable to OMPL's raw path; "length_mm" is the planner's returned path),
        # with the release and set-down segments added as for the returned path.
        from planner.pipeline import full_path

        fields["_first"] = full_path(setup, np.asarray(first, dtype=np.float64))
    fields["_raw"] = outcome.raw_path
    fields["_short"] = outcome.path
    return fields


def _run_parallel(setup: Any, seed: int, time_limit: float) -> dict[str, Any]:
    """The OR-parallel race: k seeds in separate processes, the first certified path wins."""
    from planner.parallel import solve_parallel

    k = int(os.environ.get("SM465_BENCH_PARALLEL_K", "2"))
    outcome = solve_parallel(setup, k=k, seed=seed, time_limit=time_limit)
    fields = _outcome_fields(setup, outcome)
    fields["parallel_k"] = k
    winner = getattr(outcome, "winner_seed", None)
    if winner is not None:
        fields["winner_seed"] = winner
    fields["_outcome"] = outcome
    return fields
