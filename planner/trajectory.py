"""Time parameterisation on the certified geometric path, with bounded body-point motion.

Each segment a -> b is traversed by its own motion parameter ``s(t)`` with the quintic
(minimum-jerk) profile ``s = 10 tau^3 - 15 tau^4 + 6 tau^5``, ``tau = t / T``: it starts and
stops at rest with zero acceleration, so velocity and acceleration are continuous across
waypoints, and ``s`` stays in [0, 1], so the body never leaves the certified segment.

Bounds, for any body point within radius r of the reference point, with ``B = |dc| + r theta``
the segment's displacement bound and theta its rotation angle:
``|v| <= B |s'|`` and ``|a| <= B |s''| + r theta^2 s'^2``. The quintic has
``max |s'| = 1.875 / T`` and ``max |s''| = 5.7735 / T^2``, so choosing
``T >= 1.875 B / v_max`` and ``T^2 >= (5.7735 B + 3.5157 r theta^2) / a_max`` keeps every body
point below ``v_max`` (mm/s) and ``a_max`` (mm/s^2).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from geometry import pose as P
from planner.se3 import SE3Space

__all__ = ["TrajectoryOptions", "Trajectory", "time_parameterize", "segment_duration", "quintic"]

S1_MAX = 1.875
S2_MAX = 10.0 / np.sqrt(3.0)


@dataclass(frozen=True)
class TrajectoryOptions:
    """Body-point speed (mm/s) and acceleration (mm/s^2) limits; sample spacing (s, mm)."""

    max_velocity: float = 100.0
    max_acceleration: float = 200.0
    dt: float = 1.0 / 30.0
    max_step_mm: float = 5.0

    def __post_init__(self) -> None:
        for name in ("max_velocity", "max_acceleration", "dt", "max_step_mm"):
            if not float(getattr(self, name)) > 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)!r}")

    def to_json(self) -> dict[str, Any]:
        """Plain-data form for plan.json."""
        return asdict(self)


@dataclass(frozen=True)
class Trajectory:
    """Dense samples: times (M,), poses (M, 7), the segment each sample lies on (M,)."""

    t: NDArray[np.float64]
    poses: NDArray[np.float64]
    segment: NDArray[np.int64]
    durations: NDArray[np.float64]

    @property
    def duration(self) -> float:
        """Total duration (s)."""
        return float(self.t[-1])


def quintic(tau: NDArray[np.float64]) -> NDArray[np.float64]:
    """The minimum-jerk rest-to-rest profile s(tau) on [0, 1]."""
    return tau**3 * (10.0 + tau * (-15.0 + 6.0 * tau))


def segment_duration(
    space: SE3Space, a: NDArray[np.float64], b: NDArray[np.float64], opts: TrajectoryOptions
) -> float:
    """Shortest quintic duration (s) of a -> b within the velocity and acceleration bounds."""
    bound = space.distance(a, b)
    theta = float(P.quat_angle(a[3:7], b[3:7]))
    if bound <= 0.0:
        return 0.0
    t_v = S1_MAX * bound / opts.max_velocity
    t_a = np.sqrt((S2_MAX * bound + S1_MAX**2 * space.radius * theta**2) / opts.max_acceleration)
    return float(max(t_v, t_a))


def time_parameterize(
    space: SE3Space, path: NDArray[np.float64], opts: TrajectoryOptions = TrajectoryOptions()
) -> Trajectory:
    """Dense, time-stamped poses along ``path``; every waypoint appears exactly, in order.

    Within a segment, samples are spaced by at most ``opts.dt`` seconds and at most
    ``opts.max_step_mm`` of body-point displacement.
    """
    path = np.asarray(path, dtype=np.float64)
    ts: list[NDArray[np.float64]] = []
    ps: list[NDArray[np.float64]] = []
    seg: list[NDArray[np.int64]] = []
    durations = np.zeros(len(path) - 1)
    t0 = 0.0
    for i in range(len(path) - 1):
        a, b = path[i], path[i + 1]
        dur = segment_duration(space, a, b, opts)
        durations[i] = dur
        bound = space.distance(a, b)
        n = max(
            1, int(np.ceil(dur / opts.dt - 1e-9)), int(np.ceil(S1_MAX * bound / opts.max_step_mm))
        )
        tau = np.arange(n, dtype=np.float64) / n
        s = quintic(tau)
        poses = space.interpolate(a, b, s)
        poses[0] = a
        ts.append(t0 + tau * dur)
        ps.append(poses)
        seg.append(np.full(n, i, dtype=np.int64))
        t0 += dur
    ts.append(np.array([t0]))
    ps.append(path[-1:].copy())
    seg.append(np.array([len(path) - 2], dtype=np.int64))
    return Trajectory(np.concatenate(ts), np.concatenate(ps), np.concatenate(seg), durations)
