"""The release out of a touching start: it leaves every contact at once, with a proof."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import trimesh

from geometry.collision import CollisionWorld
from geometry.collision.backends import FclBackend
from geometry.collision.certificate import certify_motion
from geometry.collision.release import (
    FIRST_PART_MM,
    ReleaseError,
    ReleaseSegment,
    certify_release_motion,
    find_release,
)
from geometry.pose import displacement_bound, interpolate, make_pose
from tests.planner.scenes import box


def _up(pose: np.ndarray, dz: float, dx: float = 0.0) -> np.ndarray:
    p = pose.copy()
    p[0] += dx
    p[2] += dz
    return p


def _free_after_first_part(
    world: CollisionWorld, a: np.ndarray, b: np.ndarray, contact_mm: float = 0.0
) -> None:
    """Independent checks of a release motion a -> b: exact python-fcl clearance > 0 at
    dense samples of its first FIRST_PART_MM after ``contact_mm`` (and after the start
    itself), and the rest certified by both backends."""
    travel = displacement_bound(a, b, world.reference_point, world.radius)
    s1 = FIRST_PART_MM / travel
    after = max(1e-9, 2.0 * contact_mm / FIRST_PART_MM)
    near = np.concatenate([np.geomspace(after, 1e-2, 8), np.linspace(0.05, 1.0, 20)]) * s1
    for s in near:
        assert world.clearance(interpolate(a, b, s, world.reference_point)) > 0.0, s
    p1 = interpolate(a, b, s1, world.reference_point)
    assert world.motion_is_free(p1, b).free
    assert certify_motion(world, p1, b, backend=FclBackend(world), method="advance").free


# ---------------------------------------------------------------------------------------
# the SM-465


@pytest.fixture(scope="module")
def sm465(sm465_scene: Path) -> CollisionWorld:
    """The SM-465 world with the mainshaft moving."""
    return CollisionWorld.from_scene(sm465_scene)


@pytest.fixture(scope="module")
def release(sm465: CollisionWorld) -> ReleaseSegment:
    """The SM-465 release at the default 0.5 mm target clearance."""
    return find_release(sm465, sm465.start_pose)


def test_sm465_release_leaves_every_contact_at_once(
    sm465: CollisionWorld, release: ReleaseSegment
) -> None:
    """The 2nd-gear face (normal +x) and the radially tangent tooth tips (normal about +z)
    both separate along a combined +x/+z translation: no rotation, no contact travel."""
    assert np.array_equal(release.start, sm465.start_pose)
    assert len(release.waypoints) == 2 and release.second is None
    assert release.contact_travel_mm == 0.0
    tw = release.twist
    assert tw is not None and tw.rotation_rate == 0.0
    assert tw.v[0] > 0.5 and tw.v[2] > 0.5 and abs(tw.v[1]) < 1e-9
    sep = release.separation
    assert sep["ok"] and sep["touching"] > 50 and sep["within_mm"] == 0.5
    assert sep["obstacles"].keys() == {"secondary_shaft_assembly"}
    assert sep["min_normal_speed"] > 0.6 and sep["lower_bound_mm"] > 0.006
    assert sep["dense"]["samples"] >= 20 and sep["dense"]["min_distance_mm"] > 0.0
    assert release.certificate["free"] and release.certificate["from_mm"] == FIRST_PART_MM
    # a translation along the twist, about 0.72 mm of travel to 0.5 mm clearance
    np.testing.assert_allclose(release.end[3:], sm465.start_pose[3:], atol=1e-12)
    assert release.distance_mm == pytest.approx(0.72, abs=0.03)
    assert release.end_clearance_mm >= release.target_clearance_mm == 0.5
    assert sm465.clearance(release.end) == pytest.approx(release.end_clearance_mm, abs=1e-9)


def test_sm465_release_is_free_after_the_start(
    sm465: CollisionWorld, release: ReleaseSegment
) -> None:
    """Distance > 0 at dense samples right after the start, the rest certified."""
    assert not sm465.is_free(release.start)
    _free_after_first_part(sm465, release.start, release.end)


def test_sm465_lift_slides_and_is_refused(sm465: CollisionWorld) -> None:
    """The old release, a pure +z lift, slides on the coplanar gear faces at x = 6 mm: its
    normal speed there is 0 and it is free only from about 4.38 mm on."""
    out = certify_release_motion(sm465, sm465.start_pose, _up(sm465.start_pose, 5.34))
    assert not out["ok"] and "does not leave every contact at once" in out["reason"]
    assert out["separation"]["min_normal_speed"] == pytest.approx(0.0, abs=1e-12)
    assert out["measured_contact_travel_mm"] == pytest.approx(4.37, abs=0.03)


def test_sm465_sideways_moves(sm465: CollisionWorld) -> None:
    """-x pushes into the countershaft; +x alone separates the faces but keeps the tooth
    tips within 0.016 mm (it never reaches the target clearance)."""
    s = sm465.start_pose
    out = certify_release_motion(sm465, s, _up(s, 0.0, dx=-0.5))
    assert not out["ok"] and out["separation"]["min_normal_speed"] < 0.0
    plus = certify_release_motion(sm465, s, _up(s, 0.0, dx=3.0))
    assert plus["ok"] and plus["contact_travel_mm"] == 0.0
    assert 0.01 < sm465.clearance(_up(s, 0.0, dx=3.0)) < 0.016


def test_sm465_release_json(release: ReleaseSegment) -> None:
    """to_json carries the contact travel, the direction, the proof; it is serialisable."""
    js = json.loads(json.dumps(release.to_json()))
    for key in ("contact_travel_mm", "direction", "twist", "end_clearance_mm", "separation"):
        assert key in js
    assert js["contact_travel_mm"] == 0.0 and js["segments"] == 1
    assert js["twist"]["rotation_axis"] is None
    assert js["direction"].startswith("translation (0.7")


# ---------------------------------------------------------------------------------------
# small scenes built touching, where the separating direction is known


def test_cube_resting_between_walls_lifts_straight_up() -> None:
    """A cube on a plate, walls 0.2 mm off two of its sides: straight up (+z) separates
    the face contact, and clears 0.5 mm once past the walls' tops (12 mm high): after
    12 + sqrt(0.5^2 - 0.2^2) = 12.458 mm."""
    obstacles = {
        "plate": box((100.0, 100.0, 10.0), (0.0, 0.0, -5.0)),
        "left": box((10.0, 100.0, 12.0), (-10.2, 0.0, 6.0)),
        "right": box((10.0, 100.0, 12.0), (10.2, 0.0, 6.0)),
    }
    world = CollisionWorld.from_meshes(
        box((10.0, 10.0, 10.0)), obstacles, start_pose=make_pose((0.0, 0.0, 5.0))
    )
    seg = find_release(world)
    np.testing.assert_allclose(seg.twist.v, [0.0, 0.0, 1.0], atol=1e-12)
    assert seg.twist.rotation_rate == 0.0 and seg.contact_travel_mm == 0.0
    assert seg.separation["obstacles"]["plate"]["touching"] > 0
    assert seg.separation["obstacles"]["left"]["touching"] == 0  # listed, 0.2 mm away
    assert 12.458 <= seg.distance_mm <= 12.458 * 1.02
    assert seg.end_clearance_mm >= 0.5
    _free_after_first_part(world, seg.start, seg.end)


def test_peg_touching_the_side_of_a_bore_moves_away_from_it() -> None:
    """A 32-sided peg (r 8) touching one face of a 32-sided bore (r 10): the release is
    the translation along that face's inward normal (+x), 0.5 mm long."""
    n = 32
    turn = trimesh.transformations.rotation_matrix(np.pi / n, [0, 0, 1])  # faces at +-x
    hole = trimesh.creation.cylinder(radius=10.0, height=40.0, sections=n).apply_transform(turn)
    plate = trimesh.boolean.difference([box((60.0, 60.0, 10.0)), hole], engine="manifold")
    peg = trimesh.creation.cylinder(radius=8.0, height=30.0, sections=n).apply_transform(turn)
    offset = 2.0 * np.cos(np.pi / n)
    world = CollisionWorld.from_meshes(
        peg, {"plate": plate}, bench_z=-100.0, start_pose=make_pose((-offset, 0.0, 0.0))
    )
    assert world.contacts(world.start_pose).colliding == ["plate"]
    seg = find_release(world)
    np.testing.assert_allclose(seg.twist.v, [1.0, 0.0, 0.0], atol=1e-9)
    assert seg.twist.rotation_rate == 0.0
    assert seg.contact_travel_mm < 1e-6  # the mesh's rounding: a gap of ~2e-7 mm below 0
    assert seg.distance_mm == pytest.approx(0.5, rel=0.01)
    assert seg.end_clearance_mm >= 0.5
    _free_after_first_part(world, seg.start, seg.end, seg.contact_travel_mm)


def test_resting_on_the_workbench() -> None:
    """A cube standing on the workbench half-space: the bench's hull-vertex pairs carry
    the contact, the release lifts it."""
    world = CollisionWorld.from_meshes(
        box((10.0, 10.0, 10.0)),
        {"far": box((5.0, 5.0, 5.0), (100.0, 0.0, 50.0))},
        bench_z=0.0,
        start_pose=make_pose((0.0, 0.0, 5.0)),
    )
    seg = find_release(world)
    assert seg.separation["obstacles"] == {"workbench": {"pairs": 4, "touching": 4}}
    np.testing.assert_allclose(seg.twist.v, [0.0, 0.0, 1.0], atol=1e-12)
    assert seg.end_clearance_mm >= 0.5


def test_a_straight_move_that_stalls_gets_a_second_segment() -> None:
    """A cube on a pedestal of its own footprint under a ceiling 0.2 mm above it: up is the
    only separating direction, but it stalls at 0.1 mm; from its best pose (0.08 mm up)
    the cube slides out +x, past the pedestal's and the ceiling's edges (x = 5): 10 mm
    plus about 0.49 mm to be 0.5 mm from both."""
    obstacles = {
        "pedestal": box((10.0, 10.0, 10.0), (0.0, 0.0, -5.0)),
        "ceiling": box((60.0, 100.0, 10.0), (-25.0, 0.0, 15.2)),
    }
    world = CollisionWorld.from_meshes(
        box((10.0, 10.0, 10.0)), obstacles, bench_z=-50.0, start_pose=make_pose((0, 0, 5.0))
    )
    seg = find_release(world)
    assert len(seg.waypoints) == 3
    start, mid, end = seg.waypoints
    np.testing.assert_allclose(seg.twist.v, [0.0, 0.0, 1.0], atol=1e-12)
    assert mid[2] - start[2] == pytest.approx(0.08, abs=1e-9)
    assert seg.second["direction"] == "+x"
    assert 10.49 <= end[0] - mid[0] <= 10.49 * 1.02
    assert seg.end_clearance_mm >= 0.5
    assert certify_release_motion(world, start, mid)["ok"]
    assert world.motion_is_free(mid, end).free


def _square_peg_in_a_close_hole(gap: float) -> CollisionWorld:
    """A 10 mm square peg, 40 mm long, standing on the bench in a square hole ``gap`` mm
    wider on every side through a 20 mm block (a tube of four walls): up is the only way,
    and the walls stay ``gap`` mm away for the first 20 mm."""
    half, wall = 5.0 + gap, 20.0
    walls = {
        f"wall{k}": box(size, centre)
        for k, (size, centre) in enumerate(
            [
                ((wall, 2 * half + 2 * wall, 20.0), (half + wall / 2, 0.0, 10.0)),
                ((wall, 2 * half + 2 * wall, 20.0), (-half - wall / 2, 0.0, 10.0)),
                ((2 * half, wall, 20.0), (0.0, half + wall / 2, 10.0)),
                ((2 * half, wall, 20.0), (0.0, -half - wall / 2, 10.0)),
            ]
        )
    }
    return CollisionWorld.from_meshes(
        box((10.0, 10.0, 40.0)), walls, bench_z=0.0, start_pose=make_pose((0.0, 0.0, 20.0))
    )


@pytest.mark.filterwarnings("error::RuntimeWarning")  # the LP once gave a NaN twist here
def test_a_tight_fit_ends_the_release_at_its_best_clearance() -> None:
    """A peg standing on the bench in a hole 0.2 mm wider on every side cannot be 0.5 mm
    from everything within 20 mm of travel: the release (straight up, leaving the bench at
    once) ends at the walls' 0.2 mm, marked a tight fit, instead of refusing the start."""
    world = _square_peg_in_a_close_hole(0.2)
    seg = find_release(world)
    assert seg.tight and seg.to_json()["tight_fit"] is True
    np.testing.assert_allclose(seg.twist.v, [0.0, 0.0, 1.0], atol=1e-12)
    assert seg.end_clearance_mm == pytest.approx(0.2, abs=1e-6)
    assert certify_release_motion(world, seg.start, seg.end)["ok"]


def test_a_fit_too_tight_for_a_release_is_refused_with_its_clearance() -> None:
    """Below TIGHT_MIN_FRACTION of the target (0.005 mm of 0.5) the start is refused, and
    the message says how far the separating motion got."""
    world = _square_peg_in_a_close_hole(0.004)
    with pytest.raises(ReleaseError, match=r"stalls at 0\.00[34]\d* mm clearance"):
        find_release(world)


def test_a_plank_pinned_at_opposite_ends_must_turn() -> None:
    """A plank pressed down at its left end and up at its right end: no translation leaves
    both contacts, a turn about y does (rotations are candidates)."""
    obstacles = {
        "above_left": box((1.0, 4.0, 2.0), (-4.5, 0.0, 2.0)),
        "below_right": box((1.0, 4.0, 2.0), (4.5, 0.0, -2.0)),
    }
    world = CollisionWorld.from_meshes(
        box((10.0, 2.0, 2.0)), obstacles, bench_z=-50.0, start_pose=make_pose((0, 0, 0))
    )
    with pytest.raises(ReleaseError, match="lock"):
        find_release(world, rotation=False)
    seg = find_release(world)
    tw = seg.twist
    assert tw.rotation_rate > 0.0 and abs(tw.omega[1]) / tw.rotation_rate > 0.9
    assert seg.contact_travel_mm == 0.0 and seg.end_clearance_mm >= 0.5
    _free_after_first_part(world, seg.start, seg.end)


def test_locked_and_penetrating_starts_are_refused() -> None:
    """A cube touching all six walls of a closed box cannot move; one sunk 0.01 mm into a
    plate penetrates it."""
    walls = {}
    for axis in range(3):
        for sign in (-1.0, 1.0):
            centre = np.zeros(3)
            centre[axis] = sign * 10.0
            size = np.full(3, 40.0)
            size[axis] = 10.0
            walls[f"w{axis}{int(sign)}"] = box(size, centre)
    locked = CollisionWorld.from_meshes(box((10.0, 10.0, 10.0)), walls, bench_z=-100.0)
    with pytest.raises(ReleaseError, match="lock"):
        find_release(locked, make_pose((0.0, 0.0, 0.0)))
    sunk = CollisionWorld.from_meshes(
        box((10.0, 10.0, 10.0)),
        {"plate": box((100.0, 100.0, 10.0), (0.0, 0.0, -5.0))},
        bench_z=-50.0,
        start_pose=make_pose((0.0, 0.0, 4.99)),
    )
    with pytest.raises(ReleaseError, match="penetrates plate"):
        find_release(sunk)


def test_release_of_a_free_start_is_empty() -> None:
    """A start already at the target clearance needs no release."""
    world = CollisionWorld.from_meshes(
        box((2, 2, 2)), {"b": box((2, 2, 2), (10, 0, 0))}, bench_z=-50.0
    )
    seg = find_release(world, make_pose((0.0, 0.0, 0.0)), target_clearance_mm=1.0)
    assert seg.direction == "none" and seg.distance_mm == 0.0 and len(seg.waypoints) == 1


def test_stated_contact_travel() -> None:
    """A cube resting on a 0.01 mm wide ridge under its left edge, slid +x: it slides for
    0.01 mm. Refused when stated to separate at once; accepted when the stated contact
    travel covers the slide (no interpenetration along it, certified after); a push down
    into the ridge is refused either way."""
    world = CollisionWorld.from_meshes(
        box((10.0, 10.0, 10.0)),
        {"ridge": box((0.01, 20.0, 5.0), (-4.995, 0.0, -2.5))},
        bench_z=-50.0,
        start_pose=make_pose((0.0, 0.0, 5.0)),
    )
    a = world.start_pose
    b = _up(a, 0.0, dx=2.0)
    out = certify_release_motion(world, a, b)
    assert not out["ok"] and "does not leave every contact at once" in out["reason"]
    assert out["measured_contact_travel_mm"] == pytest.approx(0.01, abs=1e-9)
    ok = certify_release_motion(world, a, b, contact_travel_mm=0.012)
    assert ok["ok"] and ok["separation"]["max_intersection_volume_mm3"] <= 1e-6
    down = certify_release_motion(world, a, _up(a, -0.5), contact_travel_mm=0.012)
    assert not down["ok"] and "interpenetration" in down["reason"]
