"""From a problem to everything planning needs: world, state space, start, release, goal.

``prepare`` runs small named steps, each raising ``InputError`` for anything the user must
fix: ``load_world`` (the collision world of the scene source with its ``[world]``
options, the static bodies' box and the reference-point bounds:
``planner.world_setup``), ``scaled_defaults`` (the planner's lengths not given, derived
from the body radius and the workspace: ``planner.scale_defaults``), ``resolve_start``
(the start, its contact report, the release out of a touching start and its lift-off),
``resolve_goal`` (the goal and its approach pose, each checked free and in bounds) and
``check_clearance`` (the required clearance where the path must begin and end, and the
set-down).

The world is used through ``planner.validity.SceneWorld``; it is built by
``planner.world_setup`` (the only place naming the concrete ``CollisionWorld``), and the
release comes from the public ``geometry.collision`` namespace.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from geometry import pose as P
from geometry.errors import InputError
from planner.goal import approach_height, approach_pose, goal_pose
from planner.problem import Problem, locate_error
from planner.scale_defaults import Scale, ScaledDefaults, derive
from planner.se3 import SE3Space
from planner.validity import SceneWorld
from planner.world_setup import BuiltWorld, build_world, static_box_of

__all__ = [
    "Setup",
    "StartResolution",
    "prepare",
    "load_world",
    "state_space",
    "scaled_defaults",
    "resolve_start",
    "resolve_goal",
    "check_clearance",
    "static_box",
]

Array = NDArray[np.float64]
Box = tuple[Array, Array]


@dataclass
class Setup:
    """Everything resolved from a problem before planning starts."""

    problem: Problem
    world: SceneWorld
    space: SE3Space
    start: Array
    start_contact: dict[str, Any]
    #: the release out of a touching start (``geometry.collision.ReleaseSegment``) or None
    release: Any | None
    plan_start: Array
    goal: Array
    approach: Array | None
    box: Box
    liftoff: Array | None = None
    timings: dict[str, float] = field(default_factory=dict)
    #: plan.json's ``world`` (options, the scene source, open surfaces, what was checked)
    world_record: dict[str, Any] = field(default_factory=dict)
    #: plan.json's ``scale_defaults`` (planner.scale_defaults: each length, given or derived)
    scale_record: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class StartResolution:
    """The start as planning sees it: the pose, its contact report, the release (None for
    a free start), the lift-off pose (None without one) and where planning begins."""

    start: Array
    contact: dict[str, Any]
    release: Any | None
    liftoff: Array | None
    plan_start: Array
    contact_s: float
    release_s: float


def _fmt(p: Array) -> str:
    """A pose or point for a message, to 10 significant digits: a start 1e-6 mm into an
    obstacle read "pose [-20, ...]" for -19.999999 at 6."""
    return "[" + ", ".join(f"{v:.10g}" for v in p) + "]"


def static_box(scene: Any, moving: str, around: tuple[str, ...] | None) -> Box:
    """World bounding box (lo, hi) of the static bodies named ``around`` (default: all)
    of the scene source ``scene`` (``geometry.scene_sources``)."""
    from geometry.scene_sources import read_scene_source

    return static_box_of(read_scene_source(scene), moving, around)


def load_world(problem: Problem) -> BuiltWorld:
    """The collision world of the problem's scene source and moving body (its
    certification backend built with it), the static bodies' box and the bounds."""
    built = build_world(problem)
    built.world.backend  # noqa: B018 -- build the certification backend's BVHs with the world
    return built


def state_space(built: BuiltWorld) -> SE3Space:
    """The SE(3) space of the world's moving body over the reference-point bounds."""
    world = built.world
    return SE3Space(world.reference_point, world.radius, built.lo, built.hi)


def scaled_defaults(problem: Problem, space: SE3Space) -> tuple[Problem, ScaledDefaults]:
    """The problem with the planner's lengths it does not give derived from the body radius
    and the workspace (``planner.scale_defaults``), and the derivation (its release
    lengths and plan.json's record)."""
    scale = Scale.of(space.radius, space.lo, space.hi)
    scaled = derive(problem.planner, problem.planner_given, scale, dict(problem.release_given))
    return replace(problem, planner=scaled.planner), scaled


def _in_bounds(space: SE3Space, name: str, pose: Array) -> None:
    """InputError when the reference point of ``pose`` is outside the bounds."""
    if not space.contains(pose):
        raise InputError(
            f"{name}: pose {_fmt(pose)} (reference point {_fmt(space.center(pose))})"
            f" is outside the bounds {_fmt(space.lo)}..{_fmt(space.hi)}"
        )


def _enclosed(world: SceneWorld, name: str, pose: Array) -> None:
    """InputError naming each body piece and obstacle piece sharing volume at ``pose``.

    Surface-mesh checks see no contact when a piece of the body lies wholly inside an
    obstacle (or an obstacle's piece inside the body); exact per-piece intersection
    volumes (manifold3d) catch that for the start and goal poses and name the piece.
    """
    from geometry.collision import VOLUME_TOL_MM3

    if inside := [o.describe() for o in world.piece_overlaps(pose, VOLUME_TOL_MM3)]:
        raise InputError(f"{name}: pose {_fmt(pose)}: {'; '.join(inside)}")


def _release(
    world: SceneWorld, start: Array, report: Any, clearance: float, scaled: ScaledDefaults
) -> Any:
    """The release out of a touching ``start`` (contact ``report``) to the (scale-aware)
    release clearance beyond ``clearance``, within the release travel; InputError when
    the start penetrates, cannot be decided, or no release exists."""
    from geometry.collision import ReleaseError, find_release
    from planner.world_checks import check_start_contact

    check_start_contact(world, report)  # penetrating, or not decidable: InputError
    try:
        return find_release(
            world,
            start,
            target_clearance_mm=scaled.release_clearance + clearance,
            max_travel_mm=scaled.release_travel,
        )
    except ReleaseError as e:
        raise InputError(f"start: touches {', '.join(report.colliding)} and {e}") from None


def _liftoff(
    world: SceneWorld, space: SE3Space, release: Any, length: float, margin: float = 0.0
) -> Array | None:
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


def resolve_start(
    problem: Problem, world: SceneWorld, space: SE3Space, scaled: ScaledDefaults
) -> StartResolution:
    """The start (the problem's, else the body's placement in the scene) checked in bounds
    and not inside an obstacle; when it touches, the release out of it (``scaled``: its
    clearance and travel) and its lift-off (``start.liftoff_mm``); planning begins at the
    last of these."""
    start = world.start_pose.copy() if problem.start is None else problem.start.copy()
    _in_bounds(space, "start", start)
    t0 = time.perf_counter()
    report = world.contacts(start)
    contact = report.to_json()
    t1 = time.perf_counter()
    # per piece, before the release: a piece may sit inside an obstacle the body does not touch
    _enclosed(world, "start", start)
    release = liftoff = None
    plan_start = start
    clearance = problem.planner.clearance
    if not world.is_free(start):
        release = _release(world, start, report, clearance, scaled)
        plan_start = np.asarray(release.end, dtype=np.float64)
        if problem.liftoff_mm > 0:
            liftoff = _liftoff(world, space, release, problem.liftoff_mm, clearance)
            if liftoff is not None:
                plan_start = liftoff
    t2 = time.perf_counter()
    return StartResolution(start, contact, release, liftoff, plan_start, t1 - t0, t2 - t1)


def resolve_goal(
    problem: Problem, world: SceneWorld, space: SE3Space, box: Box, start: Array
) -> tuple[Array, Array | None]:
    """The goal and its approach pose: the problem's explicit goal (no approach), else at
    rest on the bench per ``[goal]`` (orientation nearest ``start``'s) with the approach
    above it; each in bounds, free and not inside an obstacle."""
    approach = None
    if problem.goal is not None:
        goal = problem.goal.copy()
    else:
        if not world.workbench:
            raise InputError(
                "goal: the default goal rests the body on the workbench, and this world has "
                "none ([world] workbench = false); give goal.pose or goal.position"
            )
        spec = problem.goal_spec
        goal = goal_pose(
            world.moving_mesh,
            world.reference_point,
            box[0],
            box[1],
            world.bench_z,
            spec,
            prefer=start[3:7],
        )
        height = approach_height(spec, float(space.center(goal)[2]), float(space.hi[2]))
        approach = approach_pose(goal, height) if height > 0.0 else None
    for name, p in (("goal", goal), ("goal approach", approach)):
        if p is None:
            continue
        _in_bounds(space, name, p)
        if not world.is_free(p):
            hit = world.contacts(p).colliding
            raise InputError(f"{name}: pose {_fmt(p)} is in collision with {', '.join(hit)}")
        _enclosed(world, name, p)
    return goal, approach


def _clear_by(world: SceneWorld, margin: float, what: str, pose: Array) -> None:
    """InputError naming ``planner.clearance_mm`` when ``pose`` is not farther than
    ``margin`` mm from every obstacle (no path could keep that clearance from it)."""
    name, dist = min(world.obstacle_distances(pose).items(), key=lambda kv: kv[1])
    if dist <= margin:
        raise InputError(
            f"planner.clearance_mm = {margin:g}: {what} is only {dist:.4g} mm from {name}; "
            f"use a clearance below {dist:.4g} mm"
        )


def check_clearance(
    problem: Problem, world: SceneWorld, begin: StartResolution, goal: Array, approach: Any
) -> None:
    """The required clearance (``planner.clearance_mm``) where planning begins, at the goal
    and its approach, and the set-down from the approach to the goal free (with it)."""
    margin = problem.planner.clearance
    if margin > 0.0:
        where = (
            "the start"
            if begin.release is None
            else "the start's release end"
            if begin.liftoff is None
            else "the lift-off pose"
        )
        _clear_by(world, margin, where, begin.plan_start)
        _clear_by(world, margin, "the goal", goal)
        if approach is not None:
            _clear_by(world, margin, "the goal approach", approach)
    if approach is not None and not world.motion_is_free(approach, goal, margin=margin).free:
        raise InputError(
            f"goal: the set-down from {_fmt(approach)} to {_fmt(goal)} collides"
            + (f" or comes closer than planner.clearance_mm = {margin:g} mm" if margin else "")
        )


def prepare(problem: Problem) -> Setup:
    """Load the world; resolve bounds, start, release, goal and approach (else InputError,
    prefixed with the problem file where its leading key came from the file:
    ``planner.problem.locate_error``); the planner's lengths not given are derived from
    the problem's scale."""
    try:
        return _prepare(problem)
    except InputError as e:
        raise InputError(locate_error(problem, str(e))) from None


def _prepare(problem: Problem) -> Setup:
    """``prepare`` without the errors' file prefix."""
    from planner.world_checks import world_record

    t0 = time.perf_counter()
    built = load_world(problem)
    t_world = time.perf_counter() - t0
    world = built.world
    space = state_space(built)
    problem, scaled = scaled_defaults(problem, space)
    begin = resolve_start(problem, world, space, scaled)
    t2 = time.perf_counter()
    goal, approach = resolve_goal(problem, world, space, built.box, begin.start)
    check_clearance(problem, world, begin, goal, approach)
    t_goal = time.perf_counter() - t2
    return Setup(
        problem=problem,
        world=world,
        space=space,
        start=begin.start,
        start_contact=begin.contact,
        release=begin.release,
        plan_start=begin.plan_start,
        goal=goal,
        approach=approach,
        box=built.box,
        liftoff=begin.liftoff,
        timings={
            "load_world_s": t_world,
            "start_contact_s": begin.contact_s,
            "release_s": begin.release_s,
            "goal_s": t_goal,
        },
        world_record=world_record(problem, built),
        scale_record=scaled.record,
    )
