"""The pose file readers' limits and linear reading: rows, bytes, coordinates; numpy's
parser and the row-by-row one agree, and a bad cell is still named."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from geometry.errors import InputError
from geometry.formats.path_csv import (
    MAX_COORDINATE_MM,
    MAX_ROW_BYTES,
    RowLimitError,
    format_path,
    parse_path_rows,
    read_path,
    read_path_rows,
)
from geometry.formats.trajectory_csv import (
    format_trajectory,
    read_trajectory,
    read_trajectory_rows,
)

HEAD = "x,y,z,qw,qx,qy,qz\n"


def _poses(n: int, seed: int = 1) -> np.ndarray:
    rng = np.random.default_rng(seed)
    p = rng.normal(size=(n, 7)) * 100.0
    p[:, 3:] /= np.linalg.norm(p[:, 3:], axis=1, keepdims=True)
    return p


def test_fast_reading_gives_the_written_floats_exactly(tmp_path: Path) -> None:
    poses = _poses(2000)
    f = tmp_path / "path.csv"
    f.write_text(format_path(poses))
    back, lines = read_path_rows(f)
    assert np.array_equal(back, poses) and lines == list(range(2, 2002))
    # the row-by-row parser (taken when numpy refuses a cell) gives the same floats
    text = format_path(poses) + '"0",0,0,1,0,0,0\n'  # a quoted cell: csv reads it
    slow, _ = parse_path_rows(text, "x")
    assert np.array_equal(slow[:-1], poses) and slow[-1, 3] == 1.0


def test_blank_lines_keep_the_row_numbers(tmp_path: Path) -> None:
    text = "\n" + HEAD + "0,0,0,1,0,0,0\n\n  \n1,0,0,1,0,0,0\n,,\n2,0,0,1,0,0,oops\n"
    with pytest.raises(InputError, match=r"^x: row 8, column qz: not a number: 'oops'$"):
        parse_path_rows(text, "x")
    poses, lines = parse_path_rows(text.rsplit("2,0", 1)[0], "x")
    assert lines == [3, 6] and poses[1, 0] == 1.0


@pytest.mark.parametrize(
    "cell, message",
    [
        ("nan", "row 3, column y: not finite: nan"),
        ("inf", "row 3, column y: not finite: inf"),
        ("1e400", "row 3, column y: not finite: 1e400"),
        ("1e300", "row 3, column y: 1e+300 mm is beyond the coordinate limit of ±1e+06 mm"),
        ("-1000001", "row 3, column y: -1e+06 mm is beyond the coordinate limit"),
    ],
)
def test_bad_values_are_located(cell: str, message: str) -> None:
    text = HEAD + "0,0,0,1,0,0,0\n" + f"0,{cell},0,1,0,0,0\n"
    with pytest.raises(InputError) as info:
        parse_path_rows(text, "p.csv")
    assert str(info.value).startswith(f"p.csv: {message}")


def test_coordinate_limit_is_inclusive() -> None:
    text = HEAD + f"{MAX_COORDINATE_MM!r},0,0,1,0,0,0\n0,0,{-MAX_COORDINATE_MM!r},1,0,0,0\n"
    assert parse_path_rows(text, "x")[0][0, 0] == MAX_COORDINATE_MM


def test_row_limit_counts_poses_before_parsing(tmp_path: Path) -> None:
    f = tmp_path / "path.csv"
    f.write_text(HEAD + "0,0,0,1,0,0,0\n" * 3 + "not parsed,,,\n")
    with pytest.raises(RowLimitError) as info:
        read_path(f, max_rows=3)
    assert str(info.value) == f"{f}: 4 poses, more than the limit of 3" and info.value.limit == 3


def test_size_limit_refuses_without_reading(tmp_path: Path) -> None:
    f = tmp_path / "path.csv"
    f.write_text(HEAD + "0,0,0,1,0,0,0" + " " * (4 * MAX_ROW_BYTES) + "\n")
    with pytest.raises(RowLimitError, match=r"bytes, more than a path file of at most 1 rows"):
        read_path(f, max_rows=1)


def test_trajectory_limits_and_rows(tmp_path: Path) -> None:
    poses = _poses(50, seed=2)
    t = np.arange(50) * 0.1
    vel = np.zeros((50, 6))
    f = tmp_path / "trajectory.csv"
    f.write_text(format_trajectory(t, poses, vel))
    traj, rows = read_trajectory_rows(f)
    assert np.array_equal(traj.poses, poses) and np.array_equal(traj.t, t)
    assert rows == list(range(2, 52))
    with pytest.raises(RowLimitError, match="50 samples, more than the limit of 49"):
        read_trajectory(f, max_rows=49)
    lines = f.read_text().splitlines()
    cells = lines[10].split(",")
    cells[2] = "1e300"  # the y of row 11
    lines[10] = ",".join(cells)
    f.write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError, match=r"row 11, column y: 1e\+300 mm is beyond"):
        read_trajectory(f)
    cells[2] = "0"
    cells[9] = "zz"  # vy
    lines[10] = ",".join(cells)
    f.write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError, match=r"row 11, column vy: not a number: 'zz'"):
        read_trajectory(f)


def test_a_cell_beyond_the_csv_field_limit_is_located() -> None:
    text = HEAD + "0,0,0,1,0,0,0\n" + '0,"' + "1" * 200_000 + '",0,1,0,0,0\n'
    with pytest.raises(InputError, match=r"^x: row 3: not a CSV row \(field larger"):
        parse_path_rows(text, "x")
