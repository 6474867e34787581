"""Poses in a workspace passage, and bridges through it, for the RRT to connect to.

``passage_pose`` puts the body's reference point on the narrow part of the workspace
route (``planner.guide``); half the time one of the body's principal axes is turned along
the route (a shaft into its bore, a peg into its hole), with a random roll about it and a
small tilt, else the orientation is uniform. A pose in collision gets a few Gaussian
perturbations of the passage's scale (a cheap retraction: the passage is thin, and a pose
almost in it usually has a free pose nearby). ``bridge`` walks straight chains both ways
along the route from such a free pose (``planner.escape.escape_chain``), so that the
passage is spanned by poses whose ends lie in the open, where the trees reach them easily.

Only candidates: every bridge edge is an ordinary tree edge, checked discretely and
certified lazily like any other.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from geometry import pose as P
from planner.escape import escape_chain
from planner.guide import WorkspaceGuide
from planner.se3 import SE3Space, random_quaternions

__all__ = ["principal_axes", "passage_pose", "bridge"]

Array = NDArray[np.float64]


def principal_axes(vertices: ArrayLike, ref: ArrayLike) -> Array:
    """(3, 3) rows: the body's principal axes (local frame) of its vertex cloud around ``ref``."""
    v = np.asarray(vertices, dtype=np.float64) - np.asarray(ref, dtype=np.float64)
    _, _, vt = np.linalg.svd(v - v.mean(axis=0), full_matrices=False)
    return vt


def _turn_onto(a: Array, b: Array) -> Array:
    """Unit quaternion turning unit vector ``a`` onto unit vector ``b`` (shortest arc)."""
    c = float(a @ b)
    if c < -1.0 + 1e-12:
        perp = np.cross(a, [1.0, 0.0, 0.0])
        if np.linalg.norm(perp) < 1e-6:
            perp = np.cross(a, [0.0, 1.0, 0.0])
        perp /= np.linalg.norm(perp)
        return np.array([0.0, *perp])
    q = np.array([1.0 + c, *np.cross(a, b)])
    return q / np.linalg.norm(q)


def _axis_angle_q(axis: Array, angle: float) -> Array:
    return np.array([np.cos(angle / 2), *(np.sin(angle / 2) * axis)])


def passage_pose(
    space: SE3Space,
    rng: np.random.Generator,
    guide: WorkspaceGuide,
    axes: Array,
    is_free: Callable[[Array], bool],
    tries: int = 8,
    tilt_deg: float = 5.0,
) -> tuple[Array, Array] | None:
    """A free pose with its reference point on the guide's narrow part, and the route
    direction there; None when ``tries`` perturbations found none."""
    point, tangent = guide.sample(rng)
    if rng.random() < 0.5:
        a = axes[int(rng.integers(3))] * (1.0 if rng.random() < 0.5 else -1.0)
        q = _turn_onto(a, tangent)
        q = P.quat_multiply(_axis_angle_q(tangent, float(rng.random() * 2 * np.pi)), q)
        tilt_axis = np.cross(tangent, rng.normal(size=3))
        n = np.linalg.norm(tilt_axis)
        if n > 1e-9:
            tilt = abs(rng.normal(0.0, np.radians(tilt_deg)))
            q = P.quat_multiply(_axis_angle_q(tilt_axis / n, tilt), q)
    else:
        q = random_quaternions(rng, 1)[0]
    pose = space.from_center(np.clip(point, space.lo, space.hi), q / np.linalg.norm(q))
    if is_free(pose):
        return pose, tangent
    for _ in range(tries):
        cand = space.sample_near(rng, pose, guide.pitch)
        if is_free(cand):
            return cand, tangent
    return None


def bridge(
    space: SE3Space,
    pose: Array,
    direction: Array,
    step: float,
    length: float,
    motion_ok: Callable[[Array, Array], bool],
) -> list[Array]:
    """Free poses in order along ``-direction`` ... ``pose`` ... ``+direction``: straight
    chains from ``pose`` both ways (orientation kept), each up to ``length`` mm, walked
    galloping (``escape_chain``: as far as step by step, in fewer and longer motions)."""
    back = escape_chain(space, pose, -direction, step, length, motion_ok, gallop=True)
    ahead = escape_chain(space, pose, direction, step, length, motion_ok, gallop=True)
    return back[::-1] + [np.asarray(pose, dtype=np.float64)] + ahead
