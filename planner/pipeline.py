"""The whole planning job for one problem: set up, plan, shorten, time-parameterise, check.

``prepare`` (``planner.setup``) turns a problem into a world, a state space, the start
(with its release segment when the start touches), the goal and its approach pose,
raising ``InputError`` for anything the user must fix. ``run`` plans from the release's
free end (or its lift-off) to the approach pose, shortens the path, adds the release and
set-down segments, re-certifies every segment, time-parameterises it and re-checks the
dense poses. Certified checks get their options as ``planner.validity.CertifyOptions``.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from geometry import pose as P
from planner.motion import MotionValidator
from planner.problem import locate_error
from planner.rrt import PlannerOptions, PlanResult, Progress, solve
from planner.se3 import SE3Space
from planner.setup import Setup, prepare, static_box
from planner.shortcut import ShortcutStats, path_length, shortcut
from planner.smooth import SmoothReport, smooth_trajectory
from planner.trajectory import SampleLimitError, Trajectory, rest_to_rest_duration
from planner.validity import CertifyOptions

__all__ = [
    "Setup",
    "Outcome",
    "prepare",
    "run",
    "plan_only",
    "post_process",
    "static_box",
    "certify_options",
]


@dataclass
class Outcome:
    """A run's results; ``path`` etc. are None when no certified path was found."""

    result: PlanResult
    raw_path: NDArray[np.float64] | None = None
    path: NDArray[np.float64] | None = None
    trajectory: Trajectory | None = None
    shortcut_stats: ShortcutStats | None = None
    min_clearance_mm: float | None = None
    timings: dict[str, float] = field(default_factory=dict)
    dense_certified: int = 0
    smooth: SmoothReport | None = None
    #: smallest certified clearance along the executed motion (the path's segments after
    #: the release, which the motion follows except where it blends, and the blends)
    motion_min_clearance_mm: float | None = None
    release_segments: int = 0
    rest_to_rest_s: float | None = None
    #: index of the trajectory sample where the touching release segment ends (0: none)
    release_samples: int = 0
    #: the margin (mm) the corner blends were certified with (``smooth_trajectory``'s)
    smooth_margin_mm: float | None = None


def certify_options(clearance: float = 0.0) -> CertifyOptions:
    """The options of the planner's certified checks: the world's own discrete pre-check
    is skipped (ends only) because every motion the planner certifies has passed its
    discrete check at ``resolution`` already; ``clearance`` (mm, the planner's
    ``clearance`` option) is the certificate's margin."""
    return CertifyOptions.after_discrete(clearance)


def full_path(
    setup: Setup, middle: NDArray[np.float64], with_goal: bool = True
) -> NDArray[np.float64]:
    """Start, [the release's intermediate waypoint, release end, ] planned middle (from the
    release end or the lift-off pose to the approach pose), goal: the output path.
    ``with_goal=False`` when ``middle`` already ends at the goal (the shortened path, whose
    set-down may be cut short)."""
    parts = []
    if setup.release is not None:
        parts.append(np.asarray(setup.release.waypoints[:-1], dtype=np.float64))
        if setup.liftoff is not None:
            parts.append(np.asarray(setup.release.end, dtype=np.float64)[None, :])
    parts.append(middle)
    if setup.approach is not None and with_goal:
        parts.append(setup.goal[None, :])
    return np.vstack(parts)


def plan_only(
    setup: Setup,
    opts: PlannerOptions | None = None,
    progress: Callable[[Progress], None] | None = None,
) -> PlanResult:
    """Run the planner from the release end to the approach pose (or the goal)."""
    opts = setup.problem.planner if opts is None else opts
    target = setup.approach if setup.approach is not None else setup.goal
    return solve(
        setup.world,
        setup.space,
        setup.plan_start,
        target,
        opts,
        progress,
        certify=certify_options(opts.clearance),
    )


def run(setup: Setup, progress: Callable[[Progress], None] | None = None) -> Outcome:
    """Plan, shorten, re-certify and time-parameterise; ``Outcome.path`` None if unsolved."""
    t0 = time.perf_counter()
    return post_process(setup, plan_only(setup, progress=progress), t0)


def post_process(
    setup: Setup, res: PlanResult, t0: float | None = None, seed: int | None = None
) -> Outcome:
    """Shortcut (seeded by ``seed``, default the problem's), add release and set-down,
    re-certify every segment, time-parameterise and re-check the dense poses."""
    opts = setup.problem.planner
    seed = opts.seed if seed is None else seed
    t0 = time.perf_counter() if t0 is None else t0
    out = Outcome(result=res)
    out.timings["planning_s"] = res.elapsed_s
    if not res.solved or res.path is None:
        return out
    out.raw_path = full_path(setup, res.path)

    t1 = time.perf_counter()
    mv = MotionValidator(setup.world, setup.space, opts.resolution, certify_options(opts.clearance))
    rng = np.random.default_rng([seed, 1])
    # The set-down joins the shortcut domain: the planner's target is the approach pose in
    # open air, but the shortened path may come down to the goal on a diagonal.
    to_shorten = res.path if setup.approach is None else np.vstack([res.path, setup.goal[None]])
    middle, out.shortcut_stats = shortcut(to_shorten, setup.space, mv, rng, setup.problem.shortcut)
    out.timings["shortcut_s"] = time.perf_counter() - t1
    path = full_path(setup, middle, with_goal=False)

    # Re-certify every segment of the final path: the release's first segment by its proof
    # (it leaves the touching start), its other segments without the required clearance
    # (they start closer than that), everything after it with the clearance.
    t2 = time.perf_counter()
    check = MotionValidator(
        setup.world, setup.space, opts.resolution, CertifyOptions(margin=opts.clearance)
    )
    first = 0 if setup.release is None else len(setup.release.waypoints) - 1
    seg_clear = []
    for i in range(len(path) - 1):
        if i < first:
            _recertify_release(setup, path[i], path[i + 1], i, f"final path segment {i}")
            continue
        r = check.certify(path[i], path[i + 1])
        if not r.free:
            raise RuntimeError(
                f"internal error: final path segment {i} failed re-certification "
                f"at s={r.s_collision}"
            )
        seg_clear.append(float(r.min_clearance))
    out.min_clearance_mm = float(check.min_clearance)
    out.release_segments = release_segment_count(setup)
    out.timings["certify_final_s"] = time.perf_counter() - t2
    traj = _trajectory(setup, path, first, out, seg_clear)
    out.path = path
    out.trajectory = traj
    out.timings["post_s"] = time.perf_counter() - t1
    out.timings["total_run_s"] = time.perf_counter() - t0
    return out


def _recertify_release(
    setup: Setup, a: NDArray[np.float64], b: NDArray[np.float64], segment: int, what: str
) -> None:
    """Re-check a (sub-)motion of release segment ``segment``: from the touching start by
    the release proof (``geometry.collision.certify_release_motion``), otherwise by the
    standard certificate without the required clearance; RuntimeError if it fails."""
    from geometry.collision import certify_release_motion

    rel = setup.release
    if np.array_equal(a, rel.start):
        ok = certify_release_motion(setup.world, a, b, rel.contact_travel_mm)["ok"]
    else:
        ok = setup.world.motion_is_free(a, b).free
    if not ok:
        raise RuntimeError(
            f"internal error: {what} (release segment {segment}) failed re-certification"
        )


def release_segment_count(setup: Setup) -> int:
    """How many leading segments of the output path belong to the release out of the start:
    the release itself and its lift-off continuation (0 without a release)."""
    if setup.release is None:
        return 0
    return len(setup.release.waypoints) - 1 + (setup.liftoff is not None)


def _trajectory(
    setup: Setup, path: NDArray[np.float64], first: int, out: Outcome, seg_clear: list[float]
) -> Trajectory:
    """Smooth (the release segments and the last one kept exactly), certify the blends,
    then re-certify the dense trajectory pair by pair: every motion between consecutive
    samples gets the certified check (a second proof, over the standard interpolation),
    those on the first ``first`` (release) segments as in the final re-check."""
    opts = setup.problem.planner
    t3 = time.perf_counter()
    margin = max(opts.clearance, out.min_clearance_mm or 0.0)
    out.smooth_margin_mm = margin
    try:
        traj, out.smooth = smooth_trajectory(
            setup.world,
            setup.space,
            path,
            setup.problem.trajectory,
            head=out.release_segments,
            tail=1,
            margin=margin,
        )
    except SampleLimitError as e:  # the file's [trajectory] limits, or the command line's
        raise SampleLimitError(locate_error(setup.problem, str(e))) from None
    out.timings["trajectory_s"] = time.perf_counter() - t3
    out.rest_to_rest_s = rest_to_rest_duration(setup.space, path, setup.problem.trajectory)
    out.motion_min_clearance_mm = min([*seg_clear, out.smooth.min_clearance], default=None)
    t4 = time.perf_counter()
    dense = traj.poses
    kw = certify_options(opts.clearance).kwargs()
    on_release = (traj.segment >= 0) & (traj.segment < first)
    out.release_samples = int(np.argmin(on_release)) if first else 0
    for i in range(len(dense) - 1):
        if on_release[i]:
            what = f"trajectory samples {i}-{i + 1}"
            _recertify_release(setup, dense[i], dense[i + 1], int(traj.segment[i]), what)
        elif not setup.world.motion_is_free(dense[i], dense[i + 1], **kw).free:
            raise RuntimeError(
                f"internal error: trajectory samples {i}-{i + 1} failed re-certification"
            )
        out.dense_certified += 1
    missing = [k for k in traj.rest if not (dense == path[k]).all(axis=1).any()]
    if missing or not np.array_equal(dense[0], path[0]) or not np.array_equal(dense[-1], path[-1]):
        raise RuntimeError(f"internal error: rest waypoints {missing} missing from the trajectory")
    out.timings["trajectory_recertify_s"] = time.perf_counter() - t4
    return traj


def lengths(space: SE3Space, path: NDArray[np.float64]) -> dict[str, float]:
    """Translation of the reference point (mm), rotation (degrees) and metric length (mm)."""
    c = space.center(path)
    trans = float(np.sum(np.linalg.norm(np.diff(c, axis=0), axis=1)))
    rot = float(sum(P.quat_angle(path[i, 3:], path[i + 1, 3:]) for i in range(len(path) - 1)))
    return {
        "translation_mm": trans,
        "rotation_deg": float(np.degrees(rot)),
        "metric_mm": path_length(space, path),
        "waypoints": int(len(path)),
    }
