"""The C++ OMPL runner through its Python driver: it builds, solves Easy, is seeded,
refuses bad input in one line, and its paths and logs feed our certificate and the
Planner Arena database."""

from __future__ import annotations

import sqlite3
from pathlib import Path

import numpy as np
import pytest

from benchmarks.arena_db import build_database
from benchmarks.cpp_runner import CppRun, check_path, run_planner
from benchmarks.ompl_build import _missing_packages
from benchmarks.ompl_log import read_log, write_log
from benchmarks.run_log import RUN_PROPERTIES, log_from_runs
from geometry.errors import InputError
from geometry.omplapp import read_cfg
from tests.omplapp_data import suite_file


@pytest.fixture(scope="module")
def easy_run(runner: Path, tmp_path_factory: pytest.TempPathFactory) -> CppRun:
    out = tmp_path_factory.mktemp("easy_rrtconnect")
    return run_planner(suite_file("Easy.cfg"), "RRTConnect", 7, out, time_limit=10, binary=runner)


def test_solves_easy_with_rrtconnect(easy_run: CppRun) -> None:
    problem = read_cfg(suite_file("Easy.cfg"))
    assert easy_run.solved and easy_run.status == "Exact solution"
    assert 0 < easy_run.time_s < 10 and easy_run.collision_checks > 0
    assert 0 < easy_run.result["cpu_time"] and easy_run.result["checks_per_cpu_second"] > 0
    assert easy_run.path is not None and easy_run.result["path_valid"]
    np.testing.assert_allclose(easy_run.path[0], problem.start_state, atol=1e-12)
    np.testing.assert_allclose(easy_run.path[-1], problem.goal_state, atol=1e-12)
    # OMPL's defaults: 1 % of the space's extent (position box diagonal + pi/2 for SO(3))
    extent = np.linalg.norm(problem.bounds_max - problem.bounds_min) + np.pi / 2
    assert easy_run.result["max_extent"] == pytest.approx(extent)
    assert easy_run.result["longest_valid_segment"] == pytest.approx(0.01 * extent)


def test_the_runner_path_is_certified_by_our_certificate(easy_run: CppRun) -> None:
    from benchmarks.race.common import certify_path
    from geometry.omplapp_world import collision_world, load_scene

    world = collision_world(load_scene(suite_file("Easy.cfg")))
    assert easy_run.path is not None
    assert all(world.is_free(p) for p in easy_run.path)
    assert certify_path(world, easy_run.path, describe=False).certified


def test_same_seed_same_path(easy_run: CppRun, runner: Path, tmp_path: Path) -> None:
    again = run_planner(suite_file("Easy.cfg"), "RRTConnect", 7, tmp_path, time_limit=10,
                        binary=runner)  # fmt: skip
    assert again.path is not None and easy_run.path is not None
    np.testing.assert_array_equal(again.path, easy_run.path)
    assert again.collision_checks == easy_run.collision_checks


def test_stored_path_is_valid_for_ompl_itself(runner: Path) -> None:
    verdict = check_path(suite_file("Easy.cfg"), suite_file("Easy.path"), binary=runner)
    assert verdict["states"] == 40
    assert (verdict["invalid_states"], verdict["invalid_motions"]) == (0, 0)


@pytest.mark.parametrize(
    ("planner", "seed", "needle"),
    [
        ("RRTFast", 1, "--planner RRTFast: unknown planner; known: RRTConnect, RRT"),
        ("RRT", 0, "--seed 0: must be a whole number in 1..4294967295"),
    ],
)
def test_bad_options_give_one_line(
    runner: Path, tmp_path: Path, planner: str, seed: int, needle: str
) -> None:
    with pytest.raises(InputError) as err:
        run_planner(suite_file("Easy.cfg"), planner, seed, tmp_path, time_limit=1, binary=runner)
    assert needle in str(err.value) and "\n" not in str(err.value)
    assert not (tmp_path / "result.json").exists()


def test_bad_cfg_names_file_and_line(runner: Path, tmp_path: Path) -> None:
    text = suite_file("Easy.cfg").read_text().replace("goal.z = -400.0", "goal.z = -4OO")
    cfg = tmp_path / "Easy.cfg"
    cfg.write_text(text)
    for mesh in ("Easy_robot.dae", "Easy_env.dae"):
        (tmp_path / mesh).symlink_to(suite_file(mesh))
    with pytest.raises(InputError, match=rf"{cfg}:14: goal.z = -4OO: not a finite number"):
        run_planner(cfg, "RRT", 1, tmp_path / "out", time_limit=1, binary=runner)


def test_runs_make_an_ompl_log_and_an_arena_database(easy_run: CppRun, tmp_path: Path) -> None:
    log = log_from_runs("Easy", [easy_run], certified={("RRTConnect", 7): True})
    write_log(tmp_path / "easy.log", log)
    back = read_log(tmp_path / "easy.log")
    (planner,) = back.planners
    assert planner.name == "geometric_RRTConnect" and planner.properties == list(RUN_PROPERTIES)
    assert planner.column("certified") == ["1"] and planner.column("seed") == ["7"]
    db = sqlite3.connect(build_database(tmp_path / "arena.db", [tmp_path / "easy.log"]))
    row = db.execute("SELECT solved, status, certified, collision_checks, time FROM runs")
    assert row.fetchone() == (1, 6, 1, easy_run.collision_checks, pytest.approx(easy_run.time_s))
    assert db.execute("SELECT version FROM experiments").fetchone() == ("OMPL 1.5.2",)


def test_missing_packages_are_named_from_cmakes_errors() -> None:
    output = (
        'CMake Error at CMakeLists.txt:12 (find_package):\n  By not providing "Findfcl.cmake" '
        "in CMAKE_MODULE_PATH ...\n  Could not find a package configuration file provided by\n"
        '  "fcl" with any of the following names:\n'
    )
    assert _missing_packages(output) == ["libfcl-dev"]
