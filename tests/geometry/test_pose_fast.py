"""The float fast paths of ``geometry.pose`` give the array paths' bits (seeded plans stay
byte-identical): one interpolated pose, a motion's samples on demand, rotation rows."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from geometry import pose as P
from tests.geometry import pose_reference as R
from tests.geometry.strategies import params, poses, positions, quaternions

#: motion parameters off the ends (s > 1 extrapolates, as the goal-region setup does)
inner = st.floats(-0.5, 1.5, allow_nan=False).filter(lambda s: s not in (0.0, 1.0))


def _near(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``b``'s position with an orientation 1e-13 from a's (the slerp's linear branch)."""
    return P.make_pose(b[:3], P.quat_normalize(a[3:] + 1e-13))


@settings(max_examples=300)
@given(poses, poses, positions, inner, st.booleans())
def test_one_pose_has_the_array_paths_bits(
    a: np.ndarray, b: np.ndarray, ref: np.ndarray, s: float, linear: bool
) -> None:
    b = _near(a, b) if linear else b
    ca, cb = P.reference_point_world(a, ref), P.reference_point_world(b, ref)
    want = R.interpolate_one(a, b, s, ref, ca, cb)
    assert np.array_equal(P.interpolate(a, b, s, ref, ca, cb), want)
    assert np.array_equal(P.interpolate(a, b, s, ref), want)
    assert np.array_equal(P.slerp(a[3:], b[3:], s), R.slerp_one(a[3:], b[3:], s))
    pose, c = P.interpolate_point(a, b, s, ref, ca, cb)
    assert np.array_equal(pose, want)
    assert np.array_equal(c, ca + s * (cb - ca))


@given(poses, poses, positions, st.sampled_from([0.0, 1.0]))
def test_interpolate_point_ends_are_the_ends(
    a: np.ndarray, b: np.ndarray, ref: np.ndarray, s: float
) -> None:
    ca, cb = P.reference_point_world(a, ref), P.reference_point_world(b, ref)
    pose, c = P.interpolate_point(a, b, s, ref, ca, cb)
    assert np.array_equal(pose, a if s == 0.0 else b)
    assert np.array_equal(c, ca + s * (cb - ca))


@settings(max_examples=200)
@given(poses, poses, positions, st.integers(2, 40), st.booleans(), st.booleans())
def test_motion_samples_have_the_batched_bits(
    a: np.ndarray, b: np.ndarray, ref: np.ndarray, n: int, linear: bool, centres: bool
) -> None:
    """Both batch paths (floats up to SMALL_BATCH rows, numpy beyond) and the former numpy
    path: every sample, asked in any order, equals its row."""
    b = _near(a, b) if linear else b
    ca, cb = P.reference_point_world(a, ref), P.reference_point_world(b, ref)
    s = np.arange(1, n, dtype=np.float64) / n
    batch = P.interpolate(a, b, s, ref, ca, cb)
    assert np.array_equal(batch, R.interpolate_many(a, b, s, ref, ca, cb))
    samples = P.MotionSamples(a, b, n, ref, *((ca, cb) if centres else ()))
    assert len(samples) == n - 1
    for k in reversed(range(1, n)):
        assert np.array_equal(samples.pose(k), batch[k - 1])


def test_motion_samples_reject_outside_indices() -> None:
    a = P.make_pose([0, 0, 0])
    b = P.make_pose([10, 0, 0], [0.0, 1.0, 0.0, 0.0])
    samples = P.MotionSamples(a, b, 4, [0, 0, 1])
    for k in (0, 4, -1):
        with pytest.raises(IndexError):
            samples.pose(k)
    assert len(P.MotionSamples(a, b, 1, [0, 0, 1])) == 0


@given(quaternions)
def test_rotation_rows_are_the_batched_matrix(q: np.ndarray) -> None:
    assert np.array_equal(np.array(P.rotation_rows(*q.tolist())), P.quat_to_matrix(q[None])[0])
    assert np.array_equal(P.quat_to_matrix(q), P.quat_to_matrix(q[None])[0])


@given(quaternions, positions)
def test_rotate_floats_is_the_array_rotation(q: np.ndarray, v: np.ndarray) -> None:
    assert np.array_equal(np.array(P.rotate_floats(*q, *v)), R.rotate_vector(q[None], v)[0])


@given(poses, poses, positions, st.lists(params, min_size=1, max_size=12))
def test_batched_slerp_matches_the_former_numpy_path(
    a: np.ndarray, b: np.ndarray, ref: np.ndarray, s: list[float]
) -> None:
    inside = np.array([min(max(x, 1e-9), 1.0 - 1e-9) for x in s])
    ca, cb = P.reference_point_world(a, ref), P.reference_point_world(b, ref)
    want = R.interpolate_many(a, b, inside, ref, ca, cb)
    assert np.array_equal(P.interpolate(a, b, inside, ref, ca, cb), want)
