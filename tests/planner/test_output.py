"""Writing a plan's outputs: the records built from a run, read back by their formats."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from geometry.formats.path_csv import read_path
from geometry.formats.plan_json import read_plan
from geometry.formats.trajectory_csv import read_trajectory
from geometry.formats.tree_npz import read_tree
from planner.output import remove_stale, tree_file, write_failure, write_success
from planner.pipeline import Outcome, full_path, plan_only
from planner.trajectory import time_parameterize
from tests.planner.fakes import FakeWorld, fake_setup

START = np.array([-60.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
GOAL = np.array([60.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
PLANNER = "seed = 4\nstep_size_mm = 20.0\nresolution_mm = 2.0\nclearance_mm = 0.1"


@pytest.fixture(scope="module")
def solved(tmp_path_factory: pytest.TempPathFactory):  # noqa: ANN201
    """A Setup over a fake world with a wall, its planner result and an Outcome with a
    trajectory (no post-processing: the fake world has no certification backend)."""
    world = FakeWorld(visible=[((0.0, 0.0, 0.0), (5.0, 40.0, 40.0))])
    setup = fake_setup(tmp_path_factory.mktemp("output"), world, START, GOAL, PLANNER)
    res = plan_only(setup)
    assert res.solved
    traj = time_parameterize(setup.space, res.path, setup.problem.trajectory)
    outcome = Outcome(
        result=res,
        raw_path=full_path(setup, res.first_raw_path),
        path=res.path,
        trajectory=traj,
        min_clearance_mm=res.min_clearance_mm,
    )
    return setup, outcome


def test_success_writes_four_files_its_readers_take_back(solved, tmp_path: Path) -> None:  # noqa: ANN001
    setup, outcome = solved
    write_success(tmp_path, setup, outcome, total_s=1.5)
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "path.csv",
        "plan.json",
        "trajectory.csv",
        "tree.npz",
    ]
    np.testing.assert_array_equal(read_path(tmp_path / "path.csv"), outcome.path)  # exact
    tr = read_trajectory(tmp_path / "trajectory.csv")
    np.testing.assert_array_equal(tr.t, outcome.trajectory.t)
    np.testing.assert_array_equal(tr.poses, outcome.trajectory.poses)
    assert tr.has_velocity
    tree = read_tree(tmp_path / "tree.npz")
    np.testing.assert_array_equal(tree.solution_path, outcome.path)
    np.testing.assert_array_equal(tree.start_poses[0], START)
    np.testing.assert_array_equal(tree.goal_poses[0], GOAL)
    assert len(tree.start_poses) == outcome.result.start_tree.n_alive()
    plan = read_plan(tmp_path / "plan.json")
    assert plan.certified and plan.seed == 4 and plan.timing("total_s") == 1.5
    # the options block holds problem-file keys, as the problem's declarations give them
    assert plan.options == setup.problem.options_json()
    assert plan.options["planner"]["clearance_mm"] == 0.1
    assert plan.lengths["shortened"].waypoints == len(outcome.path)
    assert plan.trajectory.samples == len(outcome.trajectory.t)
    assert plan.trajectory.limits.max_velocity_mm_s == setup.problem.trajectory.max_velocity


def test_a_failure_writes_trees_and_plan_and_no_path(solved, tmp_path: Path) -> None:  # noqa: ANN001
    setup, outcome = solved
    (tmp_path / "path.csv").write_text("stale")
    (tmp_path / "trajectory.csv").write_text("stale")
    remove_stale(tmp_path)
    unsolved = replace(outcome.result, solved=False, path=None, time_to_certified_s=None)
    write_failure(tmp_path, setup, Outcome(result=unsolved), total_s=2.0)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plan.json", "tree.npz"]
    plan = read_plan(tmp_path / "plan.json")
    assert not plan.certified and not plan.solved
    assert plan.message == "no path found within the time limit of 60 s"
    assert read_tree(tmp_path / "tree.npz").solution_path.shape == (0, 7)


def test_the_exact_ends_are_the_tree_roots(solved) -> None:  # noqa: ANN001
    """With a release, its waypoints before the planning start root the start tree; with
    an approach pose (the planner's target), the goal roots the goal tree."""
    setup, outcome = solved
    touching = START - [0.0, 0.0, 2.0, 0, 0, 0, 0]
    mid = START - [0.0, 0.0, 1.0, 0, 0, 0, 0]
    rel = SimpleNamespace(waypoints=(touching, mid, START), end=START)
    below = GOAL - [0.0, 0.0, 30.0, 0, 0, 0, 0]
    with_ends = replace(setup, release=rel, approach=GOAL, goal=below)
    tf = tree_file(with_ends, outcome)
    n_start = outcome.result.start_tree.n_alive()
    assert len(tf.start_poses) == n_start + 2
    np.testing.assert_array_equal(tf.start_poses[:3], [touching, mid, START])
    assert list(tf.start_parents[:3]) == [-1, 0, 1]
    np.testing.assert_array_equal(tf.goal_poses[:2], [below, GOAL])
    assert list(tf.goal_parents[:2]) == [-1, 0]
    # with a lift-off the release's end is a vertex too (the planner starts beyond it)
    lifted = replace(with_ends, liftoff=START + [0.0, 0.0, 3.0, 0, 0, 0, 0])
    assert len(tree_file(lifted, outcome).start_poses) == n_start + 3
