"""The suite's worker loads a problem as ``make plan`` does: the certification backend is
built with the world, so no run's planning clock pays for importing coal or its BVHs."""

from __future__ import annotations

from benchmarks.suite.worker import load_world
from geometry.omplapp_world import load_scene
from tests.omplapp_data import suite_file


def test_the_world_comes_with_its_certification_backend() -> None:
    world = load_world(load_scene(suite_file("Easy.cfg")))
    assert world._backend is not None  # built now, not at the first certified check
    assert world.backend.name == "coal"
    # and it is the backend the certified checks use: a free pose is clear by 0
    assert world.is_clear_by(world.start_pose, 0.0)
