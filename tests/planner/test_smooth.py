"""Certified smoothing: a corner near a wall gets a smaller blend that is proven free."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from geometry import pose as P
from geometry.collision import CollisionWorld
from planner.se3 import SE3Space
from planner.smooth import certify_blend, smooth_trajectory
from planner.trajectory import TrajectoryOptions, time_parameterize
from tests.planner.scenes import box

OPTS = TrajectoryOptions(dt=0.01, max_step_mm=2.0)


def _world(gap: float) -> tuple[CollisionWorld, SE3Space]:
    """A 20 mm cube moving in the plane z = 0 around the corner of a block: the block fills
    x <= -(10 + gap), y >= 10 + gap, so the cube (half-size 10) passes it ``gap`` mm away
    on both legs of an L-shaped path through the origin; a floor far below."""
    cube = trimesh.creation.box(extents=(20.0, 20.0, 20.0))
    block = box((200.0, 200.0, 40.0), (-110.0 - gap, 110.0 + gap, 0.0))
    world = CollisionWorld.from_meshes(cube, {"block": block}, bench_z=-500.0)
    space = SE3Space(world.reference_point, world.radius, [-400.0] * 3, [400.0] * 3)
    return world, space


def _l_path(space: SE3Space) -> np.ndarray:
    q = np.array([1.0, 0.0, 0.0, 0.0])
    return np.array(
        [
            space.from_center(np.array(c, dtype=float), q)
            for c in ((-300, 0, 0), (0, 0, 0), (0, -300, 0))
        ]
    )


def _fine_free(world: CollisionWorld, tr) -> bool:
    return all(world.is_free(p) for p in tr.poses)


def test_corner_near_a_wall_shrinks_its_blend_and_is_certified() -> None:
    """The path runs along the block's faces (4 mm away) and turns at its corner (5.7 mm
    away); the free-space blend cuts about 10 mm into the turn and hits the block. The
    certified blend stays within the clearance, passes, and still does not stop."""
    world, space = _world(gap=4.0)
    path = _l_path(space)
    # along +x under the block, then up +y beside it: the block is inside the turn
    path = np.array([path[0], path[1], space.from_center(np.array([0.0, 300.0, 0.0]), path[0][3:])])
    free = time_parameterize(space, path, OPTS)
    assert not _fine_free(world, free)  # the unlimited blend cuts into the block
    assert not certify_blend(world, space, free.blends[0]).free
    tr, report = smooth_trajectory(world, space, path, OPTS)
    assert len(tr.blends) == 1 and tr.rest == (0, 2)
    assert report.blends[0]["deviation_bound_mm"] <= report.blends[0]["tube_mm"] + 1e-9
    assert report.blends[0]["tube_mm"] <= 4.0 * np.sqrt(2.0)  # the clearance at the corner
    assert _fine_free(world, tr)
    # the dense samples, joined by the standard interpolation, are certified too
    for a, b in zip(tr.poses[:-1], tr.poses[1:], strict=True):
        assert world.motion_is_free(a, b).free
    assert 0.0 < report.min_clearance <= 4.0 * np.sqrt(2.0) + 1e-6
    speed = np.linalg.norm(tr.velocity[:, :3], axis=1)
    inner = (tr.t > 1.0) & (tr.t < tr.duration - 1.0)
    assert speed[inner].min() > 5.0  # it slows for the corner but does not stop
    assert tr.duration < time_parameterize(space, path, OPTS, rest={1}).duration


def test_open_corner_keeps_its_full_blend() -> None:
    """The same turn with the block on the outside of the corner: nothing to shrink."""
    world, space = _world(gap=10.0)
    path = _l_path(space)  # turns into -y: away from the block
    tr, report = smooth_trajectory(world, space, path, OPTS)
    free = time_parameterize(space, path, OPTS)
    assert report.shrunk == [] and tr.duration == pytest.approx(free.duration, rel=0.05)
    assert _fine_free(world, tr)


def test_a_blend_that_cannot_be_certified_becomes_a_stop() -> None:
    """A corner with no room at all (the cube grazes the block at the waypoint): the
    clearance there is below the ladder's first rung, the body stops at the waypoint."""
    world, space = _world(gap=0.01)
    path = _l_path(space)
    path = np.array([path[0], path[1], space.from_center(np.array([0.0, 300.0, 0.0]), path[0][3:])])
    tr, report = smooth_trajectory(world, space, path, OPTS)
    assert 1 in tr.rest and not tr.blends
    assert (tr.poses == path[1]).all(axis=1).any()
    assert _fine_free(world, tr)


def test_rotating_blend_certified_with_margin() -> None:
    """A blend that turns the body as well: certified with a margin, the certificate's
    lower bound is at least the margin."""
    world, space = _world(gap=30.0)
    h = np.radians(30.0) / 2
    q1 = np.array([np.cos(h), 0.0, 0.0, np.sin(h)])
    path = np.array(
        [
            space.from_center(np.array([-300.0, 0.0, 0.0]), np.array([1.0, 0, 0, 0])),
            space.from_center(np.array([0.0, 0.0, 0.0]), q1),
            space.from_center(np.array([0.0, -300.0, 0.0]), P.quat_multiply(q1, q1)),
        ]
    )
    tr, report = smooth_trajectory(world, space, path, OPTS, margin=2.0)
    assert len(tr.blends) == 1 and report.min_clearance >= 2.0


@pytest.mark.parametrize("head", [0, 2])
def test_in_line_junction_near_a_wall_is_passed_without_a_stop(head: int) -> None:
    """A straight motion split at a waypoint, 0.05 mm beside a wall all along (below the
    ladder's first rung, so the tube there is 0), on a slanted line whose two unit
    directions differ by rounding: the in-line waypoint needs no blend, so the body does
    not stop there, protected (the release and its lift-off) or not, and the dense
    samples, joined by the standard interpolation, are certified."""
    cube = trimesh.creation.box(extents=(20.0, 20.0, 20.0))
    wall = box((400.0, 40.0, 400.0), (0.0, 30.05, 0.0))  # its face at y = 10.05
    world = CollisionWorld.from_meshes(cube, {"wall": wall}, bench_z=-500.0)
    space = SE3Space(world.reference_point, world.radius, [-400.0] * 3, [400.0] * 3)
    u = np.array([0.7383, 0.0, 0.6745]) / np.hypot(0.7383, 0.6745)
    q = np.array([1.0, 0.0, 0.0, 0.0])
    path = np.array([space.from_center(t * u, q) for t in (-30.0, -30.0 + 0.7203, 29.3)])
    d0 = np.diff(space.center(path), axis=0)
    e = d0 / np.linalg.norm(d0, axis=1, keepdims=True)
    assert 0.0 < np.abs(e[1] - e[0]).max() < 1e-12  # in line up to rounding, not exactly
    assert world.backend.clear_by(path[1], 0.04)[0] and not world.is_free(
        path[1] + [0, 0.06, 0, 0, 0, 0, 0]
    )
    tr, report = smooth_trajectory(world, space, path, OPTS, head=head)
    assert tr.rest == (0, 2) and report.stopped == [] and not tr.blends
    speed = np.linalg.norm(tr.velocity[:, :3], axis=1)
    assert speed[(tr.t > 0.2) & (tr.t < tr.duration - 0.2)].min() > 5.0
    for a, b in zip(tr.poses[:-1], tr.poses[1:], strict=True):
        assert world.motion_is_free(a, b).free
