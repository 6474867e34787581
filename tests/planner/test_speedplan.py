"""The speed plan over the whole range the options admit (``planner.trajectory.RATE``,
1e-3 to 1e9 per limit, chosen independently): every segment is travelled, every piece is
finite, the motion runs from the first waypoint to the last without a jump, takes a
sensible time, and the body-point bounds it reaches stay within the limits (hypothesis,
derandomised)."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import example, given, settings
from hypothesis import strategies as st

from geometry.pose import make_pose, quat_angle
from planner.se3 import SE3Space
from planner.trajectory import RATE, TrajectoryOptions, body_kinematics, plan_motion
from tests.geometry.strategies import poses

#: log10 of a limit: the options' whole range, its ends often
exponents = st.one_of(
    st.sampled_from([math.log10(RATE.lo), math.log10(RATE.hi)]),
    st.floats(math.log10(RATE.lo), math.log10(RATE.hi)),
)
spaces = st.builds(
    lambda r: SE3Space([0.0, 0.0, 0.0], r, [-1e3] * 3, [1e3] * 3), st.floats(1.0, 300.0)
)


def _apart(a: np.ndarray, b: np.ndarray) -> bool:
    """Poses 1 um or 1 urad apart or more (closer ones are repeats: ``_dedupe``)."""
    return bool(np.linalg.norm(b[:3] - a[:3]) > 1e-3 or quat_angle(a[3:], b[3:]) > 1e-6)


paths = (
    st.lists(poses, min_size=2, max_size=5)
    .map(np.array)
    .filter(lambda p: all(_apart(p[i], p[i + 1]) for i in range(len(p) - 1)))
)


def _bounds(space: SE3Space, pieces: list, h: float) -> tuple[float, float, float]:
    """Largest body-point speed, acceleration and jerk bounds on a grid of every piece
    (central differences of the exact velocities, step h s: each bounded by the largest
    derivative over its interval)."""
    best = [0.0, 0.0, 0.0]
    for p in pieces:
        if p.duration <= 0.0:
            continue
        t = p.t0 + p.duration * np.linspace(0.0, 1.0, 65)
        _, v = p.evaluate(space, np.concatenate([t, t - h, t + h]))
        for i, b in enumerate(body_kinematics(space.radius, *np.split(v, 3), h)):
            best[i] = max(best[i], float(b.max()))
    return best[0], best[1], best[2]


@settings(max_examples=40)
@given(spaces, paths, exponents, exponents, exponents)
@example(  # the plan that had no pieces at all: 1e9 mm/s with 1e-1 mm/s^2 and mm/s^3
    SE3Space([0.0, 0.0, 0.0], 150.0, [-1e3] * 3, [1e3] * 3),
    np.array([make_pose([0, 0, 0], [1, 0, 0, 0]), make_pose([400, 0, 0], [0.9, 0, 0, 0.3])]),
    9.0,
    -1.0,
    -1.0,
)
@example(  # 1e9 mm/s^2 beside 1e-3 mm/s^3: the turn crawled at 1e-11 mm/s for 86,000 years
    SE3Space([0.0, 0.0, 0.0], 5.0, [-1e3] * 3, [1e3] * 3),
    np.array(
        [
            make_pose([0, 0, 23], [0.5, 0, 0, -0.25]),
            make_pose([0, 0, 0], [1, 0, 0, 0]),
            make_pose([0, 0, 76], [0, 0, 0, 1]),
        ]
    ),
    -3.0,
    9.0,
    -3.0,
)
def test_any_admitted_limits_travel_every_segment_within_the_limits(
    space: SE3Space, path: np.ndarray, ev: float, ea: float, ej: float
) -> None:
    """Limits 1e12 apart once left the speed of a segment at 0 (its 24 halvings of
    [0, max_velocity] never came down to the ~1 mm/s the acceleration allows): the motion
    had no pieces and trajectory.csv jumped from the start to the goal."""
    opts = TrajectoryOptions(max_velocity=10**ev, max_acceleration=10**ea, max_jerk=10**ej)
    motion = plan_motion(space, path, opts)
    pieces = list(motion.pieces)
    assert pieces
    durations = np.array([p.duration for p in pieces])
    assert np.all(np.isfinite(durations)) and np.all(durations >= 0.0) and durations.sum() > 0.0
    # and not absurdly slow: within 100 times each segment's time at the limits alone
    # (measured: at most 18 over 3,000 cases; the crawl was 290,000 times)
    lengths = [space.distance(path[i], path[i + 1]) for i in range(len(path) - 1)]
    v, a, j = opts.max_velocity, opts.max_acceleration, opts.max_jerk
    alone = sum(b / v + 2.0 * math.sqrt(b / a) + 2.0 * math.cbrt(b / j) for b in lengths)
    assert durations.sum() <= 100.0 * alone
    # one motion from the first waypoint to the last: each piece starts where the one
    # before ended (so no segment is skipped) and at the time it ended
    ends = []
    for p in pieces:
        q, _ = p.evaluate(space, np.array([p.t0, p.t0 + p.duration]))
        assert np.all(np.isfinite(q))
        ends.append(q)
    scale = 1e-6 * (1.0 + float(np.abs(path[:, :3]).max())) + 2e-7 * space.radius
    assert space.distance(ends[0][0], path[0]) <= scale
    assert space.distance(ends[-1][1], path[-1]) <= scale
    for i in range(len(pieces) - 1):
        p, q, a, b = pieces[i], pieces[i + 1], ends[i], ends[i + 1]
        assert math.isclose(q.t0, p.t0 + p.duration, rel_tol=1e-9, abs_tol=1e-12)
        assert space.distance(a[1], b[0]) <= scale
    speed, acc, jerk = _bounds(space, pieces, 2e-4)
    assert speed <= opts.max_velocity * 1.01
    assert acc <= opts.max_acceleration * 1.05
    assert jerk <= opts.max_jerk * 1.05


@settings(max_examples=300)
@given(
    st.floats(0.1, 1e3),
    st.floats(0.0, 1e3),
    st.floats(0.0, 1e3),
    exponents,
    exponents,
    exponents,
    st.floats(0.0, 1e4),
)
@example(10.0, 10.0, 10.0, 0.0, 0.0, 0.0, 1.0)  # the rotation alone is over both limits
@example(1.0, 5.960464477539063e-08, 1.0, -3.0, 9.0, -3.0, 1.1125369292536007e-308)  # rounding
def test_the_budget_never_gives_more_than_the_limits(
    radius: float, w: float, rho: float, ev: float, ea: float, ej: float, size: float
) -> None:
    """``_budget``'s acceleration and jerk stay within the limits whatever the rotation
    takes: a rotation over the acceleration limit made acc negative, and its jerk share
    -3 w rho acc then added to the jerk (a jerk limit of 1 mm/s^3 came back as 289,701)."""
    from planner.speedplan import Limits, _budget

    lim = Limits(10**ev, 10**ea, 10**ej)
    acc, jerk, ok = _budget(radius, w, rho, lim, size)
    # within rounding: the jerk-limited peak's root gives j0 (1 + 2e-16) at worst
    assert 0.0 < acc <= lim.a and 0.0 < jerk <= lim.j * (1 + 1e-12)
    if ok:  # the rotation's share and the change's fit in the limits together
        assert acc + radius * w * w <= lim.a * (1 + 1e-9)
        assert jerk + radius * w**3 <= lim.j * (1 + 1e-9)
