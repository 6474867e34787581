"""SE(3) space: the metric bounds body-point motion, interpolation, uniform SO(3) sampling."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from scipy import stats

from geometry import pose as P
from planner.se3 import SE3Space, random_quaternions


def _body() -> tuple[trimesh.Trimesh, np.ndarray, float]:
    mesh = trimesh.creation.annulus(r_min=5.0, r_max=30.0, height=120.0)
    mesh.apply_translation([10.0, -4.0, 50.0])  # the local origin is off the body
    lo, hi = mesh.bounds
    ref = (lo + hi) / 2.0
    radius = float(np.linalg.norm(mesh.vertices - ref, axis=1).max())
    return mesh, ref, radius


def _space(ref: np.ndarray, radius: float) -> SE3Space:
    return SE3Space(ref, radius, [-300.0, -300.0, -300.0], [300.0, 300.0, 300.0])


def test_metric_bounds_every_vertex_displacement() -> None:
    mesh, ref, radius = _body()
    space = _space(ref, radius)
    rng = np.random.default_rng(7)
    s = np.linspace(0.0, 1.0, 17)
    worst = 0.0
    for _ in range(80):
        a, b = space.sample_uniform(rng), space.sample_uniform(rng)
        if rng.random() < 0.5:  # also short motions
            b = space.interpolate(a, b, rng.uniform(0.0, 0.1))
        d = space.distance(a, b)
        poses = space.interpolate(a, b, s)
        x0 = P.transform_points(a, mesh.vertices)
        for si, p in zip(s, poses, strict=True):
            moved = np.linalg.norm(P.transform_points(p, mesh.vertices) - x0, axis=1).max()
            assert moved <= si * d + 1e-9
            if si > 0 and d > 0:
                worst = max(worst, moved / (si * d))
    assert worst > 0.5  # the bound is not vacuous


def test_space_delegates_to_the_one_metric_and_interpolation() -> None:
    """SE3Space's metric, centres and interpolation are geometry.pose's, to the bit."""
    _, ref, radius = _body()
    space = _space(ref, radius)
    rng = np.random.default_rng(1)
    for _ in range(100):
        a, b = space.sample_uniform(rng), space.sample_uniform(rng)
        d = space.distance(a, b)
        assert d == P.displacement_bound(a, b, ref, radius)
        assert d == space.distance(b, a)
        flipped = b.copy()
        flipped[3:] *= -1.0  # q and -q are the same orientation
        assert space.distance(a, flipped) == d
        many = space.distance_many(a, np.stack([a, b]))
        assert many[0] == pytest.approx(0.0, abs=1e-4) and many[1] == pytest.approx(d, abs=1e-9)
        s = rng.random(6)
        assert np.array_equal(space.interpolate(a, b, s), P.interpolate(a, b, s, ref))
        assert np.array_equal(space.interpolate(a, b, 0.37), P.interpolate(a, b, 0.37, ref))
        assert np.array_equal(space.center(a), P.reference_point_world(a, ref))


def test_uniform_samples_stay_in_bounds() -> None:
    _, ref, radius = _body()
    space = SE3Space(ref, radius, [-10.0, 0.0, 5.0], [10.0, 50.0, 6.0])
    rng = np.random.default_rng(3)
    poses = space.sample_uniform(rng, 500)
    c = space.center(poses)
    assert np.all(c >= space.lo - 1e-9) and np.all(c <= space.hi + 1e-9)
    np.testing.assert_allclose(np.linalg.norm(poses[:, 3:], axis=1), 1.0, atol=1e-12)
    assert all(space.contains(p) for p in poses[:20])


def test_so3_sampling_is_uniform() -> None:
    """Haar measure: the rotation angle has CDF (t - sin t) / pi, a rotated axis is uniform
    on the sphere (each coordinate uniform on [-1, 1]), and q is symmetric in sign."""
    rng = np.random.default_rng(12345)
    q = random_quaternions(rng, 20000)
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-12)
    angle = 2.0 * np.arccos(np.clip(np.abs(q[:, 0]), 0.0, 1.0))
    assert stats.kstest(angle, lambda t: (t - np.sin(t)) / np.pi).pvalue > 0.01
    r = P.quat_to_matrix(q)
    for col in range(3):
        for row in range(3):
            assert stats.kstest(r[:, row, col], stats.uniform(-1, 2).cdf).pvalue > 0.01
    # Euler-angle sampling would fail the angle test: a sanity check of the test's power
    from scipy.spatial.transform import Rotation

    eul = Rotation.from_euler("xyz", rng.uniform(-np.pi, np.pi, (20000, 3))).as_quat()
    bad = 2.0 * np.arccos(np.clip(np.abs(eul[:, 3]), 0.0, 1.0))
    assert stats.kstest(bad, lambda t: (t - np.sin(t)) / np.pi).pvalue < 1e-6


def test_contains_in_floats_is_the_array_test_at_the_bounds() -> None:
    """``contains`` for one pose (plain floats) gives the array formula's verdict, also
    within rounding of the widened bounds, for batches and for non-finite poses."""
    rng = np.random.default_rng(3)
    space = SE3Space(np.array([1.0, 2.0, 3.0]), 10.0, [-5.0, -5.0, -5.0], [5.0, 5.0, 5.0])

    def array_test(p: np.ndarray) -> bool:
        c = space.center(p)
        return bool(np.all(c >= space.lo - 1e-9) and np.all(c <= space.hi + 1e-9))

    verdicts = []
    for i in range(20_000):
        c = rng.uniform(-6.0, 6.0, 3)
        c[i % 3] = rng.choice([-5.0, 5.0]) + rng.choice([-2e-9, -1e-9, 0.0, 1e-9, 2e-9])
        p = space.from_center(c, P.quat_normalize(rng.normal(size=4)))
        verdicts.append(space.contains(p))
        assert verdicts[-1] == array_test(p)
    assert 0.2 < np.mean(verdicts) < 0.8
    batch = np.array([space.from_center([0.0, 0.0, 0.0], [1.0, 0, 0, 0])] * 2)
    assert space.contains(batch) and not space.contains(np.full(7, np.nan))
