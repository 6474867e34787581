"""Passage poses and bridges: axes, turning, a free pose in the hole, bridge order."""

from __future__ import annotations

import numpy as np

from geometry.collision import CollisionWorld
from geometry.pose import quat_to_matrix
from planner.guide import WorkspaceGuide
from planner.passage import _turn_onto, bridge, passage_pose, principal_axes
from planner.se3 import SE3Space
from tests.planner.scenes import box, peg, plate_with_holes


def test_principal_axes_and_turning() -> None:
    v = box((4.0, 50.0, 10.0)).vertices
    axes = principal_axes(v, np.zeros(3))
    assert abs(axes[0, 1]) > 0.99 and abs(axes[1, 2]) > 0.99
    rng = np.random.default_rng(1)
    for _ in range(20):
        a, b = rng.normal(size=3), rng.normal(size=3)
        a, b = a / np.linalg.norm(a), b / np.linalg.norm(b)
        for target in (b, -a):
            q = _turn_onto(a, target)
            np.testing.assert_allclose(quat_to_matrix(q) @ a, target, atol=1e-9)


def _peg_setup() -> tuple[CollisionWorld, SE3Space, WorkspaceGuide]:
    world = CollisionWorld.from_meshes(peg(), {"plate": plate_with_holes([(0.0, 0.0, 10.0)])})
    space = SE3Space(world.reference_point, world.radius, [-120.0, -100, -100], [120.0, 100, 100])
    g = WorkspaceGuide.build(
        world.obstacle_triangles(), space.lo, space.hi, [-70.0, 0, 0], [70.0, 0, 0], world.radius
    )
    assert g is not None
    return world, space, g


def test_passage_pose_is_free_near_the_route_and_deterministic() -> None:
    world, space, g = _peg_setup()
    axes = principal_axes(world.moving_mesh.vertices, world.reference_point)

    def draw(seed: int) -> list[np.ndarray]:
        rng = np.random.default_rng(seed)
        out = []
        for _ in range(60):
            found = passage_pose(space, rng, g, axes, world.is_free, tries=8)
            if found is not None:
                out.append(found[0])
        return out

    poses = draw(5)
    assert len(poses) >= 5
    assert all(world.is_free(p) for p in poses)
    centres = space.center(np.array(poses))
    near = np.min(np.linalg.norm(centres[:, None] - g.points[g.narrow][None], axis=2), axis=1)
    assert np.all(near < 3.0 * g.pitch)
    # some are threaded through the hole: the peg's axis along x with the plate crossed
    threaded = [p for p in poses if abs(p[0]) < 30.0 and abs(quat_to_matrix(p[3:7])[0, 2]) > 0.95]
    assert threaded
    again = draw(5)
    assert len(again) == len(poses)
    assert all(np.array_equal(a, b) for a, b in zip(poses, again, strict=True))


def test_bridge_is_ordered_along_the_direction() -> None:
    space = SE3Space(np.zeros(3), 10.0, [-100.0] * 3, [100.0] * 3)
    pose = np.array([0.0, 0, 0, 1, 0, 0, 0])
    d = np.array([1.0, 0.0, 0.0])
    chain = bridge(space, pose, d, 5.0, 20.0, lambda a, b: bool(b[0] < 12.0))
    xs = [p[0] for p in chain]
    # galloping: strides of 1, 2, 4 steps back (capped at the length), and ahead 1 step,
    # 2 (blocked at 15), then 1 (10), 2 and 1 (both blocked): as far as step by step
    assert xs == [-20.0, -15.0, -5.0, 0.0, 5.0, 10.0]
