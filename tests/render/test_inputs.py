"""Loading and validating plan outputs: good input loads, bad input names the file."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from geometry.errors import InputError
from geometry.pose import reference_point_world
from render.inputs import load_outputs, sample_trajectory


def test_loads_synthetic(plan_copy: Path) -> None:
    o = load_outputs(plan_copy)
    assert o.moving == "primary_shaft_assembly"
    assert set(o.scene.bodies) == {"case", "countershaft", "primary_shaft_assembly"}
    assert o.moving_body.face_colors is not None
    assert o.path.shape[1] == 7 and o.trajectory.shape[1] == 7
    assert o.bench_z == pytest.approx(-12.5)
    assert len(o.trees.start_poses) == 30 and len(o.trees.goal_poses) == 20


def test_sample_trajectory_hits_rows_and_clamps(plan_copy: Path) -> None:
    o = load_outputs(plan_copy)
    np.testing.assert_allclose(o.poses_at(o.times[0]), o.trajectory[0], atol=1e-9)
    np.testing.assert_allclose(o.poses_at(o.times[-1] + 5.0), o.trajectory[-1], atol=1e-9)
    mid = sample_trajectory(o.times, o.trajectory, (o.times[3] + o.times[4]) / 2, o.reference_point)
    c = reference_point_world(mid, o.reference_point)
    c3, c4 = reference_point_world(o.trajectory[3:5], o.reference_point)
    np.testing.assert_allclose(c, (c3 + c4) / 2, atol=1e-6)


def _expect(out: Path, name: str, match: str = "") -> None:
    with pytest.raises(InputError) as ei:
        load_outputs(out)
    msg = str(ei.value)
    assert name in msg, msg
    assert match in msg, msg


def test_missing_plan(plan_copy: Path) -> None:
    (plan_copy / "plan.json").unlink()
    _expect(plan_copy, "plan.json", "not found")


def test_missing_scene(plan_copy: Path) -> None:
    (plan_copy.parent / "build" / "scene.json").unlink()
    _expect(plan_copy, "scene.json")


def test_empty_start_tree(plan_copy: Path) -> None:
    z = dict(np.load(plan_copy / "tree.npz"))
    z["start_tree_poses"] = np.zeros((0, 7))
    z["start_tree_parents"] = np.zeros((0,), dtype=np.int64)
    np.savez(plan_copy / "tree.npz", **z)
    _expect(plan_copy, "tree.npz", "empty")


def test_trajectory_for_another_scene(plan_copy: Path) -> None:
    rows = np.loadtxt(plan_copy / "trajectory.csv", delimiter=",", skiprows=1)
    rows[:, 1] += 250.0
    np.savetxt(
        plan_copy / "trajectory.csv", rows, delimiter=",", comments="", header="t,x,y,z,qw,qx,qy,qz"
    )
    _expect(plan_copy, "trajectory.csv", "another")


def test_path_not_at_scene_start(plan_copy: Path) -> None:
    rows = np.loadtxt(plan_copy / "path.csv", delimiter=",", skiprows=1)
    rows[0, 2] += 10.0
    np.savetxt(plan_copy / "path.csv", rows, delimiter=",", comments="", header="x,y,z,qw,qx,qy,qz")
    _expect(plan_copy, "path.csv", "start")


def test_reference_point_of_another_body(plan_copy: Path) -> None:
    plan = json.loads((plan_copy / "plan.json").read_text())
    plan["interpolation"]["reference_point"] = [0.0, 0.0, 0.0]
    (plan_copy / "plan.json").write_text(json.dumps(plan))
    _expect(plan_copy, "plan.json", "reference point")


def test_unknown_moving_body(plan_copy: Path) -> None:
    plan = json.loads((plan_copy / "plan.json").read_text())
    plan["moving"] = "input_shaft"
    (plan_copy / "plan.json").write_text(json.dumps(plan))
    _expect(plan_copy, "plan.json", "input_shaft")


def test_bad_trajectory_header(plan_copy: Path) -> None:
    text = (plan_copy / "trajectory.csv").read_text().splitlines()
    text[0] = "time,x,y,z,qw,qx,qy,qz"
    (plan_copy / "trajectory.csv").write_text("\n".join(text))
    _expect(plan_copy, "trajectory.csv", "header")


def test_face_colours_wrong_shape(plan_copy: Path) -> None:
    p = plan_copy.parent / "build" / "meshes" / "primary_shaft_assembly.colors.npy"
    np.save(p, np.zeros((3, 4), dtype=np.uint8))
    _expect(plan_copy, "colors.npy", "shape")
