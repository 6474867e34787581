"""The SE(3) state space: pose arrays, the displacement metric, interpolation, sampling.

States are pose arrays ``[x, y, z, qw, qx, qy, qz]`` (``geometry.pose``). The distance
between two poses is the SE(3) metric ``|delta c| + r * angle`` (mm) and the motion between
them the interpolation of ``geometry.pose`` (``se3_metric``, ``interpolate``: the same
functions the certificate uses): the metric bounds how far any body point moves along the
interpolated motion, so step sizes and resolutions are body-point distances in mm.
Bounds constrain the body's *reference point* c (world mm), not the frame origin.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from geometry import pose as P

Array = NDArray[np.float64]

__all__ = ["SE3Space", "random_quaternions"]


def random_quaternions(rng: np.random.Generator, n: int) -> Array:
    """Return ``(n, 4)`` unit quaternions (w, x, y, z), uniform on SO(3) (Shoemake 1992)."""
    u1, u2, u3 = rng.random((3, n))
    a = np.sqrt(1.0 - u1)
    b = np.sqrt(u1)
    t2 = 2.0 * np.pi * u2
    t3 = 2.0 * np.pi * u3
    return np.stack([b * np.cos(t3), a * np.sin(t2), a * np.cos(t2), b * np.sin(t3)], axis=1)


@dataclass(frozen=True)
class SE3Space:
    """Poses of one rigid body: reference point ``ref`` (local mm), radius ``r`` (mm), bounds.

    ``lo``/``hi`` (world mm) bound the reference point c of every sampled state.
    """

    ref: Array
    radius: float
    lo: Array
    hi: Array
    #: ``contains``' floats: the reference point and the bounds widened by 1e-9
    _box: tuple[tuple[float, ...], ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "ref", np.asarray(self.ref, dtype=np.float64).reshape(3))
        object.__setattr__(self, "lo", np.asarray(self.lo, dtype=np.float64).reshape(3))
        object.__setattr__(self, "hi", np.asarray(self.hi, dtype=np.float64).reshape(3))
        object.__setattr__(self, "radius", float(self.radius))
        if self.radius <= 0 or not np.all(self.hi > self.lo):
            raise ValueError("SE3Space needs radius > 0 and hi > lo on every axis")
        box = (self.ref.tolist(), (self.lo - 1e-9).tolist(), (self.hi + 1e-9).tolist())
        object.__setattr__(self, "_box", tuple(tuple(v) for v in box))

    # -- reference point --------------------------------------------------------------

    def center(self, poses: ArrayLike) -> Array:
        """World position(s) of the reference point of pose(s): (7,) -> (3,), (N, 7) -> (N, 3)."""
        return P.reference_point_world(poses, self.ref)

    def from_center(self, c: ArrayLike, q: ArrayLike) -> Array:
        """Pose(s) whose reference point is at world ``c`` with orientation ``q``."""
        return P.pose_from_reference(c, q, self.ref)

    # -- metric ------------------------------------------------------------------------

    def distance(
        self, a: ArrayLike, b: ArrayLike, ca: ArrayLike | None = None, cb: ArrayLike | None = None
    ) -> float:
        """Displacement bound (mm) between poses a and b: ``geometry.pose.se3_metric``
        (``|delta c| + r * angle``); the centres may be passed in."""
        a = np.asarray(a, dtype=np.float64)
        b = np.asarray(b, dtype=np.float64)
        ca = self.center(a) if ca is None else ca
        cb = self.center(b) if cb is None else cb
        return float(P.se3_metric(ca, a[3:7], cb, b[3:7], self.radius))

    def distance_many(
        self,
        a: ArrayLike,
        poses: ArrayLike,
        centers: ArrayLike | None = None,
        a_center: ArrayLike | None = None,
    ) -> Array:
        """Distances (mm) from pose ``a`` to each of ``poses`` (N, 7); centres may be passed in."""
        a = np.asarray(a, dtype=np.float64)
        poses = np.asarray(poses, dtype=np.float64)
        ca = self.center(a) if a_center is None else a_center
        cs = self.center(poses) if centers is None else centers
        return np.asarray(P.se3_metric(ca, a[3:7], cs, poses[:, 3:7], self.radius))

    # -- motion -----------------------------------------------------------------------

    def interpolate(
        self,
        a: ArrayLike,
        b: ArrayLike,
        s: ArrayLike,
        ca: ArrayLike | None = None,
        cb: ArrayLike | None = None,
    ) -> Array:
        """Pose(s) at motion parameter(s) s of a -> b: ``geometry.pose.interpolate`` (reference
        point linear, orientation slerp); the end centres ``ca``/``cb`` may be passed in."""
        return P.interpolate(a, b, s, self.ref, ca, cb)

    def interpolate_point(
        self, a: ArrayLike, b: ArrayLike, s: float, ca: ArrayLike, cb: ArrayLike
    ) -> tuple[Array, Array]:
        """The pose at one parameter s of a -> b (``interpolate``) and its reference point
        ``ca + s * (cb - ca)`` from the end centres: ``geometry.pose.interpolate_point``."""
        return P.interpolate_point(a, b, s, self.ref, ca, cb)

    def motion_samples(
        self,
        a: ArrayLike,
        b: ArrayLike,
        n: int,
        ca: ArrayLike | None = None,
        cb: ArrayLike | None = None,
    ) -> P.MotionSamples:
        """The poses at s = k / n (k = 1 .. n - 1) of a -> b, computed on demand
        (``geometry.pose.MotionSamples``: the bits of ``interpolate`` at those s)."""
        return P.MotionSamples(a, b, n, self.ref, ca, cb)

    # -- sampling -----------------------------------------------------------------------

    def contains(self, pose: ArrayLike) -> bool:
        """True when the reference point of ``pose`` lies inside the bounds (inclusive)."""
        p = np.asarray(pose, dtype=np.float64)
        if p.shape != (7,):
            c = self.center(p)
            return bool(np.all(c >= self.lo - 1e-9) and np.all(c <= self.hi + 1e-9))
        # one pose in floats: ``center``'s arithmetic (rotate_floats, then the sums)
        x, y, z, w, qx, qy, qz = p.tolist()
        ref, lo, hi = self._box
        r = P.rotate_floats(w, qx, qy, qz, *ref)
        c = (x + r[0], y + r[1], z + r[2])
        return lo[0] <= c[0] <= hi[0] and lo[1] <= c[1] <= hi[1] and lo[2] <= c[2] <= hi[2]

    def sample_uniform(self, rng: np.random.Generator, n: int | None = None) -> Array:
        """Uniform pose(s): reference point uniform in the bounds, rotation uniform on SO(3)."""
        m = 1 if n is None else n
        c = self.lo + (self.hi - self.lo) * rng.random((m, 3))
        q = random_quaternions(rng, m)
        out = self.from_center(c, q)
        return out[0] if n is None else out

    def sample_near(self, rng: np.random.Generator, pose: ArrayLike, sigma: float) -> Array:
        """A Gaussian perturbation of ``pose``, body-point scale ``sigma`` (mm), clipped to bounds.

        The centre moves by N(0, sigma^2/3 per axis); the rotation turns about a uniform axis by
        an angle |N(0, (sigma / r)^2)|.
        """
        pose = np.asarray(pose, dtype=np.float64)
        c = self.center(pose) + rng.normal(0.0, sigma / np.sqrt(3.0), 3)
        c = np.clip(c, self.lo, self.hi)
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        ang = abs(rng.normal(0.0, sigma / self.radius))
        dq = np.concatenate([[np.cos(ang / 2)], np.sin(ang / 2) * axis])
        q = P.quat_multiply(dq, pose[3:7])
        return self.from_center(c, q / np.linalg.norm(q))
