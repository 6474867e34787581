"""The named steps of ``prepare`` on a small scene: a cube resting on a plate, a post."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from geometry.errors import InputError
from planner.problem import apply_settings, load_problem
from planner.setup import (
    check_clearance,
    load_world,
    resolve_goal,
    resolve_start,
    state_space,
)
from tests.planner.scenes import resting_cube

PROBLEM = """scene = "{scene}"
moving = "cube"
[goal]
position = [60.0, 0.0, 30.0]
"""


@pytest.fixture(scope="module")
def problem(tmp_path_factory: pytest.TempPathFactory):  # noqa: ANN201
    folder = tmp_path_factory.mktemp("setup")
    scene = resting_cube(folder, cube_z=5.0)
    path = folder / "p.toml"
    path.write_text(PROBLEM.format(scene=scene))
    return load_problem(path)


@pytest.fixture(scope="module")
def world_box(problem):  # noqa: ANN001, ANN201
    return load_world(problem)


def test_the_state_space_derives_or_takes_the_bounds(problem, world_box) -> None:  # noqa: ANN001
    world, box_ = world_box
    np.testing.assert_allclose(box_[0], [-50.0, -50.0, -10.0])  # plate and post
    np.testing.assert_allclose(box_[1], [50.0, 50.0, 40.0])
    space = state_space(problem, world, box_)  # grown by the cube's length, not below the bench
    np.testing.assert_allclose(space.lo, [-60.0, -60.0, world.bench_z])
    np.testing.assert_allclose(space.hi, [60.0, 60.0, 50.0])
    given = apply_settings(problem, ["bounds.lo=-5,-5,-5", "bounds.hi=5,5,5"])
    np.testing.assert_array_equal(state_space(given, world, box_).hi, [5.0, 5.0, 5.0])
    margin = apply_settings(problem, ["bounds.margin_mm=1"])
    np.testing.assert_allclose(state_space(margin, world, box_).hi, [51.0, 51.0, 41.0])


def test_a_touching_start_gets_a_release_and_a_free_one_none(problem, world_box) -> None:  # noqa: ANN001
    world, box_ = world_box
    space = state_space(problem, world, box_)
    begin = resolve_start(problem, world, space)
    assert begin.contact["colliding"] == ["plate"] and begin.release is not None
    np.testing.assert_array_equal(begin.plan_start, begin.release.end)
    assert begin.liftoff is None and begin.contact_s >= 0.0 and begin.release_s > 0.0
    lifted = resolve_start(apply_settings(problem, ["start.liftoff_mm=2"]), world, space)
    assert lifted.liftoff is not None
    np.testing.assert_array_equal(lifted.plan_start, lifted.liftoff)
    free = apply_settings(problem, ["bounds.lo=-60,-60,-60", "bounds.hi=60,60,60"])
    free = replace(free, start=np.array([0.0, 0.0, 20.0, 1.0, 0.0, 0.0, 0.0]))
    begin = resolve_start(free, world, state_space(free, world, box_))
    assert begin.release is None and begin.contact["colliding"] == []
    np.testing.assert_array_equal(begin.plan_start, free.start)


def test_goal_and_clearance_checks(problem, world_box) -> None:  # noqa: ANN001
    world, box_ = world_box
    space = state_space(problem, world, box_)
    begin = resolve_start(problem, world, space)
    goal, approach = resolve_goal(problem, world, space, box_, begin.start)
    assert approach is None  # an explicit goal is used as it is
    np.testing.assert_array_equal(goal, problem.goal)
    check_clearance(problem, world, begin, goal, approach)  # 0: nothing required
    # the release ends 0.5 mm from the plate: no path can keep 20 mm from everything
    tight = apply_settings(problem, ["planner.clearance_mm=20"])
    with pytest.raises(InputError, match="planner.clearance_mm = 20: the start's release end"):
        check_clearance(tight, world, begin, goal, approach)
    blocked = apply_settings(problem, ["bounds.lo=-60,-60,-10", "bounds.hi=60,60,50"])
    blocked = replace(blocked, goal=np.array([30.0, 0.0, 20.0, 1.0, 0.0, 0.0, 0.0]))
    with pytest.raises(InputError, match="goal: pose .* is in collision with post"):
        resolve_goal(blocked, world, space, box_, begin.start)
    outside = replace(problem, goal=np.array([300.0, 0.0, 20.0, 1.0, 0.0, 0.0, 0.0]))
    with pytest.raises(InputError, match="goal: pose .* is outside the bounds"):
        resolve_goal(outside, world, space, box_, begin.start)
