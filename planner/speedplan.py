"""The speed plan of a smooth motion along a waypoint path (``planner.trajectory``).

Waypoints are grouped into junctions (one waypoint, or corners joined by a segment too
short for their two blends); each junction is passed at one body-point speed bound (0: a
rest) with a jerk-limited blend (``planner.blend``), and each segment between junctions
speeds up, cruises and slows down by S-curves. Backward and forward passes make every
segment long enough for its two half-blends and the speed changes between; each speed is
the largest one the limits, the rotation's share of them and the blend's allowed
deviation from the path leave. ``timeline`` turns a plan into pieces in time order.

In line. A waypoint where the outgoing segment continues the incoming one (the same unit
chart direction, up to ``INLINE_TOL``) needs no blend: the velocity there is the same on
both sides, so the body passes it at the segments' speed with no piece off the path (no
deviation, so no tube and nothing to certify beyond the two segments).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from geometry import pose as P
from planner.blend import Blend, Cruise, SCurve, quat_log, wnorm
from planner.se3 import SE3Space

Array = NDArray[np.float64]

#: a waypoint is in line when the unit chart directions (weighted norm 1) of its two
#: segments differ by at most this much: passing it changes the velocity by at most this
#: share of the speed (1e-7 mm/s at 100 mm/s), far below anything measured
INLINE_TOL = 1e-9

__all__ = [
    "Geometry",
    "INLINE_TOL",
    "Limits",
    "Plan",
    "path_geometry",
    "scaled_cos",
    "make_plan",
    "timeline",
    "retimed",
]


@dataclass(frozen=True)
class Geometry:
    path: Array  # (n + 1, 7) waypoints without repeats
    index: Array  # (n + 1,) their indices in the caller's path
    centers: Array  # (n + 1, 3)
    d: Array  # (n, 6): chart direction (dc, Omega) of each segment
    length: Array  # (n,): displacement bound |dc| + r |Omega| (mm)
    rot: Array  # (n,): angular speed per unit of body-point speed bound, |Omega| / length
    radius: float
    kappa: Array = field(default_factory=lambda: np.zeros(0))  # (n + 1,) ``_corner_shape``
    #: (n + 1,) interior waypoints in line (``INLINE_TOL``): passed without a blend
    inline: NDArray[np.bool_] = field(default_factory=lambda: np.zeros(0, dtype=bool))
    #: what the speed plan derives from the geometry alone, kept between its many calls
    #: (``_run_shape`` per junction, ``_caps``)
    memo: dict[Any, Any] = field(default_factory=dict, compare=False, repr=False)

    @property
    def n(self) -> int:
        return len(self.length)

    def unit(self, i: int) -> Array:
        """Segment i's chart direction scaled to weighted norm 1."""
        return self.d[i] / self.length[i]


def path_geometry(space: SE3Space, path: Array, index: Array, shapes: bool = True) -> Geometry:
    """The chart geometry of ``path`` (waypoints without repeats, at ``index`` in the
    caller's path): segment directions and lengths, in-line waypoints and (``shapes``)
    corner shapes (else all 1: enough to tell where the body rests)."""
    c = space.center(path)
    n = len(path) - 1
    d = np.zeros((n, 6))
    for i in range(n):
        d[i, :3] = c[i + 1] - c[i]
        d[i, 3:] = quat_log(P.quat_multiply(P.quat_conjugate(path[i, 3:7]), path[i + 1, 3:7]))
    r = space.radius
    rot = np.linalg.norm(d[:, 3:], axis=1)
    length = np.linalg.norm(d[:, :3], axis=1) + r * rot
    geo = Geometry(path, index, c, d, length, rot / length, r)
    kappa = np.ones(n + 1)
    inline = np.zeros(n + 1, dtype=bool)
    for k in range(1, n):
        if shapes:
            kappa[k] = _corner_shape(geo, k)
        inline[k] = wnorm(geo.unit(k) - geo.unit(k - 1), r) <= INLINE_TOL
    return Geometry(path, index, c, d, length, rot / length, r, kappa, inline)


def scaled_cos(geo: Geometry, i: int, j: int) -> float:
    """Cosine between segments i and j in the (c, r phi) Euclidean chart."""
    w = np.array([1.0, 1.0, 1.0, geo.radius, geo.radius, geo.radius])
    a, b = geo.d[i] * w, geo.d[j] * w
    return float(a @ b / max(np.linalg.norm(a) * np.linalg.norm(b), 1e-300))


@dataclass(frozen=True)
class Limits:
    """Body-point speed, acceleration and jerk limits (mm/s, mm/s^2, mm/s^3)."""

    v: float
    a: float
    j: float


def _budget(
    radius: float, w: float, rho: float, lim: Limits, size: float
) -> tuple[float, float, bool]:
    """Chart acceleration and jerk left for a velocity change of ``size`` once the rotation
    has taken its share: ``r w^2`` of the acceleration, ``r w^3 + 3 w rho A`` of the jerk
    (w the largest angular speed, rho the rotational share of the change, A the change's
    peak chart acceleration); False when too little is left.

    A is first bounded by the whole acceleration budget. When that leaves under a quarter
    of the jerk, A is taken as the peak the change reaches: a jerk-limited change (size <
    acc^2 / J) peaks at ``sqrt(size J)``, so J = j0 - c sqrt(size J) (j0 = j - r w^3,
    c = 3 w rho), a quadratic in sqrt(J). Without it a large acceleration limit beside a
    small jerk one (1e9 mm/s^2, 1e-3 mm/s^3) left no jerk for any turn, and the speed plan
    crawled at 1e-11 mm/s (a motion lasting 90,000 years)."""
    acc = lim.a - radius * w * w
    j0 = lim.j - radius * w**3
    # the rotation's jerk share uses the acceleration the change is given (at least a
    # quarter of the limit): with the rotation's own acceleration above the limit, acc is
    # negative and -3 w rho acc once gave more jerk than the limit itself
    jerk = j0 - 3.0 * w * rho * max(acc, 0.25 * lim.a)
    if jerk < 0.25 * lim.j and j0 > 0.0 and acc > 0.0 and size > 0.0:
        c_root = 3.0 * w * rho * math.sqrt(size)
        x = 2.0 * j0 / (c_root + math.sqrt(c_root * c_root + 4.0 * j0))  # sqrt(J), stably
        if size * x * x < acc * acc:  # jerk-limited indeed: the peak is sqrt(size J) < acc
            jerk = x * x
    ok = acc >= 0.25 * lim.a and jerk >= 0.25 * lim.j
    return max(acc, 0.25 * lim.a), max(jerk, 0.25 * lim.j), ok


def _line_distance(p: Array, d: Array, r: float) -> float:
    """min over mu <= 1 of |p - mu d|_w (golden-section search; the norm is convex in mu).
    Plain floats: the arithmetic of ``wnorm`` on arrays, without its per-call overhead."""
    p0, p1, p2, p3, p4, p5 = p.tolist()
    d0, d1, d2, d3, d4, d5 = d.tolist()

    def f(mu: float) -> float:
        return math.hypot(p0 - mu * d0, p1 - mu * d1, p2 - mu * d2) + r * math.hypot(
            p3 - mu * d3, p4 - mu * d4, p5 - mu * d5
        )

    lo, hi = -2.0, 1.0
    g = (math.sqrt(5.0) - 1.0) / 2.0
    x1, x2 = hi - g * (hi - lo), lo + g * (hi - lo)
    f1, f2 = f(x1), f(x2)
    for _ in range(40):
        if f1 <= f2:
            hi, x2, f2 = x2, x1, f1
            x1 = hi - g * (hi - lo)
            f1 = f(x1)
        else:
            lo, x1, f1 = x1, x2, f2
            x2 = lo + g * (hi - lo)
            f2 = f(x2)
    return min(f1, f2, wnorm(p, r), wnorm(p - d, r))


def _corner_shape(geo: Geometry, k: int) -> float:
    """kappa_k <= 1: a blend at waypoint k passed at speed bound v with profile G strays at
    most ``kappa_k v G(T)`` from the path. In its first half the pose is
    ``x_k - alpha v e_in + beta v e_out`` with beta <= G(T) <= alpha, which is at most
    ``beta v min_{mu <= 1} |e_out - mu e_in|_w`` from the incoming segment; the second half
    mirrors it (e the unit chart directions)."""
    e_in, e_out = geo.unit(k - 1), geo.unit(k)
    return max(_line_distance(e_out, e_in, geo.radius), _line_distance(e_in, e_out, geo.radius))


def _run_shape(geo: Geometry, a: int, b: int) -> tuple[float, float, float, float] | None:
    """What the blend through waypoints a..b takes from the geometry (None: an in-line
    waypoint, no blend): the summed size of its velocity changes per unit of speed, their
    rotational share, the largest angular speed per unit of speed, and its deviation
    factor. Memoised on ``geo``: the speed plan asks for the same junctions many times."""
    key = ("run", a, b)
    if key not in geo.memo:
        if a == b and geo.inline[a]:
            geo.memo[key] = None
        else:
            dvs = [geo.unit(k) - geo.unit(k - 1) for k in range(a, b + 1)]
            sizes = [wnorm(d, geo.radius) for d in dvs]
            total = sum(sizes)
            rot = sum(geo.radius * float(np.linalg.norm(d[3:])) for d in dvs)
            rho = 0.0 if total == 0.0 else rot / total
            shape = float(geo.kappa[a]) if a == b else total
            geo.memo[key] = (total, rho, float(np.max(geo.rot[a - 1 : b + 1])), shape)
    return geo.memo[key]  # type: ignore[no-any-return]


def _junction(geo: Geometry, a: int, b: int, v: float, lim: Limits) -> tuple[SCurve, float, bool]:
    """The blend through waypoints a..b passed at body-point speed bound v: its profile,
    a bound on its deviation from the path, and whether the limits leave room for it.
    The corners' velocity changes may overlap in time, so the profile is sized for their
    sum. An in-line waypoint needs no blend (a zero profile, no deviation)."""
    shape = None if v <= 0.0 else _run_shape(geo, a, b)
    if shape is None:
        return SCurve(0.0, 0.0), 0.0, True
    total, rho, rot, kappa = shape
    acc, jerk, ok = _budget(geo.radius, v * rot, rho, lim, v * total)
    prof = SCurve.fastest(v * total, acc, jerk)
    return prof, float(kappa * v * prof.half_integral), ok


def _ramp(geo: Geometry, i: int, x: float, y: float, lim: Limits) -> SCurve:
    """The speed change x -> y (body-point speed bounds) along segment i."""
    rot = _floats(geo, "rot")[i]
    w = max(x, y) * rot
    acc, jerk, _ = _budget(geo.radius, w, geo.radius * rot, lim, abs(y - x))
    return SCurve.fastest(abs(y - x), acc, jerk)


def _floats(geo: Geometry, name: str) -> list[float]:
    """``geo.<name>`` as a list of plain floats (memoised): the scalar code of the speed
    plan indexes it thousands of times, and a float is cheaper than a numpy scalar."""
    key = ("floats", name)
    if key not in geo.memo:
        geo.memo[key] = getattr(geo, name).tolist()
    return geo.memo[key]  # type: ignore[no-any-return]


#: ``_bisect_max(positive=True)`` steps down by this factor when its halvings found nothing
_DOWN = 16.0


def _bisect_max(ok: Any, lo: float, hi: float, iters: int = 24, positive: bool = False) -> float:
    """Largest v in [lo, hi] with ok(v) (ok monotone: true up to a threshold); lo if none.

    ``iters`` halvings of [lo, hi] find a threshold to ``(hi - lo) / 2^iters``. From
    lo = 0 a threshold below that step is lost: with limits far apart (1e9 mm/s with
    0.1 mm/s^2 allows ~6 mm/s at a corner, below 1e9 / 2^24) a segment's speed stayed 0
    and the segment was never travelled. ``positive`` (0 is no answer: some v > 0 is ok)
    then steps down by ``_DOWN`` until ok (at most ~270 steps, to the smallest float)
    and halves that step ``iters`` times (the same relative precision)."""
    if ok(hi):
        return hi
    found = _halve(ok, lo, hi, iters)
    if found > 0.0 or lo != 0.0 or not positive:
        return found
    while not ok(hi / _DOWN):
        hi /= _DOWN
        if hi == 0.0:
            return 0.0
    return _halve(ok, hi / _DOWN, hi, iters)


def _halve(ok: Any, lo: float, hi: float, iters: int) -> float:
    """``iters`` halvings of [lo, hi] (ok(lo) assumed, ok monotone): the last v found ok."""
    for _ in range(iters):
        mid = 0.5 * (lo + hi)
        if ok(mid):
            lo = mid
        else:
            hi = mid
    return lo


def _cruise_cap(geo: Geometry, i: int, lim: Limits) -> float:
    """Largest body-point speed bound on segment i: the limit, and room left by the
    rotation for speed changes (``_budget`` feasible at that speed, for a change of up to
    that speed: a ramp to rest)."""
    rot = _floats(geo, "rot")[i]
    rho = geo.radius * rot

    def ok(v: float) -> bool:
        return _budget(geo.radius, v * rot, rho, lim, v)[2]

    return _bisect_max(ok, 0.0, lim.v, positive=True)


def _caps(geo: Geometry, lim: Limits) -> Array:
    """``_cruise_cap`` of every segment (memoised per limits)."""
    key = ("caps", lim)
    if key not in geo.memo:
        geo.memo[key] = np.array([_cruise_cap(geo, i, lim) for i in range(geo.n)])
    return geo.memo[key]  # type: ignore[no-any-return]


@dataclass(frozen=True)
class Plan:
    """Waypoint runs turned as one blend (``junctions``, (first, last), in order, covering
    every waypoint), the speed bound at each (0: rest), its blend profile, and the peak
    speed bound on each segment between junctions (by segment index)."""

    junctions: list[tuple[int, int]]
    vj: Array
    profiles: list[SCurve]
    vp: Array

    def duration(self, geo: Geometry, lim: Limits) -> float:
        """Total duration (s)."""
        return sum(p.duration for p in timeline(geo, self, lim))


def _junction_runs(geo: Geometry, rest: Array, link: set[int]) -> list[tuple[int, int]]:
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
    geo: Geometry, rest: Array, allow: Array, lim: Limits, runs: list[tuple[int, int]]
) -> Plan:
    """Speeds at every junction and peak speeds on every segment between them meeting the
    constraints: limits, each blend's deviation <= ``allow`` at its waypoints, and every
    segment long enough for its two half-blends and the speed changes between (backward
    and forward passes)."""
    m = len(runs)
    cap = _caps(geo, lim)
    length = _floats(geo, "length")
    vj = np.zeros(m)

    def blend_ok(p: int, v: float) -> bool:
        a, b = runs[p]
        prof, dev, ok = _junction(geo, a, b, v, lim)
        reach = v * prof.duration / 2.0
        room = min(length[a - 1], length[b])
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
        return need(i, va, max(va, vb), vb, ta, tb) <= length[i] * (1.0 - 1e-12)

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
            lambda v, i=i, p=p, ta=ta, tb=tb: need(i, vj[p], v, vj[p + 1], ta, tb) <= length[i],
            lo,
            max(cap[i], lo),
            positive=True,  # a segment between two rests is still travelled
        )
    for p, (a, b) in enumerate(runs):
        vp[a:b] = vj[p]  # segments inside a junction: passed at its speed
    profiles = [_junction(geo, a, b, vj[p], lim)[0] for p, (a, b) in enumerate(runs)]
    return Plan(runs, vj, profiles, vp)


def make_plan(geo: Geometry, rest: Array, allow: Array, lim: Limits) -> Plan:
    """The faster of two plans: every waypoint its own blend, or in addition the corners
    at both ends of a segment too short for their two blends turned as one (their windows
    overlapping; never an in-line waypoint, which needs no blend)."""
    single = _plan_runs(geo, rest, allow, lim, _junction_runs(geo, rest, set()))
    vj = single.vj  # one junction per waypoint here
    link = {
        i
        for i in range(1, geo.n - 1)
        if not (rest[i] or rest[i + 1] or geo.inline[i] or geo.inline[i + 1])
        and min(vj[i], vj[i + 1]) > 0.0
        and single.vp[i] < 0.999 * _caps(geo, lim)[i]
        and single.vp[i] <= 1.02 * max(vj[i], vj[i + 1])  # no room to speed up
    }
    if not link:
        return single
    linked = _plan_runs(geo, rest, allow, lim, _junction_runs(geo, rest, link))
    return linked if linked.duration(geo, lim) < single.duration(geo, lim) else single


def timeline(geo: Geometry, plan: Plan, lim: Limits) -> list[Blend | Cruise]:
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
            on = int(geo.index[k])  # the segment, as an index into the caller's path
            pieces.append(Cruise(t, dur, a_, b_, om, s, x / L, y / L, prof_i, on, geo.d[k, :3]))
            s += (dur * (x + y) / 2.0) / L if i != 1 else dur * x / L
            t += dur
    return pieces


def retimed(pieces: list[Blend | Cruise], k: float) -> list[Blend | Cruise]:
    """The same motion k times slower."""
    out: list[Blend | Cruise] = []
    t = 0.0
    for p in pieces:
        q = p.scaled(k, t)
        out.append(q)
        t += q.duration
    return out
