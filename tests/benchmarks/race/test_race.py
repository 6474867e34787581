"""The benchmark harness (``benchmarks.race``): a smoke run on a small problem, plus its parts.

The smoke run uses a peg in an open box (a few hundred triangles) instead of the SM-465 so
that one seed per planner takes seconds; the harness is the same one ``make bench`` runs.
"""

from __future__ import annotations

import importlib.util
import json
import math
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
import trimesh

from benchmarks.race import cli as bench
from benchmarks.race import summary as bench_summary
from benchmarks.race.common import (
    RUN_FIELDS,
    BenchProblem,
    body_to_ref_frame,
    certify_path,
    load_world,
    path_lengths,
    ref_frame_to_body,
)
from benchmarks.race.summary import OURS, THEIRS
from geometry.formats.path_csv import read_path

REPO = Path(__file__).resolve().parents[3]
HAVE_OMPL = importlib.util.find_spec("ompl") is not None
NO_OMPL = "ompl is not installed (the optional 'bench' extra): OMPL rows skipped"
HAVE_PARALLEL = importlib.util.find_spec("planner.parallel") is not None


def _write_peg_problem(root: Path) -> Path:
    """A peg standing on the floor of an open tray (touching it); the goal: beside the tray
    on the bench, reached by a set-down."""
    from geometry.collision.meshes import to_manifold

    outer = trimesh.creation.box(extents=(100, 100, 30))
    outer.apply_translation((0, 0, 15))
    inner = trimesh.creation.box(extents=(80, 80, 30))
    inner.apply_translation((0, 0, 25))

    diff = (
        to_manifold(outer.vertices, outer.faces) - to_manifold(inner.vertices, inner.faces)
    ).to_mesh()
    box = trimesh.Trimesh(np.asarray(diff.vert_properties)[:, :3], np.asarray(diff.tri_verts))
    peg = trimesh.creation.box(extents=(20, 20, 40))
    peg.apply_translation((0, 0, 20))
    meshes = root / "meshes"
    meshes.mkdir(parents=True)
    box.export(meshes / "box.stl")
    peg.export(meshes / "peg.stl")
    place = np.eye(4)
    place[:3, 3] = (0, 0, 10)  # standing on the box's floor: the start touches
    scene = {
        "format": "scene/1",
        "bodies": [
            {"name": "peg", "mesh": "meshes/peg.stl", "placement": place.tolist()},
            {"name": "box", "mesh": "meshes/box.stl", "placement": np.eye(4).tolist()},
        ],
    }
    (root / "scene.json").write_text(json.dumps(scene), encoding="utf-8")
    problem = root / "peg.toml"
    problem.write_text(
        textwrap.dedent("""\
        scene = "scene.json"
        moving = "peg"

        [start]
        liftoff_mm = 15.0

        [goal]
        side = "+y"
        distance_mm = 60.0
        approach_height_mm = 80.0

        [bounds]
        lo = [-150.0, -150.0, 0.0]
        hi = [150.0, 200.0, 200.0]

        [planner]
        step_size_mm = 40.0
        resolution_mm = 2.0
        """),
        encoding="utf-8",
    )
    return problem


SMOKE_LIMIT_S = 3.0


@pytest.fixture(scope="module")
def smoke(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict, str]:
    """One seed of every planner on the peg problem, 5 s limit; returns (out, results,
    stdout)."""
    root = tmp_path_factory.mktemp("bench_smoke")
    problem = _write_peg_problem(root / "problem")
    planners = ["ours", "ours-parallel"] + (list(THEIRS) if HAVE_OMPL else [])
    out = root / "out"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "benchmarks.race",
            "--n",
            "1",
            "--time-limit",
            str(SMOKE_LIMIT_S),
            "--out",
            str(out),
            "--problem",
            str(problem),
            "--planners",
            ",".join(planners),
        ],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    results = json.loads((out / "results.json").read_text(encoding="utf-8"))
    return out, results, proc.stdout


def _path(out: Path, run: dict, which: str) -> np.ndarray:
    return read_path(out / run["path_files"][which])


def test_smoke_results_have_every_field(smoke: tuple[Path, dict, str]) -> None:
    out, results, _ = smoke
    assert set(results) >= {"machine", "date", "config", "runs", "summary"}
    planners = {r["planner"] for r in results["runs"]}
    assert {"ours", "ours-parallel"} <= planners
    for run in results["runs"]:
        missing = [f for f in RUN_FIELDS if f not in run]
        assert not missing, (run["planner"], missing)
        assert run["seed"] == 1 and run["error"] is None, run["error"]


def test_smoke_ours_solves_and_certifies(smoke: tuple[Path, dict, str]) -> None:
    _, results, _ = smoke
    for run in results["runs"]:
        if run["planner"] == "ours-parallel" and not HAVE_PARALLEL:
            continue
        if run["planner"].startswith("ours"):
            assert run["solved"] and run["certified"] and run["shortened_certified"]
            # the set-down is charged: its discrete check to the time to a path, its
            # certification to the time to a certified path
            assert run["time_to_path_s"] == pytest.approx(
                run["planner_time_to_path_s"] + run["appended_discrete_s"]
            )
            assert run["appended_certification_s"] > 0
            assert run["time_to_certified_s"] > run["appended_certification_s"]
            assert run["time_to_certified_s"] >= run["planner_time_to_path_s"] > 0
            assert run["length_mm"] >= run["shortened_length_mm"] > 0


def test_smoke_same_task_for_every_row(smoke: tuple[Path, dict, str]) -> None:
    """Every row plans from the same start to the same goal, and every solved row's path
    is completed by the same release poses before it and the same set-down after it."""
    out, results, _ = smoke
    problem = results["config"]["problem"]
    prefix = np.asarray(problem["prefix"])
    assert len(prefix) == 2 and problem["flagged_segments"] == 1  # release, then lift-off
    assert problem["plan_goal"] != problem["goal_pose"]  # the task ends with a set-down
    solved = 0
    for run in results["runs"]:
        name = run["planner"]
        assert np.allclose(run["planned_from"], problem["plan_start"], atol=1e-9), name
        assert np.allclose(run["planned_to"], problem["plan_goal"], atol=1e-9), name
        if not run["solved"]:
            continue
        solved += 1
        raw, short = _path(out, run, "raw"), _path(out, run, "shortened")
        assert np.allclose(raw[: len(prefix)], prefix, atol=1e-9), name
        assert np.allclose(raw[len(prefix)], problem["plan_start"], atol=1e-9), name
        assert np.allclose(raw[-2], problem["plan_goal"], atol=1e-6), name
        assert np.allclose(raw[-1], problem["goal_pose"], atol=1e-9), name
        assert np.allclose(short[: len(prefix)], prefix, atol=1e-9), name
        assert np.allclose(short[-1], problem["goal_pose"], atol=1e-9), name
        # the set-down is the appended (charged) segment of every row
        assert run["appended_segments"] == [len(raw) - 2], name
        assert run["task"]["set_down"] and run["task"]["prefix_poses"] == 2
    assert solved >= 2 + 4 * HAVE_OMPL  # ours, the race; most OMPL rows


def test_smoke_every_row_is_recertified(smoke: tuple[Path, dict, str]) -> None:
    """Each solved row's raw and shortened paths were certified by the benchmark, and the
    verdicts agree with an independent re-check of the written path files."""
    out, results, _ = smoke
    problem = BenchProblem.from_json(results["config"]["problem"])
    world = load_world(problem)
    for run in results["runs"]:
        if not run["solved"]:
            continue
        assert run["certification_checks"] > 0, run["planner"]
        for which, key in (("raw", "certified"), ("shortened", "shortened_certified")):
            again = certify_path(
                world, _path(out, run, which), skip=problem.flagged_segments, describe=False
            )
            assert again.certified is run[key], (run["planner"], which)


@pytest.mark.skipif(not HAVE_OMPL, reason=NO_OMPL)
def test_smoke_ompl_rows(smoke: tuple[Path, dict, str]) -> None:
    _, results, _ = smoke
    rows = {r["planner"]: r for r in results["runs"] if r["planner"].startswith("ompl-")}
    assert set(rows) == set(THEIRS)
    radius = results["config"]["problem"]["radius"]
    for name, run in rows.items():
        assert run["checks"] > 0, name
        assert run["ompl_so3_weight"] == pytest.approx(2 * radius)
        assert run["ompl_resolution_mm"] == pytest.approx(0.005 * run["ompl_max_extent"])
        assert run["ompl_settings"]["range" if name != "ompl-prm" else "maxNearestNeighbors"] > 0
        if not run["solved"]:
            # ran to the time limit, with no path and no times
            assert run["solve_s"] >= 0.9 * SMOKE_LIMIT_S, name
            assert run["time_to_path_s"] is None and run["time_to_certified_s"] is None
            continue
        assert run["vertices"] >= 2, name
        assert run["time_to_path_s"] == pytest.approx(run["solve_s"] + run["appended_discrete_s"])
        if run["certified"]:
            assert run["time_to_certified_s"] > run["solve_s"] + run["appended_certification_s"]
        else:
            assert run["time_to_certified_s"] is None and run["grazing"], name
    # the roadmap planner, which could grow until the time limit, returns its first path
    assert rows["ompl-prm"]["solved"] and rows["ompl-prm"]["solve_s"] < 0.5 * SMOKE_LIMIT_S
    best = results["summary"]["best_ompl"]
    assert set(best) == {"solved", "time_to_path_s", "time_to_certified_s", "shortened_length_mm"}
    assert all(b["planner"] in THEIRS for b in best.values())


def test_smoke_outputs(smoke: tuple[Path, dict, str]) -> None:
    out, results, stdout = smoke
    summary = (out / "summary.md").read_text(encoding="utf-8")
    assert "| metric |" in summary and "## Targets" in summary
    assert (out / "times.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "[  1/" in stdout  # progress lines
    for run in results["runs"]:
        for rel in run["path_files"].values():
            assert (out / rel).read_text().startswith("x,y,z,qw,qx,qy,qz")
    side = json.loads((out / "paths" / "plan.json").read_text(encoding="utf-8"))
    assert (
        side["interpolation"]["reference_point"] == results["config"]["problem"]["reference_point"]
    )


def test_resummarize_rewrites_the_summary_from_the_results(
    smoke: tuple[Path, dict, str], capsys: pytest.CaptureFixture[str]
) -> None:
    out, results, _ = smoke
    before = (out / "summary.md").read_text(encoding="utf-8")
    (out / "summary.md").unlink()
    assert bench.main(["--resummarize", "--out", str(out)]) == 0
    assert (out / "summary.md").read_text(encoding="utf-8") == before
    again = json.loads((out / "results.json").read_text(encoding="utf-8"))
    assert again["summary"] == results["summary"] and again["runs"] == results["runs"]
    capsys.readouterr()
    assert bench.main(["--resummarize", "--out", str(out / "nowhere")]) == 2
    assert "--resummarize" in capsys.readouterr().err


def test_smoke_paths_pass_verify(smoke: tuple[Path, dict, str]) -> None:
    """Our benchmarked paths re-check on their own with scripts.verify (exit 0)."""
    out, results, _ = smoke
    run = next(r for r in results["runs"] if r["planner"] == "ours")
    scene = results["config"]["problem"]["scene"]
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "scripts.verify",
            str(out / run["path_files"]["shortened"]),
            "--scene",
            scene,
        ],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_run_order_rotates_every_planner_through_every_place() -> None:
    planners = list(bench.DEFAULT_PLANNERS)
    assert planners == ["ours", *THEIRS]
    order = bench.run_order(planners, len(planners), 5)
    per_seed = [[p for p, s in order if s == seed] for seed in range(5, 5 + len(planners))]
    assert all(sorted(seq) == sorted(planners) for seq in per_seed)
    assert per_seed[1] == per_seed[0][1:] + per_seed[0][:1]  # rotated by one
    for p in planners:  # over len(planners) seeds, every planner takes every place once
        assert sorted(seq.index(p) for seq in per_seed) == list(range(len(planners)))
    both = bench.run_order(["ours", "ours-parallel", *THEIRS], 1, 1)
    places = [i for i, (p, _) in enumerate(both) if p in OURS]
    assert places[1] - places[0] >= 3  # our two rows spread among OMPL's


@pytest.mark.parametrize(
    "argv", [["--n", "0"], ["--time-limit", "-1"], ["--planners", "foo"], ["--seed-base", "0"]]
)
def test_bad_options_exit_2(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    assert bench.main(argv) == 2
    assert "error:" in capsys.readouterr().err


def test_reference_frame_round_trip_and_lengths() -> None:
    rng = np.random.default_rng(0)
    ref = np.array([1.0, -2.0, 165.0])
    q = rng.normal(size=(5, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    poses = np.hstack([rng.uniform(-100, 100, (5, 3)), q])
    back = ref_frame_to_body(body_to_ref_frame(poses, ref), ref)
    assert np.allclose(back, poses, atol=1e-9)
    trans, rot = path_lengths(np.array([[0, 0, 0, 1, 0, 0, 0], [3, 4, 0, 1, 0, 0, 0.0]]), ref)
    assert trans == pytest.approx(5.0) and rot == pytest.approx(0.0)


@pytest.mark.skipif(not HAVE_OMPL, reason=NO_OMPL)
def test_ompl_interpolation_is_ours_in_the_reference_frame() -> None:
    """OMPL's SE(3) interpolation of reference-frame states equals our interpolation."""
    code = textwrap.dedent("""
        import os, numpy as np
        from ompl import base as ob
        from geometry.pose import interpolate
        from benchmarks.race.common import body_to_ref_frame, ref_frame_to_body
        rng = np.random.default_rng(1)
        ref = np.array([0.5, -3.0, 165.0])
        space = ob.SE3StateSpace()
        b = ob.RealVectorBounds(3); b.setLow(-1e4); b.setHigh(1e4); space.setBounds(b)
        space.setSubspaceWeight(1, 2 * 166.0)
        def st(p):
            s = space.allocState(); c = body_to_ref_frame(p, ref)
            s.setXYZ(*map(float, c[:3])); r = s.rotation()
            r.w, r.x, r.y, r.z = map(float, c[3:])
            return s
        err = 0.0; derr = 0.0
        for _ in range(50):
            q = rng.normal(size=(2, 4)); q /= np.linalg.norm(q, axis=1, keepdims=True)
            a, b2 = (np.concatenate([rng.uniform(-200, 200, 3), qq]) for qq in q)
            sa, sb, out = st(a), st(b2), space.allocState()
            for t in (0.1, 0.37, 0.5, 0.9):
                space.interpolate(sa, sb, t, out)
                r = out.rotation()
                got = ref_frame_to_body([out.getX(), out.getY(), out.getZ(),
                                         r.w, r.x, r.y, r.z], ref)
                want = interpolate(a, b2, t, ref)
                if np.dot(got[3:], want[3:]) < 0: got[3:] *= -1
                err = max(err, float(np.abs(got - want).max()))
            ca, cb = body_to_ref_frame(a, ref), body_to_ref_frame(b2, ref)
            ang = 2 * np.arccos(min(1.0, abs(float(np.dot(a[3:], b2[3:])))))
            mine = np.linalg.norm(ca[:3] - cb[:3]) + 166.0 * ang
            derr = max(derr, abs(space.distance(sa, sb) - mine))
        print(err, derr, flush=True)
        os._exit(0)
    """)
    proc = subprocess.run(
        [sys.executable, "-c", code],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    )
    err, derr = map(float, proc.stdout.split())
    assert err < 1e-9  # same poses along every motion
    assert derr < 1e-6  # OMPL's distance with weight 2r is our displacement bound


def _fake_run(p: str, seed: int, t: float | None, length: float = 800.0) -> dict:
    r = {f: None for f in RUN_FIELDS}
    r.update(
        planner=p,
        seed=seed,
        solved=t is not None,
        certified=t is not None,
        shortened_certified=t is not None,
        time_to_path_s=t,
        time_to_certified_s=None if t is None else 1.5 * t,
        shortened_length_mm=length if t else None,
        grazing=[],
        shortened_grazing=[],
    )
    return r


SUMMARY_CFG = {"n": 3, "time_limit_s": 5.0, "seed_base": 1, "problem_file": "x", "moving": "m"}


def test_summary_counts_unsolved_as_slow() -> None:
    runs = [
        _fake_run("ours", 1, 0.2),
        _fake_run("ours", 2, 0.4),
        _fake_run("ours", 3, None),
        _fake_run("ompl-rrt", 1, 1.0),
        _fake_run("ompl-rrt", 2, 2.0, 900.0),
        _fake_run("ompl-rrt", 3, 3.0),
    ]
    text, data = bench_summary.summarize(runs, SUMMARY_CFG, {"cpu": "c", "cores": 2}, "today")
    assert "0.40 (0.20–> 5)" in text  # the unsolved run counts as beyond the limit
    targets = {t["target"]: t for t in data["targets"]}
    t_time = next(v for k, v in targets.items() if k.startswith("median time"))
    assert t_time["met"] is True  # certified median 0.6 <= 0.4 * 2.0
    solved = next(v for k, v in targets.items() if k.startswith("3/3 solved"))
    assert solved["met"] is False and solved["result"] == "2/3"
    length = next(v for k, v in targets.items() if k.startswith("shortened length"))
    assert length["met"] is True
    # 0.6 / 2.0 = 0.30, with its bootstrap interval in the target's text and data
    assert "ratio 0.30×" in t_time["result"] and "bootstrap interval" in t_time["result"]
    assert t_time["ratio"]["ratio"] == pytest.approx(0.3)
    lo, hi = t_time["ratio"]["interval"]
    assert lo <= 0.3 <= hi


def test_summary_names_the_best_ompl_planner_per_metric() -> None:
    """Different OMPL planners win different metrics; the targets use the best of each."""
    runs = [_fake_run("ours", s, 0.3, 700.0) for s in (1, 2, 3)]
    runs += [_fake_run("ompl-rrt", s, 1.0, 900.0) for s in (1, 2, 3)]  # 3/3, slow, long
    # fast but 2/3 solved, and the shortest
    runs += [_fake_run("ompl-prm", 1, 0.1, 600.0), _fake_run("ompl-prm", 2, 0.2, 600.0)]
    runs += [_fake_run("ompl-prm", 3, None)]
    text, data = bench_summary.summarize(runs, SUMMARY_CFG, {"cpu": "c", "cores": 2}, "today")
    best = {k: v["planner"] for k, v in data["best_ompl"].items()}
    assert best == {
        "solved": "ompl-rrt",
        "time_to_path_s": "ompl-prm",
        "time_to_certified_s": "ompl-prm",
        "shortened_length_mm": "ompl-prm",
    }
    header = next(line for line in text.splitlines() if line.startswith("| metric |"))
    assert "| best OMPL |" in header
    targets = {t["target"]: t for t in data["targets"]}
    t_time = next(v for k, v in targets.items() if k.startswith("median time"))
    # ours 0.45 s certified vs 0.4 × prm's 0.2 s (median of 0.1, 0.2, > limit): not met
    assert t_time["met"] is False and "(ompl-prm)" in t_time["result"]
    assert t_time["ratio"]["ratio"] == pytest.approx(0.45 / 0.2)
    length = next(v for k, v in targets.items() if k.startswith("shortened length"))
    assert length["met"] is False and "700 mm vs 600 mm (ompl-prm)" in length["result"]
    row = next(line for line in text.splitlines() if line.startswith("| solved |"))
    assert "ompl-rrt (3/3)" in row


def test_summary_is_table_driven() -> None:
    """Every table row is one declared entry, and the summary's table has exactly them."""
    runs = [_fake_run("ours", 1, 0.3), _fake_run("ompl-rrt", 1, 1.0)]
    text, _ = bench_summary.summarize(runs, SUMMARY_CFG, {"cpu": "c", "cores": 2}, "today")
    table = [line for line in text.splitlines() if line.startswith("| ") and "---" not in line]
    labels = [line.split(" | ")[0][2:] for line in table]
    assert labels[: 1 + len(bench_summary.ROWS)] == ["metric"] + [
        r.label for r in bench_summary.ROWS
    ]


def test_bench_problem_completes_paths_the_same_way() -> None:
    start = [0.0, 0, 0, 1, 0, 0, 0]
    lift = [0.0, 0, 1, 1, 0, 0, 0]
    plan_start = [0.0, 0, 5, 1, 0, 0, 0]
    approach = [100.0, 0, 300, 1, 0, 0, 0]
    goal = [100.0, 0, 0.5, 1, 0, 0, 0]
    fields = dict(
        scene="s",
        moving="m",
        problem_file=None,
        start_pose=start,
        prefix=[start, lift],
        plan_start=plan_start,
        plan_goal=approach,
        goal_pose=goal,
        flagged_segments=1,
        bounds_low=[-1.0] * 3,
        bounds_high=[1.0] * 3,
        reference_point=[0.0] * 3,
        radius=1.0,
        discrete_step_mm=8.0,
    )
    prob = BenchProblem(**fields)
    middle = np.array([plan_start, [50.0, 0, 100, 1, 0, 0, 0], approach])
    full = prob.full_path(middle)
    assert np.array_equal(full, np.array([start, lift, *middle, goal]))
    # charged: the set-down (4: approach -> goal); planned: 2 and 3; setup: 0 and 1
    assert prob.set_down and prob.appended_segments(len(full)) == [4]
    assert list(prob.middle_segments(len(full))) == [2, 3]
    free = BenchProblem(**(fields | {"prefix": [], "flagged_segments": 0, "plan_goal": goal}))
    assert not free.set_down and free.appended_segments(3) == []
    assert list(free.middle_segments(3)) == [0, 1]
    assert np.array_equal(free.full_path(middle), middle)
    with pytest.raises(ValueError, match="missing flagged_segments"):
        BenchProblem.from_json({k: v for k, v in fields.items() if k != "flagged_segments"})


def test_bad_bench_problem_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "problem.json"
    bad.write_text('{"scene": "s"}', encoding="utf-8")
    assert bench.main(["--bench-problem", str(bad), "--planners", "ours"]) == 2
    err = capsys.readouterr().err
    assert "--bench-problem" in err and "missing" in err


def test_ratio_interval_brackets_the_ratio_and_narrows_with_more_runs() -> None:
    rng = np.random.default_rng(7)
    ours_small, theirs_small = rng.lognormal(-2.0, 0.3, 10), rng.lognormal(-1.0, 0.3, 10)
    ours_big, theirs_big = rng.lognormal(-2.0, 0.3, 400), rng.lognormal(-1.0, 0.3, 400)
    lo, hi = bench_summary.ratio_interval(list(ours_small), list(theirs_small))
    point = np.median(ours_small) / np.median(theirs_small)
    assert lo < point < hi
    assert (lo, hi) == bench_summary.ratio_interval(list(ours_small), list(theirs_small))  # seeded
    blo, bhi = bench_summary.ratio_interval(list(ours_big), list(theirs_big))
    assert bhi - blo < 0.5 * (hi - lo)
    assert blo < np.exp(-1.0) < bhi  # the true ratio of medians, e^-2 / e^-1
    # unsolved runs (+inf) count as slow: a sample mostly unsolved has an infinite bound
    _, inf_hi = bench_summary.ratio_interval([0.1, math.inf, math.inf], [1.0, 1.0, 1.0])
    assert math.isinf(inf_hi)
    with pytest.raises(ValueError):
        bench_summary.ratio_interval([], [1.0])


def test_median_interval_brackets_the_median_and_keeps_unsolved_runs_slow() -> None:
    rng = np.random.default_rng(3)
    small, big = list(rng.lognormal(0.0, 0.5, 15)), list(rng.lognormal(0.0, 0.5, 600))
    lo, hi = bench_summary.median_interval(small)
    assert lo <= float(np.median(small)) <= hi
    blo, bhi = bench_summary.median_interval(big)
    assert blo < 1.0 < bhi and bhi - blo < 0.5 * (hi - lo)  # the true median is e^0
    # a sample mostly unsolved (+inf) has an infinite median and upper bound
    assert bench_summary.median_interval([0.1, math.inf, math.inf])[1] == math.inf
    with pytest.raises(ValueError):
        bench_summary.median_interval([])


def test_summary_gives_each_planner_median_time_with_its_interval() -> None:
    runs = [_fake_run("ours", s, t) for s, t in ((1, 0.2), (2, 0.4), (3, 0.3))]
    runs += [_fake_run("ompl-rrt", s, t) for s, t in ((1, 1.0), (2, None), (3, None))]
    text, _ = bench_summary.summarize(runs, SUMMARY_CFG, {"cpu": "c", "cores": 2}, "today")
    section = text.split("## Medians with 95 % bootstrap intervals")[1].split("## ")[0]
    ours = next(line for line in section.splitlines() if line.startswith("| ours |"))
    assert "0.30 [0.20, 0.40]" in ours
    rrt = next(line for line in section.splitlines() if line.startswith("| ompl-rrt |"))
    assert "> 5 [1.00, > 5]" in rrt


def test_summary_sections_come_in_their_table_order() -> None:
    runs = [_fake_run("ours", 1, 0.2), _fake_run("ompl-rrt", 1, 1.0)]
    runs[1]["error"] = "boom"
    text, _ = bench_summary.summarize(runs, SUMMARY_CFG, {"cpu": "c", "cores": 2}, "today")
    headings = [line[3:] for line in text.splitlines() if line.startswith("## ")]
    table = [s.heading for s in bench_summary.SECTIONS if s.heading]
    assert headings == [*table, "Errors"]  # the errors close the last section
    assert text.index(bench_summary.NOTES[0]) < text.index("| metric |")
    assert text.rstrip().endswith(bench_summary.NOTES[-1])
