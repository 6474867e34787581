"""The OMPL peers of ``make bench``: RRTConnect and RRT in OMPL's SE(3) space, set up as usual.

Setup (issue 6): ``SE3StateSpace`` with the bounds of the problem, the SO(3) subspace weight
set to twice the body radius (OMPL's SO(3) distance is half the rotation angle, so the SE(3)
distance becomes |Δc| + r·Δθ, our displacement bound), a python-fcl state validity checker
over the same meshes (our ``CollisionWorld.is_free``), OMPL's default discrete motion
validator at ``setStateValidityCheckingResolution(0.005)``, ``ou.RNG.setSeed`` per run, RRT
with goal bias 0.05, and ``PathSimplifier.simplifyMax`` after solving.

OMPL states are poses of a frame at the body's reference point (see
:mod:`scripts.bench_common`), so OMPL interpolates exactly like our certified check and its
edges are certified as they are. OMPL cannot start in contact: it starts at the free end of
our release segment, and the release segment is prepended to its path (flagged, as ours).

The nanobind bindings print a leak report at interpreter exit, so every solve runs in a
worker process that ends with ``os._exit`` (:mod:`scripts.bench_worker`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from scripts.bench_common import BenchProblem, World, empty_run, record_paths

#: Benchmark planner name -> OMPL geometric planner class name.
OMPL_PLANNERS: dict[str, str] = {"ompl-rrtconnect": "RRTConnect", "ompl-rrt": "RRT"}

RESOLUTION = 0.005
GOAL_BIAS = 0.05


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


def run_ompl(
    problem: BenchProblem,
    world: World,
    planner: str,
    seed: int,
    time_limit: float,
    resolution: float = RESOLUTION,
    goal_bias: float = GOAL_BIAS,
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
    rx, ry, rz = (float(v) for v in ref)

    space = ob.SE3StateSpace()
    bounds = ob.RealVectorBounds(3)
    for i in range(3):
        bounds.setLow(i, float(problem.bounds_low[i]))
        bounds.setHigh(i, float(problem.bounds_high[i]))
    space.setBounds(bounds)
    space.setSubspaceWeight(1, so3_weight(problem.radius))

    ss = og.SimpleSetup(space)
    counter = {"checks": 0}
    is_free = world.is_free

    def state_to_pose(s: Any) -> np.ndarray:
        """Body pose of a reference-frame state (plain floats: this runs per check)."""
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

    def valid(s: Any) -> bool:
        counter["checks"] += 1
        return bool(is_free(state_to_pose(s)))

    ss.setStateValidityChecker(valid)
    si = ss.getSpaceInformation()
    si.setStateValidityCheckingResolution(float(resolution))

    def make_state(pose: Any) -> Any:
        from scripts.bench_common import body_to_ref_frame

        st = body_to_ref_frame(pose, ref)
        s = space.allocState()
        s.setXYZ(float(st[0]), float(st[1]), float(st[2]))
        r = s.rotation()
        r.w, r.x, r.y, r.z = (float(v) for v in st[3:7])
        return s

    start = make_state(problem.release_end)
    goal = make_state(problem.goal_pose)
    ss.setStartAndGoalStates(start, goal)
    if planner == "ompl-rrtconnect":
        p = og.RRTConnect(si)
    elif planner == "ompl-rrt":
        p = og.RRT(si)
        p.setGoalBias(float(goal_bias))
    else:
        raise ValueError(f"unknown OMPL planner {planner!r}; choose from {sorted(OMPL_PLANNERS)}")
    ss.setPlanner(p)
    ss.setup()

    t0 = time.perf_counter()
    ss.solve(float(time_limit))
    t_path = time.perf_counter() - t0
    if after_solve is not None:
        after_solve()
    solved = bool(ss.haveExactSolutionPath())
    pd = ob.PlannerData(si)
    ss.getPlannerData(pd)
    run["vertices"] = int(pd.numVertices())
    run["checks"] = counter["checks"]
    run["solved"] = solved
    run["ompl_so3_weight"] = float(space.getSubspaceWeight(1))
    run["ompl_range"] = float(p.getRange())
    run["ompl_max_extent"] = float(space.getMaximumExtent())
    run["ompl_resolution_mm"] = float(resolution * space.getMaximumExtent())
    if not solved:
        return run
    run["time_to_path_s"] = t_path

    path = ss.getSolutionPath()
    raw = np.array([state_to_pose(s) for s in path.getStates()])
    start_pose = np.asarray(problem.start_pose, dtype=np.float64)
    raw_full = np.vstack([start_pose, raw])
    t1 = time.perf_counter()
    shortened = og.PathGeometric(path)
    checks_before = counter["checks"]
    ss.getPathSimplifier().simplifyMax(shortened)
    run["simplify_s"] = time.perf_counter() - t1
    run["simplify_checks"] = counter["checks"] - checks_before
    short = np.array([state_to_pose(s) for s in shortened.getStates()])
    short_full = np.vstack([start_pose, short])

    cert = record_paths(run, world, raw_full, short_full, ref, skip_first=True)
    run["first_path_length_mm"] = run["length_mm"]
    run["first_path_rotation_deg"] = run["rotation_deg"]
    run["time_to_certified_s"] = t_path + cert.seconds if cert.certified else None
    return run
