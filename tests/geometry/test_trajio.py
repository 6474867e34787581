"""trajectory.csv: exact round trip, the earlier eight-column format, located errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from geometry.errors import InputError
from geometry.trajio import HEADER, format_trajectory, read_trajectory, write_trajectory


def test_round_trip_is_exact(tmp_path: Path) -> None:
    rng = np.random.default_rng(3)
    t = np.cumsum(rng.random(6))
    poses = rng.normal(size=(6, 7))
    poses[:, 3:] /= np.linalg.norm(poses[:, 3:], axis=1, keepdims=True)
    vel = rng.normal(size=(6, 6))
    p = tmp_path / "trajectory.csv"
    write_trajectory(p, t, poses, vel)
    assert p.read_text().splitlines()[0] == ",".join(HEADER)
    got = read_trajectory(p)
    np.testing.assert_array_equal(got.t, t)
    np.testing.assert_allclose(
        got.poses, poses, rtol=0, atol=1e-15
    )  # unit quaternions re-normalised
    np.testing.assert_array_equal(got.velocity, vel)
    assert got.has_velocity and p.read_text() == format_trajectory(t, poses, vel)


def test_earlier_format_without_velocities(tmp_path: Path) -> None:
    p = tmp_path / "trajectory.csv"
    p.write_text("t,x,y,z,qw,qx,qy,qz\n0,0,0,0,1,0,0,0\n0.5,1,2,3,1,0,0,0\n")
    got = read_trajectory(p)
    assert not got.has_velocity and got.velocity.shape == (2, 6) and not got.velocity.any()
    np.testing.assert_array_equal(got.poses[1, :3], [1, 2, 3])


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("", "empty trajectory file"),
        ("t,x,y\n0,0,0\n", "row 1: header must be"),
        ("t,x,y,z,qw,qx,qy,qz\n0,0,0,0,1,0,0,0\n1,0,0,0,1,0,0\n", "row 3: expected 8 values"),
        ("t,x,y,z,qw,qx,qy,qz\n0,0,0,0,1,0,0,0\nx,0,0,0,1,0,0,0\n", "row 3, column t"),
        ("t,x,y,z,qw,qx,qy,qz\n0,0,0,0,1,0,0,0\n1,0,inf,0,1,0,0,0\n", "row 3, column y"),
        ("t,x,y,z,qw,qx,qy,qz\n0,0,0,0,1,0,0,0\n1,0,0,0,3,0,0,0\n", "row 3, columns qw..qz"),
        ("t,x,y,z,qw,qx,qy,qz\n1,0,0,0,1,0,0,0\n1,0,0,0,1,0,0,0\n", "times must increase"),
        ("t,x,y,z,qw,qx,qy,qz\n0,0,0,0,1,0,0,0\n", "at least 2 poses"),
    ],
)
def test_bad_files_name_row_and_column(tmp_path: Path, text: str, message: str) -> None:
    p = tmp_path / "trajectory.csv"
    p.write_text(text)
    with pytest.raises(InputError, match=message):
        read_trajectory(p)


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="not found"):
        read_trajectory(tmp_path / "none.csv")
