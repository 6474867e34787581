"""Rigid poses as plain arrays: position (mm) plus unit quaternion (w, x, y, z).

A pose is a length-7 float array ``[x, y, z, qw, qx, qy, qz]``: the placement of a
body's local frame in world coordinates (world = translate . rotate . local, the
OpenSCAD convention). Batches are ``(N, 7)`` arrays.

Motions between two poses move a *reference point* ``c`` of the body (given in
local coordinates) on a straight line and turn the orientation by slerp. This is
the interpolation used by the collision checks, the planner and every output, and
``se3_metric`` (``|delta c| + r * angle``) is the one metric: the planner's distance and
the certificate's bound on body-point motion. Each function takes single poses or
batches; single poses take a scalar fast path (plain floats) that agrees with the batched
arithmetic to rounding.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]

#: batches up to this many rows are computed row by row in Python floats (the same IEEE
#: operations in the same order as the numpy path, so the same bits): a motion's discrete
#: check has 1-8 poses, where numpy's per-call overhead costs more than the arithmetic
SMALL_BATCH = 8

__all__ = [
    "make_pose",
    "quat_normalize",
    "quat_multiply",
    "quat_conjugate",
    "quat_to_matrix",
    "rotation_matrix",
    "matrix_to_quat",
    "pose_to_matrix",
    "is_rigid",
    "matrix_to_pose",
    "quat_angle",
    "slerp",
    "rotate_vector",
    "reference_point_world",
    "pose_from_reference",
    "interpolate",
    "MotionInterpolator",
    "interpolate_point",
    "MotionSamples",
    "rotation_rows",
    "rotation_z_row",
    "rotate_floats",
    "se3_metric",
    "displacement_bound",
    "transform_points",
]


def make_pose(position: ArrayLike, quat: ArrayLike = (1.0, 0.0, 0.0, 0.0)) -> Array:
    """Return a pose array from a position (mm) and a quaternion (w, x, y, z), normalised."""
    p = np.asarray(position, dtype=np.float64).reshape(3)
    q = quat_normalize(np.asarray(quat, dtype=np.float64).reshape(4))
    return np.concatenate([p, q])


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


def rotation_matrix(w: float, x: float, y: float, z: float) -> Array:
    """The 3x3 rotation matrix of one unit quaternion given as floats (``quat_to_matrix``'s
    scalar path, for callers that hold the floats already): ``rotation_rows`` as an array."""
    return np.array(rotation_rows(w, x, y, z))


def quat_to_matrix(q: ArrayLike) -> Array:
    """Return the 3x3 rotation matrix (or (N, 3, 3)) of unit quaternion(s) (w, x, y, z)."""
    q = np.asarray(q, dtype=np.float64)
    if q.ndim == 1:  # scalar fast path: the certified check calls this once per pose
        return rotation_matrix(*q.tolist())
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


def rotation_rows(w: float, x: float, y: float, z: float) -> list[list[float]]:
    """The rows of ``quat_to_matrix`` for one unit quaternion (w, x, y, z), as Python floats
    (the same elementwise arithmetic as the batched path, so the same bits)."""
    return [
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        list(rotation_z_row(w, x, y, z)),
    ]


def rotation_z_row(w: float, x: float, y: float, z: float) -> tuple[float, float, float]:
    """The last row of ``rotation_rows`` (what a rotated vector's z is made of), alone:
    height tests need no more."""
    return 2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)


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


def is_rigid(matrix: ArrayLike, atol: float = 1e-12) -> bool:
    """True for a 4x4 rotation + translation (no scale, shear or mirror).

    ``atol`` is the tolerance on ``R^T R = I`` (the rotation block's orthonormality).
    """
    m = np.asarray(matrix, dtype=np.float64)
    r = m[:3, :3]
    return bool(
        np.allclose(r.T @ r, np.eye(3), atol=atol)
        and np.linalg.det(r) > 0
        and np.allclose(m[3], (0, 0, 0, 1))
    )


def matrix_to_pose(m: ArrayLike) -> Array:
    """Return the pose of a 4x4 rigid matrix; raises ValueError if it is not a rotation."""
    m = np.asarray(m, dtype=np.float64)
    r = m[:3, :3]
    if not np.allclose(r @ r.T, np.eye(3), atol=1e-9) or np.linalg.det(r) < 0:
        raise ValueError("placement matrix is not a proper rigid transform")
    return np.concatenate([m[:3, 3], matrix_to_quat(r)])


def _is_scalar(s: ArrayLike) -> bool:
    """True for one motion parameter (a Python or numpy number, or a 0-d array)."""
    return isinstance(s, float | int) or np.ndim(s) == 0


def quat_angle(qa: ArrayLike, qb: ArrayLike) -> Array | float:
    """Return the rotation angle (radians, in [0, pi]) between orientations qa and qb.

    Unit quaternions (4,) or batches (N, 4) (one of them may be a single quaternion);
    a float for two single quaternions.
    """
    qa = np.asarray(qa, dtype=np.float64)
    qb = np.asarray(qb, dtype=np.float64)
    if qa.ndim == 1 and qb.ndim == 1:  # scalar fast path (the planner calls it per edge)
        return 2.0 * math.acos(min(abs(float(qa @ qb)), 1.0))
    if qa.ndim == 1:
        dot = qb @ qa
    elif qb.ndim == 1:
        dot = qa @ qb
    else:
        dot = np.einsum("...i,...i->...", qa, qb)
    return 2.0 * np.arccos(np.minimum(np.abs(dot), 1.0))


def slerp(qa: ArrayLike, qb: ArrayLike, s: ArrayLike) -> Array:
    """Spherical linear interpolation of unit quaternions qa -> qb along the shorter arc.

    ``s`` is a scalar (returns (4,)) or an array of parameters (returns ``s.shape + (4,)``).
    The result is renormalised; nearly equal quaternions (dot > 1 - 1e-12) are lerped.
    """
    qa = np.asarray(qa, dtype=np.float64)
    qb = np.asarray(qb, dtype=np.float64)
    if _is_scalar(s):
        return _slerp_one(qa, qb, float(s))
    return _slerp_many(qa, qb, np.asarray(s, dtype=np.float64))


def _slerp_one(qa: Array, qb: Array, s: float) -> Array:
    """``slerp`` at one parameter (one pose per planner step)."""
    return np.array(_slerp_one_floats(qa, qb, s))


def _slerp_one_floats(qa: Array, qb: Array, s: float) -> list[float]:
    """``_slerp_one`` as four Python floats: the dot products by numpy (reductions keep
    numpy's summation), every elementwise product, sum and quotient in floats in the
    array arithmetic's order (so the array path's bits)."""
    return _slerp_at(_slerp_constants(qa, qb), s)


#: a slerp's constants: qa, qb on the shorter arc, qb - qa (the linear branch) or None,
#: the angle and its sine (``_slerp_constants``)
SlerpConstants = tuple[list[float], list[float], list[float] | None, float, float]


def _slerp_constants(qa: Array, qb: Array) -> SlerpConstants:
    """What a slerp qa -> qb needs at every parameter, computed once (the sign of the
    shorter arc, the linear branch's difference or the angle and its sine)."""
    dot = float(qa @ qb)
    if dot < 0.0:
        qb = -qb
        dot = -dot
    if dot > 1.0 - 1e-12:
        return qa.tolist(), qb.tolist(), (qb - qa).tolist(), 0.0, 0.0
    theta = math.acos(min(dot, 1.0))
    return qa.tolist(), qb.tolist(), None, theta, math.sin(theta)


def _slerp_at(k: SlerpConstants, s: float) -> list[float]:
    """The normalised slerp at one parameter s from its constants, in Python floats (the
    norm by numpy's dot, as the array path)."""
    a, b, diff, theta, sin_t = k
    if diff is not None:
        out = [ak + s * dk for ak, dk in zip(a, diff, strict=True)]
    else:
        u = math.sin((1.0 - s) * theta) / sin_t
        v = math.sin(s * theta) / sin_t
        out = [u * ak + v * bk for ak, bk in zip(a, b, strict=True)]
    arr = np.array(out)
    n = math.sqrt(float(arr.dot(arr)))
    return [o / n for o in out]


def _slerp_many(qa: Array, qb: Array, s: Array) -> Array:
    """``slerp`` at an array of parameters, batched."""
    flat = _slerp_unnormalised(qa, qb, s)
    return (flat / np.sqrt(np.einsum("ij,ij->i", flat, flat))[:, None]).reshape(s.shape + (4,))


def _slerp_unnormalised(qa: Array, qb: Array, s: Array) -> Array:
    """``_slerp_many``'s rows before their normalisation, ``(s.size, 4)``: row by row in
    floats for a few parameters (1-D ``s``), in numpy beyond (the same arithmetic)."""
    dot = float(qa @ qb)
    if dot < 0.0:
        qb = -qb
        dot = -dot
    if s.ndim == 1 and len(s) <= SMALL_BATCH:  # a motion's few poses: the same arithmetic
        return np.array(_slerp_rows(qa, qb, dot, s), dtype=np.float64).reshape(len(s), 4)
    ss = s[..., None]
    if dot > 1.0 - 1e-12:
        out = qa + ss * (qb - qa)
    else:
        theta = math.acos(min(dot, 1.0))
        out = (np.sin((1.0 - ss) * theta) * qa + np.sin(ss * theta) * qb) / math.sin(theta)
    return out.reshape(-1, 4)


def _slerp_rows(qa: Array, qb: Array, dot: float, s: Array) -> list[list[float]]:
    """``_slerp_many``'s unnormalised rows for a few parameters ``s`` (1-D), in floats:
    the sines by numpy as there, every product and sum as there, in the same order."""
    a, b = qa.tolist(), qb.tolist()
    if dot > 1.0 - 1e-12:
        diff = [bk - ak for ak, bk in zip(a, b, strict=True)]
        return [[ak + si * dk for ak, dk in zip(a, diff, strict=True)] for si in s.tolist()]
    theta = math.acos(min(dot, 1.0))
    c1 = np.sin((1.0 - s) * theta).tolist()
    c2 = np.sin(s * theta).tolist()
    st = math.sin(theta)
    return [
        [(u * ak + v * bk) / st for ak, bk in zip(a, b, strict=True)]
        for u, v in zip(c1, c2, strict=True)
    ]


def rotate_vector(q: ArrayLike, v: ArrayLike) -> Array:
    """R(q) v for unit quaternion(s) q ((4,) or (..., 4), w first) and one vector v (3,).

    (4,) -> (3,), (..., 4) -> (..., 3); the same arithmetic either way (so the same bits:
    IEEE products and sums in the same order, in Python floats for one quaternion or a
    batch of at most ``SMALL_BATCH``, in numpy beyond).
    """
    q = np.asarray(q, dtype=np.float64)
    vx, vy, vz = np.asarray(v, dtype=np.float64).ravel().tolist()
    if q.ndim == 1:  # scalar fast path: plain floats
        return np.array(rotate_floats(*q.tolist(), vx, vy, vz))
    if q.ndim == 2 and len(q) <= SMALL_BATCH:  # a motion's few poses: per row, in floats
        rows = [rotate_floats(w, x, y, z, vx, vy, vz) for w, x, y, z in q.tolist()]
        return np.array(rows, dtype=np.float64).reshape(len(q), 3)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    tx = 2.0 * (y * vz - z * vy)
    ty = 2.0 * (z * vx - x * vz)
    tz = 2.0 * (x * vy - y * vx)
    out = np.empty(q.shape[:-1] + (3,))
    out[..., 0] = vx + w * tx + (y * tz - z * ty)
    out[..., 1] = vy + w * ty + (z * tx - x * tz)
    out[..., 2] = vz + w * tz + (x * ty - y * tx)
    return out


def rotate_floats(
    w: float, x: float, y: float, z: float, vx: float, vy: float, vz: float
) -> tuple[float, float, float]:
    """R(q) v for one unit quaternion (w, x, y, z) and vector (vx, vy, vz), in Python floats:
    ``rotate_vector``'s arithmetic (the batched path's operations in the same order)."""
    tx = 2.0 * (y * vz - z * vy)
    ty = 2.0 * (z * vx - x * vz)
    tz = 2.0 * (x * vy - y * vx)
    return (
        vx + w * tx + (y * tz - z * ty),
        vy + w * ty + (z * tx - x * tz),
        vz + w * tz + (x * ty - y * tx),
    )


def reference_point_world(pose: ArrayLike, ref: ArrayLike) -> Array:
    """Return the world position of local point ``ref`` under pose(s).

    (7,) -> (3,), (..., 7) -> (..., 3).
    """
    pose = np.asarray(pose, dtype=np.float64)
    if pose.ndim == 1:
        return pose[:3] + rotate_vector(pose[3:7], ref)
    return pose[..., :3] + rotate_vector(pose[..., 3:7], ref)


def pose_from_reference(c_world: ArrayLike, quat: ArrayLike, ref: ArrayLike) -> Array:
    """Return pose(s) whose local point ``ref`` sits at ``c_world`` with orientation ``quat``."""
    c_world = np.asarray(c_world, dtype=np.float64)
    quat = np.asarray(quat, dtype=np.float64)
    return np.concatenate([c_world - rotate_vector(quat, ref), quat], axis=-1)


def interpolate(
    a: ArrayLike,
    b: ArrayLike,
    s: ArrayLike,
    ref: ArrayLike,
    ca: ArrayLike | None = None,
    cb: ArrayLike | None = None,
) -> Array:
    """Return the pose(s) at parameter(s) s in [0, 1] of the motion a -> b.

    The reference point ``ref`` (local, mm) moves linearly, the orientation by ``slerp``.
    The world reference points ``ca``/``cb`` of a and b may be passed in to save work.
    Scalar s gives (7,), an array s gives ``s.shape + (7,)``; s = 0 and 1 give a and b
    exactly.
    """
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    ca = reference_point_world(a, ref) if ca is None else np.asarray(ca, dtype=np.float64)
    cb = reference_point_world(b, ref) if cb is None else np.asarray(cb, dtype=np.float64)
    if _is_scalar(s):
        sf = float(s)
        if sf == 0.0:
            return a.copy()
        if sf == 1.0:
            return b.copy()
        return np.array(_interpolate_floats(a, b, sf, ref, ca, cb)[0])
    ss = np.asarray(s, dtype=np.float64)
    q = _slerp_many(a[3:7], b[3:7], ss)
    out = pose_from_reference(ca + ss[..., None] * (cb - ca), q, ref)
    if ss.size and (ss.min() <= 0.0 or ss.max() >= 1.0):
        out[ss == 0.0] = a
        out[ss == 1.0] = b
    return out


def _interpolate_floats(
    a: Array, b: Array, s: float, ref: ArrayLike, ca: Array, cb: Array
) -> tuple[list[float], list[float]]:
    """The pose at one parameter 0 < s < 1 of a -> b and its reference point, as Python
    floats (``MotionInterpolator.floats``)."""
    return MotionInterpolator(a, b, ref, ca, cb).floats(s)


def interpolate_point(
    a: ArrayLike, b: ArrayLike, s: float, ref: ArrayLike, ca: ArrayLike, cb: ArrayLike
) -> tuple[Array, Array]:
    """The pose at one parameter s of a -> b (``interpolate``, exact ends included) and
    ``ca + s * (cb - ca)``, its reference point (world mm), from the end poses and their
    reference points ``ca``/``cb``: ``(pose (7,), point (3,))``."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    ca = np.asarray(ca, dtype=np.float64)
    cb = np.asarray(cb, dtype=np.float64)
    sf = float(s)
    if sf == 0.0 or sf == 1.0:
        return interpolate(a, b, sf, ref, ca, cb), ca + sf * (cb - ca)
    pose, c = _interpolate_floats(a, b, sf, ref, ca, cb)
    return np.array(pose), np.array(c)


class MotionSamples:
    """The poses at s = k / n (k = 1 .. n - 1) of the motion a -> b, computed when asked:
    ``pose(k)`` has the bits of ``interpolate(a, b, np.arange(1, n) / n, ref, ca, cb)[k - 1]``.

    The slerp's unnormalised rows and their squared norms are computed for every k at
    once as ``interpolate`` computes them (the reductions by numpy). The first pose asked
    is finished alone in Python floats (the normalisation, the reference point's line and
    rotation, in the same order): most discrete checks that fail, fail there. Past it a
    motion of more than ``SMALL_BATCH`` samples finishes them all in numpy, as
    ``interpolate`` does; fewer stay one by one in floats.
    """

    def __init__(
        self,
        a: ArrayLike,
        b: ArrayLike,
        n: int,
        ref: ArrayLike,
        ca: ArrayLike | None = None,
        cb: ArrayLike | None = None,
    ) -> None:
        """Samples of a -> b at s = k / n for ``n`` >= 1 steps (reference point ``ref``,
        local mm; the ends' world reference points ``ca``/``cb`` may be passed in)."""
        a = np.asarray(a, dtype=np.float64)
        b = np.asarray(b, dtype=np.float64)
        ca = reference_point_world(a, ref) if ca is None else np.asarray(ca, dtype=np.float64)
        cb = reference_point_world(b, ref) if cb is None else np.asarray(cb, dtype=np.float64)
        self.n = int(n)
        self._s = np.arange(1, self.n, dtype=np.float64) / self.n
        self._rows = _slerp_unnormalised(a[3:7], b[3:7], self._s)
        self._norm2 = np.einsum("ij,ij->i", self._rows, self._rows)
        self._ca = ca
        self._delta = cb - ca
        self._ref = np.asarray(ref, dtype=np.float64).ravel()
        self._asked = 0
        self._all: Array | None = None

    def __len__(self) -> int:
        """Number of samples (n - 1)."""
        return len(self._s)

    def pose(self, k: int) -> Array:
        """The pose (7,) at s = k / n, 1 <= k <= n - 1."""
        if not 1 <= k < self.n:
            raise IndexError(f"sample {k} outside 1..{self.n - 1}")
        if self._all is None:
            self._asked += 1
            if self._asked == 1 or len(self._s) <= SMALL_BATCH:
                return self._one(k - 1)
            self._all = self._batch()
        return self._all[k - 1]

    def _one(self, i: int) -> Array:
        """Sample row i in Python floats."""
        norm = math.sqrt(float(self._norm2[i]))
        q = [v / norm for v in self._rows[i].tolist()]
        s = float(self._s[i])
        r = rotate_floats(*q, *self._ref.tolist())
        (c0, c1, c2), (d0, d1, d2) = self._ca.tolist(), self._delta.tolist()
        return np.array([c0 + s * d0 - r[0], c1 + s * d1 - r[1], c2 + s * d2 - r[2], *q])

    def _batch(self) -> Array:
        """Every sample, (n - 1, 7), in numpy: ``interpolate``'s remaining operations."""
        q = self._rows / np.sqrt(self._norm2)[:, None]
        c = self._ca + self._s[:, None] * self._delta
        return np.concatenate([c - rotate_vector(q, self._ref), q], axis=-1)


class MotionInterpolator:
    """``interpolate(a, b, s, ref)`` at one parameter s at a time, bit for bit.

    The motion's constants (end reference points, the slerp's sign, angle and sine) are
    computed once; each ``pose(s)`` is then a few Python float operations, the same IEEE
    operations in the same order as the array ``interpolate`` (its norms by the same numpy
    dot), so the same bits. For a certified check's sweep: one pose per query, hundreds per
    motion, where ``interpolate``'s per-call array overhead dominates.
    """

    __slots__ = ("_a", "_b", "_ca", "_dc", "_slerp", "_ref")

    def __init__(
        self,
        a: ArrayLike,
        b: ArrayLike,
        ref: ArrayLike,
        ca: ArrayLike | None = None,
        cb: ArrayLike | None = None,
    ) -> None:
        """The motion a -> b of reference point ``ref`` (local mm); ``ca``/``cb`` its
        world reference points at a and b if known (as ``interpolate`` takes them)."""
        self._a = np.asarray(a, dtype=np.float64)
        self._b = np.asarray(b, dtype=np.float64)
        ca = reference_point_world(self._a, ref) if ca is None else np.asarray(ca, np.float64)
        cb = reference_point_world(self._b, ref) if cb is None else np.asarray(cb, np.float64)
        self._ca: list[float] = ca.tolist()
        self._dc: list[float] = (cb - ca).tolist()
        self._slerp = _slerp_constants(self._a[3:7], self._b[3:7])
        self._ref: list[float] = np.asarray(ref, dtype=np.float64).ravel().tolist()

    def floats(self, s: float) -> tuple[list[float], list[float]]:
        """The pose (7 floats) at a parameter 0 < s < 1 and its reference point (3 floats,
        world mm): ``ca + s * (cb - ca)`` and ``pose_from_reference``'s arithmetic."""
        q = _slerp_at(self._slerp, s)
        c = [u + s * d for u, d in zip(self._ca, self._dc, strict=True)]
        r = rotate_floats(*q, *self._ref)
        return [c[0] - r[0], c[1] - r[1], c[2] - r[2], *q], c

    def pose(self, s: float) -> Array:
        """The pose (7,) at parameter s: ``interpolate(a, b, s, ref)``'s bits (a copy of a
        or b at s = 0 or 1)."""
        if s == 0.0:
            return self._a.copy()
        if s == 1.0:
            return self._b.copy()
        return np.array(self.floats(s)[0])


def se3_metric(
    ca: ArrayLike, qa: ArrayLike, cb: ArrayLike, qb: ArrayLike, radius: float
) -> Array | float:
    """The SE(3) metric ``|cb - ca| + radius * angle(qa, qb)`` (mm) from reference points
    (world mm) and unit quaternions.

    It bounds how far any body point within ``radius`` of the reference point moves along
    the interpolated motion (linearly in the motion parameter): the planner's distance and
    the certificate's bound B. Single poses ((3,), (4,)) give a float; batches ((N, 3),
    (N, 4), either side or both) give (N,).
    """
    ca = np.asarray(ca, dtype=np.float64)
    cb = np.asarray(cb, dtype=np.float64)
    if ca.ndim == 1 and cb.ndim == 1:  # scalar fast path: the planner's distance per edge
        dc = cb - ca
        dot = min(abs(float(np.asarray(qa) @ np.asarray(qb))), 1.0)
        return math.sqrt(float(dc @ dc)) + radius * (2.0 * math.acos(dot))
    return np.linalg.norm(cb - ca, axis=-1) + radius * quat_angle(qa, qb)


def displacement_bound(a: ArrayLike, b: ArrayLike, ref: ArrayLike, radius: float) -> float:
    """Upper bound (mm) on how far any body point within ``radius`` of ``ref`` moves along a -> b.

    ``se3_metric`` of the poses' reference points and orientations; linear in the motion
    parameter.
    """
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    ca = reference_point_world(a, ref)
    cb = reference_point_world(b, ref)
    return float(se3_metric(ca, a[3:7], cb, b[3:7], radius))


def transform_points(pose: ArrayLike, points: ArrayLike) -> Array:
    """Return world coordinates of local points (N, 3) under a pose."""
    m = pose_to_matrix(pose)
    pts = np.asarray(points, dtype=np.float64)
    return pts @ m[:3, :3].T + m[:3, 3]
