"""Mesh helpers shared by the collision world, its backends and the release: FCL BVHs,
manifold3d solids, cleaned float64 copies and pose transforms.

The workbench is not a mesh: it is the half-space ``z <= bench_z``, named ``WORKBENCH``
wherever obstacles are listed.
"""

from __future__ import annotations

import fcl
import manifold3d
import numpy as np
import trimesh
from numpy.typing import ArrayLike, NDArray

from geometry.errors import InputError
from geometry.pose import quat_to_matrix

Array = NDArray[np.float64]

#: the name of the workbench half-space among the obstacles
WORKBENCH = "workbench"

__all__ = ["WORKBENCH", "bvh_model", "clean_mesh", "pose_array", "pose_transform", "to_manifold"]


def clean_mesh(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    """Return a float64 copy with duplicate vertices merged (face order kept)."""
    m = trimesh.Trimesh(
        vertices=np.asarray(mesh.vertices, dtype=np.float64),
        faces=np.asarray(mesh.faces, dtype=np.int64),
        process=False,
    )
    m.merge_vertices()
    return m


def bvh_model(vertices: Array, faces: NDArray[np.int64]) -> fcl.BVHModel:
    """Return an OBBRSS BVH of a triangle mesh (vertices float64)."""
    model = fcl.BVHModel()
    model.beginModel(len(vertices), len(faces))
    model.addSubModel(
        np.ascontiguousarray(vertices, dtype=np.float64),
        np.ascontiguousarray(faces, dtype=np.int32),
    )
    model.endModel()
    return model


def to_manifold(vertices: Array, faces: NDArray[np.int64]) -> manifold3d.Manifold:
    """Return a manifold3d solid (double precision) of a closed triangle mesh; InputError
    when the mesh is not a closed 2-manifold (an open triangle soup included: manifold3d
    returns an empty solid for one, whose volumes would all read 0)."""
    mesh = manifold3d.Mesh64(
        vert_properties=np.ascontiguousarray(vertices, dtype=np.float64),
        tri_verts=np.ascontiguousarray(faces, dtype=np.uint64),
    )
    solid = manifold3d.Manifold(mesh)
    if solid.status() != manifold3d.Error.NoError:
        raise InputError(f"mesh is not a closed 2-manifold ({solid.status()})")
    if len(faces) and solid.num_tri() == 0:  # manifold3d drops an open surface silently
        raise InputError("mesh is not a closed 2-manifold (an open surface: no volume)")
    return solid


def pose_array(pose: ArrayLike) -> Array:
    """``pose`` as a float array of shape (7,); ValueError for any other shape."""
    p = np.asarray(pose, dtype=np.float64)
    if p.shape != (7,):
        raise ValueError(f"pose must have shape (7,), got {p.shape}")
    return p


def pose_transform(pose: ArrayLike) -> tuple[Array, Array]:
    """Return (R, t) of a pose (unit quaternion assumed), validating its shape (7,)."""
    p = pose_array(pose)
    return quat_to_matrix(p[3:7]), p[:3].copy()
