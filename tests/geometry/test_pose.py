"""Pose maths: conversions, slerp, the reference-point interpolation and the SE(3) metric."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from geometry import pose as P
from tests.geometry.strategies import params, poses, positions, radii


def _random_pose(rng: np.random.Generator) -> np.ndarray:
    q = Rotation.random(random_state=rng).as_quat()  # x, y, z, w
    return P.make_pose(rng.uniform(-100, 100, 3), [q[3], q[0], q[1], q[2]])


def test_quat_to_matrix_matches_scipy() -> None:
    rng = np.random.default_rng(0)
    for _ in range(20):
        r = Rotation.random(random_state=rng)
        x, y, z, w = r.as_quat()
        np.testing.assert_allclose(P.quat_to_matrix([w, x, y, z]), r.as_matrix(), atol=1e-12)


def test_matrix_round_trip() -> None:
    rng = np.random.default_rng(1)
    for _ in range(20):
        pose = _random_pose(rng)
        back = P.matrix_to_pose(P.pose_to_matrix(pose))
        if np.dot(back[3:], pose[3:]) < 0:
            back[3:] *= -1
        np.testing.assert_allclose(back, pose, atol=1e-10)


def test_openscad_rotation_order_is_rz_ry_rx() -> None:
    # rotate([0, 90, 0]) maps local +z onto world +x (the mainshaft's axis at the start).
    m = Rotation.from_euler("xyz", [0, 90, 0], degrees=True).as_matrix()
    np.testing.assert_allclose(m @ [0, 0, 1], [1, 0, 0], atol=1e-12)


def test_matrix_to_pose_rejects_non_rigid() -> None:
    m = np.eye(4)
    m[0, 0] = 2.0
    with pytest.raises(ValueError):
        P.matrix_to_pose(m)


def test_rotate_vector_is_the_rotation_matrix() -> None:
    rng = np.random.default_rng(5)
    q = np.array([_random_pose(rng)[3:] for _ in range(30)])
    v = rng.normal(size=3) * 70.0
    np.testing.assert_allclose(P.rotate_vector(q, v), P.quat_to_matrix(q) @ v, atol=1e-12)
    # one quaternion and a batch of them give the same bits
    assert all(
        np.array_equal(P.rotate_vector(qi, v), row)
        for qi, row in zip(q, P.rotate_vector(q, v), strict=True)
    )


def test_interpolation_reference_point_is_linear_and_angle_grows_linearly() -> None:
    rng = np.random.default_rng(2)
    ref = np.array([10.0, -5.0, 165.0])
    a, b = _random_pose(rng), _random_pose(rng)
    s = np.linspace(0, 1, 11)
    poses = P.interpolate(a, b, s, ref)
    c = P.reference_point_world(poses, ref)
    ca, cb = P.reference_point_world(a, ref), P.reference_point_world(b, ref)
    np.testing.assert_allclose(c, ca + s[:, None] * (cb - ca), atol=1e-9)
    ang = np.array([P.quat_angle(a[3:], p[3:]) for p in poses])
    np.testing.assert_allclose(ang, s * P.quat_angle(a[3:], b[3:]), atol=1e-9)


def test_scalar_interpolation_equals_batched() -> None:
    rng = np.random.default_rng(4)
    for _ in range(50):
        a, b = _random_pose(rng), _random_pose(rng)
        ref = rng.normal(size=3) * 40.0
        s = float(rng.uniform())
        np.testing.assert_allclose(
            P.interpolate(a, b, s, ref), P.interpolate(a, b, np.array([s]), ref)[0], atol=1e-10
        )
    # nearly identical orientations take the linear branch in both forms
    a = P.make_pose([0, 0, 0], [1, 0, 0, 0])
    b = P.make_pose([10, 0, 0], [1, 1e-9, 0, 0])
    np.testing.assert_allclose(
        P.interpolate(a, b, 0.5, [0, 0, 5]), P.interpolate(a, b, np.array([0.5]), [0, 0, 5])[0]
    )
    # parameters of any shape
    assert P.interpolate(a, b, np.zeros((2, 3)), [0, 0, 5]).shape == (2, 3, 7)


@settings(max_examples=200)
@given(poses, poses, positions, st.lists(params, min_size=1, max_size=P.SMALL_BATCH))
def test_small_batches_give_the_numpy_paths_bits(
    a: np.ndarray, b: np.ndarray, ref: np.ndarray, s: list[float]
) -> None:
    """A few poses are computed row by row in floats, more in numpy: the same operations
    in the same order, so the same bits (plans stay byte-identical across the switch)."""
    small = P.interpolate(a, b, np.array(s), ref)
    rotated = P.rotate_vector(small[:, 3:], ref)
    saved = P.SMALL_BATCH
    try:
        P.SMALL_BATCH = 0  # every batch through numpy
        assert np.array_equal(small, P.interpolate(a, b, np.array(s), ref))
        assert np.array_equal(rotated, P.rotate_vector(small[:, 3:], ref))
    finally:
        P.SMALL_BATCH = saved
    # nearly equal orientations (the linear branch) too
    near = P.make_pose(b[:3], P.quat_normalize(a[3:] + 1e-13))
    small = P.interpolate(a, near, np.array(s), ref)
    P.SMALL_BATCH = 0
    try:
        assert np.array_equal(small, P.interpolate(a, near, np.array(s), ref))
    finally:
        P.SMALL_BATCH = saved


@given(poses, poses, positions)
def test_interpolation_endpoints_are_exact(a: np.ndarray, b: np.ndarray, ref: np.ndarray) -> None:
    assert np.array_equal(P.interpolate(a, b, 0.0, ref), a)
    assert np.array_equal(P.interpolate(a, b, 1.0, ref), b)
    ends = P.interpolate(a, b, np.array([0.0, 0.5, 1.0]), ref)
    assert np.array_equal(ends[0], a) and np.array_equal(ends[2], b)


@given(poses, poses, positions, st.lists(params, min_size=1, max_size=8))
def test_interpolated_quaternions_are_unit(
    a: np.ndarray, b: np.ndarray, ref: np.ndarray, s: list[float]
) -> None:
    out = P.interpolate(a, b, np.array(s), ref)
    np.testing.assert_allclose(np.linalg.norm(out[:, 3:], axis=1), 1.0, atol=1e-12)
    one = P.interpolate(a, b, s[0], ref)
    assert abs(np.linalg.norm(one[3:]) - 1.0) <= 1e-12


@given(poses, poses, radii)
def test_metric_is_symmetric_and_sign_blind(a: np.ndarray, b: np.ndarray, r: float) -> None:
    ca, cb = a[:3], b[:3]
    d = P.se3_metric(ca, a[3:], cb, b[3:], r)
    assert d == P.se3_metric(cb, b[3:], ca, a[3:], r)
    assert d == P.se3_metric(ca, a[3:], cb, -b[3:], r)
    # acos near 1 turns one rounding of the dot product into up to ~3e-8 rad
    assert P.se3_metric(ca, a[3:], ca, a[3:], r) <= 1e-7 * r
    many = P.se3_metric(ca, a[3:], np.stack([cb, ca]), np.stack([b[3:], a[3:]]), r)
    assert many[0] == pytest.approx(d, rel=1e-12, abs=1e-7 * r)
    assert many[1] <= 1e-7 * r


@given(poses, poses, poses, radii)
def test_metric_triangle_inequality(a: np.ndarray, b: np.ndarray, c: np.ndarray, r: float) -> None:
    def d(x: np.ndarray, y: np.ndarray) -> float:
        return float(P.se3_metric(x[:3], x[3:], y[:3], y[3:], r))

    assert d(a, c) <= d(a, b) + d(b, c) + 1e-9 * (1.0 + d(a, b) + d(b, c))


@settings(max_examples=60)
@given(poses, poses, positions, st.lists(params, min_size=1, max_size=5))
def test_displacement_bound_bounds_every_vertex(
    a: np.ndarray, b: np.ndarray, ref: np.ndarray, s: list[float]
) -> None:
    """No point within ``radius`` of the reference point moves farther than s * B by s."""
    rng = np.random.default_rng(0)
    radius = 80.0
    pts = rng.normal(size=(64, 3))
    pts *= radius * rng.uniform(0.0, 1.0, (64, 1)) / np.linalg.norm(pts, axis=1, keepdims=True)
    pts += ref
    bound = P.displacement_bound(a, b, ref, radius)
    x0 = P.transform_points(a, pts)
    for si in s:
        moved = np.linalg.norm(P.transform_points(P.interpolate(a, b, si, ref), pts) - x0, axis=1)
        assert moved.max() <= si * bound + 1e-9 * (1.0 + bound)


@settings(max_examples=300)
@given(poses, poses, positions, st.lists(params, min_size=1, max_size=6))
def test_motion_interpolator_gives_interpolates_bits(
    a: np.ndarray, b: np.ndarray, ref: np.ndarray, s: list[float]
) -> None:
    """The certificate's per-query poses (``MotionInterpolator``, plain floats with the
    motion's constants kept) are the scalar ``interpolate``'s bits: on the slerp branch, on
    the linear one (nearly equal orientations) and across the antipodal sign flip."""
    near = P.make_pose(b[:3], P.quat_normalize(a[3:] + 1e-13))
    flipped = np.concatenate([b[:3], -b[3:]])
    for end in (b, near, flipped):
        line = P.MotionInterpolator(a, end, ref)
        for si in [*s, 0.0, 1.0]:
            assert np.array_equal(line.pose(si), P.interpolate(a, end, si, ref))
    # the end reference points may be passed in, as ``interpolate`` takes them
    ca, cb = P.reference_point_world(a, ref), P.reference_point_world(b, ref)
    line = P.MotionInterpolator(a, b, ref, ca, cb)
    assert np.array_equal(line.pose(s[0]), P.interpolate(a, b, s[0], ref, ca, cb))
