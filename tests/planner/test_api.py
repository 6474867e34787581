"""planner.api: scenes, problems, planning and verification as plain data, and the same
bytes as the command line."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from geometry.errors import InputError
from geometry.formats.path_csv import read_path, write_path
from planner.api import Planned, Scene, build_scene, load_problem, plan, verify
from scripts import plan as plan_cli
from scripts import verify as verify_cli
from tests.test_readme import PEG_PROBLEM, PEG_SCAD


@pytest.fixture(scope="module")
def peg(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Scene, Path]:
    """The peg-in-a-plate assembly built once: (folder, its scene, the problem file)."""
    folder = tmp_path_factory.mktemp("peg")
    (folder / "peg.scad").write_text(PEG_SCAD)
    problem = folder / "peg.toml"
    problem.write_text(PEG_PROBLEM)
    return folder, build_scene(folder / "peg.scad", folder / "build"), problem


@pytest.fixture(scope="module")
def planned(peg: tuple[Path, Scene, Path], tmp_path_factory: pytest.TempPathFactory) -> Planned:
    """The peg's plan written by the API (seed 1)."""
    _, scene, problem = peg
    out = tmp_path_factory.mktemp("api_out")
    return plan(load_problem(problem, scene=scene, seed=1), out)


def test_build_scene_reads_a_built_scene_as_it_is(peg: tuple[Path, Scene, Path]) -> None:
    folder, scene, _ = peg
    assert scene.path == folder / "build" / "scene.json" and scene.bodies == ("plate", "peg")
    assert build_scene(scene.path) == scene  # a scene.json is read, not rebuilt


def test_build_scene_locates_a_scad_error(tmp_path: Path) -> None:
    bad = tmp_path / "bad.scad"
    bad.write_text("cube([1, 2, 3]);\nsphere(r = );\n")
    with pytest.raises(InputError, match=r"bad\.scad:2"):
        build_scene(bad, tmp_path / "build")
    assert not (tmp_path / "build" / "scene.json").exists()


def test_load_problem_applies_overrides_and_settings(peg: tuple[Path, Scene, Path]) -> None:
    _, scene, problem = peg
    p = load_problem(
        problem, scene=scene, seed=7, time_limit=12.5, settings=["planner.clearance_mm=0.25"]
    )
    assert p.scene == scene.path and p.moving == "peg"
    assert (p.planner.seed, p.planner.time_limit, p.planner.clearance) == (7, 12.5, 0.25)
    with pytest.raises(InputError, match="--seed"):
        load_problem(problem, seed="minus one")


def test_plan_writes_the_command_lines_bytes(
    planned: Planned, peg: tuple[Path, Scene, Path], tmp_path: Path
) -> None:
    _, scene, problem = peg
    assert planned.solved and planned.out_dir is not None
    assert [f.name for f in planned.files] == [
        "path.csv",
        "trajectory.csv",
        "tree.npz",
        "plan.json",
    ]
    np.testing.assert_array_equal(planned.path, read_path(planned.out_dir / "path.csv"))
    assert planned.duration_s > 0 and planned.min_clearance_mm > 0
    cli_out = tmp_path / "cli"
    argv = ["--problem", str(problem), "--scene", str(scene.path), "--seed", "1"]
    assert plan_cli.entry([*argv, "--out", str(cli_out), "--no-render", "--no-progress"]) == 0
    for name in ("path.csv", "trajectory.csv"):
        assert (cli_out / name).read_bytes() == (planned.out_dir / name).read_bytes(), name


def test_plan_without_a_folder_writes_nothing(peg: tuple[Path, Scene, Path]) -> None:
    _, scene, problem = peg
    result = plan(load_problem(problem, scene=scene, seed=1))
    assert result.solved and result.out_dir is None and result.files == ()


def test_verify_agrees_with_the_command_line(
    planned: Planned, peg: tuple[Path, Scene, Path], tmp_path: Path
) -> None:
    assert planned.out_dir is not None
    good = verify(planned.out_dir / "path.csv")
    assert good.ok and good.what == "segments" and good.checked == len(planned.path) - 1
    assert good.min_clearance_mm == pytest.approx(planned.min_clearance_mm)
    assert verify(planned.out_dir / "trajectory.csv").what == "sample pairs"
    # a waypoint moved into the plate: the first failing segment, as scripts.verify says
    bad_dir = tmp_path / "bad"
    bad_dir.mkdir()
    poses = planned.path.copy()
    poses = np.vstack([poses[:1], [[0.0, 60.0, 0.0, *poses[0, 3:]]], poses[1:]])
    write_path(bad_dir / "path.csv", poses)
    scene_json = peg[1].path
    bad = verify(bad_dir / "path.csv", scene=scene_json, moving="peg")
    assert not bad.ok and bad.segment == 0 and bad.reason
    argv = [str(bad_dir / "path.csv"), "--scene", str(scene_json), "--moving", "peg"]
    assert verify_cli.entry(argv) == 1
    with pytest.raises(InputError, match="clearance_mm"):
        verify(planned.out_dir / "path.csv", clearance_mm=-1.0)
    with pytest.raises(InputError, match="missing.csv"):
        verify(tmp_path / "missing.csv")
