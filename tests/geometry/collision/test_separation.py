"""Separating planes, clipping, twists and the proven distance bound."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st

from geometry.collision import CollisionWorld
from geometry.collision.separation import (
    SeparationError,
    Twist,
    clip_to_reach,
    feature_pairs,
    lower_bound,
    normal_speeds,
    prove_separation,
    separating_planes,
    separating_twist,
)
from geometry.pose import interpolate, make_pose, reference_point_world
from tests.planner.scenes import box


def test_separating_planes_face_to_face_and_side_by_side() -> None:
    """Facing coplanar triangles get the obstacle's outward normal; triangles lying side by
    side in one plane (outward normals alike) get the plane through their common edge."""
    a = np.array([[[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]]])  # normal -z
    b = np.array([[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]])  # normal +z
    n, h = separating_planes(a, b)
    np.testing.assert_allclose(n[0], [0.0, 0.0, 1.0], atol=1e-12)
    assert h[0] == pytest.approx(0.0, abs=1e-12)
    # both in the plane x = 5 with normals +x, one above z = 0, one below
    side_a = np.array([[[5.0, 0.0, 0.0], [5.0, 1.0, 0.0], [5.0, 0.0, 1.0]]])
    side_b = np.array([[[5.0, 0.0, 0.0], [5.0, 0.0, -1.0], [5.0, 1.0, 0.0]]])
    n, _ = separating_planes(side_a, side_b)
    np.testing.assert_allclose(n[0], [0.0, 0.0, 1.0], atol=1e-12)


def test_separating_planes_of_apart_triangles_bound_their_distance() -> None:
    """For triangles apart, the plane's gap is a lower bound on their distance."""
    rng = np.random.default_rng(5)
    a = rng.normal(size=(200, 3, 3))
    b = rng.normal(size=(200, 3, 3)) + np.array([0.0, 0.0, 4.0])
    n, h = separating_planes(a, b)
    gap = (np.einsum("pij,pj->pi", a, n) - h[:, None]).min(axis=1)
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0)
    for i in range(0, 200, 20):
        pts = trimesh.sample.sample_surface(trimesh.Trimesh(a[i], [[0, 1, 2]]), 200, seed=1)[0]
        d = trimesh.triangles.closest_point(np.repeat(b[i : i + 1], len(pts), 0), pts)
        assert np.linalg.norm(pts - d, axis=1).min() >= gap[i] - 1e-9


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 10_000), st.floats(0.05, 2.0))
def test_clip_keeps_every_point_within_reach(seed: int, reach: float) -> None:
    """Any point of triangle a within ``reach`` of triangle b lies in the convex hull of the
    clipped points: no linear function is smaller there than at all of them."""
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(1, 3, 3)) * 3.0
    b = a + rng.normal(size=(1, 3, 3))
    weights, near = clip_to_reach(a, b, reach)
    pts = np.einsum("pkv,pvj->pkj", weights, a)[0]
    lam = rng.dirichlet(np.ones(3), size=400)
    samples = lam @ a[0]
    closest = trimesh.triangles.closest_point(np.repeat(b, len(samples), 0), samples)
    inside = np.linalg.norm(samples - closest, axis=1) < reach
    if inside.any():
        assert near[0]
    for _ in range(5):
        f = rng.normal(size=3)
        assert np.all(samples[inside] @ f >= (pts @ f).min() - 1e-9)
    assert np.all(weights >= -1e-9)  # the points lie on a
    np.testing.assert_allclose(weights.sum(axis=2), 1.0)


def test_twist_of_a_motion_and_back() -> None:
    """Twist.of_motion and Twist.pose invert each other along the interpolation."""
    ref = np.array([1.0, 2.0, 3.0])
    a = make_pose((10.0, 0.0, 5.0), (0.9, 0.1, -0.3, 0.2))
    b = make_pose((12.0, -1.0, 6.0), (0.8, 0.3, -0.2, 0.4))
    tw = Twist.of_motion(a, b, ref, radius=20.0)
    assert np.linalg.norm(tw.v) + 20.0 * tw.rotation_rate == pytest.approx(1.0)
    from geometry.pose import displacement_bound

    travel = displacement_bound(a, b, ref, 20.0)
    for s in (0.0, 0.3, 1.0):
        np.testing.assert_allclose(
            tw.pose(a, ref, s * travel), interpolate(a, b, s, ref), atol=1e-12
        )
    assert "rotation" in tw.describe() and tw.to_json()["rotation_axis"] is not None


@pytest.fixture(scope="module")
def resting() -> CollisionWorld:
    """A cube resting on a plate, a block 0.3 mm off its +x side."""
    obstacles = {
        "plate": box((100.0, 100.0, 10.0), (0.0, 0.0, -5.0)),
        "block": box((10.0, 10.0, 10.0), (10.3, 0.0, 5.0)),
    }
    return CollisionWorld.from_meshes(
        box((10.0, 10.0, 10.0)), obstacles, bench_z=-40.0, start_pose=make_pose((0, 0, 5.0))
    )


def test_feature_pairs_and_the_twist(resting: CollisionWorld) -> None:
    """The plate touches (normal +z), the block is listed 0.3 mm off (normal -x); the LP's
    twist lifts the cube straight up (the block is far for the 0.05 mm horizon)."""
    pairs = feature_pairs(resting, resting.start_pose, 0.5)
    summary = pairs.summary()
    assert summary["obstacles"]["plate"]["touching"] > 0
    assert summary["obstacles"]["block"] == {
        "pairs": summary["obstacles"]["block"]["pairs"],
        "touching": 0,
    }
    names = np.array(pairs.names)
    assert np.allclose(pairs.normals[names == "plate"], [0.0, 0.0, 1.0], atol=1e-12)
    assert np.allclose(pairs.normals[names == "block"], [-1.0, 0.0, 0.0], atol=1e-12)
    center = reference_point_world(resting.start_pose, resting.reference_point)
    tw, z = separating_twist(pairs, center, resting.radius, 0.05)
    assert z == pytest.approx(0.05)
    np.testing.assert_allclose(tw.v, [0.0, 0.0, 1.0], atol=1e-12)
    proof = prove_separation(pairs, tw, center, 0.01)
    assert proof["ok"] and proof["contact_travel_mm"] == 0.0
    assert proof["min_normal_speed"] == pytest.approx(tw.v[2])


@settings(max_examples=25, deadline=None)
@given(
    st.floats(-1.0, 1.0),
    st.floats(-1.0, 1.0),
    st.floats(0.05, 1.0),
    st.floats(-0.02, 0.02),
    st.floats(-0.02, 0.02),
    st.floats(0.0, 0.045),
)
def test_the_bound_never_exceeds_the_exact_distance(
    resting: CollisionWorld, vx: float, vy: float, vz: float, wx: float, wy: float, t: float
) -> None:
    """Along any twist (rotations included), the proven L(t) is at most the exact distance
    (within the 0.05 mm reach, where it can be positive)."""
    w = np.array([wx, wy, 0.0])
    v = np.array([vx, vy, vz])
    size = np.linalg.norm(v) + resting.radius * np.linalg.norm(w)
    tw = Twist(v / size, w / size, resting.radius)
    start = resting.start_pose
    pairs = feature_pairs(resting, start, 0.5)
    center = reference_point_world(start, resting.reference_point)
    bound = lower_bound(pairs, normal_speeds(pairs, tw, center), tw, t)
    pose = tw.pose(start, resting.reference_point, t)
    exact = resting.clearance(pose) if resting.is_free(pose) else 0.0
    assert exact >= bound - 1e-9


def test_penetration_is_refused(resting: CollisionWorld) -> None:
    """0.01 mm down into the plate: the triangles cross."""
    with pytest.raises(SeparationError, match="penetrates plate"):
        feature_pairs(resting, make_pose((0.0, 0.0, 4.99)), 0.5)
