"""Reading and writing ``path.csv``: header ``x,y,z,qw,qx,qy,qz``, one pose per row.

Positions are mm, quaternions (w, x, y, z) of the moving body's local frame. Reading
validates everything and raises ``geometry.errors.InputError`` naming the file, the
row (1-based line number in the file) and the column. Quaternions must be unit: within
``QUAT_TOL`` of norm 1 they are normalised with a warning, otherwise rejected.
"""

from __future__ import annotations

import csv
import io
import math
import os
import warnings
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from geometry.atomic import write_text_atomic
from geometry.errors import InputError

HEADER = ("x", "y", "z", "qw", "qx", "qy", "qz")
#: largest accepted | |q| - 1 | (normalised with a warning); beyond it a row is rejected
QUAT_TOL = 1e-6


class PathWarning(UserWarning):
    """A path file value was accepted after a small correction (quaternion normalised)."""


def read_path(path: str | os.PathLike[str]) -> NDArray[np.float64]:
    """Read a path file and return its poses as an (N, 7) array, N >= 2.

    Raises InputError (file, row, column in the message) for a missing file, a wrong
    header, a wrong number of fields, a non-numeric or non-finite value, a quaternion
    whose norm is off by more than QUAT_TOL, or fewer than two poses.
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError as exc:
        raise InputError(f"{p}: path file not found") from exc
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{p}: cannot read path file ({exc})") from exc
    return parse_path(text, str(p))


def parse_path(text: str, name: str = "<path>") -> NDArray[np.float64]:
    """Parse path CSV text (see ``read_path``); ``name`` labels error messages."""
    rows = [
        (i + 1, r)
        for i, r in enumerate(csv.reader(io.StringIO(text)))
        if r and any(c.strip() for c in r)
    ]
    if not rows:
        raise InputError(f"{name}: empty path file (expected header {','.join(HEADER)})")
    line, header = rows[0]
    cols = tuple(c.strip() for c in header)
    if cols != HEADER:
        raise InputError(
            f"{name}: row {line}: header must be {','.join(HEADER)}, got {','.join(cols)}"
        )
    parsed = [_parse_row(name, ln, r) for ln, r in rows[1:]]
    fixed = [ln for (ln, _), (_, changed) in zip(rows[1:], parsed, strict=True) if changed]
    if fixed:
        warnings.warn(
            f"{name}: {len(fixed)} quaternion(s) normalised (first at row "
            f"{fixed[0]}; norms within {QUAT_TOL} of 1)",
            PathWarning,
            stacklevel=3,
        )
    poses = np.array([v for v, _ in parsed], dtype=np.float64)
    if len(poses) < 2:
        raise InputError(f"{name}: a path needs at least 2 poses, found {len(poses)}")
    return poses.reshape(-1, 7)


def parse_float(name: str, line: int, col: str, cell: str) -> float:
    """One CSV cell as a finite float; InputError naming file, row and column otherwise."""
    try:
        v = float(cell)
    except ValueError:
        raise InputError(
            f"{name}: row {line}, column {col}: not a number: {cell.strip()!r}"
        ) from None
    if not math.isfinite(v):
        raise InputError(f"{name}: row {line}, column {col}: not finite: {cell.strip()}")
    return v


def _parse_row(name: str, line: int, row: list[str]) -> tuple[list[float], bool]:
    """Parse one data row; return (values, quaternion was normalised beyond 1e-12)."""
    if len(row) != len(HEADER):
        raise InputError(f"{name}: row {line}: expected {len(HEADER)} values, got {len(row)}")
    values = [parse_float(name, line, col, cell) for col, cell in zip(HEADER, row, strict=True)]
    q = np.array(values[3:])
    norm = float(np.linalg.norm(q))
    if abs(norm - 1.0) > QUAT_TOL:
        raise InputError(
            f"{name}: row {line}, columns qw..qz: quaternion norm {norm:.9g} "
            f"is not 1 (tolerance {QUAT_TOL})"
        )
    values[3:] = (q / norm).tolist()
    return values, abs(norm - 1.0) > 1e-12


def format_path(poses: ArrayLike) -> str:
    """Return path CSV text for (N, 7) poses (full float64 precision, repr round-trip)."""
    p = np.asarray(poses, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 7:
        raise ValueError(f"poses must have shape (N, 7), got {p.shape}")
    lines = [",".join(HEADER)]
    lines += [",".join(repr(float(v)) for v in row) for row in p]
    return "\n".join(lines) + "\n"


def write_path(path: str | os.PathLike[str], poses: ArrayLike) -> None:
    """Write (N, 7) poses to ``path`` atomically (N >= 2, unit quaternions)."""
    p = np.asarray(poses, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 7 or len(p) < 2:
        raise ValueError(f"a path needs shape (N >= 2, 7), got {p.shape}")
    norms = np.linalg.norm(p[:, 3:], axis=1)
    if np.any(np.abs(norms - 1.0) > QUAT_TOL):
        raise ValueError("path quaternions must be unit")
    write_text_atomic(path, format_path(p))
