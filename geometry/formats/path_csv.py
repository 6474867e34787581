"""``path.csv``: header ``x,y,z,qw,qx,qy,qz``, one pose per row (the waypoints of a plan).

Positions are mm, quaternions (w, x, y, z) of the moving body's local frame, under the
quaternion rule of ``geometry.formats.poses``. Floats are written with ``repr``
(round-trip exact), so equal runs give byte-identical files and a file read back gives
the poses written. Reading validates everything and raises ``geometry.errors.InputError``
naming the file, the row (1-based line number in the file) and the column.

Limits (explicit, so no file can exhaust time or memory): at most ``max_rows`` data rows
(default ``MAX_ROWS``) in a file of at most ``MAX_ROW_BYTES`` bytes per row, refused with
``RowLimitError`` before the rows are parsed; positions within ``MAX_COORDINATE_MM`` of
the origin (``geometry.schema``'s bound on every coordinate). Reading is linear: the
rows go through numpy's C parser, and only a file it refuses is re-read row by row to
name the first bad cell.
"""

from __future__ import annotations

import csv
import math
import os
import re
import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from geometry.errors import InputError
from geometry.formats.atomic import write_text_atomic
from geometry.formats.poses import QUAT_TOL, unit_quaternions
from geometry.schema import MAX_COORDINATE_MM
from geometry.text_input import read_text_file

HEADER = ("x", "y", "z", "qw", "qx", "qy", "qz")
#: default largest number of data rows a pose file may have (``max_rows`` raises it)
MAX_ROWS = 1_000_000
#: bytes allowed per row when a file's size is checked against its row limit
MAX_ROW_BYTES = 1024

__all__ = [
    "HEADER",
    "MAX_COORDINATE_MM",
    "MAX_ROWS",
    "MAX_ROW_BYTES",
    "RowLimitError",
    "check_positions",
    "fast_rows",
    "format_path",
    "parse_float",
    "parse_path",
    "parse_path_rows",
    "parse_pose_table",
    "read_path",
    "read_path_rows",
    "read_limited_text",
    "write_path",
]


class RowLimitError(InputError):
    """A pose file with more rows than its reader's ``max_rows`` (``limit``)."""

    def __init__(self, message: str, limit: int) -> None:
        super().__init__(message)
        self.limit = limit


def read_path(path: str | os.PathLike[str], max_rows: int = MAX_ROWS) -> NDArray[np.float64]:
    """Read a path file and return its poses as an (N, 7) array, N >= 2.

    Raises InputError (file, row, column in the message) for a missing file, a wrong
    header, a wrong number of fields, a non-numeric or non-finite value, a position
    beyond ``MAX_COORDINATE_MM``, a quaternion refused by the rule of
    ``geometry.formats.poses``, or fewer than two poses; ``RowLimitError`` for more than
    ``max_rows`` poses.
    """
    return read_path_rows(path, max_rows)[0]


def read_path_rows(
    path: str | os.PathLike[str], max_rows: int = MAX_ROWS
) -> tuple[NDArray[np.float64], list[int]]:
    """``read_path`` and the 1-based line number of each pose in the file."""
    p = Path(path)
    return parse_path_rows(read_limited_text(p, "path file", max_rows), str(p), max_rows)


def read_limited_text(path: Path, what: str, max_rows: int | None = None) -> str:
    """The UTF-8 text of ``path`` (read by ``geometry.text_input.read_text_file``, with its
    errors); ``RowLimitError`` when the file is larger than ``max_rows`` rows of
    ``MAX_ROW_BYTES`` can be (nothing read then)."""
    if max_rows is not None:
        try:
            size = path.stat().st_size
        except OSError:
            size = 0  # read_text_file names what is wrong
        if size > (max_rows + 2) * MAX_ROW_BYTES:
            raise RowLimitError(
                f"{path}: {size:,} bytes, more than a {what} of at most {max_rows:,} rows "
                f"({MAX_ROW_BYTES} bytes each) can hold",
                max_rows,
            )
    return read_text_file(path, what)


def parse_path(text: str, name: str = "<path>", max_rows: int = MAX_ROWS) -> NDArray[np.float64]:
    """Parse path CSV text (see ``read_path``); ``name`` labels error messages."""
    return parse_path_rows(text, name, max_rows)[0]


def parse_path_rows(
    text: str, name: str = "<path>", max_rows: int = MAX_ROWS
) -> tuple[NDArray[np.float64], list[int]]:
    """``parse_path`` and the 1-based line number of each pose in ``text``."""
    poses, lines, _ = parse_pose_table(text, name, max_rows, (HEADER,), "path file", "poses")
    return poses, lines


def parse_pose_table(
    text: str,
    name: str,
    max_rows: int,
    headers: Sequence[tuple[str, ...]],
    what: str,
    noun: str,
    pose_at: int = 0,
) -> tuple[NDArray[np.float64], list[int], tuple[str, ...]]:
    """The rows of a pose table (``path.csv``, ``trajectory.csv``) in ``text``.

    Blank lines (nothing but spaces, tabs and commas) are skipped; the first line left
    must be one of ``headers`` (the first is the one named in errors); every data row
    holds one finite number per header column, and the seven columns from ``pose_at``
    are a pose (positions within ``MAX_COORDINATE_MM``, quaternions under the rule of
    ``geometry.formats.poses``, normalised in place). Returns the (N >= 2, columns)
    values, the 1-based line of each row and the header found. InputError naming
    ``name``, the row and the column; ``RowLimitError`` for more than ``max_rows`` rows
    (``noun`` says what a row is, ``what`` what the file is).
    """
    raw = text.splitlines()
    filled = [i for i, ln in enumerate(raw) if ln.strip(" \t,")]
    if not filled:
        raise InputError(f"{name}: empty {what} (expected header {','.join(headers[0])})")
    if len(filled) - 1 > max_rows:
        raise RowLimitError(
            f"{name}: {len(filled) - 1:,} {noun}, more than the limit of {max_rows:,}", max_rows
        )
    line = filled[0] + 1
    cols = tuple(c.strip() for c in _cells(name, line, raw[filled[0]]))
    if cols not in headers:
        raise InputError(
            f"{name}: row {line}: header must be {','.join(headers[0])}, got {','.join(cols)}"
        )
    lines = [i + 1 for i in filled[1:]]
    values = fast_rows([raw[i] for i in filled[1:]], len(cols))
    if values is None:  # numpy refused a cell or read a non-finite one: name it
        rows = [(ln, _cells(name, ln, raw[ln - 1])) for ln in lines]
        values = np.array([_parse_row(name, ln, r, cols) for ln, r in rows], dtype=np.float64)
    values = values.reshape(-1, len(cols))
    poses = values[:, pose_at : pose_at + 7]  # a view: the quaternions are fixed in place
    check_positions(poses, name, lines)
    poses[:, 3:] = unit_quaternions(poses[:, 3:], name, lambda i: f"row {lines[i]}, columns qw..qz")
    if len(values) < 2:
        raise InputError(f"{name}: a path needs at least 2 poses, found {len(values)}")
    return values, lines, cols


def _cells(name: str, line: int, text: str) -> list[str]:
    """The CSV cells of one line; InputError naming the row for what csv refuses (a cell
    beyond its field size limit, 128 KiB)."""
    try:
        return next(csv.reader([text]), [])
    except csv.Error as exc:
        raise InputError(f"{name}: row {line}: not a CSV row ({exc})") from None


def fast_rows(rows: Sequence[str], width: int) -> NDArray[np.float64] | None:
    """The rows as an (N, width) float array by numpy's C parser; None when it refuses any
    or reads a non-finite value (the caller then parses row by row to name the bad cell as
    it is written: ``1e400``, not the ``inf`` numpy made of it)."""
    if not rows:
        return np.zeros((0, width))
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # "input contained no data": refused below
            out = np.loadtxt(rows, delimiter=",", dtype=np.float64, comments=None, ndmin=2)
    except ValueError:
        return None
    if out.shape != (len(rows), width) or not np.isfinite(out).all():
        return None
    return out


def check_positions(poses: NDArray[np.float64], name: str, lines: Sequence[int]) -> None:
    """InputError naming the first position coordinate (x, y, z of (N, 7) poses) beyond
    ``MAX_COORDINATE_MM``."""
    bad = np.argwhere(np.abs(poses[:, :3]) > MAX_COORDINATE_MM)
    if len(bad):
        i, j = (int(k) for k in bad[0])
        raise InputError(
            f"{name}: row {lines[i]}, column {HEADER[j]}: {poses[i, j]:g} mm is beyond the "
            f"coordinate limit of ±{MAX_COORDINATE_MM:g} mm"
        )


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


def _parse_row(name: str, line: int, row: list[str], cols: tuple[str, ...]) -> list[float]:
    """Parse one data row (one finite number per column of ``cols``)."""
    if len(row) != len(cols):
        raise InputError(f"{name}: row {line}: expected {len(cols)} values, got {len(row)}")
    return [parse_float(name, line, col, cell) for col, cell in zip(cols, row, strict=True)]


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
