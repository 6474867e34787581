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
    scaled_defaults,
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
def built(problem):  # noqa: ANN001, ANN201
    return load_world(problem)


def test_the_state_space_derives_or_takes_the_bounds(problem, built) -> None:  # noqa: ANN001
    box_ = built.box
    np.testing.assert_allclose(box_[0], [-50.0, -50.0, -10.0])  # plate and post
    np.testing.assert_allclose(box_[1], [50.0, 50.0, 40.0])
    space = state_space(built)  # grown by the cube's length, not below the bench
    np.testing.assert_allclose(space.lo, [-60.0, -60.0, built.world.bench_z])
    np.testing.assert_allclose(space.hi, [60.0, 60.0, 50.0])
    given = apply_settings(problem, ["bounds.lo=-5,-5,-5", "bounds.hi=5,5,5"])
    np.testing.assert_array_equal(state_space(load_world(given)).hi, [5.0, 5.0, 5.0])
    margin = apply_settings(problem, ["bounds.margin_mm=1"])
    np.testing.assert_allclose(state_space(load_world(margin)).hi, [51.0, 51.0, 41.0])


def test_lengths_not_given_scale_with_the_body(problem, built) -> None:  # noqa: ANN001
    """The cube (radius 8.7 mm) gets steps and a resolution from its size; a length the
    file gives is kept."""
    space = state_space(built)
    scaled_problem, scaled = scaled_defaults(problem, space)
    r = space.radius
    assert scaled_problem.planner.resolution == pytest.approx(min(r / 6.25, 120.0 / 50))
    assert scaled.record["values"]["resolution"]["source"] == "derived"
    given = apply_settings(problem, ["planner.resolution_mm=0.5"])
    assert "resolution" in given.planner_given
    assert scaled_defaults(given, space)[0].planner.resolution == 0.5


def test_a_touching_start_gets_a_release_and_a_free_one_none(problem, built) -> None:  # noqa: ANN001
    world, space = built.world, state_space(built)
    problem, scaled = scaled_defaults(problem, space)
    begin = resolve_start(problem, world, space, scaled)
    assert begin.contact["colliding"] == ["plate"] and begin.release is not None
    np.testing.assert_array_equal(begin.plan_start, begin.release.end)
    assert begin.liftoff is None and begin.contact_s >= 0.0 and begin.release_s > 0.0
    lifted = resolve_start(apply_settings(problem, ["start.liftoff_mm=2"]), world, space, scaled)
    assert lifted.liftoff is not None
    np.testing.assert_array_equal(lifted.plan_start, lifted.liftoff)
    free = replace(problem, start=np.array([0.0, 0.0, 20.0, 1.0, 0.0, 0.0, 0.0]))
    begin = resolve_start(free, world, space, scaled)
    assert begin.release is None and begin.contact["colliding"] == []
    np.testing.assert_array_equal(begin.plan_start, free.start)


def test_goal_and_clearance_checks(problem, built) -> None:  # noqa: ANN001
    world, space = built.world, state_space(built)
    problem, scaled = scaled_defaults(problem, space)
    begin = resolve_start(problem, world, space, scaled)
    goal, approach = resolve_goal(problem, world, space, built.box, begin.start)
    assert approach is None  # an explicit goal is used as it is
    np.testing.assert_array_equal(goal, problem.goal)
    check_clearance(problem, world, begin, goal, approach)  # 0: nothing required
    # the release ends about 0.4 mm from the plate: no path can keep 20 mm from everything
    tight = apply_settings(problem, ["planner.clearance_mm=20"])
    with pytest.raises(InputError, match="planner.clearance_mm = 20: the start's release end"):
        check_clearance(tight, world, begin, goal, approach)
    blocked = replace(problem, goal=np.array([30.0, 0.0, 20.0, 1.0, 0.0, 0.0, 0.0]))
    with pytest.raises(InputError, match="goal: pose .* is in collision with post"):
        resolve_goal(blocked, world, space, built.box, begin.start)
    outside = replace(problem, goal=np.array([300.0, 0.0, 20.0, 1.0, 0.0, 0.0, 0.0]))
    with pytest.raises(InputError, match="goal: pose .* is outside the bounds"):
        resolve_goal(outside, world, space, built.box, begin.start)
