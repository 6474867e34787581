"""Shortcutting: shorter, endpoints fixed, deterministic, every new edge certified."""

from __future__ import annotations

import numpy as np

from planner.motion import MotionValidator
from planner.se3 import SE3Space
from planner.shortcut import ShortcutOptions, path_length, shortcut
from tests.planner.fakes import FakeCheck, FakeWorld


def _zigzag() -> np.ndarray:
    xs = np.linspace(-80, 80, 9)
    ys = np.where(np.arange(9) % 2 == 0, -40.0, 40.0)
    return np.array([[x, y, 0.0, 1.0, 0.0, 0.0, 0.0] for x, y in zip(xs, ys, strict=True)])


def test_shortcuts_shorten_and_stay_certified() -> None:
    world = FakeWorld(visible=[((0.0, 0.0, 0.0), (3.0, 3.0, 3.0))], radius=5.0)
    space = SE3Space(world.reference_point, world.radius, [-100.0] * 3, [100.0] * 3)
    path = _zigzag()
    assert all(world.motion_is_free(path[i], path[i + 1]).free for i in range(len(path) - 1))
    mv = MotionValidator(world, space, 1.0)
    out, st = shortcut(path, space, mv, np.random.default_rng(5), ShortcutOptions(iterations=40))
    np.testing.assert_array_equal(out[0], path[0])
    np.testing.assert_array_equal(out[-1], path[-1])
    assert path_length(space, out) < 0.8 * path_length(space, path)
    assert st.accepted >= 1 and st.certify_calls >= st.accepted
    assert all(world.motion_is_free(out[i], out[i + 1]).free for i in range(len(out) - 1))
    out2, _ = shortcut(
        path,
        space,
        MotionValidator(world, space, 1.0),
        np.random.default_rng(5),
        ShortcutOptions(iterations=40),
    )
    np.testing.assert_array_equal(out, out2)


def test_a_hidden_obstacle_blocks_a_shortcut() -> None:
    # the discrete check misses a thin hidden plate; the certified check refuses the shortcut
    world = FakeWorld(visible=[], hidden=[((0.0, 0.0, 0.0), (0.1, 30.0, 30.0))], radius=1.0)
    space = SE3Space(world.reference_point, world.radius, [-100.0] * 3, [100.0] * 3)
    path = np.array(
        [
            [-50.0, 0, 0, 1, 0, 0, 0],
            [-50, 50, 0, 1, 0, 0, 0],
            [50, 50, 0, 1, 0, 0, 0],
            [50, 0, 0, 1, 0, 0, 0],
        ],
        dtype=float,
    )
    mv = MotionValidator(world, space, 5.0)
    out, st = shortcut(
        path,
        space,
        mv,
        np.random.default_rng(0),
        ShortcutOptions(iterations=30, partial_fraction=0.0),
    )
    assert all(world.motion_is_free(out[i], out[i + 1]).free for i in range(len(out) - 1))
    assert mv.certify_failures >= 1


class _CostlyWorld(FakeWorld):
    """A fake world whose certificate needs ``needed`` queries for any motion: with a
    smaller ``max_queries`` it gives up (not certified), as the real one does."""

    def __init__(self, needed: int) -> None:
        super().__init__(visible=[((0.0, 0.0, 0.0), (3.0, 3.0, 3.0))], radius=5.0)
        self.needed = needed
        self.budgets: list[object] = []

    def motion_is_free(self, a: np.ndarray, b: np.ndarray, **kw: object) -> FakeCheck:
        self.budgets.append(kw.get("max_queries"))
        check = super().motion_is_free(a, b)
        budget = kw.get("max_queries")
        if isinstance(budget, int) and budget < self.needed:
            return FakeCheck(False, 0.5, 0.0, distance_queries=budget)
        return check


def test_every_shortcut_certificate_has_a_query_budget() -> None:
    """A shortcut whose certificate would need more than ``budget`` queries is refused
    (it grazes along a long stretch), instead of running the certificate's full budget."""
    path = _zigzag()
    for needed, accepted in ((10_000, False), (100, True)):
        world = _CostlyWorld(needed)
        space = SE3Space(world.reference_point, world.radius, [-100.0] * 3, [100.0] * 3)
        opts = ShortcutOptions(iterations=40, budget=500)
        out, st = shortcut(
            path, space, MotionValidator(world, space, 1.0), np.random.default_rng(5), opts
        )
        assert world.budgets and all(b == 500 for b in world.budgets)
        assert (st.accepted > 0) is accepted
        if not accepted:
            np.testing.assert_array_equal(out, path)
