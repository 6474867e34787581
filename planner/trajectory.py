"""Time parameterisation of a waypoint path: smooth, jerk-limited, bounded body-point motion.

The body cruises along each segment at a constant rate and changes velocity about each
waypoint with a jerk-limited blend (``planner.blend``): velocity and acceleration are
continuous everywhere (C^2), jerk is bounded, and the body rests only at the start, the
end, where the path reverses, where the caller asks (``rest``) and at both ends of the
protected segments (the release out of the start and the set-down into the goal keep
their exact straight geometry; where two protected segments meet in line the body passes
without a stop and without a blend). Blends cut corners; waypoints in line need none and
are passed on the path whatever their ``allow``; ``allow`` caps, per waypoint, how far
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
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from geometry import pose as P
from geometry.errors import InputError
from geometry.formats.path_csv import MAX_ROWS
from geometry.schema import (
    MAX_LENGTH_MM,
    MIN_STEP_MM,
    Integer,
    Number,
    check_fields,
    option,
    to_table,
)
from planner.blend import Blend, Cruise
from planner.se3 import SE3Space
from planner.speedplan import (
    Geometry,
    Limits,
    make_plan,
    path_geometry,
    retimed,
    scaled_cos,
    timeline,
)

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
    "corner_waypoints",
    "MAX_SAMPLES",
    "SampleLimitError",
]

Array = NDArray[np.float64]
S1_MAX = 1.875
S2_MAX = 10.0 / np.sqrt(3.0)
#: the planner budgets this fraction of each limit (the measured check makes it exact)
HEADROOM = 1.0
#: a waypoint where the path turns back by more than arccos(-0.95) = 162 degrees is a rest
REVERSAL_COS = -0.95
#: finite-difference step (s) and largest spacing (s) of the limit check
CHECK_H = 2e-4
CHECK_SPACING = 0.02


#: a body-point rate limit (mm/s, mm/s^2, mm/s^3): at least 1e-3 (a micrometre per
#: second: slower motions last for days and only reach the sample limit), at most 1e9
RATE = Number(1e-3, 1e9)
#: the default limit on samples per trajectory: what ``verify`` checks by default (every
#: pair of samples is re-certified, a few ms each: 100,000 pairs take minutes)
DEFAULT_MAX_SAMPLES = 100_000
#: the largest ``trajectory.max_samples``: the trajectory file readers' row limit
#: (``geometry.formats.path_csv.MAX_ROWS``), so every trajectory written can be read back
MAX_SAMPLES = MAX_ROWS


class SampleLimitError(InputError):
    """A trajectory that would need more samples than ``trajectory.max_samples``."""


@dataclass(frozen=True)
class TrajectoryOptions:
    """Limits on any body point within the radius of the reference point and the sample
    spacing (``[trajectory]`` of a problem file), each option declared once."""

    max_velocity: float = option(
        "max_velocity_mm_s", 100.0, RATE, unit="mm/s", help="speed limit of every body point"
    )
    max_acceleration: float = option(
        "max_acceleration_mm_s2",
        200.0,
        RATE,
        unit="mm/s²",
        help="acceleration limit of every body point",
    )
    max_jerk: float = option(
        "max_jerk_mm_s3", 2000.0, RATE, unit="mm/s³", help="jerk limit of every body point"
    )
    dt: float = option(
        "dt_s",
        1.0 / 30.0,
        Number(1e-4, 1.0),
        unit="s",
        help="longest time between samples of trajectory.csv",
    )
    max_step_mm: float = option(
        "max_step_mm",
        5.0,
        Number(MIN_STEP_MM, MAX_LENGTH_MM),
        unit="mm",
        help="most body-point motion between samples of trajectory.csv",
    )
    max_samples: int = option(
        "max_samples",
        DEFAULT_MAX_SAMPLES,
        Integer(2, MAX_SAMPLES, hi_open=False),
        help="most samples in trajectory.csv, counted before sampling (each pair is "
        "re-certified, a few ms per pair); more is an error naming the limits",
    )

    def __post_init__(self) -> None:
        check_fields(self)

    def to_json(self) -> dict[str, Any]:
        """plan.json's ``options.trajectory``: the problem-file table."""
        return to_table(self)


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


#: pieces shorter than this fraction of the sample spacing are not sampled on their own
MIN_SAMPLED_FRACTION = 1e-3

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


def _rest_flags(geo: Geometry, rest: set[int], head: int, tail: int) -> Array:
    """Waypoints where the body stops: the ends, the given ones, reversals and the ends of
    the protected segments (except between two protected segments in line, which the body
    passes on their exact geometry: ``planner.speedplan`` gives it no blend)."""
    n = geo.n
    flags = np.zeros(n + 1, dtype=bool)
    flags[0] = flags[n] = True
    for k in rest:
        flags[k] = True
    for k in range(1, n):
        cos = scaled_cos(geo, k - 1, k)
        protected = (k <= head) or (k >= n - tail)
        both = (k < head) or (k > n - tail)  # protected segments on both sides
        if (protected and not (both and geo.inline[k])) or cos < REVERSAL_COS:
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


#: 1 - |q_a . q_b| at or below this is no rotation: the rounding of the dot product of two
#: unit quaternions (``SE3Space.distance`` reads it through arccos, so an exact repeat measures
#: up to ~3e-8 rad, several um on a large body: not 0)
_SAME_ROTATION = 8.0 * np.finfo(np.float64).eps


def _is_repeat(space: SE3Space, a: Array, b: Array) -> bool:
    """True when b is a pose that a stays at: the same bits, or reference points within
    1e-9 mm and quaternions within the dot product's rounding (``_SAME_ROTATION``), or
    ``SE3Space.distance`` within 1e-9 mm."""
    if np.array_equal(a, b):
        return True
    ca, cb = space.center(a), space.center(b)
    if float(np.linalg.norm(cb - ca)) <= 1e-9:
        if 1.0 - min(abs(float(a[3:7] @ b[3:7])), 1.0) <= _SAME_ROTATION:
            return True
    return space.distance(a, b) <= 1e-9


def _dedupe(space: SE3Space, path: Array) -> Array:
    """Indices of the waypoints kept: repeats (no motion: ``_is_repeat``) dropped, the
    last one kept."""
    keep = [0]
    for i in range(1, len(path)):
        if not _is_repeat(space, path[keep[-1]], path[i]):
            keep.append(i)
    if len(keep) >= 2:
        keep[-1] = len(path) - 1
    return np.array(keep)


def _geometry_and_rests(
    space: SE3Space,
    path: Array,
    idx: Array,
    head: int,
    tail: int,
    rest: set[int] | frozenset[int],
    shapes: bool = True,
) -> tuple[Geometry, Array]:
    """The chart geometry of the waypoints kept (``idx``; ``shapes`` as
    ``path_geometry``) and their rest flags."""
    geo = path_geometry(space, path[idx], idx, shapes)
    seg = idx[:-1]
    red = {int(o): k for k, o in enumerate(idx)}
    n_head = int(np.sum(seg < head))
    n_tail = int(np.sum(seg >= len(path) - 1 - tail))
    return geo, _rest_flags(geo, {red[k] for k in rest if k in red}, n_head, n_tail)


def corner_waypoints(space: SE3Space, path: Array, *, head: int = 0, tail: int = 0) -> list[int]:
    """Indices into ``path`` of the waypoints ``plan_motion`` (same ``head``/``tail``, no
    extra rests) may turn with a blend: interior, not repeated, not a rest (a reversal or
    an end of a protected segment), not in line. Only their ``allow`` is ever read."""
    path = np.asarray(path, dtype=np.float64)
    idx = _dedupe(space, path)
    if len(idx) < 3:
        return []
    geo, flags = _geometry_and_rests(space, path, idx, head, tail, frozenset(), shapes=False)
    return [int(idx[k]) for k in range(1, geo.n) if not (flags[k] or geo.inline[k])]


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
    geo, flags = _geometry_and_rests(space, path, idx, head, tail, rest)
    h = HEADROOM
    lim = Limits(opts.max_velocity * h, opts.max_acceleration * h, opts.max_jerk * h)
    full = np.full(len(path), np.inf) if allow is None else np.asarray(allow, dtype=np.float64)
    plan = make_plan(geo, flags, full[idx], lim)
    pieces = timeline(geo, plan, lim)
    stops = flags.copy()
    for (a, b), v in zip(plan.junctions, plan.vj, strict=True):
        if v <= 0.0:
            stops[a : b + 1] = True
    return Motion(tuple(pieces), tuple(int(idx[i]) for i in np.flatnonzero(stops)))


def _ceil(x: float) -> float:
    """``ceil(x - 1e-9)`` as a float; inf for anything not finite or beyond 1e300."""
    return float(math.ceil(x - 1e-9)) if x < 1e300 else math.inf


def _sample_counts(pieces: tuple[Blend | Cruise, ...], opts: TrajectoryOptions) -> list[int]:
    """Samples of each piece (spacing at most ``opts.dt`` and ``opts.max_step_mm`` at
    ``opts.max_velocity``; 0 for a piece far shorter than the spacing: a near-zero blend
    where two segments meet in line gets no samples of its own, its neighbours' samples
    continue through it, and samples microseconds apart only amplify rounding in anything
    that differentiates them). ``SampleLimitError`` when they and the end sample add up
    to more than ``opts.max_samples``, before anything is allocated."""
    wanted = []
    for p in pieces:
        if p.duration <= MIN_SAMPLED_FRACTION * opts.dt:
            wanted.append(0.0)
            continue
        by_time = _ceil(p.duration / opts.dt)
        by_step = _ceil(opts.max_velocity * p.duration / opts.max_step_mm)
        wanted.append(max(1.0, by_time, by_step))
    total = sum(wanted) + 1.0
    if not total <= opts.max_samples:  # inf and nan too
        duration = sum(p.duration for p in pieces)
        raise SampleLimitError(
            f"trajectory: {total:,.0f} samples over the motion's {duration:.6g} s "
            f"(at most trajectory.dt_s = {opts.dt:g} s apart and "
            f"trajectory.max_step_mm = {opts.max_step_mm:g} mm at "
            f"trajectory.max_velocity_mm_s = {opts.max_velocity:g}), more than "
            f"trajectory.max_samples = {opts.max_samples:,}: raise dt_s or max_step_mm, "
            f"or max_samples (at most {MAX_SAMPLES:,})"
        )
    return [int(n) for n in wanted]


def _sample(
    space: SE3Space, pieces: tuple[Blend | Cruise, ...], path: Array, opts: TrajectoryOptions
) -> tuple[Array, Array, Array, NDArray[np.int64]]:
    ts, ps, vs, segs = [], [], [], []
    for p, n in zip(pieces, _sample_counts(pieces, opts), strict=True):
        if n == 0:
            continue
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
        pieces = retimed(pieces, k)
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
