"""Open meshes (triangle soups) in the collision world: surfaces checked, no volume claimed;
and a world without a workbench."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from geometry.collision import WORKBENCH, CollisionWorld, to_manifold
from geometry.errors import InputError
from geometry.pose import make_pose


def _box(extents, centre=(0.0, 0.0, 0.0)) -> trimesh.Trimesh:
    m = trimesh.creation.box(extents=extents)
    m.apply_translation(centre)
    return m


def _open(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    """The mesh without its first two triangles: an open surface."""
    return trimesh.Trimesh(mesh.vertices, mesh.faces[2:], process=False)


@pytest.fixture(scope="module")
def open_world() -> CollisionWorld:
    """A closed 10 mm cube against an open box (30 x 100 x 100 wall, x = 20..50) and a
    closed block far off; bench far below."""
    return CollisionWorld.from_meshes(
        _box((10.0, 10.0, 10.0)),
        {
            "wall": _open(_box((30.0, 100.0, 100.0), (35.0, 0.0, 0.0))),
            "block": _box((10.0, 10.0, 10.0), (-100.0, 0.0, 0.0)),
        },
        bench_z=-500.0,
    )


def _two_sided(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    """Every triangle twice, once per winding: how OMPL.app's meshes are stored."""
    faces = np.vstack([mesh.faces, mesh.faces[:, ::-1]])
    return trimesh.Trimesh(mesh.vertices, faces, process=False)


def test_manifold_refuses_open_and_two_sided_surfaces() -> None:
    """manifold3d turns a two-sided surface (each edge shared by four triangles, as in
    OMPL.app's meshes) into an empty solid without an error, so every volume read 0:
    refused, like a surface with a hole."""
    m = _two_sided(_box((1.0, 1.0, 1.0)))
    with pytest.raises(InputError, match="open surface: no volume"):
        to_manifold(m.vertices, m.faces)
    m = _open(_box((1.0, 1.0, 1.0)))
    with pytest.raises(InputError, match="not a closed 2-manifold"):
        to_manifold(m.vertices, m.faces)
    w = CollisionWorld.from_meshes(_two_sided(_box((1.0, 1.0, 1.0))), {"b": _box((1, 1, 1))})
    assert w.open_meshes == ["moving"]


def test_open_obstacles_are_named_and_their_volumes_unknown(open_world: CollisionWorld) -> None:
    """Crossing the open wall's surface collides; the report gives no volume for it (None,
    touching_only unknown), while the closed block still gets its exact volume."""
    w = open_world
    assert w.open_meshes == ["wall"]
    assert w.is_closed(None) and w.is_closed("block") and not w.is_closed("wall")
    assert not w.volume_defined(["wall"]) and w.volume_defined(["block", WORKBENCH])
    rep = w.contacts(make_pose((17.0, 0.0, 0.0)))  # the cube's face 2 mm into the wall
    assert rep.colliding == ["wall"]
    assert rep.get("wall").intersection_volume_mm3 is None
    assert rep.intersection_volume_mm3 is None and rep.to_json()["touching_only"] is None
    with pytest.raises(InputError, match="wall is an open surface"):
        w.intersection_volume(make_pose((17.0, 0.0, 0.0)), ["wall"])
    sunk = w.contacts(make_pose((-92.0, 0.0, 0.0)))  # 2 mm into the closed block
    assert sunk.intersection_volume_mm3 == pytest.approx(200.0, rel=1e-9)


def test_a_cube_inside_the_open_box_is_not_seen_by_pieces(open_world: CollisionWorld) -> None:
    """Wholly inside the open wall no surface crosses: free to the surface checks, and the
    piece check cannot see it either (it skips open obstacles) — hence the stated
    surface-only semantics. Inside the closed block the piece check does see it."""
    w = open_world
    inside_wall = make_pose((35.0, 0.0, 0.0))
    assert w.is_free(inside_wall)
    assert w.piece_overlaps(inside_wall, 1e-6) == []
    inside_block = make_pose((-100.0, 0.0, 0.0))
    assert [o.kind for o in w.piece_overlaps(inside_block, 1e-6)] == ["inside"]


def test_an_open_body_has_no_pieces_and_the_bench_depth_is_exact() -> None:
    """An open moving body: no piece checks at all; below the bench the report states the
    exact depth (a half-space) but no volume."""
    w = CollisionWorld.from_meshes(
        _open(_box((10.0, 10.0, 10.0))), {"block": _box((5.0, 5.0, 5.0), (50.0, 0.0, 0.0))}
    )
    assert w.open_meshes == ["moving"] and w.bench_z == pytest.approx(-2.5)
    low = w.contacts(make_pose((0.0, 0.0, -1.0)))  # lowest point at z = -6
    bench = low.get(WORKBENCH)
    assert bench.in_collision and bench.depth_mm == pytest.approx(3.5)
    assert bench.intersection_volume_mm3 is None
    assert w.piece_overlaps(make_pose((50.0, 0.0, 0.0)), 1e-6) == []


def test_no_workbench_leaves_it_out_of_the_reports() -> None:
    """workbench=False: the floor far below is never reported, in contacts or distances."""
    w = CollisionWorld.from_meshes(
        _box((10.0, 10.0, 10.0)),
        {"block": _box((10.0, 10.0, 10.0), (30.0, 0.0, 0.0))},
        bench_z=-1000.0,
        workbench=False,
    )
    pose = make_pose((0.0, 0.0, 0.0))
    assert [o.name for o in w.contacts(pose).obstacles] == ["block"]
    assert set(w.obstacle_distances(pose)) == {"block"}
    assert w.clearance(pose) == pytest.approx(20.0)
    np.testing.assert_allclose(w.contacts(pose).clearance_mm, 20.0)
