"""The certificate's distance backends: python-fcl exact, coal threshold tests, agreeing."""

from __future__ import annotations

import numpy as np
import pytest

from geometry.collision import CollisionWorld
from geometry.collision.backends import CoalBackend, FclBackend, coal_available, make_backend
from geometry.pose import make_pose
from tests.geometry.collision import scenes

needs_coal = pytest.mark.skipif(not coal_available(), reason="coal not installed")


@pytest.fixture(scope="module")
def clutter_world() -> CollisionWorld:
    """A small L-shaped body among three blocks (``scenes.clutter_world``)."""
    return scenes.clutter_world()


def test_make_backend_by_name(clutter_world: CollisionWorld) -> None:
    assert isinstance(make_backend(clutter_world, "fcl"), FclBackend)
    default = make_backend(clutter_world)
    assert default.name == ("coal" if coal_available() else "fcl")
    with pytest.raises(ValueError, match="unknown certification backend 'bullet'"):
        make_backend(clutter_world, "bullet")


def test_fcl_backend_is_the_exact_clearance(clutter_world: CollisionWorld) -> None:
    rng = np.random.default_rng(5)
    be = FclBackend(clutter_world)
    for _ in range(40):
        p = scenes.clutter_pose(rng)
        d = clutter_world.clearance(p)
        assert be.clearance_lb(p) == d
        ok, lb = be.clear_by(p, 1.0)
        assert ok == (d >= 1.0) and lb == d


@needs_coal
def test_backends_agree_on_thresholds(clutter_world: CollisionWorld) -> None:
    """coal's security-margin test agrees with python-fcl's exact distance."""
    rng = np.random.default_rng(3)
    fcl_be, coal_be = FclBackend(clutter_world), CoalBackend(clutter_world)
    compared = 0
    for _ in range(150):
        p = scenes.clutter_pose(rng)
        d = fcl_be.clearance_lb(p)
        assert coal_be.clearance_lb(p) <= d + 1e-6
        for delta in (0.25, 1.0, 3.0):
            if abs(d - delta) > 1e-6:
                compared += 1
                ok, lb = coal_be.clear_by(p, delta)
                assert ok == (d >= delta), (p, delta, d)
                assert not ok or delta <= lb <= d + 1e-6, (p, delta, d, lb)
    assert compared > 300


@needs_coal
def test_clear_by_reuses_nothing_of_the_last_call(clutter_world: CollisionWorld) -> None:
    """``clear_by`` reuses one coal transform and one result: each verdict and bound is the
    one a fresh backend (new objects) gives for that pose alone, whatever came before."""
    rng = np.random.default_rng(11)
    reused = CoalBackend(clutter_world)
    cases = [(scenes.clutter_pose(rng), float(delta)) for delta in rng.uniform(0.1, 4.0, 60)]
    # close poses (small bounds) before far ones: a bound left over would show
    cases.sort(key=lambda c: clutter_world.clearance(c[0]))
    passed = 0
    for pose, delta in cases:
        got = reused.clear_by(pose, delta)
        assert got == CoalBackend(clutter_world).clear_by(pose, delta)
        passed += got[0]
    assert 0 < passed < len(cases)


@needs_coal
def test_near_pairs_are_the_close_triangles(clutter_world: CollisionWorld) -> None:
    """A pose 0.5 mm from block a: its facing triangles are listed within 1 mm, none
    within 0.25 mm; the pairs index real faces of both meshes."""
    pose = make_pose((0.5 - 1e-9, 0.0, 0.0))  # body tip at x = 7.5, block a from x = 8
    assert clutter_world.clearance(pose) == pytest.approx(0.5, abs=1e-6)
    near = clutter_world.near_triangle_pairs(pose, 1.0)
    assert set(near) == {"a", "b", "c"} and len(near["a"]) > 0
    assert np.all(near["a"][:, 0] < len(clutter_world.moving_mesh.faces))
    assert np.all(near["a"][:, 1] < len(clutter_world.obstacle_mesh("a").faces))
    assert all(len(v) == 0 for v in clutter_world.near_triangle_pairs(pose, 0.25).values())
