"""The whole planning job for one problem: set up, plan, shorten, time-parameterise, check.

``prepare`` turns a problem into a world, a state space, the start (with its release
segment when the start touches), the goal and its approach pose, raising ``InputError``
for anything the user must fix. ``run`` plans from the release's free end to the
approach pose, shortens the path, adds the release and set-down segments, re-certifies
every segment, time-parameterises it and re-checks the dense poses.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from geometry import pose as P
from geometry.errors import InputError
from planner.bounds import body_length, default_bounds
from planner.goal import approach_pose, goal_pose
from planner.motion import MotionValidator
from planner.problem import Problem
from planner.rrt import PlannerOptions, PlanResult, Progress, solve
from planner.se3 import SE3Space
from planner.shortcut import ShortcutStats, path_length, shortcut
from planner.smooth import SmoothReport, smooth_trajectory
from planner.trajectory import Trajectory, rest_to_rest_duration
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
class Setup:
    """Everything resolved from a problem before planning starts."""

    problem: Problem
    world: Any
    space: SE3Space
    start: NDArray[np.float64]
    start_contact: dict[str, Any]
    release: Any | None
    plan_start: NDArray[np.float64]
    goal: NDArray[np.float64]
    approach: NDArray[np.float64] | None
    box: tuple[NDArray[np.float64], NDArray[np.float64]]
    liftoff: NDArray[np.float64] | None = None
    timings: dict[str, float] = field(default_factory=dict)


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


def static_box(
    scene: Any, moving: str, around: tuple[str, ...] | None
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """World bounding box (lo, hi) of the static bodies named ``around`` (default: all)."""
    from geometry.formats.scene_json import read_scene

    bodies = {b.name: b for b in read_scene(scene).bodies if b.name != moving}
    names = list(bodies) if around is None else list(around)
    for n in names:
        if n not in bodies:
            raise InputError(
                f"bounds.around: body {n!r} is not a static body of the scene; "
                f"bodies: {', '.join(bodies)}"
            )
    if not names:
        raise InputError("bounds: the scene has no static bodies; give bounds.lo and bounds.hi")
    pts = []
    for n in names:
        v = np.asarray(bodies[n].mesh.vertices, dtype=np.float64)
        m = bodies[n].placement
        pts.append(v @ m[:3, :3].T + m[:3, 3])
    allp = np.vstack(pts)
    return allp.min(axis=0), allp.max(axis=0)


def _fmt(p: NDArray[np.float64]) -> str:
    return "[" + ", ".join(f"{v:.6g}" for v in p) + "]"


def prepare(problem: Problem) -> Setup:
    """Load the world; resolve start, release, goal, approach and bounds (else InputError)."""
    from geometry.collision import CollisionWorld

    t0 = time.perf_counter()
    world = CollisionWorld.from_scene(problem.scene, moving=problem.moving)
    world.backend  # noqa: B018 -- build the certification backend's BVHs with the world
    box = static_box(problem.scene, problem.moving, problem.bounds.around)
    t_world = time.perf_counter() - t0
    if problem.bounds.lo is not None and problem.bounds.hi is not None:
        lo, hi = problem.bounds.lo, problem.bounds.hi
    else:
        margin = (
            problem.bounds.margin
            if problem.bounds.margin is not None
            else body_length(world.moving_mesh.vertices)
        )
        lo, hi = default_bounds(box[0], box[1], margin, world.bench_z)
    space = SE3Space(world.reference_point, world.radius, lo, hi)

    start = world.start_pose.copy() if problem.start is None else problem.start.copy()
    if not space.contains(start):
        raise InputError(
            f"start: pose {_fmt(start)} (reference point "
            f"{_fmt(space.center(start))}) is outside the bounds "
            f"{_fmt(lo)}..{_fmt(hi)}"
        )
    t1 = time.perf_counter()
    report = world.contacts(start)
    start_contact = report.to_json()
    t_contact = time.perf_counter() - t1
    t1 = time.perf_counter()
    release = None
    plan_start = start
    # per piece, before the release: a piece may sit inside an obstacle the body does not touch
    if inside := _obstacles_enclosing(world, start):
        raise InputError(f"start: pose {_fmt(start)}: {'; '.join(inside)}")
    if not world.is_free(start):
        from geometry.collision.release import (
            TARGET_CLEARANCE_MM,
            VOLUME_TOL_MM3,
            ReleaseError,
            find_release,
        )

        if report.intersection_volume_mm3 > VOLUME_TOL_MM3:
            raise InputError(
                f"start: the body penetrates {', '.join(report.colliding)} "
                f"(intersection volume {report.intersection_volume_mm3:.6g} mm^3)"
            )
        try:
            # the release ends TARGET_CLEARANCE_MM beyond the required clearance
            target = TARGET_CLEARANCE_MM + problem.planner.clearance
            release = find_release(world, start, target_clearance_mm=target)
        except ReleaseError as e:
            raise InputError(f"start: touches {', '.join(report.colliding)} and {e}") from None
        plan_start = np.asarray(release.end, dtype=np.float64)
    liftoff = None
    if release is not None and problem.liftoff_mm > 0:
        liftoff = _liftoff(world, space, release, problem.liftoff_mm, problem.planner.clearance)
        if liftoff is not None:
            plan_start = liftoff
    t_release = time.perf_counter() - t1

    t2 = time.perf_counter()
    approach = None
    if problem.goal is not None:
        goal = problem.goal.copy()
    else:
        goal = goal_pose(
            world.moving_mesh,
            world.reference_point,
            box[0],
            box[1],
            world.bench_z,
            problem.goal_spec,
            prefer=start[3:7],
        )
        approach = approach_pose(goal, problem.goal_spec.approach_height)
    for name, p in (("goal", goal), ("goal approach", approach)):
        if p is None:
            continue
        if not space.contains(p):
            raise InputError(
                f"{name}: pose {_fmt(p)} (reference point {_fmt(space.center(p))})"
                f" is outside the bounds {_fmt(lo)}..{_fmt(hi)}"
            )
        if not world.is_free(p):
            hit = world.contacts(p).colliding
            raise InputError(f"{name}: pose {_fmt(p)} is in collision with {', '.join(hit)}")
        if inside := _obstacles_enclosing(world, p):
            raise InputError(f"{name}: pose {_fmt(p)}: {'; '.join(inside)}")
    margin = problem.planner.clearance
    if margin > 0.0:
        _check_clearance(
            world,
            margin,
            "the start"
            if release is None
            else "the start's release end"
            if liftoff is None
            else "the lift-off pose",
            plan_start,
        )
        _check_clearance(world, margin, "the goal", goal)
        if approach is not None:
            _check_clearance(world, margin, "the goal approach", approach)
    if approach is not None and not world.motion_is_free(approach, goal, margin=margin).free:
        raise InputError(
            f"goal: the set-down from {_fmt(approach)} to {_fmt(goal)} collides"
            + (f" or comes closer than planner.clearance_mm = {margin:g} mm" if margin else "")
        )
    t_goal = time.perf_counter() - t2
    return Setup(
        problem,
        world,
        space,
        start,
        start_contact,
        release,
        plan_start,
        goal,
        approach,
        box,
        liftoff,
        {
            "load_world_s": t_world,
            "start_contact_s": t_contact,
            "release_s": t_release,
            "goal_s": t_goal,
        },
    )


def _check_clearance(world: Any, margin: float, what: str, pose: NDArray[np.float64]) -> None:
    """InputError naming ``planner.clearance_mm`` when ``pose`` is not farther than
    ``margin`` mm from every obstacle (no path could keep that clearance from it)."""
    d = world.obstacle_distances(pose)
    name, dist = min(d.items(), key=lambda kv: kv[1])
    if dist <= margin:
        raise InputError(
            f"planner.clearance_mm = {margin:g}: {what} is only {dist:.4g} mm from {name}; "
            f"use a clearance below {dist:.4g} mm"
        )


def _liftoff(
    world: Any, space: SE3Space, release: Any, length: float, margin: float = 0.0
) -> NDArray[np.float64] | None:
    """The release's last segment continued by up to ``length`` mm past its free end, when
    that is free and certified (halving the length until it is, down to 1/8 of it); else None.

    The release ends at a small clearance (0.5 mm); every planner edge from there is slow
    to certify and rarely free. Continuing the same motion a little gains clearance cheaply.
    """
    a = np.asarray(release.waypoints[-2], dtype=np.float64) if len(release.waypoints) > 1 else None
    b = np.asarray(release.end, dtype=np.float64)
    d = 0.0 if a is None else P.displacement_bound(a, b, world.reference_point, world.radius)
    if a is None or d <= 0.0:
        return None
    ext = length
    while ext >= length / 8.0:
        p = P.interpolate(a, b, 1.0 + ext / d, world.reference_point)
        p[3:] /= np.linalg.norm(p[3:])
        if (
            space.contains(p)
            and world.is_free(p)
            and world.motion_is_free(b, p, margin=margin).free
        ):
            return p
        ext /= 2.0
    return None


def _obstacles_enclosing(world: Any, pose: NDArray[np.float64]) -> list[str]:
    """One clause per body piece and obstacle piece sharing volume at ``pose``.

    Surface-mesh checks see no contact when a piece of the body lies wholly inside an
    obstacle (or an obstacle's piece inside the body); exact per-piece intersection
    volumes (manifold3d) catch that for the start and goal poses and name the piece.
    """
    from geometry.collision.release import VOLUME_TOL_MM3

    return [o.describe() for o in world.piece_overlaps(pose, VOLUME_TOL_MM3)]


def certify_options(clearance: float = 0.0) -> CertifyOptions:
    """The options of the planner's certified checks: the world's own discrete pre-check
    is skipped (ends only) because every motion the planner certifies has passed its
    discrete check at ``resolution`` already; ``clearance`` (mm, the planner's
    ``clearance`` option) is the certificate's margin."""
    return CertifyOptions.after_discrete(clearance)


def certify_kwargs(world: Any = None, clearance: float = 0.0) -> dict[str, Any]:
    """``certify_options(clearance)`` as keyword arguments of ``world.motion_is_free``
    (``world`` is ignored), for callers not yet moved to ``CertifyOptions``."""
    return certify_options(clearance).kwargs()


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
    the release proof (``geometry.collision.release.certify_release_motion``), otherwise by the
    standard certificate without the required clearance; RuntimeError if it fails."""
    from geometry.collision.release import certify_release_motion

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
    traj, out.smooth = smooth_trajectory(
        setup.world,
        setup.space,
        path,
        setup.problem.trajectory,
        head=out.release_segments,
        tail=1,
        margin=margin,
    )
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
