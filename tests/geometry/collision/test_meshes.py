"""Mesh helpers of the collision world: cleaned copies, BVHs, manifolds, pose transforms."""

from __future__ import annotations

import fcl
import numpy as np
import pytest
import trimesh

from geometry.collision.meshes import bvh_model, clean_mesh, pose_transform, to_manifold
from geometry.errors import InputError
from geometry.pose import make_pose, quat_to_matrix


def test_clean_mesh_merges_duplicates_and_keeps_face_order() -> None:
    box = trimesh.creation.box((2.0, 2.0, 2.0))
    soup = trimesh.Trimesh(
        box.vertices[box.faces].reshape(-1, 3), np.arange(36).reshape(12, 3), process=False
    )
    clean = clean_mesh(soup)
    assert len(soup.vertices) == 36 and len(clean.vertices) == 8
    assert clean.vertices.dtype == np.float64
    np.testing.assert_array_equal(clean.vertices[clean.faces], soup.vertices[soup.faces])


def test_to_manifold_refuses_an_open_mesh() -> None:
    box = trimesh.creation.box((2.0, 2.0, 2.0))
    assert to_manifold(box.vertices, box.faces).volume() == pytest.approx(8.0)
    with pytest.raises(InputError, match="not a closed 2-manifold"):
        to_manifold(box.vertices, box.faces[:-1])


def test_bvh_models_collide_where_the_meshes_meet() -> None:
    box = trimesh.creation.box((2.0, 2.0, 2.0))
    a = fcl.CollisionObject(bvh_model(box.vertices, box.faces))
    b = fcl.CollisionObject(bvh_model(box.vertices + [1.5, 0, 0], box.faces))
    c = fcl.CollisionObject(bvh_model(box.vertices + [2.5, 0, 0], box.faces))
    req = fcl.CollisionRequest()
    assert fcl.collide(a, b, req, fcl.CollisionResult()) > 0
    assert fcl.collide(a, c, req, fcl.CollisionResult()) == 0


def test_pose_transform_is_the_rotation_matrix() -> None:
    pose = make_pose((1.0, -2.0, 3.0), (0.3, -0.2, 0.5, 0.7))
    rot, t = pose_transform(pose)
    assert np.array_equal(rot, quat_to_matrix(pose[3:])) and np.array_equal(t, pose[:3])
    t[0] = 99.0  # a copy, not a view of the pose
    assert pose[0] == 1.0
    with pytest.raises(ValueError, match=r"shape \(7,\)"):
        pose_transform(pose[:6])
