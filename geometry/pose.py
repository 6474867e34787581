"""Rigid poses as plain arrays: position (mm) plus unit quaternion (w, x, y, z).

A pose is a length-7 float array ``[x, y, z, qw, qx, qy, qz]``: the placement of a
body's local frame in world coordinates (world = translate . rotate . local, the
OpenSCAD convention). Batches are ``(N, 7)`` arrays.

Motions between two poses move a *reference point* ``c`` of the body (given in
local coordinates) on a straight line and turn the orientation by slerp. This is
the interpolation used by the collision checks, the planner and every output.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]

__all__ = [
    "make_pose",
    "identity_pose",
    "quat_normalize",
    "quat_multiply",
    "quat_conjugate",
    "quat_to_matrix",
    "matrix_to_quat",
    "pose_to_matrix",
    "matrix_to_pose",
    "quat_angle",
    "slerp",
    "slerp_one",
    "reference_point_world",
    "pose_from_reference",
    "interpolate",
    "displacement_bound",
    "transform_points",
]


def make_pose(position: ArrayLike, quat: ArrayLike = (1.0, 0.0, 0.0, 0.0)) -> Array:
    """Return a pose array from a position (mm) and a quaternion (w, x, y, z), normalised."""
    p = np.asarray(position, dtype=np.float64).reshape(3)
    q = quat_normalize(np.asarray(quat, dtype=np.float64).reshape(4))
    return np.concatenate([p, q])


def identity_pose() -> Array:
    """Return the identity pose (origin, no rotation)."""
    return make_pose((0.0, 0.0, 0.0))


def quat_normalize(q: ArrayLike) -> Array:
    """Return q / |q| (works on (4,) or (N, 4)); raises ValueError for a zero quaternion."""
    q = np.asarray(q, dtype=np.float64)
    n = np.linalg.norm(q, axis=-1, keepdims=True)
    if np.any(n == 0.0):
        raise ValueError("zero quaternion cannot be normalised")
    return q / n


def quat_multiply(a: ArrayLike, b: ArrayLike) -> Array:
    """Hamilton product a * b of quaternions (w, x, y, z); broadcasts over leading axes."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    aw, ax, ay, az = np.moveaxis(a, -1, 0)
    bw, bx, by, bz = np.moveaxis(b, -1, 0)
    return np.stack(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ],
        axis=-1,
    )


def quat_conjugate(q: ArrayLike) -> Array:
    """Return the conjugate (inverse for unit quaternions) of q."""
    q = np.array(q, dtype=np.float64)
    q[..., 1:] *= -1.0
    return q


def quat_to_matrix(q: ArrayLike) -> Array:
    """Return the 3x3 rotation matrix (or (N, 3, 3)) of unit quaternion(s) (w, x, y, z)."""
    q = np.asarray(q, dtype=np.float64)
    if q.ndim == 1:  # scalar fast path: the certified check calls this once per pose
        w, x, y, z = q.tolist()
        return np.array(
            [
                [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
            ]
        )
    w, x, y, z = np.moveaxis(q, -1, 0)
    m = np.stack(
        [
            1 - 2 * (y * y + z * z),
            2 * (x * y - w * z),
            2 * (x * z + w * y),
            2 * (x * y + w * z),
            1 - 2 * (x * x + z * z),
            2 * (y * z - w * x),
            2 * (x * z - w * y),
            2 * (y * z + w * x),
            1 - 2 * (x * x + y * y),
        ],
        axis=-1,
    )
    return m.reshape(q.shape[:-1] + (3, 3))


def matrix_to_quat(m: ArrayLike) -> Array:
    """Return the unit quaternion (w, x, y, z) with w >= 0 of a 3x3 rotation matrix."""
    from scipy.spatial.transform import Rotation

    xyzw = Rotation.from_matrix(np.asarray(m, dtype=np.float64)[:3, :3]).as_quat()
    q = np.array([xyzw[3], xyzw[0], xyzw[1], xyzw[2]])
    if q[0] < 0:
        q = -q
    return q / np.linalg.norm(q)


def pose_to_matrix(pose: ArrayLike) -> Array:
    """Return the 4x4 homogeneous matrix (world = M . local) of a pose."""
    pose = np.asarray(pose, dtype=np.float64)
    m = np.eye(4)
    m[:3, :3] = quat_to_matrix(pose[3:7])
    m[:3, 3] = pose[:3]
    return m


def matrix_to_pose(m: ArrayLike) -> Array:
    """Return the pose of a 4x4 rigid matrix; raises ValueError if it is not a rotation."""
    m = np.asarray(m, dtype=np.float64)
    r = m[:3, :3]
    if not np.allclose(r @ r.T, np.eye(3), atol=1e-9) or np.linalg.det(r) < 0:
        raise ValueError("placement matrix is not a proper rigid transform")
    return np.concatenate([m[:3, 3], matrix_to_quat(r)])


def quat_angle(qa: ArrayLike, qb: ArrayLike) -> Array | float:
    """Return the rotation angle (radians, in [0, pi]) between orientations qa and qb."""
    d = np.abs(np.sum(np.asarray(qa) * np.asarray(qb), axis=-1))
    return 2.0 * np.arccos(np.clip(d, 0.0, 1.0))


def slerp(qa: ArrayLike, qb: ArrayLike, s: ArrayLike) -> Array:
    """Spherical linear interpolation along the shorter arc.

    ``s`` is a scalar or an (N,) array; returns (4,) or (N, 4).
    """
    qa = np.asarray(qa, dtype=np.float64)
    qb = np.asarray(qb, dtype=np.float64)
    s_arr = np.asarray(s, dtype=np.float64)
    dot = float(np.dot(qa, qb))
    if dot < 0.0:
        qb = -qb
        dot = -dot
    ss = s_arr[..., None]
    if dot > 1.0 - 1e-12:
        out = qa + ss * (qb - qa)
    else:
        theta = np.arccos(min(dot, 1.0))
        sin_t = np.sin(theta)
        out = (np.sin((1.0 - ss) * theta) * qa + np.sin(ss * theta) * qb) / sin_t
    return quat_normalize(out)


def slerp_one(qa: Array, qb: Array, s: float) -> Array:
    """``slerp`` of two unit quaternions (4,) at one parameter s, without broadcasting."""
    dot = float(qa @ qb)
    if dot < 0.0:
        qb = -qb
        dot = -dot
    if dot > 1.0 - 1e-12:
        out = qa + s * (qb - qa)
    else:
        theta = math.acos(min(dot, 1.0))
        sin_t = math.sin(theta)
        out = (math.sin((1.0 - s) * theta) / sin_t) * qa + (math.sin(s * theta) / sin_t) * qb
    return out / math.sqrt(float(out @ out))


def reference_point_world(pose: ArrayLike, ref: ArrayLike) -> Array:
    """Return the world position of local point ``ref`` under pose(s).

    (7,) -> (3,), (N, 7) -> (N, 3).
    """
    pose = np.asarray(pose, dtype=np.float64)
    r = quat_to_matrix(pose[..., 3:7])
    return pose[..., :3] + np.einsum("...ij,j->...i", r, np.asarray(ref, dtype=np.float64))


def pose_from_reference(c_world: ArrayLike, quat: ArrayLike, ref: ArrayLike) -> Array:
    """Return pose(s) whose local point ``ref`` sits at ``c_world`` with orientation ``quat``."""
    c_world = np.asarray(c_world, dtype=np.float64)
    quat = np.asarray(quat, dtype=np.float64)
    r = quat_to_matrix(quat)
    origin = c_world - np.einsum("...ij,j->...i", r, np.asarray(ref, dtype=np.float64))
    return np.concatenate([origin, quat], axis=-1)


def interpolate(a: ArrayLike, b: ArrayLike, s: ArrayLike, ref: ArrayLike) -> Array:
    """Return the pose(s) at parameter(s) s in [0, 1] of the motion a -> b.

    The reference point ``ref`` (local, mm) moves linearly, the orientation by slerp.
    """
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    s_arr = np.asarray(s, dtype=np.float64)
    if s_arr.ndim == 0:
        return _interpolate_scalar(a, b, float(s_arr), np.asarray(ref, dtype=np.float64))
    ca = reference_point_world(a, ref)
    cb = reference_point_world(b, ref)
    c = ca + s_arr[..., None] * (cb - ca)
    q = slerp(a[3:7], b[3:7], s_arr)
    return pose_from_reference(c, q, ref)


def _interpolate_scalar(a: Array, b: Array, s: float, ref: Array) -> Array:
    """``interpolate`` for one parameter value, without array broadcasting overhead."""
    ca = quat_to_matrix(a[3:7]) @ ref + a[:3]
    cb = quat_to_matrix(b[3:7]) @ ref + b[:3]
    q = slerp_one(a[3:7], b[3:7], s)
    c = ca + s * (cb - ca)
    out = np.empty(7)
    out[:3] = c - quat_to_matrix(q) @ ref
    out[3:] = q
    return out


def displacement_bound(a: ArrayLike, b: ArrayLike, ref: ArrayLike, radius: float) -> float:
    """Upper bound (mm) on how far any body point within ``radius`` of ``ref`` moves along a -> b.

    B = |delta c| + radius * rotation angle; the bound is linear in the motion parameter.
    """
    ca = reference_point_world(a, ref)
    cb = reference_point_world(b, ref)
    angle = quat_angle(np.asarray(a)[3:7], np.asarray(b)[3:7])
    return float(np.linalg.norm(cb - ca) + radius * angle)


def transform_points(pose: ArrayLike, points: ArrayLike) -> Array:
    """Return world coordinates of local points (N, 3) under a pose."""
    m = pose_to_matrix(pose)
    pts = np.asarray(points, dtype=np.float64)
    return pts @ m[:3, :3].T + m[:3, 3]
