"""The Python-checker OMPL peer: OMPL's PyPI bindings planning an OMPL.app problem.

Set up as OMPL.app sets up a rigid-body problem, but with the validity check in Python:
``SE3StateSpace`` bounded by the cfg's volume, a state valid when it satisfies the bounds
and the robot placed there is free (``CollisionWorld.is_free``: python-fcl on the same
meshes), OMPL's ``DiscreteMotionValidator`` at the default resolution (1 % of the space's
maximum extent), the planner default-constructed, ``ou.RNG.setSeed`` before any OMPL
object. A state is the pose of OMPL.app's robot frame, which is the world's moving frame
(``geometry.omplapp_world``): no conversion. The solve stops at the first exact solution
(or the time limit) and the raw path is returned unsimplified, as the C++ runner does.

Call ``run_py`` once per process: OMPL's generator is seeded once, before it first draws.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from benchmarks.suite.spec import PY_PLANNERS


def run_py(world: Any, problem: Any, planner: str, seed: int, time_limit: float) -> dict[str, Any]:
    """Plan ``problem`` (a ``geometry.omplapp.OmplAppProblem``) in ``world`` with the PyPI
    planner ``planner`` (a ``PY_PLANNERS`` name); returns status, solved, time_s (to the
    first exact path), checks, graph_states, the path (N, 7) or None and OMPL's length."""
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    if planner not in PY_PLANNERS:
        raise ValueError(f"unknown PyPI OMPL planner {planner!r} (known: {PY_PLANNERS})")
    ou.RNG.setSeed(int(seed))
    ou.setLogLevel(ou.LogLevel.LOG_WARN)
    space = ob.SE3StateSpace()
    bounds = ob.RealVectorBounds(3)
    for i in range(3):
        bounds.setLow(i, float(problem.bounds_min[i]))
        bounds.setHigh(i, float(problem.bounds_max[i]))
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)
    si = ss.getSpaceInformation()
    checks = [0]
    is_free = world.is_free

    def pose_of(s: Any) -> np.ndarray:
        q = s.rotation()
        return np.array([s.getX(), s.getY(), s.getZ(), q.w, q.x, q.y, q.z])

    def valid(s: Any) -> bool:
        checks[0] += 1
        return bool(space.satisfiesBounds(s)) and bool(is_free(pose_of(s)))

    ss.setStateValidityChecker(valid)

    def state_of(pose: np.ndarray) -> Any:
        s = space.allocState()
        s.setXYZ(float(pose[0]), float(pose[1]), float(pose[2]))
        r = s.rotation()
        r.w, r.x, r.y, r.z = (float(v) for v in pose[3:7])
        return s

    ss.setStartAndGoalStates(state_of(problem.start_state), state_of(problem.goal_state))
    ss.setPlanner(getattr(og, planner)(si))
    ss.setup()
    t0 = time.perf_counter()
    status = ss.solve(float(time_limit))
    elapsed = time.perf_counter() - t0
    solved = bool(ss.haveExactSolutionPath())
    data = ob.PlannerData(si)
    ss.getPlannerData(data)
    path = None
    length = None
    if solved:
        geometric = ss.getSolutionPath()
        path = np.array([pose_of(s) for s in geometric.getStates()])
        length = float(geometric.length())
    return {
        "status": "Exact solution" if solved else _status_name(status),
        "solved": solved,
        "time_s": elapsed,
        "checks": checks[0],
        "graph_states": int(data.numVertices()),
        "path": path,
        "ompl_length": length,
        "longest_valid_segment": float(si.getStateValidityCheckingResolution())
        * float(space.getMaximumExtent()),
    }


def _status_name(status: Any) -> str:
    """OMPL's status text of a solve that found no exact path ("Timeout" and the like)."""
    text = str(status)
    return {"timeout": "Timeout", "approximate solution": "Approximate solution"}.get(
        text.lower(), "Timeout" if "TIMEOUT" in text.upper() else text
    )


__all__ = ["run_py"]
