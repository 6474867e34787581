"""Nearest neighbours: the KD-tree index answers exactly what a brute-force scan answers."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from geometry.pose import se3_metric
from planner.graph import Tree
from planner.nn import NearestNeighbors
from planner.se3 import SE3Space


@pytest.mark.parametrize("brute_force_max", [0, 50, 10_000])
def test_nearest_equals_brute_force(brute_force_max: int) -> None:
    space = SE3Space([0.0, 0.0, 0.0], 150.0, [-500.0] * 3, [500.0] * 3)
    rng = np.random.default_rng(4)
    nn = NearestNeighbors(space.radius, brute_force_max=brute_force_max, min_buffer=16)
    for i, p in enumerate(space.sample_uniform(rng, 1500)):
        nn.add(i, space.center(p), p[3:])
        if i % 7 == 0:  # query while the index grows (tree + buffer)
            _check(nn, space, rng)
    if brute_force_max < 1500:
        assert nn.rebuilds > 0
    for _ in range(300):
        _check(nn, space, rng)


def _check(nn: NearestNeighbors, space: SE3Space, rng: np.random.Generator) -> None:
    q = space.sample_uniform(rng)
    if rng.random() < 0.5:
        q[3:] *= -1.0  # the same orientation with the other quaternion sign
    got = nn.nearest(space.center(q), q[3:])
    want = nn.brute_force(space.center(q), q[3:])
    assert got[1] == pytest.approx(want[1], abs=1e-9)


def test_nearest_is_the_true_metric_minimum_and_removal() -> None:
    space = SE3Space([1.0, 2.0, 3.0], 80.0, [-200.0] * 3, [200.0] * 3)
    rng = np.random.default_rng(5)
    poses = space.sample_uniform(rng, 400)
    tree = Tree(poses[0], space.center(poses[0]))
    nn = NearestNeighbors(space.radius, brute_force_max=64, min_buffer=8)
    nn.add(0, space.center(poses[0]), poses[0][3:])
    for p in poses[1:]:
        i = tree.add(p, space.center(p), int(rng.integers(len(tree))))
        nn.add(i, space.center(p), p[3:])
    tree.remove_edge(17)
    nn.remove_where(tree.alive)
    for _ in range(100):
        q = space.sample_uniform(rng)
        i, d = nn.nearest(space.center(q), q[3:])
        alive = np.flatnonzero(tree.alive)
        dists = space.distance_many(q, tree.poses[alive])
        assert tree.alive[i]
        assert d == pytest.approx(dists.min(), abs=1e-6)


@settings(max_examples=60)
@given(st.integers(1, 300), st.integers(0, 2**32 - 1), st.booleans())
def test_brute_force_rows_have_the_metrics_bits(n: int, seed: int, flip: bool) -> None:
    """The scan's in-place arithmetic is ``se3_metric``'s: the same distances, bit for bit,
    so the same nearest vertex and step."""
    space = SE3Space([3.0, -1.0, 7.0], 120.0, [-400.0] * 3, [400.0] * 3)
    rng = np.random.default_rng(seed)
    nn = NearestNeighbors(space.radius)
    poses = space.sample_uniform(rng, n)
    for i, p in enumerate(poses):
        nn.add(i, space.center(p), p[3:])
    q = space.sample_uniform(rng)
    if flip:
        q[3:] *= -1.0
    c0 = space.center(q)
    want = se3_metric(c0, q[3:], nn._c[:n], nn._q[:n], space.radius)
    assert np.array_equal(nn._metric_rows(c0, q[3:], 0, n), want)
    j = int(np.argmin(want))
    assert nn.nearest(c0, q[3:]) == (int(nn._ids[j]), float(want[j]))
    nn.remove_where(np.arange(n) % 3 != 1)  # the coordinate rows follow a removal
    m = len(nn)
    want = se3_metric(c0, q[3:], nn._c[:m], nn._q[:m], space.radius)
    assert np.array_equal(nn._metric_rows(c0, q[3:], 0, m), want)


def test_scan_sums_like_numpy_at_every_size() -> None:
    """The scan adds a row's squared coordinates as numpy's norm does, at any row count."""
    rng = np.random.default_rng(9)
    for n in (1, 2, 7, 8, 9, 255, 256, 257, 1500, 8193):
        nn = NearestNeighbors(50.0, brute_force_max=10**6)
        c = rng.normal(size=(n, 3)) * 300.0
        q = rng.normal(size=(n, 4))
        q /= np.linalg.norm(q, axis=1)[:, None]
        for i in range(n):
            nn.add(i, c[i], q[i])
        c0, q0 = rng.normal(size=3) * 300.0, np.array([0.5, 0.5, 0.5, 0.5])
        want = se3_metric(c0, q0, nn._c[:n], nn._q[:n], 50.0)
        assert np.array_equal(nn._metric_rows(c0, q0, 0, n), want)
