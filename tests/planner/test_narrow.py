"""Narrow passages end to end on mesh worlds: a peg through a hole of radius 10 (2 mm of
radial clearance), a bar through a slot 1 mm wider than it on each side, a hole closed by
a membrane only the certificate sees; every run bounded by iterations, not a clock."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import pytest
import trimesh

from geometry.collision import CollisionWorld
from geometry.pose import interpolate, quat_to_matrix
from planner.pipeline import certify_options
from planner.problem import rotation_deg_to_quat
from planner.rrt import PlannerOptions, PlanResult, solve
from planner.se3 import SE3Space
from tests.planner.scenes import box, peg, plate_with_holes

LO, HI = [-120.0, -100.0, -100.0], [120.0, 100.0, 100.0]
ACROSS = rotation_deg_to_quat([90.0, 0.0, 0.0])  # the peg's axis along y: across the hole
START = np.concatenate([[-70.0, 0.0, 0.0], ACROSS])
GOAL = np.concatenate([[70.0, 0.0, 0.0], ACROSS])
#: generous: the runs below take 1,000-3,000 iterations
BUDGET = 20_000


def _plan(world: Any, start: np.ndarray, goal: np.ndarray, **kw: Any) -> PlanResult:
    space = SE3Space(world.reference_point, world.radius, LO, HI)
    opts = PlannerOptions(time_limit=600.0, max_iterations=BUDGET, **kw)
    return solve(world, space, start, goal, opts, certify=certify_options())


def _dense(world: Any, path: np.ndarray) -> np.ndarray:
    s = np.linspace(0.0, 1.0, 50)
    ref = world.reference_point
    return np.concatenate(
        [interpolate(a, b, s, ref) for a, b in zip(path[:-1], path[1:], strict=True)]
    )


def _certified(world: Any, path: np.ndarray) -> bool:
    return all(world.motion_is_free(a, b).free for a, b in zip(path[:-1], path[1:], strict=True))


@pytest.fixture(scope="module")
def peg_world() -> CollisionWorld:
    return CollisionWorld.from_meshes(peg(), {"plate": plate_with_holes([(0.0, 0.0, 10.0)])})


@pytest.mark.parametrize("seed", [1, 2])
def test_peg_through_a_hole_of_radius_10(peg_world: CollisionWorld, seed: int) -> None:
    res = _plan(peg_world, START, GOAL, seed=seed)
    assert res.solved and res.path is not None
    np.testing.assert_array_equal(res.path[0], START)
    np.testing.assert_array_equal(res.path[-1], GOAL)
    assert _certified(peg_world, res.path)
    assert res.counts["bridges"] >= 1  # the guide's bridges carried it through


def test_peg_plan_is_deterministic(peg_world: CollisionWorld) -> None:
    a = _plan(peg_world, START, GOAL, seed=3)
    b = _plan(peg_world, START, GOAL, seed=3)
    assert a.solved and b.solved
    np.testing.assert_array_equal(a.path, b.path)
    assert a.counts == {**b.counts, "certify_time_ms": a.counts["certify_time_ms"]}


def test_bar_turns_to_pass_a_tight_slot() -> None:
    # a slot 8 wide and 110 tall; the bar is 6 thick and 100 long, lying along y
    wall = box((10.0, 300.0, 300.0))
    slot = box((30.0, 8.0, 110.0))
    world = CollisionWorld.from_meshes(
        box((6.0, 100.0, 6.0)),
        {"wall": trimesh.boolean.difference([wall, slot], engine="manifold")},
    )
    start = np.array([-70.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
    goal = np.array([70.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
    res = _plan(world, start, goal, seed=1)
    assert res.solved and res.path is not None and _certified(world, res.path)
    # where it crosses the wall the bar stands nearly upright
    crossing = [p for p in _dense(world, res.path) if abs(p[0]) < 3.0]
    assert crossing and all(abs(quat_to_matrix(p[3:7])[2, 1]) > 0.8 for p in crossing)


@dataclass
class _HiddenMembrane:
    """Discrete checks and the guide see ``seen``; the certificate sees ``truth``."""

    seen: CollisionWorld
    truth: CollisionWorld

    def __getattr__(self, name: str) -> Any:
        if name in ("motion_is_free", "clearance", "is_clear_by"):
            return getattr(self.truth, name)
        return getattr(self.seen, name)


def test_a_hole_closed_for_the_certificate_only_is_left_for_another() -> None:
    holes = [(50.0, 0.0, 14.0), (-50.0, 0.0, 11.0)]  # the guide prefers the wider one
    plate = plate_with_holes(holes)
    membrane = box((1.0, 30.0, 30.0), (0.0, 50.0, 0.0))
    seen = CollisionWorld.from_meshes(peg(), {"plate": plate})
    truth = CollisionWorld.from_meshes(peg(), {"plate": plate, "membrane": membrane})
    world = _HiddenMembrane(seen, truth)
    res = _plan(world, START, GOAL, seed=1, guide_after=0, guide_patience=40)
    assert res.solved and res.path is not None
    assert _certified(truth, res.path)
    assert res.counts["certify_failures"] >= 1  # the closed hole was tried and refused
    assert res.counts["reroutes"] >= 1
    dense = _dense(seen, res.path)
    assert np.all(dense[np.abs(dense[:, 0]) < 5.0, 1] < 0.0)  # through the narrow hole


def test_a_world_without_triangles_plans_as_without_the_guide() -> None:
    from tests.planner.fakes import FakeWorld

    world = FakeWorld(visible=[((0.0, 0.0, 0.0), (5.0, 200.0, 30.0))])
    space = SE3Space(world.reference_point, world.radius, [-100.0] * 3, [100.0] * 3)
    a, b = np.r_[-60.0, 0, 0, 1, 0, 0, 0], np.r_[60.0, 0, 0, 1, 0, 0, 0]
    runs = [
        solve(world, space, a, b, PlannerOptions(seed=4, step_size=25.0, guide_after=0, **kw))
        for kw in ({}, {"guide_fraction": 0.0})
    ]
    assert runs[0].solved and runs[1].solved
    np.testing.assert_array_equal(runs[0].path, runs[1].path)
    assert runs[0].counts["passage_poses"] == 0


def test_guided_iterations_start_early_only_when_the_route_is_a_detour() -> None:
    from planner.search import Search

    opts = PlannerOptions(guide_early_after=5, guide_after=50)
    for hole, early in (((0.0, 0.0, 10.0), False), ((75.0, 75.0, 14.0), True)):
        world = CollisionWorld.from_meshes(peg(), {"plate": plate_with_holes([hole])})
        space = SE3Space(world.reference_point, world.radius, LO, HI)
        s = Search(world, space, START, GOAL, opts)
        assert not s.guided(5)
        assert s.guided(6) is early and s.guided(50) is early
        assert s.counts(50)["guided_from"] == (6 if early else 0)
        assert s.guided(51)  # past guide_after: on with any route
        assert s.counts(51)["guided_from"] == (6 if early else 51)
