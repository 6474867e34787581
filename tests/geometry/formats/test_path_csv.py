"""path.csv reading and writing: exact round trip and every kind of bad input."""

from __future__ import annotations

import tempfile
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given

from geometry.errors import InputError
from geometry.formats.path_csv import HEADER, format_path, read_path, write_path
from geometry.formats.poses import PoseWarning
from geometry.pose import make_pose
from tests.geometry.formats.strategies import pose_arrays

GOOD = np.array(
    [
        make_pose((1.5, -2.0, 3.25), (1, 0, 0, 0)),
        make_pose((10.0, 0.1, -4.0), (0.3, -0.2, 0.5, 0.7)),
        make_pose((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0)),
    ]
)


def _write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "path.csv"
    p.write_text(text)
    return p


def _rows(*rows: str) -> str:
    return "\n".join([",".join(HEADER), *rows]) + "\n"


def test_round_trip_is_exact(tmp_path: Path) -> None:
    """write_path then read_path returns the same float64 values."""
    p = tmp_path / "out" / "path.csv"
    write_path(p, GOOD)
    assert p.read_text().splitlines()[0] == "x,y,z,qw,qx,qy,qz"
    assert np.array_equal(read_path(p), GOOD)


@given(pose_arrays(min_rows=2))
def test_any_path_round_trips_exactly(poses: np.ndarray) -> None:
    """Every finite (N >= 2, 7) array with unit quaternions reads back bit for bit."""
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "path.csv"
        write_path(p, poses)
        with warnings.catch_warnings():
            warnings.simplefilter("error", PoseWarning)  # nothing needs normalising
            assert np.array_equal(read_path(p), poses)


def test_plain_decimal_forms_are_numbers(tmp_path: Path) -> None:
    """Signs, a bare point on either side and exponents are numbers (only digit
    separators and special words are refused)."""
    p = _write(tmp_path, _rows("+1.,-.5,1e3,1,0,0,0", " 2.5E-1 ,0,0,1.0,0,0,0"))
    np.testing.assert_array_equal(read_path(p)[:, :3], [[1.0, -0.5, 1000.0], [0.25, 0, 0]])


def test_spaces_and_blank_lines_accepted(tmp_path: Path) -> None:
    """Whitespace around values and blank lines are fine."""
    p = _write(tmp_path, "x, y, z, qw, qx, qy, qz\n\n0, 0, 0, 1, 0, 0, 0\n1,2,3,1,0,0,0\n\n")
    assert read_path(p).shape == (2, 7)


def test_missing_file(tmp_path: Path) -> None:
    """A missing path file names the file."""
    with pytest.raises(InputError, match="nope.csv: path file not found"):
        read_path(tmp_path / "nope.csv")


@pytest.mark.parametrize(
    "text, pattern",
    [
        ("", "empty path file"),
        ("x,y,z,qx,qy,qz,qw\n0,0,0,0,0,0,1\n0,0,0,0,0,0,1\n", r"row 1: header must be"),
        (_rows("0,0,0,1,0,0,0"), "at least 2 poses, found 1"),
        (_rows("0,0,0,1,0,0,0", "0,0,0,1,0,0"), "row 3: expected 7 values, got 6"),
        (_rows("0,0,0,1,0,0,0", "0,abc,0,1,0,0,0"), "row 3, column y: not a number: 'abc'"),
        (_rows("0,0,0,1,0,0,0", "0,0,nan,1,0,0,0"), "row 3, column z: not finite"),
        (_rows("0,0,0,1,0,0,0", "0,0,-inf,1,0,0,0"), "row 3, column z: not finite: -inf"),
        (_rows("0,0,0,1,0,0,0", "0,0,1e400,1,0,0,0"), "row 3, column z: not finite: 1e400"),
        (_rows("0,0,0,1,0,0,0", "1_000,0,0,1,0,0,0"), "row 3, column x: not a number: '1_000'"),
        (_rows("0,0,0,1,0,0,0", "0,0x10,0,1,0,0,0"), "row 3, column y: not a number: '0x10'"),
        (_rows("0,0,0,1,0,0,0", "0,,0,1,0,0,0"), "row 3, column y: not a number: ''"),
        (_rows("0,0,0,1,0,0,0", "0,1 2,0,1,0,0,0"), "row 3, column y: not a number: '1 2'"),
        (_rows("0,0,0,1,0,0,0", "0,0,0,1,0.01,0,0"), r"row 3, columns qw..qz: quaternion norm"),
        (_rows("0,0,0,0,0,0,0", "0,0,0,1,0,0,0"), "row 2, columns qw..qz"),
    ],
)
def test_bad_files(tmp_path: Path, text: str, pattern: str) -> None:
    """Each error names the file, the row and (where it applies) the column."""
    p = _write(tmp_path, text)
    with pytest.raises(InputError, match=pattern) as err:
        read_path(p)
    assert str(p) in str(err.value)


def test_nearly_unit_quaternion_normalised_with_warning(tmp_path: Path) -> None:
    """Within 1e-6 of unit norm: accepted, normalised, one warning."""
    p = _write(tmp_path, _rows("0,0,0,1.0000005,0,0,0", "0,0,0,0.7071068,0,0.7071068,0"))
    with pytest.warns(PoseWarning, match="2 quaternion"):
        poses = read_path(p)
    assert np.linalg.norm(poses[:, 3:], axis=1) == pytest.approx(1.0, abs=1e-15)


def test_writer_rejects_bad_arrays(tmp_path: Path) -> None:
    """The writer refuses short paths, wrong shapes and non-unit quaternions."""
    with pytest.raises(ValueError):
        write_path(tmp_path / "a.csv", GOOD[:1])
    with pytest.raises(ValueError):
        write_path(tmp_path / "a.csv", GOOD[:, :6])
    bad = GOOD.copy()
    bad[0, 3] = 2.0
    with pytest.raises(ValueError):
        write_path(tmp_path / "a.csv", bad)
    assert format_path(GOOD).count("\n") == 4
