"""``trajectory.csv``: the time-parameterised motion, one sample per row.

Header ``t,x,y,z,qw,qx,qy,qz,vx,vy,vz,wx,wy,wz``: time (s), the pose as in ``path.csv``,
the reference point's linear velocity (world mm/s) and the angular velocity (world rad/s).
Files of the earlier format (without the six velocity columns) are read too, with zero
velocities. Floats are written with ``repr`` (round-trip exact), so equal runs give
byte-identical files. Reading validates everything (the pose columns as ``path.csv``'s,
quaternions under the rule of ``geometry.formats.poses``) and raises
``geometry.errors.InputError`` naming the file, the row (1-based line) and the column.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from geometry.errors import InputError
from geometry.formats.atomic import write_text_atomic
from geometry.formats.path_csv import HEADER as POSE_HEADER
from geometry.formats.path_csv import MAX_ROWS, parse_pose_table, read_limited_text
from geometry.formats.poses import QUAT_TOL

VELOCITY_HEADER = ("vx", "vy", "vz", "wx", "wy", "wz")
HEADER = ("t", *POSE_HEADER, *VELOCITY_HEADER)
POSE_ONLY_HEADER = ("t", *POSE_HEADER)

__all__ = [
    "HEADER",
    "POSE_ONLY_HEADER",
    "TrajectoryFile",
    "format_trajectory",
    "is_trajectory_header",
    "read_trajectory",
    "read_trajectory_rows",
    "write_trajectory",
]


@dataclass(frozen=True)
class TrajectoryFile:
    """A trajectory file's samples: times (M,), poses (M, 7), velocities (M, 6) (zeros
    when the file has none: ``has_velocity`` False)."""

    t: NDArray[np.float64]
    poses: NDArray[np.float64]
    velocity: NDArray[np.float64]
    has_velocity: bool


def is_trajectory_header(line: str) -> bool:
    """True when a CSV header line is a trajectory's (first column ``t``), not a path's."""
    return line.split(",")[0].strip() == HEADER[0]


def format_trajectory(t: ArrayLike, poses: ArrayLike, velocity: ArrayLike) -> str:
    """trajectory.csv text: the header, then one row per sample (t, pose, velocity)."""
    t = np.asarray(t, dtype=np.float64).reshape(-1)
    rows = np.column_stack([t, np.asarray(poses, np.float64), np.asarray(velocity, np.float64)])
    if rows.shape[1] != len(HEADER):
        raise ValueError(f"expected {len(HEADER)} columns, got {rows.shape[1]}")
    lines = [",".join(HEADER)]
    lines += [",".join(repr(float(v)) for v in row) for row in rows]
    return "\n".join(lines) + "\n"


def write_trajectory(
    path: str | os.PathLike[str], t: ArrayLike, poses: ArrayLike, velocity: ArrayLike
) -> None:
    """Write a trajectory file atomically: times (M,) increasing, poses (M, 7) finite with
    unit quaternions, velocities (M, 6) finite; ValueError otherwise."""
    t = np.asarray(t, dtype=np.float64).reshape(-1)
    poses = np.asarray(poses, dtype=np.float64)
    velocity = np.asarray(velocity, dtype=np.float64)
    if poses.shape != (len(t), 7) or velocity.shape != (len(t), 6) or len(t) < 2:
        raise ValueError("a trajectory needs (M >= 2,) times, (M, 7) poses, (M, 6) velocities")
    if not (
        np.all(np.isfinite(t)) and np.all(np.isfinite(poses)) and np.all(np.isfinite(velocity))
    ):
        raise ValueError("trajectory values must be finite")
    if np.any(np.diff(t) <= 0.0):
        raise ValueError("trajectory times must increase")
    if np.any(np.abs(np.linalg.norm(poses[:, 3:], axis=1) - 1.0) > QUAT_TOL):
        raise ValueError("trajectory quaternions must be unit")
    write_text_atomic(path, format_trajectory(t, poses, velocity))


def read_trajectory(path: str | os.PathLike[str], max_rows: int = MAX_ROWS) -> TrajectoryFile:
    """Read a trajectory file (either header); InputError for a missing file, a wrong
    header or row, a non-finite value, a position beyond ``MAX_COORDINATE_MM``, a
    quaternion that is not unit, fewer than two samples, or times that do not increase;
    ``RowLimitError`` for more than ``max_rows`` samples (see ``geometry.formats.path_csv``:
    the same limits, the same linear reading)."""
    return read_trajectory_rows(path, max_rows)[0]


def read_trajectory_rows(
    path: str | os.PathLike[str], max_rows: int = MAX_ROWS
) -> tuple[TrajectoryFile, list[int]]:
    """``read_trajectory`` and the 1-based line number of each sample in the file."""
    p = Path(path)
    text = read_limited_text(p, "trajectory file", max_rows)
    headers = (HEADER, POSE_ONLY_HEADER)
    values, rows, cols = parse_pose_table(
        text, str(p), max_rows, headers, "trajectory file", "samples", pose_at=1
    )
    poses = values[:, 1:8].copy()
    t = values[:, 0].copy()
    if np.any(np.diff(t) <= 0.0):
        i = int(np.flatnonzero(np.diff(t) <= 0.0)[0])
        raise InputError(f"{p}: row {rows[i + 1]}, column t: times must increase")
    n_vel = len(cols) - len(POSE_ONLY_HEADER)
    vel = values[:, 8:].copy() if n_vel else np.zeros((len(t), 6))
    return TrajectoryFile(t, poses, vel, bool(n_vel)), rows
