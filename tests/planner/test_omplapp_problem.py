"""OMPL.app cfgs as problems: read as they are, planned, verified and rendered from their
outputs; OMPL.app's stored solutions verified by scripts.verify. Skipped (with the reason)
when the shared problems are absent."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from geometry.formats.path_csv import read_path
from geometry.omplapp import read_cfg
from planner.omplapp_problem import load_any_problem as load_problem
from tests.omplapp_data import suite_file


def test_a_cfg_is_a_problem_with_its_start_goal_bounds_and_time_limit() -> None:
    cfg = suite_file("cubicles.cfg")
    p, raw = load_problem(cfg), read_cfg(cfg)
    assert p.source == cfg and p.scene == cfg and p.moving == "robot"
    np.testing.assert_array_equal(p.start, raw.start_state)
    np.testing.assert_array_equal(p.goal, raw.goal_state)
    np.testing.assert_array_equal(p.bounds.lo, raw.bounds_min)
    np.testing.assert_array_equal(p.bounds.hi, raw.bounds_max)
    assert p.planner.time_limit == raw.time_limit == 20.0
    assert p.planner_given == frozenset({"time_limit"})
    assert not p.world.workbench and p.world.reference_point == "origin"


def test_plan_verify_render_easy_from_its_cfg(tmp_path: Path, capsys) -> None:
    """``scripts.plan --problem Easy.cfg`` as it is (short limit): a certified path from
    the cfg's start to its goal in OMPL.app's robot frame; plan.json records the source,
    the world (no workbench, open surfaces) and the derived lengths; scripts.verify finds
    the scene in plan.json and certifies path and trajectory; the figures render."""
    from render.pipeline import render_all
    from scripts.plan import entry as plan
    from scripts.verify import entry as verify

    cfg = suite_file("Easy.cfg")
    out = tmp_path / "out"
    args = ["--problem", str(cfg), "--time-limit", "15", "--out", str(out)]
    assert plan([*args, "--no-render", "--no-progress"]) == 0
    err = capsys.readouterr().err
    assert "robot, env are open surfaces" in err and "no volumes" in err
    path, raw = read_path(out / "path.csv"), read_cfg(cfg)
    np.testing.assert_allclose(path[0], raw.start_state, atol=1e-12)
    np.testing.assert_allclose(path[-1], raw.goal_state, atol=1e-12)
    doc = json.loads((out / "plan.json").read_text())
    assert doc["certified"] and doc["problem"]["file"] == str(cfg)
    assert doc["interpolation"]["reference_point"] == [0.0, 0.0, 0.0]
    world = doc["world"]
    assert world["scene_kind"] == "OMPL.app cfg" and world["workbench"] is False
    assert world["open_surfaces"] == ["robot", "env"] and world["surface_only"] is True
    assert doc["scale_defaults"]["values"]["resolution"]["source"] == "derived"
    assert "workbench" not in doc["start_contact"]["colliding"]
    assert verify([str(out / "path.csv")]) == 0
    assert verify([str(out / "trajectory.csv")]) == 0
    text = capsys.readouterr().out
    assert "certified free" in text and "open surfaces" in text
    files = render_all(out, progress=False, animation=False)
    assert (out / "report.md") in files and (out / "figures" / "path.png") in files
    report = (out / "report.md").read_text()
    assert "SM-465" not in report and "with no workbench" in report


def test_verify_finds_the_cfg_of_a_stored_solution(capsys) -> None:
    """An OMPL.app .path file: read (x y z qx qy qz qw), checked against its cfg beside it,
    with OMPL.app's conventions; certified, and the message says what was checked."""
    from scripts.verify import entry as verify

    assert verify([str(suite_file("Easy.path"))]) == 0
    text = capsys.readouterr().out
    assert "Easy.cfg (moving robot, reference point [0.0, 0.0, 0.0]" in text
    assert "checked by their surfaces only" in text
    assert "certified free" in text


def test_a_problem_file_may_name_a_cfg_as_its_scene(tmp_path: Path) -> None:
    """``scene = "cubicles.cfg"`` in a TOML: the bodies robot and env, OMPL.app's world
    conventions by default (no workbench, the robot frame's origin), the file's own
    start, goal and options; ``[world]`` may still change them."""
    from geometry.world_options import OMPLAPP_WORLD
    from planner.pipeline import prepare

    cfg = suite_file("cubicles.cfg")
    raw = read_cfg(cfg)
    goal = ", ".join(repr(float(v)) for v in raw.goal_state[:3])
    text = f'scene = "{cfg}"\nmoving = "robot"\n[goal]\nposition = [{goal}]\n'
    lo, hi = (", ".join(repr(float(v)) for v in b) for b in (raw.bounds_min, raw.bounds_max))
    text += f"[bounds]\nlo = [{lo}]\nhi = [{hi}]\n[planner]\nresolution_mm = 4.0\n"
    p = tmp_path / "p.toml"
    p.write_text(text)
    problem = load_problem(p)
    assert problem.world == OMPLAPP_WORLD
    setup = prepare(problem)
    np.testing.assert_allclose(setup.start, raw.start_state)
    assert not setup.world.workbench and setup.problem.planner.resolution == 4.0
    np.testing.assert_array_equal(setup.world.reference_point, np.zeros(3))
    p.write_text(text + '[world]\nreference_point = "bbox"\n')
    assert load_problem(p).world.reference_point == "bbox"
    assert not load_problem(p).world.workbench
