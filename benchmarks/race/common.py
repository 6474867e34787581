"""Shared parts of the OMPL benchmark: the one task for all, path metrics, certification.

Every planner in ``make bench`` solves the same :class:`BenchProblem`: the same scene meshes
(through the same :class:`geometry.collision.CollisionWorld`, workbench included), the same
bounds, the same start and goal of the planning (``plan_start``, the free end of the
release or of its lift-off, and ``plan_goal``, the approach pose above the goal when there
is a set-down), and the same completion of the planned path into the full one
(:meth:`BenchProblem.full_path`: the exact start and the release before it, the set-down
after it). :func:`record_task` charges the set-down to every planner alike and fills the
run record. The parent process writes the problem once to ``OUT/problem.json``; each run
is a worker process that reads it back (:func:`BenchProblem.from_json`).

OMPL's SE(3) interpolation moves the *frame origin* on a straight line and slerps the
orientation; ours moves the body's *reference point*. The OMPL peers therefore plan the pose
of a frame at the reference point (same orientation as the body frame): with that change of
frame OMPL's interpolation between two states is exactly our interpolation between the
corresponding body poses, so certifying OMPL's path edges with ``motion_is_free`` checks the
very motions OMPL validated (see :func:`body_to_ref_frame`, :func:`ref_frame_to_body`).
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from geometry.pose import (
    displacement_bound,
    interpolate,
    pose_from_reference,
    quat_angle,
    reference_point_world,
)

Array = NDArray[np.float64]

#: Every per-run field of ``results.json`` (the issue's list plus our extras).
RUN_FIELDS: tuple[str, ...] = (
    "planner",
    "seed",
    "solved",
    "time_to_path_s",
    "time_to_certified_s",
    "certified",
    "checks",
    "vertices",
    "length_mm",
    "rotation_deg",
    "shortened_length_mm",
    "shortened_rotation_deg",
    "shortened_certified",
    "path_vertices",
    "shortened_path_vertices",
    "certification_s",
    "certification_checks",
    "distance_queries",
    "min_clearance_mm",
    "failed_segments",
    "grazing",
    "shortened_failed_segments",
    "shortened_grazing",
    "wall_s",
    "error",
    # the common task: what the planner was given, and how its path was completed
    "planned_from",
    "planned_to",
    "task",
    "planner_time_to_path_s",
    "appended_segments",
    "appended_discrete_s",
    "appended_certification_s",
)


class World(Protocol):
    """The part of ``geometry.collision.CollisionWorld`` the benchmark uses."""

    reference_point: Array
    radius: float

    def is_free(self, pose: ArrayLike) -> bool:
        """True when the moving body at ``pose`` touches no obstacle."""

    def motion_is_free(self, a: ArrayLike, b: ArrayLike) -> Any:
        """Certified motion check; returns an object with ``free``, ``min_clearance``, ..."""


def jsonable(obj: Any) -> Any:
    """``json.dumps(default=...)`` fallback: numpy arrays to lists, numpy scalars to Python
    numbers; anything else raises TypeError."""
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


@dataclass
class BenchProblem:
    """The single task handed to every planner of the benchmark.

    Every planner plans from ``plan_start`` (the free end of the release, or of its
    lift-off) to ``plan_goal`` (the approach pose above the goal when the problem has a
    set-down, else the goal). Its path is then completed the same way for all: ``prefix``
    (the exact start and the release poses) before it and, with a set-down, the goal pose
    after it (see :meth:`full_path`). The first ``flagged_segments`` segments of a full path
    are the release out of the touching start, proven by the release search instead of
    the certified check; every other segment, the set-down included, is certified.

    Poses are body-frame poses ``[x, y, z, qw, qx, qy, qz]``; bounds are on the world
    position of the reference point (the planner's state space bounds).
    """

    scene: str
    moving: str
    problem_file: str | None
    start_pose: list[float]
    prefix: list[list[float]]
    plan_start: list[float]
    plan_goal: list[float]
    goal_pose: list[float]
    flagged_segments: int
    bounds_low: list[float]
    bounds_high: list[float]
    reference_point: list[float]
    radius: float
    #: body-point spacing (mm) of the discrete check of the appended segments
    discrete_step_mm: float
    release: dict[str, Any] = field(default_factory=dict)

    @property
    def set_down(self) -> bool:
        """True when the task ends with a set-down from ``plan_goal`` to ``goal_pose``."""
        return not np.array_equal(np.asarray(self.plan_goal), np.asarray(self.goal_pose))

    def full_path(self, middle: ArrayLike) -> Array:
        """The task's full path around a planned ``middle`` (``plan_start`` .. ``plan_goal``):
        the prefix, the middle, and the goal pose when there is a set-down."""
        parts = [np.asarray(self.prefix, dtype=np.float64).reshape(-1, 7)]
        parts.append(np.asarray(middle, dtype=np.float64).reshape(-1, 7))
        if self.set_down:
            parts.append(np.asarray(self.goal_pose, dtype=np.float64)[None, :])
        return np.vstack(parts)

    def appended_segments(self, n_poses: int) -> list[int]:
        """Indices of the segments of a full path of ``n_poses`` poses that the benchmark
        appends after the planned middle and charges to every planner: the set-down, if
        any. (The prefix, release and lift-off, is setup, the same for all and outside
        everyone's clock, like the release search; it is re-certified all the same.)"""
        return [n_poses - 2] if self.set_down else []

    def middle_segments(self, n_poses: int) -> range:
        """Indices of the segments of the planned middle, ``plan_start`` .. ``plan_goal``."""
        return range(len(self.prefix), n_poses - 1 - int(self.set_down))

    def to_json(self) -> dict[str, Any]:
        """Return the problem as plain JSON data."""
        return asdict(self)

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> BenchProblem:
        """Build a problem from :meth:`to_json` output (ValueError naming what is wrong)."""
        names = {f.name for f in fields(cls)}
        missing = sorted(n for n in names if n not in data and n != "release")
        extra = sorted(set(data) - names)
        if missing or extra:
            raise ValueError(
                "not a benchmark problem of this version"
                + (f"; missing {', '.join(missing)}" if missing else "")
                + (f"; unknown {', '.join(extra)}" if extra else "")
            )
        return cls(**data)

    @classmethod
    def load(cls, path: str | Path) -> BenchProblem:
        """Read ``problem.json`` written by the parent."""
        return cls.from_json(json.loads(Path(path).read_text(encoding="utf-8")))


def body_to_ref_frame(pose: ArrayLike, ref: ArrayLike) -> Array:
    """Return the pose of the reference-point frame (origin at ``ref``, body orientation)."""
    pose = np.asarray(pose, dtype=np.float64)
    c = reference_point_world(pose, ref)
    return np.concatenate([c, pose[..., 3:7]], axis=-1)


def ref_frame_to_body(state: ArrayLike, ref: ArrayLike) -> Array:
    """Inverse of :func:`body_to_ref_frame`: the body-frame pose whose ``ref`` sits at the state."""
    state = np.asarray(state, dtype=np.float64)
    return pose_from_reference(state[..., :3], state[..., 3:7], ref)


def path_lengths(poses: ArrayLike, ref: ArrayLike) -> tuple[float, float]:
    """Return (reference-point translation in mm, summed rotation in degrees) along a path."""
    poses = np.asarray(poses, dtype=np.float64)
    if len(poses) < 2:
        return 0.0, 0.0
    c = reference_point_world(poses, ref)
    trans = float(np.sum(np.linalg.norm(np.diff(c, axis=0), axis=1)))
    rot = float(np.sum(quat_angle(poses[:-1, 3:7], poses[1:, 3:7])))
    return trans, float(np.degrees(rot))


@dataclass
class Certification:
    """The outcome of certifying every segment of a path with our certified check."""

    certified: bool
    seconds: float
    checks: int
    distance_queries: int
    min_clearance_mm: float | None
    failed_segments: list[int]
    grazing: list[dict[str, Any]]
    #: seconds spent certifying each segment (0.0 for the skipped and unchecked ones)
    segment_s: list[float] = field(default_factory=list)


def grazing_report(
    world: World,
    a: ArrayLike,
    b: ArrayLike,
    index: int,
    spacing_mm: float = 0.25,
    max_samples: int = 4000,
) -> dict[str, Any]:
    """Describe how a failing segment touches the meshes, by a dense discrete re-check.

    Samples the motion so that no body point moves more than ``spacing_mm`` between samples
    (capped at ``max_samples``) and reports the colliding stretch: where it starts and ends
    (motion parameter) and its length in body-point displacement (mm); for up to 5 of the
    colliding samples, how deep they overlap (:func:`overlap_report`).
    """
    ref = world.reference_point
    bound = displacement_bound(a, b, ref, world.radius)
    n = int(min(max_samples, max(2, np.ceil(bound / spacing_mm) + 1)))
    s = np.linspace(0.0, 1.0, n)
    poses = interpolate(a, b, s, ref)
    hit = np.array([not world.is_free(p) for p in poses])
    report: dict[str, Any] = {
        "segment": index,
        "segment_bound_mm": bound,
        "samples": n,
        "sample_spacing_mm": bound / max(n - 1, 1),
        "colliding_samples": int(hit.sum()),
    }
    if not hit.any():
        # The certified check refused, but no sample collides: a sub-resolution graze.
        report.update(
            {
                "s_first": None,
                "s_last": None,
                "colliding_stretch_mm": 0.0,
                "colliding_length_mm": 0.0,
            }
        )
        return report
    idx = np.flatnonzero(hit)
    report.update(
        {
            "s_first": float(s[idx[0]]),
            "s_last": float(s[idx[-1]]),
            # first to last colliding sample (the colliding parts need not be contiguous)
            "colliding_stretch_mm": float((s[idx[-1]] - s[idx[0]]) * bound),
            # how much of the motion is in collision: colliding samples times their spacing
            "colliding_length_mm": float(len(idx) * bound / max(n - 1, 1)),
            "pose_first": [float(v) for v in poses[idx[0]]],
        }
    )
    picks = idx[np.linspace(0, len(idx) - 1, min(5, len(idx))).round().astype(int)]
    try:
        report.update(overlap_report(world, poses[picks]))
    except Exception as exc:  # noqa: BLE001 - a diagnostic only, never fail the run
        report["overlap_error"] = f"{type(exc).__name__}: {exc}"
    return report


def overlap_report(world: Any, poses: ArrayLike) -> dict[str, Any]:
    """How deep colliding poses overlap the obstacles: exact volumes and a thickness estimate.

    For each pose the body ∩ obstacle solids are computed with manifold3d booleans. The
    overlap of a graze is a thin lens, so its thickness is estimated as 2·volume / surface
    area (exact for a thin slab); the workbench depth is how far the body's lowest point is
    below the bench top. Returns the largest of each over ``poses`` and the bodies hit.
    """
    from geometry.collision import WORKBENCH

    solids = [(n, world.obstacle_manifold(n)) for n in world.obstacle_names if n != WORKBENCH]
    max_vol = 0.0
    depth = 0.0
    hit: set[str] = set()
    for pose in np.asarray(poses, dtype=np.float64).reshape(-1, 7):
        body = world.placed_moving_manifold(pose)
        for name, solid in solids:
            inter = body ^ solid
            vol = float(inter.volume())
            if vol <= 0.0:
                continue
            hit.add(name)
            max_vol = max(max_vol, vol)
            area = float(inter.surface_area())
            if area > 0.0:
                depth = max(depth, 2.0 * vol / area)
        below = -float(world.bench_distance(pose))
        if below > 0.0:
            hit.add("workbench")
            depth = max(depth, below)
    return {
        "max_intersection_volume_mm3": max_vol,
        "depth_estimate_mm": depth,
        "colliding_bodies": sorted(hit),
    }


def certify_path(
    world: World,
    poses: ArrayLike,
    skip: int = 0,
    stop_at_first: bool = False,
    describe: bool = True,
) -> Certification:
    """Certify every segment of ``poses`` with ``world.motion_is_free``.

    The first ``skip`` segments are left out (the flagged release out of the touching
    start, proven separating by the release search instead). All
    segments are checked unless ``stop_at_first``; each failing one gets a
    :func:`grazing_report` when ``describe`` (not counted in ``seconds``).
    """
    poses = np.asarray(poses, dtype=np.float64)
    seg_s = [0.0] * max(len(poses) - 1, 0)
    checks = 0
    dq = 0
    min_clear = np.inf
    failed: list[int] = []
    for i in range(skip, len(poses) - 1):
        t0 = time.perf_counter()
        mc = world.motion_is_free(poses[i], poses[i + 1])
        seg_s[i] = time.perf_counter() - t0
        checks += int(getattr(mc, "checks", 0))
        dq += int(getattr(mc, "distance_queries", 0))
        mcl = getattr(mc, "min_clearance", None)
        if mcl is not None and np.isfinite(mcl):
            min_clear = min(min_clear, float(mcl))
        if not mc.free:
            failed.append(i)
            min_clear = 0.0
            if stop_at_first:
                break
    grazing = [grazing_report(world, poses[i], poses[i + 1], i) for i in failed] if describe else []
    return Certification(
        certified=not failed,
        seconds=float(sum(seg_s)),
        checks=checks,
        distance_queries=dq,
        min_clearance_mm=float(min_clear) if np.isfinite(min_clear) else None,
        failed_segments=failed,
        grazing=grazing,
        segment_s=seg_s,
    )


def record_paths(
    run: dict[str, Any], world: World, raw: Array, short: Array, ref: ArrayLike, skip: int
) -> Certification:
    """Fill a run record's lengths, paths and certification fields for the raw and the
    shortened path (both re-certified with our check, the first ``skip`` segments left
    out); returns the raw path's result."""
    run["length_mm"], run["rotation_deg"] = path_lengths(raw, ref)
    run["shortened_length_mm"], run["shortened_rotation_deg"] = path_lengths(short, ref)
    run["path_vertices"] = len(raw)
    run["shortened_path_vertices"] = len(short)
    run["raw_path"] = raw.tolist()
    run["shortened_path"] = short.tolist()
    cert = certify_path(world, raw, skip=skip)
    run["certified"] = cert.certified
    run["certification_s"] = cert.seconds
    run["certification_checks"] = cert.checks
    run["distance_queries"] = cert.distance_queries
    run["min_clearance_mm"] = cert.min_clearance_mm
    run["failed_segments"] = cert.failed_segments
    run["grazing"] = cert.grazing
    scert = certify_path(world, short, skip=skip)
    run["shortened_certified"] = scert.certified
    run["shortened_min_clearance_mm"] = scert.min_clearance_mm
    run["shortened_failed_segments"] = scert.failed_segments
    run["shortened_grazing"] = scert.grazing
    return cert


def record_task(
    run: dict[str, Any],
    problem: BenchProblem,
    world: World,
    raw: Array,
    short: Array,
    path_s: float,
    certified_s: float | None = None,
) -> Certification:
    """Record a solved run's paths and its two times on the common task.

    ``raw`` and ``short`` are full paths (:meth:`BenchProblem.full_path`); ``path_s`` is
    the planner's own time to its first path from ``plan_start`` to ``plan_goal``,
    ``certified_s`` its own time to that middle certified; None for a planner that does
    not certify (OMPL): then ``path_s`` plus the time this re-certification spends on
    the middle's segments counts, when they all pass. The
    segments the benchmark appends (:meth:`BenchProblem.appended_segments`: the set-down)
    are charged to every planner alike: their discrete check (at ``discrete_step_mm``) to
    the time to a path, their certification, timed in the re-certification of ``raw``, to
    the time to a certified path, which also needs every segment of ``raw`` certified.
    """
    ref = np.asarray(problem.reference_point, dtype=np.float64)
    cert = record_paths(run, world, raw, short, ref, skip=problem.flagged_segments)
    app = problem.appended_segments(len(raw))
    t0 = time.perf_counter()
    app_free = all(
        world.motion_is_free_discrete(raw[i], raw[i + 1], problem.discrete_step_mm).free
        for i in app
    )
    run["appended_segments"] = app
    run["appended_discrete_s"] = time.perf_counter() - t0
    run["appended_certification_s"] = float(sum(cert.segment_s[i] for i in app))
    run["planner_time_to_path_s"] = path_s
    run["time_to_path_s"] = path_s + run["appended_discrete_s"] if app_free else None
    if certified_s is None:
        certified_s = path_s + middle_certification_s(problem, cert)
    run["time_to_certified_s"] = (
        certified_s + run["appended_certification_s"] if cert.certified else None
    )
    run["task"] = task_of(raw, problem)
    return cert


def middle_certification_s(problem: BenchProblem, cert: Certification) -> float:
    """Seconds ``cert`` spent on the planned middle (neither flagged nor appended)."""
    app = set(problem.appended_segments(len(cert.segment_s) + 1))
    return float(
        sum(
            t
            for i, t in enumerate(cert.segment_s)
            if i >= problem.flagged_segments and i not in app
        )
    )


def task_of(raw: Array, problem: BenchProblem) -> dict[str, Any]:
    """Where a full path starts, enters and leaves the planned middle, and ends (as data,
    so that every row's task can be compared with the problem's)."""
    k = len(problem.prefix)
    return {
        "start": raw[0].tolist(),
        "plan_start": raw[k].tolist(),
        "plan_goal": raw[-2 if problem.set_down else -1].tolist(),
        "goal": raw[-1].tolist(),
        "prefix_poses": k,
        "set_down": problem.set_down,
    }


def empty_run(planner: str, seed: int) -> dict[str, Any]:
    """Return a run record with every field present (unsolved defaults)."""
    run: dict[str, Any] = dict.fromkeys(RUN_FIELDS)
    run.update(
        {
            "planner": planner,
            "seed": seed,
            "solved": False,
            "certified": False,
            "shortened_certified": None,
            "failed_segments": [],
            "grazing": [],
            "shortened_failed_segments": [],
            "shortened_grazing": [],
            "appended_segments": [],
        }
    )
    return run


def load_world(problem: BenchProblem) -> Any:
    """Load the collision world of ``problem`` (scene meshes plus the workbench).

    The world's reference point must be the problem's (it defines the interpolation every
    planner is certified with); a mismatch is an error, not a silent difference.
    """
    from geometry.collision import CollisionWorld

    world = CollisionWorld.from_scene(
        problem.scene, moving=problem.moving, reference_point=problem.reference_point
    )
    if not np.allclose(world.reference_point, problem.reference_point, atol=1e-9):
        raise ValueError("world reference point differs from the problem's")
    return world
