"""The release segment out of the touching start."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import trimesh

from geometry.collision import CollisionWorld
from geometry.pose import make_pose
from geometry.release import ReleaseError, ReleaseSegment, find_release, verify_release_motion


def _box(extents, center=(0.0, 0.0, 0.0)) -> trimesh.Trimesh:
    return trimesh.creation.box(extents=extents).apply_translation(center)


@pytest.fixture(scope="module")
def sm465(sm465_scene: Path) -> CollisionWorld:
    """The SM-465 world with the mainshaft moving."""
    return CollisionWorld.from_scene(sm465_scene)


@pytest.fixture(scope="module")
def release(sm465: CollisionWorld) -> ReleaseSegment:
    """The SM-465 release segment at the default 0.5 mm target clearance."""
    return find_release(sm465, sm465.start_pose)


def test_sm465_release_is_a_short_lift(sm465: CollisionWorld, release: ReleaseSegment) -> None:
    """Sideways motions and rolls keep the tooth tips touching; the lift slides on the
    coplanar faces and is free from about 4.38 mm on."""
    assert release.direction == "+z"
    assert np.array_equal(release.start, sm465.start_pose)
    assert release.distance_mm == pytest.approx(5.3, abs=0.3)
    assert release.end[:2] == pytest.approx(sm465.start_pose[:2], abs=1e-12)
    assert release.end[3:] == pytest.approx(sm465.start_pose[3:], abs=1e-12)
    assert release.first_free_mm == pytest.approx(4.38, abs=0.02)
    assert release.max_intersection_volume_mm3 <= 1e-6
    assert release.contact_samples > 100


def test_sm465_release_end_clearance(sm465: CollisionWorld, release: ReleaseSegment) -> None:
    """The end pose has the target clearance and the reported value is the measured one."""
    assert release.end_clearance_mm >= release.target_clearance_mm == 0.5
    assert sm465.clearance(release.end) == pytest.approx(release.end_clearance_mm, abs=1e-9)
    assert release.end_clearance_mm < 0.5 + 1e-6  # the shortest such lift


def test_sm465_release_json(release: ReleaseSegment) -> None:
    """to_json carries the architecture keys and is serialisable."""
    js = release.to_json()
    for key in (
        "start",
        "end",
        "direction",
        "distance_mm",
        "max_intersection_volume_mm3",
        "end_clearance_mm",
        "candidates",
        "verification",
    ):
        assert key in js
    assert {c["direction"] for c in js["candidates"]} >= {"+x", "-x", "+z", "roll+"}
    json.dumps(js)


def test_sm465_sideways_release_interpenetrates(sm465: CollisionWorld) -> None:
    """A 0.5 mm push along -x overlaps the countershaft: rejected by the volume check."""
    end = sm465.start_pose.copy()
    end[0] -= 0.5
    out = verify_release_motion(sm465, sm465.start_pose, end)
    assert not out["ok"] and "interpenetration" in out["reason"]
    assert out["max_volume_mm3"] > 1e-6


def test_release_from_resting_contact() -> None:
    """A cube resting on a plate (face contact) and pinned at its sides by walls 0.001 mm
    away: the smallest release is straight up, as long as the target clearance."""
    obstacles = {
        "plate": _box((100.0, 100.0, 10.0), (0.0, 0.0, -5.0)),
        "left": _box((10.0, 100.0, 20.0), (-10.001, 0.0, 10.0)),
        "right": _box((10.0, 100.0, 20.0), (10.001, 0.0, 10.0)),
    }
    world = CollisionWorld.from_meshes(
        _box((10.0, 10.0, 10.0)), obstacles, start_pose=make_pose((0.0, 0.0, 5.0))
    )
    seg = find_release(world, target_clearance_mm=0.0005)
    assert seg.direction == "+z"
    assert seg.translation_mm == pytest.approx(0.0005, abs=1e-8)
    assert seg.max_intersection_volume_mm3 <= 1e-9


def test_release_of_a_free_start_is_empty() -> None:
    """A start already at the target clearance needs no release."""
    world = CollisionWorld.from_meshes(
        _box((2, 2, 2)), {"b": _box((2, 2, 2), (10, 0, 0))}, bench_z=-50.0
    )
    seg = find_release(world, make_pose((0.0, 0.0, 0.0)), target_clearance_mm=1.0)
    assert seg.direction == "none" and seg.distance_mm == 0.0


def test_release_impossible() -> None:
    """A cube shut in a closed box with 0.001 mm gaps all round cannot reach 0.01 mm."""
    gap, half = 0.001, 5.0
    walls = {}
    for axis in range(3):
        for sign in (-1.0, 1.0):
            centre = np.zeros(3)
            centre[axis] = sign * (half + gap + 5.0)
            size = np.full(3, 40.0)
            size[axis] = 10.0
            walls[f"w{axis}{int(sign)}"] = _box(size, centre)
    world = CollisionWorld.from_meshes(_box((10.0, 10.0, 10.0)), walls, bench_z=-100.0)
    assert world.clearance(make_pose((0, 0, 0))) == pytest.approx(gap, abs=1e-9)
    with pytest.raises(ReleaseError):
        find_release(
            world, make_pose((0.0, 0.0, 0.0)), target_clearance_mm=0.01, max_translation_mm=1.0
        )
