"""RRT-Connect and RRT over the planner's parts: solved paths, lazy certification, policies."""

from __future__ import annotations

import numpy as np
import pytest

from planner.rrt import PlannerOptions, solve
from planner.se3 import SE3Space
from tests.planner.fakes import FakeWorld

START = np.array([-80.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
GOAL = np.array([80.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0])


def _space(world: FakeWorld) -> SE3Space:
    return SE3Space(
        world.reference_point, world.radius, [-100.0, -100.0, -100.0], [100.0, 100.0, 100.0]
    )


def _wall() -> FakeWorld:
    # a wall at x = 0 filling the bounds except a 30 x 30 window around y = 60, z = 0
    return FakeWorld(
        visible=[
            ((0.0, -30.0, 0.0), (5.0, 75.0, 200.0)),  # y < 45
            ((0.0, 150.0, 0.0), (5.0, 75.0, 200.0)),  # y > 75
            ((0.0, 60.0, 115.0), (5.0, 15.0, 100.0)),  # above the window
            ((0.0, 60.0, -115.0), (5.0, 15.0, 100.0)),  # below it
        ]
    )


def _every_edge_free(world: FakeWorld, path: np.ndarray) -> bool:
    return all(world.motion_is_free(path[i], path[i + 1]).free for i in range(len(path) - 1))


@pytest.mark.parametrize("planner", ["rrtconnect", "rrt"])
@pytest.mark.parametrize("policy", ["lazy", "certified"])
def test_solves_and_every_edge_is_certified(planner: str, policy: str) -> None:
    world = _wall()
    opts = PlannerOptions(
        planner=planner,
        edge_policy=policy,
        step_size=25.0,
        resolution=2.0,
        goal_bias=0.2,
        time_limit=30.0,
        seed=4,
    )
    res = solve(world, _space(world), START, GOAL, opts)
    assert res.solved and res.path is not None
    np.testing.assert_array_equal(res.path[0], START)
    np.testing.assert_array_equal(res.path[-1], GOAL)
    assert _every_edge_free(world, res.path)
    assert res.time_to_certified_s is not None and res.time_to_path_s is not None
    assert res.time_to_path_s <= res.time_to_certified_s
    assert res.counts["start_tree_vertices"] >= 1


def test_same_seed_same_path_and_different_seeds_differ() -> None:
    world = _wall()
    opts = PlannerOptions(step_size=25.0, resolution=2.0, seed=9)
    a = solve(world, _space(world), START, GOAL, opts)
    b = solve(world, _space(world), START, GOAL, opts)
    c = solve(
        world, _space(world), START, GOAL, PlannerOptions(step_size=25.0, resolution=2.0, seed=10)
    )
    np.testing.assert_array_equal(a.path, b.path)
    assert a.iterations == b.iterations
    assert a.path.shape != c.path.shape or not np.array_equal(a.path, c.path)


def test_lazy_certification_removes_failing_edges_and_goes_on() -> None:
    # a thin hidden ball on the straight line: the discrete check does not see it, the
    # certified one does; the planner must remove the edge and find another way
    world = FakeWorld(visible=[], hidden=[((0.0, 0.0, 0.0), (0.2, 30.0, 30.0))])
    opts = PlannerOptions(
        planner="rrt", goal_bias=0.5, step_size=200.0, resolution=2.0, seed=2, presmooth=False
    )
    res = solve(world, _space(world), START, GOAL, opts)
    assert res.solved
    assert res.counts["edges_removed"] >= 1 and res.counts["certify_failures"] >= 1
    assert _every_edge_free(world, res.path)
    assert res.first_raw_path is not None and len(res.first_raw_path) == 2  # the direct line


def test_presmoothing_shortens_before_certifying() -> None:
    world = _wall()
    base = dict(step_size=10.0, resolution=2.0, seed=2)
    plain = solve(world, _space(world), START, GOAL, PlannerOptions(presmooth=False, **base))
    smooth = solve(world, _space(world), START, GOAL, PlannerOptions(presmooth=True, **base))
    assert smooth.solved and plain.solved
    assert len(smooth.path) < len(plain.path)
    assert smooth.counts["certify_calls"] < plain.counts["certify_calls"]
    assert _every_edge_free(world, smooth.path)


def test_unsolvable_stops_at_the_time_limit_and_iteration_cap() -> None:
    # the goal sits in a closed cage of six plates
    g = (80.0, 0.0, 0.0)
    cage = [((g[0] + sx * 15, g[1], g[2]), (1.0, 16.0, 16.0)) for sx in (-1, 1)]
    cage += [((g[0], g[1] + sy * 15, g[2]), (16.0, 1.0, 16.0)) for sy in (-1, 1)]
    cage += [((g[0], g[1], g[2] + sz * 15), (16.0, 16.0, 1.0)) for sz in (-1, 1)]
    world = FakeWorld(visible=cage, radius=2.0)
    space = _space(world)
    free_goal = GOAL
    res = solve(world, space, START, free_goal, PlannerOptions(time_limit=0.5, seed=1))
    assert not res.solved and res.path is None and res.time_to_certified_s is None
    assert 0.5 <= res.elapsed_s < 1.5
    res = solve(world, space, START, free_goal, PlannerOptions(max_iterations=50, seed=1))
    assert not res.solved and res.iterations == 50


def test_options_are_validated() -> None:
    for kw in (
        dict(step_size=0.0),
        dict(resolution=-1.0),
        dict(time_limit=0.0),
        dict(planner="prm"),
        dict(edge_policy="sometimes"),
        dict(goal_bias=1.5),
        dict(max_iterations=0),
    ):
        with pytest.raises(ValueError):
            PlannerOptions(**kw)
    assert PlannerOptions().to_json()["planner"] == "rrtconnect"


def test_progress_callback_sees_iterations_and_trees() -> None:
    world = _wall()
    seen = []
    solve(
        world,
        _space(world),
        START,
        GOAL,
        PlannerOptions(step_size=25.0, seed=3),
        progress=seen.append,
        progress_every=5,
    )
    assert seen and seen[-1].iterations >= seen[0].iterations
    assert all(p.start_tree >= 1 and p.goal_tree >= 1 and p.elapsed_s >= 0 for p in seen)
