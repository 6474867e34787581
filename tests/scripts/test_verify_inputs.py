"""scripts.verify never reports bad input as a verdict: absurd coordinates, reference
points, clearances, far poses, too many rows and changed meshes are one-line errors with
exit 2 (called in-process: the same ``main`` the command runs); long checks report
progress."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import trimesh

from geometry.formats.path_csv import write_path
from geometry.formats.plan_json import Interpolation, Plan, write_plan
from geometry.formats.scene_json import read_scene
from geometry.formats.trajectory_csv import write_trajectory
from geometry.pose import matrix_to_pose
from planner.verification import check_poses
from scripts import verify
from tests.broken_builds import holed_build

REPO = Path(__file__).resolve().parents[2]
MOVING = "primary_shaft_assembly"


@pytest.fixture(scope="module")
def lifted(sm465_scene: Path) -> np.ndarray:
    """Two poses 40 and 60 mm above the assembled one (open air: a free segment)."""
    body = next(b for b in read_scene(sm465_scene).bodies if b.name == MOVING)
    start = matrix_to_pose(body.placement)
    out = np.array([start, start])
    out[:, 2] += [400.0, 420.0]
    return out


def _run(capsys: pytest.CaptureFixture[str], *args: str | Path) -> tuple[int, str, str]:
    code = verify.entry([str(a) for a in args])
    out, err = capsys.readouterr()
    return code, out, err


def _one_line_error(code: int, err: str) -> str:
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and lines[0].startswith("verify: error: "), (code, err)
    return lines[0]


def test_free_path_is_certified(capsys, tmp_path: Path, sm465_scene: Path, lifted) -> None:
    f = tmp_path / "path.csv"
    write_path(f, lifted)
    code, out, err = _run(capsys, f, "--scene", sm465_scene)
    assert code == 0 and "certified free" in out, (out, err)


def test_huge_coordinate_is_a_located_error(capsys, tmp_path: Path, sm465_scene: Path) -> None:
    f = tmp_path / "path.csv"
    f.write_text("x,y,z,qw,qx,qy,qz\n0,0,0,1,0,0,0\n1e300,0,0,1,0,0,0\n")
    line = _one_line_error(*_run(capsys, f, "--scene", sm465_scene)[::2])
    assert f"{f}: row 3, column x: 1e+300 mm is beyond the coordinate limit" in line


def test_pose_far_from_the_scene_is_refused(
    capsys, tmp_path: Path, sm465_scene: Path, lifted
) -> None:
    """Within the coordinate limit, but 900 m from a 0.56 m scene."""
    far = lifted.copy()
    far[1, 1] = 9e5
    f = tmp_path / "path.csv"
    write_path(f, far)
    line = _one_line_error(*_run(capsys, f, "--scene", sm465_scene)[::2])
    assert f"{f}: row 3: the reference point is" in line
    assert f"beyond the limit of {verify.SCENE_SIZES:g} scene sizes" in line


@pytest.mark.parametrize(
    "option, value, expected",
    [
        ("--reference-point", "nan,0,0", "--reference-point: expected x,y,z numbers"),
        ("--reference-point", "1e300,0,0", "--reference-point: reference_point"),
        ("--reference-point", "1e5,0,0", "mm from the moving body, beyond the limit of 100"),
        ("--clearance-mm", "1e300", "--clearance-mm: 1e+300 mm is beyond the limit of 100"),
    ],
)
def test_absurd_options_are_refused(
    capsys, tmp_path: Path, sm465_scene: Path, lifted, option: str, value: str, expected: str
) -> None:
    f = tmp_path / "path.csv"
    write_path(f, lifted)
    line = _one_line_error(*_run(capsys, f, "--scene", sm465_scene, option, value)[::2])
    assert expected in line


def test_far_reference_point_in_plan_json_names_the_key(
    capsys, tmp_path: Path, sm465_scene: Path, lifted
) -> None:
    f = tmp_path / "path.csv"
    write_path(f, lifted)
    write_plan(tmp_path / "plan.json", Plan(interpolation=Interpolation((2e5, 0.0, 0.0))))
    line = _one_line_error(*_run(capsys, f, "--scene", sm465_scene)[::2])
    assert f"{tmp_path / 'plan.json'}: interpolation.reference_point: [200000.0" in line


def test_row_limit_names_the_limit_and_the_option(
    capsys, tmp_path: Path, sm465_scene: Path, lifted
) -> None:
    poses = np.repeat(lifted[:1], 5, axis=0)
    poses[:, 2] += np.arange(5)
    f = tmp_path / "path.csv"
    write_path(f, poses)
    line = _one_line_error(*_run(capsys, f, "--scene", sm465_scene, "--max-rows", "4")[::2])
    assert "5 poses, more than the limit of 4 (--max-rows 4;" in line
    assert "give --max-rows N to check more" in line
    assert _run(capsys, f, "--scene", sm465_scene, "--max-rows", "5")[0] == 0
    t = tmp_path / "t" / "trajectory.csv"
    write_trajectory(t, np.arange(5.0), poses, np.zeros((5, 6)))
    line = _one_line_error(*_run(capsys, t, "--scene", sm465_scene, "--max-rows", "4")[::2])
    assert "5 samples, more than the limit of 4 (--max-rows 4;" in line


def test_progress_is_reported_on_a_long_check(sm465_scene: Path, lifted, capsys) -> None:
    from geometry.collision import CollisionWorld

    world = CollisionWorld.from_scene(sm465_scene)
    poses = np.repeat(lifted[:1], 4, axis=0)
    poses[:, 2] += np.arange(4) * 5.0
    out = check_poses(world, poses, False, progress=verify.report, progress_s=0.0)
    assert out.ok
    lines = [x for x in capsys.readouterr().out.splitlines() if x.startswith("progress:")]
    assert lines[0].startswith("progress: 0 of 3 segments certified (0.0 %)")
    assert len(lines) == 3


def test_holed_case_is_refused_by_verify_and_plan(
    capsys, tmp_path: Path, sm465_scene: Path, lifted
) -> None:
    scene, stl = holed_build(sm465_scene, tmp_path / "build")
    f = tmp_path / "path.csv"
    write_path(f, lifted)
    line = _one_line_error(*_run(capsys, f, "--scene", scene)[::2])
    assert line.startswith(f"verify: error: {stl}: not a closed mesh")
    problem = tmp_path / "p.toml"
    problem.write_text(
        (REPO / "problems" / "sm465.toml")
        .read_text()
        .replace('scene = "../build/scene.json"', f'scene = "{scene}"')
    )
    res = subprocess.run(
        [sys.executable, "-m", "scripts.plan", "--problem", problem, "--out", tmp_path / "o"],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert res.returncode == 2 and f"{stl}: not a closed mesh" in res.stderr, res.stderr
    assert not (tmp_path / "o" / "path.csv").exists()


def test_changed_mesh_is_refused(capsys, tmp_path: Path, sm465_scene: Path, lifted) -> None:
    folder = tmp_path / "build"
    shutil.copytree(sm465_scene.parent, folder)
    data = json.loads((folder / sm465_scene.name).read_text())
    stl = folder / data["bodies"][2]["mesh"]
    m = trimesh.load(stl, process=False, force="mesh")
    m.vertices[0] += 0.5
    m.export(stl)
    f = tmp_path / "path.csv"
    write_path(f, lifted)
    line = _one_line_error(*_run(capsys, f, "--scene", folder / sm465_scene.name)[::2])
    assert line.startswith(f"verify: error: {stl}: sha256 ") and "recorded for body" in line


def test_repeated_poses_are_checked_once(sm465_scene: Path, lifted, capsys) -> None:
    """10,000 copies of a pose took minutes (each one re-certified, its clearance
    recomputed): a segment without motion is its end pose, checked once."""
    from geometry.collision import CollisionWorld

    world = CollisionWorld.from_scene(sm465_scene)
    poses = np.vstack([np.repeat(lifted[:1], 5000, axis=0), np.repeat(lifted[1:], 5000, axis=0)])
    before = world.stats["motion_checks"]
    assert check_poses(world, poses, False).ok
    assert world.stats["motion_checks"] - before == 2  # the first segment and the move
