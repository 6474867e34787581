"""Time parameterisation: on the path, waypoints exact, body-point speed/acceleration bounded."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from geometry import pose as P
from planner.se3 import SE3Space
from planner.trajectory import TrajectoryOptions, quintic, segment_duration, time_parameterize


def _setup() -> tuple[trimesh.Trimesh, SE3Space, np.ndarray]:
    mesh = trimesh.creation.box(extents=(300.0, 40.0, 20.0))
    mesh.apply_translation([150.0, 0.0, 0.0])
    ref = mesh.bounds.mean(axis=0)
    radius = float(np.linalg.norm(mesh.vertices - ref, axis=1).max())
    space = SE3Space(ref, radius, [-1000.0] * 3, [1000.0] * 3)
    rng = np.random.default_rng(11)
    path = space.sample_uniform(rng, 5) * np.array([0.3, 0.3, 0.3, 1, 1, 1, 1])
    path[:, 3:] /= np.linalg.norm(path[:, 3:], axis=1, keepdims=True)
    return mesh, space, path


def test_waypoints_exact_times_increasing_deterministic() -> None:
    _, space, path = _setup()
    opts = TrajectoryOptions()
    tr = time_parameterize(space, path, opts)
    assert tr.t[0] == 0.0 and np.all(np.diff(tr.t) > 0)
    starts = np.searchsorted(tr.segment, np.arange(len(path) - 1))
    np.testing.assert_array_equal(tr.poses[starts], path[:-1])
    np.testing.assert_array_equal(tr.poses[-1], path[-1])
    assert tr.duration == pytest.approx(tr.durations.sum())
    assert np.all(np.diff(tr.t) <= opts.dt + 1e-12)
    tr2 = time_parameterize(space, path, opts)
    np.testing.assert_array_equal(tr.t, tr2.t)
    np.testing.assert_array_equal(tr.poses, tr2.poses)


def test_samples_stay_on_the_segments() -> None:
    _, space, path = _setup()
    tr = time_parameterize(space, path)
    last = len(path) - 2
    for i in range(len(path) - 1):
        pts = tr.poses[tr.segment == i]
        n = len(pts) - (1 if i == last else 0)  # the final pose is labelled with the last one
        # each sample equals the interpolation at s = quintic(k / n) (monotone in [0, 1])
        s = quintic(np.arange(len(pts)) / n)
        np.testing.assert_allclose(pts, space.interpolate(path[i], path[i + 1], s), atol=1e-9)
    assert np.all(np.diff(quintic(np.linspace(0, 1, 1001))) >= 0)


def test_body_point_velocity_and_acceleration_are_bounded() -> None:
    mesh, space, path = _setup()
    opts = TrajectoryOptions(
        max_velocity=80.0, max_acceleration=150.0, dt=0.002, max_step_mm=1000.0
    )
    tr = time_parameterize(space, path, opts)
    pts = mesh.convex_hull.vertices
    for i in range(len(path) - 1):
        sel = np.flatnonzero(tr.segment == i)
        if sel[-1] + 1 < len(tr.t):
            sel = np.append(sel, sel[-1] + 1)  # up to the next waypoint
        t = tr.t[sel]
        x = np.stack([P.transform_points(p, pts) for p in tr.poses[sel]])  # (n, v, 3)
        v = np.diff(x, axis=0) / np.diff(t)[:, None, None]
        a = np.diff(v, axis=0) / (0.5 * (t[2:] - t[:-2]))[:, None, None]
        vmax = np.linalg.norm(v, axis=2).max()
        amax = np.linalg.norm(a, axis=2).max()
        assert vmax <= opts.max_velocity * 1.01
        assert amax <= opts.max_acceleration * 1.02
        assert vmax > 0.3 * opts.max_velocity or amax > 0.3 * opts.max_acceleration


def test_segment_duration_zero_for_a_standstill() -> None:
    _, space, path = _setup()
    assert segment_duration(space, path[0], path[0], TrajectoryOptions()) == 0.0
    with pytest.raises(ValueError):
        TrajectoryOptions(max_velocity=0.0)
