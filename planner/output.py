"""Writing a plan's outputs: path.csv, trajectory.csv, tree.npz, plan.json (all atomic).

Each file goes through its format module (``geometry.formats``); this module builds the
records from a run. Floats in the CSV files are written with ``repr`` (round-trip exact),
so equal runs give byte-identical files.
"""

from __future__ import annotations

import platform
import subprocess
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from geometry.collision import native
from geometry.formats.jsonio import plain_json
from geometry.formats.path_csv import write_path
from geometry.formats.plan_json import (
    INTERPOLATION_METHOD,
    Interpolation,
    Limits,
    PathLength,
    Plan,
    Reached,
    Release,
    TrajectorySummary,
    write_plan,
)
from geometry.formats.trajectory_csv import write_trajectory
from geometry.formats.tree_npz import TreeFile, write_tree
from planner.graph import Tree
from planner.pipeline import Outcome, Setup, lengths

__all__ = [
    "plan_record",
    "remove_stale",
    "trajectory_summary",
    "tree_file",
    "write_failure",
    "write_success",
]


def _prepend(
    poses: NDArray[np.float64], parents: NDArray[np.int64], root: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """A new root joined to the old root (index 0)."""
    parents = np.where(parents >= 0, parents + 1, 0)
    return np.vstack([root[None, :], poses]), np.concatenate([[-1], parents])


def _with_root(
    tree: Tree, extra_root: NDArray[np.float64] | None
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    poses, parents = tree.compact()
    return (poses, parents) if extra_root is None else _prepend(poses, parents, extra_root)


def tree_file(setup: Setup, outcome: Outcome) -> TreeFile:
    """The tree.npz record; the exact start (goal) is the root when a release (approach) exists."""
    r = outcome.result
    sp, spar = r.start_tree.compact()
    if setup.release is not None:  # the release's waypoints (its end too, before a lift-off)
        waypoints = setup.release.waypoints[: None if setup.liftoff is not None else -1]
        for p in reversed(waypoints):
            sp, spar = _prepend(sp, spar, np.asarray(p, dtype=np.float64))
    gp, gpar = _with_root(r.goal_tree, setup.goal if setup.approach is not None else None)
    empty = np.zeros((0, 7))
    return TreeFile(
        start_poses=sp,
        start_parents=spar.astype(np.int64),
        goal_poses=gp,
        goal_parents=gpar.astype(np.int64),
        raw_path=outcome.raw_path if outcome.raw_path is not None else empty,
        solution_path=outcome.path if outcome.path is not None else empty,
        reference_point=np.asarray(setup.world.reference_point, dtype=np.float64),
    )


def _versions() -> dict[str, str | None]:
    out: dict[str, str | None] = {"python": platform.python_version()}
    for dist in ("sm465-planner", "numpy", "scipy", "trimesh", "python-fcl", "manifold3d", "coal"):
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[dist] = None
    try:
        out["git_commit"] = (
            subprocess.run(
                ["git", "rev-parse", "HEAD"],
                capture_output=True,
                text=True,
                timeout=5,
                cwd=Path(__file__).resolve().parent,
                check=True,
            ).stdout.strip()
            or None
        )
    except (OSError, subprocess.SubprocessError):
        out["git_commit"] = None
    return out


def _l(a: Any) -> tuple[float, ...] | None:
    return None if a is None else tuple(float(x) for x in np.asarray(a).ravel())


def trajectory_summary(setup: Setup, outcome: Outcome) -> TrajectorySummary:
    """plan.json's ``trajectory``: the profile, limits, duration, largest values reached,
    rests, blends and their certificates, and the clearances along the executed motion."""
    tr = outcome.trajectory
    assert tr is not None
    o = setup.problem.trajectory
    sm = outcome.smooth
    return TrajectorySummary(
        profile="cruise per segment, jerk-limited S-curve speed changes and corner blends (C2)",
        duration_s=tr.duration,
        rest_to_rest_duration_s=outcome.rest_to_rest_s,
        samples=int(len(tr.t)),
        recertified_sample_pairs=outcome.dense_certified,
        release_segments=outcome.release_segments,
        release_samples=outcome.release_samples or None,
        limits=Limits(
            applies_to="any body point within interpolation.radius_mm of the reference point",
            max_velocity_mm_s=o.max_velocity,
            max_acceleration_mm_s2=o.max_acceleration,
            max_jerk_mm_s3=o.max_jerk,
        ),
        reached=Reached(
            velocity_mm_s=tr.reached.get("velocity"),
            acceleration_mm_s2=tr.reached.get("acceleration"),
            jerk_mm_s3=tr.reached.get("jerk"),
            time_scale=tr.time_scale,
        ),
        rest_waypoints=tuple(int(i) for i in tr.rest),
        blends=[] if sm is None else list(sm.blends),
        blends_shrunk=[] if sm is None else list(sm.shrunk),
        blends_stopped=[] if sm is None else list(sm.stopped),
        blend_certificates=0 if sm is None else sm.certificates,
        compute_s=None if sm is None else sm.seconds,
        compute_cpu_s=None if sm is None else sm.cpu_seconds,
        min_clearance_mm=outcome.motion_min_clearance_mm,
        extra=o.to_json(),
    )


def plan_record(setup: Setup, outcome: Outcome, total_s: float) -> Plan:
    """The plan.json record of a run (fixed keys per the architecture contract, plus details)."""
    r = outcome.result
    p = setup.problem
    certified = outcome.path is not None
    timings = {
        "to_certified_path_s": r.time_to_certified_s,
        "to_first_path_s": r.time_to_path_s,
        "total_s": total_s,
        "planning_s": r.elapsed_s,
        "certification_in_planning_s": r.counts.get("certify_time_ms", 0) / 1000.0,
        **setup.timings,
        **outcome.timings,
    }
    counts = dict(r.counts)
    if outcome.shortcut_stats is not None:
        counts.update(
            shortcut_attempts=outcome.shortcut_stats.attempts,
            shortcut_accepted=outcome.shortcut_stats.accepted,
            shortcut_certify_calls=outcome.shortcut_stats.certify_calls,
        )
    counts["world_stats"] = dict(getattr(setup.world, "stats", {}))
    # "on", or why the discrete checks ran in Python (geometry.collision.native)
    counts["native_checks"] = native.world_status(setup.world)
    lens: dict[str, PathLength] = {}
    if outcome.raw_path is not None:
        lens["raw"] = PathLength(**lengths(setup.space, outcome.raw_path))
    if outcome.path is not None:
        lens["shortened"] = PathLength(**lengths(setup.space, outcome.path))
    release = None
    if setup.release is not None:
        release = Release.from_json(plain_json(setup.release.to_json()), "release")
    return Plan(
        certified=certified,
        solved=certified,
        message=(
            "certified path found"
            if certified
            else f"no path found within the time limit of {p.planner.time_limit:g} s"
        ),
        timings=timings,
        interpolation=Interpolation(
            reference_point=_l(setup.world.reference_point),
            radius_mm=float(setup.world.radius),
            method=INTERPOLATION_METHOD,
        ),
        start_contact=setup.start_contact,
        release_segment=setup.release is not None,
        release=release,
        scene=str(p.scene),
        moving=p.moving,
        seed=p.planner.seed,
        options=p.options_json(),
        problem=p.to_json(),
        bounds={
            "lo": _l(setup.space.lo),
            "hi": _l(setup.space.hi),
            "applies_to": "reference point",
        },
        counts=counts,
        lengths=lens,
        min_clearance_mm=outcome.min_clearance_mm,
        start_pose=_l(setup.start),
        plan_start_pose=_l(setup.plan_start),
        liftoff_pose=_l(setup.liftoff),
        goal_pose=_l(setup.goal),
        approach_pose=_l(setup.approach),
        trajectory=None if outcome.trajectory is None else trajectory_summary(setup, outcome),
        versions=_versions(),
        extra={"world": setup.world_record, "scale_defaults": setup.scale_record},
    )


def remove_stale(out_dir: Path) -> None:
    """Delete path.csv / trajectory.csv of an earlier run (so a failed run leaves none)."""
    for name in ("path.csv", "trajectory.csv"):
        f = out_dir / name
        if f.is_file():
            f.unlink()


def write_success(out_dir: Path, setup: Setup, outcome: Outcome, total_s: float) -> None:
    """Write all four outputs of a certified plan."""
    assert outcome.path is not None and outcome.trajectory is not None
    out_dir.mkdir(parents=True, exist_ok=True)
    write_path(out_dir / "path.csv", outcome.path)
    tr = outcome.trajectory
    write_trajectory(out_dir / "trajectory.csv", tr.t, tr.poses, tr.velocity)
    write_tree(out_dir / "tree.npz", tree_file(setup, outcome))
    write_plan(out_dir / "plan.json", plan_record(setup, outcome, total_s))


def write_failure(out_dir: Path, setup: Setup, outcome: Outcome, total_s: float) -> None:
    """Write tree.npz and plan.json (``certified: false``) of a run without a path."""
    out_dir.mkdir(parents=True, exist_ok=True)
    write_tree(out_dir / "tree.npz", tree_file(setup, outcome))
    write_plan(out_dir / "plan.json", plan_record(setup, outcome, total_s))
