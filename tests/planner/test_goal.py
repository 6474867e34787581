"""The goal on the SM-465: statically stable, free, resting within 1 mm of the bench, outside."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from geometry import pose as P
from planner.goal import GoalSpec, goal_pose, is_statically_stable, rest_orientation
from planner.pipeline import prepare
from planner.problem import load_problem

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def setup(sm465_scene: Path):  # noqa: ANN201 - a pipeline Setup
    from dataclasses import replace

    problem = replace(load_problem(REPO / "problems" / "sm465.toml"), scene=sm465_scene)
    return prepare(problem)


def test_goal_is_stable_free_on_the_bench_and_outside_the_case(setup) -> None:  # noqa: ANN001
    w, goal = setup.world, setup.goal
    mesh = w.moving_mesh
    assert is_statically_stable(mesh, goal)
    assert w.is_free(goal)
    verts = P.transform_points(goal, mesh.vertices)
    gap = verts[:, 2].min() - w.bench_z
    assert 0.0 < gap <= 1.0
    assert 0.0 < w.clearance(goal) <= 1.0 + 1e-9
    lo, hi = setup.box  # the static bodies' box: the case
    inside = np.all((verts > lo) & (verts < hi), axis=1)
    assert not inside.any()
    c = setup.space.center(goal)
    assert c[1] == pytest.approx(hi[1] + 300.0)  # 300 mm outside the +y side wall
    # the orientation is the most probable stable pose (up to a turn about the vertical)
    t_rest, prob = rest_orientation(mesh)
    r_goal = P.quat_to_matrix(goal[3:])
    up = np.array([0.0, 0.0, 1.0])
    np.testing.assert_allclose(r_goal.T @ up, t_rest[:3, :3].T @ up, atol=1e-9)
    assert prob > 0


def test_approach_is_above_the_goal_and_the_set_down_is_certified(setup) -> None:  # noqa: ANN001
    a, g = setup.approach, setup.goal
    np.testing.assert_allclose(a[3:], g[3:])
    np.testing.assert_allclose(a[:2], g[:2])
    assert a[2] - g[2] == pytest.approx(setup.problem.goal_spec.approach_height)
    assert setup.world.motion_is_free(a, g).free


def test_a_body_of_two_pieces_rests_on_both() -> None:
    """Two posts 60 mm apart, nothing joining them: the rest uses the hull of both, so the
    body lies with both posts on the bench, its centre of mass (between them, in empty
    space) over their joint support."""
    import trimesh

    posts = trimesh.util.concatenate(
        [
            trimesh.creation.box((4.0, 4.0, 40.0)).apply_translation((x, 0.0, 0.0))
            for x in (-30.0, 30.0)
        ]
    )
    lo, hi = np.array([-100.0, -100.0, 0.0]), np.array([100.0, 100.0, 100.0])
    goal = goal_pose(posts, np.zeros(3), lo, hi, 0.0, GoalSpec())
    assert is_statically_stable(posts, goal)
    placed = P.transform_points(goal, posts.vertices)
    for piece in (placed[:8], placed[8:]):  # each post's lowest corner 0.5 mm up
        assert piece[:, 2].min() == pytest.approx(0.5, abs=1e-9)
    assert np.ptp(placed[:, 2]) == pytest.approx(4.0, abs=1e-9)  # lying flat, 4 mm high


def test_goal_spec_validation() -> None:
    with pytest.raises(ValueError):
        GoalSpec(side="up")
    with pytest.raises(ValueError):
        GoalSpec(gap=1.5)


def test_metric_bounds_the_mainshaft_vertices(setup) -> None:  # noqa: ANN001
    """The space's metric uses the world's reference point and radius: it bounds how far
    any vertex of the real mainshaft mesh moves along random motions."""
    space, mesh = setup.space, setup.world.moving_mesh
    rng = np.random.default_rng(3)
    v = mesh.convex_hull.vertices
    for _ in range(30):
        a = space.sample_uniform(rng)
        b = space.interpolate(a, space.sample_uniform(rng), rng.uniform(0.01, 1.0))
        d = space.distance(a, b)
        x0 = P.transform_points(a, v)
        for s in (0.25, 0.5, 1.0):
            moved = np.linalg.norm(
                P.transform_points(space.interpolate(a, b, s), v) - x0, axis=1
            ).max()
            assert moved <= s * d + 1e-9
