"""The local controller: at most one step along the interpolated motion toward a target."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from planner.se3 import SE3Space
from planner.steer import steer

SPACE = SE3Space(np.array([0.0, 0.0, 10.0]), 25.0, [-500.0] * 3, [500.0] * 3)


def _pose(xyz: tuple[float, float, float], axis: tuple[float, float, float], deg: float):  # noqa: ANN202
    rv = np.radians(deg) * np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    x, y, z, w = Rotation.from_rotvec(rv).as_quat()
    return np.concatenate([np.asarray(xyz, dtype=float), [w, x, y, z]])


A = _pose((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), 0.0)
B = _pose((200.0, -50.0, 30.0), (1.0, 1.0, 0.0), 70.0)


def test_a_target_within_a_step_is_reached_exactly() -> None:
    d = SPACE.distance(A, B)
    pose, centre, reached, travelled = steer(SPACE, A, B, d + 1.0)
    assert reached and travelled == pytest.approx(d)
    np.testing.assert_array_equal(pose, B)
    np.testing.assert_allclose(centre, SPACE.center(B), atol=1e-12)
    pose[0] += 1.0  # a copy: the target is not aliased
    assert B[0] == 200.0


@pytest.mark.parametrize("step", [1.0, 17.5, 60.0])
def test_a_far_target_gets_one_step_along_the_motion(step: float) -> None:
    d = SPACE.distance(A, B)
    pose, centre, reached, travelled = steer(SPACE, A, B, step)
    assert not reached and travelled == step
    # the metric distance moved is the step, and the rest of the way makes up the total
    assert SPACE.distance(A, pose) == pytest.approx(step, rel=1e-9)
    assert SPACE.distance(pose, B) == pytest.approx(d - step, rel=1e-9)
    # on the interpolated motion, with its reference point (it moves on a line)
    np.testing.assert_allclose(pose, SPACE.interpolate(A, B, step / d), atol=1e-12)
    np.testing.assert_allclose(centre, SPACE.center(pose), atol=1e-9)
    assert np.linalg.norm(pose[3:]) == pytest.approx(1.0, abs=1e-12)


def test_given_distance_and_centres_are_used() -> None:
    """Passing the metric distance and the centres gives the same step (they are a cache)."""
    d = SPACE.distance(A, B)
    ca, cb = SPACE.center(A), SPACE.center(B)
    fast = steer(SPACE, A, B, 10.0, d, ca, cb)
    slow = steer(SPACE, A, B, 10.0)
    np.testing.assert_allclose(fast[0], slow[0], atol=1e-12)
    np.testing.assert_allclose(fast[1], slow[1], atol=1e-12)
    assert fast[2:] == slow[2:]
