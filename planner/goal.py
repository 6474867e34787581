"""The goal: the moving body at rest on the workbench beside the case, plus its approach pose.

The resting orientation is the most probable of trimesh's ``compute_stable_poses`` (the
body's convex hull on a plane, centre of mass over the support). For a body of several
disjoint pieces that is the hull of all of them, and the centre of mass of all of them
(it may lie between the pieces): they rest together, as one rigid body. It is turned about the
vertical so that the body's footprint is narrowest across the chosen side wall (a shaft
lies parallel to the wall), its reference point put ``distance`` mm outside that wall (by
default its reach toward the wall plus a tenth of its length), and
lowered until its lowest vertex is ``gap`` mm above the bench: free, and resting within
1 mm. The approach pose is the same pose lifted ``approach_height`` mm; the path's last
segment is the vertical set-down from the approach to the goal.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh
from numpy.typing import ArrayLike, NDArray

from geometry import pose as P
from geometry.schema import MAX_LENGTH_MM, Choice, Number, check_fields, option
from planner.bounds import body_length

__all__ = [
    "GoalSpec",
    "approach_height",
    "approach_pose",
    "goal_pose",
    "is_statically_stable",
    "rest_orientation",
]

SIDES = ("+y", "-y", "+x", "-x")


@dataclass(frozen=True)
class GoalSpec:
    """Where the body rests (``[goal]`` of a problem file without an explicit pose): which
    wall of the static bodies' box, how far outside it, the gap above the bench, each
    option declared once (``geometry.schema``)."""

    side: str = option(
        "side", "+y", Choice(SIDES), help="the wall of the static bodies' box the body rests beside"
    )
    distance: float | None = option(
        "distance_mm",
        None,
        Number(0.0, MAX_LENGTH_MM, lo_open=True),
        unit="mm",
        help="from the reference point to the wall's outer face",
        none_means="the body's reach toward the wall plus a tenth of its length (clear "
        "of the wall, inside the default bounds)",
    )
    gap: float = option(
        "gap_mm",
        0.5,
        Number(0.0, 1.0, lo_open=True),
        unit="mm",
        help="the body's lowest point above the bench (resting within 1 mm)",
    )
    approach_height: float | None = option(
        "approach_height_mm",
        None,
        Number(0.0, MAX_LENGTH_MM, lo_open=True),
        unit="mm",
        help="length of the vertical set-down that ends the path",
        none_means="half the room above the rest pose inside the bounds (by default the "
        "static bodies' top plus the body's length), at most 300 mm",
    )
    yaw_step_deg: float = option(
        "yaw_step_deg",
        1.0,
        Number(0.01, 360.0),
        unit="deg",
        help="spacing of the turns about the vertical tried for the narrowest footprint",
    )

    def __post_init__(self) -> None:
        check_fields(self)


def rest_orientation(mesh: trimesh.Trimesh) -> tuple[NDArray[np.float64], float]:
    """The most probable stable resting transform (4x4, body on z = 0) and its probability."""
    transforms, probs = trimesh.poses.compute_stable_poses(mesh, n_samples=1, sigma=0.0)
    k = int(np.argmax(probs))
    return np.asarray(transforms[k], dtype=np.float64), float(probs[k])


def is_statically_stable(mesh: trimesh.Trimesh, pose: ArrayLike, tol: float = 1e-3) -> bool:
    """True when the body at ``pose`` rests stably on a horizontal plane under its lowest point.

    The centre of mass must project inside the convex support polygon formed by the hull
    vertices within ``tol`` mm of the lowest point.
    """
    hull = mesh.convex_hull
    v = P.transform_points(pose, hull.vertices)
    com = P.transform_points(pose, mesh.center_mass[None, :])[0]
    support = v[v[:, 2] <= v[:, 2].min() + tol][:, :2]
    if len(support) < 3:
        return False
    try:
        from scipy.spatial import ConvexHull, QhullError

        ch = ConvexHull(support)
    except (QhullError, ValueError):
        return False
    # Inside (with a small margin) when every facet inequality holds.
    return bool(np.all(ch.equations[:, :2] @ com[:2] + ch.equations[:, 2] <= 1e-9))


def goal_pose(
    mesh: trimesh.Trimesh,
    ref: ArrayLike,
    case_lo: ArrayLike,
    case_hi: ArrayLike,
    bench_z: float,
    spec: GoalSpec = GoalSpec(),
    prefer: ArrayLike | None = None,
) -> NDArray[np.float64]:
    """The goal pose (7,): at rest on the bench ``spec.distance`` mm outside the case's wall.

    Among the turns about the vertical that make the footprint narrowest across the wall
    (a shaft parallel to it, pointing either way), the one nearest to the orientation
    ``prefer`` (a quaternion, e.g. the start's) is taken, so the body is not turned end over
    end for nothing.
    """
    ref = np.asarray(ref, dtype=np.float64)
    case_lo = np.asarray(case_lo, dtype=np.float64)
    case_hi = np.asarray(case_hi, dtype=np.float64)
    t_rest, _ = rest_orientation(mesh)
    hull_v = np.asarray(mesh.convex_hull.vertices, dtype=np.float64)
    rest_v = hull_v @ t_rest[:3, :3].T
    axis = 1 if spec.side[1] == "y" else 0
    yaws = np.radians(np.arange(0.0, 360.0, spec.yaw_step_deg))
    widths = []
    for yaw in yaws:
        c, s = np.cos(yaw), np.sin(yaw)
        coord = (
            (s * rest_v[:, 0] + c * rest_v[:, 1])
            if axis == 1
            else (c * rest_v[:, 0] - s * rest_v[:, 1])
        )
        widths.append(float(coord.max() - coord.min()))
    w = np.array(widths)
    best = np.flatnonzero(w <= w.min() + 1e-6)

    def rot_of(yaw: float) -> NDArray[np.float64]:
        rz = np.array(
            [[np.cos(yaw), -np.sin(yaw), 0.0], [np.sin(yaw), np.cos(yaw), 0.0], [0.0, 0.0, 1.0]]
        )
        return rz @ t_rest[:3, :3]

    if prefer is None:
        k = int(best[0])
    else:
        pq = np.asarray(prefer, dtype=np.float64)
        k = int(
            min(
                best,
                key=lambda i: (float(P.quat_angle(P.matrix_to_quat(rot_of(yaws[i])), pq)), int(i)),
            )
        )
    rot = rot_of(yaws[k])
    q = P.matrix_to_quat(rot)
    world_v = hull_v @ rot.T
    c_local_rot = rot @ ref
    centre = 0.5 * (case_lo + case_hi)
    c_world = centre.copy()
    sign = 1.0 if spec.side[0] == "+" else -1.0
    wall = case_hi[axis] if sign > 0 else case_lo[axis]
    if spec.distance is not None:
        distance = spec.distance
    else:  # the body's reach toward the wall from its reference point, and a tenth of L
        reach = float(np.max(-sign * (world_v[:, axis] - c_local_rot[axis])))
        distance = max(reach, 0.0) + 0.1 * body_length(mesh.vertices)
    c_world[axis] = wall + sign * distance
    # Lowest vertex at bench_z + gap.
    origin = c_world - c_local_rot
    origin[2] = bench_z + spec.gap - world_v[:, 2].min()
    return np.concatenate([origin, q])


def approach_height(spec: GoalSpec, goal_reference_z: float, bounds_top_z: float) -> float:
    """``spec.approach_height``, or (None) half the room between the goal's reference
    point (height ``goal_reference_z``) and the bounds' top ``bounds_top_z`` (by default
    the static bodies' top plus the body's length), at most 300 mm (the SM-465's)."""
    if spec.approach_height is not None:
        return float(spec.approach_height)
    return min(300.0, 0.5 * (bounds_top_z - goal_reference_z))


def approach_pose(goal: ArrayLike, height: float) -> NDArray[np.float64]:
    """The goal lifted straight up by ``height`` mm."""
    out = np.array(goal, dtype=np.float64)
    out[2] += height
    return out
