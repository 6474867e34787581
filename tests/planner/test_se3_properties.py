"""SE(3) space properties (hypothesis, the repository's derandomised profile): the metric
along the interpolated motion, the batched metric, centres, and sampling within bounds."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.se3 import SE3Space
from tests.geometry.strategies import params, poses, positions, quaternions

spaces = st.builds(
    lambda ref, r: SE3Space(ref, r, [-250.0] * 3, [250.0] * 3),
    st.tuples(*[st.floats(-50.0, 50.0)] * 3).map(np.array),
    st.floats(1.0, 200.0),
)


@given(spaces, poses, poses, params)
def test_the_metric_grows_linearly_along_the_motion(
    space: SE3Space, a: np.ndarray, b: np.ndarray, s: float
) -> None:
    """Reference point linear and slerp at constant rate: the pose at s is s of the way."""
    m = space.interpolate(a, b, s)
    total = space.distance(a, b)
    # the angle between nearby orientations is an arccos: about 1e-8 rad of rounding
    tol = 1e-9 * (1.0 + total) + 2e-7 * space.radius
    assert abs(space.distance(a, m) - s * total) <= tol
    assert abs(space.distance(m, b) - (1.0 - s) * total) <= tol


@given(spaces, poses, st.lists(poses, min_size=1, max_size=6))
def test_batched_distances_are_the_single_ones(
    space: SE3Space, a: np.ndarray, others: list[np.ndarray]
) -> None:
    batch = space.distance_many(a, np.vstack(others))
    single = [space.distance(a, b) for b in others]
    # two roundings of the same arccos: about 1e-8 rad apart near a zero angle
    np.testing.assert_allclose(batch, single, rtol=1e-12, atol=2e-7 * space.radius)


@given(spaces, positions, quaternions)
def test_a_pose_from_its_centre_has_that_centre(
    space: SE3Space, c: np.ndarray, q: np.ndarray
) -> None:
    pose = space.from_center(c, q)
    np.testing.assert_allclose(space.center(pose), c, atol=1e-9)
    np.testing.assert_array_equal(pose[3:], q)


@settings(max_examples=40)
@given(spaces, st.integers(0, 2**32 - 1), st.floats(0.1, 500.0))
def test_samples_stay_in_bounds_with_unit_quaternions(
    space: SE3Space, seed: int, sigma: float
) -> None:
    rng = np.random.default_rng(seed)
    uniform = space.sample_uniform(rng, 16)
    near = [space.sample_near(rng, p, sigma) for p in uniform[:4]]
    for p in [*uniform, *near]:
        assert space.contains(p)
        assert abs(np.linalg.norm(p[3:]) - 1.0) < 1e-12
