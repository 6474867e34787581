"""An OMPL.app ``.cfg`` as our problem: ``make plan PROBLEM=.../cubicles.cfg``.

The cfg (``geometry.omplapp.read_cfg``) gives the meshes, the start and goal states, the
state bounds and the time limit. OMPL.app's conventions are kept (see
``geometry.omplapp_world``): the scene source is the cfg itself (``geometry.scene_sources``:
bodies ``robot`` and ``env``), the robot's local frame is OMPL.app's robot frame (the
mesh recentred at the mean of its loaded vertices), so a pose in our path files is an
OMPL.app state; the bounds apply to that frame's origin, which is also the
interpolation's reference point (``[world] reference_point = "origin"``); there is no
workbench. OMPL.app's meshes are open triangle soups: the world checks them by their
surfaces (``[world] open_meshes = "surface"``). The planner's lengths are left to the
scale-aware defaults (``planner.scale_defaults``), the time limit is the cfg's.
"""

from __future__ import annotations

import os
from pathlib import Path

from geometry.omplapp import read_cfg
from geometry.scene_sources import ROBOT
from geometry.world_options import OMPLAPP_WORLD
from planner.bounds import BoundsSpec
from planner.goal import GoalSpec
from planner.options import PlannerOptions
from planner.problem import Problem, StartSpec, load_problem
from planner.shortcut import ShortcutOptions
from planner.trajectory import TrajectoryOptions

__all__ = ["load_any_problem", "load_omplapp_problem"]


def load_omplapp_problem(cfg: str | os.PathLike[str]) -> Problem:
    """The Problem of an OMPL.app cfg (InputError naming the file, line and key for a
    bad cfg; the meshes are read when the world is built)."""
    path = Path(cfg)
    p = read_cfg(path)
    planner = PlannerOptions()
    given: frozenset[str] = frozenset()
    if p.time_limit is not None:
        planner = PlannerOptions(time_limit=float(p.time_limit))
        given = frozenset({"time_limit"})
    return Problem(
        source=path,
        scene=path,
        moving=ROBOT,
        start=p.start_state,
        goal=p.goal_state,
        start_spec=StartSpec(),
        goal_spec=GoalSpec(),
        bounds=BoundsSpec(lo=p.bounds_min.copy(), hi=p.bounds_max.copy()),
        planner=planner,
        shortcut=ShortcutOptions(),
        trajectory=TrajectoryOptions(),
        world=OMPLAPP_WORLD,
        planner_given=given,
    )


def load_any_problem(path: str | os.PathLike[str]) -> Problem:
    """A problem file (``planner.problem.load_problem``) or, by its ``.cfg`` suffix, an
    OMPL.app cfg (``load_omplapp_problem``)."""
    if Path(path).suffix.lower() == ".cfg":
        return load_omplapp_problem(path)
    return load_problem(path)
