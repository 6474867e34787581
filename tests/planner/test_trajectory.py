"""Time parameterisation: blended corners without stopping, rests where required, body-point
speed, acceleration and jerk within their limits (measured independently), C^2 motion."""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh

from geometry import pose as P
from geometry.schema import MAX_LENGTH_MM
from planner.blend import SCurve, quat_exp, right_jacobian_apply
from planner.se3 import SE3Space
from planner.trajectory import (
    MAX_SAMPLES,
    SampleLimitError,
    TrajectoryOptions,
    corner_waypoints,
    rest_to_rest_duration,
    segment_duration,
    time_parameterize,
)
from render.kinematics import body_point_kinematics

FINE = TrajectoryOptions(dt=0.002, max_step_mm=MAX_LENGTH_MM)  # no spacing limit


def _bar() -> tuple[np.ndarray, SE3Space]:
    """A 300 x 40 x 20 bar (its hull vertices) and its state space."""
    mesh = trimesh.creation.box(extents=(300.0, 40.0, 20.0))
    mesh.apply_translation([150.0, 0.0, 0.0])
    ref = mesh.bounds.mean(axis=0)
    radius = float(np.linalg.norm(mesh.vertices - ref, axis=1).max())
    return np.asarray(mesh.vertices), SE3Space(ref, radius, [-2000.0] * 3, [2000.0] * 3)


def _pose(space: SE3Space, c: tuple[float, float, float], deg: float = 0.0) -> np.ndarray:
    """Pose with reference point c, turned ``deg`` degrees about z."""
    h = math.radians(deg) / 2.0
    return space.from_center(np.array(c, dtype=float), np.array([math.cos(h), 0, 0, math.sin(h)]))


def _assert_limits(tr, pts: np.ndarray, opts: TrajectoryOptions, tol: float = 1.01) -> dict:
    """Measured (divided differences of the body's vertices) within the limits."""
    kin = body_point_kinematics(tr.t, tr.poses, pts)
    got = {k: float(v[1].max()) for k, v in kin.items()}
    assert got["velocity"] <= opts.max_velocity * tol
    assert got["acceleration"] <= opts.max_acceleration * tol
    assert got["jerk"] <= opts.max_jerk * tol
    for key, lim in (("velocity", opts.max_velocity), ("acceleration", opts.max_acceleration)):
        assert tr.reached[key] <= lim * (1 + 1e-9)
    assert tr.reached["jerk"] <= opts.max_jerk * (1 + 1e-9)
    return got


def test_right_angle_corner_in_free_space_is_blended_without_stopping() -> None:
    pts, space = _bar()
    path = np.array(
        [_pose(space, (0, 0, 0)), _pose(space, (400, 0, 0)), _pose(space, (400, 400, 0))]
    )
    tr = time_parameterize(space, path, FINE)
    assert tr.rest == (0, 2) and len(tr.blends) == 1
    got = _assert_limits(tr, pts, FINE)
    assert got["velocity"] > 0.9 * FINE.max_velocity  # it does use the limits
    assert got["acceleration"] > 0.5 * FINE.max_acceleration
    # no stop: the speed stays up through the corner (away from the two ends)
    speed = np.linalg.norm(tr.velocity[:, :3], axis=1)
    inner = (tr.t > 1.5) & (tr.t < tr.duration - 1.5)
    assert speed[inner].min() > 0.3 * FINE.max_velocity
    # the corner is cut: the reference point never reaches it
    c = space.center(tr.poses)
    assert np.linalg.norm(c - [400, 0, 0], axis=1).min() > 1.0
    # and it beats stopping there
    stop = time_parameterize(space, path, FINE, rest={1})
    assert stop.rest == (0, 1, 2) and tr.duration < stop.duration - 0.3
    assert tr.duration < 0.75 * rest_to_rest_duration(space, path, FINE)


def test_a_corner_blend_keeps_within_its_allowance() -> None:
    _, space = _bar()
    path = np.array(
        [_pose(space, (0, 0, 0)), _pose(space, (300, 0, 0)), _pose(space, (300, 300, 0))]
    )
    free = time_parameterize(space, path, FINE)
    tight = time_parameterize(space, path, FINE, allow=np.array([0.0, 2.0, 0.0]))
    c = space.center(tight.poses)
    # distance of the reference point from the two segments (translation only: exact)
    off = np.minimum(np.abs(c[:, 1]), np.abs(c[:, 0] - 300.0))
    assert off.max() <= 2.0 + 1e-6
    free_off = np.minimum(
        np.abs(space.center(free.poses)[:, 1]), 300 - space.center(free.poses)[:, 0]
    )
    assert free_off.max() > 5.0 and tight.duration > free.duration


def test_two_corners_joined_by_a_short_segment_are_one_blend() -> None:
    """Turns of 45 degrees at both ends of a 7 mm segment: too short for two blends, so
    the two are taken as one (their windows overlap), fast, within every limit."""
    pts, space = _bar()
    path = np.array(
        [
            _pose(space, (0, 0, 0)),
            _pose(space, (300, 0, 0)),
            _pose(space, (305, 5, 0)),
            _pose(space, (305, 300, 0)),
        ]
    )
    tr = time_parameterize(space, path, FINE)
    assert tr.rest == (0, 3) and [b.waypoints for b in tr.blends] == [(1, 2)]
    _assert_limits(tr, pts, FINE)
    speed = np.linalg.norm(tr.velocity[:, :3], axis=1)
    inner = (tr.t > 1.5) & (tr.t < tr.duration - 1.5)
    assert speed[inner].min() > 0.5 * FINE.max_velocity
    c = space.center(tr.poses)
    assert np.linalg.norm(c - [300, 0, 0], axis=1).min() > 1.0  # both corners cut
    assert np.linalg.norm(c - [305, 5, 0], axis=1).min() > 1.0
    # C2 across the joined blend: accelerations change by at most jerk * dt per sample
    acc = np.diff(tr.velocity[:, :3], axis=0) / np.diff(tr.t)[:, None]
    assert np.linalg.norm(np.diff(acc, axis=0), axis=1).max() <= FINE.max_jerk * 3 * FINE.dt


def test_reversal_rests_there() -> None:
    pts, space = _bar()
    a, b = _pose(space, (0, 0, 0)), _pose(space, (200, 0, 0), 10.0)
    back = _pose(space, (20, 5, 0))
    tr = time_parameterize(space, np.array([a, b, back]), FINE)
    assert tr.rest == (0, 1, 2) and not tr.blends
    k = int(np.flatnonzero((tr.poses == b).all(axis=1))[0])  # the turning point, exactly
    assert np.abs(tr.velocity[k]).max() < 1e-9
    _assert_limits(tr, pts, FINE)


def test_inflections_with_rotation_keep_every_limit() -> None:
    """A zig-zag whose turns alternate in sign while the bar rotates back and forth (the
    inflections where time-optimal parameterisations have overshot their acceleration)."""
    pts, space = _bar()
    path = np.array(
        [_pose(space, (60.0 * i, 40.0 * (-1) ** i, 0.0), 25.0 * (-1) ** i) for i in range(7)]
    )
    opts = TrajectoryOptions(max_velocity=120.0, max_acceleration=150.0, max_jerk=600.0, dt=0.002)
    tr = time_parameterize(space, path, opts)
    assert tr.rest == (0, 6) and len(tr.blends) == 5
    _assert_limits(tr, pts, opts)


def test_motion_is_c2_and_velocity_columns_are_the_derivative() -> None:
    _, space = _bar()
    path = np.array(
        [
            _pose(space, (0, 0, 0)),
            _pose(space, (200, 50, 20), 30.0),
            _pose(space, (250, 250, 0), -20.0),
        ]
    )
    tr = time_parameterize(space, path, FINE)
    c = space.center(tr.poses)
    v_fd = np.diff(c, axis=0) / np.diff(tr.t)[:, None]
    v_mid = 0.5 * (tr.velocity[1:, :3] + tr.velocity[:-1, :3])
    np.testing.assert_allclose(v_fd, v_mid, atol=0.05)
    # angular velocity: q(t + dt) = exp(w dt) q(t) in the world frame
    dq = P.quat_multiply(tr.poses[1:, 3:], P.quat_conjugate(tr.poses[:-1, 3:]))
    dq *= np.sign(dq[:, :1])
    w_fd = 2.0 * dq[:, 1:] / np.diff(tr.t)[:, None]
    np.testing.assert_allclose(w_fd, 0.5 * (tr.velocity[1:, 3:] + tr.velocity[:-1, 3:]), atol=2e-4)
    # acceleration continuous: consecutive accelerations differ by at most jerk * dt
    acc = np.diff(tr.velocity[:, :3], axis=0) / np.diff(tr.t)[:, None]
    jumps = np.linalg.norm(np.diff(acc, axis=0), axis=1)
    assert jumps.max() <= FINE.max_jerk * 3 * FINE.dt


def test_protected_segments_keep_their_geometry_and_rest_at_their_ends() -> None:
    _, space = _bar()
    path = np.array(
        [
            _pose(space, (0, 0, 0)),
            _pose(space, (0, 0, 8)),
            _pose(space, (150, 30, 40), 20.0),
            _pose(space, (300, 0, 60), 40.0),
            _pose(space, (300, 0, 0), 40.0),
        ]
    )
    tr = time_parameterize(space, path, FINE, head=1, tail=1)
    assert tr.rest == (0, 1, 3, 4) and len(tr.blends) == 1
    for seg in (0, 3):
        a, b = path[seg], path[seg + 1]
        pts = tr.poses[tr.segment == seg]
        ca, cb = space.center(a), space.center(b)
        s = (space.center(pts) - ca) @ (cb - ca) / ((cb - ca) @ (cb - ca))
        assert s.min() >= -1e-12 and s.max() <= 1.0 + 1e-12
        np.testing.assert_allclose(pts, space.interpolate(a, b, s), atol=1e-9)
    for k in tr.rest:
        assert (tr.poses == path[k]).all(axis=1).any()


def test_two_protected_segments_in_line_pass_without_a_stop_or_crowded_samples() -> None:
    """A short release and its lift-off continuation, in line, both protected (the SM-465's
    head): no stop where they meet, samples never microseconds apart (a near-zero blend
    there once gave divided-difference accelerations of 7,400 mm/s^2), limits held."""
    pts, space = _bar()
    path = np.array(
        [
            _pose(space, (0, 0, 0)),
            _pose(space, (0.54, 0, 0.5)),
            _pose(space, (2.7, 0, 2.5)),
            _pose(space, (150, 200, 100), 30.0),
            _pose(space, (300, 0, 0), 40.0),
        ]
    )
    opts = TrajectoryOptions()
    tr = time_parameterize(space, path, opts, head=2, tail=1)
    assert 1 not in tr.rest and {0, 2} <= set(tr.rest)
    assert np.diff(tr.t).min() > 1e-3 * opts.dt
    _assert_limits(tr, pts, opts)


def test_deterministic_and_endpoints_exact() -> None:
    _, space = _bar()
    rng = np.random.default_rng(11)
    path = space.sample_uniform(rng, 5) * np.array([0.2, 0.2, 0.2, 1, 1, 1, 1])
    path[:, 3:] /= np.linalg.norm(path[:, 3:], axis=1, keepdims=True)
    a = time_parameterize(space, path)
    b = time_parameterize(space, path)
    for x, y in ((a.t, b.t), (a.poses, b.poses), (a.velocity, b.velocity)):
        np.testing.assert_array_equal(x, y)
    np.testing.assert_array_equal(a.poses[0], path[0])
    np.testing.assert_array_equal(a.poses[-1], path[-1])
    assert a.t[0] == 0.0 and np.all(np.diff(a.t) > 0)
    assert np.all(np.diff(a.t) <= TrajectoryOptions().dt + 1e-12)


@pytest.mark.parametrize("name", ["max_velocity", "max_acceleration", "max_jerk", "dt"])
@pytest.mark.parametrize("value", [0.0, -1.0, math.inf, math.nan])
def test_bad_limits_are_refused_naming_the_option(name: str, value: float) -> None:
    with pytest.raises(ValueError, match=name):
        TrajectoryOptions(**{name: value})


@pytest.mark.parametrize("name", ["max_velocity", "max_acceleration", "max_jerk"])
def test_rates_below_a_micrometre_per_second_are_refused(name: str) -> None:
    """A rate of 1e-300 made the motion last ~1e300 s (samples beyond any int)."""
    with pytest.raises(ValueError, match=name):
        TrajectoryOptions(**{name: 1e-300})
    assert getattr(TrajectoryOptions(**{name: 1e-3}), name) == 1e-3


def test_too_many_samples_is_an_error_naming_the_limits_before_sampling() -> None:
    """max_velocity_mm_s 1e9 over max_step_mm 5 asks for 2e8 samples a second; the count
    is refused before any array is made (the fuzz case allocated 25-28 million samples)."""
    _, space = _bar()
    path = np.array([_pose(space, (0, 0, 0)), _pose(space, (200, 0, 0))])
    fast = TrajectoryOptions(max_velocity=1e9)
    with pytest.raises(SampleLimitError) as e:
        time_parameterize(space, path, fast)
    msg = str(e.value)
    assert msg.startswith("trajectory: ") and "\n" not in msg
    for word in ("trajectory.max_samples = 100,000", "dt_s", "max_step_mm = 5", "1e+09"):
        assert word in msg, msg
    assert f"{MAX_SAMPLES:,}" in msg
    # a count within the raised limit: sampled, exactly the count the error gives
    slower = TrajectoryOptions(max_velocity=3e5, max_samples=100_000)
    with pytest.raises(SampleLimitError) as e:
        time_parameterize(space, path, slower)
    count = int(str(e.value).split()[1].replace(",", ""))
    assert 100_000 < count <= MAX_SAMPLES
    tr = time_parameterize(space, path, TrajectoryOptions(max_velocity=3e5, max_samples=count))
    assert len(tr.t) == count
    with pytest.raises(SampleLimitError, match="max_samples = 1,000"):
        time_parameterize(space, path, TrajectoryOptions(max_samples=1_000, dt=1e-4))


@pytest.mark.parametrize("value", [1, MAX_SAMPLES + 1, 2.5, True])
def test_sample_limit_range(value: object) -> None:
    with pytest.raises(ValueError, match="max_samples"):
        TrajectoryOptions(max_samples=value)  # type: ignore[arg-type]


def test_rest_to_rest_reference_kept() -> None:
    _, space = _bar()
    a = _pose(space, (0, 0, 0))
    assert segment_duration(space, a, a, TrajectoryOptions()) == 0.0
    b = _pose(space, (100, 0, 0))
    # 100 mm at 100 mm/s: the quintic needs 1.875 s, the acceleration sqrt(5.7735 / 2) s
    assert segment_duration(space, a, b, TrajectoryOptions()) == pytest.approx(1.875)


def test_s_curve_and_chart_helpers() -> None:
    prof = SCurve.fastest(100.0, 200.0, 1000.0)
    assert prof.tj == pytest.approx(0.2) and prof.ta == pytest.approx(0.3)
    u = np.linspace(-0.1, prof.duration + 0.1, 20001)
    sigma, g, d1 = prof.evaluate(u)
    assert sigma[0] == 0.0 and sigma[-1] == 1.0 and 100.0 * d1.max() == pytest.approx(200.0)
    np.testing.assert_allclose(np.gradient(g, u), sigma, atol=1e-3)
    assert prof.half_integral == pytest.approx(float(prof.evaluate(np.array([0.35]))[1][0]))
    rng = np.random.default_rng(0)
    phi, v = rng.normal(size=(4, 3)), rng.normal(size=(4, 3))
    dq = P.quat_multiply(P.quat_conjugate(quat_exp(phi)), quat_exp(phi + 1e-7 * v))
    np.testing.assert_allclose(2e7 * dq[:, 1:], right_jacobian_apply(phi, v), atol=1e-5)


def test_corner_waypoints_are_the_ones_that_may_blend() -> None:
    """Rests (ends, protected ends, reversals) and in-line waypoints get no tube."""
    _, space = _bar()
    path = np.array(
        [
            _pose(space, (0, 0, 0)),
            _pose(space, (0.54, 0, 0.5)),  # in line with the next: the release's end
            _pose(space, (2.7, 0, 2.5)),  # end of the protected head: a rest
            _pose(space, (150, 200, 100), 30.0),  # a corner
            _pose(space, (300, 0, 100), 40.0),  # the path turns back here: a rest
            _pose(space, (150, 200, 100), 30.0),  # a corner
            _pose(space, (300, 0, 0), 40.0),
        ]
    )
    assert corner_waypoints(space, path, head=2) == [3, 5]
    assert corner_waypoints(space, path, head=2, tail=1) == [3]  # 5 begins the set-down
    assert corner_waypoints(space, path) == [2, 3, 5]  # 1 is in line
    tr = time_parameterize(space, path, FINE, head=2)
    assert {b.waypoint for b in tr.blends} == {3, 5} and tr.rest == (0, 2, 4, 6)


def test_blend_pose_at_one_time_is_poses_bit_for_bit() -> None:
    """The certificates' one-pose evaluation gives the poses of the array evaluation."""
    _, space = _bar()
    path = np.array(
        [_pose(space, (0, 0, 0)), _pose(space, (400, 0, 0), 30.0), _pose(space, (400, 300, 50))]
    )
    (blend,) = time_parameterize(space, path, FINE).blends
    for t in blend.t0 + blend.duration * np.linspace(-0.1, 1.1, 25):
        np.testing.assert_array_equal(blend.pose_at(space, float(t)), blend.poses(space, [t])[0])


def test_a_repeated_waypoint_is_dropped_whatever_the_orientation() -> None:
    """An exact repeat measures up to a few um through the metric's arccos; it must still
    count as no motion (it made a zero-length segment and 0/0 in the speed plan)."""
    import warnings

    _, space = _bar()
    rng = np.random.default_rng(3)
    for _ in range(40):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        a, b = (space.from_center(np.array(c), q) for c in ([0.0, 0, 0], [100.0, 50, 0]))
        c = _pose(space, (100.0, 200.0, 0.0))
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # no 0/0 anywhere
            tr = time_parameterize(space, np.array([a, b, b.copy(), c]))
            ref = time_parameterize(space, np.array([a, b, c]))
        np.testing.assert_array_equal(tr.t, ref.t)
        np.testing.assert_array_equal(tr.poses, ref.poses)
