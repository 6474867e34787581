"""Re-check a path or trajectory file on its own: every motion certified, or the first failure.

Usage::

    python -m scripts.verify PATH_FILE [--scene SCENE] [--moving NAME]
                             [--reference-point x,y,z] [--backend fcl|coal]
                             [--clearance-mm D] [--max-contact-travel-mm T]
                             [--max-rows N]

``PATH_FILE`` is a ``path.csv`` (header ``x,y,z,...``: every segment is checked), a
``trajectory.csv`` (header ``t,x,y,z,...``: every pair of consecutive samples is checked,
joined by the same standard interpolation) or an OMPL.app ``.path`` solution (``x y z qx
qy qz qw`` per line, robot-frame states).

``SCENE`` is any scene source (``geometry.scene_sources``: a scene.json, an OMPL.app
``.cfg``, a TOML of mesh files); default: the one plan.json names, else for a ``.path``
file the ``.cfg`` of the same name beside it, else build/scene.json. The world is built
with plan.json's ``world`` options (the workbench, open surfaces, reference point); an
OMPL.app cfg without a plan.json gets OMPL.app's (no workbench, the robot frame's
origin as reference point: OMPL's interpolation). Open surfaces are checked by their
surfaces only, and the message says so.

The interpolation reference point and the release come from a sidecar ``plan.json`` next
to the path file when present (keys ``interpolation.reference_point``,
``release_segment`` and ``release.contact_travel_mm`` / ``release.segments``);
``--reference-point`` overrides the former. A flagged release (the first segment) starts
touching: it may touch only within its stated contact travel (0 when not stated, at most
``--max-contact-travel-mm``, default 0.01 mm), and must have distance > 0 everywhere after
it (``geometry.collision.release.certify_release_motion``: the first-order separation argument and
exact distances for its first 0.01 mm, the standard certificate after).
The first pose must not hold a piece of the body wholly inside an obstacle, nor a piece
of an obstacle wholly inside the body (exact volumes, piece by piece). Every other
segment gets the certified motion check; with ``--clearance-mm D`` the segments after the
release must also keep at least D mm from every obstacle and the bench (the planner's
``planner.clearance_mm``).
In a trajectory file the release is the first ``trajectory.release_samples`` pairs of
samples (1 when plan.json does not say): the first pair, from the touching start, gets the
release proof; the others, like a release's later segments, the certificate without the
required clearance.

Exit codes: 0 certified free, 1 not certified free, 2 bad input. Bad input is never
reported as a verdict: a one-line ``error:`` naming the file, row and column, or the
option, and exit 2, for (beyond the readers' checks) a file of more than ``--max-rows``
poses (default ``MAX_ROWS``: a segment takes milliseconds to seconds to certify, so 10^5
segments can take hours; the limit says so before any work), a pose whose reference
point lies farther than ``SCENE_SIZES`` scene sizes from the scene's bounding box (the
scene size: that box's diagonal, the moving body at its start included), and a
reference point or ``--clearance-mm`` beyond that same bound. A long check prints a
progress line every ``PROGRESS_S`` seconds.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from geometry.collision import DEFAULT_MOVING, CollisionWorld
from geometry.collision.release import FIRST_PART_MM, VOLUME_TOL_MM3, certify_release_motion
from geometry.errors import InputError
from geometry.formats.path_csv import RowLimitError, read_path_rows
from geometry.formats.plan_json import Plan, read_plan
from geometry.formats.scene_json import SceneFile
from geometry.formats.trajectory_csv import is_trajectory_header, read_trajectory_rows
from geometry.pose import reference_point_world
from planner.world_checks import surface_note
from scripts import cli

#: default largest number of poses (rows) verify checks; ``--max-rows`` raises it
MAX_ROWS = 100_000
#: poses and reference points farther than this many scene sizes from the scene are refused
SCENE_SIZES = 100.0
#: seconds between progress lines on a long check
PROGRESS_S = 10.0


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    """Parse the command line (argparse exits 2 on a bad option)."""
    ap = cli.ArgumentParser(prog="python -m scripts.verify", description=__doc__.split("\n")[0])
    ap.add_argument(
        "path_file",
        help="path.csv (header x,y,z,qw,qx,qy,qz) or trajectory.csv (header t,x,y,z,...)",
    )
    ap.add_argument(
        "--scene",
        default=None,
        help="scene source: scene.json, OMPL.app .cfg or mesh-file TOML (default: plan.json's, "
        "a .path file's .cfg, else build/scene.json)",
    )
    ap.add_argument(
        "--moving",
        default=None,
        help=f"moving body name (default: plan.json's 'moving', else {DEFAULT_MOVING})",
    )
    ap.add_argument(
        "--reference-point",
        default=None,
        help="interpolation reference point x,y,z (local mm); default: plan.json "
        "or the centre of the moving mesh's bounding box",
    )
    ap.add_argument(
        "--backend",
        default=None,
        choices=("fcl", "coal"),
        help="certification backend (default: the library default)",
    )
    ap.add_argument(
        "--clearance-mm",
        type=_nonnegative,
        default=0.0,
        help="required clearance in mm along every segment after the release (default: 0)",
    )
    ap.add_argument(
        "--max-contact-travel-mm",
        type=_nonnegative,
        default=FIRST_PART_MM,
        help="largest contact travel a release may state (default: %(default)s mm)",
    )
    ap.add_argument(
        "--max-rows",
        type=_positive_int,
        default=MAX_ROWS,
        help="refuse a file of more poses than this (default: %(default)s)",
    )
    return ap.parse_args(argv)


def _positive_int(text: str) -> int:
    """argparse type: an integer >= 1."""
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {text!r}")
    return v


def _nonnegative(text: str) -> float:
    """argparse type: a finite number >= 0 (else the option and value are named)."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not (np.isfinite(v) and v >= 0.0):
        raise argparse.ArgumentTypeError(f"must be a finite number >= 0, got {text!r}")
    return v


def parse_point(text: str) -> np.ndarray:
    """Parse ``x,y,z`` (mm) into a (3,) array; InputError naming the option otherwise."""
    try:
        vals = [float(v) for v in text.split(",")]
    except ValueError:
        vals = []
    if len(vals) != 3 or not np.all(np.isfinite(vals)):
        raise InputError(f"--reference-point: expected x,y,z numbers, got {text!r}")
    return np.array(vals)


def read_sidecar(path_file: Path) -> Plan | None:
    """The ``plan.json`` beside the path file (None when there is none); InputError for a
    malformed file or key (the reference point, the release flag, its contact travel and
    segments, the trajectory's release samples, the moving body: the record's checks)."""
    plan = path_file.parent / "plan.json"
    return read_plan(plan) if plan.is_file() else None


def check_path(
    world: CollisionWorld,
    poses: np.ndarray,
    release: bool,
    clearance: float = 0.0,
    contact_travel: float = 0.0,
    release_segments: int = 1,
    progress_s: float = PROGRESS_S,
) -> dict[str, Any]:
    """Check the first pose for pieces wholly inside something (surface checks cannot see
    them, and every later pose inherits them), then every segment (those after the
    release keeping ``clearance`` mm); stop at the first failure. The release's first
    segment may touch for ``contact_travel`` mm. A repeated pose (a segment without
    motion, after the first) is skipped: it is the end of the segment before it. Every
    ``progress_s`` seconds a line says how far the check is. Returns a summary dict."""
    if note := surface_note(world):
        print(f"note: {note}; the first pose is not checked for pieces inside them")
    if overlaps := world.piece_overlaps(poses[0], VOLUME_TOL_MM3):
        reason = "; ".join(o.describe() for o in overlaps)
        return {"ok": False, "segment": 0, "pose": poses[0], "min_clearance": 0.0, "reason": reason}
    min_clear = float("inf")
    n_release = release_segments if release else 0
    total = len(poses) - 1
    t0 = next_report = time.perf_counter()
    next_report += progress_s
    for i in range(total):
        if (now := time.perf_counter()) >= next_report:
            next_report = now + progress_s
            print(
                f"progress: {i:,} of {total:,} segments certified ({100 * i / total:.1f} %), "
                f"{now - t0:.0f} s",
                flush=True,
            )
        a, b = poses[i], poses[i + 1]
        if i > 0 and np.array_equal(a, b):
            continue  # no motion: the pose is an end of the segments before it
        if i == 0 and release:
            rel = certify_release_motion(world, a, b, contact_travel)
            print(f"segment 0 (release): {_release_text(rel)}")
            if not rel["ok"]:
                return {
                    "ok": False,
                    "segment": 0,
                    "pose": a,
                    "min_clearance": 0.0,
                    "reason": rel["reason"],
                }
            continue
        margin = clearance if i >= n_release else 0.0
        check = world.motion_is_free(a, b, margin=margin)
        if not check.free:
            return {
                "ok": False,
                "segment": i,
                "pose": check.pose_collision,
                "s": check.s_collision,
                "min_clearance": 0.0,
                "reason": "collision or not certifiable"
                if margin == 0.0
                else f"closer than {margin:g} mm, or not certifiable",
            }
        if i >= n_release:
            min_clear = min(min_clear, check.min_clearance)
    return {"ok": True, "min_clearance": min_clear}


def _release_text(rel: dict[str, Any]) -> str:
    """One line on a release check: how it separates, then ok or the reason."""
    sep = rel.get("separation") or {}
    if rel["contact_travel_mm"] > 0.0:
        head = (
            f"touches for {rel['contact_travel_mm']:g} mm (max intersection volume "
            f"{sep.get('max_intersection_volume_mm3', 0.0):.3g} mm^3)"
        )
    elif sep.get("min_normal_speed") is not None:
        head = (
            f"{sep['touching']} touching of {sep['pairs']} feature pairs within "
            f"{sep['within_mm']:g} mm, smallest normal speed {sep['min_normal_speed']:.4g} "
            f"mm/mm, distance >= {sep['lower_bound_mm']:.3g} mm after {sep['first_part_mm']:g} mm"
        )
    else:
        head = f"{sep.get('pairs', 0)} feature pairs within {sep.get('within_mm', 0):g} mm"
    return f"{head}: {'ok' if rel['ok'] else rel['reason']}"


def read_poses(path_file: Path, max_rows: int = MAX_ROWS) -> tuple[np.ndarray, str, list[int]]:
    """The poses of a path or trajectory file (by its header), what its rows are, and the
    line of each pose in the file; InputError naming the file, row and column (the row
    limit's names ``--max-rows``)."""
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


def _read_ompl_path(path_file: Path, max_rows: int) -> tuple[np.ndarray, str, list[int]]:
    """An OMPL.app ``.path`` file under the same limits as ours (rows, size, coordinates)."""
    from geometry.formats.path_csv import check_positions, read_limited_text
    from geometry.omplapp import read_path_file

    text = read_limited_text(path_file, "path file", max_rows)  # the size limit
    lines = [i + 1 for i, ln in enumerate(text.splitlines()) if ln.split()]
    if len(lines) > max_rows:
        raise RowLimitError(
            f"{path_file}: {len(lines):,} states, more than the limit of {max_rows:,}", max_rows
        )
    poses = read_path_file(path_file)
    check_positions(poses, str(path_file), lines)
    return poses, "segments", lines


def build_world(
    args: argparse.Namespace,
    side: Plan,
    path_file: Path,
    poses: np.ndarray,
    lines: list[int] | None = None,
) -> CollisionWorld:
    """The world a path is checked in: the scene source (``--scene``, plan.json's, a
    ``.path`` file's cfg, build/scene.json) built with plan.json's world options (an
    OMPL.app cfg's own without a plan.json) and the reference point of ``--reference-point``
    or plan.json. InputError (before the world is built) for poses, a reference point or
    a clearance beyond ``SCENE_SIZES`` scene sizes (``check_within_scene``); ``lines``
    are the poses' rows in the file, for the message."""
    from dataclasses import replace

    from geometry.scene_sources import ROBOT, read_scene_source
    from geometry.world_options import WorldOptions, defaults_for_scene
    from planner.world_setup import world_from_source

    scene_path = Path(args.scene) if args.scene else default_scene(side, path_file)
    args.scene = str(scene_path)
    is_cfg = scene_path.suffix.lower() == ".cfg"
    record = side.extra.get("world")
    if record is not None:
        options = WorldOptions.from_json(record, f"{path_file.parent / 'plan.json'}: world")
    else:
        options = defaults_for_scene(scene_path)
    if args.reference_point:
        ref, ref_name = parse_point(args.reference_point), "--reference-point"
    else:
        ref = side.reference_point
        ref_name = f"{path_file.parent / 'plan.json'}: interpolation.reference_point"
    if ref is not None:
        try:
            options = replace(options, reference_point=tuple(float(c) for c in ref))
        except ValueError as exc:
            raise InputError(f"{ref_name}: {exc}") from None
    moving = args.moving or side.moving or (ROBOT if is_cfg else DEFAULT_MOVING)
    scene = read_scene_source(scene_path)
    local = options.reference_point_local()
    check_within_scene(scene, moving, poses, path_file, lines, local, ref_name, args.clearance_mm)
    return world_from_source(scene, moving, options, poses=poses, certify_backend=args.backend)


def scene_box(scene: SceneFile, moving: str) -> tuple[np.ndarray, np.ndarray, float]:
    """The world bounding box (lo, hi) of every body of ``scene`` at its placement (the
    moving body at its start) and its diagonal, the scene size (mm, at least 1)."""
    pts = []
    for b in scene.bodies:
        v = np.asarray(b.mesh.vertices, dtype=np.float64)
        pts.append(v @ b.placement[:3, :3].T + b.placement[:3, 3])
    allp = np.vstack(pts)
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    return lo, hi, max(float(np.linalg.norm(hi - lo)), 1.0)


def check_within_scene(
    scene: SceneFile,
    moving: str,
    poses: np.ndarray,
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

    lo, hi, size = scene_box(scene, moving)
    bound = SCENE_SIZES * size
    limit = f"the limit of {SCENE_SIZES:g} scene sizes ({bound:.6g} mm; scene size {size:.6g} mm)"
    if clearance_mm > bound:
        raise InputError(f"--clearance-mm: {clearance_mm:g} mm is beyond {limit}")
    v = np.asarray(moving_body(scene, moving).mesh.vertices, dtype=np.float64)
    vlo, vhi = v.min(axis=0), v.max(axis=0)
    if reference_point is None:
        ref = (vlo + vhi) / 2.0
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


def default_scene(side: Plan, path_file: Path) -> Path:
    """plan.json's scene (as render resolves it), else a ``.path`` file's ``.cfg`` of the
    same name beside it, else build/scene.json."""
    if side.scene:
        from render.inputs import resolve_scene

        return Path(os.path.normpath(resolve_scene(path_file.parent / "plan.json", side, None)))
    cfg = path_file.with_suffix(".cfg")
    if path_file.suffix.lower() == ".path" and cfg.is_file():
        return cfg
    return Path("build/scene.json")


def main(argv: list[str] | None = None) -> int:
    """Run the verification; return the exit code."""
    args = parse_args(argv)
    try:
        path_file = Path(args.path_file)
        poses, what, lines = read_poses(path_file, args.max_rows)
        side = read_sidecar(path_file) or Plan()
        world = build_world(args, side, path_file, poses, lines)
    except InputError as exc:
        print(f"verify: error: {exc}", file=sys.stderr)
        return 2
    release = side.release_segment
    travel = 0.0 if side.release is None else side.release.contact_travel_mm
    if release and travel > args.max_contact_travel_mm:
        print(
            f"NOT certified free: segment 0, the release states {travel:g} mm of contact "
            f"travel (more than --max-contact-travel-mm {args.max_contact_travel_mm:g})"
        )
        return 1
    release_segments = 1 if side.release is None else side.release.segments
    if what == "sample pairs":
        samples = None if side.trajectory is None else side.trajectory.release_samples
        release_segments = samples or 1
    t0 = time.perf_counter()
    ref_text = np.round(world.reference_point, 6).tolist()
    print(
        f"verifying {len(poses) - 1} {what} of {path_file} against {args.scene} "
        f"(moving {world.moving_name}, reference point {ref_text} mm, "
        f"backend {world.backend.name}, release segment: {release})"
    )
    if not np.allclose(poses[0], world.start_pose, atol=1e-9):
        print("note: the first pose is not the scene's start pose")
    out = check_path(world, poses, release, args.clearance_mm, travel, release_segments)
    dt = time.perf_counter() - t0
    if not out["ok"]:
        pose = np.asarray(out["pose"]).round(6).tolist()
        s = out.get("s")
        where = f" at s = {s:.6g}" if s is not None else ""
        print(
            f"NOT certified free: segment {out['segment']}{where}, pose {pose} "
            f"({out['reason']}) [{dt:.2f} s]"
        )
        return 1
    mc = out["min_clearance"]
    note = " (after the release, which starts touching)" if release else ""
    text = f"{mc:.4f} mm" if np.isfinite(mc) else "n/a"
    checked = np.unique(poses[1 if release else 0 :], axis=0)  # a repeated pose once
    vertex = min(world.clearance(p) for p in checked)
    print(
        f"certified free: min clearance {text} (certified lower bound at the checked "
        f"poses){note}; min exact clearance at the file's poses {vertex:.4f} mm "
        f"[{dt:.2f} s]"
    )
    return 0


if __name__ == "__main__":
    sys.exit(cli.run(main, "verify"))
