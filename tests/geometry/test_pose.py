"""Pose maths: conversions, slerp, the reference-point interpolation and its bound."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from geometry import pose as P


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


def test_interpolation_endpoints_and_reference_point_is_linear() -> None:
    rng = np.random.default_rng(2)
    ref = np.array([10.0, -5.0, 165.0])
    a, b = _random_pose(rng), _random_pose(rng)
    s = np.linspace(0, 1, 11)
    poses = P.interpolate(a, b, s, ref)
    np.testing.assert_allclose(poses[0, :3], a[:3], atol=1e-9)
    np.testing.assert_allclose(poses[-1, :3], b[:3], atol=1e-9)
    c = P.reference_point_world(poses, ref)
    ca, cb = P.reference_point_world(a, ref), P.reference_point_world(b, ref)
    np.testing.assert_allclose(c, ca + s[:, None] * (cb - ca), atol=1e-9)
    # the rotation angle grows linearly along the slerp
    ang = np.array([P.quat_angle(a[3:], p[3:]) for p in poses])
    np.testing.assert_allclose(ang, s * P.quat_angle(a[3:], b[3:]), atol=1e-9)


def test_displacement_bound_bounds_every_point() -> None:
    rng = np.random.default_rng(3)
    ref = np.zeros(3)
    pts = rng.normal(size=(200, 3))
    pts *= 50.0 / np.linalg.norm(pts, axis=1, keepdims=True)  # points on a sphere r = 50
    for _ in range(20):
        a, b = _random_pose(rng), _random_pose(rng)
        bound = P.displacement_bound(a, b, ref, 50.0)
        pa = P.transform_points(a, pts)
        for s in np.linspace(0, 1, 9):
            ps = P.transform_points(P.interpolate(a, b, s, ref), pts)
            assert np.max(np.linalg.norm(ps - pa, axis=1)) <= s * bound + 1e-9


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
