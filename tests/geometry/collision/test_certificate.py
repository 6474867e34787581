"""Certified motion checks: tunnelling, touching ends, margins, soundness by sampling."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import trimesh

from geometry.collision import CollisionWorld
from geometry.collision.backends import FclBackend, coal_available, make_backend
from geometry.collision.certificate import certify_motion
from geometry.pose import displacement_bound, interpolate, make_pose
from tests.geometry.collision import scenes

BACKENDS = [
    "fcl",
    pytest.param(
        "coal", marks=pytest.mark.skipif(not coal_available(), reason="coal not installed")
    ),
]
METHODS = ["advance", "margin"]


def _box(extents, center=(0.0, 0.0, 0.0)) -> trimesh.Trimesh:
    return trimesh.creation.box(extents=extents).apply_translation(center)


def _zrot(angle: float) -> np.ndarray:
    return np.array([math.cos(angle / 2), 0.0, 0.0, math.sin(angle / 2)])


def _check(world: CollisionWorld, a, b, backend: str, method: str, **kw):
    return certify_motion(world, a, b, backend=make_backend(world, backend), method=method, **kw)


# ---------------------------------------------------------------------------------------
# tunnelling


@pytest.fixture(scope="module")
def plate_world() -> CollisionWorld:
    """A 2 mm cube (moving) and a 1 mm plate in the plane x = 0."""
    plate = _box((1.0, 100.0, 100.0))
    return CollisionWorld.from_meshes(_box((2.0, 2.0, 2.0)), {"plate": plate}, bench_z=-200.0)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("method", METHODS)
def test_fast_motion_through_thin_plate(
    plate_world: CollisionWorld, backend: str, method: str
) -> None:
    """A coarse discrete check steps over the plate; the certified check does not."""
    a, b = make_pose((-47.0, 0.0, 0.0)), make_pose((53.0, 0.0, 0.0))
    coarse = plate_world.motion_is_free_discrete(a, b, resolution_mm=26.0)
    assert coarse.free and coarse.checks == 5
    res = _check(plate_world, a, b, backend, method, precheck_resolution_mm=26.0)
    assert not res.free
    assert res.pose_collision is not None
    # the first pose that could not be certified: in contact, or within the backend's
    # verdict tolerance of it
    assert plate_world.clearance(res.pose_collision) < 1e-5
    assert 45.0 <= res.s_collision * 100.0 <= 49.0


@pytest.fixture(scope="module")
def post_world() -> CollisionWorld:
    """A 100 mm bar along x (moving, centred) and a thin post at radius 45, angle 30 deg."""
    post = _box(
        (2.0, 2.0, 50.0), center=(45 * math.cos(math.pi / 6), 45 * math.sin(math.pi / 6), 0.0)
    )
    return CollisionWorld.from_meshes(_box((100.0, 2.0, 2.0)), {"post": post}, bench_z=-200.0)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("method", METHODS)
def test_rotation_sweeps_through_post(
    post_world: CollisionWorld, backend: str, method: str
) -> None:
    """A quarter turn in place: the far end sweeps through the post between samples."""
    a, b = make_pose((0.0, 0.0, 0.0)), make_pose((0.0, 0.0, 0.0), _zrot(math.pi / 2))
    coarse = post_world.motion_is_free_discrete(a, b, resolution_mm=60.0)
    assert coarse.free and coarse.checks == 3
    res = _check(post_world, a, b, backend, method, precheck_resolution_mm=60.0)
    assert not res.free
    # conservative advancement stops at the first contact (distance ~0), not inside
    assert post_world.clearance(res.pose_collision) < 1e-6
    assert 0.25 < res.s_collision < 0.42


# ---------------------------------------------------------------------------------------
# touching ends, margins


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("method", METHODS)
def test_motion_ending_or_starting_in_contact(
    plate_world: CollisionWorld, backend: str, method: str
) -> None:
    """Touching the plate face exactly (distance 0) at an end: not free, at that end."""
    touch, away = make_pose((-1.5, 0.0, 0.0)), make_pose((-20.0, 0.0, 0.0))
    assert plate_world.clearance(touch) == 0.0
    into = _check(plate_world, away, touch, backend, method)
    assert not into.free and into.s_collision == pytest.approx(1.0)
    out = _check(plate_world, touch, away, backend, method)
    assert not out.free and out.s_collision == pytest.approx(0.0)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("method", METHODS)
def test_free_motion_and_margin(plate_world: CollisionWorld, backend: str, method: str) -> None:
    """Sliding along the plate at 3 mm: free; with a 5 mm margin: not certified."""
    a, b = make_pose((-4.5, -40.0, 0.0)), make_pose((-4.5, 40.0, 0.0), _zrot(0.2))
    ok = _check(plate_world, a, b, backend, method)
    assert ok.free and ok.s_collision is None
    assert 0.0 < ok.min_clearance
    if method == "advance":
        assert ok.min_clearance == pytest.approx(
            min(plate_world.clearance(a), plate_world.clearance(b)), abs=0.5
        )
    assert _check(plate_world, a, b, backend, method, margin=1.0).free
    assert not _check(plate_world, a, b, backend, method, margin=5.0).free


@pytest.mark.parametrize("method", METHODS)
def test_a_passed_deadline_stops_the_check(plate_world: CollisionWorld, method: str) -> None:
    """A deadline already past stops the sweep at its first budget test: not certified
    (the planner's time limit); a deadline far ahead changes nothing."""
    import time

    a, b = make_pose((-4.5, -40.0, 0.0)), make_pose((-4.5, 40.0, 0.0), _zrot(0.2))
    late = _check(plate_world, a, b, "fcl", method, deadline=time.perf_counter() - 1.0)
    assert not late.free and late.s_collision is not None and late.s_collision < 1.0
    assert late.distance_queries <= 3
    ahead = _check(plate_world, a, b, "fcl", method, deadline=time.perf_counter() + 3600.0)
    plain = _check(plate_world, a, b, "fcl", method)
    assert ahead.free and ahead.distance_queries == plain.distance_queries


@pytest.mark.parametrize("native", [False, True])
def test_a_passed_deadline_stops_a_sweep_of_passed_tests(
    plate_world: CollisionWorld, native: bool, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A sweep whose every test passes looks at the deadline too (in native code after
    each NATIVE_PASSES tests): one passed test can take seconds where the distance is
    just above its threshold, and a sweep of them ran past any time limit."""
    import time

    from geometry.collision import certificate

    backend = make_backend(plate_world, "coal") if coal_available() else None
    if backend is None:
        pytest.skip("coal not installed")
    if native and backend.native is None:
        pytest.skip("the native checks are off")
    if not native:
        backend.native = None
    monkeypatch.setattr(certificate, "NATIVE_PASSES", 4)
    a, b = make_pose((-4.5, -45.0, 0.0)), make_pose((-4.5, 45.0, 0.0))  # 3 mm off the plate
    plain = certify_motion(plate_world, a, b, backend=backend, method="margin")
    assert plain.free and plain.distance_queries > 8
    assert plain.min_clearance > certificate.sweep_deltas(plate_world.radius)[1]  # no fails
    late = certify_motion(
        plate_world, a, b, backend=backend, method="margin", deadline=time.perf_counter() - 1.0
    )
    assert not late.free and 0.0 < late.s_collision < 1.0
    assert late.distance_queries == (certificate.NATIVE_PASSES if native else 1)


def test_sweep_thresholds_shrink_with_small_bodies_only() -> None:
    """8 and 16 mm from a radius of 50 mm up (the SM-465's 166, cubicles' 52.8 keep
    them), r / 6.25 and r / 3.125 below (a 20 mm ball: 3.2 and 6.4)."""
    from geometry.collision.certificate import sweep_deltas

    assert sweep_deltas(166.0) == sweep_deltas(50.0) == (8.0, 16.0)
    assert sweep_deltas(20.0) == pytest.approx((3.2, 6.4))
    assert sweep_deltas(0.0) == (1e-3, 1e-3)


def test_zero_length_motion(plate_world: CollisionWorld) -> None:
    """a == b: free exactly when the pose is free."""
    p = make_pose((-10.0, 0.0, 0.0))
    assert plate_world.motion_is_free(p, p).free
    q = make_pose((0.0, 0.0, 0.0))
    assert not plate_world.motion_is_free(q, q).free


def test_discrete_resolution(plate_world: CollisionWorld) -> None:
    """The discrete check spaces poses so no body point moves more than the resolution."""
    a, b = make_pose((-30.0, -10.0, 0.0)), make_pose((-30.0, 10.0, 0.0), _zrot(0.5))
    bound = displacement_bound(a, b, plate_world.reference_point, plate_world.radius)
    res = plate_world.motion_is_free_discrete(a, b, resolution_mm=0.5)
    assert res.free and res.checks == math.ceil(bound / 0.5) + 1
    assert math.isnan(res.min_clearance)


# ---------------------------------------------------------------------------------------
# soundness by sampling


@pytest.fixture(scope="module")
def clutter_world() -> CollisionWorld:
    """A small L-shaped body among three blocks (``scenes.clutter_world``)."""
    return scenes.clutter_world()


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("method", METHODS)
def test_soundness_by_dense_sampling(
    clutter_world: CollisionWorld, backend: str, method: str
) -> None:
    """Motions the certified check calls free have no colliding pose at 0.05 mm spacing;
    colliding verdicts point at a colliding or touching pose."""
    rng = np.random.default_rng(7)
    be = make_backend(clutter_world, backend)
    n_free = n_hit = 0
    while n_free < 12 or n_hit < 12:
        a = scenes.clutter_pose(rng)
        if not clutter_world.is_free(a):
            continue
        step = rng.normal(size=7) * np.r_[np.full(3, 2.0), np.full(4, 0.15)]
        b = make_pose(a[:3] + step[:3], a[3:] + step[3:])
        res = certify_motion(clutter_world, a, b, backend=be, method=method)
        if res.free:
            n_free += 1
            dense = clutter_world.motion_is_free_discrete(a, b, resolution_mm=0.05)
            assert dense.free, (a, b)
        else:
            n_hit += 1
            assert clutter_world.clearance(res.pose_collision) < 1e-6 or not clutter_world.is_free(
                res.pose_collision
            )


@pytest.fixture(scope="module")
def post_top_world() -> CollisionWorld:
    """A 2 mm cube (moving) and a 1 mm wide post whose top face is z = 0."""
    post = _box((1.0, 20.0, 10.0), center=(0.0, 0.0, -5.0))
    return CollisionWorld.from_meshes(_box((2.0, 2.0, 2.0)), {"post": post}, bench_z=-50.0)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("gap", [0.01, 0.002, -0.002, -0.01])
def test_grazing_motions(
    post_top_world: CollisionWorld, backend: str, method: str, gap: float
) -> None:
    """The cube passes over the post, turning about z, its bottom face ``gap`` mm above
    the post's top: free exactly when the gap is positive (coarse pre-check disabled)."""
    z = 1.0 + gap
    a = make_pose((-6.0, 0.3, z))
    b = make_pose((6.0, -0.3, z), _zrot(0.4))
    res = _check(post_top_world, a, b, backend, method, precheck_resolution_mm=50.0)
    assert res.free == (gap > 0.0)
    if gap > 0.0:
        assert res.min_clearance <= 2.0
    else:
        assert post_top_world.clearance(res.pose_collision) < 1e-6


# ---------------------------------------------------------------------------------------
# the SM-465


@pytest.fixture(scope="module")
def sm465(sm465_scene: Path) -> CollisionWorld:
    """The SM-465 world with the mainshaft moving."""
    return CollisionWorld.from_scene(sm465_scene)


def _lifted(world: CollisionWorld, dz: float, dx: float = 0.0) -> np.ndarray:
    p = world.start_pose.copy()
    p[0] += dx
    p[2] += dz
    return p


@pytest.mark.parametrize("backend", BACKENDS)
def test_sm465_motions(sm465: CollisionWorld, backend: str) -> None:
    """From the start: not free (it touches). Lifted 6 -> 10 mm: free. Lifted 10 mm,
    then 30 mm along -x at the assembled height: collides with the countershaft."""
    be = make_backend(sm465, backend)
    start = sm465.start_pose
    assert certify_motion(sm465, start, _lifted(sm465, 10.0), backend=be).s_collision == 0.0
    ok = certify_motion(sm465, _lifted(sm465, 6.0), _lifted(sm465, 10.0), backend=be)
    assert ok.free and ok.min_clearance > 0.0
    hit = certify_motion(sm465, _lifted(sm465, 10.0), _lifted(sm465, 0.0, dx=-30.0), backend=be)
    assert not hit.free and 0.0 < hit.s_collision <= 1.0
    assert not sm465.is_free(hit.pose_collision)
    s = np.linspace(0.0, 1.0, 201)
    poses = interpolate(_lifted(sm465, 6.0), _lifted(sm465, 10.0), s, sm465.reference_point)
    assert sm465.is_free_batch(poses).all()


# ---------------------------------------------------------------------------------------
# the adaptive margin sweep


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("gap", [1.0, 4.0])
def test_margin_sweep_along_a_wall_needs_few_queries(
    plate_world: CollisionWorld, backend: str, gap: float
) -> None:
    """A 100 mm slide parallel to the plate at a constant gap: the sweep's balls settle near
    the gap, so the query count stays within a small factor of the ideal 100 / (2 gap)
    (the earlier fixed 8 / 2 / 0.5 mm levels took 3.4x the ideal with coal at a 1 mm gap)."""
    x = 0.5 + 1.0 + gap  # plate face at x = 0.5, cube half-width 1 mm
    a, b = make_pose((x, -50.0, 0.0)), make_pose((x, 50.0, 0.0))
    res = _check(plate_world, a, b, backend, "margin", precheck_resolution_mm=0.0)
    assert res.free
    # a certified lower bound: never above the true gap, and not far below it
    assert gap / 2.0 - 1e-5 <= res.min_clearance <= gap + 1e-9
    ideal = 100.0 / (2.0 * gap)
    assert res.distance_queries <= 2.5 * ideal + 8


# ---------------------------------------------------------------------------------------
# the certificate sees a world only through WorldQueries


class BallAndWall:
    """A ball of radius 5 mm (moving, centred on its reference point) and the wall x >= 30:
    exact distances in closed form, no meshes, no CollisionWorld."""

    reference_point = np.zeros(3)
    radius = 5.0
    obstacle_meshes: dict[str, trimesh.Trimesh] = {}

    def __init__(self) -> None:
        self.stats = {"clearance_queries": 0, "margin_checks": 0}
        self.moving_mesh = trimesh.creation.icosphere(radius=5.0)

    def clearance(self, pose: np.ndarray) -> float:
        self.stats["clearance_queries"] += 1
        return max(0.0, 30.0 - (float(pose[0]) + 5.0))

    def is_free(self, pose: np.ndarray) -> bool:
        return self.clearance(pose) > 0.0

    def bench_distance(self, pose: np.ndarray) -> float:
        return math.inf

    def bench_distance_lb(self, pose: np.ndarray) -> float:
        return math.inf


@pytest.mark.parametrize("method", METHODS)
def test_certificate_needs_only_the_query_protocol(method: str) -> None:
    world = BallAndWall()
    backend = FclBackend(world)  # exact distances through world.clearance
    a = make_pose((0.0, 0.0, 0.0))
    ok = certify_motion(world, a, make_pose((24.0, 3.0, 0.0)), backend, method=method)
    assert ok.free and 0.0 < ok.min_clearance <= 25.0
    # with a margin of 2 mm the ball may come no closer than 2 mm: x = 23 is the limit
    near = certify_motion(world, a, make_pose((24.0, 0.0, 0.0)), backend, method=method, margin=2.0)
    assert not near.free
    hit = certify_motion(world, a, make_pose((40.0, 0.0, 0.0)), backend, method=method)
    assert not hit.free and hit.s_collision is not None
    # the wall is reached at x = 25, i.e. s = 0.625; nothing before it is reported colliding
    assert hit.s_collision >= 0.625 - 1e-9
    assert world.stats["clearance_queries"] > 0


def test_straight_motion_is_the_interpolation_bit_for_bit(plate_world: CollisionWorld) -> None:
    """The sweep's per-query poses (plain floats) and its bound B are those of
    ``interpolate`` and ``displacement_bound`` exactly, so the certificate proves the very
    motion the planner and the outputs use."""
    from geometry.collision.certificate import StraightMotion

    rng = np.random.default_rng(21)
    ref, radius = plate_world.reference_point, plate_world.radius
    for _ in range(40):
        qa, qb = rng.normal(size=4), rng.normal(size=4)
        a = make_pose(rng.uniform(-50, 50, 3), qa)
        b = make_pose(rng.uniform(-50, 50, 3), qb)
        m = StraightMotion(plate_world, a, b)
        bound = displacement_bound(a, b, ref, radius * (1.0 + 1e-12)) * (1.0 + 1e-12)
        assert m.bound == bound
        s = rng.uniform(size=12)
        for si in s:
            assert np.array_equal(m.pose(float(si)), interpolate(a, b, float(si), ref))
        assert np.array_equal(m.poses(s), interpolate(a, b, s, ref))
        assert m.pose(0.0) is m.a and m.pose(1.0) is m.b
