"""trajectory.csv: exact round trip, the earlier eight-column format, located errors."""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given

from geometry.errors import InputError
from geometry.formats.trajectory_csv import (
    HEADER,
    format_trajectory,
    is_trajectory_header,
    read_trajectory,
    write_trajectory,
)
from tests.geometry.formats.strategies import trajectories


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
    np.testing.assert_array_equal(got.poses, poses)  # unit quaternions used as written
    np.testing.assert_array_equal(got.velocity, vel)
    assert got.has_velocity and p.read_text() == format_trajectory(t, poses, vel)


@given(trajectories())
def test_any_trajectory_round_trips_exactly(traj: tuple[np.ndarray, ...]) -> None:
    t, poses, vel = traj
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "trajectory.csv"
        write_trajectory(p, t, poses, vel)
        assert is_trajectory_header(p.read_text().splitlines()[0])
        got = read_trajectory(p)
    assert np.array_equal(got.t, t) and np.array_equal(got.poses, poses)
    assert np.array_equal(got.velocity, vel) and got.has_velocity


def test_writer_refuses_what_the_reader_would(tmp_path: Path) -> None:
    t, poses, vel = np.array([0.0, 1.0]), np.tile([0, 0, 0, 1.0, 0, 0, 0], (2, 1)), np.zeros((2, 6))
    write_trajectory(tmp_path / "ok.csv", t, poses, vel)
    for bad in (
        (np.array([0.0, 0.0]), poses, vel),  # times must increase
        (t, poses * 2.0, vel),  # quaternions not unit
        (t, poses, np.full((2, 6), np.nan)),
        (t[:1], poses[:1], vel[:1]),  # one sample
        (t, poses[:, :6], vel),
    ):
        with pytest.raises(ValueError):
            write_trajectory(tmp_path / "bad.csv", *bad)
    assert not (tmp_path / "bad.csv").exists()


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
        ("t,x,y,z,qw,qx,qy,qz\n0,0,0,0,1,0,0,0\n1_0,0,0,0,1,0,0,0\n", "row 3, column t: not a"),
        ("t,x,y,z,qw,qx,qy,qz\n0,0,0,0,1,0,0,0\n1,0,2_0,0,1,0,0,0\n", "row 3, column y: not a"),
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
