"""Escape moves: directions, chains, and a shaft in a tight bore that needs them."""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh

from geometry.collision import CollisionWorld
from geometry.collision.meshes import to_manifold
from geometry.pose import make_pose, quat_to_matrix
from planner.escape import escape_chain, escape_directions
from planner.rrt import PlannerOptions, solve
from planner.se3 import SE3Space
from planner.validity import CertifyOptions
from tests.planner.fakes import FakeWorld


def test_directions_put_the_long_axis_first_and_cover_both_senses() -> None:
    # a 100 x 10 x 4 box turned 90 deg about z: its long axis lies along world y
    v = trimesh.creation.box(extents=(100.0, 10.0, 4.0)).vertices
    rot = quat_to_matrix([math.cos(math.pi / 4), 0.0, 0.0, math.sin(math.pi / 4)])
    d = escape_directions(rot, v)
    assert abs(d[0] @ [0.0, 1.0, 0.0]) == pytest.approx(1.0)
    np.testing.assert_allclose(d[1], -d[0])
    np.testing.assert_allclose(np.linalg.norm(d, axis=1), 1.0)
    # body axes coincide with world axes here: the world axes add nothing new
    assert len(d) == 6
    for axis in np.eye(3):
        assert sum(abs(float(x @ axis)) > 1.0 - 1e-9 for x in d) == 2


def test_directions_without_a_mesh_are_the_world_axes() -> None:
    d = escape_directions(np.eye(3), None)
    np.testing.assert_allclose(np.abs(d).sum(axis=1), 1.0)
    assert len(d) == 6 and {tuple(x) for x in d} == {
        tuple(s * a) for a in np.eye(3) for s in (1.0, -1.0)
    }


def test_directions_of_a_tilted_body_add_the_world_axes() -> None:
    v = trimesh.creation.box(extents=(100.0, 10.0, 4.0)).vertices
    a = 0.3
    d = escape_directions(quat_to_matrix([math.cos(a / 2), 0.0, 0.0, math.sin(a / 2)]), v)
    assert len(d) == 10  # 3 body axes (z shared with the world) + 2 more world axes, both ways
    np.testing.assert_allclose(d[0], [math.cos(a), math.sin(a), 0.0], atol=1e-9)


def test_chain_stops_before_the_wall_and_at_the_length() -> None:
    world = FakeWorld(visible=[((50.0, 0.0, 0.0), (5.0, 50.0, 50.0))], radius=2.0)
    space = SE3Space(world.reference_point, world.radius, [-100.0] * 3, [100.0] * 3)
    root = make_pose((0.0, 0.0, 0.0))
    ok = lambda a, b: bool(world.is_free(b))  # noqa: E731 - ends only: enough for a wall
    chain = escape_chain(space, root, [1.0, 0.0, 0.0], 10.0, 200.0, ok)
    # the wall's face is at x = 45, the body's radius 2: x = 40 is the last free step
    assert [p[0] for p in chain] == pytest.approx([10.0, 20.0, 30.0, 40.0])
    assert all(np.array_equal(p[3:], root[3:]) for p in chain)
    short = escape_chain(space, root, [-1.0, 0.0, 0.0], 10.0, 35.0, ok)
    assert [p[0] for p in short] == pytest.approx([-10.0, -20.0, -30.0])
    # the bounds stop a chain too
    far = escape_chain(space, root, [0.0, 1.0, 0.0], 30.0, 1000.0, ok)
    assert [p[1] for p in far] == pytest.approx([30.0, 60.0, 90.0])


@pytest.mark.parametrize("wall_x", [13.0, 46.0, 96.0, 133.0, 500.0])
def test_a_galloping_chain_reaches_as_far_with_fewer_motions(wall_x: float) -> None:
    world = FakeWorld(visible=[((wall_x, 0.0, 0.0), (5.0, 50.0, 50.0))], radius=2.0)
    space = SE3Space(world.reference_point, world.radius, [-200.0] * 3, [200.0] * 3)
    root = make_pose((0.0, 0.0, 0.0))
    calls = {"walk": 0, "gallop": 0}

    def ok_for(name: str):
        def ok(a: np.ndarray, b: np.ndarray) -> bool:
            calls[name] += 1
            s = np.linspace(0.0, 1.0, 41)[1:]  # the whole motion, densely
            return all(world.is_free(a + t * (b - a)) for t in s)

        return ok

    walk = escape_chain(space, root, [1.0, 0.0, 0.0], 5.0, 150.0, ok_for("walk"))
    gallop = escape_chain(space, root, [1.0, 0.0, 0.0], 5.0, 150.0, ok_for("gallop"), True)
    assert walk and gallop
    np.testing.assert_array_equal(gallop[-1], walk[-1])  # as far, the very same pose
    assert all(any(np.array_equal(g, w) for w in walk) for g in gallop)  # the walk's poses
    assert calls["gallop"] < calls["walk"] or len(walk) <= 2


@pytest.fixture(scope="module")
def bore_world() -> CollisionWorld:
    """A block 60 mm long with a bore of radius 10.5; a shaft of radius 10, 150 long."""
    bore = trimesh.creation.cylinder(radius=10.5, height=200.0, sections=64)
    bore.apply_transform(trimesh.transformations.rotation_matrix(math.pi / 2, [0, 1, 0]))
    block = trimesh.creation.box(extents=(60.0, 80.0, 80.0))
    solid = (
        to_manifold(block.vertices, block.faces) - to_manifold(bore.vertices, bore.faces)
    ).to_mesh()
    block = trimesh.Trimesh(
        np.asarray(solid.vert_properties)[:, :3], np.asarray(solid.tri_verts), process=False
    )
    shaft = trimesh.creation.cylinder(radius=10.0, height=150.0, sections=32)
    return CollisionWorld.from_meshes(shaft, {"block": block}, bench_z=-300.0)


@pytest.mark.parametrize("policy", ["lazy", "certified"])
def test_a_shaft_in_a_tight_bore_gets_out_with_escape_moves(
    bore_world: CollisionWorld, policy: str
) -> None:
    """55 mm of the shaft sit in the bore with 0.5 mm of radial clearance: uniform sampling
    does not find the way out in 4,000 iterations; the escape chains (added after 2,000)
    slide it out along its axis, and every edge of the path is certified, whether edges are
    certified lazily or as they are added (chain edges included)."""
    q = [math.cos(math.pi / 4), 0.0, math.sin(math.pi / 4), 0.0]  # shaft axis along x
    start = make_pose((-50.0, 0.0, 0.0), q)
    goal = make_pose((0.0, 150.0, 0.0), q)
    assert bore_world.is_free(start) and bore_world.clearance(start) < 0.6
    space = SE3Space(
        bore_world.reference_point, bore_world.radius, [-250, -150, -150], [150, 250, 150]
    )
    certify = CertifyOptions.after_discrete()
    base = dict(seed=3, max_iterations=4000, time_limit=60.0, edge_policy=policy)
    without = solve(bore_world, space, start, goal, PlannerOptions(escape=False, **base), None)
    assert not without.solved and without.counts["escape_vertices"] == 0
    res = solve(bore_world, space, start, goal, PlannerOptions(**base), None, certify=certify)
    assert res.solved and res.path is not None
    assert res.counts["escape_vertices"] > 0 and res.iterations > 2000
    assert all(
        bore_world.motion_is_free(res.path[i], res.path[i + 1]).free
        for i in range(len(res.path) - 1)
    )


def test_a_roomy_root_gets_no_escape_chains() -> None:
    world = FakeWorld(visible=[((60.0, 0.0, 0.0), (5.0, 5.0, 5.0))], radius=2.0)
    space = SE3Space(world.reference_point, world.radius, [-100.0] * 3, [100.0] * 3)
    res = solve(
        world,
        space,
        make_pose((-50.0, 0.0, 0.0)),
        make_pose((50.0, 0.0, 0.0)),
        PlannerOptions(escape_after=0, max_iterations=50, step_size=10.0, resolution=2.0),
    )
    assert res.counts["escape_vertices"] == 0
