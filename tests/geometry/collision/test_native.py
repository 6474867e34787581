"""The native discrete checks give the Python checks' poses, verdicts and counts, bit for
bit: motion samples, the bisection order, pose verdicts near contact (FCL in native code
against python-fcl), the bench and zero-component quaternions handed back or decided as
``is_free`` decides them, and whole planner motions with their check counts."""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st

from geometry.collision import CollisionWorld, native, native_build
from geometry.pose import MotionInterpolator, MotionSamples, make_pose, reference_point_world
from planner.motion import MotionValidator, bisection_order
from planner.se3 import SE3Space
from tests.geometry.collision.scenes import clutter_pose, clutter_world


def _numpy_differs_from_the_native_arithmetic() -> str:
    """Why numpy's own arithmetic here is not the sums and sines the modules compute
    (libm's sine, einsum's pairwise row sum, a 1-D dot in order), or "": a numpy build
    or CPU (e.g. SIMD sines) where the self-check turns the modules off by design."""
    rng = np.random.default_rng(0)
    x = rng.uniform(-4.0, 4.0, 5000)
    if np.sin(x).tolist() != [math.sin(v) for v in x.tolist()]:
        return "numpy's sine is not libm's here"
    r = rng.normal(size=(5000, 4))
    sq = r * r
    pairwise = (sq[:, 0] + sq[:, 2]) + (sq[:, 1] + sq[:, 3])
    if not np.array_equal(np.einsum("ij,ij->i", r, r), pairwise):
        return "numpy's einsum sums a row of 4 in another order here"
    for a, b in zip(r[:-1], r[1:], strict=True):
        if float(a @ b) != ((a[0] * b[0] + a[1] * b[1]) + a[2] * b[2]) + a[3] * b[3]:
            return "numpy's 1-D dot sums in another order here"
        if float(a[:3] @ b[:3]) != (a[0] * b[0] + a[1] * b[1]) + a[2] * b[2]:
            return "numpy's 1-D dot of 3 sums in another order here"
    return ""


@pytest.fixture(scope="module")
def module():
    """The built and self-checked module (built here if needed); skips where it cannot be
    built (no compiler or libfcl-dev) or where numpy's arithmetic is not the modules'
    (they are then off by design), fails where it is built, numpy agrees, and it is off."""
    try:
        native_build.build_modules()
    except native_build.NativeUnavailable as exc:
        pytest.skip(str(exc))
    why = _numpy_differs_from_the_native_arithmetic()
    if why:
        pytest.skip(f"{why}: the native modules stay off (the Python checks run)")
    native.reset()
    mods = native.load()
    assert mods is not None, native.status()
    return mods.motion


def _python_world(make):
    """The same world with the native checks off."""
    with native.switched(False):
        return make()


def test_bisection_order_is_the_planners(module) -> None:
    assert all(module.order(n) == bisection_order(n) for n in range(1, 400))


def test_samples_are_motion_samples_bits(module) -> None:
    rng = np.random.default_rng(5)
    ref = np.array([3.0, -40.0, 12.5])
    for i in range(1500):
        a, b = rng.normal(size=7) * 200.0, rng.normal(size=7) * 200.0
        a[3:] /= np.linalg.norm(a[3:])
        b[3:] /= np.linalg.norm(b[3:])
        if i % 4 == 1:
            b[3:] = a[3:]  # a pure translation
        elif i % 4 == 2:
            b[3:] = -a[3:] + rng.normal(size=4) * 1e-13  # the same rotation, other sign
        n = int(rng.integers(2, 60))
        ca, cb = reference_point_world(a, ref), reference_point_world(b, ref)
        ours = np.array(module.samples(a, b, ca, cb, n, ref))
        theirs = MotionSamples(a, b, n, ref, ca, cb)
        assert np.array_equal(ours, np.array([theirs.pose(k) for k in range(1, n)]))


def test_self_check_reports_a_differing_module() -> None:
    class Off:
        @staticmethod
        def samples(a, b, ca, cb, n, ref):
            return tuple(np.nextafter(p, np.inf) for p in MotionSamples(a, b, n, ref).pose(1))

    class Mods:
        motion = Off

    assert "differ" in native.self_check(Mods(), motions=3)


def _near_contact_poses(world: CollisionWorld, rng: np.random.Generator, sample, count: int):
    """Poses within ~1e-9 of the free/colliding boundary: bisect random motions between a
    free and a colliding pose, then step a few ulps-to-nanometres either side."""
    out = []
    while len(out) < count:
        a, b = sample(rng), sample(rng)
        fa, fb = world._is_free_here(a), world._is_free_here(b)
        if fa == fb:
            continue
        lo, hi = (a, b) if fa else (b, a)
        for _ in range(60):
            mid = make_pose((lo[:3] + hi[:3]) / 2, lo[3:] + hi[3:])
            if world._is_free_here(mid):
                lo = mid
            else:
                hi = mid
        for eps in (0.0, 1e-12, 1e-9, -1e-9):
            p = lo.copy()
            p[:3] += eps * rng.normal(size=3)
            out.append(p)
        out.append(hi)
    return out


def test_pose_verdicts_match_python_fcl_near_contact(module) -> None:
    world = clutter_world()
    assert world.native_checker is not None
    rng = np.random.default_rng(11)
    poses = _near_contact_poses(world, rng, clutter_pose, 600)
    poses += [clutter_pose(rng) for _ in range(400)]
    frees = [world._is_free_here(p) for p in poses]
    assert 0.2 < np.mean(frees) < 0.8
    decided = 0
    for p, free in zip(poses, frees, strict=True):
        status, _ = world._native.pose_status(p)
        if status != 2:  # 2: near the bench, the hull decides (in Python)
            decided += 1
            assert (status == 0) == free
        assert world.is_free(p) == free
    assert decided > 0.8 * len(poses)


def test_pose_verdicts_match_on_the_sm465(module, sm465_scene) -> None:
    world = CollisionWorld.from_scene(sm465_scene)
    start = world.start_pose

    def sample(rng):
        p = start.copy()
        p[:3] += rng.normal(size=3) * np.array([60.0, 8.0, 8.0])
        p[3:] += rng.normal(size=4) * 0.05
        return make_pose(p[:3], p[3:])

    poses = _near_contact_poses(world, np.random.default_rng(3), sample, 300)
    for p in poses:
        assert world.is_free(p) == world._is_free_here(p)


def test_bench_and_zero_components_are_is_free_verdicts(module) -> None:
    body = trimesh.creation.box(extents=(10.0, 4.0, 4.0))
    wall = {"wall": trimesh.creation.box(extents=(4.0, 40.0, 40.0)).apply_translation((20, 0, 0))}
    world = CollisionWorld.from_meshes(body, wall, bench_z=-5.0)
    rng = np.random.default_rng(2)
    for _ in range(400):
        z = rng.uniform(-4.0, 2.0)  # the bench bound cannot decide: Python's hull decides
        p = make_pose((rng.uniform(-5, 18), 0.0, z), rng.normal(size=4) * [1, 0.05, 0.05, 0.05])
        status, _ = world._native.pose_status(p)
        assert status in (0, 1, 2)
        assert world.is_free(p) == world._is_free_here(p)
    for x in np.linspace(10.0, 14.0, 81):  # identity rotation: zero components
        p = np.array([x, 0.0, 10.0, 1.0, 0.0, 0.0, 0.0])
        status, _ = world._native.pose_status(p)
        assert status != 2 and (status == 0) == world._is_free_here(p)
    assert world._native.pose_status([np.nan, 0, 10, 1, 0, 0, 0])[0] == 2
    with pytest.raises(ValueError):
        world.is_free([0.0, 1.0])


def test_motions_match_the_python_check_and_its_counts(module) -> None:
    nat = clutter_world()
    py = _python_world(clutter_world)
    assert nat.native_checker is not None and py.native_checker is None
    space = SE3Space(nat.reference_point, nat.radius, (-8, -6, -8), (8, 8, 8))
    checkers = [MotionValidator(w, space, resolution=0.3) for w in (nat, py)]
    rng = np.random.default_rng(8)
    verdicts = []
    for i in range(600):
        a, b = clutter_pose(rng), clutter_pose(rng)
        if i % 3 == 0:
            b = make_pose(a[:3] + rng.normal(size=3), a[3:] + rng.normal(size=4) * 0.1)
        known = bool(i % 2)
        got = [c.discrete(a, b, end_known_free=known) for c in checkers]
        assert got[0] == got[1]
        assert checkers[0].discrete_checks == checkers[1].discrete_checks
        verdicts.append(got[0])
    assert nat.stats["pose_checks"] == py.stats["pose_checks"]
    assert 0.1 < np.mean(verdicts) < 0.9


def test_off_switch_and_missing_build(monkeypatch, tmp_path) -> None:
    monkeypatch.setenv(native.ENV_SWITCH, "0")
    native.reset()
    assert native.load() is None and "SM465_NATIVE=0" in native.status()
    monkeypatch.delenv(native.ENV_SWITCH)
    missing = {name: tmp_path / f"{name}.so" for name in native_build.MODULES}
    monkeypatch.setattr(native_build, "module_paths", lambda build_dir=None: missing)
    native.reset()
    assert native.load() is None and "make native" in native.status()
    native.reset()


def _sweep_worlds():
    """The clutter world with and without the native checks, the certificate's coal
    backend in both."""
    nat, py = clutter_world(), _python_world(clutter_world)
    assert nat.backend.native is not None
    assert py.backend.native is None
    return nat, py


def test_certified_motions_match_the_python_sweep(module) -> None:
    """The certificate's results (verdict, failing s, clearance, checks, queries) and the
    world's counters are the Python sweep's, bit for bit: free and colliding motions,
    margins, query budgets, and motions near the bench (whose tests go back to Python
    part way)."""
    nat, py = _sweep_worlds()
    rng = np.random.default_rng(4)
    free = 0
    for i in range(300):
        a, b = clutter_pose(rng), clutter_pose(rng)
        if i % 2:
            b = make_pose(a[:3] + rng.normal(size=3) * 1.5, a[3:] + rng.normal(size=4) * 0.2)
        if i % 7 == 3:  # down towards the bench (z = -12): native tests, then Python's
            b = make_pose(a[:3] + (0.0, 0.0, -8.0), a[3:])
        kwargs = {"precheck_resolution_mm": 0.0}
        if i % 3 == 1:
            kwargs["margin"] = float(rng.uniform(0.01, 0.5))
        if i % 11 == 5:
            kwargs["max_queries"] = int(rng.integers(1, 6))
        got = [w.motion_is_free(a, b, **kwargs) for w in (nat, py)]
        assert got[0].to_json() == got[1].to_json()
        free += got[0].free
    assert 30 < free < 270
    # FCL calls may differ by a few: each side tries the obstacle it hit last first, and
    # the poses Python decides (near the bench) move only Python's order
    assert {k: v for k, v in nat.stats.items() if k != "collide_calls"} == {
        k: v for k, v in py.stats.items() if k != "collide_calls"
    }


def test_line_poses_and_bench_bound_are_the_python_bits(module) -> None:
    mods = native.load()
    world = clutter_world()
    rng = np.random.default_rng(9)
    ref = world.reference_point
    for _ in range(1000):
        a, b = clutter_pose(rng), clutter_pose(rng)
        ca, cb = reference_point_world(a, ref), reference_point_world(b, ref)
        s = float(rng.uniform(-0.1, 1.1))
        want = MotionInterpolator(a, b, ref, ca, cb).pose(s) if 0 < s < 1 else (a if s <= 0 else b)
        assert list(mods.sweep.line_pose(a, b, ca, cb, ref, s)) == list(want)
        got = mods.sweep.bench_lb(a, ref, world._radius_pad, world.bench_z)
        assert got == world.bench_distance_lb(a)


def test_malformed_meshes_are_refused_not_read(module) -> None:
    mods = native.load()
    verts = np.zeros((3, 3))
    good, bad = np.array([[0, 1, 2]], np.int32), np.array([[0, 1, 3]], np.int32)
    assert mods.motion.world_new(verts, good, np.zeros(3), 1.0, -10.0) is not None
    for m in (mods.motion, mods.sweep):
        args = (verts, bad, [], np.zeros(3), 1.0, -10.0) if m is mods.sweep else None
        with pytest.raises(ValueError, match="outside the mesh"):
            m.world_new(*args) if args else m.world_new(verts, bad, np.zeros(3), 1.0, -10.0)
    with pytest.raises(ValueError, match=r"\(N, 3\)"):
        mods.motion.world_new(verts.astype(np.float32), good, np.zeros(3), 1.0, -10.0)


_coords = st.floats(-1e6, 1e6, allow_nan=False)
_parts = st.floats(-1.0, 1.0, allow_nan=False)
_quats = st.tuples(_parts, _parts, _parts, _parts).filter(lambda q: np.linalg.norm(q) > 1e-3)


@settings(max_examples=400)
@given(
    st.tuples(_coords, _coords, _coords),
    _quats,
    st.tuples(_coords, _coords, _coords),
    _quats,
    st.integers(2, 70),
    st.floats(0.0, 1.0),
    st.tuples(_coords, _coords, _coords),
)
def test_native_poses_are_the_python_bits_for_any_motion(module, ca, qa, cb, qb, n, s, ref):
    """Far, huge and nearly equal poses alike: the samples are MotionSamples' bits and the
    sweep's line poses MotionInterpolator's."""
    a = np.array([*ca, *(np.array(qa) / np.linalg.norm(qa))])
    b = np.array([*cb, *(np.array(qb) / np.linalg.norm(qb))])
    ref = np.array(ref) * 1e-3
    wa, wb = reference_point_world(a, ref), reference_point_world(b, ref)
    theirs = MotionSamples(a, b, n, ref, wa, wb)
    assert np.array_equal(
        np.array(module.samples(a, b, wa, wb, n, ref)),
        np.array([theirs.pose(k) for k in range(1, n)]),
    )
    line = native.load().sweep.line_pose(a, b, wa, wb, ref, s)
    want = MotionInterpolator(a, b, ref, wa, wb).pose(s)
    assert list(line) == want.tolist()


@pytest.mark.parametrize(
    "bad",
    [None, "pose", [1.0] * 6, [1.0] * 8, ["x"] * 7, np.zeros(7, np.float32), np.zeros((7, 1))],
)
def test_malformed_poses_meet_the_python_checks_answer(module, bad) -> None:
    """Whatever the pose, ``is_free`` answers as with the native checks off: the same
    verdict or the same kind of error, never a crash."""
    nat, py = clutter_world(), _python_world(clutter_world)
    answers = []
    for world in (nat, py):
        try:
            answers.append(world.is_free(bad))
        except (TypeError, ValueError) as exc:
            answers.append(type(exc))
    assert answers[0] == answers[1]


def test_the_modules_refuse_junk_arguments_with_python_errors(module) -> None:
    """Every module function called with the wrong world, shapes, counts or types raises
    a Python error (a crash here would take the test run down)."""
    mods = native.load()
    world = clutter_world()
    w = world._native._world
    pose = np.array([0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
    calls = [
        lambda: mods.motion.pose_status(object(), pose),
        lambda: mods.motion.pose_status(w),
        lambda: mods.motion.motion_status(w, pose, pose, None, None, 0, 0),
        lambda: mods.motion.motion_status(w, pose, pose, None, None, 1 << 30, 0),
        lambda: mods.motion.motion_status(w, pose, pose, None, None, 3, -1),
        lambda: mods.motion.motion_status(w, pose, pose, [1.0], None, 3, 0),
        lambda: mods.motion.motion_status(w, pose, "b", None, None, 3, 0),
        lambda: mods.motion.samples(pose, pose, None, None, 0, np.zeros(3)),
        lambda: mods.motion.order(0),
        lambda: mods.motion.add_obstacle(w, np.zeros((2, 3)), np.zeros((1, 3), np.int64)),
        lambda: mods.sweep.sweep(
            w, (pose, pose, pose[:3], pose[:3]), (1, 0, 0), (1, 1, 1, 1, 64), (0, 1, 1)
        ),
        lambda: mods.sweep.line_pose(pose, pose, None, None, np.zeros(3), 0.5),
        lambda: mods.sweep.bench_lb(pose, np.zeros(2), 1.0, 0.0),
    ]
    sweeper = world.backend.native
    calls.append(
        lambda: sweeper.run(
            (pose, pose, pose[:3], pose[:3]), (0.0, 0, 0), (1, 1, 1, 1, 64), (0, 1, 1)
        ),
    )
    for call in calls:
        with pytest.raises((TypeError, ValueError, RuntimeError)):
            call()
    # NaN and infinite poses: handed back to Python, which answers
    assert mods.motion.motion_status(w, pose, np.full(7, np.nan), None, None, 3, 0)[0] == 2
    assert world.is_free(np.full(7, np.inf)) == world._is_free_here(np.full(7, np.inf))
