"""The collision world of an OMPL.app problem, and our certificate on OMPL.app's stored
solutions (which are in the robot frame: the robot recentred at its vertex mean)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from benchmarks.race.common import certify_path
from geometry.omplapp import read_path_file
from geometry.omplapp_world import collision_world, load_scene
from tests.omplapp_data import STORED_PATHS, suite_file


def test_world_is_the_recentred_robot_with_no_workbench_in_reach() -> None:
    scene = load_scene(suite_file("cubicles.cfg"))
    np.testing.assert_allclose(scene.robot_mesh.vertices.mean(axis=0) + scene.centre,
                               scene.robot.mesh.vertices.mean(axis=0))  # fmt: skip
    world = collision_world(scene)
    np.testing.assert_array_equal(world.reference_point, np.zeros(3))
    lowest_reach = scene.problem.bounds_min[2] - scene.robot_radius
    assert world.bench_z < lowest_reach - 100.0
    assert world.obstacle_names == ["env", "workbench"]
    start, goal = scene.problem.start_state, scene.problem.goal_state
    assert world.is_free(start) and world.is_free(goal)
    assert world.bench_distance(start) > 100.0
    # the robot put on an environment vertex collides
    inside = start.copy()
    inside[:3] = scene.environment.mesh.vertices[0]
    assert not world.is_free(inside)


@pytest.mark.parametrize("name", STORED_PATHS)
def test_stored_solutions_are_certified(name: str) -> None:
    scene = load_scene(suite_file(f"{name}.cfg"))
    states = read_path_file(suite_file(f"{name}.path"))
    world = collision_world(scene)  # OMPL's interpolation: frame origin linear + slerp
    assert all(world.is_free(s) for s in states)
    cert = certify_path(world, states, describe=False)
    assert cert.certified and cert.min_clearance_mm is not None and cert.min_clearance_mm > 0


def test_the_wrong_robot_centre_puts_stored_states_in_collision() -> None:
    """Negative control: recentred at its box centre (9.3 units off), Twistycool's robot
    collides at stored states that are free with OMPL.app's centre."""
    scene = load_scene(suite_file("Twistycool.cfg"))
    states = read_path_file(suite_file("Twistycool.path"))
    box_centred = scene.robot.mesh.copy()
    box_centred.apply_translation(-scene.robot.mesh.bounds.mean(axis=0))
    wrong = collision_world(dataclasses.replace(scene, robot_mesh=box_centred))
    assert sum(not wrong.is_free(s) for s in states) > 0
