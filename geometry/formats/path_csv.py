"""``path.csv``: header ``x,y,z,qw,qx,qy,qz``, one pose per row (the waypoints of a plan).

Positions are mm, quaternions (w, x, y, z) of the moving body's local frame, under the
quaternion rule of ``geometry.formats.poses``. Floats are written with ``repr``
(round-trip exact), so equal runs give byte-identical files and a file read back gives
the poses written. Reading validates everything and raises ``geometry.errors.InputError``
naming the file, the row (1-based line number in the file) and the column.
"""

from __future__ import annotations

import csv
import io
import math
import os
import re
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from geometry.errors import InputError
from geometry.formats.atomic import write_text_atomic
from geometry.formats.poses import QUAT_TOL, unit_quaternions
from geometry.text_input import read_text_file

HEADER = ("x", "y", "z", "qw", "qx", "qy", "qz")

__all__ = [
    "HEADER",
    "format_path",
    "parse_float",
    "parse_path",
    "read_path",
    "write_path",
]


def read_path(path: str | os.PathLike[str]) -> NDArray[np.float64]:
    """Read a path file and return its poses as an (N, 7) array, N >= 2.

    Raises InputError (file, row, column in the message) for a missing file, a wrong
    header, a wrong number of fields, a non-numeric or non-finite value, a quaternion
    refused by the rule of ``geometry.formats.poses``, or fewer than two poses.
    """
    p = Path(path)
    return parse_path(read_text_file(p, "path file"), str(p))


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
    lines = [ln for ln, _ in rows[1:]]
    poses = np.array([_parse_row(name, ln, r) for ln, r in rows[1:]], dtype=np.float64)
    poses = poses.reshape(-1, 7)
    poses[:, 3:] = unit_quaternions(poses[:, 3:], name, lambda i: f"row {lines[i]}, columns qw..qz")
    if len(poses) < 2:
        raise InputError(f"{name}: a path needs at least 2 poses, found {len(poses)}")
    return poses


#: a CSV number: decimal digits with an optional sign, point and exponent; no digit
#: separators (Python's ``float`` takes ``1_000``), no ``inf`` or ``nan`` words
_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")


def parse_float(name: str, line: int, col: str, cell: str) -> float:
    """One CSV cell (a plain decimal number, surrounding spaces allowed) as a finite float;
    InputError naming file, row and column otherwise."""
    text = cell.strip()
    if not _NUMBER.fullmatch(text):
        if text.lower().lstrip("+-") in ("inf", "infinity", "nan"):
            raise InputError(f"{name}: row {line}, column {col}: not finite: {text}")
        raise InputError(f"{name}: row {line}, column {col}: not a number: {text!r}")
    v = float(text)
    if not math.isfinite(v):
        raise InputError(f"{name}: row {line}, column {col}: not finite: {cell.strip()}")
    return v


def _parse_row(name: str, line: int, row: list[str]) -> list[float]:
    """Parse one data row (seven finite numbers)."""
    if len(row) != len(HEADER):
        raise InputError(f"{name}: row {line}: expected {len(HEADER)} values, got {len(row)}")
    return [parse_float(name, line, col, cell) for col, cell in zip(HEADER, row, strict=True)]


def format_path(poses: ArrayLike) -> str:
    """Return path CSV text for (N, 7) poses (full float64 precision, repr round-trip)."""
    p = np.asarray(poses, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 7:
        raise ValueError(f"poses must have shape (N, 7), got {p.shape}")
    lines = [",".join(HEADER)]
    lines += [",".join(repr(float(v)) for v in row) for row in p]
    return "\n".join(lines) + "\n"


def write_path(path: str | os.PathLike[str], poses: ArrayLike) -> None:
    """Write (N, 7) poses to ``path`` atomically (N >= 2, finite, unit quaternions)."""
    p = np.asarray(poses, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 7 or len(p) < 2:
        raise ValueError(f"a path needs shape (N >= 2, 7), got {p.shape}")
    if not np.all(np.isfinite(p)):
        raise ValueError("path poses must be finite")
    norms = np.linalg.norm(p[:, 3:], axis=1)
    if np.any(np.abs(norms - 1.0) > QUAT_TOL):
        raise ValueError("path quaternions must be unit")
    write_text_atomic(path, format_path(p))
