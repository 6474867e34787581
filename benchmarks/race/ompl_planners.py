"""The OMPL peers of ``make bench``: six geometric planners in OMPL's SE(3) space, untuned.

Planners: every geometric planner of the PyPI ``ompl`` 2.0.1 bindings that returns a
feasible (not an optimised) path: RRTConnect, RRT, KPIECE1, BKPIECE1, LBKPIECE1 and PRM
(the bindings have no EST, SBL, BiTRRT or STRIDE; the asymptotically optimal ones,
RRT*, PRM*, BIT*, FMT*, ..., would spend the whole time limit improving the path).
Each runs with its own defaults: range and projection (SE(3)'s default projection for
the KPIECE family) as OMPL's ``setup`` derives them, RRT's default goal bias 0.05.

Setup (as in issue 6): ``SE3StateSpace`` with the bounds of the problem, the SO(3)
subspace weight set to twice the body radius (OMPL's SO(3) distance is half the rotation
angle, so the SE(3) distance becomes |Δc| + r·Δθ, our displacement bound), a python-fcl
state validity checker over the same meshes (our ``CollisionWorld.is_free``), OMPL's
default discrete motion validator at ``setStateValidityCheckingResolution(0.005)``,
``ou.RNG.setSeed`` per run, and ``PathSimplifier.simplifyMax`` after solving.

Termination, the same for every planner: the solve stops at the first exact solution or
at the time limit, whichever comes first (``plannerOrTerminationCondition`` of
``timedPlannerTerminationCondition`` and ``exactSolnPlannerTerminationCondition``). The
tree planners stop at their first solution anyway; PRM stops when its solution thread
finds a start-goal path that satisfies the optimisation objective, and with the default
objective (path length, cost threshold infinite) any path does, so PRM too returns its
first solution instead of growing its roadmap until the time limit.

The task is the benchmark's (:class:`benchmarks.race.common.BenchProblem`): OMPL plans from
``plan_start`` to ``plan_goal``; the prefix (the exact start and the release) and the
set-down are added around its path as around ours, and the set-down joins the path that
``simplifyMax`` shortens, as it joins ours in our shortcutting. OMPL states are poses of
a frame at the body's reference point (see :mod:`benchmarks.race.common`), so OMPL
interpolates exactly like our certified check and its edges are certified as they are.
Timing (:func:`benchmarks.race.common.record_task`): time to a path is the solve plus the
set-down's discrete check; time to a certified path adds our certification of every
segment of the path (the set-down's included), counted only when all of them pass.

The nanobind bindings print a leak report at interpreter exit, so every solve runs in a
worker process that ends with ``os._exit`` (:mod:`benchmarks.race.worker`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from benchmarks.race.common import BenchProblem, World, body_to_ref_frame, empty_run, record_task

#: Benchmark planner name -> OMPL geometric planner class name (``ompl.geometric``).
OMPL_PLANNERS: dict[str, str] = {
    "ompl-rrtconnect": "RRTConnect",
    "ompl-rrt": "RRT",
    "ompl-kpiece1": "KPIECE1",
    "ompl-bkpiece1": "BKPIECE1",
    "ompl-lbkpiece1": "LBKPIECE1",
    "ompl-prm": "PRM",
}

RESOLUTION = 0.005
_KEEP: list[Any] = []
TERMINATION = "first exact solution or the time limit (plannerOrTerminationCondition)"


def ompl_available() -> tuple[bool, str]:
    """Return (True, version) when the ``ompl`` bindings import, else (False, reason)."""
    try:
        import ompl  # noqa: F401
        from ompl import base  # noqa: F401
    except Exception as exc:  # noqa: BLE001 - any import failure means "not available"
        return False, f"ompl is not importable ({type(exc).__name__}: {exc})"
    try:
        from importlib.metadata import version

        return True, version("ompl")
    except Exception:  # noqa: BLE001
        return True, "unknown"


def so3_weight(radius: float) -> float:
    """The SO(3) subspace weight: twice the body radius about the reference point (mm)."""
    return 2.0 * float(radius)


def make_planner(planner: str, si: Any) -> Any:
    """The OMPL planner object of a benchmark planner name, with OMPL's defaults."""
    from ompl import geometric as og

    if planner not in OMPL_PLANNERS:
        raise ValueError(f"unknown OMPL planner {planner!r}; choose from {sorted(OMPL_PLANNERS)}")
    return getattr(og, OMPL_PLANNERS[planner])(si)


#: the parameter getters of the six planners (each has a subset), read after ``setup``
_SETTINGS = (
    "Range",
    "GoalBias",
    "BorderFraction",
    "FailedExpansionCellScoreFactor",
    "MinValidPathFraction",
    "MaxNearestNeighbors",
    "IntermediateStates",
)


def _planner_settings(p: Any) -> dict[str, Any]:
    """The planner's own parameters as OMPL set them up (its defaults), by name."""
    out = {}
    for name in _SETTINGS:
        getter = getattr(p, f"get{name}", None)
        if getter is not None:
            value = getter()
            out[name[0].lower() + name[1:]] = value if isinstance(value, bool) else float(value)
    return out


def _se3_space(problem: BenchProblem) -> Any:
    """OMPL's SE(3) space over the problem's bounds, SO(3) weight twice the body radius."""
    from ompl import base as ob

    space = ob.SE3StateSpace()
    bounds = ob.RealVectorBounds(3)
    for i in range(3):
        bounds.setLow(i, float(problem.bounds_low[i]))
        bounds.setHigh(i, float(problem.bounds_high[i]))
    space.setBounds(bounds)
    space.setSubspaceWeight(1, so3_weight(problem.radius))
    return space


def _state_to_pose(ref: np.ndarray) -> Callable[[Any], np.ndarray]:
    """The body pose of a reference-frame state (plain floats: this runs per check)."""
    rx, ry, rz = (float(v) for v in ref)

    def to_pose(s: Any) -> np.ndarray:
        q = s.rotation()
        w, x, y, z = q.w, q.x, q.y, q.z
        n = math.sqrt(w * w + x * x + y * y + z * z)
        w, x, y, z = w / n, x / n, y / n, z / n
        ox = s.getX() - (
            (1 - 2 * (y * y + z * z)) * rx + 2 * (x * y - w * z) * ry + 2 * (x * z + w * y) * rz
        )
        oy = s.getY() - (
            2 * (x * y + w * z) * rx + (1 - 2 * (x * x + z * z)) * ry + 2 * (y * z - w * x) * rz
        )
        oz = s.getZ() - (
            2 * (x * z - w * y) * rx + 2 * (y * z + w * x) * ry + (1 - 2 * (x * x + y * y)) * rz
        )
        return np.array([ox, oy, oz, w, x, y, z])

    return to_pose


def _pose_to_state(space: Any, ref: np.ndarray) -> Callable[[Any], Any]:
    """A new state of ``space``: the reference frame of a body pose."""

    def to_state(pose: Any) -> Any:
        st = body_to_ref_frame(pose, ref)
        s = space.allocState()
        s.setXYZ(float(st[0]), float(st[1]), float(st[2]))
        r = s.rotation()
        r.w, r.x, r.y, r.z = (float(v) for v in st[3:7])
        return s

    return to_state


def run_ompl(
    problem: BenchProblem,
    world: World,
    planner: str,
    seed: int,
    time_limit: float,
    resolution: float = RESOLUTION,
    after_solve: Callable[[], None] | None = None,
) -> dict[str, Any]:
    """Solve ``problem`` with one OMPL planner and return a run record (``RUN_FIELDS``).

    Call this once per process, before anything else touches OMPL: the seed must be set
    before OMPL's random number generator starts. ``after_solve`` (profiling) is called
    as soon as the solve returns.
    """
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    ou.RNG.setSeed(int(seed))
    ou.setLogLevel(ou.LogLevel.LOG_WARN)

    run = empty_run(planner, seed)
    ref = np.asarray(problem.reference_point, dtype=np.float64)
    space = _se3_space(problem)
    to_pose, to_state = _state_to_pose(ref), _pose_to_state(space, ref)
    ss = og.SimpleSetup(space)
    # Never freed: the worker ends with os._exit, and freeing a tree of millions of
    # states (LBKPIECE1's, unsolved) takes about as long as growing it did.
    _KEEP.append(ss)
    counter = {"checks": 0}
    is_free = world.is_free

    def valid(s: Any) -> bool:
        counter["checks"] += 1
        return bool(is_free(to_pose(s)))

    ss.setStateValidityChecker(valid)
    si = ss.getSpaceInformation()
    si.setStateValidityCheckingResolution(float(resolution))
    start, goal = to_state(problem.plan_start), to_state(problem.plan_goal)
    ss.setStartAndGoalStates(start, goal)
    run["planned_from"] = to_pose(start).tolist()
    run["planned_to"] = to_pose(goal).tolist()
    p = make_planner(planner, si)
    ss.setPlanner(p)
    ss.setup()
    ptc = ob.plannerOrTerminationCondition(
        ob.timedPlannerTerminationCondition(float(time_limit)),
        ob.exactSolnPlannerTerminationCondition(ss.getProblemDefinition()),
    )

    t0 = time.perf_counter()
    ss.solve(ptc)
    t_path = time.perf_counter() - t0
    if after_solve is not None:
        after_solve()
    run["solved"] = solved = bool(ss.haveExactSolutionPath())
    if solved:
        # Only for solved runs (the summary counts vertices over those): copying an
        # unsolved lazy tree out takes minutes (LBKPIECE1 grows ~200,000 states/s).
        pd = ob.PlannerData(si)
        ss.getPlannerData(pd)
        run["vertices"] = int(pd.numVertices())
    run.update(
        checks=counter["checks"],
        solve_s=t_path,
        ompl_planner=OMPL_PLANNERS[planner],
        ompl_settings=_planner_settings(p),
        ompl_so3_weight=float(space.getSubspaceWeight(1)),
        ompl_max_extent=float(space.getMaximumExtent()),
        ompl_resolution_mm=float(resolution * space.getMaximumExtent()),
    )
    if not solved:
        return run

    path = ss.getSolutionPath()
    raw = problem.full_path([to_pose(s) for s in path.getStates()])
    t1 = time.perf_counter()
    shortened = og.PathGeometric(path)
    if problem.set_down:
        shortened.append(to_state(problem.goal_pose))
    checks_before = counter["checks"]
    # A simplifier without the goal: SimpleSetup's own one cuts the path at the first
    # state in the goal, i.e. it would drop the set-down (for a single goal state the
    # goal adds nothing else to simplifyMax).
    og.PathSimplifier(si).simplifyMax(shortened)
    run["simplify_s"] = time.perf_counter() - t1
    run["simplify_checks"] = counter["checks"] - checks_before
    prefix = np.asarray(problem.prefix, dtype=np.float64).reshape(-1, 7)
    short = np.vstack([prefix, [to_pose(s) for s in shortened.getStates()]])

    record_task(run, problem, world, raw, short, t_path)
    run["first_path_length_mm"] = run["length_mm"]
    run["first_path_rotation_deg"] = run["rotation_deg"]
    return run
