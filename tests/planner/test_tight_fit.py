"""A new user's first problem: a peg standing on the bench in a close hole through a
block, a problem file naming only the two meshes and the moving body (no start, goal or
bounds). It once stopped at the start ("the separating motion stalls"): the release could
not be 0.5 mm from everything inside a 0.2 mm fit, and the default goal (300 mm beside
the block, 300 mm of set-down) lay outside the default bounds of so small a scene."""

from __future__ import annotations

from pathlib import Path

import manifold3d as m3
import numpy as np
import pytest
import trimesh

from geometry.pose import transform_points
from planner.api import load_problem, plan
from planner.setup import prepare


def _write(folder: Path) -> Path:
    block = m3.Manifold.cube([60.0, 60.0, 20.0], True) - m3.Manifold.cylinder(
        30.0, 10.2, 10.2, 64, True
    )
    mesh = block.to_mesh()
    trimesh.Trimesh(mesh.vert_properties[:, :3], mesh.tri_verts).export(folder / "block.stl")
    peg = trimesh.creation.cylinder(radius=10.0, height=50.0, sections=64)
    peg.apply_translation((0.0, 0.0, 15.0))  # its foot on the block's underside, z = -10
    peg.export(folder / "peg.stl")
    text = (
        'moving = "peg"\n\n[[bodies]]\nname = "peg"\nmesh = "peg.stl"\n\n'
        '[[bodies]]\nname = "block"\nmesh = "block.stl"\n'
    )
    path = folder / "problem.toml"
    path.write_text(text)
    return path


def test_a_peg_in_a_close_hole_plans_from_a_minimal_problem(tmp_path: Path) -> None:
    problem = load_problem(_write(tmp_path), seed=1, time_limit=30.0)
    setup = prepare(problem)
    release = setup.release
    assert release is not None and release.tight
    assert 0.15 < release.end_clearance_mm < release.target_clearance_mm
    np.testing.assert_allclose(release.twist.v, [0.0, 0.0, 1.0], atol=1e-9)  # straight up
    for pose in (setup.goal, setup.approach):  # the defaults lie inside the default bounds
        assert setup.space.contains(pose)
    lo, hi = setup.box  # the goal rests beside the block, clear of it
    goal_points = transform_points(setup.goal, setup.world.moving_mesh.vertices)
    assert goal_points[:, 1].min() > hi[1]
    planned = plan(problem)
    assert planned.solved
    assert np.array_equal(planned.path[0], setup.start)
    assert planned.path[-1] == pytest.approx(setup.goal)
