"""Our certificate's verdict on a path that any planner returned, and its length in OMPL's metric.

``certify_poses`` checks every state (``is_free``) and every motion between consecutive
states (``benchmarks.race.common.certify_path``: the continuous, tunnelling-free check) of a
path given as poses ``[x, y, z, qw, qx, qy, qz]`` of the world's moving body; a rejected
motion is re-sampled densely (0.25 units of body-point motion between samples) to tell a
real collision from a sub-resolution graze. ``ompl_length`` is the length OMPL reports for
such a path in its default SE(3) metric.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike


def certify_poses(world: Any, poses: ArrayLike) -> dict[str, Any]:
    """Our verdict on ``poses`` in ``world``: certified (every state free and every motion
    certified), colliding states, rejected motions, rejected motions with a colliding dense
    sample ("real collisions"), seconds spent and the smallest certified clearance."""
    from benchmarks.race.common import certify_path

    path = np.asarray(poses, dtype=np.float64)
    free = [bool(world.is_free(p)) for p in path]
    cert = certify_path(world, path, describe=True)
    real = [g["segment"] for g in cert.grazing if g["colliding_samples"] > 0]
    return {
        "certified": bool(cert.certified and all(free)),
        "colliding_states": int(len(free) - sum(free)),
        "rejected_motions": len(cert.failed_segments),
        "real_collision_motions": len(real),
        "certification_s": cert.seconds,
        "min_clearance": cert.min_clearance_mm,
    }


def ompl_length(poses: ArrayLike) -> float:
    """Length of a path in OMPL's default SE(3) metric: the sum over its motions of the
    position distance plus the SO(3) distance (``acos |q1 . q2|``, half the rotation
    angle, subspace weight 1). 0.0 for fewer than two states."""
    p = np.asarray(poses, dtype=np.float64).reshape(-1, 7)
    if len(p) < 2:
        return 0.0
    step = np.linalg.norm(np.diff(p[:, :3], axis=0), axis=1)
    dots = np.abs(np.einsum("ij,ij->i", p[:-1, 3:], p[1:, 3:]))
    return float(step.sum() + np.arccos(np.clip(dots, 0.0, 1.0)).sum())


__all__ = ["certify_poses", "ompl_length"]
