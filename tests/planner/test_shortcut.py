"""Shortcutting: shorter, endpoints fixed, deterministic, every new edge certified."""

from __future__ import annotations

import numpy as np

from planner.motion import MotionValidator
from planner.se3 import SE3Space
from planner.shortcut import ShortcutOptions, path_length, shortcut
from tests.planner.fakes import FakeWorld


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
