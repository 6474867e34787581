"""OMPL.app .cfg and .path files: parsing, errors, round trips, frames; and the
conventions checked on the shared problems (environment box, robot centre, stored paths)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import trimesh

from geometry.errors import InputError
from geometry.formats.path_csv import MAX_ROW_BYTES, RowLimitError
from geometry.mesh_files import load_mesh_file
from geometry.omplapp import (
    axis_angle_state,
    format_path_file,
    mesh_frame_poses,
    read_cfg,
    read_path_file,
    read_path_file_rows,
    robot_frame_poses,
    write_cfg,
    write_path_file,
)
from geometry.pose import quat_to_matrix
from tests.omplapp_data import STORED_PATHS, VOLUME_IS_ENV_BOX, suite_file


def _pose_lines(which: str, xyz: tuple[str, ...], theta: str, axis: tuple[str, ...]) -> str:
    keys = [f"{which}.{k}" for k in ("x", "y", "z", "theta", "axis.x", "axis.y", "axis.z")]
    return "".join(f"{k} = {v}\n" for k, v in zip(keys, (*xyz, theta, *axis), strict=True))


CFG = (
    "[problem]\nname = tiny\nrobot = robot.stl\nworld = env.stl\n"
    + _pose_lines("start", ("1.0", "2.0", "3.0"), "0", ("1", "0", "0"))
    + _pose_lines("goal", ("4.0", "5.0", "6.0"), "1.57079632679", ("0.0", "0.0", "2.0"))
    + """volume.min.x = -10
volume.min.y = -10
volume.min.z = -10
volume.max.x = 10
volume.max.y = 10
volume.max.z = 10

[benchmark]
time_limit=20.0
mem_limit=1000.0
run_count=5

[planner]
rrt=
kpiece=
"""
)


def _write(tmp_path: Path, text: str = CFG) -> Path:
    for name in ("robot.stl", "env.stl"):
        if not (tmp_path / name).exists():
            trimesh.creation.box(extents=(1.0, 1.0, 1.0)).export(tmp_path / name)
    cfg = tmp_path / "tiny.cfg"
    cfg.write_text(text, encoding="utf-8")
    return cfg


def test_cfg_is_read_with_axis_angle_start_goal_bounds_and_limits(tmp_path: Path) -> None:
    p = read_cfg(_write(tmp_path))
    assert p.name == "tiny" and p.robot == (tmp_path / "robot.stl").resolve()
    np.testing.assert_allclose(p.start_state, [1, 2, 3, 1, 0, 0, 0])
    # the axis is normalised: 90 degrees about +z
    h = math.sqrt(0.5)
    np.testing.assert_allclose(p.goal_state, [4, 5, 6, h, 0, 0, h], atol=1e-10)
    np.testing.assert_allclose(p.bounds_min, [-10, -10, -10])
    assert (p.time_limit, p.mem_limit, p.run_count) == (20.0, 1000.0, 5)
    assert p.planners == (("rrt", ""), ("kpiece", ""))


def test_zero_axis_means_no_rotation() -> None:
    np.testing.assert_allclose(axis_angle_state([0, 0, 0], 1.0, [0, 0, 0])[3:], [1, 0, 0, 0])


def test_cfg_round_trips_through_the_writer(tmp_path: Path) -> None:
    p = read_cfg(_write(tmp_path))
    (tmp_path / "out").mkdir()
    write_cfg(tmp_path / "out" / "copy.cfg", p)
    q = read_cfg(tmp_path / "out" / "copy.cfg")
    assert q.robot == p.robot and q.world == p.world and q.planners == p.planners
    for a, b in ((p.start_state, q.start_state), (p.goal_state, q.goal_state)):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(p.bounds_max, q.bounds_max)
    assert (q.time_limit, q.mem_limit, q.run_count) == (p.time_limit, p.mem_limit, p.run_count)


@pytest.mark.parametrize(
    ("old", "new", "line", "needle"),
    [
        ("start.y = 2.0", "start.why = 2.0", 6, "start.why = 2.0: unknown key in [problem]"),
        ("goal.z = 6.0", "goal.z = six", 14, "goal.z = six: not a number"),
        ("goal.z = 6.0", "goal.z = nan", 14, "goal.z = nan: not a finite number"),
        ("robot = robot.stl", "robot = nothere.stl", 3, "robot = nothere.stl: mesh file not"),
        ("time_limit=20.0", "time_limit=-1", 27, "time_limit = -1: must be positive"),
        ("run_count=5", "run_count=2.5", 29, "run_count = 2.5: not a whole number"),
        ("volume.max.y = 10", "volume.max.y = -10", 23, "volume.max.y = -10: must exceed"),
        ("[benchmark]", "[benchmarks]", 26, "unknown section '[benchmarks]'"),
        ("start.z = 3.0", "start.z 3.0", 7, "expected 'key = value'"),
        ("start.z = 3.0", "start.x = 3.0", 7, "start.x = 3.0: duplicate key (first on line 5)"),
    ],
)
def test_bad_cfg_gives_one_line_naming_file_line_and_key(
    tmp_path: Path, old: str, new: str, line: int, needle: str
) -> None:
    assert old in CFG
    cfg = _write(tmp_path, CFG.replace(old, new))
    with pytest.raises(InputError) as err:
        read_cfg(cfg)
    message = str(err.value)
    assert message.startswith(f"{cfg}:{line}: ") and needle in message and "\n" not in message


def test_missing_key_and_missing_file(tmp_path: Path) -> None:
    cfg = _write(tmp_path, CFG.replace("goal.theta = 1.57079632679\n", ""))
    with pytest.raises(InputError, match=r"tiny.cfg: \[problem\] is missing key goal.theta"):
        read_cfg(cfg)
    with pytest.raises(InputError, match="problem file not found"):
        read_cfg(tmp_path / "none.cfg")


def _states(n: int = 5, seed: int = 3) -> np.ndarray:
    rng = np.random.default_rng(seed)
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    return np.hstack([rng.uniform(-100, 100, size=(n, 3)), q])


def test_path_file_round_trip_and_column_order(tmp_path: Path) -> None:
    states = _states()
    write_path_file(tmp_path / "a.path", states)
    np.testing.assert_array_equal(read_path_file(tmp_path / "a.path"), states)
    first = format_path_file(states[:1]).split()
    # x y z qx qy qz qw on disk, [x, y, z, qw, qx, qy, qz] in memory
    assert [float(v) for v in first] == [*states[0, :3], *states[0, 4:], states[0, 3]]


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("1 2 3 0 0 0 1\n1 2 3 0 0 1\n", ":2: expected 7 values"),
        ("1 2 3 0 0 0 1\n1 2 x 0 0 0 1\n", ":2: not a number"),
        ("1 2 3 0 0 0 1\n1 2 inf 0 0 0 1\n", ":2: not a finite number"),
        ("1 2 3 0 0 0 1\n\n1 2 3 0 0 0 2\n", ":3: quaternion norm 2 is not 1"),
        ("1 2 3 0 0 0 1\n", "at least 2 states, found 1"),
    ],
)
def test_bad_path_files_give_located_errors(tmp_path: Path, text: str, needle: str) -> None:
    (tmp_path / "b.path").write_text(text)
    with pytest.raises(InputError) as err:
        read_path_file(tmp_path / "b.path")
    assert needle in str(err.value) and str(tmp_path / "b.path") in str(err.value)


def test_path_file_rows_and_limits_are_checked_in_one_read(tmp_path: Path) -> None:
    f = tmp_path / "c.path"
    f.write_text("\n" + format_path_file(_states(3)).replace("\n", "\n\n", 1))
    states, lines = read_path_file_rows(f)
    assert lines == [2, 4, 5] and np.array_equal(states, _states(3))
    with pytest.raises(RowLimitError) as err:
        read_path_file(f, max_rows=2)  # counted before any state is parsed
    assert str(err.value) == f"{f}: 3 states, more than the limit of 2" and err.value.limit == 2
    f.write_text(format_path_file(_states(2)) + " " * (4 * MAX_ROW_BYTES) + "\n")
    with pytest.raises(RowLimitError, match=r"bytes, more than a path file of at most 2 rows"):
        read_path_file(f, max_rows=2)


def test_mesh_frame_poses_place_the_file_mesh_where_the_state_puts_the_robot() -> None:
    rng = np.random.default_rng(1)
    verts = rng.uniform(-5, 5, size=(20, 3)) + [30.0, -7.0, 2.0]
    centre = verts.mean(axis=0)
    states = _states(4)
    placements = mesh_frame_poses(states, centre)
    for s, m in zip(states, placements, strict=True):
        by_state = (verts - centre) @ quat_to_matrix(s[3:]).T + s[:3]
        by_placement = verts @ quat_to_matrix(m[3:]).T + m[:3]
        np.testing.assert_allclose(by_state, by_placement, atol=1e-9)
    np.testing.assert_allclose(robot_frame_poses(placements, centre), states, atol=1e-9)


# ---------------------------------------------------------------------------------------
# the shared OMPL.app problems


@pytest.mark.parametrize("name", VOLUME_IS_ENV_BOX)
def test_environment_box_is_the_cfg_volume(name: str) -> None:
    """OMPL.app inferred these volumes from the environment as assimp loads it: the box
    matches only with the COLLADA Z_UP -> Y_UP conversion (to the cfg's printed digits:
    cubicles has 2 decimals, the others 9 significant digits)."""
    p = read_cfg(suite_file(f"{name}.cfg"))
    assert p.world is not None
    box = load_mesh_file(p.world).mesh.bounds
    np.testing.assert_allclose(box[0], p.bounds_min, atol=0.005)
    np.testing.assert_allclose(box[1], p.bounds_max, atol=0.005)
    raw = trimesh.load(p.world, force="mesh").bounds  # the file's own Z-up frame
    assert np.abs(raw - box).max() > 1.0


@pytest.mark.parametrize("name", ["cubicles", "bugtrap"])
def test_robot_centre_is_where_the_start_puts_it(name: str) -> None:
    """These robots were modelled at their start: the vertex mean is the start position
    (to the cfg's 2 decimals); for cubicles the box centre is 7 units away."""
    p = read_cfg(suite_file(f"{name}.cfg"))
    robot = load_mesh_file(p.robot)
    np.testing.assert_allclose(robot.vertex_mean, p.start.position, atol=0.006)
    if name == "cubicles":
        assert np.abs(robot.mesh.bounds.mean(axis=0) - p.start.position).max() > 5.0


@pytest.mark.parametrize("name", STORED_PATHS)
def test_stored_paths_join_start_and_goal_inside_the_bounds(name: str) -> None:
    """The bounds hold for the robot frame; Twistycool's stored path ends at the goal
    position turned by pi about y (its cfg goal has no rotation)."""
    p = read_cfg(suite_file(f"{name}.cfg"))
    states = read_path_file(suite_file(f"{name}.path"))
    np.testing.assert_allclose(states[0], p.start_state, atol=1e-9)
    np.testing.assert_allclose(states[-1][:3], p.goal_state[:3], atol=1e-9)
    assert np.all((states[:, :3] >= p.bounds_min) & (states[:, :3] <= p.bounds_max))
    end = [0.0, 0.0, 1.0, 0.0] if name == "Twistycool" else p.goal_state[3:]
    np.testing.assert_allclose(np.abs(states[-1][3:]), end, atol=1e-9)
