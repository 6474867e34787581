"""The collision world: analytic distances, contacts and volumes, the SM-465 facts, bad scenes."""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest
import trimesh

from geometry.collision import WORKBENCH, CollisionWorld
from geometry.errors import InputError
from geometry.pose import make_pose, pose_from_reference, quat_multiply, reference_point_world
from tests.planner.scenes import cubes

N_SIDES = 24
R_CYL = 10.0


def _zrot(angle: float) -> np.ndarray:
    return np.array([math.cos(angle / 2), 0.0, 0.0, math.sin(angle / 2)])


def _box(extents, center=(0.0, 0.0, 0.0)) -> trimesh.Trimesh:
    return trimesh.creation.box(extents=extents).apply_translation(center)


def _prism(radius: float = R_CYL, height: float = 40.0) -> trimesh.Trimesh:
    """A regular N_SIDES-gon prism along z (what a mesh cylinder is), vertex at angle 0."""
    return trimesh.creation.cylinder(radius=radius, height=height, sections=N_SIDES)


def _seg_dist(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    t = np.clip(np.dot(p - a, b - a) / np.dot(b - a, b - a), 0.0, 1.0)
    return float(np.linalg.norm(p - (a + t * (b - a))))


# ---------------------------------------------------------------------------------------
# analytic distances


@pytest.fixture(scope="module")
def prism_world() -> CollisionWorld:
    """A prism (moving) beside a box whose near face is the plane x = 30 (|y|, |z| <= 50)."""
    wall = _box((20.0, 100.0, 100.0), center=(40.0, 0.0, 0.0))
    return CollisionWorld.from_meshes(_prism(), {"wall": wall}, bench_z=-1000.0)


def test_prism_vertex_facing_box(prism_world: CollisionWorld) -> None:
    """A vertex of the polygon points at the face: distance = 30 - r."""
    d = prism_world.clearance(make_pose((0.0, 0.0, 0.0)))
    assert d == pytest.approx(30.0 - R_CYL, abs=1e-6)


def test_prism_edge_facing_box(prism_world: CollisionWorld) -> None:
    """Turned by half a sector, a flat side faces the box: distance = 30 - r cos(pi/n)."""
    pose = make_pose((2.5, 0.0, 0.0), _zrot(math.pi / N_SIDES))
    expected = 30.0 - 2.5 - R_CYL * math.cos(math.pi / N_SIDES)
    assert prism_world.clearance(pose) == pytest.approx(expected, abs=1e-6)


def test_prism_against_box_edge() -> None:
    """The box's vertical edge at (30, 20) is nearest: 2D point-to-polygon distance."""
    block = _box((20.0, 20.0, 100.0), center=(40.0, 30.0, 0.0))
    world = CollisionWorld.from_meshes(_prism(), {"block": block}, bench_z=-1000.0)
    angle = 0.3
    ang = angle + 2 * math.pi * np.arange(N_SIDES) / N_SIDES
    poly = R_CYL * np.stack([np.cos(ang), np.sin(ang)], axis=1)
    corner = np.array([30.0, 20.0])
    expected = min(_seg_dist(corner, poly[i], poly[(i + 1) % N_SIDES]) for i in range(N_SIDES))
    assert world.clearance(make_pose((0.0, 0.0, 0.0), _zrot(angle))) == pytest.approx(
        expected, abs=1e-6
    )


def test_box_against_bench() -> None:
    """A box tilted by alpha about x: lowest point z - (hy sin a + hz cos a) above the bench."""
    far = _box((1.0, 1.0, 1.0), center=(500.0, 500.0, 500.0))
    world = CollisionWorld.from_meshes(_box((10.0, 20.0, 30.0)), {"far": far}, bench_z=-12.5)
    alpha = 0.4
    q = np.array([math.cos(alpha / 2), math.sin(alpha / 2), 0.0, 0.0])
    z = 25.0
    expected = z - (10.0 * math.sin(alpha) + 15.0 * math.cos(alpha)) + 12.5
    pose = make_pose((3.0, -4.0, z), q)
    assert world.bench_distance(pose) == pytest.approx(expected, abs=1e-9)
    assert world.clearance(pose) == pytest.approx(expected, abs=1e-9)
    assert world.contacts(pose).get(WORKBENCH).distance_mm == pytest.approx(expected, abs=1e-9)


def test_bench_quick_bound_never_decides_wrongly() -> None:
    """The radius-based bound is below the exact bench distance, and is_free (which skips
    the hull test when that bound is positive) agrees with the exact distance everywhere,
    including the tilted poses just touching or just clearing the bench."""
    far = _box((1.0, 1.0, 1.0), center=(500.0, 500.0, 500.0))
    world = CollisionWorld.from_meshes(_box((10.0, 20.0, 30.0)), {"far": far}, bench_z=-12.5)
    rng = np.random.default_rng(5)
    decided_by_bound = 0
    for _ in range(400):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        pose = make_pose((0.0, 0.0, 0.0), q)
        exact0 = world.bench_distance(pose)
        # heights from 3 mm into the bench to 25 mm above its exact contact height
        pose[2] += -exact0 + rng.uniform(-3.0, 25.0)
        exact = world.bench_distance(pose)
        lb = world.bench_distance_lb(pose)
        assert lb <= exact + 1e-9
        decided_by_bound += lb > 0.0
        assert world.is_free(pose) == (exact > 0.0)
    assert decided_by_bound > 20  # the quick path was exercised


def test_bench_lower_bound_is_the_matrix_formulas_bits() -> None:
    """``bench_distance_lb`` computes the rotation's last row only: the bits of the full
    matrix's formula (``_bench_distance_lb_rt``, which ``is_free`` uses); bad shapes fail."""
    from geometry.pose import quat_to_matrix

    far = _box((1.0, 1.0, 1.0), center=(500.0, 500.0, 500.0))
    world = CollisionWorld.from_meshes(_box((10.0, 20.0, 30.0)), {"far": far}, bench_z=-12.5)
    rng = np.random.default_rng(8)
    for _ in range(300):
        q = rng.normal(size=4)
        pose = make_pose(rng.uniform(-50.0, 50.0, 3), q / np.linalg.norm(q))
        rot, t = quat_to_matrix(pose[3:]), pose[:3]
        expect = float(t[2] + rot[2] @ world.reference_point) - world._radius_pad - world.bench_z
        assert world.bench_distance_lb(pose) == expect
        assert world._bench_distance_lb_rt(rot, t) == expect
    with pytest.raises(ValueError, match="shape"):
        world.bench_distance_lb(np.zeros(6))


@pytest.mark.parametrize("backend", ["fcl", "coal"])
def test_is_clear_by_matches_the_exact_distance(backend: str) -> None:
    """The threshold test agrees with the exact distance on both sides of it, for the
    obstacle and for the bench."""
    wall = _box((2.0, 50.0, 50.0), center=(10.0, 0.0, 0.0))  # face at x = 9
    world = CollisionWorld.from_meshes(
        _box((2.0, 2.0, 2.0)), {"wall": wall}, bench_z=-20.0, certify_backend=backend
    )
    pose = make_pose((5.0, 0.0, 0.0))  # body face at x = 6: 3 mm from the wall
    assert world.clearance(pose) == pytest.approx(3.0, abs=1e-9)
    assert world.is_clear_by(pose, 2.99) and not world.is_clear_by(pose, 3.01)
    low = make_pose((0.0, 0.0, -18.0))  # 1 mm above the bench, 8 mm from the wall
    assert world.is_clear_by(low, 0.99) and not world.is_clear_by(low, 1.01)


def test_bench_defaults_to_lowest_obstacle_point() -> None:
    """Without bench_z the workbench top is the lowest obstacle vertex."""
    world = CollisionWorld.from_meshes(_box((2, 2, 2)), {"b": _box((4, 4, 4), (0, 0, 7))})
    assert world.bench_z == pytest.approx(5.0)
    assert world.obstacle_names == ["b", WORKBENCH]
    assert not world.is_free(make_pose((20.0, 0.0, 5.5)))  # 0.5 below the bench top
    assert world.is_free(make_pose((20.0, 0.0, 6.5)))


# ---------------------------------------------------------------------------------------
# discrete queries, contacts, volumes


@pytest.fixture(scope="module")
def plate_world() -> CollisionWorld:
    """A 10 mm cube (moving) and a plate whose top face is z = 0."""
    plate = _box((100.0, 100.0, 10.0), center=(0.0, 0.0, -5.0))
    return CollisionWorld.from_meshes(_box((10.0, 10.0, 10.0)), {"plate": plate}, bench_z=-100.0)


def test_is_free_and_batch(plate_world: CollisionWorld) -> None:
    """Above: free; resting: touching = not free; sunk: colliding; batch agrees."""
    poses = np.array([make_pose((0, 0, z)) for z in (5.5, 5.0, 4.0)])
    assert [plate_world.is_free(p) for p in poses] == [True, False, False]
    assert plate_world.is_free_batch(poses).tolist() == [True, False, False]
    assert plate_world.clearance(poses[0]) == pytest.approx(0.5, abs=1e-9)
    assert plate_world.clearance(poses[2]) == 0.0


def test_touching_has_zero_volume(plate_world: CollisionWorld) -> None:
    """Face-to-face contact: reported, region on the plane z = 0, zero volume."""
    rep = plate_world.contacts(make_pose((0.0, 0.0, 5.0)))
    assert rep.in_collision and rep.colliding == ["plate"]
    plate = rep.get("plate")
    assert plate.intersection_volume_mm3 == pytest.approx(0.0, abs=1e-9)
    assert plate.region_min is not None and abs(plate.region_min[2]) < 1e-9
    js = rep.to_json()
    assert js["touching_only"] is True
    json.dumps(js)


def test_overlap_volume_is_exact(plate_world: CollisionWorld) -> None:
    """Sunk 0.25 mm, turned 30 degrees: volume = 10 * 10 * 0.25 mm^3."""
    rep = plate_world.contacts(make_pose((3.0, 1.0, 4.75), _zrot(0.5)))
    assert rep.intersection_volume_mm3 == pytest.approx(25.0, rel=1e-9)
    assert rep.get(WORKBENCH).in_collision is False


def test_stats_count_calls(plate_world: CollisionWorld) -> None:
    """Counters grow with the queries."""
    before = dict(plate_world.stats)
    plate_world.is_free(make_pose((0, 0, 20)))
    plate_world.clearance(make_pose((0, 0, 20)))
    assert plate_world.stats["collide_calls"] > before["collide_calls"]
    assert plate_world.stats["distance_calls"] > before["distance_calls"]


# ---------------------------------------------------------------------------------------
# a body of several pieces


@pytest.fixture(scope="module")
def pieces_world() -> CollisionWorld:
    """Two 10 mm cubes (centres x = -20 and +20, nothing joining them) moving; obstacles:
    a thin fin (x -2..2, y 20..200) that fits between them, a block (x 60..160) and two
    2 mm pins far off (one obstacle)."""
    obstacles = {
        "fin": _box((4.0, 180.0, 100.0), (0.0, 110.0, 0.0)),
        "block": _box((100.0, 100.0, 100.0), (110.0, 0.0, 0.0)),
        "pins": cubes(2.0, (-300.0, 0.0, 0.0), (-300.0, 100.0, 0.0)),
    }
    return CollisionWorld.from_meshes(
        cubes(10.0, (-20.0, 0.0, 0.0), (20.0, 0.0, 0.0)), obstacles, bench_z=-200.0
    )


def test_every_query_covers_every_piece(pieces_world: CollisionWorld) -> None:
    """One reference point and radius for both; clearance, bench and contacts from the
    nearer piece; no piece is the body on its own."""
    w = pieces_world
    np.testing.assert_allclose(w.reference_point, (0.0, 0.0, 0.0), atol=1e-12)
    assert w.radius == pytest.approx(math.sqrt(25.0**2 + 2 * 5.0**2))
    assert len(w.pieces()) == 2
    # inner corners of the cubes (+-15, 5) to the fin's end corners (+-2, 20)
    assert w.clearance(make_pose((0.0, 0.0, 0.0))) == pytest.approx(math.hypot(13.0, 15.0))
    assert w.clearance(make_pose((30.0, 0.0, 0.0))) == pytest.approx(5.0)  # cube 2 to block
    tilt = make_pose((0.0, -100.0, 0.0), np.array([math.cos(0.25), 0.0, math.sin(0.25), 0.0]))
    low = 20.0 * math.sin(0.5) + 5.0 * (math.cos(0.5) + math.sin(0.5))
    assert w.bench_distance(tilt) == pytest.approx(200.0 - low, abs=1e-9)
    hit = w.contacts(make_pose((35.0, 0.0, 0.0)))
    assert hit.colliding == ["block"] and hit.get("block").intersection_volume_mm3 == 0.0
    sunk = w.contacts(make_pose((37.0, 0.0, 0.0))).get("block")
    assert sunk.intersection_volume_mm3 == pytest.approx(200.0, rel=1e-9)


@pytest.mark.parametrize("backend", ["fcl", "coal"])
def test_certificate_over_the_pieces_not_their_hull(
    pieces_world: CollisionWorld, backend: str
) -> None:
    """Sliding along y the fin passes between the cubes (certified free, though it cuts
    their hull); shifted 20 mm in x, cube 1 runs into it and the motion is refused."""
    world = CollisionWorld.from_meshes(
        pieces_world.moving_mesh,
        {n: m for n, m in pieces_world.obstacle_meshes.items()},
        bench_z=-200.0,
        certify_backend=backend,
    )
    a, b = make_pose((0.0, -30.0, 0.0)), make_pose((0.0, 250.0, 0.0))
    check = world.motion_is_free(a, b)
    assert check.free and 0.0 < check.min_clearance <= 13.0 + 1e-9  # fin to the inner faces
    shifted = world.motion_is_free(make_pose((20.0, -30.0, 0.0)), make_pose((20.0, 250.0, 0.0)))
    assert not shifted.free and 0.0 < shifted.s_collision < 1.0


def test_a_piece_wholly_inside_an_obstacle_is_found_per_piece(pieces_world: CollisionWorld) -> None:
    """Cube 2 deep inside the block, cube 1 out in the open: the surface checks see
    nothing, the per-piece volumes name cube 2."""
    w = pieces_world
    pose = make_pose((50.0, 0.0, 0.0))  # cube 2 at x 65..75 inside x 60..160, cube 1 at 25..35
    assert w.is_free(pose) and w.clearance(pose) == pytest.approx(5.0)  # from inside
    assert not w.contacts(pose).in_collision
    (hit,) = w.piece_overlaps(pose, 1e-6)
    assert (hit.obstacle, hit.kind, hit.body_piece, hit.body_pieces) == ("block", "inside", 2, 2)
    assert hit.volume_mm3 == pytest.approx(1000.0, rel=1e-9)
    assert "piece 2 of 2 of the body (centre [20, 0, 0] mm, local)" in hit.describe()
    # the whole body's volume says something is inside, not which piece
    assert w.intersection_volume(pose, ["block"]) == pytest.approx(1000.0, rel=1e-9)
    assert w.piece_overlaps(make_pose((0.0, -100.0, 0.0)), 1e-6) == []


def test_an_obstacle_piece_wholly_inside_the_body(pieces_world: CollisionWorld) -> None:
    """The second pin sits inside cube 1: named as that obstacle's piece."""
    pose = make_pose((-280.0, 100.0, 0.0))  # cube 1 centred on the pin at (-300, 100, 0)
    assert pieces_world.is_free(pose)
    (hit,) = pieces_world.piece_overlaps(pose, 1e-6)
    assert (hit.obstacle, hit.kind, hit.obstacle_piece, hit.body_piece) == ("pins", "around", 2, 1)
    assert hit.describe() == (
        "piece 2 of 2 of pins lies wholly inside piece 1 of 2 of the body "
        "(centre [-20, 0, 0] mm, local)"
    )


# ---------------------------------------------------------------------------------------
# the SM-465


@pytest.fixture(scope="module")
def sm465(sm465_scene: Path) -> CollisionWorld:
    """The SM-465 world with the mainshaft moving."""
    return CollisionWorld.from_scene(sm465_scene)


def _shifted(pose: np.ndarray, dx=0.0, dy=0.0, dz=0.0) -> np.ndarray:
    p = pose.copy()
    p[:3] += (dx, dy, dz)
    return p


def test_sm465_world_layout(sm465: CollisionWorld) -> None:
    """Obstacles, bench, reference point on the shaft axis and start placement."""
    assert sm465.moving_name == "primary_shaft_assembly"
    assert set(sm465.obstacle_names) == {"case", "secondary_shaft_assembly", WORKBENCH}
    assert sm465.bench_z == pytest.approx(-12.5, abs=1e-6)
    assert sm465.reference_point == pytest.approx([0.0, 0.0, 165.0], abs=0.01)
    assert sm465.radius == pytest.approx(166.0, abs=0.5)
    c = reference_point_world(sm465.start_pose, sm465.reference_point)
    assert c == pytest.approx([80.0, 0.0, 227.5], abs=0.01)


def test_sm465_start_touches_countershaft(sm465: CollisionWorld) -> None:
    """At the assembled pose: contact with the countershaft only, distance 0, zero volume,
    the contact region includes the coplanar gear faces at x = 6 mm."""
    start = sm465.start_pose
    assert not sm465.is_free(start)
    assert sm465.clearance(start) == 0.0
    rep = sm465.contacts(start)
    assert rep.colliding == ["secondary_shaft_assembly"]
    counter = rep.get("secondary_shaft_assembly")
    assert counter.distance_mm == 0.0
    assert counter.intersection_volume_mm3 == pytest.approx(0.0, abs=1e-9)
    assert np.any(np.abs(counter.contact_points[:, 0] - 6.0) < 1e-6)
    face = counter.regions[0]  # the largest region: the coplanar faces
    assert face["min"][0] == pytest.approx(6.0, abs=1e-6)
    assert face["max"][0] == pytest.approx(6.0, abs=1e-6)
    assert face["max"][1] - face["min"][1] > 10.0
    assert rep.get("case").distance_mm > 1.0


def test_sm465_start_neighbourhood(sm465: CollisionWorld) -> None:
    """+0.001 mm in x frees it; -0.001 mm overlaps about 0.047 mm^3."""
    start = sm465.start_pose
    plus = _shifted(start, dx=0.001)
    assert sm465.is_free(plus)
    assert sm465.clearance(plus) == pytest.approx(0.001, abs=1e-6)
    minus = _shifted(start, dx=-0.001)
    assert not sm465.is_free(minus)
    assert sm465.intersection_volume(minus) == pytest.approx(0.047, abs=0.002)


def test_sm465_pure_lift_needs_4_38_mm(sm465: CollisionWorld) -> None:
    """Lifting slides on the coplanar faces until about 4.38 mm, then the body is free."""
    start = sm465.start_pose
    assert not sm465.is_free(_shifted(start, dz=4.37))
    assert sm465.intersection_volume(_shifted(start, dz=2.0)) == pytest.approx(0.0, abs=1e-9)
    assert sm465.is_free(_shifted(start, dz=4.40))


def test_sm465_known_poses(sm465: CollisionWorld) -> None:
    """Lifted 10 mm: free; -30 mm in x: countershaft; 90 degrees about z: the case."""
    start = sm465.start_pose
    assert sm465.is_free(_shifted(start, dz=10.0))
    assert sm465.contacts(_shifted(start, dx=-30.0)).colliding == ["secondary_shaft_assembly"]
    c = reference_point_world(start, sm465.reference_point)
    q = quat_multiply(_zrot(math.pi / 2), start[3:7])
    turned = pose_from_reference(c, q, sm465.reference_point)
    assert "case" in sm465.contacts(turned).colliding


# ---------------------------------------------------------------------------------------
# bad scenes


def _copy_scene(src: Path, dst: Path) -> Path:
    shutil.copytree(src.parent, dst, dirs_exist_ok=True)
    return dst / src.name


def test_missing_scene(tmp_path: Path) -> None:
    """A missing scene.json names the file."""
    with pytest.raises(InputError, match="scene file not found"):
        CollisionWorld.from_scene(tmp_path / "nope.json")


def test_malformed_scene(tmp_path: Path) -> None:
    """Broken JSON, missing keys and a non-rigid placement are InputErrors."""
    bad = tmp_path / "scene.json"
    bad.write_text("{not json")
    with pytest.raises(InputError, match="scene.json"):
        CollisionWorld.from_scene(bad)
    bad.write_text(json.dumps({"bodies": [{"name": "a"}]}))
    with pytest.raises(InputError, match="'mesh' missing"):
        CollisionWorld.from_scene(bad)
    bad.write_text(
        json.dumps(
            {
                "bodies": [
                    {
                        "name": "a",
                        "mesh": "a.stl",
                        "placement": [[2, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]],
                    }
                ]
            }
        )
    )
    with pytest.raises(InputError, match="rigid"):
        CollisionWorld.from_scene(bad)


def test_missing_and_bad_stl(sm465_scene: Path, tmp_path: Path) -> None:
    """A missing or garbage STL is an InputError naming the STL."""
    scene = _copy_scene(sm465_scene, tmp_path / "s")
    data = json.loads(scene.read_text())
    stl = scene.parent / data["bodies"][0]["mesh"]
    stl.write_bytes(b"solid x\nthis is not an stl\n")
    with pytest.raises(InputError, match=stl.name):
        CollisionWorld.from_scene(scene)
    stl.unlink()
    with pytest.raises(InputError, match="mesh file not found"):
        CollisionWorld.from_scene(scene)


def test_unknown_moving_body_lists_names(sm465_scene: Path) -> None:
    """The error lists the bodies of the scene."""
    with pytest.raises(InputError, match="secondary_shaft_assembly"):
        CollisionWorld.from_scene(sm465_scene, moving="flywheel")
