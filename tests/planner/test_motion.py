"""The motion validator's discrete check: bisection order, spacing, the known-free end."""

from __future__ import annotations

import numpy as np
import pytest

from planner.motion import MotionValidator, bisection_order
from planner.se3 import SE3Space
from tests.planner.fakes import FakeWorld

A = np.array([-50.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
B = np.array([50.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0])


class CountingWorld(FakeWorld):
    """A FakeWorld that records the x of every pose it is asked about."""

    def __init__(self, *args: object, **kwargs: object) -> None:
        super().__init__(*args, **kwargs)  # type: ignore[arg-type]
        self.asked: list[float] = []

    def is_free(self, pose: np.ndarray) -> bool:
        self.asked.append(float(pose[0]))
        return super().is_free(pose)


def _validator(world: FakeWorld, resolution: float) -> MotionValidator:
    space = SE3Space(world.reference_point, world.radius, [-100.0] * 3, [100.0] * 3)
    return MotionValidator(world, space, resolution)


@pytest.mark.parametrize("n", [1, 2, 3, 7, 16, 25])
def test_bisection_order_visits_each_pose_once_end_first(n: int) -> None:
    order = bisection_order(n)
    assert order[0] == n
    assert sorted(order) == list(range(1, n + 1))
    if n >= 4:
        assert order[1] == n // 2  # the midpoint right after the end


def test_discrete_checks_every_pose_at_the_resolution() -> None:
    world = CountingWorld(visible=[], radius=1.0)
    mv = _validator(world, 10.0)
    assert mv.discrete(A, B)
    # 100 mm at 10 mm: poses at x = -40, -30, ..., 50 (a excluded), the end first
    assert world.asked[0] == pytest.approx(50.0)
    assert sorted(world.asked) == pytest.approx(list(np.arange(-40.0, 51.0, 10.0)))
    assert mv.discrete_checks == 10


def test_known_free_end_is_not_checked_again() -> None:
    # the end pose sits inside a box: a normal check fails there at once ...
    world = CountingWorld(visible=[((50.0, 0.0, 0.0), (2.0, 2.0, 2.0))], radius=1.0)
    mv = _validator(world, 10.0)
    assert not mv.discrete(A, B)
    assert world.asked == [pytest.approx(50.0)]
    # ... while a caller vouching for the end gets only the interior checked
    world.asked.clear()
    assert mv.discrete(A, B, end_known_free=True)
    assert 50.0 not in world.asked
    assert sorted(world.asked) == pytest.approx(list(np.arange(-40.0, 41.0, 10.0)))


def test_known_free_end_still_finds_an_interior_collision() -> None:
    world = CountingWorld(visible=[((0.0, 0.0, 0.0), (2.0, 2.0, 2.0))], radius=1.0)
    mv = _validator(world, 10.0)
    assert not mv.discrete(A, B, end_known_free=True)
    assert world.asked[0] == pytest.approx(0.0)  # the midpoint comes first and fails
