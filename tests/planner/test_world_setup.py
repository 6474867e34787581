"""Problems whose scene is a list of mesh files, and the [world] options through the
pipeline: workbench off / at a height, open surfaces, true messages."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import trimesh

from geometry.errors import InputError
from planner.output import write_success
from planner.pipeline import prepare, run
from planner.problem import load_problem


def _box(extents, centre=(0.0, 0.0, 0.0)) -> trimesh.Trimesh:
    m = trimesh.creation.box(extents=extents)
    m.apply_translation(centre)
    return m


def _two_sided(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    """Every triangle twice, once per winding (OMPL.app's meshes): an open surface."""
    return trimesh.Trimesh(mesh.vertices, np.vstack([mesh.faces, mesh.faces[:, ::-1]]))


@pytest.fixture()
def meshes(tmp_path: Path) -> Path:
    """A 10 mm cube (OBJ), a 20 mm thick wall (STL; placed: x = 20..40, z = -20..80) with
    the same wall as an open two-sided surface (PLY), and a floor slab (OFF), z = -30..-20."""
    _box((10.0, 10.0, 10.0)).export(tmp_path / "cube.obj")
    _box((20.0, 200.0, 100.0)).export(tmp_path / "wall.stl")
    _two_sided(_box((20.0, 200.0, 100.0))).export(tmp_path / "wall_open.ply")
    _box((400.0, 400.0, 10.0), (0.0, 0.0, -25.0)).export(tmp_path / "floor.off")
    return tmp_path


def _problem(folder: Path, wall: str = "wall.stl", world: str = "", start=(0.0, 0.0, 0.0),
             goal: str = "position = [0.0, 0.0, 60.0]", bounds: bool = True) -> Path:  # fmt: skip
    text = f"""moving = "cube"
[[bodies]]
name = "cube"
mesh = "cube.obj"
position = {list(start)}
[[bodies]]
name = "wall"
mesh = "{wall}"
position = [30.0, 0.0, 30.0]
color = [0.2, 0.4, 0.8]
[[bodies]]
name = "floor"
mesh = "floor.off"
[world]
{world}
[goal]
{goal}
"""
    if bounds:
        text += "[bounds]\nlo = [-100.0, -100.0, -60.0]\nhi = [100.0, 100.0, 100.0]\n"
    text += "[planner]\ntime_limit_s = 20.0\n[shortcut]\niterations = 5\n"
    path = folder / "problem.toml"
    path.write_text(text)
    return path


def test_a_mesh_file_problem_plans_verifies_and_records_its_world(
    meshes: Path, tmp_path: Path
) -> None:
    """Cube, wall and floor from OBJ, STL and OFF files: planned, certified, written;
    plan.json names the TOML as the scene, the workbench top (the floor's lowest point
    by default) and the scale-aware lengths; scripts.verify re-checks the path in the same
    world."""
    from scripts.verify import entry as verify

    problem = load_problem(_problem(meshes))
    assert problem.scene == meshes / "problem.toml"
    setup = prepare(problem)
    assert setup.world.obstacle_names == ["wall", "floor", "workbench"]
    assert setup.world.bench_z == pytest.approx(-30.0)
    out = run(setup)
    assert out.path is not None
    write_success(tmp_path / "out", setup, out, 1.0)
    plan = json.loads((tmp_path / "out" / "plan.json").read_text())
    assert plan["scene"] == str(meshes / "problem.toml")
    assert plan["world"]["scene_kind"] == "mesh files (TOML)"
    assert plan["world"]["workbench_top_mm"] == pytest.approx(-30.0)
    assert plan["world"]["open_surfaces"] == [] and plan["world"]["surface_only"] is False
    values = plan["scale_defaults"]["values"]
    assert values["resolution"]["source"] == "derived"
    radius = plan["scale_defaults"]["radius_mm"]
    assert plan["options"]["planner"]["resolution_mm"] == pytest.approx(radius / 6.25)
    assert verify([str(tmp_path / "out" / "path.csv")]) == 0


def test_workbench_off_and_at_a_height(meshes: Path) -> None:
    """A start 10 mm below the floor's lowest point (the default workbench top): refused
    with its exact depth by default; planned from with the workbench off; a workbench
    put at z = -40 is the top the message measures from."""
    below = (0.0, 0.0, -35.0)  # cube z = -40..-30: 10 mm below the default top z = -30
    with pytest.raises(InputError, match=r"reaches 10 mm below the workbench top \(z = -30"):
        prepare(load_problem(_problem(meshes, start=below)))
    off = prepare(load_problem(_problem(meshes, start=below, world="workbench = false")))
    assert not off.world.workbench and off.world.bench_z < -60.0 - 2 * off.world.radius
    assert "workbench" not in off.start_contact["colliding"]
    assert [o["name"] for o in off.start_contact["obstacles"]] == ["wall", "floor"]
    assert off.world_record["workbench_top_mm"] is None
    at = _problem(meshes, start=(0.0, 0.0, -45.0), world="workbench_z_mm = -40.0")
    with pytest.raises(InputError, match=r"reaches 10 mm below the workbench top \(z = -40"):
        prepare(load_problem(at))


def test_the_default_goal_needs_a_workbench(meshes: Path) -> None:
    p = _problem(meshes, world="workbench = false", goal="", bounds=False)
    with pytest.raises(InputError, match="the default goal rests the body on the workbench"):
        prepare(load_problem(p))


def test_open_surfaces_are_stated_and_never_given_a_volume(meshes: Path) -> None:
    """The wall as an open two-sided surface: planning works on its surface, plan.json
    names it; a start crossing its surface is refused without any volume claim; the
    "error" policy refuses it outright."""
    setup = prepare(load_problem(_problem(meshes, wall="wall_open.ply")))
    assert setup.world.open_meshes == ["wall"]
    assert setup.world_record["surface_only"] is True
    assert setup.world_record["open_surfaces"] == ["wall"]
    assert "no volumes" in setup.world_record["not_checked"]
    crossing = _problem(meshes, wall="wall_open.ply", start=(18.0, 0.0, 0.0))
    with pytest.raises(InputError) as err:
        prepare(load_problem(crossing))
    text = str(err.value)
    assert "the body's surface meets wall; wall is an open surface" in text
    assert "touching cannot be told from penetrating" in text and "volume" not in text
    strict = _problem(meshes, wall="wall_open.ply", world='open_meshes = "error"')
    with pytest.raises(InputError, match="wall is not a closed solid"):
        prepare(load_problem(strict))


def test_a_penetrating_start_in_a_closed_solid_gets_its_volume(meshes: Path) -> None:
    """The same crossing start against the closed wall: the exact intersection volume."""
    crossing = _problem(meshes, start=(18.0, 0.0, 0.0))  # 3 mm into the wall (x >= 20)
    with pytest.raises(InputError, match=r"penetrates wall \(intersection volume 300 mm\^3\)"):
        prepare(load_problem(crossing))


def test_a_start_a_micrometre_in_names_its_pose_to_ten_digits(meshes: Path) -> None:
    """A start 1e-6 mm into the wall (the noise of a CAD export) read "pose [15, ...]":
    its pose is shown to 10 significant digits, so the overlap is visible."""
    crossing = _problem(meshes, start=(15.000001, 0.0, 0.0))  # face at x + 5, wall at 20
    with pytest.raises(InputError, match=r"pose \[15\.000001, 0, 0, 1, 0, 0, 0\]: the body pen"):
        prepare(load_problem(crossing))


def test_an_unknown_moving_body_names_the_problem_file_and_its_key(meshes: Path) -> None:
    """The error once named the scene file only; the key to fix is the problem's."""
    p = _problem(meshes)
    p.write_text(p.read_text().replace('moving = "cube"', 'moving = "cub"'))
    with pytest.raises(InputError) as err:
        prepare(load_problem(p))
    assert str(err.value).startswith(f"{p}: moving: 'cub' is not a body of ")
    assert str(err.value).endswith("bodies: cube, wall, floor")


def test_scene_and_bodies_exclude_each_other(meshes: Path) -> None:
    p = _problem(meshes)
    p.write_text('scene = "x.json"\n' + p.read_text())
    with pytest.raises(InputError, match=r"scene and \[\[bodies\]\] exclude each other"):
        load_problem(p)
