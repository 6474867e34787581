"""The array paths of ``geometry.pose`` as they were before the float fast paths: the
references the fast paths must equal bit for bit (numpy operations on whole vectors)."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from geometry import pose as P

Array = NDArray[np.float64]


def rotate_vector(q: Array, v: Array) -> Array:
    """R(q) v for quaternions (..., 4) by ``geometry.pose.rotate_vector``'s numpy path (the
    one it takes for arrays of three or more dimensions), unchanged by the fast paths."""
    return P.rotate_vector(q[None, None], v)[0, 0]


def slerp_one(qa: Array, qb: Array, s: float) -> Array:
    """The former ``_slerp_one``: numpy on 4-vectors."""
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


def interpolate_one(a: Array, b: Array, s: float, ref: Array, ca: Array, cb: Array) -> Array:
    """The former scalar path of ``interpolate`` for s other than 0 and 1."""
    c = ca + s * (cb - ca)
    q = slerp_one(a[3:7], b[3:7], s)
    return np.concatenate([c - rotate_vector(q, ref), q])


def interpolate_many(a: Array, b: Array, s: Array, ref: Array, ca: Array, cb: Array) -> Array:
    """The former numpy path of ``interpolate`` for a 1-D array of parameters in (0, 1)."""
    qa, qb = a[3:7], b[3:7]
    dot = float(qa @ qb)
    if dot < 0.0:
        qb = -qb
        dot = -dot
    ss = s[:, None]
    if dot > 1.0 - 1e-12:
        out = qa + ss * (qb - qa)
    else:
        theta = math.acos(min(dot, 1.0))
        out = (np.sin((1.0 - ss) * theta) * qa + np.sin(ss * theta) * qb) / math.sin(theta)
    q = out / np.sqrt(np.einsum("ij,ij->i", out, out))[:, None]
    return np.concatenate([ca + ss * (cb - ca) - rotate_vector(q, ref), q], axis=-1)
