"""The release segment: the smallest explicit motion out of a touching start pose.

The assembled start touches (distance 0, intersection volume 0 mm^3). ``find_release``
tries small straight motions from the exact start: translations along +-x, +-y, +-z
(world) and a roll (+-) about the body's axis (local z through the local origin by
default), and for each finds the shortest one whose end pose has clearance at least
``target_clearance_mm``. The search is exact by Lipschitz stepping: clearance changes
by at most the body-point displacement, so from a pose with clearance d no shorter
motion than (target - d) / (displacement per unit) can reach the target.

Reachable candidates are then verified, shortest first, along the standard
interpolation (``geometry.pose.interpolate``) from the start to the end pose
(``verify_release_motion``): poses are sampled densely (every ``SAMPLE_SPACING_MM`` of
body-point displacement, plus 1e-6..1e-3 mm from the start); every sample FCL reports
in contact must have exact intersection volume <= ``VOLUME_TOL_MM3`` (manifold3d
booleans), and every run of free samples is certified free (exact python-fcl distances,
conservative advancement). So the motion may slide along touching faces (the SM-465 lift slides on
the coplanar gear faces at x = 6 mm for about 4.4 mm) but is never seen to interpenetrate;
only the gaps between a contact sample and its free neighbour (one sample spacing) are
sampled rather than certified. The first candidate that verifies is returned.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from geometry.certify import FclBackend, certify_motion
from geometry.pose import (
    displacement_bound,
    interpolate,
    pose_from_reference,
    quat_multiply,
    quat_to_matrix,
    reference_point_world,
)

if TYPE_CHECKING:
    from geometry.collision import CollisionWorld

Array = NDArray[np.float64]

#: intersection volumes at or below this (mm^3) count as "touching, not penetrating"
VOLUME_TOL_MM3 = 1e-6
#: body-point displacements (mm) sampled between the touching start and the certified rest
NEAR_START_MM = (1e-6, 1e-5, 1e-4, 1e-3)
#: clearance queries allowed per candidate direction in the search
MAX_SEARCH_STEPS = 1000
#: body-point spacing (mm) of the dense samples along a release motion
SAMPLE_SPACING_MM = 0.01

TRANSLATIONS = {
    "+x": (1, 0, 0),
    "-x": (-1, 0, 0),
    "+y": (0, 1, 0),
    "-y": (0, -1, 0),
    "+z": (0, 0, 1),
    "-z": (0, 0, -1),
}


class ReleaseError(RuntimeError):
    """No candidate motion releases the start within the search limits."""


@dataclass(frozen=True)
class ReleaseSegment:
    """The release motion start -> end (poses), touching but never interpenetrating.

    ``direction``: "+x".."-z" (world translation) or "roll+"/"roll-" (about the body
    axis); ``distance_mm``: largest body-point displacement (translation length, or
    roll angle times the largest vertex distance from the axis);
    ``angle_rad``: the roll angle (0 for translations).
    """

    start: Array
    end: Array
    direction: str
    distance_mm: float
    max_intersection_volume_mm3: float
    end_clearance_mm: float
    angle_rad: float = 0.0
    translation_mm: float = 0.0
    first_free_mm: float = 0.0
    volume_checks: int = 0
    samples: int = 0
    contact_samples: int = 0
    sample_spacing_mm: float = 0.0
    target_clearance_mm: float = 0.0
    candidates: list[dict[str, Any]] = field(default_factory=list)

    def to_json(self) -> dict[str, Any]:
        """Return a JSON-ready dict of the segment and how it was verified."""
        return {
            "start": np.asarray(self.start).tolist(),
            "end": np.asarray(self.end).tolist(),
            "direction": self.direction,
            "distance_mm": self.distance_mm,
            "translation_mm": self.translation_mm,
            "angle_rad": self.angle_rad,
            "max_intersection_volume_mm3": self.max_intersection_volume_mm3,
            "end_clearance_mm": self.end_clearance_mm,
            "target_clearance_mm": self.target_clearance_mm,
            "first_free_mm": self.first_free_mm,
            "volume_checks": self.volume_checks,
            "samples": self.samples,
            "contact_samples": self.contact_samples,
            "sample_spacing_mm": self.sample_spacing_mm,
            "verification": (
                f"poses sampled every {self.sample_spacing_mm} mm of body-point displacement "
                "(plus 1e-6..1e-3 mm from the start); exact intersection volume "
                "(manifold3d) <= 1e-6 mm^3 at every sample in contact; every run of free "
                "samples certified free (python-fcl exact distances, conservative advancement)"
            ),
            "candidates": self.candidates,
        }


# ---------------------------------------------------------------------------------------
# candidate motions


def _translated(start: Array, direction: Array, t: float) -> Array:
    pose = start.copy()
    pose[:3] += direction * t
    return pose


def _rolled(start: Array, axis_point: Array, axis_dir: Array, angle: float) -> Array:
    """Start pose turned by ``angle`` (rad) about the local axis (point, unit direction)."""
    rot = quat_to_matrix(start[3:7])
    w_dir = rot @ axis_dir
    w_point = reference_point_world(start, axis_point)
    q = np.concatenate([[math.cos(angle / 2)], math.sin(angle / 2) * w_dir])
    new_q = quat_multiply(q, start[3:7])
    # the axis point stays put: pose whose local axis_point sits at w_point
    return pose_from_reference(w_point, new_q / np.linalg.norm(new_q), axis_point)


def _axis_radius(world: CollisionWorld, axis_point: Array, axis_dir: Array) -> float:
    """Largest distance (mm) of a body vertex from the local axis line."""
    v = world.moving_mesh.vertices - axis_point
    along = v @ axis_dir
    return float(np.linalg.norm(v - np.outer(along, axis_dir), axis=1).max())


def _first_reaching(
    clear: Any,
    pose_at: Any,
    rate: float,
    target: float,
    limit: float,
    max_steps: int = MAX_SEARCH_STEPS,
) -> tuple[float, float] | None:
    """Smallest t in [0, limit] with clearance(pose_at(t)) >= target, by Lipschitz steps
    (clearance changes by at most ``rate`` mm per unit t). Returns (t, clearance), or None
    when the limit or ``max_steps`` clearance queries are exhausted."""
    t = 0.0
    for _ in range(max_steps):
        if t > limit:
            return None
        d = clear(pose_at(t))
        if d >= target:
            return t, d
        t += max((target - d) / rate, 1e-9)
    return None


# ---------------------------------------------------------------------------------------
# verification of one candidate


def verify_release_motion(
    world: CollisionWorld, start: ArrayLike, end: ArrayLike, spacing_mm: float = SAMPLE_SPACING_MM
) -> dict[str, Any]:
    """Check the standard-interpolation motion start -> end for a release segment.

    Poses are sampled so that no body point moves more than ``spacing_mm`` between
    neighbours, plus the near-start displacements ``NEAR_START_MM``. Every sample FCL
    reports in contact must have exact intersection volume <= VOLUME_TOL_MM3; every run
    of consecutive free samples is certified free between its first and last sample.
    Returns {"ok", "max_volume_mm3", "volume_checks", "samples", "contact_samples",
    "first_free_mm", "reason"}.
    """
    a = np.asarray(start, dtype=np.float64)
    b = np.asarray(end, dtype=np.float64)
    bound = displacement_bound(a, b, world.reference_point, world.radius)
    out: dict[str, Any] = {
        "ok": False,
        "max_volume_mm3": 0.0,
        "volume_checks": 0,
        "samples": 0,
        "contact_samples": 0,
        "first_free_mm": None,
        "reason": "",
    }
    if bound == 0.0:
        out["reason"] = "zero-length motion"
        return out
    n = max(1, math.ceil(bound / spacing_mm))
    grid = {i / n for i in range(n + 1)} | {d / bound for d in NEAR_START_MM if d < bound}
    run: list[float] = []
    for s in sorted(grid):
        pose = interpolate(a, b, s, world.reference_point) if s > 0 else a
        out["samples"] += 1
        if world.is_free(pose):
            if out["first_free_mm"] is None:
                out["first_free_mm"] = s * bound
            run.append(s)
            continue
        if not _certify_run(world, a, b, run, out):
            return out
        run = []
        out["contact_samples"] += 1
        if not _volume_ok(world, pose, s, out):
            return out
    if not run or run[-1] != 1.0:
        out["reason"] = "still in contact at the end"
        return out
    out["ok"] = _certify_run(world, a, b, run, out)
    return out


def _volume_ok(world: CollisionWorld, pose: Array, s: float, out: dict[str, Any]) -> bool:
    vol = world.penetrating_volume(pose)
    out["volume_checks"] += 1
    out["max_volume_mm3"] = max(out["max_volume_mm3"], vol)
    if vol > VOLUME_TOL_MM3:
        out["reason"] = f"interpenetration {vol:.3g} mm^3 at s = {s:.6g}"
        return False
    return True


def _certify_run(
    world: CollisionWorld, a: Array, b: Array, run: list[float], out: dict[str, Any]
) -> bool:
    """Certify the sub-motion between the first and last sample of a free run."""
    if len(run) < 2:
        return True
    p0 = interpolate(a, b, run[0], world.reference_point)
    p1 = interpolate(a, b, run[-1], world.reference_point)
    # exact distances (python-fcl, no verdict slack): the run may start micrometres from
    # the contact, where a threshold backend's tolerance would stop the certificate
    check = certify_motion(world, p0, p1, backend=FclBackend(world), method="advance")
    if not check.free:
        s_fail = run[0] + (run[-1] - run[0]) * float(check.s_collision or 0.0)
        out["reason"] = f"not certified free at s = {s_fail:.6g}"
    return check.free


# ---------------------------------------------------------------------------------------
# the search


def find_release(
    world: CollisionWorld,
    start_pose: ArrayLike | None = None,
    target_clearance_mm: float = 0.5,
    max_translation_mm: float = 20.0,
    max_roll_rad: float = math.radians(20.0),
    roll_axis_local: tuple[ArrayLike, ArrayLike] = ((0.0, 0.0, 0.0), (0.0, 0.0, 1.0)),
    spacing_mm: float = SAMPLE_SPACING_MM,
) -> ReleaseSegment:
    """Return the smallest verified release motion from ``start_pose`` (default: the
    world's start) to a pose with clearance >= ``target_clearance_mm`` (mm).

    Candidates: world translations +-x, +-y, +-z up to ``max_translation_mm`` and rolls
    +- about ``roll_axis_local`` (local point, local direction) up to ``max_roll_rad``.
    If the start is already at the target clearance, a zero-length segment is returned.
    Candidates are verified (``verify_release_motion`` at ``spacing_mm``) shortest first.
    Raises ReleaseError if no candidate verifies.
    """
    start = np.asarray(world.start_pose if start_pose is None else start_pose, float)
    d0 = world.clearance(start)
    if d0 >= target_clearance_mm:
        return ReleaseSegment(
            start.copy(),
            start.copy(),
            "none",
            0.0,
            0.0,
            d0,
            target_clearance_mm=target_clearance_mm,
        )
    found = [
        _reach(world, *c, target_clearance_mm)
        for c in _candidates(world, start, max_translation_mm, max_roll_rad, roll_axis_local)
    ]
    for rec in sorted((f for f in found if "end" in f), key=lambda f: f["distance_mm"]):
        check = verify_release_motion(world, start, rec["end"], spacing_mm)
        rec.update(
            ok=check["ok"],
            reason=check["reason"],
            **{
                k: check[k]
                for k in (
                    "max_volume_mm3",
                    "volume_checks",
                    "samples",
                    "contact_samples",
                    "first_free_mm",
                )
            },
        )
        if rec["ok"]:
            return _segment(start, rec, found, target_clearance_mm, spacing_mm)
    raise ReleaseError(
        f"no release motion reaches {target_clearance_mm} mm clearance: "
        + "; ".join(f"{f['direction']}: {f['reason']}" for f in found)
    )


def _segment(
    start: Array, rec: dict[str, Any], found: list[dict[str, Any]], target: float, spacing_mm: float
) -> ReleaseSegment:
    table = [{k: v for k, v in f.items() if k != "end"} for f in found]
    return ReleaseSegment(
        start=start.copy(),
        end=rec["end"],
        direction=rec["direction"],
        distance_mm=rec["distance_mm"],
        max_intersection_volume_mm3=rec["max_volume_mm3"],
        end_clearance_mm=rec["end_clearance_mm"],
        angle_rad=rec["angle_rad"],
        translation_mm=rec["translation_mm"],
        first_free_mm=rec["first_free_mm"],
        volume_checks=rec["volume_checks"],
        samples=rec["samples"],
        contact_samples=rec["contact_samples"],
        sample_spacing_mm=spacing_mm,
        target_clearance_mm=target,
        candidates=table,
    )


def _candidates(
    world: CollisionWorld,
    start: Array,
    max_t: float,
    max_roll: float,
    axis: tuple[ArrayLike, ArrayLike],
) -> list[tuple[Any, ...]]:
    out: list[tuple[Any, ...]] = []
    for name, vec in TRANSLATIONS.items():
        d = np.asarray(vec, dtype=np.float64)
        out.append((name, lambda t, d=d: _translated(start, d, t), 1.0, max_t, "t"))
    point = np.asarray(axis[0], dtype=np.float64)
    direction = np.asarray(axis[1], dtype=np.float64)
    direction = direction / np.linalg.norm(direction)
    rate = _axis_radius(world, point, direction)
    for name, sign in (("roll+", 1.0), ("roll-", -1.0)):
        out.append(
            (name, lambda a, sg=sign: _rolled(start, point, direction, sg * a), rate, max_roll, "r")
        )
    return out


def _reach(
    world: CollisionWorld,
    name: str,
    pose_at: Any,
    rate: float,
    limit: float,
    kind: str,
    target: float,
) -> dict[str, Any]:
    """Shortest extent of one candidate motion that reaches the target clearance."""
    rec: dict[str, Any] = {"direction": name, "ok": False, "reason": "not verified"}
    hit = _first_reaching(world.clearance, pose_at, rate, target, limit)
    if hit is None:
        rec["reason"] = (
            f"clearance {target} mm not reached within {limit:.4g} "
            f"({'mm' if kind == 't' else 'rad'}) or {MAX_SEARCH_STEPS} steps"
        )
        return rec
    t, d = hit
    rec.update(
        end=pose_at(t),
        distance_mm=t * rate,
        end_clearance_mm=d,
        translation_mm=t if kind == "t" else 0.0,
        angle_rad=t if kind == "r" else 0.0,
    )
    return rec
