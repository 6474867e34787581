"""Time parameterisation of a waypoint path: smooth, jerk-limited, bounded body-point motion.

The body cruises along each segment at a constant rate and changes velocity about each
waypoint with a jerk-limited blend (``planner.blend``): velocity and acceleration are
continuous everywhere (C^2), jerk is bounded, and the body rests only at the start, the
end, where the path reverses, where the caller asks (``rest``) and at both ends of the
protected segments (the release out of the start and the set-down into the goal keep
their exact straight geometry). Blends cut corners; ``allow`` caps, per waypoint, how far
(mm of body-point displacement) a blend may stray from the path (``planner.smooth``
certifies the blends and shrinks them where the world is close).

Limits hold for every body point within the radius r of the reference point, using the
bound family of ``geometry.pose.displacement_bound``: speed ``|v| + r |w|``, acceleration
``|a| + r |alpha| + r |w|^2``, jerk ``|j| + r (|alpha'| + 3 |alpha| |w| + |w|^3)``. The
planner budgets for them; the result is then measured on a fine grid (finite differences of
the exact velocities) and slowed uniformly if a bound is exceeded, so the limits are met.

``rest_to_rest_duration`` keeps the earlier profile (one quintic rest-to-rest motion per
segment, ``T >= 1.875 B / v_max`` and ``T^2 >= (5.7735 B + 3.5157 r theta^2) / a_max``) for
comparison.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from geometry import pose as P
from planner.blend import Blend, Cruise, SCurve, quat_log, wnorm
from planner.se3 import SE3Space

__all__ = [
    "TrajectoryOptions",
    "Trajectory",
    "time_parameterize",
    "segment_duration",
    "rest_to_rest_duration",
    "quintic",
    "body_kinematics",
    "plan_motion",
    "sample_motion",
    "resample",
    "Motion",
]

Array = NDArray[np.float64]
S1_MAX = 1.875
S2_MAX = 10.0 / np.sqrt(3.0)
#: the planner budgets this fraction of each limit (the measured check makes it exact)
HEADROOM = 1.0
#: a waypoint where the path turns back by more than arccos(-0.95) = 162 degrees is a rest
REVERSAL_COS = -0.95
#: iterations of the speed planner before it falls back to resting at every waypoint
MAX_ITERATIONS = 400
#: finite-difference step (s) and largest spacing (s) of the limit check
CHECK_H = 2e-4
CHECK_SPACING = 0.02


@dataclass(frozen=True)
class TrajectoryOptions:
    """Body-point speed (mm/s), acceleration (mm/s^2) and jerk (mm/s^3) limits; sample
    spacing in time (s) and in body-point displacement (mm)."""

    max_velocity: float = 100.0
    max_acceleration: float = 200.0
    max_jerk: float = 2000.0
    dt: float = 1.0 / 30.0
    max_step_mm: float = 5.0

    def __post_init__(self) -> None:
        for name in ("max_velocity", "max_acceleration", "max_jerk", "dt", "max_step_mm"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float):
                raise ValueError(f"{name} must be a number, got {v!r}")
            if not math.isfinite(v):
                raise ValueError(f"{name} must be finite, got {v!r}")
            if not v > 0:
                raise ValueError(f"{name} must be > 0, got {v!r}")

    def to_json(self) -> dict[str, Any]:
        """Plain-data form for plan.json."""
        return asdict(self)


@dataclass(frozen=True)
class Trajectory:
    """Dense samples: times (M,), poses (M, 7), world velocities (M, 6) (reference point
    mm/s, angular rad/s), the path segment each sample lies on (M,; -1 inside a blend).

    ``pieces`` are the analytic cruises and blends; ``rest`` the waypoints where the body
    stops; ``reached`` the largest body-point speed, acceleration and jerk bounds measured;
    ``time_scale`` the uniform slow-down the measurement asked for (1.0: none)."""

    t: Array
    poses: Array
    velocity: Array
    segment: NDArray[np.int64]
    pieces: tuple[Blend | Cruise, ...] = ()
    rest: tuple[int, ...] = ()
    reached: dict[str, float] = field(default_factory=dict)
    time_scale: float = 1.0

    @property
    def duration(self) -> float:
        """Total duration (s)."""
        return float(self.t[-1])

    @property
    def blends(self) -> list[Blend]:
        """The corner blends (the only pieces off the path), in time order."""
        return [p for p in self.pieces if isinstance(p, Blend)]


def quintic(tau: Array) -> Array:
    """The minimum-jerk rest-to-rest profile s(tau) on [0, 1]."""
    return tau**3 * (10.0 + tau * (-15.0 + 6.0 * tau))


def segment_duration(space: SE3Space, a: Array, b: Array, opts: TrajectoryOptions) -> float:
    """Shortest quintic rest-to-rest duration (s) of a -> b within the velocity and
    acceleration bounds (the earlier profile; no jerk limit)."""
    bound = space.distance(a, b)
    theta = float(P.quat_angle(a[3:7], b[3:7]))
    if bound <= 0.0:
        return 0.0
    t_v = S1_MAX * bound / opts.max_velocity
    t_a = np.sqrt((S2_MAX * bound + S1_MAX**2 * space.radius * theta**2) / opts.max_acceleration)
    return float(max(t_v, t_a))


def rest_to_rest_duration(space: SE3Space, path: Array, opts: TrajectoryOptions) -> float:
    """Duration (s) of the earlier profile: a quintic rest-to-rest motion per segment."""
    return float(
        sum(segment_duration(space, path[i], path[i + 1], opts) for i in range(len(path) - 1))
    )


# ---------------------------------------------------------------------------------------
# path geometry and the speed plan


@dataclass(frozen=True)
class _Geometry:
    path: Array  # (n + 1, 7) waypoints without repeats
    index: Array  # (n + 1,) their indices in the caller's path
    centers: Array  # (n + 1, 3)
    d: Array  # (n, 6): chart direction (dc, Omega) of each segment
    length: Array  # (n,): displacement bound |dc| + r |Omega| (mm)
    rot: Array  # (n,): angular speed per unit of body-point speed bound, |Omega| / length
    radius: float
    kappa: Array = field(default_factory=lambda: np.zeros(0))  # (n + 1,) ``_corner_shape``

    @property
    def n(self) -> int:
        return len(self.length)

    def unit(self, i: int) -> Array:
        """Segment i's chart direction scaled to weighted norm 1."""
        return self.d[i] / self.length[i]


def _geometry(space: SE3Space, path: Array, index: Array) -> _Geometry:
    c = space.center(path)
    n = len(path) - 1
    d = np.zeros((n, 6))
    for i in range(n):
        d[i, :3] = c[i + 1] - c[i]
        d[i, 3:] = quat_log(P.quat_multiply(P.quat_conjugate(path[i, 3:7]), path[i + 1, 3:7]))
    r = space.radius
    rot = np.linalg.norm(d[:, 3:], axis=1)
    length = np.linalg.norm(d[:, :3], axis=1) + r * rot
    geo = _Geometry(path, index, c, d, length, rot / length, r)
    kappa = np.ones(n + 1)
    for k in range(1, n):
        kappa[k] = _corner_shape(geo, k)
    return _Geometry(path, index, c, d, length, rot / length, r, kappa)


def _scaled_cos(geo: _Geometry, i: int, j: int) -> float:
    """Cosine between segments i and j in the (c, r phi) Euclidean chart."""
    w = np.array([1.0, 1.0, 1.0, geo.radius, geo.radius, geo.radius])
    a, b = geo.d[i] * w, geo.d[j] * w
    return float(a @ b / max(np.linalg.norm(a) * np.linalg.norm(b), 1e-300))


@dataclass(frozen=True)
class _Limits:
    v: float
    a: float
    j: float


def _budget(radius: float, w: float, rho: float, lim: _Limits) -> tuple[float, float, bool]:
    """Chart acceleration and jerk left for a velocity change once the rotation has taken
    its share: ``r w^2`` of the acceleration, ``r w^3 + 3 w rho a`` of the jerk (w the
    largest angular speed, rho the rotational share of the change); False when too little
    is left."""
    acc = lim.a - radius * w * w
    jerk = lim.j - radius * w**3 - 3.0 * w * rho * acc
    ok = acc >= 0.25 * lim.a and jerk >= 0.25 * lim.j
    return max(acc, 0.25 * lim.a), max(jerk, 0.25 * lim.j), ok


def _line_distance(p: Array, d: Array, r: float) -> float:
    """min over mu <= 1 of |p - mu d|_w (golden-section search; the norm is convex in mu)."""
    lo, hi = -2.0, 1.0
    g = (math.sqrt(5.0) - 1.0) / 2.0
    x1, x2 = hi - g * (hi - lo), lo + g * (hi - lo)
    f1, f2 = wnorm(p - x1 * d, r), wnorm(p - x2 * d, r)
    for _ in range(40):
        if f1 <= f2:
            hi, x2, f2 = x2, x1, f1
            x1 = hi - g * (hi - lo)
            f1 = wnorm(p - x1 * d, r)
        else:
            lo, x1, f1 = x1, x2, f2
            x2 = lo + g * (hi - lo)
            f2 = wnorm(p - x2 * d, r)
    return min(f1, f2, wnorm(p, r), wnorm(p - d, r))


def _corner_shape(geo: _Geometry, k: int) -> float:
    """kappa_k <= 1: a blend at waypoint k passed at speed bound v with profile G strays at
    most ``kappa_k v G(T)`` from the path. In its first half the pose is
    ``x_k - alpha v e_in + beta v e_out`` with beta <= G(T) <= alpha, which is at most
    ``beta v min_{mu <= 1} |e_out - mu e_in|_w`` from the incoming segment; the second half
    mirrors it (e the unit chart directions)."""
    e_in, e_out = geo.unit(k - 1), geo.unit(k)
    return max(_line_distance(e_out, e_in, geo.radius), _line_distance(e_in, e_out, geo.radius))


def _junction(geo: _Geometry, a: int, b: int, v: float, lim: _Limits) -> tuple[SCurve, float, bool]:
    """The blend through waypoints a..b passed at body-point speed bound v: its profile,
    a bound on its deviation from the path, and whether the limits leave room for it.
    The corners' velocity changes may overlap in time, so the profile is sized for their
    sum."""
    if v <= 0.0:
        return SCurve(0.0, 0.0), 0.0, True
    dvs = [geo.unit(k) - geo.unit(k - 1) for k in range(a, b + 1)]
    sizes = [wnorm(d, geo.radius) for d in dvs]
    total = sum(sizes)
    rot = sum(geo.radius * float(np.linalg.norm(d[3:])) for d in dvs)
    rho = 0.0 if total == 0.0 else rot / total
    w = v * float(np.max(geo.rot[a - 1 : b + 1]))
    acc, jerk, ok = _budget(geo.radius, w, rho, lim)
    prof = SCurve.fastest(v * total, acc, jerk)
    shape = geo.kappa[a] if a == b else total
    return prof, float(shape * v * prof.half_integral), ok


def _ramp(geo: _Geometry, i: int, x: float, y: float, lim: _Limits) -> SCurve:
    """The speed change x -> y (body-point speed bounds) along segment i."""
    w = max(x, y) * geo.rot[i]
    acc, jerk, _ = _budget(geo.radius, w, geo.radius * geo.rot[i], lim)
    return SCurve.fastest(abs(y - x), acc, jerk)


def _bisect_max(ok: Any, lo: float, hi: float, iters: int = 24) -> float:
    """Largest v in [lo, hi] with ok(v) (ok monotone: true up to a threshold); lo if none."""
    if ok(hi):
        return hi
    for _ in range(iters):
        mid = 0.5 * (lo + hi)
        if ok(mid):
            lo = mid
        else:
            hi = mid
    return lo


def _cruise_cap(geo: _Geometry, i: int, lim: _Limits) -> float:
    """Largest body-point speed bound on segment i: the limit, and room left by the
    rotation for speed changes (``_budget`` feasible at that speed)."""
    rho = geo.radius * geo.rot[i]

    def ok(v: float) -> bool:
        return _budget(geo.radius, v * geo.rot[i], rho, lim)[2]

    return _bisect_max(ok, 0.0, lim.v)


@dataclass(frozen=True)
class _Plan:
    """Waypoint runs turned as one blend (``junctions``, (first, last), in order, covering
    every waypoint), the speed bound at each (0: rest), its blend profile, and the peak
    speed bound on each segment between junctions (by segment index)."""

    junctions: list[tuple[int, int]]
    vj: Array
    profiles: list[SCurve]
    vp: Array

    def duration(self, geo: _Geometry, lim: _Limits) -> float:
        """Total duration (s)."""
        return sum(p.duration for p in _timeline(geo, self, lim))


def _junction_runs(geo: _Geometry, rest: Array, link: set[int]) -> list[tuple[int, int]]:
    """Waypoints grouped into junctions: segments in ``link`` join their two waypoints."""
    runs: list[tuple[int, int]] = []
    a = 0
    for k in range(1, geo.n + 1):
        if (k - 1) in link and not rest[k - 1] and not rest[k]:
            continue
        runs.append((a, k - 1))
        a = k
    runs.append((a, geo.n))
    return runs


def _plan_runs(
    geo: _Geometry, rest: Array, allow: Array, lim: _Limits, runs: list[tuple[int, int]]
) -> _Plan:
    """Speeds at every junction and peak speeds on every segment between them meeting the
    constraints: limits, each blend's deviation <= ``allow`` at its waypoints, and every
    segment long enough for its two half-blends and the speed changes between (backward
    and forward passes)."""
    m = len(runs)
    cap = np.array([_cruise_cap(geo, i, lim) for i in range(geo.n)])
    vj = np.zeros(m)

    def blend_ok(p: int, v: float) -> bool:
        a, b = runs[p]
        prof, dev, ok = _junction(geo, a, b, v, lim)
        reach = v * prof.duration / 2.0
        room = min(geo.length[a - 1], geo.length[b])
        return ok and dev <= float(np.min(allow[a : b + 1])) and reach <= room

    def t_half(p: int, v: float) -> float:
        a, b = runs[p]
        if v <= 0.0 or rest[a]:
            return 0.0
        return _junction(geo, a, b, v, lim)[0].duration / 2.0

    for p, (a, b) in enumerate(runs):
        if 0 < a and b < geo.n and not rest[a]:
            top = float(np.min(cap[a - 1 : b + 1]))
            vj[p] = _bisect_max(lambda v, p=p: blend_ok(p, v), 0.0, top)

    def need(i: int, va: float, vp: float, vb: float, ta: float, tb: float) -> float:
        up = _ramp(geo, i, va, vp, lim).duration * (va + vp) / 2.0
        down = _ramp(geo, i, vp, vb, lim).duration * (vp + vb) / 2.0
        return va * ta + up + down + vb * tb

    def fits(p: int, va: float, vb: float) -> bool:
        i = runs[p][1]  # the segment from junction p to junction p + 1
        ta, tb = t_half(p, va), t_half(p + 1, vb)
        return need(i, va, max(va, vb), vb, ta, tb) <= geo.length[i] * (1.0 - 1e-12)

    for _ in range(60):
        for p in reversed(range(m - 1)):  # decelerations, from the end
            if vj[p] > vj[p + 1] and not fits(p, vj[p], vj[p + 1]):
                vj[p] = _bisect_max(lambda v, p=p: fits(p, v, vj[p + 1]), vj[p + 1], vj[p])
        for p in range(m - 1):  # accelerations, from the start
            if vj[p + 1] > vj[p] and not fits(p, vj[p], vj[p + 1]):
                vj[p + 1] = _bisect_max(lambda v, p=p: fits(p, vj[p], v), vj[p], vj[p + 1])
        bad = [p for p in range(m - 1) if not fits(p, vj[p], vj[p + 1])]
        if not bad:
            break
        for p in bad:
            vj[p] *= 0.8
            vj[p + 1] *= 0.8
    else:
        raise RuntimeError("internal error: the speed plan did not converge")
    half = [t_half(p, vj[p]) for p in range(m)]
    vp = np.zeros(geo.n)
    for p in range(m - 1):
        i = runs[p][1]
        lo = max(vj[p], vj[p + 1])
        ta, tb = half[p], half[p + 1]
        vp[i] = _bisect_max(
            lambda v, i=i, p=p, ta=ta, tb=tb: need(i, vj[p], v, vj[p + 1], ta, tb) <= geo.length[i],
            lo,
            max(cap[i], lo),
        )
    for p, (a, b) in enumerate(runs):
        vp[a:b] = vj[p]  # segments inside a junction: passed at its speed
    profiles = [_junction(geo, a, b, vj[p], lim)[0] for p, (a, b) in enumerate(runs)]
    return _Plan(runs, vj, profiles, vp)


def _plan(geo: _Geometry, rest: Array, allow: Array, lim: _Limits) -> _Plan:
    """The faster of two plans: every waypoint its own blend, or in addition the corners
    at both ends of a segment too short for their two blends turned as one (their windows
    overlapping)."""
    single = _plan_runs(geo, rest, allow, lim, _junction_runs(geo, rest, set()))
    vj = single.vj  # one junction per waypoint here
    link = {
        i
        for i in range(1, geo.n - 1)
        if not (rest[i] or rest[i + 1])
        and min(vj[i], vj[i + 1]) > 0.0
        and single.vp[i] < 0.999 * _cruise_cap(geo, i, lim)
        and single.vp[i] <= 1.02 * max(vj[i], vj[i + 1])  # no room to speed up
    }
    if not link:
        return single
    linked = _plan_runs(geo, rest, allow, lim, _junction_runs(geo, rest, link))
    return linked if linked.duration(geo, lim) < single.duration(geo, lim) else single


def _timeline(geo: _Geometry, plan: _Plan, lim: _Limits) -> list[Blend | Cruise]:
    """Pieces in time order: the blend at each junction, then the next segment's
    speed-up, cruise and slow-down."""
    pieces: list[Blend | Cruise] = []
    t = 0.0
    runs, vj, vp = plan.junctions, plan.vj, plan.vp
    for p, (a, b) in enumerate(runs):
        prof = plan.profiles[p]
        if prof.duration > 0.0:
            v = float(vj[p])
            dev = _junction(geo, a, b, v, lim)[1]
            seg = np.arange(a - 1, b + 1)
            pieces.append(
                Blend(
                    t,
                    geo.path[a],
                    geo.centers[a],
                    geo.d[seg],
                    geo.length[seg],
                    v,
                    prof,
                    a - 1,
                    b,
                    tuple(int(geo.index[k]) for k in range(a, b + 1)),
                    dev,
                )
            )
            t += pieces[-1].duration
        if p == len(runs) - 1:
            break
        k = b  # the segment to the next junction
        nxt = plan.profiles[p + 1]
        L = geo.length[k]
        va, vb, vk = float(vj[p]), float(vj[p + 1]), float(vp[k])
        a_, b_, om = geo.path[k], geo.path[k + 1], geo.d[k, 3:].copy()
        s = va * prof.duration / 2.0 / L
        end = 1.0 - vb * nxt.duration / 2.0 / L
        up = _ramp(geo, k, va, vk, lim)
        down = _ramp(geo, k, vk, vb, lim)
        s_down = end - down.duration * (vk + vb) / 2.0 / L
        steps = [
            (up, va, vk, up.duration),
            (SCurve(0.0, 0.0), vk, vk, 0.0),
            (down, vk, vb, down.duration),
        ]
        for i, (prof_i, x, y, dur) in enumerate(steps):
            if i == 1:  # the cruise covers what the speed changes leave
                dur = max(s_down - s, 0.0) * L / vk if vk > 0.0 else 0.0
            if dur <= 0.0:
                continue
            pieces.append(Cruise(t, dur, a_, b_, om, s, x / L, y / L, prof_i, int(geo.index[k])))
            s += (dur * (x + y) / 2.0) / L if i != 1 else dur * x / L
            t += dur
    return pieces


def _retimed(pieces: list[Blend | Cruise], k: float) -> list[Blend | Cruise]:
    """The same motion k times slower."""
    out: list[Blend | Cruise] = []
    t = 0.0
    for p in pieces:
        q = p.scaled(k, t)
        out.append(q)
        t += q.duration
    return out


# ---------------------------------------------------------------------------------------
# measuring the limits


def body_kinematics(
    radius: float, v: Array, v_minus: Array, v_plus: Array, h: float
) -> tuple[Array, Array, Array]:
    """Speed, acceleration and jerk bounds (N,) of any body point within ``radius`` of the
    reference point, from world velocities (N, 6) at t and t -/+ h (central differences)."""
    acc = (v_plus - v_minus) / (2.0 * h)
    jerk = (v_plus - 2.0 * v + v_minus) / (h * h)
    n = np.linalg.norm
    w = n(v[:, 3:], axis=1)
    al = n(acc[:, 3:], axis=1)
    speed = n(v[:, :3], axis=1) + radius * w
    a = n(acc[:, :3], axis=1) + radius * (al + w * w)
    j = n(jerk[:, :3], axis=1) + radius * (n(jerk[:, 3:], axis=1) + 3.0 * al * w + w**3)
    return speed, a, j


def _measure(space: SE3Space, pieces: list[Blend | Cruise]) -> dict[str, float]:
    """Largest speed, acceleration and jerk bounds over a fine grid of every piece."""
    best = {"velocity": 0.0, "acceleration": 0.0, "jerk": 0.0}
    for p in pieces:
        if p.duration <= 0.0:
            continue
        steady = isinstance(p, Cruise) and p.u_a == p.u_b
        m = 8 if steady else int(np.clip(np.ceil(p.duration / CHECK_SPACING), 8, 2000))
        t = p.t0 + p.duration * np.linspace(0.0, 1.0, m + 1)
        _, v = p.evaluate(space, np.concatenate([t, t - CHECK_H, t + CHECK_H]))
        sp, ac, je = body_kinematics(space.radius, *np.split(v, 3), CHECK_H)
        best["velocity"] = max(best["velocity"], float(sp.max()))
        best["acceleration"] = max(best["acceleration"], float(ac.max()))
        best["jerk"] = max(best["jerk"], float(je.max()))
    return best


# ---------------------------------------------------------------------------------------
# the entry point


def _rest_flags(geo: _Geometry, rest: set[int], head: int, tail: int) -> Array:
    """Waypoints where the body stops: the ends, the given ones, reversals and the ends of
    the protected segments (except between two protected segments in line)."""
    n = geo.n
    flags = np.zeros(n + 1, dtype=bool)
    flags[0] = flags[n] = True
    for k in rest:
        flags[k] = True
    for k in range(1, n):
        cos = _scaled_cos(geo, k - 1, k)
        protected = (k <= head) or (k >= n - tail)
        both = (k < head) or (k > n - tail)  # protected segments on both sides
        if (protected and not (both and cos > 1.0 - 1e-9)) or cos < REVERSAL_COS:
            flags[k] = True
    return flags


@dataclass(frozen=True)
class Motion:
    """The analytic motion before sampling: pieces in time order and the rest waypoints."""

    pieces: tuple[Blend | Cruise, ...]
    rest: tuple[int, ...]

    @property
    def blends(self) -> list[Blend]:
        """The corner blends (the only pieces off the path)."""
        return [p for p in self.pieces if isinstance(p, Blend)]


def _dedupe(space: SE3Space, path: Array) -> Array:
    """Indices of the waypoints kept: repeats (no motion) dropped, the last one kept."""
    keep = [0]
    for i in range(1, len(path)):
        if space.distance(path[keep[-1]], path[i]) > 1e-9:
            keep.append(i)
    if len(keep) >= 2:
        keep[-1] = len(path) - 1
    return np.array(keep)


def plan_motion(
    space: SE3Space,
    path: Array,
    opts: TrajectoryOptions = TrajectoryOptions(),
    *,
    head: int = 0,
    tail: int = 0,
    rest: set[int] | frozenset[int] = frozenset(),
    allow: Array | None = None,
) -> Motion:
    """The smooth motion along ``path`` within the options' limits (before the measured
    check): ``head``/``tail`` the first / last segments kept exactly (straight, resting at
    their ends); ``rest`` more waypoints to stop at; ``allow`` (N,) the largest deviation
    (body-point mm) of the blend at each waypoint (default: unlimited)."""
    path = np.asarray(path, dtype=np.float64)
    idx = _dedupe(space, path)
    if len(idx) < 2:
        return Motion((), (0,))
    geo = _geometry(space, path[idx], idx)
    seg = idx[:-1]
    red = {int(o): k for k, o in enumerate(idx)}
    n_head = int(np.sum(seg < head))
    n_tail = int(np.sum(seg >= len(path) - 1 - tail))
    flags = _rest_flags(geo, {red[k] for k in rest if k in red}, n_head, n_tail)
    h = HEADROOM
    lim = _Limits(opts.max_velocity * h, opts.max_acceleration * h, opts.max_jerk * h)
    full = np.full(len(path), np.inf) if allow is None else np.asarray(allow, dtype=np.float64)
    plan = _plan(geo, flags, full[idx], lim)
    pieces = _timeline(geo, plan, lim)
    stops = flags.copy()
    for (a, b), v in zip(plan.junctions, plan.vj, strict=True):
        if v <= 0.0:
            stops[a : b + 1] = True
    return Motion(tuple(pieces), tuple(int(idx[i]) for i in np.flatnonzero(stops)))


def _sample(
    space: SE3Space, pieces: tuple[Blend | Cruise, ...], path: Array, opts: TrajectoryOptions
) -> tuple[Array, Array, Array, NDArray[np.int64]]:
    ts, ps, vs, segs = [], [], [], []
    for p in pieces:
        if p.duration <= 1e-9:
            continue
        n = max(
            1,
            int(np.ceil(p.duration / opts.dt - 1e-9)),
            int(np.ceil(opts.max_velocity * p.duration / opts.max_step_mm - 1e-9)),
        )
        t = p.t0 + p.duration * np.arange(n) / n
        poses, vel = p.evaluate(space, t)
        if isinstance(p, Cruise) and p.u_a == 0.0 and p.s0 == 0.0:
            poses[0] = p.a  # a start from rest: exactly at its waypoint
        ts.append(t)
        ps.append(poses)
        vs.append(vel)
        segs.append(np.full(n, p.seg if isinstance(p, Cruise) else -1, dtype=np.int64))
    end = pieces[-1].t0 + pieces[-1].duration
    ts.append(np.array([end]))
    ps.append(path[-1:].copy())
    vs.append(np.zeros((1, 6)))
    segs.append(np.array([len(path) - 2], dtype=np.int64))
    return np.concatenate(ts), np.concatenate(ps), np.concatenate(vs), np.concatenate(segs)


def sample_motion(
    space: SE3Space, path: Array, motion: Motion, opts: TrajectoryOptions = TrajectoryOptions()
) -> Trajectory:
    """Measure the motion's speed, acceleration and jerk bounds on a fine grid, slow it
    down uniformly if one exceeds its limit (same curve, so certificates still hold), and
    sample it densely (spacing at most ``opts.dt`` and ``opts.max_step_mm``)."""
    path = np.asarray(path, dtype=np.float64)
    if not motion.pieces:
        z = np.zeros((2, 6))
        return Trajectory(np.array([0.0, opts.dt]), path[[0, -1]].copy(), z, np.zeros(2, np.int64))
    pieces = list(motion.pieces)
    reached = _measure(space, pieces)
    k = max(
        1.0,
        reached["velocity"] / opts.max_velocity,
        math.sqrt(reached["acceleration"] / opts.max_acceleration),
        math.cbrt(reached["jerk"] / opts.max_jerk),
    )
    if k > 1.0:  # k times slower: speeds / k, accelerations / k^2, jerks / k^3
        k *= 1.0 + 1e-6
        pieces = _retimed(pieces, k)
        reached = {
            "velocity": reached["velocity"] / k,
            "acceleration": reached["acceleration"] / k**2,
            "jerk": reached["jerk"] / k**3,
        }
    t, poses, vel, seg = _sample(space, tuple(pieces), path, opts)
    return Trajectory(t, poses, vel, seg, tuple(pieces), motion.rest, reached, float(k))


def time_parameterize(
    space: SE3Space,
    path: Array,
    opts: TrajectoryOptions = TrajectoryOptions(),
    **kwargs: Any,
) -> Trajectory:
    """``plan_motion`` then ``sample_motion``: dense, time-stamped poses along ``path``
    (keywords ``head``, ``tail``, ``rest``, ``allow`` as ``plan_motion``); the rest
    waypoints, the start and the end appear exactly."""
    return sample_motion(space, path, plan_motion(space, path, opts, **kwargs), opts)


def resample(space: SE3Space, path: Array, traj: Trajectory, opts: TrajectoryOptions) -> Trajectory:
    """The same motion (``traj.pieces``, already measured) sampled with the spacing of ``opts``."""
    if not traj.pieces:
        return traj
    t, poses, vel, seg = _sample(space, traj.pieces, np.asarray(path, dtype=np.float64), opts)
    return Trajectory(t, poses, vel, seg, traj.pieces, traj.rest, traj.reached, traj.time_scale)
