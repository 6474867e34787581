"""The pieces of a smooth motion along a waypoint path: straight cruises and jerk-limited blends.

Chart. Near waypoint k a pose is ``(c, q_k * exp(phi))``: the reference point c (world mm)
and a rotation vector phi (rad) in the body frame at q_k. Both path segments that meet at
waypoint k are straight lines through ``(c_k, 0)`` in this chart, traversed at a constant
rate: the incoming one as ``(c_k + (s - 1) dc_{k-1}, (s - 1) Omega_{k-1})``, the outgoing one
as ``(c_k + s dc_k, s Omega_k)``, with ``Omega_i = log(q_i^-1 q_{i+1})`` the segment's constant
body-frame rotation (slerp along the shorter arc, as ``geometry.pose.interpolate``).

Norm. ``|(dc, dphi)|_w = |dc| + r |dphi|`` bounds how far any body point within r of the
reference point moves between two chart poses, and ``|x'|_w`` bounds its speed (the right
Jacobian of SO(3) has norm <= 1): the bound family of ``geometry.pose.displacement_bound``.

Blend. Around waypoint k the chart velocity changes from ``V_in`` to ``V_out``:
``x'(u) = V_in + (V_out - V_in) sigma(u)``, u in [0, 2T], with ``sigma`` a jerk-limited S-curve
from 0 to 1, point-symmetric about its midpoint (``sigma(u) + sigma(2T - u) = 1``). Then
``x(u) = x_k + V_in (u - T - G(u)) + V_out G(u)`` with ``G = int sigma`` and ``G(2T) = T``: the
blend leaves the incoming line at ``x_k - V_in T`` and joins the outgoing one at
``x_k + V_out T`` exactly, with the cruise velocity and zero acceleration on either side, so
the motion is C^2 and its chart jerk is ``(V_out - V_in) sigma''`` (bounded). By convexity
``|x'|_w <= max(|V_in|_w, |V_out|_w)`` along it. A ramp from or to rest is a blend with
``V_in = 0`` or ``V_out = 0``; it stays on its segment.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import NDArray

from geometry import pose as P
from planner.se3 import SE3Space

Array = NDArray[np.float64]

__all__ = [
    "SCurve",
    "Blend",
    "Cruise",
    "quat_exp",
    "quat_log",
    "right_jacobian_apply",
    "wnorm",
]


def wnorm(v: Array, radius: float) -> float:
    """The weighted chart norm ``|v[:3]| + radius |v[3:]|`` of a chart vector (6,)."""
    return float(math.hypot(*v[:3]) + radius * math.hypot(*v[3:]))


def quat_exp(phi: Array) -> Array:
    """Unit quaternions (N, 4) (w, x, y, z) of rotation vectors phi (N, 3) (rad)."""
    theta = np.linalg.norm(phi, axis=-1)
    half = 0.5 * theta
    small = theta < 1e-6
    k = np.where(small, 0.5 - theta**2 / 48.0, np.sin(half) / np.where(small, 1.0, theta))
    return np.concatenate([np.cos(half)[..., None], k[..., None] * phi], axis=-1)


def quat_log(q: Array) -> Array:
    """The rotation vector (3,) (rad, angle <= pi) of a unit quaternion (4,) (w, x, y, z)."""
    q = np.asarray(q, dtype=np.float64)
    if q[0] < 0.0:
        q = -q
    n = float(np.linalg.norm(q[1:]))
    if n < 1e-12:
        return 2.0 * q[1:] / max(q[0], 1e-300)
    return 2.0 * math.atan2(n, q[0]) * q[1:] / n


def right_jacobian_apply(phi: Array, v: Array) -> Array:
    """``J_r(phi) v`` row by row (N, 3): the body angular velocity of ``q0 exp(phi(t))``
    when ``phi' = v``. ``J_r = I - (1 - cos t)/t^2 [phi]x + (t - sin t)/t^3 [phi]x^2``."""
    theta = np.linalg.norm(phi, axis=-1)
    small = theta < 1e-4
    ts = np.where(small, 1.0, theta)
    a = np.where(small, 0.5 - theta**2 / 24.0, (1.0 - np.cos(theta)) / ts**2)
    b = np.where(small, 1.0 / 6.0 - theta**2 / 120.0, (theta - np.sin(theta)) / ts**3)
    pv = np.cross(phi, v)
    return v - a[:, None] * pv + b[:, None] * np.cross(phi, pv)


@dataclass(frozen=True)
class SCurve:
    """A jerk-limited rise of sigma from 0 to 1: jerk phases of ``tj`` s, a constant-rate
    phase of ``ta`` s between them (duration ``2 tj + ta``), point-symmetric in time."""

    tj: float
    ta: float

    @property
    def duration(self) -> float:
        """Total duration (s)."""
        return 2.0 * self.tj + self.ta

    @staticmethod
    def fastest(size: float, acc: float, jerk: float) -> SCurve:
        """The shortest rise for a change of ``size`` (chart units) keeping ``size * sigma'``
        <= ``acc`` and ``size * |sigma''|`` <= ``jerk``."""
        if size <= 0.0:
            return SCurve(0.0, 0.0)
        if size >= acc * acc / jerk:
            return SCurve(acc / jerk, size / acc - acc / jerk)
        return SCurve(math.sqrt(size / jerk), 0.0)

    def scaled(self, k: float) -> SCurve:
        """The same rise stretched in time by ``k``."""
        return SCurve(self.tj * k, self.ta * k)

    @property
    def peak_rate(self) -> float:
        """Largest sigma' (1/s)."""
        d = self.tj + self.ta
        return 0.0 if d <= 0.0 else 1.0 / d

    @property
    def peak_jerk(self) -> float:
        """Largest |sigma''| (1/s^2)."""
        return 0.0 if self.tj <= 0.0 else self.peak_rate / self.tj

    @property
    def half_integral(self) -> float:
        """G at the midpoint: the integral of sigma over the first half (s)."""
        tj, v = self.tj, self.ta / 2.0
        if tj <= 0.0:
            return 0.0
        j = self.peak_jerk
        return j * tj**3 / 6.0 + (j * tj * tj / 2.0) * v + self.peak_rate * v * v / 2.0

    def at(self, u: float) -> tuple[float, float]:
        """sigma and G at one time u (s), in plain floats: the arithmetic of ``evaluate``
        without its per-call array overhead (the certificates evaluate one pose at a time)."""
        dur = self.duration
        if dur <= 0.0:
            return (1.0 if u >= 0.0 else 0.0), max(u, 0.0)
        a = self.peak_rate
        j = self.peak_jerk
        tj = self.tj
        w = min(max(u, 0.0), dur)
        first = min(w, dur - w)
        x = min(first, tj)
        v = max(first - tj, 0.0)
        s_half = j * x * x / 2.0 + a * v
        g_half = j * x**3 / 6.0 + (j * tj * tj / 2.0) * v + a * v * v / 2.0
        if w > 0.5 * dur:
            return 1.0 - s_half, w - dur / 2.0 + g_half + max(u - dur, 0.0)
        return s_half, g_half + max(u - dur, 0.0)

    def evaluate(self, u: Array) -> tuple[Array, Array, Array]:
        """sigma, its integral G and sigma' at times u (s from the start; clamped outside:
        sigma = 0, G = 0 before, sigma = 1, G = u - duration / 2 after)."""
        u = np.asarray(u, dtype=np.float64)
        dur = self.duration
        if dur <= 0.0:
            s = (u >= 0.0).astype(np.float64)
            return s, np.maximum(u, 0.0), np.zeros_like(u)
        a = self.peak_rate
        j = self.peak_jerk
        tj = self.tj
        w = np.clip(u, 0.0, dur)
        # the second half mirrors the first: sigma(w) = 1 - sigma(dur - w) and
        # G(w) = w - dur / 2 + G(dur - w); ``first`` is the time from the nearer end
        first = np.minimum(w, dur - w)
        mirror = w > 0.5 * dur
        x = np.minimum(first, tj)  # time inside the jerk phase
        v = np.clip(first - tj, 0.0, None)  # time inside the constant-rate phase
        s_half = j * x * x / 2.0 + a * v
        g_half = j * x**3 / 6.0 + (j * tj * tj / 2.0) * v + a * v * v / 2.0
        d1 = np.where(first < tj, j * x, a)
        sigma = np.where(mirror, 1.0 - s_half, s_half)
        g = np.where(mirror, w - dur / 2.0 + g_half, g_half) + np.clip(u - dur, 0.0, None)
        d1 = np.where((u <= 0.0) | (u >= dur), 0.0, d1)
        return sigma, g, d1


@dataclass(frozen=True)
class Blend:
    """The turn at waypoints ``waypoints`` (one, or a run joined by very short segments),
    passed at body-point speed bound ``speed``, starting at time ``t0``.

    ``pose``/``center``: the first waypoint's pose and reference point; ``d`` (n, 6) and
    ``length`` (n,): chart directions and lengths of the segments involved, from the one
    it leaves (``seg_in``) to the one it joins (``seg_out``). Each corner j changes the
    progress rates of its two segments by the S-curve ``profile`` centred on the time the
    corner would be reached at constant speed (corner j + 1 comes ``length / speed`` of
    the segment between after corner j), so the windows of neighbouring corners may
    overlap. The pose is the product of every segment's motion so far,
    ``q = q_first * exp(a_0 Omega_0) * ... * exp(a_n Omega_n)`` (``a_0 = s_in - 1``, then
    the progress of each further segment) and ``c = c_first + sum a_i dc_i``: on a segment
    exactly whenever only one progress is strictly between 0 and 1. Rates never go
    negative and add up (weighted by length) to ``speed``, which therefore bounds every
    body point's speed along the blend."""

    t0: float
    pose: Array
    center: Array
    d: Array
    length: Array
    speed: float
    profile: SCurve
    seg_in: int
    seg_out: int
    waypoints: tuple[int, ...] = ()
    #: upper bound (body-point mm) on how far it strays from the path
    deviation: float = 0.0

    @property
    def waypoint(self) -> int:
        """The (first) waypoint it turns at, as an index into the path."""
        return self.waypoints[0] if self.waypoints else -1

    @property
    def half(self) -> float:
        """Half a corner's window, T (s): it consumes ``T speed`` of the outer segments."""
        return 0.5 * self.profile.duration

    @cached_property
    def starts(self) -> Array:
        """Start of each corner's window (s from ``t0``)."""
        gaps = self.length[1:-1] / self.speed
        return np.concatenate([[0.0], np.cumsum(gaps)])

    @cached_property
    def duration(self) -> float:
        """Duration (s)."""
        return float(self.starts[-1] + self.profile.duration)

    def _progress(self, t: Array) -> tuple[Array, Array]:
        """Progress offsets a (N, n) and rates a' (N, n) of the segments involved."""
        u = np.asarray(t, dtype=np.float64) - self.t0
        sig, g = [], []
        for tau in self.starts:
            s_j, g_j, _ = self.profile.evaluate(u - tau)
            sig.append(s_j)
            g.append(g_j)
        k = self.speed / self.length
        n = len(self.length)
        a = np.empty((len(u), n))
        r = np.empty((len(u), n))
        a[:, 0] = k[0] * ((u - self.half) - g[0])
        r[:, 0] = k[0] * (1.0 - sig[0])
        for i in range(1, n - 1):
            a[:, i] = k[i] * (g[i - 1] - g[i])
            r[:, i] = k[i] * (sig[i - 1] - sig[i])
        a[:, -1] = k[-1] * g[-1]
        r[:, -1] = k[-1] * sig[-1]
        return a, r

    def _orientations(self, a: Array) -> list[Array]:
        """The frame after each segment's factor: prefix products (N, 4) per segment."""
        q = np.broadcast_to(self.pose[3:7], (len(a), 4))
        out = []
        for i in range(len(self.length)):
            q = P.quat_multiply(q, quat_exp(a[:, i : i + 1] * self.d[i, 3:]))
            out.append(q)
        return out

    @cached_property
    def _scalars(self) -> tuple[list[float], list[float], list[list[float]], list[float]]:
        """Window starts, progress rates per unit of G, and the segments' chart directions
        (dc, Omega) and the first waypoint's pose, as plain floats for ``pose_at``."""
        k = (self.speed / self.length).tolist()
        return self.starts.tolist(), k, self.d.tolist(), self.pose.tolist()

    def pose_at(self, space: SE3Space, t: float) -> Array:
        """The pose (7,) at one time t: ``poses`` for a single time, the same operations in
        the same order in plain floats (the same bits on every SM-465 blend checked), a
        few times faster for one pose."""
        starts, k, d, pose = self._scalars
        u = t - self.t0
        sg = [self.profile.at(u - tau) for tau in starts]
        n = len(k)
        a = [0.0] * n
        a[0] = k[0] * ((u - self.half) - sg[0][1])
        for i in range(1, n - 1):
            a[i] = k[i] * (sg[i - 1][1] - sg[i][1])
        a[-1] = k[-1] * sg[-1][1]
        w, x, y, z = pose[3:7]
        for ai, di in zip(a, d, strict=True):
            px, py, pz = ai * di[3], ai * di[4], ai * di[5]
            theta = math.sqrt(px * px + py * py + pz * pz)
            if theta < 1e-6:
                h = 0.5 - theta**2 / 48.0
            else:
                h = math.sin(0.5 * theta) / theta
            ew, ex, ey, ez = math.cos(0.5 * theta), h * px, h * py, h * pz
            w, x, y, z = (
                w * ew - x * ex - y * ey - z * ez,
                w * ex + x * ew + y * ez - z * ey,
                w * ey - x * ez + y * ew + z * ex,
                w * ez + x * ey - y * ex + z * ew,
            )
        c = self.center + np.array([a]) @ self.d[:, :3]  # as ``poses`` sums it
        return space.from_center(c[0], np.array([w, x, y, z]))

    def poses(self, space: SE3Space, t: Array) -> Array:
        """Poses (N, 7) at times t."""
        a, _ = self._progress(t)
        c = self.center + a @ self.d[:, :3]
        return space.from_center(c, self._orientations(a)[-1])

    def evaluate(self, space: SE3Space, t: Array) -> tuple[Array, Array]:
        """Poses (N, 7) and world velocities (N, 6): reference point (mm/s), angular (rad/s)."""
        a, r = self._progress(t)
        frames = self._orientations(a)
        c = self.center + a @ self.d[:, :3]
        w = np.zeros((len(a), 3))
        for i, q in enumerate(frames):
            w += np.einsum("nij,nj->ni", P.quat_to_matrix(q), np.outer(r[:, i], self.d[i, 3:]))
        return space.from_center(c, frames[-1]), np.concatenate([r @ self.d[:, :3], w], axis=1)

    def scaled(self, k: float, t0: float) -> Blend:
        """The same blend k times slower, starting at ``t0``."""
        return Blend(
            t0,
            self.pose,
            self.center,
            self.d,
            self.length,
            self.speed / k,
            self.profile.scaled(k),
            self.seg_in,
            self.seg_out,
            self.waypoints,
            self.deviation,
        )


@dataclass(frozen=True)
class Cruise:
    """Motion along segment ``seg`` (a -> b, body rotation ``omega`` (3,)) from motion
    parameter ``s0`` at time ``t0``: its rate (1/s) goes from ``u_a`` to ``u_b`` by the S-curve
    ``profile`` (``s = s0 + u_a tau + (u_b - u_a) G(tau)``), or stays constant for
    ``duration`` s when ``u_a == u_b``. Every pose lies on the segment."""

    t0: float
    duration: float
    a: Array
    b: Array
    omega: Array
    s0: float
    u_a: float
    u_b: float
    profile: SCurve
    seg: int
    #: the segment's reference-point displacement (mm), if known (else computed per call)
    dc: Array | None = None

    def evaluate(self, space: SE3Space, t: Array) -> tuple[Array, Array]:
        """Poses (N, 7) on the segment and world velocities (N, 6), as ``Blend.evaluate``."""
        tau = np.asarray(t, dtype=np.float64) - self.t0
        sigma, g, _ = self.profile.evaluate(tau)
        s = self.s0 + self.u_a * tau + (self.u_b - self.u_a) * g
        rate = self.u_a + (self.u_b - self.u_a) * sigma
        poses = space.interpolate(self.a, self.b, s)
        dc = space.center(self.b) - space.center(self.a) if self.dc is None else self.dc
        wb = np.outer(rate, self.omega)
        w = np.einsum("nij,nj->ni", P.quat_to_matrix(poses[:, 3:7]), wb)
        return poses, np.concatenate([np.outer(rate, dc), w], axis=1)

    def scaled(self, k: float, t0: float) -> Cruise:
        """The same motion k times slower, starting at ``t0``."""
        return Cruise(
            t0,
            self.duration * k,
            self.a,
            self.b,
            self.omega,
            self.s0,
            self.u_a / k,
            self.u_b / k,
            self.profile.scaled(k),
            self.seg,
            self.dc,
        )
