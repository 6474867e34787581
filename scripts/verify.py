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

The rules and checks are ``planner.verification``'s (the library's ``verify``); this
command parses the options, prints what the library reports and returns the exit code.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from geometry.collision import DEFAULT_MOVING, FIRST_PART_MM
from geometry.errors import InputError
from planner.verification import (
    MAX_ROWS,
    PROGRESS_S,
    SCENE_SIZES,
    Progress,
    ReleaseChecked,
    Report,
    Verification,
    VerifyInput,
    prepare,
    run_checks,
)
from scripts import cli

__all__ = ["MAX_ROWS", "PROGRESS_S", "SCENE_SIZES", "main", "parse_args", "report"]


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


def parse_point(text: str) -> tuple[float, float, float]:
    """Parse ``x,y,z`` (mm); InputError naming the option otherwise."""
    try:
        vals = [float(v) for v in text.split(",")]
    except ValueError:
        vals = []
    if len(vals) != 3 or not np.all(np.isfinite(vals)):
        raise InputError(f"--reference-point: expected x,y,z numbers, got {text!r}")
    return (vals[0], vals[1], vals[2])


def report(event: Report) -> None:
    """Print what the library reports while it checks: the line saying what is checked
    (and its notes), the release's line, progress lines."""
    if isinstance(event, VerifyInput):
        world = event.world
        ref_text = np.round(world.reference_point, 6).tolist()
        print(
            f"verifying {len(event.poses) - 1} {event.what} of {event.path_file} against "
            f"{event.scene} (moving {world.moving_name}, reference point {ref_text} mm, "
            f"backend {world.backend.name}, release segment: {event.release})"
        )
        for note in event.notes:
            print(f"note: {note}")
    elif isinstance(event, ReleaseChecked):
        print(f"segment 0 (release): {_release_text(event.record)}")
    elif isinstance(event, Progress):
        print(
            f"progress: {event.done:,} of {event.total:,} segments certified "
            f"({100 * event.done / event.total:.1f} %), {event.elapsed_s:.0f} s",
            flush=True,
        )


def _release_text(rel: dict) -> str:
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


def verdict(out: Verification, release: bool) -> str:
    """The last line: certified free with the clearances, or the first failure."""
    dt = f"[{out.elapsed_s:.2f} s]"
    if not out.ok:
        if out.pose is None:  # refused before any motion was checked
            return f"NOT certified free: segment {out.segment}, {out.reason}"
        pose = np.asarray(out.pose).round(6).tolist()
        where = f" at s = {out.s:.6g}" if out.s is not None else ""
        return f"NOT certified free: segment {out.segment}{where}, pose {pose} ({out.reason}) {dt}"
    mc = out.min_clearance_mm
    note = " (after the release, which starts touching)" if release else ""
    text = f"{mc:.4f} mm" if np.isfinite(mc) else "n/a"
    return (
        f"certified free: min clearance {text} (certified lower bound at the checked "
        f"poses){note}; min exact clearance at the file's poses "
        f"{out.min_exact_clearance_mm:.4f} mm {dt}"
    )


def main(argv: list[str] | None = None) -> int:
    """Run the verification; return the exit code (0 certified free, 1 not, 2 bad input)."""
    args = parse_args(argv)
    job = prepare(
        Path(args.path_file),
        scene=args.scene,
        moving=args.moving,
        reference_point=parse_point(args.reference_point) if args.reference_point else None,
        backend=args.backend,
        clearance_mm=args.clearance_mm,
        max_rows=args.max_rows,
    )
    out = run_checks(job, args.clearance_mm, args.max_contact_travel_mm, report, PROGRESS_S)
    print(verdict(out, job.release))
    return 0 if out.ok else 1


def entry(argv: list[str] | None = None) -> int:
    """The command as ``python -m scripts.verify`` runs it: ``main`` with ``cli.run``'s
    one-line exits (what the fuzz harness calls too)."""
    return cli.run(main, "verify", argv)


if __name__ == "__main__":
    sys.exit(entry())
