"""Re-check a path or trajectory file on its own, as plain data: every motion certified, or
the first failure. The one home of the rules ``python -m scripts.verify`` applies (that
command only parses its options and prints what this module reports).

``verify_file`` = ``prepare`` (read the poses, the ``plan.json`` beside them, refuse bad
input, build the world) + ``run_checks`` (the release rule, ``check_poses``, the exact
clearance at the file's poses); it returns a frozen ``Verification`` and prints nothing:
what a long check has done so far goes to a ``progress`` callback (``Report``).

The files: a ``path.csv`` (every segment is checked), a ``trajectory.csv`` (every pair
of consecutive samples, joined by the same standard interpolation) or an OMPL.app
``.path`` solution (robot-frame states). The scene: the one given, else plan.json's, else
for a ``.path`` file the ``.cfg`` of the same name beside it, else build/scene.json; the
world is built with plan.json's ``world`` options (an OMPL.app cfg without a plan.json
gets OMPL.app's) and its interpolation reference point (a given one wins).

The rules: the first pose must not hold a piece of the body wholly inside an obstacle,
nor a piece of an obstacle wholly inside the body (exact volumes, piece by piece). A
flagged release (plan.json's ``release_segment``: the first segment) starts touching: it
may touch only within its stated contact travel (0 when not stated, at most
``max_contact_travel_mm``) and must have distance > 0 everywhere after it
(``geometry.collision.release.certify_release_motion``). Every other segment gets the
certified motion check; those after the release (``release.segments``, or for a
trajectory ``trajectory.release_samples`` pairs; 1 when not stated) keep at least
``clearance_mm``. A repeated pose (a segment without motion) is checked once.

Bad input is never a verdict but an ``InputError`` naming the file, row and column, or the
option (the command's names: ``--max-rows``, ``--reference-point``, ``--clearance-mm``):
a file of more than ``max_rows`` poses (default ``MAX_ROWS``: a segment takes milliseconds
to seconds to certify), a pose whose reference point lies farther than ``SCENE_SIZES``
scene sizes from the scene's bounding box (the scene size: that box's diagonal, the moving
body at its start included), and a reference point or clearance beyond that same bound.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from geometry.boxes import box_centre, placed_box
from geometry.collision import (
    DEFAULT_MOVING,
    FIRST_PART_MM,
    VOLUME_TOL_MM3,
    certify_release_motion,
)
from geometry.errors import InputError
from geometry.formats.path_csv import RowLimitError, read_path_rows
from geometry.formats.plan_json import Plan, read_plan, scene_of
from geometry.formats.scene_json import SceneFile
from geometry.formats.trajectory_csv import is_trajectory_header, read_trajectory_rows
from geometry.pose import reference_point_world

__all__ = [
    "MAX_ROWS",
    "PROGRESS_S",
    "SCENE_SIZES",
    "Progress",
    "ReleaseChecked",
    "Report",
    "Verification",
    "VerifyInput",
    "check_poses",
    "check_within_scene",
    "prepare",
    "read_poses",
    "run_checks",
    "scene_box",
    "verify_file",
]

Array = NDArray[np.float64]

#: default largest number of poses (rows) a file may have; ``max_rows`` raises it
MAX_ROWS = 100_000
#: poses and reference points farther than this many scene sizes from the scene are refused
SCENE_SIZES = 100.0
#: seconds between progress reports on a long check
PROGRESS_S = 10.0


@dataclass(frozen=True, eq=False)
class Verification:
    """The outcome of a verification: ``ok`` when every motion is certified free; else the
    first failing ``segment`` (index of the pair of poses), the parameter ``s`` along it
    (None when not known), the ``pose`` (None when the file was refused before any motion
    was checked: a release stating too much contact travel) and the ``reason``.
    ``min_clearance_mm`` is the smallest certified clearance of the segments after the
    release (inf when there are none); ``min_exact_clearance_mm`` the smallest exact
    clearance at the file's poses after the release (None unless ``ok``); ``notes`` are
    remarks a caller may show (open surfaces, a first pose that is not the scene's start);
    ``elapsed_s`` the seconds the checks took."""

    ok: bool
    checked: int
    what: str
    scene: Path | None = None
    segment: int | None = None
    s: float | None = None
    pose: Array | None = None
    reason: str = ""
    min_clearance_mm: float = float("inf")
    min_exact_clearance_mm: float | None = None
    notes: tuple[str, ...] = ()
    elapsed_s: float = 0.0


@dataclass(frozen=True, eq=False)
class VerifyInput:
    """What ``prepare`` read and built: the ``poses`` of ``path_file`` (``what`` their
    pairs are: ``"segments"`` or ``"sample pairs"``; ``lines``, each pose's line in the
    file), the ``scene`` source and the ``world`` built from it, the release (``release``
    flag, its stated ``contact_travel_mm`` and ``release_segments``) and the ``notes``.
    ``run_checks`` reports it to its ``progress`` callback before the checks start."""

    path_file: Path
    poses: Array
    what: str
    lines: list[int]
    scene: Path
    world: Any
    release: bool
    contact_travel_mm: float
    release_segments: int
    notes: tuple[str, ...]


@dataclass(frozen=True)
class Progress:
    """How far a check is: ``done`` of ``total`` segments certified after ``elapsed_s``."""

    done: int
    total: int
    elapsed_s: float


@dataclass(frozen=True)
class ReleaseChecked:
    """The release proof of the first segment: ``certify_release_motion``'s ``record``
    (``ok``, ``reason``, ``contact_travel_mm``, ``separation``)."""

    record: dict[str, Any]


#: what a ``progress`` callback receives, in order: the ``VerifyInput`` (the checks start),
#: then ``ReleaseChecked`` and ``Progress`` reports as the segments are checked
Report = VerifyInput | ReleaseChecked | Progress


def read_poses(path_file: Path, max_rows: int = MAX_ROWS) -> tuple[Array, str, list[int]]:
    """The poses of a path or trajectory file (by its header), what its rows' pairs are
    (``"segments"`` or ``"sample pairs"``) and the line of each pose in the file;
    InputError naming the file, row and column (the row limit's names ``--max-rows``)."""
    try:
        with path_file.open(encoding="utf-8") as fh:
            first = fh.readline(4096)
    except (OSError, UnicodeDecodeError):
        first = ""  # the reader below reports it
    try:
        if is_trajectory_header(first):
            traj, lines = read_trajectory_rows(path_file, max_rows)
            return traj.poses, "sample pairs", lines
        if path_file.suffix.lower() == ".path":
            return _read_ompl_path(path_file, max_rows)
        poses, lines = read_path_rows(path_file, max_rows)
        return poses, "segments", lines
    except RowLimitError as exc:
        raise InputError(
            f"{exc} (--max-rows {exc.limit}; each segment takes milliseconds to seconds to "
            f"certify: give --max-rows N to check more)"
        ) from None


def _read_ompl_path(path_file: Path, max_rows: int) -> tuple[Array, str, list[int]]:
    """An OMPL.app ``.path`` file under the same limits as ours (rows, size, coordinates)."""
    from geometry.formats.path_csv import check_positions
    from geometry.omplapp import read_path_file_rows

    poses, lines = read_path_file_rows(path_file, max_rows)
    check_positions(poses, str(path_file), lines)
    return poses, "segments", lines


def scene_box(scene: SceneFile) -> tuple[Array, Array, float]:
    """The world bounding box (lo, hi) of every body of ``scene`` at its placement (the
    moving body at its start) and its diagonal, the scene size (mm, at least 1)."""
    lo, hi = placed_box((b.mesh.vertices, b.placement) for b in scene.bodies)
    return lo, hi, max(float(np.linalg.norm(hi - lo)), 1.0)


def check_within_scene(
    scene: SceneFile,
    moving: str,
    poses: Array,
    path_file: Path,
    lines: list[int] | None,
    reference_point: tuple[float, float, float] | None,
    ref_name: str,
    clearance_mm: float,
) -> None:
    """InputError unless the reference point (local; None: the moving mesh's box centre)
    lies within ``SCENE_SIZES`` scene sizes of the moving mesh's box, ``clearance_mm`` is
    at most that, and at every pose the reference point lies within that distance of the
    scene's box (``scene_box``). The message names the row (``lines[i]``) or option."""
    from planner.world_setup import moving_body

    lo, hi, size = scene_box(scene)
    bound = SCENE_SIZES * size
    limit = f"the limit of {SCENE_SIZES:g} scene sizes ({bound:.6g} mm; scene size {size:.6g} mm)"
    if clearance_mm > bound:
        raise InputError(f"--clearance-mm: {clearance_mm:g} mm is beyond {limit}")
    v = np.asarray(moving_body(scene, moving).mesh.vertices, dtype=np.float64)
    vlo, vhi = v.min(axis=0), v.max(axis=0)
    if reference_point is None:
        ref = box_centre(v)
    else:
        ref = np.asarray(reference_point, dtype=np.float64)
        off = float(np.linalg.norm(np.maximum(0.0, np.maximum(vlo - ref, ref - vhi))))
        if off > bound:
            raise InputError(
                f"{ref_name}: {ref.tolist()} mm is {off:.6g} mm from the moving body, beyond "
                f"{limit}"
            )
    at = reference_point_world(poses, ref)
    dist = np.linalg.norm(np.maximum(0.0, np.maximum(lo - at, at - hi)), axis=1)
    far = np.flatnonzero(~(dist <= bound))
    if len(far):
        i = int(far[0])
        row = f"row {lines[i]}" if lines is not None else f"pose {i}"
        raise InputError(
            f"{path_file}: {row}: the reference point is {dist[i]:.6g} mm from the scene, "
            f"beyond {limit}"
        )


def _default_scene(side: Plan, path_file: Path) -> Path:
    """plan.json's scene (as render resolves it), else a ``.path`` file's ``.cfg`` of the
    same name beside it, else build/scene.json."""
    if side.scene:
        return Path(os.path.normpath(scene_of(path_file.parent / "plan.json", side)))
    cfg = path_file.with_suffix(".cfg")
    if path_file.suffix.lower() == ".path" and cfg.is_file():
        return cfg
    return Path("build/scene.json")


def _world(
    side: Plan,
    path_file: Path,
    scene_path: Path,
    poses: Array,
    lines: list[int],
    moving: str | None,
    reference_point: tuple[float, float, float] | None,
    backend: str | None,
    clearance_mm: float,
) -> Any:
    """The world a path is checked in: ``scene_path`` built with plan.json's world options
    (an OMPL.app cfg's own without a plan.json) and the reference point given or
    plan.json's. InputError (before the world is built) for poses, a reference point or a
    clearance beyond ``SCENE_SIZES`` scene sizes (``check_within_scene``)."""
    from geometry.scene_sources import ROBOT, read_scene_source
    from geometry.world_options import WorldOptions, defaults_for_scene
    from planner.world_setup import world_from_source

    plan_json = path_file.parent / "plan.json"
    record = side.extra.get("world")
    if record is not None:
        options = WorldOptions.from_json(record, f"{plan_json}: world")
    else:
        options = defaults_for_scene(scene_path)
    if reference_point is not None:
        ref, ref_name = reference_point, "--reference-point"
    else:
        ref, ref_name = side.reference_point, f"{plan_json}: interpolation.reference_point"
    if ref is not None:
        try:
            options = replace(options, reference_point=tuple(float(c) for c in ref))
        except ValueError as exc:
            raise InputError(f"{ref_name}: {exc}") from None
    is_cfg = scene_path.suffix.lower() == ".cfg"
    body = moving or side.moving or (ROBOT if is_cfg else DEFAULT_MOVING)
    scene = read_scene_source(scene_path)
    local = options.reference_point_local()
    check_within_scene(scene, body, poses, path_file, lines, local, ref_name, clearance_mm)
    return world_from_source(scene, body, options, poses=poses, certify_backend=backend)


def prepare(
    path_file: str | os.PathLike[str],
    *,
    scene: str | os.PathLike[str] | None = None,
    moving: str | None = None,
    reference_point: tuple[float, float, float] | None = None,
    backend: str | None = None,
    clearance_mm: float = 0.0,
    max_rows: int = MAX_ROWS,
) -> VerifyInput:
    """Read ``path_file`` (at most ``max_rows`` poses) and the ``plan.json`` beside it,
    refuse bad input (InputError, see the module docstring) and build the world of
    ``scene`` (default: plan.json's, a ``.path`` file's cfg, build/scene.json) with the
    moving body ``moving`` (default: plan.json's) and ``reference_point`` (local mm;
    default: plan.json's); ``clearance_mm`` is checked against the scene's size."""
    from planner.world_checks import surface_note

    path_file = Path(path_file)
    if not (np.isfinite(clearance_mm) and clearance_mm >= 0.0):
        raise InputError(f"clearance_mm: must be a finite number >= 0, got {clearance_mm!r}")
    poses, what, lines = read_poses(path_file, max_rows)
    plan_json = path_file.parent / "plan.json"
    side = read_plan(plan_json) if plan_json.is_file() else Plan()
    scene_path = Path(scene) if scene is not None else _default_scene(side, path_file)
    world = _world(
        side, path_file, scene_path, poses, lines, moving, reference_point, backend, clearance_mm
    )
    release_segments = 1 if side.release is None else side.release.segments
    if what == "sample pairs":
        samples = None if side.trajectory is None else side.trajectory.release_samples
        release_segments = samples or 1
    notes = []
    if not np.allclose(poses[0], world.start_pose, atol=1e-9):
        notes.append("the first pose is not the scene's start pose")
    if note := surface_note(world):
        notes.append(f"{note}; the first pose is not checked for pieces inside them")
    return VerifyInput(
        path_file=path_file,
        poses=poses,
        what=what,
        lines=lines,
        scene=scene_path,
        world=world,
        release=side.release_segment,
        contact_travel_mm=0.0 if side.release is None else side.release.contact_travel_mm,
        release_segments=release_segments,
        notes=tuple(notes),
    )


def check_poses(
    world: Any,
    poses: Array,
    release: bool,
    clearance: float = 0.0,
    contact_travel: float = 0.0,
    release_segments: int = 1,
    progress: Callable[[Report], None] | None = None,
    progress_s: float = PROGRESS_S,
) -> Verification:
    """Check the first pose for pieces wholly inside something (surface checks cannot see
    them, and every later pose inherits them), then every segment of ``poses`` in
    ``world`` (those after the first ``release_segments`` keeping ``clearance`` mm); stop
    at the first failure. With ``release`` the first segment gets the release proof
    (reported to ``progress`` as ``ReleaseChecked``) and may touch for ``contact_travel``
    mm. A repeated pose (a segment without motion, after the first) is skipped: it is the
    end of the segment before it. Every ``progress_s`` seconds ``progress`` gets a
    ``Progress``. ``what`` and ``scene`` of the result are left empty."""
    n = len(poses) - 1
    if overlaps := world.piece_overlaps(poses[0], VOLUME_TOL_MM3):
        reason = "; ".join(o.describe() for o in overlaps)
        return Verification(False, n, "", segment=0, pose=poses[0], reason=reason)
    min_clear = float("inf")
    n_release = release_segments if release else 0
    t0 = next_report = time.perf_counter()
    next_report += progress_s
    for i in range(n):
        if progress is not None and (now := time.perf_counter()) >= next_report:
            next_report = now + progress_s
            progress(Progress(i, n, now - t0))
        a, b = poses[i], poses[i + 1]
        if i > 0 and np.array_equal(a, b):
            continue  # no motion: the pose is an end of the segments before it
        if i == 0 and release:
            rel = certify_release_motion(world, a, b, contact_travel)
            if progress is not None:
                progress(ReleaseChecked(rel))
            if not rel["ok"]:
                return Verification(False, n, "", segment=0, pose=a, reason=rel["reason"])
            continue
        margin = clearance if i >= n_release else 0.0
        check = world.motion_is_free(a, b, margin=margin)
        if not check.free:
            reason = (
                "collision or not certifiable"
                if margin == 0.0
                else f"closer than {margin:g} mm, or not certifiable"
            )
            pose = check.pose_collision
            return Verification(
                False, n, "", segment=i, s=check.s_collision, pose=pose, reason=reason
            )
        if i >= n_release:
            min_clear = min(min_clear, float(check.min_clearance))
    return Verification(True, n, "", min_clearance_mm=min_clear)


def run_checks(
    job: VerifyInput,
    clearance_mm: float = 0.0,
    max_contact_travel_mm: float = FIRST_PART_MM,
    progress: Callable[[Report], None] | None = None,
    progress_s: float = PROGRESS_S,
) -> Verification:
    """Verify what ``prepare`` read: a release stating more contact travel than
    ``max_contact_travel_mm`` fails at once (nothing is checked, nothing reported); else
    ``progress`` gets ``job``, then ``check_poses`` runs, and when every motion is
    certified the exact clearance at the file's poses after the release (each distinct
    pose once) is added."""
    n = len(job.poses) - 1
    base = {"checked": n, "what": job.what, "scene": job.scene, "notes": job.notes}
    travel = job.contact_travel_mm
    if job.release and travel > max_contact_travel_mm:
        reason = (
            f"the release states {travel:g} mm of contact travel (more than "
            f"--max-contact-travel-mm {max_contact_travel_mm:g})"
        )
        return Verification(False, segment=0, reason=reason, **base)
    t0 = time.perf_counter()
    if progress is not None:
        progress(job)
    out = check_poses(
        job.world,
        job.poses,
        job.release,
        clearance_mm,
        travel,
        job.release_segments,
        progress,
        progress_s,
    )
    exact = None
    if out.ok:
        checked = np.unique(job.poses[1 if job.release else 0 :], axis=0)  # a pose once
        exact = min(float(job.world.clearance(p)) for p in checked)
    return replace(out, min_exact_clearance_mm=exact, elapsed_s=time.perf_counter() - t0, **base)


def verify_file(
    path_file: str | os.PathLike[str],
    *,
    scene: str | os.PathLike[str] | None = None,
    moving: str | None = None,
    clearance_mm: float = 0.0,
    reference_point: tuple[float, float, float] | None = None,
    backend: str | None = None,
    max_contact_travel_mm: float = FIRST_PART_MM,
    max_rows: int = MAX_ROWS,
    progress: Callable[[Report], None] | None = None,
) -> Verification:
    """Verify the path or trajectory file ``path_file`` (see the module docstring):
    ``prepare`` then ``run_checks``; InputError for bad input (before any check)."""
    job = prepare(
        path_file,
        scene=scene,
        moving=moving,
        reference_point=reference_point,
        backend=backend,
        clearance_mm=clearance_mm,
        max_rows=max_rows,
    )
    return run_checks(job, clearance_mm, max_contact_travel_mm, progress)
