"""The collision world's per-pose fast path: the transform, the bench bound and the reused
python-fcl result give the former array path's transforms and verdicts."""

from __future__ import annotations

import fcl
import numpy as np
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st

from geometry.collision import CollisionWorld
from geometry.collision.meshes import pose_transform
from geometry.pose import make_pose
from tests.geometry.strategies import poses, unit_parts


def _world() -> CollisionWorld:
    body = trimesh.creation.box(extents=(10.0, 20.0, 30.0))
    walls = {
        "left": trimesh.creation.box(extents=(5.0, 80.0, 80.0)).apply_translation((-30, 0, 20)),
        "right": trimesh.creation.box(extents=(5.0, 80.0, 80.0)).apply_translation((30, 0, 20)),
    }
    return CollisionWorld.from_meshes(body, walls, bench_z=-12.5)


WORLD = _world()


def _former_is_free(world: CollisionWorld, pose: np.ndarray) -> bool:
    """``is_free`` as it was: ``pose_transform``, a new transform and result per call, the
    bench bound by numpy."""
    rot, t = pose_transform(pose)
    obj = world._moving_obj
    obj.setTransform(fcl.Transform(rot, t))
    lb = float(t[2] + rot[2] @ world.reference_point) - world._radius_pad - world.bench_z
    if not (lb > 0.0 or world._bench_distance_rt(rot, t) > 0.0):
        return False
    req = fcl.CollisionRequest()
    return not any(
        fcl.collide(obj, o, req, fcl.CollisionResult()) > 0 for o in world._obstacle_objs.values()
    )


@settings(max_examples=300)
@given(poses)
def test_placement_and_verdict_are_the_former_ones(pose: np.ndarray) -> None:
    pose = pose.copy()
    pose[:3] *= 0.06  # inside the walls' span: hits, misses and bench contacts
    rot, t = WORLD._place(pose)
    want_rot, want_t = pose_transform(pose)
    assert np.array_equal(rot, want_rot) and np.array_equal(t, want_t)
    obj = WORLD._moving_obj
    assert np.array_equal(obj.getRotation(), want_rot)
    assert np.array_equal(obj.getTranslation(), want_t)
    # the Python check (the native one gives its verdicts: tests/.../test_native.py)
    free = WORLD._is_free_here(pose)  # FCL's own quaternion-to-matrix: the same bits
    assert np.array_equal(obj.getRotation(), want_rot)
    assert np.array_equal(obj.getTranslation(), want_t)
    assert free == _former_is_free(WORLD, pose)
    # the reused result is pristine after every query, hit or miss
    res = WORLD._cres
    assert not res.is_collision and not res.contacts and not res.cost_sources


@settings(max_examples=300)
@given(
    st.one_of(st.floats(1e-320, 1e-150), st.just(0.0)),
    st.integers(0, 3),
    st.tuples(unit_parts, unit_parts, unit_parts).filter(lambda v: np.linalg.norm(v) > 0.1),
)
def test_tiny_quaternion_components_keep_the_matrix_bits(
    tiny: float, i: int, rest: tuple[float, float, float]
) -> None:
    """Subnormal products make Eigen's factor-2-first matrix differ: such poses take the
    matrix path."""
    q = np.insert(np.array(rest) / np.linalg.norm(rest), i, tiny)
    pose = np.concatenate([[0.0, 0.0, 20.0], q])
    WORLD._is_free_here(pose)
    assert np.array_equal(WORLD._moving_obj.getRotation(), pose_transform(pose)[0])
    assert WORLD.is_free(pose) == WORLD._is_free_here(pose)


@given(poses)
def test_float_bench_bound_is_the_numpy_bound(pose: np.ndarray) -> None:
    rot, t = pose_transform(pose)
    numpy_lb = WORLD._bench_distance_lb_rt(rot, t)
    r20, r21, r22 = rot[2].tolist()
    c0, c1, c2 = WORLD.reference_point.tolist()
    lb = float(t[2]) + (r20 * c0 + r21 * c1 + r22 * c2) - WORLD._radius_pad - WORLD.bench_z
    assert lb == numpy_lb
    assert WORLD._clear_of_bench(pose.tolist(), t) == (WORLD.bench_distance(pose) > 0.0)


def test_python_fcl_accumulates_into_a_result() -> None:
    """Why the world replaces its result after a hit: python-fcl ORs ``is_collision`` and
    appends contacts into the result it is given, so a reused one would keep old hits."""
    world = _world()
    hit = make_pose((-25.0, 0.0, 20.0))
    miss = make_pose((0.0, 0.0, 20.0))
    world._place(hit)
    res = fcl.CollisionResult()
    req = fcl.CollisionRequest()
    left = world._obstacle_objs["left"]
    assert fcl.collide(world._moving_obj, left, req, res) > 0
    world._place(miss)
    assert fcl.collide(world._moving_obj, left, req, res) == 0
    assert res.is_collision and len(res.contacts) == 1  # the old hit is still there
    # the world answers each pose on its own
    free = world._is_free_here
    assert not free(hit) and free(miss) and not free(hit)
    assert not world._cres.is_collision and not world._cres.contacts
