"""Pick interesting configurations on the trajectory: start, release, lift, tilt, clear, rest."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from geometry.pose import pose_to_matrix, quat_angle, reference_point_world
from render.inputs import Body, PlanOutputs, world_bounds

Array = NDArray[np.float64]


@dataclass(frozen=True)
class KeyPose:
    """A labelled configuration on the trajectory."""

    label: str
    t: float
    pose: Array


def case_body(outputs: PlanOutputs) -> Body:
    """The case: the static body named like 'case', else the one with the largest box."""
    statics = outputs.static_bodies
    for b in statics:
        if "case" in b.name.lower() or "housing" in b.name.lower():
            return b
    return max(statics, key=lambda b: float(np.prod(np.ptp(b.mesh.vertices, axis=0))))


def _moving_bounds(outputs: PlanOutputs, poses: Array) -> tuple[Array, Array]:
    mesh = outputs.moving_body.mesh
    try:
        pts = np.asarray(mesh.convex_hull.vertices)
    except Exception:  # degenerate hull: use every vertex
        pts = np.asarray(mesh.vertices)
    lo = np.empty((len(poses), 3))
    hi = np.empty((len(poses), 3))
    for i, p in enumerate(poses):
        m = pose_to_matrix(p)
        v = pts @ m[:3, :3].T + m[:3, 3]
        lo[i], hi[i] = v.min(axis=0), v.max(axis=0)
    return lo, hi


def key_poses(outputs: PlanOutputs, samples: int = 400) -> list[KeyPose]:
    """About six labelled poses along the trajectory, in time order, without duplicates.

    *release*: the end of the release segment (path waypoint 1) when the plan has one;
    *clear of the case*: the first time the moving body's box no longer overlaps the case's
    box; *tilt*: the largest turn from the start orientation before that; *lift*: half-way
    up (reference point height) between release and tilt; *at rest*: the goal.
    """
    ts = np.linspace(outputs.times[0], outputs.times[-1], samples)
    poses = outputs.poses_at(ts)
    ref = outputs.reference_point
    c = reference_point_world(poses, ref)
    theta = np.asarray(quat_angle(poses[:, 3:7], poses[0, 3:7]))
    last = samples - 1

    i_rel = 0
    if outputs.plan.release_segment and len(outputs.path) > 2:
        target = reference_point_world(outputs.path[1], ref)
        d = np.linalg.norm(c - target, axis=1)
        i_rel = int(np.argmin(d[: samples // 2 + 1]))

    case_lo, case_hi = world_bounds(case_body(outputs).mesh, case_body(outputs).placement)
    lo, hi = _moving_bounds(outputs, poses)
    disjoint = np.any((lo > case_hi) | (hi < case_lo), axis=1)
    after = np.flatnonzero(disjoint & (np.arange(samples) > i_rel))
    i_clear = int(after[0]) if len(after) else int(0.75 * last)
    i_clear = max(i_clear, min(i_rel + 3, last - 1))

    span = theta[i_rel : i_clear + 1]
    i_tilt = i_rel + int(np.argmax(span))
    tilt_label = "tilt" if span.max() > np.radians(5.0) else "withdraw"
    if i_clear - i_tilt < 0.15 * (i_clear - i_rel):  # still turning when it clears
        reached = np.flatnonzero(span >= 0.6 * span.max())
        i_tilt = i_rel + int(reached[0]) if len(reached) else (i_rel + i_clear) // 2

    rise = c[i_rel : i_tilt + 1, 2] - c[i_rel, 2]
    half = np.flatnonzero(rise >= 0.5 * rise.max()) if rise.max() > 1e-6 else np.array([], int)
    i_lift = i_rel + int(half[0]) if len(half) else (i_rel + i_tilt) // 2

    picks = [
        ("start", 0),
        ("release", i_rel),
        ("lift", i_lift),
        (tilt_label, i_tilt),
        ("clear of the case", i_clear),
        ("at rest", last),
    ]
    # Drop picks that come too soon after the previous one (the release is kept however
    # short: it is the point of the figure), and any pick that crowds the final rest pose.
    min_gap = max(2, samples // 60)
    kept: list[tuple[str, int]] = []
    for label, i in picks:
        if kept and i <= kept[-1][1]:
            continue
        if kept and label not in ("release", "at rest") and i - kept[-1][1] < min_gap:
            continue
        if label == "at rest":
            while len(kept) > 1 and kept[-1][0] != "release" and last - kept[-1][1] < min_gap:
                kept.pop()
        kept.append((label, i))
    return [KeyPose(label, float(ts[i]), poses[i]) for label, i in kept]
