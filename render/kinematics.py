"""Speed, acceleration and jerk of the moving body's fastest point over time, measured.

``body_point_kinematics`` differentiates the placed positions of body points (the convex
hull's vertices: the fastest point of a rigid body is always one of them for speed, and
they bound the rest) by divided differences over the trajectory's own samples, so it
checks the generator instead of trusting it: a k-th divided difference times k! is an
average of the k-th derivative, so measured values never exceed the true largest ones.
``kinematics_figure`` plots the three over time with the limits from ``plan.json``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from geometry.formats.plan_json import Limits, Plan
from geometry.pose import quat_to_matrix

Array = NDArray[np.float64]

__all__ = ["body_point_kinematics", "kinematics_figure"]

FIGURE_STEM = "kinematics"


def _divided(t: Array, f: Array, order: int) -> tuple[Array, Array]:
    """order! times the order-th divided differences of f (M, ...) over times t (M,), and
    the times they belong to (the mean of their stencil)."""
    d = f
    for k in range(1, order + 1):
        dt = (t[k:] - t[:-k]).reshape((-1,) + (1,) * (f.ndim - 1))
        d = (d[1:] - d[:-1]) / dt * k
    stencil = np.mean([t[i : len(t) - order + i] for i in range(order + 1)], axis=0)
    return stencil, d


def body_point_kinematics(t: Array, poses: Array, points: Array) -> dict[str, tuple[Array, Array]]:
    """The largest speed (mm/s), acceleration (mm/s^2) and jerk (mm/s^3) over the body
    points ``points`` (local mm, (V, 3)) at the trajectory's samples: ``{"velocity": (times,
    values), ...}`` from first, second and third divided differences of their positions."""
    t = np.asarray(t, dtype=np.float64)
    poses = np.asarray(poses, dtype=np.float64)
    rot = quat_to_matrix(poses[:, 3:7])
    x = np.einsum("mij,vj->mvi", rot, np.asarray(points, dtype=np.float64)) + poses[:, None, :3]
    out = {}
    for order, name in ((1, "velocity"), (2, "acceleration"), (3, "jerk")):
        ts, d = _divided(t, x, order)
        out[name] = (ts, np.linalg.norm(d, axis=2).max(axis=1))
    return out


def _limits(plan: Plan) -> dict[str, float | None]:
    lim = (plan.trajectory.limits if plan.trajectory is not None else None) or Limits()
    return {
        "velocity": lim.max_velocity_mm_s,
        "acceleration": lim.max_acceleration_mm_s2,
        "jerk": lim.max_jerk_mm_s3,
    }


def kinematics_figure(meshes: Any, fig_dir: Path) -> list[Path]:
    """Three panels over time: speed, acceleration and jerk of the fastest body point
    (measured from trajectory.csv), each with its limit drawn, and the speed bound the
    limits apply to (|v| + r|w| from the velocity columns). Writes
    ``kinematics.png`` and ``.pdf``; returns their paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from render.output import save_figure

    outputs = meshes.outputs
    hull = np.asarray(outputs.moving_body.mesh.convex_hull.vertices, dtype=np.float64)
    kin = body_point_kinematics(outputs.times, outputs.trajectory, hull)
    limits = _limits(outputs.plan)
    interpolation = outputs.plan.interpolation
    radius = None if interpolation is None else interpolation.radius_mm
    units = {"velocity": "mm/s", "acceleration": "mm/s²", "jerk": "mm/s³"}
    titles = {"velocity": "speed", "acceleration": "acceleration", "jerk": "jerk"}
    fig, axes = plt.subplots(3, 1, figsize=(9.0, 7.5), sharex=True)
    for ax, name in zip(axes, ("velocity", "acceleration", "jerk"), strict=True):
        ts, vals = kin[name]
        ax.plot(ts, vals, color="#1f5fa8", lw=1.2, label="fastest body point (measured)")
        if name == "velocity" and outputs.velocity is not None and radius is not None:
            v = outputs.velocity
            bound = np.linalg.norm(v[:, :3], axis=1) + radius * np.linalg.norm(v[:, 3:], axis=1)
            ax.plot(outputs.times, bound, color="#7f8c8d", lw=0.8, label="bound |v| + r|ω|")
        lim = limits[name]
        if lim is not None:
            ax.axhline(lim, color="#c0392b", lw=1.0, ls="--", label=f"limit {lim:g} {units[name]}")
        ax.set_ylabel(f"{titles[name]} ({units[name]})")
        ax.set_ylim(0.0, max(float(vals.max()) if len(vals) else 0.0, lim or 0.0) * 1.12 + 1e-9)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("time (s)")
    dur = float(outputs.times[-1] - outputs.times[0])
    fig.suptitle(f"Motion of the fastest point of {outputs.moving} ({dur:.1f} s)", fontsize=11)
    fig.tight_layout()
    fig_dir.mkdir(parents=True, exist_ok=True)
    paths = save_figure(fig, fig_dir / f"{FIGURE_STEM}.png", fig_dir / f"{FIGURE_STEM}.pdf")
    plt.close(fig)
    return paths
