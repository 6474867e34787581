"""scripts.plan end to end: small scenarios, the unsolvable case, the SM-465, determinism."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import trimesh

from geometry.collision import CollisionWorld
from geometry.formats.path_csv import read_path
from geometry.formats.tree_npz import KEYS
from scripts import plan as plan_cli
from scripts import verify as verify_cli
from tests.planner.scenes import box, box_in_closed_box, write_scene

REPO = Path(__file__).resolve().parents[2]


def _diff(a: trimesh.Trimesh, *cut: trimesh.Trimesh) -> trimesh.Trimesh:
    return trimesh.boolean.difference([a, *cut], engine="manifold")


def _problem(
    folder: Path,
    scene: Path,
    body: str,
    start: str,
    goal: str,
    lo: list[float],
    hi: list[float],
    extra: str = "",
    seed: int = 3,
    max_iterations: int = 40_000,
) -> Path:
    """A problem file for a scenario scene; the run is bounded by ``max_iterations``
    (deterministic), with a time limit far above it so that machine load cannot decide."""
    text = f'''scene = "{scene}"
moving = "{body}"
[start]
{start}
[goal]
{goal}
[bounds]
lo = {lo}
hi = {hi}
[planner]
seed = {seed}
time_limit_s = 600.0
max_iterations = {max_iterations}
step_size_mm = 40.0
goal_step_size_mm = 40.0
resolution_mm = 1.0
[shortcut]
iterations = 20
{extra}
'''
    p = folder / "problem.toml"
    p.write_text(text)
    return p


def _run(problem: Path, out: Path, *extra: str) -> int:
    return plan_cli.entry(
        ["--problem", str(problem), "--out", str(out), "--no-render", "--no-progress", *extra]
    )


def _verify(out: Path, scene: Path, body: str) -> int:
    return verify_cli.entry([str(out / "path.csv"), "--scene", str(scene), "--moving", body])


def _check_outputs(out: Path, start: np.ndarray | None = None) -> dict:
    path = read_path(out / "path.csv")
    plan = json.loads((out / "plan.json").read_text())
    assert plan["certified"] is True
    goal = np.array(plan["goal_pose"])
    np.testing.assert_array_equal(path[-1], goal)
    if start is not None:
        np.testing.assert_array_equal(path[0], start)
    traj = np.loadtxt(out / "trajectory.csv", delimiter=",", skiprows=1)
    header = "t,x,y,z,qw,qx,qy,qz,vx,vy,vz,wx,wy,wz\n"
    assert (out / "trajectory.csv").read_text().startswith(header)
    assert np.all(np.diff(traj[:, 0]) > 0) and traj[0, 0] == 0.0
    np.testing.assert_array_equal(traj[0, 1:8], path[0])
    np.testing.assert_array_equal(traj[-1, 1:8], path[-1])
    np.testing.assert_array_equal(traj[[0, -1], 8:], 0.0)  # at rest at both ends
    tj = plan["trajectory"]
    assert tj["duration_s"] == pytest.approx(traj[-1, 0])
    assert tj["duration_s"] < tj["rest_to_rest_duration_s"]
    for key, lim in (
        ("velocity_mm_s", "max_velocity_mm_s"),
        ("acceleration_mm_s2", "max_acceleration_mm_s2"),
        ("jerk_mm_s3", "max_jerk_mm_s3"),
    ):
        assert 0.0 < tj["reached"][key] <= tj["limits"][lim] * (1 + 1e-9)
    assert tj["min_clearance_mm"] >= plan["min_clearance_mm"]
    tree = np.load(out / "tree.npz")
    for key in KEYS:
        assert key in tree.files
    assert tree["start_tree_parents"][0] == -1 and tree["goal_tree_parents"][0] == -1
    np.testing.assert_allclose(tree["solution_path"], path, rtol=0, atol=1e-12)
    for key in ("to_certified_path_s", "total_s"):
        assert plan["timings"][key] > 0
    assert plan["interpolation"]["reference_point"] == pytest.approx(
        tree["reference_point"].tolist()
    )
    assert "start_contact" in plan and "release_segment" in plan
    # every consecutive pair of dense samples was re-certified, the release's included
    assert plan["trajectory"]["recertified_sample_pairs"] == len(traj) - 1
    return plan


@pytest.fixture(scope="module")
def peg_scene(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A plate 10 mm thick with a hole of radius 20; a peg of radius 8 and length 80."""
    folder = tmp_path_factory.mktemp("peg")
    hole = trimesh.creation.cylinder(radius=20.0, height=40.0, sections=48)
    hole.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [0, 1, 0]))
    plate = _diff(box((10.0, 300.0, 300.0)), hole)
    peg = trimesh.creation.cylinder(radius=8.0, height=80.0, sections=32)
    return write_scene(folder, {"peg": (peg, np.eye(4)), "plate": (plate, np.eye(4))})


def _peg_problem(tmp_path: Path, peg_scene: Path) -> Path:
    """The peg starts and ends across the hole (axis along y): it must turn to pass."""
    return _problem(
        tmp_path,
        peg_scene,
        "peg",
        "position = [-70.0, 0.0, 0.0]\nrotation_deg = [90.0, 0.0, 0.0]",
        "position = [70.0, 0.0, 0.0]\nrotation_deg = [90.0, 0.0, 0.0]",
        [-120.0, -100.0, -100.0],
        [120.0, 100.0, 100.0],
        seed=1,
    )


def test_peg_through_a_hole(peg_scene: Path, tmp_path: Path) -> None:
    prob = _peg_problem(tmp_path, peg_scene)
    out = tmp_path / "out"
    assert _run(prob, out) == 0
    plan = _check_outputs(out)
    assert plan["release_segment"] is False
    assert _verify(out, peg_scene, "peg") == 0
    path = read_path(out / "path.csv")
    assert path[0][0] == -70.0 and path[-1][0] == 70.0


def test_the_same_path_with_the_native_checks_off_and_it_is_said(
    peg_scene: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch
) -> None:
    """SM465_NATIVE=0: one line says the Python checks run, plan.json says why, and the
    path is byte for byte the one planned with the native checks."""
    from geometry.collision import native

    prob = _peg_problem(tmp_path, peg_scene)
    outs = {}
    for switch in ("1", "0"):
        monkeypatch.setenv(native.ENV_SWITCH, switch)
        native.reset()
        if switch == "1" and native.load() is None:
            pytest.skip(f"the native checks are {native.status()}")
        outs[switch] = tmp_path / f"out{switch}"
        capsys.readouterr()
        assert _run(prob, outs[switch]) == 0
        err = capsys.readouterr().err
        said = "the native checks are off (SM465_NATIVE=0): the Python checks run" in err
        assert said == (switch == "0")
        doc = json.loads((outs[switch] / "plan.json").read_text())
        assert doc["counts"]["native_checks"] == ("on" if switch == "1" else "off (SM465_NATIVE=0)")
    native.reset()
    assert (outs["1"] / "path.csv").read_bytes() == (outs["0"] / "path.csv").read_bytes()


def test_required_clearance_is_kept_and_checked(
    peg_scene: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """planner.clearance_mm: the plan keeps 1 mm from the plate (the hole leaves 12 mm
    around the peg), the dense trajectory's exact clearances say so, verify agrees with
    --clearance-mm 1; a clearance the start cannot have is refused, naming the key."""
    prob = _peg_problem(tmp_path, peg_scene)
    text = prob.read_text().replace("[planner]\n", "[planner]\nclearance_mm = 1.0\n")
    prob.write_text(text)
    out = tmp_path / "out"
    assert _run(prob, out) == 0
    plan = _check_outputs(out)
    assert plan["options"]["planner"]["clearance_mm"] == 1.0  # problem-file keys
    assert plan["min_clearance_mm"] >= 1.0
    world = CollisionWorld.from_scene(peg_scene, moving="peg")
    traj = np.loadtxt(out / "trajectory.csv", delimiter=",", skiprows=1)[:, 1:8]
    assert min(world.clearance(p) for p in traj[:: max(1, len(traj) // 200)]) >= 1.0 - 1e-9
    path = out / "path.csv"
    args = [str(path), "--scene", str(peg_scene), "--moving", "peg"]
    assert verify_cli.entry([*args, "--clearance-mm", "1"]) == 0
    assert verify_cli.entry([*args, "--clearance-mm", "30"]) == 1  # nothing is that far
    # the start is 50 mm from the plate: asking for 60 mm cannot be met from there
    prob.write_text(text.replace("clearance_mm = 1.0", "clearance_mm = 60.0"))
    bad = tmp_path / "bad"
    capsys.readouterr()
    assert _run(prob, bad) == 2
    assert "planner.clearance_mm = 60" in capsys.readouterr().err
    assert not bad.exists()


@pytest.fixture(scope="module")
def slot_scene(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A wall with a vertical slot 12 wide and 110 tall; a bar 100 x 6 x 6 lying along y."""
    folder = tmp_path_factory.mktemp("slot")
    wall = _diff(box((10.0, 300.0, 300.0)), box((30.0, 12.0, 110.0)))
    bar = box((6.0, 100.0, 6.0))
    return write_scene(folder, {"bar": (bar, np.eye(4)), "wall": (wall, np.eye(4))})


def test_bar_must_rotate_to_pass_a_slot(slot_scene: Path, tmp_path: Path) -> None:
    prob = _problem(
        tmp_path,
        slot_scene,
        "bar",
        "position = [-60.0, 0.0, 0.0]",
        "position = [60.0, 0.0, 0.0]",
        [-100.0, -90.0, -90.0],
        [100.0, 90.0, 90.0],
    )
    out = tmp_path / "out"
    assert _run(prob, out) == 0
    _check_outputs(out)
    assert _verify(out, slot_scene, "bar") == 0
    # on the way the bar's long axis (local y) turns away from world y: 100 long, the
    # slot 12 wide, so |R[1, 1]| must drop below 0.12 at the wall
    from geometry import pose as P

    traj = np.loadtxt(out / "trajectory.csv", delimiter=",", skiprows=1)
    along_y = [abs(P.quat_to_matrix(p[4:8])[1, 1]) for p in traj]
    assert along_y[0] == pytest.approx(1.0) and min(along_y) < 0.12


PIECES_SCAD = """// a wall with a vertical slot 12 wide and 110 tall, and a body of two 6 mm blocks
// 60 mm apart along y, joined by nothing: it must turn upright to pass, both blocks at once
module wall() difference() {
    translate([-5, -150, -150]) cube([10, 300, 300]);
    translate([-15, -6, -55]) cube([30, 12, 110]);
}
module pair() for (y = [-30, 30]) translate([-3, y - 3, -3]) cube(6);
wall();
translate([-60, 0, 0]) pair();
"""


def test_a_body_of_two_pieces_through_a_slot(tmp_path: Path) -> None:
    """meshes -> world -> plan -> verify for a body of two disjoint blocks."""
    from geometry.openscad import build_scene

    scad = tmp_path / "pieces.scad"
    scad.write_text(PIECES_SCAD)
    scene = build_scene(scad, tmp_path / "build")
    record = {b["name"]: b for b in json.loads(scene.read_text())["bodies"]}["pair"]
    assert record["pieces"] == 2 and record["volume"] == pytest.approx(2 * 6.0**3)
    world = CollisionWorld.from_scene(scene, moving="pair")
    np.testing.assert_allclose(world.start_pose, [-60, 0, 0, 1, 0, 0, 0], atol=1e-12)
    assert len(world.pieces()) == 2
    prob = _problem(
        tmp_path,
        scene,
        "pair",
        "position = [-60.0, 0.0, 0.0]",
        "position = [60.0, 0.0, 0.0]",
        [-100.0, -90.0, -90.0],
        [100.0, 90.0, 90.0],
        max_iterations=20_000,
    )
    out = tmp_path / "out"
    assert _run(prob, out) == 0
    plan = _check_outputs(out)
    assert plan["moving"] == "pair" and plan["counts"]["iterations"] <= 20000
    assert _verify(out, scene, "pair") == 0
    # the blocks' axis (local y, 66 mm over both) turns upright to fit the 12 mm slot
    from geometry import pose as P

    traj = np.loadtxt(out / "trajectory.csv", delimiter=",", skiprows=1)
    along_y = [abs(P.quat_to_matrix(p[4:8])[1, 1]) for p in traj]
    assert along_y[0] == pytest.approx(1.0) and min(along_y) < 0.1


@pytest.fixture(scope="module")
def closed_box_scene(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A small box inside a closed hollow box: no way out."""
    return box_in_closed_box(tmp_path_factory.mktemp("closed"))


def test_box_in_a_closed_box_is_refused_with_exit_3(closed_box_scene: Path, tmp_path: Path) -> None:
    prob = _problem(
        tmp_path,
        closed_box_scene,
        "inner",
        "position = [0.0, 0.0, 0.0]",
        "position = [150.0, 0.0, 0.0]",
        [-200.0, -200.0, -40.0],
        [200.0, 200.0, 200.0],
    )
    out = tmp_path / "out"
    out.mkdir()
    (out / "path.csv").write_text("stale\n")  # a previous run's path must not survive
    rc = _run(prob, out, "--time-limit", "1.5")
    assert rc == 3
    assert not (out / "path.csv").exists() and not (out / "trajectory.csv").exists()
    tree = np.load(out / "tree.npz")
    assert len(tree["start_tree_poses"]) >= 1 and len(tree["goal_tree_poses"]) > 1
    plan = json.loads((out / "plan.json").read_text())
    assert plan["certified"] is False and plan["timings"]["to_certified_path_s"] is None
    assert "time limit" in plan["message"]
    # it searched until the limit (how far past it depends on the machine's load: no bound)
    assert plan["timings"]["planning_s"] >= 1.5 - 0.05


# ---------------------------------------------------------------------------------------
# the SM-465


def _sm465(tmp: Path, scene: Path, seed: int = 2, *extra: str) -> tuple[int, Path]:
    out = tmp / f"out{seed}-{len(list(tmp.iterdir()))}"
    rc = plan_cli.entry(
        [
            "--problem",
            str(REPO / "problems" / "sm465.toml"),
            "--scene",
            str(scene),
            "--seed",
            str(seed),
            "--time-limit",
            "30",
            "--out",
            str(out),
            "--no-render",
            "--no-progress",
            *extra,
        ]
    )
    return rc, out


def test_sm465_end_to_end_certified_and_deterministic(sm465_scene: Path, tmp_path: Path) -> None:
    rc, out = _sm465(tmp_path, sm465_scene)
    assert rc == 0
    from geometry.collision import CollisionWorld

    world = CollisionWorld.from_scene(sm465_scene)
    plan = _check_outputs(out, start=world.start_pose)
    assert plan["release_segment"] is True
    assert plan["start_contact"]["colliding"] == ["secondary_shaft_assembly"]
    rel = plan["release"]
    assert rel["contact_travel_mm"] <= 0.01 and rel["separation"]["ok"]
    assert rel["direction"].startswith("translation") and rel["end_clearance_mm"] >= 0.5
    assert plan["timings"]["release_s"] > 0.0
    path = read_path(out / "path.csv")
    np.testing.assert_array_equal(path[1], np.array(rel["end"]))
    np.testing.assert_allclose(path[2], np.array(plan["liftoff_pose"]), atol=1e-12)
    # the last segment sets the shaft down: it ends at the goal, coming down onto the bench
    from geometry import pose as P

    ref = np.array(plan["interpolation"]["reference_point"])
    c_before, c_goal = P.reference_point_world(path[-2:], ref)
    assert c_before[2] > c_goal[2] + 50.0
    low = world.moving_mesh.vertices @ P.quat_to_matrix(path[-1][3:]).T + path[-1][:3]
    assert 0.0 < low[:, 2].min() - world.bench_z <= 1.0
    assert _verify(out, sm465_scene, "primary_shaft_assembly") == 0
    # the body's fastest point keeps every limit, measured from the samples (hull vertices)
    from render.kinematics import body_point_kinematics

    traj = np.loadtxt(out / "trajectory.csv", delimiter=",", skiprows=1)
    hull = world.moving_mesh.convex_hull.vertices
    kin = body_point_kinematics(traj[:, 0], traj[:, 1:8], hull)
    lim = plan["trajectory"]["limits"]
    assert kin["velocity"][1].max() <= lim["max_velocity_mm_s"] * 1.01
    assert kin["acceleration"][1].max() <= lim["max_acceleration_mm_s2"] * 1.01
    assert kin["jerk"][1].max() <= lim["max_jerk_mm_s3"] * 1.01
    assert kin["velocity"][1].max() > 0.9 * lim["max_velocity_mm_s"]
    # it stops only at the start, the end of the release and its lift-off (in line: no stop
    # between them), the top of the set-down and the goal
    head = rel["segments"] + (plan["liftoff_pose"] is not None)
    assert plan["trajectory"]["rest_waypoints"] == [0, head, len(path) - 2, len(path) - 1]
    assert plan["trajectory"]["blend_certificates"] >= 1
    rc2, out2 = _sm465(tmp_path, sm465_scene)
    assert rc2 == 0
    for name in ("path.csv", "trajectory.csv"):
        assert (out / name).read_bytes() == (out2 / name).read_bytes()


@pytest.mark.parametrize(
    ("key", "value"),
    [
        ("max_jerk_mm_s3", "0.0"),
        ("max_jerk_mm_s3", "-5.0"),
        ("max_jerk_mm_s3", "inf"),
        ("max_jerk_mm_s3", "nan"),
        ("max_velocity_mm_s", "0"),
        ("max_acceleration_mm_s2", "-1.0"),
    ],
)
def test_bad_trajectory_limits_exit_2_naming_the_key(
    tmp_path: Path, key: str, value: str, capsys: pytest.CaptureFixture[str]
) -> None:
    text = (REPO / "problems" / "sm465.toml").read_text()
    text = text.replace(
        'scene = "../build/scene.json"', f'scene = "{REPO / "build" / "scene.json"}"'
    )
    text = text.replace("[trajectory]\n", f"[trajectory]\n{key} = {value}\n", 1)
    text = "\n".join(
        ln
        for ln in text.splitlines()
        if not (ln.startswith(f"{key} =") and ln != f"{key} = {value}")
    )
    prob = tmp_path / "bad.toml"
    prob.write_text(text)
    out = tmp_path / "out"
    capsys.readouterr()
    assert _run(prob, out) == 2
    err = capsys.readouterr().err
    assert f"trajectory.{key}" in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_sm465_rrt_option(sm465_scene: Path, tmp_path: Path) -> None:
    rc, out = _sm465(tmp_path, sm465_scene, 1, "--planner", "rrt")
    assert rc == 0
    plan = _check_outputs(out)
    assert plan["options"]["planner"]["planner"] == "rrt"


def test_module_entry_point_bad_input_exit_2(tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text('scene = "nowhere.json"\nmoving = "x"\n[planner]\nstep_size_mm = 0\n')
    out = tmp_path / "out"
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "scripts.plan",
            "--problem",
            str(bad),
            "--out",
            str(out),
            "--no-render",
        ],
        capture_output=True,
        text=True,
        cwd=REPO,
    )
    assert r.returncode == 2
    assert "planner.step_size_mm" in r.stderr and "0" in r.stderr
    assert not out.exists()


def test_sm465_liftoff_option(sm465_scene: Path, tmp_path: Path) -> None:
    text = (REPO / "problems" / "sm465.toml").read_text()
    text = text.replace('scene = "../build/scene.json"', f'scene = "{sm465_scene}"')
    assert "\nliftoff_mm = 3.0\n" in text  # the default problem's lift-off
    text = text.replace("\nliftoff_mm = 3.0\n", "\nliftoff_mm = 6.0\n")
    prob = tmp_path / "lift.toml"
    prob.write_text(text)
    out = tmp_path / "out"
    assert _run(prob, out, "--seed", "4") == 0
    plan = _check_outputs(out)
    path = read_path(out / "path.csv")
    np.testing.assert_array_equal(path[1], np.array(plan["release"]["end"]))
    np.testing.assert_allclose(path[2], np.array(plan["liftoff_pose"]), atol=1e-12)
    step = path[2][:3] - path[1][:3]  # the release's translation, continued for 6 mm
    assert np.linalg.norm(step) == pytest.approx(6.0, rel=1e-9)
    np.testing.assert_allclose(step / 6.0, plan["release"]["twist"]["translation"], atol=1e-9)
    tree = np.load(out / "tree.npz")
    assert tree["start_tree_parents"][:3].tolist() == [-1, 0, 1]
    assert _verify(out, sm465_scene, "primary_shaft_assembly") == 0


@pytest.mark.parametrize(("which", "block_x"), [("goal", 200.0), ("start", 0.0)])
def test_pose_wholly_inside_an_obstacle_is_refused(
    which: str, block_x: float, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # A surface-mesh check sees no contact there; the exact volume check must refuse it.
    block = trimesh.creation.box((100.0, 100.0, 100.0))
    block.apply_translation([block_x, 0.0, 0.0])
    scene = write_scene(
        tmp_path / "scene",
        {"cube": (box((10.0, 10.0, 10.0)), np.eye(4)), "block": (block, np.eye(4))},
    )
    prob = _problem(
        tmp_path,
        scene,
        "cube",
        "position = [0.0, 0.0, 0.0]",
        "position = [200.0, 0.0, 0.0]",
        [-300.0, -300.0, -60.0],
        [300.0, 300.0, 300.0],
    )
    out = tmp_path / "out"
    assert _run(prob, out) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"plan: {which}") or f"{which}:" in err
    assert "inside block" in err
    assert not out.exists() or not any(out.iterdir())
