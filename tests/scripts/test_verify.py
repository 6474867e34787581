"""scripts.verify as a subprocess: certified, not certified, and every kind of bad input."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from geometry.formats.path_csv import write_path
from geometry.formats.plan_json import Interpolation, Plan, Release, TrajectorySummary, write_plan
from geometry.formats.scene_json import read_scene
from geometry.formats.trajectory_csv import write_trajectory
from geometry.pose import matrix_to_pose

REPO = Path(__file__).resolve().parents[2]
MOVING = "primary_shaft_assembly"


def run_verify(*args: str | Path) -> subprocess.CompletedProcess[str]:
    """Run ``python -m scripts.verify`` from the repo root."""
    return subprocess.run(
        [sys.executable, "-m", "scripts.verify", *map(str, args)],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=300,
    )


@pytest.fixture(scope="module")
def start(sm465_scene: Path) -> np.ndarray:
    """The mainshaft's assembled pose."""
    body = next(b for b in read_scene(sm465_scene).bodies if b.name == MOVING)
    return matrix_to_pose(body.placement)


def _up(pose: np.ndarray, dz: float, dx: float = 0.0) -> np.ndarray:
    p = pose.copy()
    p[0] += dx
    p[2] += dz
    return p


def _plan(folder: Path, release: bool = True, ref=None, contact=None) -> None:
    """A plan.json sidecar flagging the release (written by the format's writer)."""
    plan = Plan(
        release_segment=release,
        interpolation=None if ref is None else Interpolation(reference_point=tuple(ref)),
        release=None if contact is None else Release(contact_travel_mm=contact),
    )
    write_plan(folder / "plan.json", plan)


@pytest.fixture(scope="module")
def release_end(sm465_scene: Path) -> np.ndarray:
    """The end of the planner's release out of the assembled pose."""
    from geometry.collision import CollisionWorld
    from geometry.collision.release import find_release

    return find_release(CollisionWorld.from_scene(sm465_scene)).end


@pytest.fixture()
def good_path(tmp_path: Path, start: np.ndarray, release_end: np.ndarray) -> Path:
    """Start -> the release (leaving every contact at once) -> lift 12 mm, with a
    plan.json flagging it."""
    p = tmp_path / "out" / "path.csv"
    write_path(p, [start, release_end, _up(release_end, 12.0)])
    _plan(p.parent, contact=0.0)
    return p


def test_certified_path_exits_0(good_path: Path, sm465_scene: Path) -> None:
    """The flagged release plus a free lift: certified, min clearance printed, the release
    line names the separation."""
    res = run_verify(good_path, "--scene", sm465_scene)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "certified free" in res.stdout and "min clearance" in res.stdout
    line = next(x for x in res.stdout.splitlines() if x.startswith("segment 0 (release)"))
    assert "smallest normal speed" in line and line.endswith(": ok")


def test_sliding_release_exits_1(tmp_path: Path, start: np.ndarray, sm465_scene: Path) -> None:
    """The old release, a +z lift of 5.4 mm that slides on the gear faces at x = 6 mm, is
    refused even though it never interpenetrates; stating 4.5 mm of contact travel does
    not help past --max-contact-travel-mm."""
    p = tmp_path / "path.csv"
    write_path(p, [start, _up(start, 5.4), _up(start, 12.0)])
    _plan(tmp_path)  # no contact travel stated: 0
    res = run_verify(p, "--scene", sm465_scene)
    assert res.returncode == 1
    assert "NOT certified free: segment 0" in res.stdout
    assert "does not leave every contact at once" in res.stdout
    assert "still touching at 4.3" in res.stdout
    _plan(tmp_path, contact=4.5)
    res = run_verify(p, "--scene", sm465_scene)
    assert res.returncode == 1 and "--max-contact-travel-mm" in res.stdout


def test_reference_point_option(good_path: Path, sm465_scene: Path) -> None:
    """--reference-point overrides plan.json (translations are the same motion for any)."""
    res = run_verify(good_path, "--scene", sm465_scene, "--reference-point", "0,0,100")
    assert res.returncode == 0, res.stdout + res.stderr
    assert "[0.0, 0.0, 100.0]" in res.stdout


def test_unflagged_touching_start_exits_1(good_path: Path, sm465_scene: Path) -> None:
    """Without the release flag the touching start cannot be certified: segment 0."""
    _plan(good_path.parent, release=False)
    res = run_verify(good_path, "--scene", sm465_scene)
    assert res.returncode == 1
    assert "NOT certified free: segment 0" in res.stdout


def test_colliding_segment_exits_1(
    tmp_path: Path, start: np.ndarray, release_end: np.ndarray, sm465_scene: Path
) -> None:
    """Released, lifted, then 30 mm along -x back at the assembled height: segment 2
    fails."""
    p = tmp_path / "path.csv"
    write_path(p, [start, release_end, _up(start, 10.0), _up(start, 0.0, dx=-30.0)])
    _plan(tmp_path, contact=0.0)
    res = run_verify(p, "--scene", sm465_scene)
    assert res.returncode == 1
    assert "NOT certified free: segment 2" in res.stdout and "pose [" in res.stdout


def test_a_piece_inside_an_obstacle_exits_1(tmp_path: Path) -> None:
    """Two cubes, the second inside a vault: every segment certifies (no surface is ever
    near), so only the per-piece volume check at the first pose can refuse the path."""
    from tests.planner.scenes import box, cubes, write_scene

    pair = cubes(10.0, (-20.0, 0.0, 0.0), (20.0, 0.0, 0.0))
    scene = write_scene(
        tmp_path / "scene",
        {"pair": (pair, np.eye(4)), "vault": (box((60.0,) * 3, (20.0, 0.0, 0.0)), np.eye(4))},
    )
    p = tmp_path / "path.csv"
    start = np.array([0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
    write_path(p, [start, start + [0.0, 5.0, 0.0, 0.0, 0.0, 0.0, 0.0]])
    res = run_verify(p, "--scene", scene, "--moving", "pair")
    assert res.returncode == 1, res.stdout + res.stderr
    assert "NOT certified free: segment 0" in res.stdout
    assert "piece 2 of 2 of the body (centre [20, 0, 0] mm, local) lies wholly inside vault" in (
        res.stdout
    )


def _trajectory(folder: Path, poses: list[np.ndarray]) -> Path:
    """A trajectory file through ``poses`` (1 s apart), beside a plan.json flagging the release."""
    p = folder / "trajectory.csv"
    write_trajectory(
        p, np.arange(len(poses), dtype=float), np.array(poses), np.zeros((len(poses), 6))
    )
    plan = Plan(
        release_segment=True,
        release=Release(contact_travel_mm=0.0),
        trajectory=TrajectorySummary(release_samples=2),
    )
    write_plan(folder / "plan.json", plan)
    return p


def test_trajectory_file_is_checked_pair_by_pair(
    tmp_path: Path, start: np.ndarray, release_end: np.ndarray, sm465_scene: Path
) -> None:
    """A trajectory.csv: two release pairs (the first from the touching start gets the
    release proof), then every pair of samples certified; a sample moved back into the
    case makes its pairs fail, named by index; a first pair that slides is refused."""
    from geometry.collision import CollisionWorld
    from geometry.collision.release import find_release
    from geometry.pose import interpolate

    ref = CollisionWorld.from_scene(sm465_scene).reference_point
    assert find_release(CollisionWorld.from_scene(sm465_scene)).end is not None
    mid = interpolate(start, release_end, 0.5, ref)
    poses = [start, mid, release_end, _up(release_end, 4.0), _up(release_end, 8.0)]
    poses.append(_up(release_end, 12.0))
    good = _trajectory(tmp_path / "good", poses)
    res = run_verify(good, "--scene", sm465_scene)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "5 sample pairs" in res.stdout and "segment 0 (release)" in res.stdout
    bad_poses = list(poses)
    bad_poses[4] = _up(start, 0.0, dx=-30.0)
    res = run_verify(_trajectory(tmp_path / "bad", bad_poses), "--scene", sm465_scene)
    assert res.returncode == 1
    assert "NOT certified free: segment 3" in res.stdout  # samples 3-4
    slide = list(poses)
    slide[1] = _up(start, 2.0)  # a pure lift slides on the gear faces at x = 6 mm
    res = run_verify(_trajectory(tmp_path / "slide", slide), "--scene", sm465_scene)
    assert res.returncode == 1 and "NOT certified free: segment 0" in res.stdout


def test_bad_trajectory_file_exit_2(tmp_path: Path, sm465_scene: Path) -> None:
    p = tmp_path / "trajectory.csv"
    p.write_text("t,x,y,z,qw,qx,qy,qz\n0,0,0,0,1,0,0,0\n0,1,0,0,1,0,0,0\n")
    res = run_verify(p, "--scene", sm465_scene)
    assert res.returncode == 2 and "times must increase" in res.stderr


# ---------------------------------------------------------------------------------------
# bad input: exit 2 with a message naming the problem


def test_missing_scene(good_path: Path, tmp_path: Path) -> None:
    """A scene.json that does not exist."""
    res = run_verify(good_path, "--scene", tmp_path / "none" / "scene.json")
    assert res.returncode == 2 and "scene file not found" in res.stderr


def test_malformed_scene(good_path: Path, tmp_path: Path) -> None:
    """A scene.json that is not JSON."""
    bad = tmp_path / "scene.json"
    bad.write_text("{ nope")
    res = run_verify(good_path, "--scene", bad)
    assert res.returncode == 2 and "scene.json" in res.stderr


def test_missing_stl(good_path: Path, sm465_scene: Path, tmp_path: Path) -> None:
    """A scene whose STL is gone."""
    copy = tmp_path / "scene"
    shutil.copytree(sm465_scene.parent, copy)
    stl = copy / json.loads(sm465_scene.read_text())["bodies"][0]["mesh"]
    stl.unlink()
    res = run_verify(good_path, "--scene", copy / sm465_scene.name)
    assert res.returncode == 2 and "mesh file not found" in res.stderr


def test_unknown_moving_body(good_path: Path, sm465_scene: Path) -> None:
    """The error lists the scene's bodies."""
    res = run_verify(good_path, "--scene", sm465_scene, "--moving", "flywheel")
    assert res.returncode == 2
    assert "moving: 'flywheel' is not a body of" in res.stderr and "case" in res.stderr


@pytest.mark.parametrize(
    "text, pattern",
    [
        ("x,y,z,qw,qx,qy,qz\n0,0,0,1,0,0,0\n", "at least 2 poses"),
        ("a,b,c\n1,2,3\n", "header must be"),
        ("x,y,z,qw,qx,qy,qz\n0,0,0,1,0,0,0\n0,0,zz,1,0,0,0\n", "row 3, column z"),
        ("x,y,z,qw,qx,qy,qz\n0,0,0,1,0,0,0\n0,0,0,2,0,0,0\n", "quaternion norm"),
    ],
)
def test_bad_path_file(tmp_path: Path, sm465_scene: Path, text: str, pattern: str) -> None:
    """Malformed path files."""
    p = tmp_path / "path.csv"
    p.write_text(text)
    res = run_verify(p, "--scene", sm465_scene)
    assert res.returncode == 2 and pattern in res.stderr and "path.csv" in res.stderr


def test_missing_path_file(tmp_path: Path, sm465_scene: Path) -> None:
    """A path file that does not exist."""
    res = run_verify(tmp_path / "nope.csv", "--scene", sm465_scene)
    assert res.returncode == 2 and "path file not found" in res.stderr


def test_bad_reference_point_and_plan(good_path: Path, sm465_scene: Path) -> None:
    """A malformed --reference-point, then a malformed plan.json."""
    res = run_verify(good_path, "--scene", sm465_scene, "--reference-point", "1,2")
    assert res.returncode == 2 and "--reference-point" in res.stderr
    (good_path.parent / "plan.json").write_text("[not json")
    res = run_verify(good_path, "--scene", sm465_scene)
    assert res.returncode == 2 and "plan.json" in res.stderr
    bad = {"release_segment": True, "release": {"contact_travel_mm": "none"}}
    (good_path.parent / "plan.json").write_text(json.dumps(bad))
    res = run_verify(good_path, "--scene", sm465_scene)
    assert res.returncode == 2 and "release.contact_travel_mm" in res.stderr
