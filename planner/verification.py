"""Re-check a path or trajectory file on its own, as plain data: every motion certified, or
the first failure.

``verify_file`` reads the poses (``path.csv``, ``trajectory.csv`` or an OMPL.app ``.path``),
the ``plan.json`` beside them (reference point, release, world options, scene), builds the
world and checks every segment (``check_poses``); it returns a frozen ``Verification``
and prints nothing. The rules are those of ``scripts/verify.py`` (its docstring): the first
pose must hold no piece wholly inside an obstacle; a flagged release's first segment gets
the release proof within its stated contact travel; the segments after the release keep
``clearance_mm``.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from geometry.collision import (
    DEFAULT_MOVING,
    FIRST_PART_MM,
    VOLUME_TOL_MM3,
    certify_release_motion,
)
from geometry.errors import InputError
from geometry.formats.path_csv import read_path
from geometry.formats.plan_json import Plan, read_plan, scene_of
from geometry.formats.trajectory_csv import is_trajectory_header, read_trajectory

__all__ = ["Verification", "check_poses", "read_poses", "verify_file"]

Array = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class Verification:
    """The outcome of a verification: ``ok`` when every motion is certified free; else the
    first failing ``segment`` (index of the pair of poses), the parameter ``s`` along it
    (None when not known), the ``pose`` and the ``reason``. ``min_clearance_mm`` is the
    smallest certified clearance of the segments after the release (inf when there are
    none); ``notes`` are remarks a caller may show (open surfaces, a first pose that is not
    the scene's start)."""

    ok: bool
    checked: int
    what: str
    scene: Path | None = None
    segment: int | None = None
    s: float | None = None
    pose: Array | None = None
    reason: str = ""
    min_clearance_mm: float = float("inf")
    notes: tuple[str, ...] = ()


def read_poses(path_file: Path) -> tuple[Array, str]:
    """The poses of a path or trajectory file (by its header) and what its rows' pairs are
    (``"segments"`` or ``"sample pairs"``); InputError naming the file."""
    try:
        with path_file.open(encoding="utf-8") as fh:
            first = fh.readline()
    except OSError:
        first = ""  # the reader below reports it
    if is_trajectory_header(first):
        return read_trajectory(path_file).poses, "sample pairs"
    if path_file.suffix.lower() == ".path":
        from geometry.omplapp import read_path_file

        return read_path_file(path_file), "segments"
    return read_path(path_file), "segments"


def check_poses(
    world: object,
    poses: Array,
    release: bool,
    clearance: float = 0.0,
    contact_travel: float = 0.0,
    release_segments: int = 1,
) -> Verification:
    """Check the first pose for pieces wholly inside something, then every segment of
    ``poses`` in ``world`` (those after the first ``release_segments`` keeping
    ``clearance`` mm); stop at the first failure. With ``release`` the first segment gets
    the release proof and may touch for ``contact_travel`` mm."""
    n = len(poses) - 1
    if overlaps := world.piece_overlaps(poses[0], VOLUME_TOL_MM3):  # type: ignore[attr-defined]
        reason = "; ".join(o.describe() for o in overlaps)
        return Verification(False, n, "", segment=0, pose=poses[0], reason=reason)
    min_clear = float("inf")
    n_release = release_segments if release else 0
    for i in range(n):
        a, b = poses[i], poses[i + 1]
        if i == 0 and release:
            rel = certify_release_motion(world, a, b, contact_travel)
            if not rel["ok"]:
                return Verification(False, n, "", segment=0, pose=a, reason=rel["reason"])
            continue
        margin = clearance if i >= n_release else 0.0
        check = world.motion_is_free(a, b, margin=margin)  # type: ignore[attr-defined]
        if not check.free:
            reason = (
                "collision or not certifiable"
                if margin == 0.0
                else f"closer than {margin:g} mm, or not certifiable"
            )
            return Verification(
                False,
                n,
                "",
                segment=i,
                s=check.s_collision,
                pose=check.pose_collision,
                reason=reason,
            )
        if i >= n_release:
            min_clear = min(min_clear, float(check.min_clearance))
    return Verification(True, n, "", min_clearance_mm=min_clear)


def _default_scene(side: Plan, path_file: Path) -> Path:
    """plan.json's scene, else a ``.path`` file's ``.cfg`` of the same name, else
    build/scene.json."""
    if side.scene:
        return Path(os.path.normpath(scene_of(path_file.parent / "plan.json", side)))
    cfg = path_file.with_suffix(".cfg")
    if path_file.suffix.lower() == ".path" and cfg.is_file():
        return cfg
    return Path("build/scene.json")


def _world(
    side: Plan,
    path_file: Path,
    scene: Path,
    poses: Array,
    moving: str | None,
    reference_point: tuple[float, float, float] | None,
    backend: str | None,
) -> object:
    """The world a path is checked in: ``scene`` with plan.json's world options (a cfg's
    own without one) and the reference point given or plan.json's."""
    from geometry.scene_sources import ROBOT, read_scene_source
    from geometry.world_options import WorldOptions, defaults_for_scene
    from planner.world_setup import world_from_source

    record = side.extra.get("world")
    if record is not None:
        options = WorldOptions.from_json(record, f"{path_file.parent / 'plan.json'}: world")
    else:
        options = defaults_for_scene(scene)
    ref = reference_point if reference_point is not None else side.reference_point
    if ref is not None:
        options = replace(options, reference_point=tuple(float(c) for c in ref))
    is_cfg = scene.suffix.lower() == ".cfg"
    body = moving or side.moving or (ROBOT if is_cfg else DEFAULT_MOVING)
    return world_from_source(
        read_scene_source(scene), body, options, poses=poses, certify_backend=backend
    )


def verify_file(
    path_file: str | os.PathLike[str],
    *,
    scene: str | os.PathLike[str] | None = None,
    moving: str | None = None,
    clearance_mm: float = 0.0,
    reference_point: tuple[float, float, float] | None = None,
    backend: str | None = None,
    max_contact_travel_mm: float = FIRST_PART_MM,
) -> Verification:
    """Verify the path or trajectory file ``path_file`` (see the module docstring) in
    ``scene`` (default: plan.json's, a ``.path`` file's cfg, build/scene.json) with the
    moving body ``moving`` (default: plan.json's); InputError for bad input."""
    from planner.world_checks import surface_note

    path_file = Path(path_file)
    if not (np.isfinite(clearance_mm) and clearance_mm >= 0.0):
        raise InputError(f"clearance_mm: must be a finite number >= 0, got {clearance_mm!r}")
    poses, what = read_poses(path_file)
    plan_json = path_file.parent / "plan.json"
    side = read_plan(plan_json) if plan_json.is_file() else Plan()
    scene_path = Path(scene) if scene is not None else _default_scene(side, path_file)
    world = _world(side, path_file, scene_path, poses, moving, reference_point, backend)
    release = side.release_segment
    travel = 0.0 if side.release is None else side.release.contact_travel_mm
    n = len(poses) - 1
    if release and travel > max_contact_travel_mm:
        reason = (
            f"the release states {travel:g} mm of contact travel (more than "
            f"max_contact_travel_mm {max_contact_travel_mm:g})"
        )
        return Verification(False, n, what, scene_path, segment=0, reason=reason)
    release_segments = 1 if side.release is None else side.release.segments
    if what == "sample pairs":
        samples = None if side.trajectory is None else side.trajectory.release_samples
        release_segments = samples or 1
    notes = []
    if note := surface_note(world):
        notes.append(f"{note}; the first pose is not checked for pieces inside them")
    if not np.allclose(poses[0], world.start_pose, atol=1e-9):  # type: ignore[attr-defined]
        notes.append("the first pose is not the scene's start pose")
    out = check_poses(world, poses, release, clearance_mm, travel, release_segments)
    return replace(out, what=what, scene=scene_path, notes=tuple(notes))
