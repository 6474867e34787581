"""The release: the motion out of the touching assembled start that leaves every contact
at once.

The assembled start touches (distance 0, intersection volume 0 mm^3); after that instant
every pose must have distance > 0 (sliding along a face is scratching). ``find_release``
lists the feature pairs within the target clearance of the start, solves the LP of
``geometry.collision.separation`` for the twist (rotations allowed) that leaves every touching pair
at first order with the best predicted clearance, and follows it, straight under the
standard interpolation, until the target clearance is reached. Should that straight move
stall (something else comes near first), it stops where the clearance peaks and a second
straight segment (the LP twist there, or a world translation) reaches the target from
that free pose.

``certify_release_motion`` is the proof, used by the search, the pipeline's final checks
and ``scripts.verify`` alike. For the motion's first ``FIRST_PART_MM`` of body-point
travel: the first-order argument (every listed pair's normal speeds and the concave lower
bound of ``geometry.collision.separation.lower_bound``, > 0 at the end of the first part, hence on
all of it) plus exact python-fcl distances > 0 at dense samples there, between the listed
triangles (everything else is farther than the first part can close). After the first
part: the standard certificate
(``CollisionWorld.motion_is_free``). A motion stated to touch for ``contact_travel_mm``
instead gets exact intersection volumes <= VOLUME_TOL_MM3 at dense samples of that travel
and the exact certificate from there on.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from geometry.collision.backends import FclBackend
from geometry.collision.certificate import certify_motion
from geometry.collision.separation import (
    GAP_TOL_MM,
    FeaturePairs,
    NearDistance,
    SeparationError,
    Twist,
    feature_pairs,
    lower_bound,
    normal_speeds,
    prove_separation,
    separating_twist,
)
from geometry.collision.world import CollisionWorld
from geometry.pose import displacement_bound, interpolate, reference_point_world

Array = NDArray[np.float64]

#: intersection volumes at or below this (mm^3) count as "touching, not penetrating"
VOLUME_TOL_MM3 = 1e-6
#: clearance (mm) the release reaches by default
TARGET_CLEARANCE_MM = 0.5
#: body-point travel (mm) shown to separate by the first-order argument; certified after
FIRST_PART_MM = 0.01
#: where the dense exact-distance samples sit, as fractions of the first part
DENSE_FRACTIONS = (1e-4, 1e-3, 1e-2, *(i / 20 for i in range(1, 21)))
#: horizon (mm) of the LP's predicted clearance (``geometry.collision.separation.separating_twist``)
LP_HORIZON_MM = 0.05
#: longest release segment searched (mm of body-point travel)
MAX_TRAVEL_MM = 20.0
#: a segment that misses the target clearance is tried this much longer
GROWTH = 1.25
#: a passing extent is bisected back towards the last failing one to this relative width
REFINE = 0.01
#: body-point spacing (mm) of the samples while a motion is stated (or found) to touch
CONTACT_SPACING_MM = 0.01
#: a release that cannot reach its target (a tight fit: the body sits less than the target
#: from a surface it does not touch, a peg in a close hole) ends at the best clearance
#: its first segment reaches when that is at least this fraction of the target
TIGHT_MIN_FRACTION = 0.02
#: world translations tried for the second segment after a stalled first one
AXES = {
    "+x": (1.0, 0.0, 0.0),
    "-x": (-1.0, 0.0, 0.0),
    "+y": (0.0, 1.0, 0.0),
    "-y": (0.0, -1.0, 0.0),
    "+z": (0.0, 0.0, 1.0),
    "-z": (0.0, 0.0, -1.0),
}


class ReleaseError(RuntimeError):
    """No motion leaves the start's contacts and reaches the target clearance."""


@dataclass(frozen=True)
class ReleaseSegment:
    """The release: ``waypoints`` start, [intermediate,] end; the first segment leaves
    every contact at once, the second (if any) starts free.

    ``twist``: the first segment's motion per mm of travel; ``distance_mm``: body-point
    travel (displacement bound) of all segments; ``contact_travel_mm``: travel while
    still touching (0: separating from the first instant); ``separation`` and
    ``certificate``: the proof of the first segment (``certify_release_motion``).
    """

    start: Array
    end: Array
    waypoints: tuple[Array, ...]
    twist: Twist | None
    distance_mm: float
    end_clearance_mm: float
    target_clearance_mm: float
    contact_travel_mm: float = 0.0
    separation: dict[str, Any] = field(default_factory=dict)
    certificate: dict[str, Any] = field(default_factory=dict)
    second: dict[str, Any] | None = None
    #: the target was out of reach (a tight fit): the release ends at its best clearance
    tight: bool = False

    @property
    def direction(self) -> str:
        """A one-line description of the separating motion."""
        return "none" if self.twist is None else self.twist.describe()

    def to_json(self) -> dict[str, Any]:
        """Return a JSON-ready dict of the release and its proof."""
        return {
            "start": np.asarray(self.start).tolist(),
            "end": np.asarray(self.end).tolist(),
            "waypoints": [np.asarray(p).tolist() for p in self.waypoints],
            "segments": len(self.waypoints) - 1,
            "direction": self.direction,
            "twist": None if self.twist is None else self.twist.to_json(),
            "distance_mm": self.distance_mm,
            "contact_travel_mm": self.contact_travel_mm,
            "end_clearance_mm": self.end_clearance_mm,
            "target_clearance_mm": self.target_clearance_mm,
            "separation": self.separation,
            "certificate": self.certificate,
            "second_segment": self.second,
            "tight_fit": self.tight,
            "verification": (
                "first part: every feature pair within the listed distance moves apart at "
                "first order (smallest normal speed > 0) and the concave lower bound on the "
                "distance is > 0 at its end, so on all of it; exact python-fcl distances > 0 "
                "at dense samples there; after it: the standard certificate"
            ),
        }


# ---------------------------------------------------------------------------------------
# the proof of one release motion


def certify_release_motion(
    world: CollisionWorld,
    start: ArrayLike,
    end: ArrayLike,
    contact_travel_mm: float = 0.0,
    first_part_mm: float = FIRST_PART_MM,
    eps_mm: float = TARGET_CLEARANCE_MM,
    pairs: FeaturePairs | None = None,
) -> dict[str, Any]:
    """Prove that the interpolated motion start -> end has distance > 0 to every obstacle
    at every pose after ``contact_travel_mm`` of body-point travel (mm), and no
    interpenetration before. Feature pairs within ``eps_mm`` of the start (or ``pairs``,
    listed there already) carry the first-order argument. Returns a JSON-ready dict:
    ``ok``, ``reason``, ``travel_mm``, ``separation`` (the argument and the dense
    samples) and ``certificate``.
    """
    a = np.asarray(start, dtype=np.float64)
    b = np.asarray(end, dtype=np.float64)
    travel = displacement_bound(a, b, world.reference_point, world.radius)
    out: dict[str, Any] = {
        "ok": False,
        "reason": "",
        "travel_mm": travel,
        "contact_travel_mm": float(contact_travel_mm),
    }
    if travel <= 0.0:
        out["reason"] = "zero-length motion"
        return out
    twist = Twist.of_motion(a, b, world.reference_point, world.radius)
    first = min(first_part_mm, travel)
    try:
        if pairs is None or pairs.eps_mm < 2.0 * first:
            pairs = feature_pairs(world, a, max(eps_mm, 2.0 * first))
    except SeparationError as exc:
        out["reason"] = str(exc)
        return out
    center = reference_point_world(a, world.reference_point)
    proof = prove_separation(pairs, twist, center, first)
    out["separation"] = proof
    if proof["ok"] and proof["contact_travel_mm"] <= contact_travel_mm * (1.0 + 1e-9) + 1e-12:
        speeds = normal_speeds(pairs, twist, center)
        dense = _dense_distances(
            world, a, b, travel, first, pairs, lambda t: lower_bound(pairs, speeds, twist, t)
        )
        proof["dense"] = dense
        out["contact_travel_mm"] = proof["contact_travel_mm"]
        if dense["reason"]:
            out["reason"] = dense["reason"]
            return out
        return _certify_rest(world, a, b, first / travel, out)
    if contact_travel_mm > 0.0:
        return _certify_after_contact(world, a, b, travel, float(contact_travel_mm), out)
    if proof["ok"]:
        out["reason"] = (
            f"touches for up to {proof['contact_travel_mm']:.3g} mm (a gap of "
            f"{-proof['start_bound_mm']:.3g} mm below 0 at the start), more than the stated 0 mm"
        )
        return out
    touched = measure_contact_travel(world, a, b, travel)
    out["measured_contact_travel_mm"] = touched
    speed = proof["min_normal_speed"]
    out["reason"] = (
        "does not leave every contact at once: smallest normal speed "
        + ("n/a" if speed is None else f"{speed:.3g}")
        + f" over {proof['touching']} touching feature pairs, lower bound "
        f"{proof['lower_bound_mm']:.3g} mm after {first:g} mm"
        + (f"; still touching at {touched:.4g} mm" if touched > 0 else "")
    )
    return out


def _dense_distances(
    world: CollisionWorld,
    a: Array,
    b: Array,
    travel: float,
    first: float,
    pairs: FeaturePairs,
    bound: Any,
) -> dict[str, Any]:
    """Exact python-fcl distances between the listed pairs' triangles at the
    DENSE_FRACTIONS of the first part (everything else stays >= reach - travel away): each
    must be > 0 and at least the proven ``bound(t)``."""
    near = NearDistance(world, pairs)
    rec: dict[str, Any] = {
        "samples": 0,
        "min_distance_mm": math.inf,
        "others_at_least_mm": pairs.reach_mm - first,
        "reason": "",
    }
    for frac in DENSE_FRACTIONS:
        t = first * frac
        d = near(interpolate(a, b, t / travel, world.reference_point))
        rec["samples"] += 1
        if d < bound(t) - 1e-9:
            rec["reason"] = f"exact distance {d:.6g} mm below the proven bound at {t:.3g} mm"
            break
        if bound(t) > 0.0:  # past the stated contact travel
            rec["min_distance_mm"] = min(rec["min_distance_mm"], d)
            if not d > 0.0:
                rec["reason"] = f"touching at {t:.3g} mm of travel (exact distance 0)"
                break
    return rec


def _certify_rest(
    world: CollisionWorld, a: Array, b: Array, s0: float, out: dict[str, Any]
) -> dict[str, Any]:
    """The standard certificate of the motion from parameter s0 to 1 (the world's backend,
    then exact python-fcl distances if that one cannot decide so close to contact)."""
    p0 = interpolate(a, b, s0, world.reference_point) if s0 > 0.0 else a
    check = world.motion_is_free(p0, b)
    backend = world.backend.name
    if not check.free:
        check = certify_motion(world, p0, b, backend=FclBackend(world), method="advance")
        backend = "fcl"
    out["certificate"] = {
        "from_mm": s0 * out["travel_mm"],
        "to_mm": out["travel_mm"],
        "backend": backend,
        "free": check.free,
        "min_clearance_mm": check.min_clearance if check.free else 0.0,
        "queries": check.distance_queries,
    }
    if not check.free:
        s = s0 + (1.0 - s0) * float(check.s_collision or 0.0)
        out["reason"] = (
            f"not certified free after the first part (at {s * out['travel_mm']:.4g} mm)"
        )
        return out
    out["ok"] = True
    return out


def _certify_after_contact(
    world: CollisionWorld, a: Array, b: Array, travel: float, contact: float, out: dict[str, Any]
) -> dict[str, Any]:
    """A motion stated to touch for ``contact`` mm: no interpenetration at samples of that
    travel, distance > 0 at its end, the exact certificate from there on."""
    contact = min(contact, travel)
    spacing = min(CONTACT_SPACING_MM, contact / 10.0)
    n = max(1, math.ceil(contact / spacing))
    worst = 0.0
    for i in range(n + 1):
        pose = interpolate(a, b, contact * i / n / travel, world.reference_point)
        if not world.is_free(pose):
            worst = max(worst, world.penetrating_volume(pose))
            if worst > VOLUME_TOL_MM3:
                out["reason"] = f"interpenetration {worst:.3g} mm^3 at {contact * i / n:.4g} mm"
                return out
    out["separation"] = {"contact_samples": n + 1, "max_intersection_volume_mm3": worst}
    s0 = contact / travel
    if not world.is_free(interpolate(a, b, s0, world.reference_point)):
        out["reason"] = f"still touching after the stated contact travel of {contact:g} mm"
        return out
    return _certify_rest(world, a, b, s0, out)


def measure_contact_travel(
    world: CollisionWorld, a: Array, b: Array, travel: float, limit: int = 2000
) -> float:
    """Body-point travel (mm) along a -> b up to which it is seen touching: the last sample
    in contact before the first free one, sampled every CONTACT_SPACING_MM (at most
    ``limit`` samples; ``travel`` if none is free)."""
    n = min(limit, max(1, math.ceil(travel / CONTACT_SPACING_MM)))
    for i in range(1, n + 1):
        if world.is_free(interpolate(a, b, i / n, world.reference_point)):
            return travel * (i - 1) / n
    return travel


# ---------------------------------------------------------------------------------------
# the search


def find_release(
    world: CollisionWorld,
    start_pose: ArrayLike | None = None,
    target_clearance_mm: float = TARGET_CLEARANCE_MM,
    max_travel_mm: float = MAX_TRAVEL_MM,
    rotation: bool = True,
    first_part_mm: float = FIRST_PART_MM,
) -> ReleaseSegment:
    """Return a release from ``start_pose`` (default: the world's start) that leaves every
    contact at once and ends at clearance >= ``target_clearance_mm`` (mm), within
    ``max_travel_mm`` of body-point travel per segment; ``rotation=False`` allows
    translations only. A start already that clear gets a zero-length release. Raises
    ReleaseError when no twist separates or the target cannot be reached.
    """
    start = np.asarray(world.start_pose if start_pose is None else start_pose, float)
    target = float(target_clearance_mm)
    if world.is_free(start) and (d0 := world.clearance(start)) >= target:
        return ReleaseSegment(start.copy(), start.copy(), (start.copy(),), None, 0.0, d0, target)
    center = reference_point_world(start, world.reference_point)
    try:
        pairs = feature_pairs(world, start, max(target, 2.0 * first_part_mm))
    except SeparationError as exc:
        raise ReleaseError(str(exc)) from None
    found = separating_twist(pairs, center, world.radius, LP_HORIZON_MM, rotation)
    if found is None:
        raise ReleaseError(
            f"no rigid motion leaves all {int(pairs.touching.sum())} touching feature pairs "
            "at once (the contacts lock the body at first order)"
        )
    twist = found[0]
    speeds = normal_speeds(pairs, twist, center)
    rate = float(speeds[pairs.gaps <= GAP_TOL_MM].min()) if pairs.touching.any() else 1.0
    guess = target * (1.0 + 1e-3) / max(rate, 1e-3)
    travel = _reach(world, start, twist, target, guess, max_travel_mm)
    second = None
    tight: float | None = None  # a tight fit: the clearance its release ends at
    if travel is None:  # the straight move stalls: stop at its best pose, then a second one
        travel = _best_travel(world, start, twist, first_part_mm, max_travel_mm)
        mid = twist.pose(start, world.reference_point, travel)
        second = _second_segment(world, mid, target, max_travel_mm, rotation)
        if second is None:  # a tight fit: end at the best pose if it is clear enough
            best = world.clearance(mid)
            if not best >= TIGHT_MIN_FRACTION * target:
                raise ReleaseError(
                    f"the separating motion ({twist.describe()}) stalls at {best:.3g} mm "
                    f"clearance and no second straight segment reaches {target:g} mm "
                    f"clearance within {max_travel_mm:g} mm"
                )
            tight = best
    first_end = twist.pose(start, world.reference_point, travel)
    # the proof states the contact travel (0 unless rounding left a gap just below 0)
    check = certify_release_motion(
        world, start, first_end, first_part_mm, first_part_mm, target, pairs
    )
    if not check["ok"]:
        raise ReleaseError(f"the separating motion ({twist.describe()}) {check['reason']}")
    waypoints = (start.copy(), first_end) + (() if second is None else (second["end"],))
    end = waypoints[-1]
    total = travel + (0.0 if second is None else second["travel_mm"])
    return ReleaseSegment(
        start=start.copy(),
        end=end,
        waypoints=waypoints,
        twist=twist,
        distance_mm=total,
        end_clearance_mm=world.clearance(end) if tight is None else tight,
        target_clearance_mm=target,
        contact_travel_mm=check["contact_travel_mm"],
        separation=check["separation"],
        certificate=check["certificate"],
        second=None if second is None else {k: v for k, v in second.items() if k != "end"},
        tight=tight is not None,
    )


def _reach(
    world: CollisionWorld,
    start: Array,
    twist: Twist,
    target: float,
    guess: float,
    limit: float,
) -> float | None:
    """The travel (mm) along ``twist`` from ``start`` whose pose is at least ``target`` mm
    from everything (the backend's threshold test, its slack added): ``guess`` grown by
    GROWTH until it passes (None past ``limit``), then bisected back towards the last
    failing extent (to within REFINE)."""
    ref = world.reference_point
    delta = target + float(getattr(world.backend, "slack_mm", 0.0))

    def clear(t: float) -> bool:
        return world.is_clear_by(twist.pose(start, ref, t), delta)

    lo, t = 0.0, max(guess, 1e-6)
    while not clear(t):
        lo, t = t, t * GROWTH
        if t > limit:
            return None
    while lo > 0.0 and t - lo > REFINE * t:
        mid = (lo + t) / 2.0
        lo, t = (lo, mid) if clear(mid) else (mid, t)
    return t


def _best_travel(
    world: CollisionWorld, start: Array, twist: Twist, first: float, limit: float
) -> float:
    """The travel, among first·2^k up to ``limit``, with the largest exact clearance."""
    ref = world.reference_point
    ts = [first * 2.0**k for k in range(1, 64) if first * 2.0**k <= limit]
    ds = [world.clearance(twist.pose(start, ref, t)) for t in ts]
    return ts[int(np.argmax(ds))]


def _second_segment(
    world: CollisionWorld, mid: Array, target: float, limit: float, rotation: bool
) -> dict[str, Any] | None:
    """A certified straight segment from the free pose ``mid`` to clearance >= target: the
    LP twist at ``mid`` and the world translations, shortest first. Returns {"end",
    "direction", "travel_mm", "start_clearance_mm"} or None."""
    ref = world.reference_point
    center = reference_point_world(mid, ref)
    d_mid = world.clearance(mid)
    options: list[tuple[str, Twist]] = []
    found = separating_twist(
        feature_pairs(world, mid, target), center, world.radius, target, rotation
    )
    if found is not None:
        options.append(("lp", found[0]))
    for name, vec in AXES.items():
        options.append((name, Twist(np.asarray(vec), np.zeros(3), world.radius)))
    reached = []
    for name, tw in options:
        t = _reach(world, mid, tw, target, max(target - d_mid, 1e-3) * (1.0 + 1e-3), limit)
        if t is not None:
            reached.append((t, name, tw))
    for t, name, tw in sorted(reached, key=lambda r: r[0]):
        end = tw.pose(mid, ref, t)
        if world.motion_is_free(mid, end).free:
            return {
                "end": end,
                "direction": name if name != "lp" else tw.describe(),
                "travel_mm": t,
                "start_clearance_mm": d_mid,
            }
    return None
